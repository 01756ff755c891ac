//! `rpms._core._testing`: functions that exist only for the tests (no
//! module of the Python package calls them): a panic inside the core call
//! path, the core's own eigen-solver, step map and state integration, and
//! the chain's filters, integration and detrending on their own, and the
//! certification correlation's two lag searches side by side.

use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use rpms_core::{modes, DiscreteMap, Simulator, VehicleModel};

use crate::convert::{arr1, inputs_of, matrix, method_of, rows, sos_of, vec1};
use crate::errors::{detached, to_py};
use crate::vehicle::with_model;

/// Raises a Rust panic inside the core call path (tests the guard).
#[pyfunction]
pub(crate) fn _panic_for_test(py: Python<'_>) -> PyResult<()> {
    detached(py, || -> rpms_core::Result<()> { panic!("deliberate test panic") })
}

/// Modes from the core's own eigen-solver: `[(natural_hz, zeta, damped_hz)]`.
#[pyfunction]
pub(crate) fn core_modes(vehicle: &Bound<'_, PyAny>) -> PyResult<Vec<(f64, f64, f64)>> {
    let sys = with_model!(vehicle, m => m.linear_system())
        .ok_or_else(|| PyValueError::new_err("vehicle: model is not linear"))?;
    Ok(modes(&sys.a).iter().map(|m| (m.natural_hz, m.damping_ratio, m.damped_hz)).collect())
}

/// `(Phi, G0, G1)` of one step: `x[k+1] = Phi x[k] + G0 y[k] + G1 y[k+1]`.
#[pyfunction]
#[pyo3(signature = (vehicle, dt, method, substeps = 1))]
pub(crate) fn step_map<'py>(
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

/// States only (n, states): the integration without derived outputs.
#[pyfunction]
pub(crate) fn simulate_states<'py>(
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
            Simulator::new(&m, dt, method)?.states_into(&rows_in, &mut states, rpms_core::Stop::never())?;
            Ok(states)
        })?;
        Ok(rows(py, states))
    })
}

/// scipy-compatible `sosfilt` (zero initial state) and `sosfiltfilt`
/// (odd extension of `padlen`), for testing the core's filters.
#[pyfunction]
#[pyo3(signature = (sos, x, padlen = None))]
pub(crate) fn sos_filter<'py>(
    py: Python<'py>,
    sos: PyReadonlyArray2<'py, f64>,
    x: PyReadonlyArray1<'py, f64>,
    padlen: Option<usize>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let sos = sos_of("sos", &sos)?;
    let mut x = vec1(&x);
    let y = detached(py, move || match padlen {
        None => {
            sos.filter_in_place(&mut x, None);
            Ok(x)
        }
        Some(p) => sos.filtfilt(&x, p),
    })?;
    Ok(arr1(py, y))
}

/// The core's double integration and detrending, for testing.
#[pyfunction]
pub(crate) fn double_integrate<'py>(
    py: Python<'py>,
    acc: PyReadonlyArray1<'py, f64>,
    time: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (a, t) = (vec1(&acc), vec1(&time));
    if a.len() != t.len() {
        return Err(PyValueError::new_err("time: must have as many samples as acc"));
    }
    Ok(arr1(py, rpms_core::chain::filter::double_integrate(&a, &t)))
}

#[pyfunction]
pub(crate) fn detrend<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    time: PyReadonlyArray1<'py, f64>,
    degree: usize,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (x, t) = (vec1(&x), vec1(&time));
    if x.len() != t.len() {
        return Err(PyValueError::new_err("time: must have as many samples as x"));
    }
    Ok(arr1(py, rpms_core::chain::filter::detrend(&x, &t, degree).map_err(to_py)?))
}

/// The certification correlation of each pair `(a[i], b[i])` of
/// IRI-filtered series (equal lengths within a pair) by the bounded lag
/// search (many pairs at once) and by the full search of every lag (one
/// pair at a time): `(bounded, full)`, fractions.
#[pyfunction]
pub(crate) fn lag_searches<'py>(
    py: Python<'py>,
    a: Vec<PyReadonlyArray1<'py, f64>>,
    b: Vec<PyReadonlyArray1<'py, f64>>,
    max_lag: usize,
) -> PyResult<Bound<'py, PyAny>> {
    if a.len() != b.len() {
        return Err(PyValueError::new_err(format!("b: {} series for {} in a", b.len(), a.len())));
    }
    let (a, b): (Vec<Vec<f64>>, Vec<Vec<f64>>) = (a.iter().map(vec1).collect(), b.iter().map(vec1).collect());
    let (bounded, full) = detached(py, move || -> rpms_core::Result<(Vec<f64>, Vec<f64>)> {
        use rpms_core::metrics::standards::{filtered_correlation, filtered_correlations};
        let pairs: Vec<(&[f64], &[f64])> = a.iter().zip(&b).map(|(x, y)| (&x[..], &y[..])).collect();
        let full = pairs.iter().map(|(x, y)| filtered_correlation(x, y, max_lag)).collect::<rpms_core::Result<_>>()?;
        Ok((filtered_correlations(&pairs, max_lag)?, full))
    })?;
    (arr1(py, bounded), arr1(py, full)).into_pyobject(py).map(|t| t.into_any())
}

/// The certification correlations of `runs` (IRI-filtered, each as long as
/// `reference`) as certification takes them (each run against the
/// reference, then every pair `i < j`), by the bounded search through the
/// reference and by the full search of every lag: `(through, full)`,
/// fractions.
#[pyfunction]
pub(crate) fn certification_searches<'py>(
    py: Python<'py>,
    runs: Vec<PyReadonlyArray1<'py, f64>>,
    reference: PyReadonlyArray1<'py, f64>,
    max_lag: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let runs: Vec<Vec<f64>> = runs.iter().map(vec1).collect();
    let reference = vec1(&reference);
    let (through, full) = detached(py, move || -> rpms_core::Result<(Vec<f64>, Vec<f64>)> {
        use rpms_core::metrics::standards::{certification_correlations, filtered_correlation};
        let series: Vec<&[f64]> = runs.iter().map(|r| &r[..]).collect();
        let through = certification_correlations(&series, &reference, max_lag)
            .ok_or_else(|| rpms_core::Error::InvalidParameter { name: "runs".into(), reason: "do not suit the search through the reference".into() })?;
        let mut full = Vec::with_capacity(through.len());
        for r in &series {
            full.push(filtered_correlation(r, &reference, max_lag)?);
        }
        for (i, a) in series.iter().enumerate() {
            for b in &series[i + 1..] {
                full.push(filtered_correlation(a, b, max_lag)?);
            }
        }
        Ok((through, full))
    })?;
    (arr1(py, through), arr1(py, full)).into_pyobject(py).map(|t| t.into_any())
}
