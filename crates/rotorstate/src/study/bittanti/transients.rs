//! §VI: the kinematic observer (rigid and flexible blade) and the inverse filter (K = 1, 2) from
//! non-zero initial conditions in forward flight.

use serde::Serialize;

use super::{cv, design_inverse, radii, run_setup, HARMONICS, ROOT_STATION, TIP_STATION};
use crate::blade::BladeModes;
use crate::estimate::{
    estimate_batch, fit_harmonics, ComplexValue, Estimator, KinematicObserverSpec, ObserverGains,
};
use crate::record::Derivative;
use crate::scenario::Setup;
use crate::study::common::{
    rms_diff, simulate, study_record, unwrap, Run, StudyRecord, ESTIMATED, TRUE,
};
use crate::study::{Stage, StudyError, StudyOptions};

/// Initial offsets added to the periodic start, per mode: flap 0.03 rad, first bending
/// 0.005 (tip deflection / R), none on higher modes.
const OFFSETS: [f64; 2] = [0.03, 0.005];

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
    /// The verdict (its words are the report's; not a metrics field).
    #[serde(skip)]
    pub verdict: TransientsVerdict,
}

/// The §VI verdict: reproduced when the K = 2 filter's steady flapping error is below the
/// K = 1 filter's (estimating the first bending mode removes its spillover). The figures are the
/// steady-state RMS flapping errors `rms_error_steady[0]` of each run, rad (NaN if absent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransientsVerdict {
    /// `inverse_k2 < inverse_k1`.
    pub reproduced: bool,
    /// Inverse filter K = 1.
    pub inverse_k1: f64,
    /// Inverse filter K = 2.
    pub inverse_k2: f64,
    /// Kinematic observer on the rigid blade.
    pub kinematic_rigid: f64,
    /// Kinematic observer on the flexible blade.
    pub kinematic_flexible: f64,
}

impl TransientsVerdict {
    fn of(runs: &[EstimatorRun]) -> TransientsVerdict {
        let steady = |key: &str| {
            runs.iter()
                .find(|r| r.key == key)
                .map(|r| r.rms_error_steady[0])
                .unwrap_or(f64::NAN)
        };
        let (k1, k2) = (steady("inverse_k1"), steady("inverse_k2"));
        TransientsVerdict {
            reproduced: k2 < k1,
            inverse_k1: k1,
            inverse_k2: k2,
            kinematic_rigid: steady("kinematic_rigid"),
            kinematic_flexible: steady("kinematic_flexible"),
        }
    }
}

/// One §VI case: which estimator on which run, with which sensors.
struct Case<'a> {
    key: &'static str,
    label: &'static str,
    run: &'a Run,
    estimator: &'a mut dyn Estimator,
    channels: Vec<usize>,
    alpha_per_rev: Option<f64>,
}

/// Run §VI: a flexible (all modes) and a rigid (flap only) blade from offset initial states.
pub(super) fn run(
    setup: &Setup,
    forward: &Setup,
    modes: &BladeModes,
    options: &StudyOptions,
    progress: &mut dyn FnMut(Stage, f64),
) -> Result<(Transients, Vec<StudyRecord>), StudyError> {
    progress(Stage::Transients, 0.0);
    let omega = setup.rotor.speed();
    let offsets: Vec<f64> = (0..modes.count())
        .map(|j| OFFSETS.get(j).copied().unwrap_or(0.0))
        .collect();
    let stations = [ROOT_STATION, TIP_STATION];
    let (flex_setup, rigid_setup) = offset_setups(setup, forward, &stations, &offsets, options);
    let rigid_modes = rigid_setup.blade.modes_at(omega)?;
    let flex = simulate(&flex_setup, &mut |f| progress(Stage::Transients, 0.3 * f))?;
    let rigid = simulate(&rigid_setup, &mut |f| {
        progress(Stage::Transients, 0.3 + 0.3 * f)
    })?;
    let xs = radii(setup, &stations);
    let fs = setup.simulation.rate;
    let kinematic = |m: &BladeModes| {
        KinematicObserverSpec::new(1, xs.clone(), ObserverGains::thesis(), HARMONICS, fs)
            .design(&m.truncated(1)?)
            .map_err(StudyError::from)
    };
    let mut kin_rigid = kinematic(&rigid_modes)?;
    let mut kin_flex = kinematic(modes)?;
    let mut inv1 = design_inverse(1, vec![xs[0]], fs, modes)?;
    let mut inv2 = design_inverse(2, xs.clone(), fs, modes)?;
    let (a1, a2) = (inv1.alpha() / omega, inv2.alpha() / omega);
    let cases = vec![
        Case {
            key: "kinematic_rigid",
            label: "Kinematic observer, rigid blade, two sensors",
            run: &rigid,
            estimator: &mut kin_rigid,
            channels: vec![0, 1],
            alpha_per_rev: None,
        },
        Case {
            key: "kinematic_flexible",
            label: "Kinematic observer, flexible blade (4 modes), two sensors",
            run: &flex,
            estimator: &mut kin_flex,
            channels: vec![0, 1],
            alpha_per_rev: None,
        },
        Case {
            key: "inverse_k1",
            label: "Inverse filter K = 1, one sensor (10% R)",
            run: &flex,
            estimator: &mut inv1,
            channels: vec![0],
            alpha_per_rev: Some(a1),
        },
        Case {
            key: "inverse_k2",
            label: "Inverse filter K = 2, two sensors (10% R, 90% R)",
            run: &flex,
            estimator: &mut inv2,
            channels: vec![0, 1],
            alpha_per_rev: Some(a2),
        },
    ];
    let mut runs = Vec::new();
    let mut records = Vec::new();
    for case in cases {
        let (run, record) = run_case(case, &stations)?;
        runs.push(run);
        records.push(record);
    }
    let transients = Transients {
        advance_ratio: forward.flight.advance_ratio,
        initial_offsets: offsets,
        duration_s: options.transient_s,
        verdict: TransientsVerdict::of(&runs),
        runs,
    };
    progress(Stage::Transients, 1.0);
    Ok((transients, records))
}

/// The flexible and the rigid blade's setups, both started at the periodic response plus
/// `offsets`.
fn offset_setups(
    setup: &Setup,
    forward: &Setup,
    stations: &[f64],
    offsets: &[f64],
    options: &StudyOptions,
) -> (Setup, Setup) {
    let with_offsets = |s: &mut Setup, nm: usize| {
        let b = s.rotor.blades();
        s.simulation.initial.q = (0..b).flat_map(|_| offsets[..nm].to_vec()).collect();
    };
    let mut flex = run_setup(
        forward,
        stations,
        options.transient_s,
        forward.simulation.rate,
        options.seed,
    );
    with_offsets(&mut flex, offsets.len());
    let mut rigid = flex.clone();
    rigid.blade = setup.blade.with_mode_count(1);
    rigid.simulation.initial.qd = vec![0.0; rigid.rotor.blades()];
    with_offsets(&mut rigid, 1);
    (flex, rigid)
}

/// Run one estimator over its record: errors over the whole record and its second half, the
/// flapping harmonics over the second half, and the record of true and estimated modes.
fn run_case(case: Case<'_>, stations: &[f64]) -> Result<(EstimatorRun, StudyRecord), StudyError> {
    let Case {
        key,
        label,
        run,
        estimator,
        channels,
        alpha_per_rev,
    } = case;
    let acc = run.accelerations(2);
    let ch: Vec<&[f64]> = channels.iter().map(|&i| acc[i].as_slice()).collect();
    let az = run.azimuth();
    let out = estimate_batch(estimator, &ch, &az);
    let k = estimator.modes();
    let n = az.len();
    let half = n / 2..n;
    let psi = unwrap(&az);
    let mut columns = Vec::new();
    let (mut rms, mut rms_steady) = (Vec::new(), Vec::new());
    for j in 0..k {
        let truth = run.modal(j + 1, Derivative::Position);
        rms.push(rms_diff(&out.position[j], &truth, 0..n));
        rms_steady.push(rms_diff(&out.position[j], &truth, half.clone()));
        columns.push((TRUE[j], truth));
        columns.push((ESTIMATED[j], out.position[j].clone()));
    }
    let th = fit_harmonics(&columns[0].1[half.clone()], &psi[half.clone()], HARMONICS);
    let eh = fit_harmonics(&out.position[0][half.clone()], &psi[half], HARMONICS);
    let harmonics = (0..=HARMONICS)
        .map(|h| HarmonicComparison {
            mode: 1,
            harmonic: h,
            truth: cv(th[h]),
            estimate: cv(eh[h]),
            error: (eh[h] - th[h]).norm(),
        })
        .collect();
    let record = study_record(&format!("transient_{key}"), run.time(), columns)?;
    let estimator_run = EstimatorRun {
        key: key.into(),
        label: label.into(),
        simulated_modes: run.summary.modes,
        estimated_modes: k,
        stations: channels.iter().map(|&i| stations[i]).collect(),
        alpha_per_rev,
        rms_error: rms,
        rms_error_steady: rms_steady,
        harmonics,
    };
    Ok((estimator_run, record))
}
