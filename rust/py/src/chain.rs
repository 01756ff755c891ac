//! The measuring chain stage (`rpms_core::chain`): the algorithm's
//! settings and the chain on readings, logs and study runs.

use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use rpms_core::chain::robust::{HAMPEL_FLOOR_M, HAMPEL_HALF_WINDOW, HAMPEL_SIGMAS};
use rpms_core::sensors::reading::draw_and_read;
use rpms_core::{Chain, Corrections, Intervals, Readings};

use rpms_core::chain::smoother::{self, Smoother, StateModel};
use rpms_core::nalgebra::{DMatrix, DVector};

use crate::convert::{profile_tuple, rows, sos_of, vec1, ArrayPair};
use crate::errors::{detached, to_py};
use crate::sensors::{acquire_run, truth_of, PySensorSpec};


/// Settings of the measuring algorithm (see `rpms.MeasuringAlgorithm`).
#[pyclass(frozen, name = "Chain", module = "rpms._core")]
pub(crate) struct PyChain(pub(crate) Chain);

#[pymethods]
impl PyChain {
    #[new]
    #[pyo3(signature = (*, gravity, dx, cutoff_wavelength, detrend_degree, highpass, lowpass, padlen,
                        hampel_half_window = HAMPEL_HALF_WINDOW, hampel_sigmas = HAMPEL_SIGMAS,
                        hampel_floor_m = HAMPEL_FLOOR_M))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        gravity: f64,
        dx: f64,
        cutoff_wavelength: f64,
        detrend_degree: usize,
        highpass: PyReadonlyArray2<'_, f64>,
        lowpass: Option<PyReadonlyArray2<'_, f64>>,
        padlen: usize,
        hampel_half_window: usize,
        hampel_sigmas: f64,
        hampel_floor_m: f64,
    ) -> PyResult<Self> {
        let chain = Chain {
            hampel_half_window,
            hampel_sigmas,
            hampel_floor_m,
            ..Chain::new(
                gravity,
                dx,
                cutoff_wavelength,
                detrend_degree,
                sos_of("highpass", &highpass)?,
                lowpass.map(|l| sos_of("lowpass", &l)).transpose()?,
                padlen,
            )
        };
        chain.validate().map_err(to_py)?;
        Ok(PyChain(chain))
    }
}


/// Runs `runs` (indices) of draw, read and measure on one sensor truth.
/// Returns a dict: `distance`/`elevation` (lists of arrays, one per run),
/// `draws` (runs, terms), `acc_saturated`, `laser_out_of_range`.
#[pyfunction]
pub(crate) fn measure_runs<'py>(
    py: Python<'py>,
    truth: &Bound<'py, PyAny>,
    spec: &Bound<'py, PySensorSpec>,
    chain: &Bound<'py, PyChain>,
    seed: u64,
    runs: Vec<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    let truth = truth_of(truth)?;
    let spec = spec.get().0.clone();
    let chain = chain.get().0.clone();
    let results = detached(py, move || {
        runs.iter()
            .map(|&run| {
                if spec.needs_acquisition() {
                    let (sensors, _, iv) = acquire_run(&truth, &spec, chain.dx, seed, run, false, Corrections::default())?;
                    let counts = (iv.acc_saturated, iv.laser_out_of_range);
                    let (profile, valid) = chain.measure_intervals(&iv)?;
                    return Ok((profile, valid, sensors.drawn(), counts));
                }
                let (sensors, r) = draw_and_read(&spec, &truth, seed, run);
                let counts = (r.acc_saturated, r.laser_out_of_range);
                let profile = chain.measure(&r)?;
                let valid = vec![true; profile.elevation.len()];
                Ok((profile, valid, sensors.drawn(), counts))
            })
            .collect::<rpms_core::Result<Vec<_>>>()
    })?;
    let d = PyDict::new(py);
    let mut dist = Vec::new();
    let mut elev = Vec::new();
    let mut valids = Vec::new();
    let mut draws = Vec::new();
    let mut sat = Vec::new();
    let mut oor = Vec::new();
    for (p, valid, drawn, (s, o)) in results {
        let (a, b) = profile_tuple(py, p);
        dist.push(a);
        elev.push(b);
        valids.push(valid.into_pyarray(py));
        draws.push(drawn);
        sat.push(s);
        oor.push(o);
    }
    d.set_item("distance", dist)?;
    d.set_item("elevation", elev)?;
    d.set_item("valid", valids)?;
    d.set_item("draws", rows(py, draws))?;
    d.set_item("acc_saturated", sat)?;
    d.set_item("laser_out_of_range", oor)?;
    Ok(d)
}

/// `(distance, elevation, valid)` of [`chain_measure`].
type MeasuredProfile<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Option<Bound<'py, PyArray1<bool>>>);

/// The measuring algorithm on logged readings: `(distance, elevation,
/// None)`. With `valid` (false where the laser gave no reading; those laser
/// values are not used), the robust step fills the gaps and removes spikes,
/// and the third item is the validity of each input sample after the
/// spike detector (false where filled). With `smoother`, the smoother takes
/// the chain's first steps (invalid laser readings filled from the valid
/// ones around them, no spike detector), and the third item is None;
/// `pitch_rate` (rad/s per sample) is a gyro's, for a smoother whose model
/// measures one.
#[pyfunction]
#[pyo3(signature = (chain, acceleration, laser, time, distance, valid = None, smoother = None, pitch_rate = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn chain_measure<'py>(
    py: Python<'py>,
    chain: &Bound<'py, PyChain>,
    acceleration: PyReadonlyArray1<'py, f64>,
    laser: PyReadonlyArray1<'py, f64>,
    time: PyReadonlyArray1<'py, f64>,
    distance: PyReadonlyArray1<'py, f64>,
    valid: Option<PyReadonlyArray1<'py, bool>>,
    smoother: Option<&Bound<'py, PySmoother>>,
    pitch_rate: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<MeasuredProfile<'py>> {
    let (acceleration, laser, time, distance) = (vec1(&acceleration), vec1(&laser), vec1(&time), vec1(&distance));
    let chain = chain.get().0.clone();
    let pitch_rate = pitch_rate.map(|g| vec1(&g));
    if smoother.is_none() && pitch_rate.is_some() {
        return Err(pyo3::exceptions::PyValueError::new_err(
            "pitch_rate: only the smoother fuses a gyro here (the chain's pitch correction is rpms.measuring.algorithm.pitch_corrected)",
        ));
    }
    if let Some(smoother) = smoother {
        let smoother = smoother.get().0.clone();
        let valid = valid.map(|v| v.as_array().to_vec());
        let p = detached(py, move || {
            let laser = match valid {
                Some(v) => smoother::fill_invalid(&laser, &v)?,
                None => laser,
            };
            let record = smoother::Record {
                acceleration: &acceleration,
                laser: &laser,
                pitch_rate: pitch_rate.as_deref(),
                time: &time,
                distance: &distance,
            };
            smoother::measure(&chain, &smoother, record)
        })?;
        let (d, z) = profile_tuple(py, p);
        return Ok((d, z, None));
    }
    match valid {
        None => {
            let r = Readings { acceleration, laser, time, distance, ..Readings::default() };
            let p = detached(py, move || chain.measure(&r))?;
            let (d, z) = profile_tuple(py, p);
            Ok((d, z, None))
        }
        Some(valid) => {
            let iv = Intervals { acceleration, laser, valid: valid.as_array().to_vec(), time, distance, ..Intervals::default() };
            let (p, valid) = detached(py, move || chain.measure_intervals(&iv))?;
            let (d, z) = profile_tuple(py, p);
            Ok((d, z, Some(valid.into_pyarray(py))))
        }
    }
}

/// The longitudinal acceleration a record's encoder gives (m/s^2 per
/// sample) from its `time` (s) and `distance` (m): the second derivative
/// as `numpy.gradient` takes it twice, zeros below 1e-3 m/s² throughout.
#[pyfunction]
pub(crate) fn encoder_acceleration<'py>(
    py: Python<'py>,
    time: PyReadonlyArray1<'py, f64>,
    distance: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (t, s) = (time.as_array().to_vec(), distance.as_array().to_vec());
    let a = (|| -> rpms_core::Result<Vec<f64>> {
        rpms_core::check::series("time", &t, t.len())?;
        rpms_core::check::series("distance", &s, t.len())?;
        rpms_core::check::increasing("time", &t)?;
        Ok(smoother::encoder_acceleration(&t, &s))
    })()
    .map_err(to_py)?;
    Ok(a.into_pyarray(py))
}

/// Detrend, resample and filter a raw profile (the reference chain).
#[pyfunction]
pub(crate) fn chain_finish<'py>(
    py: Python<'py>,
    chain: &Bound<'py, PyChain>,
    raw: PyReadonlyArray1<'py, f64>,
    time: PyReadonlyArray1<'py, f64>,
    distance: PyReadonlyArray1<'py, f64>,
) -> PyResult<ArrayPair<'py>> {
    let (raw, t, s) = (vec1(&raw), vec1(&time), vec1(&distance));
    let chain = chain.get().0.clone();
    let p = detached(py, move || chain.finish(&raw, &t, &s))?;
    Ok(profile_tuple(py, p))
}


fn matrix_of(a: &PyReadonlyArray2<'_, f64>) -> DMatrix<f64> {
    let v = a.as_array();
    DMatrix::from_fn(v.nrows(), v.ncols(), |i, j| v[(i, j)])
}

/// The smoother's continuous-time state model (see
/// `rpms.measuring.smoother`), validated.
#[pyclass(frozen, name = "StateModel", module = "rpms._core")]
pub(crate) struct PyStateModel(pub(crate) StateModel);

#[pymethods]
impl PyStateModel {
    #[new]
    #[pyo3(signature = (*, f0, f1, q0, q1, h, r_const, r_density, p0, output, longitudinal = None,
                        longitudinal_acc = 0.0, pitch = None, laser_scale = None, acc_scale = None,
                        measured = 2))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        f0: PyReadonlyArray2<'_, f64>,
        f1: PyReadonlyArray2<'_, f64>,
        q0: PyReadonlyArray2<'_, f64>,
        q1: PyReadonlyArray2<'_, f64>,
        h: PyReadonlyArray2<'_, f64>,
        r_const: Vec<f64>,
        r_density: Vec<f64>,
        p0: PyReadonlyArray2<'_, f64>,
        output: usize,
        longitudinal: Option<Vec<f64>>,
        longitudinal_acc: f64,
        pitch: Option<usize>,
        laser_scale: Option<usize>,
        acc_scale: Option<usize>,
        measured: usize,
    ) -> PyResult<Self> {
        if longitudinal.is_none() && (pitch.is_some() || laser_scale.is_some() || acc_scale.is_some()) {
            return Err(pyo3::exceptions::PyValueError::new_err(
                "longitudinal: pitch, laser_scale and acc_scale act through the longitudinal input; give it",
            ));
        }
        let model = StateModel {
            f0: matrix_of(&f0),
            f1: matrix_of(&f1),
            q0: matrix_of(&q0),
            q1: matrix_of(&q1),
            h: matrix_of(&h),
            r_const,
            r_density,
            p0: matrix_of(&p0),
            measured,
            output,
            longitudinal: longitudinal.map(|g| smoother::Longitudinal {
                g: DVector::from_vec(g),
                acc_gain: longitudinal_acc,
                pitch,
                laser_scale,
                acc_scale,
                gravity: rpms_core::GRAVITY,
            }),
        };
        model.validate().map_err(to_py)?;
        Ok(PyStateModel(model))
    }

    /// Number of states.
    #[getter]
    fn states(&self) -> usize {
        self.0.states()
    }
}

/// The smoother: its state model and the lags of the wheels behind the
/// laser (see `rpms.measuring.smoother`), validated.
#[pyclass(frozen, name = "Smoother", module = "rpms._core")]
pub(crate) struct PySmoother(pub(crate) Smoother);

#[pymethods]
impl PySmoother {
    #[new]
    #[pyo3(signature = (model, lags = Vec::new()))]
    fn new(model: &Bound<'_, PyStateModel>, lags: Vec<f64>) -> PyResult<Self> {
        let smoother = Smoother { model: model.get().0.clone(), lags };
        smoother.validate().map_err(to_py)?;
        Ok(PySmoother(smoother))
    }
}
