//! The load test of issue #15: 5 blades × 4 sensors sampled at 1 kHz, sent at `--speed`× (50:
//! 50 000 scans/s) for `--seconds` of wall-clock time, into the service (in-process, the same `start` as
//! `rotorstate serve`: hot thread, web side, one control subscriber); reports scans lost
//! (sequence gaps, and datagrams the kernel dropped before the service read them), the latency
//! percentiles (datagram received → control datagram sent) and the CPU share of the hot thread
//! and of the whole process (sender included).
//!
//! ```sh
//! cargo run -p rotorstate-live --profile python-release --example load -- --seconds 60 --speed 50
//! ```
//! With `--record DIR` the service also records (the rows counted after it stops).
//! With `--find-max` it raises the speed from `--speed` by 25% steps (each run `--seconds`
//! long) until scans are lost, or lowers it until none are, and prints the largest speed with
//! none lost.

use std::net::UdpSocket;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Relaxed};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rotorstate::estimate::{AlphaSpec, ErrorMetric, EstimatorSpec, Method};
use rotorstate_io::config::{load_setup, Source};
use rotorstate_live::layout::{encode_scan, ScanHeader};
use rotorstate_live::web::WebSettings;
use rotorstate_live::{start, Engine, ServeSpec};

const FS: f64 = 1000.0;

fn arg(name: &str, default: f64) -> f64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// CPU seconds (user + system) of `/proc/self/stat` or of one task's stat file.
fn cpu_seconds(path: &str) -> f64 {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let after = text.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    // Fields 14 and 15 of stat (utime, stime), counted after the command's ')' from field 3.
    (ticks(11) + ticks(12)) / 100.0
}

fn hot_task() -> Option<String> {
    for e in std::fs::read_dir("/proc/self/task").ok()?.flatten() {
        let comm = std::fs::read_to_string(e.path().join("comm")).unwrap_or_default();
        if comm.trim() == "rotorstate-hot" {
            return Some(e.path().join("stat").display().to_string());
        }
    }
    None
}

struct Outcome {
    sent: u64,
    received: u64,
    lost: u64,
    p50: f64,
    p99: f64,
    p999: f64,
    max: f64,
    hot_cpu: f64,
    process_cpu: f64,
    seconds: f64,
    control: u64,
    recorded: u64,
    record_dropped: u64,
}

fn run(seconds: f64, speed: f64) -> Outcome {
    let setup = load_setup(Source::Preset("bittanti-lovera"), &[]).expect("preset");
    let modes = setup.blade.modes_at(setup.rotor.speed()).expect("modes");
    let spec = EstimatorSpec {
        method: Method::Inverse {
            alpha: AlphaSpec::ErrorBound {
                bound: 0.05,
                metric: ErrorMetric::Magnitude,
            },
        },
        modes: 4,
        sensors: vec![],
        harmonics: 8,
    };
    let engine = Engine::design(&spec, setup.estimation_rotor(&modes), FS).expect("design");
    let sub = UdpSocket::bind("127.0.0.1:0").unwrap();
    let _ = socket2::SockRef::from(&sub).set_recv_buffer_size(8 << 20);
    sub.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let running = start(ServeSpec {
        engine,
        input: "127.0.0.1:0".parse().unwrap(),
        http: "127.0.0.1:0".parse().unwrap(),
        publish: vec![sub.local_addr().unwrap()],
        allow_from: vec![],
        record: std::env::args()
            .skip_while(|a| a != "--record")
            .nth(1)
            .map(|dir| {
                let rotation = rotorstate_live::recorder::Rotation {
                    bytes: None,
                    age: None,
                };
                (dir.into(), rotation, Default::default())
            }),
        monitor_every: 10,
        method: "inverse".into(),
        geometry: rotorstate_live::geometry_json(&modes, 4, 5, FS, 21),
        web: WebSettings::default(),
        read_timeout: Duration::from_millis(50),
    })
    .expect("start");
    let control = Arc::new(AtomicU64::new(0));
    let done = Arc::new(AtomicBool::new(false));
    let counter = {
        let (control, done) = (control.clone(), done.clone());
        std::thread::spawn(move || {
            let mut buf = [0u8; 2048];
            while !done.load(Relaxed) {
                if sub.recv(&mut buf).is_ok() {
                    control.fetch_add(1, Relaxed);
                }
            }
        })
    };
    // The hot thread names itself when it starts: look for it for up to a second.
    let mut hot = None;
    for _ in 0..100 {
        hot = hot_task();
        if hot.is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let (hot0, proc0) = (
        hot.as_deref().map_or(0.0, cpu_seconds),
        cpu_seconds("/proc/self/stat"),
    );
    // `seconds` of wall-clock time at `speed` × the 1 kHz rate.
    let n = (seconds * FS * speed) as u64;
    let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
    tx.connect(running.bound.input).unwrap();
    let mut buf = Vec::new();
    let mut acc = vec![0.0; 20];
    let t0 = Instant::now();
    for k in 0..n {
        let t = k as f64 / FS;
        let due = t0 + Duration::from_secs_f64(t / speed);
        while Instant::now() < due {
            std::hint::spin_loop();
        }
        for (i, a) in acc.iter_mut().enumerate() {
            *a = (27.0 * t * (1 + i % 4) as f64 + i as f64).sin();
        }
        let head = ScanHeader {
            seq: k,
            time: t,
            azimuth: (27.0 * t).rem_euclid(std::f64::consts::TAU),
        };
        encode_scan(&mut buf, &head, 5, 4, &acc);
        let _ = tx.send(&buf);
    }
    let elapsed = t0.elapsed().as_secs_f64();
    std::thread::sleep(Duration::from_millis(300));
    let (hot1, proc1) = (
        hot.as_deref().map_or(0.0, cpu_seconds),
        cpu_seconds("/proc/self/stat"),
    );
    let s = running.stats.clone();
    let p = s.latency.percentiles();
    let received = s.received.load(Relaxed);
    let mut out = Outcome {
        sent: n,
        received,
        lost: n - received.min(n),
        p50: p.p50,
        p99: p.p99,
        p999: p.p999,
        max: p.max,
        hot_cpu: (hot1 - hot0) / elapsed,
        process_cpu: (proc1 - proc0) / elapsed,
        seconds: elapsed,
        control: control.load(Relaxed),
        recorded: s.recorded_rows.load(Relaxed),
        record_dropped: s.record_dropped_rows.load(Relaxed),
    };
    running.stop(Duration::from_secs(1)).expect("stop");
    // The recorder's thread has written its last blocks and closed the file.
    out.recorded = s.recorded_rows.load(Relaxed);
    done.store(true, Relaxed);
    let _ = counter.join();
    out
}

fn report(speed: f64, o: &Outcome) {
    println!(
        "speed {speed}x ({:.0} scans/s) for {:.1} s: sent {}, estimated {}, lost {}, control datagrams {}; \
         latency p50 {} µs, p99 {} µs, p99.9 {} µs, max {:.1} µs; CPU: hot thread {:.1}% of a core, \
         process {:.1}% (sender included); recorded {} rows, {} dropped",
        speed * FS, o.seconds, o.sent, o.received, o.lost, o.control, o.p50, o.p99, o.p999, o.max,
        100.0 * o.hot_cpu, 100.0 * o.process_cpu, o.recorded, o.record_dropped
    );
}

fn main() {
    let seconds = arg("--seconds", 60.0);
    let mut speed = arg("--speed", 50.0);
    let find_max = std::env::args().any(|a| a == "--find-max");
    let o = run(seconds, speed);
    report(speed, &o);
    if !find_max {
        return;
    }
    // Up by 25% steps while nothing is lost; down by 25% steps while scans are lost.
    let up = o.lost == 0;
    let mut best = up.then_some(speed);
    for _ in 0..12 {
        speed = if up { speed * 1.25 } else { speed / 1.25 };
        let o = run(seconds, speed);
        report(speed, &o);
        match (up, o.lost == 0) {
            (true, true) => best = Some(speed),
            (true, false) => break,
            (false, true) => {
                best = Some(speed);
                break;
            }
            (false, false) => {}
        }
    }
    match best {
        Some(b) => println!(
            "largest speed with nothing lost: {b}x ({:.0} scans/s)",
            b * FS
        ),
        None => println!("scans were lost at every speed tried"),
    }
}
