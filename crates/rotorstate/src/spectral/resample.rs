//! Resampling a record to a lower uniform rate (docs/model.md §7.6): every signal column through
//! one zero-phase Butterworth anti-alias low-pass, then read at the new instants by the
//! quadratic (3-point Lagrange) interpolation of the measurement chain (docs/model.md §2.1), so
//! an integer rate ratio is plain decimation of the filtered record. Filtering every signal
//! alike, with no phase, keeps the transfer functions between them (what identification reads)
//! and their alignment with the azimuth, which is interpolated unfiltered.

use serde::Serialize;

use super::SpectralError;
use crate::config::units::format_number;
use crate::lti::Butterworth;
use crate::record::{Column, Record, Series};

/// Default anti-alias cut-off as a fraction of the new rate: 0.4, that is 80 % of the new
/// Nyquist frequency (scipy's `decimate` uses the same fraction).
pub const DEFAULT_CUTOFF_FRACTION: f64 = 0.4;

/// Default Butterworth order of each pass (the paper's anti-alias filter, docs/model.md §9.1).
pub const DEFAULT_ORDER: usize = 4;

/// Largest Butterworth order accepted (each pass).
pub const MAX_ORDER: usize = 16;

/// What to resample to.
#[derive(Debug, Clone, PartialEq)]
pub struct ResampleSpec {
    /// The new sample rate, Hz; below the record's.
    pub rate_hz: f64,
    /// Anti-alias cut-off, Hz: −3 dB of each pass, so −6 dB of the zero-phase response; below
    /// the record's Nyquist frequency. `None`: [`DEFAULT_CUTOFF_FRACTION`] of `rate_hz`.
    pub cutoff_hz: Option<f64>,
    /// Butterworth order of each pass (1..=[`MAX_ORDER`]).
    pub order: usize,
}

impl ResampleSpec {
    /// Resample to `rate_hz` with the default anti-alias filter.
    pub fn new(rate_hz: f64) -> ResampleSpec {
        ResampleSpec {
            rate_hz,
            cutoff_hz: None,
            order: DEFAULT_ORDER,
        }
    }
}

/// What was done (docs/model.md §7.6).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResampleReport {
    /// The record's rate, Hz.
    pub source_rate_hz: f64,
    /// The new rate, Hz.
    pub rate_hz: f64,
    /// Anti-alias cut-off, Hz.
    pub cutoff_hz: f64,
    /// Butterworth order of each pass.
    pub order: usize,
    /// Rows in and out.
    pub rows_in: usize,
    /// Rows out: the new instants `t_0 + m/rate` inside the record.
    pub rows_out: usize,
    /// Attenuation of the zero-phase filter at the new Nyquist frequency, dB (positive): how
    /// much of what lies there is folded back.
    pub nyquist_attenuation_db: f64,
    /// Columns interpolated without filtering: the azimuth (unwrapped, read, wrapped again).
    pub unfiltered: Vec<String>,
    /// Columns read at the sample at or before each new instant: the validity flags.
    pub held: Vec<String>,
}

/// A resampled record with what was done.
#[derive(Debug, Clone, PartialEq)]
pub struct Resampled {
    /// The record at the new rate: the same columns in the same order, `time_s` at the new
    /// instants, the metadata copied.
    pub record: Record,
    /// Rates, filter, rows.
    pub report: ResampleReport,
}

/// How a column is carried to the new rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Treatment {
    /// The new instants themselves.
    Time,
    /// Unwrapped, interpolated, wrapped to [0, 2π) again.
    Azimuth,
    /// The sample at or before the instant (0/1 flags must stay 0 or 1).
    Hold,
    /// Anti-alias filtered, then interpolated.
    Signal,
}

fn treatment(name: &str) -> Treatment {
    match Column::parse(name) {
        Some(Column::Time) => Treatment::Time,
        Some(Column::Azimuth) => Treatment::Azimuth,
        Some(Column::Valid { .. }) => Treatment::Hold,
        _ => Treatment::Signal,
    }
}

/// The 3-point Lagrange weights of the samples `n − 2, n − 1, n` at `u` sample intervals from
/// sample `n` (`−1 < u ≤ 0`) — the interpolation of the measurement chain (docs/model.md §2.1).
pub(crate) fn lagrange3(u: f64) -> [f64; 3] {
    [
        0.5 * u * (u + 1.0),
        -u * (u + 2.0),
        0.5 * (u + 1.0) * (u + 2.0),
    ]
}

/// `x` read at `p` samples from its start (`0 ≤ p ≤ len − 1`): the sample itself on a sample,
/// else the 3-point Lagrange value through the two samples before `⌈p⌉` and `⌈p⌉` itself (the
/// straight line between the first two samples).
fn interpolate(x: &[f64], p: f64) -> f64 {
    let n = (p - 1e-9).ceil().max(0.0) as usize;
    let u = p - n as f64;
    if u.abs() <= 1e-9 {
        x[n]
    } else if n < 2 {
        x[n] * (1.0 + u) - x[n - 1] * u
    } else {
        let w = lagrange3(u);
        w[0] * x[n - 2] + w[1] * x[n - 1] + w[2] * x[n]
    }
}

impl ResampleSpec {
    /// The checked cut-off, Hz, for a record at `source_rate` Hz.
    fn check(&self, source_rate: f64) -> Result<f64, SpectralError> {
        let field = |field, value: f64, expected: String| SpectralError::Field {
            field,
            value: format_number(value),
            expected,
        };
        if !(self.rate_hz > 0.0 && self.rate_hz < source_rate) {
            let expected = format!(
                "Hz must be > 0 and below the record's {} Hz",
                format_number(source_rate)
            );
            return Err(field("rate", self.rate_hz, expected));
        }
        if !(1..=MAX_ORDER).contains(&self.order) {
            let expected = format!("must be between 1 and {MAX_ORDER}");
            return Err(field("order", self.order as f64, expected));
        }
        let cutoff = self
            .cutoff_hz
            .unwrap_or(DEFAULT_CUTOFF_FRACTION * self.rate_hz);
        if !(cutoff > 0.0 && cutoff < 0.5 * source_rate) {
            let expected = format!(
                "Hz must be > 0 and below the record's Nyquist frequency {} Hz",
                format_number(0.5 * source_rate)
            );
            return Err(field("cutoff", cutoff, expected));
        }
        Ok(cutoff)
    }

    /// Resample `record` (uniform `time_s`) to [`ResampleSpec::rate_hz`].
    ///
    /// # Errors
    /// [`SpectralError::Field`] for a rate not below the record's, an order outside
    /// 1..=[`MAX_ORDER`] or a cut-off not below the record's Nyquist frequency;
    /// [`SpectralError::Record`] without a uniform `time_s`; [`SpectralError::NotFiniteColumn`]
    /// for a NaN or infinite sample (a lost frame): the filter would spread it over the whole
    /// column, so fill or cut the record first.
    pub fn run(&self, record: &Record) -> Result<Resampled, SpectralError> {
        let ts = record.sample_time().map_err(SpectralError::Record)?;
        let source_rate = 1.0 / ts;
        let cutoff = self.check(source_rate)?;
        for s in record.series() {
            if let Some((row, value)) = super::first_non_finite(&s.values) {
                let column = s.name.clone();
                return Err(SpectralError::NotFiniteColumn { column, row, value });
            }
        }
        let time = record
            .quantity(Column::Time)
            .map_err(SpectralError::Record)?;
        let (t0, rows) = (time[0], record.rows());
        let span = (rows - 1) as f64 * ts;
        let rows_out = (span * self.rate_hz * (1.0 + 1e-12)).floor() as usize + 1;
        let positions: Vec<f64> = (0..rows_out)
            .map(|m| (m as f64 / self.rate_hz / ts).min((rows - 1) as f64))
            .collect();
        let filter = Butterworth::lowpass(self.order, cutoff, source_rate);
        let (mut unfiltered, mut held) = (Vec::new(), Vec::new());
        let mut series = Vec::with_capacity(record.series().len());
        for s in record.series() {
            let values: Vec<f64> = match treatment(&s.name) {
                Treatment::Time => (0..rows_out)
                    .map(|m| t0 + m as f64 / self.rate_hz)
                    .collect(),
                Treatment::Azimuth => {
                    unfiltered.push(s.name.clone());
                    let psi = super::unwrap_azimuth(&s.values);
                    let tau = std::f64::consts::TAU;
                    (positions.iter())
                        .map(|&p| interpolate(&psi, p).rem_euclid(tau))
                        .collect()
                }
                Treatment::Hold => {
                    held.push(s.name.clone());
                    let at = |p: f64| s.values[(p + 1e-9).floor() as usize];
                    positions.iter().map(|&p| at(p)).collect()
                }
                Treatment::Signal => {
                    let filtered = filter.forward_backward(&s.values);
                    (positions.iter())
                        .map(|&p| interpolate(&filtered, p))
                        .collect()
                }
            };
            series.push(Series {
                name: s.name.clone(),
                unit: s.unit.clone(),
                values,
            });
        }
        let mut out = Record::new(series).map_err(SpectralError::Record)?;
        out.metadata = record.metadata.clone();
        let at_nyquist = filter.magnitude(0.5 * self.rate_hz).powi(2);
        let report = ResampleReport {
            source_rate_hz: source_rate,
            rate_hz: self.rate_hz,
            cutoff_hz: cutoff,
            order: self.order,
            rows_in: rows,
            rows_out,
            nyquist_attenuation_db: -20.0 * at_nyquist.log10(),
            unfiltered,
            held,
        };
        Ok(Resampled {
            record: out,
            report,
        })
    }
}
