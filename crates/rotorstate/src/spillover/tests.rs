use super::*;
use crate::estimate::{
    estimate_batch, AlphaSpec, InverseFilterSpec, KinematicObserverSpec, ObserverGains,
    PeriodicMotion,
};
use crate::testing::{bl_blade, harmonics};

fn fit(signal: &[f64], azimuth: &[f64], h: usize) -> Vec<Complex64> {
    crate::estimate::tests_support_fit(signal, azimuth, h)
}

#[test]
fn designed_inverse_filter_error_is_approximation_plus_spillover() {
    // Steady state of the digital filter on data with spillover (N = 3, K = 1): the error at
    // harmonic n is (F_d D_K − I) q_K,n + F_d D_S q_S,n, the second term from
    // `filter_spillover_matrix(.., digital = true)`.
    let blade = bl_blade(3);
    let x = 0.25 * blade.radius;
    let array = SensorArray::new(&blade, &[x]).unwrap();
    let fs = 27.0 / std::f64::consts::TAU * 128.0;
    let f = InverseFilterSpec::new(1, vec![x], AlphaSpec::Given(0.4 * 27.0), 4, fs)
        .design(&blade)
        .unwrap();
    let h = 4;
    let m = PeriodicMotion {
        rotor_speed: 27.0,
        azimuth0: 0.0,
        harmonics: harmonics(3, h),
    };
    let start = 128 * 40;
    let rec = m.sample(&array, fs, start + 128 * 4);
    let mut est = f.clone();
    let out = estimate_batch(&mut est, &rec.channel_slices(), &rec.azimuth);
    let got = fit(&out.position[0][start..], &rec.azimuth[start..], h);
    for n in 1..=h {
        let w = n as f64 * 27.0;
        let dk = array.polynomial_matrix(Complex64::new(0.0, w), 0..1);
        let fd = f.discrete_response(w)[(0, 0)];
        let approx = (fd * dk[(0, 0)] - 1.0) * m.harmonics[0][n];
        let t = filter_spillover_matrix(&f, &array, n, true);
        let spill = bias(&t, &[m.harmonics[1][n], m.harmonics[2][n]])[0];
        let predicted = approx + spill;
        let error = got[n] - m.harmonics[0][n];
        assert!(
            (error - predicted).norm() <= 1e-3 * predicted.norm(),
            "n {n}: {error} vs {predicted}"
        );
        // The analog spillover is close to the digital one at 128 samples per rev.
        let ta = filter_spillover_matrix(&f, &array, n, false);
        assert!((ta[(0, 0)] - t[(0, 0)]).norm() < 0.02 * ta[(0, 0)].norm());
    }
}

#[test]
fn kinematic_observer_bias_follows_the_observer_spillover_matrix() {
    let blade = bl_blade(3);
    let r = blade.radius;
    let stations = vec![0.3 * r, 0.9 * r];
    let array = SensorArray::new(&blade, &stations).unwrap();
    let fs = 2000.0;
    let obs =
        KinematicObserverSpec::new(1, stations, ObserverGains::PerRev(vec![(3.0, 4.0)]), 4, fs)
            .design(&blade)
            .unwrap();
    let h = 3;
    let m = PeriodicMotion {
        rotor_speed: 27.0,
        azimuth0: 0.0,
        harmonics: harmonics(3, h),
    };
    let start = 4000;
    let rec = m.sample(&array, fs, start + 3000);
    let mut est = obs.clone();
    let out = estimate_batch(&mut est, &rec.channel_slices(), &rec.azimuth);
    let got = fit(&out.position[0][start..], &rec.azimuth[start..], h);
    for n in 1..=h {
        let w = n as f64 * 27.0;
        let d = obs.discrete_response(0, w);
        let own = (d[0] - d[1] * w * w - 1.0) * m.harmonics[0][n];
        let t = observer_spillover_matrix(&obs, &array, n).unwrap();
        let predicted = own + bias(&t, &[m.harmonics[1][n], m.harmonics[2][n]])[0];
        let error = got[n] - m.harmonics[0][n];
        assert!(
            (error - predicted).norm() <= 1e-6 * predicted.norm().max(1e-6),
            "n {n}: {error} vs {predicted}"
        );
    }
}

#[test]
fn rigid_flap_spillover_at_one_per_rev_is_the_closed_form() {
    // K = 1 rigid flap: D_1(jΩ) = R Ω² e/R·… = e Ω² (docs/model.md §2), D_s(jΩ) = RΩ²(x η_s' − η_s),
    // so T_s(jΩ) = R (x η_s'(x) − η_s(x)) / e.
    let blade = bl_blade(3);
    let x = 6.0;
    let array = SensorArray::new(&blade, &[x]).unwrap();
    let t = inverse_spillover_matrix(&array, 1, 1).unwrap();
    for s in 1..3 {
        let sh = &blade.modes[s].shape;
        let expected = 8.0 * (x * sh.slope(x) - sh.value(x)) / 0.3;
        assert!((t[(0, s - 1)] - expected).norm() < 1e-10 * expected.abs());
    }
    let rep = spillover_report(&array, 1, SpilloverArrangement::Inverse, 2, None).unwrap();
    assert!(
        (rep.harmonics[0].gain[0] - (t[(0, 0)].norm() + t[(0, 1)].norm())).abs()
            < 1e-12 * rep.harmonics[0].gain[0]
    );
    let err = spillover_report(
        &array,
        1,
        SpilloverArrangement::Inverse,
        2,
        Some(&[vec![Complex64::new(1.0, 0.0)]]),
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "spillover amplitudes: need 2 spillover modes × 2 harmonics, got 1 modes × [1] harmonics"
    );
}

#[test]
fn an_arrangement_is_read_by_its_name() {
    for a in [
        SpilloverArrangement::Inverse,
        SpilloverArrangement::Kinematic,
    ] {
        assert_eq!(a.name().parse::<SpilloverArrangement>(), Ok(a));
    }
    let e = "telepathic"
        .parse::<SpilloverArrangement>()
        .unwrap_err()
        .to_string();
    assert_eq!(e, "expected inverse or kinematic");
}
