//! The comparison metrics of profiler certification (AASHTO R 56 with
//! ASTM E950): the IRI filter and the IRI-filtered cross-correlation.
//!
//! **IRI filter** (ASTM E1926; Sayers 1995, "On the calculation of
//! International Roughness Index from longitudinal road profile", TRR 1501):
//! the profile's slope over a 250 mm moving average drives the golden
//! quarter car at 80 km/h; the output, one value per slope sample, is the
//! suspension's relative rate over the speed, `(z_s' - z_u') / v` (m/m).
//! Its mean absolute value is the IRI (times 1000, m/km). The filter, the
//! golden car and the IRI's sum have one home, [`crate::metrics::iri`].
//!
//! **Certification correlation** (Karamihas, "Development of cross
//! correlation for objective comparison of profiles", UMTRI 2002; Int. J.
//! Vehicle Design 36 (2/3), 2004; the method of ProVAL's profiler
//! certification and of AASHTO R 56 / ASTM E950-22): both profiles are
//! IRI-filtered and, at every lag `k` within `+-max_lag` samples, over the
//! samples the shifted series overlap (`m = n - |k|` pairs),
//!
//! ```text
//! rho(k) = S_ab / sqrt(S_aa S_bb)                 Pearson over the overlap
//! c(k)   = rho(k) * min(s_a, s_b) / max(s_a, s_b) amplitude penalty
//!        = S_ab / max(S_aa, S_bb)
//! score  = max over k of c(k)                     fraction; 1 = identical
//! ```
//!
//! with `S_ab = sum (a - mean a)(b - mean b)` over the overlap (its own
//! means) and `s` the overlap's standard deviations. The amplitude factor is
//! what makes a profiler that reads 0.7 times the road score 70 % where
//! Pearson gives 100 %. What we could confirm: the IRI filter as the
//! pre-filter, the lag search, and the penalty by the ratio of the smaller
//! to the larger standard deviation (as secondary sources quote
//! Karamihas 2004). Not verified against the primary text: whether the
//! means are removed per overlap (here: yes, as Pearson does), and whether
//! the ratio is taken at the lag of the largest `rho` or, as here, the
//! product is maximised (the two differ only in how the overlap's standard
//! deviations move with the lag, well below 0.1 % for lags of decimetres).
//! The pass thresholds (commonly quoted for R 56: 92 % repeatability, 90 %
//! accuracy) belong to the certification protocol, not to this module.

use crate::chain::filter::Lanes;
use crate::check;
use crate::error::{invalid, Error, Result};
use crate::metrics::compare::Metrics;
use crate::metrics::iri::{iri_filter, iri_of_filtered, iri_of_rates, Golden};

/// Default lag search of the certification correlation, m. Our choice (not
/// verified against ProVAL's default): the synchronisation error of a
/// photocell-triggered start is of the order of decimetres, and
/// `rpms.analysis.waveband_correlation` searches the same 0.5 m.
pub const DEFAULT_MAX_LAG_M: f64 = 0.5;

/// Certification cross-correlation of two profiles ALREADY IRI-filtered on
/// one grid, fraction (1 = identical): the largest amplitude-penalised
/// correlation over lags within `+-max_lag` samples (see the module
/// documentation). Symmetric in (a, b), bit for bit. A constant series
/// against a varying one scores 0 (it follows nothing of it, as the
/// project's Pearson correlation of a constant profile is 0). Refuses series
/// of unequal length, non-finite ones, two constant ones, and a lag search
/// that would leave less than half the record (or fewer than 2 samples)
/// overlapping.
pub fn filtered_correlation(a: &[f64], b: &[f64], max_lag: usize) -> Result<f64> {
    check_filtered(a, b, max_lag, "max_lag")?;
    let b: Vec<f64> = centred(b).into_iter().map(|[v]| v).collect();
    Ok(one_lane(&centred(a), &b, max_lag))
}

/// [`penalised_correlation`] of one lane, compiled for the widest vectors
/// the processor has (as the batch kernel is: the same operations, so the
/// same bits).
///
/// Not through [`crate::simd::widest`]: with the slices captured by a
/// closure the lag search compiles about 30 % slower (certification of
/// 100 devices on one thread, 2.2 s against 1.7 s); as functions of the
/// slices it keeps its vector loops.
fn one_lane(a: &[Lanes<1>], b: &[f64], max_lag: usize) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        fn avx512(a: &[Lanes<1>], b: &[f64], max_lag: usize) -> f64 {
            penalised_correlation(a, b, max_lag)[0]
        }
        #[target_feature(enable = "avx2")]
        fn avx2(a: &[Lanes<1>], b: &[f64], max_lag: usize) -> f64 {
            penalised_correlation(a, b, max_lag)[0]
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the processor has AVX-512F, checked just above.
            return unsafe { avx512(a, b, max_lag) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            return unsafe { avx2(a, b, max_lag) };
        }
    }
    penalised_correlation(a, b, max_lag)[0]
}

/// `iri_filter` both (m every `dx` m, one grid, equal lengths), then
/// [`filtered_correlation`] with `round(max_lag_m / dx)` samples; fraction.
pub fn certification_correlation(measured: &[f64], reference: &[f64], dx: f64, max_lag_m: f64) -> Result<f64> {
    Ok(standard_metrics(measured, reference, dx, max_lag_m)?.certification)
}

/// The standard metrics of one comparison, from one pass of the golden car
/// over each profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StandardMetrics {
    /// [`certification_correlation`], fraction.
    pub certification: f64,
    /// IRI of the measured profile, m/km (the bits of [`iri`](crate::metrics::iri::iri)'s total).
    pub iri_measured: f64,
    /// IRI of the reference profile, m/km.
    pub iri_reference: f64,
}

/// [`certification_correlation`] and both profiles' IRIs, each profile
/// filtered once (the IRI is the mean absolute filtered value).
pub fn standard_metrics(measured: &[f64], reference: &[f64], dx: f64, max_lag_m: f64) -> Result<StandardMetrics> {
    check::non_negative("max_lag_m", max_lag_m)?;
    if measured.len() != reference.len() {
        return Err(Error::Shape {
            name: "reference".into(),
            reason: format!("has {} samples, measured {}; pass the samples the two share", reference.len(), measured.len()),
        });
    }
    let m = iri_filter(measured, dx).map_err(|e| rename(e, "elevation", "measured"))?;
    let r = iri_filter(reference, dx).map_err(|e| rename(e, "elevation", "reference"))?;
    let max_lag = lag_samples(max_lag_m, dx);
    check_filtered(&m, &r, max_lag, "max_lag_m").map_err(|e| rename(rename(e, "a", "measured"), "b", "reference"))?;
    Ok(StandardMetrics {
        certification: filtered_correlation(&m, &r, max_lag)?,
        iri_measured: iri_of_filtered(&m),
        iri_reference: iri_of_filtered(&r),
    })
}

/// `max_lag_m` in samples of `dx`.
fn lag_samples(max_lag_m: f64, dx: f64) -> usize {
    (max_lag_m / dx).round() as usize
}

/// An error's parameter name `from` replaced by `to` (the caller's name for it).
fn rename(e: Error, from: &str, to: &str) -> Error {
    match e {
        Error::InvalidParameter { name, reason } if name == from => Error::InvalidParameter { name: to.into(), reason },
        Error::Shape { name, reason } if name == from => Error::Shape { name: to.into(), reason },
        e => e,
    }
}

/// What [`filtered_correlation`] refuses; `lag_name` names the lag search.
fn check_filtered(a: &[f64], b: &[f64], max_lag: usize, lag_name: &str) -> Result<()> {
    let n = a.len();
    if b.len() != n {
        return Err(Error::Shape { name: "b".into(), reason: format!("has {} samples, a has {n}; they must share one grid", b.len()) });
    }
    for (name, v) in [("a", a), ("b", b)] {
        check::all_finite(name, v)?;
    }
    if n < 2 || n - max_lag.min(n) < 2 || 2 * max_lag > n {
        return Err(invalid(
            lag_name,
            format!("a lag search of {max_lag} samples over a record of {n} leaves less than half of it (or fewer than 2 samples) overlapping; use a longer record or a shorter search"),
        ));
    }
    let constant = |v: &[f64]| v.windows(2).all(|w| w[0] == w[1]);
    if constant(a) && constant(b) {
        return Err(invalid("a", "is constant and so is the other series: no correlation of two constant series is defined"));
    }
    Ok(())
}

/// Each lane of `x` minus its mean (summed in sample order), so that the
/// overlap sums below do not lose the series' spread to a large offset.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lane loops over fixed K vectorise best
fn centre<const K: usize>(x: &mut [Lanes<K>]) {
    let mut sum = [0.0; K];
    for v in x.iter() {
        for l in 0..K {
            sum[l] += v[l];
        }
    }
    let mean: Lanes<K> = std::array::from_fn(|l| sum[l] / x.len() as f64);
    for v in x.iter_mut() {
        for l in 0..K {
            v[l] -= mean[l];
        }
    }
}

/// A series centred, as one lane.
fn centred(x: &[f64]) -> Vec<Lanes<1>> {
    let mut v: Vec<Lanes<1>> = x.as_chunks::<1>().0.to_vec();
    centre(&mut v);
    v
}

/// The full search over every lag ([`full_search`]): lags summed side by
/// side, at most: independent accumulators keep the adders busy (one lane: four AVX-512 vectors of lags; sixteen lanes: two
/// lags of two vectors each). Measured on the paper batch (1 thread): 1 lag
/// 10.8k runs/s, 2 lags 18.2k, 3 lags 6.6k, 4 lags 5.5k (wider blocks of
/// sixteen lanes spill).
const fn lag_block(k: usize) -> usize {
    if k == 1 { 32 } else { 2 }
}

/// The penalised correlation (module documentation) of each lane of `a`
/// with `b` (both centred, equal lengths, checked as [`check_filtered`]
/// does). Every sum runs in sample order and treats `a` and `b` alike, so a
/// lane's score does not depend on the other lanes, on which lags are
/// evaluated, nor (with one lane) on which series is `a`.
///
/// Not every lag's cross sum is computed: the score's maximum is that of
/// the full search, bit for bit, but lags that provably cannot reach it are
/// skipped (see [`LagSearch`]), which cuts the search to a fraction of its
/// lags on smooth (IRI-filtered) profiles.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lane loops over fixed K vectorise best
fn penalised_correlation<const K: usize>(a: &[Lanes<K>], b: &[f64], max_lag: usize) -> Lanes<K> {
    // One lane sums 32 lags to a pass, and every lag costs about as little
    // as a skipped one's bookkeeping; sixteen lanes sum two.
    if K == 1 {
        full_search(a, b, max_lag)
    } else {
        LagSearch::new(a, b, max_lag).best()
    }
}

/// Every lag's overlap statistics (cheap: running sums), and the cross
/// sums of the lags evaluated so far. Lag `s` (signed, `-max_lag..=max_lag`)
/// sits at index `s + max_lag`; `s >= 0` pairs `a[i + s]` with `b[i]`.
///
/// Why a lag can be skipped: the raw cross sum `R(s)` moves by at most `L`
/// from one lag to the next, with `L = |da| |b| + |db| |a| + max|a| max|b|`
/// per lane (Cauchy-Schwarz on the differenced series, plus the sample the
/// overlap loses), so between evaluated lags `s1 < s < s2` it stays below
/// `min(R(s1) + L (s - s1), R(s2) + L (s2 - s))`. Everything else in the
/// score (the overlap means and spreads) is known exactly at every lag, so
/// that bound on `R` bounds the score; a lag whose bound stays below the
/// best score found, with a margin far above the rounding of the sums, is
/// never its maximum. Lags on a coarse grid come first, then the others
/// outwards from lag 0, each evaluated only if some lane's bound still
/// reaches that lane's best.
struct LagSearch<'a, const K: usize> {
    a: &'a [Lanes<K>],
    b: &'a [f64],
    max_lag: usize,
    /// Per lag: [`overlap_stats`].
    stats: Vec<OverlapStats<K>>,
    /// Per lag: the raw cross sum, where evaluated.
    raw: Vec<Option<Lanes<K>>>,
    step: Lanes<K>,
    best: Lanes<K>,
}

/// Coarse grid of the lag search, lags.
const LAG_GRID: usize = 8;
/// Margin of the skip test, in score units: far above the rounding of sums
/// of a few thousand products (about 1e-12 of the score), far below any
/// difference that matters.
const SKIP_MARGIN: f64 = 1e-9;

impl<'a, const K: usize> LagSearch<'a, K> {
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn new(a: &'a [Lanes<K>], b: &'a [f64], max_lag: usize) -> Self {
        let bl: &[Lanes<1>] = b.as_chunks::<1>().0;
        let stats = overlap_stats(a, bl, max_lag);
        let (saa, sbb) = (stats[max_lag].0[1], stats[max_lag].1[1]);
        let (da, db) = (norm_of_steps(a), norm_of_steps(bl)[0]);
        let (ma, mb) = (max_abs(a), max_abs(bl)[0]);
        let (saa_norm, sbb_norm) = (saa.map(f64::sqrt), sbb[0].sqrt());
        // Rounded up a little: the bound must not fall short by rounding.
        let step = std::array::from_fn(|l| (da[l] * sbb_norm + db * saa_norm[l] + ma[l] * mb) * (1.0 + 1e-9));
        LagSearch { a, b, max_lag, stats, raw: vec![None; 2 * max_lag + 1], step, best: [f64::NEG_INFINITY; K] }
    }

    /// Per lane, the score of lag index `j` from its raw cross sum `sab`
    /// (the formula of [`score`]).
    #[inline(always)]
    fn scores(&self, j: usize, sab: &Lanes<K>) -> Lanes<K> {
        let (over_a, over_b, m) = &self.stats[j];
        let mut best = [f64::NEG_INFINITY; K];
        score(&mut best, sab, *over_a, *over_b, *m);
        best
    }

    /// Computes the cross sums of the lag indices `js` (ascending), two lags
    /// to a pass over the samples so that two sums per vector are in flight
    /// (one alone waits on its adder), and folds their scores into the best.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn evaluate(&mut self, js: &[usize]) {
        let z = self.max_lag;
        // Lags of each direction as lag samples, with their indices.
        let ahead: Vec<(usize, usize)> = js.iter().filter(|&&j| j >= z).map(|&j| (j - z, j)).collect();
        let behind: Vec<(usize, usize)> = js.iter().filter(|&&j| j < z).map(|&j| (z - j, j)).collect();
        let mut found: Vec<(usize, Lanes<K>)> = Vec::with_capacity(js.len());
        for (lags, lead_a) in [(ahead, true), (behind, false)] {
            for pair in lags.chunks(2) {
                let mut out = [[0.0; K]; 2];
                match (pair, lead_a) {
                    ([p, q], true) => lag_sums_at::<K, 2, true>(self.a, self.b, [p.0, q.0], &mut out),
                    ([p, q], false) => lag_sums_at::<K, 2, false>(self.a, self.b, [p.0, q.0], &mut out),
                    ([p], true) => lag_sums_at::<K, 1, true>(self.a, self.b, [p.0], &mut out[..1]),
                    ([p], false) => lag_sums_at::<K, 1, false>(self.a, self.b, [p.0], &mut out[..1]),
                    _ => unreachable!("chunks of two"),
                }
                found.extend(pair.iter().zip(out).map(|(&(_, j), sums)| (j, sums)));
            }
        }
        for (j, sums) in found {
            let c = self.scores(j, &sums);
            for l in 0..K {
                self.best[l] = self.best[l].max(c[l]);
            }
            self.raw[j] = Some(sums);
        }
    }

    /// Whether some lane's bound at lag index `j` still reaches its best.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn may_reach(&self, j: usize) -> bool {
        let left = (0..j).rev().find_map(|i| self.raw[i].map(|r| (j - i, r)));
        let right = (j + 1..self.raw.len()).find_map(|i| self.raw[i].map(|r| (i - j, r)));
        let mut bound = [f64::INFINITY; K];
        for (dist, r) in left.into_iter().chain(right) {
            for l in 0..K {
                bound[l] = bound[l].min(r[l] + self.step[l] * dist as f64);
            }
        }
        // The score rises with the cross sum (its denominator is positive,
        // or the score is 0), so the bound on the sum bounds the score.
        let c = self.scores(j, &bound);
        (0..K).any(|l| (c[l] + SKIP_MARGIN).partial_cmp(&self.best[l]) != Some(std::cmp::Ordering::Less))
    }

    #[inline(always)]
    fn best(mut self) -> Lanes<K> {
        let (lags, zero) = (self.raw.len(), self.max_lag);
        let coarse: Vec<usize> = (0..lags).filter(|&j| j.abs_diff(zero) % LAG_GRID == 0 || j == 0 || j + 1 == lags).collect();
        self.evaluate(&coarse);
        // Rounds: every lag whose bound still reaches the best, until none
        // does (each round only raises the best and tightens the bounds).
        loop {
            let todo: Vec<usize> = (0..lags).filter(|&j| self.raw[j].is_none() && self.may_reach(j)).collect();
            if todo.is_empty() {
                break;
            }
            self.evaluate(&todo);
        }
        self.best
    }
}

/// The penalised correlation by the full search over every lag, each lane
/// of `a`
/// with `b` (both centred, equal lengths, checked as [`check_filtered`]
/// does). Every sum runs in sample order and treats `a` and `b` alike, so a
/// lane's score does not depend on the other lanes, on how the lags are
/// blocked, nor (with one lane) on which series is `a`.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lane loops over fixed K vectorise best
fn full_search<const K: usize>(a: &[Lanes<K>], b: &[f64], max_lag: usize) -> Lanes<K> {
    let stats = overlap_stats(a, b.as_chunks::<1>().0, max_lag);
    let mut best = [f64::NEG_INFINITY; K];
    // Cross sums of lags 0..=max_lag with a leading (a[i + k] b[i]) and
    // of lags 1..=max_lag with b leading (a[i] b[i + k]).
    let ahead = cross_sums::<K, true>(a, b, max_lag);
    let behind = cross_sums::<K, false>(a, b, max_lag);
    for k in 0..=max_lag {
        let (over_a, over_b, m) = stats[max_lag + k];
        score(&mut best, &ahead[k], over_a, over_b, m);
        if k > 0 {
            let (over_a, over_b, m) = stats[max_lag - k];
            score(&mut best, &behind[k], over_a, over_b, m);
        }
    }
    best
}

/// A lag's overlap: (sum, sum of squares) of `a`'s and of `b`'s samples in
/// it, and its length.
type OverlapStats<const K: usize> = ([Lanes<K>; 2], [Lanes<1>; 2], f64);

/// Every lag's [`OverlapStats`], lag `s` (`-max_lag..=max_lag`) at index
/// `s + max_lag` (`s >= 0` pairs `a[i + s]` with `b[i]`): the totals less
/// the samples the lag leaves out, grown one sample per lag.
#[inline(always)]
fn overlap_stats<const K: usize>(a: &[Lanes<K>], bl: &[Lanes<1>], max_lag: usize) -> Vec<OverlapStats<K>> {
    let n = a.len();
    let (sa, saa) = sums(a);
    let (sb, sbb) = sums(bl);
    // The first k (head) and last k (tail) samples of each series.
    let (mut head_a, mut tail_a) = ([[0.0; K]; 2], [[0.0; K]; 2]);
    let (mut head_b, mut tail_b) = ([[0.0; 1]; 2], [[0.0; 1]; 2]);
    let mut stats = vec![([[0.0; K]; 2], [[0.0; 1]; 2], 0.0); 2 * max_lag + 1];
    for k in 0..=max_lag {
        if k > 0 {
            grow(&mut head_a, &a[k - 1]);
            grow(&mut tail_a, &a[n - k]);
            grow(&mut head_b, &bl[k - 1]);
            grow(&mut tail_b, &bl[n - k]);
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

/// Per lane, the Euclidean norm of the successive differences.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn norm_of_steps<const K: usize>(x: &[Lanes<K>]) -> Lanes<K> {
    let mut acc = [0.0; K];
    for w in x.windows(2) {
        for l in 0..K {
            let d = w[1][l] - w[0][l];
            acc[l] += d * d;
        }
    }
    acc.map(f64::sqrt)
}

/// Per lane, the largest magnitude.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn max_abs<const K: usize>(x: &[Lanes<K>]) -> Lanes<K> {
    let mut m = [0.0f64; K];
    for v in x {
        for l in 0..K {
            m[l] = m[l].max(v[l].abs());
        }
    }
    m
}

/// Per lane, the sum and the sum of squares.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn sums<const K: usize>(x: &[Lanes<K>]) -> (Lanes<K>, Lanes<K>) {
    let (mut s, mut s2) = ([0.0; K], [0.0; K]);
    for v in x {
        for l in 0..K {
            s[l] += v[l];
        }
        for l in 0..K {
            s2[l] += v[l] * v[l];
        }
    }
    (s, s2)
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

/// Folds the penalised correlation of one lag into `best`: `c = S_ab /
/// max(S_aa, S_bb)` from the overlap's raw sums (the inputs are centred, so
/// these differences lose nothing); 0 where both overlaps are constant.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn score<const K: usize>(best: &mut Lanes<K>, sab: &Lanes<K>, a: [Lanes<K>; 2], b: [Lanes<1>; 2], m: f64) {
    let (sb, sbb) = (b[0][0], b[1][0]);
    for l in 0..K {
        let cab = sab[l] - a[0][l] * sb / m;
        let caa = a[1][l] - a[0][l] * a[0][l] / m;
        let cbb = sbb - sb * sb / m;
        let den = caa.max(cbb);
        let c = if den > 0.0 { cab / den } else { 0.0 };
        best[l] = best[l].max(c);
    }
}

/// `sum_i a[i + k] b[i]` (`LEAD_A`) or `sum_i a[i] b[i + k]` per lane for
/// `k = 0..=max_lag`, each over its overlap in sample order, in blocks of
/// lags as wide as [`lag_block`] allows. Entry 0 of the `!LEAD_A` sums is
/// left 0 (lag 0 is counted once).
#[inline(always)]
fn cross_sums<const K: usize, const LEAD_A: bool>(a: &[Lanes<K>], b: &[f64], max_lag: usize) -> Vec<Lanes<K>> {
    let mut out = vec![[0.0; K]; max_lag + 1];
    let (mut k0, end) = (if LEAD_A { 0 } else { 1 }, max_lag + 1);
    macro_rules! blocks {
        ($($width:literal),*) => {$(
            while $width <= lag_block(K) && end - k0 >= $width {
                lag_sums::<K, $width, LEAD_A>(a, b, k0, &mut out[k0..k0 + $width]);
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
fn lag_sums<const K: usize, const B: usize, const LEAD_A: bool>(a: &[Lanes<K>], b: &[f64], k0: usize, out: &mut [Lanes<K>]) {
    let n = a.len();
    let mut acc = [[0.0; K]; B];
    // Every lag of the block overlaps over 0..common.
    let common = n - (k0 + B - 1);
    if LEAD_A {
        for (w, &bi) in a[k0..k0 + common + B - 1].windows(B).zip(&b[..common]) {
            let w = w.first_chunk::<B>().expect("windows of B");
            for j in 0..B {
                for l in 0..K {
                    acc[j][l] += w[j][l] * bi;
                }
            }
        }
    } else {
        for (w, ai) in b[k0..k0 + common + B - 1].windows(B).zip(&a[..common]) {
            let w = w.first_chunk::<B>().expect("windows of B");
            for j in 0..B {
                for l in 0..K {
                    acc[j][l] += ai[l] * w[j];
                }
            }
        }
    }
    for j in 0..B {
        let k = k0 + j;
        for i in common..n - k {
            for l in 0..K {
                acc[j][l] += if LEAD_A { a[i + k][l] * b[i] } else { a[i][l] * b[i + k] };
            }
        }
        out[j] = acc[j];
    }
}

/// The cross sums `sum_i a[i + k] b[i]` (`LEAD_A`) or `sum_i a[i] b[i + k]`
/// per lane for the `B` lags `ks` (any, each within the record), each over
/// its overlap in sample order into `out[..B]`: as [`lag_sums`] sums them,
/// whichever lags share a pass. Consecutive lags keep [`lag_sums`]: its
/// sliding window loads each sample once, and through this the one-lane
/// full search took twice as long.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn lag_sums_at<const K: usize, const B: usize, const LEAD_A: bool>(a: &[Lanes<K>], b: &[f64], ks: [usize; B], out: &mut [Lanes<K>]) {
    let n = a.len();
    let mut acc = [[0.0; K]; B];
    // Every lag overlaps over 0..common.
    let common = n - ks.iter().copied().max().unwrap_or(0);
    if LEAD_A {
        let shifted: [&[Lanes<K>]; B] = ks.map(|k| &a[k..k + common]);
        for i in 0..common {
            let bi = b[i];
            for j in 0..B {
                for l in 0..K {
                    acc[j][l] += shifted[j][i][l] * bi;
                }
            }
        }
    } else {
        let shifted: [&[f64]; B] = ks.map(|k| &b[k..k + common]);
        for i in 0..common {
            let ai = &a[i];
            for j in 0..B {
                for l in 0..K {
                    acc[j][l] += ai[l] * shifted[j][i];
                }
            }
        }
    }
    for j in 0..B {
        let k = ks[j];
        for i in common..n - k {
            for l in 0..K {
                acc[j][l] += if LEAD_A { a[i + k][l] * b[i] } else { a[i][l] * b[i + k] };
            }
        }
        out[j] = acc[j];
    }
}

/// A case's reference prepared for the batch's standard metrics: its
/// IRI-filtered series, the golden car and the lag search on its grid.
#[derive(Debug, Clone)]
pub(crate) struct StandardReference {
    /// The reference's samples (m) the filter ran over.
    len: usize,
    /// `iri_filter` of the reference (m/m), `len - base` values.
    filtered: Vec<f64>,
    golden: Golden,
    max_lag: usize,
    /// Over the whole filtered reference (a run's usual overlap): its IRI,
    /// m/km, and the series centred, made once rather than per run.
    iri: f64,
    centred: Vec<f64>,
}

/// The IRI (m/km) of a filtered series, and the series centred.
fn iri_and_centred(r: &[f64]) -> (f64, Vec<f64>) {
    (iri_of_filtered(r), centred(r).into_iter().map(|[v]| v).collect())
}

impl StandardReference {
    /// Refuses a reference (m every `dx` m) the IRI or the lag search of
    /// [`DEFAULT_MAX_LAG_M`] cannot use; `name` names it in the error.
    pub(crate) fn new(reference: &[f64], dx: f64, name: &str) -> Result<Self> {
        let golden = Golden::for_profile(reference, dx).map_err(|e| rename(e, "elevation", name))?;
        let filtered = iri_filter(reference, dx)?;
        let max_lag = lag_samples(DEFAULT_MAX_LAG_M, dx);
        check_filtered(&filtered, &filtered, max_lag, name).map_err(|e| rename(e, "a", name))?;
        let (iri, centred) = iri_and_centred(&filtered);
        Ok(StandardReference { len: reference.len(), filtered, golden, max_lag, iri, centred })
    }

    /// Sets each lane's `certification` and `iri_error` for the measured
    /// profiles `m` (m, on the reference's grid), over the samples profile
    /// and reference share, as the other metrics are: what
    /// [`certification_correlation`] and [`crate::metrics::iri::iri`] give on those
    /// samples, bit for bit. `m` is used as the filter's buffer (its
    /// contents are left undefined: the kernel's profile is final by then).
    /// Refuses a shared part too short for the index or the lag search (a
    /// run whose encoder shortened the record).
    #[inline(always)]
    pub(crate) fn add_metrics<const K: usize>(&self, m: &mut [Lanes<K>], metrics: &mut [Metrics; K]) -> Result<()> {
        let shared = m.len().min(self.len);
        self.golden.check_len(shared).map_err(|e| rename(e, "elevation", "distance"))?;
        let slopes = shared - self.golden.base;
        // A run shorter than the reference (its encoder shortened the
        // record) compares over its own part, prepared here.
        let part;
        let (iri_ref, rc) = if slopes == self.filtered.len() {
            (self.iri, &self.centred[..])
        } else {
            let r = &self.filtered[..slopes];
            check_filtered(r, r, self.max_lag, "distance")?;
            part = iri_and_centred(r);
            (part.0, &part.1[..])
        };
        let filtered = &mut m[..shared];
        self.golden.filter_in_place(filtered);
        let filtered = &mut filtered[..slopes];
        let iri = iri_of_rates(filtered);
        centre(filtered);
        let scores = penalised_correlation(filtered, rc, self.max_lag);
        for (x, (score, iri)) in metrics.iter_mut().zip(scores.iter().zip(iri)) {
            x.certification = *score;
            x.iri_error = (iri - iri_ref) / iri_ref;
        }
        Ok(())
    }
}

#[cfg(test)]
mod lag_search_tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A rough band-limited road, m, `n` samples at 1 cm.
    fn road(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let waves: Vec<(f64, f64, f64)> = (0..60)
            .map(|_| {
                let wavelength = 0.3 * (100.0f64).powf(rng.random::<f64>());
                (wavelength, 2e-3 * wavelength.powf(1.0), rng.random::<f64>() * std::f64::consts::TAU)
            })
            .collect();
        (0..n).map(|k| {
            let x = k as f64 * 0.01;
            waves.iter().map(|(l, a, p)| a * (std::f64::consts::TAU * x / l + p).sin()).sum()
        }).collect()
    }

    #[test]
    fn the_iri_of_the_filtered_series_is_the_iri_bit_for_bit() {
        for seed in 0..4 {
            let z = road(16_101, seed);
            let total = crate::metrics::iri::iri(&z, 0.01, None).unwrap().total;
            assert_eq!(iri_of_filtered(&iri_filter(&z, 0.01).unwrap()).to_bits(), total.to_bits(), "seed {seed}");
        }
    }

    /// Skipping lags gives the full search's scores bit for bit, on IRI
    /// filtered roads measured with scale errors, noise and shifts, one lane
    /// and sixteen.
    #[test]
    fn skipping_lags_gives_the_full_searchs_scores() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for seed in 0..6 {
            let n = 16_101;
            let truth = road(n, seed);
            let reference = iri_filter(&truth, 0.01).unwrap();
            let rc: Vec<f64> = centred(&reference).into_iter().map(|[v]| v).collect();
            let lanes: Vec<Lanes<16>> = {
                let measured: Vec<Vec<f64>> = (0..16)
                    .map(|l| {
                        let (gain, shift) = (1.0 + 0.2 * (rng.random::<f64>() - 0.5), l % 7);
                        let m: Vec<f64> = (0..n)
                            .map(|k| gain * truth[(k + shift).min(n - 1)] + 2e-4 * (rng.random::<f64>() - 0.5))
                            .collect();
                        iri_filter(&m, 0.01).unwrap()
                    })
                    .collect();
                let mut v: Vec<Lanes<16>> = (0..reference.len()).map(|k| std::array::from_fn(|l| measured[l][k])).collect();
                centre(&mut v);
                v
            };
            for max_lag in [0, 1, 7, 8, 50, 120] {
                let fast = penalised_correlation(&lanes, &rc, max_lag);
                let full = full_search(&lanes, &rc, max_lag);
                assert_eq!(fast.map(f64::to_bits), full.map(f64::to_bits), "seed {seed}, max lag {max_lag}");
                let one: Vec<Lanes<1>> = lanes.iter().map(|v| [v[3]]).collect();
                assert_eq!(LagSearch::new(&one, &rc, max_lag).best()[0].to_bits(), full_search(&one, &rc, max_lag)[0].to_bits());
                assert_eq!(full[3].to_bits(), full_search(&one, &rc, max_lag)[0].to_bits(), "a lane is itself");
            }
        }
    }
}
