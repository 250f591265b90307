//! `rotorstate design-filter`, `spillover` and `place`: designing estimators and choosing sensor
//! stations (docs/model.md §3.2, §4).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use rotorstate::estimate::InverseFilterSpec;
use rotorstate::placement::{
    assess, evaluations_needed, place_with_progress, ObjectiveKind, PlacementSpec,
};
use rotorstate::sensor::SensorArray;
use rotorstate::spillover::{
    amplitudes_from_record, spillover_report, SpilloverArrangement, SpilloverError,
};
use rotorstate_report::render;
use rotorstate_report::render::spillover::{whole_record_warning, AmplitudeSource};
use rotorstate_report::spillover::gain_along_span_svg;

use rotorstate::config::units::positive_at_most;

use crate::common::{nominal, print_either, progress_bar, write_text, wrote, JSON_HELP};
use crate::common::{ConfigArgs, DesignRuleArgs, SpeedArg};

/// The configuration of `design-filter`, `spillover` and `place` when none is named.
const BITTANTI_LOVERA: &str = "bittanti-lovera";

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
    /// K sensor stations: radius fractions x/R or radii with a unit, comma-separated, or a
    /// `place --json` output file (its best stations).
    #[arg(long, value_delimiter = ',', required = true)]
    sensors: Vec<String>,
    #[command(flatten)]
    rule: DesignRuleArgs,
    /// Sample rate of the digital filter, Hz.
    #[arg(long, default_value_t = 1000.0)]
    rate: f64,
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

/// Run `rotorstate design-filter`.
pub fn design_filter(a: DesignArgs) -> Result<()> {
    let (setup, omega, modes) = nominal(&a.config, &a.speed, BITTANTI_LOVERA)?;
    rotorstate::numerics::check_harmonics("--harmonics", a.rule.harmonics)?;
    let sensors = crate::common::stations_arg(&a.sensors, "--sensors")?;
    let x = setup.stations_or_configured(&sensors, "--sensors")?;
    let rate = positive_at_most(a.rate, "--rate", "Hz", rotorstate::sim::params::MAX_RATE)?;
    let alpha = a.rule.alpha(omega)?;
    let filter = InverseFilterSpec::new(a.modes, x, alpha, a.rule.harmonics, rate)
        .design(&modes)
        .context("designing the inverse-model filter")?;
    let r = filter.report();
    print_either(
        a.json,
        || r,
        || render::design_filter::text(r, a.rule.harmonics),
    )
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
    #[arg(long, default_value = "inverse")]
    method: SpilloverArrangement,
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
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

/// Run `rotorstate spillover`.
pub fn spillover(a: SpilloverArgs) -> Result<()> {
    crate::common::guard_outputs(
        &[a.config.file(), a.amplitudes_from.as_deref()],
        &[a.svg.as_deref()],
    )?;
    let (setup, _, modes) = nominal(&a.config, &a.speed, BITTANTI_LOVERA)?;
    rotorstate::numerics::check_harmonics("--harmonics", a.harmonics)?;
    let x = setup.stations_or_configured(&a.sensors, "--sensors")?;
    let arr = a.method;
    let array = SensorArray::new(&modes, &x)?;
    let amplitudes = (a.amplitudes_from.as_deref())
        .map(|path| spillover_amplitudes(path, &a, modes.count(), setup.rotor.blades()))
        .transpose()?;
    let report = spillover_report(&array, a.modes, arr, a.harmonics, amplitudes.as_deref())
        .context("spillover analysis")?;
    if let Some(path) = &a.svg {
        write_text(path, &gain_along_span_svg(&modes, a.harmonics)?)?;
    }
    let source = a.amplitudes_from.as_ref().map(|p| p.display().to_string());
    let amplitudes = source.as_deref().map(|source| AmplitudeSource {
        blade: a.blade,
        source,
    });
    let text = || render::spillover::text(&report, amplitudes) + &wrote(a.svg.as_deref());
    print_either(a.json, || render::spillover::json(&report), text)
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
    /// What the placement minimises: spillover (the bias Σ_n ‖T(jnΩ)‖² over harmonics 1..H),
    /// condition (the condition number of the sensor matrix) or efi (effective independence,
    /// the largest det of the Fisher information).
    #[arg(long, default_value = "spillover")]
    objective: ObjectiveKind,
    /// inverse or kinematic sensor model.
    #[arg(long, default_value = "inverse")]
    method: SpilloverArrangement,
    /// Span bounds as radius fractions low,high (default: 0.1 or 0.02 R outboard of the blade
    /// root, whichever is further out, to 0.95).
    #[arg(long, value_delimiter = ',')]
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
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

/// Evaluations above which `place` shows a progress bar (when stderr is a terminal).
const PROGRESS_EVALUATIONS: u64 = 200_000;

/// Run `rotorstate place`.
pub fn place_sensors(a: PlaceArgs) -> Result<()> {
    let (setup, _, modes) = nominal(&a.config, &a.speed, BITTANTI_LOVERA)?;
    let arr = a.method;
    rotorstate::numerics::check_count("--count", a.count, 1, usize::MAX)?;
    if a.objective == ObjectiveKind::Spillover {
        rotorstate::numerics::check_harmonics("--harmonics", a.harmonics)?;
    }
    let k = a.modes.unwrap_or(arr.modes_for(a.count));
    let objective = a.objective.objective(a.harmonics);
    let bounds = match a.bounds[..] {
        [] => ((modes.root / modes.radius + 0.02).max(0.1), 0.95),
        [low, high] => (low, high),
        _ => bail!(
            "--bounds needs two radius fractions low,high; got {:?}",
            a.bounds
        ),
    };
    let spec = PlacementSpec {
        bounds,
        min_spacing: a.min_spacing,
        fixed: a.fixed.clone(),
        candidates: (!a.candidates.is_empty()).then(|| a.candidates.clone()),
        grid: a.grid,
        max_evaluations: a.max_evaluations,
        ..PlacementSpec::new(a.count, k, arr, objective)
    };
    let worded = |e| anyhow::anyhow!(render::place::error_text(&e, &spec, a.modes));
    let needed = evaluations_needed(&modes, &spec).map_err(worded)?;
    let template = "{spinner} placing [{bar:40}] {pos}/{len} evaluations, eta {eta}";
    let bar = progress_bar(template, needed, needed >= PROGRESS_EVALUATIONS);
    let report = place_with_progress(&modes, &spec, &|done| bar.set_position(done));
    let report = report.map_err(worded)?;
    bar.finish_and_clear();
    let verdict = assess(&modes, &spec, &report, setup.simulation.rate);
    let json = || render::place::json(&spec, &report, &verdict);
    print_either(a.json, json, || {
        render::place::text(&spec, &report, &verdict)
    })
}

/// Spillover amplitudes of `--blade` from `--amplitudes-from` (the library's fit, which checks
/// the blade), with the warning of a short record.
fn spillover_amplitudes(
    path: &std::path::Path,
    a: &SpilloverArgs,
    n_modes: usize,
    blades: usize,
) -> Result<Vec<Vec<num_complex::Complex64>>> {
    let record = rotorstate_io::record::read_record(path)?;
    let measured = amplitudes_from_record(&record, a.blade, blades, a.modes, n_modes, a.harmonics)
        .map_err(|e| match e {
            SpilloverError::Count(mut c) if c.field == "blade" => {
                c.field = "--blade".into();
                anyhow::Error::new(c)
            }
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
        eprintln!("{}", whole_record_warning(path, measured.revolutions));
    }
    Ok(measured.amplitudes)
}
