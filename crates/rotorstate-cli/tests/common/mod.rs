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
