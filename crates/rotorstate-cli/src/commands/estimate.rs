//! `rotorstate estimate`: modal positions and velocities from blade accelerations in a recorded or
//! simulated file (docs/model.md §3), through the library's [`EstimatorSpec`] pipeline.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use rotorstate::estimate::{
    record_azimuth, EstimatorSpec, FilterDesign, Method, MethodKind, PipelineError,
};
use rotorstate::record::Record;
use rotorstate::scenario::Setup;
use rotorstate_io::record::{read_record, write_record};
use rotorstate_report::render::estimate::{output_metadata, EstimateSummary};

use crate::common::{print_either, ConfigArgs, DesignRuleArgs, JSON_HELP};

/// Arguments of `rotorstate estimate`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "The nominal configuration is --preset or --config, else the one \
    embedded in the input file."
)]
pub struct Args {
    /// inverse (one sensor per mode), kinematic (two per mode) or harmonic (periodic steady state).
    #[arg(long)]
    method: MethodKind,
    /// Input: a file from `rotorstate simulate` (Parquet or CSV) or a recording with columns
    /// `time_s`, `azimuth_rad` and `b{k}_acc{i}_mps2`.
    #[arg(long)]
    input: PathBuf,
    /// Output file (.parquet or .csv): `time_s`, `azimuth_rad`, per blade `b{k}_q{j}_est`,
    /// `b{k}_qd{j}_est` (1/s) and `b{k}_valid` (1 valid, 0 settling or reset), then the input's
    /// other columns (see --keep).
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    config: ConfigArgs,
    /// Modes K to estimate.
    #[arg(long, default_value_t = 1)]
    modes: usize,
    /// Which of the file's sensors to use, numbered from 1 (default: the first K, or 2K for the
    /// kinematic observer).
    #[arg(long, value_delimiter = ',')]
    use_sensors: Vec<usize>,
    #[command(flatten)]
    rule: DesignRuleArgs,
    /// A filter designed with `design-filter --json` (inverse method): its modes, α and
    /// harmonics, run on the file's sensors at its stations — the filter inspected is the one
    /// used. Replaces --modes, --alpha, --error-bound, --harmonics and --use-sensors.
    #[arg(long, conflicts_with_all = ["alpha", "use_sensors"])]
    design: Option<PathBuf>,
    /// Take the azimuth from this 1/rev pulse channel (rising edges at ψ = 0 of the reference
    /// blade, interpolated between pulses, extrapolated at the first and last revolution's speed)
    /// instead of the `azimuth_rad` column.
    #[arg(long)]
    pulses: Option<String>,
    /// Threshold of the pulse channel (default: halfway between its minimum and maximum).
    #[arg(long)]
    pulse_threshold: Option<f64>,
    /// Input columns copied to the output, comma-separated (default: every input column the
    /// output does not already hold; `none` for none).
    #[arg(long, value_delimiter = ',')]
    keep: Vec<String>,
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

impl Args {
    /// The estimator asked for.
    fn spec(&self, rotor_speed: f64) -> Result<EstimatorSpec> {
        (self.rule).estimator_spec(self.method, self.modes, &self.use_sensors, rotor_speed)
    }
}

/// Run the subcommand.
pub fn run(a: Args) -> Result<()> {
    crate::common::guard_outputs(
        &[Some(&a.input), a.config.file(), a.design.as_deref()],
        &[Some(&a.out)],
    )?;
    let input = read_record(&a.input)?;
    let (config, config_text) = a.config.or_embedded(&input, &a.input)?;
    let setup = config.check().context("nominal configuration")?;
    let omega = setup.rotor.speed();
    let mut spec = a.spec(omega)?;
    if let Some(path) = &a.design {
        from_design(&mut spec, path, &setup)?;
    }
    // Before any work: sensor numbers the configuration lacks (the pipeline's own check) and a
    // pulse threshold that is no level.
    if let Err(e @ PipelineError::Sensor { .. }) = spec.sensors_used(setup.sensors.len()) {
        return Err(anyhow::Error::new(e).context("--use-sensors"));
    }
    if let Some(t) = a.pulse_threshold.filter(|t| !t.is_finite()) {
        bail!("--pulse-threshold = {t} must be a finite level of the pulse channel");
    }
    let name = a.input.display().to_string();
    let ts = input.sample_time().with_context(|| name.clone())?;
    let fs = 1.0 / ts;
    let modes = setup
        .blade
        .modes_at(omega)
        .context("computing the nominal blade modes")?;
    let azimuth = record_azimuth(&input, a.pulses.as_deref(), a.pulse_threshold, fs)
        .with_context(|| name.clone())?;
    let rotor = setup.estimation_rotor(&modes);
    let mut run = spec
        .run(rotor, &input, &azimuth, fs)
        .with_context(|| format!("estimating from {name}"))?;
    keep_columns(&mut run.record, &input, &a.keep)?;
    let summary = EstimateSummary {
        spec: &spec,
        radius_m: rotor.radius,
        rotor_speed_rad_s: omega,
        sample_rate_hz: fs,
        metric: a.rule.metric,
        out: &a.out,
    };
    let design = summary.design_json(&run).to_string();
    let metadata = output_metadata(design, config_text, name);
    run.record.metadata.extend(metadata);
    write_record(&a.out, &run.record)?;
    for w in summary.warnings(&run) {
        eprintln!("warning: {w}");
    }
    print_either(a.json, || summary.json(&run), || summary.text(&run))
}

/// The estimator of a `design-filter --json` file at `path`
/// ([`rotorstate::estimate::FilterDesign`]): its modes, α, harmonics and the sensors at its
/// stations among the configuration's.
fn from_design(spec: &mut EstimatorSpec, path: &Path, setup: &Setup) -> Result<()> {
    let named = |e: String| anyhow::anyhow!("--design {}: {e}", path.display());
    if !matches!(spec.method, Method::Inverse { .. }) {
        bail!(
            "--design {}: a design-filter design is an inverse filter: use --method inverse",
            path.display()
        );
    }
    let text = crate::common::read_text_option(path, "--design", "a design-filter --json output")?;
    let design = FilterDesign::from_json(&text).map_err(named)?;
    spec.method = Method::Inverse {
        alpha: design.alpha(setup.rotor.speed()).map_err(named)?,
    };
    spec.modes = design.modes;
    spec.harmonics = design.harmonics();
    spec.sensors = design
        .sensors_in(&setup.sensors, setup.rotor.radius())
        .map_err(named)?;
    Ok(())
}

/// Copy the input's columns the output lacks: those named in `keep` (all when empty, none
/// for `none`).
fn keep_columns(out: &mut Record, input: &Record, keep: &[String]) -> Result<()> {
    let names: Vec<String> = match keep {
        [n] if n == "none" => return Ok(()),
        [] => input.names().map(str::to_string).collect(),
        _ => keep.to_vec(),
    };
    out.copy_missing_from(input, &names).context("--keep")
}
