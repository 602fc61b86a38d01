//! `quadtrack eval`: evaluate the generated law at points given as JSON, so that another
//! implementation (MATLAB, C on a flight computer) can be cross-checked against this one.
//!
//! Input: `{"params": {...}, "points": [{"id": _, "inputs": {...}}]}` (schema in the README).
//! Output: `{"variant": _, "points": [{"id": _, "outputs": {...}}]}`, floats printed so they
//! round-trip. q is used as given, not normalised. Every problem is an error naming the point and
//! the field (or the quantity); nothing non-finite is ever printed.

use quadtrack::{Controller, Error as LawError, Gains, Output, Params, Variant, Vector3};
use serde::Serialize;
use serde_json::{Map, Value};

/// The input's parameter fields, in the order of the message for a missing one.
const PARAM_FIELDS: [&str; 10] = ["m", "L", "Ca", "g", "J", "K1", "K2", "k3", "K4", "gamma"];
/// The input fields of one point with their lengths (0: a scalar); `F_d_hat` is optional.
const INPUT_FIELDS: [(&str, usize); 13] = [
    ("eta1", 3),
    ("v1", 3),
    ("q", 4),
    ("omega", 3),
    ("eta1d", 3),
    ("eta1d_d1", 3),
    ("eta1d_d2", 3),
    ("eta1d_d3", 3),
    ("eta1d_d4", 3),
    ("psid", 0),
    ("psid_d1", 0),
    ("psid_d2", 0),
    ("F_d_hat", 3),
];

/// A bad input or an undefined point, as a message naming where.
#[derive(Debug)]
pub struct EvalError(pub String);

impl std::fmt::Display for EvalError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

fn err<T>(msg: impl Into<String>) -> Result<T, EvalError> {
    Err(EvalError(msg.into()))
}

fn number(v: &Value, path: &str) -> Result<f64, EvalError> {
    match v {
        Value::Number(n) => match n.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => err(format!(
                "{path}: {n} is not a finite number (out of range for f64)"
            )),
        },
        other => err(format!(
            "{path}: expected a finite number, got {}",
            kind(other)
        )),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn vector(v: &Value, len: usize, path: &str) -> Result<Vec<f64>, EvalError> {
    let Value::Array(a) = v else {
        return err(format!(
            "{path}: expected an array of {len} numbers, got {}",
            kind(v)
        ));
    };
    if a.len() != len {
        return err(format!("{path}: expected {len} numbers, got {}", a.len()));
    }
    a.iter()
        .enumerate()
        .map(|(i, x)| number(x, &format!("{path}[{i}]")))
        .collect()
}

fn object<'a>(v: &'a Value, path: &str) -> Result<&'a Map<String, Value>, EvalError> {
    match v {
        Value::Object(m) => Ok(m),
        other => err(format!("{path}: expected an object, got {}", kind(other))),
    }
}

fn field<'a>(m: &'a Map<String, Value>, name: &str, path: &str) -> Result<&'a Value, EvalError> {
    m.get(name)
        .ok_or_else(|| EvalError(format!("{path}: missing field `{name}`")))
}

fn no_unknown(m: &Map<String, Value>, known: &[&str], path: &str) -> Result<(), EvalError> {
    match m.keys().find(|k| !known.contains(&k.as_str())) {
        Some(k) => err(format!(
            "{path}: unknown field `{k}` (known: {})",
            known.join(", ")
        )),
        None => Ok(()),
    }
}

fn v3(v: &[f64]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// Parses `params` into a validated controller.
fn controller(v: &Value, variant: Variant) -> Result<Controller, EvalError> {
    let m = object(v, "params")?;
    no_unknown(m, &PARAM_FIELDS, "params")?;
    let s = |name: &str| number(field(m, name, "params")?, &format!("params.{name}"));
    let a = |name: &str| {
        vector(field(m, name, "params")?, 3, &format!("params.{name}")).map(|v| v3(&v))
    };
    let params = Params {
        m: s("m")?,
        g: s("g")?,
        l: s("L")?,
        ca: s("Ca")?,
        j: a("J")?,
    };
    let gains = Gains {
        k1: a("K1")?,
        k2: a("K2")?,
        k3: s("k3")?,
        k4: a("K4")?,
        gamma: s("gamma")?,
    };
    Controller::new(params, gains, variant).map_err(|e| match e {
        LawError::InvalidParameter {
            name,
            value,
            requirement,
        } => {
            let field = name;
            EvalError(format!(
                "params.{field}: {value} is invalid: must be {requirement}"
            ))
        }
        other => EvalError(format!("params: {other}")),
    })
}

/// The JSON output of one point: the law's outputs under the eval schema's names.
#[derive(Serialize)]
struct PointOutputs {
    #[serde(rename = "Omega")]
    omega: [f64; 3],
    f: f64,
    alpha_phi: f64,
    alpha_theta: f64,
    alpha_q: [f64; 4],
    chi: [f64; 3],
    z0: f64,
    zbar: [f64; 3],
    alpha_omega: [f64; 3],
    alpha_omega_dot: [f64; 3],
    omega_e: [f64; 3],
    tau: [f64; 3],
    rotors: [f64; 4],
    eta1e: [f64; 3],
    v1e: [f64; 3],
    #[serde(rename = "det_G1")]
    det_g1: f64,
}

impl From<&Output> for PointOutputs {
    fn from(o: &Output) -> Self {
        let a3 = |v: &Vector3<f64>| [v[0], v[1], v[2]];
        PointOutputs {
            omega: a3(&o.omega_big),
            f: o.f,
            alpha_phi: o.alpha_phi,
            alpha_theta: o.alpha_theta,
            alpha_q: [o.alpha_q[0], o.alpha_q[1], o.alpha_q[2], o.alpha_q[3]],
            chi: a3(&o.chi),
            z0: o.z0,
            zbar: a3(&o.zbar),
            alpha_omega: a3(&o.alpha_omega),
            alpha_omega_dot: a3(&o.alpha_omega_dot),
            omega_e: a3(&o.omega_e),
            tau: a3(&o.tau),
            rotors: [o.rotors[0], o.rotors[1], o.rotors[2], o.rotors[3]],
            eta1e: a3(&o.eta1e),
            v1e: a3(&o.v1e),
            det_g1: o.det_g1,
        }
    }
}

#[derive(Serialize)]
struct PointResult<'a> {
    id: &'a Value,
    outputs: PointOutputs,
}

#[derive(Serialize)]
struct Document<'a> {
    variant: &'static str,
    points: Vec<PointResult<'a>>,
}

fn describe(i: usize, id: Option<&Value>) -> String {
    match id {
        Some(id) => format!("points[{i}] (id {id})"),
        None => format!("points[{i}]"),
    }
}

/// Evaluates every point of an input document; returns the output document as pretty JSON.
///
/// # Errors
/// The first problem found, as a message naming the point and the field or quantity.
pub fn eval_str(input: &str, variant: Variant) -> Result<String, EvalError> {
    let doc: Value =
        serde_json::from_str(input).map_err(|e| EvalError(format!("malformed JSON: {e}")))?;
    let top = object(&doc, "input")?;
    no_unknown(top, &["params", "points"], "input")?;
    let ctrl = controller(field(top, "params", "input")?, variant)?;
    let Value::Array(points) = field(top, "points", "input")? else {
        return err("input.points: expected an array of points");
    };
    let mut results = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        let pm = object(p, &format!("points[{i}]"))?;
        let id = pm.get("id");
        let here = describe(i, id);
        no_unknown(pm, &["id", "inputs"], &here)?;
        let id = id.ok_or_else(|| EvalError(format!("{here}: missing field `id`")))?;
        let inputs = object(field(pm, "inputs", &here)?, &format!("{here}.inputs"))?;
        let names: Vec<&str> = INPUT_FIELDS.iter().map(|(n, _)| *n).collect();
        no_unknown(inputs, &names, &format!("{here}.inputs"))?;
        let mut vals: Vec<f64> = Vec::with_capacity(34);
        for (name, len) in INPUT_FIELDS {
            let path = format!("{here}.inputs.{name}");
            match (inputs.get(name), len) {
                (None, _) if name == "F_d_hat" => vals.extend([0.0; 3]),
                (None, _) => return err(format!("{here}.inputs: missing field `{name}`")),
                (Some(v), 0) => vals.push(number(v, &path)?),
                (Some(v), n) => vals.extend(vector(v, n, &path)?),
            }
        }
        let x: [f64; 13] = vals[0..13].try_into().expect("13 state entries");
        let r: [f64; 18] = vals[13..31].try_into().expect("18 reference entries");
        let fd: [f64; 3] = vals[31..34].try_into().expect("3 disturbance entries");
        let out = ctrl.step_array(&x, &r, &fd).map_err(|e| {
            let what = match e {
                LawError::NonUnitQuaternion { .. } => "inputs.q: ".to_string(),
                LawError::OmegaThreeNotPositive { .. } => "Omega_3: ".to_string(),
                LawError::DetG1NotPositive { .. } => "det_G1: ".to_string(),
                LawError::NonFiniteResult { quantity } => format!("{quantity}: "),
                _ => String::new(),
            };
            EvalError(format!("{here}: {what}{e}"))
        })?;
        results.push(PointResult {
            id,
            outputs: PointOutputs::from(&out),
        });
    }
    let out = Document {
        variant: variant.as_str(),
        points: results,
    };
    let mut s = serde_json::to_string_pretty(&out)
        .map_err(|e| EvalError(format!("cannot write JSON: {e}")))?;
    s.push('\n');
    Ok(s)
}
