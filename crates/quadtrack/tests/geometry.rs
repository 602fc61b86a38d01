//! The vehicle's own rotor geometry (`allocation::RotorGeometry`): the paper's '+' is (3) and the
//! generated (66) bit for bit; an X layout against its hand-computed allocation; round trips
//! through RotorPy 3.0.0's four vehicles; refused geometries; and the flight controller
//! allocating, saturating and hovering with an X geometry.

use quadtrack::allocation::{
    forces_to_wrench, wrench_to_forces, Corner, GeometryProblem, RotorGeometry, MAX_CONDITION,
};
use quadtrack::flight::{Fallback, FlightController, Measurement, Options, Status};
use quadtrack::{Controller, Error, Params, Reference, State, Variant, Vector3, Vector4};

/// Deterministic points in [-1, 1) (a 64-bit LCG; no dependency).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

#[test]
fn the_plus_layout_is_eq3_and_the_generated_eq66_bit_for_bit() {
    let params = Params::paper();
    let (l, ca) = (params.l(), params.ca());
    let g = RotorGeometry::plus(l, ca).unwrap();
    assert_eq!(g.plus_layout(), Some((l, ca)));
    let mut rng = Lcg(7);
    for _ in 0..10_000 {
        let scale = 10f64.powf(4.0 * rng.next());
        let rotors = [0; 4].map(|_| scale * rng.next());
        let (f, tau) = g.forward(&rotors);
        let (f3, tau3) = forces_to_wrench(&Vector4::from(rotors), l, ca);
        assert_eq!(f.to_bits(), f3.to_bits());
        assert_eq!(tau.map(f64::to_bits), [0, 1, 2].map(|i| tau3[i].to_bits()));
        let tau_in = [0; 3].map(|_| scale * rng.next());
        let f_in = scale * rng.next();
        let got = g.inverse(f_in, &tau_in);
        let want = wrench_to_forces(f_in, &Vector3::from(tau_in), &params);
        assert_eq!(
            got.map(f64::to_bits),
            [0, 1, 2, 3].map(|i| want[i].to_bits())
        );
    }
}

#[test]
fn the_plus_layout_as_a_general_geometry_is_eq66_to_rounding() {
    // The same four rotors given as positions: the matrix path, against (66). Tolerance: the
    // 4x4 inverse and the product round at a few ulp of the largest term (condition ~4 here).
    let params = Params::paper();
    let (l, ca) = (params.l(), params.ca());
    let g = RotorGeometry::new(
        [[l, 0.0], [0.0, -l], [-l, 0.0], [0.0, l]],
        [-1.0, 1.0, -1.0, 1.0],
        ca,
    )
    .unwrap();
    assert_eq!(g.plus_layout(), None);
    let mut rng = Lcg(11);
    for _ in 0..1000 {
        let (f, tau) = (5.0 * rng.next(), [0; 3].map(|_| rng.next()));
        let got = g.inverse(f, &tau);
        let want = wrench_to_forces(f, &Vector3::from(tau), &params);
        let size =
            f.abs() / 4.0 + (tau[0].abs() + tau[1].abs()) / (2.0 * l) + tau[2].abs() / (4.0 * ca);
        for i in 0..4 {
            assert!(
                (got[i] - want[i]).abs() <= 16.0 * f64::EPSILON * size,
                "{got:?} {want:?}"
            );
        }
    }
}

#[test]
fn an_x_layout_has_its_hand_computed_allocation() {
    // RotorPy's hummingbird numbering: front left, front right, rear right, rear left, spins
    // (1, -1, 1, -1). With a = arm / sqrt 2 the forward rows are
    //   1 1 1 1;  a -a -a a (y_i);  -a -a a a (-x_i);  c -c c -c (s_i c),
    // mutually orthogonal with squared norms 4, 4a^2, 4a^2, 4c^2, so the inverse is the
    // transpose with column j divided by that norm: f_i = f/4 + y_i tau1/(4a^2) - x_i tau2/(4a^2)
    // + s_i tau3/(4c).
    let (arm, c) = (0.17, 0.0244);
    let corners = [
        Corner::FrontLeft,
        Corner::FrontRight,
        Corner::RearRight,
        Corner::RearLeft,
    ];
    let spins = [1.0, -1.0, 1.0, -1.0];
    let g = RotorGeometry::x(arm, corners, spins, c).unwrap();
    let a = arm / 2f64.sqrt();
    let pos = [[a, a], [a, -a], [-a, -a], [-a, a]];
    for (got, want) in g.positions().iter().zip(pos) {
        for k in 0..2 {
            assert!((got[k] - want[k]).abs() <= 2.0 * f64::EPSILON * a);
        }
    }
    let fwd = g.forward_matrix();
    let inv = g.inverse_matrix();
    for i in 0..4 {
        let want_fwd = [1.0, pos[i][1], -pos[i][0], spins[i] * c];
        let want_inv = [
            0.25,
            pos[i][1] / (4.0 * a * a),
            -pos[i][0] / (4.0 * a * a),
            spins[i] / (4.0 * c),
        ];
        for j in 0..4 {
            assert!((fwd[j][i] - want_fwd[j]).abs() <= 2.0 * f64::EPSILON * want_fwd[j].abs());
            // The cofactor inverse rounds at a few ulp of its entries (condition ~ 1 after row
            // scaling): 8 ulp.
            assert!(
                (inv[i][j] - want_inv[j]).abs() <= 8.0 * f64::EPSILON * want_inv[j].abs(),
                "inverse[{i}][{j}] = {} vs {}",
                inv[i][j],
                want_inv[j]
            );
        }
    }
}

/// RotorPy 3.0.0's vehicles: (name, rotor_pos 'r1'..'r4' (x, y), rotor_directions, k_m, k_eta).
// RotorPy writes 1/sqrt 2 as the literal 0.70710678118: kept as it is.
#[allow(clippy::type_complexity, clippy::approx_constant)]
fn rotorpy_vehicles() -> [(&'static str, [[f64; 2]; 4], [f64; 4], f64, f64); 4] {
    // rotorpy/vehicles/hummingbird_params.py: d = 0.17, rotor_pos r1..r4 = d * (+-0.70710678118,
    // +-0.70710678118, 0), rotor_directions [1, -1, 1, -1], k_eta 5.57e-06, k_m 1.36e-07.
    let h = 0.17 * 0.70710678118;
    // rotorpy/vehicles/crazyflie_params.py and crazyfliebrushless_params.py: d = 0.043, the same
    // rotor_pos pattern and rotor_directions; k_eta 2.3e-08 / 4.052e-08, k_m 7.8e-10 both.
    let c = 0.043 * 0.70710678118;
    // rotorpy/vehicles/px4_sihsim_quadx_params.py: d = 0.17, r1 = d (1, -1), r2 = d (-1, 1),
    // r3 = d (1, 1), r4 = d (-1, -1), rotor_directions [-1, -1, 1, 1], k_eta 5e-6, k_m 1e-7.
    let p = 0.17;
    let x_pattern = |d: f64| [[d, d], [d, -d], [-d, -d], [-d, d]];
    [
        (
            "hummingbird",
            x_pattern(h),
            [1.0, -1.0, 1.0, -1.0],
            1.36e-07,
            5.57e-06,
        ),
        (
            "crazyflie",
            x_pattern(c),
            [1.0, -1.0, 1.0, -1.0],
            7.8e-10,
            2.3e-08,
        ),
        (
            "crazyfliebrushless",
            x_pattern(c),
            [1.0, -1.0, 1.0, -1.0],
            7.8e-10,
            4.052e-08,
        ),
        (
            "px4_sihsim_quadx",
            [[p, -p], [-p, p], [p, p], [-p, -p]],
            [-1.0, -1.0, 1.0, 1.0],
            1e-7,
            5e-6,
        ),
    ]
}

#[test]
fn rotorpy_vehicles_round_trip() {
    // forward(inverse(w)) = w and inverse(forward(f)) = f. Tolerance: a 4-term product and the
    // inverse each round at about 4 ulp of the sum of |terms|, amplified by the condition
    // number (below 10 for these vehicles after row scaling): 64 ulp of that sum.
    let tol = 64.0 * f64::EPSILON;
    for (name, pos, spins, k_m, k_eta) in rotorpy_vehicles() {
        let g = RotorGeometry::new(pos, spins, k_m / k_eta).unwrap();
        let fwd = g.forward_matrix();
        let inv = g.inverse_matrix();
        let mut rng = Lcg(3);
        for _ in 0..1000 {
            let w = [
                2.0 * (rng.next() + 1.0),
                0.1 * rng.next(),
                0.1 * rng.next(),
                0.01 * rng.next(),
            ];
            let rotors = g.inverse(w[0], &[w[1], w[2], w[3]]);
            let (f, tau) = g.forward(&rotors);
            let back = [f, tau[0], tau[1], tau[2]];
            for k in 0..4 {
                let size: f64 = (0..4).map(|j| (fwd[k][j] * rotors[j]).abs()).sum();
                assert!(
                    (back[k] - w[k]).abs() <= tol * size.max(w[k].abs()),
                    "{name}: w {w:?} -> {rotors:?} -> {back:?}"
                );
            }
            let rotors_in = [0; 4].map(|_| rng.next() + 1.0);
            let (f, tau) = g.forward(&rotors_in);
            let again = g.inverse(f, &tau);
            for i in 0..4 {
                let size: f64 = [f, tau[0], tau[1], tau[2]]
                    .iter()
                    .zip(inv[i])
                    .map(|(v, a)| (v * a).abs())
                    .sum();
                assert!(
                    (again[i] - rotors_in[i]).abs() <= tol * size,
                    "{name}: {rotors_in:?} -> {again:?}"
                );
            }
        }
    }
}

#[test]
fn bad_geometries_are_refused_with_the_problem_named() {
    let plus = [[1.0, 0.0], [0.0, -1.0], [-1.0, 0.0], [0.0, 1.0]];
    let spins = [-1.0, 1.0, -1.0, 1.0];
    let problem = |r: Result<RotorGeometry, Error>| match r {
        Err(Error::InvalidGeometry { problem }) => problem,
        other => panic!("not refused: {other:?}"),
    };
    let mut p = plus;
    p[2][1] = f64::NAN;
    assert!(matches!(
        problem(RotorGeometry::new(p, spins, 0.05)),
        GeometryProblem::NonFinitePosition {
            rotor: 2,
            axis: 1,
            ..
        }
    ));
    assert_eq!(
        problem(RotorGeometry::new(plus, [-1.0, 1.0, 0.5, 1.0], 0.05)),
        GeometryProblem::BadSpin {
            rotor: 2,
            value: 0.5
        }
    );
    for bad in [0.0, -0.05, f64::INFINITY] {
        assert_eq!(
            problem(RotorGeometry::new(plus, spins, bad)),
            GeometryProblem::BadRatio { value: bad }
        );
    }
    assert_eq!(
        problem(RotorGeometry::plus(-0.25, 0.05)),
        GeometryProblem::BadArm { value: -0.25 }
    );
    // Four rotors on the line y = x / 2 + 1.
    let line = [[-2.0, 0.0], [0.0, 1.0], [2.0, 2.0], [4.0, 3.0]];
    assert_eq!(
        problem(RotorGeometry::new(line, spins, 0.05)),
        GeometryProblem::Collinear
    );
    // Every spin the same: the yaw row is c times the thrust row (singular).
    assert!(matches!(
        problem(RotorGeometry::new(plus, [1.0; 4], 0.05)),
        GeometryProblem::IllConditioned { condition } if condition > MAX_CONDITION
    ));
    // A corner named twice with the same spin: two equal columns (singular; a coaxial pair of
    // opposite spins is a usable geometry).
    let twice = [
        Corner::FrontLeft,
        Corner::FrontLeft,
        Corner::RearRight,
        Corner::RearLeft,
    ];
    assert!(matches!(
        problem(RotorGeometry::x(0.17, twice, [1.0, 1.0, 1.0, -1.0], 0.02)),
        GeometryProblem::IllConditioned { .. }
    ));
    // Nearly on the line y = x / 2 + 1 (one rotor off it by 1e-8 m over 6 m): not collinear at
    // 1e-12, but the rows 1, y_i, -x_i are nearly dependent: condition above 1e6. (Rotors all
    // close to the x axis, by contrast, only scale the roll row: row scaling makes that
    // geometry well conditioned, and its inverse is accurate.)
    let thin = [[-2.0, 0.0], [0.0, 1.0 + 1e-8], [2.0, 2.0], [4.0, 3.0]];
    assert!(matches!(
        problem(RotorGeometry::new(thin, [1.0, -1.0, -1.0, 1.0], 0.05)),
        GeometryProblem::IllConditioned { condition } if condition > MAX_CONDITION
    ));
    let shown = Error::InvalidGeometry {
        problem: GeometryProblem::Collinear,
    }
    .to_string();
    assert_eq!(
        shown,
        "invalid rotor geometry: the four rotors lie on one line"
    );
}

fn hummingbird() -> RotorGeometry {
    RotorGeometry::x(
        0.17,
        [
            Corner::FrontLeft,
            Corner::FrontRight,
            Corner::RearRight,
            Corner::RearLeft,
        ],
        [1.0, -1.0, 1.0, -1.0],
        1.36e-07 / 5.57e-06,
    )
    .unwrap()
}

fn hover_measurement() -> Measurement<f64> {
    Measurement::new([0.0; 3], [0.0; 3], [1.0, 0.0, 0.0, 0.0], [0.0; 3])
}

#[test]
fn an_x_vehicle_hovers_on_equal_rotor_forces() {
    let params = Params::paper();
    let mg = params.m() * params.g();
    let mut opts = Options::new(1e-3);
    opts.geometry = Some(hummingbird());
    let mut fc = FlightController::<f64>::new(&params, &opts).unwrap();
    let out = fc.step(
        &hover_measurement(),
        &Reference::hover(Vector3::zeros(), 0.0).to_array(),
    );
    assert_eq!(out.status, Status::Ok);
    // At hover on the set point the law gives f = m g, tau = 0; the X inverse's first column is
    // 1/4 to a few ulp.
    for f in out.command.rotors {
        assert!(
            (f - mg / 4.0).abs() <= 8.0 * f64::EPSILON * mg,
            "{:?}",
            out.command.rotors
        );
    }
    let mut f32c = FlightController::<f32>::new(&params, &opts).unwrap();
    let m32 = Measurement::new([0.0; 3], [0.0; 3], [1.0, 0.0, 0.0, 0.0], [0.0; 3]);
    let out32 = f32c.step(&m32, &[0.0; quadtrack::layout::r::SIZE]);
    for f in out32.command.rotors {
        assert!((f64::from(f) - mg / 4.0).abs() <= 8.0 * f64::from(f32::EPSILON) * mg);
    }
    // The level-hover fallback of the same geometry.
    opts.fallback = Fallback::LevelHover;
    let mut fc = FlightController::<f64>::new(&params, &opts).unwrap();
    let bad = Measurement::new([f64::NAN; 3], [0.0; 3], [1.0, 0.0, 0.0, 0.0], [0.0; 3]);
    let out = fc.step(&bad, &Reference::hover(Vector3::zeros(), 0.0).to_array());
    assert!(matches!(out.status, Status::Fallback(_)));
    for f in out.command.rotors {
        assert!((f - mg / 4.0).abs() <= 8.0 * f64::EPSILON * mg);
    }
    assert!((out.command.f - mg).abs() <= 8.0 * f64::EPSILON * mg);
    assert!(out.command.tau.iter().all(|t| t.abs() <= 1e-15));
}

fn tilted_state() -> State {
    State {
        eta1: Vector3::new(30.0, -20.0, -10.0),
        v1: Vector3::new(0.5, -0.2, 0.1),
        q: Vector4::new(0.9, 0.1, -0.3, 0.2).normalize(),
        omega: Vector3::new(0.3, -0.1, 0.2),
    }
}

#[test]
fn an_x_vehicle_allocates_the_laws_wrench_and_saturates_through_its_forward_map() {
    let params = Params::paper();
    let g = hummingbird();
    let ctrl = Controller::new(params, Variant::Exact).unwrap();
    let (s, rf) = (tilted_state(), Reference::hover(Vector3::zeros(), 0.3));
    let want = ctrl.step(&s, &rf, &Vector3::zeros()).unwrap();
    let meas = Measurement { x: s.to_array() };

    // Unclamped: the law's f and tau, the rotor forces of the geometry's inverse (bitwise: the
    // same product), and the independent hand-computed X inverse to 8 ulp of its terms.
    let mut opts = Options::new(1e-3);
    opts.geometry = Some(g);
    let mut fc = FlightController::<f64>::new(&params, &opts).unwrap();
    let out = fc.step(&meas, &rf.to_array());
    assert_eq!(out.status, Status::Ok);
    let tau = [want.tau[0], want.tau[1], want.tau[2]];
    assert_eq!(out.command.f, want.f);
    assert_eq!(out.command.tau, tau);
    assert_eq!(out.law_rotors, g.inverse(want.f, &tau));
    let (a, c) = (0.17 / 2f64.sqrt(), g.ratio());
    for (i, p) in g.positions().iter().enumerate() {
        let terms = [
            want.f / 4.0,
            p[1] * tau[0] / (4.0 * a * a),
            -p[0] * tau[1] / (4.0 * a * a),
            g.spins()[i] * tau[2] / (4.0 * c),
        ];
        let hand: f64 = terms.iter().sum();
        let size: f64 = terms.iter().map(|t| t.abs()).sum();
        assert!((out.law_rotors[i] - hand).abs() <= 8.0 * f64::EPSILON * size);
    }

    // Clamped: the applied f and tau are the forward map of the clamped forces.
    let lo_hi = {
        let mut r = out.law_rotors;
        r.sort_by(f64::total_cmp);
        (r[1], r[2])
    };
    opts.rotor_limits = lo_hi;
    let mut fc = FlightController::<f64>::new(&params, &opts).unwrap();
    let out = fc.step(&meas, &rf.to_array());
    assert_eq!(out.status, Status::Saturated);
    assert!(out
        .command
        .rotors
        .iter()
        .all(|&f| (lo_hi.0..=lo_hi.1).contains(&f)));
    let (f, tau) = g.forward(&out.command.rotors);
    assert_eq!((out.command.f, out.command.tau), (f, tau));
    // And against the forward map written out: f = sum f_i, tau = sum (y_i, -x_i, s_i c) f_i.
    let r = out.command.rotors;
    let pos = g.positions();
    let hand = [
        r.iter().sum::<f64>(),
        (0..4).map(|i| pos[i][1] * r[i]).sum::<f64>(),
        (0..4).map(|i| -pos[i][0] * r[i]).sum::<f64>(),
        (0..4).map(|i| g.spins()[i] * c * r[i]).sum::<f64>(),
    ];
    let got = [f, tau[0], tau[1], tau[2]];
    for k in 0..4 {
        assert!((got[k] - hand[k]).abs() <= 4.0 * f64::EPSILON * r.iter().sum::<f64>());
    }
}

#[test]
fn the_plus_geometry_of_the_parameters_is_todays_controller_bit_for_bit() {
    // None and Some(plus(L, Ca)) run the same steps, with both observers, moment compensation
    // and saturation.
    let params = Params::paper();
    let mut a = Options::new(1e-3);
    a.velocity_observer = Some(([10.0; 3], [20.0; 3]));
    a.disturbance_observer = Some(([5.0; 3], [20.0; 3]));
    a.compensate_force = true;
    a.compensate_moment = true;
    a.rotor_limits = (0.0, 1.5);
    let mut b = a;
    b.geometry = Some(RotorGeometry::plus(params.l(), params.ca()).unwrap());
    let mut fa = FlightController::<f64>::new(&params, &a).unwrap();
    let mut fb = FlightController::<f64>::new(&params, &b).unwrap();
    let mut s = tilted_state();
    let mut saturated = 0;
    for k in 0..200 {
        s.eta1[0] -= 0.1;
        let r = Reference::hover(Vector3::new(0.0, 0.0, 1.0), 0.001 * k as f64).to_array();
        let m = Measurement { x: s.to_array() };
        let (oa, ob) = (fa.step(&m, &r), fb.step(&m, &r));
        assert_eq!(format!("{oa:?}"), format!("{ob:?}"));
        saturated += usize::from(oa.status == Status::Saturated);
    }
    assert!(saturated > 0);
    // A '+' of another arm length is that vehicle's allocation (the matrix path): (66) with it.
    let mut other = Params::paper();
    other
        .set(quadtrack::params::slot("L").unwrap(), &[0.3])
        .unwrap();
    let mut c = Options::new(1e-3);
    c.geometry = Some(RotorGeometry::plus(0.3, params.ca()).unwrap());
    let mut fc = FlightController::<f64>::new(&params, &c).unwrap();
    let ctrl = Controller::new(params, Variant::Exact).unwrap();
    let st = tilted_state();
    let rf = Reference::hover(Vector3::zeros(), 0.3);
    let want = ctrl.step(&st, &rf, &Vector3::zeros()).unwrap();
    let out = fc.step(&Measurement { x: st.to_array() }, &rf.to_array());
    let f66 = wrench_to_forces(want.f, &want.tau, &other);
    for i in 0..4 {
        assert!((out.law_rotors[i] - f66[i]).abs() <= 1e-12 * f66.amax().max(1.0));
    }
}

#[test]
fn the_inverse_is_rotorpys_own_tm_to_f() {
    // RotorPy 3.0.0's `Multirotor.TM_to_f` (numpy.linalg.inv of its `f_to_TM`, built from
    // rotor_pos, rotor_directions and k_m / k_eta), printed with numpy 2.4.6 for
    // rotorpy/vehicles/hummingbird_params.py and px4_sihsim_quadx_params.py. Rows rotors
    // r1..r4, columns thrust, moment x, y, z. Two independent inverses of the same matrix agree
    // to rounding: 16 ulp of the row's largest entry.
    let hummingbird = [
        [
            0.25,
            2.079725827038515,
            -2.079725827038515,
            10.238970588235293,
        ],
        [
            0.24999999999999997,
            -2.0797258270385153,
            -2.079725827038514,
            -10.238970588235292,
        ],
        [
            0.25,
            -2.079725827038514,
            2.0797258270385144,
            10.238970588235293,
        ],
        [
            0.24999999999999997,
            2.0797258270385144,
            2.0797258270385144,
            -10.238970588235295,
        ],
    ];
    let px4 = [
        [
            0.25,
            -1.4705882352941175,
            -1.4705882352941175,
            -12.500000000000002,
        ],
        [
            0.25,
            1.4705882352941175,
            1.4705882352941175,
            -12.500000000000002,
        ],
        [
            0.25,
            1.4705882352941175,
            -1.4705882352941175,
            12.500000000000002,
        ],
        [
            0.25,
            -1.4705882352941175,
            1.4705882352941175,
            12.500000000000002,
        ],
    ];
    let vehicles = rotorpy_vehicles();
    for (k, want) in [(0, hummingbird), (3, px4)] {
        let (name, pos, spins, k_m, k_eta) = vehicles[k];
        let got = RotorGeometry::new(pos, spins, k_m / k_eta)
            .unwrap()
            .inverse_matrix();
        for i in 0..4 {
            let big = want[i].iter().fold(0.0_f64, |m, v: &f64| m.max(v.abs()));
            for j in 0..4 {
                assert!(
                    (got[i][j] - want[i][j]).abs() <= 16.0 * f64::EPSILON * big,
                    "{name} [{i}][{j}]: {} vs RotorPy {}",
                    got[i][j],
                    want[i][j]
                );
            }
        }
    }
}
