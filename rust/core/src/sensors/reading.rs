//! What the sensors read: each sensor's output stage written once, and the
//! paper model's readings of a whole record.
//!
//! Every reading path (the single-run [`read`], the clocked acquisition
//! [`crate::sensors::acquire`], the fused batch kernel and the calibration
//! checks) turns a sensor's value into its logged reading through
//! [`acc_output`] / [`laser_output`] and then the operator's
//! [`correct`](crate::sensors::terms::correct)ion; only what feeds the output stage differs between the
//! paper model (`(1 + scale_error) f + bias + noise`, [`Accelerometer::read`],
//! [`Laser::read`]) and the datasheet model of the acquisition (tilt,
//! nonlinearity, bias process). docs/model.md, "Sensors", states the model.
//!
//! # Limits and NaN
//!
//! [`clamp_range`] is `f64::clamp` without its assertion, bit for bit on
//! every input: a NaN stays NaN (and counts neither as saturated nor as out
//! of range), a value equal to a bound keeps its own bits. Written as two
//! selects it compiles to one `max` and one `min` instruction, so the
//! kernel's lane loops vectorise. On finite values it equals `max().min()`
//! and the selects `if v > lo { v } else { lo }` except for a zero against a
//! bound that is the other zero (`-0.0` against `+0.0`), where those return
//! the bound: the accelerometer's bounds `+-full_scale` are never zero, and
//! no laser reading is a signed zero at a zero end of its range. The core's
//! inputs are checked finite, so NaN reaches these functions only through
//! a caller's own data (tests/sensors/reading.rs pins all of this).

use rand_chacha::ChaCha8Rng;

use crate::chain::filter::Lanes;
use crate::sensors::terms::{Accelerometer, Laser, Sensors};
use crate::sensors::draw::SensorSpec;
use crate::sensors::normal::white_noise;
use crate::sensors::truth::SensorTruth;
use crate::streams::run_rng;

/// `v` limited to `[lo, hi]` (`lo <= hi`): `f64::clamp`'s result on every
/// input, NaN included (see the module's notes).
#[inline(always)]
pub fn clamp_range(v: f64, lo: f64, hi: f64) -> f64 {
    let v = if v < lo { lo } else { v };
    if v > hi {
        hi
    } else {
        v
    }
}

/// `v` saturated at `+-full_scale` (`full_scale > 0`).
#[inline(always)]
pub fn saturate(v: f64, full_scale: f64) -> f64 {
    clamp_range(v, -full_scale, full_scale)
}

/// `v` rounded to the nearest multiple of `step` (ties away from zero);
/// a `step` of 0 leaves it.
#[inline(always)]
pub fn quantise(v: f64, step: f64) -> f64 {
    if step > 0.0 {
        (v / step).round() * step
    } else {
        v
    }
}

/// An accelerometer's output stage: the value `a` its sensing element
/// gives, m/s^2, saturated at `+-full_scale` and quantised to `step`, and
/// whether it saturated. `Q` false skips the quantisation (for loops whose
/// sensors have no step, so that they carry no rounding).
#[inline(always)]
pub fn acc_output<const Q: bool>(a: f64, full_scale: f64, step: f64) -> (f64, bool) {
    let saturated = a.abs() > full_scale;
    let a = saturate(a, full_scale);
    (if Q { quantise(a, step) } else { a }, saturated)
}

/// A laser's output stage: the value `w` it measures, m, clipped to its
/// range `[lo, hi]` and quantised to `step`, and whether it left the range.
/// `Q` as for [`acc_output`].
#[inline(always)]
pub fn laser_output<const Q: bool>(w: f64, lo: f64, hi: f64, step: f64) -> (f64, bool) {
    let out = w < lo || w > hi;
    let w = clamp_range(w, lo, hi);
    (if Q { quantise(w, step) } else { w }, out)
}

/// The paper model's accelerometer value before its output stage:
/// `gain f + bias + noise`, `gain = 1 + scale_error`.
#[inline(always)]
pub fn paper_acc(gain: f64, f: f64, bias: f64, noise: f64) -> f64 {
    gain * f + bias + noise
}

/// The paper model's laser value before its output stage: `gain h + noise`,
/// `gain = 1 + scale_error`.
#[inline(always)]
pub fn paper_laser(gain: f64, h: f64, noise: f64) -> f64 {
    gain * h + noise
}

/// The paper model's terms of `K` lanes' sensors, one array per term, for
/// the fused kernel's lane loops: what [`Accelerometer::read`] and
/// [`Laser::read`] read, lane by lane, so a term of the paper model is
/// written here once for both.
pub(crate) struct PaperLanes<const K: usize> {
    acc_gain: Lanes<K>,
    acc_bias: Lanes<K>,
    laser_gain: Lanes<K>,
}

impl<const K: usize> PaperLanes<K> {
    pub(crate) fn of(sensors: &[Sensors; K]) -> Self {
        PaperLanes {
            acc_gain: std::array::from_fn(|l| sensors[l].accelerometer.gain()),
            acc_bias: std::array::from_fn(|l| sensors[l].accelerometer.bias),
            laser_gain: std::array::from_fn(|l| sensors[l].laser.gain()),
        }
    }

    /// Lane `l`'s accelerometer value before its output stage.
    #[inline(always)]
    pub(crate) fn acc(&self, l: usize, f: f64, e: f64) -> f64 {
        paper_acc(self.acc_gain[l], f, self.acc_bias[l], e)
    }

    /// Lane `l`'s laser value before its output stage.
    #[inline(always)]
    pub(crate) fn laser(&self, l: usize, h: f64, e: f64) -> f64 {
        paper_laser(self.laser_gain[l], h, e)
    }
}

impl Accelerometer {
    /// The reading's gain, `1 + scale_error`.
    #[inline(always)]
    pub(crate) fn gain(&self) -> f64 {
        1.0 + self.scale_error
    }

    /// The paper model's reading of specific force `f` (after the bandwidth
    /// lag) with noise `e`, m/s^2, before any correction, and whether it
    /// saturated.
    #[inline(always)]
    pub fn read(&self, f: f64, e: f64) -> (f64, bool) {
        acc_output::<true>(paper_acc(self.gain(), f, self.bias, e), self.full_scale, self.resolution)
    }

    /// The quantisation step, m/s^2: the resolution or the ADC's step over
    /// +/- full scale, whichever is coarser (0: none).
    pub fn step(&self) -> f64 {
        let mut step = self.resolution;
        if self.adc_bits > 0.0 {
            step = step.max(2.0 * self.full_scale / 2f64.powf(self.adc_bits));
        }
        step
    }

    /// Standard deviation per sample of the white noise, m/s^2, at the
    /// sensor's sample rate (triggered: through its bandwidth); see
    /// [`white_sd`].
    pub fn white_sd(&self) -> f64 {
        white_sd(self.noise_sd, self.noise_density, self.sample_rate_hz, self.bandwidth_hz)
    }
}

impl Laser {
    /// The reading's gain, `1 + scale_error`.
    #[inline(always)]
    pub(crate) fn gain(&self) -> f64 {
        1.0 + self.scale_error
    }

    /// The paper model's reading of true distance `h` with noise `e`, m,
    /// before any correction, and whether it left the measuring range.
    #[inline(always)]
    pub fn read(&self, h: f64, e: f64) -> (f64, bool) {
        laser_output::<true>(paper_laser(self.gain(), h, e), self.range_min, self.range_max, self.resolution)
    }
}

/// Standard deviation per sample of an accelerometer's white noise, m/s^2:
/// `sqrt(noise_sd^2 + noise_density^2 B)`, `B = rate_hz / 2` when clocked
/// (`rate_hz > 0`, one-sided density up to Nyquist), else `pi bandwidth_hz
/// / 2` (the noise bandwidth of the sensor's first-order response);
/// `noise_sd` alone without a density.
pub fn white_sd(noise_sd: f64, density: f64, rate_hz: f64, bandwidth_hz: f64) -> f64 {
    if density == 0.0 {
        return noise_sd;
    }
    let band = if rate_hz > 0.0 { 0.5 * rate_hz } else { 0.5 * std::f64::consts::PI * bandwidth_hz };
    (noise_sd * noise_sd + density * density * band).sqrt()
}

/// What a logger records, per sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Readings {
    /// Accelerometer output, m/s^2.
    pub acceleration: Vec<f64>,
    /// Laser output, m.
    pub laser: Vec<f64>,
    /// Sample times, s.
    pub time: Vec<f64>,
    /// Distance reported by the encoder, m.
    pub distance: Vec<f64>,
    /// Samples where the accelerometer saturated / the laser left its range.
    pub acc_saturated: usize,
    pub laser_out_of_range: usize,
}

/// Run `run` of a study seeded `seed`: its drawn sensors and their readings.
pub fn draw_and_read(spec: &SensorSpec, truth: &SensorTruth, seed: u64, run: u64) -> (Sensors, Readings) {
    let mut rng = run_rng(seed, run);
    let sensors = spec.draw(&mut rng);
    let readings = read(truth, &sensors, &mut rng);
    (sensors, readings)
}

/// Sensor outputs for the truth `truth`, drawing noise from `rng`.
pub fn read(truth: &SensorTruth, sensors: &Sensors, rng: &mut ChaCha8Rng) -> Readings {
    let n = truth.specific_force.len();
    let mut out = Readings {
        acceleration: vec![0.0; n],
        laser: vec![0.0; n],
        time: truth.time.clone(),
        distance: reported_distance(truth, sensors),
        ..Readings::default()
    };
    (out.acc_saturated, out.laser_out_of_range) = read_signals(truth, sensors, rng, &mut out.acceleration, &mut out.laser);
    out
}

/// Distance the encoder reports at each sample, m, as the operator's
/// `distance_gain` corrects it.
pub fn reported_distance(truth: &SensorTruth, sensors: &Sensors) -> Vec<f64> {
    truth.distance.iter().map(|&s| sensors.reported(s)).collect()
}

/// The accelerometer and laser outputs into `acc` and `laser` (one slot per
/// sample); returns the counts of saturated and out-of-range samples.
pub fn read_signals(
    truth: &SensorTruth,
    sensors: &Sensors,
    rng: &mut ChaCha8Rng,
    acc_out: &mut [f64],
    laser_out: &mut [f64],
) -> (usize, usize) {
    let acc = &sensors.accelerometer;
    let las = &sensors.laser;
    let (mut saturated, mut out_of_range) = (0, 0);
    // Each output slot holds its noise deviate until the reading replaces it.
    white_noise(acc.noise_sd, rng, acc_out);
    white_noise(las.noise_sd, rng, laser_out);
    let c = &sensors.corrections;
    let lagged;
    let force = if acc.bandwidth_hz > 0.0 {
        lagged = lagged_force(truth, acc.bandwidth_hz);
        &lagged[..]
    } else {
        &truth.specific_force[..]
    };
    for (&f, slot) in force.iter().zip(acc_out.iter_mut()) {
        let (a, clipped) = acc.read(f, *slot);
        saturated += usize::from(clipped);
        *slot = c.acc(a);
    }
    for (&h, slot) in truth.laser_distance.iter().zip(laser_out.iter_mut()) {
        let (r, clipped) = las.read(h, *slot);
        out_of_range += usize::from(clipped);
        *slot = c.laser(r);
    }
    (saturated, out_of_range)
}

/// The specific force as an accelerometer of first-order bandwidth
/// `bandwidth_hz` passes it (0: unlimited), exact for an input held over
/// each step.
pub fn lagged_force(truth: &SensorTruth, bandwidth_hz: f64) -> Vec<f64> {
    first_order_lag(&truth.specific_force, &truth.time, bandwidth_hz)
}

/// `f` sampled at `time` through a first-order low-pass of corner
/// `bandwidth_hz` (0: unchanged), exact for an input held over each step.
pub(crate) fn first_order_lag(f: &[f64], time: &[f64], bandwidth_hz: f64) -> Vec<f64> {
    if bandwidth_hz <= 0.0 || f.is_empty() {
        return f.to_vec();
    }
    let mut lagged = f[0];
    let mut out = Vec::with_capacity(f.len());
    out.push(lagged);
    for (fk, t) in f[1..].iter().zip(time.windows(2)) {
        let alpha = (-2.0 * std::f64::consts::PI * bandwidth_hz * (t[1] - t[0])).exp();
        lagged = alpha * lagged + (1.0 - alpha) * fk;
        out.push(lagged);
    }
    out
}

