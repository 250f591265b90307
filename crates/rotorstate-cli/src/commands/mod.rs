//! One module per subcommand.

pub mod blade;
pub mod calibrate;
pub mod campbell;
pub mod daq;
pub mod data;
pub mod estimate;
pub mod estimators;
pub mod fit_shape;
pub mod identify;
pub mod import;
pub mod modal_test;
pub mod preset;
pub mod replay;
pub mod resample;
pub mod sensors;
pub mod serve;
pub mod simulate;
pub mod spectrum;
pub mod study;
