//! SVG plots and HTML reports.
#![warn(missing_docs)]
