//! The sensors stage (`rpms_core::sensors`): specifications, their table
//! of terms, the truth of a run and sensor readings.

use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use numpy::IntoPyArray;
use rpms_core::sensors::reading::read;
use rpms_core::sensors::terms::Beyond;
use rpms_core::{
    run_rng, sensor_truth_with, Acquisition, Corrections, Draw, Intervals, Limit, Mount, RawReadings, Readings, Response,
    SensorSpec, SensorTruth, Sensors, TermKind, Texture, TERMS,
};

use crate::convert::{arr1, inputs_rows, vec1};
use crate::errors::{detached, to_py};
use crate::protocols::corrections_of;
use crate::vehicle::with_model;

type ArrayOut<'py> = Bound<'py, numpy::PyArray1<f64>>;

/// `("fixed", v)`, `("uniform", low, high)` or `("normal", mean, sd, low, high)`.
fn draw_of(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Draw> {
    let bad = || PyTypeError::new_err(format!(
        "{name}: expected ('fixed', v), ('uniform', low, high) or ('normal', mean, sd, low, high)"
    ));
    let (kind, rest): (String, Vec<f64>) = if let Ok((k, v)) = obj.extract::<(String, f64)>() {
        (k, vec![v])
    } else if let Ok((k, a, b)) = obj.extract::<(String, f64, f64)>() {
        (k, vec![a, b])
    } else if let Ok((k, a, b, c, d)) = obj.extract::<(String, f64, f64, f64, f64)>() {
        (k, vec![a, b, c, d])
    } else {
        return Err(bad());
    };
    let d = match (kind.as_str(), rest.as_slice()) {
        ("fixed", [v]) => Draw::Fixed(*v),
        ("uniform", [low, high]) => Draw::Uniform { low: *low, high: *high },
        ("normal", [mean, sd, low, high]) => Draw::Normal { mean: *mean, sd: *sd, low: *low, high: *high },
        _ => return Err(bad()),
    };
    d.validate(name).map_err(to_py)?;
    Ok(d)
}

/// A sensor specification: one entry per term of [`TERMS`] (SI units).
#[pyclass(frozen, name = "SensorSpec", module = "rpms._core")]
pub(crate) struct PySensorSpec(pub(crate) SensorSpec);

#[pymethods]
impl PySensorSpec {
    /// `terms`: `{name: value}` for every term of `sensor_terms()`; a
    /// setting's value is a number, a drawn term's a number or a draw tuple.
    #[new]
    fn new(terms: &Bound<'_, PyDict>) -> PyResult<Self> {
        for key in terms.keys() {
            let key: String = key.extract().map_err(|_| PyTypeError::new_err("terms: keys must be term names"))?;
            if !TERMS.iter().any(|t| t.name == key) {
                return Err(to_py(SensorSpec::default().with(&key, Draw::Fixed(0.0)).unwrap_err()));
            }
        }
        let mut spec = SensorSpec::default();
        for (t, slot) in TERMS.iter().zip(spec.terms.iter_mut()) {
            let value = terms
                .get_item(t.name)?
                .ok_or_else(|| PyValueError::new_err(format!("{}: missing from the sensor terms", t.name)))?;
            *slot = match (t.kind, value.extract::<f64>()) {
                (_, Ok(v)) => Draw::Fixed(v),
                (TermKind::Drawn, Err(_)) => draw_of(t.name, &value)?,
                (TermKind::Setting, Err(_)) => {
                    return Err(PyTypeError::new_err(format!("{}: a setting is one number, got {}", t.name, value.get_type().name()?)))
                }
            };
        }
        spec.validate().map_err(to_py)?;
        Ok(PySensorSpec(spec))
    }

    /// The terms outside their plausible range that are warned about rather
    /// than refused: `[(term, why)]` (see `sensor_terms()`'s `plausible`).
    fn warnings(&self) -> Vec<(&'static str, String)> {
        self.0.warnings()
    }
}

/// The table of sensor terms, in draw order: one dict per term (`name`,
/// `group`, `field`, `element`, `unit`, `toml_key`, `default`, `optional`,
/// `drawn`, `per_run`, `limit`, `plausible`, `doc`; `plausible`: `low`, `high`,
/// `beyond` (`"refuse"` or `"warn"`), `reason` and the range in words,
/// `text`, see `rpms_core::sensors::terms::Plausible`; `per_run`: a drawn term certification
/// redraws for every repeat run of a device, see `rpms_core::TermInfo`).
#[pyfunction]
pub(crate) fn sensor_terms(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    TERMS
        .iter()
        .map(|t| {
            let d = PyDict::new(py);
            d.set_item("name", t.name)?;
            d.set_item("group", t.group)?;
            d.set_item("field", t.field)?;
            d.set_item("element", t.element)?;
            d.set_item("unit", t.unit)?;
            d.set_item("toml_key", t.toml_key)?;
            d.set_item("default", t.default)?;
            d.set_item("optional", t.optional)?;
            d.set_item("drawn", t.kind == TermKind::Drawn)?;
            d.set_item("per_run", t.per_run)?;
            d.set_item("limit", limit_name(t.limit))?;
            let p = PyDict::new(py);
            p.set_item("low", t.plausible.low)?;
            p.set_item("high", t.plausible.high)?;
            p.set_item("beyond", match t.plausible.beyond {
                Beyond::Refuse => "refuse",
                Beyond::Warn => "warn",
            })?;
            p.set_item("reason", t.plausible.reason)?;
            p.set_item("text", t.plausible.describe(t.unit))?;
            d.set_item("plausible", p)?;
            d.set_item("doc", t.doc)?;
            Ok(d)
        })
        .collect()
}

fn limit_name(limit: Limit) -> &'static str {
    match limit {
        Limit::Finite => "finite",
        Limit::ScaleError => "above -1",
        Limit::NonNegative => "non-negative",
        Limit::Positive => "positive",
        Limit::Probability => "in [0, 1)",
        Limit::Order => "whole, 1 to 8",
        Limit::Bits => "whole, 0 to 32",
        Limit::Count => "whole, 0 or more",
    }
}

/// Sensor truth of a run: `(specific_force, laser_distance,
/// longitudinal_force, lateral_force)`, from the
/// run's states (n, S) and position accelerations (n, S/2).
/// `lateral`: sensors' distance left of the CG, m; `longitudinal`: the
/// longitudinal acceleration per sample, m/s^2 (None: constant speed).
#[pyfunction]
#[pyo3(signature = (vehicle, states, accelerations, offset, road_under_sensor, standoff, gravity, lateral = 0.0, longitudinal = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn sensor_truth_of<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyAny>,
    states: PyReadonlyArray2<'py, f64>,
    accelerations: PyReadonlyArray2<'py, f64>,
    offset: f64,
    road_under_sensor: PyReadonlyArray1<'py, f64>,
    standoff: f64,
    gravity: f64,
    lateral: f64,
    longitudinal: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<(ArrayOut<'py>, ArrayOut<'py>, ArrayOut<'py>, ArrayOut<'py>)> {
    let road = vec1(&road_under_sensor);
    let n = road.len();
    let ax = longitudinal.map(|a| vec1(&a));
    let truth = with_model!(vehicle, m => {
        let states = states.as_array();
        let acc = accelerations.as_array();
        let dof = states.ncols() / 2;
        if states.nrows() != n || acc.nrows() != n || acc.ncols() != dof {
            return Err(PyValueError::new_err("states: rows of states, accelerations and road_under_sensor differ"));
        }
        let resp = Response {
            states: inputs_rows(&states)?,
            accelerations: acc.iter().copied().collect(),
            ..Response::default()
        };
        // Time and distance only pass through the truth; the caller has them.
        let index: Vec<f64> = (0..n).map(|k| k as f64).collect();
        let mount = Mount { offset, lateral, standoff, gravity };
        detached(py, move || sensor_truth_with(&m, &resp, &road, mount, &index, &index, ax.as_deref()))?
    });
    Ok((
        arr1(py, truth.specific_force),
        arr1(py, truth.laser_distance),
        arr1(py, truth.longitudinal_force),
        arr1(py, truth.lateral_force),
    ))
}

/// A sensor truth from Python: a tuple `(specific_force, laser_distance,
/// time, distance)`, optionally followed by `(longitudinal_force,
/// lateral_force)` (m/s^2) and then `(texture_dx, texture_heights)` (m),
/// the macrotexture tile under the laser.
pub(crate) fn truth_of(obj: &Bound<'_, PyAny>) -> PyResult<SensorTruth> {
    let items: Vec<Bound<'_, PyAny>> = obj.extract().map_err(|_| {
        PyTypeError::new_err("truth: expected a tuple (specific_force, laser_distance, time, distance[, longitudinal_force, lateral_force[, texture_dx, texture]])")
    })?;
    if ![4, 6, 8].contains(&items.len()) {
        return Err(PyValueError::new_err(format!("truth: expected 4, 6 or 8 items, got {}", items.len())));
    }
    let array = |k: usize, name: &str| -> PyResult<Vec<f64>> {
        let a: PyReadonlyArray1<'_, f64> =
            items[k].extract().map_err(|_| PyTypeError::new_err(format!("{name}: expected a 1-D float64 array")))?;
        Ok(vec1(&a))
    };
    let mut t = SensorTruth {
        specific_force: array(0, "specific_force")?,
        laser_distance: array(1, "laser_distance")?,
        time: array(2, "time")?,
        distance: array(3, "distance")?,
        ..SensorTruth::default()
    };
    if items.len() >= 6 {
        t.longitudinal_force = array(4, "longitudinal_force")?;
        t.lateral_force = array(5, "lateral_force")?;
    }
    if items.len() == 8 {
        let dx: f64 = items[6].extract().map_err(|_| PyTypeError::new_err("texture_dx: expected a number (m)"))?;
        t.texture = Some(Texture::new(dx, array(7, "texture")?).map_err(to_py)?);
    }
    let n = t.specific_force.len();
    for (name, v) in [("laser_distance", &t.laser_distance), ("time", &t.time), ("distance", &t.distance)] {
        if v.len() != n {
            return Err(PyValueError::new_err(format!("{name}: truth arrays must all have the same length ({} vs {n})", v.len())));
        }
    }
    for (name, v) in [("longitudinal_force", &t.longitudinal_force), ("lateral_force", &t.lateral_force)] {
        if !v.is_empty() && v.len() != n {
            return Err(PyValueError::new_err(format!("{name}: truth arrays must all have the same length ({} vs {n})", v.len())));
        }
    }
    Ok(t)
}

fn readings_dict<'py>(py: Python<'py>, r: Readings) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("acceleration", arr1(py, r.acceleration))?;
    d.set_item("laser", arr1(py, r.laser))?;
    d.set_item("time", arr1(py, r.time))?;
    d.set_item("distance", arr1(py, r.distance))?;
    d.set_item("acc_saturated", r.acc_saturated)?;
    d.set_item("laser_out_of_range", r.laser_out_of_range)?;
    Ok(d)
}

/// Sensor readings of run `run` of a study seeded `seed`, with the drawn
/// terms: `(readings, draws)`. A spec with datasheet terms is read by the
/// time-domain acquisition into intervals of `dx` (m) of reported distance:
/// the readings then hold each sensor's own samples and `intervals`.
/// `corrections` (a dict of [`Corrections`]' fields, see `rpms.calibrate`)
/// are applied after the sensors, as a calibrated device's software does.
#[pyfunction]
#[pyo3(signature = (truth, spec, seed, run, dx = 0.01, corrections = None))]
pub(crate) fn read_sensors<'py>(
    py: Python<'py>,
    truth: &Bound<'py, PyAny>,
    spec: &Bound<'py, PySensorSpec>,
    seed: u64,
    run: u64,
    dx: f64,
    corrections: Option<Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyDict>, Vec<f64>)> {
    let truth = truth_of(truth)?;
    let spec = spec.get().0.clone();
    let corrections = corrections.filter(|c| !c.is_none()).map(|c| corrections_of(&c)).transpose()?.unwrap_or_default();
    if !spec.needs_acquisition() {
        let (r, drawn) = detached(py, move || {
            let mut rng = run_rng(seed, run);
            let sensors = Sensors { corrections, ..spec.draw(&mut rng) };
            Ok((read(&truth, &sensors, &mut rng), sensors.drawn().to_vec()))
        })?;
        return Ok((readings_dict(py, r)?, drawn));
    }
    let (raw, iv, drawn) = detached(py, move || {
        let (sensors, raw, iv) = acquire_run(&truth, &spec, dx, seed, run, true, corrections)?;
        Ok((raw, iv, sensors.drawn().to_vec()))
    })?;
    Ok((acquired_dict(py, raw, iv)?, drawn))
}

/// Run `run` of a study seeded `seed` through the time-domain acquisition:
/// the sensors drawn from the run's stream, then read from the same stream
/// (as the batch engine does), into intervals of `dx` m, by a device with
/// `corrections`; the raw samples too when `keep_raw`.
pub(crate) fn acquire_run(
    truth: &SensorTruth,
    spec: &SensorSpec,
    dx: f64,
    seed: u64,
    run: u64,
    keep_raw: bool,
    corrections: Corrections,
) -> rpms_core::Result<(Sensors, RawReadings, Intervals)> {
    let acquisition = Acquisition::new(truth, spec, dx)?;
    let mut rng = run_rng(seed, run);
    let sensors = Sensors { corrections, ..spec.draw(&mut rng) };
    let (mut raw, mut iv) = (RawReadings::default(), Intervals::default());
    acquisition.read(&sensors, &mut rng, &mut iv, keep_raw.then_some(&mut raw))?;
    Ok((sensors, raw, iv))
}

fn acquired_dict<'py>(py: Python<'py>, raw: RawReadings, iv: Intervals) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("acceleration", arr1(py, raw.acceleration))?;
    d.set_item("time", arr1(py, raw.acc_time))?;
    d.set_item("distance", arr1(py, raw.distance))?;
    d.set_item("laser", arr1(py, raw.laser))?;
    d.set_item("laser_time", arr1(py, raw.laser_time))?;
    d.set_item("laser_valid", raw.laser_valid.into_pyarray(py))?;
    d.set_item("acc_saturated", iv.acc_saturated)?;
    d.set_item("laser_out_of_range", iv.laser_out_of_range)?;
    d.set_item("laser_dropped", iv.laser_dropped)?;
    let i = PyDict::new(py);
    i.set_item("time", arr1(py, iv.time))?;
    i.set_item("distance", arr1(py, iv.distance))?;
    i.set_item("acceleration", arr1(py, iv.acceleration))?;
    i.set_item("laser", arr1(py, iv.laser))?;
    i.set_item("valid", iv.valid.into_pyarray(py))?;
    d.set_item("intervals", i)?;
    Ok(d)
}
