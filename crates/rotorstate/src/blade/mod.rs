//! The blade modal model (docs/model.md §1): structural tables or user mode shapes, rotating modes by
//! the FEM ([`fem`]), Southwell coefficients, Campbell data ([`campbell()`], [`CampbellData`]), shape fitting and
//! ElastoDyn export ([`fit`]), design numbers ([`design`]).

pub mod campbell;
pub mod design;
mod error;
pub mod fem;
pub mod fit;
mod modes;
mod params;
mod shape;

pub use campbell::{
    campbell, CampbellData, CampbellSpec, CampbellSweep, Crossing, NearCrossing,
    DEFAULT_CROSSING_MARGIN,
};
pub use design::{DesignNumbers, ThrustNumbers};
pub use error::BladeError;
pub use fem::FemModel;
pub use fit::{approximate_modes, fit_shape, FitOptions, FitStep, ShapeFit};
pub use modes::{BladeModes, Mode};
pub use params::{
    Blade, BladeConfig, Description, Distribution, FrequencySpec, ModalSpec, OneOrMany,
    RootCondition, ShapeConfig,
};
pub use shape::{ModeShape, ShapeCurve};
