//! The batch engine (`rpms_core::engine`): cases times sensor draws, in
//! parallel.

use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use rpms_core::{Batch, Case, Profile, N_DRAWN};

use crate::chain::{PyChain, PySmoother};
use crate::convert::{arr1, inputs_rows, rows, vec1};
use crate::errors::{detached, to_py};
use crate::interrupt::interruptible;
use crate::protocols::calibration_of;
use crate::sensors::{truth_of, PySensorSpec};


/// `(truth, reference_distance, reference_elevation)`, the truth as
/// [`truth_of`] takes it.
pub(crate) type CaseArrays<'py> = (Bound<'py, PyAny>, PyReadonlyArray1<'py, f64>, PyReadonlyArray1<'py, f64>);

/// The core's cases of `(truth, reference_distance, reference_elevation)` tuples.
pub(crate) fn cases_of(cases: &[CaseArrays<'_>]) -> PyResult<Vec<Case>> {
    cases
        .iter()
        .map(|(truth, rd, re)| {
            Ok(Case { truth: truth_of(truth)?, reference: Profile { distance: vec1(rd), elevation: vec1(re) } })
        })
        .collect()
}

/// Cases times sensor draws, measured in parallel (see `rpms.study`).
#[pyclass(frozen, name = "Batch", module = "rpms._core")]
pub(crate) struct PyBatch(Batch);

#[pymethods]
impl PyBatch {
    /// `cases`: one tuple per case, `(truth, reference_distance,
    /// reference_elevation)`, with `truth` as `read_sensors` takes it;
    /// `standard_metrics`: also compute the certification correlation and
    /// the IRI error of every run; `calibration`: the checks each run's
    /// device goes through before it is read
    /// (`rpms.calibration.Calibration.to_dict()`; None: none; the first
    /// run's device is calibrated here, which Ctrl-C stops); `smoothers`:
    /// one `Smoother` per case, measuring every run in place of the chain's
    /// first steps (None: the chain).
    #[new]
    #[pyo3(signature = (cases, spec, chain, draws, seed, plan = None, *, standard_metrics = false, calibration = None,
                        smoothers = None))]
    #[allow(clippy::too_many_arguments)] // the Python constructor's arguments, one for one
    fn new(
        py: Python<'_>,
        cases: Vec<CaseArrays<'_>>,
        spec: &Bound<'_, PySensorSpec>,
        chain: &Bound<'_, PyChain>,
        draws: u64,
        seed: u64,
        plan: Option<PyReadonlyArray2<'_, f64>>,
        standard_metrics: bool,
        calibration: Option<Bound<'_, PyAny>>,
        smoothers: Option<Vec<Bound<'_, PySmoother>>>,
    ) -> PyResult<Self> {
        let calibration = calibration.filter(|c| !c.is_none()).map(|c| calibration_of(&c)).transpose()?;
        let (cases, spec, chain) = (cases_of(&cases)?, spec.get().0.clone(), chain.get().0.clone());
        let mut batch = match smoothers {
            None => Batch::new(cases, spec, chain, draws, seed).map_err(to_py)?,
            Some(s) => {
                let smoothers = s.iter().map(|s| s.get().0.clone()).collect();
                detached(py, move || Batch::new_smoothed(cases, smoothers, spec, chain, draws, seed))?
            }
        };
        if let Some(plan) = plan {
            let rows: Vec<[f64; N_DRAWN]> = inputs_rows(&plan.as_array())
                .map_err(|_| PyValueError::new_err(format!("plan: expected shape (draws, {N_DRAWN})")))?;
            batch = batch.with_plan(rows).map_err(to_py)?;
        }
        if let Some(c) = calibration {
            batch = interruptible(py, move |stop| batch.with_calibration(c, stop))?;
        }
        Ok(PyBatch(batch.with_standard_metrics(standard_metrics).map_err(to_py)?))
    }

    #[getter]
    fn n_runs(&self) -> u64 {
        self.0.n_runs()
    }

    /// The metric columns each run of this batch has, in column order (the
    /// standard ones only when asked for).
    #[getter]
    fn metric_names(&self) -> Vec<&'static str> {
        self.0.metrics().map(|m| m.name).collect()
    }

    /// Runs `start..end` on `threads` threads (0: all cores); a dict of
    /// per-run columns in run order (errors in mm, correlation in %).
    /// Ctrl-C stops it within a block of runs (`KeyboardInterrupt`).
    #[pyo3(signature = (start, end, threads = 0))]
    fn run_range<'py>(&self, py: Python<'py>, start: u64, end: u64, threads: usize) -> PyResult<Bound<'py, PyDict>> {
        let batch = &self.0;
        let results = interruptible(py, move |stop| batch.run_range(start, end, threads, stop))?;
        let d = PyDict::new(py);
        d.set_item("run", results.iter().map(|r| r.run).collect::<Vec<u64>>().into_pyarray(py))?;
        d.set_item("case", results.iter().map(|r| r.case).collect::<Vec<u32>>().into_pyarray(py))?;
        d.set_item("drawn", rows(py, results.iter().map(|r| r.drawn).collect()))?;
        for info in batch.metrics() {
            d.set_item(info.name, arr1(py, results.iter().map(|r| info.value(&r.metrics)).collect()))?;
        }
        d.set_item("acc_saturated", results.iter().map(|r| r.acc_saturated).collect::<Vec<u32>>().into_pyarray(py))?;
        d.set_item("laser_out_of_range", results.iter().map(|r| r.laser_out_of_range).collect::<Vec<u32>>().into_pyarray(py))?;
        Ok(d)
    }
}
