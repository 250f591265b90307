//! The identification pipeline (docs/model.md §6): a checked [`IdentSpec`] — family, orders,
//! options, the columns to use — fitted through [`Fit`] to a [`Record`], returning one
//! [`IdentReport`] whatever the family. The rotor azimuth and speed of the periodic models come
//! from the record ([`RotorAzimuth`]), the blade azimuth from
//! [`crate::record::blade_azimuth`], the column names from [`crate::record::Column`].

use super::azimuth::{column, AzimuthSource, RotorAzimuth};
use super::fit::{unstable_warning, Family, Fit, ModelSpec};
use super::model::parameter_names;
use super::report::{
    companion, eigenvalues, floquet_multipliers, largest, parameters_with_errors,
    periodic_state_matrix, poly_values, samples_per_revolution, FitFigures, FittedModel,
    IdentReport, Parameter, Pole, RotorFigures,
};
use super::{
    fit_percent, fit_periodic, parx, validate, ArxOrders, FourierCoefficient, IdentError, IoData,
    ParxFit, ParxForm, PemOptions, PeriodicFit, PeriodicSamples, PeriodicSpec,
};
use crate::numerics::MIN_REVOLUTIONS;
use crate::record::{blade_azimuth, Column, Derivative, Record};

/// Lags of the residual tests of the polynomial models (docs/model.md §6.5).
pub const VALIDATION_LAGS: usize = 25;

/// Largest number of blades of the periodic coefficients' rotor.
pub const MAX_BLADES: usize = 100;

/// The output column and input columns of an input–output model.
#[derive(Debug, Clone, PartialEq)]
pub struct Signals {
    /// Output column.
    pub output: String,
    /// Input columns.
    pub inputs: Vec<String>,
}

impl Signals {
    /// The output column and the input columns of a model.
    pub fn new(output: &str, inputs: &[String]) -> Signals {
        Signals {
            output: output.to_string(),
            inputs: inputs.to_vec(),
        }
    }
}

/// The periodic flap/bending coefficients of one blade (docs/model.md §6.4).
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicBlade {
    /// Modes, harmonics, coupling, forgetting.
    pub spec: PeriodicSpec,
    /// The blade whose states are used (from 1): columns `b{k}_q{j}`, `b{k}_qd{j}`,
    /// `b{k}_qdd{j}` (each followed by `suffix`) and `b{k}_pitch_rad`.
    pub blade: usize,
    /// Blades of the rotor (to place blade k at `ψ + 2π(k−1)/b`); `None`: counted from the
    /// record's `b{k}_q1{suffix}` columns.
    pub blades: Option<usize>,
    /// Column suffix of the states (`_est` for estimated states).
    pub suffix: String,
    /// Azimuth of the reference blade.
    pub azimuth: AzimuthSource,
}

/// Which model to identify.
#[derive(Debug, Clone, PartialEq)]
pub enum IdentModel {
    /// ARX, BJ, OE, ARMAX.
    Poly {
        /// Family, orders, search options.
        spec: ModelSpec,
        /// Columns.
        signals: Signals,
    },
    /// Periodic ARX (docs/model.md §6.3).
    Parx {
        /// Orders (one `nb`, `nk` per input).
        orders: ArxOrders,
        /// Fourier or per-phase form.
        form: ParxForm,
        /// Columns.
        signals: Signals,
        /// Azimuth.
        azimuth: AzimuthSource,
    },
    /// The periodic coefficients of one blade.
    Periodic(PeriodicBlade),
}

impl IdentModel {
    /// A polynomial model of `family` from the orders as written ([`Family::order_names`]).
    ///
    /// # Errors
    /// As [`ModelSpec::from_orders`].
    pub fn poly(
        family: Family,
        orders: &[i64],
        signals: Signals,
        options: PemOptions,
    ) -> Result<IdentModel, IdentError> {
        let spec = ModelSpec::from_orders(family, orders, signals.inputs.len(), options)?;
        Ok(IdentModel::Poly { spec, signals })
    }

    /// A PARX model from the orders `na,nb,nk` as written (the same `nb`, `nk` for every
    /// input).
    ///
    /// # Errors
    /// As [`ModelSpec::from_orders`] for ARX.
    pub fn parx(
        orders: &[i64],
        form: ParxForm,
        signals: Signals,
        azimuth: AzimuthSource,
    ) -> Result<IdentModel, IdentError> {
        let spec = ModelSpec::from_orders(
            Family::Arx,
            orders,
            signals.inputs.len(),
            PemOptions::default(),
        )?;
        let ModelSpec::Arx(orders) = spec else {
            unreachable!("ModelSpec::from_orders(Arx) gives ARX orders")
        };
        Ok(IdentModel::Parx {
            orders,
            form,
            signals,
            azimuth,
        })
    }
}

/// What to identify and at which sample time.
#[derive(Debug, Clone, PartialEq)]
pub struct IdentSpec {
    /// The model.
    pub model: IdentModel,
    /// Sample time, s; `None`: from the record's `time_s` column.
    pub sample_time_s: Option<f64>,
    /// Rotor speed, rad/s, for the poles per rev of a polynomial model (the periodic models
    /// take it from the azimuth).
    pub rotor_speed_rad_s: Option<f64>,
    /// Subtract each signal's mean before a polynomial or PARX fit (docs/model.md §6): the
    /// model then describes the motion about the operating point — the coning and collective
    /// of a trimmed rotor — rather than spending its parameters on a constant offset it has no
    /// term for. The periodic coefficients carry their own constant term and ignore this.
    pub remove_means: bool,
}

impl Fit<Record> for IdentSpec {
    type Fitted = IdentReport;

    /// Identify the model on the columns of `record`.
    fn fit(&self, record: &Record) -> Result<IdentReport, IdentError> {
        let ts = match self.sample_time_s {
            Some(ts) => ts,
            None => record
                .sample_time()
                .map_err(|e| IdentError::Record(e.to_string()))?,
        };
        match &self.model {
            IdentModel::Poly { spec, signals } => poly_report(
                record,
                ts,
                spec,
                signals,
                self.rotor_speed_rad_s,
                self.remove_means,
            ),
            IdentModel::Parx {
                orders,
                form,
                signals,
                azimuth,
            } => parx_report(
                record,
                ts,
                orders,
                *form,
                signals,
                azimuth,
                self.remove_means,
            ),
            IdentModel::Periodic(p) => periodic_report(record, ts, p),
        }
    }
}

/// The input–output data of `signals` in `record`, with each signal's mean removed when
/// `remove_means` ([`crate::numerics::remove_mean`]); also the means removed (output first,
/// then the inputs in order; empty when none were).
fn io_data(
    record: &Record,
    ts: f64,
    s: &Signals,
    remove_means: bool,
) -> Result<(IoData, Vec<f64>), IdentError> {
    let mut y = column(record, &s.output)?.to_vec();
    let mut u = s
        .inputs
        .iter()
        .map(|c| Ok(column(record, c)?.to_vec()))
        .collect::<Result<Vec<_>, IdentError>>()?;
    let means = if remove_means {
        let signals = std::iter::once(&mut y).chain(u.iter_mut());
        signals.map(|x| crate::numerics::remove_mean(x)).collect()
    } else {
        Vec::new()
    };
    let data = IoData::new(vec![y], u, ts, vec![s.output.clone()], s.inputs.clone())?;
    Ok((data, means))
}

/// A signal whose mean exceeds this many standard deviations is fitted about an offset
/// ([`offset_warning`]).
const OFFSET_STANDARD_DEVIATIONS: f64 = 1.0;

/// A warning when the output of a fit without mean removal sits on an offset larger than its
/// own variation ([`OFFSET_STANDARD_DEVIATIONS`]): the polynomial models have no constant
/// term, so their parameters are spent on the offset (a rotor's coning, its collective).
fn offset_warning(data: &IoData, signals: &Signals) -> Option<String> {
    let y = data.y(0);
    let n = y.len().max(1) as f64;
    let mean = y.iter().sum::<f64>() / n;
    let sd = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    (mean.abs() > OFFSET_STANDARD_DEVIATIONS * sd).then(|| {
        format!(
            "the output {} has mean {mean:.4e}, {:.1} times its standard deviation, and the \
             model has no constant term: it fits the offset; remove the means (identify \
             --detrend) to fit the motion about the operating point",
            signals.output,
            mean.abs() / sd
        )
    })
}

/// The simulated output in the record's unit: the removed output mean (`means[0]`) added back.
fn about_the_record(mut simulation: Vec<f64>, means: &[f64]) -> Vec<f64> {
    if let Some(&y_mean) = means.first() {
        simulation.iter_mut().for_each(|v| *v += y_mean);
    }
    simulation
}

fn poly_report(
    record: &Record,
    ts: f64,
    spec: &ModelSpec,
    signals: &Signals,
    omega: Option<f64>,
    remove_means: bool,
) -> Result<IdentReport, IdentError> {
    let (data, means) = io_data(record, ts, signals, remove_means)?;
    let fitted = spec.fit(&data)?;
    let validation = validate(&fitted.model, &data, VALIDATION_LAGS)?;
    let simulation = fitted.model.simulate(&data.inputs())?;
    let poles = validation
        .poles
        .iter()
        .flatten()
        .map(|&z| Pole::discrete(z, ts, omega))
        .collect();
    let r = &fitted.report;
    let figures = FitFigures {
        loss: r.loss,
        fpe: r.fpe,
        aic: r.aic,
        samples: r.n_samples,
        parameters: r.n_params,
        fit_one_step_percent: r.fit_one_step_percent,
        fit_simulation_percent: r.fit_simulation_percent,
        condition_number: Some(r.condition_number),
    };
    Ok(IdentReport {
        family: fitted.family,
        outputs: vec![signals.output.clone()],
        inputs: signals.inputs.clone(),
        sample_time_s: ts,
        parameters: parameters_with_errors(
            &r.parameter_names,
            &poly_values(&fitted.model),
            &r.covariance,
        ),
        figures,
        validation: Some(validation),
        poles,
        largest_pole: fitted.largest_pole,
        stable: fitted.is_stable(),
        rotor: None,
        warnings: (fitted.warnings().into_iter())
            .chain(
                (!remove_means)
                    .then(|| offset_warning(&data, signals))
                    .flatten(),
            )
            .collect(),
        simulation: Some(about_the_record(simulation, &means)),
        removed_means: means,
        model: FittedModel::Poly {
            model: fitted.model,
            search: fitted.search,
        },
    })
}

/// Names of the PARX parameters, row by row of [`ParxFit::coefficients`]: the ARX names with
/// the Fourier term (`[c0]`, `[cos1]`, `[sin1]`, …) or the phase (`[p0]`, …).
fn parx_names(fit: &ParxFit) -> Vec<String> {
    let o = &fit.orders;
    let base = parameter_names(o.na, &o.nb, 0, 0, &[]);
    let rows: Vec<String> = match fit.form {
        ParxForm::Fourier { harmonics } => std::iter::once("c0".to_string())
            .chain((1..=harmonics).flat_map(|h| [format!("cos{h}"), format!("sin{h}")]))
            .collect(),
        ParxForm::PerPhase { period } => (0..period).map(|p| format!("p{p}")).collect(),
    };
    rows.iter()
        .flat_map(|r| base.iter().map(move |b| format!("{b}[{r}]")))
        .collect()
}

/// Floquet multipliers of a PARX model's `A` over one revolution of `n` samples (per-phase:
/// its period; Fourier: at the azimuths `2πt/n`).
fn parx_multipliers(fit: &ParxFit, n: usize) -> Vec<nalgebra::Complex<f64>> {
    let na = fit.orders.na;
    let mut m = nalgebra::DMatrix::<f64>::identity(na, na);
    for t in 0..n {
        let psi = std::f64::consts::TAU * t as f64 / n as f64;
        let a = fit.coefficients_at(t, psi);
        m = companion(&a[..na]) * m;
    }
    eigenvalues(m)
}

/// Most samples per revolution over which a Fourier PARX model's monodromy is formed.
const MAX_MONODROMY_SAMPLES: usize = 100_000;

fn parx_report(
    record: &Record,
    ts: f64,
    orders: &ArxOrders,
    form: ParxForm,
    signals: &Signals,
    azimuth: &AzimuthSource,
    remove_means: bool,
) -> Result<IdentReport, IdentError> {
    let (data, means) = io_data(record, ts, signals, remove_means)?;
    let rotor = RotorAzimuth::from_record(record, azimuth, ts)?;
    let fit = parx(&data, &rotor.psi, orders, form)?;
    let (y, u) = (data.y(0), data.inputs());
    let from = orders.max_lag();
    let simulation = fit.simulate(&u, &rotor.psi);
    let figures = FitFigures {
        loss: fit.loss,
        fpe: fit.fpe,
        aic: fit.aic,
        samples: fit.n_samples,
        parameters: fit.n_params,
        fit_one_step_percent: fit_percent(y, &fit.predict(y, &u, &rotor.psi), from),
        fit_simulation_percent: Some(fit_percent(y, &simulation, from)),
        condition_number: Some(fit.condition_number),
    };
    let na = orders.na;
    let rows = fit.coefficients.len() as f64;
    let mean_a: Vec<f64> = match form {
        ParxForm::Fourier { .. } => fit.coefficients[0][..na].to_vec(),
        ParxForm::PerPhase { .. } => (0..na)
            .map(|k| fit.coefficients.iter().map(|c| c[k]).sum::<f64>() / rows)
            .collect(),
    };
    let omega = (rotor.mean_speed > 0.0).then_some(rotor.mean_speed);
    let poles: Vec<Pole> = eigenvalues(companion(&mean_a))
        .into_iter()
        .map(|z| Pole::discrete(z, ts, omega))
        .collect();
    let n = match (form, omega) {
        (ParxForm::PerPhase { period }, _) => Some(period),
        (ParxForm::Fourier { .. }, Some(w)) => {
            Some(samples_per_revolution(w, ts).min(MAX_MONODROMY_SAMPLES))
        }
        (ParxForm::Fourier { .. }, None) => None,
    };
    let (largest_pole, what) = match n {
        Some(n) => (
            largest(&parx_multipliers(&fit, n)).powf(1.0 / n as f64),
            "a Floquet multiplier per sample",
        ),
        None => (
            poles
                .iter()
                .filter_map(|p| p.z)
                .map(|z| z.norm())
                .fold(0.0, f64::max),
            "a pole of the azimuth-averaged model",
        ),
    };
    let mut warnings = Vec::new();
    if rotor.revolutions < MIN_REVOLUTIONS {
        warnings.push(format!(
            "the record spans {:.2} revolutions, fewer than {MIN_REVOLUTIONS}: the PARX \
             coefficients' dependence on azimuth is fitted over less than two revolutions, so it \
             cannot be told from a slow trend; give a longer record",
            rotor.revolutions
        ));
    }
    if largest_pole >= 1.0 {
        warnings.push(unstable_warning(Family::Parx, largest_pole, what));
    }
    if !remove_means {
        warnings.extend(offset_warning(&data, signals));
    }
    let names = parx_names(&fit);
    let values: Vec<f64> = fit.coefficients.iter().flatten().copied().collect();
    Ok(IdentReport {
        family: Family::Parx,
        outputs: vec![signals.output.clone()],
        inputs: signals.inputs.clone(),
        sample_time_s: ts,
        parameters: parameters_with_errors(&names, &values, &fit.covariance),
        figures,
        validation: None,
        poles,
        largest_pole,
        stable: largest_pole < 1.0,
        rotor: Some(RotorFigures {
            speed_rad_s: rotor.mean_speed,
            revolutions: rotor.revolutions,
        }),
        warnings,
        simulation: Some(about_the_record(simulation, &means)),
        removed_means: means,
        model: FittedModel::Parx(fit),
    })
}

/// The state columns of blade `k`, modes `1..=modes`, of one derivative.
fn state_columns(p: &PeriodicBlade, d: Derivative) -> Vec<String> {
    (1..=p.spec.n_modes)
        .map(|mode| {
            let c = Column::Modal {
                blade: p.blade,
                mode,
                derivative: d,
            };
            c.name() + &p.suffix
        })
        .collect()
}

/// The blades of the rotor: as given, or counted from the `b{k}_q1{suffix}` columns.
fn blade_count(record: &Record, p: &PeriodicBlade) -> Result<usize, IdentError> {
    let blades = match p.blades {
        Some(b) if b == 0 || b > MAX_BLADES => {
            return Err(IdentError::Field {
                field: "blades".into(),
                value: b.to_string(),
                expected: format!("must be between 1 and {MAX_BLADES}"),
            })
        }
        Some(b) => b,
        None => (1..=MAX_BLADES)
            .take_while(|&blade| {
                let q1 = Column::Modal {
                    blade,
                    mode: 1,
                    derivative: Derivative::Position,
                };
                record.get(&(q1.name() + &p.suffix)).is_some()
            })
            .count()
            .max(1),
    };
    if p.blade == 0 || p.blade > blades {
        return Err(IdentError::Field {
            field: "blade".into(),
            value: p.blade.to_string(),
            expected: format!("must be between 1 and the {blades} blades"),
        });
    }
    Ok(blades)
}

/// Refuse more modes than the record holds the states of.
fn check_modes(record: &Record, p: &PeriodicBlade) -> Result<(), IdentError> {
    let names: Vec<Vec<String>> = [
        Derivative::Position,
        Derivative::Velocity,
        Derivative::Acceleration,
    ]
    .map(|d| state_columns(p, d))
    .into();
    let available = (0..p.spec.n_modes)
        .take_while(|&j| names.iter().all(|n| record.get(&n[j]).is_some()))
        .count();
    if available < p.spec.n_modes {
        let k = p.blade;
        return Err(IdentError::Field {
            field: "modes".into(),
            value: p.spec.n_modes.to_string(),
            expected: format!(
                "but the record holds the states (b{k}_q{{j}}{s}, b{k}_qd{{j}}{s}, \
                 b{k}_qdd{{j}}{s}) of {available} mode(s) of blade {k}",
                s = p.suffix
            ),
        });
    }
    Ok(())
}

fn periodic_report(record: &Record, ts: f64, p: &PeriodicBlade) -> Result<IdentReport, IdentError> {
    let blades = blade_count(record, p)?;
    let rotor = RotorAzimuth::from_record(record, &p.azimuth, ts)?;
    check_modes(record, p)?;
    let psi: Vec<f64> = rotor
        .psi
        .iter()
        .map(|&x| blade_azimuth(x, p.blade, blades))
        .collect();
    let cols = |d| -> Result<Vec<&[f64]>, IdentError> {
        state_columns(p, d)
            .iter()
            .map(|n| column(record, n))
            .collect()
    };
    let (q, qd, qdd) = (
        cols(Derivative::Position)?,
        cols(Derivative::Velocity)?,
        cols(Derivative::Acceleration)?,
    );
    let pitch_name = Column::Pitch { blade: p.blade }.name();
    let samples = PeriodicSamples {
        psi: &psi,
        omega: &rotor.omega,
        q: &q,
        qdot: &qd,
        qddot: &qdd,
        theta: column(record, &pitch_name)?,
    };
    let fit = fit_periodic(p.spec.clone(), samples)?;
    let figures = periodic_figures(&fit, &p.spec, &samples);
    let omega = rotor.mean_speed;
    let coupled = p.spec.coupled;
    let constant = constant_terms(&fit);
    let poles = eigenvalues(periodic_state_matrix(&constant, coupled, 0.0))
        .into_iter()
        .map(|s| Pole::continuous(s * omega, Some(omega)))
        .collect();
    let steps = 360 * p.spec.harmonics.max(1);
    let mu = floquet_multipliers(|x| periodic_state_matrix(&fit, coupled, x), steps);
    let largest_pole = largest(&mu);
    let mut warnings = Vec::new();
    if largest_pole >= 1.0 {
        warnings.push(unstable_warning(
            Family::Periodic,
            largest_pole,
            "a Floquet multiplier per revolution",
        ));
    }
    let mut outputs = state_columns(p, Derivative::Acceleration);
    outputs.truncate(p.spec.n_modes);
    let mut inputs = state_columns(p, Derivative::Position);
    inputs.extend(state_columns(p, Derivative::Velocity));
    inputs.push(pitch_name);
    Ok(IdentReport {
        family: Family::Periodic,
        outputs,
        inputs,
        sample_time_s: ts,
        parameters: periodic_parameters(&fit),
        figures,
        validation: None,
        poles,
        largest_pole,
        stable: largest_pole < 1.0,
        rotor: Some(RotorFigures {
            speed_rad_s: omega,
            revolutions: rotor.revolutions,
        }),
        warnings,
        simulation: None,
        removed_means: Vec::new(),
        model: FittedModel::Periodic {
            blade: p.blade,
            fit,
        },
    })
}

/// The fit with every coefficient replaced by its constant term (the azimuth average).
fn constant_terms(fit: &PeriodicFit) -> PeriodicFit {
    let flat = |c: &FourierCoefficient| FourierCoefficient {
        constant: c.constant,
        cos: vec![],
        sin: vec![],
    };
    let mut f = fit.clone();
    for m in &mut f.coefficients {
        m.stiffness = m.stiffness.iter().map(flat).collect();
        m.damping = m.damping.iter().map(flat).collect();
    }
    f
}

/// Named parameters of the periodic coefficients: `mode{j}.M_k[c0]`, `mode{j}.M_c,2[sin1]`,
/// `mode{j}.M_θ[cos2]`, `mode{j}.C[c0]` (no standard errors: a recursive estimate).
fn periodic_parameters(fit: &PeriodicFit) -> Vec<Parameter> {
    let mut out = Vec::new();
    let mut push = |name: String, c: &FourierCoefficient| {
        out.push(Parameter {
            name: format!("{name}[c0]"),
            value: c.constant,
            std_error: None,
        });
        for (h, (cc, ss)) in c.cos.iter().zip(&c.sin).enumerate() {
            for (tag, v) in [("cos", cc), ("sin", ss)] {
                out.push(Parameter {
                    name: format!("{name}[{tag}{}]", h + 1),
                    value: *v,
                    std_error: None,
                });
            }
        }
    };
    for (j, m) in fit.coefficients.iter().enumerate() {
        let mode = j + 1;
        let slot = |base: &str, i: usize, of: usize| {
            if of > 1 {
                format!("mode{mode}.{base},{}", i + 1)
            } else {
                format!("mode{mode}.{base}")
            }
        };
        for (i, c) in m.stiffness.iter().enumerate() {
            push(slot("M_k", i, m.stiffness.len()), c);
        }
        for (i, c) in m.damping.iter().enumerate() {
            push(slot("M_c", i, m.damping.len()), c);
        }
        push(format!("mode{mode}.M_θ"), &m.pitch);
        if let Some(c) = &m.forcing {
            push(format!("mode{mode}.C"), c);
        }
    }
    out
}

/// Loss, FPE, AIC and fit of the periodic regression's equation error `q̈/Ω² − φᵀθ` with the
/// final coefficients, every mode's equation stacked.
fn periodic_figures(fit: &PeriodicFit, spec: &PeriodicSpec, s: &PeriodicSamples<'_>) -> FitFigures {
    let mut measured = Vec::new();
    let mut predicted = Vec::new();
    for (j, m) in fit.coefficients.iter().enumerate() {
        let modes: Vec<usize> = if spec.coupled {
            (0..spec.n_modes).collect()
        } else {
            vec![j]
        };
        for t in 0..s.psi.len() {
            let (psi, w) = (s.psi[t], s.omega[t]);
            let mut p =
                m.pitch.eval(psi) * s.theta[t] + m.forcing.as_ref().map_or(0.0, |c| c.eval(psi));
            for (slot, &i) in modes.iter().enumerate() {
                p -= m.stiffness[slot].eval(psi) * s.q[i][t];
                p -= m.damping[slot].eval(psi) * s.qdot[i][t] / w;
            }
            measured.push(s.qddot[j][t] / (w * w));
            predicted.push(p);
        }
    }
    let n = measured.len();
    let d = fit.coefficients.first().map_or(0, |m| {
        let nb = 2 * spec.harmonics + 1;
        nb * (m.stiffness.len() + m.damping.len() + 1 + usize::from(m.forcing.is_some()))
    }) * spec.n_modes;
    let loss = measured
        .iter()
        .zip(&predicted)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / n.max(1) as f64;
    FitFigures {
        loss,
        fpe: super::model::fpe(loss, d, n),
        aic: super::model::aic(loss, d, n),
        samples: n,
        parameters: d,
        fit_one_step_percent: fit_percent(&measured, &predicted, 0),
        fit_simulation_percent: None,
        condition_number: None,
    }
}
