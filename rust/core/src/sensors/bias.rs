//! The slowly varying bias of an accelerometer: bias instability (flicker)
//! and rate random walk, as datasheets quote them through the Allan
//! deviation sigma(tau).
//!
//! # Bias instability
//! `instability` is the FLOOR of the Allan deviation, the value datasheets
//! quote. (IEEE Std 952-1997, Annex C, and El-Sheimy, Hou and Niu,
//! "Analysis and modeling of inertial sensors using Allan variance", IEEE
//! Trans. Instrum. Meas. 57(1), 2008, Table I, write the flicker term with a
//! coefficient B whose floor is sigma = sqrt(2 ln 2 / pi) B ~= 0.664 B; in
//! that notation `instability` = 0.664 B.)
//!
//! Flicker noise is built as a sum of M = 10 first-order Gauss-Markov
//! processes x_i, stationary variance s_i^2 and correlation times T_i one
//! per half decade (ratio rho = sqrt 10) from 0.05 s to 1581 s. The Allan
//! variance of one of them, autocovariance R(u) = s^2 exp(-|u|/T), follows
//! from sigma^2(tau) = Var(mean over tau) - Cov(two adjacent means):
//! Var = (2 s^2 / tau^2) (T tau - T^2 (1 - e)), Cov = (s^2 / tau^2) T^2 (1 - e)^2
//! with e = exp(-tau/T), so
//!
//! sigma_i^2(tau) = s_i^2 g(tau / T_i),  g(r) = 2/r - (3 - 4 e^-r + e^-2r) / r^2,
//!
//! which is El-Sheimy et al.'s (q_c T)^2 / tau [1 - T/(2 tau)(3 - 4 e + e^2)]
//! with q_c^2 = 2 s^2 / T (their "exponentially correlated (Markov)
//! noise"; IEEE Std 952-1997, Annex C, has the same law). g rises as 2r/3 for r << 1 (like a rate random walk)
//! and falls as 2/r for r >> 1 (like white noise). With equal variances s^2
//! per factor rho of T the sum approximates an integral over ln T:
//! sum_i s^2 g(tau/T_i) ~= (s^2 / ln rho) int_0^inf g(r) dr / r
//! = s^2 2 ln 2 / ln rho (the integral is 2 ln 2, the same constant as the
//! flicker Allan variance 2 ln 2 h_-1 of a one-sided PSD h_-1 / f: a
//! geometric ladder of Lorentzians is a 1/f spectrum). Hence
//!
//! s_i^2 = instability^2 ln rho / (2 ln 2).
//!
//! The two end processes stand in for the ladder's missing continuations:
//! below T_1 the missing terms all act as white noise at tau >> T_1, summing
//! to 2 s^2 T_1 / (tau (rho - 1)); above T_M as rate random walks at
//! tau << T_M, summing to (2/3) s^2 tau / (T_M (rho - 1)). Both are absorbed
//! exactly in those asymptotes by giving the end processes the variance
//! s^2 rho / (rho - 1). The resulting Allan deviation is within 0.7 % of
//! `instability` for tau from 0.5 s to 500 s (ripple between the ladder's
//! terms 0.02 %), 1.2 % from 0.3 s to 560 s and 2.7 % from 0.2 s to 1000 s;
//! it falls away below (white noise dominates there for any real sensor) and
//! above (the rate random walk's range).
//!
//! # Rate random walk
//! A Wiener process with increments N(0, K^2 h) over a step h: Allan
//! deviation K sqrt(tau / 3) (IEEE Std 952-1997, Annex C; El-Sheimy et al.
//! 2008, Table I).
//!
//! # Sampling and cost
//! Both are slow, so each term is updated by its exact discretisation
//! x_{k+1} = a x_k + s sqrt(1 - a^2) w, a = exp(-H/T) (w standard normal;
//! for the walk W_{k+1} = W_k + K sqrt(H) w), on a grid of step
//! H <= min(T/5, 50 ms) (the walk: H <= 50 ms; see `STEPS_PER_T` and
//! `SLOW_STEP` for why these suffice for tau >= 0.5 s) and linearly
//! interpolated between grid points. The grids are nested: a fine grid of
//! `r` samples per node (r dt <= 10 ms; one node per sample when dt is
//! coarser) and levels of 2^l fine nodes. Each level is interpolated onto
//! the next finer one in place (coarse to fine), so the whole series costs
//! about 375 normals per second of record (0.4 per sample at 1 kHz, 0.04 at
//! 10 kHz) and a few passes over the output. The Allan deviation of the
//! result, pooled over 96 runs of 500 s at 1 kHz and at 10 kHz, is within
//! 1 % of the ladder's closed form from tau = 0.15 s to 4 s (the walk's
//! within 1 % from 0.25 s, 2 % at 4 s where the pooled estimate scatters
//! by that much).
//!
//! The output is the bias's change since t = 0: b(t) = x(t) - x(0) with x
//! started from its stationary distribution, so `out[0] == 0`. The turn-on
//! bias is the sensor's own `bias` term; the Allan deviation depends only on
//! changes, so subtracting x(0) leaves it as calibrated.

use rand::Rng;

use crate::sensors::normal::for_each_standard_normal;

/// Shortest correlation time of the flicker ladder, s.
const T_FIRST: f64 = 0.05;
/// Gauss-Markov processes in the ladder, one per half decade.
const N_MARKOV: usize = 10;
/// Grid steps per correlation time, at least. For tau >> T a term's Allan
/// variance is set by its low-frequency PSD, which the exact update on a
/// grid of step H with linear interpolation keeps as s^2 H (1 + a) / (1 - a)
/// (a = exp(-H/T)) against the process's 2 s^2 T: 0.33 % high at H = T/5.
const STEPS_PER_T: f64 = 5.0;
/// Longest grid step of any term, s: a tenth of the shortest averaging time
/// the ladder is calibrated for (0.5 s), so every term varies within every
/// averaging window. (A walk's linear interpolant lacks the Brownian bridges
/// between nodes, whose Allan variance at tau = m H is K^2 H / (12 m), a
/// share 1 / (4 m^2) of K^2 tau / 3: 0.25 % at tau = 0.5 s.)
const SLOW_STEP: f64 = 0.05;

/// The slowly varying bias of an accelerometer, m/s^2, at n samples spaced dt (s), starting at t = 0:
/// bias instability (flicker, as a documented sum of first-order Gauss-Markov processes, calibrated so the
/// Allan deviation's floor equals `instability`) plus rate random walk (Allan deviation K sqrt(tau/3)).
/// Draws only from `rng`; writes `out[j] = b(j dt)`. Must be cheap per sample (update the slow processes at a
/// decimated rate and interpolate), and nothing is drawn when both are 0 (out filled with 0).
///
/// `instability` (m/s^2) is the floor of the Allan deviation, `rate_random_walk` K (m/s^2/sqrt(s)); the
/// method and its derivation are in the module documentation. `out[0]` is 0: the series is the change of
/// the bias since t = 0. Callers validate the inputs (the sensor table's limits); a negative or non-finite
/// value is a caller's bug and panics.
pub fn bias_series<R: Rng>(instability: f64, rate_random_walk: f64, dt: f64, rng: &mut R, out: &mut [f64]) {
    assert!(instability.is_finite() && instability >= 0.0, "instability: must be finite and >= 0, got {instability}");
    assert!(
        rate_random_walk.is_finite() && rate_random_walk >= 0.0,
        "rate_random_walk: must be finite and >= 0, got {rate_random_walk}"
    );
    assert!(dt.is_finite() && dt > 0.0, "dt: must be finite and > 0, got {dt}");
    let n = out.len();
    if n < 2 || (instability == 0.0 && rate_random_walk == 0.0) {
        out.fill(0.0);
        return;
    }
    // Samples per fine node, and the last fine node (at or after the last
    // sample). last_node <= n - 1, so every grid fits in `out` itself.
    let per_node = ((T_FIRST / STEPS_PER_T / dt).floor() as usize).clamp(1, n - 1);
    let h = per_node as f64 * dt;
    let last_node = (n - 1).div_ceil(per_node);
    let nodes = |level: u32| last_node.div_ceil(1 << level) + 1;

    // No grid coarser than the record is needed: its two nodes span it (a
    // slower term is then a random ramp over the record, from its exact
    // value at the far node).
    let max_level = last_node.next_power_of_two().trailing_zeros();
    let level_of = |step_max: f64| ((step_max / h).log2().floor().max(0.0) as u32).min(max_level);
    let ladder = markov_ladder(instability);
    let levels = ladder.map(|(t, _)| level_of((t / STEPS_PER_T).min(SLOW_STEP)));
    let walk_level = level_of(SLOW_STEP);
    let top = levels.iter().fold(walk_level, |a, &l| a.max(l));

    // Coarse to fine: interpolate the coarser level's sum onto this level's
    // nodes, then add this level's own terms. Slowest terms draw first. The
    // refinements overwrite the rest of `out`.
    out[..nodes(top)].fill(0.0);
    for level in (0..=top).rev() {
        let m = nodes(level);
        if level < top {
            refine_in_place(&mut out[..m], 2);
        }
        let step = h * (1u64 << level) as f64;
        if instability > 0.0 {
            for (&(t, sd), _) in ladder.iter().zip(&levels).rev().filter(|&(_, &l)| l == level) {
                add_markov(rng, sd, (-step / t).exp(), &mut out[..m]);
            }
        }
        if level == walk_level && rate_random_walk > 0.0 {
            add_walk(rng, rate_random_walk * step.sqrt(), &mut out[..m]);
        }
    }
    if per_node > 1 {
        refine_in_place(out, per_node);
    }
}

/// The flicker ladder for an Allan-deviation floor `instability`: the
/// correlation time (s) and stationary sd (m/s^2) of each Gauss-Markov term,
/// shortest first (derivation in the module documentation).
fn markov_ladder(instability: f64) -> [(f64, f64); N_MARKOV] {
    let rho = 10f64.sqrt();
    let variance = instability * instability * rho.ln() / (2.0 * std::f64::consts::LN_2);
    std::array::from_fn(|i| {
        let end = if i == 0 || i == N_MARKOV - 1 { rho / (rho - 1.0) } else { 1.0 };
        (T_FIRST * rho.powi(i as i32), (variance * end).sqrt())
    })
}

/// Adds x_k - x_0 of a stationary Gauss-Markov process (sd `sd`, one-step
/// correlation `a`) at the nodes of `grid`.
fn add_markov<R: Rng>(rng: &mut R, sd: f64, a: f64, grid: &mut [f64]) {
    let b = sd * (1.0 - a * a).sqrt();
    let (mut x, mut x0) = (0.0, 0.0);
    for_each_standard_normal(rng, grid.len(), |k, w| {
        if k == 0 {
            x0 = sd * w;
            x = x0;
        } else {
            x = a * x + b * w;
            grid[k] += x - x0;
        }
    });
}

/// Adds a random walk from 0 with steps of sd `step_sd` at the nodes of `grid`.
fn add_walk<R: Rng>(rng: &mut R, step_sd: f64, grid: &mut [f64]) {
    let mut w_sum = 0.0;
    for_each_standard_normal(rng, grid.len() - 1, |k, w| {
        w_sum += step_sd * w;
        grid[k + 1] += w_sum;
    });
}

/// Spreads the node values held at the start of `x` (node k at index k)
/// over all of `x` at `factor` points per node, by linear interpolation:
/// x[k factor + m] = node k + (node k+1 - node k) m / factor. Works from the
/// last node back, so each node is read before its slot is overwritten
/// (a segment's slots start at k factor >= k + 2 for k >= 1 when factor >= 2).
/// The nodes needed, `(x.len() - 1).div_ceil(factor) + 1`, must be there.
fn refine_in_place(x: &mut [f64], factor: usize) {
    let inv = 1.0 / factor as f64;
    let len = x.len();
    for k in (0..=(len - 1) / factor).rev() {
        let base = k * factor;
        let points = factor.min(len - base);
        let x0 = x[k];
        if points > 1 {
            let d = x[k + 1] - x0;
            for (m, slot) in x[base..base + points].iter_mut().enumerate().skip(1) {
                *slot = x0 + d * (m as f64 * inv);
            }
        }
        x[base] = x0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Overlapping Allan deviation of samples `y` at an averaging time of m
    /// samples (IEEE Std 1139-2008, via the cumulative sum).
    fn allan(y: &[f64], m: usize) -> f64 {
        let mut cum = Vec::with_capacity(y.len() + 1);
        cum.push(0.0);
        let mut s = 0.0;
        for v in y {
            s += v;
            cum.push(s);
        }
        let terms = y.len() + 1 - 2 * m;
        let sum: f64 = (0..terms)
            .map(|k| {
                let d = cum[k + 2 * m] - 2.0 * cum[k + m] + cum[k];
                d * d
            })
            .sum();
        (sum / (2.0 * (m * m) as f64 * terms as f64)).sqrt()
    }

    fn series(instability: f64, rrw: f64, dt: f64, n: usize, seed: u64) -> Vec<f64> {
        let mut out = vec![0.0; n];
        bias_series(instability, rrw, dt, &mut ChaCha8Rng::seed_from_u64(seed), &mut out);
        out
    }

    /// Averaging times, 4 per decade, in whole samples, from lo to hi s.
    fn taus(dt: f64, lo: f64, hi: f64) -> Vec<usize> {
        let decades = (hi / lo).log10();
        let k = (4.0 * decades).round() as i32;
        (0..=k).map(|i| (lo * 10f64.powf(decades * i as f64 / k as f64) / dt).round() as usize).collect()
    }

    #[test]
    fn zero_terms_give_zeros_and_draw_nothing() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut untouched = rng.clone();
        let mut out = vec![7.0; 1000];
        bias_series(0.0, 0.0, 1e-3, &mut rng, &mut out);
        assert!(out.iter().all(|&v| v == 0.0));
        assert_eq!(rng.random::<u64>(), untouched.random::<u64>());
        // Too short to change: one sample is b(0) = 0, and nothing is drawn.
        let mut one = [3.0];
        bias_series(1e-4, 1e-4, 1e-3, &mut rng, &mut one);
        assert_eq!(one, [0.0]);
        assert_eq!(rng.random::<u64>(), untouched.random::<u64>());
    }

    #[test]
    fn series_depends_on_the_stream_alone_and_starts_at_zero() {
        for dt in [1e-4, 1e-3, 0.1] {
            let a = series(2e-4, 1e-5, dt, 10_001, 3);
            assert_eq!(a, series(2e-4, 1e-5, dt, 10_001, 3));
            assert_ne!(a, series(2e-4, 1e-5, dt, 10_001, 4));
            assert_eq!(a[0], 0.0);
            assert!(a.iter().all(|v| v.is_finite()));
            assert!(a.iter().any(|&v| v != 0.0));
        }
    }

    #[test]
    fn extreme_steps_stay_finite() {
        // A step far below the fine grid (every grid capped at the record)
        // and far above every correlation time (each term exact per sample).
        for (dt, n) in [(1e-12, 10), (1e-9, 100_000), (100.0, 1000)] {
            let a = series(2e-4, 1e-5, dt, n, 8);
            assert!(a.iter().all(|v| v.is_finite()) && a[0] == 0.0 && a.iter().any(|&v| v != 0.0), "dt {dt}");
        }
    }

    #[test]
    fn series_is_linear_in_each_term() {
        // The same draws scale with the coefficients: the calibration is a
        // single factor, which the Allan tests below then check.
        let a = series(1e-4, 0.0, 1e-3, 5_000, 9);
        let b = series(3e-4, 0.0, 1e-3, 5_000, 9);
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(scale > 0.0 && a.iter().zip(&b).all(|(x, y)| (3.0 * x - y).abs() <= 1e-12 * scale));
    }

    /// The Allan deviation pooled (root mean Allan variance) over `runs`
    /// independent series, at averaging times of `ms` samples.
    fn pooled_allan(instability: f64, rrw: f64, dt: f64, n: usize, runs: u64, ms: &[usize]) -> Vec<f64> {
        let mut avar = vec![0.0; ms.len()];
        for seed in 0..runs {
            let y = series(instability, rrw, dt, n, 1000 + seed);
            for (v, &m) in avar.iter_mut().zip(ms) {
                *v += allan(&y, m).powi(2) / runs as f64;
            }
        }
        avar.into_iter().map(f64::sqrt).collect()
    }

    #[test]
    fn flicker_allan_deviation_is_flat_at_the_instability() {
        // 2e5 s at 10 Hz: one node per sample.
        let (b, dt) = (5e-4, 0.1);
        let y = series(b, 0.0, dt, 2_000_000, 1);
        for m in taus(dt, 1.0, 300.0) {
            let s = allan(&y, m);
            assert!((s / b - 1.0).abs() < 0.1, "tau {} s: {s} vs {b}", m as f64 * dt);
        }
    }

    #[test]
    fn rate_random_walk_allan_deviation_rises_as_k_sqrt_tau_over_3() {
        let (k, dt) = (2e-5, 0.1);
        let y = series(0.0, k, dt, 2_000_000, 6);
        for m in taus(dt, 1.0, 300.0) {
            let tau = m as f64 * dt;
            let expected = k * (tau / 3.0).sqrt();
            let s = allan(&y, m);
            assert!((s / expected - 1.0).abs() < 0.1, "tau {tau} s: {s} vs {expected}");
        }
    }

    #[test]
    fn both_terms_keep_their_allan_deviation_through_the_interpolated_grids() {
        // 4 kHz: 40 samples per fine node, every term interpolated; runs of
        // 250 s pooled.
        let (b, k, dt) = (5e-4, 2e-5, 2.5e-4);
        let ms = taus(dt, 0.5, 2.5);
        for (s, &m) in pooled_allan(b, 0.0, dt, 1_000_000, 8, &ms).iter().zip(&ms) {
            assert!((s / b - 1.0).abs() < 0.1, "flicker, tau {} s: {s} vs {b}", m as f64 * dt);
        }
        for (s, &m) in pooled_allan(0.0, k, dt, 1_000_000, 4, &ms).iter().zip(&ms) {
            let expected = k * (m as f64 * dt / 3.0).sqrt();
            assert!((s / expected - 1.0).abs() < 0.1, "walk, tau {} s: {s} vs {expected}", m as f64 * dt);
        }
        // Together (a walk that matters here, equal to the floor near
        // tau = 2 s) their Allan variances add.
        let k = 6e-4;
        for (s, &m) in pooled_allan(b, k, dt, 1_000_000, 4, &ms).iter().zip(&ms) {
            let expected = (b * b + k * k * m as f64 * dt / 3.0).sqrt();
            assert!((s / expected - 1.0).abs() < 0.1, "both, tau {} s: {s} vs {expected}", m as f64 * dt);
        }
    }

    #[test]
    fn ladder_allan_deviation_in_closed_form_is_flat_at_the_instability() {
        // The calibration itself, without sampling: the sum of the terms'
        // closed-form Allan variances s^2 g(tau / T).
        let g = |r: f64| 2.0 / r - (3.0 - 4.0 * (-r).exp() + (-2.0 * r).exp()) / (r * r);
        let b = 3e-4;
        let ladder = markov_ladder(b);
        let adev = |tau: f64| ladder.iter().map(|&(t, sd)| sd * sd * g(tau / t)).sum::<f64>().sqrt();
        for i in 0..=60 {
            let tau = 0.5 * 1000f64.powf(i as f64 / 60.0); // 0.5 s to 500 s
            assert!((adev(tau) / b - 1.0).abs() < 0.007, "tau {tau} s: {}", adev(tau) / b);
        }
        // Without the end terms' share of the missing ladder (all variances
        // equal) it would sag by over 3 % at both ends.
        let rho = 10f64.sqrt();
        let equal = |tau: f64| {
            let terms = ladder.iter().enumerate().map(|(i, &(t, sd))| {
                let end = if i == 0 || i == N_MARKOV - 1 { (rho - 1.0) / rho } else { 1.0 };
                end * sd * sd * g(tau / t)
            });
            terms.sum::<f64>().sqrt()
        };
        assert!(equal(0.5) / b < 0.97 && equal(500.0) / b < 0.97, "{} {}", equal(0.5) / b, equal(500.0) / b);
    }

    #[test]
    fn refining_interpolates_between_nodes() {
        let mut x = vec![0.0; 7];
        x[..3].copy_from_slice(&[1.0, 4.0, -2.0]);
        refine_in_place(&mut x, 3);
        let want = [1.0, 2.0, 3.0, 4.0, 2.0, 0.0, -2.0];
        assert!(x.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-12), "{x:?}");
    }
}
