//! The argument checks every public entry point of the core makes, each
//! refusing with an [`Error`] that names the parameter, in one wording, so
//! that a message reads the same whichever part of the core refused.

use crate::error::{invalid, Error, Result};

/// `value` must be finite.
pub fn finite(name: &str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(invalid(name, format!("must be finite, got {value}")))
    }
}

/// `value` must be finite and strictly positive.
pub fn positive(name: &str, value: f64) -> Result<()> {
    finite(name, value)?;
    if value <= 0.0 {
        return Err(invalid(name, format!("must be positive, got {value}")));
    }
    Ok(())
}

/// `value` must be finite and not negative.
pub fn non_negative(name: &str, value: f64) -> Result<()> {
    finite(name, value)?;
    if value < 0.0 {
        return Err(invalid(name, format!("must not be negative, got {value}")));
    }
    Ok(())
}

/// A count must be at least 1.
pub fn at_least_one(name: &str, n: usize) -> Result<()> {
    if n == 0 {
        return Err(invalid(name, "must be at least 1"));
    }
    Ok(())
}

/// Every sample of `v` must be finite.
pub fn all_finite(name: &str, v: &[f64]) -> Result<()> {
    match crate::simd::widest(#[inline(always)] || first_bad_block(v)) {
        Some(b) => {
            let k = v[b * BLOCK..].iter().position(|x| !x.is_finite()).unwrap_or(0);
            Err(invalid(name, format!("not finite at sample {}", b * BLOCK + k)))
        }
        None => Ok(()),
    }
}

/// The exponent bits of an `f64`: all set in a value that is not finite
/// (an infinity or a NaN), the one test of finiteness on bits.
pub(crate) const EXPONENT_BITS: u64 = 0x7ff0_0000_0000_0000;

/// Samples [`first_bad_block`] tests at a time.
const BLOCK: usize = 64;

/// The first block of [`BLOCK`] samples holding a value that is not
/// finite (exponent bits all set): whole blocks tested without an early
/// exit go through vector instructions.
#[inline(always)]
fn first_bad_block(v: &[f64]) -> Option<usize> {
    v.chunks(BLOCK).position(|block| block.iter().fold(0u64, |bad, x| bad | u64::from(x.to_bits() & EXPONENT_BITS == EXPONENT_BITS)) != 0)
}

/// `v` must hold `n` samples, every one finite.
pub fn series(name: &str, v: &[f64], n: usize) -> Result<()> {
    if v.len() != n {
        return Err(Error::Shape { name: name.into(), reason: format!("has {} samples, expected {n}", v.len()) });
    }
    all_finite(name, v)
}

/// `v` must not decrease from sample to sample (equal values: a standstill).
pub fn non_decreasing(name: &str, v: &[f64]) -> Result<()> {
    if let Some(k) = v.windows(2).position(|w| w[1] < w[0]) {
        return Err(invalid(name, format!("must not decrease; sample {} is below sample {k}", k + 1)));
    }
    Ok(())
}

/// `v` must increase strictly from sample to sample.
pub fn increasing(name: &str, v: &[f64]) -> Result<()> {
    if let Some(k) = v.windows(2).position(|w| w[1] <= w[0]) {
        return Err(invalid(name, format!("must be strictly increasing; sample {} does not follow sample {k}", k + 1)));
    }
    Ok(())
}
