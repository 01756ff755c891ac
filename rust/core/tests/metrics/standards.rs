//! The standards' comparison metrics: the IRI filter and the certification
//! cross-correlation, on their own and in the batch engine.

use rpms_core::Stop;
use rpms_core::metrics::iri::iri;
use rpms_core::sensors::reading::read;
use rpms_core::streams::run_rng;
use rpms_core::metrics::standards::{certification_correlation, filtered_correlation, filtered_correlations, DEFAULT_MAX_LAG_M};
use rpms_core::metrics::iri::iri_filter;
use rpms_core::{Batch, Case, Chain, Draw, SensorSpec, GRAVITY};

/// A uniform deviate in [0, 1) from a 64-bit LCG (Knuth's MMIX constants).
fn uniform(state: &mut u64) -> f64 {
    *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

/// An ISO 8608 class C road (G_d(0.1 /m) = 256e-6 m^3, waviness 2) as a sum
/// of sines at 1/(2 L) steps of spatial frequency from 0.01 to 10 /m with
/// random phases: `n` samples every `dx` m.
fn class_c(n: usize, dx: f64, seed: u64) -> Vec<f64> {
    let mut state = seed;
    let length = n as f64 * dx;
    let dn = 1.0 / (2.0 * length);
    let mut lines = Vec::new();
    let mut f = 0.01;
    while f < 10.0 {
        let g = 256e-6 * (f / 0.1f64).powi(-2);
        lines.push((f, (2.0 * g * dn).sqrt(), 2.0 * std::f64::consts::PI * uniform(&mut state)));
        f += dn;
    }
    (0..n)
        .map(|k| {
            let s = k as f64 * dx;
            lines.iter().map(|(f, a, p)| a * (2.0 * std::f64::consts::PI * f * s + p).sin()).sum()
        })
        .collect()
}

/// Gaussian white noise (Box-Muller) of standard deviation `sd`.
fn white(n: usize, sd: f64, seed: u64) -> Vec<f64> {
    let mut state = seed;
    (0..n)
        .map(|_| {
            let (u, v) = (uniform(&mut state).max(1e-300), uniform(&mut state));
            sd * (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
        })
        .collect()
}

const DX: f64 = 0.05;
const N: usize = 4001; // 200 m

#[test]
fn the_filter_is_the_series_whose_mean_absolute_value_is_the_iri() {
    for (dx, seed) in [(0.01, 1), (DX, 2), (0.25, 3), (0.3, 4)] {
        let n = (200.0 / dx) as usize + 1;
        let y = class_c(n, dx, seed);
        let f = iri_filter(&y, dx).unwrap();
        let r = iri(&y, dx, None).unwrap();
        assert_eq!(f.len(), n - r.base);
        let mean = 1000.0 * f.iter().fold(0.0, |t, v| t + v.abs()) / f.len() as f64;
        // The same loop and the same sum: bit for bit (the brief asks 1e-12).
        assert_eq!(mean.to_bits(), r.total.to_bits(), "dx = {dx}: {mean} vs {}", r.total);
        // ISO 8608 class C spans an IRI of about 4 to 10 m/km (Mucka 2017).
        assert!(r.total > 3.0 && r.total < 12.0, "a class C road: {}", r.total);
    }
}

#[test]
fn identical_profiles_score_exactly_one_and_the_score_is_symmetric() {
    let r = class_c(N, DX, 7);
    assert_eq!(certification_correlation(&r, &r, DX, DEFAULT_MAX_LAG_M).unwrap(), 1.0);
    let noise = white(N, 0.5e-3, 8);
    let m: Vec<f64> = r.iter().zip(&noise).map(|(a, b)| 1.02 * a + b).collect();
    let ab = certification_correlation(&m, &r, DX, DEFAULT_MAX_LAG_M).unwrap();
    let ba = certification_correlation(&r, &m, DX, DEFAULT_MAX_LAG_M).unwrap();
    assert_eq!(ab.to_bits(), ba.to_bits());
    assert!(ab > 0.5 && ab < 0.99, "{ab}");
}

#[test]
fn scale_errors_are_penalised_where_pearson_is_blind() {
    let r = class_c(N, DX, 9);
    for k in [0.7, 1.0 / 0.7, 0.85, 1.15] {
        let m: Vec<f64> = r.iter().map(|v| k * v).collect();
        let c = certification_correlation(&m, &r, DX, DEFAULT_MAX_LAG_M).unwrap();
        let ratio = if k < 1.0 { k } else { 1.0 / k };
        assert!((c - ratio).abs() < 1e-12, "{k} x the road scores {c}, not {ratio}");
    }
}

#[test]
fn a_lag_within_the_search_costs_almost_nothing() {
    let r = class_c(N + 10, DX, 11);
    let reference = &r[..N];
    for shift in [1, 2, 4] {
        // The measured profile is the road `shift` samples (5 to 20 cm) on.
        let shifted = &r[shift..N + shift];
        let c = certification_correlation(shifted, reference, DX, DEFAULT_MAX_LAG_M).unwrap();
        assert!(c > 0.995, "a shift of {shift} samples scores {c}");
        let unsearched = certification_correlation(shifted, reference, DX, 0.0).unwrap();
        assert!(unsearched < c - 0.005, "without the search the shift costs: {unsearched} vs {c}");
    }
}

#[test]
fn white_noise_does_not_correlate_with_a_road() {
    let r = class_c(N, DX, 13);
    for seed in 20..25 {
        let noise = white(N, 2e-3, seed);
        let c = certification_correlation(&noise, &r, DX, DEFAULT_MAX_LAG_M).unwrap();
        assert!(c.abs() < 0.05, "seed {seed}: {c}");
    }
}

/// Many pairs at once (sixteen side by side, lengths mixed, a block left
/// part empty) give each pair's own correlation bit for bit: runs against
/// the road and against each other, shifted up to the search window's edge.
#[test]
fn many_pairs_at_once_give_each_pairs_own_bits() {
    let dx = 0.01;
    let mut state = 5u64;
    let mut series: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    for k in 0..37u64 {
        let n = [1500, 2400, 1500][k as usize % 3];
        let road = class_c(n + 200, dx, k);
        let max_shift = 50.0;
        let shift = ((uniform(&mut state) - 0.5) * 2.0 * max_shift) as isize;
        let noise = white(n + 200, 1e-4 * uniform(&mut state), k + 100);
        let gain = 0.9 + 0.2 * uniform(&mut state);
        let reference: Vec<f64> = road[100..100 + n].to_vec();
        let measured: Vec<f64> = (0..n).map(|i| gain * road[(100 + i as isize + shift) as usize] + noise[i]).collect();
        series.push((iri_filter(&measured, dx).unwrap(), iri_filter(&reference, dx).unwrap()));
    }
    let pairs: Vec<(&[f64], &[f64])> = series.iter().map(|(a, b)| (&a[..], &b[..])).collect();
    let many = filtered_correlations(&pairs, 50).unwrap();
    for (i, ((a, b), fast)) in pairs.iter().zip(&many).enumerate() {
        assert_eq!(fast.to_bits(), filtered_correlation(a, b, 50).unwrap().to_bits(), "pair {i}");
    }
    let short: Vec<f64> = series[0].0[..10].to_vec();
    let err = filtered_correlations(&[pairs[1], (&short, &short)], 50).unwrap_err().to_string();
    assert!(err.contains("max_lag"), "{err}");
    assert!(filtered_correlations(&[(&series[0].0, &series[1].1)], 50).unwrap_err().to_string().contains("pairs[0].b"));
}

#[test]
fn filtered_correlation_refuses_what_it_cannot_score() {
    let a: Vec<f64> = class_c(400, DX, 3);
    let err = |r: rpms_core::Result<f64>| r.unwrap_err().to_string();
    assert!(err(filtered_correlation(&a, &a[..399], 2)).starts_with("b:"));
    assert!(err(filtered_correlation(&a, &a, 201)).starts_with("max_lag:"));
    assert_eq!(filtered_correlation(&[1.0; 400], &a, 2).unwrap(), 0.0);
    assert_eq!(filtered_correlation(&a, &[1.0; 400], 2).unwrap(), 0.0);
    assert!(err(filtered_correlation(&[1.0; 400], &[2.0; 400], 2)).starts_with("a: is constant and so is the other"));
    let mut nan = a.clone();
    nan[7] = f64::NAN;
    assert!(err(filtered_correlation(&a, &nan, 2)).starts_with("b: not finite at sample 7"));
    let r = class_c(N, DX, 5);
    assert!(err(certification_correlation(&r, &r, 0.0, 0.5)).starts_with("dx:"));
    assert!(err(certification_correlation(&r, &r, DX, -0.1)).starts_with("max_lag_m:"));
    assert!(err(certification_correlation(&r, &r, DX, f64::NAN)).starts_with("max_lag_m:"));
    assert!(err(certification_correlation(&r, &r, DX, 150.0)).starts_with("max_lag_m:"));
    assert!(err(certification_correlation(&r[..100], &r[..100], DX, 0.5)).starts_with("measured: IRI needs more than 11 m"));
    assert!(err(certification_correlation(&r, &r[1..], DX, 0.5)).starts_with("reference:"));
    let mut nan = r.clone();
    nan[3] = f64::NAN;
    assert!(err(certification_correlation(&r, &nan, DX, 0.5)).starts_with("reference: not finite"));
    assert_eq!(certification_correlation(&vec![0.2; N], &r, DX, 0.5).unwrap(), 0.0);
    assert!(err(certification_correlation(&vec![0.2; N], &vec![0.1; N], DX, 0.5)).starts_with("measured: is constant and so is the other"));
}

/// The paper's half car over `length` m at 60 km/h on a class C road,
/// sampled every 1 cm, and the paper's chain (the 20 m high-pass; the
/// record check with `cutoff` m).
fn paper_case(length: f64, cutoff: f64) -> (Case, Chain) {
    let dx = 0.01;
    let steps = (length / dx) as usize;
    let lead = (2.36 / dx) as usize;
    let road = class_c(steps + lead + 1, dx, 17);
    let inputs: Vec<[f64; 2]> = (0..=steps).map(|k| [road[k + lead], road[k]]).collect();
    crate::common::paper_case(&inputs, cutoff)
}

fn spec(extra: &[(&str, Draw)]) -> SensorSpec {
    let fs = 2.0 * GRAVITY;
    [
        ("acc_scale_error", Draw::Uniform { low: -0.02, high: 0.02 }),
        ("acc_bias", Draw::Uniform { low: -0.04 * fs, high: 0.04 * fs }),
        ("acc_noise_sd", Draw::Fixed(0.001 * fs)),
        ("laser_scale_error", Draw::Uniform { low: -0.3, high: 0.3 }),
        ("laser_noise_sd", Draw::Fixed(5e-5)),
    ]
    .iter()
    .chain(extra)
    .fold(SensorSpec::default(), |s, &(n, d)| s.with(n, d).unwrap())
}

/// The batch's standard metrics equal the public functions on each run's
/// profile as the chain measures it step by step (to the kernel's round-off
/// against that path), on the fused kernel (also with an encoder error,
/// which changes the grid) and on the general path; without them the other
/// metrics do not change, bit for bit.
#[test]
fn the_batch_computes_what_the_public_functions_give() {
    let (case, chain) = paper_case(40.0, 20.0);
    let reference = &case.reference.elevation;
    let general = [("encoder_tyre_radius_m", Draw::Fixed(0.35))];
    let stretched = [("encoder_scale_error", Draw::Uniform { low: -0.003, high: 0.003 })];
    for extra in [&[][..], &stretched[..], &general[..]] {
        let s = spec(extra);
        let plain = Batch::new(vec![case.clone()], s.clone(), chain.clone(), 20, 4).unwrap();
        assert!(!plain.standard_metrics() && plain.metrics().all(|m| !m.standard));
        let batch = plain.clone().with_standard_metrics(true).unwrap();
        assert!(batch.standard_metrics() && batch.metrics().count() == rpms_core::METRICS.len());
        let without = plain.run_range(0, 20, 2, Stop::never()).unwrap();
        let with = batch.run_range(0, 20, 2, Stop::never()).unwrap();
        let mut spread = (f64::INFINITY, f64::NEG_INFINITY);
        for (r, w) in with.iter().zip(&without) {
            assert!(w.metrics.certification.is_nan() && w.metrics.iri_error.is_nan());
            let (mut a, mut b) = (r.metrics, w.metrics);
            (a.certification, a.iri_error, b.certification, b.iri_error) = (0.0, 0.0, 0.0, 0.0);
            assert_eq!(a, b, "run {}: the other metrics change", r.run);
            if s.needs_acquisition() {
                continue; // the general path's profile comes from its own acquisition
            }
            let mut rng = run_rng(4, r.run);
            let sensors = s.draw(&mut rng);
            let profile = chain.measure(&read(&case.truth, &sensors, &mut rng)).unwrap();
            let n = profile.elevation.len().min(reference.len());
            let (m, rf) = (&profile.elevation[..n], &reference[..n]);
            let c = certification_correlation(m, rf, chain.dx, DEFAULT_MAX_LAG_M).unwrap();
            let (im, ir) = (iri(m, chain.dx, None).unwrap().total, iri(rf, chain.dx, None).unwrap().total);
            assert!((r.metrics.certification - c).abs() < 1e-9, "run {}: {} vs {c}", r.run, r.metrics.certification);
            assert!((r.metrics.iri_error - (im - ir) / ir).abs() < 1e-9, "run {}: {} vs {}", r.run, r.metrics.iri_error, (im - ir) / ir);
            spread = (spread.0.min(c), spread.1.max(c));
        }
        if !s.needs_acquisition() {
            // Laser scale errors of +-30 % spread the scores; Pearson would not see them.
            assert!(spread.0 < 0.85 && spread.1 > 0.9, "{spread:?}");
        }
        assert!(with.iter().all(|r| r.metrics.certification > 0.6 && r.metrics.iri_error.abs() < 0.5));
        assert_eq!(batch.run_one(13).unwrap(), with[13]);
    }
}

#[test]
fn a_batch_too_short_for_the_index_refuses_the_standard_metrics() {
    // A 5 m cut-off, so that the chain accepts the 10 m record.
    let (case, chain) = paper_case(10.0, 5.0);
    let batch = Batch::new(vec![case], spec(&[]), chain, 2, 0).unwrap();
    let e = batch.clone().with_standard_metrics(true).unwrap_err().to_string();
    assert!(e.starts_with("standard_metrics: cases[0] reference: IRI needs more than 11 m"), "{e}");
    assert!(batch.with_standard_metrics(false).unwrap().run_range(0, 2, 1, Stop::never()).is_ok());
}
