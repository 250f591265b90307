//! `Estimator::step` allocates nothing (docs/architecture.md, "Streaming (and streaming estimators)"): a counting
//! global allocator around many steps of every estimator, including bad samples, resets and
//! completed revolutions. One test in this binary, so no other thread allocates meanwhile.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use rotorstate::blade::{BladeModes, Mode, ModeShape, ShapeCurve};
use rotorstate::estimate::{
    AlphaSpec, Arrangement, BadSamplePolicy, Estimator, HarmonicEstimatorSpec, InverseFilterSpec,
    KinematicObserverSpec, ModalEstimate, ObserverGains,
};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn blade() -> BladeModes {
    let (r, e) = (8.0, 0.3);
    let bending = ModeShape::new(
        ShapeCurve::Polynomial {
            powers: vec![1, 3],
            coefficients: vec![-1.5, 2.5],
        },
        e,
        r,
    );
    let mode = |shape: ModeShape, f: f64| Mode {
        shape,
        frequency: f,
        nonrotating_frequency: 0.0,
        southwell: 1.0,
        generalised_mass: 1.0,
        damping_ratio: 0.0,
    };
    BladeModes {
        rotor_speed: 27.0,
        radius: r,
        root: e,
        modes: vec![mode(ModeShape::rigid_flap(e, r), 27.8), mode(bending, 73.0)],
    }
}

fn run(est: &mut dyn Estimator) -> usize {
    let mut out = ModalEstimate::new(est.modes());
    let mut a = vec![0.0; est.sensors()];
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for t in 0..4900 {
        for (i, v) in a.iter_mut().enumerate() {
            *v = if t % 997 < 12 {
                f64::NAN
            } else {
                (0.013 * t as f64 + i as f64).sin()
            };
        }
        est.step(&a, 0.02 * t as f64, &mut out);
    }
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

#[test]
fn no_estimator_allocates_in_step() {
    let b = blade();
    let policy = BadSamplePolicy {
        max_consecutive_bad: 4,
        ..BadSamplePolicy::default()
    };
    let mut inv = InverseFilterSpec::new(2, vec![2.4, 7.2], AlphaSpec::Given(5.0), 4, 2000.0);
    inv.policy = policy;
    let mut inv = inv.design(&b).unwrap();
    let mut kin = KinematicObserverSpec::new(
        2,
        vec![1.6, 3.2, 5.6, 7.6],
        ObserverGains::thesis(),
        4,
        2000.0,
    );
    kin.policy = policy;
    let mut kin = kin.design(&b).unwrap();
    let mut har = HarmonicEstimatorSpec::new(2, vec![2.4, 7.2], Arrangement::Inverse, 4, 2000.0);
    har.policy = policy;
    let mut har = har.design(&b).unwrap();
    assert_eq!(run(&mut inv), 0, "inverse filter allocated");
    assert_eq!(run(&mut kin), 0, "kinematic observer allocated");
    assert_eq!(run(&mut har), 0, "harmonic estimator allocated");
    // The runs must have gone through forced resets and completed revolutions, or the check
    // proves little.
    for d in [inv.diagnostics(), kin.diagnostics(), har.diagnostics()] {
        assert!(d.resets >= 4 && d.held_samples >= 4 * 4, "{d:?}");
    }
    assert!(har.revolutions() >= 1, "{} revolutions", har.revolutions());
}
