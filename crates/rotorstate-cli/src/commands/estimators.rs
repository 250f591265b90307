//! `rotorstate design-filter`, `spillover` and `place`: designing estimators and choosing sensor
//! stations (docs/model.md §3.2, §4).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use rotorstate::blade::BladeModes;
use rotorstate::estimate::{AlphaSpec, InverseFilterSpec};
use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};
use rotorstate::placement::{
    evaluations_needed, place_with_progress, Objective, PlacementError, PlacementSpec,
};
use rotorstate::scenario::Setup;
use rotorstate::sensor::{stations_or_configured, SensorArray};
use rotorstate::spillover::{
    amplitudes_from_record, gain_along_span, spillover_report, SpilloverArrangement, SpilloverError,
};
use rotorstate_report::render;
use rotorstate_report::render::spillover::AmplitudeSource;
use rotorstate_report::spillover::gain_along_span_chart;

use super::estimate::MetricArg;
use crate::common::{positive_at_most, print_json, write_text, ConfigArgs, SpeedArg};

/// Stations from `--sensors` (radius fractions or radii with a unit), or the configuration's.
fn stations(arg: &[String], setup: &Setup) -> Result<Vec<f64>> {
    let (r, e) = (setup.rotor.radius(), setup.rotor.hinge_offset());
    Ok(stations_or_configured(
        arg,
        "--sensors",
        &setup.sensors,
        r,
        e,
    )?)
}

/// The configuration (default `bittanti-lovera`), the rotor speed (rad/s) and the blade's modes
/// at that speed.
fn nominal(config: &ConfigArgs, speed: &SpeedArg) -> Result<(Setup, f64, BladeModes)> {
    let setup = config.setup("bittanti-lovera")?;
    let omega = speed.or(setup.rotor.speed())?;
    let modes = setup
        .blade
        .modes_at(omega)
        .with_context(|| format!("computing blade modes at {}", speed.source(omega)))?;
    Ok((setup, omega, modes))
}

/// Arguments of `rotorstate design-filter`.
#[derive(clap::Args, Debug)]
pub struct DesignArgs {
    #[command(flatten)]
    config: ConfigArgs,
    #[command(flatten)]
    speed: SpeedArg,
    /// Modes K to estimate (one sensor per mode).
    #[arg(long, default_value_t = 1)]
    modes: usize,
    /// K sensor stations: radius fractions x/R or radii with a unit, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    sensors: Vec<String>,
    /// Approximation-error bound E: the design rule picks the largest α with error ≤ E at every harmonic.
    #[arg(long, default_value_t = 0.05, conflicts_with = "alpha")]
    error_bound: f64,
    /// The error the bound applies to: magnitude (the paper's ε) or complex (|F D_K − I|).
    #[arg(long, value_enum, default_value = "magnitude")]
    metric: MetricArg,
    /// A given degree of stability α instead, in per rev (α/Ω).
    #[arg(long)]
    alpha: Option<f64>,
    /// Harmonics 1..H at which the error is bounded and reported.
    #[arg(long, default_value_t = 8)]
    harmonics: usize,
    /// Sample rate of the digital filter, Hz.
    #[arg(long, default_value_t = 1000.0)]
    rate: f64,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

/// Largest degree of stability α/Ω accepted by `design-filter --alpha`, per rev: a filter pole
/// a thousand times faster than the rotor is far beyond any useful design.
const MAX_ALPHA_PER_REV: f64 = 1e3;

/// Run `rotorstate design-filter`.
pub fn design_filter(a: DesignArgs) -> Result<()> {
    let (setup, omega, modes) = nominal(&a.config, &a.speed)?;
    rotorstate::numerics::check_harmonics("--harmonics", a.harmonics)?;
    let x = stations(&a.sensors, &setup)?;
    let rate = positive_at_most(a.rate, "--rate", "Hz", rotorstate::sim::params::MAX_RATE)?;
    let alpha = match a.alpha {
        Some(per_rev) => AlphaSpec::Given(
            positive_at_most(per_rev, "--alpha", "per rev", MAX_ALPHA_PER_REV)? * omega,
        ),
        None => AlphaSpec::ErrorBound {
            bound: a.error_bound,
            metric: a.metric.into(),
        },
    };
    let filter = InverseFilterSpec::new(a.modes, x, alpha, a.harmonics, rate)
        .design(&modes)
        .context("designing the inverse-model filter")?;
    let r = filter.report();
    if a.json {
        return print_json(r);
    }
    print!("{}", render::design_filter::text(r, a.harmonics));
    Ok(())
}

/// Arguments of `rotorstate spillover`.
#[derive(clap::Args, Debug)]
pub struct SpilloverArgs {
    #[command(flatten)]
    config: ConfigArgs,
    #[command(flatten)]
    speed: SpeedArg,
    /// Modes K estimated; the blade's other modes spill over.
    #[arg(long, default_value_t = 1)]
    modes: usize,
    /// Sensor stations (radius fractions or radii with a unit); default: the configuration's.
    #[arg(long, value_delimiter = ',')]
    sensors: Vec<String>,
    /// inverse (T = D_K⁻¹ D_S, K sensors) or kinematic (T = [M⁺ D_S], 2K sensors).
    #[arg(long, value_enum, default_value = "inverse")]
    method: ArrangementArg,
    /// Harmonics 1..H.
    #[arg(long, default_value_t = 8)]
    harmonics: usize,
    /// Spillover amplitudes from a simulated file: the harmonics of the true spillover modes
    /// `b{k}_q{j}` (j > K) over the second half of the record, giving the bias at each harmonic.
    #[arg(long)]
    amplitudes_from: Option<PathBuf>,
    /// Blade whose spillover amplitudes are read with --amplitudes-from.
    #[arg(long, default_value_t = 1)]
    blade: usize,
    /// Write an SVG of the worst-case bias gain along the span (one sensor, K = 1).
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

/// Which estimator's sensor model (`--method` of `spillover` and `place`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArrangementArg {
    /// The inverse-model filter or harmonic estimator: K sensors, `T = D_K⁻¹ D_S`.
    Inverse,
    /// The kinematic observer: 2K sensors, `T = [M⁺ D_S]_q`.
    Kinematic,
}

impl ArrangementArg {
    fn arrangement(self) -> SpilloverArrangement {
        match self {
            ArrangementArg::Inverse => SpilloverArrangement::Inverse,
            ArrangementArg::Kinematic => SpilloverArrangement::Kinematic,
        }
    }
}

/// Run `rotorstate spillover`.
pub fn spillover(a: SpilloverArgs) -> Result<()> {
    crate::common::guard_outputs(
        &[a.config.file(), a.amplitudes_from.as_deref()],
        &[a.svg.as_deref()],
    )?;
    let (setup, _, modes) = nominal(&a.config, &a.speed)?;
    rotorstate::numerics::check_harmonics("--harmonics", a.harmonics)?;
    let x = stations(&a.sensors, &setup)?;
    let arr = a.method.arrangement();
    let array = SensorArray::new(&modes, &x)?;
    let amplitudes = (a.amplitudes_from.as_deref())
        .map(|path| spillover_amplitudes(path, &a, modes.count(), setup.rotor.blades()))
        .transpose()?;
    let report = spillover_report(&array, a.modes, arr, a.harmonics, amplitudes.as_deref())
        .context("spillover analysis")?;
    if let Some(path) = &a.svg {
        let per_harmonic = gain_along_span(&modes, a.harmonics.min(4), 120)?;
        let chart = gain_along_span_chart(per_harmonic);
        write_text(path, &chart.to_svg()?)?;
    }
    if a.json {
        return print_json(&render::spillover::json(&report));
    }
    let source = a.amplitudes_from.as_ref().map(|p| p.display().to_string());
    let amplitudes = source.as_deref().map(|source| AmplitudeSource {
        blade: a.blade,
        source,
    });
    print!("{}", render::spillover::text(&report, amplitudes));
    if let Some(path) = &a.svg {
        println!("Wrote {}", path.display());
    }
    Ok(())
}

/// Arguments of `rotorstate place`.
#[derive(clap::Args, Debug)]
pub struct PlaceArgs {
    #[command(flatten)]
    config: ConfigArgs,
    #[command(flatten)]
    speed: SpeedArg,
    /// Sensors to place (fixed ones included).
    #[arg(long)]
    count: usize,
    /// Modes K to estimate (default: the sensors for the inverse filter, half for the kinematic observer).
    #[arg(long)]
    modes: Option<usize>,
    /// What the placement minimises.
    #[arg(long, value_enum, default_value = "spillover")]
    objective: ObjectiveArg,
    /// inverse or kinematic sensor model.
    #[arg(long, value_enum, default_value = "inverse")]
    method: ArrangementArg,
    /// Span bounds as radius fractions low,high.
    #[arg(long, value_delimiter = ',', default_value = "0.1,0.95")]
    bounds: Vec<f64>,
    /// Minimum spacing between sensors, radius fraction.
    #[arg(long, default_value_t = 0.05)]
    min_spacing: f64,
    /// Sensors fixed by the user, radius fractions.
    #[arg(long, value_delimiter = ',')]
    fixed: Vec<f64>,
    /// Candidate stations (radius fractions); default: a grid of --grid points in the bounds.
    #[arg(long, value_delimiter = ',')]
    candidates: Vec<f64>,
    /// Grid size when no candidates are given.
    #[arg(long, default_value_t = 50)]
    grid: usize,
    /// Harmonics 1..H of the spillover objective.
    #[arg(long, default_value_t = 8)]
    harmonics: usize,
    /// Most objective evaluations the search may make (counted before it starts).
    #[arg(long, default_value_t = rotorstate::placement::DEFAULT_MAX_EVALUATIONS)]
    max_evaluations: u64,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

/// The objective of `place`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjectiveArg {
    /// The spillover bias `Σ_n ‖T(jnΩ)‖²` over harmonics 1..H.
    Spillover,
    /// The condition number of the sensor matrix.
    Condition,
    /// Effective independence (largest det of the Fisher information).
    Efi,
}

/// A placement error with the option its value came from (`k` modes, from `--modes` or `--count`).
fn placement_error(e: PlacementError, a: &PlaceArgs, k: usize) -> anyhow::Error {
    let list = |v: &[f64]| v.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
    let modes = match a.modes {
        Some(m) => format!("--modes = {m}"),
        None => format!("--count = {} (the modes default to {k})", a.count),
    };
    let option = match &e {
        PlacementError::Spacing(_) | PlacementError::SpacingWiderThanBounds { .. } => {
            format!("--min-spacing = {}", a.min_spacing)
        }
        PlacementError::CandidateOffBlade { .. } => {
            format!("--candidates = {}", list(&a.candidates))
        }
        PlacementError::Bounds { .. } => format!("--bounds = {}", list(&a.bounds)),
        PlacementError::FixedOffBlade { .. } | PlacementError::TooManyFixed { .. } => {
            format!("--fixed = {}", list(&a.fixed))
        }
        PlacementError::Count(c) if c.field == "grid" => format!("--grid = {}", a.grid),
        PlacementError::Count(c) if c.field == "modes" => modes,
        PlacementError::Modes { .. } | PlacementError::TooFewSensors { .. } => modes,
        _ => return anyhow::Error::new(e).context("placing sensors"),
    };
    anyhow::Error::new(e).context(format!("placing sensors with {option}"))
}

/// Evaluations above which `place` shows a progress bar (when stderr is a terminal).
const PROGRESS_EVALUATIONS: u64 = 200_000;

/// Run `rotorstate place`.
pub fn place_sensors(a: PlaceArgs) -> Result<()> {
    let setup = a.config.setup("bittanti-lovera")?;
    let omega = a.speed.or(setup.rotor.speed())?;
    let modes = setup
        .blade
        .modes_at(omega)
        .with_context(|| match &a.speed.omega {
            Some(t) => format!("computing blade modes at --omega = {t}"),
            None => "computing blade modes".into(),
        })?;
    let arr = a.method.arrangement();
    rotorstate::numerics::check_count("--count", a.count, 1, usize::MAX)?;
    if a.objective == ObjectiveArg::Spillover {
        rotorstate::numerics::check_harmonics("--harmonics", a.harmonics)?;
    }
    let k = a.modes.unwrap_or(arr.modes_for(a.count));
    let objective = match a.objective {
        ObjectiveArg::Spillover => Objective::Spillover {
            harmonics: a.harmonics,
            weights: Vec::new(),
            amplitudes: None,
        },
        ObjectiveArg::Condition => Objective::Condition,
        ObjectiveArg::Efi => Objective::EffectiveIndependence,
    };
    if a.bounds.len() != 2 {
        bail!(
            "--bounds needs two radius fractions low,high; got {:?}",
            a.bounds
        );
    }
    let spec = PlacementSpec {
        bounds: (a.bounds[0], a.bounds[1]),
        min_spacing: a.min_spacing,
        fixed: a.fixed.clone(),
        candidates: (!a.candidates.is_empty()).then(|| a.candidates.clone()),
        grid: a.grid,
        max_evaluations: a.max_evaluations,
        ..PlacementSpec::new(a.count, k, arr, objective)
    };
    let needed = evaluations_needed(&modes, &spec).map_err(|e| placement_error(e, &a, k))?;
    let bar = if needed >= PROGRESS_EVALUATIONS && std::io::stderr().is_terminal() {
        let b = ProgressBar::new(needed);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} placing [{bar:40}] {pos}/{len} evaluations, eta {eta}",
            )
            .expect("static template")
            .progress_chars("=> "),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let report = place_with_progress(&modes, &spec, &|done| bar.set_position(done))
        .map_err(|e| match e {
            PlacementError::TooManyEvaluations { needed, limit, free, candidates } => anyhow::anyhow!(
                "the search would evaluate the objective {needed} times ({free} free sensors among {candidates} candidates), more than --max-evaluations = {limit}: use a coarser --grid, a larger --min-spacing, --fixed sensors, or raise --max-evaluations"
            ),
            e => placement_error(e, &a, k),
        })?;
    bar.finish_and_clear();
    if a.json {
        return print_json(&render::place::json(&spec, &report));
    }
    print!("{}", render::place::text(&spec, &report));
    Ok(())
}

/// Spillover amplitudes of `--blade` from `--amplitudes-from` (the library's fit), with the
/// warning of a short record.
fn spillover_amplitudes(
    path: &std::path::Path,
    a: &SpilloverArgs,
    n_modes: usize,
    blades: usize,
) -> Result<Vec<Vec<num_complex::Complex64>>> {
    if a.blade == 0 || a.blade > blades {
        bail!("--blade = {} must be between 1 and {blades}", a.blade);
    }
    let record = rotorstate_io::record::read_record(path)?;
    let measured = amplitudes_from_record(&record, a.blade, blades, a.modes, n_modes, a.harmonics)
        .map_err(|e| match e {
            SpilloverError::Short(mut short) => {
                short.what = "--amplitudes-from".into();
                anyhow::Error::new(short).context(path.display().to_string())
            }
            e @ SpilloverError::Record(_) => anyhow::Error::new(e).context(format!(
                "{} (the nominal blade has {n_modes} modes, the file must hold them all)",
                path.display()
            )),
            e => anyhow::Error::new(e).context(path.display().to_string()),
        })?;
    if measured.whole_record {
        eprintln!(
            "warning: {}: the azimuth spans only {:.4} revolutions (fewer than {}): the spillover amplitudes are fitted over the whole record, start-up transient included, and are rough",
            path.display(),
            measured.revolutions,
            rotorstate::numerics::MIN_REVOLUTIONS
        );
    }
    Ok(measured.amplitudes)
}
