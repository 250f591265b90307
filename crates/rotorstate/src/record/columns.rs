//! Column names of the project's files, generated and parsed in one place (docs/model.md §11).
//!
//! Blades, modes and sensors are numbered from 1; the unit is part of the name where the
//! quantity has one: `time_s`, `azimuth_rad`, `b{k}_pitch_rad`, `b{k}_q{j}` (modal coordinate,
//! dimensionless: `z = R Σ η_j q_j`), `b{k}_qd{j}` (1/s), `b{k}_qdd{j}` (1/s²),
//! `b{k}_acc{i}_mps2`, estimates `b{k}_q{j}_est` / `b{k}_qd{j}_est`, the estimator's validity
//! flag `b{k}_valid`, hub loads `hub_fz_n`, `hub_mx_nm`, `hub_my_nm`, raw telemetry words
//! `ch{i}_v`.

/// How far a modal column is differentiated in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Derivative {
    /// `q`, dimensionless.
    Position,
    /// `q̇`, 1/s.
    Velocity,
    /// `q̈`, 1/s².
    Acceleration,
}

impl Derivative {
    fn tag(self) -> &'static str {
        match self {
            Derivative::Position => "q",
            Derivative::Velocity => "qd",
            Derivative::Acceleration => "qdd",
        }
    }
}

/// What a column holds, with its blade, mode or sensor numbers (from 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Column {
    /// `time_s`: time, s.
    Time,
    /// `azimuth_rad`: azimuth of the reference blade ψ, rad, in [0, 2π).
    Azimuth,
    /// `b{k}_pitch_rad`: blade pitch at the rotation axis, rad.
    Pitch {
        /// Blade k.
        blade: usize,
    },
    /// `b{k}_q{j}`, `b{k}_qd{j}`, `b{k}_qdd{j}`: the true (simulated) modal coordinate.
    Modal {
        /// Blade k.
        blade: usize,
        /// Mode j.
        mode: usize,
        /// q, q̇ or q̈.
        derivative: Derivative,
    },
    /// `b{k}_q{j}_est`, `b{k}_qd{j}_est`: an estimator's modal position or velocity.
    Estimate {
        /// Blade k.
        blade: usize,
        /// Mode j.
        mode: usize,
        /// q or q̇.
        derivative: Derivative,
    },
    /// `b{k}_valid`: 1 where the blade's estimate is valid, 0 where the estimator was
    /// settling or reset by a bad sample.
    Valid {
        /// Blade k.
        blade: usize,
    },
    /// `b{k}_acc{i}_mps2`: flapwise acceleration at sensor station i, m/s².
    Acceleration {
        /// Blade k.
        blade: usize,
        /// Sensor i.
        sensor: usize,
    },
    /// `hub_fz_n`: rotor thrust on the hub, N.
    HubThrust,
    /// `hub_mx_nm`: hub rolling moment, N·m.
    HubRoll,
    /// `hub_my_nm`: hub pitching moment, N·m.
    HubPitch,
    /// `ch{i}_v`: data word i of a telemetry frame, V.
    Word {
        /// Word i.
        index: usize,
    },
}

impl Column {
    /// The unit of the column's values (SI; `1` for dimensionless).
    pub fn unit(&self) -> &'static str {
        match self {
            Column::Time => "s",
            Column::Azimuth | Column::Pitch { .. } => "rad",
            Column::Modal { derivative, .. } | Column::Estimate { derivative, .. } => {
                match derivative {
                    Derivative::Position => "1",
                    Derivative::Velocity => "1/s",
                    Derivative::Acceleration => "1/s^2",
                }
            }
            Column::Valid { .. } => "1",
            Column::Acceleration { .. } => "m/s^2",
            Column::HubThrust => "N",
            Column::HubRoll | Column::HubPitch => "N*m",
            Column::Word { .. } => "V",
        }
    }

    /// The column's name in files.
    pub fn name(&self) -> String {
        match *self {
            Column::Time => "time_s".into(),
            Column::Azimuth => "azimuth_rad".into(),
            Column::Pitch { blade } => format!("b{blade}_pitch_rad"),
            Column::Modal {
                blade,
                mode,
                derivative,
            } => format!("b{blade}_{}{mode}", derivative.tag()),
            Column::Estimate {
                blade,
                mode,
                derivative,
            } => format!("b{blade}_{}{mode}_est", derivative.tag()),
            Column::Valid { blade } => format!("b{blade}_valid"),
            Column::Acceleration { blade, sensor } => format!("b{blade}_acc{sensor}_mps2"),
            Column::HubThrust => "hub_fz_n".into(),
            Column::HubRoll => "hub_mx_nm".into(),
            Column::HubPitch => "hub_my_nm".into(),
            Column::Word { index } => format!("ch{index}_v"),
        }
    }

    /// Read a name back; `None` for a name that is not one of the project's.
    pub fn parse(name: &str) -> Option<Column> {
        match name {
            "time_s" => return Some(Column::Time),
            "azimuth_rad" => return Some(Column::Azimuth),
            "hub_fz_n" => return Some(Column::HubThrust),
            "hub_mx_nm" => return Some(Column::HubRoll),
            "hub_my_nm" => return Some(Column::HubPitch),
            _ => {}
        }
        if let Some(rest) = name.strip_prefix("ch") {
            let index = number(rest.strip_suffix("_v")?)?;
            return Some(Column::Word { index });
        }
        let rest = name.strip_prefix('b')?;
        let (blade, rest) = rest.split_once('_')?;
        let blade = number(blade)?;
        match rest {
            "pitch_rad" => return Some(Column::Pitch { blade }),
            "valid" => return Some(Column::Valid { blade }),
            _ => {}
        }
        if let Some(sensor) = rest
            .strip_prefix("acc")
            .and_then(|r| r.strip_suffix("_mps2"))
        {
            let sensor = number(sensor)?;
            return Some(Column::Acceleration { blade, sensor });
        }
        let (modal, estimate) = match rest.strip_suffix("_est") {
            Some(m) => (m, true),
            None => (rest, false),
        };
        // Longest tag first: `qdd1` is not `qd` of mode `d1`.
        for derivative in [
            Derivative::Acceleration,
            Derivative::Velocity,
            Derivative::Position,
        ] {
            if let Some(mode) = modal.strip_prefix(derivative.tag()).and_then(number) {
                if estimate && derivative == Derivative::Acceleration {
                    return None;
                }
                return Some(if estimate {
                    Column::Estimate {
                        blade,
                        mode,
                        derivative,
                    }
                } else {
                    Column::Modal {
                        blade,
                        mode,
                        derivative,
                    }
                });
            }
        }
        None
    }
}

/// Unit suffixes of column names outside [`Column`]'s (`pitch_rad`, `one_per_rev_v`,
/// `speed_mps`), with their units ([`unit_suffix`] writes them lower case).
const UNIT_SUFFIXES: [(&str, &str); 12] = [
    ("_mps2", "m/s^2"),
    ("_mps", "m/s"),
    ("_rad", "rad"),
    ("_deg", "deg"),
    ("_hz", "Hz"),
    ("_Hz", "Hz"),
    ("_nm", "N*m"),
    ("_s", "s"),
    ("_m", "m"),
    ("_n", "N"),
    ("_V", "V"),
    ("_v", "V"),
];

/// The unit of the column `name` (SI; `1` for dimensionless; `""` when the name does not say):
/// [`Column::unit`] for the project's names; for other names the unit suffix
/// ([`UNIT_SUFFIXES`]); a modal coordinate `q{j}_…`, `qd{j}_…`, `qdd{j}_…` (the studies'
/// `q1_true`, `q1_estimated`) in the units of `q` (docs/model.md §0, §11).
pub fn unit_of(name: &str) -> &'static str {
    if let Some(c) = Column::parse(name) {
        return c.unit();
    }
    if let Some((_, unit)) = UNIT_SUFFIXES.iter().find(|(s, _)| name.ends_with(s)) {
        return unit;
    }
    let stem = name.split('_').next().unwrap_or(name);
    for derivative in [
        Derivative::Acceleration,
        Derivative::Velocity,
        Derivative::Position,
    ] {
        if stem
            .strip_prefix(derivative.tag())
            .and_then(number)
            .is_some()
        {
            let modal = Column::Modal {
                blade: 1,
                mode: 1,
                derivative,
            };
            return modal.unit();
        }
    }
    ""
}

impl std::fmt::Display for Column {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

/// A count from 1 written in plain decimal digits (no sign, no leading zero).
fn number(text: &str) -> Option<usize> {
    if text.is_empty() || text.starts_with('0') || !text.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    text.parse().ok().filter(|&n| n >= 1)
}

/// A unit as the last part of a column name (docs/model.md §11), the one spelling of every
/// column of the project: lower case, `/` written `p`, the power and product signs (`^`, `*`,
/// `·`) and spaces left out — `V` → `v` (`ch1_v`), `m/s^2` → `mps2` (`b1_acc1_mps2`), `N*m` →
/// `nm` (`hub_mx_nm`), `N` → `n`, `m/s` → `mps`, `rad` → `rad`.
pub fn unit_suffix(unit: &str) -> String {
    unit.chars()
        .filter(|c| !matches!(c, '^' | '*' | '·' | ' '))
        .map(|c| if c == '/' { 'p' } else { c })
        .flat_map(char::to_lowercase)
        .collect()
}

/// The column name of a mapped telemetry channel that is not one of the project's quantities
/// (docs/model.md §8.3, §11): `{name}_{unit}` with the unit spelled as every column's
/// ([`unit_suffix`]: `one_per_rev_v`, `speed_mps`, `balance_x_n`).
pub fn mapped_channel(name: &str, unit: &str) -> String {
    format!("{name}_{}", unit_suffix(unit))
}

/// The columns of a decoded PCM frame table (docs/model.md §8.1, §11): `time_s` (frame index
/// over the frame rate, s), `frame` (the frame index) and `ch{i}_v` for data words
/// `i = 1..=data_words` (V).
pub fn decoded_frame_columns(data_words: usize) -> Vec<String> {
    let mut names = vec![Column::Time.name(), "frame".to_string()];
    names.extend((1..=data_words).map(|index| Column::Word { index }.name()));
    names
}

/// The bridge voltage column `v{i}` (V, `i = 1..=6`) of a sting-balance calibration or run
/// file (docs/model.md §8.5).
pub fn balance_voltage(i: usize) -> String {
    format!("v{i}")
}

/// The azimuth of blade `blade` (from 1) of `blades` when the reference blade is at `psi`:
/// `ψ_k = ψ + 2π(k − 1)/b`, rad, not wrapped (docs/model.md §0).
pub fn blade_azimuth(psi: f64, blade: usize, blades: usize) -> f64 {
    psi + std::f64::consts::TAU * (blade as f64 - 1.0) / blades as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_come_from_the_projects_names_their_suffixes_and_the_modal_stem() {
        for (name, unit) in [
            ("time_s", "s"),
            ("b2_acc3_mps2", "m/s^2"),
            ("b1_q2", "1"),
            ("b1_qd1_est", "1/s"),
            ("hub_my_nm", "N*m"),
            ("pitch_rad", "rad"),
            ("one_per_rev_V", "V"),
            ("one_per_rev_v", "V"),
            ("carriage_mps", "m/s"),
            ("q1_true", "1"),
            ("qdd2_estimated", "1/s^2"),
            ("strain_gauge", ""),
            ("question", ""),
        ] {
            assert_eq!(unit_of(name), unit, "{name}");
        }
    }

    /// Units are spelled in names as the project's own columns spell them, typed out by hand:
    /// the suffixes of `ch1_v`, `b1_acc1_mps2`, `hub_fz_n`, `hub_mx_nm`, `azimuth_rad`.
    #[test]
    fn units_are_spelled_in_names_as_the_projects_columns_spell_them() {
        let project: [(Column, &str); 5] = [
            (Column::Word { index: 1 }, "v"),
            (
                Column::Acceleration {
                    blade: 1,
                    sensor: 1,
                },
                "mps2",
            ),
            (Column::HubThrust, "n"),
            (Column::HubRoll, "nm"),
            (Column::Azimuth, "rad"),
        ];
        for (column, suffix) in project {
            assert_eq!(unit_suffix(column.unit()), suffix, "{column}");
            assert!(column.name().ends_with(&format!("_{suffix}")), "{column}");
        }
        assert_eq!(mapped_channel("one_per_rev", "V"), "one_per_rev_v");
        assert_eq!(mapped_channel("speed", "m/s"), "speed_mps");
        assert_eq!(mapped_channel("torque", "N·m"), "torque_nm");
    }

    /// The decoded-frame and balance columns, typed out by hand (docs/model.md §8.1, §8.5).
    #[test]
    fn decoded_frame_and_balance_columns_are_spelled_as_documented() {
        assert_eq!(
            decoded_frame_columns(2),
            ["time_s", "frame", "ch1_v", "ch2_v"]
        );
        assert_eq!(balance_voltage(6), "v6");
    }

    /// The spellings documented in docs/model.md §11, typed out by hand.
    const DOCUMENTED: &[(&str, Column, &str)] = &[
        ("time_s", Column::Time, "s"),
        ("azimuth_rad", Column::Azimuth, "rad"),
        ("b3_pitch_rad", Column::Pitch { blade: 3 }, "rad"),
        (
            "b1_q2",
            Column::Modal {
                blade: 1,
                mode: 2,
                derivative: Derivative::Position,
            },
            "1",
        ),
        (
            "b12_qd10",
            Column::Modal {
                blade: 12,
                mode: 10,
                derivative: Derivative::Velocity,
            },
            "1/s",
        ),
        (
            "b2_qdd1",
            Column::Modal {
                blade: 2,
                mode: 1,
                derivative: Derivative::Acceleration,
            },
            "1/s^2",
        ),
        (
            "b5_q1_est",
            Column::Estimate {
                blade: 5,
                mode: 1,
                derivative: Derivative::Position,
            },
            "1",
        ),
        (
            "b5_qd4_est",
            Column::Estimate {
                blade: 5,
                mode: 4,
                derivative: Derivative::Velocity,
            },
            "1/s",
        ),
        ("b4_valid", Column::Valid { blade: 4 }, "1"),
        (
            "b1_acc3_mps2",
            Column::Acceleration {
                blade: 1,
                sensor: 3,
            },
            "m/s^2",
        ),
        ("hub_fz_n", Column::HubThrust, "N"),
        ("hub_mx_nm", Column::HubRoll, "N*m"),
        ("hub_my_nm", Column::HubPitch, "N*m"),
        ("ch44_v", Column::Word { index: 44 }, "V"),
    ];

    #[test]
    fn documented_names_are_generated_and_parsed_back() {
        for (text, column, unit) in DOCUMENTED {
            assert_eq!(column.name(), *text);
            assert_eq!(Column::parse(text), Some(*column), "{text}");
            assert_eq!(column.unit(), *unit, "{text}");
        }
    }

    #[test]
    fn names_that_are_not_ours_are_refused() {
        for text in [
            "",
            "time",
            "b0_q1",
            "b01_q1",
            "b1_q0",
            "b1_q",
            "b1_qdd1_est",
            "b1_acc1",
            "b1_acc_mps2",
            "bx_q1",
            "b1_q1_true",
            "accel_1_out_of_plane_V",
            "ch1_V",
            "b-1_q1",
            "b1_q+1",
        ] {
            assert_eq!(Column::parse(text), None, "{text}");
        }
    }

    #[test]
    fn blade_azimuths_are_evenly_spaced() {
        // Five blades: 72° apart, the reference blade at ψ.
        let psi = 0.3;
        for k in 1..=5 {
            let expected = psi + (k as f64 - 1.0) * 72f64.to_radians();
            assert!((blade_azimuth(psi, k, 5) - expected).abs() < 1e-15);
        }
    }
}
