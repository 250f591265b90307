use super::*;
use crate::blade::{BladeModes, Mode, ModeShape};
use crate::scenario::Config;
use approx::assert_relative_eq;
use num_complex::Complex64;

/// A rigid-flap blade (one mode, `η = (r − e)/R`) at speed `omega`.
fn rigid(radius: f64, e: f64, omega: f64) -> BladeModes {
    BladeModes {
        rotor_speed: omega,
        radius,
        root: e,
        modes: vec![Mode {
            shape: ModeShape::rigid_flap(e, radius),
            frequency: omega,
            nonrotating_frequency: 0.0,
            southwell: 1.0,
            generalised_mass: 1.0,
            damping_ratio: 0.0,
        }],
    }
}

#[test]
fn rigid_flap_acceleration_and_characteristic_parameter() {
    // docs/model.md §2: a = (x − e) β̈ + x Ω² β; Ω_1(x)² = Ω² x/(x − e).
    let (r, e, w) = (8.0, 0.3, 27.0);
    let s = SensorArray::new(&rigid(r, e, w), &[0.8, 7.2]).unwrap();
    let mut a = [0.0; 2];
    s.accelerations(&[0.05], &[-3.0], &mut a);
    for (i, &x) in [0.8, 7.2].iter().enumerate() {
        assert_relative_eq!(
            a[i],
            (x - e) * -3.0 + x * w * w * 0.05,
            max_relative = 1e-13
        );
        assert_relative_eq!(
            s.characteristic_parameter_squared(i, 0),
            w * w * x / (x - e),
            max_relative = 1e-13
        );
        // At s = jΩ the sensor sees only e Ω² β.
        let d = s.polynomial_matrix(Complex64::new(0.0, w), 0..1);
        assert_relative_eq!(d[(i, 0)].re, e * w * w, max_relative = 1e-12);
        assert_relative_eq!(d[(i, 0)].im, 0.0, epsilon = 1e-12);
    }
}

#[test]
fn acceleration_matches_finite_differences_of_the_deflection() {
    // a(x) = z̈ + x Ω² ∂z/∂r with z = R Σ η_j q_j: check the slope part by central differences of
    // the shape values, independent of the analytic derivative.
    let setup = Config::preset("prdl").unwrap().check().unwrap();
    let modes = setup.blade.modes_at(setup.rotor.speed()).unwrap();
    let s = SensorArray::new(&modes, &setup.sensors).unwrap();
    let (q, qdd) = ([0.02, -0.004], [1.5, 30.0]);
    let mut a = [0.0; 4];
    s.accelerations(&q, &qdd, &mut a);
    let r = modes.radius;
    let w = modes.rotor_speed;
    for (i, &x) in setup.sensors.iter().enumerate() {
        let h = 1e-5;
        let z = |rr: f64| {
            r * (0..2)
                .map(|j| modes.modes[j].shape.value(rr) * q[j])
                .sum::<f64>()
        };
        let zdd = r
            * (0..2)
                .map(|j| modes.modes[j].shape.value(x) * qdd[j])
                .sum::<f64>();
        let expected = zdd + x * w * w * (z(x + h) - z(x - h)) / (2.0 * h);
        assert_relative_eq!(a[i], expected, max_relative = 1e-7);
    }
}

#[test]
fn thesis_printed_sensitivity_matrix_is_reproduced_in_its_own_units() {
    // Thesis §5.1 prints M at Ω = 4.05 Hz for the PRDL shapes at ξ = 0.171, 0.409, 0.646, 0.854.
    // Its entries are Ω_Hz² [ξ dη/dξ, η] per mode (docs/model.md §3.1 notes the units are mixed).
    let printed = [
        [0.743, 0.273, -7.294, -4.330],
        [6.011, 2.526, -11.312, -18.057],
        [13.931, 7.056, 27.904, -12.763],
        [20.506, 11.810, 79.674, 2.259],
    ];
    let setup = Config::preset("prdl").unwrap().check().unwrap();
    let modes = setup.blade.modes_at(setup.rotor.speed()).unwrap();
    let w2 = 4.05f64 * 4.05;
    // Row 2 (ξ = 0.409) matches no single station: its mode-2 entries are 17–28% off at ξ = 0.409
    // and no ξ in [0.39, 0.42] fits its four entries within 5% — a misprint in the thesis. The
    // other three rows agree to the printed rounding.
    for (i, &x) in setup.sensors.iter().enumerate().filter(|(i, _)| *i != 1) {
        for j in 0..2 {
            let shape = &modes.modes[j].shape;
            let xi = shape.span_fraction(x);
            let [eta, deta, _] = shape.eval_span(xi);
            // The thesis rounds its stations to three decimals, which moves an entry by up to
            // about 0.02 near a zero of η; allow 0.5% plus 0.02.
            for (got, want) in [
                (w2 * xi * deta, printed[i][2 * j]),
                (w2 * eta, printed[i][2 * j + 1]),
            ] {
                assert!(
                    (got - want).abs() < 0.02 + 0.005 * want.abs(),
                    "row {i} mode {j}: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn nondimensional_rows_are_rbar_deta_drbar_and_eta() {
    let setup = Config::preset("prdl").unwrap().check().unwrap();
    let modes = setup.blade.modes_at(setup.rotor.speed()).unwrap();
    let s = SensorArray::new(&modes, &setup.sensors).unwrap();
    let m = s.sensitivity_matrix_nondimensional(2);
    let (r, e) = (modes.radius, modes.root);
    for (i, &x) in setup.sensors.iter().enumerate() {
        for j in 0..2 {
            let shape = &modes.modes[j].shape;
            let [eta, deta_dxi, _] = shape.eval_span((x - e) / (r - e));
            // dη/dr̄ = R dη/dr = R/(R − e) dη/dξ.
            assert_relative_eq!(
                m[(i, 2 * j)],
                x / r * r / (r - e) * deta_dxi,
                max_relative = 1e-12
            );
            assert_relative_eq!(m[(i, 2 * j + 1)], eta, max_relative = 1e-12);
        }
    }
    // The dimensional condition number differs (it depends on the unit of time), the
    // non-dimensional one is what the kinematic observer check uses.
    assert!(s.condition_number(2).is_finite());
    assert!((s.condition_number(2) - s.condition_number_dimensional(2)).abs() > 1.0);
    s.check_kinematic(2).unwrap();
}

#[test]
fn two_sensors_at_one_station_are_singular() {
    let (r, e, w) = (8.0, 0.3, 27.0);
    let s = SensorArray::new(&rigid(r, e, w), &[4.0, 4.0]).unwrap();
    assert!(s.condition_number(1).is_infinite());
    let err = s.check_kinematic(1).unwrap_err().to_string();
    assert_eq!(
        err,
        "the modal sensitivity matrix of the sensors at [0.500, 0.500] R is singular (condition number inf): two sensors at one station, or a sensor at a node of a mode?"
    );
}

#[test]
fn too_few_sensors_and_stations_off_the_blade_are_refused() {
    let s = SensorArray::new(&rigid(8.0, 0.3, 27.0), &[4.0]).unwrap();
    assert_eq!(
        s.check_kinematic(1).unwrap_err().to_string(),
        "the kinematic observer needs at least 2 sensors for 1 modes, but 1 were given"
    );
    assert_eq!(
        SensorArray::new(&rigid(8.0, 0.3, 27.0), &[0.2]).unwrap_err().to_string(),
        "sensor 1 at x = 0.2000 m (0.0250 R) is off the blade: stations must lie between the root at 0.3000 m and the tip at 8.0000 m"
    );
    assert_eq!(
        SensorArray::new(&rigid(8.0, 0.3, 27.0), &[]).unwrap_err(),
        SensorError::NoSensors
    );
}

/// A rigid flap about a hinge at `e` seen at `x`: `η = (x − e)/R`, `η' = 1/R`, so
/// `Ω_1(x)²/Ω² = x/(x − e)`, the dimensional matrix row is `[R x Ω² η', R η] = [x Ω², x − e]`
/// and the non-dimensional one `[x/R, (x − e)/R]` (docs/model.md §2, §3.1); two sensors separate
/// one mode by default.
#[test]
fn sensitivity_report_of_a_rigid_flap_is_analytic() {
    let (radius, e, omega) = (2.0, 0.2, 10.0);
    let modes = rigid(radius, e, omega);
    let x = [0.5, 1.8];
    let array = SensorArray::new(&modes, &x).unwrap();
    assert_eq!(array.default_kinematic_modes(), 1);
    let r = array.sensitivity_report(1);
    assert_eq!(r.modes, 1);
    for (i, &xi) in x.iter().enumerate() {
        assert_relative_eq!(
            r.characteristic_frequency_per_rev[i][0],
            (xi / (xi - e)).sqrt(),
            max_relative = 1e-12
        );
        assert_relative_eq!(
            r.matrix_dimensional[i][0],
            xi * omega * omega,
            max_relative = 1e-12
        );
        assert_relative_eq!(r.matrix_dimensional[i][1], xi - e, max_relative = 1e-12);
        assert_relative_eq!(r.matrix[i][0], xi / radius, max_relative = 1e-12);
        assert_relative_eq!(r.matrix[i][1], (xi - e) / radius, max_relative = 1e-12);
    }
    assert!(r.condition_number.is_finite() && r.condition_number_dimensional.is_finite());
}

/// Named stations win over the configured ones and are converted by hand-computed figures
/// (0.5 R of R = 2 m is 1 m; "1.5 m" is 1.5 m); none named gives the configuration's; neither
/// is a one-line error naming the option.
#[test]
fn stations_named_or_configured() {
    let named = stations_or_configured(
        &["0.5".into(), "1.5 m".into()],
        "--sensors",
        &[1.8],
        2.0,
        0.1,
    )
    .unwrap();
    assert_eq!(named, vec![1.0, 1.5]);
    let configured = stations_or_configured(&[], "--sensors", &[1.8], 2.0, 0.1).unwrap();
    assert_eq!(configured, vec![1.8]);
    let e = stations_or_configured(&[], "--sensors", &[], 2.0, 0.1).unwrap_err();
    assert_eq!(
        e.to_string(),
        "no sensor stations: give --sensors or [sensors] stations in the configuration"
    );
    let off = stations_or_configured(&["0.01".into()], "--sensors", &[], 2.0, 0.1).unwrap_err();
    assert!(off.to_string().starts_with("--sensors[1] = 0.01"), "{off}");
}

#[test]
fn the_report_modes_default_to_what_the_sensors_separate_and_stay_within_the_blade() {
    // One rigid mode; two sensors separate it.
    let s = SensorArray::new(&rigid(8.0, 0.3, 27.0), &[0.8, 7.2]).unwrap();
    assert_eq!(s.report_modes(None), Ok(1));
    assert_eq!(s.report_modes(Some(1)), Ok(1));
    for bad in [0, 2, usize::MAX] {
        let e = s.report_modes(Some(bad)).unwrap_err().to_string();
        assert_eq!(
            e,
            format!("modes = {bad} must be between 1 and the blade's 1 modes")
        );
    }
}
