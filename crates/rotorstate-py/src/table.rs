//! `Table`: a Record seen from Python — named float64 columns with units and metadata — that
//! pyarrow, pandas, polars and DuckDB read through the Arrow PyCapsule interface
//! (`__arrow_c_stream__`); `simulate`, `read` and `write`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::ffi::FFI_ArrowSchema;
use arrow_array::ffi_stream::{FFI_ArrowArrayStream, RecordBatchStreamReader};
use arrow_array::{
    Array, ArrayRef, Float64Array, RecordBatch, RecordBatchIterator, RecordBatchReader,
};
use arrow_buffer::ScalarBuffer;
use arrow_schema::{ArrowError, DataType, Field, Schema as ArrowSchema};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyCapsule, PyString};
use rotorstate::config::units::toml_float;
use rotorstate::record::{Record, Series, META_UNITS};
use rotorstate_io::record::{read_record, write_record, Schema, LAYOUT_KEYS};
use rotorstate_io::simulate::{
    attach_pitch_files, new_simulation, simulate_to_record, Provenance, RunSettings,
};

use crate::config::Config;
use crate::errors::{raise, Kind, OrRaise};

/// The key of each field's unit in the Arrow schema (the schema's metadata also holds every
/// unit under `rotorstate.units`, as the files do).
const FIELD_UNIT: &str = "unit";

/// Named float64 columns of equal length with their units and key-value metadata (the
/// configuration under `rotorstate.config`, the seed, the source, the version, the units as a
/// JSON object under `rotorstate.units`, a run's summary): the Python face of a Record.
#[pyclass(module = "rotorstate", name = "Table", frozen)]
pub struct Table {
    names: Vec<String>,
    units: Vec<String>,
    /// The columns, shared with every Arrow export (no copy).
    columns: Vec<ScalarBuffer<f64>>,
    metadata: BTreeMap<String, String>,
}

impl Table {
    /// The table of a Record (its columns moved, not copied), with its units under
    /// `rotorstate.units` as the file writers put them.
    pub(crate) fn from_record(mut record: Record) -> Table {
        let mut metadata = std::mem::take(&mut record.metadata);
        metadata.insert(META_UNITS.to_string(), Schema::of(&record).units_json());
        let (mut names, mut units, mut columns) = (Vec::new(), Vec::new(), Vec::new());
        for s in record.into_series() {
            names.push(s.name);
            units.push(s.unit);
            columns.push(ScalarBuffer::from(s.values));
        }
        Table {
            names,
            units,
            columns,
            metadata,
        }
    }

    /// The Record of this table (its columns copied), its units kept.
    pub(crate) fn to_record(&self) -> PyResult<Record> {
        let series = (self.names.iter().zip(&self.units).zip(&self.columns))
            .map(|((name, unit), values)| Series {
                name: name.clone(),
                unit: unit.clone(),
                values: values.to_vec(),
            })
            .collect();
        let mut record = Record::new(series).or_raise()?;
        record.metadata = self.metadata.clone();
        Ok(record)
    }

    fn index(&self, name: &str) -> PyResult<usize> {
        self.names.iter().position(|n| n == name).ok_or_else(|| {
            // The Record's own message: the name asked for and the columns present.
            let shown = Record::new(
                (self.names.iter())
                    .map(|n| Series::new(n.clone(), Vec::new()))
                    .collect(),
            )
            .unwrap_or_default();
            match shown.column(name) {
                Err(e) => crate::errors::error(Kind::Record, &e),
                Ok(_) => raise(Kind::Record, format!("no column {name}")),
            }
        })
    }

    fn rows(&self) -> usize {
        self.columns.first().map_or(0, |c| c.len())
    }

    /// The Arrow schema: one non-nullable float64 field per column with its unit in the field's
    /// metadata (`unit`), the table's metadata in the schema's.
    fn arrow_schema(&self) -> Arc<ArrowSchema> {
        let fields: Vec<Field> = (self.names.iter().zip(&self.units))
            .map(|(n, u)| {
                let f = Field::new(n, DataType::Float64, false);
                match u.is_empty() {
                    true => f,
                    false => f.with_metadata(
                        [(FIELD_UNIT.to_string(), u.clone())]
                            .into_iter()
                            .collect::<std::collections::HashMap<_, _>>(),
                    ),
                }
            })
            .collect();
        Arc::new(ArrowSchema::new(fields).with_metadata(self.metadata.clone()))
    }

    fn batch(&self) -> Result<RecordBatch, ArrowError> {
        let columns: Vec<ArrayRef> = (self.columns.iter())
            .map(|c| Arc::new(Float64Array::new(c.clone(), None)) as ArrayRef)
            .collect();
        let options = arrow_array::RecordBatchOptions::new().with_row_count(Some(self.rows()));
        RecordBatch::try_new_with_options(self.arrow_schema(), columns, &options)
    }

    /// A table from any object with `__arrow_c_stream__` (pyarrow, polars, DuckDB results):
    /// float64 columns without nulls; a field's `unit` metadata gives its unit, else its name.
    fn from_arrow_stream(obj: &Bound<'_, PyAny>) -> PyResult<Table> {
        let capsule = obj.call_method0("__arrow_c_stream__")?;
        let capsule = capsule
            .cast::<PyCapsule>()
            .map_err(|_| PyTypeError::new_err("__arrow_c_stream__ did not return a PyCapsule"))?;
        let ptr = capsule
            .pointer_checked(Some(c"arrow_array_stream"))?
            .cast::<FFI_ArrowArrayStream>();
        // SAFETY: the capsule named "arrow_array_stream" holds an ArrowArrayStream (the Arrow
        // PyCapsule interface); `from_raw` moves it out and marks the capsule's one released,
        // so the capsule's destructor does not release it again.
        let reader = unsafe { RecordBatchStreamReader::from_raw(ptr.as_ptr()) }
            .map_err(|e| raise(Kind::Record, format!("reading an Arrow stream: {e}")))?;
        let schema = reader.schema();
        let mut names = Vec::new();
        let mut units = Vec::new();
        for f in schema.fields() {
            if f.data_type() != &DataType::Float64 {
                return Err(raise(
                    Kind::Record,
                    format!(
                        "column {} is {}; a rotorstate table holds float64 columns (cast it first)",
                        f.name(),
                        f.data_type()
                    ),
                ));
            }
            names.push(f.name().clone());
            units.push(match f.metadata().get(FIELD_UNIT) {
                Some(u) => u.clone(),
                None => rotorstate::record::unit_of(f.name()).to_string(),
            });
        }
        let mut data: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        for batch in reader {
            let batch =
                batch.map_err(|e| raise(Kind::Record, format!("reading an Arrow stream: {e}")))?;
            for (i, col) in batch.columns().iter().enumerate() {
                if col.null_count() > 0 {
                    let row = data[i].len() + (0..col.len()).find(|&r| col.is_null(r)).unwrap_or(0);
                    return Err(raise(
                        Kind::Record,
                        format!("column {} is null at row {row}", names[i]),
                    ));
                }
                let values = col.as_any().downcast_ref::<Float64Array>().ok_or_else(|| {
                    raise(
                        Kind::Record,
                        format!("column {} is not float64 in a batch", names[i]),
                    )
                })?;
                data[i].extend_from_slice(values.values());
            }
        }
        let series = (names.into_iter().zip(units).zip(data))
            .map(|((name, unit), values)| Series { name, unit, values })
            .collect();
        let mut record = Record::new(series).or_raise()?;
        record.metadata = (schema.metadata.iter())
            .filter(|(k, _)| !LAYOUT_KEYS.contains(&k.as_str()))
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        Ok(Table::from_record(record))
    }
}

#[pymethods]
impl Table {
    /// The column names, in order.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.names.clone()
    }

    /// `{name: unit}` of every column (`""` where the unit is unknown; `"1"` dimensionless).
    #[getter]
    fn units(&self) -> BTreeMap<String, String> {
        (self.names.iter().cloned())
            .zip(self.units.iter().cloned())
            .collect()
    }

    /// The key-value metadata (`rotorstate.config`, `rotorstate.seed`, `rotorstate.source`,
    /// `rotorstate.version`, `rotorstate.units`, `rotorstate.summary`, …), as text.
    #[getter]
    fn metadata(&self) -> BTreeMap<String, String> {
        self.metadata.clone()
    }

    /// The configuration's TOML text the table was made with (`rotorstate.config`), if any.
    #[getter]
    fn config(&self) -> Option<String> {
        self.metadata.get(rotorstate::record::META_CONFIG).cloned()
    }

    /// The number of rows (samples).
    #[getter]
    fn num_rows(&self) -> usize {
        self.rows()
    }

    fn __len__(&self) -> usize {
        self.rows()
    }

    fn __contains__(&self, name: &str) -> bool {
        self.names.iter().any(|n| n == name)
    }

    /// A column by name, as a new float64 numpy array (in the column's unit, `units[name]`).
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let i = self.index(name)?;
        Ok(PyArray1::from_slice(py, &self.columns[i]))
    }

    /// The whole table as a new 2-D float64 array, rows × columns in the order of `columns`.
    fn to_numpy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (rows, width) = (self.rows(), self.columns.len());
        let mut flat = vec![0.0; rows * width];
        for (j, c) in self.columns.iter().enumerate() {
            for (r, v) in c.iter().enumerate() {
                flat[r * width + j] = *v;
            }
        }
        let a = PyArray1::from_vec(py, flat);
        a.reshape([rows, width])
    }

    /// The table as an Arrow C stream (the Arrow PyCapsule interface): one batch of float64
    /// columns, sharing this table's memory. `requested_schema` is ignored (the table has one
    /// representation).
    #[pyo3(signature = (requested_schema=None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        let _ = requested_schema;
        let batch = self
            .batch()
            .map_err(|e| raise(Kind::Record, format!("exporting the table to Arrow: {e}")))?;
        let schema = batch.schema();
        let reader = RecordBatchIterator::new(vec![Ok(batch)], schema);
        let stream = FFI_ArrowArrayStream::new(Box::new(reader));
        PyCapsule::new_with_value(py, stream, c"arrow_array_stream")
    }

    /// The table's Arrow schema as a PyCapsule (`arrow_schema`).
    fn __arrow_c_schema__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyCapsule>> {
        let schema = FFI_ArrowSchema::try_from(self.arrow_schema().as_ref())
            .map_err(|e| raise(Kind::Record, format!("exporting the schema to Arrow: {e}")))?;
        PyCapsule::new_with_value(py, schema, c"arrow_schema")
    }

    /// A table from any object that exports an Arrow stream (`__arrow_c_stream__`: a pyarrow
    /// Table, a polars DataFrame, …) whose columns are float64 without nulls.
    #[staticmethod]
    fn from_arrow(data: &Bound<'_, PyAny>) -> PyResult<Table> {
        Table::from_arrow_stream(data)
    }

    fn __repr__(&self) -> String {
        let shown: Vec<&str> = self.names.iter().take(6).map(String::as_str).collect();
        let more = if self.names.len() > 6 { ", …" } else { "" };
        format!(
            "Table({} rows × {} columns: {}{more})",
            self.rows(),
            self.names.len(),
            shown.join(", ")
        )
    }
}

/// A duration as a `--duration` text: a string as written (`"20 s"`), a number in s.
fn duration_text(value: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(s.to_str()?.to_string());
    }
    Ok(toml_float(value.extract::<f64>().map_err(|_| {
        PyTypeError::new_err("duration is a number of seconds or a text with a unit (\"20 s\")")
    })?))
}

/// Run the rotor simulator on `config` (docs/model.md §5) as `rotorstate simulate` does, into a
/// Table in memory: the same columns, units and metadata as the file it writes.
///
/// `duration` (s, or a text with a unit) sets `simulation.duration`, `rate` (Hz)
/// `simulation.rate`, `snr` (dB) `measurement.snr_db`, `seed` `simulation.seed`, `sensors`
/// (radius fractions or lengths with a unit) `sensors.stations`; `None` keeps the
/// configuration's value. The interpreter is free for other threads during the run.
#[pyfunction]
#[pyo3(signature = (config, duration=None, rate=None, snr=None, seed=Some(0), sensors=None))]
pub(crate) fn simulate(
    py: Python<'_>,
    config: &Config,
    duration: Option<&Bound<'_, PyAny>>,
    rate: Option<f64>,
    snr: Option<f64>,
    seed: Option<u64>,
    sensors: Option<Vec<Bound<'_, PyAny>>>,
) -> PyResult<Table> {
    let sensors = match sensors {
        None => None,
        Some(list) => Some(
            list.iter()
                .map(|s| match s.cast::<PyString>() {
                    Ok(t) => Ok(t.to_str()?.to_string()),
                    Err(_) => Ok(toml_float(s.extract::<f64>()?)),
                })
                .collect::<PyResult<Vec<String>>>()?,
        ),
    };
    let settings = RunSettings {
        duration: duration.map(duration_text).transpose()?,
        rate,
        snr_db: snr,
        seed,
        sensors,
    };
    let more = settings.overrides();
    let merged = config.merged_with(&more).or_raise()?;
    let setup = config.setup_with(&more).or_raise()?;
    let source = config.source.clone();
    let base = config.base.clone();
    let (record, _summary) = py
        .detach(move || {
            let mut sim = new_simulation(&setup, &source)?;
            attach_pitch_files(&mut sim, &base)?;
            let p = Provenance {
                source: &source,
                config: &merged,
                seed: setup.simulation.seed,
            };
            simulate_to_record(&mut sim, &p, &mut |_| {})
        })
        .or_raise()?;
    Ok(Table::from_record(record))
}

/// Read one of the project's tables (CSV or Parquet by extension; a CSV file's metadata from its
/// sidecar `<file>.json`, a Parquet file's from the footer), with every check of the command
/// line's readers.
#[pyfunction]
pub(crate) fn read(py: Python<'_>, path: PathBuf) -> PyResult<Table> {
    let record = py.detach(|| read_record(&path)).or_raise()?;
    Ok(Table::from_record(record))
}

/// Write a table (a `Table`, or any Arrow table of float64 columns: pyarrow, polars) to CSV or
/// Parquet by extension, atomically, with its metadata (Parquet footer and sidecar
/// `<file>.json`), as the command line writes its outputs.
#[pyfunction]
pub(crate) fn write(py: Python<'_>, table: &Bound<'_, PyAny>, path: PathBuf) -> PyResult<()> {
    let record = match table.cast::<Table>() {
        Ok(t) => t.get().to_record()?,
        Err(_) if table.hasattr("__arrow_c_stream__")? => {
            Table::from_arrow_stream(table)?.to_record()?
        }
        Err(_) => {
            return Err(PyTypeError::new_err(format!(
                "write takes a rotorstate Table or an Arrow table (__arrow_c_stream__), not {}",
                table.get_type().name()?
            )))
        }
    };
    let path: &Path = &path;
    py.detach(|| write_record(path, &record)).or_raise()
}
