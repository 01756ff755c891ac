//! The profile-measuring algorithm (inertial profiler principle):
//!
//! 1. gravity removal: `a = reading - g`;
//! 2. double integration of `a` in time to the body's vertical position
//!    (first-order hold, from rest at 0: the unknown initial position and
//!    velocity become a constant and a linear term);
//! 3. subtraction of the laser height: `raw = z - h`, then (step 3a)
//!    standstills (samples at one distance) settled into one sample each,
//!    the double integral's drift over them taken out and their time left
//!    out ([`crate::chain::standstill`]);
//! 4. removal of the least-squares polynomial of degree 2 in time, which
//!    takes out exactly what the unknowns add at constant speed (initial
//!    position, initial velocity, accelerometer bias `b t^2 / 2`) before any
//!    filter sees them, so no filter edge rings on a metre-sized drift;
//! 5. resampling onto a uniform grid of reported distance (1 cm);
//! 6. zero-phase high-pass (and optional low-pass) filtering in the
//!    distance domain, second-order sections run forwards and backwards
//!    with odd extension at the ends.
//!
//! Steps 4 to 6 are linear, so the same [`Chain::finish`] applied to the true
//! road under the sensor gives the reference a measurement is judged by.
//!
//! [`Chain::measure_intervals`] (the time-domain acquisition's intervals, and
//! real logs) adds a robust step between 3 and 4: samples without a valid
//! laser reading and the spikes a Hampel detector finds in the raw profile
//! are filled from the raw profile around them (cubics, or chords; see
//! [`crate::chain::robust`]); [`Chain::measure`] has no such step.

use crate::chain::filter::{
    detrend_in_place, detrend_lanes, double_integrate_in_place, double_integrate_lanes, resample_into, resample_lanes,
    resample_weights,
    Lanes, Sos,
};
use crate::chain::standstill::{moves_throughout, settle_lanes};
use crate::chain::robust::{fill_gaps, hampel, HAMPEL_FLOOR_M, HAMPEL_HALF_WINDOW, HAMPEL_SIGMAS};
use crate::check;
use crate::error::{invalid, Error, Result};
use crate::sensors::acquire::Intervals;
use crate::sensors::reading::Readings;

/// A profile on a uniform distance grid, m.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Profile {
    pub distance: Vec<f64>,
    pub elevation: Vec<f64>,
}

/// Settings of the measuring algorithm.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Gravity removed from the accelerometer reading, m/s^2.
    pub gravity: f64,
    /// Output grid step, m.
    pub dx: f64,
    /// Cut-off wavelength of `highpass`, m. A record shorter than this
    /// holds less than one period of the longest wavelength kept: the filter
    /// leaves it to the detrending alone, and the metrics flatter the
    /// measurement, so such records are refused.
    pub cutoff_wavelength: f64,
    /// Degree of the polynomial in time removed before filtering (2 removes
    /// bias and the unknown initial state exactly at constant speed).
    pub detrend_degree: usize,
    /// High-pass filter in the distance domain (designed for `1/dx` samples/m).
    pub highpass: Sos,
    pub lowpass: Option<Sos>,
    /// Odd-extension length at each end for the zero-phase filter, samples
    /// (capped at the profile length minus 1).
    pub padlen: usize,
    /// Spike detector of [`Chain::measure_intervals`] (a Hampel filter, see
    /// [`crate::chain::robust::hampel`]): half window, samples (at least 1);
    /// threshold, robust standard deviations (0 turns the detector off);
    /// least deviation called a spike, m.
    pub hampel_half_window: usize,
    pub hampel_sigmas: f64,
    pub hampel_floor_m: f64,
}

impl Chain {
    /// A chain with the spike detector's defaults ([`HAMPEL_HALF_WINDOW`],
    /// [`HAMPEL_SIGMAS`], [`HAMPEL_FLOOR_M`]); not validated.
    pub fn new(
        gravity: f64,
        dx: f64,
        cutoff_wavelength: f64,
        detrend_degree: usize,
        highpass: Sos,
        lowpass: Option<Sos>,
        padlen: usize,
    ) -> Self {
        Chain {
            gravity,
            dx,
            cutoff_wavelength,
            detrend_degree,
            highpass,
            lowpass,
            padlen,
            hampel_half_window: HAMPEL_HALF_WINDOW,
            hampel_sigmas: HAMPEL_SIGMAS,
            hampel_floor_m: HAMPEL_FLOOR_M,
        }
    }

    pub fn validate(&self) -> Result<()> {
        check::positive("gravity", self.gravity)?;
        check::positive("dx", self.dx)?;
        check::positive("cutoff_wavelength", self.cutoff_wavelength)?;
        if self.detrend_degree > 3 {
            return Err(invalid("detrend_degree", format!("must be 0 to 3, got {}", self.detrend_degree)));
        }
        if self.hampel_half_window == 0 {
            return Err(invalid("hampel_half_window", "must be at least 1 sample, got 0"));
        }
        check::non_negative("hampel_sigmas", self.hampel_sigmas)?;
        check::non_negative("hampel_floor_m", self.hampel_floor_m)?;
        Ok(())
    }

    /// Refuses a profile of `samples` grid points (every `dx`) shorter than
    /// the cut-off wavelength.
    pub fn check_record(&self, samples: usize) -> Result<()> {
        let length = samples.saturating_sub(1) as f64 * self.dx;
        if self.cutoff_wavelength > length {
            // Rounded to the millimetre so the message reads 0.99 m, not 0.9900000000000001 m.
            let length = (length * 1e3).round() / 1e3;
            return Err(invalid(
                "cutoff_wavelength",
                format!(
                    "{} m is longer than the record ({length} m); measure at least one cut-off wavelength, \
                     or choose a shorter cut-off",
                    self.cutoff_wavelength
                ),
            ));
        }
        Ok(())
    }

    /// Steps 3a to 6 on a raw profile sampled at `time` (s) and `distance` (m,
    /// non-decreasing: equal values are a standstill).
    pub fn finish(&self, raw: &[f64], time: &[f64], distance: &[f64]) -> Result<Profile> {
        let (distance, z) = self.finish_lanes(raw.as_chunks::<1>().0, time, distance)?;
        Ok(Profile { distance, elevation: z.into_flattened() })
    }

    /// [`Chain::finish`] on `K` raw profiles sharing `time` and `distance`;
    /// each lane's result is bitwise the single-profile one.
    pub fn finish_lanes<const K: usize>(
        &self,
        raw: &[Lanes<K>],
        time: &[f64],
        distance: &[f64],
    ) -> Result<(Vec<f64>, Vec<Lanes<K>>)> {
        let n = raw.len();
        if n < self.detrend_degree + 2 {
            return Err(Error::Shape { name: "profile".into(), reason: format!("needs at least {} samples, got {n}", self.detrend_degree + 2) });
        }
        check::series("profile", raw.as_flattened(), n * K)?;
        check::series("time", time, n)?;
        check::series("distance", distance, n)?;
        check::increasing("time", time)?;
        check::non_decreasing("distance", distance)?;
        let settled;
        let (raw, time, distance) = if moves_throughout(distance) {
            (raw, time, distance)
        } else {
            settled = settle_lanes(raw, time, distance);
            (&settled.0[..], &settled.1[..], &settled.2[..])
        };
        if raw.len() < self.detrend_degree + 2 {
            return Err(invalid("distance", format!("covers {} places; the chain needs at least {}", raw.len(),
                                                   self.detrend_degree + 2)));
        }
        let flat = detrend_lanes(raw, time, self.detrend_degree)?;
        let (grid, mut z) = resample_lanes(distance, &flat, self.dx);
        if z.len() < 2 {
            return Err(invalid("distance", format!("covers less than one grid step of {} m", self.dx)));
        }
        self.check_record(z.len())?;
        let pad = self.padlen.min(z.len() - 1);
        z = self.highpass.filtfilt_lanes(&z, pad)?;
        if let Some(lp) = &self.lowpass {
            z = lp.filtfilt_lanes(&z, pad)?;
        }
        Ok((grid, z))
    }

    /// Steps 1 to 3: `z - h` from accelerometer (m/s^2) and laser (m) readings.
    pub fn raw_profile(&self, acceleration: &[f64], laser: &[f64], time: &[f64]) -> Result<Vec<f64>> {
        raw_profile(self.gravity, acceleration, laser, time)
    }

    /// Steps 1 to 3 on every lane (inputs already checked).
    pub fn raw_lanes<const K: usize>(&self, acc: &[Lanes<K>], laser: &[Lanes<K>], time: &[f64]) -> Vec<Lanes<K>> {
        raw_lanes(self.gravity, acc, laser, time)
    }

    /// The whole algorithm on logged readings.
    pub fn measure(&self, r: &Readings) -> Result<Profile> {
        let raw = self.raw_profile(&r.acceleration, &r.laser, &r.time)?;
        self.finish(&raw, &r.time, &r.distance)
    }

    /// The sample grid of records measured side by side
    /// ([`Chain::measure_lanes`]): their `time` (s) and reported `distance`
    /// (m) checked, and the weights that resample them onto this chain's
    /// grid, made once for every group of records that shares them.
    pub(crate) fn lane_grid(&self, time: &[f64], distance: Vec<f64>) -> Result<LaneGrid> {
        let n = time.len();
        check::series("time", time, n)?;
        check::series("distance", &distance, n)?;
        check::increasing("time", time)?;
        check::increasing("distance", &distance)?;
        let weights = resample_weights(&distance, self.dx);
        Ok(LaneGrid { dx: self.dx, distance, weights })
    }

    /// [`Chain::measure`] on `K` records side by side, whose readings
    /// are in `buffers` ([`LaneBuffers::set`]) and which share their sample
    /// `time` (s) and reported distance, as `grid` ([`Chain::lane_grid`] of
    /// that time) holds them: the profiles (m, on the grid
    /// `distance[0] + j dx`) one lane per record, in `buffers`. Each lane
    /// is bitwise the profile [`Chain::measure`] gives its record alone,
    /// the checks are its checks on every lane (the readings' as they went
    /// into `buffers`, the time's and distance's as the grid was made), and
    /// the steps work in place, as [`Chain::raw_lanes`] and
    /// [`Chain::finish_lanes`] do them with new series.
#[inline(always)]
    pub(crate) fn measure_lanes<'a, const K: usize>(
        &self,
        buffers: &'a mut LaneBuffers,
        time: &[f64],
        grid: &LaneGrid,
    ) -> Result<&'a mut [Lanes<K>]> {
        let n = buffers.samples;
        if time.len() != n || grid.distance.len() != n || grid.dx.to_bits() != self.dx.to_bits() {
            return Err(Error::Shape { name: "time".into(), reason: format!("the grid's {} samples are not the records' {n} on this chain", grid.distance.len()) });
        }
        let (x, laser) = buffers.readings::<K>();
        raw_in_place(self.gravity, x, laser, time);
        if n < self.detrend_degree + 2 {
            return Err(Error::Shape { name: "profile".into(), reason: format!("needs at least {} samples, got {n}", self.detrend_degree + 2) });
        }
        check::series("profile", x.as_flattened(), n * K)?;
        detrend_in_place(x, time, self.detrend_degree)?;
        let plan = &grid.weights;
        buffers.profile.resize(plan.len() * K, 0.0);
        let x = buffers.readings[..n * K].as_chunks::<K>().0;
        let out = buffers.profile[..plan.len() * K].as_chunks_mut::<K>().0;
        resample_into(plan, x, out);
        if out.len() < 2 {
            return Err(invalid("distance", format!("covers less than one grid step of {} m", self.dx)));
        }
        self.check_record(out.len())?;
        let pad = self.padlen.min(out.len() - 1);
        self.highpass.filtfilt_in_place(out, pad)?;
        if let Some(lp) = &self.lowpass {
            lp.filtfilt_in_place(out, pad)?;
        }
        Ok(out)
    }

    /// The whole algorithm with the robust step, on readings whose laser may
    /// be missing (`iv.valid` false: a drop-out; its `iv.laser` is not
    /// used, whatever it holds): steps 1 to 3 give the raw profile `z - h`
    /// where the laser is valid; the Hampel detector ([`Chain::spikes`])
    /// marks its spikes invalid; every invalid sample is filled by linear
    /// interpolation of the raw profile between its valid neighbours
    /// ([`fill_gaps`]); then steps 4 to 6 on `iv.time` and `iv.distance`.
    ///
    /// Filling the raw profile, not the laser, keeps the body's motion,
    /// which the accelerometer saw throughout: only the road under the gap
    /// is assumed straight. Returns the profile and the validity of each
    /// input sample after the robust step (false where filled). On
    /// complete, spike-free readings the profile is bitwise
    /// [`Chain::measure`]'s.
    pub fn measure_intervals(&self, iv: &Intervals) -> Result<(Profile, Vec<bool>)> {
        let n = iv.time.len();
        check::series("acceleration", &iv.acceleration, n)?;
        if iv.laser.len() != n {
            return Err(Error::Shape { name: "laser".into(), reason: format!("has {} samples, expected {n}", iv.laser.len()) });
        }
        if iv.valid.len() != n {
            return Err(Error::Shape { name: "valid".into(), reason: format!("has {} samples, expected {n}", iv.valid.len()) });
        }
        if !iv.laser_spread.is_empty() && iv.laser_spread.len() != n {
            let reason = format!("has {} samples, expected {n}", iv.laser_spread.len());
            return Err(Error::Shape { name: "laser_spread".into(), reason });
        }
        if let Some(k) = (0..n).position(|k| iv.valid[k] && !iv.laser[k].is_finite()) {
            return Err(invalid("laser", format!("not finite at valid sample {k}")));
        }
        check::series("time", &iv.time, n)?;
        let a: Vec<Lanes<1>> = iv.acceleration.iter().map(|v| [v - self.gravity]).collect();
        // The integral, the raw profile and the mask each take the place of
        // what they are made from, so a run allocates no series for them.
        let mut raw = double_integrate_lanes(&a, &iv.time).into_flattened();
        raw.iter_mut().zip(&iv.laser).zip(&iv.valid).filter(|(_, &ok)| ok).for_each(|((z, h), _)| *z -= h);
        // An interval whose laser readings spread beyond the detector's
        // floor holds a crack's edge: its mean is part road, part crack.
        let split = |k: usize| self.hampel_sigmas > 0.0 && iv.laser_spread.get(k).is_some_and(|&s| s > self.hampel_floor_m);
        let readable: Vec<bool> = (0..n).map(|k| iv.valid[k] && !split(k)).collect();
        let mut valid = self.spikes(&raw, &readable)?;
        valid.iter_mut().zip(&readable).for_each(|(spike, &ok)| *spike = ok && !*spike);
        fill_gaps(&mut raw, &valid)?;
        Ok((self.finish(&raw, &iv.time, &iv.distance)?, valid))
    }

    /// The Hampel detector's flags ([`hampel`]) on the raw profile `raw`
    /// (m; only the `valid` samples are used), false where not a spike.
    ///
    /// The raw profile `z - h` is the road plus a drift that is smooth in
    /// time (the double integration's unknown initial state, bias and
    /// noise; the detector's local slope takes it out), so the detector
    /// compares the road with its local median. The laser reading alone
    /// carries the body's motion on top of the road (at low speed a bounce
    /// moves it by millimetres within a window), which would widen the
    /// window's spread and hide a crack.
    pub fn spikes(&self, raw: &[f64], valid: &[bool]) -> Result<Vec<bool>> {
        if valid.len() != raw.len() {
            return Err(Error::Shape { name: "valid".into(), reason: format!("has {} samples, expected {}", valid.len(), raw.len()) });
        }
        let mut flags = vec![false; raw.len()];
        hampel(raw, valid, self.hampel_half_window, self.hampel_sigmas, self.hampel_floor_m, &mut flags);
        Ok(flags)
    }
}

/// What [`Chain::lane_grid`] makes of a record's time and distance.
#[derive(Debug)]
pub(crate) struct LaneGrid {
    /// The chain's grid step it was made for, m.
    dx: f64,
    /// The reported distance, m.
    distance: Vec<f64>,
    /// [`resample_weights`] of `distance`.
    weights: Vec<(usize, f64)>,
}

/// The series of [`Chain::measure_lanes`], kept from one call to the next:
/// a certification measures thousands of groups of runs, and series of
/// several lanes (several hundred kB apiece) allocated anew for each group
/// go back to the system when freed and are faulted in again, which costs
/// about what measuring the runs side by side saves. Any lane count uses
/// the same buffers.
#[derive(Debug, Default)]
pub(crate) struct LaneBuffers {
    /// Samples per record.
    samples: usize,
    /// The accelerometer's readings (m/s^2), then the raw and the detrended
    /// profile (m).
    readings: Vec<f64>,
    /// The laser's readings, m.
    laser: Vec<f64>,
    /// The profile on the output grid, m.
    profile: Vec<f64>,
    /// One record's (accelerometer, laser) readings per lane, read before
    /// they go into the lanes ([`LaneBuffers::run_slots`]).
    runs: Vec<[Vec<f64>; 2]>,
}

impl LaneBuffers {
    /// Room for `K` records of `samples` samples.
    pub(crate) fn start<const K: usize>(&mut self, samples: usize) {
        self.samples = samples;
        self.readings.resize(samples * K, 0.0);
        self.laser.resize(samples * K, 0.0);
    }

    /// Lane `l` of `K` holds `records[l]`, (the accelerometer's readings,
    /// m/s^2; the laser's, m), one per sample ([`LaneBuffers::start`]'s
    /// count), every lane filled in one pass. Every reading must be finite
    /// (tested on the way in, so [`Chain::measure_lanes`] need not read
    /// them again); the error names the first record's series that is not.
    pub(crate) fn set<const K: usize>(&mut self, records: [(&[f64], &[f64]); K]) -> Result<()> {
        let n = self.samples;
        for (acceleration, laser) in records {
            for (name, v) in [("acceleration", acceleration), ("laser", laser)] {
                if v.len() != n {
                    return Err(Error::Shape { name: name.into(), reason: format!("has {} samples, expected {n}", v.len()) });
                }
            }
        }
        let (acc, las) = self.readings::<K>();
        let finite = interleave(records.map(|r| &r.0[..n]), acc) & interleave(records.map(|r| &r.1[..n]), las);
        if !finite {
            for (acceleration, laser) in records {
                check::all_finite("acceleration", acceleration)?;
                check::all_finite("laser", laser)?;
            }
        }
        Ok(())
    }

    /// Room for lane `l`'s record of `samples` samples before it goes into
    /// the lanes: (accelerometer, laser) slots for its readings.
    pub(crate) fn run_slots(&mut self, l: usize, samples: usize) -> (&mut [f64], &mut [f64]) {
        if self.runs.len() <= l {
            self.runs.resize_with(l + 1, Default::default);
        }
        let [acc, laser] = &mut self.runs[l];
        acc.resize(samples, 0.0);
        laser.resize(samples, 0.0);
        (&mut acc[..], &mut laser[..])
    }

    /// [`LaneBuffers::set`] from the first `used` records' slots
    /// ([`LaneBuffers::run_slots`]), the lanes past them repeating the
    /// first.
    pub(crate) fn set_from_slots<const K: usize>(&mut self, used: usize) -> Result<()> {
        let runs = std::mem::take(&mut self.runs);
        let slot = |l: usize| &runs[if l < used { l } else { 0 }];
        let done = self.set::<K>(std::array::from_fn(|l| (&slot(l)[0][..], &slot(l)[1][..])));
        self.runs = runs;
        done
    }

    /// The readings and the laser as `K` lanes.
    fn readings<const K: usize>(&mut self) -> (&mut [Lanes<K>], &mut [Lanes<K>]) {
        let n = self.samples * K;
        (self.readings[..n].as_chunks_mut::<K>().0, self.laser[..n].as_chunks_mut::<K>().0)
    }
}

/// `out[k][l] = series[l][k]` (every series as long as `out`); whether
/// every value is finite (exponent bits not all set).
fn interleave<const K: usize>(series: [&[f64]; K], out: &mut [Lanes<K>]) -> bool {
    #[cfg(target_arch = "x86_64")]
    if K.is_multiple_of(4) && std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above.
        return unsafe { interleave_avx2(series, out) };
    }
    interleave_rows(series, out, 0)
}

/// [`interleave`] from row `first` on, a row at a time.
fn interleave_rows<const K: usize>(series: [&[f64]; K], out: &mut [Lanes<K>], first: usize) -> bool {
    let mut bad = 0u64;
    for (k, v) in out.iter_mut().enumerate().skip(first) {
        *v = series.map(|s| s[k]);
        bad |= v.iter().fold(0, |b, x| b | u64::from(x.to_bits() & check::EXPONENT_BITS == check::EXPONENT_BITS));
    }
    bad == 0
}

/// [`interleave`] four rows by four lanes to a step: four loads of a
/// lane's next four samples become four rows by unpacks and lane swaps
/// (moves only, so the same bits), where a row at a time loads and stores
/// each value alone.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn interleave_avx2<const K: usize>(series: [&[f64]; K], out: &mut [Lanes<K>]) -> bool {
    use std::arch::x86_64::*;
    let n = out.len();
    assert!(series.iter().all(|s| s.len() == n) && K.is_multiple_of(4), "series as long as the rows, lanes by fours");
    let exponent = _mm256_set1_epi64x(check::EXPONENT_BITS as i64);
    let mut bad = _mm256_setzero_si256();
    let rows = n - n % 4;
    let base = out.as_mut_ptr().cast::<f64>();
    for k in (0..rows).step_by(4) {
        for h in (0..K).step_by(4) {
            // SAFETY: k + 4 <= n samples of each series; rows k..k + 4 of
            // `out` hold lanes h..h + 4 at offsets (k + j) K + h.
            unsafe {
                let r: [__m256d; 4] = std::array::from_fn(|i| _mm256_loadu_pd(series[h + i].as_ptr().add(k)));
                for v in r {
                    let e = _mm256_and_si256(_mm256_castpd_si256(v), exponent);
                    bad = _mm256_or_si256(bad, _mm256_cmpeq_epi64(e, exponent));
                }
                let (t0, t1) = (_mm256_unpacklo_pd(r[0], r[1]), _mm256_unpackhi_pd(r[0], r[1]));
                let (t2, t3) = (_mm256_unpacklo_pd(r[2], r[3]), _mm256_unpackhi_pd(r[2], r[3]));
                let at = |j: usize| base.add((k + j) * K + h);
                _mm256_storeu_pd(at(0), _mm256_permute2f128_pd(t0, t2, 0x20));
                _mm256_storeu_pd(at(1), _mm256_permute2f128_pd(t1, t3, 0x20));
                _mm256_storeu_pd(at(2), _mm256_permute2f128_pd(t0, t2, 0x31));
                _mm256_storeu_pd(at(3), _mm256_permute2f128_pd(t1, t3, 0x31));
            }
        }
    }
    let tail = interleave_rows(series, out, rows);
    _mm256_testz_si256(bad, bad) == 1 && tail
}

/// Steps 1 to 3 with gravity `gravity` (m/s^2): `z - h` from accelerometer
/// (m/s^2) and laser (m) readings at `time` (s). The calibration's bounce
/// test runs these steps without a [`Chain`]'s filters.
pub fn raw_profile(gravity: f64, acceleration: &[f64], laser: &[f64], time: &[f64]) -> Result<Vec<f64>> {
    let n = acceleration.len();
    check::series("acceleration", acceleration, n)?;
    check::series("laser", laser, n)?;
    check::series("time", time, n)?;
    Ok(raw_lanes(gravity, acceleration.as_chunks::<1>().0, laser.as_chunks::<1>().0, time).into_flattened())
}

/// [`raw_profile`] on every lane (inputs already checked).
fn raw_lanes<const K: usize>(gravity: f64, acc: &[Lanes<K>], laser: &[Lanes<K>], time: &[f64]) -> Vec<Lanes<K>> {
    let mut z = acc.to_vec();
    raw_in_place(gravity, &mut z, laser, time);
    z
}

/// [`raw_lanes`] over the accelerometer's readings `x`, in place: each lane
/// becomes its raw profile `z - h` (m), with the same arithmetic.
#[inline(always)]
fn raw_in_place<const K: usize>(gravity: f64, x: &mut [Lanes<K>], laser: &[Lanes<K>], time: &[f64]) {
    x.iter_mut().for_each(|v| *v = std::array::from_fn(|l| v[l] - gravity));
    double_integrate_in_place(x, time);
    x.iter_mut().zip(laser).for_each(|(z, h)| *z = std::array::from_fn(|l| z[l] - h[l]));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eight records of `n` samples, each value its own (record, sample).
    fn records(n: usize) -> Vec<[Vec<f64>; 2]> {
        (0..8).map(|r| [(0..n).map(|k| (r * 100_000 + k) as f64 * 0.25).collect(), (0..n).map(|k| -((r * 100_000 + k) as f64)).collect()]).collect()
    }

    fn set(buffers: &mut LaneBuffers, recs: &[[Vec<f64>; 2]], n: usize) -> Result<()> {
        buffers.start::<8>(n);
        buffers.set::<8>(std::array::from_fn(|l| (&recs[l][0][..], &recs[l][1][..])))
    }

    #[test]
    fn records_go_into_their_lanes_and_a_non_finite_reading_is_named() {
        let mut buffers = LaneBuffers::default();
        // Lengths around the four-row steps, and none.
        for n in [0, 1, 3, 4, 5, 8, 1001] {
            let recs = records(n);
            set(&mut buffers, &recs, n).unwrap();
            let (acc, laser) = buffers.readings::<8>();
            for k in 0..n {
                for l in 0..8 {
                    assert_eq!(acc[k][l].to_bits(), recs[l][0][k].to_bits(), "n {n}, sample {k}, lane {l}");
                    assert_eq!(laser[k][l].to_bits(), recs[l][1][k].to_bits(), "n {n}, sample {k}, lane {l}");
                }
            }
        }
        // A bad value inside the four-row steps and in the rows after them,
        // in either series of any record.
        for (series, name) in [(0, "acceleration"), (1, "laser")] {
            for (record, sample, bad) in [(5, 2, f64::NAN), (0, 1000, f64::INFINITY), (7, 997, f64::NEG_INFINITY)] {
                let mut recs = records(1001);
                recs[record][series][sample] = bad;
                let err = set(&mut buffers, &recs, 1001).unwrap_err().to_string();
                assert!(err.contains(name) && err.contains(&format!("sample {sample}")), "{err}");
            }
        }
    }
}
