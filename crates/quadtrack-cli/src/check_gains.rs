//! `quadtrack check-gains`: the paper's conditions, each with its margin (ERRATA 9).
//!
//! (28) as printed; the exact invertibility condition of G1; (6) for the reference; (41), reported
//! as void when rho0 <= 0, with a numerically searched minimum of Omega_3 over the valid domain in
//! its place (labelled numerical). (40)-(41) hold for the paper's drift, linear drag D = 0 only:
//! with D != 0 the report says so (the search evaluates Omega_3 of (39) with the law's D).

use quadtrack::conditions::{self, Condition41, ReferenceBounds};
use quadtrack::layout::{f_d_hat, r as lr};
use quadtrack::{Controller, State, Vector3, Vector4};
use quadtrack_sim::rng::Rng;
use std::fmt::Write;

/// A reference as a function of time returning the sample r (slots of `layout::r`).
pub type RefFn<'a> = &'a dyn Fn(f64) -> [f64; lr::SIZE];

/// Sup-norm bounds of a reference by sampling [0, horizon] densely (labelled "sampled").
pub fn sampled_bounds(reference: RefFn, horizon: f64) -> ReferenceBounds {
    let n = 20_000;
    let mut b = ReferenceBounds {
        rho1: 0.0,
        rho2: [0.0; 3],
    };
    for k in 0..=n {
        let r = reference(horizon * k as f64 / n as f64);
        let speed = r[lr::ETA1D_D1].iter().map(|v| v * v).sum::<f64>().sqrt();
        b.rho1 = b.rho1.max(speed);
        for (m, a) in b.rho2.iter_mut().zip(&r[lr::ETA1D_D2]) {
            *m = m.max(a.abs());
        }
    }
    b
}

/// The box of position errors the search covers: eta1e in [-ETA1E_MAX, ETA1E_MAX]^3 m.
pub const ETA1E_MAX: f64 = 100.0;
/// The ball of velocities the search covers: |v1|_2 <= V1_MAX m/s.
pub const V1_MAX: f64 = 20.0;

/// A point of the search, `[eta1e (3), v1 (3), t]`.
pub type SearchPoint = [f64; 7];

/// The box of the search: eta1e in [-eta1e_max, eta1e_max]^3 m, |v1|_2 <= v1_max m/s.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SearchBox {
    /// Half-width of the position-error box (m).
    pub eta1e_max: f64,
    /// Radius of the velocity ball (m/s).
    pub v1_max: f64,
}

/// check-gains' box: eta1e in [-100, 100]^3 m, |v1| <= 20 m/s.
pub const DEFAULT_BOX: SearchBox = SearchBox {
    eta1e_max: ETA1E_MAX,
    v1_max: V1_MAX,
};

/// Whether `z` lies in the search domain: eta1e in [-100, 100]^3 m, |v1|_2 <= 20 m/s,
/// t in [0, horizon].
pub fn in_domain(z: &SearchPoint, horizon: f64) -> bool {
    in_box(z, horizon, &DEFAULT_BOX)
}

/// Whether `z` lies in `bx` with t in [0, horizon].
pub fn in_box(z: &SearchPoint, horizon: f64, bx: &SearchBox) -> bool {
    let speed = (z[3] * z[3] + z[4] * z[4] + z[5] * z[5]).sqrt();
    z[..3].iter().all(|e| e.abs() <= bx.eta1e_max)
        && speed <= bx.v1_max
        && (0.0..=horizon).contains(&z[6])
}

/// The nearest point of the search domain: eta1e and t clamped, v1 scaled back onto the ball.
pub fn project(z: &SearchPoint, horizon: f64) -> SearchPoint {
    project_box(z, horizon, &DEFAULT_BOX)
}

/// [`project`] onto `bx`.
pub fn project_box(z: &SearchPoint, horizon: f64, bx: &SearchBox) -> SearchPoint {
    let mut y = *z;
    for e in &mut y[..3] {
        *e = e.clamp(-bx.eta1e_max, bx.eta1e_max);
    }
    let speed = (y[3] * y[3] + y[4] * y[4] + y[5] * y[5]).sqrt();
    if speed > bx.v1_max {
        // Slightly inside, so that rounding of the scaled components cannot leave the ball.
        let s = bx.v1_max / speed * (1.0 - f64::EPSILON);
        for v in &mut y[3..6] {
            *v *= s;
        }
    }
    y[6] = y[6].clamp(0.0, horizon);
    y
}

/// Minimum of Omega_3 found by a seeded random search plus pattern-search refinement over
/// eta1e in [-100, 100]^3 m, |v1| <= 20 m/s and t in [0, horizon]. Omega_3 depends on nothing else
/// (not on q or omega). Returns (min, eta1e, v1, t). A numerical estimate, not a bound.
pub fn search_min_omega3(
    ctrl: &Controller,
    reference: RefFn,
    horizon: f64,
    seed: u64,
) -> (f64, [f64; 3], [f64; 3], f64) {
    search_min_omega3_traced(ctrl, reference, horizon, seed, &mut |_| {})
}

/// [`search_min_omega3`], calling `visit` with every point at which Omega_3 is evaluated (the
/// start points and every step of the pattern search): each lies in the domain ([`in_domain`]),
/// since starts are drawn inside it and steps are projected onto it ([`project`]).
pub fn search_min_omega3_traced(
    ctrl: &Controller,
    reference: RefFn,
    horizon: f64,
    seed: u64,
    visit: &mut dyn FnMut(&SearchPoint),
) -> (f64, [f64; 3], [f64; 3], f64) {
    search_min_omega3_box(ctrl, reference, horizon, seed, &DEFAULT_BOX, visit)
}

/// [`search_min_omega3_traced`] over the box `bx` (the same seeded method, scaled to the box).
pub fn search_min_omega3_box(
    ctrl: &Controller,
    reference: RefFn,
    horizon: f64,
    seed: u64,
    bx: &SearchBox,
    visit: &mut dyn FnMut(&SearchPoint),
) -> (f64, [f64; 3], [f64; 3], f64) {
    let p = *ctrl.param_array();
    let mut eval = |z: &SearchPoint| -> f64 {
        visit(z);
        let r = reference(z[6]);
        let eta1d = &r[lr::ETA1D];
        let x = State {
            eta1: Vector3::new(eta1d[0] + z[0], eta1d[1] + z[1], eta1d[2] + z[2]),
            v1: Vector3::new(z[3], z[4], z[5]),
            q: Vector4::new(1.0, 0.0, 0.0, 0.0),
            omega: Vector3::zeros(),
        }
        .to_array();
        let o = quadtrack_generated::common::f(&x, &r, &p, &[0.0; f_d_hat::SIZE]);
        if o.omega[2].is_finite() {
            o.omega[2]
        } else {
            f64::INFINITY
        }
    };
    let mut rng = Rng(seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut starts: Vec<(f64, SearchPoint)> = (0..20_000)
        .map(|_| {
            // eta1e uniform in the box scaled by 10^U(-2, 0); v1 of speed U(0, 20) in a direction
            // uniform on the sphere (normalised Gaussians), so |v1| <= 20 (not 20 per axis).
            let scale = 10f64.powf(-2.0 * rng.uniform());
            let mut z = [0.0; 7];
            for v in z.iter_mut().take(3) {
                *v = scale * bx.eta1e_max * (2.0 * rng.uniform() - 1.0);
            }
            let speed = bx.v1_max * rng.uniform();
            let dir: [f64; 3] = core::array::from_fn(|_| rng.gauss());
            let n = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
            for (v, d) in z[3..6].iter_mut().zip(dir) {
                *v = if n > 0.0 { speed * d / n } else { 0.0 };
            }
            z[6] = horizon * rng.uniform();
            // Rounding of the products may put a component a few ulp outside: project.
            let z = project_box(&z, horizon, bx);
            (eval(&z), z)
        })
        .collect();
    starts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best = starts[0];
    for &(mut fz, mut z) in starts.iter().take(10) {
        let mut step = [5.0, 5.0, 5.0, 1.0, 1.0, 1.0, horizon / 20.0];
        for _ in 0..2000 {
            let mut improved = false;
            for i in 0..7 {
                for s in [1.0, -1.0] {
                    let mut y = z;
                    y[i] += s * step[i];
                    let y = project_box(&y, horizon, bx);
                    let fy = eval(&y);
                    if fy < fz {
                        (fz, z, improved) = (fy, y, true);
                    }
                }
            }
            if !improved {
                step.iter_mut().for_each(|s| *s *= 0.5);
                if step[3] < 1e-9 {
                    break;
                }
            }
        }
        if fz < best.0 {
            best = (fz, z);
        }
    }
    let z = best.1;
    (best.0, [z[0], z[1], z[2]], [z[3], z[4], z[5]], z[6])
}

/// The report text; `Ok(true)` when every condition the law needs holds (G1 invertible, (6), and
/// Omega_3 > 0 by (41) or, when (41) is void, by the numerical search).
pub fn report(ctrl: &Controller, reference: RefFn, horizon: f64, name: &str) -> (String, bool) {
    let params = ctrl.params();
    let mut s = String::new();
    let b = sampled_bounds(reference, horizon);
    let c28 = conditions::condition_28(params);
    let g1 = conditions::g1_invertibility_margin(params);
    let c6 = conditions::condition_6(params, &b);
    let _ = writeln!(s, "quadtrack check-gains: {name}");
    let _ = writeln!(s, "  reference bounds (sampled over [0, {horizon}] s): rho1 = sup|eta1d'| = {:.6}, sup|eta1d''| = [{:.3e}, {:.3e}, {:.3e}]",
        b.rho1, b.rho2[0], b.rho2[1], b.rho2[2]);
    let _ = writeln!(s);
    let _ = writeln!(s, "  {:<58} {:>12}  verdict", "condition", "margin");
    let verdict = |ok: bool| if ok { "holds" } else { "FAILS" };
    let _ = writeln!(
        s,
        "  {:<58} {:>12.6}  {}",
        "(28) 1 - (sqrt2/2)(k11+k12+k13) > 0, as printed",
        c28,
        verdict(c28 > 0.0)
    );
    let _ = writeln!(
        s,
        "  {:<58} {:>12.6}  {}",
        "G1 invertible: 1 - |K1|_2 3sqrt6/16 >= 0 (exact, ERRATA 9)",
        g1,
        verdict(g1 >= 0.0)
    );
    let _ = writeln!(
        s,
        "  {:<58} {:>12.6}  {}",
        "(6) rho5 = g - sup|zd''| > 0",
        c6,
        verdict(c6 > 0.0)
    );
    let mut ok = g1 >= 0.0 && c6 > 0.0;
    let d = params.d();
    let drag = d.iter().any(|&v| v != 0.0);
    if drag {
        let _ = writeln!(
            s,
            "  note: linear drag D = diag({:.3}, {:.3}, {:.3}) N s/m != 0. (40)-(41) are the paper's\n        bounds for its drift, i.e. for D = 0 only: they do not cover the + D v1 of (39).\n        The numerical search below evaluates Omega_3 with the law's D.",
            d[0], d[1], d[2]
        );
    }
    match conditions::condition_41(params, &b) {
        Condition41::Bound { rho0, omega3_star } => {
            let label = if drag {
                format!("(41) Omega_3 >= Omega_3* (rho0 = {rho0:.4}; D = 0 only)")
            } else {
                format!("(41) Omega_3 >= Omega_3* (rho0 = {rho0:.4})")
            };
            let _ = writeln!(
                s,
                "  {:<58} {:>12.6}  {}",
                label,
                omega3_star,
                verdict(omega3_star > 0.0)
            );
            ok &= omega3_star > 0.0;
        }
        Condition41::Void {
            rho0,
            printed_bound,
        } => {
            let _ = writeln!(
                s,
                "  {:<58} {:>12}  VOID",
                format!("(41) rho0 = {rho0:.4} <= 0"),
                "-"
            );
            let _ = writeln!(
                s,
                "      (40)-(41) divide by rho0 and say nothing here. Evaluated as printed they give\n      Omega_3 >= {printed_bound:.2} N, which only looks satisfied; it is not a bound."
            );
            let (m, e, v, t) = search_min_omega3(ctrl, reference, horizon, 1);
            let _ = writeln!(
                s,
                "  {:<58} {:>12.6}  {}",
                "min Omega_3 over the valid domain (NUMERICAL search)",
                m,
                verdict(m > 0.0)
            );
            let _ = writeln!(
                s,
                "      found at eta1e = [{:.2}, {:.2}, {:.2}] m, v1 = [{:.2}, {:.2}, {:.2}] m/s, t = {:.1} s;\n      a numerical estimate over eta1e in [-100,100]^3 m, |v1| <= 20 m/s, not a proof",
                e[0], e[1], e[2], v[0], v[1], v[2], t
            );
            ok &= m > 0.0;
        }
    }
    let _ = writeln!(s);
    if c28 <= 0.0 && g1 >= 0.0 {
        let _ = writeln!(s, "  (28) fails for these gains, but G1 stays invertible at every state: the bound (27) is loose.");
    }
    let _ = writeln!(
        s,
        "  overall: {}",
        if ok {
            "the law is defined along every state searched"
        } else {
            "a condition the law needs FAILS"
        }
    );
    (s, ok)
}
