//! The lab data path (docs/model.md §8, thesis ch. 2 and §4.1): PCM frame synchronisation,
//! the buffer card's tagged words and channel extraction, the channel map, the channels
//! pipeline (tagged words or PCM frames → a Record in engineering units, [`ChannelsSpec`]),
//! recordings synthesised from a Record, the live pieces (a [`ScanDecoder`] of byte chunks into
//! calibrated scans, a [`PulseTracker`] giving the azimuth and rotor speed at every sample),
//! and the sting-balance calibration. No file I/O:
//! everything works on byte slices, word slices and iterators;
//! `rotorstate-io` reads the files.
//!
//! ```
//! use rotorstate::daq::{decode_all, BitWriter, FrameFormat, SyncSettings};
//!
//! let format = FrameFormat::prdl();
//! let mut w = BitWriter::new();
//! for k in 0..10u32 {
//!     let data: Vec<u32> = (0..44).map(|i| (k * 44 + i) % 1024).collect();
//!     format.encode_frame(&format.frame_with_data(&data), &mut w);
//! }
//! let (frames, summary) = decode_all(&format, SyncSettings::default(), &w.into_bytes()).unwrap();
//! // The last frame has no sync after it to confirm it: it is counted lost, not delivered.
//! assert_eq!(summary.frames, 9);
//! assert_eq!(summary.lost_frames, 1);
//! assert_eq!(frames.frame(3)[2], 3 * 44);
//! ```

mod azimuth_rows;
mod balance;
mod channel_map;
mod channels;
mod error;
mod format;
mod pulse_azimuth;
mod recording;
mod report;
mod scan_stream;
mod signals;
mod sync;
mod synthetic;
mod tagged;

pub use azimuth_rows::MAX_PENDING_VALUES;
pub use balance::{
    calibrate, calibrate_with_missing_channel, load_cases, residuals, BalanceCalibration, LoadCase,
    PartialCalibration, BALANCE_COMPONENTS,
};
pub use channel_map::{
    Channel, ChannelConfig, ChannelMap, ChannelMapConfig, ChannelRole, PRDL_CHANNEL_MAP,
    RIG_SECTIONS,
};
pub use channels::{
    channels_of_pcm, channels_of_words, CarriageSummary, ChannelCount, ChannelsError,
    ChannelsReport, ChannelsRun, ChannelsSink, ChannelsSpec, ChannelsWarning, FrameFeed,
    LostTelemetry, RecordCollector, Survey, TelemetryGap, BLOCK_ROWS, PCM_FIRST_CHANNEL,
};
pub use error::DaqError;
pub use format::{
    BitOrder, BitWriter, FrameFormat, FrameFormatConfig, MAX_SYNC_BITS, MAX_WORDS_PER_FRAME,
    MAX_WORD_BITS, PRDL_SYNC,
};
pub use pulse_azimuth::{AzimuthSample, PulseTracker, PulseTrackerSpec, TrackState};
pub use recording::{
    pcm_recording, recording_bytes, synthesise_frames, tagged_recording, RecordingKind,
    SynthesisReport, PULSE_CODES, RAMP_STEP,
};
pub use report::{mostly_lost, DecodeReport, LostSpanReport};
pub use scan_stream::{Scan, ScanDecoder, StreamCounts};
pub use signals::{
    carriage_speed, ramp_jumps, CarriageSpeed, CarriageTracker, PulseDetector, RampCheck, RampJump,
    RampReport, RampStats, RampTracker, MAX_LISTED_JUMPS, POSITION_PULSE_SPACING,
};
pub use sync::{
    decode_all, Frame, FrameCollector, FrameSink, FrameSynchronizer, LockEvent, LostSpan,
    SyncSettings, SyncState, SyncSummary, MAX_CHECK_OR_FLYWHEEL, MAX_RECORDED_EVENTS,
};
pub use synthetic::{
    synthetic_tagged_card, synthetic_tagged_scan, RecordingTruth, SyntheticRecording,
};
pub use tagged::{
    census, channel_of, code_of, code_to_volts, demultiplex, getchn, tag, volts_per_code,
    word_to_volts, words_from_le_bytes, words_to_le_bytes, BufferCard, ChannelCensus, ChannelMask,
    ChannelRecord, Demux, DemuxCounts, MaskError, RecordStatus, ScanDemux, UnexpectedWord,
    CHANNEL_BITS, MAX_CHANNEL, MISSING_CODE, VALUE_BITS, VOLTS_PER_CODE,
};

#[cfg(test)]
mod tests;
