//! The concrete sensors of one run: a vertical accelerometer and a laser
//! height sensor at one point of the body, a distance encoder that
//! triggers the samples, and the corrections the operator's software
//! applies to their readings.

use std::f64::consts::PI;

use crate::check;
use crate::error::Result;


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

impl Encoder {
    /// The distance one pulse counts, m: the rolling circumference over the
    /// pulses per revolution (0: continuous distance).
    pub fn pulse_m(&self) -> f64 {
        if self.pulses_per_rev > 0.0 {
            2.0 * PI * self.tyre_radius_m / self.pulses_per_rev
        } else {
            0.0
        }
    }
}

/// The corrections an operator's software applies to the readings, after
/// the sensor (after saturation and quantisation), as a calibration
/// ([`crate::protocols::calibration`]) estimates them. The default is the identity,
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

/// A reading as the operator's software corrects it: `(reading - offset)
/// gain`. The one formula of every reading path (the fused kernel applies
/// it per lane).
#[inline(always)]
pub fn correct(reading: f64, offset: f64, gain: f64) -> f64 {
    (reading - offset) * gain
}

/// The paper encoder's reported distance at true distance `s`, m, for the
/// distance key `(scale_error, distance_gain)` ([`Sensors::distance_key`]).
#[inline(always)]
pub fn reported(s: f64, (scale_error, distance_gain): (f64, f64)) -> f64 {
    s * (1.0 + scale_error) * distance_gain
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
        correct(reading, self.acc_offset, self.acc_gain)
    }

    /// The corrected laser reading, m.
    #[inline(always)]
    pub fn laser(&self, reading: f64) -> f64 {
        correct(reading, self.laser_offset, self.laser_gain)
    }

    /// Refuses corrections that are not finite or whose gains are not
    /// positive, naming the field.
    pub fn validate(&self) -> Result<()> {
        check::finite("acc_offset", self.acc_offset)?;
        check::finite("laser_offset", self.laser_offset)?;
        check::positive("acc_gain", self.acc_gain)?;
        check::positive("laser_gain", self.laser_gain)?;
        check::positive("distance_gain", self.distance_gain)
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
        reported(s, self.distance_key())
    }

    /// What sets a triggered record's sample grid: the encoder's scale
    /// error and the distance correction.
    #[inline]
    pub fn distance_key(&self) -> (f64, f64) {
        (self.encoder.scale_error, self.corrections.distance_gain)
    }
}
