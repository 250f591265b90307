//! `rotorstate serve` fed pulse-channel scans by `rotorstate replay --pulse`, end to end on the
//! loopback interface (ephemeral ports, every wait bounded), against the offline chain: the
//! core's `PulseTracker` over the same pulse levels gives the azimuth, the record from the
//! tracker's first locked row on with that azimuth goes through `rotorstate estimate`, and the
//! control stream must equal it bit for bit (before the lock: invalid, NaN).

mod common;

use std::io::{BufRead, BufReader};
use std::net::{SocketAddr, UdpSocket};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::rotorstate;
use rotorstate::daq::{PulseTracker, PulseTrackerSpec, TrackState};
use rotorstate::record::{Record, Series};
use rotorstate_live::layout::{decode_control, Control};
use rotorstate_live::replay::pulse_level;

struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Start `rotorstate serve ARGS`; its scan address.
fn serve(args: &[&str]) -> (Server, SocketAddr) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rotorstate"))
        .arg("serve")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start rotorstate serve");
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut first = String::new();
    out.read_line(&mut first).unwrap();
    std::thread::spawn(move || for _ in out.lines().map_while(Result::ok) {});
    let udp = first
        .split_whitespace()
        .find_map(|w| w.strip_prefix("udp="))
        .unwrap_or_else(|| panic!("udp= in {first}"))
        .parse()
        .unwrap();
    (Server(child), udp)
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

#[test]
fn pulse_scans_replayed_equal_the_core_tracker_then_rotorstate_estimate_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run.parquet");
    let (code, _, err) = rotorstate(&[
        "simulate",
        "--preset",
        "bittanti-lovera",
        "--duration",
        "5s",
        "--rate",
        "500",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let record = rotorstate_io::record::read_record(&run).unwrap();
    let rows = record.rows();
    let time = record.column("time_s").unwrap().to_vec();
    let levels: Vec<f64> = (record.column("azimuth_rad").unwrap().iter())
        .map(|&p| pulse_level(p))
        .collect();
    // Where the tracker locks does not depend on its rate (only its sample count does).
    let spec = |fs| PulseTrackerSpec::new(fs, 2.5);
    let mut t = PulseTracker::new(spec(500.0)).unwrap();
    let lock = (levels.iter().map(|&v| t.push(v)))
        .position(|s| s.state != TrackState::NotLocked)
        .expect("the tracker locks");
    // The offline record: rows lock.. with the tracker's azimuth. `rotorstate estimate` takes
    // its rate from that record's time column, so serve gets the same rate.
    let fs = 1.0 / rotorstate::record::uniform_step(&time[lock..]).unwrap();
    let mut t = PulseTracker::new(spec(fs)).unwrap();
    let psi: Vec<f64> = levels.iter().map(|&v| t.push(v).psi_rad).collect();
    assert!(psi[lock..].iter().all(|p| p.is_finite()));
    let mut series = vec![
        Series::new("time_s", time[lock..].to_vec()),
        Series::new("azimuth_rad", psi[lock..].to_vec()),
    ];
    for b in 1..=5 {
        for i in 1..=4 {
            let name = format!("b{b}_acc{i}_mps2");
            series.push(Series::new(
                &name,
                record.column(&name).unwrap()[lock..].to_vec(),
            ));
        }
    }
    let tracked = dir.path().join("tracked.parquet");
    rotorstate_io::record::write_record(&tracked, &Record::new(series).unwrap()).unwrap();
    let est = dir.path().join("est.parquet");
    let (code, _, err) = rotorstate(&[
        "estimate",
        "--preset",
        "bittanti-lovera",
        "--method",
        "inverse",
        "--modes",
        "2",
        "--input",
        tracked.to_str().unwrap(),
        "--out",
        est.to_str().unwrap(),
        "--keep",
        "none",
    ]);
    assert_eq!(code, 0, "{err}");
    let offline = rotorstate_io::record::read_record(&est).unwrap();

    let sub = UdpSocket::bind("127.0.0.1:0").unwrap();
    let _ = socket2::SockRef::from(&sub).set_recv_buffer_size(8 << 20);
    let publish = format!("udp://{}", sub.local_addr().unwrap());
    let rate = format!("{fs:?}");
    let (_server, udp) = serve(&[
        "--preset",
        "bittanti-lovera",
        "--method",
        "inverse",
        "--modes",
        "2",
        "--rate",
        &rate,
        "--pulse-threshold",
        "2.5",
        "--input",
        "udp://127.0.0.1:0",
        "--http",
        "127.0.0.1:0",
        "--publish",
        &publish,
    ]);
    let got = collect(sub, rows as u64 - 1);
    let to = format!("udp://{udp}");
    let (code, out, err) = rotorstate(&[
        "replay",
        run.to_str().unwrap(),
        "--to",
        &to,
        "--speed",
        "10",
        "--pulse",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains(&format!("sent {rows} scans")), "{out}");
    let got = got.join().unwrap();
    let seqs: Vec<u64> = got.iter().map(|c| c.seq).collect();
    assert_eq!(
        seqs,
        (0..rows as u64).collect::<Vec<_>>(),
        "every scan once"
    );
    for c in &got[..lock] {
        assert!(c.valid.iter().all(|v| !v) && c.azimuth.is_nan() && c.rotor_speed.is_nan());
        assert!(c.position.iter().flatten().all(|x| x.is_nan()));
    }
    let mut valid = 0;
    for blade in 1..=5 {
        let v = offline.column(&format!("b{blade}_valid")).unwrap();
        for mode in 1..=2 {
            let q = offline.column(&format!("b{blade}_q{mode}_est")).unwrap();
            let qd = offline.column(&format!("b{blade}_qd{mode}_est")).unwrap();
            for (i, c) in got[lock..].iter().enumerate() {
                let (b, j) = (blade - 1, mode - 1);
                assert_eq!(
                    c.position[b][j].to_bits(),
                    q[i].to_bits(),
                    "q b{blade} row {}",
                    c.seq
                );
                assert_eq!(
                    c.velocity[b][j].to_bits(),
                    qd[i].to_bits(),
                    "qd b{blade} row {}",
                    c.seq
                );
                assert_eq!(c.valid[b], v[i] > 0.5, "valid b{blade} row {}", c.seq);
                valid += usize::from(c.valid[b]);
            }
        }
    }
    assert!(valid > 1000, "{valid} valid estimates compared");
    // The preset turns at 27 rad/s: the ramp's crossing is interpolated exactly, so the
    // tracked speed is the record's to rounding (a bound of 1e-9 relative).
    for c in &got[lock..] {
        assert_eq!(c.azimuth.to_bits(), psi[c.seq as usize].to_bits());
        assert!(
            (c.rotor_speed - 27.0).abs() < 27e-9,
            "{} at {}",
            c.rotor_speed,
            c.seq
        );
    }
}
