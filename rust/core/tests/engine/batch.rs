//! The batch engine's general path (time-domain acquisition, robust chain,
//! metrics) against the fused kernel and against itself.

use rpms_core::Stop;
use rpms_core::{Batch, Case, Chain, Draw, SensorSpec};

/// The paper's half car over 25 m at 60 km/h on a three-sine road, and
/// the paper's chain.
fn paper_case() -> (Case, Chain) {
    let dx = 0.01;
    let z = |s: f64| 0.01 * (s * 1.3).sin() + 0.003 * (s * 7.7).sin() + 0.0005 * (s * 41.0).sin();
    let inputs: Vec<[f64; 2]> = (0..=2500).map(|k| [z(k as f64 * dx + 2.36), z(k as f64 * dx)]).collect();
    crate::common::paper_case(&inputs, 20.0)
}


/// A tyre radius of 0.35 m changes nothing without pulses, but sends the
/// runs through the time-domain acquisition (triggered) and the robust
/// chain: the fused kernel's metrics to round-off.
#[test]
fn paper_terms_through_the_general_path_give_the_fused_kernels_metrics() {
    let (case, chain) = paper_case();
    let spec = crate::common::paper_spec();
    let general = spec.clone().with("encoder_tyre_radius_m", Draw::Fixed(0.35)).unwrap();
    assert!(!spec.needs_acquisition() && general.needs_acquisition());
    let runs = 24;
    let fused = Batch::new(vec![case.clone()], spec, chain.clone(), runs, 11).unwrap().run_range(0, runs, 1, Stop::never()).unwrap();
    let slow = Batch::new(vec![case], general, chain, runs, 11).unwrap().run_range(0, runs, 1, Stop::never()).unwrap();
    for (a, b) in fused.iter().zip(&slow) {
        assert_eq!(a.drawn, b.drawn);
        let (m, n) = (&a.metrics, &b.metrics);
        assert!((m.rms_error - n.rms_error).abs() < 1e-9, "run {}: {} vs {}", a.run, m.rms_error, n.rms_error);
        assert!((m.max_error - n.max_error).abs() < 1e-9);
        assert!((m.correlation - n.correlation).abs() < 1e-9);
        assert!((m.reference_rms - n.reference_rms).abs() < 1e-12);
        assert_eq!((n.valid_share, a.acc_saturated, a.laser_out_of_range), (1.0, b.acc_saturated, b.laser_out_of_range));
        assert!(m.rms_error > 1e-5, "the runs measure something: {}", m.rms_error);
    }
}

fn datasheet_spec(spec: SensorSpec, extra: &[(&str, Draw)]) -> SensorSpec {
    let base = [
        ("acc_noise_density", Draw::Fixed(25.0 * 9.80665e-6)),
        ("acc_sample_rate_hz", Draw::Fixed(4000.0)),
        ("acc_antialias_order", Draw::Fixed(4.0)),
        ("acc_antialias_hz", Draw::Fixed(1000.0)),
        ("acc_adc_bits", Draw::Fixed(16.0)),
        ("laser_sample_rate_hz", Draw::Fixed(8000.0)),
        ("laser_latency_s", Draw::Uniform { low: 0.0, high: 2e-5 }),
        ("encoder_jitter_s", Draw::Fixed(1e-6)),
    ];
    base.iter().chain(extra).fold(spec, |s, &(n, d)| s.with(n, d).unwrap())
}

#[test]
fn general_runs_depend_on_seed_and_run_alone() {
    let (case, chain) = paper_case();
    let spec = datasheet_spec(
        crate::common::paper_spec(),
        &[("laser_dropout_probability", Draw::Uniform { low: 0.0, high: 0.05 }), ("laser_dropout_length_m", Draw::Fixed(0.03))],
    );
    let runs = 11;
    let batch = Batch::new(vec![case.clone(), case], spec, chain, runs, 3).unwrap();
    let one = batch.run_range(0, 2 * runs, 1, Stop::never()).unwrap();
    let two = batch.run_range(0, 2 * runs, 2, Stop::never()).unwrap();
    assert_eq!(one, two);
    let tail = batch.run_range(5, 2 * runs, 2, Stop::never()).unwrap();
    assert_eq!(&one[5..], &tail[..]);
    assert_eq!(batch.run_one(13).unwrap(), one[13]);
    assert!(one.iter().any(|r| r.metrics.valid_share < 1.0) && one.iter().all(|r| r.metrics.valid_share > 0.9));
    // Runs of the two identical cases differ: each run has its own stream.
    assert_ne!(one[0].metrics, one[runs as usize].metrics);
}

/// The robustness bound: 5 % drop-outs in bursts up to 5 cm (a
/// mean of 2 cm: 92 % of the geometric bursts are shorter than 5 cm) and
/// 20 mm spikes at 1 per 10 m raise the RMS error by at most 0.05 mm
/// against the clean run (the same noise: each term draws from its own
/// stream).
#[test]
fn drop_outs_and_spikes_cost_at_most_a_twentieth_of_a_millimetre() {
    let (case, chain) = paper_case();
    let clean = datasheet_spec(crate::common::paper_spec(), &[]);
    let dirty = datasheet_spec(
        crate::common::paper_spec(),
        &[
            ("laser_dropout_probability", Draw::Fixed(0.05)),
            ("laser_dropout_length_m", Draw::Fixed(0.02)),
            ("laser_spike_rate_per_m", Draw::Fixed(0.1)),
            ("laser_spike_depth_m", Draw::Fixed(0.02)),
            ("laser_spike_width_m", Draw::Fixed(0.01)),
        ],
    );
    let runs = 16;
    let a = Batch::new(vec![case.clone()], clean, chain.clone(), runs, 5).unwrap().run_range(0, runs, 2, Stop::never()).unwrap();
    let b = Batch::new(vec![case], dirty, chain, runs, 5).unwrap().run_range(0, runs, 2, Stop::never()).unwrap();
    for (x, y) in a.iter().zip(&b) {
        assert!(y.metrics.rms_error.is_finite() && y.metrics.max_error.is_finite());
        let growth = y.metrics.rms_error - x.metrics.rms_error;
        assert!(growth < 0.05e-3, "run {}: {} -> {} m", x.run, x.metrics.rms_error, y.metrics.rms_error);
        assert!(y.metrics.valid_share < 0.985 && y.metrics.valid_share > 0.94, "{}", y.metrics.valid_share);
    }
}


#[test]
fn a_general_batch_refuses_a_short_record_and_a_flat_reference_by_name() {
    let (case, chain) = paper_case();
    let spec = datasheet_spec(crate::common::paper_spec(), &[]);
    let long = Chain { cutoff_wavelength: 40.0, ..chain.clone() };
    let e = Batch::new(vec![case.clone()], spec.clone(), long, 4, 0).unwrap_err().to_string();
    assert!(e.starts_with("cutoff_wavelength:"), "{e}");
    let mut flat = case;
    flat.reference.elevation.iter_mut().for_each(|v| *v = 0.0);
    let e = Batch::new(vec![flat], spec, chain, 4, 0).unwrap_err().to_string();
    assert!(e.starts_with("reference:"), "{e}");
}
