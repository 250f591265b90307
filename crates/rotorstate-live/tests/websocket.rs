//! The Foxglove WebSocket of the service, spoken by a hand-written RFC 6455 client (so the test
//! checks the wire, not a library's view of it): server info, advertised channels, the geometry
//! on subscribing, `/blade/*/modes` batches whose values are the control datagrams' estimates;
//! ten clients with one stalled: the stalled one is dropped and disconnected, the others keep
//! receiving and estimation loses nothing. Loopback only, every wait bounded.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::sync::atomic::Ordering::Relaxed;
use std::time::{Duration, Instant};

use rotorstate::estimate::{EstimatorSpec, Method, ObserverGains};
use rotorstate_io::config::{load_setup, Source};
use rotorstate_live::layout::{decode_control, encode_scan, ScanHeader};
use rotorstate_live::web::WebSettings;
use rotorstate_live::{start, Engine, Running, ServeSpec};
use serde_json::Value;

fn service(web: WebSettings, monitor_every: usize, publish: Vec<SocketAddr>) -> Running {
    let setup = load_setup(Source::Preset("bittanti-lovera"), &[]).unwrap();
    let modes = setup.blade.modes_at(setup.rotor.speed()).unwrap();
    let spec = EstimatorSpec {
        method: Method::Kinematic {
            gains: ObserverGains::thesis(),
        },
        modes: 2,
        sensors: vec![],
        harmonics: 8,
    };
    let rotor = setup.estimation_rotor(&modes);
    let engine = Engine::design(&spec, rotor, 2000.0).unwrap();
    start(ServeSpec {
        engine,
        input: "127.0.0.1:0".parse().unwrap(),
        http: "127.0.0.1:0".parse().unwrap(),
        publish,
        allow_from: vec![],
        record: None,
        monitor_every,
        method: "kinematic".into(),
        geometry: rotorstate_live::geometry_json(&modes, 2, 5, 2000.0, 11),
        web,
        read_timeout: Duration::from_millis(20),
    })
    .unwrap()
}

/// Send scans `seqs` (5 blades × 4 sensors of smooth accelerations at 2 kHz, 27 rad/s).
fn send_scans(to: SocketAddr, seqs: std::ops::Range<u64>, pace: Duration) {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut buf = Vec::new();
    for k in seqs {
        let t = k as f64 / 2000.0;
        let acc: Vec<f64> = (0..20).map(|i| (t * 27.0 + i as f64).sin()).collect();
        let head = ScanHeader {
            seq: k,
            time: t,
            azimuth: (27.0 * t).rem_euclid(std::f64::consts::TAU),
        };
        encode_scan(&mut buf, &head, 5, 4, &acc);
        s.send_to(&buf, to).unwrap();
        std::thread::sleep(pace);
    }
}

/// A minimal WebSocket client (text out masked, frames in unmasked).
struct Ws {
    s: TcpStream,
}

impl Ws {
    fn connect(addr: SocketAddr, query: &str, rcvbuf: Option<usize>) -> Ws {
        let sock =
            socket2::Socket::new(socket2::Domain::IPV4, socket2::Type::STREAM, None).unwrap();
        if let Some(n) = rcvbuf {
            sock.set_recv_buffer_size(n).unwrap();
        }
        sock.connect_timeout(&addr.into(), Duration::from_secs(5))
            .unwrap();
        let mut s: TcpStream = sock.into();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        write!(
            s,
            "GET /ws{query} HTTP/1.1\r\nHost: {addr}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
             Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\
             Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n"
        )
        .unwrap();
        let mut head = Vec::new();
        let mut b = [0u8; 1];
        while !head.ends_with(b"\r\n\r\n") {
            s.read_exact(&mut b).unwrap();
            head.push(b[0]);
        }
        let head = String::from_utf8(head).unwrap();
        assert!(head.starts_with("HTTP/1.1 101"), "{head}");
        assert!(
            head.to_lowercase()
                .contains("sec-websocket-protocol: foxglove.websocket.v1"),
            "{head}"
        );
        // The accept key of RFC 6455's example key.
        assert!(head.contains("s3pPLMBiTxaQ9kYGzzhZRbK+xOo="), "{head}");
        Ws { s }
    }

    fn send_text(&mut self, text: &str) {
        let p = text.as_bytes();
        let mut f = vec![0x81u8];
        if p.len() < 126 {
            f.push(0x80 | p.len() as u8);
        } else {
            f.push(0x80 | 126);
            f.extend_from_slice(&(p.len() as u16).to_be_bytes());
        }
        let mask = [7u8, 1, 2, 9];
        f.extend_from_slice(&mask);
        f.extend(p.iter().enumerate().map(|(i, b)| b ^ mask[i % 4]));
        self.s.write_all(&f).unwrap();
    }

    /// One frame: opcode and payload.
    fn read(&mut self) -> (u8, Vec<u8>) {
        let mut h = [0u8; 2];
        self.s.read_exact(&mut h).unwrap();
        let len = match h[1] & 0x7f {
            126 => {
                let mut l = [0u8; 2];
                self.s.read_exact(&mut l).unwrap();
                u16::from_be_bytes(l) as usize
            }
            127 => {
                let mut l = [0u8; 8];
                self.s.read_exact(&mut l).unwrap();
                u64::from_be_bytes(l) as usize
            }
            n => n as usize,
        };
        let mut p = vec![0u8; len];
        self.s.read_exact(&mut p).unwrap();
        (h[0] & 0x0f, p)
    }

    fn json(&mut self) -> Value {
        let (op, p) = self.read();
        assert_eq!(op, 1, "a text frame");
        serde_json::from_slice(&p).unwrap()
    }

    /// The next messageData frame: subscription id and JSON payload.
    fn message(&mut self) -> (u32, Value) {
        loop {
            let (op, p) = self.read();
            if op == 2 {
                assert_eq!(p[0], 1, "messageData opcode");
                let sub = u32::from_le_bytes(p[1..5].try_into().unwrap());
                let ns = u64::from_le_bytes(p[5..13].try_into().unwrap());
                assert!(
                    ns > 1_600_000_000_000_000_000,
                    "log time in ns since the epoch: {ns}"
                );
                return (sub, serde_json::from_slice(&p[13..]).unwrap());
            }
        }
    }
}

/// Connect, read serverInfo and advertise, subscribe to every channel (subscription id =
/// channel id + 100); returns the channels by topic.
fn subscribed(addr: SocketAddr, rcvbuf: Option<usize>) -> (Ws, Vec<(String, u64)>) {
    let mut ws = Ws::connect(addr, "", rcvbuf);
    let info = ws.json();
    assert_eq!(info["op"], "serverInfo");
    assert_eq!(info["name"], "rotorstate");
    let adv = ws.json();
    assert_eq!(adv["op"], "advertise");
    let channels: Vec<(String, u64)> = adv["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            assert_eq!(c["encoding"], "json");
            assert_eq!(c["schemaEncoding"], "jsonschema");
            let schema: Value = serde_json::from_str(c["schema"].as_str().unwrap()).unwrap();
            assert_eq!(schema["type"], "object");
            (
                c["topic"].as_str().unwrap().to_string(),
                c["id"].as_u64().unwrap(),
            )
        })
        .collect();
    let subs: Vec<Value> = channels
        .iter()
        .map(|(_, id)| serde_json::json!({"id": id + 100, "channelId": id}))
        .collect();
    ws.send_text(&serde_json::json!({"op": "subscribe", "subscriptions": subs}).to_string());
    (ws, channels)
}

#[test]
fn foxglove_clients_get_geometry_and_the_estimates_of_the_control_stream() {
    let sub = UdpSocket::bind("127.0.0.1:0").unwrap();
    sub.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let run = service(WebSettings::default(), 1, vec![sub.local_addr().unwrap()]);
    let (mut ws, channels) = subscribed(run.bound.http, None);
    let topics: Vec<&str> = channels.iter().map(|(t, _)| t.as_str()).collect();
    for t in [
        "/rotor/geometry",
        "/rotor/state",
        "/status",
        "/blade/1/modes",
        "/blade/5/modes",
    ] {
        assert!(topics.contains(&t), "{t} in {topics:?}");
    }
    let id = |topic: &str| channels.iter().find(|(t, _)| t == topic).unwrap().1 as u32 + 100;
    let (s, geometry) = ws.message();
    assert_eq!(
        s,
        id("/rotor/geometry"),
        "the geometry comes first, on subscribing"
    );
    assert_eq!(geometry["blades"], 5);
    assert_eq!(geometry["shapes"].as_array().unwrap().len(), 2);
    assert_eq!(geometry["span_m"].as_array().unwrap().len(), 11);
    // The shapes are R·η, m per unit q: the rigid flap's deflection is (r − e)·β, 0 at the
    // hinge e = 0.3 m and 7.7 m per rad at the tip R = 8 m.
    let tip = geometry["shapes"][0][10].as_f64().unwrap();
    assert!((tip - 7.7).abs() < 1e-9, "{tip}");

    let sender = {
        let to = run.bound.input;
        std::thread::spawn(move || send_scans(to, 0..300, Duration::from_micros(500)))
    };
    let mut control = std::collections::HashMap::new();
    let mut buf = [0u8; 2048];
    while control.len() < 300 {
        let n = sub.recv(&mut buf).expect("control datagrams");
        let c = decode_control(&buf[..n]).unwrap();
        control.insert(c.seq, c);
    }
    sender.join().unwrap();
    // Every batch of blade 3 carries the estimates the control stream carried for its seqs.
    let t0 = Instant::now();
    let mut checked = 0;
    while checked < 300 && t0.elapsed() < Duration::from_secs(5) {
        let (s, m) = ws.message();
        if s != id("/blade/3/modes") {
            continue;
        }
        for (i, seq) in m["seq"].as_array().unwrap().iter().enumerate() {
            let c = &control[&seq.as_u64().unwrap()];
            // The server writes the shortest round-trip decimal (ryu) and serde_json reads it
            // back exactly (the workspace enables its `float_roundtrip` parser): bit for bit.
            for j in 0..2 {
                let q = m["position"][j][i].as_f64().unwrap();
                assert_eq!(
                    q.to_bits(),
                    c.position[2][j].to_bits(),
                    "{q} {}",
                    c.position[2][j]
                );
                let qd = m["velocity"][j][i].as_f64().unwrap();
                assert_eq!(
                    qd.to_bits(),
                    c.velocity[2][j].to_bits(),
                    "{qd} {}",
                    c.velocity[2][j]
                );
            }
            assert_eq!(m["valid"][i].as_bool().unwrap(), c.valid[2]);
            checked += 1;
        }
    }
    assert_eq!(checked, 300, "every decimated sample once");
    assert_eq!(run.stats.ws_clients.load(Relaxed), 1);
    // Stopping ends the WebSocket too: promptly, with a close frame.
    let t0 = Instant::now();
    run.stop(Duration::from_secs(2)).unwrap();
    assert!(
        t0.elapsed() < Duration::from_millis(1500),
        "{:?}",
        t0.elapsed()
    );
    let closed = (0..10_000).any(|_| ws.read().0 == 8);
    assert!(closed, "a close frame");
}

#[test]
fn a_stalled_client_is_dropped_and_never_slows_estimation() {
    let web = WebSettings {
        client_queue: 8,
        stall: Duration::from_millis(300),
        batch_every: Duration::from_millis(5),
        ..WebSettings::default()
    };
    let run = service(web, 1, vec![]);
    let addr = run.bound.http;
    // Nine clients that read, one that never reads (a small receive buffer so that its socket
    // fills quickly).
    let (stalled, _) = subscribed(addr, Some(4096));
    let readers: Vec<_> = (0..9)
        .map(|_| {
            let (mut ws, _) = subscribed(addr, None);
            std::thread::spawn(move || {
                let t0 = Instant::now();
                let mut n = 0;
                while t0.elapsed() < Duration::from_secs(4) {
                    ws.message();
                    n += 1;
                }
                n
            })
        })
        .collect();
    let to = run.bound.input;
    let stats = run.stats.clone();
    let t0 = Instant::now();
    let mut sent = 0;
    // Scans until the stalled client is disconnected (bounded: 20 000 scans, 15 s).
    while sent < 20_000 && t0.elapsed() < Duration::from_secs(15) {
        send_scans(to, sent..sent + 500, Duration::from_micros(200));
        sent += 500;
        if stats.ws_disconnected_slow.load(Relaxed) >= 1 && t0.elapsed() > Duration::from_secs(3) {
            break;
        }
    }
    let counts: Vec<usize> = readers.into_iter().map(|r| r.join().unwrap()).collect();
    eprintln!("{} scans in {:?}", sent, t0.elapsed());
    assert!(
        counts.iter().all(|&n| n > 100),
        "every reading client kept receiving: {counts:?}"
    );
    assert!(
        stats.ws_frames_dropped.load(Relaxed) > 0,
        "the stalled client's frames are dropped"
    );
    assert!(
        stats.ws_disconnected_slow.load(Relaxed) >= 1,
        "and it is disconnected"
    );
    assert_eq!(stats.lost.load(Relaxed), 0);
    assert_eq!(
        stats.received.load(Relaxed),
        sent,
        "estimation lost nothing"
    );
    drop(stalled);
    run.stop(Duration::from_secs(2)).unwrap();
}
