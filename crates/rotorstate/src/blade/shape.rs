//! Mode shapes `η(r)`: polynomials in the span fraction `ξ` or piecewise cubic Hermite curves
//! (FEM results and tables). docs/model.md §0 and §1.4.

/// How a mode shape is described, as a function of the span fraction `ξ = (r − e)/(R − e)`.
#[derive(Debug, Clone, PartialEq)]
pub enum ShapeCurve {
    /// `η(ξ) = Σ_i c_i ξ^{p_i}` (the thesis's and OpenFAST's polynomial shapes).
    Polynomial {
        /// Powers `p_i` (non-negative).
        powers: Vec<i32>,
        /// Coefficients `c_i` (dimensionless).
        coefficients: Vec<f64>,
    },
    /// Piecewise cubic Hermite interpolation of nodal values `η_i` and slopes `dη/dξ` at strictly
    /// increasing nodes `ξ_i` from 0 to 1 (FEM modes, or tables through a cubic spline).
    Hermite {
        /// Nodes `ξ_i` in `[0, 1]`.
        nodes: Vec<f64>,
        /// `η(ξ_i)`.
        values: Vec<f64>,
        /// `dη/dξ(ξ_i)`.
        slopes: Vec<f64>,
    },
}

/// A mode shape on a blade: the curve in `ξ` plus the blade root `e` and radius `R` that map it
/// to radius `r` (m, from the rotation axis).
#[derive(Debug, Clone, PartialEq)]
pub struct ModeShape {
    curve: ShapeCurve,
    root: f64,
    radius: f64,
}

impl ModeShape {
    /// A shape from its curve for a blade with root (hinge or point of fixity) at `root` m and
    /// tip at `radius` m.
    pub fn new(curve: ShapeCurve, root: f64, radius: f64) -> Self {
        ModeShape {
            curve,
            root,
            radius,
        }
    }

    /// The rigid flap `η = (r − e)/R` (docs/model.md §0), whose coordinate is the flap angle in rad.
    pub fn rigid_flap(root: f64, radius: f64) -> Self {
        let length = radius - root;
        ModeShape::new(
            ShapeCurve::Polynomial {
                powers: vec![1],
                coefficients: vec![length / radius],
            },
            root,
            radius,
        )
    }

    /// The curve in `ξ`.
    pub fn curve(&self) -> &ShapeCurve {
        &self.curve
    }

    /// Blade root `e`, m.
    pub fn root(&self) -> f64 {
        self.root
    }

    /// Rotor radius `R`, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Span fraction `ξ = (r − e)/(R − e)` of radius `r` (m).
    pub fn span_fraction(&self, r: f64) -> f64 {
        (r - self.root) / (self.radius - self.root)
    }

    /// `η(ξ)` and its first and second derivatives with respect to `ξ`.
    pub fn eval_span(&self, xi: f64) -> [f64; 3] {
        match &self.curve {
            ShapeCurve::Polynomial {
                powers,
                coefficients,
            } => {
                let mut out = [0.0; 3];
                for (&p, &c) in powers.iter().zip(coefficients) {
                    let pf = p as f64;
                    out[0] += c * xi.powi(p);
                    if p >= 1 {
                        out[1] += c * pf * xi.powi(p - 1);
                    }
                    if p >= 2 {
                        out[2] += c * pf * (pf - 1.0) * xi.powi(p - 2);
                    }
                }
                out
            }
            ShapeCurve::Hermite {
                nodes,
                values,
                slopes,
            } => {
                let n = nodes.len();
                let i = if xi <= nodes[0] {
                    0
                } else if xi >= nodes[n - 1] {
                    n - 2
                } else {
                    nodes.partition_point(|&x| x <= xi) - 1
                }
                .min(n - 2);
                let h = nodes[i + 1] - nodes[i];
                let t = (xi - nodes[i]) / h;
                let (y0, y1, m0, m1) = (values[i], values[i + 1], slopes[i] * h, slopes[i + 1] * h);
                let (t2, t3) = (t * t, t * t * t);
                let v = (2.0 * t3 - 3.0 * t2 + 1.0) * y0
                    + (t3 - 2.0 * t2 + t) * m0
                    + (-2.0 * t3 + 3.0 * t2) * y1
                    + (t3 - t2) * m1;
                let d = (6.0 * t2 - 6.0 * t) * y0
                    + (3.0 * t2 - 4.0 * t + 1.0) * m0
                    + (-6.0 * t2 + 6.0 * t) * y1
                    + (3.0 * t2 - 2.0 * t) * m1;
                let dd = (12.0 * t - 6.0) * y0
                    + (6.0 * t - 4.0) * m0
                    + (-12.0 * t + 6.0) * y1
                    + (6.0 * t - 2.0) * m1;
                [v, d / h, dd / (h * h)]
            }
        }
    }

    /// `η(r)`, dimensionless (deflection over `R` per unit modal coordinate).
    pub fn value(&self, r: f64) -> f64 {
        self.eval_span(self.span_fraction(r))[0]
    }

    /// `η'(r) = dη/dr`, 1/m.
    pub fn slope(&self, r: f64) -> f64 {
        self.eval_span(self.span_fraction(r))[1] / (self.radius - self.root)
    }

    /// `η''(r) = d²η/dr²`, 1/m².
    pub fn curvature(&self, r: f64) -> f64 {
        let l = self.radius - self.root;
        self.eval_span(self.span_fraction(r))[2] / (l * l)
    }

    /// The same shape multiplied by `factor` (re-normalisation).
    pub fn scaled(&self, factor: f64) -> Self {
        let curve = match &self.curve {
            ShapeCurve::Polynomial {
                powers,
                coefficients,
            } => ShapeCurve::Polynomial {
                powers: powers.clone(),
                coefficients: coefficients.iter().map(|c| c * factor).collect(),
            },
            ShapeCurve::Hermite {
                nodes,
                values,
                slopes,
            } => ShapeCurve::Hermite {
                nodes: nodes.clone(),
                values: values.iter().map(|v| v * factor).collect(),
                slopes: slopes.iter().map(|v| v * factor).collect(),
            },
        };
        ModeShape { curve, ..*self }
    }

    /// A shape through a table of `(ξ_i, η_i)` points: a natural cubic spline written as Hermite
    /// segments. The caller has checked that `ξ` is strictly increasing with at least 2 points.
    pub fn from_table(xi: &[f64], eta: &[f64], root: f64, radius: f64) -> Self {
        let slopes = spline_slopes(xi, eta);
        ModeShape::new(
            ShapeCurve::Hermite {
                nodes: xi.to_vec(),
                values: eta.to_vec(),
                slopes,
            },
            root,
            radius,
        )
    }
}

/// Slopes of the natural cubic spline through `(x_i, y_i)` (tridiagonal solve).
fn spline_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n == 2 {
        let s = (y[1] - y[0]) / (x[1] - x[0]);
        return vec![s, s];
    }
    // Equations for slopes m_i of a C² cubic spline with natural ends (second derivative zero).
    let mut a = vec![0.0; n];
    let mut b = vec![0.0; n];
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    let h: Vec<f64> = (0..n - 1).map(|i| x[i + 1] - x[i]).collect();
    let del: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    b[0] = 2.0;
    c[0] = 1.0;
    d[0] = 3.0 * del[0];
    for i in 1..n - 1 {
        a[i] = h[i];
        b[i] = 2.0 * (h[i - 1] + h[i]);
        c[i] = h[i - 1];
        d[i] = 3.0 * (h[i] * del[i - 1] + h[i - 1] * del[i]);
    }
    a[n - 1] = 1.0;
    b[n - 1] = 2.0;
    d[n - 1] = 3.0 * del[n - 2];
    // Thomas algorithm.
    for i in 1..n {
        let w = a[i] / b[i - 1];
        b[i] -= w * c[i - 1];
        d[i] -= w * d[i - 1];
    }
    let mut m = vec![0.0; n];
    m[n - 1] = d[n - 1] / b[n - 1];
    for i in (0..n - 1).rev() {
        m[i] = (d[i] - c[i] * m[i + 1]) / b[i];
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn polynomial_shape_and_its_derivatives_in_radius() {
        // η = ξ² on a blade from e = 1 m to R = 5 m: dη/dr = 2ξ/4, d²η/dr² = 2/16.
        let s = ModeShape::new(
            ShapeCurve::Polynomial {
                powers: vec![2],
                coefficients: vec![1.0],
            },
            1.0,
            5.0,
        );
        assert_relative_eq!(s.value(3.0), 0.25);
        assert_relative_eq!(s.slope(3.0), 0.25);
        assert_relative_eq!(s.curvature(3.0), 0.125);
    }

    #[test]
    fn rigid_flap_is_r_minus_e_over_r() {
        let s = ModeShape::rigid_flap(0.3, 8.0);
        assert_relative_eq!(s.value(4.0), 3.7 / 8.0, max_relative = 1e-14);
        assert_relative_eq!(s.slope(6.0), 1.0 / 8.0, max_relative = 1e-14);
    }

    #[test]
    fn spline_table_reproduces_a_cubic_with_natural_ends_exactly_when_linear() {
        // A natural spline reproduces any straight line exactly.
        let xi = [0.0, 0.2, 0.5, 0.7, 1.0];
        let eta: Vec<f64> = xi.iter().map(|x| 0.3 + 2.0 * x).collect();
        let s = ModeShape::from_table(&xi, &eta, 0.0, 1.0);
        for x in [0.05, 0.33, 0.61, 0.99] {
            assert_relative_eq!(s.eval_span(x)[0], 0.3 + 2.0 * x, epsilon = 1e-14);
            assert_relative_eq!(s.eval_span(x)[1], 2.0, epsilon = 1e-13);
        }
    }
}
