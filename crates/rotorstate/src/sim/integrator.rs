//! Fixed-step explicit integrators with scratch allocated once (no allocation per step).

/// The integration method.
/// Written `simulation.integrator = "rk4"` (the default) or `"heun"` (docs/model.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Classical fourth-order Runge–Kutta (global error O(h⁴); stable for `|λh| ≲ 2.8` on the
    /// imaginary axis).
    #[default]
    Rk4,
    /// Heun's second-order method (explicit trapezoid; global error O(h²)).
    Heun,
}

impl Integrator {
    /// Right-hand-side evaluations per step.
    pub fn stages(self) -> usize {
        match self {
            Integrator::Rk4 => 4,
            Integrator::Heun => 2,
        }
    }

    /// Order of the global error.
    pub fn order(self) -> usize {
        match self {
            Integrator::Rk4 => 4,
            Integrator::Heun => 2,
        }
    }
}

/// An integrator with its stage vectors for states of a fixed dimension.
#[derive(Debug, Clone)]
pub struct Stepper {
    method: Integrator,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Stepper {
    /// A stepper for states of dimension `n`.
    pub fn new(method: Integrator, n: usize) -> Self {
        Stepper {
            method,
            k1: vec![0.0; n],
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            tmp: vec![0.0; n],
        }
    }

    /// The method.
    pub fn method(&self) -> Integrator {
        self.method
    }

    /// Advance `x` from time `t` by `h` (s) for `ẋ = f(t, x)`; `f(t, x, dx)` writes `dx`.
    ///
    /// # Panics
    /// If `x` does not have the stepper's dimension.
    #[track_caller]
    #[inline]
    pub fn step(
        &mut self,
        t: f64,
        h: f64,
        x: &mut [f64],
        f: &mut impl FnMut(f64, &[f64], &mut [f64]),
    ) {
        assert_eq!(x.len(), self.k1.len(), "state dimension");
        match self.method {
            Integrator::Rk4 => {
                f(t, x, &mut self.k1);
                for ((y, x), k) in self.tmp.iter_mut().zip(x.iter()).zip(&self.k1) {
                    *y = x + 0.5 * h * k;
                }
                f(t + 0.5 * h, &self.tmp, &mut self.k2);
                for ((y, x), k) in self.tmp.iter_mut().zip(x.iter()).zip(&self.k2) {
                    *y = x + 0.5 * h * k;
                }
                f(t + 0.5 * h, &self.tmp, &mut self.k3);
                for ((y, x), k) in self.tmp.iter_mut().zip(x.iter()).zip(&self.k3) {
                    *y = x + h * k;
                }
                f(t + h, &self.tmp, &mut self.k4);
                let h6 = h / 6.0;
                for (i, xi) in x.iter_mut().enumerate() {
                    *xi += h6 * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
                }
            }
            Integrator::Heun => {
                f(t, x, &mut self.k1);
                for ((y, x), k) in self.tmp.iter_mut().zip(x.iter()).zip(&self.k1) {
                    *y = x + h * k;
                }
                f(t + h, &self.tmp, &mut self.k2);
                for (i, xi) in x.iter_mut().enumerate() {
                    *xi += 0.5 * h * (self.k1[i] + self.k2[i]);
                }
            }
        }
    }
}
