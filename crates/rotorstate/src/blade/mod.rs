//! The blade modal model (MODEL.md §1): structural tables or user mode shapes, rotating modes by
//! the FEM, Southwell coefficients, design numbers.

mod error;
pub mod fem;
mod modes;
mod params;
mod shape;

pub use error::BladeError;
pub use modes::{BladeModes, Mode};
pub use params::{
    Blade, BladeConfig, Description, Distribution, FrequencySpec, ModalSpec, OneOrMany,
    RootCondition, ShapeConfig,
};
pub use shape::{ModeShape, ShapeCurve};
