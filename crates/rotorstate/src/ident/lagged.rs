//! Least squares whose regressors are lagged copies of a few signals (the prediction-error
//! gradients, instrumental variables, Hannan–Rissanen). The products `Σ_t x(t−i) z(t−j)` of
//! two columns depend on the lags only through `j − i` apart from a few terms at the ends of
//! the record, so each distinct `(x, z, j − i)` costs one long dot product, shared by every
//! pair of columns with that lag difference; the short end pieces are added per pair.
//!
//! The symmetric Gram matrix of `[Φ y]` is turned into the triangular factor by Cholesky when
//! the column-scaled regressors are well conditioned (see [`QrAccumulator::from_gram`]);
//! otherwise the rows are rotated in by Householder reflections exactly as the streaming
//! estimators do, so ill-conditioned problems lose nothing.

use super::qr::{add_products, dot, reduce, QrAccumulator, LANES};
use super::IdentError;
use crate::numerics::simd::avx_dispatch;
use std::collections::HashMap;

/// A regressor column: `±signal(t − lag)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lag {
    /// Index into the signal table.
    pub sig: usize,
    /// Delay in samples.
    pub lag: usize,
    /// Negated column.
    pub neg: bool,
}

impl Lag {
    pub(crate) fn pos(sig: usize, lag: usize) -> Self {
        Lag {
            sig,
            lag,
            neg: false,
        }
    }
    pub(crate) fn neg(sig: usize, lag: usize) -> Self {
        Lag {
            sig,
            lag,
            neg: true,
        }
    }
}

/// Signals sampled at `t = 0 … n−1` and the rows `t0 … n−1` of a regression on them: the value
/// of signal `x[s]` at time `t` is `x[s][pad + t]`, and the `pad` entries before time 0 are what
/// the lags reach into (zeros for a record from rest). Needs `lag ≤ pad + t0` for every column.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Signals<'a> {
    pub x: &'a [&'a [f64]],
    pub pad: usize,
    pub t0: usize,
    pub n: usize,
}

/// Leave the Gram fast path when the column-scaled condition bound exceeds this (normal
/// equations then still keep about eight significant digits of a solve).
pub(crate) const GRAM_CONDITION_GUARD: f64 = 1e4;

/// `Σ_{s<len} x_a[lo + s] · x_b[lb + s]`, one long dot product of two signals.
struct Span {
    a: usize,
    b: usize,
    lo: usize,
    lb: usize,
    len: usize,
}

/// Samples per chunk of [`core_sums`]: a multiple of [`LANES`], small enough that a chunk of every
/// signal stays in L1.
const CHUNK: usize = 256;

avx_dispatch! {
    /// `sums[i]` = the dot product of `spans[i]`, all advanced together chunk by chunk so that each
    /// signal is read from memory once rather than once per span. Each sum is accumulated exactly
    /// as [`dot`] does (the same partial sums in the same order), so the results are identical.
    fn core_sums(x: &[&[f64]], spans: &mut [Span], sums: &mut [f64]) => core_sums_body
}

#[inline(always)]
fn core_sums_body(x: &[&[f64]], spans: &mut [Span], sums: &mut [f64]) {
    let mut acc = vec![[0.0f64; LANES]; spans.len()];
    let mut tail = vec![0.0f64; spans.len()];
    let longest = spans.iter().map(|s| s.len).max().unwrap_or(0);
    let mut off = 0;
    while off < longest {
        for ((sp, sa), t) in spans.iter().zip(acc.iter_mut()).zip(tail.iter_mut()) {
            if off >= sp.len {
                continue;
            }
            let m = CHUNK.min(sp.len - off);
            let a = &x[sp.a][sp.lo + off..sp.lo + off + m];
            let b = &x[sp.b][sp.lb + off..sp.lb + off + m];
            // only the last chunk of a span can leave a remainder
            add_products(a, b, sa, t);
        }
        off += CHUNK;
    }
    for ((out, s), t) in sums.iter_mut().zip(&acc).zip(&tail) {
        *out = reduce(s) + t;
    }
}

impl Signals<'_> {
    /// Index range of column `c`'s signal over the rows.
    fn range(&self, c: Lag) -> (usize, usize) {
        let lo = self.pad + self.t0 - c.lag;
        (lo, lo + (self.n - self.t0))
    }

    /// `out[i · q.len() + j] = Σ_t p_i(t) q_j(t)`. With `symmetric` (`p` and `q` the same
    /// columns) only `j ≥ i` is computed and mirrored.
    pub(crate) fn products(&self, p: &[Lag], q: &[Lag], symmetric: bool, out: &mut [f64]) {
        debug_assert!(self.n > self.t0);
        let nq = q.len();
        // pairs in canonical orientation: (first signal, its start index, second signal, offset)
        struct Key {
            a: usize,
            b: usize,
            k: isize,
            lo: usize,
            hi: usize,
            core: f64,
        }
        let mut keys: Vec<Key> = Vec::with_capacity(p.len() * nq);
        let mut pair_key = vec![usize::MAX; p.len() * nq];
        let mut index: HashMap<(usize, usize, isize), usize> = HashMap::new();
        let orient = |ci: Lag, cj: Lag| {
            // (a, sa, b, sb): Σ_s x_a[sa + s] x_b[sb + s] over s = 0 … rows−1
            let ((a, sa), (b, sb)) = ((ci.sig, self.range(ci).0), (cj.sig, self.range(cj).0));
            if (a, sb as isize - sa as isize) > (b, sa as isize - sb as isize) {
                (b, sb, a, sa)
            } else {
                (a, sa, b, sb)
            }
        };
        let rows = self.n - self.t0;
        for (i, &ci) in p.iter().enumerate() {
            for (j, &cj) in q.iter().enumerate() {
                if symmetric && j < i {
                    continue;
                }
                let (a, sa, b, sb) = orient(ci, cj);
                let k = sb as isize - sa as isize;
                let idx = match index.get(&(a, b, k)) {
                    Some(&idx) => {
                        let key = &mut keys[idx];
                        key.lo = key.lo.max(sa);
                        key.hi = key.hi.min(sa + rows);
                        idx
                    }
                    None => {
                        keys.push(Key {
                            a,
                            b,
                            k,
                            lo: sa,
                            hi: sa + rows,
                            core: 0.0,
                        });
                        index.insert((a, b, k), keys.len() - 1);
                        keys.len() - 1
                    }
                };
                pair_key[i * nq + j] = idx;
            }
        }
        let seg = |a: usize, b: usize, k: isize, lo: usize, hi: usize| -> f64 {
            if hi <= lo {
                return 0.0;
            }
            let lb = (lo as isize + k) as usize;
            dot(&self.x[a][lo..hi], &self.x[b][lb..lb + (hi - lo)])
        };
        let mut spans: Vec<Span> = keys
            .iter()
            .map(|q| Span {
                a: q.a,
                b: q.b,
                lo: q.lo,
                lb: (q.lo as isize + q.k) as usize,
                len: q.hi.saturating_sub(q.lo),
            })
            .collect();
        let mut sums = vec![0.0; spans.len()];
        core_sums(self.x, &mut spans, &mut sums);
        for (key, s) in keys.iter_mut().zip(sums) {
            key.core = s;
        }
        for (i, &ci) in p.iter().enumerate() {
            for (j, &cj) in q.iter().enumerate() {
                if symmetric && j < i {
                    continue;
                }
                let key = &keys[pair_key[i * nq + j]];
                let (a, sa, b, _) = orient(ci, cj);
                let end = sa + rows;
                let v = if key.hi > key.lo {
                    seg(a, b, key.k, sa, key.lo) + key.core + seg(a, b, key.k, key.hi, end)
                } else {
                    seg(a, b, key.k, sa, end)
                };
                let v = if ci.neg != cj.neg { -v } else { v };
                out[i * nq + j] = v;
                if symmetric {
                    out[j * nq + i] = v;
                }
            }
        }
    }

    /// Value of column `c` at row `t`.
    #[inline]
    fn value(&self, c: Lag, t: usize) -> f64 {
        let v = self.x[c.sig][self.pad + t - c.lag];
        if c.neg {
            -v
        } else {
            v
        }
    }

    /// The least-squares coefficients of the last column of `cols` on the others, with the
    /// errors of [`QrAccumulator::solve`]`(limit)`. When the Gram fast path applies (its
    /// condition bound is below `limit`), the coefficients come straight from the Cholesky
    /// factor by back substitution, without the singular values `solve` computes for its
    /// report.
    pub(crate) fn solve(&self, cols: &[Lag], limit: f64) -> Result<Vec<f64>, IdentError> {
        let n1 = cols.len();
        let d = n1 - 1;
        let rows = self.n - self.t0;
        if rows > d && limit >= GRAM_CONDITION_GUARD {
            let mut g = vec![0.0; n1 * n1];
            self.products(cols, cols, true, &mut g);
            if let Some(theta) = QrAccumulator::from_gram(&g, d, rows, GRAM_CONDITION_GUARD)
                .and_then(|acc| acc.back_substitute())
            {
                return Ok(theta);
            }
        }
        Ok(self.factor_rows(cols).solve(limit)?.theta)
    }

    /// Triangular factor of the rows `[φ(t)ᵀ, y(t)]`, `t = t0 … n−1`, where `cols` lists the
    /// regressors and then the right-hand side, by Householder reflections of the rows.
    pub(crate) fn factor_rows(&self, cols: &[Lag]) -> QrAccumulator {
        let n1 = cols.len();
        const M: usize = 128;
        let mut acc = QrAccumulator::new(n1 - 1);
        let mut blk = vec![0.0; M * n1];
        let mut t = self.t0;
        while t < self.n {
            let m = M.min(self.n - t);
            for (j, &c) in cols.iter().enumerate() {
                for r in 0..m {
                    blk[j * m + r] = self.value(c, t + r);
                }
            }
            acc.add_block(&mut blk, m);
            t += m;
        }
        acc
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// Uniform values in [−0.5, 0.5) from a 64-bit LCG (the benches' generator), for tests.
    pub(crate) fn lcg(n: usize, mut s: u64) -> Vec<f64> {
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect()
    }

    #[test]
    fn products_equal_explicit_sums() {
        let pad = 4;
        let mut x = vec![0.0; pad];
        x.extend(lcg(300, 1));
        let mut z = lcg(pad, 9); // non-zero history before t = 0
        z.extend(lcg(300, 2));
        let sig: [&[f64]; 2] = [&x, &z];
        for t0 in [0usize, 3] {
            let s = Signals {
                x: &sig,
                pad,
                t0,
                n: 300,
            };
            let cols = [
                Lag::pos(0, 1),
                Lag::neg(0, 3),
                Lag::pos(1, 0),
                Lag::neg(1, 2),
                Lag::pos(1, 4),
                Lag::pos(0, 0),
            ];
            let mut g = vec![0.0; 36];
            s.products(&cols, &cols, true, &mut g);
            let mut h = vec![0.0; 12];
            s.products(&cols[..2], &cols[2..], false, &mut h);
            for (i, &a) in cols.iter().enumerate() {
                for (j, &b) in cols.iter().enumerate() {
                    let want: f64 = (t0..300).map(|t| s.value(a, t) * s.value(b, t)).sum();
                    assert!((g[i * 6 + j] - want).abs() < 1e-12, "{i} {j}");
                    if i < 2 && j >= 2 {
                        assert!((h[i * 4 + j - 2] - want).abs() < 1e-12);
                    }
                }
            }
            // Cholesky factor and Householder factor solve alike
            let a1 = s.solve(&cols, 1e10).unwrap();
            let a2 = s.factor_rows(&cols).solve(1e10).unwrap();
            for (p, q) in crate::testing::zip_eq(&a1, &a2.theta) {
                assert!((p - q).abs() < 1e-12);
            }
            let g = QrAccumulator::from_gram(&g, 5, 300 - t0, GRAM_CONDITION_GUARD).unwrap();
            let rss = g.r(5, 5).powi(2);
            assert!((rss - a2.rss).abs() < 1e-10 * a2.rss);
        }
    }

    #[test]
    fn ill_conditioned_columns_fall_back_to_rotations() {
        let pad = 2;
        let mut x = vec![0.0; pad];
        x.extend(lcg(500, 3));
        // z = x + 1e-7 · noise: columns nearly equal
        let noise = lcg(500 + pad, 4);
        let z: Vec<f64> = x.iter().zip(&noise).map(|(a, b)| a + 1e-7 * b).collect();
        let y = lcg(500 + pad, 5);
        let sig: [&[f64]; 3] = [&x, &z, &y];
        let s = Signals {
            x: &sig,
            pad,
            t0: 0,
            n: 500,
        };
        let cols = [Lag::pos(0, 0), Lag::pos(1, 0), Lag::pos(2, 0)];
        let mut g = vec![0.0; 9];
        s.products(&cols, &cols, true, &mut g);
        assert!(QrAccumulator::from_gram(&g, 2, 500, GRAM_CONDITION_GUARD).is_none());
        let theta = s.factor_rows(&cols).solve(1e10).unwrap().theta;
        assert_eq!(s.solve(&cols, 1e10).unwrap(), theta);
        // beyond the caller's own limit: the same error as the rotations give
        assert_eq!(
            s.solve(&cols, 1e3).unwrap_err().to_string(),
            s.factor_rows(&cols).solve(1e3).unwrap_err().to_string()
        );
    }
}
