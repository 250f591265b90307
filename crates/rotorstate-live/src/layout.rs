//! The binary layouts of the live service (docs/live.md, "Layouts"): the **scan datagram** a
//! rig sends (one per sample: sequence number, time, azimuth, every blade's accelerations) and
//! the **control datagram** the service publishes (one per scan: every blade's modal positions
//! and velocities). Both little-endian, fields packed with no padding.
//!
//! Decoding is total: any byte string gives a scan or a typed [`DecodeError`], never a panic.

use thiserror::Error;

/// First four bytes of a scan datagram.
pub const SCAN_MAGIC: [u8; 4] = *b"RSSC";
/// First four bytes of a control datagram.
pub const CONTROL_MAGIC: [u8; 4] = *b"RSCT";
/// Layout version of both datagrams.
pub const VERSION: u16 = 1;
/// Bytes of a scan datagram before the accelerations.
pub const SCAN_HEADER: usize = 36;
/// Bytes of a control datagram before the validity bytes.
pub const CONTROL_HEADER: usize = 44;
/// Scan flag bit 0: the azimuth field holds the level of a 1/rev pulse channel instead of ψ.
pub const FLAG_PULSE: u16 = 1;
/// Largest UDP payload (IPv4), bytes: a layout that would not fit is refused.
pub const MAX_DATAGRAM: usize = 65_507;

/// Why a datagram is not a scan.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum DecodeError {
    /// Shorter than its header or than the header says.
    #[error("truncated datagram: {found} bytes, expected {expected}")]
    Truncated {
        /// Bytes received.
        found: usize,
        /// Bytes needed.
        expected: usize,
    },
    /// Longer than the header says.
    #[error("datagram of {found} bytes, expected {expected}")]
    TooLong {
        /// Bytes received.
        found: usize,
        /// Bytes the header gives.
        expected: usize,
    },
    /// Not a scan datagram.
    #[error("bad magic {found:02x?}, expected {expected:02x?}")]
    Magic {
        /// The first four bytes.
        found: [u8; 4],
        /// The magic expected.
        expected: [u8; 4],
    },
    /// Another layout version.
    #[error("layout version {found}, expected {VERSION}")]
    Version {
        /// Version received.
        found: u16,
    },
    /// The blade or sensor counts are not the configuration's.
    #[error(
        "{blades} blades × {sensors} sensors, expected {expected_blades} × {expected_sensors}"
    )]
    Counts {
        /// Blades in the datagram.
        blades: u16,
        /// Sensors in the datagram.
        sensors: u16,
        /// Blades configured.
        expected_blades: usize,
        /// Sensors configured.
        expected_sensors: usize,
    },
    /// Flags this service does not handle: unknown bits, or bit 0 (the 1/rev pulse channel)
    /// where the azimuth is required.
    #[error("flags {0:#06x} not supported (only bit 0, the 1/rev pulse channel, is defined)")]
    Flags(u16),
}

impl DecodeError {
    /// A short name of the kind, for counters (`truncated`, `too_long`, `magic`, `version`,
    /// `counts`, `flags`).
    pub fn kind(&self) -> &'static str {
        match self {
            DecodeError::Truncated { .. } => "truncated",
            DecodeError::TooLong { .. } => "too_long",
            DecodeError::Magic { .. } => "magic",
            DecodeError::Version { .. } => "version",
            DecodeError::Counts { .. } => "counts",
            DecodeError::Flags(_) => "flags",
        }
    }
}

/// The header of one scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanHeader {
    /// Sequence number (increases by one per scan).
    pub seq: u64,
    /// Sample time, s.
    pub time: f64,
    /// Azimuth ψ of the reference blade (blade 1), rad.
    pub azimuth: f64,
}

/// Bytes of a scan of `blades` × `sensors`.
pub fn scan_len(blades: usize, sensors: usize) -> usize {
    SCAN_HEADER + 8 * blades * sensors
}

/// Bytes of a control datagram of `blades` × `modes`.
pub fn control_len(blades: usize, modes: usize) -> usize {
    CONTROL_HEADER + blades + 16 * blades * modes
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    let mut x = [0u8; 8];
    x.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(x)
}

fn f64_at(b: &[u8], at: usize) -> f64 {
    f64::from_bits(u64_at(b, at))
}

/// Check the magic, version and length of a datagram whose layout has `header` bytes and a
/// total of `len(count fields)` bytes.
fn check_frame(bytes: &[u8], magic: [u8; 4], header: usize) -> Result<(), DecodeError> {
    if bytes.len() < header {
        return Err(DecodeError::Truncated {
            found: bytes.len(),
            expected: header,
        });
    }
    let found = [bytes[0], bytes[1], bytes[2], bytes[3]];
    if found != magic {
        return Err(DecodeError::Magic {
            found,
            expected: magic,
        });
    }
    let version = u16_at(bytes, 4);
    if version != VERSION {
        return Err(DecodeError::Version { found: version });
    }
    Ok(())
}

fn check_len(found: usize, expected: usize) -> Result<(), DecodeError> {
    match found.cmp(&expected) {
        std::cmp::Ordering::Less => Err(DecodeError::Truncated { found, expected }),
        std::cmp::Ordering::Greater => Err(DecodeError::TooLong { found, expected }),
        std::cmp::Ordering::Equal => Ok(()),
    }
}

/// Decode a scan of `blades` × `sensors` from `bytes`, writing the accelerations (m/s²,
/// `[blade][sensor]` row-major) into `accelerations` (which must hold `blades × sensors`
/// values; a shorter one gives [`DecodeError::Counts`]). The azimuth field must be the azimuth:
/// a scan with [`FLAG_PULSE`] is refused as [`DecodeError::Flags`] (see
/// [`decode_scan_flagged`]). Allocates nothing.
pub fn decode_scan(
    bytes: &[u8],
    blades: usize,
    sensors: usize,
    accelerations: &mut [f64],
) -> Result<ScanHeader, DecodeError> {
    match decode_scan_flagged(bytes, blades, sensors, accelerations)? {
        (head, 0) => Ok(head),
        (_, flags) => Err(DecodeError::Flags(flags)),
    }
}

/// As [`decode_scan`], but a scan with flag [`FLAG_PULSE`] is accepted too: the flags are
/// returned with the header (0 or [`FLAG_PULSE`]; then [`ScanHeader::azimuth`] holds the
/// 1/rev pulse level, V). Other bits give [`DecodeError::Flags`]. Allocates nothing.
pub fn decode_scan_flagged(
    bytes: &[u8],
    blades: usize,
    sensors: usize,
    accelerations: &mut [f64],
) -> Result<(ScanHeader, u16), DecodeError> {
    check_frame(bytes, SCAN_MAGIC, SCAN_HEADER)?;
    let flags = u16_at(bytes, 6);
    let (b, s) = (u16_at(bytes, 32), u16_at(bytes, 34));
    if usize::from(b) != blades
        || usize::from(s) != sensors
        || accelerations.len() != blades * sensors
    {
        return Err(DecodeError::Counts {
            blades: b,
            sensors: s,
            expected_blades: blades,
            expected_sensors: sensors,
        });
    }
    check_len(bytes.len(), scan_len(blades, sensors))?;
    if flags & !FLAG_PULSE != 0 {
        return Err(DecodeError::Flags(flags));
    }
    for (i, a) in accelerations.iter_mut().enumerate() {
        *a = f64_at(bytes, SCAN_HEADER + 8 * i);
    }
    let head = ScanHeader {
        seq: u64_at(bytes, 8),
        time: f64_at(bytes, 16),
        azimuth: f64_at(bytes, 24),
    };
    Ok((head, flags))
}

/// Set the flags of an encoded scan (`out` from [`encode_scan`]): [`FLAG_PULSE`] marks its
/// azimuth field as the 1/rev pulse level, V.
///
/// # Panics
/// If `out` is shorter than a scan header.
pub fn set_scan_flags(out: &mut [u8], flags: u16) {
    assert!(out.len() >= SCAN_HEADER, "an encoded scan");
    out[6..8].copy_from_slice(&flags.to_le_bytes());
}

/// Encode a scan into `out` (cleared first): `accelerations` are `blades × sensors` values
/// `[blade][sensor]`, m/s².
///
/// # Panics
/// If `accelerations` does not hold `blades × sensors` values or a count exceeds `u16`.
pub fn encode_scan(
    out: &mut Vec<u8>,
    head: &ScanHeader,
    blades: usize,
    sensors: usize,
    accelerations: &[f64],
) {
    assert_eq!(accelerations.len(), blades * sensors, "blades × sensors");
    out.clear();
    out.extend_from_slice(&SCAN_MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&head.seq.to_le_bytes());
    out.extend_from_slice(&head.time.to_le_bytes());
    out.extend_from_slice(&head.azimuth.to_le_bytes());
    out.extend_from_slice(&u16::try_from(blades).expect("blades ≤ 65535").to_le_bytes());
    out.extend_from_slice(
        &u16::try_from(sensors)
            .expect("sensors ≤ 65535")
            .to_le_bytes(),
    );
    for a in accelerations {
        out.extend_from_slice(&a.to_le_bytes());
    }
}

/// One control datagram, decoded (by a subscriber; the service encodes with
/// [`ControlEncoder`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Control {
    /// Sequence number of the scan.
    pub seq: u64,
    /// Its time, s.
    pub time: f64,
    /// Its azimuth, rad.
    pub azimuth: f64,
    /// Rotor speed, rad/s (from the azimuth of successive scans; NaN until two are seen).
    pub rotor_speed: f64,
    /// Blades B.
    pub blades: usize,
    /// Modes K.
    pub modes: usize,
    /// Validity per blade.
    pub valid: Vec<bool>,
    /// `position[b][j]`: blade b+1's modal position q̂_{j+1} (dimensionless).
    pub position: Vec<Vec<f64>>,
    /// `velocity[b][j]`, 1/s.
    pub velocity: Vec<Vec<f64>>,
}

/// Decode a control datagram (what a controller does; also the tests').
pub fn decode_control(bytes: &[u8]) -> Result<Control, DecodeError> {
    check_frame(bytes, CONTROL_MAGIC, CONTROL_HEADER)?;
    let flags = u16_at(bytes, 6);
    if flags != 0 {
        return Err(DecodeError::Flags(flags));
    }
    let blades = usize::from(u16_at(bytes, 40));
    let modes = usize::from(u16_at(bytes, 42));
    check_len(bytes.len(), control_len(blades, modes))?;
    let valid = bytes[CONTROL_HEADER..CONTROL_HEADER + blades]
        .iter()
        .map(|&v| v != 0)
        .collect();
    let at = |b: usize, j: usize, v: usize| {
        f64_at(
            bytes,
            CONTROL_HEADER + blades + 8 * (b * 2 * modes + v * modes + j),
        )
    };
    let rows = |v| {
        (0..blades)
            .map(|b| (0..modes).map(|j| at(b, j, v)).collect())
            .collect()
    };
    Ok(Control {
        seq: u64_at(bytes, 8),
        time: f64_at(bytes, 16),
        azimuth: f64_at(bytes, 24),
        rotor_speed: f64_at(bytes, 32),
        blades,
        modes,
        valid,
        position: rows(0),
        velocity: rows(1),
    })
}

/// Writes control datagrams into a buffer allocated once.
#[derive(Debug, Clone)]
pub struct ControlEncoder {
    buf: Vec<u8>,
    blades: usize,
    modes: usize,
}

impl ControlEncoder {
    /// An encoder for `blades` × `modes` (each at most 65535).
    pub fn new(blades: usize, modes: usize) -> Self {
        let mut buf = vec![0u8; control_len(blades, modes)];
        buf[..4].copy_from_slice(&CONTROL_MAGIC);
        buf[4..6].copy_from_slice(&VERSION.to_le_bytes());
        buf[40..42].copy_from_slice(&(blades as u16).to_le_bytes());
        buf[42..44].copy_from_slice(&(modes as u16).to_le_bytes());
        ControlEncoder { buf, blades, modes }
    }

    /// Write the header of one datagram: sequence number, time (s), azimuth (rad), rotor speed
    /// (rad/s).
    pub fn header(&mut self, head: &ScanHeader, rotor_speed: f64) {
        self.buf[8..16].copy_from_slice(&head.seq.to_le_bytes());
        self.buf[16..24].copy_from_slice(&head.time.to_le_bytes());
        self.buf[24..32].copy_from_slice(&head.azimuth.to_le_bytes());
        self.buf[32..40].copy_from_slice(&rotor_speed.to_le_bytes());
    }

    /// Write blade `b`'s (from 0) validity, K positions and K velocities (1/s).
    ///
    /// # Panics
    /// If `b` is out of range or the slices do not hold K values.
    pub fn blade(&mut self, b: usize, valid: bool, position: &[f64], velocity: &[f64]) {
        let k = self.modes;
        assert!(b < self.blades && position.len() == k && velocity.len() == k);
        self.buf[CONTROL_HEADER + b] = u8::from(valid);
        let base = CONTROL_HEADER + self.blades + 16 * k * b;
        for (j, v) in position.iter().chain(velocity).enumerate() {
            self.buf[base + 8 * j..base + 8 * j + 8].copy_from_slice(&v.to_le_bytes());
        }
    }

    /// The datagram.
    pub fn bytes(&self) -> &[u8] {
        &self.buf
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn scan(seq: u64) -> (Vec<u8>, Vec<f64>) {
        let acc: Vec<f64> = (0..6).map(|i| i as f64 * 0.5 - 1.0).collect();
        let head = ScanHeader {
            seq,
            time: 0.25,
            azimuth: 1.5,
        };
        let mut out = Vec::new();
        encode_scan(&mut out, &head, 3, 2, &acc);
        (out, acc)
    }

    #[test]
    fn a_scan_is_laid_out_as_the_table_says() {
        let (bytes, acc) = scan(7);
        assert_eq!(bytes.len(), scan_len(3, 2));
        assert_eq!(&bytes[..4], b"RSSC");
        assert_eq!(bytes[4..6], [1, 0]);
        assert_eq!(bytes[8..16], 7u64.to_le_bytes());
        assert_eq!(bytes[16..24], 0.25f64.to_le_bytes());
        assert_eq!(bytes[24..32], 1.5f64.to_le_bytes());
        assert_eq!(bytes[32..36], [3, 0, 2, 0]);
        assert_eq!(bytes[36 + 8..44 + 8], acc[1].to_le_bytes());
        let mut back = [0.0; 6];
        let h = decode_scan(&bytes, 3, 2, &mut back).unwrap();
        assert_eq!((h.seq, back.to_vec()), (7, acc));
    }

    #[test]
    fn every_malformed_kind_is_typed() {
        let (bytes, _) = scan(1);
        let mut a = [0.0; 6];
        let e = |b: &[u8]| decode_scan(b, 3, 2, &mut [0.0; 6]).unwrap_err().kind();
        assert_eq!(e(&bytes[..10]), "truncated");
        assert_eq!(e(&bytes[..bytes.len() - 1]), "truncated");
        let mut long = bytes.clone();
        long.push(0);
        assert_eq!(e(&long), "too_long");
        let mut m = bytes.clone();
        m[0] = b'X';
        assert_eq!(e(&m), "magic");
        let mut v = bytes.clone();
        v[4] = 2;
        assert_eq!(e(&v), "version");
        let mut f = bytes.clone();
        f[6] = 1;
        assert_eq!(e(&f), "flags");
        assert_eq!(
            decode_scan(&bytes, 2, 3, &mut a).unwrap_err().kind(),
            "counts"
        );
        assert!(decode_scan(&bytes, 3, 2, &mut a).is_ok());
        // The pulse flag: refused where the azimuth is needed, accepted by the flagged decoder
        // (the same fields); any other bit refused by both.
        let mut p = bytes.clone();
        set_scan_flags(&mut p, FLAG_PULSE);
        let (ph, pf) = decode_scan_flagged(&p, 3, 2, &mut a).unwrap();
        assert_eq!(
            (ph, pf),
            (decode_scan(&bytes, 3, 2, &mut a).unwrap(), FLAG_PULSE)
        );
        set_scan_flags(&mut p, FLAG_PULSE | 2);
        assert_eq!(
            decode_scan_flagged(&p, 3, 2, &mut a).unwrap_err().kind(),
            "flags"
        );
    }

    #[test]
    fn a_control_datagram_round_trips() {
        let mut enc = ControlEncoder::new(2, 3);
        let head = ScanHeader {
            seq: 42,
            time: 1.0,
            azimuth: 0.5,
        };
        enc.header(&head, 27.0);
        enc.blade(0, true, &[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]);
        enc.blade(1, false, &[-1.0, -2.0, -3.0], &[-4.0, -5.0, -6.0]);
        let c = decode_control(enc.bytes()).unwrap();
        assert_eq!(enc.bytes().len(), 44 + 2 + 96);
        assert_eq!((c.seq, c.blades, c.modes), (42, 2, 3));
        assert_eq!(c.valid, vec![true, false]);
        assert_eq!(c.position[1], vec![-1.0, -2.0, -3.0]);
        assert_eq!(c.velocity[0], vec![4.0, 5.0, 6.0]);
        assert_eq!(c.rotor_speed.to_bits(), 27.0f64.to_bits());
    }

    proptest! {
        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
            let mut a = [0.0; 6];
            let _ = decode_scan(&bytes, 3, 2, &mut a);
            let _ = decode_control(&bytes);
        }

        #[test]
        fn a_corrupted_valid_scan_never_panics(pos in 0usize..84, byte in any::<u8>(), cut in 0usize..90) {
            let (mut bytes, _) = scan(3);
            bytes[pos] = byte;
            bytes.truncate(cut.max(1));
            let mut a = [0.0; 6];
            let _ = decode_scan(&bytes, 3, 2, &mut a);
            let mut header = bytes.clone();
            let m = 4.min(header.len());
            header[..m].copy_from_slice(&CONTROL_MAGIC[..m]);
            let _ = decode_control(&header);
        }
    }
}
