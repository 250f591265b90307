//! The layering of the core crate (docs/architecture.md, "Layers and data flow"): no module
//! imports a module later in the data flow. The test reads every source file under `src/`,
//! collects the top-level modules its (non-test) code names through `crate::…` (in `use` lines
//! and in paths inside code, grouped `use crate::{a::X, b::Y}` included) or through `super::…`
//! that climbs to the crate root, and fails for each name that comes later in [`ORDER`] than the
//! module the file belongs to. What it compares against is the order written below, not the
//! code's own imports.
//!
//! Test code is left out — `tests.rs` files, files under a `tests/` folder, items behind
//! `#[cfg(test)]` and the test-only `testing` module — because a test may build its inputs with
//! any module (the estimators' tests use the simulator) without the library depending on it.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The core's modules in the order data flows through them; a module may use only those before
/// it. A new module must be placed here.
const ORDER: &[&str] = &[
    // Foundations, used by everything and using nothing later: configuration errors and
    // quantities with units, quadrature and tables, polynomials and filters, the in-memory
    // record and its column names, spectra.
    "config",
    "numerics",
    "lti",
    "record",
    "spectral",
    // The blade model.
    "blade",
    // `modal_test` (impact tests) checks the blade model against a shaken blade: it fits the
    // blade's mode shapes and uses spectral estimates, and nothing of the rotor, the simulator or
    // the estimators; right after `blade` it cannot come to depend on them.
    "modal_test",
    "sensor",
    "rotor",
    "sim",
    // `daq` (telemetry, tagged words, channel maps, calibration) is the laboratory's source of
    // the accelerations that `sim` synthesises: it uses only the foundations today; beside `sim`
    // and before `estimate` it may later use the simulator (to synthesise recordings) and the
    // estimators may read what it produces, but it can never depend on an estimator.
    "daq",
    "estimate",
    "spillover",
    "placement",
    "ident",
    // The scenario: the whole configuration document (every module's section, presets,
    // `--set` overrides, the checked `Setup`). It gathers the sections of `blade` … `sim`, so it
    // sits above them; it is placed just before `study`, its only reader in the core, so that no
    // analysis module can come to depend on the configuration document.
    "scenario",
    "study",
    // The crate-wide `Error` gathers every module's error enum, so it comes last and no module
    // may use it.
    "error",
];

/// Modules compiled only for tests; any module's test code may use them.
const TEST_ONLY: &[&str] = &["testing"];

/// Items at the crate root that a module defines: a `#[macro_export]` macro lives at
/// `crate::name` but belongs to the module that defines it (and ranks with it).
const ROOT_ITEMS: &[(&str, &str)] = &[("avx_dispatch", "numerics")];

fn src_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("read src") {
        let path = entry.expect("dir entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The file's module path under `src/`: `sim/run.rs` → `["sim", "run"]`, `sim/mod.rs` →
/// `["sim"]`, `lib.rs` → `[]`.
fn module_path(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().expect("a file name");
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" {
        parts.push(stem.to_string());
    }
    parts
}

/// Whether the whole file is test code: a `tests.rs`, a file under a `tests/` folder, or the
/// test-only modules.
fn is_test_file(path: &[String]) -> bool {
    path.iter().any(|p| p == "tests")
        || path
            .first()
            .is_some_and(|m| TEST_ONLY.contains(&m.as_str()))
}

/// The code of `text` without comments and without the items behind `#[cfg(test)]` (an inline
/// `mod … { … }` up to its closing brace, or a one-line item).
fn library_code(text: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let mut code = String::new();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i].trim();
        if line.starts_with("#[cfg(test)]") {
            // Skip further attributes, then the item.
            i += 1;
            while i < lines.len() && lines[i].trim().starts_with("#[") {
                i += 1;
            }
            let mut depth = 0i64;
            while i < lines.len() {
                let l = strip_comment(lines[i]);
                depth += l.matches('{').count() as i64 - l.matches('}').count() as i64;
                i += 1;
                if depth <= 0 && (l.contains('}') || l.trim_end().ends_with(';')) {
                    break;
                }
            }
            continue;
        }
        code.push_str(strip_comment(lines[i]));
        code.push('\n');
        i += 1;
    }
    code
}

/// A line without its `//` comment (doc comments included); a `//` inside a string literal is
/// rare enough in this crate's `crate::` lines to be ignored.
fn strip_comment(line: &str) -> &str {
    match line.find("//") {
        Some(i) => &line[..i],
        None => line,
    }
}

/// The top-level modules `code` names through `crate::` paths or `super::` paths that reach the
/// crate root from a file at module path `path`.
fn imported_modules(code: &str, path: &[String]) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let bytes = code.as_bytes();
    let ident_at = |from: usize| -> String {
        code[from..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    // `crate::name` and `crate::{a, b::X, …}`.
    for (at, _) in code.match_indices("crate::") {
        let preceded = at > 0 && (bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_');
        if preceded {
            continue;
        }
        let rest = at + "crate::".len();
        if code[rest..].starts_with('{') {
            out.extend(group_heads(&code[rest..]));
        } else {
            out.insert(ident_at(rest));
        }
    }
    // `super::super::name` climbing to the crate root.
    for (at, _) in code.match_indices("super::") {
        let preceded = at > 0
            && (bytes[at - 1].is_ascii_alphanumeric()
                || bytes[at - 1] == b'_'
                || bytes[at - 1] == b':');
        if preceded {
            continue;
        }
        let mut pos = at;
        let mut ups = 0;
        while code[pos..].starts_with("super::") {
            ups += 1;
            pos += "super::".len();
        }
        if ups == path.len() {
            if code[pos..].starts_with('{') {
                out.extend(group_heads(&code[pos..]));
            } else {
                out.insert(ident_at(pos));
            }
        }
    }
    // `crate::Error` is the root re-export of `error::Error`.
    if out.remove("Error") {
        out.insert("error".to_string());
    }
    out.retain(|m| !m.is_empty() && m != "self");
    out
}

/// The first path segment of each item of a `{…}` use group (`{a::X, b, c::{Y, Z}}` → a, b, c).
fn group_heads(group: &str) -> Vec<String> {
    let mut heads = Vec::new();
    let mut depth = 0;
    let mut expect_head = false;
    let mut chars = group.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        match c {
            '{' => {
                depth += 1;
                expect_head = depth == 1;
            }
            '}' => {
                depth -= 1;
                if depth == 0 {
                    break;
                }
            }
            ',' if depth == 1 => expect_head = true,
            c if expect_head && (c.is_alphanumeric() || c == '_') => {
                let name: String = group[i..]
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                for _ in 1..name.chars().count() {
                    chars.next();
                }
                heads.push(name);
                expect_head = false;
            }
            _ => {}
        }
    }
    heads
}

#[test]
fn no_module_imports_one_later_in_the_data_flow() {
    let src = src_dir();
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    assert!(files.len() > 50, "found only {} source files", files.len());
    let rank = |m: &str| ORDER.iter().position(|o| *o == m);
    let mut problems = Vec::new();
    let mut checked = 0;
    for file in &files {
        let rel = file.strip_prefix(&src).expect("under src");
        let path = module_path(rel);
        if is_test_file(&path) {
            continue;
        }
        let text = std::fs::read_to_string(file).expect("read source");
        let code = library_code(&text);
        let used = imported_modules(&code, &path);
        let Some(own) = path.first() else {
            // lib.rs declares and re-exports.
            continue;
        };
        let Some(own_rank) = rank(own) else {
            problems.push(format!(
                "{}: module `{own}` is not in ORDER; place it in the data flow",
                rel.display()
            ));
            continue;
        };
        checked += 1;
        for m in used {
            let m = ROOT_ITEMS
                .iter()
                .find(|(item, _)| *item == m)
                .map_or(m, |(_, module)| module.to_string());
            if m == *own || TEST_ONLY.contains(&m.as_str()) {
                continue;
            }
            match rank(&m) {
                None => problems.push(format!(
                    "{}: uses `crate::{m}`, which is not in ORDER",
                    rel.display()
                )),
                Some(r) if r > own_rank => problems.push(format!(
                    "{}: `{own}` uses `{m}`, which comes later in the data flow",
                    rel.display()
                )),
                Some(_) => {}
            }
        }
    }
    assert!(checked > 50, "checked only {checked} files");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn every_module_of_the_crate_is_placed() {
    let lib = std::fs::read_to_string(src_dir().join("lib.rs")).expect("read lib.rs");
    let declared: Vec<String> = lib
        .lines()
        .filter_map(|l| {
            let l = l.trim();
            let rest = l
                .strip_prefix("pub mod ")
                .or_else(|| l.strip_prefix("pub(crate) mod "))
                .or_else(|| l.strip_prefix("mod "))?;
            Some(rest.trim_end_matches(';').to_string())
        })
        .collect();
    assert!(declared.len() > 10, "found only {declared:?} in lib.rs");
    for m in &declared {
        assert!(
            ORDER.contains(&m.as_str()) || TEST_ONLY.contains(&m.as_str()),
            "lib.rs declares `{m}`, which is not in ORDER"
        );
    }
    for m in ORDER {
        assert!(
            declared.iter().any(|d| d == m),
            "ORDER names `{m}`, which lib.rs does not declare"
        );
    }
}

/// The scanner itself, on text whose imports are known.
#[test]
fn the_scanner_finds_grouped_nested_and_super_imports_and_skips_tests() {
    let code = library_code(
        "use crate::blade::Blade;\n\
         use crate::{sensor::SensorArray, rotor};\n\
         // use crate::study::Nothing;\n\
         /// [`crate::ident::Doc`]\n\
         fn f() { let _ = crate::lti::dot(&[], &[]); }\n\
         use super::super::numerics::Table;\n\
         #[cfg(test)]\n\
         mod tests {\n\
             use crate::sim::Simulation;\n\
             fn g() { if true { } }\n\
         }\n\
         use crate::spectral::Welch;\n",
    );
    let found = imported_modules(&code, &["estimate".into(), "inverse".into()]);
    let want: BTreeSet<String> = ["blade", "sensor", "rotor", "lti", "numerics", "spectral"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(found, want);
}
