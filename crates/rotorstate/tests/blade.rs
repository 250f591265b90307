//! Blade modal model against independent references (docs/model.md §1): published rotating-beam
//! frequencies, the classic Southwell coefficients, analytic hinged and tip-mass cases, the
//! dense eigen-solver oracle and the thesis's numbers.

use approx::assert_relative_eq;
use rotorstate::blade::fem::{dense_eigenpairs, FemModel};
use rotorstate::blade::{Blade, BladeConfig, BladeError, Distribution, RootCondition};
use rotorstate::config::units::Quantity;
use rotorstate::scenario::Config;

#[path = "../src/testing/zip_eq.rs"]
mod zip_eq;
use zip_eq::zip_eq;

/// Published values carry 5 significant figures; the brief asks for 0.1%.
const PUBLISHED: f64 = 1e-3;
/// The classic Southwell coefficients 1.193 and 6.48 are quoted to 4 and 3 figures.
const SOUTHWELL_QUOTED: f64 = 1e-3;
/// Agreement of the banded solver with the dense oracle.
const ORACLE: f64 = 1e-9;
/// Orthogonality of M-normalised vectors.
const ORTHOGONAL: f64 = 1e-10;

/// A uniform blade of unit mass per length and stiffness, from `e` to `R`.
fn uniform(
    root: RootCondition,
    e: f64,
    big_r: f64,
    m: f64,
    ei: f64,
    elements: usize,
    modes: usize,
) -> Blade {
    BladeConfig {
        root: Some(root),
        modes: Some(modes),
        mass_per_length: Some(Distribution::Uniform(Quantity::si(m))),
        flap_stiffness: Some(Distribution::Uniform(Quantity::si(ei))),
        elements: Some(elements),
        ..Default::default()
    }
    .check(big_r, e)
    .unwrap()
}

fn with_tip_mass(blade_cfg: BladeConfig, tip: f64, big_r: f64, e: f64) -> Blade {
    BladeConfig {
        tip_mass: Some(Quantity::si(tip)),
        ..blade_cfg
    }
    .check(big_r, e)
    .unwrap()
}

/// Uniform cantilever, L = 1, m = EI = 1, zero offset: `ω L² sqrt(m/EI) = ω` and `λ = Ω`.
/// Non-rotating: (β_n L)² with β_n L = 1.875104, 4.694091, 7.854757 (Blevins, *Formulas for
/// natural frequency and mode shape*, table 8-1) = 3.5160, 22.034, 61.697.
/// Rotating, λ = 4: 5.5850, 24.273 (Hodges & Rutkowski, AIAA J. 19(11), 1981, table 1; Wright,
/// Smith, Thresher & Wang, J. Appl. Mech. 49, 1982).
#[test]
fn uniform_cantilever_matches_published_rotating_beam_frequencies() {
    let blade = uniform(RootCondition::Cantilever, 0.0, 1.0, 1.0, 1.0, 50, 3);
    let fem = FemModel::new(&blade).unwrap();
    let rest = fem.modes_at(0.0).unwrap();
    for (mode, reference) in zip_eq(&rest.modes, [3.5160, 22.034, 61.697]) {
        assert_relative_eq!(mode.frequency, reference, max_relative = PUBLISHED);
    }
    let spinning = fem.modes_at(4.0).unwrap();
    for (mode, reference) in zip_eq(&spinning.modes[..2], [5.5850, 24.273]) {
        assert_relative_eq!(mode.frequency, reference, max_relative = PUBLISHED);
    }
    // The same through Blade::modes_at.
    let via_blade = blade.modes_at(4.0).unwrap();
    assert_relative_eq!(
        via_blade.modes[0].frequency,
        spinning.modes[0].frequency,
        max_relative = 1e-12
    );
}

/// Classic Southwell coefficients of the uniform cantilever with zero offset, from the
/// Rayleigh quotient of the non-rotating shapes: K₁ ≈ 1.193, K₂ ≈ 6.48 (e.g. Bramwell,
/// *Helicopter Dynamics*, §6; Johnson, *Helicopter Theory*, §9.2).
#[test]
fn uniform_cantilever_southwell_coefficients_are_the_classic_ones() {
    let blade = uniform(RootCondition::Cantilever, 0.0, 1.0, 1.0, 1.0, 50, 2);
    let fem = FemModel::new(&blade).unwrap();
    let k = fem.southwell_coefficients();
    assert_relative_eq!(k[0], 1.193, max_relative = SOUTHWELL_QUOTED);
    assert_relative_eq!(k[1], 6.48, max_relative = SOUTHWELL_QUOTED);
    // The Rayleigh quotient of Blade::rayleigh_southwell on the returned non-rotating shape.
    let rest = fem.modes_at(0.0).unwrap();
    for (mode, &kj) in zip_eq(&rest.modes, k) {
        assert_relative_eq!(
            blade.rayleigh_southwell(&mode.shape),
            kj,
            max_relative = 1e-6
        );
        assert_relative_eq!(mode.southwell, kj, max_relative = 1e-14);
    }
    // Offset raises them (docs/model.md §1.3).
    let offset = uniform(RootCondition::Cantilever, 0.1, 1.1, 1.0, 1.0, 50, 2);
    let ko = FemModel::new(&offset).unwrap();
    assert!(ko.southwell_coefficients()[0] > k[0] + 0.05);
}

/// The Southwell coefficient at speed, `K(Ω) = (ω² − ω_NR²)/Ω²`, on the uniform cantilever of
/// the published frequencies above: at λ = 4, (5.5850² − 3.5160²)/16 = 1.1769 from Hodges &
/// Rutkowski and Blevins — below the Rayleigh quotient 1.193 of the non-rotating shape, as
/// Rayleigh's principle requires of the first mode — and it tends to that quotient as Ω → 0.
#[test]
fn southwell_at_speed_reproduces_the_published_rotating_frequency() {
    let blade = uniform(RootCondition::Cantilever, 0.0, 1.0, 1.0, 1.0, 50, 2);
    let at_4 = blade.modes_at(4.0).unwrap();
    let published = (5.5850f64.powi(2) - 3.5160f64.powi(2)) / 16.0;
    // The published frequencies carry 5 digits: 1e-4 relative each, 4e-4 on the difference.
    assert_relative_eq!(at_4.southwell_at_speed(0), published, max_relative = 4e-4);
    assert!(at_4.southwell_at_speed(0) < at_4.modes[0].southwell);
    let slow = blade.modes_at(0.01).unwrap();
    assert_relative_eq!(
        slow.southwell_at_speed(0),
        slow.modes[0].southwell,
        max_relative = 1e-4
    );
}

/// Hinged uniform blade: the non-rotating flap mode is the rigid line `(r − e)` with
/// ω = 0, whose Rayleigh quotient is exactly `ν₁² = 1 + (3/2) e/(R − e)`; with e = 0 the line
/// is an exact rotating mode (ω = Ω); for e > 0 a stiff blade approaches the rigid value.
#[test]
fn hinged_uniform_blade_flap_mode() {
    let (e, big_r) = (0.3, 8.0);
    let nu2 = 1.0 + 1.5 * e / (big_r - e);
    let blade = uniform(RootCondition::Hinged, e, big_r, 12.0, 1.0e5, 40, 3);
    let fem = FemModel::new(&blade).unwrap();
    assert_relative_eq!(fem.southwell_coefficients()[0], nu2, max_relative = 1e-10);
    assert!(
        fem.nonrotating_frequencies()[0] < 1e-6,
        "{:?}",
        fem.nonrotating_frequencies()
    );
    // Normalisation: η₁(R) = (R − e)/R, so q₁ ≈ β; elastic modes η(R) = 1.
    let modes = blade.modes_at(27.0).unwrap();
    assert_relative_eq!(
        modes.modes[0].shape.value(big_r),
        (big_r - e) / big_r,
        max_relative = 1e-12
    );
    assert_relative_eq!(modes.modes[1].shape.value(big_r), 1.0, max_relative = 1e-12);
    // Zero offset: exact.
    let zero = uniform(RootCondition::Hinged, 0.0, 8.0, 12.0, 1.0e5, 40, 2);
    let m0 = zero.modes_at(27.0).unwrap();
    assert_relative_eq!(m0.frequency_ratio(0), 1.0, max_relative = 1e-9);
    // Stiff blade with offset: ν₁² → 1 + 1.5 e/(R − e) (the elastic correction is O(Ω²/ω₂²)).
    let stiff = uniform(RootCondition::Hinged, e, big_r, 12.0, 1.0e9, 40, 2);
    let ms = stiff.modes_at(27.0).unwrap();
    assert_relative_eq!(ms.frequency_ratio(0).powi(2), nu2, max_relative = 1e-4);
    // Flexible blade: the flap mode softens a little below the rigid value.
    assert!(modes.frequency_ratio(0).powi(2) < nu2);
}

/// Mass-orthogonality `Φᵀ M Φ = I` (vectors) and the generalised masses of the normalised shapes
/// equal `∫ m η² dr + m_tip η(R)²` computed independently by quadrature.
#[test]
fn modes_are_mass_orthogonal_and_generalised_masses_agree() {
    let cfg = BladeConfig {
        root: Some(RootCondition::Cantilever),
        modes: Some(5),
        mass_per_length: Some(Distribution::Table {
            span_fraction: vec![0.0, 0.3, 1.0],
            values: vec![Quantity::si(20.0), Quantity::si(14.0), Quantity::si(9.0)],
        }),
        flap_stiffness: Some(Distribution::Table {
            span_fraction: vec![0.0, 0.5, 1.0],
            values: vec![
                Quantity::si(4.0e5),
                Quantity::si(1.5e5),
                Quantity::si(5.0e4),
            ],
        }),
        elements: Some(30),
        ..Default::default()
    };
    let blade = with_tip_mass(cfg, 3.0, 6.0, 0.5);
    let fem = FemModel::new(&blade).unwrap();
    let pairs = fem.eigenpairs(30.0, 5).unwrap();
    for i in 0..5 {
        for j in 0..5 {
            let expected = if i == j { 1.0 } else { 0.0 };
            assert_relative_eq!(
                fem.mass().quad(&pairs.vectors[i], &pairs.vectors[j]),
                expected,
                epsilon = ORTHOGONAL
            );
        }
    }
    let modes = fem.modes_from(30.0, &pairs);
    for mode in &modes.modes {
        // Blade::generalised_mass uses 48 fixed panels that align neither with the 30 elements
        // (kinks of η'') nor with the table breakpoint at ξ = 0.3 (kink of m): a few 1e-6.
        assert_relative_eq!(
            mode.generalised_mass,
            blade.generalised_mass(&mode.shape),
            max_relative = 1e-5
        );
    }
}

/// Frequencies converge as h⁴ (Hermite cubics, energy-norm error O(h²), eigenvalue O(h⁴)).
#[test]
fn frequencies_converge_at_fourth_order_in_element_size() {
    let reference = uniform(RootCondition::Cantilever, 0.0, 1.0, 1.0, 1.0, 160, 3)
        .modes_at(4.0)
        .unwrap();
    let error = |n: usize| {
        let m = uniform(RootCondition::Cantilever, 0.0, 1.0, 1.0, 1.0, n, 3)
            .modes_at(4.0)
            .unwrap();
        (m.modes[2].frequency - reference.modes[2].frequency) / reference.modes[2].frequency
    };
    let (e4, e8, e16) = (error(4), error(8), error(16));
    assert!(e4 > 0.0 && e8 > 0.0 && e16 > 0.0, "FEM is an upper bound");
    let order1 = (e4 / e8).log2();
    let order2 = (e8 / e16).log2();
    assert!((3.5..4.5).contains(&order1), "observed order {order1}");
    assert!((3.5..4.5).contains(&order2), "observed order {order2}");
}

/// The banded Sturm/inverse-iteration solver agrees with the dense Cholesky + symmetric eigen
/// oracle on the rotating, hinged, tapered preset-like blade.
#[test]
fn banded_solver_equals_dense_oracle() {
    for root in [RootCondition::Hinged, RootCondition::Cantilever] {
        let blade = uniform(root, 0.3, 8.0, 12.0, 1.0e5, 25, 6);
        let fem = FemModel::new(&blade).unwrap();
        for omega in [0.0, 27.0, 80.0] {
            let k = fem.stiffness_at(omega);
            let pairs = fem.eigenpairs(omega, 6).unwrap();
            let (values, vectors) =
                dense_eigenpairs(&k.to_dense(), &fem.mass().to_dense()).unwrap();
            for j in 0..6 {
                // Absolute floor for the hinged rigid mode at rest (λ = 0).
                assert_relative_eq!(
                    pairs.values[j],
                    values[j],
                    max_relative = ORACLE,
                    epsilon = 1e-6
                );
                // Same vector up to sign.
                let dot: f64 = (0..fem.dofs())
                    .map(|i| pairs.vectors[j][i] * vectors[(i, j)])
                    .sum::<f64>();
                let mv: Vec<f64> = (0..fem.dofs()).map(|i| vectors[(i, j)]).collect();
                let mac = fem.mass().quad(&pairs.vectors[j], &mv).abs();
                assert!(dot.is_finite());
                assert_relative_eq!(mac, 1.0, epsilon = 1e-8);
            }
        }
    }
}

/// Cantilever with a tip mass `M_t = μ m L`: the frequency equation
/// `1 + cos β cosh β + μ β (cos β sinh β − sin β cosh β) = 0`, `ω = β² sqrt(EI/(m L⁴))`
/// (Blevins table 8-1, case 4), solved here by bisection; for μ = 1 Blevins gives β₁ = 1.24792.
#[test]
fn cantilever_with_tip_mass_matches_its_frequency_equation() {
    let mu: f64 = 1.0;
    let f = |b: f64| 1.0 + b.cos() * b.cosh() + mu * b * (b.cos() * b.sinh() - b.sin() * b.cosh());
    let root_between = |mut a: f64, mut b: f64| {
        assert!(f(a) * f(b) < 0.0);
        for _ in 0..200 {
            let c = 0.5 * (a + b);
            if f(a) * f(c) <= 0.0 {
                b = c;
            } else {
                a = c;
            }
        }
        0.5 * (a + b)
    };
    let b1 = root_between(0.5, 2.0);
    let b2 = root_between(3.0, 4.5);
    assert_relative_eq!(b1, 1.24792, max_relative = 1e-5);
    let cfg = BladeConfig {
        root: Some(RootCondition::Cantilever),
        modes: Some(2),
        mass_per_length: Some(Distribution::Uniform(Quantity::si(1.0))),
        flap_stiffness: Some(Distribution::Uniform(Quantity::si(1.0))),
        elements: Some(60),
        ..Default::default()
    };
    let blade = with_tip_mass(cfg, mu, 1.0, 0.0);
    let modes = blade.modes_at(0.0).unwrap();
    assert_relative_eq!(modes.modes[0].frequency, b1 * b1, max_relative = 1e-7);
    assert_relative_eq!(modes.modes[1].frequency, b2 * b2, max_relative = 1e-6);
}

/// `P_n(t)`, `P_n'(t)`, `P_n''(t)` for `|t| < 1`: the three-term recurrence, the derivatives from
/// `(1 − t²) P_n' = n (P_{n−1} − t P_n)` and Legendre's equation.
fn legendre(n: usize, t: f64) -> (f64, f64, f64) {
    if n == 0 {
        return (1.0, 0.0, 0.0);
    }
    let (mut prev, mut p) = (1.0, t);
    for k in 2..=n {
        let k = k as f64;
        let next = ((2.0 * k - 1.0) * t * p - (k - 1.0) * prev) / k;
        prev = p;
        p = next;
    }
    let nf = n as f64;
    let dp = nf * (prev - t * p) / (1.0 - t * t);
    let ddp = (2.0 * t * dp - nf * (nf + 1.0) * p) / (1.0 - t * t);
    (p, dp, ddp)
}

/// Gauss–Legendre nodes and weights on `[−1, 1]` (Newton's method on `P_n`).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut t = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            for _ in 0..100 {
                let (p, dp, _) = legendre(n, t);
                t -= p / dp;
                if (p / dp).abs() < 1e-16 {
                    break;
                }
            }
            let (_, dp, _) = legendre(n, t);
            (t, 2.0 / ((1.0 - t * t) * dp * dp))
        })
        .collect()
}

/// Rotating flap frequencies (rad/s, ascending) of a uniform blade hinged at `e` by the
/// Rayleigh–Ritz method — an independent reference for the FEM: the weak form of docs/model.md §1.2,
/// `(K_EI + K_T(Ω)) c = ω² M c` with `T(r) = m Ω² (R² − r²)/2`, on the global polynomial basis
/// `w_k = P_k(t) − P_k(−1)`, `k = 1..p`, `t = 2(r − e)/(R − e) − 1` (zero deflection at the hinge;
/// the moment-free root and free tip are natural), integrals exact by Gauss quadrature.
fn ritz_hinged_uniform(e: f64, big_r: f64, m: f64, ei: f64, omega: f64, p: usize) -> Vec<f64> {
    use nalgebra::DMatrix;
    let l = big_r - e;
    let mut k = DMatrix::<f64>::zeros(p, p);
    let mut mass = DMatrix::<f64>::zeros(p, p);
    for (t, w) in gauss_legendre(p + 2) {
        let r = e + 0.5 * (t + 1.0) * l;
        let dr = 0.5 * l * w;
        let tension = 0.5 * m * omega * omega * (big_r * big_r - r * r);
        let basis: Vec<(f64, f64, f64)> = (1..=p)
            .map(|n| {
                let (v, d, dd) = legendre(n, t);
                let at_root = if n % 2 == 0 { 1.0 } else { -1.0 };
                (v - at_root, d * 2.0 / l, dd * 4.0 / (l * l))
            })
            .collect();
        for (i, bi) in basis.iter().enumerate() {
            for (j, bj) in basis.iter().enumerate() {
                k[(i, j)] += dr * (ei * bi.2 * bj.2 + tension * bi.1 * bj.1);
                mass[(i, j)] += dr * m * bi.0 * bj.0;
            }
        }
    }
    let l_inv = mass.cholesky().unwrap().l().try_inverse().unwrap();
    let a = &l_inv * k * l_inv.transpose();
    let mut w: Vec<f64> = a
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .map(|v| v.sqrt())
        .collect();
    w.sort_by(f64::total_cmp);
    w
}

/// `bittanti-lovera` preset (uniform m = 12 kg/m, EI = 1e5 N·m², hinged at e = 0.3 m, R = 8 m,
/// Ω = 27 rad/s, docs/model.md §9): the FEM's rotating frequencies against the Rayleigh–Ritz solution
/// of the same beam. (docs/model.md §9's "≈ 1.03, 2.70, 5.12, 8.51 /rev" were printed from this code,
/// so they are no reference; the rigid-flap Rayleigh quotient `ν² = 1 + (3/2) e/(R − e)` of
/// docs/model.md §1.2 is, as an upper bound on the nearly rigid first mode.)
#[test]
fn bittanti_lovera_preset_frequencies_match_a_rayleigh_ritz_solution() {
    let setup = Config::preset("bittanti-lovera").unwrap().check().unwrap();
    let omega = setup.rotor.speed();
    assert_relative_eq!(omega, 27.0);
    let modes = setup.blade.modes_at(omega).unwrap();
    let ratios: Vec<f64> = (0..4).map(|j| modes.frequency_ratio(j)).collect();
    // Ritz with 16 and 18 terms agree to 1e-12 on these four: converged.
    let ritz = ritz_hinged_uniform(0.3, 8.0, 12.0, 1.0e5, 27.0, 18);
    let ritz16 = ritz_hinged_uniform(0.3, 8.0, 12.0, 1.0e5, 27.0, 16);
    eprintln!(
        "bittanti-lovera ratios: FEM {ratios:?}, Ritz {:?}",
        &ritz[..4]
    );
    assert_eq!(ratios.len(), 4);
    for (j, nu) in ratios.iter().enumerate() {
        assert_relative_eq!(ritz[j], ritz16[j], max_relative = 1e-10);
        // 50 Hermite elements: the FEM's frequency error falls as h⁴, far below 1e-6 here.
        assert_relative_eq!(*nu, ritz[j] / 27.0, max_relative = 1e-6);
    }
    let rigid = (1.0 + 1.5 * 0.3 / 7.7f64).sqrt();
    assert!(ratios[0] <= rigid && ratios[0] > rigid - 1e-3, "{ratios:?}");
    assert_relative_eq!(modes.modes[1].damping_ratio, 0.01);
    assert_relative_eq!(modes.modes[0].damping_ratio, 0.0);
}

/// The FEM refuses a modal blade with a clear error, not a panic.
#[test]
fn fem_of_a_modal_blade_is_an_error() {
    let setup = Config::preset("prdl").unwrap().check().unwrap();
    let err = FemModel::new(&setup.blade).unwrap_err();
    assert!(matches!(err, BladeError::NotStructural { .. }));
    assert!(err.to_string().contains("needs a structural blade"));
    // More modes than the mesh has: an error.
    let blade = uniform(RootCondition::Cantilever, 0.0, 1.0, 1.0, 1.0, 2, 3).with_mode_count(5);
    assert_eq!(
        FemModel::new(&blade).unwrap_err(),
        BladeError::TooFewModes {
            available: 4,
            requested: 5
        }
    );
    let fem = FemModel::new(&uniform(
        RootCondition::Cantilever,
        0.0,
        1.0,
        1.0,
        1.0,
        4,
        2,
    ))
    .unwrap();
    assert_eq!(
        fem.modes_at(f64::NAN).unwrap_err().to_string(),
        "rotor speed = NaN rad/s must be finite and ≥ 0"
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 16, ..Default::default() })]
    /// Random tapered blades, either root, random speed and tip mass: the banded modes are
    /// M-orthonormal and equal the dense oracle's.
    #[test]
    fn random_blades_give_orthogonal_modes_equal_to_the_oracle(
        hinged in proptest::bool::ANY,
        m_root in 5.0f64..30.0, m_tip in 2.0f64..15.0,
        ei_root in 1e4f64..1e6, ei_tip in 1e3f64..1e5,
        tip in 0.0f64..5.0, omega in 0.0f64..60.0, elements in 6usize..30,
    ) {
        let cfg = BladeConfig {
            root: Some(if hinged { RootCondition::Hinged } else { RootCondition::Cantilever }),
            modes: Some(4),
            mass_per_length: Some(Distribution::Table {
                span_fraction: vec![0.0, 1.0],
                values: vec![Quantity::si(m_root), Quantity::si(m_tip)],
            }),
            flap_stiffness: Some(Distribution::Table {
                span_fraction: vec![0.0, 1.0],
                values: vec![Quantity::si(ei_root), Quantity::si(ei_tip)],
            }),
            elements: Some(elements),
            ..Default::default()
        };
        let blade = with_tip_mass(cfg, tip, 6.0, 0.4);
        let fem = FemModel::new(&blade).unwrap();
        let pairs = fem.eigenpairs(omega, 4).unwrap();
        let (values, _) =
            dense_eigenpairs(&fem.stiffness_at(omega).to_dense(), &fem.mass().to_dense()).unwrap();
        for (i, (&got, &want)) in pairs.values.iter().zip(&values).enumerate() {
            approx::assert_relative_eq!(got, want, max_relative = 1e-8, epsilon = 1e-6);
            for j in 0..4 {
                let expected = if i == j { 1.0 } else { 0.0 };
                approx::assert_relative_eq!(
                    fem.mass().quad(&pairs.vectors[i], &pairs.vectors[j]),
                    expected,
                    epsilon = 1e-9
                );
            }
        }
    }
}
