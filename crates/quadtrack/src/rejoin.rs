//! The rejoin reference: when the vehicle is far from the user's reference, a smooth reference
//! from the vehicle's current state back onto it, which the law then tracks.
//!
//! The law (17)-(66) bounds its own virtual controls: with v1 at alpha_v1 of (21) a far position
//! error closes at about |K1| sup sigma / Delta(v1) per axis (docs/TUNING.md), whatever the rotor
//! authority. A *reference* may move much faster: the law's tracking result holds for every
//! reference that is four times differentiable with bounded derivatives and satisfies (6),
//! |zd''| < g, and its feedforward eta1d'' enters Omega (39) directly. So instead of handing the law
//! a far error, the planner hands it a reference that starts at the vehicle (zero position and
//! velocity error) and joins the user's reference in finite time.
//!
//! # The plan
//! At a decision instant t0, with the vehicle at eta1, v1, yaw psi and the user's reference
//! sample r(t0), the plan is the user's reference plus an offset that dies out in T seconds:
//!
//! * position: eta1p(t) = eta1d(t) + e(t - t0), e(tau) = e0 h0(tau / T) + T e1 h1(tau / T) for
//!   tau in [0, T], e = 0 after, with e0 = eta1 - eta1d(t0), e1 = v1 - eta1d'(t0);
//! * yaw: psip(t) = psid(t) + y0 g0((t - t0) / T), y0 = wrap(psi - psid(t0)).
//!
//! h0, h1 are the degree-9 Hermite basis on [0, 1]: h0(0) = 1, h1'(0) = 1, every other derivative
//! of order 0..4 zero at 0 and all of order 0..4 zero at 1; g0 is the quintic with g0(0) = 1, g0',
//! g0'' zero at 0 and g0, g0', g0'' zero at 1. So at t0 the plan starts at the vehicle's position
//! and velocity (its acceleration, jerk and snap are the user's), and at t0 + T the position and
//! its four derivatives, and the yaw with yaw' and yaw'', are the user's: the join is C4 (C2 in
//! yaw), the reference the law needs (5). Each derivative is the chain rule:
//! e^(k)(tau) = (e0 h0^(k)(s) + T e1 h1^(k)(s)) / T^k, s = tau / T.
//!
//! # Feasibility
//! |e''| <= |e0| H0_DD / T^2 + |e1| H1_DD / T (the sup of |h0''|, |h1''| on [0, 1]), so the
//! duration T_b = (H1_DD |e1| + sqrt(H1_DD^2 |e1|^2 + 4 accel H0_DD |e0|)) / (2 accel) (not below
//! `min_duration`) keeps |e''| <= accel. That bound adds two peaks at different s, so T is then
//! shortened by bisection on [min_duration, T_b] to the least duration for which |e''| <= accel is
//! certified on a 257-point grid of s with the growth between points bounded by the sup of
//! |h0'''|, |h1'''| (`accel_within`); T_b itself when no shorter one is. Along the plan
//! |eta1p''| <= sup |eta1d''| + accel and |zp''| <= sup |zd''| + accel: [`accel_budget`] gives the
//! largest `accel` that keeps (6) with the user's margin and keeps the feedforward thrust
//! m |eta1p'' + g e3| within the rotors' total force.
//!
//! # Switching (deterministic, with hysteresis)
//! [`Rejoin::update`] is called at decision instants (the flight controller's samples, the
//! simulator's output rows). With d the distance from the vehicle to the reference in force (the
//! plan while one runs, else the user's):
//! * no plan: plan when d > `engage` and at least `hold` seconds passed since the last plan;
//! * a plan runs: replan from the current state when d > `replan` (>= `engage`) and at least `hold`
//!   seconds passed since the last plan (an upset, or a plan the vehicle could not follow);
//! * a plan ends at t0 + T: the reference in force is the user's again, continuously (C4).
//!
//! So there is at most one plan per `hold` seconds, and a new plan after a join needs the error to
//! exceed `engage` again: no chattering between plans. Between plans the reference is smooth and
//! satisfies (6), so the law's guarantee applies to it from each plan's start t0, as from an
//! initial time.
//!
//! # In a flight loop
//! [`RejoinFlight`] is the flight controller with the planner in front: at each sample k (time
//! k h) it decides from the measurement and hands the controller the reference in force. The
//! planner works in f64 whatever the controller's precision; with the velocity observer on, the
//! decision uses the velocity the law used at the previous sample (v1_hat of (68)).

use crate::flight::{FlightController, Measurement, Options, Real, Status, Step};
use crate::layout::{r, x};
use crate::{Error, Params};
use nalgebra::{ComplexField, RealField};

/// h0 of the module docs, coefficients of s^0..s^9.
const H0: [f64; 10] = [1.0, 0.0, 0.0, 0.0, 0.0, -126.0, 420.0, -540.0, 315.0, -70.0];
/// h1 of the module docs, coefficients of s^0..s^9.
const H1: [f64; 10] = [0.0, 1.0, 0.0, 0.0, 0.0, -70.0, 224.0, -280.0, 160.0, -35.0];
/// g0 of the module docs (yaw), coefficients of s^0..s^5.
const G0: [f64; 6] = [1.0, 0.0, 0.0, -10.0, 15.0, -6.0];
/// sup over [0, 1] of |h0''| (9.37197621849..., at a root of h0''', rounded up).
pub const H0_DD: f64 = 9.371_976_22;
/// sup over [0, 1] of |h1''| (6.14540466392..., rounded up).
pub const H1_DD: f64 = 6.145_404_67;

/// The coefficients of the derivatives 0..4 of the polynomial `c`: row k holds c_i i! / (i - k)!
/// (zero for i < k), computed once, at compile time, for the basis below.
const fn deriv_table<const N: usize>(c: &[f64; N]) -> [[f64; N]; 5] {
    let mut t = [[0.0; N]; 5];
    let mut k = 0;
    while k < 5 {
        let mut i = k;
        while i < N {
            let mut f = 1.0;
            let mut j = 0;
            while j < k {
                f *= (i - j) as f64;
                j += 1;
            }
            t[k][i] = c[i] * f;
            i += 1;
        }
        k += 1;
    }
    t
}

/// Value and derivatives 1..4 (in s) at `s` of the polynomial whose [`deriv_table`] is `t`:
/// Horner on each row (a `const fn`, so that [`GRID_DD`] is computed at compile time with the
/// same operations as at run time).
const fn derivs_of<const N: usize>(t: &[[f64; N]; 5], s: f64) -> [f64; 5] {
    let mut out = [0.0; 5];
    let mut k = 0;
    while k < 5 {
        let mut acc = 0.0;
        let mut i = N;
        while i > k {
            i -= 1;
            acc = acc * s + t[k][i];
        }
        out[k] = acc;
        k += 1;
    }
    out
}

/// Value and derivatives 1..4 (in s) of the polynomial with coefficients `c` (ascending) at `s`.
#[cfg(test)]
fn derivs<const N: usize>(c: &[f64; N], s: f64) -> [f64; 5] {
    derivs_of(&deriv_table(c), s)
}

const H0_T: [[f64; 10]; 5] = deriv_table(&H0);
const H1_T: [[f64; 10]; 5] = deriv_table(&H1);
const G0_T: [[f64; 6]; 5] = deriv_table(&G0);

fn norm3(v: &[f64; 3]) -> f64 {
    ComplexField::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
}

/// `x` wrapped to (-pi, pi].
fn wrap(x: f64) -> f64 {
    let tau = 2.0 * core::f64::consts::PI;
    let y = x - tau * ComplexField::round(x / tau);
    if y <= -core::f64::consts::PI {
        y + tau
    } else {
        y
    }
}

/// The rejoin planner's settings (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RejoinConfig {
    /// Plan when the vehicle is further than this from the reference (m), > 0.
    pub engage: f64,
    /// While a plan runs, replan when the vehicle is further than this from the plan (m),
    /// >= `engage`.
    pub replan: f64,
    /// Least time between two plans (s), > 0.
    pub hold: f64,
    /// Bound on the planned offset's acceleration |e''| (m/s^2), > 0 (see [`accel_budget`]).
    pub accel: f64,
    /// Shortest plan (s), > 0.
    pub min_duration: f64,
}

impl RejoinConfig {
    /// The defaults (plan beyond 1 m, replan beyond 2 m, at most one plan per second, plans of
    /// at least 2 s) with the offset acceleration bound `accel` (m/s^2; see [`accel_budget`]).
    pub const fn with_accel(accel: f64) -> Self {
        RejoinConfig {
            engage: 1.0,
            replan: 2.0,
            hold: 1.0,
            accel,
            min_duration: 2.0,
        }
    }

    /// Checks every setting; the error names the first one out of range.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |name: &'static str, value: f64| Error::InvalidOption {
            name,
            index: None,
            value,
        };
        for (name, v) in [
            ("rejoin.engage", self.engage),
            ("rejoin.hold", self.hold),
            ("rejoin.accel", self.accel),
            ("rejoin.min_duration", self.min_duration),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(name, v));
            }
        }
        if !(self.replan.is_finite() && self.replan >= self.engage) {
            return Err(bad("rejoin.replan", self.replan));
        }
        Ok(())
    }
}

/// The largest offset acceleration `accel` that keeps the plan feasible, times `margin` in (0, 1]:
/// min(g - sup |zd''|, 4 f_max / m - g - sup |eta1d''|) (condition (6) along the plan, and the
/// feedforward thrust m |eta1p'' + g e3| <= m (g + |eta1p''|) within the four rotors' total
/// 4 f_max). `sup_acc` is sup |eta1d''| (2-norm) and `sup_zdd` sup |zd''| of the user's reference.
/// Not positive: no feasible plan (the user's reference itself uses the margin up).
pub fn accel_budget(params: &Params, f_max: f64, sup_acc: f64, sup_zdd: f64, margin: f64) -> f64 {
    let g = params.g();
    let c6 = g - sup_zdd;
    let thrust = 4.0 * f_max / params.m() - g - sup_acc;
    margin * c6.min(thrust)
}

/// Points of the grid on which [`accel_within`] samples |e''|.
const GRID: usize = 256;
/// sup over [0, 1] of |h0'''| and |h1'''| (78.75 at s = 0, 39.859... inside; rounded up).
const H0_DDD: f64 = 78.75;
const H1_DDD: f64 = 39.86;

/// Whether |e''(tau)| <= accel on the whole plan of duration `t` with offsets `e0`, `e1`: the
/// largest |e0 h0''(s) + t e1 h1''(s)| / t^2 on GRID + 1 points s = k / GRID, plus what it can
/// grow between them, half a spacing times the bound (|e0| H0_DDD + t |e1| H1_DDD) / t^2 of its
/// derivative in s. A certificate, not an estimate.
///
/// Squared, with the offsets' dot products formed once: |e0 a + t e1 b|^2 = a^2 |e0|^2 +
/// 2 a b t (e0 . e1) + b^2 t^2 |e1|^2 <= ((accel - slack) t^2)^2, plus 8 ulp of the terms' sum for
/// the expansion's rounding, so that the test needs no square root or division per point (on an
/// FPU without double precision each is a software routine: `benches/cortex-m/run`).
fn accel_within(e0: &[f64; 3], e1: &[f64; 3], t: f64, accel: f64) -> bool {
    let (n0, n1) = (norm3(e0), norm3(e1));
    let slack = (n0 * H0_DDD + t * n1 * H1_DDD) / (t * t) * 0.5 / GRID as f64;
    let room = (accel - slack) * t * t;
    if room.is_nan() || room < 0.0 {
        return false;
    }
    let room2 = room * room;
    let (p00, p11) = (n0 * n0, t * t * n1 * n1);
    let p01 = 2.0 * t * (e0[0] * e1[0] + e0[1] * e1[1] + e0[2] * e1[2]);
    GRID_DD.iter().all(|&[a, b]| {
        let (aa, bb) = (a * a * p00, b * b * p11);
        aa + a * b * p01 + bb + 8.0 * f64::EPSILON * (aa + bb) <= room2
    })
}

/// h0''(s) and h1''(s) at the GRID + 1 points s = k / GRID of [`accel_within`], computed once,
/// at compile time (4 KiB of read-only data): a plan's bisection evaluates them for every trial
/// duration, and on an FPU without double precision each evaluation is software arithmetic.
const GRID_DD: [[f64; 2]; GRID + 1] = {
    let mut g = [[0.0; 2]; GRID + 1];
    let mut k = 0;
    while k <= GRID {
        let s = k as f64 / GRID as f64;
        g[k] = [derivs_of(&H0_T, s)[2], derivs_of(&H1_T, s)[2]];
        k += 1;
    }
    g
};

/// One plan: the offset from the user's reference that starts at the vehicle and dies out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// Start (s).
    pub t0: f64,
    /// Duration T (s): the plan joins the user's reference at t0 + T.
    pub duration: f64,
    /// Position offset at t0, eta1 - eta1d(t0) (m).
    pub e0: [f64; 3],
    /// Velocity offset at t0, v1 - eta1d'(t0) (m/s).
    pub e1: [f64; 3],
    /// Yaw offset at t0, wrap(psi - psid(t0)) (rad).
    pub y0: f64,
}

impl Plan {
    /// The plan from the vehicle's position `eta1`, velocity `v1` and yaw `psi` at `t0`, onto the
    /// user's reference sample `user` at t0, with offset acceleration bound `accel` and duration at
    /// least `min_duration` (module docs, "Feasibility").
    pub fn new(
        t0: f64,
        eta1: &[f64; 3],
        v1: &[f64; 3],
        psi: f64,
        user: &[f64; r::SIZE],
        accel: f64,
        min_duration: f64,
    ) -> Plan {
        let e0: [f64; 3] = core::array::from_fn(|i| eta1[i] - user[r::ETA1D][i]);
        let e1: [f64; 3] = core::array::from_fn(|i| v1[i] - user[r::ETA1D_D1][i]);
        let (p, v) = (norm3(&e0), norm3(&e1));
        let t = (H1_DD * v + ComplexField::sqrt(H1_DD * H1_DD * v * v + 4.0 * accel * H0_DD * p))
            / (2.0 * accel);
        let t = t.max(min_duration);
        // The bound above adds the two terms' peaks, which lie at different s and may point
        // apart: a shorter T often keeps |e''| <= accel too. Bisection for the least T in
        // [min_duration, t] that `accel_within` certifies; T = t when none is shorter.
        let (mut lo, mut hi) = (min_duration, t);
        if lo < hi && accel_within(&e0, &e1, lo, accel) {
            hi = lo;
        }
        for _ in 0..40 {
            if hi - lo <= 1e-6 * hi {
                break;
            }
            let mid = 0.5 * (lo + hi);
            if accel_within(&e0, &e1, mid, accel) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Plan {
            t0,
            duration: hi,
            e0,
            e1,
            y0: wrap(psi - user[r::PSID]),
        }
    }

    /// Whether the plan is still in force at `t` (t < t0 + T).
    pub fn active(&self, t: f64) -> bool {
        t < self.t0 + self.duration
    }

    /// The position offset and its derivatives 1..4 at `t`, and the yaw offset with yaw', yaw''
    /// (zero from t0 + T on; at t < t0 the values at t0).
    pub fn offset(&self, t: f64) -> ([[f64; 3]; 5], [f64; 3]) {
        let big_t = self.duration;
        if !self.active(t) {
            return ([[0.0; 3]; 5], [0.0; 3]);
        }
        let s = ((t - self.t0) / big_t).max(0.0);
        let (h0, h1, g0) = (
            derivs_of(&H0_T, s),
            derivs_of(&H1_T, s),
            derivs_of(&G0_T, s),
        );
        let mut e = [[0.0; 3]; 5];
        let mut scale = 1.0;
        for (k, ek) in e.iter_mut().enumerate() {
            for (i, v) in ek.iter_mut().enumerate() {
                *v = (self.e0[i] * h0[k] + big_t * self.e1[i] * h1[k]) * scale;
            }
            scale /= big_t;
        }
        let y = [
            self.y0 * g0[0],
            self.y0 * g0[1] / big_t,
            self.y0 * g0[2] / (big_t * big_t),
        ];
        (e, y)
    }

    /// The planned reference sample at `t`: the user's sample `user` at t plus the offset.
    pub fn apply(&self, t: f64, user: &[f64; r::SIZE]) -> [f64; r::SIZE] {
        let (e, y) = self.offset(t);
        let mut out = *user;
        for (k, range) in [r::ETA1D, r::ETA1D_D1, r::ETA1D_D2, r::ETA1D_D3, r::ETA1D_D4]
            .into_iter()
            .enumerate()
        {
            for (o, de) in out[range].iter_mut().zip(e[k]) {
                *o += de;
            }
        }
        out[r::PSID] += y[0];
        out[r::PSID_D1] += y[1];
        out[r::PSID_D2] += y[2];
        out
    }
}

/// What [`Rejoin::update`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decision {
    /// Nothing changed: the user's reference, or the running plan, stays in force.
    Keep,
    /// A plan was made (none was running).
    Planned,
    /// The running plan was replaced by a new one from the current state.
    Replanned,
    /// The running plan ended: the user's reference is in force again.
    Joined,
}

/// The rejoin supervisor: the switching rule of the module docs around [`Plan`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rejoin {
    config: RejoinConfig,
    plan: Option<Plan>,
    last_plan: f64,
    plans: u32,
}

impl Rejoin {
    /// A supervisor with no plan yet.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] naming the setting out of range ([`RejoinConfig::validate`]).
    pub fn new(config: RejoinConfig) -> Result<Self, Error> {
        config.validate()?;
        let mut rejoin = Rejoin {
            config,
            plan: None,
            last_plan: 0.0,
            plans: 0,
        };
        rejoin.reset();
        Ok(rejoin)
    }

    /// Forgets the plan and the plans made: as new.
    pub fn reset(&mut self) {
        self.plan = None;
        self.last_plan = f64::NEG_INFINITY;
        self.plans = 0;
    }

    /// The settings.
    pub fn config(&self) -> &RejoinConfig {
        &self.config
    }

    /// The plan in force, if any.
    pub fn plan(&self) -> Option<&Plan> {
        self.plan.as_ref()
    }

    /// Plans made so far (replans included).
    pub fn plans(&self) -> u32 {
        self.plans
    }

    /// The reference the law is to track at `t`: the plan applied to the user's sample while it
    /// runs, else the user's sample.
    pub fn reference(&self, t: f64, user: &[f64; r::SIZE]) -> [f64; r::SIZE] {
        match &self.plan {
            Some(p) if p.active(t) => p.apply(t, user),
            _ => *user,
        }
    }

    /// The switching rule at a decision instant `t` (non-decreasing from call to call), with the
    /// vehicle's position, velocity and yaw and the user's reference sample at `t`.
    pub fn update(
        &mut self,
        t: f64,
        eta1: &[f64; 3],
        v1: &[f64; 3],
        psi: f64,
        user: &[f64; r::SIZE],
    ) -> Decision {
        self.update_in_force(t, eta1, v1, psi, user).0
    }

    /// [`Rejoin::update`], and the reference in force at `t` after the decision (what
    /// [`Rejoin::reference`] would give, without evaluating the plan a second time).
    pub fn update_in_force(
        &mut self,
        t: f64,
        eta1: &[f64; 3],
        v1: &[f64; 3],
        psi: f64,
        user: &[f64; r::SIZE],
    ) -> (Decision, [f64; r::SIZE]) {
        let mut decision = Decision::Keep;
        if self.plan.is_some_and(|p| !p.active(t)) {
            self.plan = None;
            decision = Decision::Joined;
        }
        let target = self.reference(t, user);
        let d: [f64; 3] = core::array::from_fn(|i| eta1[i] - target[r::ETA1D][i]);
        let d = norm3(&d);
        let threshold = if self.plan.is_some() {
            self.config.replan
        } else {
            self.config.engage
        };
        if d > threshold && t - self.last_plan >= self.config.hold {
            decision = if self.plan.is_some() {
                Decision::Replanned
            } else {
                Decision::Planned
            };
            self.plan = Some(Plan::new(
                t,
                eta1,
                v1,
                psi,
                user,
                self.config.accel,
                self.config.min_duration,
            ));
            self.last_plan = t;
            self.plans += 1;
            return (decision, self.reference(t, user));
        }
        (decision, target)
    }
}

/// Yaw psi of q (ZYX Euler angles, (4)): atan2(2 (q0 q3 + q1 q2), 1 - 2 (q2^2 + q3^2)).
pub fn yaw_of(q: &[f64; 4]) -> f64 {
    RealField::atan2(
        2.0 * (q[0] * q[3] + q[1] * q[2]),
        1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]),
    )
}

/// [`FlightController`] with the rejoin reference in front (module docs, "In a flight loop"), or
/// alone (no planner): one type for a binding to hold whether or not the option is on.
#[derive(Clone, Debug)]
pub struct RejoinFlight<S: Real> {
    controller: FlightController<S>,
    planner: Option<Rejoin>,
    period: f64,
    samples: u64,
    observed: bool,
    last_v1: Option<[f64; 3]>,
}

impl<S: Real> RejoinFlight<S> {
    /// The controller of `params` and `options` with a planner of `config`; with `None` the
    /// controller alone, whose steps are [`FlightController::step`]'s.
    ///
    /// # Errors
    /// As [`FlightController::new`], and [`Error::InvalidOption`] naming a rejoin setting.
    pub fn new(
        params: &Params,
        options: &Options,
        config: Option<RejoinConfig>,
    ) -> Result<Self, Error> {
        Ok(RejoinFlight {
            controller: FlightController::new(params, options)?,
            planner: config.map(Rejoin::new).transpose()?,
            period: options.period,
            samples: 0,
            observed: options.velocity_observer.is_some(),
            last_v1: None,
        })
    }

    /// One control period at t_k = k h: the planner's decision from the measurement, then
    /// [`FlightController::step`] with the reference in force (the user's sample `user` while no
    /// plan runs). A measurement or sample that is not finite is passed on unplanned: the
    /// controller reports it and falls back.
    pub fn step(&mut self, meas: &Measurement<S>, user: &[S; r::SIZE]) -> Step<S> {
        let Some(planner) = self.planner.as_mut() else {
            return self.controller.step(meas, user);
        };
        let t = self.samples as f64 * self.period;
        self.samples += 1;
        let u: [f64; r::SIZE] = user.map(|v| v.to_f64());
        let xm: [f64; x::SIZE] = meas.x.map(|v| v.to_f64());
        let eta1: [f64; 3] = core::array::from_fn(|i| xm[x::ETA1.start + i]);
        let v1 = match (self.observed, self.last_v1) {
            (false, _) => core::array::from_fn(|i| xm[x::V1.start + i]),
            (true, Some(v)) => v,
            (true, None) => [0.0; 3],
        };
        let q: [f64; 4] = core::array::from_fn(|i| xm[x::Q.start + i]);
        let finite = u
            .iter()
            .chain(&eta1)
            .chain(&v1)
            .chain(&q)
            .all(|v| v.is_finite());
        let out = if finite {
            let (_, planned) = planner.update_in_force(t, &eta1, &v1, yaw_of(&q), &u);
            self.controller.step(meas, &planned.map(S::cst))
        } else {
            self.controller.step(meas, user)
        };
        // A measurement the controller refused reports no velocity (zero): keep the last one.
        if !matches!(
            out.status,
            Status::Fallback(Error::NonFiniteInput { .. } | Error::NonUnitQuaternion { .. })
        ) {
            self.last_v1 = Some(out.v1.map(|v| v.to_f64()));
        }
        out
    }

    /// The planner (its plan, the plans made), if on.
    pub fn planner(&self) -> Option<&Rejoin> {
        self.planner.as_ref()
    }

    /// The plan in force after the last step, if any.
    pub fn plan(&self) -> Option<&Plan> {
        self.planner.as_ref().and_then(Rejoin::plan)
    }

    /// Plans made so far, replans included (0 without the planner).
    pub fn plans(&self) -> u32 {
        self.planner.as_ref().map_or(0, Rejoin::plans)
    }

    /// The flight controller.
    pub fn controller(&self) -> &FlightController<S> {
        &self.controller
    }

    /// The flight controller, e.g. for [`FlightController::refine_last_period`] between steps.
    pub fn controller_mut(&mut self) -> &mut FlightController<S> {
        &mut self.controller
    }

    /// Forgets the observers' state ([`FlightController::reset`]) and the plan, and starts the
    /// clock again at t = 0: the next step is sample 0 of a new run.
    pub fn reset(&mut self) {
        self.controller.reset();
        if let Some(p) = &mut self.planner {
            p.reset();
        }
        self.samples = 0;
        self.last_v1 = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_basis_meets_its_end_conditions_exactly() {
        // Integer coefficients: the end values are exact in f64.
        let (a0, a1) = (derivs(&H0, 0.0), derivs(&H0, 1.0));
        assert_eq!(a0, [1.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(a1, [0.0; 5]);
        let (b0, b1) = (derivs(&H1, 0.0), derivs(&H1, 1.0));
        assert_eq!(b0, [0.0, 1.0, 0.0, 0.0, 0.0]);
        assert_eq!(b1, [0.0; 5]);
        let (c0, c1) = (derivs(&G0, 0.0), derivs(&G0, 1.0));
        assert_eq!(&c0[..3], &[1.0, 0.0, 0.0]);
        assert_eq!(&c1[..3], &[0.0; 3]);
    }

    #[test]
    fn the_second_derivative_bounds_hold_on_a_fine_grid() {
        // 1e5 points; the sup is attained inside, so the sampled max comes within 1e-8 of it.
        let mut m = [0.0f64; 4];
        for k in 0..=100_000 {
            let s = k as f64 / 1e5;
            m[0] = m[0].max(derivs(&H0, s)[2].abs());
            m[1] = m[1].max(derivs(&H1, s)[2].abs());
            m[2] = m[2].max(derivs(&H0, s)[3].abs());
            m[3] = m[3].max(derivs(&H1, s)[3].abs());
        }
        assert!(m[0] <= H0_DD && H0_DD - m[0] < 1e-6, "{}", m[0]);
        assert!(m[1] <= H1_DD && H1_DD - m[1] < 1e-6, "{}", m[1]);
        // h0''' peaks at s = 0 (78.75 exactly); h1''' inside (39.8596 from the sample).
        assert!(m[2] <= H0_DDD && H0_DDD - m[2] < 1e-9, "{}", m[2]);
        assert!(m[3] <= H1_DDD && H1_DDD - m[3] < 1e-3, "{}", m[3]);
    }

    #[test]
    fn the_compile_time_grid_is_the_run_time_evaluation_bit_for_bit() {
        for (k, &[a, b]) in GRID_DD.iter().enumerate() {
            // black_box: evaluated at run time, not folded by the compiler.
            let s = core::hint::black_box(k as f64) / GRID as f64;
            assert_eq!(a.to_bits(), derivs(&H0, s)[2].to_bits(), "h0'' at {k}");
            assert_eq!(b.to_bits(), derivs(&H1, s)[2].to_bits(), "h1'' at {k}");
        }
    }

    #[test]
    fn wrap_maps_into_the_half_open_interval() {
        use core::f64::consts::PI;
        assert_eq!(wrap(PI), PI);
        assert_eq!(wrap(-PI), PI);
        assert!((wrap(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap(0.25 - 4.0 * PI) - 0.25).abs() < 1e-14);
    }
}
