//! OpenFAST ElastoDyn blade files: distributed properties and mode-shape coefficients read into
//! plain structs, checked as ElastoDyn checks them, and written back with each coefficient set
//! rescaled to sum to 1.
//!
//! Every layout OpenFAST has shipped is read (FAST 8 and OpenFAST 1 to 5):
//!
//! - a title block (the title is line 2), `value Label - description` lines (`NBlInpSt`,
//!   flap and edge damping, the two flap stiffness tuners, `AdjBlMs`, `AdjFlSt`, `AdjEdSt`),
//!   the `DISTRIBUTED BLADE PROPERTIES` table (a header of column names, a line of units, then
//!   `NBlInpSt` rows), and the `BLADE MODE SHAPES` lines: 5 coefficients each of `BldFl1Sh`,
//!   `BldFl2Sh` and `BldEdgSh`, of `ξ², …, ξ⁶` over the span fraction `ξ` (BlFract, docs/model.md §0);
//! - labels with or without parentheses (`BldFlDmp(1)` in NREL's files, `BldFlDmp1` in the
//!   IEA-15-240-RWT's): ElastoDyn reads these lines by position and ignores their labels, so a
//!   label is matched here with case, parentheses and underscores ignored;
//! - the property table with `PitchAxis` (`BlFract PitchAxis StrcTwst BMassDen FlpStff
//!   EdgStff`, up to OpenFAST 4) or without it (the five columns of OpenFAST 5, where PitchAxis
//!   was removed), in any column order, found by name as OpenFAST 5 finds them; further
//!   columns (FAST 7's `GJStff`, `EAStff`, …) are ignored.
//!
//! The checks are ElastoDyn's `ValidateBladeData`: BlFract from 0 to 1, increasing; StrcTwst in
//! (-180°, 180°]; BMassDen, FlpStff, EdgStff > 0; damping ≥ 0; tuners and adjustment factors > 0;
//! every number finite. An error names the line (and the table row), the column and the value.
//! OpenFAST requires each mode-shape set to sum to 1 (unit tip deflection);
//! [`write_elastodyn_blade`] rescales a set that does not, and reports the factor.

use std::io::Write;
use std::path::Path;

use thiserror::Error;

/// An ElastoDyn blade file that could not be read: the file itself, or its content.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ElastoDynFileError {
    /// The file could not be read (missing, a directory or a device, too large).
    #[error(transparent)]
    Read(#[from] crate::input::InputError),
    /// The content is not a valid ElastoDyn blade file.
    #[error("{path}")]
    Content {
        /// The file.
        path: String,
        /// What is wrong, and where.
        #[source]
        error: ElastoDynError,
    },
}

/// Read the ElastoDyn blade file `path` ([`read_elastodyn_blade`], size-bounded, special files
/// refused); an error names the file.
pub fn read_elastodyn_blade_file(path: &Path) -> Result<ElastoDynBlade, ElastoDynFileError> {
    let limit = crate::input::TEXT_LIMIT;
    let text = crate::input::read_input_text(path, limit, "an ElastoDyn blade file")?;
    read_elastodyn_blade(&text).map_err(|error| ElastoDynFileError::Content {
        path: path.display().to_string(),
        error,
    })
}

/// An ElastoDyn blade file that cannot be read.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ElastoDynError {
    /// A required input was not found.
    #[error("ElastoDyn blade file: {name} not found")]
    Missing {
        /// The input's name.
        name: String,
    },
    /// A value that is not a number, or not one ElastoDyn accepts.
    #[error("{place}: {name} = {value} {expected}")]
    Value {
        /// `line 5`, or `line 20, blade property row 4`.
        place: String,
        /// The input's label as written, or the column's name.
        name: String,
        /// The value as written.
        value: String,
        /// What was expected (`must be greater than 0`).
        expected: String,
    },
    /// The property table ends early or is malformed.
    #[error("line {line}: {reason}")]
    Table {
        /// Line.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A coefficient set that cannot be rescaled to sum to 1.
    #[error("{name}: the coefficients sum to {sum:e}; a mode shape with no tip deflection cannot be scaled to a unit tip")]
    ZeroSum {
        /// The set (`BldFl1Sh`).
        name: String,
        /// Their sum.
        sum: f64,
    },
}

/// One row of the distributed blade properties.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BladeStation {
    /// `BlFract`: span fraction ξ from the blade root (-).
    pub bl_fract: f64,
    /// `PitchAxis`: pitch axis position as a fraction of the chord from the leading edge (-);
    /// `None` in the OpenFAST 5 layout, which has no such column.
    pub pitch_axis: Option<f64>,
    /// `StrcTwst`: structural twist, deg (as in the file).
    pub structural_twist_deg: f64,
    /// `BMassDen`: mass per unit length, kg/m.
    pub mass_density: f64,
    /// `FlpStff`: flapwise stiffness EI, N·m².
    pub flap_stiffness: f64,
    /// `EdgStff`: edgewise stiffness EI, N·m².
    pub edge_stiffness: f64,
}

/// Coefficients of `ξ², ξ³, ξ⁴, ξ⁵, ξ⁶` of one mode shape.
pub type ShapeCoefficients = [f64; 5];

/// An ElastoDyn blade file's contents.
#[derive(Debug, Clone, PartialEq)]
pub struct ElastoDynBlade {
    /// The title line (second line of the file).
    pub title: String,
    /// `BldFlDmp(1)`, `BldFlDmp(2)`: flap mode damping, % of critical.
    pub flap_damping: [f64; 2],
    /// `BldEdDmp(1)`: edge mode damping, % of critical.
    pub edge_damping: f64,
    /// `FlStTunr(1)`, `FlStTunr(2)`: flapwise modal stiffness tuners (-).
    pub flap_tuners: [f64; 2],
    /// `AdjBlMs`: factor on the mass density (-).
    pub adjust_mass: f64,
    /// `AdjFlSt`: factor on the flap stiffness (-).
    pub adjust_flap_stiffness: f64,
    /// `AdjEdSt`: factor on the edge stiffness (-).
    pub adjust_edge_stiffness: f64,
    /// The distributed properties, root to tip.
    pub stations: Vec<BladeStation>,
    /// `BldFl1Sh(2..6)`: flap mode 1.
    pub flap1: ShapeCoefficients,
    /// `BldFl2Sh(2..6)`: flap mode 2.
    pub flap2: ShapeCoefficients,
    /// `BldEdgSh(2..6)`: edge mode 1.
    pub edge1: ShapeCoefficients,
}

/// A number as Fortran writes it (`1.5D+03` too); `None` unless finite.
fn parse_number(text: &str) -> Option<f64> {
    text.trim()
        .replace(['D', 'd'], "E")
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
}

/// A label compared as ElastoDyn users write it: case, parentheses and underscores ignored
/// (`BldFlDmp(1)` = `BldFlDmp1` = `bldfldmp_1`).
fn label_key(label: &str) -> String {
    label
        .chars()
        .filter(|c| !matches!(c, '(' | ')' | '_'))
        .flat_map(char::to_lowercase)
        .collect()
}

/// The `value Label - description` lines of a file.
struct Scalars<'a> {
    lines: &'a [&'a str],
}

/// A scalar found: its value, line (from 1) and label as written.
struct Scalar<'a> {
    value: f64,
    line: usize,
    label: &'a str,
}

impl<'a> Scalars<'a> {
    fn get(&self, name: &str) -> Result<Scalar<'a>, ElastoDynError> {
        let key = label_key(name);
        for (i, l) in self.lines.iter().enumerate() {
            let mut it = l.split_whitespace();
            if let (Some(v), Some(n)) = (it.next(), it.next()) {
                if label_key(n) == key {
                    let value = parse_number(v).ok_or_else(|| ElastoDynError::Value {
                        place: format!("line {}", i + 1),
                        name: n.to_string(),
                        value: v.to_string(),
                        expected: "is not a finite number".into(),
                    })?;
                    return Ok(Scalar {
                        value,
                        line: i + 1,
                        label: n,
                    });
                }
            }
        }
        Err(ElastoDynError::Missing { name: name.into() })
    }

    /// A scalar that must be `> 0` (`strict`) or `≥ 0`.
    fn checked(&self, name: &str, strict: bool) -> Result<f64, ElastoDynError> {
        let s = self.get(name)?;
        if (strict && s.value <= 0.0) || s.value < 0.0 {
            return Err(ElastoDynError::Value {
                place: format!("line {}", s.line),
                name: s.label.to_string(),
                value: s.value.to_string(),
                expected: if strict {
                    "must be greater than 0".into()
                } else {
                    "must not be negative".into()
                },
            });
        }
        Ok(s.value)
    }
}

/// The property table's columns, in the order of [`BladeStation`]'s fields.
const COLUMNS: [&str; 6] = [
    "BlFract",
    "PitchAxis",
    "StrcTwst",
    "BMassDen",
    "FlpStff",
    "EdgStff",
];

/// How near 0 and 1 the first and last BlFract must be (ElastoDyn's `EqualRealNos` in single
/// precision allows about this much).
const ENDS_TOLERANCE: f64 = 1e-6;

/// Read an ElastoDyn blade file (any layout OpenFAST has shipped; see the module documentation)
/// and check it as ElastoDyn does.
pub fn read_elastodyn_blade(text: &str) -> Result<ElastoDynBlade, ElastoDynError> {
    let lines: Vec<&str> = text.lines().collect();
    let sc = Scalars { lines: &lines };
    let title = lines
        .get(1)
        .map(|s| s.trim().to_string())
        .unwrap_or_default();
    let n = sc.get("NBlInpSt")?;
    if !(n.value >= 2.0 && n.value.fract() == 0.0) {
        return Err(ElastoDynError::Value {
            place: format!("line {}", n.line),
            name: n.label.to_string(),
            value: n.value.to_string(),
            expected: "must be a whole number of stations, at least 2".into(),
        });
    }
    let stations = read_table(&lines, n.value)?;
    let set = |name: &str| -> Result<ShapeCoefficients, ElastoDynError> {
        let mut c = [0.0; 5];
        for (k, v) in c.iter_mut().enumerate() {
            *v = sc.get(&format!("{name}({})", k + 2))?.value;
        }
        Ok(c)
    };
    Ok(ElastoDynBlade {
        title,
        flap_damping: [
            sc.checked("BldFlDmp(1)", false)?,
            sc.checked("BldFlDmp(2)", false)?,
        ],
        edge_damping: sc.checked("BldEdDmp(1)", false)?,
        flap_tuners: [
            sc.checked("FlStTunr(1)", true)?,
            sc.checked("FlStTunr(2)", true)?,
        ],
        adjust_mass: sc.checked("AdjBlMs", true)?,
        adjust_flap_stiffness: sc.checked("AdjFlSt", true)?,
        adjust_edge_stiffness: sc.checked("AdjEdSt", true)?,
        stations,
        flap1: set("BldFl1Sh")?,
        flap2: set("BldFl2Sh")?,
        edge1: set("BldEdgSh")?,
    })
}

/// The `DISTRIBUTED BLADE PROPERTIES` table: `n` rows (as declared by NBlInpSt), columns by
/// name, each value checked.
fn read_table(lines: &[&str], n: f64) -> Result<Vec<BladeStation>, ElastoDynError> {
    let head = lines
        .iter()
        .position(|l| {
            l.to_ascii_uppercase()
                .contains("DISTRIBUTED BLADE PROPERTIES")
        })
        .ok_or_else(|| ElastoDynError::Missing {
            name: "the DISTRIBUTED BLADE PROPERTIES section".into(),
        })?;
    let names_line = head + 1;
    let cols: Vec<String> = lines
        .get(names_line)
        .ok_or_else(|| ElastoDynError::Table {
            line: names_line + 1,
            reason: "the file ends before the column names of the blade properties".into(),
        })?
        .split_whitespace()
        .map(|s| s.to_ascii_lowercase())
        .collect();
    let find = |name: &str| cols.iter().position(|c| *c == name.to_ascii_lowercase());
    let mut idx = [None; 6];
    for (k, name) in COLUMNS.iter().enumerate() {
        idx[k] = find(name);
        if idx[k].is_none() && *name != "PitchAxis" {
            return Err(ElastoDynError::Table {
                line: names_line + 1,
                reason: format!(
                    "the blade property table has no {name} column (columns: {}); it needs BlFract, StrcTwst, BMassDen, FlpStff and EdgStff",
                    cols.join(" ")
                ),
            });
        }
    }
    let first = names_line + 2; // skip the units line
    let available = lines.len().saturating_sub(first);
    // NBlInpSt is the file's claim: at most as many rows as the file has lines.
    let n_rows = if n > available as f64 {
        available + 1 // fails below at the end of the file, naming the row
    } else {
        n as usize
    };
    let mut stations: Vec<BladeStation> = Vec::with_capacity(n_rows.min(available));
    for r in 0..n_rows {
        let ln = first + r;
        let l = lines.get(ln).ok_or_else(|| ElastoDynError::Table {
            line: ln + 1,
            reason: format!("the file ends after {r} of the NBlInpSt = {n} blade property rows"),
        })?;
        let v: Vec<&str> = l.split_whitespace().collect();
        if l.trim_start().starts_with("---") || v.is_empty() {
            return Err(ElastoDynError::Table {
                line: ln + 1,
                reason: format!("the blade property table ends after {r} rows, but NBlInpSt = {n}"),
            });
        }
        if v.len() < cols.len() {
            return Err(ElastoDynError::Table {
                line: ln + 1,
                reason: format!(
                    "blade property row {} has {} values but the table has {} columns",
                    r + 1,
                    v.len(),
                    cols.len()
                ),
            });
        }
        let place = format!("line {}, blade property row {}", ln + 1, r + 1);
        let bad = |k: usize, expected: String| ElastoDynError::Value {
            place: place.clone(),
            name: COLUMNS[k].into(),
            value: idx[k].map_or("", |i| v[i]).to_string(),
            expected,
        };
        let mut x = [0.0; 6];
        for k in 0..6 {
            if let Some(i) = idx[k] {
                x[k] = parse_number(v[i]).ok_or_else(|| bad(k, "is not a finite number".into()))?;
            }
        }
        // ElastoDyn's ValidateBladeData.
        for k in [3, 4, 5] {
            if x[k] <= 0.0 {
                return Err(bad(k, "must be greater than 0".into()));
            }
        }
        if !(x[2] > -180.0 && x[2] <= 180.0) {
            return Err(bad(2, "must be in (-180, 180] deg".into()));
        }
        match stations.last() {
            None if x[0].abs() > ENDS_TOLERANCE => {
                return Err(bad(0, "must be 0 in the first row (the blade root)".into()))
            }
            Some(prev) if x[0] <= prev.bl_fract => {
                return Err(bad(
                    0,
                    format!(
                        "must be greater than BlFract = {} of row {}: the span fraction increases from root to tip",
                        prev.bl_fract, r
                    ),
                ))
            }
            _ => {}
        }
        if r + 1 == n_rows && (x[0] - 1.0).abs() > ENDS_TOLERANCE {
            return Err(bad(
                0,
                format!(
                    "must be 1 in the last row, row {n_rows} of NBlInpSt = {n} (the blade tip)"
                ),
            ));
        }
        stations.push(BladeStation {
            bl_fract: x[0],
            pitch_axis: idx[1].map(|_| x[1]),
            structural_twist_deg: x[2],
            mass_density: x[3],
            flap_stiffness: x[4],
            edge_stiffness: x[5],
        });
    }
    Ok(stations)
}

/// A coefficient set scaled to sum to 1: `c / Σc`. Returns the scaled set and the factor
/// `1/Σc` applied.
pub fn unit_sum(
    name: &str,
    c: &ShapeCoefficients,
) -> Result<(ShapeCoefficients, f64), ElastoDynError> {
    let sum: f64 = c.iter().sum();
    if !(sum.abs() > 1e-12 && sum.is_finite()) {
        return Err(ElastoDynError::ZeroSum {
            name: name.into(),
            sum,
        });
    }
    Ok((c.map(|v| v / sum), 1.0 / sum))
}

/// A coefficient set that was rescaled on writing.
#[derive(Debug, Clone, PartialEq)]
pub struct Rescaled {
    /// The set (`BldFl1Sh`).
    pub name: &'static str,
    /// Factor applied, `1/Σc`.
    pub factor: f64,
}

/// Write an ElastoDyn blade file in the NREL 5-MW layout: with the `PitchAxis` column when every
/// station has one (read by every OpenFAST; OpenFAST 5 ignores the column), in OpenFAST 5's
/// five-column layout otherwise. Coefficient sets not summing to 1 (within 1e-9) are rescaled to
/// do so (OpenFAST's requirement); the returned list says which and by what factor. A set
/// summing to zero is refused and nothing is written.
pub fn write_elastodyn_blade(
    w: &mut dyn Write,
    blade: &ElastoDynBlade,
) -> Result<Vec<Rescaled>, std::io::Error> {
    let mut rescaled = Vec::new();
    let mut sets = Vec::new();
    for (name, c) in [
        ("BldFl1Sh", &blade.flap1),
        ("BldFl2Sh", &blade.flap2),
        ("BldEdgSh", &blade.edge1),
    ] {
        let (s, factor) = unit_sum(name, c)
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
        if (factor - 1.0).abs() > 1e-9 {
            rescaled.push(Rescaled { name, factor });
            sets.push((name, s));
        } else {
            sets.push((name, *c));
        }
    }
    let e = |v: f64| format!("{v:15.7E}");
    writeln!(
        w,
        "------- ELASTODYN V1.00.* INDIVIDUAL BLADE INPUT FILE --------------------------"
    )?;
    writeln!(w, "{}", blade.title)?;
    writeln!(
        w,
        "---------------------- BLADE PARAMETERS ----------------------------------------"
    )?;
    writeln!(
        w,
        "{:>11}   NBlInpSt    - Number of blade input stations (-)",
        blade.stations.len()
    )?;
    writeln!(
        w,
        "{:>11}   BldFlDmp(1) - Blade flap mode #1 structural damping in percent of critical (%)",
        blade.flap_damping[0]
    )?;
    writeln!(
        w,
        "{:>11}   BldFlDmp(2) - Blade flap mode #2 structural damping in percent of critical (%)",
        blade.flap_damping[1]
    )?;
    writeln!(
        w,
        "{:>11}   BldEdDmp(1) - Blade edge mode #1 structural damping in percent of critical (%)",
        blade.edge_damping
    )?;
    writeln!(
        w,
        "---------------------- BLADE ADJUSTMENT FACTORS --------------------------------"
    )?;
    writeln!(
        w,
        "{:>11}   FlStTunr(1) - Blade flapwise modal stiffness tuner, 1st mode (-)",
        blade.flap_tuners[0]
    )?;
    writeln!(
        w,
        "{:>11}   FlStTunr(2) - Blade flapwise modal stiffness tuner, 2nd mode (-)",
        blade.flap_tuners[1]
    )?;
    writeln!(
        w,
        "{:>11}   AdjBlMs     - Factor to adjust blade mass density (-)",
        blade.adjust_mass
    )?;
    writeln!(
        w,
        "{:>11}   AdjFlSt     - Factor to adjust blade flap stiffness (-)",
        blade.adjust_flap_stiffness
    )?;
    writeln!(
        w,
        "{:>11}   AdjEdSt     - Factor to adjust blade edge stiffness (-)",
        blade.adjust_edge_stiffness
    )?;
    writeln!(
        w,
        "---------------------- DISTRIBUTED BLADE PROPERTIES ----------------------------"
    )?;
    let pitch_axis = blade.stations.iter().all(|s| s.pitch_axis.is_some());
    let (names, units) = if pitch_axis {
        ("      PitchAxis", "           (-)")
    } else {
        ("", "")
    };
    writeln!(
        w,
        "    BlFract{names}      StrcTwst       BMassDen        FlpStff        EdgStff"
    )?;
    writeln!(
        w,
        "      (-){units}          (deg)          (kg/m)         (Nm^2)         (Nm^2)"
    )?;
    for s in &blade.stations {
        let p = match s.pitch_axis {
            Some(v) if pitch_axis => e(v),
            _ => String::new(),
        };
        writeln!(
            w,
            "{}{p}{}{}{}{}",
            e(s.bl_fract),
            e(s.structural_twist_deg),
            e(s.mass_density),
            e(s.flap_stiffness),
            e(s.edge_stiffness)
        )?;
    }
    writeln!(
        w,
        "---------------------- BLADE MODE SHAPES ---------------------------------------"
    )?;
    let label = |name: &str| match name {
        "BldFl1Sh" => "Flap mode 1",
        "BldFl2Sh" => "Flap mode 2",
        _ => "Edge mode 1",
    };
    for (name, c) in &sets {
        for (k, v) in c.iter().enumerate() {
            let what = if k == 0 { label(name) } else { "           " };
            // Shortest round-trip decimal: the coefficients come back to the last bit.
            writeln!(
                w,
                "{v:>22}   {name}({}) - {what}, coeff of x^{}",
                k + 2,
                k + 2
            )?;
        }
    }
    writeln!(
        w,
        "--------------------------------------------------------------------------------"
    )?;
    Ok(rescaled)
}

/// The `[blade]` section of a rotorstate configuration for an ElastoDyn blade: a structural
/// (cantilevered) blade with the distributed mass (`BMassDen × AdjBlMs`, kg/m) and flap stiffness
/// (`FlpStff × AdjFlSt`, N·m²) over `BlFract`, two flap modes with the file's damping, and the
/// file's flap mode-shape coefficients as commented `[[blade.shape]]` entries (ElastoDyn gives no
/// frequencies; fill them in to use the modal description instead).
pub fn blade_section_toml(blade: &ElastoDynBlade) -> String {
    let list = |v: Vec<f64>| {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let xi: Vec<f64> = blade.stations.iter().map(|s| s.bl_fract).collect();
    let m: Vec<f64> = blade
        .stations
        .iter()
        .map(|s| s.mass_density * blade.adjust_mass)
        .collect();
    let ei: Vec<f64> = blade
        .stations
        .iter()
        .map(|s| s.flap_stiffness * blade.adjust_flap_stiffness)
        .collect();
    let mut out = String::new();
    out.push_str(&format!(
        "# From the ElastoDyn blade file \"{}\".\n",
        blade.title.trim()
    ));
    out.push_str("[blade]\nroot = \"cantilever\"\nmodes = 2\n");
    out.push_str(&format!(
        "mass_per_length = {{ span_fraction = [{}], values = [{}] }}  # kg/m\n",
        list(xi.clone()),
        list(m)
    ));
    out.push_str(&format!(
        "flap_stiffness = {{ span_fraction = [{}], values = [{}] }}  # N m^2\n",
        list(xi),
        list(ei)
    ));
    out.push_str(&format!(
        "damping_ratio = [{}, {}]  # BldFlDmp / 100\n",
        blade.flap_damping[0] / 100.0,
        blade.flap_damping[1] / 100.0
    ));
    for (j, c) in [blade.flap1, blade.flap2].iter().enumerate() {
        out.push_str(&format!(
            "# [[blade.shape]]  # flap mode {}, BldFl{}Sh(2..6); add nonrotating_frequency to use it\n# first_power = 2\n# coefficients = [{}]\n",
            j + 1,
            j + 1,
            list(c.to_vec())
        ));
    }
    out
}
