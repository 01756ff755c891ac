//! The sensors' output stage against the forms a limit and a rounding can
//! take (`f64::clamp`, `max().min()`, two selects with the bound winning a
//! tie), bit for bit on a grid of values and limits with their edge cases:
//! the paths that read sensors (single run, acquisition, kernel,
//! calibration) may use one function because these agree.

use rpms_core::sensors::terms::{correct, Accelerometer, Laser};
use rpms_core::sensors::reading::{acc_output, clamp_range, laser_output, paper_acc, paper_laser, quantise, saturate};

/// Saturation as two selects, the bound winning a tie and a NaN.
fn select_saturate(v: f64, fs: f64) -> f64 {
    let v = if v > -fs { v } else { -fs };
    if v < fs {
        v
    } else {
        fs
    }
}

/// The range clip of the same form.
fn select_clamp(w: f64, lo: f64, hi: f64) -> f64 {
    let w = if w > lo { w } else { lo };
    if w < hi {
        w
    } else {
        hi
    }
}

fn old_quantise(v: f64, step: f64) -> f64 {
    if step > 0.0 {
        (v / step).round() * step
    } else {
        v
    }
}

/// Values around the limits: zeros, ties, neighbours of the bounds,
/// subnormals, huge and infinite values.
fn values(bounds: &[f64]) -> Vec<f64> {
    let mut v = vec![
        0.0, -0.0, 1.0, -1.0, 0.3, -0.3, 19.6133, -19.6133, 1e300, -1e300, 5e-324, -5e-324, f64::MIN_POSITIVE, f64::INFINITY,
        f64::NEG_INFINITY, 0.1, 0.45, 0.2, 0.25, 0.00125, 0.49999, 1.5, 2.5, -2.5, 12.345678,
    ];
    for &b in bounds {
        v.extend([b, -b, b * (1.0 + 1e-16), b * (1.0 - 1e-16), b.next_up(), b.next_down()]);
    }
    v.extend((-400..=400).map(|k| k as f64 * 0.061));
    v
}

#[test]
fn saturation_is_every_form_of_the_limit() {
    for fs in [19.6133, 2.0 * 9.80665, 1e-300, 1.0, 5e-324, 1e300] {
        for v in values(&[fs]) {
            let new = saturate(v, fs).to_bits();
            assert_eq!(new, v.clamp(-fs, fs).to_bits(), "clamp: v {v}, fs {fs}");
            assert_eq!(new, select_saturate(v, fs).to_bits(), "selects: v {v}, fs {fs}");
            assert_eq!(new, v.max(-fs).min(fs).to_bits(), "max-min: v {v}, fs {fs}");
        }
        // NaN: clamp propagates it (the selects give -fs; no checked input
        // of the core is NaN).
        assert!(saturate(f64::NAN, fs).is_nan());
    }
}

#[test]
fn the_range_clip_is_every_form_of_the_limit_away_from_signed_zero_ties() {
    for (lo, hi) in [(0.1, 0.45), (1e-300, 1.0), (0.2, 0.2), (f64::NEG_INFINITY, f64::INFINITY), (-1.0, 5e-324), (0.0, 0.5), (-0.5, 0.0)] {
        for w in values(&[lo, hi]) {
            let new = clamp_range(w, lo, hi).to_bits();
            assert_eq!(new, w.clamp(lo, hi).to_bits(), "clamp: w {w}, range {lo}..{hi}");
            // The selects and max().min() differ from clamp only for a zero
            // against a bound that is the other zero.
            if w == 0.0 && (lo == 0.0 || hi == 0.0) {
                continue;
            }
            assert_eq!(new, select_clamp(w, lo, hi).to_bits(), "selects: w {w}, range {lo}..{hi}");
            assert_eq!(new, w.max(lo).min(hi).to_bits(), "max-min: w {w}, range {lo}..{hi}");
        }
        assert!(clamp_range(f64::NAN, lo, hi).is_nan());
    }
}

#[test]
fn quantisation_is_the_rounding_written_out() {
    for step in [0.0, 1e-3, 2.0 * 19.6133 / 65536.0, 0.61, 1e-300, -1.0] {
        for v in values(&[step]) {
            assert_eq!(quantise(v, step).to_bits(), old_quantise(v, step).to_bits(), "v {v}, step {step}");
        }
    }
}

/// The output stages and the paper model's readings against the formulas
/// written out: `(1 + e) f + b + n`, clamp, round, and the correction.
#[test]
fn the_readings_are_the_formulas_written_out() {
    let acc = Accelerometer { scale_error: 0.013, bias: -0.07, full_scale: 19.6133, resolution: 0.002, ..Accelerometer::default() };
    let las = Laser { scale_error: -0.004, resolution: 1e-4, range_min: 0.1, range_max: 0.45, ..Laser::default() };
    for f in values(&[19.6133, 19.6133 / 1.013]) {
        for e in [0.0, -0.0, 0.0123, -0.3] {
            let a = (1.0 + acc.scale_error) * f + acc.bias + e;
            let old = (old_quantise(a.clamp(-acc.full_scale, acc.full_scale), acc.resolution), a.abs() > acc.full_scale);
            let (r, s) = acc.read(f, e);
            assert_eq!((r.to_bits(), s), (old.0.to_bits(), old.1), "f {f}, e {e}");
            let k = paper_acc(1.0 + acc.scale_error, f, acc.bias, e);
            let (q, s) = acc_output::<true>(k, acc.full_scale, acc.resolution);
            let (u, t) = acc_output::<false>(k, acc.full_scale, acc.resolution);
            assert_eq!((q.to_bits(), s), (old.0.to_bits(), old.1));
            assert_eq!((u.to_bits(), t), (select_saturate(k, acc.full_scale).to_bits(), old.1));
            assert_eq!(correct(q, 0.03, 1.01).to_bits(), ((q - 0.03) * 1.01).to_bits());
        }
    }
    for h in values(&[0.1, 0.45, 0.1 / 0.996, 0.45 / 0.996]) {
        for e in [0.0, 1e-4, -3e-5] {
            let w = (1.0 + las.scale_error) * h + e;
            let old = (old_quantise(w.clamp(las.range_min, las.range_max), las.resolution), !(las.range_min..=las.range_max).contains(&w));
            let (r, out) = las.read(h, e);
            assert_eq!((r.to_bits(), out), (old.0.to_bits(), old.1), "h {h}, e {e}");
            let k = paper_laser(1.0 + las.scale_error, h, e);
            let (u, out) = laser_output::<false>(k, las.range_min, las.range_max, las.resolution);
            assert_eq!((u.to_bits(), out), (select_clamp(k, las.range_min, las.range_max).to_bits(), old.1));
        }
    }
}
