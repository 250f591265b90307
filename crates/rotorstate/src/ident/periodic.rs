//! The thesis's periodic-coefficient regression of the flap and bending equations by recursive
//! UDUᵀ least squares (docs/model.md §6.4).
//!
//! For mode `j`, with `q̇/Ω` and `q̈/Ω²` the derivatives in azimuth (`( )' = d/dψ`):
//!
//! `q̈_j/Ω² = −Σ_i M_k,ji(ψ) q_i − Σ_i M_c,ji(ψ) q̇_i/Ω + M_θ,j(ψ) θ + C_j(ψ)`,
//!
//! each coefficient a Fourier series `c(ψ) = c_0 + Σ_{h=1..H} (c_hc cos hψ + c_hs sin hψ)`.
//! The uncoupled form uses `i = j` only; the coupled (multi-mode) form uses the states of all
//! modes in the equation of every mode. For the rigid flap in hover `M_k = ν²`,
//! `M_c = M_θ = γ/8`.

use super::rls::UduRls;
use super::IdentError;

/// A Fourier-series coefficient `c(ψ) = c_0 + Σ_h (c_hc cos hψ + c_hs sin hψ)`
/// (dimensionless, per the normalisation of §6.4).
#[derive(Debug, Clone, PartialEq)]
pub struct FourierCoefficient {
    /// `c_0`.
    pub constant: f64,
    /// `c_hc`, `h = 1..=H`.
    pub cos: Vec<f64>,
    /// `c_hs`, `h = 1..=H`.
    pub sin: Vec<f64>,
}

impl FourierCoefficient {
    /// `c(ψ)` at azimuth `psi` (rad).
    pub fn eval(&self, psi: f64) -> f64 {
        self.constant
            + self
                .cos
                .iter()
                .zip(&self.sin)
                .enumerate()
                .map(|(h, (c, s))| {
                    let a = (h + 1) as f64 * psi;
                    c * a.cos() + s * a.sin()
                })
                .sum::<f64>()
    }

    fn from_slice(p: &[f64]) -> Self {
        let h = (p.len() - 1) / 2;
        FourierCoefficient {
            constant: p[0],
            cos: (0..h).map(|k| p[1 + 2 * k]).collect(),
            sin: (0..h).map(|k| p[2 + 2 * k]).collect(),
        }
    }
}

/// Most modes `M` of a periodic regression.
pub const MAX_PERIODIC_MODES: usize = 20;

/// Most harmonics `H` of each periodic coefficient.
pub const MAX_PERIODIC_HARMONICS: usize = 50;

/// Specification of the periodic regression.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicSpec {
    /// Number of modes `M` (1 for the rigid flap).
    pub n_modes: usize,
    /// Harmonics `H` in each coefficient.
    pub harmonics: usize,
    /// Whether mode `j`'s equation uses the states of all modes (coupled) or its own only.
    pub coupled: bool,
    /// Whether to estimate the forcing term `C_j(ψ)` (inflow, gravity, offsets).
    pub with_constant: bool,
    /// Forgetting factor `λ ∈ (0, 1]`.
    pub lambda: f64,
    /// Prior covariance scale `p0` (`P = p0 I`).
    pub p0: f64,
}

impl PeriodicSpec {
    /// The thesis's regression of `n_modes` modes with `harmonics` harmonics per coefficient
    /// (docs/model.md §6.4): each mode's equation on its own states (uncoupled), the forcing
    /// term estimated, no forgetting (`λ = 1`), and a diffuse prior `P = 10⁶ I`.
    pub fn new(n_modes: usize, harmonics: usize) -> PeriodicSpec {
        PeriodicSpec {
            n_modes,
            harmonics,
            coupled: false,
            with_constant: true,
            lambda: 1.0,
            p0: 1e6,
        }
    }
}

/// Estimated coefficients of one mode's equation.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeCoefficients {
    /// `M_k,ji(ψ)` for each mode `i` in the equation (one entry when uncoupled).
    pub stiffness: Vec<FourierCoefficient>,
    /// `M_c,ji(ψ)`.
    pub damping: Vec<FourierCoefficient>,
    /// `M_θ,j(ψ)` (per rad of pitch).
    pub pitch: FourierCoefficient,
    /// `C_j(ψ)`, if estimated.
    pub forcing: Option<FourierCoefficient>,
}

/// Recursive periodic-coefficient regression, one [`UduRls`] per mode. No allocation in
/// [`PeriodicRegression::update`].
#[derive(Debug, Clone)]
pub struct PeriodicRegression {
    spec: PeriodicSpec,
    rls: Vec<UduRls>,
    basis: Vec<f64>,
    phi: Vec<f64>,
}

impl PeriodicRegression {
    /// Set up the regression.
    ///
    /// # Errors
    /// [`IdentError::Field`] for modes outside `1..=`[`MAX_PERIODIC_MODES`], harmonics outside
    /// `1..=`[`MAX_PERIODIC_HARMONICS`], or an invalid `λ`/`p0`.
    pub fn new(spec: PeriodicSpec) -> Result<Self, IdentError> {
        if spec.n_modes == 0 || spec.n_modes > MAX_PERIODIC_MODES {
            return Err(IdentError::Field {
                field: "n_modes".into(),
                value: spec.n_modes.to_string(),
                expected: format!("must be between 1 and {MAX_PERIODIC_MODES}"),
            });
        }
        if spec.harmonics == 0 || spec.harmonics > MAX_PERIODIC_HARMONICS {
            return Err(IdentError::Field {
                field: "harmonics".into(),
                value: spec.harmonics.to_string(),
                expected: format!(
                    "must be between 1 and {MAX_PERIODIC_HARMONICS} (H = 0 is a constant coefficient, not a periodic one)"
                ),
            });
        }
        let nb = 2 * spec.harmonics + 1;
        let states = if spec.coupled { spec.n_modes } else { 1 };
        let n = nb * (2 * states + 1 + usize::from(spec.with_constant));
        let rls = (0..spec.n_modes)
            .map(|_| UduRls::new(n, spec.lambda, spec.p0))
            .collect::<Result<_, _>>()?;
        Ok(PeriodicRegression {
            basis: vec![0.0; nb],
            phi: vec![0.0; n],
            rls,
            spec,
        })
    }

    /// Parameters per mode equation.
    pub fn n_params(&self) -> usize {
        self.phi.len()
    }

    /// Update with one sample: azimuth `ψ` (rad), rotor speed `Ω` (rad/s), and per mode `q`,
    /// `q̇` (1/s), `q̈` (1/s²), and the pitch `θ` (rad). Returns nothing; the estimates are
    /// read with [`PeriodicRegression::coefficients`].
    ///
    /// # Errors
    /// [`IdentError::NotFinite`] for NaN/∞ (the sample is skipped, state unchanged),
    /// [`IdentError::Field`] for `Ω ≤ 0`.
    ///
    /// # Panics
    /// If `q`, `qdot`, `qddot` do not have `n_modes` entries.
    #[track_caller]
    #[allow(clippy::needless_range_loop)] // mode j's equation reads the states of modes i
    pub fn update(
        &mut self,
        psi: f64,
        omega: f64,
        q: &[f64],
        qdot: &[f64],
        qddot: &[f64],
        theta: f64,
    ) -> Result<(), IdentError> {
        let m = self.spec.n_modes;
        assert!(
            q.len() == m && qdot.len() == m && qddot.len() == m,
            "PeriodicRegression::update: one state per mode"
        );
        if !(omega.is_finite() && omega > 0.0) {
            return Err(IdentError::Field {
                field: "omega".into(),
                value: format!("{omega} rad/s"),
                expected: "must be finite and positive".into(),
            });
        }
        let scalars = [("psi", psi), ("theta", theta)];
        for (name, v) in scalars {
            if !v.is_finite() {
                return Err(IdentError::NotFinite {
                    channel: name.into(),
                    index: 0,
                    value: v,
                });
            }
        }
        for (name, v) in [("q", q), ("qdot", qdot), ("qddot", qddot)] {
            if let Some(j) = v.iter().position(|x| !x.is_finite()) {
                return Err(IdentError::NotFinite {
                    channel: format!("{name}{}", j + 1),
                    index: 0,
                    value: v[j],
                });
            }
        }
        self.basis[0] = 1.0;
        for h in 1..=self.spec.harmonics {
            let (s, c) = (h as f64 * psi).sin_cos();
            self.basis[2 * h - 1] = c;
            self.basis[2 * h] = s;
        }
        let nb = self.basis.len();
        for j in 0..m {
            let modes = if self.spec.coupled { 0..m } else { j..j + 1 };
            let mut k = 0;
            for i in modes.clone() {
                for b in 0..nb {
                    self.phi[k + b] = -q[i] * self.basis[b];
                }
                k += nb;
            }
            for i in modes {
                for b in 0..nb {
                    self.phi[k + b] = -qdot[i] / omega * self.basis[b];
                }
                k += nb;
            }
            for b in 0..nb {
                self.phi[k + b] = theta * self.basis[b];
            }
            k += nb;
            if self.spec.with_constant {
                self.phi[k..k + nb].copy_from_slice(&self.basis);
            }
            self.rls[j].update(&self.phi, qddot[j] / (omega * omega))?;
        }
        Ok(())
    }

    /// The current coefficients of every mode's equation.
    pub fn coefficients(&self) -> Vec<ModeCoefficients> {
        let nb = self.basis.len();
        let states = if self.spec.coupled {
            self.spec.n_modes
        } else {
            1
        };
        self.rls
            .iter()
            .map(|r| {
                let th = r.theta();
                let block = |k: usize| FourierCoefficient::from_slice(&th[k * nb..(k + 1) * nb]);
                ModeCoefficients {
                    stiffness: (0..states).map(block).collect(),
                    damping: (states..2 * states).map(block).collect(),
                    pitch: block(2 * states),
                    forcing: self.spec.with_constant.then(|| block(2 * states + 1)),
                }
            })
            .collect()
    }

    /// The recursive estimators, one per mode (for their covariance and factors).
    pub fn estimators(&self) -> &[UduRls] {
        &self.rls
    }
}

/// Samples for [`fit_periodic`]: azimuth, rotor speed and per-mode states on a common grid.
#[derive(Debug, Clone, Copy)]
pub struct PeriodicSamples<'a> {
    /// `ψ` (rad).
    pub psi: &'a [f64],
    /// `Ω` (rad/s) per sample.
    pub omega: &'a [f64],
    /// Per mode, `q` (modal coordinate; rad for the rigid flap).
    pub q: &'a [&'a [f64]],
    /// Per mode, `q̇` (1/s).
    pub qdot: &'a [&'a [f64]],
    /// Per mode, `q̈` (1/s²).
    pub qddot: &'a [&'a [f64]],
    /// Pitch `θ` (rad).
    pub theta: &'a [f64],
}

/// Result of [`fit_periodic`].
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicFit {
    /// Final coefficients per mode.
    pub coefficients: Vec<ModeCoefficients>,
    /// Time histories of the coefficients of mode 1's equation evaluated at each sample's
    /// azimuth with the estimate available at that sample: `[M_k,11(ψ_t), M_c,11(ψ_t),
    /// M_θ,1(ψ_t), C_1(ψ_t)]` (the last only with the forcing term), per mode `j` in
    /// `history[j][t]`.
    pub history: Vec<Vec<[f64; 4]>>,
}

/// Run the periodic regression over a record, returning final coefficients and their time
/// histories (the thesis's plots of `M_k(ψ(t))` etc.).
///
/// # Errors
/// [`IdentError::LengthMismatch`], [`IdentError::Channels`], [`IdentError::NotFinite`]
/// naming the sample, and the errors of [`PeriodicRegression::new`].
#[allow(clippy::needless_range_loop)] // per-mode gather from column slices
pub fn fit_periodic(spec: PeriodicSpec, s: PeriodicSamples<'_>) -> Result<PeriodicFit, IdentError> {
    let n = s.psi.len();
    let m = spec.n_modes;
    for (name, v) in [("q", s.q), ("qdot", s.qdot), ("qddot", s.qddot)] {
        if v.len() != m {
            return Err(IdentError::Channels {
                what: format!("{name} modes"),
                got: v.len(),
                expected: m.to_string(),
            });
        }
        for (j, x) in v.iter().enumerate() {
            if x.len() != n {
                return Err(IdentError::LengthMismatch {
                    channel: format!("{name}{}", j + 1),
                    len: x.len(),
                    expected: n,
                });
            }
        }
    }
    for (name, x) in [("omega", s.omega), ("theta", s.theta)] {
        if x.len() != n {
            return Err(IdentError::LengthMismatch {
                channel: name.into(),
                len: x.len(),
                expected: n,
            });
        }
    }
    crate::numerics::check_revolutions(s.psi, "the periodic-coefficient regression")?;
    let own = |j: usize| if spec.coupled { j } else { 0 };
    let mut reg = PeriodicRegression::new(spec.clone())?;
    let mut q = vec![0.0; m];
    let mut qd = vec![0.0; m];
    let mut qdd = vec![0.0; m];
    let mut history = vec![Vec::with_capacity(n); m];
    for t in 0..n {
        for j in 0..m {
            q[j] = s.q[j][t];
            qd[j] = s.qdot[j][t];
            qdd[j] = s.qddot[j][t];
        }
        reg.update(s.psi[t], s.omega[t], &q, &qd, &qdd, s.theta[t])
            .map_err(|e| match e {
                IdentError::NotFinite { channel, value, .. } => IdentError::NotFinite {
                    channel,
                    index: t,
                    value,
                },
                other => other,
            })?;
        let c = reg.coefficients();
        for (j, mc) in c.iter().enumerate() {
            let p = s.psi[t];
            history[j].push([
                mc.stiffness[own(j)].eval(p),
                mc.damping[own(j)].eval(p),
                mc.pitch.eval(p),
                mc.forcing.as_ref().map_or(0.0, |f| f.eval(p)),
            ]);
        }
    }
    Ok(PeriodicFit {
        coefficients: reg.coefficients(),
        history,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(n_modes: usize, harmonics: usize) -> PeriodicSpec {
        PeriodicSpec::new(n_modes, harmonics)
    }

    #[test]
    fn the_thesis_spec_is_uncoupled_with_forcing_no_forgetting_and_a_diffuse_prior() {
        let s = PeriodicSpec::new(2, 3);
        let expected = PeriodicSpec {
            n_modes: 2,
            harmonics: 3,
            coupled: false,
            with_constant: true,
            lambda: 1.0,
            p0: 1e6,
        };
        assert_eq!(s, expected);
    }

    #[test]
    fn harmonics_and_modes_outside_their_ranges_are_refused() {
        let msg = |s| PeriodicRegression::new(s).unwrap_err().to_string();
        assert_eq!(
            msg(spec(1, 0)),
            "harmonics = 0 must be between 1 and 50 (H = 0 is a constant coefficient, not a periodic one)"
        );
        assert_eq!(
            msg(spec(1, 51)),
            "harmonics = 51 must be between 1 and 50 (H = 0 is a constant coefficient, not a periodic one)"
        );
        assert_eq!(msg(spec(21, 2)), "n_modes = 21 must be between 1 and 20");
        // One harmonic: 3 basis functions × (stiffness, damping, pitch, forcing) = 12 parameters.
        assert_eq!(PeriodicRegression::new(spec(1, 1)).unwrap().n_params(), 12);
    }
}
