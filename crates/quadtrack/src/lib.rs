//! quadtrack's runtime: a typed API on `nalgebra` over the generated control law.
//!
//! The law is K. D. Do's global tracking controller for a quadrotor (eqs. (17)-(66) of "Global
//! tracking control of quadrotor VTOL aircraft in three-dimensional space"), generated from the CasADi model in `codegen/` into the `quadtrack-generated`
//! crate. This crate validates parameters and gains once ([`Controller::new`]), checks each state
//! and reference ([`Controller::step`]), evaluates the generated `step` of the chosen [`Variant`] in
//! f64 or f32 ([`Precision`]), and returns every intermediate of the law in an [`Output`].
//!
//! Conventions: q = [q0, q1, q2, q3], scalar first, Hamilton product; R1(q) maps body to earth;
//! omega is the body rate, q' = K(q) omega; Euler angles ZYX as in (4).
//!
//! `no_std`: build with `default-features = false, features = ["libm"]`. A step never allocates.
//!
//! ```
//! use quadtrack::{Controller, Params, Reference, State, Variant};
//! use nalgebra::{Vector3, Vector4};
//!
//! let ctrl = Controller::new(Params::paper(), Variant::Exact).unwrap();
//! // Hover at the origin, on the reference: the thrust is m g.
//! let state = State { eta1: Vector3::zeros(), v1: Vector3::zeros(), q: Vector4::new(1.0, 0.0, 0.0, 0.0), omega: Vector3::zeros() };
//! let out = ctrl.step(&state, &Reference::hover(Vector3::zeros(), 0.0), &Vector3::zeros()).unwrap();
//! assert!((out.f - 0.5 * 9.81).abs() < 1e-12);
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod allocation;
pub mod conditions;
mod error;
pub mod flight;
pub mod params;
pub mod plant;
pub mod rejoin;

pub use error::{Error, GeometryProblem};
pub use nalgebra::{Vector3, Vector4};
pub use params::Params;
/// The law's input layout (sizes and named slots), as generated from the model.
pub use quadtrack_generated::layout;

use core::fmt;
use core::str::FromStr;
use quadtrack_generated::layout::{f_d_hat, p, r, x, Slot};
use quadtrack_generated::{exact, paper, Scalar};

/// Largest accepted deviation of |q| from 1 in [`Controller::step`].
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

/// Which alpha_omega' the moment (63) uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum Variant {
    /// Total time derivative along the plant (1): omega_e' = -K4 omega_e exactly (64).
    #[default]
    Exact,
    /// (62)-(63) read literally with the kinematics (55), which miss + S(zbar) chi (ERRATA 6).
    Paper,
}

impl Variant {
    /// `"exact"` or `"paper"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Variant::Exact => "exact",
            Variant::Paper => "paper",
        }
    }
}

impl fmt::Display for Variant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Variant {
    type Err = &'static str;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "exact" => Ok(Variant::Exact),
            "paper" => Ok(Variant::Paper),
            _ => Err("variant must be `exact` or `paper`"),
        }
    }
}

/// Floating-point type the generated law is evaluated in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Precision {
    /// f64 (the reference).
    #[default]
    F64,
    /// f32, as on a flight computer without a double-precision FPU (inputs rounded to f32, results widened).
    F32,
}

/// The state of (1): position, earth-frame velocity, attitude quaternion, body rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// eta1 = [x, y, z] (m), earth frame.
    pub eta1: Vector3<f64>,
    /// v1 = eta1' (m/s), earth frame.
    pub v1: Vector3<f64>,
    /// q = [q0, q1, q2, q3], scalar first; must be a unit quaternion.
    pub q: Vector4<f64>,
    /// omega (rad/s), body frame.
    pub omega: Vector3<f64>,
}

impl State {
    /// The generated law's state vector x = [eta1, v1, q, omega] (slots of `layout::x`).
    pub fn to_array(&self) -> [f64; x::SIZE] {
        let mut a = [0.0; x::SIZE];
        a[x::ETA1].copy_from_slice(self.eta1.as_slice());
        a[x::V1].copy_from_slice(self.v1.as_slice());
        a[x::Q].copy_from_slice(self.q.as_slice());
        a[x::OMEGA].copy_from_slice(self.omega.as_slice());
        a
    }

    /// Inverse of [`State::to_array`].
    pub fn from_array(a: &[f64; x::SIZE]) -> Self {
        State {
            eta1: Vector3::from_column_slice(&a[x::ETA1]),
            v1: Vector3::from_column_slice(&a[x::V1]),
            q: Vector4::from_column_slice(&a[x::Q]),
            omega: Vector3::from_column_slice(&a[x::OMEGA]),
        }
    }
}

/// A reference sample: eta1d and its derivatives 0..4, psid and its derivatives 0..2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// `eta1d[k]` is the k-th time derivative of eta1d (k = 0..4).
    pub eta1d: [Vector3<f64>; 5],
    /// `psid[k]` is the k-th time derivative of psid (k = 0..2).
    pub psid: [f64; 3],
}

impl Reference {
    /// A constant set point.
    pub fn hover(position: Vector3<f64>, yaw: f64) -> Self {
        let z = Vector3::zeros();
        Reference {
            eta1d: [position, z, z, z, z],
            psid: [yaw, 0.0, 0.0],
        }
    }

    /// The slots of `layout::r` holding eta1d and its derivatives 1..4.
    const ETA1D: [core::ops::Range<usize>; 5] =
        [r::ETA1D, r::ETA1D_D1, r::ETA1D_D2, r::ETA1D_D3, r::ETA1D_D4];
    /// The slots of `layout::r` holding psid and its derivatives 1..2.
    const PSID: [usize; 3] = [r::PSID, r::PSID_D1, r::PSID_D2];

    /// The generated law's reference vector r (slots of `layout::r`).
    pub fn to_array(&self) -> [f64; r::SIZE] {
        let mut a = [0.0; r::SIZE];
        for (slot, d) in Self::ETA1D.into_iter().zip(&self.eta1d) {
            a[slot].copy_from_slice(d.as_slice());
        }
        for (i, v) in Self::PSID.into_iter().zip(self.psid) {
            a[i] = v;
        }
        a
    }

    /// Inverse of [`Reference::to_array`].
    pub fn from_array(a: &[f64; r::SIZE]) -> Self {
        Reference {
            eta1d: Self::ETA1D.map(|s| Vector3::from_column_slice(&a[s])),
            psid: Self::PSID.map(|i| a[i]),
        }
    }
}

/// Everything one step of the law computes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// Omega = f R1(alpha_q) e3 (39).
    pub omega_big: Vector3<f64>,
    /// Total thrust f (42).
    pub f: f64,
    /// Virtual roll (44).
    pub alpha_phi: f64,
    /// Virtual pitch (45).
    pub alpha_theta: f64,
    /// Virtual attitude (36).
    pub alpha_q: Vector4<f64>,
    /// chi (50): alpha_q' = K(alpha_q) chi.
    pub chi: Vector3<f64>,
    /// z0 (52).
    pub z0: f64,
    /// zbar (52).
    pub zbar: Vector3<f64>,
    /// Virtual angular velocity (59).
    pub alpha_omega: Vector3<f64>,
    /// alpha_omega' (exact or as in (62), per [`Variant`]).
    pub alpha_omega_dot: Vector3<f64>,
    /// omega_e = omega - alpha_omega (48).
    pub omega_e: Vector3<f64>,
    /// Body moment tau (63).
    pub tau: Vector3<f64>,
    /// Rotor forces f1..f4 (66).
    pub rotors: Vector4<f64>,
    /// eta1e = eta1 - eta1d (17).
    pub eta1e: Vector3<f64>,
    /// v1e = v1 - alpha_v1 (17).
    pub v1e: Vector3<f64>,
    /// alpha_v1 (21).
    pub alpha_v1: Vector3<f64>,
    /// Delta(v1) (22).
    pub delta: f64,
    /// det G1 (27).
    pub det_g1: f64,
}

/// The control law with validated parameters and gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller {
    params: Params,
    variant: Variant,
    precision: Precision,
    q_tol: f64,
}

impl Controller {
    /// Validates `params` (every entry finite and within its slot's range, e.g. masses, inertia
    /// and gains > 0) and builds the controller.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first bad entry.
    pub fn new(params: Params, variant: Variant) -> Result<Self, Error> {
        params.validate()?;
        Ok(Controller {
            params,
            variant,
            precision: Precision::F64,
            q_tol: QUATERNION_NORM_TOLERANCE,
        })
    }

    /// The same controller evaluated in another precision.
    pub fn with_precision(mut self, precision: Precision) -> Self {
        self.precision = precision;
        self
    }

    /// The same controller accepting |q| within `tol` of 1 (default [`QUATERNION_NORM_TOLERANCE`]).
    ///
    /// A simulator evaluating the law at the intermediate stages of a Runge-Kutta step sees q slightly
    /// off the unit sphere (the stages are not renormalised); the law is defined there too, and the
    /// plant uses the same R1(q), so a looser tolerance keeps the closed loop consistent.
    pub fn with_quaternion_tolerance(mut self, tol: f64) -> Self {
        self.q_tol = tol;
        self
    }

    /// The parameters and gains.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The variant.
    pub fn variant(&self) -> Variant {
        self.variant
    }

    /// The precision.
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// The generated law's parameter vector p.
    pub fn param_array(&self) -> &[f64; p::SIZE] {
        self.params.as_array()
    }

    /// One evaluation of the law: f (42), tau (63), the rotor forces (66) and every intermediate.
    ///
    /// `f_d_hat` is a disturbance-force estimate (earth frame), zero when unused.
    ///
    /// # Errors
    /// [`Error::NonFiniteInput`], [`Error::NonUnitQuaternion`], [`Error::OmegaThreeNotPositive`],
    /// [`Error::DetG1NotPositive`], [`Error::NonFiniteResult`].
    pub fn step(
        &self,
        state: &State,
        reference: &Reference,
        f_d_hat: &Vector3<f64>,
    ) -> Result<Output, Error> {
        self.step_array(
            &state.to_array(),
            &reference.to_array(),
            &[f_d_hat[0], f_d_hat[1], f_d_hat[2]],
        )
    }

    /// [`Controller::step`] on the generated law's raw vectors x, r and F_d_hat (sizes and slots
    /// of [`layout`]).
    ///
    /// # Errors
    /// As [`Controller::step`].
    pub fn step_array(
        &self,
        xa: &[f64; x::SIZE],
        ra: &[f64; r::SIZE],
        f_d_hat: &[f64; f_d_hat::SIZE],
    ) -> Result<Output, Error> {
        self.evaluate(xa, ra, f_d_hat).map(|(out, _)| out)
    }

    /// [`Controller::step_array`] with every output flattened in the generated step's order
    /// ([`OUTPUT_NAMES`], [`OUTPUT_SIZES`]): for bindings that hand the outputs on by name.
    ///
    /// # Errors
    /// As [`Controller::step`].
    pub fn step_flat(
        &self,
        xa: &[f64; x::SIZE],
        ra: &[f64; r::SIZE],
        f_d_hat: &[f64; f_d_hat::SIZE],
    ) -> Result<[f64; N_OUTPUTS], Error> {
        self.evaluate(xa, ra, f_d_hat).map(|(_, flat)| flat)
    }

    /// The checks and the evaluation of [`Controller::step_array`], with the outputs both typed
    /// and flat (each caller keeps one; the other is dead code once inlined).
    #[inline(always)]
    fn evaluate(
        &self,
        xa: &[f64; x::SIZE],
        ra: &[f64; r::SIZE],
        f_d_hat: &[f64; f_d_hat::SIZE],
    ) -> Result<(Output, [f64; N_OUTPUTS]), Error> {
        check_finite(xa, &x::SLOTS)?;
        check_finite(ra, &r::SLOTS)?;
        check_finite(f_d_hat, &f_d_hat::SLOTS)?;
        let norm = xa[x::Q].iter().map(|c| c * c).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > self.q_tol {
            return Err(Error::NonUnitQuaternion { norm });
        }
        let p = self.params.as_array();
        let (out, flat, non_finite) = match self.precision {
            Precision::F64 => eval::<f64>(self.variant, xa, ra, p, f_d_hat, |v| v),
            Precision::F32 => {
                let ra = &wrap_psid(ra);
                eval::<f32>(self.variant, xa, ra, p, f_d_hat, f64::from)
            }
        };
        if out.det_g1.is_nan() || out.det_g1 <= 0.0 {
            return Err(Error::DetG1NotPositive { det_g1: out.det_g1 });
        }
        if out.omega_big[2].is_nan() || out.omega_big[2] <= 0.0 {
            return Err(Error::OmegaThreeNotPositive {
                omega3: out.omega_big[2],
            });
        }
        match non_finite {
            Some(quantity) => Err(Error::NonFiniteResult { quantity }),
            None => Ok((out, flat)),
        }
    }
}

/// The `N` entries of `v` in `range` (one of the layout's slots, of size `N`), as an array.
#[inline(always)]
pub(crate) fn slot<S: Copy, const N: usize>(v: &[S], range: core::ops::Range<usize>) -> [S; N] {
    debug_assert_eq!(range.len(), N);
    core::array::from_fn(|i| v[range.start + i])
}

/// The first non-finite entry of `v` (one of the law's input vectors, e.g. `layout::x`), named by
/// its slot (`quantity`) and index within the slot; in `v`'s own precision (a slot that `v` is
/// too short for is not looked at: no panic).
///
/// # Errors
/// [`Error::NonFiniteInput`].
pub fn check_finite<S: flight::Real>(v: &[S], slots: &'static [Slot]) -> Result<(), Error> {
    for s in slots {
        let entries = v.get(s.range()).unwrap_or_default();
        if let Some(index) = entries.iter().position(|c| !c.finite()) {
            return Err(Error::NonFiniteInput {
                quantity: s.name,
                index,
            });
        }
    }
    Ok(())
}

/// The first non-finite output of the generated `step`, by its export name (`exact::step` and
/// `paper::step` have the same outputs).
fn first_non_finite(flat: &[f64; exact::step::N_FLAT_OUTPUTS]) -> Option<&'static str> {
    let mut start = 0;
    for (name, size) in exact::step::OUTPUT_NAMES
        .iter()
        .zip(exact::step::OUTPUT_SIZES)
    {
        if flat[start..start + size].iter().any(|v| !v.is_finite()) {
            return Some(name);
        }
        start += size;
    }
    None
}

/// `r` with psid (slot `psid` of `layout::r`) wrapped into [-2 pi, 2 pi], for the f32 evaluation: f32 sine and cosine
/// are accurate for bounded arguments (quadtrack-scalar's `f32math`), and the law depends on psid
/// only through sin and cos of psid and psid/2 (the sin_cos calls of the generated code), which
/// are 4 pi periodic, so no output changes (not even the sign of alpha_q: ERRATA 11 is not needed).
/// The subtraction is done in f64, before the rounding to f32.
pub fn wrap_psid(ra: &[f64; r::SIZE]) -> [f64; r::SIZE] {
    const FOUR_PI: f64 = 4.0 * core::f64::consts::PI;
    let mut w = *ra;
    let psid = ra[r::PSID];
    let k = (psid / FOUR_PI) as i64 as f64; // truncation: |psid - k 4 pi| < 4 pi
    let v = psid - k * FOUR_PI;
    w[r::PSID] = if v > 2.0 * core::f64::consts::PI {
        v - FOUR_PI
    } else if v < -2.0 * core::f64::consts::PI {
        v + FOUR_PI
    } else {
        v
    };
    w
}

/// The generated law's inputs in the evaluation precision (`Scalar::cst` rounds to f32 for f32).
fn conv<S: Scalar, const N: usize>(a: &[f64; N]) -> [S; N] {
    a.map(S::cst)
}

/// Names of the law's outputs, in the order of [`Controller::step_flat`] (the generated `step`'s;
/// `exact` and `paper` have the same outputs).
pub const OUTPUT_NAMES: [&str; exact::step::OUTPUT_NAMES.len()] = exact::step::OUTPUT_NAMES;
/// Number of entries of each of [`OUTPUT_NAMES`].
pub const OUTPUT_SIZES: [usize; exact::step::OUTPUT_NAMES.len()] = exact::step::OUTPUT_SIZES;
/// Number of entries of [`Controller::step_flat`]'s result.
pub const N_OUTPUTS: usize = exact::step::N_FLAT_OUTPUTS;

fn eval<S: Scalar>(
    variant: Variant,
    x: &[f64; x::SIZE],
    r: &[f64; r::SIZE],
    p: &[f64; p::SIZE],
    fd: &[f64; f_d_hat::SIZE],
    back: impl Fn(S) -> f64 + Copy,
) -> (Output, [f64; N_OUTPUTS], Option<&'static str>) {
    let (x, r, p, fd) = (
        conv::<S, _>(x),
        conv::<S, _>(r),
        conv::<S, _>(p),
        conv::<S, _>(fd),
    );
    macro_rules! out {
        ($o:expr) => {{
            let o = $o;
            let flat = o.to_flat().map(back);
            let non_finite = first_non_finite(&flat);
            let v3 = |a: [S; 3]| Vector3::new(back(a[0]), back(a[1]), back(a[2]));
            let v4 = |a: [S; 4]| Vector4::new(back(a[0]), back(a[1]), back(a[2]), back(a[3]));
            let out = Output {
                omega_big: v3(o.omega),
                f: back(o.f),
                alpha_phi: back(o.alpha_phi),
                alpha_theta: back(o.alpha_theta),
                alpha_q: v4(o.alpha_q),
                chi: v3(o.chi),
                z0: back(o.z0),
                zbar: v3(o.zbar),
                alpha_omega: v3(o.alpha_omega),
                alpha_omega_dot: v3(o.alpha_omega_dot),
                omega_e: v3(o.omega_e),
                tau: v3(o.tau),
                rotors: v4(o.rotors),
                eta1e: v3(o.eta1e),
                v1e: v3(o.v1e),
                alpha_v1: v3(o.alpha_v1),
                delta: back(o.delta),
                det_g1: back(o.det_g1),
            };
            (out, flat, non_finite)
        }};
    }
    match variant {
        Variant::Exact => out!(exact::step(&x, &r, &p, &fd)),
        Variant::Paper => out!(paper::step(&x, &r, &p, &fd)),
    }
}
