//! Conversions between numpy arrays and the core's values.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use rpms_core::nalgebra::DMatrix;
use rpms_core::{Method, Profile, Sos};

use crate::errors::to_py;

pub(crate) fn matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// Rows of fixed width moved into a numpy array without copying.
pub(crate) fn rows<'py, const N: usize>(py: Python<'py>, v: Vec<[f64; N]>) -> Bound<'py, PyArray2<f64>> {
    let n = v.len();
    Array2::from_shape_vec((n, N), v.into_flattened())
        .expect("row count times width is the buffer length")
        .into_pyarray(py)
}

pub(crate) fn inputs_of<const U: usize>(inputs: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; U]>> {
    let view = inputs.as_array();
    if view.ncols() != U {
        return Err(PyValueError::new_err(format!(
            "inputs: expected one column per wheel ({U}), got shape {:?}",
            view.shape()
        )));
    }
    Ok(view.rows().into_iter().map(|r| std::array::from_fn(|i| r[i])).collect())
}

pub(crate) fn method_of(method: &str) -> PyResult<Method> {
    method.parse().map_err(to_py)
}


pub(crate) fn vec1(a: &PyReadonlyArray1<'_, f64>) -> Vec<f64> {
    a.as_array().to_vec()
}

pub(crate) fn arr1<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    v.into_pyarray(py)
}

pub(crate) fn sos_of(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Sos> {
    let view = a.as_array();
    if view.ncols() != 6 {
        return Err(PyValueError::new_err(format!("{name}: expected shape (n_sections, 6), got {:?}", view.shape())));
    }
    let sections = view.rows().into_iter().map(|r| std::array::from_fn(|i| r[i])).collect();
    Sos::new(name, sections).map_err(to_py)
}


/// Two 1-D arrays, e.g. `(distance, elevation)`.
pub(crate) type ArrayPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

pub(crate) fn profile_tuple<'py>(py: Python<'py>, p: Profile) -> ArrayPair<'py> {
    (arr1(py, p.distance), arr1(py, p.elevation))
}


pub(crate) fn inputs_rows<const N: usize>(a: &numpy::ndarray::ArrayView2<'_, f64>) -> PyResult<Vec<[f64; N]>> {
    if a.ncols() != N {
        return Err(PyValueError::new_err(format!("states: expected {N} columns, got {}", a.ncols())));
    }
    Ok(a.rows().into_iter().map(|r| std::array::from_fn(|i| r[i])).collect())
}

