//! The simulation driver.
//!
//! # What is integrated
//! One augmented ODE state of [`NAUG`] = NX + 16 components, integrated together:
//!
//! | entries | content |
//! | --- | --- |
//! | 0..NX | the plant state x (slots of `quadtrack::layout::x`, so its indices apply), eq. (71) with the *plant's* [`quadtrack::Params`] |
//! | 4 | rotor forces `f1..f4` (only with motor dynamics; otherwise constant zero) |
//! | 3 | `eta1_hat` of the velocity observer (68) |
//! | 3 | `xi` of the velocity observer (68) |
//! | 3 | `xi1` of the force observer (75) |
//! | 3 | `xi2` of the moment observer (75) |
//!
//! After every accepted step the quaternion is renormalised.
//!
//! # Control modes
//! * `Continuous`: the law is evaluated inside the right-hand side, at every integrator stage.
//! * `Zoh { period }`: the controller is sampled at `t = k period` (from the state at that instant,
//!   plus measurement noise when configured) and its command held; steps are clamped so that
//!   samples fall on step boundaries. When the factory has a deployable form
//!   ([`crate::LawFactory::deployable`]: the generated law) this is the flight controller
//!   ([`crate::deployed`]): its own observers (exact zero-order hold), rotor clamping to
//!   `[0, f_max]` and fallback, the run going on through a failed step; the integrated observers
//!   below are then off. Otherwise the law is sampled and held.
//!
//! Output times `k output_interval` (and the final time) are hit exactly by clamping the step.
//!
//! # From the law's output to the plant
//! 1. The law gets the *measured* state: the true state, with `v1` replaced by `v1_hat` in
//!    output-feedback mode, plus seeded Gaussian noise on `eta1, v1, q` (renormalised), `omega`
//!    at each zoh sample when noise is on. Its `f_d_hat` is `F_d_hat` with disturbance
//!    compensation, zero otherwise.
//! 2. With compensation, `tau_cmd = tau - tau_d_hat` and the rotor commands are recomputed from
//!    `(f, tau_cmd)` with (66); otherwise the law's rotor forces are the commands.
//! 3. With saturation the rotor commands are clamped to `[0, f_max]`; with motor dynamics the rotor
//!    forces follow `f_i' = (f_i,cmd - f_i) / T_m` from `f_i(0) = f_i,cmd(0)`. In either case `f`
//!    and `tau` applied to the plant are recomputed from the rotor forces with (3); otherwise they
//!    are `f` and `tau_cmd` themselves.
//! 4. The plant (71) sees the applied `f`, `tau`, the disturbances `F_d(t)` plus the plant-only
//!    quadratic drag `-c |v1| v1` (`realism.quadratic_drag`) (earth frame) and
//!    `tau_d(t)` (body frame), with the plant's parameters ([`Scenario::plant`]: `[plant]` may make
//!    them differ from the controller's). When the plant's rotor geometry (`L`, `Ca`) differs from
//!    the law's, the applied `f`, `tau` always come from the rotor forces with the plant's (3).
//!
//! # Observers
//! They run in continuous time on the *true* plant outputs (`eta1`, `q`, `omega`) and the
//! *applied* `f`, `tau`, with the controller's model (the law's `m`, `g`, `J` and linear drag `D`,
//! [`crate::observer::DriftModel`]): a model mismatch therefore shows up as a disturbance estimate,
//! and drag the law models does not. The force observer uses the
//! velocity the controller has: `v1` in full-state mode, `v1_hat` in output-feedback mode. The
//! velocity observer is (68) as printed (corrected), without `F_d_hat`: with a force disturbance
//! its error obeys (70) plus the forcing `F_d / m`.
//!
//! # Rows and statistics
//! Rows are recorded at output times. Each row holds the true state, the reference, errors, the
//! applied control and the commanded rotor forces, and the diagnostics of a second law instance
//! (in f64) evaluated at the **true** state (so `omega_e`, `Omega`, `det G1`,
//! `z0`, `zbar` describe the actual vehicle, whatever the law saw). The summary's extrema are over
//! the rows.

use crate::deployed::{Deployed, Sample};
use crate::error::SimError;
use crate::integrate::{Integrator, Method, Stats};
use crate::law::{geometry, ControlLaw, LawFactory, LawOutput};
use crate::math::{self, allocate, norm, quat_normalised, rotors_from, wrap_angle, Geometry, Vec3};
use crate::observer::{DisturbanceObserver, DriftModel, VelocityObserver};
use crate::reference::{check_condition_6, ReferenceTrajectory};
use crate::rejoin::RejoinReference;
use crate::rng::Rng;
use crate::scenario::{ControlMode, IntegratorConfig, NoiseConfig, ObserverConfig, Scenario};
use quadtrack::allocation::RotorGeometry;
use quadtrack::flight::{Fallback, Options, Status};
use quadtrack::layout::x;
use quadtrack::plant::{self, NX};
use quadtrack::{Params, Precision, Reference, State, Vector3};
use serde::Serialize;
use std::ops::Range;

/// Length of the augmented ODE state.
pub const NAUG: usize = NX + 16;
const I_ROT: usize = NX;
const ETA_HAT: Range<usize> = NX + 4..NX + 7;
const XI: Range<usize> = NX + 7..NX + 10;
const XI1: Range<usize> = NX + 10..NX + 13;
const XI2: Range<usize> = NX + 13..NX + 16;

/// The augmented state, see the module docs.
pub type AugState = [f64; NAUG];

/// The three entries `range` of `y` (a slot of `layout::x`, or an observer's part).
fn v3(y: &[f64], range: Range<usize>) -> Vec3 {
    let mut v = [0.0; 3];
    v.copy_from_slice(&y[range]);
    v
}

/// The plant state x, the first [`NX`] entries of `y`.
fn plant_state(y: &AugState) -> [f64; NX] {
    let mut xa = [0.0; NX];
    xa.copy_from_slice(&y[..NX]);
    xa
}

/// The quaternion slot of `y`.
fn quat(y: &[f64]) -> [f64; 4] {
    let mut q = [0.0; 4];
    q.copy_from_slice(&y[x::Q]);
    q
}

/// One output row.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Time (s).
    pub t: f64,
    /// The true plant state.
    pub x: State,
    /// The reference sample.
    pub r: Reference,
    /// Yaw of `q` (ZYX) (rad).
    pub psi: f64,
    /// `eta1 - eta1d` (m).
    pub e_pos: Vec3,
    /// `psi - psid` wrapped to `(-pi, pi]` (rad).
    pub e_psi: f64,
    /// The law's diagnostics at the true state.
    pub diag: LawOutput,
    /// Thrust applied to the plant (N).
    pub f: f64,
    /// Moment applied to the plant (N m).
    pub tau: Vec3,
    /// Rotor forces applied (N).
    pub rotors: [f64; 4],
    /// Rotor forces commanded (before saturation and motor lag) (N).
    pub rotors_cmd: [f64; 4],
    /// `F_d(t)` (N).
    pub f_d: Vec3,
    /// `tau_d(t)` (N m).
    pub tau_d: Vec3,
    /// `eta1_hat` (velocity observer on).
    pub eta1_hat: Option<Vec3>,
    /// `v1_hat` (velocity observer on).
    pub v1_hat: Option<Vec3>,
    /// `F_d_hat` (disturbance observer on).
    pub f_d_hat: Option<Vec3>,
    /// `tau_d_hat` (disturbance observer on).
    pub tau_d_hat: Option<Vec3>,
}

/// Progress report passed to the callback after each row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Simulated time reached (s).
    pub t: f64,
    /// Total simulated time (s).
    pub duration: f64,
}

impl Progress {
    /// `t / duration`.
    pub fn fraction(&self) -> f64 {
        (self.t / self.duration).clamp(0.0, 1.0)
    }
}

/// Which modes and realism options were on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Modes {
    /// `v1_hat` given to the law.
    pub output_feedback: bool,
    /// `F_d_hat` to the law, `tau_d_hat` subtracted.
    pub disturbance_compensation: bool,
    /// The velocity observer ran.
    pub velocity_observer: bool,
    /// The disturbance observers ran.
    pub disturbance_observer: bool,
    /// A nonzero disturbance acted.
    pub disturbance: bool,
    /// A vehicle slot of the plant (`[plant]`) differs from the controller's.
    pub plant_mismatch: bool,
    /// Plant mass (kg).
    pub plant_m: f64,
    /// Plant inertia diagonal (kg m^2).
    pub plant_j: Vec3,
    /// Rotor saturation limit (N), if on.
    pub rotor_saturation: Option<f64>,
    /// Motor time constant (s), if on.
    pub motor_time_constant: Option<f64>,
    /// Measurement noise, if on.
    pub noise: Option<NoiseConfig>,
    /// The law ran in `f32`.
    pub f32: bool,
}

/// Observer performance, when observers ran.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObserverStats {
    /// `|v1 - v1_hat|` at the end (m/s).
    pub final_velocity_error: Option<f64>,
    /// `max |v1 - v1_hat|` over the rows (m/s).
    pub max_velocity_error: Option<f64>,
    /// `|F_d_hat - F_d|` at the end (N).
    pub final_force_error: Option<f64>,
    /// `|tau_d_hat - tau_d|` at the end (N m).
    pub final_moment_error: Option<f64>,
    /// `max |F_d_hat|` over the rows (N) (compare with the bound of (76)).
    pub max_force_estimate: Option<f64>,
    /// `max |tau_d_hat|` over the rows (N m).
    pub max_moment_estimate: Option<f64>,
}

/// Summary statistics of a run (written as `summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Scenario file.
    pub file: String,
    /// Reference name.
    pub reference: String,
    /// `exact` or `paper`.
    pub variant: String,
    /// `continuous` or `zoh`.
    pub control: String,
    /// Zoh period (s).
    pub control_period: Option<f64>,
    /// `rk4` or `adaptive`.
    pub integrator: String,
    /// RK4 step (s).
    pub dt: Option<f64>,
    /// Adaptive relative tolerance.
    pub rtol: Option<f64>,
    /// Adaptive absolute tolerance.
    pub atol: Option<f64>,
    /// Requested duration (s).
    pub duration: f64,
    /// Time of the last row (s) (less than `duration` when the run failed).
    pub t_final: f64,
    /// Output interval (s).
    pub output_interval: f64,
    /// Number of rows.
    pub rows: usize,
    /// `|eta1 - eta1d|` at the last row (m).
    pub final_position_error: f64,
    /// `|wrap(psi - psid)|` at the last row (rad).
    pub final_yaw_error: f64,
    /// `max |eta1 - eta1d|` (m).
    pub max_position_error: f64,
    /// `min Omega_3` (N).
    pub min_omega3: f64,
    /// `min det G1`.
    pub min_det_g1: f64,
    /// Smallest commanded rotor force (N).
    pub min_rotor_force: f64,
    /// Largest commanded rotor force (N).
    pub max_rotor_force: f64,
    /// Rows with a negative commanded rotor force.
    pub negative_rotor_rows: usize,
    /// Time with a negative commanded rotor force (s) (each such row counts until the next row).
    pub negative_rotor_time: f64,
    /// `max_t |omega_e(t) - expm(-K4 t) omega_e(0)|_2` (rad/s) (identity (64)).
    pub omega_e_identity_error: f64,
    /// The same divided by `|omega_e(0)|` (`None` when `omega_e(0) = 0`).
    pub omega_e_identity_error_rel: Option<f64>,
    /// `|omega_e(0)|` (rad/s).
    pub omega_e0_norm: f64,
    /// `rho5 = g - sup |zd''|` of condition (6).
    pub rho5: f64,
    /// Modes and realism options.
    pub modes: Modes,
    /// Observer performance.
    pub observers: Option<ObserverStats>,
    /// Integrator counters.
    pub integrator_stats: Stats,
    /// Control-law evaluations (the control instance).
    pub law_evaluations: u64,
    /// Zoh with the deployable controller: its sample counters (`None` otherwise).
    pub deployed: Option<DeployedStats>,
    /// With `[rejoin]`: the plans made (replans included); `None` otherwise.
    pub rejoin_plans: Option<u32>,
    /// Loader and driver notes.
    pub notes: Vec<String>,
    /// The error that stopped the run, if any.
    pub error: Option<String>,
}

/// What the deployable controller did over a zoh run.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct DeployedStats {
    /// Control samples.
    pub samples: u64,
    /// Samples with at least one rotor force clamped.
    pub saturated_samples: u64,
    /// Samples whose step failed and commanded the fallback.
    pub fallback_samples: u64,
    /// The time and error of the first fallback.
    pub first_fallback: Option<String>,
}

/// The deployable controller's options for a zoh scenario: its observers (the velocity observer
/// only in output feedback, where it feeds the law), compensation of `F_d_hat`, rotor limits
/// `[0, f_max]` with saturation (else unbounded: an ideal actuator, as in continuous control) and the
/// scenario's fallback. What the flight controller cannot express is said in `notes`.
fn flight_options(sc: &Scenario, period: f64, notes: &mut Vec<String>) -> Options {
    let mut o = Options::new(period);
    o.variant = sc.simulation.variant;
    o.rotor_limits = match sc.realism.f_max {
        Some(fm) => (0.0, fm),
        None => (-f64::MAX, f64::INFINITY),
    };
    o.fallback = sc.simulation.fallback;
    o.geometry = sc.rotors;
    if let Some(obs) = sc.observers {
        if let Some(vo) = obs.velocity {
            if obs.output_feedback {
                o.velocity_observer = Some((vo.k01, vo.k02));
                o.initial_velocity_estimate = Some(obs.v1_hat0);
                if obs.eta1_hat0.is_some() {
                    notes.push("zoh: the flight controller starts its velocity observer at eta1_hat = eta1 (observers.eta1_hat0 is not used)".into());
                }
            } else {
                notes.push("zoh: the velocity observer runs in the flight controller only with output_feedback (it feeds the law); not run".into());
            }
        }
        if let Some(d) = obs.disturbance {
            o.disturbance_observer = Some((d.kd1, d.kd2));
            o.compensate_force = obs.compensate;
            o.compensate_moment = obs.compensate;
        }
    }
    if o.fallback == Fallback::LevelHover {
        notes.push("zoh: a failed step commands level hover".into());
    }
    o
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct SimResult {
    /// Rows at the output times.
    pub rows: Vec<Row>,
    /// Statistics.
    pub summary: Summary,
}

/// A run that may have stopped early: the rows up to the failure, their summary, and the error.
#[derive(Debug)]
pub struct PartialRun {
    /// Rows and summary so far (the summary's `error` field holds the message).
    pub result: SimResult,
    /// Why the run stopped early.
    pub error: Option<SimError>,
}

#[derive(Debug, Clone, Copy)]
struct Control {
    f_cmd: f64,
    tau_cmd: Vec3,
    rotors_cmd: [f64; 4],
    rotors_target: [f64; 4],
}

struct Model<'a> {
    sc: &'a Scenario,
    reference: &'a dyn ReferenceTrajectory,
    law: Box<dyn ControlLaw>,
    /// The plant's parameters (1)/(71).
    plant: Params,
    /// The law's rotor geometry (66), for the commands.
    geo: Geometry,
    /// The plant's rotor geometry (3), when it differs from the law's.
    plant_geo: Option<Geometry>,
    /// `[rotors]`: the vehicle's own rotor geometry, for the commands ((66) generalised) and the
    /// plant ((3) generalised) alike; replaces `geo` and `plant_geo`.
    rotors: Option<RotorGeometry>,
    vel: Option<VelocityObserver>,
    dist: Option<DisturbanceObserver>,
    output_feedback: bool,
    compensate: bool,
    saturation: Option<f64>,
    motor: Option<f64>,
    noise: Option<(NoiseConfig, Rng)>,
    /// Quadratic parasitic drag `c` of the plant (N s^2/m^2): the force `-c |v1| v1`.
    quadratic_drag: f64,
    held: Option<Control>,
    law_evals: u64,
    /// Zoh with a deployable law: the flight controller, its last sample and its counters.
    deployed: Option<Deployed>,
    last_sample: Option<Sample>,
    counts: DeployedStats,
}

impl Model<'_> {
    /// The velocity the controller has (and the force observer uses).
    fn controller_velocity(&self, y: &AugState, eta1: &Vec3) -> Vec3 {
        match (self.output_feedback, &self.vel) {
            (true, Some(v)) => v.v1_hat(eta1, &v3(y, ETA_HAT), &v3(y, XI)),
            _ => v3(y, x::V1),
        }
    }

    fn f_d_hat(&self, y: &AugState, v: &Vec3) -> Option<Vec3> {
        self.dist
            .map(|d| d.f_d_hat(&v3(y, XI1), v, self.sc.params.m()))
    }

    fn tau_d_hat(&self, y: &AugState, omega: &Vec3) -> Option<Vec3> {
        self.dist
            .map(|d| d.tau_d_hat(&v3(y, XI2), omega, &self.sc.params.j().into()))
    }

    /// The measured plant state (noise only when `noisy`).
    fn measure(&mut self, y: &AugState, noisy: bool) -> State {
        let mut s = State::from_array(&plant_state(y));
        if let (true, Some((cfg, rng))) = (noisy, self.noise.as_mut()) {
            for i in 0..3 {
                s.eta1[i] += cfg.eta1 * rng.gauss();
                s.v1[i] += cfg.v1 * rng.gauss();
                s.omega[i] += cfg.omega * rng.gauss();
            }
            for qi in s.q.iter_mut() {
                *qi += cfg.q * rng.gauss();
            }
            if let Some(q) = quat_normalised(&s.q.into()) {
                s.q = q.into();
            }
        }
        s
    }

    /// One sample of the deployable controller: it never fails; a failed step is its fallback.
    fn deployed_control(&mut self, t: f64, y: &AugState) -> Option<Control> {
        let x = self.measure(y, true);
        let r = self.reference.sample(t);
        let s = self.deployed.as_mut()?.step(&x, &r);
        self.law_evals += 1;
        let c = &mut self.counts;
        c.samples += 1;
        match s.status {
            Status::Ok => {}
            Status::Saturated => c.saturated_samples += 1,
            Status::Fallback(e) => {
                c.fallback_samples += 1;
                if c.first_fallback.is_none() {
                    c.first_fallback = Some(format!("t = {t}: {e}"));
                }
            }
        }
        self.last_sample = Some(s);
        Some(Control {
            f_cmd: s.f,
            tau_cmd: s.tau,
            rotors_cmd: s.rotors_law,
            rotors_target: s.rotors,
        })
    }

    /// The plant's force besides thrust and gravity at `t`: `F_d(t) - c |v1| v1`.
    fn plant_force(&self, t: f64, y: &AugState) -> Vec3 {
        let mut fd = self.sc.disturbance.force.value(t);
        if self.quadratic_drag > 0.0 {
            let v = v3(y, x::V1);
            let n = norm(&v);
            for i in 0..3 {
                fd[i] -= self.quadratic_drag * n * v[i];
            }
        }
        fd
    }

    /// The control at `t`; `sample`: a zoh sample (measured with noise, and controlled by the
    /// deployable controller when there is one), else an evaluation inside the right-hand side.
    fn control(&mut self, t: f64, y: &AugState, sample: bool) -> Result<Control, SimError> {
        if sample {
            if let Some(c) = self.deployed_control(t, y) {
                return Ok(c);
            }
        }
        let mut x = self.measure(y, sample);
        let v_ctrl = self.controller_velocity(y, &x.eta1.into());
        if self.output_feedback {
            x.v1 = v_ctrl.into();
        }
        let f_d_hat = if self.compensate {
            self.f_d_hat(y, &v_ctrl).unwrap_or_default()
        } else {
            [0.0; 3]
        };
        let r = self.reference.sample(t);
        self.law_evals += 1;
        let out = self
            .law
            .eval(&x, &r, &f_d_hat.into())
            .map_err(|e| SimError::Law {
                t,
                source: e,
                diagnostic: false,
            })?;
        if !(out.f.is_finite()
            && out
                .tau
                .iter()
                .chain(out.rotors.iter())
                .all(|v| v.is_finite()))
        {
            return Err(SimError::NonFinite {
                t,
                what: "the control law's output".into(),
            });
        }
        let (tau_cmd, rotors_cmd) = if self.compensate {
            let td = self.tau_d_hat(y, &x.omega.into()).unwrap_or_default();
            let tau_cmd = math::sub(&out.tau, &td);
            (tau_cmd, rotors_from(out.f, &tau_cmd, &self.geo))
        } else {
            (out.tau, out.rotors)
        };
        let rotors_cmd = match &self.rotors {
            Some(g) => g.inverse(out.f, &tau_cmd),
            None => rotors_cmd,
        };
        let rotors_target = match self.saturation {
            Some(fm) => rotors_cmd.map(|r| r.clamp(0.0, fm)),
            None => rotors_cmd,
        };
        Ok(Control {
            f_cmd: out.f,
            tau_cmd,
            rotors_cmd,
            rotors_target,
        })
    }

    /// Applied (f, tau, rotor forces).
    fn applied(&self, y: &AugState, c: &Control) -> (f64, Vec3, [f64; 4]) {
        let geo = self.plant_geo.as_ref().unwrap_or(&self.geo);
        let forward = |rot: &[f64; 4]| match &self.rotors {
            Some(g) => g.forward(rot),
            None => allocate(rot, geo),
        };
        if self.motor.is_some() {
            let mut rot = [0.0; 4];
            rot.copy_from_slice(&y[I_ROT..I_ROT + 4]);
            let (f, tau) = forward(&rot);
            (f, tau, rot)
        } else if self.saturation.is_some() || (self.plant_geo.is_some() && self.rotors.is_none()) {
            let (f, tau) = forward(&c.rotors_target);
            (f, tau, c.rotors_target)
        } else {
            (c.f_cmd, c.tau_cmd, c.rotors_cmd)
        }
    }

    fn current_control(&mut self, t: f64, y: &AugState) -> Result<Control, SimError> {
        match self.held {
            Some(c) => Ok(c),
            None => self.control(t, y, false),
        }
    }

    fn rhs(&mut self, t: f64, y: &AugState) -> Result<AugState, SimError> {
        let ctl = self.current_control(t, y)?;
        let (f, tau, _) = self.applied(y, &ctl);
        let fd = self.plant_force(t, y);
        let td = self.sc.disturbance.moment.value(t);
        let dx = plant::rhs(&plant_state(y), f, &tau, &self.plant, &fd, &td);
        let mut dy = [0.0; NAUG];
        dy[..NX].copy_from_slice(&dx);
        if let Some(tm) = self.motor {
            for i in 0..4 {
                dy[I_ROT + i] = (ctl.rotors_target[i] - y[I_ROT + i]) / tm;
            }
        }
        let eta1 = v3(y, x::ETA1);
        let q = quat(y);
        let omega = v3(y, x::OMEGA);
        let law = &self.sc.params;
        let model = DriftModel::of(law);
        let j = law.j().into();
        if let Some(vo) = &self.vel {
            let (de, dxi) = vo.rhs(&eta1, (&v3(y, ETA_HAT), &v3(y, XI)), f, &q, &model);
            dy[ETA_HAT].copy_from_slice(&de);
            dy[XI].copy_from_slice(&dxi);
        }
        if let Some(d) = &self.dist {
            let v = self.controller_velocity(y, &eta1);
            let dxi1 = d.xi1_rhs(&v3(y, XI1), &v, f, &q, &model);
            let dxi2 = d.xi2_rhs(&v3(y, XI2), &omega, &tau, &j);
            dy[XI1].copy_from_slice(&dxi1);
            dy[XI2].copy_from_slice(&dxi2);
        }
        Ok(dy)
    }
}

impl crate::integrate::System<NAUG> for Model<'_> {
    fn eval(&mut self, t: f64, y: &AugState) -> Result<AugState, SimError> {
        self.rhs(t, y)
    }
}

/// Runs a scenario with its own reference.
///
/// # Errors
/// [`SimError::Condition`] if the reference violates (6); [`SimError::LawInit`] if the factory
/// refuses; [`SimError::Law`] (with the time) if the law fails during the run; integrator errors.
pub fn run(
    scenario: &Scenario,
    factory: &dyn LawFactory,
    progress: Option<&mut dyn FnMut(Progress)>,
) -> Result<SimResult, SimError> {
    run_with_reference(scenario, &scenario.reference, factory, progress)
}

/// Runs a scenario with a caller-supplied reference (condition (6) is checked for it).
///
/// # Errors
/// As [`run`].
pub fn run_with_reference(
    scenario: &Scenario,
    reference: &dyn ReferenceTrajectory,
    factory: &dyn LawFactory,
    progress: Option<&mut dyn FnMut(Progress)>,
) -> Result<SimResult, SimError> {
    let p = run_partial(scenario, reference, factory, progress)?;
    match p.error {
        None => Ok(p.result),
        Some(e) => Err(e),
    }
}

/// Runs a scenario and keeps the rows recorded before a failure.
///
/// # Errors
/// Errors that occur before the first row ((6), the factory, the law at `t = 0`) are returned
/// directly; later ones are in [`PartialRun::error`].
pub fn run_partial(
    scenario: &Scenario,
    reference: &dyn ReferenceTrajectory,
    factory: &dyn LawFactory,
    progress: Option<&mut dyn FnMut(Progress)>,
) -> Result<PartialRun, SimError> {
    run_inner(scenario, reference, factory, progress, None)
}

/// As [`run_partial`], but stops after the first output row for which `stop` returns true (the
/// Monte Carlo sweep's convergence test); the run then ends before `duration`.
///
/// # Errors
/// As [`run_partial`].
pub fn run_until(
    scenario: &Scenario,
    reference: &dyn ReferenceTrajectory,
    factory: &dyn LawFactory,
    stop: &mut dyn FnMut(&Row) -> bool,
) -> Result<PartialRun, SimError> {
    run_inner(scenario, reference, factory, None, Some(stop))
}

fn run_inner(
    scenario: &Scenario,
    reference: &dyn ReferenceTrajectory,
    factory: &dyn LawFactory,
    mut progress: Option<&mut dyn FnMut(Progress)>,
    mut stop: Option<&mut dyn FnMut(&Row) -> bool>,
) -> Result<PartialRun, SimError> {
    let sc = scenario;
    // [rejoin]: the reference in force is the user's wrapped with the planner, updated at the
    // output rows (and at t = 0) from the true state.
    let rejoin = match sc.rejoin {
        Some(cfg) => Some(RejoinReference::new(reference, cfg).map_err(SimError::LawInit)?),
        None => None,
    };
    if let Some(rj) = &rejoin {
        rj.update(0.0, &sc.initial);
    }
    let reference: &dyn ReferenceTrajectory = match &rejoin {
        Some(rj) => rj,
        None => reference,
    };
    let rho5 = check_condition_6(reference, sc.params.g(), None)?;
    let ctrl = sc.controller().map_err(SimError::LawInit)?;
    let law = factory.make(&ctrl).map_err(SimError::LawInit)?;
    let diag_ctrl = ctrl.with_precision(Precision::F64);
    let mut diag_law = factory.make(&diag_ctrl).map_err(SimError::LawInit)?;
    let (geo, plant_geo) = (geometry(&sc.params), geometry(&sc.plant));
    let obs: Option<ObserverConfig> = sc.observers;
    let mut notes = sc.notes.clone();
    let deployed = match sc.simulation.control {
        ControlMode::Zoh { period } => {
            let opts = flight_options(sc, period, &mut notes);
            factory
                .deployable(&ctrl, &opts)
                .transpose()
                .map_err(SimError::LawInit)?
        }
        ControlMode::Continuous => None,
    };
    let on_board = deployed.is_some();
    if on_board {
        notes.push("zoh: the deployable controller (quadtrack::flight::FlightController) runs the law, its observers (exact zero-order hold over each period, fed the measurement and the applied command), the rotor clamping and the fallback".into());
    }
    let mut model = Model {
        sc,
        reference,
        law,
        plant: sc.plant,
        geo,
        plant_geo: (plant_geo != geo).then_some(plant_geo),
        rotors: sc.rotors,
        // With the deployable controller its own observers run; the integrated ones do not.
        vel: obs.and_then(|o| o.velocity).filter(|_| !on_board),
        dist: obs.and_then(|o| o.disturbance).filter(|_| !on_board),
        output_feedback: obs.is_some_and(|o| o.output_feedback),
        compensate: obs.is_some_and(|o| o.compensate),
        saturation: sc.realism.f_max,
        motor: sc.realism.motor_time_constant,
        noise: sc.realism.noise.map(|n| (n, Rng(n.seed))),
        quadratic_drag: sc.realism.quadratic_drag,
        held: None,
        law_evals: 0,
        deployed,
        last_sample: None,
        counts: DeployedStats::default(),
    };

    // Initial augmented state.
    let mut y: AugState = [0.0; NAUG];
    y[..NX].copy_from_slice(&sc.initial.to_array());
    let eta1_0 = v3(&y, x::ETA1);
    if let (Some(vo), Some(o)) = (&model.vel, &obs) {
        let eh = o.eta1_hat0.unwrap_or(eta1_0);
        let xi = vo.xi0(&eta1_0, &eh, &o.v1_hat0);
        y[ETA_HAT].copy_from_slice(&eh);
        y[XI].copy_from_slice(&xi);
    }
    if let Some(d) = model.dist {
        let v = model.controller_velocity(&y, &eta1_0);
        y[XI1].copy_from_slice(&d.xi1_0(&v, sc.params.m()));
        let xi2 = d.xi2_0(&v3(&y, x::OMEGA), &sc.params.j().into());
        y[XI2].copy_from_slice(&xi2);
    }

    let method = match sc.simulation.integrator {
        IntegratorConfig::Rk4 { dt } => Method::Rk4 { dt },
        IntegratorConfig::Adaptive {
            rtol,
            atol,
            h0,
            h_max,
        } => Method::Dopri5 {
            rtol,
            atol,
            h0,
            h_max,
        },
    };
    let mut integ = Integrator::new(method);
    let duration = sc.simulation.duration;
    let oi = sc.simulation.output_interval;
    let period = match sc.simulation.control {
        ControlMode::Zoh { period } => Some(period),
        ControlMode::Continuous => None,
    };

    let mut t = 0.0;
    let mut rows: Vec<Row> = Vec::with_capacity((duration / oi).ceil() as usize + 2);

    // t = 0: first sample (zoh), motor initial state, first row. Failures here are returned.
    if period.is_some() {
        model.held = Some(model.control(0.0, &y, true)?);
    }
    if model.motor.is_some() {
        let c = model.current_control(0.0, &y)?;
        y[I_ROT..I_ROT + 4].copy_from_slice(&c.rotors_target);
        notes.push("motor dynamics: rotor forces start at the law's command at t = 0".into());
    }
    let row0 = make_row(&mut model, diag_law.as_mut(), 0.0, &y)?;
    rows.push(row0);
    if let Some(cb) = progress.as_mut() {
        cb(Progress { t: 0.0, duration });
    }

    let out_time = |k: u64| (k as f64 * oi).min(duration);
    let mut k_out: u64 = 1;
    let mut k_s: u64 = 1;
    let mut renorm = |y: &mut AugState| {
        if let Some(q) = quat_normalised(&quat(y)) {
            y[x::Q].copy_from_slice(&q);
        }
    };
    let mut error = None;
    while t < duration {
        let t_out = out_time(k_out);
        let t_s = period.map_or(f64::INFINITY, |p| k_s as f64 * p);
        let mut t_next = t_out.min(t_s).min(duration);
        // Events that differ only by rounding (e.g. 30 * 1e-3 vs 3 * 1e-2) are one event, at the
        // output time.
        let eps = 1e-12 * t_next.abs().max(1.0);
        let output_due = t_out <= t_next + eps;
        let sample_due = t_s <= t_next + eps;
        if output_due {
            t_next = t_out;
        }
        if let Err(e) = integ.advance(&mut model, &mut t, &mut y, t_next, &mut renorm) {
            error = Some(e);
            break;
        }
        if sample_due {
            match model.control(t, &y, true) {
                Ok(c) => model.held = Some(c),
                Err(e) => {
                    error = Some(e);
                    break;
                }
            }
            k_s += 1;
        }
        if output_due {
            match make_row(&mut model, diag_law.as_mut(), t, &y) {
                Ok(r) => rows.push(r),
                Err(e) => {
                    error = Some(e);
                    break;
                }
            }
            k_out += 1;
            if let Some(rj) = &rejoin {
                rj.update(t, &State::from_array(&plant_state(&y)));
            }
            if let Some(cb) = progress.as_mut() {
                cb(Progress { t, duration });
            }
            if let (Some(stop), Some(last)) = (stop.as_mut(), rows.last()) {
                if stop(last) {
                    break;
                }
            }
        }
    }

    let deployed = model.deployed.is_some().then(|| model.counts.clone());
    let mut summary = summarise(
        sc,
        reference,
        &rows,
        rho5,
        integ.stats(),
        model.law_evals,
        notes,
        error.as_ref(),
    );
    summary.deployed = deployed;
    summary.rejoin_plans = rejoin.as_ref().map(|rj| rj.plans());
    Ok(PartialRun {
        result: SimResult { rows, summary },
        error,
    })
}

fn make_row(
    model: &mut Model,
    diag_law: &mut dyn ControlLaw,
    t: f64,
    y: &AugState,
) -> Result<Row, SimError> {
    if !y.iter().all(|v| v.is_finite()) {
        return Err(SimError::NonFinite {
            t,
            what: "the state".into(),
        });
    }
    let ctl = model.current_control(t, y)?;
    let (f, tau, rotors) = model.applied(y, &ctl);
    let xs = State::from_array(&plant_state(y));
    let r = model.reference.sample(t);
    let eta1 = v3(y, x::ETA1);
    let v_ctrl = model.controller_velocity(y, &eta1);
    let (mut f_d_hat, mut tau_d_hat) = (
        model.f_d_hat(y, &v_ctrl),
        model.tau_d_hat(y, &v3(y, x::OMEGA)),
    );
    let obs = model.sc.observers;
    // The deployable controller's estimates at its last sample (the row's time on a zoh grid).
    let deployed_vel = match (&model.deployed, &model.last_sample, obs) {
        (Some(_), Some(smp), Some(o)) => {
            if o.disturbance.is_some() {
                (f_d_hat, tau_d_hat) = (Some(smp.f_d_hat), Some(smp.tau_d_hat));
            }
            (o.output_feedback && o.velocity.is_some()).then_some((smp.eta1_hat, smp.v1))
        }
        _ => None,
    };
    let diag_fd: Vector3<f64> = if model.compensate {
        f_d_hat.unwrap_or_default().into()
    } else {
        Vector3::zeros()
    };
    let diag = diag_law
        .eval(&xs, &r, &diag_fd)
        .map_err(|e| SimError::Law {
            t,
            source: e,
            diagnostic: true,
        })?;
    let psi = math::yaw_of(&quat(y));
    let (eta1_hat, v1_hat) = match &model.vel {
        Some(vo) => {
            let eh = v3(y, ETA_HAT);
            (Some(eh), Some(vo.v1_hat(&eta1, &eh, &v3(y, XI))))
        }
        // The flight controller's estimates at its last sample.
        None => (deployed_vel.map(|v| v.0), deployed_vel.map(|v| v.1)),
    };
    Ok(Row {
        t,
        x: xs,
        r,
        psi,
        e_pos: (xs.eta1 - r.eta1d[0]).into(),
        e_psi: wrap_angle(psi - r.psid[0]),
        diag,
        f,
        tau,
        rotors,
        rotors_cmd: ctl.rotors_cmd,
        f_d: model.sc.disturbance.force.value(t),
        tau_d: model.sc.disturbance.moment.value(t),
        eta1_hat,
        v1_hat,
        f_d_hat,
        tau_d_hat,
    })
}

fn fmin(it: impl Iterator<Item = f64>) -> f64 {
    it.fold(f64::INFINITY, f64::min)
}

fn fmax(it: impl Iterator<Item = f64>) -> f64 {
    it.fold(f64::NEG_INFINITY, f64::max)
}

#[allow(clippy::too_many_arguments)]
fn summarise(
    sc: &Scenario,
    reference: &dyn ReferenceTrajectory,
    rows: &[Row],
    rho5: f64,
    stats: Stats,
    law_evals: u64,
    notes: Vec<String>,
    error: Option<&SimError>,
) -> Summary {
    let last = rows.last();
    let k4 = sc.params.k4();
    let we0 = rows.first().map(|r| r.diag.omega_e).unwrap_or_default();
    let id_err = fmax(rows.iter().map(|r| {
        let pred = [0, 1, 2].map(|i| (-k4[i] * r.t).exp() * we0[i]);
        norm(&math::sub(&r.diag.omega_e, &pred))
    }));
    let we0n = norm(&we0);
    let mut neg_rows = 0;
    let mut neg_time = 0.0;
    for (i, r) in rows.iter().enumerate() {
        if r.rotors_cmd.iter().any(|&f| f < 0.0) {
            neg_rows += 1;
            if let Some(n) = rows.get(i + 1) {
                neg_time += n.t - r.t;
            }
        }
    }
    let obs = sc.observers;
    let observers = obs.map(|_| {
        let vel_err = |r: &Row| r.v1_hat.map(|vh| norm(&math::sub(&r.x.v1.into(), &vh)));
        let fe = |r: &Row| r.f_d_hat.map(|h| norm(&math::sub(&h, &r.f_d)));
        let me = |r: &Row| r.tau_d_hat.map(|h| norm(&math::sub(&h, &r.tau_d)));
        let has_v = rows.first().is_some_and(|r| r.v1_hat.is_some());
        let has_d = rows.first().is_some_and(|r| r.f_d_hat.is_some());
        ObserverStats {
            final_velocity_error: last.and_then(vel_err),
            max_velocity_error: has_v.then(|| fmax(rows.iter().filter_map(vel_err))),
            final_force_error: last.and_then(fe),
            final_moment_error: last.and_then(me),
            max_force_estimate: has_d
                .then(|| fmax(rows.iter().filter_map(|r| r.f_d_hat.map(|h| norm(&h))))),
            max_moment_estimate: has_d
                .then(|| fmax(rows.iter().filter_map(|r| r.tau_d_hat.map(|h| norm(&h))))),
        }
    });
    let plant = &sc.plant;
    let (dt, rtol, atol) = match sc.simulation.integrator {
        IntegratorConfig::Rk4 { dt } => (Some(dt), None, None),
        IntegratorConfig::Adaptive { rtol, atol, .. } => (None, Some(rtol), Some(atol)),
    };
    Summary {
        scenario: sc.name.clone(),
        file: sc.file.clone(),
        reference: reference.name().to_string(),
        variant: sc.simulation.variant.as_str().into(),
        control: sc.simulation.control.name().into(),
        control_period: match sc.simulation.control {
            ControlMode::Zoh { period } => Some(period),
            ControlMode::Continuous => None,
        },
        integrator: sc.simulation.integrator.name().into(),
        dt,
        rtol,
        atol,
        duration: sc.simulation.duration,
        t_final: last.map_or(0.0, |r| r.t),
        output_interval: sc.simulation.output_interval,
        rows: rows.len(),
        final_position_error: last.map_or(f64::NAN, |r| norm(&r.e_pos)),
        final_yaw_error: last.map_or(f64::NAN, |r| r.e_psi.abs()),
        max_position_error: fmax(rows.iter().map(|r| norm(&r.e_pos))),
        min_omega3: fmin(rows.iter().map(|r| r.diag.omega_big[2])),
        min_det_g1: fmin(rows.iter().map(|r| r.diag.det_g1)),
        min_rotor_force: fmin(rows.iter().flat_map(|r| r.rotors_cmd)),
        max_rotor_force: fmax(rows.iter().flat_map(|r| r.rotors_cmd)),
        negative_rotor_rows: neg_rows,
        negative_rotor_time: neg_time,
        omega_e_identity_error: id_err,
        omega_e_identity_error_rel: (we0n > 0.0).then(|| id_err / we0n),
        omega_e0_norm: we0n,
        rho5,
        modes: Modes {
            output_feedback: obs.is_some_and(|o| o.output_feedback),
            disturbance_compensation: obs.is_some_and(|o| o.compensate),
            velocity_observer: obs.is_some_and(|o| o.velocity.is_some()),
            disturbance_observer: obs.is_some_and(|o| o.disturbance.is_some()),
            disturbance: !sc.disturbance.is_zero(),
            plant_mismatch: *plant != sc.params,
            plant_m: plant.m(),
            plant_j: plant.j().into(),
            rotor_saturation: sc.realism.f_max,
            motor_time_constant: sc.realism.motor_time_constant,
            noise: sc.realism.noise,
            f32: sc.realism.f32,
        },
        observers,
        integrator_stats: stats,
        law_evaluations: law_evals,
        deployed: None,
        rejoin_plans: None,
        notes,
        error: error.map(|e| e.to_string()),
    }
}
