//! The rotor model in OpenFAST's modular form: immutable [`Model`] parameters, a continuous state
//! (a flat slice, see [`Model::state_len`]), an [`Input`], an [`Output`] and scratch [`Misc`];
//! [`Model::derivative`] and [`Model::calc_output`] (docs/model.md §5).
//!
//! **Equations.** Blade `k`, modes `j = 1..N` with shapes `η_j` (dimensionless), `z = R Σ η_j q_j`:
//! `R M_j (q̈_j + 2ζ_j ω_j q̇_j + ω_j² q_j) = Q_j`, `M_j = ∫_e^R m η_j² dr + m_tip η_j(R)²`,
//! `Q_j = ∫_{r0}^R η_j L dr` (see [`crate::rotor::aero`] for `L`). The factor `R` that
//! `z = R Σ η_j q_j` puts on the inertia is easy to drop (the source restatement did, see
//! docs/model.md §12); for the rigid flap `Q/(R M) = M_aero/I_b`, which is right.
//!
//! **Mode coupling.** The modes are taken as the blade's normal modes: the mass matrix is
//! diagonal and each mode keeps its own frequency `ω_j` (stiffness `R M_j ω_j²`, with the
//! centrifugal stiffening of the Southwell form inside `ω_j`). This is exact for FEM modes, which
//! are mass-orthogonal; for user shapes that are not, the neglected inertial coupling
//! `∫ m η_i η_j dr / sqrt(M_i M_j)` is reported by [`Model::mass_coupling`]. Aerodynamic coupling
//! between modes is kept in full. Blades are independent of each other (uniform inflow held
//! constant during a run, no hub motion).
//!
//! **Units of q**: rad for a rigid flap (`η = (r − e)/R`, `q = β`); tip deflection over `R` for
//! computed elastic modes (`η(R) = 1`); for user shapes, whatever scale the shape gives.

use crate::blade::BladeModes;
use crate::numerics::{gauss_legendre, integrate};
#[cfg(doc)]
use crate::rotor::hub_loads;
use crate::rotor::{HubLoads, SpanIntegrals, StripAerodynamics};

/// Inputs of the model at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Input {
    /// Pitch of each blade at the rotation axis (twist excluded), rad, blade frame.
    pub pitch: Vec<f64>,
    /// Uniform inflow ratio `λ`, positive down through the disc, dimensionless.
    pub inflow: f64,
}

/// Outputs of the model at one instant (all blades).
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// Time, s.
    pub time: f64,
    /// Azimuth of the reference blade `ψ`, rad (not wrapped).
    pub azimuth: f64,
    /// Pitch per blade, rad.
    pub pitch: Vec<f64>,
    /// Modal coordinates `q_{k,j}`, blade-major (`k·N + j`); units of q.
    pub q: Vec<f64>,
    /// Modal rates, 1/s.
    pub qd: Vec<f64>,
    /// Modal accelerations, 1/s².
    pub qdd: Vec<f64>,
    /// Root vertical shear `S_k = ∫ (L − m z̈) dr`, N, positive up.
    pub shear: Vec<f64>,
    /// Out-of-plane moment about the rotation axis `∫ r (L − m z̈) dr`, N·m.
    pub moment: Vec<f64>,
    /// Fixed-frame hub loads.
    pub hub: HubLoads,
}

/// Scratch space of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Misc {
    forces: Vec<f64>,
}

/// Immutable parameters of the rotor model, with every spanwise integral precomputed.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    blades: usize,
    modes: usize,
    radius: f64,
    omega: f64,
    /// Reference azimuth at `t = 0`, rad.
    pub(super) azimuth0: f64,
    aero: StripAerodynamics,
    /// `ω_j²`, rad²/s², per mode.
    pub(super) omega2: Vec<f64>,
    /// `2ζ_j ω_j`, 1/s, per mode.
    pub(super) two_zeta_omega: Vec<f64>,
    /// `1/(R M_j)`, 1/(kg·m), per mode.
    pub(super) inv_r_mass: Vec<f64>,
    /// `∫ m η_j dr + m_tip η_j(R)`, kg, per mode.
    pub(super) shear_mass: Vec<f64>,
    /// `∫ r m η_j dr + m_tip R η_j(R)`, kg·m, per mode.
    pub(super) moment_mass: Vec<f64>,
    mass_coupling: f64,
    fastest_rate: f64,
    blade_modes: BladeModes,
    /// `(sin, cos)` of each blade's offset `2πk/b`, to rotate `ψ` into `ψ_k` without trigonometry.
    pub(super) offsets: Vec<(f64, f64)>,
}

/// `(sin, cos)` of `a + b` from those of `a` and `b`.
#[inline]
pub fn rotate(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.1 + a.1 * b.0, a.1 * b.1 - a.0 * b.0)
}

/// Mass data of a blade the model needs: `m(r)` (kg/m) and the tip mass (kg).
pub struct MassData<'a> {
    /// Mass per length at radius `r`, kg/m.
    pub mass_per_length: &'a dyn Fn(f64) -> f64,
    /// Tip mass at `R`, kg.
    pub tip_mass: f64,
}

impl Model {
    /// The model of `blades` identical blades with `modes` (at the rotor speed), mass data, air
    /// density `rho` (kg/m³), chord (m), lift slope (1/rad), root cut-out `r0` (m), advance ratio
    /// `mu`, linear twist (rad) and reference azimuth at `t = 0` (rad).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        blades: usize,
        modes: &BladeModes,
        mass: MassData<'_>,
        rho: f64,
        chord: f64,
        lift_slope: f64,
        root_cutout: f64,
        mu: f64,
        twist: f64,
        azimuth0: f64,
    ) -> Model {
        let n = modes.count();
        let (radius, omega, e) = (modes.radius, modes.rotor_speed, modes.root);
        let span = SpanIntegrals::new(modes, root_cutout);
        let aero = StripAerodynamics::new(rho, chord, lift_slope, omega, radius, mu, twist, span);
        let rule = gauss_legendre(crate::rotor::aero::SPAN_GAUSS_POINTS);
        let panels = crate::rotor::aero::SPAN_PANELS;
        let m = mass.mass_per_length;
        let tip: Vec<f64> = modes
            .modes
            .iter()
            .map(|md| md.shape.value(radius))
            .collect();
        let mass_int =
            |f: &dyn Fn(f64) -> f64| integrate(e, radius, panels, &rule, |r| m(r) * f(r));
        let mut shear_mass = Vec::with_capacity(n);
        let mut moment_mass = Vec::with_capacity(n);
        for (j, md) in modes.modes.iter().enumerate() {
            shear_mass.push(mass_int(&|r| md.shape.value(r)) + mass.tip_mass * tip[j]);
            moment_mass
                .push(mass_int(&|r| r * md.shape.value(r)) + mass.tip_mass * radius * tip[j]);
        }
        let mut coupling = 0.0f64;
        for i in 0..n {
            for j in 0..i {
                let (a, b) = (&modes.modes[i], &modes.modes[j]);
                let mij = mass_int(&|r| a.shape.value(r) * b.shape.value(r))
                    + mass.tip_mass * tip[i] * tip[j];
                coupling =
                    coupling.max(mij.abs() / (a.generalised_mass * b.generalised_mass).sqrt());
            }
        }
        let inv_r_mass: Vec<f64> = modes
            .modes
            .iter()
            .map(|md| 1.0 / (radius * md.generalised_mass))
            .collect();
        // Fastest eigenvalue magnitude of a mode: sqrt(ω² + c²), c its aerodynamic damping rate
        // ½ρcaΩR B¹_jj/(R M_j) plus structural 2ζω (hover; forward flight adds O(μ) terms).
        let half_rho_c_a = 0.5 * rho * chord * lift_slope;
        let fastest_rate = modes
            .modes
            .iter()
            .enumerate()
            .map(|(j, md)| {
                let c = half_rho_c_a * omega * radius * aero.span().b(j, j)[1] * inv_r_mass[j]
                    + 2.0 * md.damping_ratio * md.frequency;
                (md.frequency.powi(2) + c * c).sqrt()
            })
            .fold(0.0, f64::max);
        Model {
            blades,
            modes: n,
            radius,
            omega,
            azimuth0,
            aero,
            omega2: modes
                .modes
                .iter()
                .map(|md| md.frequency * md.frequency)
                .collect(),
            two_zeta_omega: modes
                .modes
                .iter()
                .map(|md| 2.0 * md.damping_ratio * md.frequency)
                .collect(),
            inv_r_mass,
            shear_mass,
            moment_mass,
            mass_coupling: coupling,
            fastest_rate,
            blade_modes: modes.clone(),
            offsets: (0..blades)
                .map(|k| crate::record::blade_azimuth(0.0, k + 1, blades).sin_cos())
                .collect(),
        }
    }

    /// Number of blades `b`.
    pub fn blades(&self) -> usize {
        self.blades
    }
    /// Modes per blade `N`.
    pub fn modes(&self) -> usize {
        self.modes
    }
    /// Rotor speed `Ω`, rad/s.
    pub fn rotor_speed(&self) -> f64 {
        self.omega
    }
    /// Rotor radius `R`, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// The blade modes the model was built on.
    pub fn blade_modes(&self) -> &BladeModes {
        &self.blade_modes
    }
    /// The aerodynamics.
    pub fn aerodynamics(&self) -> &StripAerodynamics {
        &self.aero
    }
    /// Length of the state vector, `2 N b`: blade `k` holds `q` at `[2Nk, 2Nk + N)` and `q̇` at
    /// `[2Nk + N, 2N(k + 1))`.
    pub fn state_len(&self) -> usize {
        2 * self.modes * self.blades
    }
    /// Largest normalised inertial coupling `|∫ m η_i η_j| / sqrt(M_i M_j)` between two modes,
    /// neglected by the model (0 for mass-orthogonal modes).
    pub fn mass_coupling(&self) -> f64 {
        self.mass_coupling
    }
    /// Largest eigenvalue magnitude of a blade mode including aerodynamic and structural damping
    /// (hover estimate), rad/s: what limits the step.
    pub fn fastest_rate(&self) -> f64 {
        self.fastest_rate
    }
    /// Azimuth of the reference blade at time `t` (s): `ψ = ψ_0 + Ωt`, rad.
    #[inline]
    pub fn azimuth(&self, t: f64) -> f64 {
        self.azimuth0 + self.omega * t
    }
    /// Azimuth of blade `k` (from 0) at time `t`: `ψ_k = ψ + 2πk/b`, rad.
    #[inline]
    pub fn blade_azimuth(&self, k: usize, t: f64) -> f64 {
        crate::record::blade_azimuth(self.azimuth(t), k + 1, self.blades)
    }
    /// `R ∫ m η_j dr + m_tip R η_j(R)`: root shear per unit `q̈_j`, kg·m.
    pub fn shear_mass(&self) -> &[f64] {
        &self.shear_mass
    }

    /// Scratch space for this model.
    pub fn misc(&self) -> Misc {
        Misc {
            forces: vec![0.0; self.modes + 2],
        }
    }

    /// An output buffer for this model.
    pub fn output(&self) -> Output {
        let bn = self.blades * self.modes;
        Output {
            time: 0.0,
            azimuth: 0.0,
            pitch: vec![0.0; self.blades],
            q: vec![0.0; bn],
            qd: vec![0.0; bn],
            qdd: vec![0.0; bn],
            shear: vec![0.0; self.blades],
            moment: vec![0.0; self.blades],
            hub: HubLoads::default(),
        }
    }

    /// `(sin ψ_k, cos ψ_k)` of blade `k` from `(sin ψ, cos ψ)` of the reference blade.
    #[inline]
    pub fn blade_sin_cos(&self, k: usize, reference: (f64, f64)) -> (f64, f64) {
        rotate(reference, self.offsets[k])
    }

    /// State derivative of blade `k` alone at azimuth `(sin ψ_k, cos ψ_k)`: `x_k = [q, q̇]`
    /// (2N), pitch `theta` (rad), inflow `lambda`, into `dx_k = [q̇, q̈]`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn blade_derivative(
        &self,
        sin_cos: (f64, f64),
        x_k: &[f64],
        theta: f64,
        lambda: f64,
        misc: &mut Misc,
        dx_k: &mut [f64],
    ) {
        let n = self.modes;
        let (q, qd) = x_k.split_at(n);
        let forces = &mut misc.forces[..n];
        self.aero
            .weighted_lift(sin_cos, theta, lambda, q, qd, forces);
        let (dq, dqd) = dx_k.split_at_mut(n);
        dq.copy_from_slice(qd);
        for j in 0..n {
            dqd[j] = forces[j] * self.inv_r_mass[j]
                - self.two_zeta_omega[j] * qd[j]
                - self.omega2[j] * q[j];
        }
    }

    /// State derivative `ẋ = f(t, x, u)` of the whole rotor.
    ///
    /// # Panics
    /// If `x`, `dx` are not [`Self::state_len`] long or the input has the wrong number of blades.
    #[track_caller]
    #[inline]
    pub fn derivative(&self, t: f64, x: &[f64], input: &Input, misc: &mut Misc, dx: &mut [f64]) {
        let m = 2 * self.modes;
        assert!(
            x.len() == self.state_len() && dx.len() == x.len() && input.pitch.len() == self.blades
        );
        let reference = self.azimuth(t).sin_cos();
        for k in 0..self.blades {
            self.blade_derivative(
                self.blade_sin_cos(k, reference),
                &x[k * m..(k + 1) * m],
                input.pitch[k],
                input.inflow,
                misc,
                &mut dx[k * m..(k + 1) * m],
            );
        }
    }

    /// Root shear (N) and moment about the axis (N·m) of a blade at azimuth
    /// `(sin ψ_k, cos ψ_k)`, its modal accelerations written into `qdd_k`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn blade_output(
        &self,
        sin_cos: (f64, f64),
        x_k: &[f64],
        theta: f64,
        lambda: f64,
        misc: &mut Misc,
        qdd_k: &mut [f64],
    ) -> (f64, f64) {
        let n = self.modes;
        let (q, qd) = x_k.split_at(n);
        self.aero
            .weighted_lift(sin_cos, theta, lambda, q, qd, &mut misc.forces);
        let f = &misc.forces;
        let (mut shear, mut moment) = (f[n], f[n + 1]);
        for j in 0..n {
            let a =
                f[j] * self.inv_r_mass[j] - self.two_zeta_omega[j] * qd[j] - self.omega2[j] * q[j];
            qdd_k[j] = a;
            shear -= self.radius * self.shear_mass[j] * a;
            moment -= self.radius * self.moment_mass[j] * a;
        }
        (shear, moment)
    }

    /// All outputs at time `t` for state `x` and input `input`.
    ///
    /// # Panics
    /// As [`Self::derivative`].
    #[track_caller]
    pub fn calc_output(&self, t: f64, x: &[f64], input: &Input, misc: &mut Misc, out: &mut Output) {
        let n = self.modes;
        assert!(x.len() == self.state_len() && input.pitch.len() == self.blades);
        out.time = t;
        out.azimuth = self.azimuth(t);
        out.pitch.copy_from_slice(&input.pitch);
        let reference = out.azimuth.sin_cos();
        for k in 0..self.blades {
            let xk = &x[2 * n * k..2 * n * (k + 1)];
            out.q[n * k..n * (k + 1)].copy_from_slice(&xk[..n]);
            out.qd[n * k..n * (k + 1)].copy_from_slice(&xk[n..]);
            let (s, m) = self.blade_output(
                self.blade_sin_cos(k, reference),
                xk,
                input.pitch[k],
                input.inflow,
                misc,
                &mut out.qdd[n * k..n * (k + 1)],
            );
            out.shear[k] = s;
            out.moment[k] = m;
        }
        // Σ_k S_k and Σ_k M_k (sin ψ_k, cos ψ_k), as [`hub_loads`] but without trigonometry.
        let mut hub = HubLoads::default();
        for k in 0..self.blades {
            let (sn, cs) = self.blade_sin_cos(k, reference);
            hub.fz += out.shear[k];
            hub.mx += out.moment[k] * sn;
            hub.my += out.moment[k] * cs;
        }
        out.hub = hub;
    }
}
