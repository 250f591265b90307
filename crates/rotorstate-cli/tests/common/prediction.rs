//! The frequency-domain prediction of the inverse filter's estimation error, shared by the CLI
//! tests that check `estimate` against a simulation's truth (`estimators.rs`, `chain.rs`).

use num_complex::Complex64;
use rotorstate::blade::BladeModes;
use rotorstate::estimate::InverseFilter;
use rotorstate::record::Record;
use rotorstate::sensor::SensorArray;

/// The K = 1 inverse filter `estimate` designs by default (error bound 0.05 on the magnitude at
/// harmonics 1..8) on the configuration embedded in a simulated record, for the sensor at
/// `x_over_r`, with what the predictions need beside it.
struct Design {
    /// Rotor speed Ω, rad/s.
    omega: f64,
    modes: BladeModes,
    /// The one sensor's row `D_1j(s)` of the sensitivity matrix, every mode j.
    array: SensorArray,
    filter: InverseFilter,
    /// Sample rate, Hz.
    fs: f64,
}

fn design(sim: &Record, x_over_r: f64) -> Design {
    use rotorstate::estimate::{AlphaSpec, ErrorMetric, InverseFilterSpec};
    use rotorstate::scenario::Config;
    let setup = Config::from_toml(sim.metadata.get("rotorstate.config").unwrap())
        .unwrap()
        .check()
        .unwrap();
    let omega = setup.rotor.speed();
    let modes = setup.blade.modes_at(omega).unwrap();
    let x = x_over_r * setup.rotor.radius();
    let array = SensorArray::new(&modes, &[x]).unwrap();
    let fs = 1.0 / sim.sample_time().unwrap();
    let spec = InverseFilterSpec::new(
        1,
        vec![x],
        AlphaSpec::ErrorBound {
            bound: 0.05,
            metric: ErrorMetric::Magnitude,
        },
        8,
        fs,
    );
    let filter = spec.design(&modes).unwrap();
    Design {
        omega,
        modes,
        array,
        filter,
        fs,
    }
}

/// The DFT of `x` at `n` cycles per revolution over the samples `window`, at angle `n ψ` of the
/// rotor azimuth `psi` (rad). The window spans whole revolutions to within a sample, so a
/// periodic input's lines do not leak into each other; the window's mean is removed first,
/// as the operating point (a collective of 0.14 rad under lines of 0.009 rad) would leak
/// through that last part-sample by percents.
#[allow(dead_code)] // chain.rs only; estimators.rs includes this file too
pub fn line(x: &[f64], psi: &[f64], n: usize, window: std::ops::Range<usize>) -> Complex64 {
    let mean = x[window.clone()].iter().sum::<f64>() / window.len() as f64;
    window
        .map(|i| (x[i] - mean) * Complex64::from_polar(1.0, -(n as f64) * psi[i]))
        .sum()
}

/// The frequency response at `n`/rev, n in `lines`, from blade 1's pitch to the K = 1 inverse
/// filter's flap estimate from the sensor at `x_over_r`, predicted from the simulated truth:
/// each mode's empirical transfer function `G_j(n) = Q_j(n)/Θ(n)` (DFT ratio over the steady
/// whole revolutions `window`), through the sensor and the digital filter actually run,
/// `P(n) = F_d(e^{jnΩT}) Σ_j D_1j(jnΩ) G_j(n)` — the flap's own response with the filter's
/// approximation error and the spillover of the other modes (docs/model.md §3.2). Also returns
/// the truth's own `G_1(n)`.
#[allow(dead_code)] // chain.rs only
pub fn predicted_line_response(
    sim: &Record,
    x_over_r: f64,
    lines: &[usize],
    window: std::ops::Range<usize>,
) -> (Vec<Complex64>, Vec<Complex64>) {
    let Design {
        omega,
        modes,
        array,
        filter,
        ..
    } = design(sim, x_over_r);
    let psi = sim.column("azimuth_rad").unwrap();
    let pitch = sim.column("b1_pitch_rad").unwrap();
    let mut predicted = Vec::new();
    let mut flap = Vec::new();
    for &n in lines {
        let theta = line(pitch, psi, n, window.clone());
        let g: Vec<Complex64> = (1..=modes.count())
            .map(|j| {
                let q = sim.column(&format!("b1_q{j}")).unwrap();
                line(q, psi, n, window.clone()) / theta
            })
            .collect();
        let w = n as f64 * omega;
        let f = filter.discrete_response(w)[(0, 0)];
        let d = array.polynomial_matrix(Complex64::new(0.0, w), 0..modes.count());
        predicted.push(
            f * (0..modes.count())
                .map(|j| d[(0, j)] * g[j])
                .sum::<Complex64>(),
        );
        flap.push(g[0]);
    }
    (predicted, flap)
}

/// The steady-state rms error of blade 1's K = 1 inverse-filter estimate of the flap from the
/// sensor at `x_over_r`, predicted in the frequency domain from the simulated truth's harmonics
/// `0..=h` — the derivation of `estimators.rs`: in periodic steady state the error at harmonic
/// n is `e_n = (F_d D_1 − 1) q_{1,n} + F_d D_S q_{S,n}` (approximation plus spillover, docs/model.md
/// §3.2) with the digital filter actually run; rms `√(e_0² + ½ Σ |e_n|²)`. Also returns the ℓ1
/// norm of the filter's impulse response from acceleration to q (s²/m), which bounds what the
/// quantisation of the acceleration can add to any sample of the estimate.
pub fn predicted_error(sim: &Record, x_over_r: f64, h: usize) -> (f64, f64) {
    use rotorstate::estimate::{estimate_batch, fit_harmonics};
    let Design {
        omega,
        modes,
        array,
        mut filter,
        fs,
    } = design(sim, x_over_r);
    let psi = sim.column("azimuth_rad").unwrap();
    let half = psi.len() / 2;
    let q: Vec<Vec<Complex64>> = (1..=modes.count())
        .map(|j| {
            fit_harmonics(
                &sim.column(&format!("b1_q{j}")).unwrap()[half..],
                &psi[half..],
                h,
            )
        })
        .collect();
    let mut power = 0.0;
    for n in 0..=h {
        let w = n as f64 * omega;
        let f = filter.discrete_response(w);
        let d = array.polynomial_matrix(Complex64::new(0.0, w), 0..modes.count());
        let mut e = -q[0][n];
        for (j, qj) in q.iter().enumerate() {
            e += f[(0, 0)] * d[(0, j)] * qj[n];
        }
        power += if n == 0 {
            e.norm_sqr()
        } else {
            0.5 * e.norm_sqr()
        };
    }
    // The impulse response over 10 s: the slowest pole decays as e^{−α t}, α ≈ 2.3 rad/s.
    let n = (10.0 * fs) as usize;
    let mut impulse = vec![0.0; n];
    impulse[0] = 1.0;
    let response = estimate_batch(&mut filter, &[&impulse], &vec![0.0; n]);
    let l1: f64 = response.position[0].iter().map(|v| v.abs()).sum();
    (power.sqrt(), l1)
}
