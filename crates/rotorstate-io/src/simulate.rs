//! Simulated data to files (docs/model.md §5.8): a simulation run with its pitch-series inputs
//! read, every row streamed to CSV or Parquet, the configuration and the run's summary in the
//! metadata; and a study's records as Parquet files with their provenance.

use std::collections::BTreeMap;
use std::path::Path;

use rotorstate::record::{META_CONFIG, META_SEED, META_SOURCE, META_VERSION};
use rotorstate::sim::{RunSummary, SimError, Simulation};
use rotorstate::study::StudyRecord;
use thiserror::Error;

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

/// Run `sim` streaming every row to the table `out` (columns [`Simulation::columns`], units in
/// the names, docs/model.md §11); metadata: version, provenance, units, and the run's summary
/// (`rotorstate.summary`, JSON). `progress` is called with the fraction done.
pub fn simulate_to_file(
    sim: &mut Simulation,
    out: &Path,
    p: &Provenance<'_>,
    progress: &mut dyn FnMut(f64),
) -> Result<RunSummary, SimulateFileError> {
    let mut meta = p.metadata();
    meta.insert(
        "rotorstate.units".to_string(),
        "SI; q in rad for a rigid flap, tip deflection over R for computed elastic modes, the shape's own scale for user shapes; qd 1/s, qdd 1/s^2".to_string(),
    );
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
