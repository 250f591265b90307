//! §VII: ARX(4,2) and Box–Jenkins(2,2,4,4) identified from the flapping the K = 2 inverse filter
//! estimates, in hover with a multiharmonic collective input, at three noise levels (Tables 2–3).
//! The experiment itself ([`IdentCase`]) is shared with §VIII.

use serde::Serialize;

use super::{
    design_inverse, radii, run_setup, ANTI_ALIAS_HZ, APPROXIMATE_SHAPE_POWERS,
    BJ_TRANSIENT_SAMPLES, HARMONICS, IDENT_RATE, ROOT_STATION, TIP_STATION,
};
use crate::blade::{approximate_modes, BladeModes};
use crate::estimate::{estimate_batch, Estimator};
use crate::ident::{arx, pem, ArxOrders, FitReport, IoData, PemOptions, PemOrders, PolyModel};
use crate::record::Derivative;
use crate::rotor::pitch::schroeder_phases;
use crate::rotor::{PitchInput, PitchSignal, PitchTarget};
use crate::scenario::Setup;
use crate::sim::measurement::record_through_chain;
use crate::sim::MeasurementSpec;
use crate::study::common::{
    detrend, rms_diff, simulate, study_record, variance, StudyRecord, ARX_SIMULATED, BJ_SIMULATED,
    IDENT_COLUMNS,
};
use crate::study::{Stage, StudyError, StudyOptions};

/// One identified model (a row of Tables 2–4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IdentRow {
    /// Case key: `A`, `B`, `C`, `C_bj`, `A1_station_0.01R`, …
    pub case: String,
    /// `ARX(4,2)` or `BJ(2,2,4,4)`.
    pub model: String,
    /// Accelerometer SNR, dB (`None`: noise-free).
    pub snr_db: Option<f64>,
    /// `a_1..a_na` (ARX).
    pub a: Vec<f64>,
    /// `b_1..b_nb`.
    pub b: Vec<f64>,
    /// `c_1..` (BJ).
    pub c: Vec<f64>,
    /// `d_1..` (BJ).
    pub d: Vec<f64>,
    /// `f_1..` (BJ).
    pub f: Vec<f64>,
    /// Final prediction error, rad².
    pub fpe: f64,
    /// `Cov[ŷ − y]`: the model's simulated output against the true flapping recorded through the
    /// same anti-alias filter and resampler (the paper's column), rad². It includes the
    /// estimator's own approximation error, which is the same for every model and noise level.
    pub error_covariance: f64,
    /// `Cov[ŷ − y₀]`: against the flapping the filter estimates from the same run's noise-free
    /// accelerations, rad² — the error the identification makes because of the noise.
    pub error_covariance_noise_free_estimate: f64,
    /// Simulation fit against the estimated flapping, %.
    pub fit_simulation_percent: Option<f64>,
    /// RMS of the K = 2 filter's flapping estimate against the truth, rad.
    pub flap_rms_error: f64,
}

/// §VII: ARX and Box–Jenkins from estimated flapping.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Identification {
    /// Sample rate of the identification data, Hz.
    pub sample_rate_hz: f64,
    /// Anti-alias cut-off, Hz.
    pub anti_alias_hz: f64,
    /// Stations of the K = 2 filter, `x/R`.
    pub stations: Vec<f64>,
    /// Achieved `α/Ω` of the K = 2 filter at this rate.
    pub alpha_per_rev: f64,
    /// Multisine components, Hz.
    pub input_frequencies_hz: Vec<f64>,
    /// Multisine component amplitude, rad.
    pub input_amplitude_rad: f64,
    /// Record length used, s.
    pub duration_s: f64,
    /// `Cov[y₀ − y]`: the K = 2 filter's own error on the noise-free accelerations, against the
    /// true flapping recorded the same way, rad² — a floor under every row's `error_covariance`.
    pub estimator_error_covariance: f64,
    /// `‖F_d(e^{jΩT}) D_K(jΩ) − I‖₂` of the K = 2 filter at 1/rev (dimensionless): the complex
    /// error the design rule's magnitude bound leaves where the flapping responds most.
    pub first_harmonic_filter_error: f64,
    /// ARX A, B, C and BJ C.
    pub rows: Vec<IdentRow>,
    /// The verdict (its words are the report's; not a metrics field).
    #[serde(skip)]
    pub verdict: IdentificationVerdict,
}

/// The §VII verdict: reproduced when ARX degrades monotonically with noise (A → B → C, both the
/// error covariance against the noise-free estimate `y₀` and the FPE) and Box–Jenkins does
/// better than ARX at 10 dB on both. Figures in rad².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentificationVerdict {
    /// `arx_degrades && bj_better`.
    pub reproduced: bool,
    /// ARX's `Cov[ŷ − y₀]` and FPE rise from A to B to C.
    pub arx_degrades: bool,
    /// At 10 dB, Box–Jenkins has a smaller `Cov[ŷ − y₀]` and FPE than ARX.
    pub bj_better: bool,
    /// ARX `Cov[ŷ − y₀]` of cases A, B, C.
    pub arx_noise_free_covariance: [f64; 3],
    /// ARX FPE of cases A, B, C.
    pub arx_fpe: [f64; 3],
    /// BJ `Cov[ŷ − y₀]` at 10 dB.
    pub bj_noise_free_covariance: f64,
    /// BJ FPE at 10 dB.
    pub bj_fpe: f64,
    /// `Cov[y₀ − y]`, the filter's floor.
    pub estimator_error_covariance: f64,
    /// The filter's complex error at 1/rev (dimensionless).
    pub first_harmonic_filter_error: f64,
    /// ARX `Cov[ŷ − y]` of case C.
    pub arx_c_error_covariance: f64,
}

impl IdentificationVerdict {
    /// From the rows `A`, `B`, `C`, `C_bj`, the filter's floor `Cov[y₀ − y]` and its 1/rev error.
    fn of(
        rows: &[IdentRow],
        estimator_error_covariance: f64,
        first_harmonic_filter_error: f64,
    ) -> Result<IdentificationVerdict, StudyError> {
        let find = |case: &str| {
            rows.iter()
                .find(|r| r.case == case)
                .ok_or_else(|| StudyError::Setup(format!("identification case {case} missing")))
        };
        let (ra, rb, rc, rbj) = (find("A")?, find("B")?, find("C")?, find("C_bj")?);
        let e0 = |r: &IdentRow| r.error_covariance_noise_free_estimate;
        let arx_degrades = e0(ra) < e0(rb) && e0(rb) < e0(rc) && ra.fpe < rb.fpe && rb.fpe < rc.fpe;
        let bj_better = e0(rbj) < e0(rc) && rbj.fpe < rc.fpe;
        Ok(IdentificationVerdict {
            reproduced: arx_degrades && bj_better,
            arx_degrades,
            bj_better,
            arx_noise_free_covariance: [e0(ra), e0(rb), e0(rc)],
            arx_fpe: [ra.fpe, rb.fpe, rc.fpe],
            bj_noise_free_covariance: e0(rbj),
            bj_fpe: rbj.fpe,
            estimator_error_covariance,
            first_harmonic_filter_error,
            arx_c_error_covariance: rc.error_covariance,
        })
    }
}

/// The noise levels of §VII: case key and accelerometer SNR, dB.
const LEVELS: [(&str, Option<f64>); 3] = [("A", None), ("B", Some(20.0)), ("C", Some(10.0))];

/// Run §VII on `ident` (seed `options.seed + i` for level `i`).
pub(super) fn run(
    ident: &IdentCase<'_>,
    options: &StudyOptions,
    progress: &mut dyn FnMut(Stage, f64),
) -> Result<(Identification, Vec<StudyRecord>), StudyError> {
    progress(Stage::Identification, 0.0);
    let mut rows = Vec::new();
    let mut records = Vec::new();
    let (mut alpha, mut floor, mut first_harmonic) = (f64::NAN, f64::NAN, f64::NAN);
    for (i, (case, snr)) in LEVELS.iter().enumerate() {
        let base = i as f64 / 4.0;
        let data = ident.run(*snr, 0.0, false, options.seed + i as u64, &mut |f| {
            progress(Stage::Identification, base + 0.2 * f)
        })?;
        alpha = data.alpha_per_rev;
        let (row, arx_sim) = data.arx(case)?;
        rows.push(row);
        if *case == "A" {
            floor = data.estimator_error_covariance();
            first_harmonic = data.first_harmonic_error;
            records.push(data.record("identification_A", vec![(ARX_SIMULATED, arx_sim)])?);
        } else if *case == "C" {
            progress(Stage::Identification, 0.8);
            let (row, bj_sim) = data.bj("C_bj")?;
            rows.push(row);
            let models = vec![(ARX_SIMULATED, arx_sim), (BJ_SIMULATED, bj_sim)];
            records.push(data.record("identification_C", models)?);
        }
    }
    let verdict = IdentificationVerdict::of(&rows, floor, first_harmonic)?;
    let identification = Identification {
        sample_rate_hz: IDENT_RATE,
        anti_alias_hz: ANTI_ALIAS_HZ,
        stations: ident.stations.clone(),
        alpha_per_rev: alpha,
        input_frequencies_hz: ident.freqs_hz.clone(),
        input_amplitude_rad: ident.amplitude,
        duration_s: ident.duration,
        estimator_error_covariance: floor,
        first_harmonic_filter_error: first_harmonic,
        rows,
        verdict,
    };
    progress(Stage::Identification, 1.0);
    Ok((identification, records))
}

/// The identification experiment of §VII (hover, multisine on collective, 175 Hz).
pub(super) struct IdentCase<'a> {
    pub setup: &'a Setup,
    pub modes: &'a BladeModes,
    /// Stations of the K = 2 filter, `x/R`.
    pub stations: Vec<f64>,
    /// Multisine components, Hz.
    pub freqs_hz: Vec<f64>,
    /// Multisine component amplitude, rad.
    pub amplitude: f64,
    /// Record length used, s.
    pub duration: f64,
}

/// Identification data, mean removed: the estimated flapping, the pitch, the true flapping as
/// recorded, and the estimate the filter gives on the same run's noise-free accelerations.
pub(super) struct IdentData {
    ts: f64,
    time: Vec<f64>,
    y: Vec<f64>,
    u: Vec<f64>,
    truth: Vec<f64>,
    noise_free_estimate: Vec<f64>,
    snr_db: Option<f64>,
    flap_rms_error: f64,
    first_harmonic_error: f64,
    alpha_per_rev: f64,
}

/// Seconds of the start discarded (multisine and filter transients).
const IDENT_SKIP_S: f64 = 2.0;

impl<'a> IdentCase<'a> {
    /// The paper's experiment: sensors at 10% R and 90% R, the multiharmonic perturbation at
    /// harmonics 1..H of the rotor speed (where the filter's design rule bounds its error),
    /// 1° per component, `duration` s.
    pub fn paper(setup: &'a Setup, modes: &'a BladeModes, duration: f64) -> IdentCase<'a> {
        let omega = setup.rotor.speed();
        IdentCase {
            setup,
            modes,
            stations: vec![ROOT_STATION, TIP_STATION],
            freqs_hz: (1..=HARMONICS)
                .map(|n| n as f64 * omega / std::f64::consts::TAU)
                .collect(),
            amplitude: 1.0f64.to_radians(),
            duration,
        }
    }

    /// The run's setup: multisine collective, accelerometers through the measurement chain
    /// (noise at `snr_db`, anti-alias filter, resampling), stations off by `station_error_m`.
    fn setup(&self, snr_db: Option<f64>, station_error_m: f64, seed: u64) -> Setup {
        let duration = self.duration + IDENT_SKIP_S;
        let mut s = run_setup(self.setup, &self.stations, duration, IDENT_RATE, seed);
        s.simulation.pitch = vec![PitchInput {
            signal: PitchSignal::Multisine {
                amplitude: self.amplitude,
                frequencies: self
                    .freqs_hz
                    .iter()
                    .map(|f| f * std::f64::consts::TAU)
                    .collect(),
                phases: schroeder_phases(self.freqs_hz.len()),
            },
            target: PitchTarget::Collective,
            start: 0.0,
        }];
        s.simulation.measurement = MeasurementSpec {
            snr_db,
            anti_alias: Some((ANTI_ALIAS_HZ, 4)),
            record_rate: Some(self.setup.simulation.rate),
            adc: None,
            station_error: if station_error_m == 0.0 {
                Vec::new()
            } else {
                vec![station_error_m; self.stations.len()]
            },
        };
        s
    }

    /// Simulate one case and estimate its flapping with the K = 2 filter (designed with
    /// approximate shapes if `approximate`).
    pub fn run(
        &self,
        snr_db: Option<f64>,
        station_error_m: f64,
        approximate: bool,
        seed: u64,
        progress: &mut dyn FnMut(f64),
    ) -> Result<IdentData, StudyError> {
        let s = self.setup(snr_db, station_error_m, seed);
        let run = simulate(&s, &mut |f| progress(0.8 * f))?;
        // The truth the model is judged against is the true flapping recorded through the same
        // anti-alias filter and resampler as the accelerometers: the filter's lag (8° at 1/rev,
        // 32° at 4/rev) is in the estimate and in every model identified from it, whatever the
        // noise, and is not an identification error. The pitch is the commanded one, as in the
        // paper. The same trajectory is run raw at the record rate (one record interval longer,
        // so the last output instant is covered), which also gives the noise-free accelerations.
        let fast = self.setup.simulation.rate;
        let mut raw_setup = s.clone();
        raw_setup.simulation.rate = fast;
        raw_setup.simulation.duration = s.simulation.duration + 1.0 / fast;
        raw_setup.simulation.measurement = MeasurementSpec {
            station_error: s.simulation.measurement.station_error.clone(),
            ..MeasurementSpec::default()
        };
        let raw = simulate(&raw_setup, &mut |f| progress(0.8 + 0.2 * f))?;
        let n = run.sink.rows();
        let mut signals = raw.accelerations(self.stations.len());
        signals.push(raw.modal(1, Derivative::Position));
        let refs: Vec<&[f64]> = signals.iter().map(|v| v.as_slice()).collect();
        let mut recorded =
            record_through_chain(&s.simulation.measurement, fast, IDENT_RATE, n, &refs);
        let truth_full = recorded.pop().expect("flapping channel");
        let nominal = if approximate {
            approximate_modes(self.modes, &APPROXIMATE_SHAPE_POWERS, 41)?
        } else {
            self.modes.clone()
        };
        let mut filter =
            design_inverse(2, radii(self.setup, &self.stations), IDENT_RATE, &nominal)?;
        let azimuth = run.azimuth();
        let mut estimate = |acc: &[Vec<f64>]| {
            filter.reset();
            let ch: Vec<&[f64]> = acc.iter().map(|a| a.as_slice()).collect();
            estimate_batch(&mut filter, &ch, &azimuth)
                .position
                .swap_remove(0)
        };
        let y = estimate(&run.accelerations(self.stations.len()));
        let y_clean = estimate(&recorded);
        let skip = (IDENT_SKIP_S * IDENT_RATE) as usize;
        Ok(IdentData {
            ts: 1.0 / IDENT_RATE,
            time: run.time()[skip..].to_vec(),
            flap_rms_error: rms_diff(&y, &truth_full, skip..n),
            y: detrend(&y[skip..]),
            u: detrend(&run.pitch()[skip..]),
            truth: detrend(&truth_full[skip..]),
            noise_free_estimate: detrend(&y_clean[skip..]),
            snr_db,
            first_harmonic_error: filter
                .report()
                .errors
                .first()
                .map_or(f64::NAN, |e| e.discrete_complex_error),
            alpha_per_rev: filter.alpha() / self.modes.rotor_speed,
        })
    }
}

impl IdentData {
    /// `Cov[a − b]`, skipping one second of the model simulation's start from rest.
    fn covariance(&self, a: &[f64], b: &[f64]) -> f64 {
        let w = (1.0 / self.ts) as usize;
        let e: Vec<f64> = a[w..].iter().zip(&b[w..]).map(|(a, b)| a - b).collect();
        variance(&e)
    }

    /// `Cov[y₀ − y]`: the filter's own error on noise-free data (after its start).
    fn estimator_error_covariance(&self) -> f64 {
        self.covariance(&self.noise_free_estimate, &self.truth)
    }

    /// ARX(4,2) by least squares: the row, and the model's output simulated from the pitch.
    pub fn arx(&self, case: &str) -> Result<(IdentRow, Vec<f64>), StudyError> {
        let data = IoData::siso(self.y.clone(), self.u.clone(), self.ts)?;
        let fit = arx(&data, &ArxOrders::siso(4, 2, 1))?;
        self.row(case, "ARX(4,2)", &fit.model, &fit.report)
    }

    /// Box–Jenkins (2,2,4,4) by prediction error, as [`IdentData::arx`].
    fn bj(&self, case: &str) -> Result<(IdentRow, Vec<f64>), StudyError> {
        let data = IoData::siso(self.y.clone(), self.u.clone(), self.ts)?;
        let options = PemOptions {
            transient_samples: BJ_TRANSIENT_SAMPLES,
            ..PemOptions::default()
        };
        let fit = pem(&data, PemOrders::bj(2, 2, 4, 4, 1), options)?;
        self.row(case, "BJ(2,2,4,4)", &fit.model, &fit.report)
    }

    fn row(
        &self,
        case: &str,
        name: &str,
        model: &PolyModel,
        report: &FitReport,
    ) -> Result<(IdentRow, Vec<f64>), StudyError> {
        let sim = model.simulate(&[&self.u])?;
        let row = IdentRow {
            case: case.into(),
            model: name.into(),
            snr_db: self.snr_db,
            a: model.a[1..].to_vec(),
            b: model.b[0].clone(),
            c: model.c[1..].to_vec(),
            d: model.d[1..].to_vec(),
            f: model.f[0][1..].to_vec(),
            fpe: report.fpe,
            error_covariance: self.covariance(&sim, &self.truth),
            error_covariance_noise_free_estimate: self.covariance(&sim, &self.noise_free_estimate),
            fit_simulation_percent: report.fit_simulation_percent,
            flap_rms_error: self.flap_rms_error,
        };
        Ok((row, sim))
    }

    /// The record for the Parquet file and the figures: pitch, true, estimated and noise-free
    /// estimated flapping ([`IDENT_COLUMNS`]), then each model's simulated output `(column, ŷ)`.
    fn record(&self, name: &str, models: Vec<(&str, Vec<f64>)>) -> Result<StudyRecord, StudyError> {
        let [pitch, truth, estimated, noise_free] = IDENT_COLUMNS;
        let mut columns = vec![
            (pitch, self.u.clone()),
            (truth, self.truth.clone()),
            (estimated, self.y.clone()),
            (noise_free, self.noise_free_estimate.clone()),
        ];
        columns.extend(models);
        study_record(name, self.time.clone(), columns)
    }
}
