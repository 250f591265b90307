//! Channel maps (docs/model.md §8): what each tagged channel is, and how its volts become
//! engineering units. TOML, one `[[channel]]` table per channel, unknown keys refused:
//!
//! ```toml
//! [[channel]]
//! id = 10                    # 6-bit buffer-card identifier, 0..=63
//! name = "accel_1"           # unique
//! role = "blade-acceleration" # optional, see ChannelRole
//! unit = "m/s^2"             # the unit of the engineering value
//! gain = 98.1                # engineering units per volt …
//! offset = 0.0               # … value = gain·V + offset
//! # or: polynomial = [c0, c1, c2]  # value = c0 + c1·V + c2·V²
//! blade = 1                  # optional: the blade (from 1) this channel is on …
//! sensor = 1                 # … and, for an accelerometer, its sensor station (from 1)
//! ```
//!
//! A channel that names its blade (and, for an accelerometer, its sensor) is written under the
//! project's column name — `b{k}_acc{i}_mps2` (unit `m/s^2`) or `b{k}_pitch_rad` (unit `rad`) —
//! so a recording reaches `rotorstate estimate` and `identify` with no renaming
//! ([`Channel::column_name`]); any other channel is written as `{name}_{unit}`, the unit in
//! lower case with `/` written `p` (`one_per_rev_v`, `speed_mps`).
//!
//! The PRDL map of the thesis is embedded ([`ChannelMap::prdl`]).

use serde::Deserialize;

use super::error::DaqError;
use super::tagged::{code_to_volts, ChannelMask, Demux, MAX_CHANNEL};
use crate::config::ConfigError;
use crate::record::Column;

fn field(name: String, value: impl std::fmt::Display, expected: impl Into<String>) -> ConfigError {
    crate::config::field(&name, value, expected)
}

/// What a channel carries, for the code that needs a particular signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChannelRole {
    /// The 1/rev pulse (PRDL channel 2).
    OnePerRev,
    /// The ramp synchronised to 1/rev that reveals lost telemetry (channel 3).
    Ramp,
    /// A blade pitch potentiometer (channels 7–9).
    BladePitch,
    /// A blade accelerometer (channels 10–15).
    BladeAcceleration,
    /// The carriage tachometer (channel 16).
    CarriageTachometer,
    /// The carriage position pulses every 10 ft (channel 17).
    CarriagePosition,
    /// A sting-balance bridge.
    Balance,
    /// Anything else.
    Other,
}

impl ChannelRole {
    /// The role as written in a channel map (`blade-acceleration`).
    pub fn name(self) -> &'static str {
        match self {
            ChannelRole::OnePerRev => "one-per-rev",
            ChannelRole::Ramp => "ramp",
            ChannelRole::BladePitch => "blade-pitch",
            ChannelRole::BladeAcceleration => "blade-acceleration",
            ChannelRole::CarriageTachometer => "carriage-tachometer",
            ChannelRole::CarriagePosition => "carriage-position",
            ChannelRole::Balance => "balance",
            ChannelRole::Other => "other",
        }
    }
}

/// One channel as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelConfig {
    /// Buffer-card identifier, 0..=63.
    pub id: i64,
    /// Name, unique in the map (used for column names).
    pub name: String,
    /// Role, if the channel is one the data path uses.
    #[serde(default)]
    pub role: Option<ChannelRole>,
    /// Unit of the engineering value (default `V`).
    #[serde(default)]
    pub unit: Option<String>,
    /// Engineering units per volt (default 1).
    #[serde(default)]
    pub gain: Option<f64>,
    /// Engineering value at 0 V (default 0).
    #[serde(default)]
    pub offset: Option<f64>,
    /// Calibration polynomial in volts, constant first (instead of gain and offset).
    #[serde(default)]
    pub polynomial: Option<Vec<f64>>,
    /// The blade (from 1) a `blade-acceleration` or `blade-pitch` channel is on.
    #[serde(default)]
    pub blade: Option<i64>,
    /// The sensor station (from 1, in the configuration's `[sensors] stations` order) of a
    /// `blade-acceleration` channel.
    #[serde(default)]
    pub sensor: Option<i64>,
}

/// A channel map as written. The map may be one file with the rotor's configuration (a *rig
/// file*, read by `daq channels --map rig.toml` and by `estimate --config rig.toml`): the
/// configuration's sections ([`RIG_SECTIONS`]) are then passed over here — the configuration
/// reader checks them — and any other key is refused.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelMapConfig {
    /// The channels.
    #[serde(default)]
    pub channel: Vec<ChannelConfig>,
    #[serde(default)]
    rotor: Option<toml::Value>,
    #[serde(default)]
    air: Option<toml::Value>,
    #[serde(default)]
    blade: Option<toml::Value>,
    #[serde(default)]
    sensors: Option<toml::Value>,
    #[serde(default)]
    flight: Option<toml::Value>,
    #[serde(default)]
    simulation: Option<toml::Value>,
    #[serde(default)]
    initial: Option<toml::Value>,
    #[serde(default)]
    pitch: Option<toml::Value>,
    #[serde(default)]
    measurement: Option<toml::Value>,
}

/// The configuration sections a channel map passes over when it shares a file with the rotor's
/// configuration (docs/model.md §8.3, §10).
pub const RIG_SECTIONS: [&str; 9] = [
    "rotor",
    "air",
    "blade",
    "sensors",
    "flight",
    "simulation",
    "initial",
    "pitch",
    "measurement",
];

/// A checked channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Identifier.
    pub id: u8,
    /// Name.
    pub name: String,
    /// Role.
    pub role: Option<ChannelRole>,
    /// Unit of the engineering value.
    pub unit: String,
    /// Calibration polynomial in volts, constant first: `value = Σ c_k V^k`.
    pub polynomial: Vec<f64>,
    /// The project's column this channel is (a blade's accelerometer or pitch), when the map
    /// says which blade and sensor it is.
    pub column: Option<Column>,
}

impl Channel {
    /// The column name of the channel's engineering values: the project's name when the map
    /// places it on a blade ([`Channel::column`]), else `{name}_{unit}` with the unit spelled
    /// as in every column name ([`unit_suffix`](crate::record::columns::unit_suffix):
    /// `accel_1_v`, `speed_mps`; docs/model.md §11).
    pub fn column_name(&self) -> String {
        match self.column {
            Some(column) => column.name(),
            None => crate::record::columns::mapped_channel(&self.name, &self.unit),
        }
    }

    /// Engineering value of a voltage.
    pub fn from_volts(&self, volts: f64) -> f64 {
        self.polynomial
            .iter()
            .rev()
            .fold(0.0, |acc, &c| acc * volts + c)
    }
    /// Engineering value of a 10-bit code.
    ///
    /// [`MISSING_CODE`](super::tagged::MISSING_CODE) (a word lost from its scan) gives NaN:
    /// the explicit marker of a missing sample in a row of `daq channels`.
    pub fn from_code(&self, code: u16) -> f64 {
        if code == super::tagged::MISSING_CODE {
            return f64::NAN;
        }
        self.from_volts(code_to_volts(code))
    }
}

/// A channel as recorded in an output's metadata (`rotorstate.daq.channel_map`) and in the
/// `mapped` list of `daq channels --json` (docs/model.md §8.3): `id` (the source channel:
/// buffer-card tag, or PCM data word `id − 1`, the `ch{id}_v` column of an unmapped
/// `daq decode`), `name`, `column` (the output column, [`Channel::column_name`]), `role`
/// (kebab-case or `null`), `unit`, `gain` (units per volt) and `offset` (units at 0 V) of a
/// linear calibration (`null` for another polynomial), `polynomial` (constant first, in
/// volts), `blade` and `sensor` (from 1, `null` unless the map places the channel).
impl serde::Serialize for Channel {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let (blade, sensor) = match self.column {
            Some(Column::Acceleration { blade, sensor }) => (Some(blade), Some(sensor)),
            Some(Column::Pitch { blade }) => (Some(blade), None),
            _ => (None, None),
        };
        let (offset, gain) = match self.polynomial.as_slice() {
            [offset, gain] => (Some(*offset), Some(*gain)),
            _ => (None, None),
        };
        let mut s = serializer.serialize_struct("Channel", 10)?;
        s.serialize_field("id", &self.id)?;
        s.serialize_field("name", &self.name)?;
        s.serialize_field("column", &self.column_name())?;
        s.serialize_field("role", &self.role)?;
        s.serialize_field("unit", &self.unit)?;
        s.serialize_field("gain", &gain)?;
        s.serialize_field("offset", &offset)?;
        s.serialize_field("polynomial", &self.polynomial)?;
        s.serialize_field("blade", &blade)?;
        s.serialize_field("sensor", &sensor)?;
        s.end()
    }
}

/// A checked channel map.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelMap {
    channels: Vec<Channel>,
}

/// The PRDL channel map's TOML text.
pub const PRDL_CHANNEL_MAP: &str = include_str!("../../presets/daq/prdl-channels.toml");

impl ChannelMapConfig {
    /// Parse TOML.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| {
            let text = e.to_string();
            ConfigError::Parse(text.trim_end().to_string())
        })
    }

    /// Check every channel: identifiers 0..=63 and unique, names non-empty and unique, gain
    /// finite and non-zero, offset finite, polynomial non-empty and finite and not given
    /// together with gain or offset.
    pub fn check(&self) -> Result<ChannelMap, ConfigError> {
        if self.channel.is_empty() {
            return Err(ConfigError::Parse(
                "the channel map has no [[channel]] table".into(),
            ));
        }
        let mut channels: Vec<Channel> = Vec::with_capacity(self.channel.len());
        for (i, c) in self.channel.iter().enumerate() {
            let f = |k: &str| format!("channel[{}].{k}", i + 1);
            if !(0..=i64::from(MAX_CHANNEL)).contains(&c.id) {
                return Err(field(
                    f("id"),
                    c.id,
                    "is not a channel: identifiers are 6 bits, 0 to 63",
                ));
            }
            let id = c.id as u8;
            if let Some(j) = channels.iter().position(|o| o.id == id) {
                return Err(field(
                    f("id"),
                    c.id,
                    format!(
                        "is already used by channel[{}] (\"{}\")",
                        j + 1,
                        channels[j].name
                    ),
                ));
            }
            let name = c.name.trim();
            if name.is_empty() {
                return Err(field(f("name"), "\"\"", "must not be empty"));
            }
            if let Some(j) = channels.iter().position(|o| o.name == name) {
                return Err(field(
                    f("name"),
                    format!("\"{name}\""),
                    format!(
                        "is already the name of channel[{}] (id {})",
                        j + 1,
                        channels[j].id
                    ),
                ));
            }
            let polynomial = match (&c.polynomial, c.gain, c.offset) {
                (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                    return Err(field(
                        f("polynomial"),
                        format!("{:?}", c.polynomial.as_ref().expect("some")),
                        "cannot be given with gain or offset: give one or the other",
                    ))
                }
                (Some(p), None, None) => {
                    if p.is_empty() || p.iter().any(|v| !v.is_finite()) {
                        return Err(field(
                            f("polynomial"),
                            format!("{p:?}"),
                            "must hold one or more finite coefficients, constant first",
                        ));
                    }
                    p.clone()
                }
                (None, gain, offset) => {
                    let g = gain.unwrap_or(1.0);
                    let o = offset.unwrap_or(0.0);
                    if !(g.is_finite() && g != 0.0) {
                        return Err(field(f("gain"), g, "must be finite and non-zero"));
                    }
                    if !o.is_finite() {
                        return Err(field(f("offset"), o, "must be finite"));
                    }
                    vec![o, g]
                }
            };
            let unit = c.unit.clone().unwrap_or_else(|| "V".into());
            let column = placement(c, &unit, &f)?;
            if let Some(j) = channels
                .iter()
                .position(|o| column.is_some() && o.column == column)
            {
                return Err(field(
                    f("blade"),
                    c.blade.unwrap_or(0),
                    format!(
                        "with sensor {} is already channel[{}] (id {})",
                        c.sensor.unwrap_or(0),
                        j + 1,
                        channels[j].id
                    ),
                ));
            }
            channels.push(Channel {
                id,
                name: name.to_string(),
                role: c.role,
                unit,
                polynomial,
                column,
            });
        }
        Ok(ChannelMap { channels })
    }
}

/// The column of a channel that names its blade: `blade` with `sensor` on a
/// `blade-acceleration` channel in m/s², `blade` alone on a `blade-pitch` channel in rad.
fn placement(
    c: &ChannelConfig,
    unit: &str,
    f: &dyn Fn(&str) -> String,
) -> Result<Option<Column>, ConfigError> {
    let Some(blade) = c.blade else {
        if let Some(sensor) = c.sensor {
            return Err(field(
                f("sensor"),
                sensor,
                "needs the blade the sensor is on (blade = k)",
            ));
        }
        return Ok(None);
    };
    if !(1..=i64::from(MAX_CHANNEL)).contains(&blade) {
        return Err(field(f("blade"), blade, "must be a blade number from 1"));
    }
    let blade = blade as usize;
    let (column, wanted) = match (c.role, c.sensor) {
        (Some(ChannelRole::BladeAcceleration), Some(sensor)) => {
            if !(1..=i64::from(MAX_CHANNEL)).contains(&sensor) {
                return Err(field(f("sensor"), sensor, "must be a sensor number from 1"));
            }
            let sensor = sensor as usize;
            (Column::Acceleration { blade, sensor }, "m/s^2")
        }
        (Some(ChannelRole::BladeAcceleration), None) => {
            return Err(field(
                f("sensor"),
                "(none)",
                "is needed on a blade-acceleration channel that names its blade: the sensor station from 1",
            ))
        }
        (Some(ChannelRole::BladePitch), None) => (Column::Pitch { blade }, "rad"),
        (Some(ChannelRole::BladePitch), Some(sensor)) => {
            return Err(field(f("sensor"), sensor, "is for accelerometers: a blade-pitch channel names only its blade"))
        }
        (role, _) => {
            let role = role.map_or("none", ChannelRole::name);
            return Err(field(
                f("blade"),
                blade,
                format!("is for blade-acceleration and blade-pitch channels, not role {role}"),
            ));
        }
    };
    if unit != wanted {
        return Err(field(
            f("unit"),
            format!("\"{unit}\""),
            format!("must be \"{wanted}\" on a channel written as {}: calibrate the volts to {wanted} with gain and offset", column.name()),
        ));
    }
    Ok(Some(column))
}

impl ChannelMap {
    /// Parse and check TOML.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        ChannelMapConfig::from_toml(text)?.check()
    }

    /// The PRDL map of the thesis (docs/model.md §8): 2 = 1/rev, 3 = ramp, 7–9 = blade pitch,
    /// 10–15 = blade accelerometers (1 at the root … 6 at the tip; 2 and 5 lead-lag),
    /// 16 = carriage tachometer, 17 = carriage position pulses. All in volts.
    pub fn prdl() -> Self {
        Self::from_toml(PRDL_CHANNEL_MAP).expect("the PRDL channel map is valid")
    }

    /// The channels, in the order written.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// The channel of identifier `id`.
    pub fn get(&self, id: u8) -> Option<&Channel> {
        self.channels.iter().find(|c| c.id == id)
    }

    /// The first channel with this role.
    pub fn with_role(&self, role: ChannelRole) -> Option<&Channel> {
        self.channels.iter().find(|c| c.role == Some(role))
    }

    /// The mask of the channels in the map.
    pub fn mask(&self) -> ChannelMask {
        ChannelMask::from_channels(self.channels.iter().map(|c| u32::from(c.id)))
            .expect("checked identifiers")
    }

    /// Refuse a map that names a channel the record does not have enabled.
    pub fn check_enabled(&self, enabled: &ChannelMask) -> Result<(), DaqError> {
        for (i, c) in self.channels.iter().enumerate() {
            if !enabled.contains(c.id) {
                return Err(DaqError::Config(field(
                    format!("channel[{}].id", i + 1),
                    c.id,
                    format!(
                        "(\"{}\") is not enabled in the record: the enabled channels are {enabled}",
                        c.name
                    ),
                )));
            }
        }
        Ok(())
    }

    /// Engineering values of every mapped channel of a demultiplexed record: `(channel, values)`
    /// in map order. Refuses a map naming a channel that is not enabled in the record.
    pub fn convert<'a>(&'a self, record: &Demux) -> Result<Vec<(&'a Channel, Vec<f64>)>, DaqError> {
        let enabled = ChannelMask::from_channels(record.channels.iter().map(|&c| u32::from(c)))?;
        self.check_enabled(&enabled)?;
        self.channels
            .iter()
            .map(|c| {
                let codes = record.channel(c.id)?;
                Ok((c, codes.iter().map(|&k| c.from_code(k)).collect()))
            })
            .collect()
    }
}

#[cfg(test)]
mod placement_tests {
    use super::*;

    fn map(extra: &str) -> Result<ChannelMap, ConfigError> {
        ChannelMap::from_toml(&format!("[[channel]]\nid = 10\nname = \"accel\"\n{extra}"))
    }

    #[test]
    fn a_rig_file_holds_the_configuration_beside_the_map_and_other_keys_are_refused() {
        let rig = "[rotor]\nblades = 4\n[sensors]\nstations = [0.5]\n[[pitch]]\nkind = \"step\"\n\
                   [[channel]]\nid = 10\nname = \"acc\"\nrole = \"blade-acceleration\"\n\
                   unit = \"m/s^2\"\nblade = 1\nsensor = 1\n";
        let m = ChannelMap::from_toml(rig).unwrap();
        assert_eq!(m.channels()[0].column_name(), "b1_acc1_mps2");
        let e = ChannelMap::from_toml("[rotr]\nblades = 4\n[[channel]]\nid = 1\nname = \"a\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("rotr"), "{e}");
    }

    #[test]
    fn a_channel_on_a_blade_is_written_under_the_estimators_column_name() {
        let m = map(
            "role = \"blade-acceleration\"\nunit = \"m/s^2\"\ngain = 98.1\nblade = 2\nsensor = 3\n",
        )
        .unwrap();
        assert_eq!(m.channels()[0].column_name(), "b2_acc3_mps2");
        let m = map("role = \"blade-pitch\"\nunit = \"rad\"\ngain = 0.01\nblade = 1\n").unwrap();
        assert_eq!(m.channels()[0].column_name(), "b1_pitch_rad");
        let m = map("unit = \"m/s\"\n").unwrap();
        assert_eq!(m.channels()[0].column_name(), "accel_mps");
    }

    #[test]
    fn a_placement_that_cannot_be_honoured_is_refused_naming_the_key() {
        let cases = [
            (
                "role = \"blade-acceleration\"\nblade = 1\nsensor = 1\n",
                "channel[1].unit",
            ),
            (
                "role = \"blade-acceleration\"\nunit = \"m/s^2\"\nblade = 1\n",
                "channel[1].sensor",
            ),
            (
                "role = \"blade-acceleration\"\nunit = \"m/s^2\"\nsensor = 1\n",
                "channel[1].sensor",
            ),
            ("role = \"ramp\"\nblade = 1\n", "channel[1].blade"),
            (
                "role = \"blade-pitch\"\nunit = \"rad\"\nblade = 0\n",
                "channel[1].blade",
            ),
            (
                "role = \"blade-pitch\"\nunit = \"rad\"\nblade = 1\nsensor = 2\n",
                "channel[1].sensor",
            ),
        ];
        for (text, key) in cases {
            let e = map(text).unwrap_err().to_string();
            assert!(e.contains(key), "{text}: {e}");
        }
        let twice = "[[channel]]\nid = 10\nname = \"a\"\nrole = \"blade-pitch\"\nunit = \"rad\"\nblade = 1\n\
                     [[channel]]\nid = 11\nname = \"b\"\nrole = \"blade-pitch\"\nunit = \"rad\"\nblade = 1\n";
        let e = ChannelMap::from_toml(twice).unwrap_err().to_string();
        assert!(
            e.contains("channel[2].blade") && e.contains("channel[1]"),
            "{e}"
        );
    }
}
