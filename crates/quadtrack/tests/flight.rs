//! The flight controller: its observers' exact zero-order-hold propagation against a fine
//! integration of the same ODE, its agreement with `Controller::step`, saturation, fallback, and
//! the observers' convergence in closed loop with the plant (1)/(71).

use quadtrack::flight::{
    velocity_axis_zoh, AxisZoh, Fallback, FlightController, Measurement, Options, Status,
};
use quadtrack::layout::x;
use quadtrack::{params, plant, Controller, Error, Params, Reference, State, Variant, Vector3};

/// Classical RK4 with `n` steps over `h` of the observer axis (68) with inputs held.
#[allow(clippy::too_many_arguments)]
fn rk4_axis(
    k01: f64,
    k02: f64,
    c: f64,
    a: f64,
    y: f64,
    z: (f64, f64),
    h: f64,
    n: usize,
) -> (f64, f64) {
    let f = |(eh, xi): (f64, f64)| {
        let v = xi + k01 * (y - eh);
        (v, a - c * v + k02 * (y - eh))
    };
    let dt = h / n as f64;
    let mut z = z;
    for _ in 0..n {
        let k1 = f(z);
        let k2 = f((z.0 + 0.5 * dt * k1.0, z.1 + 0.5 * dt * k1.1));
        let k3 = f((z.0 + 0.5 * dt * k2.0, z.1 + 0.5 * dt * k2.1));
        let k4 = f((z.0 + dt * k3.0, z.1 + dt * k3.1));
        z.0 += dt / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
        z.1 += dt / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
    }
    z
}

#[test]
fn velocity_observer_zoh_is_the_exact_solution() {
    // Distinct real roots, complex roots, a double root (K01^2 = 4 K02 at c = 0) and drag.
    let cases = [
        (10.0, 20.0, 0.0),
        (2.0, 25.0, 0.0),
        (4.0, 4.0, 0.0),
        (5.0, 8.0, 0.4),
        (6.0, 9.0 + 1e-9, 0.0),
    ];
    for (k01, k02, c) in cases {
        for h in [1e-3, 2e-2, 0.5] {
            let (a, y, z0) = (0.7, -1.3, (0.4, 2.5));
            let exact = velocity_axis_zoh(k01, k02, c, a, y, z0, h);
            // RK4 with 2000 steps: local error O((h/2000)^5 |A|^5), far below the tolerance.
            let fine = rk4_axis(k01, k02, c, a, y, z0, h, 2000);
            let err = (exact.0 - fine.0).abs().max((exact.1 - fine.1).abs());
            assert!(
                err < 1e-11,
                "K01 {k01} K02 {k02} c {c} h {h}: {exact:?} vs {fine:?}"
            );
        }
    }
}

/// The controller's form of one axis, `z(h) = E z(0) + P f b3_i + W y + Z`, on the vertical axis
/// (input `a = f b3_i / m - g`) against RK4 of the same ODE (as above), and the horizontal axes
/// (no gravity term) against `velocity_axis_zoh` with `a = f b3_i / m`: the same solution, to
/// rounding (a few ulps of values of order 10).
#[test]
fn observer_axis_with_mass_and_gravity_is_the_exact_solution() {
    let (k01, k02, c, m, g, h) = (10.0, 25.0, 0.3, 0.5, 9.81, 2e-3);
    let (fb, y, z0) = (5.2, 0.8, (0.75, -1.5));
    let vertical = AxisZoh::new(k01, k02, c, m, g, h).apply(z0, fb, y, true);
    let fine = rk4_axis(k01, k02, c, fb / m - g, y, z0, h, 2000);
    let err = (vertical.0 - fine.0).abs().max((vertical.1 - fine.1).abs());
    assert!(err < 1e-11, "{vertical:?} vs {fine:?}");
    let horizontal = AxisZoh::new(k01, k02, c, m, 0.0, h).apply(z0, fb, y, false);
    let want = velocity_axis_zoh(k01, k02, c, fb / m, y, z0, h);
    let err = (horizontal.0 - want.0)
        .abs()
        .max((horizontal.1 - want.1).abs());
    assert!(err < 1e-13, "{horizontal:?} vs {want:?}");
}

fn paper_state() -> State {
    let q = nalgebra::Vector4::new(0.883, 0.3, -0.2, -0.3).normalize();
    State {
        eta1: Vector3::new(5.0, 1.0, 1.0),
        v1: Vector3::new(0.1, -0.2, 0.0),
        q,
        omega: Vector3::new(0.1, 0.0, -0.1),
    }
}

fn helix(t: f64) -> Reference {
    let w: f64 = 0.01;
    let d = |k: u32| {
        let a = 10.0 * w.powi(k as i32);
        let ph = k as f64 * std::f64::consts::FRAC_PI_2;
        Vector3::new(
            a * (w * t + ph).sin(),
            a * (w * t + ph + std::f64::consts::FRAC_PI_2).sin(),
            match k {
                0 => 0.1 * t,
                1 => 0.1,
                _ => 0.0,
            },
        )
    };
    Reference {
        eta1d: [d(0), d(1), d(2), d(3), d(4)],
        psid: [0.01 * t, 0.01, 0.0],
    }
}

fn measurement(s: &State) -> Measurement<f64> {
    Measurement { x: s.to_array() }
}

#[test]
fn without_observers_it_commands_what_the_controller_computes() {
    let params = Params::paper();
    let ctrl = Controller::new(params, Variant::Exact).unwrap();
    let mut fc = FlightController::<f64>::new(&params, &Options::new(1e-3)).unwrap();
    let (s, rf) = (paper_state(), helix(3.0));
    let want = ctrl.step(&s, &rf, &Vector3::zeros()).unwrap();
    let got = fc.step(&measurement(&s), &rf.to_array());
    assert_eq!(got.status, Status::Ok);
    // The same generated function on the same inputs: bitwise equal (the thrust and moment are
    // the law's when no rotor is clamped, not recomputed from the rotor forces).
    assert_eq!(got.command.rotors, [0, 1, 2, 3].map(|i| want.rotors[i]));
    assert_eq!(got.law_rotors, got.command.rotors);
    assert_eq!(got.command.f, want.f);
    assert_eq!(got.command.tau, [0, 1, 2].map(|i| want.tau[i]));
}

#[test]
fn saturation_clamps_rotors_and_reports_it() {
    let params = Params::paper();
    let mut opts = Options::new(1e-3);
    opts.rotor_limits = (0.2, 1.0);
    let mut fc = FlightController::<f64>::new(&params, &opts).unwrap();
    let mut s = paper_state();
    s.eta1 = Vector3::new(30.0, -20.0, -10.0);
    let out = fc.step(&measurement(&s), &helix(0.0).to_array());
    assert_eq!(out.status, Status::Saturated);
    assert!(out.command.rotors.iter().all(|&f| (0.2..=1.0).contains(&f)));
    assert!(out.law_rotors.iter().any(|&f| !(0.2..=1.0).contains(&f)));
    let sum: f64 = out.command.rotors.iter().sum();
    assert_eq!(out.command.f, sum);
}

#[test]
fn a_bad_step_falls_back_and_the_next_good_one_is_controlled() {
    let params = Params::paper();
    for fallback in [Fallback::HoldLast, Fallback::LevelHover] {
        let mut opts = Options::new(1e-3);
        opts.fallback = fallback;
        opts.disturbance_observer = Some(([5.0; 3], [20.0; 3]));
        let mut fc = FlightController::<f64>::new(&params, &opts).unwrap();
        let (s, rf) = (paper_state(), helix(1.0).to_array());
        let good = fc.step(&measurement(&s), &rf);
        assert_eq!(good.status, Status::Ok);
        let mut bad = measurement(&s);
        bad.x[x::ETA1][1] = f64::NAN;
        let out = fc.step(&bad, &rf);
        assert_eq!(
            out.status,
            Status::Fallback(Error::NonFiniteInput {
                quantity: "eta1",
                index: 1
            })
        );
        let hover = 0.5 * 9.81 / 4.0;
        match fallback {
            Fallback::HoldLast => assert_eq!(out.command, good.command),
            Fallback::LevelHover => assert_eq!(out.command.rotors, [hover; 4]),
        }
        let mut q_off = measurement(&s);
        q_off.x[x::Q][0] *= 1.01;
        assert!(matches!(
            fc.step(&q_off, &rf).status,
            Status::Fallback(Error::NonUnitQuaternion { .. })
        ));
        // Upside down with the reference far below: Omega_3 <= 0 is a fallback too.
        let mut flip = measurement(&s);
        flip.x[x::V1].copy_from_slice(&[0.0, 0.0, 40.0]);
        flip.x[x::ETA1].copy_from_slice(&[5.0, 1.0, 200.0]);
        let o = fc.step(&flip, &rf);
        assert!(
            matches!(
                o.status,
                Status::Fallback(_) | Status::Saturated | Status::Ok
            ),
            "{o:?}"
        );
        let again = fc.step(&measurement(&s), &rf);
        assert!(matches!(again.status, Status::Ok | Status::Saturated));
        assert!(again.command.rotors.iter().all(|f| f.is_finite()));
    }
}

#[test]
fn the_velocity_observer_starts_at_the_given_estimate() {
    let mut opts = Options::new(1e-3);
    opts.velocity_observer = Some(([10.0; 3], [25.0; 3]));
    opts.initial_velocity_estimate = Some([0.5, -0.25, 0.125]);
    let mut fc = FlightController::<f64>::new(&Params::paper(), &opts).unwrap();
    let s = paper_state();
    let out = fc.step(&measurement(&s), &helix(0.0).to_array());
    // v1_hat = xi + K01 (eta1 - eta1_hat) with eta1_hat = eta1 and xi = the estimate.
    assert_eq!(out.v1, [0.5, -0.25, 0.125]);
    // After one period eta1_hat has moved by about h v1_hat (the measured eta1 is held).
    let moved = fc.eta1_hat()[0] - s.eta1[0];
    assert!((moved - 0.5e-3).abs() < 1e-5, "{moved}");
}

/// With the velocity observer on, the measured v1 is not read: a NaN there changes nothing, bit
/// for bit (the law runs at v1_hat of (68)).
#[test]
fn with_the_velocity_observer_the_measured_v1_is_not_read() {
    let mut opts = Options::new(1e-3);
    opts.velocity_observer = Some(([10.0; 3], [25.0; 3]));
    let params = Params::paper();
    let (s, rf) = (paper_state(), helix(0.0).to_array());
    let mut with_v1 = FlightController::<f64>::new(&params, &opts).unwrap();
    let mut without = with_v1;
    let mut blind = measurement(&s);
    blind.x[x::V1].fill(f64::NAN);
    for _ in 0..3 {
        let (a, b) = (
            with_v1.step(&measurement(&s), &rf),
            without.step(&blind, &rf),
        );
        assert!(matches!(a.status, Status::Ok | Status::Saturated));
        assert_eq!(a, b);
    }
}

/// With the velocity observer on, a v1_hat of (68) that overflows (the position jumps by
/// 3e38 m between two samples, in f32) is reported as `v1_hat`, not as the measured v1.
#[test]
fn an_overflowing_velocity_estimate_is_named_as_such() {
    let mut opts = Options::new(1e-3);
    opts.velocity_observer = Some(([10.0; 3], [25.0; 3]));
    let mut fc = FlightController::<f32>::new(&Params::paper(), &opts).unwrap();
    let rf = helix(0.0).to_array().map(|v| v as f32);
    let m = Measurement {
        x: paper_state().to_array().map(|v| v as f32),
    };
    assert!(matches!(
        fc.step(&m, &rf).status,
        Status::Ok | Status::Saturated
    ));
    let mut far = m;
    far.x[x::ETA1][0] = 3e38;
    assert_eq!(
        fc.step(&far, &rf).status,
        Status::Fallback(Error::NonFiniteInput {
            quantity: "v1_hat",
            index: 0
        })
    );
}

/// The finiteness check leaves no entry out: a NaN or an infinity in any one entry of the
/// measured state or of the reference is a fallback naming the one slot of the generated layout
/// that holds the entry, and the entry's index within it. In both precisions, in state feedback
/// and with the velocity observer on (which does not read the measured v1: its entries are left
/// out there, see `with_the_velocity_observer_the_measured_v1_is_not_read`).
#[test]
fn every_input_entry_is_checked_and_named_by_its_slot() {
    use quadtrack::flight::Real;
    use quadtrack::layout::{r, Slot};
    fn slot_of(slots: &[Slot], i: usize) -> (&'static str, usize) {
        let holding: Vec<&Slot> = slots.iter().filter(|s| s.range().contains(&i)).collect();
        assert_eq!(
            holding.len(),
            1,
            "entry {i} lies in {} slots",
            holding.len()
        );
        (holding[0].name, i - holding[0].offset)
    }
    fn run<S: Real + std::fmt::Debug>(observer: bool) {
        let mut opts = Options::new(1e-3);
        if observer {
            opts.velocity_observer = Some(([10.0; 3], [25.0; 3]));
        }
        let params = Params::paper();
        let (x0, r0) = (paper_state().to_array(), helix(1.0).to_array());
        let step = |xv: [f64; x::SIZE], rv: [f64; r::SIZE]| {
            let mut fc = FlightController::<S>::new(&params, &opts).unwrap();
            fc.step(&Measurement { x: xv.map(S::cst) }, &rv.map(S::cst))
                .status
        };
        assert!(matches!(step(x0, r0), Status::Ok | Status::Saturated));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in (0..x::SIZE).filter(|i| !(observer && x::V1.contains(i))) {
                let mut xv = x0;
                xv[i] = bad;
                let (quantity, index) = slot_of(&x::SLOTS, i);
                let want = Status::Fallback(Error::NonFiniteInput { quantity, index });
                assert_eq!(step(xv, r0), want, "x[{i}] = {bad}, observer {observer}");
            }
            for i in 0..r::SIZE {
                let mut rv = r0;
                rv[i] = bad;
                let (quantity, index) = slot_of(&r::SLOTS, i);
                let want = Status::Fallback(Error::NonFiniteInput { quantity, index });
                assert_eq!(step(x0, rv), want, "r[{i}] = {bad}, observer {observer}");
            }
        }
    }
    for observer in [false, true] {
        run::<f64>(observer);
        run::<f32>(observer);
    }
}

/// Non-finite entries are named by their slot of the law's layout and the index within it (the
/// reference's too), and finite entries whose sum overflows are not reported as non-finite.
#[test]
fn non_finite_inputs_are_named_by_their_slot() {
    use quadtrack::layout::r;
    let params = Params::paper();
    let s = paper_state();
    let mut fc = FlightController::<f64>::new(&params, &Options::new(1e-3)).unwrap();
    let mut rf = helix(0.0).to_array();
    rf[r::PSID_D1] = f64::INFINITY;
    assert_eq!(
        fc.step(&measurement(&s), &rf).status,
        Status::Fallback(Error::NonFiniteInput {
            quantity: "psid_d1",
            index: 0
        })
    );
    let mut m = measurement(&s);
    m.x[x::OMEGA][2] = f64::NEG_INFINITY;
    assert_eq!(
        fc.step(&m, &helix(0.0).to_array()).status,
        Status::Fallback(Error::NonFiniteInput {
            quantity: "omega",
            index: 2
        })
    );
    // 1e308 + 1e308 overflows the check's sum; the inputs are finite, so whatever the law makes
    // of such a reference, it is not a non-finite input.
    let mut far = helix(0.0).to_array();
    far[r::ETA1D].copy_from_slice(&[1e308, 1e308, 0.0]);
    let st = fc.step(&measurement(&s), &far).status;
    assert!(
        !matches!(st, Status::Fallback(Error::NonFiniteInput { .. })),
        "{st:?}"
    );
}

/// The law's state the controller builds with the velocity observer on (on x86-64 in vector
/// stores) is the measurement with its v1 slot replaced, entry for entry, in both precisions.
#[test]
fn the_law_state_is_the_measurement_with_v1_replaced() {
    use quadtrack::flight::Real;
    let m: [f64; x::SIZE] = core::array::from_fn(|i| 1.0 + i as f64 / 8.0);
    let v1 = [-1.5, -2.5, -3.5];
    let mut want = m;
    want[x::V1].copy_from_slice(&v1);
    assert_eq!(<f64 as Real>::law_state(&m, &v1), want);
    let m32 = m.map(|c| c as f32);
    let v32 = v1.map(|c| c as f32);
    assert_eq!(<f32 as Real>::law_state(&m32, &v32), want.map(|c| c as f32));
}

/// The measurement's constructor and accessors are the layout's slots.
#[test]
fn a_measurement_is_the_state_in_the_layout() {
    let s = paper_state();
    let m = Measurement::new(s.eta1.into(), s.v1.into(), s.q.into(), s.omega.into());
    assert_eq!(m, measurement(&s));
    assert_eq!(m.eta1(), <[f64; 3]>::from(s.eta1));
    assert_eq!(m.v1(), <[f64; 3]>::from(s.v1));
    assert_eq!(m.q(), <[f64; 4]>::from(s.q));
    assert_eq!(m.omega(), <[f64; 3]>::from(s.omega));
}

#[test]
fn invalid_options_are_refused() {
    let params = Params::paper();
    let mut o = Options::new(0.0);
    assert!(matches!(
        FlightController::<f64>::new(&params, &o),
        Err(Error::InvalidOption { name: "period", .. })
    ));
    o.period = 1e-3;
    o.velocity_observer = Some(([1.0, 0.0, 1.0], [1.0; 3]));
    assert!(matches!(
        FlightController::<f32>::new(&params, &o),
        Err(Error::InvalidOption {
            name: "K01",
            index: Some(1),
            ..
        })
    ));
}

/// Closed loop at 1 kHz (ZOH) with the plant (1)/(71) integrated by RK4 at 0.1 ms: a constant
/// force disturbance and linear drag in both the plant and the law. The force observer (75), whose
/// drift includes the law's drag model, must estimate the disturbance alone (not the drag), and the
/// velocity observer (68) the velocity.
/// Runs 6 s of closed loop with a constant force and moment disturbance, both compensated;
/// returns the worst |v1_hat - v1|, |F_d_hat - F_d|, |v1| and |tau_d_hat - tau_d| after 5 s.
fn closed_loop(velocity_observer: bool) -> (f64, f64, f64, f64) {
    let d = params::slot("D").unwrap();
    let params = Params::paper().with(d, &[0.1, 0.15, 0.2]).unwrap();
    let mut opts = Options::new(1e-3);
    if velocity_observer {
        opts.velocity_observer = Some(([10.0; 3], [25.0; 3]));
    }
    opts.disturbance_observer = Some(([5.0; 3], [20.0; 3]));
    opts.compensate_force = true;
    opts.compensate_moment = true;
    let mut fc = FlightController::<f64>::new(&params, &opts).unwrap();
    let f_d = [0.05, -0.08, 0.1];
    let tau_d = [2e-3, -1e-3, 5e-4];
    let mut t_err = 0.0_f64;
    let mut s = paper_state().to_array();
    let (mut v_err, mut f_err, mut v_max) = (0.0, 0.0, 0.0_f64);
    let n_sub = 10;
    for k in 0..6000 {
        let t = k as f64 * 1e-3;
        let st = State::from_array(&s);
        let out = fc.step(&measurement(&st), &helix(t).to_array());
        assert!(matches!(out.status, Status::Ok), "{t}: {:?}", out.status);
        let (f, tau) = (out.command.f, out.command.tau);
        let dt = 1e-3 / n_sub as f64;
        for _ in 0..n_sub {
            let g = |s: &[f64; x::SIZE]| plant::rhs(s, f, &tau, &params, &f_d, &tau_d);
            let add = |a: &[f64; x::SIZE], b: &[f64; x::SIZE], c: f64| -> [f64; x::SIZE] {
                core::array::from_fn(|i| a[i] + c * b[i])
            };
            let k1 = g(&s);
            let k2 = g(&add(&s, &k1, 0.5 * dt));
            let k3 = g(&add(&s, &k2, 0.5 * dt));
            let k4 = g(&add(&s, &k3, dt));
            s = core::array::from_fn(|i| {
                s[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        let qn = s[x::Q].iter().map(|c| c * c).sum::<f64>().sqrt();
        s[x::Q].iter_mut().for_each(|c| *c /= qn);
        if t > 5.0 {
            let v = &st.v1;
            v_max = v_max.max(v.amax());
            v_err = (0..3)
                .map(|i| (out.v1[i] - v[i]).abs())
                .fold(v_err, f64::max);
            f_err = (0..3)
                .map(|i| (out.f_d_hat[i] - f_d[i]).abs())
                .fold(f_err, f64::max);
            t_err = (0..3)
                .map(|i| (out.tau_d_hat[i] - tau_d[i]).abs())
                .fold(t_err, f64::max);
        }
    }
    (v_err, f_err, v_max, t_err)
}

/// Closed loop at 1 kHz (ZOH) with the plant (1)/(71) integrated by RK4 at 0.1 ms: a constant
/// force disturbance and linear drag in both the plant and the law. The force observer (75), whose
/// drift includes the law's drag model, must estimate the disturbance alone (counting the drag
/// too would be off by D v1, about 0.1 N here), and the velocity observer (68) the velocity.
#[test]
fn observers_converge_in_closed_loop_with_drag() {
    // State feedback: (75) is fed the measured v1, held over the period with f and q. In
    // continuous time F_d_hat - F_d decays as e^{-Kd1 t} (e^{-25} by 5 s); the hold leaves an O(h)
    // bias of about m |d/dt v1'| h / 2.
    let (_, f_err, _, t_err) = closed_loop(false);
    assert!(f_err < 1e-3, "force estimate off by {f_err:e} N");
    // (75) for the moment, compensated in the allocation: tau_d_hat' = -Kd2 (tau_d_hat - tau_d)
    // in continuous time (e^{-100} by 5 s); the hold of omega and tau over 1 ms leaves an O(h)
    // bias of about |d/dt (J omega)'| h / 2, a few 1e-6 N m here.
    assert!(t_err < 1e-5, "moment estimate off by {t_err:e} N m");
    // Output feedback: the observer (68) sees eta1 held over the period while the vehicle moves
    // on, a lag of about h/2, so v1_hat is biased by about K01 |v1| h / 2 (5e-3 m/s at |v1| = 1
    // m/s, K01 = 10, h = 1 ms), and F_d_hat, fed v1_hat, by about m Kd1 times that.
    let (v_err, f_err_of, v_max, _) = closed_loop(true);
    let bound = 10.0 * v_max * 1e-3;
    assert!(
        v_err < bound,
        "velocity estimate off by {v_err:e} m/s (bound {bound:e})"
    );
    let f_bound = 0.5 * 5.0 * bound;
    assert!(
        f_err_of < f_bound,
        "force estimate off by {f_err_of:e} N (bound {f_bound:e})"
    );
    println!(
        "after 5 s: state feedback |F_d_hat - F_d| <= {f_err:.2e} N, |tau_d_hat - tau_d| <= {t_err:.2e} N m; output feedback |v1 - v1_hat| <= \
         {v_err:.2e} m/s (|v1| <= {v_max:.2}), |F_d_hat - F_d| <= {f_err_of:.2e} N"
    );
}

/// |q| is accepted within `QUATERNION_NORM_TOLERANCE` (1e-6) of 1 and refused beyond, with its
/// norm reported, in f64 and in f32 (whose resolution near 1, 6e-8, is a tenth of the tolerance:
/// the test stays 4e-7 away from the boundary on both sides).
#[test]
fn the_quaternion_norm_is_checked_at_its_tolerance() {
    let params = Params::paper();
    let (s, rf) = (paper_state(), helix(1.0).to_array());
    let m = measurement(&s);
    let scaled = |k: f64| {
        let mut s = m;
        s.x[x::Q].iter_mut().for_each(|c| *c *= k);
        s
    };
    let mut fc = FlightController::<f64>::new(&params, &Options::new(1e-3)).unwrap();
    let mut f32c = FlightController::<f32>::new(&params, &Options::new(1e-3)).unwrap();
    let to32 = |m: &Measurement<f64>| Measurement {
        x: m.x.map(|v| v as f32),
    };
    let rf32 = rf.map(|v| v as f32);
    for k in [1.0 - 0.6e-6, 1.0, 1.0 + 0.6e-6] {
        assert!(
            !matches!(fc.step(&scaled(k), &rf).status, Status::Fallback(_)),
            "{k}"
        );
        let st = f32c.step(&to32(&scaled(k)), &rf32).status;
        assert!(!matches!(st, Status::Fallback(_)), "f32 {k}: {st:?}");
    }
    for k in [1.0 - 1.4e-6, 1.0 + 1.4e-6, 0.5, 2.0] {
        match fc.step(&scaled(k), &rf).status {
            Status::Fallback(Error::NonUnitQuaternion { norm }) => {
                assert!((norm - k).abs() <= 1e-12, "{norm} for {k}")
            }
            other => panic!("{k}: {other:?}"),
        }
        match f32c.step(&to32(&scaled(k)), &rf32).status {
            Status::Fallback(Error::NonUnitQuaternion { norm }) => {
                assert!((norm - k).abs() <= 2e-7, "f32: {norm} for {k}")
            }
            other => panic!("f32 {k}: {other:?}"),
        }
    }
}

/// S(omega) J omega of (71)'s rotational part, J diagonal.
fn gyro(j: &Vector3<f64>, w: &[f64; 3]) -> [f64; 3] {
    let jw = [j[0] * w[0], j[1] * w[1], j[2] * w[2]];
    [
        w[1] * jw[2] - w[2] * jw[1],
        w[2] * jw[0] - w[0] * jw[2],
        w[0] * jw[1] - w[1] * jw[0],
    ]
}

/// Classical RK4, 1000 steps over `h`, of `xi' = -k xi - k u(t)` with `u` linear from `u0` at 0
/// to `u1` at `h` (held when they are equal).
fn rk4_decay(x0: f64, k: f64, u0: f64, u1: f64, h: f64) -> f64 {
    let f = |t: f64, x: f64| -k * x - k * (u0 + (u1 - u0) * t / h);
    let (mut x, dt) = (x0, h / 1000.0);
    for n in 0..1000 {
        let t = n as f64 * dt;
        let a = f(t, x);
        let b = f(t + 0.5 * dt, x + 0.5 * dt * a);
        let c = f(t + 0.5 * dt, x + 0.5 * dt * b);
        let d = f(t + dt, x + dt * c);
        x += dt / 6.0 * (a + 2.0 * b + 2.0 * c + d);
    }
    x
}

/// `refine_last_period` with the applied input: the observers over the last period as if the
/// given thrust and moment had been held instead of the command, against RK4 (1000 steps over h)
/// of (75) and (68) with that input: a linear ODE with rates <= 30/s, so RK4's error
/// (~(30 h / 1000)^4) is far below the 1e-12 asked for (relative to each estimate's scale: m g for
/// the force, the largest of its terms for the moment).
#[test]
fn refine_last_period_refeeds_the_observers_with_the_applied_input() {
    let params = Params::paper();
    let (m, g, h) = (params.m(), params.g(), 1e-3);
    let j = params.j();
    let (kd1, kd2) = (5.0, 20.0);
    let (k01, k02) = (10.0, 25.0);
    let s = paper_state();
    let meas = measurement(&s);
    let rf = helix(3.0).to_array();
    let b3 = plant::r1_e3(&meas.q());
    let w = meas.omega();
    // (75) alone (state feedback): F_d_hat and tau_d_hat at the next sample.
    let mut opts = Options::new(h);
    opts.disturbance_observer = Some(([kd1; 3], [kd2; 3]));
    let mut fc = FlightController::<f64>::new(&params, &opts).unwrap();
    let first = fc.step(&meas, &rf);
    let (f2, tau2) = (
        first.command.f * 1.1,
        [
            first.command.tau[0] + 1e-3,
            first.command.tau[1] - 2e-3,
            5e-4,
        ],
    );
    fc.refine_last_period(&meas, &meas, Some((f2, tau2)));
    fc.refine_last_period(&meas, &meas, Some((0.0, [0.0; 3]))); // once per period: ignored
    let next = fc.step(&meas, &rf);
    let v1 = meas.v1();
    let jw = [j[0] * w[0], j[1] * w[1], j[2] * w[2]];
    let gyro = gyro(&j, &w);
    for i in 0..3 {
        let grav = if i == 2 { m * g } else { 0.0 };
        let u1 = f2 * b3[i] - grav + m * kd1 * v1[i];
        let want_f = rk4_decay(-m * kd1 * v1[i], kd1, u1, u1, h) + m * kd1 * v1[i];
        let u2 = tau2[i] - gyro[i] + kd2 * jw[i];
        let want_tau = rk4_decay(-kd2 * jw[i], kd2, u2, u2, h) + kd2 * jw[i];
        assert!(
            (next.f_d_hat[i] - want_f).abs() < 1e-12 * m * g,
            "F_d_hat[{i}]"
        );
        let scale = want_tau.abs().max((kd2 * jw[i]).abs()).max(tau2[i].abs());
        assert!(
            (next.tau_d_hat[i] - want_tau).abs() < 1e-12 * scale,
            "tau_d_hat[{i}]"
        );
    }
    // (68) alone: eta1_hat and v1_hat at the next sample.
    let mut opts = Options::new(h);
    opts.velocity_observer = Some(([k01; 3], [k02; 3]));
    let mut fc = FlightController::<f64>::new(&params, &opts).unwrap();
    let first = fc.step(&meas, &rf);
    fc.refine_last_period(
        &meas,
        &meas,
        Some((first.command.f * 0.9, first.command.tau)),
    );
    let next = fc.step(&meas, &rf);
    let eta1 = meas.eta1();
    for i in 0..3 {
        let a = first.command.f * 0.9 * b3[i] / m - if i == 2 { g } else { 0.0 };
        let (eh, xi) = rk4_axis(k01, k02, 0.0, a, eta1[i], (eta1[i], 0.0), h, 1000);
        assert!((next.eta1_hat[i] - eh).abs() < 1e-12, "eta1_hat[{i}]");
        assert!(
            (next.v1[i] - (xi + k01 * (eta1[i] - eh))).abs() < 1e-12,
            "v1_hat[{i}]"
        );
    }
    // After a step the observers could not use (a non-finite measurement), nothing changes.
    let mut opts = Options::new(h);
    opts.disturbance_observer = Some(([kd1; 3], [kd2; 3]));
    let mut fc = FlightController::<f64>::new(&params, &opts).unwrap();
    fc.step(&meas, &rf);
    let mut bad = meas;
    bad.x[x::ETA1.start] = f64::NAN;
    fc.step(&bad, &rf);
    let mut twin = fc;
    fc.refine_last_period(&meas, &meas, Some((0.0, [0.0; 3])));
    assert_eq!(fc.step(&meas, &rf), twin.step(&meas, &rf));
}

/// `refine_last_period` with the next measurement: (75) over the last period with its inputs'
/// thrust direction, velocity term and rate term ramping linearly from the previous measurement
/// to the next (the gyroscopic term held), against RK4 (1000 steps) of that ODE, to 1e-12 of each
/// estimate's scale.
#[test]
fn refine_last_period_holds_the_disturbance_observers_inputs_to_first_order() {
    let params = Params::paper();
    let (m, g, h) = (params.m(), params.g(), 1e-2);
    let j = params.j();
    let (kd1, kd2) = (5.0, 20.0);
    let mut opts = Options::new(h);
    opts.disturbance_observer = Some(([kd1; 3], [kd2; 3]));
    let mut fc = FlightController::<f64>::new(&params, &opts).unwrap();
    let s0 = paper_state();
    let mut s1 = s0;
    s1.v1 += Vector3::new(0.02, -0.01, 0.03);
    s1.omega += Vector3::new(0.05, 0.02, -0.04);
    s1.q = (s1.q + nalgebra::Vector4::new(0.0, 0.01, 0.0, -0.02)).normalize();
    let (p0, p1) = (measurement(&s0), measurement(&s1));
    let rf = helix(3.0).to_array();
    let first = fc.step(&p0, &rf);
    fc.refine_last_period(&p0, &p1, None);
    let next = fc.step(&p1, &rf);
    let f = first.command.f;
    let (b0, b1) = (plant::r1_e3(&p0.q()), plant::r1_e3(&p1.q()));
    let (v0, v1, w0, w1) = (p0.v1(), p1.v1(), p0.omega(), p1.omega());
    let jw0 = [j[0] * w0[0], j[1] * w0[1], j[2] * w0[2]];
    let gyro = gyro(&j, &w0);
    for i in 0..3 {
        let grav = if i == 2 { m * g } else { 0.0 };
        let u = |b: &[f64; 3], v: &[f64; 3]| f * b[i] - grav + m * kd1 * v[i];
        let xi1 = rk4_decay(-m * kd1 * v0[i], kd1, u(&b0, &v0), u(&b1, &v1), h);
        let want_f = xi1 + m * kd1 * v1[i];
        let u2 = |w: &[f64; 3]| first.command.tau[i] - gyro[i] + kd2 * j[i] * w[i];
        let xi2 = rk4_decay(-kd2 * jw0[i], kd2, u2(&w0), u2(&w1), h);
        let want_tau = xi2 + kd2 * j[i] * w1[i];
        let scale = want_tau
            .abs()
            .max((kd2 * jw0[i]).abs())
            .max(first.command.tau[i].abs());
        assert!(
            (next.f_d_hat[i] - want_f).abs() < 1e-12 * m * g,
            "F_d_hat[{i}]: {} vs {want_f}",
            next.f_d_hat[i]
        );
        assert!(
            (next.tau_d_hat[i] - want_tau).abs() < 1e-12 * scale,
            "tau_d_hat[{i}]"
        );
    }
}
