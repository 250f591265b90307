//! One module per subcommand.

pub mod preset;
