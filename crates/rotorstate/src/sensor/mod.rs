//! The blade-mounted accelerometer (docs/model.md §2): measurement model, characteristic parameters,
//! modal sensitivity matrix and the sensor polynomial matrix `D(s)`.

mod error;
mod model;
mod params;

pub use error::SensorError;
pub use model::{condition_number, SensitivityReport, SensorArray};
pub use params::{check_stations, stations_or_configured, SensorConfig, StationConfig};

#[cfg(test)]
mod tests;
