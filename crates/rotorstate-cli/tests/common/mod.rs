//! Running the `rotorstate` binary as a user does, shared by the CLI tests.

#![allow(dead_code)]

use std::process::Command;

#[path = "../../../rotorstate/src/testing/zip_eq.rs"]
mod zip_eq;
#[allow(unused_imports)] // not every CLI test compares sequences
pub use zip_eq::zip_eq;

/// Run `rotorstate ARGS`: exit status, stdout, stderr.
pub fn rotorstate(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rotorstate"))
        .args(args)
        .output()
        .expect("run rotorstate");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Run `rotorstate ARGS` expecting success and JSON on stdout.
pub fn json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = rotorstate(args);
    assert_eq!(code, 0, "{args:?} failed: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {out}"))
}

/// Run `rotorstate ARGS` expecting a bad-input refusal: exit status 1, no stdout, and exactly
/// one line on stderr, which contains every one of `needles`. Returns that line.
pub fn refused(args: &[&str], needles: &[&str]) -> String {
    let (code, out, err) = rotorstate(args);
    assert_eq!(
        code, 1,
        "{args:?} should fail with status 1: stdout {out} stderr {err}"
    );
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "{args:?}: one stderr line expected, got {err}"
    );
    assert!(lines[0].starts_with("error: "), "{args:?}: {err}");
    for n in needles {
        assert!(lines[0].contains(n), "{args:?}: {n:?} not in {err}");
    }
    lines[0].to_string()
}
