//! `rotorstate study`: the papers end to end, with `DIR/report.html`, `DIR/metrics.json` and the
//! time series as Parquet files beside them. Written into a temporary directory next to `DIR`
//! and renamed into place at the end, so a failure leaves no partial report.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::ProgressBar;
use rotorstate::config::ConfigError;
use rotorstate::study::{self, Stage, StudyKind, StudyOptions};
use rotorstate_io::simulate::{write_study_dir, Provenance};
use rotorstate_report::render::study::StudyRun;

use crate::common::{progress_bar, ConfigArgs};

/// Arguments of `rotorstate study`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    config: ConfigArgs,
    /// Output directory: created, or replaced if it is empty or holds an earlier report (a
    /// directory with other files, or a file, is refused).
    #[arg(long)]
    out: PathBuf,
    /// Repeat the robustness study N times over random noise, station and shape errors
    /// (at most 10000).
    #[arg(long, default_value_t = 0)]
    monte_carlo: usize,
    /// Seed of the noise; Monte Carlo run i uses a seed derived from it.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Short records (a smoke run in seconds).
    #[arg(long)]
    quick: bool,
}

/// One progress bar per stage of the study, each finished as the next begins.
#[derive(Default)]
struct Bars {
    current: Option<(Stage, ProgressBar)>,
}

impl Bars {
    fn update(&mut self, stage: Stage, f: f64) {
        if self.current.as_ref().map(|c| c.0) != Some(stage) {
            self.finish();
            let template = "{msg:28} [{bar:40}] {percent:>3}% {elapsed}";
            let b = progress_bar(template, 1000, true);
            b.set_message(stage.label());
            self.current = Some((stage, b));
        }
        if let Some((_, b)) = &self.current {
            b.set_position((f.clamp(0.0, 1.0) * 1000.0) as u64);
        }
    }
    fn finish(&mut self) {
        if let Some((_, b)) = self.current.take() {
            b.finish();
        }
    }
}

/// Run the subcommand: check the arguments and the configuration, run the study
/// ([`rotorstate::study::run`]), write its directory
/// ([`rotorstate_io::simulate::write_study_dir`]).
pub fn run(args: Args) -> Result<()> {
    // Check everything before any work or any directory is created.
    let mut options = if args.quick {
        StudyOptions::quick()
    } else {
        StudyOptions::default()
    };
    options.seed = args.seed;
    options.monte_carlo = args.monte_carlo;
    let options_named = |e: ConfigError| e.renamed(&[("monte_carlo", "--monte-carlo")]);
    options.check().map_err(options_named)?;
    let default = "bittanti-lovera";
    let cfg = &args.config;
    let (source, merged) = cfg.merged_text(default)?;
    let setup = cfg.setup(default)?;
    let notes = study::unused_settings(&cfg.written(default)?);
    let kind = StudyKind::for_setup(&setup, cfg.preset.as_deref());

    let out = &args.out;
    // Before any work: the directory must be replaceable and must not hold the configuration.
    rotorstate_io::atomic::check_output_dir(cfg.file().as_slice(), out)?;
    let pending = rotorstate_io::atomic::PendingDir::beside(out)?;
    let started = Instant::now();
    let mut bars = Bars::default();
    let study = study::run(kind, &setup, &options, &mut |s, f| bars.update(s, f))
        .with_context(|| format!("study of {source}"))?;
    bars.finish();
    let wall = started.elapsed().as_secs_f64();

    let p = Provenance {
        source: &source,
        config: &merged,
        seed: args.seed,
    };
    let metrics = rotorstate_report::study::metrics_json(&study, &source, wall, &notes)?;
    let metrics = serde_json::to_string_pretty(&metrics)?;
    let html = |files: &[String]| rotorstate_report::study::html(&study, &merged, files);
    let files = write_study_dir(pending, study.records(), &p, &metrics, html)?;
    let (study, source, out, files) = (&study, &source, &args.out, &files);
    let (wall_s, quick) = (wall, args.quick);
    print!(
        "{}",
        rotorstate_report::render::study::text(&StudyRun {
            study,
            source,
            wall_s,
            quick,
            out,
            files,
            notes: &notes,
        })
    );
    Ok(())
}
