//! `rotorstate serve`: the live service (docs/live.md): UDP scans in, one streaming estimator
//! per blade designed as `rotorstate estimate` designs it, control datagrams out, `/metrics`,
//! `/api/status`, the Foxglove WebSocket and the monitor page; SIGTERM/SIGINT stop it
//! gracefully.

use std::collections::BTreeMap;
use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Duration;

use anyhow::{bail, Context, Result};
use rotorstate::config::units::positive_at_most;
use rotorstate::estimate::{EstimatorSpec, MethodKind};
use rotorstate_live::recorder::Rotation;
use rotorstate_live::web::WebSettings;
use rotorstate_live::{Cidr, Engine, ServeSpec};

use crate::common::{ConfigArgs, DesignRuleArgs};

/// Arguments of `rotorstate serve`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Prints `listening udp=ADDR http=ADDR` first (ports 0 resolved). \
    See docs/live.md for the datagram layouts and the endpoints."
)]
pub struct Args {
    #[command(flatten)]
    config: ConfigArgs,
    /// inverse (one sensor per mode), kinematic (two per mode) or harmonic.
    #[arg(long, default_value = "inverse")]
    method: MethodKind,
    /// Modes K to estimate.
    #[arg(long, default_value_t = 1)]
    modes: usize,
    /// Which of the configuration's sensors to use, numbered from 1 (default: the first K, or
    /// 2K for the kinematic observer); scans carry every configured sensor.
    #[arg(long, value_delimiter = ',')]
    use_sensors: Vec<usize>,
    #[command(flatten)]
    rule: DesignRuleArgs,
    /// Sample rate of the scans, Hz (default: the configuration's simulation.rate).
    #[arg(long)]
    rate: Option<f64>,
    /// Rising-edge threshold of the 1/rev pulse level of pulse-channel scans (flags bit 0), V.
    #[arg(long, default_value_t = rotorstate_live::engine::DEFAULT_PULSE_THRESHOLD_V)]
    pulse_threshold: f64,
    /// Where scans arrive: udp://HOST:PORT (port 0: any free port).
    #[arg(long, default_value = "udp://127.0.0.1:9000")]
    input: String,
    /// HTTP address of /metrics, /api/status, /ws and the monitor page.
    #[arg(long, default_value = "127.0.0.1:8080")]
    http: String,
    /// Allow a non-loopback --http address (a token is then required).
    #[arg(long)]
    allow_remote: bool,
    /// The token of HTTP and WebSocket clients (?token=T or Authorization: Bearer T); with
    /// --allow-remote and no --token, one is generated and printed.
    #[arg(long)]
    token: Option<String>,
    /// Accept scans only from these senders: IP addresses or CIDR blocks (repeatable,
    /// comma-separated).
    #[arg(long, value_delimiter = ',')]
    allow_from: Vec<String>,
    /// A control subscriber: udp://HOST:PORT (repeatable).
    #[arg(long)]
    publish: Vec<String>,
    /// Record the scans and estimates to Parquet files in this directory.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Close a recording file after this many MB of values.
    #[arg(long)]
    rotate_mb: Option<f64>,
    /// Close a recording file after this many seconds.
    #[arg(long)]
    rotate_s: Option<f64>,
    /// Rate of the monitor samples (WebSocket `/blade/*/modes`, and the per-revolution
    /// harmonics fitted from them), Hz. Default: the larger of 100 Hz and 24 samples per
    /// revolution (the harmonics 0..8 per rev need at least 17), at most the scan rate.
    #[arg(long)]
    monitor_hz: Option<f64>,
    /// A WebSocket client stuck this long (s) is disconnected.
    #[arg(long, default_value_t = 2.0)]
    stall_s: f64,
}

/// The estimator asked for (as `rotorstate estimate` builds it).
fn spec(a: &Args, rotor_speed: f64) -> Result<EstimatorSpec> {
    (a.rule).estimator_spec(a.method, a.modes, &a.use_sensors, rotor_speed)
}

/// A random token (from the OS's randomness through the std hasher's seed).
fn generate_token() -> String {
    use std::hash::{BuildHasher, Hasher};
    (0..2)
        .map(|i| {
            let mut h = std::collections::hash_map::RandomState::new().build_hasher();
            h.write_u64(i);
            format!("{:016x}", h.finish())
        })
        .collect()
}

/// The web settings: a non-loopback address needs --allow-remote and then a token.
fn web_settings(a: &Args, http: SocketAddr) -> Result<WebSettings> {
    let remote = !http.ip().is_loopback();
    if remote && !a.allow_remote {
        bail!(
            "--http {}: not a loopback address; add --allow-remote (a token is then required)",
            a.http
        );
    }
    let token = match (&a.token, remote) {
        (Some(t), _) if t.is_empty() => bail!("--token must not be empty"),
        (Some(t), _) => Some(t.clone()),
        (None, true) => {
            let t = generate_token();
            println!("token {t}");
            Some(t)
        }
        (None, false) => None,
    };
    let stall = positive_at_most(a.stall_s, "--stall-s", "s", 3600.0)?;
    Ok(WebSettings {
        token,
        stall: Duration::from_secs_f64(stall),
        ..WebSettings::default()
    })
}

fn rotation(a: &Args) -> Result<Rotation> {
    let bytes = a
        .rotate_mb
        .map(|mb| positive_at_most(mb, "--rotate-mb", "MB", 1e6).map(|mb| (mb * 1e6) as u64))
        .transpose()?;
    let age = a
        .rotate_s
        .map(|s| positive_at_most(s, "--rotate-s", "s", 1e7).map(Duration::from_secs_f64))
        .transpose()?;
    Ok(Rotation { bytes, age })
}

/// Run the subcommand.
pub fn run(a: Args) -> Result<()> {
    if a.config.preset.is_none() && a.config.config.is_none() {
        bail!("give --preset or --config: the nominal blade and sensors of the rig");
    }
    let (_, config_text) = a.config.merged_text("")?;
    let setup = a.config.setup("").context("nominal configuration")?;
    let omega = setup.rotor.speed();
    let spec = spec(&a, omega)?;
    let fs = match a.rate {
        Some(r) => positive_at_most(r, "--rate", "Hz", rotorstate::sim::params::MAX_RATE)?,
        None => setup.simulation.rate,
    };
    let modes = setup
        .blade
        .modes_at(omega)
        .context("computing the nominal blade modes")?;
    let rotor = setup.estimation_rotor(&modes);
    let mut engine = Engine::design(&spec, rotor, fs).context("designing the estimators")?;
    engine
        .set_pulse_threshold(a.pulse_threshold)
        .context("--pulse-threshold")?;
    let input = rotorstate_live::udp_url(&a.input, "--input").map_err(anyhow::Error::msg)?;
    let http = rotorstate_live::socket_addr(&a.http, "--http").map_err(anyhow::Error::msg)?;
    let publish = (a.publish.iter())
        .map(|p| rotorstate_live::udp_url(p, "--publish"))
        .collect::<Result<Vec<_>, _>>()
        .map_err(anyhow::Error::msg)?;
    let allow_from = (a.allow_from.iter())
        .map(|c| c.parse::<Cidr>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(anyhow::Error::msg)?;
    let monitor_hz = match a.monitor_hz {
        Some(hz) => positive_at_most(hz, "--monitor-hz", "Hz", fs)?,
        None => (24.0 * omega / std::f64::consts::TAU).max(100.0).min(fs),
    };
    let web = web_settings(&a, http)?;
    let method = spec.method.name().to_string();
    let mut metadata = BTreeMap::new();
    metadata.insert(rotorstate::record::META_CONFIG.to_string(), config_text);
    metadata.insert("rotorstate.method".to_string(), method.clone());
    let record = match &a.record {
        Some(dir) => Some((dir.clone(), rotation(&a)?, metadata)),
        None => None,
    };
    let geometry = rotorstate_live::geometry_json(&modes, spec.modes, rotor.blades, fs, 21);
    let serve = ServeSpec {
        engine,
        input,
        http,
        publish,
        allow_from,
        record,
        monitor_every: (fs / monitor_hz).round().max(1.0) as usize,
        method,
        geometry,
        web,
        read_timeout: Duration::from_millis(50),
    };
    let running = rotorstate_live::start(serve)?;
    let flag = running.shutdown_flag();
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(sig, flag.clone()).context("installing the signal handlers")?;
    }
    let b = running.bound;
    println!("listening udp={} http={}", b.input, b.http);
    let _ = std::io::stdout().flush();
    let stats = running.stats.clone();
    running.wait(Duration::from_secs(2))?;
    let g = |c: &std::sync::atomic::AtomicU64| c.load(Ordering::Relaxed);
    println!(
        "stopped: {} scans received, {} lost, {} late, {} duplicate, {} malformed, {} resets",
        g(&stats.received),
        g(&stats.lost),
        g(&stats.late),
        g(&stats.duplicate),
        g(&stats.malformed),
        g(&stats.resets)
    );
    Ok(())
}
