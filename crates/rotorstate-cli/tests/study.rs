//! `rotorstate study`: files written, bad configuration refused before any work, and the report
//! rendered by headless Chromium without console errors and not blank.

use std::path::Path;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotorstate"))
}

fn quick_study(dir: &Path) {
    let out = bin()
        .args(["study", "--preset", "bittanti-lovera", "--quick", "--out"])
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn quick_study_writes_report_metrics_and_parquet() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("report");
    quick_study(&dir);
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(html.contains("<svg") && html.contains("Table 1") && !html.contains("<script"));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    let r = &m["results"];
    assert!(
        r["table1"]["tip_error"].as_f64().unwrap() > r["table1"]["root_error"].as_f64().unwrap()
    );
    assert_eq!(r["transients"]["runs"].as_array().unwrap().len(), 4);
    assert!(r["identification"]["rows"].as_array().unwrap().len() >= 4);
    assert!(dir.join("transient_inverse_k2.parquet").exists());
    assert!(dir.join("identification_A.parquet").exists());
}

/// `simulation.rate` is the study's sample rate (read back from the record's time column, not
/// from what the study reports of itself), and a setting the study overrides is named as not
/// used, in the printed result and in `metrics.json`.
#[test]
fn a_study_runs_at_the_configured_rate_and_names_the_settings_it_does_not_use() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("prdl");
    let out = bin()
        .args(["study", "--preset", "prdl", "--quick", "--out"])
        .arg(&dir)
        .args([
            "--set",
            "simulation.rate=2000",
            "--set",
            "simulation.seed=4",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let record = rotorstate_io::record::read_record(&dir.join("prdl_observer.parquet")).unwrap();
    let t = record.column("time_s").unwrap();
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    assert!((dt - 1.0 / 2000.0).abs() < 1e-12, "time step {dt} s");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["results"]["sample_rate_hz"], 2000.0);
    let notes = m["settings_not_used"].as_array().unwrap();
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(notes[0].as_str().unwrap().starts_with("simulation.seed"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("note: simulation.seed is not used"),
        "{stdout}"
    );
}

#[test]
fn quick_prdl_study_writes_its_report_metrics_and_record() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("prdl");
    let out = bin()
        .args(["study", "--preset", "prdl", "--quick", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["study"], "prdl");
    let verdicts = m["results"]["verdicts"].as_array().unwrap();
    assert_eq!(verdicts.len(), 3);
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(html.contains("<svg") && !html.contains("<script"));
    // A readable window of the time histories, the whole-record statistics beside it.
    assert!(
        html.contains("last 3 revolutions"),
        "no time-history window"
    );
    assert!(html.contains("RMS observer") && html.contains("peak true"));
    // The printed summary is the verdicts' words.
    let stdout = String::from_utf8_lossy(&out.stdout);
    for v in verdicts {
        assert!(stdout.contains(v.as_str().unwrap()), "{v}");
    }
    let record = rotorstate_io::record::read_record(&dir.join("prdl_observer.parquet")).unwrap();
    let names: Vec<&str> = record.names().collect();
    assert_eq!(
        names,
        [
            "time_s",
            "q1_true",
            "q1_estimated",
            "q2_true",
            "q2_estimated"
        ]
    );
    assert_eq!(record.metadata["rotorstate.source"], "preset prdl");
}

#[test]
fn bad_configuration_fails_before_any_work_and_creates_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("report");
    let out = bin()
        .args([
            "study",
            "--preset",
            "bittanti-lovera",
            "--set",
            "sensors.stations=[0.5,1.2]",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(
        err.starts_with("error: preset bittanti-lovera: sensors"),
        "{err}"
    );
    // The same message as another subcommand.
    let other = bin()
        .args([
            "sensors",
            "--preset",
            "bittanti-lovera",
            "--set",
            "sensors.stations=[0.5,1.2]",
        ])
        .output()
        .unwrap();
    let other_err = String::from_utf8_lossy(&other.stderr);
    assert_eq!(err, other_err);
    assert!(!dir.exists());
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
}

#[test]
fn report_renders_in_headless_chromium_without_console_errors() {
    // The only way to skip this test is to ask for it: ROTORSTATE_SKIP_BROWSER=1 (run-tests.sh
    // then prints a warning banner; .ci/run never sets it). A missing Chromium fails the test.
    if std::env::var("ROTORSTATE_SKIP_BROWSER").as_deref() == Ok("1") {
        let line = "SKIPPED: report_renders_in_headless_chromium_without_console_errors (ROTORSTATE_SKIP_BROWSER=1): the report was NOT rendered";
        println!("{line}");
        eprintln!("{line}");
        return;
    }
    let chromium = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .into_iter()
        .map(Path::new)
        .find(|p| p.exists())
        .expect("chromium is missing (/usr/bin/chromium): install it (apt-get install -y chromium), or set ROTORSTATE_SKIP_BROWSER=1 to skip this test on purpose");
    let tmp = tempfile::Builder::new()
        .prefix("rotorstate-browser-")
        .tempdir()
        .unwrap();
    let dir = tmp.path().join("report");
    quick_study(&dir);
    let png = tmp.path().join("report.png");
    let out = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1280,4000",
        ])
        .arg(format!(
            "--user-data-dir={}",
            tmp.path().join("profile").display()
        ))
        .arg(format!("--screenshot={}", png.display()))
        .arg(format!("file://{}", dir.join("report.html").display()))
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "chromium failed ({}):\n{log}",
        out.status
    );
    assert!(
        !log.contains("Uncaught") && !log.contains("ERROR:CONSOLE"),
        "console errors:\n{log}"
    );
    let bytes = std::fs::read(&png).expect("screenshot written");
    assert_eq!(&bytes[1..4], b"PNG");
    // A blank white 1280x4000 page compresses to a few kB; the report is hundreds of kB.
    assert!(
        bytes.len() > 100_000,
        "screenshot looks blank: {} bytes",
        bytes.len()
    );
    let keep = std::env::temp_dir().join("rotorstate-report-screenshot.png");
    std::fs::copy(&png, &keep).unwrap();
    println!("screenshot: {}", keep.display());
}
