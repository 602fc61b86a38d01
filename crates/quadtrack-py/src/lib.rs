//! The native module `quadtrack._quadtrack` of the Python package `quadtrack`: a thin layer over
//! the runtime crate `quadtrack` (the law's layout, validated parameters, the law's step at one
//! point or many, and the deployable flight controller). The package's public API, its
//! documentation and its type stubs are in `python/quadtrack/`.
//!
//! Rules of this layer: every number crosses as a NumPy array of the declared dtype (float64, or
//! float32 for an f32 flight controller) and shape, checked here with a `TypeError` (dtype) or a
//! `ValueError` (shape) naming the argument; a bad point of `evaluate` is a `PointError`
//! (a `ValueError`) naming its index and the field; a bad measurement of the flight controller is
//! a fallback status, as in Rust. Non-contiguous arrays are read through their strides.

use numpy::ndarray::{Array1, Array2};
use numpy::{
    Element, IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyKeyError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use quadtrack::flight::{self, Fallback, Measurement, Status};
use quadtrack::layout::{self, f_d_hat, r, x, Bound as SlotBound, Slot};
use quadtrack::rejoin;
use quadtrack::{Controller, Error, Precision, Variant, N_OUTPUTS, OUTPUT_NAMES, OUTPUT_SIZES};

pyo3::create_exception!(
    _quadtrack,
    PointError,
    PyValueError,
    "A point of `evaluate` where the law cannot be evaluated; `index` is the point's index in the batch (None for a single point), `field` the input or quantity at fault."
);

// ---------------------------------------------------------------------------------------------
// The layout
// ---------------------------------------------------------------------------------------------

fn bound_tuple(b: SlotBound) -> (Option<f64>, bool) {
    match b {
        SlotBound::Unbounded => (None, false),
        SlotBound::Inclusive(v) => (Some(v), true),
        SlotBound::Exclusive(v) => (Some(v), false),
    }
}

/// Every input of the generated law with its slots, as plain dicts (the Python module
/// `quadtrack.layout` wraps them).
#[pyfunction]
fn layout_table(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let inputs = PyList::empty(py);
    for input in &layout::INPUTS {
        let slots = PyList::empty(py);
        for s in input.slots {
            let d = PyDict::new(py);
            d.set_item("name", s.name)?;
            d.set_item("input", input.name)?;
            d.set_item("offset", s.offset)?;
            d.set_item("size", s.size)?;
            d.set_item("unit", s.unit)?;
            d.set_item("doc", s.doc)?;
            d.set_item("group", s.group)?;
            d.set_item("min", bound_tuple(s.min))?;
            d.set_item("max", bound_tuple(s.max))?;
            d.set_item("default", s.default)?;
            d.set_item("paper", s.paper.map(|v| v.to_vec()))?;
            slots.append(d)?;
        }
        let d = PyDict::new(py);
        d.set_item("name", input.name)?;
        d.set_item("size", input.size)?;
        d.set_item("doc", input.doc)?;
        d.set_item("slots", slots)?;
        inputs.append(d)?;
    }
    Ok(inputs)
}

/// Whether `v` lies in the valid range of the slot called `name` (`Slot::admits`).
#[pyfunction]
fn slot_admits(name: &str, v: f64) -> PyResult<bool> {
    layout::INPUTS
        .iter()
        .find_map(|i| i.slot(name))
        .map(|s| s.admits(v))
        .ok_or_else(|| PyKeyError::new_err(format!("no input has a slot {name:?}")))
}

/// The outputs of the law's step, in order, with their sizes.
#[pyfunction]
fn output_names() -> Vec<(&'static str, usize)> {
    OUTPUT_NAMES.iter().copied().zip(OUTPUT_SIZES).collect()
}

// ---------------------------------------------------------------------------------------------
// Parameters
// ---------------------------------------------------------------------------------------------

fn p_slot(name: &str) -> PyResult<&'static Slot> {
    quadtrack::params::slot(name).ok_or_else(|| {
        let known: Vec<&str> = layout::p::SLOTS.iter().map(|s| s.name).collect();
        PyKeyError::new_err(format!(
            "unknown parameter slot {name:?} (the slots of p: {})",
            known.join(", ")
        ))
    })
}

/// A number or a sequence of numbers, as f64 values (`what` names the argument).
fn floats(v: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(x) = v.extract::<f64>() {
        return Ok(vec![x]);
    }
    v.extract::<Vec<f64>>().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected a number or a sequence of numbers, got {}",
            type_name(v)
        ))
    })
}

/// The Python type name of `v`, for error messages.
fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string())
}

fn value_error(e: &Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The law's parameter vector p (vehicle and gains), read and set by slot name.
#[pyclass(module = "quadtrack._quadtrack", from_py_object)]
#[derive(Clone)]
struct Params {
    inner: quadtrack::Params,
}

#[pymethods]
impl Params {
    /// The paper's Section 6 (slots without a Section 6 value at their defaults).
    #[staticmethod]
    fn paper() -> Self {
        Params {
            inner: quadtrack::Params::paper(),
        }
    }

    /// Every slot at its default; slots without one are unset (NaN) until set.
    #[staticmethod]
    fn defaults() -> Self {
        Params {
            inner: quadtrack::Params::defaults(),
        }
    }

    /// The parameters of a whole vector p (float64, `layout.p.size` entries), validated.
    #[staticmethod]
    fn from_array(p: &Bound<'_, PyAny>) -> PyResult<Self> {
        let v = vector::<f64, { layout::p::SIZE }>(p, "p")?;
        let inner = quadtrack::Params::from_array(v);
        inner.validate().map_err(|e| value_error(&e))?;
        Ok(Params { inner })
    }

    /// Sets slot `name`: one number for every entry, or one per entry; refused (nothing changed)
    /// for an unknown slot (`KeyError`), a wrong number of values or a value out of the slot's
    /// range (`ValueError` naming the slot and entry).
    fn set(&mut self, name: &str, values: &Bound<'_, PyAny>) -> PyResult<()> {
        let slot = p_slot(name)?;
        let vals = floats(values, name)?;
        self.inner.set(slot, &vals).map_err(|e| value_error(&e))
    }

    /// The entries of slot `name`.
    fn get<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let slot = p_slot(name)?;
        Ok(Array1::from(self.inner.get(slot).to_vec())
            .into_dyn()
            .into_pyarray(py))
    }

    /// The whole vector p, in the layout's order.
    fn to_array<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        Array1::from(self.inner.as_array().to_vec())
            .into_dyn()
            .into_pyarray(py)
    }

    fn __getitem__<'py>(
        &self,
        py: Python<'py>,
        name: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.get(py, name)
    }

    fn __setitem__(&mut self, name: &str, values: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set(name, values)
    }

    /// The slot names of p, in order.
    #[staticmethod]
    fn names() -> Vec<&'static str> {
        layout::p::SLOTS.iter().map(|s| s.name).collect()
    }

    /// A copy with the given slots set (`Params.paper().with_(K1=0.8, k3=10)`); refused as `set`.
    #[pyo3(signature = (**slots))]
    fn with_(&self, slots: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut out = self.clone();
        if let Some(d) = slots {
            for (k, v) in d.iter() {
                out.set(&k.extract::<String>()?, &v)?;
            }
        }
        Ok(out)
    }

    /// Checks every entry against its slot's range; `ValueError` naming the first bad one.
    fn validate(&self) -> PyResult<()> {
        self.inner.validate().map_err(|e| value_error(&e))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.extract::<Params>().is_ok_and(|o| {
            o.inner.as_array().map(f64::to_bits) == self.inner.as_array().map(f64::to_bits)
        })
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    fn __repr__(&self) -> String {
        let parts: Vec<String> = layout::p::SLOTS
            .iter()
            .map(|s| {
                let v = self.inner.get(s);
                if v.len() == 1 {
                    format!("{}={}", s.name, v[0])
                } else {
                    let items: Vec<String> = v.iter().map(|x| x.to_string()).collect();
                    format!("{}=[{}]", s.name, items.join(", "))
                }
            })
            .collect();
        format!("Params({})", parts.join(", "))
    }
}

// ---------------------------------------------------------------------------------------------
// Arrays in
// ---------------------------------------------------------------------------------------------

fn dtype_name(a: &Bound<'_, PyUntypedArray>) -> String {
    a.dtype()
        .str()
        .map_or_else(|_| "?".into(), |s| s.to_string())
}

/// `v` as a NumPy array of element type `T`, or a `TypeError` naming `what` and the dtype.
fn typed<'py, T: Element>(
    v: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, T>> {
    match v.cast::<PyArrayDyn<T>>() {
        Ok(a) => a.try_readonly().map_err(|e| {
            PyValueError::new_err(format!("{what}: the array cannot be read now: {e}"))
        }),
        Err(_) => {
            let py = v.py();
            let want = numpy::dtype::<T>(py).str()?.to_string();
            Err(match v.cast::<PyUntypedArray>() {
                Ok(a) => PyTypeError::new_err(format!(
                    "{what}: expected a numpy array of dtype {want}, got dtype {}",
                    dtype_name(a)
                )),
                Err(_) => PyTypeError::new_err(format!(
                    "{what}: expected a numpy array of dtype {want}, got {}",
                    type_name(v)
                )),
            })
        }
    }
}

/// A one-dimensional array of exactly `N` entries.
fn vector<T: Element + Copy + Default, const N: usize>(
    v: &Bound<'_, PyAny>,
    what: &str,
) -> PyResult<[T; N]> {
    let a = typed::<T>(v, what)?;
    let view = a.as_array();
    if view.shape() != [N] {
        return Err(PyValueError::new_err(format!(
            "{what}: expected shape ({N},), got {:?}",
            view.shape()
        )));
    }
    let mut out = [T::default(); N];
    for (o, v) in out.iter_mut().zip(view.iter()) {
        *o = *v;
    }
    Ok(out)
}

/// A batch input: shape `(N,)` (one row, broadcast over the batch) or `(n, N)`.
struct Rows<'py> {
    array: PyReadonlyArrayDyn<'py, f64>,
    batched: bool,
}

impl<'py> Rows<'py> {
    fn new(v: &Bound<'py, PyAny>, what: &str, width: usize) -> PyResult<Self> {
        let array = typed::<f64>(v, what)?;
        let shape = array.shape().to_vec();
        let batched = match shape.as_slice() {
            [w] if *w == width => false,
            [_, w] if *w == width => true,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "{what}: expected shape ({width},) or (n, {width}), got {shape:?}"
                )))
            }
        };
        Ok(Rows { array, batched })
    }

    fn len(&self) -> Option<usize> {
        self.batched.then(|| self.array.shape()[0])
    }
}

/// Row `i` of rows stored one after the other (`rows_of`; a single row stands for every row:
/// broadcast).
#[inline]
fn row<const N: usize>(rows: &[f64], i: usize) -> [f64; N] {
    let k = if rows.len() == N { 0 } else { i };
    let mut out = [0.0; N];
    out.copy_from_slice(&rows[k * N..(k + 1) * N]);
    out
}

// ---------------------------------------------------------------------------------------------
// evaluate
// ---------------------------------------------------------------------------------------------

fn parse_variant(s: &str) -> PyResult<Variant> {
    s.parse::<Variant>().map_err(|_| {
        PyValueError::new_err(format!(
            "variant: expected \"exact\" or \"paper\", got {s:?}"
        ))
    })
}

fn parse_precision(s: &str) -> PyResult<Precision> {
    match s {
        "f64" | "float64" => Ok(Precision::F64),
        "f32" | "float32" => Ok(Precision::F32),
        _ => Err(PyValueError::new_err(format!(
            "precision: expected \"f64\" or \"f32\", got {s:?}"
        ))),
    }
}

/// The input or quantity an error of the law's step is about.
fn field(e: &Error) -> String {
    match *e {
        Error::NonFiniteInput { quantity, index } => format!("{quantity}[{index}]"),
        Error::NonUnitQuaternion { .. } => "q".into(),
        Error::OmegaThreeNotPositive { .. } => "Omega_3".into(),
        Error::DetG1NotPositive { .. } => "det_G1".into(),
        Error::NonFiniteResult { quantity } => quantity.into(),
        Error::InvalidParameter { name, .. } | Error::InvalidOption { name, .. } => name.into(),
        Error::WrongSize { name, .. } => name.into(),
        Error::InvalidGeometry { .. } => "geometry".into(),
    }
}

fn point_error(py: Python<'_>, index: Option<usize>, e: &Error) -> PyErr {
    let f = field(e);
    let msg = match index {
        Some(i) => format!("point {i}: {f}: {e}"),
        None => format!("{f}: {e}"),
    };
    let err = PointError::new_err(msg);
    let value = err.value(py);
    // Attribute setting on a fresh exception instance cannot fail; if it ever did, the message
    // still names the point and the field.
    let _ = value.setattr("index", index);
    let _ = value.setattr("field", f);
    err
}

/// Every named output of the law's step at one point or a batch (see the package docs).
#[pyfunction]
#[pyo3(signature = (x, r, params, f_d_hat=None, variant="exact", precision="f64"))]
fn evaluate<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    r: &Bound<'py, PyAny>,
    params: &Params,
    f_d_hat: Option<&Bound<'py, PyAny>>,
    variant: &str,
    precision: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let ctrl = Controller::new(params.inner, parse_variant(variant)?)
        .map_err(|e| value_error(&e))?
        .with_precision(parse_precision(precision)?);
    let xs = Rows::new(x, "x", x::SIZE)?;
    let rs = Rows::new(r, "r", r::SIZE)?;
    let zeros = Array1::<f64>::zeros(f_d_hat::SIZE)
        .into_dyn()
        .into_pyarray(py);
    let fd_obj = f_d_hat.cloned().unwrap_or_else(|| zeros.into_any());
    let fds = Rows::new(&fd_obj, "f_d_hat", f_d_hat::SIZE)?;
    let lens: Vec<(usize, &str)> = [(xs.len(), "x"), (rs.len(), "r"), (fds.len(), "f_d_hat")]
        .into_iter()
        .filter_map(|(n, w)| n.map(|n| (n, w)))
        .collect();
    if let Some(&(n0, w0)) = lens.first() {
        if let Some(&(n, w)) = lens.iter().find(|(n, _)| *n != n0) {
            return Err(PyValueError::new_err(format!(
                "batch sizes differ: {w0} has {n0} rows, {w} has {n}"
            )));
        }
    }
    let batch = lens.first().map(|&(n, _)| n);
    let n = batch.unwrap_or(1);
    let (xv, rv, fv) = (rows_of(&xs), rows_of(&rs), rows_of(&fds));
    let (xv, rv, fv) = (&*xv, &*rv, &*fv);
    // Each output in an array of its own, filled point by point without the GIL.
    let result = py.detach(|| -> Result<Vec<Vec<f64>>, (usize, Error)> {
        let mut outs: Vec<Vec<f64>> = OUTPUT_SIZES.iter().map(|s| vec![0.0; n * s]).collect();
        for i in 0..n {
            let flat = ctrl
                .step_flat(
                    &row::<{ x::SIZE }>(xv, i),
                    &row::<{ r::SIZE }>(rv, i),
                    &row::<{ f_d_hat::SIZE }>(fv, i),
                )
                .map_err(|e| (i, e))?;
            let mut start = 0;
            for (out, &size) in outs.iter_mut().zip(&OUTPUT_SIZES) {
                out[i * size..(i + 1) * size].copy_from_slice(&flat[start..start + size]);
                start += size;
            }
        }
        Ok(outs)
    });
    let outs = result.map_err(|(i, e)| point_error(py, batch.map(|_| i), &e))?;
    let d = PyDict::new(py);
    for ((name, size), v) in OUTPUT_NAMES.iter().zip(OUTPUT_SIZES).zip(outs) {
        match (batch, size) {
            (None, 1) => d.set_item(*name, v[0])?,
            (None, _) | (Some(_), 1) => d.set_item(*name, Array1::from(v).into_pyarray(py))?,
            (Some(_), _) => {
                let a = Array2::from_shape_vec((n, size), v)
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
                d.set_item(*name, a.into_pyarray(py))?
            }
        }
    }
    Ok(d)
}

/// The benchmark baseline of `evaluate` (not API; benches/bench.py): the generated exact step
/// over the same points in a plain Rust loop, every flat output written, no checks, with the GIL
/// released. Returns the seconds the loop took and a checksum of the outputs (so the loop is
/// not optimised away).
#[pyfunction]
fn _baseline_loop(
    py: Python<'_>,
    x: &Bound<'_, PyAny>,
    r: &Bound<'_, PyAny>,
    params: &Params,
) -> PyResult<(f64, f64)> {
    let (xr, rr) = (Rows::new(x, "x", x::SIZE)?, Rows::new(r, "r", r::SIZE)?);
    let (xs, rs) = (rows_of(&xr), rows_of(&rr));
    let (xs, rs) = (&*xs, &*rs);
    if xs.len() / x::SIZE != rs.len() / r::SIZE {
        return Err(PyValueError::new_err(
            "x and r need the same number of rows",
        ));
    }
    let p = *params.inner.as_array();
    Ok(py.detach(|| {
        let n = xs.len() / x::SIZE;
        let fd = [0.0; f_d_hat::SIZE];
        let mut out = vec![0.0; n * N_OUTPUTS];
        let start = std::time::Instant::now();
        for (i, o) in out.chunks_exact_mut(N_OUTPUTS).enumerate() {
            let step = quadtrack_generated::exact::step(
                &row::<{ x::SIZE }>(xs, i),
                &row::<{ r::SIZE }>(rs, i),
                &p,
                &fd,
            );
            o.copy_from_slice(&step.to_flat());
        }
        let secs = start.elapsed().as_secs_f64();
        (secs, std::hint::black_box(out).iter().sum())
    }))
}

/// The rows of a batch input one after the other: the array's own memory when it is
/// C-contiguous, else a copy read through its strides (so that the loop can run without the GIL
/// on plain memory).
fn rows_of<'a>(rows: &'a Rows<'_>) -> std::borrow::Cow<'a, [f64]> {
    // `as_slice` also accepts Fortran order, whose memory is column by column: C order only.
    match rows.array.as_slice() {
        Ok(s) if rows.array.is_c_contiguous() => std::borrow::Cow::Borrowed(s),
        _ => std::borrow::Cow::Owned(rows.array.as_array().iter().copied().collect()),
    }
}

// ---------------------------------------------------------------------------------------------
// Rotor geometry
// ---------------------------------------------------------------------------------------------

/// Four rotors' body positions, spins and torque/thrust ratio: (3)/(66) generalised.
#[pyclass(module = "quadtrack._quadtrack", frozen, from_py_object)]
#[derive(Clone)]
struct RotorGeometry {
    inner: quadtrack::allocation::RotorGeometry,
}

#[pymethods]
impl RotorGeometry {
    #[new]
    fn new(positions: Vec<Vec<f64>>, spins: Vec<f64>, ratio: f64) -> PyResult<Self> {
        let rows: Vec<[f64; 2]> = positions
            .iter()
            .map(|p| {
                <[f64; 2]>::try_from(p.as_slice()).map_err(|_| {
                    PyValueError::new_err(format!(
                        "positions: each rotor's position is [x, y], got {} numbers",
                        p.len()
                    ))
                })
            })
            .collect::<PyResult<_>>()?;
        let positions = <[[f64; 2]; 4]>::try_from(rows.as_slice()).map_err(|_| {
            PyValueError::new_err(format!("positions: expected 4 rotors, got {}", rows.len()))
        })?;
        let spins = <[f64; 4]>::try_from(spins.as_slice()).map_err(|_| {
            PyValueError::new_err(format!("spins: expected 4 values, got {}", spins.len()))
        })?;
        quadtrack::allocation::RotorGeometry::new(positions, spins, ratio)
            .map(|inner| RotorGeometry { inner })
            .map_err(|e| value_error(&e))
    }

    /// The paper's '+' layout of (3) with arm length `l` and yaw coefficient `ca`.
    #[staticmethod]
    fn plus(l: f64, ca: f64) -> PyResult<Self> {
        quadtrack::allocation::RotorGeometry::plus(l, ca)
            .map(|inner| RotorGeometry { inner })
            .map_err(|e| value_error(&e))
    }

    /// Total thrust and body moment of four rotor forces, (3) generalised.
    fn wrench<'py>(&self, py: Python<'py>, forces: [f64; 4]) -> (f64, Bound<'py, PyArrayDyn<f64>>) {
        let (f, tau) = self.inner.forward(&forces);
        (f, arr(py, &tau))
    }

    /// The rotor forces of a thrust and moment, (66) generalised.
    fn forces<'py>(&self, py: Python<'py>, f: f64, tau: [f64; 3]) -> Bound<'py, PyArrayDyn<f64>> {
        arr(py, &self.inner.inverse(f, &tau))
    }

    /// The rotors' body positions [x, y] (m).
    #[getter]
    fn positions(&self) -> Vec<[f64; 2]> {
        self.inner.positions().to_vec()
    }

    /// The spin directions (+1 or -1).
    #[getter]
    fn spins(&self) -> [f64; 4] {
        self.inner.spins()
    }

    /// The torque/thrust ratio (m).
    #[getter]
    fn ratio(&self) -> f64 {
        self.inner.ratio()
    }

    fn __repr__(&self) -> String {
        format!(
            "RotorGeometry(positions={:?}, spins={:?}, ratio={})",
            self.inner.positions(),
            self.inner.spins(),
            self.inner.ratio()
        )
    }
}

// ---------------------------------------------------------------------------------------------
// The flight controller
// ---------------------------------------------------------------------------------------------

/// The controller in its precision, alone or with the rejoin planner in front
/// (`quadtrack::rejoin::RejoinFlight`, whose planner is optional). The pyclass lives on Python's
/// heap already, so the f32 variant's unused space is not worth a second allocation and
/// indirection per step.
#[derive(Clone)]
#[allow(clippy::large_enum_variant)]
enum Inner {
    F64(rejoin::RejoinFlight<f64>),
    F32(rejoin::RejoinFlight<f32>),
}

/// A diagonal gain or a 3-vector: one number for every axis, or three.
fn three(v: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 3]> {
    let vals = floats(v, what)?;
    match vals.as_slice() {
        [a] => Ok([*a; 3]),
        [a, b, c] => Ok([*a, *b, *c]),
        _ => Err(PyValueError::new_err(format!(
            "{what}: expected one number or three, got {}",
            vals.len()
        ))),
    }
}

fn gain_pair(
    v: Option<&Bound<'_, PyAny>>,
    what: (&str, &str),
) -> PyResult<Option<([f64; 3], [f64; 3])>> {
    let Some(v) = v else { return Ok(None) };
    if v.is_none() {
        return Ok(None);
    }
    let (a, b): (Bound<'_, PyAny>, Bound<'_, PyAny>) = v.extract().map_err(|_| {
        PyTypeError::new_err(format!("expected a pair ({}, {}) of gains", what.0, what.1))
    })?;
    Ok(Some((three(&a, what.0)?, three(&b, what.1)?)))
}

/// The rejoin planner's settings of a dict: `accel` (m/s^2, required: see
/// quadtrack::rejoin::accel_budget) and `engage`, `replan`, `hold`, `min_duration`, which
/// default to `RejoinConfig::with_accel`'s (as a scenario's `[rejoin]` table does).
fn rejoin_config(d: &Bound<'_, PyDict>) -> PyResult<rejoin::RejoinConfig> {
    const KEYS: [&str; 5] = ["engage", "replan", "hold", "accel", "min_duration"];
    for k in d.keys() {
        let k: String = k.extract()?;
        if !KEYS.contains(&k.as_str()) {
            return Err(PyValueError::new_err(format!(
                "rejoin: unknown setting {k:?} (settings: {})",
                KEYS.join(", ")
            )));
        }
    }
    // A setting's value, if given; a non-number names the setting.
    let get = |name: &str| -> PyResult<Option<f64>> {
        d.get_item(name)?
            .map(|v| {
                v.extract::<f64>()
                    .map_err(|_| PyTypeError::new_err(format!("rejoin.{name}: expected a number")))
            })
            .transpose()
    };
    let accel = get("accel")?.ok_or_else(|| {
        PyValueError::new_err(
            "rejoin.accel is required (the bound on the planned offset's acceleration, m/s^2)",
        )
    })?;
    let dflt = rejoin::RejoinConfig::with_accel(accel);
    let c = rejoin::RejoinConfig {
        engage: get("engage")?.unwrap_or(dflt.engage),
        replan: get("replan")?.unwrap_or(dflt.replan),
        hold: get("hold")?.unwrap_or(dflt.hold),
        min_duration: get("min_duration")?.unwrap_or(dflt.min_duration),
        ..dflt
    };
    c.validate().map_err(|e| option_error(&e))?;
    Ok(c)
}

/// quadtrack::rejoin::accel_budget: the largest offset acceleration `accel` (m/s^2) that keeps a
/// rejoin plan feasible, times `margin`: min(g - sup_zdd, 4 f_max / m - g - sup_acc), condition (6)
/// along the plan and the feedforward thrust within the four rotors' total 4 f_max. Not positive:
/// no feasible plan.
#[pyfunction]
#[pyo3(signature = (params, f_max, sup_acc=0.0, sup_zdd=0.0, margin=1.0))]
fn rejoin_accel_budget(
    params: &Params,
    f_max: f64,
    sup_acc: f64,
    sup_zdd: f64,
    margin: f64,
) -> f64 {
    rejoin::accel_budget(&params.inner, f_max, sup_acc, sup_zdd, margin)
}

fn option_error(e: &Error) -> PyErr {
    PyValueError::new_err(format!("{}: {e}", field(e)))
}

/// What one step of the flight controller did, and the command to apply.
#[pyclass(module = "quadtrack._quadtrack", frozen)]
struct Step {
    status: &'static str,
    error: Option<String>,
    error_field: Option<String>,
    f: f64,
    tau: [f64; 3],
    rotors: [f64; 4],
    law_rotors: [f64; 4],
    v1: [f64; 3],
    eta1_hat: [f64; 3],
    f_d_hat: [f64; 3],
    tau_d_hat: [f64; 3],
}

fn arr<'py, const N: usize>(py: Python<'py>, a: &[f64; N]) -> Bound<'py, PyArrayDyn<f64>> {
    Array1::from(a.to_vec()).into_dyn().into_pyarray(py)
}

#[pymethods]
impl Step {
    /// "ok", "saturated" or "fallback".
    #[getter]
    fn status(&self) -> &'static str {
        self.status
    }
    /// Why the step fell back (None otherwise).
    #[getter]
    fn error(&self) -> Option<String> {
        self.error.clone()
    }
    /// The input or quantity at fault on a fallback (e.g. "q", "eta1[0]", "Omega_3").
    #[getter]
    fn error_field(&self) -> Option<String> {
        self.error_field.clone()
    }
    /// Whether the law's own command is applied (status "ok" or "saturated").
    #[getter]
    fn ok(&self) -> bool {
        self.status != "fallback"
    }
    /// Applied total thrust (N).
    #[getter]
    fn f(&self) -> f64 {
        self.f
    }
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        arr(py, &self.tau)
    }
    #[getter]
    fn rotors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        arr(py, &self.rotors)
    }
    #[getter]
    fn law_rotors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        arr(py, &self.law_rotors)
    }
    #[getter]
    fn v1<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        arr(py, &self.v1)
    }
    #[getter]
    fn eta1_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        arr(py, &self.eta1_hat)
    }
    #[getter]
    fn f_d_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        arr(py, &self.f_d_hat)
    }
    #[getter]
    fn tau_d_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        arr(py, &self.tau_d_hat)
    }
    fn __repr__(&self) -> String {
        format!(
            "Step(status={:?}, f={}, tau={:?}, rotors={:?}{})",
            self.status,
            self.f,
            self.tau,
            self.rotors,
            self.error
                .as_ref()
                .map_or_else(String::new, |e| format!(", error={e:?}"))
        )
    }
}

fn widen<const N: usize, S: flight::Real>(a: [S; N]) -> [f64; N] {
    a.map(S::to_f64)
}

fn to_step<S: flight::Real>(s: flight::Step<S>) -> Step {
    let (status, error, error_field) = match s.status {
        Status::Ok => ("ok", None, None),
        Status::Saturated => ("saturated", None, None),
        Status::Fallback(e) => ("fallback", Some(e.to_string()), Some(field(&e))),
    };
    Step {
        status,
        error,
        error_field,
        f: s.command.f.to_f64(),
        tau: widen(s.command.tau),
        rotors: widen(s.command.rotors),
        law_rotors: widen(s.law_rotors),
        v1: widen(s.v1),
        eta1_hat: widen(s.eta1_hat),
        f_d_hat: widen(s.f_d_hat),
        tau_d_hat: widen(s.tau_d_hat),
    }
}

/// The deployable flight controller (quadtrack::flight::FlightController) in f64 or f32.
#[pyclass(module = "quadtrack._quadtrack")]
struct FlightController {
    inner: Inner,
    period: f64,
}

#[pymethods]
impl FlightController {
    #[new]
    #[pyo3(signature = (params, period, *, variant="exact", precision="f64", velocity_observer=None,
        disturbance_observer=None, compensate_force=false, compensate_moment=false,
        initial_velocity_estimate=None, rotor_limits=(0.0, f64::INFINITY), geometry=None,
        fallback="hold_last", rejoin=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        params: &Params,
        period: f64,
        variant: &str,
        precision: &str,
        velocity_observer: Option<&Bound<'_, PyAny>>,
        disturbance_observer: Option<&Bound<'_, PyAny>>,
        compensate_force: bool,
        compensate_moment: bool,
        initial_velocity_estimate: Option<&Bound<'_, PyAny>>,
        rotor_limits: (f64, f64),
        geometry: Option<RotorGeometry>,
        fallback: &str,
        rejoin: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut o = flight::Options::new(period);
        o.variant = parse_variant(variant)?;
        o.velocity_observer = gain_pair(velocity_observer, ("K01", "K02"))?;
        o.disturbance_observer = gain_pair(disturbance_observer, ("Kd1", "Kd2"))?;
        o.compensate_force = compensate_force;
        o.compensate_moment = compensate_moment;
        o.initial_velocity_estimate = match initial_velocity_estimate {
            Some(v) if !v.is_none() => Some(three(v, "initial_velocity_estimate")?),
            _ => None,
        };
        o.rotor_limits = rotor_limits;
        o.geometry = geometry.map(|g| g.inner);
        o.fallback = match fallback {
            "hold_last" => Fallback::HoldLast,
            "level_hover" => Fallback::LevelHover,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "fallback: expected \"hold_last\" or \"level_hover\", got {fallback:?}"
                )))
            }
        };
        let p = &params.inner;
        let c = rejoin.map(rejoin_config).transpose()?;
        let inner = match parse_precision(precision)? {
            Precision::F64 => {
                Inner::F64(rejoin::RejoinFlight::new(p, &o, c).map_err(|e| option_error(&e))?)
            }
            Precision::F32 => {
                Inner::F32(rejoin::RejoinFlight::new(p, &o, c).map_err(|e| option_error(&e))?)
            }
        };
        Ok(FlightController { inner, period })
    }

    /// One control period: the command for [t_k, t_k + period) from the measured state `x`
    /// (shape (13,), layout.x) and the reference sample `r` (shape (18,), layout.r), both of the
    /// controller's dtype. A bad measurement is a "fallback" status, not an exception.
    fn step(&mut self, x: &Bound<'_, PyAny>, r: &Bound<'_, PyAny>) -> PyResult<Step> {
        fn inputs<S: numpy::Element + Copy + Default>(
            x: &Bound<'_, PyAny>,
            r: &Bound<'_, PyAny>,
        ) -> PyResult<(Measurement<S>, [S; r::SIZE])> {
            let m = Measurement {
                x: vector::<S, { x::SIZE }>(x, "x")?,
            };
            Ok((m, vector::<S, { r::SIZE }>(r, "r")?))
        }
        Ok(match &mut self.inner {
            Inner::F64(c) => {
                let (m, r) = inputs::<f64>(x, r)?;
                to_step(c.step(&m, &r))
            }
            Inner::F32(c) => {
                let (m, r) = inputs::<f32>(x, r)?;
                to_step(c.step(&m, &r))
            }
        })
    }

    /// Rejoin plans made so far (0 without the rejoin reference).
    #[getter]
    fn rejoin_plans(&self) -> u32 {
        match &self.inner {
            Inner::F64(c) => c.plans(),
            Inner::F32(c) => c.plans(),
        }
    }

    /// Refines the observers' propagation over the last period once the next measurement is
    /// known (quadtrack::flight::FlightController::refine_last_period): a first-order hold of
    /// (75)'s inputs between `x_prev` (the measurement the last `step` was given) and `x_next`,
    /// and, with `f` and `tau`, the thrust and moment actually applied instead of the command.
    #[pyo3(signature = (x_prev, x_next, f=None, tau=None))]
    fn refine_last_period(
        &mut self,
        x_prev: &Bound<'_, PyAny>,
        x_next: &Bound<'_, PyAny>,
        f: Option<f64>,
        tau: Option<[f64; 3]>,
    ) -> PyResult<()> {
        let applied = match (f, tau) {
            (Some(f), Some(t)) => Some((f, t)),
            (None, None) => None,
            _ => {
                return Err(PyValueError::new_err(
                    "refine_last_period: give both f and tau (the applied thrust and moment) or neither",
                ))
            }
        };
        fn pair<S: numpy::Element + Copy + Default>(
            a: &Bound<'_, PyAny>,
            b: &Bound<'_, PyAny>,
        ) -> PyResult<(Measurement<S>, Measurement<S>)> {
            Ok((
                Measurement {
                    x: vector::<S, { x::SIZE }>(a, "x_prev")?,
                },
                Measurement {
                    x: vector::<S, { x::SIZE }>(b, "x_next")?,
                },
            ))
        }
        let applied32 = applied.map(|(f, t)| (f as f32, t.map(|v| v as f32)));
        match &mut self.inner {
            Inner::F64(c) => {
                let (p, n) = pair::<f64>(x_prev, x_next)?;
                c.controller_mut().refine_last_period(&p, &n, applied);
            }
            Inner::F32(c) => {
                let (p, n) = pair::<f32>(x_prev, x_next)?;
                c.controller_mut().refine_last_period(&p, &n, applied32);
            }
        }
        Ok(())
    }

    /// Forgets the observers' state: the next good measurement starts them again.
    fn reset(&mut self) {
        match &mut self.inner {
            Inner::F64(c) => c.reset(),
            Inner::F32(c) => c.reset(),
        }
    }

    /// eta1_hat of (68) for the next sample.
    fn eta1_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        match &self.inner {
            Inner::F64(c) => arr(py, &c.controller().eta1_hat()),
            Inner::F32(c) => arr(py, &widen(c.controller().eta1_hat())),
        }
    }

    /// The control period (s).
    #[getter]
    fn period(&self) -> f64 {
        self.period
    }

    /// "f64" or "f32".
    #[getter]
    fn precision(&self) -> &'static str {
        match self.inner {
            Inner::F64(_) => "f64",
            Inner::F32(_) => "f32",
        }
    }
}

#[pymodule]
fn _quadtrack(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(layout_table, m)?)?;
    m.add_function(wrap_pyfunction!(output_names, m)?)?;
    m.add_function(wrap_pyfunction!(slot_admits, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(_baseline_loop, m)?)?;
    m.add_function(wrap_pyfunction!(rejoin_accel_budget, m)?)?;
    m.add_class::<Params>()?;
    m.add_class::<FlightController>()?;
    m.add_class::<Step>()?;
    m.add_class::<RotorGeometry>()?;
    m.add("PointError", m.py().get_type::<PointError>())?;
    m.add(
        "QUATERNION_NORM_TOLERANCE",
        quadtrack::QUATERNION_NORM_TOLERANCE,
    )?;
    Ok(())
}
