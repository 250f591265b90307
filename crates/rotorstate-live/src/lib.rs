//! rotorstate-live: the live service of issue #15 (docs/live.md). UDP scans in (the documented
//! [`layout`]), one streaming estimator per blade ([`engine`], designed through the core's
//! `EstimatorSpec`), control datagrams out to each subscriber, `/metrics`, `/api/status`, the
//! Foxglove WebSocket and the embedded monitor page ([`web`]), and the recording ([`recorder`]).
//! No numerical code lives here: every number comes from the core crate `rotorstate`.

pub mod engine;
pub mod layout;
pub mod recorder;
pub mod replay;
pub mod server;
pub mod stats;
pub mod web;

pub use engine::{Engine, Outcome, SeqVerdict, SequenceTracker};
pub use server::{start, Bound, Cidr, Running, ServeError, ServeSpec};

use std::net::{SocketAddr, ToSocketAddrs};

/// The socket address of a `udp://HOST:PORT` URL (`option` names the flag in the error).
pub fn udp_url(text: &str, option: &str) -> Result<SocketAddr, String> {
    let rest = text
        .strip_prefix("udp://")
        .ok_or_else(|| format!("{option} {text}: expected udp://HOST:PORT"))?;
    socket_addr(rest, option)
}

/// The socket address of `HOST:PORT` (an `http://` prefix allowed; `option` names the flag).
pub fn socket_addr(text: &str, option: &str) -> Result<SocketAddr, String> {
    let rest = text.strip_prefix("http://").unwrap_or(text);
    let rest = rest.trim_end_matches('/');
    rest.to_socket_addrs()
        .ok()
        .and_then(|mut a| a.next())
        .ok_or_else(|| format!("{option} {text}: expected HOST:PORT (e.g. 127.0.0.1:9000)"))
}

/// The `/rotor/geometry` message: blades, modes, radius, root, `points` span stations from the
/// root to the tip and the K mode shapes there in metres per unit modal coordinate (`R·η_k(r)`,
/// docs/model.md §0: `z = R η q`), the rotating frequencies (Hz), rotor speed and sample rate.
pub fn geometry_json(
    modes: &rotorstate::blade::BladeModes,
    k: usize,
    blades: usize,
    fs: f64,
    points: usize,
) -> serde_json::Value {
    let n = points.max(2);
    let span: Vec<f64> = (0..n)
        .map(|i| modes.root + (modes.radius - modes.root) * i as f64 / (n - 1) as f64)
        .collect();
    let used = &modes.modes[..k.min(modes.count())];
    let shapes: Vec<Vec<f64>> = used
        .iter()
        .map(|m| {
            span.iter()
                .map(|&r| modes.radius * m.shape.value(r))
                .collect()
        })
        .collect();
    let tau = std::f64::consts::TAU;
    serde_json::json!({
        "blades": blades,
        "modes": used.len(),
        "radius_m": modes.radius,
        "root_m": modes.root,
        "span_m": span,
        "shapes": shapes,
        "mode_frequencies_hz": used.iter().map(|m| m.frequency / tau).collect::<Vec<_>>(),
        "rotor_speed_hz": modes.rotor_speed / tau,
        "sample_rate_hz": fs,
    })
}
