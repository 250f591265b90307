//! Housekeeping signals of the PRDL recording (thesis §3.2.5, §4.1, MODEL.md §8): the ramp that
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

/// What the ramp says about a record.
#[derive(Debug, Clone, PartialEq)]
pub struct RampReport {
    /// Rise per sample used, codes.
    pub step: f64,
    /// Span of one ramp cycle, codes: highest − lowest code + one step.
    pub span: f64,
    /// Resets seen (revolutions).
    pub resets: usize,
    /// Every jump, in order.
    pub jumps: Vec<RampJump>,
    /// Samples lost, summed over the jumps.
    pub lost_samples: u64,
}

/// Find the jumps of a ramp channel (thesis §3.2.5): the ramp generator rises steadily through
/// each revolution and resets at the 1/rev pulse; telemetry lost for a while shows as a jump.
///
/// With `step` the rise per sample and `span = max − min + step` the rise of one cycle, a
/// difference `d = c[i] − c[i−1]` below `−span/2` is a reset and is unwrapped to `d + span`;
/// an (unwrapped) `d` with `|d − step| > tolerance` is a jump, `round(d/step) − 1` samples lost.
/// Across a reset the unwrapped difference is only known to within a step (the revolution is
/// not a whole number of samples), so there the tolerance is widened by one step.
pub fn ramp_jumps(codes: &[u16], check: RampCheck) -> Result<RampReport, DaqError> {
    let bad = |reason: String| DaqError::Signal {
        signal: "ramp channel".into(),
        reason,
    };
    if codes.len() < 3 {
        return Err(bad(format!(
            "{} samples are too few to check (at least 3)",
            codes.len()
        )));
    }
    let mut d: Vec<f64> = codes
        .windows(2)
        .map(|w| f64::from(w[1]) - f64::from(w[0]))
        .collect();
    let step = match check.step {
        Some(s) => s,
        None => {
            // The mean of the differences near their median: the median alone is biased by
            // the quantisation (a rise of 3.24 codes per sample gives differences of 3 and 4).
            let mut sorted = d.clone();
            sorted.sort_by(f64::total_cmp);
            let median = sorted[sorted.len() / 2];
            let band = (0.5 * median.abs()).max(2.0);
            let near: Vec<f64> = d
                .iter()
                .copied()
                .filter(|x| (x - median).abs() <= band)
                .collect();
            near.iter().sum::<f64>() / near.len() as f64
        }
    };
    if !(step > 0.0 && step.is_finite()) {
        return Err(bad(format!(
            "the ramp does not rise (step {step} codes per sample): is channel 3 the ramp?"
        )));
    }
    let lo = f64::from(*codes.iter().min().expect("non-empty"));
    let hi = f64::from(*codes.iter().max().expect("non-empty"));
    let span = hi - lo + step;
    let tolerance = check.tolerance.unwrap_or((0.5 * step).max(2.0));
    let mut jumps = Vec::new();
    let mut resets = 0;
    for (i, di) in d.iter_mut().enumerate() {
        let across_reset = *di < -span / 2.0;
        let tol = if across_reset {
            resets += 1;
            *di += span;
            tolerance + step
        } else {
            tolerance
        };
        if (*di - step).abs() > tol {
            let lost = ((*di / step).round() - 1.0).max(0.0) as u64;
            jumps.push(RampJump {
                sample: i + 1,
                jump: *di,
                lost_samples: lost,
                across_reset,
            });
        }
    }
    let lost_samples = jumps.iter().map(|j| j.lost_samples).sum();
    Ok(RampReport {
        step,
        span,
        resets,
        jumps,
        lost_samples,
    })
}

/// One stretch between two carriage position pulses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarriageSpeed {
    /// Mid-time of the stretch, s from the first sample.
    pub time: f64,
    /// Mean carriage speed over the stretch, m/s.
    pub speed: f64,
}

/// Carriage speed from the position pulses (thesis §4.1: a pulse every 10 ft of travel).
///
/// Rising edges are found with a threshold halfway between the lowest and highest code and a
/// hysteresis of 10% of that range; each edge time is interpolated linearly between the two
/// samples that straddle the threshold. Between consecutive edges the speed is
/// `spacing / Δt` (m/s), stamped at the mid-time. `sample_rate` in Hz, `spacing` in m
/// ([`POSITION_PULSE_SPACING`] for the PRDL).
pub fn carriage_speed(
    codes: &[u16],
    sample_rate: f64,
    spacing: f64,
) -> Result<Vec<CarriageSpeed>, DaqError> {
    let bad = |reason: String| DaqError::Signal {
        signal: "carriage position pulses".into(),
        reason,
    };
    if !(sample_rate > 0.0 && sample_rate.is_finite()) {
        return Err(bad(format!(
            "sample rate {sample_rate} Hz must be positive"
        )));
    }
    let (Some(&lo), Some(&hi)) = (codes.iter().min(), codes.iter().max()) else {
        return Err(bad("the record is empty".into()));
    };
    let range = f64::from(hi) - f64::from(lo);
    if range < 20.0 {
        return Err(bad(format!(
            "the signal spans only {range} codes ({:.3} V): no pulses",
            range * super::tagged::VOLTS_PER_CODE
        )));
    }
    let mid = f64::from(lo) + range / 2.0;
    let (on, off) = (mid + 0.05 * range, mid - 0.05 * range);
    let mut high = f64::from(codes[0]) > mid;
    let mut edges = Vec::new();
    for i in 1..codes.len() {
        let c = f64::from(codes[i]);
        if !high && c > on {
            high = true;
            // Interpolate the crossing of `mid` between the last sample below it and this one.
            let mut j = i - 1;
            while j > 0 && f64::from(codes[j]) >= mid {
                j -= 1;
            }
            let (a, b) = (f64::from(codes[j]), f64::from(codes[j + 1]));
            let frac = if b > a { (mid - a) / (b - a) } else { 0.0 };
            edges.push((j as f64 + frac.clamp(0.0, 1.0)) / sample_rate);
        } else if high && c < off {
            high = false;
        }
    }
    if edges.len() < 2 {
        return Err(bad(format!(
            "{} rising edge(s) found: a speed needs two",
            edges.len()
        )));
    }
    Ok(edges
        .windows(2)
        .map(|e| CarriageSpeed {
            time: 0.5 * (e[0] + e[1]),
            speed: spacing / (e[1] - e[0]),
        })
        .collect())
}
