//! One run of the paper's half car over 25 m at 1 cm and 60 km/h (2500
//! steps), by each method: the integration alone, and the full response.
//! Run with `cargo bench`; figures are per run.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use rpms_core::{HalfCar, Method, Response, Simulator};

const STEPS: usize = 2500;

fn road() -> Vec<[f64; 2]> {
    let z = |s: f64| 0.01 * (s * 1.3).sin() + 0.003 * (s * 7.7).sin() + 0.0005 * (s * 41.0).sin();
    (0..=STEPS).map(|k| {
        let s = k as f64 * 0.01;
        [z(s + 2.36), z(s)]
    }).collect()
}

fn bench_runs(c: &mut Criterion) {
    let car = HalfCar::paper();
    let dt = 0.01 / (60.0 / 3.6);
    let inputs = road();
    let mut group = c.benchmark_group("halfcar_25m_60kmh");
    for (name, method) in [("rk4", Method::Rk4), ("exact", Method::Exact)] {
        let sim = Simulator::new(&car, dt, method).unwrap();
        let mut states = Vec::with_capacity(inputs.len());
        group.bench_function(format!("{name}_states"), |b| {
            b.iter(|| sim.states_into(black_box(&inputs), &mut states).unwrap())
        });
        let mut out = Response::default();
        group.bench_function(format!("{name}_full_response"), |b| {
            b.iter(|| sim.run_into(black_box(&inputs), &mut out).unwrap())
        });
        group.bench_function(format!("{name}_setup_and_states"), |b| {
            b.iter(|| {
                Simulator::new(&car, black_box(dt), method).unwrap().states_into(&inputs, &mut states).unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_runs);
criterion_main!(benches);
