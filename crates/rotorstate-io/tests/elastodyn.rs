//! ElastoDyn blade files: a hand-written file in the NREL 5-MW layout (tests/data), round trip,
//! and the sum-to-1 rescaling OpenFAST requires.
// A decimal read from a file is the same double as the same literal here: exact on purpose.
#![allow(clippy::float_cmp)]
// Values from the real files are written digit for digit as the files have them.
#![allow(clippy::excessive_precision)]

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
        (0.25, Some(0.375), 11.48)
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
        "line 20, blade property row 4: BMassDen = 4.2654000X+02 is not a finite number"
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

// ---- Real files (tests/data/README.md, "Real ElastoDyn blade files", says where each comes from)

fn real(name: &str) -> ElastoDynBlade {
    let path = format!("{}/tests/data/elastodyn/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    read_elastodyn_blade(&text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// `∫ BMassDen · AdjBlMs dr` over a blade of `length` m, trapezoids over the stations.
fn blade_mass(b: &ElastoDynBlade, length: f64) -> f64 {
    b.stations
        .windows(2)
        .map(|w| 0.5 * (w[1].bl_fract - w[0].bl_fract) * (w[0].mass_density + w[1].mass_density))
        .sum::<f64>()
        * length
        * b.adjust_mass
}

#[test]
fn openfast_5_five_column_table_of_the_nrel_5mw_blade() {
    // r-test at OpenFAST v5.0.0: no PitchAxis column (refused before: "no PitchAxis column").
    let b = real("NRELOffshrBsline5MW_Blade_v5.dat");
    assert_eq!(
        b.title,
        "NREL 5.0 MW offshore baseline blade input properties."
    );
    assert_eq!(b.stations.len(), 49);
    let (s0, s48) = (b.stations[0], b.stations[48]);
    assert_eq!(
        (s0.bl_fract, s0.pitch_axis, s0.structural_twist_deg),
        (0.0, None, 13.308)
    );
    assert_eq!(
        (s0.mass_density, s0.flap_stiffness, s0.edge_stiffness),
        (678.9349999999999, 1.811e10, 1.81136e10)
    );
    assert_eq!(
        (s48.bl_fract, s48.structural_twist_deg, s48.mass_density),
        (1.0, 0.0, 10.319)
    );
    assert_eq!((s48.flap_stiffness, s48.edge_stiffness), (1.7e5, 5.01e6));
    assert_eq!(b.flap_damping, [0.477465, 0.477465]);
    assert_eq!(b.edge_damping, 0.477465);
    assert_eq!(b.adjust_mass, 1.04536);
    assert_eq!(b.flap1, [0.0622, 1.7254, -3.2452, 4.7131, -2.2555]);
    assert_eq!(b.edge1, [0.3627, 2.5337, -3.5772, 2.376, -0.6952]);
    // Jonkman et al. (2009), NREL/TP-500-38060, Table 2-1: blade length 61.5 m, overall
    // (integrated) mass 17,740 kg. Trapezoids over the 49 stations give 17,609 kg (ElastoDyn
    // integrates over its 17 analysis nodes instead): within 1 %.
    let m = blade_mass(&b, 61.5);
    assert!((m / 17_740.0 - 1.0).abs() < 0.01, "{m} kg");
}

#[test]
fn openfast_1_to_4_six_column_table_of_the_same_blade_agrees_row_by_row() {
    // The same blade in the PitchAxis layout, from OpenFAST's 2017 regression data (CRLF
    // line ends): the five shared columns equal the OpenFAST 5 file's, row by row.
    let old = real("NRELOffshrBsline5MW_Blade_v1.dat");
    let new = real("NRELOffshrBsline5MW_Blade_v5.dat");
    assert_eq!(old.stations.len(), new.stations.len());
    assert_eq!(old.stations[0].pitch_axis, Some(0.25));
    assert_eq!(old.stations[48].pitch_axis, Some(0.375));
    for (a, b) in old.stations.iter().zip(&new.stations) {
        for (x, y) in [
            (a.bl_fract, b.bl_fract),
            (a.structural_twist_deg, b.structural_twist_deg),
            (a.mass_density, b.mass_density),
            (a.flap_stiffness, b.flap_stiffness),
            (a.edge_stiffness, b.edge_stiffness),
        ] {
            // 6.7893500E+02 in one file is 6.789349999999999E+02 in the other.
            assert!((x - y).abs() <= 1e-15 * y.abs(), "{x} vs {y}");
        }
    }
    assert_eq!(
        (old.flap1, old.flap2, old.edge1),
        (new.flap1, new.flap2, new.edge1)
    );
}

#[test]
fn iea_15_240_rwt_blade_with_labels_without_parentheses() {
    // Its lines are labelled BldFlDmp1, FlStTunr1 (refused before: "BldFlDmp(1) not found").
    let b = real("IEA-15-240-RWT_ElastoDyn_blade.dat");
    assert_eq!(b.title, "IEA 15 MW Offshore Reference Turbine");
    assert_eq!(b.stations.len(), 50);
    assert_eq!(b.flap_damping, [0.48, 0.48]);
    assert_eq!(b.edge_damping, 0.48);
    assert_eq!(b.flap_tuners, [1.0, 1.0]);
    let (s0, s49) = (b.stations[0], b.stations[49]);
    assert_eq!(
        (s0.bl_fract, s0.pitch_axis, s0.structural_twist_deg),
        (0.0, Some(5.045454545454545e-01), 1.559455301971172e+01)
    );
    assert_eq!(
        (s0.mass_density, s0.flap_stiffness, s0.edge_stiffness),
        (
            3.189145281139312e+03,
            1.525338961805330e+11,
            1.524792338826398e+11
        )
    );
    assert_eq!(
        (s49.bl_fract, s49.structural_twist_deg, s49.mass_density),
        (1.0, -1.242387706272970e+00, 5.767382468564499e+00)
    );
    assert_eq!(
        (s49.flap_stiffness, s49.edge_stiffness),
        (1.862011072702549e+05, 1.663313892259768e+06)
    );
    assert_eq!(b.flap1[0], -0.01520658920198625);
    assert_eq!(b.edge1[4], -2.9767785370275366);
    // IEA-15-240-RWT Documentation/IEA-15-240-RWT_tabular.xlsx, Overview: blade mass
    // 67.893 t; the blade is TipRad - HubRad = 120.97 - 3.97 = 117 m long (the turbine's
    // ElastoDyn file). Trapezoids over the 50 stations give 68.52 t: within 1 %.
    let m = blade_mass(&b, 117.0);
    assert!((m / 67_892.565_468_774_976 - 1.0).abs() < 0.01, "{m} kg");
}

#[test]
fn a_four_station_file_with_crlf_and_trailing_blanks() {
    // OpenFAST's SWRT blade (2017 regression data).
    let b = real("SWRT_Blade.dat");
    assert_eq!(b.stations.len(), 4);
    assert_eq!((b.flap_damping, b.edge_damping), ([3.0, 3.0], 5.0));
    let s = b.stations[0];
    assert_eq!(
        (
            s.bl_fract,
            s.mass_density,
            s.flap_stiffness,
            s.edge_stiffness
        ),
        (0.0, 4.192, 4530.0, 1.99e5)
    );
    assert_eq!(
        (b.stations[3].bl_fract, b.stations[3].mass_density),
        (1.0, 3.848)
    );
    assert_eq!(b.edge1, [1.617, -0.065, -1.424, 1.201, -0.329]);
}

/// The OpenFAST 5 file with the columns of its table in another order (OpenFAST 5.0.0 finds
/// them by name).
fn reordered(text: &str, order: [usize; 5]) -> String {
    let mut out = String::new();
    let mut in_table = 0;
    for l in text.lines() {
        if l.contains("DISTRIBUTED BLADE PROPERTIES") {
            in_table = 1;
            out.push_str(l);
        } else if (1..=51).contains(&in_table) {
            let v: Vec<&str> = l.split_whitespace().collect();
            out.push_str(&order.map(|k| v[k]).join("  "));
            in_table += 1;
        } else {
            out.push_str(l);
        }
        out.push('\n');
    }
    out
}

#[test]
fn columns_are_found_by_name_in_any_order() {
    let path = format!(
        "{}/tests/data/elastodyn/NRELOffshrBsline5MW_Blade_v5.dat",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(path).unwrap();
    let moved = read_elastodyn_blade(&reordered(&text, [4, 2, 0, 3, 1])).unwrap();
    assert_eq!(
        moved.stations,
        real("NRELOffshrBsline5MW_Blade_v5.dat").stations
    );
}

#[test]
fn the_five_column_layout_round_trips_as_five_columns() {
    let b = real("NRELOffshrBsline5MW_Blade_v5.dat");
    let mut out = Vec::new();
    write_elastodyn_blade(&mut out, &b).unwrap();
    let text = String::from_utf8(out).unwrap();
    assert!(!text.contains("PitchAxis"));
    let back = read_elastodyn_blade(&text).unwrap();
    assert_eq!(back.stations, b.stations);
}

// ---- What ElastoDyn's ValidateBladeData refuses -------------------------------------------

/// The hand-written file (tests/data/elastodyn_blade.dat) with one row's text replaced.
fn with_row(row: usize, text: &str) -> Result<ElastoDynBlade, ElastoDynError> {
    let t = self::text();
    let lines: Vec<&str> = t.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.contains("DISTRIBUTED BLADE PROPERTIES"))
        .unwrap()
        + 3
        + row;
    let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    out[at] = text.to_string();
    read_elastodyn_blade(&out.join("\n"))
}

#[test]
fn negative_stiffness_or_mass_non_monotonic_span_and_nan_are_refused_naming_row_column_and_value() {
    let e = |row: usize, t: &str| with_row(row, t).unwrap_err().to_string();
    // Row 4 is line 20 of the file: 0.25 0.375 11.48 426.54 5.017e9 1.045e10.
    assert_eq!(
        e(
            3,
            "2.5E-01 3.75E-01 1.148E+01 4.2654E+02 -5.017E+09 1.045E+10"
        ),
        "line 20, blade property row 4: FlpStff = -5.017E+09 must be greater than 0"
    );
    assert_eq!(
        e(3, "2.5E-01 3.75E-01 1.148E+01 4.2654E+02 5.017E+09 0"),
        "line 20, blade property row 4: EdgStff = 0 must be greater than 0"
    );
    assert_eq!(
        e(
            3,
            "2.5E-01 3.75E-01 1.148E+01 -4.2654E+02 5.017E+09 1.045E+10"
        ),
        "line 20, blade property row 4: BMassDen = -4.2654E+02 must be greater than 0"
    );
    assert_eq!(
        e(3, "2.5E-01 3.75E-01 1.148E+01 NaN 5.017E+09 1.045E+10"),
        "line 20, blade property row 4: BMassDen = NaN is not a finite number"
    );
    assert_eq!(
        e(3, "2.5E-01 3.75E-01 inf 4.2654E+02 5.017E+09 1.045E+10"),
        "line 20, blade property row 4: StrcTwst = inf is not a finite number"
    );
    assert_eq!(
        e(3, "1.0E-02 3.75E-01 1.148E+01 4.2654E+02 5.017E+09 1.045E+10"),
        "line 20, blade property row 4: BlFract = 1.0E-02 must be greater than BlFract = 0.01951 of row 3: the span fraction increases from root to tip"
    );
    assert_eq!(
        e(0, "1.0E-02 3.75E-01 1.148E+01 4.2654E+02 5.017E+09 1.045E+10"),
        "line 17, blade property row 1: BlFract = 1.0E-02 must be 0 in the first row (the blade root)"
    );
    assert_eq!(
        e(3, "2.5E-01 3.75E-01 -190 4.2654E+02 5.017E+09 1.045E+10"),
        "line 20, blade property row 4: StrcTwst = -190 must be in (-180, 180] deg"
    );
}

#[test]
fn negative_damping_and_non_positive_factors_are_refused_naming_the_line() {
    let t = text();
    let bad = t.replacen("0.477465   BldFlDmp(2)", "-0.477465  BldFlDmp(2)", 1);
    assert_eq!(
        read_elastodyn_blade(&bad).unwrap_err().to_string(),
        "line 6: BldFlDmp(2) = -0.477465 must not be negative"
    );
    let bad = t.replacen("1.04536   AdjBlMs", "0   AdjBlMs", 1);
    assert_eq!(
        read_elastodyn_blade(&bad).unwrap_err().to_string(),
        "line 11: AdjBlMs = 0 must be greater than 0"
    );
}

#[test]
fn a_blade_file_is_read_as_its_text_and_errors_name_it() {
    let path = format!(
        "{}/tests/data/elastodyn_blade.dat",
        env!("CARGO_MANIFEST_DIR")
    );
    let from_file = read_elastodyn_blade_file(std::path::Path::new(&path)).unwrap();
    assert_eq!(from_file, read_elastodyn_blade(&text()).unwrap());
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.dat");
    std::fs::write(&bad, "not an ElastoDyn file\n").unwrap();
    let e = read_elastodyn_blade_file(&bad).unwrap_err();
    let ElastoDynFileError::Content { path, error } = &e else {
        panic!("{e}")
    };
    assert_eq!(
        (path.as_str(), error),
        (
            bad.display().to_string().as_str(),
            &read_elastodyn_blade("not an ElastoDyn file\n").unwrap_err()
        )
    );
    let e = read_elastodyn_blade_file(dir.path()).unwrap_err();
    assert!(matches!(e, ElastoDynFileError::Read(_)), "{e}");
}
