//! Readers bounded by the real file: special files refused at once by name, sizes claimed in
//! headers and footers checked against the bytes present before anything is reserved from them.
//!
//! Each case runs on a thread with a deadline of one second: on the old readers `/dev/zero` and a
//! FIFO were read (or waited on) until memory ran out, a UFF header of 2·10⁹ points reserved
//! 16 GB, and a Parquet footer of 2⁴⁰ rows reserved 8 TiB (an allocation abort).

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use rotorstate_io::pitch::read_pitch_csv;
use rotorstate_io::record::{read_record, RecordWriter, Schema};
use rotorstate_io::uff::read_uff58;

/// Run `f` on its own thread; its result within one second, or a failed test.
fn within_a_second<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(1))
        .unwrap_or_else(|_| panic!("{what}: no answer within a second"))
}

/// Every file reader of the crate on one path: the error messages, or "ok".
fn all_readers(path: &Path) -> Vec<String> {
    let p = path.to_path_buf();
    let msg = |r: Result<(), String>| r.err().unwrap_or_else(|| "ok".into());
    vec![
        msg(rotorstate_io::record::read_csv(&p)
            .map(|_| ())
            .map_err(|e| e.to_string())),
        msg(read_pitch_csv(&p).map(|_| ()).map_err(|e| e.to_string())),
        msg(rotorstate_io::uff::read_uff58_file(&p)
            .map(|_| ())
            .map_err(|e| e.to_string())),
        msg(
            rotorstate_io::config::load(rotorstate_io::config::Source::File(&p), &[])
                .map(|_| ())
                .map_err(|e| e.to_string()),
        ),
        msg(
            rotorstate_io::read_input_text(&p, rotorstate_io::input::TEXT_LIMIT, "a file")
                .map(|_| ())
                .map_err(|e| e.to_string()),
        ),
    ]
}

fn symlink_as(target: &Path, dir: &Path, name: &str) -> PathBuf {
    let link = dir.join(name);
    std::os::unix::fs::symlink(target, &link).unwrap();
    link
}

#[test]
fn dev_zero_is_refused_by_every_reader_at_once() {
    let dir = tempfile::tempdir().unwrap();
    // Under names with the extensions the readers expect, so that the type is what refuses it.
    for name in ["zero.csv", "zero.parquet", "zero.uff", "zero.toml"] {
        let link = symlink_as(Path::new("/dev/zero"), dir.path(), name);
        let shown = link.display().to_string();
        let errors = within_a_second(name, move || all_readers(&link));
        for e in &errors {
            assert_eq!(
                e,
                &format!("{shown} is a character device, not a regular file")
            );
        }
        if name.ends_with(".csv") || name.ends_with(".parquet") {
            let p = dir.path().join(name);
            let e = within_a_second(name, move || read_record(&p).unwrap_err().to_string());
            assert_eq!(
                e,
                format!("{shown} is a character device, not a regular file")
            );
        }
    }
}

#[test]
fn a_fifo_nobody_writes_is_refused_without_opening_it() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["pipe.csv", "pipe.parquet"] {
        let fifo = dir.path().join(name);
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        let shown = fifo.display().to_string();
        let f = fifo.clone();
        let errors = within_a_second(name, move || all_readers(&f));
        for e in &errors {
            assert_eq!(e, &format!("{shown} is a FIFO, not a regular file"));
        }
        let e = within_a_second(name, move || read_record(&fifo).unwrap_err().to_string());
        assert_eq!(e, format!("{shown} is a FIFO, not a regular file"));
    }
}

#[test]
fn a_directory_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("runs.csv");
    std::fs::create_dir(&d).unwrap();
    let shown = d.display().to_string();
    for e in all_readers(&d) {
        assert_eq!(e, format!("{shown} is a directory, not a regular file"));
    }
}

#[test]
fn a_missing_file_gives_its_reason_once() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("missing.csv");
    for e in all_readers(&p) {
        assert_eq!(e.matches("No such file or directory").count(), 1, "{e}");
        assert!(e.contains(&p.display().to_string()), "{e}");
    }
    // Nor through the error chain (the CLI prints every cause after the message).
    let e = read_record(&p).unwrap_err();
    let mut chain = e.to_string();
    let mut source = std::error::Error::source(&e);
    while let Some(s) = source {
        chain.push_str(&format!(": {s}"));
        source = s.source();
    }
    assert_eq!(
        chain.matches("No such file or directory").count(),
        1,
        "{chain}"
    );
}

#[test]
fn an_unknown_extension_of_an_input_is_called_an_input() {
    let e = read_record(Path::new("run.txt")).unwrap_err().to_string();
    assert_eq!(
        e,
        "run.txt: unknown input format; use a .csv or .parquet file name"
    );
    let dir = tempfile::tempdir().unwrap();
    let e = RecordWriter::create(
        &dir.path().join("out.txt"),
        &Schema::new(vec![]),
        Default::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.ends_with("out.txt: unknown output format; use a .csv or .parquet file name"));
}

// ---- UFF: the header's point count against the bytes present ------------------------------

/// The reference ASCII file with record 7's number of points (columns 11–20) replaced.
fn uff_claiming(points: &str) -> Vec<u8> {
    let path = format!("{}/tests/data/ref_58_ascii.uff", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    let old = "         4        37         1";
    assert!(text.contains(old));
    text.replacen(old, &format!("         4{points:>10}         1"), 1)
        .into_bytes()
}

#[test]
fn a_uff_header_claiming_2e9_points_is_refused_before_reserving() {
    // Fits the reader's old i32: it reserved 2·10⁹ values (16 GB) from the header.
    let bytes = uff_claiming("2000000000");
    let e = within_a_second("uff 2e9", move || {
        read_uff58(&bytes).unwrap_err().to_string()
    });
    assert!(
        e.starts_with("line 9: number of points = 2000000000 announces 2000000000 values of record 12, but only "),
        "{e}"
    );
    assert!(e.ends_with(" bytes follow"), "{e}");
}

#[test]
fn a_uff_header_claiming_the_largest_count_its_field_holds_is_refused_as_too_large() {
    // Ten digits, the most the I10 field holds (10¹² points cannot be written in it): a number,
    // refused for the bytes it would need, not called "not a number".
    let bytes = uff_claiming("9999999999");
    let e = within_a_second("uff 1e10", move || {
        read_uff58(&bytes).unwrap_err().to_string()
    });
    assert!(
        e.starts_with("line 9: number of points = 9999999999 announces 9999999999 values"),
        "{e}"
    );
}

#[test]
fn a_binary_uff_header_claiming_a_huge_byte_count_is_refused() {
    let path = format!(
        "{}/tests/data/ref_58b_binary.uff",
        env!("CARGO_MANIFEST_DIR")
    );
    let bytes = std::fs::read(path).unwrap();
    // Record 7 of the first binary dataset: 37 points, as in the ASCII file.
    let old = b"         4        37         1";
    let at = bytes.windows(old.len()).position(|w| w == old).unwrap();
    let mut b = bytes.clone();
    b[at..at + old.len()].copy_from_slice(b"         42000000000         1");
    let e = within_a_second("uff 58b", move || read_uff58(&b).unwrap_err().to_string());
    assert!(e.contains("number of points = 2000000000 announces"), "{e}");
}

// ---- Parquet: the footer's row counts against the file --------------------------------------

/// A small valid Parquet table (3 columns, 10 rows) written by our writer.
fn small_parquet(dir: &Path) -> PathBuf {
    let path = dir.join("run.parquet");
    let cols: Vec<String> = ["time_s", "a", "b"].iter().map(|s| s.to_string()).collect();
    let mut w = RecordWriter::create(&path, &Schema::new(cols), Default::default()).unwrap();
    for i in 0..10 {
        w.write_row(&[i as f64 * 0.5, i as f64, -(i as f64)])
            .unwrap();
    }
    w.finish().unwrap();
    path
}

/// `good` with its footer rewritten so that every row group, and the file, claim `rows` rows
/// (the data pages untouched).
fn with_footer_rows(good: &Path, out: &Path, rows: i64) {
    use parquet::file::metadata::{FileMetaData, ParquetMetaData, ParquetMetaDataWriter};
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let bytes = std::fs::read(good).unwrap();
    let footer_len =
        u32::from_le_bytes(bytes[bytes.len() - 8..bytes.len() - 4].try_into().unwrap());
    let data_end = bytes.len() - 8 - footer_len as usize;
    let reader = SerializedFileReader::new(std::fs::File::open(good).unwrap()).unwrap();
    let md = reader.metadata();
    let fm = md.file_metadata();
    let groups = md
        .row_groups()
        .iter()
        .map(|g| g.clone().into_builder().set_num_rows(rows).build().unwrap())
        .collect();
    let fm = FileMetaData::new(
        fm.version(),
        rows * md.num_row_groups() as i64,
        fm.created_by().map(str::to_string),
        fm.key_value_metadata().cloned(),
        fm.schema_descr_ptr(),
        fm.column_orders().cloned(),
    );
    let forged = ParquetMetaData::new(fm, groups);
    let mut file = bytes[..data_end].to_vec();
    let mut footer = Vec::new();
    ParquetMetaDataWriter::new(&mut footer, &forged)
        .finish()
        .unwrap();
    file.extend_from_slice(&footer);
    std::fs::write(out, file).unwrap();
}

#[test]
fn the_forged_footer_is_a_parquet_file_the_crate_itself_opens() {
    // The forgery is what the test means it to be: the parquet crate reads its footer and
    // reports the forged row count.
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let dir = tempfile::tempdir().unwrap();
    let good = small_parquet(dir.path());
    let bad = dir.path().join("forged.parquet");
    with_footer_rows(&good, &bad, 1 << 40);
    let r = SerializedFileReader::new(std::fs::File::open(&bad).unwrap()).unwrap();
    assert_eq!(r.metadata().file_metadata().num_rows(), 1 << 40);
    assert_eq!(r.metadata().row_group(0).num_rows(), 1 << 40);
    // Same counts as the original: the rewritten file reads back as the original.
    let same = dir.path().join("same.parquet");
    with_footer_rows(&good, &same, 10);
    let t = read_record(&same).unwrap();
    assert_eq!(t.rows(), 10);
    assert_eq!(t.get("a").unwrap()[9].to_bits(), 9f64.to_bits());
}

#[test]
fn a_parquet_footer_claiming_2_to_the_40_rows_is_refused_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let good = small_parquet(dir.path());
    let bad = dir.path().join("forged.parquet");
    with_footer_rows(&good, &bad, 1 << 40);
    let size = std::fs::metadata(&bad).unwrap().len();
    let shown = bad.display().to_string();
    let e = within_a_second("parquet 2^40", move || {
        read_record(&bad).unwrap_err().to_string()
    });
    assert_eq!(
        e,
        format!(
            "{shown}: the footer declares 1099511627776 rows of 3 columns (3298534883328 values) in a {size}-byte file; \
             more than 1024 values per byte is not a table but a damaged or hostile footer"
        )
    );
}

#[test]
fn a_parquet_footer_claiming_more_rows_than_its_pages_hold_is_refused() {
    // 1000 rows claimed, 10 present: within the expansion bound, caught when the pages end.
    let dir = tempfile::tempdir().unwrap();
    let good = small_parquet(dir.path());
    let bad = dir.path().join("forged.parquet");
    with_footer_rows(&good, &bad, 1000);
    let shown = bad.display().to_string();
    let e = within_a_second("parquet 1000", move || {
        read_record(&bad).unwrap_err().to_string()
    });
    assert_eq!(
        e,
        format!("{shown}: column time_s, row group 0: the footer declares 1000 rows but the column holds 10")
    );
}
