//! Output files written atomically, and the rules every writer of the project follows
//! (docs/architecture.md, "Errors"):
//!
//! - **Atomic.** Content goes to a hidden temporary file (or directory) beside the target and is
//!   renamed into place only when complete, so a failure never leaves half a file and never
//!   touches an existing one.
//! - **Normal permissions.** Temporaries are created with mode `0o666` (`0o777` for
//!   directories) less the process umask — what `touch` or a shell redirection would give — not
//!   the `0o600` of a private temporary.
//! - **Nothing left behind.** Every temporary is listed in a process-wide register while it is
//!   pending; [`remove_pending`] deletes them, and the CLI calls it from its SIGINT / SIGTERM
//!   handler before dying by the signal.
//! - **No output over an input.** [`check_outputs`] refuses a run whose output path is one of its
//!   inputs (by file identity, so `./a.csv`, a symlink or a hard link to it count too), or whose
//!   two outputs are the same file; the sidecar `<file>.json` of a table counts with its file.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Temporaries written but not yet renamed into place (files and directories).
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn register(path: &Path) {
    if let Ok(mut p) = PENDING.lock() {
        p.push(path.to_path_buf());
    }
}

fn deregister(path: &Path) {
    if let Ok(mut p) = PENDING.lock() {
        p.retain(|q| q != path);
    }
}

/// Delete every pending temporary file and directory of this process (best effort; for a
/// signal handler that is about to end the process). Returns how many were removed.
pub fn remove_pending() -> usize {
    remove_pending_where(|_| true)
}

/// On SIGINT, SIGTERM or SIGHUP (from a thread started here): [`remove_pending_for_exit`],
/// then die by the signal, so that the shell sees the usual status and no `.rotorstate-*`
/// file is left behind. Does nothing if the handlers cannot be installed.
pub fn clean_up_on_signals() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return;
    };
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            remove_pending_for_exit();
            let _ = signal_hook::low_level::emulate_default_handler(signal);
            std::process::exit(128 + signal);
        }
    });
}

/// For a panic hook: when `panic_message` is a closed pipe on stdout or stderr (`rotorstate …
/// | head`), end the run quietly as grep does: [`remove_pending_for_exit`], death by SIGPIPE
/// (status 141). Returns for any other message.
pub fn exit_if_broken_pipe(panic_message: &str) {
    if panic_message.contains("Broken pipe") {
        remove_pending_for_exit();
        let _ = signal_hook::low_level::emulate_default_handler(signal_hook::consts::SIGPIPE);
        std::process::exit(141);
    }
}

/// Install the panic hook of a command-line program: a closed pipe on stdout or stderr
/// (`rotorstate … --json | head`) ends the run quietly ([`exit_if_broken_pipe`]); any other
/// panic is a bug, reported on one line of stderr with where it happened
/// (`error: internal error (a bug; please report it): … at file:line`).
pub fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let text = panic_text(info.payload());
        exit_if_broken_pipe(text);
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        eprintln!("error: internal error (a bug; please report it): {text}{at}");
    }));
}

/// The message of a panic's payload (a `String` or a `&str`), else `panic`.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())
        .unwrap_or("panic")
}

/// [`remove_pending`], then hold the register locked for good, so that no new temporary can be
/// started (a writer that tries blocks until the process ends). For a handler that ends the
/// process next.
pub fn remove_pending_for_exit() {
    let guard = PENDING.lock().unwrap_or_else(|e| e.into_inner());
    for p in guard.iter() {
        let _ = if p.is_dir() {
            std::fs::remove_dir_all(p)
        } else {
            std::fs::remove_file(p)
        };
    }
    std::mem::forget(guard);
}

/// [`remove_pending`] for the temporaries that `pick` selects.
fn remove_pending_where(pick: impl Fn(&Path) -> bool) -> usize {
    let paths: Vec<PathBuf> = match PENDING.lock() {
        Ok(mut p) => {
            let (take, keep) = p.drain(..).partition(|q| pick(q));
            *p = keep;
            take
        }
        Err(_) => return 0,
    };
    paths
        .iter()
        .filter(|p| {
            if p.is_dir() {
                std::fs::remove_dir_all(p).is_ok()
            } else {
                std::fs::remove_file(p).is_ok()
            }
        })
        .count()
}

/// The directory a target lives in (`.` for a bare file name).
fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

#[cfg(unix)]
fn file_permissions() -> std::fs::Permissions {
    use std::os::unix::fs::PermissionsExt;
    std::fs::Permissions::from_mode(0o666)
}

#[cfg(unix)]
fn dir_permissions() -> std::fs::Permissions {
    use std::os::unix::fs::PermissionsExt;
    std::fs::Permissions::from_mode(0o777)
}

/// A file being written beside its target: hidden (`.rotorstate-*.part`), registered for
/// cleanup, created with the umask's permissions. [`PendingFile::commit`] syncs it and renames
/// it over the target; dropped uncommitted, it is deleted.
#[derive(Debug)]
pub struct PendingFile {
    tmp: Option<tempfile::NamedTempFile>,
    target: PathBuf,
}

impl PendingFile {
    /// Start a file that will become `target`.
    pub fn beside(target: &Path) -> std::io::Result<PendingFile> {
        let mut b = tempfile::Builder::new();
        b.prefix(".rotorstate-").suffix(".part");
        #[cfg(unix)]
        b.permissions(file_permissions());
        let mut register = PENDING.lock().unwrap_or_else(|e| e.into_inner());
        let tmp = b.tempfile_in(parent_dir(target))?;
        register.push(tmp.path().to_path_buf());
        drop(register);
        Ok(PendingFile {
            tmp: Some(tmp),
            target: target.to_path_buf(),
        })
    }

    /// The open temporary file.
    pub fn file(&self) -> &File {
        self.tmp
            .as_ref()
            .expect("pending until committed")
            .as_file()
    }

    /// The open temporary file, mutably.
    pub fn file_mut(&mut self) -> &mut File {
        self.tmp
            .as_mut()
            .expect("pending until committed")
            .as_file_mut()
    }

    /// A second handle on the temporary file (for writers that take ownership of a `File`).
    pub fn reopen(&self) -> std::io::Result<File> {
        self.tmp.as_ref().expect("pending until committed").reopen()
    }

    /// The file it will become.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Sync the content to disk and rename the file over its target.
    pub fn commit(mut self) -> std::io::Result<()> {
        let tmp = self.tmp.take().expect("pending until committed");
        tmp.as_file().sync_all()?;
        let path = tmp.path().to_path_buf();
        let result = tmp.persist(&self.target).map(|_| ()).map_err(|e| e.error);
        deregister(&path);
        result
    }
}

impl Drop for PendingFile {
    fn drop(&mut self) {
        if let Some(tmp) = self.tmp.take() {
            let path = tmp.path().to_path_buf();
            drop(tmp);
            deregister(&path);
        }
    }
}

/// Write a file atomically. `fill` writes the content; if it fails, nothing appears at `path`
/// and an existing file there is left untouched.
pub fn write_atomically<E>(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<(), E>,
) -> Result<(), E>
where
    E: From<std::io::Error>,
{
    let mut pending = PendingFile::beside(path)?;
    {
        let mut w = std::io::BufWriter::new(pending.file_mut());
        fill(&mut w)?;
        w.flush()?;
    }
    pending.commit()?;
    Ok(())
}

/// A text file or directory that could not be written: what was being done and where.
#[derive(Debug, thiserror::Error)]
#[error("{action} {path}")]
pub struct WriteError {
    /// `writing` or `creating`.
    pub action: &'static str,
    /// The file or directory.
    pub path: String,
    /// Why.
    #[source]
    pub error: std::io::Error,
}

/// Write `text` to `path` atomically ([`write_atomically`]).
pub fn write_text(path: &Path, text: &str) -> Result<(), WriteError> {
    write_atomically::<std::io::Error>(path, |w| w.write_all(text.as_bytes())).map_err(|error| {
        WriteError {
            action: "writing",
            path: path.display().to_string(),
            error,
        }
    })
}

/// Write `(name, text)` files into the directory `dir`, created if absent, each atomically
/// ([`write_text`]); for a set of plots or reports beside each other.
pub fn write_text_files<N: AsRef<Path>, T: AsRef<str>>(
    dir: &Path,
    files: impl IntoIterator<Item = (N, T)>,
) -> Result<(), WriteError> {
    std::fs::create_dir_all(dir).map_err(|error| WriteError {
        action: "creating",
        path: dir.display().to_string(),
        error,
    })?;
    for (name, text) in files {
        write_text(&dir.join(name), text.as_ref())?;
    }
    Ok(())
}

/// The name of the marker file that identifies a directory written by [`PendingDir`]: such a
/// directory may be replaced by a later run; any other non-empty directory is refused.
pub const DIR_MARKER: &str = ".rotorstate-output";

/// Why an output directory cannot be (re)placed.
#[derive(Debug, thiserror::Error)]
pub enum OutputDirError {
    /// The target exists and is not a directory.
    #[error("--out {0} is an existing file, not a directory; remove it or choose another path")]
    NotADirectory(String),
    /// The target is a non-empty directory this tool did not write.
    #[error(
        "--out {0} is a directory that holds other files ({1} …) and was not written by \
         rotorstate; empty it or choose another path"
    )]
    Foreign(String, String),
    /// The file system refused.
    #[error("{0}: {1}")]
    Io(String, std::io::Error),
}

/// A directory being filled beside its target: hidden (`.rotorstate-dir-*`), registered for
/// cleanup, marked with [`DIR_MARKER`]. [`PendingDir::commit`] moves it over the target when the
/// target is absent, empty or marked; dropped uncommitted, it is deleted.
#[derive(Debug)]
pub struct PendingDir {
    tmp: Option<tempfile::TempDir>,
    target: PathBuf,
}

impl PendingDir {
    /// Check that `target` may be replaced (absent, an empty directory, or one marked as a
    /// previous output), then start its replacement beside it.
    pub fn beside(target: &Path) -> Result<PendingDir, OutputDirError> {
        check_replaceable(target)?;
        let parent = parent_dir(target);
        let io = |e| OutputDirError::Io(parent.display().to_string(), e);
        std::fs::create_dir_all(parent).map_err(io)?;
        let mut b = tempfile::Builder::new();
        b.prefix(".rotorstate-dir-");
        #[cfg(unix)]
        b.permissions(dir_permissions());
        let mut register = PENDING.lock().unwrap_or_else(|e| e.into_inner());
        let tmp = b.tempdir_in(parent).map_err(io)?;
        register.push(tmp.path().to_path_buf());
        drop(register);
        std::fs::write(
            tmp.path().join(DIR_MARKER),
            "written by rotorstate; the directory may be replaced by a later run\n",
        )
        .map_err(|e| OutputDirError::Io(tmp.path().display().to_string(), e))?;
        Ok(PendingDir {
            tmp: Some(tmp),
            target: target.to_path_buf(),
        })
    }

    /// Where to write the directory's files now.
    pub fn path(&self) -> &Path {
        self.tmp.as_ref().expect("pending until committed").path()
    }

    /// Move the directory into place. An existing target is set aside and deleted only once the
    /// new one is in; on failure the old one is put back.
    pub fn commit(mut self) -> Result<(), OutputDirError> {
        check_replaceable(&self.target)?;
        let tmp = self.tmp.take().expect("pending until committed");
        let tmp_path = tmp.keep();
        let target = &self.target;
        let io = |e| OutputDirError::Io(target.display().to_string(), e);
        let old = parent_dir(target).join(format!(".rotorstate-old-{}", std::process::id()));
        let had_old = target.exists();
        if had_old {
            register(&old);
            if let Err(e) = std::fs::rename(target, &old) {
                deregister(&old);
                let _ = std::fs::remove_dir_all(&tmp_path);
                deregister(&tmp_path);
                return Err(io(e));
            }
        }
        let moved = std::fs::rename(&tmp_path, target);
        deregister(&tmp_path);
        if let Err(e) = moved {
            if had_old {
                let _ = std::fs::rename(&old, target);
                deregister(&old);
            }
            let _ = std::fs::remove_dir_all(&tmp_path);
            return Err(io(e));
        }
        if had_old {
            let _ = std::fs::remove_dir_all(&old);
            deregister(&old);
        }
        Ok(())
    }
}

impl Drop for PendingDir {
    fn drop(&mut self) {
        if let Some(tmp) = self.tmp.take() {
            let path = tmp.path().to_path_buf();
            drop(tmp);
            deregister(&path);
        }
    }
}

/// A target directory may be replaced when it is absent, empty, or marked as our output.
fn check_replaceable(target: &Path) -> Result<(), OutputDirError> {
    let name = target.display().to_string();
    let meta = match std::fs::symlink_metadata(target) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(OutputDirError::Io(name, e)),
    };
    if !meta.is_dir() {
        return Err(OutputDirError::NotADirectory(name));
    }
    if target.join(DIR_MARKER).is_file() {
        return Ok(());
    }
    let first = std::fs::read_dir(target)
        .map_err(|e| OutputDirError::Io(name.clone(), e))?
        .next();
    match first {
        None => Ok(()),
        Some(entry) => {
            let entry = entry.map_err(|e| OutputDirError::Io(name.clone(), e))?;
            Err(OutputDirError::Foreign(
                name,
                entry.file_name().to_string_lossy().into_owned(),
            ))
        }
    }
}

/// An output that would destroy an input of the same run.
#[derive(Debug, thiserror::Error)]
pub enum OutputClash {
    /// The output is (or its sidecar is) an input.
    #[error("output {output} is the input {input} of this run; choose another output path")]
    IsInput {
        /// The output path as given.
        output: String,
        /// The input path as given.
        input: String,
    },
    /// The output lies inside an output directory that will be replaced.
    #[error("input {input} lies inside the output directory {output}, which this run replaces; choose another --out")]
    InsideOutputDir {
        /// The output directory as given.
        output: String,
        /// The input path as given.
        input: String,
    },
    /// Two outputs are the same file.
    #[error("outputs {0} and {1} are the same file; give each its own path")]
    SameOutput(String, String),
}

/// A path and the sidecar `<path>.json` that travels with a table.
fn with_sidecar(p: &Path) -> [PathBuf; 2] {
    let mut s = p.as_os_str().to_owned();
    s.push(".json");
    [p.to_path_buf(), PathBuf::from(s)]
}

/// What identifies a file: device and inode when it exists, else its absolute, normalised path
/// (the parent canonicalised, the name kept).
#[derive(PartialEq, Eq, Debug)]
enum Identity {
    #[cfg(unix)]
    Inode(u64, u64),
    Path(PathBuf),
}

fn identity(p: &Path) -> Identity {
    #[cfg(unix)]
    if let Ok(m) = std::fs::metadata(p) {
        use std::os::unix::fs::MetadataExt;
        return Identity::Inode(m.dev(), m.ino());
    }
    let parent = parent_dir(p);
    let parent = std::fs::canonicalize(parent).unwrap_or_else(|_| parent.to_path_buf());
    Identity::Path(match p.file_name() {
        Some(n) => parent.join(n),
        None => parent,
    })
}

/// Refuse a run whose `outputs` (files) overwrite one of its `inputs` or each other; each path's
/// sidecar `<path>.json` counts with it. Call before any work.
pub fn check_outputs(inputs: &[&Path], outputs: &[&Path]) -> Result<(), OutputClash> {
    check_outputs_of(inputs.iter().copied(), outputs.iter().copied())
}

/// [`check_outputs`] of the files a command line names, an optional input or output being
/// `None` when it was not given.
pub fn check_given_outputs(
    inputs: &[Option<&Path>],
    outputs: &[Option<&Path>],
) -> Result<(), OutputClash> {
    check_outputs_of(
        inputs.iter().flatten().copied(),
        outputs.iter().flatten().copied(),
    )
}

fn check_outputs_of<'a>(
    inputs: impl Iterator<Item = &'a Path>,
    outputs: impl Iterator<Item = &'a Path>,
) -> Result<(), OutputClash> {
    let ins: Vec<(PathBuf, Identity)> = inputs
        .flat_map(|p| with_sidecar(p).map(|q| (q.clone(), identity(&q))))
        .collect();
    let mut seen: Vec<(&Path, Identity)> = Vec::new();
    for out in outputs {
        for q in with_sidecar(out) {
            let id = identity(&q);
            if let Some((input, _)) = ins.iter().find(|(_, i)| *i == id) {
                let output = if q == *out {
                    out.display().to_string()
                } else {
                    format!("{} (with its sidecar {})", out.display(), q.display())
                };
                return Err(OutputClash::IsInput {
                    output,
                    input: input.display().to_string(),
                });
            }
            if let Some((other, _)) = seen.iter().find(|(_, i)| *i == id) {
                return Err(OutputClash::SameOutput(
                    other.display().to_string(),
                    out.display().to_string(),
                ));
            }
            seen.push((out, id));
        }
    }
    Ok(())
}

/// Refuse a run whose `inputs` lie inside the output directory `dir` that it will replace.
pub fn check_output_dir(inputs: &[&Path], dir: &Path) -> Result<(), OutputClash> {
    let Ok(dir_abs) = std::fs::canonicalize(dir) else {
        return Ok(()); // absent: nothing inside it
    };
    for input in inputs {
        if let Ok(abs) = std::fs::canonicalize(input) {
            if abs.starts_with(&dir_abs) {
                return Err(OutputClash::InsideOutputDir {
                    output: dir.display().to_string(),
                    input: input.display().to_string(),
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_files_are_written_into_their_directory_and_errors_name_the_path() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("plots");
        write_text_files(&dir, [("a.svg", "<svg/>"), ("b.txt", "b\n")]).unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join("a.svg")).unwrap(),
            "<svg/>"
        );
        assert_eq!(std::fs::read_to_string(dir.join("b.txt")).unwrap(), "b\n");
        assert_eq!(names(&dir), ["a.svg", "b.txt"]);
        let file = dir.join("a.svg");
        let e = write_text_files(&file, [("c", "")]).unwrap_err();
        assert_eq!(e.to_string(), format!("creating {}", file.display()));
        let e = write_text(&tmp.path().join("none/x.txt"), "x").unwrap_err();
        assert_eq!(e.action, "writing");
        assert!(e.path.ends_with("none/x.txt"), "{}", e.path);
    }

    #[test]
    fn panic_text_reads_either_payload() {
        let owned: Box<dyn std::any::Any + Send> =
            Box::new(String::from("Broken pipe (os error 32)"));
        assert_eq!(panic_text(owned.as_ref()), "Broken pipe (os error 32)");
        let fixed: Box<dyn std::any::Any + Send> = Box::new("index out of bounds");
        assert_eq!(panic_text(fixed.as_ref()), "index out of bounds");
        let other: Box<dyn std::any::Any + Send> = Box::new(42_u8);
        assert_eq!(panic_text(other.as_ref()), "panic");
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_failed_write_leaves_nothing_and_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        write_atomically::<std::io::Error>(&path, |w| w.write_all(b"first")).unwrap();
        let r = write_atomically::<std::io::Error>(&path, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("disk on fire"))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "first");
        assert_eq!(
            names(dir.path()),
            vec!["out.txt"],
            "temporary file left behind"
        );
    }

    #[cfg(unix)]
    #[test]
    fn files_get_the_umask_permissions_not_0600() {
        use std::os::unix::fs::PermissionsExt;
        // The test process's umask is whatever the runner has; the expected mode is 0o666 less
        // it, which is what `touch` gives: compare with a file made by `File::create`.
        let dir = tempfile::tempdir().unwrap();
        let reference = dir.path().join("touched");
        File::create(&reference).unwrap();
        let expected = std::fs::metadata(&reference).unwrap().permissions().mode() & 0o777;
        let path = dir.path().join("out.txt");
        write_atomically::<std::io::Error>(&path, |w| w.write_all(b"x")).unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, expected);
    }

    #[test]
    fn pending_temporaries_are_registered_and_removed_on_request() {
        let dir = tempfile::tempdir().unwrap();
        let pending = PendingFile::beside(&dir.path().join("big.parquet")).unwrap();
        let tmp_name = pending.tmp.as_ref().unwrap().path().to_path_buf();
        assert!(tmp_name.exists());
        // As the signal handler does: the temporary goes, the process would then die.
        // (Only this test's temporaries: other tests of the process run in parallel.)
        assert_eq!(remove_pending_where(|p| p.starts_with(dir.path())), 1);
        assert!(!tmp_name.exists());
        std::mem::forget(pending); // the process "died": no destructor runs
        assert!(names(dir.path()).is_empty());
    }

    #[test]
    fn an_output_equal_to_an_input_is_refused_by_identity() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("good.csv");
        std::fs::write(&input, "a\n1\n").unwrap();
        // The same file through a `./`-style detour and through a hard link.
        let detour = dir.path().join(".").join("good.csv");
        let link = dir.path().join("link.csv");
        std::fs::hard_link(&input, &link).unwrap();
        for out in [&input, &detour, &link] {
            let e = check_outputs(&[&input], &[out]).unwrap_err();
            assert!(matches!(e, OutputClash::IsInput { .. }), "{e}");
        }
        // A table's sidecar counts with it.
        let sidecar = dir.path().join("good.csv.json");
        assert!(check_outputs(&[&input], &[&sidecar]).is_err());
        let given = check_given_outputs(&[None, Some(&input)], &[Some(&sidecar), None]);
        let plain = check_outputs(&[&input], &[&sidecar]).unwrap_err();
        assert_eq!(given.unwrap_err().to_string(), plain.to_string());
        check_given_outputs(&[Some(&input), None], &[None]).unwrap();
        // Two outputs on one (not yet existing) path.
        let new = dir.path().join("new.csv");
        let e = check_outputs(&[&input], &[&new, &dir.path().join("./new.csv")]).unwrap_err();
        assert!(matches!(e, OutputClash::SameOutput(..)), "{e}");
        // Distinct paths pass.
        check_outputs(&[&input], &[&new]).unwrap();
    }

    #[test]
    fn an_output_directory_is_replaced_only_when_empty_or_ours() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("report");
        // Absent: created, marked.
        let d = PendingDir::beside(&out).unwrap();
        std::fs::write(d.path().join("a.txt"), "1").unwrap();
        d.commit().unwrap();
        assert_eq!(names(&out), vec![DIR_MARKER, "a.txt"]);
        // Ours: replaced.
        let d = PendingDir::beside(&out).unwrap();
        std::fs::write(d.path().join("b.txt"), "2").unwrap();
        d.commit().unwrap();
        assert_eq!(names(&out), vec![DIR_MARKER, "b.txt"]);
        // Someone else's: refused, untouched.
        let foreign = root.path().join("thesis");
        std::fs::create_dir(&foreign).unwrap();
        std::fs::write(foreign.join("chapter1.tex"), "x").unwrap();
        let e = PendingDir::beside(&foreign).unwrap_err();
        assert!(matches!(e, OutputDirError::Foreign(..)), "{e}");
        assert_eq!(names(&foreign), vec!["chapter1.tex"]);
        // A file: refused, untouched.
        let file = root.path().join("notes.txt");
        std::fs::write(&file, "keep").unwrap();
        assert!(matches!(
            PendingDir::beside(&file).unwrap_err(),
            OutputDirError::NotADirectory(_)
        ));
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
        // No temporaries left beside them.
        assert_eq!(names(root.path()), vec!["notes.txt", "report", "thesis"]);
        // An input inside the directory to be replaced is refused.
        let cfg = out.join("b.txt");
        assert!(check_output_dir(&[&cfg], &out).is_err());
        check_output_dir(&[&file], &out).unwrap();
    }
}
