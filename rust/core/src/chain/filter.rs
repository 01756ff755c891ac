//! Signal operations of the measuring chain: second-order-section IIR
//! filtering (the same arithmetic as scipy's `sosfilt` / `sosfiltfilt`),
//! double integration, polynomial detrending and resampling.
//!
//! Every operation is written once for `K` signals in lock-step (`[f64; K]`
//! per sample, one lane per signal) on a shared time or distance axis. Each
//! lane sees exactly the operations a single signal would, in the same
//! order, so a lane's result is bitwise the result of `K = 1`; running
//! several runs side by side only fills the processor's pipelines (the
//! recurrences here are latency-bound one signal at a time).

use nalgebra::{DMatrix, DVector};

use crate::error::{invalid, Error, Result};

/// One value per lane.
pub type Lanes<const K: usize> = [f64; K];

/// Cascaded biquads, each `[b0, b1, b2, a0, a1, a2]` (scipy's layout),
/// normalised so `a0 = 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct Sos {
    sections: Vec<[f64; 6]>,
}

impl Sos {
    /// Checks and normalises the sections; `name` is used in errors.
    pub fn new(name: &str, sections: Vec<[f64; 6]>) -> Result<Self> {
        if sections.is_empty() {
            return Err(invalid(name, "needs at least one second-order section"));
        }
        let mut out = Vec::with_capacity(sections.len());
        for (k, s) in sections.iter().enumerate() {
            if s.iter().any(|v| !v.is_finite()) {
                return Err(invalid(name, format!("section {k} has a non-finite coefficient")));
            }
            if s[3] == 0.0 {
                return Err(invalid(name, format!("section {k} has a0 = 0")));
            }
            let a0 = s[3];
            out.push([s[0] / a0, s[1] / a0, s[2] / a0, 1.0, s[4] / a0, s[5] / a0]);
        }
        Ok(Sos { sections: out })
    }

    pub fn sections(&self) -> &[[f64; 6]] {
        &self.sections
    }

    /// Steady-state initial conditions for a unit step input (scipy's
    /// `sosfilt_zi`): per section, the transposed direct-form-II state that
    /// makes a constant input pass without a transient.
    pub fn zi(&self) -> Vec<[f64; 2]> {
        let mut scale = 1.0;
        self.sections
            .iter()
            .map(|&[b0, b1, b2, _, a1, a2]| {
                // Solves (I - companion(a)^T) zi = b[1:] - a[1:] b0 in closed form.
                let (c1, c2) = (b1 - a1 * b0, b2 - a2 * b0);
                let z0 = (c1 + c2) / (1.0 + a1 + a2);
                let zi = [scale * z0, scale * (c2 - a2 * z0)];
                scale *= (b0 + b1 + b2) / (1.0 + a1 + a2);
                zi
            })
            .collect()
    }

    /// The steady-state start of each lane for a constant input equal to
    /// that lane's `v`: [`Sos::zi`] scaled per lane.
    pub fn zi_lanes<const K: usize>(&self, v: &Lanes<K>) -> Vec<[Lanes<K>; 2]> {
        self.zi()
            .iter()
            .map(|z| [std::array::from_fn(|l| z[0] * v[l]), std::array::from_fn(|l| z[1] * v[l])])
            .collect()
    }

    /// Filters `x` in place, starting from states `zi` (zero if `None`).
    pub fn filter_in_place(&self, x: &mut [f64], zi: Option<&[[f64; 2]]>) {
        let start: Option<Vec<[Lanes<1>; 2]>> = zi.map(|z| z.iter().map(|s| [[s[0]], [s[1]]]).collect());
        self.filter_lanes(x.as_chunks_mut::<1>().0, start.as_deref());
    }

    /// Filters each lane of `x` in place from per-section, per-lane states,
    /// and returns the final states.
    #[inline(always)]
    pub fn filter_lanes<const K: usize>(&self, x: &mut [Lanes<K>], zi: Option<&[[Lanes<K>; 2]]>) -> Vec<[Lanes<K>; 2]> {
        self.filter_iter(x.iter_mut(), zi)
    }

    /// [`Sos::filter_lanes`] over the samples `x` yields, in its order (a
    /// reversed iterator filters backwards).
    #[inline(always)]
    pub fn filter_iter<'a, const K: usize>(
        &self,
        x: impl Iterator<Item = &'a mut Lanes<K>>,
        zi: Option<&[[Lanes<K>; 2]]>,
    ) -> Vec<[Lanes<K>; 2]> {
        // A fixed section count keeps the states in registers instead of
        // memory, off the recurrence's critical path.
        match (self.sections.len(), self.is_butterworth_shaped()) {
            (1, false) => self.filter_fixed::<K, 1, false>(x, zi),
            (2, false) => self.filter_fixed::<K, 2, false>(x, zi),
            (3, false) => self.filter_fixed::<K, 3, false>(x, zi),
            (4, false) => self.filter_fixed::<K, 4, false>(x, zi),
            (1, true) => self.filter_fixed::<K, 1, true>(x, zi),
            (2, true) => self.filter_fixed::<K, 2, true>(x, zi),
            (3, true) => self.filter_fixed::<K, 3, true>(x, zi),
            (4, true) => self.filter_fixed::<K, 4, true>(x, zi),
            _ => self.filter_any(x, zi),
        }
    }

    /// Whether every section's numerator is symmetric (`b2` is `b0`, bit for
    /// bit) and every section after the first has `b0 = 1`: the shape of a
    /// Butterworth low- or high-pass from scipy's `butter(..., output="sos")`
    /// (the gain in the first section), for which [`biquad_symmetric`]
    /// saves a multiply per section and sample, or two.
    fn is_butterworth_shaped(&self) -> bool {
        self.sections.iter().all(|s| s[2].to_bits() == s[0].to_bits()) && self.sections[1..].iter().all(|s| s[0] == 1.0)
    }

    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // lane loops over fixed K vectorise best
    fn filter_fixed<'a, const K: usize, const NS: usize, const BUTTERWORTH: bool>(
        &self,
        x: impl Iterator<Item = &'a mut Lanes<K>>,
        zi: Option<&[[Lanes<K>; 2]]>,
    ) -> Vec<[Lanes<K>; 2]> {
        let coef: [[f64; 6]; NS] = std::array::from_fn(|s| self.sections[s]);
        let mut state: [[Lanes<K>; 2]; NS] = std::array::from_fn(|s| zi.map_or([[0.0; K]; 2], |z| z[s]));
        for v in x {
            let mut u = *v;
            for (s, (&[b0, b1, b2, _, a1, a2], z)) in coef.iter().zip(state.iter_mut()).enumerate() {
                match (BUTTERWORTH, s) {
                    (false, _) => biquad(b0, b1, b2, a1, a2, z, &mut u),
                    (true, 0) => biquad_symmetric::<K, false>(b0, b1, a1, a2, z, &mut u),
                    (true, _) => biquad_symmetric::<K, true>(b0, b1, a1, a2, z, &mut u),
                }
            }
            *v = u;
        }
        state.to_vec()
    }

    /// [`Sos::filter_iter`] for any number of sections. Samples run in the
    /// outer loop so the sections' recurrences overlap.
    #[inline(always)]
    fn filter_any<'a, const K: usize>(
        &self,
        x: impl Iterator<Item = &'a mut Lanes<K>>,
        zi: Option<&[[Lanes<K>; 2]]>,
    ) -> Vec<[Lanes<K>; 2]> {
        let mut state: Vec<[Lanes<K>; 2]> = match zi {
            Some(z) => z.to_vec(),
            None => vec![[[0.0; K]; 2]; self.sections.len()],
        };
        for v in x {
            let mut u = *v;
            for (&[b0, b1, b2, _, a1, a2], z) in self.sections.iter().zip(state.iter_mut()) {
                biquad(b0, b1, b2, a1, a2, z, &mut u);
            }
            *v = u;
        }
        state
    }

    /// Zero-phase forward-backward filtering with odd extension of `padlen`
    /// samples at each end, as scipy's `sosfiltfilt(sos, x, padtype="odd",
    /// padlen=padlen)`.
    pub fn filtfilt(&self, x: &[f64], padlen: usize) -> Result<Vec<f64>> {
        Ok(self.filtfilt_lanes(x.as_chunks::<1>().0, padlen)?.into_flattened())
    }

    /// [`Sos::filtfilt`] on every lane.
    ///
    /// The filter is linear and time-invariant, so what the padded ends do is
    /// a fixed linear map of the edge samples: the state after the forward
    /// pass over the left padding is a linear function of `x[0..=padlen]`,
    /// and the state with which the backward pass enters the data is a
    /// linear function of the forward state at the data's end and of
    /// `x[n-1-padlen..n]`. Both maps are computed once per (filter, padlen)
    /// and kept, so a call filters the `n` data samples twice and applies
    /// two small matrices instead of filtering `n + 2 padlen` samples twice.
    /// The result equals the padded computation up to round-off.
    pub fn filtfilt_lanes<const K: usize>(&self, x: &[Lanes<K>], padlen: usize) -> Result<Vec<Lanes<K>>> {
        let mut y = x.to_vec();
        self.filtfilt_in_place(&mut y, padlen)?;
        Ok(y)
    }

    /// [`Sos::filtfilt_lanes`] over the samples themselves, with the same
    /// arithmetic.
#[inline(always)]
    pub(crate) fn filtfilt_in_place<const K: usize>(&self, y: &mut [Lanes<K>], padlen: usize) -> Result<()> {
        let n = y.len();
        if n < 2 {
            return Err(Error::Shape { name: "signal".into(), reason: format!("needs at least 2 samples, got {n}") });
        }
        if padlen >= n {
            return Err(invalid("padlen", format!("must be below the signal length {n}, got {padlen}")));
        }
        if padlen == 0 {
            // Without padding the backward start depends on the last forward
            // output itself; run the passes directly.
            let start = self.zi_lanes(&y[0]);
            self.filter_lanes(y, Some(&start));
            y.reverse();
            let start = self.zi_lanes(&y[0]);
            self.filter_lanes(y, Some(&start));
            y.reverse();
            return Ok(());
        }
        let maps = edge_maps(self, padlen);
        let start = maps.left_state(y.iter().copied());
        let edge = maps.right_edge(y.iter().rev().copied());
        let end = self.filter_lanes(y, Some(&start));
        let back = maps.right_state(edge, &end);
        self.filter_iter(y.iter_mut().rev(), Some(&back));
        Ok(())
    }

    /// The padded computation of [`Sos::filtfilt`], written out: odd
    /// extension, steady-state starts, forward and backward passes over
    /// every sample. The reference the edge maps are tested against.
    pub fn filtfilt_padded(&self, x: &[f64], padlen: usize) -> Vec<f64> {
        let n = x.len();
        let mut ext = Vec::with_capacity(n + 2 * padlen);
        ext.extend((1..=padlen).rev().map(|i| 2.0 * x[0] - x[i]));
        ext.extend_from_slice(x);
        ext.extend((1..=padlen).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
        for _ in 0..2 {
            let start = self.zi_lanes(&[ext[0]]);
            self.filter_lanes(ext.as_chunks_mut::<1>().0, Some(&start));
            ext.reverse();
        }
        ext[padlen..padlen + n].to_vec()
    }
}

/// One sample through one section (transposed direct form II), per lane:
/// `u` in, the section's output out, state `z` updated.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn biquad<const K: usize>(b0: f64, b1: f64, b2: f64, a1: f64, a2: f64, z: &mut [Lanes<K>; 2], u: &mut Lanes<K>) {
    for l in 0..K {
        let y = b0 * u[l] + z[0][l];
        z[0][l] = b1 * u[l] - a1 * y + z[1][l];
        z[1][l] = b2 * u[l] - a2 * y;
        u[l] = y;
    }
}

/// [`biquad`] for a section whose `b2` is `b0` (and, with `UNIT_B0`, `b0`
/// is 1): `b0 u` is made once for both places, and `1 * u` is `u` exactly,
/// so the result is bitwise [`biquad`]'s.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn biquad_symmetric<const K: usize, const UNIT_B0: bool>(b0: f64, b1: f64, a1: f64, a2: f64, z: &mut [Lanes<K>; 2], u: &mut Lanes<K>) {
    for l in 0..K {
        let t = if UNIT_B0 { u[l] } else { b0 * u[l] };
        let y = t + z[0][l];
        z[0][l] = b1 * u[l] - a1 * y + z[1][l];
        z[1][l] = t - a2 * y;
        u[l] = y;
    }
}

/// Rows a fused edge-map pass accumulates at once: `2 sections` for up to 4
/// sections (more go one row at a time).
const MAX_ROWS: usize = 8;

/// `sum_j w[j] v[j]` per lane, samples in the outer loop so lanes vectorise.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn dot_lanes<const K: usize>(w: &[f64], v: impl Iterator<Item = Lanes<K>>) -> Lanes<K> {
    let mut acc = [0.0; K];
    for (a, x) in w.iter().zip(v) {
        for l in 0..K {
            acc[l] += a * x[l];
        }
    }
    acc
}

/// One sample's weights in every row of an edge map (rows past
/// `2 sections` zero).
pub(crate) type EdgeColumn = [f64; MAX_ROWS];

/// The sums of the first `R` rows of an edge map over samples given one at a
/// time with their [`EdgeColumn`]: each row's sum in the same order as
/// [`dot_lanes`] alone, `R` of them side by side to overlap.
pub(crate) struct RowSums<const K: usize, const R: usize>([Lanes<K>; R]);

impl<const K: usize, const R: usize> RowSums<K, R> {
    #[inline(always)]
    pub(crate) fn new() -> Self {
        RowSums([[0.0; K]; R])
    }

    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn add(&mut self, col: &EdgeColumn, x: &Lanes<K>) {
        for r in 0..R {
            for l in 0..K {
                self.0[r][l] += col[r] * x[l];
            }
        }
    }

    pub(crate) fn into_vec(self) -> Vec<Lanes<K>> {
        self.0.to_vec()
    }
}

/// [`dot_lanes`] for the first `R` rows of a map at once, in one pass over
/// the samples: `cols[j]` is sample `j`'s column.
#[inline(always)]
fn dot_rows<const K: usize, const R: usize>(cols: &[EdgeColumn], v: impl Iterator<Item = Lanes<K>>) -> Vec<Lanes<K>> {
    let mut sums = RowSums::<K, R>::new();
    for (c, x) in cols.iter().zip(v) {
        sums.add(c, &x);
    }
    sums.into_vec()
}

/// The linear maps of a filter's padded ends (see [`Sos::filtfilt_lanes`]),
/// row-major: `left` is (2 sections) x (padlen + 1); `right` is
/// (2 sections) x (2 sections + padlen + 1).
#[derive(Debug)]
pub(crate) struct EdgeMaps {
    padlen: usize,
    sections: usize,
    left: Vec<f64>,
    right: Vec<f64>,
    /// `left` by column (rows past `2 sections` zero), for [`dot_rows`].
    left_cols: Vec<EdgeColumn>,
    /// The edge samples' columns of `right`, likewise.
    right_cols: Vec<EdgeColumn>,
}

impl EdgeMaps {
    fn new(padlen: usize, sections: usize, left: Vec<f64>, right: Vec<f64>) -> Self {
        let d = 2 * sections;
        let by_column = |map: &[f64], width: usize, first: usize| -> Vec<EdgeColumn> {
            (0..=padlen).map(|j| std::array::from_fn(|r| if r < d { map[r * width + first + j] } else { 0.0 })).collect()
        };
        let (left_cols, right_cols) = (by_column(&left, padlen + 1, 0), by_column(&right, d + padlen + 1, d));
        EdgeMaps { padlen, sections, left, right, left_cols, right_cols }
    }

    pub(crate) fn sections(&self) -> usize {
        self.sections
    }

    /// The columns of [`EdgeMaps::right_edge`]'s samples, `x[n-1]` first.
    pub(crate) fn right_columns(&self) -> &[EdgeColumn] {
        &self.right_cols
    }

    /// Every row's sum over `samples` (taking `padlen + 1` of them), from
    /// the map `rows` (row-major, rows `width` long, samples' weights from
    /// column `first`) or its columns `cols`.
    #[inline(always)]
    fn row_sums<const K: usize>(
        &self,
        rows: &[f64],
        width: usize,
        first: usize,
        cols: &[EdgeColumn],
        samples: impl Iterator<Item = Lanes<K>>,
    ) -> Vec<Lanes<K>> {
        let samples = samples.take(self.padlen + 1);
        match self.sections {
            1 => dot_rows::<K, 2>(cols, samples),
            2 => dot_rows::<K, 4>(cols, samples),
            3 => dot_rows::<K, 6>(cols, samples),
            4 => dot_rows::<K, 8>(cols, samples),
            _ => {
                let v: Vec<Lanes<K>> = samples.collect();
                rows.chunks_exact(width).map(|row| dot_lanes(&row[first..], v.iter().copied())).collect()
            }
        }
    }

    /// The forward pass's state after the left padding, from
    /// `x[0], x[1], ..., x[padlen]` (the first `padlen + 1` items of `x`).
    #[inline(always)]
    pub(crate) fn left_state<const K: usize>(&self, x: impl Iterator<Item = Lanes<K>>) -> Vec<[Lanes<K>; 2]> {
        let rows = self.row_sums(&self.left, self.padlen + 1, 0, &self.left_cols, x);
        rows.chunks_exact(2).map(|s| [s[0], s[1]]).collect()
    }

    /// The part of the backward pass's entry state that the right edge
    /// samples `x[n-1], x[n-2], ..., x[n-1-padlen]` contribute (the first
    /// `padlen + 1` items of `from_end`, taken before the forward pass
    /// overwrites them); pass `iter.by_ref()` to go on with the rest.
    #[inline(always)]
    pub(crate) fn right_edge<const K: usize>(&self, from_end: impl Iterator<Item = Lanes<K>>) -> Vec<Lanes<K>> {
        let d = 2 * self.sections;
        self.row_sums(&self.right, d + self.padlen + 1, d, &self.right_cols, from_end)
    }

    /// The backward pass's entry state: [`EdgeMaps::right_edge`] plus the
    /// forward pass's end state `end` through the map.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn right_state<const K: usize>(&self, edge: Vec<Lanes<K>>, end: &[[Lanes<K>; 2]]) -> Vec<[Lanes<K>; 2]> {
        let d = 2 * self.sections;
        let mut back = vec![[[0.0; K]; 2]; self.sections];
        for (r, (row, mut acc)) in self.right.chunks_exact(d + self.padlen + 1).zip(edge).enumerate() {
            for q in 0..d {
                for l in 0..K {
                    acc[l] += row[q] * end[q / 2][q % 2][l];
                }
            }
            back[r / 2][r % 2] = acc;
        }
        back
    }
}

type EdgeKey = (Vec<u64>, usize);

/// Edge maps are built once per (filter coefficients, padlen) and shared.
pub(crate) fn edge_maps(sos: &Sos, padlen: usize) -> std::sync::Arc<EdgeMaps> {
    use std::collections::HashMap;
    use std::sync::{Arc, Mutex, OnceLock};
    static CACHE: OnceLock<Mutex<HashMap<EdgeKey, Arc<EdgeMaps>>>> = OnceLock::new();
    let key = (sos.sections.iter().flatten().map(|v| v.to_bits()).collect(), padlen);
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(m) = cache.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
        return m.clone();
    }
    let built = Arc::new(build_edge_maps(sos, padlen));
    let mut guard = cache.lock().unwrap_or_else(|e| e.into_inner());
    // A study uses a handful of filters; keep the cache from growing without bound.
    if guard.len() > 64 {
        guard.clear();
    }
    guard.entry(key).or_insert(built).clone()
}

/// Filters `x` in place (one signal) from `start`; the final state, flat.
fn pass(sos: &Sos, x: &mut [f64], start: &[[Lanes<1>; 2]]) -> Vec<f64> {
    sos.filter_lanes(x.as_chunks_mut::<1>().0, Some(start)).iter().flat_map(|s| [s[0][0], s[1][0]]).collect()
}

/// Columns of the maps from unit inputs through the padded passes
/// (`p >= 1`).
fn build_edge_maps(sos: &Sos, p: usize) -> EdgeMaps {
    let ns = sos.sections.len();
    let d = 2 * ns;
    // Left: x[0..=p] -> forward state after the left padding.
    let mut left = vec![0.0; d * (p + 1)];
    for j in 0..=p {
        let xj = |i: usize| if i == j { 1.0 } else { 0.0 };
        let mut pad: Vec<f64> = (1..=p).rev().map(|i| 2.0 * xj(0) - xj(i)).collect();
        let start = sos.zi_lanes(&[pad[0]]);
        for (r, v) in pass(sos, &mut pad, &start).iter().enumerate() {
            left[r * (p + 1) + j] = *v;
        }
    }
    // Right: (forward end state, x[n-1-j] for j in 0..=p) -> backward entry state.
    let cols = d + p + 1;
    let mut right = vec![0.0; d * cols];
    for q in 0..cols {
        let mut state = vec![[[0.0]; 2]; ns];
        if q < d {
            state[q / 2][q % 2] = [1.0];
        }
        // e(j) = x[n-1-j]
        let e = |j: usize| if q >= d && q - d == j { 1.0 } else { 0.0 };
        let mut pad: Vec<f64> = (1..=p).map(|i| 2.0 * e(0) - e(i)).collect();
        pass(sos, &mut pad, &state);
        pad.reverse();
        let start = sos.zi_lanes(&[pad[0]]);
        for (r, v) in pass(sos, &mut pad, &start).iter().enumerate() {
            right[r * cols + q] = *v;
        }
    }
    EdgeMaps::new(p, ns, left, right)
}

/// Position from acceleration samples at times `t`, starting at rest at 0.
/// The acceleration is taken as linear between samples (first-order hold),
/// so the result is exact for any acceleration that is a polynomial of
/// degree <= 1 in time, and second-order accurate otherwise.
pub fn double_integrate(acc: &[f64], t: &[f64]) -> Vec<f64> {
    double_integrate_lanes(acc.as_chunks::<1>().0, t).into_flattened()
}

/// [`double_integrate`] on every lane.
pub fn double_integrate_lanes<const K: usize>(acc: &[Lanes<K>], t: &[f64]) -> Vec<Lanes<K>> {
    let mut z = acc.to_vec();
    double_integrate_in_place(&mut z, t);
    z
}

/// [`double_integrate_lanes`] over the accelerations themselves: each
/// sample becomes its position, with the same arithmetic.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
pub(crate) fn double_integrate_in_place<const K: usize>(x: &mut [Lanes<K>], t: &[f64]) {
    let Some(&first) = x.first() else {
        return;
    };
    let (mut prev, mut pos, mut vel) = (first, [0.0; K], [0.0; K]);
    x[0] = pos;
    for k in 1..x.len() {
        let acc = x[k];
        let h = t[k] - t[k - 1];
        let (h2_6, h_2) = (h * h / 6.0, 0.5 * h);
        for l in 0..K {
            pos[l] += h * vel[l] + h2_6 * (2.0 * prev[l] + acc[l]);
            vel[l] += h_2 * (prev[l] + acc[l]);
        }
        x[k] = pos;
        prev = acc;
    }
}

/// Legendre polynomials `P0..=P3` at `tau` in [-1, 1].
pub(crate) fn legendre(tau: f64) -> [f64; 4] {
    let t2 = tau * tau;
    [1.0, tau, 0.5 * (3.0 * t2 - 1.0), 0.5 * tau * (5.0 * t2 - 3.0)]
}

/// Removes the least-squares polynomial of `degree` (at most 3) in `t` from
/// `x`. Time is mapped to [-1, 1] and the fit uses Legendre polynomials,
/// whose normal equations are nearly diagonal, so one pass over the data
/// and a small solve are enough.
pub fn detrend(x: &[f64], t: &[f64], degree: usize) -> Result<Vec<f64>> {
    Ok(detrend_lanes(x.as_chunks::<1>().0, t, degree)?.into_flattened())
}

/// [`detrend`] on every lane (one fit per lane, one shared basis).
pub fn detrend_lanes<const K: usize>(x: &[Lanes<K>], t: &[f64], degree: usize) -> Result<Vec<Lanes<K>>> {
    let mut y = x.to_vec();
    detrend_in_place(&mut y, t, degree)?;
    Ok(y)
}

/// [`detrend_lanes`] over the samples themselves, with the same arithmetic.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
pub(crate) fn detrend_in_place<const K: usize>(x: &mut [Lanes<K>], t: &[f64], degree: usize) -> Result<()> {
    // A fixed basis size unrolls the per-sample loops over it.
    match degree {
        0 => detrend_fixed::<K, 1>(x, t),
        1 => detrend_fixed::<K, 2>(x, t),
        2 => detrend_fixed::<K, 3>(x, t),
        3 => detrend_fixed::<K, 4>(x, t),
        _ => Err(invalid("detrend_degree", format!("must be 0 to 3, got {degree}"))),
    }
}

/// [`detrend_in_place`] with a basis of `M` polynomials.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn detrend_fixed<const K: usize, const M: usize>(x: &mut [Lanes<K>], t: &[f64]) -> Result<()> {
    let (n, degree) = (x.len(), M - 1);
    if n <= degree {
        return Err(Error::Shape {
            name: "signal".into(),
            reason: format!("detrending to degree {degree} needs more than {degree} samples, got {n}"),
        });
    }
    let (t0, t1) = (t[0], t[n - 1]);
    let (mid, half) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
    if half <= 0.0 {
        return Err(invalid("time", "must span a positive interval"));
    }
    let m = M;
    let mut sums = [[0.0; 4]; 4];
    let mut rhs = [[0.0; K]; 4];
    for (xi, ti) in x.iter().zip(t) {
        let p = legendre((ti - mid) / half);
        for a in 0..m {
            for l in 0..K {
                rhs[a][l] += p[a] * xi[l];
            }
            for b in 0..=a {
                sums[a][b] += p[a] * p[b];
            }
        }
    }
    let gram = DMatrix::<f64>::from_fn(m, m, |a, b| if b <= a { sums[a][b] } else { sums[b][a] });
    let chol = gram
        .cholesky()
        .ok_or_else(|| Error::Numerical("detrending basis is singular (too few distinct times)".into()))?;
    let mut coef = [[0.0; K]; 4];
    for l in 0..K {
        let c = chol.solve(&DVector::from_fn(m, |a, _| rhs[a][l]));
        for a in 0..m {
            coef[a][l] = c[a];
        }
    }
    for (xi, ti) in x.iter_mut().zip(t) {
        let p = legendre((ti - mid) / half);
        // Each lane's fit summed from its first term (as a sum from -0 is).
        let mut fit = [0.0; K];
        for l in 0..K {
            fit[l] = coef[0][l] * p[0];
        }
        for a in 1..m {
            for l in 0..K {
                fit[l] += coef[a][l] * p[a];
            }
        }
        for l in 0..K {
            xi[l] -= fit[l];
        }
    }
    Ok(())
}

/// `x` sampled at strictly increasing `s`, linearly interpolated onto the
/// grid `s[0] + j dx` up to `s[last]`.
pub fn resample(s: &[f64], x: &[f64], dx: f64) -> (Vec<f64>, Vec<f64>) {
    let (grid, out) = resample_lanes(s, x.as_chunks::<1>().0, dx);
    (grid, out.into_flattened())
}

/// [`resample`] on every lane.
pub fn resample_lanes<const K: usize>(s: &[f64], x: &[Lanes<K>], dx: f64) -> (Vec<f64>, Vec<Lanes<K>>) {
    let plan = resample_weights(s, dx);
    let grid = (0..plan.len()).map(|j| s[0] + j as f64 * dx).collect();
    let mut out = vec![[0.0; K]; plan.len()];
    resample_into(&plan, x, &mut out);
    (grid, out)
}

/// `x` at the grid points of `plan` ([`resample_weights`]) into `out`, one
/// per point.
#[inline(always)]
pub(crate) fn resample_into<const K: usize>(plan: &[(usize, f64)], x: &[Lanes<K>], out: &mut [Lanes<K>]) {
    for (o, &(k, w)) in out.iter_mut().zip(plan) {
        *o = std::array::from_fn(|l| (1.0 - w) * x[k][l] + w * x[k + 1][l]);
    }
}

/// For each point `s[0] + j dx` of the grid up to `s[last]`: the interval
/// `k` of `s` it falls in and its weight `w`, so that the resampled value
/// is `(1 - w) x[k] + w x[k + 1]`.
pub(crate) fn resample_weights(s: &[f64], dx: f64) -> Vec<(usize, f64)> {
    let n = ((s[s.len() - 1] - s[0]) / dx + 1e-9).floor() as usize + 1;
    let mut k = 0;
    (0..n)
        .map(|j| {
            let p = s[0] + j as f64 * dx;
            while k + 2 < s.len() && s[k + 1] < p {
                k += 1;
            }
            (k, ((p - s[k]) / (s[k + 1] - s[k])).clamp(0.0, 1.0))
        })
        .collect()
}
