//! Quasi-steady strip aerodynamics on a flexible blade with spanwise integrals precomputed, so
//! that a generalised force costs O(N) per mode (docs/model.md §5).
//!
//! Lift per unit span, positive up (the direction of positive `z`):
//! `L = ½ρca (U_T² θ − U_P U_T)`, with
//! `U_T = Ω (r + μR sin ψ_k)`,
//! `U_P = λΩR + ż + μΩR cos ψ_k ∂z/∂r = λΩR + R Σ_j η_j q̇_j + μΩR² cos ψ_k Σ_j η_j' q_j`
//! (positive down through the disc; note the factor `R` from `z = R Σ η_j q_j`, docs/model.md §5
//! and §12), and `θ = θ_p + θ_tw r/R` with `θ_p` the pitch at the rotation axis.
//!
//! **Reverse flow**: the quasi-steady formula is kept everywhere on `[r0, R]`, also where
//! `U_T < 0` on the retreating side (`r < −μR sin ψ_k`); this is what the closed-form flap
//! equation of docs/model.md §5 assumes. No stall, no compressibility, no tip loss.
//!
//! Expanding `L` in powers of `r` and of the state, a weighted span integral `∫_{r0}^R w L dr`
//! becomes `½ρcaΩ² [Σ_n c_n A_n − Σ_j (d_j (B¹_j + μRs B⁰_j) + f_j (C¹_j + μRs C⁰_j))]` with
//! `A_n = ∫ w rⁿ dr` (n = 0..3), `Bⁿ_j = ∫ w η_j rⁿ dr`, `Cⁿ_j = ∫ w η_j' rⁿ dr` (n = 0, 1),
//! `s = sin ψ_k`, `c = cos ψ_k`, `d_j = (R/Ω) q̇_j`, `f_j = μR² c q_j`, and
//! `c_0 = θ_p μ²R²s² − λμR²s`, `c_1 = 2μRsθ_p + τμ²R²s² − λR`, `c_2 = θ_p + 2τμRs`, `c_3 = τ`,
//! `τ = θ_tw/R`. The weights are the mode shapes `η_i` (generalised forces `Q_i`), `1` (root
//! shear) and `r` (moment about the rotation axis).

use crate::blade::BladeModes;
use crate::numerics::{gauss_legendre, integrate};

/// Gauss–Legendre points per panel of the spanwise integrals (exact for polynomials of degree 15
/// on each panel).
pub const SPAN_GAUSS_POINTS: usize = 8;
/// Equal panels over `[r0, R]` (tabulated and FEM shapes are piecewise cubic; 64 panels keep the
/// quadrature error below 1e-10 relative for them).
pub const SPAN_PANELS: usize = 64;

/// Most modes per blade the simulator handles (stack buffers in the right-hand side).
pub const MAX_MODES: usize = 20;

/// The spanwise integrals of one blade for the weights `η_1..η_N, 1, r` over `[r0, R]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SpanIntegrals {
    modes: usize,
    /// `A_n = ∫ w rⁿ dr`, per weight, m^(n+1).
    a: Vec<[f64; 4]>,
    /// `B⁰`, `B¹` per (weight, mode j), index `w·N + j`, m^(n+1).
    b0: Vec<f64>,
    b1: Vec<f64>,
    /// `C⁰`, `C¹` per (weight, mode j), index `w·N + j`, m^n.
    c0: Vec<f64>,
    c1: Vec<f64>,
}

impl SpanIntegrals {
    /// Integrals for the modes `modes` over `[root_cutout, R]` (m).
    pub fn new(modes: &BladeModes, root_cutout: f64) -> SpanIntegrals {
        let n = modes.count();
        let weights = n + 2;
        let rule = gauss_legendre(SPAN_GAUSS_POINTS);
        let r_tip = modes.radius;
        let weight = |w: usize, r: f64| -> f64 {
            if w < n {
                modes.modes[w].shape.value(r)
            } else if w == n {
                1.0
            } else {
                r
            }
        };
        let int = |f: &dyn Fn(f64) -> f64| integrate(root_cutout, r_tip, SPAN_PANELS, &rule, f);
        let mut a = Vec::with_capacity(weights);
        let mut b = Vec::with_capacity(weights * n);
        let mut c = Vec::with_capacity(weights * n);
        for w in 0..weights {
            let mut an = [0.0; 4];
            for (p, v) in an.iter_mut().enumerate() {
                *v = int(&|r| weight(w, r) * r.powi(p as i32));
            }
            a.push(an);
            for j in 0..n {
                let s = &modes.modes[j].shape;
                b.push([
                    int(&|r| weight(w, r) * s.value(r)),
                    int(&|r| weight(w, r) * s.value(r) * r),
                ]);
                c.push([
                    int(&|r| weight(w, r) * s.slope(r)),
                    int(&|r| weight(w, r) * s.slope(r) * r),
                ]);
            }
        }
        SpanIntegrals {
            modes: n,
            a,
            b0: b.iter().map(|v| v[0]).collect(),
            b1: b.iter().map(|v| v[1]).collect(),
            c0: c.iter().map(|v| v[0]).collect(),
            c1: c.iter().map(|v| v[1]).collect(),
        }
    }

    /// Number of modes `N`.
    pub fn modes(&self) -> usize {
        self.modes
    }

    /// `∫ w rⁿ dr` for weight `w` (0..N: modes, N: 1, N+1: r), m^(n+1).
    pub fn a(&self, w: usize) -> [f64; 4] {
        self.a[w]
    }

    /// `∫ w η_j rⁿ dr`, n = 0, 1.
    pub fn b(&self, w: usize, j: usize) -> [f64; 2] {
        let i = w * self.modes + j;
        [self.b0[i], self.b1[i]]
    }

    /// `∫ w η_j' rⁿ dr`, n = 0, 1.
    pub fn c(&self, w: usize, j: usize) -> [f64; 2] {
        let i = w * self.modes + j;
        [self.c0[i], self.c1[i]]
    }
}

/// Strip-theory aerodynamics of a blade: constants and the span integrals.
#[derive(Debug, Clone, PartialEq)]
pub struct StripAerodynamics {
    /// `½ρca`, kg/m²/rad (lift per span per dynamic pressure times 2 per radian times chord).
    half_rho_c_a: f64,
    /// Rotor speed `Ω`, rad/s.
    omega: f64,
    /// Rotor radius `R`, m.
    radius: f64,
    /// Advance ratio `μ`.
    mu: f64,
    /// `τ = θ_tw/R`, rad/m.
    twist_rate: f64,
    span: SpanIntegrals,
}

impl StripAerodynamics {
    /// Aerodynamics for air density `rho` (kg/m³), chord `chord` (m), lift slope `lift_slope`
    /// (1/rad), rotor speed `omega` (rad/s), radius (m), advance ratio `mu`, linear twist
    /// `twist` (rad, root-to-tip over `R`), on the span integrals `span`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        rho: f64,
        chord: f64,
        lift_slope: f64,
        omega: f64,
        radius: f64,
        mu: f64,
        twist: f64,
        span: SpanIntegrals,
    ) -> Self {
        StripAerodynamics {
            half_rho_c_a: 0.5 * rho * chord * lift_slope,
            omega,
            radius,
            mu,
            twist_rate: twist / radius,
            span,
        }
    }

    /// The span integrals.
    pub fn span(&self) -> &SpanIntegrals {
        &self.span
    }

    /// Advance ratio `μ`.
    pub fn advance_ratio(&self) -> f64 {
        self.mu
    }

    /// `½ρca`, kg/m²/rad: lift per unit span is `½ρca (U_T² θ − U_P U_T)`.
    pub fn half_rho_c_a(&self) -> f64 {
        self.half_rho_c_a
    }

    /// Rotor speed `Ω`, rad/s.
    pub fn rotor_speed(&self) -> f64 {
        self.omega
    }

    /// Rotor radius `R`, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Twist rate `τ = θ_tw/R`, rad/m.
    pub fn twist_rate(&self) -> f64 {
        self.twist_rate
    }

    /// Weighted lift integrals `F_w = ∫_{r0}^R w L dr` for the first `out.len()` weights
    /// (`η_1..η_N` give the generalised forces `Q_i` in N; weight `N` gives the lift `∫ L dr` in
    /// N; weight `N+1` the moment `∫ r L dr` about the rotation axis in N·m) on a blade at
    /// azimuth `ψ_k` given by `sin_cos = (sin ψ_k, cos ψ_k)`, with pitch at the axis `theta`
    /// (rad), inflow ratio `lambda`, modal coordinates `q` and rates `qd` (1/s).
    ///
    /// # Panics
    /// If `q`, `qd` do not have N entries, N exceeds [`MAX_MODES`], or `out` has more than N + 2.
    #[track_caller]
    #[inline]
    pub fn weighted_lift(
        &self,
        sin_cos: (f64, f64),
        theta: f64,
        lambda: f64,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) {
        let n = self.span.modes;
        assert!(q.len() == n && qd.len() == n && out.len() <= n + 2 && n <= MAX_MODES);
        let (s, c) = sin_cos;
        let (r, mu, tau) = (self.radius, self.mu, self.twist_rate);
        let mrs = mu * r * s;
        let c0 = theta * mrs * mrs - lambda * r * mrs;
        let c1 = 2.0 * mrs * theta + tau * mrs * mrs - lambda * r;
        let c2 = theta + 2.0 * tau * mrs;
        let c3 = tau;
        let d_scale = r / self.omega;
        let f_scale = mu * r * r * c;
        let scale = self.half_rho_c_a * self.omega * self.omega;
        let mut d = [0.0; MAX_MODES];
        let mut f = [0.0; MAX_MODES];
        for j in 0..n {
            d[j] = d_scale * qd[j];
            f[j] = f_scale * q[j];
        }
        let (d, f) = (&d[..n], &f[..n]);
        for (w, o) in out.iter_mut().enumerate() {
            let a = &self.span.a[w];
            let sum = c0 * a[0] + c1 * a[1] + c2 * a[2] + c3 * a[3];
            let rows = w * n..(w + 1) * n;
            let (b0, b1) = (&self.span.b0[rows.clone()], &self.span.b1[rows.clone()]);
            let (cc0, cc1) = (&self.span.c0[rows.clone()], &self.span.c1[rows]);
            let (mut s1, mut s0) = (0.0, 0.0);
            for j in 0..n {
                s1 += d[j] * b1[j] + f[j] * cc1[j];
                s0 += d[j] * b0[j] + f[j] * cc0[j];
            }
            *o = scale * (sum - s1 - mrs * s0);
        }
    }

    /// Lift per unit span `L(r)` (N/m) at one radius, straight from the strip formula — the slow
    /// reference for [`Self::weighted_lift`]; `eta` and `eta_slope` are `η_j(r)` and `η_j'(r)`.
    #[allow(clippy::too_many_arguments)]
    pub fn lift_at(
        &self,
        r: f64,
        psi: f64,
        theta: f64,
        lambda: f64,
        q: &[f64],
        qd: &[f64],
        eta: &[f64],
        eta_slope: &[f64],
    ) -> f64 {
        let rr = self.radius;
        let ut = self.omega * (r + self.mu * rr * psi.sin());
        let zdot: f64 = rr * eta.iter().zip(qd).map(|(e, v)| e * v).sum::<f64>();
        let dzdr: f64 = rr * eta_slope.iter().zip(q).map(|(e, v)| e * v).sum::<f64>();
        let up = lambda * self.omega * rr + zdot + self.mu * self.omega * rr * psi.cos() * dzdr;
        let th = theta + self.twist_rate * r;
        self.half_rho_c_a * (ut * ut * th - up * ut)
    }
}
