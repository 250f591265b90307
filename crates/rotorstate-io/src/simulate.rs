//! Simulated data to files (docs/model.md §5.8): a simulation run with its pitch-series inputs
//! read, every row streamed to CSV or Parquet, the configuration and the run's summary in the
//! metadata; and a study's records as Parquet files with their provenance.

use std::collections::BTreeMap;
use std::path::Path;

use rotorstate::config::units::{format_number, toml_float};
use rotorstate::record::{
    Record, Series, META_CONFIG, META_SEED, META_SOURCE, META_UNITS, META_VERSION,
};
use rotorstate::scenario::Setup;
use rotorstate::sim::{RunSummary, SampleSink, SimError, Simulation};
use rotorstate::study::StudyRecord;
use thiserror::Error;

use crate::atomic::{OutputDirError, PendingDir};
use crate::pitch::read_pitch_csv;
use crate::record::{write_record, RecordIoError, RecordWriter, Schema};

/// Why a simulation could not be run to its file.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimulateFileError {
    /// A pitch file could not be read, or the output written.
    #[error(transparent)]
    Record(#[from] RecordIoError),
    /// A pitch series does not fit the run.
    #[error(transparent)]
    Pitch(SimError),
    /// The configuration cannot be simulated.
    #[error("{what}")]
    Setup {
        /// Where the configuration came from, and the key to blame if one is.
        what: String,
        /// Why.
        #[source]
        error: SimError,
    },
    /// The run failed.
    #[error("simulating {what}")]
    Run {
        /// Where the configuration came from.
        what: String,
        /// Why.
        #[source]
        error: SimError,
    },
    /// The summary could not be serialised.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

/// A run's settings given besides its configuration (a command line's `--duration`, `--rate`,
/// `--snr`, `--seed`), each setting one key of the configuration (docs/model.md §5.8).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunSettings {
    /// Run length as written, with a unit or in s (`simulation.duration`, e.g. `20s`).
    pub duration: Option<String>,
    /// Output samples per second, Hz (`simulation.rate`).
    pub rate: Option<f64>,
    /// Signal-to-noise ratio of the accelerometers, dB (`measurement.snr_db`).
    pub snr_db: Option<f64>,
    /// Seed of noise and PRBS inputs (`simulation.seed`).
    pub seed: Option<u64>,
    /// Accelerometer stations (`sensors.stations`): radius fractions, or lengths with a unit.
    pub sensors: Option<Vec<String>>,
}

/// Stations as a TOML array: a number stays a number (a radius fraction), anything else is
/// quoted (a length with a unit, checked where the configuration is).
fn toml_stations(stations: &[String]) -> String {
    let items: Vec<String> = stations
        .iter()
        .map(|s| match s.trim().parse::<f64>() {
            Ok(x) => toml_float(x),
            Err(_) => format!("\"{}\"", s.trim().replace('"', "")),
        })
        .collect();
    format!("[{}]", items.join(", "))
}

impl RunSettings {
    /// The settings given, as `key=value` overrides (applied after any `--set`).
    pub fn overrides(&self) -> Vec<String> {
        let set = |key: &str, v: Option<String>| v.map(|v| format!("{key}={v}"));
        let duration = (self.duration.as_ref()).map(|d| format!("\"{}\"", d.trim_matches('"')));
        [
            set("simulation.duration", duration),
            set("simulation.rate", self.rate.map(toml_float)),
            set("measurement.snr_db", self.snr_db.map(toml_float)),
            set("simulation.seed", self.seed.map(|s| s.to_string())),
            set(
                "sensors.stations",
                self.sensors.as_deref().map(toml_stations),
            ),
        ]
        .into_iter()
        .flatten()
        .collect()
    }
}

/// The simulation of a checked configuration from `source` (`preset NAME` or its file). A rotor
/// too slow for the periodic solution is blamed on the key that sets its speed
/// (`rotor.speed = … rad/s`).
pub fn new_simulation(setup: &Setup, source: &str) -> Result<Simulation, SimulateFileError> {
    Simulation::new(setup).map_err(|error| {
        let what = match error {
            SimError::TooSlow { .. } => {
                let speed = format_number(setup.rotor.speed());
                format!("{source}: rotor.speed = {speed} rad/s")
            }
            _ => source.to_string(),
        };
        SimulateFileError::Setup { what, error }
    })
}

/// Read the simulation's pitch-series files (paths relative to `base`, the configuration
/// file's directory) and attach them.
pub fn attach_pitch_files(sim: &mut Simulation, base: &Path) -> Result<(), SimulateFileError> {
    for (i, path) in sim.pitch_files() {
        let series = read_pitch_csv(&base.join(&path))?;
        sim.attach_pitch_series(i, series)
            .map_err(SimulateFileError::Pitch)?;
    }
    Ok(())
}

/// What a simulated table carries besides its rows: the configuration's source (`preset
/// NAME` or its file), its TOML text after overrides, and the noise seed.
#[derive(Debug, Clone, Copy)]
pub struct Provenance<'a> {
    /// `preset NAME` or the configuration file.
    pub source: &'a str,
    /// The configuration's TOML text.
    pub config: &'a str,
    /// The noise seed.
    pub seed: u64,
}

impl Provenance<'_> {
    /// The metadata of a table made from it: `rotorstate.version` (of this crate),
    /// `rotorstate.source`, `rotorstate.config`, `rotorstate.seed`.
    pub fn metadata(&self) -> BTreeMap<String, String> {
        BTreeMap::from([
            (
                META_VERSION.to_string(),
                env!("CARGO_PKG_VERSION").to_string(),
            ),
            (META_SOURCE.to_string(), self.source.to_string()),
            (META_CONFIG.to_string(), self.config.to_string()),
            (META_SEED.to_string(), self.seed.to_string()),
        ])
    }
}

/// Write each record of a study as `dir/{name}.parquet` with the provenance's metadata;
/// returns the file names, in order.
pub fn write_study_records(
    dir: &Path,
    records: &[StudyRecord],
    p: &Provenance<'_>,
) -> Result<Vec<String>, RecordIoError> {
    let mut files = Vec::new();
    for r in records {
        let name = format!("{}.parquet", r.name);
        let mut record = r.record.clone();
        record.metadata = p.metadata();
        write_record(&dir.join(&name), &record)?;
        files.push(name);
    }
    Ok(files)
}

/// Why a study's directory could not be written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum StudyDirError {
    /// A record could not be written.
    #[error(transparent)]
    Record(#[from] RecordIoError),
    /// A text file could not be written.
    #[error("writing {0}")]
    Write(String, #[source] std::io::Error),
    /// The directory could not be moved into place.
    #[error(transparent)]
    Dir(#[from] OutputDirError),
    /// The report could not be rendered.
    #[error(transparent)]
    Report(Box<dyn std::error::Error + Send + Sync>),
}

/// Write a study's directory (docs/model.md §3.6 and the papers' reproduction): into `pending`,
/// each record as `{name}.parquet` with the provenance's metadata ([`write_study_records`]),
/// `metrics.json` (the text given), `config.toml` (the provenance's configuration) and
/// `report.html`, rendered by `report_html` from the names of the other files; then move the
/// directory into place ([`PendingDir::commit`]). Returns the names written, relative to the
/// directory: `report.html` first, then the records, `metrics.json` and `config.toml`.
pub fn write_study_dir<E: std::error::Error + Send + Sync + 'static>(
    pending: PendingDir,
    records: &[StudyRecord],
    p: &Provenance<'_>,
    metrics_json: &str,
    report_html: impl FnOnce(&[String]) -> Result<String, E>,
) -> Result<Vec<String>, StudyDirError> {
    let dir = pending.path().to_path_buf();
    let mut files = write_study_records(&dir, records, p)?;
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|e| StudyDirError::Write(path.display().to_string(), e))
    };
    write("metrics.json", metrics_json)?;
    write("config.toml", p.config)?;
    files.extend(["metrics.json".to_string(), "config.toml".to_string()]);
    let html = report_html(&files).map_err(|e| StudyDirError::Report(Box::new(e)))?;
    write("report.html", &html)?;
    pending.commit()?;
    files.insert(0, "report.html".to_string());
    Ok(files)
}

/// Run `sim` streaming every row to the table `out` (columns [`Simulation::columns`], units in
/// the names, docs/model.md §11); metadata: version, provenance, units, and the run's summary
/// (`rotorstate.summary`, JSON). `progress` is called with the fraction done.
pub fn simulate_to_file(
    sim: &mut Simulation,
    out: &Path,
    p: &Provenance<'_>,
    progress: &mut dyn FnMut(f64),
) -> Result<RunSummary, SimulateFileError> {
    // The columns' units go in under META_UNITS, written by the RecordWriter.
    let meta = p.metadata();
    let mut writer = RecordWriter::create(out, &Schema::new(sim.columns()), meta)?;
    let summary = sim
        .run(&mut writer, progress)
        .map_err(|error| SimulateFileError::Run {
            what: p.source.to_string(),
            error,
        })?;
    let summary_json = serde_json::to_string(&summary)?;
    writer.finish_with(BTreeMap::from([(
        "rotorstate.summary".to_string(),
        summary_json,
    )]))?;
    Ok(summary)
}

/// Rows of a simulation gathered column by column.
struct ColumnSink {
    columns: Vec<Vec<f64>>,
}

impl SampleSink for ColumnSink {
    fn write_row(&mut self, row: &[f64]) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        for (c, v) in self.columns.iter_mut().zip(row) {
            c.push(*v);
        }
        Ok(())
    }

    fn write_rows(
        &mut self,
        rows: &[f64],
        width: usize,
    ) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        for c in &mut self.columns {
            c.reserve(rows.len() / width.max(1));
        }
        for row in rows.chunks_exact(width) {
            self.write_row(row)?;
        }
        Ok(())
    }
}

/// Run `sim` into a Record in memory: the columns, units and metadata of the table
/// [`simulate_to_file`] writes (version, provenance, [`META_UNITS`] and `rotorstate.summary`),
/// for callers that keep the run in memory (the Python package). `progress` is called with the
/// fraction done.
pub fn simulate_to_record(
    sim: &mut Simulation,
    p: &Provenance<'_>,
    progress: &mut dyn FnMut(f64),
) -> Result<(Record, RunSummary), SimulateFileError> {
    let names = sim.columns();
    let mut sink = ColumnSink {
        columns: vec![Vec::new(); names.len()],
    };
    let summary = sim
        .run(&mut sink, progress)
        .map_err(|error| SimulateFileError::Run {
            what: p.source.to_string(),
            error,
        })?;
    let series = names
        .into_iter()
        .zip(sink.columns)
        .map(|(n, v)| Series::new(n, v))
        .collect();
    let mut record =
        Record::new(series).expect("the simulator's columns are distinct and of one length");
    let mut meta = p.metadata();
    meta.insert(META_UNITS.to_string(), Schema::of(&record).units_json());
    meta.insert(
        "rotorstate.summary".to_string(),
        serde_json::to_string(&summary)?,
    );
    record.metadata = meta;
    Ok((record, summary))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorstate::record::{Record, Series};
    use rotorstate::scenario::Config;

    #[test]
    fn a_study_directory_holds_its_records_metrics_configuration_and_report() {
        let parent = tempfile::tempdir().unwrap();
        let out = parent.path().join("study");
        let record = Record::new(vec![Series::new("time_s", vec![0.0, 0.5])]).unwrap();
        let records = [StudyRecord {
            name: "run".into(),
            record,
        }];
        let p = Provenance {
            source: "preset x",
            config: "[rotor]\n",
            seed: 7,
        };
        let pending = PendingDir::beside(&out).unwrap();
        let mut seen = Vec::new();
        let files = write_study_dir(pending, &records, &p, "{}", |f: &[String]| {
            seen = f.to_vec();
            Ok::<_, std::io::Error>(format!("<p>{}</p>", f.join(" ")))
        })
        .unwrap();
        assert_eq!(seen, ["run.parquet", "metrics.json", "config.toml"]);
        assert_eq!(files[0], "report.html");
        assert_eq!(files[1..], seen[..]);
        let read = |name: &str| std::fs::read_to_string(out.join(name)).unwrap();
        assert_eq!(
            read("report.html"),
            "<p>run.parquet metrics.json config.toml</p>"
        );
        assert_eq!(read("metrics.json"), "{}");
        assert_eq!(read("config.toml"), "[rotor]\n");
        let back = crate::record::read_record(&out.join("run.parquet")).unwrap();
        assert_eq!(back.get("time_s").unwrap(), &[0.0, 0.5][..]);
        assert_eq!(back.metadata.get(META_SEED).map(String::as_str), Some("7"));
    }

    #[test]
    fn run_settings_set_their_keys() {
        let settings = RunSettings {
            duration: Some("\"500 ms\"".into()),
            rate: Some(2000.0),
            snr_db: Some(30.0),
            seed: Some(9),
            sensors: Some(vec!["0.25".into(), "6 m".into()]),
        };
        let overrides = settings.overrides();
        let setup = Config::preset_with_overrides("bittanti-lovera", &overrides)
            .unwrap()
            .check()
            .unwrap();
        assert!((setup.simulation.duration - 0.5).abs() < 1e-12);
        assert_eq!(setup.simulation.rate.to_bits(), 2000f64.to_bits());
        assert_eq!(setup.simulation.measurement.snr_db, Some(30.0));
        assert_eq!(setup.simulation.seed, 9);
        // bittanti-lovera: R = 8 m, so 0.25 R is 2 m.
        assert_eq!(setup.sensors, [2.0, 6.0]);
        assert!(RunSettings::default().overrides().is_empty());
    }

    #[test]
    fn a_run_in_memory_is_the_table_simulate_writes() {
        let overrides = RunSettings {
            duration: Some("0.2 s".into()),
            rate: Some(500.0),
            snr_db: Some(30.0),
            seed: Some(3),
            sensors: None,
        }
        .overrides();
        let source = "preset bittanti-lovera";
        let setup = Config::preset_with_overrides("bittanti-lovera", &overrides)
            .unwrap()
            .check()
            .unwrap();
        let merged = rotorstate::scenario::merged_toml(
            rotorstate::scenario::preset_text("bittanti-lovera").unwrap(),
            &overrides,
        )
        .unwrap();
        let p = Provenance {
            source,
            config: &merged,
            seed: 3,
        };
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("run.parquet");
        let mut sim = new_simulation(&setup, source).unwrap();
        let on_file = simulate_to_file(&mut sim, &out, &p, &mut |_| {}).unwrap();
        let mut sim = new_simulation(&setup, source).unwrap();
        let (record, in_memory) = simulate_to_record(&mut sim, &p, &mut |_| {}).unwrap();
        assert_eq!(on_file, in_memory);
        let back = crate::record::read_record(&out).unwrap();
        assert_eq!(back.rows(), 101);
        assert_eq!(record.series(), back.series());
        assert_eq!(record.metadata, back.metadata);
        let units: serde_json::Value = serde_json::from_str(&record.metadata[META_UNITS]).unwrap();
        assert_eq!(units["time_s"], "s");
        assert_eq!(units["b1_acc1_mps2"], "m/s^2");
    }

    #[test]
    fn a_rotor_too_slow_is_blamed_on_its_speed() {
        let overrides = ["rotor.speed=1e-4".to_string()];
        let config = Config::preset_with_overrides("bittanti-lovera", &overrides).unwrap();
        let e = new_simulation(&config.check().unwrap(), "preset bittanti-lovera").unwrap_err();
        assert!(matches!(
            e,
            SimulateFileError::Setup {
                error: SimError::TooSlow { .. },
                ..
            }
        ));
        assert_eq!(
            e.to_string(),
            "preset bittanti-lovera: rotor.speed = 0.0001 rad/s"
        );
    }

    #[test]
    fn a_report_that_fails_to_render_leaves_no_directory() {
        let parent = tempfile::tempdir().unwrap();
        let out = parent.path().join("study");
        let p = Provenance {
            source: "s",
            config: "",
            seed: 1,
        };
        let pending = PendingDir::beside(&out).unwrap();
        let fail = |_: &[String]| Err(std::io::Error::other("no plot"));
        let e = write_study_dir(pending, &[], &p, "{}", fail).unwrap_err();
        assert_eq!(e.to_string(), "no plot");
        assert!(!out.exists());
        assert_eq!(std::fs::read_dir(parent.path()).unwrap().count(), 0);
    }
}
