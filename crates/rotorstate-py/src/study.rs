//! The studies (`rotorstate::study`) seen from Python: `study`, what `rotorstate study` runs,
//! returning its `metrics.json` as a dict.

use std::path::{Path, PathBuf};
use std::time::Instant;

use pyo3::prelude::*;
use rotorstate::study::{self as core, StudyKind, StudyOptions};
use rotorstate_io::simulate::{write_study_dir, Provenance};

use crate::campaign::whole;
use crate::config::{Config, Context};
use crate::errors::{error, study_error, Kind, OrRaise};

/// `e` as a `RecordError` (files) or `RotorstateError`, after `what` as the command line's
/// context.
fn failed<E: std::error::Error + 'static>(kind: Kind, what: &str, e: E) -> PyErr {
    let what = what.to_string();
    error(kind, &Context { what, error: e })
}

/// Run a study as `rotorstate study` does — the bittanti-lovera study for that preset or a
/// hinged blade, the prdl study for that preset or a cantilever blade — and return its
/// `metrics.json` as a dict: `study`, `source`, `wall_s` (s), `settings_not_used`, `results`
/// (every number of the report, in SI units: see the README's metrics.json section). With
/// `out`, the report directory is written too (`report.html`, `metrics.json`, the Parquet time
/// series, `config.toml`), replaced only when it is empty or holds an earlier report, atomically.
/// `quick`: short records; `monte_carlo`: robustness runs (0 to 10000); `seed`: the noise seed.
/// The interpreter is released during the study.
#[pyfunction]
#[pyo3(signature = (config, out=None, quick=false, monte_carlo=None, seed=None))]
pub(crate) fn study<'py>(
    py: Python<'py>,
    config: &Config,
    out: Option<PathBuf>,
    quick: bool,
    monte_carlo: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut options = if quick {
        StudyOptions::quick()
    } else {
        StudyOptions::default()
    };
    options.seed = seed.map_or(Ok(1), |s| whole(s, "seed", u64::MAX))?;
    options.monte_carlo = monte_carlo.map_or(Ok(0), |m| {
        whole(m, "monte_carlo", core::MAX_MONTE_CARLO as u64).map(|m| m as usize)
    })?;
    options.check().or_raise()?;
    let source = config.source.clone();
    let merged = config.merged_with(&[]).or_raise()?;
    let setup = config.setup_with(&[]).or_raise()?;
    let notes = core::unused_settings(&config.written().or_raise()?);
    let preset = source.strip_prefix("preset ");
    let kind = StudyKind::for_setup(&setup, preset);
    let file = preset.is_none().then(|| PathBuf::from(&source));
    let pending = match &out {
        None => None,
        Some(dir) => {
            let inputs: Vec<&Path> = file.iter().map(PathBuf::as_path).collect();
            rotorstate_io::atomic::check_output_dir(&inputs, dir)
                .map_err(|e| failed(Kind::Record, "study", e))?;
            Some(
                rotorstate_io::atomic::PendingDir::beside(dir)
                    .map_err(|e| failed(Kind::Record, "study", e))?,
            )
        }
    };
    let what = format!("study of {source}");
    let text = py.detach(|| -> PyResult<String> {
        let started = Instant::now();
        let s = core::run(kind, &setup, &options, &mut |_, _| {})
            .map_err(|e| failed(study_error(&e), &what, e))?;
        let wall = started.elapsed().as_secs_f64();
        let metrics = rotorstate_report::study::metrics_json(&s, &source, wall, &notes)
            .map_err(|e| failed(Kind::Any, &what, e))?;
        let text =
            serde_json::to_string_pretty(&metrics).map_err(|e| failed(Kind::Any, &what, e))?;
        if let Some(pending) = pending {
            let p = Provenance {
                source: &source,
                config: &merged,
                seed: options.seed,
            };
            let html = |files: &[String]| rotorstate_report::study::html(&s, &merged, files);
            write_study_dir(pending, s.records(), &p, &text, html)
                .map_err(|e| failed(Kind::Record, &what, e))?;
        }
        Ok(text)
    })?;
    py.import("json")?.call_method1("loads", (text,))
}
