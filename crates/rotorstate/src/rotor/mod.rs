//! Rotor geometry, air and flight condition (MODEL.md §5); aerodynamics and the swashplate and
//! multiblade transforms come with the simulator.

mod params;

pub use params::{AirConfig, FlightConfig, FlightParams, Inflow, RotorConfig, RotorParams};
