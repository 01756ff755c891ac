//! Pavement macrotexture under a laser: a periodic tile of surface heights
//! on a fine grid, which the laser's spot averages.

use crate::check;
use crate::error::{invalid, Result};

/// Surface macrotexture as a periodic tile: `heights[k]` (m) at `k * dx`
/// (m) along travel, repeating every `heights.len() * dx` metres. Positive
/// heights rise towards the sensor. Added to the road under the laser only:
/// the reference profile excludes texture (wavelengths under 50 mm, ISO
/// 13473-1), as a tyre bridges it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Texture {
    pub dx: f64,
    pub heights: Vec<f64>,
}

impl Texture {
    pub fn new(dx: f64, heights: Vec<f64>) -> Result<Self> {
        check::positive("texture_dx", dx)?;
        if heights.len() < 2 {
            return Err(invalid("texture", format!("needs at least 2 samples, got {}", heights.len())));
        }
        check::all_finite("texture", &heights)?;
        Ok(Texture { dx, heights })
    }

    /// Length of the tile, m.
    pub fn period(&self) -> f64 {
        self.heights.len() as f64 * self.dx
    }

    /// The tile as a uniform spot of length `spot_m` (m) sees it: at each
    /// grid point the mean height over `[x - spot_m/2, x + spot_m/2]`, the
    /// exact integral of the tile's linear interpolation (circular, so a spot
    /// may span the seam or several periods). A spot of 0 is a point.
    pub fn spot_averaged(&self, spot_m: f64) -> Texture {
        if spot_m <= 0.0 || self.heights.is_empty() {
            return self.clone();
        }
        let n = self.heights.len();
        let h = |k: usize| self.heights[k % n];
        // cum[k]: integral of the interpolant from 0 to k dx (trapezoids are
        // exact for linear pieces).
        let mut cum = Vec::with_capacity(n + 1);
        cum.push(0.0);
        for k in 0..n {
            cum.push(cum[k] + 0.5 * self.dx * (h(k) + h(k + 1)));
        }
        let whole = cum[n];
        let integral = |u: f64| -> f64 {
            let periods = (u / self.period()).floor();
            let r = u - periods * self.period();
            let k = ((r / self.dx).floor() as usize).min(n - 1);
            let t = r - k as f64 * self.dx;
            let slope = (h(k + 1) - h(k)) / self.dx;
            periods * whole + cum[k] + h(k) * t + 0.5 * slope * t * t
        };
        let half = 0.5 * spot_m;
        let heights = (0..n)
            .map(|k| {
                let x = k as f64 * self.dx;
                (integral(x + half) - integral(x - half)) / spot_m
            })
            .collect();
        Texture { dx: self.dx, heights }
    }
}
