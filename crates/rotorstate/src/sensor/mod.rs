//! The blade-mounted accelerometer (MODEL.md §2): measurement model, characteristic parameters,
//! modal sensitivity matrix and the sensor polynomial matrix `D(s)`.

mod error;
mod params;

pub use error::SensorError;
pub use params::{check_stations, SensorConfig, StationConfig};
