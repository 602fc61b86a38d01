//! The rejoin reference through the C ABI (`QtOptions::rejoin`): a closed-loop flight from 20 m
//! off, where every command of `qt_step` / `qt_step_f32` must be, bit for bit, the one
//! `quadtrack::rejoin::RejoinFlight` gives for the same measurements, with the planner's state
//! reported in `planning` and `plans`; the settings are checked as the runtime checks them.

use core::ffi::c_void;
use core::mem::MaybeUninit;

use quadtrack::flight::{Measurement, Options};
use quadtrack::layout::{p, r, x};
use quadtrack::rejoin::{accel_budget, RejoinConfig, RejoinFlight};
use quadtrack::Params;
use quadtrack_ffi::*;

#[repr(C, align(8))]
struct Storage([u8; QT_STORAGE_SIZE]);

fn storage() -> Storage {
    Storage([0; QT_STORAGE_SIZE])
}

fn ptr(s: &mut Storage) -> *mut c_void {
    s.0.as_mut_ptr().cast()
}

/// 2 ms control period, rotors in [0, 3] N, the rejoin reference with a 7 m/s^2 bound.
fn options() -> QtOptions {
    let mut o = qt_default_options(2e-3);
    o.rotor_max = 3.0;
    o.rejoin = 1;
    o.rejoin_accel = 7.0;
    o
}

fn runtime_options() -> (Options, RejoinConfig) {
    let mut o = Options::new(2e-3);
    o.rotor_limits = (0.0, 3.0);
    (o, RejoinConfig::with_accel(7.0))
}

/// One explicit Euler step of the plant (1) of 2 ms under `f`, `tau` (only the measurements of the
/// two controllers need to match, not the flight's accuracy).
fn advance(s: &mut [f64; x::SIZE], f: f64, tau: &[f64; 3], params: &Params) {
    let z = [0.0; 3];
    let d = quadtrack::plant::rhs(s, f, tau, params, &z, &z);
    for (v, dv) in s.iter_mut().zip(d) {
        *v += 2e-3 * dv;
    }
    let n = s[x::Q].iter().map(|v| v * v).sum::<f64>().sqrt();
    s[x::Q].iter_mut().for_each(|v| *v /= n);
}

fn start() -> ([f64; x::SIZE], [f64; r::SIZE]) {
    let mut s = [0.0; x::SIZE];
    s[x::ETA1].copy_from_slice(&[12.0, -12.0, 10.0]);
    s[x::Q.start] = 1.0;
    let mut hover = [0.0; r::SIZE];
    hover[r::ETA1D.start + 2] = 2.0;
    (s, hover)
}

#[test]
fn a_far_start_flies_bit_for_bit_as_the_runtimes_rejoin_flight() {
    let pa = *Params::paper().as_array();
    let params = Params::paper();
    let mut st = storage();
    let mut err = QtError::InvalidOption;
    // SAFETY: the storage is QT_STORAGE_SIZE bytes aligned to 8, the pointers valid.
    let ok = unsafe {
        qt_init(
            ptr(&mut st),
            QT_STORAGE_SIZE,
            pa.as_ptr(),
            &options(),
            &mut err,
        )
    };
    assert_eq!((ok, err), (QtStatus::Ok, QtError::None));
    let (o, c) = runtime_options();
    let mut twin = RejoinFlight::<f64>::new(&params, &o, Some(c)).unwrap();
    let (mut s, hover) = start();
    let mut planned_steps = 0;
    for k in 0..5000 {
        let mut cmd = MaybeUninit::<QtCommand>::uninit();
        // SAFETY: as above; `s`, `hover` hold QT_X_SIZE and QT_R_SIZE doubles.
        let status = unsafe { qt_step(ptr(&mut st), s.as_ptr(), hover.as_ptr(), cmd.as_mut_ptr()) };
        // SAFETY: qt_step returned a status other than INVALID_ARGUMENT, so it wrote `cmd`.
        assert_ne!(status, QtStatus::InvalidArgument);
        let cmd = unsafe { cmd.assume_init() };
        let want = twin.step(&Measurement { x: s }, &hover);
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(u, v)| u.to_bits() == v.to_bits());
        assert!(
            same(&[cmd.f], &[want.command.f])
                && same(&cmd.tau, &want.command.tau)
                && same(&cmd.rotors, &want.command.rotors),
            "step {k}: {cmd:?} against {:?}",
            want.command
        );
        assert_eq!(cmd.planning, u32::from(twin.plan().is_some()), "step {k}");
        assert_eq!(cmd.plans, twin.plans(), "step {k}");
        planned_steps += cmd.planning as usize;
        advance(&mut s, cmd.f, &cmd.tau, &params);
    }
    // 20 m from rest at 7 m/s^2: one plan, no longer than the bound sqrt(9.372 20 / 7) = 5.17 s
    // (2,587 samples of 2 ms; bisection shortens it, 2,506 here) and no shorter than min_duration
    // (2 s, 1,000 samples); then the law holds the join (4.0e-4 m off at 10 s).
    let e = ((s[0]).powi(2) + (s[1]).powi(2) + (s[2] - 2.0).powi(2)).sqrt();
    assert_eq!(twin.plans(), 1);
    assert!(
        (1000..=2587).contains(&planned_steps),
        "{planned_steps} planned steps"
    );
    assert!(e < 1e-3, "{e} m off at 10 s");
}

#[test]
fn single_precision_flies_as_the_runtimes_f32_rejoin_flight() {
    let pa = *Params::paper().as_array();
    let mut st = storage();
    // SAFETY: as in the f64 test.
    let ok = unsafe {
        qt_init_f32(
            ptr(&mut st),
            QT_STORAGE_SIZE,
            pa.as_ptr(),
            &options(),
            core::ptr::null_mut(),
        )
    };
    assert_eq!(ok, QtStatus::Ok);
    let (o, c) = runtime_options();
    let mut twin = RejoinFlight::<f32>::new(&Params::paper(), &o, Some(c)).unwrap();
    let (s, hover) = start();
    let (s, hover) = (s.map(|v| v as f32), hover.map(|v| v as f32));
    for k in 0..50 {
        let mut cmd = MaybeUninit::<QtCommandF32>::uninit();
        // SAFETY: as above.
        let status =
            unsafe { qt_step_f32(ptr(&mut st), s.as_ptr(), hover.as_ptr(), cmd.as_mut_ptr()) };
        assert_ne!(status, QtStatus::InvalidArgument);
        // SAFETY: written (status is not INVALID_ARGUMENT).
        let cmd = unsafe { cmd.assume_init() };
        let want = twin.step(&Measurement { x: s }, &hover).command;
        assert_eq!(cmd.f.to_bits(), want.f.to_bits(), "step {k}");
        assert_eq!(
            cmd.rotors.map(f32::to_bits),
            want.rotors.map(f32::to_bits),
            "step {k}"
        );
        assert_eq!((cmd.planning, cmd.plans), (1, 1), "step {k}");
    }
}

#[test]
fn without_rejoin_nothing_is_planned_and_bad_settings_are_refused_as_options() {
    let pa = *Params::paper().as_array();
    let mut st = storage();
    let mut o = options();
    o.rejoin = 0;
    // SAFETY: as above.
    assert_eq!(
        unsafe {
            qt_init(
                ptr(&mut st),
                QT_STORAGE_SIZE,
                pa.as_ptr(),
                &o,
                core::ptr::null_mut(),
            )
        },
        QtStatus::Ok
    );
    let (s, hover) = start();
    let mut cmd = MaybeUninit::<QtCommand>::uninit();
    // SAFETY: as above.
    unsafe { qt_step(ptr(&mut st), s.as_ptr(), hover.as_ptr(), cmd.as_mut_ptr()) };
    // SAFETY: written.
    let cmd = unsafe { cmd.assume_init() };
    assert_eq!((cmd.planning, cmd.plans), (0, 0));
    // The defaults leave the bound at 0, which the planner refuses; so do a replan threshold
    // below the engage one and a hold that is not finite.
    for edit in [
        (|o: &mut QtOptions| o.rejoin_accel = 0.0) as fn(&mut QtOptions),
        |o| o.rejoin_replan = 0.5,
        |o| o.rejoin_hold = f64::NAN,
    ] {
        let mut o = options();
        edit(&mut o);
        let mut err = QtError::None;
        // SAFETY: as above.
        let got = unsafe { qt_init(ptr(&mut st), QT_STORAGE_SIZE, pa.as_ptr(), &o, &mut err) };
        assert_eq!(
            (got, err),
            (QtStatus::InvalidArgument, QtError::InvalidOption)
        );
    }
}

#[test]
fn the_acceleration_budget_is_the_runtimes() {
    let params = Params::paper();
    let pa = *params.as_array();
    // SAFETY: `pa` holds QT_P_SIZE doubles.
    let got = unsafe { qt_rejoin_accel_budget(pa.as_ptr(), 3.0, 0.5, 0.25, 0.8) };
    assert_eq!(
        got.to_bits(),
        accel_budget(&params, 3.0, 0.5, 0.25, 0.8).to_bits()
    );
    // SAFETY: null is allowed.
    assert!(unsafe { qt_rejoin_accel_budget(core::ptr::null(), 3.0, 0.0, 0.0, 1.0) }.is_nan());
    assert_eq!(pa.len(), p::SIZE);
}
