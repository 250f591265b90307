//! One way in to every polynomial model (docs/model.md §6): a checked [`ModelSpec`] — built from
//! the orders a user writes (`na,nb,nk` for ARX, `nb,nc,nd,nf,nk` for Box–Jenkins, `nb,nf,nk` for
//! OE, `na,nb,nc,nk` for ARMAX) — fitted through the [`Fit`] trait to one [`Identified`] result:
//! the model, its [`FitReport`], the search report of the prediction-error methods, and the
//! diagnostics a reader needs before believing it (stability of the model's poles).

use num_complex::Complex64;

use super::{
    arx, arx_one_step, pem, ArxOrders, Convergence, FitReport, IdentError, IoData, PemOptions,
};
use super::{PemOrders, PolyModel};

/// A model fitted to data (linfa's `Fit`): checked parameters in, a fitted result out. `D` is
/// the data: [`IoData`] for a [`ModelSpec`], a [`crate::record::Record`] for the whole
/// pipeline of [`super::IdentSpec`].
pub trait Fit<D: ?Sized = IoData> {
    /// What fitting returns.
    type Fitted;
    /// Fit to `data`.
    fn fit(&self, data: &D) -> Result<Self::Fitted, IdentError>;
}

/// The model families (docs/model.md §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// `A y = B u + e`, least squares.
    Arx,
    /// `y = (B/F) u + (C/D) e`, prediction error.
    BoxJenkins,
    /// `y = (B/F) u + e`, prediction error.
    OutputError,
    /// `A y = B u + C e`, prediction error.
    Armax,
    /// Periodic ARX, coefficients periodic in azimuth (docs/model.md §6.3).
    Parx,
    /// The periodic flap/bending coefficients (docs/model.md §6.4).
    Periodic,
}

impl Family {
    /// The orders a user gives, in order (the CLI's `--orders`, SIPPY's convention); none for
    /// the periodic coefficients.
    pub fn order_names(self) -> &'static [&'static str] {
        match self {
            Family::Arx | Family::Parx => &["na", "nb", "nk"],
            Family::BoxJenkins => &["nb", "nc", "nd", "nf", "nk"],
            Family::OutputError => &["nb", "nf", "nk"],
            Family::Armax => &["na", "nb", "nc", "nk"],
            Family::Periodic => &[],
        }
    }

    /// The short name (`arx`, `bj`, `oe`, `armax`, `parx`, `periodic`).
    pub fn name(self) -> &'static str {
        match self {
            Family::Arx => "arx",
            Family::BoxJenkins => "bj",
            Family::OutputError => "oe",
            Family::Armax => "armax",
            Family::Parx => "parx",
            Family::Periodic => "periodic",
        }
    }

    /// The name in prose (`ARX`, `BJ`, …, `PARX`, `periodic-coefficient`).
    pub fn label(self) -> String {
        match self {
            Family::Periodic => "periodic-coefficient".to_string(),
            f => f.name().to_uppercase(),
        }
    }
}

/// A checked polynomial model to fit.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelSpec {
    /// ARX orders (one `nb`, `nk` per input).
    Arx(ArxOrders),
    /// A prediction-error model (BJ, OE, ARMAX) of one input, with the search options.
    PredictionError {
        /// Which family (for reports).
        family: Family,
        /// Orders.
        orders: PemOrders,
        /// Search options.
        options: PemOptions,
    },
}

/// Largest order accepted from a user (a bound on the work, not a modelling limit).
pub const MAX_USER_ORDER: i64 = 1000;

impl ModelSpec {
    /// The model of `family` from the orders as written (see [`Family::order_names`]) for data
    /// with `inputs` inputs. ARX takes the same `nb`, `nk` for every input; the
    /// prediction-error families take one input.
    pub fn from_orders(
        family: Family,
        orders: &[i64],
        inputs: usize,
        options: PemOptions,
    ) -> Result<ModelSpec, IdentError> {
        if matches!(family, Family::Parx | Family::Periodic) {
            return Err(IdentError::Field {
                field: "family".into(),
                value: family.name().into(),
                expected: "is not a polynomial family (arx, bj, oe, armax); see IdentModel".into(),
            });
        }
        let names = family.order_names();
        if orders.len() != names.len() {
            return Err(IdentError::Field {
                field: "orders".into(),
                value: join(orders),
                expected: format!(
                    "gives {} number(s); expected {}: {}",
                    orders.len(),
                    names.len(),
                    names.join(",")
                ),
            });
        }
        let mut o = [0usize; 5];
        for ((slot, &value), name) in o.iter_mut().zip(orders).zip(names) {
            if !(0..=MAX_USER_ORDER).contains(&value) {
                return Err(IdentError::Field {
                    field: format!("orders: {name}"),
                    value: value.to_string(),
                    expected: format!("must be between 0 and {MAX_USER_ORDER}"),
                });
            }
            *slot = value as usize;
        }
        if family == Family::Arx {
            let o = ArxOrders::from_signed(
                orders[0],
                &vec![orders[1]; inputs],
                &vec![orders[2]; inputs],
            )?;
            return Ok(ModelSpec::Arx(o));
        }
        if inputs != 1 {
            return Err(IdentError::Field {
                field: "inputs".into(),
                value: inputs.to_string(),
                expected: format!("given, but {} models take one input", family.name()),
            });
        }
        let orders = match family {
            Family::BoxJenkins => PemOrders::bj(o[0], o[1], o[2], o[3], o[4]),
            Family::OutputError => PemOrders::oe(o[0], o[1], o[2]),
            Family::Armax => PemOrders::armax(o[0], o[1], o[2], o[3]),
            Family::Arx | Family::Parx | Family::Periodic => unreachable!("handled above"),
        };
        Ok(ModelSpec::PredictionError {
            family,
            orders,
            options,
        })
    }

    /// The family.
    pub fn family(&self) -> Family {
        match self {
            ModelSpec::Arx(_) => Family::Arx,
            ModelSpec::PredictionError { family, .. } => *family,
        }
    }
}

fn join(v: &[i64]) -> String {
    v.iter().map(i64::to_string).collect::<Vec<_>>().join(",")
}

/// How a prediction-error search went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchReport {
    /// Iterations (Jacobian evaluations).
    pub iterations: usize,
    /// Why it stopped.
    pub convergence: Convergence,
    /// Loss of the initial estimate.
    pub initial_loss: f64,
    /// Roots reflected into the unit circle during the search.
    pub reflected_roots: usize,
}

/// A fitted polynomial model, with everything needed to judge it.
#[derive(Debug, Clone, PartialEq)]
pub struct Identified {
    /// The family fitted.
    pub family: Family,
    /// The model.
    pub model: PolyModel,
    /// Loss, FPE, AIC, covariance, fits.
    pub report: FitReport,
    /// The search, for the prediction-error families.
    pub search: Option<SearchReport>,
    /// Largest pole magnitude of the input-to-output transfer functions (1 or more: unstable).
    pub largest_pole: f64,
}

impl Identified {
    /// Whether every pole of `B/(A F)` lies strictly inside the unit circle.
    pub fn is_stable(&self) -> bool {
        self.largest_pole < 1.0
    }

    /// The warnings a reader must see before using the model (none for a stable model whose
    /// search converged).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !self.is_stable() {
            out.push(unstable_warning(self.family, self.largest_pole, "a pole"));
        }
        if let Some(s) = &self.search {
            if s.convergence == Convergence::MaxIterations {
                out.push(format!(
                    "the {} search stopped at its iteration limit ({}) before converging",
                    self.family.label(),
                    s.iterations
                ));
            }
        }
        out
    }
}

/// The largest magnitude of the poles of every input's transfer function.
fn largest_pole(model: &PolyModel) -> Result<f64, IdentError> {
    let mut largest: f64 = 0.0;
    for i in 0..model.n_inputs() {
        let poles: Vec<Complex64> = model.poles(i)?;
        largest = poles.iter().map(|p| p.norm()).fold(largest, f64::max);
    }
    Ok(largest)
}

impl Fit for ModelSpec {
    type Fitted = Identified;

    fn fit(&self, data: &IoData) -> Result<Identified, IdentError> {
        self.fit_with(data, true)
    }
}

impl ModelSpec {
    /// [`Fit::fit`] leaving an ARX model's simulation fit out (`None`, the least squares
    /// alone: [`arx_one_step`]) for a caller that computes it only when it is asked for
    /// ([`PolyModel::simulation_fit_percent`](super::PolyModel::simulation_fit_percent)); the
    /// prediction-error families are fitted exactly as by [`Fit::fit`].
    ///
    /// # Errors
    /// As [`Fit::fit`].
    pub fn fit_one_step(&self, data: &IoData) -> Result<Identified, IdentError> {
        self.fit_with(data, false)
    }

    fn fit_with(&self, data: &IoData, simulation: bool) -> Result<Identified, IdentError> {
        let (model, report, search) = match self {
            ModelSpec::Arx(orders) => {
                let fit = if simulation {
                    arx(data, orders)?
                } else {
                    arx_one_step(data, orders)?
                };
                (fit.model, fit.report, None)
            }
            ModelSpec::PredictionError {
                orders, options, ..
            } => {
                let fit = pem(data, *orders, *options)?;
                let search = SearchReport {
                    iterations: fit.iterations,
                    convergence: fit.convergence,
                    initial_loss: fit.initial_loss,
                    reflected_roots: fit.reflected_roots,
                };
                (fit.model, fit.report, Some(search))
            }
        };
        let largest_pole = largest_pole(&model)?;
        Ok(Identified {
            family: self.family(),
            model,
            report,
            search,
            largest_pole,
        })
    }
}

/// The sentence of an unstable model.
pub(crate) fn unstable_warning(family: Family, largest_pole: f64, what: &str) -> String {
    format!(
        "the identified {} model is unstable ({what} of magnitude {largest_pole:.4} ≥ 1): its \
         simulation diverges and its simulation fit means nothing; try other orders, a lower \
         sample rate (resample) or more data",
        family.label()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `y(t) = p y(t−1) + u(t−1)` with a deterministic, non-periodic input: noise-free data, so
    /// ARX(1,1,1) recovers `a1 = −p`, `b1 = 1` and the model's pole is `p` exactly.
    fn first_order(p: f64, n: usize) -> IoData {
        let u: Vec<f64> = (0..n).map(|t| ((t * t) as f64 * 0.37).sin()).collect();
        let mut y = vec![0.0; n];
        for t in 1..n {
            y[t] = p * y[t - 1] + u[t - 1];
        }
        IoData::new(vec![y], vec![u], 0.01, vec!["y".into()], vec!["u".into()]).unwrap()
    }

    #[test]
    fn an_unstable_model_is_flagged_and_a_stable_one_is_not() {
        let spec =
            ModelSpec::from_orders(Family::Arx, &[1, 1, 1], 1, PemOptions::default()).unwrap();
        let stable = spec.fit(&first_order(0.5, 200)).unwrap();
        assert!((stable.largest_pole - 0.5).abs() < 1e-9);
        assert!(stable.is_stable() && stable.warnings().is_empty());
        let unstable = spec.fit(&first_order(1.2, 60)).unwrap();
        assert!((unstable.largest_pole - 1.2).abs() < 1e-9);
        let w = &unstable.warnings()[0];
        assert!(w.starts_with("the identified ARX model is unstable (a pole of magnitude 1.2000"));
    }

    #[test]
    fn orders_are_read_in_the_documented_order_and_checked() {
        let o = PemOptions::default();
        let bj = ModelSpec::from_orders(Family::BoxJenkins, &[2, 2, 4, 4, 1], 1, o).unwrap();
        assert_eq!(
            bj,
            ModelSpec::PredictionError {
                family: Family::BoxJenkins,
                orders: PemOrders {
                    na: 0,
                    nb: 2,
                    nc: 2,
                    nd: 4,
                    nf: 4,
                    nk: 1
                },
                options: o
            }
        );
        let e = ModelSpec::from_orders(Family::Arx, &[4, 2], 1, o).unwrap_err();
        assert_eq!(
            e.to_string(),
            "orders = 4,2 gives 2 number(s); expected 3: na,nb,nk"
        );
        let e = ModelSpec::from_orders(Family::OutputError, &[2, 2, 1], 2, o).unwrap_err();
        assert_eq!(
            e.to_string(),
            "inputs = 2 given, but oe models take one input"
        );
        let e = ModelSpec::from_orders(Family::Armax, &[2, 2, -1, 1], 1, o).unwrap_err();
        assert_eq!(e.to_string(), "orders: nc = -1 must be between 0 and 1000");
    }
}
