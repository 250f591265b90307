//! The simulation driver: builds the model from a [`SimulationInput`] (the checked parts of a
//! scenario, `crate::scenario::Setup`), finds the steady start,
//! integrates on the record grid and streams one row per output sample to a [`SampleSink`]
//! (memory stays flat however long the run).
//!
//! **Time steps.** The record grid has step `1/f_rec` (`measurement.record_rate`, default the
//! output rate); each record interval is integrated in `substeps` equal steps, chosen as the
//! fewest that keep `|s| h ≤` [`MAX_OMEGA_H`] for the fastest mode (`|s| = sqrt(ω² + c²)` with its
//! hover damping rate `c`), or given by `simulation.substeps` (an error if too coarse). An
//! output instant between two record instants gets its state by a partial step from the earlier
//! one (exact to the integrator's accuracy) and its accelerations by resampling the filtered
//! record.

use serde::Serialize;

use super::kernel::{Kernel, Lane};
use super::measurement::MeasurementChain;
use super::model::{MassData, Model, Output};
use super::params::SimulationSpec;
use super::periodic::{steady_state, SteadyState};
use super::SimError;
use crate::blade::Blade;
use crate::rotor::{FlightParams, PitchSchedule, PitchSeries, PitchSignal, RotorParams};
use crate::sensor::SensorArray;

/// Largest `|s|·h` allowed for the fastest mode: RK4's relative phase error per cycle is then
/// below `(|s|h)⁴/120 ≈ 7e-5` and its amplitude error per step below `(|s|h)⁶/144 ≈ 5e-6`.
pub const MAX_OMEGA_H: f64 = 0.3;
/// Output rows between two calls of the progress callback.
pub const PROGRESS_EVERY: usize = 4096;
/// Rows the simulator gathers before handing them to the sink in one
/// [`SampleSink::write_rows`] call (128 rows of the 108-column bench layout are 110 kB, which
/// stays in the L2 cache while a column-wise sink takes them apart).
pub const BLOCK_ROWS: usize = 128;

/// What a simulation is built from: the checked parameters of a scenario, borrowed
/// (docs/model.md §5). A `&crate::scenario::Setup` converts into one.
#[derive(Debug, Clone, Copy)]
pub struct SimulationInput<'a> {
    /// Rotor geometry and speed.
    pub rotor: &'a RotorParams,
    /// Air density `ρ`, kg/m³.
    pub air_density: f64,
    /// The blade.
    pub blade: &'a Blade,
    /// Accelerometer stations, radii `x` from the rotation axis, m (may be empty).
    pub sensors: &'a [f64],
    /// Flight condition.
    pub flight: &'a FlightParams,
    /// Run length, rates, integrator, initial condition, pitch inputs, measurement chain.
    pub spec: &'a SimulationSpec,
}

/// Where rows go.
pub trait SampleSink {
    /// Take one row of values, in the order of [`Simulation::columns`].
    fn write_row(&mut self, row: &[f64]) -> Result<(), Box<dyn std::error::Error + Send + Sync>>;

    /// Take several rows of `width` values at once, flattened row-major (`rows.len()` is a
    /// multiple of `width`). By default one [`Self::write_row`] per row; a column-oriented sink
    /// overrides it to copy whole columns.
    fn write_rows(
        &mut self,
        rows: &[f64],
        width: usize,
    ) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        for row in rows.chunks_exact(width) {
            self.write_row(row)?;
        }
        Ok(())
    }

    /// Whether the sink keeps nothing, so that the simulator need not assemble rows for it
    /// (default `false`).
    fn discards(&self) -> bool {
        false
    }
}

/// A sink that discards rows (benchmarks, the first pass of a noisy run).
#[derive(Debug, Default, Clone, Copy)]
pub struct NullSink;

impl SampleSink for NullSink {
    fn write_row(&mut self, _row: &[f64]) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        Ok(())
    }
    fn write_rows(
        &mut self,
        _rows: &[f64],
        _width: usize,
    ) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        Ok(())
    }
    fn discards(&self) -> bool {
        true
    }
}

/// A sink that keeps every row in memory (tests, short runs).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MemorySink {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows, flattened row-major.
    pub data: Vec<f64>,
}

impl MemorySink {
    /// An empty sink for these columns.
    pub fn new(columns: Vec<String>) -> Self {
        MemorySink {
            columns,
            data: Vec::new(),
        }
    }
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.data.len() / self.columns.len().max(1)
    }
    /// One column by name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let w = self.columns.len();
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.data.iter().skip(i).step_by(w).copied().collect())
    }
}

impl SampleSink for MemorySink {
    fn write_row(&mut self, row: &[f64]) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        self.data.extend_from_slice(row);
        Ok(())
    }
    fn write_rows(
        &mut self,
        rows: &[f64],
        _width: usize,
    ) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        self.data.extend_from_slice(rows);
        Ok(())
    }
}

/// What a run did, for the summary screen and the metadata.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// Output rows written.
    pub samples: usize,
    /// Duration, s.
    pub duration_s: f64,
    /// Output rate, Hz.
    pub rate_hz: f64,
    /// Record rate, Hz.
    pub record_rate_hz: f64,
    /// Integration steps per record sample.
    pub substeps: usize,
    /// Integration step, s.
    pub step_s: f64,
    /// Integrator.
    pub integrator: super::Integrator,
    /// Blades.
    pub blades: usize,
    /// Modes per blade.
    pub modes: usize,
    /// Sensors per blade.
    pub sensors: usize,
    /// Rotating frequencies per rev, `ω_j/Ω`.
    pub frequencies_per_rev: Vec<f64>,
    /// Uniform inflow ratio `λ`.
    pub inflow_ratio: f64,
    /// Pilot controls `(θ_0, θ_1c, θ_1s)`, rad.
    pub controls_rad: [f64; 3],
    /// Thrust coefficient of the steady periodic response.
    pub thrust_coefficient: f64,
    /// Peak `|q_j|` over blades and time, per mode (units of q).
    pub peak_q: Vec<f64>,
    /// Noise standard deviation per channel (blade-major), m/s²; empty without noise.
    pub noise_std_mps2: Vec<f64>,
    /// SNR achieved per channel, dB; empty without noise.
    pub achieved_snr_db: Vec<f64>,
    /// Saturated ADC samples over all channels.
    pub saturated_samples: u64,
    /// Neglected inertial coupling between modes (see [`Model::mass_coupling`]).
    pub mass_coupling: f64,
    /// True sensor radii (nominal plus error), m.
    pub true_stations_m: Vec<f64>,
    /// Seed.
    pub seed: u64,
}

impl RunSummary {
    /// The lowest and highest SNR achieved over the channels, dB; `None` without noise.
    pub fn achieved_snr_range_db(&self) -> Option<(f64, f64)> {
        if self.achieved_snr_db.is_empty() {
            return None;
        }
        let lo = self
            .achieved_snr_db
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let hi = self
            .achieved_snr_db
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        Some((lo, hi))
    }
}

/// A simulation ready to run.
#[derive(Debug, Clone)]
pub struct Simulation {
    model: Model,
    spec: SimulationSpec,
    schedule: PitchSchedule,
    steady: SteadyState,
    sensors: Option<SensorArray>,
    kernel: Kernel,
    substeps: usize,
    record_rate: f64,
    start: Vec<f64>,
    chain: MeasurementChain,
    // Scratch, allocated once.
    x: Vec<Lane>,
    x_prev: Vec<Lane>,
    x_part: Vec<Lane>,
    out: Output,
    out_part: Output,
    raw: Vec<f64>,
    clean: Vec<f64>,
    measured: Vec<f64>,
    /// Rows waiting for the sink, row-major, at most [`BLOCK_ROWS`].
    block: Vec<f64>,
    width: usize,
    peak: Vec<f64>,
}

impl Simulation {
    /// Build the simulation of a checked configuration (a `&Setup`, or its parts): modes at
    /// the rotor speed, the model, the steady start (inflow, trim, periodic response), the true
    /// sensors and the chain.
    pub fn new<'a>(input: impl Into<SimulationInput<'a>>) -> Result<Simulation, SimError> {
        let setup: SimulationInput<'a> = input.into();
        let spec = setup.spec.clone();
        let rotor = setup.rotor;
        let modes = setup.blade.modes_at(rotor.speed())?;
        let blade = setup.blade;
        let m_of = |r: f64| blade.mass_per_length(r);
        let model = Model::new(
            rotor.blades(),
            &modes,
            MassData {
                mass_per_length: &m_of,
                tip_mass: blade.tip_mass(),
            },
            setup.air_density,
            rotor.chord(),
            rotor.lift_slope(),
            rotor.root_cutout(),
            setup.flight.advance_ratio,
            rotor.twist(),
            spec.initial.azimuth,
        );
        let record_rate = spec.measurement.record_rate.unwrap_or(spec.rate);
        let dt = 1.0 / record_rate;
        let fastest = model.fastest_rate();
        let substeps = match spec.substeps {
            Some(s) => {
                let omega_h = fastest * dt / s as f64;
                if omega_h > MAX_OMEGA_H {
                    return Err(SimError::StepTooCoarse {
                        substeps: s,
                        step_ms: 1e3 * dt / s as f64,
                        rate: fastest,
                        omega_h,
                        limit: MAX_OMEGA_H,
                    });
                }
                s
            }
            None => ((fastest * dt / MAX_OMEGA_H).ceil() as usize).max(1),
        };
        let h = dt / substeps as f64;
        let steady = steady_state(
            &model,
            setup.flight,
            setup.air_density,
            spec.integrator,
            h.min(MAX_OMEGA_H / fastest.max(1e-12)),
        )?;
        let n = model.state_len();
        let mut start = if spec.initial.periodic {
            steady.start.clone()
        } else {
            vec![0.0; n]
        };
        let nm = model.modes();
        for k in 0..model.blades() {
            for j in 0..nm {
                start[2 * nm * k + j] += spec.initial.q[nm * k + j];
                start[2 * nm * k + nm + j] += spec.initial.qd[nm * k + j];
            }
        }
        let sensors = if setup.sensors.is_empty() {
            None
        } else {
            let stations: Vec<f64> = setup
                .sensors
                .iter()
                .enumerate()
                .map(|(i, x)| {
                    x + spec
                        .measurement
                        .station_error
                        .get(i)
                        .copied()
                        .unwrap_or(0.0)
                })
                .collect();
            Some(SensorArray::new(&modes, &stations)?)
        };
        let s = sensors.as_ref().map(|a| a.sensor_count()).unwrap_or(0);
        let channels = model.blades() * s;
        let schedule = PitchSchedule::new(model.blades(), steady.controls, spec.pitch.clone());
        let chain = MeasurementChain::new(channels, &spec.measurement, record_rate, spec.seed);
        let width = 2 + model.blades() * (1 + 3 * nm + s) + 3;
        let kernel = Kernel::new(&model, sensors.as_ref(), spec.integrator);
        Ok(Simulation {
            x: kernel.state(),
            x_prev: kernel.state(),
            x_part: kernel.state(),
            kernel,
            substeps,
            record_rate,
            chain,
            out: model.output(),
            out_part: model.output(),
            raw: vec![0.0; channels],
            clean: vec![0.0; channels],
            measured: vec![0.0; channels],
            block: Vec::with_capacity(BLOCK_ROWS * width),
            width,
            peak: vec![0.0; nm],
            start,
            sensors,
            schedule,
            steady,
            model,
            spec,
        })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// The run's specification.
    pub fn spec(&self) -> &SimulationSpec {
        &self.spec
    }
    /// The steady condition the run starts from.
    pub fn steady(&self) -> &SteadyState {
        &self.steady
    }
    /// The pitch schedule.
    pub fn schedule(&self) -> &PitchSchedule {
        &self.schedule
    }
    /// The state at `t = 0`.
    pub fn start(&self) -> &[f64] {
        &self.start
    }
    /// Integration steps per record sample.
    pub fn substeps(&self) -> usize {
        self.substeps
    }
    /// The true sensors (nominal stations plus `measurement.station_error`), if any.
    pub fn sensors(&self) -> Option<&SensorArray> {
        self.sensors.as_ref()
    }

    /// Pitch inputs that read a file: `(input index from 0, path)`.
    pub fn pitch_files(&self) -> Vec<(usize, String)> {
        self.schedule
            .inputs()
            .iter()
            .enumerate()
            .filter_map(|(i, p)| match &p.signal {
                PitchSignal::File { path, .. } => Some((i, path.clone())),
                _ => None,
            })
            .collect()
    }

    /// Attach the data of file input `input` (from 0), checked against the output grid.
    pub fn attach_pitch_series(
        &mut self,
        input: usize,
        series: PitchSeries,
    ) -> Result<(), SimError> {
        let samples = self.spec.samples();
        self.schedule
            .attach_series(input, series, self.spec.rate, samples)?;
        Ok(())
    }

    /// Column names, units in the names, blades, modes and sensors from 1: `time_s`,
    /// `azimuth_rad` (reference blade, in [0, 2π)), per blade `b{k}_pitch_rad` (at the rotation
    /// axis, twist excluded), `b{k}_q{j}`, `b{k}_qd{j}` (1/s), `b{k}_qdd{j}` (1/s²),
    /// `b{k}_acc{i}_mps2` (measured), then `hub_fz_n`, `hub_mx_nm`, `hub_my_nm`.
    pub fn columns(&self) -> Vec<String> {
        let nm = self.model.modes();
        let s = self.sensors.as_ref().map(|a| a.sensor_count()).unwrap_or(0);
        use crate::record::{Column, Derivative};
        let mut c = vec![Column::Time, Column::Azimuth];
        for blade in 1..=self.model.blades() {
            c.push(Column::Pitch { blade });
            for derivative in [
                Derivative::Position,
                Derivative::Velocity,
                Derivative::Acceleration,
            ] {
                c.extend((1..=nm).map(|mode| Column::Modal {
                    blade,
                    mode,
                    derivative,
                }));
            }
            c.extend((1..=s).map(|sensor| Column::Acceleration { blade, sensor }));
        }
        c.extend([Column::HubThrust, Column::HubRoll, Column::HubPitch]);
        c.iter().map(Column::name).collect()
    }

    /// Run, streaming every output row to `sink`; `progress` is called now and then with the
    /// fraction done. With a requested SNR the run is made twice (the first pass, without noise
    /// and without output, measures each channel's signal power over the record).
    pub fn run(
        &mut self,
        sink: &mut dyn SampleSink,
        progress: &mut dyn FnMut(f64),
    ) -> Result<RunSummary, SimError> {
        self.schedule.check_loaded()?;
        let mut noise = Vec::new();
        if let Some(snr) = self.spec.measurement.snr_db {
            self.pass(&mut NullSink, None, progress, 0.0, 0.5)?;
            noise = self
                .chain
                .clean_power()
                .iter()
                .map(|p| (p / 10f64.powf(snr / 10.0)).sqrt())
                .collect();
            self.pass(sink, Some(&noise), progress, 0.5, 0.5)?;
        } else {
            self.pass(sink, None, progress, 0.0, 1.0)?;
        }
        progress(1.0);
        let modes = self.model.blade_modes();
        Ok(RunSummary {
            samples: self.spec.samples(),
            duration_s: self.spec.duration,
            rate_hz: self.spec.rate,
            record_rate_hz: self.record_rate,
            substeps: self.substeps,
            step_s: 1.0 / (self.record_rate * self.substeps as f64),
            integrator: self.spec.integrator,
            blades: self.model.blades(),
            modes: self.model.modes(),
            sensors: self.sensors.as_ref().map(|a| a.sensor_count()).unwrap_or(0),
            frequencies_per_rev: (0..modes.count())
                .map(|j| modes.frequency_ratio(j))
                .collect(),
            inflow_ratio: self.steady.inflow,
            controls_rad: self.steady.controls,
            thrust_coefficient: self.steady.thrust_coefficient,
            peak_q: self.peak.clone(),
            achieved_snr_db: if noise.is_empty() {
                Vec::new()
            } else {
                self.chain.achieved_snr_db()
            },
            noise_std_mps2: noise,
            saturated_samples: self.chain.saturated().iter().sum(),
            mass_coupling: self.model.mass_coupling(),
            true_stations_m: self
                .sensors
                .as_ref()
                .map(|a| a.stations().to_vec())
                .unwrap_or_default(),
            seed: self.spec.seed,
        })
    }

    fn pass(
        &mut self,
        sink: &mut dyn SampleSink,
        noise: Option<&[f64]>,
        progress: &mut dyn FnMut(f64),
        offset: f64,
        scale: f64,
    ) -> Result<(), SimError> {
        let Simulation {
            model,
            spec,
            schedule,
            steady,
            kernel,
            substeps,
            record_rate,
            start,
            chain,
            x,
            x_prev,
            x_part,
            out,
            out_part,
            raw,
            clean,
            measured,
            block,
            width,
            peak,
            ..
        } = self;
        chain.reset(noise);
        peak.iter_mut().for_each(|p| *p = 0.0);
        block.clear();
        kernel.load(start, x);
        let lambda = steady.inflow;
        let dt = 1.0 / *record_rate;
        let h = dt / *substeps as f64;
        let n_rec = (spec.duration * *record_rate - 1e-9).ceil().max(1.0) as usize;
        let n_out = spec.samples();
        let f_out = spec.rate;
        let nm = model.modes();
        let s = raw.len() / model.blades();
        let keep = !sink.discards();
        let w = *width;

        // One output sample: resampled and measured accelerations, the peaks, and the row.
        let mut emit = |o: &Output,
                        u: f64,
                        chain: &mut MeasurementChain,
                        block: &mut Vec<f64>,
                        sink: &mut dyn SampleSink|
         -> Result<(), SimError> {
            chain.resample(u, clean);
            chain.measure(clean, measured);
            for q in o.q.chunks_exact(nm) {
                for (p, q) in peak.iter_mut().zip(q) {
                    *p = p.max(q.abs());
                }
            }
            if !keep {
                return Ok(());
            }
            block.push(o.time);
            block.push(o.azimuth.rem_euclid(std::f64::consts::TAU));
            for (k, q) in o.q.chunks_exact(nm).enumerate() {
                block.push(o.pitch[k]);
                block.extend_from_slice(q);
                block.extend_from_slice(&o.qd[nm * k..nm * (k + 1)]);
                block.extend_from_slice(&o.qdd[nm * k..nm * (k + 1)]);
                block.extend_from_slice(&measured[s * k..s * (k + 1)]);
            }
            block.extend_from_slice(&[o.hub.fz, o.hub.mx, o.hub.my]);
            if block.len() >= BLOCK_ROWS * w {
                sink.write_rows(block, w).map_err(SimError::Sink)?;
                block.clear();
            }
            Ok(())
        };
        let flush = |block: &mut Vec<f64>, sink: &mut dyn SampleSink| -> Result<(), SimError> {
            if !block.is_empty() {
                sink.write_rows(block, w).map_err(SimError::Sink)?;
                block.clear();
            }
            Ok(())
        };

        kernel.outputs(0.0, x, schedule, lambda, out, raw, true);
        chain.record(raw);
        emit(out, 0.0, chain, block, sink)?;
        let mut m = 1;
        for n in 1..=n_rec {
            if m >= n_out {
                break;
            }
            x_prev.copy_from_slice(x);
            let t0 = (n - 1) as f64 * dt;
            for i in 0..*substeps {
                // The first stage of the first substep is the derivative the outputs at t0 kept.
                kernel.step(t0 + i as f64 * h, h, x, schedule, lambda, i == 0);
            }
            let tn = n as f64 * dt;
            if !kernel.finite(x) {
                flush(block, sink)?;
                return Err(SimError::NonFinite { time: tn });
            }
            kernel.outputs(tn, x, schedule, lambda, out, raw, true);
            chain.record(raw);
            while m < n_out {
                let tm = m as f64 / f_out;
                if tm > tn + 1e-9 * dt {
                    break;
                }
                if (tm - tn).abs() <= 1e-9 * dt {
                    emit(out, 0.0, chain, block, sink)?;
                } else {
                    // A partial step from the previous record instant to the output instant.
                    x_part.copy_from_slice(x_prev);
                    let span = tm - t0;
                    let k = ((span / h).ceil() as usize).max(1);
                    let hp = span / k as f64;
                    for i in 0..k {
                        kernel.step(t0 + i as f64 * hp, hp, x_part, schedule, lambda, false);
                    }
                    kernel.outputs(tm, x_part, schedule, lambda, out_part, raw, false);
                    emit(out_part, (tm - tn) / dt, chain, block, sink)?;
                }
                m += 1;
                if m % PROGRESS_EVERY == 0 {
                    progress(offset + scale * m as f64 / n_out as f64);
                }
            }
        }
        flush(block, sink)
    }
}
