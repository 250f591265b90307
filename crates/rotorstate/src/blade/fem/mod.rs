//! Rotating modes of a structural blade by Hermite-cubic finite elements (MODEL.md §1.2).

use super::{Blade, BladeError, BladeModes};

/// Rotating modes of a structural blade at rotor speed `omega` (rad/s).
pub fn structural_modes(_blade: &Blade, _omega: f64) -> Result<BladeModes, BladeError> {
    Err(BladeError::Eigen {
        reason: "FEM under construction".into(),
    })
}
