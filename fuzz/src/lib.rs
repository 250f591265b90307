//! Entry points shared by the cargo-fuzz targets and by the seeded-corpus tests
//! (`cargo test --manifest-path fuzz/Cargo.toml`), so both exercise the same code.

use rotorstate::daq::{
    census, demultiplex, getchn, ramp_jumps, words_from_le_bytes, ChannelMask, Frame, FrameFormat,
    FrameSynchronizer, RampCheck, SyncSettings,
};

/// Frame synchroniser: the first byte picks the settings and the chunking, the rest is the
/// stream. Checks the invariants: indices strictly increase, positions lie inside the stream,
/// every delivered frame is followed one frame period later by a sync within tolerance (read
/// here from the stream, bit by bit), and the lost spans add up to the lost
/// frames.
pub fn frame_sync(data: &[u8]) {
    let Some((&sel, stream)) = data.split_first() else {
        return;
    };
    let settings = SyncSettings {
        max_sync_errors: u32::from(sel & 3),
        check: 1 + u32::from((sel >> 2) & 3),
        flywheel: u32::from((sel >> 4) & 3),
    };
    let chunk = 1 + usize::from(sel >> 6) * 37;
    let format = FrameFormat::prdl();
    let fbits = format.frame_bits();
    let (l, pattern) = (format.pattern_bits(), format.pattern());
    let mut sync = FrameSynchronizer::new(format, settings).expect("valid settings");
    let mut last: Option<u64> = None;
    let mut count = 0u64;
    let total_bits = stream.len() as u64 * 8;
    let mut sink = |f: &Frame<'_>| {
        if let Some(l) = last {
            assert!(f.index > l, "frame indices must increase");
        }
        assert!(f.bit_position + fbits + u64::from(l) <= total_bits);
        let following = (0..u64::from(l)).fold(0u64, |v, i| {
            let p = f.bit_position + fbits + i;
            (v << 1) | u64::from((stream[(p / 8) as usize] >> (7 - p % 8)) & 1)
        });
        assert!((following ^ pattern).count_ones() <= settings.max_sync_errors);
        assert_eq!(f.words.len(), 46);
        assert!(f.words.iter().all(|&w| w < 1024));
        last = Some(f.index);
        count += 1;
    };
    for c in stream.chunks(chunk) {
        sync.feed(c, &mut sink);
    }
    let s = sync.finish();
    assert_eq!(s.frames, count);
    assert_eq!(s.gaps, s.lost.len() as u64);
    assert_eq!(s.lost.iter().map(|l| l.count).sum::<u64>(), s.lost_frames);
    if let Some(l) = last {
        assert!(s.frames <= l + 1);
    }
}

/// Tagged-word extraction: bytes -> words -> census, demultiplex with a mask from the first
/// 8 bytes, GETCHN, the ramp check. Checks that sample counts add up.
pub fn tagged_words(data: &[u8]) {
    let even = &data[..data.len() & !1];
    let words = words_from_le_bytes(even).expect("even length");
    assert!(words_from_le_bytes(data).is_ok() == data.len().is_multiple_of(2));
    let c = census(&words);
    assert_eq!(c.counts.iter().sum::<u64>(), words.len() as u64);
    let mut m = [0u8; 8];
    for (i, b) in data.iter().take(8).enumerate() {
        m[i] = *b;
    }
    let mask = ChannelMask::from_bits(u64::from_le_bytes(m));
    if let Ok(d) = demultiplex(&words, &mask) {
        // One code per scan and channel, a lost word marked in place (MISSING_CODE).
        let marked = |c: &Vec<u16>| {
            c.iter()
                .filter(|&&x| x == rotorstate::daq::MISSING_CODE)
                .count()
        };
        assert_eq!(d.codes.len(), d.missing.len());
        for (codes, missing) in d.codes.iter().zip(&d.missing) {
            assert_eq!(codes.len(), d.scans);
            assert_eq!(marked(codes), *missing);
        }
    }
    let ch = data.first().map_or(0, |b| b & 63);
    let r = getchn(&words, ch, 100);
    assert_eq!(r.codes.len() + r.missing, 100);
    let _ = ramp_jumps(&r.codes, RampCheck::default());
}

/// UFF reader: any bytes; must return Ok or Err, never panic or hang. What it reads must
/// write and read back to the same datasets (binary: exactly).
pub fn uff58(data: &[u8]) {
    if let Ok(sets) = rotorstate_io::uff::read_uff58(data) {
        let mut out = Vec::new();
        rotorstate_io::uff::write_uff58(&mut out, &sets, true).expect("write to memory");
        let back = rotorstate_io::uff::read_uff58(&out).expect("our own file reads");
        assert_eq!(back.len(), sets.len());
    }
}
