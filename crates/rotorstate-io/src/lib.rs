//! File formats for rotorstate: configuration loading, atomic output files, raw telemetry and
//! tagged-word files, UFF 58, OpenFAST ElastoDyn blade files, and sampled data as
//! [`rotorstate::record::Record`]s in CSV and Parquet ([`record`]: the readers and the one
//! streaming Record writer). The readers of Records, UFF files, configurations, pitch series and
//! blade files open their files through [`input`]: special files are refused, and what is read
//! is bounded by the file's real size (`telemetry` does not yet).
#![warn(missing_docs)]

pub mod atomic;
pub mod balance;
pub mod config;
pub mod decode;
pub mod elastodyn;
pub mod frames_parquet;
pub mod impact;
pub mod input;
pub mod pitch;
pub mod record;
pub mod simulate;
pub mod telemetry;
pub mod uff;

pub use atomic::write_atomically;
pub use input::{open_input, read_input, read_input_text, InputError};
