//! Multiblade (Coleman) coordinates and swashplate mixing (docs/model.md §5).
//!
//! **Sign convention** (rotorstate's): blade `k = 1..b` sits at `ψ_k = ψ + 2π(k−1)/b`, `ψ`
//! measured from downwind in the direction of rotation; a rotating-frame quantity is expanded as
//! `β_k = β_0 + Σ_n (β_nc cos nψ_k + β_ns sin nψ_k) + β_{b/2} (−1)^(k−1)`, and blade pitch as
//! `θ_k = θ_0 + θ_1c cos ψ_k + θ_1s sin ψ_k` (Johnson's convention). The thesis writes
//! `θ = θ_0 − A_1s cos ψ − B_1s sin ψ`, so its `A_1s = −θ_1c` and `B_1s = −θ_1s`; that is where
//! its `−2/3` factor comes from.
//!
//! Coordinates are stored in the order `[β_0, β_1c, β_1s, β_2c, β_2s, …, β_{b/2}]` (the last one
//! only for even `b`), `b` of them for `b` blades, so the transform is square and invertible.

/// Multiblade coordinates of `b = blades.len()` rotating-frame values at reference azimuth `psi`
/// (rad): `β_0 = (1/b)Σβ_k`, `β_nc = (2/b)Σβ_k cos nψ_k`, `β_ns = (2/b)Σβ_k sin nψ_k` for
/// `n = 1..⌊(b−1)/2⌋`, `β_{b/2} = (1/b)Σ(−1)^(k−1)β_k` for even `b`. Units of the input.
///
/// # Panics
/// If `out.len() != blades.len()`.
#[track_caller]
pub fn to_multiblade(blades: &[f64], psi: f64, out: &mut [f64]) {
    let b = blades.len();
    assert_eq!(out.len(), b, "one multiblade coordinate per blade");
    let bf = b as f64;
    out.iter_mut().for_each(|o| *o = 0.0);
    for (k, &v) in blades.iter().enumerate() {
        let psi_k = crate::record::blade_azimuth(psi, k + 1, b);
        out[0] += v / bf;
        for n in 1..=(b - 1) / 2 {
            let (s, c) = (n as f64 * psi_k).sin_cos();
            out[2 * n - 1] += 2.0 * v * c / bf;
            out[2 * n] += 2.0 * v * s / bf;
        }
        if b % 2 == 0 && b >= 2 {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            out[b - 1] += sign * v / bf;
        }
    }
}

/// Rotating-frame values from multiblade coordinates (the inverse of [`to_multiblade`]):
/// `β_k = β_0 + Σ_n (β_nc cos nψ_k + β_ns sin nψ_k) + β_{b/2}(−1)^(k−1)`.
///
/// # Panics
/// If `out.len() != coordinates.len()`.
#[track_caller]
pub fn from_multiblade(coordinates: &[f64], psi: f64, out: &mut [f64]) {
    let b = coordinates.len();
    assert_eq!(out.len(), b, "one blade per multiblade coordinate");
    for (k, o) in out.iter_mut().enumerate() {
        let psi_k = crate::record::blade_azimuth(psi, k + 1, b);
        let mut v = coordinates[0];
        for n in 1..=(b - 1) / 2 {
            let (s, c) = (n as f64 * psi_k).sin_cos();
            v += coordinates[2 * n - 1] * c + coordinates[2 * n] * s;
        }
        if b % 2 == 0 && b >= 2 {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            v += sign * coordinates[b - 1];
        }
        *o = v;
    }
}

/// Swashplate pitch `(θ_0, θ_1c, θ_1s)` (rad) to blade pitch `θ_k = θ_0 + θ_1c cos ψ_k +
/// θ_1s sin ψ_k` at reference azimuth `psi` (rad), for `out.len()` blades.
pub fn swashplate_to_blades(controls: [f64; 3], psi: f64, out: &mut [f64]) {
    let blades = out.len();
    for (k, o) in out.iter_mut().enumerate() {
        let (s, c) = (crate::record::blade_azimuth(psi, k + 1, blades)).sin_cos();
        *o = controls[0] + controls[1] * c + controls[2] * s;
    }
}

/// Blade pitch (rad) to swashplate `(θ_0, θ_1c, θ_1s)`: `θ_0 = (1/b)Σθ_k`,
/// `θ_1c = (2/b)Σθ_k cos ψ_k`, `θ_1s = (2/b)Σθ_k sin ψ_k` (docs/model.md §5). The inverse of
/// [`swashplate_to_blades`] exactly for `b = 3` (three blades, three actuators); for `b > 3` it
/// is the projection on the swashplate modes (blade pitch outside them is lost).
///
/// # Panics
/// If fewer than 3 blades are given.
#[track_caller]
pub fn blades_to_swashplate(pitch: &[f64], psi: f64) -> [f64; 3] {
    assert!(pitch.len() >= 3, "the swashplate needs at least 3 blades");
    let bf = pitch.len() as f64;
    let mut out = [0.0; 3];
    for (k, &th) in pitch.iter().enumerate() {
        let (s, c) = (crate::record::blade_azimuth(psi, k + 1, pitch.len())).sin_cos();
        out[0] += th / bf;
        out[1] += 2.0 * th * c / bf;
        out[2] += 2.0 * th * s / bf;
    }
    out
}

/// Names of the multiblade coordinates for `b` blades, in storage order:
/// `["0", "1c", "1s", …, "d"]` (`d` the differential (reactionless) coordinate `β_{b/2}`).
pub fn multiblade_names(b: usize) -> Vec<String> {
    let mut v = vec!["0".to_string()];
    for n in 1..=(b.max(1) - 1) / 2 {
        v.push(format!("{n}c"));
        v.push(format!("{n}s"));
    }
    if b % 2 == 0 && b >= 2 {
        v.push("d".to_string());
    }
    v
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn multiblade_round_trips_for_every_blade_count() {
        for b in 1..=7 {
            let beta: Vec<f64> = (0..b)
                .map(|k| 0.1 * (k as f64 + 1.0).powi(2) - 0.3)
                .collect();
            let psi = 0.731;
            let mut mbc = vec![0.0; b];
            let mut back = vec![0.0; b];
            to_multiblade(&beta, psi, &mut mbc);
            from_multiblade(&mbc, psi, &mut back);
            for k in 0..b {
                assert_relative_eq!(back[k], beta[k], epsilon = 1e-14);
            }
            assert_eq!(multiblade_names(b).len(), b);
        }
    }

    #[test]
    fn swashplate_round_trips_exactly_for_three_blades() {
        let controls = [0.12, -0.03, 0.05];
        let mut th = [0.0; 3];
        for psi in [0.0, 1.0, 4.0] {
            swashplate_to_blades(controls, psi, &mut th);
            let back = blades_to_swashplate(&th, psi);
            for i in 0..3 {
                assert_relative_eq!(back[i], controls[i], epsilon = 1e-15);
            }
            // And the other way: any three blade pitches are swashplate pitches.
            let blades = [0.1, 0.07, -0.02];
            let c = blades_to_swashplate(&blades, psi);
            swashplate_to_blades(c, psi, &mut th);
            for k in 0..3 {
                assert_relative_eq!(th[k], blades[k], epsilon = 1e-15);
            }
        }
    }

    #[test]
    fn cyclic_pitch_is_seen_as_cyclic_coordinates_by_the_multiblade_transform() {
        // θ_k = θ_1c cos ψ_k: β_1c = θ_1c, others zero, at any azimuth, for b = 4.
        let mut th = [0.0; 4];
        let mut mbc = [0.0; 4];
        swashplate_to_blades([0.0, 0.2, 0.0], 2.2, &mut th);
        to_multiblade(&th, 2.2, &mut mbc);
        assert_relative_eq!(mbc[1], 0.2, epsilon = 1e-15);
        for i in [0, 2, 3] {
            assert_relative_eq!(mbc[i], 0.0, epsilon = 1e-15);
        }
    }
}
