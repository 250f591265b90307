//! Rotating modes of a structural blade by Hermite-cubic finite elements (docs/model.md §1.2):
//! the assembled model ([`FemModel`], built once, solved at many speeds) and the banded
//! generalised eigen-solver with its dense oracle ([`band`]).

pub mod band;
mod model;

pub use band::{dense_eigenpairs, lowest_eigenpairs, EigenInfo, EigenPairs, SymBand};
pub use model::{structural_modes, FemModel};
