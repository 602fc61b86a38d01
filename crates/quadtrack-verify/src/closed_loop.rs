//! The closed-loop identities (issue item 3) along the paper's scenario, integrated with the law
//! evaluated continuously (inside every stage) by Dormand-Prince 5(4).
//!
//! The step is the simulator's (`quadtrack_sim::integrate::dopri5_step`, the tableau of Hairer,
//! Norsett & Wanner, *Solving ODE I*, Table 5.2); the step-size control is here because the
//! checks need every accepted state with its time, the law behind the [`Law`] trait (so that a
//! planted fault reaches the closed loop), and no zero-order hold or quaternion renormalisation.

use crate::domain::{paper_initial_state, with_drag, Point, ReferenceTrajectory};
use crate::law::{Fd, Law, Variant, X};
use crate::math::{cross, dot, g2, inf_norm, part, r1_e3, rel_err, V3};
use crate::pointwise::{dual, e61_rhs, eps, lift, Worst};
use crate::report::{Expect, Row, Section, PAPER_ERRATA_6};
use crate::{tol, Config};
use num_dual::Dual64;
use quadtrack::layout::{f_d_hat, x as lx};
use quadtrack::plant::{rhs, NX};
use quadtrack::Params;
use quadtrack_sim::integrate::dopri5_step;
use quadtrack_sim::SimError;

/// The accepted states of an integration.
pub(crate) struct Trajectory {
    pub t: Vec<f64>,
    pub x: Vec<X<f64>>,
    pub accepted: usize,
    pub rejected: usize,
    pub failure: Option<String>,
}

fn closed_loop_rate<L: Law>(
    law: &L,
    reference: ReferenceTrajectory,
    params: &Params,
    plant: &Params,
    t: f64,
    x: &X<f64>,
) -> Option<X<f64>> {
    let (r, p) = (reference.r(t), params.as_array());
    let fd: Fd<f64> = [0.0; f_d_hat::SIZE];
    let f = law.thrust(x, &r, p, &fd).f;
    let tau = law.tau(x, &r, p, &fd);
    let xd = rhs(x, f, &tau, plant, &[0.0; 3], &[0.0; 3]);
    xd.iter().all(|v| v.is_finite()).then_some(xd)
}

/// Integrates the closed loop `x' = plant(x, f(x, r(t)), tau(x, r(t)))` (the plant (1) of
/// `quadtrack::plant::rhs` with the vehicle and drag of `plant`, the law with `params`) from `x0` over
/// `[0, t_end]` with Dormand-Prince 5(4) steps (`quadtrack_sim::integrate::dopri5_step`), error
/// norm `max_i |err_i| / (atol + rtol max(|y_i|, |y_new_i|))`, steps clamped to land on every
/// time in `stops`; a stage where the law is not finite rejects the step. At most `max_steps`
/// steps are tried (accepted and rejected): a law that makes the closed loop so stiff that it
/// needs more has not been integrated, and the run ends with a failure that says so (the checks
/// count it as failed, never as passed).
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate<L: Law>(
    law: &L,
    reference: ReferenceTrajectory,
    params: &Params,
    plant: &Params,
    x0: &X<f64>,
    stops: &[f64],
    rtol: f64,
    atol: f64,
    max_steps: usize,
) -> Trajectory {
    let mut tr = Trajectory {
        t: vec![0.0],
        x: vec![*x0],
        accepted: 0,
        rejected: 0,
        failure: None,
    };
    let mut rate = |t: f64, x: &X<f64>| {
        closed_loop_rate(law, reference, params, plant, t, x).ok_or_else(|| SimError::NonFinite {
            t,
            what: "the closed loop's rate".into(),
        })
    };
    let (mut t, mut y) = (0.0, *x0);
    if rate(t, &y).is_err() {
        tr.failure = Some("the law is not finite at the initial state".into());
        return tr;
    }
    let mut h = 1e-4;
    let mut after_reject = false;
    let t_end = stops.last().copied().unwrap_or(0.0);
    for &stop in stops {
        while t < stop {
            if tr.accepted + tr.rejected >= max_steps {
                tr.failure = Some(format!(
                    "integration did not finish: {max_steps} steps ({} accepted, {} rejected) reached t = {t:.6} s of {t_end} s",
                    tr.accepted, tr.rejected
                ));
                return tr;
            }
            let last = t + h >= stop * (1.0 - 1e-15);
            let hh = if last { stop - t } else { h };
            let (y5, err) = match dopri5_step(&mut rate, t, &y, hh) {
                Ok((y5, e)) => {
                    let en = (0..NX)
                        .map(|i| e[i].abs() / (atol + rtol * y[i].abs().max(y5[i].abs())))
                        .fold(0.0, f64::max);
                    (y5, en)
                }
                Err(_) => (y, f64::INFINITY),
            };
            if err <= 1.0 {
                t = if last { stop } else { t + hh };
                y = y5;
                tr.t.push(t);
                tr.x.push(y);
                tr.accepted += 1;
                let fac = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                let proposed = hh * if after_reject { fac.min(1.0) } else { fac };
                // A step clamped to land on a stop must not shrink the next one.
                h = if last { h.max(proposed) } else { proposed };
                after_reject = false;
            } else {
                tr.rejected += 1;
                h = hh * (0.9 * err.powf(-0.2)).clamp(0.2, 1.0);
                after_reject = true;
                if h.is_nan() || h <= 1e-12 * t.abs().max(1.0) {
                    tr.failure = Some(format!("step size underflow at t = {t:.6} s"));
                    return tr;
                }
            }
        }
    }
    tr
}

/// One closed-loop run: the law's parameters and the plant's. The plant differs from the law at
/// most in its linear drag D (m, g, J are the law's); the right sides of (47) and (46) carry the
/// mismatch term `G1 (D_law - D_plant) v1 / m`, zero in both runs of [`check`], whose plant drag
/// equals the law's (the condition of (64)).
struct Case {
    name: &'static str,
    law: Params,
    plant: Params,
}

/// The worst residual of every closed-loop row, over all runs.
#[derive(Default)]
struct Acc {
    w64: Worst,
    w64p: Worst,
    w64c: Worst,
    w24: Worst,
    w47: Worst,
    w61: Worst,
    w61p: Worst,
    w46: Worst,
    samples: usize,
    failed: bool,
}

/// What one run adds to the notes.
struct RunInfo {
    tr: Trajectory,
    n0: f64,
    omega3_min: f64,
    rot: (f64, f64),
    eta_at: Vec<String>,
}

/// Integrates `case` and adds its residuals to `acc`.
fn run_case<L: Law>(law: &L, case: &Case, config: &Config, acc: &mut Acc) -> RunInfo {
    let (t_end, rtol) = (config.t_end, config.rtol);
    let params = &case.law;
    let p = params.as_array();
    let reference = ReferenceTrajectory::PaperHelix;
    let x0 = paper_initial_state();
    let mut stops = vec![];
    if t_end > 10.0 {
        stops.push(10.0);
    }
    stops.push(t_end);
    let tr = integrate(
        law,
        reference,
        params,
        &case.plant,
        &x0,
        &stops,
        rtol,
        1e-12,
        config.max_steps,
    );
    let fd0: Fd<f64> = [0.0; f_d_hat::SIZE];
    let lift_p = lift(p);
    let lift_fd = lift(&fd0);
    let sigma = law.sigma();
    let (k1, k2, k3, k4) = (params.k1(), params.k2(), params.k3(), params.k4());
    let (gamma, m) = (params.gamma(), params.m());
    // The drag the law compensates (+ D v1 in (39)) minus the plant's (-D v1 in the drift).
    let dd: V3<f64> = core::array::from_fn(|i| params.d()[i] - case.plant.d()[i]);

    let oe0 = law.alpha_omega(&x0, &reference.r(0.0), p, &fd0).omega_e;
    let n0 = inf_norm(&oe0).max(1e-300);
    let (mut rot_min, mut rot_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut omega3_min = f64::INFINITY;
    let mut eta_at = Vec::new();
    for (&t, x) in tr.t.iter().zip(&tr.x) {
        let at = format!("{}, t = {t:.4} s", case.name);
        let r = reference.r(t);
        let rd = reference.r_shifted(t, 1);
        let th = law.thrust(x, &r, p, &fd0);
        let tau = law.tau(x, &r, p, &fd0);
        let xd = rhs(x, th.f, &tau, &case.plant, &[0.0; 3], &[0.0; 3]);
        let rot = law.rotors(th.f, &tau, p);
        omega3_min = omega3_min.min(th.omega_big[2]);
        for v in rot {
            rot_min = rot_min.min(v);
            rot_max = rot_max.max(v);
        }
        let (xs, rs) = (dual(x, &xd), dual(&r, &rd));
        let e = law.errors(&xs, &rs, &lift_p, &lift_fd);
        let ao = law.alpha_omega(&xs, &rs, &lift_p, &lift_fd);
        let chi = law.chi(x, &r, p, &fd0);
        let aq = law.alpha_q(x, &r, p, &fd0);
        let (eta1e, v1e, delta) = (e.eta1e.map(|d| d.re), e.v1e.map(|d| d.re), e.delta.re);
        let (z0, zbar, oe) = (ao.z0.re, ao.zbar.map(|d| d.re), ao.omega_e.map(|d| d.re));
        let v1: V3<f64> = part(x, lx::V1);
        let s_eta = eta1e.map(|v| sigma.eval(v));
        let s_v = v1e.map(|v| sigma.eval(v));

        // (64) solved: omega_e(t) = expm(-K4 t) omega_e(0), K4 diagonal.
        let pred: V3<f64> = core::array::from_fn(|i| (-k4[i] * t).exp() * oe0[i]);
        acc.w64.add(
            inf_norm(&core::array::from_fn::<f64, 3, _>(|i| oe[i] - pred[i])) / n0,
            &at,
        );
        // (64) pointwise, and with ERRATA 6's term.
        let oe_dot = eps(&ao.omega_e);
        let zc = cross(&zbar, &chi).map(|v| k3 * z0 * v);
        let rhs64: V3<f64> = core::array::from_fn(|i| -k4[i] * oe[i]);
        acc.w64p.add(rel_err(&oe_dot, &rhs64), &at);
        acc.w64c.add(
            rel_err(
                &oe_dot,
                &core::array::from_fn::<f64, 3, _>(|i| rhs64[i] + zc[i]),
            ),
            &at,
        );

        // (24)
        let rhs24: V3<f64> = core::array::from_fn(|i| -k1[i] * s_eta[i] / delta + v1e[i]);
        acc.w24.add(rel_err(&eps(&e.eta1e), &rhs24), &at);
        // (47) with H = R1(q) - R1(alpha_q) (ERRATA 5b), G1 of (26), and the drag the law
        // compensates but the plant does not have: G1 (f H e3 + (D_law - D_plant) v1) / m.
        let q = part(x, lx::Q);
        let he3: V3<f64> = core::array::from_fn(|i| r1_e3(&q)[i] - r1_e3(&aq)[i]);
        let g1 = |w: &V3<f64>| -> V3<f64> {
            let a: V3<f64> = core::array::from_fn(|i| k1[i] * s_eta[i] / (delta * delta));
            let d = dot(&v1, w);
            core::array::from_fn(|i| w[i] - a[i] * d)
        };
        let g1_force = g1(&core::array::from_fn(|i| th.f * he3[i] + dd[i] * v1[i]));
        let rhs47: V3<f64> =
            core::array::from_fn(|i| -k2[i] * s_v[i] - gamma * s_eta[i] + g1_force[i] / m);
        acc.w47.add(rel_err(&eps(&e.v1e), &rhs47), &at);
        // (61) corrected (ERRATA 7), and as printed.
        let g2m = g2(z0, &zbar);
        let g2oe = crate::math::mat_vec(&g2m, &oe);
        let lhs61 = [ao.z0.eps, ao.zbar[0].eps, ao.zbar[1].eps, ao.zbar[2].eps];
        let rhs61 = e61_rhs(k3, z0, &zbar, &oe, &chi);
        acc.w61.add(rel_err(&lhs61, &rhs61), &at);
        let g2t_z: V3<f64> = core::array::from_fn(|j| (0..3).map(|i| g2m[i][j] * zbar[i]).sum());
        let z0_printed = 0.5 * k3 * dot(&zbar, &g2t_z) - 0.5 * dot(&zbar, &oe);
        let rhs61p = [
            z0_printed,
            -0.5 * k3 * g2t_z[0] + 0.5 * g2oe[0],
            -0.5 * k3 * g2t_z[1] + 0.5 * g2oe[1],
            -0.5 * k3 * g2t_z[2] + 0.5 * g2oe[2],
        ];
        acc.w61p.add(rel_err(&lhs61, &rhs61p), &at);
        // (46): V2 = gamma V1 + |v1e|^2 / 2 (37), V1 = sum int_0^eta1e_i sigma (19), differentiated by
        // a Dual64 pass; against (46) with the same force term as (47).
        let v2: Dual64 = (0..3).fold(Dual64::from(0.0), |acc, i| {
            acc + Dual64::from(gamma) * sigma.integral(e.eta1e[i])
                + Dual64::from(0.5) * e.v1e[i] * e.v1e[i]
        });
        let rhs46 = -gamma * (0..3).map(|i| s_eta[i] * k1[i] * s_eta[i]).sum::<f64>() / delta
            - (0..3).map(|i| v1e[i] * k2[i] * s_v[i]).sum::<f64>()
            + dot(&v1e, &g1_force) / m;
        acc.w46.add(rel_err(&[v2.eps], &[rhs46]), &at);
        if t == 10.0 || t == t_end {
            eta_at.push(format!("|eta1e|({t} s) = {:.3e} m", inf_norm(&eta1e)));
        }
    }
    acc.samples += tr.t.len();
    acc.failed |= tr.failure.is_some();
    RunInfo {
        tr,
        n0,
        omega3_min,
        rot: (rot_min, rot_max),
        eta_at,
    }
}

/// The closed-loop rows and a few points along the trajectories for the pointwise checks.
///
/// Two runs of the paper's scenario (Section 6): with the paper's parameters (D = 0), and with
/// the linear drag of golden's drag points ([`crate::domain::DRAG`]) in the law and in the plant
/// (`quadtrack::plant::rhs` with the same `Params`, so the plant's drag equals the law's). Every
/// row is the worst over both runs; `n_points` trajectory points are spread over both, the
/// paper run's first.
pub(crate) fn check<L: Law>(law: &L, config: &Config) -> (Vec<Row>, Vec<Point>) {
    let (t_end, rtol, n_points) = (config.t_end, config.rtol, config.trajectory_points);
    let drag = with_drag(Params::paper());
    let cases = [
        Case {
            name: "paper",
            law: Params::paper(),
            plant: Params::paper(),
        },
        Case {
            name: "paper + drag",
            law: drag,
            plant: drag,
        },
    ];
    let mut acc = Acc::default();
    let runs: Vec<RunInfo> = cases
        .iter()
        .map(|c| run_case(law, c, config, &mut acc))
        .collect();

    let paper = law.variant() == Variant::Paper;
    let mut failure = String::new();
    for (c, r) in cases.iter().zip(&runs) {
        if let Some(f) = &r.tr.failure {
            failure += &format!("INTEGRATION FAILED ({}): {f}; ", c.name);
        }
    }
    if acc.failed {
        // A failed integration makes every row NaN (not measured).
        for w in [
            &mut acc.w64,
            &mut acc.w24,
            &mut acc.w47,
            &mut acc.w61,
            &mut acc.w61p,
            &mut acc.w46,
            &mut acc.w64p,
            &mut acc.w64c,
        ] {
            w.err = f64::NAN;
        }
    }
    let per_run = |f: &dyn Fn(&RunInfo) -> String| -> String {
        cases
            .iter()
            .zip(&runs)
            .map(|(c, r)| format!("{}: {}", c.name, f(r)))
            .collect::<Vec<_>>()
            .join("; ")
    };
    let run = format!(
        "{failure}{} over {t_end} s, rtol {rtol:.0e}",
        per_run(&|r| format!(
            "{} accepted / {} rejected steps",
            r.tr.accepted, r.tr.rejected
        ))
    );
    let n0s = per_run(&|r| format!("{:.3} rad/s", r.n0));
    // The paper variant is checked like any law (Expect::Pass): its derivative checks FAIL
    // (ERRATA 6, in the note).
    let note64 = if paper {
        format!(
            "variant paper: (55) misses + S(zbar) chi (ERRATA 6), so omega_e' = -K4 omega_e + k3 z0 S(zbar) chi; departure relative to |omega_e(0)|_inf ({n0s}), worst at {}; {run}",
            acc.w64.at
        )
    } else {
        format!(
            "relative to |omega_e(0)|_inf ({n0s}); worst at {}; {run}",
            acc.w64.at
        )
    };
    let samples = acc.samples;
    let eta = per_run(&|r| r.eta_at.join(", "));
    let omega3 = per_run(&|r| format!("{:.3} N", r.omega3_min));
    let rot = per_run(&|r| format!("[{:.3}, {:.3}] N", r.rot.0, r.rot.1));
    let mut rows = vec![
        Row::new(
            Section::ClosedLoop,
            "(64) omega_e(t) = expm(-K4 t) omega_e(0)",
            acc.w64.err,
            tol::expm(rtol),
            Expect::Pass,
            note64,
        )
        .points(acc.w64.count, samples)
        .predicted_if(paper, PAPER_ERRATA_6),
        Row::new(
            Section::ClosedLoop,
            "(64) omega_e' = -K4 omega_e along the trajectory [Dual64]",
            acc.w64p.err,
            tol::RESIDUAL,
            Expect::Pass,
            format!("worst at {}", acc.w64p.at),
        )
        .points(acc.w64p.count, samples)
        .predicted_if(paper, PAPER_ERRATA_6),
    ];
    if paper {
        rows.push(Row::new(
            Section::ClosedLoop,
            "ERRATA 6: omega_e' = -K4 omega_e + k3 z0 S(zbar) chi along the trajectory [Dual64]",
            acc.w64c.err,
            tol::RESIDUAL,
            Expect::Pass,
            "the paper's tau gives exactly this closed loop",
        )
        .points(acc.w64c.count, samples));
    }
    rows.extend([
        Row::new(
            Section::ClosedLoop,
            "(24) eta1e' = -K1 sigma(eta1e)/Delta + v1e",
            acc.w24.err,
            tol::RESIDUAL,
            Expect::Pass,
            format!("derivative along the closed-loop vector field by Dual64; {eta}"),
        )
        .points(acc.w24.count, samples),
        Row::new(
            Section::ClosedLoop,
            "(47) v1e' = -K2 sigma(v1e) - gamma sigma(eta1e) + G1 (f H e3 + (D - D_plant) v1) / m, H = R1(q) - R1(alpha_q)",
            acc.w47.err,
            tol::RESIDUAL,
            Expect::Pass,
            format!(
                "ERRATA 1, 2 ((25), (29)) and 5b enter here; drift -D_plant v1 / m, (39) + D v1; min Omega_3 along the runs ({omega3}) (ERRATA 9); worst at {}",
                acc.w47.at
            ),
        )
        .points(acc.w47.count, samples),
        Row::new(
            Section::ClosedLoop,
            "(61) ERRATA 7: z0' = k3/2 z0 |zbar|^2 - zbar^T omega_e/2, zbar' = -k3/2 z0^2 zbar + G2 omega_e/2 + S(zbar) chi",
            acc.w61.err,
            tol::RESIDUAL,
            Expect::Pass,
            format!("worst at {}", acc.w61.at),
        )
        .points(acc.w61.count, samples),
        Row::new(
            Section::ClosedLoop,
            "(61) as printed: zbar' = -k3/2 G2^T zbar + G2 omega_e/2",
            acc.w61p.err,
            tol::RESIDUAL,
            Expect::Fail,
            "misses a factor z0 and + S(zbar) chi (ERRATA 7)",
        )
        .points(acc.w61p.count, samples),
        Row::new(
            Section::ClosedLoop,
            "(46) V2' of (37), V1 = sum int sigma (19)",
            acc.w46.err,
            tol::RESIDUAL,
            Expect::Pass,
            format!(
                "sigma = {}; rotor forces along the runs ({rot}) (ERRATA 10)",
                law.sigma().as_str()
            ),
        )
        .points(acc.w46.count, samples),
    ]);

    // Points along the trajectories, evenly spread over the accepted steps of each run.
    let counts = [n_points - n_points / 2, n_points / 2];
    let fd0: Fd<f64> = [0.0; f_d_hat::SIZE];
    let mut pts = Vec::with_capacity(n_points);
    for ((c, r), k_max) in cases.iter().zip(&runs).zip(counts) {
        let n = r.tr.x.len();
        for k in 0..k_max.min(n) {
            let i = if k_max <= 1 {
                0
            } else {
                k * (n - 1) / (k_max - 1)
            };
            pts.push(Point {
                x: r.tr.x[i],
                params: c.law,
                fd: fd0,
                reference: ReferenceTrajectory::PaperHelix,
                t: r.tr.t[i],
                label: format!("closed-loop trajectory ({}) t = {:.4} s", c.name, r.tr.t[i]),
            });
        }
    }
    (rows, pts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dormand_prince_meets_its_tolerance_on_the_paper_scenario() {
        // The same run at a tolerance 1e3 tighter is the reference; the final state must agree to
        // about the looser tolerance.
        let law = crate::GeneratedLaw::default();
        let x0 = paper_initial_state();
        let a = integrate(
            &law,
            ReferenceTrajectory::PaperHelix,
            &Params::paper(),
            &Params::paper(),
            &x0,
            &[5.0],
            1e-8,
            1e-10,
            Config::default().max_steps,
        );
        let b = integrate(
            &law,
            ReferenceTrajectory::PaperHelix,
            &Params::paper(),
            &Params::paper(),
            &x0,
            &[5.0],
            1e-11,
            1e-13,
            Config::default().max_steps,
        );
        assert!(a.failure.is_none() && b.failure.is_none());
        assert_eq!(*a.t.last().unwrap(), 5.0);
        let e = rel_err(a.x.last().unwrap(), b.x.last().unwrap());
        assert!(e < 1e-7, "{e:e}");
        assert!(b.accepted > a.accepted);
    }

    #[test]
    fn a_run_that_needs_more_steps_than_the_bound_fails_and_says_so() {
        // The paper's scenario needs about 580 steps per 5 s at rtol 1e-10 (2318 over 20 s): a
        // bound of 200 stops it before 5 s, and every closed-loop row then fails (not measured).
        let law = crate::GeneratedLaw::default();
        let tr = integrate(
            &law,
            ReferenceTrajectory::PaperHelix,
            &Params::paper(),
            &Params::paper(),
            &paper_initial_state(),
            &[5.0],
            1e-10,
            1e-12,
            200,
        );
        assert_eq!(tr.accepted + tr.rejected, 200);
        assert!(*tr.t.last().unwrap() < 5.0);
        let why = tr.failure.expect("the bound must end the run");
        assert!(
            why.starts_with("integration did not finish: 200 steps"),
            "{why}"
        );
        let config = Config {
            t_end: 5.0,
            max_steps: 200,
            trajectory_points: 4,
            ..Config::default()
        };
        let (rows, _) = check(&law, &config);
        for r in &rows {
            assert!(!r.as_expected() && !r.measured(), "{r:?}");
        }
        assert!(
            rows[0]
                .note
                .contains("integration did not finish: 200 steps"),
            "{:?}",
            rows[0]
        );
        // The default bound leaves the same run untouched.
        let (rows, _) = check(
            &law,
            &Config {
                max_steps: Config::default().max_steps,
                ..config
            },
        );
        assert!(rows.iter().all(|r| r.as_expected()), "{rows:?}");
    }
}
