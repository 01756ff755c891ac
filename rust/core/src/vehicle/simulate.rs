//! A whole run: static equilibrium on the first road heights, integration,
//! then the derived outputs (accelerations, tyre forces, deflections).

use crate::stop::{Stop, POLL_SAMPLES};
use crate::check;
use crate::error::{Error, Result};
use crate::vehicle::integrate::{DiscreteMap, Method};
use crate::vehicle::model::VehicleModel;

/// Everything a run produces, one row per sample (`n` rows). Buffers are
/// reused by [`Simulator::run_into`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Response<const S: usize, const U: usize> {
    /// States (SI units), `states[0]` the static equilibrium.
    pub states: Vec<[f64; S]>,
    /// Road rate under each wheel at each sample, m/s (central difference of
    /// the samples; one-sided at the ends).
    pub road_rates: Vec<[f64; U]>,
    /// Second derivatives of the position states, `S/2` per sample, row-major.
    pub accelerations: Vec<f64>,
    /// Tyre contact force per wheel, N, static load included.
    pub tyre_forces: Vec<[f64; U]>,
    /// Suspension extension per wheel relative to static, m.
    pub suspension_deflections: Vec<[f64; U]>,
}

/// A model with its step map built once, ready for many runs at one `dt`.
pub struct Simulator<'m, V: ?Sized, const S: usize, const U: usize> {
    model: &'m V,
    map: DiscreteMap<S, U>,
}

fn check_inputs<const U: usize>(inputs: &[[f64; U]]) -> Result<()> {
    if inputs.len() < 2 {
        return Err(Error::Shape {
            name: "road".into(),
            reason: format!("a run needs at least 2 samples, got {}", inputs.len()),
        });
    }
    if let Some(k) = inputs.iter().position(|row| row.iter().any(|v| !v.is_finite())) {
        return Err(crate::error::invalid(
            "road",
            format!("elevation under the wheels is not finite at sample {k}"),
        ));
    }
    Ok(())
}

fn central_rates<const U: usize>(inputs: &[[f64; U]], dt: f64, out: &mut Vec<[f64; U]>) {
    let n = inputs.len();
    out.clear();
    out.extend((0..n).map(|k| {
        let (lo, hi) = (k.saturating_sub(1), (k + 1).min(n - 1));
        let span = (hi - lo) as f64 * dt;
        std::array::from_fn(|i| (inputs[hi][i] - inputs[lo][i]) / span)
    }));
}

impl<'m, V: VehicleModel<S, U> + ?Sized, const S: usize, const U: usize> Simulator<'m, V, S, U> {
    pub fn new(model: &'m V, dt: f64, method: Method) -> Result<Self> {
        Self::with_substeps(model, dt, method, 1)
    }

    /// See [`DiscreteMap::with_substeps`].
    pub fn with_substeps(model: &'m V, dt: f64, method: Method, substeps: usize) -> Result<Self> {
        Ok(Simulator { model, map: DiscreteMap::with_substeps(model, dt, method, substeps)? })
    }

    pub fn map(&self) -> &DiscreteMap<S, U> {
        &self.map
    }

    /// States only, starting from static equilibrium on `inputs[0]`,
    /// polling `stop` between blocks of steps.
    pub fn states_into(&self, inputs: &[[f64; U]], states: &mut Vec<[f64; S]>, stop: Stop<'_>) -> Result<()> {
        check_inputs(inputs)?;
        let x0 = self.model.static_state(&inputs[0])?;
        states.resize(inputs.len(), [0.0; S]);
        self.map.integrate(&x0, inputs, states, stop)
    }

    /// The full response, reusing `out`'s buffers, polling `stop` between
    /// blocks of steps.
    pub fn run_into(&self, inputs: &[[f64; U]], out: &mut Response<S, U>, stop: Stop<'_>) -> Result<()> {
        self.states_into(inputs, &mut out.states, stop)?;
        stop.check()?;
        central_rates(inputs, self.map.dt(), &mut out.road_rates);
        let dof = S / 2;
        out.accelerations.clear();
        out.tyre_forces.clear();
        out.suspension_deflections.clear();
        for ((x, y), ydot) in out.states.iter().zip(inputs).zip(&out.road_rates) {
            let dx = self.model.derivative(x, y, ydot);
            out.accelerations.extend_from_slice(&dx[dof..]);
            out.tyre_forces.push(self.model.tyre_forces(x, y, ydot));
            out.suspension_deflections.push(self.model.suspension_deflections(x));
        }
        Ok(())
    }

    pub fn run(&self, inputs: &[[f64; U]]) -> Result<Response<S, U>> {
        let mut out = Response::default();
        self.run_into(inputs, &mut out, Stop::never())?;
        Ok(out)
    }
}

/// One run of `model` over `inputs` (wheel heights per sample, m) at step
/// `dt` (s).
pub fn simulate<V, const S: usize, const U: usize>(
    model: &V,
    inputs: &[[f64; U]],
    dt: f64,
    method: Method,
) -> Result<Response<S, U>>
where
    V: VehicleModel<S, U> + ?Sized,
{
    Simulator::new(model, dt, method)?.run(inputs)
}

/// A run stepped sample by sample with classical RK4 on the model's
/// derivative: for nonlinear models (which have no precomputed map) and for
/// varying speed, where the sample times `time` (s) are not evenly spaced
/// (samples are triggered every 1 cm of distance). The road is linear in
/// time over each step, as in [`rk4_step`](crate::vehicle::integrate::rk4_step). `longitudinal`, if given, is the
/// longitudinal acceleration per sample (m/s^2, linear over each step) and
/// the model's [`VehicleModel::longitudinal_column`]. Each step is split
/// into `substeps` RK4 steps. Starts from static equilibrium on
/// `inputs[0]`. `stop` is polled between blocks of samples.
pub fn simulate_stepped<V, const S: usize, const U: usize>(
    model: &V,
    inputs: &[[f64; U]],
    time: &[f64],
    longitudinal: Option<(&[f64], [f64; S])>,
    substeps: usize,
    stop: Stop<'_>,
) -> Result<Response<S, U>>
where
    V: VehicleModel<S, U> + ?Sized,
{
    check_inputs(inputs)?;
    let n = inputs.len();
    if time.len() != n {
        return Err(Error::Shape { name: "time".into(), reason: format!("has {} samples, the road {n}", time.len()) });
    }
    if let Some(k) = time.windows(2).position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) || !w[1].is_finite()) {
        return Err(crate::error::invalid("time", format!("must increase strictly; sample {} does not follow sample {k}", k + 1)));
    }
    if substeps == 0 || substeps > 10_000 {
        return Err(crate::error::invalid("substeps", format!("must be 1 to 10000, got {substeps}")));
    }
    let (ax, col) = match longitudinal {
        Some((a, c)) => {
            if a.len() != n {
                return Err(Error::Shape { name: "longitudinal_acceleration".into(), reason: format!("has {} samples, the road {n}", a.len()) });
            }
            check::all_finite("longitudinal_acceleration", a)?;
            (a.to_vec(), c)
        }
        None => (vec![0.0; n], [0.0; S]),
    };
    let f = |x: &[f64; S], y: &[f64; U], ydot: &[f64; U], a: f64| -> [f64; S] {
        let d = model.derivative(x, y, ydot);
        std::array::from_fn(|i| d[i] + col[i] * a)
    };
    let mut out = Response::default();
    out.states.reserve(n);
    out.states.push(model.static_state(&inputs[0])?);
    for k in 1..n {
        if k % POLL_SAMPLES == 0 {
            stop.check()?;
        }
        let h = (time[k] - time[k - 1]) / substeps as f64;
        let ydot: [f64; U] = std::array::from_fn(|i| (inputs[k][i] - inputs[k - 1][i]) / (time[k] - time[k - 1]));
        let at = |w: f64| -> ([f64; U], f64) {
            (std::array::from_fn(|i| inputs[k - 1][i] + w * (inputs[k][i] - inputs[k - 1][i])), ax[k - 1] + w * (ax[k] - ax[k - 1]))
        };
        let mut x = out.states[k - 1];
        for j in 0..substeps {
            let w0 = j as f64 / substeps as f64;
            let w1 = (j + 1) as f64 / substeps as f64;
            let (y0, a0) = at(w0);
            let (ym, am) = at(0.5 * (w0 + w1));
            let (y1, a1) = at(w1);
            let k1 = f(&x, &y0, &ydot, a0);
            let k2 = f(&std::array::from_fn(|i| x[i] + 0.5 * h * k1[i]), &ym, &ydot, am);
            let k3 = f(&std::array::from_fn(|i| x[i] + 0.5 * h * k2[i]), &ym, &ydot, am);
            let k4 = f(&std::array::from_fn(|i| x[i] + h * k3[i]), &y1, &ydot, a1);
            x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        }
        if x.iter().any(|v| !v.is_finite() || v.abs() > 1e6) {
            return Err(Error::Numerical(format!(
                "the run diverged at sample {k} (t = {:.6} s): the step is too long for this model; use substeps",
                time[k]
            )));
        }
        out.states.push(x);
    }
    // Road rates by central differences on the (possibly uneven) times.
    out.road_rates = (0..n)
        .map(|k| {
            let (lo, hi) = (k.saturating_sub(1), (k + 1).min(n - 1));
            std::array::from_fn(|i| (inputs[hi][i] - inputs[lo][i]) / (time[hi] - time[lo]))
        })
        .collect();
    let dof = S / 2;
    for k in 0..n {
        let (x, y, ydot) = (&out.states[k], &inputs[k], &out.road_rates[k]);
        let dx = f(x, y, ydot, ax[k]);
        out.accelerations.extend_from_slice(&dx[dof..]);
        out.tyre_forces.push(model.tyre_forces(x, y, ydot));
        out.suspension_deflections.push(model.suspension_deflections(x));
    }
    Ok(out)
}
