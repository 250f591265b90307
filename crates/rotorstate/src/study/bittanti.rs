//! The experiments of Bittanti & Lovera (§VI–VIII, Tables 1–4) on the `bittanti-lovera` rotor.

use num_complex::Complex64;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::Serialize;

use super::common::{detrend, rms_diff, simulate, unwrap, variance, Run, TimeSeries};
use super::{Stage, StudyError, StudyOptions};
use crate::blade::{approximate_modes, BladeModes};
use crate::estimate::{
    estimate_batch, fit_harmonics, AlphaSpec, Arrangement, ComplexValue, ErrorMetric, Estimator,
    HarmonicEstimatorSpec, InverseFilter, InverseFilterSpec, KinematicObserverSpec, ObserverGains,
};
use crate::ident::{arx, pem, ArxOrders, FitReport, IoData, PemOptions, PemOrders, PolyModel};
use crate::placement::{place, Objective, Placement, PlacementSpec};
use crate::rotor::pitch::schroeder_phases;
use crate::rotor::{PitchInput, PitchSignal, PitchTarget};
use crate::scenario::Setup;
use crate::sim::measurement::record_through_chain;
use crate::sim::MeasurementSpec;
use crate::spillover::SpilloverArrangement;

/// Root and tip stations of the paper, radius fractions `x/R` (Table 1: 10% R and 90% R).
pub const ROOT_STATION: f64 = 0.1;
/// See [`ROOT_STATION`].
pub const TIP_STATION: f64 = 0.9;
/// Highest harmonic used by the estimators' error reports and the harmonic fits.
pub const HARMONICS: usize = 4;
/// Error bound `E` of the inverse filter's design rule (docs/model.md §3.2), magnitude metric.
pub const ALPHA_ERROR_BOUND: f64 = 0.05;
/// Simulation output rate of §VI and Table 1, Hz.
pub const FAST_RATE: f64 = 1000.0;
/// The paper's identification sample rate, Hz (§VII).
pub const IDENT_RATE: f64 = 175.0;
/// Powers of `ξ` in the approximate mode shapes of the §VIII robustness case (least-squares
/// fits of the exact shapes, 41 stations; a ξ, ξ² fit of a hinged blade's first bending mode is
/// too crude for the K = 2 filter to stay useful).
pub const APPROXIMATE_SHAPE_POWERS: [i32; 3] = [1, 2, 3];
/// Prediction errors left out of the Box–Jenkins criterion at the start of the record (the
/// predictor starts from zero initial conditions in the middle of a periodic response), samples.
pub const BJ_TRANSIENT_SAMPLES: usize = 100;
/// Anti-alias cut-off before resampling to [`IDENT_RATE`], Hz (4th-order Butterworth).
pub const ANTI_ALIAS_HZ: f64 = 80.0;

/// A harmonic of one mode, true against estimated (rad for the flap, `x(ψ) = Re Σ x_n e^{jnψ}`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HarmonicComparison {
    /// Mode (from 1).
    pub mode: usize,
    /// Harmonic `n` per rev.
    pub harmonic: usize,
    /// True harmonic.
    pub truth: ComplexValue,
    /// Estimated harmonic.
    pub estimate: ComplexValue,
    /// `|estimate − truth|`.
    pub error: f64,
}

/// One estimator of §VI run from non-zero initial conditions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimatorRun {
    /// Key: `kinematic_rigid`, `kinematic_flexible`, `inverse_k1`, `inverse_k2`.
    pub key: String,
    /// Human label.
    pub label: String,
    /// Modes in the simulated blade (1 rigid, 4 flexible).
    pub simulated_modes: usize,
    /// Modes estimated `K`.
    pub estimated_modes: usize,
    /// Stations, `x/R`.
    pub stations: Vec<f64>,
    /// Inverse filter: achieved `α/Ω` (per rev).
    pub alpha_per_rev: Option<f64>,
    /// RMS of `q̂_j − q_j` over the whole record (transient included), per estimated mode.
    pub rms_error: Vec<f64>,
    /// RMS of `q̂_j − q_j` over the second half of the record (steady state), per mode.
    pub rms_error_steady: Vec<f64>,
    /// Harmonics `0..=H` of mode 1 over the second half, true vs estimated.
    pub harmonics: Vec<HarmonicComparison>,
}

/// §VI: the four estimators from non-zero initial conditions in forward flight.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Transients {
    /// Advance ratio `μ` of the runs.
    pub advance_ratio: f64,
    /// Offsets added to the periodic start, per mode (rad for the flap, tip deflection / R).
    pub initial_offsets: Vec<f64>,
    /// Record length, s.
    pub duration_s: f64,
    /// The four runs.
    pub runs: Vec<EstimatorRun>,
    /// One-line verdict.
    pub verdict: String,
}

/// Table 1: first-harmonic flapping from one sensor (harmonic estimator, K = 1, N = 4 modes).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table1 {
    /// Advance ratio `μ`.
    pub advance_ratio: f64,
    /// True `β_1` (rad).
    pub truth: ComplexValue,
    /// From the root sensor (10% R).
    pub root: ComplexValue,
    /// From the tip sensor (90% R).
    pub tip: ComplexValue,
    /// `|root − truth|`, rad.
    pub root_error: f64,
    /// `|tip − truth|`, rad.
    pub tip_error: f64,
    /// The paper's values (its units): truth, root, tip.
    pub paper: [ComplexValue; 3],
    /// Revolutions averaged.
    pub revolutions: u64,
    /// One-line verdict.
    pub verdict: String,
}

/// The sensor-location rationale (docs/model.md §4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlacementSection {
    /// The objective minimised.
    pub objective: String,
    /// Spillover objective of one sensor (K = 1) along the span: `(x/R, J)`.
    pub profile_k1: Vec<(f64, f64)>,
    /// Best single station (K = 1).
    pub best_k1: Placement,
    /// Best pair of stations (K = 2).
    pub best_k2: Placement,
    /// Runners-up for K = 2.
    pub runners_up_k2: Vec<Placement>,
    /// The objective at the paper's root and tip stations (K = 1).
    pub objective_root: f64,
    /// See `objective_root`.
    pub objective_tip: f64,
    /// One-line verdict.
    pub verdict: String,
}

/// One identified model (a row of Tables 2–4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IdentRow {
    /// Case key: `A`, `B`, `C`, `C_bj`, `A1_station_0.01R`, …
    pub case: String,
    /// `ARX(4,2)` or `BJ(2,2,4,4)`.
    pub model: String,
    /// Accelerometer SNR, dB (`None`: noise-free).
    pub snr_db: Option<f64>,
    /// `a_1..a_na` (ARX).
    pub a: Vec<f64>,
    /// `b_1..b_nb`.
    pub b: Vec<f64>,
    /// `c_1..` (BJ).
    pub c: Vec<f64>,
    /// `d_1..` (BJ).
    pub d: Vec<f64>,
    /// `f_1..` (BJ).
    pub f: Vec<f64>,
    /// Final prediction error, rad².
    pub fpe: f64,
    /// `Cov[ŷ − y]`: the model's simulated output against the true flapping recorded through the
    /// same anti-alias filter and resampler (the paper's column), rad². It includes the
    /// estimator's own approximation error, which is the same for every model and noise level.
    pub error_covariance: f64,
    /// `Cov[ŷ − y₀]`: against the flapping the filter estimates from the same run's noise-free
    /// accelerations, rad² — the error the identification makes because of the noise.
    pub error_covariance_noise_free_estimate: f64,
    /// Simulation fit against the estimated flapping, %.
    pub fit_simulation_percent: Option<f64>,
    /// RMS of the K = 2 filter's flapping estimate against the truth, rad.
    pub flap_rms_error: f64,
}

/// §VII: ARX and Box–Jenkins from estimated flapping.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Identification {
    /// Sample rate of the identification data, Hz.
    pub sample_rate_hz: f64,
    /// Anti-alias cut-off, Hz.
    pub anti_alias_hz: f64,
    /// Stations of the K = 2 filter, `x/R`.
    pub stations: Vec<f64>,
    /// Achieved `α/Ω` of the K = 2 filter at this rate.
    pub alpha_per_rev: f64,
    /// Multisine components, Hz.
    pub input_frequencies_hz: Vec<f64>,
    /// Multisine component amplitude, rad.
    pub input_amplitude_rad: f64,
    /// Record length used, s.
    pub duration_s: f64,
    /// `Cov[y₀ − y]`: the K = 2 filter's own error on the noise-free accelerations, against the
    /// true flapping recorded the same way, rad² — a floor under every row's `error_covariance`.
    pub estimator_error_covariance: f64,
    /// `‖F_d(e^{jΩT}) D_K(jΩ) − I‖₂` of the K = 2 filter at 1/rev (dimensionless): the complex
    /// error the design rule's magnitude bound leaves where the flapping responds most.
    pub first_harmonic_filter_error: f64,
    /// ARX A, B, C and BJ C.
    pub rows: Vec<IdentRow>,
    /// One-line verdict.
    pub verdict: String,
}

/// §VIII: the identification of case A repeated with a mis-designed filter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustnessRow {
    /// What was wrong in the design.
    pub condition: String,
    /// Sensor location error (true − nominal), `x/R`.
    pub station_error: f64,
    /// Whether the filter used approximate polynomial shapes.
    pub approximate_shapes: bool,
    /// The ARX row.
    pub arx: IdentRow,
}

/// Percentiles of a Monte Carlo quantity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Percentiles {
    /// 5th percentile.
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
}

impl Percentiles {
    fn of(mut v: Vec<f64>) -> Self {
        v.retain(|x| x.is_finite());
        v.sort_by(f64::total_cmp);
        let at = |p: f64| {
            if v.is_empty() {
                return f64::NAN;
            }
            let i = p * (v.len() - 1) as f64;
            let (lo, hi) = (i.floor() as usize, i.ceil() as usize);
            v[lo] + (v[hi] - v[lo]) * (i - lo as f64)
        };
        Percentiles {
            p5: at(0.05),
            p50: at(0.5),
            p95: at(0.95),
        }
    }
}

/// The robustness study repeated over random noise, location and shape errors.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MonteCarlo {
    /// Runs.
    pub runs: usize,
    /// Master seed; run `i` uses `seed·1_000_003 + i`.
    pub seed: u64,
    /// SNR of every run, dB.
    pub snr_db: f64,
    /// Standard deviation of the station errors, `x/R`.
    pub station_error_std: f64,
    /// Fraction of runs designed with approximate shapes.
    pub approximate_shape_fraction: f64,
    /// Error covariance percentiles, rad².
    pub error_covariance: Percentiles,
    /// FPE percentiles, rad².
    pub fpe: Percentiles,
    /// Flap RMS error percentiles, rad.
    pub flap_rms_error: Percentiles,
}

/// §VIII.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Robustness {
    /// Reference (case A), approximate shapes, 0.01R and 0.02R station errors.
    pub rows: Vec<RobustnessRow>,
    /// Monte Carlo summary when asked for.
    pub monte_carlo: Option<MonteCarlo>,
    /// One-line verdict.
    pub verdict: String,
}

/// Everything the `bittanti-lovera` study found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BittantiLoveraStudy {
    /// Options used.
    pub options: StudyOptions,
    /// Rotating frequencies of the simulated modes, per rev.
    pub frequencies_per_rev: Vec<f64>,
    /// Rotor speed `Ω`, rad/s.
    pub rotor_speed: f64,
    /// §VI.
    pub transients: Transients,
    /// Table 1.
    pub table1: Table1,
    /// Sensor-location rationale.
    pub placement: PlacementSection,
    /// §VII.
    pub identification: Identification,
    /// §VIII.
    pub robustness: Robustness,
    /// Time series for plots and Parquet files (not in metrics.json).
    #[serde(skip)]
    pub series: Vec<TimeSeries>,
}

fn cv(c: Complex64) -> ComplexValue {
    c.into()
}

/// The K-mode inverse filter by the design rule; if the bound cannot be met, `α = 0.4 Ω`.
fn design_inverse(
    k: usize,
    stations: Vec<f64>,
    fs: f64,
    modes: &BladeModes,
) -> Result<InverseFilter, StudyError> {
    let mut spec = InverseFilterSpec::new(
        k,
        stations,
        AlphaSpec::ErrorBound {
            bound: ALPHA_ERROR_BOUND,
            metric: ErrorMetric::Magnitude,
        },
        HARMONICS,
        fs,
    );
    spec.min_samples_per_period = 4.0;
    let nominal = modes.truncated(k)?;
    match spec.design(&nominal) {
        Ok(f) => Ok(f),
        Err(_) => {
            spec.alpha = AlphaSpec::Given(0.4 * modes.rotor_speed);
            Ok(spec.design(&nominal)?)
        }
    }
}

fn radii(setup: &Setup, fractions: &[f64]) -> Vec<f64> {
    fractions.iter().map(|x| x * setup.rotor.radius()).collect()
}

/// A copy of `setup` ready for one run: sensors, duration, rate, no measurement chain, no pitch
/// inputs, start on the periodic response.
fn run_setup(setup: &Setup, stations: &[f64], duration: f64, rate: f64, seed: u64) -> Setup {
    let mut s = setup.clone();
    s.sensors = radii(setup, stations);
    s.simulation.duration = duration;
    s.simulation.rate = rate;
    s.simulation.seed = seed;
    s.simulation.pitch.clear();
    s.simulation.measurement = MeasurementSpec::default();
    s.simulation.initial.periodic = true;
    let n = s.rotor.blades() * s.blade.mode_count();
    s.simulation.initial.q = vec![0.0; n];
    s.simulation.initial.qd = vec![0.0; n];
    s
}

/// Run the paper's experiments (module docs of [`crate::study`]); `progress(stage, fraction)`.
///
/// # Errors
/// [`StudyError`] when a simulation, design or fit fails (the configuration is assumed checked).
pub fn bittanti_lovera(
    setup: &Setup,
    options: &StudyOptions,
    progress: &mut dyn FnMut(Stage, f64),
) -> Result<BittantiLoveraStudy, StudyError> {
    let omega = setup.rotor.speed();
    let modes = setup.blade.modes_at(omega)?;
    if modes.count() < 3 {
        return Err(StudyError::Setup(format!(
            "the bittanti-lovera study needs at least 3 blade modes (K = 2 plus spillover); blade.modes = {}",
            modes.count()
        )));
    }
    let mut series = Vec::new();
    let mu = if setup.flight.advance_ratio > 0.0 {
        setup.flight.advance_ratio
    } else {
        options.forward_advance_ratio
    };
    let mut forward = setup.clone();
    forward.flight.advance_ratio = mu;

    // ---- Table 1 and the spillover amplitudes (steady forward flight) ----
    progress(Stage::Table1, 0.0);
    let steady_setup = run_setup(
        &forward,
        &[ROOT_STATION, TIP_STATION],
        options.steady_s,
        FAST_RATE,
        options.seed,
    );
    let steady = simulate(&steady_setup, &mut |f| progress(Stage::Table1, 0.8 * f))?;
    let psi = unwrap(&steady.col("azimuth_rad"));
    let acc = steady.accelerations(2);
    let true_h: Vec<Vec<Complex64>> = (1..=modes.count())
        .map(|j| fit_harmonics(&steady.col(&format!("b1_q{j}")), &psi, HARMONICS))
        .collect();
    let flap = modes.truncated(1)?;
    let one = |i: usize| -> Result<(Complex64, u64), StudyError> {
        let x = steady_setup.sensors[i];
        let mut est =
            HarmonicEstimatorSpec::new(1, vec![x], Arrangement::Inverse, HARMONICS, FAST_RATE)
                .design(&flap)?;
        let a = est.analyse(&[&acc[i]], &steady.col("azimuth_rad"));
        let h = a.harmonics[0][1];
        Ok((Complex64::new(h.re, h.im), a.revolutions))
    };
    let (root, revs) = one(0)?;
    let (tip, _) = one(1)?;
    let truth = true_h[0][1];
    let (root_error, tip_error) = ((root - truth).norm(), (tip - truth).norm());
    let table1 = Table1 {
        advance_ratio: mu,
        truth: cv(truth),
        root: cv(root),
        tip: cv(tip),
        root_error,
        tip_error,
        paper: [
            ComplexValue {
                re: 0.6951,
                im: -0.0234,
            },
            ComplexValue {
                re: 0.6904,
                im: 0.0379,
            },
            ComplexValue {
                re: 0.6717,
                im: -2.3106,
            },
        ],
        revolutions: revs,
        verdict: format!(
            "{}: the 90% R sensor's first-harmonic flapping is {:.1}x further from the truth than the 10% R sensor's ({:.2e} vs {:.2e} rad) — bending spillover dominates at the tip, as in the paper.",
            if tip_error > 3.0 * root_error { "Reproduced" } else { "Not reproduced" },
            tip_error / root_error.max(1e-300),
            tip_error,
            root_error
        ),
    };
    progress(Stage::Table1, 1.0);

    // ---- Sensor-location rationale ----
    progress(Stage::Placement, 0.0);
    let amplitudes = |k: usize| -> Vec<Vec<Complex64>> {
        (k..modes.count())
            .map(|s| true_h[s][1..=HARMONICS].to_vec())
            .collect()
    };
    let objective = |k: usize| Objective::Spillover {
        harmonics: HARMONICS,
        weights: Vec::new(),
        amplitudes: Some(amplitudes(k)),
    };
    let mut spec1 = PlacementSpec::new(1, 1, SpilloverArrangement::Inverse, objective(1));
    spec1.grid = 90;
    let rep1 = place(&modes, &spec1)?;
    progress(Stage::Placement, 0.4);
    let spec2 = PlacementSpec::new(2, 2, SpilloverArrangement::Inverse, objective(2));
    let rep2 = place(&modes, &spec2)?;
    let at = |x: f64| -> Result<f64, StudyError> {
        let mut s = spec1.clone();
        s.candidates = Some(vec![x]);
        s.refine = false;
        Ok(place(&modes, &s)?.best.objective)
    };
    let (objective_root, objective_tip) = (at(ROOT_STATION)?, at(TIP_STATION)?);
    let placement = PlacementSection {
        objective: format!(
            "spillover J(x) = Σ_n ‖T(jnΩ; x) q_S,n‖², n = 1..{HARMONICS}, inverse arrangement, spillover amplitudes from the forward-flight simulation (μ = {mu})"
        ),
        profile_k1: rep1.profile.clone().unwrap_or_default(),
        best_k1: rep1.best.clone(),
        best_k2: rep2.best.clone(),
        runners_up_k2: rep2.runners_up.clone(),
        objective_root,
        objective_tip,
        verdict: format!(
            "One sensor: the spillover objective is smallest at {:.3} R (J = {:.3e}); it is {:.0}x larger at 90% R than at 10% R. Two sensors (K = 2): {} R.",
            rep1.best.stations[0],
            rep1.best.objective,
            objective_tip / objective_root.max(1e-300),
            rep2.best
                .stations
                .iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    progress(Stage::Placement, 1.0);

    // ---- §VI transients ----
    progress(Stage::Transients, 0.0);
    let offsets: Vec<f64> = (0..modes.count())
        .map(|j| match j {
            0 => 0.03,
            1 => 0.005,
            _ => 0.0,
        })
        .collect();
    let with_offsets = |s: &mut Setup, nm: usize| {
        let b = s.rotor.blades();
        s.simulation.initial.q = (0..b).flat_map(|_| offsets[..nm].to_vec()).collect();
    };
    let stations = [ROOT_STATION, TIP_STATION];
    let mut flex_setup = run_setup(
        &forward,
        &stations,
        options.transient_s,
        FAST_RATE,
        options.seed,
    );
    with_offsets(&mut flex_setup, modes.count());
    let mut rigid_setup = flex_setup.clone();
    rigid_setup.blade = setup.blade.with_mode_count(1);
    rigid_setup.simulation.initial.qd = vec![0.0; rigid_setup.rotor.blades()];
    with_offsets(&mut rigid_setup, 1);
    let rigid_modes = rigid_setup.blade.modes_at(omega)?;
    let flex = simulate(&flex_setup, &mut |f| progress(Stage::Transients, 0.3 * f))?;
    let rigid = simulate(&rigid_setup, &mut |f| {
        progress(Stage::Transients, 0.3 + 0.3 * f)
    })?;
    let xs = radii(setup, &stations);
    let kin = |m: &BladeModes| {
        KinematicObserverSpec::new(1, xs.clone(), ObserverGains::thesis(), HARMONICS, FAST_RATE)
            .design(&m.truncated(1)?)
            .map_err(StudyError::from)
    };
    let mut kin_rigid = kin(&rigid_modes)?;
    let mut kin_flex = kin(&modes)?;
    let mut inv1 = design_inverse(1, vec![xs[0]], FAST_RATE, &modes)?;
    let mut inv2 = design_inverse(2, xs.clone(), FAST_RATE, &modes)?;
    let a1 = inv1.alpha() / omega;
    let a2 = inv2.alpha() / omega;
    #[allow(clippy::type_complexity)]
    let cases: Vec<(
        &str,
        String,
        &Run,
        &mut dyn Estimator,
        Vec<usize>,
        Option<f64>,
    )> = vec![
        (
            "kinematic_rigid",
            "Kinematic observer, rigid blade, two sensors".into(),
            &rigid,
            &mut kin_rigid,
            vec![0, 1],
            None,
        ),
        (
            "kinematic_flexible",
            "Kinematic observer, flexible blade (4 modes), two sensors".into(),
            &flex,
            &mut kin_flex,
            vec![0, 1],
            None,
        ),
        (
            "inverse_k1",
            "Inverse filter K = 1, one sensor (10% R)".into(),
            &flex,
            &mut inv1,
            vec![0],
            Some(a1),
        ),
        (
            "inverse_k2",
            "Inverse filter K = 2, two sensors (10% R, 90% R)".into(),
            &flex,
            &mut inv2,
            vec![0, 1],
            Some(a2),
        ),
    ];
    let mut runs = Vec::new();
    for (key, label, run, est, chans, alpha) in cases {
        let acc = run.accelerations(2);
        let ch: Vec<&[f64]> = chans.iter().map(|&i| acc[i].as_slice()).collect();
        let az = run.col("azimuth_rad");
        let out = estimate_batch(est, &ch, &az);
        let k = est.modes();
        let n = az.len();
        let half = n / 2..n;
        let t = run.col("time_s");
        let psi = unwrap(&az);
        let mut cols = vec!["time_s".to_string()];
        let mut vals = vec![t.clone()];
        let mut rms = Vec::new();
        let mut rms_s = Vec::new();
        for j in 0..k {
            let truth = run.col(&format!("b1_q{}", j + 1));
            rms.push(rms_diff(&out.position[j], &truth, 0..n));
            rms_s.push(rms_diff(&out.position[j], &truth, half.clone()));
            cols.push(format!("q{}_true", j + 1));
            cols.push(format!("q{}_estimated", j + 1));
            vals.push(truth);
            vals.push(out.position[j].clone());
        }
        let th = fit_harmonics(&vals[1][half.clone()], &psi[half.clone()], HARMONICS);
        let eh = fit_harmonics(
            &out.position[0][half.clone()],
            &psi[half.clone()],
            HARMONICS,
        );
        let harmonics = (0..=HARMONICS)
            .map(|h| HarmonicComparison {
                mode: 1,
                harmonic: h,
                truth: cv(th[h]),
                estimate: cv(eh[h]),
                error: (eh[h] - th[h]).norm(),
            })
            .collect();
        series.push(TimeSeries {
            name: format!("transient_{key}"),
            columns: cols,
            values: vals,
        });
        runs.push(EstimatorRun {
            key: key.into(),
            label,
            simulated_modes: run.summary.modes,
            estimated_modes: k,
            stations: chans.iter().map(|&i| stations[i]).collect(),
            alpha_per_rev: alpha,
            rms_error: rms,
            rms_error_steady: rms_s,
            harmonics,
        });
    }
    let flap_steady = |key: &str| {
        runs.iter()
            .find(|r| r.key == key)
            .map(|r| r.rms_error_steady[0])
            .unwrap_or(f64::NAN)
    };
    let (k1, k2) = (flap_steady("inverse_k1"), flap_steady("inverse_k2"));
    let transients = Transients {
        advance_ratio: mu,
        initial_offsets: offsets.clone(),
        duration_s: options.transient_s,
        verdict: format!(
            "All four estimators converge from the offset start; in steady state the K = 2 filter's flapping error ({:.2e} rad) is {} the K = 1 filter's ({:.2e} rad): estimating the first bending mode removes its spillover. The kinematic observer is exact on the rigid blade ({:.2e} rad) and biased by bending on the flexible one ({:.2e} rad).",
            k2,
            if k2 < k1 { "below" } else { "NOT below" },
            k1,
            flap_steady("kinematic_rigid"),
            flap_steady("kinematic_flexible"),
        ),
        runs,
    };
    progress(Stage::Transients, 1.0);

    // ---- §VII identification ----
    progress(Stage::Identification, 0.0);
    let ident_stations = stations.to_vec();
    // The paper's multiharmonic perturbation: harmonics 1..H of the rotor speed, where the
    // filter's design rule bounds its error.
    let freqs_hz: Vec<f64> = (1..=HARMONICS)
        .map(|n| n as f64 * omega / std::f64::consts::TAU)
        .collect();
    let amp = 1.0f64.to_radians();
    let ident = IdentCase {
        setup,
        modes: &modes,
        stations: ident_stations.clone(),
        freqs_hz: freqs_hz.clone(),
        amplitude: amp,
        duration: options.ident_s,
    };
    let levels: [(&str, Option<f64>); 3] = [("A", None), ("B", Some(20.0)), ("C", Some(10.0))];
    let mut rows = Vec::new();
    let mut alpha_ident = f64::NAN;
    let mut estimator_error = f64::NAN;
    let mut ident_first_harmonic_error = f64::NAN;
    for (i, (case, snr)) in levels.iter().enumerate() {
        let base = i as f64 / 4.0;
        let data = ident.run(*snr, 0.0, false, options.seed + i as u64, &mut |f| {
            progress(Stage::Identification, base + 0.2 * f)
        })?;
        alpha_ident = data.alpha_per_rev;
        let (row, arx_sim) = data.arx(case)?;
        rows.push(row);
        if *case == "A" {
            estimator_error = data.estimator_error_covariance();
            ident_first_harmonic_error = data.first_harmonic_error;
            series.push(data.series("identification_A", &[("arx_simulated_rad", &arx_sim)]));
        }
        if *case == "C" {
            progress(Stage::Identification, 0.8);
            let (row, bj_sim) = data.bj("C_bj")?;
            rows.push(row);
            series.push(data.series(
                "identification_C",
                &[
                    ("arx_simulated_rad", &arx_sim),
                    ("bj_simulated_rad", &bj_sim),
                ],
            ));
        }
    }
    let find = |case: &str| rows.iter().find(|r| r.case == case).cloned();
    let (ra, rc, rbj) = (
        find("A").expect("case A"),
        find("C").expect("case C"),
        find("C_bj").expect("case C BJ"),
    );
    let identification = Identification {
        sample_rate_hz: IDENT_RATE,
        anti_alias_hz: ANTI_ALIAS_HZ,
        stations: ident_stations.clone(),
        alpha_per_rev: alpha_ident,
        input_frequencies_hz: freqs_hz.clone(),
        input_amplitude_rad: amp,
        duration_s: options.ident_s,
        estimator_error_covariance: estimator_error,
        first_harmonic_filter_error: ident_first_harmonic_error,
        verdict: {
            let (rb_, e0) = (find("B").expect("case B"), |r: &IdentRow| {
                r.error_covariance_noise_free_estimate
            });
            format!(
                "ARX(4,2) {} with noise: against the noise-free estimate y₀ its error covariance goes {:.2e} → {:.2e} → {:.2e} rad² (A → B → C), FPE {:.2e} → {:.2e} → {:.2e}. At 10 dB Box–Jenkins {} ({:.2e} rad² against y₀, FPE {:.2e}). Against the true flapping every row sits near the K = 2 filter's own error on noise-free data, Cov[y₀ − y] = {:.2e} rad² (the paper's magnitude-only design rule leaves a {:.0}% complex error at 1/rev), so that column does not rank the models: ARX at 10 dB is {:.2e} there because the noise biases its poles in the direction that happens to cancel part of the filter's phase error.",
                if e0(&ra) < e0(&rb_) && e0(&rb_) < e0(&rc) && ra.fpe < rb_.fpe && rb_.fpe < rc.fpe { "degrades" } else { "does NOT degrade monotonically" },
                e0(&ra), e0(&rb_), e0(&rc), ra.fpe, rb_.fpe, rc.fpe,
                if e0(&rbj) < e0(&rc) && rbj.fpe < rc.fpe { "does better" } else { "does NOT do better" },
                e0(&rbj), rbj.fpe,
                estimator_error,
                100.0 * ident_first_harmonic_error,
                rc.error_covariance,
            )
        },
        rows,
    };
    progress(Stage::Identification, 1.0);

    // ---- §VIII robustness ----
    progress(Stage::Robustness, 0.0);
    let r = setup.rotor.radius();
    let mut rob_rows = vec![RobustnessRow {
        condition: "exact design (case A)".into(),
        station_error: 0.0,
        approximate_shapes: false,
        arx: ra.clone(),
    }];
    let conditions = [
        (
            "approximate shapes (polynomial ξ, ξ², ξ³ fits)",
            0.0,
            true,
            "A_shapes",
        ),
        (
            "sensor location error 0.01 R (A.1)",
            0.01,
            false,
            "A1_station_0.01R",
        ),
        (
            "sensor location error 0.02 R (A.2)",
            0.02,
            false,
            "A2_station_0.02R",
        ),
    ];
    for (i, (name, err, approx, key)) in conditions.iter().enumerate() {
        let base = i as f64 / 3.0;
        let data = ident.run(None, err * r, *approx, options.seed, &mut |f| {
            progress(Stage::Robustness, base + f / 3.0)
        })?;
        rob_rows.push(RobustnessRow {
            condition: name.to_string(),
            station_error: *err,
            approximate_shapes: *approx,
            arx: data.arx(key)?.0,
        });
    }
    progress(Stage::Robustness, 1.0);
    let monte_carlo = if options.monte_carlo > 0 {
        Some(monte_carlo(&ident, options, progress)?)
    } else {
        None
    };
    let (worst, worst_name) = rob_rows
        .iter()
        .skip(1)
        .map(|r| (r.arx.error_covariance, r.condition.clone()))
        .fold((0.0, String::new()), |a, b| if b.0 > a.0 { b } else { a });
    let robustness = Robustness {
        verdict: format!(
            "Mis-designed filters degrade the identified model (error covariance up to {:.2e} rad² against {:.2e} for the exact design), worst with {}{}.",
            worst,
            ra.error_covariance,
            worst_name,
            monte_carlo
                .as_ref()
                .map(|m| format!(
                    "; over {} random runs the error covariance spans {:.2e}–{:.2e} rad² (5–95%)",
                    m.runs, m.error_covariance.p5, m.error_covariance.p95
                ))
                .unwrap_or_default()
        ),
        rows: rob_rows,
        monte_carlo,
    };

    Ok(BittantiLoveraStudy {
        options: options.clone(),
        frequencies_per_rev: (0..modes.count())
            .map(|j| modes.frequency_ratio(j))
            .collect(),
        rotor_speed: omega,
        transients,
        table1,
        placement,
        identification,
        robustness,
        series,
    })
}

/// The identification experiment of §VII (hover, multisine on collective, 175 Hz).
struct IdentCase<'a> {
    setup: &'a Setup,
    modes: &'a BladeModes,
    stations: Vec<f64>,
    freqs_hz: Vec<f64>,
    amplitude: f64,
    duration: f64,
}

/// Identification data, mean removed: the estimated flapping, the pitch, the true flapping as
/// recorded, and the estimate the filter gives on the same run's noise-free accelerations.
struct IdentData {
    ts: f64,
    time: Vec<f64>,
    y: Vec<f64>,
    u: Vec<f64>,
    truth: Vec<f64>,
    noise_free_estimate: Vec<f64>,
    snr_db: Option<f64>,
    flap_rms_error: f64,
    first_harmonic_error: f64,
    alpha_per_rev: f64,
}

/// Seconds of the start discarded (multisine and filter transients).
const IDENT_SKIP_S: f64 = 2.0;

impl IdentCase<'_> {
    fn run(
        &self,
        snr_db: Option<f64>,
        station_error_m: f64,
        approximate: bool,
        seed: u64,
        progress: &mut dyn FnMut(f64),
    ) -> Result<IdentData, StudyError> {
        let duration = self.duration + IDENT_SKIP_S;
        let mut s = run_setup(self.setup, &self.stations, duration, IDENT_RATE, seed);
        s.simulation.pitch = vec![PitchInput {
            signal: PitchSignal::Multisine {
                amplitude: self.amplitude,
                frequencies: self
                    .freqs_hz
                    .iter()
                    .map(|f| f * std::f64::consts::TAU)
                    .collect(),
                phases: schroeder_phases(self.freqs_hz.len()),
            },
            target: PitchTarget::Collective,
            start: 0.0,
        }];
        s.simulation.measurement = MeasurementSpec {
            snr_db,
            anti_alias: Some((ANTI_ALIAS_HZ, 4)),
            record_rate: Some(FAST_RATE),
            adc: None,
            station_error: if station_error_m == 0.0 {
                Vec::new()
            } else {
                vec![station_error_m; self.stations.len()]
            },
        };
        let run = simulate(&s, &mut |f| progress(0.8 * f))?;
        // The truth the model is judged against is the true flapping recorded through the same
        // anti-alias filter and resampler as the accelerometers: the filter's lag (8° at 1/rev,
        // 32° at 4/rev) is in the estimate and in every model identified from it, whatever the
        // noise, and is not an identification error. The pitch is the commanded one, as in the
        // paper. The same trajectory is run raw at the record rate (one record interval longer, so
        // the last output instant is covered), which also gives the noise-free accelerations.
        let mut raw_setup = s.clone();
        raw_setup.simulation.rate = FAST_RATE;
        raw_setup.simulation.duration = duration + 1.0 / FAST_RATE;
        raw_setup.simulation.measurement = MeasurementSpec {
            station_error: s.simulation.measurement.station_error.clone(),
            ..MeasurementSpec::default()
        };
        let raw = simulate(&raw_setup, &mut |f| progress(0.8 + 0.2 * f))?;
        let n = run.sink.rows();
        let mut signals = raw.accelerations(self.stations.len());
        signals.push(raw.col("b1_q1"));
        let refs: Vec<&[f64]> = signals.iter().map(|v| v.as_slice()).collect();
        let mut recorded =
            record_through_chain(&s.simulation.measurement, FAST_RATE, IDENT_RATE, n, &refs);
        let truth_full = recorded.pop().expect("flapping channel");
        let nominal = if approximate {
            approximate_modes(self.modes, &APPROXIMATE_SHAPE_POWERS, 41)?
        } else {
            self.modes.clone()
        };
        let mut filter =
            design_inverse(2, radii(self.setup, &self.stations), IDENT_RATE, &nominal)?;
        let azimuth = run.col("azimuth_rad");
        let mut estimate = |acc: &[Vec<f64>]| {
            filter.reset();
            let ch: Vec<&[f64]> = acc.iter().map(|a| a.as_slice()).collect();
            estimate_batch(&mut filter, &ch, &azimuth)
                .position
                .swap_remove(0)
        };
        let y = estimate(&run.accelerations(self.stations.len()));
        let y_clean = estimate(&recorded);
        let skip = (IDENT_SKIP_S * IDENT_RATE) as usize;
        let flap_rms_error = rms_diff(&y, &truth_full, skip..n);
        Ok(IdentData {
            ts: 1.0 / IDENT_RATE,
            time: run.col("time_s")[skip..].to_vec(),
            y: detrend(&y[skip..]),
            u: detrend(&run.col("b1_pitch_rad")[skip..]),
            truth: detrend(&truth_full[skip..]),
            noise_free_estimate: detrend(&y_clean[skip..]),
            snr_db,
            flap_rms_error,
            first_harmonic_error: filter
                .report()
                .errors
                .first()
                .map_or(f64::NAN, |e| e.discrete_complex_error),
            alpha_per_rev: filter.alpha() / self.modes.rotor_speed,
        })
    }
}

impl IdentData {
    /// `Cov[a − b]`, skipping one second of the model simulation's start from rest.
    fn covariance(&self, a: &[f64], b: &[f64]) -> f64 {
        let w = (1.0 / self.ts) as usize;
        let e: Vec<f64> = a[w..].iter().zip(&b[w..]).map(|(a, b)| a - b).collect();
        variance(&e)
    }

    /// The row's error covariances of a model's simulated output `sim`.
    fn errors(&self, sim: &[f64]) -> (f64, f64) {
        (
            self.covariance(sim, &self.truth),
            self.covariance(sim, &self.noise_free_estimate),
        )
    }

    /// `Cov[y₀ − y]`: the filter's own error on noise-free data (after its start).
    fn estimator_error_covariance(&self) -> f64 {
        self.covariance(&self.noise_free_estimate, &self.truth)
    }

    /// ARX(4,2) by least squares: the row, and the model's output simulated from the pitch.
    fn arx(&self, case: &str) -> Result<(IdentRow, Vec<f64>), StudyError> {
        let data = IoData::siso(self.y.clone(), self.u.clone(), self.ts)?;
        let fit = arx(&data, &ArxOrders::siso(4, 2, 1))?;
        self.row(case, "ARX(4,2)", &fit.model, &fit.report)
    }

    /// Box–Jenkins (2,2,4,4) by prediction error, as [`IdentData::arx`].
    fn bj(&self, case: &str) -> Result<(IdentRow, Vec<f64>), StudyError> {
        let data = IoData::siso(self.y.clone(), self.u.clone(), self.ts)?;
        let options = PemOptions {
            transient_samples: BJ_TRANSIENT_SAMPLES,
            ..PemOptions::default()
        };
        let fit = pem(&data, PemOrders::bj(2, 2, 4, 4, 1), options)?;
        self.row(case, "BJ(2,2,4,4)", &fit.model, &fit.report)
    }

    fn row(
        &self,
        case: &str,
        name: &str,
        model: &PolyModel,
        report: &FitReport,
    ) -> Result<(IdentRow, Vec<f64>), StudyError> {
        let sim = model.simulate(&[&self.u])?;
        let (to_truth, to_noise_free) = self.errors(&sim);
        let row = IdentRow {
            case: case.into(),
            model: name.into(),
            snr_db: self.snr_db,
            a: model.a[1..].to_vec(),
            b: model.b[0].clone(),
            c: model.c[1..].to_vec(),
            d: model.d[1..].to_vec(),
            f: model.f[0][1..].to_vec(),
            fpe: report.fpe,
            error_covariance: to_truth,
            error_covariance_noise_free_estimate: to_noise_free,
            fit_simulation_percent: report.fit_simulation_percent,
            flap_rms_error: self.flap_rms_error,
        };
        Ok((row, sim))
    }

    /// The record for the Parquet file and the figures: pitch, true, estimated and noise-free
    /// estimated flapping, and the simulated output of each model in `models` (`(column, ŷ)`).
    fn series(&self, name: &str, models: &[(&str, &[f64])]) -> TimeSeries {
        let mut columns: Vec<String> = [
            "time_s",
            "pitch_rad",
            "q1_true_rad",
            "q1_estimated_rad",
            "q1_noise_free_estimate_rad",
        ]
        .map(String::from)
        .to_vec();
        let mut values = vec![
            self.time.clone(),
            self.u.clone(),
            self.truth.clone(),
            self.y.clone(),
            self.noise_free_estimate.clone(),
        ];
        for (c, v) in models {
            columns.push(c.to_string());
            values.push(v.to_vec());
        }
        TimeSeries {
            name: name.into(),
            columns,
            values,
        }
    }
}

/// The robustness study over random noise (20 dB), station errors (σ = 0.01 R per sensor) and
/// shapes (approximate in half the runs), in parallel; run `i` seeded by `seed·1_000_003 + i`.
fn monte_carlo(
    ident: &IdentCase<'_>,
    options: &StudyOptions,
    progress: &mut dyn FnMut(Stage, f64),
) -> Result<MonteCarlo, StudyError> {
    progress(Stage::MonteCarlo, 0.0);
    let r = ident.setup.rotor.radius();
    let (snr, sigma) = (20.0, 0.01);
    use std::sync::atomic::{AtomicUsize, Ordering};
    let done = AtomicUsize::new(0);
    let n = options.monte_carlo;
    // The runs go to rayon's pool from a scoped thread; this thread reports progress per
    // finished run (the callback need not be thread-safe).
    let results: Vec<Result<(f64, f64, f64), StudyError>> = std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            (0..n)
                .into_par_iter()
                .map(|i| {
                    let seed = options.seed.wrapping_mul(1_000_003).wrapping_add(i as u64);
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    let z: f64 = StandardNormal.sample(&mut rng);
                    let approx: f64 = StandardNormal.sample(&mut rng);
                    let row = ident
                        .run(Some(snr), sigma * r * z, approx > 0.0, seed, &mut |_| {})
                        .and_then(|d| d.arx(&format!("mc{i}")).map(|r| r.0));
                    done.fetch_add(1, Ordering::Relaxed);
                    row.map(|row| (row.error_covariance, row.fpe, row.flap_rms_error))
                })
                .collect()
        });
        let mut reported = 0;
        while !worker.is_finished() {
            let d = done.load(Ordering::Relaxed);
            if d != reported {
                reported = d;
                progress(Stage::MonteCarlo, d as f64 / n.max(1) as f64);
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        worker
            .join()
            .unwrap_or_else(|e| std::panic::resume_unwind(e))
    });
    let mut rows = Vec::with_capacity(n);
    for r in results {
        rows.push(r?);
    }
    progress(Stage::MonteCarlo, 1.0);
    Ok(MonteCarlo {
        runs: n,
        seed: options.seed,
        snr_db: snr,
        station_error_std: sigma,
        approximate_shape_fraction: 0.5,
        error_covariance: Percentiles::of(rows.iter().map(|r| r.0).collect()),
        fpe: Percentiles::of(rows.iter().map(|r| r.1).collect()),
        flap_rms_error: Percentiles::of(rows.iter().map(|r| r.2).collect()),
    })
}
