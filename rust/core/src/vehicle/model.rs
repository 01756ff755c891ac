//! The boundary between vehicle models and integrators.
//!
//! A model is a first-order system `x' = f(x, y, y')` with `S` states driven by
//! `U` road inputs (one per wheel, heights `y` in m and their rates `y'` in m/s).
//! States are deviations from static equilibrium on a flat road at height 0,
//! so gravity does not appear in the equations of motion; it only appears in
//! the reported tyre forces (static load added back).

use nalgebra::{Complex, DMatrix};

use crate::error::{Error, Result};

/// Standard gravity, m/s^2 (the conventional value of the 3rd CGPM, 1901).
pub const GRAVITY: f64 = 9.80665;

/// `x' = A x + B y + E y'` for linear models (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearSystem {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub e: DMatrix<f64>,
}

/// `M q'' + C q' + K q = Ky y + Cy y'`: the mechanical form of a linear model.
#[derive(Debug, Clone, PartialEq)]
pub struct SecondOrder {
    pub m: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub k: DMatrix<f64>,
    pub ky: DMatrix<f64>,
    pub cy: DMatrix<f64>,
}

impl SecondOrder {
    /// State `x = [q, q']`: `A = [[0, I], [-M^-1 K, -M^-1 C]]`,
    /// `B = [[0], [M^-1 Ky]]`, `E = [[0], [M^-1 Cy]]`.
    pub fn to_linear_system(&self) -> Result<LinearSystem> {
        let n = self.m.nrows();
        let u = self.ky.ncols();
        let m_inv = self
            .m
            .clone()
            .try_inverse()
            .ok_or_else(|| Error::Numerical("mass matrix is singular".into()))?;
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((0, n), (n, n)).fill_with_identity();
        a.view_mut((n, 0), (n, n)).copy_from(&(-&m_inv * &self.k));
        a.view_mut((n, n), (n, n)).copy_from(&(-&m_inv * &self.c));
        let mut b = DMatrix::zeros(2 * n, u);
        b.view_mut((n, 0), (n, u)).copy_from(&(&m_inv * &self.ky));
        let mut e = DMatrix::zeros(2 * n, u);
        e.view_mut((n, 0), (n, u)).copy_from(&(&m_inv * &self.cy));
        Ok(LinearSystem { a, b, e })
    }
}

/// A vehicle driven over a road: `S` states, `U` wheels (road inputs).
///
/// Implementors give the physics once as a state derivative; linear models
/// also give their state-space matrices so integrators can precompute a
/// fixed linear map per step size.
pub trait VehicleModel<const S: usize, const U: usize>: Send + Sync {
    /// Names of the states, positions first then rates.
    fn state_names(&self) -> [&'static str; S];

    /// Distance (m) of each wheel behind the leading wheel; the road under
    /// wheel `i` at time `t` is the road at `s_lead(t) - lag[i]`.
    fn wheel_lags(&self) -> [f64; U];

    /// `x'` for state `x`, road heights `y` (m) and road rates `y'` (m/s).
    fn derivative(&self, x: &[f64; S], y: &[f64; U], ydot: &[f64; U]) -> [f64; S];

    /// `Some` for linear models.
    fn linear_system(&self) -> Option<LinearSystem>;

    /// Vertical tyre contact force per wheel (N, positive in compression),
    /// static load included.
    fn tyre_forces(&self, x: &[f64; S], y: &[f64; U], ydot: &[f64; U]) -> [f64; U];

    /// Suspension extension per wheel relative to static equilibrium (m,
    /// positive when the suspension is longer than at rest).
    fn suspension_deflections(&self, x: &[f64; S]) -> [f64; U];

    /// Vertical displacement (m), vertical acceleration (m/s^2) and pitch
    /// (rad) of the body point `offset` m ahead of the centre of gravity,
    /// from state `x` and the accelerations `acc` of the position states.
    fn body_point(&self, x: &[f64; S], acc: &[f64], offset: f64) -> [f64; 3];

    /// As [`VehicleModel::body_point`] for a point also `lateral` m to the
    /// left of the CG, with the roll angle (rad) last; planar models have no
    /// roll and ignore `lateral`.
    fn body_point_lateral(&self, x: &[f64; S], acc: &[f64], offset: f64, lateral: f64) -> [f64; 4] {
        let _ = lateral;
        let [z, zdd, pitch] = self.body_point(x, acc, offset);
        [z, zdd, pitch, 0.0]
    }

    /// State-derivative column of a unit longitudinal acceleration (per
    /// m/s^2) for a body whose CG is `cg_height` m above the road: the
    /// body's inertia `m a_x h` pitches it nose-down under braking. Zero for
    /// models without pitch.
    fn longitudinal_column(&self, cg_height: f64) -> [f64; S] {
        let _ = cg_height;
        [0.0; S]
    }

    /// Static equilibrium on constant road heights `y0`: solves
    /// `A x = -B y0` (the `E` term vanishes as `y0' = 0`).
    fn static_state(&self, y0: &[f64; U]) -> Result<[f64; S]> {
        let sys = self.linear_system().ok_or_else(|| {
            Error::Unsupported("static equilibrium is only defined here for linear models".into())
        })?;
        let rhs = -(&sys.b * nalgebra::DVector::from_column_slice(y0));
        let sol = sys
            .a
            .lu()
            .solve(&rhs)
            .ok_or_else(|| Error::Numerical("state matrix is singular: no static equilibrium".into()))?;
        let mut x = [0.0; S];
        x.copy_from_slice(sol.as_slice());
        Ok(x)
    }
}

/// Eigenvalues of a real square matrix (Schur decomposition).
pub fn eigenvalues(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    a.clone().complex_eigenvalues().iter().copied().collect()
}

/// One oscillatory mode of a linear model: an eigenvalue pair `lambda`,
/// `conj(lambda)` of the state matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// Natural frequency `|lambda| / 2 pi`, Hz.
    pub natural_hz: f64,
    /// Damping ratio `-Re(lambda) / |lambda|`.
    pub damping_ratio: f64,
    /// Damped frequency `Im(lambda) / 2 pi`, Hz (0 for an overdamped pair).
    pub damped_hz: f64,
}

/// Modes of a state matrix in ascending natural frequency. Real eigenvalues
/// (overdamped motion) are paired in order of magnitude.
pub fn modes(a: &DMatrix<f64>) -> Vec<Mode> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let eig = eigenvalues(a);
    let mut out: Vec<Mode> = eig
        .iter()
        .filter(|l| l.im > 0.0)
        .map(|l| Mode {
            natural_hz: l.norm() / two_pi,
            damping_ratio: -l.re / l.norm(),
            damped_hz: l.im / two_pi,
        })
        .collect();
    let mut real: Vec<f64> = eig.iter().filter(|l| l.im == 0.0).map(|l| l.re).collect();
    real.sort_by(|p, q| p.abs().total_cmp(&q.abs()));
    for pair in real.chunks(2) {
        // An overdamped pair s1, s2 has wn = sqrt(s1 s2), zeta = -(s1+s2)/(2 wn).
        let wn = pair.iter().map(|s| s.abs()).product::<f64>().sqrt();
        let zeta = if pair.len() == 2 { -(pair[0] + pair[1]) / (2.0 * wn) } else { 1.0 };
        out.push(Mode { natural_hz: wn / two_pi, damping_ratio: zeta, damped_hz: 0.0 });
    }
    out.sort_by(|p, q| p.natural_hz.total_cmp(&q.natural_hz));
    out
}
