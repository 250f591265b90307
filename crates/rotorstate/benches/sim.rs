//! Simulator throughput: the bittanti-lovera geometry with modal blades (5 blades × 4 modes,
//! 4 sensors per blade, 1 kHz output) to a sink that discards rows (wall time), and to a sink
//! that takes the assembled rows (CPU time of the thread); and one reference model derivative.

use std::time::{Duration, Instant};

use criterion::{criterion_group, BenchmarkId, Criterion};
use rotorstate::scenario::Config;
use rotorstate::sim::{Input, NullSink, SampleSink, Simulation};

const CONFIG: &str = include_str!("bittanti-modal.toml");

fn setup(overrides: &[String]) -> rotorstate::scenario::Setup {
    Config::from_toml_with_overrides(CONFIG, overrides)
        .expect("bench configuration")
        .check()
        .expect("bench configuration checks")
}

/// CPU time of the calling thread (`/proc/thread-self/schedstat`, ns on the CPU), so that a
/// figure on the shared machine does not count the time other processes held the core; wall
/// time where that file is missing.
fn thread_cpu_time() -> Duration {
    static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .map(Duration::from_nanos)
        .unwrap_or_else(|| START.get_or_init(Instant::now).elapsed())
}

/// A sink that keeps only a checksum: rows are assembled as for a file (a [`NullSink`] tells
/// the simulator it may skip that).
struct ChecksumSink(f64);

impl SampleSink for ChecksumSink {
    fn write_row(&mut self, row: &[f64]) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        self.0 += row[row.len() - 3];
        Ok(())
    }
}

fn simulate(c: &mut Criterion) {
    let cases = [(1, 0.0), (4, 0.0), (4, 0.3)];
    let sims = || {
        cases.map(|(modes, mu)| {
            let s = setup(&[
                format!("blade.modes={modes}"),
                format!("flight.advance_ratio={mu}"),
                "simulation.duration=1.0".into(),
            ]);
            let id = BenchmarkId::new(format!("5 blades, mu={mu}"), format!("{modes} modes"));
            (id, Simulation::new(&s).expect("simulation"))
        })
    };
    // Wall time, rows discarded (the simulator skips assembling them).
    let mut group = c.benchmark_group("simulate_1s_at_1kHz");
    group.sample_size(20);
    for (id, mut sim) in sims() {
        group.bench_function(id, |b| {
            b.iter(|| sim.run(&mut NullSink, &mut |_| {}).expect("run"))
        });
    }
    group.finish();
    // Thread CPU time, rows assembled and handed to a sink in blocks.
    let mut group = c.benchmark_group("simulate_1s_at_1kHz_cpu_rows");
    group.sample_size(20);
    for (id, mut sim) in sims() {
        group.bench_function(id, |b| {
            b.iter_custom(|iters| {
                let mut sink = ChecksumSink(0.0);
                let start = thread_cpu_time();
                for _ in 0..iters {
                    sim.run(&mut sink, &mut |_| {}).expect("run");
                }
                let spent = thread_cpu_time() - start;
                std::hint::black_box(sink.0);
                spent
            })
        });
    }
    group.finish();
}

fn derivative(c: &mut Criterion) {
    let s = setup(&["flight.advance_ratio=0.3".into()]);
    let sim = Simulation::new(&s).expect("simulation");
    let model = sim.model();
    let x = sim.start().to_vec();
    let mut dx = vec![0.0; x.len()];
    let mut misc = model.misc();
    let input = Input {
        pitch: vec![0.14; 5],
        inflow: 0.05,
    };
    c.bench_function("derivative 5 blades x 4 modes", |b| {
        b.iter(|| {
            model.derivative(std::hint::black_box(0.123), &x, &input, &mut misc, &mut dx);
            std::hint::black_box(&dx);
        })
    });
}

criterion_group!(benches, simulate, derivative);

/// With `ROTORSTATE_SIM_SECONDS=T` set, no criterion run: simulate `T` s of the 5 × 4 hover
/// case once to a [`NullSink`] and print the rate, in wall and in thread CPU time — a fixed
/// amount of work to repeat and compare (`peers/simulate_scipy.py` runs it). `ROTORSTATE_SIM_MU`
/// sets the advance ratio (default 0); `ROTORSTATE_SIM_ROWS=1` has the rows assembled (a
/// checksum sink) instead of discarded.
fn fixed_work(seconds: f64) {
    let mu = std::env::var("ROTORSTATE_SIM_MU").unwrap_or_else(|_| "0".into());
    let s = setup(&[
        format!("flight.advance_ratio={mu}"),
        format!("simulation.duration={seconds}"),
    ]);
    let mut sim = Simulation::new(&s).expect("simulation");
    let rows = std::env::var("ROTORSTATE_SIM_ROWS").is_ok_and(|v| v == "1");
    let mut checksum = ChecksumSink(0.0);
    let sink: &mut dyn SampleSink = if rows { &mut checksum } else { &mut NullSink };
    let (wall, cpu) = (Instant::now(), thread_cpu_time());
    sim.run(sink, &mut |_| {}).expect("run");
    let (wall, cpu) = (wall.elapsed(), thread_cpu_time() - cpu);
    std::hint::black_box(checksum.0);
    println!(
        "{seconds} s simulated (mu = {mu}, rows {}): {:.6} s wall, {:.6} s CPU = {:.0}x real time per CPU second, {:.0} ns per sample",
        if rows { "assembled" } else { "discarded" },
        wall.as_secs_f64(),
        cpu.as_secs_f64(),
        seconds / cpu.as_secs_f64(),
        1e9 * cpu.as_secs_f64() / (seconds * 1000.0)
    );
}

fn main() {
    if let Some(t) = std::env::var("ROTORSTATE_SIM_SECONDS")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        fixed_work(t);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
