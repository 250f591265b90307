//! The simulator's inner loop with the blades as SIMD lanes.
//!
//! [`Model::derivative`] and [`Model::calc_output`] evaluate one blade at a time through
//! [`crate::rotor::StripAerodynamics::weighted_lift`]; they stay the reference. The run uses this
//! kernel instead, which does **the same floating-point operations in the same order** — so its
//! results are bit for bit those of the reference (tested below) — but
//!
//! - holds the state of [`LANES`] blades side by side in a [`Lane`] (`x[g·2N + m].0[l]` is state
//!   component `m` of blade `g·LANES + l`; `m < N` the modal coordinates, `m ≥ N` their rates;
//!   blades past `b` pad the last group and are never read), so that every operation of the
//!   right-hand side is one vector operation over the blades: the modal matrices are the same
//!   for every blade and are broadcast, only `sin ψ_k`, `cos ψ_k` and `θ_k` differ from lane to
//!   lane;
//! - is compiled for each mode count from 1 to 6 (loops unrolled, no bounds checks, everything
//!   in registers), and once for any count up to [`MAX_MODES`];
//! - drops the forward-flight terms in hover (`μ = 0`), where they are exact zeros
//!   (`μR sin ψ_k = 0` and `μR² cos ψ_k q_j = 0`), which changes no value (at most the sign of
//!   an exact zero);
//! - computes `(sin ψ, cos ψ)` once per distinct stage time (RK4 evaluates `t + h/2` twice, and an
//!   output instant is the next step's first stage), and with the pilot controls alone (no
//!   `[[pitch]]` input) the blade pitch `θ_k = θ_0 + θ_1c cos ψ_k + θ_1s sin ψ_k` in the lanes
//!   from the same sines, as [`PitchSchedule::pitch`] does;
//! - runs on 256-bit AVX vectors (`core::arch` intrinsics) when the CPU has AVX, detected at run
//!   time, and on plain arrays otherwise; no fused multiply-add is used, so the instruction set
//!   does not change the rounding.
//!
//! No allocation after [`Kernel::new`].

use std::ops::{Add, Index, IndexMut, Mul, Sub};

use super::integrator::Integrator;
use super::model::{Model, Output};
use crate::numerics::simd::{avx_dispatch, has_avx};
use crate::rotor::aero::MAX_MODES;
use crate::rotor::{HubLoads, PitchSchedule};
use crate::sensor::SensorArray;

/// Blades per vector group.
pub const LANES: usize = 4;

/// One value per blade of a group of [`LANES`] blades; arithmetic is lane by lane.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[repr(C, align(32))]
pub struct Lane(pub [f64; LANES]);

impl Lane {
    /// All lanes zero.
    pub const ZERO: Lane = Lane([0.0; LANES]);
}

macro_rules! lane_op {
    ($trait:ident, $f:ident, $op:tt) => {
        impl $trait for Lane {
            type Output = Lane;
            #[inline(always)]
            fn $f(self, o: Lane) -> Lane {
                Lane(std::array::from_fn(|l| self.0[l] $op o.0[l]))
            }
        }
        impl $trait<f64> for Lane {
            type Output = Lane;
            #[inline(always)]
            fn $f(self, o: f64) -> Lane {
                Lane(std::array::from_fn(|l| self.0[l] $op o))
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);

/// Arithmetic on the lanes of a group: [`Lane`] itself (portable), or an AVX register.
trait Simd:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
{
    fn splat(v: f64) -> Self;
    fn load(l: &Lane) -> Self;
    fn lane(self) -> Lane;
}

impl Simd for Lane {
    #[inline(always)]
    fn splat(v: f64) -> Lane {
        Lane([v; LANES])
    }
    #[inline(always)]
    fn load(l: &Lane) -> Lane {
        *l
    }
    #[inline(always)]
    fn lane(self) -> Lane {
        self
    }
}

#[cfg(target_arch = "x86_64")]
mod avx {
    //! [`Simd`] on AVX registers. An [`Avx`] value is only ever made inside the AVX copies of
    //! `step_lanes` and `output_lanes` (`avx_dispatch!`, `#[target_feature(enable = "avx")]`),
    //! which run only when the CPU has AVX: that is what makes the intrinsics below sound.

    use std::arch::x86_64::*;
    use std::ops::{Add, Mul, Sub};

    use super::{Lane, Simd};

    #[derive(Clone, Copy)]
    pub(super) struct Avx(__m256d);

    macro_rules! avx_op {
        ($trait:ident, $f:ident, $intrinsic:ident) => {
            impl $trait for Avx {
                type Output = Avx;
                #[inline(always)]
                fn $f(self, o: Avx) -> Avx {
                    // SAFETY: see the module documentation.
                    Avx(unsafe { $intrinsic(self.0, o.0) })
                }
            }
            impl $trait<f64> for Avx {
                type Output = Avx;
                #[inline(always)]
                fn $f(self, o: f64) -> Avx {
                    self.$f(Avx::splat(o))
                }
            }
        };
    }
    avx_op!(Add, add, _mm256_add_pd);
    avx_op!(Sub, sub, _mm256_sub_pd);
    avx_op!(Mul, mul, _mm256_mul_pd);

    impl Simd for Avx {
        #[inline(always)]
        fn splat(v: f64) -> Avx {
            // SAFETY: see the module documentation.
            Avx(unsafe { _mm256_set1_pd(v) })
        }
        #[inline(always)]
        fn load(l: &Lane) -> Avx {
            // SAFETY: see the module documentation; `Lane` is 32-byte aligned.
            Avx(unsafe { _mm256_load_pd(l.0.as_ptr()) })
        }
        #[inline(always)]
        fn lane(self) -> Lane {
            let mut l = Lane::ZERO;
            // SAFETY: see the module documentation; `Lane` is 32-byte aligned.
            unsafe { _mm256_store_pd(l.0.as_mut_ptr(), self.0) };
            l
        }
    }
}

/// A mode count, known at compile time ([`Fixed`]) or not ([`Dynamic`]).
/// `Arr<T>` holds one `T` per mode: exactly `N` for [`Fixed`], so that the per-mode scratch
/// of the right-hand side lives in registers; [`MAX_MODES`] for [`Dynamic`].
trait Dim: Copy {
    type Arr<T: Copy>: Copy + Index<usize, Output = T> + IndexMut<usize>;
    fn n(self) -> usize;
    fn filled<T: Copy>(v: T) -> Self::Arr<T>;
}
#[derive(Clone, Copy)]
struct Fixed<const N: usize>;
impl<const N: usize> Dim for Fixed<N> {
    type Arr<T: Copy> = [T; N];
    #[inline(always)]
    fn n(self) -> usize {
        N
    }
    #[inline(always)]
    fn filled<T: Copy>(v: T) -> [T; N] {
        [v; N]
    }
}
#[derive(Clone, Copy)]
struct Dynamic(usize);
impl Dim for Dynamic {
    type Arr<T: Copy> = [T; MAX_MODES];
    #[inline(always)]
    fn n(self) -> usize {
        self.0
    }
    #[inline(always)]
    fn filled<T: Copy>(v: T) -> [T; MAX_MODES] {
        [v; MAX_MODES]
    }
}

/// Call `$body` with `$d` bound to the mode count of `$n` as a [`Dim`].
macro_rules! with_dim {
    ($n:expr, $d:ident => $body:expr) => {
        match $n {
            1 => {
                let $d = Fixed::<1>;
                $body
            }
            2 => {
                let $d = Fixed::<2>;
                $body
            }
            3 => {
                let $d = Fixed::<3>;
                $body
            }
            4 => {
                let $d = Fixed::<4>;
                $body
            }
            5 => {
                let $d = Fixed::<5>;
                $body
            }
            6 => {
                let $d = Fixed::<6>;
                $body
            }
            n => {
                let $d = Dynamic(n);
                $body
            }
        }
    };
}

/// Per-mode constants: `1/(R M_j)` (1/(kg·m)), `2ζ_j ω_j` (1/s), `ω_j²` (rad²/s²),
/// `R (∫ m η_j dr + m_tip η_j(R))` (kg·m), `R (∫ r m η_j dr + m_tip R η_j(R))` (kg·m²).
#[derive(Debug, Clone, Copy)]
struct ModeConstants {
    inv_r_mass: f64,
    two_zeta_omega: f64,
    omega2: f64,
    r_shear_mass: f64,
    r_moment_mass: f64,
}

/// Constant tables of the model in lane form, the integrator, and scratch.
#[derive(Debug, Clone)]
pub struct Kernel {
    blades: usize,
    groups: usize,
    modes: usize,
    sensors: usize,
    method: Integrator,
    /// Use 256-bit vector instructions when the CPU has AVX (tests switch it off to compare
    /// the baseline path).
    avx: bool,
    /// `μ ≠ 0`: keep the forward-flight terms.
    forward: bool,
    /// `ψ_0` (rad) and `Ω` (rad/s).
    azimuth0: f64,
    omega: f64,
    /// `R`, m.
    radius: f64,
    /// `μR`, m.
    mu_r: f64,
    /// `μR²`, m².
    mu_r_r: f64,
    /// `τ = θ_tw/R` (rad/m) and `2τ`.
    tau: f64,
    two_tau: f64,
    /// `½ρcaΩ²`, kg/(m² s² rad).
    scale: f64,
    /// `R/Ω`, m·s.
    d_scale: f64,
    /// `A_0..A_3` per weight (`η_1..η_N`, `1`, `r`), m^(n+1); `τ A_3` per weight.
    a: Vec<[f64; 4]>,
    tau_a3: Vec<f64>,
    /// `B⁰, B¹, C⁰, C¹` per (weight, mode), index `w·N + j`.
    b0: Vec<f64>,
    b1: Vec<f64>,
    c0: Vec<f64>,
    c1: Vec<f64>,
    mode: Vec<ModeConstants>,
    /// `sin`, `cos` of the blade offsets `2πk/b` per group (zero in padding lanes).
    offset_sin: Vec<Lane>,
    offset_cos: Vec<Lane>,
    /// Sensor matrices `R η_j(x_i)` (m) and `R x_i Ω² η_j'(x_i)` (m/s²), index `i·N + j`.
    inertial: Vec<f64>,
    centrifugal: Vec<f64>,
    /// The state derivative at the last [`Kernel::outputs`] asked to keep it, and that time's
    /// bits: the first stage of the step that starts there.
    first: Vec<Lane>,
    first_at: Option<u64>,
    // Scratch.
    k: [Vec<Lane>; 4],
    tmp: Vec<Lane>,
    theta: Vec<Lane>,
    pitch: Vec<f64>,
    /// The last stage time (its bits) and its `(sin ψ, cos ψ)`.
    cache: (u64, (f64, f64)),
}

/// Which pitch the right-hand side uses: the pilot controls in the lanes, or the lanes filled
/// beforehand from [`PitchSchedule::pitch`].
#[derive(Clone, Copy)]
enum Pitch {
    Controls([f64; 3]),
    Given,
}

/// The per-blade quantities of a group of blades at one instant.
struct BladeLanes<S> {
    sin: S,
    cos: S,
    theta: S,
    /// `μR sin ψ_k`, m.
    mrs: S,
    /// `c_0, c_1, c_2` of [`crate::rotor::aero`] (`c_3 = τ` is the same for all).
    c: [S; 3],
    /// `μR² cos ψ_k`, m².
    f_scale: S,
}

impl Kernel {
    /// The kernel of `model` with `sensors` (true stations) integrated by `method`.
    ///
    /// # Panics
    /// If the model has more than [`MAX_MODES`] modes.
    #[track_caller]
    pub fn new(model: &Model, sensors: Option<&SensorArray>, method: Integrator) -> Kernel {
        let (b, n) = (model.blades(), model.modes());
        assert!(n <= MAX_MODES, "at most {MAX_MODES} modes");
        let groups = b.div_ceil(LANES);
        let aero = model.aerodynamics();
        let span = aero.span();
        let (r, omega, mu) = (aero.radius(), aero.rotor_speed(), aero.advance_ratio());
        let tau = aero.twist_rate();
        let weights = n + 2;
        let mut a = Vec::with_capacity(weights);
        let (mut b0, mut b1, mut c0, mut c1) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for w in 0..weights {
            a.push(span.a(w));
            for j in 0..n {
                let [v0, v1] = span.b(w, j);
                b0.push(v0);
                b1.push(v1);
                let [v0, v1] = span.c(w, j);
                c0.push(v0);
                c1.push(v1);
            }
        }
        let mut offset_sin = vec![Lane::ZERO; groups];
        let mut offset_cos = vec![Lane::ZERO; groups];
        for (k, &(s, c)) in model.offsets.iter().enumerate() {
            offset_sin[k / LANES].0[k % LANES] = s;
            offset_cos[k / LANES].0[k % LANES] = c;
        }
        let s = sensors.map(|a| a.sensor_count()).unwrap_or(0);
        let (mut inertial, mut centrifugal) = (Vec::new(), Vec::new());
        if let Some(arr) = sensors {
            for i in 0..s {
                for j in 0..n {
                    inertial.push(arr.inertial()[(i, j)]);
                    centrifugal.push(arr.centrifugal()[(i, j)]);
                }
            }
        }
        let len = groups * 2 * n;
        Kernel {
            blades: b,
            groups,
            modes: n,
            sensors: s,
            method,
            avx: has_avx(),
            forward: mu != 0.0,
            azimuth0: model.azimuth0,
            omega: model.rotor_speed(),
            radius: r,
            mu_r: mu * r,
            mu_r_r: mu * r * r,
            tau,
            two_tau: 2.0 * tau,
            scale: aero.half_rho_c_a() * omega * omega,
            d_scale: r / omega,
            tau_a3: a.iter().map(|a| tau * a[3]).collect(),
            a,
            b0,
            b1,
            c0,
            c1,
            mode: (0..n)
                .map(|j| ModeConstants {
                    inv_r_mass: model.inv_r_mass[j],
                    two_zeta_omega: model.two_zeta_omega[j],
                    omega2: model.omega2[j],
                    r_shear_mass: r * model.shear_mass[j],
                    r_moment_mass: r * model.moment_mass[j],
                })
                .collect(),
            offset_sin,
            offset_cos,
            inertial,
            centrifugal,
            first: vec![Lane::ZERO; len],
            first_at: None,
            k: std::array::from_fn(|_| vec![Lane::ZERO; len]),
            tmp: vec![Lane::ZERO; len],
            theta: vec![Lane::ZERO; groups],
            pitch: vec![0.0; b],
            cache: (f64::NAN.to_bits(), (0.0, 1.0)),
        }
    }

    /// A zero state in lane form (`groups · 2N` lanes).
    pub fn state(&self) -> Vec<Lane> {
        vec![Lane::ZERO; self.groups * 2 * self.modes]
    }

    /// Fill the lane state `x` from a state in the model's layout ([`Model::state_len`]).
    ///
    /// # Panics
    /// If the lengths are not those of this kernel.
    #[track_caller]
    pub fn load(&self, flat: &[f64], x: &mut [Lane]) {
        let m = 2 * self.modes;
        assert!(flat.len() == self.blades * m && x.len() == self.groups * m);
        x.iter_mut().for_each(|v| *v = Lane::ZERO);
        for (k, xk) in flat.chunks_exact(m).enumerate() {
            for (i, v) in xk.iter().enumerate() {
                x[(k / LANES) * m + i].0[k % LANES] = *v;
            }
        }
    }

    /// Whether every state value of the real blades is finite.
    pub fn finite(&self, x: &[Lane]) -> bool {
        let m = 2 * self.modes;
        (0..self.blades).all(|k| {
            x[(k / LANES) * m..(k / LANES + 1) * m]
                .iter()
                .all(|v| v.0[k % LANES].is_finite())
        })
    }

    /// `(sin ψ, cos ψ)` of the reference azimuth `ψ = ψ_0 + Ωt` at time `t` (s).
    #[inline(always)]
    fn sin_cos(&mut self, t: f64) -> (f64, f64) {
        if self.cache.0 != t.to_bits() {
            self.cache = (t.to_bits(), (self.azimuth0 + self.omega * t).sin_cos());
        }
        self.cache.1
    }

    /// The pitch source at time `t`, filling the lanes from the schedule when it has inputs.
    #[inline(always)]
    fn pitch_at(&mut self, t: f64, schedule: &PitchSchedule) -> Pitch {
        if schedule.inputs().is_empty() {
            return Pitch::Controls(schedule.controls());
        }
        schedule.pitch(t, self.azimuth0 + self.omega * t, &mut self.pitch);
        for (k, p) in self.pitch.iter().enumerate() {
            self.theta[k / LANES].0[k % LANES] = *p;
        }
        Pitch::Given
    }

    /// Advance the lane state `x` from `t` by `h` (s), pitch from `schedule`, inflow ratio
    /// `lambda`: exactly [`super::Stepper::step`] on [`Model::derivative`]. With `reuse_first`,
    /// the first stage is the derivative the last [`Self::outputs`] call kept, which the caller
    /// guarantees was made at this `t` on this very state (it is the same computation).
    ///
    /// # Panics
    /// If `reuse_first` is set but no derivative was kept at `t`.
    #[track_caller]
    pub fn step(
        &mut self,
        t: f64,
        h: f64,
        x: &mut [Lane],
        schedule: &PitchSchedule,
        lambda: f64,
        reuse_first: bool,
    ) {
        if reuse_first {
            assert_eq!(
                self.first_at,
                Some(t.to_bits()),
                "no derivative kept at t = {t}"
            );
            std::mem::swap(&mut self.k[0], &mut self.first);
            self.first_at = None;
        }
        step_lanes(self, t, h, x, schedule, lambda, reuse_first);
    }

    /// [`Kernel::step`] on lanes of vector type `S`, for the model's number of modes.
    #[inline(always)]
    fn step_with<S: Simd>(
        &mut self,
        t: f64,
        h: f64,
        x: &mut [Lane],
        schedule: &PitchSchedule,
        lambda: f64,
        have_first: bool,
    ) {
        with_dim!(self.modes, d => self.step_body::<S, _>(d, t, h, x, schedule, lambda, have_first));
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn step_body<S: Simd, D: Dim>(
        &mut self,
        dim: D,
        t: f64,
        h: f64,
        x: &mut [Lane],
        schedule: &PitchSchedule,
        lambda: f64,
        have_first: bool,
    ) {
        let mut k = std::mem::take(&mut self.k);
        let mut tmp = std::mem::take(&mut self.tmp);
        match self.method {
            Integrator::Rk4 => {
                if !have_first {
                    self.rhs::<S, D>(dim, t, x, schedule, lambda, &mut k[0]);
                }
                axpy::<S>(&mut tmp, x, 0.5 * h, &k[0]);
                self.rhs::<S, D>(dim, t + 0.5 * h, &tmp, schedule, lambda, &mut k[1]);
                axpy::<S>(&mut tmp, x, 0.5 * h, &k[1]);
                self.rhs::<S, D>(dim, t + 0.5 * h, &tmp, schedule, lambda, &mut k[2]);
                axpy::<S>(&mut tmp, x, h, &k[2]);
                self.rhs::<S, D>(dim, t + h, &tmp, schedule, lambda, &mut k[3]);
                let h6 = h / 6.0;
                let [k1, k2, k3, k4] = &k;
                for ((((xi, a), b), c), d) in x.iter_mut().zip(k1).zip(k2).zip(k3).zip(k4) {
                    let (a, b, c, d) = (S::load(a), S::load(b), S::load(c), S::load(d));
                    *xi = (S::load(xi) + (a + (b + c) * 2.0 + d) * h6).lane();
                }
            }
            Integrator::Heun => {
                if !have_first {
                    self.rhs::<S, D>(dim, t, x, schedule, lambda, &mut k[0]);
                }
                axpy::<S>(&mut tmp, x, h, &k[0]);
                self.rhs::<S, D>(dim, t + h, &tmp, schedule, lambda, &mut k[1]);
                let [k1, k2, ..] = &k;
                for ((xi, a), b) in x.iter_mut().zip(k1).zip(k2) {
                    *xi = (S::load(xi) + (S::load(a) + S::load(b)) * (0.5 * h)).lane();
                }
            }
        }
        self.k = k;
        self.tmp = tmp;
    }

    /// `dx = f(t, x)` for all blades: [`Model::derivative`] with the pitch of `schedule`.
    #[inline(always)]
    fn rhs<S: Simd, D: Dim>(
        &mut self,
        dim: D,
        t: f64,
        x: &[Lane],
        schedule: &PitchSchedule,
        lambda: f64,
        dx: &mut [Lane],
    ) {
        let sc = self.sin_cos(t);
        let pitch = self.pitch_at(t, schedule);
        let n = dim.n();
        let mode = &self.mode[..n];
        for (g, (xg, dxg)) in x
            .chunks_exact(2 * n)
            .zip(dx.chunks_exact_mut(2 * n))
            .enumerate()
        {
            let blade = self.blade_setup::<S>(g, sc, pitch, lambda);
            let (q, qd) = load::<S, D>(dim, xg);
            let mut forces = D::filled(S::splat(0.0));
            self.forces_into::<S, D, false>(dim, &blade, &q, &qd, &mut forces);
            let (dq, dqd) = dxg.split_at_mut(n);
            dq[..n].copy_from_slice(&xg[n..2 * n]);
            for i in 0..n {
                let c = mode[i];
                dqd[i] =
                    (forces[i] * c.inv_r_mass - qd[i] * c.two_zeta_omega - q[i] * c.omega2).lane();
            }
        }
    }

    /// Azimuth, pitch and the strip-theory coefficients of the blades of group `g`.
    #[inline(always)]
    fn blade_setup<S: Simd>(
        &self,
        g: usize,
        sc: (f64, f64),
        pitch: Pitch,
        lambda: f64,
    ) -> BladeLanes<S> {
        let (os, oc) = (S::load(&self.offset_sin[g]), S::load(&self.offset_cos[g]));
        let (s, c) = (S::splat(sc.0), S::splat(sc.1));
        // `model::rotate`: (sin, cos) of ψ + 2πk/b.
        let (sin, cos) = (s * oc + c * os, c * oc - s * os);
        let theta = match pitch {
            Pitch::Controls(u) => S::splat(u[0]) + cos * u[1] + sin * u[2],
            Pitch::Given => S::load(&self.theta[g]),
        };
        let lambda_r = lambda * self.radius;
        let zero = S::splat(0.0);
        if self.forward {
            let mrs = sin * self.mu_r;
            BladeLanes {
                sin,
                cos,
                theta,
                mrs,
                c: [
                    theta * mrs * mrs - mrs * lambda_r,
                    mrs * 2.0 * theta + mrs * self.tau * mrs - lambda_r,
                    theta + mrs * self.two_tau,
                ],
                f_scale: cos * self.mu_r_r,
            }
        } else {
            BladeLanes {
                sin,
                cos,
                theta,
                mrs: zero,
                c: [zero, S::splat(-lambda_r), theta],
                f_scale: zero,
            }
        }
    }

    /// The weighted lift integrals `F_w` of a group:
    /// [`crate::rotor::StripAerodynamics::weighted_lift`] in lanes. The generalised forces
    /// (weights `η_1..η_N`) go into `forces`; with `LOADS`, the lift and its moment about the
    /// axis (weights `1`, `r`) are returned (zero otherwise).
    #[inline(always)]
    fn forces_into<S: Simd, D: Dim, const LOADS: bool>(
        &self,
        dim: D,
        blade: &BladeLanes<S>,
        q: &D::Arr<S>,
        qd: &D::Arr<S>,
        forces: &mut D::Arr<S>,
    ) -> [S; 2] {
        let n = dim.n();
        let mut d = D::filled(S::splat(0.0));
        for j in 0..n {
            d[j] = qd[j] * self.d_scale;
        }
        let mut f = D::filled(S::splat(0.0));
        if self.forward {
            for j in 0..n {
                f[j] = q[j] * blade.f_scale;
            }
        }
        for w in 0..n {
            forces[w] = self.weight(dim, w, blade, &d, &f);
        }
        if LOADS {
            [
                self.weight(dim, n, blade, &d, &f),
                self.weight(dim, n + 1, blade, &d, &f),
            ]
        } else {
            [S::splat(0.0); 2]
        }
    }

    /// `F_w` of a group for weight `w`, from `d_j = (R/Ω) q̇_j` and `f_j = μR² cos ψ_k q_j`
    /// (unused in hover).
    #[inline(always)]
    fn weight<S: Simd, D: Dim>(
        &self,
        dim: D,
        w: usize,
        blade: &BladeLanes<S>,
        d: &D::Arr<S>,
        f: &D::Arr<S>,
    ) -> S {
        let n = dim.n();
        let (a, c) = (self.a[w], &blade.c);
        let b1 = &self.b1[w * n..(w + 1) * n];
        if self.forward {
            let b0 = &self.b0[w * n..(w + 1) * n];
            let (c0, c1) = (&self.c0[w * n..(w + 1) * n], &self.c1[w * n..(w + 1) * n]);
            let (mut s1, mut s0) = (S::splat(0.0), S::splat(0.0));
            for j in 0..n {
                s1 = s1 + (d[j] * b1[j] + f[j] * c1[j]);
                s0 = s0 + (d[j] * b0[j] + f[j] * c0[j]);
            }
            let sum = c[0] * a[0] + c[1] * a[1] + c[2] * a[2] + self.tau_a3[w];
            (sum - s1 - blade.mrs * s0) * self.scale
        } else {
            let mut s1 = S::splat(0.0);
            for j in 0..n {
                s1 = s1 + d[j] * b1[j];
            }
            let sum = c[1] * a[1] + c[2] * a[2] + self.tau_a3[w];
            (sum - s1) * self.scale
        }
    }

    /// All outputs at time `t` for the lane state `x`: [`Model::calc_output`] into `out` (with
    /// the pitch of `schedule`), and the true sensor accelerations (m/s², blade-major) into
    /// `raw`. With `keep`, the state derivative `[q̇, q̈]` at `(t, x)` is kept for the next
    /// [`Self::step`] from there.
    #[allow(clippy::too_many_arguments)]
    pub fn outputs(
        &mut self,
        t: f64,
        x: &[Lane],
        schedule: &PitchSchedule,
        lambda: f64,
        out: &mut Output,
        raw: &mut [f64],
        keep: bool,
    ) {
        output_lanes(self, t, x, schedule, lambda, out, raw, keep);
        if keep {
            self.first_at = Some(t.to_bits());
        }
    }

    /// [`Kernel::outputs`] on lanes of vector type `S`, for the model's number of modes.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn outputs_with<S: Simd>(
        &mut self,
        t: f64,
        x: &[Lane],
        schedule: &PitchSchedule,
        lambda: f64,
        out: &mut Output,
        raw: &mut [f64],
        keep: bool,
    ) {
        with_dim!(self.modes, d => self.outputs_body::<S, _>(d, t, x, schedule, lambda, out, raw, keep));
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn outputs_body<S: Simd, D: Dim>(
        &mut self,
        dim: D,
        t: f64,
        x: &[Lane],
        schedule: &PitchSchedule,
        lambda: f64,
        out: &mut Output,
        raw: &mut [f64],
        keep: bool,
    ) {
        let (n, s, nb) = (dim.n(), self.sensors, self.blades);
        let mut first = std::mem::take(&mut self.first);
        let sc = self.sin_cos(t);
        let pitch = self.pitch_at(t, schedule);
        out.time = t;
        out.azimuth = self.azimuth0 + self.omega * t;
        let mode = &self.mode[..n];
        let (inertial, centrifugal) = (&self.inertial[..s * n], &self.centrifugal[..s * n]);
        let mut hub = HubLoads::default();
        for (g, xg) in x.chunks_exact(2 * n).enumerate() {
            let blade = self.blade_setup::<S>(g, sc, pitch, lambda);
            let (q, qd) = load::<S, D>(dim, xg);
            let mut forces = D::filled(S::splat(0.0));
            let [mut shear, mut moment] =
                self.forces_into::<S, D, true>(dim, &blade, &q, &qd, &mut forces);
            // Modal accelerations, root shear and moment.
            let mut qdd = D::filled(S::splat(0.0));
            for i in 0..n {
                let c = mode[i];
                let a = forces[i] * c.inv_r_mass - qd[i] * c.two_zeta_omega - q[i] * c.omega2;
                qdd[i] = a;
                shear = shear - a * c.r_shear_mass;
                moment = moment - a * c.r_moment_mass;
            }
            if keep {
                let fg = &mut first[g * 2 * n..(g + 1) * 2 * n];
                fg[..n].copy_from_slice(&xg[n..2 * n]);
                for i in 0..n {
                    fg[n + i] = qdd[i].lane();
                }
            }
            let real = (nb - g * LANES).min(LANES);
            // Sensor accelerations.
            for i in 0..s {
                let mut acc = S::splat(0.0);
                for j in 0..n {
                    acc = acc + (qdd[j] * inertial[i * n + j] + q[j] * centrifugal[i * n + j]);
                }
                for (l, v) in acc.lane().0.iter().enumerate().take(real) {
                    raw[(g * LANES + l) * s + i] = *v;
                }
            }
            let (theta, sin, cos) = (blade.theta.lane(), blade.sin.lane(), blade.cos.lane());
            let (shear, moment) = (shear.lane(), moment.lane());
            for j in 0..n {
                let qdd = qdd[j].lane();
                for l in 0..real {
                    let k = g * LANES + l;
                    out.q[k * n + j] = xg[j].0[l];
                    out.qd[k * n + j] = xg[n + j].0[l];
                    out.qdd[k * n + j] = qdd.0[l];
                }
            }
            for l in 0..real {
                let k = g * LANES + l;
                out.pitch[k] = theta.0[l];
                out.shear[k] = shear.0[l];
                out.moment[k] = moment.0[l];
                hub.fz += shear.0[l];
                hub.mx += moment.0[l] * sin.0[l];
                hub.my += moment.0[l] * cos.0[l];
            }
        }
        out.hub = hub;
        self.first = first;
    }
}

/// The modal coordinates and rates of a group (`2N` lanes).
#[inline(always)]
fn load<S: Simd, D: Dim>(dim: D, xg: &[Lane]) -> (D::Arr<S>, D::Arr<S>) {
    let n = dim.n();
    let xg = &xg[..2 * n];
    let (mut q, mut qd) = (D::filled(S::splat(0.0)), D::filled(S::splat(0.0)));
    for j in 0..n {
        q[j] = S::load(&xg[j]);
        qd[j] = S::load(&xg[n + j]);
    }
    (q, qd)
}

/// `y = x + a k`, lane by lane.
#[inline(always)]
fn axpy<S: Simd>(y: &mut [Lane], x: &[Lane], a: f64, k: &[Lane]) {
    for ((yi, xi), ki) in y.iter_mut().zip(x).zip(k) {
        *yi = (S::load(xi) + S::load(ki) * a).lane();
    }
}

avx_dispatch! {
    /// [`Kernel::step_with`] on AVX registers when the CPU has AVX and `kernel.avx` is set, on
    /// plain lanes otherwise (the same bits either way).
    fn step_lanes(
        kernel: &mut Kernel,
        t: f64,
        h: f64,
        x: &mut [Lane],
        schedule: &PitchSchedule,
        lambda: f64,
        have_first: bool,
    ) => avx: Kernel::step_with::<avx::Avx>, plain: Kernel::step_with::<Lane>, if kernel.avx
}

avx_dispatch! {
    /// [`Kernel::outputs_with`] on AVX registers when the CPU has AVX and `kernel.avx` is set,
    /// on plain lanes otherwise (the same bits either way).
    #[allow(clippy::too_many_arguments)]
    fn output_lanes(
        kernel: &mut Kernel,
        t: f64,
        x: &[Lane],
        schedule: &PitchSchedule,
        lambda: f64,
        out: &mut Output,
        raw: &mut [f64],
        keep: bool,
    ) => avx: Kernel::outputs_with::<avx::Avx>, plain: Kernel::outputs_with::<Lane>, if kernel.avx
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Config;
    use crate::sim::model::Input;
    use crate::sim::{MemorySink, Simulation, Stepper};

    const CONFIG: &str = include_str!("../../benches/bittanti-modal.toml");

    /// Equal bits (or both zero: `θ_0 + …` may come out as +0 on one side and −0 on the other).
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a == 0.0 && b == 0.0)
    }

    fn assert_same(what: &str, a: &[f64], b: &[f64]) {
        assert_eq!(a.len(), b.len(), "{what}: lengths");
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(same(*x, *y), "{what}[{i}]: lanes {x:e}, reference {y:e}");
        }
    }

    fn unload(kernel: &Kernel, x: &[Lane]) -> Vec<f64> {
        let m = 2 * kernel.modes;
        (0..kernel.blades)
            .flat_map(|k| (0..m).map(move |i| x[(k / LANES) * m + i].0[k % LANES]))
            .collect()
    }

    /// The kernel against [`Stepper`] on [`Model::derivative`] and [`Model::calc_output`] with
    /// [`SensorArray::accelerations`]: the same bits, step after step, from a perturbed start.
    fn kernel_is_the_reference(extra: &str, overrides: &[&str]) {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let setup = Config::from_toml_with_overrides(&format!("{CONFIG}\n{extra}"), &overrides)
            .unwrap()
            .check()
            .unwrap();
        let sim = Simulation::new(&setup).unwrap();
        let model = sim.model();
        let lambda = sim.steady().inflow;
        let method = setup.simulation.integrator;
        for avx in [false, has_avx()] {
            let mut kernel = Kernel::new(model, sim.sensors(), method);
            kernel.avx = avx;
            compare(&sim, kernel, method, lambda);
        }
    }

    fn compare(sim: &Simulation, mut kernel: Kernel, method: Integrator, lambda: f64) {
        let (model, schedule) = (sim.model(), sim.schedule());
        let mut stepper = Stepper::new(method, model.state_len());
        let mut misc = model.misc();
        let mut input = Input {
            pitch: vec![0.0; model.blades()],
            inflow: lambda,
        };
        // A start off the periodic orbit, so that every term of the right-hand side counts.
        let mut xr: Vec<f64> = sim
            .start()
            .iter()
            .enumerate()
            .map(|(i, v)| v + 1e-3 * ((i as f64 * 0.731).sin() + 0.2))
            .collect();
        let mut xl = kernel.state();
        kernel.load(&xr, &mut xl);
        assert_same("load", &unload(&kernel, &xl), &xr);
        let (b, n) = (model.blades(), model.modes());
        let s = sim.sensors().map(|a| a.sensor_count()).unwrap_or(0);
        let (mut out_r, mut out_l) = (model.output(), model.output());
        let (mut raw_r, mut raw_l) = (vec![0.0; b * s], vec![0.0; b * s]);
        let h = 1.0 / 1370.0;
        let mut kept = false;
        for step in 0..60 {
            let t = 0.013 + step as f64 * h;
            // The first stage comes from the outputs when they were made at this very time.
            let next = 0.013 + (step + 1) as f64 * h;
            let keep = next.to_bits() == (t + h).to_bits();
            let mut f = |t: f64, x: &[f64], dx: &mut [f64]| {
                schedule.pitch(t, model.azimuth(t), &mut input.pitch);
                model.derivative(t, x, &input, &mut misc, dx);
            };
            stepper.step(t, h, &mut xr, &mut f);
            kernel.step(t, h, &mut xl, schedule, lambda, kept);
            assert_same("state", &unload(&kernel, &xl), &xr);
            let tn = t + h;
            schedule.pitch(tn, model.azimuth(tn), &mut input.pitch);
            model.calc_output(tn, &xr, &input, &mut misc, &mut out_r);
            if let Some(a) = sim.sensors() {
                for k in 0..b {
                    a.accelerations(
                        &out_r.q[n * k..n * (k + 1)],
                        &out_r.qdd[n * k..n * (k + 1)],
                        &mut raw_r[s * k..s * (k + 1)],
                    );
                }
            }
            kernel.outputs(tn, &xl, schedule, lambda, &mut out_l, &mut raw_l, keep);
            kept = keep;
            assert_same(
                "time",
                &[out_l.time, out_l.azimuth],
                &[out_r.time, out_r.azimuth],
            );
            assert_same("pitch", &out_l.pitch, &out_r.pitch);
            assert_same("q", &out_l.q, &out_r.q);
            assert_same("qd", &out_l.qd, &out_r.qd);
            assert_same("qdd", &out_l.qdd, &out_r.qdd);
            assert_same("shear", &out_l.shear, &out_r.shear);
            assert_same("moment", &out_l.moment, &out_r.moment);
            assert_same(
                "hub",
                &[out_l.hub.fz, out_l.hub.mx, out_l.hub.my],
                &[out_r.hub.fz, out_r.hub.mx, out_r.hub.my],
            );
            assert_same("accelerations", &raw_l, &raw_r);
        }
    }

    #[test]
    fn lanes_reproduce_the_reference_in_hover() {
        kernel_is_the_reference("", &[]);
    }

    #[test]
    fn lanes_reproduce_the_reference_in_forward_flight_with_cyclic() {
        kernel_is_the_reference(
            "",
            &[
                "flight.advance_ratio=0.3",
                "flight.cyclic_cos=0.02",
                "flight.cyclic_sin=-0.03",
            ],
        );
    }

    #[test]
    fn lanes_reproduce_the_reference_with_pitch_inputs_three_blades_and_heun() {
        let ibc = "[[pitch]]\nkind = \"harmonic\"\ntarget = \"blades\"\namplitude = 0.01\n\
                   per_rev = 3.0\n[[pitch]]\nkind = \"step\"\namplitude = 0.005\nstart = 0.02\n";
        kernel_is_the_reference(ibc, &["flight.advance_ratio=0.2"]);
        kernel_is_the_reference(
            "",
            &[
                "rotor.blades=3",
                "blade.modes=2",
                "flight.advance_ratio=0.1",
            ],
        );
        kernel_is_the_reference(ibc, &["rotor.blades=9", "simulation.integrator=\"heun\""]);
    }

    #[test]
    fn a_run_is_the_reference_loop_row_for_row() {
        let ibc = "[[pitch]]\nkind = \"harmonic\"\ntarget = \"blades\"\namplitude = 0.01\n\
                   per_rev = 2.0\n";
        run_is_the_reference("", &["flight.advance_ratio=0.25"]);
        run_is_the_reference(
            ibc,
            &["simulation.integrator=\"heun\"", "simulation.substeps=3"],
        );
        run_is_the_reference(ibc, &["rotor.blades=7", "simulation.substeps=2"]);
    }

    /// The run's rows against a loop written here from the reference pieces (output rate =
    /// record rate, no noise, no filter: the row is the states, accelerations and loads).
    fn run_is_the_reference(extra: &str, overrides: &[&str]) {
        let mut overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        overrides.push("simulation.duration=0.3".into());
        let setup = Config::from_toml_with_overrides(&format!("{CONFIG}\n{extra}"), &overrides)
            .unwrap()
            .check()
            .unwrap();
        let mut sim = Simulation::new(&setup).unwrap();
        let mut sink = MemorySink::new(sim.columns());
        sim.run(&mut sink, &mut |_| {}).unwrap();
        let (model, schedule) = (sim.model(), sim.schedule());
        let (b, n) = (model.blades(), model.modes());
        let arr = sim.sensors().unwrap();
        let s = arr.sensor_count();
        let mut stepper = Stepper::new(setup.simulation.integrator, model.state_len());
        let mut misc = model.misc();
        let mut input = Input {
            pitch: vec![0.0; b],
            inflow: sim.steady().inflow,
        };
        let mut x = sim.start().to_vec();
        let mut out = model.output();
        let mut raw = vec![0.0; s];
        let dt = 1.0 / setup.simulation.rate;
        let h = dt / sim.substeps() as f64;
        let w = sim.columns().len();
        assert_eq!(sink.rows(), 301);
        for (row_index, row) in sink.data.chunks_exact(w).enumerate() {
            let t = row_index as f64 * dt;
            if row_index > 0 {
                let t0 = (row_index - 1) as f64 * dt;
                for i in 0..sim.substeps() {
                    let mut f = |t: f64, x: &[f64], dx: &mut [f64]| {
                        schedule.pitch(t, model.azimuth(t), &mut input.pitch);
                        model.derivative(t, x, &input, &mut misc, dx);
                    };
                    stepper.step(t0 + i as f64 * h, h, &mut x, &mut f);
                }
            }
            schedule.pitch(t, model.azimuth(t), &mut input.pitch);
            model.calc_output(t, &x, &input, &mut misc, &mut out);
            let mut want = vec![t, out.azimuth.rem_euclid(std::f64::consts::TAU)];
            for k in 0..b {
                want.push(out.pitch[k]);
                for v in [&out.q, &out.qd, &out.qdd] {
                    want.extend_from_slice(&v[n * k..n * (k + 1)]);
                }
                arr.accelerations(
                    &out.q[n * k..n * (k + 1)],
                    &out.qdd[n * k..n * (k + 1)],
                    &mut raw,
                );
                want.extend_from_slice(&raw);
            }
            want.extend_from_slice(&[out.hub.fz, out.hub.mx, out.hub.my]);
            assert_same(&format!("row {row_index}"), row, &want);
        }
    }
}
