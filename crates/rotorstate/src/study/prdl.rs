//! The thesis's chapter 5 path on simulated data of the Princeton rotor: four accelerometers,
//! condition numbers, the kinematic observer with the thesis's gains behind a 25 Hz pre-filter,
//! and the recursive UDUᵀ estimate of the periodic flap and bending coefficients.

use serde::Serialize;

use super::common::{simulate, unwrap, Run};
use super::{Stage, StudyError, StudyOptions};
use crate::blade::BladeModes;
use crate::estimate::{
    Estimator, KinematicObserver, KinematicObserverSpec, ModalEstimate, ObserverGains,
};
use crate::ident::{fit_periodic, PeriodicSamples, PeriodicSpec};
use crate::placement::{place, Objective, PlacementSpec};
use crate::rotor::pitch::schroeder_phases;
use crate::rotor::{PitchInput, PitchSignal, PitchTarget, SpanIntegrals};
use crate::scenario::Setup;
use crate::sensor::SensorArray;
use crate::sim::measurement::record_through_chain;
use crate::sim::MeasurementSpec;
use crate::spillover::SpilloverArrangement;

use super::common::TimeSeries;

/// The thesis's pre-filter cut-off, Hz.
pub const PREFILTER_HZ: f64 = 25.0;
/// Sample rate of the prdl runs, Hz (the PCM system samples up to 1000 frames/s).
pub const PRDL_RATE: f64 = 1000.0;
/// Accelerometer SNR of the runs that compare the thesis's and the recommended stations, dB.
pub const SENSOR_COMPARISON_SNR_DB: f64 = 20.0;

/// Four accelerometers and what their sensitivity matrix says.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorSet {
    /// `thesis` or `recommended`.
    pub name: String,
    /// Stations, `x/R`.
    pub stations: Vec<f64>,
    /// Condition number of the non-dimensional `M` (docs/model.md §3.1).
    pub condition_number: f64,
    /// Condition number of the SI `M` (depends on the unit of time).
    pub condition_number_dimensional: f64,
    /// RMS error of the kinematic observer's `q_j` with these stations against the true `q_j`
    /// recorded through the same pre-filter (after 1 s), per mode (modal units), on the study's
    /// hover multisine run with accelerometer noise at [`SENSOR_COMPARISON_SNR_DB`].
    pub observer_rms_error: Vec<f64>,
}

/// One estimated periodic coefficient against its expected hover value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CoefficientRow {
    /// Mode (from 1).
    pub mode: usize,
    /// `M_k` (stiffness), `M_c` (damping) or `M_θ` (pitch).
    pub coefficient: String,
    /// Expected constant term in hover.
    pub expected: f64,
    /// Constant term estimated from the true states.
    pub from_true_states: f64,
    /// Constant term estimated from the observer's states.
    pub from_observer: f64,
}

/// Everything the `prdl` study found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PrdlStudy {
    /// Options used.
    pub options: StudyOptions,
    /// Rotor speed, rad/s.
    pub rotor_speed: f64,
    /// Rotating frequency ratios `ν_j`.
    pub frequencies_per_rev: Vec<f64>,
    /// The thesis's stations and the condition-number placement.
    pub sensor_sets: Vec<SensorSet>,
    /// The objective of the recommended placement.
    pub placement_objective: String,
    /// A note on the thesis's printed matrix (docs/model.md §3.1).
    pub printed_matrix_note: String,
    /// Observer gains per mode, per rev.
    pub gains_per_rev: Vec<(f64, f64)>,
    /// RMS error of the observer's `q_j` at the thesis stations against the true `q_j` recorded
    /// through the same pre-filter (after 1 s), per mode (modal units).
    pub observer_rms_error: Vec<f64>,
    /// Coefficients against expectations.
    pub coefficients: Vec<CoefficientRow>,
    /// How the expectations were obtained.
    pub expectation_note: String,
    /// Record length, s.
    pub duration_s: f64,
    /// Verdicts: sensors, observer, coefficients.
    pub verdicts: Vec<String>,
    /// Time series (not in metrics.json).
    #[serde(skip)]
    pub series: Vec<TimeSeries>,
}

/// Run the prdl study (hover, multisine collective, thesis stations).
///
/// # Errors
/// [`StudyError`] when a design, simulation or fit fails.
pub fn prdl(
    setup: &Setup,
    options: &StudyOptions,
    progress: &mut dyn FnMut(Stage, f64),
) -> Result<PrdlStudy, StudyError> {
    progress(Stage::Sensors, 0.0);
    let omega = setup.rotor.speed();
    let modes = setup.blade.modes_at(omega)?;
    if modes.count() < 2 || setup.sensors.len() < 4 {
        return Err(StudyError::Setup(format!(
            "the prdl study needs 2 modes and 4 sensors; the configuration has {} and {}",
            modes.count(),
            setup.sensors.len()
        )));
    }
    let k = 2;
    let r = setup.rotor.radius();
    let set = |name: &str, stations_m: &[f64]| -> Result<SensorSet, StudyError> {
        let a = SensorArray::new(&modes, stations_m)?;
        Ok(SensorSet {
            name: name.into(),
            stations: stations_m.iter().map(|x| x / r).collect(),
            condition_number: a.condition_number(k),
            condition_number_dimensional: a.condition_number_dimensional(k),
            observer_rms_error: Vec::new(),
        })
    };
    let thesis = set("thesis", &setup.sensors)?;
    let mut spec = PlacementSpec::new(4, k, SpilloverArrangement::Kinematic, Objective::Condition);
    spec.bounds = (setup.rotor.hinge_offset() / r + 0.02, 1.0);
    let rep = place(&modes, &spec)?;
    let rec_m: Vec<f64> = rep.best.stations.iter().map(|x| x * r).collect();
    let recommended = set("recommended", &rec_m)?;
    progress(Stage::Sensors, 1.0);

    progress(Stage::Periodic, 0.0);
    let duration = if options.quick { 6.0 } else { 20.0 };
    let mut s = setup.clone();
    s.flight.advance_ratio = 0.0;
    s.simulation.duration = duration;
    s.simulation.rate = PRDL_RATE;
    s.simulation.seed = options.seed;
    s.simulation.initial.periodic = true;
    s.simulation.measurement = MeasurementSpec {
        anti_alias: Some((PREFILTER_HZ, 4)),
        ..MeasurementSpec::default()
    };
    let freqs: Vec<f64> = (0..10).map(|i| (0.3 + 0.9 * i as f64) * omega).collect();
    s.simulation.pitch = vec![PitchInput {
        signal: PitchSignal::Multisine {
            amplitude: 0.5f64.to_radians(),
            phases: schroeder_phases(freqs.len()),
            frequencies: freqs,
        },
        target: PitchTarget::Collective,
        start: 0.0,
    }];
    let (run, q, qd, qdd, obs) = observe(&s, &modes, &setup.sensors, &mut |f| {
        progress(Stage::Periodic, 0.4 * f)
    })?;
    let n = run.sink.rows();
    let skip = PRDL_RATE as usize;
    let truth = |name: &str, j: usize| run.col(&format!("b1_{name}{}", j + 1))[skip..].to_vec();
    let tq: Vec<Vec<f64>> = (0..k).map(|j| truth("q", j)).collect();
    let tqd: Vec<Vec<f64>> = (0..k).map(|j| truth("qd", j)).collect();
    let tqdd: Vec<Vec<f64>> = (0..k).map(|j| truth("qdd", j)).collect();
    // The observer sees the modes through the pre-filter: judge it against the true modal
    // coordinates recorded through the same filter, so its error is spillover and the
    // observer's own dynamics, not the filter's lag.
    let tq_recorded: Vec<Vec<f64>> = {
        let raw: Vec<Vec<f64>> = (0..k).map(|j| run.col(&format!("b1_q{}", j + 1))).collect();
        let refs: Vec<&[f64]> = raw.iter().map(|v| v.as_slice()).collect();
        record_through_chain(&s.simulation.measurement, PRDL_RATE, PRDL_RATE, n, &refs)
            .into_iter()
            .map(|v| v[skip..].to_vec())
            .collect()
    };
    let observer_rms_error: Vec<f64> = (0..k)
        .map(|j| observer_rms_error_of(&q, &tq_recorded, skip, j))
        .collect();
    // The two sensor sets compared where the condition number matters: with accelerometer noise
    // at SENSOR_COMPARISON_SNR_DB (same seed), observer designed for each set.
    let mut noisy = s.clone();
    noisy.simulation.measurement.snr_db = Some(SENSOR_COMPARISON_SNR_DB);
    let mut noisy_error = |stations: &[f64], at: f64| -> Result<Vec<f64>, StudyError> {
        let (_, qn, ..) = observe(&noisy, &modes, stations, &mut |f| {
            progress(Stage::Periodic, at + 0.2 * f)
        })?;
        Ok((0..k)
            .map(|j| observer_rms_error_of(&qn, &tq_recorded, skip, j))
            .collect())
    };
    let mut thesis = thesis;
    thesis.observer_rms_error = noisy_error(&setup.sensors, 0.4)?;
    let mut recommended = recommended;
    recommended.observer_rms_error = noisy_error(&rec_m, 0.6)?;
    let psi = unwrap(&run.col("azimuth_rad"))[skip..].to_vec();
    let om = vec![omega; n - skip];
    let pitch = run.col("b1_pitch_rad");
    let theta = pitch[skip..].to_vec();
    // The observer's states come from accelerations behind the 25 Hz pre-filter, so the pitch
    // they are regressed on goes through the same filter (as the data system records it): the
    // filter's lag is then common to both sides of the flap equation and cancels.
    let theta_recorded = record_through_chain(
        &s.simulation.measurement,
        PRDL_RATE,
        PRDL_RATE,
        n,
        &[&pitch],
    )
    .swap_remove(0)[skip..]
        .to_vec();
    let pspec = PeriodicSpec {
        n_modes: k,
        harmonics: 1,
        coupled: true,
        with_constant: true,
        lambda: 1.0,
        p0: 1e6,
    };
    let refs = |v: &[Vec<f64>]| -> Vec<Vec<f64>> { v.to_vec() };
    let fit = |qv: Vec<Vec<f64>>, qdv: Vec<Vec<f64>>, qddv: Vec<Vec<f64>>, theta: &[f64]| {
        let a: Vec<&[f64]> = qv.iter().map(|v| v.as_slice()).collect();
        let b: Vec<&[f64]> = qdv.iter().map(|v| v.as_slice()).collect();
        let c: Vec<&[f64]> = qddv.iter().map(|v| v.as_slice()).collect();
        fit_periodic(
            pspec.clone(),
            PeriodicSamples {
                psi: &psi,
                omega: &om,
                q: &a,
                qdot: &b,
                qddot: &c,
                theta,
            },
        )
    };
    let from_truth = fit(refs(&tq), refs(&tqd), refs(&tqdd), &theta)?;
    let cut = |v: &[Vec<f64>]| -> Vec<Vec<f64>> { v.iter().map(|x| x[skip..].to_vec()).collect() };
    let from_obs = fit(cut(&q), cut(&qd), cut(&qdd), &theta_recorded)?;
    progress(Stage::Periodic, 0.9);

    // Expected hover values from the simulator's strip theory (docs/model.md §5), per mode j:
    // M_k = ν_j², M_c = ½ρca B¹_jj / M_j + 2ζ_j ν_j, M_θ = ½ρca A²_j / (R M_j).
    let span = SpanIntegrals::new(&modes, setup.rotor.root_cutout());
    let half_rca = 0.5 * setup.air_density * setup.rotor.chord() * setup.rotor.lift_slope();
    let mut coefficients = Vec::new();
    for j in 0..k {
        let m = &modes.modes[j];
        let nu = m.frequency / omega;
        let expected = [
            nu * nu,
            half_rca * span.b(j, j)[1] / m.generalised_mass + 2.0 * m.damping_ratio * nu,
            half_rca * span.a(j)[2] / (r * m.generalised_mass),
        ];
        let ct = &from_truth.coefficients[j];
        let co = &from_obs.coefficients[j];
        // Coupled regression: mode j's own terms are entry j (the others are the couplings).
        let got = |c: &crate::ident::ModeCoefficients, i: usize| match i {
            0 => c.stiffness[j].constant,
            1 => c.damping[j].constant,
            _ => c.pitch.constant,
        };
        for (i, name) in ["M_k", "M_c", "M_θ"].iter().enumerate() {
            coefficients.push(CoefficientRow {
                mode: j + 1,
                coefficient: name.to_string(),
                expected: expected[i],
                from_true_states: got(ct, i),
                from_observer: got(co, i),
            });
        }
    }
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-12);
    let worst_truth = coefficients
        .iter()
        .map(|c| rel(c.from_true_states, c.expected))
        .fold(0.0, f64::max);
    let worst_obs = coefficients
        .iter()
        .map(|c| rel(c.from_observer, c.expected))
        .fold(0.0, f64::max);
    let t = run.col("time_s");
    let series = vec![TimeSeries {
        name: "prdl_observer".into(),
        columns: vec![
            "time_s".into(),
            "q1_true".into(),
            "q1_estimated".into(),
            "q2_true".into(),
            "q2_estimated".into(),
        ],
        values: vec![
            t,
            run.col("b1_q1"),
            q[0].clone(),
            run.col("b1_q2"),
            q[1].clone(),
        ],
    }];
    progress(Stage::Periodic, 1.0);
    Ok(PrdlStudy {
        options: options.clone(),
        rotor_speed: omega,
        frequencies_per_rev: (0..modes.count()).map(|j| modes.frequency_ratio(j)).collect(),
        verdicts: vec![
            format!(
                "Thesis stations: condition number {:.1} (non-dimensional), {:.3e} (SI); the condition-number placement {} R reaches {:.1}.",
                thesis.condition_number,
                thesis.condition_number_dimensional,
                recommended.stations.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", "),
                recommended.condition_number
            ),
            format!(
                "Kinematic observer with the thesis gains behind the 25 Hz pre-filter, against the true modes seen through the same filter: noise-free, flap {:.2e} and bending {:.2e} (modal units); with {} dB accelerometer noise, flap {:.2e} and bending {:.2e} at the thesis stations, {:.2e} and {:.2e} at the recommended ones.",
                observer_rms_error[0],
                observer_rms_error[1],
                SENSOR_COMPARISON_SNR_DB,
                thesis.observer_rms_error[0],
                thesis.observer_rms_error[1],
                recommended.observer_rms_error[0],
                recommended.observer_rms_error[1],
            ),
            format!(
                "UDU' periodic regression: within {:.2}% of the strip-theory expectations from the true states, within {:.2}% from the observer's (coupled regression: each mode's equation has both modes' q and q̇, as the strip theory couples them; the pitch regressed on goes through the same 25 Hz pre-filter as the accelerations).",
                100.0 * worst_truth,
                100.0 * worst_obs
            ),
        ],
        sensor_sets: vec![thesis, recommended],
        placement_objective: format!(
            "condition number of the non-dimensional sensitivity matrix (K = 2, 4 sensors, kinematic arrangement), J = {:.3}",
            rep.best.objective
        ),
        printed_matrix_note: "The thesis's printed matrix (§5.1) equals Ω²[r η', η] with Ω in Hz, i.e. it mixes units (docs/model.md §3.1; sensor/tests.rs checks it). The condition numbers above use the consistent non-dimensional form [r̄ dη/dr̄, η] (accelerations over Ω²R, time ψ) and the SI form.".into(),
        gains_per_rev: obs.report().gains_per_rev.clone(),
        observer_rms_error,
        coefficients,
        expectation_note: "docs/model.md §6.4 gives M_k = ν², M_c = M_θ = γ/8 for a rigid flap. For the hingeless blade the same strip theory the simulator integrates gives, per mode j, M_k = ν_j² (rotating frequency ratio), M_c = ½ρca B¹_jj/M_j + 2ζ_jν_j and M_θ = ½ρca A²_j/(R M_j), with B¹_jj = ∫ η_j² r dr and A²_j = ∫ η_j r² dr over the aerodynamic span and M_j the generalised mass (both reduce to γ/8 for a rigid flap with e = 0). Computed with rotor::SpanIntegrals; hover, the regression's constant terms.".into(),
        duration_s: duration,
        series,
    })
}

/// Observer output `(run, q, q̇, q̈_m)` per mode, and the observer.
type Observed = (
    Run,
    Vec<Vec<f64>>,
    Vec<Vec<f64>>,
    Vec<Vec<f64>>,
    KinematicObserver,
);

/// Simulate `s` with sensors at `stations_m` (m) and run the two-mode kinematic observer with the
/// thesis gains on blade 1's accelerations.
fn observe(
    s: &Setup,
    modes: &BladeModes,
    stations_m: &[f64],
    progress: &mut dyn FnMut(f64),
) -> Result<Observed, StudyError> {
    let k = 2;
    let mut s = s.clone();
    s.sensors = stations_m.to_vec();
    let run = simulate(&s, progress)?;
    let mut obs = KinematicObserverSpec::new(
        k,
        stations_m.to_vec(),
        ObserverGains::thesis(),
        4,
        PRDL_RATE,
    )
    .design(modes)?;
    let acc = run.accelerations(stations_m.len());
    let az = run.col("azimuth_rad");
    let n = az.len();
    let mut out = ModalEstimate::new(k);
    let empty = || {
        (0..k)
            .map(|_| Vec::with_capacity(n))
            .collect::<Vec<Vec<f64>>>()
    };
    let (mut q, mut qd, mut qdd) = (empty(), empty(), empty());
    let mut sample = vec![0.0; acc.len()];
    for t in 0..n {
        for (i, s) in sample.iter_mut().enumerate() {
            *s = acc[i][t];
        }
        obs.step(&sample, az[t], &mut out);
        for j in 0..k {
            q[j].push(out.position[j]);
            qd[j].push(out.velocity[j]);
            qdd[j].push(obs.measured()[2 * j + 1]);
        }
    }
    Ok((run, q, qd, qdd, obs))
}

fn observer_rms_error_of(q: &[Vec<f64>], tq: &[Vec<f64>], skip: usize, j: usize) -> f64 {
    let n = tq[j].len();
    super::common::rms_diff(&q[j][skip..], &tq[j], 0..n)
}
