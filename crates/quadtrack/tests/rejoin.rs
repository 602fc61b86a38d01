//! The rejoin planner (quadtrack::rejoin): the planned reference's derivatives against finite
//! differences, the C4 join, condition (6) and the acceleration bound along a plan, and the
//! switching rule's hysteresis (no chattering).

use quadtrack::layout::{r, x};
use quadtrack::rejoin::{Decision, Plan, Rejoin, RejoinConfig, H0_DD, H1_DD};

/// sup over [0, 1] of |h0^(j)|, |h1^(j)|, |g0^(j)|, j = 0..7 (sampled at 4001 points and rounded
/// up by 1 %; the j >= 5 ones are constants or attained at an end point).
const H0_SUP: [f64; 8] = [
    1.01,
    2.49,
    9.47,
    79.6,
    629.0,
    15_272.0,
    305_424.0,
    2_748_816.0,
];
const H1_SUP: [f64; 8] = [
    0.25,
    1.01,
    6.21,
    40.3,
    336.3,
    8_484.0,
    162_893.0,
    1_425_312.0,
];
const G0_SUP: [f64; 8] = [1.01, 1.9, 5.84, 60.6, 363.6, 727.2, 0.0, 0.0];

/// The user's reference: a circle of radius 3 m at 0.5 rad/s, climbing 0.2 m/s, yaw 0.1 t + 0.05
/// sin t. Its j-th derivatives are bounded by 3 (0.5)^j (+ 0.2 for j = 1) and 0.05 (+ 0.1) in yaw.
fn user(t: f64) -> [f64; r::SIZE] {
    let (rad, w) = (3.0, 0.5);
    let mut s = [0.0; r::SIZE];
    for (k, range) in [r::ETA1D, r::ETA1D_D1, r::ETA1D_D2, r::ETA1D_D3, r::ETA1D_D4]
        .into_iter()
        .enumerate()
    {
        let ph = w * t + k as f64 * std::f64::consts::FRAC_PI_2;
        let a = rad * w.powi(k as i32);
        s[range.start] = a * ph.cos();
        s[range.start + 1] = a * ph.sin();
    }
    s[r::ETA1D.start + 2] = 1.0 + 0.2 * t;
    s[r::ETA1D_D1.start + 2] = 0.2;
    s[r::PSID] = 0.1 * t + 0.05 * t.sin();
    s[r::PSID_D1] = 0.1 + 0.05 * t.cos();
    s[r::PSID_D2] = -0.05 * t.sin();
    s
}

/// Entry i of the k-th position derivative of a sample.
fn position(s: &[f64; r::SIZE], k: usize, i: usize) -> f64 {
    s[[r::ETA1D, r::ETA1D_D1, r::ETA1D_D2, r::ETA1D_D3, r::ETA1D_D4][k].start + i]
}

/// The k-th yaw derivative of a sample.
fn yaw(s: &[f64; r::SIZE], k: usize) -> f64 {
    s[[r::PSID, r::PSID_D1, r::PSID_D2][k]]
}

fn plan() -> Plan {
    let t0 = 2.0;
    let u = user(t0);
    let eta1 = [u[0] + 12.0, u[1] - 7.0, u[2] + 5.0];
    let v1 = [u[3] + 2.0, u[4] - 3.0, u[5] + 1.0];
    Plan::new(t0, &eta1, &v1, u[r::PSID] + 2.5, &u, 5.0, 2.0)
}

/// max |e''| over 20,001 points of the plan.
fn peak_accel(plan: &Plan) -> f64 {
    (0..=20_000)
        .map(|n| {
            let t = plan.t0 + plan.duration * n as f64 / 20_000.0;
            norm(&plan.offset(t).0[2])
        })
        .fold(0.0, f64::max)
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[test]
fn the_plan_starts_at_the_vehicle_and_lasts_what_its_acceleration_bound_needs() {
    let p = plan();
    let u = user(p.t0);
    let s = p.apply(p.t0, &u);
    let rel = |a: f64, b: f64| (a - b).abs() <= 1e-13 * b.abs().max(1.0);
    for (i, (d0, d1)) in [(12.0, 2.0), (-7.0, -3.0), (5.0, 1.0)]
        .into_iter()
        .enumerate()
    {
        assert!(rel(position(&s, 0, i), u[i] + d0));
        assert!(rel(position(&s, 1, i), u[3 + i] + d1));
        for k in 2..5 {
            assert!(rel(position(&s, k, i), position(&u, k, i)), "order {k}");
        }
    }
    assert!(rel(yaw(&s, 0), u[r::PSID] + 2.5));
    // T is at most T_b, where |e0| H0_DD / T^2 + |e1| H1_DD / T = accel (5 m/s^2), and at
    // least 2 s, and |e''| <= accel at 20,001 points of the plan.
    let (e0, e1) = (norm(&p.e0), norm(&p.e1));
    let tb = (H1_DD * e1 + (H1_DD * H1_DD * e1 * e1 + 20.0 * H0_DD * e0).sqrt()) / 10.0;
    assert!(
        p.duration <= tb && p.duration >= 2.0,
        "T = {}, T_b = {tb}",
        p.duration
    );
    assert!(peak_accel(&p) <= 5.0, "{}", peak_accel(&p));
    // Moving towards the reference at 6 m/s from 30 m: the two peaks of T_b's bound partly
    // cancel, the bisection shortens the plan, and T is close to the least feasible duration
    // (0.95 T exceeds accel somewhere).
    let u = user(0.0);
    let q = Plan::new(
        0.0,
        &[u[0] + 30.0, u[1], u[2]],
        &[u[3] - 6.0, u[4], u[5]],
        0.0,
        &u,
        5.0,
        2.0,
    );
    let tb = (H1_DD * 6.0 + (H1_DD * H1_DD * 36.0 + 20.0 * H0_DD * 30.0).sqrt()) / 10.0;
    assert!(q.duration < 0.9 * tb, "T = {}, T_b = {tb}", q.duration);
    assert!(peak_accel(&q) <= 5.0, "{}", peak_accel(&q));
    let shorter = Plan {
        duration: 0.95 * q.duration,
        ..q
    };
    assert!(peak_accel(&shorter) > 5.0, "{}", peak_accel(&shorter));
}

#[test]
fn each_derivative_is_the_finite_difference_of_the_one_below() {
    let p = plan();
    let big_t = p.duration;
    let (e0, e1) = (norm(&p.e0), norm(&p.e1));
    // Central differences with step h: truncation h^2 / 6 sup |f^(k+3)|, with sup |f^(j)| <=
    // (|e0| H0_SUP[j] + T |e1| H1_SUP[j]) / T^j (the chain rule of the plan) plus the circle's
    // 3 (0.5)^j; rounding about 4 eps |f| / h with |f| <= 60.
    let h = 1e-3;
    let bound = |j: usize| {
        (e0 * H0_SUP[j] + big_t * e1 * H1_SUP[j]) / big_t.powi(j as i32)
            + 3.0 * 0.5f64.powi(j as i32)
    };
    let ybound = |j: usize| 2.5 * G0_SUP[j] / big_t.powi(j as i32) + 0.05;
    let rounding = 4.0 * f64::EPSILON * 60.0 / h;
    let mut worst = 0.0f64;
    for n in 1..200 {
        let t = p.t0 + big_t * n as f64 / 200.0;
        let (a, b, c) = (
            p.apply(t - h, &user(t - h)),
            p.apply(t, &user(t)),
            p.apply(t + h, &user(t + h)),
        );
        for k in 0..4 {
            let tol = h * h / 6.0 * bound(k + 3) + rounding;
            for i in 0..3 {
                let fd = (position(&c, k, i) - position(&a, k, i)) / (2.0 * h);
                let err = (fd - position(&b, k + 1, i)).abs();
                assert!(err <= tol, "t {t} order {k} axis {i}: {err} > {tol}");
                worst = worst.max(err / tol);
            }
        }
        for k in 0..2 {
            let tol = h * h / 6.0 * ybound(k + 3) + rounding;
            let fd = (yaw(&c, k) - yaw(&a, k)) / (2.0 * h);
            assert!((fd - yaw(&b, k + 1)).abs() <= tol, "yaw t {t} order {k}");
        }
    }
    // The check has teeth: the largest error uses a visible part of its tolerance.
    assert!(worst > 1e-3, "{worst}");
}

#[test]
fn the_join_is_c4_the_offset_vanishes_to_fifth_order() {
    let p = plan();
    let tj = p.t0 + p.duration;
    let (e0, e1) = (norm(&p.e0), norm(&p.e1));
    // Derivatives 0..4 of the offset vanish at T, so by Taylor e^(k)(T - d) = e^(5)(xi) d^(5-k) /
    // (5-k)!, |e^(5)| <= (|e0| H0_SUP[5] + T |e1| H1_SUP[5]) / T^5.
    let m5 = (e0 * H0_SUP[5] + p.duration * e1 * H1_SUP[5]) / p.duration.powi(5);
    let fact = [120.0, 24.0, 6.0, 2.0, 1.0];
    for d in [1e-1, 1e-2, 1e-3] {
        let t = tj - d;
        let (s, u) = (p.apply(t, &user(t)), user(t));
        for (k, f) in fact.iter().enumerate() {
            let bound = m5 * d.powi(5 - k as i32) / f * (1.0 + 1e-9) + 1e-12;
            for i in 0..3 {
                let off = (position(&s, k, i) - position(&u, k, i)).abs();
                assert!(off <= bound, "d {d} order {k}: {off} > {bound}");
            }
        }
    }
    // From the join on, the user's reference itself.
    assert_eq!(p.apply(tj, &user(tj)), user(tj));
    assert_eq!(p.apply(tj + 3.0, &user(tj + 3.0)), user(tj + 3.0));
}

#[test]
fn condition_6_and_the_acceleration_bound_hold_along_the_plan() {
    let p = plan();
    // The user's |zd''| is 0 here: along the plan |zd''| <= accel = 5 < g, and |e''| <= accel.
    let mut peak = 0.0f64;
    for n in 0..=20_000 {
        let t = p.t0 + p.duration * n as f64 / 20_000.0;
        let (s, u) = (p.apply(t, &user(t)), user(t));
        let e2: [f64; 3] = std::array::from_fn(|i| position(&s, 2, i) - position(&u, 2, i));
        peak = peak.max(norm(&e2));
        assert!(position(&s, 2, 2).abs() < 9.81 - 4.8, "t {t}");
    }
    assert!(peak <= 5.0, "{peak}");
    // The bound is the sum of two peaks at different times: the plan uses a good part of it.
    assert!(peak > 2.5, "{peak}");
}

fn supervisor() -> Rejoin {
    Rejoin::new(RejoinConfig {
        engage: 1.0,
        replan: 2.0,
        hold: 1.0,
        accel: 5.0,
        min_duration: 2.0,
    })
    .unwrap()
}

/// Where the vehicle is at decision n, given the user's sample and the reference in force.
type Vehicle<'a> = dyn Fn(usize, &[f64; r::SIZE], &[f64; r::SIZE]) -> [f64; 3] + 'a;

/// Feeds `vehicle(n, user, reference in force)` to a supervisor at 0.1 s decisions for 30 s; returns
/// the decisions that made a plan, with their times.
fn drive(rj: &mut Rejoin, vehicle: &Vehicle<'_>) -> Vec<(f64, Decision)> {
    let mut out = Vec::new();
    for n in 0..300 {
        let t = n as f64 * 0.1;
        let u = user(t);
        let eta1 = vehicle(n, &u, &rj.reference(t, &u));
        let d = rj.update(t, &eta1, &[u[3], u[4], u[5]], u[r::PSID], &u);
        if matches!(d, Decision::Planned | Decision::Replanned) {
            out.push((t, d));
        }
    }
    out
}

#[test]
fn an_error_hovering_at_the_engage_threshold_plans_at_most_once_per_plan() {
    // The vehicle sits 1.1 m or 0.9 m off the user's reference, alternating at every decision,
    // and never follows the plan: its distance to the plan stays below `replan` (2 m), so no plan
    // is replaced; a new one starts only after a join (T = 2 s, the shortest plan) with the error
    // above `engage` again: plans are at least max(hold, min_duration) apart.
    let mut rj = supervisor();
    let plans = drive(&mut rj, &|n, u, _| {
        let off = if n % 2 == 0 { 1.1 } else { 0.9 };
        [u[0] + off, u[1], u[2]]
    });
    assert!(
        plans.iter().all(|(_, d)| *d == Decision::Planned),
        "{plans:?}"
    );
    for w in plans.windows(2) {
        assert!(w[1].0 - w[0].0 >= 2.0 - 1e-9, "{plans:?}");
    }
    assert_eq!(plans.len() as u32, rj.plans());
    assert!(plans.len() <= 15, "{}", plans.len());
}

#[test]
fn a_vehicle_that_cannot_follow_is_replanned_at_most_once_per_hold() {
    // The vehicle is stuck 5 m off its start while the plan moves on: the distance to the plan
    // passes `replan` again and again; replans come, never closer than `hold` (1 s) apart.
    let mut rj = supervisor();
    let start = user(0.0);
    let plans = drive(&mut rj, &|_, _, _| [start[0] + 5.0, start[1], start[2]]);
    let replans = plans
        .iter()
        .filter(|(_, d)| *d == Decision::Replanned)
        .count();
    assert!(replans >= 5, "{plans:?}");
    for w in plans.windows(2) {
        assert!(w[1].0 - w[0].0 >= 1.0 - 1e-9, "{plans:?}");
    }
    // Without the hold (one decision) and with replan = engage, the same vehicle replans more
    // often: what the hysteresis prevents.
    let mut eager = Rejoin::new(RejoinConfig {
        engage: 1.0,
        replan: 1.0,
        hold: 0.1,
        accel: 5.0,
        min_duration: 2.0,
    })
    .unwrap();
    drive(&mut eager, &|_, _, _| [start[0] + 5.0, start[1], start[2]]);
    assert!(
        eager.plans() > rj.plans(),
        "{} vs {}",
        eager.plans(),
        rj.plans()
    );
}

#[test]
fn a_vehicle_that_follows_the_plan_rejoins_once_and_stays_joined() {
    let mut rj = supervisor();
    let t0 = 0.0;
    let u = user(t0);
    let eta1 = [u[0] + 20.0, u[1] - 10.0, u[2]];
    assert_eq!(
        rj.update(t0, &eta1, &[u[3], u[4], u[5]], 0.0, &u),
        Decision::Planned
    );
    let tj = rj.plan().unwrap().t0 + rj.plan().unwrap().duration;
    let mut joined = None;
    for n in 1..600 {
        let t = n as f64 * 0.1;
        let u = user(t);
        // The vehicle is exactly on the reference in force.
        let s = rj.reference(t, &u);
        let d = rj.update(t, &[s[0], s[1], s[2]], &[s[3], s[4], s[5]], s[r::PSID], &u);
        match d {
            Decision::Joined => joined = Some(t),
            Decision::Keep => {}
            other => panic!("{other:?} at {t}"),
        }
    }
    let joined = joined.unwrap();
    assert!(joined >= tj && joined < tj + 0.1 + 1e-9, "{joined} vs {tj}");
    assert_eq!(rj.plans(), 1);
}

#[test]
fn settings_out_of_range_are_named() {
    let mut c = RejoinConfig {
        engage: 1.0,
        replan: 0.5,
        hold: 1.0,
        accel: 5.0,
        min_duration: 2.0,
    };
    let e = Rejoin::new(c).unwrap_err();
    assert!(e.to_string().contains("rejoin.replan"), "{e}");
    c.replan = 2.0;
    c.accel = f64::NAN;
    assert!(Rejoin::new(c)
        .unwrap_err()
        .to_string()
        .contains("rejoin.accel"));
}

/// The paper's vehicle with gains of the tune's grid (K1 = 0.8, K2 = 2, k3 = 10, K4 = 20, gamma = 1).
fn tuned() -> quadtrack::Params {
    use quadtrack::params::slot;
    let mut p = quadtrack::Params::paper();
    for (n, v) in [
        ("K1", 0.8),
        ("K2", 2.0),
        ("k3", 10.0),
        ("K4", 20.0),
        ("gamma", 1.0),
    ] {
        let s = slot(n).unwrap();
        p = p.with(s, &vec![v; s.size]).unwrap();
    }
    p
}

/// A controller's step: the command from the measured state and the reference sample.
type ControlStep<'a> =
    dyn FnMut(&[f64; x::SIZE], &[f64; r::SIZE]) -> quadtrack::flight::Command<f64> + 'a;

/// Flies `step` (a controller step from the measured state and the user's hover sample) on the
/// plant (1) by RK4 (1 ms, two steps per 2 ms control period, command held); returns
/// |eta1 - eta1d| at 15 s.
fn fly(step: &mut ControlStep<'_>) -> f64 {
    let p = tuned();
    let mut hover = [0.0; r::SIZE];
    hover[r::ETA1D.start + 2] = 2.0;
    let mut s = [0.0; x::SIZE];
    s[x::ETA1].copy_from_slice(&[20.0, -20.0, 12.0]);
    s[x::Q.start] = 1.0;
    let h = 1e-3;
    let z = [0.0; 3];
    for _ in 0..7500 {
        let c = step(&s, &hover);
        for _ in 0..2 {
            let f = |y: &[f64; x::SIZE]| quadtrack::plant::rhs(y, c.f, &c.tau, &p, &z, &z);
            let add = |a: &[f64; x::SIZE], b: &[f64; x::SIZE], k: f64| -> [f64; x::SIZE] {
                std::array::from_fn(|i| a[i] + k * b[i])
            };
            let k1 = f(&s);
            let k2 = f(&add(&s, &k1, h / 2.0));
            let k3 = f(&add(&s, &k2, h / 2.0));
            let k4 = f(&add(&s, &k3, h));
            s = std::array::from_fn(|i| {
                s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
            let n = (s[x::Q].iter().map(|v| v * v).sum::<f64>()).sqrt();
            s[x::Q].iter_mut().for_each(|v| *v /= n);
        }
    }
    let e: [f64; 3] = std::array::from_fn(|i| s[x::ETA1.start + i] - hover[r::ETA1D.start + i]);
    norm(&e)
}

#[test]
fn rejoin_flight_brings_a_30_m_error_back_where_the_controller_alone_cannot_yet() {
    use quadtrack::flight::{FlightController, Measurement, Options};
    use quadtrack::rejoin::RejoinFlight;
    let mut opts = Options::new(2e-3);
    opts.rotor_limits = (0.0, 3.0);
    let cfg = RejoinConfig {
        engage: 1.0,
        replan: 2.0,
        hold: 1.0,
        accel: 7.0,
        min_duration: 2.0,
    };
    let mut with = RejoinFlight::<f64>::new(&tuned(), &opts, Some(cfg)).unwrap();
    let e_with = fly(&mut |s, u| with.step(&Measurement { x: *s }, u).command);
    let mut alone = FlightController::<f64>::new(&tuned(), &opts).unwrap();
    let e_alone = fly(&mut |s, u| alone.step(&Measurement { x: *s }, u).command);
    // 30 m from rest: one plan of T = sqrt(9.372 30 / 7) = 6.3 s, then the law's 0.72 s slowest
    // time constant; alone the far error closes at about 1 m/s (docs/TUNING.md).
    assert_eq!(with.plans(), 1);
    assert!(e_with < 1e-3, "with rejoin: {e_with} m at 15 s");
    assert!(e_alone > 5.0, "alone: {e_alone} m at 15 s");
}

/// With the velocity observer on, the planner starts a plan from the velocity the law used at the
/// last sample the controller could use: a refused measurement in between (it reports no
/// velocity) does not reset that to zero.
#[test]
fn a_refused_measurement_keeps_the_planners_velocity() {
    use quadtrack::flight::{Measurement, Options, Status};
    use quadtrack::rejoin::RejoinFlight;
    let mut opts = Options::new(1e-2);
    opts.velocity_observer = Some(([10.0; 3], [25.0; 3]));
    opts.initial_velocity_estimate = Some([1.0, 2.0, 3.0]);
    let mut fc =
        RejoinFlight::<f64>::new(&tuned(), &opts, Some(RejoinConfig::with_accel(2.0))).unwrap();
    let hover = [0.0; r::SIZE];
    let level = |eta1: [f64; 3]| Measurement::new(eta1, [0.0; 3], [1.0, 0.0, 0.0, 0.0], [0.0; 3]);
    // On the reference: no plan; the law uses v1_hat = the initial estimate.
    let first = fc.step(&level([0.0; 3]), &hover);
    assert_eq!(first.v1, [1.0, 2.0, 3.0]);
    let refused = fc.step(&level([f64::NAN, 0.0, 0.0]), &hover);
    assert!(matches!(refused.status, Status::Fallback(_)));
    // 20 m off: a plan from the last usable velocity (the reference is at rest: e1 = v1).
    fc.step(&level([20.0, 0.0, 0.0]), &hover);
    let plan = fc.plan().expect("a plan 20 m off");
    assert_eq!(plan.e1, [1.0, 2.0, 3.0]);
}
