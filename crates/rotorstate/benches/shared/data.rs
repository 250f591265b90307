//! Deterministic benchmark data, shared by the criterion benches and the
//! `bench_ident_spectral` example so that `peers/bench_ident_spectral.py` (which implements the
//! same generator) works on identical samples.

#![allow(dead_code)]

use rotorstate::lti::{filter, poly_mul};

/// Uniform(−0.5, 0.5)·√12 (unit variance) from the 64-bit LCG
/// `s ← 6364136223846793005 s + 1442695040888963407`, value `(s >> 11)/2⁵³`.
pub fn lcg(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 12f64.sqrt()
        })
        .collect()
}

/// The BJ system of the tests (nb 2, nc 2, nd 4, nf 4, nk 1), noise σ = 0.5: `(y, u)`.
pub fn bj_data(n: usize) -> (Vec<f64>, Vec<f64>) {
    let u = lcg(n, 1);
    let e: Vec<f64> = lcg(n, 2).iter().map(|v| 0.5 * v).collect();
    let f = poly_mul(&[1.0, -1.5, 0.7], &[1.0, -0.4, 0.3]);
    let d = poly_mul(&[1.0, -1.2, 0.6], &[1.0, 0.3, 0.4]);
    let y = filter(&[0.0, 1.0, 0.5], &f, &u)
        .unwrap()
        .iter()
        .zip(filter(&[1.0, 0.5, 0.2], &d, &e).unwrap())
        .map(|(a, b)| a + b)
        .collect();
    (y, u)
}
