//! Sensor models of a road profile measuring system: a vertical
//! accelerometer and a laser height sensor at one point of the body, and a
//! distance encoder that triggers the samples.
//!
//! Each error term is explicit, in SI units, and either fixed or drawn per
//! run from a distribution. Draws come from a generator seeded by
//! (study seed, run index) alone, so a run's sensors do not depend on which
//! thread or in which order it runs.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;

use crate::error::{check_positive, invalid, Result};
use crate::model::GRAVITY;
use crate::normal::{fill_standard_normals, for_each_standard_normal};

/// The generator of run `run` of a study seeded with `seed`: ChaCha8 keyed by
/// the seed, on the stream numbered by the run.
pub fn run_rng(seed: u64, run: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(run);
    rng
}

/// How one error term is chosen for a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Draw {
    Fixed(f64),
    /// Uniform on `[low, high]`.
    Uniform { low: f64, high: f64 },
    /// Normal with `mean` and standard deviation `sd`, truncated to
    /// `[low, high]` by rejection (use infinities for no limit).
    Normal { mean: f64, sd: f64, low: f64, high: f64 },
}

impl Draw {
    pub fn validate(&self, name: &str) -> Result<()> {
        match *self {
            Draw::Fixed(v) if !v.is_finite() => Err(invalid(name, format!("must be finite, got {v}"))),
            Draw::Uniform { low, high } if !(low.is_finite() && high.is_finite() && low <= high) => {
                Err(invalid(name, format!("uniform limits must be finite with low <= high, got [{low}, {high}]")))
            }
            Draw::Normal { mean, sd, low, high } => {
                if !mean.is_finite() || !sd.is_finite() || sd < 0.0 {
                    return Err(invalid(name, format!("normal needs a finite mean and sd >= 0, got ({mean}, {sd})")));
                }
                if low.is_nan() || high.is_nan() || low > high || mean < low || mean > high {
                    return Err(invalid(name, format!("normal limits [{low}, {high}] must bracket the mean {mean}")));
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// Bounds that every draw respects.
    pub fn bounds(&self) -> (f64, f64) {
        match *self {
            Draw::Fixed(v) => (v, v),
            Draw::Uniform { low, high } => (low, high),
            Draw::Normal { low, high, .. } => (low, high),
        }
    }

    pub fn sample(&self, rng: &mut ChaCha8Rng) -> f64 {
        match *self {
            Draw::Fixed(v) => v,
            Draw::Uniform { low, high } => low + (high - low) * rng.random::<f64>(),
            Draw::Normal { mean, sd, low, high } => {
                if sd == 0.0 {
                    return mean;
                }
                // Rejection keeps the shape inside the limits; the limits
                // bracket the mean, so acceptance is at least a few percent
                // even for tight limits, and a cap guards against a hang.
                for _ in 0..10_000 {
                    let v = mean + sd * rng.sample::<f64, _>(StandardNormal);
                    if (low..=high).contains(&v) {
                        return v;
                    }
                }
                mean.clamp(low, high)
            }
        }
    }
}

/// A vertical accelerometer on the body. It reads specific force along the
/// body's vertical axis: `(z'' + g) cos(theta)` at constant speed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Accelerometer {
    /// Scale-factor error, fraction of the reading.
    pub scale_error: f64,
    /// Constant bias, m/s^2.
    pub bias: f64,
    /// White-noise standard deviation per sample, m/s^2.
    pub noise_sd: f64,
    /// Readings saturate at +/- this, m/s^2.
    pub full_scale: f64,
    /// Quantisation step, m/s^2 (0: none).
    pub resolution: f64,
    /// First-order low-pass corner, Hz (0: unlimited bandwidth).
    pub bandwidth_hz: f64,
    /// White-noise density, m/s^2/sqrt(Hz) (IEEE Std 1293 velocity random walk).
    pub noise_density: f64,
    /// Bias instability: the flicker floor of the Allan deviation, m/s^2.
    pub bias_instability: f64,
    /// Rate random walk K: the Allan deviation rises as K sqrt(tau/3), m/s^2/sqrt(s).
    pub rate_random_walk: f64,
    /// Bias ramp over the run (temperature drift), m/s^3.
    pub bias_drift_rate: f64,
    /// Quadratic coefficient k2: the reading adds k2 f^2, 1/(m/s^2).
    pub nonlinearity: f64,
    /// Tilt of the sensitive axis about the pitch axis (forwards), rad.
    pub pitch_misalignment: f64,
    /// Tilt of the sensitive axis about the roll axis (to the left), rad.
    pub roll_misalignment: f64,
    /// Sensitivity to specific force along the direction of travel, fraction.
    pub cross_axis: f64,
    /// Sample rate, Hz (0: one sample per output interval, triggered by the encoder).
    pub sample_rate_hz: f64,
    /// Order of the Butterworth anti-alias low-pass.
    pub antialias_order: f64,
    /// Corner of the anti-alias low-pass, Hz (0: none).
    pub antialias_hz: f64,
    /// ADC bits over +/- full scale (0: no ADC step).
    pub adc_bits: f64,
}

/// A laser height sensor: distance from its mount on the body to the road
/// under it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Laser {
    /// Distance to the road at static equilibrium, m.
    pub standoff: f64,
    /// Scale-factor error, fraction of the reading.
    pub scale_error: f64,
    /// White-noise standard deviation per sample, m.
    pub noise_sd: f64,
    /// Quantisation step, m (0: none).
    pub resolution: f64,
    /// Measuring range, m: readings are clipped to `[range_min, range_max]`.
    pub range_min: f64,
    pub range_max: f64,
    /// Sample rate, Hz (0: the accelerometer's).
    pub sample_rate_hz: f64,
    /// Length of the uniform spot (footprint) along travel, m (0: a point).
    pub spot_m: f64,
    /// Share of samples lost to drop-outs, fraction.
    pub dropout_probability: f64,
    /// Mean length of a drop-out burst, m.
    pub dropout_length_m: f64,
    /// Spikes (cracks, joints) per metre, 1/m.
    pub spike_rate_per_m: f64,
    /// Depth of a spike, m (positive: the reading grows).
    pub spike_depth_m: f64,
    /// Width of a spike along travel, m.
    pub spike_width_m: f64,
    /// Delay of the laser reading behind the accelerometer's, s.
    pub latency_s: f64,
}

/// A distance encoder: samples are triggered every `dx` of *reported*
/// distance, which is the true distance times `1 + scale_error`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Encoder {
    pub scale_error: f64,
    /// Pulses per wheel revolution (0: continuous distance).
    pub pulses_per_rev: f64,
    /// Rolling radius of the encoder wheel at rest, m.
    pub tyre_radius_m: f64,
    /// Growth of the rolling radius with speed: r = r0 (1 + k v^2), s^2/m^2.
    pub radius_growth: f64,
    /// Longitudinal slip per unit longitudinal acceleration, s^2/m.
    pub slip: f64,
    /// Standard deviation of the sample clock's jitter, s.
    pub jitter_s: f64,
}

/// The corrections an operator's software applies to the readings, after
/// the sensor (after saturation and quantisation), as a calibration
/// ([`crate::calibration`]) estimates them. The default is the identity,
/// which leaves every reading bitwise as it was: `(x - 0) * 1 == x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corrections {
    /// corrected acceleration = (reading - acc_offset) * acc_gain, m/s^2
    pub acc_offset: f64,
    pub acc_gain: f64,
    /// corrected laser = (reading - laser_offset) * laser_gain, m
    pub laser_offset: f64,
    pub laser_gain: f64,
    /// corrected distance = reported distance * distance_gain
    pub distance_gain: f64,
}

impl Default for Corrections {
    /// The identity: offsets 0, gains 1.
    fn default() -> Self {
        Corrections { acc_offset: 0.0, acc_gain: 1.0, laser_offset: 0.0, laser_gain: 1.0, distance_gain: 1.0 }
    }
}

impl Corrections {
    pub fn is_identity(&self) -> bool {
        *self == Corrections::default()
    }

    /// The corrected accelerometer reading, m/s^2.
    #[inline(always)]
    pub fn acc(&self, reading: f64) -> f64 {
        (reading - self.acc_offset) * self.acc_gain
    }

    /// The corrected laser reading, m.
    #[inline(always)]
    pub fn laser(&self, reading: f64) -> f64 {
        (reading - self.laser_offset) * self.laser_gain
    }

    /// Refuses corrections that are not finite or whose gains are not
    /// positive, naming the field.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [("acc_offset", self.acc_offset), ("laser_offset", self.laser_offset)] {
            if !v.is_finite() {
                return Err(invalid(name, format!("must be finite, got {v}")));
            }
        }
        for (name, v) in [("acc_gain", self.acc_gain), ("laser_gain", self.laser_gain), ("distance_gain", self.distance_gain)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(name, format!("must be finite and positive, got {v}")));
            }
        }
        Ok(())
    }
}

/// The concrete sensors of one run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sensors {
    pub accelerometer: Accelerometer,
    pub laser: Laser,
    pub encoder: Encoder,
    /// What the operator's software applies to the readings (identity
    /// unless the device was calibrated).
    pub corrections: Corrections,
}

impl Sensors {
    /// The distance the paper's encoder reports at true distance `s`, m, as
    /// the operator's correction leaves it: `s (1 + scale_error)` times
    /// `distance_gain` (bitwise `s (1 + scale_error)` when uncorrected).
    #[inline]
    pub fn reported(&self, s: f64) -> f64 {
        s * (1.0 + self.encoder.scale_error) * self.corrections.distance_gain
    }

    /// What sets a triggered record's sample grid: the encoder's scale
    /// error and the distance correction.
    #[inline]
    pub fn distance_key(&self) -> (f64, f64) {
        (self.encoder.scale_error, self.corrections.distance_gain)
    }
}

/// Whether a term is drawn per run or is a setting of the sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TermKind {
    /// An error term: fixed or drawn from a [`Draw`] per run; a column of
    /// study tables and of sampling plans.
    Drawn,
    /// A property of the part (range, resolution): always one number.
    Setting,
}

/// The values a term may take (every draw, for a drawn term).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// Any finite value.
    Finite,
    /// A scale-factor error: above -1 (-100 % leaves no reading).
    ScaleError,
    /// Zero or more (standard deviations, resolutions, bandwidths).
    NonNegative,
    /// Strictly positive.
    Positive,
    /// A probability below 1: 0 <= p < 1 (1 would leave no reading).
    Probability,
    /// A filter order: a whole number from 1 to 8.
    Order,
    /// ADC bits: 0 (no ADC) or a whole number from 1 to 32.
    Bits,
}

impl Limit {
    /// Refuses `[low, high]`, the values a term can take, if outside the limit.
    fn check(self, name: &str, low: f64, high: f64) -> Result<()> {
        let whole = |v: f64, lo: f64, hi: f64| v.fract() == 0.0 && (lo..=hi).contains(&v);
        match self {
            Limit::Probability if !(low >= 0.0 && high < 1.0) => {
                Err(invalid(name, format!("values [{low}, {high}] must lie in [0, 1)")))
            }
            Limit::Order if !(low == high && whole(low, 1.0, 8.0)) => {
                Err(invalid(name, format!("must be a whole number from 1 to 8, got {low}")))
            }
            Limit::Bits if !(low == high && (low == 0.0 || whole(low, 1.0, 32.0))) => {
                Err(invalid(name, format!("must be a whole number of bits from 1 to 32, got {low}")))
            }
            Limit::Probability | Limit::Order | Limit::Bits => Ok(()),
            Limit::Finite => Ok(()),
            Limit::ScaleError if low <= -1.0 => Err(invalid(
                name,
                format!("values down to {low} reach -100 % or below, which leaves no reading; keep them above -1"),
            )),
            Limit::NonNegative if low < 0.0 => {
                Err(invalid(name, format!("values down to {low} are negative; it must not be negative")))
            }
            Limit::Positive => check_positive(name, low),
            Limit::ScaleError | Limit::NonNegative => Ok(()),
        }
    }
}

/// One term of the sensor specification: its names, unit, default, kind and
/// where it lives in [`Sensors`].
#[derive(Debug, Clone, Copy)]
pub struct TermInfo {
    /// Name in the core, the binding and study tables (`acc_bias`).
    pub name: &'static str,
    /// The Python sensor it belongs to (`accelerometer`, `laser`, `encoder`).
    pub group: &'static str,
    /// Its field on that Python sensor (`bias`).
    pub field: &'static str,
    /// For a field holding a pair (the laser's `range`), which element.
    pub element: Option<usize>,
    /// Unit (`1` for fractions).
    pub unit: &'static str,
    /// Key in a study file's sensor table, unit in the name (`bias_m_s2`);
    /// terms sharing a key form a list in element order.
    pub toml_key: &'static str,
    /// Value of a default-constructed sensor.
    pub default: f64,
    /// Whether the Python field may be None, meaning this term's 0 (off).
    pub optional: bool,
    pub kind: TermKind,
    /// For a drawn term, whether certification ([`crate::certify`]) redraws
    /// it for every repeat run of a device (true: conditions that change
    /// from run to run, such as the temperature ramp behind the bias drift)
    /// or keeps the device's draw for all its runs (false: properties of the
    /// part and its mounting). A noise realisation is always fresh per run,
    /// whatever its level's flag; a setting is never drawn (false).
    pub per_run: bool,
    pub limit: Limit,
    pub doc: &'static str,
    /// Reads / writes the term in [`Sensors`] (once per run, never per sample).
    pub get: fn(&Sensors) -> f64,
    pub set: fn(&mut Sensors, f64),
}

/// Full scale of the default accelerometer: a +/-2 g part, m/s^2.
pub const DEFAULT_FULL_SCALE: f64 = 2.0 * GRAVITY;

/// Every term of a sensor specification, in draw order: drawn terms are
/// drawn from a run's stream in this order, so appending a term leaves the
/// draws of the others unchanged.
pub const TERMS: &[TermInfo] = &[
    TermInfo {
        name: "acc_scale_error", group: "accelerometer", field: "scale_error", element: None, unit: "1",
        toml_key: "scale_error", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::ScaleError,
        // per device: the part's sensitivity
        doc: "scale-factor error, fraction of the reading",
        get: |s| s.accelerometer.scale_error, set: |s, v| s.accelerometer.scale_error = v,
    },
    TermInfo {
        name: "acc_bias", group: "accelerometer", field: "bias", element: None, unit: "m/s^2",
        toml_key: "bias_m_s2", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::Finite,
        // per device: the bias at turn-on (repeat runs follow each other without a power
        // cycle; the chain's detrending removes a constant bias anyway)
        doc: "constant bias",
        get: |s| s.accelerometer.bias, set: |s, v| s.accelerometer.bias = v,
    },
    TermInfo {
        name: "acc_noise_sd", group: "accelerometer", field: "noise_sd", element: None, unit: "m/s^2",
        toml_key: "noise_sd_m_s2", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::NonNegative,
        // per device: the part's noise level (its realisation is fresh every run)
        doc: "white-noise standard deviation per sample",
        get: |s| s.accelerometer.noise_sd, set: |s, v| s.accelerometer.noise_sd = v,
    },
    TermInfo {
        name: "acc_full_scale", group: "accelerometer", field: "full_scale", element: None, unit: "m/s^2",
        toml_key: "full_scale_m_s2", default: DEFAULT_FULL_SCALE, optional: false, kind: TermKind::Setting, per_run: false,
        limit: Limit::Positive, doc: "readings saturate at +/- this",
        get: |s| s.accelerometer.full_scale, set: |s, v| s.accelerometer.full_scale = v,
    },
    TermInfo {
        name: "acc_resolution", group: "accelerometer", field: "resolution", element: None, unit: "m/s^2",
        toml_key: "resolution_m_s2", default: 0.0, optional: false, kind: TermKind::Setting, per_run: false,
        limit: Limit::NonNegative, doc: "quantisation step (0: none)",
        get: |s| s.accelerometer.resolution, set: |s, v| s.accelerometer.resolution = v,
    },
    TermInfo {
        name: "acc_bandwidth_hz", group: "accelerometer", field: "bandwidth_hz", element: None, unit: "Hz",
        toml_key: "bandwidth_hz", default: 0.0, optional: true, kind: TermKind::Setting, per_run: false,
        limit: Limit::NonNegative, doc: "first-order low-pass corner (0: unlimited)",
        get: |s| s.accelerometer.bandwidth_hz, set: |s, v| s.accelerometer.bandwidth_hz = v,
    },
    TermInfo {
        name: "laser_standoff", group: "laser", field: "standoff", element: None, unit: "m",
        toml_key: "standoff_m", default: 0.30, optional: false, kind: TermKind::Setting, per_run: false,
        limit: Limit::Positive, doc: "distance to the road at static equilibrium",
        get: |s| s.laser.standoff, set: |s, v| s.laser.standoff = v,
    },
    TermInfo {
        name: "laser_scale_error", group: "laser", field: "scale_error", element: None, unit: "1",
        toml_key: "scale_error", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::ScaleError,
        // per device: the part's sensitivity
        doc: "scale-factor error, fraction of the reading",
        get: |s| s.laser.scale_error, set: |s, v| s.laser.scale_error = v,
    },
    TermInfo {
        name: "laser_noise_sd", group: "laser", field: "noise_sd", element: None, unit: "m",
        toml_key: "noise_sd_m", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::NonNegative,
        // per device: the part's noise level (its realisation is fresh every run)
        doc: "white-noise standard deviation per sample",
        get: |s| s.laser.noise_sd, set: |s, v| s.laser.noise_sd = v,
    },
    TermInfo {
        name: "laser_resolution", group: "laser", field: "resolution", element: None, unit: "m",
        toml_key: "resolution_m", default: 0.0, optional: false, kind: TermKind::Setting, per_run: false,
        limit: Limit::NonNegative, doc: "quantisation step (0: none)",
        get: |s| s.laser.resolution, set: |s, v| s.laser.resolution = v,
    },
    TermInfo {
        name: "laser_range_min", group: "laser", field: "range", element: Some(0), unit: "m",
        toml_key: "range_m", default: 0.10, optional: false, kind: TermKind::Setting, per_run: false,
        limit: Limit::Finite, doc: "near end of the measuring range",
        get: |s| s.laser.range_min, set: |s, v| s.laser.range_min = v,
    },
    TermInfo {
        name: "laser_range_max", group: "laser", field: "range", element: Some(1), unit: "m",
        toml_key: "range_m", default: 0.50, optional: false, kind: TermKind::Setting, per_run: false,
        limit: Limit::Finite, doc: "far end of the measuring range",
        get: |s| s.laser.range_max, set: |s, v| s.laser.range_max = v,
    },
    TermInfo {
        name: "encoder_scale_error", group: "encoder", field: "scale_error", element: None, unit: "1",
        toml_key: "scale_error", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::ScaleError,
        // per device: the wheel's calibration constant
        doc: "scale-factor error of the reported distance, fraction",
        get: |s| s.encoder.scale_error, set: |s, v| s.encoder.scale_error = v,
    },
    // Datasheet terms (issue 11), appended so the terms above draw as before.
    TermInfo {
        name: "acc_noise_density", group: "accelerometer", field: "noise_density", element: None, unit: "m/s^2/sqrt(Hz)",
        toml_key: "noise_density_m_s2_rthz", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::NonNegative,
        // per device: the part's noise level (its realisation is fresh every run)
        doc: "white-noise density (1 ug/sqrt(Hz) = 9.80665e-6 m/s^2/sqrt(Hz))",
        get: |s| s.accelerometer.noise_density, set: |s, v| s.accelerometer.noise_density = v,
    },
    TermInfo {
        name: "acc_bias_instability", group: "accelerometer", field: "bias_instability", element: None, unit: "m/s^2",
        toml_key: "bias_instability_m_s2", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::NonNegative,
        // per device: the part's flicker level (its realisation is fresh every run)
        doc: "bias instability: the flicker floor of the Allan deviation, as datasheets quote it",
        get: |s| s.accelerometer.bias_instability, set: |s, v| s.accelerometer.bias_instability = v,
    },
    TermInfo {
        name: "acc_rate_random_walk", group: "accelerometer", field: "rate_random_walk", element: None, unit: "m/s^2/sqrt(s)",
        toml_key: "rate_random_walk_m_s2_rts", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::NonNegative,
        // per device: the part's random-walk level (its realisation is fresh every run)
        doc: "rate random walk K of the bias: the Allan deviation rises as K sqrt(tau/3)",
        get: |s| s.accelerometer.rate_random_walk, set: |s, v| s.accelerometer.rate_random_walk = v,
    },
    TermInfo {
        name: "acc_bias_drift_rate", group: "accelerometer", field: "bias_drift_rate", element: None, unit: "m/s^3",
        toml_key: "bias_drift_rate_m_s3", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: true, limit: Limit::Finite,
        // per run: the temperature's rate of change differs from run to run
        doc: "bias ramp over the run (temperature coefficient times the temperature's rate of change)",
        get: |s| s.accelerometer.bias_drift_rate, set: |s, v| s.accelerometer.bias_drift_rate = v,
    },
    TermInfo {
        name: "acc_nonlinearity", group: "accelerometer", field: "nonlinearity", element: None, unit: "s^2/m",
        toml_key: "nonlinearity_s2_m", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::Finite,
        // per device: the part's transfer curve
        doc: "quadratic coefficient k2: the reading adds k2 f^2 (20 ug/g^2 = 2.04e-6 s^2/m)",
        get: |s| s.accelerometer.nonlinearity, set: |s, v| s.accelerometer.nonlinearity = v,
    },
    TermInfo {
        name: "acc_pitch_misalignment", group: "accelerometer", field: "pitch_misalignment", element: None, unit: "rad",
        toml_key: "pitch_misalignment_rad", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::Finite,
        // per device: the mounting
        doc: "tilt of the sensitive axis forwards, about the pitch axis",
        get: |s| s.accelerometer.pitch_misalignment, set: |s, v| s.accelerometer.pitch_misalignment = v,
    },
    TermInfo {
        name: "acc_roll_misalignment", group: "accelerometer", field: "roll_misalignment", element: None, unit: "rad",
        toml_key: "roll_misalignment_rad", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::Finite,
        // per device: the mounting
        doc: "tilt of the sensitive axis to the left, about the roll axis",
        get: |s| s.accelerometer.roll_misalignment, set: |s, v| s.accelerometer.roll_misalignment = v,
    },
    TermInfo {
        name: "acc_cross_axis", group: "accelerometer", field: "cross_axis", element: None, unit: "1",
        toml_key: "cross_axis", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::Finite,
        // per device: the part's cross-axis coupling
        doc: "sensitivity to specific force along the direction of travel, fraction",
        get: |s| s.accelerometer.cross_axis, set: |s, v| s.accelerometer.cross_axis = v,
    },
    TermInfo {
        name: "acc_sample_rate_hz", group: "accelerometer", field: "sample_rate_hz", element: None, unit: "Hz",
        toml_key: "sample_rate_hz", default: 0.0, optional: true, kind: TermKind::Setting, per_run: false, limit: Limit::NonNegative,
        doc: "sample rate (0: one sample per output interval, triggered by the encoder)",
        get: |s| s.accelerometer.sample_rate_hz, set: |s, v| s.accelerometer.sample_rate_hz = v,
    },
    TermInfo {
        name: "acc_antialias_order", group: "accelerometer", field: "antialias_order", element: None, unit: "count",
        toml_key: "antialias_order", default: 2.0, optional: false, kind: TermKind::Setting, per_run: false, limit: Limit::Order,
        doc: "order of the Butterworth anti-alias low-pass, 1 to 8",
        get: |s| s.accelerometer.antialias_order, set: |s, v| s.accelerometer.antialias_order = v,
    },
    TermInfo {
        name: "acc_antialias_hz", group: "accelerometer", field: "antialias_hz", element: None, unit: "Hz",
        toml_key: "antialias_hz", default: 0.0, optional: true, kind: TermKind::Setting, per_run: false, limit: Limit::NonNegative,
        doc: "corner of the anti-alias low-pass (0: none)",
        get: |s| s.accelerometer.antialias_hz, set: |s, v| s.accelerometer.antialias_hz = v,
    },
    TermInfo {
        name: "acc_adc_bits", group: "accelerometer", field: "adc_bits", element: None, unit: "count",
        toml_key: "adc_bits", default: 0.0, optional: true, kind: TermKind::Setting, per_run: false, limit: Limit::Bits,
        doc: "ADC bits over +/- full scale (0: no ADC step)",
        get: |s| s.accelerometer.adc_bits, set: |s, v| s.accelerometer.adc_bits = v,
    },
    TermInfo {
        name: "laser_sample_rate_hz", group: "laser", field: "sample_rate_hz", element: None, unit: "Hz",
        toml_key: "sample_rate_hz", default: 0.0, optional: true, kind: TermKind::Setting, per_run: false, limit: Limit::NonNegative,
        doc: "sample rate (0: the accelerometer's)",
        get: |s| s.laser.sample_rate_hz, set: |s, v| s.laser.sample_rate_hz = v,
    },
    TermInfo {
        name: "laser_spot_m", group: "laser", field: "spot_m", element: None, unit: "m",
        toml_key: "spot_m", default: 0.0, optional: false, kind: TermKind::Setting, per_run: false, limit: Limit::NonNegative,
        doc: "length of the uniform spot along travel (0: a point)",
        get: |s| s.laser.spot_m, set: |s, v| s.laser.spot_m = v,
    },
    TermInfo {
        name: "laser_dropout_probability", group: "laser", field: "dropout_probability", element: None, unit: "1",
        toml_key: "dropout_probability", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::Probability,
        // per device: the sensor's drop-out rate (where they fall is fresh every run)
        doc: "share of samples lost to drop-outs, fraction",
        get: |s| s.laser.dropout_probability, set: |s, v| s.laser.dropout_probability = v,
    },
    TermInfo {
        name: "laser_dropout_length_m", group: "laser", field: "dropout_length_m", element: None, unit: "m",
        toml_key: "dropout_length_m", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::NonNegative,
        // per device: the sensor's drop-out burst length (where they fall is fresh every run)
        doc: "mean length of a drop-out burst (0: single samples)",
        get: |s| s.laser.dropout_length_m, set: |s, v| s.laser.dropout_length_m = v,
    },
    TermInfo {
        name: "laser_spike_rate_per_m", group: "laser", field: "spike_rate_per_m", element: None, unit: "1/m",
        toml_key: "spike_rate_per_m", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::NonNegative,
        // per device: the sensor's spike rate on this surface (where they fall is fresh every run)
        doc: "spikes at cracks and joints per metre",
        get: |s| s.laser.spike_rate_per_m, set: |s, v| s.laser.spike_rate_per_m = v,
    },
    TermInfo {
        name: "laser_spike_depth_m", group: "laser", field: "spike_depth_m", element: None, unit: "m",
        toml_key: "spike_depth_m", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::Finite,
        // per device: the sensor's spike depth on this surface
        doc: "depth of a spike (positive: the reading grows, as into a crack)",
        get: |s| s.laser.spike_depth_m, set: |s, v| s.laser.spike_depth_m = v,
    },
    TermInfo {
        name: "laser_spike_width_m", group: "laser", field: "spike_width_m", element: None, unit: "m",
        toml_key: "spike_width_m", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::NonNegative,
        // per device: the sensor's spike width on this surface
        doc: "width of a spike along travel",
        get: |s| s.laser.spike_width_m, set: |s, v| s.laser.spike_width_m = v,
    },
    TermInfo {
        name: "laser_latency_s", group: "laser", field: "latency_s", element: None, unit: "s",
        toml_key: "latency_s", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::Finite,
        // per device: the electronics' delay
        doc: "delay of the laser reading behind the accelerometer's",
        get: |s| s.laser.latency_s, set: |s, v| s.laser.latency_s = v,
    },
    TermInfo {
        name: "encoder_pulses_per_rev", group: "encoder", field: "pulses_per_rev", element: None, unit: "count",
        toml_key: "pulses_per_rev", default: 0.0, optional: true, kind: TermKind::Setting, per_run: false, limit: Limit::NonNegative,
        doc: "pulses per wheel revolution (0: continuous distance)",
        get: |s| s.encoder.pulses_per_rev, set: |s, v| s.encoder.pulses_per_rev = v,
    },
    TermInfo {
        name: "encoder_tyre_radius_m", group: "encoder", field: "tyre_radius_m", element: None, unit: "m",
        toml_key: "tyre_radius_m", default: 0.3, optional: false, kind: TermKind::Setting, per_run: false, limit: Limit::Positive,
        doc: "rolling radius of the encoder wheel at rest",
        get: |s| s.encoder.tyre_radius_m, set: |s, v| s.encoder.tyre_radius_m = v,
    },
    TermInfo {
        name: "encoder_radius_growth", group: "encoder", field: "radius_growth", element: None, unit: "s^2/m^2",
        toml_key: "radius_growth_s2_m2", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::Finite,
        // per device: the tyre's construction
        doc: "growth of the rolling radius with speed: r = r0 (1 + k v^2)",
        get: |s| s.encoder.radius_growth, set: |s, v| s.encoder.radius_growth = v,
    },
    TermInfo {
        name: "encoder_slip", group: "encoder", field: "slip", element: None, unit: "s^2/m",
        toml_key: "slip_s2_m", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::Finite,
        // per device: the tyre on this pavement
        doc: "longitudinal wheel slip per unit longitudinal acceleration",
        get: |s| s.encoder.slip, set: |s, v| s.encoder.slip = v,
    },
    TermInfo {
        name: "encoder_jitter_s", group: "encoder", field: "jitter_s", element: None, unit: "s",
        toml_key: "jitter_s", default: 0.0, optional: false, kind: TermKind::Drawn, per_run: false, limit: Limit::NonNegative,
        // per device: the clock's jitter level (its realisation is fresh every run)
        doc: "standard deviation of the sample clock's jitter (both channels)",
        get: |s| s.encoder.jitter_s, set: |s, v| s.encoder.jitter_s = v,
    },
];

/// Number of terms of a specification.
pub const N_TERMS: usize = TERMS.len();

/// Number of drawn terms (width of plan rows and `drawn` arrays).
pub const N_DRAWN: usize = count_drawn();

/// Indices into [`TERMS`] of the drawn terms, in draw order.
pub const DRAWN: [usize; N_DRAWN] = drawn_indices();

/// Names of the drawn terms, in draw order (the order of [`Sensors::drawn`]).
pub const DRAWN_TERMS: [&str; N_DRAWN] = {
    let mut names = [""; N_DRAWN];
    let mut k = 0;
    while k < N_DRAWN {
        names[k] = TERMS[DRAWN[k]].name;
        k += 1;
    }
    names
};

const fn count_drawn() -> usize {
    let (mut k, mut n) = (0, 0);
    while k < N_TERMS {
        if matches!(TERMS[k].kind, TermKind::Drawn) {
            n += 1;
        }
        k += 1;
    }
    n
}

const fn drawn_indices() -> [usize; N_DRAWN] {
    let mut out = [0; N_DRAWN];
    let (mut k, mut j) = (0, 0);
    while k < N_TERMS {
        if matches!(TERMS[k].kind, TermKind::Drawn) {
            out[j] = k;
            j += 1;
        }
        k += 1;
    }
    out
}

/// Index in [`TERMS`] of the term `name`; a missing name fails the build
/// where it is used in a constant.
pub const fn term_index(name: &str) -> usize {
    let mut k = 0;
    while k < N_TERMS {
        if str_eq(TERMS[k].name, name) {
            return k;
        }
        k += 1;
    }
    panic!("no such sensor term")
}

const fn str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut k = 0;
    while k < a.len() {
        if a[k] != b[k] {
            return false;
        }
        k += 1;
    }
    true
}

const ENCODER_SCALE_ERROR: usize = term_index("encoder_scale_error");
const ACC_BANDWIDTH_HZ: usize = term_index("acc_bandwidth_hz");
const LASER_STANDOFF: usize = term_index("laser_standoff");
const LASER_RANGE_MIN: usize = term_index("laser_range_min");
const LASER_RANGE_MAX: usize = term_index("laser_range_max");
const ACC_NOISE_DENSITY: usize = term_index("acc_noise_density");
const ACC_SAMPLE_RATE_HZ: usize = term_index("acc_sample_rate_hz");
const ACC_ANTIALIAS_HZ: usize = term_index("acc_antialias_hz");
const LASER_SAMPLE_RATE_HZ: usize = term_index("laser_sample_rate_hz");
/// The first of the datasheet terms: those from here on are read only by the
/// time-domain acquisition ([`crate::acquire`]), never by the fused kernel.
pub const FIRST_DATASHEET_TERM: usize = ACC_NOISE_DENSITY;

/// The sensor specification of a study: one [`Draw`] per term of
/// [`TERMS`], in its order (a setting is always [`Draw::Fixed`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SensorSpec {
    pub terms: [Draw; N_TERMS],
}

impl Default for SensorSpec {
    /// Every term at its default (perfect sensors).
    fn default() -> Self {
        SensorSpec { terms: std::array::from_fn(|k| Draw::Fixed(TERMS[k].default)) }
    }
}

impl SensorSpec {
    /// The spec with term `name` set to `draw`.
    pub fn with(mut self, name: &str, draw: Draw) -> Result<Self> {
        let k = TERMS
            .iter()
            .position(|t| t.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = TERMS.iter().map(|t| t.name).collect();
                invalid(name, format!("not a sensor term (terms: {})", names.join(", ")))
            })?;
        self.terms[k] = draw;
        Ok(self)
    }

    /// The draw of term `name`, if there is such a term.
    pub fn get(&self, name: &str) -> Option<Draw> {
        TERMS.iter().position(|t| t.name == name).map(|k| self.terms[k])
    }

    /// The value of a setting (or a drawn term's fixed value; 0 if drawn).
    fn fixed(&self, k: usize) -> f64 {
        match self.terms[k] {
            Draw::Fixed(v) => v,
            _ => 0.0,
        }
    }

    /// Encoder scale error when fixed, else 0: the encoder most runs share.
    pub fn encoder_scale_error(&self) -> f64 {
        self.fixed(ENCODER_SCALE_ERROR)
    }

    /// The accelerometer's bandwidth, Hz (0: unlimited).
    pub fn acc_bandwidth_hz(&self) -> f64 {
        self.fixed(ACC_BANDWIDTH_HZ)
    }

    pub fn validate(&self) -> Result<()> {
        for (t, d) in TERMS.iter().zip(&self.terms) {
            d.validate(t.name)?;
            if t.kind == TermKind::Setting && !matches!(d, Draw::Fixed(_)) {
                return Err(invalid(t.name, "is a setting of the sensor, not an error term: give one number"));
            }
            let (low, high) = d.bounds();
            t.limit.check(t.name, low, high)?;
        }
        let (lo, hi) = (self.fixed(LASER_RANGE_MIN), self.fixed(LASER_RANGE_MAX));
        if lo >= hi {
            return Err(invalid("laser_range_min", format!("must be below laser_range_max ({lo} vs {hi})")));
        }
        if !(lo..=hi).contains(&self.fixed(LASER_STANDOFF)) {
            return Err(invalid("laser_standoff", "must lie inside the laser's measuring range"));
        }
        let clocked = self.fixed(ACC_SAMPLE_RATE_HZ) > 0.0;
        if !clocked && self.fixed(LASER_SAMPLE_RATE_HZ) > 0.0 {
            return Err(invalid(
                "laser_sample_rate_hz",
                "needs the accelerometer's sample_rate_hz too: with none, both sensors are triggered by the encoder",
            ));
        }
        // Triggered samples have no sample rate, so white noise of a given
        // density needs the sensor's own bandwidth to set its variance.
        if !clocked && self.fixed(ACC_ANTIALIAS_HZ) > 0.0 {
            return Err(invalid("acc_antialias_hz", "filters samples taken at a rate: give the accelerometer a sample_rate_hz"));
        }
        if !clocked && self.acc_bandwidth_hz() == 0.0 && self.terms[ACC_NOISE_DENSITY].bounds().1 > 0.0 {
            return Err(invalid(
                "acc_noise_density",
                "needs a bandwidth: give the accelerometer a sample_rate_hz or a bandwidth_hz",
            ));
        }
        Ok(())
    }

    /// Whether any datasheet term (from [`FIRST_DATASHEET_TERM`] on) differs
    /// from its default, so runs need the time-domain acquisition rather
    /// than the fused paper kernel.
    pub fn needs_acquisition(&self) -> bool {
        TERMS[FIRST_DATASHEET_TERM..]
            .iter()
            .zip(&self.terms[FIRST_DATASHEET_TERM..])
            .any(|(t, d)| *d != Draw::Fixed(t.default))
    }

    /// The sensors of one run: every term in [`TERMS`] order, the drawn
    /// ones from `rng` (a fixed value draws nothing), so the noise that
    /// follows never shifts them.
    pub fn draw(&self, rng: &mut ChaCha8Rng) -> Sensors {
        let mut s = Sensors::default();
        for (t, d) in TERMS.iter().zip(&self.terms) {
            (t.set)(&mut s, d.sample(rng));
        }
        s
    }
}

/// Refuses a plan value outside its term's limit (plan rows bypass the
/// spec's distributions).
pub fn check_drawn(values: &[f64; N_DRAWN]) -> Result<()> {
    for (&k, &v) in DRAWN.iter().zip(values) {
        let t = &TERMS[k];
        if !v.is_finite() {
            return Err(invalid(t.name, format!("must be finite, got {v}")));
        }
        t.limit.check(t.name, v, v)?;
    }
    Ok(())
}

impl Sensors {
    /// These sensors with the drawn terms replaced by `values` (in
    /// [`DRAWN_TERMS`] order), for prescribed designs such as Sobol plans.
    pub fn with_drawn(mut self, values: &[f64; N_DRAWN]) -> Sensors {
        for (&k, &v) in DRAWN.iter().zip(values) {
            (TERMS[k].set)(&mut self, v);
        }
        self
    }

    /// The drawn terms' values, in [`DRAWN_TERMS`] order.
    pub fn drawn(&self) -> [f64; N_DRAWN] {
        DRAWN.map(|k| (TERMS[k].get)(self))
    }
}

/// What the sensors see, per sample: specific force along the body's
/// vertical axis (m/s^2, gravity included) and the true distance from the
/// laser mount to the road (m).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SensorTruth {
    pub specific_force: Vec<f64>,
    pub laser_distance: Vec<f64>,
    /// Specific force along the body's longitudinal (forward) and lateral
    /// (left) axes, m/s^2, which a tilted or cross-axis-sensitive
    /// accelerometer also reads (empty: zero).
    pub longitudinal_force: Vec<f64>,
    pub lateral_force: Vec<f64>,
    /// Macrotexture of the surface under the laser (None: a smooth surface).
    pub texture: Option<crate::texture::Texture>,
    /// Sample times, s, and true distance travelled, m.
    pub time: Vec<f64>,
    pub distance: Vec<f64>,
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

/// The generator of one noise series: a PCG seeded by the next 128 bits of
/// the run's stream, so the series still depends on (seed, run) alone.
pub(crate) fn noise_rng(rng: &mut ChaCha8Rng) -> Pcg64Mcg {
    Pcg64Mcg::new(rng.random::<u128>())
}

/// White noise of standard deviation `sd`, one sample per slot of `out`
/// (nothing drawn when `sd` is 0, so a noiseless sensor leaves the stream
/// of the other untouched).
fn noise_into(sd: f64, rng: &mut ChaCha8Rng, out: &mut [f64]) {
    if sd > 0.0 {
        fill_standard_normals(&mut noise_rng(rng), sd, out);
    } else {
        out.fill(0.0);
    }
}

fn quantise(v: f64, step: f64) -> f64 {
    if step > 0.0 {
        (v / step).round() * step
    } else {
        v
    }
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

/// Distance the encoder reports at each sample, m.
/// (as corrected by the operator's `distance_gain`).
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
    let mut acc_noise = vec![0.0; acc_out.len()];
    noise_into(acc.noise_sd, rng, &mut acc_noise);
    let mut laser_noise = vec![0.0; laser_out.len()];
    noise_into(las.noise_sd, rng, &mut laser_noise);
    let c = &sensors.corrections;
    for ((&f, slot), e) in lagged_force(truth, acc.bandwidth_hz).iter().zip(acc_out.iter_mut()).zip(acc_noise) {
        let (a, clipped) = acc_output(acc, f, e);
        saturated += usize::from(clipped);
        *slot = c.acc(a);
    }
    for ((&h, slot), e) in truth.laser_distance.iter().zip(laser_out.iter_mut()).zip(laser_noise) {
        let (r, clipped) = laser_output(las, h, e);
        out_of_range += usize::from(clipped);
        *slot = c.laser(r);
    }
    (saturated, out_of_range)
}

/// The paper model's accelerometer output for specific force `f` (after
/// the bandwidth lag) and noise `e`, m/s^2, before any correction, and
/// whether it saturated.
#[inline]
pub(crate) fn acc_output(acc: &Accelerometer, f: f64, e: f64) -> (f64, bool) {
    let a = (1.0 + acc.scale_error) * f + acc.bias + e;
    (quantise(a.clamp(-acc.full_scale, acc.full_scale), acc.resolution), a.abs() > acc.full_scale)
}

/// The laser's output for true distance `h` and noise `e`, m, before any
/// correction, and whether it left the measuring range.
#[inline]
pub(crate) fn laser_output(las: &Laser, h: f64, e: f64) -> (f64, bool) {
    let r = (1.0 + las.scale_error) * h + e;
    (quantise(r.clamp(las.range_min, las.range_max), las.resolution), !(las.range_min..=las.range_max).contains(&r))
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

/// Fills lane `lane` of `buf` with white noise of standard deviation `sd`,
/// one sample per slot, exactly as [`read_signals`] draws it (nothing drawn
/// when `sd` is 0).
pub(crate) fn fill_noise<const K: usize>(sd: f64, rng: &mut ChaCha8Rng, buf: &mut [[f64; K]], lane: usize) {
    if sd > 0.0 && K == 1 {
        fill_standard_normals(&mut noise_rng(rng), sd, buf.as_flattened_mut());
    } else if sd > 0.0 {
        for_each_standard_normal(&mut noise_rng(rng), buf.len(), |k, w| buf[k][lane] = sd * w);
    } else {
        buf.iter_mut().for_each(|v| v[lane] = 0.0);
    }
}

/// What the time-domain acquisition ([`crate::acquire`]) gives the chain:
/// one value per output interval `i`, centred on the grid point `i dx` of
/// reported distance.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Intervals {
    /// Mean logged time of the interval's accelerometer samples, s.
    pub time: Vec<f64>,
    /// Reported distance of the grid point, `i dx`, m.
    pub distance: Vec<f64>,
    /// Mean accelerometer reading, m/s^2.
    pub acceleration: Vec<f64>,
    /// Mean of the valid laser readings, m (any finite value where invalid).
    pub laser: Vec<f64>,
    /// Whether the interval had at least one valid laser reading.
    pub valid: Vec<bool>,
    /// Standard deviation of the interval's valid laser readings, m (0 with
    /// one; empty: not known, as for a log's samples). A crack or joint that
    /// covers part of an interval shows here even when its mean hides it.
    pub laser_spread: Vec<f64>,
    /// Raw samples saturated / out of range / dropped out, and raw samples read.
    pub acc_saturated: usize,
    pub laser_out_of_range: usize,
    pub laser_dropped: usize,
    pub raw_samples: usize,
}

/// Each sensor's samples at its own rate, for single measurements.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RawReadings {
    /// Logged accelerometer sample times, s, readings, m/s^2, and the
    /// encoder's reported distance at those times, m.
    pub acc_time: Vec<f64>,
    pub acceleration: Vec<f64>,
    pub distance: Vec<f64>,
    /// Logged laser sample times, s, readings, m, and their validity (a
    /// drop-out has no reading; its slot holds the last valid one).
    pub laser_time: Vec<f64>,
    pub laser: Vec<f64>,
    pub laser_valid: Vec<bool>,
}
