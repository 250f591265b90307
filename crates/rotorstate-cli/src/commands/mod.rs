//! One module per subcommand.

pub mod blade;
pub mod preset;
pub mod sensors;
