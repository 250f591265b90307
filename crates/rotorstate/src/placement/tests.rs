use super::*;
use crate::sensor::SensorArray;
use crate::spillover::spillover_report;
use crate::testing::bl_blade;

fn spill(h: usize) -> Objective {
    Objective::Spillover {
        harmonics: h,
        weights: Vec::new(),
        amplitudes: None,
    }
}

/// The spillover objective computed independently through `spillover_report` (complex
/// pseudo-inverse of the dimensional D_K on a `SensorArray`): `Σ_n Σ_j gain²`.
fn reference_j(
    blade: &BladeModes,
    xs: &[f64],
    k: usize,
    arr: SpilloverArrangement,
    h: usize,
) -> f64 {
    let stations: Vec<f64> = xs.iter().map(|x| x * blade.radius).collect();
    let array = SensorArray::new(blade, &stations).unwrap();
    spillover_report(&array, k, arr, h, None).unwrap().objective
}

#[test]
fn one_sensor_profile_matches_the_spillover_report_and_the_best_is_its_minimum() {
    let blade = bl_blade(4);
    let mut spec = PlacementSpec::new(1, 1, SpilloverArrangement::Inverse, spill(4));
    spec.grid = 30;
    spec.top = 3;
    let rep = place(&blade, &spec).unwrap();
    let profile = rep.profile.as_ref().unwrap();
    assert_eq!(profile.len(), 30);
    for &(x, j) in profile {
        let r = reference_j(&blade, &[x], 1, SpilloverArrangement::Inverse, 4);
        assert!((j - r).abs() <= 1e-9 * r, "x = {x}: {j} vs {r}");
    }
    let min = profile
        .iter()
        .cloned()
        .fold((0.0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
    assert!((rep.best_candidate.stations[0] - min.0).abs() < 1e-15);
    assert!(rep.best.objective <= rep.best_candidate.objective);
    assert_eq!(rep.runners_up.len(), 3);
    assert!(rep
        .runners_up
        .windows(2)
        .all(|w| w[0].objective <= w[1].objective));
    // docs/model.md §2: at 1/rev the rigid flap is seen only through e Ω² β, so outboard sensors
    // suffer most from spillover: the best single sensor is inboard.
    assert!(rep.best.stations[0] < 0.5, "{:?}", rep.best);
    assert!(rep.evaluations >= 30 + 30);
}

#[test]
fn exhaustive_search_equals_brute_force_with_fixed_sensor_and_spacing() {
    let blade = bl_blade(4);
    let cands: Vec<f64> = (0..12).map(|i| 0.15 + 0.07 * i as f64).collect();
    let mut spec = PlacementSpec::new(3, 2, SpilloverArrangement::Inverse, spill(3));
    spec.candidates = Some(cands.clone());
    spec.fixed = vec![0.95];
    spec.min_spacing = 0.1;
    spec.refine = false;
    spec.top = 4;
    let rep = place(&blade, &spec).unwrap();
    let mut brute: Vec<(f64, Vec<f64>)> = Vec::new();
    for a in 0..cands.len() {
        for b in a + 1..cands.len() {
            let xs = [cands[a], cands[b], 0.95];
            if cands[b] - cands[a] < 0.1 - 1e-12 || 0.95 - cands[b] < 0.1 - 1e-12 {
                continue;
            }
            brute.push((
                reference_j(&blade, &xs, 2, SpilloverArrangement::Inverse, 3),
                xs.to_vec(),
            ));
        }
    }
    brute.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert_eq!(rep.best.stations, brute[0].1);
    assert!((rep.best.objective - brute[0].0).abs() <= 1e-9 * brute[0].0);
    // top = 4 runners-up: the next four of the brute-force ranking.
    assert!(brute.len() > 5);
    for (p, b) in crate::testing::zip_eq(&rep.runners_up, &brute[1..5]) {
        assert_eq!(p.stations, b.1);
    }
    assert_eq!(rep.evaluations, brute.len() as u64);
}

#[test]
fn refinement_improves_within_bounds_and_spacing() {
    let blade = bl_blade(3);
    let mut spec = PlacementSpec::new(2, 1, SpilloverArrangement::Kinematic, spill(4));
    spec.grid = 15;
    spec.bounds = (0.1, 0.95);
    spec.min_spacing = 0.05;
    let rep = place(&blade, &spec).unwrap();
    assert!(rep.best.objective <= rep.best_candidate.objective);
    let s = &rep.best.stations;
    assert!(
        s[0] >= 0.1 && s[1] <= 0.95 && s[1] - s[0] >= 0.05 - 1e-9,
        "{s:?}"
    );
    let r = reference_j(&blade, s, 1, SpilloverArrangement::Kinematic, 4);
    assert!((rep.best.objective - r).abs() <= 1e-8 * r);
}

#[test]
fn condition_and_effective_independence_objectives() {
    let blade = bl_blade(2);
    let mut spec = PlacementSpec::new(2, 1, SpilloverArrangement::Kinematic, Objective::Condition);
    spec.grid = 10;
    spec.refine = false;
    let rep = place(&blade, &spec).unwrap();
    let stations: Vec<f64> = rep.best.stations.iter().map(|x| x * blade.radius).collect();
    let array = SensorArray::new(&blade, &stations).unwrap();
    assert!((rep.best.objective - array.condition_number(1)).abs() <= 1e-10 * rep.best.objective);
    // EfI with the inverse arrangement, 2 modes: −ln det(ΦᵀΦ), Φ = [η_j(x_i)].
    let mut spec = PlacementSpec::new(
        2,
        2,
        SpilloverArrangement::Inverse,
        Objective::EffectiveIndependence,
    );
    spec.grid = 10;
    spec.refine = false;
    let rep = place(&blade, &spec).unwrap();
    let xs: Vec<f64> = rep.best.stations.iter().map(|x| x * blade.radius).collect();
    let phi = nalgebra::DMatrix::from_fn(2, 2, |i, j| blade.modes[j].shape.value(xs[i]));
    assert!((rep.best.objective + phi.determinant().powi(2).ln()).abs() < 1e-10);
    // The condition number with the inverse arrangement is that of the mode shapes the filter
    // inverts, Φ = [η_j(x_i)] (K sensors), not of the kinematic M: the ratio of Φ's singular
    // values from nalgebra's SVD at the stations found.
    let mut spec = PlacementSpec::new(2, 2, SpilloverArrangement::Inverse, Objective::Condition);
    spec.grid = 10;
    spec.refine = false;
    let rep = place(&blade, &spec).unwrap();
    let xs: Vec<f64> = rep.best.stations.iter().map(|x| x * blade.radius).collect();
    let phi = nalgebra::DMatrix::from_fn(2, 2, |i, j| blade.modes[j].shape.value(xs[i]));
    let sv = phi.singular_values();
    let cond = sv.max() / sv.min();
    assert!(
        (rep.best.objective - cond).abs() <= 1e-9 * cond,
        "{} vs {cond}",
        rep.best.objective
    );
    let err = place(
        &blade,
        &PlacementSpec::new(1, 1, SpilloverArrangement::Kinematic, Objective::Condition),
    )
    .unwrap_err();
    assert_eq!(err.to_string(), "the condition-number objective with 1 modes needs at least 2 sensors, but 1 were asked for");
}

#[test]
fn the_evaluation_count_is_known_before_the_search_and_exact() {
    let blade = bl_blade(4);
    // Spacing 0, no refinement: C(10, 3) = 120 combinations, exactly what the search evaluates.
    let mut spec = PlacementSpec::new(3, 1, SpilloverArrangement::Inverse, spill(2));
    spec.grid = 10;
    spec.min_spacing = 0.0;
    spec.refine = false;
    assert_eq!(evaluations_needed(&blade, &spec).unwrap(), 120);
    assert_eq!(place(&blade, &spec).unwrap().evaluations, 120);
    // With spacing, a fixed sensor and refinement, the count still matches the search.
    spec.grid = 25;
    spec.min_spacing = 0.07;
    spec.fixed = vec![0.5];
    spec.sensors = 4;
    spec.refine = true;
    let needed = evaluations_needed(&blade, &spec).unwrap();
    let done = place(&blade, &spec).unwrap().evaluations;
    // Refinement skips a sensor with no room to move, so it may do fewer than counted.
    assert!(
        done <= needed && needed - done <= 3 * 3 * 42,
        "{done} vs {needed}"
    );
    spec.refine = false;
    assert_eq!(
        evaluations_needed(&blade, &spec).unwrap(),
        place(&blade, &spec).unwrap().evaluations
    );
}

#[test]
fn a_search_above_the_limit_is_refused_before_any_evaluation() {
    let blade = bl_blade(4);
    let mut spec = PlacementSpec::new(4, 1, SpilloverArrangement::Inverse, spill(8));
    spec.grid = 200;
    spec.min_spacing = 0.0;
    spec.refine = false;
    spec.max_evaluations = 1_000_000;
    // C(200, 4) = 64 684 950.
    match place(&blade, &spec).unwrap_err() {
        PlacementError::TooManyEvaluations { needed, limit, .. } => {
            assert_eq!(needed, 64_684_950);
            assert_eq!(limit, 1_000_000);
        }
        e => panic!("{e}"),
    }
}

#[test]
fn no_sensors_no_modes_or_no_harmonics_are_errors_not_panics() {
    let blade = bl_blade(4);
    // `place --count 0 --objective spillover` used to index out of bounds.
    let spec = PlacementSpec::new(0, 0, SpilloverArrangement::Inverse, spill(8));
    assert_eq!(
        place(&blade, &spec).unwrap_err().to_string(),
        "sensors = 0 must be at least 1"
    );
    let spec = PlacementSpec::new(2, 0, SpilloverArrangement::Inverse, spill(8));
    assert_eq!(
        place(&blade, &spec).unwrap_err().to_string(),
        "modes = 0 must be at least 1"
    );
    let spec = PlacementSpec::new(2, 1, SpilloverArrangement::Inverse, spill(0));
    assert!(place(&blade, &spec)
        .unwrap_err()
        .to_string()
        .starts_with("harmonics = 0 must be between 1 and 1000"));
}

#[test]
fn an_objective_kind_is_named_and_builds_its_objective() {
    for kind in [
        ObjectiveKind::Spillover,
        ObjectiveKind::Condition,
        ObjectiveKind::Efi,
    ] {
        assert_eq!(kind.name().parse::<ObjectiveKind>(), Ok(kind));
        assert_eq!(kind.objective(5).kind(), kind);
    }
    assert_eq!(ObjectiveKind::Spillover.objective(5), spill(5));
    assert_eq!(
        ObjectiveKind::Efi.objective(5),
        Objective::EffectiveIndependence
    );
    let e = "beauty".parse::<ObjectiveKind>().unwrap_err().to_string();
    assert_eq!(e, "expected spillover, condition or efi");
}

/// A station stopped by a search bound is named, one at an optimum inside the bounds is not.
/// The reference is the whole-blade optimum and the spillover objective computed independently
/// (`spillover_report`) along the narrow bounds, which rises from their lower end.
#[test]
fn a_best_station_on_a_search_bound_is_named_and_the_filter_is_checked() {
    let blade = bl_blade(4);
    let mut wide = PlacementSpec::new(1, 1, SpilloverArrangement::Inverse, spill(4));
    wide.bounds = (0.1, 1.0);
    let free_best = place(&blade, &wide).unwrap().best.stations[0];
    let lo = free_best + 0.05;
    let narrow = PlacementSpec {
        bounds: (lo, lo + 0.2),
        ..wide.clone()
    };
    let j = |x: f64| reference_j(&blade, &[x], 1, SpilloverArrangement::Inverse, 4);
    assert!(
        (1..=20).all(|i| j(lo + 0.01 * i as f64) > j(lo)),
        "the objective must rise from {lo} R for this test"
    );
    let rep = place(&blade, &narrow).unwrap();
    let v = assess(&blade, &narrow, &rep, 1000.0);
    assert_eq!(v.on_search_bound.len(), 1, "{:?}", v.on_search_bound);
    assert!((v.on_search_bound[0] - lo).abs() < 1e-9);
    assert!(v.objective_meaning.starts_with("spillover"));
    let rep_wide = place(&blade, &wide).unwrap();
    let v_wide = assess(&blade, &wide, &rep_wide, 1000.0);
    assert!(
        v_wide.on_search_bound.is_empty(),
        "{:?}",
        v_wide.on_search_bound
    );
    // The inverse filter by the rule ε ≤ 0.05: the bound binds at some harmonic (the rule takes
    // the largest α), and |g − 1| ≥ ||g| − 1| at every harmonic (triangle inequality).
    let f = v.filter.unwrap();
    assert!(f.failure.is_none(), "{:?}", f.failure);
    assert_eq!(f.errors.len(), CHECK_HARMONICS);
    let worst = f
        .errors
        .iter()
        .map(|e| e.magnitude_error)
        .fold(0.0, f64::max);
    assert!((worst - CHECK_ERROR_BOUND).abs() < 1e-3, "worst ε {worst}");
    for e in &f.errors {
        assert!(e.complex_error >= e.magnitude_error - 1e-12, "{e:?}");
    }
    // The kinematic arrangement has no inverse filter to check.
    let kin = PlacementSpec::new(2, 1, SpilloverArrangement::Kinematic, Objective::Condition);
    let rep = place(&blade, &kin).unwrap();
    assert!(assess(&blade, &kin, &rep, 1000.0).filter.is_none());
}
