//! The monitor page in a real headless Chromium, end to end on the loopback interface
//! (docs/live-page.md): `rotorstate serve` on ephemeral ports, a simulated record replayed at 20×
//! into it, the page at `/` read back through the DevTools protocol while the replay runs. It
//! must connect, its `scans-received` counter must rise while the scans arrive and end equal to
//! the server's own count (`/api/status`, read independently over HTTP), and every plot (`flap-b`
//! for each blade, `disk`, `harmonics`) must draw data (`data-points` > 0). Every wait is bounded.
//!
//! The binary is not this package's, so Cargo gives no `CARGO_BIN_EXE_rotorstate` here: the test
//! runs `$ROTORSTATE_BIN`, or else `rotorstate` in the target directory this test runs from
//! (`cargo test --workspace` builds it; alone: `cargo build -p rotorstate-cli` first).
//! ROTORSTATE_SKIP_BROWSER=1 skips it on purpose, as the CLI's report test does; a missing
//! Chromium fails it.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde_json::Value;

/// The `rotorstate` binary: `$ROTORSTATE_BIN`, or the one beside this test's target directory.
fn rotorstate_bin() -> PathBuf {
    if let Some(p) = std::env::var_os("ROTORSTATE_BIN") {
        return PathBuf::from(p);
    }
    // target/<profile>/deps/monitor_page-<hash> -> target/<profile>/rotorstate
    let exe = std::env::current_exe().expect("the test's own path");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>");
    let bin = dir.join(format!("rotorstate{}", std::env::consts::EXE_SUFFIX));
    assert!(
        bin.exists(),
        "{} is missing: build it first (cargo build -p rotorstate-cli), or set ROTORSTATE_BIN",
        bin.display()
    );
    bin
}

/// A child process killed when dropped (the test never leaves one behind, even on a panic).
struct Guard(Child);

impl Drop for Guard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `rotorstate serve` on ephemeral ports: the process and its UDP and HTTP addresses, read from
/// the first line it prints (`listening udp=ADDR http=ADDR`).
fn start_serve(bin: &Path) -> (Guard, SocketAddr, SocketAddr) {
    let mut child = Command::new(bin)
        .args([
            "serve",
            "--preset",
            "bittanti-lovera",
            "--modes",
            "4",
            "--input",
            "udp://127.0.0.1:0",
            "--http",
            "127.0.0.1:0",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start rotorstate serve");
    let out = BufReader::new(child.stdout.take().unwrap());
    let guard = Guard(child);
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in out.lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let first = rx
        .recv_timeout(Duration::from_secs(30))
        .expect("serve prints `listening udp=.. http=..` within 30 s");
    let field = |k: &str| -> SocketAddr {
        first
            .split_whitespace()
            .find_map(|w| w.strip_prefix(k))
            .unwrap_or_else(|| panic!("no {k} in {first:?}"))
            .parse()
            .unwrap_or_else(|e| panic!("{k} in {first:?}: {e}"))
    };
    (guard, field("udp="), field("http="))
}

/// One HTTP/1.1 GET on the loopback interface: the body of a 200 answer, or None (a refused or
/// closed connection, another status). The body is read to its Content-Length (Chromium's
/// DevTools keeps the connection open whatever the request says), else to the end. Bounded by
/// 5 s timeouts.
fn try_http_get(addr: SocketAddr, path: &str) -> Option<String> {
    let mut s = TcpStream::connect_timeout(&addr, Duration::from_secs(5)).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(5))).ok()?;
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .ok()?;
    let mut bytes = Vec::new();
    let mut chunk = [0u8; 8192];
    let body_start = loop {
        let n = s.read(&mut chunk).ok()?;
        if n == 0 {
            return None;
        }
        bytes.extend_from_slice(&chunk[..n]);
        if let Some(i) = bytes.windows(4).position(|w| w == b"\r\n\r\n") {
            break i + 4;
        }
        if bytes.len() > 65536 {
            return None;
        }
    };
    let head = String::from_utf8_lossy(&bytes[..body_start]).to_ascii_lowercase();
    let status = head.lines().next()?;
    if !(status.starts_with("http/1.") && status.contains(" 200")) {
        return None;
    }
    let length = head
        .lines()
        .find_map(|l| l.strip_prefix("content-length:"))
        .and_then(|v| v.trim().parse::<usize>().ok());
    match length {
        Some(len) => {
            while bytes.len() < body_start + len {
                let n = s.read(&mut chunk).ok()?;
                if n == 0 {
                    return None;
                }
                bytes.extend_from_slice(&chunk[..n]);
            }
            bytes.truncate(body_start + len);
        }
        None => {
            s.read_to_end(&mut bytes).ok()?;
        }
    }
    Some(String::from_utf8_lossy(&bytes[body_start..]).into_owned())
}

/// The same, failing the test when there is no 200 answer.
fn http_get(addr: SocketAddr, path: &str) -> String {
    try_http_get(addr, path).unwrap_or_else(|| panic!("GET http://{addr}{path}: no 200 answer"))
}

/// A minimal DevTools-protocol client: one WebSocket (RFC 6455) to a page target.
struct Cdp {
    stream: TcpStream,
    next_id: u64,
}

impl Cdp {
    fn connect(ws_url: &str) -> Cdp {
        let rest = ws_url.strip_prefix("ws://").expect("a ws:// DevTools URL");
        let (host, path) = rest.split_once('/').expect("ws://HOST:PORT/PATH");
        let addr: SocketAddr = host.parse().expect("DevTools on an IP address");
        let mut stream = TcpStream::connect_timeout(&addr, Duration::from_secs(5)).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(20)))
            .unwrap();
        write!(
            stream,
            "GET /{path} HTTP/1.1\r\nHost: {host}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
             Sec-WebSocket-Key: cm90b3JzdGF0ZS1wYWdlIQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
        )
        .unwrap();
        let mut head = Vec::new();
        let mut byte = [0u8; 1];
        while !head.ends_with(b"\r\n\r\n") {
            stream
                .read_exact(&mut byte)
                .expect("the DevTools handshake");
            head.push(byte[0]);
            assert!(head.len() < 8192, "DevTools handshake too long");
        }
        let head = String::from_utf8_lossy(&head);
        assert!(
            head.contains(" 101 "),
            "DevTools refused the WebSocket: {head}"
        );
        Cdp { stream, next_id: 1 }
    }

    fn send(&mut self, text: &str) {
        let payload = text.as_bytes();
        let mut frame = vec![0x81u8];
        match payload.len() {
            n if n < 126 => frame.push(0x80 | n as u8),
            n if n < 65536 => {
                frame.push(0x80 | 126);
                frame.extend_from_slice(&(n as u16).to_be_bytes());
            }
            n => {
                frame.push(0x80 | 127);
                frame.extend_from_slice(&(n as u64).to_be_bytes());
            }
        }
        let mask = [0x5a, 0x17, 0xc3, 0x09];
        frame.extend_from_slice(&mask);
        frame.extend(payload.iter().enumerate().map(|(i, b)| b ^ mask[i % 4]));
        self.stream.write_all(&frame).unwrap();
    }

    fn read_message(&mut self) -> Vec<u8> {
        let mut data = Vec::new();
        loop {
            let mut h = [0u8; 2];
            self.stream.read_exact(&mut h).expect("a DevTools frame");
            let n = match h[1] & 0x7f {
                126 => {
                    let mut l = [0u8; 2];
                    self.stream.read_exact(&mut l).unwrap();
                    u16::from_be_bytes(l) as usize
                }
                127 => {
                    let mut l = [0u8; 8];
                    self.stream.read_exact(&mut l).unwrap();
                    u64::from_be_bytes(l) as usize
                }
                n => n as usize,
            };
            let start = data.len();
            data.resize(start + n, 0);
            self.stream.read_exact(&mut data[start..]).unwrap();
            if h[0] & 0x80 != 0 {
                return data;
            }
        }
    }

    /// Call `method` and return its result, skipping the events in between (bounded).
    fn call(&mut self, method: &str, params: Value) -> Value {
        let id = self.next_id;
        self.next_id += 1;
        self.send(&serde_json::json!({"id": id, "method": method, "params": params}).to_string());
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(20) {
            let msg: Value = serde_json::from_slice(&self.read_message()).unwrap();
            if msg["id"] == id {
                assert!(msg.get("error").is_none(), "{method}: {msg}");
                return msg["result"].clone();
            }
        }
        panic!("{method}: no answer within 20 s");
    }

    /// Evaluate `expr` (a string-valued JavaScript expression) in the page.
    fn eval(&mut self, expr: &str) -> String {
        let r = self.call(
            "Runtime.evaluate",
            serde_json::json!({"expression": expr, "returnByValue": true}),
        );
        r["result"]["value"]
            .as_str()
            .unwrap_or_default()
            .to_string()
    }
}

/// What the test reads back from the page's DOM (the contract's ids and attributes).
const READBACK: &str = "JSON.stringify({\
  connection: (document.getElementById('connection')||{}).textContent,\
  received: (document.getElementById('scans-received')||{}).textContent,\
  lost: (document.getElementById('scans-lost')||{}).textContent,\
  malformed: (document.getElementById('scans-malformed')||{}).textContent,\
  p99: (document.getElementById('latency-p99')||{}).textContent,\
  speed: (document.getElementById('rotor-speed')||{}).textContent,\
  fps: document.body && document.body.getAttribute('data-fps'),\
  plots: [...document.querySelectorAll('.plot')].map(e => [e.getAttribute('data-kind'), Number(e.getAttribute('data-points'))])\
})";

#[derive(Debug)]
struct Reading {
    connection: String,
    received: Option<u64>,
    plots: Vec<(String, u64)>,
    raw: Value,
}

fn read_page(cdp: &mut Cdp) -> Reading {
    // Before the page has loaded the expression throws: an empty reading then.
    let raw: Value = serde_json::from_str(&cdp.eval(READBACK)).unwrap_or(Value::Null);
    let plots = raw["plots"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|p| {
                    let kind = p[0].as_str().unwrap_or("?").to_string();
                    (kind, p[1].as_f64().unwrap_or(0.0) as u64)
                })
                .collect()
        })
        .unwrap_or_default();
    Reading {
        connection: raw["connection"].as_str().unwrap_or("").to_string(),
        received: raw["received"].as_str().and_then(|s| s.trim().parse().ok()),
        plots,
        raw,
    }
}

/// Poll `f` every 200 ms until it returns Some, for at most `bound`.
fn poll<T>(bound: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let t0 = Instant::now();
    loop {
        if let Some(v) = f() {
            return Some(v);
        }
        if t0.elapsed() > bound {
            return None;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// Chromium with the DevTools protocol on an ephemeral port, opened on `url`: the process and
/// the WebSocket URL of its page target.
fn start_chromium(chromium: &Path, profile: &Path, url: &str) -> (Guard, String) {
    let child = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--hide-scrollbars",
            "--window-size=1400,1000",
            "--remote-debugging-address=127.0.0.1",
            "--remote-debugging-port=0",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(url)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start chromium");
    let guard = Guard(child);
    // Chromium writes the port it chose to <profile>/DevToolsActivePort.
    let port_file = profile.join("DevToolsActivePort");
    let port: u16 = poll(Duration::from_secs(30), || {
        let text = std::fs::read_to_string(&port_file).ok()?;
        text.lines().next()?.trim().parse().ok()
    })
    .expect("chromium writes DevToolsActivePort within 30 s");
    let devtools = SocketAddr::from(([127, 0, 0, 1], port));
    let ws = poll(Duration::from_secs(20), || {
        let list: Value = serde_json::from_str(&try_http_get(devtools, "/json/list")?).ok()?;
        list.as_array()?
            .iter()
            .find(|t| t["type"] == "page" && t["url"].as_str().is_some_and(|u| u.starts_with(url)))
            .and_then(|t| t["webSocketDebuggerUrl"].as_str().map(str::to_string))
    })
    .expect("chromium lists the page within 20 s");
    (guard, ws)
}

#[test]
fn monitor_page_connects_counts_and_draws_every_plot_in_headless_chromium() {
    if std::env::var("ROTORSTATE_SKIP_BROWSER").as_deref() == Ok("1") {
        let line = "SKIPPED: monitor_page_connects_counts_and_draws_every_plot_in_headless_chromium (ROTORSTATE_SKIP_BROWSER=1): the page was NOT opened";
        println!("{line}");
        eprintln!("{line}");
        return;
    }
    let chromium = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .into_iter()
        .map(Path::new)
        .find(|p| p.exists())
        .expect("chromium is missing (/usr/bin/chromium): install it (apt-get install -y chromium), or set ROTORSTATE_SKIP_BROWSER=1 to skip this test on purpose");
    let bin = rotorstate_bin();
    let tmp = tempfile::Builder::new()
        .prefix("rotorstate-monitor-")
        .tempdir()
        .unwrap();

    // A simulated record: 10 s of the 5-bladed bittanti-lovera rotor, its 4 sensors per blade.
    let record = tmp.path().join("run.parquet");
    let sim = Command::new(&bin)
        .args([
            "simulate",
            "--preset",
            "bittanti-lovera",
            "--duration",
            "10s",
            "--out",
        ])
        .arg(&record)
        .output()
        .expect("run rotorstate simulate");
    assert!(
        sim.status.success(),
        "simulate failed: {}",
        String::from_utf8_lossy(&sim.stderr)
    );

    let (mut serve, udp, http) = start_serve(&bin);
    let url = format!("http://{http}/");
    let (mut browser, ws) = start_chromium(chromium, &tmp.path().join("profile"), &url);
    let mut cdp = Cdp::connect(&ws);
    cdp.call("Runtime.enable", serde_json::json!({}));

    // The page connects before any scan arrives.
    let connected = poll(Duration::from_secs(20), || {
        let r = read_page(&mut cdp);
        (r.connection == "connected").then_some(r)
    });
    assert!(
        connected.is_some(),
        "the page did not connect within 20 s: {:?}",
        read_page(&mut cdp).raw
    );

    // Replay at 20x: the record 8 times in a row (80 s of scans, ~4 s on the wire), so the
    // counters can be seen rising while the scans arrive.
    let replay = Command::new(&bin)
        .args(["replay"])
        .arg(&record)
        .args([
            "--to",
            &format!("udp://{udp}"),
            "--speed",
            "20",
            "--repeat",
            "8",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start rotorstate replay");
    let mut replay = Guard(replay);

    // While it runs: scans-received rises (three readings, each larger than the one before) and
    // every plot comes to draw data.
    let mut seen: Vec<u64> = Vec::new();
    let mut last = None;
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(40) {
        let r = read_page(&mut cdp);
        if let Some(n) = r.received.filter(|&n| n > 0) {
            if seen.last().is_none_or(|&m| n > m) {
                seen.push(n);
            }
        }
        let drawn = r.plots.len() >= 7 && r.plots.iter().all(|(_, n)| *n > 0);
        last = Some(r);
        if seen.len() >= 3 && drawn {
            break;
        }
        std::thread::sleep(Duration::from_millis(250));
    }
    let last = last.expect("at least one reading");
    println!("page while replaying: {}", last.raw);
    assert_eq!(last.connection, "connected", "{}", last.raw);
    assert!(
        seen.len() >= 3,
        "scans-received did not rise while the replay ran (values seen: {seen:?}): {}",
        last.raw
    );
    let kinds: Vec<&str> = last.plots.iter().map(|(k, _)| k.as_str()).collect();
    for want in [
        "disk",
        "harmonics",
        "flap-1",
        "flap-2",
        "flap-3",
        "flap-4",
        "flap-5",
    ] {
        assert!(
            kinds.contains(&want),
            "no plot {want} in {kinds:?}: {}",
            last.raw
        );
    }
    for (kind, n) in &last.plots {
        assert!(*n > 0, "plot {kind} draws no data: {}", last.raw);
    }

    // When the replay is over, the page's count ends equal to the server's own.
    let done = poll(Duration::from_secs(30), || {
        replay.0.try_wait().ok().flatten()
    });
    assert!(
        done.is_some_and(|s| s.success()),
        "replay did not finish within 30 s"
    );
    let mut report = String::new();
    replay
        .0
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut report)
        .unwrap();
    println!("replay: {}", report.trim());
    let agreed = poll(Duration::from_secs(10), || {
        let status: Value = serde_json::from_str(&try_http_get(http, "/api/status")?).ok()?;
        let server = status["scans_received"].as_u64()?;
        let page = read_page(&mut cdp).received?;
        (page == server && server > 0).then_some((page, server))
    });
    assert!(
        agreed.is_some(),
        "the page's scans-received never equalled /api/status's scans_received within 10 s: page {:?}, server {}",
        read_page(&mut cdp).raw,
        http_get(http, "/api/status")
    );

    // A screenshot to look at (not asserted on: the DOM readings above are the check).
    let shot = cdp.call(
        "Page.captureScreenshot",
        serde_json::json!({"format": "png", "captureBeyondViewport": true}),
    );
    if let Some(png) = shot["data"].as_str().and_then(decode_base64) {
        let keep = std::env::temp_dir().join("rotorstate-monitor-screenshot.png");
        std::fs::write(&keep, png).unwrap();
        println!("screenshot: {}", keep.display());
    }
    drop(cdp);
    let _ = browser.0.kill();
    let _ = serve.0.kill();
}

/// Standard base64 (the DevTools screenshot), or None on a bad character.
fn decode_base64(s: &str) -> Option<Vec<u8>> {
    let val = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let bytes: Vec<u8> = s
        .bytes()
        .filter(|&c| c != b'=' && !c.is_ascii_whitespace())
        .collect();
    let mut out = Vec::with_capacity(bytes.len() * 3 / 4);
    for chunk in bytes.chunks(4) {
        let mut acc = 0u32;
        for (i, &c) in chunk.iter().enumerate() {
            acc |= val(c)? << (18 - 6 * i);
        }
        let n = chunk.len() * 6 / 8;
        out.extend_from_slice(&acc.to_be_bytes()[1..1 + n]);
    }
    Some(out)
}
