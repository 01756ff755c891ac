//! Fixed-step integration of a vehicle model over sampled road inputs.
//!
//! Within each step the road input is a straight line between its samples
//! (so its rate is constant over the step). For a linear model one step is
//! then an exact linear map
//!
//! ```text
//! x[k+1] = Phi x[k] + G0 y[k] + G1 y[k+1]
//! ```
//!
//! whichever method computes it: classical RK4 (the paper's ode4) gives one
//! such map, the exact discretisation (matrix exponential, first-order hold)
//! another. Both are built once per step size and the run is a tight loop.

use std::str::FromStr;

use nalgebra::{Complex, DMatrix};

use crate::stop::{Stop, POLL_SAMPLES};
use crate::check;
use crate::error::{Error, Result};
use crate::vehicle::model::{eigenvalues, VehicleModel};

/// Integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Classical fourth-order Runge-Kutta, fixed step.
    Rk4,
    /// Matrix exponential with a first-order hold: exact for the
    /// piecewise-linear road input, unconditionally stable.
    Exact,
}

impl FromStr for Method {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "rk4" => Ok(Method::Rk4),
            "exact" => Ok(Method::Exact),
            other => Err(crate::error::invalid(
                "method",
                format!("must be \"rk4\" or \"exact\", got {other:?}"),
            )),
        }
    }
}

fn axpy<const S: usize>(x: &[f64; S], h: f64, k: &[f64; S]) -> [f64; S] {
    std::array::from_fn(|i| x[i] + h * k[i])
}

/// One classical RK4 step of length `h` from state `x`, with the road going
/// linearly from `y0` to `y1` over the step. Works for any model, linear or
/// not.
pub fn rk4_step<V, const S: usize, const U: usize>(
    model: &V,
    x: &[f64; S],
    y0: &[f64; U],
    y1: &[f64; U],
    h: f64,
) -> [f64; S]
where
    V: VehicleModel<S, U> + ?Sized,
{
    let ymid: [f64; U] = std::array::from_fn(|i| 0.5 * (y0[i] + y1[i]));
    let ydot: [f64; U] = std::array::from_fn(|i| (y1[i] - y0[i]) / h);
    let k1 = model.derivative(x, y0, &ydot);
    let k2 = model.derivative(&axpy(x, 0.5 * h, &k1), &ymid, &ydot);
    let k3 = model.derivative(&axpy(x, 0.5 * h, &k2), &ymid, &ydot);
    let k4 = model.derivative(&axpy(x, h, &k3), y1, &ydot);
    std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// RK4's amplification factor for `z = h lambda`.
fn rk4_gain(z: Complex<f64>) -> f64 {
    let z2 = z * z;
    (Complex::new(1.0, 0.0) + z + z2 / 2.0 + z2 * z / 6.0 + z2 * z2 / 24.0).norm()
}

/// Slack on `|R(h lambda)| <= 1` so that round-off in the eigenvalues does
/// not reject a marginal (undamped) mode.
const STABILITY_SLACK: f64 = 1e-12;

fn rk4_stable(eigs: &[Complex<f64>], h: f64) -> bool {
    eigs.iter().all(|&l| rk4_gain(l * h) <= 1.0 + STABILITY_SLACK)
}

/// Largest step (s) for which RK4 is stable on every eigenvalue, found by a
/// scan for the first unstable step followed by bisection. Infinite when no
/// eigenvalue limits the step (all zero).
pub fn rk4_max_stable_step(eigs: &[Complex<f64>]) -> f64 {
    let lmax = eigs.iter().map(|l| l.norm()).fold(0.0, f64::max);
    if lmax == 0.0 {
        return f64::INFINITY;
    }
    // RK4's stability region lies inside |z| < 2.9, so 3/|lambda|max is
    // always unstable; scanning up to it finds the first boundary crossing.
    let h_end = 3.0 / lmax;
    let scan = 600;
    let mut lo = 0.0;
    let mut hi = h_end;
    for i in 1..=scan {
        let h = h_end * i as f64 / scan as f64;
        if !rk4_stable(eigs, h) {
            hi = h;
            break;
        }
        lo = h;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if rk4_stable(eigs, mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The fixed linear map of one step, stored by columns so the step is a sum
/// of scaled columns.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteMap<const S: usize, const U: usize> {
    phi: [[f64; S]; S],
    g0: [[f64; S]; U],
    g1: [[f64; S]; U],
    dt: f64,
    method: Method,
}

impl<const S: usize, const U: usize> DiscreteMap<S, U> {
    /// Builds the map of `method` for step `dt` (s). RK4 steps outside the
    /// stability region are refused with the largest stable step.
    pub fn new<V: VehicleModel<S, U> + ?Sized>(model: &V, dt: f64, method: Method) -> Result<Self> {
        Self::with_substeps(model, dt, method, 1)
    }

    /// As [`DiscreteMap::new`], with each RK4 step of `dt` split into
    /// `substeps` RK4 steps of `dt / substeps` (the road still linear over
    /// `dt`). The composition is folded into one map, so a run costs the same
    /// whatever `substeps` is; RK4's error falls as `substeps^-4`. The exact
    /// method takes only `substeps = 1`.
    pub fn with_substeps<V: VehicleModel<S, U> + ?Sized>(
        model: &V,
        dt: f64,
        method: Method,
        substeps: usize,
    ) -> Result<Self> {
        check::positive("dt", dt)?;
        if substeps == 0 || substeps > 10_000 {
            return Err(crate::error::invalid("substeps", format!("must be 1 to 10000, got {substeps}")));
        }
        if method == Method::Exact && substeps != 1 {
            return Err(crate::error::invalid(
                "substeps",
                "the exact method is exact at any step; substeps applies to rk4 only",
            ));
        }
        let sys = model.linear_system().ok_or_else(|| {
            Error::Unsupported(
                "a precomputed step map needs a linear model; step nonlinear models with rk4_step"
                    .into(),
            )
        })?;
        match method {
            Method::Rk4 => {
                let eigs = eigenvalues(&sys.a);
                let h = dt / substeps as f64;
                if !rk4_stable(&eigs, h) {
                    let lmax = eigs.iter().map(|l| l.norm()).fold(0.0, f64::max);
                    return Err(Error::UnstableStep {
                        dt: h,
                        h_lambda_max: h * lmax,
                        max_stable_dt: rk4_max_stable_step(&eigs),
                    });
                }
                Ok(Self::rk4_map(model, dt, substeps))
            }
            Method::Exact => Self::exact_map(&sys.a, &sys.b, &sys.e, dt),
        }
    }

    /// RK4 is linear in (x0, y0, y1) for a linear model, so stepping unit
    /// vectors yields the columns of its map exactly.
    fn rk4_map<V: VehicleModel<S, U> + ?Sized>(model: &V, dt: f64, substeps: usize) -> Self {
        let h = dt / substeps as f64;
        let run = |x0: [f64; S], u0: [f64; U], u1: [f64; U]| {
            let at = |j: usize| -> [f64; U] {
                let w = j as f64 / substeps as f64;
                std::array::from_fn(|i| (1.0 - w) * u0[i] + w * u1[i])
            };
            (0..substeps).fold(x0, |x, j| rk4_step(model, &x, &at(j), &at(j + 1), h))
        };
        let zx = [0.0; S];
        let zu = [0.0; U];
        let unit_x = |j: usize| std::array::from_fn::<f64, S, _>(|i| (i == j) as u8 as f64);
        let unit_u = |j: usize| std::array::from_fn::<f64, U, _>(|i| (i == j) as u8 as f64);
        DiscreteMap {
            phi: std::array::from_fn(|j| run(unit_x(j), zu, zu)),
            g0: std::array::from_fn(|j| run(zx, unit_u(j), zu)),
            g1: std::array::from_fn(|j| run(zx, zu, unit_u(j))),
            dt,
            method: Method::Rk4,
        }
    }

    fn exact_map(a: &DMatrix<f64>, b: &DMatrix<f64>, e: &DMatrix<f64>, dt: f64) -> Result<Self> {
        let (phi, g0, g1) = foh_discretise(a, b, e, dt)?;
        Ok(DiscreteMap {
            phi: std::array::from_fn(|j| std::array::from_fn(|i| phi[(i, j)])),
            g0: std::array::from_fn(|j| std::array::from_fn(|i| g0[(i, j)])),
            g1: std::array::from_fn(|j| std::array::from_fn(|i| g1[(i, j)])),
            dt,
            method: Method::Exact,
        })
    }

    pub fn dt(&self) -> f64 {
        self.dt
    }

    pub fn method(&self) -> Method {
        self.method
    }

    /// `(Phi, G0, G1)` as dense matrices (for inspection and tests).
    pub fn matrices(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let cols = |c: &[[f64; S]]| DMatrix::from_fn(S, c.len(), |i, j| c[j][i]);
        (cols(&self.phi), cols(&self.g0), cols(&self.g1))
    }

    /// Largest eigenvalue magnitude of `Phi`: below 1 for a stable step.
    pub fn spectral_radius(&self) -> f64 {
        eigenvalues(&self.matrices().0).iter().map(|l| l.norm()).fold(0.0, f64::max)
    }

    /// One step.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // index loops over fixed sizes vectorise best
    pub fn step(&self, x: &[f64; S], y0: &[f64; U], y1: &[f64; U]) -> [f64; S] {
        // The input terms do not depend on the state, so they start the sum
        // and stay off the step-to-step dependency chain.
        let mut acc = [0.0; S];
        for j in 0..U {
            for i in 0..S {
                acc[i] += self.g0[j][i] * y0[j] + self.g1[j][i] * y1[j];
            }
        }
        // Two partial sums halve the length of the dependent add chain.
        let mut odd = [0.0; S];
        for j in (0..S).step_by(2) {
            for i in 0..S {
                acc[i] += self.phi[j][i] * x[j];
            }
            if j + 1 < S {
                for i in 0..S {
                    odd[i] += self.phi[j + 1][i] * x[j + 1];
                }
            }
        }
        std::array::from_fn(|i| acc[i] + odd[i])
    }

    /// Runs from `x0` over `inputs` (one row of wheel heights per sample)
    /// into `states` (same length; `states[0] = x0`), polling `stop` every
    /// [`POLL_SAMPLES`] steps.
    pub fn integrate(&self, x0: &[f64; S], inputs: &[[f64; U]], states: &mut [[f64; S]], stop: Stop<'_>) -> Result<()> {
        if states.len() != inputs.len() {
            return Err(Error::Shape {
                name: "states".into(),
                reason: format!("needs {} rows, has {}", inputs.len(), states.len()),
            });
        }
        let Some(first) = states.first_mut() else { return Ok(()) };
        *first = *x0;
        for k in 1..inputs.len() {
            if k % POLL_SAMPLES == 0 {
                stop.check()?;
            }
            states[k] = self.step(&states[k - 1], &inputs[k - 1], &inputs[k]);
        }
        Ok(())
    }
}

/// Exact discretisation of `x' = A x + B u + E u'` for an input linear over
/// each step of `dt` (first-order hold): returns `(Phi, G0, G1)` with
/// `x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1]`.
///
/// With `u(t) = u0 + w t` over the step, the augmented system
/// `[x, u, w]' = [[A, B, E], [0, 0, I], [0, 0, 0]] [x, u, w]` is autonomous,
/// so `x(h) = Phi x0 + P u0 + Q w` from one matrix exponential; `w = (u1 -
/// u0)/h` gives `G0 = P - Q/h`, `G1 = Q/h`.
pub fn foh_discretise(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    e: &DMatrix<f64>,
    dt: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    let (s, u) = (a.nrows(), b.ncols());
    let n = s + 2 * u;
    let mut aug = DMatrix::zeros(n, n);
    aug.view_mut((0, 0), (s, s)).copy_from(a);
    aug.view_mut((0, s), (s, u)).copy_from(b);
    aug.view_mut((0, s + u), (s, u)).copy_from(e);
    aug.view_mut((s, s + u), (u, u)).fill_with_identity();
    let ex = (aug * dt).exp();
    if ex.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numerical("matrix exponential overflowed".into()));
    }
    let phi = ex.view((0, 0), (s, s)).into_owned();
    let p = ex.view((0, s), (s, u)).into_owned();
    let q = ex.view((0, s + u), (s, u)).into_owned() / dt;
    Ok((phi, p - &q, q))
}
