//! ElastoDyn blade files: a hand-written file in the NREL 5-MW layout (tests/data), round trip,
//! and the sum-to-1 rescaling OpenFAST requires.
// A decimal read from a file is the same double as the same literal here: exact on purpose.
#![allow(clippy::float_cmp)]

use rotorstate_io::elastodyn::*;

#[path = "../../rotorstate/src/testing/zip_eq.rs"]
mod zip_eq;
use zip_eq::zip_eq;

fn text() -> String {
    std::fs::read_to_string(format!(
        "{}/tests/data/elastodyn_blade.dat",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn reads_properties_and_mode_shapes() {
    let b = read_elastodyn_blade(&text()).unwrap();
    assert!(b.title.starts_with("Representative blade"));
    assert_eq!(b.stations.len(), 6);
    let s = b.stations[3];
    assert_eq!(
        (s.bl_fract, s.pitch_axis, s.structural_twist_deg),
        (0.25, 0.375, 11.48)
    );
    assert_eq!(
        (s.mass_density, s.flap_stiffness, s.edge_stiffness),
        (426.54, 5.017e9, 1.045e10)
    );
    assert_eq!(b.stations[5].bl_fract, 1.0);
    assert_eq!(b.flap1, [0.0622, 1.7254, -3.2452, 4.7131, -2.2555]);
    assert_eq!(b.flap2, [-0.5809, 1.2067, -15.5349, 29.7347, -13.8255]);
    assert_eq!(b.edge1, [0.3627, 2.5337, -3.5772, 2.3760, -0.6952]);
    assert_eq!(b.adjust_mass, 1.04536);
    assert_eq!(b.flap_damping, [0.477465, 0.477465]);
}

#[test]
fn coefficient_sets_round_trip_and_are_rescaled_to_sum_to_1() {
    let b = read_elastodyn_blade(&text()).unwrap();
    let mut out = Vec::new();
    let rescaled = write_elastodyn_blade(&mut out, &b).unwrap();
    // BldFl2Sh sums to 1.0001 in the file: rescaled by 1/1.0001; the other two sum to 1.
    assert_eq!(rescaled.len(), 1);
    assert_eq!(rescaled[0].name, "BldFl2Sh");
    assert!(close(rescaled[0].factor, 1.0 / 1.0001));
    let back = read_elastodyn_blade(std::str::from_utf8(&out).unwrap()).unwrap();
    assert_eq!(back.stations, b.stations);
    for (x, y) in zip_eq(&back.flap1, &b.flap1) {
        assert!(close(*x, *y));
    }
    for (x, y) in zip_eq(&back.flap2, &b.flap2) {
        assert!(close(*x, *y / 1.0001), "{x} vs {}", y / 1.0001);
    }
    assert!(close(back.flap2.iter().sum::<f64>(), 1.0));
    // Written again, nothing needs rescaling and the file is the same.
    let mut again = Vec::new();
    assert!(write_elastodyn_blade(&mut again, &back).unwrap().is_empty());
    assert_eq!(again, out);
}

#[test]
fn a_set_summing_to_zero_is_refused() {
    assert_eq!(
        unit_sum("BldEdgSh", &[1.0, -1.0, 0.0, 0.0, 0.0])
            .unwrap_err()
            .to_string(),
        "BldEdgSh: the coefficients sum to 0e0; a mode shape with no tip deflection cannot be scaled to a unit tip"
    );
    let (c, f) = unit_sum("BldFl1Sh", &[0.0, 2.0, 0.0, 0.0, 2.0]).unwrap();
    assert_eq!((c, f), ([0.0, 0.5, 0.0, 0.0, 0.5], 0.25));
}

#[test]
fn truncated_tables_and_bad_numbers_are_refused_with_line_numbers() {
    let t = text();
    let cut: String = t.lines().take(19).map(|l| format!("{l}\n")).collect();
    assert_eq!(
        read_elastodyn_blade(&cut).unwrap_err().to_string(),
        "line 20: the file ends after 3 of the NBlInpSt = 6 blade property rows"
    );
    let bad = t.replacen("4.2654000E+02", "4.2654000X+02", 1);
    assert_eq!(
        read_elastodyn_blade(&bad).unwrap_err().to_string(),
        "line 20: BMassDen = \"4.2654000X+02\" is not a number"
    );
    let no_edge: String = t
        .lines()
        .filter(|l| !l.contains("BldEdgSh(4)"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_eq!(
        read_elastodyn_blade(&no_edge).unwrap_err().to_string(),
        "ElastoDyn blade file: BldEdgSh(4) not found"
    );
}
