//! Criterion benchmarks of quadtrack; what they measure and the figures are in `BENCHMARKS.md`.
//!
//! ```text
//! cargo bench --bench quadtrack                                   # portable (default target)
//! RUSTFLAGS="-C target-cpu=native" cargo bench --bench quadtrack  # this CPU (C gets -march=native)
//! cargo bench --bench quadtrack -- controller_step                # one group
//! ```
//!
//! Groups (alternatives inside one group, so that ratios come from one run):
//!
//! * `controller_step`: one evaluation of the exact law, state + reference -> f, tau, rotor
//!   forces (and every intermediate): `generated_f64` (the emitted Rust), `casadi_c` (CasADi's own
//!   C for the same function, `gcc -O3`), `casadi_c_fastmath` (the same with `-ffast-math`),
//!   `generated_f32`, `controller_api` (`quadtrack::Controller::step_array`: input checks, the
//!   generated step, output checks, nalgebra types), `num_dual` (the handwritten law of
//!   `quadtrack-independent`, derivatives by nested dual numbers at run time) and `finite_diff`
//!   (the generated *primal* functions only, chi and alpha_omega' by central differences along the
//!   flow).
//! * `flight_step`: one period of the deployable controller `quadtrack::flight::FlightController<f64>`
//!   (input checks, the law, rotor clamping, observer propagation), in state feedback
//!   (`flight_state_feedback`) and with both observers on (`flight_observers`: velocity observer
//!   (68), disturbance observers (75), F_d_hat fed to the law), against the bare generated step
//!   `generated_f64`. One controller per golden point (its parameters), started by one step before
//!   timing; every iteration steps the next point's controller at that point's measurement.
//! * `flight_step_fresh`: the same three, each iteration first writing the point's state and
//!   reference value by value into the buffers the step reads, as a flight loop does just before
//!   its step (in `flight_step` they were written long before).
//! * `f`, `chi`, `alpha_omega`, `alpha_omega_dot`, `tau`: each generated function against the
//!   same quantity from `num_dual` and, where it is a derivative, `finite_diff`.
//! * `plant_step`: one RK4 step of the plant (1) (`quadtrack::plant::rhs`, f and tau held).
//! * `sim_step`: one RK4 step of the paper's closed loop with continuous control (the controller
//!   in the right-hand side, 4 evaluations, helix reference, quaternion renormalised), advancing one
//!   trajectory of the paper scenario; `paper_scenario`: the whole 100 s at 1 kHz.
//! * `peer_step`, `peer_chi`, `peer_alpha_omega_dot`, `peer_tau`: the same law from SymForce
//!   (`benches/peers/symforce`, crate `quadtrack-peer-symforce`): our generated code against
//!   SymForce's C++ (`symforce_cpp_*`, g++ -O3 with the same target flags as CasADi's C) and its
//!   Rust from the patched printer (`symforce_rust_patched_*`; as emitted it is wrong), f64 and
//!   f32; the step also against CasADi's C and SymForce's C++ with the derivatives as Jacobian
//!   times the flow (`symforce_cpp_jacobian_*`). With `QUADTRACK_INTERLEAVED`, in interleaved
//!   rounds too.
//! * `batch_1024`: 1024 states, `Throughput::Elements`: scalar `generated_f64` against the same
//!   generic emission on `wide::f64x4` and `wide::f64x8` lanes.
//!
//! Inputs are the golden points of `generated/golden/golden.json` (CasADi's own domain: two
//! parameter sets, two references, far and near errors, upside-down attitudes), in an order
//! drawn by the toolkit's seeded splitmix64 (`quadtrack_sim::rng`); every iteration takes the
//! next point. Before timing, the setup
//! checks that every alternative computes the same law (and prints how closely).
use std::ffi::c_int;
use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, Criterion, Throughput};
use quadtrack::layout::{p as lp, r as lr, x as lx};
use quadtrack_generated::{common, exact};
use quadtrack_independent as ind;
use quadtrack_sim::integrate;
use quadtrack_sim::rng::splitmix;
use quadtrack_sim::{ReferenceTrajectory as _, Trajectory};
use wide::{f64x4, f64x8};

// ---------------------------------------------------------------------------------------------
// Inputs.

#[path = "../tests/common/mod.rs"]
mod helpers;
use helpers::{independent_inputs, rel_inf, Fd, IndependentInputs, F32_TOL, P, R, X};

#[derive(Clone, Copy)]
struct Point {
    x: X,
    r: R,
    p: P,
    fd: Fd,
}

/// A uniform index below `n` from the splitmix64 stream `state`.
fn below(state: &mut u64, n: usize) -> usize {
    (splitmix(state) % n as u64) as usize
}

const SEED: u64 = 20_261_213;

fn golden_points() -> Vec<Point> {
    helpers::golden()["points"]
        .as_array()
        .expect("points")
        .iter()
        .map(|pt| {
            let (x, r, p, fd) = helpers::inputs(pt);
            Point { x, r, p, fd }
        })
        .collect()
}

/// The points in quadtrack-independent's own input vectors (that crate keeps its definitions on
/// purpose), converted once, before timing.
fn independent_points(pts: &[Point]) -> Vec<IndependentInputs> {
    pts.iter()
        .map(|pt| independent_inputs(&pt.x, &pt.r, &pt.p, &pt.fd))
        .collect()
}

/// The golden points in a seeded random order.
fn shuffled_points() -> Vec<Point> {
    let mut pts = golden_points();
    let mut rng = SEED;
    for i in (1..pts.len()).rev() {
        pts.swap(i, below(&mut rng, i + 1));
    }
    pts
}

/// `n` points drawn with replacement (seeded).
fn drawn_points(n: usize) -> Vec<Point> {
    let pts = golden_points();
    let mut rng = SEED ^ 0x5EED;
    (0..n).map(|_| pts[below(&mut rng, pts.len())]).collect()
}

/// Cycles through `items`, one per call.
struct Cycle<'a, T> {
    items: &'a [T],
    i: usize,
}
impl<'a, T> Cycle<'a, T> {
    fn new(items: &'a [T]) -> Self {
        Cycle { items, i: 0 }
    }
    #[inline(always)]
    fn next(&mut self) -> &'a T {
        let t = &self.items[self.i];
        self.i += 1;
        if self.i == self.items.len() {
            self.i = 0;
        }
        t
    }
}

// ---------------------------------------------------------------------------------------------
// The alternatives of `controller_step` as out-of-line functions: like CasADi's C, each is one
// call, so its machine code does not depend on the loop it is timed in (inlined into criterion's
// loop, the generated step came out up to 20 % slower or faster depending on the surrounding
// code; out of line, criterion and the interleaved rounds agree).

type P32 = (
    [f32; lx::SIZE],
    [f32; lr::SIZE],
    [f32; lp::SIZE],
    [f32; quadtrack::layout::f_d_hat::SIZE],
);

/// Keeps a routine's result observable the way `casadi_c` is kept (`black_box` of a reference
/// to outputs in memory). Returning the 352-byte `StepOutput` to criterion's `iter` instead
/// makes it copy the value (a `memcpy` per iteration, which reads the step's just-written
/// outputs back), a cost of the harness, not of the step: 215 ns against 172 ns for the same
/// machine code (native build, one run).
#[inline(always)]
fn keep<T>(value: T) {
    black_box(&value);
}

#[inline(never)]
fn generated_f64(pt: &Point) -> exact::StepOutput<f64> {
    exact::step(&pt.x, &pt.r, &pt.p, &pt.fd)
}

#[inline(never)]
fn generated_f32(pt: &P32) -> exact::StepOutput<f32> {
    exact::step(&pt.0, &pt.1, &pt.2, &pt.3)
}

#[inline(never)]
fn num_dual(pt: &IndependentInputs) -> ind::StepOutput<f64> {
    pt.step(ind::Variant::Exact, ind::Sigma::Tanh)
}

#[inline(never)]
fn finite_diff(pt: &Point) -> (f64, [f64; 3], [f64; 4]) {
    fd::step(&pt.x, &pt.r, &pt.p, &pt.fd)
}

fn to_f32(pts: &[Point]) -> Vec<P32> {
    pts.iter()
        .map(|p| {
            (
                p.x.map(|v| v as f32),
                p.r.map(|v| v as f32),
                p.p.map(|v| v as f32),
                p.fd.map(|v| v as f32),
            )
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// CasADi's C (build.rs compiles generated/casadi_c/step_exact.c twice).

type CasadiInt = i64; // casadi_int is `long long int`
type CasadiFn = unsafe extern "C" fn(
    arg: *mut *const f64,
    res: *mut *mut f64,
    iw: *mut CasadiInt,
    w: *mut f64,
    mem: c_int,
) -> c_int;
type CasadiWorkFn = unsafe extern "C" fn(
    sz_arg: *mut CasadiInt,
    sz_res: *mut CasadiInt,
    sz_iw: *mut CasadiInt,
    sz_w: *mut CasadiInt,
) -> c_int;

#[link(name = "casadi_step_exact", kind = "static")]
extern "C" {
    fn step_exact(
        arg: *mut *const f64,
        res: *mut *mut f64,
        iw: *mut CasadiInt,
        w: *mut f64,
        mem: c_int,
    ) -> c_int;
    fn step_exact_work(
        sz_arg: *mut CasadiInt,
        sz_res: *mut CasadiInt,
        sz_iw: *mut CasadiInt,
        sz_w: *mut CasadiInt,
    ) -> c_int;
}

#[link(name = "casadi_step_exact_fastmath", kind = "static")]
extern "C" {
    fn step_exact_fastmath(
        arg: *mut *const f64,
        res: *mut *mut f64,
        iw: *mut CasadiInt,
        w: *mut f64,
        mem: c_int,
    ) -> c_int;
    fn step_exact_fastmath_work(
        sz_arg: *mut CasadiInt,
        sz_res: *mut CasadiInt,
        sz_iw: *mut CasadiInt,
        sz_w: *mut CasadiInt,
    ) -> c_int;
}

/// CasADi's `step_exact` with its work vectors, allocated once; outputs in export order.
struct Casadi {
    f: CasadiFn,
    arg: Vec<*const f64>,
    res: Vec<*mut f64>,
    iw: Vec<CasadiInt>,
    w: Vec<f64>,
    out: Box<[f64; exact::step::N_FLAT_OUTPUTS]>,
}

impl Casadi {
    fn new(f: CasadiFn, work: CasadiWorkFn) -> Self {
        let (mut a, mut r, mut iw, mut w) = (0, 0, 0, 0);
        // SAFETY: the work query only writes the four sizes.
        assert_eq!(unsafe { work(&mut a, &mut r, &mut iw, &mut w) }, 0);
        assert!(a >= 4 && r >= 18);
        let mut c = Casadi {
            f,
            arg: vec![std::ptr::null(); a as usize],
            res: vec![std::ptr::null_mut(); r as usize],
            iw: vec![0; iw as usize],
            w: vec![0.0; w as usize],
            out: Box::new([0.0; exact::step::N_FLAT_OUTPUTS]),
        };
        let mut off = 0;
        for (k, size) in exact::step::OUTPUT_SIZES.iter().enumerate() {
            // SAFETY: the offsets stay within `out` (the sizes add up to N_FLAT_OUTPUTS).
            c.res[k] = unsafe { c.out.as_mut_ptr().add(off) };
            off += size;
        }
        assert_eq!(off, exact::step::N_FLAT_OUTPUTS);
        c
    }

    /// One call; the outputs are in `self.out` (the order of `exact::step::to_flat()`).
    #[inline(always)]
    fn call(&mut self, pt: &Point) -> &[f64; exact::step::N_FLAT_OUTPUTS] {
        self.arg[0] = pt.x.as_ptr();
        self.arg[1] = pt.r.as_ptr();
        self.arg[2] = pt.p.as_ptr();
        self.arg[3] = pt.fd.as_ptr();
        // SAFETY: arg/res/iw/w have the sizes CasADi's work query asked for, the inputs have the
        // sizes of the signature, and every res pointer has room for its output.
        let rc = unsafe {
            (self.f)(
                self.arg.as_mut_ptr(),
                self.res.as_mut_ptr(),
                self.iw.as_mut_ptr(),
                self.w.as_mut_ptr(),
                0,
            )
        };
        debug_assert_eq!(rc, 0);
        &self.out
    }
}

fn casadi_c() -> Casadi {
    Casadi::new(step_exact, step_exact_work)
}

fn casadi_c_fastmath() -> Casadi {
    Casadi::new(step_exact_fastmath, step_exact_fastmath_work)
}

// ---------------------------------------------------------------------------------------------
// finite_diff: the generated primal functions, derivatives by central differences.

/// The law's pieces with chi (50) and alpha_omega' taken by central differences along the flow
/// `w' = [v1, -g e3 + F_d_hat/m + f R1(q) e3/m, K(q) omega, omega' = 0, r']` (alpha_omega does not
/// depend on omega), calling only the generated primal functions `common::f`,
/// `common::alpha_eta2`, `common::alpha_q` and `common::rotors`: what one would write without
/// generated derivatives. 15 generated calls per step.
mod fd {
    use super::{common, lp, lr, lx, Fd, Point, P, R, X};
    use quadtrack::layout::f_d_hat::F_D_HAT;

    /// Step of the inner difference (chi) and of the outer one (alpha_omega'), in seconds along
    /// the flow. Chosen for the smallest error against the generated derivatives (printed by
    /// the setup): nested differences lose about half the digits.
    pub const H_CHI: f64 = 1e-5;
    pub const H_AW: f64 = 2e-4;

    /// (x', r') along the flow at (x, r) with thrust `f`: the plant (1)/(71)
    /// (`quadtrack::plant::rhs`, F_d = F_d_hat) with omega' = 0, and the reference's derivatives
    /// moved down one order (eta1d^(5) = psid''' = 0).
    #[inline(always)]
    fn flow(x: &X, r: &R, p: &P, fd: &Fd, f: f64) -> Point {
        let params = quadtrack::Params::from_array(*p);
        let f_d = fd[F_D_HAT].try_into().expect("F_d_hat has 3 entries");
        let mut xd = quadtrack::plant::rhs(x, f, &[0.0; 3], &params, &f_d, &[0.0; 3]);
        xd[lx::OMEGA].fill(0.0);
        let s = quadtrack::Reference::from_array(r);
        let z = quadtrack::Vector3::zeros();
        let rd = quadtrack::Reference {
            eta1d: [s.eta1d[1], s.eta1d[2], s.eta1d[3], s.eta1d[4], z],
            psid: [s.psid[1], s.psid[2], 0.0],
        }
        .to_array();
        Point {
            x: xd,
            r: rd,
            p: *p,
            fd: *fd,
        }
    }

    #[inline(always)]
    fn shifted(x: &X, r: &R, d: &Point, h: f64) -> (X, R) {
        (
            core::array::from_fn(|i| x[i] + h * d.x[i]),
            core::array::from_fn(|i| r[i] + h * d.r[i]),
        )
    }

    /// alpha_omega (59) with chi (50) by a central difference of the generated alpha_eta2;
    /// also returns the thrust f at the point.
    #[inline(always)]
    pub fn alpha_omega(x: &X, r: &R, p: &P, fdh: &Fd) -> ([f64; 3], f64) {
        let (chi, f) = chi_and_f(x, r, p, fdh);
        let aq = common::alpha_q(x, r, p, fdh).alpha_q;
        let q = &x[lx::Q];
        let (q0, qb) = (q[0], [q[1], q[2], q[3]]);
        let ab = [aq[1], aq[2], aq[3]];
        // (52): z0 = aq0 q0 + ab.qb, zbar = aq0 qb - q0 ab - ab x qb; (59): G2^T zbar = z0 zbar
        let z0 = aq[0] * q0 + ab[0] * qb[0] + ab[1] * qb[1] + ab[2] * qb[2];
        let c = [
            ab[1] * qb[2] - ab[2] * qb[1],
            ab[2] * qb[0] - ab[0] * qb[2],
            ab[0] * qb[1] - ab[1] * qb[0],
        ];
        let k3 = p[lp::K3];
        let aw = core::array::from_fn(|i| -k3 * z0 * (aq[0] * qb[i] - q0 * ab[i] - c[i]) + chi[i]);
        (aw, f)
    }

    /// chi (50) = W(alpha_phi, alpha_theta) [alpha_phi', alpha_theta', psid'], the rates by a
    /// central difference of the generated alpha_eta2 along the flow; and f.
    #[inline(always)]
    pub fn chi_and_f(x: &X, r: &R, p: &P, fdh: &Fd) -> ([f64; 3], f64) {
        let f = common::f(x, r, p, fdh).f;
        let d = flow(x, r, p, fdh, f);
        let h = H_CHI;
        let (xp, rp) = shifted(x, r, &d, h);
        let (xm, rm) = shifted(x, r, &d, -h);
        let ap = common::alpha_eta2(&xp, &rp, p, fdh);
        let am = common::alpha_eta2(&xm, &rm, p, fdh);
        let a = common::alpha_eta2(x, r, p, fdh);
        let rates = [
            (ap.alpha_phi - am.alpha_phi) / (2.0 * h),
            (ap.alpha_theta - am.alpha_theta) / (2.0 * h),
            r[lr::PSID_D1],
        ];
        let (sf, cf) = a.alpha_phi.sin_cos();
        let (st, ct) = a.alpha_theta.sin_cos();
        let chi = [
            rates[0] - st * rates[2],
            cf * rates[1] + ct * sf * rates[2],
            -sf * rates[1] + ct * cf * rates[2],
        ];
        (chi, f)
    }

    /// alpha_omega' by a central difference of [`alpha_omega`] along the flow.
    #[inline(always)]
    pub fn alpha_omega_dot(x: &X, r: &R, p: &P, fdh: &Fd) -> ([f64; 3], [f64; 3], f64) {
        let (aw, f) = alpha_omega(x, r, p, fdh);
        let d = flow(x, r, p, fdh, f);
        let h = H_AW;
        let (xp, rp) = shifted(x, r, &d, h);
        let (xm, rm) = shifted(x, r, &d, -h);
        let (awp, _) = alpha_omega(&xp, &rp, p, fdh);
        let (awm, _) = alpha_omega(&xm, &rm, p, fdh);
        (
            core::array::from_fn(|i| (awp[i] - awm[i]) / (2.0 * h)),
            aw,
            f,
        )
    }

    /// f, tau (63) and the rotor forces (66).
    #[inline(always)]
    pub fn step(x: &X, r: &R, p: &P, fdh: &Fd) -> (f64, [f64; 3], [f64; 4]) {
        let (awd, aw, f) = alpha_omega_dot(x, r, p, fdh);
        let tau = tau_from(x, p, &aw, &awd);
        (f, tau, common::rotors(f, &tau, p).rotors)
    }

    /// tau = -J K4 omega_e + omega x J omega + J alpha_omega' (63).
    #[inline(always)]
    pub fn tau_from(x: &X, p: &P, aw: &[f64; 3], awd: &[f64; 3]) -> [f64; 3] {
        let (w, j, k4) = (&x[lx::OMEGA], &p[lp::J], &p[lp::K4]);
        let jw = [j[0] * w[0], j[1] * w[1], j[2] * w[2]];
        let gyro = [
            w[1] * jw[2] - w[2] * jw[1],
            w[2] * jw[0] - w[0] * jw[2],
            w[0] * jw[1] - w[1] * jw[0],
        ];
        core::array::from_fn(|i| -(j[i] * k4[i] * (w[i] - aw[i])) + gyro[i] + j[i] * awd[i])
    }
}

// ---------------------------------------------------------------------------------------------
// Checks before timing: every alternative computes the same law.

fn check_alternatives(pts: &[Point]) {
    assert!(pts.len() >= 200, "{} golden points", pts.len());
    let (mut c, mut cf) = (casadi_c(), casadi_c_fastmath());
    let mut worst = [0.0_f64; 5];
    for (pt, ip) in pts.iter().zip(independent_points(pts)) {
        let g = exact::step(&pt.x, &pt.r, &pt.p, &pt.fd);
        let flat = g.to_flat();
        worst[0] = worst[0].max(rel_inf(c.call(pt), &flat));
        worst[1] = worst[1].max(rel_inf(cf.call(pt), &flat));
        let n = num_dual(&ip);
        worst[2] = worst[2].max(rel_inf(&n.tau, &g.tau));
        let (f, tau, rot) = fd::step(&pt.x, &pt.r, &pt.p, &pt.fd);
        worst[3] = worst[3].max(rel_inf(&tau, &g.tau).max(rel_inf(&rot, &g.rotors)));
        // The same expression as step's f, through `common::f`; the emitter's passes order each
        // function's operations on its own, so the two may differ in the last bits.
        assert!(
            (f - g.f).abs() <= 1e-14 * g.f.abs(),
            "finite_diff's f is the generated one: {f} vs {}",
            g.f
        );
        let x32 = pt.x.map(|v| v as f32);
        let r32 = pt.r.map(|v| v as f32);
        let p32 = pt.p.map(|v| v as f32);
        let fd32 = pt.fd.map(|v| v as f32);
        let o = exact::step(&x32, &r32, &p32, &fd32);
        worst[4] = worst[4].max(rel_inf(&o.tau.map(f64::from), &g.tau));
    }
    eprintln!(
        "setup: max relative difference to generated_f64 over {} points: casadi_c {:.1e}, \
         casadi_c_fastmath {:.1e}, num_dual tau {:.1e}, finite_diff tau/rotors {:.1e}, \
         generated_f32 tau {:.1e}",
        pts.len(),
        worst[0],
        worst[1],
        worst[2],
        worst[3],
        worst[4]
    );
    assert!(worst[0] <= 1e-12, "casadi_c disagrees: {:e}", worst[0]);
    assert!(
        worst[1] <= 1e-9,
        "casadi_c_fastmath disagrees: {:e}",
        worst[1]
    );
    assert!(worst[2] <= 1e-10, "num_dual disagrees: {:e}", worst[2]);
    assert!(worst[3] <= 1e-4, "finite_diff disagrees: {:e}", worst[3]);
    eprintln!("setup: C built with `{}`", env!("QUADTRACK_CASADI_CFLAGS"));
}

// ---------------------------------------------------------------------------------------------
// The deployable controller.

use quadtrack::flight::{FlightController, Measurement, Status, Step};

/// One golden point as the flight controller sees it: its own controller (the point's
/// parameters), the measurement (the point's state) and the reference sample.
struct FlightPoint {
    ctl: FlightController<f64>,
    meas: Measurement<f64>,
    r: R,
}

#[path = "common/flight_options.rs"]
mod flight_options;
use flight_options::flight_options;

/// A started controller per point (one step taken at the point).
fn flight_points(pts: &[Point], observers: bool) -> Vec<FlightPoint> {
    let options = flight_options(observers);
    pts.iter()
        .map(|pt| {
            let ctl = FlightController::new(&quadtrack::Params::from_array(pt.p), &options)
                .expect("golden parameters are valid");
            let meas = Measurement { x: pt.x };
            let mut fp = FlightPoint { ctl, meas, r: pt.r };
            flight_step(&mut fp);
            fp
        })
        .collect()
}

#[inline(never)]
fn flight_step(fp: &mut FlightPoint) -> Step<f64> {
    fp.ctl.step(&fp.meas, &fp.r)
}

/// Before timing: the state-feedback controller commands the generated step's rotor forces (at
/// F_d_hat = 0: it feeds no estimate) bit for bit where it clamps none, and neither configuration
/// falls back at a golden point.
fn check_flight(pts: &[Point]) {
    let (mut ok, mut saturated) = (0, 0);
    for (pt, mut fp) in pts.iter().zip(flight_points(pts, false)) {
        let s = flight_step(&mut fp);
        match s.status {
            Status::Ok => {
                let g = exact::step(
                    &pt.x,
                    &pt.r,
                    &pt.p,
                    &[0.0; quadtrack::layout::f_d_hat::SIZE],
                );
                assert_eq!(s.command.rotors, g.rotors, "state feedback is the law");
                ok += 1;
            }
            Status::Saturated => saturated += 1,
            Status::Fallback(e) => panic!("state feedback falls back at a golden point: {e}"),
        }
    }
    for mut fp in flight_points(pts, true) {
        let s = flight_step(&mut fp);
        assert!(
            !matches!(s.status, Status::Fallback(_)),
            "observers: {:?}",
            s.status
        );
    }
    eprintln!(
        "setup: flight state feedback = generated step's rotors bit for bit at the {ok} unclamped \
         points ({saturated} clamped)"
    );
}

// ---------------------------------------------------------------------------------------------
// Groups.

fn controller_step(c: &mut Criterion) {
    let pts = shuffled_points();
    check_alternatives(&pts);
    let mut g = c.benchmark_group("controller_step");

    g.bench_function("generated_f64", |b| {
        let mut it = Cycle::new(&pts);
        b.iter(|| keep(generated_f64(black_box(it.next()))))
    });
    g.bench_function("casadi_c", |b| {
        let mut cas = casadi_c();
        let mut it = Cycle::new(&pts);
        b.iter(|| {
            let pt = black_box(it.next());
            black_box(cas.call(pt));
        })
    });
    g.bench_function("casadi_c_fastmath", |b| {
        let mut cas = casadi_c_fastmath();
        let mut it = Cycle::new(&pts);
        b.iter(|| {
            let pt = black_box(it.next());
            black_box(cas.call(pt));
        })
    });
    g.bench_function("generated_f32", |b| {
        let p32 = to_f32(&pts);
        let mut it = Cycle::new(&p32);
        b.iter(|| keep(generated_f32(black_box(it.next()))))
    });
    g.bench_function("controller_api", |b| {
        // Controller::step_array validates its inputs: use the points with the paper's p.
        let paper =
            quadtrack::Controller::new(quadtrack::Params::paper(), quadtrack::Variant::Exact)
                .expect("paper controller");
        let mine: Vec<Point> = pts
            .iter()
            .filter(|p| p.p == *paper.param_array())
            .copied()
            .collect();
        assert!(mine.len() >= 100);
        let mut it = Cycle::new(&mine);
        b.iter(|| {
            let pt = black_box(it.next());
            keep(paper.step_array(&pt.x, &pt.r, &pt.fd).expect("valid point"));
        })
    });
    g.bench_function("num_dual", |b| {
        let ind_pts = independent_points(&pts);
        let mut it = Cycle::new(&ind_pts);
        b.iter(|| keep(num_dual(black_box(it.next()))))
    });
    g.bench_function("finite_diff", |b| {
        let mut it = Cycle::new(&pts);
        b.iter(|| keep(finite_diff(black_box(it.next()))))
    });
    g.finish();
}

fn flight(c: &mut Criterion) {
    let pts = shuffled_points();
    check_flight(&pts);
    flight_group::<false>(c, "flight_step", &pts);
    flight_group::<true>(c, "flight_step_fresh", &pts);
}

/// Writes `src` into `dst` one value at a time, each through `black_box`: the scalar stores of a
/// flight loop that fills its measurement and reference from its sensors and its trajectory just
/// before the step (the compiler cannot merge them into wide stores or hoist them).
#[inline(always)]
fn write_fresh(dst: &mut [f64], src: &[f64]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d = black_box(*s);
    }
}

/// The group `name`: the bare generated step and the flight controller in both configurations,
/// every iteration at the next point. With `FRESH` (`flight_step_fresh`), every iteration first
/// writes the point's state and reference (31 values) into the buffers the step then reads
/// (`write_fresh`), the bare step's included; the parameters are not rewritten (a flight loop
/// sets them once). That is like for like with a flight loop, where the inputs were just
/// written; without it (`flight_step`) they were written long before, so a wide load of the law
/// never waits for a narrow store.
fn flight_group<const FRESH: bool>(c: &mut Criterion, name: &str, pts: &[Point]) {
    let mut g = c.benchmark_group(name);
    g.bench_function("generated_f64", |b| {
        let mut it = Cycle::new(pts);
        let (mut xs, mut rs): (X, R) = (pts[0].x, pts[0].r);
        b.iter(|| {
            if FRESH {
                let pt = it.next();
                write_fresh(&mut xs, &pt.x);
                write_fresh(&mut rs, &pt.r);
                keep(generated_f64_at(black_box(&xs), black_box(&rs), pt));
            } else {
                keep(generated_f64(black_box(it.next())));
            }
        })
    });
    for (name, observers) in [("flight_state_feedback", false), ("flight_observers", true)] {
        g.bench_function(name, |b| {
            let mut fps = flight_points(pts, observers);
            let mut i = 0;
            b.iter(|| {
                let fp = &mut fps[i];
                if FRESH {
                    write_fresh(&mut fp.meas.x, &pts[i].x);
                    write_fresh(&mut fp.r, &pts[i].r);
                }
                keep(flight_step(black_box(fp)));
                i = if i + 1 == pts.len() { 0 } else { i + 1 };
            })
        });
    }
    g.finish();
}

/// The bare generated step at the state `x` and reference `r`, with the point's parameters and
/// disturbance estimate.
#[inline(never)]
fn generated_f64_at(x: &X, r: &R, pt: &Point) -> exact::StepOutput<f64> {
    exact::step(x, r, &pt.p, &pt.fd)
}

/// One group per generated function: the generated code against the same quantity computed by
/// `num_dual` (and by `finite_diff` for the derivatives).
fn functions(c: &mut Criterion) {
    let pts = shuffled_points();
    let ind_pts = independent_points(&pts);
    macro_rules! group {
        ($name:literal, $gen:expr, $nd:expr $(, $fdiff:expr)?) => {{
            let mut g = c.benchmark_group($name);
            g.bench_function("generated_f64", |b| {
                let mut it = Cycle::new(&pts);
                b.iter(|| {
                    let pt: &Point = black_box(it.next());
                    keep($gen(pt));
                })
            });
            g.bench_function("num_dual", |b| {
                let mut it = Cycle::new(&ind_pts);
                b.iter(|| {
                    let pt: &IndependentInputs = black_box(it.next());
                    keep($nd(pt));
                })
            });
            $(
                g.bench_function("finite_diff", |b| {
                    let mut it = Cycle::new(&pts);
                    b.iter(|| {
                        let pt: &Point = black_box(it.next());
                        keep($fdiff(pt));
                    })
                });
            )?
            g.finish();
        }};
    }
    let sig = ind::Sigma::Tanh;
    group!(
        "f",
        |pt: &Point| common::f(&pt.x, &pt.r, &pt.p, &pt.fd),
        |pt: &IndependentInputs| ind::thrust(&ind::omega_big(&pt.x, &pt.r, &pt.p, &pt.fd, sig))
    );
    group!(
        "chi",
        |pt: &Point| common::chi(&pt.x, &pt.r, &pt.p, &pt.fd),
        |pt: &IndependentInputs| ind::chi(&pt.x, &pt.r, &pt.p, &pt.fd, sig),
        |pt: &Point| fd::chi_and_f(&pt.x, &pt.r, &pt.p, &pt.fd)
    );
    group!(
        "alpha_omega",
        |pt: &Point| common::alpha_omega(&pt.x, &pt.r, &pt.p, &pt.fd),
        |pt: &IndependentInputs| ind::alpha_omega(&pt.x, &pt.r, &pt.p, &pt.fd, sig),
        |pt: &Point| fd::alpha_omega(&pt.x, &pt.r, &pt.p, &pt.fd)
    );
    group!(
        "alpha_omega_dot",
        |pt: &Point| exact::alpha_omega_dot(&pt.x, &pt.r, &pt.p, &pt.fd),
        |pt: &IndependentInputs| ind::alpha_omega_dot(&pt.x, &pt.r, &pt.p, &pt.fd, sig),
        |pt: &Point| fd::alpha_omega_dot(&pt.x, &pt.r, &pt.p, &pt.fd)
    );
    group!(
        "tau",
        |pt: &Point| exact::tau(&pt.x, &pt.r, &pt.p, &pt.fd),
        |pt: &IndependentInputs| ind::tau_exact(&pt.x, &pt.r, &pt.p, &pt.fd, sig),
        |pt: &Point| {
            let (awd, aw, _) = fd::alpha_omega_dot(&pt.x, &pt.r, &pt.p, &pt.fd);
            fd::tau_from(&pt.x, &pt.p, &aw, &awd)
        }
    );
}

// ---------------------------------------------------------------------------------------------
// Plant and closed loop.

const H: f64 = 1e-3;

/// The paper scenario's closed loop (Section 6): RK4 at 1 kHz, continuous control.
struct PaperLoop {
    ctl: quadtrack::Controller,
    reference: Trajectory,
    x0: X,
    x: X,
    t: f64,
}

impl PaperLoop {
    fn new() -> Self {
        let ctl = quadtrack::Controller::new(quadtrack::Params::paper(), quadtrack::Variant::Exact)
            .expect("paper controller");
        let q = [0.883, 0.3, -0.2, -0.3];
        let n = q.iter().map(|v: &f64| v * v).sum::<f64>().sqrt();
        let x0 = quadtrack::State {
            eta1: quadtrack::Vector3::new(5.0, 1.0, 1.0),
            v1: quadtrack::Vector3::zeros(),
            q: quadtrack::Vector4::from(q.map(|v| v / n)),
            omega: quadtrack::Vector3::zeros(),
        }
        .to_array();
        PaperLoop {
            ctl,
            reference: Trajectory::paper_helix(),
            x0,
            x: x0,
            t: 0.0,
        }
    }

    /// One RK4 step with the law evaluated at every stage; the quaternion renormalised after it.
    #[inline(always)]
    fn step(&mut self) {
        let zero = [0.0; 3];
        let fd: Fd = [0.0; quadtrack::layout::f_d_hat::SIZE];
        let (ctl, reference) = (&self.ctl, &self.reference);
        let mut rhs = |t: f64, y: &X| {
            let r = reference.sample(t).to_array();
            let o = ctl.step_array(y, &r, &fd).expect("law");
            let tau = [o.tau[0], o.tau[1], o.tau[2]];
            Ok(quadtrack::plant::rhs(
                y,
                o.f,
                &tau,
                ctl.params(),
                &zero,
                &zero,
            ))
        };
        let mut y = integrate::rk4_step(&mut rhs, self.t, &self.x, H).expect("rk4");
        let n = y[lx::Q].iter().map(|v| v * v).sum::<f64>().sqrt();
        for v in &mut y[lx::Q] {
            *v /= n;
        }
        self.x = y;
        self.t += H;
    }

    fn restart(&mut self) {
        self.x = self.x0;
        self.t = 0.0;
    }
}

fn plant_and_sim(c: &mut Criterion) {
    let pts = shuffled_points();
    let zero = [0.0; 3];
    let mut g = c.benchmark_group("plant_step");
    g.bench_function("rk4", |b| {
        // the law's output at each point, held over the step
        let inputs: Vec<(Point, f64, [f64; 3])> = pts
            .iter()
            .map(|pt| {
                let o = exact::step(&pt.x, &pt.r, &pt.p, &pt.fd);
                (*pt, o.f, o.tau)
            })
            .collect();
        let mut it = Cycle::new(&inputs);
        b.iter(|| {
            let (pt, f, tau) = black_box(it.next());
            let params = quadtrack::Params::from_array(pt.p);
            let mut rhs =
                |_t: f64, y: &X| Ok(quadtrack::plant::rhs(y, *f, tau, &params, &zero, &zero));
            black_box(integrate::rk4_step(&mut rhs, 0.0, &pt.x, H).expect("rk4"))
        })
    });
    g.finish();

    let mut g = c.benchmark_group("sim_step");
    g.bench_function("paper_rk4_continuous", |b| {
        let mut sim = PaperLoop::new();
        b.iter(|| {
            if sim.t >= 100.0 {
                sim.restart();
            }
            sim.step();
            black_box(&sim.x);
        })
    });
    g.finish();

    let mut g = c.benchmark_group("paper_scenario");
    g.sample_size(10);
    g.bench_function("100s_rk4_1khz", |b| {
        let mut sim = PaperLoop::new();
        b.iter(|| {
            sim.restart();
            for _ in 0..100_000 {
                sim.step();
            }
            black_box(&sim.x);
        })
    });
    g.finish();
}

// ---------------------------------------------------------------------------------------------
// Batch throughput: scalar vs SIMD lanes through the same generic emission.

const BATCH: usize = 1024;

/// Structure-of-arrays packing of `BATCH` states into lanes of `L`.
struct Packed<L> {
    x: Vec<[L; lx::SIZE]>,
    r: Vec<[L; lr::SIZE]>,
    p: Vec<[L; lp::SIZE]>,
    fd: Vec<[L; quadtrack::layout::f_d_hat::SIZE]>,
}

fn pack<L: Copy, const N: usize>(pts: &[Point], lane: impl Fn([f64; N]) -> L) -> Packed<L> {
    fn field<L, const N: usize, const K: usize>(
        chunk: &[Point],
        get: impl Fn(&Point) -> [f64; K],
        lane: &impl Fn([f64; N]) -> L,
    ) -> [L; K] {
        core::array::from_fn(|i| lane(core::array::from_fn(|l| get(&chunk[l])[i])))
    }
    let chunks = pts.chunks_exact(N);
    Packed {
        x: chunks.clone().map(|c| field(c, |p| p.x, &lane)).collect(),
        r: chunks.clone().map(|c| field(c, |p| p.r, &lane)).collect(),
        p: chunks.clone().map(|c| field(c, |p| p.p, &lane)).collect(),
        fd: chunks.map(|c| field(c, |p| p.fd, &lane)).collect(),
    }
}

/// f, tau and the rotor forces of a batch, as lanes.
struct BatchOut<L> {
    f: Vec<L>,
    tau: Vec<[L; 3]>,
    rotors: Vec<[L; 4]>,
}

fn run_batch<L: quadtrack_scalar::Scalar>(inp: &Packed<L>, out: &mut BatchOut<L>) {
    for k in 0..inp.x.len() {
        let o = exact::step(&inp.x[k], &inp.r[k], &inp.p[k], &inp.fd[k]);
        out.f[k] = o.f;
        out.tau[k] = o.tau;
        out.rotors[k] = o.rotors;
    }
}

fn batch_out<L: Copy>(n: usize, zero: L) -> BatchOut<L> {
    BatchOut {
        f: vec![zero; n],
        tau: vec![[zero; 3]; n],
        rotors: vec![[zero; 4]; n],
    }
}

fn batch(c: &mut Criterion) {
    let pts = drawn_points(BATCH);
    let s = pack::<f64, 1>(&pts, |a| a[0]);
    let v4 = pack::<f64x4, 4>(&pts, f64x4::from);
    let v8 = pack::<f64x8, 8>(&pts, f64x8::from);
    // The lanes compute the scalar law (to a few ulp of the vectorised libm).
    let mut os = batch_out(BATCH, 0.0);
    run_batch(&s, &mut os);
    let mut o4 = batch_out(BATCH / 4, f64x4::ZERO);
    run_batch(&v4, &mut o4);
    let mut o8 = batch_out(BATCH / 8, f64x8::ZERO);
    run_batch(&v8, &mut o8);
    let mut worst = (0.0_f64, 0.0_f64);
    for i in 0..BATCH {
        let t4 = o4.tau[i / 4].map(|v| v.to_array()[i % 4]);
        let t8 = o8.tau[i / 8].map(|v| v.to_array()[i % 8]);
        worst.0 = worst.0.max(rel_inf(&t4, &os.tau[i]));
        worst.1 = worst.1.max(rel_inf(&t8, &os.tau[i]));
    }
    eprintln!(
        "setup: batch tau, max relative difference to scalar: f64x4 {:.1e}, f64x8 {:.1e}",
        worst.0, worst.1
    );
    assert!(worst.0 <= 1e-9 && worst.1 <= 1e-9);

    let mut g = c.benchmark_group("batch_1024");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function("generated_f64", |b| {
        b.iter(|| run_batch(black_box(&s), black_box(&mut os)))
    });
    g.bench_function("simd_f64x4", |b| {
        b.iter(|| run_batch(black_box(&v4), black_box(&mut o4)))
    });
    g.bench_function("simd_f64x8", |b| {
        b.iter(|| run_batch(black_box(&v8), black_box(&mut o8)))
    });
    g.finish();
}

/// `QUADTRACK_INTERLEAVED=ROUNDS`: before criterion, times the `controller_step` alternatives
/// in interleaved rounds (each round: 2000 calls of each, in turn; `QUADTRACK_INTERLEAVED_CALLS`
/// sets another number) and prints, per alternative,
/// the fastest round and the median round, and the ratios to `casadi_c` of the fastest rounds.
/// On a shared machine the fastest round is the least disturbed one, and interleaving puts every
/// alternative under the same load, so these ratios are stable where criterion's are not.
fn interleaved() {
    let env = |name: &str| {
        std::env::var(name)
            .ok()
            .and_then(|v| v.parse::<usize>().ok())
    };
    let Some(rounds) = env("QUADTRACK_INTERLEAVED") else {
        return;
    };
    let pts = shuffled_points();
    let (mut c, mut cf) = (casadi_c(), casadi_c_fastmath());
    let calls = env("QUADTRACK_INTERLEAVED_CALLS").unwrap_or(2000);
    let round = |pts: &[Point], f: &mut dyn FnMut(&Point)| -> f64 {
        let t = std::time::Instant::now();
        for k in 0..calls {
            f(black_box(&pts[k % pts.len()]));
        }
        t.elapsed().as_secs_f64() * 1e9 / calls as f64
    };
    let names = [
        "generated_f64",
        "casadi_c",
        "casadi_c_fastmath",
        "generated_f32",
        "flight_state_feedback",
        "flight_observers",
    ];
    let p32 = to_f32(&pts);
    let mut flights = [flight_points(&pts, false), flight_points(&pts, true)];
    let mut times: Vec<Vec<f64>> = vec![Vec::with_capacity(rounds); names.len()];
    let mut i32 = 0usize;
    for _ in 0..rounds {
        times[0].push(round(&pts, &mut |pt| {
            black_box(generated_f64(pt));
        }));
        times[1].push(round(&pts, &mut |pt| {
            black_box(c.call(pt));
        }));
        times[2].push(round(&pts, &mut |pt| {
            black_box(cf.call(pt));
        }));
        times[3].push(round(&pts, &mut |_| {
            black_box(generated_f32(black_box(&p32[i32 % p32.len()])));
            i32 += 1;
        }));
        for (k, fps) in flights.iter_mut().enumerate() {
            let mut i = 0;
            times[4 + k].push(round(&pts, &mut |_| {
                let n = fps.len();
                keep(flight_step(black_box(&mut fps[i % n])));
                i += 1;
            }));
        }
    }
    let stats: Vec<(f64, f64)> = times
        .iter_mut()
        .map(|t| {
            t.sort_by(f64::total_cmp);
            (t[0], t[t.len() / 2])
        })
        .collect();
    for (n, (min, med)) in names.iter().zip(&stats) {
        eprintln!(
            "interleaved: {n:<21} fastest round {min:7.1} ns  median round {med:7.1} ns  \
             fastest / casadi_c {:.3}  fastest / casadi_c_fastmath {:.3}  fastest / generated_f64 {:.3}",
            min / stats[1].0,
            min / stats[2].0,
            min / stats[0].0
        );
    }
    peers_interleaved(&pts, &p32, rounds, calls);
}

// ---------------------------------------------------------------------------------------------
// The SymForce peer (benches/peers/symforce): the same law derived and generated by SymForce.

/// One alternative of the peer comparison: a call at the i-th point (f64 points and their f32
/// roundings), its result kept observable; boxed, so that an alternative may own its state
/// (CasADi's work arrays).
type PeerFn = Box<dyn FnMut(&Point, &P32)>;

macro_rules! peer {
    ($f:expr, f64) => {
        Box::new(|pt: &Point, _: &P32| keep($f(&pt.x, &pt.r, &pt.p, &pt.fd))) as PeerFn
    };
    ($f:expr, f32) => {
        Box::new(|_: &Point, q: &P32| keep($f(&q.0, &q.1, &q.2, &q.3))) as PeerFn
    };
}

/// The alternatives of each peer group: our generated code, SymForce's C++ (`-O3`, the native
/// build's `-march`), SymForce's Rust from the patched printer (as emitted it is wrong,
/// tests/symforce.rs), in f64 and f32; in the whole step also CasADi's C (f64 only) and SymForce's C++ with the derivatives as
/// Jacobian times the flow (`symforce_cpp_jacobian_*`).
fn peer_groups() -> Vec<(&'static str, Vec<(&'static str, PeerFn)>)> {
    use quadtrack_peer_symforce::{cpp, rust_patched as rsp};
    let mut cas = casadi_c();
    let step = vec![
        // The out-of-line steps of the other groups, the functions count-ops counts.
        (
            "generated_f64",
            Box::new(|pt: &Point, _: &P32| keep(generated_f64(pt))) as PeerFn,
        ),
        (
            "casadi_c",
            Box::new(move |pt: &Point, _: &P32| keep(cas.call(pt))) as PeerFn,
        ),
        ("symforce_cpp_f64", peer!(cpp::step_f64, f64)),
        ("symforce_rust_patched_f64", peer!(rsp::step_f64, f64)),
        (
            "symforce_cpp_jacobian_f64",
            peer!(cpp::step_jacobian_f64, f64),
        ),
        (
            "generated_f32",
            Box::new(|_: &Point, q: &P32| keep(generated_f32(q))) as PeerFn,
        ),
        ("symforce_cpp_f32", peer!(cpp::step_f32, f32)),
        ("symforce_rust_patched_f32", peer!(rsp::step_f32, f32)),
        (
            "symforce_cpp_jacobian_f32",
            peer!(cpp::step_jacobian_f32, f32),
        ),
    ];
    macro_rules! function {
        ($name:literal, $ours:path, $cpp64:path, $cpp32:path, $rs64:path, $rs32:path) => {
            (
                $name,
                vec![
                    ("generated_f64", peer!($ours, f64)),
                    ("symforce_cpp_f64", peer!($cpp64, f64)),
                    ("symforce_rust_patched_f64", peer!($rs64, f64)),
                    ("generated_f32", peer!($ours, f32)),
                    ("symforce_cpp_f32", peer!($cpp32, f32)),
                    ("symforce_rust_patched_f32", peer!($rs32, f32)),
                ],
            )
        };
    }
    vec![
        ("peer_step", step),
        function!(
            "peer_chi",
            common::chi,
            cpp::chi_f64,
            cpp::chi_f32,
            rsp::chi_f64,
            rsp::chi_f32
        ),
        function!(
            "peer_alpha_omega_dot",
            exact::alpha_omega_dot,
            cpp::alpha_omega_dot_f64,
            cpp::alpha_omega_dot_f32,
            rsp::alpha_omega_dot_f64,
            rsp::alpha_omega_dot_f32
        ),
        function!(
            "peer_tau",
            exact::tau,
            cpp::tau_f64,
            cpp::tau_f32,
            rsp::tau_f64,
            rsp::tau_f32
        ),
    ]
}

/// Before timing: the peer's C++ and Rust compute the generated step (f64: within 1e-12,
/// tests/symforce.rs's tolerance; f32: within the tests' F32_TOL of the f64 step).
fn check_peers(pts: &[Point]) {
    use quadtrack_peer_symforce::{cpp, rust_patched as rsp};
    type F64 = fn(&X, &R, &P, &Fd) -> [f64; exact::step::N_FLAT_OUTPUTS];
    type F32 = fn(
        &[f32; lx::SIZE],
        &[f32; lr::SIZE],
        &[f32; lp::SIZE],
        &[f32; quadtrack::layout::f_d_hat::SIZE],
    ) -> [f32; exact::step::N_FLAT_OUTPUTS];
    let f64s: [(&str, F64); 3] = [
        ("cpp_f64", cpp::step_f64),
        ("rust_patched_f64", rsp::step_f64),
        ("cpp_jacobian_f64", cpp::step_jacobian_f64),
    ];
    let f32s: [(&str, F32); 3] = [
        ("cpp_f32", cpp::step_f32),
        ("rust_patched_f32", rsp::step_f32),
        ("cpp_jacobian_f32", cpp::step_jacobian_f32),
    ];
    let mut worst = [0.0_f64; 6];
    for pt in pts {
        let g = exact::step(&pt.x, &pt.r, &pt.p, &pt.fd).to_flat();
        let (x, r, p, fd) = (
            pt.x.map(|v| v as f32),
            pt.r.map(|v| v as f32),
            pt.p.map(|v| v as f32),
            pt.fd.map(|v| v as f32),
        );
        for (k, (_, f)) in f64s.iter().enumerate() {
            worst[k] = worst[k].max(rel_inf(&f(&pt.x, &pt.r, &pt.p, &pt.fd), &g));
        }
        for (k, (_, f)) in f32s.iter().enumerate() {
            worst[3 + k] = worst[3 + k].max(rel_inf(&f(&x, &r, &p, &fd).map(f64::from), &g));
        }
    }
    let names = f64s.iter().map(|a| a.0).chain(f32s.iter().map(|a| a.0));
    let figures: Vec<String> = names
        .zip(worst)
        .map(|(n, w)| format!("{n} {w:.1e}"))
        .collect();
    eprintln!(
        "setup: SymForce against generated_f64 over {} points: {}; C++ built with `{}`",
        pts.len(),
        figures.join(", "),
        quadtrack_peer_symforce::CXXFLAGS
    );
    assert!(
        worst[..3].iter().all(|w| *w <= 1e-12),
        "SymForce f64 disagrees: {worst:?}"
    );
    assert!(
        worst[3..].iter().all(|w| *w <= F32_TOL),
        "SymForce f32 disagrees: {worst:?}"
    );
}

/// Groups `peer_step`, `peer_chi`, `peer_alpha_omega_dot`, `peer_tau`: every alternative of
/// `peer_groups` at the same shuffled golden points.
fn peers(c: &mut Criterion) {
    let pts = shuffled_points();
    check_peers(&pts);
    let p32 = to_f32(&pts);
    for (group, alts) in peer_groups() {
        let mut g = c.benchmark_group(group);
        for (name, mut f) in alts {
            g.bench_function(name, |b| {
                let mut i = 0;
                b.iter(|| {
                    f(black_box(&pts[i]), black_box(&p32[i]));
                    i = if i + 1 == pts.len() { 0 } else { i + 1 };
                })
            });
        }
        g.finish();
    }
}

/// With `QUADTRACK_INTERLEAVED=ROUNDS`: the peer groups in interleaved rounds too (as
/// `interleaved`: each round `QUADTRACK_INTERLEAVED_CALLS` calls of each alternative in turn),
/// printing each alternative's fastest and median round and the fastest against our generated
/// code of the same precision.
fn peers_interleaved(pts: &[Point], p32: &[P32], rounds: usize, calls: usize) {
    for (group, mut alts) in peer_groups() {
        let mut times: Vec<Vec<f64>> = vec![Vec::with_capacity(rounds); alts.len()];
        for _ in 0..rounds {
            for (k, (_, f)) in alts.iter_mut().enumerate() {
                let t = std::time::Instant::now();
                for i in 0..calls {
                    let j = i % pts.len();
                    f(black_box(&pts[j]), black_box(&p32[j]));
                }
                times[k].push(t.elapsed().as_secs_f64() * 1e9 / calls as f64);
            }
        }
        let fastest: Vec<(f64, f64)> = times
            .iter_mut()
            .map(|t| {
                t.sort_by(f64::total_cmp);
                (t[0], t[t.len() / 2])
            })
            .collect();
        let ours = |name: &str| {
            let base = if name.ends_with("f32") {
                "generated_f32"
            } else {
                "generated_f64"
            };
            alts.iter()
                .position(|a| a.0 == base)
                .map(|k| fastest[k].0)
                .expect("generated")
        };
        for ((name, _), (min, med)) in alts.iter().zip(&fastest) {
            eprintln!(
                "interleaved {group}: {name:<28} fastest round {min:8.1} ns  median round {med:8.1} ns  \
                 generated (same precision) / this {:.3}",
                ours(name) / min
            );
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    targets = controller_step, flight, functions, plant_and_sim, batch, peers
}
fn main() {
    interleaved();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
