//! `rotorstate serve` and `rotorstate replay` end to end on the loopback interface, ephemeral
//! ports, every wait bounded: a simulated record replayed at 20× gives the subscriber every
//! sequence number once with the offline `rotorstate estimate` estimates bit for bit; faults
//! are counted and dropped; /metrics and /api/status agree; SIGTERM stops it promptly with
//! exit status 0 and a readable recording.

mod common;

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::rotorstate;
use rotorstate_live::layout::{decode_control, Control};

/// The tests of this file one at a time: each runs a server and a sender at thousands of
/// datagrams per second, and side by side on two cores they would starve each other's
/// receivers (UDP drops what a descheduled receiver cannot take).
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// A subscriber socket with the largest receive buffer the system allows.
fn subscriber() -> UdpSocket {
    let sub = UdpSocket::bind("127.0.0.1:0").unwrap();
    let _ = socket2::SockRef::from(&sub).set_recv_buffer_size(8 << 20);
    sub
}

/// A running `rotorstate serve`.
struct Server {
    child: Child,
    udp: SocketAddr,
    http: SocketAddr,
    lines: mpsc::Receiver<String>,
}

impl Server {
    fn start(args: &[&str]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_rotorstate"))
            .arg("serve")
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start rotorstate serve");
        let out = BufReader::new(child.stdout.take().unwrap());
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in out.lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let first = lines
            .recv_timeout(Duration::from_secs(20))
            .expect("serve prints its addresses");
        let field = |k: &str| -> SocketAddr {
            let v = first
                .split_whitespace()
                .find_map(|w| w.strip_prefix(k))
                .unwrap_or_else(|| panic!("{k} in {first}"));
            v.parse().unwrap()
        };
        Server {
            udp: field("udp="),
            http: field("http="),
            child,
            lines,
        }
    }

    /// SIGTERM, then the exit status within `bound`, and the last line printed.
    fn terminate(mut self, bound: Duration) -> (i32, Vec<String>) {
        let pid = self.child.id().to_string();
        let killed = Command::new("kill").args(["-TERM", &pid]).status().unwrap();
        assert!(killed.success());
        let t0 = Instant::now();
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                let rest: Vec<String> = self.lines.try_iter().collect();
                return (s.code().unwrap_or(-1), rest);
            }
            if t0.elapsed() > bound {
                let _ = self.child.kill();
                panic!("serve did not stop within {bound:?} of SIGTERM");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// GET `path` from `addr`: status code and body (5 s bound).
fn get(addr: SocketAddr, path: &str) -> (u16, String) {
    let mut s = TcpStream::connect_timeout(&addr, Duration::from_secs(5)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut text = String::new();
    s.read_to_string(&mut text).unwrap();
    let code = text[9..12].parse().unwrap();
    let body = text
        .split_once("\r\n\r\n")
        .map(|(_, b)| b.to_string())
        .unwrap_or_default();
    (code, body)
}

fn status(addr: SocketAddr) -> serde_json::Value {
    let (code, body) = get(addr, "/api/status");
    assert_eq!(code, 200, "{body}");
    serde_json::from_str(&body).unwrap()
}

/// The status once `key` reaches `value` (polled for at most 5 s).
fn status_when(addr: SocketAddr, key: &str, value: u64) -> serde_json::Value {
    let t0 = Instant::now();
    loop {
        let s = status(addr);
        if s[key].as_u64() == Some(value) || t0.elapsed() > Duration::from_secs(5) {
            return s;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The Prometheus samples without labels: name → value.
fn metrics(addr: SocketAddr) -> BTreeMap<String, f64> {
    let (code, body) = get(addr, "/metrics");
    assert_eq!(code, 200);
    body.lines()
        .filter(|l| !l.starts_with('#') && !l.contains('{'))
        .map(|l| {
            let (n, v) = l.split_once(' ').unwrap_or_else(|| panic!("{l}"));
            (n.to_string(), v.parse().unwrap_or(f64::NAN))
        })
        .collect()
}

/// Receive control datagrams on `sock` until `last` is seen or nothing comes for 3 s.
fn collect(sock: UdpSocket, last: u64) -> std::thread::JoinHandle<Vec<Control>> {
    std::thread::spawn(move || {
        sock.set_read_timeout(Some(Duration::from_secs(3))).unwrap();
        let mut buf = [0u8; 65536];
        let mut got = Vec::new();
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(60) {
            let Ok(n) = sock.recv(&mut buf) else { break };
            let c = decode_control(&buf[..n]).expect("a control datagram");
            let done = c.seq == last;
            got.push(c);
            if done {
                break;
            }
        }
        got
    })
}

/// Simulate `seconds` of the 5-blade rotor at 500 Hz to `dir/run.parquet`; its rows and the
/// sample rate `rotorstate estimate` derives from its time column (as text that parses back
/// to the same f64).
fn simulated(dir: &Path, seconds: &str) -> (String, usize, String) {
    let run = dir.join("run.parquet");
    let (code, _, err) = rotorstate(&[
        "simulate",
        "--preset",
        "bittanti-lovera",
        "--set",
        "flight.advance_ratio=0.2",
        "--duration",
        seconds,
        "--rate",
        "500",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let record = rotorstate_io::record::read_record(&run).unwrap();
    let dt = record.sample_time().unwrap();
    (
        run.to_str().unwrap().to_string(),
        record.rows(),
        format!("{:?}", 1.0 / dt),
    )
}

fn replay(file: &str, to: SocketAddr, speed: &str, extra: &[&str]) -> String {
    let to = format!("udp://{to}");
    let mut args = vec!["replay", file, "--to", &to, "--speed", speed];
    args.extend_from_slice(extra);
    let (code, out, err) = rotorstate(&args);
    assert_eq!(code, 0, "{err}");
    out
}

#[test]
fn replayed_estimates_equal_the_offline_estimate_bit_for_bit() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let (run, rows, rate) = simulated(dir.path(), "2s");
    let est = dir.path().join("est.parquet");
    let (code, _, err) = rotorstate(&[
        "estimate",
        "--method",
        "inverse",
        "--modes",
        "2",
        "--input",
        &run,
        "--out",
        est.to_str().unwrap(),
        "--keep",
        "none",
    ]);
    assert_eq!(code, 0, "{err}");
    let offline = rotorstate_io::record::read_record(&est).unwrap();

    let sub = subscriber();
    let publish = format!("udp://{}", sub.local_addr().unwrap());
    let server = Server::start(&[
        "--preset",
        "bittanti-lovera",
        "--method",
        "inverse",
        "--modes",
        "2",
        "--rate",
        &rate,
        "--input",
        "udp://127.0.0.1:0",
        "--http",
        "127.0.0.1:0",
        "--publish",
        &publish,
    ]);
    let got = collect(sub, rows as u64 - 1);
    let sent = replay(&run, server.udp, "20", &[]);
    assert!(sent.contains(&format!("sent {rows} scans")), "{sent}");
    let got = got.join().unwrap();
    // Every sequence number once, in order (loopback, one sender).
    let seqs: Vec<u64> = got.iter().map(|c| c.seq).collect();
    if seqs.len() != rows {
        panic!(
            "{} of {rows} control datagrams; the service: {}",
            seqs.len(),
            status(server.http)
        );
    }
    assert_eq!(seqs, (0..rows as u64).collect::<Vec<_>>());
    // The same estimators (designed by the same EstimatorSpec at the same rate), stepped on
    // the same f64 values in the same order: identical bits.
    let mut compared = 0;
    for blade in 1..=5 {
        let valid = offline.column(&format!("b{blade}_valid")).unwrap();
        for mode in 1..=2 {
            let q = offline.column(&format!("b{blade}_q{mode}_est")).unwrap();
            let qd = offline.column(&format!("b{blade}_qd{mode}_est")).unwrap();
            for (k, c) in got.iter().enumerate() {
                let (b, j) = (blade - 1, mode - 1);
                assert_eq!(
                    c.position[b][j].to_bits(),
                    q[k].to_bits(),
                    "q b{blade} m{mode} row {k}"
                );
                assert_eq!(
                    c.velocity[b][j].to_bits(),
                    qd[k].to_bits(),
                    "qd b{blade} m{mode} row {k}"
                );
                assert_eq!(c.valid[b], valid[k] > 0.5, "valid b{blade} row {k}");
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 10 * rows);
    let s = status(server.http);
    assert_eq!(s["scans_received"], rows);
    assert_eq!(s["scans_lost"], 0);
    assert_eq!(s["estimator_resets"], 0);
    assert_eq!(s["blades"], 5);
    assert_eq!(s["modes"], 2);
    assert_eq!(s["sensors"], 4);
    // The latency of the last scan is counted just after its datagram is sent.
    let t0 = Instant::now();
    let m = loop {
        let m = metrics(server.http);
        if m["rotorstate_latency_seconds_count"] as usize == rows || t0.elapsed().as_secs() > 5 {
            break m;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(m["rotorstate_scans_received_total"] as usize, rows);
    assert_eq!(m["rotorstate_latency_seconds_count"] as usize, rows);
    // The preset's rotor speed is 27 rad/s: from the azimuth of successive scans, 27/2π Hz.
    let hz = s["rotor_speed_hz"].as_f64().unwrap();
    assert!((hz - 27.0 / std::f64::consts::TAU).abs() < 1e-6, "{hz}");
    let (code, _) = server.terminate(Duration::from_secs(2));
    assert_eq!(code, 0);
}

#[test]
fn faults_are_counted_dropped_and_survived() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let (run, rows, rate) = simulated(dir.path(), "2s");
    let sub = subscriber();
    let publish = format!("udp://{}", sub.local_addr().unwrap());
    let rec = dir.path().join("rec");
    let server = Server::start(&[
        "--preset",
        "bittanti-lovera",
        "--modes",
        "1",
        "--rate",
        &rate,
        "--input",
        "udp://127.0.0.1:0",
        "--http",
        "127.0.0.1:0",
        "--publish",
        &publish,
        "--record",
        rec.to_str().unwrap(),
    ]);
    let got = collect(sub, rows as u64 - 1);
    let faults =
        "gap@100+10,reorder@200,duplicate@300,truncate@400,garbage@500,pause@600+300,seed=3";
    // 5× (2 500 scans/s): the counts below assume the kernel drops nothing, which holds with
    // slack on a loaded 2-core machine at this pace.
    let sent = replay(&run, server.udp, "5", &["--faults", faults]);
    assert!(
        sent.contains(
            "1 gaps (10 rows skipped), 1 pauses, 1 reordered, 1 duplicated, 1 truncated, 1 garbage"
        ),
        "{sent}"
    );
    let got = got.join().unwrap();
    let seqs: Vec<u64> = got.iter().map(|c| c.seq).collect();
    let expected: Vec<u64> = (0..rows as u64)
        .filter(|s| !(100..110).contains(s) && *s != 200)
        .collect();
    // Seq 201 arrives before 200: 201 is estimated after a one-scan gap, 200 is late; the
    // duplicate of 300 and the malformed datagrams are dropped.
    assert_eq!(seqs, expected);
    let s = status(server.http);
    assert_eq!(s["scans_lost"], 11, "{s}");
    assert_eq!(s["scans_late"], 1);
    assert_eq!(s["scans_duplicate"], 1);
    assert_eq!(s["scans_malformed"], 2);
    assert_eq!(
        s["estimator_resets"], 2,
        "the gap and the reorder; the pause resets nothing"
    );
    assert_eq!(s["scans_received"], rows as u64 - 10 + 1);
    let m = metrics(server.http);
    for (k, name) in [
        ("scans_lost", "rotorstate_scans_lost_total"),
        ("scans_late", "rotorstate_scans_late_total"),
        ("scans_duplicate", "rotorstate_scans_duplicate_total"),
        ("scans_malformed", "rotorstate_scans_malformed_total"),
        ("estimator_resets", "rotorstate_estimator_resets_total"),
    ] {
        assert_eq!(s[k].as_u64().unwrap(), m[name] as u64, "{k}");
    }
    // Still alive: the sender resumes where it stopped (the next sequence number): nothing
    // lost, nothing reset.
    let next = rows.to_string();
    replay(&run, server.udp, "5", &["--first-seq", &next]);
    let s = status_when(server.http, "scans_received", 2 * rows as u64 - 9);
    assert_eq!(s["scans_received"], 2 * rows as u64 - 9, "{s}");
    assert_eq!(s["scans_lost"], 11, "{s}");
    assert_eq!(s["estimator_resets"], 2, "{s}");
    let (code, lines) = server.terminate(Duration::from_secs(2));
    assert_eq!(code, 0, "{lines:?}");
    // SIGTERM during the recording left a complete Parquet file: every estimated scan a row.
    let files: Vec<_> = std::fs::read_dir(&rec)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    let parquet: Vec<_> = files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "parquet"))
        .collect();
    assert_eq!(parquet.len(), 1, "{files:?}");
    let r = rotorstate_io::record::read_record(parquet[0]).unwrap();
    assert_eq!(r.rows(), expected.len() + rows);
    let seq = r.column("seq").unwrap();
    assert_eq!(seq[0] as u64, 0);
    assert_eq!(seq[expected.len() - 1] as usize, rows - 1);
    assert!(r.column("b5_q1_est").is_ok() && r.column("b5_acc4_mps2").is_ok());
}

#[test]
fn remote_binding_needs_a_flag_and_a_token() {
    let _serial = serial();
    let line = common::refused(
        &[
            "serve",
            "--preset",
            "bittanti-lovera",
            "--http",
            "0.0.0.0:0",
            "--input",
            "udp://127.0.0.1:0",
        ],
        &["--http", "--allow-remote"],
    );
    assert!(line.contains("loopback"), "{line}");
    let server = Server::start(&[
        "--preset",
        "bittanti-lovera",
        "--input",
        "udp://127.0.0.1:0",
        "--http",
        "127.0.0.1:0",
        "--token",
        "s3cret",
        "--allow-from",
        "192.0.2.0/24",
    ]);
    assert_eq!(get(server.http, "/api/status").0, 401);
    assert_eq!(get(server.http, "/metrics").0, 401);
    assert_eq!(get(server.http, "/ws").0, 401);
    assert_eq!(get(server.http, "/vendor/uPlot.min.css").0, 401);
    assert_eq!(get(server.http, "/?token=wrong").0, 401);
    assert_eq!(get(server.http, "/api/status?token=s3cret").0, 200);
    assert_eq!(get(server.http, "/?token=s3cret").0, 200);
    // Scans from 127.0.0.1 are outside --allow-from: rejected, not estimated.
    let dir = tempfile::tempdir().unwrap();
    let (run, rows, _) = simulated(dir.path(), "0.5s");
    replay(&run, server.udp, "5", &[]);
    let t0 = Instant::now();
    let s = loop {
        let (_, body) = get(server.http, "/api/status?token=s3cret");
        let s: serde_json::Value = serde_json::from_str(&body).unwrap();
        if s["scans_rejected"] == rows || t0.elapsed() > Duration::from_secs(5) {
            break s;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(s["scans_rejected"], rows, "{s}");
    assert_eq!(s["scans_received"], 0);
    let (code, _) = server.terminate(Duration::from_secs(2));
    assert_eq!(code, 0);
}

#[test]
fn recordings_rotate_and_every_file_is_complete() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let (run, rows, rate) = simulated(dir.path(), "1s");
    let rec = dir.path().join("rec");
    let server = Server::start(&[
        "--preset",
        "bittanti-lovera",
        "--rate",
        &rate,
        "--input",
        "udp://127.0.0.1:0",
        "--http",
        "127.0.0.1:0",
        "--record",
        rec.to_str().unwrap(),
        "--rotate-s",
        "0.25",
    ]);
    // At real time (1 s): a new file every 0.25 s.
    let to = format!("udp://{}", server.udp);
    let (code, _, err) = rotorstate(&["replay", &run, "--to", &to, "--speed", "1"]);
    assert_eq!(code, 0, "{err}");
    let s = status_when(server.http, "scans_received", rows as u64);
    assert_eq!(s["scans_received"], rows, "{s}");
    assert!(
        s["recording"]["file"]
            .as_str()
            .unwrap()
            .ends_with(".parquet"),
        "{s}"
    );
    let (code, _) = server.terminate(Duration::from_secs(2));
    assert_eq!(code, 0);
    let mut files: Vec<_> = std::fs::read_dir(&rec)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "parquet"))
        .collect();
    files.sort();
    assert!(files.len() >= 3, "{files:?}");
    // Together the files hold every scan once, in order.
    let mut seqs = Vec::new();
    for f in &files {
        let r = rotorstate_io::record::read_record(f).unwrap();
        seqs.extend(r.column("seq").unwrap().iter().map(|&s| s as u64));
    }
    assert_eq!(seqs, (0..rows as u64).collect::<Vec<_>>());
}
