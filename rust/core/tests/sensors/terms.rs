//! The tables of sensor terms and metrics, and the record a cut-off needs.

use rpms_core::Stop;
use rpms_core::sensors::terms::{check_drawn, Beyond};
use rpms_core::{compare, Batch, Case, Chain, Draw, Profile, SensorSpec, SensorTruth, Sensors, Sos, TermKind, DRAWN_TERMS, GRAVITY, METRICS, N_DRAWN, TERMS};

#[test]
fn drawn_terms_are_the_tables_drawn_rows_in_order() {
    let drawn: Vec<&str> = TERMS.iter().filter(|t| t.kind == TermKind::Drawn).map(|t| t.name).collect();
    assert_eq!(drawn, DRAWN_TERMS.to_vec());
    assert_eq!(N_DRAWN, drawn.len());
    let mut names: Vec<&str> = TERMS.iter().map(|t| t.name).collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), TERMS.len(), "term names must be unique");
}

/// Each row's accessors read and write its own term and no other: a copy
/// and paste slip in the table fails here.
#[test]
fn every_terms_accessors_touch_that_term_alone() {
    for (k, t) in TERMS.iter().enumerate() {
        let mut s = Sensors::default();
        for (j, other) in TERMS.iter().enumerate() {
            (other.set)(&mut s, 1.0 + j as f64);
        }
        (t.set)(&mut s, -7.5);
        for (j, other) in TERMS.iter().enumerate() {
            let want = if j == k { -7.5 } else { 1.0 + j as f64 };
            assert_eq!((other.get)(&s), want, "setting {} changed {}", t.name, other.name);
        }
    }
    let values: [f64; N_DRAWN] = std::array::from_fn(|k| 0.01 * (k as f64 + 1.0));
    assert_eq!(Sensors::default().with_drawn(&values).drawn(), values);
}

#[test]
fn the_default_spec_is_the_tables_defaults_and_valid() {
    let spec = SensorSpec::default();
    spec.validate().unwrap();
    let sensors = spec.draw(&mut rpms_core::run_rng(0, 0));
    for t in TERMS {
        assert_eq!((t.get)(&sensors), t.default, "{}", t.name);
    }
    assert_eq!(sensors.accelerometer.full_scale, 2.0 * GRAVITY);
}

#[test]
fn terms_are_checked_against_their_limits_by_name() {
    let err = |name: &str, d: Draw| SensorSpec::default().with(name, d).unwrap().validate().unwrap_err().to_string();
    assert!(err("encoder_scale_error", Draw::Uniform { low: -1.0, high: 0.0 }).starts_with("encoder_scale_error: values down to -1"));
    assert!(err("laser_noise_sd", Draw::Fixed(-1e-4)).starts_with("laser_noise_sd: values down to -0.0001 are negative"));
    assert!(err("acc_full_scale", Draw::Uniform { low: 1.0, high: 2.0 }).starts_with("acc_full_scale: is a setting"));
    assert!(err("laser_range_max", Draw::Fixed(0.05)).starts_with("laser_range_min: must be below laser_range_max"));
    assert!(SensorSpec::default().with("no_such_term", Draw::Fixed(0.0)).unwrap_err().to_string().starts_with("no_such_term: not a sensor term"));
    let mut row = [0.0; N_DRAWN];
    check_drawn(&row).unwrap();
    row[DRAWN_TERMS.iter().position(|n| *n == "laser_scale_error").unwrap()] = -1.0;
    assert!(check_drawn(&row).unwrap_err().to_string().starts_with("laser_scale_error:"));
}

/// Every row's plausible range lies inside its limit, holds its default
/// and says why; the refusals and warnings name the term with the value
/// and the range.
#[test]
fn every_term_has_a_plausible_range_with_its_reason() {
    for t in TERMS {
        let p = &t.plausible;
        assert!(p.low <= p.high, "{}", t.name);
        assert!(!p.reason.is_empty(), "{}: no reason", t.name);
        assert!(t.implausible(&Draw::Fixed(t.default)).is_none(), "{}: the default is implausible", t.name);
        for v in [p.low, p.high] {
            if v.is_finite() && !(t.optional && v == 0.0) {
                assert!(t.implausible(&Draw::Fixed(v)).is_none(), "{}: {v} is the range's own end", t.name);
                assert!(t.limit.check(t.name, v, v).is_ok(), "{}: {v} outside the limit", t.name);
            }
        }
    }
}

fn spec_with(name: &str, d: Draw) -> SensorSpec {
    SensorSpec::default().with(name, d).unwrap()
}

#[test]
fn implausible_terms_are_refused_or_warned_about_by_name() {
    let err = |name: &str, d: Draw| spec_with(name, d).validate().unwrap_err().to_string();
    let e = err("acc_pitch_misalignment", Draw::Fixed(10.0));
    assert!(e.starts_with("acc_pitch_misalignment: 10 rad is outside the plausible range, within +-0.1 rad: mounts are aligned"), "{e}");
    assert!(err("acc_cross_axis", Draw::Fixed(5.0)).starts_with("acc_cross_axis: 5 is outside the plausible range, within +-0.1:"));
    assert!(err("acc_bias_instability", Draw::Fixed(3.0)).starts_with("acc_bias_instability: 3 m/s^2 is outside"));
    assert!(err("laser_latency_s", Draw::Fixed(1000.0)).starts_with("laser_latency_s: 1000 s is outside"));
    assert!(err("laser_dropout_probability", Draw::Fixed(0.999)).starts_with("laser_dropout_probability: 0.999 is outside the plausible range, 0 to 0.5"));
    assert!(err("encoder_slip", Draw::Fixed(1e6)).starts_with("encoder_slip: 1000000 s^2/m is outside"));
    assert!(err("acc_full_scale", Draw::Fixed(2.0)).contains("saturates standing still"));
    // A drawn term is judged by what it reaches: a Uniform's ends, a
    // Normal's mean +- 3 sd within its truncation.
    let e = err("acc_roll_misalignment", Draw::Uniform { low: -0.01, high: 0.2 });
    assert!(e.starts_with("acc_roll_misalignment: draws from -0.01 to 0.2 rad is outside"), "{e}");
    let wide = Draw::Normal { mean: 0.0, sd: 0.05, low: f64::NEG_INFINITY, high: f64::INFINITY };
    assert!(err("acc_pitch_misalignment", wide).contains("(mean +- 3 sd)"));
    let truncated = Draw::Normal { mean: 0.0, sd: 0.05, low: -0.1, high: 0.1 };
    spec_with("acc_pitch_misalignment", truncated).validate().unwrap();
    // Counts refuse fractions.
    assert!(err("encoder_pulses_per_rev", Draw::Fixed(2.5)).starts_with("encoder_pulses_per_rev: must be a whole number, 0 or more, got 2.5"));
    // A warned term passes validation and is listed with its reason; an
    // optional setting at 0 is off, never implausible.
    let spec = spec_with("acc_bias_drift_rate", Draw::Uniform { low: -0.2, high: 0.2 });
    spec.validate().unwrap();
    let w = spec.warnings();
    assert_eq!(w.len(), 1);
    assert_eq!(w[0].0, "acc_bias_drift_rate");
    assert!(w[0].1.starts_with("draws from -0.2 to 0.2 m/s^3 is outside the plausible range, within +-0.01 m/s^3: 0.15 mg/K"), "{}", w[0].1);
    assert!(SensorSpec::default().warnings().is_empty());
    let spec = spec_with("encoder_pulses_per_rev", Draw::Fixed(20.0));
    assert!(spec.warnings()[0].1.starts_with("20 is outside the plausible range, 100 to 100000"));
    // Plan rows bypass the distributions: the refusals hold for them too.
    let mut row = [0.0; N_DRAWN];
    row[DRAWN_TERMS.iter().position(|n| *n == "laser_latency_s").unwrap()] = 1000.0;
    assert!(check_drawn(&row).unwrap_err().to_string().starts_with("laser_latency_s: 1000 s is outside"));
    for t in TERMS.iter().filter(|t| t.plausible.beyond == Beyond::Refuse && t.plausible.high.is_finite()) {
        assert!(spec_with(t.name, Draw::Fixed(t.plausible.high * 2.0 + 1.0)).validate().is_err(), "{}", t.name);
    }
}

#[test]
fn metric_columns_are_named_with_their_unit() {
    let names: Vec<&str> = METRICS.iter().map(|m| m.name).collect();
    assert_eq!(names, ["rms_error_mm", "max_error_mm", "correlation_pct", "reference_rms_mm", "valid_pct", "certification_pct", "iri_error_pct"]);
    for m in METRICS {
        let suffix = match m.unit {
            "mm" => "_mm",
            "%" => "_pct",
            other => panic!("{}: unit {other} has no column suffix", m.name),
        };
        assert!(m.name.ends_with(suffix), "{}", m.name);
    }
}

fn profile(elevation: Vec<f64>) -> Profile {
    Profile { distance: (0..elevation.len()).map(|k| k as f64 * 0.01).collect(), elevation }
}

#[test]
fn compare_never_returns_nan() {
    let r: Vec<f64> = (0..500).map(|k| 0.003 * (k as f64 * 0.02).sin()).collect();
    let zero = compare(&profile(vec![0.0; 500]), &profile(r.clone())).unwrap();
    assert_eq!(zero.correlation, 0.0);
    assert!((zero.rms_error - zero.reference_rms).abs() < 1e-15);
    let flat = compare(&profile(r.clone()), &profile(vec![0.01; 500])).unwrap_err().to_string();
    assert!(flat.starts_with("reference: is constant"), "{flat}");
    let short = compare(&profile(r[..1].to_vec()), &profile(r.clone())).unwrap_err().to_string();
    assert!(short.starts_with("measured: the profiles share 1 samples"), "{short}");
    let same = compare(&profile(r.clone()), &profile(r)).unwrap();
    assert_eq!((same.rms_error, same.correlation), (0.0, 1.0));
}

/// A chain whose high-pass has the cut-off `cutoff` m (one section; its
/// exact shape does not matter to the length check).
fn chain(cutoff: f64) -> Chain {
    let hp = Sos::new("highpass", vec![[0.99, -1.98, 0.99, 1.0, -1.98, 0.9801]]).unwrap();
    Chain::new(GRAVITY, 0.01, cutoff, 2, hp, None, 100)
}

#[test]
fn a_record_shorter_than_the_cutoff_is_refused_where_the_chain_meets_it() {
    let n = 1001; // 10 m every 1 cm
    let time: Vec<f64> = (0..n).map(|k| k as f64 * 0.001).collect();
    let distance: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let road: Vec<f64> = distance.iter().map(|s| 0.01 * (2.1 * s).sin()).collect();
    let msg = chain(20.0).finish(&road, &time, &distance).unwrap_err().to_string();
    assert!(msg.starts_with("cutoff_wavelength: 20 m is longer than the record (10 m)"), "{msg}");
    let reference = chain(10.0).finish(&road, &time, &distance).unwrap();
    let truth = SensorTruth {
        specific_force: vec![GRAVITY; n],
        laser_distance: road.iter().map(|r| 0.3 - r).collect(),
        time,
        distance,
        ..SensorTruth::default()
    };
    let case = || Case { truth: truth.clone(), reference: reference.clone() };
    Batch::new(vec![case()], SensorSpec::default(), chain(10.0), 2, 0).unwrap();
    let msg = Batch::new(vec![case()], SensorSpec::default(), chain(10.5), 2, 0).unwrap_err().to_string();
    assert!(msg.starts_with("cutoff_wavelength: 10.5 m is longer than the record (10 m)"), "{msg}");
    // A run whose encoder shrinks the record below the cut-off is refused too.
    let shrunk = SensorSpec::default().with("encoder_scale_error", Draw::Uniform { low: -0.2, high: -0.1 }).unwrap();
    let msg = Batch::new(vec![case()], shrunk, chain(10.0), 2, 0).unwrap().run_range(0, 2, 1, Stop::never()).unwrap_err().to_string();
    assert!(msg.starts_with("cutoff_wavelength: 10 m is longer than the record"), "{msg}");
}
