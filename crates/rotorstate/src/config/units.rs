//! Physical quantities in configuration files: a number in SI, or a string with a unit.
//!
//! The string form is parsed by the [`uom`] crate (`"2 ft"`, `"5.7 in"`, `"48 g"`, `"480 rpm"`).
//! A few spellings engineers type that `uom` does not know are mapped to its abbreviations first
//! (`deg` → `°`, `^2` → `²`); rotational speeds and modal frequencies also accept a frequency
//! (`"4.05 Hz"` means 4.05 rev/s, stored as 2π·4.05 rad/s). Everything is stored in SI.

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, Deserializer, Visitor};
use serde::Deserialize;
use uom::si::f64 as q;

use super::ConfigError;

/// A kind of physical quantity: how to read a unit string into an SI value.
pub trait QuantityKind {
    /// Name used in error messages ("length").
    const NAME: &'static str;
    /// The SI unit the value is stored in ("m").
    const SI_UNIT: &'static str;
    /// Examples of accepted strings, for error messages.
    const EXAMPLES: &'static str;
    /// The largest magnitude accepted, in the SI unit: far beyond any rotor yet physically
    /// sensible, so that a slip of the exponent (`1e300`, `"5 parsecs"`) is refused where it is
    /// read instead of overflowing a computation later. [`f64::MAX`] for no limit.
    const LIMIT: f64;
    /// Parse `"<number> <unit>"` into the SI value, or `None` when the unit does not fit.
    fn parse(text: &str) -> Option<f64>;
}

/// Map common spellings that `uom` does not know to its abbreviations.
fn normalise(text: &str) -> String {
    let mut s = text.trim().to_string();
    for (from, to) in [("^2", "²"), ("^3", "³"), ("**2", "²"), ("**3", "³")] {
        s = s.replace(from, to);
    }
    // Split the number from the unit so that "8deg" and "8 deg" both work.
    let split = s
        .char_indices()
        .find(|&(i, c)| {
            !(c.is_ascii_digit() || c == '.' || c == '-' || c == '+')
                && !((c == 'e' || c == 'E')
                    && i > 0
                    && s[i + 1..].starts_with(|d: char| d.is_ascii_digit() || d == '-' || d == '+'))
        })
        .map(|(i, _)| i)
        .unwrap_or(s.len());
    let (number, unit) = s.split_at(split);
    let unit = unit.trim();
    let unit = match unit {
        "deg" | "degree" | "degrees" => "°",
        "rev/min" | "r/min" | "RPM" => "rpm",
        "rev/s" | "r/s" | "rps" => "Hz",
        "kg/m3" => "kg/m³",
        "1/s" | "/s" => "Hz",
        other => other,
    };
    format!("{} {}", number.trim(), unit)
}

macro_rules! uom_kind {
    ($(#[$doc:meta])* $name:ident, $uom:ty, $label:expr, $si:expr, $examples:expr, $limit:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum $name {}
        impl QuantityKind for $name {
            const NAME: &'static str = $label;
            const SI_UNIT: &'static str = $si;
            const EXAMPLES: &'static str = $examples;
            const LIMIT: f64 = $limit;
            fn parse(text: &str) -> Option<f64> {
                normalise(text).parse::<$uom>().ok().map(|v| v.value)
            }
        }
    };
}

uom_kind!(
    /// Length, stored in m.
    LengthKind, q::Length, "length", "m", "\"0.6 m\", \"2 ft\", \"5.7 in\"", 1e3);
uom_kind!(
    /// Mass, stored in kg.
    MassKind, q::Mass, "mass", "kg", "\"0.048 kg\", \"48 g\", \"0.1 lb\"", 1e6);
uom_kind!(
    /// Plane angle, stored in rad.
    AngleKind, q::Angle, "angle", "rad", "\"0.14 rad\", \"8 deg\"", 1e4);
uom_kind!(
    /// Mass per unit length, stored in kg/m.
    MassPerLengthKind, q::LinearMassDensity, "mass per length", "kg/m", "\"12 kg/m\", \"0.1 lb/ft\"", 1e6);
uom_kind!(
    /// Mass density, stored in kg/m³.
    DensityKind, q::MassDensity, "density", "kg/m³", "\"1.225 kg/m^3\"", 1e5);
uom_kind!(
    /// Time, stored in s.
    TimeKind, q::Time, "time", "s", "\"20 s\", \"500 ms\", \"2 min\"", 1e9);
uom_kind!(
    /// Moment of inertia, stored in kg·m².
    InertiaKind, q::MomentOfInertia, "moment of inertia", "kg·m²", "\"0.006 kg · m²\"", 1e12);

/// Rotational speed or circular frequency, stored in rad/s. Accepts angular velocities
/// (`"27 rad/s"`, `"480 rpm"`) and frequencies in cycles (`"4.05 Hz"` = 2π·4.05 rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RateKind {}
impl QuantityKind for RateKind {
    const NAME: &'static str = "rotational speed or frequency";
    const SI_UNIT: &'static str = "rad/s";
    const EXAMPLES: &'static str = "\"27 rad/s\", \"480 rpm\", \"4.05 Hz\"";
    const LIMIT: f64 = 1e7;
    fn parse(text: &str) -> Option<f64> {
        let text = normalise(text);
        if let Ok(w) = text.parse::<q::AngularVelocity>() {
            return Some(w.value);
        }
        text.parse::<q::Frequency>()
            .ok()
            .map(|f| 2.0 * std::f64::consts::PI * f.value)
    }
}

/// Flexural stiffness EI, stored in N·m². Accepts a force unit times an area unit
/// (`"1e5 N m^2"`, `"1e5 N·m²"`, `"300 lbf in^2"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FlexuralStiffnessKind {}
impl QuantityKind for FlexuralStiffnessKind {
    const NAME: &'static str = "flexural stiffness";
    const SI_UNIT: &'static str = "N·m²";
    const EXAMPLES: &'static str = "\"1e5 N m^2\", \"300 lbf in^2\"";
    const LIMIT: f64 = 1e14;
    fn parse(text: &str) -> Option<f64> {
        let text = normalise(text);
        let (number, unit) = text.split_once(' ')?;
        let number: f64 = number.parse().ok()?;
        let unit = unit.replace(['·', '*'], " ");
        let mut parts = unit.split_whitespace();
        let force = parts.next()?;
        let area = parts.next()?;
        if parts.next().is_some() {
            return None;
        }
        let force = format!("1 {force}").parse::<q::Force>().ok()?.value;
        let area = format!("1 {area}").parse::<q::Area>().ok()?.value;
        Some(number * force * area)
    }
}

/// Dimensionless number; a string is not accepted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dimensionless {}
impl QuantityKind for Dimensionless {
    const NAME: &'static str = "dimensionless number";
    const SI_UNIT: &'static str = "";
    const EXAMPLES: &'static str = "0.3";
    const LIMIT: f64 = f64::MAX;
    fn parse(text: &str) -> Option<f64> {
        text.trim().parse().ok()
    }
}

/// A quantity read from a configuration file: an SI number or a string with a unit. Keeps what
/// the user wrote so that error messages can quote it.
#[derive(Clone, PartialEq)]
pub struct Quantity<K> {
    si: f64,
    written: String,
    kind: PhantomData<K>,
}

impl<K: QuantityKind> Quantity<K> {
    /// A quantity given in SI units.
    pub fn si(value: f64) -> Self {
        Quantity {
            si: value,
            written: format_si::<K>(value),
            kind: PhantomData,
        }
    }
    /// Parse a string with a unit (or a bare number, taken as SI). A value beyond the kind's
    /// [`QuantityKind::LIMIT`] is refused.
    pub fn parse(text: &str) -> Result<Self, String> {
        let q = if let Ok(v) = text.trim().parse::<f64>() {
            Quantity {
                si: v,
                written: text.trim().to_string(),
                kind: PhantomData,
            }
        } else {
            match K::parse(text) {
                Some(v) => Quantity {
                    si: v,
                    written: format!("\"{}\"", text.trim()),
                    kind: PhantomData,
                },
                None => {
                    return Err(format!(
                        "\"{}\" is not {} {}: expected a number in {} or a string such as {}",
                        text.trim(),
                        article(K::NAME),
                        K::NAME,
                        if K::SI_UNIT.is_empty() {
                            "SI"
                        } else {
                            K::SI_UNIT
                        },
                        K::EXAMPLES
                    ))
                }
            }
        };
        q.within_limit()
    }
    /// The quantity, or an error naming it when it is finite but beyond the kind's
    /// [`QuantityKind::LIMIT`] (non-finite values are left to the field's own check).
    fn within_limit(self) -> Result<Self, String> {
        if !(self.si.is_finite() && self.si.abs() > K::LIMIT) {
            return Ok(self);
        }
        let si = format_si::<K>(self.si);
        let value = if self.written == si {
            si
        } else {
            format!("{} = {si}", self.written)
        };
        Err(format!(
            "{value} is out of range: {} {} must be finite and at most {} in magnitude (a physically sensible limit, far beyond any rotor)",
            article(K::NAME),
            K::NAME,
            format_si::<K>(K::LIMIT)
        ))
    }
    /// The value in SI units.
    pub fn value(&self) -> f64 {
        self.si
    }
    /// What the user wrote, for messages (`8.0 m`, `"2 ft"`).
    pub fn written(&self) -> &str {
        &self.written
    }
}

/// `a` or `an` before `name` in a message.
fn article(name: &str) -> &'static str {
    if name.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

fn format_si<K: QuantityKind>(value: f64) -> String {
    if K::SI_UNIT.is_empty() {
        format_number(value)
    } else {
        format!("{} {}", format_number(value), K::SI_UNIT)
    }
}

/// Whether `x` is written in plain positional notation rather than with an exponent: in the
/// everyday range `1e-4 ≤ |x| < 1e6`, or 0, ±inf, NaN (the rule of [`format_number`] and of
/// every table of numbers the tool prints).
pub fn writes_plainly(x: f64) -> bool {
    let a = x.abs();
    !x.is_finite() || a == 0.0 || (1e-4..1e6).contains(&a)
}

/// A number for a message, as short as Rust writes it: `{}` in the everyday range
/// `1e-4 ≤ |x| < 1e6` (and for 0, ±inf, NaN), `{:e}` outside it, so that a huge or tiny value
/// never prints as hundreds of digits (`1e300`, not `1000…0`).
pub fn format_number(x: f64) -> String {
    if writes_plainly(x) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A number as a TOML float literal (for a `--set key=value` override): Rust's round-trip
/// `{:?}` (`20.0`, `1e-7`), and `nan`, `inf`, `-inf` as TOML spells them.
pub fn toml_float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{v:?}")
    }
}

impl<K> fmt::Debug for Quantity<K> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.written)
    }
}

impl<'de, K: QuantityKind> Deserialize<'de> for Quantity<K> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct V<K>(PhantomData<K>);
        impl<K: QuantityKind> Visitor<'_> for V<K> {
            type Value = Quantity<K>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "a {} as a number in SI or a string with a unit", K::NAME)
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Quantity {
                    si: v,
                    written: format_si::<K>(v),
                    kind: PhantomData,
                }
                .within_limit()
                .map_err(E::custom)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                self.visit_f64(v as f64)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                Quantity::parse(v).map_err(E::custom)
            }
        }
        deserializer.deserialize_any(V(PhantomData))
    }
}

impl<K: QuantityKind> serde::Serialize for Quantity<K> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(self.si)
    }
}

/// Length in m.
pub type Length = Quantity<LengthKind>;
/// Mass in kg.
pub type Mass = Quantity<MassKind>;
/// Angle in rad.
pub type Angle = Quantity<AngleKind>;
/// Rotational speed or circular frequency in rad/s.
pub type Rate = Quantity<RateKind>;
/// Mass per length in kg/m.
pub type MassPerLength = Quantity<MassPerLengthKind>;
/// Flexural stiffness in N·m².
pub type FlexuralStiffness = Quantity<FlexuralStiffnessKind>;
/// Density in kg/m³.
pub type Density = Quantity<DensityKind>;
/// Time in s.
pub type Time = Quantity<TimeKind>;
/// Moment of inertia in kg·m².
pub type Inertia = Quantity<InertiaKind>;

/// A frequency where a configuration asks for one: a [`Rate`] (a bare number in rad/s,
/// `"2.5 Hz"`, `"150 rpm"`) or a multiple of the rotor speed, `"2/rev"` (also `"2 /rev"` and
/// `"2 per rev"`), resolved against the rotor speed where the configuration is checked
/// (docs/model.md §10). A bare number is legal SI, but easily meant as Hz or /rev:
/// [`Frequency::is_bare_number`] lets the caller say how it was read.
#[derive(Debug, Clone, PartialEq)]
pub enum Frequency {
    /// A rate, stored in rad/s.
    Absolute(Rate),
    /// `n` times the rotor speed, `n` per rev.
    PerRev {
        /// Multiple of the rotor speed.
        n: f64,
        /// What the user wrote (`"2/rev"`), for messages.
        written: String,
    },
}

/// Largest multiple of the rotor speed a `"n/rev"` frequency may be.
pub const MAX_PER_REV: f64 = 1000.0;

impl Frequency {
    /// Parse `"n/rev"`, else a [`Rate`] string or a bare number (rad/s).
    ///
    /// # Errors
    /// A message naming the text and the accepted forms.
    pub fn parse(text: &str) -> Result<Self, String> {
        let t = text.trim();
        let stem = ["per rev", "/rev", "/ rev"]
            .iter()
            .find_map(|suffix| t.strip_suffix(suffix));
        match stem {
            Some(n) => match n.trim().parse::<f64>() {
                Ok(n) if n.is_finite() && n > 0.0 && n <= MAX_PER_REV => Ok(Frequency::PerRev {
                    n,
                    written: format!("\"{t}\""),
                }),
                _ => Err(format!(
                    "\"{t}\" is not a frequency per rev: expected a number above 0 and at most {MAX_PER_REV} before /rev, e.g. \"2/rev\""
                )),
            },
            None => Rate::parse(t).map(Frequency::Absolute).map_err(|e| {
                format!("{e}, or a multiple of the rotor speed such as \"2/rev\"")
            }),
        }
    }

    /// The frequency in rad/s on a rotor turning at `rotor_speed` rad/s.
    pub fn rad_s(&self, rotor_speed: f64) -> f64 {
        match self {
            Frequency::Absolute(r) => r.value(),
            Frequency::PerRev { n, .. } => n * rotor_speed,
        }
    }

    /// What the user wrote, for messages.
    pub fn written(&self) -> &str {
        match self {
            Frequency::Absolute(r) => r.written(),
            Frequency::PerRev { written, .. } => written,
        }
    }

    /// Whether it was written as a bare number (read as rad/s), not a string with a unit.
    pub fn is_bare_number(&self) -> bool {
        matches!(self, Frequency::Absolute(r) if !r.written().starts_with('"'))
    }
}

impl<'de> Deserialize<'de> for Frequency {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Frequency;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(
                    f,
                    "a frequency: a number in rad/s, or a string such as \"2 Hz\" or \"2/rev\""
                )
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                let rate = Rate {
                    si: v,
                    written: format_si::<RateKind>(v),
                    kind: PhantomData,
                };
                rate.within_limit()
                    .map(Frequency::Absolute)
                    .map_err(E::custom)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                self.visit_f64(v as f64)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                Frequency::parse(v).map_err(E::custom)
            }
        }
        deserializer.deserialize_any(V)
    }
}

/// A rotor speed written as a [`Rate`] (`"8 Hz"`, `"480 rpm"`, `27` rad/s) for `field`, in
/// rad/s (docs/model.md §10); it must be finite and > 0.
///
/// # Errors
/// [`ConfigError::Parse`] naming `field` and the text when it is not a rate, or not > 0.
pub fn rotor_speed(text: &str, field: &str) -> Result<f64, ConfigError> {
    let q = Rate::parse(text).map_err(|e| ConfigError::Parse(format!("{field} {e}")))?;
    if !(q.value() > 0.0 && q.value().is_finite()) {
        let text = text.trim();
        return Err(ConfigError::Parse(format!(
            "{field} = {text} must be a rotor speed > 0"
        )));
    }
    Ok(q.value())
}

/// A positive duration written as a [`Time`] (`0.05s`, `50ms`, `"2 min"`, or a number of
/// seconds) for `field`, in s (docs/model.md §10).
///
/// # Errors
/// [`ConfigError::Parse`] naming `field` and the text: not a time (`--exp-window = "soon" is
/// not a duration (`0.05s`, `50ms`)`), beyond [`TimeKind::LIMIT`], or not > 0.
pub fn positive_duration(text: &str, field: &str) -> Result<f64, ConfigError> {
    let t = Time::parse(text).map_err(|e| {
        // A time beyond the limit is named by the limit; anything else is not a duration.
        let is_time = TimeKind::parse(text).is_some() || text.trim().parse::<f64>().is_ok();
        ConfigError::Parse(if is_time {
            format!("{field}: {e}")
        } else {
            format!("{field} = {text:?} is not a duration (`0.05s`, `50ms`)")
        })
    })?;
    if !(t.value().is_finite() && t.value() > 0.0) {
        let message = format!("{field} = {text} must be a positive duration");
        return Err(ConfigError::Parse(message));
    }
    Ok(t.value())
}

/// `value` of `field` (in `unit`) when it is > 0 and at most `max`, else a
/// [`ConfigError::Field`] naming the field, the value and the range
/// (`--rate = 0 Hz must be > 0 and at most 1e6 Hz`); NaN is refused.
pub fn positive_at_most(value: f64, field: &str, unit: &str, max: f64) -> Result<f64, ConfigError> {
    if !(value > 0.0 && value <= max) {
        return Err(super::field(
            field,
            format!("{} {unit}", format_number(value)),
            format!("must be > 0 and at most {} {unit}", format_number(max)),
        ));
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn a_rotor_speed_is_read_in_rad_per_s_and_must_be_positive() {
        assert_relative_eq!(rotor_speed("8 Hz", "--omega").unwrap(), 16.0 * PI);
        assert_relative_eq!(rotor_speed("480 rpm", "--omega").unwrap(), 16.0 * PI);
        assert_eq!(rotor_speed(" 27 ", "--omega"), Ok(27.0));
        for bad in ["0", "-3 Hz", "nan", "inf"] {
            let e = rotor_speed(bad, "--omega").unwrap_err().to_string();
            assert_eq!(
                e,
                format!("--omega = {} must be a rotor speed > 0", bad.trim())
            );
        }
        let e = rotor_speed("fast", "--omega").unwrap_err().to_string();
        assert!(
            e.starts_with("--omega \"fast\" is not a rotational speed"),
            "{e}"
        );
    }

    #[test]
    fn a_positive_duration_is_read_in_seconds() {
        assert_relative_eq!(positive_duration("0.05s", "--w").unwrap(), 0.05);
        assert_relative_eq!(positive_duration("50ms", "--w").unwrap(), 0.05);
        assert_relative_eq!(positive_duration(" 0.05 ", "--w").unwrap(), 0.05);
        assert_relative_eq!(positive_duration("2 min", "--w").unwrap(), 120.0);
        let e = |t| positive_duration(t, "--w").unwrap_err().to_string();
        assert_eq!(
            e("soon"),
            "--w = \"soon\" is not a duration (`0.05s`, `50ms`)"
        );
        for bad in ["0", "-1", "nan", "inf", "-2 s"] {
            assert_eq!(e(bad), format!("--w = {bad} must be a positive duration"));
        }
        assert!(
            e("1e300").starts_with("--w: 1e300") && e("1e300").contains("is out of range"),
            "{}",
            e("1e300")
        );
    }

    #[test]
    fn positive_at_most_refuses_outside_zero_to_max() {
        assert_eq!(positive_at_most(1e3, "--alpha", "per rev", 1e3), Ok(1e3));
        assert_eq!(positive_at_most(0.5, "--alpha", "per rev", 1e3), Ok(0.5));
        for bad in [0.0, -1.0, f64::NAN, 1e300] {
            let e = positive_at_most(bad, "--rate", "Hz", 1e6)
                .unwrap_err()
                .to_string();
            let v = format_number(bad);
            assert_eq!(e, format!("--rate = {v} Hz must be > 0 and at most 1e6 Hz"));
        }
    }

    /// TOML literals typed by hand; each parses back to the same value (NaN aside).
    #[test]
    fn toml_floats_are_toml_literals_that_read_back() {
        assert_eq!(toml_float(20.0), "20.0");
        assert_eq!(toml_float(f64::NAN), "nan");
        assert_eq!(toml_float(f64::NEG_INFINITY), "-inf");
        for v in [20.0, -1e-7, 3.25e300, f64::INFINITY] {
            let t: toml::Value = toml::from_str(&format!("x = {}", toml_float(v))).unwrap();
            assert_eq!(t["x"].as_float(), Some(v));
        }
    }

    #[test]
    fn parses_units_engineers_write() {
        assert_relative_eq!(
            Length::parse("2 ft").unwrap().value(),
            0.6096,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            Length::parse("5.7 in").unwrap().value(),
            0.14478,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            Rate::parse("480 rpm").unwrap().value(),
            480.0 * 2.0 * PI / 60.0,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            Rate::parse("4.05 Hz").unwrap().value(),
            2.0 * PI * 4.05,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            Rate::parse("27 rad/s").unwrap().value(),
            27.0,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            Angle::parse("8 deg").unwrap().value(),
            8f64.to_radians(),
            max_relative = 1e-12
        );
        assert_relative_eq!(
            Angle::parse("-8deg").unwrap().value(),
            -8f64.to_radians(),
            max_relative = 1e-12
        );
        assert_relative_eq!(
            Mass::parse("48 g").unwrap().value(),
            0.048,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            Density::parse("1.225 kg/m^3").unwrap().value(),
            1.225,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            FlexuralStiffness::parse("1e5 N m^2").unwrap().value(),
            1e5,
            max_relative = 1e-12
        );
        // 1 lbf·in² = 4.4482216152605 N × 0.00064516 m² (NIST SP 811); uom rounds lbf to 7 digits.
        assert_relative_eq!(
            FlexuralStiffness::parse("1 lbf in^2").unwrap().value(),
            4.448_221_615_260_5 * 0.000_645_16,
            max_relative = 1e-6
        );
        assert_relative_eq!(
            Time::parse("500 ms").unwrap().value(),
            0.5,
            max_relative = 1e-12
        );
    }

    #[test]
    fn a_unit_that_does_not_fit_is_refused_with_examples() {
        let err = Length::parse("3 Hz").unwrap_err();
        assert_eq!(
            err,
            "\"3 Hz\" is not a length: expected a number in m or a string such as \"0.6 m\", \"2 ft\", \"5.7 in\""
        );
    }
}
