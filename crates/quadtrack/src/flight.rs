//! The deployable controller: the law with the observers of Section 5, stateful, sampled at a fixed
//! control period, never panicking.
//!
//! [`FlightController`] runs once per control period `h`, at the sample `t_k`:
//!
//! 1. forms the law's state: the measurement itself (read in place, no copy) in state feedback, or,
//!    with the velocity observer (68) on, the measurement with `v1` replaced by
//!    `v1_hat = xi + K01 (eta1 - eta1_hat)` (ERRATA 3: its second line is algebraic);
//! 2. checks that state and the reference (finite, |q| within
//!    [`crate::QUATERNION_NORM_TOLERANCE`] of 1);
//! 3. forms `F_d_hat = xi1 + m Kd1 v1`, `tau_d_hat = xi2 + Kd2 J omega` of the disturbance
//!    observers (75) (ERRATA 4) when they are on, and evaluates the generated law (`exact` or
//!    `paper` `step`) at that state and, when compensation is on, that `F_d_hat` (certainty
//!    equivalence in (39));
//! 4. allocates and saturates: the rotor forces of the law's thrust and moment are those of (66)
//!    for the paper's '+' layout (the default), or of the vehicle's own
//!    [`RotorGeometry`](crate::allocation::RotorGeometry) ([`Options::geometry`]: (66)
//!    generalised); each is clamped to `[rotor_min, rotor_max]` and the *applied* thrust and
//!    moment are those of the clamped forces through (3) (generalised likewise);
//! 5. propagates the observers over `[t_k, t_k + h]` with the applied thrust and moment and the
//!    measurement held (zero-order hold), by the exact solution of their linear dynamics (a 2x2
//!    matrix exponential per axis for (68), a scalar exponential per axis for (75)), so the only
//!    discretisation error is the hold itself.
//!
//! The observers' drift is the law's model of the vehicle, linear drag included:
//! `v1' = -g e3 + (f R1(q) e3 - D v1) / m` (the disturbance observer then estimates only what this
//! model does not explain). When a step fails (bad measurement, a state where the law is undefined,
//! a non-finite result) it returns the error with the caller's [`Fallback`] command, feeds that
//! command to the observers (when the measurement is usable) and stays usable: the next good
//! measurement is controlled as usual.
//!
//! Generic over [`Real`] (`f32` or `f64`): the law, the observers and the saturation run in that
//! precision. No allocation, no panic, `no_std`.
//!
//! ```
//! use quadtrack::flight::{FlightController, Measurement, Options, Status};
//! use quadtrack::{layout, Params};
//!
//! let mut opts = Options::new(1e-3); // 1 kHz
//! opts.disturbance_observer = Some(([5.0; 3], [20.0; 3])); // Kd1, Kd2 of (75)
//! opts.compensate_force = true;
//! opts.rotor_limits = (0.0, 3.0); // N
//! let mut fc = FlightController::<f32>::new(&Params::paper(), &opts).unwrap();
//! // Hovering at the origin on a set point: every rotor carries m g / 4.
//! let m = Measurement::new([0.0; 3], [0.0; 3], [1.0, 0.0, 0.0, 0.0], [0.0; 3]);
//! let r = [0.0_f32; layout::r::SIZE];
//! let out = fc.step(&m, &r);
//! assert_eq!(out.status, Status::Ok);
//! assert!(out.command.rotors.iter().all(|f| (f - 0.5 * 9.81 / 4.0).abs() < 1e-6));
//! ```

use quadtrack_generated::layout::{f_d_hat, p, r, x, Slot};
use quadtrack_generated::{exact, paper, Scalar};

use crate::allocation::{mat_vec, RotorGeometry};
use crate::{check_finite, slot, Error, Params, Variant, QUATERNION_NORM_TOLERANCE};

/// The floating-point types the flight controller runs in.
pub trait Real: Scalar + PartialOrd {
    /// The value as f64 (for error reports).
    fn to_f64(self) -> f64;
    /// Neither infinite nor NaN, in the type's own arithmetic (no f64 on an f32-only FPU).
    fn finite(self) -> bool;
    /// The law's state: the measurement `m` with its v1 slot replaced by `v1` (entry by entry;
    /// f64 on x86-64 in vector stores, see [`StateBuf`]).
    #[inline(always)]
    fn law_state(m: &[Self; x::SIZE], v1: &[Self; 3]) -> [Self; x::SIZE] {
        core::array::from_fn(|i| entry_with_v1(m, v1, i))
    }
}

/// Entry `i` of the law's state: `m`'s, with the v1 slot taken from `v1`.
#[inline(always)]
fn entry_with_v1<S: Copy>(m: &[S; x::SIZE], v1: &[S; 3], i: usize) -> S {
    if x::V1.contains(&i) {
        v1[i - x::V1.start]
    } else {
        m[i]
    }
}

/// The law's state where the controller builds it (velocity observer on), aligned for the
/// vector stores of [`Real::law_state`] on x86-64.
///
/// Why vector stores: the generated law reads its state with loads as wide as the vector unit
/// (32 bytes with AVX: entries 0..4 in one load). An out-of-order core forwards a store to a
/// later load only when the store holds the whole load; written entry by entry (or by the
/// compiler's mix of 8- and 16-byte stores), the law's first loads must wait until the stores
/// reach the cache. Written in stores of the same width and alignment as those loads, they are
/// forwarded. Measured (BENCHMARKS.md, "The flight controller's overhead"): with both observers on,
/// criterion's median 182-190 ns against 168-173 ns.
#[derive(Clone, Copy)]
#[cfg_attr(target_arch = "x86_64", repr(C, align(32)))]
struct StateBuf<S>([S; x::SIZE]);

impl Real for f64 {
    fn to_f64(self) -> f64 {
        self
    }
    fn finite(self) -> bool {
        self.is_finite()
    }
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    #[inline(always)]
    fn law_state(m: &[f64; x::SIZE], v1: &[f64; 3]) -> [f64; x::SIZE] {
        let e = |i: usize| entry_with_v1(m, v1, i);
        let mut out = StateBuf([0.0; x::SIZE]);
        let dst = &mut out.0;
        #[cfg(target_feature = "avx")]
        const W: usize = 4;
        #[cfg(not(target_feature = "avx"))]
        const W: usize = 2;
        let mut chunks = dst.chunks_exact_mut(W);
        for (k, c) in (&mut chunks).enumerate() {
            let i = W * k;
            #[cfg(target_feature = "avx")]
            if let Ok(c) = <&mut [f64; 4]>::try_from(c) {
                let v = safe_arch::set_m256d(e(i + 3), e(i + 2), e(i + 1), e(i));
                safe_arch::store_unaligned_m256d(c, v);
            }
            #[cfg(not(target_feature = "avx"))]
            if let Ok(c) = <&mut [f64; 2]>::try_from(c) {
                safe_arch::store_unaligned_m128d(c, safe_arch::set_m128d(e(i + 1), e(i)));
            }
        }
        let rest = chunks.into_remainder();
        let start = x::SIZE - rest.len();
        for (k, d) in rest.iter_mut().enumerate() {
            *d = e(start + k);
        }
        out.0
    }
}

impl Real for f32 {
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn finite(self) -> bool {
        self.is_finite()
    }
}

/// What to command when a step fails.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Fallback {
    /// The last applied command (level hover before the first good step).
    #[default]
    HoldLast,
    /// Level hover: f = m g, tau = 0, every rotor m g / 4.
    LevelHover,
}

/// Configuration of a [`FlightController`] (f64; converted once at construction).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Control period h (s), > 0.
    pub period: f64,
    /// Which alpha_omega' the moment (63) uses.
    pub variant: Variant,
    /// Gains `(K01, K02)` (diagonals, > 0) of the velocity observer (68): output feedback, v1 from
    /// the observer. `None`: v1 is measured.
    pub velocity_observer: Option<([f64; 3], [f64; 3])>,
    /// Gains `(Kd1, Kd2)` (diagonals, > 0) of the disturbance observers (75). `None`: off.
    pub disturbance_observer: Option<([f64; 3], [f64; 3])>,
    /// Feed `F_d_hat` of (75) to the law ((39), certainty equivalence).
    pub compensate_force: bool,
    /// Subtract `tau_d_hat` of (75) from the law's moment (63) before the allocation (66)
    /// (certainty equivalence in omega' of (71)).
    pub compensate_moment: bool,
    /// v1_hat of (68) at the first good sample (m/s); `None`: zero.
    pub initial_velocity_estimate: Option<[f64; 3]>,
    /// Lowest and highest rotor force (N): rotor commands are clamped to `[min, max]`.
    pub rotor_limits: (f64, f64),
    /// What to command when a step fails.
    pub fallback: Fallback,
    /// The vehicle's rotor geometry: the allocation of the law's thrust (42) and moment (63) to
    /// rotor forces ((66) generalised), the saturation and the applied thrust and moment of the
    /// clamped forces ((3) generalised). `None`, or the paper's '+'
    /// ([`RotorGeometry::plus`]) with the parameters' L and Ca: the law's own (66) and (3).
    pub geometry: Option<RotorGeometry>,
}

impl Options {
    /// State feedback at `period`, no observers, rotor forces in `[0, inf)`, holding the last
    /// command on failure.
    pub fn new(period: f64) -> Self {
        Options {
            period,
            variant: Variant::Exact,
            velocity_observer: None,
            disturbance_observer: None,
            compensate_force: false,
            compensate_moment: false,
            initial_velocity_estimate: None,
            rotor_limits: (0.0, f64::INFINITY),
            fallback: Fallback::HoldLast,
            geometry: None,
        }
    }
}

/// One measurement at a sample: the vehicle's state in the law's own layout, `layout::x`.
///
/// In state feedback the law reads it in place: the controller adds no copy of the state to the
/// step (see BENCHMARKS.md, "The flight controller's overhead"). A slot added to the law's state reaches
/// it without a hand edit; [`Measurement::new`] and the accessors name today's slots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement<S> {
    /// The state, slot by slot as `layout::x` names them: `x[x::ETA1]` the position eta1 (m,
    /// earth frame), `x[x::V1]` the velocity v1 (m/s, earth frame; not read when the velocity
    /// observer is on), `x[x::Q]` the attitude quaternion (scalar first), `x[x::OMEGA]` the body
    /// rate omega (rad/s).
    pub x: [S; x::SIZE],
}

impl<S: Real> Measurement<S> {
    /// The measurement of position `eta1`, velocity `v1`, quaternion `q` and body rate `omega`.
    pub fn new(eta1: [S; 3], v1: [S; 3], q: [S; 4], omega: [S; 3]) -> Self {
        let mut x = [S::cst(0.0); x::SIZE];
        x[x::ETA1].copy_from_slice(&eta1);
        x[x::V1].copy_from_slice(&v1);
        x[x::Q].copy_from_slice(&q);
        x[x::OMEGA].copy_from_slice(&omega);
        Measurement { x }
    }
    /// Position eta1 (m).
    pub fn eta1(&self) -> [S; 3] {
        slot(&self.x, x::ETA1)
    }
    /// Velocity v1 (m/s).
    pub fn v1(&self) -> [S; 3] {
        slot(&self.x, x::V1)
    }
    /// Attitude quaternion, scalar first.
    pub fn q(&self) -> [S; 4] {
        slot(&self.x, x::Q)
    }
    /// Body rate omega (rad/s).
    pub fn omega(&self) -> [S; 3] {
        slot(&self.x, x::OMEGA)
    }
}

/// The command of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command<S> {
    /// Applied total thrust (N), after saturation.
    pub f: S,
    /// Applied body moment (N m), after saturation.
    pub tau: [S; 3],
    /// Applied rotor forces (N), within the limits.
    pub rotors: [S; 4],
}

/// What a step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// The law's command, within the rotor limits.
    Ok,
    /// The law's command with at least one rotor force clamped.
    Saturated,
    /// The step failed; the command is the fallback.
    Fallback(Error),
}

/// The result of one step: status, the command to apply, and the estimates used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step<S> {
    /// What happened.
    pub status: Status,
    /// The command to apply until the next step.
    pub command: Command<S>,
    /// The law's rotor forces (66) (or those of [`Options::geometry`]) before clamping (moment
    /// compensation included); the fallback's on a failed step.
    pub law_rotors: [S; 4],
    /// The velocity the law used (measured or v1_hat of (68)).
    pub v1: [S; 3],
    /// eta1_hat of (68) at this sample (the measured eta1 when the velocity observer is off).
    pub eta1_hat: [S; 3],
    /// F_d_hat of (75) (zero when off).
    pub f_d_hat: [S; 3],
    /// tau_d_hat of (75) (zero when off).
    pub tau_d_hat: [S; 3],
}

/// Observer gains and model in the controller's precision.
#[derive(Clone, Copy, Debug)]
struct Model<S> {
    m: S,
    g: S,
    j: [S; 3],
    d: [S; 3],
    l: S,
    ca: S,
}

/// The allocation of the law's thrust and moment to rotor forces, in the controller's precision.
#[derive(Clone, Copy, Debug)]
enum Allocation<S> {
    /// The paper's '+' of the parameters L and Ca: the law's own (66), and (3).
    Paper,
    /// Another [`RotorGeometry`]: its forward map ((3) generalised) and inverse ((66)
    /// generalised).
    Geometry {
        forward: [[S; 4]; 4],
        inverse: [[S; 4]; 4],
    },
}

/// The velocity observer (68) with its zero-order-hold transition over one period per axis,
/// computed once (it depends on the gains, D/m and h only).
#[derive(Clone, Copy, Debug)]
struct VelocityZoh<S> {
    k01: [S; 3],
    /// One period per axis (see [`AxisZoh`]).
    axis: [AxisZoh<S>; 3],
}

/// The disturbance observers (75) over one period, computed once: `xi(h) = e xi(0) - (1 - e) u`
/// with the decays `e = e^{-Kd h}` and the input `u` held.
#[derive(Clone, Copy, Debug)]
struct DisturbanceZoh<S> {
    /// m Kd1 (F_d_hat = xi1 + m Kd1 v1) and Kd2 J (tau_d_hat = xi2 + Kd2 J omega).
    mk1: [S; 3],
    kj2: [S; 3],
    /// m Kd1 - D: u1 = f R1(q) e3 - m g e3 + (m Kd1 - D) v1.
    kv: [S; 3],
    e1: [S; 3],
    e2: [S; 3],
    /// 1 - e1, 1 - e2.
    g1: [S; 3],
    g2: [S; 3],
    /// 1 - (1 - e) / (Kd h) for Kd1 and Kd2: the response of `xi1`, `xi2` over one period to an
    /// input ramping from 0 to -1 (the first-order hold of `refine_last_period`).
    ramp1: [S; 3],
    ramp2: [S; 3],
}

/// One axis of the velocity observer (68) over one period `h`, with the input `a = fb / m - g_i`
/// (`fb = f (R1(q) e3)_i`) and the measurement `y` held: `z(h) = E z(0) + P fb + W y + Z` (fields `e`, `thrust`, `meas`, `gravity`) (see
/// [`velocity_axis_zoh`] for the derivation), all four computed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisZoh<S> {
    /// E = e^{A h}.
    pub e: [[S; 2]; 2],
    /// (I - E) [1, K01] / (K02 m).
    pub thrust: [S; 2],
    /// (I - E) [1, 0].
    pub meas: [S; 2],
    /// -(I - E) [1, K01] g_i / K02 (g_i = g on the vertical axis, else 0; added only where
    /// [`AxisZoh::apply`] is told the axis is vertical).
    pub gravity: [S; 2],
}

impl<S: Real> AxisZoh<S> {
    /// The transition of one axis: gains `k01`, `k02` (> 0), drag `c = d_i / m`, mass `m`,
    /// gravity `g_i` along this axis, period `h`.
    pub fn new(k01: S, k02: S, c: S, m: S, g_i: S, h: S) -> Self {
        let e = velocity_axis_transition(k01, k02, c, h);
        let one = S::cst(1.0);
        // G = I - E.
        let g = [[one - e[0][0], -e[0][1]], [-e[1][0], one - e[1][1]]];
        // G [1, K01] / K02: the response to a unit acceleration.
        let u = [
            (g[0][0] + g[0][1] * k01) / k02,
            (g[1][0] + g[1][1] * k01) / k02,
        ];
        AxisZoh {
            e,
            thrust: [u[0] / m, u[1] / m],
            meas: [g[0][0], g[1][0]],
            gravity: [-(u[0] * g_i), -(u[1] * g_i)],
        }
    }

    /// `z(h)` from `z(0) = (eta1_hat, xi)`, `fb = f (R1(q) e3)_i` and the measurement `y`;
    /// `vertical`: add the gravity term `Z` (zero on the other axes, and then skipped).
    #[inline(always)]
    pub fn apply(&self, z: (S, S), fb: S, y: S, vertical: bool) -> (S, S) {
        let [[e00, e01], [e10, e11]] = self.e;
        let (mut u0, mut u1) = (
            self.thrust[0] * fb + self.meas[0] * y,
            self.thrust[1] * fb + self.meas[1] * y,
        );
        if vertical {
            (u0, u1) = (u0 + self.gravity[0], u1 + self.gravity[1]);
        }
        (e00 * z.0 + e01 * z.1 + u0, e10 * z.0 + e11 * z.1 + u1)
    }
}

/// The law with its observers, one call per control period.
#[derive(Clone, Copy, Debug)]
pub struct FlightController<S: Real> {
    p: [S; p::SIZE],
    model: Model<S>,
    alloc: Allocation<S>,
    variant: Variant,
    vel: Option<VelocityZoh<S>>,
    dist: Option<DisturbanceZoh<S>>,
    compensate: bool,
    compensate_moment: bool,
    v1_hat0: [S; 3],
    limits: (S, S),
    fallback: Fallback,
    started: bool,
    eta1_hat: [S; 3],
    xi: [S; 3],
    xi1: [S; 3],
    xi2: [S; 3],
    last: Command<S>,
    /// Whether the observers were propagated over the last period with `last` (what
    /// [`FlightController::refine_last_period`] corrects).
    propagated: bool,
}

fn positive3(name: &'static str, v: &[f64; 3]) -> Result<(), Error> {
    for (i, &c) in v.iter().enumerate() {
        if !(c.is_finite() && c > 0.0) {
            return Err(Error::InvalidOption {
                name,
                index: Some(i),
                value: c,
            });
        }
    }
    Ok(())
}

fn zero3<S: Real>() -> [S; 3] {
    [S::cst(0.0); 3]
}

impl<S: Real> FlightController<S> {
    /// Validates `params` and `options` and builds the controller (observers start at the first
    /// good measurement).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a parameter, [`Error::InvalidOption`] for an option (period
    /// not > 0, an observer gain not > 0, rotor limits not finite-low <= high). A rotor geometry
    /// ([`Options::geometry`]) was validated when it was built ([`Error::InvalidGeometry`]).
    pub fn new(params: &Params, options: &Options) -> Result<Self, Error> {
        params.validate()?;
        if !(options.period.is_finite() && options.period > 0.0) {
            return Err(Error::InvalidOption {
                name: "period",
                index: None,
                value: options.period,
            });
        }
        if let Some((k01, k02)) = &options.velocity_observer {
            positive3("K01", k01)?;
            positive3("K02", k02)?;
        }
        if let Some((kd1, kd2)) = &options.disturbance_observer {
            positive3("Kd1", kd1)?;
            positive3("Kd2", kd2)?;
        }
        if let Some(v) = &options.initial_velocity_estimate {
            if let Some(i) = v.iter().position(|c| !c.is_finite()) {
                return Err(Error::InvalidOption {
                    name: "initial_velocity_estimate",
                    index: Some(i),
                    value: v[i],
                });
            }
        }
        let (lo, hi) = options.rotor_limits;
        if !(lo.is_finite() && !hi.is_nan() && lo <= hi) {
            return Err(Error::InvalidOption {
                name: "rotor_limits",
                index: None,
                value: lo,
            });
        }
        let c3 = |v: nalgebra::Vector3<f64>| [S::cst(v[0]), S::cst(v[1]), S::cst(v[2])];
        let h = S::cst(options.period);
        let model = Model {
            m: S::cst(params.m()),
            g: S::cst(params.g()),
            j: c3(params.j()),
            d: c3(params.d()),
            l: S::cst(params.l()),
            ca: S::cst(params.ca()),
        };
        let alloc = match &options.geometry {
            Some(g) if g.plus_layout() != Some((params.l(), params.ca())) => {
                let c = |m: [[f64; 4]; 4]| m.map(|row| row.map(S::cst));
                Allocation::Geometry {
                    forward: c(g.forward_matrix()),
                    inverse: c(g.inverse_matrix()),
                }
            }
            _ => Allocation::Paper,
        };
        let hover = hover_command(&model, &alloc);
        Ok(FlightController {
            p: params.as_array().map(S::cst),
            model,
            alloc,
            variant: options.variant,
            vel: options.velocity_observer.map(|(a, b)| {
                let (k01, k02) = (a.map(S::cst), b.map(S::cst));
                let Model { m, g, d, .. } = model;
                VelocityZoh {
                    k01,
                    axis: core::array::from_fn(|i| {
                        let g_i = if i == 2 { g } else { S::cst(0.0) };
                        AxisZoh::new(k01[i], k02[i], d[i] / m, m, g_i, h)
                    }),
                }
            }),
            dist: options.disturbance_observer.map(|(a, b)| {
                let (kd1, kd2) = (a.map(S::cst), b.map(S::cst));
                let (e1, e2) = (kd1.map(|k| (-(k * h)).exp()), kd2.map(|k| (-(k * h)).exp()));
                let one = S::cst(1.0);
                DisturbanceZoh {
                    mk1: kd1.map(|k| model.m * k),
                    kj2: core::array::from_fn(|i| kd2[i] * model.j[i]),
                    kv: core::array::from_fn(|i| model.m * kd1[i] - model.d[i]),
                    e1,
                    e2,
                    g1: e1.map(|e| one - e),
                    g2: e2.map(|e| one - e),
                    ramp1: a.map(|k| S::cst(ramp_response(k * options.period))),
                    ramp2: b.map(|k| S::cst(ramp_response(k * options.period))),
                }
            }),
            compensate: options.compensate_force,
            compensate_moment: options.compensate_moment,
            v1_hat0: options
                .initial_velocity_estimate
                .unwrap_or([0.0; 3])
                .map(S::cst),
            limits: (S::cst(lo), S::cst(hi)),
            fallback: options.fallback,
            started: false,
            eta1_hat: zero3(),
            xi: zero3(),
            xi1: zero3(),
            xi2: zero3(),
            last: hover,
            propagated: false,
        })
    }

    /// eta1_hat of (68): the position estimate for the next sample (after the last propagation).
    pub fn eta1_hat(&self) -> [S; 3] {
        self.eta1_hat
    }

    /// Refines the observers' propagation over the last period, `[t_k, t_k + h]`, once the next
    /// measurement `next` (at `t_k + h`) is known; `prev` is the measurement the step at `t_k`
    /// was given. [`step`](Self::step) propagates with the command and the measurement held
    /// (zero-order hold), which biases the disturbance estimate (75) by about `Kd h / 2` times
    /// the change of its inputs over a period (m Kd1 h / 2 |v1'| in F_d_hat): small at 1 kHz, a
    /// few centimetres of tracking error at 100 Hz on a brisk trajectory. Two corrections, both
    /// exact for the linear observer dynamics and its input as stated:
    ///
    /// * `applied`: the thrust and moment actually applied over the period (e.g. of measured
    ///   rotor speeds, when the motors lag the command) instead of the command:
    ///   `(eta1_hat, xi) += P (f - f_cmd) (R1(q) e3)_i` per axis of (68),
    ///   `xi1 -= (1 - e^{-Kd1 h}) (f - f_cmd) R1(q) e3`, `xi2 -= (1 - e^{-Kd2 h}) (tau - tau_cmd)`;
    /// * a first-order hold of (75)'s inputs between the two samples: the thrust direction
    ///   `f R1(q) e3` and the velocity term `(m Kd1 - D) v1` of `u1`, and the rate term
    ///   `Kd2 J omega` of `u2` (the gyroscopic term stays held) ramp linearly from `prev` to
    ///   `next`: `xi1 -= r1 (f (b3_next - b3_prev) + (m Kd1 - D) (v1_next - v1_prev))`,
    ///   `xi2 -= r2 Kd2 J (omega_next - omega_prev)` with `r = 1 - (1 - e^{-Kd h}) / (Kd h)`.
    ///   With the velocity observer on, v1 is its estimate and is not ramped; (68) keeps the
    ///   hold of the position.
    ///
    /// Does nothing when the observers are off, when the last step could not propagate them (a
    /// measurement the observers cannot use) or when it was already called for this period; call
    /// it before the next `step`, with that step's measurement as `next`. Not for a bad `next`:
    /// a non-finite one is ignored (the next `step` reports it). The fallback `HoldLast` still
    /// holds the command.
    pub fn refine_last_period(
        &mut self,
        prev: &Measurement<S>,
        next: &Measurement<S>,
        applied: Option<(S, [S; 3])>,
    ) {
        if !self.propagated || !next.x.iter().all(|v| v.finite()) {
            return;
        }
        // Once per period: a second call would apply the corrections again.
        self.propagated = false;
        let (f, tau) = applied.unwrap_or((self.last.f, self.last.tau));
        let b3 = r1_e3(&prev.q());
        let df = f - self.last.f;
        let dfb = b3.map(|b| df * b);
        if let Some(VelocityZoh { axis, .. }) = &self.vel {
            for i in 0..3 {
                self.eta1_hat[i] = self.eta1_hat[i] + axis[i].thrust[0] * dfb[i];
                self.xi[i] = self.xi[i] + axis[i].thrust[1] * dfb[i];
            }
        }
        if let Some(DisturbanceZoh {
            g1,
            g2,
            kv,
            kj2,
            ramp1,
            ramp2,
            ..
        }) = &self.dist
        {
            let b3n = r1_e3(&next.q());
            let (v0, v1) = (prev.v1(), next.v1());
            let (w0, w1) = (prev.omega(), next.omega());
            let ramp_v = self.vel.is_none();
            for i in 0..3 {
                let mut du1 = f * (b3n[i] - b3[i]);
                if ramp_v {
                    du1 = du1 + kv[i] * (v1[i] - v0[i]);
                }
                self.xi1[i] = self.xi1[i] - g1[i] * dfb[i] - ramp1[i] * du1;
                let du2 = kj2[i] * (w1[i] - w0[i]);
                self.xi2[i] = self.xi2[i] - g2[i] * (tau[i] - self.last.tau[i]) - ramp2[i] * du2;
            }
        }
    }

    /// Forgets the observers' state: the next good measurement starts them again.
    pub fn reset(&mut self) {
        self.started = false;
        self.propagated = false;
        self.last = hover_command(&self.model, &self.alloc);
    }

    /// One control period: the command for `[t_k, t_k + h)` from the measurement and the
    /// reference sample `r` at `t_k` (slots of `layout::r`). Never panics.
    pub fn step(&mut self, meas: &Measurement<S>, r: &[S; r::SIZE]) -> Step<S> {
        // The law's state: the measurement in place, or, with the velocity observer, a copy
        // with v1_hat of (68) (as it will be after `start`), written first (in stores the law's
        // loads can be forwarded from: `StateBuf`), and the compiler may not sink its stores
        // below the checks (`compiler_fence`).
        let own: StateBuf<S>;
        let (xs, x_slots) = match &self.vel {
            None => (&meas.x, &x::SLOTS),
            Some(vel) => {
                let v1_hat = self.velocity_hat(vel, meas);
                own = StateBuf(S::law_state(&meas.x, &v1_hat));
                core::sync::atomic::compiler_fence(core::sync::atomic::Ordering::SeqCst);
                (&own.0, &OBSERVED_X_SLOTS)
            }
        };
        if let Err(e) = check_input(xs, x_slots, r) {
            // The measurement cannot drive the observers: hold their state.
            self.propagated = false;
            return self.fail(e, None);
        }
        let v1: [S; 3] = slot(xs, x::V1);
        if !self.started {
            self.start(meas, &v1);
        }
        let eta1_hat = if self.vel.is_some() {
            self.eta1_hat
        } else {
            meas.eta1()
        };
        let (f_d_hat, tau_d_hat) = self.disturbance(meas, &v1);
        let fd: [S; f_d_hat::SIZE] = if self.compensate { f_d_hat } else { zero3() };
        let law = match self.law(xs, r, &fd) {
            Ok(w) => w,
            Err(e) => {
                let mut out = self.fail(e, Some((meas, v1)));
                out.f_d_hat = f_d_hat;
                out.tau_d_hat = tau_d_hat;
                return out;
            }
        };
        // The law's own rotor forces are (66) of its moment; they are allocated again only for
        // another moment (compensated) or another geometry.
        let law = if self.compensate_moment || !matches!(self.alloc, Allocation::Paper) {
            let tau = if self.compensate_moment {
                core::array::from_fn(|i| law.tau[i] - tau_d_hat[i])
            } else {
                law.tau
            };
            Command {
                f: law.f,
                tau,
                rotors: self.alloc.rotors(&self.model, law.f, &tau),
            }
        } else {
            law
        };
        let (command, clamped) = self.saturate(&law);
        self.propagate(meas, &v1, &command);
        self.last = command;
        Step {
            status: if clamped {
                Status::Saturated
            } else {
                Status::Ok
            },
            command,
            law_rotors: law.rotors,
            v1,
            eta1_hat,
            f_d_hat,
            tau_d_hat,
        }
    }

    fn fail(&mut self, e: Error, usable: Option<(&Measurement<S>, [S; 3])>) -> Step<S> {
        let command = match self.fallback {
            Fallback::HoldLast => self.last,
            Fallback::LevelHover => hover_command(&self.model, &self.alloc),
        };
        if let Some((meas, v1)) = usable {
            self.propagate(meas, &v1, &command);
        }
        self.last = command;
        Step {
            status: Status::Fallback(e),
            command,
            law_rotors: command.rotors,
            v1: usable.map_or(zero3(), |(_, v)| v),
            eta1_hat: self.eta1_hat,
            f_d_hat: zero3(),
            tau_d_hat: zero3(),
        }
    }

    /// Observers at the first good sample: eta1_hat = eta1, v1_hat = xi = the initial estimate
    /// (68); F_d_hat = 0 and tau_d_hat = 0 (75): xi1 = -m Kd1 v1, xi2 = -Kd2 J omega, with `v1`
    /// the velocity the law uses at this sample (the estimate of `velocity_hat` with the velocity
    /// observer on, else the measured v1).
    fn start(&mut self, meas: &Measurement<S>, v1: &[S; 3]) {
        (self.eta1_hat, self.xi) = self.observer_state(meas);
        self.started = true;
        if let Some(DisturbanceZoh { mk1, kj2, .. }) = self.dist {
            self.xi1 = core::array::from_fn(|i| -(mk1[i] * v1[i]));
            let w = meas.omega();
            self.xi2 = core::array::from_fn(|i| -(kj2[i] * w[i]));
        }
    }

    /// (eta1_hat, xi) of the velocity observer (68) at this sample: its own, or, before it has
    /// started, what `start` sets (eta1_hat = eta1, xi = the initial estimate, so v1_hat = xi).
    fn observer_state(&self, meas: &Measurement<S>) -> ([S; 3], [S; 3]) {
        if self.started {
            (self.eta1_hat, self.xi)
        } else {
            (meas.eta1(), self.v1_hat0)
        }
    }

    /// v1_hat = xi + K01 (eta1 - eta1_hat) of (68) with the observer's state of
    /// `observer_state` (so it can be computed before the measurement is checked and the
    /// observer started).
    fn velocity_hat(&self, vel: &VelocityZoh<S>, meas: &Measurement<S>) -> [S; 3] {
        let (eta1_hat, xi) = self.observer_state(meas);
        let eta1 = meas.eta1();
        core::array::from_fn(|i| xi[i] + vel.k01[i] * (eta1[i] - eta1_hat[i]))
    }

    fn disturbance(&self, meas: &Measurement<S>, v1: &[S; 3]) -> ([S; 3], [S; 3]) {
        match self.dist {
            Some(DisturbanceZoh { mk1, kj2, .. }) => {
                let w = meas.omega();
                (
                    core::array::from_fn(|i| self.xi1[i] + mk1[i] * v1[i]),
                    core::array::from_fn(|i| self.xi2[i] + kj2[i] * w[i]),
                )
            }
            None => (zero3(), zero3()),
        }
    }

    /// The generated law's thrust (42), moment (63) and rotor forces (66), or why there are none.
    fn law(
        &self,
        xs: &[S; x::SIZE],
        r: &[S; r::SIZE],
        fd: &[S; f_d_hat::SIZE],
    ) -> Result<Command<S>, Error> {
        match self.variant {
            Variant::Exact => law_exact(xs, r, &self.p, fd),
            Variant::Paper => law_paper(xs, r, &self.p, fd),
        }
    }

    /// Clamps each rotor force to the limits; when one is clamped, the applied thrust and moment
    /// follow from (3) (or the geometry's forward map; otherwise they are the law's, not
    /// recomputed, which would round again).
    fn saturate(&self, law: &Command<S>) -> (Command<S>, bool) {
        let (lo, hi) = self.limits;
        let mut clamped = false;
        let applied = law.rotors.map(|fi| {
            if fi < lo {
                clamped = true;
                lo
            } else if fi > hi {
                clamped = true;
                hi
            } else {
                fi
            }
        });
        if clamped {
            (self.alloc.wrench(&self.model, applied), true)
        } else {
            (*law, false)
        }
    }

    /// The observers over one period with the applied command and the measurement held.
    /// Inlined so that, with both observers off, the step pays one test and no call.
    #[inline(always)]
    fn propagate(&mut self, meas: &Measurement<S>, v1: &[S; 3], cmd: &Command<S>) {
        if self.vel.is_some() || self.dist.is_some() {
            self.propagate_observers(meas, v1, cmd);
        }
    }

    /// The velocity observer (68) per axis ([`AxisZoh`]) and the disturbance observers (75) over
    /// one period, exactly for the held inputs: `xi1(h) = e1 xi1 - (1 - e1) u1` and the same for
    /// `xi2` (see the comments for `u1`, `u2`).
    #[inline(never)]
    fn propagate_observers(&mut self, meas: &Measurement<S>, v1: &[S; 3], cmd: &Command<S>) {
        self.propagated = true;
        let b3 = r1_e3(&meas.q());
        let eta1 = meas.eta1();
        let fb = b3.map(|b| cmd.f * b);
        if let Some(VelocityZoh { axis, .. }) = &self.vel {
            for i in 0..3 {
                let z = (self.eta1_hat[i], self.xi[i]);
                (self.eta1_hat[i], self.xi[i]) = axis[i].apply(z, fb[i], eta1[i], i == 2);
            }
        }
        if let Some(DisturbanceZoh {
            kv,
            kj2,
            e1,
            e2,
            g1,
            g2,
            ..
        }) = &self.dist
        {
            let j = self.model.j;
            let mg = self.model.m * self.model.g;
            let w = meas.omega();
            let jw = [j[0] * w[0], j[1] * w[1], j[2] * w[2]];
            let gyro = [
                w[1] * jw[2] - w[2] * jw[1],
                w[2] * jw[0] - w[0] * jw[2],
                w[0] * jw[1] - w[1] * jw[0],
            ];
            for i in 0..3 {
                // (75): xi1' = -Kd1 xi1 - Kd1 u1 with u1 = -m g e3 + f R1(q) e3 - D v1 + m Kd1 v1,
                // so xi1 decays towards -u1 as e^{-Kd1 t}.
                let grav = if i == 2 { mg } else { S::cst(0.0) };
                let u1 = fb[i] - grav + kv[i] * v1[i];
                self.xi1[i] = e1[i] * self.xi1[i] - g1[i] * u1;
                // xi2' = -Kd2 xi2 - Kd2 u2 with u2 = -S(omega) J omega + tau + Kd2 J omega.
                let u2 = cmd.tau[i] - gyro[i] + kj2[i] * w[i];
                self.xi2[i] = e2[i] * self.xi2[i] - g2[i] * u2;
            }
        }
    }
}

/// `1 - (1 - e^{-x}) / x` for `x = Kd h > 0`, in f64 (the cancellation for small `x` costs a few of
/// f64's digits, not f32's): the response over one period of `xi' = -Kd xi - Kd u` to the input
/// `u` ramping from 0 to -1 (see [`FlightController::refine_last_period`]).
fn ramp_response(x: f64) -> f64 {
    1.0 - (1.0 - (-x).exp()) / x
}

/// The slots of the law's state with the velocity observer on: v1 is its estimate v1_hat of (68)
/// (the measured v1 is not read), named so when it is not finite.
const OBSERVED_X_SLOTS: [Slot; x::SLOTS.len()] = {
    let mut slots = x::SLOTS;
    let mut i = 0;
    while i < slots.len() {
        if slots[i].offset == x::V1.start {
            slots[i].name = "v1_hat";
        }
        i += 1;
    }
    slots
};

/// The law's state `xs` (its slots named by `x_slots`) and the reference `r` finite, and |q|
/// within the tolerance of 1.
fn check_input<S: Real>(
    xs: &[S; x::SIZE],
    x_slots: &'static [Slot],
    r: &[S; r::SIZE],
) -> Result<(), Error> {
    if !(sum_probe(xs) + sum_probe(r)).finite() {
        non_finite(xs, x_slots, r)?;
    }
    // |q| within the tolerance of 1 as |q|^2 within [(1 - tol)^2, (1 + tol)^2] (no square root
    // on the common path), in S; the inputs are finite here, so |q|^2 is not NaN (it can be
    // infinite, and is then refused).
    let q: [S; 4] = slot(xs, x::Q);
    let n2 = q.iter().fold(S::cst(0.0), |acc, &c| c.mul_add(c, acc));
    const LO: f64 = (1.0 - QUATERNION_NORM_TOLERANCE) * (1.0 - QUATERNION_NORM_TOLERANCE);
    const HI: f64 = (1.0 + QUATERNION_NORM_TOLERANCE) * (1.0 + QUATERNION_NORM_TOLERANCE);
    let (lo, hi) = (S::cst(LO), S::cst(HI));
    if n2 < lo || n2 > hi {
        return Err(Error::NonUnitQuaternion {
            norm: n2.sqrt().to_f64(),
        });
    }
    Ok(())
}

/// The offending entry of `xs` or `r` (`check_finite`); none when every entry is finite and their
/// sum overflowed. Out of line: the common path only adds.
#[cold]
#[inline(never)]
fn non_finite<S: Real>(
    xs: &[S; x::SIZE],
    x_slots: &'static [Slot],
    r: &[S; r::SIZE],
) -> Result<(), Error> {
    check_finite(xs, x_slots)?;
    check_finite(r, &r::SLOTS)
}

/// The sum of `v`, in four interleaved chains: finite whenever every value is finite, except
/// when the sum overflows; never finite when a value is not (an infinity stays infinite through
/// additions of finite values or meets the opposite one and gives NaN, and NaN stays NaN). So a
/// finite sum proves every value finite at one addition a value; callers look for the offending
/// value only when the sum is not finite, and go on when there is none (an overflow). The four
/// chains keep the additions from forming one long chain of dependent operations (an
/// out-of-order core would make the law wait for it; measured: `flight_step` in
/// benches/quadtrack.rs).
#[inline(always)]
fn sum_probe<S: Real, const N: usize>(v: &[S; N]) -> S {
    let zero = S::cst(0.0);
    let mut acc = [zero; 4];
    for (k, &x) in v.iter().enumerate() {
        acc[k % 4] = if k < 4 { x } else { acc[k % 4] + x };
    }
    match N {
        0 => zero,
        1 => acc[0],
        2 => acc[0] + acc[1],
        3 => (acc[0] + acc[1]) + acc[2],
        _ => (acc[0] + acc[1]) + (acc[2] + acc[3]),
    }
}

/// Level hover: the rotor forces of f = m g, tau = 0 (every rotor m g / 4 for the paper's '+'),
/// and their thrust and moment.
fn hover_command<S: Real>(model: &Model<S>, alloc: &Allocation<S>) -> Command<S> {
    let zero = S::cst(0.0);
    alloc.wrench(model, alloc.rotors(model, model.m * model.g, &[zero; 3]))
}

impl<S: Real> Allocation<S> {
    /// Rotor forces of a thrust and moment: (66), or the geometry's inverse ((66) generalised).
    fn rotors(&self, model: &Model<S>, f: S, tau: &[S; 3]) -> [S; 4] {
        match self {
            Allocation::Paper => rotor_forces(model, f, tau),
            Allocation::Geometry { inverse, .. } => mat_vec(inverse, &[f, tau[0], tau[1], tau[2]]),
        }
    }

    /// Thrust and moment of rotor forces: (3), or the geometry's forward map ((3) generalised).
    fn wrench(&self, model: &Model<S>, rotors: [S; 4]) -> Command<S> {
        let [f, t1, t2, t3] = match self {
            Allocation::Geometry { forward, .. } => mat_vec(forward, &rotors),
            Allocation::Paper => {
                let [f1, f2, f3, f4] = rotors;
                [
                    f1 + f2 + f3 + f4,
                    (f4 - f2) * model.l,
                    (f3 - f1) * model.l,
                    (f2 - f1 + f4 - f3) * model.ca,
                ]
            }
        };
        Command {
            f,
            tau: [t1, t2, t3],
            rotors,
        }
    }
}

// One out-of-line function per variant: inlined into `step`, both variants' temporaries would
// share its frame (the deepest stack of a step).
#[inline(never)]
fn law_exact<S: Real>(
    xs: &[S; x::SIZE],
    r: &[S; r::SIZE],
    p: &[S; p::SIZE],
    fd: &[S; f_d_hat::SIZE],
) -> Result<Command<S>, Error> {
    let o = exact::step(xs, r, p, fd);
    checked(o.f, o.tau, o.rotors, o.omega[2], o.det_g1)
}

#[inline(never)]
fn law_paper<S: Real>(
    xs: &[S; x::SIZE],
    r: &[S; r::SIZE],
    p: &[S; p::SIZE],
    fd: &[S; f_d_hat::SIZE],
) -> Result<Command<S>, Error> {
    let o = paper::step(xs, r, p, fd);
    checked(o.f, o.tau, o.rotors, o.omega[2], o.det_g1)
}

/// The command if the law is defined there (det G1 > 0 (27), Omega_3 > 0 for (44)-(45)) and
/// finite. Only the commanded values are tested for finiteness: a non-finite intermediate reaches
/// them (every output of step feeds f, tau or the rotor forces, or is one of them).
fn checked<S: Real>(
    f: S,
    tau: [S; 3],
    rotors: [S; 4],
    omega3: S,
    det_g1: S,
) -> Result<Command<S>, Error> {
    // NaN is not > 0 either.
    if det_g1.partial_cmp(&S::cst(0.0)) != Some(core::cmp::Ordering::Greater) {
        return Err(Error::DetG1NotPositive {
            det_g1: det_g1.to_f64(),
        });
    }
    if omega3.partial_cmp(&S::cst(0.0)) != Some(core::cmp::Ordering::Greater) {
        return Err(Error::OmegaThreeNotPositive {
            omega3: omega3.to_f64(),
        });
    }
    let [t1, t2, t3] = tau;
    let [r1, r2, r3, r4] = rotors;
    if !sum_probe(&[f, t1, t2, t3, r1, r2, r3, r4]).finite() {
        let quantity = if !f.finite() {
            Some("f")
        } else if !tau.iter().all(|v| v.finite()) {
            Some("tau")
        } else if !rotors.iter().all(|v| v.finite()) {
            Some("rotors")
        } else {
            // Every value is finite and their sum overflowed.
            None
        };
        if let Some(quantity) = quantity {
            return Err(Error::NonFiniteResult { quantity });
        }
    }
    Ok(Command { f, tau, rotors })
}

/// Rotor forces of a thrust and moment, eq. (66), the inverse of (3):
/// f1 = f/4 - tau2/(2L) - tau3/(4Ca), f2 = f/4 - tau1/(2L) + tau3/(4Ca),
/// f3 = f/4 + tau2/(2L) - tau3/(4Ca), f4 = f/4 + tau1/(2L) + tau3/(4Ca).
fn rotor_forces<S: Real>(model: &Model<S>, f: S, tau: &[S; 3]) -> [S; 4] {
    let a = f / S::cst(4.0);
    let two_l = S::cst(2.0) * model.l;
    let (b1, b2, c) = (
        tau[0] / two_l,
        tau[1] / two_l,
        tau[2] / (S::cst(4.0) * model.ca),
    );
    [a - b2 - c, a - b1 + c, a + b2 - c, a + b1 + c]
}

/// R1(q) e3 of (2).
fn r1_e3<S: Real>(q: &[S; 4]) -> [S; 3] {
    let [q0, q1, q2, q3] = *q;
    let two = S::cst(2.0);
    [
        two * (q1 * q3 + q0 * q2),
        two * (q2 * q3 - q0 * q1),
        q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3,
    ]
}

/// One axis of the velocity observer (68) with the drift model `a - c v1_hat` (c = d/m) over `h`,
/// the measurement `y` and the input `a = f (R1(q) e3)_i / m - g (e3)_i` held: exact solution of
///
/// ```text
/// eta1_hat' = xi + K01 (y - eta1_hat)
/// xi'       = a - c (xi + K01 (y - eta1_hat)) + K02 (y - eta1_hat)
/// ```
///
/// an affine system `z' = A z + b` with `A = [[-K01, 1], [c K01 - K02, -c]]` (det A = K02 > 0) and
/// `b = [K01 y, a + (K02 - c K01) y]`, so `z(h) = z* + e^{A h} (z(0) - z*) = E z(0) + (I - E) z*`
/// with the equilibrium `z* = -A^{-1} b = [y + a / K02, K01 a / K02]`. [`AxisZoh`] holds `E`
/// and `(I - E)` applied to the two parts of `z*` (per unit of `a` and of `y`), computed once;
/// `e^{A h}` by the 2x2 formula `e^{s h} (C I + S (A - s I))`, `s = tr A / 2`, `C`, `S` the
/// cosh/sinh (cos/sin) of `sqrt(s^2 - det A) h` (series near a double root).
pub fn velocity_axis_zoh<S: Real>(k01: S, k02: S, c: S, a: S, y: S, z: (S, S), h: S) -> (S, S) {
    let one = S::cst(1.0);
    AxisZoh::new(k01, k02, c, one, S::cst(0.0), h).apply(z, a, y, false)
}

/// `e^{A h}` of [`velocity_axis_zoh`]: `e^{s h} (C I + S (A - s I))`, `s = tr A / 2`, with
/// `C`, `S` the cosh/sinh (cos/sin) of `sqrt(s^2 - det A) h` (series near a double root).
pub fn velocity_axis_transition<S: Real>(k01: S, k02: S, c: S, h: S) -> [[S; 2]; 2] {
    let zero = S::cst(0.0);
    let (a11, a12, a21, a22) = (-k01, S::cst(1.0), c * k01 - k02, -c);
    let det = k02;
    let s = (a11 + a22) / S::cst(2.0);
    let q2 = s * s - det;
    let t = q2 * h * h;
    let (cc, ss) = if t.abs() < S::cst(1e-4) {
        // cosh(q h) and sinh(q h) / q as series in t = q^2 h^2 (error below t^3/720).
        let c = S::cst(1.0) + t / S::cst(2.0) + t * t / S::cst(24.0);
        let sh = h * (S::cst(1.0) + t / S::cst(6.0) + t * t / S::cst(120.0));
        (c, sh)
    } else if q2 > zero {
        let q = q2.sqrt();
        let (ep, em) = ((q * h).exp(), (-(q * h)).exp());
        ((ep + em) / S::cst(2.0), (ep - em) / (S::cst(2.0) * q))
    } else {
        let q = (-q2).sqrt();
        let (sn, cs) = (q * h).sin_cos();
        (cs, sn / q)
    };
    let es = (s * h).exp();
    [
        [es * (cc + ss * (a11 - s)), es * ss * a12],
        [es * ss * a21, es * (cc + ss * (a22 - s))],
    ]
}
