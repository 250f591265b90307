//! The estimation engine of the hot path (docs/live.md, "Sequence policy"): one streaming
//! estimator per blade designed through the core's [`EstimatorSpec`], the sequence tracking of
//! the scans (gaps, late, duplicate, restart) and the control datagram of each scan. No
//! numerics here: every estimate is the core estimator's `step`.

use rotorstate::daq::{DaqError, PulseTracker, PulseTrackerSpec, TrackState};
use rotorstate::estimate::{
    Designed, Estimator, EstimatorSpec, ModalEstimate, PipelineError, Rotor,
};
use rotorstate::record::blade_azimuth;

use crate::layout::{decode_scan_flagged, ControlEncoder, DecodeError, ScanHeader, FLAG_PULSE};
use crate::stats::Stats;

/// A sender whose sequence number falls this far behind the next one expected has restarted:
/// its scans are taken as a new stream (the estimators reset) instead of dropped as late.
pub const RESTART_WINDOW: u64 = 4096;

/// The rising-edge threshold of the 1/rev pulse level in pulse-channel scans unless one is
/// given, V: halfway up a 0–5 V TTL pulse (docs/live.md, "Pulse-channel scans").
pub const DEFAULT_PULSE_THRESHOLD_V: f64 = 2.5;

/// The 1/rev pulse tracker of pulse-channel scans (docs/model.md §7.2.1) and its state.
#[derive(Debug, Clone)]
struct Pulse {
    tracker: PulseTracker,
    /// The tracker as built: a reset copies it back (no allocation).
    fresh: PulseTracker,
    /// Whether the last scan's tracker was locked (the estimators were stepped).
    locked: bool,
}

/// What the sequence number of a scan says about it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeqVerdict {
    /// The first scan seen.
    First,
    /// The one expected.
    InOrder,
    /// Ahead of the one expected: this many scans were lost (the estimators reset).
    Gap(u64),
    /// Behind the one expected and not seen before: dropped.
    Late,
    /// Seen before: dropped.
    Duplicate,
    /// Far behind ([`RESTART_WINDOW`]): a restarted sender (the estimators reset).
    Restart,
}

/// Tracks sequence numbers: the next one expected and which of the 64 before it were seen.
#[derive(Debug, Clone, Default)]
pub struct SequenceTracker {
    next: Option<u64>,
    /// Bit i: scan `next − 1 − i` was seen.
    seen: u64,
}

impl SequenceTracker {
    /// Classify `seq` and remember it.
    pub fn check(&mut self, seq: u64) -> SeqVerdict {
        let Some(next) = self.next else {
            self.restart(seq);
            return SeqVerdict::First;
        };
        if seq >= next {
            let lost = seq - next;
            self.seen = if lost >= 63 {
                1
            } else {
                (self.seen << (lost + 1)) | 1
            };
            self.next = Some(seq.saturating_add(1));
            return if lost == 0 {
                SeqVerdict::InOrder
            } else {
                SeqVerdict::Gap(lost)
            };
        }
        let back = next - 1 - seq;
        if back > RESTART_WINDOW {
            self.restart(seq);
            return SeqVerdict::Restart;
        }
        if back < 64 {
            let bit = 1u64 << back;
            let seen = self.seen & bit != 0;
            self.seen |= bit;
            if seen {
                return SeqVerdict::Duplicate;
            }
        }
        SeqVerdict::Late
    }

    fn restart(&mut self, seq: u64) {
        self.next = Some(seq.saturating_add(1));
        self.seen = 1;
    }
}

/// What became of one datagram.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Estimated: the control datagram is in [`Engine::control`].
    Estimated(SeqVerdict),
    /// Dropped: late or duplicate.
    Dropped(SeqVerdict),
    /// Not a scan.
    Malformed(DecodeError),
}

/// One estimator per blade and the scan they step on.
pub struct Engine {
    blades: usize,
    sensors: usize,
    /// Sensors used by the estimators, from 0.
    used: Vec<usize>,
    estimators: Vec<Box<dyn Estimator + Send>>,
    estimates: Vec<ModalEstimate>,
    /// Resets each blade's estimator had counted in its diagnostics.
    policy_resets: Vec<u64>,
    accelerations: Vec<f64>,
    selected: Vec<f64>,
    tracker: SequenceTracker,
    control: ControlEncoder,
    header: ScanHeader,
    last: Option<(f64, f64)>,
    rotor_speed: f64,
    alpha: Option<f64>,
    /// Blade 1's azimuth unwrapped over the scans since the last reset, rad.
    psi_unwrapped: f64,
    /// Sample rate of the scans, Hz.
    fs: f64,
    /// The pulse tracker (`None`: pulse-channel scans refused as `flags`).
    pulse: Option<Pulse>,
    /// Whether the current stream's scans carry the pulse level (`None` before the first).
    pulse_mode: Option<bool>,
    /// K NaN values: the estimates sent while the pulse tracker is not locked.
    nan: Vec<f64>,
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine")
            .field("blades", &self.blades)
            .field("sensors", &self.sensors)
            .field("used", &self.used)
            .finish()
    }
}

impl Engine {
    /// Design `spec` on `rotor` (its modes, every configured station, blades) at `fs` Hz: one
    /// estimator per blade, as `rotorstate estimate` designs them ([`EstimatorSpec::design`]);
    /// scans carry all `rotor.stations.len()` sensors of every blade.
    pub fn design(spec: &EstimatorSpec, rotor: Rotor<'_>, fs: f64) -> Result<Self, PipelineError> {
        let sensors = rotor.stations.len();
        let used = spec.sensors_used(sensors)?;
        let stations: Vec<f64> = used.iter().map(|&i| rotor.stations[i - 1]).collect();
        let mut estimators = Vec::with_capacity(rotor.blades);
        let mut alpha = None;
        for _ in 0..rotor.blades {
            let Designed {
                mut estimator,
                alpha: a,
            } = spec.design(rotor.modes, stations.clone(), fs)?;
            estimator.reset();
            alpha = a;
            estimators.push(estimator);
        }
        let k = spec.modes;
        let mut engine = Engine {
            blades: rotor.blades,
            sensors,
            used: used.iter().map(|i| i - 1).collect(),
            estimators,
            estimates: (0..rotor.blades).map(|_| ModalEstimate::new(k)).collect(),
            policy_resets: vec![0; rotor.blades],
            accelerations: vec![0.0; rotor.blades * sensors],
            selected: vec![0.0; used.len()],
            tracker: SequenceTracker::default(),
            control: ControlEncoder::new(rotor.blades, k),
            header: ScanHeader {
                seq: 0,
                time: f64::NAN,
                azimuth: f64::NAN,
            },
            last: None,
            rotor_speed: f64::NAN,
            alpha,
            psi_unwrapped: f64::NAN,
            fs,
            pulse: None,
            pulse_mode: None,
            nan: vec![f64::NAN; k],
        };
        // Refused only for a rate the design refused already: pulse scans then stay refused.
        let _ = engine.set_pulse_threshold(DEFAULT_PULSE_THRESHOLD_V);
        Ok(engine)
    }

    /// Take pulse-channel scans with a [`PulseTracker`] of `spec` (docs/model.md §7.2.1; its
    /// `sample_rate_hz` should be the scans' rate).
    ///
    /// # Errors
    /// As [`PulseTrackerSpec::check`] (the engine is left unchanged).
    pub fn set_pulse_tracker(&mut self, spec: PulseTrackerSpec) -> Result<(), DaqError> {
        let tracker = PulseTracker::new(spec)?;
        self.pulse = Some(Pulse {
            fresh: tracker.clone(),
            tracker,
            locked: false,
        });
        Ok(())
    }

    /// As [`Engine::set_pulse_tracker`] with the core's default tracker
    /// ([`PulseTrackerSpec::new`]) at the scans' rate and the rising-edge threshold
    /// `threshold_v`, V (the engine's default: [`DEFAULT_PULSE_THRESHOLD_V`]).
    ///
    /// # Errors
    /// A non-finite threshold ([`PulseTrackerSpec::check`]).
    pub fn set_pulse_threshold(&mut self, threshold_v: f64) -> Result<(), DaqError> {
        self.set_pulse_tracker(PulseTrackerSpec::new(self.fs, threshold_v))
    }

    /// The pulse tracker of pulse-channel scans (`None` if they are refused).
    pub fn pulse_tracker(&self) -> Option<&PulseTracker> {
        self.pulse.as_ref().map(|p| &p.tracker)
    }

    /// Blades B.
    pub fn blades(&self) -> usize {
        self.blades
    }
    /// Sensors per blade in a scan.
    pub fn sensors(&self) -> usize {
        self.sensors
    }
    /// Modes K estimated.
    pub fn modes(&self) -> usize {
        self.estimates.first().map_or(0, |e| e.position.len())
    }
    /// The inverse filter's α, rad/s (`None` for the other methods).
    pub fn alpha(&self) -> Option<f64> {
        self.alpha
    }
    /// The last scan's header.
    pub fn header(&self) -> &ScanHeader {
        &self.header
    }
    /// The last scan's accelerations, `[blade][sensor]`, m/s².
    pub fn accelerations(&self) -> &[f64] {
        &self.accelerations
    }
    /// Each blade's last estimate.
    pub fn estimates(&self) -> &[ModalEstimate] {
        &self.estimates
    }
    /// The control datagram of the last estimated scan.
    pub fn control(&self) -> &[u8] {
        self.control.bytes()
    }
    /// Rotor speed, rad/s: the wrapped azimuth increment over the time increment of the last
    /// two consecutive scans (NaN before two).
    pub fn rotor_speed(&self) -> f64 {
        self.rotor_speed
    }

    /// Blade 1's azimuth unwrapped over the scans since the last reset, rad (the pulse
    /// tracker's ψ for pulse-channel scans); NaN before the first scan.
    pub fn azimuth_unwrapped(&self) -> f64 {
        self.psi_unwrapped
    }

    /// Every estimator back to its initial state, and the pulse tracker too (the reset of the
    /// sequence policy).
    pub fn reset(&mut self) {
        self.reset_estimators();
        if let Some(p) = &mut self.pulse {
            p.tracker.clone_from(&p.fresh);
            p.locked = false;
        }
    }

    fn reset_estimators(&mut self) {
        for (e, r) in self.estimators.iter_mut().zip(&mut self.policy_resets) {
            e.reset();
            *r = 0;
        }
        self.last = None;
        self.rotor_speed = f64::NAN;
    }

    /// Take one datagram: decode it, track its sequence number, step every blade's estimator
    /// and encode the control datagram; counts go to `stats`. Allocates nothing.
    pub fn process(&mut self, bytes: &[u8], stats: &Stats) -> Outcome {
        let decoded =
            decode_scan_flagged(bytes, self.blades, self.sensors, &mut self.accelerations);
        let (head, pulse) = match decoded {
            Ok((_, flags)) if flags & FLAG_PULSE != 0 && self.pulse.is_none() => {
                let e = DecodeError::Flags(flags);
                stats.malformed(&e);
                return Outcome::Malformed(e);
            }
            Ok((h, flags)) => (h, flags & FLAG_PULSE != 0),
            Err(e) => {
                stats.malformed(&e);
                return Outcome::Malformed(e);
            }
        };
        stats.add(&stats.received, 1);
        let verdict = self.tracker.check(head.seq);
        match verdict {
            SeqVerdict::Late => {
                stats.add(&stats.late, 1);
                return Outcome::Dropped(verdict);
            }
            SeqVerdict::Duplicate => {
                stats.add(&stats.duplicate, 1);
                return Outcome::Dropped(verdict);
            }
            SeqVerdict::Gap(lost) => {
                stats.add(&stats.lost, lost);
                stats.add(&stats.resets, 1);
                self.reset();
            }
            SeqVerdict::Restart => {
                stats.add(&stats.resets, 1);
                self.reset();
            }
            SeqVerdict::First | SeqVerdict::InOrder => {}
        }
        if self.pulse_mode != Some(pulse) {
            // A stream that switches between azimuth and pulse level starts again.
            if self.pulse_mode.is_some() {
                stats.add(&stats.resets, 1);
                self.reset();
            }
            self.pulse_mode = Some(pulse);
        }
        self.header = head;
        if pulse {
            self.pulse_scan(stats);
        } else {
            self.track_speed(&head);
            self.step_blades(stats);
        }
        Outcome::Estimated(verdict)
    }

    /// A pulse-channel scan: the tracker turns the level into ψ (unwrapped, rad) and Ω; while
    /// it is not locked the estimators are not stepped and every blade is sent invalid with NaN
    /// estimates (an unlock resets the estimators, counted).
    fn pulse_scan(&mut self, stats: &Stats) {
        let p = self.pulse.as_mut().expect("checked by process");
        let s = p.tracker.push(self.header.azimuth);
        self.header.azimuth = s.psi_rad;
        if s.state == TrackState::NotLocked {
            if p.locked {
                p.locked = false;
                stats.add(&stats.resets, 1);
                self.reset_estimators();
            }
            self.control.header(&self.header, f64::NAN);
            for b in 0..self.blades {
                self.estimates[b].valid = false;
                self.control.blade(b, false, &self.nan, &self.nan);
            }
            return;
        }
        p.locked = true;
        self.rotor_speed = s.speed_rad_s;
        self.psi_unwrapped = s.psi_rad;
        self.last = Some((self.header.time, s.psi_rad));
        self.step_blades(stats);
    }

    /// The rotor speed and the unwrapped azimuth from the wrapped increment `Δψ ∈ [0, 2π)` of
    /// consecutive scans (a forward-turning rotor).
    fn track_speed(&mut self, head: &ScanHeader) {
        match self.last {
            Some((t, psi)) => {
                let dt = head.time - t;
                let d = (head.azimuth - psi).rem_euclid(std::f64::consts::TAU);
                if dt > 0.0 && d.is_finite() {
                    self.rotor_speed = d / dt;
                }
                self.psi_unwrapped += d;
            }
            None => self.psi_unwrapped = head.azimuth,
        }
        self.last = Some((head.time, head.azimuth));
    }

    fn step_blades(&mut self, stats: &Stats) {
        self.control.header(&self.header, self.rotor_speed);
        let s = self.sensors;
        for b in 0..self.blades {
            let row = &self.accelerations[b * s..(b + 1) * s];
            for (x, &i) in self.selected.iter_mut().zip(&self.used) {
                *x = row[i];
            }
            let psi = blade_azimuth(self.header.azimuth, b + 1, self.blades);
            let est = &mut self.estimators[b];
            let out = &mut self.estimates[b];
            est.step(&self.selected, psi, out);
            let resets = est.diagnostics().resets;
            if resets > self.policy_resets[b] {
                stats.add(&stats.resets, resets - self.policy_resets[b]);
                self.policy_resets[b] = resets;
            }
            self.control
                .blade(b, out.valid, &out.position, &out.velocity);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sequence_numbers_are_classified() {
        let mut t = SequenceTracker::default();
        use SeqVerdict::*;
        let got: Vec<SeqVerdict> = [10, 11, 13, 12, 13, 11, 14, 14, 100, 50, 10_000, 2]
            .iter()
            .map(|&s| t.check(s))
            .collect();
        assert_eq!(
            got,
            [
                First,
                InOrder,
                Gap(1),
                Late,
                Duplicate,
                Duplicate,
                InOrder,
                Duplicate,
                Gap(85),
                Late,
                Gap(9899),
                Restart
            ]
        );
        assert_eq!(t.check(3), InOrder);
    }
}
