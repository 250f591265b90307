//! Rotor geometry, air and flight condition, strip aerodynamics, inflow, pitch inputs, the
//! swashplate and multiblade transforms and hub loads (docs/model.md §5).

pub mod aero;
mod error;
pub mod hub;
pub mod inflow;
mod params;
pub mod pitch;
pub mod transforms;

pub use aero::{SpanIntegrals, StripAerodynamics};
pub use error::RotorError;
pub use hub::{hub_loads, HubLoads};
pub use inflow::{glauert_inflow, momentum_inflow};
pub use params::{AirConfig, FlightConfig, FlightParams, Inflow, RotorConfig, RotorParams};
pub use pitch::{PitchConfig, PitchInput, PitchSchedule, PitchSeries, PitchSignal, PitchTarget};
pub use transforms::{
    blades_to_swashplate, from_multiblade, multiblade_names, swashplate_to_blades, to_multiblade,
};
