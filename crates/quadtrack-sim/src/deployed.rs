//! The deployable controller, [`quadtrack::flight::FlightController`], as the simulator runs it in
//! its zero-order-hold mode: what is simulated is what is deployed.
//!
//! At each sample the driver hands it the measurement (noisy when noise is on) and the reference
//! sample; it returns the saturated command it applies until the next sample and the estimates it
//! used. The controller's own observers run inside it: the velocity observer (68) and the
//! disturbance observers (75) with the law's drift model (drag included), propagated by the exact
//! solution over the period with the applied (clamped) command and the measurement held. Rotor
//! saturation is its clamping to [`quadtrack::flight::Options::rotor_limits`], and a failed step
//! gives its fallback command (the run goes on, as the flight computer would).
//!
//! Precision: `realism.f32` runs `FlightController<f32>` (law, observers and saturation in f32).

use crate::math::Vec3;
use quadtrack::flight::{FlightController, Measurement, Options, Real, Status, Step};
use quadtrack::{Controller, Error, Precision, Reference, State};

/// What one sample of the deployable controller did, in f64.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Ok, saturated, or fallback (with the error).
    pub status: Status,
    /// Applied total thrust (N): from the clamped rotor forces through (3).
    pub f: f64,
    /// Applied moment (N m), body frame.
    pub tau: Vec3,
    /// Applied rotor forces (N), within the rotor limits (the fallback's on a failed step).
    pub rotors: [f64; 4],
    /// The law's rotor forces (66) before clamping (equal to `rotors` unless saturated).
    pub rotors_law: [f64; 4],
    /// The velocity the law used: measured `v1`, or `v1_hat` of (68).
    pub v1: Vec3,
    /// `eta1_hat` of (68) at this sample (the measured `eta1` when the observer is off).
    pub eta1_hat: Vec3,
    /// `F_d_hat` of (75) (zero when off).
    pub f_d_hat: Vec3,
    /// `tau_d_hat` of (75) (zero when off).
    pub tau_d_hat: Vec3,
}

// One controller per run, stepped in place: the size difference of the variants costs nothing.
#[allow(clippy::large_enum_variant)]
enum Inner {
    F64(FlightController<f64>),
    F32(FlightController<f32>),
}

/// The deployable controller of a scenario, in the precision of its [`Controller`].
pub struct Deployed {
    inner: Inner,
}

fn cvt<S: Real, const N: usize>(v: &[f64; N]) -> [S; N] {
    v.map(S::cst)
}

fn back<S: Real, const N: usize>(v: &[S; N]) -> [f64; N] {
    v.map(|c| c.to_f64())
}

fn step_in<S: Real>(fc: &mut FlightController<S>, meas: &State, r: &Reference) -> Sample {
    let m = Measurement {
        x: cvt(&meas.to_array()),
    };
    // psid reduced modulo 4 pi in f64 before the rounding (the f32 path's reduction).
    let s: Step<S> = fc.step(&m, &cvt(&quadtrack::wrap_psid(&r.to_array())));
    Sample {
        status: s.status,
        f: s.command.f.to_f64(),
        tau: back(&s.command.tau),
        rotors: back(&s.command.rotors),
        rotors_law: back(&s.law_rotors),
        v1: back(&s.v1),
        eta1_hat: back(&s.eta1_hat),
        f_d_hat: back(&s.f_d_hat),
        tau_d_hat: back(&s.tau_d_hat),
    }
}

impl Deployed {
    /// The flight controller of `ctrl`'s parameters and precision with `options` (whose `variant`
    /// is taken from `ctrl`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::InvalidOption`] from
    /// [`FlightController::new`].
    pub fn new(ctrl: &Controller, options: &Options) -> Result<Self, Error> {
        let opts = Options {
            variant: ctrl.variant(),
            ..*options
        };
        let inner = match ctrl.precision() {
            Precision::F64 => Inner::F64(FlightController::new(ctrl.params(), &opts)?),
            Precision::F32 => Inner::F32(FlightController::new(ctrl.params(), &opts)?),
        };
        Ok(Deployed { inner })
    }

    /// One control period from the measurement `meas` and the reference sample `r` at `t_k`.
    pub fn step(&mut self, meas: &State, r: &Reference) -> Sample {
        match &mut self.inner {
            Inner::F64(fc) => step_in(fc, meas, r),
            Inner::F32(fc) => step_in(fc, meas, r),
        }
    }
}
