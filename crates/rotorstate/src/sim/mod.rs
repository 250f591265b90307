//! Time-domain rotor simulation (docs/model.md §5) with the measurement chain of §2.
//!
//! `b` blades × `N` modes with structural damping and quasi-steady strip aerodynamics
//! ([`crate::rotor::aero`]), uniform inflow (given, or momentum theory iterated with the periodic
//! thrust), advance ratio, shaft tilt, twist, collective and cyclic pitch with optional trim, and
//! individual / higher-harmonic pitch inputs ([`crate::rotor::pitch`]). The run starts on the
//! steady periodic response ([`periodic`]) unless told otherwise, integrates with a fixed-step
//! method chosen by [`Integrator`], and streams rows (states, accelerations after the
//! [`measurement`] chain, hub loads) to a [`SampleSink`].
//!
//! The run's inner loop holds the blades as SIMD lanes (AVX when the CPU has it) and does the
//! floating-point operations of [`Model::derivative`], [`Model::calc_output`] and [`Stepper`] in
//! their order, so a run gives those functions' results bit for bit (tested); they stay the
//! readable reference, and the steady-state search uses them.
//!
//! ```
//! use rotorstate::scenario::Config;
//! use rotorstate::sim::{MemorySink, Simulation};
//!
//! let setup = Config::preset_with_overrides("prdl", &["simulation.duration=0.2".into()])
//!     .unwrap()
//!     .check()
//!     .unwrap();
//! let mut sim = Simulation::new(&setup).unwrap();
//! let mut sink = MemorySink::new(sim.columns());
//! let summary = sim.run(&mut sink, &mut |_| {}).unwrap();
//! assert_eq!(sink.rows(), 201);
//! assert!(summary.thrust_coefficient > 0.0);
//! ```

mod error;
pub mod integrator;
mod kernel;
pub mod measurement;
pub mod model;
pub mod params;
pub mod periodic;
mod run;

pub use error::SimError;
pub use integrator::{Integrator, Stepper};
pub use model::{Input, Misc, Model, Output};
pub use params::{
    AdcSpec, InitialConfig, InitialSpec, InitialStart, MeasurementConfig, MeasurementSpec,
    SimulationConfig, SimulationSpec,
};
pub use periodic::{SteadyState, MAX_STEPS_PER_REV};
pub use run::{
    MemorySink, NullSink, RunSummary, SampleSink, Simulation, SimulationInput, BLOCK_ROWS,
    MAX_OMEGA_H,
};

#[cfg(test)]
mod tests;
