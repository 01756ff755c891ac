//! The Monte Carlo batch engine: many complete measurements (sensor draw,
//! readings, measuring chain, metrics) over a set of simulated cases, in
//! parallel.
//!
//! Run `r` of a batch measures case `r / draws` with the sensors and noise
//! of `run_rng(seed, r)`: its result depends on (seed, r) alone, never on
//! the thread that ran it or on how the runs were chunked. Results come back
//! in run order and each is reduced to a few numbers inside the run, so
//! memory does not grow with the traces.

use rayon::prelude::*;

use crate::chain::measure::{Chain, Profile};
use crate::chain::smoother::{fill_invalid, measure_lanes, Gains, Record, Smoother};
use crate::engine::kernel::{run_lanes, Prepared, Scratch};
use crate::error::{invalid, Error, Result};
use crate::metrics::compare::{check_reference, compare, MetricInfo, Metrics, METRICS};
use crate::metrics::standards::StandardReference;
use crate::protocols::calibration::Calibration;
use crate::sensors::acquire::{Acquisition, Intervals};
use crate::sensors::terms::Sensors;
use crate::sensors::draw::SensorSpec;
use crate::sensors::reading::read;
use crate::sensors::terms::{check_drawn, N_DRAWN};
use crate::sensors::truth::SensorTruth;
use crate::stop::Stop;
use crate::streams::{calibration_rng, run_rng};

/// Runs measured side by side: enough independent recurrences to keep the
/// floating-point pipelines busy (two AVX-512 vectors: a filter section's
/// recurrence is about four operations deep, one vector of eight lanes left
/// it latency-bound).
pub const LANES: usize = 16;

/// One simulated run the sensors are drawn over: what the sensors see, and
/// the reference profile (the true road through the same chain).
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub truth: SensorTruth,
    pub reference: Profile,
}

/// The outcome of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunResult {
    pub run: u64,
    pub case: u32,
    /// The drawn error terms, in [`crate::sensors::terms::DRAWN_TERMS`] order.
    pub drawn: [f64; N_DRAWN],
    pub metrics: Metrics,
    pub acc_saturated: u32,
    pub laser_out_of_range: u32,
}

/// A study's runs: cases times draws, one sensor specification and chain.
#[derive(Debug, Clone)]
pub struct Batch {
    spec: SensorSpec,
    chain: Chain,
    draws: u64,
    seed: u64,
    /// Prescribed term values per draw (a sampling plan), instead of draws
    /// from the spec's distributions. With a plan every run of a case reads
    /// its noise from one stream, `(seed, case)` (common random numbers), so
    /// the output is a deterministic function of the planned terms, as
    /// Sobol estimators need.
    plan: Option<Vec<[f64; N_DRAWN]>>,
    /// Per case, what the kernel precomputes (the cases themselves are not
    /// kept: this holds all a run needs of them). Empty on the general path.
    prepared: Vec<Prepared>,
    /// The general path, for specs with datasheet terms
    /// ([`SensorSpec::needs_acquisition`]): per case, its time-domain
    /// acquisition and reference profile.
    general: Option<Vec<(Acquisition, Profile)>>,
    /// The general path's references prepared for the standard metrics,
    /// per case, when the batch computes them (the fused path keeps its
    /// own in each [`Prepared`]).
    standard: Option<Vec<StandardReference>>,
    /// The smoother's path: per case, what its runs are read from, its
    /// reference, and the smoother with its gains.
    smoothed: Option<Vec<Smoothed>>,
    cases: usize,
    /// The checks each run's device goes through before it is read (None:
    /// uncalibrated), without the bounce test (it sets no correction).
    calibration: Option<Calibration>,
}

/// Runs the smoother's path measures side by side (one AVX2 register pair
/// of lanes per matrix row).
pub const SMOOTHER_LANES: usize = 8;

/// One run's readings on the smoother's path.
struct SmoothedRead {
    sensors: Sensors,
    counts: (usize, usize),
    valid_share: f64,
    acceleration: Vec<f64>,
    laser: Vec<f64>,
    time: Vec<f64>,
    distance: Vec<f64>,
}

impl SmoothedRead {
    fn record(&self) -> Record<'_> {
        Record { acceleration: &self.acceleration, laser: &self.laser, pitch_rate: None, time: &self.time, distance: &self.distance }
    }
}

/// One case of the smoother's path.
#[derive(Debug, Clone)]
struct Smoothed {
    truth: SensorTruth,
    /// The time-domain acquisition of datasheet sensors (None: triggered).
    acquisition: Option<Acquisition>,
    reference: Profile,
    smoother: Smoother,
    /// The gains for the case's sampling: the truth's samples, or the
    /// first run's intervals. A run sampled otherwise (an encoder that
    /// triggers a different number of samples) gets gains of its own; one
    /// whose encoder only scales the distance shares these, which were made
    /// for a speed that much different.
    gains: Gains,
}

impl Batch {
    pub fn new(cases: Vec<Case>, spec: SensorSpec, chain: Chain, draws: u64, seed: u64) -> Result<Self> {
        if cases.is_empty() {
            return Err(invalid("cases", "a batch needs at least one case"));
        }
        if draws == 0 {
            return Err(invalid("draws", "must be at least 1"));
        }
        spec.validate()?;
        chain.validate()?;
        for (i, c) in cases.iter().enumerate() {
            let n = c.truth.specific_force.len();
            if c.truth.laser_distance.len() != n || c.truth.time.len() != n || c.truth.distance.len() != n {
                return Err(Error::Shape { name: format!("cases[{i}]"), reason: "truth arrays differ in length".into() });
            }
        }
        let n_cases = cases.len();
        if spec.needs_acquisition() {
            // Refused here rather than in every run: a record shorter than
            // the cut-off (on the truth's distance: the encoder's errors are
            // drawn per run) and a reference no correlation is defined on.
            let general = cases
                .into_iter()
                .map(|c| {
                    let d = &c.truth.distance;
                    if let (Some(first), Some(last)) = (d.first(), d.last()) {
                        chain.check_record(((last - first) / chain.dx).round() as usize + 1)?;
                    }
                    check_reference(&c.reference.elevation)?;
                    Ok((Acquisition::new(&c.truth, &spec, chain.dx)?, c.reference))
                })
                .collect::<Result<_>>()?;
            return Ok(Batch {
                spec,
                chain,
                draws,
                seed,
                plan: None,
                prepared: Vec::new(),
                general: Some(general),
                standard: None,
                smoothed: None,
                cases: n_cases,
                calibration: None,
            });
        }
        let key = (spec.encoder_scale_error(), 1.0);
        let prepared = cases
            .iter()
            .map(|c| Prepared::new(&c.truth, &c.reference.elevation, &chain, spec.acc_bandwidth_hz(), key))
            .collect::<Result<_>>()?;
        Ok(Batch {
            spec,
            chain,
            draws,
            seed,
            plan: None,
            prepared,
            general: None,
            standard: None,
            smoothed: None,
            cases: n_cases,
            calibration: None,
        })
    }

    /// A batch whose runs are measured by the model-based smoother
    /// ([`crate::chain::smoother`]), one per case, in place of the chain's
    /// steps 1 to 4 (the chain's steps 4 to 6 and metrics follow).
    pub fn new_smoothed(
        cases: Vec<Case>,
        smoothers: Vec<Smoother>,
        spec: SensorSpec,
        chain: Chain,
        draws: u64,
        seed: u64,
    ) -> Result<Self> {
        if smoothers.len() != cases.len() {
            return Err(Error::Shape {
                name: "smoothers".into(),
                reason: format!("expected one per case ({}), got {}", cases.len(), smoothers.len()),
            });
        }
        let mut batch = Batch::new(cases.clone(), spec, chain, draws, seed)?;
        let mut intervals = Intervals::default();
        let smoothed = cases
            .into_iter()
            .zip(smoothers)
            .map(|(c, smoother)| {
                let acquisition = match &batch.general {
                    Some(_) => Some(Acquisition::new(&c.truth, &batch.spec, batch.chain.dx)?),
                    None => None,
                };
                let gains = match &acquisition {
                    Some(a) => {
                        a.read(&batch.spec.draw(&mut run_rng(seed, 0)), &mut run_rng(seed, 0), &mut intervals, None)?;
                        smoother.gains(&intervals.time, &intervals.distance)?
                    }
                    None => smoother.gains(&c.truth.time, &c.truth.distance)?,
                };
                Ok(Smoothed { truth: c.truth, acquisition, reference: c.reference, smoother, gains })
            })
            .collect::<Result<Vec<_>>>()?;
        batch.prepared = Vec::new();
        batch.general = None;
        batch.smoothed = Some(smoothed);
        Ok(batch)
    }

    /// Calibrates every run's device with `calibration` before it is read:
    /// run `r`'s checks draw from `calibration_rng(seed, r)`, so its sensor
    /// and noise draws stay those of the uncalibrated batch. The bounce
    /// test is skipped (it sets no correction, and its sub-stream is its
    /// own, so the corrections are those `calibrate` gives with it).
    /// The first run's device is calibrated here, the bounce test with it,
    /// polling `stop`.
    pub fn with_calibration(mut self, calibration: Calibration, stop: Stop<'_>) -> Result<Self> {
        calibration.validate()?;
        // Refused here rather than in the first run: checks the spec's
        // sensors cannot take (a block outside the laser's range).
        calibration.calibrate(&self.spec.draw(&mut run_rng(self.seed, 0)), &mut calibration_rng(self.seed, 0), stop)?;
        self.calibration = Some(calibration.without_bounce());
        Ok(self)
    }

    /// Uses `plan` (one row of term values per draw, [`crate::sensors::terms::DRAWN_TERMS`]
    /// order) in place of random draws of the terms.
    pub fn with_plan(mut self, plan: Vec<[f64; N_DRAWN]>) -> Result<Self> {
        if plan.len() as u64 != self.draws {
            return Err(invalid("plan", format!("has {} rows, the batch has {} draws per case", plan.len(), self.draws)));
        }
        for (k, row) in plan.iter().enumerate() {
            check_drawn(row).map_err(|e| invalid("plan", format!("row {k}: {e}")))?;
        }
        self.plan = Some(plan);
        Ok(self)
    }

    /// Computes the standard metrics ([`crate::metrics::standards`]: the
    /// certification correlation and the IRI error, against each case's
    /// reference on the chain's grid) for every run, or (false, the
    /// default) leaves them NaN at no cost. Refuses a case whose reference
    /// is too short for the IRI's initialisation or the lag search.
    pub fn with_standard_metrics(mut self, on: bool) -> Result<Self> {
        let dx = self.chain.dx;
        let name = |i: usize| format!("standard_metrics: cases[{i}] reference");
        self.standard = None;
        if let Some(smoothed) = &self.smoothed {
            self.standard = on
                .then(|| smoothed.iter().enumerate().map(|(i, c)| StandardReference::new(&c.reference.elevation, dx, &name(i))).collect())
                .transpose()?;
        }
        if let Some(general) = &self.general {
            self.standard = on
                .then(|| general.iter().enumerate().map(|(i, (_, r))| StandardReference::new(&r.elevation, dx, &name(i))).collect())
                .transpose()?;
        }
        for (i, prep) in self.prepared.iter_mut().enumerate() {
            if on {
                prep.enable_standard_metrics(dx, &name(i))?;
            } else {
                prep.standard = None;
            }
        }
        Ok(self)
    }

    /// Whether the runs' standard metrics are computed.
    pub fn standard_metrics(&self) -> bool {
        self.standard.is_some() || self.prepared.first().is_some_and(|p| p.standard.is_some())
    }

    /// The metrics each run of this batch has, in column order.
    pub fn metrics(&self) -> impl Iterator<Item = &'static MetricInfo> {
        let standard = self.standard_metrics();
        METRICS.iter().filter(move |m| standard || !m.standard)
    }

    /// The random stream of run `run`: its own, or its case's under a plan.
    fn rng_of(&self, run: u64) -> rand_chacha::ChaCha8Rng {
        match self.plan {
            Some(_) => run_rng(self.seed, run / self.draws),
            None => run_rng(self.seed, run),
        }
    }

    /// The sensors of run `run`: drawn from its stream, or the plan's row;
    /// then calibrated, if the batch calibrates.
    fn sensors_of(&self, run: u64, rng: &mut rand_chacha::ChaCha8Rng, stop: Stop<'_>) -> Result<Sensors> {
        let drawn = self.spec.draw(rng);
        let device = match &self.plan {
            Some(plan) => drawn.with_drawn(&plan[(run % self.draws) as usize]),
            None => drawn,
        };
        match &self.calibration {
            Some(c) => Ok(c.calibrate(&device, &mut calibration_rng(self.seed, run), stop)?.sensors),
            None => Ok(device),
        }
    }

    pub fn n_runs(&self) -> u64 {
        self.cases as u64 * self.draws
    }

    fn case_of(&self, run: u64) -> Result<usize> {
        let case = (run / self.draws) as usize;
        if case >= self.cases {
            return Err(invalid("run", format!("{run} is beyond the batch's {} runs", self.n_runs())));
        }
        Ok(case)
    }

    fn result(run: u64, case: usize, sensors: &Sensors, counts: (usize, usize), metrics: Metrics) -> RunResult {
        RunResult {
            run,
            case: case as u32,
            drawn: sensors.drawn(),
            metrics: metrics.defined(),
            acc_saturated: counts.0 as u32,
            laser_out_of_range: counts.1 as u32,
        }
    }

    /// Run `run` on its own: bitwise the result it has inside any block.
    pub fn run_one(&self, run: u64) -> Result<RunResult> {
        Ok(self.run_block(run, 1, &mut Scratch::new(), Stop::never())?.remove(0))
    }

    /// Runs `first..first + count` (count <= LANES). Runs that share a case
    /// and an encoder (hence one sample grid) go through the kernel side by
    /// side; otherwise one by one. A lane's arithmetic never depends on the
    /// other lanes, so either way each run's result is the same, bit for bit.
    /// `stop` is polled before each run of the general path and within
    /// each run's calibration.
    fn run_block(&self, first: u64, count: usize, scratch: &mut Scratch<LANES>, stop: Stop<'_>) -> Result<Vec<RunResult>> {
        if let Some(smoothed) = &self.smoothed {
            return self.run_smoothed(smoothed, first, count, stop);
        }
        if let Some(general) = &self.general {
            let mut intervals = Intervals::default();
            return (first..first + count as u64)
                .map(|run| {
                    stop.check()?;
                    self.run_general(general, run, &mut intervals, stop)
                })
                .collect();
        }
        let case = self.case_of(first)?;
        let last_case = self.case_of(first + count as u64 - 1)?;
        let mut rngs: Vec<_> = (first..first + count as u64).map(|r| self.rng_of(r)).collect();
        let sensors: Vec<Sensors> =
            rngs.iter_mut().zip(first..).map(|(rng, run)| self.sensors_of(run, rng, stop)).collect::<Result<_>>()?;
        // Lanes share one sample grid: one encoder and distance correction.
        let key = sensors[0].distance_key();
        if count > 1 && (last_case != case || sensors.iter().any(|s| s.distance_key() != key)) {
            return (first..first + count as u64).map(|r| Ok(self.run_block(r, 1, scratch, stop)?.remove(0))).collect();
        }
        let prep = &self.prepared[case];
        let grid = prep.grid(key, self.chain.dx);
        // A run's distance key sets its record length (the prepared grid
        // was checked with the spec's fixed encoder).
        self.chain.check_record(grid.output_len(prep.len()))?;
        if count == 1 {
            // A run on its own (as runs with differing encoders go): one lane.
            let mut rng = [rngs.remove(0)];
            let [out] = run_lanes(prep, &self.chain, &[sensors[0]], &mut rng, &grid, &mut Scratch::new())?;
            return Ok(vec![Self::result(first, case, &sensors[0], out.1, out.0)]);
        }
        // Unused lanes repeat the last run; their results are dropped.
        let last = count - 1;
        let lanes: [Sensors; LANES] = std::array::from_fn(|k| sensors[k.min(last)]);
        let mut lane_rngs: [_; LANES] = std::array::from_fn(|k| rngs[k.min(last)].clone());
        let out = run_lanes(prep, &self.chain, &lanes, &mut lane_rngs, &grid, scratch)?;
        Ok((0..count).map(|k| Self::result(first + k as u64, case, &sensors[k], out[k].1, out[k].0)).collect())
    }

    /// Run `run` through the general path, on its own: its sensors drawn
    /// from its stream as on the fused path, read by the case's time-domain
    /// acquisition into `intervals` (reused), measured by the robust chain
    /// and compared with the case's reference; the validity share is that
    /// of the chain's mask.
    fn run_general(&self, general: &[(Acquisition, Profile)], run: u64, intervals: &mut Intervals, stop: Stop<'_>) -> Result<RunResult> {
        let case = self.case_of(run)?;
        let (acquisition, reference) = &general[case];
        let mut rng = self.rng_of(run);
        let sensors = self.sensors_of(run, &mut rng, stop)?;
        acquisition.read(&sensors, &mut rng, intervals, None)?;
        let (profile, valid) = self.chain.measure_intervals(intervals)?;
        let mut metrics = compare(&profile, reference)?;
        metrics.valid_share = valid.iter().filter(|&&v| v).count() as f64 / valid.len() as f64;
        if let Some(standard) = &self.standard {
            let mut one = [metrics];
            let mut elevation = profile.elevation;
            standard[case].add_metrics(elevation.as_chunks_mut::<1>().0, &mut one)?;
            metrics = one[0];
        }
        Ok(Self::result(run, case, &sensors, (intervals.acc_saturated, intervals.laser_out_of_range), metrics))
    }

    /// Run `run`'s readings on the smoother's path: its sensors drawn and
    /// read as on the single-run path (a datasheet laser's drop-outs filled).
    fn read_smoothed(&self, c: &Smoothed, run: u64, intervals: &mut Intervals, stop: Stop<'_>) -> Result<SmoothedRead> {
        let mut rng = self.rng_of(run);
        let sensors = self.sensors_of(run, &mut rng, stop)?;
        let Some(a) = &c.acquisition else {
            let r = read(&c.truth, &sensors, &mut rng);
            return Ok(SmoothedRead {
                sensors,
                counts: (r.acc_saturated, r.laser_out_of_range),
                valid_share: 1.0,
                acceleration: r.acceleration,
                laser: r.laser,
                time: r.time,
                distance: r.distance,
            });
        };
        a.read(&sensors, &mut rng, intervals, None)?;
        let iv = &*intervals;
        let valid = iv.valid.iter().filter(|&&v| v).count();
        let laser = if valid == iv.valid.len() { iv.laser.clone() } else { fill_invalid(&iv.laser, &iv.valid)? };
        Ok(SmoothedRead {
            sensors,
            counts: (iv.acc_saturated, iv.laser_out_of_range),
            valid_share: valid as f64 / iv.valid.len() as f64,
            acceleration: iv.acceleration.clone(),
            laser,
            time: iv.time.clone(),
            distance: iv.distance.clone(),
        })
    }

    /// Runs `first..first + count` of one case through the smoother: side
    /// by side in groups of [`SMOOTHER_LANES`] when their samples are the
    /// case's gains', else each with gains of its own. Either way a run's
    /// profile is bitwise the one it has alone.
    fn run_smoothed(&self, smoothed: &[Smoothed], first: u64, count: usize, stop: Stop<'_>) -> Result<Vec<RunResult>> {
        let case = self.case_of(first)?;
        if self.case_of(first + count as u64 - 1)? != case {
            return (first..first + count as u64).map(|r| Ok(self.run_smoothed(smoothed, r, 1, stop)?.remove(0))).collect();
        }
        let c = &smoothed[case];
        let mut intervals = Intervals::default();
        let reads = (first..first + count as u64)
            .map(|run| {
                stop.check()?;
                self.read_smoothed(c, run, &mut intervals, stop)
            })
            .collect::<Result<Vec<_>>>()?;
        let n = c.gains.samples();
        let mut profiles = Vec::with_capacity(count);
        for group in reads.chunks(SMOOTHER_LANES) {
            if group.len() > 1 && group.iter().all(|r| r.time.len() == n) {
                // Unused lanes repeat the group's last run; their profiles are dropped.
                let records = std::array::from_fn(|l| group[l.min(group.len() - 1)].record());
                let out: [Profile; SMOOTHER_LANES] = measure_lanes(&self.chain, &c.smoother, &c.gains, records)?;
                profiles.extend(out.into_iter().take(group.len()));
                continue;
            }
            for r in group {
                let own;
                let gains = if r.time.len() == n {
                    &c.gains
                } else {
                    own = c.smoother.gains(&r.time, &r.distance)?;
                    &own
                };
                let [p] = measure_lanes(&self.chain, &c.smoother, gains, [r.record()])?;
                profiles.push(p);
            }
        }
        reads
            .iter()
            .zip(profiles)
            .zip(first..)
            .map(|((r, profile), run)| {
                let mut metrics = compare(&profile, &c.reference)?;
                metrics.valid_share = r.valid_share;
                if let Some(standard) = &self.standard {
                    let mut one = [metrics];
                    let mut elevation = profile.elevation;
                    standard[case].add_metrics(elevation.as_chunks_mut::<1>().0, &mut one)?;
                    metrics = one[0];
                }
                Ok(Self::result(run, case, &r.sensors, r.counts, metrics))
            })
            .collect()
    }

    /// Runs `start..end` on `threads` threads (0: rayon's default), results
    /// in run order. `stop` is polled before every block of [`LANES`] runs
    /// (and within them, see [`Batch::run_block`]): once it is requested
    /// the call returns [`Error::Cancelled`] within about a block's time.
    pub fn run_range(&self, start: u64, end: u64, threads: usize, stop: Stop<'_>) -> Result<Vec<RunResult>> {
        if start > end || end > self.n_runs() {
            return Err(invalid("end", format!("run range {start}..{end} is not inside 0..{}", self.n_runs())));
        }
        // The results are the one allocation that grows with the range:
        // reserved fallibly, so a range too large for memory is refused.
        let mut out: Vec<RunResult> = Vec::new();
        usize::try_from(end - start).ok().filter(|&n| out.try_reserve_exact(n).is_ok()).ok_or_else(|| {
            invalid("end", format!("the results of runs {start}..{end} do not fit in memory; run the range in chunks"))
        })?;
        let pool = thread_pool(threads)?;
        let blocks: Vec<u64> = (start..end).step_by(LANES).collect();
        // An indexed parallel map collects in index order, whatever the split.
        let results: Vec<Vec<RunResult>> = pool.install(|| {
            blocks
                .into_par_iter()
                .map(|b| {
                    stop.check()?;
                    SCRATCH.with_borrow_mut(|scratch| self.run_block(b, LANES.min((end - b) as usize), scratch, stop))
                })
                .collect::<Result<_>>()
        })?;
        out.extend(results.into_iter().flatten());
        Ok(out)
    }
}

thread_local! {
    /// Each worker's buffers, kept from block to block and call to call (the
    /// pools' workers live on): growing them afresh for every split of every
    /// call cost page faults on megabytes of buffers.
    static SCRATCH: std::cell::RefCell<Scratch<LANES>> = std::cell::RefCell::new(Scratch::new());
}

/// The pool of `threads` workers (0: rayon's default), built once per
/// thread count and kept: a study calls the engine chunk after chunk, and
/// spawning fresh workers for every call left them idle while they started
/// and cold-cached the per-worker scratch buffers.
pub(crate) fn thread_pool(threads: usize) -> Result<std::sync::Arc<rayon::ThreadPool>> {
    use std::collections::HashMap;
    use std::sync::{Arc, Mutex, OnceLock};
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    let mut pools = POOLS.get_or_init(Default::default).lock().unwrap_or_else(|e| e.into_inner());
    if let Some(pool) = pools.get(&threads) {
        return Ok(pool.clone());
    }
    let pool = Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Error::Numerical(format!("thread pool: {e}")))?,
    );
    pools.insert(threads, pool.clone());
    Ok(pool)
}
