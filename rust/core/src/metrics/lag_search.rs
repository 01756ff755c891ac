//! The lag search of the certification correlation
//! ([`crate::metrics::standards`]): the largest amplitude-penalised
//! correlation over every lag within `+-max_lag` samples, found either by
//! the full search of every lag or by evaluating a few lags exactly and
//! proving that no other lag can beat them. Both give the same bits.
//!
//! Series are in lanes: `a` holds `K` series side by side, `b` either one
//! series every lane is compared with (`KB = 1`: runs against their
//! reference) or one per lane (`KB = K`: pairs of runs). Every sum runs in
//! sample order and treats a lane alone, so a lane's score never depends
//! on the other lanes, on which lags are evaluated, or on how lags share a
//! pass over the samples.
//!
//! # Why a lag can be skipped
//!
//! Write the raw cross sum of lag `s` with `b` extended by zeros,
//! `R(s) = sum_j a[j] b[j - s]`, and split off a multiple `alpha` of the
//! reference's own autocorrelation `G(s) = sum_j b[j] b[j - s]` (prepared
//! once per reference; `alpha = 0` when it is not): `R = alpha G + E` with
//! `E(s) = sum_j r[j] b[j - s]`, `r = a - alpha b`. The second difference
//! of `E` is `sum_j r[j] D2[j - s]`, `D2` the second differences of the
//! zero-extended `b`, so by Cauchy-Schwarz
//!
//! ```text
//! |E(s+1) - 2 E(s) + E(s-1)| <= |r| |D2 interior| + (the at most two
//!                               products of r with b's end terms at s) = C(s)
//! ```
//!
//! and a sequence whose second difference is at least `-C` on `s1 < s < s2`
//! stays below the chord of its end values plus `C (s - s1)(s2 - s) / 2`
//! (the difference from that parabola is convex and 0 at both ends). With
//! `alpha = R(0) / G(0)` the residual `r` is what the run does not share
//! with the reference at lag 0, so on band-limited (IRI-filtered) profiles
//! `C` is a small fraction of the curvature of `alpha G` near its peak.
//! Everything else in the score (the overlap's sums and spreads) is known
//! at every lag, and the score rises with `R`, so the bound on `R` bounds
//! the score. A lag is skipped only when its bound, raised by a margin far
//! above the rounding of the sums, is at most the best score found: its
//! score, as the full search computes it, then cannot exceed the best, and
//! the maximum is the full search's, bit for bit. The search starts from
//! both ends and lag 0, and splits every interval whose bound still
//! reaches some lane's best at the lag where it reaches furthest.

use crate::chain::filter::Lanes;

/// A lag's overlap: (sum, sum of squares) of `a`'s and of `b`'s samples in
/// it, and its length.
pub(crate) type OverlapStats<const K: usize, const KB: usize> = ([Lanes<K>; 2], [Lanes<KB>; 2], f64);

/// The lane of `b` that lane `l` of `a` is compared with.
#[inline(always)]
const fn lane_of<const KB: usize>(l: usize) -> usize {
    if KB == 1 { 0 } else { l }
}

/// The full search over every lag, lags summed side by side at most this
/// many to a pass: independent accumulators keep the adders busy (one lane:
/// four AVX-512 vectors of lags; sixteen lanes: two lags of two vectors
/// each). Measured on the paper batch (1 thread): 1 lag 10.8k runs/s, 2
/// lags 18.2k, 3 lags 6.6k, 4 lags 5.5k (wider blocks of sixteen lanes
/// spill).
const fn lag_block(k: usize) -> usize {
    if k == 1 { 32 } else { 2 }
}

/// Lags a pass of the bounded search sums side by side: enough
/// accumulators to hide the adder's latency for narrow lanes, few enough
/// that wide ones stay in registers.
const fn evaluated_together(k: usize) -> usize {
    if k <= 8 { 4 } else { 2 }
}

/// The penalised correlation of each lane of `a` with `b` (both centred,
/// equal lengths, checked by the caller) by the full search over every lag.
#[inline(always)]
pub(crate) fn full_search<const K: usize, const KB: usize>(a: &[Lanes<K>], b: &[Lanes<KB>], max_lag: usize) -> Lanes<K> {
    let stats = overlap_stats(a, sums(a), b, sums(b), max_lag);
    let mut best = [f64::NEG_INFINITY; K];
    // Cross sums of lags 0..=max_lag with a leading (a[i + k] b[i]) and
    // of lags 1..=max_lag with b leading (a[i] b[i + k]).
    let ahead = cross_sums::<K, KB, true>(a, b, max_lag);
    let behind = cross_sums::<K, KB, false>(a, b, max_lag);
    for k in 0..=max_lag {
        fold(&mut best, &score(&ahead[k], &stats[max_lag + k]));
        if k > 0 {
            fold(&mut best, &score(&behind[k], &stats[max_lag - k]));
        }
    }
    best
}

/// A second series `b` (per lane of `b`, centred) prepared for searches
/// against it: its sum and sum of squares, what bounds the cross sums with
/// it between evaluated lags (the norm of its interior second differences
/// and its end terms, module documentation), and, for a reference prepared
/// once, its autocorrelation at every lag.
#[derive(Debug, Clone)]
pub(crate) struct Target<const KB: usize> {
    totals: (Lanes<KB>, Lanes<KB>),
    /// `|D2|` over samples `1..n - 1`, rounded up.
    interior: Lanes<KB>,
    /// `|b[0]|`, `|b[1] - 2 b[0]|`, `|b[n - 2] - 2 b[n - 1]|`, `|b[n - 1]|`.
    ends: [Lanes<KB>; 4],
    /// `G(s)` at index `s + max_lag` ([`Target::with_autocorrelation`]).
    autocorrelation: Option<Vec<f64>>,
}

impl<const KB: usize> Target<KB> {
    /// `b`'s curvature terms (at least 3 samples per lane).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // lane loops over fixed K vectorise best
    pub(crate) fn new(b: &[Lanes<KB>]) -> Self {
        let n = b.len();
        let mut acc = [0.0; KB];
        for w in b.windows(3) {
            for l in 0..KB {
                let d = w[0][l] - 2.0 * w[1][l] + w[2][l];
                acc[l] += d * d;
            }
        }
        let ends = [
            b[0].map(f64::abs),
            std::array::from_fn(|l| (b[1][l] - 2.0 * b[0][l]).abs()),
            std::array::from_fn(|l| (b[n - 2][l] - 2.0 * b[n - 1][l]).abs()),
            b[n - 1].map(f64::abs),
        ];
        Target { totals: sums(b), interior: acc.map(|v| v.sqrt() * (1.0 + 1e-9)), ends, autocorrelation: None }
    }
}

impl<const KB: usize> Target<KB> {
    /// The series' per-lane sum and sum of squares.
    pub(crate) fn totals(&self) -> (Lanes<KB>, Lanes<KB>) {
        self.totals
    }
}

impl Target<1> {
    /// With the autocorrelation of `b` over `+-max_lag`, so that searches
    /// against `b` bound only what a series does not share with it.
    pub(crate) fn with_autocorrelation(mut self, b: &[Lanes<1>], max_lag: usize) -> Self {
        let ahead = cross_sums::<1, 1, true>(b, b, max_lag);
        let behind = cross_sums::<1, 1, false>(b, b, max_lag);
        let g = (0..=2 * max_lag)
            .map(|j| if j >= max_lag { ahead[j - max_lag][0] } else { behind[max_lag - j][0] })
            .collect();
        self.autocorrelation = Some(g);
        self
    }
}

/// What bounds the cross sums of pairs of series that both follow one
/// reference `c` (centred, with its autocorrelation `G`): with
/// `a = alpha c + r_a` and `b = beta c + r_b` (any `alpha`, `beta` per
/// lane), `R = alpha beta G + E` and
///
/// ```text
/// E(s) = beta sum_j r_a[j] c[j - s] + sum_j a[j] r_b[j - s]
/// ```
///
/// so the second difference of `E` is bounded as for a run against `c`
/// (first term) plus a run against the residual `r_b` (second term), each
/// by its interior norms and its end terms at the lag. With `alpha` and
/// `beta` the series' projections on `c`, both residuals are what the runs
/// do not share with the reference, far smaller than the runs.
#[derive(Debug, Clone)]
pub(crate) struct Through<'a, const K: usize> {
    g: &'a [f64],
    /// `alpha beta` per lane.
    product: Lanes<K>,
    /// The bound on `|second difference of E|` from interior samples.
    interior: Lanes<K>,
    /// Per lag index, the end terms' part of that bound.
    ends: Vec<Lanes<K>>,
}

impl<'a, const K: usize> Through<'a, K> {
    /// For lanes `a` and `b` (centred, as long as `c`, at least 3 samples;
    /// `(sa, sb)` their sums of squares as [`sums`] adds them),
    /// the reference `c` and its `target` (with its autocorrelation over
    /// `max_lag`, else None), and each lane's projections `alpha` (of `a`)
    /// and `beta` (of `b`) on `c`. Every norm is raised by more than its
    /// rounding, so the bound holds for the computed sums.
    #[inline(always)]
    #[allow(clippy::needless_range_loop, clippy::too_many_arguments)]
    pub(crate) fn new(a: &[Lanes<K>], b: &[Lanes<K>], (sa, sb): (Lanes<K>, Lanes<K>), c: &[Lanes<1>], target: &'a Target<1>,
                      alpha: Lanes<K>, beta: Lanes<K>, max_lag: usize) -> Option<Self> {
        let g = target.autocorrelation.as_deref().filter(|g| g.len() == 2 * max_lag + 1)?;
        let n = a.len();
        if b.len() != n || c.len() != n || n < 3 || n <= 2 * max_lag {
            return None;
        }
        let (a, b, c) = (&a[..n], &b[..n], &c[..n]);
        let rb = |i: usize| -> Lanes<K> { std::array::from_fn(|l| b[i][l] - beta[l] * c[i][0]) };
        let ra = |i: usize| -> Lanes<K> { std::array::from_fn(|l| a[i][l] - alpha[l] * c[i][0]) };
        let add_square = |acc: &mut Lanes<K>, r: &Lanes<K>| (0..K).for_each(|l| acc[l] += r[l] * r[l]);
        // Both norms in one pass, even and odd samples summed apart: these
        // are bounds, raised below far beyond any order's rounding, so two
        // chains of adds per norm may hide the adder's latency.
        let (mut ra2, mut d2) = ([[0.0; K]; 2], [[0.0; K]; 2]);
        add_square(&mut ra2[0], &ra(0));
        add_square(&mut ra2[1], &ra(1));
        let (mut before, mut here) = (rb(0), rb(1));
        let mut i = 2;
        while i + 1 < n {
            let (next, after) = (rb(i), rb(i + 1));
            add_square(&mut d2[0], &std::array::from_fn(|l| before[l] - 2.0 * here[l] + next[l]));
            add_square(&mut d2[1], &std::array::from_fn(|l| here[l] - 2.0 * next[l] + after[l]));
            add_square(&mut ra2[0], &ra(i));
            add_square(&mut ra2[1], &ra(i + 1));
            (before, here) = (next, after);
            i += 2;
        }
        if i < n {
            add_square(&mut d2[0], &std::array::from_fn(|l| before[l] - 2.0 * here[l] + rb(i)[l]));
            add_square(&mut ra2[0], &ra(i));
        }
        let ra2: Lanes<K> = std::array::from_fn(|l| ra2[0][l] + ra2[1][l]);
        let d2: Lanes<K> = std::array::from_fn(|l| d2[0][l] + d2[1][l]);
        let sc = target.totals.1[0];
        // Absolute slack per lane on the residuals' samples and norms: a few
        // roundings of the magnitudes they are made from.
        let slack_a: Lanes<K> = std::array::from_fn(|l| 1e-12 * (sa[l].sqrt() + alpha[l].abs() * sc.sqrt()));
        let slack_b: Lanes<K> = std::array::from_fn(|l| 1e-12 * (sb[l].sqrt() + beta[l].abs() * sc.sqrt()));
        let raise = 1.0 + 1e-9;
        let interior = std::array::from_fn(|l| {
            let r_a = ra2[l].sqrt() * raise + slack_a[l];
            let d_b = d2[l].sqrt() * raise + slack_b[l];
            (beta[l].abs() * r_a * target.interior[0] + sa[l].sqrt() * raise * d_b) * raise
        });
        let (r0, r1, rn2, rn1) = (rb(0), rb(1), rb(n - 2), rb(n - 1));
        let eb: [Lanes<K>; 4] = [
            std::array::from_fn(|l| r0[l].abs() + slack_b[l]),
            std::array::from_fn(|l| (r1[l] - 2.0 * r0[l]).abs() + slack_b[l]),
            std::array::from_fn(|l| (rn2[l] - 2.0 * rn1[l]).abs() + slack_b[l]),
            std::array::from_fn(|l| rn1[l].abs() + slack_b[l]),
        ];
        let ec = target.ends.map(|e| e[0]);
        // |r_a| and |a| at sample i, raised by their rounding.
        let at = |i: usize| -> (Lanes<K>, Lanes<K>) {
            let r: Lanes<K> = std::array::from_fn(|l| {
                let (x, y) = (a[i][l], alpha[l] * c[i][0]);
                (x - y).abs() + 1e-12 * (x.abs() + y.abs())
            });
            (r, a[i].map(f64::abs))
        };
        // The end terms (one of c's, indexed 0..4, and the same of r_b) met
        // at samples i1 and i2 of a.
        let join = |(i1, e1): (usize, usize), (i2, e2): (usize, usize)| -> Lanes<K> {
            let ((r1, a1), (r2, a2)) = (at(i1), at(i2));
            std::array::from_fn(|l| {
                let through_c = beta[l].abs() * (r1[l] * ec[e1] + r2[l] * ec[e2]);
                let through_b = a1[l] * eb[e1][l] + a2[l] * eb[e2][l];
                (through_c + through_b) * raise
            })
        };
        let z = max_lag;
        let mut ends = vec![[0.0; K]; 2 * z + 1];
        ends[z] = join((0, 1), (n - 1, 2));
        for s in 1..=z {
            ends[z + s] = join((s - 1, 0), (s, 1));
            ends[z - s] = join((n - 1 - s, 2), (n - s, 3));
        }
        Some(Through { g, product: std::array::from_fn(|l| alpha[l] * beta[l]), interior, ends })
    }
}

/// Relative margin of the skip test, on `|a| |b|`: far above the rounding
/// of the sums (`n` times the unit round-off, about 1e-12 for a
/// certification section), far below any difference that matters.
const SKIP_MARGIN: f64 = 1e-9;

/// The penalised correlation of each lane of `a` (centred, its per-lane
/// sum and sum of squares `totals`, as [`sums`] adds them) with `b`
/// (centred, as long; `target` prepared from it, its autocorrelation, if
/// any, over this `max_lag`): the full search's scores, bit for bit, from
/// the few lags the bound cannot rule out. Lengths are checked by the
/// caller.
#[inline(always)]
pub(crate) fn bounded_search<const K: usize, const KB: usize>(
    a: &[Lanes<K>],
    totals: (Lanes<K>, Lanes<K>),
    b: &[Lanes<KB>],
    target: &Target<KB>,
    max_lag: usize,
) -> Lanes<K> {
    if max_lag < 2 {
        return full_search(a, b, max_lag);
    }
    let g = target.autocorrelation.as_deref().filter(|g| KB == 1 && g.len() == 2 * max_lag + 1);
    let s = Search::new(a, totals, b, target.totals, max_lag, g);
    search_from(s, |s| s.split_off(target))
}

/// [`bounded_search`] of pairs of series that both follow one reference:
/// lane `l` of `a` against lane `l` of `b` (as long, centred; `totals` each
/// one's per-lane sums as [`sums`] adds them), the residuals' curvature
/// bounded through the reference as `through` (made from these `a` and `b`
/// over this `max_lag`) prepared it. The full search's scores, bit for bit.
#[inline(always)]
pub(crate) fn bounded_search_through<const K: usize>(
    a: &[Lanes<K>],
    totals: (Lanes<K>, Lanes<K>),
    b: &[Lanes<K>],
    b_totals: (Lanes<K>, Lanes<K>),
    through: &Through<'_, K>,
    max_lag: usize,
) -> Lanes<K> {
    if max_lag < 2 || through.ends.len() != 2 * max_lag + 1 {
        return full_search(a, b, max_lag);
    }
    let s = Search::new(a, totals, b, b_totals, max_lag, Some(through.g));
    search_from(s, |s| s.take_through(through))
}

/// The bounded search's driver: both ends and lag 0 evaluated, the bound
/// set by `bound`, then every interval split where it still reaches.
#[inline(always)]
fn search_from<const K: usize, const KB: usize>(mut s: Search<'_, K, KB>, bound: impl FnOnce(&mut Search<'_, K, KB>)) -> Lanes<K> {
    let (last, zero) = (2 * s.max_lag, s.max_lag);
    s.evaluate(&[0, zero, last]);
    bound(&mut s);
    let mut gaps = vec![(0, zero), (zero, last)];
    while !gaps.is_empty() {
        let mut todo = Vec::with_capacity(gaps.len());
        let mut next = Vec::with_capacity(2 * gaps.len());
        for (lo, hi) in gaps {
            if let Some(j) = s.reaching(lo, hi) {
                todo.push(j);
                next.extend([(lo, j), (j, hi)]);
            }
        }
        todo.sort_unstable();
        s.evaluate(&todo);
        gaps = next.into_iter().filter(|&(lo, hi)| hi - lo >= 2).collect();
    }
    s.best
}

/// The state of a bounded search: per lag, the overlap statistics and the
/// cross sums evaluated so far; per lane, the best score and the residual's
/// curvature bound.
struct Search<'a, const K: usize, const KB: usize> {
    a: &'a [Lanes<K>],
    b: &'a [Lanes<KB>],
    max_lag: usize,
    stats: Vec<OverlapStats<K, KB>>,
    raw: Vec<Lanes<K>>,
    best: Lanes<K>,
    /// `alpha` per lane (0 without an autocorrelation) and `G` per lag.
    alpha: Lanes<K>,
    g: Option<&'a [f64]>,
    /// `|r| |D2 interior|` per lane, and the end terms per lag and lane.
    interior: Lanes<K>,
    ends: Vec<Lanes<K>>,
    /// Per lag and lane, what turns a bound on `E` into a bound on the
    /// score, `(E + base) scale`: `base` is `alpha G`, the skip test's
    /// margin and the overlap means' term, `scale` one over the score's
    /// denominator (0 where the score is 0 whatever the sums).
    base: Vec<Lanes<K>>,
    scale: Vec<Lanes<K>>,
}

impl<'a, const K: usize, const KB: usize> Search<'a, K, KB> {
    #[inline(always)]
    fn new(a: &'a [Lanes<K>], totals: (Lanes<K>, Lanes<K>), b: &'a [Lanes<KB>], b_totals: (Lanes<KB>, Lanes<KB>), max_lag: usize,
           g: Option<&'a [f64]>) -> Self {
        let stats = overlap_stats(a, totals, b, b_totals, max_lag);
        let lags = 2 * max_lag + 1;
        let scale = stats
            .iter()
            .map(|(over_a, over_b, m)| {
                std::array::from_fn(|l| {
                    let bl = lane_of::<KB>(l);
                    let caa = over_a[1][l] - over_a[0][l] * over_a[0][l] / m;
                    let cbb = over_b[1][bl] - over_b[0][bl] * over_b[0][bl] / m;
                    let den = caa.max(cbb);
                    if den > 0.0 { 1.0 / den } else { 0.0 }
                })
            })
            .collect();
        Search {
            a,
            b,
            max_lag,
            stats,
            raw: vec![[f64::NAN; K]; lags],
            best: [f64::NEG_INFINITY; K],
            alpha: [0.0; K],
            g,
            interior: [0.0; K],
            ends: vec![[0.0; K]; lags],
            base: vec![[0.0; K]; lags],
            scale,
        }
    }

    /// `G` at lag index `j` (0 without an autocorrelation).
    #[inline(always)]
    fn g(&self, j: usize) -> f64 {
        self.g.map_or(0.0, |g| g[j])
    }

    /// Sets `alpha` from lag 0's cross sums (once they are evaluated) and
    /// the residual's curvature bound per lane and lag.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn split_off(&mut self, target: &Target<KB>) {
        let (z, n) = (self.max_lag, self.a.len());
        let g0 = self.g(z);
        let saa = self.stats[z].0[1];
        for l in 0..K {
            let r0 = self.raw[z][l];
            let alpha = if g0 > 0.0 { r0 / g0 } else { 0.0 };
            // |r|^2 = |a|^2 - 2 alpha R(0) + alpha^2 G(0), raised by more
            // than its rounding (it may be a small difference).
            let r2 = saa[l] - 2.0 * alpha * r0 + alpha * alpha * g0 + 1e-9 * saa[l];
            self.alpha[l] = alpha;
            self.interior[l] = r2.max(0.0).sqrt() * target.interior[lane_of::<KB>(l)] * (1.0 + 1e-9);
        }
        self.set_base();
        let [e0, e1, e2, e3] = target.ends;
        // |r| at the samples that meet b's end terms at some lag: the
        // first and the last max_lag + 1, raised by more than their rounding.
        let residual = |j: usize| -> Lanes<K> {
            let (x, y) = (&self.a[j], &self.b[j]);
            std::array::from_fn(|l| {
                let (x, y) = (x[l], self.alpha[l] * y[lane_of::<KB>(l)]);
                (x - y).abs() + 1e-12 * (x.abs() + y.abs())
            })
        };
        let head: Vec<Lanes<K>> = (0..=z).map(residual).collect();
        let tail: Vec<Lanes<K>> = (n - 1 - z..n).map(residual).collect();
        // tail[i] is sample n - 1 - z + i.
        let last = |back: usize| &tail[z - back];
        let spread = |b: Lanes<KB>| -> Lanes<K> { std::array::from_fn(|l| b[lane_of::<KB>(l)]) };
        let (e0, e1, e2, e3) = (spread(e0), spread(e1), spread(e2), spread(e3));
        let join = |r1: &Lanes<K>, c1: &Lanes<K>, r2: &Lanes<K>, c2: &Lanes<K>| -> Lanes<K> {
            std::array::from_fn(|l| (r1[l] * c1[l] + r2[l] * c2[l]) * (1.0 + 1e-9))
        };
        // Lag s = j - z: the samples of r that meet b's end terms.
        self.ends[z] = join(&head[0], &e1, last(0), &e2);
        for s in 1..=z {
            self.ends[z + s] = join(&head[s - 1], &e0, &head[s], &e1);
            self.ends[z - s] = join(last(s), &e2, last(s - 1), &e3);
        }
    }

    /// The bound of pairs through their reference, as [`Through`] made it.
    #[inline(always)]
    fn take_through(&mut self, t: &Through<'_, K>) {
        self.alpha = t.product;
        self.interior = t.interior;
        self.ends.copy_from_slice(&t.ends);
        self.set_base();
    }

    /// `base` per lag and lane from `alpha` (with `G`) and the skip test's
    /// margin.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn set_base(&mut self) {
        let z = self.max_lag;
        let n_f = self.a.len() as f64;
        let (sbb, z_stats) = (self.stats[z].1[1], &self.stats[z]);
        let margin: Lanes<K> =
            std::array::from_fn(|l| (SKIP_MARGIN + 8.0 * n_f * f64::EPSILON) * (z_stats.0[1][l] * sbb[lane_of::<KB>(l)]).sqrt());
        let g = self.g;
        for (j, (base, (over_a, over_b, m))) in self.base.iter_mut().zip(&self.stats).enumerate() {
            // A bound, so a product with 1 / m serves (the margin covers it).
            let per = 1.0 / m;
            for l in 0..K {
                base[l] = self.alpha[l] * g.map_or(0.0, |g| g[j]) + margin[l] - over_a[0][l] * over_b[0][lane_of::<KB>(l)] * per;
            }
        }
    }

    /// The lag strictly between the evaluated `lo` and `hi` whose bound
    /// exceeds some lane's best furthest, if any does.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn reaching(&self, lo: usize, hi: usize) -> Option<usize> {
        let mut curv = self.interior;
        for j in lo + 1..hi {
            for l in 0..K {
                curv[l] = curv[l].max(self.interior[l] + self.ends[j][l]);
            }
        }
        let e_lo: Lanes<K> = std::array::from_fn(|l| self.raw[lo][l] - self.alpha[l] * self.g(lo));
        let e_hi: Lanes<K> = std::array::from_fn(|l| self.raw[hi][l] - self.alpha[l] * self.g(hi));
        let width = (hi - lo) as f64;
        let (mut at, mut furthest) = (None, 0.0);
        for j in lo + 1..hi {
            let (t, u) = ((j - lo) as f64, (hi - j) as f64);
            let (base, scale) = (&self.base[j], &self.scale[j]);
            let mut excess = [0.0; K];
            for l in 0..K {
                let chord = e_lo[l] + (e_hi[l] - e_lo[l]) * (t / width);
                excess[l] = (base[l] + chord + 0.5 * curv[l] * t * u) * scale[l] - self.best[l];
            }
            let most = excess.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if most > furthest {
                (at, furthest) = (Some(j), most);
            }
        }
        at
    }

    /// Computes the cross sums of the lag indices `js` (ascending), as
    /// many to a pass over the samples as [`evaluated_together`] allows, and
    /// folds their scores into the best.
    #[inline(always)]
    fn evaluate(&mut self, js: &[usize]) {
        let z = self.max_lag;
        let ahead: Vec<(usize, usize)> = js.iter().filter(|&&j| j >= z).map(|&j| (j - z, j)).collect();
        let behind: Vec<(usize, usize)> = js.iter().filter(|&&j| j < z).map(|&j| (z - j, j)).collect();
        for (lags, lead_a) in [(ahead, true), (behind, false)] {
            for group in lags.chunks(evaluated_together(K)) {
                let mut out = [[0.0; K]; 4];
                let ks: [usize; 4] = std::array::from_fn(|i| group.get(i).map_or(group[0].0, |p| p.0));
                macro_rules! sums {
                    ($b:literal) => {{
                        let ks: [usize; $b] = std::array::from_fn(|i| ks[i]);
                        if lead_a {
                            lag_sums_at::<K, KB, $b, true>(self.a, self.b, ks, &mut out[..$b]);
                        } else {
                            lag_sums_at::<K, KB, $b, false>(self.a, self.b, ks, &mut out[..$b]);
                        }
                    }};
                }
                match group.len() {
                    1 => sums!(1),
                    2 => sums!(2),
                    3 => sums!(3),
                    _ => sums!(4),
                }
                #[cfg(test)]
                tests::EVALUATED.with(|e| e.set(e.get() + group.len()));
                for (&(_, j), sums) in group.iter().zip(out) {
                    fold(&mut self.best, &score(&sums, &self.stats[j]));
                    self.raw[j] = sums;
                }
            }
        }
    }
}

/// Per lane, the larger of `best` and `c`.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn fold<const K: usize>(best: &mut Lanes<K>, c: &Lanes<K>) {
    for l in 0..K {
        best[l] = best[l].max(c[l]);
    }
}

/// The penalised correlation of one lag per lane, `c = S_ab / max(S_aa,
/// S_bb)` from the overlap's raw sums (the inputs are centred, so these
/// differences lose nothing); 0 where both overlaps are constant.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn score<const K: usize, const KB: usize>(sab: &Lanes<K>, stats: &OverlapStats<K, KB>) -> Lanes<K> {
    let (a, b, m) = stats;
    let mut c = [0.0; K];
    for l in 0..K {
        let bl = lane_of::<KB>(l);
        let (sb, sbb) = (b[0][bl], b[1][bl]);
        let cab = sab[l] - a[0][l] * sb / m;
        let caa = a[1][l] - a[0][l] * a[0][l] / m;
        let cbb = sbb - sb * sb / m;
        let den = caa.max(cbb);
        c[l] = if den > 0.0 { cab / den } else { 0.0 };
    }
    c
}

/// Every lag's [`OverlapStats`], lag `s` (`-max_lag..=max_lag`) at index
/// `s + max_lag` (`s >= 0` pairs `a[i + s]` with `b[i]`): each series'
/// totals ([`sums`]) less the samples the lag leaves out, grown one sample
/// per lag.
#[inline(always)]
fn overlap_stats<const K: usize, const KB: usize>(
    a: &[Lanes<K>],
    (sa, saa): (Lanes<K>, Lanes<K>),
    b: &[Lanes<KB>],
    (sb, sbb): (Lanes<KB>, Lanes<KB>),
    max_lag: usize,
) -> Vec<OverlapStats<K, KB>> {
    let n = a.len();
    // The first k (head) and last k (tail) samples of each series.
    let (mut head_a, mut tail_a) = ([[0.0; K]; 2], [[0.0; K]; 2]);
    let (mut head_b, mut tail_b) = ([[0.0; KB]; 2], [[0.0; KB]; 2]);
    let mut stats = vec![([[0.0; K]; 2], [[0.0; KB]; 2], 0.0); 2 * max_lag + 1];
    for k in 0..=max_lag {
        if k > 0 {
            grow(&mut head_a, &a[k - 1]);
            grow(&mut tail_a, &a[n - k]);
            grow(&mut head_b, &b[k - 1]);
            grow(&mut tail_b, &b[n - k]);
        }
        let m = (n - k) as f64;
        // a leads: a's overlap drops its head, b's its tail.
        stats[max_lag + k] = (overlap(&sa, &saa, &head_a), overlap(&sb, &sbb, &tail_b), m);
        if k > 0 {
            stats[max_lag - k] = (overlap(&sa, &saa, &tail_a), overlap(&sb, &sbb, &head_b), m);
        }
    }
    stats
}

/// Per lane, the sum and the sum of squares.
#[inline(always)]
pub(crate) fn sums<const K: usize>(x: &[Lanes<K>]) -> (Lanes<K>, Lanes<K>) {
    let mut acc = ([0.0; K], [0.0; K]);
    x.iter().for_each(|v| add_sample(&mut acc, v));
    acc
}

/// Adds a sample to per-lane (sum, sum of squares) as [`sums`] does.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub(crate) fn add_sample<const K: usize>((s, s2): &mut (Lanes<K>, Lanes<K>), v: &Lanes<K>) {
    for l in 0..K {
        s[l] += v[l];
    }
    for l in 0..K {
        s2[l] += v[l] * v[l];
    }
}

/// Adds a sample to running (sum, sum of squares).
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn grow<const K: usize>(acc: &mut [Lanes<K>; 2], v: &Lanes<K>) {
    for l in 0..K {
        acc[0][l] += v[l];
        acc[1][l] += v[l] * v[l];
    }
}

/// (sum, sum of squares) of a series' overlap: its totals less the samples
/// the lag leaves out.
#[inline(always)]
fn overlap<const K: usize>(s: &Lanes<K>, s2: &Lanes<K>, out: &[Lanes<K>; 2]) -> [Lanes<K>; 2] {
    [std::array::from_fn(|l| s[l] - out[0][l]), std::array::from_fn(|l| s2[l] - out[1][l])]
}

/// `sum_i a[i + k] b[i]` (`LEAD_A`) or `sum_i a[i] b[i + k]` per lane for
/// `k = 0..=max_lag`, each over its overlap in sample order, in blocks of
/// lags as wide as [`lag_block`] allows. Entry 0 of the `!LEAD_A` sums is
/// left 0 (lag 0 is counted once).
#[inline(always)]
fn cross_sums<const K: usize, const KB: usize, const LEAD_A: bool>(a: &[Lanes<K>], b: &[Lanes<KB>], max_lag: usize) -> Vec<Lanes<K>> {
    let mut out = vec![[0.0; K]; max_lag + 1];
    let (mut k0, end) = (if LEAD_A { 0 } else { 1 }, max_lag + 1);
    macro_rules! blocks {
        ($($width:literal),*) => {$(
            while $width <= lag_block(K) && end - k0 >= $width {
                lag_sums::<K, KB, $width, LEAD_A>(a, b, k0, &mut out[k0..k0 + $width]);
                k0 += $width;
            }
        )*};
    }
    blocks!(32, 16, 8, 4, 2, 1);
    out
}

/// The cross sums of the `B` lags `k0..k0 + B` into `out`.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn lag_sums<const K: usize, const KB: usize, const B: usize, const LEAD_A: bool>(
    a: &[Lanes<K>],
    b: &[Lanes<KB>],
    k0: usize,
    out: &mut [Lanes<K>],
) {
    let n = a.len();
    let mut acc = [[0.0; K]; B];
    // Every lag of the block overlaps over 0..common.
    let common = n - (k0 + B - 1);
    if LEAD_A {
        for (w, bi) in a[k0..k0 + common + B - 1].windows(B).zip(&b[..common]) {
            let w = w.first_chunk::<B>().expect("windows of B");
            for j in 0..B {
                for l in 0..K {
                    acc[j][l] += w[j][l] * bi[lane_of::<KB>(l)];
                }
            }
        }
    } else {
        for (w, ai) in b[k0..k0 + common + B - 1].windows(B).zip(&a[..common]) {
            let w = w.first_chunk::<B>().expect("windows of B");
            for j in 0..B {
                for l in 0..K {
                    acc[j][l] += ai[l] * w[j][lane_of::<KB>(l)];
                }
            }
        }
    }
    finish_sums::<K, KB, B, LEAD_A>(a, b, std::array::from_fn(|j| k0 + j), common, acc, out);
}

/// The cross sums `sum_i a[i + k] b[i]` (`LEAD_A`) or `sum_i a[i] b[i + k]`
/// per lane for the `B` lags `ks` (any, each within the record), each over
/// its overlap in sample order into `out[..B]`: as [`lag_sums`] sums them,
/// whichever lags share a pass. Consecutive lags keep [`lag_sums`]: its
/// sliding window loads each sample once, and through this the one-lane
/// full search took twice as long.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn lag_sums_at<const K: usize, const KB: usize, const B: usize, const LEAD_A: bool>(
    a: &[Lanes<K>],
    b: &[Lanes<KB>],
    ks: [usize; B],
    out: &mut [Lanes<K>],
) {
    let n = a.len();
    let mut acc = [[0.0; K]; B];
    // Every lag overlaps over 0..common.
    let common = n - ks.iter().copied().max().unwrap_or(0);
    if LEAD_A {
        let shifted: [&[Lanes<K>]; B] = ks.map(|k| &a[k..k + common]);
        for i in 0..common {
            let bi = &b[i];
            for j in 0..B {
                for l in 0..K {
                    acc[j][l] += shifted[j][i][l] * bi[lane_of::<KB>(l)];
                }
            }
        }
    } else {
        let shifted: [&[Lanes<KB>]; B] = ks.map(|k| &b[k..k + common]);
        for i in 0..common {
            let ai = &a[i];
            for j in 0..B {
                for l in 0..K {
                    acc[j][l] += ai[l] * shifted[j][i][lane_of::<KB>(l)];
                }
            }
        }
    }
    finish_sums::<K, KB, B, LEAD_A>(a, b, ks, common, acc, out);
}

/// Adds to the cross sums `acc` of the lags `ks` the samples of each
/// overlap past `common` (the lags share `0..common`), in sample order, and
/// writes them into `out[..B]`.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn finish_sums<const K: usize, const KB: usize, const B: usize, const LEAD_A: bool>(
    a: &[Lanes<K>],
    b: &[Lanes<KB>],
    ks: [usize; B],
    common: usize,
    mut acc: [Lanes<K>; B],
    out: &mut [Lanes<K>],
) {
    let n = a.len();
    for j in 0..B {
        let k = ks[j];
        for i in common..n - k {
            for l in 0..K {
                let bl = lane_of::<KB>(l);
                acc[j][l] += if LEAD_A { a[i + k][l] * b[i][bl] } else { a[i][l] * b[i + k][bl] };
            }
        }
        out[j] = acc[j];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::iri::iri_filter;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    thread_local! {
        /// Lags the bounded searches of this thread evaluated (per thread,
        /// so that tests running at once do not count each other's).
        pub(super) static EVALUATED: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    }

    /// A rough band-limited road, m, `n` samples at 1 cm.
    fn road(n: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
        let waves: Vec<(f64, f64, f64)> = (0..40)
            .map(|_| {
                let wavelength = 0.3 * (100.0f64).powf(rng.random::<f64>());
                (wavelength, 2e-3 * wavelength, rng.random::<f64>() * std::f64::consts::TAU)
            })
            .collect();
        (0..n)
            .map(|k| {
                let x = k as f64 * 0.01;
                waves.iter().map(|(l, a, p)| a * (std::f64::consts::TAU * x / l + p).sin()).sum()
            })
            .collect()
    }

    /// The road as a profiler reads it: scaled, shifted by `shift` samples
    /// (either way), with white noise and a slow drift, then IRI-filtered
    /// and centred, `n` samples.
    fn measured(truth: &[f64], n: usize, shift: isize, rng: &mut ChaCha8Rng) -> Vec<f64> {
        let gain = 1.0 + 0.2 * (rng.random::<f64>() - 0.5);
        let noise = 10f64.powf(-5.0 + 2.0 * rng.random::<f64>());
        let drift = 1e-3 * rng.random::<f64>();
        let start = (truth.len() - n) as isize / 2 + shift;
        let z: Vec<f64> = (0..n)
            .map(|k| {
                let x = k as f64 * 0.01;
                gain * truth[(start + k as isize) as usize] + noise * (rng.random::<f64>() - 0.5) + drift * (x / 7.0).sin()
            })
            .collect();
        centred(&iri_filter(&z, 0.01).unwrap())
    }

    fn centred(x: &[f64]) -> Vec<f64> {
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        x.iter().map(|v| v - mean).collect()
    }

    fn lanes<const K: usize>(series: &[Vec<f64>]) -> Vec<Lanes<K>> {
        (0..series[0].len()).map(|i| std::array::from_fn(|l| series[l % series.len()][i])).collect()
    }

    /// One case: a record length, a lag search, and the shifts of `count`
    /// measured series (within the window, some at its edge).
    fn case(rng: &mut ChaCha8Rng) -> (usize, usize, Vec<isize>) {
        let n = if rng.random::<f64>() < 0.15 { 16_101 } else { 1_200 + (rng.random::<f64>() * 5_000.0) as usize };
        let max_lag = [2, 3, 8, 20, 50, 50, 50, 120][(rng.random::<f64>() * 8.0) as usize];
        let shifts = (0..16)
            .map(|_| {
                let u = rng.random::<f64>();
                let m = max_lag as isize;
                if u < 0.2 { m } else if u < 0.3 { -m } else if u < 0.4 { m + 3 } else { ((rng.random::<f64>() - 0.5) * 0.5 * m as f64) as isize }
            })
            .collect();
        (n, max_lag, shifts)
    }

    /// Runs of one path (no lag between them) make pairs whose bound
    /// through the reference rules out more lags than the pairs' own: the
    /// reason certification takes it. Counts printed with `--nocapture`.
    #[test]
    fn pairs_of_one_path_need_fewer_lags_through_the_reference() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (n, max_lag) = (16_101, 50);
        let truth = road(n + 2 * max_lag + 600, &mut rng);
        let reference = centred(&iri_filter(&truth[(truth.len() - n) / 2..][..n], 0.01).unwrap());
        let runs: Vec<Vec<f64>> = (0..8).map(|_| measured(&truth, n, 0, &mut rng)).collect();
        let a: Vec<Lanes<8>> = lanes(&runs);
        let c: Vec<Lanes<1>> = lanes(std::slice::from_ref(&reference));
        let target = Target::new(&c).with_autocorrelation(&c, max_lag);
        let b: Vec<Lanes<8>> = lanes(&(0..8).map(|l| runs[(l + 1) % 8].clone()).collect::<Vec<_>>());
        let project = |x: &[Lanes<8>]| -> Lanes<8> {
            std::array::from_fn(|l| x.iter().zip(&c).map(|(v, c)| v[l] * c[0]).sum::<f64>() / target.totals.1[0])
        };
        let full = full_search(&a, &b, max_lag).map(f64::to_bits);
        let before = EVALUATED.with(std::cell::Cell::get);
        assert_eq!(bounded_search(&a, sums(&a), &b, &Target::new(&b), max_lag).map(f64::to_bits), full);
        let plain = EVALUATED.with(std::cell::Cell::get) - before;
        let through = Through::new(&a, &b, (sums(&a).1, sums(&b).1), &c, &target, project(&a), project(&b), max_lag).unwrap();
        let before = EVALUATED.with(std::cell::Cell::get);
        assert_eq!(bounded_search_through(&a, sums(&a), &b, sums(&b), &through, max_lag).map(f64::to_bits), full);
        let fewer = EVALUATED.with(std::cell::Cell::get) - before;
        eprintln!("eight pairs of one path: {plain} of {} lags bounded alone, {fewer} through the reference", 2 * max_lag + 1);
        assert!(fewer < plain, "{fewer} lags through the reference, {plain} alone");
    }

    /// The bounded search gives the full search's scores bit for bit: runs
    /// against a reference (with and without its autocorrelation) and
    /// pairs of runs (one second series per lane), on IRI-filtered roads
    /// measured with scale errors, noise, drift and shifts up to and past
    /// the search window's edge.
    #[test]
    fn the_bounded_search_gives_the_full_searchs_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let (mut pairs, mut evaluated, mut lags) = (0, 0, 0);
        let (mut plain_pairs, mut through_pairs) = (0, 0);
        for _ in 0..24 {
            let (n, max_lag, shifts) = case(&mut rng);
            let truth = road(n + 2 * max_lag + 600, &mut rng);
            let reference = centred(&iri_filter(&truth[(truth.len() - n) / 2..][..n], 0.01).unwrap());
            let runs: Vec<Vec<f64>> = shifts.iter().map(|&s| measured(&truth, n, s, &mut rng)).collect();
            let a: Vec<Lanes<16>> = lanes(&runs);
            let b: Vec<Lanes<1>> = lanes(std::slice::from_ref(&reference));
            let full = full_search(&a, &b, max_lag);
            let plain = Target::new(&b);
            let with_g = plain.clone().with_autocorrelation(&b, max_lag);
            let before = EVALUATED.with(std::cell::Cell::get);
            let fast = bounded_search(&a, sums(&a), &b, &with_g, max_lag);
            evaluated += EVALUATED.with(std::cell::Cell::get) - before;
            lags += 2 * max_lag + 1;
            assert_eq!(fast.map(f64::to_bits), full.map(f64::to_bits), "n {n}, max lag {max_lag}, shifts {shifts:?}");
            assert_eq!(bounded_search(&a, sums(&a), &b, &plain, max_lag).map(f64::to_bits), full.map(f64::to_bits));
            // Pairs: lane l against lane l + 1, and narrow lanes.
            let others: Vec<Vec<f64>> = (0..16).map(|l| runs[(l + 1) % 16].clone()).collect();
            let bl: Vec<Lanes<16>> = lanes(&others);
            let pair_full = full_search(&a, &bl, max_lag);
            let before = EVALUATED.with(std::cell::Cell::get);
            assert_eq!(bounded_search(&a, sums(&a), &bl, &Target::new(&bl), max_lag).map(f64::to_bits), pair_full.map(f64::to_bits));
            plain_pairs += EVALUATED.with(std::cell::Cell::get) - before;
            // The same pairs through the reference, with the runs'
            // projections on it and with poor ones.
            let project = |x: &[Lanes<16>]| -> Lanes<16> {
                std::array::from_fn(|l| x.iter().zip(&b).map(|(v, c)| v[l] * c[0]).sum::<f64>() / with_g.totals.1[0])
            };
            let (alpha, beta) = (project(&a), project(&bl));
            let through = Through::new(&a, &bl, (sums(&a).1, sums(&bl).1), &b, &with_g, alpha, beta, max_lag).unwrap();
            let before = EVALUATED.with(std::cell::Cell::get);
            let fast = bounded_search_through(&a, sums(&a), &bl, sums(&bl), &through, max_lag);
            through_pairs += EVALUATED.with(std::cell::Cell::get) - before;
            assert_eq!(fast.map(f64::to_bits), pair_full.map(f64::to_bits), "through: n {n}, max lag {max_lag}, shifts {shifts:?}");
            let off = Through::new(&a, &bl, (sums(&a).1, sums(&bl).1), &b, &with_g, alpha.map(|v| 0.7 * v), beta.map(|v| 1.2 * v + 0.1), max_lag).unwrap();
            assert_eq!(bounded_search_through(&a, sums(&a), &bl, sums(&bl), &off, max_lag).map(f64::to_bits), pair_full.map(f64::to_bits));
            let a4: Vec<Lanes<4>> = lanes(&runs[..4]);
            let b4: Vec<Lanes<4>> = lanes(&others[..4]);
            assert_eq!(bounded_search(&a4, sums(&a4), &b4, &Target::new(&b4), max_lag).map(f64::to_bits), full_search(&a4, &b4, max_lag).map(f64::to_bits));
            assert_eq!(pair_full[..4].iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                       full_search(&a4, &b4, max_lag).map(f64::to_bits).to_vec(), "a lane is itself");
            pairs += 16 * 5 + 4;
        }
        eprintln!("{pairs} pairs; the bounded search evaluated {evaluated} of {lags} lags against the reference, \
                   {plain_pairs} for pairs alone, {through_pairs} for pairs through the reference");

        // Sixteen lanes of scattered shifts (a fifth of them at the window's
        // edge) share one set of lags, so this is the search at its worst.
        assert!(evaluated * 3 < lags, "{evaluated} of {lags} lags evaluated");
    }
}
