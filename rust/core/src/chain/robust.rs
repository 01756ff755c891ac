//! The robust steps of the measuring chain: a Hampel detector that marks
//! spikes (laser readings of cracks, joints, stones) and the filling of
//! samples without a valid reading (drop-outs, spikes).
//!
//! The Hampel filter (F. R. Hampel, "The influence curve and its role in
//! robust estimation", JASA 69, 1974; as a moving-window detector: R. K.
//! Pearson, Y. Neuvo, J. Astola, M. Gabbouj, "Generalized Hampel filters",
//! EURASIP J. Adv. Signal Process. 2016:87) compares each sample with the
//! median of its window and calls it an outlier when it lies further than
//! `n_sigma` robust standard deviations from it, the robust standard
//! deviation being the median absolute deviation (MAD) scaled by
//! `1 / Phi^-1(3/4) = 1.4826` (so it equals the standard deviation of
//! Gaussian data). Median and MAD resist up to half the window being
//! outliers, so a spike several samples wide is found as long as it covers
//! less than half the window.

use crate::error::{invalid, Error, Result};

/// `1 / Phi^-1(3/4)`: the MAD of Gaussian data times this is its standard
/// deviation (Pearson et al. 2016, eq. 3).
pub const MAD_TO_SD: f64 = 1.4826;

/// Default half window of the detector, samples: 5 each side, 11 cm at the
/// 1 cm grid, so a crack up to 5 cm wide covers less than half the window.
pub const HAMPEL_HALF_WINDOW: usize = 5;
/// Default threshold, robust standard deviations: Hampel's usual 3
/// (Pearson et al. 2016, sec. 2).
pub const HAMPEL_SIGMAS: f64 = 3.0;
/// Default least deviation called a spike, m. On a smooth stretch the MAD
/// of the road over 11 cm is a fraction of a millimetre, and without a
/// floor every real bump there would be cut; 3 mm is several times a
/// profiling laser's noise and well below the 10 to 30 mm of a crack.
pub const HAMPEL_FLOOR_M: f64 = 0.003;

/// The median of `buf` (reordered; `buf` not empty), by selection, not by
/// sorting: the mean of the two middle values for an even count.
fn median(buf: &mut [f64]) -> f64 {
    let (k, odd) = (buf.len() / 2, buf.len() % 2 == 1);
    let (below, &mut upper, _) = buf.select_nth_unstable_by(k, f64::total_cmp);
    if odd {
        return upper;
    }
    let lower = below.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    0.5 * (lower + upper)
}

/// Lanes of the detector's vector path: one block of consecutive samples
/// judged together (a 512-bit vector of f64).
const LANES: usize = 8;
type Block = [f64; LANES];

/// The comparators `(a, b)`, `a < b`, of K. E. Batcher's odd-even merge
/// sort ("Sorting networks and their applications", AFIPS SJCC 1968, pp.
/// 307-314) on `m` values, keeping only those that decide the values ending
/// at `ranks` (0-based): a selection network. Applying each in order as
/// `(v[a], v[b]) = (min, max)` leaves at every rank in `ranks` the value a
/// full sort puts there.
///
/// The network is built for the next power of two and the comparators
/// reaching past `m` dropped: they would meet the padding (+infinity, at
/// the top ranks), which they leave where it is. Going backwards, a
/// comparator is kept when it writes a rank still needed, and then both
/// its inputs are needed.
pub(crate) fn selection_network(m: usize, ranks: &[usize]) -> Vec<(usize, usize)> {
    let n = m.next_power_of_two();
    let mut network = vec![(0, 0); batcher(n, &mut [])];
    let count = batcher(n, &mut network);
    let mut needed = vec![false; m];
    ranks.iter().for_each(|&r| needed[r] = true);
    let kept = keep_deciding(&mut network, count, m, &mut needed);
    network.truncate(kept);
    network
}

/// Writes the comparators of Batcher's odd-even merge sort on `n` values
/// (a power of two) into `out`, as many as fit, and returns how many there
/// are (so an empty `out` counts them).
const fn batcher(n: usize, out: &mut [(usize, usize)]) -> usize {
    let mut count = 0;
    let mut p = 1;
    while p < n {
        let mut k = p;
        while k >= 1 {
            let mut j = k % p;
            while j + k < n {
                let mut i = 0;
                while i < k && i < n - j - k {
                    if (i + j) / (2 * p) == (i + j + k) / (2 * p) {
                        if count < out.len() {
                            out[count] = (i + j, i + j + k);
                        }
                        count += 1;
                    }
                    i += 1;
                }
                j += 2 * k;
            }
            k /= 2;
        }
        p *= 2;
    }
    count
}

/// Keeps, in order at the front of `network`, those of its first `count`
/// comparators that decide a rank marked in `needed` (of `m` values;
/// marking their inputs as they are kept, from the last comparator back),
/// and returns how many.
const fn keep_deciding(network: &mut [(usize, usize)], count: usize, m: usize, needed: &mut [bool]) -> usize {
    // Kept ones are written from the back: the write index never falls
    // below the one read.
    let (mut read, mut write) = (count, count);
    while read > 0 {
        read -= 1;
        let (a, b) = network[read];
        if b < m && (needed[a] || needed[b]) {
            needed[a] = true;
            needed[b] = true;
            write -= 1;
            network[write] = (a, b);
        }
    }
    let kept = count - write;
    let mut i = 0;
    while i < kept {
        network[i] = network[write + i];
        i += 1;
    }
    kept
}

/// Comparators a network on at most 16 values can have (Batcher's on 16
/// has 63).
const MAX_COMPARATORS: usize = 64;

/// [`selection_network`] of the two middle ranks of `M <= 16` values (an
/// even count: a whole window's differences), made at compile time: `.1`
/// comparators at the front of `.0`.
const fn median_network<const M: usize>() -> ([(usize, usize); MAX_COMPARATORS], usize) {
    assert!(M >= 2 && M <= 16 && M.is_multiple_of(2));
    let mut network = [(0, 0); MAX_COMPARATORS];
    let count = batcher(M.next_power_of_two(), &mut network);
    let mut needed = [false; 16];
    needed[M / 2 - 1] = true;
    needed[M / 2] = true;
    let kept = keep_deciding(&mut network, count, M, &mut needed);
    (network, kept)
}

/// One comparator of a network on the lanes of `sorted`: the smaller of
/// `sorted[a]` and `sorted[b]` to `a`, the larger to `b`, lane by lane.
#[inline(always)]
fn compare_exchange(sorted: &mut [Block], a: usize, b: usize) {
    let (va, vb) = (sorted[a], sorted[b]);
    sorted[a] = std::array::from_fn(|l| if vb[l] < va[l] { vb[l] } else { va[l] });
    sorted[b] = std::array::from_fn(|l| if vb[l] < va[l] { va[l] } else { vb[l] });
}

/// The mean of the two middle ranks of `sorted` (an even count), lane by
/// lane: the median once a network has put those ranks in place.
#[inline(always)]
fn middle_mean(sorted: &[Block]) -> Block {
    let h = sorted.len() / 2;
    std::array::from_fn(|l| 0.5 * (sorted[h - 1][l] + sorted[h][l]))
}

/// The slopes of a block's lanes: the median of each lane's `M`
/// differences, `sorted` holding them rank by rank (reordered).
#[inline(always)]
fn block_slopes<const M: usize>(sorted: &mut [Block; M]) -> Block {
    let (network, count) = const { median_network::<M>() };
    // Unrolled by hand (each step's indices are then constants, so the
    // compiler keeps `sorted` in registers; as a loop it did not).
    macro_rules! unrolled {
        ($($c:literal)*) => {$(
            if $c < count {
                compare_exchange(sorted, network[$c].0, network[$c].1);
            }
        )*};
    }
    unrolled!(0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31
              32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63);
    middle_mean(sorted)
}

/// The per-call state of the detector: the record, its settings and the
/// buffers of a window judged one sample at a time.
struct Detector<'a> {
    x: &'a [f64],
    valid: &'a [bool],
    half: usize,
    floor: f64,
    threshold_per_mad: f64,
    window: Vec<usize>,
    buf: Vec<f64>,
}

impl Detector<'_> {
    /// Whether the valid sample `i` is a spike, on the window of valid
    /// samples within `i +- half` (the plain detector: every step done).
    fn judge_one(&mut self, i: usize) -> bool {
        let (x, n) = (self.x, self.x.len());
        let lo = i.saturating_sub(self.half);
        let hi = i.saturating_add(self.half).min(n - 1);
        self.window.clear();
        self.window.extend((lo..=hi).filter(|&k| self.valid[k]));
        self.buf.clear();
        self.buf.extend(self.window.windows(2).map(|p| (x[p[1]] - x[p[0]]) / (p[1] - p[0]) as f64));
        let slope = if self.buf.is_empty() { 0.0 } else { median(&mut self.buf) };
        self.buf.clear();
        self.buf.extend(self.window.iter().map(|&k| x[k] - slope * (k as f64 - i as f64)));
        self.judge_residuals(x[i])
    }

    /// Hampel's test of `xi` on the residuals in `buf` (which hold `xi`'s
    /// own): whether it lies further than `max(n_sigma 1.4826 MAD, floor)`
    /// from their median.
    fn judge_residuals(&mut self, xi: f64) -> bool {
        // The residuals' median lies between their extremes, so when all
        // lie within the floor of xi it passes without a selection.
        if self.buf.iter().all(|r| (r - xi).abs() <= self.floor) {
            return false;
        }
        let centre = median(&mut self.buf);
        let deviation = (xi - centre).abs();
        if deviation <= self.floor {
            return false;
        }
        self.buf.iter_mut().for_each(|v| *v = (*v - centre).abs());
        deviation > self.threshold_per_mad * median(&mut self.buf)
    }

    /// The samples `i0 .. i0 + LANES`, whose windows are whole and valid
    /// (so the slope is the median of `2 half` differences, an even count:
    /// the mean of ranks `half - 1` and `half`), side by side: their slopes
    /// by the selection `network` on `sorted` (scratch), then the floor
    /// test on every residual; a lane failing it is judged in full
    /// ([`Detector::judge_residuals`]). Sets `flags` and returns how many.
    #[inline(always)]
    fn judge_block(&mut self, i0: usize, diffs: &[f64], network: &[(usize, usize)], sorted: &mut [Block], flags: &mut [bool]) -> usize {
        let (x, h) = (self.x, self.half);
        let lane_diffs = |t: usize| -> Block { diffs[i0 - h + t..i0 - h + t + LANES].try_into().expect("a block of differences") };
        // Half windows up to 8 by a network fixed at compile time, wider
        // ones by the same network made at run time.
        macro_rules! fixed {
            ($($half:literal),*) => {
                match h {
                    $($half => block_slopes::<{ 2 * $half }>(&mut std::array::from_fn(lane_diffs)),)*
                    _ => {
                        for (t, v) in sorted.iter_mut().enumerate() {
                            *v = lane_diffs(t);
                        }
                        network.iter().for_each(|&(a, b)| compare_exchange(sorted, a, b));
                        middle_mean(sorted)
                    }
                }
            };
        }
        let slope: Block = fixed!(1, 2, 3, 4, 5, 6, 7, 8);
        let centre: &Block = x[i0..i0 + LANES].try_into().expect("a block of samples");
        let mut inside = [true; LANES];
        for k in i0 - h..=i0 + h {
            let offset = k as f64 - i0 as f64;
            let w: &Block = x[k..k + LANES].try_into().expect("a block of samples");
            for l in 0..LANES {
                // (k + l) - (i0 + l) is offset exactly, as the plain test's
                // `k as f64 - i as f64` is.
                let r = w[l] - slope[l] * offset;
                inside[l] &= (r - centre[l]).abs() <= self.floor;
            }
        }
        let mut found = 0;
        for l in (0..LANES).filter(|&l| !inside[l]) {
            let i = i0 + l;
            self.buf.clear();
            self.buf.extend((i - h..=i + h).map(|k| x[k] - slope[l] * (k as f64 - i as f64)));
            if self.judge_residuals(x[i]) {
                flags[i] = true;
                found += 1;
            }
        }
        found
    }

    /// The whole record: blocks of `LANES` samples with whole, valid
    /// windows through the vector path, every other valid sample one at a
    /// time.
    #[inline(always)]
    fn run(&mut self, flags: &mut [bool]) -> usize {
        let (n, h) = (self.x.len(), self.half);
        // invalid_before[k]: invalid samples in x[..k].
        let mut invalid_before = Vec::with_capacity(n + 1);
        invalid_before.push(0u32);
        for &ok in self.valid {
            invalid_before.push(invalid_before[invalid_before.len() - 1] + u32::from(!ok));
        }
        // A record shorter than a block's windows has no whole block.
        let blocks = n >= 2 * h + LANES;
        let diffs: Vec<f64> = if blocks { self.x.windows(2).map(|p| p[1] - p[0]).collect() } else { Vec::new() };
        // Wider windows than judge_block's fixed networks take this one.
        let wide = blocks && h > 8;
        let network = if wide { selection_network(2 * h, &[h - 1, h]) } else { Vec::new() };
        let mut sorted = vec![[0.0; LANES]; if wide { 2 * h } else { 0 }];
        let block_is_whole =
            |i: usize| blocks && i >= h && i + LANES - 1 + h < n && invalid_before[i + LANES + h] == invalid_before[i - h];
        let (mut i, mut found) = (0, 0);
        while i < n {
            if block_is_whole(i) {
                found += self.judge_block(i, &diffs, &network, &mut sorted, flags);
                i += LANES;
                continue;
            }
            if self.valid[i] && self.judge_one(i) {
                flags[i] = true;
                found += 1;
            }
            i += 1;
        }
        found
    }
}

/// Hampel detector on a local straight line: sets `flags[i]` where the
/// valid sample `x[i]` lies further than `max(n_sigma * 1.4826 * MAD,
/// floor)` from the median of the window's residuals, false elsewhere;
/// returns how many it set. The window holds the VALID samples within
/// `i +- half_window` (cut at the ends); its residuals are `x[k] - slope (k
/// - i)`, with `slope` the median of the differences between successive
/// valid samples in it (per sample), and MAD their median absolute
/// deviation from their median. Invalid samples are never flagged and
/// never enter a window; `n_sigma` 0 turns the detector off. `floor` is in
/// the units of `x`.
///
/// Why the slope: Hampel's identifier compares a sample with the window's
/// median and the window's spread; on a ramp the spread is the ramp (a road
/// rising 8 mm over a 11 cm window, or a raw profile's drift, has a MAD of
/// millimetres) and a 20 mm spike hides in it. The median of the
/// differences is the ramp's slope however wide a spike is, since a spike
/// spoils only the two differences at its edges; on level data the test is
/// Hampel's.
///
/// How: most windows are whole and valid, so blocks of 8 consecutive
/// samples are judged side by side, their slopes by a selection network
/// ([`selection_network`]: the same order statistics as a sort, so the same
/// bits) and the floor test on all residuals at once; only a sample failing
/// that test pays for the medians. Compiled for the widest vectors the
/// processor has (the same operations, so the same flags).
///
/// `x`, `valid` and `flags` have one entry per sample (a length mismatch is
/// a caller's bug and panics; the chain checks its inputs first).
pub fn hampel(x: &[f64], valid: &[bool], half_window: usize, n_sigma: f64, floor: f64, flags: &mut [bool]) -> usize {
    let n = x.len();
    assert!(valid.len() == n && flags.len() == n, "hampel: x, valid and flags need one entry per sample");
    flags.fill(false);
    if n_sigma == 0.0 || n == 0 {
        return 0;
    }
    let width = half_window.saturating_mul(2).saturating_add(1).min(n);
    let mut detector = Detector {
        x,
        valid,
        half: half_window.min(n),
        floor,
        threshold_per_mad: n_sigma * MAD_TO_SD,
        window: Vec::with_capacity(width),
        buf: Vec::with_capacity(width),
    };
    crate::simd::widest(#[inline(always)] || detector.run(flags))
}

/// Fills every sample of `x` where `valid` is false, in sample index (the
/// chain's samples are uniform in distance): across a run of invalid
/// samples, the cubic through the two valid samples on each side (Lagrange,
/// four points) when the outer ones lie no farther from the gap than the gap
/// is long, else the straight line between its two valid neighbours; the
/// nearest valid value beyond the first and last valid samples. Valid
/// samples are left bitwise as they are. A record without any valid sample
/// is refused, naming the laser (the only reading that can be missing).
///
/// Why a cubic: a road profile is smooth over the few centimetres of a
/// drop-out (its roughness falls as wavenumber^-2 and a profile is band
/// limited by the tyre's footprint), so the curvature the outer samples
/// carry predicts the gap far better than a chord: on an ISO 8608 class C
/// road (0.01 to 10 cycles/m), 5 % drop-outs in 1 to 5 cm bursts cost 0.06
/// mm RMS filled by chords and 0.02 mm by cubics.
pub fn fill_gaps(x: &mut [f64], valid: &[bool]) -> Result<()> {
    let n = x.len();
    if valid.len() != n {
        return Err(Error::Shape { name: "valid".into(), reason: format!("has {} samples, expected {n}", valid.len()) });
    }
    let first = valid.iter().position(|&v| v).ok_or_else(|| invalid("laser", "no valid laser reading in the record"))?;
    let head = x[first];
    x[..first].fill(head);
    let mut last = first;
    let mut before = None; // the valid sample before `last`
    for k in first + 1..n {
        if !valid[k] {
            continue;
        }
        if k > last + 1 {
            let gap = k - last;
            let after = (k + 1..n.min(k + 1 + gap)).find(|&q| valid[q]);
            match (before.filter(|&p: &usize| last - p <= gap), after) {
                (Some(p), Some(q)) => fill_cubic(x, [p, last, k, q]),
                _ => {
                    let (a, b, span) = (x[last], x[k], gap as f64);
                    for (j, v) in x[last + 1..k].iter_mut().enumerate() {
                        *v = a + (j + 1) as f64 / span * (b - a);
                    }
                }
            }
        }
        before = Some(last);
        last = k;
    }
    let tail = x[last];
    x[last + 1..].fill(tail);
    Ok(())
}

/// `x[i]` for `knots[1] < i < knots[2]` from the cubic through the four
/// samples at `knots` (increasing indices).
fn fill_cubic(x: &mut [f64], knots: [usize; 4]) {
    let t = knots.map(|k| k as f64);
    let y = knots.map(|k| x[k]);
    let weight = |a: usize, s: f64| (0..4).filter(|&b| b != a).map(|b| (s - t[b]) / (t[a] - t[b])).product::<f64>();
    for (i, v) in x.iter_mut().enumerate().take(knots[2]).skip(knots[1] + 1) {
        let s = i as f64;
        *v = (0..4).map(|a| weight(a, s) * y[a]).sum();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&mut [7.0]), 7.0);
    }

    /// Applies `network` to `v` as the detector does.
    fn apply(network: &[(usize, usize)], v: &mut [f64]) {
        for &(a, b) in network {
            if v[b] < v[a] {
                v.swap(a, b);
            }
        }
    }

    #[test]
    fn the_network_of_every_rank_sorts_and_a_selection_network_selects() {
        // A fixed sequence of pseudo-random values with ties (a multiplicative
        // congruential walk folded to 0..40).
        let mut state = 12345u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 33) % 40) as f64 - 20.0
        };
        for m in 1..=33 {
            let all: Vec<usize> = (0..m).collect();
            let sorting = selection_network(m, &all);
            let middle = if m % 2 == 0 { vec![m / 2 - 1, m / 2] } else { vec![m / 2] };
            let selecting = selection_network(m, &middle);
            assert!(selecting.len() <= sorting.len());
            for _ in 0..200 {
                let v: Vec<f64> = (0..m).map(|_| next()).collect();
                let mut expected = v.clone();
                expected.sort_by(f64::total_cmp);
                let mut sorted = v.clone();
                apply(&sorting, &mut sorted);
                assert_eq!(sorted, expected, "{m} values");
                let mut selected = v.clone();
                apply(&selecting, &mut selected);
                for &r in &middle {
                    assert_eq!(selected[r], expected[r], "{m} values, rank {r}");
                }
            }
        }
        // The compile-time networks are the run-time ones.
        fn same<const M: usize>() {
            let (network, count) = median_network::<M>();
            assert_eq!(&network[..count], &selection_network(M, &[M / 2 - 1, M / 2])[..], "{M} values");
        }
        same::<2>();
        same::<4>();
        same::<6>();
        same::<8>();
        same::<10>();
        same::<12>();
        same::<14>();
        same::<16>();
        // Ten differences (the default window): fewer comparators than a sort.
        assert!(selection_network(10, &[4, 5]).len() < selection_network(10, &(0..10).collect::<Vec<_>>()).len());
    }
}
