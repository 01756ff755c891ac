//! Calibration against independent answers: the spread of the estimates
//! over many devices against the uncertainty the checks predict, the
//! corrections as every reading path applies them, the bounce test's IRI
//! against the IRI of the residual it must leave, and bad input.

use rpms_core::Stop;
use rpms_core::streams::calibration_rng;
use rpms_core::protocols::calibration::{BlockCheck, BounceCheck, Calibration, CalibrationReport, EncoderCheck, FlipCheck};
use rpms_core::sensors::reading::read;
use rpms_core::streams::run_rng;
use rpms_core::sensors::terms::Corrections;
use rpms_core::{compare, Acquisition, Batch, Case, Chain, Draw, Intervals, SensorSpec, SensorTruth, Sensors, Sos, GRAVITY};

fn spec(terms: &[(&str, Draw)]) -> SensorSpec {
    terms.iter().fold(SensorSpec::default(), |s, &(name, d)| s.with(name, d).unwrap())
}

fn device(terms: &[(&str, f64)]) -> Sensors {
    let draws: Vec<(&str, Draw)> = terms.iter().map(|&(n, v)| (n, Draw::Fixed(v))).collect();
    spec(&draws).draw(&mut run_rng(0, 0))
}

/// Mean and standard deviation of `x`.
fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (m, (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0)).sqrt())
}

/// An estimate and its predicted sd, picked from a report.
type Pick = fn(&CalibrationReport) -> (f64, f64);

/// Over `n` calibrations of `sensors`, the errors `estimate - planted` of
/// each `(estimate, sd, planted)` picked from the report: their spread
/// agrees with the mean predicted sd within 10 % and their mean is within 3
/// sd / sqrt(n) of 0.
fn assert_predicted_spread(cal: &Calibration, sensors: &Sensors, pick: &[(&str, Pick, f64)]) {
    let n = 1000;
    let reports: Vec<_> = (0..n).map(|k| cal.calibrate(sensors, &mut calibration_rng(5, k), Stop::never()).unwrap().report).collect();
    for (name, get, planted) in pick {
        let errors: Vec<f64> = reports.iter().map(|r| get(r).0 - planted).collect();
        let predicted = reports.iter().map(|r| get(r).1).sum::<f64>() / n as f64;
        let (mean, sd) = mean_sd(&errors);
        assert!(predicted > 0.0, "{name}: no uncertainty predicted");
        assert!((sd / predicted - 1.0).abs() < 0.10, "{name}: observed sd {sd} vs predicted {predicted}");
        assert!(mean.abs() < 3.0 * sd / (n as f64).sqrt(), "{name}: mean error {mean} with sd {sd}");
    }
}

#[test]
fn block_check_recovers_the_laser_within_its_predicted_uncertainty() {
    let cal = Calibration { laser: Some(BlockCheck::default()), ..Calibration::default() };
    let s = device(&[("laser_scale_error", 0.021), ("laser_noise_sd", 5e-5)]);
    assert_predicted_spread(
        &cal,
        &s,
        &[("laser_scale", |r| (r.laser_scale, r.laser_scale_sd), 0.021), ("laser_offset", |r| (r.laser_offset, r.laser_offset_sd), 0.0)],
    );
    // Tolerance alone (no noise): still as predicted.
    let wide = Calibration { laser: Some(BlockCheck { tolerance_m: 2e-4, ..BlockCheck::default() }), ..Calibration::default() };
    assert_predicted_spread(&wide, &device(&[("laser_scale_error", -0.03)]), &[("laser_scale", |r| (r.laser_scale, r.laser_scale_sd), -0.03)]);
}

#[test]
fn flip_recovers_the_accelerometer_within_its_predicted_uncertainty() {
    let cal = Calibration { accelerometer: Some(FlipCheck::default()), ..Calibration::default() };
    // The paper's accelerometer: 0.1 % of a 2 g full scale per sample.
    let s = device(&[("acc_scale_error", 0.013), ("acc_bias", -0.42), ("acc_noise_sd", 0.001 * 2.0 * GRAVITY)]);
    assert_predicted_spread(
        &cal,
        &s,
        &[("acc_scale", |r| (r.acc_scale, r.acc_scale_sd), 0.013), ("acc_bias", |r| (r.acc_bias, r.acc_bias_sd), -0.42)],
    );
}

#[test]
fn encoder_check_recovers_the_scale_within_its_predicted_uncertainty() {
    let cal = Calibration { encoder: Some(EncoderCheck::default()), ..Calibration::default() };
    assert_predicted_spread(&cal, &device(&[("encoder_scale_error", 0.004)]), &[("encoder_scale", |r| (r.encoder_scale, r.encoder_scale_sd), 0.004)]);
    // Whole pulses of about 19 mm counted between the marks (the length's
    // tolerance spans several pulses: the prediction averages over where
    // it falls within one).
    let pulses = device(&[("encoder_scale_error", -0.002), ("encoder_pulses_per_rev", 100.0)]);
    let cal = Calibration { encoder: Some(EncoderCheck { distance_m: 10.0, tolerance_m: 0.05 }), ..Calibration::default() };
    assert_predicted_spread(&cal, &pulses, &[("encoder_scale", |r| (r.encoder_scale, r.encoder_scale_sd), -0.002)]);
}

#[test]
fn calibrated_device_carries_the_inverse_of_its_estimates() {
    let s = device(&[("acc_scale_error", 0.02), ("acc_bias", 0.3), ("laser_scale_error", -0.025), ("encoder_scale_error", 0.01)]);
    let out = Calibration::operator().calibrate(&s, &mut calibration_rng(1, 2), Stop::never()).unwrap();
    let (c, r) = (out.sensors.corrections, out.report);
    assert_eq!(c.acc_gain, 1.0 / (1.0 + r.acc_scale));
    assert_eq!(c.acc_offset, r.acc_bias);
    assert_eq!(c.laser_gain, 1.0 / (1.0 + r.laser_scale));
    assert_eq!(c.laser_offset, r.laser_offset);
    assert_eq!(c.distance_gain, 1.0 / (1.0 + r.encoder_scale));
    // The sensors themselves are untouched; the corrected gains are near 1.
    assert_eq!(Sensors { corrections: Corrections::default(), ..out.sensors }, s);
    assert!(((1.0 + 0.02) * c.acc_gain - 1.0).abs() < 1e-3);
    assert!(((1.0 - 0.025) * c.laser_gain - 1.0).abs() < 1e-3);
    assert!(((1.0 + 0.01) * c.distance_gain - 1.0).abs() < 1e-3);
    assert!(r.bounce_passed, "{r:?}");
    // No checks: identity corrections and an empty report.
    let none = Calibration::default().calibrate(&s, &mut calibration_rng(1, 2), Stop::never()).unwrap();
    assert_eq!(none.sensors, s);
    assert!(none.report.bounce_passed && none.report.laser_scale == 0.0 && none.report.bounce_iri_m_per_km == 0.0);
}

#[test]
fn a_check_draws_the_same_whichever_others_run() {
    let s = device(&[("acc_scale_error", 0.02), ("acc_noise_sd", 0.02), ("laser_scale_error", -0.025), ("laser_noise_sd", 1e-4)]);
    let alone = Calibration { accelerometer: Some(FlipCheck::default()), ..Calibration::default() };
    let a = alone.calibrate(&s, &mut calibration_rng(3, 9), Stop::never()).unwrap().report;
    let b = Calibration::operator().calibrate(&s, &mut calibration_rng(3, 9), Stop::never()).unwrap().report;
    assert_eq!((a.acc_scale, a.acc_bias), (b.acc_scale, b.acc_bias));
}

/// The bounce test's IRI is that of the residual `-(e_laser - e_acc) z(t)`
/// it must leave (detrended as the test detrends), and the limit splits
/// devices at the mismatch where that IRI reaches it.
#[test]
fn bounce_test_passes_a_perfect_device_and_fails_a_mismatched_one() {
    use rpms_core::chain::filter::detrend;
    let check = BounceCheck::default();
    let only = Calibration { bounce: Some(check.clone()), ..Calibration::default() };
    let perfect = only.calibrate(&device(&[]), &mut calibration_rng(0, 0), Stop::never()).unwrap().report;
    assert!(perfect.bounce_passed && perfect.bounce_iri_m_per_km < 0.01 * check.limit_m_per_km, "{perfect:?}");
    let truth = check.truth(0.3).unwrap();
    let residual = |mismatch: f64| -> f64 {
        let z: Vec<f64> = truth.laser_distance.iter().map(|h| -mismatch * (h - 0.3)).collect();
        rpms_core::metrics::iri::iri(&detrend(&z, &truth.time, 2).unwrap(), check.dx_m, None).unwrap().total
    };
    let per_unit = residual(1.0);
    let threshold = check.limit_m_per_km / per_unit;
    assert!((0.01..0.1).contains(&threshold), "a bounce of 10 mm fails at a mismatch of {threshold}");
    for (laser, acc) in [(0.15, 0.0), (0.5 * threshold, 0.0), (2.0 * threshold, 0.0), (0.03, 0.03), (0.0, -2.0 * threshold)] {
        let s = device(&[("laser_scale_error", laser), ("acc_scale_error", acc)]);
        let r = only.calibrate(&s, &mut calibration_rng(0, 0), Stop::never()).unwrap().report;
        let expected = residual(laser - acc);
        assert!((r.bounce_iri_m_per_km - expected).abs() <= 0.01 * expected + 5e-4, "{laser}, {acc}: {r:?} vs {expected}");
        assert_eq!(r.bounce_passed, expected <= check.limit_m_per_km, "{laser}, {acc}: {r:?}");
    }
    // Calibrated first, a 15 % laser passes.
    let s = device(&[("laser_scale_error", 0.15)]);
    let both = Calibration { laser: Some(BlockCheck::default()), ..only.clone() };
    assert!(both.calibrate(&s, &mut calibration_rng(0, 0), Stop::never()).unwrap().report.bounce_passed);
}

/// The standalone tests draw exactly what calibration draws for the same
/// `(seed, run)`: the bounce test's IRI is the calibration's bit for bit,
/// and the block test's means are the readings the estimate fits.
#[test]
fn standalone_tests_are_the_calibration_checks() {
    let spec = spec(&[("acc_scale_error", Draw::Uniform { low: -0.03, high: 0.03 }), ("laser_scale_error", Draw::Uniform { low: -0.03, high: 0.03 }), ("laser_noise_sd", Draw::Fixed(1e-4))]);
    for (seed, run) in [(0, 0), (3, 7), (11, 2)] {
        let device = spec.draw(&mut run_rng(seed, run));
        let bounce = BounceCheck::default();
        let only = Calibration { bounce: Some(bounce.clone()), ..Calibration::default() };
        let r = only.calibrate(&device, &mut calibration_rng(seed, run), Stop::never()).unwrap().report;
        let record = bounce.test(&device, seed, run, Stop::never()).unwrap();
        assert_eq!(record.iri_m_per_km.to_bits(), r.bounce_iri_m_per_km.to_bits());
        assert_eq!(record.passed, r.bounce_passed);
        assert_eq!(record.distance_m.len(), record.elevation_m.len());
        assert!((record.body_motion_m - 2.0 * bounce.amplitude_m).abs() < 1e-6, "{}", record.body_motion_m);

        let block = BlockCheck::default();
        let readings = block.test(&device, seed, run, Stop::never()).unwrap();
        let cal = Calibration { laser: Some(block.clone()), ..Calibration::default() };
        let est = cal.calibrate(&device, &mut calibration_rng(seed, run), Stop::never()).unwrap().report;
        // The line through the means is the estimate's, bit for bit.
        let x: Vec<f64> = block.heights_m.iter().map(|h| device.laser.standoff - h).collect();
        let k = x.len() as f64;
        let (mx, my) = (x.iter().sum::<f64>() / k, readings.iter().map(|r| r.mean_m).sum::<f64>() / k);
        let sxx: f64 = x.iter().map(|v| (v - mx) * (v - mx)).sum();
        let sxy: f64 = x.iter().zip(&readings).map(|(a, r)| (a - mx) * (r.mean_m - my)).sum();
        assert_eq!((sxy / sxx - 1.0).to_bits(), est.laser_scale.to_bits());
        for r in &readings {
            assert!((r.sd_m - 1e-4).abs() < 0.25e-4, "{r:?}");
        }
    }
}

fn error_of(cal: Calibration) -> String {
    cal.calibrate(&device(&[]), &mut calibration_rng(0, 0), Stop::never()).unwrap_err().to_string()
}

#[test]
fn bad_checks_are_refused_by_name() {
    let block = |b: BlockCheck| Calibration { laser: Some(b), ..Calibration::default() };
    assert!(error_of(block(BlockCheck { tolerance_m: -1e-4, ..BlockCheck::default() })).starts_with("calibration.laser.tolerance_m:"));
    assert!(error_of(block(BlockCheck { heights_m: vec![], ..BlockCheck::default() })).starts_with("calibration.laser.heights_m:"));
    assert!(error_of(block(BlockCheck { heights_m: vec![0.01, 0.01], ..BlockCheck::default() })).starts_with("calibration.laser.heights_m:"));
    assert!(error_of(block(BlockCheck { heights_m: vec![0.0, f64::NAN], ..BlockCheck::default() })).starts_with("calibration.laser.heights_m:"));
    assert!(error_of(block(BlockCheck { heights_m: vec![0.0, 0.25], ..BlockCheck::default() })).starts_with("calibration.laser.heights_m:"));
    assert!(error_of(block(BlockCheck { readings: 0, ..BlockCheck::default() })).starts_with("calibration.laser.readings:"));
    let enc = |e: EncoderCheck| Calibration { encoder: Some(e), ..Calibration::default() };
    assert!(error_of(enc(EncoderCheck { distance_m: 0.0, ..EncoderCheck::default() })).starts_with("calibration.encoder.distance_m:"));
    assert!(error_of(enc(EncoderCheck { tolerance_m: f64::NAN, ..EncoderCheck::default() })).starts_with("calibration.encoder.tolerance_m:"));
    let flip = Calibration { accelerometer: Some(FlipCheck { samples: 0 }), ..Calibration::default() };
    assert!(error_of(flip).starts_with("calibration.accelerometer.samples:"));
    let bounce = |b: BounceCheck| Calibration { bounce: Some(b), ..Calibration::default() };
    assert!(error_of(bounce(BounceCheck { speed_kmh: -5.0, ..BounceCheck::default() })).starts_with("calibration.bounce.speed_kmh:"));
    assert!(error_of(bounce(BounceCheck { limit_m_per_km: f64::NAN, ..BounceCheck::default() })).starts_with("calibration.bounce.limit_m_per_km:"));
    // Figures no operator's check could have: each refused by its key.
    assert!(error_of(block(BlockCheck { tolerance_m: 1.0, ..BlockCheck::default() })).starts_with("calibration.laser.tolerance_m:"));
    let tenth = BlockCheck { tolerance_m: 0.1 * 0.25 * 0.0254, ..BlockCheck::default() };
    assert!(block(tenth).validate().is_ok(), "a tenth of the smallest step is accepted");
    assert!(error_of(enc(EncoderCheck { tolerance_m: 5.0, ..EncoderCheck::default() })).starts_with("calibration.encoder.tolerance_m:"));
    assert!(error_of(bounce(BounceCheck { amplitude_m: 0.5, ..BounceCheck::default() })).starts_with("calibration.bounce.amplitude_m:"));
    assert!(error_of(bounce(BounceCheck { frequency_hz: 500.0, ..BounceCheck::default() })).starts_with("calibration.bounce.frequency_hz:"));
    let short = error_of(bounce(BounceCheck { length_m: 5.0, ..BounceCheck::default() }));
    assert!(short.starts_with("calibration.bounce.length_m:") && short.contains("11 m"), "{short}");
    assert!(bounce(BounceCheck { length_m: 11.05, ..BounceCheck::default() }).validate().is_ok());
    // A bounce that takes the laser out of its range would score the clipping.
    let laser = device(&[("laser_range_min", 0.25), ("laser_range_max", 0.31), ("laser_standoff", 0.3)]).laser;
    let far = BounceCheck { amplitude_m: 0.01, ..BounceCheck::default() };
    assert!(far.fits(&laser).unwrap_err().to_string().starts_with("calibration.bounce.amplitude_m:"));
    assert!(BounceCheck { amplitude_m: 0.005, ..far }.fits(&laser).is_ok());
}

/// A truth at 12 m/s on a 0.01 m grid: a rolling body over a two-tone road.
fn road_truth() -> (SensorTruth, Vec<f64>) {
    crate::common::two_tone_truth(1800, 12.0)
}

/// 2nd-order Butterworth high-pass at `fc` of the sample rate.
fn highpass(fc: f64) -> Sos {
    let k = (std::f64::consts::PI * fc).tan();
    let norm = 1.0 / (1.0 + std::f64::consts::SQRT_2 * k + k * k);
    let (a1, a2) = (2.0 * (k * k - 1.0) * norm, (1.0 - std::f64::consts::SQRT_2 * k + k * k) * norm);
    Sos::new("highpass", vec![[norm, -2.0 * norm, norm, 1.0, a1, a2]]).unwrap()
}

fn paper_like() -> SensorSpec {
    spec(&[
        ("acc_scale_error", Draw::Uniform { low: -0.02, high: 0.02 }),
        ("acc_bias", Draw::Uniform { low: -0.8, high: 0.8 }),
        ("acc_noise_sd", Draw::Fixed(0.02)),
        ("laser_scale_error", Draw::Uniform { low: -0.03, high: 0.03 }),
        ("laser_noise_sd", Draw::Fixed(1e-4)),
        ("encoder_scale_error", Draw::Uniform { low: -0.01, high: 0.01 }),
    ])
}

#[test]
fn single_run_readings_are_corrected_after_the_sensor() {
    let (truth, _) = road_truth();
    let s = paper_like().draw(&mut run_rng(4, 4));
    let c = Corrections { acc_offset: 0.31, acc_gain: 0.987, laser_offset: -0.002, laser_gain: 1.021, distance_gain: 0.993 };
    let plain = read(&truth, &s, &mut run_rng(4, 5));
    let fixed = read(&truth, &Sensors { corrections: c, ..s }, &mut run_rng(4, 5));
    assert!(plain.acceleration.iter().zip(&fixed.acceleration).all(|(r, f)| ((r - 0.31) * 0.987).to_bits() == f.to_bits()));
    assert!(plain.laser.iter().zip(&fixed.laser).all(|(r, f)| ((r + 0.002) * 1.021).to_bits() == f.to_bits()));
    assert!(plain.distance.iter().zip(&fixed.distance).all(|(r, f)| (r * 0.993).to_bits() == f.to_bits()));
    // Identity corrections change nothing.
    assert_eq!(read(&truth, &Sensors { corrections: Corrections::default(), ..s }, &mut run_rng(4, 5)), plain);
}

#[test]
fn clocked_readings_are_corrected_after_the_sensor() {
    let (truth, _) = road_truth();
    let spec = spec(&[("acc_sample_rate_hz", Draw::Fixed(2000.0)), ("acc_noise_sd", Draw::Fixed(0.02)), ("laser_noise_sd", Draw::Fixed(1e-4))]);
    let acq = Acquisition::new(&truth, &spec, 0.05).unwrap();
    let s = spec.draw(&mut run_rng(0, 0));
    let c = Corrections { acc_offset: 0.31, acc_gain: 0.987, laser_offset: -0.002, laser_gain: 1.021, distance_gain: 1.0 };
    let mut raw = [rpms_core::RawReadings::default(), rpms_core::RawReadings::default()];
    for (sensors, raw) in [s, Sensors { corrections: c, ..s }].iter().zip(raw.iter_mut()) {
        acq.read(sensors, &mut run_rng(1, 1), &mut Intervals::default(), Some(raw)).unwrap();
    }
    assert!(raw[0].acceleration.iter().zip(&raw[1].acceleration).all(|(r, f)| ((r - 0.31) * 0.987).to_bits() == f.to_bits()));
    assert!(raw[0].laser.iter().zip(&raw[1].laser).all(|(r, f)| ((r + 0.002) * 1.021).to_bits() == f.to_bits()));
    // The distance correction scales the counted distance.
    let stretched = Sensors { corrections: Corrections { distance_gain: 0.99, ..Corrections::default() }, ..s };
    let mut r = rpms_core::RawReadings::default();
    acq.read(&stretched, &mut run_rng(1, 1), &mut Intervals::default(), Some(&mut r)).unwrap();
    assert!(raw[0].distance.iter().zip(&r.distance).all(|(a, b)| (a * 0.99).to_bits() == b.to_bits()));
}

/// A calibrated batch: the fused kernel equals the chain run step by step
/// on the calibrated device (drawn from the run's stream, calibrated from
/// its calibration stream), each run is bitwise itself in any block, and
/// the identity calibration leaves the batch bitwise unchanged.
#[test]
fn calibrated_batch_measures_each_run_with_its_own_corrections() {
    let (truth, road) = road_truth();
    let chain = Chain::new(GRAVITY, 0.01, 0.01 / 0.002, 2, highpass(0.002), None, 300);
    let reference = chain.finish(&road, &truth.time, &truth.distance).unwrap();
    let case = Case { truth: truth.clone(), reference: reference.clone() };
    let s = paper_like();
    let runs = 21;
    // Without the distance check the runs share one grid and go through the
    // kernel 16 lanes at a time, each lane with its own corrections; with
    // it, every device has its own grid and runs alone.
    let lanes = Calibration { encoder: None, ..Calibration::operator() };
    let fixed_encoder = s.clone().with("encoder_scale_error", Draw::Fixed(0.004)).unwrap();
    let batch = Batch::new(vec![case.clone()], fixed_encoder.clone(), chain.clone(), runs, 9).unwrap().with_calibration(lanes.clone(), Stop::never()).unwrap();
    for r in &batch.run_range(0, runs, 2, Stop::never()).unwrap() {
        let mut rng = run_rng(9, r.run);
        let sensors = lanes.calibrate(&fixed_encoder.draw(&mut rng), &mut calibration_rng(9, r.run), Stop::never()).unwrap().sensors;
        let m = compare(&chain.measure(&read(&truth, &sensors, &mut rng)).unwrap(), &reference).unwrap();
        assert!((r.metrics.rms_error - m.rms_error).abs() < 1e-10 * m.rms_error, "{:?} vs {:?}", r.metrics, m);
        assert_eq!(batch.run_one(r.run).unwrap(), *r);
    }
    let cal = Calibration::operator();
    let batch = Batch::new(vec![case.clone()], s.clone(), chain.clone(), runs, 9).unwrap().with_calibration(cal.clone(), Stop::never()).unwrap();
    let results = batch.run_range(0, runs, 2, Stop::never()).unwrap();
    for r in &results {
        let mut rng = run_rng(9, r.run);
        let drawn = s.draw(&mut rng);
        let sensors = cal.calibrate(&drawn, &mut calibration_rng(9, r.run), Stop::never()).unwrap().sensors;
        let readings = read(&truth, &sensors, &mut rng);
        let m = compare(&chain.measure(&readings).unwrap(), &reference).unwrap();
        assert_eq!(r.drawn, drawn.drawn());
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
        assert!(rel(r.metrics.rms_error, m.rms_error) < 1e-10, "{:?} vs {:?}", r.metrics, m);
        assert_eq!(batch.run_one(r.run).unwrap(), *r);
    }
    // Calibrated errors are smaller than the uncalibrated ones, run by run
    // on average.
    let plain = Batch::new(vec![case.clone()], s.clone(), chain.clone(), runs, 9).unwrap().run_range(0, runs, 2, Stop::never()).unwrap();
    let mean = |v: &[rpms_core::RunResult]| v.iter().map(|r| r.metrics.rms_error).sum::<f64>() / v.len() as f64;
    assert!(mean(&results) < 0.5 * mean(&plain), "{} vs {}", mean(&results), mean(&plain));
    // No checks: bitwise the uncalibrated batch.
    let none = Batch::new(vec![case.clone()], s.clone(), chain.clone(), runs, 9).unwrap().with_calibration(Calibration::default(), Stop::never()).unwrap();
    assert_eq!(none.run_range(0, runs, 2, Stop::never()).unwrap(), plain);
    // The general path calibrates too: a clocked spec.
    let clocked = s.clone().with("acc_sample_rate_hz", Draw::Fixed(1200.0)).unwrap();
    let general = Batch::new(vec![case.clone()], clocked.clone(), chain.clone(), 8, 9).unwrap();
    let calibrated = general.clone().with_calibration(cal, Stop::never()).unwrap();
    let (a, b) = (general.run_range(0, 8, 1, Stop::never()).unwrap(), calibrated.run_range(0, 8, 1, Stop::never()).unwrap());
    assert_eq!(a.iter().map(|r| r.drawn).collect::<Vec<_>>(), b.iter().map(|r| r.drawn).collect::<Vec<_>>());
    assert!(mean(&b) < 0.5 * mean(&a), "{} vs {}", mean(&b), mean(&a));
}
