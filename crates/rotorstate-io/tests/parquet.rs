//! Parquet files as other tools write them (pyarrow 26.0.1, peers/make_parquet_refs.py):
//! nullable (OPTIONAL) columns, dictionary pages, the snappy, zstd, gzip and lz4 codecs, row
//! groups of 64 rows; values rebuilt here from the script's formulas and compared exactly.
//! Before: "Disabled feature at compile time" for every codec, and "must specify definition
//! levels" for the uncompressed nullable file.

use std::path::PathBuf;

use rotorstate_io::record::read_record;

const ROWS: usize = 200;

fn data(name: &str) -> PathBuf {
    PathBuf::from(format!(
        "{}/tests/data/parquet/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
}

/// The script's columns, as f64.
fn expected(name: &str) -> Vec<f64> {
    (0..ROWS)
        .map(|k| {
            let k = k as i64;
            match name {
                "time_s" => k as f64 / 64.0,
                "a" => ((k * 37) % 101 - 50) as f64 / 64.0,
                "f" => ((k * 13) % 29 - 14) as f64 / 32.0,
                "n" => (k * 3 - 100) as f64,
                "m" => (k - 50) as f64,
                _ => unreachable!(),
            }
        })
        .collect()
}

#[test]
fn every_standard_codec_and_nullable_columns_read_exactly() {
    for codec in ["snappy", "zstd", "gzip", "lz4", "none"] {
        let t = read_record(&data(&format!("codec_{codec}.parquet")))
            .unwrap_or_else(|e| panic!("{codec}: {e}"));
        assert_eq!(
            t.names().collect::<Vec<_>>(),
            ["time_s", "a", "f", "n", "m"],
            "{codec}"
        );
        assert_eq!(t.rows(), ROWS, "{codec}");
        for name in ["time_s", "a", "f", "n", "m"] {
            let got = t.get(name).unwrap();
            let want = expected(name);
            assert_eq!(got.len(), want.len(), "{codec} {name}");
            for (r, (x, y)) in got.iter().zip(&want).enumerate() {
                assert_eq!(x.to_bits(), y.to_bits(), "{codec} {name} row {}", r + 1);
            }
        }
        // pyarrow's schema travels in the key-value metadata.
        assert!(t.metadata.contains_key("ARROW:schema"), "{codec}");
    }
}

#[test]
fn a_null_is_refused_naming_its_column_and_row() {
    let p = data("null_in_row_71.parquet");
    let e = read_record(&p).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "{}: column a, row group 1: row 71 is null; a table of numbers has a value in every row",
            p.display()
        )
    );
}

#[test]
fn a_timestamp_column_is_refused_not_read_as_numbers() {
    let p = data("timestamp.parquet");
    let e = read_record(&p).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "{}: column when: logical type Timestamp is not a plain number (decimals, dates and times are not read)",
            p.display()
        )
    );
}
