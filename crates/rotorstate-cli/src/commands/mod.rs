//! One module per subcommand.

pub mod blade;
pub mod campbell;
pub mod fit_shape;
pub mod preset;
pub mod sensors;
