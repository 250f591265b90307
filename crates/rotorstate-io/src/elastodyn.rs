//! OpenFAST ElastoDyn blade files: distributed properties and mode-shape coefficients read into
//! plain structs, and written back with each coefficient set rescaled to sum to 1.
//!
//! The layout is that of OpenFAST's `NRELOffshrBsline5MW_Blade.dat`: a title block, `value
//! Name - description` lines (`NBlInpSt`, `BldFlDmp(1)`, `BldFlDmp(2)`, `BldEdDmp(1)`, the tuners
//! and adjustment factors), the `DISTRIBUTED BLADE PROPERTIES` table (a header of column names,
//! a line of units, then `NBlInpSt` rows of `BlFract PitchAxis StrcTwst BMassDen FlpStff
//! EdgStff`), and the `BLADE MODE SHAPES` lines `BldFl1Sh(2..6)`, `BldFl2Sh(2..6)`,
//! `BldEdgSh(2..6)`: the coefficients of `ξ², …, ξ⁶` of the mode shapes over the span fraction
//! `ξ` (BlFract, MODEL.md §0). OpenFAST requires each set to sum to 1 (unit tip deflection);
//! [`write_elastodyn_blade`] rescales a set that does not, and reports the factor.

use std::io::Write;

use thiserror::Error;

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
    /// A value that is not a number.
    #[error("line {line}: {name} = \"{text}\" is not a number")]
    BadNumber {
        /// Line.
        line: usize,
        /// The input or column.
        name: String,
        /// The text found.
        text: String,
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
    /// `PitchAxis`: pitch axis position as a fraction of the chord from the leading edge (-).
    pub pitch_axis: f64,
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

fn number(text: &str, line: usize, name: &str) -> Result<f64, ElastoDynError> {
    text.trim()
        .replace(['D', 'd'], "E")
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| ElastoDynError::BadNumber {
            line,
            name: name.into(),
            text: text.trim().into(),
        })
}

/// Read an ElastoDyn blade file.
pub fn read_elastodyn_blade(text: &str) -> Result<ElastoDynBlade, ElastoDynError> {
    let lines: Vec<&str> = text.lines().collect();
    // `value Name ...` lines: map name -> (value text, line number).
    let scalar = |name: &str| -> Result<f64, ElastoDynError> {
        for (i, l) in lines.iter().enumerate() {
            let mut it = l.split_whitespace();
            if let (Some(v), Some(n)) = (it.next(), it.next()) {
                if n.eq_ignore_ascii_case(name) {
                    return number(v, i + 1, name);
                }
            }
        }
        Err(ElastoDynError::Missing { name: name.into() })
    };
    let title = lines
        .get(1)
        .map(|s| s.trim().to_string())
        .unwrap_or_default();
    let n_st = scalar("NBlInpSt")?;
    if !(n_st >= 2.0 && n_st.fract() == 0.0 && n_st <= 10_000.0) {
        return Err(ElastoDynError::Table {
            line: 0,
            reason: format!("NBlInpSt = {n_st} must be a whole number of stations, at least 2"),
        });
    }
    let n_st = n_st as usize;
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
    let wanted = [
        "blfract",
        "pitchaxis",
        "strctwst",
        "bmassden",
        "flpstff",
        "edgstff",
    ];
    let mut idx = [0usize; 6];
    for (k, w) in wanted.iter().enumerate() {
        idx[k] = cols
            .iter()
            .position(|c| c == w)
            .ok_or_else(|| ElastoDynError::Table {
                line: names_line + 1,
                reason: format!(
                    "the blade property table has no {} column (columns: {})",
                    [
                        "BlFract",
                        "PitchAxis",
                        "StrcTwst",
                        "BMassDen",
                        "FlpStff",
                        "EdgStff"
                    ][k],
                    cols.join(" ")
                ),
            })?;
    }
    let first = names_line + 2; // skip the units line
    let mut stations = Vec::with_capacity(n_st);
    for r in 0..n_st {
        let ln = first + r;
        let l = lines.get(ln).ok_or_else(|| ElastoDynError::Table {
            line: ln + 1,
            reason: format!("the file ends after {r} of the NBlInpSt = {n_st} blade property rows"),
        })?;
        let v: Vec<&str> = l.split_whitespace().collect();
        if v.len() < cols.len() {
            return Err(ElastoDynError::Table {
                line: ln + 1,
                reason: format!(
                    "blade property row {} has {} values but the table has {} columns (row {r} of NBlInpSt = {n_st} ends the table early?)",
                    r + 1,
                    v.len(),
                    cols.len()
                ),
            });
        }
        let canonical = [
            "BlFract",
            "PitchAxis",
            "StrcTwst",
            "BMassDen",
            "FlpStff",
            "EdgStff",
        ];
        let g = |k: usize| number(v[idx[k]], ln + 1, canonical[k]);
        stations.push(BladeStation {
            bl_fract: g(0)?,
            pitch_axis: g(1)?,
            structural_twist_deg: g(2)?,
            mass_density: g(3)?,
            flap_stiffness: g(4)?,
            edge_stiffness: g(5)?,
        });
    }
    let set = |name: &str| -> Result<ShapeCoefficients, ElastoDynError> {
        let mut c = [0.0; 5];
        for (k, v) in c.iter_mut().enumerate() {
            *v = scalar(&format!("{name}({})", k + 2))?;
        }
        Ok(c)
    };
    Ok(ElastoDynBlade {
        title,
        flap_damping: [scalar("BldFlDmp(1)")?, scalar("BldFlDmp(2)")?],
        edge_damping: scalar("BldEdDmp(1)")?,
        flap_tuners: [scalar("FlStTunr(1)")?, scalar("FlStTunr(2)")?],
        adjust_mass: scalar("AdjBlMs")?,
        adjust_flap_stiffness: scalar("AdjFlSt")?,
        adjust_edge_stiffness: scalar("AdjEdSt")?,
        stations,
        flap1: set("BldFl1Sh")?,
        flap2: set("BldFl2Sh")?,
        edge1: set("BldEdgSh")?,
    })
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

/// Write an ElastoDyn blade file in the NREL 5-MW layout. Coefficient sets not summing to 1
/// (within 1e-9) are rescaled to do so (OpenFAST's requirement); the returned list says which
/// and by what factor. A set summing to zero is refused and nothing is written.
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
    writeln!(
        w,
        "    BlFract      PitchAxis      StrcTwst       BMassDen        FlpStff        EdgStff"
    )?;
    writeln!(
        w,
        "      (-)           (-)          (deg)          (kg/m)         (Nm^2)         (Nm^2)"
    )?;
    for s in &blade.stations {
        writeln!(
            w,
            "{}{}{}{}{}{}",
            e(s.bl_fract),
            e(s.pitch_axis),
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
