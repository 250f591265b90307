//! The one SIMD dispatch of the project: a function whose body is compiled twice, for the
//! baseline target and with AVX (or another x86-64 feature) enabled, and that runs that copy
//! when the CPU has it (docs/architecture.md, "SIMD"). Exported as [`crate::avx_dispatch!`]
//! for the other crates of the workspace (the Parquet frame writer of `rotorstate-io`).
//!
//! Both copies perform the same floating-point operations in the same order — AVX only widens
//! the vectors, and no FMA is enabled — so their results are identical bit for bit; the
//! dispatch changes speed, never a result. The `unsafe` of calling a
//! `#[target_feature(enable = "avx")]` function lives here and nowhere else.

/// Whether the CPU has AVX (detected once by `std` and cached); `false` off x86-64.
#[inline]
pub fn has_avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Define `fn name(args) -> R` that calls `body(args)` compiled with AVX when [`has_avx`], and
/// as compiled for the baseline otherwise. `body` should be `#[inline(always)]` so that it is
/// compiled into each copy.
///
/// ```ignore
/// avx_dispatch! {
///     /// Doc of the dispatching function.
///     pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 => dot_body
/// }
/// ```
///
/// The second form takes different bodies for the two copies (a generic body instantiated with
/// an AVX vector type, which may only be used inside the AVX copy) and a further condition (a
/// switch to force the baseline path in tests), read after the CPU check:
/// `=> avx: body::<Avx>, plain: body::<Lane>, if condition`.
///
/// The third form enables another feature (integer work that needs AVX2, say) for one body:
/// `=> with "avx2": body`.
#[macro_export]
macro_rules! avx_dispatch {
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)?
        => with $feature:tt: $body:path
    ) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = $feature)]
                #[allow(clippy::too_many_arguments)]
                unsafe fn with_feature($($arg: $ty),*) $(-> $ret)? {
                    $body($($arg),*)
                }
                if std::arch::is_x86_feature_detected!($feature) {
                    // SAFETY: the CPU has the feature (checked just above), the only
                    // requirement of a `#[target_feature(enable = ...)]` function.
                    return unsafe { with_feature($($arg),*) };
                }
            }
            $body($($arg),*)
        }
    };
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)?
        => avx: $avx:path, plain: $plain:path, if $allow:expr
    ) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn with_avx($($arg: $ty),*) $(-> $ret)? {
                    $avx($($arg),*)
                }
                if $crate::numerics::simd::has_avx() && $allow {
                    // SAFETY: the CPU has AVX (checked just above), the only requirement of a
                    // `#[target_feature(enable = "avx")]` function.
                    return unsafe { with_avx($($arg),*) };
                }
            }
            $plain($($arg),*)
        }
    };
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)?
        => $body:path
    ) => {
        $crate::avx_dispatch! {
            $(#[$meta])*
            $vis fn $name($($arg: $ty),*) $(-> $ret)? => avx: $body, plain: $body, if true
        }
    };
}
pub use crate::avx_dispatch;
