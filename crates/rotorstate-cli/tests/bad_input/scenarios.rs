//! The cases that need more than a command line: a child interrupted mid-write (SIGINT,
//! SIGTERM), a child whose stdout reader goes away (broken pipe), and the modes of the files a
//! child writes under a umask.

use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use super::harness::*;

fn scenario(
    name: &str,
    line: &str,
    run: impl Fn(&[String]) -> ScenarioResult + Send + Sync + 'static,
) -> Scenario {
    let args = split(line);
    let a = args.clone();
    Scenario {
        name: name.to_string(),
        args,
        run: Box::new(move || run(&a)),
    }
}

fn result(status: impl Into<String>, why: Vec<String>, stderr: String) -> ScenarioResult {
    ScenarioResult {
        status: status.into(),
        why,
        stderr,
    }
}

// ---------------------------------------------------------------------------------------------
// Interrupts
// ---------------------------------------------------------------------------------------------

/// When to send the signal: once a `.rotorstate-*` temporary exists (a file holding at least
/// `min_bytes`, or a directory) — the child is then writing its output.
#[derive(Clone, Copy)]
enum Trigger {
    TempFile { min_bytes: u64 },
    TempDir,
}

fn temporary(dir: &Path, t: Trigger) -> Option<PathBuf> {
    for e in std::fs::read_dir(dir).ok()?.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        if !name.starts_with(".rotorstate-") {
            continue;
        }
        let md = e.metadata().ok()?;
        match t {
            Trigger::TempFile { min_bytes } if md.is_file() && md.len() >= min_bytes => {
                return Some(e.path())
            }
            Trigger::TempDir if md.is_dir() => return Some(e.path()),
            _ => {}
        }
    }
    None
}

struct Interrupt {
    name: &'static str,
    line: String,
    setup: Vec<Fx>,
    signal: &'static str,
    trigger: Trigger,
    /// How long the child may take to start writing.
    start_limit: Duration,
}

fn interrupt(fixtures: &Path, i: Interrupt) -> Scenario {
    let fixtures = fixtures.to_path_buf();
    let Interrupt {
        name,
        line,
        setup,
        signal,
        trigger,
        start_limit,
    } = i;
    scenario(name, &line, move |args| {
        let dir = tempfile::Builder::new()
            .prefix("bad-input-")
            .tempdir()
            .expect("temporary directory");
        if let Err(e) = set_up(dir.path(), &fixtures, &setup) {
            return result("not run", vec![e], String::new());
        }
        let before = snapshot(dir.path());
        let _permit = Permit::take();
        let mut cmd = command(dir.path(), args, None);
        cmd.stdout(Stdio::null()).stderr(Stdio::piped());
        let mut child = match cmd.spawn() {
            Ok(c) => c,
            Err(e) => return result("not run", vec![e.to_string()], String::new()),
        };
        let mut stderr_pipe = child.stderr.take().expect("piped stderr");
        let errs = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = std::io::Read::read_to_string(&mut stderr_pipe, &mut s);
            s
        });
        let start = Instant::now();
        let mut why = Vec::new();
        let mut signalled = false;
        loop {
            if let Ok(Some(_)) = child.try_wait() {
                why.push("ended before it was seen writing: could not interrupt it".into());
                break;
            }
            if temporary(dir.path(), trigger).is_some() {
                // Let it write a little more, then interrupt it mid-write.
                std::thread::sleep(Duration::from_millis(
                    if matches!(trigger, Trigger::TempDir) {
                        0
                    } else {
                        300
                    },
                ));
                let ok = std::process::Command::new("kill")
                    .args(["-s", signal, &child.id().to_string()])
                    .status()
                    .map(|s| s.success())
                    .unwrap_or(false);
                if !ok {
                    why.push(format!("could not send SIG{signal}"));
                }
                signalled = true;
                break;
            }
            if start.elapsed() > start_limit {
                why.push(format!(
                    "no .rotorstate-* temporary appeared within {} s",
                    start_limit.as_secs()
                ));
                let _ = child.kill();
                break;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        let status = wait_bounded(&mut child, timeout());
        let stderr = errs.join().unwrap_or_default();
        if signalled {
            match status {
                Status::Hang => why.push(format!(
                    "still running {} s after SIG{signal}",
                    timeout().as_secs()
                )),
                Status::Code(0) => why
                    .push("exit 0 after the interrupt: an interrupted run is not a success".into()),
                Status::Code(101) => why.push("panicked".into()),
                Status::Signal(s) if s != 2 && s != 15 => why.push(format!("{status}")),
                _ => {}
            }
        }
        if stderr.contains("panicked") {
            why.push("panic message on stderr".into());
        }
        let after = snapshot(dir.path());
        let (changed, created) = compare(&before, &after);
        why.extend(changed);
        if !created.is_empty() {
            let (tmp, out): (Vec<&PathBuf>, Vec<&PathBuf>) = created.iter().partition(|p| {
                p.components()
                    .any(|c| c.as_os_str().to_string_lossy().starts_with(".rotorstate-"))
            });
            if !tmp.is_empty() {
                why.push(format!(
                    "leftovers {}",
                    tmp.iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
            if !out.is_empty() {
                why.push(format!(
                    "partial output {}",
                    out.iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
        }
        result(
            format!(
                "{status} after SIG{signal} at {:.1} s",
                start.elapsed().as_secs_f64()
            ),
            why,
            stderr,
        )
    })
}

/// `simulate` (long record, Parquet and CSV) and `study` killed with SIGINT and SIGTERM while
/// writing: no `.rotorstate-*` leftovers, no partial output, a previous output untouched.
pub fn interrupts(fixtures: &Path) -> Vec<Scenario> {
    let previous = |name: &str| -> Vec<Fx> {
        vec![
            cp("rotor.toml"),
            text(name, "the previous run, which must survive\n"),
            text(&format!("{name}.json"), "{\"previous\": true}\n"),
        ]
    };
    let sim = |out: &str| {
        format!("simulate --config rotor.toml --duration 3600s --rate 1000 --out {out}")
    };
    let file = Trigger::TempFile { min_bytes: 1 };
    let study_limit = Duration::from_secs(180);
    let sim_limit = Duration::from_secs(30);
    vec![
        interrupt(
            fixtures,
            Interrupt {
                name: "simulate-parquet-sigint",
                line: sim("run.parquet"),
                setup: vec![cp("rotor.toml")],
                signal: "INT",
                trigger: file,
                start_limit: sim_limit,
            },
        ),
        interrupt(
            fixtures,
            Interrupt {
                name: "simulate-parquet-sigterm-keeps-previous-output",
                line: sim("run.parquet"),
                setup: previous("run.parquet"),
                signal: "TERM",
                trigger: file,
                start_limit: sim_limit,
            },
        ),
        interrupt(
            fixtures,
            Interrupt {
                name: "simulate-csv-sigint-keeps-previous-output",
                line: sim("run.csv"),
                setup: previous("run.csv"),
                signal: "INT",
                trigger: file,
                start_limit: sim_limit,
            },
        ),
        interrupt(
            fixtures,
            Interrupt {
                name: "simulate-csv-sigterm",
                line: sim("run.csv"),
                setup: vec![cp("rotor.toml")],
                signal: "TERM",
                trigger: file,
                start_limit: sim_limit,
            },
        ),
        interrupt(
            fixtures,
            Interrupt {
                name: "study-sigint-keeps-previous-empty-dir",
                line: "study --quick --out rep".into(),
                setup: vec![mkdir("rep")],
                signal: "INT",
                trigger: Trigger::TempDir,
                start_limit: study_limit,
            },
        ),
        interrupt(
            fixtures,
            Interrupt {
                name: "study-sigterm",
                line: "study --quick --preset prdl --out rep".into(),
                setup: vec![],
                signal: "TERM",
                trigger: Trigger::TempDir,
                start_limit: study_limit,
            },
        ),
    ]
}

// ---------------------------------------------------------------------------------------------
// Broken pipes
// ---------------------------------------------------------------------------------------------

/// `rotorstate … | head -c N`: the reader reads `read` bytes and goes away; with `read = 0` the
/// reader is gone before the child starts (`bash -c '(sleep 0.3; exec …) | true'`). The child
/// must exit quietly (status 0, 141 or SIGPIPE; nothing on stderr), as grep does.
fn broken_pipe(fixtures: &Path, name: &str, line: &str, setup: Vec<Fx>, read: usize) -> Scenario {
    let fixtures = fixtures.to_path_buf();
    scenario(name, line, move |args| {
        let dir = tempfile::Builder::new()
            .prefix("bad-input-")
            .tempdir()
            .expect("temporary directory");
        if let Err(e) = set_up(dir.path(), &fixtures, &setup) {
            return result("not run", vec![e], String::new());
        }
        let _permit = Permit::take();
        let status;
        let stderr;
        if read == 0 {
            let o = run_command(
                command(
                    dir.path(),
                    args,
                    Some("(sleep 0.3; exec \"$@\") | true; exit \"${PIPESTATUS[0]}\""),
                ),
                timeout(),
            );
            status = o.status;
            stderr = o.stderr;
        } else {
            let mut cmd = command(dir.path(), args, None);
            cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
            let mut child = match cmd.spawn() {
                Ok(c) => c,
                Err(e) => return result("not run", vec![e.to_string()], String::new()),
            };
            let mut out = child.stdout.take().expect("piped stdout");
            let mut buf = vec![0u8; read];
            let _ = std::io::Read::read_exact(&mut out, &mut buf);
            drop(out);
            let mut stderr_pipe = child.stderr.take().expect("piped stderr");
            let errs = std::thread::spawn(move || {
                let mut s = String::new();
                let _ = std::io::Read::read_to_string(&mut stderr_pipe, &mut s);
                s
            });
            status = wait_bounded(&mut child, timeout());
            stderr = errs.join().unwrap_or_default();
        }
        let mut why = Vec::new();
        match status {
            Status::Code(0) | Status::Code(141) | Status::Signal(13) => {}
            s => why.push(format!("{s}, expected a quiet exit (0, 141 or SIGPIPE)")),
        }
        if !stderr.trim().is_empty() {
            why.push(if stderr.contains("panicked") {
                "panic message on stderr".into()
            } else {
                "message on stderr".into()
            });
        }
        result(status.to_string(), why, stderr)
    })
}

/// Every command that prints, with its stdout reader gone.
pub fn broken_pipes(fixtures: &Path) -> Vec<Scenario> {
    let f = fixtures;
    vec![
        broken_pipe(f, "blade-json", "blade --json", vec![], 0),
        broken_pipe(f, "blade-table", "blade", vec![], 0),
        broken_pipe(
            f,
            "campbell-json-head-c-1",
            "campbell --points 10000 --json",
            vec![],
            1,
        ),
        broken_pipe(f, "sensors-json", "sensors --json", vec![], 0),
        broken_pipe(
            f,
            "design-filter-json",
            "design-filter --sensors 0.9 --json",
            vec![],
            0,
        ),
        broken_pipe(f, "spillover-json", "spillover --json", vec![], 0),
        broken_pipe(
            f,
            "place-json",
            "place --count 1 --grid 10 --json",
            vec![],
            0,
        ),
        broken_pipe(
            f,
            "fit-shape-json",
            "fit-shape shape.csv --json",
            vec![cp("shape.csv")],
            0,
        ),
        broken_pipe(
            f,
            "identify-arx-json",
            "identify arx --input io.csv --y y --u u --orders 2,2,1 --json",
            vec![cp("io.csv")],
            0,
        ),
        broken_pipe(
            f,
            "spectrum-psd-json",
            "spectrum psd --input sim.csv --x b1_q1 --nperseg 1024 --json",
            vec![cp("sim.csv")],
            0,
        ),
        broken_pipe(
            f,
            "daq-decode-json",
            "daq decode run.pcm --json",
            vec![cp("run.pcm")],
            0,
        ),
        broken_pipe(
            f,
            "daq-channels",
            "daq channels run.tag",
            vec![cp("run.tag")],
            0,
        ),
        broken_pipe(
            f,
            "calibrate-json",
            "calibrate balance cal.csv --json",
            vec![cp("cal.csv")],
            0,
        ),
        broken_pipe(
            f,
            "modal-test-json",
            "modal-test --input hits.csv --json",
            vec![cp("hits.csv")],
            0,
        ),
        broken_pipe(
            f,
            "import-elastodyn",
            "import elastodyn blade.dat",
            vec![cp("blade.dat")],
            0,
        ),
        broken_pipe(f, "preset-show", "preset show bittanti-lovera", vec![], 0),
        broken_pipe(f, "preset-list", "preset list", vec![], 0),
        broken_pipe(
            f,
            "simulate",
            "simulate --config rotor.toml --duration 0.5s --rate 200 --out o.csv",
            vec![cp("rotor.toml")],
            0,
        ),
        broken_pipe(f, "help", "--help", vec![], 0),
    ]
}

// ---------------------------------------------------------------------------------------------
// Umask
// ---------------------------------------------------------------------------------------------

/// Run under `umask U`: it must succeed, and every file and directory it creates must have mode
/// `0666 & !U` (files) or `0777 & !U` (directories).
fn under_umask(
    fixtures: &Path,
    name: &str,
    line: &str,
    setup: Vec<Fx>,
    umask: u32,
    limit: Duration,
) -> Scenario {
    let fixtures = fixtures.to_path_buf();
    scenario(name, line, move |args| {
        let dir = tempfile::Builder::new()
            .prefix("bad-input-")
            .tempdir()
            .expect("temporary directory");
        if let Err(e) = set_up(dir.path(), &fixtures, &setup) {
            return result("not run", vec![e], String::new());
        }
        let before = snapshot(dir.path());
        let o = {
            let _permit = Permit::take();
            run_command(
                command_with_umask(dir.path(), args, &format!("{umask:03o}")),
                limit,
            )
        };
        let mut why = Vec::new();
        if o.status != Status::Code(0) {
            why.push(format!("{}, expected exit 0", o.status));
        }
        let after = snapshot(dir.path());
        let (changed, created) = compare(&before, &after);
        why.extend(changed);
        if created.is_empty() && o.status == Status::Code(0) {
            why.push("wrote nothing".into());
        }
        for p in &created {
            let Ok(md) = std::fs::symlink_metadata(dir.path().join(p)) else {
                continue;
            };
            let mode = md.mode() & 0o777;
            let want = if md.is_dir() {
                0o777 & !umask
            } else {
                0o666 & !umask
            };
            if mode != want {
                why.push(format!(
                    "{} has mode {mode:03o}, expected {want:03o} under umask {umask:03o}",
                    p.display()
                ));
            }
        }
        result(
            format!("{} in {:.1} s", o.status, o.elapsed.as_secs_f64()),
            why,
            o.stderr,
        )
    })
}

/// Every writer under umask 022 (and a few under 027 and 077).
pub fn umask(fixtures: &Path) -> Vec<Scenario> {
    let f = fixtures;
    let t = timeout();
    let sim = || vec![cp("sim.csv"), cp("sim.csv.json")];
    vec![
        under_umask(
            f,
            "simulate-csv-022",
            "simulate --config rotor.toml --duration 0.5s --rate 200 --out o.csv",
            vec![cp("rotor.toml")],
            0o022,
            t,
        ),
        under_umask(
            f,
            "simulate-parquet-022",
            "simulate --config rotor.toml --duration 0.5s --rate 200 --out o.parquet",
            vec![cp("rotor.toml")],
            0o022,
            t,
        ),
        under_umask(
            f,
            "simulate-parquet-027",
            "simulate --config rotor.toml --duration 0.5s --rate 200 --out o.parquet",
            vec![cp("rotor.toml")],
            0o027,
            t,
        ),
        under_umask(
            f,
            "simulate-csv-077",
            "simulate --config rotor.toml --duration 0.5s --rate 200 --out o.csv",
            vec![cp("rotor.toml")],
            0o077,
            t,
        ),
        under_umask(
            f,
            "estimate-022",
            "estimate --method inverse --input sim.csv --out e.parquet",
            sim(),
            0o022,
            t,
        ),
        under_umask(
            f,
            "spectrum-022",
            "spectrum psd --input io.csv --x u --nperseg 256 --out psd.csv",
            vec![cp("io.csv")],
            0o022,
            t,
        ),
        under_umask(
            f,
            "campbell-svg-022",
            "campbell --points 20 --svg c.svg",
            vec![],
            0o022,
            t,
        ),
        under_umask(
            f,
            "spillover-svg-022",
            "spillover --svg s.svg",
            vec![],
            0o022,
            t,
        ),
        under_umask(
            f,
            "calibrate-022",
            "calibrate balance cal.csv --apply run.csv --out loads.csv",
            vec![cp("cal.csv"), cp("run.csv")],
            0o022,
            t,
        ),
        under_umask(
            f,
            "modal-test-022",
            "modal-test --input hits.csv --out s.toml --frf-out f.uff",
            vec![cp("hits.csv")],
            0o022,
            t,
        ),
        under_umask(
            f,
            "daq-decode-022",
            "daq decode run.pcm --out f.parquet",
            vec![cp("run.pcm")],
            0o022,
            t,
        ),
        under_umask(
            f,
            "daq-channels-022",
            "daq channels run.tag --out c.csv",
            vec![cp("run.tag")],
            0o022,
            t,
        ),
        under_umask(
            f,
            "identify-plots-022",
            "identify arx --input io.csv --y y --u u --orders 2,2,1 --plots plots",
            vec![cp("io.csv")],
            0o022,
            t,
        ),
        under_umask(
            f,
            "study-022",
            "study --quick --preset prdl --out rep",
            vec![],
            0o022,
            Duration::from_secs(180),
        ),
    ]
}
