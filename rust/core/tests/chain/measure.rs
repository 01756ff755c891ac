//! Sensors and the measuring chain, without Python.

use rpms_core::Stop;
use rpms_core::chain::filter::{detrend, double_integrate, resample};
use rpms_core::sensors::reading::read;
use rpms_core::streams::run_rng;
use rpms_core::{Chain, Draw, Error, SensorSpec, SensorTruth, Sos, GRAVITY};

/// 2nd-order Butterworth high-pass at `fc` of the sample rate by the
/// bilinear transform (scipy: `butter(2, fc, 'highpass', fs=1, output='sos')`).
fn highpass(fc: f64) -> Sos {
    let k = (std::f64::consts::PI * fc).tan();
    let norm = 1.0 / (1.0 + std::f64::consts::SQRT_2 * k + k * k);
    let (b0, b1, b2) = (norm, -2.0 * norm, norm);
    let (a1, a2) = (2.0 * (k * k - 1.0) * norm, (1.0 - std::f64::consts::SQRT_2 * k + k * k) * norm);
    Sos::new("highpass", vec![[b0, b1, b2, 1.0, a1, a2]]).unwrap()
}

#[test]
fn zi_makes_a_constant_pass_without_transient() {
    let lp = Sos::new("lp", vec![[0.2, 0.4, 0.2, 1.0, -0.5, 0.3], [1.0, 2.0, 1.0, 1.0, -0.2, 0.1]]).unwrap();
    let dc: f64 = lp.sections().iter().map(|s| (s[0] + s[1] + s[2]) / (1.0 + s[4] + s[5])).product();
    let mut x = vec![3.0; 50];
    let zi: Vec<[f64; 2]> = lp.zi().iter().map(|z| [3.0 * z[0], 3.0 * z[1]]).collect();
    lp.filter_in_place(&mut x, Some(&zi));
    assert!(x.iter().all(|y| (y - 3.0 * dc).abs() < 1e-12), "{x:?}");
}

/// |H(e^{jw})|^2 of one biquad: the gain of a forward-backward pass.
fn zero_phase_gain(s: &[f64; 6], w: f64) -> f64 {
    use rpms_core::nalgebra::Complex;
    let z = Complex::new(0.0, -w).exp();
    let num = Complex::new(s[0], 0.0) + z * s[1] + z * z * s[2];
    let den = Complex::new(1.0, 0.0) + z * s[4] + z * z * s[5];
    (num / den).norm_sqr()
}

#[test]
fn zero_phase_highpass_removes_a_constant_and_keeps_a_short_wave_in_phase() {
    let hp = highpass(0.05);
    let n = 2000;
    let w = 0.9; // rad/sample, above the corner
    let x: Vec<f64> = (0..n).map(|k| 5.0 + (k as f64 * w).sin()).collect();
    let y = hp.filtfilt(&x, 100).unwrap();
    let gain = zero_phase_gain(&hp.sections()[0], w);
    assert!(gain > 0.9 && gain < 1.0);
    for (k, yk) in y.iter().enumerate().take(n - 200).skip(200) {
        assert!((yk - gain * (k as f64 * w).sin()).abs() < 1e-6, "{k}: {yk}");
    }
    assert!(matches!(hp.filtfilt(&x, n), Err(Error::InvalidParameter { .. })));
}

#[test]
fn double_integration_is_exact_for_linear_acceleration() {
    // Uneven sampling; a = 1.5 - 0.8 t, so from rest at the first sample
    // z(tau) = (1.5 - 0.8 t0) tau^2 / 2 - 0.8 tau^3 / 6.
    let t: Vec<f64> = (0..500).map(|k| 0.2 + 0.003 * k as f64 + 1e-4 * (k as f64).sin()).collect();
    let a: Vec<f64> = t.iter().map(|t| 1.5 - 0.8 * t).collect();
    let z = double_integrate(&a, &t);
    let t0 = t[0];
    for (k, &tk) in t.iter().enumerate() {
        let tau = tk - t0;
        let want = (1.5 - 0.8 * t0) * tau * tau / 2.0 - 0.8 * tau * tau * tau / 6.0;
        assert!((z[k] - want).abs() < 1e-12, "{k}");
    }
}

#[test]
fn detrend_removes_a_polynomial_exactly() {
    let t: Vec<f64> = (0..300).map(|k| 10.0 + 0.01 * k as f64).collect();
    let x: Vec<f64> = t.iter().map(|t| 2.0 - 3.0 * t + 0.5 * t * t).collect();
    assert!(detrend(&x, &t, 2).unwrap().iter().all(|r| r.abs() < 1e-9));
    let r1 = detrend(&x, &t, 1).unwrap();
    assert!(r1.iter().map(|r| r.abs()).fold(0.0, f64::max) > 1e-3);
}

#[test]
fn resampling_a_uniform_grid_is_the_identity() {
    let s: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
    let x: Vec<f64> = s.iter().map(|s| (7.0 * s).sin()).collect();
    let (g, y) = resample(&s, &x, 0.01);
    assert_eq!(g.len(), 100);
    for k in 0..100 {
        assert!((y[k] - x[k]).abs() < 1e-12);
    }
}

fn spec(bias: Draw, acc_scale: Draw, laser_scale: Draw) -> SensorSpec {
    SensorSpec::default()
        .with("acc_bias", bias)
        .and_then(|s| s.with("acc_scale_error", acc_scale))
        .and_then(|s| s.with("laser_scale_error", laser_scale))
        .unwrap()
}

/// `spec` with term `name` set to `draw`.
fn set(s: &SensorSpec, name: &str, draw: Draw) -> SensorSpec {
    s.clone().with(name, draw).unwrap()
}

/// A chain with the one-section high-pass of corner `fc` (cycles per
/// sample), whose cut-off wavelength is `dx / fc`.
fn chain(dx: f64, fc: f64, padlen: usize) -> Chain {
    Chain::new(GRAVITY, dx, dx / fc, 2, highpass(fc), None, padlen)
}

#[test]
fn draws_depend_on_seed_and_run_only_and_respect_their_limits() {
    let s = spec(Draw::Uniform { low: -0.5, high: 0.5 }, Draw::Normal { mean: 0.0, sd: 0.05, low: -0.02, high: 0.02 }, Draw::Fixed(0.01));
    s.validate().unwrap();
    let first: Vec<_> = (0..200).map(|r| s.draw(&mut run_rng(42, r)).drawn()).collect();
    let again: Vec<_> = (0..200).rev().map(|r| s.draw(&mut run_rng(42, r)).drawn()).collect();
    assert!(first.iter().zip(again.iter().rev()).all(|(a, b)| a == b));
    assert!(first.iter().all(|d| (-0.5..=0.5).contains(&d[1]) && (-0.02..=0.02).contains(&d[0]) && d[3] == 0.01));
    assert_ne!(first[0], first[1]);
    assert_ne!(s.draw(&mut run_rng(43, 0)).drawn(), first[0]);
}

#[test]
fn bad_specs_are_named() {
    let s = spec(Draw::Uniform { low: 1.0, high: -1.0 }, Draw::Fixed(0.0), Draw::Fixed(0.0));
    assert!(s.validate().unwrap_err().to_string().starts_with("acc_bias:"));
    let s = set(&spec(Draw::Fixed(0.0), Draw::Fixed(0.0), Draw::Fixed(0.0)), "laser_standoff", Draw::Fixed(0.9));
    assert!(s.validate().unwrap_err().to_string().starts_with("laser_standoff:"));
}

/// A body moving over a road, seen by perfect sensors but for a bias and an
/// unknown initial velocity: the chain returns the filtered road exactly.
#[test]
fn chain_recovers_the_road_whatever_the_bias_and_initial_velocity() {
    let n = 3000;
    let dx = 0.01;
    let v = 20.0;
    let dt = dx / v;
    let road: Vec<f64> = (0..n).map(|k| 0.01 * (k as f64 * dx * 1.1).sin() + 0.002 * (k as f64 * dx * 9.0).sin()).collect();
    // Body: linear acceleration pieces are integrated exactly, so use a
    // slow cubic position with an initial velocity of 0.03 m/s.
    let time: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let z: Vec<f64> = time.iter().map(|t| 0.03 * t + 0.01 * t * t * t).collect();
    let zdd: Vec<f64> = time.iter().map(|t| 0.06 * t).collect();
    let truth = SensorTruth {
        specific_force: zdd.iter().map(|a| a + GRAVITY).collect(),
        laser_distance: z.iter().zip(&road).map(|(z, r)| 0.3 + z - r).collect(),
        time: time.clone(),
        distance: time.iter().map(|t| t * v).collect(),
        ..SensorTruth::default()
    };
    // Cut-off at 0.005 cycles/sample: a 2 m wavelength on the 1 cm grid.
    let chain = chain(dx, 0.005, 500);
    let reference = chain.finish(&road, &truth.time, &truth.distance).unwrap();
    let s = spec(Draw::Fixed(0.4), Draw::Fixed(0.0), Draw::Fixed(0.0));
    let readings = read(&truth, &s.draw(&mut run_rng(0, 0)), &mut run_rng(0, 0));
    let measured = chain.measure(&readings).unwrap();
    let err = measured.elevation.iter().zip(&reference.elevation).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(err < 1e-9, "{err}");
    let signal = reference.elevation.iter().map(|v| v.abs()).fold(0.0, f64::max);
    assert!(signal > 1e-3);
}

/// Runs measured side by side in lanes equal, bit for bit, runs measured
/// one at a time; so results cannot depend on how runs are grouped.
#[test]
fn lane_blocks_equal_single_runs_bitwise() {
    use rpms_core::{Batch, Case};
    let (truth, road) = crate::common::two_tone_truth(1500, 15.0);
    let chain = chain(0.01, 0.001, 400);
    let reference = chain.finish(&road, &truth.time, &truth.distance).unwrap();
    let s = spec(Draw::Uniform { low: -0.5, high: 0.5 }, Draw::Uniform { low: -0.02, high: 0.02 }, Draw::Uniform { low: -0.03, high: 0.03 });
    let s = set(&s, "acc_noise_sd", Draw::Fixed(0.02));
    let batch = Batch::new(vec![Case { truth: truth.clone(), reference: reference.clone() }; 2], s, chain, 13, 5).unwrap();
    let blocks = batch.run_range(0, 26, 2, Stop::never()).unwrap();
    for r in 0..26 {
        assert_eq!(blocks[r as usize], batch.run_one(r).unwrap(), "run {r}");
    }
    assert_eq!(batch.run_range(3, 17, 1, Stop::never()).unwrap(), blocks[3..17].to_vec());
    assert!(blocks.iter().all(|r| r.metrics.correlation > 0.99));
}

/// The edge maps reproduce the padded forward-backward computation.
#[test]
fn filtfilt_edge_maps_equal_the_padded_passes() {
    let sos = Sos::new("hp", vec![highpass(0.002).sections()[0], highpass(0.01).sections()[0]]).unwrap();
    let x: Vec<f64> = (0..3000).map(|k| (k as f64 * 0.013).sin() + 0.3 * (k as f64 * 0.21).cos() + 1e-4 * k as f64).collect();
    for padlen in [0, 1, 17, 500, 2999] {
        let fast = sos.filtfilt(&x, padlen).unwrap();
        let direct = sos.filtfilt_padded(&x, padlen);
        let scale = direct.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let err = fast.iter().zip(&direct).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(err <= 1e-12 * scale, "padlen {padlen}: {err} vs {scale}");
    }
}

/// The batch engine's fused kernel against the chain run step by step
/// (read, then `Chain::measure`, then `compare`), on settings that take each
/// of its paths: plain, quantised readings with saturation and a clipped
/// laser, an encoder scale error (resampled grid), sensor bandwidth, a
/// low-pass, three sections, detrending of degree 1.
#[test]
fn fused_kernel_equals_the_chain_step_by_step() {
    use rpms_core::compare;
    use rpms_core::{Batch, Case};
    let n = 1800;
    let dt = 0.01 / 12.0;
    let time: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let distance: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let road: Vec<f64> = distance.iter().map(|s| 0.01 * (1.3 * s).sin() + 0.003 * (7.1 * s).cos()).collect();
    let z: Vec<f64> = time.iter().map(|t| 0.004 * (6.0 * t).sin()).collect();
    let truth = SensorTruth {
        specific_force: time.iter().map(|t| -0.144 * (6.0 * t).sin() + 9.0 * (60.0 * t).sin().max(0.0).powi(8) + GRAVITY).collect(),
        laser_distance: z.iter().zip(&road).map(|(z, r)| 0.3 + z - r).collect(),
        time: time.clone(),
        distance: distance.clone(),
        ..SensorTruth::default()
    };
    let base = chain(0.01, 0.002, 300);
    let three = Sos::new("hp", vec![highpass(0.002).sections()[0], highpass(0.004).sections()[0], highpass(0.001).sections()[0]]).unwrap();
    let noisy = spec(Draw::Uniform { low: -0.3, high: 0.3 }, Draw::Uniform { low: -0.02, high: 0.02 }, Draw::Uniform { low: -0.03, high: 0.03 });
    let noisy = set(&set(&noisy, "acc_noise_sd", Draw::Uniform { low: 0.0, high: 0.05 }), "laser_noise_sd", Draw::Fixed(2e-4));
    let mut rough = noisy.clone();
    for (name, v) in [("acc_resolution", 0.004), ("laser_resolution", 1e-4), ("acc_full_scale", 1.4 * GRAVITY), ("laser_range_max", 0.31)] {
        rough = set(&rough, name, Draw::Fixed(v));
    }
    let stretched = set(&noisy, "encoder_scale_error", Draw::Uniform { low: -0.01, high: 0.01 });
    let stretched = set(&stretched, "acc_bandwidth_hz", Draw::Fixed(40.0));
    let mut filtered = base.clone();
    filtered.lowpass = Some(Sos::new("lp", vec![[0.2, 0.4, 0.2, 1.0, -0.3, 0.1]]).unwrap());
    filtered.highpass = three;
    filtered.detrend_degree = 1;
    let mut clipped = 0;
    for (s, chain) in [(noisy.clone(), base.clone()), (rough, base.clone()), (stretched, base.clone()), (noisy, filtered)] {
        let reference = chain.finish(&road, &time, &distance).unwrap();
        let case = Case { truth: truth.clone(), reference: reference.clone() };
        let batch = Batch::new(vec![case], s.clone(), chain.clone(), 11, 9).unwrap();
        for r in batch.run_range(0, 11, 2, Stop::never()).unwrap() {
            let mut rng = run_rng(9, r.run);
            let sensors = s.draw(&mut rng);
            let readings = read(&truth, &sensors, &mut rng);
            let m = compare(&chain.measure(&readings).unwrap(), &reference).unwrap();
            assert_eq!(r.drawn, sensors.drawn());
            assert_eq!((r.acc_saturated as usize, r.laser_out_of_range as usize), (readings.acc_saturated, readings.laser_out_of_range));
            clipped += readings.acc_saturated + readings.laser_out_of_range;
            let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
            assert!(rel(r.metrics.rms_error, m.rms_error) < 1e-10, "{:?} vs {:?}", r.metrics, m);
            assert!(rel(r.metrics.max_error, m.max_error) < 1e-10, "{:?} vs {:?}", r.metrics, m);
            assert!((r.metrics.correlation - m.correlation).abs() < 1e-12, "{:?} vs {:?}", r.metrics, m);
            assert_eq!(r.metrics.reference_rms, m.reference_rms);
        }
    }
    assert!(clipped > 0, "the rough sensors never saturated: the test lost its point");
}
