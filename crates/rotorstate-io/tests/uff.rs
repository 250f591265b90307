//! UFF 58 against files written by pyuff 2.5.8 (peers/make_uff_refs.py; the values are dyadic
//! rationals built by the same formulas here, so they compare exactly).
// A decimal read from a file is the same double as the same literal here: exact on purpose.
#![allow(clippy::float_cmp)]

use num_complex::Complex64;
use rotorstate_io::uff::*;

#[path = "../../rotorstate/src/testing/zip_eq.rs"]
mod zip_eq;
use zip_eq::zip_eq;

fn data(name: &str) -> Vec<u8> {
    std::fs::read(format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn real_data(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| ((i * 37) % 101) as f64 / 64.0 - 50.0 / 64.0)
        .collect()
}

fn complex_data(n: usize) -> Vec<Complex64> {
    (0..n)
        .map(|i| {
            Complex64::new(
                (((i * 13) % 29) as f64 - 14.0) / 32.0,
                (((i * 7) % 31) as f64 - 15.0) / 16.0,
            )
        })
        .collect()
}

fn check_reference(sets: &[Uff58]) {
    assert_eq!(sets.len(), 2);
    let t = &sets[0];
    assert_eq!(
        t.id[0],
        "rotorstate reference: blade accelerometer 3, time response"
    );
    assert_eq!(t.id[3], "run 7");
    assert_eq!((t.func_type, t.func_id, t.load_case), (1, 1, 0));
    assert_eq!(t.response_entity, "blade1");
    assert_eq!((t.response_node, t.response_dir), (3, 3));
    assert_eq!(t.ordinate_type, 4);
    assert_eq!(
        t.abscissa,
        Abscissa::Even {
            min: 0.0,
            increment: 0.5
        }
    );
    assert_eq!(t.axes[0].spec_data_type, 17);
    assert_eq!(t.axes[0].label, "Time");
    assert_eq!(t.axes[1].units, "m/s^2");
    assert_eq!(t.data, Ordinate::Real(real_data(37)));
    assert_eq!(t.x()[36], 18.0);
    let f = &sets[1];
    assert_eq!((f.func_type, f.ordinate_type), (4, 6));
    assert_eq!(
        (
            f.reference_entity.as_str(),
            f.reference_node,
            f.reference_dir
        ),
        ("hammer", 2, -3)
    );
    assert_eq!(f.axes[2].label, "Force");
    assert_eq!(f.data, Ordinate::Complex(complex_data(25)));
}

#[test]
fn pyuff_ascii_file_reads_back_equal() {
    check_reference(&read_uff58(&data("ref_58_ascii.uff")).unwrap());
}

#[test]
fn pyuff_binary_file_reads_back_equal() {
    check_reference(&read_uff58(&data("ref_58b_binary.uff")).unwrap());
}

fn replace_once(hay: &[u8], from: &[u8], to: &[u8]) -> Vec<u8> {
    let at = hay
        .windows(from.len())
        .position(|w| w == from)
        .expect("pattern present");
    let mut v = hay[..at].to_vec();
    v.extend_from_slice(to);
    v.extend_from_slice(&hay[at + from.len()..]);
    v
}

#[test]
fn our_files_are_pyuffs_byte_for_byte() {
    for (name, binary) in [("ref_58_ascii.uff", false), ("ref_58b_binary.uff", true)] {
        let bytes = data(name);
        let sets = read_uff58(&bytes).unwrap();
        let mut out = Vec::new();
        write_uff58(&mut out, &sets, binary).unwrap();
        let expected = if binary {
            // pyuff counts 8 bytes per complex point in the 58b header; we write the true 400.
            replace_once(&bytes, b"         200     0", b"         400     0")
        } else {
            bytes.clone()
        };
        assert!(out == expected, "{name} differs from what we write");
    }
}

#[test]
fn arbitrary_values_round_trip() {
    let mut s = read_uff58(&data("ref_58_ascii.uff")).unwrap();
    // Uneven abscissa and values that are not short in decimal.
    s[0].abscissa = Abscissa::Uneven((0..37).map(|i| (i as f64).sqrt()).collect());
    s[0].data = Ordinate::Real((0..37).map(|i| (i as f64 * 0.7).sin() / 3.0).collect());
    s[1].data = Ordinate::Complex(
        (0..25)
            .map(|i| Complex64::new((i as f64).cos() * 1e-7, (i as f64).exp()))
            .collect(),
    );
    // Binary: exact.
    let mut b = Vec::new();
    write_uff58(&mut b, &s, true).unwrap();
    let back = read_uff58(&b).unwrap();
    assert_eq!(back[1].data, s[1].data);
    assert_eq!(back[0].data, s[0].data);
    // ASCII: the abscissa of an uneven set is written E13.5 (6 digits), ordinates E20.12.
    let mut a = Vec::new();
    write_uff58(&mut a, &s, false).unwrap();
    let back = read_uff58(&a).unwrap();
    let (Ordinate::Real(r0), Ordinate::Real(r1)) = (&back[0].data, &s[0].data) else {
        panic!()
    };
    for (x, y) in zip_eq(r0, r1) {
        assert!((x - y).abs() <= 1e-11 * y.abs().max(1e-300), "{x} vs {y}");
    }
    for (x, y) in zip_eq(back[0].x().iter(), s[0].x().iter()) {
        assert!((x - y).abs() <= 5e-6 * y.abs(), "{x} vs {y}");
    }
    let (Ordinate::Complex(c0), Ordinate::Complex(c1)) = (&back[1].data, &s[1].data) else {
        panic!()
    };
    for (x, y) in zip_eq(c0, c1) {
        assert!((x - y).norm() <= 1e-11 * y.norm(), "{x} vs {y}");
    }
}

#[test]
fn a_dataset_of_another_type_is_refused() {
    let e = read_uff58(&data("ref_15_nodes.uff")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 2: universal dataset 15 is not dataset 58 (function at nodal DOF)"
    );
}

#[test]
fn truncated_files_and_bad_numbers_are_refused_with_line_numbers() {
    let ascii = data("ref_58_ascii.uff");
    let text = String::from_utf8(ascii.clone()).unwrap();
    let cut: String = text.lines().take(16).map(|l| format!("{l}\n")).collect();
    assert_eq!(
        read_uff58(cut.as_bytes()).unwrap_err().to_string(),
        "line 17: the file ends inside dataset 58: expected 25 more values of record 12"
    );
    let bad = text.replacen("  -2.03125000000e-01", "  -2.03125000000x-01", 1);
    assert_eq!(
        read_uff58(bad.as_bytes()).unwrap_err().to_string(),
        "line 14: record 12 value 2 = \"-2.03125000000x-01\" is not a number"
    );
    let bin = data("ref_58b_binary.uff");
    // Header and text records take 915 bytes: 285 of the 296 data bytes remain.
    let e = read_uff58(&bin[..1200]).unwrap_err().to_string();
    assert_eq!(
        e,
        "line 14: the file ends inside dataset 58: expected 296 bytes of binary data, found 285"
    );
}
