//! PyO3 bindings of fahv-core: type conversion and error mapping only. The public API lives in
//! the Python package `fahv`; this module is `fahv._core`.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use fahv_core::control::{ControllerConfig, ControllerKind, LiftTreatment, Limits, SmcGains};
use fahv_core::discretization::Discretization;
use fahv_core::iolin::{decoupling_matrix, io_linearization, ElevatorLift};
use fahv_core::reference::{Prefilter, PrefilterOrder};
use fahv_core::sim::{Metrics, Outcome, Scenario, SimConfig, Trace};
use fahv_core::smdo::{Smdo, SmdoGains};
use fahv_core::{hosm::HongLaw, plant, Error, Uncertainty, Vehicle, NU, NX};

/// Raise the `fahv.errors` class that matches a core error.
fn to_py(e: Error) -> PyErr {
    let (class, msg) = match &e {
        Error::Parse { .. } => ("VehicleFileError", e.to_string()),
        Error::Invalid { .. } => ("InvalidInputError", e.to_string()),
        Error::Trim { .. } => ("TrimError", e.to_string()),
        Error::Domain { .. } => ("DomainError", e.to_string()),
        Error::Singular { .. } => ("SingularMatrixError", e.to_string()),
    };
    raise(class, msg)
}

fn raise(class: &str, msg: String) -> PyErr {
    Python::attach(|py| match py.import("fahv.errors").and_then(|m| m.getattr(class)) {
        Ok(cls) => PyErr::from_value(cls.call1((msg,)).unwrap_or_else(|e| e.into_value(py).into_bound(py).into_any())),
        Err(e) => e,
    })
}

fn invalid(field: &str, msg: impl Into<String>) -> PyErr {
    raise("InvalidInputError", format!("{field}: {}", msg.into()))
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
) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, f64, usize)> {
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

// ---- scenario dicts --------------------------------------------------------------------

fn item<'py, T: for<'a> FromPyObject<'a, 'py>>(d: &Bound<'py, PyDict>, key: &str, ctx: &str) -> PyResult<T> {
    let field = if ctx.is_empty() { key.to_string() } else { format!("{ctx}.{key}") };
    let v = d.get_item(key)?.ok_or_else(|| invalid(&field, "missing"))?;
    v.extract::<T>().map_err(|_| {
        invalid(
            &field,
            format!(
                "has the wrong type or length ({}: {})",
                describe(&v),
                v.repr().map(|r| r.to_string()).unwrap_or_default().chars().take(80).collect::<String>()
            ),
        )
    })
}

fn sub<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyDict>> {
    let v = d.get_item(key)?.ok_or_else(|| invalid(key, "missing"))?;
    v.cast_into::<PyDict>().map_err(|_| invalid(key, "must be a dict"))
}

fn vehicle_of(d: &Bound<'_, PyDict>, key: &str) -> PyResult<Vehicle> {
    let v = d.get_item(key)?.ok_or_else(|| invalid(key, "missing"))?;
    let pv = v.cast::<PyVehicle>().map_err(|_| invalid(key, "must be a fahv._core.Vehicle"))?;
    Ok(pv.get().inner.clone())
}

fn scenario_from(d: &Bound<'_, PyDict>) -> PyResult<Scenario> {
    let c = sub(d, "controller")?;
    let kind_name: String = item(&c, "kind", "controller")?;
    let kind = ControllerKind::from_name(&kind_name).ok_or_else(|| {
        invalid(
            "controller.kind",
            format!("unknown controller {kind_name:?}; expected one of {:?}", ControllerKind::NAMES),
        )
    })?;
    let lift_name: String = item(&c, "lift", "controller")?;
    let lift = match lift_name.as_str() {
        "removed" => LiftTreatment::Removed,
        "filtered" => LiftTreatment::FilteredCommand { tau: item(&c, "lift_tau", "controller")? },
        other => {
            return Err(invalid("controller.lift", format!("expected \"removed\" or \"filtered\", got {other:?}")))
        }
    };
    let step = |key: &str| -> PyResult<Discretization> {
        let name: String = item(&c, key, "controller")?;
        Discretization::from_name(&name).ok_or_else(|| {
            invalid(&format!("controller.{key}"), format!("expected one of {:?}, got {name:?}", Discretization::NAMES))
        })
    };
    let (observer_step, law_step) = (step("observer_step")?, step("law_step")?);
    let limits = match c.get_item("limits")? {
        Some(l) if !l.is_none() => {
            let l = l.cast_into::<PyDict>().map_err(|_| invalid("controller.limits", "must be a dict or None"))?;
            let lim = Limits {
                phi_c: item(&l, "phi_c", "controller.limits")?,
                delta_e: item(&l, "delta_e", "controller.limits")?,
            };
            for (k, [lo, hi]) in [("controller.limits.phi_c", lim.phi_c), ("controller.limits.delta_e", lim.delta_e)] {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(invalid(k, format!("needs finite lo < hi, got ({lo}, {hi})")));
                }
            }
            Some(lim)
        }
        _ => None,
    };
    let controller = ControllerConfig {
        kind,
        lambda: item(&c, "lambda", "controller")?,
        gains_v: item(&c, "gains_V", "controller")?,
        gains_h: item(&c, "gains_h", "controller")?,
        p: item(&c, "p", "controller")?,
        smdo: SmdoGains {
            lipschitz: item(&c, "smdo_L", "controller")?,
            lambda: item(&c, "smdo_lambda", "controller")?,
        },
        observer_step,
        law_step,
        lift,
        smc: SmcGains {
            lambda: item(&c, "smc_lambda", "controller")?,
            k: item(&c, "smc_k", "controller")?,
            boundary: item(&c, "smc_boundary", "controller")?,
        },
        limits,
    };
    let p = sub(d, "prefilter")?;
    let order: u32 = item(&p, "order", "prefilter")?;
    let order = match order {
        2 => PrefilterOrder::Second,
        4 => PrefilterOrder::Fourth,
        o => return Err(invalid("prefilter.order", format!("must be 2 or 4, got {o}"))),
    };
    let prefilter = Prefilter { omega: item(&p, "omega", "prefilter")?, zeta: item(&p, "zeta", "prefilter")?, order };
    let s = sub(d, "sim")?;
    let record_every: i64 = item(&s, "record_every", "sim")?;
    if record_every < 1 {
        return Err(invalid("record_every", format!("must be >= 1, got {record_every}")));
    }
    let sim = SimConfig {
        dt: item(&s, "dt", "sim")?,
        duration: item(&s, "duration", "sim")?,
        record_every: record_every as usize,
        tracking_from: item(&s, "tracking_from", "sim")?,
        chatter_from: item(&s, "chatter_from", "sim")?,
        final_window: item(&s, "final_window", "sim")?,
        settle_eps: item(&s, "settle_eps", "sim")?,
        highpass_hz: item(&s, "highpass_hz", "sim")?,
    };
    for (k, v) in [
        ("sim.tracking_from", sim.tracking_from),
        ("sim.chatter_from", sim.chatter_from),
        ("sim.final_window", sim.final_window),
        ("sim.settle_eps", sim.settle_eps),
        ("sim.highpass_hz", sim.highpass_hz),
    ] {
        if !v.is_finite() {
            return Err(invalid(k, format!("must be finite, got {v}")));
        }
    }
    if sim.final_window < 0.0 {
        return Err(invalid("sim.final_window", format!("must be >= 0, got {}", sim.final_window)));
    }
    for (k, v) in [("sim.settle_eps", sim.settle_eps), ("sim.highpass_hz", sim.highpass_hz)] {
        if v <= 0.0 {
            return Err(invalid(k, format!("must be > 0, got {v}")));
        }
    }
    let mut truth = vehicle_of(d, "truth")?;
    // Mass and inertia dispersions of the truth plant (Monte-Carlo), default 1.
    if let Some(sc) = d.get_item("truth_scale")? {
        let [m, iyy]: [f64; 2] = sc.extract().map_err(|_| invalid("truth_scale", "must be (mass, inertia) factors"))?;
        if !(m.is_finite() && m > 0.0 && iyy.is_finite() && iyy > 0.0) {
            return Err(invalid("truth_scale", format!("factors must be finite and > 0, got ({m}, {iyy})")));
        }
        truth.m *= m;
        truth.iyy *= iyy;
    }
    Ok(Scenario {
        truth,
        design: vehicle_of(d, "design")?,
        uncertainty: Uncertainty::from_array(item(d, "uncertainty", "")?),
        x0: item(d, "initial_state", "")?,
        u0: item(d, "initial_inputs", "")?,
        command: item(d, "command", "")?,
        prefilter,
        controller,
        sim,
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
    ] {
        d.set_item(k, trace_array(py, v)?)?;
    }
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
/// Ctrl-C and tells the workers to stop. Returns results in input order.
fn run_detached(py: Python<'_>, scenarios: Vec<Scenario>, workers: usize) -> PyResult<Vec<fahv_core::Result<Outcome>>> {
    let stop = AtomicBool::new(false);
    let (results, signal) = py.detach(|| {
        std::thread::scope(|scope| {
            let handle =
                scope.spawn(|| fahv_core::sim::simulate_many(&scenarios, workers, &|| stop.load(Ordering::Relaxed)));
            let mut signal = None;
            while !handle.is_finished() {
                std::thread::sleep(Duration::from_millis(20));
                if signal.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        stop.store(true, Ordering::Relaxed);
                        signal = Some(e);
                    }
                }
            }
            let results = handle.join().unwrap_or_else(|_| Vec::new());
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

#[pyfunction]
fn simulate<'py>(py: Python<'py>, scenario: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let scenario = scenario.cast::<PyDict>().map_err(|_| {
            invalid("scenario", format!("must be a dict (Scenario.to_native()), got {}", describe(scenario)))
        })?;
        let sc = scenario_from(scenario)?;
        let mut out = run_detached(py, vec![sc], 1)?;
        let o = out.pop().expect("one result").map_err(to_py)?;
        if o.interrupted {
            return Err(PyKeyboardInterrupt::new_err("simulation interrupted"));
        }
        outcome_dict(py, o)
    })
}

/// Run a batch; returns one dict per scenario, or an exception instance where the
/// scenario was rejected. Ctrl-C raises KeyboardInterrupt (results of the batch are lost;
/// callers keep batches small).
#[pyfunction]
fn simulate_many<'py>(
    py: Python<'py>,
    scenarios: &Bound<'py, PyAny>,
    workers: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyList>> {
    guard(|| {
        let workers: i64 = workers
            .extract()
            .map_err(|_| invalid("workers", format!("expected an integer, got {}", describe(workers))))?;
        if workers < 0 {
            return Err(invalid("workers", format!("must be >= 0 (0 means 1), got {workers}")));
        }
        if scenarios.is_instance_of::<pyo3::types::PyString>() || scenarios.is_instance_of::<PyDict>() {
            return Err(invalid("scenarios", format!("expected a list of dicts, got {}", describe(scenarios))));
        }
        let items: Vec<Bound<'py, PyAny>> = scenarios
            .try_iter()
            .and_then(|it| it.collect::<PyResult<Vec<_>>>())
            .map_err(|_| invalid("scenarios", format!("expected a list of dicts, got {}", describe(scenarios))))?;
        let scs: Vec<Scenario> =
            items
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    scenario_from(s.cast::<PyDict>().map_err(|_| {
                        invalid(&format!("scenarios[{i}]"), format!("must be a dict, got {}", describe(s)))
                    })?)
                })
                .collect::<PyResult<_>>()?;
        // More threads than scenarios only costs thread start-up (and a huge count would
        // try to start that many threads).
        let workers = (workers.max(1) as usize).min(scs.len().max(1));
        let results = run_detached(py, scs, workers)?;
        let out = PyList::empty(py);
        for r in results {
            match r {
                Ok(o) => {
                    if o.interrupted {
                        return Err(PyKeyboardInterrupt::new_err("simulation interrupted"));
                    }
                    out.append(outcome_dict(py, o)?)?
                }
                Err(e) => out.append(to_py(e).into_value(py))?,
            }
        }
        Ok(out)
    })
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyVehicle>()?;
    m.add("STATE_NAMES", plant::STATE_NAMES.to_vec())?;
    m.add("INPUT_NAMES", plant::INPUT_NAMES.to_vec())?;
    m.add("CONTROLLERS", ControllerKind::NAMES.to_vec())?;
    m.add("METRIC_NAMES", Metrics::NAMES.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("CPU_PATH", fahv_core::sim::cpu_path())?;
    for f in [
        wrap_pyfunction!(derivatives, m)?,
        wrap_pyfunction!(forces, m)?,
        wrap_pyfunction!(trim, m)?,
        wrap_pyfunction!(linearize, m)?,
        wrap_pyfunction!(io_linearize, m)?,
        wrap_pyfunction!(decoupling, m)?,
        wrap_pyfunction!(hong_virtual_controls, m)?,
        wrap_pyfunction!(smdo_rate, m)?,
        wrap_pyfunction!(simulate, m)?,
        wrap_pyfunction!(simulate_many, m)?,
    ] {
        m.add_function(f)?;
    }
    Ok(())
}
