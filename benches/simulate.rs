//! One run of the paper's half car over 25 m at 1 cm and 60 km/h (2500
//! steps), by each method: the integration alone, and the full response.
//! Run with `cargo bench`; figures are per run.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;

use rpms_core::Stop;
use rpms_core::sensors::reading::read;
use rpms_core::streams::run_rng;
use rpms_core::{
    sensor_truth_with, Acquisition, Intervals, Batch, Case, Chain, Draw, HalfCar, Method, Mount, Response, SensorSpec, Simulator, Sos, GRAVITY,
};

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
            b.iter(|| sim.states_into(black_box(&inputs), &mut states, Stop::never()).unwrap())
        });
        let mut out = Response::default();
        group.bench_function(format!("{name}_full_response"), |b| {
            b.iter(|| sim.run_into(black_box(&inputs), &mut out, Stop::never()).unwrap())
        });
        group.bench_function(format!("{name}_setup_and_states"), |b| {
            b.iter(|| {
                Simulator::new(&car, black_box(dt), method).unwrap().states_into(&inputs, &mut states, Stop::never()).unwrap()
            })
        });
    }
    group.finish();
}

/// The paper's case: truth, sensor spec and chain (20 m zero-phase
/// high-pass of order 4, as scipy's butter designs it).
fn paper_case() -> (Case, SensorSpec, Chain) {
    let car = HalfCar::paper();
    let dt = 0.01 / (60.0 / 3.6);
    let inputs = road();
    let response = Simulator::new(&car, dt, Method::Rk4).unwrap().run(&inputs).unwrap();
    let n = inputs.len();
    let time: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let distance: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let under: Vec<f64> = inputs.iter().map(|y| y[0]).collect();
    let mount = Mount { offset: car.a, lateral: 0.0, standoff: 0.3, gravity: GRAVITY };
    let truth = sensor_truth_with(&car, &response, &under, mount, &time, &distance, None).unwrap();
    let fs = 2.0 * GRAVITY;
    let spec = [
        ("acc_scale_error", Draw::Uniform { low: -0.02, high: 0.02 }),
        ("acc_bias", Draw::Uniform { low: -0.04 * fs, high: 0.04 * fs }),
        ("acc_noise_sd", Draw::Fixed(0.001 * fs)),
        ("acc_full_scale", Draw::Fixed(fs)),
        ("laser_scale_error", Draw::Uniform { low: -0.03, high: 0.03 }),
    ]
    .into_iter()
    .try_fold(SensorSpec::default(), |s, (name, d)| s.with(name, d))
    .unwrap();
    // scipy.signal.butter(4, 1/20, 'highpass', fs=100, output='sos')
    let highpass = Sos::new("highpass", vec![
        [0.9959037221384247, -1.9918074442768494, 0.9959037221384247, 1.0, -1.9942020618642575, 0.9942119028974503],
        [1.0, -2.0, 1.0, 1.0, -1.997588562550215, 0.9975984202951876],
    ]).unwrap();
    let chain = Chain::new(GRAVITY, 0.01, 20.0, 2, highpass, None, 2000);
    let reference = chain.finish(&under, &time, &distance).unwrap();
    (Case { truth, reference }, spec, chain)
}

/// One measurement on its own: draw the sensors, read them, measure.
fn bench_measurement(c: &mut Criterion) {
    let (case, spec, chain) = paper_case();
    let mut run = 0u64;
    c.bench_function("measurement_25m_60kmh/draw_read_measure", |b| {
        b.iter(|| {
            run += 1;
            let mut rng = run_rng(0, run);
            let sensors = spec.draw(&mut rng);
            chain.measure(&read(black_box(&case.truth), &sensors, &mut rng)).unwrap()
        })
    });
}

/// The batch engine: 4096 complete runs (draw, read, measure, metrics) per
/// iteration, as a study calls it (one chunk of
/// `rpms.study.defaults.DEFAULT_CHUNK_SIZE` runs), on 1 and 2 threads;
/// criterion reports runs per second. Also with the accelerometer's noise
/// off, which leaves the measuring chain's share of the work.
fn bench_batch(c: &mut Criterion) {
    let (case, spec, chain) = paper_case();
    let noiseless = spec.clone().with("acc_noise_sd", Draw::Fixed(0.0)).unwrap();
    let runs = 4096;
    let with_standard = Batch::new(vec![case.clone()], spec.clone(), chain.clone(), runs, 0).unwrap().with_standard_metrics(true).unwrap();
    for (name, spec) in [("batch_paper_25m_60kmh", spec), ("batch_paper_25m_60kmh_noiseless", noiseless)] {
        let batch = Batch::new(vec![case.clone()], spec, chain.clone(), runs, 0).unwrap();
        let mut group = c.benchmark_group(name);
        group.throughput(Throughput::Elements(runs));
        group.sample_size(20);
        for threads in [1, 2] {
            group.bench_function(format!("{threads}_threads"), |b| b.iter(|| batch.run_range(0, runs, threads, Stop::never()).unwrap()));
        }
        group.finish();
    }
    // The same runs with the standard metrics (IRI filter and the
    // certification correlation's lag search of +-0.5 m) on.
    let batch = with_standard;
    let mut group = c.benchmark_group("batch_paper_standard_metrics");
    group.throughput(Throughput::Elements(runs));
    group.sample_size(20);
    for threads in [1, 2] {
        group.bench_function(format!("{threads}_threads"), |b| b.iter(|| batch.run_range(0, runs, threads, Stop::never()).unwrap()));
    }
    group.finish();
}

/// IRI of 1 km of profile at 1 cm (100,001 samples), the golden car's loop.
fn bench_iri(c: &mut Criterion) {
    let y: Vec<f64> = (0..100_001).map(|k| {
        let s = k as f64 * 0.01;
        0.004 * (1.3 * s).sin() + 0.002 * (0.27 * s).cos() + 0.0005 * (9.1 * s).sin()
    }).collect();
    let mut group = c.benchmark_group("iri_1km_1cm");
    group.throughput(Throughput::Elements(y.len() as u64));
    group.bench_function("whole_and_100m_segments", |b| {
        b.iter(|| rpms_core::metrics::iri::iri(black_box(&y), 0.01, Some(10_000)).unwrap())
    });
    group.finish();
}

/// The paper's case measured with datasheet sensors: a MEMS-class
/// accelerometer at 10 kHz (noise density 25 ug/sqrt(Hz), bias instability
/// 10 ug, rate random walk, drift, misalignment, 4th-order anti-alias at
/// 2 kHz, 16-bit ADC over +-2 g), a point laser at 10 kHz (1 mm spot on a
/// textured surface, 1 % drop-outs in 5 mm bursts, a 10 mm spike per 5 m,
/// 50 us latency, 20 um noise) and a 1000-pulse encoder; 25 m at 60 km/h.
/// Figures of the order of such parts, for speed only (the presets carry
/// the cited ones).
fn datasheet_case() -> (Case, SensorSpec, Chain) {
    let (mut case, paper, chain) = paper_case();
    let ug = 9.80665e-6;
    let texture: Vec<f64> = (0..2000).map(|k| {
        let x = k as f64 * 1e-4;
        0.4e-3 * (2.0 * std::f64::consts::PI * x / 0.013).sin() + 0.2e-3 * (2.0 * std::f64::consts::PI * x / 0.0041).cos()
    }).collect();
    case.truth.texture = Some(rpms_core::Texture::new(1e-4, texture).unwrap());
    let spec = [
        ("acc_noise_density", Draw::Fixed(25.0 * ug)),
        ("acc_bias_instability", Draw::Fixed(10.0 * ug)),
        ("acc_rate_random_walk", Draw::Fixed(2.0 * ug)),
        ("acc_bias_drift_rate", Draw::Uniform { low: -1e-4, high: 1e-4 }),
        ("acc_pitch_misalignment", Draw::Uniform { low: -0.005, high: 0.005 }),
        ("acc_sample_rate_hz", Draw::Fixed(10_000.0)),
        ("acc_antialias_order", Draw::Fixed(4.0)),
        ("acc_antialias_hz", Draw::Fixed(2_000.0)),
        ("acc_adc_bits", Draw::Fixed(16.0)),
        ("laser_sample_rate_hz", Draw::Fixed(10_000.0)),
        ("laser_noise_sd", Draw::Fixed(20e-6)),
        ("laser_spot_m", Draw::Fixed(1e-3)),
        ("laser_dropout_probability", Draw::Fixed(0.01)),
        ("laser_dropout_length_m", Draw::Fixed(0.005)),
        ("laser_spike_rate_per_m", Draw::Fixed(0.2)),
        ("laser_spike_depth_m", Draw::Fixed(0.01)),
        ("laser_spike_width_m", Draw::Fixed(0.005)),
        ("laser_latency_s", Draw::Uniform { low: 0.0, high: 50e-6 }),
        ("encoder_pulses_per_rev", Draw::Fixed(1000.0)),
    ]
    .into_iter()
    .try_fold(paper, |s, (name, d)| s.with(name, d))
    .unwrap();
    (case, spec, chain)
}

/// The datasheet chain: the acquisition of one run alone, and the batch
/// engine's whole pipeline (acquisition, robust chain, metrics) over 64
/// runs per iteration on 1 and 2 threads; criterion reports raw sensor
/// samples (both sensors) per second.
fn bench_datasheet(c: &mut Criterion) {
    let (case, spec, chain) = datasheet_case();
    let acq = Acquisition::new(&case.truth, &spec, chain.dx).unwrap();
    let per_run = acq.raw_samples() as u64;
    let mut group = c.benchmark_group("datasheet_chain");
    group.throughput(Throughput::Elements(per_run));
    let mut out = Intervals::default();
    let mut run = 0u64;
    group.bench_function("acquisition_one_run", |b| {
        b.iter(|| {
            run += 1;
            let mut rng = run_rng(0, run);
            let sensors = spec.draw(&mut rng);
            acq.read(&sensors, &mut rng, &mut out, None).unwrap()
        })
    });
    let runs = 64;
    let batch = Batch::new(vec![case], spec, chain, runs, 0).unwrap();
    group.throughput(Throughput::Elements(runs * per_run));
    group.sample_size(20);
    for threads in [1, 2] {
        group.bench_function(format!("batch_{threads}_threads"), |b| b.iter(|| batch.run_range(0, runs, threads, Stop::never()).unwrap()));
    }
    group.finish();
}


/// The smoother's forward and backward passes alone ([`Gains::smooth_lanes`])
/// over 2501 samples of 8 records side by side: a 12-state model shaped like
/// the half car's (four coupled oscillators, two first-order roads, and a
/// bias, a drift and an offset without process noise, so its gains never
/// settle and each sample has its own pair, as on the study's path), and
/// three rows measured at every sample (an accelerometer, a laser, a gyro).
/// Criterion reports samples per second per record.
fn bench_smoother(c: &mut Criterion) {
    use rpms_core::chain::smoother::{Gains, StateModel};
    use rpms_core::nalgebra::DMatrix;
    let n = 12;
    let mut f0 = DMatrix::<f64>::zeros(n, n);
    for i in 0..4 {
        let (w, z) = (6.0 + 9.0 * i as f64, 0.3);
        f0[(2 * i, 2 * i + 1)] = 1.0;
        f0[(2 * i + 1, 2 * i)] = -w * w;
        f0[(2 * i + 1, 2 * i + 1)] = -2.0 * z * w;
        if i > 0 {
            f0[(2 * i + 1, 2 * i - 2)] = 0.2 * w * w;
            f0[(2 * i - 1, 2 * i)] = 0.1 * w * w;
        }
        f0[(2 * i + 1, 8 + i % 2)] = 0.5 * w * w;
    }
    let mut f1 = DMatrix::<f64>::zeros(n, n);
    f1[(8, 8)] = -0.3;
    f1[(9, 9)] = -0.3;
    f1[(10, 11)] = 1.0;
    let mut q1 = DMatrix::<f64>::zeros(n, n);
    q1[(8, 8)] = 1e-6;
    q1[(9, 9)] = 1e-6;
    let mut h = DMatrix::<f64>::zeros(3, n);
    for j in 0..8 {
        h[(0, j)] = [0.0, -40.0, 0.0, 3.0, 0.0, -2.0, 0.0, 1.0][j];
    }
    h[(0, 10)] = 1.0;
    h[(1, 0)] = 1.0;
    h[(1, 8)] = -1.0;
    h[(1, 12 - 1)] = 1.0;
    h[(2, 9)] = 1.0;
    let model = StateModel {
        f0,
        f1,
        q0: DMatrix::zeros(n, n),
        q1,
        h,
        r_const: vec![1e-4, 1e-10, 1e-8],
        r_density: vec![1e-7, 0.0, 0.0],
        p0: DMatrix::identity(n, n) * 1e-4,
        measured: 3,
        output: 8,
        longitudinal: None,
    };
    for samples in [201, 2501] {
    let dt = 0.01 / (60.0 / 3.6);
    let time: Vec<f64> = (0..samples).map(|k| k as f64 * dt).collect();
    let distance: Vec<f64> = (0..samples).map(|k| k as f64 * 0.01).collect();
    let gains = Gains::new(&model, &time, &distance, &[]).unwrap();
    let y: Vec<[f64; 8]> = (0..3 * samples).map(|i| std::array::from_fn(|l| ((i * 7 + l * 13) % 17) as f64 * 1e-4)).collect();
    let mut group = c.benchmark_group("smoother_passes_2501_samples");
    group.throughput(Throughput::Elements(8 * samples as u64));
    group.bench_function(format!("8_lanes_{samples}"), |b| b.iter(|| gains.smooth_lanes::<8>(black_box(&y), &[8]).unwrap()));
    group.finish();
    }
}

criterion_group!(benches, bench_runs, bench_measurement, bench_batch, bench_iri, bench_datasheet, bench_smoother);
criterion_main!(benches);
