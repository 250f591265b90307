//! Errors of the simulator.

use thiserror::Error;

/// Why a simulation cannot be built or run.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimError {
    /// The blade cannot produce modes.
    #[error(transparent)]
    Blade(#[from] crate::blade::BladeError),
    /// The sensors are unusable on the true blade.
    #[error(transparent)]
    Sensor(#[from] crate::sensor::SensorError),
    /// Inflow or pitch input problem.
    #[error(transparent)]
    Rotor(#[from] crate::rotor::RotorError),
    /// A user-chosen step is too coarse for the fastest mode.
    #[error("simulation.substeps = {substeps} gives a step of {step_ms:.4} ms, too coarse for the fastest blade mode ({rate:.1} rad/s): its ω·h = {omega_h:.3} must be at most {limit} (use more substeps, or omit simulation.substeps to choose them automatically)")]
    StepTooCoarse {
        /// Substeps given.
        substeps: usize,
        /// Resulting step, ms.
        step_ms: f64,
        /// Fastest eigenvalue magnitude, rad/s.
        rate: f64,
        /// `ω h`.
        omega_h: f64,
        /// The limit on `ω h`.
        limit: f64,
    },
    /// The periodic response does not exist (an undamped mode resonant with the rotation).
    #[error("blade {blade} has no periodic response to the pilot controls (an undamped mode at a multiple of the rotor speed?); use initial.from = \"rest\"")]
    NoPeriodicResponse {
        /// Blade (from 1).
        blade: usize,
    },
    /// The rotor turns so slowly that one revolution of the periodic solution takes more
    /// integration steps than allowed (the work grows as 1/Ω).
    #[error("rotor speed Ω = {speed:e} rad/s is too slow for the steady periodic response: one revolution ({period:.4e} s) takes {steps:.3e} steps of {step_ms:.4} ms (set by the fastest blade mode and the output rate), more than the limit of {limit}; the lowest speed for this blade and step is {min_speed:.4e} rad/s ({min_rpm:.4} rpm)")]
    TooSlow {
        /// Rotor speed, rad/s.
        speed: f64,
        /// Revolution period, s.
        period: f64,
        /// Steps one revolution needs.
        steps: f64,
        /// Step, ms.
        step_ms: f64,
        /// [`crate::sim::MAX_STEPS_PER_REV`].
        limit: usize,
        /// Lowest speed within the limit, rad/s.
        min_speed: f64,
        /// The same in rpm.
        min_rpm: f64,
    },
    /// Trim failed.
    #[error("trim to flight.thrust_coefficient failed: {reason}")]
    Trim {
        /// Why.
        reason: String,
    },
    /// The state became NaN or infinite.
    #[error("the simulation diverged at t = {time:.6} s (the state is not finite): the step is too coarse or the model unstable")]
    NonFinite {
        /// Time, s.
        time: f64,
    },
    /// The output sink failed.
    #[error("writing the output failed: {0}")]
    Sink(#[source] Box<dyn std::error::Error + Send + Sync>),
}
