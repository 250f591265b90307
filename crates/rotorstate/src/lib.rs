//! # rotorstate — what the blades of a spinning rotor are doing
//!
//! The core library: blade modal models, the blade-mounted accelerometer, rotor simulation,
//! state estimators, spillover and sensor placement, identification and spectral analysis.
//! It does no file I/O and prints nothing; files live in `rotorstate-io`, plots and reports in
//! `rotorstate-report`, the command line in `rotorstate-cli`.
//!
//! ## Conventions (docs/model.md §0)
//!
//! - **Units**: SI everywhere inside the library (m, kg, s, rad, N). Configuration files may write
//!   a quantity as a string with a unit (`"2 ft"`, `"4.05 Hz"`, `"8 deg"`); see [`config::units`].
//!   Rotor speed `Ω` and modal frequencies `ω` are circular, in rad/s.
//! - **Radii**: `r` is measured from the rotation axis; `R` is the rotor radius, `e` the flap hinge
//!   offset (articulated) or point of fixity (hingeless), `r0 ≥ e` the aerodynamic root cut-out.
//!   `ξ = (r − e)/(R − e)` is the span fraction from the blade root to the tip.
//! - **Modes**: the out-of-plane deflection of a blade is `z(r, t) = R Σ_j η_j(r) q_j(t)`, so `η`
//!   is dimensionless (deflection over `R` per unit modal coordinate). Computed elastic modes are
//!   normalised to `η(R) = 1`; the rigid flap is `η = (r − e)/R` with `q = β` in rad.
//!   `η' = dη/dr` is in 1/m.
//! - **Azimuth**: `ψ = Ωt` of the reference blade; blade `k = 1..b` sits at `ψ_k = ψ + 2π(k−1)/b`.
//!   Blades, modes and sensors are numbered from 1 in everything a user sees, from 0 in code.
//! - **Sensors**: accelerometer stations are radii `x` in m inside the library; users give radius
//!   fractions `x/R` (or span fractions in configuration files).
//! - **Spectra** ([`spectral`], docs/model.md §7): scipy.signal's conventions — one-sided, `density`
//!   (unit²/Hz) or `spectrum` (unit²) scaling, `csd(x, y) = ⟨conj(X)·Y⟩`, so `H1 = G_uy/G_uu`
//!   has phase `−ωτ` for a delay `τ`. Harmonics per revolution: `x(ψ) = a_0 + Σ Re(a_n e^{jnψ})`.
//! - **Identification** ([`ident`], docs/model.md §6): polynomials in `q⁻¹` ([`lti`]); *prediction*
//!   uses measured past outputs, *simulation* inputs only — the two fits are reported apart.
//!
//! ## Usage
//!
//! ```
//! use rotorstate::scenario::Config;
//!
//! let setup = Config::preset("prdl").unwrap().check().unwrap();
//! let modes = setup.blade.modes_at(setup.rotor.speed()).unwrap();
//! // Thesis: flap frequency ratio 1.38 at 4.05 Hz.
//! assert!((modes.frequency_ratio(0) - 1.38).abs() < 0.01);
//! ```
#![warn(missing_docs)]
#![deny(clippy::float_cmp)]
// `!(x > 0.0)` is the idiom that also rejects NaN, used on purpose in every check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod blade;
pub mod config;
pub mod daq;
pub mod error;
pub mod estimate;
pub mod ident;
pub mod lti;
pub mod modal_test;
pub mod numerics;
pub mod placement;
pub mod record;
pub mod rotor;
pub mod scenario;
pub mod sensor;
pub mod sim;
pub mod spectral;
pub mod spillover;
pub mod study;
#[cfg(test)]
pub(crate) mod testing;

pub use error::Error;
