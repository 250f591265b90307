//! The quick study reproduces the paper's qualitative findings (issue 6, "Check against").

use super::*;
use crate::scenario::Config;

#[test]
fn quick_bittanti_lovera_study_reproduces_the_key_results() {
    let setup = Config::preset("bittanti-lovera").unwrap().check().unwrap();
    let mut stages = Vec::new();
    let s = bittanti_lovera(&setup, &StudyOptions::quick(), &mut |st, f| {
        if f == 0.0 {
            stages.push(st)
        }
    })
    .unwrap();
    eprintln!("{}", serde_json::to_string_pretty(&s).unwrap());
    // Table 1: the tip sensor is far worse than the root sensor.
    assert!(
        s.table1.tip_error > 5.0 * s.table1.root_error,
        "tip {} vs root {}",
        s.table1.tip_error,
        s.table1.root_error
    );
    // K = 2 beats K = 1 on the flapping error (bending spillover removed).
    let flap = |key: &str| {
        s.transients
            .runs
            .iter()
            .find(|r| r.key == key)
            .unwrap()
            .rms_error_steady[0]
    };
    assert!(flap("inverse_k2") < flap("inverse_k1"));
    // ARX degrades with noise: FPE, and the error against the noise-free estimate y₀.
    let row = |c: &str| s.identification.rows.iter().find(|r| r.case == c).unwrap();
    assert!(row("C").fpe > row("B").fpe && row("B").fpe > row("A").fpe);
    let e0 = |c: &str| row(c).error_covariance_noise_free_estimate;
    assert!(
        e0("C") > 3.0 * e0("B") && e0("B") > 3.0 * e0("A"),
        "{e0:?}",
        e0 = [e0("A"), e0("B"), e0("C")]
    );
    // Box–Jenkins at 10 dB: much closer to y₀ than ARX, as close as noise-free ARX's order.
    assert!(
        e0("C_bj") < 0.1 * e0("C"),
        "BJ {} vs ARX {}",
        e0("C_bj"),
        e0("C")
    );
    assert_eq!(s.robustness.rows.len(), 4);
    // Each section's typed verdict agrees with the paper's finding checked above.
    assert!(s.table1.verdict.reproduced && s.table1.verdict.tip_to_root > 5.0);
    assert!(s.transients.verdict.reproduced);
    assert_eq!(
        s.transients.verdict.inverse_k2.to_bits(),
        flap("inverse_k2").to_bits()
    );
    assert!(s.placement.verdict.reproduced);
    assert!(
        s.identification.verdict.reproduced,
        "{:?}",
        s.identification.verdict
    );
    assert!(
        s.robustness.verdict.reproduced,
        "{:?}",
        s.robustness.verdict
    );
    assert!(stages.contains(&Stage::Identification));
    assert!(s.records.iter().any(|t| t.name == "transient_inverse_k2"));
}

#[test]
fn quick_prdl_study_recovers_the_flap_and_bending_coefficients_from_true_and_observed_states() {
    let setup = Config::preset("prdl").unwrap().check().unwrap();
    let s = prdl(&setup, &StudyOptions::quick(), &mut |_, _| {}).unwrap();
    eprintln!("{}", serde_json::to_string_pretty(&s).unwrap());
    assert_eq!(s.sensor_sets.len(), 2);
    assert!(s.sensor_sets[1].condition_number <= s.sensor_sets[0].condition_number * 1.0001);
    // Every coefficient, from the true states and from the kinematic observer's states, within
    // 1% of the strip-theory values (ν², and the damping and pitch terms; γ/8 for a rigid flap).
    for c in &s.coefficients {
        for got in [c.from_true_states, c.from_observer] {
            assert!((got - c.expected).abs() < 0.01 * c.expected.abs(), "{c:?}");
        }
    }
    let v = &s.verdict;
    assert!(v.sensors.reproduced && v.observer.reproduced && v.coefficients.reproduced);
    assert!(v.coefficients.worst_from_observer < 0.01, "{v:?}");
    // With noise, the better-conditioned recommended stations estimate the flap better.
    let (thesis, rec) = (&s.sensor_sets[0], &s.sensor_sets[1]);
    assert!(
        rec.observer_rms_error[0] < thesis.observer_rms_error[0],
        "{s:?}",
        s = s.sensor_sets
    );
}

#[test]
fn monte_carlo_reports_progress_and_is_reproducible_from_its_seed() {
    let setup = Config::preset("bittanti-lovera").unwrap().check().unwrap();
    let options = StudyOptions {
        monte_carlo: 3,
        ident_s: 4.0,
        ..StudyOptions::quick()
    };
    let run = || {
        let mut fractions = Vec::new();
        let s = bittanti_lovera(&setup, &options, &mut |st, f| {
            if st == Stage::MonteCarlo {
                fractions.push(f)
            }
        })
        .unwrap();
        (s.robustness.monte_carlo.unwrap(), fractions)
    };
    let (a, fa) = run();
    let (b, _) = run();
    assert_eq!(a, b);
    assert_eq!(a.runs, 3);
    assert!(a.error_covariance.p5 <= a.error_covariance.p50);
    assert!(a.error_covariance.p50 <= a.error_covariance.p95);
    assert!(fa.windows(2).all(|w| w[0] <= w[1]), "{fa:?}");
    assert_eq!(fa.first(), Some(&0.0));
    assert_eq!(fa.last(), Some(&1.0));
}

#[test]
fn more_monte_carlo_runs_than_the_limit_are_refused_before_any_work() {
    let ok = StudyOptions {
        monte_carlo: MAX_MONTE_CARLO,
        ..StudyOptions::quick()
    };
    assert_eq!(ok.check(), Ok(()));
    let too_many = StudyOptions {
        monte_carlo: MAX_MONTE_CARLO + 1,
        ..StudyOptions::quick()
    };
    let e = too_many.check().unwrap_err().to_string();
    assert_eq!(e, "monte_carlo = 10001 must be at most 10000 runs");
    let setup = crate::scenario::Config::preset("bittanti-lovera")
        .unwrap()
        .check()
        .unwrap();
    let mut stages = 0;
    let run = run(StudyKind::BittantiLovera, &setup, &too_many, &mut |_, _| {
        stages += 1
    });
    assert!(matches!(run, Err(StudyError::Options(_))));
    assert_eq!(stages, 0);
}
