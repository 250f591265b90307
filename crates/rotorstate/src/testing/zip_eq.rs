//! `zip_eq`: pairs two sequences after checking that their lengths agree. A plain `zip` stops
//! at the shorter one, so a comparison of a truncated result against its reference would pass.
//! Shared by the unit tests (`crate::testing::zip_eq`) and, through `#[path]`, by the
//! integration tests of every crate.

/// The pairs of `a` and `b`; panics (at the caller) when their lengths differ.
#[track_caller]
#[allow(dead_code)]
pub fn zip_eq<A, B>(a: A, b: B) -> std::iter::Zip<A::IntoIter, B::IntoIter>
where
    A: IntoIterator,
    B: IntoIterator,
    A::IntoIter: ExactSizeIterator,
    B::IntoIter: ExactSizeIterator,
{
    let (a, b) = (a.into_iter(), b.into_iter());
    assert_eq!(
        a.len(),
        b.len(),
        "zip_eq: the two sequences have different lengths"
    );
    a.zip(b)
}
