//! Campbell data: blade frequencies over a range of rotor speeds with modes tracked by their
//! shapes (docs/model.md §1.3). Plotting lives in `rotorstate-report`; this gives the numbers.

use super::fem::FemModel;
use super::params::{Blade, Description};
use super::BladeError;

/// Extra eigenpairs solved at each speed beyond the tracked modes, so that a tracked mode that
/// veers above its neighbour is still found.
const EXTRA_CANDIDATES: usize = 2;

/// Frequencies of the kept modes over rotor speed.
#[derive(Debug, Clone, PartialEq)]
pub struct CampbellData {
    /// Rotor speeds `Ω_k`, rad/s, as given.
    pub speeds: Vec<f64>,
    /// `frequencies[j][k]` = `ω_j(Ω_k)`, rad/s, mode `j` (from 0) followed by shape.
    pub frequencies: Vec<Vec<f64>>,
    /// `mac[j][k]`: modal assurance criterion between mode `j`'s shape at `Ω_k` and at
    /// `Ω_{k−1}` (1 at the first speed and for modal blades, whose shapes do not change).
    pub mac: Vec<Vec<f64>>,
}

impl CampbellData {
    /// Number of modes.
    pub fn mode_count(&self) -> usize {
        self.frequencies.len()
    }

    /// Frequency ratios `ω_j(Ω_k)/Ω_k` of mode `j`, per rev (infinite at `Ω = 0`).
    ///
    /// # Panics
    /// If `j` is not a mode index.
    #[track_caller]
    pub fn frequency_ratios(&self, j: usize) -> Vec<f64> {
        self.frequencies[j]
            .iter()
            .zip(&self.speeds)
            .map(|(w, s)| w / s)
            .collect()
    }

    /// The `n/rev` line `ω = n Ω` at the speeds, rad/s.
    pub fn per_rev_line(&self, n: f64) -> Vec<f64> {
        self.speeds.iter().map(|s| n * s).collect()
    }

    /// Speeds (rad/s) at which mode `j` crosses the `n/rev` line, by linear interpolation of
    /// `ω_j − nΩ` between consecutive speeds (the resonance points of the Campbell diagram).
    ///
    /// # Panics
    /// If `j` is not a mode index.
    #[track_caller]
    pub fn crossings(&self, j: usize, n: f64) -> Vec<f64> {
        let g: Vec<f64> = self.frequencies[j]
            .iter()
            .zip(&self.speeds)
            .map(|(w, s)| w - n * s)
            .collect();
        let mut out = Vec::new();
        for k in 1..g.len() {
            let (a, b) = (g[k - 1], g[k]);
            if (a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0) {
                let t = a / (a - b);
                out.push(self.speeds[k - 1] + t * (self.speeds[k] - self.speeds[k - 1]));
            }
        }
        out
    }
}

/// Modal assurance criterion `MAC(a, b) = (aᵀb)² / ((aᵀa)(bᵀb))` of two shapes sampled at the
/// same stations; 0 when either is zero.
///
/// # Panics
/// If the lengths differ.
#[track_caller]
pub fn mac(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(
        a.len(),
        b.len(),
        "MAC of shapes with different station counts"
    );
    let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>();
    let (ab, aa, bb) = (dot(a, b), dot(a, a), dot(b, b));
    if aa > 0.0 && bb > 0.0 {
        ab * ab / (aa * bb)
    } else {
        0.0
    }
}

/// Assign each previous shape to a distinct current shape by MAC: repeatedly take the pair
/// with the highest MAC among the unassigned (greedy matching). Returns, for each previous
/// shape, the index of its current shape and the MAC. Needs at least as many current shapes
/// as previous ones.
///
/// # Panics
/// If there are fewer current shapes than previous ones, or the station counts differ.
#[track_caller]
pub fn track_by_mac(previous: &[Vec<f64>], current: &[Vec<f64>]) -> Vec<(usize, f64)> {
    assert!(
        current.len() >= previous.len(),
        "fewer current shapes than tracked ones"
    );
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(previous.len() * current.len());
    for (i, p) in previous.iter().enumerate() {
        for (j, c) in current.iter().enumerate() {
            pairs.push((mac(p, c), i, j));
        }
    }
    // Highest MAC first; ties broken by the lower frequency index.
    pairs.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.2.cmp(&y.2)));
    let mut out = vec![(usize::MAX, 0.0); previous.len()];
    let mut taken = vec![false; current.len()];
    for (m, i, j) in pairs {
        if out[i].0 == usize::MAX && !taken[j] {
            out[i] = (j, m);
            taken[j] = true;
        }
    }
    out
}

/// Campbell data of a blade at rotor speeds `speeds` (rad/s, each finite and ≥ 0, in the order
/// the modes are to be followed — usually increasing).
///
/// A structural blade is solved by one [`FemModel`] (assembled once; `K(Ω) = K_EI + Ω² K_T1`
/// per speed), with `mode_count + 2` candidates per speed; each tracked mode follows the
/// candidate whose shape (the nodal deflections) has the highest MAC with its shape at the
/// previous speed, so at a veering the curves are ordered by shape, not by frequency. At the
/// first speed the modes are taken in frequency order. A modal blade uses the Southwell form
/// `ω_j² = ω_NR,j² + K_j Ω²` (docs/model.md §1.3).
///
/// # Errors
/// [`BladeError::BadSpeed`] for a negative or non-finite speed (or none at all, reported as
/// `NaN`); otherwise as [`FemModel::new`] and [`FemModel::eigenpairs`].
pub fn campbell(blade: &Blade, speeds: &[f64]) -> Result<CampbellData, BladeError> {
    if speeds.is_empty() {
        return Err(BladeError::BadSpeed { value: f64::NAN });
    }
    if let Some(&bad) = speeds.iter().find(|s| !s.is_finite() || **s < 0.0) {
        return Err(BladeError::BadSpeed { value: bad });
    }
    let n = blade.mode_count();
    let mut frequencies = vec![Vec::with_capacity(speeds.len()); n];
    let mut macs = vec![Vec::with_capacity(speeds.len()); n];
    match blade.description() {
        Description::Modal(_) => {
            for &s in speeds {
                let modes = blade.modes_at(s)?;
                for (j, mode) in modes.modes.iter().enumerate() {
                    frequencies[j].push(mode.frequency);
                    macs[j].push(1.0);
                }
            }
        }
        Description::Structural => {
            let fem = FemModel::new(blade)?;
            let candidates = (n + EXTRA_CANDIDATES).min(fem.dofs());
            // Nodal deflections w_i: the even free dofs of a cantilever (w₁, w₁', w₂, …); a
            // hinged blade's first free dof is the root slope, so there they are the odd ones.
            let offset = fem.dofs() % 2;
            let deflections =
                |v: &[f64]| -> Vec<f64> { v.iter().skip(offset).step_by(2).copied().collect() };
            let mut previous: Vec<Vec<f64>> = Vec::new();
            for &s in speeds {
                let pairs = fem.eigenpairs(s, candidates)?;
                let shapes: Vec<Vec<f64>> = pairs.vectors.iter().map(|v| deflections(v)).collect();
                let assignment: Vec<(usize, f64)> = if previous.is_empty() {
                    (0..n).map(|j| (j, 1.0)).collect()
                } else {
                    track_by_mac(&previous, &shapes)
                };
                previous = assignment.iter().map(|&(c, _)| shapes[c].clone()).collect();
                for (j, &(c, m)) in assignment.iter().enumerate() {
                    frequencies[j].push(pairs.values[c].max(0.0).sqrt());
                    macs[j].push(m);
                }
            }
        }
    }
    Ok(CampbellData {
        speeds: speeds.to_vec(),
        frequencies,
        mac: macs,
    })
}

/// A Campbell sweep: `points` rotor speeds evenly spaced over `[0, top]` rad/s and the
/// `n/rev` lines `n = 1..=per_rev` searched for crossings (docs/model.md §1.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CampbellSpec {
    /// Highest rotor speed, rad/s.
    pub top: f64,
    /// Number of speeds from 0 to `top` (at least 2).
    pub points: usize,
    /// Highest `n/rev` line searched for crossings.
    pub per_rev: u32,
}

/// A resonance crossing `ω_j(Ω) = n Ω` at a positive speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// Mode index, from 0.
    pub mode: usize,
    /// The `n` of the `n/rev` line.
    pub per_rev: u32,
    /// Rotor speed of the crossing, rad/s.
    pub speed: f64,
}

impl Crossing {
    /// The frequency of the crossing, `ω = n Ω`, rad/s (on the `n/rev` line, so exact for the
    /// interpolated speed).
    pub fn frequency(&self) -> f64 {
        self.per_rev as f64 * self.speed
    }
}

/// The default margin about the operating speed inside which a crossing is a warning: ±10 %
/// of the operating speed, the common rotorcraft design rule of keeping the blade frequencies
/// clear of the `n/rev` lines over the normal range of rotor speed (docs/model.md §1.3).
pub const DEFAULT_CROSSING_MARGIN: f64 = 0.10;

/// A crossing that lies within the margin of the operating speed
/// ([`CampbellSweep::near_operating`], docs/model.md §1.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearCrossing {
    /// The crossing.
    pub crossing: Crossing,
    /// The operating speed `Ω_op`, rad/s.
    pub operating_speed: f64,
    /// `(Ω_c − Ω_op)/Ω_op`, a fraction (negative: the crossing is below the operating speed).
    pub offset: f64,
}

/// The frequencies of a [`CampbellSpec`] sweep and its crossings, mode by mode and `n` by `n`.
#[derive(Debug, Clone, PartialEq)]
pub struct CampbellSweep {
    /// The frequencies at the speeds.
    pub data: CampbellData,
    /// Crossings of the `1..=per_rev` lines at speeds above 0, ordered by mode then `n`.
    pub crossings: Vec<Crossing>,
}

impl CampbellSweep {
    /// The crossings whose speed `Ω_c` lies within `margin` of the operating speed `Ω_op`:
    /// `|Ω_c − Ω_op| ≤ margin · Ω_op` (`margin` a fraction, e.g. [`DEFAULT_CROSSING_MARGIN`]),
    /// in the order of [`CampbellSweep::crossings`] (docs/model.md §1.3). A crossing is found only
    /// inside the swept range, so a margin reaching above the sweep's top speed sees nothing
    /// there.
    ///
    /// # Panics
    /// If `operating_speed` is not finite and positive or `margin` is not finite and ≥ 0 (the
    /// callers check their inputs).
    #[track_caller]
    pub fn near_operating(&self, operating_speed: f64, margin: f64) -> Vec<NearCrossing> {
        assert!(
            operating_speed.is_finite() && operating_speed > 0.0,
            "operating speed {operating_speed} rad/s must be finite and positive"
        );
        assert!(
            margin.is_finite() && margin >= 0.0,
            "crossing margin {margin} must be finite and ≥ 0"
        );
        self.crossings
            .iter()
            .map(|&crossing| NearCrossing {
                crossing,
                operating_speed,
                offset: (crossing.speed - operating_speed) / operating_speed,
            })
            .filter(|c| c.offset.abs() <= margin)
            .collect()
    }
}

impl CampbellSpec {
    /// The speeds `Ω_i = top · i/(points − 1)`, rad/s.
    pub fn speeds(&self) -> Vec<f64> {
        (0..self.points)
            .map(|i| self.top * i as f64 / (self.points.max(2) - 1) as f64)
            .collect()
    }

    /// Sweep `blade` over the speeds and find the crossings ([`CampbellData::crossings`]).
    ///
    /// # Errors
    /// As [`campbell()`].
    pub fn run(&self, blade: &Blade) -> Result<CampbellSweep, BladeError> {
        let data = campbell(blade, &self.speeds())?;
        let mut crossings = Vec::new();
        for mode in 0..data.mode_count() {
            for n in 1..=self.per_rev {
                crossings.extend(
                    data.crossings(mode, n as f64)
                        .into_iter()
                        .filter(|&s| s > 0.0)
                        .map(|speed| Crossing {
                            mode,
                            per_rev: n,
                            speed,
                        }),
                );
            }
        }
        Ok(CampbellSweep { data, crossings })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Config;
    use approx::assert_relative_eq;

    #[test]
    fn mac_is_one_for_parallel_and_zero_for_orthogonal_shapes() {
        assert_relative_eq!(
            mac(&[1.0, 2.0, 3.0], &[-2.0, -4.0, -6.0]),
            1.0,
            epsilon = 1e-15
        );
        assert_relative_eq!(mac(&[1.0, 0.0], &[0.0, 3.0]), 0.0);
        assert_relative_eq!(mac(&[0.0, 0.0], &[0.0, 3.0]), 0.0);
    }

    /// Two modes that swap frequency order between speeds (a crossing/veering) keep their
    /// identities: the assignment follows the shapes.
    #[test]
    fn tracking_follows_shapes_not_frequency_order() {
        let bending = vec![0.1, 0.4, 1.0];
        let torsion_like = vec![1.0, -0.5, 0.2];
        let third = vec![0.3, -1.0, 0.8];
        let previous = vec![bending.clone(), torsion_like.clone()];
        // At the new speed the frequency order is (torsion-like, third, bending-ish).
        let current = vec![
            torsion_like.iter().map(|v| v * 1.01).collect(),
            third,
            vec![0.12, 0.41, 0.98],
        ];
        let a = track_by_mac(&previous, &current);
        assert_eq!(a[0].0, 2);
        assert_eq!(a[1].0, 0);
        assert!(a[0].1 > 0.99 && a[1].1 > 0.999);
    }

    /// The sweep with one FEM plan equals separate solves, and the Southwell-form crossing of a
    /// modal blade's mode 2 with 3/rev is `Ω = ω_NR/√(9 − K)`.
    #[test]
    fn campbell_matches_pointwise_solves_and_analytic_crossings() {
        let setup = Config::preset("bittanti-lovera").unwrap().check().unwrap();
        let speeds: Vec<f64> = (0..=12).map(|k| 3.0 * k as f64).collect();
        let data = campbell(&setup.blade, &speeds).unwrap();
        assert_eq!(data.mode_count(), 4);
        for (k, &s) in speeds.iter().enumerate() {
            let modes = setup.blade.modes_at(s).unwrap();
            for j in 0..4 {
                assert_relative_eq!(
                    data.frequencies[j][k],
                    modes.modes[j].frequency,
                    max_relative = 1e-10,
                    // The hinged flap mode at rest: ω = √λ with λ at rounding level.
                    epsilon = 1e-4
                );
                assert!(data.mac[j][k] > 0.9);
            }
        }
        assert_relative_eq!(data.per_rev_line(2.0)[3], 18.0);
        let prdl = Config::preset("prdl").unwrap().check().unwrap();
        let speeds: Vec<f64> = (0..=300).map(|k| k as f64 * 0.5).collect();
        let d = campbell(&prdl.blade, &speeds).unwrap();
        let w_nr = 15.62 * 2.0 * std::f64::consts::PI;
        let exact = w_nr / (9.0f64 - 8.13).sqrt();
        let found = d.crossings(1, 3.0);
        assert_eq!(found.len(), 1);
        // Linear interpolation of a smooth curve on a 0.5 rad/s grid.
        assert_relative_eq!(found[0], exact, max_relative = 1e-4);
        assert!(matches!(
            campbell(&prdl.blade, &[1.0, -2.0]),
            Err(BladeError::BadSpeed { value }) if value < 0.0
        ));
    }
    /// Campbell data built from the closed form `ω² = ω₀² + K Ω²` of a rotating blade
    /// (docs/model.md §1.3), whose crossing with `n/rev` is `Ω* = ω₀/√(n² − K)`. Linear
    /// interpolation of `g = ω − nΩ` over a step `h` errs by at most `h² max|g''|/8` in `g`,
    /// hence by at most `h² max|g''| / (8 min|g'|)` in speed; with `g'' = K ω₀²/ω³ ≤ K/ω₀` and
    /// `|g'| = n − KΩ/ω ≥ n − √K`, the bound is `h² K / (8 ω₀ (n − √K))`.
    fn southwell_data(w0: f64, k: f64, h: f64, points: usize) -> CampbellData {
        let speeds: Vec<f64> = (0..points).map(|i| h * i as f64).collect();
        let f = speeds
            .iter()
            .map(|s| (w0 * w0 + k * s * s).sqrt())
            .collect();
        CampbellData {
            mac: vec![vec![1.0; points]],
            frequencies: vec![f],
            speeds,
        }
    }

    #[test]
    fn interpolated_crossings_are_within_the_bound_of_the_closed_form() {
        let (w0, k, h) = (20.0, 1.2, 2.0);
        let data = southwell_data(w0, k, h, 31);
        let mut errors = Vec::new();
        for n in 2..=6u32 {
            let nf = n as f64;
            let exact = w0 / (nf * nf - k).sqrt();
            let found = data.crossings(0, nf);
            assert_eq!(found.len(), 1, "{n}/rev: {found:?}");
            let bound = h * h * k / (8.0 * w0 * (nf - k.sqrt()));
            let err = (found[0] - exact).abs();
            assert!(err <= bound, "{n}/rev: error {err} above the bound {bound}");
            errors.push(err);
        }
        // The grid is coarse enough that interpolation is not exact: the test sees the error.
        assert!(errors.iter().any(|&e| e > 1e-4), "{errors:?}");
        // Halving the step: the error stays within the bound, four times tighter.
        let fine = southwell_data(w0, k, h / 2.0, 61).crossings(0, 3.0)[0];
        let exact = w0 / (9.0 - k).sqrt();
        let bound = (h / 2.0).powi(2) * k / (8.0 * w0 * (3.0 - k.sqrt()));
        assert!((fine - exact).abs() <= bound, "{fine} against {exact}");
    }

    /// The crossing of 3/rev at `Ω* = ω₀/√(9 − K)` is reported against an operating speed set
    /// 7.7 % above it, with the offset `(Ω* − Ω_op)/Ω_op` to the interpolation bound; outside
    /// a 5 % margin it is not, and the 2/rev and 4/rev crossings are far from it.
    #[test]
    fn a_crossing_near_the_operating_speed_is_found_with_its_offset() {
        let (w0, k, h) = (20.0, 1.2, 0.25);
        let sweep = CampbellSweep {
            crossings: (1..=6)
                .flat_map(|n| {
                    let data = southwell_data(w0, k, h, 121);
                    let c = data.crossings(0, n as f64);
                    c.into_iter().map(move |speed| Crossing {
                        mode: 0,
                        per_rev: n,
                        speed,
                    })
                })
                .collect(),
            data: southwell_data(w0, k, h, 121),
        };
        let exact = w0 / (9.0 - k).sqrt();
        let op = exact / (1.0 - 0.077);
        let near = sweep.near_operating(op, DEFAULT_CROSSING_MARGIN);
        assert_eq!(near.len(), 1, "{near:?}");
        assert_eq!(near[0].crossing.per_rev, 3);
        let bound = h * h * k / (8.0 * w0 * (3.0 - k.sqrt())) / op;
        assert!((near[0].offset + 0.077).abs() <= bound, "{near:?}");
        assert_relative_eq!(near[0].crossing.frequency(), 3.0 * near[0].crossing.speed);
        assert!(sweep.near_operating(op, 0.05).is_empty());
    }

    /// The sweep's crossing of the PRDL blade's mode 2 with 3/rev is the Southwell-form
    /// `Ω = ω_NR/√(9 − K)` (docs/model.md §1.3), and it starts at 0 and ends at `top`.
    #[test]
    fn sweep_finds_the_analytic_southwell_crossing() {
        let prdl = Config::preset("prdl").unwrap().check().unwrap();
        let spec = CampbellSpec {
            top: 150.0,
            points: 301,
            per_rev: 3,
        };
        let speeds = spec.speeds();
        assert_eq!((speeds[0], speeds[300]), (0.0, 150.0));
        let sweep = spec.run(&prdl.blade).unwrap();
        let w_nr = 15.62 * 2.0 * std::f64::consts::PI;
        let exact = w_nr / (9.0f64 - 8.13).sqrt();
        let c: Vec<&Crossing> = sweep
            .crossings
            .iter()
            .filter(|c| c.mode == 1 && c.per_rev == 3)
            .collect();
        assert_eq!(c.len(), 1);
        assert_relative_eq!(c[0].speed, exact, max_relative = 1e-4);
        assert!(sweep.crossings.iter().all(|c| c.speed > 0.0));
    }
}
