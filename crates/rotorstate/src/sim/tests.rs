#![allow(clippy::needless_range_loop)]
//! Checks of the simulator against independent references: the closed-form rigid-flap results
//! of docs/model.md §5, a reference integrator of the closed-form forward-flight flap equation,
//! analytic free vibration, and the symmetry of identical blades.

use approx::assert_relative_eq;

use super::*;
use crate::rotor::to_multiblade;
use crate::scenario::{Config, Setup};
use crate::testing::zip_eq;

/// A rigid-flap rotor: e = r0 = 0, uniform blade, no twist (docs/model.md §5's check case).
/// γ = ρacR⁴/I_b with I_b = mR³/3: 1.2 · 5.7 · 0.47 · 625 / 250 = 8.0370.
fn rigid_rotor(extra: &str) -> Setup {
    let text = format!(
        r#"
[rotor]
blades = 3
radius = 5.0
hinge_offset = 0.0
chord = 0.47
lift_slope = 5.7
twist = 0.0
speed = 30.0
[air]
density = 1.2
[blade]
root = "hinged"
mass_per_length = 6.0
{extra}
"#
    );
    // Sections the caller did not give get a plain rigid flap and hover at λ = 0.05.
    let mut text = text;
    if !text.contains("[[blade.shape]]") {
        text.push_str("[[blade.shape]]\nrigid = true\n");
    }
    if !text.contains("[flight]") {
        text.push_str("[flight]\ncollective = \"8 deg\"\ninflow = 0.05\n");
    }
    Config::from_toml(&text).unwrap().check().unwrap()
}

fn lock_number(setup: &Setup) -> f64 {
    let r = setup.rotor.radius();
    setup.air_density * setup.rotor.lift_slope() * setup.rotor.chord() * r.powi(4)
        / setup.blade.flap_inertia()
}

pub(super) fn run(setup: &Setup) -> MemorySink {
    let mut sim = Simulation::new(setup).unwrap();
    let mut sink = MemorySink::new(sim.columns());
    sim.run(&mut sink, &mut |_| {}).unwrap();
    sink
}

/// Relative tolerance of the closed-form steady results: quadrature is exact for these
/// polynomial integrands and RK4 at ω h = 0.03 is accurate to ~1e-10.
const CLOSED_FORM_TOLERANCE: f64 = 1e-8;

#[test]
fn hover_coning_matches_the_closed_form() {
    // β_0 = (γ/ν²)(θ_0/8 − λ/6), from rest after 12 revolutions, and the periodic start itself.
    for extra in [
        "",
        "[[blade.shape]]\nrigid = true\nnonrotating_frequency = 12.0\n",
    ] {
        let setup = rigid_rotor(&format!(
            "[simulation]\nduration = 2.5\n[initial]\nfrom = \"rest\"\n{extra}"
        ));
        let gamma = lock_number(&setup);
        assert_relative_eq!(gamma, 8.037, max_relative = 1e-4);
        let modes = setup.blade.modes_at(30.0).unwrap();
        let nu2 = modes.frequency_ratio(0).powi(2);
        let theta0 = 8f64.to_radians();
        let beta0 = gamma / nu2 * (theta0 / 8.0 - 0.05 / 6.0);
        let sink = run(&setup);
        let q = sink.column("b2_q1").unwrap();
        assert_relative_eq!(
            *q.last().unwrap(),
            beta0,
            max_relative = CLOSED_FORM_TOLERANCE
        );
        let periodic = Simulation::new(&rigid_rotor(extra)).unwrap();
        assert_relative_eq!(
            periodic.start()[0],
            beta0,
            max_relative = CLOSED_FORM_TOLERANCE
        );
    }
}

/// Least-squares fit of `y ≈ c0 + a cos(wt) + b sin(wt)`: returns `(a, b)`.
fn fit_sinusoid(t: &[f64], y: &[f64], w: f64) -> (f64, f64) {
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut aty = nalgebra::Vector3::<f64>::zeros();
    for (&ti, &yi) in zip_eq(t, y) {
        let row = nalgebra::Vector3::new(1.0, (w * ti).cos(), (w * ti).sin());
        ata += row * row.transpose();
        aty += row * yi;
    }
    let c = ata.lu().solve(&aty).unwrap();
    (c[1], c[2])
}

#[test]
fn hover_flap_response_to_collective_matches_the_transfer_function() {
    // β/θ = (γ/8)/(s̄² + (γ/8)s̄ + ν²) at s̄ = i ω̄, for θ_0 + A cos(ω̄ψ) on the swashplate.
    let amplitude = 0.01;
    for wbar in [0.3, 0.9, 1.0, 2.0, 3.7] {
        let setup = rigid_rotor(&format!(
            "[simulation]\nduration = 5.0\nrate = 2000\n[[pitch]]\nkind = \"harmonic\"\ntarget = \"collective\"\namplitude = {amplitude}\nper_rev = {wbar}\n"
        ));
        let gamma = lock_number(&setup);
        let nu2 = setup
            .blade
            .modes_at(30.0)
            .unwrap()
            .frequency_ratio(0)
            .powi(2);
        let h = num_complex::Complex64::new(gamma / 8.0, 0.0)
            / num_complex::Complex64::new(nu2 - wbar * wbar, gamma / 8.0 * wbar);
        let sink = run(&setup);
        let t = sink.column("time_s").unwrap();
        let q = sink.column("b1_q1").unwrap();
        // Drop 12 revolutions of transient (it decays as e^(−γψ/16)): e^(−0.5·75) ≈ 1e-16.
        let skip = t
            .iter()
            .position(|&x| x * 30.0 > 12.0 * std::f64::consts::TAU)
            .unwrap();
        let (a, b) = fit_sinusoid(&t[skip..], &q[skip..], wbar * 30.0);
        // β = Re(H A e^{iω̄ψ}) = A(Re H cos − Im H sin).
        let got = num_complex::Complex64::new(a, -b) / amplitude;
        // Amplitude and phase within 0.5% (the issue's bound); we see agreement to ~1e-7.
        assert_relative_eq!(got.norm(), h.norm(), max_relative = 5e-3);
        assert_relative_eq!(got.arg(), h.arg(), max_relative = 5e-3);
        assert_relative_eq!(got.norm(), h.norm(), max_relative = 1e-6);
        assert_relative_eq!(got.arg(), h.arg(), epsilon = 1e-6);
    }
}

/// The closed-form rigid-flap equation of docs/model.md §5 in ψ, integrated by a small RK4 of its own.
fn closed_form_flap(
    gamma: f64,
    nu2: f64,
    mu: f64,
    lambda: f64,
    controls: [f64; 3],
    psi_end: f64,
    steps: usize,
) -> Vec<(f64, f64)> {
    let g8 = gamma / 8.0;
    let f = |psi: f64, y: [f64; 2]| -> [f64; 2] {
        let (s, c) = psi.sin_cos();
        let theta = controls[0] + controls[1] * c + controls[2] * s;
        let damping = g8 * (1.0 + 4.0 / 3.0 * mu * s);
        let stiffness = nu2 + g8 * (4.0 / 3.0 * mu * c + mu * mu * (2.0 * psi).sin());
        let forcing = g8
            * ((1.0 + 8.0 / 3.0 * mu * s + 2.0 * mu * mu * s * s) * theta
                - (4.0 / 3.0 * lambda + 2.0 * lambda * mu * s));
        [y[1], forcing - damping * y[1] - stiffness * y[0]]
    };
    let h = psi_end / steps as f64;
    let mut y = [0.0, 0.0];
    let mut out = vec![(0.0, 0.0)];
    for i in 0..steps {
        let p = i as f64 * h;
        let k1 = f(p, y);
        let k2 = f(
            p + h / 2.0,
            [y[0] + h / 2.0 * k1[0], y[1] + h / 2.0 * k1[1]],
        );
        let k3 = f(
            p + h / 2.0,
            [y[0] + h / 2.0 * k2[0], y[1] + h / 2.0 * k2[1]],
        );
        let k4 = f(p + h, [y[0] + h * k3[0], y[1] + h * k3[1]]);
        for d in 0..2 {
            y[d] += h / 6.0 * (k1[d] + 2.0 * k2[d] + 2.0 * k3[d] + k4[d]);
        }
        out.push((p + h, y[0]));
    }
    out
}

#[test]
fn forward_flight_flap_matches_the_closed_form_equation_at_mu_0_3() {
    // From rest, with collective and both cyclics, 3 revolutions. Reverse flow (r < 0.3R on the
    // retreating side) is kept quasi-steady by both, as the closed form assumes.
    let controls = [8f64.to_radians(), 1.5f64.to_radians(), -3f64.to_radians()];
    let (mu, lambda) = (0.3, 0.04);
    let setup = rigid_rotor(&format!(
        "[flight]\nadvance_ratio = {mu}\ncollective = {}\ncyclic_cos = {}\ncyclic_sin = {}\ninflow = {lambda}\n\
         [simulation]\nduration = 0.6\nrate = 1500\nsubsteps = 4\n[initial]\nfrom = \"rest\"\n",
        controls[0], controls[1], controls[2]
    ));
    let gamma = lock_number(&setup);
    let nu2 = setup
        .blade
        .modes_at(30.0)
        .unwrap()
        .frequency_ratio(0)
        .powi(2);
    // Reference step 4e-4 rad: 50 steps per output sample (ψ = 0.02 rad apart).
    let reference = closed_form_flap(gamma, nu2, mu, lambda, controls, 18.0, 45_000);
    let sink = run(&setup);
    let t = sink.column("time_s").unwrap();
    let q = sink.column("b1_q1").unwrap();
    let step = reference[1].0;
    let mut worst = 0.0f64;
    for (ti, qi) in zip_eq(&t, &q) {
        let psi = 30.0 * ti;
        let i = (psi / step).round() as usize;
        assert!((reference[i].0 - psi).abs() < 1e-9, "reference grid");
        worst = worst.max((reference[i].1 - qi).abs());
    }
    let peak = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak > 0.05, "flapping {peak} rad too small to test");
    assert!(worst < 1e-6, "largest difference {worst} rad");
}

fn vacuum_two_mode_blade(rate: f64, substeps: usize, duration: f64) -> Setup {
    // Two undamped modes, air density 1e-12: free vibration from q = (0.01, 0.002).
    let text = format!(
        r#"
[rotor]
blades = 2
radius = 5.0
hinge_offset = 0.2
chord = 0.3
speed = 30.0
[air]
density = 1e-12
[blade]
root = "cantilever"
mass_per_length = 6.0
[[blade.shape]]
coefficients = [1.0]
nonrotating_frequency = "3 Hz"
southwell = 1.2
[[blade.shape]]
coefficients = [-2.0, 3.0]
nonrotating_frequency = "20 Hz"
southwell = 6.0
[flight]
collective = 0.0
inflow = 0.0
[simulation]
rate = {rate}
substeps = {substeps}
duration = {duration}
[initial]
from = "rest"
q = [0.01, 0.002]
"#
    );
    Config::from_toml(&text).unwrap().check().unwrap()
}

#[test]
fn rk4_converges_at_fourth_order_and_heun_at_second_on_free_vibration() {
    let error = |substeps: usize, heun: bool| -> f64 {
        let mut setup = vacuum_two_mode_blade(200.0, substeps, 1.0);
        if heun {
            setup.simulation.integrator = Integrator::Heun;
        }
        let w = setup.blade.modes_at(30.0).unwrap();
        let (w1, w2) = (w.modes[0].frequency, w.modes[1].frequency);
        let sink = run(&setup);
        let t = sink.column("time_s").unwrap();
        let q1 = sink.column("b1_q1").unwrap();
        let q2 = sink.column("b1_q2").unwrap();
        zip_eq(&t, zip_eq(&q1, &q2))
            .map(|(t, (a, b))| {
                ((a - 0.01 * (w1 * t).cos()).abs()).max((b - 0.002 * (w2 * t).cos()).abs())
            })
            .fold(0.0, f64::max)
    };
    // ω_2 h = 0.66 / substeps; halving h divides the error by 2^order.
    let (e1, e2) = (error(3, false), error(6, false));
    let order = (e1 / e2).log2();
    assert!(
        (3.8..4.3).contains(&order),
        "RK4 order {order} ({e1:e}, {e2:e})"
    );
    let (e1, e2) = (error(6, true), error(12, true));
    let order = (e1 / e2).log2();
    assert!((1.8..2.3).contains(&order), "Heun order {order}");
}

#[test]
fn undamped_modes_keep_their_energy() {
    // In vacuum each undamped mode's energy ½M(q̇² + ω²q²) is multiplied by exactly |R(iωh)|²
    // per RK4 step, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 (the map is a rotation-scaling in
    // (ωq, q̇)); nothing else may change it. At 4 kHz the total change is below 1e-5.
    for (rate, bound) in [(1000.0, 3e-3), (4000.0, 1e-5)] {
        let setup = vacuum_two_mode_blade(rate, 1, 10.0);
        let modes = setup.blade.modes_at(30.0).unwrap();
        let sink = run(&setup);
        let steps = (sink.rows() - 1) as i32;
        for j in 0..2 {
            let w = modes.modes[j].frequency;
            let q = sink.column(&format!("b1_q{}", j + 1)).unwrap();
            let qd = sink.column(&format!("b1_qd{}", j + 1)).unwrap();
            let energy = |i: usize| 0.5 * (qd[i] * qd[i] + (w * q[i]).powi(2));
            let ratio = energy(q.len() - 1) / energy(0);
            let z = num_complex::Complex64::new(0.0, w / rate);
            let r = 1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0;
            assert_relative_eq!(ratio, r.norm_sqr().powi(steps), max_relative = 1e-8);
            assert!(
                (1.0 - ratio).abs() < bound,
                "mode {} energy ratio {ratio}",
                j + 1
            );
        }
    }
}

/// DFT magnitude of `x` at harmonic `n` over a whole number of revolutions.
fn harmonic(x: &[f64], psi: &[f64], n: f64) -> f64 {
    let (mut c, mut s) = (0.0, 0.0);
    for (v, p) in zip_eq(x, psi) {
        c += v * (n * p).cos();
        s += v * (n * p).sin();
    }
    2.0 * (c * c + s * s).sqrt() / x.len() as f64
}

#[test]
fn identical_blades_pass_only_multiples_of_b_per_rev_to_the_hub_and_steady_mbc_is_constant() {
    // prdl preset: 3 hingeless blades, 2 modes, at μ = 0.3; 300 samples per revolution.
    let rev_hz = 4.05;
    let setup = Config::preset_with_overrides(
        "prdl",
        &[
            format!("simulation.rate={}", 300.0 * rev_hz),
            "simulation.duration=4.938271604938271".into(),
            "flight.advance_ratio=0.3".into(),
        ],
    )
    .unwrap()
    .check()
    .unwrap();
    let sink = run(&setup);
    let fz = sink.column("hub_fz_n").unwrap();
    let t = sink.column("time_s").unwrap();
    // The last 10 revolutions (3000 samples, the final sample excluded).
    let n = fz.len();
    let (a, b) = (n - 1 - 3000, n - 1);
    let psi: Vec<f64> = t[a..b]
        .iter()
        .map(|t| std::f64::consts::TAU * rev_hz * t)
        .collect();
    let f3 = harmonic(&fz[a..b], &psi, 3.0);
    assert!(
        f3 > 1e-3 * harmonic(&fz[a..b], &psi, 0.0),
        "3/rev too small to test"
    );
    for h in [1.0, 2.0, 4.0, 5.0, 7.0, 8.0] {
        let fh = harmonic(&fz[a..b], &psi, h);
        assert!(fh < 1e-9 * f3, "{h}/rev of F_z: {fh:e} vs 3/rev {f3:e}");
    }
    // Forward flight: multiblade coordinates are periodic at b/rev only (blade 2/rev and 4/rev
    // flapping appear in the fixed frame at 3/rev).
    let q: Vec<Vec<f64>> = (1..=3)
        .map(|k| sink.column(&format!("b{k}_q1")).unwrap())
        .collect();
    let mut mbc = vec![[0.0; 3]; b - a];
    for i in a..b {
        to_multiblade(&[q[0][i], q[1][i], q[2][i]], psi[i - a], &mut mbc[i - a]);
    }
    for c in 0..3 {
        let series: Vec<f64> = mbc.iter().map(|m| m[c]).collect();
        let scale = harmonic(&series, &psi, 0.0);
        for h in [1.0, 2.0, 4.0] {
            assert!(
                harmonic(&series, &psi, h) < 1e-9 * scale,
                "MBC {c} at {h}/rev"
            );
        }
    }
    // Hover with cyclic: the blade response is exactly 1/rev, so coning and cyclic are constant.
    let setup = Config::preset_with_overrides(
        "prdl",
        &[
            "flight.advance_ratio=0.0".into(),
            "flight.cyclic_cos=0.02".into(),
            "flight.cyclic_sin=-0.03".into(),
            "simulation.duration=1.0".into(),
        ],
    )
    .unwrap()
    .check()
    .unwrap();
    let sink = run(&setup);
    let az = sink.column("azimuth_rad").unwrap();
    let q: Vec<Vec<f64>> = (1..=3)
        .map(|k| sink.column(&format!("b{k}_q1")).unwrap())
        .collect();
    let mut first = [0.0; 3];
    to_multiblade(&[q[0][0], q[1][0], q[2][0]], az[0], &mut first);
    assert!(
        first[1].abs() > 1e-3 && first[2].abs() > 1e-3,
        "cyclic flapping {first:?}"
    );
    for i in 0..az.len() {
        let mut m = [0.0; 3];
        to_multiblade(&[q[0][i], q[1][i], q[2][i]], az[i], &mut m);
        for c in 0..3 {
            assert_relative_eq!(m[c], first[c], epsilon = 1e-9 * first[0].abs());
        }
    }
}

#[test]
fn momentum_inflow_and_trim_satisfy_their_equations() {
    // Hover with momentum inflow: λ² = C_T/2 at the periodic thrust.
    let setup = rigid_rotor("[flight]\ncollective = \"8 deg\"\ninflow = \"momentum\"\n");
    let sim = Simulation::new(&setup).unwrap();
    let s = sim.steady();
    assert_relative_eq!(
        s.inflow * s.inflow,
        s.thrust_coefficient / 2.0,
        max_relative = 1e-9
    );
    // Rigid flap, e = 0, no twist: C_T = (σa/2)(θ_0/3 − λ/2) (blade element theory).
    let sigma = setup.rotor.solidity();
    let bet = sigma * 5.7 / 2.0 * (8f64.to_radians() / 3.0 - s.inflow / 2.0);
    assert_relative_eq!(s.thrust_coefficient, bet, max_relative = 1e-9);
    // Trim at μ = 0.2 to C_T = 0.006 with zero 1/rev flapping.
    let setup = rigid_rotor(
        "[flight]\nadvance_ratio = 0.2\nshaft_tilt = \"4 deg\"\nthrust_coefficient = 0.006\ninflow = \"momentum\"\n",
    );
    let sim = Simulation::new(&setup).unwrap();
    let s = sim.steady();
    assert_relative_eq!(s.thrust_coefficient, 0.006, max_relative = 1e-9);
    assert!(s.first_harmonic[0].abs() < 1e-10 && s.first_harmonic[1].abs() < 1e-10);
    let expected = crate::rotor::glauert_inflow(0.006, 0.2, 4f64.to_radians()).unwrap();
    assert_relative_eq!(s.inflow, expected, max_relative = 1e-12);
    // Forward flight needs forward (negative, θ_1s) longitudinal cyclic to cancel the advancing
    // side's lift.
    assert!(s.controls[2] < 0.0, "θ_1s = {}", s.controls[2]);
}

#[test]
fn hub_shear_is_lift_minus_inertia_from_the_slow_reference() {
    // Root shear from the precomputed integrals against a direct quadrature of L − m z̈.
    let setup = Config::preset_with_overrides("prdl", &["simulation.duration=0.05".into()])
        .unwrap()
        .check()
        .unwrap();
    let sim = Simulation::new(&setup).unwrap();
    let model = sim.model();
    let x = sim.start();
    let n = model.modes();
    let mut misc = model.misc();
    let mut out = model.output();
    let input = Input {
        pitch: vec![0.1, 0.12, 0.09],
        inflow: 0.03,
    };
    model.calc_output(0.013, x, &input, &mut misc, &mut out);
    let modes = model.blade_modes();
    let rule = crate::numerics::gauss_legendre(10);
    let r = setup.rotor.radius();
    for k in 0..3 {
        let q = &out.q[n * k..n * (k + 1)];
        let qd = &out.qd[n * k..n * (k + 1)];
        let qdd = &out.qdd[n * k..n * (k + 1)];
        let psi = model.blade_azimuth(k, 0.013);
        let lift = |rr: f64| {
            let eta: Vec<f64> = modes.modes.iter().map(|m| m.shape.value(rr)).collect();
            let slope: Vec<f64> = modes.modes.iter().map(|m| m.shape.slope(rr)).collect();
            model
                .aerodynamics()
                .lift_at(rr, psi, input.pitch[k], input.inflow, q, qd, &eta, &slope)
        };
        let inertia = |rr: f64| {
            let zdd: f64 = r * zip_eq(&modes.modes, qdd)
                .map(|(m, a)| m.shape.value(rr) * a)
                .sum::<f64>();
            setup.blade.mass_per_length(rr) * zdd
        };
        let e = setup.rotor.hinge_offset();
        let shear = crate::numerics::integrate(setup.rotor.root_cutout(), r, 20, &rule, lift)
            - crate::numerics::integrate(e, r, 20, &rule, inertia);
        assert_relative_eq!(out.shear[k], shear, max_relative = 1e-10);
    }
}

#[test]
fn noise_at_a_requested_snr_measures_within_0_2_db() {
    let base = [
        "simulation.duration=20".to_string(),
        "simulation.seed=11".into(),
    ];
    let clean_setup = Config::preset_with_overrides("prdl", &base)
        .unwrap()
        .check()
        .unwrap();
    let mut noisy = base.to_vec();
    noisy.push("measurement.snr_db=20".into());
    let noisy_setup = Config::preset_with_overrides("prdl", &noisy)
        .unwrap()
        .check()
        .unwrap();
    let clean = run(&clean_setup);
    let noisy = run(&noisy_setup);
    for k in 1..=3 {
        for i in 1..=4 {
            let name = format!("b{k}_acc{i}_mps2");
            let s = clean.column(&name).unwrap();
            let y = noisy.column(&name).unwrap();
            let ps: f64 = s.iter().map(|v| v * v).sum();
            let pn: f64 = zip_eq(&s, &y).map(|(a, b)| (a - b).powi(2)).sum();
            let snr = 10.0 * (ps / pn).log10();
            assert!((snr - 20.0).abs() < 0.2, "{name}: {snr} dB");
        }
    }
    // The states are untouched by the measurement noise.
    assert_eq!(clean.column("b1_q1"), noisy.column("b1_q1"));
}

#[test]
fn resampled_filtered_record_follows_the_filter_and_the_adc_grid() {
    // Record at 1000 Hz through a 25 Hz Butterworth, resample to 175 Hz, 10-bit ADC.
    let setup = Config::preset_with_overrides(
        "prdl",
        &[
            "simulation.rate=175".into(),
            "simulation.duration=1.0".into(),
            "measurement.record_rate=1000".into(),
            "measurement.anti_alias=\"25 Hz\"".into(),
            "measurement.adc_bits=10".into(),
            "measurement.gain=0.05".into(),
        ],
    )
    .unwrap()
    .check()
    .unwrap();
    let sink = run(&setup);
    assert_eq!(sink.rows(), 176);
    let t = sink.column("time_s").unwrap();
    assert_relative_eq!(t[175], 1.0, epsilon = 1e-12);
    let delta = 10.0 / 1024.0 / 0.05;
    for v in sink.column("b1_acc3_mps2").unwrap() {
        let code = (v + 5.0 / 0.05) / delta - 0.5;
        assert!(
            (code - code.round()).abs() < 1e-6,
            "{v} is not a code centre"
        );
    }
}

#[test]
fn bad_simulation_input_gets_clear_errors() {
    let err = |overrides: &[&str]| -> String {
        let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        match Config::preset_with_overrides("prdl", &o).unwrap().check() {
            Err(e) => e.to_string(),
            Ok(setup) => Simulation::new(&setup).unwrap_err().to_string(),
        }
    };
    assert_eq!(
        err(&["simulation.duration=\"0 s\""]),
        "simulation.duration = \"0 s\" must be > 0 and at most 86400 s"
    );
    assert_eq!(
        err(&["simulation.rate=-5"]),
        "simulation.rate = -5 must be > 0 samples per second (Hz) and at most 1000000"
    );
    assert_eq!(
        err(&["measurement.snr_db=nan"]),
        "measurement.snr_db = NaN must be a finite number of dB between -40 and 200 (omit it for no noise)"
    );
    assert_eq!(
        err(&["simulation.rate=50", "simulation.substeps=1"]),
        "simulation.substeps = 1 gives a step of 20.0000 ms, too coarse for the fastest blade mode (123.7 rad/s): its ω·h = 2.474 must be at most 0.3 (use more substeps, or omit simulation.substeps to choose them automatically)"
    );
    assert_eq!(
        err(&["measurement.station_error=[0.0, 0.0, 0.0, 0.2]"]),
        "sensor 4 at x = 0.7417 m (1.2168 R) is off the blade: stations must lie between the root at 0.1448 m and the tip at 0.6096 m"
    );
    assert_eq!(
        err(&["measurement.gain=0.1"]),
        "measurement.gain = (given) needs measurement.adc_bits (quantisation)"
    );
}

#[test]
fn automatic_substeps_keep_the_fastest_mode_resolved() {
    let setup = Config::preset_with_overrides("prdl", &["simulation.rate=50".into()])
        .unwrap()
        .check()
        .unwrap();
    let sim = Simulation::new(&setup).unwrap();
    let h = 1.0 / (50.0 * sim.substeps() as f64);
    assert!(sim.model().fastest_rate() * h <= MAX_OMEGA_H);
    assert!(
        sim.model().fastest_rate() * h * (sim.substeps() as f64) / (sim.substeps() as f64 - 1.0)
            > MAX_OMEGA_H
    );
}

#[test]
fn a_very_slow_rotor_is_refused_at_once_with_the_lowest_speed_named() {
    // Before, the steady state integrated 2π/(Ω h) steps per revolution for every periodic
    // solution: 30 s at 0.001 rad/s, hours at 0.0001 rpm.
    let setup = Config::preset_with_overrides("prdl", &["rotor.speed=0.001".into()])
        .unwrap()
        .check()
        .unwrap();
    let err = Simulation::new(&setup).unwrap_err();
    match &err {
        SimError::TooSlow {
            speed,
            period,
            steps,
            step_ms,
            limit,
            min_speed,
            ..
        } => {
            assert_relative_eq!(*speed, 0.001);
            assert_relative_eq!(*period, std::f64::consts::TAU / 0.001, max_relative = 1e-12);
            assert!(*steps > *limit as f64);
            // Ω_min = 2π / (limit · h): one revolution at Ω_min is exactly `limit` steps.
            assert_relative_eq!(
                std::f64::consts::TAU / min_speed / (step_ms * 1e-3),
                MAX_STEPS_PER_REV as f64,
                max_relative = 1e-12
            );
        }
        e => panic!("expected TooSlow, got {e}"),
    }
    assert!(err
        .to_string()
        .contains("too slow for the steady periodic response"));
}

/// The SNR range of a run is the extremes of the per-channel SNRs, near the 20 dB asked for
/// (the test above measures them from the data to 0.2 dB over 20 s; 5 s here); a run without
/// noise has none.
#[test]
fn achieved_snr_range_brackets_the_channels() {
    let noisy = Config::preset_with_overrides(
        "prdl",
        &[
            "simulation.duration=5".into(),
            "measurement.snr_db=20".into(),
        ],
    )
    .unwrap()
    .check()
    .unwrap();
    let summary = Simulation::new(&noisy)
        .unwrap()
        .run(&mut NullSink, &mut |_| {})
        .unwrap();
    let (lo, hi) = summary.achieved_snr_range_db().unwrap();
    assert!(lo <= hi && (lo - 20.0).abs() < 0.5 && (hi - 20.0).abs() < 0.5);
    assert!(summary
        .achieved_snr_db
        .iter()
        .all(|s| (lo..=hi).contains(s)));
    assert!(summary.achieved_snr_db.contains(&lo) && summary.achieved_snr_db.contains(&hi));
    let clean = Config::preset_with_overrides("prdl", &["simulation.duration=1".into()])
        .unwrap()
        .check()
        .unwrap();
    let summary = Simulation::new(&clean)
        .unwrap()
        .run(&mut NullSink, &mut |_| {})
        .unwrap();
    assert_eq!(summary.achieved_snr_range_db(), None);
}
