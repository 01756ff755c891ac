//! The 4-DOF half car of docs/model.md, section 2 (bounce and pitch of the body,
//! bounce of each axle; point-contact tyres as spring + damper).

use nalgebra::DMatrix;

use crate::check;
use crate::error::Result;
use crate::vehicle::model::{LinearSystem, SecondOrder, VehicleModel, GRAVITY};

/// Half-car parameters, SI units. States are
/// `[x1, x2, x3, theta, x1', x2', x3', theta']` (m, rad, m/s, rad/s):
/// front axle, rear axle, body at the CG, body pitch (positive nose-up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfCar {
    /// Front unsprung mass, kg.
    pub m1: f64,
    /// Rear unsprung mass, kg.
    pub m2: f64,
    /// Sprung mass, kg.
    pub m3: f64,
    /// Body pitch inertia about the CG, kg m^2.
    pub i_pitch: f64,
    /// Front tyre stiffness, N/m, and damping, N s/m.
    pub kf1: f64,
    pub cf1: f64,
    /// Rear tyre stiffness, N/m, and damping, N s/m.
    pub kr1: f64,
    pub cr1: f64,
    /// Front suspension stiffness, N/m, and damping, N s/m.
    pub kf2: f64,
    pub cf2: f64,
    /// Rear suspension stiffness, N/m, and damping, N s/m.
    pub kr2: f64,
    pub cr2: f64,
    /// CG to front axle, m.
    pub a: f64,
    /// CG to rear axle, m.
    pub b: f64,
}

impl HalfCar {
    /// The seed paper's car (its Table 3, after Paulo et al. 2001).
    pub fn paper() -> Self {
        HalfCar {
            m1: 62.2,
            m2: 60.0,
            m3: 1200.0,
            i_pitch: 2100.0,
            kf1: 134_000.0,
            cf1: 700.0,
            kr1: 134_000.0,
            cr1: 700.0,
            kf2: 28_000.0,
            cf2: 2500.0,
            kr2: 21_000.0,
            cr2: 2000.0,
            a: 0.847,
            b: 1.513,
        }
    }

    /// Checks every parameter; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("m1", self.m1),
            ("m2", self.m2),
            ("m3", self.m3),
            ("i_pitch", self.i_pitch),
            // Zero tyre or spring stiffness leaves a mass without a static
            // equilibrium, so stiffnesses must be strictly positive.
            ("kf1", self.kf1),
            ("kr1", self.kr1),
            ("kf2", self.kf2),
            ("kr2", self.kr2),
            ("a", self.a),
            ("b", self.b),
        ] {
            check::positive(name, v)?;
        }
        for (name, v) in [("cf1", self.cf1), ("cr1", self.cr1), ("cf2", self.cf2), ("cr2", self.cr2)] {
            check::non_negative(name, v)?;
        }
        Ok(())
    }

    /// Axle-to-axle distance a + b, m.
    pub fn wheelbase(&self) -> f64 {
        self.a + self.b
    }

    /// Static tyre loads (front, rear), N: each axle's mass plus its share of
    /// the body by the lever rule.
    pub fn static_tyre_loads(&self) -> [f64; 2] {
        let l = self.wheelbase();
        [
            (self.m1 + self.m3 * self.b / l) * GRAVITY,
            (self.m2 + self.m3 * self.a / l) * GRAVITY,
        ]
    }

    /// Suspension forces (front, rear), N, positive when extended (pulls the
    /// axle up and the body down).
    fn suspension_forces(&self, x: &[f64; 8]) -> [f64; 2] {
        let [x1, x2, x3, th, v1, v2, v3, w] = *x;
        [
            self.kf2 * (x3 + self.a * th - x1) + self.cf2 * (v3 + self.a * w - v1),
            self.kr2 * (x3 - self.b * th - x2) + self.cr2 * (v3 - self.b * w - v2),
        ]
    }

    /// Matrices of docs/model.md, section 2 (with the lever arms the paper omits).
    pub fn second_order(&self) -> SecondOrder {
        let (a, b) = (self.a, self.b);
        let pattern = |f1: f64, r1: f64, f2: f64, r2: f64| {
            DMatrix::from_row_slice(
                4,
                4,
                &[
                    f1 + f2, 0.0, -f2, -a * f2,
                    0.0, r1 + r2, -r2, b * r2,
                    -f2, -r2, f2 + r2, a * f2 - b * r2,
                    -a * f2, b * r2, a * f2 - b * r2, a * a * f2 + b * b * r2,
                ],
            )
        };
        let input = |f1: f64, r1: f64| {
            DMatrix::from_row_slice(4, 2, &[f1, 0.0, 0.0, r1, 0.0, 0.0, 0.0, 0.0])
        };
        SecondOrder {
            m: DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
                self.m1,
                self.m2,
                self.m3,
                self.i_pitch,
            ])),
            k: pattern(self.kf1, self.kr1, self.kf2, self.kr2),
            c: pattern(self.cf1, self.cr1, self.cf2, self.cr2),
            ky: input(self.kf1, self.kr1),
            cy: input(self.cf1, self.cr1),
        }
    }
}

impl VehicleModel<8, 2> for HalfCar {
    fn state_names(&self) -> [&'static str; 8] {
        ["x1", "x2", "x3", "theta", "x1_dot", "x2_dot", "x3_dot", "theta_dot"]
    }

    fn wheel_lags(&self) -> [f64; 2] {
        [0.0, self.wheelbase()]
    }

    // Written from the force balance of docs/model.md rather than from the
    // matrices, so the tests comparing the two check one against the other.
    fn derivative(&self, x: &[f64; 8], y: &[f64; 2], ydot: &[f64; 2]) -> [f64; 8] {
        let [ff, fr] = self.suspension_forces(x);
        let [x1, x2, _, _, v1, v2, v3, w] = *x;
        let tyre_f = self.kf1 * (x1 - y[0]) + self.cf1 * (v1 - ydot[0]);
        let tyre_r = self.kr1 * (x2 - y[1]) + self.cr1 * (v2 - ydot[1]);
        // Reciprocals rather than divisions: loop-invariant once inlined into
        // a run, so the per-step cost is multiplications only.
        [
            v1,
            v2,
            v3,
            w,
            (ff - tyre_f) * (1.0 / self.m1),
            (fr - tyre_r) * (1.0 / self.m2),
            -(ff + fr) * (1.0 / self.m3),
            (-self.a * ff + self.b * fr) * (1.0 / self.i_pitch),
        ]
    }

    fn linear_system(&self) -> Option<LinearSystem> {
        // The mass matrix is diagonal with validated positive entries, so the
        // inverse always exists.
        self.second_order().to_linear_system().ok()
    }

    fn tyre_forces(&self, x: &[f64; 8], y: &[f64; 2], ydot: &[f64; 2]) -> [f64; 2] {
        let [sf, sr] = self.static_tyre_loads();
        [
            sf + self.kf1 * (y[0] - x[0]) + self.cf1 * (ydot[0] - x[4]),
            sr + self.kr1 * (y[1] - x[1]) + self.cr1 * (ydot[1] - x[5]),
        ]
    }

    fn body_point(&self, x: &[f64; 8], acc: &[f64], offset: f64) -> [f64; 3] {
        [x[2] + offset * x[3], acc[2] + offset * acc[3], x[3]]
    }

    fn longitudinal_column(&self, cg_height: f64) -> [f64; 8] {
        let mut col = [0.0; 8];
        col[7] = self.m3 * cg_height / self.i_pitch;
        col
    }

    fn suspension_deflections(&self, x: &[f64; 8]) -> [f64; 2] {
        let [x1, x2, x3, th, ..] = *x;
        [x3 + self.a * th - x1, x3 - self.b * th - x2]
    }
}
