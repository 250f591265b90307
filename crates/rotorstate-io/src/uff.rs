//! Universal file format dataset 58, "function at nodal DOF" (docs/model.md §7: impact-test inputs),
//! ASCII and binary (58b), read and written.
//!
//! Layout (I-DEAS / SDRC universal file format, as pyuff writes it): a `    -1` delimiter, the
//! dataset number (`    58`, or `    58b` followed by the binary header: byte order 1 little /
//! 2 big, floating-point format 2 = IEEE, 11 ASCII lines, the number of data bytes), five ID
//! lines (records 1–5), record 6 (function type, ids, response and reference entity, node and
//! direction), record 7 (ordinate data type 2/4/5/6 = real single / real double / complex
//! single / complex double, number of points, even spacing flag, abscissa minimum and
//! increment, z-axis value), records 8–11 (data characteristics of the abscissa, ordinate
//! numerator, ordinate denominator and z axis), record 12 (the data), and a closing `    -1`.
//! Record 12 holds the ordinates (real, or real and imaginary pairs), each preceded by its
//! abscissa when the spacing is uneven; ASCII double precision is 4 values of `E20.12` a line
//! (pyuff writes `%20.11e`), single precision 6 of `E13.5`.
//!
//! We write double precision (types 4 and 6) in pyuff 2.5.8's layout, byte for byte, except
//! that a binary complex set gets its true byte count in the header (pyuff counts 8 bytes per
//! complex point; the reader accepts both).

use std::io::Write;

use num_complex::Complex64;
use thiserror::Error;

/// A universal file that cannot be read as dataset 58.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum UffError {
    /// A dataset of another type.
    #[error("line {line}: universal dataset {found} is not dataset 58 (function at nodal DOF)")]
    WrongType {
        /// Line of the dataset number.
        line: usize,
        /// The dataset number found.
        found: String,
    },
    /// The file ends inside a dataset.
    #[error("line {line}: the file ends inside dataset 58: expected {expected}")]
    Truncated {
        /// Line where more was expected.
        line: usize,
        /// What was expected.
        expected: String,
    },
    /// A field that is not a number.
    #[error("line {line}: {field} = \"{text}\" is not a number")]
    BadNumber {
        /// Line.
        line: usize,
        /// The field.
        field: String,
        /// The text found.
        text: String,
    },
    /// A field with a value the format does not allow.
    #[error("line {line}: {field} = {value} {expected}")]
    BadValue {
        /// Line.
        line: usize,
        /// The field.
        field: String,
        /// The value.
        value: String,
        /// What was allowed.
        expected: String,
    },
    /// The file cannot be opened, or is not a regular file.
    #[error(transparent)]
    Input(#[from] crate::input::InputError),
    /// An error in a named file ([`read_uff58_file`]).
    #[error("{path}: {error}")]
    InFile {
        /// The file.
        path: String,
        /// What is wrong (a field, not a chained source: printed once).
        error: Box<UffError>,
    },
}

/// Data characteristics of one axis (records 8–11).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct AxisSpec {
    /// Specific data type (0 unknown, 1 general, … 12 acceleration, 13 excitation force,
    /// 17 time, 18 frequency …).
    pub spec_data_type: i32,
    /// Length units exponent.
    pub length_exp: i32,
    /// Force units exponent.
    pub force_exp: i32,
    /// Temperature units exponent.
    pub temperature_exp: i32,
    /// Axis label (20 characters).
    pub label: String,
    /// Units label (20 characters).
    pub units: String,
}

/// The abscissa of a dataset.
#[derive(Debug, Clone, PartialEq)]
pub enum Abscissa {
    /// Evenly spaced: `x_i = min + i · increment`.
    Even {
        /// First abscissa.
        min: f64,
        /// Increment.
        increment: f64,
    },
    /// One abscissa per point.
    Uneven(Vec<f64>),
}

/// The ordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum Ordinate {
    /// Real values.
    Real(Vec<f64>),
    /// Complex values.
    Complex(Vec<Complex64>),
}

impl Ordinate {
    /// Number of points.
    pub fn len(&self) -> usize {
        match self {
            Ordinate::Real(v) => v.len(),
            Ordinate::Complex(v) => v.len(),
        }
    }
    /// Whether there is no point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One dataset 58.
#[derive(Debug, Clone, PartialEq)]
pub struct Uff58 {
    /// Records 1–5: free text (80 characters each).
    pub id: [String; 5],
    /// Function type: 0 general, 1 time response, 2 auto spectrum, 3 cross spectrum, 4 FRF,
    /// 6 coherence, 9 PSD, …
    pub func_type: i32,
    /// Function identification number.
    pub func_id: i32,
    /// Version or sequence number.
    pub version: i32,
    /// Load case identification number.
    pub load_case: i32,
    /// Response entity name (10 characters).
    pub response_entity: String,
    /// Response node.
    pub response_node: i32,
    /// Response direction (±1..±6 for ±X, ±Y, ±Z, ±RX, ±RY, ±RZ; 0 scalar).
    pub response_dir: i32,
    /// Reference entity name.
    pub reference_entity: String,
    /// Reference node.
    pub reference_node: i32,
    /// Reference direction.
    pub reference_dir: i32,
    /// Ordinate data type as read (2, 4, 5 or 6); written as 4 or 6.
    pub ordinate_type: i32,
    /// The abscissa.
    pub abscissa: Abscissa,
    /// z-axis value.
    pub z_axis_value: f64,
    /// Data characteristics: abscissa, ordinate numerator, ordinate denominator, z axis.
    pub axes: [AxisSpec; 4],
    /// The ordinates.
    pub data: Ordinate,
}

impl Uff58 {
    /// The abscissae of all points.
    pub fn x(&self) -> Vec<f64> {
        match &self.abscissa {
            Abscissa::Even { min, increment } => (0..self.data.len())
                .map(|i| min + i as f64 * increment)
                .collect(),
            Abscissa::Uneven(x) => x.clone(),
        }
    }
}

/// A cursor over the lines of a file that may hold binary blocks.
struct Lines<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Lines<'a> {
    fn next_line(&mut self) -> Option<&'a str> {
        if self.pos >= self.bytes.len() {
            return None;
        }
        let rest = &self.bytes[self.pos..];
        let end = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        self.pos += (end + 1).min(rest.len());
        self.line += 1;
        let l = &rest[..end];
        let l = l.strip_suffix(b"\r").unwrap_or(l);
        Some(std::str::from_utf8(l).unwrap_or("\u{FFFD}"))
    }
    fn expect_line(&mut self, what: &str) -> Result<&'a str, UffError> {
        self.next_line().ok_or_else(|| UffError::Truncated {
            line: self.line + 1,
            expected: what.to_string(),
        })
    }
}

/// Fixed-width fields of a line (shorter lines give empty fields).
fn fields(line: &str, widths: &[usize]) -> Vec<String> {
    let chars: Vec<char> = line.chars().collect();
    let mut out = Vec::new();
    let mut p = 0;
    for &w in widths {
        let end = (p + w).min(chars.len());
        let start = p.min(chars.len());
        out.push(chars[start..end].iter().collect::<String>());
        p += w;
    }
    out
}

fn int(text: &str, line: usize, field: &str) -> Result<i32, UffError> {
    let t = text.trim();
    if t.is_empty() {
        return Ok(0);
    }
    t.parse().map_err(|_| UffError::BadNumber {
        line,
        field: field.into(),
        text: t.into(),
    })
}

/// A count (points, bytes): any whole number the field can hold, not negative.
fn count(text: &str, line: usize, field: &str) -> Result<u64, UffError> {
    let t = text.trim();
    if t.is_empty() {
        return Ok(0);
    }
    let v: i64 = t.parse().map_err(|_| UffError::BadNumber {
        line,
        field: field.into(),
        text: t.into(),
    })?;
    u64::try_from(v).map_err(|_| UffError::BadValue {
        line,
        field: field.into(),
        value: v.to_string(),
        expected: "should not be negative".into(),
    })
}

fn float(text: &str, line: usize, field: &str) -> Result<f64, UffError> {
    let t = text.trim().replace(['D', 'd'], "E");
    t.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| UffError::BadNumber {
            line,
            field: field.into(),
            text: text.trim().into(),
        })
}

/// Read every dataset 58 of a universal file on disk ([`read_uff58`]): a special file is
/// refused, no more than the file's size is read, and messages name the file.
pub fn read_uff58_file(path: &std::path::Path) -> Result<Vec<Uff58>, UffError> {
    let bytes = crate::input::read_input(path, u64::MAX, "a universal file")?;
    read_uff58(&bytes).map_err(|e| UffError::InFile {
        path: path.display().to_string(),
        error: Box::new(e),
    })
}

/// Read every dataset 58 of a universal file. Any other dataset is refused
/// ([`UffError::WrongType`]), as is a file that ends inside a dataset.
pub fn read_uff58(bytes: &[u8]) -> Result<Vec<Uff58>, UffError> {
    let mut lines = Lines {
        bytes,
        pos: 0,
        line: 0,
    };
    let mut out = Vec::new();
    loop {
        // Delimiter `    -1` (blank lines in between are skipped).
        let delim = loop {
            match lines.next_line() {
                None => return Ok(out),
                Some(l) if l.trim().is_empty() => continue,
                Some(l) => break l,
            }
        };
        if delim.trim() != "-1" {
            return Err(UffError::BadValue {
                line: lines.line,
                field: "delimiter".into(),
                value: format!("\"{}\"", delim.trim()),
                expected: "should be -1, which begins every dataset".into(),
            });
        }
        let head = lines.expect_line("the dataset number")?;
        let head_line = lines.line;
        let number = head.get(..6.min(head.len())).unwrap_or("").trim();
        let binary = head.get(6..7) == Some("b");
        if number != "58" {
            return Err(UffError::WrongType {
                line: head_line,
                found: format!("{number}{}", if binary { "b" } else { "" }),
            });
        }
        let mut little = true;
        let mut n_bytes = 0u64;
        if binary {
            let f = fields(&head[7..], &[6, 6, 12, 12]);
            let bo = int(&f[0], head_line, "byte ordering")?;
            let fp = int(&f[1], head_line, "floating-point format")?;
            if !(bo == 1 || bo == 2) {
                return Err(UffError::BadValue {
                    line: head_line,
                    field: "byte ordering".into(),
                    value: bo.to_string(),
                    expected: "should be 1 (little endian) or 2 (big endian)".into(),
                });
            }
            if fp != 2 {
                return Err(UffError::BadValue {
                    line: head_line,
                    field: "floating-point format".into(),
                    value: fp.to_string(),
                    expected: "should be 2 (IEEE 754); VAX and IBM formats are not read".into(),
                });
            }
            little = bo == 1;
            n_bytes = count(&f[3], head_line, "number of data bytes")?;
        }
        let mut id: [String; 5] = Default::default();
        for (k, s) in id.iter_mut().enumerate() {
            *s = lines
                .expect_line(&format!("ID line {}", k + 1))?
                .trim_end()
                .to_string();
        }
        let r6 = lines.expect_line("record 6 (function type, nodes, directions)")?;
        let l6 = lines.line;
        let f = fields(r6, &[5, 10, 5, 10, 1, 10, 10, 4, 1, 10, 10, 4]);
        let func_type = int(&f[0], l6, "function type")?;
        let func_id = int(&f[1], l6, "function id")?;
        let version = int(&f[2], l6, "version number")?;
        let load_case = int(&f[3], l6, "load case")?;
        let response_entity = f[5].trim().to_string();
        let response_node = int(&f[6], l6, "response node")?;
        let response_dir = int(&f[7], l6, "response direction")?;
        let reference_entity = f[9].trim().to_string();
        let reference_node = int(&f[10], l6, "reference node")?;
        let reference_dir = int(&f[11], l6, "reference direction")?;
        let r7 = lines.expect_line("record 7 (data type, points, abscissa)")?;
        let l7 = lines.line;
        let f = fields(r7, &[10, 10, 10, 13, 13, 13]);
        let ordinate_type = int(&f[0], l7, "ordinate data type")?;
        let n_points = count(&f[1], l7, "number of points")?;
        let even = int(&f[2], l7, "abscissa spacing")?;
        let min = float(&f[3], l7, "abscissa minimum")?;
        let inc = float(&f[4], l7, "abscissa increment")?;
        let z_axis_value = float(&f[5], l7, "z-axis value")?;
        if ![2, 4, 5, 6].contains(&ordinate_type) {
            return Err(UffError::BadValue {
                line: l7,
                field: "ordinate data type".into(),
                value: ordinate_type.to_string(),
                expected: "should be 2, 4, 5 or 6 (real single, real double, complex single, complex double)".into(),
            });
        }
        let even = even == 1;
        let mut axes: [AxisSpec; 4] = Default::default();
        for (k, a) in axes.iter_mut().enumerate() {
            let r = lines.expect_line(&format!("record {} (data characteristics)", 8 + k))?;
            let l = lines.line;
            let f = fields(r, &[10, 5, 5, 5, 1, 20, 1, 20]);
            *a = AxisSpec {
                spec_data_type: int(&f[0], l, "specific data type")?,
                length_exp: int(&f[1], l, "length units exponent")?,
                force_exp: int(&f[2], l, "force units exponent")?,
                temperature_exp: int(&f[3], l, "temperature units exponent")?,
                label: f[5].trim_end().to_string(),
                units: f[7].trim_end().to_string(),
            };
        }
        let complex = ordinate_type >= 5;
        let double = ordinate_type == 4 || ordinate_type == 6;
        let per_point = u64::from(!even) + if complex { 2 } else { 1 };
        // The point count is the header's claim: checked against the bytes that follow before
        // anything is reserved from it (each value takes at least one byte in ASCII, its
        // width in binary).
        let left = (bytes.len() - lines.pos) as u64;
        let total = n_points.saturating_mul(per_point);
        if total > left {
            return Err(UffError::BadValue {
                line: l7,
                field: "number of points".into(),
                value: n_points.to_string(),
                expected: format!(
                    "announces {total} values of record 12, but only {left} bytes follow"
                ),
            });
        }
        // Now bounded by the file's size.
        let (n, total) = (n_points as usize, total as usize);
        let values: Vec<f64> = if binary {
            let width = if double { 8 } else { 4 };
            let need = total * width;
            let n_bytes = usize::try_from(n_bytes).unwrap_or(usize::MAX);
            // pyuff 2.5.8 writes 8 bytes per *point* for complex double data (half the bytes
            // it then writes): accept that count too, and read what the data type needs.
            if n_bytes != need && !(complex && n_bytes * 2 == need) {
                return Err(UffError::BadValue {
                    line: head_line,
                    field: "number of data bytes".into(),
                    value: n_bytes.to_string(),
                    expected: format!(
                        "should be {need} for {n} points of ordinate type {ordinate_type}"
                    ),
                });
            }
            let data =
                bytes
                    .get(lines.pos..lines.pos + need)
                    .ok_or_else(|| UffError::Truncated {
                        line: lines.line + 1,
                        expected: format!(
                            "{need} bytes of binary data, found {}",
                            bytes.len().saturating_sub(lines.pos)
                        ),
                    })?;
            lines.pos += need;
            if bytes.get(lines.pos) == Some(&b'\n') {
                lines.pos += 1;
            }
            data.chunks_exact(width)
                .map(|c| match (double, little) {
                    (true, true) => f64::from_le_bytes(c.try_into().expect("8")),
                    (true, false) => f64::from_be_bytes(c.try_into().expect("8")),
                    (false, true) => f64::from(f32::from_le_bytes(c.try_into().expect("4"))),
                    (false, false) => f64::from(f32::from_be_bytes(c.try_into().expect("4"))),
                })
                .collect()
        } else {
            // Field widths of one line, cycling.
            let widths: Vec<usize> = match (double, even, complex) {
                (false, _, _) => vec![13; 6],
                (true, true, _) => vec![20; 4],
                (true, false, false) => vec![13, 20, 13, 20],
                (true, false, true) => vec![13, 20, 20],
            };
            // At most one value per field width of what is left of the file.
            let narrowest = widths.iter().copied().min().unwrap_or(1);
            let mut v = Vec::with_capacity(total.min(left as usize / narrowest + 1));
            while v.len() < total {
                let l =
                    lines.expect_line(&format!("{} more values of record 12", total - v.len()))?;
                let ln = lines.line;
                let k = widths.len().min(total - v.len());
                for t in fields(l, &widths[..k]) {
                    let x = float(&t, ln, &format!("record 12 value {}", v.len() + 1))?;
                    v.push(x);
                }
            }
            v
        };
        let (abscissa, data) = split(&values, n, even, complex, min, inc);
        let end = lines.expect_line("the closing -1")?;
        if end.trim() != "-1" {
            return Err(UffError::BadValue {
                line: lines.line,
                field: "delimiter".into(),
                value: format!("\"{}\"", end.trim()),
                expected: format!(
                    "should be -1 after the {n} points announced in record 7 (line {l7})"
                ),
            });
        }
        out.push(Uff58 {
            id,
            func_type,
            func_id,
            version,
            load_case,
            response_entity,
            response_node,
            response_dir,
            reference_entity,
            reference_node,
            reference_dir,
            ordinate_type,
            abscissa,
            z_axis_value,
            axes,
            data,
        });
    }
}

fn split(
    v: &[f64],
    n: usize,
    even: bool,
    complex: bool,
    min: f64,
    inc: f64,
) -> (Abscissa, Ordinate) {
    let per = usize::from(!even) + if complex { 2 } else { 1 };
    let x = if even {
        Abscissa::Even {
            min,
            increment: inc,
        }
    } else {
        Abscissa::Uneven((0..n).map(|i| v[i * per]).collect())
    };
    let o = usize::from(!even);
    let data = if complex {
        Ordinate::Complex(
            (0..n)
                .map(|i| Complex64::new(v[i * per + o], v[i * per + o + 1]))
                .collect(),
        )
    } else {
        Ordinate::Real((0..n).map(|i| v[i * per + o]).collect())
    };
    (x, data)
}

/// `%W.Pe` as C and Python print it: mantissa with P decimals, exponent signed with at least
/// two digits, right-aligned in W characters.
fn fmt_e(v: f64, width: usize, precision: usize) -> String {
    let s = format!("{v:.precision$e}");
    let (m, e) = s.split_once('e').expect("exponent");
    let e: i32 = e.parse().expect("exponent digits");
    let t = format!("{m}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs());
    format!("{t:>width$}")
}

/// Write datasets 58 as pyuff 2.5.8 does (double precision), ASCII or binary (58b,
/// little-endian IEEE).
pub fn write_uff58(w: &mut dyn Write, sets: &[Uff58], binary: bool) -> std::io::Result<()> {
    for d in sets {
        let n = d.data.len();
        let complex = matches!(d.data, Ordinate::Complex(_));
        let ordinate_type = if complex { 6 } else { 4 };
        let (even, min, inc, xs) = match &d.abscissa {
            Abscissa::Even { min, increment } => (true, *min, *increment, Vec::new()),
            Abscissa::Uneven(x) => (false, 0.0, 0.0, x.clone()),
        };
        let mut values = Vec::with_capacity(n * 3);
        for i in 0..n {
            if !even {
                values.push(xs.get(i).copied().unwrap_or(0.0));
            }
            match &d.data {
                Ordinate::Real(v) => values.push(v[i]),
                Ordinate::Complex(v) => {
                    values.push(v[i].re);
                    values.push(v[i].im);
                }
            }
        }
        write!(w, "{:6}\n{:6}", -1, 58)?;
        if binary {
            writeln!(
                w,
                "b{:6}{:6}{:12}{:12}{:6}{:6}{:12}{:12}",
                1,
                2,
                11,
                values.len() * 8,
                0,
                0,
                0,
                0
            )?;
        } else {
            writeln!(w, "{:74}", " ")?;
        }
        for s in &d.id {
            writeln!(w, "{s:<80}")?;
        }
        writeln!(
            w,
            "{:5}{:10}{:5}{:10} {:>10}{:10}{:4} {:>10}{:10}{:4}",
            d.func_type,
            d.func_id,
            d.version,
            d.load_case,
            d.response_entity,
            d.response_node,
            d.response_dir,
            d.reference_entity,
            d.reference_node,
            d.reference_dir
        )?;
        let e = f64::from(u8::from(even));
        writeln!(
            w,
            "{:10}{:10}{:10}{}{}{}",
            ordinate_type,
            n,
            u8::from(even),
            fmt_e(e * min, 13, 5),
            fmt_e(e * inc, 13, 5),
            fmt_e(d.z_axis_value, 13, 5)
        )?;
        for a in &d.axes {
            writeln!(
                w,
                "{:10}{:5}{:5}{:5} {:<20} {:<20}",
                a.spec_data_type, a.length_exp, a.force_exp, a.temperature_exp, a.label, a.units
            )?;
        }
        if binary {
            for v in &values {
                w.write_all(&v.to_le_bytes())?;
            }
        } else {
            let widths: &[usize] = match (even, complex) {
                (true, _) => &[20, 20, 20, 20],
                (false, false) => &[13, 20, 13, 20],
                (false, true) => &[13, 20, 20],
            };
            for line in values.chunks(widths.len()) {
                for (v, &wd) in line.iter().zip(widths) {
                    let p = if wd == 13 { 5 } else { 11 };
                    write!(w, "{}", fmt_e(*v, wd, p))?;
                }
                writeln!(w)?;
            }
        }
        writeln!(w, "{:6}", -1)?;
    }
    Ok(())
}
