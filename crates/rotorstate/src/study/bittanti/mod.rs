//! The experiments of Bittanti & Lovera (§VI–VIII, Tables 1–4) on the `bittanti-lovera` rotor,
//! one file per section. Each section returns its numbers and a typed verdict (`reproduced`
//! with the figures behind it); the words and the HTML are the report crate's.

mod identification;
mod placement;
mod robustness;
mod table1;
mod transients;

use num_complex::Complex64;
use serde::Serialize;

use super::common::StudyRecord;
use super::{Stage, StudyError, StudyOptions};
use crate::blade::BladeModes;
use crate::estimate::{AlphaSpec, ComplexValue, ErrorMetric, InverseFilter, InverseFilterSpec};
use crate::scenario::Setup;
use crate::sim::MeasurementSpec;

pub use identification::{IdentRow, Identification, IdentificationVerdict};
pub use placement::{PlacementSection, PlacementVerdict};
pub use robustness::{
    monte_carlo_seed, MonteCarlo, MonteCarloRun, MonteCarloSpec, Percentiles, Robustness,
    RobustnessRow, RobustnessVerdict, MONTE_CARLO_SNR_DB, MONTE_CARLO_STATION_STD,
};
pub use table1::{Table1, Table1Verdict};
pub use transients::{EstimatorRun, HarmonicComparison, Transients, TransientsVerdict};

/// Root and tip stations of the paper, radius fractions `x/R` (Table 1: 10% R and 90% R).
pub const ROOT_STATION: f64 = 0.1;
/// See [`ROOT_STATION`].
pub const TIP_STATION: f64 = 0.9;
/// Highest harmonic used by the estimators' error reports and the harmonic fits.
pub const HARMONICS: usize = 4;
/// Error bound `E` of the inverse filter's design rule (docs/model.md §3.2), magnitude metric.
pub const ALPHA_ERROR_BOUND: f64 = 0.05;
/// Lowest `simulation.rate` the study accepts, Hz: the identification records are
/// taken at that rate through the [`ANTI_ALIAS_HZ`] filter and resampled to [`IDENT_RATE`].
pub const MIN_STUDY_RATE: f64 = 2.0 * IDENT_RATE;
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

/// Everything the `bittanti-lovera` study found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BittantiLoveraStudy {
    /// Options used.
    pub options: StudyOptions,
    /// Rotating frequencies of the simulated modes, per rev.
    pub frequencies_per_rev: Vec<f64>,
    /// Rotor speed `Ω`, rad/s.
    pub rotor_speed: f64,
    /// Output rate of the §VI and Table 1 runs and record rate of §VII (`simulation.rate`), Hz.
    pub sample_rate_hz: f64,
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
    pub records: Vec<StudyRecord>,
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
/// inputs, start on the periodic response. §VI and Table 1 run at `simulation.rate` (the
/// paper's 1000 Hz by default), §VII at [`IDENT_RATE`].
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

/// The blade's modes at the rotor speed, once the setup is one the study can run: a rate of at
/// least [`MIN_STUDY_RATE`] and 3 modes or more.
fn check_study_setup(setup: &Setup) -> Result<BladeModes, StudyError> {
    if setup.simulation.rate < MIN_STUDY_RATE {
        return Err(StudyError::Setup(format!(
            "simulation.rate = {} Hz is too low for the bittanti-lovera study: expected at least {MIN_STUDY_RATE} Hz (twice the {IDENT_RATE} Hz identification rate)",
            setup.simulation.rate
        )));
    }
    let modes = setup.blade.modes_at(setup.rotor.speed())?;
    if modes.count() < 3 {
        return Err(StudyError::Setup(format!(
            "the bittanti-lovera study needs at least 3 blade modes (K = 2 plus spillover); blade.modes = {}",
            modes.count()
        )));
    }
    Ok(modes)
}

/// Run the paper's experiments (module docs of [`crate::study`]); `progress(stage, fraction)`.
/// The sections run in the order Table 1, placement (from Table 1's harmonics), §VI, §VII,
/// §VIII (from §VII's case A).
///
/// # Errors
/// [`StudyError`] when a simulation, design or fit fails (the configuration is assumed checked).
pub fn bittanti_lovera(
    setup: &Setup,
    options: &StudyOptions,
    progress: &mut dyn FnMut(Stage, f64),
) -> Result<BittantiLoveraStudy, StudyError> {
    let modes = check_study_setup(setup)?;
    let omega = setup.rotor.speed();
    let mu = if setup.flight.advance_ratio > 0.0 {
        setup.flight.advance_ratio
    } else {
        options.forward_advance_ratio
    };
    let mut forward = setup.clone();
    forward.flight.advance_ratio = mu;

    let (table1, true_harmonics) = table1::run(&forward, &modes, options, progress)?;
    let placement = placement::run(&modes, &true_harmonics, mu, progress)?;
    let (transients, mut records) = transients::run(setup, &forward, &modes, options, progress)?;
    let ident = identification::IdentCase::paper(setup, &modes, options.ident_s);
    let (identification, ident_records) = identification::run(&ident, options, progress)?;
    records.extend(ident_records);
    let robustness = robustness::run(&ident, &identification, options, progress)?;

    Ok(BittantiLoveraStudy {
        options: options.clone(),
        frequencies_per_rev: (0..modes.count())
            .map(|j| modes.frequency_ratio(j))
            .collect(),
        rotor_speed: omega,
        sample_rate_hz: setup.simulation.rate,
        transients,
        table1,
        placement,
        identification,
        robustness,
        records,
    })
}
