//! Filters, integration, detrending and IRI on profiles.

use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{arr1, sos_of, vec1};
use crate::errors::{detached, to_py};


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
    Ok(arr1(py, rpms_core::filter::double_integrate(&a, &t)))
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
    Ok(arr1(py, rpms_core::filter::detrend(&x, &t, degree).map_err(to_py)?))
}

/// IRI (m/km) of `elevation` (m) every `dx` m: `(total, segments, bounds,
/// base)`, segments of `segment` slope samples (`None`: the whole profile),
/// `bounds` as (first, end) slope indices per segment.
#[pyfunction]
#[pyo3(signature = (elevation, dx, segment=None))]
#[allow(clippy::type_complexity)]
pub(crate) fn iri<'py>(
    py: Python<'py>,
    elevation: PyReadonlyArray1<'py, f64>,
    dx: f64,
    segment: Option<usize>,
) -> PyResult<(f64, Bound<'py, PyArray1<f64>>, Vec<(usize, usize)>, usize)> {
    let y = vec1(&elevation);
    let r = detached(py, move || rpms_core::iri::iri(&y, dx, segment))?;
    Ok((r.total, arr1(py, r.segments), r.bounds, r.base))
}
