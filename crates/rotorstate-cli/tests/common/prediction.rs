//! The frequency-domain prediction of the inverse filter's estimation error, shared by the CLI
//! tests that check `estimate` against a simulation's truth (`estimators.rs`, `chain.rs`).

use num_complex::Complex64;
use rotorstate::record::Record;

/// The steady-state rms error of blade 1's K = 1 inverse-filter estimate of the flap from the
/// sensor at `x_over_r`, predicted in the frequency domain from the simulated truth's harmonics
/// `0..=h` — the derivation of `estimators.rs`: in periodic steady state the error at harmonic
/// n is `e_n = (F_d D_1 − 1) q_{1,n} + F_d D_S q_{S,n}` (approximation plus spillover, docs/model.md
/// §3.2) with the digital filter actually run; rms `√(e_0² + ½ Σ |e_n|²)`. Also returns the ℓ1
/// norm of the filter's impulse response from acceleration to q (s²/m), which bounds what the
/// quantisation of the acceleration can add to any sample of the estimate.
pub fn predicted_error(sim: &Record, x_over_r: f64, h: usize) -> (f64, f64) {
    use rotorstate::estimate::{
        estimate_batch, fit_harmonics, AlphaSpec, ErrorMetric, InverseFilterSpec,
    };
    use rotorstate::scenario::Config;
    use rotorstate::sensor::SensorArray;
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
    let mut filter = spec.design(&modes).unwrap();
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
