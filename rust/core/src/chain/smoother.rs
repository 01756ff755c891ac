//! The model-based estimator of the profile: a Kalman filter over a linear
//! state model of the vehicle, the road under its wheels and the sensors'
//! slow errors, with a Rauch-Tung-Striebel backward pass (Rauch, Tung and
//! Striebel, "Maximum likelihood estimates of linear dynamic systems", AIAA
//! J. 3(8), 1965; Simon, *Optimal State Estimation*, Wiley 2006, ch. 9).
//!
//! The state model is continuous in time and its speed-dependent parts are
//! linear in the speed `v` (the road is a process in distance, so a step of
//! `dt` s at `v` m/s moves it by `v dt` m):
//!
//! ```text
//! x' = (F0 + v F1) x + w,     E[w w^T] = (Q0 + v Q1) delta(t)
//! y  = H x + e,               E[e e^T] = diag(r_const + r_density / dt)
//! ```
//!
//! with `y = (accelerometer reading - g, laser reading, ...)`; rows after
//! the second are pseudo-measurements a sample may lack. Each step between
//! two samples is discretised exactly (Van Loan, "Computing integrals
//! involving the matrix exponential", IEEE Trans. Autom. Control 23(3),
//! 1978), so the time step follows the samples: varying speed and a
//! standstill (`v = 0`, the road frozen, the body still measured) need no
//! division by the speed.
//!
//! The covariances and gains depend only on the sampling, not on the
//! readings ([`Gains::new`]); records sampled alike share them, and each
//! record then costs only the forward and backward passes over its means
//! ([`Gains::smooth_lanes`]). Consecutive steps with the same `dt` and `v`
//! reuse one discretisation, and once the filter's covariance stops
//! changing, one set of gains.

use nalgebra::{DMatrix, DVector};

use crate::chain::filter::{detrend_in_place, double_integrate_in_place, Lanes};
use crate::chain::measure::{Chain, Profile};
use crate::chain::standstill::{moves_throughout, settle_lanes};
use crate::check;
use crate::error::{invalid, Error, Result};

/// Relative change in `dt` or `v` under which two steps share their
/// discretisation (sampling clocks jitter in their last bits).
const SAME_STEP: f64 = 1e-9;
/// Relative change of the filtered covariance under which the filter is
/// taken as converged and its gains as constant.
const CONVERGED: f64 = 1e-12;

/// The continuous-time state model (see the module docs), SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct StateModel {
    /// Speed-independent dynamics, 1/s (n x n).
    pub f0: DMatrix<f64>,
    /// Dynamics per unit speed, 1/m (n x n).
    pub f1: DMatrix<f64>,
    /// Speed-independent white-noise intensity (n x n, symmetric).
    pub q0: DMatrix<f64>,
    /// Noise intensity per unit speed (n x n, symmetric).
    pub q1: DMatrix<f64>,
    /// Measurement rows (p x n, p >= 2): the accelerometer (m/s^2), the
    /// laser (m), a pitch-rate gyro (rad/s) if `measured` is 3, then
    /// pseudo-measurements.
    pub h: DMatrix<f64>,
    /// The rows every sample reads from its sensors: 2 (the accelerometer
    /// and the laser) or 3 (and the gyro). The rows after them are
    /// pseudo-measurements, each present where its wheel's road is known.
    pub measured: usize,
    /// Per-sample measurement variances, one per row.
    pub r_const: Vec<f64>,
    /// Measurement noise densities that a sample averages over its step
    /// (variance `r_density / dt`), one per row.
    pub r_density: Vec<f64>,
    /// Covariance of the state at the first sample (n x n).
    pub p0: DMatrix<f64>,
    /// The state whose smoothed value is the road under the laser, m.
    pub output: usize,
    /// How a varying speed's longitudinal acceleration acts, if it does.
    pub longitudinal: Option<Longitudinal>,
}

/// A varying speed's longitudinal acceleration `a` (m/s^2, the encoder's
/// `d^2 s / dt^2`) as a known input: it adds `g a` to the state's rate (the
/// pitch moment of a CG above the road) and `acc_gain a - a x[pitch]` to
/// the accelerometer's reading (the body point's own share of it, and the
/// body's pitch tilting the accelerometer into it, linearised). The part of
/// the state it drives, from rest at the first sample, is taken out of the
/// readings before the passes ([`Gains::take_out_known`]); the tilt of the
/// rest of the pitch (from the road) stays an error the model does not have.
#[derive(Debug, Clone, PartialEq)]
pub struct Longitudinal {
    pub g: DVector<f64>,
    pub acc_gain: f64,
    pub pitch: Option<usize>,
    /// A state for the laser's scale error, if the model has one: the
    /// laser's row reads it times the laser's reading of the state the input
    /// drives (the body's dive under braking, tens of mm, which a scale
    /// error of some percent reads as a millimetre of road).
    pub laser_scale: Option<usize>,
    /// A state for the accelerometer's scale error, if the model has one:
    /// its row reads it times the accelerometer's reading of what the input
    /// drives (the body's and the braking's own acceleration).
    pub acc_scale: Option<usize>,
    /// Gravity, m/s^2: a pitched accelerometer reads `g cos(theta)`, which
    /// the braking pitch (some 10 mrad) lowers by `g theta^2 / 2`.
    pub gravity: f64,
}

impl StateModel {
    pub fn states(&self) -> usize {
        self.f0.nrows()
    }

    pub fn rows(&self) -> usize {
        self.h.nrows()
    }

    pub fn validate(&self) -> Result<()> {
        let n = self.states();
        let p = self.rows();
        if n == 0 {
            return Err(invalid("f0", "the model has no states"));
        }
        if p < 2 {
            return Err(Error::Shape { name: "h".into(), reason: format!("needs the accelerometer's and the laser's rows, got {p}") });
        }
        if !(2..=3).contains(&self.measured) || self.measured > p {
            return Err(invalid("measured", format!("must be 2 (accelerometer, laser) or 3 (and a gyro) and at most the rows ({p}), got {}", self.measured)));
        }
        for (name, m, rows) in [
            ("f0", &self.f0, n),
            ("f1", &self.f1, n),
            ("q0", &self.q0, n),
            ("q1", &self.q1, n),
            ("p0", &self.p0, n),
            ("h", &self.h, p),
        ] {
            if m.nrows() != rows || m.ncols() != n {
                return Err(Error::Shape {
                    name: name.into(),
                    reason: format!("expected {rows} x {n}, got {} x {}", m.nrows(), m.ncols()),
                });
            }
            check::all_finite(name, m.as_slice())?;
        }
        for (name, m) in [("q0", &self.q0), ("q1", &self.q1), ("p0", &self.p0)] {
            if (m - m.transpose()).amax() > 1e-9 * m.amax().max(f64::MIN_POSITIVE) {
                return Err(invalid(name, "must be symmetric"));
            }
        }
        if self.p0.clone().cholesky().is_none() {
            return Err(invalid("p0", "must be positive definite"));
        }
        for (name, v) in [("r_const", &self.r_const), ("r_density", &self.r_density)] {
            if v.len() != p {
                return Err(Error::Shape { name: name.into(), reason: format!("expected one value per row ({p}), got {}", v.len()) });
            }
            for &x in v {
                check::non_negative(name, x)?;
            }
        }
        if let Some(i) = (0..p).find(|&i| self.r_const[i] + self.r_density[i] <= 0.0) {
            return Err(invalid("r_const", format!("row {i} has no noise (a floor keeps the filter regular)")));
        }
        if self.output >= n {
            return Err(invalid("output", format!("state {} does not exist (the model has {n})", self.output)));
        }
        if let Some(lon) = &self.longitudinal {
            if lon.g.len() != n {
                return Err(Error::Shape { name: "longitudinal".into(), reason: format!("expected {n} values, got {}", lon.g.len()) });
            }
            check::all_finite("longitudinal", lon.g.as_slice())?;
            check::finite("longitudinal_acc", lon.acc_gain)?;
            if lon.pitch.is_some_and(|i| i >= n) {
                return Err(invalid("pitch", format!("state {} does not exist (the model has {n})", lon.pitch.unwrap_or(0))));
            }
            for (name, state) in [("laser_scale", lon.laser_scale), ("acc_scale", lon.acc_scale)] {
                if let Some(i) = state.filter(|&i| i >= n) {
                    return Err(invalid(name, format!("state {i} does not exist (the model has {n})")));
                }
            }
        }
        Ok(())
    }

    /// What one step of `dt` s at `v` m/s does to the longitudinal input:
    /// `int_0^dt exp(F s) ds g`, the state a unit acceleration held over the
    /// step adds (the top right of `exp([[F, g], [0, 0]] dt)`); empty
    /// without the input.
    fn input_step(&self, dt: f64, v: f64) -> Vec<f64> {
        let Some(lon) = &self.longitudinal else {
            return Vec::new();
        };
        let n = self.states();
        let mut m = DMatrix::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&((&self.f0 + &self.f1 * v) * dt));
        m.view_mut((0, n), (n, 1)).copy_from(&(&lon.g * dt));
        m.exp().view((0, n), (n, 1)).iter().copied().collect()
    }

    /// The exact discretisation over `dt` s at `v` m/s: the transition and
    /// the covariance of the noise one step adds.
    fn discretise(&self, dt: f64, v: f64) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let n = self.states();
        let f = &self.f0 + &self.f1 * v;
        let q = &self.q0 + &self.q1 * v;
        let mut m = DMatrix::zeros(2 * n, 2 * n);
        m.view_mut((0, 0), (n, n)).copy_from(&(-&f * dt));
        m.view_mut((0, n), (n, n)).copy_from(&(&q * dt));
        m.view_mut((n, n), (n, n)).copy_from(&(f.transpose() * dt));
        let e = m.exp();
        let phi = e.view((n, n), (n, n)).transpose();
        let qd = &phi * e.view((0, n), (n, n));
        let qd = (&qd + qd.transpose()) * 0.5;
        if !phi.iter().chain(qd.iter()).all(|x| x.is_finite()) {
            return Err(Error::Numerical(format!("the state model does not discretise over {dt} s at {v} m/s")));
        }
        Ok((phi, qd))
    }
}

/// The filter's and the smoother's gains for one sampling (see the module
/// docs). Step `k` goes from sample `k` to `k + 1`.
#[derive(Debug, Clone)]
pub struct Gains {
    n: usize,
    p: usize,
    /// Rows read from the sensors ([`StateModel::measured`]).
    measured: usize,
    /// `H` row-major (p x n).
    h: Vec<f64>,
    /// Distinct transitions (row-major), and which one each step uses.
    steps: Vec<Vec<f64>>,
    /// Per distinct transition, its longitudinal input column (empty: none).
    inputs: Vec<Vec<f64>>,
    /// The pitch state, and per sample what the accelerometer's row loses
    /// per radian of it, `a + g theta_a` (m/s^2: the longitudinal
    /// acceleration and gravity about the pitch the input drives; empty:
    /// none).
    pitch: usize,
    tilt: Vec<f64>,
    /// The scale-error states (the accelerometer's, the laser's), and per
    /// sample what their rows read per unit of each: the sensor's reading of
    /// what the input drives, m/s^2 and m (empty: none).
    scale_states: [usize; 2],
    scale: Vec<[f64; 2]>,
    step_of: Vec<u32>,
    /// Distinct (Kalman gain n x p, smoother gain n x n) pairs, row-major,
    /// and which pair each sample uses (the last sample's smoother gain is
    /// unused; a row a sample lacks has a zero gain). Shared: a model that
    /// never settles has a pair per sample, tens of megabytes, which
    /// [`Gains::truncated`] must not copy for every run.
    gains: std::sync::Arc<Vec<(Vec<f64>, Vec<f64>)>>,
    gain_of: Vec<u32>,
    output: usize,
}

/// A symmetric covariance as it is if it is positive semi-definite, else
/// with its negative eigenvalues set to 0. A noiseless laser read over and
/// over while the car stands pins some directions down to round-off, where
/// the updates' cancellations leave them a little below 0; uncorrected,
/// they grow from sample to sample.
fn semidefinite(p: DMatrix<f64>) -> DMatrix<f64> {
    let n = p.nrows();
    let scale = p.diagonal().max().max(f64::MIN_POSITIVE);
    if p.diagonal().iter().all(|&d| d >= 0.0) && (&p + DMatrix::identity(n, n) * (1e-15 * scale)).cholesky().is_some() {
        return p;
    }
    let eig = p.symmetric_eigen();
    let clipped = eig.eigenvalues.map(|l| l.max(0.0));
    &eig.eigenvectors * DMatrix::from_diagonal(&clipped) * eig.eigenvectors.transpose()
}

fn relative_change(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

/// `out = m x` for a row-major `rows x cols` matrix, on `K` vectors side by
/// side (each lane's sums in the same order as with one). Rows go four at a
/// time: one row's sum is a chain of dependent multiply-adds, and four
/// independent chains keep the multiply-add units busy while each waits.
#[inline(always)]
fn mat_lanes<const K: usize>(m: &[f64], x: &[[f64; K]], out: &mut [[f64; K]]) {
    let cols = x.len();
    if cols == 0 {
        out.fill([0.0; K]);
        return;
    }
    let mut blocks = out.chunks_exact_mut(4);
    let mut rows = m.chunks_exact(4 * cols);
    for (o, block) in (&mut blocks).zip(&mut rows) {
        rows_lanes::<4, K>(block, x, o);
    }
    let (o, block) = (blocks.into_remainder(), rows.remainder());
    match o.len() {
        0 => {}
        1 => rows_lanes::<1, K>(block, x, o),
        2 => rows_lanes::<2, K>(block, x, o),
        _ => rows_lanes::<3, K>(block, x, o),
    }
}

/// [`mat_lanes`] for `R` rows, their sums interleaved.
#[inline(always)]
fn rows_lanes<const R: usize, const K: usize>(m: &[f64], x: &[[f64; K]], out: &mut [[f64; K]]) {
    let cols = x.len();
    let mut acc = [[0.0; K]; R];
    for (j, xj) in x.iter().enumerate() {
        for (r, a) in acc.iter_mut().enumerate() {
            let w = m[r * cols + j];
            for l in 0..K {
                a[l] += w * xj[l];
            }
        }
    }
    out.copy_from_slice(&acc);
}

impl Gains {
    /// Runs the covariance recursions of the filter and the smoother over
    /// samples at `time` (s, increasing) and `distance` (m, never
    /// decreasing: equal distances are a standstill). `present` says, per
    /// sample and pseudo-measurement row (sample-major, `p - measured` each),
    /// whether the sample has it; empty when the model has none.
    pub fn new(model: &StateModel, time: &[f64], distance: &[f64], present: &[bool]) -> Result<Self> {
        model.validate()?;
        let n_samples = time.len();
        if n_samples < 2 {
            return Err(Error::Shape { name: "time".into(), reason: format!("needs at least 2 samples, got {n_samples}") });
        }
        check::series("time", time, n_samples)?;
        check::series("distance", distance, n_samples)?;
        check::increasing("time", time)?;
        check::non_decreasing("distance", distance)?;
        let (n, p) = (model.states(), model.rows());
        let measured = model.measured;
        let extra = p - measured;
        if present.len() != n_samples * extra {
            return Err(Error::Shape {
                name: "present".into(),
                reason: format!("expected {} flags ({extra} per sample), got {}", n_samples * extra, present.len()),
            });
        }
        // The body's pitch tilts the accelerometer into a varying speed's
        // longitudinal acceleration: its row reads `-a_k` on the pitch.
        let pitch = model.longitudinal.as_ref().and_then(|lon| lon.pitch);
        let scale_states = model.longitudinal.as_ref().map_or([None, None], |lon| [lon.acc_scale, lon.laser_scale]);
        let scaled = scale_states.iter().any(Option::is_some);
        let acc_gain = model.longitudinal.as_ref().map_or(0.0, |lon| lon.acc_gain);
        let driving = pitch.is_some() || scaled;
        let a = if driving { encoder_acceleration(time, distance) } else { Vec::new() };
        let gravity = model.longitudinal.as_ref().map_or(0.0, |lon| lon.gravity);
        // Per sample, the accelerometer row's change on the pitch: `-(a +
        // g theta_a)`, theta_a the pitch the input drives from rest.
        let mut tilt = Vec::with_capacity(a.len());
        let mut scale = Vec::with_capacity(a.len());
        let mut driven = DVector::<f64>::zeros(n);
        let tilted = |tilt: &[f64], k: usize| tilt.get(k).copied().unwrap_or(0.0);
        let identity = DMatrix::<f64>::identity(n, n);
        let mut steps: Vec<(DMatrix<f64>, DMatrix<f64>)> = Vec::new();
        let mut inputs: Vec<Vec<f64>> = Vec::new();
        let mut step_of = Vec::with_capacity(n_samples - 1);
        let mut last_step = (f64::NAN, f64::NAN);
        let mut filter: Vec<(DMatrix<f64>, DMatrix<f64>)> = Vec::new(); // (K n x p, filtered P)
        let mut filter_of = Vec::with_capacity(n_samples);
        // Distinct predicted covariances, and which one each sample has.
        let mut predicted: Vec<DMatrix<f64>> = vec![model.p0.clone()];
        let mut predicted_of = Vec::with_capacity(n_samples);
        let mut converged = false;
        let rows_of = |k: usize| -> Vec<usize> {
            (0..p).filter(|&i| i < measured || present[k * extra + i - measured]).collect()
        };
        for k in 0..n_samples {
            let dt = if k + 1 < n_samples { time[k + 1] - time[k] } else { time[k] - time[k - 1] };
            predicted_of.push((predicted.len() - 1) as u32);
            let rows = rows_of(k);
            if let Some(i) = pitch {
                tilt.push(a[k] + gravity * driven[i]);
            }
            if scaled {
                let read = |row: usize| model.h.row(row).iter().zip(driven.iter()).map(|(h, x)| h * x).sum::<f64>();
                // A sensor without a scale state reads nothing through one.
                let [acc, laser] = scale_states.map(|s| s.is_some());
                scale.push([if acc { read(0) + acc_gain * a[k] } else { 0.0 }, if laser { read(1) } else { 0.0 }]);
            }
            let coefficients = |k: usize| scale.get(k).copied().unwrap_or([0.0; 2]);
            if k > 0 && (rows != rows_of(k - 1) || tilted(&tilt, k) != tilted(&tilt, k - 1) || coefficients(k) != coefficients(k - 1)) {
                converged = false;
            }
            if !(converged && k > 0) {
                let p_pred = &predicted[predicted.len() - 1];
                let mut h = model.h.select_rows(&rows);
                if let Some(i) = pitch {
                    h[(0, i)] -= tilted(&tilt, k);
                }
                for (row, state) in scale_states.iter().enumerate() {
                    if let Some(j) = *state {
                        h[(row, j)] += coefficients(k)[row];
                    }
                }
                let r = DMatrix::from_diagonal(&DVector::from_iterator(
                    rows.len(),
                    rows.iter().map(|&i| model.r_const[i] + model.r_density[i] / dt),
                ));
                let s = &h * p_pred * h.transpose() + &r;
                let s_inv = s
                    .try_inverse()
                    .ok_or_else(|| Error::Numerical("the innovation covariance is singular".into()))?;
                let gain = p_pred * h.transpose() * s_inv;
                let ikh = &identity - &gain * &h;
                let p_filt = &ikh * p_pred * ikh.transpose() + &gain * &r * gain.transpose();
                let p_filt = semidefinite((&p_filt + p_filt.transpose()) * 0.5);
                if let Some((_, last)) = filter.last() {
                    let change = (&p_filt - last).amax() / p_filt.amax().max(f64::MIN_POSITIVE);
                    converged = change < CONVERGED;
                }
                let mut full = DMatrix::zeros(n, p);
                for (c, &i) in rows.iter().enumerate() {
                    full.set_column(i, &gain.column(c));
                }
                filter.push((full, p_filt));
            }
            filter_of.push((filter.len() - 1) as u32);
            if k + 1 == n_samples {
                break;
            }
            let v = (distance[k + 1] - distance[k]) / dt;
            let same = relative_change(dt, last_step.0) < SAME_STEP
                && (relative_change(v, last_step.1) < SAME_STEP || (v == 0.0 && last_step.1 == 0.0));
            if !same {
                steps.push(model.discretise(dt, v)?);
                inputs.push(model.input_step(dt, v));
                last_step = (dt, v);
                converged = false;
            }
            step_of.push((steps.len() - 1) as u32);
            if driving {
                let input = &inputs[inputs.len() - 1];
                driven = &steps[steps.len() - 1].0 * &driven + DVector::from_column_slice(input) * a[k];
            }
            if !converged {
                let (_, p_filt) = &filter[filter.len() - 1];
                let (f, qd) = &steps[steps.len() - 1];
                let p_pred = f * p_filt * f.transpose() + qd;
                predicted.push(semidefinite((&p_pred + p_pred.transpose()) * 0.5));
            }
        }
        // The smoother's gains J_k = P_k|k F_k^T P_k+1|k^-1. A sample whose
        // filter, step and next prediction are those of the sample after it
        // shares that sample's gains.
        let mut gains: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
        let mut gain_of = vec![0u32; n_samples];
        let last = filter_of[n_samples - 1] as usize;
        gains.push((row_major(&filter[last].0), vec![0.0; n * n]));
        let mut key: Option<(u32, u32, u32)> = None;
        for k in (0..n_samples - 1).rev() {
            let this = (filter_of[k], step_of[k], predicted_of[k + 1]);
            let (gain, p_filt) = &filter[this.0 as usize];
            let p_next = &predicted[this.2 as usize];
            if key != Some(this) {
                let f = &steps[this.1 as usize].0;
                // The predicted covariance is semi-definite (`semidefinite`),
                // but a long standstill of a model without process noise
                // narrows some of its directions to round-off; a jitter far
                // below any physical variance keeps it invertible.
                let jitter = 1e-13 * p_next.diagonal().max();
                let chol = (p_next + DMatrix::identity(n, n) * jitter)
                    .cholesky()
                    .ok_or_else(|| Error::Numerical("the predicted covariance is not positive definite".into()))?;
                // J = P F^T P_next^-1, i.e. P_next J^T = F P.
                let j = chol.solve(&(f * p_filt)).transpose();
                gains.push((row_major(gain), row_major(&j)));
                key = Some(this);
            }
            gain_of[k] = (gains.len() - 1) as u32;
        }
        Ok(Gains {
            n,
            p,
            measured,
            h: row_major(&model.h),
            steps: steps.iter().map(|(f, _)| row_major(f)).collect(),
            inputs,
            pitch: pitch.unwrap_or(0),
            tilt,
            scale_states: scale_states.map(|s| s.unwrap_or(0)),
            scale,
            step_of,
            gains: std::sync::Arc::new(gains),
            gain_of,
            output: model.output,
        })
    }

    pub fn samples(&self) -> usize {
        self.gain_of.len()
    }

    /// These gains for the record's first `samples` samples. The filter's
    /// gains and the smoother's `J_k = P_k|k F_k^T P_k+1|k^-1` depend on the
    /// samples up to `k + 1` alone, and a record's last sample uses no `J`,
    /// so they are exactly what [`Gains::new`] gives for the shorter record
    /// (a test holds them bitwise equal): gains made once for a record a
    /// little longer serve every run whose encoder triggers fewer samples.
    /// None for more samples than these gains have, fewer than 2, or when
    /// the input changes the rows per sample (the pitch tilting the
    /// accelerometer's, the laser's scale error: their last sample's
    /// coefficient comes from an end difference of the longer record).
    pub fn truncated(&self, samples: usize) -> Option<Gains> {
        let n = self.samples();
        if samples > n || samples < 2 || self.tilt.iter().chain(self.scale.as_flattened()).any(|&t| t != 0.0) {
            return None;
        }
        let mut out = self.clone();
        out.gain_of.truncate(samples);
        out.step_of.truncate(samples - 1);
        out.tilt.truncate(samples);
        out.scale.truncate(samples);
        Some(out)
    }

    /// Takes out of lane `l` of the readings `y` (sample-major, the
    /// sensors' rows: the accelerometer's and the laser's, gravity and the
    /// laser's mean removed, and the gyro's if measured) what the
    /// longitudinal acceleration `a` (m/s^2 per sample, held over each step)
    /// makes them read, through the state it drives from rest at the first
    /// sample.
    pub fn take_out_known<const K: usize>(&self, lon: &Longitudinal, a: &[f64], y: &mut [[f64; K]], l: usize) {
        let (n, m) = (self.n, self.measured);
        let (h_acc, h_laser) = (&self.h[..n], &self.h[n..2 * n]);
        let dot = |h: &[f64], x: &[f64]| h.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
        let mut x = vec![0.0_f64; n];
        let mut next = vec![0.0_f64; n];
        for (k, &ak) in a.iter().enumerate() {
            let tilt = lon.pitch.map_or(0.0, |i| ak * x[i].sin() + lon.gravity * (1.0 - x[i].cos()));
            y[m * k][l] -= dot(h_acc, &x) + lon.acc_gain * ak - tilt;
            y[m * k + 1][l] -= dot(h_laser, &x);
            for r in 2..m {
                y[m * k + r][l] -= dot(&self.h[r * n..(r + 1) * n], &x);
            }
            if k + 1 == a.len() {
                break;
            }
            let s = self.step_of[k] as usize;
            let (f, g) = (&self.steps[s], &self.inputs[s]);
            for (i, out) in next.iter_mut().enumerate() {
                *out = dot(&f[i * n..(i + 1) * n], &x) + g[i] * ak;
            }
            std::mem::swap(&mut x, &mut next);
        }
    }

    /// The smoothed road under the laser (m) at each sample from the
    /// accelerometer's readings with gravity removed (m/s^2) and the laser's
    /// (m), for a model without pseudo-measurements.
    pub fn smooth(&self, acceleration: &[f64], laser: &[f64]) -> Result<Vec<f64>> {
        if self.p != 2 {
            return Err(invalid("measurements", format!("the model has {} rows beyond the accelerometer's and the laser's", self.p - 2)));
        }
        let y: Vec<f64> = acceleration.iter().zip(laser).flat_map(|(&a, &h)| [a, h]).collect();
        check::series("acceleration", acceleration, self.samples())?;
        check::series("laser", laser, self.samples())?;
        Ok(self.smooth_lanes::<1>(y.as_chunks::<1>().0, &[self.output])?.remove(0).into_flattened())
    }

    /// The smoothed values of `states` at each sample of `K` records sampled
    /// alike, side by side, from their measurements `y` (sample-major, `p`
    /// per sample: a row the sample lacks is not read, but must be finite);
    /// each lane is bitwise its record smoothed alone.
    pub fn smooth_lanes<const K: usize>(&self, y: &[[f64; K]], states: &[usize]) -> Result<Vec<Vec<[f64; K]>>> {
        let (n, p, n_samples) = (self.n, self.p, self.samples());
        check::series("measurements", y.as_flattened(), n_samples * p * K)?;
        if let Some(&s) = states.iter().find(|&&s| s >= n) {
            return Err(invalid("states", format!("state {s} does not exist (the model has {n})")));
        }
        // The passes' buffers are megabytes: kept per thread, not faulted in
        // afresh for every record.
        PASSES.with_borrow_mut(|(filtered, predicted)| {
            // Every mean is written before it is read but the first
            // prediction, the zero state: zeroing megabytes per record costs
            // more than the record's filter.
            let len = n_samples * n * K;
            for buffer in [&mut *filtered, &mut *predicted] {
                buffer.resize(buffer.len().max(len), 0.0);
            }
            predicted[..n * K].fill(0.0);
            let filtered = filtered[..len].as_chunks_mut::<K>().0;
            let predicted = predicted[..len].as_chunks_mut::<K>().0;
            Ok(crate::simd::widest(#[inline(always)] || self.passes(y, states, filtered, predicted)))
        })
    }

    /// The forward and backward passes of [`Gains::smooth_lanes`] over
    /// buffers of `samples x n` lanes each, the first prediction zeroed.
    #[inline(always)]
    fn passes<const K: usize>(
        &self,
        y: &[[f64; K]],
        states: &[usize],
        filtered: &mut [[f64; K]],
        predicted: &mut [[f64; K]],
    ) -> Vec<Vec<[f64; K]>> {
        let (n, p, n_samples) = (self.n, self.p, self.samples());
        let mut hx = vec![[0.0; K]; p];
        let mut nu = vec![[0.0; K]; p];
        let mut work = vec![[0.0; K]; n];
        for k in 0..n_samples {
            let (done, rest) = predicted.split_at_mut((k + 1) * n);
            let xp = &done[k * n..];
            mat_lanes(&self.h, xp, &mut hx);
            if let Some(&a) = self.tilt.get(k) {
                for l in 0..K {
                    hx[0][l] -= a * xp[self.pitch][l];
                }
            }
            if let Some(c) = self.scale.get(k) {
                for (row, (&c, &j)) in c.iter().zip(&self.scale_states).enumerate() {
                    for l in 0..K {
                        hx[row][l] += c * xp[j][l];
                    }
                }
            }
            for ((v, yi), h) in nu.iter_mut().zip(&y[k * p..(k + 1) * p]).zip(&hx) {
                *v = std::array::from_fn(|l| yi[l] - h[l]);
            }
            let gain = &self.gains[self.gain_of[k] as usize].0;
            let xf = &mut filtered[k * n..(k + 1) * n];
            mat_lanes(gain, &nu, xf);
            for (a, b) in xf.iter_mut().zip(xp) {
                *a = std::array::from_fn(|l| a[l] + b[l]);
            }
            if k + 1 < n_samples {
                mat_lanes(&self.steps[self.step_of[k] as usize], xf, &mut rest[..n]);
            }
        }
        let mut out: Vec<Vec<[f64; K]>> = states.iter().map(|_| vec![[0.0; K]; n_samples]).collect();
        let mut xs = filtered[(n_samples - 1) * n..].to_vec();
        for (o, &s) in out.iter_mut().zip(states) {
            o[n_samples - 1] = xs[s];
        }
        for k in (0..n_samples - 1).rev() {
            let j = &self.gains[self.gain_of[k] as usize].1;
            // Zipped slices, not indices: the loops vectorise only without
            // their bounds checks.
            for ((w, x), xp) in work.iter_mut().zip(&xs).zip(&predicted[(k + 1) * n..(k + 2) * n]) {
                *w = std::array::from_fn(|l| x[l] - xp[l]);
            }
            mat_lanes(j, &work, &mut xs);
            for (x, xf) in xs.iter_mut().zip(&filtered[k * n..(k + 1) * n]) {
                *x = std::array::from_fn(|l| x[l] + xf[l]);
            }
            for (o, &s) in out.iter_mut().zip(states) {
                o[k] = xs[s];
            }
        }
        out
    }
}

thread_local! {
    /// Each thread's filtered and predicted means, reused record after record.
    static PASSES: std::cell::RefCell<(Vec<f64>, Vec<f64>)> = const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
}

/// The smoother: a state model and, for a vehicle with wheels behind the
/// laser, the distance each runs behind it (m), one per pseudo-measurement
/// row of the model. A filter cannot look back at the road the laser saw, so
/// each such wheel's road is measured by the measuring chain's raw profile
/// (steps 1 to 4: the accelerometer integrated twice less the laser,
/// detrended) at the wheel, wherever the laser has been there: its errors
/// are long waves, to which the body over the laser's axle is blind.
#[derive(Debug, Clone, PartialEq)]
pub struct Smoother {
    pub model: StateModel,
    pub lags: Vec<f64>,
}

impl Smoother {
    pub fn validate(&self) -> Result<()> {
        self.model.validate()?;
        let m = self.model.rows() - self.model.measured;
        if self.lags.len() != m {
            return Err(Error::Shape {
                name: "lags".into(),
                reason: format!("expected one lag per pseudo-measurement row ({m}), got {}", self.lags.len()),
            });
        }
        for &lag in &self.lags {
            check::positive("lags", lag)?;
        }
        Ok(())
    }

    /// The gains for one sampling.
    pub fn gains(&self, time: &[f64], distance: &[f64]) -> Result<Gains> {
        self.validate()?;
        if distance.first() == distance.last() {
            return Err(invalid("distance", "the record stands still throughout: it covers no road"));
        }
        Gains::new(&self.model, time, distance, &present(distance, &self.lags))
    }

    /// The smoothed road under the laser (m) at each sample of `K` records
    /// sampled alike, side by side: `y` holds per sample the accelerometer's
    /// readings with gravity removed (m/s^2), the laser's less their mean
    /// (m), then the gyro's (rad/s) if the model measures it; each record
    /// has its own `time` (s) and reported `distance` (m). `detrend_degree`
    /// is the chain's, for the raw profile.
    pub fn road_lanes<const K: usize>(
        &self,
        gains: &Gains,
        y: &[[f64; K]],
        time: [&[f64]; K],
        distance: [&[f64]; K],
        detrend_degree: usize,
    ) -> Result<Vec<[f64; K]>> {
        let n_samples = gains.samples();
        for (t, d) in time.iter().zip(&distance) {
            check::series("time", t, n_samples)?;
            check::series("distance", d, n_samples)?;
        }
        if self.lags.is_empty() {
            return Ok(gains.smooth_lanes(y, &[self.model.output])?.remove(0));
        }
        let m = self.model.measured;
        let p = m + self.lags.len();
        let mut y2 = vec![[0.0; K]; n_samples * p];
        for k in 0..n_samples {
            y2[k * p..k * p + m].copy_from_slice(&y[m * k..m * (k + 1)]);
        }
        for (l, (t, d)) in time.iter().zip(&distance).enumerate() {
            let mut raw: Vec<Lanes<1>> = (0..n_samples).map(|k| [y[m * k][l]]).collect();
            double_integrate_in_place(&mut raw, t);
            for (r, k) in raw.iter_mut().zip(0..) {
                r[0] -= y[m * k + 1][l];
            }
            let settled;
            let (place_road, place_time, place) = if moves_throughout(d) {
                (&mut raw[..], *t, *d)
            } else {
                settled = settle_lanes(&raw, t, d);
                raw = settled.0;
                (&mut raw[..], &settled.1[..], &settled.2[..])
            };
            detrend_in_place(place_road, place_time, detrend_degree)?;
            let place_road = place_road.as_flattened();
            if place.len() < 2 {
                return Err(invalid("distance", "the record stands still throughout: it covers no road"));
            }
            for (i, &lag) in self.lags.iter().enumerate() {
                let mut at = 0;
                for k in 0..n_samples {
                    // Where the gains expect no pseudo-measurement its value
                    // is not read; where a run's encoder and the gains'
                    // sampling disagree on it, the road's first point stands in.
                    let x = (d[k] - lag).max(place[0]);
                    while at + 2 < place.len() && place[at + 1] <= x {
                        at += 1;
                    }
                    let (x0, x1) = (place[at], place[at + 1]);
                    let w = ((x - x0) / (x1 - x0)).clamp(0.0, 1.0);
                    y2[k * p + m + i][l] = place_road[at] + w * (place_road[at + 1] - place_road[at]);
                }
            }
        }
        Ok(gains.smooth_lanes(&y2, &[self.model.output])?.remove(0))
    }
}

/// Least longitudinal acceleration a record must reach somewhere for
/// [`encoder_acceleration`] to take its speed as varying, m/s^2: below it
/// (a constant speed, to the rounding of its times) it gives zeros, and the
/// smoother's gains stay those of a constant speed.
pub const ENCODER_FLOOR: f64 = 1e-3;

/// Largest longitudinal acceleration [`encoder_acceleration`] takes as
/// the car's, m/s^2: 1 g, beyond what a road car brakes or pulls away at.
/// A record's times rounded (a logger's clock resolution) or binned (a
/// clocked logger's interval means) give far more when differenced twice
/// at 1 cm: such an estimate is the clock's, not the car's.
pub const ENCODER_CEILING: f64 = crate::GRAVITY;

/// The longitudinal acceleration a record's encoder gives, m/s^2 per
/// sample: the second derivative of `distance` (m) in `time` (s) as
/// `numpy.gradient` takes it twice (second-order central differences on
/// uneven times, first-order at the ends), the chain's pitch correction's
/// estimate; zeros when it stays below [`ENCODER_FLOOR`], and zeros when
/// it exceeds [`ENCODER_CEILING`] anywhere. It needs the samples' own times
/// (an encoder-triggered record, its times logged finely): the mean times
/// of a clocked logger's intervals, or times rounded to a coarse clock,
/// jitter too much to be differenced twice, and an input made of their
/// jitter would do more harm than none.
pub fn encoder_acceleration(time: &[f64], distance: &[f64]) -> Vec<f64> {
    let a = gradient(&gradient(distance, time), time);
    if a.iter().all(|x| x.abs() < ENCODER_FLOOR) || !a.iter().all(|x| x.abs() <= ENCODER_CEILING) {
        return vec![0.0; a.len()];
    }
    a
}

/// `numpy.gradient(y, x)` with its default first-order ends.
fn gradient(y: &[f64], x: &[f64]) -> Vec<f64> {
    let n = y.len();
    if n < 2 {
        return vec![0.0; n];
    }
    let mut out = vec![0.0; n];
    out[0] = (y[1] - y[0]) / (x[1] - x[0]);
    out[n - 1] = (y[n - 1] - y[n - 2]) / (x[n - 1] - x[n - 2]);
    for k in 1..n - 1 {
        let (h0, h1) = (x[k] - x[k - 1], x[k + 1] - x[k]);
        out[k] = (h0 * h0 * y[k + 1] + (h1 * h1 - h0 * h0) * y[k] - h1 * h1 * y[k - 1]) / (h0 * h1 * (h0 + h1));
    }
    out
}

/// Per sample and lag (sample-major), whether the wheel `lag` m behind the
/// laser is on road the laser has seen.
fn present(distance: &[f64], lags: &[f64]) -> Vec<bool> {
    distance.iter().flat_map(|&s| lags.iter().map(move |&lag| s - lag >= distance[0])).collect()
}

/// One record's readings: accelerometer (m/s^2, gravity included), laser
/// (m) and, for a model that measures it, a pitch-rate gyro (rad/s) at
/// `time` (s) and reported `distance` (m).
#[derive(Debug, Clone, Copy)]
pub struct Record<'a> {
    pub acceleration: &'a [f64],
    pub laser: &'a [f64],
    pub pitch_rate: Option<&'a [f64]>,
    pub time: &'a [f64],
    pub distance: &'a [f64],
}

/// [`measure`] on `K` records sampled alike (the gains'), side by side:
/// each profile is bitwise its record's alone.
pub fn measure_lanes<const K: usize>(
    chain: &Chain,
    smoother: &Smoother,
    gains: &Gains,
    records: [Record<'_>; K],
) -> Result<[Profile; K]> {
    let n = gains.samples();
    let m = smoother.model.measured;
    let mut y = vec![[0.0; K]; m * n];
    for (l, r) in records.iter().enumerate() {
        check::series("acceleration", r.acceleration, n)?;
        check::series("laser", r.laser, n)?;
        check::series("distance", r.distance, n)?;
        check::series("time", r.time, n)?;
        let gyro = match (r.pitch_rate, m) {
            (Some(g), 3) => {
                check::series("pitch_rate", g, n)?;
                Some(g)
            }
            (None, 2) => None,
            (Some(_), _) => return Err(invalid("pitch_rate", "the smoother's model has no gyro row")),
            (None, _) => return Err(invalid("pitch_rate", "the smoother's model measures a gyro: give its readings")),
        };
        // The mean reading is the mounting height, far larger than the
        // road's relief; the model's offset state takes what remains.
        let mean = r.laser.iter().sum::<f64>() / n as f64;
        for k in 0..n {
            y[m * k][l] = r.acceleration[k] - chain.gravity;
            y[m * k + 1][l] = r.laser[k] - mean;
            if let Some(g) = gyro {
                y[m * k + 2][l] = g[k];
            }
        }
        if let Some(lon) = &smoother.model.longitudinal {
            let a = encoder_acceleration(r.time, r.distance);
            if a.iter().any(|&x| x != 0.0) {
                gains.take_out_known(lon, &a, &mut y, l);
            }
        }
    }
    let road = smoother.road_lanes(gains, &y, records.map(|r| r.time), records.map(|r| r.distance), chain.detrend_degree)?;
    let mut out: [Profile; K] = std::array::from_fn(|_| Profile::default());
    for (l, r) in records.iter().enumerate() {
        let lane: Vec<f64> = road.iter().map(|v| v[l]).collect();
        out[l] = chain.finish(&lane, r.time, r.distance)?;
    }
    Ok(out)
}

/// The profile from logged readings (accelerometer output m/s^2, gravity
/// included; laser m) sampled at `time` (s) and `distance` (m, a standstill
/// repeating it): smoothed with the gains of this record's sampling, one
/// point per place, then detrended, resampled and band-filtered as
/// [`Chain::finish`] does, so the chain's reference judges it. The laser's
/// mean reading is taken out first (the model's offset state is the laser's
/// mounting height less that mean).
pub fn measure(chain: &Chain, smoother: &Smoother, record: Record<'_>) -> Result<Profile> {
    let gains = smoother.gains(record.time, record.distance)?;
    let [p] = measure_lanes(chain, smoother, &gains, [record])?;
    Ok(p)
}

/// The laser's readings with each one marked not `valid` (a drop-out) taken
/// from the straight line between the valid readings around it (the first
/// or last valid one at the ends): the smoother's model has no way to skip
/// a reading without gains of its own for that record.
pub fn fill_invalid(laser: &[f64], valid: &[bool]) -> Result<Vec<f64>> {
    check::series("valid", &vec![0.0; valid.len()], laser.len())?;
    let good: Vec<usize> = (0..laser.len()).filter(|&k| valid[k]).collect();
    let (Some(&first), Some(&last)) = (good.first(), good.last()) else {
        return Err(invalid("laser", "has no valid reading"));
    };
    let mut out = laser.to_vec();
    out[..first].fill(laser[first]);
    out[last + 1..].fill(laser[last]);
    for pair in good.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        for (i, o) in out[a + 1..b].iter_mut().enumerate() {
            let w = (i + 1) as f64 / (b - a) as f64;
            *o = laser[a] + w * (laser[b] - laser[a]);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random walk seen through white noise: the steady-state Kalman gain
    /// has the closed form of the scalar Riccati equation.
    fn scalar_model(q: f64, r: f64) -> StateModel {
        // One state observed twice (the 'accelerometer' row carries no
        // information: its noise is huge).
        StateModel {
            f0: DMatrix::zeros(1, 1),
            f1: DMatrix::zeros(1, 1),
            q0: DMatrix::from_element(1, 1, q),
            q1: DMatrix::zeros(1, 1),
            h: DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            r_const: vec![1.0, r],
            r_density: vec![0.0, 0.0],
            p0: DMatrix::from_element(1, 1, 1.0),
            measured: 2,
            output: 0,
            longitudinal: None,
        }
    }

    #[test]
    fn steady_gain_matches_the_scalar_riccati_solution() {
        let (q, r, dt) = (0.3, 0.5, 0.1);
        let model = scalar_model(q, r);
        let time: Vec<f64> = (0..400).map(|k| k as f64 * dt).collect();
        let gains = Gains::new(&model, &time, &time, &[]).unwrap();
        // P- = P+ + q dt, P+ = P- r / (P- + r): P-^2 - q dt P- - q dt r = 0.
        let qd = q * dt;
        let p_pred = 0.5 * (qd + (qd * qd + 4.0 * qd * r).sqrt());
        let k_ss = p_pred / (p_pred + r);
        let (gain, _) = &gains.gains[gains.gain_of[200] as usize];
        assert!((gain[1] - k_ss).abs() < 1e-12, "{} vs {k_ss}", gain[1]);
        assert!(gains.gains.len() < 100, "converged gains are shared: {} sets", gains.gains.len());
    }

    /// The posterior mean of a random walk `x_0..x_{n-1}` (prior variance 1
    /// on `x_0`, increments of variance `q dt`) read by each series with
    /// its variance, from the normal equations of the whole record.
    fn random_walk_posterior(q: f64, dt: f64, readings: &[(&[f64], f64)]) -> DVector<f64> {
        let n = readings[0].0.len();
        let mut a = DMatrix::<f64>::zeros(n, n);
        let mut b = DVector::<f64>::zeros(n);
        a[(0, 0)] += 1.0;
        for k in 0..n {
            for &(y, r) in readings {
                a[(k, k)] += 1.0 / r;
                b[k] += y[k] / r;
            }
            if k + 1 < n {
                let w = 1.0 / (q * dt);
                a[(k, k)] += w;
                a[(k + 1, k + 1)] += w;
                a[(k, k + 1)] -= w;
                a[(k + 1, k)] -= w;
            }
        }
        a.lu().solve(&b).unwrap()
    }

    #[test]
    fn smoother_equals_the_batch_least_squares_estimate() {
        // For a linear Gaussian model the RTS smoother is the posterior mean:
        // solve the normal equations of the whole record directly.
        let (q, r, dt) = (0.2, 0.4, 0.05);
        let model = scalar_model(q, r);
        let n = 60;
        let time: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let laser: Vec<f64> = (0..n).map(|k| (k as f64 * 0.37).sin() + 0.1 * (k as f64 * 1.9).cos()).collect();
        let acc = vec![0.0; n];
        let smoothed = Gains::new(&model, &time, &time, &[]).unwrap().smooth(&acc, &laser).unwrap();
        // The accelerometer row, with H = 0, adds nothing.
        let exact = random_walk_posterior(q, dt, &[(&laser, r)]);
        for k in 0..n {
            assert!((smoothed[k] - exact[k]).abs() < 1e-10, "sample {k}: {} vs {}", smoothed[k], exact[k]);
        }
    }

    #[test]
    fn a_third_measured_row_is_fused_as_the_normal_equations_say() {
        // A gyro's row: measured at every sample, before any pseudo-row. A
        // second reading of the random walk with variance r2 adds 1/r2 to
        // the information of each sample.
        let (q, r, r2, dt) = (0.2, 0.4, 0.1, 0.05);
        let mut model = scalar_model(q, r);
        model.h = DMatrix::from_row_slice(3, 1, &[0.0, 1.0, 1.0]);
        model.r_const = vec![1.0, r, r2];
        model.r_density = vec![0.0; 3];
        model.measured = 3;
        let n = 50;
        let time: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let laser: Vec<f64> = (0..n).map(|k| (k as f64 * 0.37).sin()).collect();
        let gyro: Vec<f64> = (0..n).map(|k| 0.8 * (k as f64 * 0.41).cos()).collect();
        let y: Vec<[f64; 1]> = (0..n).flat_map(|k| [[0.0], [laser[k]], [gyro[k]]]).collect();
        let smoothed = Gains::new(&model, &time, &time, &[]).unwrap().smooth_lanes::<1>(&y, &[0]).unwrap().remove(0);
        let exact = random_walk_posterior(q, dt, &[(&laser, r), (&gyro, r2)]);
        for k in 0..n {
            assert!((smoothed[k][0] - exact[k]).abs() < 1e-10, "sample {k}: {} vs {}", smoothed[k][0], exact[k]);
        }
        // Pseudo-rows come after the measured ones, and so do their flags.
        let mut with_pseudo = model.clone();
        with_pseudo.h = DMatrix::from_row_slice(4, 1, &[0.0, 1.0, 1.0, 1.0]);
        with_pseudo.r_const = vec![1.0, r, r2, r];
        with_pseudo.r_density = vec![0.0; 4];
        assert!(Gains::new(&with_pseudo, &time, &time, &vec![true; n]).is_ok());
        assert!(Gains::new(&with_pseudo, &time, &time, &vec![true; 2 * n]).is_err());
        // Only 2 or 3 measured rows, and never more than the model has.
        for measured in [1, 4] {
            let bad = StateModel { measured, ..model.clone() };
            assert!(matches!(bad.validate(), Err(Error::InvalidParameter { .. })), "measured = {measured}");
        }
    }

    #[test]
    fn a_standstill_freezes_a_road_in_distance() {
        // A road state driven per metre: at v = 0 it must not move, so ten
        // laser readings of the same place are averaged, not smoothed as a
        // path.
        let mut model = scalar_model(0.0, 0.01);
        model.q1 = DMatrix::from_element(1, 1, 0.5);
        let time: Vec<f64> = (0..30).map(|k| k as f64 * 0.1).collect();
        let mut distance: Vec<f64> = (0..30).map(|k| k as f64 * 0.1).collect();
        for d in distance.iter_mut().skip(10).take(10) {
            *d = 1.0;
        }
        for (k, d) in distance.iter_mut().enumerate().skip(20) {
            *d = 1.0 + (k - 19) as f64 * 0.1;
        }
        let laser: Vec<f64> = (0..30).map(|k| if (10..20).contains(&k) { 0.2 + 0.01 * (k as f64 - 14.5) } else { 0.0 }).collect();
        let road = Gains::new(&model, &time, &distance, &[]).unwrap().smooth(&vec![0.0; 30], &laser).unwrap();
        let still = &road[10..20];
        for w in still.windows(2) {
            assert!((w[1] - w[0]).abs() < 1e-12, "the road moved while standing: {still:?}");
        }
        let (v, _, d) = crate::chain::standstill::settle_lanes(road.as_chunks::<1>().0, &time, &distance);
        assert_eq!(v.len(), 21);
        assert_eq!(d[10], 1.0);
    }

    #[test]
    fn truncated_gains_are_those_of_the_shorter_record() {
        let mut model = scalar_model(0.3, 0.5);
        model.q1 = DMatrix::from_element(1, 1, 0.2);
        // Uneven steps, so the gains never settle and sharing would show.
        let sampled = |n: usize| -> (Vec<f64>, Vec<f64>) {
            let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01 + 0.003 * ((k * 7 % 5) as f64)).collect();
            let d = t.iter().map(|t| 2.0 * t).collect();
            (t, d)
        };
        let (t, d) = sampled(400);
        let gains = Gains::new(&model, &t, &d, &[]).unwrap();
        for n in [2, 3, 250, 399, 400] {
            let (t, d) = sampled(n);
            let direct = Gains::new(&model, &t, &d, &[]).unwrap();
            let cut = gains.truncated(n).unwrap();
            assert_eq!(cut.samples(), n);
            let laser: Vec<f64> = (0..n).map(|k| (k as f64 * 0.05).sin()).collect();
            let acc = vec![0.0; n];
            let (a, b) = (direct.smooth(&acc, &laser).unwrap(), cut.smooth(&acc, &laser).unwrap());
            assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()), "{n} samples");
        }
        assert!(gains.truncated(401).is_none());
        assert!(gains.truncated(1).is_none());
    }

    #[test]
    fn the_encoder_gives_a_steady_braking_and_nothing_at_constant_speed() {
        let time: Vec<f64> = (0..200).map(|k| 0.004 * k as f64 + 1e-4 * ((k * 7) % 5) as f64).collect();
        let braking: Vec<f64> = time.iter().map(|&t| 5.0 * t - 0.75 * t * t).collect();
        let a = encoder_acceleration(&time, &braking);
        for &x in &a[2..198] {
            assert!((x + 1.5).abs() < 1e-9, "{x}");
        }
        let cruising: Vec<f64> = time.iter().map(|&t| 8.0 * t).collect();
        assert!(encoder_acceleration(&time, &cruising).iter().all(|&x| x == 0.0));
        // Times on a 1 ms clock: differenced twice they are the clock's.
        let coarse: Vec<f64> = time.iter().map(|&t| (t * 1e3).round() / 1e3 + 1e-9 * t).collect();
        let braking: Vec<f64> = time.iter().map(|&t| 5.0 * t - 0.75 * t * t).collect();
        assert!(gradient(&gradient(&braking, &coarse), &coarse).iter().any(|x| x.abs() > ENCODER_CEILING));
        assert!(encoder_acceleration(&coarse, &braking).iter().all(|&x| x == 0.0));
    }

    #[test]
    fn a_known_input_is_taken_out_of_the_readings_it_drives() {
        // One state driven by the input and read by the laser: what the
        // input makes it read, from rest, is x_k = sum of a over the past
        // steps (the state integrates it); taken out, nothing is left.
        let mut model = scalar_model(1e-6, 0.01);
        model.longitudinal = Some(Longitudinal { g: DVector::from_element(1, 1.0), acc_gain: 0.0, pitch: None, laser_scale: None, acc_scale: None, gravity: 9.8 });
        let time: Vec<f64> = (0..50).map(|k| 0.1 * k as f64).collect();
        let distance: Vec<f64> = time.iter().map(|&t| 3.0 * t - 0.25 * t * t).collect();
        let gains = Gains::new(&model, &time, &distance, &[]).unwrap();
        let a = encoder_acceleration(&time, &distance);
        let mut x = 0.0;
        let mut y: Vec<[f64; 1]> = Vec::new();
        for (k, &ak) in a.iter().enumerate() {
            y.push([0.0]);
            y.push([x]);
            if k + 1 < a.len() {
                x += 0.1 * ak;
            }
        }
        gains.take_out_known(model.longitudinal.as_ref().unwrap(), &a, &mut y, 0);
        assert!(y.iter().all(|v| v[0].abs() < 1e-12), "{y:?}");
    }

    #[test]
    fn drop_outs_are_filled_from_the_readings_around_them() {
        let laser = [1.0, f64::NAN, 3.0, 4.0, f64::NAN, f64::NAN];
        let valid = [true, false, true, true, false, false];
        assert_eq!(fill_invalid(&laser, &valid).unwrap(), vec![1.0, 2.0, 3.0, 4.0, 4.0, 4.0]);
        let leading = fill_invalid(&[f64::NAN, 2.0, 6.0], &[false, true, true]).unwrap();
        assert_eq!(leading, vec![2.0, 2.0, 6.0]);
        assert!(fill_invalid(&[1.0, 2.0], &[false, false]).is_err());
        assert!(fill_invalid(&[1.0, 2.0], &[true]).is_err());
    }

    #[test]
    fn bad_models_and_samplings_are_refused() {
        let model = scalar_model(0.1, 0.1);
        let t = [0.0, 0.1, 0.2];
        assert!(matches!(Gains::new(&model, &t, &[0.0, 0.1, 0.05], &[]), Err(Error::InvalidParameter { name, .. }) if name == "distance"));
        assert!(matches!(Gains::new(&model, &[0.0, 0.1, 0.1], &t, &[]), Err(Error::InvalidParameter { name, .. }) if name == "time"));
        let mut bad = model.clone();
        bad.p0 = DMatrix::from_element(1, 1, -1.0);
        assert!(matches!(Gains::new(&bad, &t, &t, &[]), Err(Error::InvalidParameter { name, .. }) if name == "p0"));
        let mut bad = model.clone();
        bad.h = DMatrix::zeros(2, 2);
        assert!(matches!(Gains::new(&bad, &t, &t, &[]), Err(Error::Shape { name, .. }) if name == "h"));
        let mut bad = model;
        bad.r_const = vec![0.0, 0.0];
        bad.r_density = vec![0.0, 0.0];
        assert!(Gains::new(&bad, &t, &t, &[]).is_err());
        let gains = Gains::new(&scalar_model(0.1, 0.1), &t, &t, &[]).unwrap();
        assert!(matches!(gains.smooth(&[0.0; 2], &[0.0; 3]), Err(Error::Shape { .. })));
    }
}
