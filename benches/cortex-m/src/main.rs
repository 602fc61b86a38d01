//! Bare-metal cost harness: every golden point through the generated step, through CasADi's own C
//! of the same law and through SymForce's generated C++ of it (`quadtrack_sf::Step<float>` or
//! `<double>`), on QEMU's Cortex-M4F (`mps2-an386`, feature `f32`) or Cortex-M7 (`mps2-an500`,
//! feature `f64`).
//!
//! It paints the stack, runs every point through one implementation's wrapper and
//! finds the deepest stack word written (the steps and their callees), for each implementation,
//! then writes the outputs and the depths to `qt_results.bin` on the host (semihosting). Instructions
//! are not counted here: `benches/cortex-m/run` counts them in QEMU's single-step exec trace, from the
//! entry of `qt_generated_step` / `qt_casadi_step` / `qt_symforce_step` to the return address of that
//! call. Before the points,
//! the FPU square root of `quadtrack-scalar` (feature `hw-sqrt`) is checked bit for bit against a
//! software square root (`self_test_sqrt`).
//!
//! The deployable controller (`quadtrack::flight::FlightController`, issue 12) runs the same points
//! through `qt_flight_step`, once in state feedback and once with both observers on (velocity
//! observer (68) and disturbance observers (75), F_d_hat fed to the law): per point a controller is
//! built for the point's parameters and stepped once directly (the observers start), and the
//! measured step is the second one, through the wrapper (the steady-state path). The run script
//! tells the two configurations apart by the order of the calls (all state-feedback steps first).
//! Last, the rejoin planner's calls (`rejoin_calls`: two plans and the plan applied), counted the
//! same way from `qt_rejoin_plan` and `qt_rejoin_apply`.
#![no_std]
#![no_main]

use core::arch::asm;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln, nr, syscall};

#[cfg(all(feature = "f32", not(feature = "f64")))]
type S = f32;
#[cfg(all(feature = "f64", not(feature = "f32")))]
type S = f64;

use quadtrack::flight::{FlightController, Measurement, Status, Step};
use quadtrack::rejoin::Plan;
use quadtrack::Params;
// The step's output, its flat size and the sizes of its inputs (the law's layout).
use quadtrack_generated::exact::step::{StepOutput, N_FLAT_OUTPUTS as N_OUT};
use quadtrack_generated::layout::{
    f_d_hat::SIZE as FD_SIZE, p::SIZE as P_SIZE, r::SIZE as R_SIZE, x::SIZE as X_SIZE,
};

mod golden {
    include!(concat!(env!("OUT_DIR"), "/golden.rs"));
}

/// The generated law, `quadtrack_generated::exact::step`, as a Rust caller calls it: it returns
/// the `StepOutput` by value (into the caller's return slot), with no flattening in the counted
/// region. (CasADi's wrapper likewise writes its outputs through result pointers set up once,
/// `qt_casadi_init`.)
#[no_mangle]
#[inline(never)]
pub fn qt_generated_step(
    x: &[S; X_SIZE],
    r: &[S; R_SIZE],
    p: &[S; P_SIZE],
    fd: &[S; FD_SIZE],
) -> StepOutput<S> {
    quadtrack_generated::exact::step(x, r, p, fd)
}

/// One period of the deployable controller behind an out-of-line call (the counted region of
/// `benches/cortex-m/run`). A Rust-ABI function: the controller and its step are Rust types.
#[no_mangle]
#[inline(never)]
pub fn qt_flight_step(
    ctl: &mut FlightController<S>,
    meas: &Measurement<S>,
    r: &[S; R_SIZE],
) -> Step<S> {
    ctl.step(meas, r)
}

/// One rejoin plan ([`quadtrack::rejoin::Plan::new`]: the duration's bound and its bisection,
/// in f64 on both targets, so in software double on the M4F), onto the user's sample `user` at
/// t0 = 0, with the tuned scenarios' bound for a 1 kg vehicle of 5 N rotors (0.8 g).
#[no_mangle]
#[inline(never)]
pub fn qt_rejoin_plan(eta1: &[f64; 3], v1: &[f64; 3], user: &[f64; R_SIZE]) -> Plan {
    Plan::new(0.0, eta1, v1, 0.0, user, 0.8 * 9.81, 2.0)
}

/// The reference in force at `t` while `plan` runs ([`Plan::apply`]): what every control period
/// adds while a plan is in force.
#[no_mangle]
#[inline(never)]
pub fn qt_rejoin_apply(plan: &Plan, t: f64, user: &[f64; R_SIZE]) -> [f64; R_SIZE] {
    plan.apply(t, user)
}

/// The rejoin planner's counted calls (`benches/cortex-m/run`, third table): two plans (20 m off
/// at rest; 100 m off at 45 m/s, the PX4 quad's slowest sweep start after its flip) and the plan
/// applied at four instants of the second. Prints the durations and returns the sum of the
/// applied references (kept, so nothing is optimised away).
fn rejoin_calls() -> f64 {
    let user = core::hint::black_box([0.0_f64; R_SIZE]);
    let starts = [
        ([12.0, -12.0, 10.0], [0.0; 3]),
        ([30.0, 40.0, -86.0], [0.0, 10.0, -43.9]),
    ];
    let mut kept = 0.0;
    for (eta1, v1) in starts {
        let plan = qt_rejoin_plan(
            &core::hint::black_box(eta1),
            &core::hint::black_box(v1),
            &user,
        );
        hprintln!("rejoin plan: T = {} s", plan.duration);
        for k in 0..4 {
            let t = plan.duration * f64::from(k) / 4.0;
            kept += qt_rejoin_apply(&plan, core::hint::black_box(t), &user)[0];
        }
    }
    kept
}

#[path = "../../common/flight_options.rs"]
mod flight_options;
use flight_options::flight_options;

/// The measurement of golden point `i` (its state x, in the layout the measurement shares).
fn measurement(i: usize) -> Measurement<S> {
    Measurement { x: golden::X[i] }
}

/// A controller per golden point for the configuration `observers`, built for the point's
/// parameters and stepped once at the point (the observers start): the counted step is the next,
/// the steady-state path. `None` where the controller refuses the parameters (counted as such).
fn prepare_flight(observers: bool, ctls: &mut [Option<FlightController<S>>]) {
    let options = flight_options(observers);
    for (i, slot) in ctls.iter_mut().enumerate() {
        let params = Params::from_array(golden::P[i].map(f64::from));
        *slot = FlightController::<S>::new(&params, &options).ok();
        if let Some(ctl) = slot {
            let _ = ctl.step(&measurement(i), &golden::R[i]);
        }
    }
}

/// The counted steps: every prepared controller once through `qt_flight_step`; the applied
/// commands go to `out` (f, tau, rotors). Returns the status counts (ok, saturated, fallback,
/// refused). Inlined into the measuring closure, as the loops of the bare steps are: its locals
/// (the measurement, the returned `Step`) live in the caller's frame, above the painted region,
/// so the deepest stack counts `qt_flight_step` and its callees only, like the bare steps'.
#[inline(always)]
fn flight_points(
    ctls: &mut [Option<FlightController<S>>],
    out: &mut [[S; 8]; golden::N_POINTS],
) -> [u32; 4] {
    let mut counts = [0_u32; 4];
    for (i, (slot, rec)) in ctls.iter_mut().zip(out.iter_mut()).enumerate() {
        let Some(ctl) = slot else {
            counts[3] += 1;
            continue;
        };
        let step = qt_flight_step(ctl, &measurement(i), &golden::R[i]);
        counts[match step.status {
            Status::Ok => 0,
            Status::Saturated => 1,
            Status::Fallback(_) => 2,
        }] += 1;
        let c = step.command;
        *rec = [
            c.f,
            c.tau[0],
            c.tau[1],
            c.tau[2],
            c.rotors[0],
            c.rotors[1],
            c.rotors[2],
            c.rotors[3],
        ];
    }
    counts
}

extern "C" {
    /// CasADi's C (`generated/casadi_c/step_exact.c`) through `casadi_wrapper.c`: the same inputs,
    /// the outputs flattened in export order.
    fn qt_casadi_step(x: *const S, r: *const S, p: *const S, fd: *const S);
    /// Points CasADi's 18 result pointers into `out` (once, outside the counted region, as a
    /// caller with fixed output buffers would).
    fn qt_casadi_init(out: *mut S);
    /// SymForce's C++ (`benches/peers/symforce/generated/cpp/step.h`) through
    /// `symforce_wrapper.cc`: the same inputs, the outputs in export order.
    fn qt_symforce_step(x: *const S, r: *const S, p: *const S, fd: *const S);
    /// Points SymForce's 18 output pointers into `out` (once, outside the counted region);
    /// returns the number of entries they cover.
    fn qt_symforce_init(out: *mut S) -> i32;
}

/// The fixed output buffers of CasADi's and SymForce's wrappers; each point's outputs are copied
/// from them into its `Record` after the call (outside the counted region).
static mut OUT_CASADI: [S; N_OUT] = [0.0; N_OUT];
static mut OUT_SYMFORCE: [S; N_OUT] = [0.0; N_OUT];

/// Bytes painted below the measuring frame; a deeper step is reported as using all of them.
const PAINT_BYTES: usize = 8 * 1024;
const PAINT: u8 = 0xC5;

#[inline(always)]
fn sp() -> usize {
    let sp: usize;
    // SAFETY: reads the stack pointer, no memory access.
    unsafe { asm!("mov {}, sp", out(reg) sp, options(nomem, nostack, preserves_flags)) };
    sp
}

/// Runs `f` and returns the deepest stack it used, in bytes below this function's stack pointer
/// (every call `f` makes: their frames and their callees'), by painting the stack below first and
/// finding the lowest word no longer painted. `f` runs all golden points of one implementation
/// from one call site, so this is the deepest over the points.
#[inline(never)]
fn stack_used(f: impl FnOnce()) -> usize {
    let top = sp();
    let bottom = top - PAINT_BYTES;
    // SAFETY: the stack region below the current stack pointer is unused (no interrupts are
    // enabled, nothing else runs) and lies in RAM (memory.x: 4 MiB, the stack starts at its top).
    unsafe { core::ptr::write_bytes(bottom as *mut u8, PAINT, PAINT_BYTES - 64) };
    f();
    let painted = u32::from_ne_bytes([PAINT; 4]);
    let mut a = bottom;
    // SAFETY: as above; reads only the painted region.
    while a < top - 64 && unsafe { core::ptr::read_volatile(a as *const u32) } == painted {
        a += 4;
    }
    top - a
}

/// The FPU square root against the bit-by-bit software one (correctly rounded, as IEEE 754 asks
/// of both): edge cases and a sweep of bit patterns over every binade. Returns the mismatches.
fn self_test_sqrt() -> (u32, u32) {
    let mut bad = 0;
    let mut n = 0;
    let mut check = |x: S| {
        let hw = quadtrack_scalar::Scalar::sqrt(x);
        let sw = soft_sqrt(x);
        n += 1;
        if !(hw.to_bits() == sw.to_bits() || (hw.is_nan() && sw.is_nan())) {
            bad += 1;
            hprintln!("sqrt mismatch at {:?}: fpu {:?}, software {:?}", x, hw, sw);
        }
    };
    for x in [
        0.0,
        -0.0,
        1.0,
        4.0,
        2.0,
        S::MIN_POSITIVE,
        S::MIN_POSITIVE / 3.0,
        S::MAX,
        S::INFINITY,
        -1.0,
        S::NEG_INFINITY,
        S::NAN,
    ] {
        check(x);
    }
    // A sweep over the positive bit patterns (subnormals to infinity), about 4000 values.
    let (max, shift) = if core::mem::size_of::<S>() == 4 {
        (0x7f80_0000_u64, 20)
    } else {
        (0x7ff0_0000_0000_0000_u64, 49)
    };
    let mut b: u64 = 1;
    while b < max {
        check(from_bits(b));
        b += (1 << shift) + 0x0001_2345;
    }
    (n, bad)
}

fn from_bits(b: u64) -> S {
    #[cfg(feature = "f32")]
    {
        f32::from_bits(b as u32)
    }
    #[cfg(feature = "f64")]
    {
        f64::from_bits(b)
    }
}

fn soft_sqrt(x: S) -> S {
    #[cfg(feature = "f32")]
    {
        libm_sqrt::sqrtf(x)
    }
    #[cfg(feature = "f64")]
    {
        libm_sqrt::sqrt(x)
    }
}

/// The software square root of the `libm` crate (what quadtrack-scalar uses without `hw-sqrt`).
use libm as libm_sqrt;

/// What the host reads back per golden point (`benches/cortex-m/run` knows this layout), followed
/// by the flight controller's commands (f, tau, rotors) per point in state feedback and with the
/// observers, the deepest stack of the generated step, CasADi's, SymForce's, the flight
/// controller's in state feedback and with the observers (five u32, bytes) and the flight steps'
/// status counts (ok, saturated, fallback, refused; four u32 per configuration).
#[repr(C)]
struct Record {
    generated: [S; N_OUT],
    casadi: [S; N_OUT],
    symforce: [S; N_OUT],
}

static mut RESULTS: [Record; golden::N_POINTS] = [const {
    Record {
        generated: [0.0; N_OUT],
        casadi: [0.0; N_OUT],
        symforce: [0.0; N_OUT],
    }
}; golden::N_POINTS];

static mut FLIGHT: [[[S; 8]; golden::N_POINTS]; 2] = [[[0.0; 8]; golden::N_POINTS]; 2];

static mut CONTROLLERS: [Option<FlightController<S>>; golden::N_POINTS] =
    [const { None }; golden::N_POINTS];

#[entry]
fn main() -> ! {
    let (n, bad) = self_test_sqrt();
    hprintln!("sqrt self-test: {} values, {} mismatches", n, bad);
    // SAFETY: semihosting SYS_OPEN with a nul-terminated name and its length without the nul.
    let name = b"qt_results.bin\0";
    let file = unsafe {
        syscall!(
            OPEN,
            name.as_ptr(),
            nr::open::W_TRUNC_BINARY,
            name.len() - 1
        )
    };
    if file as isize == -1 {
        hprintln!("cannot open qt_results.bin on the host");
        debug::exit(debug::EXIT_FAILURE);
    }
    let n = golden::N_POINTS;
    // SAFETY: the only access to RESULTS, single-threaded, before any other use.
    let results: &mut [Record; golden::N_POINTS] =
        unsafe { &mut *core::ptr::addr_of_mut!(RESULTS) };
    let stack_generated = stack_used(|| {
        for (i, rec) in results.iter_mut().enumerate() {
            let (x, r, p, fd) = (&golden::X[i], &golden::R[i], &golden::P[i], &golden::FD[i]);
            rec.generated = qt_generated_step(x, r, p, fd).to_flat();
        }
    });
    // SAFETY: the only access to OUT_CASADI, single-threaded.
    let out_casadi = unsafe { &mut *core::ptr::addr_of_mut!(OUT_CASADI) };
    // SAFETY: OUT_CASADI has the 44 entries CasADi's results fill.
    unsafe { qt_casadi_init(out_casadi.as_mut_ptr()) };
    let stack_casadi = stack_used(|| {
        for (i, rec) in results.iter_mut().enumerate() {
            let (x, r, p, fd) = (&golden::X[i], &golden::R[i], &golden::P[i], &golden::FD[i]);
            // SAFETY: the pointers point to arrays of the sizes CasADi's function reads, and its
            // result pointers (qt_casadi_init) into OUT_CASADI.
            unsafe { qt_casadi_step(x.as_ptr(), r.as_ptr(), p.as_ptr(), fd.as_ptr()) }
            rec.casadi = *out_casadi;
        }
    });
    // SAFETY: the only access to OUT_SYMFORCE, single-threaded.
    let out_symforce = unsafe { &mut *core::ptr::addr_of_mut!(OUT_SYMFORCE) };
    // SAFETY: OUT_SYMFORCE has N_OUT entries; the wrapper says how many its pointers cover.
    let covered = unsafe { qt_symforce_init(out_symforce.as_mut_ptr()) };
    if covered as usize != N_OUT {
        hprintln!(
            "SymForce's outputs cover {} entries, not {}",
            covered,
            N_OUT
        );
        debug::exit(debug::EXIT_FAILURE);
    }
    let stack_symforce = stack_used(|| {
        for (i, rec) in results.iter_mut().enumerate() {
            let (x, r, p, fd) = (&golden::X[i], &golden::R[i], &golden::P[i], &golden::FD[i]);
            // SAFETY: the pointers point to arrays of the sizes SymForce's Step reads (its
            // `Eigen::Matrix<S, N, 1>` arguments, plain arrays of N scalars: the wrapper checks),
            // and its output pointers (qt_symforce_init) into OUT_SYMFORCE.
            unsafe { qt_symforce_step(x.as_ptr(), r.as_ptr(), p.as_ptr(), fd.as_ptr()) }
            rec.symforce = *out_symforce;
        }
    });
    // SAFETY: the only access to FLIGHT, single-threaded.
    let [sf, obs] = unsafe { &mut *core::ptr::addr_of_mut!(FLIGHT) };
    // SAFETY: the only access to CONTROLLERS, single-threaded.
    let ctls = unsafe { &mut *core::ptr::addr_of_mut!(CONTROLLERS) };
    let mut counts = [0_u32; 8];
    prepare_flight(false, ctls);
    let stack_sf = stack_used(|| counts[..4].copy_from_slice(&flight_points(ctls, sf)));
    prepare_flight(true, ctls);
    let stack_obs = stack_used(|| counts[4..].copy_from_slice(&flight_points(ctls, obs)));
    let stack = [
        stack_generated as u32,
        stack_casadi as u32,
        stack_symforce as u32,
        stack_sf as u32,
        stack_obs as u32,
    ];
    let writes = [
        (
            results.as_ptr() as *const u8,
            core::mem::size_of::<Record>() * n,
        ),
        (sf.as_ptr() as *const u8, core::mem::size_of_val(sf)),
        (obs.as_ptr() as *const u8, core::mem::size_of_val(obs)),
        (stack.as_ptr() as *const u8, core::mem::size_of_val(&stack)),
        (
            counts.as_ptr() as *const u8,
            core::mem::size_of_val(&counts),
        ),
    ];
    for (ptr, len) in writes {
        // SAFETY: SYS_WRITE of plain floats and integers (no padding: `Record` is repr(C) of them).
        if unsafe { syscall!(WRITE, file, ptr, len) } != 0 {
            hprintln!("short write to qt_results.bin");
            debug::exit(debug::EXIT_FAILURE);
        }
    }
    let kept = rejoin_calls();
    hprintln!(
        "points: {} (rejoin references kept: {})",
        golden::N_POINTS,
        kept
    );
    debug::exit(if bad == 0 {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        core::hint::spin_loop();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("panic: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        core::hint::spin_loop();
    }
}
