//! Opening input files: one gate for every reader of the crate.
//!
//! A reader that trusts what it is given can be made to read forever (`/dev/zero`, a FIFO that
//! nobody writes, a terminal) or to wait for ever on `open` (a FIFO). [`open_input`] refuses
//! anything but a regular file *before* opening it, and hands back the file with its size as
//! the file system reports it; [`read_input`] reads at most that many bytes (a file that grows
//! while it is read is read up to the size it had), and at most a caller's limit. Sizes written
//! inside files (headers, footers) are then checked against these real sizes by each reader.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use thiserror::Error;

/// An input file that cannot be read. The messages name the file and carry the operating
/// system's reason in the text (there is no chained source, so the reason is printed once).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum InputError {
    /// The file does not exist, is not readable, or reading failed.
    #[error("cannot read {path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's reason (`No such file or directory (os error 2)`).
        reason: String,
        /// Its kind, for callers that branch on it.
        kind: std::io::ErrorKind,
    },
    /// A directory, device, FIFO or socket where a file was expected.
    #[error("{path} is {what}, not a regular file")]
    NotAFile {
        /// The file.
        path: String,
        /// What it is (`a directory`, `a character device`, `a FIFO`, …).
        what: &'static str,
    },
    /// A file larger than the reader takes.
    #[error("{path} is {size} bytes; {what} is at most {limit} bytes")]
    TooLarge {
        /// The file.
        path: String,
        /// Its size, bytes.
        size: u64,
        /// The limit, bytes.
        limit: u64,
        /// What the file was read as (`a configuration`).
        what: &'static str,
    },
    /// A text file that is not UTF-8.
    #[error("{path}: byte {offset} is not UTF-8 text")]
    NotText {
        /// The file.
        path: String,
        /// Offset of the first invalid byte.
        offset: usize,
    },
}

impl InputError {
    fn io(path: &Path, e: &std::io::Error) -> InputError {
        InputError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
            kind: e.kind(),
        }
    }
}

/// Limit for text inputs read whole (configurations, blade files, channel maps): 64 MiB.
pub const TEXT_LIMIT: u64 = 64 << 20;

fn kind_of(meta: &std::fs::Metadata) -> Option<&'static str> {
    let t = meta.file_type();
    if t.is_file() {
        return None;
    }
    if t.is_dir() {
        return Some("a directory");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("a FIFO");
        }
        if t.is_char_device() {
            return Some("a character device");
        }
        if t.is_block_device() {
            return Some("a block device");
        }
        if t.is_socket() {
            return Some("a socket");
        }
    }
    Some("not a regular file")
}

/// Open an input file: a regular file (symbolic links followed), refused otherwise before it
/// is opened (opening a FIFO would wait for a writer). Returns the file and its size in bytes
/// at opening.
pub fn open_input(path: &Path) -> Result<(File, u64), InputError> {
    let not_a_file = |what| InputError::NotAFile {
        path: path.display().to_string(),
        what,
    };
    let meta = std::fs::metadata(path).map_err(|e| InputError::io(path, &e))?;
    if let Some(what) = kind_of(&meta) {
        return Err(not_a_file(what));
    }
    let file = File::open(path).map_err(|e| InputError::io(path, &e))?;
    // The path may have been replaced between the two looks: check what was opened.
    let meta = file.metadata().map_err(|e| InputError::io(path, &e))?;
    if let Some(what) = kind_of(&meta) {
        return Err(not_a_file(what));
    }
    Ok((file, meta.len()))
}

/// An opened input, read no further than its size at opening.
pub fn bounded_input(path: &Path) -> Result<(std::io::Take<File>, u64), InputError> {
    let (file, size) = open_input(path)?;
    Ok((file.take(size), size))
}

/// Read a whole input file, at most `limit` bytes (a larger file is refused before reading;
/// `what` names it in that message: `"a configuration"`).
pub fn read_input(path: &Path, limit: u64, what: &'static str) -> Result<Vec<u8>, InputError> {
    let (file, size) = open_input(path)?;
    if size > limit {
        return Err(InputError::TooLarge {
            path: path.display().to_string(),
            size,
            limit,
            what,
        });
    }
    let mut bytes = Vec::with_capacity(size as usize);
    file.take(size)
        .read_to_end(&mut bytes)
        .map_err(|e| InputError::io(path, &e))?;
    Ok(bytes)
}

/// Read a whole UTF-8 text input, at most `limit` bytes (see [`read_input`]).
pub fn read_input_text(path: &Path, limit: u64, what: &'static str) -> Result<String, InputError> {
    let bytes = read_input(path, limit, what)?;
    String::from_utf8(bytes).map_err(|e| InputError::NotText {
        path: path.display().to_string(),
        offset: e.utf8_error().valid_up_to(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn special_files_are_refused_by_name_before_reading() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_input(dir.path(), TEXT_LIMIT, "a table").unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "{} is a directory, not a regular file",
                dir.path().display()
            )
        );
        #[cfg(unix)]
        {
            let e = read_input(Path::new("/dev/zero"), TEXT_LIMIT, "a table").unwrap_err();
            assert_eq!(
                e.to_string(),
                "/dev/zero is a character device, not a regular file"
            );
        }
        let missing = dir.path().join("missing.csv");
        let e = read_input(&missing, TEXT_LIMIT, "a table").unwrap_err();
        // The OS reason once, after the file's name.
        let s = e.to_string();
        assert!(
            s.starts_with(&format!("cannot read {}: ", missing.display())),
            "{s}"
        );
        assert_eq!(s.matches("No such file").count(), 1, "{s}");
        assert!(std::error::Error::source(&e).is_none());
    }

    #[test]
    fn sizes_are_checked_against_the_limit_and_text_against_utf8() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.toml");
        std::fs::write(&p, b"abcdef").unwrap();
        assert_eq!(read_input(&p, 6, "x").unwrap(), b"abcdef");
        assert_eq!(
            read_input(&p, 5, "a configuration")
                .unwrap_err()
                .to_string(),
            format!(
                "{} is 6 bytes; a configuration is at most 5 bytes",
                p.display()
            )
        );
        std::fs::write(&p, b"ab\xffcd").unwrap();
        assert_eq!(
            read_input_text(&p, 10, "x").unwrap_err().to_string(),
            format!("{}: byte 2 is not UTF-8 text", p.display())
        );
    }
}
