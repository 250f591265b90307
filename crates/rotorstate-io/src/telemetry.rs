//! Raw telemetry files: a PCM bit stream (as recorded from the bit synchroniser, packed MSB
//! first) decoded in chunks through [`rotorstate::daq::FrameSynchronizer`], and tagged-word
//! files of the PRDL buffer card (16-bit little-endian words). Thin wrappers over the core.
//!
//! Both are read in chunks of [`CHUNK_BYTES`], so memory stays bounded whatever the file
//! size, and only regular files are accepted: a FIFO, a device (`/dev/zero`) or a directory is
//! refused before anything is read, with one line naming it.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use rotorstate::config::ConfigError;
use rotorstate::daq::{
    DaqError, FrameFormat, FrameSink, FrameSynchronizer, SyncSettings, SyncSummary,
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
    /// Not a regular file: it has no size to bound the reading by.
    #[error("{path} is {kind}, not a regular file: give a recorded file")]
    NotRegular {
        /// The file.
        path: String,
        /// What it is (`a directory`, `a FIFO`, `a character device`, …).
        kind: &'static str,
    },
    /// The content is unusable.
    #[error("{path}: {error}")]
    Daq {
        /// The file.
        path: String,
        /// What is wrong.
        error: DaqError,
    },
    /// A PCM file in which no frame was found.
    #[error("{path}: no frames found in {bytes} bytes{hint}")]
    NoFrames {
        /// The file.
        path: String,
        /// Its size, bytes.
        bytes: u64,
        /// Why, for the message (` (the file is empty)`, or what the synchroniser saw).
        hint: String,
    },
}

/// Bytes read per chunk when streaming a telemetry file (1 MiB).
pub const CHUNK_BYTES: usize = 1 << 20;

/// Open `path` for reading if it is a regular file; returns the file and its size in bytes.
/// Anything else (directory, FIFO, socket, device) is refused without reading a byte.
pub fn open_regular(path: &Path) -> Result<(File, u64), TelemetryError> {
    let p = || path.display().to_string();
    let meta =
        std::fs::metadata(path).map_err(|error| TelemetryError::Read { path: p(), error })?;
    if !meta.is_file() {
        return Err(TelemetryError::NotRegular {
            path: p(),
            kind: file_kind(&meta.file_type()),
        });
    }
    let file = File::open(path).map_err(|error| TelemetryError::Read { path: p(), error })?;
    Ok((file, meta.len()))
}

fn file_kind(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a directory"
    } else {
        "not a file"
    }
}

/// Read a regular file in chunks of [`CHUNK_BYTES`] into one reused buffer, calling `each`
/// with every chunk and the bytes read so far (of `total`). Reads never go past the size the
/// file had when opened: a file still growing is read up to that size.
fn for_each_chunk<E: From<TelemetryError>>(
    path: &Path,
    mut each: impl FnMut(&[u8], u64, u64) -> Result<(), E>,
) -> Result<u64, E> {
    let (file, total) = open_regular(path)?;
    let mut file = file.take(total);
    let mut buf = vec![0u8; CHUNK_BYTES.min(total as usize).max(1)];
    let mut done = 0u64;
    loop {
        let mut filled = 0;
        while filled < buf.len() {
            let n = file
                .read(&mut buf[filled..])
                .map_err(|error| TelemetryError::Read {
                    path: path.display().to_string(),
                    error,
                })?;
            if n == 0 {
                break;
            }
            filled += n;
        }
        if filled == 0 {
            return Ok(total);
        }
        done += filled as u64;
        each(&buf[..filled], done, total)?;
    }
}

/// Decode a raw PCM file in chunks of [`CHUNK_BYTES`]; frames go to `sink`. Returns the summary
/// (frames, lost frames and where, locks). A file in which no frame is found (an empty file,
/// noise, the wrong `format`) is an error naming it.
pub fn decode_pcm_file<S: FrameSink + ?Sized>(
    path: &Path,
    format: &FrameFormat,
    settings: SyncSettings,
    sink: &mut S,
) -> Result<SyncSummary, TelemetryError> {
    decode_pcm_file_with(path, format, settings, sink, |_, _, _| Ok(()))
}

/// [`decode_pcm_file`], calling `after_chunk(sink, bytes_done, bytes_total)` after each chunk
/// (to flush what the sink gathered, or show progress); its error stops the decoding.
pub fn decode_pcm_file_with<S, E>(
    path: &Path,
    format: &FrameFormat,
    settings: SyncSettings,
    sink: &mut S,
    mut after_chunk: impl FnMut(&mut S, u64, u64) -> Result<(), E>,
) -> Result<SyncSummary, E>
where
    S: FrameSink + ?Sized,
    E: From<TelemetryError>,
{
    let p = || path.display().to_string();
    let mut sync = FrameSynchronizer::new(format.clone(), settings).map_err(|e: ConfigError| {
        TelemetryError::Daq {
            path: p(),
            error: e.into(),
        }
    })?;
    let total = for_each_chunk(path, |chunk, done, total| {
        sync.feed(chunk, sink);
        after_chunk(sink, done, total)
    })?;
    let summary = sync.finish();
    if summary.frames == 0 {
        let hint = if total == 0 {
            " (the file is empty)".to_string()
        } else if summary.leading_bits.is_none() {
            format!(
                ": the {}-bit frame-sync pattern never recurs one {}-bit frame apart (is the frame format right?)",
                format.pattern_bits(),
                format.frame_bits()
            )
        } else {
            ": no frame was confirmed by the sync after it".to_string()
        };
        return Err(TelemetryError::NoFrames {
            path: p(),
            bytes: total,
            hint,
        }
        .into());
    }
    Ok(summary)
}

/// Read a tagged-word file in chunks of [`CHUNK_BYTES`]: `each` gets the 16-bit little-endian
/// words of every chunk and the bytes read so far (of the total). An odd byte count is refused
/// before anything is read. Returns the number of words.
pub fn for_each_tagged_chunk<E: From<TelemetryError>>(
    path: &Path,
    mut each: impl FnMut(&[u16], u64, u64) -> Result<(), E>,
) -> Result<u64, E> {
    let p = || path.display().to_string();
    let (_, len) = open_regular(path)?;
    if len % 2 != 0 {
        return Err(TelemetryError::Daq {
            path: p(),
            error: DaqError::OddLength {
                bytes: usize::try_from(len).unwrap_or(usize::MAX),
            },
        }
        .into());
    }
    let mut words = Vec::with_capacity(CHUNK_BYTES / 2);
    let total = for_each_chunk(path, |chunk, done, total| {
        // Chunks are CHUNK_BYTES (even) long except the last, and the length is even.
        words.clear();
        words.extend(
            chunk
                .chunks_exact(2)
                .map(|c| u16::from_le_bytes([c[0], c[1]])),
        );
        each(&words, done, total)
    })?;
    Ok(total / 2)
}

/// Read a whole tagged-word file: 16-bit little-endian words. An odd byte count is refused.
/// Memory is two bytes per word: for large files use [`for_each_tagged_chunk`].
pub fn read_tagged_file(path: &Path) -> Result<Vec<u16>, TelemetryError> {
    let mut all = Vec::new();
    for_each_tagged_chunk(path, |w, _, _| {
        all.extend_from_slice(w);
        Ok::<_, TelemetryError>(())
    })?;
    Ok(all)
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
        // 40 000 frames = 2.3 MB: more than two chunks.
        for k in 0..40_000u32 {
            let data: Vec<u32> = (0..44).map(|i| (k + i) % 1024).collect();
            f.encode_frame(&f.frame_with_data(&data), &mut w);
        }
        std::fs::write(&path, w.into_bytes()).unwrap();
        let mut frames = FrameCollector::new();
        let s = decode_pcm_file(&path, &f, SyncSettings::default(), &mut frames).unwrap();
        // The last frame has no sync after it to confirm it.
        assert_eq!((s.frames, s.lost_frames), (39_999, 1));
        assert_eq!(frames.frame(4321)[2], 4321 % 1024);
    }

    #[cfg(unix)]
    #[test]
    fn special_files_are_refused_before_reading() {
        let mut frames = FrameCollector::new();
        let f = FrameFormat::prdl();
        let zero = Path::new("/dev/zero");
        let e = decode_pcm_file(zero, &f, SyncSettings::default(), &mut frames).unwrap_err();
        assert_eq!(
            e.to_string(),
            "/dev/zero is a character device, not a regular file: give a recorded file"
        );
        let e = read_tagged_file(zero).unwrap_err();
        assert!(matches!(e, TelemetryError::NotRegular { .. }), "{e}");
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
