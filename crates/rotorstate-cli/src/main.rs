//! The `rotorstate` command-line tool.
fn main() {}
