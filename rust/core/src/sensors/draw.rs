//! How a study specifies its sensors: one [`Draw`] per term of
//! [`TERMS`], and the draw of one run's [`Sensors`] from it.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::check;
use crate::error::{invalid, Result};
use crate::sensors::terms::Sensors;
use crate::sensors::terms::{
    Beyond, TermKind, ACC_ANTIALIAS_HZ, ACC_BANDWIDTH_HZ, ACC_NOISE_DENSITY, ACC_SAMPLE_RATE_HZ, ENCODER_SCALE_ERROR, FIRST_DATASHEET_TERM,
    LASER_RANGE_MAX, LASER_RANGE_MIN, LASER_SAMPLE_RATE_HZ, LASER_STANDOFF, N_TERMS, TERMS,
};

/// Standard deviations either side of a Normal's mean that its
/// plausibility covers: 3 hold 99.7 % of the draws.
pub const REACH_SD: f64 = 3.0;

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
            Draw::Fixed(v) => check::finite(name, v),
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

    /// The values the draw reaches in practice, for the plausibility of
    /// its term: a Normal's mean +- [`REACH_SD`] sd (99.7 % of its draws)
    /// within its truncation, else [`Draw::bounds`].
    pub fn reach(&self) -> (f64, f64) {
        match *self {
            Draw::Normal { mean, sd, low, high } => ((mean - REACH_SD * sd).max(low), (mean + REACH_SD * sd).min(high)),
            _ => self.bounds(),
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
            t.check_plausible(d)?;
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

    /// The terms outside their plausible range that are warned about rather
    /// than refused (those fail [`SensorSpec::validate`]): `(term, why)`.
    pub fn warnings(&self) -> Vec<(&'static str, String)> {
        TERMS
            .iter()
            .zip(&self.terms)
            .filter(|(t, _)| t.plausible.beyond == Beyond::Warn)
            .filter_map(|(t, d)| t.implausible(d).map(|why| (t.name, why)))
            .collect()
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
