use std::collections::{BTreeMap, HashMap};

use rotorstate::daq::{
    code_to_volts, Frame, FrameFormat, FrameSink, FrameSynchronizer, SyncSettings,
    SyntheticRecording,
};

use super::*;
use crate::record::{read_record, ColumnType, RecordWriter, Schema};

/// A damaged synthetic PRDL recording of `frames` frames (slips, flips, dropouts, garbage
/// every `spacing` frames): its bytes and generator.
fn recording(frames: u64, spacing: u64) -> (Vec<u8>, SyntheticRecording) {
    let rec = SyntheticRecording {
        format: FrameFormat::prdl(),
        frames,
        seed: 5,
        damage_spacing: spacing,
        leading_bits: 77,
        trailing_bits: 3,
    };
    let mut bytes = Vec::new();
    rec.write(&mut bytes).unwrap();
    (bytes, rec)
}

/// Decode `bytes` into `sink` in chunks of 4099 bytes (not a multiple of anything).
fn decode(bytes: &[u8], sink: &mut dyn FrameSink) {
    let mut sync = FrameSynchronizer::new(FrameFormat::prdl(), SyncSettings::default()).unwrap();
    for chunk in bytes.chunks(4099) {
        sync.feed(chunk, sink);
    }
    sync.finish();
}

/// The codes-as-dictionary table reads back (through `read_record`, i.e. the parquet
/// crate's own decoder) as exactly the `f64` values the row writer stores for the same frames
/// (volts in exact `FLOAT`, `frame` in `INT64`), over several row groups and a last partial
/// group of 8; and those volts are the volts of the codes the generator sent (a data flip
/// delivered flipped: PCM has no checksum).
#[test]
fn frames_read_back_as_the_row_writers_volts_and_the_generators_codes() {
    let dir = tempfile::tempdir().unwrap();
    let (bytes, rec) = recording(5_003, 97);
    let truth = rec.write(std::io::sink()).unwrap();
    let codes_path = dir.path().join("codes.parquet");
    let mut w =
        FrameParquetWriter::with_group_rows(&codes_path, 44, 10, 1000.0, BTreeMap::new(), 1024)
            .unwrap();
    let mut rows: Vec<f64> = Vec::new();
    let mut tee = |f: &Frame<'_>| {
        w.frame(f);
        rows.push(f.index as f64 / 1000.0);
        rows.push(f.index as f64);
        rows.extend(f.data().iter().map(|&c| code_to_volts(c as u16)));
    };
    decode(&bytes, &mut tee);
    let delivered = rows.len() / 46;
    assert_eq!(w.rows(), delivered as u64);
    assert!(delivered % 8 != 0 && delivered > 4 * 1024, "{delivered}");
    w.finish(BTreeMap::new()).unwrap();

    let rows_path = dir.path().join("rows.parquet");
    let mut names = vec!["time_s".to_string(), "frame".to_string()];
    names.extend((1..=44).map(|i| format!("ch{i}_v")));
    let mut types = vec![ColumnType::Double, ColumnType::Int64];
    types.resize(46, ColumnType::Float);
    let mut old =
        RecordWriter::create(&rows_path, &Schema::typed(names, types), BTreeMap::new()).unwrap();
    old.write_rows(&rows, 46).unwrap();
    old.finish().unwrap();

    let new = read_record(&codes_path).unwrap();
    let old = read_record(&rows_path).unwrap();
    assert!(new.names().eq(old.names()));
    assert_eq!(new.rows(), delivered);
    for (c, (a, b)) in new.series().iter().zip(old.series()).enumerate() {
        let (a, b) = (&a.values, &b.values);
        assert_eq!(a.len(), b.len());
        for (r, (x, y)) in a.iter().zip(b).enumerate() {
            assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "column {} row {r}",
                new.series()[c].name
            );
        }
    }
    // Against the generator: every frame it did not lose, in order, with its words.
    let lost: std::collections::HashSet<u64> = truth
        .lost
        .iter()
        .flat_map(|&(first, count)| first..first + count)
        .collect();
    let kept: Vec<u64> = (0..truth.frames_sent)
        .filter(|k| !lost.contains(k))
        .collect();
    let flips: HashMap<(u64, usize), u32> =
        truth.flips.iter().map(|&(k, w, m)| ((k, w), m)).collect();
    let frame = new.get("frame").unwrap();
    assert_eq!(frame.len(), kept.len());
    for (row, &k) in kept.iter().enumerate() {
        assert_eq!(frame[row].to_bits(), (k as f64).to_bits());
        for i in 0..44 {
            let code = rec.word(k, i) ^ flips.get(&(k, i)).copied().unwrap_or(0);
            assert_eq!(
                new.series()[2 + i].values[row].to_bits(),
                (-5.0 + f64::from(code) * 10.0 / 1024.0).to_bits(),
                "frame {k} word {i}"
            );
        }
    }
    // The scale is stated for readers that want codes.
    let scale: serde_json::Value =
        serde_json::from_str(&new.metadata["rotorstate.daq.codes"]).unwrap();
    assert_eq!(scale["bits"], 10);
    assert_eq!(scale["volts_per_code"], 10.0 / 1024.0);
    assert_eq!(scale["offset_v"], -5.0);
}

/// The size is the codes' (10 bits a word) plus 8 bytes of `time_s` a frame, the dictionary
/// pages and a few hundred bytes of headers and footer: about the raw stream's 57.5 bytes a
/// frame (analytic bound, not the writer's own figure).
#[test]
fn a_decoded_file_is_about_the_size_of_the_raw_stream() {
    let dir = tempfile::tempdir().unwrap();
    let (bytes, _) = recording(40_000, 1000);
    let path = dir.path().join("x.parquet");
    let mut w = FrameParquetWriter::create(&path, 44, 10, 1000.0, BTreeMap::new()).unwrap();
    decode(&bytes, &mut w);
    let rows = w.rows();
    w.finish(BTreeMap::new()).unwrap();
    let len = std::fs::metadata(&path).unwrap().len();
    let codes = 44 * (rows.div_ceil(8) * 10);
    let floor = codes + 8 * rows + 44 * 1024 * 8;
    assert!(
        len >= floor && len < floor + 16 * 1024,
        "{len} bytes for {rows} frames (floor {floor}; raw {})",
        bytes.len()
    );
    // Less than 10 % over the raw stream without the dictionaries (8 KB a column chunk, one
    // chunk per column in this single row group; 0.1 % of a full row group).
    assert!(((len - 44 * 1024 * 8) as f64) < 1.1 * bytes.len() as f64);
}

/// Frame indices with gaps of every size (1 to 2⁵³, within a `DELTA_BINARY_PACKED` block and
/// across blocks and row groups) and narrower words (8 bits, on their own −5..+5 V scale)
/// read back exactly.
#[test]
fn gaps_of_any_size_and_narrow_words_read_back_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.parquet");
    let mut w =
        FrameParquetWriter::with_group_rows(&path, 3, 8, 250.0, BTreeMap::new(), 200).unwrap();
    let mut index = 0u64;
    let mut expect = Vec::new();
    for r in 0..1001u64 {
        index += match r % 97 {
            0 if r > 0 => 1 << (r % 50),
            13 => 3,
            _ => 1,
        };
        if r == 1000 {
            index = 1 << 53;
        }
        let codes = [
            (r % 256) as u32,
            (r * 7 % 256) as u32,
            255 - (r % 256) as u32,
        ];
        w.push(index, &codes);
        expect.push((index, codes));
    }
    w.finish(BTreeMap::new()).unwrap();
    let t = read_record(&path).unwrap();
    assert_eq!(t.rows(), expect.len());
    for (row, (k, codes)) in expect.iter().enumerate() {
        assert_eq!(
            t.series()[1].values[row].to_bits(),
            (*k as f64).to_bits(),
            "row {row}"
        );
        assert_eq!(
            t.series()[0].values[row].to_bits(),
            (*k as f64 / 250.0).to_bits()
        );
        for (i, &c) in codes.iter().enumerate() {
            // 8-bit words over −5..+5 V: one code is 10/256 V.
            assert_eq!(
                t.series()[2 + i].values[row].to_bits(),
                (-5.0 + f64::from(c) * 10.0 / 256.0).to_bits()
            );
        }
    }
}

#[test]
fn bad_shapes_are_refused_and_an_unfinished_writer_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.parquet");
    for (words, bits, rate, what) in [
        (
            44,
            11,
            1000.0,
            "11-bit words cannot be stored as codes (1 to 10 bits)",
        ),
        (44, 0, 1000.0, "0-bit words"),
        (0, 10, 1000.0, "0 data words"),
        (44, 10, 0.0, "at 0 frames/s"),
        (44, 10, f64::NAN, "at NaN frames/s"),
    ] {
        let e = FrameParquetWriter::create(&path, words, bits, rate, BTreeMap::new())
            .unwrap_err()
            .to_string();
        assert!(e.contains(what), "{e}");
    }
    {
        let mut w = FrameParquetWriter::create(&path, 2, 10, 1000.0, BTreeMap::new()).unwrap();
        w.push(0, &[1, 2]);
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // A frame of another word count, or an index that does not increase, is an error (the
    // `frame` column's statistics are its first and last index), and the file is not made.
    for (second, codes, what) in [
        (
            1u64,
            &[1u32, 2, 3][..],
            "frame 1 with 3 data words after frame 0 of 2",
        ),
        (
            0,
            &[1, 2][..],
            "frame 0 with 2 data words after frame 0 of 2",
        ),
    ] {
        let mut w = FrameParquetWriter::create(&path, 2, 10, 1000.0, BTreeMap::new()).unwrap();
        w.push(0, &[1, 2]);
        w.push(second, codes);
        let e = w.finish(BTreeMap::new()).unwrap_err().to_string();
        assert!(e.contains(what), "{e}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
