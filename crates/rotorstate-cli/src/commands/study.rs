//! `rotorstate study`: the papers end to end, with `DIR/report.html`, `DIR/metrics.json` and the
//! time series as Parquet files beside them. Written into a temporary directory next to `DIR`
//! and renamed into place at the end, so a failure leaves no partial report.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rotorstate::study::{bittanti_lovera, prdl, Stage, StudyOptions, TimeSeries};
use rotorstate_io::timeseries::TimeSeriesWriter;

use crate::common::{write_text, ConfigArgs};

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
    /// (at most [`MAX_MONTE_CARLO`]).
    #[arg(long, default_value_t = 0)]
    monte_carlo: usize,
    /// Seed of the noise; Monte Carlo run i uses a seed derived from it.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Short records (a smoke run in seconds).
    #[arg(long)]
    quick: bool,
}

struct Bars {
    current: Option<(Stage, ProgressBar)>,
    visible: bool,
}

impl Bars {
    fn update(&mut self, stage: Stage, f: f64) {
        if self.current.as_ref().map(|c| c.0) != Some(stage) {
            if let Some((_, b)) = self.current.take() {
                b.finish();
            }
            let b = if self.visible {
                let b = ProgressBar::new(1000);
                b.set_style(
                    ProgressStyle::with_template("{msg:28} [{bar:40}] {percent:>3}% {elapsed}")
                        .expect("static template")
                        .progress_chars("=> "),
                );
                b.set_message(stage.label());
                b
            } else {
                ProgressBar::hidden()
            };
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

fn write_parquet(dir: &Path, ts: &TimeSeries, meta: &BTreeMap<String, String>) -> Result<String> {
    let name = format!("{}.parquet", ts.name);
    let path = dir.join(&name);
    let mut w = TimeSeriesWriter::create(&path, &ts.columns, meta.clone())?;
    let n = ts.values.first().map_or(0, |v| v.len());
    let mut row = vec![0.0; ts.columns.len()];
    for k in 0..n {
        for (r, c) in row.iter_mut().zip(&ts.values) {
            *r = c[k];
        }
        w.write(&row)?;
    }
    w.finish()?;
    Ok(name)
}

/// Largest `--monte-carlo` run count: a study of more runs would take days and its per-run
/// results would not fit in memory.
pub const MAX_MONTE_CARLO: usize = 10_000;

/// Run the subcommand.
pub fn run(args: Args) -> Result<()> {
    if args.monte_carlo > MAX_MONTE_CARLO {
        anyhow::bail!(
            "--monte-carlo = {} must be at most {MAX_MONTE_CARLO} runs",
            args.monte_carlo
        );
    }
    let default = "bittanti-lovera";
    let cfg = &args.config;
    let (source, merged) = cfg.merged_text(default)?;
    // Check everything before any work or any directory is created.
    let setup = cfg.setup(default)?;
    let kind = if setup.blade.root() == rotorstate::blade::RootCondition::Cantilever
        && cfg.preset.as_deref() != Some("bittanti-lovera")
    {
        "prdl"
    } else {
        "bittanti-lovera"
    };
    let kind = match cfg.preset.as_deref() {
        Some("prdl") => "prdl",
        Some(_) => "bittanti-lovera",
        None => kind,
    };
    let mut options = if args.quick {
        StudyOptions::quick()
    } else {
        StudyOptions::default()
    };
    options.seed = args.seed;
    options.monte_carlo = args.monte_carlo;

    let out = &args.out;
    // Before any work: the directory must be replaceable and must not hold the configuration.
    if let Some(file) = cfg.file() {
        rotorstate_io::atomic::check_output_dir(&[file], out)?;
    }
    let pending = rotorstate_io::atomic::PendingDir::beside(out)?;
    let started = Instant::now();
    let mut bars = Bars {
        current: None,
        visible: std::io::stderr().is_terminal(),
    };
    let mut progress = |s: Stage, f: f64| bars.update(s, f);
    enum Done {
        Bl(Box<rotorstate::study::BittantiLoveraStudy>),
        Prdl(Box<rotorstate::study::PrdlStudy>),
    }
    let done = if kind == "prdl" {
        Done::Prdl(Box::new(
            prdl(&setup, &options, &mut progress).with_context(|| format!("study of {source}"))?,
        ))
    } else {
        Done::Bl(Box::new(
            bittanti_lovera(&setup, &options, &mut progress)
                .with_context(|| format!("study of {source}"))?,
        ))
    };
    bars.finish();
    let wall = started.elapsed().as_secs_f64();

    let mut meta = BTreeMap::new();
    meta.insert(
        "rotorstate.version".to_string(),
        env!("CARGO_PKG_VERSION").to_string(),
    );
    meta.insert("rotorstate.source".to_string(), source.clone());
    meta.insert("rotorstate.config".to_string(), merged.clone());
    meta.insert("rotorstate.seed".to_string(), args.seed.to_string());
    let series = match &done {
        Done::Bl(s) => &s.series,
        Done::Prdl(s) => &s.series,
    };
    let mut files = Vec::new();
    for ts in series {
        files.push(write_parquet(pending.path(), ts, &meta)?);
    }
    files.push("metrics.json".into());
    files.push("config.toml".into());
    let metrics = match &done {
        Done::Bl(s) => {
            serde_json::json!({"study": "bittanti-lovera", "source": source, "wall_s": wall, "results": s})
        }
        Done::Prdl(s) => {
            serde_json::json!({"study": "prdl", "source": source, "wall_s": wall, "results": s})
        }
    };
    write_text(
        &pending.path().join("metrics.json"),
        &serde_json::to_string_pretty(&metrics)?,
    )?;
    write_text(&pending.path().join("config.toml"), &merged)?;
    let html = match &done {
        Done::Bl(s) => rotorstate_report::study::bittanti_lovera_html(s, &merged, &files)?,
        Done::Prdl(s) => rotorstate_report::study::prdl_html(s, &merged, &files)?,
    };
    write_text(&pending.path().join("report.html"), &html)?;
    pending.commit()?;

    println!(
        "study {kind} of {source} in {wall:.1} s{}",
        if args.quick { " (quick)" } else { "" }
    );
    match &done {
        Done::Bl(s) => {
            println!(
                "  Table 1: |β1 error| 10% R {:.3e} rad, 90% R {:.3e} rad ({:.0}x)",
                s.table1.root_error,
                s.table1.tip_error,
                s.table1.tip_error / s.table1.root_error
            );
            for r in &s.transients.runs {
                println!(
                    "  §VI {:<58} steady RMS q1 {:.3e}",
                    r.label, r.rms_error_steady[0]
                );
            }
            println!(
                "  placement: K = 1 best {:.3} R, K = 2 best {:?} R",
                s.placement.best_k1.stations[0],
                s.placement
                    .best_k2
                    .stations
                    .iter()
                    .map(|x| (x * 1000.0).round() / 1000.0)
                    .collect::<Vec<_>>()
            );
            for r in &s.identification.rows {
                println!(
                    "  §VII {:<5} {:<12} FPE {:.3e}  Cov[ŷ−y] {:.3e}  Cov[ŷ−y₀] {:.3e}",
                    r.case,
                    r.model,
                    r.fpe,
                    r.error_covariance,
                    r.error_covariance_noise_free_estimate
                );
            }
            println!(
                "  §VII estimator floor Cov[y₀−y] {:.3e}",
                s.identification.estimator_error_covariance
            );
            for r in &s.robustness.rows {
                println!(
                    "  §VIII {:<44} Cov[ŷ−y] {:.3e}",
                    r.condition, r.arx.error_covariance
                );
            }
            if let Some(m) = &s.robustness.monte_carlo {
                println!(
                    "  §VIII Monte Carlo, {} runs (seed {}): Cov[ŷ−y] {:.3e} / {:.3e} / {:.3e} (5 / 50 / 95 %)",
                    m.runs,
                    m.seed,
                    m.error_covariance.p5,
                    m.error_covariance.p50,
                    m.error_covariance.p95
                );
            }
        }
        Done::Prdl(s) => {
            for v in &s.verdicts {
                println!("  {v}");
            }
        }
    }
    for f in std::iter::once(&"report.html".to_string()).chain(&files) {
        println!("wrote {}", out.join(f).display());
    }
    Ok(())
}
