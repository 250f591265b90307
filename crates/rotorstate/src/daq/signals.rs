//! Housekeeping signals of the PRDL recording (thesis §3.2.5, §4.1, docs/model.md §8): the ramp that
//! reveals lost telemetry (channel 3) and the carriage position pulses every 10 ft (channel 17).
//! Azimuth and rotor speed from the 1/rev pulse (channel 2) belong to `spectral`.

use super::error::DaqError;

/// Carriage travel between two position pulses: reflective tape on every support post, 10 ft
/// apart (thesis §4.1), in m.
pub const POSITION_PULSE_SPACING: f64 = 10.0 * 0.3048;

/// Settings of the ramp check (default: both estimated from the record).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RampCheck {
    /// Rise per sample, codes; `None`: the mean of the differences within
    /// `max(2, median/2)` codes of their median.
    pub step: Option<f64>,
    /// A difference further than this from `step` is a jump, codes; `None`: the larger of
    /// 2 codes and half a step.
    pub tolerance: Option<f64>,
}

/// A discontinuity of the ramp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RampJump {
    /// Index of the sample after the jump.
    pub sample: usize,
    /// The jump, codes (`c[sample] − c[sample−1]`, unwrapped across a reset).
    pub jump: f64,
    /// Samples lost there, estimated as `round(jump / step) − 1` (0 for a step backwards).
    pub lost_samples: u64,
    /// Whether the jump spans a reset of the ramp (1/rev).
    pub across_reset: bool,
}

/// The most jumps a [`RampReport`] lists (all are counted): memory stays bounded on a record
/// that is mostly jumps.
pub const MAX_LISTED_JUMPS: usize = 10_000;

/// What the ramp says about a record.
#[derive(Debug, Clone, PartialEq)]
pub struct RampReport {
    /// Rise per sample used, codes.
    pub step: f64,
    /// Span of one ramp cycle, codes: highest − lowest code + one step.
    pub span: f64,
    /// Resets seen (revolutions).
    pub resets: usize,
    /// The first [`MAX_LISTED_JUMPS`] jumps, in order.
    pub jumps: Vec<RampJump>,
    /// Jumps found (also those past [`MAX_LISTED_JUMPS`]).
    pub jump_count: usize,
    /// Samples lost, summed over the jumps.
    pub lost_samples: u64,
}

/// First pass of the ramp check: what [`RampCheck`] estimates from the whole record (the
/// lowest and highest code and a histogram of the differences), in O(1) memory.
#[derive(Debug, Clone)]
pub struct RampStats {
    /// Differences `c[i] − c[i−1]` + 1023, counted.
    hist: Vec<u64>,
    samples: u64,
    lo: u16,
    hi: u16,
    last: Option<u16>,
}

impl Default for RampStats {
    fn default() -> Self {
        RampStats {
            hist: vec![0; 2047],
            samples: 0,
            lo: u16::MAX,
            hi: 0,
            last: None,
        }
    }
}

impl RampStats {
    /// Take the next code of the ramp channel (10-bit; larger values are ignored).
    pub fn push(&mut self, code: u16) {
        if code > 1023 {
            return;
        }
        if let Some(l) = self.last {
            self.hist[(i32::from(code) - i32::from(l) + 1023) as usize] += 1;
        }
        self.last = Some(code);
        self.samples += 1;
        self.lo = self.lo.min(code);
        self.hi = self.hi.max(code);
    }

    /// Resolve the settings: `step` default is the mean of the differences within
    /// `max(2, median/2)` codes of their median (the median alone is biased by the
    /// quantisation: a rise of 3.24 codes per sample gives differences of 3 and 4);
    /// `tolerance` default the larger of 2 codes and half a step. Refuses fewer than 3 samples
    /// and a ramp that does not rise.
    pub fn tracker(&self, check: RampCheck) -> Result<RampTracker, DaqError> {
        let bad = |reason: String| DaqError::Signal {
            signal: "ramp channel".into(),
            reason,
        };
        if self.samples < 3 {
            return Err(bad(format!(
                "{} samples are too few to check (at least 3)",
                self.samples
            )));
        }
        let value = |bin: usize| bin as f64 - 1023.0;
        let step = match check.step {
            Some(s) => s,
            None => {
                let half = (self.samples - 1) / 2; // index of the median in sorted order
                let mut seen = 0;
                let mut median = 0.0;
                for (b, &n) in self.hist.iter().enumerate() {
                    seen += n;
                    if seen > half {
                        median = value(b);
                        break;
                    }
                }
                let band = (0.5 * f64::abs(median)).max(2.0);
                let (mut sum, mut count) = (0.0, 0u64);
                for (b, &n) in self.hist.iter().enumerate() {
                    if (value(b) - median).abs() <= band {
                        sum += value(b) * n as f64;
                        count += n;
                    }
                }
                sum / count as f64
            }
        };
        if !(step > 0.0 && step.is_finite()) {
            return Err(bad(format!(
                "the ramp does not rise (step {step} codes per sample): is channel 3 the ramp?"
            )));
        }
        Ok(RampTracker {
            step,
            span: f64::from(self.hi) - f64::from(self.lo) + step,
            tolerance: check.tolerance.unwrap_or((0.5 * step).max(2.0)),
            last: None,
            index: 0,
            report_jumps: Vec::new(),
            jump_count: 0,
            resets: 0,
            lost_samples: 0,
        })
    }
}

/// Second pass of the ramp check: the jumps, found sample by sample ([`ramp_jumps`] for the
/// rule), in O(1) memory beyond the first [`MAX_LISTED_JUMPS`] jumps.
#[derive(Debug, Clone)]
pub struct RampTracker {
    step: f64,
    span: f64,
    tolerance: f64,
    last: Option<u16>,
    index: usize,
    report_jumps: Vec<RampJump>,
    jump_count: usize,
    resets: usize,
    lost_samples: u64,
}

impl RampTracker {
    /// Take the next code of the ramp channel; the jump it ends, if it ends one.
    pub fn push(&mut self, code: u16) -> Option<RampJump> {
        let i = self.index;
        self.index += 1;
        let prev = self.last.replace(code)?;
        let mut d = f64::from(code) - f64::from(prev);
        let across_reset = d < -self.span / 2.0;
        let tol = if across_reset {
            self.resets += 1;
            d += self.span;
            self.tolerance + 2.0 * self.step
        } else {
            self.tolerance
        };
        if !((d - self.step).abs() > tol) {
            return None;
        }
        let lost = ((d / self.step).round() - 1.0).max(0.0) as u64;
        self.jump_count += 1;
        self.lost_samples += lost;
        let jump = RampJump {
            sample: i,
            jump: d,
            lost_samples: lost,
            across_reset,
        };
        if self.report_jumps.len() < MAX_LISTED_JUMPS {
            self.report_jumps.push(jump);
        }
        Some(jump)
    }

    /// The report.
    pub fn finish(self) -> RampReport {
        RampReport {
            step: self.step,
            span: self.span,
            resets: self.resets,
            jumps: self.report_jumps,
            jump_count: self.jump_count,
            lost_samples: self.lost_samples,
        }
    }
}

/// Find the jumps of a ramp channel (thesis §3.2.5): the ramp generator rises steadily through
/// each revolution and resets at the 1/rev pulse; telemetry lost for a while shows as a jump.
///
/// With `step` the rise per sample and `span = max − min + step` the rise of one cycle, a
/// difference `d = c[i] − c[i−1]` below `−span/2` is a reset and is unwrapped to `d + span`;
/// an (unwrapped) `d` with `|d − step| > tolerance` is a jump, `round(d/step) − 1` samples lost.
/// Across a reset the unwrapped difference is only known to within two steps: the revolution is
/// not a whole number of samples, and the sampled 1/rev pulse that resets the ramp moves by a
/// sample when the passage falls near a sample instant (revolutions of 99, 100 and 101 samples
/// at 1200 rpm and 2 kHz), while `span` is that of the longest revolution — so there the
/// tolerance is widened by two steps, and a loss of up to two samples right at a reset is not
/// seen.
///
/// Two passes over `codes` ([`RampStats`], then [`RampTracker`]), as a streaming reader does.
pub fn ramp_jumps(codes: &[u16], check: RampCheck) -> Result<RampReport, DaqError> {
    let mut stats = RampStats::default();
    for &c in codes {
        stats.push(c);
    }
    let mut t = stats.tracker(check)?;
    for &c in codes {
        let _ = t.push(c);
    }
    Ok(t.finish())
}

/// One stretch between two carriage position pulses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarriageSpeed {
    /// Mid-time of the stretch, s from the first sample.
    pub time: f64,
    /// Mean carriage speed over the stretch, m/s.
    pub speed: f64,
}

/// Carriage position pulses found sample by sample ([`carriage_speed`] for the rule), given
/// the lowest and highest code of the whole record (a first pass). O(1) memory.
#[derive(Debug, Clone)]
pub struct CarriageTracker {
    fs: f64,
    spacing: f64,
    mid: f64,
    on: f64,
    off: f64,
    high: Option<bool>,
    /// First two samples (index, code), the fallback of the interpolation.
    first: [Option<(u64, f64)>; 2],
    /// Last sample below `mid` and the one after it.
    below: Option<(u64, f64)>,
    after_below: Option<(u64, f64)>,
    last_edge: Option<f64>,
}

impl CarriageTracker {
    /// A tracker for codes within `lo..=hi`, sampled at `sample_rate` Hz, pulses `spacing` m
    /// apart. Refuses a non-positive rate and a signal spanning under 20 codes (no pulses).
    pub fn new(lo: u16, hi: u16, sample_rate: f64, spacing: f64) -> Result<Self, DaqError> {
        let bad = |reason: String| DaqError::Signal {
            signal: "carriage position pulses".into(),
            reason,
        };
        if !(sample_rate > 0.0 && sample_rate.is_finite()) {
            return Err(bad(format!(
                "sample rate {sample_rate} Hz must be positive"
            )));
        }
        let range = f64::from(hi) - f64::from(lo);
        if range < 20.0 {
            return Err(bad(format!(
                "the signal spans only {range} codes ({:.3} V): no pulses",
                range * super::tagged::VOLTS_PER_CODE
            )));
        }
        let mid = f64::from(lo) + range / 2.0;
        Ok(CarriageTracker {
            fs: sample_rate,
            spacing,
            mid,
            on: mid + 0.05 * range,
            off: mid - 0.05 * range,
            high: None,
            first: [None; 2],
            below: None,
            after_below: None,
            last_edge: None,
        })
    }

    /// Take sample number `index` (increasing; gaps allowed where samples are missing); returns
    /// the stretch it completes, if any.
    pub fn push(&mut self, index: u64, code: u16) -> Option<CarriageSpeed> {
        let c = f64::from(code);
        if self.first[0].is_none() {
            self.first[0] = Some((index, c));
        } else if self.first[1].is_none() {
            self.first[1] = Some((index, c));
        }
        if self.below.is_some() && self.after_below.is_none() {
            self.after_below = Some((index, c));
        }
        let mut out = None;
        match self.high {
            None => self.high = Some(c > self.mid),
            Some(false) if c > self.on => {
                self.high = Some(true);
                // The crossing of `mid` between the last sample below it and the next one.
                let ((j, a), (k, b)) = match (self.below, self.after_below) {
                    (Some(x), Some(y)) => (x, y),
                    _ => (
                        self.first[0].expect("set"),
                        self.first[1].unwrap_or((index, c)),
                    ),
                };
                let frac = if b > a { (self.mid - a) / (b - a) } else { 0.0 };
                let t = (j as f64 + frac.clamp(0.0, 1.0) * (k - j) as f64) / self.fs;
                if let Some(t0) = self.last_edge.replace(t) {
                    out = Some(CarriageSpeed {
                        time: 0.5 * (t0 + t),
                        speed: self.spacing / (t - t0),
                    });
                }
            }
            Some(true) if c < self.off => self.high = Some(false),
            _ => {}
        }
        if c < self.mid {
            self.below = Some((index, c));
            self.after_below = None;
        }
        out
    }
}

/// Carriage speed from the position pulses (thesis §4.1: a pulse every 10 ft of travel).
///
/// Rising edges are found with a threshold halfway between the lowest and highest code and a
/// hysteresis of 10% of that range; each edge time is interpolated linearly between the last
/// sample below the threshold and the next one. Between consecutive edges the speed is
/// `spacing / Δt` (m/s), stamped at the mid-time. `sample_rate` in Hz, `spacing` in m
/// ([`POSITION_PULSE_SPACING`] for the PRDL). Built on [`CarriageTracker`].
pub fn carriage_speed(
    codes: &[u16],
    sample_rate: f64,
    spacing: f64,
) -> Result<Vec<CarriageSpeed>, DaqError> {
    let (Some(&lo), Some(&hi)) = (codes.iter().min(), codes.iter().max()) else {
        return Err(DaqError::Signal {
            signal: "carriage position pulses".into(),
            reason: "the record is empty".into(),
        });
    };
    let mut t = CarriageTracker::new(lo, hi, sample_rate, spacing)?;
    let out: Vec<CarriageSpeed> = (0u64..)
        .zip(codes)
        .filter_map(|(i, &c)| t.push(i, c))
        .collect();
    if out.is_empty() {
        return Err(DaqError::Signal {
            signal: "carriage position pulses".into(),
            reason: format!(
                "{} rising edge(s) found: a speed needs two",
                usize::from(t.last_edge.is_some())
            ),
        });
    }
    Ok(out)
}

/// Rising crossings of a threshold by a 1/rev pulse signal, found sample by sample — the rule
/// of `spectral::pulse_times`: for `s_p < thr ≤ s_k` (`p` the previous sample present) the
/// pulse time is `(p + (k − p)(thr − s_p)/(s_k − s_p))/fs`. O(1) memory.
#[derive(Debug, Clone, Copy)]
pub struct PulseDetector {
    threshold: f64,
    fs: f64,
    last: Option<(u64, f64)>,
}

impl PulseDetector {
    /// A detector for `threshold` (V) on samples at `fs` Hz.
    pub fn new(threshold: f64, fs: f64) -> Self {
        PulseDetector {
            threshold,
            fs,
            last: None,
        }
    }

    /// Take sample number `index` (V); returns the pulse time (s) if a crossing ends here.
    pub fn push(&mut self, index: u64, volts: f64) -> Option<f64> {
        let prev = self.last.replace((index, volts));
        let (p, a) = prev?;
        if a < self.threshold && volts >= self.threshold {
            let frac = (self.threshold - a) / (volts - a);
            Some((p as f64 + frac * (index - p) as f64) / self.fs)
        } else {
            None
        }
    }
}
