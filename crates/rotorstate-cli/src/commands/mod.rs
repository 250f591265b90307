//! One module per subcommand.

pub mod preset;
pub mod simulate;
