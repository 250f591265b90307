use super::*;
use approx::assert_relative_eq;

fn err(text: &str) -> String {
    match Config::from_toml(text).and_then(|c| c.check()) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

const BASE: &str = r#"
[rotor]
blades = 4
radius = 8.0
hinge_offset = 0.3
chord = 0.5
speed = 27.0
[blade]
root = "hinged"
mass_per_length = 12.0
flap_stiffness = 1e5
"#;

#[test]
fn presets_parse_and_check() {
    for (name, _, _) in PRESETS {
        let setup = Config::preset(name).unwrap().check().unwrap();
        assert!(setup.rotor.radius() > 0.0, "{name}");
    }
    let prdl = Config::preset("prdl").unwrap().check().unwrap();
    assert_relative_eq!(prdl.rotor.radius(), 0.6096, max_relative = 1e-12);
    assert_relative_eq!(
        prdl.rotor.hinge_offset(),
        5.7 * 0.0254,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        prdl.rotor.speed(),
        2.0 * std::f64::consts::PI * 4.05,
        max_relative = 1e-12
    );
    assert_eq!(prdl.sensors.len(), 4);
}

#[test]
fn overrides_replace_values_with_units() {
    let c = Config::preset_with_overrides("prdl", &["rotor.speed=\"8 Hz\"".into()]).unwrap();
    let s = c.check().unwrap();
    assert_relative_eq!(
        s.rotor.speed(),
        2.0 * std::f64::consts::PI * 8.0,
        max_relative = 1e-12
    );
    // Without quotes the value is taken as a string.
    let s = Config::preset_with_overrides("prdl", &["rotor.speed=480 rpm".into()])
        .unwrap()
        .check()
        .unwrap();
    assert_relative_eq!(
        s.rotor.speed(),
        480.0 * std::f64::consts::PI / 30.0,
        max_relative = 1e-12
    );
    let s =
        Config::preset_with_overrides("bittanti-lovera", &["sensors.stations=[0.2, 0.5]".into()])
            .unwrap()
            .check()
            .unwrap();
    assert_eq!(s.sensors, vec![1.6, 4.0]);
}

#[test]
fn hinge_offset_must_be_inside_the_radius() {
    assert_eq!(
        err(&BASE.replace("hinge_offset = 0.3", "hinge_offset = 9.0")),
        "rotor.hinge_offset = 9 m must be smaller than rotor.radius = 8 m"
    );
}

#[test]
fn stiffness_must_be_positive() {
    assert_eq!(
        err(&BASE.replace("flap_stiffness = 1e5", "flap_stiffness = -3.0")),
        "blade.flap_stiffness = -3 N·m² must be > 0"
    );
    assert_eq!(
        err(&BASE.replace("flap_stiffness = 1e5", "flap_stiffness = 0")),
        "blade.flap_stiffness = 0 N·m² must be > 0"
    );
}

#[test]
fn table_stations_must_increase() {
    let text = BASE.replace(
        "mass_per_length = 12.0",
        "mass_per_length = { span_fraction = [0.0, 0.5, 0.4, 1.0], values = [12, 11, 10, 9] }",
    );
    assert_eq!(
        err(&text),
        "blade.mass_per_length.span_fraction[3] = 0.4 must be greater than the station before it (0.5): stations must be increasing"
    );
}

#[test]
fn a_sensor_off_the_blade_is_refused() {
    let text = format!("{BASE}\n[sensors]\nstations = [0.5, 1.2]\n");
    assert_eq!(
        err(&text),
        "sensors.stations[2] = 1.2 is off the blade: a station must lie between the root at 0.0375 R (0.3000 m) and the tip at 1.0 R (8.0000 m)"
    );
    let text = format!("{BASE}\n[sensors]\nstations = [0.02]\n");
    assert!(err(&text).starts_with("sensors.stations[1] = 0.02 is off the blade"));
}

#[test]
fn unknown_keys_are_refused_with_their_path_and_place() {
    // BASE starts with a blank line: `sped` is on line 8 of the text.
    let e = err(&BASE.replace("speed = 27.0", "speed = 27.0\nsped = 3"));
    assert!(
        e.starts_with("line 8, column 1: rotor: unknown field `sped`, expected one of"),
        "{e}"
    );
    assert!(!e.contains('\n'), "{e}");
    // An override has no place in the file: the override is named.
    let e = Config::preset_with_overrides("prdl", &["blade.stifness=3".into()])
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("--set blade.stifness=3: unknown field `stifness`"),
        "{e}"
    );
}

#[test]
fn a_unit_that_does_not_fit_the_field_is_refused() {
    let e = err(&BASE.replace("radius = 8.0", "radius = \"3 Hz\""));
    assert_eq!(
        e,
        "line 4, column 10: rotor.radius: \"3 Hz\" is not a length: expected a number in m or a string such as \"0.6 m\", \"2 ft\", \"5.7 in\""
    );
}

#[test]
fn toml_syntax_errors_are_one_line_with_their_place() {
    // Before: toml's five-line message with an ASCII-art pointer at the text.
    let e = err(&BASE.replace("[blade]", "[blade"));
    assert_eq!(
        e,
        "line 8, column 7: unclosed table, expected `]` in `[blade`"
    );
    let e = err(&BASE.replace("chord = 0.5", "chord = 0.5\nblades = 3"));
    assert_eq!(e, "line 7, column 1: duplicate key in `blades = 3`");
    let e = err(&BASE.replace("speed = 27.0", "speed = "));
    assert!(e.starts_with("line 7, column 9: "), "{e}");
    assert!(!e.contains('\n'), "{e}");
    // A wrong type: the key and what was expected.
    let e = err(&BASE.replace("blades = 4", "blades = \"four\""));
    assert!(
        e.starts_with("line 3, column 10: rotor.blades: invalid type: string \"four\""),
        "{e}"
    );
}

#[test]
fn unknown_preset_names_the_ones_that_exist() {
    assert_eq!(
        Config::preset("nope").unwrap_err().to_string(),
        "no preset named \"nope\": the presets are bittanti-lovera, prdl"
    );
}

#[test]
fn a_pitch_error_names_its_entry() {
    let text = format!(
        "{BASE}[[pitch]]\nkind = \"step\"\namplitude = 0.01\n[[pitch]]\nkind = \"step\"\namplitude = \"x\"\n"
    );
    assert_eq!(
        Config::from_toml(&text).unwrap_err().to_string(),
        "pitch[2].amplitude: \"x\" is not an angle: expected a number in rad or a string such as \"0.14 rad\", \"8 deg\""
    );
    let text = format!("{BASE}[[pitch]]\nkind = \"warp\"\n");
    assert_eq!(
        err(&text),
        "pitch[1].kind = \"warp\" must be \"harmonic\", \"multisine\", \"step\", \"chirp\", \"prbs\" or \"file\""
    );
}

#[test]
fn integrator_and_start_are_read_as_their_choices() {
    let setup = Config::from_toml(&format!(
        "{BASE}[simulation]\nintegrator = \"heun\"\n[initial]\nfrom = \"rest\"\n"
    ))
    .unwrap()
    .check()
    .unwrap();
    assert_eq!(setup.simulation.integrator, crate::sim::Integrator::Heun);
    assert!(!setup.simulation.initial.periodic);
    // The defaults: RK4 from the periodic response (docs/model.md §5).
    let setup = Config::from_toml(BASE).unwrap().check().unwrap();
    assert_eq!(setup.simulation.integrator, crate::sim::Integrator::Rk4);
    assert!(setup.simulation.initial.periodic);
    assert_eq!(
        err(&format!("{BASE}[simulation]\nintegrator = \"rk5\"\n")),
        "line 13, column 14: simulation.integrator: unknown variant `rk5`, expected `rk4` or `heun`"
    );
    assert_eq!(
        err(&format!("{BASE}[initial]\nfrom = \"sleep\"\n")),
        "line 13, column 8: initial.from: unknown variant `sleep`, expected `periodic` or `rest`"
    );
    let e = Config::from_toml_with_overrides(BASE, &["simulation.integrator=euler".into()])
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "--set simulation.integrator=euler: unknown variant `euler`, expected `rk4` or `heun`"
    );
}

/// The channel map of a rig file passes over exactly the configuration's sections: serde's
/// "expected one of" list for an unknown section is the list of `Config`'s fields.
#[test]
fn the_channel_maps_rig_sections_are_the_configurations_sections() {
    let e = toml::from_str::<Config>("[zzz]\n").unwrap_err().to_string();
    let listed = e.split("expected one of").nth(1).expect(&e);
    let mut fields: Vec<&str> = listed.split('`').skip(1).step_by(2).collect();
    fields.sort_unstable();
    let mut expected: Vec<&str> = crate::daq::RIG_SECTIONS
        .iter()
        .copied()
        .chain(["channel"])
        .collect();
    expected.sort_unstable();
    assert_eq!(fields, expected);
}

#[test]
fn stations_are_those_given_else_the_configured_ones() {
    let text = format!("{BASE}\n[sensors]\nspan_fractions = [0.5]\n");
    let setup = Config::from_toml(&text).unwrap().check().unwrap();
    // R = 8 m, e = 0.3 m: the span fraction 0.5 is e + 0.5 (R − e); the radius fraction 0.25 is
    // 2 m, as is "2 m".
    let configured = setup.stations_or_configured(&[], "--at").unwrap();
    assert_relative_eq!(configured[0], 0.3 + 0.5 * (8.0 - 0.3), epsilon = 1e-12);
    assert_eq!(configured.len(), 1);
    let given = ["0.25".to_string(), "2 m".to_string()];
    assert_eq!(
        setup.stations_or_configured(&given, "--at").unwrap(),
        [2.0, 2.0]
    );
    let off = ["1.5".to_string()];
    let e = setup.stations_or_configured(&off, "--sensors").unwrap_err();
    assert!(e.to_string().contains("--sensors"), "{e}");
}

#[test]
fn the_estimation_rotor_is_the_configured_one() {
    // Stations as radius fractions: 2 m and 6 m of R = 8 m.
    let text = format!("{BASE}\n[sensors]\nstations = [0.25, 0.75]\n");
    let setup = Config::from_toml(&text).unwrap().check().unwrap();
    let modes = setup.blade.modes_at(27.0).unwrap();
    let rotor = setup.estimation_rotor(&modes);
    assert_eq!((rotor.blades, rotor.radius), (4, 8.0));
    assert_eq!(rotor.stations, [2.0, 6.0]);
    assert!(std::ptr::eq(rotor.modes, &modes));
}
