//! Rows of the channels pipeline held back one revolution until the 1/rev pulse that closes it,
//! then released with their azimuth (docs/model.md §7.2, the policy of
//! `spectral::azimuth_from_pulses`): pulse `i` is ψ = 2πi, linear in time between pulses, and
//! before the first pulse and after the last ψ continues at the speed of the nearest
//! revolution. A revolution longer than [`MAX_PENDING_VALUES`] allows is released extrapolated
//! from the last revolution (NaN before two pulses), with a warning.

use std::f64::consts::TAU;

/// Most values of buffered rows awaiting their revolution's closing 1/rev pulse (16 MB).
pub const MAX_PENDING_VALUES: usize = 2 << 20;

/// Rows awaiting their azimuth (column 1 of each row); released rows are appended to the
/// caller's `ready` buffer, row-major.
#[derive(Debug, Clone)]
pub(super) struct AzimuthRows {
    fs: f64,
    width: usize,
    rows: Vec<f64>,
    first_k: u64,
    first_pulse: f64,
    prev: f64,
    pulses: u64,
    speed_sum: f64,
    last_speed: f64,
    overflowed: bool,
}

impl AzimuthRows {
    /// Rows of `width` values (the azimuth in column 1) sampled at `fs` Hz.
    pub(super) fn new(fs: f64, width: usize) -> Self {
        AzimuthRows {
            fs,
            width,
            rows: Vec::new(),
            first_k: 0,
            first_pulse: f64::NAN,
            prev: f64::NAN,
            pulses: 0,
            speed_sum: 0.0,
            last_speed: f64::NAN,
            overflowed: false,
        }
    }

    /// Release the buffered rows with time ≤ `until` (all with `None`), azimuth `psi(time)`.
    fn flush(&mut self, until: Option<f64>, psi: impl Fn(f64) -> f64, ready: &mut Vec<f64>) {
        let mut done = 0;
        for row in self.rows.chunks_exact_mut(self.width) {
            let time = (self.first_k + (done / self.width) as u64) as f64 / self.fs;
            if until.is_some_and(|u| time > u) {
                break;
            }
            row[1] = psi(time);
            done += self.width;
        }
        ready.extend_from_slice(&self.rows[..done]);
        self.rows.drain(..done);
        self.first_k += (done / self.width) as u64;
    }

    /// ψ after the last pulse (or NaN before two).
    fn after_last(&self) -> impl Fn(f64) -> f64 {
        let (t1, speed) = (self.prev, self.last_speed);
        let psi1 = TAU * self.pulses.saturating_sub(1) as f64;
        move |time| psi1 + (time - t1) * speed
    }

    /// Take the next row; returns the number of rows waiting when they overflowed the buffer
    /// for the first time (the caller warns).
    pub(super) fn row(&mut self, row: &[f64], ready: &mut Vec<f64>) -> Option<usize> {
        self.rows.extend_from_slice(row);
        if self.rows.len() <= MAX_PENDING_VALUES {
            return None;
        }
        let first = !self.overflowed;
        let waiting = self.rows.len() / self.width;
        self.overflowed = true;
        let psi = self.after_last();
        self.flush(None, psi, ready);
        first.then_some(waiting)
    }

    /// A 1/rev pulse at time `t` (s): the revolution it closes is released.
    pub(super) fn pulse(&mut self, t: f64, ready: &mut Vec<f64>) {
        self.pulses += 1;
        if self.pulses == 1 {
            (self.first_pulse, self.prev) = (t, t);
            return;
        }
        let (t0, speed) = (self.prev, TAU / (t - self.prev));
        let rev = (self.pulses - 2) as f64;
        let first = self.first_pulse;
        self.flush(
            Some(t),
            move |time| {
                if time < t0 {
                    (time - first) * speed // before the first pulse
                } else {
                    TAU * (rev + (time - t0) / (t - t0))
                }
            },
            ready,
        );
        self.speed_sum += speed;
        (self.prev, self.last_speed) = (t, speed);
    }

    /// Release the rest; the pulses found and the mean rotor speed (Hz) if two were found.
    pub(super) fn finish(mut self, ready: &mut Vec<f64>) -> (u64, Option<f64>) {
        let psi = self.after_last();
        self.flush(None, psi, ready);
        if self.pulses < 2 {
            return (self.pulses, None);
        }
        let revs = (self.pulses - 1) as f64;
        (self.pulses, Some(self.speed_sum / revs / TAU))
    }
}
