//! Scenario files (TOML): schema, loading and validation.
//!
//! The schema is documented in `docs/SCENARIOS.md` at the workspace root. In short:
//! `[vehicle]`, `[gains]`, `[reference]`, `[initial]` and `[simulation]` are required;
//! `[disturbance]`, `[observers]` and `[realism]` are optional. Unknown fields are rejected.
//! Diagonal matrices (`J`, `K1`, `K2`, `K4`, `K01`, `K02`, `Kd1`, `Kd2`, `plant_J`) are written as
//! their diagonal `[a, b, c]` or as one number `s` meaning `s I`.
//!
//! Every error names the file and the dotted field, e.g.
//! `scenarios/x.toml:3: vehicle.m: must be > 0, got -1`.
//! The initial quaternion is normalised on load; [`Scenario::notes`] says so (with the norm).

use crate::error::{ScenarioError, SimError};
use crate::law::{Gains, LawConfig, Variant, Vehicle};
use crate::math::{quat_norm, Vec3};
use crate::observer::{DisturbanceObserver, VelocityObserver};
use crate::plant::{Disturbance, PlantParams, Sinusoid3, State};
use crate::reference::{check_condition_6, check_condition_77, AxisSignal, SineTerm, Trajectory};
use serde::de::{self, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::Path;

/// A diagonal matrix as its diagonal; deserialises from `[a, b, c]` or from one number `s` (= `s I`).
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

// ---------------------------------------------------------------------------------------------
// Raw (as written) schema.

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Option<String>,
    description: Option<String>,
    vehicle: RawVehicle,
    gains: RawGains,
    reference: RawReference,
    initial: RawInitial,
    simulation: RawSimulation,
    disturbance: Option<RawDisturbance>,
    observers: Option<RawObservers>,
    realism: Option<RawRealism>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVehicle {
    m: f64,
    #[serde(rename = "L")]
    l: f64,
    #[serde(rename = "Ca")]
    ca: f64,
    g: f64,
    #[serde(rename = "J")]
    j: Diag3,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct RawGains {
    K1: Diag3,
    K2: Diag3,
    k3: f64,
    K4: Diag3,
    gamma: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
enum RefKind {
    Helix,
    #[serde(alias = "set_point")]
    Hover,
    Circle,
    FigureEight,
    Sines,
}

impl RefKind {
    fn as_str(self) -> &'static str {
        match self {
            RefKind::Helix => "helix",
            RefKind::Hover => "hover",
            RefKind::Circle => "circle",
            RefKind::FigureEight => "figure_eight",
            RefKind::Sines => "sines",
        }
    }
    /// (required, optional) parameters.
    fn params(self) -> (&'static [&'static str], &'static [&'static str]) {
        match self {
            RefKind::Helix => (
                &["radius", "rate", "climb", "yaw_rate"],
                &["center", "height", "yaw"],
            ),
            RefKind::Hover => (&["position"], &["yaw"]),
            RefKind::Circle => (
                &["radius", "rate", "height"],
                &["yaw_rate", "center", "yaw"],
            ),
            RefKind::FigureEight => (&["size", "rate", "height"], &["yaw_rate", "center", "yaw"]),
            RefKind::Sines => (&[], &["x", "y", "z", "psi"]),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReference {
    kind: RefKind,
    radius: Option<f64>,
    rate: Option<f64>,
    climb: Option<f64>,
    yaw_rate: Option<f64>,
    center: Option<[f64; 2]>,
    height: Option<f64>,
    yaw: Option<f64>,
    position: Option<Vec3>,
    size: Option<[f64; 2]>,
    x: Option<RawAxis>,
    y: Option<RawAxis>,
    z: Option<RawAxis>,
    psi: Option<RawAxis>,
}

impl RawReference {
    fn present(&self) -> Vec<&'static str> {
        let mut p = Vec::new();
        macro_rules! chk {
            ($($f:ident),*) => { $( if self.$f.is_some() { p.push(stringify!($f)); } )* };
        }
        chk!(radius, rate, climb, yaw_rate, center, height, yaw, position, size, x, y, z, psi);
        p
    }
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
    plant_m: Option<f64>,
    plant_J: Option<Diag3>,
    f_max: Option<f64>,
    motor_time_constant: Option<f64>,
    noise: Option<RawNoise>,
    #[serde(default)]
    f32: bool,
}

// ---------------------------------------------------------------------------------------------
// Validated scenario.

/// The validated reference parameters (what `[reference]` said).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ReferenceConfig {
    /// `[cx + R sin(w t), cy + R cos(w t), height + climb t]`, `psid = yaw + yaw_rate t`.
    Helix {
        /// `R` (m).
        radius: f64,
        /// `w` (rad/s).
        rate: f64,
        /// Climb rate (m/s).
        climb: f64,
        /// Yaw rate (rad/s).
        yaw_rate: f64,
        /// `[cx, cy]` (m).
        center: [f64; 2],
        /// `z` at `t = 0` (m).
        height: f64,
        /// `psid(0)` (rad).
        yaw: f64,
    },
    /// Constant position and yaw.
    Hover {
        /// Position (m).
        position: Vec3,
        /// Yaw (rad).
        yaw: f64,
    },
    /// `[cx + R cos(w t), cy + R sin(w t), height]`, `psid = yaw + yaw_rate t`.
    Circle {
        /// `R` (m).
        radius: f64,
        /// `w` (rad/s).
        rate: f64,
        /// Height (m).
        height: f64,
        /// Yaw rate (rad/s).
        yaw_rate: f64,
        /// `[cx, cy]` (m).
        center: [f64; 2],
        /// `psid(0)` (rad).
        yaw: f64,
    },
    /// `[cx + ax sin(w t), cy + ay sin(2 w t), height]`, `psid = yaw + yaw_rate t`.
    FigureEight {
        /// `[ax, ay]` (m).
        size: [f64; 2],
        /// `w` (rad/s).
        rate: f64,
        /// Height (m).
        height: f64,
        /// Yaw rate (rad/s).
        yaw_rate: f64,
        /// `[cx, cy]` (m).
        center: [f64; 2],
        /// `psid(0)` (rad).
        yaw: f64,
    },
    /// Per axis `offset + rate t + sum a_k sin(w_k t + phi_k)`.
    Sines {
        /// x.
        x: AxisSignal,
        /// y.
        y: AxisSignal,
        /// z.
        z: AxisSignal,
        /// psi.
        psi: AxisSignal,
    },
}

impl ReferenceConfig {
    /// Builds the trajectory.
    pub fn build(&self) -> Trajectory {
        match self.clone() {
            ReferenceConfig::Helix {
                radius,
                rate,
                climb,
                yaw_rate,
                center,
                height,
                yaw,
            } => Trajectory::helix(radius, rate, climb, yaw_rate, center, height, yaw),
            ReferenceConfig::Hover { position, yaw } => Trajectory::set_point(position, yaw),
            ReferenceConfig::Circle {
                radius,
                rate,
                height,
                yaw_rate,
                center,
                yaw,
            } => Trajectory::circle(radius, rate, height, yaw_rate, center, yaw),
            ReferenceConfig::FigureEight {
                size,
                rate,
                height,
                yaw_rate,
                center,
                yaw,
            } => Trajectory::figure_eight(size, rate, height, yaw_rate, center, yaw),
            ReferenceConfig::Sines { x, y, z, psi } => Trajectory::sines(x, y, z, psi),
        }
    }
}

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
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Realism {
    /// The plant's mass when it differs from the controller's `vehicle.m`.
    pub plant_m: Option<f64>,
    /// The plant's inertia diagonal when it differs from `vehicle.J`.
    pub plant_j: Option<Vec3>,
    /// Rotor forces saturated to `[0, f_max]`.
    pub f_max: Option<f64>,
    /// First-order motor dynamics `f_i' = (f_i,cmd - f_i) / T_m`.
    pub motor_time_constant: Option<f64>,
    /// Measurement noise (requires zoh control).
    pub noise: Option<NoiseConfig>,
    /// Passed through to the law factory.
    pub f32: bool,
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
    /// The controller's vehicle model.
    pub vehicle: Vehicle,
    /// The gains.
    pub gains: Gains,
    /// The reference.
    pub reference: ReferenceConfig,
    /// The initial state `[eta1, v1, q, omega]`, `q` normalised.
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

    /// The law configuration for this scenario.
    pub fn law_config(&self) -> LawConfig {
        LawConfig {
            vehicle: self.vehicle,
            gains: self.gains,
            variant: self.simulation.variant,
            f32: self.realism.f32,
        }
    }

    /// The plant's parameters (the vehicle, with the realism overrides).
    pub fn plant_params(&self) -> PlantParams {
        PlantParams {
            m: self.realism.plant_m.unwrap_or(self.vehicle.m),
            g: self.vehicle.g,
            j: self.realism.plant_j.unwrap_or(self.vehicle.j),
        }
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
        let msg = inner.message().trim().to_string();
        let mut line = inner.span().map(|s| line_of_offset(src, s.start));
        let base = if path == "." { String::new() } else { path };
        let join = |f: &str| {
            if base.is_empty() {
                f.to_string()
            } else {
                format!("{base}.{f}")
            }
        };
        let (field, message) = if let Some(rest) = msg.strip_prefix("missing field `") {
            let name = rest.split('`').next().unwrap_or("");
            (join(name), "missing (required)".to_string())
        } else if let Some(rest) = msg.strip_prefix("unknown field `") {
            let name = rest.split('`').next().unwrap_or("");
            let expected = rest
                .split_once(", ")
                .map(|(_, e)| e.to_string())
                .unwrap_or_default();
            let field = if base.ends_with(name) {
                base.clone()
            } else {
                join(name)
            };
            (field, format!("unknown field ({expected})"))
        } else {
            (base.clone(), msg)
        };
        if line.is_none() {
            line = find_line(src, &field);
        }
        ScenarioError {
            file: file.to_string(),
            field,
            message,
            line,
        }
    })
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
}

fn validate(raw: RawScenario, src: &str, file: &str) -> Result<Scenario, SimError> {
    let c = Check { src, file };
    let mut notes = Vec::new();

    // [vehicle]
    let rv = &raw.vehicle;
    let vehicle = Vehicle {
        m: c.positive("vehicle.m", rv.m)?,
        l: c.positive("vehicle.L", rv.l)?,
        ca: c.positive("vehicle.Ca", rv.ca)?,
        g: c.positive("vehicle.g", rv.g)?,
        j: c.positive3("vehicle.J", rv.j)?,
    };

    // [gains]
    let rg = &raw.gains;
    let gains = Gains {
        k1: c.positive3("gains.K1", rg.K1)?,
        k2: c.positive3("gains.K2", rg.K2)?,
        k3: c.positive("gains.k3", rg.k3)?,
        k4: c.positive3("gains.K4", rg.K4)?,
        gamma: c.positive("gains.gamma", rg.gamma)?,
    };

    // [reference]
    let rr = raw.reference;
    let kind = rr.kind;
    let (required, optional) = kind.params();
    for p in rr.present() {
        if !required.contains(&p) && !optional.contains(&p) {
            let mut all: Vec<&str> = required.to_vec();
            all.extend_from_slice(optional);
            return Err(c
                .err(
                    &format!("reference.{p}"),
                    format!(
                        "not a parameter of kind = \"{}\" (its parameters: {})",
                        kind.as_str(),
                        all.join(", ")
                    ),
                )
                .into());
        }
    }
    let present = rr.present();
    for p in required {
        if !present.contains(p) {
            return Err(c
                .err(
                    &format!("reference.{p}"),
                    format!("missing (required for kind = \"{}\")", kind.as_str()),
                )
                .into());
        }
    }
    let fin = |name: &str, v: Option<f64>, default: f64| {
        c.finite(&format!("reference.{name}"), v.unwrap_or(default))
    };
    let center = c.finite_n("reference.center", rr.center.unwrap_or([0.0; 2]))?;
    let reference = match kind {
        RefKind::Helix => ReferenceConfig::Helix {
            radius: c.non_negative("reference.radius", rr.radius.unwrap_or(0.0))?,
            rate: fin("rate", rr.rate, 0.0)?,
            climb: fin("climb", rr.climb, 0.0)?,
            yaw_rate: fin("yaw_rate", rr.yaw_rate, 0.0)?,
            center,
            height: fin("height", rr.height, 0.0)?,
            yaw: fin("yaw", rr.yaw, 0.0)?,
        },
        RefKind::Hover => ReferenceConfig::Hover {
            position: c.finite_n("reference.position", rr.position.unwrap_or_default())?,
            yaw: fin("yaw", rr.yaw, 0.0)?,
        },
        RefKind::Circle => ReferenceConfig::Circle {
            radius: c.non_negative("reference.radius", rr.radius.unwrap_or(0.0))?,
            rate: fin("rate", rr.rate, 0.0)?,
            height: fin("height", rr.height, 0.0)?,
            yaw_rate: fin("yaw_rate", rr.yaw_rate, 0.0)?,
            center,
            yaw: fin("yaw", rr.yaw, 0.0)?,
        },
        RefKind::FigureEight => {
            let size = c.finite_n("reference.size", rr.size.unwrap_or_default())?;
            for (i, s) in size.iter().enumerate() {
                if *s < 0.0 {
                    return Err(c
                        .err(
                            "reference.size",
                            format!("element {i} must be >= 0, got {s}"),
                        )
                        .into());
                }
            }
            ReferenceConfig::FigureEight {
                size,
                rate: fin("rate", rr.rate, 0.0)?,
                height: fin("height", rr.height, 0.0)?,
                yaw_rate: fin("yaw_rate", rr.yaw_rate, 0.0)?,
                center,
                yaw: fin("yaw", rr.yaw, 0.0)?,
            }
        }
        RefKind::Sines => ReferenceConfig::Sines {
            x: c.axis("reference.x", rr.x)?,
            y: c.axis("reference.y", rr.y)?,
            z: c.axis("reference.z", rr.z)?,
            psi: c.axis("reference.psi", rr.psi)?,
        },
    };
    let trajectory = reference.build();
    let rho5 = check_condition_6(&trajectory, vehicle.g, Some(file))?;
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
    let mut initial = [0.0; 13];
    initial[0..3].copy_from_slice(&eta1);
    initial[3..6].copy_from_slice(&v1);
    initial[6..10].copy_from_slice(&q);
    initial[10..13].copy_from_slice(&omega);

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
    let simulation = Simulation {
        duration,
        integrator,
        control,
        output_interval,
        variant: rs.variant,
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
        let rho5 = check_condition_77(&trajectory, vehicle.g, &d.kd1, f_zdm, Some(file))?;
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
            let plant_m = match r.plant_m {
                Some(v) => Some(c.positive("realism.plant_m", v)?),
                None => None,
            };
            let plant_j = match r.plant_J {
                Some(v) => Some(c.positive3("realism.plant_J", v)?),
                None => None,
            };
            let motor_time_constant = match r.motor_time_constant {
                Some(v) => Some(c.positive("realism.motor_time_constant", v)?),
                None => None,
            };
            if let Some(fm) = f_max {
                let need = plant_m.unwrap_or(vehicle.m) * vehicle.g / 4.0;
                if fm < need {
                    notes.push(format!(
                        "realism.f_max = {fm} N is below the hover force per rotor m g / 4 = {need} N: the vehicle cannot hover"
                    ));
                }
            }
            Realism {
                plant_m,
                plant_j,
                f_max,
                motor_time_constant,
                noise,
                f32: r.f32,
            }
        }
    };

    Ok(Scenario {
        name: raw.name.unwrap_or_default(),
        description: raw.description,
        file: file.to_string(),
        vehicle,
        gains,
        reference,
        initial,
        initial_q_norm: qn,
        simulation,
        disturbance,
        observers,
        realism,
        notes,
    })
}
