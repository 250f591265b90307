//! The summary of a decoded PCM stream as it is reported and stored (docs/model.md §8.1): the
//! synchroniser's [`SyncSummary`] with each lost span's time, and the "mostly lost" check.

use super::sync::SyncSummary;

/// One run of lost frames in the decoding summary.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LostSpanReport {
    /// Index of the first lost frame.
    pub first_frame: u64,
    /// Frames lost.
    pub count: u64,
    /// Where the first lost frame should have begun, bits from the start of the stream.
    pub bit_position: u64,
    /// Time of the first lost frame, s (`first_frame / frame_rate`).
    pub time_s: f64,
}

/// The decoding summary printed by `daq decode --json` and stored as the output's
/// `rotorstate.daq.summary` metadata (docs/model.md §8.1): lost spans with their first frame,
/// count, bit position and time (s). Serialised straight from this struct.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DecodeReport {
    /// Bits of the raw stream.
    pub bits: u64,
    /// Frames decoded.
    pub frames: u64,
    /// Frame periods with no frame.
    pub lost_frames: u64,
    /// Runs of lost frames.
    pub gaps: u64,
    /// The runs listed (the synchroniser's list, or the first at most a given number (`rotorstate_io::decode::METADATA_SPANS` in a file's metadata) of it).
    pub lost: Vec<LostSpanReport>,
    /// Spans listed in `lost`.
    pub lost_listed: usize,
    /// Losses of lock.
    pub lock_losses: u64,
    /// Bits of sync words that differed from the pattern.
    pub sync_bit_errors: u64,
    /// Sync candidates rejected by the lock check.
    pub rejected_candidates: u64,
    /// Bits before the first frame (none when no frame was locked).
    pub leading_bits: Option<u64>,
    /// Bits after the last frame.
    pub trailing_bits: u64,
    /// Data words per frame.
    pub data_words_per_frame: usize,
    /// Frames per second.
    pub frame_rate_hz: f64,
}

impl DecodeReport {
    /// The report of a synchroniser's summary at `frame_rate` frames/s.
    pub fn new(summary: &SyncSummary, frame_rate: f64, data_words: usize) -> Self {
        DecodeReport {
            bits: summary.bits,
            frames: summary.frames,
            lost_frames: summary.lost_frames,
            gaps: summary.gaps,
            lost: summary
                .lost
                .iter()
                .map(|l| LostSpanReport {
                    first_frame: l.first_index,
                    count: l.count,
                    bit_position: l.bit_position,
                    time_s: l.first_index as f64 / frame_rate,
                })
                .collect(),
            lost_listed: summary.lost.len(),
            lock_losses: summary.lock_losses,
            sync_bit_errors: summary.sync_bit_errors,
            rejected_candidates: summary.rejected_candidates,
            leading_bits: summary.leading_bits,
            trailing_bits: summary.trailing_bits,
            data_words_per_frame: data_words,
            frame_rate_hz: frame_rate,
        }
    }
}

/// Whether most frame periods of a decoded stream were lost: `lost_frames > (frames +
/// lost_frames) / 2` (the decoded data is then mostly gaps).
pub fn mostly_lost(frames: u64, lost_frames: u64) -> bool {
    let periods = frames + lost_frames;
    periods > 0 && lost_frames * 2 > periods
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::daq::LostSpan;

    /// A hand-made summary: one span of 3 frames lost from frame 10 at 1000 frames/s is at
    /// 10 ms; 3 lost of 5 periods is mostly lost, 2 of 5 is not.
    #[test]
    fn a_lost_span_is_timed_by_the_frame_rate_and_mostly_lost_is_a_majority() {
        let mut s = SyncSummary {
            frames: 2,
            lost_frames: 3,
            gaps: 1,
            lost: vec![LostSpan {
                first_index: 10,
                count: 3,
                bit_position: 4600,
            }],
            ..SyncSummary::default()
        };
        let r = DecodeReport::new(&s, 1000.0, 44);
        assert_eq!(r.lost[0].time_s.to_bits(), 0.01f64.to_bits());
        assert_eq!((r.lost_listed, r.data_words_per_frame), (1, 44));
        assert!(mostly_lost(s.frames, s.lost_frames));
        s.frames = 3;
        s.lost_frames = 2;
        assert!(!mostly_lost(s.frames, s.lost_frames));
        assert!(!mostly_lost(0, 0));
    }
}
