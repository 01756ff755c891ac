//! The batch engine's per-run pipeline, fused: sensor noise and readings,
//! the whole measuring chain and the metrics in a few passes over one
//! buffer, for `K` runs side by side.
//!
//! It computes what [`crate::sensors::reading::read`], [`Chain::measure`] and
//! [`crate::metrics::compare`] compute one after another, with the same
//! arithmetic per sample, but everything that depends only on the case
//! (bandwidth lag of the truth, time steps, the detrending basis and its
//! Gram inverse, the resampling plan, the filter's edge maps, the
//! reference's sums) is prepared once per case, and no buffer is allocated,
//! zeroed or validated per run. The two paths agree to round-off (a test
//! holds them to 1e-12); within this kernel, a lane's result never depends
//! on the other lanes, so runs give bitwise the same results in any grouping
//! (and a Python golden-file test holds the kernel to its results bit for
//! bit).
//!
//! The passes (sums always in sample order, as the single-run path adds):
//! 0. the lanes' noise, their generators in lock-step;
//! 1. read the sensors, remove gravity, integrate twice (first-order hold),
//!    subtract the laser, and accumulate the Legendre moments of the result;
//! 2. from the end, subtract the least-squares polynomial, accumulating the
//!    high-pass's right edge terms (with a resampling plan: subtract,
//!    resample, then take the edge);
//! 3. the left edge terms over the first `padlen + 1` samples;
//! 4. high-pass (then low-pass) forwards, then backwards, in place;
//! 5. compare with the reference: means, error sums and maxima, then the
//!    centred sums.

use std::borrow::Cow;
use std::sync::Arc;

use nalgebra::DMatrix;
use rand_chacha::ChaCha8Rng;
use rand_pcg::Pcg64Mcg;

use crate::chain::filter::{edge_maps, legendre, resample_weights, EdgeColumn, EdgeMaps, Lanes, RowSums, Sos};
use crate::chain::measure::Chain;
use crate::check;
use crate::error::{Error, Result};
use crate::metrics::compare::{check_reference, compare_lanes_with, Metrics, ReferenceStats};
use crate::metrics::standards::StandardReference;
use crate::sensors::terms::{correct, reported, Sensors};
use crate::sensors::normal::{fill_noise, standard_normal_lanes};
use crate::sensors::reading::{acc_output, lagged_force, laser_output, PaperLanes};
use crate::sensors::truth::{check_truth, SensorTruth};
use crate::streams::noise_rng;

/// How the detrended samples map onto the output distance grid.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Resampling {
    /// Grid point `j` is sample `j`, exactly (the usual case: samples
    /// triggered every `dx` of reported distance).
    Identity,
    /// Grid point `j` is `(1 - w) x[k] + w x[k + 1]` for each `(k, w)`.
    Linear(Vec<(usize, f64)>),
}

impl Resampling {
    /// Samples on the output grid for `n` input samples.
    pub(crate) fn output_len(&self, n: usize) -> usize {
        match self {
            Resampling::Identity => n,
            Resampling::Linear(plan) => plan.len(),
        }
    }
}

/// The plan of [`crate::chain::filter::resample`] for samples at `s` onto the grid
/// `s[0] + j dx`: the same indices and weights.
pub(crate) fn resampling(s: &[f64], dx: f64) -> Resampling {
    let plan = resample_weights(s, dx);
    // Weight 0 on x[j] (or 1 on x[j] as the right end of its interval)
    // picks x[j] exactly: (1 - 0) x + 0 y = x and 0 y + 1 x = x for finite y.
    let picks = |j: usize, (k, w): (usize, f64)| (k == j && w == 0.0) || (k + 1 == j && w == 1.0);
    if plan.len() == s.len() && plan.iter().enumerate().all(|(j, &kw)| picks(j, kw)) {
        Resampling::Identity
    } else {
        Resampling::Linear(plan)
    }
}

/// What the kernel needs of one case, prepared once.
#[derive(Debug, Clone)]
pub(crate) struct Prepared {
    /// Specific force after the accelerometer's bandwidth, m/s^2.
    lagged: Vec<f64>,
    /// True laser distance, m.
    laser: Vec<f64>,
    /// Per step k -> k+1: h, h^2/6, h/2 (s, s^2, s).
    steps: Vec<[f64; 3]>,
    /// Legendre basis per sample (unused degrees zero).
    basis: Vec<[f64; 4]>,
    /// Lower Cholesky factor of the basis's Gram matrix (identity for unused
    /// degrees): the fit is solved, not multiplied by an inverse, to keep the
    /// round-off of a metre-sized trend below 1e-16 m.
    factor: [[f64; 4]; 4],
    /// True distance, m.
    distance: Vec<f64>,
    /// The resampling plan for the distance key `.0` (encoder scale error
    /// and distance correction, [`Sensors::distance_key`]).
    grid: ((f64, f64), Resampling),
    /// The filters' edge maps for that grid's padding (`.0` samples), looked
    /// up once here rather than in the global cache for every block.
    edges: (usize, EdgeMapPair),
    reference: Vec<f64>,
    /// The reference's part of the metrics, over the samples that grid's
    /// profile shares with it.
    stats: ReferenceStats,
    /// The reference prepared for the standard metrics, when the batch
    /// computes them.
    pub(crate) standard: Option<StandardReference>,
}

/// Edge maps of the high-pass and (if any) low-pass for one padding; None
/// when the padding is 0 (no maps needed).
type EdgeMapPair = (Option<Arc<EdgeMaps>>, Option<Arc<EdgeMaps>>);

/// The padding of a profile of `n` samples and its edge maps.
fn edge_maps_for(chain: &Chain, n: usize) -> (usize, EdgeMapPair) {
    let pad = chain.padlen.min(n.saturating_sub(1));
    let maps = |sos: &Sos| (pad > 0).then(|| edge_maps(sos, pad));
    (pad, (maps(&chain.highpass), chain.lowpass.as_ref().and_then(maps)))
}

impl Prepared {
    /// `key`: the distance key most runs share (see [`Prepared::grid`]).
    pub(crate) fn new(truth: &SensorTruth, reference: &[f64], chain: &Chain, bandwidth_hz: f64, key: (f64, f64)) -> Result<Self> {
        let n = check_truth(truth)?;
        check::series("reference", reference, reference.len())?;
        let t = &truth.time;
        let degree = chain.detrend_degree;
        if n < degree + 2 {
            return Err(Error::Shape { name: "profile".into(), reason: format!("needs at least {} samples, got {n}", degree + 2) });
        }
        let (mid, half) = (0.5 * (t[0] + t[n - 1]), 0.5 * (t[n - 1] - t[0]));
        let basis: Vec<[f64; 4]> = t
            .iter()
            .map(|ti| {
                let p = legendre((ti - mid) / half);
                std::array::from_fn(|a| if a <= degree { p[a] } else { 0.0 })
            })
            .collect();
        let m = degree + 1;
        let gram = DMatrix::from_fn(m, m, |a, b| basis.iter().map(|p| p[a] * p[b]).sum::<f64>());
        let chol = gram
            .cholesky()
            .ok_or_else(|| Error::Numerical("detrending basis is singular (too few distinct times)".into()))?;
        let lower = chol.l();
        // Unused degrees get a unit diagonal and zero moments: coefficient 0.
        let factor = std::array::from_fn(|a| std::array::from_fn(|b| if a < m && b < m { lower[(a, b)] } else if a == b { 1.0 } else { 0.0 }));
        let steps = t
            .windows(2)
            .map(|w| {
                let h = w[1] - w[0];
                [h, h * h / 6.0, 0.5 * h]
            })
            .collect();
        let grid = (key, resampling(&scaled(&truth.distance, key), chain.dx));
        chain.check_record(grid.1.output_len(n))?;
        check_reference(reference)?;
        let len = grid.1.output_len(n);
        let edges = edge_maps_for(chain, len);
        let stats = ReferenceStats::new(reference, len.min(reference.len()));
        Ok(Prepared {
            lagged: lagged_force(truth, bandwidth_hz),
            laser: truth.laser_distance.clone(),
            steps,
            basis,
            factor,
            distance: truth.distance.clone(),
            grid,
            edges,
            reference: reference.to_vec(),
            stats,
            standard: None,
        })
    }

    /// The resampling plan for the distance key `key`
    /// ([`Sensors::distance_key`]: the encoder's scale error and the
    /// operator's distance correction).
    pub(crate) fn grid(&self, key: (f64, f64), dx: f64) -> Cow<'_, Resampling> {
        if key == self.grid.0 {
            Cow::Borrowed(&self.grid.1)
        } else {
            Cow::Owned(resampling(&scaled(&self.distance, key), dx))
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.lagged.len()
    }
}

/// Distance as the (corrected) encoder reports it for the distance key
/// `key` ([`reported`]).
fn scaled(s: &[f64], key: (f64, f64)) -> Vec<f64> {
    s.iter().map(|&v| reported(v, key)).collect()
}

/// Per-worker buffers, reused from block to block.
#[derive(Debug, Default)]
pub(crate) struct Scratch<const K: usize> {
    acc_noise: Vec<Lanes<K>>,
    laser_noise: Vec<Lanes<K>>,
    work: Vec<Lanes<K>>,
    resampled: Vec<Lanes<K>>,
}

impl<const K: usize> Scratch<K> {
    pub(crate) fn new() -> Self {
        Scratch { acc_noise: Vec::new(), laser_noise: Vec::new(), work: Vec::new(), resampled: Vec::new() }
    }
}

/// White noise of standard deviation `sd[l]` in lane `l` of the first `n`
/// samples of `buf`, drawn exactly as [`fill_noise`] draws it (a PCG seeded
/// from the lane's stream; nothing drawn and 0 for a lane with no noise),
/// the lanes' generators in lock-step. Returns false, and leaves `buf`
/// alone, when no lane has noise.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn fill_noise_lanes<const K: usize>(sd: Lanes<K>, rngs: &mut [ChaCha8Rng; K], buf: &mut Vec<Lanes<K>>, n: usize) -> bool {
    if !sd.iter().any(|&s| s > 0.0) {
        return false;
    }
    buf.resize(n, [0.0; K]);
    let buf = &mut buf[..n];
    if K == 1 {
        // One run: nothing to overlap.
        fill_noise(sd[0], &mut rngs[0], buf, 0);
        return true;
    }
    // A noiseless lane draws nothing from its stream: it runs a stand-in
    // generator whose deviates are then replaced by 0.
    let on: [bool; K] = std::array::from_fn(|l| sd[l] > 0.0);
    let mut gens: [Pcg64Mcg; K] = std::array::from_fn(|l| if on[l] { noise_rng(&mut rngs[l]) } else { Pcg64Mcg::new(0) });
    standard_normal_lanes(&mut gens, &sd, buf);
    if on.contains(&false) {
        for v in buf.iter_mut() {
            for l in 0..K {
                if !on[l] {
                    v[l] = 0.0;
                }
            }
        }
    }
    true
}

/// What one lane's run gives: metrics and the saturated / out-of-range
/// sample counts.
pub(crate) type LaneOut = (Metrics, (usize, usize));

/// The readings' per-lane constants: the paper model's (its terms'
/// home, with the single run's reading) and the operator's corrections
/// (read only by the `CORRECTED` kernel).
struct Gains<const K: usize> {
    paper: PaperLanes<K>,
    acc_offset: Lanes<K>,
    acc_correction: Lanes<K>,
    laser_offset: Lanes<K>,
    laser_correction: Lanes<K>,
}

/// Runs `K` measurements of one case, `sensors[l]` on lane `l` with the
/// noise of stream `rngs[l]` (all lanes sharing the encoder of `grid`),
/// compiled for the widest vectors the processor has: the lane loops fill
/// them, and with AVX-512F's 32 registers the filter states stay in
/// registers.
pub(crate) fn run_lanes<const K: usize>(
    prep: &Prepared,
    chain: &Chain,
    sensors: &[Sensors; K],
    rngs: &mut [ChaCha8Rng; K],
    grid: &Resampling,
    scratch: &mut Scratch<K>,
) -> Result<[LaneOut; K]> {
    crate::simd::widest(#[inline(always)] || {
        let n = prep.len();
        let s0 = &sensors[0];
        let gains = Gains {
            paper: PaperLanes::of(sensors),
            acc_offset: std::array::from_fn(|l| sensors[l].corrections.acc_offset),
            acc_correction: std::array::from_fn(|l| sensors[l].corrections.acc_gain),
            laser_offset: std::array::from_fn(|l| sensors[l].corrections.laser_offset),
            laser_correction: std::array::from_fn(|l| sensors[l].corrections.laser_gain),
        };
        let Scratch { acc_noise, laser_noise, work, resampled } = scratch;
        // Per lane the accelerometer's generator is seeded first, then the
        // laser's, as sensors::reading::read draws them.
        let acc_on = fill_noise_lanes(std::array::from_fn(|l| sensors[l].accelerometer.noise_sd), rngs, acc_noise, n);
        let laser_on = fill_noise_lanes(std::array::from_fn(|l| sensors[l].laser.noise_sd), rngs, laser_noise, n);
        work.resize(n, [0.0; K]);
        let quantised = s0.accelerometer.resolution > 0.0 || s0.laser.resolution > 0.0;
        let (an, ln) = (&acc_noise[..], &laser_noise[..]);
        // The correction is compiled in only where some lane has one, so
        // uncorrected batches pay nothing for it.
        let corrected = sensors.iter().any(|s| !s.corrections.is_identity());
        macro_rules! pass {
            ($($q:literal, $a:literal, $l:literal, $c:literal);*) => {
                match (quantised, acc_on, laser_on, corrected) {
                    $(($q, $a, $l, $c) => read_and_integrate::<K, $q, $a, $l, $c>(prep, chain.gravity, s0, &gains, an, ln, work),)*
                }
            };
        }
        let (counts, moments) = pass!(
            false, false, false, false; false, false, true, false; false, true, false, false; false, true, true, false;
            true, false, false, false; true, false, true, false; true, true, false, false; true, true, true, false;
            false, false, false, true; false, false, true, true; false, true, false, true; false, true, true, true;
            true, false, false, true; true, false, true, true; true, true, false, true; true, true, true, true
        );
        let coef = detrend_coefficients(&prep.factor, &moments);
        let len = grid.output_len(n);
        if len < 2 {
            return Err(Error::Shape { name: "distance".into(), reason: format!("covers less than one grid step of {} m", chain.dx) });
        }
        let computed;
        let (pad, (hp_maps, lp_maps)) = if prep.edges.0 == chain.padlen.min(len - 1) {
            &prep.edges
        } else {
            computed = edge_maps_for(chain, len);
            &computed
        };
        let hp_maps = hp_maps.as_deref().filter(|_| *pad > 0);
        // Detrend (then resample), taking the high-pass's right edge on the way.
        let (profile, hp_edge) = match grid {
            Resampling::Identity => {
                let edge = match hp_maps {
                    Some(maps) => Some(detrend_right_edge(work, &prep.basis, &coef, maps)),
                    None => {
                        for (v, p) in work.iter_mut().zip(&prep.basis) {
                            subtract_trend(v, p, &coef);
                        }
                        None
                    }
                };
                (&mut work[..], edge)
            }
            Resampling::Linear(plan) => {
                for (v, p) in work.iter_mut().zip(&prep.basis) {
                    subtract_trend(v, p, &coef);
                }
                resampled.clear();
                resampled.extend(plan.iter().map(|&(k, w)| -> Lanes<K> {
                    std::array::from_fn(|l| (1.0 - w) * work[k][l] + w * work[k + 1][l])
                }));
                let edge = hp_maps.map(|m| m.right_edge(resampled.iter().rev().copied()));
                (&mut resampled[..], edge)
            }
        };
        match (hp_maps, hp_edge) {
            (Some(maps), Some(edge)) => filtfilt_from_edge(&chain.highpass, profile, maps, edge),
            _ => filtfilt_in_place(&chain.highpass, profile, *pad, None),
        }
        if let Some(lp) = &chain.lowpass {
            filtfilt_in_place(lp, profile, *pad, lp_maps.as_deref());
        }
        let shared = profile.len().min(prep.reference.len());
        let computed;
        let stats = if prep.stats.len() == shared {
            &prep.stats
        } else {
            computed = ReferenceStats::new(&prep.reference, shared);
            &computed
        };
        let mut metrics = compare_lanes_with(profile, stats);
        if let Some(standard) = &prep.standard {
            standard.add_metrics(profile, &mut metrics)?;
        }
        Ok(std::array::from_fn(|l| (metrics[l], counts[l])))
    })
}

/// Pass 1: readings, gravity removal, double integration, laser
/// subtraction; returns the per-lane (saturated, out-of-range) counts and
/// the Legendre moments `sum p_a(t_k) raw_k`. A sensor without noise
/// (`ACC_NOISE` / `LASER_NOISE` false) adds 0 where its noise would be, the
/// value its noise buffer would hold.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lane loops over fixed K vectorise best
fn read_and_integrate<const K: usize, const QUANTISED: bool, const ACC_NOISE: bool, const LASER_NOISE: bool, const CORRECTED: bool>(
    prep: &Prepared,
    gravity: f64,
    s: &Sensors,
    gains: &Gains<K>,
    acc_noise: &[Lanes<K>],
    laser_noise: &[Lanes<K>],
    out: &mut [Lanes<K>],
) -> ([(usize, usize); K], [Lanes<K>; 4]) {
    let limits = Limits {
        fs: s.accelerometer.full_scale,
        lmin: s.laser.range_min,
        lmax: s.laser.range_max,
        ares: s.accelerometer.resolution,
        lres: s.laser.resolution,
        gravity,
    };
    // Every series cut to the same length, so indexing needs no checks.
    let n = prep.len();
    let (out, lagged, laser, basis) = (&mut out[..n], &prep.lagged[..n], &prep.laser[..n], &prep.basis[..n]);
    let steps = &prep.steps[..n - 1];
    let acc_noise = if ACC_NOISE { &acc_noise[..n] } else { &[] };
    let laser_noise = if LASER_NOISE { &laser_noise[..n] } else { &[] };
    // Counts as floats (exact to 2^53) so the lane loop stays branch-free.
    let (mut sat, mut oor) = ([0.0; K], [0.0; K]);
    let mut moments = [[0.0; K]; 4];
    // Sample 0: at rest at 0.
    let (mut prev, r) = read_sample::<K, QUANTISED, ACC_NOISE, LASER_NOISE, CORRECTED>(
        lagged[0], laser[0], &limits, gains, acc_noise, laser_noise, 0, &mut sat, &mut oor,
    );
    let (mut pos, mut vel) = ([0.0; K], [0.0; K]);
    out[0] = std::array::from_fn(|l| pos[l] - r[l]);
    accumulate(&mut moments, &basis[0], &out[0]);
    for k in 1..n {
        let (a, r) = read_sample::<K, QUANTISED, ACC_NOISE, LASER_NOISE, CORRECTED>(
            lagged[k], laser[k], &limits, gains, acc_noise, laser_noise, k, &mut sat, &mut oor,
        );
        let [h, h2_6, h_2] = steps[k - 1];
        let mut raw = [0.0; K];
        for l in 0..K {
            pos[l] += h * vel[l] + h2_6 * (2.0 * prev[l] + a[l]);
            vel[l] += h_2 * (prev[l] + a[l]);
            raw[l] = pos[l] - r[l];
        }
        accumulate(&mut moments, &basis[k], &raw);
        prev = a;
        out[k] = raw;
    }
    (std::array::from_fn(|l| (sat[l] as usize, oor[l] as usize)), moments)
}

/// The sensors' shared limits, and gravity.
struct Limits {
    fs: f64,
    lmin: f64,
    lmax: f64,
    ares: f64,
    lres: f64,
    gravity: f64,
}

/// Sample `k`'s accelerometer reading less gravity and laser reading, per
/// lane, from the lagged specific force `f` and true laser distance `h`
/// (noise from the buffers, or 0 for a sensor without), counting saturated
/// and out-of-range readings.
#[inline(always)]
#[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
fn read_sample<const K: usize, const QUANTISED: bool, const ACC_NOISE: bool, const LASER_NOISE: bool, const CORRECTED: bool>(
    f: f64,
    h: f64,
    c: &Limits,
    gains: &Gains<K>,
    acc_noise: &[Lanes<K>],
    laser_noise: &[Lanes<K>],
    k: usize,
    sat: &mut Lanes<K>,
    oor: &mut Lanes<K>,
) -> (Lanes<K>, Lanes<K>) {
    let (mut a, mut r) = ([0.0; K], [0.0; K]);
    for l in 0..K {
        let e = if ACC_NOISE { acc_noise[k][l] } else { 0.0 };
        let (v, saturated) = acc_output::<QUANTISED>(gains.paper.acc(l, f, e), c.fs, c.ares);
        sat[l] += if saturated { 1.0 } else { 0.0 };
        a[l] = if CORRECTED { correct(v, gains.acc_offset[l], gains.acc_correction[l]) } else { v } - c.gravity;
        let e = if LASER_NOISE { laser_noise[k][l] } else { 0.0 };
        let (w, left) = laser_output::<QUANTISED>(gains.paper.laser(l, h, e), c.lmin, c.lmax, c.lres);
        oor[l] += if left { 1.0 } else { 0.0 };
        r[l] = if CORRECTED { correct(w, gains.laser_offset[l], gains.laser_correction[l]) } else { w };
    }
    (a, r)
}

/// The Legendre moments: `moments[b] += p[b] raw` per lane.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn accumulate<const K: usize>(moments: &mut [Lanes<K>; 4], p: &[f64; 4], raw: &Lanes<K>) {
    for b in 0..4 {
        for l in 0..K {
            moments[b][l] += p[b] * raw[l];
        }
    }
}

/// Solves `L L^T c = moments` per lane by forward and back substitution.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn detrend_coefficients<const K: usize>(factor: &[[f64; 4]; 4], moments: &[Lanes<K>; 4]) -> [Lanes<K>; 4] {
    let mut c = *moments;
    for a in 0..4 {
        for b in 0..a {
            for l in 0..K {
                c[a][l] -= factor[a][b] * c[b][l];
            }
        }
        for l in 0..K {
            c[a][l] /= factor[a][a];
        }
    }
    for a in (0..4).rev() {
        for b in a + 1..4 {
            for l in 0..K {
                c[a][l] -= factor[b][a] * c[b][l];
            }
        }
        for l in 0..K {
            c[a][l] /= factor[a][a];
        }
    }
    c
}

/// Pass 2, one sample: `x -= sum_a coef_a p_a(t)` per lane.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn subtract_trend<const K: usize>(v: &mut Lanes<K>, p: &[f64; 4], coef: &[Lanes<K>; 4]) {
    for l in 0..K {
        v[l] -= coef[0][l] * p[0] + coef[1][l] * p[1] + coef[2][l] * p[2] + coef[3][l] * p[3];
    }
}

/// Pass 2 fused with the high-pass's right edge: detrends `x` from the end,
/// so the edge samples come first, in the order the edge map takes them,
/// and returns their part ([`EdgeMaps::right_edge`] of the detrended `x`).
#[inline(always)]
fn detrend_right_edge<const K: usize>(x: &mut [Lanes<K>], basis: &[[f64; 4]], coef: &[Lanes<K>; 4], maps: &EdgeMaps) -> Vec<Lanes<K>> {
    match maps.sections() {
        1 => detrend_rows::<K, 2>(x, basis, coef, maps.right_columns()),
        2 => detrend_rows::<K, 4>(x, basis, coef, maps.right_columns()),
        3 => detrend_rows::<K, 6>(x, basis, coef, maps.right_columns()),
        4 => detrend_rows::<K, 8>(x, basis, coef, maps.right_columns()),
        _ => {
            for (v, p) in x.iter_mut().zip(basis) {
                subtract_trend(v, p, coef);
            }
            maps.right_edge(x.iter().rev().copied())
        }
    }
}

/// [`detrend_right_edge`] for a map of `R` rows with the edge columns `cols`.
#[inline(always)]
fn detrend_rows<const K: usize, const R: usize>(
    x: &mut [Lanes<K>],
    basis: &[[f64; 4]],
    coef: &[Lanes<K>; 4],
    cols: &[EdgeColumn],
) -> Vec<Lanes<K>> {
    let (n, split) = (x.len(), x.len() - cols.len());
    let ((head, tail), (basis_head, basis_tail)) = (x.split_at_mut(split), basis[..n].split_at(split));
    let mut sums = RowSums::<K, R>::new();
    for ((v, p), c) in tail.iter_mut().rev().zip(basis_tail.iter().rev()).zip(cols) {
        subtract_trend(v, p, coef);
        sums.add(c, v);
    }
    for (v, p) in head.iter_mut().zip(basis_head) {
        subtract_trend(v, p, coef);
    }
    sums.into_vec()
}

/// Zero-phase filtering in place, with the padded ends as the edge maps
/// `maps` of [`Sos::filtfilt_lanes`] for `padlen` (None only when it is 0).
#[inline(always)]
fn filtfilt_in_place<const K: usize>(sos: &Sos, x: &mut [Lanes<K>], padlen: usize, maps: Option<&EdgeMaps>) {
    let Some(maps) = maps.filter(|_| padlen > 0) else {
        let y = sos.filtfilt_lanes(x, 0).expect("length checked by the caller");
        x.copy_from_slice(&y);
        return;
    };
    let edge = maps.right_edge(x.iter().rev().copied());
    filtfilt_from_edge(sos, x, maps, edge);
}

/// [`filtfilt_in_place`] with the right edge's part (`maps.right_edge` of
/// `x`) already taken.
#[inline(always)]
fn filtfilt_from_edge<const K: usize>(sos: &Sos, x: &mut [Lanes<K>], maps: &EdgeMaps, edge: Vec<Lanes<K>>) {
    let start = maps.left_state(x.iter().copied());
    let end = sos.filter_lanes(x, Some(&start));
    let back = maps.right_state(edge, &end);
    sos.filter_iter(x.iter_mut().rev(), Some(&back));
}

impl Prepared {
    /// Prepares the case's reference for the standard metrics on the grid
    /// `dx`; `name` names the case in an error.
    pub(crate) fn enable_standard_metrics(&mut self, dx: f64, name: &str) -> Result<()> {
        self.standard = Some(StandardReference::new(&self.reference, dx, name)?);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::streams::run_rng;
    use rand::Rng;

    /// The lanes' noise is bitwise what each lane's stream gives on its own
    /// through `fill_noise`, noiseless lanes included, and every stream is
    /// left where `fill_noise` leaves it.
    #[test]
    fn lane_noise_is_each_streams_own() {
        const K: usize = 16;
        let n = 1000;
        let sd: Lanes<K> = std::array::from_fn(|l| if l % 5 == 3 { 0.0 } else { 0.01 * (l + 1) as f64 });
        let mut rngs: [ChaCha8Rng; K] = std::array::from_fn(|l| run_rng(7, l as u64));
        let mut buf = Vec::new();
        assert!(fill_noise_lanes(sd, &mut rngs, &mut buf, n));
        assert_eq!(buf.len(), n);
        for l in 0..K {
            let mut alone = run_rng(7, l as u64);
            let mut v = vec![[f64::NAN; 1]; n];
            fill_noise(sd[l], &mut alone, &mut v, 0);
            assert!(v.iter().zip(&buf).all(|(a, b)| a[0].to_bits() == b[l].to_bits()), "lane {l}");
            assert_eq!(alone.next_u64(), rngs[l].next_u64(), "lane {l}");
        }
        // No noise anywhere: nothing drawn, nothing written.
        let mut rngs: [ChaCha8Rng; K] = std::array::from_fn(|l| run_rng(7, l as u64));
        let mut empty = Vec::new();
        assert!(!fill_noise_lanes([0.0; K], &mut rngs, &mut empty, n));
        assert!(empty.is_empty());
        assert_eq!(rngs[3].next_u64(), run_rng(7, 3).next_u64());
    }
}
