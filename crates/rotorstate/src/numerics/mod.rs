//! Small numerical building blocks shared by the domain modules: Gauss–Legendre quadrature and
//! piecewise-linear tables.

/// Gauss–Legendre nodes and weights on `[-1, 1]` for `n` points (Golub–Welsch would be overkill:
/// Newton iteration on `P_n` from the Chebyshev guess, exact to rounding for `n ≤ 100`).
///
/// # Panics
/// If `n == 0`.
#[track_caller]
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    assert!(n > 0, "gauss_legendre needs at least one point");
    let mut nodes = vec![0.0; n];
    let mut weights = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (p, d) = legendre(n, x);
            dp = d;
            let dx = p / d;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let (_, d) = legendre(n, x);
        if d != 0.0 {
            dp = d;
        }
        nodes[i] = -x;
        nodes[n - 1 - i] = x;
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        weights[i] = w;
        weights[n - 1 - i] = w;
    }
    (nodes, weights)
}

/// Legendre polynomial `P_n(x)` and its derivative by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
        p0 = p1;
        p1 = p2;
    }
    let d = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, d)
}

/// Integrate `f` over `[a, b]` with a composite Gauss–Legendre rule: `panels` equal panels of
/// `nodes.len()` points each, nodes and weights from [`gauss_legendre`].
pub fn integrate(
    a: f64,
    b: f64,
    panels: usize,
    rule: &(Vec<f64>, Vec<f64>),
    mut f: impl FnMut(f64) -> f64,
) -> f64 {
    let h = (b - a) / panels as f64;
    let mut sum = 0.0;
    for p in 0..panels {
        let mid = a + (p as f64 + 0.5) * h;
        for (x, w) in rule.0.iter().zip(&rule.1) {
            sum += w * f(mid + 0.5 * h * x);
        }
    }
    0.5 * h * sum
}

/// A piecewise-linear table `y(x)` with strictly increasing `x`; constant beyond the ends.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearTable {
    x: Vec<f64>,
    y: Vec<f64>,
}

impl LinearTable {
    /// A table from points; the caller has checked that `x` is strictly increasing and the
    /// lengths agree.
    ///
    /// # Panics
    /// If the lengths differ or the table is empty.
    #[track_caller]
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Self {
        assert!(
            !x.is_empty() && x.len() == y.len(),
            "LinearTable needs equal, non-empty x and y"
        );
        LinearTable { x, y }
    }
    /// A constant table.
    pub fn constant(y: f64) -> Self {
        LinearTable {
            x: vec![0.0],
            y: vec![y],
        }
    }
    /// Interpolated value at `x`.
    pub fn at(&self, x: f64) -> f64 {
        let n = self.x.len();
        if n == 1 || x <= self.x[0] {
            return self.y[0];
        }
        if x >= self.x[n - 1] {
            return self.y[n - 1];
        }
        let i = self.x.partition_point(|&xi| xi <= x) - 1;
        let t = (x - self.x[i]) / (self.x[i + 1] - self.x[i]);
        self.y[i] + t * (self.y[i + 1] - self.y[i])
    }
    /// Breakpoints.
    pub fn x(&self) -> &[f64] {
        &self.x
    }
    /// Values at the breakpoints.
    pub fn y(&self) -> &[f64] {
        &self.y
    }
    /// Whether the table is a single constant.
    pub fn is_constant(&self) -> bool {
        self.y.iter().all(|&v| (v - self.y[0]).abs() <= 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        for n in 1..12 {
            let rule = gauss_legendre(n);
            // Exact for degree 2n − 1: ∫_0^2 x^(2n−1) dx = 2^(2n)/(2n).
            let deg = 2 * n - 1;
            let exact = 2f64.powi(deg as i32 + 1) / (deg as f64 + 1.0);
            assert_relative_eq!(
                integrate(0.0, 2.0, 1, &rule, |x| x.powi(deg as i32)),
                exact,
                max_relative = 1e-13
            );
        }
        // Five-point weights from Abramowitz & Stegun table 25.4.
        let (x, w) = gauss_legendre(5);
        assert_relative_eq!(x[4], 0.906_179_845_938_664, epsilon = 1e-15);
        assert_relative_eq!(w[4], 0.236_926_885_056_189, epsilon = 1e-15);
        assert_relative_eq!(w[2], 0.568_888_888_888_889, epsilon = 1e-15);
    }

    #[test]
    fn linear_table_interpolates_and_holds_ends() {
        let t = LinearTable::new(vec![0.0, 1.0, 3.0], vec![1.0, 3.0, 7.0]);
        assert_relative_eq!(t.at(0.5), 2.0);
        assert_relative_eq!(t.at(2.0), 5.0);
        assert_relative_eq!(t.at(-1.0), 1.0);
        assert_relative_eq!(t.at(4.0), 7.0);
    }
}
