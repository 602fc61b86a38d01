//! The seam between the simulator and a control law.
//!
//! The tracking law of the paper is generated elsewhere and plugged in through [`ControlLaw`] and a
//! [`LawFactory`]. This module also has small stand-in laws used by the tests:
//! [`ConstantLaw`] (free fall `f = 0`, or the exact hover feed-forward `f = m g, tau = 0`) and
//! [`PdLaw`], a smooth geometric PD tracking law that is *not* the paper's law.

use crate::math::{self, cross, dot, hadamard, norm, r1, sub, Geometry, Mat3, Vec3};
use crate::plant::{RefSample, State};
use serde::{Deserialize, Serialize};
use std::fmt;

/// What the law reports besides the control: the paper's intermediate quantities, used for the
/// output files and summary statistics.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LawOutput {
    /// Total thrust `f` of (42) (N).
    pub f: f64,
    /// Moment `tau` of (63) (N m), body frame.
    pub tau: Vec3,
    /// Rotor forces `f1..f4` of (66) (N).
    pub rotors: [f64; 4],
    /// `omega_e = omega - alpha_omega` of (48) (rad/s).
    pub omega_e: Vec3,
    /// `Omega` of (39) (N), earth frame.
    pub omega_big: Vec3,
    /// `det G1` of (27).
    pub det_g1: f64,
    /// `z0` of (52).
    pub z0: f64,
    /// `zbar` of (52).
    pub zbar: Vec3,
    /// `eta1e = eta1 - eta1d` of (17) (m).
    pub eta1e: Vec3,
    /// `v1e = v1 - alpha_v1` of (17) (m/s).
    pub v1e: Vec3,
}

/// Why a law evaluation failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawErrorKind {
    /// `Omega_3 <= 0`: (44)-(45) are not defined.
    Omega3NonPositive,
    /// `det G1 <= 0`: (39) is not defined.
    DetG1NonPositive,
    /// An input was NaN or infinite.
    NonFiniteInput,
    /// An output was NaN or infinite.
    NonFiniteOutput,
    /// The configuration is not supported (e.g. the `f32` flag by a law without it).
    Unsupported,
    /// Anything else.
    Other,
}

/// An error from a control law: a kind and a human-readable message.
#[derive(Debug, Clone, PartialEq)]
pub struct LawError {
    /// The kind.
    pub kind: LawErrorKind,
    /// The message.
    pub message: String,
}

impl LawError {
    /// An error of kind [`LawErrorKind::Other`].
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            kind: LawErrorKind::Other,
            message: message.into(),
        }
    }

    /// An error of the given kind.
    pub fn with_kind(kind: LawErrorKind, message: impl Into<String>) -> Self {
        Self {
            kind,
            message: message.into(),
        }
    }
}

impl fmt::Display for LawError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for LawError {}

/// A control law: state, reference sample and disturbance-force estimate in, control out.
///
/// * `x = [eta1, v1, q, omega]` (the *measured* state: with output feedback `v1` is the observer's
///   `v1_hat`, with measurement noise all of it is noisy),
/// * `r = [eta1d, eta1d', eta1d'', eta1d''', eta1d'''', psid, psid', psid'']`,
/// * `f_d_hat`: the estimate of `F_d` (earth frame) from the observer (75) when disturbance
///   compensation is on, zero otherwise.
///
/// The simulator subtracts the moment estimate `tau_d_hat` from `tau` itself (and recomputes the
/// rotor forces with (66)), so the law never sees it.
pub trait ControlLaw {
    /// Evaluates the law.
    ///
    /// # Errors
    /// A [`LawError`] when the law is not defined at the input (`Omega_3 <= 0`, `det G1 <= 0`,
    /// non-finite input); the simulation stops with [`crate::SimError::Law`] stating the time.
    fn eval(&mut self, x: &State, r: &RefSample, f_d_hat: &Vec3) -> Result<LawOutput, LawError>;
}

impl<L: ControlLaw + ?Sized> ControlLaw for Box<L> {
    fn eval(&mut self, x: &State, r: &RefSample, f_d_hat: &Vec3) -> Result<LawOutput, LawError> {
        (**self).eval(x, r, f_d_hat)
    }
}

/// The vehicle parameters as the *controller* knows them (scenario section `[vehicle]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Vehicle {
    /// Mass `m` (kg).
    pub m: f64,
    /// Arm length `L` (m).
    pub l: f64,
    /// Yaw moment coefficient `Ca` (m).
    pub ca: f64,
    /// Gravity `g` (m/s^2).
    pub g: f64,
    /// Diagonal of `J` (kg m^2).
    pub j: Vec3,
}

impl Vehicle {
    /// The rotor geometry used by (3) and (66).
    pub fn geometry(&self) -> Geometry {
        Geometry {
            l: self.l,
            ca: self.ca,
        }
    }
}

/// The gains of Section 4 (diagonal matrices as their diagonals).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gains {
    /// `K1` of (21).
    pub k1: Vec3,
    /// `K2` of (39).
    pub k2: Vec3,
    /// `k3` of (59).
    pub k3: f64,
    /// `K4` of (63).
    pub k4: Vec3,
    /// `gamma` of (37).
    pub gamma: f64,
}

/// Which reading of `alpha_omega'` the law uses (ERRATA item 6): the runtime's [`quadtrack::Variant`].
pub use quadtrack::Variant;

/// Everything a [`LawFactory`] needs to build a law for a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LawConfig {
    /// The controller's vehicle model.
    pub vehicle: Vehicle,
    /// The gains.
    pub gains: Gains,
    /// Exact or literal (paper) variant.
    pub variant: Variant,
    /// Evaluate the law in `f32` (the law side implements it; the simulator stays in `f64`).
    pub f32: bool,
}

/// Builds control laws for a scenario. The driver builds two: one that controls, and one that it
/// evaluates at the true state at output times for the diagnostics columns (with `f32 = false`).
pub trait LawFactory {
    /// Builds a law.
    ///
    /// # Errors
    /// A [`LawError`] when the configuration is not supported.
    fn make(&self, config: &LawConfig) -> Result<Box<dyn ControlLaw>, LawError>;
}

impl<F> LawFactory for F
where
    F: Fn(&LawConfig) -> Result<Box<dyn ControlLaw>, LawError>,
{
    fn make(&self, config: &LawConfig) -> Result<Box<dyn ControlLaw>, LawError> {
        self(config)
    }
}

fn check_finite(x: &State, r: &RefSample, f_d_hat: &Vec3) -> Result<(), LawError> {
    if x.iter()
        .chain(r.iter())
        .chain(f_d_hat.iter())
        .all(|v| v.is_finite())
    {
        Ok(())
    } else {
        Err(LawError::with_kind(
            LawErrorKind::NonFiniteInput,
            "non-finite input",
        ))
    }
}

/// Yaw-only error quaternion `conj(qd) (x) q` with `qd = [cos(psid/2), 0, 0, sin(psid/2)]`,
/// used by the stand-ins to fill `z0`, `zbar`.
fn yaw_error_quat(q: &[f64; 4], psid: f64) -> (f64, Vec3) {
    let (s, c) = (0.5 * psid).sin_cos();
    let z = math::quat_mul(&[c, 0.0, 0.0, -s], q);
    (z[0], [z[1], z[2], z[3]])
}

/// Open-loop constant control: `f`, `tau` fixed. `ConstantLaw::hover(&vehicle)` is the exact hover
/// feed-forward `f = m g, tau = 0`; `ConstantLaw::free_fall(&vehicle)` has `f = 0`.
#[derive(Debug, Clone, Copy)]
pub struct ConstantLaw {
    /// Thrust (N).
    pub f: f64,
    /// Moment (N m).
    pub tau: Vec3,
    /// Geometry for (66).
    pub geometry: Geometry,
}

impl ConstantLaw {
    /// `f = m g`, `tau = 0`.
    pub fn hover(v: &Vehicle) -> Self {
        Self {
            f: v.m * v.g,
            tau: [0.0; 3],
            geometry: v.geometry(),
        }
    }

    /// `f = 0`, `tau = 0`.
    pub fn free_fall(v: &Vehicle) -> Self {
        Self {
            f: 0.0,
            tau: [0.0; 3],
            geometry: v.geometry(),
        }
    }
}

impl ControlLaw for ConstantLaw {
    fn eval(&mut self, x: &State, r: &RefSample, f_d_hat: &Vec3) -> Result<LawOutput, LawError> {
        check_finite(x, r, f_d_hat)?;
        let q = [x[6], x[7], x[8], x[9]];
        let (z0, zbar) = yaw_error_quat(&q, r[15]);
        Ok(LawOutput {
            f: self.f,
            tau: self.tau,
            rotors: math::rotors_from(self.f, &self.tau, &self.geometry),
            omega_e: [x[10], x[11], x[12]],
            omega_big: [0.0, 0.0, self.f],
            det_g1: 1.0,
            z0,
            zbar,
            eta1e: [x[0] - r[0], x[1] - r[1], x[2] - r[2]],
            v1e: [x[3] - r[3], x[4] - r[4], x[5] - r[5]],
        })
    }
}

/// Gains of [`PdLaw`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdGains {
    /// Position gain [1/s^2].
    pub kp: f64,
    /// Velocity gain [1/s].
    pub kd: f64,
    /// Attitude gain [1/s^2] (multiplied by `J`).
    pub kr: f64,
    /// Rate gain [1/s] (multiplied by `J`).
    pub kw: f64,
}

impl Default for PdGains {
    fn default() -> Self {
        Self {
            kp: 1.0,
            kd: 1.6,
            kr: 36.0,
            kw: 12.0,
        }
    }
}

/// A smooth stand-in tracking law (not the paper's): the desired thrust vector
/// `Omega = m (eta1d'' - kp eta1e - kd (v1 - eta1d') + g e3) - f_d_hat`, thrust
/// `f = Omega . R1(q) e3`, desired attitude `Rd = [b1d, b2d, b3d]` with `b3d = Omega / |Omega|`
/// and heading `psid`, and `tau = omega x J omega - J (kr e_R + kw omega)` with
/// `e_R = vee(Rd^T R - R^T Rd) / 2`. It is smooth wherever `Omega != 0`, which is all the tests
/// need (RK4 order, zoh order, observers).
#[derive(Debug, Clone, Copy)]
pub struct PdLaw {
    /// The controller's vehicle model.
    pub vehicle: Vehicle,
    /// The gains.
    pub gains: PdGains,
}

impl PdLaw {
    /// A PD law with default gains.
    pub fn new(vehicle: Vehicle) -> Self {
        Self {
            vehicle,
            gains: PdGains::default(),
        }
    }
}

fn mat_t_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[k][i] * b[k][j]).sum();
        }
    }
    m
}

impl ControlLaw for PdLaw {
    fn eval(&mut self, x: &State, r: &RefSample, f_d_hat: &Vec3) -> Result<LawOutput, LawError> {
        check_finite(x, r, f_d_hat)?;
        let v = &self.vehicle;
        let g = &self.gains;
        let eta1 = [x[0], x[1], x[2]];
        let v1 = [x[3], x[4], x[5]];
        let q = [x[6], x[7], x[8], x[9]];
        let w = [x[10], x[11], x[12]];
        let eta1e = sub(&eta1, &[r[0], r[1], r[2]]);
        let v1e = sub(&v1, &[r[3], r[4], r[5]]);
        let mut omega_big = [0.0; 3];
        for i in 0..3 {
            omega_big[i] = v.m * (r[6 + i] - g.kp * eta1e[i] - g.kd * v1e[i]) - f_d_hat[i];
        }
        omega_big[2] += v.m * v.g;
        let n = norm(&omega_big);
        if n <= 0.0 {
            return Err(LawError::with_kind(
                LawErrorKind::Omega3NonPositive,
                "Omega = 0",
            ));
        }
        let rot = r1(&q);
        let b3 = [rot[0][2], rot[1][2], rot[2][2]];
        let f = dot(&omega_big, &b3);
        let b3d = math::scale(1.0 / n, &omega_big);
        let c = [r[15].cos(), r[15].sin(), 0.0];
        let b2 = cross(&b3d, &c);
        let b2d = math::scale(1.0 / norm(&b2), &b2);
        let b1d = cross(&b2d, &b3d);
        let rd = [
            [b1d[0], b2d[0], b3d[0]],
            [b1d[1], b2d[1], b3d[1]],
            [b1d[2], b2d[2], b3d[2]],
        ];
        let a = mat_t_mul(&rd, &rot); // Rd^T R
        let e_r = [
            0.5 * (a[2][1] - a[1][2]),
            0.5 * (a[0][2] - a[2][0]),
            0.5 * (a[1][0] - a[0][1]),
        ];
        let jw = hadamard(&v.j, &w);
        let gyro = cross(&w, &jw);
        let mut tau = [0.0; 3];
        for i in 0..3 {
            tau[i] = gyro[i] - v.j[i] * (g.kr * e_r[i] + g.kw * w[i]);
        }
        let tr = a[0][0] + a[1][1] + a[2][2];
        let z0 = 0.5 * (1.0 + tr).max(0.0).sqrt();
        let out = LawOutput {
            f,
            tau,
            rotors: math::rotors_from(f, &tau, &v.geometry()),
            omega_e: w,
            omega_big,
            det_g1: 1.0,
            z0,
            zbar: math::scale(0.5, &e_r),
            eta1e,
            v1e,
        };
        if !(out.f.is_finite() && out.tau.iter().all(|t| t.is_finite())) {
            return Err(LawError::with_kind(
                LawErrorKind::NonFiniteOutput,
                "non-finite output",
            ));
        }
        Ok(out)
    }
}

/// A factory for [`PdLaw`] with default gains (ignores the scenario's gains, variant and `f32`).
pub fn pd_factory(config: &LawConfig) -> Result<Box<dyn ControlLaw>, LawError> {
    Ok(Box::new(PdLaw::new(config.vehicle)))
}

/// A factory for the hover feed-forward [`ConstantLaw::hover`].
pub fn hover_factory(config: &LawConfig) -> Result<Box<dyn ControlLaw>, LawError> {
    Ok(Box::new(ConstantLaw::hover(&config.vehicle)))
}
