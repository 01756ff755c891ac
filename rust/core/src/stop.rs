//! Cancellation of long core calls: a flag the caller may raise from
//! another thread (the bindings raise it on Ctrl-C), polled by the core
//! between blocks of work, so a call stops within a block of any size of
//! work rather than after the whole of it.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{Error, Result};

/// Work between two polls of a [`Stop`] in the per-sample loops of the
/// calibration checks, samples: at about 7 ns a sample (measured: the
/// flip, 2 x 10^8 samples in 1.4 s), 2^17 samples take about a
/// millisecond, so a stop is seen well within the bindings' 20 ms wait,
/// while the poll (one relaxed load) costs nothing measurable.
pub const POLL_SAMPLES: usize = 1 << 17;

/// A request to stop, as the long calls of the core take it: a `Copy`
/// handle on an optional flag. [`Stop::never`] never stops (for tests,
/// benches and calls that cannot run long).
#[derive(Debug, Clone, Copy, Default)]
pub struct Stop<'a>(Option<&'a AtomicBool>);

impl<'a> Stop<'a> {
    /// A stop that is never requested.
    pub const fn never() -> Stop<'static> {
        Stop(None)
    }

    /// Stops once `flag` is set (by any thread).
    pub fn on(flag: &'a AtomicBool) -> Self {
        Stop(Some(flag))
    }

    /// Whether a stop has been requested.
    #[inline]
    pub fn requested(&self) -> bool {
        self.0.is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// [`Error::Cancelled`] once a stop has been requested.
    #[inline]
    pub fn check(&self) -> Result<()> {
        if self.requested() {
            Err(Error::Cancelled)
        } else {
            Ok(())
        }
    }

    /// The sum of `n` values of `f`, in order (the same bits as
    /// `(0..n).map(|_| f()).sum()`), polling the stop every
    /// [`POLL_SAMPLES`] values.
    pub fn sum(&self, n: usize, mut f: impl FnMut() -> f64) -> Result<f64> {
        // `Sum for Result` folds with the very `Sum for f64` of the plain
        // sum, so the bits are those of the plain sum.
        (0..n)
            .map(|k| {
                if k % POLL_SAMPLES == 0 {
                    self.check()?;
                }
                Ok(f())
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_raised_flag_stops_and_a_sum_keeps_its_bits() {
        let flag = AtomicBool::new(false);
        let stop = Stop::on(&flag);
        assert!(stop.check().is_ok());
        let values: Vec<f64> = (0..1000).map(|k| (k as f64 * 0.37).sin() * 1e-3).collect();
        let mut it = values.iter();
        let plain: f64 = values.iter().sum();
        assert_eq!(stop.sum(values.len(), || *it.next().unwrap()).unwrap().to_bits(), plain.to_bits());
        flag.store(true, Ordering::Relaxed);
        assert_eq!(stop.check(), Err(Error::Cancelled));
        assert_eq!(stop.sum(10, || 1.0), Err(Error::Cancelled));
        assert!(Stop::never().check().is_ok());
    }
}
