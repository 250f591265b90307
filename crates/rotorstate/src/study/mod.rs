//! End-to-end studies (issue 6): the experiments of Bittanti & Lovera and the thesis's chapter 5
//! path, composed from the rest of the crate and returned as typed results — numbers, time series
//! for plots ([`StudyRecord`]s) and a typed verdict per section (`reproduced` with the figures
//! behind it; the words are the report crate's). No I/O, no printing: progress goes through a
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

use crate::scenario::Setup;

pub use bittanti::{
    bittanti_lovera, monte_carlo_seed, BittantiLoveraStudy, EstimatorRun, HarmonicComparison,
    IdentRow, Identification, IdentificationVerdict, MonteCarlo, MonteCarloRun, MonteCarloSpec,
    Percentiles, PlacementSection, PlacementVerdict, Robustness, RobustnessRow, RobustnessVerdict,
    Table1, Table1Verdict, Transients, TransientsVerdict, MONTE_CARLO_SNR_DB,
    MONTE_CARLO_STATION_STD,
};
pub use common::{
    SignalStats, StudyRecord, ARX_SIMULATED, BJ_SIMULATED, ESTIMATED, IDENT_COLUMNS, TRUE,
};
pub use prdl::{
    prdl, CoefficientRow, CoefficientsVerdict, ObserverVerdict, PrdlStudy, PrdlVerdict, SensorSet,
    SensorsVerdict, COEFFICIENT_TOLERANCE, SENSOR_COMPARISON_SNR_DB,
};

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
    /// The options are out of range ([`StudyOptions::check`]).
    #[error(transparent)]
    Options(#[from] crate::config::ConfigError),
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

/// Largest number of Monte Carlo runs a study accepts ([`StudyOptions::monte_carlo`]): more
/// would take days, and their per-run results would not fit in memory (docs/model.md §3.6).
pub const MAX_MONTE_CARLO: usize = 10_000;

impl StudyOptions {
    /// Check the options before any work: at most [`MAX_MONTE_CARLO`] Monte Carlo runs.
    ///
    /// # Errors
    /// [`ConfigError::Field`](crate::config::ConfigError::Field) `monte_carlo` when above it.
    pub fn check(&self) -> Result<(), crate::config::ConfigError> {
        if self.monte_carlo > MAX_MONTE_CARLO {
            let expected = format!("must be at most {MAX_MONTE_CARLO} runs");
            return Err(crate::config::field(
                "monte_carlo",
                self.monte_carlo,
                expected,
            ));
        }
        Ok(())
    }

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

/// Which study a configuration runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum StudyKind {
    /// Bittanti & Lovera §VI–VIII ([`bittanti_lovera`]).
    BittantiLovera,
    /// The thesis's chapter 5 on the PRDL rotor ([`prdl`]).
    Prdl,
}

impl StudyKind {
    /// The name in files and messages: `bittanti-lovera` or `prdl`.
    pub fn name(self) -> &'static str {
        match self {
            StudyKind::BittantiLovera => "bittanti-lovera",
            StudyKind::Prdl => "prdl",
        }
    }

    /// The study of a configuration: by its preset's name when it has one (`prdl`, or
    /// bittanti-lovera for any other), else prdl for a cantilever (hingeless) blade and
    /// bittanti-lovera for a hinged one.
    pub fn for_setup(setup: &Setup, preset: Option<&str>) -> StudyKind {
        match preset {
            Some("prdl") => StudyKind::Prdl,
            Some(_) => StudyKind::BittantiLovera,
            None if setup.blade.root() == crate::blade::RootCondition::Cantilever => {
                StudyKind::Prdl
            }
            None => StudyKind::BittantiLovera,
        }
    }
}

/// A finished study of either kind.
#[derive(Debug, Clone, PartialEq)]
pub enum Study {
    /// [`bittanti_lovera`].
    BittantiLovera(Box<BittantiLoveraStudy>),
    /// [`prdl`].
    Prdl(Box<PrdlStudy>),
}

impl Study {
    /// Which study this is.
    pub fn kind(&self) -> StudyKind {
        match self {
            Study::BittantiLovera(_) => StudyKind::BittantiLovera,
            Study::Prdl(_) => StudyKind::Prdl,
        }
    }

    /// The time series for plots and files, in the order they were made.
    pub fn records(&self) -> &[StudyRecord] {
        match self {
            Study::BittantiLovera(s) => &s.records,
            Study::Prdl(s) => &s.records,
        }
    }
}

/// The settings of `config` a study does not use, each with what the study uses instead: a study
/// sets its own record lengths, seeds, pitch inputs, measurement chains and initial conditions
/// (the papers' experiments), and runs at `simulation.rate`. Printed with the study's results
/// and written into `metrics.json` as `settings_not_used`, so an override that has no effect
/// is said to have none.
pub fn unused_settings(config: &crate::scenario::Config) -> Vec<String> {
    let sim = &config.simulation;
    let mut notes = Vec::new();
    let mut note = |used: bool, what: &str| {
        if used {
            notes.push(what.to_string());
        }
    };
    note(
        sim.duration.is_some(),
        "simulation.duration is not used: the study sets each record's length (--quick shortens them)",
    );
    note(
        sim.seed.is_some(),
        "simulation.seed is not used: the study's noise seed is --seed",
    );
    note(
        !config.pitch.is_empty(),
        "[[pitch]] is not used: the study applies the papers' pitch inputs",
    );
    note(
        config.measurement != crate::sim::params::MeasurementConfig::default(),
        "[measurement] is not used: the study sets each experiment's measurement chain",
    );
    note(
        config.initial != crate::sim::params::InitialConfig::default(),
        "[initial] is not used: the study starts each run on the periodic response",
    );
    notes
}

/// Run the study `kind` of `setup`; `progress(stage, fraction)`.
///
/// # Errors
/// [`StudyError`] as [`bittanti_lovera`] and [`prdl`].
pub fn run(
    kind: StudyKind,
    setup: &Setup,
    options: &StudyOptions,
    progress: &mut dyn FnMut(Stage, f64),
) -> Result<Study, StudyError> {
    options.check()?;
    Ok(match kind {
        StudyKind::BittantiLovera => {
            Study::BittantiLovera(Box::new(bittanti_lovera(setup, options, progress)?))
        }
        StudyKind::Prdl => Study::Prdl(Box::new(prdl(setup, options, progress)?)),
    })
}

#[cfg(test)]
mod tests;
