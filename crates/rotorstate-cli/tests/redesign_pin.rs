//! REGRESSION PIN of the #12 redesign: the redesign must keep every result, so `study` metrics
//! and the simulator's Parquet output are compared with those of the commit before it.
//!
//! The references in `tests/data/redesign/` were written by `peers/make_redesign_pins.py` from
//! the binary of the commit named in `tests/data/redesign/COMMIT`; the Parquet columns were
//! hashed there by pyarrow (an independent reader), here by the project's own reader. This is a
//! pin, not a correctness check: it says "unchanged", and the physics is tested elsewhere. A
//! deliberate change of results must regenerate the references in the same commit and say why.

use std::path::Path;
use std::process::Command;

use parquet::basic::{Repetition, Type as PhysicalType};
use parquet::file::reader::{FileReader, SerializedFileReader};
use serde_json::Value;
use sha2::{Digest, Sha256};

const PRESETS: [&str; 2] = ["bittanti-lovera", "prdl"];

fn reference(name: &str) -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/redesign")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

fn run(args: &[&str], out: &Path) {
    let result = Command::new(env!("CARGO_BIN_EXE_rotorstate"))
        .args(args)
        .arg(out)
        .output()
        .unwrap();
    assert!(
        result.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&result.stderr)
    );
}

/// Keys added to `metrics.json` after the pin was made (new information, no changed result):
/// the study's sample rate and the settings it did not use (issue #13).
const ADDED_SINCE: [&str; 2] = [
    "metrics.settings_not_used",
    "metrics.results.sample_rate_hz",
];

/// Values changed on purpose after the pin was made: the sidecar's `rotorstate.units`, a
/// sentence on the conventions before issue #13, is now the unit of every column
/// (`{"time_s": "s", …}`, docs/model.md §11), written by the one record writer.
const CHANGED_SINCE: [&str; 1] = ["sidecar.rotorstate.units"];

/// Results recomputed on purpose by another method after the pin was made, compared to a
/// relative tolerance instead of exactly: ARX is solved through the Cholesky factor of its
/// Gram matrix with one step of refinement rather than by Householder QR (issue #14,
/// docs/model.md §6.1), the same least-squares solution to rounding (the identification and
/// the robustness study's identifications). Measured against the pin:
/// parameters within 2e-15, the noise-free error covariance within 4e-12 (a difference of
/// two close numbers), the simulation fit within 6e-14, relative; 1e-10 leaves room for the
/// rounding of other machines and stays far below any change of method.
///
/// The simulator's sidecar summary: its floats used to lose one unit in the last place in a
/// JSON round trip through serde_json's default (approximate) float parser; with its exact
/// `float_roundtrip` parser (session 10) they are the computed values, one ulp (2e-16
/// relative) from the pinned ones; 1e-15 allows that ulp and nothing more.
const RECOMPUTED_SINCE: [(&str, f64); 3] = [
    ("metrics.results.identification", 1e-10),
    ("metrics.results.robustness", 1e-10),
    ("sidecar.rotorstate.summary", 1e-15),
];

/// Two numbers equal to `tolerance` relative to the larger magnitude.
fn close(a: &Value, b: &Value, tolerance: f64) -> bool {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => (x - y).abs() <= tolerance * x.abs().max(y.abs()),
        _ => a == b,
    }
}

/// Names of the JSON paths where two values differ (at most 20), for a readable failure.
fn differences(path: &str, a: &Value, b: &Value, found: &mut Vec<String>) {
    if found.len() >= 20 {
        return;
    }
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys = x.keys().chain(y.keys().filter(|k| !x.contains_key(*k)));
            // The run's wall-clock time is the one field that may differ.
            for key in keys.filter(|k| *k != "wall_s") {
                let at = format!("{path}.{key}");
                match (x.get(key), y.get(key)) {
                    (Some(_), Some(_)) if CHANGED_SINCE.contains(&at.as_str()) => {}
                    (Some(p), Some(q)) => differences(&at, p, q, found),
                    (None, Some(_)) if ADDED_SINCE.contains(&at.as_str()) => {}
                    _ => found.push(format!("{at}: present in one only")),
                }
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                differences(&format!("{path}[{i}]"), p, q, found);
            }
        }
        _ if a != b => {
            let recomputed = RECOMPUTED_SINCE.iter().find(|(p, _)| path.starts_with(p));
            if !recomputed.is_some_and(|&(_, tolerance)| close(a, b, tolerance)) {
                found.push(format!("{path}: pinned {a}, now {b}"));
            }
        }
        _ => {}
    }
}

#[test]
fn regression_pin_study_metrics_equal_those_before_the_redesign() {
    let tmp = tempfile::tempdir().unwrap();
    for preset in PRESETS {
        let dir = tmp.path().join(preset);
        run(&["study", "--preset", preset, "--quick", "--out"], &dir);
        let now: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap())
                .unwrap();
        let pinned = reference(&format!("{preset}.quick.metrics.json"));
        let mut found = Vec::new();
        differences("metrics", &pinned, &now, &mut found);
        assert!(found.is_empty(), "{preset}: {}", found.join("\n"));
    }
}

#[test]
fn regression_pin_simulated_parquet_equals_that_before_the_redesign() {
    let tmp = tempfile::tempdir().unwrap();
    for preset in PRESETS {
        let file = tmp.path().join(format!("{preset}.parquet"));
        run(
            &["simulate", "--preset", preset, "--duration", "60s", "--out"],
            &file,
        );
        let pinned = reference(&format!("{preset}.60s.columns.json"));
        let columns = pinned["columns"].as_array().unwrap();

        let reader = SerializedFileReader::new(std::fs::File::open(&file).unwrap()).unwrap();
        let schema = reader.metadata().file_metadata().schema_descr_ptr();
        assert_eq!(
            schema.num_columns(),
            columns.len(),
            "{preset}: column count"
        );
        for (i, column) in columns.iter().enumerate() {
            let descr = schema.column(i);
            assert_eq!(
                descr.name(),
                column["name"].as_str().unwrap(),
                "{preset}: column {i}"
            );
            assert_eq!(
                descr.physical_type(),
                PhysicalType::DOUBLE,
                "{}",
                descr.name()
            );
            let required = descr.self_type().get_basic_info().repetition() == Repetition::REQUIRED;
            assert_eq!(
                required,
                !column["nullable"].as_bool().unwrap(),
                "{}",
                descr.name()
            );
        }

        let record = rotorstate_io::record::read_record(&file).unwrap();
        let names: Vec<&str> = record.names().collect();
        assert_eq!(names.len(), columns.len(), "{preset}: record columns");
        for (name, column) in names.iter().zip(columns) {
            assert_eq!(*name, column["name"].as_str().unwrap());
            let values = record.column(name).unwrap();
            assert_eq!(
                values.len() as u64,
                column["rows"].as_u64().unwrap(),
                "{name}: rows"
            );
            let mut hash = Sha256::new();
            for v in values {
                hash.update(v.to_le_bytes());
            }
            let digest: String = hash.finalize().iter().map(|b| format!("{b:02x}")).collect();
            assert_eq!(
                digest,
                column["sha256"].as_str().unwrap(),
                "{preset}: column {name}"
            );
        }

        let sidecar: Value = serde_json::from_str(
            &std::fs::read_to_string(tmp.path().join(format!("{preset}.parquet.json"))).unwrap(),
        )
        .unwrap();
        let mut found = Vec::new();
        differences("sidecar", &pinned["sidecar"], &sidecar, &mut found);
        assert!(found.is_empty(), "{preset}: {}", found.join("\n"));
    }
}
