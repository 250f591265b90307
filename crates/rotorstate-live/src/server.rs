//! The service: the hot path on a thread of its own (blocking UDP socket with a read timeout:
//! receive → estimate → publish → record, nothing allocated per scan) and the web side on a
//! tokio runtime; a shutdown flag set by SIGTERM/SIGINT (or the caller) stops both, closing the
//! recording (docs/live.md).

use std::net::{IpAddr, SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use thiserror::Error;
use tokio::sync::mpsc;

use crate::engine::{Engine, Outcome};
use crate::layout::MAX_DATAGRAM;
use crate::recorder::{Recorder, RecordingStatus};
use crate::stats::Stats;
use crate::web::{MonitorSample, ServiceInfo, WebSettings, WebState};

/// Receive buffer asked for the scan socket, bytes (the kernel caps it at net.core.rmem_max).
pub const INPUT_RECV_BUFFER: usize = 8 << 20;

/// Kernel send buffer of each HTTP/WebSocket connection, bytes (the backlog a stuck client
/// can hold before its frames are dropped).
pub const HTTP_SEND_BUFFER: usize = 256 * 1024;

/// A sender address filter of `--allow-from`: an address and a prefix length.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cidr {
    /// Network address.
    pub addr: IpAddr,
    /// Prefix length, bits.
    pub prefix: u8,
}

impl std::str::FromStr for Cidr {
    type Err = String;
    /// `A.B.C.D`, `A.B.C.D/N`, an IPv6 address, or one with `/N`.
    fn from_str(text: &str) -> Result<Self, String> {
        let (a, p) = text.split_once('/').unwrap_or((text, ""));
        let addr: IpAddr = a.parse().map_err(|_| {
            format!("--allow-from {text}: expected an IP address or CIDR (10.0.0.0/8)")
        })?;
        let max = if addr.is_ipv4() { 32 } else { 128 };
        let prefix = if p.is_empty() {
            max
        } else {
            p.parse::<u8>()
                .ok()
                .filter(|&n| n <= max)
                .ok_or_else(|| format!("--allow-from {text}: prefix must be 0..{max}"))?
        };
        Ok(Cidr { addr, prefix })
    }
}

impl Cidr {
    /// Whether `ip` is inside.
    pub fn contains(&self, ip: IpAddr) -> bool {
        let ip = match ip {
            IpAddr::V6(v6) => v6.to_ipv4_mapped().map_or(ip, IpAddr::V4),
            v4 => v4,
        };
        match (self.addr, ip) {
            (IpAddr::V4(n), IpAddr::V4(a)) => {
                let mask = u32::MAX
                    .checked_shl(32 - u32::from(self.prefix))
                    .unwrap_or(0);
                u32::from(n) & mask == u32::from(a) & mask
            }
            (IpAddr::V6(n), IpAddr::V6(a)) => {
                let mask = u128::MAX
                    .checked_shl(128 - u32::from(self.prefix))
                    .unwrap_or(0);
                u128::from(n) & mask == u128::from(a) & mask
            }
            _ => false,
        }
    }
}

/// Everything the service needs.
pub struct ServeSpec {
    /// The engine (the estimators designed).
    pub engine: Engine,
    /// `udp://` address to receive scans on.
    pub input: SocketAddr,
    /// HTTP address.
    pub http: SocketAddr,
    /// Control subscribers.
    pub publish: Vec<SocketAddr>,
    /// Senders allowed (empty: any).
    pub allow_from: Vec<Cidr>,
    /// Recording directory, rotation and file metadata.
    pub record: Option<(
        std::path::PathBuf,
        crate::recorder::Rotation,
        std::collections::BTreeMap<String, String>,
    )>,
    /// One monitor sample every this many scans.
    pub monitor_every: usize,
    /// Method name (status).
    pub method: String,
    /// The `/rotor/geometry` message.
    pub geometry: serde_json::Value,
    /// Web settings (token, queues, stall bound).
    pub web: WebSettings,
    /// The hot path's socket read timeout (how soon it sees the shutdown flag).
    pub read_timeout: Duration,
}

impl std::fmt::Debug for ServeSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ServeSpec")
            .field("input", &self.input)
            .field("http", &self.http)
            .field("publish", &self.publish)
            .finish()
    }
}

/// Why the service could not start or stopped with an error.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ServeError {
    /// A socket could not be bound or set up.
    #[error("{what} {addr}: {source}")]
    Socket {
        /// Which socket.
        what: &'static str,
        /// Its address.
        addr: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The recording failed to start or to close.
    #[error("recording: {0}")]
    Record(#[from] rotorstate_io::record::RecordIoError),
    /// The runtime could not start.
    #[error("async runtime: {0}")]
    Runtime(std::io::Error),
}

/// The addresses actually bound (ports 0 resolved) — what `serve` prints first.
#[derive(Debug, Clone, Copy)]
pub struct Bound {
    /// UDP input.
    pub input: SocketAddr,
    /// HTTP.
    pub http: SocketAddr,
}

/// A service started: its addresses, the counters, and the handle that stops it.
pub struct Running {
    /// Bound addresses.
    pub bound: Bound,
    /// The counters.
    pub stats: Arc<Stats>,
    shutdown: Arc<AtomicBool>,
    hot: std::thread::JoinHandle<Result<(), ServeError>>,
    runtime: tokio::runtime::Runtime,
    web_done: tokio::sync::oneshot::Receiver<()>,
}

impl std::fmt::Debug for Running {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Running")
            .field("bound", &self.bound)
            .finish()
    }
}

fn socket_error(
    what: &'static str,
    addr: impl ToString,
) -> impl FnOnce(std::io::Error) -> ServeError {
    let addr = addr.to_string();
    move |source| ServeError::Socket { what, addr, source }
}

/// Serve the router on `listener` until `shutdown` is set (then every WebSocket client is
/// disconnected and the server shuts down gracefully); the receiver fires when it is done.
fn spawn_http(
    runtime: &tokio::runtime::Runtime,
    listener: tokio::net::TcpListener,
    state: Arc<WebState>,
    shutdown: Arc<AtomicBool>,
) -> tokio::sync::oneshot::Receiver<()> {
    let (done_tx, web_done) = tokio::sync::oneshot::channel();
    let app = crate::web::router(state.clone());
    runtime.spawn(async move {
        let stop = async move {
            while !shutdown.load(Ordering::Relaxed) {
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
            // WebSocket connections outlive the HTTP server's graceful shutdown: end them.
            state.disconnect_all();
        };
        use axum::serve::ListenerExt;
        // A bounded kernel send buffer per connection, so that a stuck client's socket fills
        // (and its frames are dropped, then it is disconnected) within a bounded backlog.
        let listener = listener.tap_io(|tcp| {
            let _ = socket2::SockRef::from(&*tcp).set_send_buffer_size(HTTP_SEND_BUFFER);
            let _ = tcp.set_nodelay(true);
        });
        let _ = axum::serve(listener, app)
            .with_graceful_shutdown(stop)
            .await;
        let _ = done_tx.send(());
    });
    web_done
}

/// Start the service: bind the sockets, start the hot thread and the web side.
pub fn start(spec: ServeSpec) -> Result<Running, ServeError> {
    let stats = Arc::new(Stats::default());
    let shutdown = Arc::new(AtomicBool::new(false));
    let input = UdpSocket::bind(spec.input).map_err(socket_error("--input", spec.input))?;
    // The kernel's queue of scans waiting for the hot path: as large as the system allows
    // (net.core.rmem_max caps it), the slack for a descheduled hot thread.
    let _ = socket2::SockRef::from(&input).set_recv_buffer_size(INPUT_RECV_BUFFER);
    input
        .set_read_timeout(Some(spec.read_timeout))
        .map_err(socket_error("--input", spec.input))?;
    let input_addr = input
        .local_addr()
        .map_err(socket_error("--input", spec.input))?;
    let any: SocketAddr = if spec.publish.iter().all(|a| a.is_ipv4()) {
        "0.0.0.0:0".parse().expect("address")
    } else {
        "[::]:0".parse().expect("address")
    };
    let out = UdpSocket::bind(any).map_err(socket_error("--publish", any))?;
    let recorder = match &spec.record {
        Some((dir, rotation, meta)) => Some(Recorder::start(
            dir,
            &spec.engine,
            *rotation,
            meta.clone(),
            stats.clone(),
        )?),
        None => None,
    };
    let recording: Option<Arc<Mutex<RecordingStatus>>> = recorder.as_ref().map(Recorder::status);
    let info = ServiceInfo {
        input: format!("udp://{input_addr}"),
        method: spec.method.clone(),
        blades: spec.engine.blades(),
        modes: spec.engine.modes(),
        sensors: spec.engine.sensors(),
        subscribers: spec.publish.len(),
        geometry: spec.geometry.clone(),
    };
    let state = WebState::new(stats.clone(), info, spec.web.clone(), recording);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .map_err(ServeError::Runtime)?;
    let listener = runtime
        .block_on(tokio::net::TcpListener::bind(spec.http))
        .map_err(socket_error("--http", spec.http))?;
    let http_addr = listener
        .local_addr()
        .map_err(socket_error("--http", spec.http))?;
    let (tap_tx, tap_rx) = mpsc::channel::<MonitorSample>(1024);
    runtime.spawn(crate::web::run_monitor(state.clone(), tap_rx));
    let web_done = spawn_http(&runtime, listener, state, shutdown.clone());
    let hot = HotPath {
        engine: spec.engine,
        input,
        out,
        publish: spec.publish,
        allow_from: spec.allow_from,
        stats: stats.clone(),
        tap: tap_tx,
        monitor_every: spec.monitor_every.max(1),
        recorder,
        shutdown: shutdown.clone(),
    };
    let hot = std::thread::Builder::new()
        .name("rotorstate-hot".into())
        .spawn(move || hot.run())
        .map_err(ServeError::Runtime)?;
    Ok(Running {
        bound: Bound {
            input: input_addr,
            http: http_addr,
        },
        stats,
        shutdown,
        hot,
        runtime,
        web_done,
    })
}

impl Running {
    /// The flag that stops the service when set (e.g. from a signal handler).
    pub fn shutdown_flag(&self) -> Arc<AtomicBool> {
        self.shutdown.clone()
    }

    /// Wait until the shutdown flag is set, then stop: the hot thread closes the recording,
    /// the web side closes its connections (WebSocket clients are dropped after `grace`).
    pub fn wait(self, grace: Duration) -> Result<(), ServeError> {
        let result = self.hot.join().unwrap_or(Ok(()));
        let mut done = self.web_done;
        self.runtime.block_on(async {
            let _ = tokio::time::timeout(grace, &mut done).await;
        });
        self.runtime.shutdown_timeout(Duration::from_millis(200));
        result
    }

    /// Set the shutdown flag and [`Running::wait`].
    pub fn stop(self, grace: Duration) -> Result<(), ServeError> {
        self.shutdown.store(true, Ordering::Relaxed);
        self.wait(grace)
    }
}

/// The hot path: owns the engine, the sockets and the recorder.
struct HotPath {
    engine: Engine,
    input: UdpSocket,
    out: UdpSocket,
    publish: Vec<SocketAddr>,
    allow_from: Vec<Cidr>,
    stats: Arc<Stats>,
    tap: mpsc::Sender<MonitorSample>,
    monitor_every: usize,
    recorder: Option<Recorder>,
    shutdown: Arc<AtomicBool>,
}

impl HotPath {
    fn run(mut self) -> Result<(), ServeError> {
        let mut buf = vec![0u8; MAX_DATAGRAM + 1];
        let mut estimated: u64 = 0;
        while !self.shutdown.load(Ordering::Relaxed) {
            let (n, from) = match self.input.recv_from(&mut buf) {
                Ok(r) => r,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock
                            | std::io::ErrorKind::TimedOut
                            | std::io::ErrorKind::Interrupted
                    ) =>
                {
                    continue
                }
                // ICMP errors surfacing on the socket and the like: keep serving.
                Err(_) => continue,
            };
            let received = Instant::now();
            if !self.allow_from.is_empty() && !self.allow_from.iter().any(|c| c.contains(from.ip()))
            {
                self.stats.add(&self.stats.rejected, 1);
                continue;
            }
            if let Outcome::Estimated(_) = self.engine.process(&buf[..n], &self.stats) {
                self.publish();
                self.stats
                    .latency
                    .record(received.elapsed().as_nanos() as u64);
                self.stats.set_rotor_speed(self.engine.rotor_speed());
                if estimated % self.monitor_every as u64 == 0 {
                    self.tap_sample();
                }
                estimated += 1;
                self.record();
            }
        }
        if let Some(mut r) = self.recorder.take() {
            r.close()?;
        }
        Ok(())
    }

    fn publish(&self) {
        let bytes = self.engine.control();
        for to in &self.publish {
            match self.out.send_to(bytes, to) {
                Ok(_) => self.stats.add(&self.stats.published, 1),
                Err(_) => self.stats.add(&self.stats.publish_errors, 1),
            }
        }
    }

    /// A decimated sample to the web side; dropped (counted) when it has no room.
    fn tap_sample(&self) {
        let e = self.engine.estimates();
        let h = self.engine.header();
        let sample = MonitorSample {
            seq: h.seq,
            time: h.time,
            azimuth: h.azimuth,
            azimuth_unwrapped: self.engine.azimuth_unwrapped(),
            rotor_speed: self.engine.rotor_speed(),
            position: e.iter().flat_map(|e| e.position.iter().copied()).collect(),
            velocity: e.iter().flat_map(|e| e.velocity.iter().copied()).collect(),
            valid: e.iter().map(|e| e.valid).collect(),
        };
        if self.tap.try_send(sample).is_err() {
            self.stats.add(&self.stats.monitor_dropped, 1);
        }
    }

    /// One row to the recording; when the recorder's thread has stopped on an error, the
    /// recording stops (the error reported once).
    fn record(&mut self) {
        let Some(r) = self.recorder.as_mut() else {
            return;
        };
        if !r.write(&self.engine, &self.stats) {
            if let Err(e) = r.close() {
                eprintln!("error: recording stopped: {e}");
            }
            self.recorder = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cidr_filters() {
        let c: Cidr = "127.0.0.0/8".parse().unwrap();
        assert!(c.contains("127.1.2.3".parse().unwrap()));
        assert!(!c.contains("10.0.0.1".parse().unwrap()));
        assert!(c.contains("::ffff:127.0.0.1".parse().unwrap()));
        let one: Cidr = "192.0.2.7".parse().unwrap();
        assert!(one.contains("192.0.2.7".parse().unwrap()));
        assert!(!one.contains("192.0.2.8".parse().unwrap()));
        let all: Cidr = "0.0.0.0/0".parse().unwrap();
        assert!(all.contains("203.0.113.9".parse().unwrap()));
        assert!("1.2.3.4/33".parse::<Cidr>().is_err());
        assert!("nope".parse::<Cidr>().is_err());
    }
}
