//! End-to-end studies (issue 6): the experiments of Bittanti & Lovera and the thesis's chapter 5
//! path, composed from the rest of the crate and returned as typed results — numbers, time series
//! for plots and a one-line verdict per section. No I/O, no printing: progress goes through a
//! callback `FnMut(Stage, f64)` (fraction of the stage done, 0..1) so a front end can draw bars.
//!
//! Every number comes from the library's own, separately tested code: the simulator
//! ([`crate::sim`]), the estimators ([`crate::estimate`]), spillover and placement
//! ([`crate::spillover`], [`crate::placement`]) and identification ([`crate::ident`]); this
//! module only sets up runs and collects results.
//!
//! ```no_run
//! use rotorstate::scenario::Config;
//! use rotorstate::study::{bittanti_lovera, StudyOptions};
//!
//! let setup = Config::preset("bittanti-lovera").unwrap().check().unwrap();
//! let study = bittanti_lovera(&setup, &StudyOptions::quick(), &mut |_, _| {}).unwrap();
//! assert!(study.table1.tip_error > study.table1.root_error);
//! ```

mod bittanti;
mod common;
mod prdl;

use serde::Serialize;
use thiserror::Error;

pub use bittanti::{
    bittanti_lovera, BittantiLoveraStudy, EstimatorRun, HarmonicComparison, IdentRow,
    Identification, MonteCarlo, Percentiles, PlacementSection, Robustness, RobustnessRow, Table1,
    Transients,
};
pub use common::TimeSeries;
pub use prdl::{prdl, CoefficientRow, PrdlStudy, SensorSet, SENSOR_COMPARISON_SNR_DB};

/// Why a study could not run.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum StudyError {
    /// The configuration cannot be simulated.
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
    /// An estimator could not be designed.
    #[error(transparent)]
    Estimate(#[from] crate::estimate::EstimateError),
    /// Identification failed.
    #[error(transparent)]
    Ident(#[from] crate::ident::IdentError),
    /// Placement failed.
    #[error(transparent)]
    Placement(#[from] crate::placement::PlacementError),
    /// Blade modes or shape fits failed.
    #[error(transparent)]
    Blade(#[from] crate::blade::BladeError),
    /// A sensor set is unusable.
    #[error(transparent)]
    Sensor(#[from] crate::sensor::SensorError),
    /// The configuration does not suit the study.
    #[error("study: {0}")]
    Setup(String),
}

/// The stages a study reports progress for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Stage {
    /// §VI transients from non-zero initial conditions.
    Transients,
    /// Table 1 and the steady-state harmonic comparison (forward flight).
    Table1,
    /// Spillover along the span and the recommended placement.
    Placement,
    /// §VII identification (ARX, Box–Jenkins).
    Identification,
    /// §VIII robustness.
    Robustness,
    /// Monte Carlo repetition of the robustness study.
    MonteCarlo,
    /// prdl: sensor sets and condition numbers.
    Sensors,
    /// prdl: kinematic observer and the UDU' periodic regression.
    Periodic,
}

impl Stage {
    /// A short label for progress bars.
    pub fn label(self) -> &'static str {
        match self {
            Stage::Transients => "§VI transients",
            Stage::Table1 => "Table 1 (forward flight)",
            Stage::Placement => "sensor placement",
            Stage::Identification => "§VII identification",
            Stage::Robustness => "§VIII robustness",
            Stage::MonteCarlo => "Monte Carlo",
            Stage::Sensors => "sensor sets",
            Stage::Periodic => "observer + UDU' regression",
        }
    }
}

/// Options of a study run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyOptions {
    /// Short records (tests and smoke runs).
    pub quick: bool,
    /// Seed of every noise realisation; Monte Carlo run `i` uses a seed derived from it.
    pub seed: u64,
    /// Monte Carlo repetitions of the robustness study (0: none).
    pub monte_carlo: usize,
    /// Length of the transient records (§VI), s.
    pub transient_s: f64,
    /// Length of the steady forward-flight record (Table 1), s.
    pub steady_s: f64,
    /// Length of the identification records (§VII, §VIII), s.
    pub ident_s: f64,
    /// Advance ratio of the forward-flight cases when the configuration is in hover.
    pub forward_advance_ratio: f64,
}

impl Default for StudyOptions {
    fn default() -> Self {
        StudyOptions {
            quick: false,
            seed: 1,
            monte_carlo: 0,
            transient_s: 4.0,
            steady_s: 4.0,
            ident_s: 40.0,
            forward_advance_ratio: 0.2,
        }
    }
}

impl StudyOptions {
    /// Short records for tests: the same sections, fewer seconds.
    pub fn quick() -> Self {
        StudyOptions {
            quick: true,
            transient_s: 2.0,
            steady_s: 2.0,
            ident_s: 12.0,
            ..Self::default()
        }
    }
}

#[cfg(test)]
mod tests;
