//! Simulator throughput: the bittanti-lovera geometry with modal blades (5 blades × 4 modes,
//! 4 sensors per blade, 1 kHz output) to a sink that discards rows, and one model derivative.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rotorstate::config::Config;
use rotorstate::sim::{Input, NullSink, Simulation};

const CONFIG: &str = include_str!("bittanti-modal.toml");

fn setup(overrides: &[String]) -> rotorstate::config::Setup {
    Config::from_toml_with_overrides(CONFIG, overrides)
        .expect("bench configuration")
        .check()
        .expect("bench configuration checks")
}

fn simulate(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulate_1s_at_1kHz");
    group.sample_size(20);
    for (modes, mu) in [(1, 0.0), (4, 0.0), (4, 0.3)] {
        let s = setup(&[
            format!("blade.modes={modes}"),
            format!("flight.advance_ratio={mu}"),
            "simulation.duration=1.0".into(),
        ]);
        let mut sim = Simulation::new(&s).expect("simulation");
        group.bench_with_input(
            BenchmarkId::new(format!("5 blades, mu={mu}"), format!("{modes} modes")),
            &modes,
            |b, _| b.iter(|| sim.run(&mut NullSink, &mut |_| {}).expect("run")),
        );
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
criterion_main!(benches);
