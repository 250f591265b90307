//! Impact-test processing: per-hit checks, windows, averaged FRFs, peaks, shapes and fits
//! (docs/model.md §7 and §1.4). See the module documentation for the method.

use num_complex::Complex64;

use super::ModalTestError;
use crate::blade::{fit_shape, FitOptions, ShapeFit};
use crate::spectral::{CrossSpectra, Detrend, Scaling, WelchSpec, Window};

/// One hammer hit: force and response sampled together at an impact station.
#[derive(Debug, Clone, PartialEq)]
pub struct HitRecord {
    /// Impact station, span fraction `ξ` in `[0, 1]` (docs/model.md §0).
    pub station: f64,
    /// The user's label of the hit (for reports only).
    pub label: usize,
    /// Hammer force, N.
    pub force: Vec<f64>,
    /// Accelerometer response, m/s².
    pub response: Vec<f64>,
}

/// Processing options of [`process_impact_test`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactOptions {
    /// Sampling frequency, Hz (> 0).
    pub sample_rate: f64,
    /// Force window: seconds kept after the pulse onset (> 0).
    pub force_window: f64,
    /// Exponential window time constant `τ`, s (> 0); `exp(−t/τ)` on the response.
    pub exp_window: f64,
    /// Number of modes to find (≥ 1).
    pub modes: usize,
    /// Double-hit level as a fraction of the peak force (in (0, 1); default 0.1).
    pub double_hit_fraction: f64,
    /// Force channel full scale, N; `None` detects clipping by flat tops.
    pub force_full_scale: Option<f64>,
    /// Response channel full scale, m/s²; `None` detects clipping by flat tops.
    pub response_full_scale: Option<f64>,
    /// Zero-padding factor of the FFT (≥ 1; default 4), for finer peak bins.
    pub padding: usize,
    /// Lowest frequency searched for peaks, Hz (default 0).
    pub min_frequency: f64,
    /// Highest frequency searched for peaks, Hz (default: no limit but the force band).
    pub max_frequency: Option<f64>,
    /// Options of the polynomial shape fit (F-test, docs/model.md §1.4).
    pub fit: FitOptions,
}

impl ImpactOptions {
    /// Defaults at `sample_rate` Hz: 0.05 s force window, 0.5 s exponential window, 2 modes,
    /// double-hit fraction 0.1, no full scales, padding 4, the thesis's F-test.
    pub fn new(sample_rate: f64) -> Self {
        ImpactOptions {
            sample_rate,
            force_window: 0.05,
            exp_window: 0.5,
            modes: 2,
            double_hit_fraction: 0.1,
            force_full_scale: None,
            response_full_scale: None,
            padding: 4,
            min_frequency: 0.0,
            max_frequency: None,
            fit: FitOptions::default(),
        }
    }
}

/// The default exponential-window time constant of a test: a quarter of the record length
/// `τ = N/(4 fs)` of the first hit (the window ends at `e⁻⁴`), s; the smallest positive number
/// for no hits, so that the options stay valid and the empty test is refused by
/// [`process_impact_test`] itself.
pub fn default_exp_window(hits: &[HitRecord], sample_rate: f64) -> f64 {
    let n = hits.first().map_or(0, |h| h.force.len());
    (n as f64 / sample_rate / 4.0).max(f64::MIN_POSITIVE)
}

/// The checks of one hit.
#[derive(Debug, Clone, PartialEq)]
pub struct HitCheck {
    /// Hit number, from 1 in input order.
    pub hit: usize,
    /// The user's label.
    pub label: usize,
    /// Station `ξ`.
    pub station: f64,
    /// Peak force `max|F|`, N.
    pub peak_force: f64,
    /// Time of the second pulse's start (s from the record start) if a double hit.
    pub double_hit: Option<f64>,
    /// Overloaded channels with their number of samples at full scale (or in the flat top).
    pub overload: Vec<(String, usize)>,
    /// Offset removed from the force before the spectra, N ([`baseline`]; 0 for a hit left out).
    pub force_offset: f64,
    /// Offset removed from the response before the spectra, in its unit ([`baseline`]).
    pub response_offset: f64,
}

/// Pre-trigger samples (before the pulse onset) needed to measure a channel's offset.
pub const BASELINE_SAMPLES: usize = 8;

/// The offset of a channel, removed before windowing so that a sensor's DC level does not
/// become a 0 Hz "response" (docs/model.md §7.4): the mean of the pre-trigger samples
/// `x[..onset]` when there are at least [`BASELINE_SAMPLES`]; otherwise the record's mean if
/// `whole_record` (a response, whose free decay averages out), else 0 (a force pulse, whose mean
/// is the impulse).
pub fn baseline(x: &[f64], onset: usize, whole_record: bool) -> f64 {
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    if onset >= BASELINE_SAMPLES {
        mean(&x[..onset.min(x.len())])
    } else if whole_record {
        mean(x)
    } else {
        0.0
    }
}

impl HitCheck {
    /// Whether the hit enters the average.
    pub fn used(&self) -> bool {
        self.double_hit.is_none() && self.overload.is_empty() && self.peak_force > 0.0
    }

    /// Why the hit was left out, or `None`.
    pub fn reason(&self) -> Option<String> {
        let mut r = Vec::new();
        if let Some(t) = self.double_hit {
            r.push(format!("double hit (second pulse at {t:.4} s)"));
        }
        for (c, n) in &self.overload {
            r.push(format!("overload on {c} ({n} samples)"));
        }
        if !(self.peak_force > 0.0) {
            r.push("no force pulse".into());
        }
        (!r.is_empty()).then(|| r.join("; "))
    }
}

/// Averaged FRFs at one station.
#[derive(Debug, Clone, PartialEq)]
pub struct StationFrf {
    /// Station `ξ`.
    pub station: f64,
    /// Number of hits averaged.
    pub hits_used: usize,
    /// `H1 = ΣF*Y/ΣF*F`, (m/s²)/N, at [`ModalTestResult::frequencies`].
    pub h1: Vec<Complex64>,
    /// `H2 = ΣY*Y/ΣY*F`, (m/s²)/N.
    pub h2: Vec<Complex64>,
    /// Coherence `|ΣF*Y|²/(ΣF*F ΣY*Y)` (1 for a single hit).
    pub coherence: Vec<f64>,
}

/// One identified mode.
#[derive(Debug, Clone, PartialEq)]
pub struct TestMode {
    /// Natural frequency, Hz (peak of `Σ|H1|`, parabolic refinement).
    pub frequency: f64,
    /// Damping ratio by half-power bandwidth less the exponential window's share, if both
    /// half-power points were found.
    pub damping_ratio: Option<f64>,
    /// Shape at the stations (ascending `ξ`), normalised to 1 at the largest `ξ`.
    pub shape: Vec<f64>,
    /// Phase of `H1` at each station at the resonance, degrees.
    pub phase_deg: Vec<f64>,
    /// Polynomial fit of the shape with the F-test (docs/model.md §1.4).
    pub fit: ShapeFit,
}

/// Everything [`process_impact_test`] finds.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalTestResult {
    /// The checks of every hit, in input order.
    pub hits: Vec<HitCheck>,
    /// FFT bin frequencies, Hz.
    pub frequencies: Vec<f64>,
    /// Averaged FRFs per station, ascending `ξ`.
    pub stations: Vec<StationFrf>,
    /// The modes, ascending frequency.
    pub modes: Vec<TestMode>,
    /// Upper end of the band searched for peaks, Hz: the first frequency where the summed
    /// force autospectrum falls 20 dB below its maximum (the hammer no longer excites the
    /// structure there), or `max_frequency` if lower.
    pub force_band: f64,
}

impl ModalTestResult {
    /// The station span fractions, ascending.
    pub fn station_xi(&self) -> Vec<f64> {
        self.stations.iter().map(|s| s.station).collect()
    }
}

fn option_error(field: &'static str, value: impl ToString, expected: &str) -> ModalTestError {
    ModalTestError::Option {
        field,
        value: value.to_string(),
        expected: expected.into(),
    }
}

/// `v` as written by `{}`, or in exponent form when it is large (1e300 rather than 301 digits).
fn readable(v: f64) -> String {
    if v.abs() >= 1e15 {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

fn check_options(o: &ImpactOptions) -> Result<(), ModalTestError> {
    let positive = |field, v: f64, unit: &str| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(option_error(
                field,
                format!("{v}{unit}"),
                "must be finite and positive",
            ))
        }
    };
    positive("sample_rate", o.sample_rate, " Hz")?;
    positive("force_window", o.force_window, " s")?;
    positive("exp_window", o.exp_window, " s")?;
    if o.modes == 0 {
        return Err(option_error("modes", 0, "must be at least 1"));
    }
    if !(o.double_hit_fraction > 0.0 && o.double_hit_fraction < 1.0) {
        return Err(option_error(
            "double_hit_fraction",
            o.double_hit_fraction,
            "must be between 0 and 1 (exclusive)",
        ));
    }
    for (field, fs) in [
        ("force_full_scale", o.force_full_scale),
        ("response_full_scale", o.response_full_scale),
    ] {
        if let Some(v) = fs {
            positive(field, v, "")?;
        }
    }
    if o.padding == 0 || o.padding > 64 {
        return Err(option_error(
            "padding",
            o.padding,
            "must be between 1 and 64",
        ));
    }
    if !(o.min_frequency >= 0.0 && o.min_frequency.is_finite()) {
        return Err(option_error(
            "min_frequency",
            format!("{} Hz", o.min_frequency),
            "must be finite and ≥ 0",
        ));
    }
    if let Some(f) = o.max_frequency {
        if !(f.is_finite() && f > o.min_frequency) {
            return Err(option_error(
                "max_frequency",
                format!("{f} Hz"),
                &format!(
                    "must be finite and above min_frequency = {} Hz",
                    o.min_frequency
                ),
            ));
        }
    }
    o.fit.check()?;
    Ok(())
}

fn check_records(hits: &[HitRecord]) -> Result<usize, ModalTestError> {
    let first = hits.first().ok_or(ModalTestError::NoHits)?;
    let n = first.force.len();
    for (k, h) in hits.iter().enumerate() {
        let hit = k + 1;
        if !(0.0..=1.0).contains(&h.station) {
            return Err(ModalTestError::Station {
                hit,
                station: h.station,
            });
        }
        let record = |reason: String| ModalTestError::Record {
            hit,
            station: h.station,
            reason,
        };
        if h.force.len() != h.response.len() {
            return Err(record(format!(
                "force has {} samples but response has {}: they must be sampled together",
                h.force.len(),
                h.response.len()
            )));
        }
        if h.force.len() != n {
            return Err(record(format!(
                "{} samples but hit 1 has {n}: every record must have the same length",
                h.force.len()
            )));
        }
        if n < 4 {
            return Err(record(format!(
                "{n} samples is too few: at least 4 are needed"
            )));
        }
        for (channel, x) in [("force", &h.force), ("response", &h.response)] {
            if let Some((i, v)) = crate::spectral::first_non_finite(x) {
                return Err(record(format!(
                    "{channel} sample {} is {v}: records must be finite",
                    i + 1
                )));
            }
        }
    }
    Ok(n)
}

fn peak_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Start sample of a second force pulse, if any (hysteresis: a pulse starts above
/// `fraction · peak` and ends below half of that).
fn double_hit(force: &[f64], fraction: f64) -> Option<usize> {
    let peak = peak_abs(force);
    let (hi, lo) = (fraction * peak, 0.5 * fraction * peak);
    let mut in_pulse = false;
    let mut pulses = 0;
    for (i, v) in force.iter().enumerate() {
        let a = v.abs();
        if !in_pulse && a > hi {
            in_pulse = true;
            pulses += 1;
            if pulses == 2 {
                return Some(i);
            }
        } else if in_pulse && a < lo {
            in_pulse = false;
        }
    }
    None
}

/// Samples at full scale, or the length of the longest flat top at `max|x|` if ≥ 3.
fn overload(x: &[f64], full_scale: Option<f64>) -> usize {
    match full_scale {
        Some(fs) => x.iter().filter(|v| v.abs() >= fs).count(),
        None => {
            let peak = peak_abs(x);
            if !(peak > 0.0) {
                return 0;
            }
            let (mut run, mut longest) = (0usize, 0usize);
            for v in x {
                #[allow(clippy::float_cmp)]
                let at = v.abs() == peak;
                run = if at { run + 1 } else { 0 };
                longest = longest.max(run);
            }
            if longest >= 3 {
                longest
            } else {
                0
            }
        }
    }
}

/// Process an impact test (docs/model.md §7): check every hit, window, average the FRFs per
/// station over the usable hits, find `options.modes` natural frequencies, extract and fit the
/// mode shapes. See the [module documentation](super) for the method.
///
/// # Errors
/// [`ModalTestError::NoHits`] without records; [`ModalTestError::Station`] for a station
/// outside `[0, 1]`; [`ModalTestError::Record`] for a force and response of different lengths,
/// records of different lengths, fewer than 4 samples or a non-finite sample;
/// [`ModalTestError::Option`] for options out of range (a force window longer than the record,
/// `max_frequency` not above `min_frequency`, shape-fit powers outside
/// [`FitOptions::check`]); [`ModalTestError::Insufficient`] when a
/// station has no usable hit, there are fewer than 3 stations, fewer peaks than modes, or the
/// largest-`ξ` station does not move in a mode; [`ModalTestError::Fit`] if a fit fails.
pub fn process_impact_test(
    hits: &[HitRecord],
    options: &ImpactOptions,
) -> Result<ModalTestResult, ModalTestError> {
    check_options(options)?;
    let n = check_records(hits)?;
    let fs = options.sample_rate;
    let record = n as f64 / fs;
    if options.force_window > record {
        return Err(option_error(
            "force_window",
            format!("{} s", readable(options.force_window)),
            &format!("must be shorter than the record ({record} s, {n} samples)"),
        ));
    }
    let nfft = n * options.padding;
    let mut spec = WelchSpec::new(fs, nfft);
    spec.noverlap = Some(0);
    spec.window = Window::Boxcar;
    spec.detrend = Detrend::None;
    spec.scaling = Scaling::Spectrum;
    let mut plan = spec.plan()?;
    let exp = Window::Exponential {
        tau: options.exp_window * fs,
    }
    .coefficients(n);
    let force_width = (options.force_window * fs).round() as usize;

    let mut checks = Vec::with_capacity(hits.len());
    // Stations in ascending order with their summed spectra.
    let mut sums: Vec<(f64, Option<CrossSpectra>, usize)> = Vec::new();
    let mut u = vec![0.0; nfft];
    let mut y = vec![0.0; nfft];
    for (k, h) in hits.iter().enumerate() {
        let peak = peak_abs(&h.force);
        let mut overloads = Vec::new();
        for (name, x, full) in [
            ("force", &h.force, options.force_full_scale),
            ("response", &h.response, options.response_full_scale),
        ] {
            let c = overload(x, full);
            if c > 0 {
                overloads.push((name.to_string(), c));
            }
        }
        let mut check = HitCheck {
            hit: k + 1,
            label: h.label,
            station: h.station,
            peak_force: peak,
            double_hit: double_hit(&h.force, options.double_hit_fraction).map(|i| i as f64 / fs),
            overload: overloads,
            force_offset: 0.0,
            response_offset: 0.0,
        };
        let slot = match sums
            .iter()
            .position(|s| s.0.to_bits() == h.station.to_bits())
        {
            Some(i) => i,
            None => {
                sums.push((h.station, None, 0));
                sums.len() - 1
            }
        };
        if check.used() {
            let onset = h
                .force
                .iter()
                .position(|v| v.abs() >= 0.05 * peak)
                .unwrap_or(0);
            check.force_offset = baseline(&h.force, onset, false);
            check.response_offset = baseline(&h.response, onset, true);
            let force_window = Window::Force {
                width: onset.saturating_add(force_width),
            }
            .coefficients(n);
            for i in 0..n {
                u[i] = (h.force[i] - check.force_offset) * force_window[i];
                y[i] = (h.response[i] - check.response_offset) * exp[i];
            }
            let cs = plan.cross_spectra_to_sum(&u, &y)?;
            let entry = &mut sums[slot];
            entry.2 += 1;
            match &mut entry.1 {
                None => entry.1 = Some(cs),
                Some(acc) => {
                    for j in 0..acc.guu.len() {
                        acc.guu[j] += cs.guu[j];
                        acc.gyy[j] += cs.gyy[j];
                        acc.guy[j] += cs.guy[j];
                    }
                    acc.segments += cs.segments;
                }
            }
        }
        checks.push(check);
    }
    sums.sort_by(|a, b| a.0.total_cmp(&b.0));
    let frequencies = plan.frequencies();
    let mut total_guu = vec![0.0; frequencies.len()];
    for (_, cs, _) in &sums {
        if let Some(cs) = cs {
            for (t, g) in total_guu.iter_mut().zip(&cs.guu) {
                *t += g;
            }
        }
    }
    let guu_max = total_guu.iter().fold(0.0, |m: f64, v| m.max(*v));
    let band_end = total_guu
        .iter()
        .position(|&g| g < 0.01 * guu_max)
        .unwrap_or(frequencies.len());
    let mut force_band = frequencies[band_end.min(frequencies.len() - 1)];
    if let Some(fmax) = options.max_frequency {
        force_band = force_band.min(fmax);
    }
    let mut stations = Vec::with_capacity(sums.len());
    for (xi, cs, used) in sums {
        let cs = cs.ok_or_else(|| {
            ModalTestError::Insufficient(format!(
                "station ξ = {xi} has no usable hit (every hit there was flagged)"
            ))
        })?;
        stations.push(StationFrf {
            station: xi,
            hits_used: used,
            h1: cs.h1(),
            h2: cs.h2(),
            coherence: cs.coherence(),
        });
    }
    if stations.len() < 3 {
        return Err(ModalTestError::Insufficient(format!(
            "{} impact station(s): at least 3 are needed to fit mode shapes",
            stations.len()
        )));
    }
    let modes = find_modes(&frequencies, &stations, options, force_band)?;
    Ok(ModalTestResult {
        hits: checks,
        frequencies,
        stations,
        modes,
        force_band,
    })
}

fn find_modes(
    f: &[f64],
    stations: &[StationFrf],
    options: &ImpactOptions,
    force_band: f64,
) -> Result<Vec<TestMode>, ModalTestError> {
    let m = f.len();
    let sum: Vec<f64> = (0..m)
        .map(|j| {
            stations
                .iter()
                .map(|s| {
                    let v = s.h1[j].norm();
                    if v.is_finite() {
                        v
                    } else {
                        0.0
                    }
                })
                .sum()
        })
        .collect();
    let maxima: Vec<usize> = (1..m.saturating_sub(1))
        .filter(|&j| {
            f[j] >= options.min_frequency
                && f[j] < force_band
                && sum[j] > sum[j - 1]
                && sum[j] >= sum[j + 1]
        })
        .collect();
    // A maximum is a mode only if it is a resonance: the summed magnitude falls to half power
    // (peak/√2) on both sides before rising above the peak again (module docs). Noise ripples
    // and leakage side lobes do not.
    let mut peaks: Vec<usize> = maxima
        .iter()
        .copied()
        .filter(|&j| half_power(f, &sum, j, sum[j]).is_some())
        .collect();
    if peaks.len() < options.modes {
        return Err(ModalTestError::Insufficient(format!(
            "modes = {} asked for, but {} resonance(s) in the averaged FRF magnitude between {} \
             and {force_band:.3} Hz (of {} local maxima, those falling to half power on both \
             sides)",
            options.modes,
            peaks.len(),
            options.min_frequency,
            maxima.len()
        )));
    }
    peaks.sort_by(|&a, &b| sum[b].total_cmp(&sum[a]));
    peaks.truncate(options.modes);
    peaks.sort_unstable();
    let df = f[1] - f[0];
    let tip = stations.len() - 1;
    let xi: Vec<f64> = stations.iter().map(|s| s.station).collect();
    let mut modes = Vec::with_capacity(peaks.len());
    for (r, &j) in peaks.iter().enumerate() {
        let (a, b, c) = (sum[j - 1], sum[j], sum[j + 1]);
        let denom = a - 2.0 * b + c;
        let delta = if denom < 0.0 {
            (0.5 * (a - c) / denom).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        let fr = f[j] + delta * df;
        let peak_value = b - 0.25 * (a - c) * delta;
        let damping = half_power(f, &sum, j, peak_value).map(|(lo, hi)| {
            (hi - lo) / (2.0 * fr) - 1.0 / (options.exp_window * 2.0 * std::f64::consts::PI * fr)
        });
        // Linear interpolation of H1 at the refined frequency.
        let (j0, t) = if delta >= 0.0 {
            (j, delta)
        } else {
            (j - 1, 1.0 + delta)
        };
        let h: Vec<Complex64> = stations
            .iter()
            .map(|s| s.h1[j0] * (1.0 - t) + s.h1[j0 + 1] * t)
            .collect();
        let reference = h[tip].im;
        if !(reference.abs() > 0.0) || !reference.is_finite() {
            return Err(ModalTestError::Insufficient(format!(
                "mode {} at {fr:.4} Hz: the largest-ξ station (ξ = {}) has no quadrature \
                 response, so the shape cannot be normalised to it",
                r + 1,
                xi[tip]
            )));
        }
        let shape: Vec<f64> = h.iter().map(|v| v.im / reference).collect();
        let phase_deg = h.iter().map(|v| v.arg().to_degrees()).collect();
        let fit = fit_shape(&xi, &shape, &options.fit)?;
        modes.push(TestMode {
            frequency: fr,
            damping_ratio: damping,
            shape,
            phase_deg,
            fit,
        });
    }
    Ok(modes)
}

/// Frequencies where `sum` falls to `peak/√2` on either side of bin `j`, linearly interpolated.
fn half_power(f: &[f64], sum: &[f64], j: usize, peak: f64) -> Option<(f64, f64)> {
    let level = peak / std::f64::consts::SQRT_2;
    let cross = |k0: usize, k1: usize| {
        let (a, b) = (sum[k0], sum[k1]);
        f[k0] + (level - a) / (b - a) * (f[k1] - f[k0])
    };
    let mut lo = None;
    let mut k = j;
    while k > 0 {
        if sum[k - 1] < level {
            lo = Some(cross(k - 1, k));
            break;
        }
        if sum[k - 1] > sum[k] {
            break;
        }
        k -= 1;
    }
    let mut hi = None;
    let mut k = j;
    while k + 1 < sum.len() {
        if sum[k + 1] < level {
            hi = Some(cross(k, k + 1));
            break;
        }
        if sum[k + 1] > sum[k] {
            break;
        }
        k += 1;
    }
    Some((lo?, hi?))
}

/// The modes as `[[blade.shape]]` entries of a modal blade configuration (docs/model.md §1.1 and
/// §1.4): `coefficients`, `first_power` and `nonrotating_frequency` as a string in Hz. The
/// Southwell coefficient is left to the Rayleigh quotient of the shape (add `southwell = …` to
/// override).
pub fn blade_shape_toml(result: &ModalTestResult) -> String {
    let mut s = String::from(
        "# Mode shapes from an impact test (rotorstate modal-test), polynomials in the span\n\
         # fraction ξ from the point of fixity, normalised to η = 1 at the outermost station.\n",
    );
    for (r, m) in result.modes.iter().enumerate() {
        let c: Vec<String> = m
            .fit
            .coefficients
            .iter()
            .map(|c| format!("{c:.6}"))
            .collect();
        let last = m
            .fit
            .powers
            .last()
            .copied()
            .unwrap_or(m.fit.fit_first_power());
        s.push_str(&format!(
            "\n[[blade.shape]]\n# mode {}: F-test order {}{}\ncoefficients = [{}]   # powers {}..{}\nfirst_power = {}\nnonrotating_frequency = \"{:.4} Hz\"\n",
            r + 1,
            m.fit.order,
            m.damping_ratio
                .map(|z| format!(", damping ratio {z:.4}"))
                .unwrap_or_default(),
            c.join(", "),
            m.fit.fit_first_power(),
            last,
            m.fit.fit_first_power(),
            m.frequency
        ));
    }
    s
}

trait FirstPower {
    fn fit_first_power(&self) -> i32;
}

impl FirstPower for ShapeFit {
    fn fit_first_power(&self) -> i32 {
        self.powers.first().copied().unwrap_or(2)
    }
}
