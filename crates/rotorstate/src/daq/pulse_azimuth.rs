//! Live azimuth from the 1/rev pulse with rotor-speed tracking (docs/model.md §7.2.1): one
//! pulse-channel sample at a time, the azimuth and the rotor speed at
//! every sample, nothing allocated after construction.
//!
//! **Pulses** are the rising crossings of [`PulseTrackerSpec::threshold_v`], interpolated
//! linearly between the two samples that straddle it — the [`PulseDetector`] of the batch
//! `daq channels` pipeline, so a recording gives the same pulse times live and offline. (The
//! batch pipeline takes its threshold halfway between the channel's lowest and highest code
//! over the whole record; live, it must be given: [`PulseTrackerSpec::halfway`] computes the
//! same from the pulse's two levels.)
//!
//! **Azimuth.** Pulse `n` (counted from 0, the first pulse seen) is `ψ = 2πn`. After two
//! pulses the tracker is *locked*, and sample `k` (time `t_k = k/fs`) gets
//!
//! `ψ_k = 2πn + 2π (t_k − t_n)/T`,  `Ω = 2π/T` (rad/s),  `f = 1/T` (Hz),
//!
//! where `t_n` is the last pulse at or before the sample and `T` the tracked period: the last
//! period `P_n = t_n − t_{n−1}` when [`PulseTrackerSpec::period_time_constant_s`] is 0 (the
//! default), else the first-order smoother `T ← T + α (P_n − T)`, `α = 1 − e^{−P_n/τ}`
//! (time constant `τ` seconds of rotation). ψ is not wrapped. At each pulse it is set to `2πn`,
//! so it steps by `2π(1 − P_n/T)` there (0 at constant speed; forward when the rotor slowed
//! down, backward when it sped up).
//!
//! **Where it differs from the batch azimuth** (`spectral::azimuth_from_pulses`, the
//! `azimuth_rad` column of `daq channels`): the batch code has seen the pulse that *closes* a
//! revolution and interpolates, `ψ = 2π(n + (t − t_n)/(t_{n+1} − t_n))`; a live tracker can only
//! extrapolate with the period it has. Both put pulse `n` at `2πn` (batch counts from its first
//! pulse too), so between pulses they agree exactly when the period does not change (constant
//! speed, [`PulseTrackerSpec::period_time_constant_s`] = 0), and differ by
//! `2π (t − t_n)(1/T − 1/P_{n+1})` otherwise — under a constant angular acceleration `a`
//! (rad/s²) at most `a T²` rad (the extrapolation misses `a T/2 · (t − t_n) + a (t − t_n)²/2`).
//! Before the second pulse the batch code extrapolates backwards from the first revolution; the
//! live tracker says [`TrackState::NotLocked`] and gives NaN.
//!
//! **Missed pulse, speed jump.** Let `r = P/T` be the ratio of a new period to the tracked one
//! and `tol` = [`PulseTrackerSpec::tolerance`] (default 0.25). A lock is *confirmed* once one
//! period after the locking one agreed with it (`|r − 1| ≤ tol`).
//! - `|r − 1| ≤ tol`: a normal revolution (the period enters the tracker; the lock is
//!   confirmed);
//! - on a confirmed lock, `r` within `tol·m` of an integer `m ≥ 2`: `m − 1` pulses were missed
//!   — the pulse is `n + m`, the period `P/m` enters the tracker,
//!   [`PulseTracker::missed_pulses`] counts them;
//! - otherwise a speed jump (or a spurious pulse): the pulse is `n + 1`, the tracker restarts
//!   at `T = P` (no smoothing) unconfirmed, [`PulseTracker::speed_jumps`] counts it. Requiring a
//!   confirmed lock before reading a long period as missed pulses keeps a tracker restarted on
//!   a spurious short interval from locking on a fraction of the true period (every true
//!   period would then read as "missed pulses").
//!
//! While no pulse has come for `(1 + tol) T` the state is [`TrackState::Overdue`]: ψ and Ω keep
//! being extrapolated (a caller may treat them as doubtful); after
//! [`PulseTrackerSpec::max_missed`] + 1 periods without a pulse the tracker unlocks
//! ([`TrackState::NotLocked`], NaN) and relocks on the next two pulses, ψ continuing from the
//! revolution count it had (the lost revolutions are not counted).

use std::f64::consts::TAU;

use super::error::DaqError;
use super::signals::PulseDetector;
use crate::config::field;

/// Settings of a [`PulseTracker`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PulseTrackerSpec {
    /// Sample rate of the pulse channel, Hz.
    pub sample_rate_hz: f64,
    /// Rising-edge threshold, V (the batch pipeline: halfway between the channel's lowest and
    /// highest level, [`PulseTrackerSpec::halfway`]).
    pub threshold_v: f64,
    /// Time constant `τ` of the period smoother, s; 0: the last period.
    pub period_time_constant_s: f64,
    /// Relative tolerance on a period before it counts as missed pulses or a speed jump
    /// (0 < tol < 0.5).
    pub tolerance: f64,
    /// Consecutive pulses that may be missed before the tracker unlocks.
    pub max_missed: u32,
}

impl PulseTrackerSpec {
    /// A spec at `sample_rate_hz` with the threshold `threshold_v`: last-period tracker,
    /// tolerance 0.25, up to 2 missed pulses.
    pub fn new(sample_rate_hz: f64, threshold_v: f64) -> Self {
        PulseTrackerSpec {
            sample_rate_hz,
            threshold_v,
            period_time_constant_s: 0.0,
            tolerance: 0.25,
            max_missed: 2,
        }
    }

    /// The threshold the batch pipeline uses: halfway between the low and high level, V.
    pub fn halfway(low_v: f64, high_v: f64) -> f64 {
        0.5 * (low_v + high_v)
    }

    /// Check every field.
    ///
    /// # Errors
    /// [`DaqError::Config`] naming the field, its value and what was expected.
    pub fn check(&self) -> Result<(), DaqError> {
        let fs = self.sample_rate_hz;
        if !(fs.is_finite() && fs > 0.0) {
            return Err(field("sample_rate_hz", fs, "must be finite and > 0 Hz").into());
        }
        if !self.threshold_v.is_finite() {
            return Err(field("threshold_v", self.threshold_v, "must be a finite voltage").into());
        }
        let tau = self.period_time_constant_s;
        if !(tau.is_finite() && tau >= 0.0) {
            return Err(field(
                "period_time_constant_s",
                tau,
                "must be finite and ≥ 0 s (0: the last period)",
            )
            .into());
        }
        let tol = self.tolerance;
        if !(tol > 0.0 && tol < 0.5) {
            return Err(field(
                "tolerance",
                tol,
                "must be between 0 and 0.5 (a relative change of the period)",
            )
            .into());
        }
        Ok(())
    }
}

/// Whether the tracker has a period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackState {
    /// Fewer than two pulses since the start (or since it unlocked): ψ and Ω are NaN.
    NotLocked,
    /// Locked, the next pulse not yet overdue.
    Locked,
    /// Locked, but no pulse for more than `(1 + tol)` tracked periods: extrapolating.
    Overdue,
}

/// The azimuth and rotor speed at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AzimuthSample {
    /// Sample number (from 0).
    pub index: u64,
    /// Time of the sample, `index / fs`, s.
    pub time_s: f64,
    /// Azimuth, rad, unwrapped (pulse `n` is `2πn`); NaN when not locked.
    pub psi_rad: f64,
    /// Rotor speed `2π/T`, rad/s; NaN when not locked.
    pub speed_rad_s: f64,
    /// Rotor speed `1/T`, Hz; NaN when not locked.
    pub speed_hz: f64,
    /// Whether the values are tracked.
    pub state: TrackState,
    /// Whether a pulse was detected at this sample.
    pub pulse: bool,
}

/// The live azimuth tracker. See the module documentation.
#[derive(Debug, Clone)]
pub struct PulseTracker {
    spec: PulseTrackerSpec,
    detector: PulseDetector,
    k: u64,
    /// Revolution count of the last pulse (its ψ is 2π·rev).
    rev: u64,
    last_pulse: Option<f64>,
    period: f64,
    locked: bool,
    confirmed: bool,
    pulses: u64,
    missed: u64,
    jumps: u64,
    unlocks: u64,
}

impl PulseTracker {
    /// A tracker for `spec`, not locked.
    ///
    /// # Errors
    /// As [`PulseTrackerSpec::check`].
    pub fn new(spec: PulseTrackerSpec) -> Result<Self, DaqError> {
        spec.check()?;
        Ok(PulseTracker {
            detector: PulseDetector::new(spec.threshold_v, spec.sample_rate_hz),
            spec,
            k: 0,
            rev: 0,
            last_pulse: None,
            period: f64::NAN,
            locked: false,
            confirmed: false,
            pulses: 0,
            missed: 0,
            jumps: 0,
            unlocks: 0,
        })
    }

    /// The settings.
    pub fn spec(&self) -> &PulseTrackerSpec {
        &self.spec
    }

    /// Pulses detected.
    pub fn pulses(&self) -> u64 {
        self.pulses
    }

    /// Pulses judged missed (a period near an integer multiple of the tracked one).
    pub fn missed_pulses(&self) -> u64 {
        self.missed
    }

    /// Periods that were neither a revolution nor whole revolutions: the tracker restarted.
    pub fn speed_jumps(&self) -> u64 {
        self.jumps
    }

    /// Times the tracker unlocked after more than `max_missed` missing pulses.
    pub fn unlocks(&self) -> u64 {
        self.unlocks
    }

    /// The tracked period `T`, s (NaN when not locked).
    pub fn period_s(&self) -> f64 {
        if self.locked {
            self.period
        } else {
            f64::NAN
        }
    }

    /// Take the next sample of the pulse channel (V). A NaN sample (a missing word) detects no
    /// pulse and breaks no crossing: the detector compares the samples on either side of it.
    pub fn push(&mut self, volts: f64) -> AzimuthSample {
        let k = self.k;
        self.k += 1;
        let t = k as f64 / self.spec.sample_rate_hz;
        let pulse_at = if volts.is_nan() {
            None
        } else {
            self.detector.push(k, volts)
        };
        if let Some(tp) = pulse_at {
            self.pulse(tp);
        }
        self.sample(k, t, pulse_at.is_some())
    }

    /// Take a block of samples; `each` gets the azimuth of every one, in order.
    pub fn push_all(&mut self, volts: &[f64], mut each: impl FnMut(&AzimuthSample)) {
        for &v in volts {
            let s = self.push(v);
            each(&s);
        }
    }

    /// A pulse at time `tp`: count the revolution and update the period.
    fn pulse(&mut self, tp: f64) {
        self.pulses += 1;
        let Some(t0) = self.last_pulse.replace(tp) else {
            return;
        };
        let p = tp - t0;
        if !self.locked {
            self.rev += 1;
            self.period = p;
            self.locked = true;
            self.confirmed = false;
            return;
        }
        let tol = self.spec.tolerance;
        let r = p / self.period;
        let m = r.round();
        if (r - 1.0).abs() <= tol {
            self.rev += 1;
            self.confirmed = true;
            self.smooth(p);
        } else if self.confirmed && m >= 2.0 && (r - m).abs() <= tol * m {
            self.rev += m as u64;
            self.missed += m as u64 - 1;
            self.smooth(p / m);
        } else {
            self.rev += 1;
            self.jumps += 1;
            self.period = p;
            self.confirmed = false;
        }
    }

    /// Let the period `p` into the tracked period.
    fn smooth(&mut self, p: f64) {
        let tau = self.spec.period_time_constant_s;
        if tau == 0.0 {
            self.period = p;
        } else {
            let alpha = 1.0 - (-p / tau).exp();
            self.period += alpha * (p - self.period);
        }
    }

    /// The azimuth at sample `k` (time `t`).
    fn sample(&mut self, k: u64, t: f64, pulse: bool) -> AzimuthSample {
        let mut out = AzimuthSample {
            index: k,
            time_s: t,
            psi_rad: f64::NAN,
            speed_rad_s: f64::NAN,
            speed_hz: f64::NAN,
            state: TrackState::NotLocked,
            pulse,
        };
        let (true, Some(tn)) = (self.locked, self.last_pulse) else {
            return out;
        };
        let since = (t - tn) / self.period;
        let limit = f64::from(self.spec.max_missed) + 1.0 + self.spec.tolerance;
        if since > limit {
            // Too many pulses missing: unlock; the next pulse restarts the count of two.
            self.locked = false;
            self.last_pulse = None;
            self.unlocks += 1;
            return out;
        }
        out.psi_rad = TAU * self.rev as f64 + TAU * since;
        out.speed_rad_s = TAU / self.period;
        out.speed_hz = 1.0 / self.period;
        out.state = if since > 1.0 + self.spec.tolerance {
            TrackState::Overdue
        } else {
            TrackState::Locked
        };
        out
    }
}
