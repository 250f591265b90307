//! File formats for rotorstate: configuration loading, atomic output files, raw telemetry and
//! tagged-word files, UFF 58, OpenFAST ElastoDyn blade files, and (with the simulator)
//! time-series tables in CSV and Parquet.
#![warn(missing_docs)]

pub mod atomic;
pub mod config;
pub mod elastodyn;
pub mod impact;
pub mod record;
pub mod table;
pub mod telemetry;
pub mod timeseries;
pub mod uff;

pub use atomic::write_atomically;
