//! `rpms._core`: the private extension module. Thin by design: it converts
//! arguments to owned Rust values, releases the GIL while the core works, and
//! converts results to numpy arrays. The typed public API is in Python.

use std::panic::{catch_unwind, AssertUnwindSafe};

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use rpms_core::nalgebra::DMatrix;
use rpms_core::{
    modes, rk4_max_stable_step, DiscreteMap, HalfCar, Method, QuarterCar, Response, Simulator,
    VehicleModel,
};

/// The core's one error type becomes `ValueError`; its message names the
/// parameter.
fn to_py(err: rpms_core::Error) -> PyErr {
    PyValueError::new_err(err.to_string())
}

/// Runs core work without the GIL; a panic becomes `RuntimeError` instead of
/// reaching the interpreter as a `PanicException`.
fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> rpms_core::Result<T> + Send) -> PyResult<T> {
    match py.detach(|| catch_unwind(AssertUnwindSafe(f))) {
        Ok(result) => result.map_err(to_py),
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "internal error in rpms core (please report): {msg}"
            )))
        }
    }
}

fn matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// Rows of fixed width moved into a numpy array without copying.
fn rows<'py, const N: usize>(py: Python<'py>, v: Vec<[f64; N]>) -> Bound<'py, PyArray2<f64>> {
    let n = v.len();
    Array2::from_shape_vec((n, N), v.into_flattened())
        .expect("row count times width is the buffer length")
        .into_pyarray(py)
}

fn inputs_of<const U: usize>(inputs: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; U]>> {
    let view = inputs.as_array();
    if view.ncols() != U {
        return Err(PyValueError::new_err(format!(
            "inputs: expected one column per wheel ({U}), got shape {:?}",
            view.shape()
        )));
    }
    Ok(view.rows().into_iter().map(|r| std::array::from_fn(|i| r[i])).collect())
}

fn method_of(method: &str) -> PyResult<Method> {
    method.parse().map_err(to_py)
}

/// Half-car parameters, validated (SI units; see `rpms.HalfCar`).
#[pyclass(frozen, name = "HalfCar", module = "rpms._core")]
struct PyHalfCar(HalfCar);

#[pymethods]
impl PyHalfCar {
    #[new]
    #[pyo3(signature = (*, m1, m2, m3, i_pitch, kf1, cf1, kr1, cr1, kf2, cf2, kr2, cr2, a, b))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        m1: f64, m2: f64, m3: f64, i_pitch: f64,
        kf1: f64, cf1: f64, kr1: f64, cr1: f64,
        kf2: f64, cf2: f64, kr2: f64, cr2: f64,
        a: f64, b: f64,
    ) -> PyResult<Self> {
        let car = HalfCar { m1, m2, m3, i_pitch, kf1, cf1, kr1, cr1, kf2, cf2, kr2, cr2, a, b };
        car.validate().map_err(to_py)?;
        Ok(PyHalfCar(car))
    }
}

/// Quarter-car parameters, validated (SI units; see `rpms.QuarterCar`).
#[pyclass(frozen, name = "QuarterCar", module = "rpms._core")]
struct PyQuarterCar(QuarterCar);

#[pymethods]
impl PyQuarterCar {
    #[new]
    #[pyo3(signature = (*, ms, mu, ks, cs, kt, ct))]
    fn new(ms: f64, mu: f64, ks: f64, cs: f64, kt: f64, ct: f64) -> PyResult<Self> {
        let car = QuarterCar { ms, mu, ks, cs, kt, ct };
        car.validate().map_err(to_py)?;
        Ok(PyQuarterCar(car))
    }
}

enum Vehicle {
    Half(HalfCar),
    Quarter(QuarterCar),
}

fn vehicle_of(obj: &Bound<'_, PyAny>) -> PyResult<Vehicle> {
    if let Ok(car) = obj.cast::<PyHalfCar>() {
        return Ok(Vehicle::Half(car.get().0));
    }
    if let Ok(car) = obj.cast::<PyQuarterCar>() {
        return Ok(Vehicle::Quarter(car.get().0));
    }
    Err(PyTypeError::new_err(format!(
        "vehicle: expected rpms._core.HalfCar or rpms._core.QuarterCar, got {}",
        obj.get_type().name()?
    )))
}

/// Expands `$body` once per vehicle type with `$m` bound to the model, so
/// generic core functions are monomorphised for each.
macro_rules! with_model {
    ($vehicle:expr, $m:ident => $body:expr) => {
        match vehicle_of($vehicle)? {
            Vehicle::Half($m) => $body,
            Vehicle::Quarter($m) => $body,
        }
    };
}

/// `(A, B, E)` of `x' = A x + B y + E y'`.
#[pyfunction]
fn linear_system<'py>(py: Python<'py>, vehicle: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let sys = with_model!(vehicle, m => m.linear_system())
        .ok_or_else(|| PyValueError::new_err("vehicle: model is not linear"))?;
    (matrix(py, &sys.a), matrix(py, &sys.b), matrix(py, &sys.e)).into_pyobject(py).map(|t| t.into_any())
}

/// `(M, C, K, Ky, Cy)` of `M q'' + C q' + K q = Ky y + Cy y'`.
#[pyfunction]
fn second_order<'py>(py: Python<'py>, vehicle: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let so = with_model!(vehicle, m => m.second_order());
    (matrix(py, &so.m), matrix(py, &so.c), matrix(py, &so.k), matrix(py, &so.ky), matrix(py, &so.cy))
        .into_pyobject(py)
        .map(|t| t.into_any())
}

/// Modes from the core's own eigen-solver: `[(natural_hz, zeta, damped_hz)]`.
#[pyfunction]
fn core_modes(vehicle: &Bound<'_, PyAny>) -> PyResult<Vec<(f64, f64, f64)>> {
    let sys = with_model!(vehicle, m => m.linear_system())
        .ok_or_else(|| PyValueError::new_err("vehicle: model is not linear"))?;
    Ok(modes(&sys.a).iter().map(|m| (m.natural_hz, m.damping_ratio, m.damped_hz)).collect())
}

/// Largest stable RK4 step for the model, s.
#[pyfunction]
fn max_stable_step(vehicle: &Bound<'_, PyAny>) -> PyResult<f64> {
    let sys = with_model!(vehicle, m => m.linear_system())
        .ok_or_else(|| PyValueError::new_err("vehicle: model is not linear"))?;
    Ok(rk4_max_stable_step(&rpms_core::eigenvalues(&sys.a)))
}

/// Wheel lags behind the leading wheel, m, and the state names.
#[pyfunction]
fn layout(vehicle: &Bound<'_, PyAny>) -> PyResult<(Vec<f64>, Vec<&'static str>)> {
    Ok(with_model!(vehicle, m => (m.wheel_lags().to_vec(), m.state_names().to_vec())))
}

/// `(Phi, G0, G1)` of one step: `x[k+1] = Phi x[k] + G0 y[k] + G1 y[k+1]`.
#[pyfunction]
#[pyo3(signature = (vehicle, dt, method, substeps = 1))]
fn step_map<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyAny>,
    dt: f64,
    method: &str,
    substeps: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let method = method_of(method)?;
    let (phi, g0, g1) = with_model!(vehicle, m => {
        detached(py, || {
            DiscreteMap::with_substeps(&m, dt, method, substeps).map(|map| map.matrices())
        })?
    });
    (matrix(py, &phi), matrix(py, &g0), matrix(py, &g1)).into_pyobject(py).map(|t| t.into_any())
}

fn response_dict<'py, const S: usize, const U: usize>(
    py: Python<'py>,
    r: Response<S, U>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = r.states.len();
    d.set_item("states", rows(py, r.states))?;
    d.set_item("road_rates", rows(py, r.road_rates))?;
    let acc = Array2::from_shape_vec((n, S / 2), r.accelerations)
        .expect("accelerations hold S/2 values per sample");
    d.set_item("accelerations", acc.into_pyarray(py))?;
    d.set_item("tyre_forces", rows(py, r.tyre_forces))?;
    d.set_item("suspension_deflections", rows(py, r.suspension_deflections))?;
    Ok(d)
}

/// One run from static equilibrium on `inputs[0]`. `inputs`: (n, wheels)
/// road heights under each wheel, m, one row per step of `dt` s.
#[pyfunction]
#[pyo3(signature = (vehicle, inputs, dt, method, substeps = 1))]
fn simulate<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyAny>,
    inputs: PyReadonlyArray2<'py, f64>,
    dt: f64,
    method: &str,
    substeps: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let method = method_of(method)?;
    with_model!(vehicle, m => {
        let rows_in = inputs_of(&inputs)?;
        let r = detached(py, move || {
            Simulator::with_substeps(&m, dt, method, substeps)?.run(&rows_in)
        })?;
        response_dict(py, r)
    })
}

/// States only (n, states): the integration without derived outputs.
#[pyfunction]
fn simulate_states<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyAny>,
    inputs: PyReadonlyArray2<'py, f64>,
    dt: f64,
    method: &str,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let method = method_of(method)?;
    with_model!(vehicle, m => {
        let rows_in = inputs_of(&inputs)?;
        let states = detached(py, move || {
            let mut states = Vec::new();
            Simulator::new(&m, dt, method)?.states_into(&rows_in, &mut states)?;
            Ok(states)
        })?;
        Ok(rows(py, states))
    })
}

/// Raises a Rust panic inside the core call path (tests the guard).
#[pyfunction]
fn _panic_for_test(py: Python<'_>) -> PyResult<()> {
    detached(py, || -> rpms_core::Result<()> { panic!("deliberate test panic") })
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<PyHalfCar>()?;
    m.add_class::<PyQuarterCar>()?;
    m.add_function(wrap_pyfunction!(linear_system, m)?)?;
    m.add_function(wrap_pyfunction!(second_order, m)?)?;
    m.add_function(wrap_pyfunction!(core_modes, m)?)?;
    m.add_function(wrap_pyfunction!(max_stable_step, m)?)?;
    m.add_function(wrap_pyfunction!(layout, m)?)?;
    m.add_function(wrap_pyfunction!(step_map, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_states, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    Ok(())
}
