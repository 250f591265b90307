//! The `[blade]` configuration section and the checked [`Blade`] (docs/model.md §1.1).

use serde::Deserialize;

use super::shape::ModeShape;
use crate::config::units::{Inertia, Mass, Quantity, QuantityKind, Rate};
use crate::config::{field, ConfigError};
use crate::numerics::LinearTable;

/// Root condition of the blade at `e` (`rotor.hinge_offset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RootCondition {
    /// Articulated: deflection fixed at the hinge, slope free (flap hinge).
    Hinged,
    /// Hingeless: deflection and slope fixed at the point of fixity.
    Cantilever,
}

/// A spanwise property: one value (uniform) or a table over span fraction `ξ`.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution<K> {
    /// The same value from root to tip.
    Uniform(Quantity<K>),
    /// Values at span fractions `ξ` (strictly increasing, in `[0, 1]`), linear in between.
    Table {
        /// Span fractions `ξ`.
        span_fraction: Vec<f64>,
        /// Values at those stations.
        values: Vec<Quantity<K>>,
    },
}

impl<'de, K: QuantityKind> Deserialize<'de> for Distribution<K> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields, bound = "")]
        struct Table<K: QuantityKind> {
            span_fraction: Vec<f64>,
            values: Vec<Quantity<K>>,
        }
        let value = toml::Value::deserialize(d)?;
        match value {
            toml::Value::Table(_) => {
                let t: Table<K> = value.try_into().map_err(|e| {
                    serde::de::Error::custom(format!(
                        "a table needs `span_fraction = [...]` and `values = [...]`: {e}"
                    ))
                })?;
                Ok(Distribution::Table {
                    span_fraction: t.span_fraction,
                    values: t.values,
                })
            }
            other => Quantity::<K>::deserialize(other)
                .map(Distribution::Uniform)
                .map_err(serde::de::Error::custom),
        }
    }
}

/// One value for every mode, or one per mode.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum OneOrMany {
    /// The same value for every mode.
    One(f64),
    /// One value per mode, mode 1 first.
    Many(Vec<f64>),
}

/// One user-supplied mode (`[[blade.shape]]`) of a modal blade.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeConfig {
    /// Polynomial coefficients `c_p` of `η(ξ) = Σ c_p ξ^p`, for powers `first_power`, `first_power + 1`, ….
    pub coefficients: Option<Vec<f64>>,
    /// Power of the first coefficient (default 2: no constant or linear term, as for a cantilever).
    pub first_power: Option<i32>,
    /// Tabulated shape: span fractions `ξ` (strictly increasing, in `[0, 1]`).
    pub span_fraction: Option<Vec<f64>>,
    /// Tabulated shape: `η` at `span_fraction`.
    pub values: Option<Vec<f64>>,
    /// `true` for the rigid flap `η = (r − e)/R` of an articulated blade.
    pub rigid: Option<bool>,
    /// Non-rotating natural frequency (`"2.34 Hz"`, rad/s as a number).
    pub nonrotating_frequency: Option<Rate>,
    /// Rotating natural frequency at `at_speed`, instead of `nonrotating_frequency`.
    pub rotating_frequency: Option<Rate>,
    /// Rotor speed at which `rotating_frequency` holds.
    pub at_speed: Option<Rate>,
    /// Southwell coefficient `K` (docs/model.md §1.3); the Rayleigh quotient of the shape when omitted.
    pub southwell: Option<f64>,
}

/// The `[blade]` section as written in a configuration file.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct BladeConfig {
    /// `hinged` (articulated) or `cantilever` (hingeless) at `rotor.hinge_offset`. Default `hinged`
    /// when `rotor.hinge_offset` > 0 would be a guess, so it is required.
    pub root: Option<RootCondition>,
    /// Number of out-of-plane modes kept (default: 4 for a structural blade, all shapes for a modal one).
    pub modes: Option<usize>,
    /// Mass per length `m(ξ)`, kg/m.
    pub mass_per_length: Option<Distribution<crate::config::units::MassPerLengthKind>>,
    /// Total blade mass outboard of the root, spread uniformly, kg (instead of `mass_per_length`).
    pub mass: Option<Mass>,
    /// Flap stiffness `EI(ξ)`, N·m² (structural blades).
    pub flap_stiffness: Option<Distribution<crate::config::units::FlexuralStiffnessKind>>,
    /// Concentrated tip mass at `R`, kg.
    pub tip_mass: Option<Mass>,
    /// Viscous damping ratio per mode (a number applies to every elastic mode; a hinged blade's
    /// flap mode gets 0 unless a list is given).
    pub damping_ratio: Option<OneOrMany>,
    /// Number of finite elements for a structural blade (default 50).
    pub elements: Option<usize>,
    /// Flap inertia about the root used for the Lock number, kg·m² (default `∫ m (r − e)² dr`).
    pub flap_inertia: Option<Inertia>,
    /// User mode shapes: a modal blade (docs/model.md §1.1). Without them the blade is structural.
    pub shape: Option<Vec<ShapeConfig>>,
}

/// How a modal blade's frequency was given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrequencySpec {
    /// Non-rotating frequency `ω_NR`, rad/s.
    NonRotating(f64),
    /// Rotating frequency `ω` (rad/s) at rotor speed `at_speed` (rad/s).
    Rotating {
        /// Frequency, rad/s.
        frequency: f64,
        /// Rotor speed, rad/s.
        at_speed: f64,
    },
}

/// A checked user mode of a modal blade.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalSpec {
    /// The shape.
    pub shape: ModeShape,
    /// Its frequency.
    pub frequency: FrequencySpec,
    /// Southwell coefficient, when given.
    pub southwell: Option<f64>,
}

/// Structural (FEM) or modal description.
#[derive(Debug, Clone, PartialEq)]
pub enum Description {
    /// Modes computed from `m(r)`, `EI(r)` by the FEM (docs/model.md §1.2).
    Structural,
    /// Modes given by the user.
    Modal(Vec<ModalSpec>),
}

/// A checked blade: geometry, spanwise properties and its description. Built by
/// [`BladeConfig::check`]; everything is in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Blade {
    radius: f64,
    root_radius: f64,
    root: RootCondition,
    mass: LinearTable,
    stiffness: Option<LinearTable>,
    tip_mass: f64,
    modes: usize,
    damping: Vec<f64>,
    elements: usize,
    flap_inertia: Option<f64>,
    description: Description,
}

fn check_stations(name: &str, xi: &[f64]) -> Result<(), ConfigError> {
    if xi.is_empty() {
        return Err(field(name, "[]", "must list at least one span fraction"));
    }
    for (i, &x) in xi.iter().enumerate() {
        if !(0.0..=1.0).contains(&x) {
            return Err(field(
                &format!("{name}[{}]", i + 1),
                x,
                "must be a span fraction in [0, 1]",
            ));
        }
        if i > 0 && x <= xi[i - 1] {
            return Err(field(
                &format!("{name}[{}]", i + 1),
                x,
                format!(
                    "must be greater than the station before it ({}): stations must be increasing",
                    xi[i - 1]
                ),
            ));
        }
    }
    Ok(())
}

fn positive_table<K: QuantityKind>(
    name: &str,
    d: &Distribution<K>,
    allow_zero: bool,
) -> Result<LinearTable, ConfigError> {
    let check = |f: &str, q: &Quantity<K>| {
        let v = q.value();
        if !v.is_finite() || v < 0.0 || (!allow_zero && v <= 0.0) {
            Err(field(
                f,
                q.written(),
                if allow_zero {
                    "must be ≥ 0"
                } else {
                    "must be > 0"
                },
            ))
        } else {
            Ok(v)
        }
    };
    match d {
        Distribution::Uniform(q) => Ok(LinearTable::constant(check(name, q)?)),
        Distribution::Table {
            span_fraction,
            values,
        } => {
            let sf = format!("{name}.span_fraction");
            check_stations(&sf, span_fraction)?;
            if values.len() != span_fraction.len() {
                return Err(field(
                    &format!("{name}.values"),
                    format!("{} values", values.len()),
                    format!(
                        "must have one value per span fraction ({})",
                        span_fraction.len()
                    ),
                ));
            }
            let v = values
                .iter()
                .enumerate()
                .map(|(i, q)| check(&format!("{name}.values[{}]", i + 1), q))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(LinearTable::new(span_fraction.clone(), v))
        }
    }
}

impl BladeConfig {
    /// Check every field against the rotor geometry (`radius` `R` and `root_radius` `e`, m, already
    /// checked with `0 ≤ e < R`) and return the blade.
    pub fn check(&self, radius: f64, root_radius: f64) -> Result<Blade, ConfigError> {
        let root = self.root.ok_or_else(|| {
            field(
                "blade.root",
                "(missing)",
                "must be given: \"hinged\" or \"cantilever\"",
            )
        })?;
        let length = radius - root_radius;
        let mass = match (&self.mass_per_length, &self.mass) {
            (Some(_), Some(m)) => {
                return Err(field(
                    "blade.mass",
                    m.written(),
                    "cannot be given together with blade.mass_per_length",
                ))
            }
            (Some(d), None) => positive_table("blade.mass_per_length", d, false)?,
            (None, Some(m)) => {
                if !(m.value() > 0.0 && m.value().is_finite()) {
                    return Err(field("blade.mass", m.written(), "must be > 0"));
                }
                LinearTable::constant(m.value() / length)
            }
            (None, None) => {
                return Err(field(
                    "blade.mass_per_length",
                    "(missing)",
                    "must be given (or blade.mass for a uniform blade)",
                ))
            }
        };
        let tip_mass = match &self.tip_mass {
            Some(m) if !(m.value() >= 0.0 && m.value().is_finite()) => {
                return Err(field("blade.tip_mass", m.written(), "must be ≥ 0"))
            }
            Some(m) => m.value(),
            None => 0.0,
        };
        let elements = self.elements.unwrap_or(50);
        if !(2..=2000).contains(&elements) {
            return Err(field(
                "blade.elements",
                elements,
                "must be between 2 and 2000",
            ));
        }
        let flap_inertia = match &self.flap_inertia {
            Some(i) if !(i.value() > 0.0 && i.value().is_finite()) => {
                return Err(field("blade.flap_inertia", i.written(), "must be > 0"))
            }
            Some(i) => Some(i.value()),
            None => None,
        };
        let (description, stiffness, available) = match &self.shape {
            Some(shapes) => {
                if shapes.is_empty() {
                    return Err(field(
                        "blade.shape",
                        "[]",
                        "must list at least one mode (or be omitted for a structural blade)",
                    ));
                }
                let specs = shapes
                    .iter()
                    .enumerate()
                    .map(|(i, s)| s.check(i + 1, root_radius, radius))
                    .collect::<Result<Vec<_>, _>>()?;
                let n = specs.len();
                (Description::Modal(specs), None, n)
            }
            None => {
                let ei = self.flap_stiffness.as_ref().ok_or_else(|| {
                    field(
                        "blade.flap_stiffness",
                        "(missing)",
                        "must be given for a structural blade (or give [[blade.shape]] modes)",
                    )
                })?;
                (
                    Description::Structural,
                    Some(positive_table("blade.flap_stiffness", ei, false)?),
                    2 * elements - 1,
                )
            }
        };
        let modes = self.modes.unwrap_or(match description {
            Description::Structural => 4,
            Description::Modal(_) => available,
        });
        if modes == 0 || modes > available.min(20) {
            return Err(field(
                "blade.modes",
                modes,
                format!(
                    "must be between 1 and {} (the modes this blade description provides)",
                    available.min(20)
                ),
            ));
        }
        let damping = match &self.damping_ratio {
            None => vec![0.0; modes],
            Some(OneOrMany::One(z)) => (0..modes)
                .map(|j| {
                    if j == 0 && root == RootCondition::Hinged {
                        0.0
                    } else {
                        *z
                    }
                })
                .collect(),
            Some(OneOrMany::Many(v)) => {
                if v.len() != modes {
                    return Err(field(
                        "blade.damping_ratio",
                        format!("{v:?}"),
                        format!("must have one value per mode kept ({modes})"),
                    ));
                }
                v.clone()
            }
        };
        for (j, z) in damping.iter().enumerate() {
            if !(0.0..1.0).contains(z) {
                return Err(field(
                    &format!("blade.damping_ratio[{}]", j + 1),
                    z,
                    "must be in [0, 1)",
                ));
            }
        }
        Ok(Blade {
            radius,
            root_radius,
            root,
            mass,
            stiffness,
            tip_mass,
            modes,
            damping,
            elements,
            flap_inertia,
            description,
        })
    }
}

impl ShapeConfig {
    fn check(&self, mode: usize, root_radius: f64, radius: f64) -> Result<ModalSpec, ConfigError> {
        let name = format!("blade.shape[{mode}]");
        let shape = match (&self.coefficients, &self.span_fraction, self.rigid) {
            (Some(c), None, None | Some(false)) => {
                if c.is_empty() || c.iter().any(|v| !v.is_finite()) {
                    return Err(field(&format!("{name}.coefficients"), format!("{c:?}"), "must be a non-empty list of finite numbers"));
                }
                let p0 = self.first_power.unwrap_or(2);
                if !(0..=12).contains(&p0) {
                    return Err(field(&format!("{name}.first_power"), p0, "must be between 0 and 12"));
                }
                ModeShape::new(
                    super::shape::ShapeCurve::Polynomial {
                        powers: (0..c.len() as i32).map(|i| p0 + i).collect(),
                        coefficients: c.clone(),
                    },
                    root_radius,
                    radius,
                )
            }
            (None, Some(xi), None | Some(false)) => {
                let f = format!("{name}.span_fraction");
                check_stations(&f, xi)?;
                let eta = self.values.as_ref().ok_or_else(|| field(&format!("{name}.values"), "(missing)", "must give η at each span fraction"))?;
                if eta.len() != xi.len() || xi.len() < 2 {
                    return Err(field(
                        &format!("{name}.values"),
                        format!("{} values", eta.len()),
                        format!("must have one value per span fraction ({}), at least 2", xi.len()),
                    ));
                }
                ModeShape::from_table(xi, eta, root_radius, radius)
            }
            (None, None, Some(true)) => ModeShape::rigid_flap(root_radius, radius),
            _ => {
                return Err(field(
                    &name,
                    "(shape)",
                    "needs exactly one of `coefficients`, `span_fraction` + `values`, or `rigid = true`",
                ))
            }
        };
        let rate = |q: &Rate, f: &str| {
            if q.value().is_finite() && q.value() >= 0.0 {
                Ok(q.value())
            } else {
                Err(field(&format!("{name}.{f}"), q.written(), "must be ≥ 0"))
            }
        };
        let frequency = match (
            &self.nonrotating_frequency,
            &self.rotating_frequency,
            &self.at_speed,
        ) {
            (Some(w), None, None) => FrequencySpec::NonRotating(rate(w, "nonrotating_frequency")?),
            (None, Some(w), Some(s)) => FrequencySpec::Rotating {
                frequency: rate(w, "rotating_frequency")?,
                at_speed: rate(s, "at_speed")?,
            },
            (None, None, None) if self.rigid == Some(true) => FrequencySpec::NonRotating(0.0),
            _ => {
                return Err(field(
                    &name,
                    "(frequency)",
                    "needs `nonrotating_frequency`, or `rotating_frequency` with `at_speed`",
                ))
            }
        };
        if let Some(k) = self.southwell {
            if !(k.is_finite() && k >= 0.0) {
                return Err(field(&format!("{name}.southwell"), k, "must be ≥ 0"));
            }
        }
        Ok(ModalSpec {
            shape,
            frequency,
            southwell: self.southwell,
        })
    }
}

impl Blade {
    /// Rotor radius `R`, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Blade root `e` (hinge offset or point of fixity), m.
    pub fn root_radius(&self) -> f64 {
        self.root_radius
    }
    /// Blade length `R − e`, m.
    pub fn length(&self) -> f64 {
        self.radius - self.root_radius
    }
    /// Root condition.
    pub fn root(&self) -> RootCondition {
        self.root
    }
    /// Mass per length at radius `r` (m), kg/m.
    pub fn mass_per_length(&self, r: f64) -> f64 {
        self.mass.at((r - self.root_radius) / self.length())
    }
    /// Flap stiffness `EI` at radius `r` (m), N·m²; `None` for a modal blade.
    pub fn flap_stiffness(&self, r: f64) -> Option<f64> {
        self.stiffness
            .as_ref()
            .map(|t| t.at((r - self.root_radius) / self.length()))
    }
    /// The stiffness table over span fraction (structural blades).
    pub fn stiffness_table(&self) -> Option<&LinearTable> {
        self.stiffness.as_ref()
    }
    /// The mass table over span fraction.
    pub fn mass_table(&self) -> &LinearTable {
        &self.mass
    }
    /// Tip mass, kg.
    pub fn tip_mass(&self) -> f64 {
        self.tip_mass
    }
    /// Number of modes kept.
    pub fn mode_count(&self) -> usize {
        self.modes
    }
    /// Damping ratio of mode `j` (from 0).
    pub fn damping_ratio(&self, j: usize) -> f64 {
        self.damping.get(j).copied().unwrap_or(0.0)
    }
    /// Number of finite elements (structural blades).
    pub fn elements(&self) -> usize {
        self.elements
    }
    /// `blade.flap_inertia` when given, kg·m².
    pub fn flap_inertia_override(&self) -> Option<f64> {
        self.flap_inertia
    }
    /// Structural or modal.
    pub fn description(&self) -> &Description {
        &self.description
    }
    /// The same blade keeping `modes` modes (validated by the caller against what it provides).
    pub fn with_mode_count(&self, modes: usize) -> Blade {
        let mut b = self.clone();
        let z = b.damping.last().copied().unwrap_or(0.0);
        b.damping.resize(modes, z);
        b.modes = modes;
        b
    }
}
