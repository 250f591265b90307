//! What the command line prints: each result type of the library as JSON (`serde_json::Value`,
//! the shape `--json` promises) and as the text a person reads in a terminal. One module per
//! command; the CLI parses arguments, makes one library call and prints what these return, so
//! a Python binding or the live service can print the same words.

pub mod blade;
pub mod campbell;
pub mod design_filter;
pub mod estimate;
pub mod fit_shape;
pub mod format;
pub mod identify;
pub mod place;
pub mod sensors;
pub mod spillover;
