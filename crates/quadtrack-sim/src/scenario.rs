//! Scenario files (TOML): schema, loading and validation.
//!
//! The schema is documented in `docs/SCENARIOS.md` at the workspace root. In short:
//! `[vehicle]`, `[gains]`, `[reference]`, `[initial]` and `[simulation]` are required;
//! `[plant]`, `[disturbance]`, `[observers]`, `[realism]` and `[rotors]` (the vehicle's own
//! rotor geometry, [`quadtrack::allocation::RotorGeometry`]) are optional. Unknown fields are
//! rejected.
//!
//! `[vehicle]` and `[gains]` are read slot by slot from the law's layout (`quadtrack::layout::p`):
//! a key is a slot name, a slot whose group is `vehicle` belongs in `[vehicle]`, one whose group is
//! `gains` in `[gains]`; a slot of several entries takes one value per entry or one number for all
//! (`K1 = 0.5`); an omitted slot takes its default, and is an error when it has none; values are
//! range-checked by [`quadtrack::Params::set`]. `[plant]` overrides vehicle slots for the plant
//! only (model mismatch). So a parameter added to the model is read without a change here.
//!
//! The reference kinds are declared once, in [`REFERENCE_KINDS`] (parameters, docs, builder).
//!
//! Every error names the file and the dotted field, e.g.
//! `scenarios/x.toml:3: vehicle.m: must be > 0, got -1`.
//! The initial quaternion is normalised on load; [`Scenario::notes`] says so (with the norm).

use crate::error::{ScenarioError, SimError};
use crate::law::Variant;
use crate::math::{quat_norm, Vec3};
use crate::observer::{DisturbanceObserver, VelocityObserver};
use crate::plant::{Disturbance, Sinusoid3};
use crate::reference::{check_condition_6, check_condition_77, AxisSignal, SineTerm, Trajectory};
use quadtrack::allocation::RotorGeometry;
use quadtrack::layout::{self, Bound, Slot};
use quadtrack::{Controller, Params, Precision, State, Vector3, Vector4};
use serde::de::{self, DeserializeOwned, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// A diagonal matrix of an observer gain as its diagonal; deserialises from `[a, b, c]` or from one
/// number `s` (= `s I`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Diag3(pub Vec3);

impl<'de> Deserialize<'de> for Diag3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Diag3;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number s (meaning s I) or an array of 3 numbers (the diagonal)")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Diag3, E> {
                Ok(Diag3([v; 3]))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Diag3, E> {
                Ok(Diag3([v as f64; 3]))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Diag3, E> {
                Ok(Diag3([v as f64; 3]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Diag3, A::Error> {
                let mut out = [0.0; 3];
                for (i, o) in out.iter_mut().enumerate() {
                    *o = seq
                        .next_element::<f64>()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                if seq.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &self));
                }
                Ok(Diag3(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// The values of one parameter slot as written: one number (for every entry) or an array (one
/// per entry); [`quadtrack::Params::set`] checks the count against the slot.
#[derive(Debug, Clone, PartialEq)]
struct SlotValues(Vec<f64>);

impl<'de> Deserialize<'de> for SlotValues {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = SlotValues;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number (for every entry) or an array of numbers (one per entry)")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<SlotValues, E> {
                Ok(SlotValues(vec![v]))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<SlotValues, E> {
                Ok(SlotValues(vec![v as f64]))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<SlotValues, E> {
                Ok(SlotValues(vec![v as f64]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<SlotValues, A::Error> {
                let mut out = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    out.push(v);
                }
                Ok(SlotValues(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// A table of parameter slots (`[vehicle]`, `[gains]`, `[plant]`), keyed by slot name.
type SlotTable = BTreeMap<String, SlotValues>;

// ---------------------------------------------------------------------------------------------
// Raw (as written) schema.

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Option<String>,
    description: Option<String>,
    vehicle: SlotTable,
    gains: SlotTable,
    plant: Option<SlotTable>,
    reference: BTreeMap<String, toml::Value>,
    initial: RawInitial,
    simulation: RawSimulation,
    disturbance: Option<RawDisturbance>,
    observers: Option<RawObservers>,
    realism: Option<RawRealism>,
    rejoin: Option<RawRejoin>,
    rotors: Option<RawRotors>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRejoin {
    engage: Option<f64>,
    replan: Option<f64>,
    hold: Option<f64>,
    accel: Option<f64>,
    min_duration: Option<f64>,
}

/// `[rotors]`: the vehicle's own rotor geometry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRotors {
    positions: [[f64; 2]; 4],
    spins: [f64; 4],
    ratio: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    #[serde(default)]
    offset: f64,
    #[serde(default)]
    rate: f64,
    #[serde(default)]
    terms: Vec<RawTerm>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTerm {
    a: f64,
    w: f64,
    #[serde(default)]
    phi: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInitial {
    eta1: Vec3,
    v1: Vec3,
    q: [f64; 4],
    omega: Vec3,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum IntegratorName {
    Rk4,
    Adaptive,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum ControlName {
    Continuous,
    Zoh,
}

fn default_output_interval() -> f64 {
    0.01
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSimulation {
    duration: f64,
    integrator: IntegratorName,
    dt: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    h_max: Option<f64>,
    control: ControlName,
    control_period: Option<f64>,
    #[serde(default = "default_output_interval")]
    output_interval: f64,
    #[serde(default)]
    variant: Variant,
    fallback: Option<FallbackName>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum FallbackName {
    HoldLast,
    LevelHover,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSignal {
    constant: Option<Vec3>,
    amplitude: Option<Vec3>,
    frequency: Option<Vec3>,
    phase: Option<Vec3>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDisturbance {
    force: Option<RawSignal>,
    moment: Option<RawSignal>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct RawObservers {
    K01: Option<Diag3>,
    K02: Option<Diag3>,
    Kd1: Option<Diag3>,
    Kd2: Option<Diag3>,
    #[serde(default)]
    output_feedback: bool,
    #[serde(default)]
    compensate: bool,
    eta1_hat0: Option<Vec3>,
    v1_hat0: Option<Vec3>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNoise {
    seed: u64,
    #[serde(default)]
    eta1: f64,
    #[serde(default)]
    v1: f64,
    #[serde(default)]
    q: f64,
    #[serde(default)]
    omega: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct RawRealism {
    /// Moved to `[plant] m`; refused with a pointer there.
    plant_m: Option<toml::Value>,
    /// Moved to `[plant] J`; refused with a pointer there.
    plant_J: Option<toml::Value>,
    f_max: Option<f64>,
    motor_time_constant: Option<f64>,
    noise: Option<RawNoise>,
    quadratic_drag: Option<f64>,
    #[serde(default)]
    f32: bool,
}

// ---------------------------------------------------------------------------------------------
// Reference kinds: each declared once, here (name, parameters, docs, builder). The loader, the
// error messages and the documentation test (`docs/SCENARIOS.md` lists every kind and parameter)
// all read this table, so a new kind is one entry.

/// What a reference parameter holds, and the check it gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamType {
    /// A finite number.
    Number,
    /// A finite number >= 0.
    NonNegative,
    /// `[a, b]`, finite.
    Pair,
    /// `[a, b]`, finite and >= 0.
    NonNegativePair,
    /// `[x, y, z]`, finite.
    Vector,
    /// An axis signal `{ offset, rate, terms = [{ a, w, phi }] }`.
    Axis,
}

/// One parameter of a reference kind. Omitted optional parameters are zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RefParam {
    /// The key in `[reference]`.
    pub name: &'static str,
    /// Its type.
    pub ty: ParamType,
    /// Whether a file must give it.
    pub required: bool,
    /// Meaning and unit.
    pub doc: &'static str,
}

/// The parameter values of one `[reference]` table, read by name by a kind's builder.
#[derive(Debug, Clone, Default)]
pub struct RefArgs {
    params: &'static [RefParam],
    numbers: BTreeMap<&'static str, Vec<f64>>,
    axes: BTreeMap<&'static str, AxisSignal>,
}

impl RefArgs {
    fn declared(&self, name: &str, n: usize) {
        let p = self.params.iter().find(|p| p.name == name);
        assert!(
            p.is_some_and(|p| p.ty != ParamType::Axis && fixed_len(p.ty) == n),
            "reference builder reads `{name}` as {n} numbers, which its kind does not declare"
        );
    }
    fn numbers<const N: usize>(&self, name: &str) -> [f64; N] {
        self.declared(name, N);
        let mut out = [0.0; N];
        if let Some(v) = self.numbers.get(name) {
            out.copy_from_slice(v);
        }
        out
    }
    /// A number parameter (0 when omitted).
    pub fn num(&self, name: &str) -> f64 {
        self.numbers::<1>(name)[0]
    }
    /// A pair parameter (`[0, 0]` when omitted).
    pub fn pair(&self, name: &str) -> [f64; 2] {
        self.numbers(name)
    }
    /// A vector parameter (zero when omitted).
    pub fn vector(&self, name: &str) -> Vec3 {
        self.numbers(name)
    }
    /// An axis parameter (zero when omitted).
    pub fn axis(&self, name: &str) -> AxisSignal {
        assert!(
            self.params
                .iter()
                .any(|p| p.name == name && p.ty == ParamType::Axis),
            "reference builder reads `{name}` as an axis, which its kind does not declare"
        );
        self.axes.get(name).cloned().unwrap_or_default()
    }
}

fn fixed_len(ty: ParamType) -> usize {
    match ty {
        ParamType::Number | ParamType::NonNegative => 1,
        ParamType::Pair | ParamType::NonNegativePair => 2,
        ParamType::Vector => 3,
        ParamType::Axis => 0,
    }
}

/// One reference kind of `[reference]`.
#[derive(Debug, Clone, Copy)]
pub struct RefKind {
    /// `kind = "..."`.
    pub name: &'static str,
    /// Other accepted spellings.
    pub aliases: &'static [&'static str],
    /// eta1d(t) and psid(t), for the docs.
    pub doc: &'static str,
    /// Its parameters.
    pub params: &'static [RefParam],
    /// Builds the trajectory from checked parameters.
    pub build: fn(&RefArgs) -> Trajectory,
}

const fn req(name: &'static str, ty: ParamType, doc: &'static str) -> RefParam {
    RefParam {
        name,
        ty,
        required: true,
        doc,
    }
}

const fn opt(name: &'static str, ty: ParamType, doc: &'static str) -> RefParam {
    RefParam {
        name,
        ty,
        required: false,
        doc,
    }
}

use ParamType::{Axis, NonNegative, NonNegativePair, Number, Pair, Vector};

const CENTER: RefParam = opt("center", Pair, "[cx, cy] (m)");
const YAW: RefParam = opt("yaw", Number, "psid(0) (rad)");
const YAW_RATE: RefParam = opt("yaw_rate", Number, "psid' (rad/s)");
const AXIS_DOC: &str =
    "{ offset, rate, terms = [{ a, w, phi }] }: offset + rate t + sum a sin(w t + phi)";

/// Every reference kind a scenario file can name.
pub const REFERENCE_KINDS: &[RefKind] = &[
    RefKind {
        name: "helix",
        aliases: &[],
        doc: "[cx + R sin(w t), cy + R cos(w t), height + climb t], psid = yaw + yaw_rate t (Section 6)",
        params: &[
            req("radius", NonNegative, "R (m)"),
            req("rate", Number, "w (rad/s)"),
            req("climb", Number, "climb rate (m/s)"),
            req("yaw_rate", Number, "psid' (rad/s)"),
            CENTER,
            opt("height", Number, "z at t = 0 (m)"),
            YAW,
        ],
        build: |a| {
            Trajectory::helix(
                a.num("radius"),
                a.num("rate"),
                a.num("climb"),
                a.num("yaw_rate"),
                a.pair("center"),
                a.num("height"),
                a.num("yaw"),
            )
        },
    },
    RefKind {
        name: "hover",
        aliases: &["set_point"],
        doc: "constant position and yaw",
        params: &[req("position", Vector, "[x, y, z] (m)"), YAW],
        build: |a| Trajectory::set_point(a.vector("position"), a.num("yaw")),
    },
    RefKind {
        name: "circle",
        aliases: &[],
        doc: "[cx + R cos(w t), cy + R sin(w t), height], psid = yaw + yaw_rate t",
        params: &[
            req("radius", NonNegative, "R (m)"),
            req("rate", Number, "w (rad/s)"),
            req("height", Number, "z (m)"),
            YAW_RATE,
            CENTER,
            YAW,
        ],
        build: |a| {
            Trajectory::circle(
                a.num("radius"),
                a.num("rate"),
                a.num("height"),
                a.num("yaw_rate"),
                a.pair("center"),
                a.num("yaw"),
            )
        },
    },
    RefKind {
        name: "figure_eight",
        aliases: &[],
        doc: "[cx + ax sin(w t), cy + ay sin(2 w t), height], psid = yaw + yaw_rate t",
        params: &[
            req("size", NonNegativePair, "[ax, ay] (m)"),
            req("rate", Number, "w (rad/s)"),
            req("height", Number, "z (m)"),
            YAW_RATE,
            CENTER,
            YAW,
        ],
        build: |a| {
            Trajectory::figure_eight(
                a.pair("size"),
                a.num("rate"),
                a.num("height"),
                a.num("yaw_rate"),
                a.pair("center"),
                a.num("yaw"),
            )
        },
    },
    RefKind {
        name: "sines",
        aliases: &[],
        doc: "per axis offset + rate t + sum_k a_k sin(w_k t + phi_k)",
        params: &[
            opt("x", Axis, AXIS_DOC),
            opt("y", Axis, AXIS_DOC),
            opt("z", Axis, AXIS_DOC),
            opt("psi", Axis, AXIS_DOC),
        ],
        build: |a| Trajectory::sines(a.axis("x"), a.axis("y"), a.axis("z"), a.axis("psi")),
    },
];

/// The kind called `name` (or one of its aliases).
pub fn reference_kind(name: &str) -> Option<&'static RefKind> {
    REFERENCE_KINDS
        .iter()
        .find(|k| k.name == name || k.aliases.contains(&name))
}

// ---------------------------------------------------------------------------------------------
// Validated scenario.

/// The integrator as configured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum IntegratorConfig {
    /// Fixed-step RK4.
    Rk4 {
        /// Step (s).
        dt: f64,
    },
    /// Dormand-Prince 5(4).
    Adaptive {
        /// Relative tolerance (default 1e-8).
        rtol: f64,
        /// Absolute tolerance (default 1e-10).
        atol: f64,
        /// First trial step (s) (`dt`, default `min(1e-3, output_interval, control_period)`).
        h0: f64,
        /// Largest step (s) (default: none).
        h_max: f64,
    },
}

impl IntegratorConfig {
    /// `"rk4"` or `"adaptive"`.
    pub fn name(&self) -> &'static str {
        match self {
            IntegratorConfig::Rk4 { .. } => "rk4",
            IntegratorConfig::Adaptive { .. } => "adaptive",
        }
    }
}

/// When the law is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum ControlMode {
    /// At every integrator stage.
    Continuous,
    /// At `t = k period`, held constant in between (zero-order hold).
    Zoh {
        /// Sample period (s).
        period: f64,
    },
}

impl ControlMode {
    /// `"continuous"` or `"zoh"`.
    pub fn name(&self) -> &'static str {
        match self {
            ControlMode::Continuous => "continuous",
            ControlMode::Zoh { .. } => "zoh",
        }
    }
}

/// `[simulation]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Simulation {
    /// Simulated time (s) (from `t = 0`).
    pub duration: f64,
    /// The integrator.
    pub integrator: IntegratorConfig,
    /// Continuous or zero-order-hold control.
    pub control: ControlMode,
    /// Interval between output rows (s).
    pub output_interval: f64,
    /// Exact or paper variant of the law.
    pub variant: Variant,
    /// What the deployable controller commands when a zoh step fails (`fallback`, default
    /// `hold_last`).
    #[serde(skip)]
    pub fallback: quadtrack::flight::Fallback,
}

/// `[observers]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverConfig {
    /// The velocity observer (68), when `K01`, `K02` are given.
    pub velocity: Option<VelocityObserver>,
    /// The disturbance observers (75), when `Kd1`, `Kd2` are given.
    pub disturbance: Option<DisturbanceObserver>,
    /// Give `v1_hat` to the law in place of `v1`.
    pub output_feedback: bool,
    /// Pass `F_d_hat` as the law's `f_d_hat` and subtract `tau_d_hat` from `tau`.
    pub compensate: bool,
    /// `eta1_hat(0)`; `None` means the measured `eta1(0)`.
    pub eta1_hat0: Option<Vec3>,
    /// `v1_hat(0)` (default zero: the velocity is unknown).
    pub v1_hat0: Vec3,
}

/// Measurement noise (standard deviations), drawn at each control sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NoiseConfig {
    /// Seed of the generator.
    pub seed: u64,
    /// On each component of `eta1` (m).
    pub eta1: f64,
    /// On each component of `v1` (m/s).
    pub v1: f64,
    /// On each component of `q` (then renormalised).
    pub q: f64,
    /// On each component of `omega` (rad/s).
    pub omega: f64,
}

/// `[realism]`: all off by default.
/// `[realism]`: all off by default. (The plant's own parameters are [`Scenario::plant`].)
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Realism {
    /// Rotor forces saturated to `[0, f_max]`.
    pub f_max: Option<f64>,
    /// First-order motor dynamics `f_i' = (f_i,cmd - f_i) / T_m`.
    pub motor_time_constant: Option<f64>,
    /// Measurement noise (requires zoh control).
    pub noise: Option<NoiseConfig>,
    /// Evaluate the law in f32 ([`quadtrack::Precision::F32`]).
    pub f32: bool,
    /// Quadratic parasitic drag of the plant only, `-c |v1| v1` in the earth frame, `c` in
    /// N s^2/m^2 (`quadratic_drag`, default 0: off). The law does not model it.
    pub quadratic_drag: f64,
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// `name` (default: the file stem).
    pub name: String,
    /// `description`.
    pub description: Option<String>,
    /// Where it was loaded from (`<string>` for in-memory sources).
    pub file: String,
    /// The law's parameters: `[vehicle]` and `[gains]` (the controller's model of the vehicle).
    pub params: Params,
    /// The plant's parameters: `params` with the vehicle slots of `[plant]` (model mismatch).
    pub plant: Params,
    /// The reference (`[reference]`, built by its [`RefKind`]).
    pub reference: Trajectory,
    /// The initial state, `q` normalised.
    pub initial: State,
    /// `|q(0)|` as written in the file.
    pub initial_q_norm: f64,
    /// `[simulation]`.
    pub simulation: Simulation,
    /// `[disturbance]` (zero when absent).
    pub disturbance: Disturbance,
    /// `[observers]`.
    pub observers: Option<ObserverConfig>,
    /// `[realism]`.
    pub realism: Realism,
    /// `[rejoin]`: the rejoin reference ([`quadtrack::rejoin`]), if on.
    pub rejoin: Option<quadtrack::rejoin::RejoinConfig>,
    /// `[rotors]`: the vehicle's own rotor geometry (the plant's allocation (3) generalised and
    /// the controller's (66) generalised); `None`: the paper's '+' of L and Ca.
    pub rotors: Option<RotorGeometry>,
    /// What the loader did or noticed (e.g. that it normalised `q(0)`).
    pub notes: Vec<String>,
}

impl Scenario {
    /// Reads and validates a scenario file.
    ///
    /// # Errors
    /// [`SimError::Io`] when the file cannot be read; [`SimError::Scenario`] for syntax, schema and
    /// value errors (naming the file and the field); [`SimError::Condition`] when the reference
    /// violates (6) (or (77) with disturbance compensation).
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, SimError> {
        let path = path.as_ref();
        let src = std::fs::read_to_string(path).map_err(|e| SimError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        let mut s = Self::from_toml_str(&src, &path.display().to_string())?;
        if s.name.is_empty() {
            s.name = path
                .file_stem()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
        }
        Ok(s)
    }

    /// Parses and validates a scenario from a string; `file` labels the errors.
    ///
    /// # Errors
    /// As [`Scenario::load`], less the I/O errors.
    pub fn from_toml_str(src: &str, file: &str) -> Result<Scenario, SimError> {
        let raw = parse_raw(src, file)?;
        validate(raw, src, file)
    }

    /// The controller this scenario runs: its [`Scenario::params`], `simulation.variant` and, with
    /// `realism.f32`, [`Precision::F32`].
    ///
    /// # Errors
    /// [`quadtrack::Error::InvalidParameter`] when `params` was edited to an invalid value (a loaded
    /// scenario's are valid).
    pub fn controller(&self) -> Result<Controller, quadtrack::Error> {
        let precision = if self.realism.f32 {
            Precision::F32
        } else {
            Precision::F64
        };
        Ok(Controller::new(self.params, self.simulation.variant)?.with_precision(precision))
    }
}

fn line_of_offset(src: &str, offset: usize) -> usize {
    src[..offset.min(src.len())]
        .bytes()
        .filter(|&b| b == b'\n')
        .count()
        + 1
}

/// Best-effort line of a dotted field: the `key =` line inside its table, else the table header.
fn find_line(src: &str, field: &str) -> Option<usize> {
    let segs: Vec<&str> = field
        .split('.')
        .map(|s| s.split('[').next().unwrap_or(s))
        .filter(|s| !s.is_empty())
        .collect();
    for k in (1..=segs.len()).rev() {
        let table = segs[..k - 1].join(".");
        let key = segs[k - 1];
        let full = if table.is_empty() {
            key.to_string()
        } else {
            format!("{table}.{key}")
        };
        let mut cur = String::new();
        for (i, line) in src.lines().enumerate() {
            let l = line.trim();
            if l.starts_with('[') {
                cur = l
                    .trim_start_matches('[')
                    .split(']')
                    .next()
                    .unwrap_or("")
                    .trim()
                    .to_string();
                if cur == full {
                    return Some(i + 1);
                }
                continue;
            }
            if cur == table {
                if let Some(rest) = l.strip_prefix(key) {
                    if rest.trim_start().starts_with('=') {
                        return Some(i + 1);
                    }
                }
            }
        }
    }
    None
}

/// A serde error at the dotted `path` (empty for the root) as (field, message): serde's
/// "missing field `x`" and "unknown field `x`, expected ..." name the field `x` itself.
fn describe_serde_error(base: &str, msg: &str) -> (String, String) {
    let join = |f: &str| {
        if base.is_empty() {
            f.to_string()
        } else {
            format!("{base}.{f}")
        }
    };
    if let Some(rest) = msg.strip_prefix("missing field `") {
        let name = rest.split('`').next().unwrap_or("");
        (join(name), "missing (required)".to_string())
    } else if let Some(rest) = msg.strip_prefix("unknown field `") {
        let name = rest.split('`').next().unwrap_or("");
        let expected = rest
            .split_once(", ")
            .map(|(_, e)| e.to_string())
            .unwrap_or_default();
        let field = if base.ends_with(name) {
            base.to_string()
        } else {
            join(name)
        };
        (field, format!("unknown field ({expected})"))
    } else {
        (base.to_string(), msg.to_string())
    }
}

fn parse_raw(src: &str, file: &str) -> Result<RawScenario, ScenarioError> {
    let de = toml::Deserializer::parse(src).map_err(|e| ScenarioError {
        file: file.to_string(),
        field: String::new(),
        message: format!("malformed TOML: {}", e.message().trim()),
        line: e.span().map(|s| line_of_offset(src, s.start)),
    })?;
    serde_path_to_error::deserialize::<_, RawScenario>(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let base = if path == "." { "" } else { &path };
        let (field, message) = describe_serde_error(base, inner.message().trim());
        let line = inner
            .span()
            .map(|s| line_of_offset(src, s.start))
            .or_else(|| find_line(src, &field));
        ScenarioError {
            file: file.to_string(),
            field,
            message,
            line,
        }
    })
}

/// `> 0`, `in [a, b]`, ... for a slot's range.
fn range_text(min: Bound, max: Bound) -> String {
    let lo = match min {
        Bound::Unbounded => None,
        Bound::Inclusive(v) => Some(("[", ">=", v)),
        Bound::Exclusive(v) => Some(("(", ">", v)),
    };
    let hi = match max {
        Bound::Unbounded => None,
        Bound::Inclusive(v) => Some(("]", "<=", v)),
        Bound::Exclusive(v) => Some((")", "<", v)),
    };
    match (lo, hi) {
        (None, None) => "finite".to_string(),
        (Some((_, op, v)), None) | (None, Some((_, op, v))) => format!("{op} {v}"),
        (Some((b, _, a)), Some((e, _, z))) => format!("in {b}{a}, {z}{e}"),
    }
}

struct Check<'a> {
    src: &'a str,
    file: &'a str,
}

impl Check<'_> {
    fn err(&self, field: &str, message: impl Into<String>) -> ScenarioError {
        ScenarioError {
            file: self.file.to_string(),
            field: field.to_string(),
            message: message.into(),
            line: find_line(self.src, field),
        }
    }
    fn finite(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be finite, got {v}")))
        }
    }
    fn positive(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        self.finite(field, v)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be > 0, got {v}")))
        }
    }
    fn non_negative(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        self.finite(field, v)?;
        if v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be >= 0, got {v}")))
        }
    }
    fn finite_n<const N: usize>(
        &self,
        field: &str,
        v: [f64; N],
    ) -> Result<[f64; N], ScenarioError> {
        for (i, x) in v.iter().enumerate() {
            if !x.is_finite() {
                return Err(self.err(field, format!("element {i} must be finite, got {x}")));
            }
        }
        Ok(v)
    }
    fn positive3(&self, field: &str, v: Diag3) -> Result<Vec3, ScenarioError> {
        for (i, x) in v.0.iter().enumerate() {
            if !(x.is_finite() && *x > 0.0) {
                return Err(self.err(
                    field,
                    format!("must be > 0 (positive definite diagonal), element {i} is {x}"),
                ));
            }
        }
        Ok(v.0)
    }
    fn axis(&self, field: &str, a: Option<RawAxis>) -> Result<AxisSignal, ScenarioError> {
        let Some(a) = a else {
            return Ok(AxisSignal::default());
        };
        let offset = self.finite(&format!("{field}.offset"), a.offset)?;
        let rate = self.finite(&format!("{field}.rate"), a.rate)?;
        let mut terms = Vec::with_capacity(a.terms.len());
        for (k, t) in a.terms.iter().enumerate() {
            terms.push(SineTerm {
                a: self.finite(&format!("{field}.terms[{k}].a"), t.a)?,
                w: self.finite(&format!("{field}.terms[{k}].w"), t.w)?,
                phi: self.finite(&format!("{field}.terms[{k}].phi"), t.phi)?,
            });
        }
        Ok(AxisSignal {
            offset,
            rate,
            terms,
        })
    }
    fn signal(&self, field: &str, s: Option<RawSignal>) -> Result<Sinusoid3, ScenarioError> {
        let Some(s) = s else {
            return Ok(Sinusoid3::default());
        };
        if s.amplitude.is_some() && s.frequency.is_none() {
            return Err(self.err(
                &format!("{field}.frequency"),
                "missing (required with amplitude)",
            ));
        }
        if s.amplitude.is_none() && (s.frequency.is_some() || s.phase.is_some()) {
            return Err(self.err(
                &format!("{field}.amplitude"),
                "missing (required with frequency or phase)",
            ));
        }
        Ok(Sinusoid3 {
            constant: self
                .finite_n(&format!("{field}.constant"), s.constant.unwrap_or_default())?,
            amplitude: self.finite_n(
                &format!("{field}.amplitude"),
                s.amplitude.unwrap_or_default(),
            )?,
            frequency: self.finite_n(
                &format!("{field}.frequency"),
                s.frequency.unwrap_or_default(),
            )?,
            phase: self.finite_n(&format!("{field}.phase"), s.phase.unwrap_or_default())?,
        })
    }
    /// Deserialises one `[reference]` value, naming nested fields (`reference.x.terms[0].w`).
    fn de<T: DeserializeOwned>(&self, field: &str, v: &toml::Value) -> Result<T, ScenarioError> {
        serde_path_to_error::deserialize::<_, T>(v.clone()).map_err(|e| {
            let path = e.path().to_string();
            let base = if path == "." {
                field.to_string()
            } else {
                format!("{field}.{path}")
            };
            let (f, message) = describe_serde_error(&base, e.into_inner().message().trim());
            self.err(&f, message)
        })
    }

    /// A parameter the runtime refused, as a scenario error at `table.slot`.
    fn param_error(&self, table: &str, e: quadtrack::Error) -> ScenarioError {
        match e {
            quadtrack::Error::InvalidParameter {
                name,
                index,
                value,
                min,
                max,
            } => {
                let field = if table.is_empty() {
                    name.to_string()
                } else {
                    format!("{table}.{name}")
                };
                let at = index.map_or(String::new(), |i| format!("element {i} "));
                let got = if index.is_some() {
                    format!("{at}is {value}")
                } else {
                    format!("got {value}")
                };
                if value.is_finite() {
                    self.err(&field, format!("must be {}, {got}", range_text(min, max)))
                } else {
                    self.err(&field, format!("{at}must be finite, got {value}"))
                }
            }
            quadtrack::Error::WrongSize {
                name,
                expected,
                found,
            } => self.err(
                &format!("{table}.{name}"),
                format!(
                    "invalid length {found}, expected 1 number (for every entry) or {expected}"
                ),
            ),
            other => self.err(table, other.to_string()),
        }
    }

    /// Sets the slots of `table` (a slot name each) in `params`. `layout` is the law's
    /// `layout::p::SLOTS` (a test passes a variant of it). Only slots of `group` are accepted;
    /// with `complete`, a slot of the group the table omits takes its default, and is an error
    /// when it has none.
    fn read_slots(
        &self,
        layout: &'static [Slot],
        (table, group): (&str, &str),
        given: &SlotTable,
        params: &mut Params,
        complete: bool,
    ) -> Result<(), ScenarioError> {
        let slots = || layout.iter().filter(|s| s.group == group);
        for (key, SlotValues(values)) in given {
            let field = format!("{table}.{key}");
            let Some(slot) = layout.iter().find(|s| s.name == key) else {
                let names: Vec<String> = slots().map(|s| format!("`{}`", s.name)).collect();
                return Err(self.err(
                    &field,
                    format!(
                        "unknown field (the law's {group} slots: {})",
                        names.join(", ")
                    ),
                ));
            };
            if slot.group != group {
                let home = if slot.group.is_empty() {
                    "no table of a scenario file".to_string()
                } else {
                    format!("[{}]", slot.group)
                };
                return Err(self.err(
                    &field,
                    format!(
                        "unknown field here: `{key}` is a slot of the law that belongs in {home}"
                    ),
                ));
            }
            params
                .set(slot, values)
                .map_err(|e| self.param_error(table, e))?;
        }
        if complete {
            for s in slots() {
                if !given.contains_key(s.name) {
                    match s.default {
                        Some(d) => params
                            .set(s, &[d])
                            .map_err(|e| self.param_error(table, e))?,
                        None => {
                            return Err(self.err(
                                &format!("{table}.{}", s.name),
                                format!(
                                    "missing (required: the law's slot has no default; {}, {})",
                                    s.doc, s.unit
                                ),
                            ))
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// One `[reference]` table, checked against its kind's declaration and built.
    fn reference(
        &self,
        table: &BTreeMap<String, toml::Value>,
    ) -> Result<Trajectory, ScenarioError> {
        let Some(kind_value) = table.get("kind") else {
            return Err(self.err("reference.kind", "missing (required)"));
        };
        let name: String = self.de("reference.kind", kind_value)?;
        let Some(kind) = reference_kind(&name) else {
            let names: Vec<String> = REFERENCE_KINDS
                .iter()
                .flat_map(|k| std::iter::once(k.name).chain(k.aliases.iter().copied()))
                .map(|n| format!("`{n}`"))
                .collect();
            return Err(self.err(
                "reference.kind",
                format!(
                    "unknown variant `{name}`, expected one of {}",
                    names.join(", ")
                ),
            ));
        };
        for key in table.keys().filter(|k| *k != "kind") {
            if !kind.params.iter().any(|p| p.name == key) {
                let all: Vec<&str> = kind.params.iter().map(|p| p.name).collect();
                return Err(self.err(
                    &format!("reference.{key}"),
                    format!(
                        "not a parameter of kind = \"{}\" (its parameters: {})",
                        kind.name,
                        all.join(", ")
                    ),
                ));
            }
        }
        let mut args = RefArgs {
            params: kind.params,
            ..RefArgs::default()
        };
        for p in kind.params {
            let field = format!("reference.{}", p.name);
            let Some(v) = table.get(p.name) else {
                if p.required {
                    return Err(self.err(
                        &field,
                        format!("missing (required for kind = \"{}\")", kind.name),
                    ));
                }
                continue;
            };
            match p.ty {
                Axis => {
                    let raw: RawAxis = self.de(&field, v)?;
                    args.axes.insert(p.name, self.axis(&field, Some(raw))?);
                }
                Number | NonNegative => {
                    let x: f64 = self.de(&field, v)?;
                    let x = if p.ty == NonNegative {
                        self.non_negative(&field, x)?
                    } else {
                        self.finite(&field, x)?
                    };
                    args.numbers.insert(p.name, vec![x]);
                }
                Pair | NonNegativePair => {
                    let xs = self.finite_n(&field, self.de::<[f64; 2]>(&field, v)?)?;
                    if p.ty == NonNegativePair {
                        if let Some((i, x)) = xs.iter().enumerate().find(|(_, x)| **x < 0.0) {
                            return Err(
                                self.err(&field, format!("element {i} must be >= 0, got {x}"))
                            );
                        }
                    }
                    args.numbers.insert(p.name, xs.to_vec());
                }
                Vector => {
                    let xs = self.finite_n(&field, self.de::<Vec3>(&field, v)?)?;
                    args.numbers.insert(p.name, xs.to_vec());
                }
            }
        }
        Ok((kind.build)(&args))
    }
}

fn validate(raw: RawScenario, src: &str, file: &str) -> Result<Scenario, SimError> {
    let c = Check { src, file };
    let mut notes = Vec::new();

    // [vehicle], [gains]: the law's parameter slots by name; [plant]: the plant's vehicle slots.
    let mut params = Params::defaults();
    let p = &layout::p::SLOTS;
    c.read_slots(p, ("vehicle", "vehicle"), &raw.vehicle, &mut params, true)?;
    c.read_slots(p, ("gains", "gains"), &raw.gains, &mut params, true)?;
    params.validate().map_err(|e| c.param_error("", e))?;
    let mut plant = params;
    if let Some(t) = &raw.plant {
        c.read_slots(p, ("plant", "vehicle"), t, &mut plant, false)?;
    }
    // [rotors]: the vehicle's rotor geometry, for the plant and the controller alike.
    let rotors = match &raw.rotors {
        Some(r) => Some(
            RotorGeometry::new(r.positions, r.spins, r.ratio)
                .map_err(|e| c.err("rotors", e.to_string()))?,
        ),
        None => None,
    };
    if let Some(r) = &raw.realism {
        for (key, slot, v) in [("plant_m", "m", &r.plant_m), ("plant_J", "J", &r.plant_J)] {
            if v.is_some() {
                return Err(c
                    .err(
                        &format!("realism.{key}"),
                        format!("moved: write `{slot} = ...` in a [plant] table (any vehicle slot of the law may differ there)"),
                    )
                    .into());
            }
        }
    }

    // [reference]
    let trajectory = c.reference(&raw.reference)?;
    let rho5 = check_condition_6(&trajectory, params.g(), Some(file))?;
    notes.push(format!(
        "reference `{}` satisfies condition (6) with rho5 = g - sup |zd''| = {rho5}",
        trajectory.name
    ));

    // [initial]
    let ri = raw.initial;
    let eta1 = c.finite_n("initial.eta1", ri.eta1)?;
    let v1 = c.finite_n("initial.v1", ri.v1)?;
    let q_raw = c.finite_n("initial.q", ri.q)?;
    let omega = c.finite_n("initial.omega", ri.omega)?;
    let qn = quat_norm(&q_raw);
    if qn < 1e-6 {
        return Err(c
            .err(
                "initial.q",
                format!("must be a nonzero quaternion, its norm is {qn}"),
            )
            .into());
    }
    let q = q_raw.map(|v| v / qn);
    if (qn - 1.0).abs() > 0.0 {
        notes.push(format!(
            "initial.q: normalised on load (its norm was {qn}); q(0) = [{}, {}, {}, {}]",
            q[0], q[1], q[2], q[3]
        ));
    }
    let initial = State {
        eta1: Vector3::from(eta1),
        v1: Vector3::from(v1),
        q: Vector4::from(q),
        omega: Vector3::from(omega),
    };

    // [simulation]
    let rs = raw.simulation;
    let duration = c.positive("simulation.duration", rs.duration)?;
    let output_interval = c.positive("simulation.output_interval", rs.output_interval)?;
    if duration / output_interval > 1e7 {
        return Err(c
            .err(
                "simulation.output_interval",
                format!(
                    "too small: duration / output_interval = {} rows (at most 1e7)",
                    duration / output_interval
                ),
            )
            .into());
    }
    let control = match rs.control {
        ControlName::Continuous => {
            if rs.control_period.is_some() {
                return Err(c
                    .err(
                        "simulation.control_period",
                        "only used with control = \"zoh\"",
                    )
                    .into());
            }
            ControlMode::Continuous
        }
        ControlName::Zoh => {
            let Some(p) = rs.control_period else {
                return Err(c
                    .err(
                        "simulation.control_period",
                        "missing (required with control = \"zoh\")",
                    )
                    .into());
            };
            ControlMode::Zoh {
                period: c.positive("simulation.control_period", p)?,
            }
        }
    };
    let integrator = match rs.integrator {
        IntegratorName::Rk4 => {
            for (name, v) in [("rtol", rs.rtol), ("atol", rs.atol), ("h_max", rs.h_max)] {
                if v.is_some() {
                    return Err(c
                        .err(
                            &format!("simulation.{name}"),
                            "only used with integrator = \"adaptive\"",
                        )
                        .into());
                }
            }
            let Some(dt) = rs.dt else {
                return Err(c
                    .err(
                        "simulation.dt",
                        "missing (required with integrator = \"rk4\")",
                    )
                    .into());
            };
            let dt = c.positive("simulation.dt", dt)?;
            if dt > duration {
                return Err(c
                    .err(
                        "simulation.dt",
                        format!("must be <= simulation.duration = {duration}, got {dt}"),
                    )
                    .into());
            }
            IntegratorConfig::Rk4 { dt }
        }
        IntegratorName::Adaptive => {
            let period = match control {
                ControlMode::Zoh { period } => period,
                ControlMode::Continuous => f64::INFINITY,
            };
            let h0 = match rs.dt {
                Some(dt) => c.positive("simulation.dt", dt)?,
                None => 1e-3f64.min(output_interval).min(period),
            };
            let h_max = match rs.h_max {
                Some(h) => c.positive("simulation.h_max", h)?,
                None => f64::INFINITY,
            };
            IntegratorConfig::Adaptive {
                rtol: c.positive("simulation.rtol", rs.rtol.unwrap_or(1e-8))?,
                atol: c.positive("simulation.atol", rs.atol.unwrap_or(1e-10))?,
                h0,
                h_max,
            }
        }
    };
    let fallback = match (rs.fallback, control) {
        (Some(_), ControlMode::Continuous) => {
            return Err(c
                .err(
                    "simulation.fallback",
                    "only used with control = \"zoh\" (the deployable controller's fallback)",
                )
                .into())
        }
        (None | Some(FallbackName::HoldLast), _) => quadtrack::flight::Fallback::HoldLast,
        (Some(FallbackName::LevelHover), _) => quadtrack::flight::Fallback::LevelHover,
    };
    let simulation = Simulation {
        duration,
        integrator,
        control,
        output_interval,
        variant: rs.variant,
        fallback,
    };

    // [disturbance]
    let disturbance = match raw.disturbance {
        None => Disturbance::default(),
        Some(d) => Disturbance {
            force: c.signal("disturbance.force", d.force)?,
            moment: c.signal("disturbance.moment", d.moment)?,
        },
    };

    // [observers]
    let observers = match raw.observers {
        None => None,
        Some(o) => {
            let velocity = match (o.K01, o.K02) {
                (Some(a), Some(b)) => Some(VelocityObserver {
                    k01: c.positive3("observers.K01", a)?,
                    k02: c.positive3("observers.K02", b)?,
                }),
                (None, None) => None,
                (Some(_), None) => {
                    return Err(c.err("observers.K02", "missing (required with K01)").into())
                }
                (None, Some(_)) => {
                    return Err(c.err("observers.K01", "missing (required with K02)").into())
                }
            };
            let dist = match (o.Kd1, o.Kd2) {
                (Some(a), Some(b)) => Some(DisturbanceObserver {
                    kd1: c.positive3("observers.Kd1", a)?,
                    kd2: c.positive3("observers.Kd2", b)?,
                }),
                (None, None) => None,
                (Some(_), None) => {
                    return Err(c.err("observers.Kd2", "missing (required with Kd1)").into())
                }
                (None, Some(_)) => {
                    return Err(c.err("observers.Kd1", "missing (required with Kd2)").into())
                }
            };
            if velocity.is_none() && dist.is_none() {
                return Err(c
                    .err("observers", "no observer configured: give K01 and K02, or Kd1 and Kd2 (or remove the section)")
                    .into());
            }
            if o.output_feedback && velocity.is_none() {
                return Err(c
                    .err(
                        "observers.output_feedback",
                        "requires the velocity observer (K01, K02)",
                    )
                    .into());
            }
            if o.compensate && dist.is_none() {
                return Err(c
                    .err(
                        "observers.compensate",
                        "requires the disturbance observers (Kd1, Kd2)",
                    )
                    .into());
            }
            if velocity.is_none() {
                for (name, v) in [("eta1_hat0", o.eta1_hat0), ("v1_hat0", o.v1_hat0)] {
                    if v.is_some() {
                        return Err(c
                            .err(
                                &format!("observers.{name}"),
                                "requires the velocity observer (K01, K02)",
                            )
                            .into());
                    }
                }
            }
            let eta1_hat0 = match o.eta1_hat0 {
                Some(v) => Some(c.finite_n("observers.eta1_hat0", v)?),
                None => None,
            };
            Some(ObserverConfig {
                velocity,
                disturbance: dist,
                output_feedback: o.output_feedback,
                compensate: o.compensate,
                eta1_hat0,
                v1_hat0: c.finite_n("observers.v1_hat0", o.v1_hat0.unwrap_or_default())?,
            })
        }
    };
    if let Some(ObserverConfig {
        compensate: true,
        disturbance: Some(d),
        ..
    }) = &observers
    {
        let f_zdm = disturbance.force.axis_bound()[2];
        let rho5 = check_condition_77(&trajectory, params.g(), &d.kd1, f_zdm, Some(file))?;
        notes.push(format!("condition (77) holds with rho5 = {rho5}"));
    }

    // [realism]
    let realism = match raw.realism {
        None => Realism::default(),
        Some(r) => {
            let noise = match r.noise {
                None => None,
                Some(n) => {
                    if !matches!(control, ControlMode::Zoh { .. }) {
                        return Err(c
                            .err(
                                "realism.noise",
                                "requires simulation.control = \"zoh\" (noise is drawn at each control sample)",
                            )
                            .into());
                    }
                    Some(NoiseConfig {
                        seed: n.seed,
                        eta1: c.non_negative("realism.noise.eta1", n.eta1)?,
                        v1: c.non_negative("realism.noise.v1", n.v1)?,
                        q: c.non_negative("realism.noise.q", n.q)?,
                        omega: c.non_negative("realism.noise.omega", n.omega)?,
                    })
                }
            };
            let f_max = match r.f_max {
                Some(v) => Some(c.positive("realism.f_max", v)?),
                None => None,
            };
            let motor_time_constant = match r.motor_time_constant {
                Some(v) => Some(c.positive("realism.motor_time_constant", v)?),
                None => None,
            };
            if let Some(fm) = f_max {
                let mg = plant.m() * plant.g();
                let need = match &rotors {
                    Some(g) => g.inverse(mg, &[0.0; 3]).into_iter().fold(0.0, f64::max),
                    None => mg / 4.0,
                };
                if fm < need {
                    notes.push(format!(
                        "realism.f_max = {fm} N is below the largest hover force per rotor (m g / 4 for a symmetric vehicle) = {need} N: the vehicle cannot hover"
                    ));
                }
            }
            let quadratic_drag = match r.quadratic_drag {
                Some(v) => c.non_negative("realism.quadratic_drag", v)?,
                None => 0.0,
            };
            Realism {
                f_max,
                motor_time_constant,
                noise,
                f32: r.f32,
                quadratic_drag,
            }
        }
    };

    // [rejoin]
    let rejoin = match raw.rejoin {
        None => None,
        Some(rj) => Some(rejoin_config(&c, &rj, &params, &trajectory, &realism)?),
    };

    Ok(Scenario {
        name: raw.name.unwrap_or_default(),
        description: raw.description,
        file: file.to_string(),
        params,
        plant,
        reference: trajectory,
        initial,
        initial_q_norm: qn,
        simulation,
        disturbance,
        observers,
        realism,
        rejoin,
        rotors,
        notes,
    })
}

/// The share of the feasible offset acceleration ([`quadtrack::rejoin::accel_budget`]) that
/// `[rejoin] accel` defaults to.
pub const REJOIN_ACCEL_MARGIN: f64 = 0.8;

fn rejoin_config(
    c: &Check,
    rj: &RawRejoin,
    params: &Params,
    trajectory: &Trajectory,
    realism: &Realism,
) -> Result<quadtrack::rejoin::RejoinConfig, ScenarioError> {
    use quadtrack::rejoin::accel_budget;
    // The runtime's defaults; accel is decided below.
    let d = quadtrack::rejoin::RejoinConfig::with_accel(f64::NAN);
    let get = |name: &str, v: Option<f64>, dflt: f64| -> Result<f64, ScenarioError> {
        c.positive(&format!("rejoin.{name}"), v.unwrap_or(dflt))
    };
    let sup: [f64; 3] = core::array::from_fn(|i| trajectory.axes[i].sup_abs_second_derivative());
    let sup_acc = (sup[0] * sup[0] + sup[1] * sup[1] + sup[2] * sup[2]).sqrt();
    let f_max = realism.f_max.unwrap_or(f64::INFINITY);
    // margin 1: the largest feasible accel; the default takes REJOIN_ACCEL_MARGIN of it.
    let budget = accel_budget(params, f_max, sup_acc, sup[2], 1.0);
    let accel = match rj.accel {
        Some(a) => {
            let a = c.positive("rejoin.accel", a)?;
            if a >= budget {
                return Err(c.err(
                    "rejoin.accel",
                    format!(
                        "{a} m/s^2 is not below the feasible bound {budget:.4} m/s^2 = min(g - sup|zd''| (condition (6)), 4 f_max / m - g - sup|eta1d''| (thrust))"
                    ),
                ));
            }
            a
        }
        None if realism.f_max.is_none() => {
            return Err(c.err(
                "rejoin.accel",
                "required when realism.f_max is not given (the default is a share of the thrust-feasible bound)",
            ))
        }
        // A given accel is positive and below the bound already; only the default can fail.
        None if budget.is_nan() || budget <= 0.0 => {
            return Err(c.err(
                "rejoin",
                format!("no feasible plan: the bound min(g - sup|zd''|, 4 f_max / m - g - sup|eta1d''|) is {budget:.4} m/s^2"),
            ))
        }
        None => REJOIN_ACCEL_MARGIN * budget,
    };
    let cfg = quadtrack::rejoin::RejoinConfig {
        engage: get("engage", rj.engage, d.engage)?,
        replan: get("replan", rj.replan, d.replan)?,
        hold: get("hold", rj.hold, d.hold)?,
        accel,
        min_duration: get("min_duration", rj.min_duration, d.min_duration)?,
    };
    if cfg.replan < cfg.engage {
        return Err(c.err(
            "rejoin.replan",
            format!(
                "must be >= rejoin.engage = {}, got {}",
                cfg.engage, cfg.replan
            ),
        ));
    }
    Ok(cfg)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The law's p layout with one change: `K4` has a default of 7 (no slot of p has a default
    /// today, so the rule "an omitted slot takes its default" needs a layout where one does).
    static WITH_DEFAULT: [Slot; layout::p::SLOTS.len()] = {
        let mut s = layout::p::SLOTS;
        let mut i = 0;
        while i < s.len() {
            if s[i].offset == layout::p::K4.start {
                s[i].default = Some(7.0);
            }
            i += 1;
        }
        s
    };

    fn table(src: &str) -> SlotTable {
        toml::from_str(src).unwrap()
    }

    const GAINS: &str = "K1 = 0.5\nK2 = [0.5, 0.5, 0.5]\nk3 = 5.0\ngamma = 0.5\n";

    #[test]
    fn an_omitted_slot_takes_its_default_and_one_without_is_refused() {
        let c = Check {
            src: GAINS,
            file: "x.toml",
        };
        let mut p = Params::paper();
        c.read_slots(
            &WITH_DEFAULT,
            ("gains", "gains"),
            &table(GAINS),
            &mut p,
            true,
        )
        .unwrap();
        assert_eq!(p.k4(), Vector3::repeat(7.0));
        // K1 = 0.5 broadcasts to the three entries.
        assert_eq!(p.k1(), Vector3::repeat(0.5));
        // The real layout has no default for K4: omitting it is an error naming the field.
        let e = c
            .read_slots(
                &layout::p::SLOTS,
                ("gains", "gains"),
                &table(GAINS),
                &mut Params::paper(),
                true,
            )
            .unwrap_err();
        assert_eq!((e.field.as_str(), e.file.as_str()), ("gains.K4", "x.toml"));
        assert!(
            e.message
                .starts_with("missing (required: the law's slot has no default"),
            "{e}"
        );
    }
}
