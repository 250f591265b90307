//! The thesis's chapter 5 path on simulated data of the Princeton rotor: four accelerometers,
//! condition numbers, the kinematic observer with the thesis's gains behind a 25 Hz pre-filter,
//! and the recursive UDUᵀ estimate of the periodic flap and bending coefficients.

use serde::Serialize;

use super::common::{simulate, study_record, unwrap, Run, StudyRecord, ESTIMATED, TRUE};
use super::{Stage, StudyError, StudyOptions};
use crate::blade::BladeModes;
use crate::estimate::{
    Estimator, KinematicObserver, KinematicObserverSpec, ModalEstimate, ObserverGains,
};
use crate::ident::{fit_periodic, PeriodicSamples, PeriodicSpec};
use crate::placement::{place, Objective, PlacementSpec};
use crate::record::Derivative;
use crate::rotor::pitch::schroeder_phases;
use crate::rotor::{PitchInput, PitchSignal, PitchTarget, SpanIntegrals};
use crate::scenario::Setup;
use crate::sensor::SensorArray;
use crate::sim::measurement::record_through_chain;
use crate::sim::MeasurementSpec;
use crate::spillover::SpilloverArrangement;

/// The thesis's pre-filter cut-off, Hz.
pub const PREFILTER_HZ: f64 = 25.0;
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
    /// Sample rate of the runs (`simulation.rate`), Hz.
    pub sample_rate_hz: f64,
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
    /// The verdicts of the three sections (their words are the report's; in metrics.json as
    /// `verdicts`, written by the report crate).
    #[serde(skip)]
    pub verdict: PrdlVerdict,
    /// Time series (not in metrics.json).
    #[serde(skip)]
    pub records: Vec<StudyRecord>,
}

/// Largest relative error of an identified coefficient against its strip-theory expectation,
/// from the observer's states, for the periodic regression to count as reproduced.
pub const COEFFICIENT_TOLERANCE: f64 = 0.01;

/// The prdl study's verdicts, one per section.
#[derive(Debug, Clone, PartialEq)]
pub struct PrdlVerdict {
    /// The four accelerometers.
    pub sensors: SensorsVerdict,
    /// The kinematic observer.
    pub observer: ObserverVerdict,
    /// The UDU' periodic regression.
    pub coefficients: CoefficientsVerdict,
}

/// Reproduced when the condition-number placement is no worse conditioned than the thesis's
/// stations (non-dimensional condition numbers).
#[derive(Debug, Clone, PartialEq)]
pub struct SensorsVerdict {
    /// `recommended ≤ thesis`.
    pub reproduced: bool,
    /// The thesis stations' condition number, non-dimensional.
    pub thesis_condition: f64,
    /// The same in SI units.
    pub thesis_condition_dimensional: f64,
    /// The recommended stations, `x/R`.
    pub recommended_stations: Vec<f64>,
    /// Their condition number, non-dimensional.
    pub recommended_condition: f64,
}

/// Reproduced when, with accelerometer noise, the better-conditioned recommended stations
/// estimate the flap mode better than the thesis stations. RMS errors in modal units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverVerdict {
    /// `recommended_noisy[0] < thesis_noisy[0]`.
    pub reproduced: bool,
    /// Noise-free, thesis stations: flap, bending.
    pub noise_free: [f64; 2],
    /// Accelerometer SNR of the noisy runs, dB.
    pub snr_db: f64,
    /// Noisy, thesis stations: flap, bending.
    pub thesis_noisy: [f64; 2],
    /// Noisy, recommended stations: flap, bending.
    pub recommended_noisy: [f64; 2],
}

/// Reproduced when every coefficient from the observer's states is within
/// [`COEFFICIENT_TOLERANCE`] of its expectation. Errors relative, `|got − expected| / |expected|`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoefficientsVerdict {
    /// `worst_from_observer ≤ COEFFICIENT_TOLERANCE`.
    pub reproduced: bool,
    /// Largest relative error from the true states.
    pub worst_from_true_states: f64,
    /// Largest relative error from the observer's states.
    pub worst_from_observer: f64,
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
    let (mut thesis, mut recommended, recommended_m, objective) = sensor_sets(setup, &modes)?;
    progress(Stage::Sensors, 1.0);

    progress(Stage::Periodic, 0.0);
    let duration = if options.quick { 6.0 } else { 20.0 };
    let s = hover_setup(setup, duration, options.seed);
    let (run, q, qd, qdd, obs) = observe(&s, &modes, &setup.sensors, &mut |f| {
        progress(Stage::Periodic, 0.4 * f)
    })?;
    // One second of start-up left out.
    let skip = s.simulation.rate.round() as usize;
    let tq_recorded = recorded_modes(&s, &run, skip);
    let observer_rms_error: Vec<f64> = (0..K)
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
        Ok((0..K)
            .map(|j| observer_rms_error_of(&qn, &tq_recorded, skip, j))
            .collect())
    };
    thesis.observer_rms_error = noisy_error(&setup.sensors, 0.4)?;
    recommended.observer_rms_error = noisy_error(&recommended_m, 0.6)?;
    let coefficients = coefficients(setup, &modes, &s, &run, [&q, &qd, &qdd], skip)?;
    progress(Stage::Periodic, 0.9);
    let records = vec![study_record(
        "prdl_observer",
        run.time(),
        vec![
            (TRUE[0], run.modal(1, Derivative::Position)),
            (ESTIMATED[0], q[0].clone()),
            (TRUE[1], run.modal(2, Derivative::Position)),
            (ESTIMATED[1], q[1].clone()),
        ],
    )?];
    let verdict = PrdlVerdict::of(&thesis, &recommended, &observer_rms_error, &coefficients);
    progress(Stage::Periodic, 1.0);
    Ok(PrdlStudy {
        options: options.clone(),
        rotor_speed: omega,
        sample_rate_hz: setup.simulation.rate,
        frequencies_per_rev: (0..modes.count()).map(|j| modes.frequency_ratio(j)).collect(),
        verdict,
        sensor_sets: vec![thesis, recommended],
        placement_objective: format!(
            "condition number of the non-dimensional sensitivity matrix (K = 2, 4 sensors, kinematic arrangement), J = {objective:.3}"
        ),
        printed_matrix_note: PRINTED_MATRIX_NOTE.into(),
        gains_per_rev: obs.report().gains_per_rev.clone(),
        observer_rms_error,
        coefficients,
        expectation_note: EXPECTATION_NOTE.into(),
        duration_s: duration,
        records,
    })
}

/// Modes estimated by the prdl observer (flap and first bending).
const K: usize = 2;

const PRINTED_MATRIX_NOTE: &str = "The thesis's printed matrix (§5.1) equals Ω²[r η', η] with Ω in Hz, i.e. it mixes units (docs/model.md §3.1; sensor/tests.rs checks it). The condition numbers above use the consistent non-dimensional form [r̄ dη/dr̄, η] (accelerations over Ω²R, time ψ) and the SI form.";

const EXPECTATION_NOTE: &str = "docs/model.md §6.4 gives M_k = ν², M_c = M_θ = γ/8 for a rigid flap. For the hingeless blade the same strip theory the simulator integrates gives, per mode j, M_k = ν_j² (rotating frequency ratio), M_c = ½ρca B¹_jj/M_j + 2ζ_jν_j and M_θ = ½ρca A²_j/(R M_j), with B¹_jj = ∫ η_j² r dr and A²_j = ∫ η_j r² dr over the aerodynamic span and M_j the generalised mass (both reduce to γ/8 for a rigid flap with e = 0). Computed with rotor::SpanIntegrals; hover, the regression's constant terms.";

impl PrdlVerdict {
    fn of(
        thesis: &SensorSet,
        recommended: &SensorSet,
        noise_free: &[f64],
        coefficients: &[CoefficientRow],
    ) -> PrdlVerdict {
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-12);
        let worst = |got: fn(&CoefficientRow) -> f64| {
            coefficients
                .iter()
                .map(|c| rel(got(c), c.expected))
                .fold(0.0, f64::max)
        };
        let worst_obs = worst(|c| c.from_observer);
        let two = |v: &[f64]| [v[0], v[1]];
        PrdlVerdict {
            sensors: SensorsVerdict {
                reproduced: recommended.condition_number <= thesis.condition_number,
                thesis_condition: thesis.condition_number,
                thesis_condition_dimensional: thesis.condition_number_dimensional,
                recommended_stations: recommended.stations.clone(),
                recommended_condition: recommended.condition_number,
            },
            observer: ObserverVerdict {
                reproduced: recommended.observer_rms_error[0] < thesis.observer_rms_error[0],
                noise_free: two(noise_free),
                snr_db: SENSOR_COMPARISON_SNR_DB,
                thesis_noisy: two(&thesis.observer_rms_error),
                recommended_noisy: two(&recommended.observer_rms_error),
            },
            coefficients: CoefficientsVerdict {
                reproduced: worst_obs <= COEFFICIENT_TOLERANCE,
                worst_from_true_states: worst(|c| c.from_true_states),
                worst_from_observer: worst_obs,
            },
        }
    }
}

/// The thesis's stations and the condition-number placement (observer errors still empty), the
/// placement's stations in m and its objective.
fn sensor_sets(
    setup: &Setup,
    modes: &BladeModes,
) -> Result<(SensorSet, SensorSet, Vec<f64>, f64), StudyError> {
    let r = setup.rotor.radius();
    let set = |name: &str, stations_m: &[f64]| -> Result<SensorSet, StudyError> {
        let a = SensorArray::new(modes, stations_m)?;
        Ok(SensorSet {
            name: name.into(),
            stations: stations_m.iter().map(|x| x / r).collect(),
            condition_number: a.condition_number(K),
            condition_number_dimensional: a.condition_number_dimensional(K),
            observer_rms_error: Vec::new(),
        })
    };
    let thesis = set("thesis", &setup.sensors)?;
    let mut spec = PlacementSpec::new(4, K, SpilloverArrangement::Kinematic, Objective::Condition);
    spec.bounds = (setup.rotor.hinge_offset() / r + 0.02, 1.0);
    let rep = place(modes, &spec)?;
    let rec_m: Vec<f64> = rep.best.stations.iter().map(|x| x * r).collect();
    let recommended = set("recommended", &rec_m)?;
    Ok((thesis, recommended, rec_m, rep.best.objective))
}

/// Hover, `duration` s at `simulation.rate` through the [`PREFILTER_HZ`] pre-filter, with a
/// ten-component multisine collective (0.3 to 8.4 /rev, 0.5° each, Schroeder phases).
fn hover_setup(setup: &Setup, duration: f64, seed: u64) -> Setup {
    let omega = setup.rotor.speed();
    let mut s = setup.clone();
    s.flight.advance_ratio = 0.0;
    s.simulation.duration = duration;
    s.simulation.seed = seed;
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
    s
}

/// The true modal coordinates recorded through the pre-filter, after `skip` samples. The
/// observer sees the modes through the pre-filter: judging it against these makes its error
/// spillover and the observer's own dynamics, not the filter's lag.
fn recorded_modes(s: &Setup, run: &Run, skip: usize) -> Vec<Vec<f64>> {
    let raw: Vec<Vec<f64>> = (1..=K)
        .map(|j| run.modal(j, Derivative::Position))
        .collect();
    let refs: Vec<&[f64]> = raw.iter().map(|v| v.as_slice()).collect();
    record_through_chain(
        &s.simulation.measurement,
        s.simulation.rate,
        s.simulation.rate,
        run.sink.rows(),
        &refs,
    )
    .into_iter()
    .map(|v| v[skip..].to_vec())
    .collect()
}

/// The UDU' periodic regression from the true states and from the observer's `[q, q̇, q̈_m]`,
/// against the strip-theory expectations.
fn coefficients(
    setup: &Setup,
    modes: &BladeModes,
    s: &Setup,
    run: &Run,
    observed: [&[Vec<f64>]; 3],
    skip: usize,
) -> Result<Vec<CoefficientRow>, StudyError> {
    let n = run.sink.rows();
    let truth = |d: Derivative| -> Vec<Vec<f64>> {
        (1..=K).map(|j| run.modal(j, d)[skip..].to_vec()).collect()
    };
    let psi = unwrap(&run.azimuth())[skip..].to_vec();
    let om = vec![setup.rotor.speed(); n - skip];
    let pitch = run.pitch();
    let theta = pitch[skip..].to_vec();
    // The observer's states come from accelerations behind the 25 Hz pre-filter, so the pitch
    // they are regressed on goes through the same filter (as the data system records it): the
    // filter's lag is then common to both sides of the flap equation and cancels.
    let theta_recorded = record_through_chain(
        &s.simulation.measurement,
        s.simulation.rate,
        s.simulation.rate,
        n,
        &[&pitch],
    )
    .swap_remove(0)[skip..]
        .to_vec();
    let pspec = PeriodicSpec {
        n_modes: K,
        harmonics: 1,
        coupled: true,
        with_constant: true,
        lambda: 1.0,
        p0: 1e6,
    };
    let fit = |states: [Vec<Vec<f64>>; 3], theta: &[f64]| {
        let [a, b, c] = states
            .each_ref()
            .map(|v| v.iter().map(|x| x.as_slice()).collect::<Vec<_>>());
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
    let states = [
        truth(Derivative::Position),
        truth(Derivative::Velocity),
        truth(Derivative::Acceleration),
    ];
    let from_truth = fit(states, &theta)?;
    let cut = |v: &[Vec<f64>]| -> Vec<Vec<f64>> { v.iter().map(|x| x[skip..].to_vec()).collect() };
    let from_obs = fit(observed.map(cut), &theta_recorded)?;
    Ok(coefficient_rows(setup, modes, &from_truth, &from_obs))
}

/// Each mode's `M_k`, `M_c`, `M_θ` constant terms from the two fits against the expected hover
/// values of the simulator's strip theory (docs/model.md §5), per mode j: `M_k = ν_j²`,
/// `M_c = ½ρca B¹_jj / M_j + 2ζ_j ν_j`, `M_θ = ½ρca A²_j / (R M_j)`.
fn coefficient_rows(
    setup: &Setup,
    modes: &BladeModes,
    from_truth: &crate::ident::PeriodicFit,
    from_obs: &crate::ident::PeriodicFit,
) -> Vec<CoefficientRow> {
    let omega = setup.rotor.speed();
    let r = setup.rotor.radius();
    let span = SpanIntegrals::new(modes, setup.rotor.root_cutout());
    let half_rca = 0.5 * setup.air_density * setup.rotor.chord() * setup.rotor.lift_slope();
    let mut coefficients = Vec::new();
    for j in 0..K {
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
    coefficients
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
    let k = K;
    let mut s = s.clone();
    s.sensors = stations_m.to_vec();
    let run = simulate(&s, progress)?;
    let mut obs = KinematicObserverSpec::new(
        k,
        stations_m.to_vec(),
        ObserverGains::thesis(),
        4,
        s.simulation.rate,
    )
    .design(modes)?;
    let acc = run.accelerations(stations_m.len());
    let az = run.azimuth();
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
