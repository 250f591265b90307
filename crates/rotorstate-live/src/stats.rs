//! Counters shared by the hot path and the web side (relaxed atomics, no lock on the hot path),
//! the latency histogram, and their renderings: `/metrics` (Prometheus text) and the counters of
//! `/api/status`.

use std::fmt::Write;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

use crate::layout::DecodeError;

/// Latency buckets of 1 µs each up to this many µs; slower ones go to the overflow bucket.
pub const LATENCY_BUCKETS_US: usize = 10_000;

/// Upper bounds (s) of the Prometheus histogram `rotorstate_latency_seconds`.
const PROMETHEUS_BOUNDS_US: [usize; 14] = [
    5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10_000, 0, 0, 0,
];

/// Latency from datagram received to control datagram sent, in 1 µs buckets.
#[derive(Debug)]
pub struct LatencyHistogram {
    /// `buckets[i]`: latencies in `[i, i + 1)` µs; the last one, ≥ [`LATENCY_BUCKETS_US`].
    buckets: Vec<AtomicU64>,
    count: AtomicU64,
    sum_ns: AtomicU64,
    max_ns: AtomicU64,
}

/// Latency percentiles, µs (upper bounds of their 1 µs bucket).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Percentiles {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// 99.9th percentile.
    pub p999: f64,
    /// Largest seen.
    pub max: f64,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        LatencyHistogram {
            buckets: (0..=LATENCY_BUCKETS_US)
                .map(|_| AtomicU64::new(0))
                .collect(),
            count: AtomicU64::new(0),
            sum_ns: AtomicU64::new(0),
            max_ns: AtomicU64::new(0),
        }
    }
}

impl LatencyHistogram {
    /// Count one latency of `ns` nanoseconds.
    pub fn record(&self, ns: u64) {
        let i = ((ns / 1000) as usize).min(LATENCY_BUCKETS_US);
        self.buckets[i].fetch_add(1, Relaxed);
        self.count.fetch_add(1, Relaxed);
        self.sum_ns.fetch_add(ns, Relaxed);
        self.max_ns.fetch_max(ns, Relaxed);
    }

    /// Latencies counted.
    pub fn count(&self) -> u64 {
        self.count.load(Relaxed)
    }

    /// The upper bound (µs) of the bucket holding quantile `q` (0..1); 0 with no data.
    pub fn quantile_us(&self, q: f64) -> f64 {
        let n = self.count();
        if n == 0 {
            return 0.0;
        }
        let target = ((q * n as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (i, b) in self.buckets.iter().enumerate() {
            seen += b.load(Relaxed);
            if seen >= target {
                return if i == LATENCY_BUCKETS_US {
                    self.max_ns.load(Relaxed) as f64 / 1000.0
                } else {
                    (i + 1) as f64
                };
            }
        }
        self.max_ns.load(Relaxed) as f64 / 1000.0
    }

    /// p50, p99, p99.9 and max, µs.
    pub fn percentiles(&self) -> Percentiles {
        Percentiles {
            p50: self.quantile_us(0.5),
            p99: self.quantile_us(0.99),
            p999: self.quantile_us(0.999),
            max: self.max_ns.load(Relaxed) as f64 / 1000.0,
        }
    }

    fn below_us(&self, bound: usize) -> u64 {
        self.buckets[..bound.min(LATENCY_BUCKETS_US)]
            .iter()
            .map(|b| b.load(Relaxed))
            .sum()
    }
}

/// Every counter of the service (docs/live.md, "Counters").
#[derive(Debug, Default)]
pub struct Stats {
    /// Well-formed scans received (whatever their sequence number).
    pub received: AtomicU64,
    /// Scans never received: sequence numbers skipped.
    pub lost: AtomicU64,
    /// Scans behind the sequence, dropped.
    pub late: AtomicU64,
    /// Scans seen before, dropped.
    pub duplicate: AtomicU64,
    /// Datagrams that are no scan of this rotor.
    pub malformed: AtomicU64,
    /// Of those: truncated, too long, bad magic, version, counts, flags.
    pub malformed_kinds: [AtomicU64; 6],
    /// Datagrams from senders outside `--allow-from`.
    pub rejected: AtomicU64,
    /// Estimator resets (sequence gaps and restarts, and the bad-sample policy's).
    pub resets: AtomicU64,
    /// Control datagrams sent (one per scan per subscriber).
    pub published: AtomicU64,
    /// Control datagrams the socket refused.
    pub publish_errors: AtomicU64,
    /// Monitor samples the web side had no room for (the hot path never waits).
    pub monitor_dropped: AtomicU64,
    /// WebSocket frames dropped for slow clients.
    pub ws_frames_dropped: AtomicU64,
    /// WebSocket clients connected.
    pub ws_clients: AtomicU64,
    /// WebSocket clients disconnected for being stuck.
    pub ws_disconnected_slow: AtomicU64,
    /// Rows recorded.
    pub recorded_rows: AtomicU64,
    /// Rows the recorder's thread had no room for (it fell behind), dropped.
    pub record_dropped_rows: AtomicU64,
    /// Recording errors (the recording stops at the first).
    pub record_errors: AtomicU64,
    /// Rotor speed, rad/s (f64 bits).
    pub rotor_speed_bits: AtomicU64,
    /// Receive → send latency.
    pub latency: LatencyHistogram,
}

const MALFORMED_KINDS: [&str; 6] = [
    "truncated",
    "too_long",
    "magic",
    "version",
    "counts",
    "flags",
];

impl Stats {
    /// Add `n` to counter `c`.
    pub fn add(&self, c: &AtomicU64, n: u64) {
        c.fetch_add(n, Relaxed);
    }

    /// Read counter `c`.
    pub fn get(c: &AtomicU64) -> u64 {
        c.load(Relaxed)
    }

    /// Count a malformed datagram by its kind.
    pub fn malformed(&self, e: &DecodeError) {
        self.malformed.fetch_add(1, Relaxed);
        if let Some(i) = MALFORMED_KINDS.iter().position(|&k| k == e.kind()) {
            self.malformed_kinds[i].fetch_add(1, Relaxed);
        }
    }

    /// The rotor speed, rad/s.
    pub fn rotor_speed(&self) -> f64 {
        f64::from_bits(self.rotor_speed_bits.load(Relaxed))
    }

    /// Set the rotor speed, rad/s.
    pub fn set_rotor_speed(&self, omega: f64) {
        self.rotor_speed_bits.store(omega.to_bits(), Relaxed);
    }

    /// The Prometheus text exposition of every counter (version 0.0.4).
    pub fn prometheus(&self) -> String {
        let mut s = String::new();
        let counters: [(&str, &str, &AtomicU64); 12] = [
            (
                "scans_received_total",
                "Well-formed scans received.",
                &self.received,
            ),
            (
                "scans_lost_total",
                "Scans never received (sequence numbers skipped).",
                &self.lost,
            ),
            (
                "scans_late_total",
                "Scans behind the sequence, dropped.",
                &self.late,
            ),
            (
                "scans_duplicate_total",
                "Scans received twice, dropped.",
                &self.duplicate,
            ),
            (
                "scans_malformed_total",
                "Datagrams that are no scan of this rotor.",
                &self.malformed,
            ),
            (
                "scans_rejected_total",
                "Datagrams from senders outside --allow-from.",
                &self.rejected,
            ),
            (
                "estimator_resets_total",
                "Estimator resets (gaps, restarts, bad samples).",
                &self.resets,
            ),
            (
                "control_datagrams_total",
                "Control datagrams sent.",
                &self.published,
            ),
            (
                "control_errors_total",
                "Control datagrams the socket refused.",
                &self.publish_errors,
            ),
            (
                "ws_frames_dropped_total",
                "WebSocket frames dropped for slow clients.",
                &self.ws_frames_dropped,
            ),
            (
                "recorded_rows_total",
                "Rows written to the recording.",
                &self.recorded_rows,
            ),
            (
                "record_dropped_rows_total",
                "Rows the recorder fell behind on, dropped.",
                &self.record_dropped_rows,
            ),
        ];
        for (name, help, c) in counters {
            let _ = writeln!(
                s,
                "# HELP rotorstate_{name} {help}\n# TYPE rotorstate_{name} counter"
            );
            let _ = writeln!(s, "rotorstate_{name} {}", Self::get(c));
        }
        let _ = writeln!(s, "# HELP rotorstate_scans_malformed_by_kind_total Malformed datagrams by kind.\n# TYPE rotorstate_scans_malformed_by_kind_total counter");
        for (k, c) in MALFORMED_KINDS.iter().zip(&self.malformed_kinds) {
            let _ = writeln!(
                s,
                "rotorstate_scans_malformed_by_kind_total{{kind=\"{k}\"}} {}",
                Self::get(c)
            );
        }
        let hz = self.rotor_speed() / std::f64::consts::TAU;
        let _ = writeln!(s, "# HELP rotorstate_rotor_speed_hz Rotor speed from the azimuth, Hz.\n# TYPE rotorstate_rotor_speed_hz gauge\nrotorstate_rotor_speed_hz {}", prom_float(hz));
        let _ = writeln!(s, "# HELP rotorstate_ws_clients WebSocket clients connected.\n# TYPE rotorstate_ws_clients gauge\nrotorstate_ws_clients {}", Self::get(&self.ws_clients));
        self.latency_histogram(&mut s);
        s
    }

    fn latency_histogram(&self, s: &mut String) {
        let name = "rotorstate_latency_seconds";
        let _ = writeln!(
            s,
            "# HELP {name} Datagram received to control datagram sent.\n# TYPE {name} histogram"
        );
        let h = &self.latency;
        // Read the count first: the buckets (read after) hold at least as many, so clamp.
        let count = h.count();
        for us in PROMETHEUS_BOUNDS_US.iter().filter(|&&b| b > 0) {
            let n = h.below_us(*us).min(count);
            let _ = writeln!(s, "{name}_bucket{{le=\"{}\"}} {n}", *us as f64 / 1e6);
        }
        let _ = writeln!(s, "{name}_bucket{{le=\"+Inf\"}} {count}");
        let _ = writeln!(s, "{name}_sum {}", h.sum_ns.load(Relaxed) as f64 * 1e-9);
        let _ = writeln!(s, "{name}_count {count}");
    }
}

/// A float as Prometheus writes it (`NaN`, `+Inf`, `-Inf` or the number).
fn prom_float(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "+Inf" } else { "-Inf" }.into()
    } else {
        format!("{x}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_bucket_upper_bounds() {
        let h = LatencyHistogram::default();
        for us in 0..1000u64 {
            h.record(us * 1000 + 500);
        }
        let p = h.percentiles();
        // 1000 samples at 0.5, 1.5, ... 999.5 µs: the 500th is in [499, 500), the 990th in
        // [989, 990), the 999th in [998, 999).
        assert_eq!((p.p50, p.p99, p.p999), (500.0, 990.0, 999.0));
        assert!((p.max - 999.5).abs() < 1e-9);
        h.record(20_000_000);
        assert!((h.quantile_us(1.0) - 20_000.0).abs() < 1e-9);
    }

    #[test]
    fn the_histogram_is_cumulative_in_prometheus() {
        let s = Stats::default();
        s.latency.record(3_000);
        s.latency.record(30_000);
        s.latency.record(3_000_000);
        let text = s.prometheus();
        assert!(
            text.contains("rotorstate_latency_seconds_bucket{le=\"0.000005\"} 1"),
            "{text}"
        );
        assert!(text.contains("rotorstate_latency_seconds_bucket{le=\"0.00005\"} 2"));
        assert!(text.contains("rotorstate_latency_seconds_bucket{le=\"+Inf\"} 3"));
        assert!(text.contains("rotorstate_rotor_speed_hz 0"));
    }
}
