//! The bad-input suite (issue #11, Deliver 3): every subcommand run on bad input, each case
//! asserting its class exactly — a clear error (exit status 1, one `error: ` line naming the
//! option or field or file and the value, nothing written, every input byte-identical
//! afterwards), or a result with a `warning:` line where the right answer is a result with a doubt,
//! always bounded in time and memory (see `bad_input/harness.rs`). The interrupt, broken-pipe and
//! umask classes run the binary under a signal, a closed pipe and a umask.
//!
//! One `#[test]` per class; each runs its cases in parallel and reports every failing case at the
//! end (name, command line, status, why, stderr). The `controls` class runs the valid form of
//! the commands the other classes damage, so that a case fails for its bad input and not for
//! a broken baseline.
//!
//! `BAD_INPUT_REPORT=/tmp/r.tsv cargo test -p rotorstate-cli --test bad_input` writes one line
//! per case; `BAD_INPUT_ONLY=text` runs the cases whose name contains `text`.

#[path = "bad_input/fixtures.rs"]
mod fixtures;
#[path = "bad_input/harness.rs"]
mod harness;
#[path = "bad_input/scenarios.rs"]
mod scenarios;

use harness::*;

/// The simulated bittanti-lovera record (CSV) with its sidecar.
fn sim_csv() -> Vec<Fx> {
    vec![cp("sim.csv"), cp("sim.csv.json")]
}

/// [`sim_csv`] and one more file.
fn sim_csv_and(extra: Fx) -> Vec<Fx> {
    let mut v = sim_csv();
    v.push(extra);
    v
}

/// The simulated bittanti-lovera record (Parquet) with its sidecar.
fn sim_pq() -> Vec<Fx> {
    vec![cp("sim.parquet"), cp("sim.parquet.json")]
}

/// The first `rows` data rows of a CSV fixture as `dest`, with the fixture's sidecar.
fn rows_of(fixture: &str, dest: &str, rows: usize) -> Vec<Fx> {
    let t = fixtures::read_text(fixture);
    let cut: Vec<&str> = t.lines().take(rows + 1).collect();
    let mut v = vec![text(dest, &(cut.join("\n") + "\n"))];
    let side = fixtures::dir().join(format!("{fixture}.json"));
    if side.exists() {
        v.push(cp_as(&format!("{fixture}.json"), &format!("{dest}.json")));
    }
    v
}

/// `io.csv` with column `col` rewritten by `f(row, value)`, as `dest`.
fn io_with(dest: &str, col: &str, f: impl Fn(usize, &str) -> String) -> Fx {
    let t = fixtures::read_text("io.csv");
    let mut lines = t.lines();
    let header = lines.next().unwrap();
    let idx = header.split(',').position(|c| c == col).unwrap();
    let mut out = String::from(header) + "\n";
    for (r, l) in lines.enumerate() {
        let mut cells: Vec<String> = l.split(',').map(String::from).collect();
        cells[idx] = f(r, &cells[idx]);
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    text(dest, &out)
}

// ---------------------------------------------------------------------------------------------
// Controls: the valid commands the cases below damage.
// ---------------------------------------------------------------------------------------------

fn controls() -> Vec<Case> {
    let any = any_result;
    let json_ok = || -> Check {
        Box::new(|o, _| {
            serde_json::from_str::<serde_json::Value>(&o.stdout)
                .map(|_| ())
                .map_err(|e| format!("stdout is not JSON: {e}"))
        })
    };
    vec![
        case("blade", "blade", vec![], ok(any())),
        case("blade-json", "blade --json", vec![], ok(json_ok())),
        case("campbell", "campbell --points 20", vec![], ok(any())),
        case(
            "campbell-svg",
            "campbell --points 20 --svg c.svg",
            vec![],
            ok(any()),
        ),
        case("sensors", "sensors", vec![], ok(any())),
        case(
            "fit-shape",
            "fit-shape shape.csv",
            vec![cp("shape.csv")],
            ok(any()),
        ),
        case(
            "design-filter",
            "design-filter --sensors 0.9",
            vec![],
            ok(any()),
        ),
        case("spillover", "spillover", vec![], ok(any())),
        case(
            "spillover-amplitudes",
            "spillover --amplitudes-from sim.csv",
            sim_csv(),
            ok(any()),
        ),
        case("place", "place --count 1 --grid 10", vec![], ok(any())),
        case(
            "place-condition",
            "place --count 2 --modes 1 --grid 10 --objective condition",
            vec![],
            ok(any()),
        ),
        case(
            "estimate-csv",
            "estimate --method inverse --input sim.csv --out est.csv",
            sim_csv(),
            ok(any()),
        ),
        case(
            "estimate-parquet",
            "estimate --method inverse --input sim.parquet --out est.parquet",
            sim_pq(),
            ok(any()),
        ),
        case(
            "identify-arx",
            "identify arx --input io.csv --y y --u u --orders 2,2,1 --json",
            vec![cp("io.csv")],
            ok(arx_recovers()),
        ),
        case(
            "identify-oe",
            "identify oe --input io.csv --y y --u u --orders 2,2,1",
            vec![cp("io.csv")],
            ok(any()),
        ),
        case(
            "identify-bj",
            "identify bj --input ion.csv --y y --u u --orders 2,1,1,2,1",
            vec![cp("ion.csv")],
            ok(any()),
        ),
        case(
            "identify-armax",
            "identify armax --input ion.csv --y y --u u --orders 2,2,1,1",
            vec![cp("ion.csv")],
            ok(any()),
        ),
        case(
            "identify-parx",
            "identify parx --input sim.csv --y b1_q1 --u b1_pitch_rad --orders 2,2,1 --harmonics 1",
            sim_csv(),
            ok(any()),
        ),
        case(
            "identify-periodic",
            "identify periodic --input prdl.csv",
            vec![cp("prdl.csv"), cp("prdl.csv.json")],
            ok(any()),
        ),
        case(
            "spectrum-psd",
            "spectrum psd --input io.csv --x u --nperseg 256 --out psd.csv",
            vec![cp("io.csv")],
            ok(any()),
        ),
        case(
            "spectrum-psd-plots",
            "spectrum psd --input sim.csv --x b1_q1 --nperseg 256 --out psd.csv --plots p",
            sim_csv(),
            ok(stdout_has("p/spectrum.svg")),
        ),
        case(
            "spectrum-frf-plots",
            "spectrum frf --input io.csv --x u --y y --nperseg 256 --plots p --rotor-speed '4 Hz'",
            vec![cp("io.csv")],
            ok(stdout_has("p/spectrum.svg")),
        ),
        case(
            "resample",
            "resample --input io.csv --rate 50 --out r.csv",
            vec![cp("io.csv")],
            ok(stdout_has("→ 250 rows at 50 Hz")),
        ),
        case(
            "spectrum-frf",
            "spectrum frf --input io.csv --x u --y y --nperseg 256",
            vec![cp("io.csv")],
            ok(any()),
        ),
        case(
            "spectrum-coherence",
            "spectrum coherence --input io.csv --x u --y y --nperseg 256",
            vec![cp("io.csv")],
            ok(any()),
        ),
        case(
            "daq-decode",
            "daq decode run.pcm --json --out frames.csv",
            vec![cp("run.pcm")],
            ok(Box::new(|o, _| {
                let v: serde_json::Value =
                    serde_json::from_str(&o.stdout).map_err(|e| e.to_string())?;
                // The last frame of a file has no sync after it to confirm it, so the decoder
                // counts it lost (docs/model.md §8.1): 199 delivered, the 200th lost.
                (v["frames"] == 199 && v["lost_frames"] == 1 && v["lost"][0]["first_frame"] == 199)
                    .then_some(())
                    .ok_or_else(|| format!("200 clean frames decoded as {v}"))
            })),
        ),
        case(
            "daq-decode-format-file",
            "daq decode run.pcm --format fmt.toml",
            vec![cp("run.pcm"), cp("fmt.toml")],
            ok(any()),
        ),
        case(
            "daq-decode-map",
            "daq decode run.pcm --map map.toml --json --out mapped.parquet",
            vec![cp("run.pcm"), cp("map.toml")],
            ok(Box::new(|o, _| {
                let v: serde_json::Value =
                    serde_json::from_str(&o.stdout).map_err(|e| e.to_string())?;
                // The fixture map's two channels (once_per_rev, accel_1), 199 frames delivered.
                let mapped = v["channels"]["mapped"].as_array().map_or(0, Vec::len);
                (v["frames"] == 199 && mapped == 2)
                    .then_some(())
                    .ok_or_else(|| format!("decode --map gave {v}"))
            })),
        ),
        case(
            "daq-channels",
            "daq channels run.tag --out ch.csv",
            vec![cp("run.tag")],
            ok(any()),
        ),
        case(
            "daq-channels-map",
            "daq channels run.tag --map map.toml",
            vec![cp("run.tag"), cp("map.toml")],
            ok(any()),
        ),
        case(
            "calibrate-balance",
            "calibrate balance cal.csv --apply run.csv --out loads.csv",
            vec![cp("cal.csv"), cp("run.csv")],
            ok(any()),
        ),
        case(
            "import-elastodyn",
            "import elastodyn blade.dat",
            vec![cp("blade.dat")],
            ok(stdout_has("[blade]")),
        ),
        case("preset-list", "preset list", vec![], ok(any())),
        case("preset-show", "preset show prdl", vec![], ok(any())),
        case(
            "modal-test",
            "modal-test --input hits.csv --out s.toml --frf-out f.uff",
            vec![cp("hits.csv")],
            ok(any()),
        ),
        case(
            "simulate-csv",
            "simulate --config rotor.toml --duration 0.5s --rate 200 --out o.csv",
            vec![cp("rotor.toml")],
            ok(any()),
        ),
        case(
            "simulate-parquet",
            "simulate --config rotor.toml --duration 0.5s --rate 200 --out o.parquet",
            vec![cp("rotor.toml")],
            ok(any()),
        ),
        case(
            "blade-config",
            "blade --config bl.toml --set rotor.speed=30",
            vec![cp("bl.toml")],
            ok(any()),
        ),
        case(
            "daq-synthesise",
            "daq synthesise sim.csv --map map.toml --out r.tag --json",
            sim_csv_and(cp("map.toml")),
            ok(Box::new(|o, _| {
                let v: serde_json::Value =
                    serde_json::from_str(&o.stdout).map_err(|e| e.to_string())?;
                (v["kind"] == "tagged" && v["frames"].as_u64().is_some_and(|f| f > 0))
                    .then_some(())
                    .ok_or_else(|| format!("synthesise gave {v}"))
            })),
        ),
        case(
            "estimate-design",
            "estimate --method inverse --input sim.csv --design d.json --out e.csv --json",
            sim_csv_and(text("d.json", DESIGN)),
            ok(Box::new(|o, _| {
                let v: serde_json::Value =
                    serde_json::from_str(&o.stdout).map_err(|e| e.to_string())?;
                (v["alpha_per_rev"] == 0.3 && v["modes"] == 1)
                    .then_some(())
                    .ok_or_else(|| format!("estimate --design gave {v}"))
            })),
        ),
    ]
}

/// A K = 1 inverse-filter design of the bittanti-lovera rotor (27 rad/s) at its first sensor
/// (0.1 R), as `design-filter --json` writes the keys `estimate --design` reads.
const DESIGN: &str = r#"{"modes": 1, "stations": [0.1], "rotor_speed": 27.0, "alpha_per_rev": 0.3,
"errors": [{}, {}, {}, {}], "sample_rate": 1000.0}"#;

/// `identify arx --json` recovers the generating a = [1, −1.5, 0.7], b = [1, 0.5] of `io.csv`
/// (the record is noise-free ARX, `fixtures::io_csv`).
fn arx_recovers() -> Check {
    Box::new(|o, _| {
        let v: serde_json::Value = serde_json::from_str(&o.stdout).map_err(|e| e.to_string())?;
        let get = |x: &serde_json::Value| -> Vec<f64> {
            x.as_array()
                .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
                .unwrap_or_default()
        };
        let (a, b) = (get(&v["a"]), get(&v["b"][0]));
        let close = |got: &[f64], want: &[f64]| {
            got.len() == want.len() && got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-6)
        };
        if close(&a, &[1.0, -1.5, 0.7]) && close(&b, &[1.0, 0.5]) {
            Ok(())
        } else {
            Err(format!(
                "ARX of a known system: a = {a:?}, b = {b:?}; expected [1, -1.5, 0.7], [1, 0.5]"
            ))
        }
    })
}

/// Success whose stdout contains `needle`.
fn stdout_has(needle: &'static str) -> Check {
    Box::new(move |o, _| {
        o.stdout
            .contains(needle)
            .then_some(())
            .ok_or_else(|| format!("stdout lacks {needle:?}"))
    })
}

/// Success whose stdout has no NaN, infinity or JSON null.
fn no_nonsense() -> Check {
    Box::new(|o, _| {
        for bad in ["NaN", "null", "inf"] {
            if o.stdout.contains(bad) {
                return Err(format!("result carries {bad}"));
            }
        }
        Ok(())
    })
}

#[test]
fn controls_succeed() {
    run_class("controls", fixtures::dir(), controls());
}

// ---------------------------------------------------------------------------------------------
// Output equals input
// ---------------------------------------------------------------------------------------------

fn output_is_an_input() -> Vec<Case> {
    vec![
        case(
            "spectrum-out-is-input",
            "spectrum psd --input a.csv --x u --nperseg 256 --out a.csv",
            vec![cp_as("io.csv", "a.csv")],
            err(&["a.csv"]),
        ),
        case(
            "spectrum-out-is-input-dot-slash",
            "spectrum psd --input a.csv --x u --nperseg 256 --out ./a.csv",
            vec![cp_as("io.csv", "a.csv")],
            err(&["a.csv"]),
        ),
        case(
            "spectrum-out-is-input-via-symlink",
            "spectrum psd --input a.csv --x u --nperseg 256 --out link.csv",
            vec![cp_as("io.csv", "a.csv"), symlink("link.csv", "a.csv")],
            err(&["link.csv"]),
        ),
        case(
            "spectrum-out-is-input-via-hardlink",
            "spectrum psd --input a.csv --x u --nperseg 256 --out twin.csv",
            vec![cp_as("io.csv", "a.csv"), hardlink("twin.csv", "a.csv")],
            err(&["twin.csv"]),
        ),
        case(
            "spectrum-out-is-input-via-dotdot",
            "spectrum psd --input sub/a.csv --x u --nperseg 256 --out sub/../sub/a.csv",
            vec![mkdir("sub"), cp_as("io.csv", "sub/a.csv")],
            err(&["a.csv"]),
        ),
        case(
            "estimate-out-is-input-parquet",
            "estimate --method inverse --input run.parquet --out run.parquet",
            vec![
                cp_as("sim.parquet", "run.parquet"),
                cp_as("sim.parquet.json", "run.parquet.json"),
            ],
            err(&["run.parquet"]),
        ),
        case(
            "estimate-out-is-input-csv",
            "estimate --method inverse --input run.csv --out ./run.csv",
            vec![
                cp_as("sim.csv", "run.csv"),
                cp_as("sim.csv.json", "run.csv.json"),
            ],
            err(&["run.csv"]),
        ),
        case(
            "estimate-out-sidecar-is-input-sidecar",
            // `b.csv`'s sidecar would be `b.csv.json`: a link to the input's own sidecar.
            "estimate --method inverse --input run.csv --out b.csv",
            vec![
                cp_as("sim.csv", "run.csv"),
                cp_as("sim.csv.json", "run.csv.json"),
                symlink("b.csv.json", "run.csv.json"),
            ],
            err(&["b.csv.json"]),
        ),
        case(
            "estimate-out-is-config",
            "estimate --method inverse --input sim.csv --config cfg.csv --out cfg.csv",
            {
                let mut v = sim_csv();
                v.push(cp_as("bl.toml", "cfg.csv"));
                v
            },
            err(&["cfg.csv"]),
        ),
        case(
            "calibrate-out-is-apply",
            "calibrate balance cal.csv --apply run.csv --out run.csv",
            vec![cp("cal.csv"), cp("run.csv")],
            err(&["run.csv"]),
        ),
        case(
            "calibrate-out-is-cases",
            "calibrate balance cal.csv --apply run.csv --out ./cal.csv",
            vec![cp("cal.csv"), cp("run.csv")],
            err(&["cal.csv"]),
        ),
        case(
            "modal-test-frf-out-is-input",
            "modal-test --input hits.csv --frf-out hits.csv",
            vec![cp("hits.csv")],
            err(&["hits.csv"]),
        ),
        case(
            "modal-test-out-is-input-via-symlink",
            "modal-test --input hits.csv --out shapes.toml",
            vec![cp("hits.csv"), symlink("shapes.toml", "hits.csv")],
            err(&["shapes.toml"]),
        ),
        case(
            "modal-test-out-equals-frf-out",
            "modal-test --input hits.csv --out both.txt --frf-out both.txt",
            vec![cp("hits.csv")],
            err(&["both.txt"]),
        ),
        case(
            "campbell-svg-is-config",
            "campbell --config c.svg --points 20 --svg c.svg",
            vec![cp_as("prdl.toml", "c.svg")],
            err(&["c.svg"]),
        ),
        case(
            "spillover-svg-is-amplitudes-input",
            "spillover --amplitudes-from sim.csv --svg sim.csv",
            sim_csv(),
            err(&["sim.csv"]),
        ),
        case(
            "daq-decode-out-is-raw",
            "daq decode raw.csv --out raw.csv",
            vec![cp_as("run.pcm", "raw.csv")],
            err(&["raw.csv"]),
        ),
        case(
            "daq-channels-out-is-file",
            "daq channels words.csv --out ./words.csv",
            vec![cp_as("run.tag", "words.csv")],
            err(&["words.csv"]),
        ),
        case(
            "daq-decode-out-is-map",
            "daq decode run.pcm --map map.csv --out map.csv",
            vec![cp("run.pcm"), cp_as("map.toml", "map.csv")],
            err(&["map.csv"]),
        ),
        case(
            "daq-synthesise-out-is-input",
            "daq synthesise sim.csv --out sim.csv",
            sim_csv(),
            err(&["sim.csv"]),
        ),
        case(
            "daq-synthesise-out-is-map",
            "daq synthesise sim.csv --map map.csv --out map.csv",
            sim_csv_and(cp_as("map.toml", "map.csv")),
            err(&["map.csv"]),
        ),
        case(
            "daq-channels-out-is-map",
            "daq channels run.tag --map map.csv --out map.csv",
            vec![cp("run.tag"), cp_as("map.toml", "map.csv")],
            err(&["map.csv"]),
        ),
        case(
            "simulate-out-is-config",
            "simulate --config c.csv --duration 0.5s --rate 200 --out c.csv",
            vec![cp_as("rotor.toml", "c.csv")],
            err(&["c.csv"]),
        ),
        case(
            "simulate-out-is-pitch-file",
            "simulate --config p.toml --duration 0.5s --rate 200 --out pitch.csv",
            vec![
                text(
                    "p.toml",
                    &format!(
                        "{}\n[[pitch]]\nkind = \"file\"\npath = \"pitch.csv\"\n",
                        fixtures::ROTOR_TOML
                    ),
                ),
                text(
                    "pitch.csv",
                    "time_s,pitch_rad\n0,0\n0.25,0.01\n0.5,0\n1.0,0\n",
                ),
            ],
            err(&["pitch.csv"]),
        ),
        case(
            "identify-plots-is-input",
            "identify arx --input io.csv --y y --u u --orders 2,2,1 --plots io.csv",
            vec![cp("io.csv")],
            err(&["io.csv"]),
        ),
        case(
            "study-out-holds-unrelated-files",
            "study --quick --out report",
            vec![mkdir("report"), text("report/notes.txt", "my notes\n")],
            err(&["report"]),
        )
        .with_timeout(std::time::Duration::from_secs(120)),
        case(
            "study-out-holds-its-config",
            "study --quick --config report/study.toml --out report",
            vec![mkdir("report"), cp_as("bl.toml", "report/study.toml")],
            err(&["report"]),
        )
        .with_timeout(std::time::Duration::from_secs(120)),
        case(
            "study-out-is-a-file",
            "study --quick --out report",
            vec![text("report", "not a directory\n")],
            err(&["report"]),
        )
        .with_timeout(std::time::Duration::from_secs(120)),
        case(
            "study-out-is-dot",
            "study --quick --config bl.toml --out .",
            vec![cp("bl.toml")],
            err(&["."]),
        )
        .with_timeout(std::time::Duration::from_secs(120)),
    ]
}

#[test]
fn output_is_an_input_of_the_same_run() {
    run_class("output-is-input", fixtures::dir(), output_is_an_input());
}

// ---------------------------------------------------------------------------------------------
// Special and missing files as inputs
// ---------------------------------------------------------------------------------------------

/// The commands that read a file, with `{}` where the file goes and the setup of the rest.
fn readers() -> Vec<(&'static str, &'static str, Vec<Fx>)> {
    vec![
        (
            "spectrum",
            "spectrum psd --input {} --x u --nperseg 256",
            vec![],
        ),
        (
            "estimate",
            "estimate --method inverse --input {} --preset bittanti-lovera --out e.csv",
            vec![],
        ),
        (
            "identify-arx",
            "identify arx --input {} --y y --u u --orders 2,2,1",
            vec![],
        ),
        ("identify-periodic", "identify periodic --input {}", vec![]),
        (
            "resample",
            "resample --input {} --rate 50 --out r.csv",
            vec![],
        ),
        ("fit-shape", "fit-shape {}", vec![]),
        ("modal-test", "modal-test --input {}", vec![]),
        (
            "modal-test-uff",
            "modal-test --format uff --input {}",
            vec![],
        ),
        ("calibrate", "calibrate balance {}", vec![]),
        (
            "calibrate-apply",
            "calibrate balance cal.csv --apply {}",
            vec![cp("cal.csv")],
        ),
        ("daq-decode", "daq decode {}", vec![]),
        (
            "daq-decode-format",
            "daq decode run.pcm --format {}",
            vec![cp("run.pcm")],
        ),
        (
            "daq-decode-map",
            "daq decode run.pcm --map {}",
            vec![cp("run.pcm")],
        ),
        ("daq-channels", "daq channels {}", vec![]),
        ("daq-synthesise", "daq synthesise {} --out r.tag", vec![]),
        (
            "daq-synthesise-map",
            "daq synthesise sim.csv --map {} --out r.tag",
            sim_csv(),
        ),
        (
            "estimate-design",
            "estimate --method inverse --input sim.csv --design {} --out e.csv",
            sim_csv(),
        ),
        (
            "daq-channels-map",
            "daq channels run.tag --map {}",
            vec![cp("run.tag")],
        ),
        ("import-elastodyn", "import elastodyn {}", vec![]),
        ("blade-config", "blade --config {}", vec![]),
        (
            "spillover-amplitudes",
            "spillover --amplitudes-from {}",
            vec![],
        ),
        (
            "simulate-config",
            "simulate --config {} --duration 0.5s --out o.csv",
            vec![],
        ),
    ]
}

/// Hang limit of the named-pipe cases: a refusal is immediate, a read blocks for ever.
const FIFO_WAIT: std::time::Duration = std::time::Duration::from_secs(5);

fn special_files() -> Vec<Case> {
    let mut v = Vec::new();
    for (name, line, setup) in readers() {
        // The file name carries the extension the command expects, so that the refusal is about
        // what the file is, not what it is called.
        let ext =
            if line.contains("--config") || line.contains("--format") || line.contains("--map") {
                "toml"
            } else if name.ends_with("uff") {
                "uff"
            } else if name.starts_with("daq") {
                "bin"
            } else if name == "import-elastodyn" {
                "dat"
            } else {
                "csv"
            };
        let copy = |s: &[Fx]| -> Vec<Fx> {
            s.iter()
                .map(|f| match f {
                    Fx::Copy(a, b) => Fx::Copy(a.clone(), b.clone()),
                    _ => unreachable!("readers() set up copies only"),
                })
                .collect()
        };
        // /dev/zero: endless zeros; a bounded reader refuses it.
        v.push(case(
            &format!("{name}-dev-zero"),
            &line.replace("{}", "/dev/zero"),
            copy(&setup),
            err(&["/dev/zero"]),
        ));
        // A named pipe nobody writes to: reading it would block forever.
        let fifo_name = format!("pipe.{ext}");
        let mut s = copy(&setup);
        s.push(fifo(&fifo_name));
        v.push(
            case(
                &format!("{name}-fifo"),
                &line.replace("{}", &fifo_name),
                s,
                err(&[&fifo_name]),
            )
            .with_timeout(FIFO_WAIT),
        );
        // A directory.
        let dir_name = format!("folder.{ext}");
        let mut s = copy(&setup);
        s.push(mkdir(&dir_name));
        v.push(case(
            &format!("{name}-directory"),
            &line.replace("{}", &dir_name),
            s,
            err(&[&dir_name]),
        ));
        // Missing.
        let missing = format!("missing.{ext}");
        v.push(case(
            &format!("{name}-missing"),
            &line.replace("{}", &missing),
            copy(&setup),
            err(&[&missing]),
        ));
        // Empty.
        let empty = format!("empty.{ext}");
        let mut s = copy(&setup);
        s.push(text(&empty, ""));
        v.push(case(
            &format!("{name}-empty"),
            &line.replace("{}", &empty),
            s,
            err(&[&empty]),
        ));
    }
    // A `[[pitch]] kind = "file"` path that is /dev/zero.
    v.push(case(
        "simulate-pitch-file-dev-zero",
        "simulate --config p.toml --duration 0.5s --rate 200 --out o.csv",
        vec![text(
            "p.toml",
            &format!(
                "{}\n[[pitch]]\nkind = \"file\"\npath = \"/dev/zero\"\n",
                fixtures::ROTOR_TOML
            ),
        )],
        err(&["/dev/zero"]),
    ));
    v.push(
        case(
            "simulate-pitch-file-fifo",
            "simulate --config p.toml --duration 0.5s --rate 200 --out o.csv",
            vec![
                text(
                    "p.toml",
                    &format!(
                        "{}\n[[pitch]]\nkind = \"file\"\npath = \"pitch.csv\"\n",
                        fixtures::ROTOR_TOML
                    ),
                ),
                fifo("pitch.csv"),
            ],
            err(&["pitch.csv"]),
        )
        .with_timeout(FIFO_WAIT),
    );
    // An output path that is a directory, or in a directory that does not exist.
    v.push(case(
        "spectrum-out-is-a-directory",
        "spectrum psd --input io.csv --x u --nperseg 256 --out d.csv",
        vec![cp("io.csv"), mkdir("d.csv")],
        err(&["d.csv"]),
    ));
    v.push(case(
        "simulate-out-in-missing-directory",
        "simulate --config rotor.toml --duration 0.5s --out nowhere/o.csv",
        vec![cp("rotor.toml")],
        err(&["nowhere"]),
    ));
    v.push(case(
        "simulate-out-is-dev-full",
        "simulate --config rotor.toml --duration 0.5s --out /dev/full",
        vec![cp("rotor.toml")],
        err(&["/dev/full"]),
    ));
    v
}

#[test]
fn special_missing_and_empty_files() {
    run_class("special-files", fixtures::dir(), special_files());
}

// ---------------------------------------------------------------------------------------------
// Malformed files: truncated, wrong format, damaged content
// ---------------------------------------------------------------------------------------------

fn malformed_files() -> Vec<Case> {
    let psd = |f: &str| format!("spectrum psd --input {f} --x u --nperseg 256");
    let sim_bytes = fixtures::read("sim.parquet");
    let half_pq = sim_bytes[..sim_bytes.len() / 2].to_vec();
    let lying =
        fixtures::parquet_lying_rows("sim.parquet", fixtures::SIM_ROWS, 1_000_000_000_000_000);
    let uff = fixtures::read_text("frf.uff");
    let uff_huge = uff_point_count(&uff, "9000000000");
    let uff_negative = uff_point_count(&uff, "-5");
    let ed = fixtures::read_text("blade.dat");
    let ed_table = |f: &dyn Fn(usize, Vec<String>) -> Vec<String>| -> String {
        // Rewrite the rows of the distributed-properties table (6 rows after the two header
        // lines).
        let lines: Vec<&str> = ed.lines().collect();
        let start = lines
            .iter()
            .position(|l| l.contains("BlFract"))
            .expect("table header")
            + 2;
        let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        for r in 0..6 {
            let cells: Vec<String> = lines[start + r]
                .split_whitespace()
                .map(String::from)
                .collect();
            out[start + r] = f(r, cells).join("  ");
        }
        out.join("\n") + "\n"
    };
    let negative_stiffness = ed_table(&|r, mut c| {
        if r == 3 {
            c[4] = "-5.0170000E+09".into();
        }
        c
    });
    let non_monotonic = ed_table(&|r, mut c| {
        if r == 4 {
            c[0] = "1.5000000E-01".into();
        }
        c
    });
    let nan_mass = ed_table(&|r, mut c| {
        if r == 2 {
            c[3] = "NaN".into();
        }
        c
    });
    let cal = fixtures::read_text("cal.csv");
    let cal_no_v6: String = cal
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n")
        .collect();
    let cal_no_zero: String = cal
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                l.to_string() + "\n"
            } else {
                let (case, rest) = l.split_once(',').unwrap();
                let (_, rest) = rest.split_once(',').unwrap();
                format!("{case},0,{rest}\n")
            }
        })
        .collect();
    let cal_constant_volts: String = cal
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                return l.to_string() + "\n";
            }
            let cells: Vec<&str> = l.split(',').collect();
            format!("{},0.1,0.1,0.1,0.1,0.1,0.1\n", cells[..8].join(","))
        })
        .collect();
    vec![
        // CSV damage.
        case(
            "csv-nan-cell",
            &psd("bad.csv"),
            vec![io_with("bad.csv", "u", |r, v| {
                if r == 10 {
                    "NaN".into()
                } else {
                    v.into()
                }
            })],
            err(&["bad.csv", "NaN"]),
        ),
        case(
            "csv-text-cell",
            &psd("bad.csv"),
            vec![io_with("bad.csv", "u", |r, v| {
                if r == 10 {
                    "abc".into()
                } else {
                    v.into()
                }
            })],
            err(&["bad.csv", "abc"]),
        ),
        case(
            "csv-inf-cell",
            &psd("bad.csv"),
            vec![io_with("bad.csv", "u", |r, v| {
                if r == 3 {
                    "inf".into()
                } else {
                    v.into()
                }
            })],
            err(&["bad.csv", "inf"]),
        ),
        case(
            "csv-ragged-row",
            &psd("bad.csv"),
            vec![text("bad.csv", "time_s,u\n0,1\n0.005,2,3\n0.01,4\n")],
            err(&["bad.csv"]),
        ),
        case(
            "csv-header-only",
            &psd("bad.csv"),
            vec![text("bad.csv", "time_s,u,y\n")],
            err(&["bad.csv"]),
        ),
        case(
            "csv-duplicate-column",
            &psd("bad.csv"),
            vec![text(
                "bad.csv",
                &fixtures::replaced("io.csv", "time_s,u,y,sine", "time_s,u,u,sine"),
            )],
            err(&["bad.csv", "u"]),
        ),
        case(
            "csv-not-utf8",
            &psd("bad.csv"),
            vec![bytes("bad.csv", b"time_s,u\n0,\xff\xfe\n".to_vec())],
            err(&["bad.csv"]),
        ),
        case(
            "csv-truncated-mid-number",
            &psd("bad.csv"),
            vec![bytes("bad.csv", {
                let b = fixtures::read("io.csv");
                b[..b.len() / 2 + 7].to_vec()
            })],
            err_or_ok(&["bad.csv"], any_result()),
        ),
        case(
            "csv-time-not-increasing",
            &psd("bad.csv"),
            vec![io_with("bad.csv", "time_s", |r, v| {
                if r == 500 {
                    "0".into()
                } else {
                    v.into()
                }
            })],
            err(&["bad.csv", "time_s"]),
        ),
        case(
            "csv-crlf-is-read",
            &psd("crlf.csv"),
            vec![text(
                "crlf.csv",
                &fixtures::read_text("io.csv").replace('\n', "\r\n"),
            )],
            ok(any_result()),
        ),
        case(
            "csv-unknown-column",
            "spectrum psd --input io.csv --x nope --nperseg 256",
            vec![cp("io.csv")],
            err(&["nope"]),
        ),
        // Wrong format for the extension.
        case(
            "parquet-bytes-named-csv",
            &psd("pq.csv"),
            vec![cp_as("sim.parquet", "pq.csv")],
            err(&["pq.csv"]),
        ),
        case(
            "csv-text-named-parquet",
            "spectrum psd --input t.parquet --x u --nperseg 256",
            vec![cp_as("io.csv", "t.parquet")],
            err(&["t.parquet"]),
        ),
        case(
            "unknown-extension-input",
            &psd("data.txt"),
            vec![cp_as("io.csv", "data.txt")],
            err(&["data.txt", "!output"]),
        ),
        case(
            "random-bytes-parquet",
            "estimate --method inverse --input r.parquet --preset bittanti-lovera --out e.csv",
            vec![bytes("r.parquet", fixtures::random_bytes(4096, 3))],
            err(&["r.parquet"]),
        ),
        case(
            "parquet-truncated-half",
            "estimate --method inverse --input t.parquet --out e.csv",
            vec![bytes("t.parquet", half_pq)],
            err(&["t.parquet"]),
        ),
        case(
            "parquet-footer-lies-about-rows",
            "estimate --method inverse --input l.parquet --preset bittanti-lovera --out e.csv",
            vec![bytes("l.parquet", lying)],
            err(&["l.parquet"]),
        ),
        case(
            "parquet-only-magic",
            "spectrum psd --input m.parquet --x u",
            vec![bytes("m.parquet", b"PAR1PAR1".to_vec())],
            err(&["m.parquet"]),
        ),
        // UFF.
        case(
            "uff-frf-is-not-time-records",
            "modal-test --input frf.uff",
            vec![cp("frf.uff")],
            err(&["frf.uff"]),
        ),
        case(
            "uff-truncated",
            "modal-test --input t.uff",
            vec![text("t.uff", &uff[..uff.len() / 3])],
            err(&["t.uff"]),
        ),
        case(
            "uff-huge-point-count",
            "modal-test --input h.uff",
            vec![text("h.uff", &uff_huge)],
            err(&["h.uff", "9000000000"]),
        ),
        case(
            "uff-negative-point-count",
            "modal-test --input n.uff",
            vec![text("n.uff", &uff_negative)],
            err(&["n.uff", "-5"]),
        ),
        case(
            "uff-random-bytes",
            "modal-test --input r.uff",
            vec![bytes("r.uff", fixtures::random_bytes(2000, 5))],
            err(&["r.uff"]),
        ),
        case(
            "modal-test-csv-as-uff",
            "modal-test --format uff --input hits.csv",
            vec![cp("hits.csv")],
            err(&["hits.csv"]),
        ),
        case(
            "modal-test-missing-force-column",
            "modal-test --input h.csv",
            vec![text(
                "h.csv",
                &fixtures::read_text("hits.csv").replacen("force_n", "forse_n", 1),
            )],
            err(&["h.csv", "force_n"]),
        ),
        // ElastoDyn.
        case(
            "elastodyn-negative-stiffness",
            "import elastodyn neg.dat",
            vec![text("neg.dat", &negative_stiffness)],
            err(&["neg.dat", "FlpStff", "-5"]),
        ),
        case(
            "elastodyn-span-not-increasing",
            "import elastodyn span.dat",
            vec![text("span.dat", &non_monotonic)],
            err(&["span.dat", "BlFract"]),
        ),
        case(
            "elastodyn-nan-mass",
            "import elastodyn nan.dat",
            vec![text("nan.dat", &nan_mass)],
            err(&["nan.dat", "BMassDen"]),
        ),
        case(
            "elastodyn-truncated",
            "import elastodyn t.dat",
            vec![text("t.dat", &ed[..ed.len() / 2])],
            err(&["t.dat"]),
        ),
        case(
            "elastodyn-huge-station-count",
            "import elastodyn n.dat",
            vec![text(
                "n.dat",
                &ed.replacen("          6   NBlInpSt", " 100000000000   NBlInpSt", 1),
            )],
            err(&["n.dat", "NBlInpSt"]),
        ),
        case(
            "elastodyn-zero-station-count",
            "import elastodyn z.dat",
            vec![text(
                "z.dat",
                &ed.replacen("          6   NBlInpSt", "          0   NBlInpSt", 1),
            )],
            err(&["z.dat", "NBlInpSt"]),
        ),
        case(
            "elastodyn-random-bytes",
            "import elastodyn r.dat",
            vec![bytes("r.dat", fixtures::random_bytes(3000, 9))],
            err(&["r.dat"]),
        ),
        // Balance calibration.
        case(
            "calibrate-missing-voltage-column",
            "calibrate balance c.csv",
            vec![text("c.csv", &cal_no_v6)],
            err(&["c.csv", "v6"]),
        ),
        case(
            "calibrate-no-zero-readings",
            "calibrate balance c.csv",
            vec![text("c.csv", &cal_no_zero)],
            err(&["c.csv", "zero"]),
        ),
        case(
            "calibrate-constant-voltages",
            "calibrate balance c.csv",
            vec![text("c.csv", &cal_constant_volts)],
            err(&["c.csv"]),
        ),
        case(
            "calibrate-run-missing-column",
            "calibrate balance cal.csv --apply r.csv",
            vec![
                cp("cal.csv"),
                text(
                    "r.csv",
                    &fixtures::read_text("run.csv").replacen("v3", "w3", 1),
                ),
            ],
            err(&["r.csv", "v3"]),
        ),
        // Telemetry.
        case(
            "daq-decode-random-bytes",
            "daq decode r.pcm",
            vec![bytes("r.pcm", fixtures::random_bytes(20000, 11))],
            err(&["r.pcm"]),
        ),
        case(
            "daq-channels-odd-byte-count",
            "daq channels odd.tag",
            vec![bytes("odd.tag", vec![1, 2, 3])],
            err(&["odd.tag", "odd"]),
        ),
        case(
            "daq-format-zero-word-bits",
            "daq decode run.pcm --format f.toml",
            vec![
                cp("run.pcm"),
                text(
                    "f.toml",
                    "word_bits = 0\nwords_per_frame = 46\nsync = [1, 2]\n",
                ),
            ],
            err(&["f.toml", "word_bits", "0"]),
        ),
        case(
            "daq-format-64-word-bits",
            "daq decode run.pcm --format f.toml",
            vec![
                cp("run.pcm"),
                text(
                    "f.toml",
                    "word_bits = 64\nwords_per_frame = 46\nsync = [1, 2]\n",
                ),
            ],
            err(&["f.toml", "word_bits", "64"]),
        ),
        case(
            "daq-format-huge-frame",
            "daq decode run.pcm --format f.toml",
            vec![
                cp("run.pcm"),
                text(
                    "f.toml",
                    "word_bits = 10\nwords_per_frame = 100000000000\nsync = [0x3F9, 0x2B2]\n",
                ),
            ],
            err(&["f.toml", "words_per_frame", "100000000000"]),
        ),
        case(
            "daq-format-sync-too-wide",
            "daq decode run.pcm --format f.toml",
            vec![
                cp("run.pcm"),
                text(
                    "f.toml",
                    "word_bits = 10\nwords_per_frame = 46\nsync = [0x1000, 2]\n",
                ),
            ],
            err(&["f.toml", "sync", "0x1000"]),
        ),
        case(
            "daq-format-unknown-key",
            "daq decode run.pcm --format f.toml",
            vec![
                cp("run.pcm"),
                text(
                    "f.toml",
                    "word_bits = 10\nwords_per_frame = 46\nsync = [0x3F9, 0x2B2]\nparity = 1\n",
                ),
            ],
            err(&["f.toml", "parity"]),
        ),
        case(
            "daq-map-id-out-of-range",
            "daq channels run.tag --map m.toml",
            vec![
                cp("run.tag"),
                text("m.toml", "[[channel]]\nid = 99\nname = \"x\"\n"),
            ],
            err(&["m.toml", "99"]),
        ),
        case(
            "daq-decode-map-id-out-of-range",
            "daq decode run.pcm --map m.toml",
            vec![
                cp("run.pcm"),
                text("m.toml", "[[channel]]\nid = 99\nname = \"x\"\n"),
            ],
            err(&["m.toml", "99"]),
        ),
        case(
            "daq-decode-map-12-bit-words",
            "daq decode run.pcm --format w.toml --map map.toml",
            vec![
                cp("run.pcm"),
                cp("map.toml"),
                text(
                    "w.toml",
                    "word_bits = 12\nwords_per_frame = 10\nsync = [0xFE6, 0xB28]\n",
                ),
            ],
            err(&["w.toml", "word_bits", "12"]),
        ),
        case(
            "daq-map-duplicate-name",
            "daq channels run.tag --map m.toml",
            vec![
                cp("run.tag"),
                text(
                    "m.toml",
                    "[[channel]]\nid = 7\nname = \"x\"\n[[channel]]\nid = 8\nname = \"x\"\n",
                ),
            ],
            err(&["m.toml", "x"]),
        ),
        case(
            "daq-map-unknown-role",
            "daq channels run.tag --map m.toml",
            vec![
                cp("run.tag"),
                text(
                    "m.toml",
                    "[[channel]]\nid = 7\nname = \"x\"\nrole = \"warp-core\"\n",
                ),
            ],
            err(&["m.toml", "warp-core"]),
        ),
        case(
            "daq-map-nan-gain",
            "daq channels run.tag --map m.toml",
            vec![
                cp("run.tag"),
                text("m.toml", "[[channel]]\nid = 7\nname = \"x\"\ngain = nan\n"),
            ],
            err(&["m.toml", "gain", "nan"]),
        ),
        // Mode-shape files.
        case(
            "fit-shape-xi-out-of-range",
            "fit-shape s.csv",
            vec![text("s.csv", "xi,eta\n0,0\n0.5,0.2\n1,1\n2,3\n")],
            err(&["s.csv", "xi", "2"]),
        ),
        case(
            "fit-shape-constant-xi",
            "fit-shape s.csv",
            vec![text(
                "s.csv",
                "xi,eta\n0.5,0\n0.5,0.2\n0.5,1\n0.5,3\n0.5,1\n0.5,2\n",
            )],
            err(&["s.csv"]),
        ),
        case(
            "fit-shape-zero-shape",
            "fit-shape s.csv",
            vec![text(
                "s.csv",
                &(0..=10)
                    .map(|i| format!("{},0\n", i as f64 / 10.0))
                    .fold(String::from("xi,eta\n"), |a, l| a + &l),
            )],
            err(&["s.csv", "eta"]),
        ),
        case(
            "fit-shape-huge-values",
            "fit-shape s.csv",
            vec![text(
                "s.csv",
                &(0..=10)
                    .map(|i| {
                        let x = i as f64 / 10.0;
                        format!("{x},{:e}\n", 1e300 * x * x)
                    })
                    .fold(String::from("xi,eta\n"), |a, l| a + &l),
            )],
            err_or_ok(&["s.csv", "eta"], no_nonsense()),
        ),
        case(
            "fit-shape-missing-eta",
            "fit-shape s.csv",
            vec![text("s.csv", "xi,zeta\n0,0\n0.5,0.2\n1,1\n")],
            err(&["s.csv", "eta"]),
        ),
        case(
            "estimate-design-not-json",
            "estimate --method inverse --input sim.csv --design d.json --out e.csv",
            sim_csv_and(text("d.json", "modes = 1\n")),
            err(&["--design d.json", "not a design-filter --json output"]),
        ),
        case(
            "estimate-design-station-without-sensor",
            "estimate --method inverse --input sim.csv --design d.json --out e.csv",
            sim_csv_and(text("d.json", &DESIGN.replace("[0.1]", "[0.2]"))),
            err(&["--design d.json", "0.2 R"]),
        ),
        case(
            "estimate-design-other-rotor-speed",
            "estimate --method inverse --input sim.csv --design d.json --out e.csv",
            sim_csv_and(text("d.json", &DESIGN.replace("27.0", "30.0"))),
            err(&["--design d.json", "designed at Ω = 30 rad/s"]),
        ),
        case(
            "estimate-design-kinematic",
            "estimate --method kinematic --input sim.csv --design d.json --out e.csv",
            sim_csv_and(text("d.json", DESIGN)),
            err(&["--design d.json", "--method inverse"]),
        ),
        case(
            "design-filter-sensors-not-a-placement",
            "design-filter --sensors p.json",
            vec![text("p.json", "{\"best\": {}}")],
            err(&["--sensors p.json", "best.stations"]),
        ),
        case(
            "simulate-sensors-missing-placement",
            "simulate --sensors p.json --duration 0.5s --out o.csv",
            none(),
            err(&["--sensors", "p.json", "No such file"]),
        ),
    ]
}

/// `frf.uff` with the number of points of its first record 7 replaced (`count`: at most 10
/// characters, the I10 field of the format).
fn uff_point_count(uff: &str, count: &str) -> String {
    // Record 7 is the 7th line after the `58` line of a dataset: I10 type, I10 points, I10
    // spacing, then E13.5 abscissa minimum, increment, z value.
    assert!(count.len() <= 10);
    let mut lines: Vec<String> = uff.lines().map(String::from).collect();
    let at = lines
        .iter()
        .position(|l| l.trim() == "58")
        .expect("a dataset 58")
        + 7;
    let l = lines[at].clone();
    lines[at] = format!("{}{count:>10}{}", &l[..10], &l[20..]);
    lines.join("\n") + "\n"
}

#[test]
fn malformed_files_are_refused() {
    run_class("malformed-files", fixtures::dir(), malformed_files());
}

// ---------------------------------------------------------------------------------------------
// Configurations and --set
// ---------------------------------------------------------------------------------------------

/// A word option given a word it does not take: (subcommand, command line, setup, option, word).
type Choice = (
    &'static str,
    &'static str,
    fn() -> Vec<Fx>,
    &'static str,
    &'static str,
);

fn configurations() -> Vec<Case> {
    let rotor = fixtures::ROTOR_TOML;
    // `sensors --config bad.toml` with one line of rotor.toml replaced (or text appended):
    // `sensors` checks every section it could be handed, while `blade` and `campbell` check
    // the rotor model alone (a sensor off the blade is not theirs to refuse).
    let edited = |name: &str, from: &str, to: &str, needles: &[&str]| {
        assert!(rotor.contains(from), "{from}");
        case(
            &format!("config-{name}"),
            "sensors --config bad.toml",
            vec![text("bad.toml", &rotor.replacen(from, to, 1))],
            err(&[&["bad.toml"], needles].concat()),
        )
    };
    let set = |name: &str, kv: &str, needles: &[&str]| {
        case(
            &format!("set-{name}"),
            &format!("blade --config rotor.toml --set {kv}"),
            vec![cp("rotor.toml")],
            err(needles),
        )
    };
    let mut v = vec![
        edited("unknown-section", "[air]", "[airr]", &["airr"]),
        edited(
            "unknown-key",
            "chord = 0.47",
            "chord = 0.47\ncolour = \"red\"",
            &["colour"],
        ),
        edited(
            "wrong-type-string",
            "blades = 3",
            "blades = \"three\"",
            &["blades", "three"],
        ),
        edited(
            "wrong-type-float-count",
            "blades = 3",
            "blades = 2.5",
            &["blades", "2.5"],
        ),
        edited("zero-blades", "blades = 3", "blades = 0", &["blades", "0"]),
        edited(
            "huge-blades",
            "blades = 3",
            "blades = 100000000",
            &["blades", "100000000"],
        ),
        edited(
            "bad-unit",
            "radius = 5.0",
            "radius = \"5 parsecs\"",
            &["radius", "parsecs"],
        ),
        edited(
            "negative-radius",
            "radius = 5.0",
            "radius = -5.0",
            &["radius", "-5"],
        ),
        edited(
            "nan-radius",
            "radius = 5.0",
            "radius = nan",
            &["radius", "nan"],
        ),
        edited(
            "inf-radius",
            "radius = 5.0",
            "radius = inf",
            &["radius", "inf"],
        ),
        edited(
            "huge-radius",
            "radius = 5.0",
            "radius = 1e300",
            &["radius", "1e300"],
        ),
        edited(
            "hinge-beyond-tip",
            "hinge_offset = 0.0",
            "hinge_offset = 6.0",
            &["hinge_offset", "6"],
        ),
        edited("zero-speed", "speed = 30.0", "speed = 0", &["speed", "0"]),
        edited(
            "nan-density",
            "density = 1.2",
            "density = nan",
            &["density", "nan"],
        ),
        edited(
            "negative-mass",
            "mass_per_length = 6.0",
            "mass_per_length = -6.0",
            &["mass_per_length", "-6"],
        ),
        edited(
            "station-beyond-tip",
            "stations = [0.5, 0.9]",
            "stations = [0.5, 1.5]",
            &["stations", "1.5"],
        ),
        edited(
            "station-nan",
            "stations = [0.5, 0.9]",
            "stations = [0.5, nan]",
            &["stations", "nan"],
        ),
        edited(
            "bad-root",
            "root = \"hinged\"",
            "root = \"glued\"",
            &["root", "glued"],
        ),
        edited(
            "duplicate-key",
            "chord = 0.47",
            "chord = 0.47\nchord = 0.5",
            &["chord"],
        ),
        edited("syntax-error", "[air]", "[air", &["air"]),
        edited(
            "huge-elements",
            "mass_per_length = 6.0",
            "mass_per_length = 6.0\nflap_stiffness = 1e5\nelements = 100000000",
            &["elements", "100000000"],
        ),
        edited(
            "huge-modes",
            "mass_per_length = 6.0",
            "mass_per_length = 6.0\nmodes = 100000000",
            &["modes", "100000000"],
        ),
        edited(
            "pitch-unknown-kind",
            "inflow = 0.05",
            "inflow = 0.05\n[[pitch]]\nkind = \"warp\"",
            &["kind", "warp"],
        ),
        case(
            "config-huge-substeps",
            "simulate --config bad.toml --duration 0.5s --out o.csv",
            vec![text(
                "bad.toml",
                &format!("{rotor}[simulation]\nsubsteps = 100000000000\n"),
            )],
            err(&["bad.toml", "substeps", "100000000000"]),
        ),
        case(
            "config-huge-filter-order",
            "simulate --config bad.toml --duration 0.5s --out o.csv",
            vec![text(
                "bad.toml",
                &format!(
                    "{rotor}[measurement]\nanti_alias = \"20 Hz\"\nfilter_order = 100000000\n"
                ),
            )],
            err(&["bad.toml", "filter_order", "100000000"]),
        ),
        case(
            "config-adc-bits-64",
            "simulate --config bad.toml --duration 0.5s --out o.csv",
            vec![text(
                "bad.toml",
                &format!("{rotor}[measurement]\nadc_bits = 64\ngain = 0.01\n"),
            )],
            err(&["bad.toml", "adc_bits", "64"]),
        ),
        case(
            "config-binary-garbage",
            "blade --config g.toml",
            vec![bytes("g.toml", fixtures::random_bytes(500, 1))],
            err(&["g.toml"]),
        ),
        case(
            "config-missing-rotor",
            "blade --config e.toml",
            vec![text("e.toml", "[air]\ndensity = 1.2\n")],
            err(&["e.toml", "rotor"]),
        ),
        case(
            "preset-unknown",
            "blade --preset nope",
            vec![],
            err(&["nope", "bittanti-lovera"]),
        ),
        case(
            "preset-show-unknown",
            "preset show nope",
            vec![],
            err(&["nope"]),
        ),
        set("no-equals", "rotor.speed", &["rotor.speed"]),
        set("unknown-key", "rotor.sped=30", &["sped"]),
        set("unknown-section", "rotr.speed=30", &["rotr"]),
        set(
            "wrong-type",
            "rotor.blades=three",
            &["rotor.blades", "three"],
        ),
        set("float-count", "rotor.blades=2.5", &["rotor.blades", "2.5"]),
        set(
            "bad-unit",
            "'rotor.speed=\"8 parsecs\"'",
            &["rotor.speed", "parsecs"],
        ),
        set("empty-key", "=5", &["=5"]),
        set("table-replaced", "rotor=5", &["rotor"]),
        set("nan-speed", "rotor.speed=nan", &["rotor.speed", "nan"]),
        set("huge-speed", "rotor.speed=1e300", &["rotor.speed", "1e300"]),
        set("negative-chord", "rotor.chord=-1", &["rotor.chord", "-1"]),
        set("bad-toml-value", "rotor.speed=[", &["rotor.speed"]),
        case(
            "simulate-set-unknown",
            "simulate --config rotor.toml --set simulation.durration=1 --out o.csv",
            vec![cp("rotor.toml")],
            err(&["durration"]),
        ),
        case(
            "estimate-set-unknown",
            "estimate --method inverse --input sim.csv --set rotor.sped=1 --out e.csv",
            sim_csv(),
            err(&["sped"]),
        ),
        case(
            "estimate-broken-sidecar",
            "estimate --method inverse --input r.csv --out e.csv",
            vec![cp_as("sim.csv", "r.csv"), text("r.csv.json", "{ not json")],
            err(&["r.csv.json"]),
        ),
        case(
            "estimate-no-configuration",
            "estimate --method inverse --input r.csv --out e.csv",
            vec![cp_as("sim.csv", "r.csv")],
            err(&["r.csv", "--preset"]),
        ),
        case(
            "estimate-unknown-method",
            "estimate --method magic --input sim.csv --out e.csv",
            sim_csv(),
            err(&["--method", "magic"]),
        ),
    ];
    // Options that take one of a few words.
    let choices: &[Choice] = &[
        (
            "design-filter",
            "design-filter --sensors 0.9",
            none,
            "--metric",
            "fuzzy",
        ),
        ("spillover", "spillover", none, "--method", "telepathic"),
        (
            "place",
            "place --count 1 --grid 10",
            none,
            "--objective",
            "beauty",
        ),
        (
            "place",
            "place --count 1 --grid 10",
            none,
            "--method",
            "telepathic",
        ),
        (
            "spectrum",
            "spectrum psd --input io.csv --x u --nperseg 256",
            io,
            "--window",
            "hamming",
        ),
        (
            "spectrum",
            "spectrum psd --input io.csv --x u --nperseg 256",
            io,
            "--scaling",
            "loud",
        ),
        (
            "spectrum",
            "spectrum psd --input io.csv --x u --nperseg 256",
            io,
            "--detrend",
            "linear",
        ),
        ("daq-channels", "daq channels run.tag", tag, "--mask", "64"),
        (
            "daq-channels",
            "daq channels run.tag",
            tag,
            "--mask",
            "17-2",
        ),
        ("daq-channels", "daq channels run.tag", tag, "--mask", "two"),
        ("daq-channels", "daq channels run.tag", tag, "--mask", "2-x"),
        ("daq-decode", "daq decode run.pcm", pcm, "--format", "prdll"),
        (
            "daq-channels",
            "daq channels run.tag",
            tag,
            "--map",
            "prdll",
        ),
        (
            "modal-test",
            "modal-test --input hits.csv",
            hits,
            "--force-window",
            "50 fortnights",
        ),
        (
            "simulate",
            "simulate --config rotor.toml --out o.csv",
            crate::rotor,
            "--duration",
            "ten",
        ),
    ];
    for (sub, base, setup, option, value) in choices {
        v.push(case(
            &format!("{sub}{option}={value}"),
            &format!("{base} {option}='{value}'"),
            setup(),
            err(&[option, value]),
        ));
    }
    v
}

#[test]
fn configurations_and_overrides() {
    run_class("configuration", fixtures::dir(), configurations());
}

// ---------------------------------------------------------------------------------------------
// Numeric options: NaN, infinity, negative, zero, huge
// ---------------------------------------------------------------------------------------------

/// One case per value: `{base} {option}={value}` must be refused naming the option and the value.
fn numeric(
    cases: &mut Vec<Case>,
    base: &str,
    setup: fn() -> Vec<Fx>,
    option: &str,
    values: &[&str],
) {
    numeric_named(cases, base, setup, option, option, values)
}

/// As [`numeric`], with the name the message must use (`duration` for `--duration` that
/// becomes `simulation.duration`).
fn numeric_named(
    cases: &mut Vec<Case>,
    base: &str,
    setup: fn() -> Vec<Fx>,
    option: &str,
    named: &str,
    values: &[&str],
) {
    let sub = base.split_whitespace().take(2).collect::<Vec<_>>();
    let mut sub = if ["identify", "spectrum", "daq", "calibrate"].contains(&sub[0]) {
        sub.join("-")
    } else {
        sub[0].to_string()
    };
    // Cases of the same option on the same subcommand told apart by the objective or method.
    for key in ["--objective", "--method"] {
        let words: Vec<&str> = base.split_whitespace().collect();
        if let Some(i) = words.iter().position(|w| *w == key) {
            if let Some(v) = words.get(i + 1) {
                sub = format!("{sub}[{v}]");
            }
        }
    }
    for v in values {
        // A list of model orders is at fault by its element out of 0..=1000 (named as `nk = -1`);
        // a list of the wrong length by the whole list.
        let value = if option == "--orders" {
            v.split(',')
                .find(|e| e.parse::<i64>().map_or(true, |x| !(0..=1000).contains(&x)))
                .unwrap_or(v)
        } else {
            v
        };
        cases.push(case(
            &format!("{sub}{option}={v}"),
            &format!("{base} {option}={v}"),
            setup(),
            err(&[named, value]),
        ));
    }
}

const REAL: &[&str] = &["nan", "inf", "-1", "0", "1e300"];
const SPEEDS: &[&str] = &["nan", "inf", "-1", "0", "1e300", "-inf"];

fn none() -> Vec<Fx> {
    vec![]
}
fn io() -> Vec<Fx> {
    vec![cp("io.csv")]
}
fn ion() -> Vec<Fx> {
    vec![cp("ion.csv")]
}
fn hits() -> Vec<Fx> {
    vec![cp("hits.csv")]
}
fn pcm() -> Vec<Fx> {
    vec![cp("run.pcm")]
}
fn tag() -> Vec<Fx> {
    vec![cp("run.tag")]
}
fn rotor() -> Vec<Fx> {
    vec![cp("rotor.toml")]
}
fn prdl() -> Vec<Fx> {
    vec![cp("prdl.csv"), cp("prdl.csv.json")]
}
fn cal() -> Vec<Fx> {
    vec![cp("cal.csv"), cp("run.csv")]
}
fn shape() -> Vec<Fx> {
    vec![cp("shape.csv")]
}

fn numeric_options() -> Vec<Case> {
    let mut v = Vec::new();
    for base in [
        "blade",
        "sensors",
        "design-filter --sensors 0.9",
        "spillover",
        "place --count 1 --grid 10",
    ] {
        numeric(&mut v, base, none, "--omega", SPEEDS);
    }
    numeric(&mut v, "campbell --points 20", none, "--omega-max", SPEEDS);
    numeric(
        &mut v,
        "spectrum psd --input io.csv --x u --nperseg 256 --plots p",
        io,
        "--rotor-speed",
        SPEEDS,
    );
    numeric(
        &mut v,
        "sensors",
        none,
        "--at",
        &["nan", "inf", "-0.5", "0", "2", "1e300"],
    );
    numeric(
        &mut v,
        "design-filter",
        none,
        "--sensors",
        &["nan", "-0.5", "2"],
    );
    numeric(
        &mut v,
        "design-filter --sensors 0.9",
        none,
        "--error-bound",
        &["nan", "inf", "-1", "0"],
    );
    numeric(&mut v, "design-filter --sensors 0.9", none, "--alpha", REAL);
    numeric(&mut v, "design-filter --sensors 0.9", none, "--rate", REAL);
    numeric(
        &mut v,
        "spillover",
        none,
        "--sensors",
        &["nan", "-0.5", "2"],
    );
    numeric(
        &mut v,
        "place --count 1 --grid 10",
        none,
        "--min-spacing",
        &["nan", "inf", "-1", "2"],
    );
    numeric(
        &mut v,
        "place --count 1 --grid 10",
        none,
        "--bounds",
        &["nan,0.9", "0.9,0.1", "-1,2", "0.1,inf"],
    );
    numeric(
        &mut v,
        "place --count 2 --grid 10",
        none,
        "--fixed",
        &["nan", "-1", "2"],
    );
    numeric(
        &mut v,
        "place --count 1",
        none,
        "--candidates",
        &["nan", "-1", "2", "0.5,nan"],
    );
    numeric(
        &mut v,
        "fit-shape shape.csv",
        shape,
        "--critical-f",
        &["nan", "-1"],
    );
    numeric(
        &mut v,
        "fit-shape shape.csv",
        shape,
        "--first-power",
        &["-3", "9"],
    );
    numeric(
        &mut v,
        "fit-shape shape.csv",
        shape,
        "--max-power",
        &["-1", "1"],
    );
    numeric(
        &mut v,
        "estimate --method inverse --input sim.csv --out e.csv",
        sim_csv,
        "--error-bound",
        &["nan", "inf", "-1", "0"],
    );
    numeric(
        &mut v,
        "estimate --method inverse --input sim.csv --out e.csv --pulses b1_pitch_rad",
        sim_csv,
        "--pulse-threshold",
        &["nan", "inf"],
    );
    numeric(
        &mut v,
        "identify arx --input io.csv --y y --u u --orders 2,2,1",
        io,
        "--rate",
        &["nan", "inf", "-1", "0"],
    );
    numeric(
        &mut v,
        "identify periodic --input prdl.csv",
        prdl,
        "--forgetting",
        &["nan", "inf", "-1", "0", "2"],
    );
    numeric(
        &mut v,
        "spectrum psd --input io.csv --x u --nperseg 256",
        io,
        "--rate",
        &["nan", "inf", "-1", "0"],
    );
    numeric(
        &mut v,
        "resample --input io.csv --out r.csv",
        io,
        "--rate",
        &["nan", "inf", "-1", "0", "200", "1e300"],
    );
    for (option, values) in [
        ("--order", &["0", "17"][..]),
        ("--cutoff", &["nan", "inf", "-1", "0", "100"][..]),
    ] {
        numeric(
            &mut v,
            "resample --input io.csv --rate 50 --out r.csv",
            io,
            option,
            values,
        );
    }
    numeric(
        &mut v,
        "daq decode run.pcm",
        pcm,
        "--frame-rate",
        &["nan", "inf", "-1", "0"],
    );
    numeric(
        &mut v,
        "daq channels run.tag",
        tag,
        "--rate",
        &["nan", "inf", "-1", "0"],
    );
    numeric(
        &mut v,
        "modal-test --input hits.csv",
        hits,
        "--force-window",
        REAL,
    );
    numeric(
        &mut v,
        "modal-test --input hits.csv",
        hits,
        "--exp-window",
        &["nan", "inf", "-1", "0"],
    );
    numeric(
        &mut v,
        "modal-test --input hits.csv",
        hits,
        "--critical-f",
        &["nan", "-1"],
    );
    numeric(
        &mut v,
        "modal-test --input hits.csv",
        hits,
        "--double-hit-fraction",
        &["nan", "-0.5", "inf"],
    );
    numeric(
        &mut v,
        "modal-test --input hits.csv",
        hits,
        "--force-full-scale",
        &["nan", "-1", "0"],
    );
    numeric(
        &mut v,
        "modal-test --input hits.csv",
        hits,
        "--response-full-scale",
        &["nan", "-1", "0"],
    );
    numeric(
        &mut v,
        "modal-test --input hits.csv",
        hits,
        "--max-frequency",
        &["nan", "-1", "0"],
    );
    numeric(
        &mut v,
        "modal-test --input hits.csv",
        hits,
        "--max-power",
        &["-1", "1"],
    );
    let sim = "simulate --config rotor.toml --out o.csv";
    numeric_named(
        &mut v,
        &format!("{sim} --rate 200"),
        rotor,
        "--duration",
        "duration",
        &["nan", "inf", "-1s", "0", "1e300s"],
    );
    numeric_named(
        &mut v,
        &format!("{sim} --duration 0.5s"),
        rotor,
        "--rate",
        "rate",
        REAL,
    );
    numeric_named(
        &mut v,
        &format!("{sim} --duration 0.5s --rate 200"),
        rotor,
        "--snr",
        "snr",
        &["nan"],
    );
    v
}

#[test]
fn numeric_options_nan_inf_negative_zero_huge() {
    run_class("numeric-options", fixtures::dir(), numeric_options());
}

// ---------------------------------------------------------------------------------------------
// Counts: zero, more than there are, huge
// ---------------------------------------------------------------------------------------------

fn counts() -> Vec<Case> {
    let mut v = Vec::new();
    let huge = "100000000";
    let est = "estimate --method inverse --input sim.csv --out e.csv";
    let parx = "identify parx --input sim.csv --y b1_q1 --u b1_pitch_rad --orders 2,2,1";
    let pdc = "identify periodic --input prdl.csv";
    numeric(
        &mut v,
        "design-filter --sensors 0.9",
        none,
        "--modes",
        &["0", "99"],
    );
    numeric(
        &mut v,
        "design-filter --sensors 0.9",
        none,
        "--harmonics",
        &["0", huge],
    );
    numeric(&mut v, "spillover", none, "--modes", &["0", "99"]);
    numeric(&mut v, "spillover", none, "--harmonics", &["0", huge]);
    numeric(
        &mut v,
        "spillover --amplitudes-from sim.csv",
        sim_csv,
        "--blade",
        &["0", "99"],
    );
    numeric(
        &mut v,
        "place --count 1 --grid 10",
        none,
        "--modes",
        &["0", "99"],
    );
    numeric(&mut v, "place --count 1", none, "--grid", &["0", "1", huge]);
    numeric(
        &mut v,
        "place --count 1 --grid 10",
        none,
        "--harmonics",
        &["0", huge],
    );
    numeric(
        &mut v,
        "place --grid 10",
        none,
        "--count",
        &["0", "40", huge],
    );
    numeric(
        &mut v,
        "place --grid 10 --objective condition",
        none,
        "--count",
        &["0"],
    );
    numeric(
        &mut v,
        "place --grid 10 --objective efi",
        none,
        "--count",
        &["0"],
    );
    numeric(
        &mut v,
        "sensors",
        none,
        "--modes",
        &["0", "99", "18446744073709551615"],
    );
    numeric(
        &mut v,
        "campbell --points 20",
        none,
        "--per-rev",
        &["0", huge, "4294967295"],
    );
    numeric(&mut v, "campbell", none, "--points", &["0", "1", huge]);
    numeric(
        &mut v,
        "campbell --points 20",
        none,
        "--margin",
        &["-1", "100", "nan", "inf"],
    );
    numeric(&mut v, est, sim_csv, "--modes", &["0", "99"]);
    numeric(&mut v, est, sim_csv, "--use-sensors", &["0", "99"]);
    numeric(&mut v, est, sim_csv, "--harmonics", &["0", huge]);
    numeric(
        &mut v,
        "identify arx --input io.csv --y y --u u",
        io,
        "--orders",
        &["-1,2,1", "2,2,-1", "1000000,1,1", "2,2"],
    );
    numeric(
        &mut v,
        "identify bj --input ion.csv --y y --u u",
        ion,
        "--orders",
        &["2,2,4,4,100000000", "2,2,4,4,-1"],
    );
    numeric(
        &mut v,
        "identify oe --input io.csv --y y --u u --orders 2,2,1",
        io,
        "--transient-samples",
        &["18446744073709551615", "1000"],
    );
    numeric(&mut v, parx, sim_csv, "--harmonics", &[huge]);
    numeric(&mut v, parx, sim_csv, "--per-phase", &["0", huge]);
    numeric(&mut v, pdc, prdl, "--blade", &["0", "99"]);
    numeric(&mut v, pdc, prdl, "--blades", &["0", huge]);
    numeric(&mut v, pdc, prdl, "--modes", &["0", "99"]);
    numeric(&mut v, pdc, prdl, "--harmonics", &["0", huge]);
    numeric(
        &mut v,
        "spectrum psd --input io.csv --x u",
        io,
        "--nperseg",
        &["0", "1", "18446744073709551615", "5000000000", huge],
    );
    numeric(
        &mut v,
        "spectrum psd --input io.csv --x u --nperseg 256",
        io,
        "--overlap",
        &["256", "1000", "18446744073709551615"],
    );
    numeric(
        &mut v,
        "spectrum frf --input io.csv --x u --y y",
        io,
        "--nperseg",
        &["18446744073709551615"],
    );
    numeric(
        &mut v,
        "daq decode run.pcm",
        pcm,
        "--max-sync-errors",
        &["11", "4294967295"],
    );
    numeric(
        &mut v,
        "daq decode run.pcm",
        pcm,
        "--flywheel",
        &["4294967295"],
    );
    numeric(
        &mut v,
        "identify armax --input ion.csv --y y --u u",
        ion,
        "--orders",
        &["2,2,1,-1", "2,2,1000000,1"],
    );
    numeric(
        &mut v,
        "identify oe --input io.csv --y y --u u",
        io,
        "--orders",
        &["2,-2,1", "2,2000,1"],
    );
    numeric(
        &mut v,
        "spectrum csd --input io.csv --x u --y y",
        io,
        "--nperseg",
        &["0", "5000000000"],
    );
    numeric(
        &mut v,
        "spectrum coherence --input io.csv --x u --y y",
        io,
        "--nperseg",
        &["18446744073709551615"],
    );
    numeric(&mut v, "daq decode run.pcm", pcm, "--check", &["0"]);
    numeric(
        &mut v,
        "calibrate balance cal.csv --apply run.csv",
        cal,
        "--zero-row",
        &["0", "99999", "18446744073709551615"],
    );
    numeric(
        &mut v,
        "modal-test --input hits.csv",
        hits,
        "--modes",
        &["0", huge],
    );
    numeric(
        &mut v,
        "modal-test --input hits.csv",
        hits,
        "--max-power",
        &["2147483647"],
    );
    numeric(
        &mut v,
        "fit-shape shape.csv",
        shape,
        "--max-power",
        &["2147483647"],
    );
    numeric_named(
        &mut v,
        "simulate --config rotor.toml --out o.csv --rate 200",
        rotor,
        "--duration",
        "duration",
        &["1e12s"],
    );
    numeric_named(
        &mut v,
        "simulate --config rotor.toml --out o.csv --duration 1s",
        rotor,
        "--rate",
        "rate",
        &["1e12"],
    );
    v.push(
        case(
            "study--monte-carlo=100000000",
            "study --quick --out rep --monte-carlo 100000000",
            vec![],
            err(&["--monte-carlo", huge]),
        )
        .with_timeout(std::time::Duration::from_secs(60)),
    );
    v
}

#[test]
fn counts_zero_too_many_huge() {
    run_class("counts", fixtures::dir(), counts());
}

// ---------------------------------------------------------------------------------------------
// Tiny records (4 samples) and short records (warnings)
// ---------------------------------------------------------------------------------------------

fn tiny_and_short_records() -> Vec<Case> {
    let tiny = || rows_of("sim.csv", "tiny.csv", 4);
    let tiny_io = || rows_of("io.csv", "tiny.csv", 4);
    let tiny_prdl = || rows_of("prdl.csv", "tiny.csv", 4);
    let io = "--input tiny.csv --y y --u u";
    let hits4: String = fixtures::read_text("hits.csv")
        .lines()
        .enumerate()
        .filter(|(i, l)| *i == 0 || (l.ends_with(",0.25,1") && *i <= 4))
        .map(|(_, l)| l.to_string() + "\n")
        .collect();
    let mut lost: Vec<usize> = (20..180).collect();
    lost.retain(|k| k % 10 != 0);
    vec![
        case("estimate-inverse-4-samples", "estimate --method inverse --input tiny.csv --out e.csv", tiny(), err(&["tiny.csv"])),
        case("estimate-harmonic-4-samples", "estimate --method harmonic --input tiny.csv --out e.csv", tiny(), err(&["tiny.csv"])),
        case("estimate-kinematic-4-samples", "estimate --method kinematic --input tiny.csv --out e.csv", tiny(), err(&["tiny.csv"])),
        case("spillover-amplitudes-4-samples", "spillover --amplitudes-from tiny.csv", tiny(), err(&["tiny.csv"])),
        case("identify-arx-4-samples", &format!("identify arx {io} --orders 2,2,1"), tiny_io(), err(&["tiny.csv"])),
        case("identify-oe-4-samples", &format!("identify oe {io} --orders 2,2,1"), tiny_io(), err(&["tiny.csv"])),
        case("identify-bj-4-samples", &format!("identify bj {io} --orders 2,2,4,4,1"), tiny_io(), err(&["tiny.csv"])),
        case("identify-armax-4-samples", &format!("identify armax {io} --orders 2,2,1,1"), tiny_io(), err(&["tiny.csv"])),
        case(
            "identify-parx-4-samples",
            "identify parx --input tiny.csv --y b1_q1 --u b1_pitch_rad --orders 2,2,1 --harmonics 1",
            tiny(),
            err(&["tiny.csv"]),
        ),
        case("identify-periodic-4-samples", "identify periodic --input tiny.csv", tiny_prdl(), err(&["tiny.csv"])),
        case("spectrum-psd-4-samples", "spectrum psd --input tiny.csv --x u", tiny_io(), err(&["nperseg", "4"])),
        case("spectrum-csd-4-samples", "spectrum csd --input tiny.csv --x u --y y", tiny_io(), err(&["nperseg", "4"])),
        case("spectrum-coherence-4-samples", "spectrum coherence --input tiny.csv --x u --y y --nperseg 4", tiny_io(), err(&["tiny.csv"])),
        case("fit-shape-2-points", "fit-shape s.csv", vec![text("s.csv", "xi,eta\n0.5,0.2\n1,1\n")], err(&["s.csv"])),
        case("modal-test-4-samples", "modal-test --input h.csv", vec![text("h.csv", &hits4)], err(&["h.csv"])),
        case("calibrate-one-case", "calibrate balance c.csv", vec![text("c.csv", &fixtures::read_text("cal.csv").lines().take(12).map(|l| l.to_string() + "\n").collect::<String>())], err(&["c.csv"])),
        case("daq-decode-4-bytes", "daq decode t.pcm", vec![bytes("t.pcm", fixtures::head("run.pcm", 4))], err(&["t.pcm"])),
        case("daq-channels-4-words", "daq channels t.tag", vec![bytes("t.tag", fixtures::head("run.tag", 4 * 13 * 2))], err(&["t.tag"])),
        // A record of 1.5 revolutions: estimates and periodic coefficients need 2
        // (numerics::MIN_REVOLUTIONS), so an error naming the revolutions; spillover amplitudes
        // and PARX give a result with a warning; telemetry mostly lost, a result with a warning.
        case(
            "estimate-few-revolutions",
            "estimate --method inverse --input short.csv --out e.csv",
            rows_of("sim.csv", "short.csv", fixtures::SHORT_ROWS),
            err(&["revolutions"]),
        ),
        case(
            "spillover-amplitudes-few-revolutions",
            "spillover --amplitudes-from short.csv",
            rows_of("sim.csv", "short.csv", fixtures::SHORT_ROWS),
            warn(&["revolution"]),
        ),
        case(
            "identify-periodic-few-revolutions",
            "identify periodic --input short.csv",
            rows_of("prdl.csv", "short.csv", 150),
            err(&["revolutions"]),
        ),
        case(
            "identify-parx-few-revolutions",
            "identify parx --input short.csv --y b1_q1 --u b1_pitch_rad --orders 2,2,1 --harmonics 1",
            rows_of("sim.csv", "short.csv", fixtures::SHORT_ROWS),
            warn(&["revolution"]),
        ),
        case(
            "daq-decode-mostly-lost",
            "daq decode lossy.pcm --out f.csv",
            vec![bytes("lossy.pcm", fixtures::pcm(200, &lost, &[]))],
            warn(&["lost"]),
        ),
    ]
}

#[test]
fn tiny_and_short_records_are_refused_or_doubted() {
    run_class("records", fixtures::dir(), tiny_and_short_records());
}

// ---------------------------------------------------------------------------------------------
// Every example of issue #11, as written
// ---------------------------------------------------------------------------------------------

fn issue_examples() -> Vec<Case> {
    let secs = std::time::Duration::from_secs;
    let mut ed_current = String::new();
    // OpenFAST's current blade-file layout: the 5-column property table without PitchAxis.
    for l in fixtures::read_text("blade.dat").lines() {
        let cells: Vec<&str> = l.split_whitespace().collect();
        if cells.len() == 6
            && (cells[0] == "BlFract" || cells[0] == "(-)" || cells[0].contains('E'))
        {
            let kept: Vec<&str> = cells
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != 1)
                .map(|(_, c)| *c)
                .collect();
            ed_current.push_str(&kept.join("  "));
        } else {
            ed_current.push_str(l);
        }
        ed_current.push('\n');
    }
    let ed_iea = fixtures::replaced("blade.dat", "BldFlDmp(1)", "BldFlDmp1")
        .replace("BldFlDmp(2)", "BldFlDmp2")
        .replace("BldEdDmp(1)", "BldEdDmp1");
    let slips = fixtures::pcm(200, &[], &[60, 120]);
    vec![
        case(
            "spectrum-psd-out-good-csv",
            "spectrum psd --input good.csv --x u --nperseg 256 --out good.csv",
            vec![cp_as("io.csv", "good.csv")],
            err(&["good.csv"]),
        ),
        case(
            "daq-decode-two-bit-slips",
            "daq decode slips.pcm --out frames.csv --json",
            vec![bytes("slips.pcm", slips)],
            ok(no_slipped_frame_delivered_as_good()),
        ),
        case(
            "spectrum-nperseg-u64-max",
            "spectrum psd --input io.csv --x u --nperseg 18446744073709551615",
            io(),
            err(&["--nperseg", "18446744073709551615"]),
        ),
        case(
            "spectrum-nperseg-5e9",
            "spectrum psd --input io.csv --x u --nperseg 5000000000",
            io(),
            err(&["--nperseg", "5000000000"]),
        ),
        case(
            "place-count-0-spillover",
            "place --count 0 --objective spillover",
            vec![],
            err(&["--count", "0"]),
        ),
        case(
            "arx-values-near-1e200",
            "identify arx --input big.csv --y y --u u --orders 2,2,1 --json",
            vec![text("big.csv", &fixtures::io_csv(fixtures::IO_ROWS, 1e200, 0.0))],
            err_or_ok(&["big.csv"], arx_recovers()),
        ),
        case(
            "oe-values-near-1e200",
            "identify oe --input big.csv --y y --u u --orders 2,2,1 --json",
            vec![text("big.csv", &fixtures::io_csv(fixtures::IO_ROWS, 1e200, 0.0))],
            err_or_ok(&["big.csv"], no_nonsense()),
        ),
        case("blade-omega-0.001-rad-s", "blade --omega 0.001", vec![], err_or_ok(&["--omega", "0.001"], no_nonsense())),
        case("blade-omega-0.0001-rpm", "blade --omega '0.0001 rpm'", vec![], err_or_ok(&["--omega", "0.0001"], no_nonsense())),
        case(
            "simulate-speed-0.001-rad-s",
            "simulate --config rotor.toml --set rotor.speed=0.001 --duration 0.5s --rate 200 --out o.csv",
            rotor(),
            err_or_ok(&["rotor.speed", "0.001"], any_result()),
        ),
        case("campbell-0.0001-rpm", "campbell --omega-max '0.0001 rpm' --points 20", vec![], err_or_ok(&["--omega-max"], no_nonsense())),
        case("sensors-0.0001-rpm", "sensors --omega '0.0001 rpm'", vec![], err_or_ok(&["--omega"], no_nonsense())),
        case(
            "design-filter-harmonics-1e8",
            "design-filter --sensors 0.9 --harmonics 100000000",
            vec![],
            err(&["--harmonics", "100000000"]),
        ),
        case("spillover-harmonics-1e8", "spillover --harmonics 100000000", vec![], err(&["--harmonics", "100000000"])),
        case("campbell-per-rev-1e8", "campbell --per-rev 100000000", vec![], err(&["--per-rev", "100000000"])),
        case(
            "place-combinatorial-search",
            "place --modes 1 --count 6 --grid 1000 --objective condition",
            vec![],
            err(&["evaluations"]),
        ),
        case(
            "place-combinatorial-spillover",
            "place --modes 1 --count 5 --grid 400 --min-spacing 0",
            vec![],
            err(&["evaluations"]),
        ),
        case("spectrum-input-dev-zero", "spectrum psd --input /dev/zero --x u", vec![], err(&["/dev/zero"])),
        case(
            "pitch-file-dev-zero",
            "simulate --config p.toml --duration 0.5s --out o.csv",
            vec![text(
                "p.toml",
                &format!("{}\n[[pitch]]\nkind = \"file\"\npath = \"/dev/zero\"\n", fixtures::ROTOR_TOML),
            )],
            err(&["/dev/zero"]),
        ),
        case(
            "uff-ascii-header-point-count",
            "modal-test --input h.uff",
            vec![text("h.uff", &uff_point_count(&fixtures::read_text("frf.uff"), "2000000000"))],
            err(&["h.uff", "2000000000"]),
        ),
        case(
            "parquet-footer-row-count",
            "spectrum psd --input l.parquet --x b1_q1 --nperseg 64",
            vec![bytes("l.parquet", fixtures::parquet_lying_rows("sim.parquet", fixtures::SIM_ROWS, 4_000_000_000_000))],
            err(&["l.parquet"]),
        ),
        case(
            "frf-zero-input-all-nan",
            "spectrum frf --input z.csv --x zero_force --y y --nperseg 256",
            vec![{
                let t = fixtures::read_text("io.csv").replacen("time_s,u,", "time_s,zero_force,", 1);
                let mut out = String::new();
                for (i, l) in t.lines().enumerate() {
                    if i == 0 {
                        out.push_str(l);
                    } else {
                        let c: Vec<&str> = l.split(',').collect();
                        out.push_str(&format!("{},0,{},{}", c[0], c[2], c[3]));
                    }
                    out.push('\n');
                }
                text("z.csv", &out)
            }],
            err(&["zero_force"]),
        ),
        case(
            "coherence-zero-input-all-nan",
            "spectrum coherence --input z.csv --x u --y zero --nperseg 256",
            vec![io_with("z.csv", "sine", |_, _| "0".into()), ],
            err(&["zero"]),
        )
        ,
        case(
            "psd-huge-values-nan",
            "spectrum psd --input big.csv --x u --nperseg 256 --json",
            vec![text("big.csv", &fixtures::io_csv(fixtures::IO_ROWS, 1e200, 0.0))],
            err_or_ok(&["big.csv"], no_nonsense()),
        ),
        case("daq-channels-rate-0", "daq channels run.tag --rate 0 --out c.csv", tag(), err(&["--rate", "0"])),
        case(
            "daq-channels-random-bytes",
            "daq channels random.tag --json",
            vec![bytes("random.tag", fixtures::random_bytes(60000, 42))],
            err(&["random.tag"]),
        ),
        case(
            "fit-shape-nan-coefficients",
            "fit-shape s.csv",
            vec![text("s.csv", "xi,eta\n0,0\n0,0\n0,0\n1,1\n1,1\n1,1\n")],
            err(&["s.csv"]),
        ),
        case(
            "modal-test-modes-50",
            "modal-test --input hits.csv --modes 50",
            hits(),
            err_or_warn(&["50"]),
        ),
        case("daq-decode-empty-file", "daq decode empty.pcm", vec![text("empty.pcm", "")], err(&["empty.pcm"])),
        case("spillover-harmonics-0", "spillover --harmonics 0", vec![], err(&["--harmonics", "0"])),
        case(
            "elastodyn-negative-stiffness",
            "import elastodyn blade.dat",
            vec![text("blade.dat", &fixtures::replaced("blade.dat", "5.0170000E+09", "-5.0170000E+09"))],
            err(&["blade.dat", "FlpStff"]),
        ),
        case(
            "elastodyn-non-monotonic-span",
            "import elastodyn blade.dat",
            vec![text("blade.dat", &fixtures::replaced("blade.dat", "7.5000000E-01  2.5", "1.5000000E-01  2.5"))],
            err(&["blade.dat", "BlFract"]),
        ),
        case(
            "elastodyn-current-5-column-layout",
            "import elastodyn blade.dat",
            vec![text("blade.dat", &ed_current)],
            ok(stdout_has("[blade]")),
        ),
        case(
            "elastodyn-iea-15-labels",
            "import elastodyn IEA-15-240-RWT_ElastoDyn_blade.dat",
            vec![text("IEA-15-240-RWT_ElastoDyn_blade.dat", &ed_iea)],
            ok(stdout_has("[blade]")),
        ),
        case(
            "toml-error-one-line",
            "blade --config bad.toml",
            vec![text("bad.toml", &fixtures::ROTOR_TOML.replacen("chord = 0.47", "chord = = 0.47", 1))],
            err(&["bad.toml", "chord"]),
        ),
        case("missing-file-said-once", "blade --config missing.toml", vec![], err(&["missing.toml"])),
        case(
            "input-format-not-called-output",
            "spectrum psd --input data.txt --x u",
            vec![cp_as("io.csv", "data.txt")],
            err(&["data.txt", "!output format"]),
        ),
        case(
            "estimate-modes-99-blames-modes",
            "estimate --method inverse --input sim.csv --modes 99 --out e.csv",
            sim_csv(),
            err(&["--modes", "99", "!--use-sensors"]),
        ),
        case("huge-value-not-300-digits", "blade --omega 1e300", vec![], err(&["--omega", "1e300"])),
        case(
            "study-out-deletes-unrelated-files",
            "study --quick --out DIR",
            vec![mkdir("DIR"), text("DIR/thesis.tex", "\\documentclass{book}\n")],
            err(&["DIR"]),
        )
        .with_timeout(secs(120)),
    ]
}

/// `daq decode` of `fixtures::pcm(200, &[], &[60, 120])`: every row of `frames.csv` either
/// carries its frame's words exactly (`fixtures::data_word`) or is marked bad in a quality
/// column; a slipped frame is never delivered as good.
fn no_slipped_frame_delivered_as_good() -> Check {
    Box::new(|_, dir| {
        let text = std::fs::read_to_string(dir.join("frames.csv"))
            .map_err(|e| format!("frames.csv: {e}"))?;
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
        let col = |n: &str| header.iter().position(|h| *h == n);
        let frame = col("frame").ok_or("frames.csv has no frame column")?;
        let quality = header
            .iter()
            .position(|h| h.contains("quality") || h.contains("good") || h.contains("valid"));
        let first = col("ch1_v").ok_or("frames.csv has no ch1_v column")?;
        let mut bad = Vec::new();
        for l in lines {
            let c: Vec<f64> = l
                .split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect();
            if let Some(q) = quality {
                if c[q] < 0.5 {
                    continue;
                }
            }
            let k = c[frame] as usize;
            let wrong = (0..44).any(|i| {
                let code = fixtures::data_word(k, i) as f64;
                (c[first + i] - (-5.0 + code * 10.0 / 1024.0)).abs() > 1e-9
            });
            if wrong {
                bad.push(k);
            }
        }
        if bad.is_empty() {
            Ok(())
        } else {
            Err(format!("frames {bad:?} delivered as good with wrong words"))
        }
    })
}

#[test]
fn every_example_of_issue_11_as_written() {
    run_class("issue-examples", fixtures::dir(), issue_examples());
}

// ---------------------------------------------------------------------------------------------
// Usage errors caught by the argument parser
// ---------------------------------------------------------------------------------------------

fn usage() -> Vec<Case> {
    vec![
        case(
            "spectrum-nperseg-negative",
            "spectrum psd --input io.csv --x u --nperseg=-1",
            io(),
            err(&["--nperseg", "-1"]),
        ),
        case(
            "campbell-points-nan",
            "campbell --points nan",
            vec![],
            err(&["--points", "nan"]),
        ),
        case(
            "campbell-per-rev-overflow",
            "campbell --per-rev 4294967296",
            vec![],
            err(&["--per-rev", "4294967296"]),
        ),
        case(
            "simulate-seed-negative",
            "simulate --config rotor.toml --seed=-1 --out o.csv",
            rotor(),
            err(&["--seed", "-1"]),
        ),
        case(
            "design-filter-harmonics-fraction",
            "design-filter --sensors 0.9 --harmonics 1.5",
            vec![],
            err(&["--harmonics", "1.5"]),
        ),
        case(
            "blade-unknown-option",
            "blade --omgea 30",
            vec![],
            err(&["--omgea"]),
        ),
        case(
            "identify-missing-orders",
            "identify arx --input io.csv --y y --u u",
            io(),
            err(&["--orders"]),
        ),
        case(
            "spectrum-unknown-kind",
            "spectrum psdd --input io.csv --x u",
            io(),
            err(&["psdd"]),
        ),
        case(
            "modal-test-unknown-format",
            "modal-test --input hits.csv --format xls",
            hits(),
            err(&["--format", "xls"]),
        ),
    ]
}

#[test]
fn usage_errors_from_the_argument_parser() {
    run_class("usage", fixtures::dir(), usage());
}

// ---------------------------------------------------------------------------------------------
// Interrupts, broken pipes, umask
// ---------------------------------------------------------------------------------------------

#[test]
fn interrupted_runs_leave_nothing_behind() {
    run_scenarios("interrupts", scenarios::interrupts(fixtures::dir()));
}

#[test]
fn broken_pipe_exits_quietly() {
    run_scenarios("broken-pipe", scenarios::broken_pipes(fixtures::dir()));
}

#[test]
fn output_files_follow_the_umask() {
    run_scenarios("umask", scenarios::umask(fixtures::dir()));
}
