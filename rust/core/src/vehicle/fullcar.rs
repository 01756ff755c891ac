//! The 7-DOF full car: body bounce, pitch and roll; four unsprung masses;
//! spring and damper suspensions with optional anti-roll bars; point-contact
//! tyres as spring and damper. Optional nonlinear effects (tyre lift-off,
//! bump and rebound stops, a progressive damper) make the model nonlinear;
//! then only RK4 stepping of [`VehicleModel::derivative`] applies.
//!
//! States `[zs, theta, phi, z_fl, z_fr, z_rl, z_rr]` and their rates (m, rad,
//! m/s, rad/s): body bounce at the CG, pitch (positive nose-up), roll
//! (positive left side up), the unsprung masses. Wheels are front left,
//! front right, rear left, rear right, at `x = a, a, -b, -b` ahead of the CG
//! and `y = +tf/2, -tf/2, +tr/2, -tr/2` to the left of it; the body point
//! above a wheel moves by `zs + x theta + y phi`.

use nalgebra::{DMatrix, DVector};

use crate::check;
use crate::error::{invalid, Result};
use crate::vehicle::model::{LinearSystem, SecondOrder, VehicleModel, GRAVITY};

/// Switchable nonlinear effects. The default (all off) leaves the model
/// linear.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Nonlinear {
    /// A tyre pushes but never pulls: its force is clipped at zero, and the
    /// wheel leaves the road while it would be negative.
    pub lift_off: bool,
    /// Bump stop: compression beyond `bump_gap` (m, from the static
    /// position) meets an extra stiffness `bump_stiffness` (N/m); 0: none.
    pub bump_gap: f64,
    pub bump_stiffness: f64,
    /// Rebound stop: extension beyond `rebound_gap` (m) meets
    /// `rebound_stiffness` (N/m); 0: none.
    pub rebound_gap: f64,
    pub rebound_stiffness: f64,
    /// Progressive damper: force `c v + damper_quadratic * c * v |v|` (the
    /// quadratic term per unit linear damping, s/m); 0: linear damper.
    pub damper_quadratic: f64,
}

impl Nonlinear {
    pub fn is_linear(&self) -> bool {
        !self.lift_off && self.bump_stiffness == 0.0 && self.rebound_stiffness == 0.0 && self.damper_quadratic == 0.0
    }

    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("bump_gap", self.bump_gap),
            ("bump_stiffness", self.bump_stiffness),
            ("rebound_gap", self.rebound_gap),
            ("rebound_stiffness", self.rebound_stiffness),
            ("damper_quadratic", self.damper_quadratic),
        ] {
            check::non_negative(name, v)?;
        }
        Ok(())
    }

    /// Extra suspension force (extension positive) of the stops at
    /// extension `d` (m).
    fn stops(&self, d: f64) -> f64 {
        let mut f = 0.0;
        if self.bump_stiffness > 0.0 && d < -self.bump_gap {
            f += self.bump_stiffness * (d + self.bump_gap);
        }
        if self.rebound_stiffness > 0.0 && d > self.rebound_gap {
            f += self.rebound_stiffness * (d - self.rebound_gap);
        }
        f
    }
}

/// Full-car parameters, SI units; per-wheel values are for one wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FullCar {
    /// Sprung mass, kg; pitch and roll inertia about the CG, kg m^2.
    pub ms: f64,
    pub i_pitch: f64,
    pub i_roll: f64,
    /// CG to front / rear axle, m; front / rear track width, m.
    pub a: f64,
    pub b: f64,
    pub track_front: f64,
    pub track_rear: f64,
    /// Unsprung mass per wheel, kg.
    pub mu_front: f64,
    pub mu_rear: f64,
    /// Tyre stiffness (N/m) and damping (N s/m) per wheel.
    pub kt_front: f64,
    pub ct_front: f64,
    pub kt_rear: f64,
    pub ct_rear: f64,
    /// Suspension stiffness (N/m) and damping (N s/m) per wheel.
    pub ks_front: f64,
    pub cs_front: f64,
    pub ks_rear: f64,
    pub cs_rear: f64,
    /// Anti-roll bar as a wheel rate, N/m: force `k (d_left - d_right)` on
    /// the left suspension and its opposite on the right; 0: none.
    pub arb_front: f64,
    pub arb_rear: f64,
    pub nonlinear: Nonlinear,
}

const WHEELS: usize = 4;

impl FullCar {
    /// A full car derived from the seed paper's half car: the same body
    /// (1200 kg, pitch inertia 2100 kg m^2, a = 0.847 m, b = 1.513 m) with
    /// each axle's unsprung mass, tyre and suspension split equally between
    /// its two wheels, so that on equal left and right tracks it moves as
    /// the half car. The paper gives no roll data; assumed: roll inertia
    /// 450 kg m^2, track widths 1.45 m, no anti-roll bars.
    pub fn paper() -> Self {
        FullCar {
            ms: 1200.0,
            i_pitch: 2100.0,
            i_roll: 450.0,
            a: 0.847,
            b: 1.513,
            track_front: 1.45,
            track_rear: 1.45,
            mu_front: 31.1,
            mu_rear: 30.0,
            kt_front: 67_000.0,
            ct_front: 350.0,
            kt_rear: 67_000.0,
            ct_rear: 350.0,
            ks_front: 14_000.0,
            cs_front: 1250.0,
            ks_rear: 10_500.0,
            cs_rear: 1000.0,
            arb_front: 0.0,
            arb_rear: 0.0,
            nonlinear: Nonlinear::default(),
        }
    }

    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("ms", self.ms),
            ("i_pitch", self.i_pitch),
            ("i_roll", self.i_roll),
            ("a", self.a),
            ("b", self.b),
            ("track_front", self.track_front),
            ("track_rear", self.track_rear),
            ("mu_front", self.mu_front),
            ("mu_rear", self.mu_rear),
            ("kt_front", self.kt_front),
            ("kt_rear", self.kt_rear),
            ("ks_front", self.ks_front),
            ("ks_rear", self.ks_rear),
        ] {
            check::positive(name, v)?;
        }
        for (name, v) in [
            ("ct_front", self.ct_front),
            ("ct_rear", self.ct_rear),
            ("cs_front", self.cs_front),
            ("cs_rear", self.cs_rear),
            ("arb_front", self.arb_front),
            ("arb_rear", self.arb_rear),
        ] {
            check::non_negative(name, v)?;
        }
        self.nonlinear.validate()
    }

    pub fn wheelbase(&self) -> f64 {
        self.a + self.b
    }

    /// Position of each wheel: (ahead of the CG, left of the CG), m.
    pub fn wheel_positions(&self) -> [(f64, f64); WHEELS] {
        let (hf, hr) = (0.5 * self.track_front, 0.5 * self.track_rear);
        [(self.a, hf), (self.a, -hf), (-self.b, hr), (-self.b, -hr)]
    }

    fn per_wheel(&self, front: f64, rear: f64) -> [f64; WHEELS] {
        [front, front, rear, rear]
    }

    /// Static tyre load per wheel, N: the wheel's mass plus its share of the
    /// body (lever rule lengthwise, halves across).
    pub fn static_tyre_loads(&self) -> [f64; WHEELS] {
        let l = self.wheelbase();
        let f = 0.5 * (self.ms * self.b / l) + self.mu_front;
        let r = 0.5 * (self.ms * self.a / l) + self.mu_rear;
        [f * GRAVITY, f * GRAVITY, r * GRAVITY, r * GRAVITY]
    }

    /// Suspension extension per wheel (m) and its rate (m/s).
    fn deflections(&self, x: &[f64; 14]) -> ([f64; WHEELS], [f64; WHEELS]) {
        let p = self.wheel_positions();
        let d = std::array::from_fn(|i| x[0] + p[i].0 * x[1] + p[i].1 * x[2] - x[3 + i]);
        let v = std::array::from_fn(|i| x[7] + p[i].0 * x[8] + p[i].1 * x[9] - x[10 + i]);
        (d, v)
    }

    /// Suspension force per wheel, N, positive when extended (pulls the
    /// wheel up and the body down): spring, damper, anti-roll bar, stops.
    fn suspension_forces(&self, x: &[f64; 14]) -> [f64; WHEELS] {
        let (d, v) = self.deflections(x);
        let ks = self.per_wheel(self.ks_front, self.ks_rear);
        let cs = self.per_wheel(self.cs_front, self.cs_rear);
        let arb = [
            self.arb_front * (d[0] - d[1]),
            self.arb_front * (d[1] - d[0]),
            self.arb_rear * (d[2] - d[3]),
            self.arb_rear * (d[3] - d[2]),
        ];
        let q = self.nonlinear.damper_quadratic;
        std::array::from_fn(|i| {
            ks[i] * d[i] + cs[i] * v[i] * (1.0 + q * v[i].abs()) + arb[i] + self.nonlinear.stops(d[i])
        })
    }

    /// Tyre force per wheel beyond its static load, N (compression
    /// positive); with lift-off the total never goes below zero.
    fn dynamic_tyre_forces(&self, x: &[f64; 14], y: &[f64; WHEELS], ydot: &[f64; WHEELS]) -> [f64; WHEELS] {
        let kt = self.per_wheel(self.kt_front, self.kt_rear);
        let ct = self.per_wheel(self.ct_front, self.ct_rear);
        let w = self.static_tyre_loads();
        std::array::from_fn(|i| {
            let f = kt[i] * (y[i] - x[3 + i]) + ct[i] * (ydot[i] - x[10 + i]);
            if self.nonlinear.lift_off {
                (w[i] + f).max(0.0) - w[i]
            } else {
                f
            }
        })
    }

    /// The model without its nonlinear effects.
    pub fn linear_part(&self) -> FullCar {
        FullCar { nonlinear: Nonlinear::default(), ..*self }
    }

    /// `M q'' + C q' + K q = Ky y + Cy y'`, assembled element by element from
    /// the deflection each spring sees (`K = sum k g g^T` with `g` the
    /// gradient of the deflection), independently of [`Self::derivative`].
    pub fn second_order(&self) -> SecondOrder {
        let p = self.wheel_positions();
        let mut k = DMatrix::<f64>::zeros(7, 7);
        let mut c = DMatrix::<f64>::zeros(7, 7);
        let mut ky = DMatrix::<f64>::zeros(7, WHEELS);
        let mut cy = DMatrix::<f64>::zeros(7, WHEELS);
        let gradient = |i: usize| {
            let mut g = DVector::<f64>::zeros(7);
            g[0] = 1.0;
            g[1] = p[i].0;
            g[2] = p[i].1;
            g[3 + i] = -1.0;
            g
        };
        let (ks, cs) = (self.per_wheel(self.ks_front, self.ks_rear), self.per_wheel(self.cs_front, self.cs_rear));
        let (kt, ct) = (self.per_wheel(self.kt_front, self.kt_rear), self.per_wheel(self.ct_front, self.ct_rear));
        for i in 0..WHEELS {
            let g = gradient(i);
            k += ks[i] * &g * g.transpose();
            c += cs[i] * &g * g.transpose();
            k[(3 + i, 3 + i)] += kt[i];
            c[(3 + i, 3 + i)] += ct[i];
            ky[(3 + i, i)] = kt[i];
            cy[(3 + i, i)] = ct[i];
        }
        for (kbar, l, r) in [(self.arb_front, 0, 1), (self.arb_rear, 2, 3)] {
            let g = gradient(l) - gradient(r);
            k += kbar * &g * g.transpose();
        }
        let m = DMatrix::from_diagonal(&DVector::from_vec(vec![
            self.ms,
            self.i_pitch,
            self.i_roll,
            self.mu_front,
            self.mu_front,
            self.mu_rear,
            self.mu_rear,
        ]));
        SecondOrder { m, c, k, ky, cy }
    }

    /// Vertical displacement (m), vertical acceleration (m/s^2), pitch and
    /// roll (rad) of the body point `offset` m ahead of and `lateral` m to
    /// the left of the CG.
    pub fn body_point_at(&self, x: &[f64; 14], acc: &[f64], offset: f64, lateral: f64) -> [f64; 4] {
        [
            x[0] + offset * x[1] + lateral * x[2],
            acc[0] + offset * acc[1] + lateral * acc[2],
            x[1],
            x[2],
        ]
    }
}

impl VehicleModel<14, 4> for FullCar {
    fn state_names(&self) -> [&'static str; 14] {
        [
            "zs", "theta", "phi", "z_fl", "z_fr", "z_rl", "z_rr",
            "zs_dot", "theta_dot", "phi_dot", "z_fl_dot", "z_fr_dot", "z_rl_dot", "z_rr_dot",
        ]
    }

    fn wheel_lags(&self) -> [f64; 4] {
        let l = self.wheelbase();
        [0.0, 0.0, l, l]
    }

    // From the force balance on each body; the tests hold it to the
    // assembled matrices of `second_order`.
    fn derivative(&self, x: &[f64; 14], y: &[f64; 4], ydot: &[f64; 4]) -> [f64; 14] {
        let s = self.suspension_forces(x);
        let t = self.dynamic_tyre_forces(x, y, ydot);
        let p = self.wheel_positions();
        let mu = self.per_wheel(self.mu_front, self.mu_rear);
        let mut out = [0.0; 14];
        out[..7].copy_from_slice(&x[7..]);
        out[7] = -(s[0] + s[1] + s[2] + s[3]) / self.ms;
        out[8] = -(0..WHEELS).map(|i| p[i].0 * s[i]).sum::<f64>() / self.i_pitch;
        out[9] = -(0..WHEELS).map(|i| p[i].1 * s[i]).sum::<f64>() / self.i_roll;
        for i in 0..WHEELS {
            out[10 + i] = (s[i] + t[i]) / mu[i];
        }
        out
    }

    fn linear_system(&self) -> Option<LinearSystem> {
        if !self.nonlinear.is_linear() {
            return None;
        }
        self.second_order().to_linear_system().ok()
    }

    fn tyre_forces(&self, x: &[f64; 14], y: &[f64; 4], ydot: &[f64; 4]) -> [f64; 4] {
        let w = self.static_tyre_loads();
        let t = self.dynamic_tyre_forces(x, y, ydot);
        std::array::from_fn(|i| w[i] + t[i])
    }

    fn suspension_deflections(&self, x: &[f64; 14]) -> [f64; 4] {
        self.deflections(x).0
    }

    fn body_point(&self, x: &[f64; 14], acc: &[f64], offset: f64) -> [f64; 3] {
        let [z, zdd, pitch, _] = self.body_point_at(x, acc, offset, 0.0);
        [z, zdd, pitch]
    }

    fn body_point_lateral(&self, x: &[f64; 14], acc: &[f64], offset: f64, lateral: f64) -> [f64; 4] {
        self.body_point_at(x, acc, offset, lateral)
    }

    fn longitudinal_column(&self, cg_height: f64) -> [f64; 14] {
        let mut col = [0.0; 14];
        col[8] = self.ms * cg_height / self.i_pitch;
        col
    }

    // The nonlinear effects are all inactive at rest (stops have gaps, the
    // damper is still, tyres are loaded), so the linear part's equilibrium
    // is the model's.
    fn static_state(&self, y0: &[f64; 4]) -> Result<[f64; 14]> {
        let lin = self.linear_part();
        let sys = lin.linear_system().ok_or_else(|| invalid("vehicle", "linear part is singular"))?;
        let rhs = -(&sys.b * DVector::from_column_slice(y0));
        let sol = sys
            .a
            .lu()
            .solve(&rhs)
            .ok_or_else(|| crate::error::Error::Numerical("state matrix is singular: no static equilibrium".into()))?;
        Ok(std::array::from_fn(|i| sol[i]))
    }
}
