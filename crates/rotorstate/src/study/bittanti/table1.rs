//! Table 1: first-harmonic flapping from one sensor at the root or the tip (harmonic
//! estimator, K = 1, N = 4 modes), steady forward flight.

use num_complex::Complex64;
use serde::Serialize;

use super::{cv, run_setup, HARMONICS, ROOT_STATION, TIP_STATION};
use crate::blade::BladeModes;
use crate::estimate::{fit_harmonics, Arrangement, ComplexValue, HarmonicEstimatorSpec};
use crate::record::Derivative;
use crate::scenario::Setup;
use crate::study::common::{simulate, unwrap, Run};
use crate::study::{Stage, StudyError, StudyOptions};

/// How much further from the truth the tip sensor's `β_1` must be than the root sensor's for
/// the paper's finding (bending spillover dominates at the tip) to count as reproduced.
pub const TIP_TO_ROOT_REPRODUCED: f64 = 3.0;

/// The paper's Table 1 values (its units): truth, root sensor, tip sensor.
const PAPER: [ComplexValue; 3] = [
    ComplexValue {
        re: 0.6951,
        im: -0.0234,
    },
    ComplexValue {
        re: 0.6904,
        im: 0.0379,
    },
    ComplexValue {
        re: 0.6717,
        im: -2.3106,
    },
];

/// Table 1: first-harmonic flapping from one sensor (harmonic estimator, K = 1, N = 4 modes).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table1 {
    /// Advance ratio `μ`.
    pub advance_ratio: f64,
    /// True `β_1` (rad).
    pub truth: ComplexValue,
    /// From the root sensor (10% R).
    pub root: ComplexValue,
    /// From the tip sensor (90% R).
    pub tip: ComplexValue,
    /// `|root − truth|`, rad.
    pub root_error: f64,
    /// `|tip − truth|`, rad.
    pub tip_error: f64,
    /// The paper's values (its units): truth, root, tip.
    pub paper: [ComplexValue; 3],
    /// Revolutions averaged.
    pub revolutions: u64,
    /// The verdict (its words are the report's; not a metrics field).
    #[serde(skip)]
    pub verdict: Table1Verdict,
}

/// Table 1's verdict: reproduced when the tip error exceeds [`TIP_TO_ROOT_REPRODUCED`] times the
/// root error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table1Verdict {
    /// The tip sensor is that much worse.
    pub reproduced: bool,
    /// `tip_error / root_error` (the root error floored at 1e-300).
    pub tip_to_root: f64,
    /// `|tip − truth|`, rad.
    pub tip_error: f64,
    /// `|root − truth|`, rad.
    pub root_error: f64,
}

impl Table1Verdict {
    fn of(root_error: f64, tip_error: f64) -> Table1Verdict {
        Table1Verdict {
            reproduced: tip_error > TIP_TO_ROOT_REPRODUCED * root_error,
            tip_to_root: tip_error / root_error.max(1e-300),
            tip_error,
            root_error,
        }
    }
}

/// Run Table 1 on the forward-flight `forward`; also returns the true harmonics `0..=H` of every
/// mode over the record (rad for the flap), which the placement section weighs spillover by.
pub(super) fn run(
    forward: &Setup,
    modes: &BladeModes,
    options: &StudyOptions,
    progress: &mut dyn FnMut(Stage, f64),
) -> Result<(Table1, Vec<Vec<Complex64>>), StudyError> {
    progress(Stage::Table1, 0.0);
    let setup = run_setup(
        forward,
        &[ROOT_STATION, TIP_STATION],
        options.steady_s,
        forward.simulation.rate,
        options.seed,
    );
    let steady = simulate(&setup, &mut |f| progress(Stage::Table1, 0.8 * f))?;
    let psi = unwrap(&steady.azimuth());
    let true_h: Vec<Vec<Complex64>> = (1..=modes.count())
        .map(|j| fit_harmonics(&steady.modal(j, Derivative::Position), &psi, HARMONICS))
        .collect();
    let flap = modes.truncated(1)?;
    let fs = setup.simulation.rate;
    let (root, revolutions) = first_harmonic(&steady, &flap, setup.sensors[0], 0, fs)?;
    let (tip, _) = first_harmonic(&steady, &flap, setup.sensors[1], 1, fs)?;
    let truth = true_h[0][1];
    let (root_error, tip_error) = ((root - truth).norm(), (tip - truth).norm());
    let table1 = Table1 {
        advance_ratio: forward.flight.advance_ratio,
        truth: cv(truth),
        root: cv(root),
        tip: cv(tip),
        root_error,
        tip_error,
        paper: PAPER,
        revolutions,
        verdict: Table1Verdict::of(root_error, tip_error),
    };
    progress(Stage::Table1, 1.0);
    Ok((table1, true_h))
}

/// `β_1` from sensor `i` (at `x` m) alone, and the revolutions averaged; `fs` in Hz.
fn first_harmonic(
    steady: &Run,
    flap: &BladeModes,
    x: f64,
    i: usize,
    fs: f64,
) -> Result<(Complex64, u64), StudyError> {
    let acc = steady.accelerations(i + 1);
    let mut est =
        HarmonicEstimatorSpec::new(1, vec![x], Arrangement::Inverse, HARMONICS, fs).design(flap)?;
    let a = est.analyse(&[&acc[i]], &steady.azimuth());
    let h = a.harmonics[0][1];
    Ok((Complex64::new(h.re, h.im), a.revolutions))
}
