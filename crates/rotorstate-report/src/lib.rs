//! SVG plots and HTML reports from rotorstate results.
//!
//! Plots are self-contained SVG strings (text as SVG `<text>`, no fonts embedded), so they can
//! be written to a file or inlined in an HTML page that needs no network.
#![warn(missing_docs)]

pub mod campbell;
pub mod plot;
pub mod render;
pub mod spillover;
pub mod study;
pub mod validation;

pub use plot::{LineChart, PlotError, Series};
