//! The streaming estimator interface (docs/architecture.md, "Streaming (and streaming estimators)"), the bad-sample
//! policy shared by every estimator, and the batch helper built on streaming.
//!
//! # Bad-sample policy
//! Each sample (one value per sensor plus the azimuth) is checked before it reaches a filter:
//! - a value that is NaN or ±∞, or whose magnitude reaches the saturation limit
//!   ([`BadSamplePolicy::saturation`], m/s²), is **bad**. A bad value is replaced by the last good
//!   value of that channel (hold) and the sample is **flagged** (`ModalEstimate::flagged`), as long
//!   as there have been no more than [`BadSamplePolicy::max_consecutive_bad`] bad samples in a row.
//!   Before any good sample has been seen there is nothing to hold: the filter is not stepped and
//!   the estimate is marked invalid.
//! - on the `(max_consecutive_bad + 1)`-th consecutive bad sample the estimator **resets** (filter
//!   state to zero, held values forgotten) and the estimate is **invalid** until
//!   `settle_samples` good samples have passed (the filter's transient; each estimator has a
//!   default, see its `default_settle_samples`). Samples after the reset that are still bad are
//!   skipped (not stepped) and invalid.
//! - a **gap**: an azimuth that is not finite, or (when [`BadSamplePolicy::max_azimuth_step`] is
//!   set) an azimuth increment, wrapped to `(−π, π]`, larger than that step. A gap resets the
//!   estimator at once (the data before and after do not join up) and starts the settling count.
//!   A missing sample inside a record should be passed as NaN values; a dropped block of samples
//!   shows up as an azimuth jump.
//!
//! All counts are in [`StreamDiagnostics`]. Nothing bad ever reaches a filter state.

use serde::Serialize;

/// One estimate: modal positions `q_j` (dimensionless modal coordinates; rad for a rigid flap) and
/// velocities `q̇_j` (1/s) for the estimated modes, with validity flags.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalEstimate {
    /// `q̂_j`, one per estimated mode.
    pub position: Vec<f64>,
    /// `dq̂_j/dt`, 1/s.
    pub velocity: Vec<f64>,
    /// False while the estimate is not meaningful (before the first good sample, after a reset
    /// while settling, or for the harmonic estimator before the first complete revolution).
    pub valid: bool,
    /// True when this sample had a bad value that was replaced by a held one.
    pub flagged: bool,
}

impl ModalEstimate {
    /// Zeroed storage for `modes` modes (allocate once, reuse for every step).
    pub fn new(modes: usize) -> Self {
        ModalEstimate {
            position: vec![0.0; modes],
            velocity: vec![0.0; modes],
            valid: false,
            flagged: false,
        }
    }
}

/// The bad-sample policy (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BadSamplePolicy {
    /// Saturation limit of the sensors, m/s²: `|a| ≥ limit` is bad. `None`: no limit.
    pub saturation: Option<f64>,
    /// Bad samples in a row that are held; one more resets the estimator.
    pub max_consecutive_bad: usize,
    /// Good samples after a reset (or at start-up) before the estimate is valid again;
    /// `None`: the estimator's own default.
    pub settle_samples: Option<usize>,
    /// Largest azimuth increment per sample, rad, before a gap is declared; `None`: no check.
    pub max_azimuth_step: Option<f64>,
}

impl Default for BadSamplePolicy {
    fn default() -> Self {
        BadSamplePolicy {
            saturation: None,
            max_consecutive_bad: 8,
            settle_samples: None,
            max_azimuth_step: None,
        }
    }
}

/// Counts kept while streaming (diagnostics come back with results, docs/architecture.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct StreamDiagnostics {
    /// Samples stepped (calls to `step`).
    pub samples: u64,
    /// Samples with at least one bad value.
    pub flagged_samples: u64,
    /// Bad values that were NaN or infinite.
    pub non_finite_values: u64,
    /// Bad values at or beyond the saturation limit.
    pub saturated_values: u64,
    /// Samples in which held values replaced bad ones.
    pub held_samples: u64,
    /// Gaps detected from the azimuth.
    pub gaps: u64,
    /// Resets forced by the policy (too many bad samples, or a gap).
    pub resets: u64,
    /// Samples whose estimate was marked invalid.
    pub invalid_samples: u64,
}

/// A streaming estimator of modal positions and velocities from blade accelerations.
///
/// Stepped a sample at a time; all memory is allocated at construction and `step` allocates
/// nothing. Streaming, [`estimate_batch`] and chunked runs of the same data agree to rounding.
pub trait Estimator {
    /// Number of estimated modes `K`.
    fn modes(&self) -> usize;
    /// Number of sensors (accelerations expected per sample).
    fn sensors(&self) -> usize;
    /// One sample: `accelerations` (m/s², one per sensor, in the order of the design's
    /// stations) and the azimuth `ψ` (rad, wrapped or unwrapped) of the blade; writes the
    /// estimate into `out`.
    ///
    /// # Panics
    /// If `accelerations` does not hold one value per sensor or `out` is not sized for
    /// [`Estimator::modes`].
    fn step(&mut self, accelerations: &[f64], azimuth: f64, out: &mut ModalEstimate);
    /// Forget all state (filter memory, held samples, counts).
    fn reset(&mut self);
    /// Counts of samples, flagged values and resets since construction or [`Estimator::reset`].
    fn diagnostics(&self) -> &StreamDiagnostics;
}

/// A whole record estimated by streaming.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BatchEstimate {
    /// `position[j][k]`: mode `j` at sample `k`.
    pub position: Vec<Vec<f64>>,
    /// `velocity[j][k]`, 1/s.
    pub velocity: Vec<Vec<f64>>,
    /// Validity per sample.
    pub valid: Vec<bool>,
    /// Flag per sample (a held value was used).
    pub flagged: Vec<bool>,
    /// The estimator's counts after the record.
    pub diagnostics: StreamDiagnostics,
}

/// Run `est` over a record, continuing from its current state (so that calling it on the pieces
/// of a record in turn gives the same result as on the whole record): `channels[i][k]` is sensor
/// `i` at sample `k` (m/s²), `azimuth[k]` in rad.
///
/// # Panics
/// If there is not one channel per sensor or the lengths differ.
#[track_caller]
pub fn estimate_batch<E: Estimator + ?Sized>(
    est: &mut E,
    channels: &[&[f64]],
    azimuth: &[f64],
) -> BatchEstimate {
    assert_eq!(channels.len(), est.sensors(), "need one channel per sensor");
    let len = azimuth.len();
    assert!(
        channels.iter().all(|c| c.len() == len),
        "every channel must be as long as the azimuth"
    );
    let k = est.modes();
    let mut out = ModalEstimate::new(k);
    let mut sample = vec![0.0; channels.len()];
    let mut res = BatchEstimate {
        position: vec![Vec::with_capacity(len); k],
        velocity: vec![Vec::with_capacity(len); k],
        valid: Vec::with_capacity(len),
        flagged: Vec::with_capacity(len),
        diagnostics: StreamDiagnostics::default(),
    };
    for t in 0..len {
        for (s, c) in sample.iter_mut().zip(channels) {
            *s = c[t];
        }
        est.step(&sample, azimuth[t], &mut out);
        for j in 0..k {
            res.position[j].push(out.position[j]);
            res.velocity[j].push(out.velocity[j]);
        }
        res.valid.push(out.valid);
        res.flagged.push(out.flagged);
    }
    res.diagnostics = *est.diagnostics();
    res
}

/// What the guard tells the estimator to do with a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Action {
    /// Step the filter with [`SampleGuard::clean`]; `valid` says whether the output counts.
    Run {
        /// Whether the estimate is valid.
        valid: bool,
    },
    /// Do not step; the estimate is invalid.
    Skip,
    /// Reset the filter state, do not step; the estimate is invalid.
    Reset,
}

/// Applies the [`BadSamplePolicy`] to incoming samples (allocation-free after construction).
#[derive(Debug, Clone)]
pub(crate) struct SampleGuard {
    policy: BadSamplePolicy,
    settle: usize,
    last_good: Vec<f64>,
    pub(crate) clean: Vec<f64>,
    have_good: bool,
    consecutive_bad: usize,
    settle_left: usize,
    last_azimuth: f64,
    pub(crate) diagnostics: StreamDiagnostics,
}

impl SampleGuard {
    pub(crate) fn new(policy: BadSamplePolicy, sensors: usize, default_settle: usize) -> Self {
        let settle = policy.settle_samples.unwrap_or(default_settle);
        SampleGuard {
            policy,
            settle,
            last_good: vec![0.0; sensors],
            clean: vec![0.0; sensors],
            have_good: false,
            consecutive_bad: 0,
            settle_left: settle,
            last_azimuth: f64::NAN,
            diagnostics: StreamDiagnostics::default(),
        }
    }

    pub(crate) fn reset(&mut self) {
        self.have_good = false;
        self.consecutive_bad = 0;
        self.settle_left = self.settle;
        self.last_azimuth = f64::NAN;
        self.diagnostics = StreamDiagnostics::default();
    }

    fn forced_reset(&mut self) -> Action {
        self.diagnostics.resets += 1;
        self.diagnostics.invalid_samples += 1;
        self.have_good = false;
        self.settle_left = self.settle;
        Action::Reset
    }

    /// Check one sample; on `Run`, `clean` holds the values to use and `flagged` tells whether
    /// any was held.
    pub(crate) fn check(&mut self, a: &[f64], azimuth: f64) -> (Action, bool) {
        self.diagnostics.samples += 1;
        // Gaps from the azimuth.
        let mut gap = !azimuth.is_finite();
        if let (Some(max), true) = (self.policy.max_azimuth_step, self.last_azimuth.is_finite()) {
            if azimuth.is_finite() {
                let tau = std::f64::consts::TAU;
                let d = (azimuth - self.last_azimuth).rem_euclid(tau);
                let d = if d > std::f64::consts::PI { d - tau } else { d };
                gap |= d.abs() > max;
            }
        }
        if azimuth.is_finite() {
            self.last_azimuth = azimuth;
        }
        if gap {
            self.diagnostics.gaps += 1;
            self.consecutive_bad = 0;
            return (self.forced_reset(), false);
        }
        let mut bad = false;
        for (c, &v) in a.iter().enumerate() {
            let is_bad = if !v.is_finite() {
                self.diagnostics.non_finite_values += 1;
                true
            } else if self.policy.saturation.is_some_and(|l| v.abs() >= l) {
                self.diagnostics.saturated_values += 1;
                true
            } else {
                false
            };
            bad |= is_bad;
            self.clean[c] = if is_bad { self.last_good[c] } else { v };
        }
        if !bad {
            self.last_good.copy_from_slice(&self.clean);
            self.have_good = true;
            self.consecutive_bad = 0;
            let valid = self.settle_left == 0;
            if !valid {
                self.settle_left -= 1;
                self.diagnostics.invalid_samples += 1;
            }
            return (Action::Run { valid }, false);
        }
        self.diagnostics.flagged_samples += 1;
        self.consecutive_bad += 1;
        if self.consecutive_bad == self.policy.max_consecutive_bad + 1 {
            return (self.forced_reset(), true);
        }
        if !self.have_good {
            self.diagnostics.invalid_samples += 1;
            return (Action::Skip, true);
        }
        self.diagnostics.held_samples += 1;
        let valid = self.settle_left == 0;
        if !valid {
            self.diagnostics.invalid_samples += 1;
        }
        (Action::Run { valid }, true)
    }
}

/// An estimator's filter behind the shared [`SampleGuard`] (the bad-sample policy of the module
/// documentation, docs/model.md §3.4): the estimator says what it does with a clean sample and
/// on a reset, and [`Guarded::guarded_step`] applies the policy around it — one piece of code for
/// the three estimators.
pub(crate) trait Guarded: Estimator {
    /// The estimator's guard.
    fn guard_mut(&mut self) -> &mut SampleGuard;
    /// Step the filter with the guard's clean sample ([`SampleGuard::clean`], m/s²) at
    /// `azimuth` (rad), writing the estimate into `out`.
    fn advance(&mut self, azimuth: f64, out: &mut ModalEstimate);
    /// Forget the filter's state (not the guard's counts).
    fn clear_filter(&mut self);
    /// The estimate once the guard's action is done, `valid` as the guard judged the sample;
    /// returns the validity of `out`. By default `out` is as the action left it; the harmonic
    /// estimator writes its running fit whatever the action.
    fn finish(&mut self, _out: &mut ModalEstimate, valid: bool) -> bool {
        valid
    }

    /// [`Estimator::step`] behind the guard: check the shapes and the sample, then run the
    /// filter on the clean values, skip, or reset it, as the policy says.
    ///
    /// # Panics
    /// As [`Estimator::step`].
    #[track_caller]
    fn guarded_step(&mut self, accelerations: &[f64], azimuth: f64, out: &mut ModalEstimate) {
        assert_step_shapes(accelerations, self.sensors(), out, self.modes());
        let (action, flagged) = self.guard_mut().check(accelerations, azimuth);
        out.flagged = flagged;
        let valid = match action {
            Action::Run { valid } => {
                self.advance(azimuth, out);
                valid
            }
            Action::Skip => false,
            Action::Reset => {
                self.clear_filter();
                false
            }
        };
        out.valid = self.finish(out, valid);
    }

    /// [`Estimator::reset`]: the filter's state and the guard's.
    fn guarded_reset(&mut self) {
        self.clear_filter();
        self.guard_mut().reset();
    }
}

/// The caller contract of [`Estimator::step`]: one acceleration per sensor and an estimate sized
/// for the modes.
///
/// # Panics
/// If either does not hold.
#[track_caller]
pub(crate) fn assert_step_shapes(
    accelerations: &[f64],
    sensors: usize,
    out: &ModalEstimate,
    modes: usize,
) {
    assert_eq!(
        accelerations.len(),
        sensors,
        "need one acceleration per sensor"
    );
    assert!(
        out.position.len() == modes && out.velocity.len() == modes,
        "estimate sized for {modes} modes"
    );
}
