//! The harness of the bad-input suite: a case is a command line run in a fresh directory that
//! holds only its own inputs; its class says exactly what the run must do. Every run is bounded in
//! time (killed and failed as a hang past [`timeout`]) and in memory (`prlimit --as`, so an
//! unbounded allocation aborts the child and fails the case instead of eating the machine).
//!
//! Cases run in parallel (at most [`jobs`] children at once over the whole test binary); each
//! `#[test]` collects every failing case and reports them all at the end.
//!
//! Environment knobs: `BAD_INPUT_TIMEOUT_S` (default 10: every valid run here takes under
//! 2 s), `BAD_INPUT_MEMORY_MB` (default 2048),
//! `BAD_INPUT_JOBS` (default 4), `BAD_INPUT_REPORT` (append one tab-separated line per case to
//! this file: class, subcommand, case, PASS/FAIL, status, first stderr line),
//! `BAD_INPUT_ONLY` (run only the cases whose name contains this text).

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::io::Read;
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_rotorstate");

fn env_number(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Wall time after which a child is killed and its case failed as a hang.
pub fn timeout() -> Duration {
    Duration::from_secs(env_number("BAD_INPUT_TIMEOUT_S", 10))
}

/// Address-space limit of every child, bytes.
pub fn memory_limit() -> u64 {
    env_number("BAD_INPUT_MEMORY_MB", 2048) << 20
}

/// Children run at once over the whole test binary.
pub fn jobs() -> usize {
    env_number("BAD_INPUT_JOBS", 4).max(1) as usize
}

fn have_prlimit() -> bool {
    static HAVE: OnceLock<bool> = OnceLock::new();
    *HAVE.get_or_init(|| {
        Command::new("prlimit")
            .arg("--version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .map(|s| s.success())
            .unwrap_or(false)
    })
}

// ---------------------------------------------------------------------------------------------
// Cases
// ---------------------------------------------------------------------------------------------

/// One thing put into a case's directory before the run.
pub enum Fx {
    /// Copy a fixture (by name in the fixture directory) to this name.
    Copy(String, String),
    /// Write these bytes to this name.
    Write(String, Vec<u8>),
    /// A named pipe (nobody writes to it).
    Fifo(String),
    /// A directory.
    Dir(String),
    /// A symbolic link `name` → `target`.
    Symlink(String, String),
    /// A hard link `name` to the existing entry `existing`.
    HardLink(String, String),
}

/// What a case must do.
pub enum Expect {
    /// Exit status 1; exactly one line on stderr, `error: …`, containing every needle
    /// (case-insensitive; a needle starting with `!` must *not* appear); nothing created in the
    /// directory; every input unchanged.
    Error(Vec<String>),
    /// Exit status 0 with a result on stdout and a `warning: …` line on stderr containing every
    /// needle; no `error:` line; no leftovers; every input unchanged.
    Warning(Vec<String>),
    /// Either of the two above (the right answer is a judgement the fix makes: a clear refusal or
    /// a result that says what it doubts).
    ErrorOrWarning(Vec<String>),
    /// Exit status 0, no leftovers, every input unchanged, and the check passes on the outcome.
    Success(Check),
    /// A clear error as in [`Expect::Error`], or success passing the check.
    ErrorOrSuccess(Vec<String>, Check),
}

/// A check of a successful run: `Err(why)` fails the case.
pub type Check = Box<dyn Fn(&Outcome, &Path) -> Result<(), String> + Send + Sync>;

/// A check that accepts every successful run.
pub fn any_result() -> Check {
    Box::new(|_, _| Ok(()))
}

/// One case of the suite.
pub struct Case {
    /// Unique name (`subcommand-what`).
    pub name: String,
    /// Arguments after `rotorstate`, paths relative to the case's directory (its working
    /// directory).
    pub args: Vec<String>,
    /// What the directory holds before the run.
    pub setup: Vec<Fx>,
    /// The class the run must fall in.
    pub expect: Expect,
    /// Hang limit of this case (default [`timeout`]).
    pub timeout: Option<Duration>,
}

/// Split a command line on blanks, keeping `'…'` and `"…"` groups together (no escapes).
pub fn split(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quote: Option<char> = None;
    let mut any = false;
    for ch in line.chars() {
        match quote {
            Some(q) if ch == q => quote = None,
            Some(_) => cur.push(ch),
            None if ch == '\'' || ch == '"' => {
                quote = Some(ch);
                any = true;
            }
            None if ch.is_whitespace() => {
                if any || !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
                any = false;
            }
            None => {
                cur.push(ch);
                any = true;
            }
        }
    }
    if any || !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// A case from a command line (see [`split`]).
pub fn case(name: &str, line: &str, setup: Vec<Fx>, expect: Expect) -> Case {
    Case {
        name: name.to_string(),
        args: split(line),
        setup,
        expect,
        timeout: None,
    }
}

impl Case {
    /// The same case with another hang limit.
    pub fn with_timeout(mut self, t: Duration) -> Case {
        self.timeout = Some(t);
        self
    }
}

/// `Expect::Error` from needles.
pub fn err(needles: &[&str]) -> Expect {
    Expect::Error(needles.iter().map(|s| s.to_string()).collect())
}

/// `Expect::Warning` from needles.
pub fn warn(needles: &[&str]) -> Expect {
    Expect::Warning(needles.iter().map(|s| s.to_string()).collect())
}

/// `Expect::ErrorOrWarning` from needles.
pub fn err_or_warn(needles: &[&str]) -> Expect {
    Expect::ErrorOrWarning(needles.iter().map(|s| s.to_string()).collect())
}

/// `Expect::Success` with a check.
pub fn ok(check: Check) -> Expect {
    Expect::Success(check)
}

/// `Expect::ErrorOrSuccess` from needles and a check.
pub fn err_or_ok(needles: &[&str], check: Check) -> Expect {
    Expect::ErrorOrSuccess(needles.iter().map(|s| s.to_string()).collect(), check)
}

/// Copy fixture `name` under its own name.
pub fn cp(name: &str) -> Fx {
    Fx::Copy(name.into(), name.into())
}

/// Copy fixture `name` as `dest`.
pub fn cp_as(name: &str, dest: &str) -> Fx {
    Fx::Copy(name.into(), dest.into())
}

/// Write text.
pub fn text(dest: &str, content: &str) -> Fx {
    Fx::Write(dest.into(), content.as_bytes().to_vec())
}

/// Write bytes.
pub fn bytes(dest: &str, content: Vec<u8>) -> Fx {
    Fx::Write(dest.into(), content)
}

/// A named pipe.
pub fn fifo(dest: &str) -> Fx {
    Fx::Fifo(dest.into())
}

/// A directory.
pub fn mkdir(dest: &str) -> Fx {
    Fx::Dir(dest.into())
}

/// A symbolic link.
pub fn symlink(dest: &str, target: &str) -> Fx {
    Fx::Symlink(dest.into(), target.into())
}

/// A hard link.
pub fn hardlink(dest: &str, existing: &str) -> Fx {
    Fx::HardLink(dest.into(), existing.into())
}

/// Build a case's directory.
pub fn set_up(dir: &Path, fixtures: &Path, setup: &[Fx]) -> Result<(), String> {
    for fx in setup {
        let r = match fx {
            Fx::Copy(from, to) => std::fs::copy(fixtures.join(from), dir.join(to)).map(|_| ()),
            Fx::Write(to, content) => {
                if let Some(p) = dir.join(to).parent() {
                    let _ = std::fs::create_dir_all(p);
                }
                std::fs::write(dir.join(to), content)
            }
            Fx::Fifo(to) => {
                let st = Command::new("mkfifo").arg(dir.join(to)).status();
                match st {
                    Ok(s) if s.success() => Ok(()),
                    _ => Err(std::io::Error::other("mkfifo failed")),
                }
            }
            Fx::Dir(to) => std::fs::create_dir_all(dir.join(to)),
            Fx::Symlink(to, target) => std::os::unix::fs::symlink(target, dir.join(to)),
            Fx::HardLink(to, existing) => std::fs::hard_link(dir.join(existing), dir.join(to)),
        };
        r.map_err(|e| format!("setting up the case: {e}"))?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Directory snapshots
// ---------------------------------------------------------------------------------------------

/// What a directory entry is, with its content for a regular file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Entry {
    /// A regular file: its bytes and permission bits.
    File(Vec<u8>, u32),
    /// A directory and its permission bits.
    Dir(u32),
    /// A symbolic link and its target.
    Symlink(PathBuf),
    /// A named pipe.
    Fifo,
    /// Anything else.
    Other,
}

/// Every entry under `dir` (not following links), by path relative to `dir`.
pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Entry> {
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Entry>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let path = e.path();
        let rel = path.strip_prefix(root).unwrap_or(&path).to_path_buf();
        let Ok(md) = std::fs::symlink_metadata(&path) else {
            continue;
        };
        let ft = md.file_type();
        let mode = md.permissions().mode() & 0o7777;
        let entry = if ft.is_symlink() {
            Entry::Symlink(std::fs::read_link(&path).unwrap_or_default())
        } else if ft.is_dir() {
            walk(root, &path, out);
            Entry::Dir(mode)
        } else if ft.is_fifo() {
            Entry::Fifo
        } else if ft.is_file() {
            Entry::File(std::fs::read(&path).unwrap_or_default(), mode)
        } else {
            Entry::Other
        };
        out.insert(rel, entry);
    }
}

impl Entry {
    /// What kind of entry, for messages.
    pub fn kind(&self) -> String {
        match self {
            Entry::File(b, _) => format!("file of {} bytes", b.len()),
            Entry::Dir(_) => "directory".into(),
            Entry::Symlink(t) => format!("symlink to {}", t.display()),
            Entry::Fifo => "named pipe".into(),
            Entry::Other => "special file".into(),
        }
    }
}

fn same_input(a: &Entry, b: &Entry) -> bool {
    match (a, b) {
        (Entry::File(x, _), Entry::File(y, _)) => x == y,
        (Entry::Dir(_), Entry::Dir(_)) => true,
        _ => a == b,
    }
}

/// Inputs changed or removed, and entries created, between two snapshots.
pub fn compare(
    before: &BTreeMap<PathBuf, Entry>,
    after: &BTreeMap<PathBuf, Entry>,
) -> (Vec<String>, Vec<PathBuf>) {
    let mut changed = Vec::new();
    for (p, e) in before {
        match after.get(p) {
            None => changed.push(format!("input {} was removed", p.display())),
            Some(a) if !same_input(e, a) => {
                let what = match (e, a) {
                    (Entry::File(x, _), Entry::File(y, _)) => format!(
                        "input {} changed ({} bytes before, {} after)",
                        p.display(),
                        x.len(),
                        y.len()
                    ),
                    _ => format!(
                        "input {} changed kind ({} → {})",
                        p.display(),
                        e.kind(),
                        a.kind()
                    ),
                };
                changed.push(what);
            }
            _ => {}
        }
    }
    let created = after
        .keys()
        .filter(|p| !before.contains_key(*p))
        .cloned()
        .collect();
    (changed, created)
}

fn is_leftover(p: &Path) -> bool {
    p.components().any(|c| {
        c.as_os_str()
            .to_str()
            .is_some_and(|s| s.starts_with(".rotorstate-"))
    })
}

// ---------------------------------------------------------------------------------------------
// Running a child
// ---------------------------------------------------------------------------------------------

/// How a child ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Exited with this code.
    Code(i32),
    /// Killed by this signal.
    Signal(i32),
    /// Still running at the hang limit; killed.
    Hang,
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Status::Code(c) => write!(f, "exit {c}"),
            Status::Signal(s) => write!(f, "killed by signal {s}{}", signal_name(*s)),
            Status::Hang => write!(f, "hang (killed at the time limit)"),
        }
    }
}

fn signal_name(s: i32) -> &'static str {
    match s {
        2 => " (SIGINT)",
        6 => " (SIGABRT: abort, e.g. allocation failure under the memory limit)",
        9 => " (SIGKILL)",
        11 => " (SIGSEGV)",
        13 => " (SIGPIPE)",
        15 => " (SIGTERM)",
        _ => "",
    }
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// How it ended.
    pub status: Status,
    /// Standard output (lossy UTF-8, at most 4 MB kept).
    pub stdout: String,
    /// Standard error (lossy UTF-8, at most 4 MB kept).
    pub stderr: String,
    /// Wall time.
    pub elapsed: Duration,
}

struct Slots {
    used: Mutex<usize>,
    freed: Condvar,
}

fn slots() -> &'static Slots {
    static S: OnceLock<Slots> = OnceLock::new();
    S.get_or_init(|| Slots {
        used: Mutex::new(0),
        freed: Condvar::new(),
    })
}

/// A permit to run one child (at most [`jobs`] at once).
pub struct Permit;

impl Permit {
    /// Wait for a free slot.
    pub fn take() -> Permit {
        let s = slots();
        let mut used = s.used.lock().unwrap_or_else(|e| e.into_inner());
        while *used >= jobs() {
            used = s.freed.wait(used).unwrap_or_else(|e| e.into_inner());
        }
        *used += 1;
        Permit
    }
}

impl Drop for Permit {
    fn drop(&mut self) {
        let s = slots();
        let mut used = s.used.lock().unwrap_or_else(|e| e.into_inner());
        *used -= 1;
        s.freed.notify_one();
    }
}

/// The command running `rotorstate ARGS` in `dir` under the memory limit, in a process group of
/// its own (so that a hang can be killed whole); with `shell`, through `bash -c SHELL` where
/// `"$@"` is the command (`umask 022 && exec "$@"`).
pub fn command(dir: &Path, args: &[String], shell: Option<&str>) -> Command {
    use std::os::unix::process::CommandExt;
    let mut argv: Vec<String> = Vec::new();
    if have_prlimit() {
        argv.push("prlimit".into());
        argv.push(format!("--as={}", memory_limit()));
        argv.push("--core=0".into());
        argv.push("--".into());
    }
    argv.push(BIN.into());
    argv.extend(args.iter().cloned());
    let mut cmd = match shell {
        Some(script) => {
            let mut c = Command::new("bash");
            c.arg("-c").arg(script).arg("bash");
            c.args(&argv);
            c
        }
        None => {
            let mut c = Command::new(&argv[0]);
            c.args(&argv[1..]);
            c
        }
    };
    cmd.current_dir(dir)
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE")
        .stdin(Stdio::null())
        .process_group(0);
    cmd
}

/// `command` under `umask U` (octal digits).
pub fn command_with_umask(dir: &Path, args: &[String], umask: &str) -> Command {
    command(dir, args, Some(&format!("umask {umask} && exec \"$@\"")))
}

/// Kill a child's whole process group (the child leads it: see [`command`]).
fn kill_group(child: &mut Child) {
    let _ = Command::new("kill")
        .args(["-s", "KILL", "--", &format!("-{}", child.id())])
        .stderr(Stdio::null())
        .status();
    let _ = child.kill();
}

fn drain(mut r: impl Read + Send + 'static) -> std::thread::JoinHandle<Vec<u8>> {
    std::thread::spawn(move || {
        let mut kept = Vec::new();
        let mut buf = [0u8; 65536];
        loop {
            match r.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => {
                    if kept.len() < 4 << 20 {
                        kept.extend_from_slice(&buf[..n]);
                    }
                }
            }
        }
        kept
    })
}

/// Wait for a child up to `limit`; kill it past that.
pub fn wait_bounded(child: &mut Child, limit: Duration) -> Status {
    let start = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(st)) => {
                return match (st.code(), st.signal()) {
                    (Some(c), _) => Status::Code(c),
                    (None, Some(s)) => Status::Signal(s),
                    _ => Status::Code(-1),
                }
            }
            Ok(None) => {}
            Err(_) => return Status::Code(-1),
        }
        if start.elapsed() > limit {
            kill_group(child);
            let _ = child.wait();
            return Status::Hang;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Run a prepared command to the end (bounded), collecting its output.
pub fn run_command(mut cmd: Command, limit: Duration) -> Outcome {
    cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
    let start = Instant::now();
    let mut child = match cmd.spawn() {
        Ok(c) => c,
        Err(e) => {
            return Outcome {
                status: Status::Code(-1),
                stdout: String::new(),
                stderr: format!("(could not start the child: {e})"),
                elapsed: Duration::ZERO,
            }
        }
    };
    let out = drain(child.stdout.take().expect("piped stdout"));
    let errs = drain(child.stderr.take().expect("piped stderr"));
    let status = wait_bounded(&mut child, limit);
    let elapsed = start.elapsed();
    Outcome {
        status,
        stdout: String::from_utf8_lossy(&out.join().unwrap_or_default()).into_owned(),
        stderr: String::from_utf8_lossy(&errs.join().unwrap_or_default()).into_owned(),
        elapsed,
    }
}

// ---------------------------------------------------------------------------------------------
// Judging
// ---------------------------------------------------------------------------------------------

fn lines(s: &str) -> Vec<&str> {
    s.lines().filter(|l| !l.trim().is_empty()).collect()
}

/// Whether a message names a needle: case-insensitive, blanks ignored (`-1s` is `-1 s`); an
/// option needle (`--error-bound`) also matches the field it sets spelt without dashes,
/// underscores or blanks (`error_bound`, `critical F` for `--critical-f`).
fn has(haystack: &str, needle: &str) -> bool {
    let h = haystack.to_lowercase();
    let n = needle.to_lowercase();
    let squash = |s: &str, drop: &[char]| -> String {
        s.chars()
            .filter(|c| !c.is_whitespace() && !drop.contains(c))
            .collect()
    };
    if h.contains(&n) || squash(&h, &[]).contains(&squash(&n, &[])) {
        return true;
    }
    // A number named in another notation (`1e12` written 1000000000000; the 300-digit form of
    // 1e300 fails the digit-run rule of `judge_error` instead).
    if let Ok(want) = n.parse::<f64>() {
        if want.is_finite() && numbers(&h).any(|x| (x - want).abs() <= 1e-12 * want.abs()) {
            return true;
        }
    }
    match n.strip_prefix("--") {
        Some(opt) => squash(&h, &['-', '_']).contains(&squash(opt, &['-', '_'])),
        None => false,
    }
}

/// The numbers written in a text.
fn numbers(text: &str) -> impl Iterator<Item = f64> + '_ {
    text.split(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-')))
        .filter_map(|t| t.trim_end_matches('.').parse::<f64>().ok())
}

/// Why an outcome is not a clear error: exit 1, one `error: ` line naming every needle, no
/// repeated phrase, no 300-digit numbers, not a refusal by running out of memory.
pub fn judge_error(o: &Outcome, needles: &[String]) -> Vec<String> {
    let mut why = Vec::new();
    if o.status != Status::Code(1) {
        why.push(format!("{}, expected exit 1", o.status));
    }
    let ls = lines(&o.stderr);
    if ls.len() != 1 {
        why.push(format!(
            "{} lines on stderr, expected exactly one",
            ls.len()
        ));
    }
    let first = ls.first().copied().unwrap_or("");
    if !first.starts_with("error: ") {
        why.push("stderr does not begin with `error: `".into());
    }
    if o.stderr.contains("panicked") {
        why.push("panic message on stderr".into());
    }
    for n in needles {
        if let Some(not) = n.strip_prefix('!') {
            if has(&o.stderr, not) {
                why.push(format!("message mentions {not:?}, which it must not"));
            }
        } else if !has(first, n) {
            why.push(format!("message does not name {n:?}"));
        }
    }
    // A refusal by exhaustion is no refusal: without the suite's memory limit the run would
    // have eaten the machine.
    if has(first, "out of memory") || has(first, "memory allocation") {
        why.push("refused only when it ran out of memory (under the suite's limit)".into());
    }
    // Messages: a phrase said twice ("No such file…: No such file…"), or a huge number written
    // out as hundreds of digits.
    let parts: Vec<&str> = first.split(": ").map(str::trim).collect();
    for (i, p) in parts.iter().enumerate() {
        if p.len() >= 12 && parts[i + 1..].contains(p) {
            why.push(format!("message repeats itself ({p:?})"));
            break;
        }
    }
    let mut run = 0;
    let mut longest = 0;
    for c in first.chars() {
        run = if c.is_ascii_digit() { run + 1 } else { 0 };
        longest = longest.max(run);
    }
    if longest > 30 {
        why.push(format!("message writes a number with {longest} digits"));
    }
    why
}

/// Why an outcome is not a result with a warning.
pub fn judge_warning(o: &Outcome, needles: &[String]) -> Vec<String> {
    let mut why = Vec::new();
    if o.status != Status::Code(0) {
        why.push(format!("{}, expected exit 0 with a warning", o.status));
    }
    if o.stdout.trim().is_empty() {
        why.push("no result on stdout".into());
    }
    let ls = lines(&o.stderr);
    if ls.iter().any(|l| l.starts_with("error")) {
        why.push("an error line on stderr".into());
    }
    if o.stderr.contains("panicked") {
        why.push("panic message on stderr".into());
    }
    let warnings: Vec<&&str> = ls.iter().filter(|l| l.starts_with("warning: ")).collect();
    if warnings.is_empty() {
        why.push("no `warning: ` line on stderr".into());
    } else {
        for n in needles {
            if !warnings.iter().any(|w| has(w, n)) {
                why.push(format!("no warning names {n:?}"));
            }
        }
    }
    why
}

/// The judgement of one case, given its outcome and the directory before and after.
pub fn judge(
    c: &Case,
    o: &Outcome,
    dir: &Path,
    before: &BTreeMap<PathBuf, Entry>,
    after: &BTreeMap<PathBuf, Entry>,
) -> Vec<String> {
    let (changed, created) = compare(before, after);
    let mut why: Vec<String> = changed;
    let leftovers: Vec<&PathBuf> = created.iter().filter(|p| is_leftover(p)).collect();
    let created_list = |v: &[PathBuf]| {
        v.iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let error_side = |why: &mut Vec<String>, needles: &[String]| {
        why.extend(judge_error(o, needles));
        if !created.is_empty() {
            why.push(format!(
                "created {} despite the error",
                created_list(&created)
            ));
        }
    };
    let clean = |why: &mut Vec<String>| {
        if !leftovers.is_empty() {
            why.push(format!(
                "leftovers {}",
                leftovers
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
    };
    match &c.expect {
        Expect::Error(n) => error_side(&mut why, n),
        Expect::Warning(n) => {
            why.extend(judge_warning(o, n));
            clean(&mut why);
        }
        Expect::ErrorOrWarning(n) => {
            let mut as_error = Vec::new();
            error_side(&mut as_error, n);
            let mut as_warning = judge_warning(o, n);
            clean(&mut as_warning);
            if !as_error.is_empty() && !as_warning.is_empty() {
                why.push("neither a clear error nor a result with a warning:".into());
                let pick = if o.status == Status::Code(0) {
                    as_warning
                } else {
                    as_error
                };
                why.extend(pick);
            }
        }
        Expect::Success(check) => {
            if o.status != Status::Code(0) {
                why.push(format!("{}, expected exit 0", o.status));
            }
            if o.stderr.contains("panicked") {
                why.push("panic message on stderr".into());
            }
            clean(&mut why);
            if o.status == Status::Code(0) {
                if let Err(e) = check(o, dir) {
                    why.push(e);
                }
            }
        }
        Expect::ErrorOrSuccess(n, check) => {
            if o.status == Status::Code(0) {
                if o.stderr.contains("panicked") {
                    why.push("panic message on stderr".into());
                }
                clean(&mut why);
                if let Err(e) = check(o, dir) {
                    why.push(e);
                }
            } else {
                error_side(&mut why, n);
            }
        }
    }
    why
}

// ---------------------------------------------------------------------------------------------
// Reporting
// ---------------------------------------------------------------------------------------------

/// A case that did not do what its class requires.
pub struct Failure {
    /// Case name.
    pub name: String,
    /// The command line.
    pub line: String,
    /// How it ended and how long it took.
    pub status: String,
    /// The reasons.
    pub why: Vec<String>,
    /// The start of stderr.
    pub stderr: String,
}

/// The subcommand a command line runs (`identify arx`, `spectrum psd`, `blade`).
pub fn subcommand(args: &[String]) -> String {
    match args.first().map(String::as_str) {
        Some(s @ ("identify" | "spectrum" | "daq" | "calibrate" | "import" | "preset")) => {
            format!("{s} {}", args.get(1).map(String::as_str).unwrap_or(""))
        }
        Some(s) => s.to_string(),
        None => String::new(),
    }
}

/// One line per case to the `BAD_INPUT_REPORT` file, if set.
pub fn record(class: &str, sub: &str, name: &str, failure: Option<&Failure>, status: &str) {
    let Ok(path) = std::env::var("BAD_INPUT_REPORT") else {
        return;
    };
    let first = failure
        .map(|f| f.stderr.lines().next().unwrap_or("").to_string())
        .unwrap_or_default();
    let why = failure.map(|f| f.why.join("; ")).unwrap_or_default();
    let line = format!(
        "{class}\t{sub}\t{name}\t{}\t{status}\t{why}\t{first}\n",
        if failure.is_some() { "FAIL" } else { "PASS" }
    );
    use std::io::Write;
    static LOCK: Mutex<()> = Mutex::new(());
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if let Ok(mut f) = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
    {
        let _ = f.write_all(line.as_bytes());
    }
}

fn shell_line(args: &[String]) -> String {
    let quoted: Vec<String> = args
        .iter()
        .map(|a| {
            if a.is_empty() || a.contains(|c: char| c.is_whitespace() || c == '"') {
                format!("'{a}'")
            } else {
                a.clone()
            }
        })
        .collect();
    format!("rotorstate {}", quoted.join(" "))
}

fn clip(s: &str, lines: usize, chars: usize) -> String {
    let mut out: String = s.lines().take(lines).collect::<Vec<_>>().join("\n      ");
    if out.chars().count() > chars {
        out = out.chars().take(chars).collect::<String>() + "…";
    }
    out
}

/// The cases known to fail today, `class<TAB>case` per line (`#` comments): defects of issue
/// #11 still open, listed so that the suite guards everything else. A listed case that fails is
/// reported as open; a listed case that passes fails the suite until it is taken off the list, so
/// the list can only shrink.
const OPEN_CASES: &str = include_str!("open_cases.txt");

fn is_open(class: &str, name: &str) -> bool {
    OPEN_CASES
        .lines()
        .filter(|l| !l.trim_start().starts_with('#'))
        .filter_map(|l| l.split_once('\t'))
        .any(|(c, n)| c.trim() == class && n.trim() == name)
}

/// Panic with every failure of a class that is not on the open list (and with every listed
/// case that now passes), or print its tally.
pub fn conclude_with(class: &str, total: usize, names: &[String], mut failures: Vec<Failure>) {
    failures.sort_by(|a, b| a.name.cmp(&b.name));
    let (open, mut failures): (Vec<Failure>, Vec<Failure>) =
        failures.into_iter().partition(|f| is_open(class, &f.name));
    let fixed: Vec<&String> = names
        .iter()
        .filter(|n| is_open(class, n) && !open.iter().any(|f| &f.name == *n))
        .collect();
    println!(
        "bad-input class {class}: {total} cases, {} pass, {} fail, {} open (known, listed in open_cases.txt)",
        total - failures.len() - open.len(),
        failures.len(),
        open.len()
    );
    for f in &open {
        println!("  open: [{}] {} — {}", f.name, f.line, f.why.join("; "));
    }
    for n in fixed {
        failures.push(Failure {
            name: n.clone(),
            line: String::new(),
            status: "passes".into(),
            why: vec!["listed in open_cases.txt but passes now: take it off the list".into()],
            stderr: String::new(),
        });
    }
    conclude(class, total, failures);
}

/// Panic with every failure of a class.
fn conclude(class: &str, total: usize, mut failures: Vec<Failure>) {
    failures.sort_by(|a, b| a.name.cmp(&b.name));
    if failures.is_empty() {
        return;
    }
    let mut msg = format!(
        "\n{} of {total} `{class}` cases fail their class:\n",
        failures.len()
    );
    for f in &failures {
        msg.push_str(&format!(
            "\n  [{}] {}\n    {}\n    why: {}\n    stderr: {}\n",
            f.name,
            f.line,
            f.status,
            f.why.join("; "),
            clip(&f.stderr, 3, 600)
        ));
    }
    panic!("{msg}");
}

/// Run one case in a fresh directory and judge it.
pub fn run_case(class: &str, fixtures: &Path, c: &Case) -> Option<Failure> {
    let dir = tempfile::Builder::new()
        .prefix("bad-input-")
        .tempdir()
        .expect("temporary directory");
    let line = shell_line(&c.args);
    let fail = |status: String, why: Vec<String>, stderr: String| Failure {
        name: c.name.clone(),
        line: line.clone(),
        status,
        why,
        stderr,
    };
    if let Err(e) = set_up(dir.path(), fixtures, &c.setup) {
        let f = fail("not run".into(), vec![e], String::new());
        record(class, &subcommand(&c.args), &c.name, Some(&f), "not run");
        return Some(f);
    }
    let before = snapshot(dir.path());
    let outcome = {
        let _permit = Permit::take();
        run_command(
            command(dir.path(), &c.args, None),
            c.timeout.unwrap_or_else(timeout),
        )
    };
    let after = snapshot(dir.path());
    let why = judge(c, &outcome, dir.path(), &before, &after);
    let status = format!(
        "{} in {:.1} s",
        outcome.status,
        outcome.elapsed.as_secs_f64()
    );
    let failure = (!why.is_empty()).then(|| fail(status.clone(), why, outcome.stderr.clone()));
    record(
        class,
        &subcommand(&c.args),
        &c.name,
        failure.as_ref(),
        &status,
    );
    failure
}

fn selected(name: &str) -> bool {
    std::env::var("BAD_INPUT_ONLY").map_or(true, |s| name.contains(&s))
}

/// Run every case of a class in parallel and report all failures at the end.
pub fn run_class(class: &str, fixtures: &Path, cases: Vec<Case>) {
    let mut names = std::collections::BTreeSet::new();
    for c in &cases {
        assert!(names.insert(c.name.clone()), "duplicate case {}", c.name);
    }
    let cases: Vec<Case> = cases.into_iter().filter(|c| selected(&c.name)).collect();
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs().min(cases.len()) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(c) = cases.get(i) else { break };
                if let Some(f) = run_case(class, fixtures, c) {
                    failures.lock().unwrap_or_else(|e| e.into_inner()).push(f);
                }
            });
        }
    });
    let names: Vec<String> = cases.iter().map(|c| c.name.clone()).collect();
    conclude_with(
        class,
        cases.len(),
        &names,
        failures.into_inner().unwrap_or_else(|e| e.into_inner()),
    );
}

/// Run custom scenarios (each returning its failure reasons) in parallel and report them.
pub fn run_scenarios(class: &str, scenarios: Vec<Scenario>) {
    let scenarios: Vec<Scenario> = scenarios
        .into_iter()
        .filter(|s| selected(&s.name))
        .collect();
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs().min(scenarios.len()) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(sc) = scenarios.get(i) else { break };
                let r = (sc.run)();
                let failure = (!r.why.is_empty()).then(|| Failure {
                    name: sc.name.clone(),
                    line: shell_line(&sc.args),
                    status: r.status.clone(),
                    why: r.why.clone(),
                    stderr: r.stderr.clone(),
                });
                record(
                    class,
                    &subcommand(&sc.args),
                    &sc.name,
                    failure.as_ref(),
                    &r.status,
                );
                if let Some(f) = failure {
                    failures.lock().unwrap_or_else(|e| e.into_inner()).push(f);
                }
            });
        }
    });
    let names: Vec<String> = scenarios.iter().map(|s| s.name.clone()).collect();
    conclude_with(
        class,
        scenarios.len(),
        &names,
        failures.into_inner().unwrap_or_else(|e| e.into_inner()),
    );
}

/// What a custom scenario found.
pub struct ScenarioResult {
    /// How the child ended.
    pub status: String,
    /// Reasons it fails its class (empty: pass).
    pub why: Vec<String>,
    /// The child's stderr.
    pub stderr: String,
}

/// A case that needs more than one run of the binary (interrupts, broken pipes, umask).
pub struct Scenario {
    /// Unique name.
    pub name: String,
    /// The main command line (for the report).
    pub args: Vec<String>,
    /// The scenario.
    pub run: Box<dyn Fn() -> ScenarioResult + Send + Sync>,
}
