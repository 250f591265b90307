//! System identification (docs/model.md §6): ARX by streaming QR, prediction-error models
//! (Box–Jenkins, output error, ARMAX), periodic ARX, recursive UDUᵀ least squares with the
//! periodic-coefficient regression of the flap and bending equations, and validation.
//!
//! Models are single-output; ARX and the polynomial models take several inputs.
//! Every estimate comes with a [`FitReport`]: loss `V = (1/N)Σε²`, `FPE = V(1+d/N)/(1−d/N)`,
//! `AIC = N ln V + 2d`, parameter covariance, and two fits that are never confused —
//! one-step *prediction* (uses measured past outputs) and *simulation* (inputs only).

mod arx;
mod azimuth;
mod data;
mod error;
mod fit;
mod lagged;
mod model;
mod parx;
mod pem;
mod periodic;
mod pipeline;
pub mod qr;
mod report;
mod rls;
mod validation;

pub use arx::{
    arx, arx_one_step, arx_order_search, select_order, ArxAccumulator, ArxFit, ArxOrders,
    OrderCriterion, OrderRow, MAX_ORDER,
};
pub use azimuth::{AzimuthSource, RotorAzimuth};
pub use data::{IoData, MAX_SUM_SQUARES};
pub use error::IdentError;
pub use fit::{Family, Fit, Identified, ModelSpec, SearchReport, MAX_USER_ORDER};
pub use model::{fit_percent, FitReport, PolyModel};
pub use parx::{
    parx, parx_order_search, resample_to_azimuth, ParxFit, ParxForm, ParxOrderRow, MAX_PARX_PERIOD,
};
pub use pem::{armax, bj, oe, pem, Convergence, PemFit, PemOptions, PemOrders};
pub use periodic::{
    fit_periodic, FourierCoefficient, ModeCoefficients, PeriodicFit, PeriodicRegression,
    PeriodicSamples, PeriodicSpec, MAX_PERIODIC_HARMONICS, MAX_PERIODIC_MODES,
};
pub use pipeline::{IdentModel, IdentSpec, PeriodicBlade, Signals, MAX_BLADES, VALIDATION_LAGS};
pub use report::{FitFigures, FittedModel, IdentReport, Parameter, Pole, RotorFigures};
pub use rls::{min_eigenvalue_sym, CovarianceRls, UduRls};
pub use validation::{
    residual_autocorrelation, residual_input_correlation, validate, CorrelationTest, Validation,
    BAND_99,
};
