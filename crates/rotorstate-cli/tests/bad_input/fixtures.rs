//! The valid inputs the bad-input cases start from, generated once per test run into one
//! directory: simulated records from the binary itself (`simulate`, `preset show`, `modal-test
//! --frf-out`), and small synthetic files with known content (an ARX record, a mode shape, an
//! impact test, a balance calibration, PCM and tagged-word telemetry) written here, independent of
//! the library. Cases copy what they need into their own directory and damage it there.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use super::harness::BIN;

/// The fixture directory (built on first use, under Cargo's temporary directory for tests; the
/// fixture directories of runs more than an hour old are removed).
pub fn dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let root = Path::new(env!("CARGO_TARGET_TMPDIR"));
        if let Ok(rd) = std::fs::read_dir(root) {
            for e in rd.flatten() {
                let old = e
                    .metadata()
                    .and_then(|m| m.modified())
                    .ok()
                    .and_then(|t| t.elapsed().ok())
                    .is_some_and(|age| age.as_secs() > 3600);
                if old
                    && e.file_name()
                        .to_string_lossy()
                        .starts_with("bad-input-fixtures-")
                {
                    let _ = std::fs::remove_dir_all(e.path());
                }
            }
        }
        let d = tempfile::Builder::new()
            .prefix("bad-input-fixtures-")
            .tempdir_in(root)
            .expect("fixture directory")
            .keep();
        build(&d);
        d
    })
}

/// The bytes of a fixture.
pub fn read(name: &str) -> Vec<u8> {
    std::fs::read(dir().join(name)).unwrap_or_else(|e| panic!("fixture {name}: {e}"))
}

/// The text of a fixture.
pub fn read_text(name: &str) -> String {
    String::from_utf8(read(name)).expect("UTF-8 fixture")
}

fn run(d: &Path, args: &[&str]) -> String {
    let o = Command::new(BIN)
        .args(args)
        .current_dir(d)
        .output()
        .expect("run rotorstate");
    assert!(
        o.status.success(),
        "fixture `rotorstate {}` failed: {}",
        args.join(" "),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A small rigid-flap rotor: 3 blades, 1 mode, 2 sensors (fast to simulate).
pub const ROTOR_TOML: &str = r#"[rotor]
blades = 3
radius = 5.0
hinge_offset = 0.0
chord = 0.47
lift_slope = 5.7
speed = 30.0
[air]
density = 1.2
[blade]
root = "hinged"
mass_per_length = 6.0
[[blade.shape]]
rigid = true
[sensors]
stations = [0.5, 0.9]
[flight]
collective = "8 deg"
inflow = 0.05
"#;

/// Rows of the ARX record `io.csv`.
pub const IO_ROWS: usize = 1000;

/// Rows of the simulated records `sim.csv`, `sim.parquet` (3 s at 400 Hz).
pub const SIM_ROWS: u64 = 1201;

/// Rows of about 1.5 revolutions of the simulated records (the rotor turns at 27 rad/s: one
/// revolution is 93 rows at 400 Hz).
pub const SHORT_ROWS: usize = 140;

fn build(d: &Path) {
    std::fs::write(d.join("rotor.toml"), ROTOR_TOML).unwrap();
    let bl = run(d, &["preset", "show", "bittanti-lovera"]);
    std::fs::write(d.join("bl.toml"), bl).unwrap();
    let prdl = run(d, &["preset", "show", "prdl"]);
    std::fs::write(d.join("prdl.toml"), prdl).unwrap();
    // The bittanti-lovera rotor with a PRBS collective input and accelerometer noise, so that
    // every identification has an exciting input.
    std::fs::write(
        d.join("sim.toml"),
        format!(
            "{}\n[[pitch]]\nkind = \"prbs\"\namplitude = \"0.5 deg\"\nperiod = 0.02\n",
            std::fs::read_to_string(d.join("bl.toml")).unwrap()
        ),
    )
    .unwrap();
    for out in ["sim.parquet", "sim.csv"] {
        run(
            d,
            &[
                "simulate",
                "--config",
                "sim.toml",
                "--duration",
                "3s",
                "--rate",
                "400",
                "--snr",
                "40",
                "--seed",
                "1",
                "--out",
                out,
            ],
        );
    }
    run(
        d,
        &[
            "simulate",
            "--preset",
            "prdl",
            "--duration",
            "3s",
            "--rate",
            "400",
            "--seed",
            "2",
            "--out",
            "prdl.csv",
        ],
    );
    // Record cuts of sim.csv, each with the sidecar that carries the configuration.
    let sim = std::fs::read_to_string(d.join("sim.csv")).unwrap();
    let sidecar = std::fs::read_to_string(d.join("sim.csv.json")).unwrap();
    for (name, rows) in [("tiny.csv", 4), ("short.csv", SHORT_ROWS)] {
        let cut: Vec<&str> = sim.lines().take(rows + 1).collect();
        std::fs::write(d.join(name), cut.join("\n") + "\n").unwrap();
        std::fs::write(d.join(format!("{name}.json")), &sidecar).unwrap();
    }
    std::fs::write(d.join("io.csv"), io_csv(IO_ROWS, 1.0, 0.0)).unwrap();
    std::fs::write(d.join("ion.csv"), io_csv(IO_ROWS, 1.0, 0.05)).unwrap();
    std::fs::write(d.join("shape.csv"), shape_csv()).unwrap();
    std::fs::write(d.join("hits.csv"), hits_csv()).unwrap();
    run(
        d,
        &[
            "modal-test",
            "--input",
            "hits.csv",
            "--frf-out",
            "frf.uff",
            "--out",
            "shapes.toml",
        ],
    );
    let (cal, run_csv) = balance_csv();
    std::fs::write(d.join("cal.csv"), cal).unwrap();
    std::fs::write(d.join("run.csv"), run_csv).unwrap();
    std::fs::write(d.join("run.pcm"), pcm(200, &[], &[])).unwrap();
    std::fs::write(d.join("run.tag"), tagged(3000)).unwrap();
    std::fs::write(
        d.join("blade.dat"),
        include_str!("../../../rotorstate-io/tests/data/elastodyn_blade.dat"),
    )
    .unwrap();
    std::fs::write(
        d.join("fmt.toml"),
        "word_bits = 10\nwords_per_frame = 46\nsync = [0x3F9, 0x2B2]\nbit_order = \"msb-first\"\n",
    )
    .unwrap();
    std::fs::write(
        d.join("map.toml"),
        "[[channel]]\nid = 2\nname = \"once_per_rev\"\nrole = \"one-per-rev\"\n\n[[channel]]\nid = 10\nname = \"accel_1\"\nunit = \"m/s^2\"\ngain = 98.1\n",
    )
    .unwrap();
}

/// Deterministic pseudo-random numbers in [−0.5, 0.5).
pub struct Lcg(pub u64);

impl Lcg {
    /// The next number.
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }
}

/// `y(t) = 1.5 y(t−1) − 0.7 y(t−2) + 1.0 u(t−1) + 0.5 u(t−2)` sampled at 200 Hz, plus white
/// measurement noise of amplitude `noise` on y, every value multiplied by `scale`; without noise
/// ARX orders 2,2,1 recover a = [1, −1.5, 0.7], b = [1, 0.5].
pub fn io_csv(n: usize, scale: f64, noise: f64) -> String {
    let mut r = Lcg(12345);
    let u: Vec<f64> = (0..n).map(|_| r.next()).collect();
    let mut y = vec![0.0; n];
    for t in 2..n {
        y[t] = 1.5 * y[t - 1] - 0.7 * y[t - 2] + u[t - 1] + 0.5 * u[t - 2];
    }
    let mut e = Lcg(777);
    for v in y.iter_mut() {
        *v += noise * e.next();
    }
    let mut text = String::from("time_s,u,y,sine\n");
    for t in 0..n {
        let time = t as f64 / 200.0;
        writeln!(
            text,
            "{time},{:e},{:e},{}",
            u[t] * scale,
            y[t] * scale,
            (2.0 * PI * 12.0 * time).sin()
        )
        .unwrap();
    }
    text
}

/// The thesis's first PRDL mode shape (powers 2..5) at 11 span fractions, with a little noise.
fn shape_csv() -> String {
    let c = [0.0335, 3.925, -4.914, 1.903];
    let mut r = Lcg(7);
    let mut text = String::from("xi,eta\n");
    for i in 0..=10 {
        let x = i as f64 / 10.0;
        let eta: f64 = (0..4).map(|k| c[k] * x.powi(k as i32 + 2)).sum();
        writeln!(text, "{x},{}", eta + 1e-4 * r.next()).unwrap();
    }
    text
}

/// A synthetic impact test of a 2-mode beam (2.34 and 15.62 Hz, 2 % damping): six stations,
/// one clean hit each, long-format CSV sampled at 256 Hz for 4 s.
fn hits_csv() -> String {
    let (fs, n, zeta) = (256.0, 1024, 0.02);
    let freqs = [2.34, 15.62];
    let c = [
        [0.0335, 3.925, -4.914, 1.903],
        [-11.878, 16.261, 2.934, -6.360],
    ];
    let shape = |m: usize, x: f64| -> f64 {
        let e = |x: f64| -> f64 { (0..4).map(|k| c[m][k] * x.powi(k as i32 + 2)).sum() };
        e(x) / e(1.0)
    };
    let dt = 1.0 / fs;
    let mut r = Lcg(99);
    let mut text = String::from("time_s,force_n,response_mps2,station_xi,hit\n");
    for &xi in &[0.25, 0.4, 0.5, 0.65, 0.8, 1.0] {
        let mut force = vec![0.0; n];
        for (j, w) in [0.5, 1.0, 0.5].iter().enumerate() {
            force[10 + j] = 100.0 * w;
        }
        let mut resp: Vec<f64> = force
            .iter()
            .map(|f| f * (shape(0, xi) + shape(1, xi)))
            .collect();
        for (m, freq) in freqs.iter().enumerate() {
            let w = 2.0 * PI * freq;
            let (s, wd) = (zeta * w, w * (1.0 - zeta * zeta).sqrt());
            let ha = |t: f64| {
                (-s * t).exp() * (-2.0 * s * (wd * t).cos() + (s * s / wd - wd) * (wd * t).sin())
            };
            for (k, f) in force.iter().enumerate().filter(|(_, f)| **f != 0.0) {
                for (i, y) in resp.iter_mut().enumerate().skip(k + 1) {
                    *y += shape(m, xi) * f * dt * ha((i - k) as f64 * dt);
                }
            }
        }
        for i in 0..n {
            writeln!(
                text,
                "{},{},{},{xi},1",
                i as f64 * dt,
                force[i],
                resp[i] + 0.01 * r.next()
            )
            .unwrap();
        }
    }
    text
}

/// A balance calibration `y = H x` with a known H (six load cases of a zero reading and ten
/// loaded samples), and a run of 20 samples to apply it to.
fn balance_csv() -> (String, String) {
    let h = [
        [100.0, 2.0, 0.0, 0.0, 1.0, 0.0],
        [0.0, 50.0, 1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 80.0, 3.0, 0.0, 0.0],
        [1.0, 0.0, 0.0, 120.0, 0.0, 0.0],
        [0.0, 0.0, 2.0, 0.0, 90.0, 1.0],
        [0.0, 1.0, 0.0, 0.0, 0.0, 60.0],
    ];
    let zero_v = [0.01, -0.02, 0.03, 0.0, 0.015, -0.01];
    let mut cal = String::from("case,zero,X,L,M,Z,Y,N,v1,v2,v3,v4,v5,v6\n");
    for case in 0..6 {
        let row = |zero: u8, x: [f64; 6]| {
            let y: Vec<f64> = (0..6)
                .map(|i| (0..6).map(|j| h[i][j] * (x[j] - zero_v[j])).sum())
                .collect();
            let cells: Vec<String> = y.iter().chain(x.iter()).map(|v| v.to_string()).collect();
            format!("{case},{zero},{}\n", cells.join(","))
        };
        cal.push_str(&row(1, zero_v));
        for s in 1..=10 {
            let mut x = zero_v;
            x[case] += 0.01 * s as f64;
            x[(case + 1) % 6] += 0.002 * (s % 3) as f64;
            cal.push_str(&row(0, x));
        }
    }
    let mut run = String::from("time_s,v1,v2,v3,v4,v5,v6\n");
    for k in 0..20 {
        let v: Vec<String> = (0..6)
            .map(|c| (zero_v[c] + 0.001 * ((k * (c + 1)) % 7) as f64).to_string())
            .collect();
        writeln!(run, "{},{}", k as f64 * 0.01, v.join(",")).unwrap();
    }
    (cal, run)
}

/// PRDL sync words.
pub const SYNC: [u32; 2] = [0x3F9, 0x2B2];

/// Data word `i` (0..44) of PRDL frame `k`: `(k·44 + i) mod 1024`.
pub fn data_word(k: usize, i: usize) -> u32 {
    ((k * 44 + i) % 1024) as u32
}

/// A PRDL PCM stream of `frames` frames (46 words of 10 bits, most significant bit first, two
/// sync words then 44 data words), written bit by bit here. Frames in `lost` are replaced by zero
/// bits (a dropout); in each frame of `slips` one bit is dropped in the middle of its data words
/// (a bit slip: the rest of the stream arrives one bit early).
pub fn pcm(frames: usize, lost: &[usize], slips: &[usize]) -> Vec<u8> {
    let mut bits: Vec<bool> = Vec::with_capacity(frames * 460);
    for k in 0..frames {
        let start = bits.len();
        let words: Vec<u32> = SYNC
            .iter()
            .copied()
            .chain((0..44).map(|i| data_word(k, i)))
            .collect();
        for w in words {
            for b in (0..10).rev() {
                bits.push(!lost.contains(&k) && (w >> b) & 1 == 1);
            }
        }
        if slips.contains(&k) {
            bits.remove(start + 230);
        }
    }
    let mut out = vec![0u8; bits.len().div_ceil(8)];
    for (i, &b) in bits.iter().enumerate() {
        if b {
            out[i / 8] |= 0x80 >> (i % 8);
        }
    }
    out
}

/// A buffer-card tagged-word file (16-bit little-endian words, channel id in the top 6 bits,
/// 10-bit code below) with the channels of the PRDL map, 2, 3 and 7–17, for `scans` scans at
/// 1000 Hz: channel 2 a 1/rev pulse at 4 Hz, channel 3 a ramp restarting at every pulse, the
/// others a constant code.
pub fn tagged(scans: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(scans * 13 * 2);
    for k in 0..scans {
        let phase = (k % 250) as u16;
        for c in [2u16, 3].into_iter().chain(7..=17) {
            let code = match c {
                2 if phase < 10 => 1000,
                2 => 0,
                3 => phase * 4,
                _ => 512,
            };
            out.extend_from_slice(&((c << 10) | code).to_le_bytes());
        }
    }
    out
}

/// `fixture` with every occurrence of `from` replaced by `to`.
pub fn replaced(fixture: &str, from: &str, to: &str) -> String {
    let t = read_text(fixture);
    assert!(t.contains(from), "fixture {fixture} has no {from:?}");
    t.replace(from, to)
}

/// The first `n` bytes of a fixture.
pub fn head(fixture: &str, n: usize) -> Vec<u8> {
    let b = read(fixture);
    b[..n.min(b.len())].to_vec()
}

/// A Parquet file whose footer claims `rows` rows instead of its real row count `real` (every
/// `num_rows` field of the file metadata and row groups rewritten, the footer length fixed).
pub fn parquet_lying_rows(fixture: &str, real: u64, rows: u64) -> Vec<u8> {
    let b = read(fixture);
    let n = b.len();
    assert_eq!(&b[n - 4..], b"PAR1", "{fixture} is not Parquet");
    let len = u32::from_le_bytes(b[n - 8..n - 4].try_into().unwrap()) as usize;
    let footer = &b[n - 8 - len..n - 8];
    let varint = |v: u64| {
        let mut z = v << 1; // zigzag of a non-negative i64
        let mut out = Vec::new();
        loop {
            let byte = (z & 0x7f) as u8;
            z >>= 7;
            if z == 0 {
                out.push(byte);
                break;
            }
            out.push(byte | 0x80);
        }
        out
    };
    // Compact protocol: field header 0x16 is "field id + 1, type i64".
    let mut from = vec![0x16];
    from.extend(varint(real));
    let mut to = vec![0x16];
    to.extend(varint(rows));
    let mut new_footer = Vec::with_capacity(footer.len() + 16);
    let mut i = 0;
    let mut hits = 0;
    while i < footer.len() {
        if footer[i..].starts_with(&from) {
            new_footer.extend_from_slice(&to);
            i += from.len();
            hits += 1;
        } else {
            new_footer.push(footer[i]);
            i += 1;
        }
    }
    assert!(hits > 0, "no num_rows field found in {fixture}'s footer");
    let mut out = b[..n - 8 - len].to_vec();
    out.extend_from_slice(&new_footer);
    out.extend_from_slice(&(new_footer.len() as u32).to_le_bytes());
    out.extend_from_slice(b"PAR1");
    out
}

/// `n` pseudo-random bytes.
pub fn random_bytes(n: usize, seed: u64) -> Vec<u8> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 56) as u8
        })
        .collect()
}
