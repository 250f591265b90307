//! The estimation engine of the hot path (docs/live.md, "Sequence policy"): one streaming
//! estimator per blade designed through the core's [`EstimatorSpec`], the sequence tracking of
//! the scans (gaps, late, duplicate, restart) and the control datagram of each scan. No
//! numerics here: every estimate is the core estimator's `step`.

use rotorstate::estimate::{
    Designed, Estimator, EstimatorSpec, ModalEstimate, PipelineError, Rotor,
};
use rotorstate::record::blade_azimuth;
use rotorstate::spectral::{RevolutionFit, RevolutionHarmonics};

use crate::layout::{decode_scan, ControlEncoder, DecodeError, ScanHeader};
use crate::stats::Stats;

/// A sender whose sequence number falls this far behind the next one expected has restarted:
/// its scans are taken as a new stream (the estimators reset) instead of dropped as late.
pub const RESTART_WINDOW: u64 = 4096;

/// Harmonics `0..=HARMONICS_PER_REV` per rev of each blade's modal positions, fitted at every
/// completed revolution for the monitor (docs/model.md §7.2.2).
pub const HARMONICS_PER_REV: usize = 8;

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
    /// Each blade's harmonics per revolution of its modal positions.
    harmonics: Vec<RevolutionHarmonics>,
    /// Blades whose revolution was completed (and fitted) by the last scan.
    completed: Vec<bool>,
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
        let harmonics = (0..rotor.blades)
            .map(|_| RevolutionHarmonics::new(k, HARMONICS_PER_REV))
            .collect::<Result<Vec<_>, _>>()
            .expect("K ≥ 1 modes (checked by the design) and H = 8 ≤ MAX_HARMONICS");
        Ok(Engine {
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
            harmonics,
            completed: vec![false; rotor.blades],
        })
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

    /// The harmonics of blade `b` (from 0) when its revolution was completed by the last scan.
    pub fn revolution(&self, b: usize) -> Option<&RevolutionFit> {
        self.completed[b].then(|| self.harmonics[b].last())
    }

    /// Every estimator back to its initial state (the reset of the sequence policy).
    pub fn reset(&mut self) {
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
        let head = match decode_scan(bytes, self.blades, self.sensors, &mut self.accelerations) {
            Ok(h) => h,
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
        self.header = head;
        self.track_speed(&head);
        self.step_blades(stats);
        Outcome::Estimated(verdict)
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
            // an invalid estimate (start-up, settling after a reset) breaks the revolution
            let psi_h = if out.valid {
                blade_azimuth(self.psi_unwrapped, b + 1, self.blades)
            } else {
                f64::NAN
            };
            self.completed[b] = self.harmonics[b].push(psi_h, &out.position).is_some();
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
