//! Hub loads in the fixed frame from the root loads of each blade (docs/model.md §5).
//!
//! Blade `k` transmits the vertical root shear `S_k = ∫_e^R (L − m z̈) dr` (N, positive up) and
//! the out-of-plane moment about the rotation axis `M_k = ∫_e^R r (L − m z̈) dr` (N·m); the fixed
//! frame sees `F_z = Σ_k S_k`, in which only multiples of `b`/rev survive for identical blades,
//! and the hub moments `M_x = Σ_k M_k sin ψ_k`, `M_y = Σ_k M_k cos ψ_k` (docs/model.md §5's
//! definition: `M_x` is positive when the blades at `ψ = 90°` (advancing side) lift more, `M_y`
//! positive when the blade over the tail (`ψ = 0`) lifts more). Centrifugal forces are in the
//! plane of rotation and do not enter.

/// Fixed-frame hub loads.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HubLoads {
    /// Vertical force `F_z = Σ_k S_k`, N, positive up (thrust).
    pub fz: f64,
    /// Roll moment `M_x = Σ_k M_k sin ψ_k`, N·m.
    pub mx: f64,
    /// Pitch moment `M_y = Σ_k M_k cos ψ_k`, N·m.
    pub my: f64,
}

/// Hub loads from root shears `shear` (N) and moments `moment` (N·m) of the blades, reference
/// blade at azimuth `psi` (rad).
///
/// # Panics
/// If the slices differ in length.
#[track_caller]
pub fn hub_loads(shear: &[f64], moment: &[f64], psi: f64) -> HubLoads {
    assert_eq!(
        shear.len(),
        moment.len(),
        "one shear and one moment per blade"
    );
    let mut h = HubLoads::default();
    for (k, (s, m)) in shear.iter().zip(moment).enumerate() {
        let (sn, cs) = (crate::record::blade_azimuth(psi, k + 1, shear.len())).sin_cos();
        h.fz += s;
        h.mx += m * sn;
        h.my += m * cs;
    }
    h
}
