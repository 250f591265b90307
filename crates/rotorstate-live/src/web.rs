//! The web side (tokio + axum): `/metrics`, `/api/status`, the embedded monitor page and `/ws`,
//! the Foxglove WebSocket protocol v1 in its JSON encoding (docs/live.md, "Endpoints").
//! The hot path hands it decimated [`MonitorSample`]s through a
//! bounded channel it never waits on; each WebSocket client has its own bounded queue whose
//! overflow is dropped and counted, and a client stuck longer than the stall bound is
//! disconnected.

use std::collections::HashMap;
use std::sync::atomic::Ordering::Relaxed;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Request, State};
use axum::http::{header, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use serde_json::{json, Value};
use tokio::sync::mpsc;

use rotorstate::spectral::RevolutionHarmonics;

use crate::recorder::RecordingStatus;
use crate::stats::Stats;

/// One decimated sample of every blade, for the monitor.
#[derive(Debug, Clone)]
pub struct MonitorSample {
    /// Sequence number.
    pub seq: u64,
    /// Time, s.
    pub time: f64,
    /// Azimuth of blade 1, rad.
    pub azimuth: f64,
    /// Azimuth of blade 1 unwrapped since the estimators' last reset, rad.
    pub azimuth_unwrapped: f64,
    /// Rotor speed, rad/s.
    pub rotor_speed: f64,
    /// `position[b * K + j]`.
    pub position: Vec<f64>,
    /// `velocity[b * K + j]`, 1/s.
    pub velocity: Vec<f64>,
    /// Validity per blade.
    pub valid: Vec<bool>,
}

/// Harmonics `0..=HARMONICS_PER_REV` per rev of each blade's modal positions, fitted at every
/// completed revolution from the monitor's decimated samples (docs/model.md §7.2.2), off the
/// hot path.
pub const HARMONICS_PER_REV: usize = 8;

/// What the web side knows of the service that does not change while it runs.
#[derive(Debug, Clone)]
pub struct ServiceInfo {
    /// `udp://ADDR` of the input.
    pub input: String,
    /// Estimator method name.
    pub method: String,
    /// Blades B.
    pub blades: usize,
    /// Modes K.
    pub modes: usize,
    /// Sensors per blade in a scan.
    pub sensors: usize,
    /// Control subscribers.
    pub subscribers: usize,
    /// The `/rotor/geometry` message.
    pub geometry: Value,
}

/// Web-side settings.
#[derive(Debug, Clone)]
pub struct WebSettings {
    /// Token every HTTP and WebSocket request must carry (`?token=` or `Authorization:
    /// Bearer`); `None`: no check (loopback).
    pub token: Option<String>,
    /// Frames queued per WebSocket client before they are dropped.
    pub client_queue: usize,
    /// A client whose queue stays full (or whose socket does not take a frame) this long is
    /// disconnected.
    pub stall: Duration,
    /// Interval of the `/blade/*/modes` batches.
    pub batch_every: Duration,
}

impl Default for WebSettings {
    fn default() -> Self {
        WebSettings {
            token: None,
            client_queue: 256,
            stall: Duration::from_secs(2),
            batch_every: Duration::from_millis(33),
        }
    }
}

/// A message on a channel, ready to frame for each subscriber.
#[derive(Debug)]
struct Frame {
    channel: u32,
    log_ns: u64,
    payload: Arc<str>,
}

struct Client {
    id: u64,
    tx: mpsc::Sender<Arc<Frame>>,
    full_since: Option<Instant>,
}

/// The state shared by the handlers.
pub struct WebState {
    stats: Arc<Stats>,
    info: ServiceInfo,
    settings: WebSettings,
    started: Instant,
    clients: Mutex<Vec<Client>>,
    next_client: std::sync::atomic::AtomicU64,
    recording: Option<Arc<Mutex<RecordingStatus>>>,
}

impl std::fmt::Debug for WebState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WebState")
            .field("info", &self.info)
            .finish()
    }
}

const GEOMETRY: u32 = 1;
const ROTOR_STATE: u32 = 2;
const STATUS: u32 = 3;
const BLADE_MODES: u32 = 10;
/// `/blade/<b>/harmonics` is channel `BLADE_HARMONICS + b − 1` (room for 1000 blades before).
const BLADE_HARMONICS: u32 = 1010;

impl WebState {
    /// The shared state.
    pub fn new(
        stats: Arc<Stats>,
        info: ServiceInfo,
        settings: WebSettings,
        recording: Option<Arc<Mutex<RecordingStatus>>>,
    ) -> Arc<Self> {
        Arc::new(WebState {
            stats,
            info,
            settings,
            started: Instant::now(),
            clients: Mutex::new(Vec::new()),
            next_client: 0.into(),
            recording,
        })
    }

    /// The `/api/status` document.
    pub fn status(&self) -> Value {
        let s = &self.stats;
        let g = Stats::get;
        let recording = self.recording.as_ref().and_then(|r| {
            r.lock().ok().map(|r| {
                json!({"dir": r.dir, "file": r.file,
                "rows": r.rows, "files_closed": r.files_closed})
            })
        });
        let speed = s.rotor_speed() / std::f64::consts::TAU;
        json!({
            "version": env!("CARGO_PKG_VERSION"),
            "uptime_s": self.started.elapsed().as_secs_f64(),
            "input": self.info.input,
            "method": self.info.method,
            "blades": self.info.blades,
            "modes": self.info.modes,
            "sensors": self.info.sensors,
            "scans_received": g(&s.received),
            "scans_lost": g(&s.lost),
            "scans_late": g(&s.late),
            "scans_duplicate": g(&s.duplicate),
            "scans_malformed": g(&s.malformed),
            "scans_rejected": g(&s.rejected),
            "estimator_resets": g(&s.resets),
            "rotor_speed_hz": if speed.is_finite() { json!(speed) } else { Value::Null },
            "latency_us": s.latency.percentiles(),
            "subscribers": self.info.subscribers,
            "control_datagrams": g(&s.published),
            "ws_clients": g(&s.ws_clients),
            "ws_frames_dropped": g(&s.ws_frames_dropped),
            "ws_disconnected_slow": g(&s.ws_disconnected_slow),
            "monitor_dropped": g(&s.monitor_dropped),
            "record_dropped_rows": g(&s.record_dropped_rows),
            "recording": recording,
        })
    }

    /// Disconnect every WebSocket client (at shutdown): their queues close, their tasks send a
    /// close frame and end.
    pub fn disconnect_all(&self) {
        if let Ok(mut c) = self.clients.lock() {
            c.clear();
        }
    }

    /// Hand `payload` on `channel` to every client: a full queue drops the frame (counted) and
    /// a queue full for longer than the stall bound disconnects its client.
    fn broadcast(&self, channel: u32, payload: String) {
        let frame = Arc::new(Frame {
            channel,
            log_ns: now_ns(),
            payload: payload.into(),
        });
        let Ok(mut clients) = self.clients.lock() else {
            return;
        };
        let stall = self.settings.stall;
        clients.retain_mut(|c| match c.tx.try_send(frame.clone()) {
            Ok(()) => {
                c.full_since = None;
                true
            }
            Err(mpsc::error::TrySendError::Full(_)) => {
                self.stats.add(&self.stats.ws_frames_dropped, 1);
                let since = *c.full_since.get_or_insert_with(Instant::now);
                let keep = since.elapsed() < stall;
                if !keep {
                    self.stats.add(&self.stats.ws_disconnected_slow, 1);
                }
                keep
            }
            Err(mpsc::error::TrySendError::Closed(_)) => false,
        });
    }

    fn channels(&self) -> Value {
        let obj = |props: Value| json!({"type": "object", "properties": props}).to_string();
        let arr = json!({"type": "array"});
        let num = json!({"type": "number"});
        let mut ch = vec![
            json!({"id": GEOMETRY, "topic": "/rotor/geometry", "encoding": "json",
                "schemaName": "rotorstate.Geometry", "schemaEncoding": "jsonschema",
                "schema": obj(json!({"blades": num, "modes": num, "radius_m": num, "root_m": num,
                    "span_m": arr, "shapes": arr, "mode_frequencies_hz": arr,
                    "rotor_speed_hz": num, "sample_rate_hz": num}))}),
            json!({"id": ROTOR_STATE, "topic": "/rotor/state", "encoding": "json",
                "schemaName": "rotorstate.RotorState", "schemaEncoding": "jsonschema",
                "schema": obj(json!({"time_s": num, "azimuth_rad": num, "rotor_speed_hz": num}))}),
            json!({"id": STATUS, "topic": "/status", "encoding": "json",
                "schemaName": "rotorstate.Status", "schemaEncoding": "jsonschema",
                "schema": obj(json!({"scans_received": num, "scans_lost": num}))}),
        ];
        for b in 1..=self.info.blades {
            ch.push(json!({"id": BLADE_HARMONICS + b as u32 - 1,
                "topic": format!("/blade/{b}/harmonics"),
                "encoding": "json", "schemaName": "rotorstate.BladeHarmonics",
                "schemaEncoding": "jsonschema",
                "schema": obj(json!({"revolution": num, "time_s": num, "per_rev": arr,
                    "amplitude": arr}))}));
            ch.push(
                json!({"id": BLADE_MODES + b as u32 - 1, "topic": format!("/blade/{b}/modes"),
                "encoding": "json", "schemaName": "rotorstate.BladeModes",
                "schemaEncoding": "jsonschema",
                "schema": obj(json!({"seq": arr, "time_s": arr, "azimuth_rad": arr,
                    "position": arr, "velocity": arr, "valid": arr}))}),
            );
        }
        json!({"op": "advertise", "channels": ch})
    }
}

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// The `/blade/<b>/modes` batch of blade `b` (from 0) of `blades`, `k` modes, over `samples`;
/// each blade's azimuth is its own ([`rotorstate::record::blade_azimuth`]) wrapped to [0, 2π).
fn blade_batch(samples: &[MonitorSample], b: usize, k: usize, blades: usize) -> String {
    let col = |f: &dyn Fn(&MonitorSample) -> Value| samples.iter().map(f).collect::<Vec<_>>();
    let modal = |v: &dyn Fn(&MonitorSample) -> &Vec<f64>| {
        (0..k)
            .map(|j| samples.iter().map(|s| json_f64(v(s)[b * k + j])).collect())
            .collect::<Vec<Vec<Value>>>()
    };
    let tau = std::f64::consts::TAU;
    json!({
        "seq": col(&|s| json!(s.seq)),
        "time_s": col(&|s| json_f64(s.time)),
        "azimuth_rad": col(&|s| json_f64(
            rotorstate::record::blade_azimuth(s.azimuth, b + 1, blades).rem_euclid(tau))),
        "position": modal(&|s| &s.position),
        "velocity": modal(&|s| &s.velocity),
        "valid": col(&|s| json!(s.valid[b])),
    })
    .to_string()
}

/// A number, or null when not finite (JSON has no NaN).
fn json_f64(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// Gather the hot path's samples and send the batches (`/blade/*/modes`, `/rotor/state`) every
/// `batch_every`, `/status` twice a second, until the hot path's sender is gone.
pub async fn run_monitor(state: Arc<WebState>, mut rx: mpsc::Receiver<MonitorSample>) {
    let mut tick = tokio::time::interval(state.settings.batch_every);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut status_tick = tokio::time::interval(Duration::from_millis(500));
    let mut pending: Vec<MonitorSample> = Vec::new();
    let (blades, k) = (state.info.blades, state.info.modes);
    let mut revolutions = Revolutions::new(blades, k);
    loop {
        tokio::select! {
            s = rx.recv() => match s {
                Some(s) => {
                    revolutions.push(&state, &s);
                    pending.push(s);
                }
                None => break,
            },
            _ = tick.tick() => {
                let Some(last) = pending.last() else { continue };
                let rotor = json!({"time_s": json_f64(last.time), "azimuth_rad": json_f64(last.azimuth),
                    "rotor_speed_hz": json_f64(last.rotor_speed / std::f64::consts::TAU)});
                for b in 0..blades {
                    let batch = blade_batch(&pending, b, k, blades);
                    state.broadcast(BLADE_MODES + b as u32, batch);
                }
                state.broadcast(ROTOR_STATE, rotor.to_string());
                pending.clear();
            }
            _ = status_tick.tick() => state.broadcast(STATUS, state.status().to_string()),
        }
    }
}

/// Each blade's harmonics per revolution (the core's `RevolutionHarmonics`) fed with the
/// decimated samples; `None` when the modes cannot be fitted (no harmonics channel data then).
struct Revolutions(Option<Vec<RevolutionHarmonics>>);

impl Revolutions {
    fn new(blades: usize, modes: usize) -> Self {
        let all = (0..blades)
            .map(|_| RevolutionHarmonics::new(modes, HARMONICS_PER_REV).ok())
            .collect();
        Revolutions(all)
    }

    /// Add a sample of every blade (an invalid estimate breaks its revolution) and send the
    /// harmonics of each blade whose revolution it completed.
    fn push(&mut self, state: &WebState, s: &MonitorSample) {
        let Some(all) = self.0.as_mut() else {
            return;
        };
        let blades = all.len();
        let k = s.position.len() / blades.max(1);
        for (b, h) in all.iter_mut().enumerate() {
            let psi = if s.valid[b] {
                rotorstate::record::blade_azimuth(s.azimuth_unwrapped, b + 1, blades)
            } else {
                f64::NAN
            };
            let Some(fit) = h.push(psi, &s.position[b * k..(b + 1) * k]) else {
                continue;
            };
            let amplitude: Vec<Vec<Value>> = (0..fit.modes())
                .map(|j| fit.amplitude(j).iter().map(|&x| json_f64(x)).collect())
                .collect();
            let payload = json!({"revolution": fit.revolution(), "time_s": json_f64(s.time),
                "per_rev": (0..=fit.harmonics()).collect::<Vec<_>>(), "amplitude": amplitude});
            state.broadcast(BLADE_HARMONICS + b as u32, payload.to_string());
        }
    }
}

/// The router: `/`, the assets, `/metrics`, `/api/status`, `/ws`, behind the token check.
pub fn router(state: Arc<WebState>) -> Router {
    Router::new()
        .route("/", get(|| async { asset("index.html") }))
        .route("/index.html", get(|| async { asset("index.html") }))
        .route("/monitor.js", get(|| async { asset("monitor.js") }))
        .route("/monitor.css", get(|| async { asset("monitor.css") }))
        .route(
            "/vendor/{name}",
            get(
                |axum::extract::Path(name): axum::extract::Path<String>| async move {
                    asset(&format!("vendor/{name}"))
                },
            ),
        )
        .route("/metrics", get(metrics))
        .route("/api/status", get(status))
        .route("/ws", get(ws))
        .layer(axum::middleware::from_fn_with_state(state.clone(), auth))
        .with_state(state)
}

/// The embedded assets: name, content type, bytes.
const ASSETS: [(&str, &str, &[u8]); 6] = [
    (
        "index.html",
        "text/html; charset=utf-8",
        include_bytes!("../web/index.html"),
    ),
    (
        "monitor.js",
        "text/javascript; charset=utf-8",
        include_bytes!("../web/monitor.js"),
    ),
    (
        "monitor.css",
        "text/css; charset=utf-8",
        include_bytes!("../web/monitor.css"),
    ),
    (
        "vendor/uPlot.iife.min.js",
        "text/javascript; charset=utf-8",
        include_bytes!("../web/vendor/uPlot.iife.min.js"),
    ),
    (
        "vendor/uPlot.min.css",
        "text/css; charset=utf-8",
        include_bytes!("../web/vendor/uPlot.min.css"),
    ),
    (
        "vendor/uPlot.LICENSE",
        "text/plain; charset=utf-8",
        include_bytes!("../web/vendor/uPlot.LICENSE"),
    ),
];

fn asset(name: &str) -> Response {
    match ASSETS.iter().find(|(n, _, _)| *n == name) {
        Some((_, ty, bytes)) => ([(header::CONTENT_TYPE, *ty)], *bytes).into_response(),
        None => (StatusCode::NOT_FOUND, "not found\n").into_response(),
    }
}

/// The token of a request: its `token` query parameter or its `Authorization: Bearer` header.
fn request_token(req: &Request) -> Option<String> {
    let from_query = req.uri().query().and_then(|q| {
        q.split('&')
            .filter_map(|kv| kv.split_once('='))
            .find(|(k, _)| *k == "token")
            .map(|(_, v)| v.to_string())
    });
    from_query.or_else(|| {
        req.headers()
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "))
            .map(str::to_string)
    })
}

async fn auth(State(state): State<Arc<WebState>>, req: Request, next: Next) -> Response {
    if let Some(token) = &state.settings.token {
        let given = request_token(&req);
        if !given.is_some_and(|g| constant_time_eq(g.as_bytes(), token.as_bytes())) {
            return (
                StatusCode::UNAUTHORIZED,
                "a token is required: ?token=T or Authorization: Bearer T\n",
            )
                .into_response();
        }
    }
    next.run(req).await
}

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

async fn metrics(State(state): State<Arc<WebState>>) -> Response {
    (
        [(header::CONTENT_TYPE, "text/plain; version=0.0.4")],
        state.stats.prometheus(),
    )
        .into_response()
}

async fn status(State(state): State<Arc<WebState>>) -> Response {
    (
        [(header::CONTENT_TYPE, "application/json")],
        state.status().to_string(),
    )
        .into_response()
}

async fn ws(State(state): State<Arc<WebState>>, up: WebSocketUpgrade) -> Response {
    up.protocols(["foxglove.websocket.v1"])
        .on_upgrade(move |socket| client(socket, state))
}

/// What a client asked for.
enum Command {
    Subscribe(Vec<(u32, u32)>),
    Unsubscribe(Vec<u32>),
}

fn parse_command(text: &str) -> Option<Command> {
    let v: Value = serde_json::from_str(text).ok()?;
    match v["op"].as_str()? {
        "subscribe" => Some(Command::Subscribe(
            v["subscriptions"]
                .as_array()?
                .iter()
                .filter_map(|s| Some((s["id"].as_u64()? as u32, s["channelId"].as_u64()? as u32)))
                .collect(),
        )),
        "unsubscribe" => Some(Command::Unsubscribe(
            v["subscriptionIds"]
                .as_array()?
                .iter()
                .filter_map(|s| s.as_u64().map(|s| s as u32))
                .collect(),
        )),
        _ => None,
    }
}

/// A Foxglove messageData frame: 0x01, subscription id, log time (ns), payload.
fn message_data(sub: u32, log_ns: u64, payload: &str) -> Vec<u8> {
    let mut b = Vec::with_capacity(13 + payload.len());
    b.push(1);
    b.extend_from_slice(&sub.to_le_bytes());
    b.extend_from_slice(&log_ns.to_le_bytes());
    b.extend_from_slice(payload.as_bytes());
    b
}

/// One WebSocket client: server info and channels, then its subscriptions' frames.
async fn client(socket: WebSocket, state: Arc<WebState>) {
    use futures_util::{SinkExt, StreamExt};
    let (mut sink, mut stream) = socket.split();
    let id = state.next_client.fetch_add(1, Relaxed);
    let (tx, mut rx) = mpsc::channel::<Arc<Frame>>(state.settings.client_queue);
    let stall = state.settings.stall;
    let info = json!({"op": "serverInfo", "name": "rotorstate", "capabilities": [],
        "supportedEncodings": [], "metadata": {}, "sessionId": format!("{}-{id}", now_ns())});
    let hello = [info.to_string(), state.channels().to_string()];
    for text in hello {
        if sink.send(Message::Text(text.into())).await.is_err() {
            return;
        }
    }
    if let Ok(mut c) = state.clients.lock() {
        c.push(Client {
            id,
            tx,
            full_since: None,
        });
    }
    state.stats.add(&state.stats.ws_clients, 1);
    let (cmd_tx, mut cmd_rx) = mpsc::channel::<Command>(16);
    let reader = tokio::spawn(async move {
        while let Some(Ok(msg)) = stream.next().await {
            match msg {
                Message::Text(t) => {
                    if let Some(c) = parse_command(t.as_str()) {
                        if cmd_tx.send(c).await.is_err() {
                            break;
                        }
                    }
                }
                Message::Close(_) => break,
                _ => {}
            }
        }
    });
    let mut subs: HashMap<u32, u32> = HashMap::new();
    loop {
        let out = tokio::select! {
            c = cmd_rx.recv() => match c {
                Some(Command::Subscribe(list)) => {
                    let mut geometry = None;
                    for (sub, channel) in list {
                        subs.insert(channel, sub);
                        if channel == GEOMETRY {
                            geometry = Some(message_data(sub, now_ns(), &state.info.geometry.to_string()));
                        }
                    }
                    geometry
                }
                Some(Command::Unsubscribe(ids)) => {
                    subs.retain(|_, s| !ids.contains(s));
                    None
                }
                None => break,
            },
            f = rx.recv() => match f {
                Some(f) => subs.get(&f.channel).map(|&sub| message_data(sub, f.log_ns, &f.payload)),
                None => {
                    let _ = tokio::time::timeout(stall, sink.send(Message::Close(None))).await;
                    break;
                }
            },
        };
        if let Some(bytes) = out {
            match tokio::time::timeout(stall, sink.send(Message::Binary(bytes.into()))).await {
                Ok(Ok(())) => {}
                Ok(Err(_)) => break,
                Err(_) => {
                    state.stats.add(&state.stats.ws_disconnected_slow, 1);
                    break;
                }
            }
        }
    }
    reader.abort();
    if let Ok(mut c) = state.clients.lock() {
        c.retain(|c| c.id != id);
    }
    state.stats.ws_clients.fetch_sub(1, Relaxed);
}
