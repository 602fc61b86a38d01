//! The C ABI of quadtrack's deployable controller ([`quadtrack::flight::FlightController`]): the
//! law (63) with the velocity observer (68), the disturbance observers (75), the allocation (66)
//! and rotor saturation, stateful, in caller-provided storage, never allocating or panicking.
//!
//! ```c
//! #include "quadtrack.h"
//! static _Alignas(QT_STORAGE_ALIGN) unsigned char storage[QT_STORAGE_SIZE];
//! double p[QT_P_SIZE];            /* slots at QT_P_M, QT_P_J (QT_P_J_LEN entries), ... */
//! QtOptions opt = qt_default_options(0.001);
//! QtError why;
//! if (qt_init(storage, sizeof storage, p, &opt, &why) != QT_STATUS_OK) { ... }
//! double x[QT_X_SIZE];            /* the measured state: x[QT_X_ETA1 + i], x[QT_X_Q + i], ... */
//! double r[QT_R_SIZE];
//! QtCommand c;
//! QtStatus s = qt_step(storage, x, r, &c);    /* QT_STATUS_FALLBACK: c holds the fallback */
//! ```
//!
//! Sizes and slot offsets of the parameter vector `p`, the measured state `x` and the reference
//! `r` are the law's layout: `quadtrack_layout.h`, generated from the model next to the Rust code. Every function checks
//! its pointers, the storage's size and alignment and that it was initialised, and returns
//! [`QtStatus::InvalidArgument`] (writing nothing) when one is wrong. `_f32` functions run the
//! controller in single precision (for FPUs without double precision, e.g. Cortex-M4F).
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]

use core::ffi::c_void;
use core::mem::{align_of, size_of};

use quadtrack::allocation::RotorGeometry;
use quadtrack::flight::{Command, Fallback, Measurement, Options, Real, Status, Step};
use quadtrack::layout::{p, r, x};
use quadtrack::rejoin::{accel_budget, RejoinConfig, RejoinFlight};
use quadtrack::{Error, Params, Variant};

/// Bytes of storage a controller needs (either precision, with or without the rejoin reference).
pub const QT_STORAGE_SIZE: usize = 1536;
/// Alignment the storage needs (bytes).
pub const QT_STORAGE_ALIGN: usize = 8;

const MAGIC_F64: u64 = 0x7174_5f66_6c69_6764; // "qt_fligd"
const MAGIC_F32: u64 = 0x7174_5f66_6c69_6773; // "qt_flig s"

/// What a call did.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QtStatus {
    /// The law's command, within the rotor limits.
    Ok = 0,
    /// The law's command with at least one rotor force clamped to the limits.
    Saturated = 1,
    /// The step failed (see the command's `error`); the command is the fallback.
    Fallback = 2,
    /// A null pointer, storage too small, misaligned or not initialised, or (from `qt_init`)
    /// a parameter or option out of its range (see `qt_init`'s `error` output).
    InvalidArgument = 3,
}

/// Why a step fell back, or why `qt_init` refused (the runtime's `quadtrack::Error`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QtError {
    /// No error.
    None = 0,
    /// A parameter is not finite or outside its slot's range.
    InvalidParameter = 1,
    /// An option is out of its range.
    InvalidOption = 2,
    /// A measurement or reference entry is NaN or infinite, or, with the velocity observer on,
    /// the velocity estimate v1_hat of (68) that stands in for the measured v1 (an overflow).
    NonFiniteInput = 3,
    /// |q| differs from 1 by more than 1e-6.
    NonUnitQuaternion = 4,
    /// Omega_3 <= 0: (44)-(45) are undefined.
    OmegaThreeNotPositive = 5,
    /// det G1 <= 0: (39) is undefined.
    DetG1NotPositive = 6,
    /// A result of the law is not finite.
    NonFiniteResult = 7,
    /// The rotor geometry (`QtOptions::geometry`) is refused: a position not finite, a spin not
    /// +-1, the ratio not > 0, the rotors on one line, or its allocation matrix singular or
    /// badly conditioned (condition number above 1e6, see `quadtrack::allocation::MAX_CONDITION`).
    InvalidGeometry = 8,
}

impl From<Error> for QtError {
    fn from(e: Error) -> Self {
        match e {
            Error::InvalidParameter { .. } | Error::WrongSize { .. } => QtError::InvalidParameter,
            Error::InvalidOption { .. } => QtError::InvalidOption,
            Error::NonFiniteInput { .. } => QtError::NonFiniteInput,
            Error::NonUnitQuaternion { .. } => QtError::NonUnitQuaternion,
            Error::OmegaThreeNotPositive { .. } => QtError::OmegaThreeNotPositive,
            Error::DetG1NotPositive { .. } => QtError::DetG1NotPositive,
            Error::NonFiniteResult { .. } => QtError::NonFiniteResult,
            Error::InvalidGeometry { .. } => QtError::InvalidGeometry,
        }
    }
}

/// Options of the controller (see `quadtrack::flight::Options`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QtOptions {
    /// Control period h (s), > 0.
    pub period: f64,
    /// 0: the exact alpha_omega' (64); 1: the literal (62)-(63) (ERRATA 6).
    pub variant: u32,
    /// Non-zero: v1 from the velocity observer (68) with gains `k01`, `k02` (> 0).
    pub velocity_observer: u32,
    /// K01 of (68) (diagonal).
    pub k01: [f64; 3],
    /// K02 of (68) (diagonal).
    pub k02: [f64; 3],
    /// Non-zero: the disturbance observers (75) with gains `kd1`, `kd2` (> 0).
    pub disturbance_observer: u32,
    /// Kd1 of (75) (diagonal).
    pub kd1: [f64; 3],
    /// Kd2 of (75) (diagonal).
    pub kd2: [f64; 3],
    /// Non-zero: feed F_d_hat of (75) to the law (39).
    pub compensate_force: u32,
    /// Non-zero: subtract tau_d_hat of (75) from the law's moment (63) before the allocation (66).
    pub compensate_moment: u32,
    /// Lowest rotor force (N).
    pub rotor_min: f64,
    /// Highest rotor force (N) (`INFINITY`: none).
    pub rotor_max: f64,
    /// 0: hold the last command on failure; 1: level hover (f = m g, tau = 0).
    pub fallback: u32,
    /// Non-zero: the vehicle's own rotor geometry (`rotor_x`, `rotor_y`, `rotor_spin`,
    /// `rotor_ratio`) allocates the law's thrust and moment ((66) generalised) and gives the
    /// applied thrust and moment of the clamped forces ((3) generalised); 0: the paper's '+' of
    /// the parameters L and Ca.
    pub geometry: u32,
    /// Rotor positions along body x (m), rotors 1..4.
    pub rotor_x: [f64; 4],
    /// Rotor positions along body y (m), rotors 1..4 (body z up).
    pub rotor_y: [f64; 4],
    /// Spins (+1 or -1): the sign of each rotor's yaw moment.
    pub rotor_spin: [f64; 4],
    /// Torque/thrust coefficient ratio (N m per N, > 0): rotor i's yaw moment is
    /// `rotor_spin[i] * rotor_ratio * f_i`.
    pub rotor_ratio: f64,
    /// Non-zero: the rejoin reference in front of the controller (`quadtrack::rejoin`): beyond
    /// `rejoin_engage` from the reference it plans a smooth reference from the vehicle back onto
    /// the caller's (C4 at the join, its acceleration within `rejoin_accel`), which the law tracks.
    /// The planner's clock is the sample count times `period`, from 0 at the first `qt_step`.
    /// It computes in double precision: on an FPU without it (Cortex-M4F) a step that plans takes
    /// milliseconds (BENCHMARKS.md, "The rejoin planner on a flight computer").
    pub rejoin: u32,
    /// Plan when the vehicle is further than this from the reference (m), > 0.
    pub rejoin_engage: f64,
    /// While a plan runs, replan when further than this from the plan (m), >= `rejoin_engage`.
    pub rejoin_replan: f64,
    /// Least time between two plans (s), > 0.
    pub rejoin_hold: f64,
    /// Bound on the planned offset's acceleration (m/s^2), > 0: see `qt_rejoin_accel_budget`.
    pub rejoin_accel: f64,
    /// Shortest plan (s), > 0.
    pub rejoin_min_duration: f64,
}

/// The command of one step, double precision.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QtCommand {
    /// Applied total thrust (N).
    pub f: f64,
    /// Applied body moment (N m).
    pub tau: [f64; 3],
    /// Applied rotor forces (N).
    pub rotors: [f64; 4],
    /// The velocity the law used (measured or estimated).
    pub v1: [f64; 3],
    /// F_d_hat of (75) (0 when off).
    pub f_d_hat: [f64; 3],
    /// tau_d_hat of (75) (0 when off).
    pub tau_d_hat: [f64; 3],
    /// Why the step fell back (`QT_ERROR_NONE` otherwise).
    pub error: QtError,
    /// Non-zero: a rejoin plan was the reference the law tracked at this step (0 without the
    /// rejoin reference).
    pub planning: u32,
    /// Rejoin plans made so far, replans included (0 without the rejoin reference).
    pub plans: u32,
}

/// The command of one step, single precision.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QtCommandF32 {
    /// Applied total thrust (N).
    pub f: f32,
    /// Applied body moment (N m).
    pub tau: [f32; 3],
    /// Applied rotor forces (N).
    pub rotors: [f32; 4],
    /// The velocity the law used (measured or estimated).
    pub v1: [f32; 3],
    /// F_d_hat of (75) (0 when off).
    pub f_d_hat: [f32; 3],
    /// tau_d_hat of (75) (0 when off).
    pub tau_d_hat: [f32; 3],
    /// Why the step fell back (`QT_ERROR_NONE` otherwise).
    pub error: QtError,
    /// As `QtCommand::planning`.
    pub planning: u32,
    /// As `QtCommand::plans`.
    pub plans: u32,
}

/// The controller, with the rejoin planner in front when `QtOptions::rejoin` is on.
#[repr(C)]
struct Storage<S: Real> {
    magic: u64,
    fc: RejoinFlight<S>,
}

const _: () = assert!(size_of::<Storage<f64>>() <= QT_STORAGE_SIZE);
const _: () = assert!(size_of::<Storage<f32>>() <= QT_STORAGE_SIZE);
const _: () = assert!(align_of::<Storage<f64>>() <= QT_STORAGE_ALIGN);
const _: () = assert!(align_of::<Storage<f32>>() <= QT_STORAGE_ALIGN);

/// Options for state feedback at `period` s: no observers, rotor forces in [0, inf), hold the
/// last command on failure, the exact variant, the paper's '+' rotors, no rejoin reference (its
/// settings at `quadtrack::rejoin::RejoinConfig::with_accel`'s defaults, `rejoin_accel` 0: set it
/// when switching `rejoin` on).
#[no_mangle]
pub extern "C" fn qt_default_options(period: f64) -> QtOptions {
    QtOptions {
        period,
        variant: 0,
        velocity_observer: 0,
        k01: [0.0; 3],
        k02: [0.0; 3],
        disturbance_observer: 0,
        kd1: [0.0; 3],
        kd2: [0.0; 3],
        compensate_force: 0,
        compensate_moment: 0,
        rotor_min: 0.0,
        rotor_max: f64::INFINITY,
        fallback: 0,
        geometry: 0,
        rotor_x: [0.0; 4],
        rotor_y: [0.0; 4],
        rotor_spin: [0.0; 4],
        rotor_ratio: 0.0,
        rejoin: 0,
        rejoin_engage: REJOIN_DEFAULTS.engage,
        rejoin_replan: REJOIN_DEFAULTS.replan,
        rejoin_hold: REJOIN_DEFAULTS.hold,
        rejoin_accel: 0.0,
        rejoin_min_duration: REJOIN_DEFAULTS.min_duration,
    }
}

const REJOIN_DEFAULTS: RejoinConfig = RejoinConfig::with_accel(0.0);

/// The largest rejoin acceleration bound (`QtOptions::rejoin_accel`, m/s^2) that keeps every plan
/// feasible, times `margin` in (0, 1] (`quadtrack::rejoin::accel_budget`): min(g - sup |zd''|,
/// 4 f_max / m - g - sup |eta1d''|), condition (6) along the plan and the feedforward thrust within
/// the rotors' total force, with g and m from `params` (`QT_P_SIZE` doubles), `f_max` the highest
/// rotor force (N), `sup_acc` sup |eta1d''| (2-norm) and `sup_zdd` sup |zd''| of the caller's
/// reference. Not positive: no feasible plan. NaN when `params` is null.
///
/// # Safety
/// `params` null or valid for reading `QT_P_SIZE` doubles.
#[no_mangle]
pub unsafe extern "C" fn qt_rejoin_accel_budget(
    params: *const f64,
    f_max: f64,
    sup_acc: f64,
    sup_zdd: f64,
    margin: f64,
) -> f64 {
    if params.is_null() {
        return f64::NAN;
    }
    // SAFETY: the caller promises `params` points to p::SIZE doubles.
    let pa = unsafe { core::ptr::read(params.cast::<[f64; p::SIZE]>()) };
    accel_budget(&Params::from_array(pa), f_max, sup_acc, sup_zdd, margin)
}

/// The rejoin planner's settings of `o`, when it is switched on.
fn rejoin_config(o: &QtOptions) -> Option<RejoinConfig> {
    (o.rejoin != 0).then_some(RejoinConfig {
        engage: o.rejoin_engage,
        replan: o.rejoin_replan,
        hold: o.rejoin_hold,
        accel: o.rejoin_accel,
        min_duration: o.rejoin_min_duration,
    })
}

fn options(o: &QtOptions) -> Result<Options, Error> {
    let bad = |name, value: u32| Error::InvalidOption {
        name,
        index: None,
        value: f64::from(value),
    };
    Ok(Options {
        period: o.period,
        variant: match o.variant {
            0 => Variant::Exact,
            1 => Variant::Paper,
            v => return Err(bad("variant", v)),
        },
        velocity_observer: (o.velocity_observer != 0).then_some((o.k01, o.k02)),
        disturbance_observer: (o.disturbance_observer != 0).then_some((o.kd1, o.kd2)),
        compensate_force: o.compensate_force != 0,
        compensate_moment: o.compensate_moment != 0,
        initial_velocity_estimate: None,
        rotor_limits: (o.rotor_min, o.rotor_max),
        fallback: match o.fallback {
            0 => Fallback::HoldLast,
            1 => Fallback::LevelHover,
            v => return Err(bad("fallback", v)),
        },
        geometry: if o.geometry != 0 {
            let pos = core::array::from_fn(|i| [o.rotor_x[i], o.rotor_y[i]]);
            Some(RotorGeometry::new(pos, o.rotor_spin, o.rotor_ratio)?)
        } else {
            None
        },
    })
}

/// The storage as `Storage<S>`, if the pointer is usable: non-null, aligned, big enough.
fn slot<S: Real>(storage: *mut c_void, size: usize) -> Option<*mut Storage<S>> {
    let ok = !storage.is_null()
        && size >= size_of::<Storage<S>>()
        && (storage as usize).is_multiple_of(align_of::<Storage<S>>());
    ok.then_some(storage.cast())
}

/// # Safety
/// `storage` valid for `storage_size` bytes of writes, `params` for `p::SIZE` reads, `options`
/// for one read, `error` null or valid for one write.
unsafe fn init<S: Real>(
    magic: u64,
    storage: *mut c_void,
    storage_size: usize,
    params: *const f64,
    opts: *const QtOptions,
    error: *mut QtError,
) -> QtStatus {
    let Some(st) = slot::<S>(storage, storage_size) else {
        return QtStatus::InvalidArgument;
    };
    if params.is_null() || opts.is_null() {
        return QtStatus::InvalidArgument;
    }
    // SAFETY: the caller promises `params` points to p::SIZE doubles and `opts` to one QtOptions.
    let (pa, o) = unsafe {
        (
            core::ptr::read(params.cast::<[f64; p::SIZE]>()),
            core::ptr::read(opts),
        )
    };
    let made = options(&o)
        .and_then(|opts| RejoinFlight::<S>::new(&Params::from_array(pa), &opts, rejoin_config(&o)));
    let result = match made {
        Ok(fc) => {
            // SAFETY: `st` is non-null, aligned and has room for a Storage<S> (checked above).
            unsafe { core::ptr::write(st, Storage { magic, fc }) };
            (QtStatus::Ok, QtError::None)
        }
        Err(e) => (QtStatus::InvalidArgument, QtError::from(e)),
    };
    if !error.is_null() {
        // SAFETY: non-null; the caller promises it is valid for one write.
        unsafe { core::ptr::write(error, result.1) };
    }
    result.0
}

/// # Safety
/// As [`qt_step`].
unsafe fn step<S: Real>(
    magic: u64,
    storage: *mut c_void,
    state: *const S,
    reference: *const S,
) -> Option<(Step<S>, u32, u32)> {
    let st = slot::<S>(storage, size_of::<Storage<S>>())?;
    if state.is_null() || reference.is_null() {
        return None;
    }
    // SAFETY: aligned and large enough (checked); the caller promises the bytes are initialised
    // (by qt_init, or zeroed); a controller from qt_init starts with the magic word.
    if unsafe { core::ptr::read(st.cast::<u64>()) } != magic {
        return None;
    }
    // SAFETY: the magic word says qt_init of this precision wrote a Storage<S> here.
    let st = unsafe { &mut *st };
    // SAFETY: the caller promises `reference` points to r::SIZE values.
    let rv = unsafe { core::ptr::read(reference.cast::<[S; r::SIZE]>()) };
    // SAFETY: the caller promises `state` points to x::SIZE values that are not written during
    // the call and do not overlap the storage. Read once into a local, so that the controller
    // checks and uses one copy.
    let meas = Measurement {
        x: unsafe { core::ptr::read(state.cast::<[S; x::SIZE]>()) },
    };
    let step = st.fc.step(&meas, &rv);
    Some((step, u32::from(st.fc.plan().is_some()), st.fc.plans()))
}

fn status(s: Status) -> (QtStatus, QtError) {
    match s {
        Status::Ok => (QtStatus::Ok, QtError::None),
        Status::Saturated => (QtStatus::Saturated, QtError::None),
        Status::Fallback(e) => (QtStatus::Fallback, QtError::from(e)),
    }
}

/// The body of `qt_step` / `qt_step_f32`: null checks, one step, the command written. Used
/// inside an `unsafe` block whose caller upholds the pointers' contracts.
macro_rules! step_call {
    ($s:ty, $magic:expr, $cmd:ident, $storage:expr, $state:expr, $reference:expr, $out:expr) => {{
        let out = $out;
        if out.is_null() {
            return QtStatus::InvalidArgument;
        }
        let Some(s) = step::<$s>($magic, $storage, $state, $reference) else {
            return QtStatus::InvalidArgument;
        };
        let (st, cmd) = command!($cmd, s);
        // SAFETY (of the caller): `out` is valid for one write.
        core::ptr::write(out, cmd);
        st
    }};
}

macro_rules! command {
    ($ty:ident, $s:expr) => {{
        let (s, planning, plans): (Step<_>, u32, u32) = $s;
        let Command { f, tau, rotors } = s.command;
        let (st, error) = status(s.status);
        (
            st,
            $ty {
                f,
                tau,
                rotors,
                v1: s.v1,
                f_d_hat: s.f_d_hat,
                tau_d_hat: s.tau_d_hat,
                error,
                planning,
                plans,
            },
        )
    }};
}

/// Initialises a double-precision controller in `storage` (`storage_size` >= `QT_STORAGE_SIZE`
/// bytes, aligned to `QT_STORAGE_ALIGN`) from the parameter vector `params` (`QT_P_SIZE` doubles,
/// slots as in `quadtrack_layout.h`) and `options`. On `QT_STATUS_INVALID_ARGUMENT` with valid
/// pointers, `*error` (if not null) says which kind of input was wrong.
///
/// # Safety
/// `storage` must be valid for `storage_size` bytes, `params` for `QT_P_SIZE` doubles,
/// `options` for one `QtOptions`, `error` null or valid for one `QtError`.
#[no_mangle]
pub unsafe extern "C" fn qt_init(
    storage: *mut c_void,
    storage_size: usize,
    params: *const f64,
    options: *const QtOptions,
    error: *mut QtError,
) -> QtStatus {
    // SAFETY: forwarded from the caller.
    unsafe { init::<f64>(MAGIC_F64, storage, storage_size, params, options, error) }
}

/// One control period of a double-precision controller: the command to apply until the next call
/// from the measured state `state` (`QT_X_SIZE` doubles, slots `QT_X_ETA1`, `QT_X_V1`, `QT_X_Q`,
/// `QT_X_OMEGA` of `quadtrack_layout.h`; v1 is not read with the velocity observer on) and the
/// reference sample `reference` (`QT_R_SIZE` doubles) at this sample (with `QtOptions::rejoin`
/// on, the caller's reference: the planner decides from the measurement and the law tracks the
/// reference in force, `out->planning`). `QT_STATUS_FALLBACK`:
/// `out` holds the fallback command and `out->error` the reason; the controller stays usable.
/// `QT_STATUS_INVALID_ARGUMENT`: nothing was written.
///
/// # Safety
/// `storage` must hold a controller from `qt_init`, or be `QT_STORAGE_SIZE` initialised bytes
/// (e.g. zeroed static storage), which are then refused; `state` valid for reading `QT_X_SIZE`
/// doubles, `reference` for `QT_R_SIZE` doubles (both aligned as C aligns `double`; each is read
/// once, at the start of the call), `out` for one write. None of them may overlap `storage`, and
/// nothing (an interrupt handler, DMA) may write `state` or `reference` during the call: fill the
/// buffers, then call.
#[no_mangle]
pub unsafe extern "C" fn qt_step(
    storage: *mut c_void,
    state: *const f64,
    reference: *const f64,
    out: *mut QtCommand,
) -> QtStatus {
    // SAFETY: forwarded from the caller.
    unsafe { step_call!(f64, MAGIC_F64, QtCommand, storage, state, reference, out) }
}

/// As `qt_init`, for a single-precision controller (the parameters and options are given in
/// double precision and rounded once).
///
/// # Safety
/// As `qt_init`.
#[no_mangle]
pub unsafe extern "C" fn qt_init_f32(
    storage: *mut c_void,
    storage_size: usize,
    params: *const f64,
    options: *const QtOptions,
    error: *mut QtError,
) -> QtStatus {
    // SAFETY: forwarded from the caller.
    unsafe { init::<f32>(MAGIC_F32, storage, storage_size, params, options, error) }
}

/// As `qt_step`, for a controller from `qt_init_f32` (`state`: `QT_X_SIZE` floats, `reference`:
/// `QT_R_SIZE` floats).
///
/// # Safety
/// As `qt_step`.
#[no_mangle]
pub unsafe extern "C" fn qt_step_f32(
    storage: *mut c_void,
    state: *const f32,
    reference: *const f32,
    out: *mut QtCommandF32,
) -> QtStatus {
    // SAFETY: forwarded from the caller.
    unsafe { step_call!(f32, MAGIC_F32, QtCommandF32, storage, state, reference, out) }
}

/// Bare-metal builds need a panic handler to link; nothing here panics.
#[cfg(all(feature = "panic-handler", not(feature = "std"), not(test)))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
