//! Raw telemetry files: a PCM bit stream (as recorded from the bit synchroniser, packed MSB
//! first) decoded in chunks through [`rotorstate::daq::FrameSynchronizer`], and tagged-word
//! files of the PRDL buffer card (16-bit little-endian words). Thin wrappers over the core.

use std::io::Read;
use std::path::Path;

use rotorstate::config::ConfigError;
use rotorstate::daq::{
    words_from_le_bytes, DaqError, FrameFormat, FrameSink, FrameSynchronizer, SyncSettings,
    SyncSummary,
};
use thiserror::Error;

/// A telemetry file that could not be read or decoded.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TelemetryError {
    /// The file could not be read.
    #[error("cannot read {path}: {error}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        error: std::io::Error,
    },
    /// The content is unusable.
    #[error("{path}: {error}")]
    Daq {
        /// The file.
        path: String,
        /// What is wrong.
        error: DaqError,
    },
}

/// Bytes read per chunk when streaming a PCM file.
pub const CHUNK_BYTES: usize = 1 << 20;

/// Decode a raw PCM file in chunks of [`CHUNK_BYTES`]; frames go to `sink`. Returns the summary
/// (frames, lost frames and where, locks).
pub fn decode_pcm_file<S: FrameSink + ?Sized>(
    path: &Path,
    format: &FrameFormat,
    settings: SyncSettings,
    sink: &mut S,
) -> Result<SyncSummary, TelemetryError> {
    let p = || path.display().to_string();
    let mut sync = FrameSynchronizer::new(format.clone(), settings).map_err(|e: ConfigError| {
        TelemetryError::Daq {
            path: p(),
            error: e.into(),
        }
    })?;
    let mut file =
        std::fs::File::open(path).map_err(|error| TelemetryError::Read { path: p(), error })?;
    let mut buf = vec![0u8; CHUNK_BYTES];
    loop {
        let n = file
            .read(&mut buf)
            .map_err(|error| TelemetryError::Read { path: p(), error })?;
        if n == 0 {
            break;
        }
        sync.feed(&buf[..n], sink);
    }
    Ok(sync.finish())
}

/// Read a tagged-word file: 16-bit little-endian words. An odd byte count is refused.
pub fn read_tagged_file(path: &Path) -> Result<Vec<u16>, TelemetryError> {
    let p = || path.display().to_string();
    let bytes = std::fs::read(path).map_err(|error| TelemetryError::Read { path: p(), error })?;
    words_from_le_bytes(&bytes).map_err(|error| TelemetryError::Daq { path: p(), error })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorstate::daq::{BitWriter, FrameCollector};

    #[test]
    fn a_pcm_file_streams_through_the_synchroniser() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.pcm");
        let f = FrameFormat::prdl();
        let mut w = BitWriter::new();
        // 5000 frames = 2.3 MB: more than two chunks.
        for k in 0..5000u32 {
            let data: Vec<u32> = (0..44).map(|i| (k + i) % 1024).collect();
            f.encode_frame(&f.frame_with_data(&data), &mut w);
        }
        std::fs::write(&path, w.into_bytes()).unwrap();
        let mut frames = FrameCollector::new();
        let s = decode_pcm_file(&path, &f, SyncSettings::default(), &mut frames).unwrap();
        assert_eq!((s.frames, s.lost_frames), (5000, 0));
        assert_eq!(frames.frame(4321)[2], 4321 % 1024);
    }

    #[test]
    fn a_truncated_tagged_file_is_refused_with_its_name() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.dat");
        std::fs::write(&path, [1u8, 2, 3, 4, 5]).unwrap();
        let e = read_tagged_file(&path).unwrap_err().to_string();
        assert_eq!(
            e,
            format!("{}: tagged-word record of 5 bytes is truncated: 16-bit words need an even number of bytes (the last word has only 1 of its 2 bytes)", path.display())
        );
        std::fs::write(&path, [1u8, 2, 3, 4]).unwrap();
        assert_eq!(read_tagged_file(&path).unwrap(), vec![0x0201, 0x0403]);
    }
}
