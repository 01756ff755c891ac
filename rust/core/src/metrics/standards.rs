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

use std::mem::MaybeUninit;

use crate::chain::filter::Lanes;
use crate::check;
use crate::error::{invalid, Error, Result};
use crate::metrics::compare::Metrics;
use crate::metrics::iri::{iri_filter, iri_of_filtered, Golden};
use crate::metrics::lag_search::{add_sample, bounded_search, bounded_search_through, full_search, Target, Through};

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
    Ok(one_lane(&centred(a), &centred(b), max_lag))
}

/// [`filtered_correlation`] of each pair `(a, b)` (equal lengths within a
/// pair), the same bits: pairs of one length go sixteen side by side
/// through the bounded lag search ([`bounded_search`]), which evaluates a
/// few lags of the sixteen together where one pair alone needs every lag.
/// Refuses what [`filtered_correlation`] refuses, naming the pair.
pub fn filtered_correlations(pairs: &[(&[f64], &[f64])], max_lag: usize) -> Result<Vec<f64>> {
    let mut checked = std::collections::HashSet::new();
    for (i, (a, b)) in pairs.iter().enumerate() {
        let finite = |name: &str, v: &[f64]| if checked.insert((v.as_ptr(), v.len())) { check::all_finite(name, v) } else { Ok(()) };
        check_pair(a, b, max_lag, "max_lag", finite)
            .map_err(|e| rename(rename(e, "a", &format!("pairs[{i}].a")), "b", &format!("pairs[{i}].b")))?;
    }
    let mut order: Vec<usize> = (0..pairs.len()).collect();
    order.sort_by_key(|&i| pairs[i].0.len());
    let mut out = vec![0.0; pairs.len()];
    for same in order.chunk_by(|&i, &j| pairs[i].0.len() == pairs[j].0.len()) {
        for block in same.chunks(PAIR_LANES) {
            let scores = sixteen_pairs(&block.iter().map(|&i| pairs[i]).collect::<Vec<_>>(), max_lag);
            for (&i, score) in block.iter().zip(scores) {
                out[i] = score;
            }
        }
    }
    Ok(out)
}

/// Pairs a bounded search takes side by side.
const PAIR_LANES: usize = 16;

/// Up to [`PAIR_LANES`] checked pairs of one length, centred in lanes (the
/// last pair repeated in the lanes left over) and searched; the first
/// `pairs.len()` scores are theirs. Compiled for the widest vectors the
/// processor has, as [`one_lane`] is and for its reason.
fn sixteen_pairs(pairs: &[(&[f64], &[f64])], max_lag: usize) -> Lanes<PAIR_LANES> {
    let n = pairs[0].0.len();
    let pick = |l: usize| pairs[l.min(pairs.len() - 1)];
    // Tiles of samples, so that the lanes written stay in the first-level
    // cache while each series fills its lane.
    let lanes = |side: [&[f64]; PAIR_LANES]| -> Vec<Lanes<PAIR_LANES>> {
        let mut out = vec![[0.0; PAIR_LANES]; n];
        for (t, tile) in out.chunks_mut(64).enumerate() {
            for (l, series) in side.iter().enumerate() {
                for (v, &x) in tile.iter_mut().zip(&series[64 * t..]) {
                    v[l] = x;
                }
            }
        }
        out
    };
    let mut a = lanes(std::array::from_fn(|l| pick(l).0));
    let mut b = lanes(std::array::from_fn(|l| pick(l).1));
    #[inline(always)]
    fn search(a: &mut [Lanes<PAIR_LANES>], b: &mut [Lanes<PAIR_LANES>], max_lag: usize) -> Lanes<PAIR_LANES> {
        let totals = centre(a);
        centre(b);
        bounded_search(a, totals, b, &Target::new(b), max_lag)
    }
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        fn avx512(a: &mut [Lanes<PAIR_LANES>], b: &mut [Lanes<PAIR_LANES>], max_lag: usize) -> Lanes<PAIR_LANES> {
            search(a, b, max_lag)
        }
        #[target_feature(enable = "avx2")]
        fn avx2(a: &mut [Lanes<PAIR_LANES>], b: &mut [Lanes<PAIR_LANES>], max_lag: usize) -> Lanes<PAIR_LANES> {
            search(a, b, max_lag)
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the processor has AVX-512F, checked just above.
            return unsafe { avx512(&mut a, &mut b, max_lag) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            return unsafe { avx2(&mut a, &mut b, max_lag) };
        }
    }
    search(&mut a, &mut b, max_lag)
}

/// [`full_search`] of one lane, compiled for the widest vectors the
/// processor has (as the batch kernel is: the same operations, so the same
/// bits). One lane sums 32 lags to a pass over the samples, so that every
/// lag costs less than a bounded search's bookkeeping: the bounded search
/// pays for lanes side by side ([`bounded_search`]).
///
/// Not through [`crate::simd::widest`]: with the slices captured by a
/// closure the lag search compiles about 30 % slower (certification of
/// 100 devices on one thread, 2.2 s against 1.7 s); as functions of the
/// slices it keeps its vector loops.
fn one_lane(a: &[Lanes<1>], b: &[Lanes<1>], max_lag: usize) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        fn avx512(a: &[Lanes<1>], b: &[Lanes<1>], max_lag: usize) -> f64 {
            full_search(a, b, max_lag)[0]
        }
        #[target_feature(enable = "avx2")]
        fn avx2(a: &[Lanes<1>], b: &[Lanes<1>], max_lag: usize) -> f64 {
            full_search(a, b, max_lag)[0]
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
    full_search(a, b, max_lag)[0]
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
    check_pair(a, b, max_lag, lag_name, check::all_finite)
}

/// [`check_filtered`] with `finite(name, series)` checking each series'
/// values, so that a series in many pairs is checked once.
fn check_pair(a: &[f64], b: &[f64], max_lag: usize, lag_name: &str, mut finite: impl FnMut(&str, &[f64]) -> Result<()>) -> Result<()> {
    let n = a.len();
    if b.len() != n {
        return Err(Error::Shape { name: "b".into(), reason: format!("has {} samples, a has {n}; they must share one grid", b.len()) });
    }
    for (name, v) in [("a", a), ("b", b)] {
        finite(name, v)?;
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
/// overlap sums of the lag search do not lose the series' spread to a
/// large offset; returns the centred lanes' sums and sums of squares.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lane loops over fixed K vectorise best
pub(crate) fn centre<const K: usize>(x: &mut [Lanes<K>]) -> (Lanes<K>, Lanes<K>) {
    let mut sum = [0.0; K];
    for v in x.iter() {
        for l in 0..K {
            sum[l] += v[l];
        }
    }
    centre_with(x, sum)
}

/// [`centre`] of lanes whose sums (in sample order) are `sum`.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn centre_with<const K: usize>(x: &mut [Lanes<K>], sum: Lanes<K>) -> (Lanes<K>, Lanes<K>) {
    let mean: Lanes<K> = std::array::from_fn(|l| sum[l] / x.len() as f64);
    let mut totals = ([0.0; K], [0.0; K]);
    for v in x.iter_mut() {
        for l in 0..K {
            v[l] -= mean[l];
        }
        add_sample(&mut totals, v);
    }
    totals
}

/// A certification section's IRI-filtered reference prepared once for the
/// comparisons of many runs with it and with each other
/// ([`CentredRuns::scores`]): centred, with its autocorrelation over the
/// lag search.
#[derive(Debug, Clone)]
pub(crate) struct CertificationReference {
    centred: Vec<Lanes<1>>,
    target: Target<1>,
    max_lag: usize,
}

impl CertificationReference {
    /// `filtered` (m/m) for searches of `max_lag` samples; None when it is
    /// too short for them, or not finite, or constant (its comparisons
    /// then take [`filtered_correlations`], which names what is wrong).
    pub(crate) fn new(filtered: &[f64], max_lag: usize) -> Option<Self> {
        check_filtered(filtered, filtered, max_lag, "max_lag").ok()?;
        if filtered.len() < 3 || filtered.windows(2).all(|w| w[0] == w[1]) {
            return None;
        }
        let centred = centred(filtered);
        let target = Target::new(&centred).with_autocorrelation(&centred, max_lag);
        Some(CertificationReference { centred, target, max_lag })
    }
}

/// Runs side by side that certification compares with their reference
/// and with each other, centred in lanes of [`RUN_LANES`] (the lanes left
/// over repeat the group's first run), with each run's projection on the
/// reference.
pub(crate) struct CentredRuns<'a> {
    reference: &'a CertificationReference,
    groups: Vec<Vec<Lanes<RUN_LANES>>>,
    /// Each group's per-lane sums and sums of squares, as [`sums`](crate::metrics::lag_search::sums) adds
    /// them from its centred lanes (centring adds them on the way).
    totals: Vec<(Lanes<RUN_LANES>, Lanes<RUN_LANES>)>,
    alpha: Vec<f64>,
}

/// Runs a group of [`CentredRuns`] holds.
const RUN_LANES: usize = 8;

thread_local! {
    /// [`CentredRuns::scores`]' two series of lanes, reused on each thread.
    #[allow(clippy::type_complexity)]
    static PAIRED: std::cell::RefCell<(Vec<Lanes<RUN_LANES>>, Vec<Lanes<RUN_LANES>>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
}

impl<'a> CentredRuns<'a> {
    /// `runs` (IRI-filtered, m/m) for comparison with `reference` by
    /// [`CentredRuns::scores`]; None unless every run is as long as the
    /// reference, finite and not constant (the comparisons then take
    /// [`filtered_correlations`] on the samples each pair shares).
    pub(crate) fn new(runs: &[&[f64]], reference: &'a CertificationReference) -> Option<Self> {
        let n = reference.centred.len();
        if runs.is_empty() || runs.iter().any(|r| r.len() != n || !r.iter().all(|v| v.is_finite()) || r.iter().all(|&v| v == r[0])) {
            return None;
        }
        let (groups, totals): (Vec<Vec<Lanes<RUN_LANES>>>, Vec<_>) = runs
            .chunks(RUN_LANES)
            .map(|group| {
                let series: [&[f64]; RUN_LANES] = std::array::from_fn(|l| &group[if l < group.len() { l } else { 0 }][..n]);
                let mut lanes: Vec<Lanes<RUN_LANES>> = (0..n).map(|k| series.map(|s| s[k])).collect();
                let totals = centre(&mut lanes);
                (lanes, totals)
            })
            .unzip();
        let alpha = Self::projections(&groups, runs.len(), reference);
        Some(CentredRuns { reference, groups, totals, alpha })
    }

    /// The runs of the golden car's lanes `rates` (the first `used` lanes
    /// are the runs, the rest repeat the first; `sum` each lane's sum of
    /// rates in sample order), centred in place, as [`CentredRuns::new`]
    /// of the runs; the buffer back (its values unspecified) where that
    /// would give None.
    pub(crate) fn from_lanes(rates: Vec<Lanes<RUN_LANES>>, sum: Lanes<RUN_LANES>, used: usize,
                             reference: &'a CertificationReference) -> std::result::Result<Self, Vec<Lanes<RUN_LANES>>> {
        // Its pass over the lanes compiled for the widest vectors (the same bits).
        crate::simd::widest(#[inline(always)] || Self::lanes_centred(rates, sum, used, reference))
    }

    /// [`CentredRuns::from_lanes`], inlined into each instruction set's copy:
    /// one pass centres the lanes (as [`centre_with`]), adds their sums (as
    /// [`add_sample`]) and projections (as [`CentredRuns::projections`]), in
    /// sample order, and tests what a lane may not be: not finite (exponent
    /// bits all set; a value that is not makes the mean and so every
    /// centred value not finite), or past the runs and not the first run's
    /// bits (equal lanes, equal sums: equal centred bits).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn lanes_centred(mut rates: Vec<Lanes<RUN_LANES>>, sum: Lanes<RUN_LANES>, used: usize,
                     reference: &'a CertificationReference) -> std::result::Result<Self, Vec<Lanes<RUN_LANES>>> {
        let n = reference.centred.len();
        if rates.len() != n || used == 0 || used > RUN_LANES || (0..used).any(|l| rates.iter().all(|v| v[l] == rates[0][l])) {
            return Err(rates);
        }
        const EXPONENT: u64 = check::EXPONENT_BITS;
        let repeat: [u64; RUN_LANES] = std::array::from_fn(|l| if l >= used { u64::MAX } else { 0 });
        let (mut bad, mut moved) = ([0u64; RUN_LANES], [0u64; RUN_LANES]);
        let mean: Lanes<RUN_LANES> = std::array::from_fn(|l| sum[l] / n as f64);
        let mut totals = ([0.0; RUN_LANES], [0.0; RUN_LANES]);
        let mut dot = [0.0; RUN_LANES];
        for (v, c) in rates.iter_mut().zip(&reference.centred) {
            for l in 0..RUN_LANES {
                v[l] -= mean[l];
            }
            add_sample(&mut totals, v);
            let bits = v.map(f64::to_bits);
            for l in 0..RUN_LANES {
                dot[l] += v[l] * c[0];
                bad[l] |= u64::from(bits[l] & EXPONENT == EXPONENT);
                moved[l] |= (bits[l] ^ bits[0]) & repeat[l];
            }
        }
        if bad.iter().chain(&moved).any(|&b| b != 0) {
            return Err(rates);
        }
        let cc = reference.target.totals().1[0];
        let alpha = dot[..used].iter().map(|d| if cc > 0.0 { d / cc } else { 0.0 }).collect();
        Ok(CentredRuns { reference, groups: vec![rates], totals: vec![totals], alpha })
    }

    /// The centred lanes of [`CentredRuns::from_lanes`] (their buffer, to
    /// be filled again).
    pub(crate) fn into_lanes(mut self) -> Vec<Lanes<RUN_LANES>> {
        self.groups.swap_remove(0)
    }

    /// Each of the first `runs` runs' projection on the reference.
    #[allow(clippy::needless_range_loop)]
    fn projections(groups: &[Vec<Lanes<RUN_LANES>>], runs: usize, reference: &CertificationReference) -> Vec<f64> {
        let (c, cc) = (&reference.centred, reference.target.totals().1[0]);
        let mut alpha = Vec::with_capacity(runs);
        for (g, lanes) in groups.iter().enumerate() {
            let mut dot = [0.0; RUN_LANES];
            for (v, c) in lanes.iter().zip(c) {
                for l in 0..RUN_LANES {
                    dot[l] += v[l] * c[0];
                }
            }
            let used = (runs - g * RUN_LANES).min(RUN_LANES);
            alpha.extend(dot[..used].iter().map(|d| if cc > 0.0 { d / cc } else { 0.0 }));
        }
        alpha
    }

    /// Run `i`'s centred samples as (values, first index, stride), or the
    /// reference's for None.
    fn source(&self, i: Option<usize>) -> (&[f64], usize, usize) {
        match i {
            Some(i) => (self.groups[i / RUN_LANES].as_flattened(), i % RUN_LANES, RUN_LANES),
            None => (self.reference.centred.as_flattened(), 0, 1),
        }
    }

    /// Run `i`'s (or for None the reference's) sum and sum of squares, the
    /// bits [`sums`](crate::metrics::lag_search::sums) gives of its centred samples.
    fn totals_of(&self, i: Option<usize>) -> (f64, f64) {
        match i {
            Some(i) => {
                let (s, s2) = &self.totals[i / RUN_LANES];
                (s[i % RUN_LANES], s2[i % RUN_LANES])
            }
            None => {
                let (s, s2) = self.reference.target.totals();
                (s[0], s2[0])
            }
        }
    }

    /// [`CentredRuns::totals_of`] of each lane's series, as lanes.
    fn lane_totals(&self, series: [Option<usize>; RUN_LANES]) -> (Lanes<RUN_LANES>, Lanes<RUN_LANES>) {
        let each = series.map(|i| self.totals_of(i));
        (each.map(|t| t.0), each.map(|t| t.1))
    }

    /// The certification correlation of each of at most [`RUN_LANES`]
    /// comparisons `(i, j)`: run `i` against run `j`, or against the
    /// reference for None. The bits of [`filtered_correlation`] of the two
    /// series, from the bounded search with every pair's curvature bounded
    /// through the reference ([`Through`]).
    pub(crate) fn scores(&self, compared: &[(usize, Option<usize>)]) -> Vec<f64> {
        assert!(!compared.is_empty() && compared.len() <= RUN_LANES, "one group of comparisons");
        // The lanes past the comparisons repeat the last one.
        let pick = |l: usize| compared[l.min(compared.len() - 1)];
        let first = compared[0].0;
        let group = first / RUN_LANES;
        let in_lanes = first.is_multiple_of(RUN_LANES) && (0..RUN_LANES).all(|l| pick(l).0 == first + l.min(compared.len() - 1));
        let out = if compared.iter().all(|c| c.1.is_none()) && in_lanes && compared.len() == RUN_LANES {
            against_reference(&self.groups[group], self.totals[group], self.reference)
        } else {
            // Each thread's two series of lanes, kept from call to call: a
            // fresh pair of the record's length is megabytes zeroed and
            // faulted in for every group of comparisons.
            PAIRED.with_borrow_mut(|(a, b)| {
                let n = self.reference.centred.len();
                a.clear();
                b.clear();
                if compared.iter().all(|&(i, j)| i / RUN_LANES == group && j.is_none_or(|j| j / RUN_LANES == group)) {
                    // One group's lanes rearranged, a sample's row at a time.
                    let ia: [usize; RUN_LANES] = std::array::from_fn(|l| pick(l).0 % RUN_LANES);
                    let jb: [Option<usize>; RUN_LANES] = std::array::from_fn(|l| pick(l).1.map(|j| j % RUN_LANES));
                    // The reference as a ninth column of each row.
                    let jb: [usize; RUN_LANES] = jb.map(|j| j.unwrap_or(RUN_LANES));
                    rearranged(&self.groups[group], &self.reference.centred, ia, jb, a, b);
                } else {
                    let lanes = |side: [(&[f64], usize, usize); RUN_LANES], out: &mut Vec<Lanes<RUN_LANES>>| {
                        out.extend((0..n).map(|k| side.map(|(v, first, stride)| v[first + k * stride])));
                    };
                    lanes(std::array::from_fn(|l| self.source(Some(pick(l).0))), a);
                    lanes(std::array::from_fn(|l| self.source(pick(l).1)), b);
                }
                let alpha: Lanes<RUN_LANES> = std::array::from_fn(|l| self.alpha[pick(l).0]);
                let beta: Lanes<RUN_LANES> = std::array::from_fn(|l| pick(l).1.map_or(1.0, |j| self.alpha[j]));
                // The rearranged lanes' sums are their series' own: the
                // same samples added in the same order.
                let ta = self.lane_totals(std::array::from_fn(|l| Some(pick(l).0)));
                let tb = self.lane_totals(std::array::from_fn(|l| pick(l).1));
                search_through(a, ta, b, tb, self.reference, alpha, beta)
            })
        };
        out[..compared.len()].to_vec()
    }
}

/// `rows` rearranged over `a` (lane `l` of each row is lane `ia[l]`) and
/// `b` (lane `jb[l]`, or `reference` where that is [`RUN_LANES`]), one
/// output row per row both have.
fn rearranged(rows: &[Lanes<RUN_LANES>], reference: &[Lanes<1>], ia: [usize; RUN_LANES], jb: [usize; RUN_LANES],
              a: &mut Vec<Lanes<RUN_LANES>>, b: &mut Vec<Lanes<RUN_LANES>>) {
    let n = rows.len().min(reference.len());
    let (rows, reference) = (&rows[..n], &reference[..n]);
    a.clear();
    b.clear();
    a.reserve(n);
    b.reserve(n);
    let (to_a, to_b) = (&mut a.spare_capacity_mut()[..n], &mut b.spare_capacity_mut()[..n]);
    'written: {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            unsafe { rearranged_avx2(rows, reference, ia, jb, to_a, to_b) };
            break 'written;
        }
        rearranged_lanes(rows, reference, ia, jb, to_a, to_b);
    }
    // SAFETY: both wrote each of the first n rows, one per row of `rows`.
    unsafe {
        a.set_len(n);
        b.set_len(n);
    }
}

/// [`rearranged`] a lane at a time, into rows as long as `rows`.
fn rearranged_lanes(rows: &[Lanes<RUN_LANES>], reference: &[Lanes<1>], ia: [usize; RUN_LANES], jb: [usize; RUN_LANES],
                    to_a: &mut [MaybeUninit<Lanes<RUN_LANES>>], to_b: &mut [MaybeUninit<Lanes<RUN_LANES>>]) {
    for ((row, c), (a, b)) in rows.iter().zip(reference).zip(to_a.iter_mut().zip(to_b)) {
        let mut wide = [c[0]; RUN_LANES + 1];
        wide[..RUN_LANES].copy_from_slice(row);
        a.write(std::array::from_fn(|l| wide[ia[l] & 7]));
        b.write(std::array::from_fn(|l| wide[jb[l].min(RUN_LANES)]));
    }
}

/// [`rearranged_lanes`] four lanes to an instruction: each half of an output
/// row permutes both halves of the input row the same way, then takes each
/// lane from the half (or the reference) it names. Moves only, so the
/// same bits; lane by lane the compiler spilled the row and moved one lane
/// at a time.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn rearranged_avx2(rows: &[Lanes<RUN_LANES>], reference: &[Lanes<1>], ia: [usize; RUN_LANES], jb: [usize; RUN_LANES],
                   to_a: &mut [MaybeUninit<Lanes<RUN_LANES>>], to_b: &mut [MaybeUninit<Lanes<RUN_LANES>>]) {
    use std::arch::x86_64::*;
    let ia = ia.map(|i| i & 7);
    let jb = jb.map(|j| j.min(RUN_LANES));
    let a_words = [lane_words(ia, 0), lane_words(ia, 1)];
    let a_high = [lane_mask(&|l| ia[l] >= 4, 0), lane_mask(&|l| ia[l] >= 4, 1)];
    let b_words = [lane_words(jb, 0), lane_words(jb, 1)];
    let b_high = [lane_mask(&|l| jb[l] >= 4, 0), lane_mask(&|l| jb[l] >= 4, 1)];
    let b_reference = [lane_mask(&|l| jb[l] == RUN_LANES, 0), lane_mask(&|l| jb[l] == RUN_LANES, 1)];
    for ((row, c), (a, b)) in rows.iter().zip(reference).zip(to_a.iter_mut().zip(to_b)) {
        // SAFETY: a row is eight f64s, two loads of four.
        let (lo, hi) = unsafe { (_mm256_castpd_ps(_mm256_loadu_pd(row.as_ptr())), _mm256_castpd_ps(_mm256_loadu_pd(row.as_ptr().add(4)))) };
        let pick = |words: __m256i, high: __m256d| pick_half(lo, hi, words, high);
        let c = _mm256_set1_pd(c[0]);
        let (a, b) = (a.as_mut_ptr().cast::<f64>(), b.as_mut_ptr().cast::<f64>());
        for h in 0..2 {
            let b_half = _mm256_blendv_pd(pick(b_words[h], b_high[h]), c, b_reference[h]);
            // SAFETY: an output row is eight f64s, half h its lanes 4h..4h + 4.
            unsafe {
                _mm256_storeu_pd(a.add(4 * h), pick(a_words[h], a_high[h]));
                _mm256_storeu_pd(b.add(4 * h), b_half);
            }
        }
    }
}

/// Per half of an output row, the 32-bit words of lane `k[l] % 4` of a
/// half of the input row, for each lane `l` of that half.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn lane_words(k: [usize; RUN_LANES], h: usize) -> std::arch::x86_64::__m256i {
    let w = |e: usize| (2 * (k[4 * h + e / 2] % 4) + e % 2) as i32;
    std::arch::x86_64::_mm256_setr_epi32(w(0), w(1), w(2), w(3), w(4), w(5), w(6), w(7))
}

/// Per half of an output row, all ones in the lanes `l` where `take(l)`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn lane_mask(take: &dyn Fn(usize) -> bool, h: usize) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    let m = |e: usize| if take(4 * h + e) { -1 } else { 0 };
    _mm256_castsi256_pd(_mm256_setr_epi64x(m(0), m(1), m(2), m(3)))
}

/// Half an output row from an input row's halves `lo` and `hi`: each lane
/// permuted as `words` says from both, and taken from `hi` where `high`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn pick_half(lo: std::arch::x86_64::__m256, hi: std::arch::x86_64::__m256, words: std::arch::x86_64::__m256i,
             high: std::arch::x86_64::__m256d) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    _mm256_blendv_pd(_mm256_castps_pd(_mm256_permutevar8x32_ps(lo, words)), _mm256_castps_pd(_mm256_permutevar8x32_ps(hi, words)), high)
}

/// Lane `q` of each row of `out` becomes lane `pick[q]` of the same row
/// of `rows` where `take[q]`; the other lanes are kept. With `out` empty,
/// it is filled with a row per row of `rows`, every lane picked. Moves
/// only: the same bits.
pub(crate) fn pick_lanes(rows: &[Lanes<RUN_LANES>], pick: [usize; RUN_LANES], take: [bool; RUN_LANES], out: &mut Vec<Lanes<RUN_LANES>>) {
    let pick = pick.map(|p| p % RUN_LANES);
    let fresh = out.is_empty();
    assert!(fresh || out.len() == rows.len(), "a row of out per row of rows");
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above.
        return unsafe { pick_lanes_avx2(rows, pick, take, out, fresh) };
    }
    if fresh {
        out.extend(rows.iter().map(|v| pick.map(|p| v[p])));
    } else {
        out.iter_mut().zip(rows).for_each(|(row, v)| *row = std::array::from_fn(|q| if take[q] { v[pick[q]] } else { row[q] }));
    }
}

/// [`pick_lanes`] four lanes to an instruction, as [`rearranged_avx2`] does.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn pick_lanes_avx2(rows: &[Lanes<RUN_LANES>], pick: [usize; RUN_LANES], take: [bool; RUN_LANES], out: &mut Vec<Lanes<RUN_LANES>>,
                   fresh: bool) {
    use std::arch::x86_64::*;
    let words = [lane_words(pick, 0), lane_words(pick, 1)];
    let high = [lane_mask(&|l| pick[l] >= 4, 0), lane_mask(&|l| pick[l] >= 4, 1)];
    let taken = [lane_mask(&|l| fresh || take[l], 0), lane_mask(&|l| fresh || take[l], 1)];
    if fresh {
        out.reserve(rows.len());
    }
    let n = rows.len();
    let base = if fresh { out.spare_capacity_mut().as_mut_ptr().cast::<f64>() } else { out.as_mut_ptr().cast::<f64>() };
    for (i, row) in rows.iter().enumerate() {
        // SAFETY: a row is eight f64s, two loads of four; out has room for
        // n rows (reserved, or n rows long), row i at offset 8 i.
        unsafe {
            let (lo, hi) = (_mm256_castpd_ps(_mm256_loadu_pd(row.as_ptr())), _mm256_castpd_ps(_mm256_loadu_pd(row.as_ptr().add(4))));
            for h in 0..2 {
                let at = base.add(RUN_LANES * i + 4 * h);
                let picked = pick_half(lo, hi, words[h], high[h]);
                let kept = if fresh { picked } else { _mm256_blendv_pd(_mm256_loadu_pd(at), picked, taken[h]) };
                _mm256_storeu_pd(at, kept);
            }
        }
    }
    if fresh {
        // SAFETY: the first n rows of the spare capacity were written above.
        unsafe { out.set_len(n) };
    }
}

/// The certification correlations of `runs` (IRI-filtered, m/m, each as
/// long as `reference`) as a certification takes them: every run against
/// `reference`, then every pair `(i, j)`, `i < j`, in the order of the
/// loops `for i { for j in i + 1.. }`; each pair's bound through the
/// reference. The bits of [`filtered_correlation`] of each. None when this
/// path does not apply (lengths differ, a series is not finite or is
/// constant, or the lag search is too long for the record): the caller
/// then takes [`filtered_correlations`], which names what is wrong.
pub fn certification_correlations(runs: &[&[f64]], reference: &[f64], max_lag: usize) -> Option<Vec<f64>> {
    let prepared = CertificationReference::new(reference, max_lag)?;
    let centred = CentredRuns::new(runs, &prepared)?;
    Some(compared(runs.len()).chunks(RUN_LANES).flat_map(|g| centred.scores(g)).collect())
}

/// What certification compares among `runs` runs, in the order its means
/// sum: every run against the reference (None), then every pair `(i, j)`,
/// `i < j`, in the order of the loops `for i { for j in i + 1.. }`.
pub(crate) fn compared(runs: usize) -> Vec<(usize, Option<usize>)> {
    (0..runs).map(|i| (i, None)).chain((0..runs).flat_map(|i| (i + 1..runs).map(move |j| (i, Some(j))))).collect()
}

/// Lanes `a` against the reference (KB = 1, bounded through its
/// autocorrelation), compiled for the widest vectors the processor has.
fn against_reference(a: &[Lanes<RUN_LANES>], ta: Totals, r: &CertificationReference) -> Lanes<RUN_LANES> {
    #[inline(always)]
    fn search(a: &[Lanes<RUN_LANES>], ta: Totals, r: &CertificationReference) -> Lanes<RUN_LANES> {
        bounded_search(a, ta, &r.centred, &r.target, r.max_lag)
    }
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        fn avx512(a: &[Lanes<RUN_LANES>], ta: Totals, r: &CertificationReference) -> Lanes<RUN_LANES> {
            search(a, ta, r)
        }
        #[target_feature(enable = "avx2")]
        fn avx2(a: &[Lanes<RUN_LANES>], ta: Totals, r: &CertificationReference) -> Lanes<RUN_LANES> {
            search(a, ta, r)
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the processor has AVX-512F, checked just above.
            return unsafe { avx512(a, ta, r) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            return unsafe { avx2(a, ta, r) };
        }
    }
    search(a, ta, r)
}

/// Per lane, a series' sum and sum of squares as [`sums`](crate::metrics::lag_search::sums) adds them.
type Totals = (Lanes<RUN_LANES>, Lanes<RUN_LANES>);

/// The bounded search of lanes `a` against `b` through `reference` (`ta`
/// and `tb` their [`sums`](crate::metrics::lag_search::sums)), compiled for the widest vectors the processor
/// has (as [`one_lane`] is).
fn search_through(a: &[Lanes<RUN_LANES>], ta: Totals, b: &[Lanes<RUN_LANES>], tb: Totals, reference: &CertificationReference,
                  alpha: Lanes<RUN_LANES>, beta: Lanes<RUN_LANES>) -> Lanes<RUN_LANES> {
    #[inline(always)]
    fn search(a: &[Lanes<RUN_LANES>], ta: Totals, b: &[Lanes<RUN_LANES>], tb: Totals, r: &CertificationReference,
              alpha: Lanes<RUN_LANES>, beta: Lanes<RUN_LANES>) -> Lanes<RUN_LANES> {
        match Through::new(a, b, (ta.1, tb.1), &r.centred, &r.target, alpha, beta, r.max_lag) {
            Some(through) => bounded_search_through(a, ta, b, tb, &through, r.max_lag),
            None => bounded_search(a, ta, b, &Target::new(b), r.max_lag),
        }
    }
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        fn avx512(a: &[Lanes<RUN_LANES>], ta: Totals, b: &[Lanes<RUN_LANES>], tb: Totals, r: &CertificationReference,
                  alpha: Lanes<RUN_LANES>, beta: Lanes<RUN_LANES>) -> Lanes<RUN_LANES> {
            search(a, ta, b, tb, r, alpha, beta)
        }
        #[target_feature(enable = "avx2")]
        fn avx2(a: &[Lanes<RUN_LANES>], ta: Totals, b: &[Lanes<RUN_LANES>], tb: Totals, r: &CertificationReference,
                alpha: Lanes<RUN_LANES>, beta: Lanes<RUN_LANES>) -> Lanes<RUN_LANES> {
            search(a, ta, b, tb, r, alpha, beta)
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the processor has AVX-512F, checked just above.
            return unsafe { avx512(a, ta, b, tb, reference, alpha, beta) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            return unsafe { avx2(a, ta, b, tb, reference, alpha, beta) };
        }
    }
    search(a, ta, b, tb, reference, alpha, beta)
}

/// A series centred, as one lane.
fn centred(x: &[f64]) -> Vec<Lanes<1>> {
    let mut v: Vec<Lanes<1>> = x.as_chunks::<1>().0.to_vec();
    centre(&mut v);
    v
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
    /// Over the whole filtered reference (a run's usual overlap), made once
    /// rather than per run.
    whole: Prepared,
}

/// A filtered reference ready for the lag search: its IRI (m/km), the
/// series centred, and what the search needs of it.
#[derive(Debug, Clone)]
struct Prepared {
    iri: f64,
    centred: Vec<Lanes<1>>,
    target: Target<1>,
}

impl Prepared {
    fn new(filtered: &[f64], max_lag: usize) -> Self {
        let centred = centred(filtered);
        let target = Target::new(&centred).with_autocorrelation(&centred, max_lag);
        Prepared { iri: iri_of_filtered(filtered), centred, target }
    }
}

impl StandardReference {
    /// Refuses a reference (m every `dx` m) the IRI or the lag search of
    /// [`DEFAULT_MAX_LAG_M`] cannot use; `name` names it in the error.
    pub(crate) fn new(reference: &[f64], dx: f64, name: &str) -> Result<Self> {
        let golden = Golden::for_profile(reference, dx).map_err(|e| rename(e, "elevation", name))?;
        let filtered = iri_filter(reference, dx)?;
        let max_lag = lag_samples(DEFAULT_MAX_LAG_M, dx);
        check_filtered(&filtered, &filtered, max_lag, name).map_err(|e| rename(e, "a", name))?;
        let whole = Prepared::new(&filtered, max_lag);
        Ok(StandardReference { len: reference.len(), filtered, golden, max_lag, whole })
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
        let reference = if slopes == self.filtered.len() {
            &self.whole
        } else {
            let r = &self.filtered[..slopes];
            check_filtered(r, r, self.max_lag, "distance")?;
            part = Prepared::new(r, self.max_lag);
            &part
        };
        let filtered = &mut m[..shared];
        let (_, iri, sum) = self.golden.filter_and_sum(filtered);
        let filtered = &mut filtered[..slopes];
        let totals = centre_with(filtered, sum);
        let scores = bounded_search(filtered, totals, &reference.centred, &reference.target, self.max_lag);
        for (x, (score, iri)) in metrics.iter_mut().zip(scores.iter().zip(iri)) {
            x.certification = *score;
            x.iri_error = (iri - reference.iri) / reference.iri;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Arbitrary bits (xorshift): as f64s, NaNs and infinities too, which
    /// the rearrangement must move unchanged like any other bits.
    fn random_bits(state: &mut u64) -> u64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        *state
    }

    fn bits(rows: &[Lanes<RUN_LANES>]) -> Vec<[u64; RUN_LANES]> {
        rows.iter().map(|r| r.map(f64::to_bits)).collect()
    }

    #[test]
    fn runs_from_the_golden_cars_lanes_are_the_runs_centred_alone() {
        // Five runs of a band-limited road, measured with their own noise,
        // in eight lanes (the last three repeating the first).
        let n = 3_000;
        let wave = |k: usize, phase: f64| 1e-3 * ((k as f64 * 0.013 + phase).sin() + 0.3 * (k as f64 * 0.051).cos());
        let reference: Vec<f64> = (0..n).map(|k| wave(k, 0.0)).collect();
        let runs: Vec<Vec<f64>> = (0..5).map(|r| (0..n).map(|k| wave(k, 0.01 * r as f64) + 1e-5 * ((k * (r + 3)) % 7) as f64).collect()).collect();
        let lanes: Vec<Lanes<RUN_LANES>> = (0..n).map(|k| std::array::from_fn(|l| runs[if l < 5 { l } else { 0 }][k])).collect();
        let sum: Lanes<RUN_LANES> = std::array::from_fn(|l| lanes.iter().map(|v| v[l]).sum());
        let prepared = CertificationReference::new(&reference, 20).unwrap();
        let views: Vec<&[f64]> = runs.iter().map(|r| &r[..]).collect();
        let alone = CentredRuns::new(&views, &prepared).unwrap();
        let from = CentredRuns::from_lanes(lanes.clone(), sum, 5, &prepared).ok().unwrap();
        let bits = |v: &[Lanes<RUN_LANES>]| v.iter().map(|r| r.map(f64::to_bits)).collect::<Vec<_>>();
        assert_eq!(bits(&from.groups[0]), bits(&alone.groups[0]));
        assert_eq!(from.totals[0].0.map(f64::to_bits), alone.totals[0].0.map(f64::to_bits));
        assert_eq!(from.totals[0].1.map(f64::to_bits), alone.totals[0].1.map(f64::to_bits));
        assert_eq!(from.alpha.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), alone.alpha.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
        for compared in compared(5).chunks(RUN_LANES) {
            assert_eq!(from.scores(compared).iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                       alone.scores(compared).iter().map(|v| v.to_bits()).collect::<Vec<_>>());
        }
        // What is refused: a value not finite, a lane past the runs that is
        // not the first run, a run that is constant.
        let mut bad = lanes.clone();
        bad[1234][3] = f64::NAN;
        assert!(CentredRuns::from_lanes(bad, sum, 5, &prepared).is_err());
        let mut moved = lanes.clone();
        moved[77][6] += 1e-9;
        assert!(CentredRuns::from_lanes(moved, sum, 5, &prepared).is_err());
        let mut flat = lanes.clone();
        flat.iter_mut().for_each(|v| v[2] = 0.5);
        assert!(CentredRuns::from_lanes(flat, sum, 5, &prepared).is_err());
    }

    #[test]
    fn picked_lanes_are_the_lanes_they_name() {
        let mut state = 3;
        let rows: Vec<Lanes<RUN_LANES>> = (0..37).map(|_| std::array::from_fn(|_| f64::from_bits(random_bits(&mut state)))).collect();
        for _ in 0..50 {
            let pick: [usize; RUN_LANES] = std::array::from_fn(|_| (random_bits(&mut state) % 8) as usize);
            let take: [bool; RUN_LANES] = std::array::from_fn(|_| random_bits(&mut state).is_multiple_of(2));
            let mut fresh = Vec::new();
            pick_lanes(&rows, pick, take, &mut fresh);
            let mut patched = rows.iter().map(|r| r.map(|v| -v)).collect::<Vec<_>>();
            let before = patched.clone();
            pick_lanes(&rows, pick, take, &mut patched);
            for (i, row) in rows.iter().enumerate() {
                for q in 0..RUN_LANES {
                    assert_eq!(fresh[i][q].to_bits(), row[pick[q]].to_bits(), "fresh row {i} lane {q}");
                    let want = if take[q] { row[pick[q]] } else { before[i][q] };
                    assert_eq!(patched[i][q].to_bits(), want.to_bits(), "patched row {i} lane {q}");
                }
            }
        }
    }

    #[test]
    fn rearranged_rows_match_the_lane_by_lane_bits() {
        let mut state = 0x9e37_79b9_7f4a_7c15;
        for trial in 0..200 {
            let n = 1 + (random_bits(&mut state) % 300) as usize;
            let rows: Vec<Lanes<RUN_LANES>> = (0..n).map(|_| std::array::from_fn(|_| f64::from_bits(random_bits(&mut state)))).collect();
            let reference: Vec<Lanes<1>> = (0..n + trial % 3).map(|_| [f64::from_bits(random_bits(&mut state))]).collect();
            let ia: [usize; RUN_LANES] = std::array::from_fn(|_| (random_bits(&mut state) % RUN_LANES as u64) as usize);
            // Every fourth trial compares every lane with the reference.
            let jb: [usize; RUN_LANES] = std::array::from_fn(|_| {
                if trial % 4 == 0 { RUN_LANES } else { (random_bits(&mut state) % (RUN_LANES as u64 + 1)) as usize }
            });
            let uninit = || vec![MaybeUninit::uninit(); n];
            let (mut want_a, mut want_b) = (uninit(), uninit());
            rearranged_lanes(&rows, &reference, ia, jb, &mut want_a, &mut want_b);
            // SAFETY: rearranged_lanes writes every row of both, as many as `rows`.
            let (want_a, want_b): (Vec<Lanes<RUN_LANES>>, Vec<Lanes<RUN_LANES>>) =
                unsafe { (want_a.iter().map(|v| v.assume_init()).collect(), want_b.iter().map(|v| v.assume_init()).collect()) };
            for (l, (&i, &j)) in ia.iter().zip(&jb).enumerate() {
                assert!(want_a.iter().zip(&rows).all(|(a, r)| a[l].to_bits() == r[i].to_bits()));
                assert!(want_b.iter().zip(&rows).zip(&reference)
                    .all(|((b, r), c)| b[l].to_bits() == if j == RUN_LANES { c[0] } else { r[j] }.to_bits()));
            }
            // Left over from an earlier call, longer than this one's.
            let (mut a, mut b) = (vec![[1.0; RUN_LANES]; n + 5], vec![[2.0; RUN_LANES]; 2 * n]);
            rearranged(&rows, &reference, ia, jb, &mut a, &mut b);
            assert_eq!((bits(&a), bits(&b)), (bits(&want_a), bits(&want_b)), "ia {ia:?} jb {jb:?}");
        }
    }
}
