//! Calibration as operators do it: the checks of
//! AASHTO R 57 ("Operating Inertial Profiling Systems") and the
//! accelerometer's +/-1 g flip, simulated on one device (one draw of the
//! sensor terms), each giving estimates with their predicted standard
//! uncertainty; the estimates become the device's [`Corrections`], which
//! every reading path applies after the sensor.
//!
//! Sources and what could not be verified. AASHTO R 57 describes a block
//! check of the height sensors (blocks of known heights under the laser), a
//! bounce test (the body bounced on the spot while the system records at a
//! simulated speed; the IRI of the result must stay under a limit) and a
//! distance check over a known length (summary of the standard,
//! standards.globalspec.com/std/1276778/aashto-r-57; NJDOT R-1 refers
//! operators to it). The figures of the standard itself (block heights,
//! block tolerance, bounce limit, distance tolerance) were NOT verified
//! here: the defaults below are the values commonly quoted, each marked.
//! Type-B uncertainties follow the GUM (JCGM 100:2008, 4.3.7): a tolerance
//! `+-a` is a rectangular distribution of standard deviation `a / sqrt(3)`.
//!
//! Randomness: [`Calibration::calibrate`] takes four sub-generators from
//! its stream, one per check, always all four and in a fixed order, so a
//! check's draws never depend on which other checks are configured.
//! [`BounceCheck::test`] and [`BlockCheck::test`] run one check alone from
//! its stream of `calibration_rng(seed, run)`, so a standalone test and a
//! calibration of the same device and `(seed, run)` draw alike.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::chain::filter::detrend;
use crate::chain::measure::raw_profile;
use crate::check;
use crate::error::{invalid, Error, Result};
use crate::stop::Stop;
use crate::metrics::iri::{iri, Golden};
use crate::sensors::terms::{Accelerometer, Corrections, Laser, Sensors};
use crate::sensors::reading::{acc_output, read};
use crate::sensors::truth::SensorTruth;
use crate::streams::{calibration_rng, check_streams};
use crate::vehicle::model::GRAVITY;

/// 1 inch, m.
const INCH: f64 = 0.0254;

/// Largest block tolerance, as a fraction of the smallest step between the
/// block check's positions (our choice). A least-squares scale needs each
/// position to be known well within the steps it is read across: at a
/// tenth of the smallest step, the default positions give a scale of
/// standard uncertainty below 1 % from the tolerance alone (GUM type B,
/// `a / sqrt(3)` over the spread of the positions), about the scale error
/// the check is there to remove; beyond it the fit corrects the laser by
/// the blocks' error, not the laser's.
pub const MAX_BLOCK_TOLERANCE_OF_STEP: f64 = 0.1;
/// Largest distance-check tolerance, as a fraction of the surveyed length
/// (our choice): at 1 % the correction's standard uncertainty is already
/// 0.58 % (`a / sqrt(3)`), coarser than the scale errors of the encoders
/// modelled (the paper's is exact; a tyre's rolling radius changes by
/// tenths of a percent with load and pressure: not verified here).
pub const MAX_ENCODER_TOLERANCE_OF_DISTANCE: f64 = 0.01;
/// Largest bounce amplitude, m (our choice): a body bounced on the spot
/// (by hand or a shaker) moves some centimetres about its static height;
/// 0.1 m is of the order of a car's whole suspension travel, beyond which
/// the bounce would lift the wheels and is not what the test describes.
pub const MAX_BOUNCE_AMPLITUDE_M: f64 = 0.1;
/// 528 ft, m (exactly; written out so that it prints as 160.9344).
const FEET_528: f64 = 160.9344;

/// The laser block check: the laser over a base plate at its standoff,
/// then over blocks of known heights on it; each position read
/// `readings` times and averaged; a least-squares line of the mean
/// readings against the nominal distances (standoff less block height)
/// gives the scale (slope) and offset (intercept).
#[derive(Debug, Clone, PartialEq)]
pub struct BlockCheck {
    /// Nominal heights of the positions read, m (0: the base plate).
    pub heights_m: Vec<f64>,
    /// Each block's true height lies within +- this of nominal, m
    /// (rectangular).
    pub tolerance_m: f64,
    /// Readings averaged per position.
    pub readings: usize,
}

impl Default for BlockCheck {
    /// The base plate and blocks of 0.25, 0.5, 1 and 2 in (the set commonly
    /// quoted for R 57: not verified), heights known to +-0.001 in (our
    /// choice: gauge-block class tolerances are finer), 100 readings each
    /// (our choice).
    fn default() -> Self {
        BlockCheck { heights_m: vec![0.0, 0.25 * INCH, 0.5 * INCH, INCH, 2.0 * INCH], tolerance_m: 0.001 * INCH, readings: 100 }
    }
}

/// One position of the block test: the mean and the sample standard
/// deviation of its readings, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockReading {
    pub mean_m: f64,
    pub sd_m: f64,
}

/// The accelerometer flip: the sensor read `samples` times at rest with
/// its sensitive axis up (+1 g) and as many times upside down (-1 g); the
/// half difference of the means over g is the scale, their mean the bias.
///
/// At rest the sensor's only noise is its white noise: for the paper's
/// accelerometer (a per-sample `noise_sd`, 0.1 % of full scale) each
/// sample carries `N(0, noise_sd)`, as a triggered sample does on the road;
/// with a datasheet density it is [`crate::sensors::reading::white_sd`] of the run's sample rate or
/// bandwidth. Misalignment (the flip aligns the sensor's own axis with
/// gravity), the bias process and drift (below the white noise over a check
/// of seconds: not verified) and the level error of the flip surface
/// (second order: 1 mrad gives 5e-7) are not modelled; the nonlinearity
/// adds `k2 g^2` to both positions and so goes into the bias.
#[derive(Debug, Clone, PartialEq)]
pub struct FlipCheck {
    /// Samples averaged per orientation.
    pub samples: usize,
}

impl Default for FlipCheck {
    /// 200 samples per orientation (our choice).
    fn default() -> Self {
        FlipCheck { samples: 200 }
    }
}

/// The distance check: the profiler driven over a surveyed length; the
/// distance it reports over the known one is the encoder's scale.
/// Speed-dependent terms (radius growth, slip) are not seen at the check's
/// steady low speed and stay uncorrected.
#[derive(Debug, Clone, PartialEq)]
pub struct EncoderCheck {
    /// The surveyed length, m.
    pub distance_m: f64,
    /// The true length lies within +- this of it, m (rectangular; it
    /// includes the operator's start and stop on the marks).
    pub tolerance_m: f64,
}

impl Default for EncoderCheck {
    /// 528 ft (161 m), the length commonly quoted for R 57's distance check
    /// (not verified), known to +-0.01 m (our choice: a taped length with
    /// the start and stop triggered on its marks). The tolerance matters: on
    /// the paper's exact encoder a +-0.05 m check leaves a distance scale
    /// error of sd 1.8e-4, which misregisters a 25 m profile by about 1 % of
    /// its RMS (measured; docs/model.md, "Calibration").
    fn default() -> Self {
        EncoderCheck { distance_m: FEET_528, tolerance_m: 0.01 }
    }
}

/// The bounce test: the body bounced on the spot, `z(t) = a (1 - cos(2 pi
/// f t))` (starting at rest), while the system records at a simulated speed
/// (distance `v t`, no encoder); both sensors read through the device's
/// corrections; the raw profile (double-integrated acceleration less the
/// laser) detrended by a quadratic in time gives an IRI, which passes when
/// at most `limit_m_per_km`. A perfect device reads a flat road (IRI near
/// 0); a residual scale mismatch `e_acc - e_laser` leaves a sinusoid of
/// amplitude `|e_acc - e_laser| a` and wavelength `v / f`. The sensors are
/// read with the paper model ([`crate::sensors::reading::read`]): datasheet terms do
/// not enter the test.
#[derive(Debug, Clone, PartialEq)]
pub struct BounceCheck {
    /// Simulated speed, km/h.
    pub speed_kmh: f64,
    /// Bounce amplitude `a`, m, and frequency `f`, Hz.
    pub amplitude_m: f64,
    pub frequency_hz: f64,
    /// Simulated length recorded, m, and its sample interval, m.
    pub length_m: f64,
    pub dx_m: f64,
    /// Pass limit on the IRI, m/km.
    pub limit_m_per_km: f64,
}

impl Default for BounceCheck {
    /// 80 km/h, 10 mm at 1.5 Hz (a light vehicle's body mode; our choice),
    /// 161 m at 50 mm, limit 0.126 m/km (8 in/mi, the figure commonly
    /// quoted for R 57's bounce test: not verified).
    fn default() -> Self {
        BounceCheck {
            speed_kmh: 80.0,
            amplitude_m: 0.01,
            frequency_hz: 1.5,
            length_m: FEET_528,
            dx_m: 0.05,
            limit_m_per_km: 8.0 * INCH / 1.609344,
        }
    }
}

/// The checks an operator runs on a device (None: not run; its
/// correction stays the identity).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Calibration {
    pub laser: Option<BlockCheck>,
    pub accelerometer: Option<FlipCheck>,
    pub encoder: Option<EncoderCheck>,
    pub bounce: Option<BounceCheck>,
}

/// A calibrated device and what the checks found.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibrated {
    pub sensors: Sensors,
    pub report: CalibrationReport,
}

/// The checks' estimates and their predicted standard uncertainties. Scales
/// are scale-factor errors (fractions, as the sensors' `scale_error`);
/// estimates and uncertainties are 0 for a check not run, and
/// `bounce_passed` true with IRI 0 when the bounce test was not run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CalibrationReport {
    /// Laser scale error (1) and offset at zero distance (m).
    pub laser_scale: f64,
    pub laser_scale_sd: f64,
    pub laser_offset: f64,
    pub laser_offset_sd: f64,
    /// Accelerometer scale error (1) and bias (m/s^2).
    pub acc_scale: f64,
    pub acc_scale_sd: f64,
    pub acc_bias: f64,
    pub acc_bias_sd: f64,
    /// Encoder scale error (1).
    pub encoder_scale: f64,
    pub encoder_scale_sd: f64,
    /// The bounce test's IRI (m/km) and verdict.
    pub bounce_iri_m_per_km: f64,
    pub bounce_passed: bool,
}

/// A numeric field of [`CalibrationReport`]: its name (as the bindings'
/// tables and columns call it) and getter.
pub type ReportField = (&'static str, fn(&CalibrationReport) -> f64);

/// Every numeric field of [`CalibrationReport`], in declaration order
/// (`bounce_passed` is the one flag): the one list the bindings derive
/// their names from.
pub const REPORT_FIELDS: [ReportField; 11] = [
    ("laser_scale", |r| r.laser_scale),
    ("laser_scale_sd", |r| r.laser_scale_sd),
    ("laser_offset", |r| r.laser_offset),
    ("laser_offset_sd", |r| r.laser_offset_sd),
    ("acc_scale", |r| r.acc_scale),
    ("acc_scale_sd", |r| r.acc_scale_sd),
    ("acc_bias", |r| r.acc_bias),
    ("acc_bias_sd", |r| r.acc_bias_sd),
    ("encoder_scale", |r| r.encoder_scale),
    ("encoder_scale_sd", |r| r.encoder_scale_sd),
    ("bounce_iri_m_per_km", |r| r.bounce_iri_m_per_km),
];

/// Mean of `n` values of `f`, summed in order, polling `stop`.
fn mean_of(n: usize, stop: Stop<'_>, f: impl FnMut() -> f64) -> Result<f64> {
    Ok(stop.sum(n, f)? / n as f64)
}

/// The most samples (or readings) a check averages per position: what a
/// static check records in a day at 40 kHz, the fastest sample rate of the
/// parts in `rpms.sensors.datasheets` (a laser's; our choice of a bound,
/// far beyond any operator's check). It keeps a flip to under a minute of
/// computing per device (measured: about 7 ns a sample, two orientations)
/// where a typing slip of a few zeros would otherwise run for days.
pub const MAX_CHECK_SAMPLES: usize = 40_000 * 86_400;

fn check_samples(name: &str, n: usize) -> Result<()> {
    if n > MAX_CHECK_SAMPLES {
        return Err(invalid(
            name,
            format!(
                "{n} is more than a static check records in a day at 40 kHz; use at most {MAX_CHECK_SAMPLES} \
                 (a few hundred already average the noise down tenfold)"
            ),
        ));
    }
    Ok(())
}

/// Variance of the mean of `n` readings with white noise `sd` and a
/// quantisation step `step`: the step adds `step^2 / 12` per reading, which
/// averages out when noise dithers it and stays whole without noise (an
/// approximation in between).
fn mean_variance(sd: f64, step: f64, n: usize) -> f64 {
    let q = step * step / 12.0;
    if sd > 0.0 {
        (sd * sd + q) / n as f64
    } else {
        q
    }
}

impl BlockCheck {
    /// Errors name the `[calibration.laser]` key.
    pub fn validate(&self) -> Result<()> {
        const HEIGHTS: &str = "calibration.laser.heights_m";
        if self.heights_m.is_empty() {
            return Err(invalid(HEIGHTS, "needs at least two positions (no blocks given)"));
        }
        for &h in &self.heights_m {
            check::non_negative(HEIGHTS, h)?;
        }
        let first = self.heights_m[0];
        if self.heights_m.iter().all(|&h| h == first) {
            return Err(invalid(HEIGHTS, "needs at least two different heights to fit a scale"));
        }
        check::non_negative("calibration.laser.tolerance_m", self.tolerance_m)?;
        let mut sorted = self.heights_m.clone();
        sorted.sort_by(f64::total_cmp);
        let step = sorted.windows(2).map(|w| w[1] - w[0]).filter(|&d| d > 0.0).fold(f64::INFINITY, f64::min);
        if self.tolerance_m > MAX_BLOCK_TOLERANCE_OF_STEP * step {
            return Err(invalid(
                "calibration.laser.tolerance_m",
                format!(
                    "{} m is more than {} % of the smallest step between the positions ({step} m): blocks known no \
                     better cannot set the laser's scale; give the blocks' tolerance in m (0.001 in is 2.54e-5 m)",
                    self.tolerance_m,
                    100.0 * MAX_BLOCK_TOLERANCE_OF_STEP
                ),
            ));
        }
        check::at_least_one("calibration.laser.readings", self.readings)
    }

    /// The laser's readings on each position, as the check takes them
    /// (the device as given, its corrections not applied): per position of
    /// [`BlockCheck::heights_m`], the mean and the sample standard deviation
    /// (NaN for a single reading) of its `readings` readings, m. Each
    /// block's true height is drawn within its tolerance, then its readings'
    /// noise, position by position, from `rng`.
    pub fn readings(&self, s: &Sensors, rng: &mut ChaCha8Rng, stop: Stop<'_>) -> Result<Vec<BlockReading>> {
        check_samples("laser.readings", self.readings)?;
        let las = &s.laser;
        let d0 = las.standoff;
        if let Some(bad) = self.heights_m.iter().map(|h| d0 - h).find(|d| !(las.range_min..=las.range_max).contains(d)) {
            return Err(invalid(
                "calibration.laser.heights_m",
                format!("a block puts the surface at {bad} m, outside the laser's range [{}, {}] m", las.range_min, las.range_max),
            ));
        }
        let tol = self.tolerance_m;
        let n = self.readings;
        self.heights_m
            .iter()
            .map(|h| {
                let truth = (d0 - h) - tol * (2.0 * rng.random::<f64>() - 1.0);
                // Two passes over the same draws (the second from a copy of
                // the stream), so no reading is stored however many are
                // taken: the mean, summed in draw order (the block check
                // fits exactly these means, so a block test and a
                // calibration agree bit for bit), then the squares about it.
                let mut again = rng.clone();
                let reading = |r: &mut ChaCha8Rng| las.read(truth, las.noise_sd * r.sample::<f64, _>(StandardNormal)).0;
                let mean = mean_of(n, stop, || reading(rng))?;
                let ss = stop.sum(n, || {
                    let v = reading(&mut again);
                    (v - mean) * (v - mean)
                })?;
                let sd = if n > 1 { (ss / (n - 1) as f64).sqrt() } else { f64::NAN };
                Ok(BlockReading { mean_m: mean, sd_m: sd })
            })
            .collect()
    }

    /// The standalone block test of the device drawn for `(seed, run)`: its
    /// readings ([`BlockCheck::readings`]) from the block check's stream of
    /// `calibration_rng(seed, run)`, the very draws
    /// [`Calibration::calibrate`] with the same `(seed, run)` takes.
    pub fn test(&self, s: &Sensors, seed: u64, run: u64, stop: Stop<'_>) -> Result<Vec<BlockReading>> {
        self.validate()?;
        let [mut rng, ..] = check_streams(&mut calibration_rng(seed, run));
        self.readings(s, &mut rng, stop)
    }

    /// Scale error, its sd, offset, its sd, and the corrections' laser
    /// offset and gain.
    fn run(&self, s: &Sensors, rng: &mut ChaCha8Rng, stop: Stop<'_>) -> Result<[f64; 6]> {
        let las = &s.laser;
        let x: Vec<f64> = self.heights_m.iter().map(|h| las.standoff - h).collect();
        let y: Vec<f64> = self.readings(s, rng, stop)?.iter().map(|r| r.mean_m).collect();
        let tol = self.tolerance_m;
        let k = x.len() as f64;
        let (mx, my) = (x.iter().sum::<f64>() / k, y.iter().sum::<f64>() / k);
        let sxx: f64 = x.iter().map(|v| (v - mx) * (v - mx)).sum();
        let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
        let slope = sxy / sxx;
        if !(slope > 0.0 && slope.is_finite()) {
            return Err(invalid(
                "calibration.laser",
                format!("the block check fitted a laser scale of {slope}: its readings' noise hides the blocks; use more readings or taller blocks"),
            ));
        }
        let intercept = my - slope * mx;
        // Per position: the block's height error read through the slope,
        // and the mean reading's noise.
        let v = slope * slope * tol * tol / 3.0 + mean_variance(las.noise_sd, las.resolution, self.readings);
        let slope_sd = (v / sxx).sqrt();
        let intercept_sd = (v * (1.0 / k + mx * mx / sxx)).sqrt();
        Ok([slope - 1.0, slope_sd, intercept, intercept_sd, intercept, 1.0 / slope])
    }
}

/// The accelerometer's static reading of specific force `f` with white
/// noise `e`, before any correction, as the time-domain acquisition reads
/// a sample (`(1 + scale_error) f + nonlinearity f^2 + bias + e`, then its
/// output stage), without tilt. The sum is in this order, not the
/// acquisition's (which adds the bias to the noise first), so the checks'
/// draws keep their bits.
fn acc_static(acc: &Accelerometer, f: f64, e: f64, step: f64) -> f64 {
    let a = acc.gain() * f + acc.nonlinearity * f * f + acc.bias + e;
    acc_output::<true>(a, acc.full_scale, step).0
}

impl FlipCheck {
    /// Errors name the `[calibration.accelerometer]` key.
    pub fn validate(&self) -> Result<()> {
        check::at_least_one("calibration.accelerometer.samples", self.samples)
    }

    /// Scale error, its sd, bias, its sd, and the corrections' offset and
    /// gain.
    fn run(&self, s: &Sensors, rng: &mut ChaCha8Rng, stop: Stop<'_>) -> Result<[f64; 6]> {
        let acc = &s.accelerometer;
        let peak = acc.gain().abs() * GRAVITY + acc.nonlinearity.abs() * GRAVITY * GRAVITY + acc.bias.abs();
        if peak >= acc.full_scale {
            return Err(invalid(
                "calibration.accelerometer",
                format!("a +/-1 g flip reads up to {peak} m/s^2 and saturates this +/-{} m/s^2 part", acc.full_scale),
            ));
        }
        let sd = acc.white_sd();
        let step = acc.step();
        let mut read = |f: f64| mean_of(self.samples, stop, || acc_static(acc, f, sd * rng.sample::<f64, _>(StandardNormal), step));
        let (up, down) = (read(GRAVITY)?, read(-GRAVITY)?);
        let gain = (up - down) / (2.0 * GRAVITY);
        let bias = 0.5 * (up + down);
        let v = mean_variance(sd, step, self.samples);
        let (gain_sd, bias_sd) = ((2.0 * v).sqrt() / (2.0 * GRAVITY), (2.0 * v).sqrt() / 2.0);
        Ok([gain - 1.0, gain_sd, bias, bias_sd, bias, 1.0 / gain])
    }
}

impl EncoderCheck {
    /// Errors name the `[calibration.encoder]` key.
    pub fn validate(&self) -> Result<()> {
        check::positive("calibration.encoder.distance_m", self.distance_m)?;
        check::non_negative("calibration.encoder.tolerance_m", self.tolerance_m)?;
        let most = MAX_ENCODER_TOLERANCE_OF_DISTANCE * self.distance_m;
        if self.tolerance_m > most {
            return Err(invalid(
                "calibration.encoder.tolerance_m",
                format!(
                    "{} m is more than {} % of the distance {} m (at most {most} m): the check could not set the \
                     encoder's scale",
                    self.tolerance_m,
                    100.0 * MAX_ENCODER_TOLERANCE_OF_DISTANCE,
                    self.distance_m
                ),
            ));
        }
        Ok(())
    }

    /// Scale error, its sd, and the correction's distance gain.
    fn run(&self, s: &Sensors, rng: &mut ChaCha8Rng) -> Result<[f64; 3]> {
        let e = &s.encoder;
        let (l, tol) = (self.distance_m, self.tolerance_m);
        let truth = l + tol * (2.0 * rng.random::<f64>() - 1.0);
        let mut reported = (1.0 + e.scale_error) * truth;
        // Whole pulses between the start and stop marks, from a random
        // phase: unbiased; its variance f (1 - f) p^2 (f where the length
        // ends within a pulse) averages p^2 / 6 over f, the figure used.
        let pulse = e.pulse_m();
        if pulse > 0.0 {
            reported = pulse * (reported / pulse + rng.random::<f64>()).floor();
        }
        let gain = reported / l;
        let sd = (gain * gain * tol * tol / 3.0 + pulse * pulse / 6.0).sqrt() / l;
        Ok([gain - 1.0, sd, 1.0 / gain])
    }
}

impl BounceCheck {
    /// Errors name the `[calibration.bounce]` key.
    pub fn validate(&self) -> Result<()> {
        check::positive("calibration.bounce.speed_kmh", self.speed_kmh)?;
        check::non_negative("calibration.bounce.amplitude_m", self.amplitude_m)?;
        if self.amplitude_m > MAX_BOUNCE_AMPLITUDE_M {
            return Err(invalid(
                "calibration.bounce.amplitude_m",
                format!("{} m is beyond a bounce on the spot (at most {MAX_BOUNCE_AMPLITUDE_M} m); amplitudes are in m", self.amplitude_m),
            ));
        }
        check::positive("calibration.bounce.frequency_hz", self.frequency_hz)?;
        check::positive("calibration.bounce.dx_m", self.dx_m)?;
        check::positive("calibration.bounce.length_m", self.length_m)?;
        check::non_negative("calibration.bounce.limit_m_per_km", self.limit_m_per_km)?;
        // Two samples per bounce cycle at least (Nyquist), else the record aliases the bounce.
        let wavelength = self.speed_kmh / 3.6 / self.frequency_hz;
        if wavelength < 2.0 * self.dx_m {
            return Err(invalid(
                "calibration.bounce.frequency_hz",
                format!(
                    "{} Hz at {} km/h is a bounce every {wavelength} m, under two samples of dx_m = {} m: the record would alias it",
                    self.frequency_hz, self.speed_kmh, self.dx_m
                ),
            ));
        }
        // The record is scored by its IRI, which needs its initialisation length.
        let samples = (self.length_m / self.dx_m).floor() as usize + 1;
        Golden::new(self.dx_m)?.check_len(samples).map_err(|e| {
            let reason = match e {
                Error::Shape { reason, .. } => reason,
                other => other.to_string(),
            };
            invalid("calibration.bounce.length_m", format!("{} m is too short for the bounce's IRI: {reason}", self.length_m))
        })
    }

    /// Refuses a bounce that takes `laser` out of its measuring range: the
    /// body rises up to `2 a` from the standoff, so the laser reads from its
    /// standoff to `standoff + 2 a`, all of which must be in range, or the
    /// test would score the clipping, not the device.
    pub fn fits(&self, laser: &Laser) -> Result<()> {
        let far = laser.standoff + 2.0 * self.amplitude_m;
        if laser.standoff < laser.range_min || far > laser.range_max {
            return Err(invalid(
                "calibration.bounce.amplitude_m",
                format!(
                    "{} m takes the laser from {} to {far} m, outside its range [{}, {}] m: bounce it less",
                    self.amplitude_m, laser.standoff, laser.range_min, laser.range_max
                ),
            ));
        }
        Ok(())
    }

    /// Samples of the record: `length_m / dx_m`, rounded down, plus one.
    pub fn samples(&self) -> f64 {
        (self.length_m / self.dx_m).floor() + 1.0
    }

    /// What the device records of the bounce: specific force and laser
    /// distance at the samples, on a standing vehicle. Its arrays are
    /// reserved fallibly: a record larger than memory is refused, naming
    /// `bounce.length_m`, rather than aborting.
    pub fn truth(&self, standoff: f64) -> Result<SensorTruth> {
        let v = self.speed_kmh / 3.6;
        let n = self.samples();
        let w = 2.0 * std::f64::consts::PI * self.frequency_hz;
        let a = self.amplitude_m;
        let array = |f: &dyn Fn(f64) -> f64| -> Result<Vec<f64>> {
            let mut out = Vec::new();
            usize::try_from(n as u64)
                .ok()
                .filter(|&n| out.try_reserve_exact(n).is_ok())
                .ok_or_else(|| {
                    invalid("bounce.length_m", format!("a record of {n} samples of {} m does not fit in memory; shorten it", self.dx_m))
                })?;
            out.extend((0..n as usize).map(|k| f(k as f64 * self.dx_m)));
            Ok(out)
        };
        Ok(SensorTruth {
            // (w * (x / v)): the time first, as the record's clock has it.
            specific_force: array(&|x| GRAVITY + a * w * w * (w * (x / v)).cos())?,
            laser_distance: array(&|x| standoff + a * (1.0 - (w * (x / v)).cos()))?,
            time: array(&|x| x / v)?,
            distance: array(&|x| x)?,
            ..SensorTruth::default()
        })
    }

    /// The device's record of the bounce and its verdict, the noise of
    /// both sensors from `rng`. The device is read as given, through its
    /// corrections.
    /// `stop` is polled between the record's stages (each one pass over
    /// the record).
    pub fn record(&self, s: &Sensors, rng: &mut ChaCha8Rng, stop: Stop<'_>) -> Result<BounceRecord> {
        self.fits(&s.laser)?;
        stop.check()?;
        let truth = self.truth(s.laser.standoff)?;
        stop.check()?;
        let r = read(&truth, s, rng);
        stop.check()?;
        let raw = raw_profile(GRAVITY, &r.acceleration, &r.laser, &truth.time)?;
        drop(r);
        stop.check()?;
        let flat = detrend(&raw, &truth.time, 2)?;
        stop.check()?;
        let iri_m_per_km = iri(&flat, self.dx_m, None)?.total;
        let (lo, hi) = truth.laser_distance.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &h| (lo.min(h), hi.max(h)));
        Ok(BounceRecord {
            distance_m: truth.distance,
            elevation_m: flat,
            body_motion_m: hi - lo,
            iri_m_per_km,
            passed: iri_m_per_km <= self.limit_m_per_km,
        })
    }

    /// The standalone bounce test of the device drawn for `(seed, run)`,
    /// with identity corrections (as [`Calibration::calibrate`] with the
    /// bounce test alone reads it): its noise from the bounce test's stream
    /// of `calibration_rng(seed, run)`, so the IRI is that calibration's
    /// `bounce_iri_m_per_km`, bit for bit.
    pub fn test(&self, s: &Sensors, seed: u64, run: u64, stop: Stop<'_>) -> Result<BounceRecord> {
        self.validate()?;
        let [.., mut rng] = check_streams(&mut calibration_rng(seed, run));
        self.record(&Sensors { corrections: Corrections::default(), ..*s }, &mut rng, stop)
    }
}

/// What the bounce test recorded ([`BounceCheck::record`]).
#[derive(Debug, Clone, PartialEq)]
pub struct BounceRecord {
    /// The measured profile, detrended (it should be flat): distance
    /// (`v t`) and elevation, m.
    pub distance_m: Vec<f64>,
    pub elevation_m: Vec<f64>,
    /// Peak-to-peak motion of the sensor point over the record, m.
    pub body_motion_m: f64,
    /// The measured profile's IRI, m/km, and whether it is at most the
    /// check's limit.
    pub iri_m_per_km: f64,
    pub passed: bool,
}

impl Calibration {
    pub fn validate(&self) -> Result<()> {
        if let Some(c) = &self.laser {
            c.validate()?;
        }
        if let Some(c) = &self.accelerometer {
            c.validate()?;
        }
        if let Some(c) = &self.encoder {
            c.validate()?;
        }
        if let Some(c) = &self.bounce {
            c.validate()?;
        }
        Ok(())
    }

    /// Refuses checks that would run for days: more samples or readings
    /// per position than [`MAX_CHECK_SAMPLES`], naming the field. Every
    /// path that runs a check calls it before it starts.
    pub fn check_sizes(&self) -> Result<()> {
        if let Some(c) = &self.laser {
            check_samples("laser.readings", c.readings)?;
        }
        if let Some(c) = &self.accelerometer {
            check_samples("accelerometer.samples", c.samples)?;
        }
        Ok(())
    }

    /// Every check at its default: what an operator following R 57 and a
    /// flip calibration runs.
    pub fn operator() -> Self {
        Calibration {
            laser: Some(BlockCheck::default()),
            accelerometer: Some(FlipCheck::default()),
            encoder: Some(EncoderCheck::default()),
            bounce: Some(BounceCheck::default()),
        }
    }

    /// These checks without the bounce test, which sets no correction:
    /// [`Calibration::calibrate`] gives the same corrections either way.
    pub fn without_bounce(&self) -> Self {
        Calibration { bounce: None, ..self.clone() }
    }

    /// Runs the configured checks on `sensors` (the device as drawn; any
    /// corrections it holds are replaced) with the check noise from `rng`,
    /// and returns the device with its corrections set plus the report. The
    /// bounce test runs last, on the corrected device. `stop` is polled
    /// within the checks' long loops.
    pub fn calibrate(&self, sensors: &Sensors, rng: &mut ChaCha8Rng, stop: Stop<'_>) -> Result<Calibrated> {
        self.validate()?;
        self.check_sizes()?;
        let mut streams = check_streams(rng);
        let [laser_rng, acc_rng, encoder_rng, bounce_rng] = &mut streams;
        let mut device = Sensors { corrections: Corrections::default(), ..*sensors };
        let mut report = CalibrationReport { bounce_passed: true, ..CalibrationReport::default() };
        let c = &mut device.corrections;
        if let Some(check) = &self.laser {
            let [scale, scale_sd, offset, offset_sd, corr_offset, gain] = check.run(sensors, laser_rng, stop)?;
            (report.laser_scale, report.laser_scale_sd, report.laser_offset, report.laser_offset_sd) = (scale, scale_sd, offset, offset_sd);
            (c.laser_offset, c.laser_gain) = (corr_offset, gain);
        }
        if let Some(check) = &self.accelerometer {
            let [scale, scale_sd, bias, bias_sd, offset, gain] = check.run(sensors, acc_rng, stop)?;
            (report.acc_scale, report.acc_scale_sd, report.acc_bias, report.acc_bias_sd) = (scale, scale_sd, bias, bias_sd);
            (c.acc_offset, c.acc_gain) = (offset, gain);
        }
        if let Some(check) = &self.encoder {
            let [scale, scale_sd, gain] = check.run(sensors, encoder_rng)?;
            (report.encoder_scale, report.encoder_scale_sd) = (scale, scale_sd);
            c.distance_gain = gain;
        }
        c.validate()?;
        if let Some(check) = &self.bounce {
            let record = check.record(&device, bounce_rng, stop)?;
            (report.bounce_iri_m_per_km, report.bounce_passed) = (record.iri_m_per_km, record.passed);
        }
        Ok(Calibrated { sensors: device, report })
    }
}
