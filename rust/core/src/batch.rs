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

use crate::error::{invalid, Error, Result};
use crate::measure::{Chain, Profile};
use crate::sensors::{read, run_rng, SensorSpec, SensorTruth};

/// One simulated run the sensors are drawn over: what the sensors see, and
/// the reference profile (the true road through the same chain).
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub truth: SensorTruth,
    pub reference: Profile,
}

/// Per-run metrics of measured against reference, SI units (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    pub rms_error: f64,
    pub max_error: f64,
    /// Pearson correlation, as a fraction.
    pub correlation: f64,
    pub reference_rms: f64,
}

/// The outcome of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunResult {
    pub run: u64,
    pub case: u32,
    /// The drawn error terms, in [`crate::sensors::DRAWN_TERMS`] order.
    pub drawn: [f64; 6],
    pub metrics: Metrics,
    pub acc_saturated: u32,
    pub laser_out_of_range: u32,
}

/// Metrics over the samples two profiles on one grid share.
pub fn compare(measured: &Profile, reference: &Profile) -> Metrics {
    let n = measured.elevation.len().min(reference.elevation.len());
    let (m, r) = (&measured.elevation[..n], &reference.elevation[..n]);
    let nf = n as f64;
    let (mean_m, mean_r) = (m.iter().sum::<f64>() / nf, r.iter().sum::<f64>() / nf);
    let (mut se, mut max, mut smm, mut srr, mut smr, mut sr2) = (0.0, 0.0f64, 0.0, 0.0, 0.0, 0.0);
    for (a, b) in m.iter().zip(r) {
        let e = a - b;
        se += e * e;
        max = max.max(e.abs());
        let (da, db) = (a - mean_m, b - mean_r);
        smm += da * da;
        srr += db * db;
        smr += da * db;
        sr2 += b * b;
    }
    Metrics {
        rms_error: (se / nf).sqrt(),
        max_error: max,
        correlation: smr / (smm * srr).sqrt(),
        reference_rms: (sr2 / nf).sqrt(),
    }
}

/// A study's runs: cases times draws, one sensor specification and chain.
#[derive(Debug, Clone)]
pub struct Batch {
    cases: Vec<Case>,
    spec: SensorSpec,
    chain: Chain,
    draws: u64,
    seed: u64,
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
        Ok(Batch { cases, spec, chain, draws, seed })
    }

    pub fn n_runs(&self) -> u64 {
        self.cases.len() as u64 * self.draws
    }

    /// Run `run` from scratch.
    pub fn run_one(&self, run: u64) -> Result<RunResult> {
        let case = (run / self.draws) as usize;
        let c = self.cases.get(case).ok_or_else(|| invalid("run", format!("{run} is beyond the batch's {} runs", self.n_runs())))?;
        let mut rng = run_rng(self.seed, run);
        let sensors = self.spec.draw(&mut rng);
        let r = read(&c.truth, &sensors, &mut rng);
        let measured = self.chain.measure(&r)?;
        Ok(RunResult {
            run,
            case: case as u32,
            drawn: sensors.drawn(),
            metrics: compare(&measured, &c.reference),
            acc_saturated: r.acc_saturated as u32,
            laser_out_of_range: r.laser_out_of_range as u32,
        })
    }

    /// Runs `start..end` on `threads` threads (0: rayon's default), results
    /// in run order.
    pub fn run_range(&self, start: u64, end: u64, threads: usize) -> Result<Vec<RunResult>> {
        if start > end || end > self.n_runs() {
            return Err(invalid("end", format!("run range {start}..{end} is not inside 0..{}", self.n_runs())));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Error::Numerical(format!("thread pool: {e}")))?;
        // An indexed parallel map collects in index order, whatever the split.
        pool.install(|| (start..end).into_par_iter().map(|r| self.run_one(r)).collect())
    }
}
