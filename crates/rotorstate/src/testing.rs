//! Test support shared by the estimator, spillover and placement tests: blades built directly as
//! `BladeModes` (the FEM is not available on this branch) and analytic periodic motion.

use num_complex::Complex64;

use crate::blade::{BladeModes, Mode, ModeShape, ShapeCurve};

mod zip_eq;
pub(crate) use zip_eq::zip_eq;

/// A `bittanti-lovera`-like articulated blade (R = 8 m, e = 0.3 m, Ω = 27 rad/s, docs/model.md §9)
/// with the rigid flap and `n − 1` polynomial bending shapes in `ξ`: odd powers `ξ, ξ³, ξ⁵, …`
/// made orthogonal to each other and to the rigid flap in `∫_0^1 f g dξ` (the uniform-mass
/// inner product up to the small offset) by Gram–Schmidt with exact monomial integrals, and
/// scaled to `η(R) = 1`. The first bending shape is `η_2 = −1.5 ξ + 2.5 ξ³` (node at
/// `ξ = √0.6`). Frequencies are docs/model.md §9.1's 1.03, 2.70, 5.12, 8.51 /rev (they do not enter the
/// accelerometer model).
pub(crate) fn bl_blade(n: usize) -> BladeModes {
    let (r, e, omega) = (8.0, 0.3, 27.0);
    let nu = [1.03, 2.70, 5.12, 8.51, 12.5, 17.0];
    let powers: Vec<i32> = (0..n).map(|k| 2 * k as i32 + 1).collect();
    let ip = |a: &[f64], b: &[f64]| -> f64 {
        let mut s = 0.0;
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate() {
                s += x * y / (powers[i] + powers[j] + 1) as f64;
            }
        }
        s
    };
    let mut basis: Vec<Vec<f64>> = Vec::new();
    for k in 0..n {
        let mut v = vec![0.0; n];
        v[k] = 1.0;
        for b in &basis {
            let c = ip(&v, b) / ip(b, b);
            for (vi, bi) in v.iter_mut().zip(b) {
                *vi -= c * bi;
            }
        }
        basis.push(v);
    }
    let modes = basis
        .iter()
        .enumerate()
        .map(|(j, c)| {
            let shape = if j == 0 {
                ModeShape::rigid_flap(e, r)
            } else {
                let tip: f64 = c.iter().sum();
                ModeShape::new(
                    ShapeCurve::Polynomial {
                        powers: powers.clone(),
                        coefficients: c.iter().map(|x| x / tip).collect(),
                    },
                    e,
                    r,
                )
            };
            Mode {
                shape,
                frequency: nu[j] * omega,
                nonrotating_frequency: 0.0,
                southwell: 1.0,
                generalised_mass: 1.0,
                damping_ratio: 0.0,
            }
        })
        .collect();
    BladeModes {
        rotor_speed: omega,
        radius: r,
        root: e,
        modes,
    }
}

/// A fixed set of modal harmonics for `n` modes and harmonics `0..=h`, decaying with mode and
/// harmonic number (flapping dominant), deterministic.
pub(crate) fn harmonics(n: usize, h: usize) -> Vec<Vec<Complex64>> {
    (0..n)
        .map(|j| {
            (0..=h)
                .map(|k| {
                    let scale = 0.05 / ((j + 1) as f64).powi(2) / (1.0 + k as f64);
                    let ph = 0.7 * j as f64 + 1.3 * k as f64;
                    if k == 0 {
                        Complex64::new(scale, 0.0)
                    } else {
                        Complex64::from_polar(scale, ph)
                    }
                })
                .collect()
        })
        .collect()
}
