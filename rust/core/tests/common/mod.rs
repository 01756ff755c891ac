//! What several stages' tests drive: the paper's half car over a road with
//! its chain, and a rolling body over a two-tone road.

#![allow(dead_code)] // each test crate uses its own part

use rpms_core::{sensor_truth_with, Case, Chain, Draw, HalfCar, Method, Mount, SensorSpec, SensorTruth, Simulator, Sos, GRAVITY};

/// The paper's half car at 60 km/h over `inputs` (road under the front and
/// the rear wheel, one row every 1 cm), its sensor truth, and the paper's
/// chain (20 m zero-phase high-pass of order 4, as scipy's butter designs
/// it; the record check with `cutoff` m) with the reference it gives.
pub fn paper_case(inputs: &[[f64; 2]], cutoff: f64) -> (Case, Chain) {
    let car = HalfCar::paper();
    let (dx, v) = (0.01, 60.0 / 3.6);
    let dt = dx / v;
    let response = Simulator::new(&car, dt, Method::Rk4).unwrap().run(inputs).unwrap();
    let n = inputs.len();
    let time: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let distance: Vec<f64> = (0..n).map(|k| k as f64 * dx).collect();
    let under: Vec<f64> = inputs.iter().map(|y| y[0]).collect();
    let mount = Mount { offset: car.a, lateral: 0.0, standoff: 0.3, gravity: GRAVITY };
    let truth = sensor_truth_with(&car, &response, &under, mount, &time, &distance, None).unwrap();
    // scipy.signal.butter(4, 1/20, 'highpass', fs=100, output='sos')
    let highpass = Sos::new("highpass", vec![
        [0.9959037221384247, -1.9918074442768494, 0.9959037221384247, 1.0, -1.9942020618642575, 0.9942119028974503],
        [1.0, -2.0, 1.0, 1.0, -1.997588562550215, 0.9975984202951876],
    ]).unwrap();
    let chain = Chain::new(GRAVITY, dx, cutoff, 2, highpass, None, 2000);
    let reference = chain.finish(&under, &time, &distance).unwrap();
    (Case { truth, reference }, chain)
}

/// `n` samples at `speed` m/s on a 0.01 m grid: a body rolling at 6 rad/s
/// (4 mm) over a two-tone road; the truth and the road.
pub fn two_tone_truth(n: usize, speed: f64) -> (SensorTruth, Vec<f64>) {
    let dt = 0.01 / speed;
    let time: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let distance: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let road: Vec<f64> = distance.iter().map(|s| 0.01 * (1.3 * s).sin() + 0.003 * (7.1 * s).cos()).collect();
    let z: Vec<f64> = time.iter().map(|t| 0.004 * (6.0 * t).sin()).collect();
    let truth = SensorTruth {
        specific_force: time.iter().map(|t| -0.144 * (6.0 * t).sin() + GRAVITY).collect(),
        laser_distance: z.iter().zip(&road).map(|(z, r)| 0.3 + z - r).collect(),
        time,
        distance,
        ..SensorTruth::default()
    };
    (truth, road)
}

/// Table 2 of the paper as a spec: scale errors and biases drawn
/// uniformly within their limits, fixed noise levels, the laser's 10 um step.
pub fn paper_spec() -> SensorSpec {
    let fs = 2.0 * GRAVITY;
    [
        ("acc_scale_error", Draw::Uniform { low: -0.02, high: 0.02 }),
        ("acc_bias", Draw::Uniform { low: -0.04 * fs, high: 0.04 * fs }),
        ("acc_noise_sd", Draw::Fixed(0.001 * fs)),
        ("laser_scale_error", Draw::Uniform { low: -0.03, high: 0.03 }),
        ("laser_noise_sd", Draw::Fixed(5e-5)),
        ("laser_resolution", Draw::Fixed(1e-5)),
    ]
    .into_iter()
    .fold(SensorSpec::default(), |s, (n, d)| s.with(n, d).unwrap())
}
