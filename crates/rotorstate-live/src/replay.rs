//! `rotorstate replay`: a record's rows sent as scan datagrams at the record's pace times a
//! speed factor, with optional faults (docs/live.md, "Replay and faults").

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rotorstate::record::{Column, Record};

use crate::layout::{encode_scan, set_scan_flags, ScanHeader, FLAG_PULSE};

/// The high level of the 1/rev pulse [`Scans::with_pulse_level`] sends, V.
pub const PULSE_HIGH_V: f64 = 5.0;

/// The 1/rev pulse level at azimuth `psi` (rad) that [`Scans::with_pulse_level`] sends, V: a
/// linear rise from 0 to [`PULSE_HIGH_V`] over the first quarter revolution after each 2πn,
/// high up to half a revolution, 0 V after. The 2.5 V crossing is at `ψ = 2πn + π/4`; between
/// two samples on the ramp (a rotor turning less than π/4 per sample) the linear interpolation
/// of a pulse tracker finds it exactly.
pub fn pulse_level(psi: f64) -> f64 {
    let w = psi.rem_euclid(std::f64::consts::TAU);
    if w < std::f64::consts::PI {
        PULSE_HIGH_V * (w / std::f64::consts::FRAC_PI_2).min(1.0)
    } else {
        0.0
    }
}

/// The scans of a record: `time_s`, `azimuth_rad` and every `b{k}_acc{i}_mps2`.
#[derive(Debug, Clone)]
pub struct Scans {
    /// Blades B.
    pub blades: usize,
    /// Sensors per blade S.
    pub sensors: usize,
    /// Time of each row, s.
    pub time: Vec<f64>,
    /// Azimuth of each row, rad.
    pub azimuth: Vec<f64>,
    /// `channels[b * S + i]`: blade b+1's sensor i+1, m/s², one value per row.
    pub channels: Vec<Vec<f64>>,
    /// The scans' flags ([`FLAG_PULSE`]: `azimuth` holds the 1/rev pulse level, V).
    pub flags: u16,
}

impl Scans {
    /// The scans of `record`: blades and sensors counted from its `b{k}_acc{i}_mps2` columns
    /// (blade 1's sensors 1.. then blades 1.. with sensor 1).
    pub fn from_record(record: &Record) -> Result<Self, String> {
        let has = |blade, sensor| {
            record
                .get(&Column::Acceleration { blade, sensor }.name())
                .is_some()
        };
        let sensors = (1..).take_while(|&i| has(1, i)).count();
        let blades = (1..).take_while(|&b| has(b, 1)).count();
        if blades == 0 || sensors == 0 {
            return Err("no b1_acc1_mps2 column: expected the accelerations b{k}_acc{i}_mps2 of a simulated record".into());
        }
        let col = |name: String| {
            record
                .get(&name)
                .map(<[f64]>::to_vec)
                .ok_or_else(|| format!("no {name} column"))
        };
        let mut channels = Vec::with_capacity(blades * sensors);
        for blade in 1..=blades {
            for sensor in 1..=sensors {
                channels.push(col(Column::Acceleration { blade, sensor }.name())?);
            }
        }
        Ok(Scans {
            blades,
            sensors,
            time: col(Column::Time.name())?,
            azimuth: col(Column::Azimuth.name())?,
            channels,
            flags: 0,
        })
    }

    /// The same scans sending the 1/rev pulse level ([`pulse_level`] of each row's azimuth, V)
    /// instead of the azimuth, flagged [`FLAG_PULSE`] (docs/live.md, "Pulse-channel scans").
    pub fn with_pulse_level(mut self) -> Self {
        if self.flags & FLAG_PULSE == 0 {
            for a in &mut self.azimuth {
                *a = pulse_level(*a);
            }
            self.flags |= FLAG_PULSE;
        }
        self
    }

    /// Rows.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Encode row `k` with sequence number `seq` into `out` (`acc` is scratch).
    pub fn encode(&self, k: usize, seq: u64, acc: &mut Vec<f64>, out: &mut Vec<u8>) {
        acc.clear();
        acc.extend(self.channels.iter().map(|c| c[k]));
        let head = ScanHeader {
            seq,
            time: self.time[k],
            azimuth: self.azimuth[k],
        };
        encode_scan(out, &head, self.blades, self.sensors, acc);
        if self.flags != 0 {
            set_scan_flags(out, self.flags);
        }
    }
}

/// One fault.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// Rows `at..at + len` are not sent (their sequence numbers are skipped).
    Gap {
        /// First row.
        at: usize,
        /// Rows skipped.
        len: usize,
    },
    /// The sender stops `ms` milliseconds before row `at`, then resumes (no row lost).
    Pause {
        /// Row.
        at: usize,
        /// Milliseconds.
        ms: u64,
    },
    /// Rows `at` and `at + 1` are sent in the opposite order.
    Reorder {
        /// Row.
        at: usize,
    },
    /// Row `at` is sent twice.
    Duplicate {
        /// Row.
        at: usize,
    },
    /// Before row `at`, a truncated copy of it (a seeded length shorter than the scan).
    Truncate {
        /// Row.
        at: usize,
    },
    /// Before row `at`, a datagram of seeded random bytes.
    Garbage {
        /// Row.
        at: usize,
    },
}

/// The faults of `--faults`: comma-separated `gap@ROW+N`, `pause@ROW+MS`, `reorder@ROW`,
/// `duplicate@ROW`, `truncate@ROW`, `garbage@ROW`, `KIND=P` (each row, with probability P, for
/// reorder, duplicate, truncate, garbage and gap with one row), `seed=N`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FaultSpec {
    /// Faults at given rows.
    pub at: Vec<Fault>,
    /// Random faults: kind and probability per row.
    pub random: Vec<(String, f64)>,
    /// Seed of the random faults and garbage bytes.
    pub seed: u64,
}

const KINDS: [&str; 6] = [
    "gap",
    "pause",
    "reorder",
    "duplicate",
    "truncate",
    "garbage",
];

impl std::str::FromStr for FaultSpec {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        let mut spec = FaultSpec::default();
        for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let bad = |why: &str| format!("--faults {item}: {why}");
            if let Some((k, v)) = item.split_once('=') {
                if k == "seed" {
                    spec.seed = v.parse().map_err(|_| bad("seed must be an integer"))?;
                    continue;
                }
                if !KINDS.contains(&k) || k == "pause" {
                    return Err(bad(
                        "expected gap, reorder, duplicate, truncate or garbage=P, or seed=N",
                    ));
                }
                let p: f64 = v.parse().map_err(|_| bad("expected a probability"))?;
                if !(0.0..=1.0).contains(&p) {
                    return Err(bad("the probability must be in [0, 1]"));
                }
                spec.random.push((k.to_string(), p));
                continue;
            }
            let (k, rest) = item
                .split_once('@')
                .ok_or_else(|| bad("expected KIND@ROW[+N], KIND=P or seed=N"))?;
            let (row, n) = rest.split_once('+').unwrap_or((rest, ""));
            let at: usize = row.parse().map_err(|_| bad("the row must be an integer"))?;
            let n: Option<u64> = if n.is_empty() {
                None
            } else {
                Some(n.parse().map_err(|_| bad("+N must be an integer"))?)
            };
            spec.at.push(match (k, n) {
                ("gap", n) => Fault::Gap {
                    at,
                    len: n.unwrap_or(1) as usize,
                },
                ("pause", Some(ms)) => Fault::Pause { at, ms },
                ("pause", None) => return Err(bad("pause needs +MS (milliseconds)")),
                ("reorder", _) => Fault::Reorder { at },
                ("duplicate", _) => Fault::Duplicate { at },
                ("truncate", _) => Fault::Truncate { at },
                ("garbage", _) => Fault::Garbage { at },
                _ => {
                    return Err(bad(
                        "kinds are gap, pause, reorder, duplicate, truncate, garbage",
                    ))
                }
            });
        }
        Ok(spec)
    }
}

impl FaultSpec {
    /// Rows skipped by a gap starting at row `k`.
    fn gap_at(&self, k: usize) -> Option<usize> {
        self.at.iter().find_map(|f| match f {
            Fault::Gap { at, len } if *at == k => Some(*len),
            _ => None,
        })
    }

    /// Milliseconds of a pause before row `k`.
    fn pause_at(&self, k: usize) -> Option<u64> {
        self.at.iter().find_map(|f| match f {
            Fault::Pause { at, ms } if *at == k => Some(*ms),
            _ => None,
        })
    }

    /// Whether a random fault of `kind` strikes this row (one draw per `KIND=P` item).
    fn draw(&self, kind: &str, rng: &mut rand_chacha::ChaCha8Rng) -> bool {
        self.random
            .iter()
            .any(|(k, p)| k == kind && rng.random::<f64>() < *p)
    }
}

/// What a replay sent.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct ReplayReport {
    /// Datagrams sent (faults included).
    pub datagrams: u64,
    /// Scans sent (each sequence number counted once, duplicates not).
    pub scans: u64,
    /// First and last sequence numbers sent.
    pub first_seq: u64,
    /// Last sequence number.
    pub last_seq: u64,
    /// Rows skipped by gaps.
    pub skipped: u64,
    /// Gaps.
    pub gaps: u64,
    /// Pauses.
    pub pauses: u64,
    /// Pairs reordered.
    pub reordered: u64,
    /// Rows sent twice.
    pub duplicated: u64,
    /// Truncated datagrams.
    pub truncated: u64,
    /// Garbage datagrams.
    pub garbage: u64,
    /// Seconds taken.
    pub seconds: f64,
    /// Send errors (the socket refused a datagram).
    pub send_errors: u64,
}

/// Send `scans` to `to` at the pace of their `time_s` times `speed` (0: as fast as possible),
/// sequence numbers from `first_seq` (row k gets `first_seq + k`), with `faults`.
pub fn replay(
    scans: &Scans,
    to: SocketAddr,
    speed: f64,
    faults: &FaultSpec,
    first_seq: u64,
) -> std::io::Result<ReplayReport> {
    let bind: SocketAddr = if to.is_ipv4() { "0.0.0.0:0" } else { "[::]:0" }
        .parse()
        .expect("addr");
    let socket = UdpSocket::bind(bind)?;
    socket.connect(to)?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(faults.seed);
    let mut r = ReplayReport {
        first_seq,
        ..ReplayReport::default()
    };
    let (mut acc, mut buf, mut held) = (Vec::new(), Vec::new(), Vec::new());
    let start = Instant::now();
    let mut paused = Duration::ZERO;
    let t0 = scans.time.first().copied().unwrap_or(0.0);
    let send = |bytes: &[u8], r: &mut ReplayReport| {
        r.datagrams += 1;
        if socket.send(bytes).is_err() {
            r.send_errors += 1;
        }
    };
    let mut k = 0;
    let n = scans.len();
    let mut hold_next = false;
    while k < n {
        let random = |kind: &str, rng: &mut rand_chacha::ChaCha8Rng| faults.draw(kind, rng);
        let at = |f: &dyn Fn(&Fault) -> bool| faults.at.iter().any(f);
        if let Some(len) = faults.gap_at(k) {
            r.gaps += 1;
            r.skipped += len.min(n - k) as u64;
            k += len.max(1);
            continue;
        }
        if random("gap", &mut rng) {
            r.gaps += 1;
            r.skipped += 1;
            k += 1;
            continue;
        }
        if let Some(ms) = faults.pause_at(k) {
            r.pauses += 1;
            std::thread::sleep(Duration::from_millis(ms));
            paused += Duration::from_millis(ms);
        }
        if speed > 0.0 {
            let due = Duration::from_secs_f64(((scans.time[k] - t0) / speed).max(0.0)) + paused;
            wait_until(start + due);
        }
        let seq = first_seq + k as u64;
        scans.encode(k, seq, &mut acc, &mut buf);
        if at(&|f| *f == Fault::Truncate { at: k }) || random("truncate", &mut rng) {
            r.truncated += 1;
            let cut = rng.random_range(0..buf.len());
            send(&buf[..cut], &mut r);
        }
        if at(&|f| *f == Fault::Garbage { at: k }) || random("garbage", &mut rng) {
            r.garbage += 1;
            let len = rng.random_range(1..=buf.len());
            let junk: Vec<u8> = (0..len).map(|_| rng.random()).collect();
            send(&junk, &mut r);
        }
        r.scans += 1;
        r.last_seq = seq;
        if hold_next {
            // The held scan (the previous row) goes after this one.
            send(&buf, &mut r);
            send(&held, &mut r);
            hold_next = false;
        } else if k + 1 < n
            && (at(&|f| *f == Fault::Reorder { at: k }) || random("reorder", &mut rng))
        {
            r.reordered += 1;
            std::mem::swap(&mut held, &mut buf);
            hold_next = true;
        } else {
            send(&buf, &mut r);
        }
        if at(&|f| *f == Fault::Duplicate { at: k }) || random("duplicate", &mut rng) {
            r.duplicated += 1;
            let dup = if hold_next { &held } else { &buf };
            send(dup, &mut r);
        }
        k += 1;
    }
    if hold_next {
        send(&held, &mut r);
    }
    r.seconds = start.elapsed().as_secs_f64();
    Ok(r)
}

/// Sleep until `t`, spinning (yielding) for the last ~200 µs so that fast replays keep time.
fn wait_until(t: Instant) {
    loop {
        let now = Instant::now();
        if now >= t {
            return;
        }
        let left = t - now;
        if left > Duration::from_micros(300) {
            std::thread::sleep(left - Duration::from_micros(200));
        } else {
            std::thread::yield_now();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_are_parsed() {
        let f: FaultSpec = "gap@10+5, pause@20+100, reorder@30,duplicate@31,truncate@40,garbage@41,garbage=0.01,seed=7"
            .parse()
            .unwrap();
        assert_eq!(f.seed, 7);
        assert_eq!(f.at[0], Fault::Gap { at: 10, len: 5 });
        assert_eq!(f.at[1], Fault::Pause { at: 20, ms: 100 });
        assert_eq!(f.random, vec![("garbage".to_string(), 0.01)]);
        for bad in ["gap", "gap@x", "pause@3", "nope@3", "garbage=2", "seed=x"] {
            assert!(bad.parse::<FaultSpec>().is_err(), "{bad}");
        }
    }

    #[test]
    fn the_pulse_level_gives_the_core_tracker_the_true_speed_and_azimuth() {
        use rotorstate::daq::{PulseTracker, PulseTrackerSpec, TrackState};
        let (fs, omega, psi0) = (2000.0, 37.0, 1.0);
        let psi = |k: usize| omega * k as f64 / fs + psi0;
        let mut t = PulseTracker::new(PulseTrackerSpec::new(fs, 2.5)).unwrap();
        let mut first = None;
        for k in 0..3000 {
            let s = t.push(pulse_level(psi(k)));
            if s.pulse && first.is_none() {
                first = Some(k);
            }
            if s.state == TrackState::Locked {
                assert!(
                    (s.speed_rad_s - omega).abs() < 1e-9 * omega,
                    "{}",
                    s.speed_rad_s
                );
                // Pulse 0 at the first 2πn + π/4 crossing after the start (2π + π/4 here).
                let want = psi(k) - std::f64::consts::TAU - std::f64::consts::PI / 4.0;
                assert!((s.psi_rad - want).abs() < 1e-9, "{} {want}", s.psi_rad);
            }
        }
        assert!(t.pulses() == 8 && first.is_some());
        assert!(pulse_level(std::f64::consts::PI * 1.5) == 0.0 && pulse_level(2.0) == PULSE_HIGH_V);
    }
}
