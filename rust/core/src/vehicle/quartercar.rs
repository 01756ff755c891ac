//! The 2-DOF quarter car: sprung and unsprung mass, tyre and suspension each
//! a spring and a damper.

use nalgebra::DMatrix;

use crate::check;
use crate::error::Result;
use crate::vehicle::halfcar::HalfCar;
use crate::vehicle::model::{LinearSystem, SecondOrder, VehicleModel, GRAVITY};

/// Quarter-car parameters, SI units. States are `[xu, xs, xu', xs']`
/// (m, m/s): unsprung (axle) and sprung (body) displacement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuarterCar {
    /// Sprung mass carried by this corner, kg.
    pub ms: f64,
    /// Unsprung mass, kg.
    pub mu: f64,
    /// Suspension stiffness, N/m, and damping, N s/m.
    pub ks: f64,
    pub cs: f64,
    /// Tyre stiffness, N/m, and damping, N s/m.
    pub kt: f64,
    pub ct: f64,
}

impl QuarterCar {
    /// The front corner of the paper's half car: the body's share over the
    /// front axle by the lever rule, `m3 b / (a + b)`.
    pub fn paper_front() -> Self {
        let h = HalfCar::paper();
        QuarterCar {
            ms: h.m3 * h.b / h.wheelbase(),
            mu: h.m1,
            ks: h.kf2,
            cs: h.cf2,
            kt: h.kf1,
            ct: h.cf1,
        }
    }

    pub fn validate(&self) -> Result<()> {
        for (name, v) in [("ms", self.ms), ("mu", self.mu), ("ks", self.ks), ("kt", self.kt)] {
            check::positive(name, v)?;
        }
        check::non_negative("cs", self.cs)?;
        check::non_negative("ct", self.ct)
    }

    pub fn second_order(&self) -> SecondOrder {
        let pattern = |t: f64, s: f64| DMatrix::from_row_slice(2, 2, &[t + s, -s, -s, s]);
        SecondOrder {
            m: DMatrix::from_row_slice(2, 2, &[self.mu, 0.0, 0.0, self.ms]),
            k: pattern(self.kt, self.ks),
            c: pattern(self.ct, self.cs),
            ky: DMatrix::from_row_slice(2, 1, &[self.kt, 0.0]),
            cy: DMatrix::from_row_slice(2, 1, &[self.ct, 0.0]),
        }
    }
}

impl VehicleModel<4, 1> for QuarterCar {
    fn state_names(&self) -> [&'static str; 4] {
        ["xu", "xs", "xu_dot", "xs_dot"]
    }

    fn wheel_lags(&self) -> [f64; 1] {
        [0.0]
    }

    fn derivative(&self, x: &[f64; 4], y: &[f64; 1], ydot: &[f64; 1]) -> [f64; 4] {
        let [xu, xs, vu, vs] = *x;
        let spring = self.ks * (xs - xu) + self.cs * (vs - vu);
        let tyre = self.kt * (xu - y[0]) + self.ct * (vu - ydot[0]);
        [vu, vs, (spring - tyre) / self.mu, -spring / self.ms]
    }

    fn linear_system(&self) -> Option<LinearSystem> {
        self.second_order().to_linear_system().ok()
    }

    fn tyre_forces(&self, x: &[f64; 4], y: &[f64; 1], ydot: &[f64; 1]) -> [f64; 1] {
        let static_load = (self.ms + self.mu) * GRAVITY;
        [static_load + self.kt * (y[0] - x[0]) + self.ct * (ydot[0] - x[2])]
    }

    /// A quarter car has one body point: `offset` is ignored.
    fn body_point(&self, x: &[f64; 4], acc: &[f64], _offset: f64) -> [f64; 3] {
        [x[1], acc[1], 0.0]
    }

    fn suspension_deflections(&self, x: &[f64; 4]) -> [f64; 1] {
        [x[1] - x[0]]
    }
}
