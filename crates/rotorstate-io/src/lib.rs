//! File formats for rotorstate: configuration loading, atomic output files, and (with the
//! simulator) time-series tables in CSV and Parquet.
#![warn(missing_docs)]

pub mod atomic;
pub mod config;
pub mod elastodyn;
pub mod uff;

pub use atomic::write_atomically;
