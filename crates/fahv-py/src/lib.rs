//! PyO3 bindings of fahv-core: type conversion and error mapping only. The public API lives in
//! the Python package `fahv`; this module is `fahv._core`.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use fahv_core::control::{build, held_output, Control, ControlOutput, ControllerKind, Law, Limits, Measurement};
use fahv_core::iolin::{decoupling_matrix, io_linearization, ElevatorLift};
use fahv_core::native::{reference_values, Native, NativeFn, REF_NAMES};
use fahv_core::num::MulAdd;
use fahv_core::schema::{ScenarioDocument, ScenarioSpec};
use fahv_core::sim::{Metrics, Outcome, Scenario, Signals, Stepper, Trace};
use fahv_core::smdo::{Smdo, SmdoGains};
use fahv_core::tomlfile::strip_index;
use fahv_core::{hosm::HongLaw, plant, Error, Uncertainty, Vehicle, NU, NX};

type Vector<'py> = Bound<'py, PyArray1<f64>>;

/// Which kind of file a parse error came from (it picks the Python class).
#[derive(Clone, Copy)]
enum FileKind {
    Vehicle,
    Scenario,
}

/// Raise the `fahv.errors` class that matches a core error, with its structured fields.
fn to_py(e: Error) -> PyErr {
    to_py_in(e, FileKind::Vehicle)
}

fn to_py_in(e: Error, kind: FileKind) -> PyErr {
    let class = match (&e, kind) {
        (Error::Parse { .. }, FileKind::Vehicle) => "VehicleFileError",
        (Error::Parse { .. }, FileKind::Scenario) => "ScenarioFileError",
        (Error::Invalid { at: Some(_), .. }, _) => "ScenarioValueError",
        (Error::Invalid { .. }, _) => "InvalidInputError",
        (Error::UnknownName { .. }, _) => "UnknownNameError",
        (Error::Trim { .. }, _) => "TrimError",
        (Error::Domain { .. }, _) => "DomainError",
        (Error::Singular { .. }, _) => "SingularMatrixError",
    };
    let at = match &e {
        Error::Parse { at, .. } => Some(at.clone()),
        Error::Invalid { at, .. } => at.clone(),
        _ => None,
    };
    let attrs = ErrorAttrs {
        field: e.field().map(str::to_string),
        file: at.as_ref().map(|a| a.file.clone()),
        line: at.as_ref().and_then(|a| a.line),
        column: at.as_ref().and_then(|a| a.column),
    };
    raise_with(class, e.to_string(), attrs)
}

/// The attributes every `fahv.FahvError` carries.
#[derive(Default)]
struct ErrorAttrs {
    field: Option<String>,
    file: Option<String>,
    line: Option<usize>,
    column: Option<usize>,
}

fn raise(class: &str, msg: String) -> PyErr {
    raise_with(class, msg, ErrorAttrs::default())
}

fn raise_with(class: &str, msg: String, attrs: ErrorAttrs) -> PyErr {
    Python::attach(|py| {
        let make = || -> PyResult<PyErr> {
            let cls = py.import("fahv.errors")?.getattr(class)?;
            let kw = PyDict::new(py);
            kw.set_item("field", attrs.field)?;
            kw.set_item("file", attrs.file)?;
            kw.set_item("line", attrs.line)?;
            kw.set_item("column", attrs.column)?;
            Ok(PyErr::from_value(cls.call((msg,), Some(&kw))?))
        };
        make().unwrap_or_else(|e| e)
    })
}

fn invalid(field: &str, msg: impl Into<String>) -> PyErr {
    to_py(fahv_core::error::invalid(field, msg))
}

/// Run `f`, turning a Rust panic into a `fahv.errors.InternalError` instead of a crash.
fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(raise("InternalError", format!("internal error in fahv-core (please report): {what}")))
        }
    }
}

/// A vehicle definition parsed by the core.
#[pyclass(name = "Vehicle", module = "fahv._core", frozen)]
#[derive(Clone)]
struct PyVehicle {
    inner: Vehicle,
    text: String,
    file: String,
}

#[pymethods]
impl PyVehicle {
    #[new]
    fn new(text: &Bound<'_, PyAny>, file: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text: String = text
            .extract()
            .map_err(|_| invalid("text", format!("expected the TOML text as str, got {}", describe(text))))?;
        let file: String =
            file.extract().map_err(|_| invalid("file", format!("expected str, got {}", describe(file))))?;
        let (text, file) = (text.as_str(), file.as_str());
        guard(|| {
            let inner = Vehicle::from_toml_str(text, file).map_err(to_py)?;
            Ok(PyVehicle { inner, text: text.to_string(), file: file.to_string() })
        })
    }
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }
    #[getter]
    fn file(&self) -> String {
        self.file.clone()
    }
    #[getter]
    fn text(&self) -> String {
        self.text.clone()
    }
    fn __getnewargs__(&self) -> (String, String) {
        (self.text.clone(), self.file.clone())
    }
    /// Plain numbers of the vehicle (the values only; provenance is in the file).
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let v = &self.inner;
        let d = PyDict::new(py);
        for (k, x) in [
            ("m", v.m),
            ("Iyy", v.iyy),
            ("g", v.g),
            ("S", v.s),
            ("cbar", v.cbar),
            ("z_T", v.z_t),
            ("rho0", v.rho0),
            ("h0", v.h0),
            ("hs", v.hs),
            ("zeta_n", v.zeta_n),
            ("omega_n", v.omega_n),
            ("k_ec", v.k_ec),
            ("V_min", v.envelope.v_min),
            ("V_max", v.envelope.v_max),
            ("h_min", v.envelope.h_min),
            ("h_max", v.envelope.h_max),
            ("alpha_min", v.envelope.alpha_min),
            ("alpha_max", v.envelope.alpha_max),
        ] {
            d.set_item(k, x)?;
        }
        d.set_item("omega", v.omega.to_vec())?;
        d.set_item("zeta", v.zeta.to_vec())?;
        d.set_item("thrust_scales_with_qbar", v.thrust_scales_with_qbar)?;
        Ok(d)
    }
}

fn fixed<const N: usize>(a: &PyReadonlyArray1<f64>, field: &str) -> PyResult<[f64; N]> {
    let s = a.as_slice().map_err(|_| invalid(field, "must be a contiguous 1-D float array"))?;
    let out: [f64; N] = s.try_into().map_err(|_| invalid(field, format!("expected {N} elements, got {}", s.len())))?;
    fahv_core::error::check_finite(field, &out).map_err(to_py)?;
    Ok(out)
}

/// What a rejected argument was, for messages: its type, and dtype and shape for arrays.
fn describe(obj: &Bound<'_, PyAny>) -> String {
    let ty = obj.get_type().name().map(|n| n.to_string()).unwrap_or_default();
    match (obj.getattr("dtype"), obj.getattr("shape")) {
        (Ok(d), Ok(s)) => format!(
            "{ty} of dtype {} and shape {}",
            d.str().map(|x| x.to_string()).unwrap_or_default(),
            s.str().map(|x| x.to_string()).unwrap_or_default()
        ),
        _ => ty,
    }
}

/// A 1-D float64 numpy array of N finite numbers (lists, other dtypes and 2-D arrays are
/// rejected with `InvalidInputError` naming the field; the `fahv` package converts for you).
fn arr<const N: usize>(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<[f64; N]> {
    let a = obj.extract::<PyReadonlyArray1<f64>>().map_err(|_| {
        invalid(field, format!("expected a 1-D float64 numpy array of {N} elements, got {}", describe(obj)))
    })?;
    fixed::<N>(&a, field)
}

/// The `vehicle` argument: a `fahv._core.Vehicle` (what `fahv.vehicle(...)._native` holds).
fn vehicle_arg<'a, 'py>(obj: &'a Bound<'py, PyAny>) -> PyResult<&'a PyVehicle> {
    obj.cast::<PyVehicle>().map(|b| b.get()).map_err(|_| {
        invalid("vehicle", format!("expected a fahv._core.Vehicle (fahv.vehicle(name)._native), got {}", describe(obj)))
    })
}

/// The (vehicle, state, inputs) arguments shared by the plant functions.
fn plant_args<'a, 'py>(
    vehicle: &'a Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
) -> PyResult<(&'a PyVehicle, [f64; NX], [f64; NU])> {
    Ok((vehicle_arg(vehicle)?, arr::<NX>(x, "state")?, arr::<NU>(u, "inputs")?))
}

/// A Python number as f64, or `InvalidInputError` naming the field.
fn num(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<f64> {
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Err(invalid(field, format!("expected a number, got {}", describe(obj))));
    }
    obj.extract::<f64>().map_err(|_| invalid(field, format!("expected a number, got {}", describe(obj))))
}

fn opt_num(obj: Option<&Bound<'_, PyAny>>, field: &str) -> PyResult<Option<f64>> {
    match obj {
        Some(o) if !o.is_none() => Ok(Some(num(o, field)?)),
        _ => Ok(None),
    }
}

fn unc_from(a: Option<&Bound<'_, PyAny>>) -> PyResult<Uncertainty> {
    match a {
        None => Ok(Uncertainty::default()),
        Some(a) if a.is_none() => Ok(Uncertainty::default()),
        Some(a) => {
            let m = arr::<4>(a, "uncertainty")?;
            if m.iter().any(|x| *x <= 0.0) {
                return Err(invalid("uncertainty", "multipliers must be > 0"));
            }
            Ok(Uncertainty::from_array(m))
        }
    }
}

#[pyfunction]
#[pyo3(signature = (vehicle, x, u, uncertainty=None))]
fn derivatives<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
    uncertainty: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    guard(|| {
        let (vehicle, x, u) = plant_args(vehicle, x, u)?;
        let dx = plant::derivatives(&vehicle.inner, &x, &u, &unc_from(uncertainty)?);
        Ok(PyArray1::from_slice(py, &dx))
    })
}

#[pyfunction]
#[pyo3(signature = (vehicle, x, u, uncertainty=None))]
fn forces<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
    uncertainty: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let (vehicle, x, u) = plant_args(vehicle, x, u)?;
        let f = plant::truth_forces(&vehicle.inner, &x, &u, &unc_from(uncertainty)?);
        let d = PyDict::new(py);
        for (k, v) in [
            ("L", f.lift),
            ("D", f.drag),
            ("T", f.thrust),
            ("M", f.moment),
            ("N1", f.n[0]),
            ("N2", f.n[1]),
            ("N3", f.n[2]),
            ("qbar", f.qbar),
        ] {
            d.set_item(k, v)?;
        }
        Ok(d)
    })
}

/// Returns (state, inputs, residual, iterations).
#[pyfunction]
#[pyo3(signature = (vehicle, v, h, uncertainty=None))]
fn trim<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
    h: &Bound<'py, PyAny>,
    uncertainty: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Vector<'py>, Vector<'py>, f64, usize)> {
    guard(|| {
        let vehicle = vehicle_arg(vehicle)?;
        let (v, h) = (num(v, "V")?, num(h, "h")?);
        let t = fahv_core::trim::trim(&vehicle.inner, v, h, &unc_from(uncertainty)?).map_err(to_py)?;
        Ok((PyArray1::from_slice(py, &t.state), PyArray1::from_slice(py, &t.inputs), t.residual, t.iterations))
    })
}

type Mat<'py> = Bound<'py, PyArray2<f64>>;

fn mat<'py, const R: usize, const C: usize>(py: Python<'py>, m: &nalgebra::SMatrix<f64, R, C>) -> PyResult<Mat<'py>> {
    let rows: Vec<Vec<f64>> = (0..R).map(|i| (0..C).map(|j| m[(i, j)]).collect()).collect();
    Ok(PyArray2::from_vec2(py, &rows)?)
}

/// Returns (A, B, C, D).
#[pyfunction]
#[pyo3(signature = (vehicle, x, u, uncertainty=None))]
fn linearize<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
    uncertainty: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Mat<'py>, Mat<'py>, Mat<'py>, Mat<'py>)> {
    guard(|| {
        let (vehicle, x, u) = plant_args(vehicle, x, u)?;
        let l = fahv_core::linearize::linearize(&vehicle.inner, &x, &u, &unc_from(uncertainty)?).map_err(to_py)?;
        Ok((mat(py, &l.a)?, mat(py, &l.b)?, mat(py, &l.c)?, mat(py, &l.d)?))
    })
}

fn lift_of(frozen_delta_e: Option<f64>) -> PyResult<ElevatorLift> {
    match frozen_delta_e {
        None => Ok(ElevatorLift::Removed),
        Some(d) if d.is_finite() => Ok(ElevatorLift::Frozen(d)),
        Some(d) => Err(invalid("frozen_delta_e", format!("must be finite, got {d}"))),
    }
}

/// Returns (f (2,), B (2, 2), lower dict) at the 13-element plant state.
#[pyfunction]
#[pyo3(signature = (vehicle, x, frozen_delta_e=None))]
fn io_linearize<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    frozen_delta_e: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Mat<'py>, Bound<'py, PyDict>)> {
    guard(|| {
        let vehicle = vehicle_arg(vehicle)?;
        let x = arr::<NX>(x, "state")?;
        let io = io_linearization(
            &vehicle.inner,
            &fahv_core::iolin::design_state(&x),
            lift_of(opt_num(frozen_delta_e, "frozen_delta_e")?)?,
        );
        let lower = PyDict::new(py);
        for (k, v) in [
            ("V_dot", io.v_dot),
            ("V_ddot", io.v_ddot),
            ("h_dot", io.h_dot),
            ("h_ddot", io.h_ddot),
            ("h_dddot", io.h_dddot),
        ] {
            lower.set_item(k, v)?;
        }
        let b = PyArray2::from_vec2(py, &[io.b[0].to_vec(), io.b[1].to_vec()])?;
        Ok((PyArray1::from_slice(py, &io.f), b, lower))
    })
}

/// Decoupling matrix B only (cheaper, for envelope maps).
#[pyfunction]
#[pyo3(signature = (vehicle, x, frozen_delta_e=None))]
fn decoupling<'py>(
    py: Python<'py>,
    vehicle: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    frozen_delta_e: Option<&Bound<'py, PyAny>>,
) -> PyResult<Mat<'py>> {
    guard(|| {
        let vehicle = vehicle_arg(vehicle)?;
        let x = arr::<NX>(x, "state")?;
        let b = decoupling_matrix(
            &vehicle.inner,
            &fahv_core::iolin::design_state(&x),
            lift_of(opt_num(frozen_delta_e, "frozen_delta_e")?)?,
        );
        Ok(PyArray2::from_vec2(py, &[b[0].to_vec(), b[1].to_vec()])?)
    })
}

/// Hong's virtual controls w_1..w_r for chain state z.
#[pyfunction]
fn hong_virtual_controls<'py>(
    py: Python<'py>,
    z: Vec<f64>,
    gains: Vec<f64>,
    p: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    guard(|| {
        let law = HongLaw::new(&gains, p).map_err(to_py)?;
        if z.len() != law.r {
            return Err(invalid("z", format!("expected {} elements, got {}", law.r, z.len())));
        }
        fahv_core::error::check_finite("z", &z).map_err(to_py)?;
        Ok(PyArray1::from_slice(py, &law.virtual_controls(&z)[..law.r]))
    })
}

/// Rate of the observer state (zeta_0, zeta_1, zeta_2).
#[pyfunction]
#[pyo3(signature = (zeta, s, a, u, lipschitz=3.0, lambdas=(1.5, 1.3, 1.1)))]
fn smdo_rate(zeta: [f64; 3], s: f64, a: f64, u: f64, lipschitz: f64, lambdas: (f64, f64, f64)) -> PyResult<[f64; 3]> {
    guard(|| {
        fahv_core::error::check_finite("zeta", &zeta).map_err(to_py)?;
        fahv_core::error::check_finite("(s, a, u)", &[s, a, u]).map_err(to_py)?;
        if !(lipschitz.is_finite() && lipschitz > 0.0) {
            return Err(invalid("lipschitz", format!("must be finite and > 0, got {lipschitz}")));
        }
        if ![lambdas.0, lambdas.1, lambdas.2].iter().all(|l| l.is_finite() && *l > 0.0) {
            return Err(invalid("lambdas", format!("must be finite and > 0, got {lambdas:?}")));
        }
        let o = Smdo::at(SmdoGains { lipschitz, lambda: [lambdas.0, lambdas.1, lambdas.2] }, zeta);
        Ok(o.rate(s, a, u))
    })
}

// ---- scenarios ---------------------------------------------------------------------------

/// A scenario spec from the plain dict `fahv.Scenario.to_spec()` gives; a wrong type or an
/// unknown key names the field's path.
fn spec_from(obj: &Bound<'_, PyAny>) -> PyResult<ScenarioSpec> {
    if !obj.is_instance_of::<PyDict>() {
        return Err(invalid("scenario", format!("must be a dict (Scenario.to_spec()), got {}", describe(obj))));
    }
    let mut de = pythonize::Depythonizer::from_object(obj);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." { "scenario".to_string() } else { strip_index(&path) };
        let at = if path == field { String::new() } else { format!(" at {path}") };
        invalid(&field, format!("wrong type or key{at} ({})", e.inner()))
    })
}

/// A serializable core value as plain Python data (dicts, lists, numbers); a failure is a bug.
fn to_python<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, value).map_err(|e| raise("InternalError", e.to_string()))
}

/// The core scenario of (spec, truth, design) arguments.
fn resolved(
    spec: &Bound<'_, PyAny>,
    truth: &Bound<'_, PyAny>,
    design: Option<&Bound<'_, PyAny>>,
) -> PyResult<Scenario> {
    let spec = spec_from(spec)?;
    let truth = vehicle_arg(truth)?;
    let design = match design {
        Some(d) if !d.is_none() => Some(vehicle_arg(d)?),
        _ => None,
    };
    spec.resolve(&truth.inner, design.map(|d| &d.inner)).map_err(to_py)
}

/// The defaults of every scenario field (what `fahv.Scenario()` starts from).
#[pyfunction]
fn scenario_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    to_python(py, &ScenarioSpec::default())
}

/// The complete spec (every field, defaults filled in) of a partial one; wrong types and
/// unknown keys raise `InvalidInputError` naming the field.
#[pyfunction]
fn normalize_scenario<'py>(py: Python<'py>, spec: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| to_python(py, &spec_from(spec)?))
}

/// Check a scenario as a run would and return its initial (state, inputs).
#[pyfunction]
#[pyo3(signature = (spec, truth, design=None))]
fn resolve_scenario<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
    truth: &Bound<'py, PyAny>,
    design: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Vector<'py>, Vector<'py>)> {
    guard(|| {
        let sc = resolved(spec, truth, design)?;
        Ok((PyArray1::from_slice(py, &sc.x0), PyArray1::from_slice(py, &sc.u0)))
    })
}

/// (samples, bytes) a complete run of the scenario records, after every check a run makes;
/// `signals` as for `simulate_many`.
#[pyfunction]
#[pyo3(signature = (spec, truth, design=None, *, signals=None))]
fn recorded_samples(
    spec: &Bound<'_, PyAny>,
    truth: &Bound<'_, PyAny>,
    design: Option<&Bound<'_, PyAny>>,
    signals: Option<&Bound<'_, PyAny>>,
) -> PyResult<(usize, f64)> {
    guard(|| {
        let mut sc = resolved(spec, truth, design)?;
        sc.sim.signals = signals_arg(signals)?;
        sc.recorded_samples().map_err(to_py)
    })
}

/// The `signals` argument: None (every signal), or names of `SIGNAL_NAMES` (none: time only).
fn signals_arg(signals: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Signals>> {
    let Some(s) = signals.filter(|s| !s.is_none()) else { return Ok(None) };
    let names: Option<Vec<String>> = if s.is_instance_of::<pyo3::types::PyString>() { None } else { s.extract().ok() };
    let names = names
        .ok_or_else(|| invalid("signals", format!("expected None or a list of signal names, got {}", describe(s))))?;
    Signals::named(&names).map(Some).map_err(to_py)
}

/// The batch width `lanes` selects (None: the default), or InvalidInputError naming `lanes`.
#[pyfunction]
#[pyo3(signature = (lanes=None))]
fn lane_width(lanes: Option<i64>) -> PyResult<usize> {
    fahv_core::sim::lane_width(lanes).map_err(to_py)
}

/// The width of `monte_carlo`'s chunks: `lanes`'s batch width, narrowed where full batches
/// of `runs` runs would leave one of `workers` workers idle (the rule of `simulate_many`).
#[pyfunction]
fn batch_width(lanes: Option<i64>, runs: &Bound<'_, PyAny>, workers: &Bound<'_, PyAny>) -> PyResult<usize> {
    // A Python int is unbounded: counts past a usize saturate, and below one count as one.
    let count = |n: &Bound<'_, PyAny>| -> PyResult<usize> {
        match n.extract::<usize>() {
            Ok(n) => Ok(n.max(1)),
            Err(_) if n.gt(0)? => Ok(usize::MAX),
            Err(_) => Ok(1),
        }
    };
    fahv_core::sim::batch_width(lanes, count(runs)?, count(workers)?).map_err(to_py)
}

/// The bytes one run may record (`FAHV_MAX_RECORD_BYTES`, or what `set_max_record_bytes` set).
#[pyfunction]
fn max_record_bytes() -> PyResult<u64> {
    fahv_core::limits::max_record_bytes().map_err(to_py)
}

/// Set the bytes one run may record for this process; None: back to the environment's or the
/// default. `fahv.set_limits` checks the argument.
#[pyfunction]
#[pyo3(signature = (bytes=None))]
fn set_max_record_bytes(bytes: Option<u64>) -> PyResult<()> {
    fahv_core::limits::set_max_record_bytes(bytes).map_err(to_py)
}

/// Parse a scenario file: {"scenario": spec, "description", "montecarlo", "compare"}.
#[pyfunction]
fn parse_scenario_file<'py>(py: Python<'py>, text: &str, file: &str) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let doc = ScenarioDocument::from_toml_str(text, file).map_err(|e| to_py_in(e, FileKind::Scenario))?;
        to_python(py, &doc)
    })
}

/// (line, column) where a scenario file gives `field`, or Nones.
#[pyfunction]
fn locate_field(text: &str, file: &str, field: &str) -> PyResult<(Option<usize>, Option<usize>)> {
    guard(|| {
        let at = fahv_core::schema::locate_field(text, file, field).map_err(|e| to_py_in(e, FileKind::Scenario))?;
        Ok((at.line, at.column))
    })
}

/// A recorded trace as a (channels, samples) array that owns the trace's buffer (no copy).
fn trace_array<'py>(py: Python<'py>, t: Trace) -> PyResult<Mat<'py>> {
    let shape = [t.channels(), t.len()];
    PyArray1::from_vec(py, t.into_row_major()).reshape(shape)
}

fn outcome_dict<'py>(py: Python<'py>, o: Outcome) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let r = o.record;
    d.set_item("signal_names", r.signal_names())?;
    d.set_item("time", PyArray1::from_vec(py, r.time))?;
    for (k, v) in [
        ("states", r.states),
        ("inputs", r.inputs),
        ("ref_V", r.ref_v),
        ("ref_h", r.ref_h),
        ("chain_V", r.chain_v),
        ("chain_h", r.chain_h),
        ("d_hat", r.d_hat),
        ("surface", r.surface),
        ("exogenous", r.exogenous),
    ] {
        d.set_item(k, trace_array(py, v)?)?;
    }
    d.set_item("signals", trace_array(py, r.signals)?)?;
    let m = PyDict::new(py);
    for (k, v) in Metrics::NAMES.iter().zip(o.metrics.values()) {
        m.set_item(*k, v)?;
    }
    d.set_item("metrics", m)?;
    d.set_item("success", o.success)?;
    d.set_item("message", o.message)?;
    d.set_item("t_end", o.t_end)?;
    d.set_item("steps", o.steps)?;
    d.set_item("interrupted", o.interrupted)?;
    Ok(d)
}

/// Run scenarios on a worker thread pool with the GIL released; the calling thread polls for
/// Ctrl-C every 20 ms and tells the workers to stop. It waits on a channel, not a sleep, so a
/// call returns as soon as its runs finish (a sleep made every call last at least one tick).
/// `cancel` (a `threading.Event`, polled with Ctrl-C) stops the runs too: signals reach only
/// the main thread, and a caller on another thread is stopped through it; its runs come
/// back interrupted. Returns results in input order. `lanes` is the batch width of the
/// batched loop (None: its default; 1: one run at a time).
fn run_detached(
    py: Python<'_>,
    scenarios: Vec<Scenario>,
    workers: usize,
    lanes: Option<i64>,
    cancel: Option<&Py<PyAny>>,
) -> PyResult<Vec<fahv_core::Result<Outcome>>> {
    let stop = AtomicBool::new(false);
    let (results, signal) = py.detach(|| {
        std::thread::scope(|scope| {
            let (done, finished) = mpsc::channel();
            let (runs, stop) = (&scenarios, &stop);
            let handle = scope.spawn(move || {
                let out = fahv_core::sim::simulate_many_lanes(runs, workers, lanes, &|| stop.load(Ordering::Relaxed));
                // The receiver outlives the thread (it is joined below), so the send succeeds.
                let _ = done.send(out);
            });
            let mut signal = None;
            let results = loop {
                match finished.recv_timeout(Duration::from_millis(20)) {
                    Ok(out) => break out,
                    // The worker panicked: no results (reported below).
                    Err(RecvTimeoutError::Disconnected) => break Vec::new(),
                    Err(RecvTimeoutError::Timeout) if signal.is_none() => {
                        match Python::attach(|py| cancelled(py, cancel)) {
                            Err(e) => {
                                stop.store(true, Ordering::Relaxed);
                                signal = Some(e);
                            }
                            Ok(true) => stop.store(true, Ordering::Relaxed),
                            Ok(false) => {}
                        }
                    }
                    Err(RecvTimeoutError::Timeout) => {}
                }
            };
            // Joined here so that a panic is caught, not re-raised by the scope.
            let _ = handle.join();
            (results, signal)
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    if results.len() != scenarios.len() {
        return Err(raise("InternalError", "a simulation thread panicked".into()));
    }
    Ok(results)
}

/// A pending Ctrl-C (as its error), else whether `cancel.is_set()`.
fn cancelled(py: Python<'_>, cancel: Option<&Py<PyAny>>) -> PyResult<bool> {
    py.check_signals()?;
    match cancel {
        Some(c) => c.bind(py).call_method0("is_set")?.is_truthy(),
        None => Ok(false),
    }
}

/// Run one scenario: `spec` from `fahv.Scenario.to_spec()`, the truth vehicle and the design
/// model (None: the nominal truth).
#[pyfunction]
#[pyo3(signature = (spec, truth, design=None, controller=None))]
fn simulate<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
    truth: &Bound<'py, PyAny>,
    design: Option<&Bound<'py, PyAny>>,
    controller: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let sc = resolved(spec, truth, design)?;
        if let Some(c) = controller.filter(|c| !c.is_none()) {
            return match c.cast::<PyNativeController>() {
                Ok(n) => simulate_native(py, &sc, native_law(&sc, n.get(), py)),
                Err(_) => simulate_python(py, &sc, c),
            };
        }
        let mut out = run_detached(py, vec![sc], 1, Some(1), None)?;
        let o = out.pop().expect("one result").map_err(to_py)?;
        if o.interrupted {
            return Err(PyKeyboardInterrupt::new_err("simulation interrupted"));
        }
        outcome_dict(py, o)
    })
}

// ---- user controllers and step-wise runs ---------------------------------------------------

/// A Python controller's `ref`: the reference and its derivatives (the keys of
/// `SimulationResult.references`), then the loop's error integrals, in the order of the
/// native controllers' `ref` array (`native::REF_NAMES`).
fn reference_dict<'py>(py: Python<'py>, m: &Measurement) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in REF_NAMES.iter().zip(reference_values(m)) {
        d.set_item(*k, v)?;
    }
    Ok(d)
}

/// A Python callable `f(t, x, ref) -> (phi_c, delta_e)` as the loop's controller. The first
/// exception it raises (or a result that is not two numbers) stops the run and is kept to be
/// raised to the caller.
struct PyLaw {
    f: Py<PyAny>,
    limits: Option<Limits>,
    err: Option<PyErr>,
}

impl PyLaw {
    fn call(&self, py: Python<'_>, t: f64, m: &Measurement) -> PyResult<[f64; 2]> {
        let x = PyArray1::from_slice(py, &m.x);
        let r = self.f.bind(py).call1((t, x, reference_dict(py, m)?))?;
        let bad = || invalid("controller", format!("must return (phi_c, delta_e), two numbers; got {}", describe(&r)));
        let v: Vec<f64> = r.extract().map_err(|_| bad())?;
        v.try_into().map_err(|_| bad())
    }
}

impl Control for PyLaw {
    fn control<M: MulAdd>(&mut self, t: f64, m: &Measurement, _dt: f64) -> fahv_core::Result<ControlOutput> {
        match Python::attach(|py| self.call(py, t, m)) {
            Ok(u) => held_output(u, self.limits),
            Err(e) => {
                let msg = Python::attach(|py| format!("the Python controller raised {}", e.value(py)));
                self.err.get_or_insert(e);
                Err(fahv_core::error::invalid("controller", msg))
            }
        }
    }
}

/// A compiled C-ABI controller (`fahv.controllers.CFunction`): the function's address, its
/// `user_data` pointer, and the Python objects that keep both alive. Built only by
/// `CFunction`, which checks the address; `_core` is private.
#[pyclass(name = "NativeController", module = "fahv._core", frozen)]
struct PyNativeController {
    address: usize,
    user_data: usize,
    keep: Py<PyAny>,
}

#[pymethods]
impl PyNativeController {
    #[new]
    fn new(address: &Bound<'_, PyAny>, user_data: &Bound<'_, PyAny>, keep: Py<PyAny>) -> PyResult<Self> {
        let addr = |obj: &Bound<'_, PyAny>, field: &str| {
            obj.extract::<usize>().map_err(|_| {
                invalid(
                    field,
                    format!("expected an address (an int in [0, 2**{}) ), got {}", usize::BITS, describe(obj)),
                )
            })
        };
        let (address, user_data) = (addr(address, "address")?, addr(user_data, "user_data")?);
        if address == 0 {
            return Err(invalid("address", "is NULL: not a function"));
        }
        Ok(PyNativeController { address, user_data, keep })
    }
    #[getter]
    fn address(&self) -> usize {
        self.address
    }
    #[getter]
    fn user_data(&self) -> usize {
        self.user_data
    }
}

/// A native controller of a run, with the objects that keep its function alive.
struct NativeLaw {
    law: Native,
    _keep: Py<PyAny>,
}

fn native_law(sc: &Scenario, c: &PyNativeController, py: Python<'_>) -> NativeLaw {
    // SAFETY: `CFunction` checked that the address is an executable function of the
    // documented signature where it can (a ctypes prototype, Numba's signature), and holds
    // the function and user_data objects (`keep`), which this law keeps for the run. The
    // rest is the documented contract a user's function signs up to.
    let law = unsafe {
        let f = std::mem::transmute::<usize, NativeFn>(c.address);
        Native::new(f, c.user_data as *mut std::ffi::c_void, sc.controller.limits)
    };
    NativeLaw { law, _keep: c.keep.clone_ref(py) }
}

/// A step-wise run's controller: the scenario's built-in law, a Python callable or a native
/// function.
#[allow(clippy::large_enum_variant)]
enum AnyLaw {
    Builtin(Law),
    Python(PyLaw),
    Native(NativeLaw),
}

impl Control for AnyLaw {
    #[inline(always)]
    fn control<M: MulAdd>(&mut self, t: f64, m: &Measurement, dt: f64) -> fahv_core::Result<ControlOutput> {
        match self {
            AnyLaw::Builtin(l) => l.control::<M>(t, m, dt),
            AnyLaw::Python(l) => l.control::<M>(t, m, dt),
            AnyLaw::Native(l) => l.law.control::<M>(t, m, dt),
        }
    }
}

fn any_law(sc: &Scenario, controller: Option<&Bound<'_, PyAny>>) -> PyResult<AnyLaw> {
    match controller.filter(|c| !c.is_none()) {
        Some(c) => match c.cast::<PyNativeController>() {
            Ok(n) => Ok(AnyLaw::Native(native_law(sc, n.get(), c.py()))),
            Err(_) => Ok(AnyLaw::Python(python_law(sc, c)?)),
        },
        None => Ok(AnyLaw::Builtin(build(&sc.controller, &sc.design, sc.u0[1]).map_err(to_py)?)),
    }
}

fn python_law(sc: &Scenario, f: &Bound<'_, PyAny>) -> PyResult<PyLaw> {
    if !f.is_callable() {
        return Err(invalid("controller", format!("must be callable as f(t, x, ref), got {}", describe(f))));
    }
    Ok(PyLaw { f: f.clone().unbind(), limits: sc.controller.limits, err: None })
}

/// One run with a Python controller, on the calling thread with the GIL held (the
/// controller needs it at every sample); Ctrl-C is polled every 4096 steps.
fn simulate_python<'py>(py: Python<'py>, sc: &Scenario, f: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let mut law = python_law(sc, f)?;
    let signal = std::cell::RefCell::new(None);
    let stop = || match py.check_signals() {
        Ok(()) => false,
        Err(e) => {
            signal.borrow_mut().replace(e);
            true
        }
    };
    let o = fahv_core::sim::simulate_with(sc, &mut law, &stop).map_err(to_py)?;
    if let Some(e) = law.err.take().or(signal.into_inner()) {
        return Err(e);
    }
    outcome_dict(py, o)
}

/// One run with a native controller, on the calling thread with the GIL released (taken
/// back every 4096 steps to poll Ctrl-C; a ctypes callback takes it itself).
fn simulate_native<'py>(py: Python<'py>, sc: &Scenario, mut law: NativeLaw) -> PyResult<Bound<'py, PyDict>> {
    let signal = std::sync::Mutex::new(None);
    let stop = || {
        Python::attach(|py| match py.check_signals() {
            Ok(()) => false,
            Err(e) => {
                signal.lock().map(|mut s| s.replace(e)).ok();
                true
            }
        })
    };
    let o = py.detach(|| fahv_core::sim::simulate_with(sc, &mut law.law, &stop)).map_err(to_py)?;
    if let Some(e) = signal.into_inner().ok().flatten() {
        return Err(e);
    }
    if o.interrupted {
        return Err(PyKeyboardInterrupt::new_err("simulation interrupted"));
    }
    outcome_dict(py, o)
}

/// A closed-loop run taken a step at a time (`fahv.Simulator`).
#[pyclass(name = "Simulator", module = "fahv._core")]
struct PySimulator {
    st: Stepper<Scenario, AnyLaw>,
}

impl PySimulator {
    /// One step (`u` overriding the controller's output), then more until `end` steps were
    /// taken or the run stops; without the GIL when the controller is native.
    fn advance_to(&mut self, py: Python<'_>, end: usize, u: Option<[f64; 2]>) -> PyResult<bool> {
        let native = matches!(self.st.controller(), AnyLaw::Native(_));
        let st = &mut self.st;
        let mut go = move || {
            guard(|| {
                let mut more = fahv_core::sim::advance(st, u);
                while more && st.steps().0 < end {
                    more = fahv_core::sim::advance(st, None);
                }
                Ok(more)
            })
        };
        let more = if native { py.detach(go) } else { go() };
        self.raised()?;
        more
    }

    /// The controller's kept exception, if it raised.
    fn raised(&mut self) -> PyResult<()> {
        match controller_error(&mut self.st) {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

fn controller_error(st: &mut Stepper<Scenario, AnyLaw>) -> Option<PyErr> {
    match st.controller_mut() {
        AnyLaw::Python(l) => l.err.take(),
        AnyLaw::Builtin(_) | AnyLaw::Native(_) => None,
    }
}

#[pymethods]
impl PySimulator {
    #[new]
    #[pyo3(signature = (spec, truth, design=None, controller=None))]
    fn new(
        spec: &Bound<'_, PyAny>,
        truth: &Bound<'_, PyAny>,
        design: Option<&Bound<'_, PyAny>>,
        controller: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        guard(|| {
            let sc = resolved(spec, truth, design)?;
            let law = any_law(&sc, controller)?;
            Ok(PySimulator { st: Stepper::new(sc, law).map_err(to_py)? })
        })
    }
    #[getter]
    fn t(&self) -> f64 {
        self.st.time()
    }
    /// (steps taken, steps of the horizon).
    #[getter]
    fn steps(&self) -> (usize, usize) {
        self.st.steps()
    }
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> Vector<'py> {
        PyArray1::from_slice(py, &self.st.state())
    }
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        reference_dict(py, &self.st.measurement())
    }
    /// Why the run stopped (failure), or None.
    #[getter]
    fn stopped(&self) -> Option<String> {
        self.st.stopped().map(str::to_string)
    }
    /// One step of dt; `u` replaces the controller's output at this sample.
    #[pyo3(signature = (u=None))]
    fn step(&mut self, py: Python<'_>, u: Option<&Bound<'_, PyAny>>) -> PyResult<bool> {
        let u =
            match u.filter(|u| !u.is_none()) {
                Some(u) => Some(u.extract::<[f64; 2]>().map_err(|_| {
                    invalid("u", format!("expected (phi_c, delta_e), two numbers; got {}", describe(u)))
                })?),
                None => None,
            };
        self.advance_to(py, 0, u)
    }
    /// Step until `steps` steps were taken (moving the horizon there if it is earlier);
    /// returns whether the run can go on. Ctrl-C is polled every 4096 steps.
    fn run(&mut self, py: Python<'_>, steps: usize) -> PyResult<bool> {
        self.st.extend_to(steps);
        let mut more = true;
        while more && self.st.steps().0 < steps {
            let end = (self.st.steps().0 / 4096 + 1) * 4096;
            more = self.advance_to(py, end.min(steps), None)?;
            py.check_signals()?;
        }
        Ok(more && self.st.stopped().is_none())
    }
    /// The outcome so far (the run can go on). At the horizon the final sample is taken
    /// first, as `simulate` takes it.
    fn result<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (k, n) = self.st.steps();
        if k == n && self.st.stopped().is_none() {
            self.advance_to(py, 0, None)?;
        }
        outcome_dict(py, self.st.outcome())
    }
}

/// A built-in law as a component: `update(t, x, ref)` steps it once (`fahv.controllers`).
#[pyclass(name = "BuiltinLaw", module = "fahv._core")]
struct PyBuiltinLaw {
    law: Law,
    dt: f64,
    /// The error integrals when `ref` does not carry them (forward Euler).
    int_e: [f64; 2],
    last: ControlOutput,
}

#[pymethods]
impl PyBuiltinLaw {
    #[new]
    #[pyo3(signature = (spec, truth, design=None))]
    fn new(spec: &Bound<'_, PyAny>, truth: &Bound<'_, PyAny>, design: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        guard(|| {
            let sc = resolved(spec, truth, design)?;
            let law = build(&sc.controller, &sc.design, sc.u0[1]).map_err(to_py)?;
            Ok(PyBuiltinLaw { law, dt: sc.sim.dt, int_e: [0.0; 2], last: ControlOutput::default() })
        })
    }
    /// One sample: (phi_c, delta_e) after the scenario's limits.
    fn update(&mut self, t: f64, x: &Bound<'_, PyAny>, r: &Bound<'_, PyAny>) -> PyResult<(f64, f64)> {
        let x = arr::<NX>(x, "x")?;
        let get = |k: &str| -> PyResult<f64> {
            let v = r.get_item(k).map_err(|_| invalid("ref", format!("has no key {k:?}")))?;
            num(&v, &format!("ref[{k:?}]"))
        };
        let (mut ref_v, mut ref_h) = ([0.0; 5], [0.0; 5]);
        for (out, keys) in [&mut ref_v, &mut ref_h].into_iter().zip(REF_NAMES.chunks(5)) {
            for (o, k) in out.iter_mut().zip(keys) {
                *o = get(k)?;
            }
        }
        let given = [get(REF_NAMES[10]).ok(), get(REF_NAMES[11]).ok()];
        let int_e = match given {
            [Some(a), Some(b)] => [a, b],
            _ => self.int_e,
        };
        let m = Measurement { x, ref_v, ref_h, int_e };
        let out = guard(|| fahv_core::sim::control_once(&mut self.law, t, &m, self.dt).map_err(to_py))?;
        self.int_e[0] += self.dt * (x[plant::ix::V] - ref_v[0]);
        self.int_e[1] += self.dt * (x[plant::ix::H] - ref_h[0]);
        self.last = out;
        Ok((out.u[0], out.u[1]))
    }
    /// The observer's disturbance estimates at the last update.
    #[getter]
    fn d_hat(&self) -> (f64, f64) {
        (self.last.d_hat[0], self.last.d_hat[1])
    }
    /// The switching variables (s-chain tops) at the last update.
    #[getter]
    fn surface(&self) -> (f64, f64) {
        (self.last.surface[0], self.last.surface[1])
    }
}

/// Run a batch of (spec, truth, design) triples; returns one dict per run, or an exception
/// instance where the scenario was rejected. Ctrl-C raises KeyboardInterrupt (results of the
/// batch are lost; callers keep batches small). `lanes`: runs per batch of the batched loop
/// (None: the core's default, 1: one run at a time; the results are the same bits).
/// `cancel`: a `threading.Event`; once it is set the runs stop and KeyboardInterrupt is
/// raised, as for Ctrl-C (how a caller stops calls on other threads). `signals`: the names
/// (`SIGNAL_NAMES`) of the only signals every run records, returned as `signals`, a (k,
/// samples) array in the order of `signal_names` (no name: time only); None records them
/// all, by group.
#[pyfunction]
#[pyo3(signature = (scenarios, workers, lanes=None, cancel=None, *, signals=None))]
fn simulate_many<'py>(
    py: Python<'py>,
    scenarios: &Bound<'py, PyAny>,
    workers: &Bound<'py, PyAny>,
    lanes: Option<&Bound<'py, PyAny>>,
    cancel: Option<&Bound<'py, PyAny>>,
    signals: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyList>> {
    guard(|| {
        let signals = signals_arg(signals)?;
        let cancel = cancel.filter(|c| !c.is_none()).map(|c| c.clone().unbind());
        let workers: i64 = workers
            .extract()
            .map_err(|_| invalid("workers", format!("expected an integer, got {}", describe(workers))))?;
        if workers < 0 {
            return Err(invalid("workers", format!("must be >= 0 (0 means 1), got {workers}")));
        }
        let lanes: Option<i64> = match lanes {
            Some(l) if !l.is_none() => Some(
                l.extract()
                    .map_err(|_| invalid("lanes", format!("expected an integer or None, got {}", describe(l))))?,
            ),
            _ => None,
        };
        fahv_core::sim::lane_width(lanes).map_err(to_py)?;
        let expected =
            || invalid("scenarios", format!("expected a list of (spec, truth, design), got {}", describe(scenarios)));
        if scenarios.is_instance_of::<pyo3::types::PyString>() || scenarios.is_instance_of::<PyDict>() {
            return Err(expected());
        }
        let items: Vec<Bound<'py, PyAny>> =
            scenarios.try_iter().and_then(|it| it.collect::<PyResult<Vec<_>>>()).map_err(|_| expected())?;
        // A rejected scenario is that run's result, not the batch's failure.
        let mut slots: Vec<Result<usize, PyErr>> = Vec::with_capacity(items.len());
        let mut scs = Vec::new();
        for (i, item) in items.iter().enumerate() {
            let triple: (Bound<'py, PyAny>, Bound<'py, PyAny>, Option<Bound<'py, PyAny>>) =
                item.extract().map_err(|_| {
                    invalid(
                        &format!("scenarios[{i}]"),
                        format!("expected (spec, truth, design), got {}", describe(item)),
                    )
                })?;
            match resolved(&triple.0, &triple.1, triple.2.as_ref()) {
                Ok(mut sc) => {
                    sc.sim.signals = signals;
                    slots.push(Ok(scs.len()));
                    scs.push(sc);
                }
                Err(e) => slots.push(Err(e)),
            }
        }
        // More threads than scenarios only costs thread start-up.
        let workers = (workers.max(1) as usize).min(scs.len().max(1));
        let mut results: Vec<Option<fahv_core::Result<Outcome>>> =
            run_detached(py, scs, workers, lanes, cancel.as_ref())?.into_iter().map(Some).collect();
        let out = PyList::empty(py);
        for slot in slots {
            match slot.map(|k| results[k].take().expect("each result once")) {
                Ok(Ok(o)) if o.interrupted => return Err(PyKeyboardInterrupt::new_err("simulation interrupted")),
                Ok(Ok(o)) => out.append(outcome_dict(py, o)?)?,
                Ok(Err(e)) => out.append(to_py(e).into_value(py))?,
                Err(e) => out.append(e.into_value(py))?,
            }
        }
        Ok(out)
    })
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyVehicle>()?;
    m.add_class::<PySimulator>()?;
    m.add_class::<PyBuiltinLaw>()?;
    m.add_class::<PyNativeController>()?;
    m.add("NATIVE_REF_NAMES", REF_NAMES.to_vec())?;
    m.add("STATE_NAMES", plant::STATE_NAMES.to_vec())?;
    m.add("INPUT_NAMES", plant::INPUT_NAMES.to_vec())?;
    m.add("CONTROLLERS", ControllerKind::NAMES.to_vec())?;
    m.add("METRIC_NAMES", Metrics::NAMES.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("CPU_PATH", fahv_core::sim::cpu_path())?;
    m.add("BATCH_PATH", fahv_core::sim::batch_path())?;
    m.add("DEFAULT_MAX_RECORD_BYTES", fahv_core::limits::DEFAULT_MAX_RECORD_BYTES)?;
    m.add("RECORD_CHANNELS", fahv_core::sim::Record::CHANNELS)?;
    m.add("SIGNAL_NAMES", fahv_core::sim::SIGNAL_NAMES.to_vec())?;
    m.add("EXOGENOUS_NAMES", fahv_core::sim::EXOGENOUS_NAMES.to_vec())?;
    for f in [
        wrap_pyfunction!(derivatives, m)?,
        wrap_pyfunction!(forces, m)?,
        wrap_pyfunction!(trim, m)?,
        wrap_pyfunction!(linearize, m)?,
        wrap_pyfunction!(io_linearize, m)?,
        wrap_pyfunction!(decoupling, m)?,
        wrap_pyfunction!(hong_virtual_controls, m)?,
        wrap_pyfunction!(smdo_rate, m)?,
        wrap_pyfunction!(scenario_defaults, m)?,
        wrap_pyfunction!(normalize_scenario, m)?,
        wrap_pyfunction!(resolve_scenario, m)?,
        wrap_pyfunction!(recorded_samples, m)?,
        wrap_pyfunction!(max_record_bytes, m)?,
        wrap_pyfunction!(lane_width, m)?,
        wrap_pyfunction!(batch_width, m)?,
        wrap_pyfunction!(set_max_record_bytes, m)?,
        wrap_pyfunction!(parse_scenario_file, m)?,
        wrap_pyfunction!(locate_field, m)?,
        wrap_pyfunction!(simulate, m)?,
        wrap_pyfunction!(simulate_many, m)?,
    ] {
        m.add_function(f)?;
    }
    Ok(())
}
