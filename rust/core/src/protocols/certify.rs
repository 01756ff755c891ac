//! Certification of a profiler design (AASHTO R 56 with ASTM E950): the
//! probability that a device built from one sensor specification passes.
//!
//! A *device* is one draw of the sensor terms that stay fixed for a device
//! (the `per_run: false` rows of [`TERMS`]: scale errors, misalignment, bias
//! at turn-on, ...), calibrated once if a [`Calibration`] is given. Each
//! device drives `N` repeat runs over the test section at every speed; a run
//! redraws the `per_run` terms (the bias drift ramp) and all its noise. Each
//! run is measured to a profile by the path its spec needs (the fused
//! single-run path [`crate::sensors::reading::read`] + [`Chain::measure`], or the
//! time-domain [`Acquisition::read`] + [`Chain::measure_intervals`] for
//! datasheet sensors, as the batch engine chooses), and IRI-filtered once
//! ([`iri_filter`]). Runs of the fused path at one speed share the
//! device's sample grid, so up to [`LANES`] of them go through the chain
//! and the golden car side by side, one lane each, each lane bitwise its
//! run measured alone. Per device and speed:
//!
//! - **repeatability**: the mean of the certification correlation
//!   ([`filtered_correlations`], sixteen at a time) over the `N (N - 1) / 2`
//!   pairs of runs;
//! - **accuracy**: the same correlation of each run with the reference
//!   profile; the pass uses their mean (R 56 as commonly described: the
//!   average of the runs' correlations with the reference; its text was not
//!   at hand to verify), the worst run is reported beside it;
//! - the IRI of each run (ASTM E1926), the IRI repeatability (sample
//!   standard deviation over the mean of the runs' IRI, %) and the IRI bias
//!   (mean run IRI against the reference's IRI, %);
//! - pass: repeatability and accuracy both at or above their thresholds.
//!
//! Profiles of one device share their sample grid (its encoder is fixed for
//! the device); against the reference (true distance) a profile is compared
//! over the samples both have, as [`crate::metrics::compare`] does.
//!
//! # Work and memory
//!
//! Devices run in parallel, [`PACKED`] to a batch: at a speed where every
//! run of the batch shares one sample grid (no per-run or per-device
//! encoder term drawn), their runs are measured [`LANES`] side by side
//! across devices, each lane bitwise its run's alone, and each device's
//! runs are then gathered into lanes of their own for its comparisons; a
//! batch that fails anywhere is done again device by device, which names
//! the error. When a call has too few devices to keep every
//! thread busy (fewer than [`SPLIT_BELOW`] per thread), so do the repeat
//! runs of each device (in blocks of [`RUN_BLOCK`]) and its pair
//! correlations (in blocks of [`PAIR_BLOCK`]), so that one device of many
//! runs is not one thread's work. Results are collected in index order and
//! summed in the order of a single thread, so they are the same bits for
//! any thread count and either split. A device
//! holds, per speed in turn, only its runs' IRI-filtered profiles (one
//! buffer, reserved fallibly: a device too large for memory is refused,
//! naming `repeat_runs`), plus a block of runs being measured; each worker
//! keeps the lane buffers of one group of runs, and a batch's devices'
//! lanes (about 1 MB per device of 8 lanes on a 161 m section), from
//! batch to batch. A
//! [`Stop`] is polled per device, per run and per block of pairs.
//!
//! # Random streams
//!
//! A device draws its sensors from [`device_rng`], its calibration checks
//! from [`calibration_rng`]`(seed, d)`, each repeat run from [`repeat_rng`]
//! (its per-run terms, then its noise), the reference device from
//! [`reference_rng`]; [`crate::streams`] tabulates the keys. A device's
//! results therefore depend on (seed, d) alone, never on the thread or
//! chunk that ran it.

use std::sync::Arc;

use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::chain::filter::Lanes;
use crate::chain::measure::{Chain, LaneBuffers, LaneGrid, Profile};
use crate::chain::smoother::{fill_invalid, measure_lanes, Gains, Record, Smoother};
use crate::engine::batch::{thread_pool, Case};
use crate::error::{invalid, Error, Result};
use crate::metrics::compare::check_reference;
use crate::metrics::iri::{iri_filter, iri_filter_lanes, iri_of_filtered};
use crate::metrics::standards::{compared, filtered_correlations, pick_lanes, CentredRuns, CertificationReference};
use crate::protocols::calibration::{Calibration, CalibrationReport};
use crate::protocols::variation::{LateralPath, Variation, SPEED_STEPS};
use crate::sensors::acquire::{Acquisition, Intervals, RunConditions, SurfaceUnder};
use crate::sensors::terms::Sensors;
use crate::sensors::draw::SensorSpec;
use crate::sensors::reading::{read, read_signals, reported_distance};
use crate::sensors::terms::{N_DRAWN, TERMS};
use crate::sensors::truth::{check_truth, SensorTruth};
use crate::check;
use crate::stop::Stop;
use crate::surface::{Footprint, FootprintGrid, TextureField};
use crate::streams::{calibration_rng, device_rng, reference_rng, repeat_rng, variation_rng};

/// Default repeatability threshold, fraction: AASHTO R 56 as commonly
/// quoted (92 %; not verified against the standard's text).
pub const DEFAULT_REPEATABILITY: f64 = 0.92;
/// Default accuracy threshold, fraction: AASHTO R 56 as commonly quoted
/// (90 %; not verified against the standard's text).
pub const DEFAULT_ACCURACY: f64 = 0.90;

/// The protocol's sizes and verdict: how many devices, how many repeat runs
/// each drives per speed, the seed every stream derives from, the lag
/// search of the correlations (m) and the pass thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Protocol {
    pub devices: u64,
    pub runs: u32,
    pub seed: u64,
    pub max_lag_m: f64,
    pub thresholds: Thresholds,
}

/// Pass thresholds, fractions of a perfect correlation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    pub repeatability: f64,
    pub accuracy: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds { repeatability: DEFAULT_REPEATABILITY, accuracy: DEFAULT_ACCURACY }
    }
}

/// A 2-D surface as a device's laser footprint reads it: the macrotexture
/// reading (m, positive up) with the footprint centred at true distance `x`
/// and lateral position `y` (m, left of the nominal wheel path positive),
/// NaN where the return is lost. The long waves stay the section's
/// profile along the nominal path.
pub trait LateralSurface: Send + Sync + std::fmt::Debug {
    fn at(&self, x: f64, y: f64) -> f64;
}

impl LateralSurface for FootprintGrid {
    #[inline]
    fn at(&self, x: f64, y: f64) -> f64 {
        f64::from(FootprintGrid::at(self, x, y))
    }
}

/// Steps of a certification's footprint grid along and across travel, m:
/// 2 mm, finer than a datasheet laser's samples at speed (5.6 mm at 4 kHz
/// and 80 km/h) and than the stones and pores whose readings it holds
/// (the readings are linear between columns and the nearest line across).
pub const GRID_DX_M: f64 = 0.002;
pub const GRID_DY_M: f64 = 0.002;
/// Road the grid covers before the record's start and after its end, m:
/// a laser's latency and jitter look a little beyond either.
pub const GRID_MARGIN_M: f64 = 0.5;

/// The footprint grid a certification's runs read of `field`: the laser's
/// footprint of the device settings `laser` (a spot of `spot_m`, or a line
/// of `line_length_m` across travel and `spot_m` along it), over `length`
/// m of record and the width `variation`'s lateral wander reaches.
pub fn certification_grid(field: &TextureField, laser: &crate::sensors::terms::Laser, variation: &Variation,
                          length: f64, stop: Stop<'_>) -> Result<FootprintGrid> {
    let footprint = if laser.line_length_m > 0.0 {
        Footprint::line(laser.line_length_m, laser.spot_m)
    } else {
        Footprint::spot(laser.spot_m)
    };
    let reach = (variation.lateral_reach() / GRID_DY_M).ceil().max(1.0) * GRID_DY_M;
    let end = ((length + 2.0 * GRID_MARGIN_M) / GRID_DX_M).ceil() * GRID_DX_M - GRID_MARGIN_M;
    FootprintGrid::build(field, footprint, (-GRID_MARGIN_M, end), (-reach, reach), GRID_DX_M, GRID_DY_M,
                         laser.loss_depth_m, stop)
}

/// A lateral surface read along one run's path.
struct OnPath<'a> {
    surface: &'a dyn LateralSurface,
    path: &'a LateralPath,
}

impl SurfaceUnder for OnPath<'_> {
    #[inline]
    fn height(&self, x: f64) -> f64 {
        self.surface.at(x, self.path.at(x))
    }
}

/// Sections (surfaces) and speeds a certification may number in its
/// streams: a run's stream is keyed by `surface << 16 | speed`.
pub const MAX_SPEEDS: usize = 1 << 16;

/// One device at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedOutcome {
    /// Mean pairwise certification correlation of the runs, fraction.
    pub repeatability: f64,
    /// Mean and smallest certification correlation of a run with the
    /// reference, fraction.
    pub accuracy: f64,
    pub accuracy_min: f64,
    /// IRI of each run, m/km.
    pub iri: Vec<f64>,
    /// Sample standard deviation of the runs' IRI over their mean, %.
    pub iri_repeatability_pct: f64,
    /// Mean run IRI against the reference's IRI, %.
    pub iri_bias_pct: f64,
    pub passed: bool,
    /// Samples saturated / out of range, summed over the runs.
    pub acc_saturated: u64,
    pub laser_out_of_range: u64,
}

/// One device: its drawn terms, its calibration and its outcome per speed.
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceOutcome {
    pub device: u64,
    /// The device's drawn terms in [`crate::sensors::terms::DRAWN_TERMS`] order, as
    /// drawn for the device (a `per_run` term's value here is the device
    /// draw that its runs replace).
    pub drawn: [f64; N_DRAWN],
    /// The calibration's estimates (None when uncalibrated).
    pub calibration: Option<CalibrationReport>,
    pub speeds: Vec<SpeedOutcome>,
}

/// Repeat runs measured per parallel block: enough to keep every thread
/// busy on a device of many runs, while the profiles in flight (a few
/// hundred kB each on a 161 m section) stay a small part of what the
/// device keeps.
pub const RUN_BLOCK: usize = 64;
/// Most repeat runs measured side by side, one lane each, through the
/// chain and the golden car: their recurrences wait on their own previous
/// sample, so one run at a time leaves most of the core's arithmetic idle.
/// 8 takes the default 5 runs in one group.
pub const LANES: usize = 8;
/// Correlations handed to the lag search at once (one thread's share when
/// the pairs are split): sixteen side by side, as the search takes them.
const CORRELATED_TOGETHER: usize = 16;

/// Comparisons that go side by side when every pair is bounded through the
/// reference.
const COMPARED_THROUGH: usize = 8;

/// Pair correlations per block: a few hundred milliseconds of work between
/// the points where the order of the sum is fixed.
pub const PAIR_BLOCK: usize = 4096;
/// Devices per thread below which a call also splits each device's runs
/// and pairs over the threads. Above it the devices alone balance the load,
/// and splitting them further cost about a third more time (measured: 200
/// devices of 3 speeds x 5 runs on 2 threads), the runs' profiles moving
/// between the cores' caches.
pub const SPLIT_BELOW: u64 = 2;

/// `f` of every index of `range`, in index order: over the pool's threads
/// when `split`, else on this one.
fn in_order<R: Send>(range: std::ops::Range<usize>, split: bool, f: impl Fn(usize) -> Result<R> + Sync + Send) -> Result<Vec<R>> {
    if split {
        range.into_par_iter().map(f).collect()
    } else {
        range.map(f).collect()
    }
}

/// A measured profile and its counts of saturated / out-of-range samples.
struct Measured {
    profile: Profile,
    acc_saturated: usize,
    laser_out_of_range: usize,
}

/// What is kept of one repeat run besides its filtered profile: its IRI
/// (m/km) and its counts.
struct Scored {
    iri: f64,
    acc_saturated: usize,
    laser_out_of_range: usize,
}

/// A repeat run's IRI-filtered profile and what is kept of it besides.
type ScoredRun = (Vec<f64>, Scored);

/// The IRI-filtered profiles of a device's runs at one speed, one after
/// another in one buffer reserved fallibly.
struct Filtered {
    data: Vec<f64>,
    spans: Vec<std::ops::Range<usize>>,
    runs: usize,
}

impl Filtered {
    /// Room for `runs` profiles of about `samples` samples each.
    fn reserve(runs: usize, samples: usize) -> Result<Self> {
        let mut f = Filtered { data: Vec::new(), spans: Vec::new(), runs };
        if f.spans.try_reserve_exact(runs).is_err() {
            return Err(Self::too_big(runs, samples));
        }
        f.grow(runs.saturating_mul(samples), samples)?;
        Ok(f)
    }

    fn too_big(runs: usize, samples: usize) -> Error {
        let gb = runs as f64 * samples as f64 * 8.0 / 1e9;
        invalid(
            "repeat_runs",
            format!("{runs} runs of a device keep {gb:.3} GB of filtered profiles (about {samples} samples each), \
                     more than this machine can allocate; use fewer repeat runs or a shorter section"),
        )
    }

    fn grow(&mut self, values: usize, samples: usize) -> Result<()> {
        self.data.try_reserve_exact(values).map_err(|_| Self::too_big(self.runs, samples))
    }

    fn push(&mut self, profile: &[f64]) -> Result<()> {
        if self.data.capacity() - self.data.len() < profile.len() {
            // A profile longer than foreseen: room for the rest at this length.
            let left = self.runs - self.spans.len();
            self.grow(left.saturating_mul(profile.len()), profile.len())?;
        }
        let start = self.data.len();
        self.data.extend_from_slice(profile);
        self.spans.push(start..self.data.len());
        Ok(())
    }

    fn get(&self, run: usize) -> &[f64] {
        &self.data[self.spans[run].clone()]
    }
}

/// Runs measured side by side: the golden car's rates (the lanes past the
/// runs repeat the first), each lane's sum of rates, and what is kept of
/// each run.
struct SideBySide<'a, const K: usize> {
    rates: &'a [Lanes<K>],
    sum: Lanes<K>,
    scored: Vec<Scored>,
}

/// A speed's section: what the sensors see, how they read it, and the
/// reference (profile, IRI-filtered, IRI).
#[derive(Debug, Clone)]
struct Section {
    truth: SensorTruth,
    /// The time-domain acquisition, for specs with datasheet terms.
    acquisition: Option<Acquisition>,
    /// The section driven at the other speeds a run may drive
    /// ([`SPEED_STEPS`] but the target's, in order), when the speed varies.
    others: Vec<(SensorTruth, Option<Acquisition>)>,
    /// The model-based smoother that measures the runs in place of the
    /// chain's steps 1 to 4 (None: the chain).
    smoothed: Option<SectionSmoother>,
    reference: Profile,
    reference_filtered: Vec<f64>,
    /// `reference_filtered` ready for the runs' comparisons (None when it
    /// cannot be: they then go pair by pair and name what is wrong).
    reference_prepared: Option<CertificationReference>,
    reference_iri: f64,
    /// The grid of the last runs measured side by side on `truth`.
    grid: GridCache,
}

/// A section's [`LaneGrid`] for the last distance key its runs were
/// measured side by side with ([`Sensors::distance_key`]'s bits): the
/// runs of every device share it unless the encoder's terms are drawn, and
/// making it (checks and resampling weights) costs a few per cent of a
/// certification. The threads share it behind a lock taken once per
/// group of runs; a clone starts empty.
#[derive(Debug, Default)]
struct GridCache(std::sync::Mutex<Option<([u64; 2], Arc<LaneGrid>)>>);

impl Clone for GridCache {
    fn clone(&self) -> Self {
        GridCache::default()
    }
}

impl GridCache {
    /// The grid of `key`, made by `make` unless it is the last one made.
    fn get(&self, key: (f64, f64), make: impl FnOnce() -> Result<LaneGrid>) -> Result<Arc<LaneGrid>> {
        let key = [key.0.to_bits(), key.1.to_bits()];
        // A poisoned lock held only a finished grid or none.
        if let Some((k, grid)) = &*self.0.lock().unwrap_or_else(|e| e.into_inner()) {
            if *k == key {
                return Ok(Arc::clone(grid));
            }
        }
        let grid = Arc::new(make()?);
        *self.0.lock().unwrap_or_else(|e| e.into_inner()) = Some((key, Arc::clone(&grid)));
        Ok(grid)
    }
}

/// A certification: sections per speed, one sensor specification, the
/// chain, and the protocol's sizes and thresholds.
#[derive(Debug, Clone)]
pub struct Certification {
    sections: Vec<Section>,
    spec: SensorSpec,
    chain: Chain,
    calibration: Option<Calibration>,
    protocol: Protocol,
    /// `protocol.max_lag_m` in samples of the chain's grid.
    max_lag: usize,
    /// What the runs read besides the section's profile (None: the
    /// truth's own texture, if any), and what varies between runs.
    conditions: Conditions,
}

/// The surface, the run-to-run variation and the number of the surface in
/// the streams.
#[derive(Debug, Clone, Default)]
struct Conditions {
    surface: Option<Arc<dyn LateralSurface>>,
    variation: Variation,
    surface_index: u32,
    /// Where runs aim their trigger and the reference starts, m.
    margin: f64,
}

impl Conditions {
    /// Whether a run reads anything the section's truth does not hold.
    fn active(&self) -> bool {
        self.surface.is_some() || !self.variation.is_zero()
    }
}

/// A section's smoother, with its gains for the samples the section's truth
/// is triggered at, continued at its last step for [`SMOOTHED_MARGIN`] more,
/// at the target speed and at each of its speed variants (in the order of
/// [`Section::others`]). A run whose encoder only scales the distance
/// shares them, as in the batch engine; one that triggers fewer samples
/// (up to the margin more than the truth) takes their first samples
/// ([`smoothed_profile`]).
#[derive(Debug, Clone)]
struct SectionSmoother {
    smoother: Smoother,
    gains: Gains,
    others: Vec<Gains>,
}

/// How many more samples than its truth a section's smoother gains are
/// made for, as a share of the truth's (plus one): a device's encoder
/// scale error and distance calibration error, each well under 1 %, change
/// a run's samples by that share.
const SMOOTHED_MARGIN: f64 = 0.02;

/// `smoother`'s gains for `truth`'s samples continued at its last step for
/// [`SMOOTHED_MARGIN`] more.
fn margin_gains(smoother: &Smoother, truth: &SensorTruth) -> Result<Gains> {
    let (t, s) = (&truth.time, &truth.distance);
    let n = t.len();
    if n < 2 {
        return smoother.gains(t, s);
    }
    let extra = 1 + (SMOOTHED_MARGIN * n as f64).ceil() as usize;
    let (dt, ds) = (t[n - 1] - t[n - 2], s[n - 1] - s[n - 2]);
    let time: Vec<f64> = t.iter().copied().chain((1..=extra).map(|j| t[n - 1] + j as f64 * dt)).collect();
    let distance: Vec<f64> = s.iter().copied().chain((1..=extra).map(|j| s[n - 1] + j as f64 * ds)).collect();
    smoother.gains(&time, &distance)
}

/// The smoother's profile of one record, with `gains` when it is sampled
/// as they are, else with their first samples when it has fewer
/// ([`Gains::truncated`]), else with gains of its own.
fn smoothed_profile(chain: &Chain, smoother: &Smoother, gains: &Gains, record: Record<'_>) -> Result<Profile> {
    let own;
    let gains = if record.time.len() == gains.samples() {
        gains
    } else {
        own = match gains.truncated(record.time.len()) {
            Some(g) => g,
            None => smoother.gains(record.time, record.distance)?,
        };
        &own
    };
    let [profile] = measure_lanes(chain, smoother, gains, [record])?;
    Ok(profile)
}

/// The profile of `sensors` reading `truth` (by `acquisition` when given,
/// under `run`: the fused path has no conditions of its own), noise from
/// `rng`, measured by the chain or, when given, by the smoother with its
/// gains (a datasheet laser's drop-outs filled first, as the batch engine
/// does).
fn measure(chain: &Chain, truth: &SensorTruth, acquisition: Option<&Acquisition>, sensors: &Sensors,
           rng: &mut ChaCha8Rng, run: RunConditions<'_>, smoothed: Option<(&Smoother, &Gains)>) -> Result<Measured> {
    match acquisition {
        Some(acq) => {
            let mut iv = Intervals::default();
            acq.read_under(sensors, rng, &mut iv, None, run)?;
            let profile = match smoothed {
                None => chain.measure_intervals(&iv)?.0,
                Some((smoother, gains)) => {
                    let filled;
                    let laser = if iv.valid.iter().all(|&v| v) {
                        &iv.laser
                    } else {
                        filled = fill_invalid(&iv.laser, &iv.valid)?;
                        &filled
                    };
                    let record = Record { acceleration: &iv.acceleration, laser, pitch_rate: None, time: &iv.time, distance: &iv.distance };
                    smoothed_profile(chain, smoother, gains, record)?
                }
            };
            Ok(Measured { profile, acc_saturated: iv.acc_saturated, laser_out_of_range: iv.laser_out_of_range })
        }
        None => {
            let r = read(truth, sensors, rng);
            let profile = match smoothed {
                None => chain.measure(&r)?,
                Some((smoother, gains)) => {
                    let record = Record { acceleration: &r.acceleration, laser: &r.laser, pitch_rate: None, time: &r.time, distance: &r.distance };
                    smoothed_profile(chain, smoother, gains, record)?
                }
            };
            Ok(Measured { profile, acc_saturated: r.acc_saturated, laser_out_of_range: r.laser_out_of_range })
        }
    }
}

/// Two filtered profiles over the samples both have.
fn shared<'a>(a: &'a [f64], b: &'a [f64]) -> (&'a [f64], &'a [f64]) {
    let n = a.len().min(b.len());
    (&a[..n], &b[..n])
}

fn acquisition_of(spec: &SensorSpec, truth: &SensorTruth, dx: f64, always: bool) -> Result<Option<Acquisition>> {
    if always || spec.needs_acquisition() {
        Ok(Some(Acquisition::new(truth, spec, dx)?))
    } else {
        Ok(None)
    }
}

fn check_fraction(name: &str, v: f64) -> Result<()> {
    if !(0.0..=1.0).contains(&v) {
        return Err(invalid(name, format!("must be a fraction from 0 to 1, got {v}")));
    }
    Ok(())
}

impl Certification {
    /// A certification over `cases` (one per speed: truth and the true
    /// reference) of devices of `spec` (calibrated by `calibration` if
    /// given), measured by `chain`, after `protocol`. Everything is checked
    /// here, before any device runs.
    pub fn new(
        cases: Vec<Case>,
        spec: SensorSpec,
        chain: Chain,
        calibration: Option<Calibration>,
        protocol: Protocol,
    ) -> Result<Self> {
        let Protocol { devices, runs, max_lag_m, thresholds, .. } = protocol;
        if cases.is_empty() {
            return Err(invalid("cases", "a certification needs at least one speed"));
        }
        if cases.len() > u32::MAX as usize {
            return Err(invalid("cases", "too many speeds"));
        }
        check::at_least_one("devices", devices as usize)?;
        if runs < 2 {
            return Err(invalid("repeat_runs", format!("must be at least 2 (repeatability compares runs), got {runs}")));
        }
        check::non_negative("max_lag_m", max_lag_m)?;
        check_fraction("repeatability", thresholds.repeatability)?;
        check_fraction("accuracy", thresholds.accuracy)?;
        spec.validate()?;
        chain.validate()?;
        if let Some(c) = &calibration {
            c.validate()?;
            c.check_sizes()?;
        }
        let max_lag = (max_lag_m / chain.dx).round() as usize;
        let sections: Vec<Section> = cases
            .into_iter()
            .enumerate()
            .map(|(k, c)| {
                check_truth(&c.truth).map_err(|e| invalid(&format!("cases[{k}]"), e.to_string()))?;
                check_reference(&c.reference.elevation)?;
                let acquisition = acquisition_of(&spec, &c.truth, chain.dx, false)?;
                Section::new(c.truth, acquisition, c.reference, chain.dx, max_lag)
            })
            .collect::<Result<_>>()?;
        if sections.len() > MAX_SPEEDS {
            return Err(invalid("cases", format!("at most {MAX_SPEEDS} speeds")));
        }
        Ok(Certification { sections, spec, chain, calibration, protocol, max_lag, conditions: Conditions::default() })
    }

    /// The same certification on a 2-D surface read by each run's laser
    /// footprint along its own lateral path (None: the sections' truth as
    /// it is), with `variation` between runs and devices, as surface number
    /// `surface_index` of a certification over several (its runs' streams
    /// are keyed by it; surface 0 keeps the streams of a certification of
    /// one). With a trigger error the runs aim their trigger
    /// [`Variation::trigger_margin`] into the record and the reference
    /// starts there. Once per certification.
    pub fn with_conditions(mut self, surface: Option<Arc<dyn LateralSurface>>, variation: Variation,
                           surface_index: u32) -> Result<Self> {
        variation.validate()?;
        if self.conditions.active() || self.conditions.surface_index != 0 {
            return Err(invalid("conditions", "are given once per certification"));
        }
        if surface_index as usize >= MAX_SPEEDS {
            return Err(invalid("surface_index", format!("{surface_index} is not below {MAX_SPEEDS}")));
        }
        let (dx, max_lag) = (self.chain.dx, self.max_lag);
        let has_variants = self.sections.iter().any(|s| !s.others.is_empty());
        if variation.speed_varies != has_variants {
            return Err(invalid("speed_sd_kmh", "a varying speed needs the sections at the speeds about each target (with_speed_variants), and they need it"));
        }
        let margin = variation.trigger_margin(dx);
        self.conditions = Conditions { surface, variation, surface_index, margin };
        let active = self.conditions.active();
        for section in &mut self.sections {
            if active && section.acquisition.is_none() {
                section.acquisition = acquisition_of(&self.spec, &section.truth, dx, true)?;
            }
            if margin > 0.0 {
                let mut reference = std::mem::take(&mut section.reference);
                trim(&mut reference, margin, dx);
                if reference.elevation.len() < 2 {
                    return Err(invalid("trigger_sd_m", format!("its margin of {margin} m leaves no section to measure")));
                }
                section.judge_by(reference, dx, max_lag)?;
            }
        }
        Ok(self)
    }

    /// The same certification judged against a reference device of
    /// `reference` (drawn once from [`reference_rng`]`(seed, 0)`, measuring
    /// speed `k` from stream `1 + k`) instead of the true road. The
    /// reference device is used as specified, not calibrated: its spec
    /// describes the reference instrument as it is operated.
    pub fn with_reference_device(mut self, reference: &SensorSpec) -> Result<Self> {
        reference.validate().map_err(|e| invalid("reference", e.to_string()))?;
        let sensors = reference.draw(&mut reference_rng(self.protocol.seed, 0));
        let dx = self.chain.dx;
        for (k, section) in self.sections.iter_mut().enumerate() {
            let acquisition = acquisition_of(reference, &section.truth, dx, false)?;
            let mut rng = reference_rng(self.protocol.seed, 1 + k as u64);
            let mut profile =
                measure(&self.chain, &section.truth, acquisition.as_ref(), &sensors, &mut rng, RunConditions::default(), None)?.profile;
            trim(&mut profile, self.conditions.margin, dx);
            check_reference(&profile.elevation)?;
            section.judge_by(profile, dx, self.max_lag)?;
        }
        Ok(self)
    }

    pub fn n_devices(&self) -> u64 {
        self.protocol.devices
    }

    /// Whether the devices are calibrated before their runs.
    pub fn is_calibrated(&self) -> bool {
        self.calibration.is_some()
    }

    pub fn n_speeds(&self) -> usize {
        self.sections.len()
    }

    /// The reference profile at speed `k` (the true road through the chain,
    /// or the reference device's measurement) and its IRI, m/km.
    pub fn reference(&self, k: usize) -> Result<(&Profile, f64)> {
        let s = self.sections.get(k).ok_or_else(|| invalid("speed", format!("{k} is not below {}", self.sections.len())))?;
        Ok((&s.reference, s.reference_iri))
    }

    /// Device `device` as drawn from its stream; as it measures (calibrated
    /// when a calibration is given, polling `stop`); and its calibration
    /// report.
    fn device_sensors(&self, device: u64, stop: Stop<'_>) -> Result<(Sensors, Sensors, Option<CalibrationReport>)> {
        if device >= self.protocol.devices {
            return Err(invalid("device", format!("{device} is not below the {} devices", self.protocol.devices)));
        }
        let drawn = self.spec.draw(&mut device_rng(self.protocol.seed, device));
        let (mut sensors, report) = match &self.calibration {
            None => (drawn, None),
            Some(c) => {
                let done = c.calibrate(&drawn, &mut calibration_rng(self.protocol.seed, device), stop)?;
                (done.sensors, Some(done.report))
            }
        };
        let v = &self.conditions.variation;
        if v.dmi_sd > 0.0 {
            // What the distance calibration left: the device measures
            // distance with this error on top of its encoder's own.
            let e = v.dmi_error(&mut variation_rng(self.protocol.seed, device, 0, u32::MAX));
            let enc = &mut sensors.encoder;
            enc.scale_error = (1.0 + enc.scale_error) * (1.0 + e) - 1.0;
        }
        Ok((drawn, sensors, report))
    }

    /// Repeat run `r` of `device` (sensors `sensors`) at speed `k`: its
    /// per-run terms redrawn, then measured, from its own stream.
    fn repeat_run(&self, device: u64, sensors: &Sensors, k: usize, r: u32) -> Result<Measured> {
        let section = &self.sections[k];
        let (run, mut rng) = self.run_sensors(device, sensors, k, r);
        let c = &self.conditions;
        let smoothed = |variant: Option<usize>| {
            section.smoothed.as_ref().map(|s| (&s.smoother, variant.map_or(&s.gains, |j| &s.others[j])))
        };
        if !c.active() {
            return measure(&self.chain, &section.truth, section.acquisition.as_ref(), &run, &mut rng,
                           RunConditions::default(), smoothed(None));
        }
        let length = section.truth.distance.last().copied().unwrap_or(0.0);
        let key = self.stream_key(k);
        let draw = c.variation.run(length, c.margin, &mut variation_rng(self.protocol.seed, device, key, r));
        let on = c.surface.as_deref().map(|surface| OnPath { surface, path: &draw.path });
        let conditions = RunConditions { surface: on.as_ref().map(|o| o as &dyn SurfaceUnder), start_m: draw.start_m };
        let centre = SPEED_STEPS.len() / 2;
        let variant = (draw.speed_step != centre && !section.others.is_empty())
            .then(|| if draw.speed_step < centre { draw.speed_step } else { draw.speed_step - 1 });
        let (truth, acquisition) = match variant {
            None => (&section.truth, section.acquisition.as_ref()),
            Some(j) => {
                let (t, a) = &section.others[j];
                (t, a.as_ref())
            }
        };
        measure(&self.chain, truth, acquisition, &run, &mut rng, conditions, smoothed(variant))
    }

    /// Repeat run `r`'s sensors (`sensors` with its per-run terms redrawn)
    /// and its stream, drawn as far as those terms.
    fn run_sensors(&self, device: u64, sensors: &Sensors, k: usize, r: u32) -> (Sensors, ChaCha8Rng) {
        let mut rng = repeat_rng(self.protocol.seed, device, self.stream_key(k), r);
        let mut run = *sensors;
        for (t, d) in TERMS.iter().zip(&self.spec.terms) {
            if t.per_run {
                (t.set)(&mut run, d.sample(&mut rng));
            }
        }
        (run, rng)
    }

    /// Whether the runs at speed `k` are read by the fused path ([`read`]):
    /// nothing varies between them but their sensors' per-run terms and
    /// noise, so they share the section's sample grid and may be measured
    /// side by side.
    fn fused(&self, k: usize) -> bool {
        let s = &self.sections[k];
        !self.conditions.active() && s.acquisition.is_none() && s.smoothed.is_none()
    }

    /// The same certification with the runs at speed `k` measured by
    /// `smoothers[k]` ([`crate::chain::smoother`]) in place of the chain's
    /// steps 1 to 4 (the chain's steps 4 to 6 and the same verdict follow).
    /// The reference device, if any, keeps the chain. Last, after the
    /// speed variants and the conditions, which decide how the runs are
    /// read: runs read in intervals (by the time-domain acquisition) are
    /// logged at the intervals' mean times, which jitter where an interval
    /// holds two samples or none; differenced twice they give no
    /// acceleration, so their smoother takes no longitudinal input (the
    /// certification's runs hold their speed).
    pub fn with_smoothers(mut self, smoothers: Vec<Smoother>) -> Result<Self> {
        if smoothers.len() != self.sections.len() {
            return Err(Error::Shape {
                name: "smoothers".into(),
                reason: format!("expected one per speed ({}), got {}", self.sections.len(), smoothers.len()),
            });
        }
        for (section, mut smoother) in self.sections.iter_mut().zip(smoothers) {
            smoother.validate()?;
            if section.acquisition.is_some() {
                smoother.model.longitudinal = None;
            }
            let gains = margin_gains(&smoother, &section.truth)?;
            let others = section.others.iter().map(|(t, _)| margin_gains(&smoother, t)).collect::<Result<_>>()?;
            section.smoothed = Some(SectionSmoother { smoother, gains, others });
        }
        Ok(self)
    }


    /// The same certification with each run's speed drawn about its
    /// target: `others[k]` holds speed `k`'s section driven at the other
    /// [`SPEED_STEPS`] (in order, the target's left out; their references
    /// are not used: a run is judged against the target's). Before
    /// [`Certification::with_conditions`], whose variation must then have
    /// `speed_varies`.
    pub fn with_speed_variants(mut self, others: Vec<Vec<Case>>) -> Result<Self> {
        if others.len() != self.sections.len() {
            return Err(invalid("speed_variants", format!("{} speeds' variants for {} speeds", others.len(), self.sections.len())));
        }
        if self.conditions.active() {
            return Err(invalid("speed_variants", "are given before the conditions"));
        }
        let dx = self.chain.dx;
        for (k, (section, cases)) in self.sections.iter_mut().zip(others).enumerate() {
            if cases.len() != SPEED_STEPS.len() - 1 {
                return Err(invalid("speed_variants", format!("speed {k}: {} sections, expected {}", cases.len(), SPEED_STEPS.len() - 1)));
            }
            section.others = cases
                .into_iter()
                .enumerate()
                .map(|(j, c)| {
                    check_truth(&c.truth).map_err(|e| invalid(&format!("speed_variants[{k}][{j}]"), e.to_string()))?;
                    let acquisition = acquisition_of(&self.spec, &c.truth, dx, true)?;
                    Ok((c.truth, acquisition))
                })
                .collect::<Result<_>>()?;
        }
        Ok(self)
    }

    /// [`Certification::with_conditions`] on the texture `field` as each
    /// device's laser footprint reads it ([`certification_grid`], built
    /// here on the current rayon pool, polling `stop`).
    pub fn with_texture(self, field: Option<&TextureField>, variation: Variation, surface_index: u32,
                        stop: Stop<'_>) -> Result<Self> {
        variation.validate()?;
        let surface: Option<Arc<dyn LateralSurface>> = match field {
            None => None,
            Some(f) => {
                let settings = self.spec.draw(&mut crate::streams::run_rng(0, 0));
                let length = self.sections.iter().map(|s| s.truth.distance.last().copied().unwrap_or(0.0)).fold(0.0, f64::max);
                Some(Arc::new(certification_grid(f, &settings.laser, &variation, length, stop)?))
            }
        };
        self.with_conditions(surface, variation, surface_index)
    }

    /// The number speed `k` of this surface has in the runs' streams.
    fn stream_key(&self, k: usize) -> u32 {
        (self.conditions.surface_index << 16) | k as u32
    }

    /// The measured profiles of `device`: per speed, one per repeat run
    /// (exactly those [`Certification::run_devices`] scores), polling
    /// `stop` per run.
    pub fn device_profiles(&self, device: u64, stop: Stop<'_>) -> Result<Vec<Vec<Profile>>> {
        let (_, sensors, _) = self.device_sensors(device, stop)?;
        (0..self.sections.len())
            .map(|k| {
                in_order(0..self.protocol.runs as usize, true, |r| {
                    stop.check()?;
                    Ok(self.repeat_run(device, &sensors, k, r as u32)?.profile)
                })
            })
            .collect()
    }

    /// Device `device`, its runs and pairs split over the threads when
    /// `split`.
    fn device(&self, device: u64, split: bool, stop: Stop<'_>, buffers: &mut LaneBuffers) -> Result<DeviceOutcome> {
        stop.check()?;
        let (drawn, sensors, calibration) = self.device_sensors(device, stop)?;
        let speeds = (0..self.sections.len())
            .map(|k| self.score(device, &sensors, k, split, stop, buffers))
            .collect::<Result<_>>()?;
        Ok(DeviceOutcome { device, drawn: drawn.drawn(), calibration, speeds })
    }

    /// The certification measures of `device`'s runs at speed `k`: the runs
    /// measured (side by side where they share a grid), IRI-filtered and
    /// compared with the reference in parallel blocks, then their pairs correlated in parallel blocks; every sum
    /// in run (or pair) order.
    fn score(&self, device: u64, sensors: &Sensors, k: usize, split: bool, stop: Stop<'_>,
             buffers: &mut LaneBuffers) -> Result<SpeedOutcome> {
        if !split {
            if let Some(outcome) = self.score_one_group(device, sensors, k, stop, buffers)? {
                return Ok(outcome);
            }
        }
        let section = &self.sections[k];
        let runs = self.protocol.runs as usize;
        let mut filtered = Filtered::reserve(runs, section.reference_filtered.len())?;
        let mut scored: Vec<Scored> = Vec::new();
        scored.try_reserve_exact(runs).map_err(|_| Filtered::too_big(runs, section.reference_filtered.len()))?;
        for first in (0..runs).step_by(RUN_BLOCK) {
            let block = first..runs.min(first + RUN_BLOCK);
            let block = if self.fused(k) {
                self.score_in_lanes(device, sensors, k, block, split, stop, buffers)?
            } else {
                in_order(block, split, |r| {
                    stop.check()?;
                    self.score_run(device, sensors, k, r)
                })?
            };
            for (f, s) in block {
                filtered.push(&f)?;
                scored.push(s);
            }
        }
        // Every run against the reference, then every pair of runs, in
        // blocks: sixteen correlations at a time through the bounded search.
        let reference = &section.reference_filtered[..];
        let compared = compared(runs);
        let mut scores = Vec::with_capacity(compared.len());
        let runs_filtered: Vec<&[f64]> = (0..runs).map(|i| filtered.get(i)).collect();
        let centred = section.reference_prepared.as_ref().and_then(|r| CentredRuns::new(&runs_filtered, r));
        if let Some(centred) = centred {
            // Every run as long as the reference: eight comparisons at a
            // time, every pair's bound through the reference.
            let groups: Vec<&[(usize, Option<usize>)]> = compared.chunks(COMPARED_THROUGH).collect();
            let done = in_order(0..groups.len(), split, |g| {
                stop.check()?;
                Ok(centred.scores(groups[g]))
            })?;
            scores.extend(done.into_iter().flatten());
        }
        for block in compared[scores.len()..].chunks(PAIR_BLOCK) {
            stop.check()?;
            let series = |&(i, j): &(usize, Option<usize>)| shared(filtered.get(i), j.map_or(reference, |j| filtered.get(j)));
            let groups: Vec<&[(usize, Option<usize>)]> = block.chunks(CORRELATED_TOGETHER).collect();
            let done = in_order(0..groups.len(), split, |g| {
                stop.check()?;
                filtered_correlations(&groups[g].iter().map(series).collect::<Vec<_>>(), self.max_lag)
            })?;
            scores.extend(done.into_iter().flatten());
        }
        self.verdict(k, &scored, &scores)
    }

    /// The outcome at speed `k` of a device's runs, what `scored` kept of
    /// each and `scores` their correlations ([`compared`]'s order).
    fn verdict(&self, k: usize, scored: &[Scored], scores: &[f64]) -> Result<SpeedOutcome> {
        let section = &self.sections[k];
        let runs = scored.len();
        let (accuracies, repeat) = scores.split_at(runs);
        let repeatability = repeat.iter().sum::<f64>() / repeat.len() as f64;
        let accuracy = accuracies.iter().sum::<f64>() / accuracies.len() as f64;
        let accuracy_min = accuracies.iter().copied().fold(f64::INFINITY, f64::min);
        let iris: Vec<f64> = scored.iter().map(|s| s.iri).collect();
        let n = iris.len() as f64;
        let mean = iris.iter().sum::<f64>() / n;
        if mean <= 0.0 {
            return Err(Error::Numerical(format!("speed {k}: the runs' IRI is 0; the measured profiles are flat")));
        }
        let sd = (iris.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        Ok(SpeedOutcome {
            repeatability,
            accuracy,
            accuracy_min,
            iri_repeatability_pct: 100.0 * sd / mean,
            iri_bias_pct: 100.0 * (mean - section.reference_iri) / section.reference_iri,
            iri: iris,
            passed: repeatability >= self.protocol.thresholds.repeatability && accuracy >= self.protocol.thresholds.accuracy,
            acc_saturated: scored.iter().map(|s| s.acc_saturated as u64).sum(),
            laser_out_of_range: scored.iter().map(|s| s.laser_out_of_range as u64).sum(),
        })
    }

    /// Repeat run `r` at speed `k` measured, IRI-filtered and compared with
    /// the reference on its own.
    fn score_run(&self, device: u64, sensors: &Sensors, k: usize, r: usize) -> Result<ScoredRun> {
        let m = self.repeat_run(device, sensors, k, r as u32)?;
        let f = iri_filter(&m.profile.elevation, self.chain.dx)?;
        let scored = Scored {
            // The IRI from the filtered profile: the same bits as `iri`,
            // without running the golden car again.
            iri: iri_of_filtered(&f),
            acc_saturated: m.acc_saturated,
            laser_out_of_range: m.laser_out_of_range,
        };
        Ok((f, scored))
    }

    /// What [`Certification::score_run`] gives each run of `block` at
    /// speed `k` (fused: see [`Certification::fused`]), in run order, the
    /// runs measured in groups of up to [`LANES`] side by side in
    /// `buffers`. When `split`, the groups are small enough to go over
    /// every thread, each with buffers of its own.
    #[allow(clippy::too_many_arguments)]
    fn score_in_lanes(&self, device: u64, sensors: &Sensors, k: usize, block: std::ops::Range<usize>, split: bool,
                      stop: Stop<'_>, buffers: &mut LaneBuffers) -> Result<Vec<ScoredRun>> {
        let size = if split { block.len().div_ceil(rayon::current_num_threads()).clamp(1, LANES) } else { LANES };
        let end = block.end;
        let groups: Vec<std::ops::Range<usize>> = block.step_by(size).map(|r| r..end.min(r + size)).collect();
        let scored: Vec<Vec<ScoredRun>> = if split {
            groups
                .into_par_iter()
                .map_init(LaneBuffers::default, |buffers, g| self.score_group(device, sensors, k, g, stop, buffers))
                .collect::<Result<_>>()?
        } else {
            groups.into_iter().map(|g| self.score_group(device, sensors, k, g, stop, buffers)).collect::<Result<_>>()?
        };
        Ok(scored.into_iter().flatten().collect())
    }

    /// [`Certification::score_in_lanes`] of one group of at most [`LANES`]
    /// runs, polling `stop` per run. When a check of the lanes fails, the
    /// group is scored again run by run, so that the error is the one the
    /// runs give in their order.
    fn score_group(&self, device: u64, sensors: &Sensors, k: usize, runs: std::ops::Range<usize>, stop: Stop<'_>,
                   buffers: &mut LaneBuffers) -> Result<Vec<ScoredRun>> {
        let group = (device, sensors, k, runs.clone(), stop);
        // Eight lanes whatever the group's size (the lanes left over repeat
        // its first run): the golden car then goes through whole AVX-512
        // vectors, and each lane's bits are its run's alone.
        let lanes = self.score_lanes::<LANES>(group, buffers);
        match lanes {
            Ok(Some(scored)) => Ok(scored),
            Ok(None) | Err(_) => runs
                .map(|r| {
                    stop.check()?;
                    self.score_run(device, sensors, k, r)
                })
                .collect(),
        }
    }

    /// The runs of a group of `K` (device, its sensors, speed, runs, stop)
    /// measured side by side ([`Certification::measure_runs`]). None when
    /// the group is empty or more than `K` runs, or they do not share one
    /// sample grid.
    fn measure_side_by_side<'b, const K: usize>(&self, (device, sensors, k, runs, stop): Group<'_>,
                                         buffers: &'b mut LaneBuffers) -> Result<Option<SideBySide<'b, K>>> {
        if runs.is_empty() || runs.len() > K {
            return Ok(None);
        }
        let Some(mut drawn) = self.shared_grid(runs.map(|r| (device, sensors, r)), k) else {
            return Ok(None);
        };
        self.measure_runs::<K>(k, &mut drawn, stop, buffers).map(Some)
    }

    /// Each run `(device, its sensors, run)` at speed `k` with its per-run
    /// terms drawn and its stream where [`Certification::repeat_run`] reads
    /// from it, in order; None when the runs' encoders do not report
    /// distance alike (they then do not share a sample grid).
    fn shared_grid<'s>(&self, runs: impl Iterator<Item = (u64, &'s Sensors, usize)>, k: usize) -> Option<Vec<(Sensors, ChaCha8Rng)>> {
        let drawn: Vec<(Sensors, ChaCha8Rng)> = runs.map(|(device, sensors, r)| self.run_sensors(device, sensors, k, r as u32)).collect();
        let key = drawn.first()?.0.distance_key();
        let alike = |(a, b): (f64, f64)| a.to_bits() == key.0.to_bits() && b.to_bits() == key.1.to_bits();
        drawn.iter().all(|(run, _)| alike(run.distance_key())).then_some(drawn)
    }

    /// `runs` (1 to `K` of them, as [`Certification::shared_grid`] gives
    /// them) read each as it is alone, in order, polling `stop` per run,
    /// then the chain and the golden car run once over `K` lanes (bitwise
    /// each run's own; lanes beyond the runs repeat the first).
    fn measure_runs<'b, const K: usize>(&self, k: usize, runs: &mut [(Sensors, ChaCha8Rng)], stop: Stop<'_>,
                                        buffers: &'b mut LaneBuffers) -> Result<SideBySide<'b, K>> {
        let used = runs.len();
        assert!((1..=K).contains(&used), "1 to {K} runs side by side");
        let truth = &self.sections[k].truth;
        let n = truth.specific_force.len();
        let mut counts = [(0, 0); K];
        for (l, (run, rng)) in runs.iter_mut().enumerate() {
            stop.check()?;
            let (acc, laser) = buffers.run_slots(l, n);
            counts[l] = read_signals(truth, run, rng, acc, laser);
        }
        for l in used..K {
            counts[l] = counts[0];
        }
        let first = &runs[0].0;
        let grid = self.sections[k].grid.get(first.distance_key(), || self.chain.lane_grid(&truth.time, reported_distance(truth, first)))?;
        buffers.start::<K>(n);
        buffers.set_from_slots::<K>(used)?;
        // The chain's loops compiled for the widest vectors (the same bits).
        let (rates, iri, sum) = crate::simd::widest(#[inline(always)] || -> Result<_> {
            let profiles = self.chain.measure_lanes::<K>(buffers, &truth.time, &grid)?;
            iri_filter_lanes(profiles, self.chain.dx)
        })?;
        let scored = (0..used).map(|l| Scored { iri: iri[l], acc_saturated: counts[l].0, laser_out_of_range: counts[l].1 }).collect();
        Ok(SideBySide { rates, sum, scored })
    }

    /// What [`Certification::score_run`] gives each run of a group of `K`
    /// (device, its sensors, speed, runs, stop), in order: the runs
    /// measured side by side ([`Certification::measure_side_by_side`]). None when
    /// they cannot be.
    fn score_lanes<const K: usize>(&self, group: Group<'_>, buffers: &mut LaneBuffers) -> Result<Option<Vec<ScoredRun>>> {
        let Some(SideBySide { rates, scored, .. }) = self.measure_side_by_side::<K>(group, buffers)? else {
            return Ok(None);
        };
        Ok(Some(scored.into_iter().enumerate().map(|(l, s)| (rates.iter().map(|v| v[l]).collect(), s)).collect()))
    }

    /// Every run of `device` at speed `k` measured in one group of
    /// [`LANES`] and compared with the reference and each other straight
    /// from the golden car's lanes: what [`Certification::score`] gives, bit
    /// for bit. None when the runs are more than the lanes or cannot go
    /// this way (the caller then takes the general path).
    fn score_one_group(&self, device: u64, sensors: &Sensors, k: usize, stop: Stop<'_>,
                       buffers: &mut LaneBuffers) -> Result<Option<SpeedOutcome>> {
        let runs = self.protocol.runs as usize;
        let Some(reference) = self.sections[k].reference_prepared.as_ref() else {
            return Ok(None);
        };
        if !self.fused(k) || runs == 0 || runs > LANES {
            return Ok(None);
        }
        // A failed check goes to the general path too, which names the
        // error the runs give in their order.
        let Ok(Some(SideBySide { rates, sum, scored })) = self.measure_side_by_side::<LANES>((device, sensors, k, 0..runs, stop), buffers) else {
            return Ok(None);
        };
        let Ok(centred) = CentredRuns::from_lanes(rates.to_vec(), sum, runs, reference) else {
            return Ok(None);
        };
        let compared = compared(runs);
        let mut scores = Vec::with_capacity(compared.len());
        for group in compared.chunks(COMPARED_THROUGH) {
            stop.check()?;
            scores.extend(centred.scores(group));
        }
        self.verdict(k, &scored, &scores).map(Some)
    }

    /// Devices `devices` (at most [`PACKED`]), each with all its speeds:
    /// what [`Certification::device`] gives each, bit for bit. At a speed
    /// whose runs all share one sample grid, the devices' runs go
    /// [`LANES`] to a group across devices (device by device, run by run),
    /// so no lane only repeats a run; elsewhere, and for any device whose
    /// runs cannot be compared straight from their lanes, device by device.
    /// When anything fails, every device is done again alone, so the error
    /// is the one they give in their order.
    fn devices_packed(&self, devices: std::ops::Range<u64>, stop: Stop<'_>, scratch: &mut Scratch) -> Result<Vec<DeviceOutcome>> {
        match self.try_packed(devices.clone(), stop, scratch) {
            Err(Error::Cancelled) => Err(Error::Cancelled),
            Err(_) => devices.map(|d| self.device(d, false, stop, &mut scratch.lanes)).collect(),
            Ok(done) => Ok(done),
        }
    }

    /// [`Certification::devices_packed`] without the second try.
    fn try_packed(&self, devices: std::ops::Range<u64>, stop: Stop<'_>, scratch: &mut Scratch) -> Result<Vec<DeviceOutcome>> {
        let first = devices.start;
        let mut drawn = Vec::with_capacity(devices.clone().count());
        for d in devices {
            stop.check()?;
            drawn.push(self.device_sensors(d, stop)?);
        }
        let sensors: Vec<&Sensors> = drawn.iter().map(|d| &d.1).collect();
        let mut speeds: Vec<Vec<SpeedOutcome>> = (0..drawn.len()).map(|_| Vec::with_capacity(self.sections.len())).collect();
        for k in 0..self.sections.len() {
            let packed = self.score_packed(first, &sensors, k, stop, scratch)?;
            for (i, (done, outcome)) in speeds.iter_mut().zip(packed).enumerate() {
                done.push(match outcome {
                    Some(o) => o,
                    None => self.score(first + i as u64, sensors[i], k, false, stop, &mut scratch.lanes)?,
                });
            }
        }
        Ok(drawn
            .into_iter()
            .zip(speeds)
            .enumerate()
            .map(|(i, ((drawn, _, calibration), speeds))| DeviceOutcome { device: first + i as u64, drawn: drawn.drawn(), calibration, speeds })
            .collect())
    }

    /// Each device's outcome at speed `k` from the runs of `sensors` (the
    /// devices from `first` on) measured [`LANES`] to a group across
    /// devices, or None for a device (every device, when the speed's runs
    /// do not all share one grid) that [`Certification::score`] must do.
    fn score_packed(&self, first: u64, sensors: &[&Sensors], k: usize, stop: Stop<'_>,
                    scratch: &mut Scratch) -> Result<Vec<Option<SpeedOutcome>>> {
        let runs = self.protocol.runs as usize;
        let none = || (0..sensors.len()).map(|_| None).collect();
        let Some(reference) = self.sections[k].reference_prepared.as_ref() else {
            return Ok(none());
        };
        if !self.fused(k) || runs == 0 || runs > LANES {
            return Ok(none());
        }
        let all = sensors.iter().enumerate().flat_map(|(i, s)| (0..runs).map(move |r| (first + i as u64, *s, r)));
        let Some(mut drawn) = self.shared_grid(all, k) else {
            return Ok(none());
        };
        let Scratch { lanes, columns } = scratch;
        columns.resize_with(sensors.len(), Vec::new);
        let mut sums = vec![[0.0; LANES]; sensors.len()];
        let mut scored: Vec<Vec<Scored>> = (0..sensors.len()).map(|_| Vec::with_capacity(runs)).collect();
        let mut rows = None;
        for (g, group) in drawn.chunks_mut(LANES).enumerate() {
            let SideBySide { rates, sum, scored: read } = self.measure_runs::<LANES>(k, group, stop, lanes)?;
            if *rows.get_or_insert(rates.len()) != rates.len() {
                return Ok(none());
            }
            for (l, s) in read.into_iter().enumerate() {
                let (i, r) = ((g * LANES + l) / runs, (g * LANES + l) % runs);
                scored[i].push(s);
                sums[i][r] = sum[l];
                if r == 0 {
                    // The lanes past a device's runs repeat its first.
                    sums[i][runs..].fill(sum[l]);
                }
            }
            // Each device's share of the group, its runs r.. in lanes l..:
            // a device's first share starts its lanes (every lane its first
            // run), later shares overwrite theirs.
            let mut l = 0;
            while l < group.len() {
                let (i, r) = ((g * LANES + l) / runs, (g * LANES + l) % runs);
                let width = (runs - r).min(group.len() - l);
                let column = &mut columns[i];
                // Lane q of the device's row takes lane pick[q] of the group's.
                let pick: [usize; LANES] = std::array::from_fn(|q| if (r..r + width).contains(&q) { l + q - r } else { l });
                if r == 0 {
                    column.clear();
                }
                pick_lanes(rates, pick, std::array::from_fn(|q| (r..r + width).contains(&q)), column);
                l += width;
            }
        }
        let compared = compared(runs);
        let mut out = Vec::with_capacity(sensors.len());
        for (i, (scored, sum)) in scored.iter().zip(sums).enumerate() {
            let centred = match CentredRuns::from_lanes(std::mem::take(&mut columns[i]), sum, runs, reference) {
                Ok(centred) => centred,
                Err(lanes) => {
                    columns[i] = lanes;
                    out.push(None);
                    continue;
                }
            };
            let mut scores = Vec::with_capacity(compared.len());
            for group in compared.chunks(COMPARED_THROUGH) {
                stop.check()?;
                scores.extend(centred.scores(group));
            }
            columns[i] = centred.into_lanes();
            out.push(Some(self.verdict(k, scored, &scores)?));
        }
        Ok(out)
    }

    /// Devices `start..end` on `threads` threads (0: rayon's default, the
    /// pool kept as the batch engine keeps it), in device order: each
    /// device's outcome depends on (seed, device) alone. Every device of
    /// the range may be in flight at once (see the module's "Work and
    /// memory"). `stop` is polled per device, run and block of pairs, and
    /// within the calibration checks: once it is requested the call
    /// returns [`Error::Cancelled`].
    pub fn run_devices(&self, start: u64, end: u64, threads: usize, stop: Stop<'_>) -> Result<Vec<DeviceOutcome>> {
        if start > end || end > self.protocol.devices {
            return Err(invalid("end", format!("device range {start}..{end} is not inside 0..{}", self.protocol.devices)));
        }
        let pool = thread_pool(threads)?;
        let split = end - start < SPLIT_BELOW * pool.current_num_threads() as u64;
        // An indexed parallel map collects in index order, whatever the split.
        if split {
            return pool.install(|| {
                (start..end)
                    .into_par_iter()
                    .map_init(LaneBuffers::default, |buffers, d| self.device(d, split, stop, buffers))
                    .collect()
            });
        }
        let batches: Vec<std::ops::Range<u64>> = (start..end).step_by(PACKED).map(|d| d..end.min(d + PACKED as u64)).collect();
        let done: Vec<Vec<DeviceOutcome>> = pool.install(|| {
            batches
                .into_par_iter()
                .map_init(Scratch::default, |scratch, devices| self.devices_packed(devices, stop, scratch))
                .collect::<Result<_>>()
        })?;
        Ok(done.into_iter().flatten().collect())
    }
}

/// Devices measured together ([`Certification::devices_packed`]): 8 of 5
/// runs fill 5 groups of [`LANES`] where one device's runs alone leave 3
/// lanes of 8 repeating a run.
const PACKED: usize = 8;

/// A thread's buffers: the lanes of a group of runs, and each packed
/// device's runs' rates as lanes ([`Certification::score_packed`]), kept
/// from group to group.
#[derive(Default)]
struct Scratch {
    lanes: LaneBuffers,
    columns: Vec<Vec<Lanes<LANES>>>,
}

/// A group of runs measured side by side: the device, its sensors, the
/// speed, the runs and the stop polled per run.
type Group<'a> = (u64, &'a Sensors, usize, std::ops::Range<usize>, Stop<'a>);


/// `profile` without its samples before `margin` m (the point where the
/// runs aim their trigger), its distances counted from there.
fn trim(profile: &mut Profile, margin: f64, dx: f64) {
    if margin <= 0.0 {
        return;
    }
    let m = ((margin / dx).round() as usize).min(profile.elevation.len());
    profile.elevation.drain(..m);
    profile.distance.drain(..m);
    profile.distance.iter_mut().for_each(|d| *d -= margin);
}

impl Section {
    fn new(truth: SensorTruth, acquisition: Option<Acquisition>, reference: Profile, dx: f64, max_lag: usize) -> Result<Self> {
        let mut s = Section {
            truth,
            acquisition,
            others: Vec::new(),
            smoothed: None,
            reference: Profile::default(),
            reference_filtered: Vec::new(),
            reference_prepared: None,
            reference_iri: 0.0,
            grid: GridCache::default(),
        };
        s.judge_by(reference, dx, max_lag)?;
        Ok(s)
    }

    /// Makes `reference` (on the grid of `dx` m) the profile runs are judged
    /// by, with lag searches of `max_lag` samples.
    fn judge_by(&mut self, reference: Profile, dx: f64, max_lag: usize) -> Result<()> {
        let filtered = iri_filter(&reference.elevation, dx)?;
        let iri_ref = iri_of_filtered(&filtered);
        if iri_ref <= 0.0 {
            return Err(invalid("reference", "has an IRI of 0, so no IRI bias is defined against it; use a rougher road"));
        }
        self.reference_prepared = CertificationReference::new(&filtered, max_lag);
        self.reference_filtered = filtered;
        self.reference_iri = iri_ref;
        self.reference = reference;
        Ok(())
    }
}
