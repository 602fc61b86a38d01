//! The pointwise checks: finite differences (issue item 1) and forward-mode autodiff through the
//! law's primal functions (item 2a) at every point, and the algebraic properties and errata.

use crate::domain::Point;
use crate::law::{Law, Variant, R, X};
use crate::math::{c, cross, dot, inf_norm, part, quat_rate, r1, r1_e3, rel_err, V3};
use crate::report::{Expect, Row, Section, PAPER_ERRATA_6};
use crate::tol;
use num_dual::{Dual2_64, Dual64};
use quadtrack::layout::{f_d_hat, r as lr, x as lx};
use quadtrack::plant::rhs;
use quadtrack::Params;
use quadtrack_scalar::Scalar;

/// The largest error seen so far and where; NaN is sticky (a non-finite result fails the check).
#[derive(Clone, Debug, Default)]
pub(crate) struct Worst {
    pub err: f64,
    pub at: String,
    pub count: usize,
}

impl Worst {
    pub fn add(&mut self, e: f64, at: &str) {
        self.count += 1;
        if self.err.is_nan() {
            return;
        }
        if e.is_nan() || e > self.err || self.at.is_empty() {
            self.err = if e.is_nan() {
                f64::NAN
            } else {
                e.max(self.err)
            };
            self.at = at.to_string();
        }
    }
}

// --- finite differences -------------------------------------------------------------------------

/// The step of the central differences, along the flow direction scaled to unit max-norm (so
/// that no input moves by more than `FD_H`). Error model in [`crate::TOLERANCES`].
pub const FD_H: f64 = 1e-3;

/// `d/dt g` along the direction `(xd, rd)` at `(x, r)`: Richardson extrapolation of two central
/// differences, `(4 D(h/2) - D(h)) / 3`, which cancels the `h^2` term of `D(h)`.
pub(crate) fn fd_rate<const N: usize>(
    g: impl Fn(&X<f64>, &R<f64>) -> [f64; N],
    x: &X<f64>,
    r: &R<f64>,
    xd: &X<f64>,
    rd: &R<f64>,
) -> [f64; N] {
    let n = inf_norm(xd).max(inf_norm(rd));
    if n == 0.0 || !n.is_finite() {
        return [if n == 0.0 { 0.0 } else { f64::NAN }; N];
    }
    let ux: X<f64> = core::array::from_fn(|i| xd[i] / n);
    let ur: R<f64> = core::array::from_fn(|i| rd[i] / n);
    let at = |s: f64| {
        let xs: X<f64> = core::array::from_fn(|i| x[i] + s * ux[i]);
        let rs: R<f64> = core::array::from_fn(|i| r[i] + s * ur[i]);
        g(&xs, &rs)
    };
    let central = |h: f64| {
        let (a, b) = (at(h), at(-h));
        core::array::from_fn::<f64, N, _>(|i| (a[i] - b[i]) / (2.0 * h))
    };
    let d1 = central(FD_H);
    let d2 = central(FD_H / 2.0);
    core::array::from_fn(|i| (4.0 * d2[i] - d1[i]) / 3.0 * n)
}

// --- dual numbers ---------------------------------------------------------------------------------

pub(crate) fn dual<const N: usize>(v: &[f64; N], d: &[f64; N]) -> [Dual64; N] {
    core::array::from_fn(|i| Dual64::new(v[i], d[i]))
}

pub(crate) fn lift<const N: usize>(v: &[f64; N]) -> [Dual64; N] {
    core::array::from_fn(|i| Dual64::from(v[i]))
}

pub(crate) fn eps<const N: usize>(v: &[Dual64; N]) -> [f64; N] {
    core::array::from_fn(|i| v[i].eps)
}

/// The Euler-rate matrix of (50) (ZYX, (4)): body rates from `[phi', theta', psi']`.
pub(crate) fn euler_w<S: Scalar>(phi: S, theta: S) -> [[S; 3]; 3] {
    let (sp, cp, st, ct) = (phi.sin(), phi.cos(), theta.sin(), theta.cos());
    let (z, o) = (c::<S>(0.0), c::<S>(1.0));
    [[o, z, -st], [z, cp, ct * sp], [z, -sp, ct * cp]]
}

fn add3(a: &V3<f64>, b: &V3<f64>) -> V3<f64> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// A point with everything the checks need: the inputs, the reference's first and second time
/// derivatives (exact), and the flow direction of the plant (1) under the law.
pub(crate) struct At<'a> {
    pub pt: &'a Point,
    pub x: X<f64>,
    pub r: R<f64>,
    pub rd: R<f64>,
    pub rdd: R<f64>,
    pub xd: X<f64>,
    pub f: f64,
    pub tau: V3<f64>,
}

impl<'a> At<'a> {
    pub fn new<L: Law>(law: &L, pt: &'a Point) -> Self {
        let r = pt.r();
        let f = law.thrust(&pt.x, &r, pt.p(), &pt.fd).f;
        let tau = law.tau(&pt.x, &r, pt.p(), &pt.fd);
        // The law's F_d_hat stands for the true disturbance and its D for the true drag (certainty
        // equivalence): the flow along which chi and alpha_omega' are defined has
        // v1' = -g e3 + (F_d_hat - D v1)/m + f R1(q) e3/m (rhs takes D from the point's Params).
        let f_d = part(&pt.fd, f_d_hat::F_D_HAT);
        let xd = rhs(&pt.x, f, &tau, &pt.params, &f_d, &[0.0; 3]);
        Self {
            pt,
            x: pt.x,
            r,
            rd: pt.reference.r_shifted(pt.t, 1),
            rdd: pt.reference.r_shifted(pt.t, 2),
            xd,
            f,
            tau,
        }
    }
}

/// Accumulators of every pointwise check.
#[derive(Default)]
pub(crate) struct Pointwise {
    fd_49: Worst,
    fd_aw: Worst,
    fd_aw_corr: Worst,
    fd_64: Worst,
    fd_64_corr: Worst,
    ad_49: Worst,
    ad_50: Worst,
    ad_aw: Worst,
    ad_aw_corr: Worst,
    ad_64: Worst,
    ad_64_corr: Worst,
    ad_2nd: Worst,
    e25: Worst,
    e25_printed: Worst,
    e29_printed: Worst,
    e47: Worst,
    e61: Worst,
    dep: Worst,
    dep_paper_list: Worst,
    sym: Worst,
    alloc: Worst,
    thrust_dir: Worst,
    det_margin: Worst,
    min_det: Option<(f64, String)>,
    h_printed: Worst,
    h_corrected: Worst,
    converged: Worst,
    /// Points of the derivative checks with a non-zero linear drag D.
    with_drag: usize,
}

impl Pointwise {
    /// The derivative checks (FD and AD) at one point.
    pub fn derivatives<L: Law>(&mut self, law: &L, a: &At<'_>) {
        let (p, fd, x, r, xd, rd) = (a.pt.p(), &a.pt.fd, &a.x, &a.r, &a.xd, &a.rd);
        let params = &a.pt.params;
        let at = a.pt.label.as_str();
        if params.d().iter().any(|&d| d != 0.0) {
            self.with_drag += 1;
        }
        let chi = law.chi(x, r, p, fd);
        let aq = law.alpha_q(x, r, p, fd);
        let ao = law.alpha_omega(x, r, p, fd);
        let aw_dot = law.alpha_omega_dot(x, r, p, fd);
        let (k3, k4) = (params.k3(), params.k4());
        let zc = cross(&ao.zbar, &chi).map(|v| k3 * ao.z0 * v);
        let lhs_49 = quat_rate(&aq, &chi);
        let lhs_64: V3<f64> = core::array::from_fn(|i| -k4[i] * ao.omega_e[i]);
        let paper = law.variant() == Variant::Paper;
        let aw_corr: V3<f64> = core::array::from_fn(|i| aw_dot[i] - zc[i]);
        let lhs_64_corr = add3(&lhs_64, &zc);

        // (1) finite differences of the lower-order functions along the flow.
        let d_aq = fd_rate(|x, r| law.alpha_q(x, r, p, fd), x, r, xd, rd);
        self.fd_49.add(rel_err(&lhs_49, &d_aq), at);
        let d_aw = fd_rate(
            |x, r| law.alpha_omega(x, r, p, fd).alpha_omega,
            x,
            r,
            xd,
            rd,
        );
        self.fd_aw.add(rel_err(&aw_dot, &d_aw), at);
        let d_oe = fd_rate(|x, r| law.alpha_omega(x, r, p, fd).omega_e, x, r, xd, rd);
        self.fd_64.add(rel_err(&lhs_64, &d_oe), at);
        if paper {
            self.fd_aw_corr.add(rel_err(&aw_corr, &d_aw), at);
            self.fd_64_corr.add(rel_err(&lhs_64_corr, &d_oe), at);
        }

        // (2a) one Dual64 pass through each primal function, seeded with the flow direction.
        let (xs, rs, ps, fs) = (dual(x, xd), dual(r, rd), lift(p), lift(fd));
        let aq_d = eps(&law.alpha_q(&xs, &rs, &ps, &fs));
        self.ad_49.add(rel_err(&lhs_49, &aq_d), at);
        let ae = law.alpha_eta2(&xs, &rs, &ps, &fs);
        let w = euler_w(ae[0].re, ae[1].re);
        let chi_50 = crate::math::mat_vec(&w, &[ae[0].eps, ae[1].eps, r[lr::PSID_D1]]);
        self.ad_50.add(rel_err(&chi, &chi_50), at);
        let ao_d = law.alpha_omega(&xs, &rs, &ps, &fs);
        let aw_d = eps(&ao_d.alpha_omega);
        let oe_d = eps(&ao_d.omega_e);
        self.ad_aw.add(rel_err(&aw_dot, &aw_d), at);
        self.ad_64.add(rel_err(&lhs_64, &oe_d), at);
        if paper {
            self.ad_aw_corr.add(rel_err(&aw_corr, &aw_d), at);
            self.ad_64_corr.add(rel_err(&lhs_64_corr, &oe_d), at);
        }

        // Second order: d/dt chi by a Dual64 pass through chi, against d^2/dt^2 of alpha_eta2 by a
        // Dual2 pass along the curve w(t) = w + w' t + w'' t^2 / 2 mapped by (50).
        let chi_d = eps(&law.chi(&xs, &rs, &ps, &fs));
        let f_d = law.thrust(&xs, &rs, &ps, &fs).f.eps;
        let xdd = second_rate(x, xd, params, a.f, f_d);
        let x2: X<Dual2_64> = core::array::from_fn(|i| Dual2_64::new(x[i], xd[i], xdd[i]));
        let r2: R<Dual2_64> = core::array::from_fn(|i| Dual2_64::new(r[i], rd[i], a.rdd[i]));
        let p2 = p.map(Dual2_64::from);
        let f2 = fd.map(Dual2_64::from);
        let ae2 = law.alpha_eta2(&x2, &r2, &p2, &f2);
        let phi = Dual64::new(ae2[0].re, ae2[0].v1);
        let theta = Dual64::new(ae2[1].re, ae2[1].v1);
        let rates = [
            Dual64::new(ae2[0].v1, ae2[0].v2),
            Dual64::new(ae2[1].v1, ae2[1].v2),
            Dual64::new(r[lr::PSID_D1], r[lr::PSID_D2]),
        ];
        let chi_t = crate::math::mat_vec(&euler_w(phi, theta), &rates);
        self.ad_2nd.add(rel_err(&chi_d, &eps(&chi_t)), at);

        // (25) with F1 of (29), ERRATA 1 and 2: v1e' (Dual64 through errors) against
        // G1 v1' + F1 - eta1d'' (v1' = -g e3 + (F_d_hat - D v1)/m + f R1(q) e3/m, the flow), and as
        // printed.
        let e = law.errors(&xs, &rs, &ps, &fs);
        let v1e_dot = eps(&e.v1e);
        let sigma = law.sigma();
        let (eta1e, delta) = (e.eta1e.map(|d| d.re), e.delta.re);
        let (v1, v1_dot): (V3<f64>, V3<f64>) = (part(x, lx::V1), part(xd, lx::V1));
        let k1 = params.k1();
        let g1_v1d: V3<f64> = {
            let d = dot(&v1, &v1_dot);
            core::array::from_fn(|i| v1_dot[i] - k1[i] * sigma.eval(eta1e[i]) * d / (delta * delta))
        };
        let f1 = |rel: &[f64]| -> V3<f64> {
            core::array::from_fn(|i| k1[i] * sigma.deriv(eta1e[i]) * (v1[i] - rel[i]) / delta)
        };
        let (f1_ok, f1_printed) = (f1(&r[lr::ETA1D_D1]), f1(&r[lr::ETA1D]));
        let rhs = |f1: &V3<f64>, last: &[f64]| -> V3<f64> {
            core::array::from_fn(|i| g1_v1d[i] + f1[i] - last[i])
        };
        self.e25
            .add(rel_err(&rhs(&f1_ok, &r[lr::ETA1D_D2]), &v1e_dot), at);
        self.e25_printed
            .add(rel_err(&rhs(&f1_ok, &r[lr::ETA1D_D1]), &v1e_dot), at);
        self.e29_printed
            .add(rel_err(&rhs(&f1_printed, &r[lr::ETA1D_D2]), &v1e_dot), at);

        // (47) at every point, not only along the trajectory: with the plant's drift equal to the
        // law's model (F_d = F_d_hat, the same D), v1e' = -K2 sigma(v1e) - gamma sigma(eta1e)
        // + G1 f H e3 / m, H = R1(q) - R1(alpha_q) (ERRATA 5b), G1 y = y - a (v1 . y) with
        // a = K1 sigma(eta1e) / Delta^2 (26). This is what certainty equivalence in (39) promises.
        let v1e: V3<f64> = e.v1e.map(|d| d.re);
        let (k2, gamma, m) = (params.k2(), params.gamma(), params.m());
        let (b, ba) = (r1_e3(&part(x, lx::Q)), r1_e3(&aq));
        let fhe3: V3<f64> = core::array::from_fn(|i| a.f * (b[i] - ba[i]) / m);
        let dv = dot(&v1, &fhe3);
        let want47: V3<f64> = core::array::from_fn(|i| {
            let ai = k1[i] * sigma.eval(eta1e[i]) / (delta * delta);
            -k2[i] * sigma.eval(v1e[i]) - gamma * sigma.eval(eta1e[i]) + fhe3[i] - ai * dv
        });
        self.e47.add(rel_err(&want47, &v1e_dot), at);

        // (61) corrected (ERRATA 7) at every point, not only along the trajectory: z0' and zbar'
        // (Dual64 through alpha_omega, whose z = conj(alpha_q) (x) q) against the right side built
        // from the law's own z0, zbar, omega_e and chi. This is (59) doing what (60) needs:
        // alpha_omega - chi = -k3 G2^T zbar with the z of the alpha_q the law steers to. It holds
        // for any omega (omega_e is the state's) and either variant's tau (z' needs no omega').
        let zb_d = eps(&ao_d.zbar);
        let lhs61 = [ao_d.z0.eps, zb_d[0], zb_d[1], zb_d[2]];
        let rhs61 = e61_rhs(k3, ao.z0, &ao.zbar, &ao.omega_e, &chi);
        self.e61.add(rel_err(&lhs61, &rhs61), at);
    }

    /// The algebraic properties and errata at one domain point.
    pub fn properties<L: Law>(&mut self, law: &L, a: &At<'_>) {
        let (p, fd, x, r) = (a.pt.p(), &a.pt.fd, &a.x, &a.r);
        let params = &a.pt.params;
        let at = a.pt.label.as_str();
        let chi = law.chi(x, r, p, fd);
        let ao = law.alpha_omega(x, r, p, fd);

        // ERRATA 8: chi and alpha_omega do not depend on omega, eta1d'''' or psid''...
        let mut x2 = *x;
        let mut r2 = *r;
        for (i, d) in [0.7, -1.3, 0.4].iter().enumerate() {
            x2[lx::OMEGA][i] += d;
            r2[lr::ETA1D_D4][i] += [1.0, -2.0, 0.5][i] * (1.0 + r[lr::ETA1D_D4][i].abs());
        }
        r2[lr::PSID_D2] += 0.3;
        let base = flat_ao(&ao, &chi);
        let moved = flat_ao(&law.alpha_omega(&x2, &r2, p, fd), &law.chi(&x2, &r2, p, fd));
        self.dep.add(rel_err(&moved, &base), at);
        // ...but they do depend on eta1d''' and psid' (the list after (59) omits them).
        let mut r3 = *r;
        for i in 0..3 {
            r3[lr::ETA1D_D3][i] += 0.1 * (1.0 + r[lr::ETA1D_D3][i].abs());
        }
        r3[lr::PSID_D1] += 0.05;
        let moved = flat_ao(&law.alpha_omega(x, &r3, p, fd), &law.chi(x, &r3, p, fd));
        self.dep_paper_list.add(rel_err(&moved, &base), at);

        // ERRATA 11: q and -q give the same f, tau, rotor forces; z0 and zbar change sign.
        let th = law.thrust(x, r, p, fd);
        let rot = law.rotors(th.f, &a.tau, p);
        let mut xn = *x;
        for v in &mut xn[lx::Q] {
            *v = -*v;
        }
        let thn = law.thrust(&xn, r, p, fd);
        let taun = law.tau(&xn, r, p, fd);
        let rotn = law.rotors(thn.f, &taun, p);
        let aon = law.alpha_omega(&xn, r, p, fd);
        let same = [
            th.f, a.tau[0], a.tau[1], a.tau[2], rot[0], rot[1], rot[2], rot[3],
        ];
        let same_n = [
            thn.f, taun[0], taun[1], taun[2], rotn[0], rotn[1], rotn[2], rotn[3],
        ];
        let flip = [ao.z0, ao.zbar[0], ao.zbar[1], ao.zbar[2]];
        let flip_n = [-aon.z0, -aon.zbar[0], -aon.zbar[1], -aon.zbar[2]];
        self.sym
            .add(rel_err(&same_n, &same).max(rel_err(&flip_n, &flip)), at);

        // ERRATA 10: the allocation (3) applied to the rotor forces of (66) gives back f and tau.
        let (l, ca) = (params.l(), params.ca());
        let back = [
            rot[0] + rot[1] + rot[2] + rot[3],
            l * (rot[3] - rot[1]),
            l * (rot[2] - rot[0]),
            ca * (-rot[0] + rot[1] - rot[2] + rot[3]),
        ];
        self.alloc
            .add(rel_err(&back, &[th.f, a.tau[0], a.tau[1], a.tau[2]]), at);

        // (36), (42)-(45): the virtual attitude turns the thrust into the force the position loop
        // asks for, f R1(alpha_q) e3 = Omega (39) (what makes (24)/(47) close at q = alpha_q).
        let aq_dir = law.alpha_q(x, r, p, fd);
        let b3 = crate::math::r1_e3(&aq_dir);
        let force: V3<f64> = core::array::from_fn(|i| th.f * b3[i]);
        self.thrust_dir.add(rel_err(&force, &th.omega_big), at);

        // ERRATA 9: det G1 >= 1 - |(k11, k12, k13)|_2 3 sqrt(6) / 16.
        let det = law.errors(x, r, p, fd).det_g1;
        let bound = quadtrack::conditions::g1_invertibility_margin(params);
        self.det_margin.add((bound - det).max(0.0), at);
        if self.min_det.as_ref().is_none_or(|(d, _)| det < *d) {
            self.min_det = Some((det, at.to_string()));
        }

        // ERRATA 5b: (33) as printed vs H = R1(q) - R1(alpha_q) of (32), and with the corrected
        // middle term.
        let aq = law.alpha_q(x, r, p, fd);
        let q = part(x, lx::Q);
        let (hp, hc) = h_of_33(&q, &aq);
        let (rq, ra) = (r1(&q), r1(&aq));
        let h: Vec<f64> = (0..9)
            .map(|k| rq[k / 3][k % 3] - ra[k / 3][k % 3])
            .collect();
        self.h_printed.add(rel_err(&hp, &h), at);
        self.h_corrected.add(rel_err(&hc, &h), at);

        // At the converged state the errors vanish and z = [1, 0].
        let mut xc = *x;
        xc[lx::ETA1].copy_from_slice(&r[lr::ETA1D]);
        xc[lx::V1].copy_from_slice(&r[lr::ETA1D_D1]);
        let aqc = law.alpha_q(&xc, r, p, fd);
        xc[lx::Q].copy_from_slice(&aqc);
        let awc = law.alpha_omega(&xc, r, p, fd).alpha_omega;
        xc[lx::OMEGA].copy_from_slice(&awc);
        let e = law.errors(&xc, r, p, fd);
        let aoc = law.alpha_omega(&xc, r, p, fd);
        let mut res = Vec::new();
        res.extend_from_slice(&e.eta1e);
        res.extend_from_slice(&e.v1e);
        res.extend_from_slice(&aoc.omega_e);
        res.extend_from_slice(&aoc.zbar);
        res.push(aoc.z0 - 1.0);
        self.converged.add(inf_norm(&res), at);
    }

    /// The rows, in the order FD, AD, properties; a derivative row must have been evaluated at
    /// `n_deriv` points (domain and trajectory), a property row at `n_domain` (domain only).
    pub fn rows(
        &self,
        variant: Variant,
        n_deriv: usize,
        n_domain: usize,
    ) -> (Vec<Row>, Vec<Row>, Vec<Row>) {
        let paper = variant == Variant::Paper;
        // The paper variant is checked like any law (Expect::Pass): its derivative checks FAIL
        // (ERRATA 6, in the note).
        let why6 = "variant paper: (55) misses + S(zbar) chi (ERRATA 6), alpha_omega' is off by k3 z0 S(zbar) chi; ";
        let w = |w: &Worst| format!("worst at {}", w.at);
        let n_of = |w: &Worst| format!("{} points ({} with D != 0); ", w.count, self.with_drag);
        let note6 = |wk: &Worst| {
            if paper {
                format!("{why6}{}", w(wk))
            } else {
                format!("{}{}", n_of(wk), w(wk))
            }
        };
        let mut fd = vec![
            Row::new(
                Section::FiniteDifferences,
                "(49) K(alpha_q) chi = d/dt alpha_q [FD of alpha_q]",
                self.fd_49.err,
                tol::FD,
                Expect::Pass,
                format!("{}{}", n_of(&self.fd_49), w(&self.fd_49)),
            )
            .points(self.fd_49.count, n_deriv),
            Row::new(
                Section::FiniteDifferences,
                "alpha_omega' = d/dt alpha_omega [FD of alpha_omega]",
                self.fd_aw.err,
                tol::FD,
                Expect::Pass,
                note6(&self.fd_aw),
            )
            .points(self.fd_aw.count, n_deriv)
            .predicted_if(paper, PAPER_ERRATA_6),
            Row::new(
                Section::FiniteDifferences,
                "(64) omega_e' = -K4 omega_e with tau [FD of omega_e along (1)]",
                self.fd_64.err,
                tol::FD,
                Expect::Pass,
                note6(&self.fd_64),
            )
            .points(self.fd_64.count, n_deriv)
            .predicted_if(paper, PAPER_ERRATA_6),
        ];
        let mut ad = vec![
            Row::new(
                Section::Autodiff,
                "(49) K(alpha_q) chi = d/dt alpha_q [Dual64 through alpha_q]",
                self.ad_49.err,
                tol::AD,
                Expect::Pass,
                format!("{}{}", n_of(&self.ad_49), w(&self.ad_49)),
            )
            .points(self.ad_49.count, n_deriv),
            Row::new(
                Section::Autodiff,
                "(50) chi = W(alpha_phi, alpha_theta) d/dt [alpha_phi, alpha_theta, psid] [Dual64 through alpha_eta2]",
                self.ad_50.err,
                tol::AD,
                Expect::Pass,
                format!("{}{}", n_of(&self.ad_50), w(&self.ad_50)),
            )
            .points(self.ad_50.count, n_deriv),
            Row::new(
                Section::Autodiff,
                "alpha_omega' = d/dt alpha_omega [Dual64 through alpha_omega]",
                self.ad_aw.err,
                tol::AD,
                Expect::Pass,
                note6(&self.ad_aw),
            )
            .points(self.ad_aw.count, n_deriv)
            .predicted_if(paper, PAPER_ERRATA_6),
            Row::new(
                Section::Autodiff,
                "(64) omega_e' = -K4 omega_e with tau [Dual64 through omega_e along (1)]",
                self.ad_64.err,
                tol::AD,
                Expect::Pass,
                note6(&self.ad_64),
            )
            .points(self.ad_64.count, n_deriv)
            .predicted_if(paper, PAPER_ERRATA_6),
            Row::new(
                Section::Autodiff,
                "d/dt chi [Dual64 through chi] = d/dt of (50) [Dual2 through alpha_eta2]",
                self.ad_2nd.err,
                tol::AD,
                Expect::Pass,
                format!(
                    "{}second order along w + w' t + w'' t^2/2, w'' of (1); {}",
                    n_of(&self.ad_2nd),
                    w(&self.ad_2nd)
                ),
            )
            .points(self.ad_2nd.count, n_deriv),
        ];
        if paper {
            fd.push(
                Row::new(
                    Section::FiniteDifferences,
                    "ERRATA 6: alpha_omega' - k3 z0 S(zbar) chi = d/dt alpha_omega [FD]",
                    self.fd_aw_corr.err,
                    tol::FD,
                    Expect::Pass,
                    "the paper variant's alpha_omega' is off by exactly the term ERRATA 6 names",
                )
                .points(self.fd_aw_corr.count, n_deriv),
            );
            fd.push(
                Row::new(
                    Section::FiniteDifferences,
                    "ERRATA 6: omega_e' = -K4 omega_e + k3 z0 S(zbar) chi [FD along (1)]",
                    self.fd_64_corr.err,
                    tol::FD,
                    Expect::Pass,
                    "what the paper's tau gives instead of (64)",
                )
                .points(self.fd_64_corr.count, n_deriv),
            );
            ad.push(
                Row::new(
                    Section::Autodiff,
                    "ERRATA 6: alpha_omega' - k3 z0 S(zbar) chi = d/dt alpha_omega [Dual64]",
                    self.ad_aw_corr.err,
                    tol::AD,
                    Expect::Pass,
                    "the paper variant's alpha_omega' is off by exactly the term ERRATA 6 names",
                )
                .points(self.ad_aw_corr.count, n_deriv),
            );
            ad.push(
                Row::new(
                    Section::Autodiff,
                    "ERRATA 6: omega_e' = -K4 omega_e + k3 z0 S(zbar) chi [Dual64 along (1)]",
                    self.ad_64_corr.err,
                    tol::AD,
                    Expect::Pass,
                    "what the paper's tau gives instead of (64)",
                )
                .points(self.ad_64_corr.count, n_deriv),
            );
        }
        let (min_det, min_at) = self.min_det.clone().unwrap_or((f64::NAN, String::new()));
        let props = vec![
            Row::new(
                Section::Properties,
                "ERRATA 1, 2: (25) v1e' = G1 v1' + F1 - eta1d'', F1 = K1 sigma'(eta1e)(v1 - eta1d')/Delta (29) [Dual64 through errors]",
                self.e25.err,
                tol::AD,
                Expect::Pass,
                format!("{}v1' = -g e3 + (F_d_hat - D v1)/m + f R1(q) e3/m; worst at {}", n_of(&self.e25), self.e25.at),
            )
            .points(self.e25.count, n_deriv),
            Row::new(
                Section::Properties,
                "(47) at every point: v1e' = -K2 sigma(v1e) - gamma sigma(eta1e) + G1 f H e3/m [Dual64 through errors]",
                self.e47.err,
                tol::AD,
                Expect::Pass,
                format!("{}the plant's drift = the law's model (F_d = F_d_hat, D); worst at {}", n_of(&self.e47), self.e47.at),
            )
            .points(self.e47.count, n_deriv),
            Row::new(
                Section::Properties,
                "(61) at every point, ERRATA 7: z0' = k3/2 z0 |zbar|^2 - zbar^T omega_e/2, zbar' = -k3/2 z0^2 zbar + G2 omega_e/2 + S(zbar) chi [Dual64 through alpha_omega]",
                self.e61.err,
                tol::AD,
                Expect::Pass,
                format!("{}(59)'s feedback is -k3 G2^T zbar of the law's own z, so (60) closes; worst at {}", n_of(&self.e61), self.e61.at),
            )
            .points(self.e61.count, n_deriv),
            Row::new(
                Section::Properties,
                "ERRATA 1: (25) as printed (last term eta1d')",
                self.e25_printed.err,
                tol::AD,
                Expect::Fail,
                "the last term is eta1d''",
            )
            .points(self.e25_printed.count, n_deriv),
            Row::new(
                Section::Properties,
                "ERRATA 2: (29) as printed (factor v1 - eta1d)",
                self.e29_printed.err,
                tol::AD,
                Expect::Fail,
                "the factor is v1 - eta1d'",
            )
            .points(self.e29_printed.count, n_deriv),
            Row::new(
                Section::Properties,
                "ERRATA 8: chi, alpha_omega, z independent of omega, eta1d'''', psid''",
                self.dep.err,
                tol::EXACT,
                Expect::Pass,
                if self.dep.err == 0.0 {
                    format!("{} points, inputs moved by O(1): bitwise no change", self.dep.count)
                } else {
                    format!("{} points, inputs moved by O(1); worst at {}", self.dep.count, self.dep.at)
                },
            )
            .points(self.dep.count, n_domain),
            Row::new(
                Section::Properties,
                "ERRATA 8: the list after (59) (alpha_omega independent of eta1d''', psid')",
                self.dep_paper_list.err,
                tol::EXACT,
                Expect::Fail,
                "change of [alpha_omega, z0, zbar, chi] when eta1d''' and psid' move: they are needed",
            )
            .points(self.dep_paper_list.count, n_domain),
            Row::new(
                Section::Properties,
                "ERRATA 11: q -> -q: same f, tau, rotor forces; z0, zbar change sign",
                self.sym.err,
                tol::EXACT,
                Expect::Pass,
                if self.sym.err == 0.0 {
                    format!("bitwise equal at all {} points", self.sym.count)
                } else {
                    format!("worst at {}", self.sym.at)
                },
            )
            .points(self.sym.count, n_domain),
            Row::new(
                Section::Properties,
                "ERRATA 10: (3) applied to the rotor forces of (66) = [f, tau]",
                self.alloc.err,
                tol::EXACT,
                Expect::Pass,
                "(66) is exactly the inverse of (3)",
            )
            .points(self.alloc.count, n_domain),
            Row::new(
                Section::Properties,
                "(36), (44)-(45): f R1(alpha_q) e3 = Omega (39)",
                self.thrust_dir.err,
                tol::EXACT,
                Expect::Pass,
                format!(
                    "the virtual attitude delivers the force the position loop asks for; {}",
                    w(&self.thrust_dir)
                ),
            )
            .points(self.thrust_dir.count, n_domain),
            Row::new(
                Section::Properties,
                "ERRATA 9: det G1 >= 1 - |(k11,k12,k13)|_2 3 sqrt(6)/16 (shortfall)",
                self.det_margin.err,
                0.0,
                Expect::Pass,
                format!(
                    "min det G1 = {min_det:.4} at {min_at}; infimum 0.6022 for the paper's gains, while (28) gives 1 - (sqrt 2/2)(1.5) = -0.0607"
                ),
            )
            .points(self.det_margin.count, n_domain),
            Row::new(
                Section::Properties,
                "ERRATA 5b: (33) as printed = R1(q) - R1(alpha_q)",
                self.h_printed.err,
                tol::EXACT,
                Expect::Fail,
                "printed middle term 2 qe (qe^T +- 2 aq^T) is off by O(1)",
            )
            .points(self.h_printed.count, n_domain),
            Row::new(
                Section::Properties,
                "ERRATA 5b: (33) with 2 (qe qe^T +- qe aq^T +- aq qe^T) = R1(q) - R1(alpha_q)",
                self.h_corrected.err,
                tol::EXACT,
                Expect::Pass,
                "the corrected expansion, so (47) and (46) are checked with H = R1(q) - R1(alpha_q)",
            )
            .points(self.h_corrected.count, n_domain),
            Row::new(
                Section::Properties,
                "converged state (eta1 = eta1d, v1 = eta1d', q = alpha_q, omega = alpha_omega): errors 0, z = [1, 0]",
                self.converged.err,
                tol::EXACT,
                Expect::Pass,
                "max |eta1e|, |v1e|, |omega_e|, |zbar|, |z0 - 1|",
            )
            .points(self.converged.count, n_domain),
        ];
        (fd, ad, props)
    }
}

/// The right side of (61) as corrected by ERRATA 7, `[z0', zbar']`:
/// `z0' = k3/2 z0 |zbar|^2 - zbar^T omega_e / 2`, `zbar' = -k3/2 z0^2 zbar + G2 omega_e / 2 + S(zbar) chi`
/// ((59) substituted into the exact kinematics of z = conj(alpha_q) (x) q, G2 of (56)).
pub(crate) fn e61_rhs(
    k3: f64,
    z0: f64,
    zbar: &V3<f64>,
    omega_e: &V3<f64>,
    chi: &V3<f64>,
) -> [f64; 4] {
    let g2oe = crate::math::mat_vec(&crate::math::g2(z0, zbar), omega_e);
    let sc = cross(zbar, chi);
    let zz = dot(zbar, zbar);
    let zb = |i: usize| -0.5 * k3 * z0 * z0 * zbar[i] + 0.5 * g2oe[i] + sc[i];
    [
        0.5 * k3 * z0 * zz - 0.5 * dot(zbar, omega_e),
        zb(0),
        zb(1),
        zb(2),
    ]
}

fn flat_ao(ao: &crate::law::AlphaOmega<f64>, chi: &V3<f64>) -> [f64; 10] {
    [
        ao.alpha_omega[0],
        ao.alpha_omega[1],
        ao.alpha_omega[2],
        ao.z0,
        ao.zbar[0],
        ao.zbar[1],
        ao.zbar[2],
        chi[0],
        chi[1],
        chi[2],
    ]
}

/// The second time derivative of the state along (1), as far as the law's lower-order functions
/// can depend on it: `eta1'' = v1'`, `v1'' = (f' R1(q) e3 + f R1(q) S(omega) e3 - D v1') / m`
/// (`F_d_hat` held, the linear drag D of `params`),
/// `q'' = K(q') omega + K(q) omega'`; `omega''` (which would need `tau'`) is set to 0: none of
/// `alpha_eta2`, `alpha_q`, `chi` depends on `omega` (checked, ERRATA 8).
fn second_rate(x: &X<f64>, xd: &X<f64>, params: &Params, f: f64, f_dot: f64) -> X<f64> {
    let (q, qd) = (part(x, lx::Q), part(xd, lx::Q));
    let (w, wd): (V3<f64>, V3<f64>) = (part(x, lx::OMEGA), part(xd, lx::OMEGA));
    let b3 = r1_e3(&q);
    let rq = r1(&q);
    let we3 = [w[1], -w[0], 0.0]; // S(omega) e3 = omega x e3
    let rwe3 = crate::math::mat_vec(&rq, &we3);
    let qdd1 = quat_rate(&qd, &w);
    let qdd2 = quat_rate(&q, &wd);
    let mut out = [0.0; lx::SIZE];
    out[lx::ETA1].copy_from_slice(&xd[lx::V1]);
    let (d, v1_dot) = (params.d(), &xd[lx::V1]);
    for i in 0..3 {
        out[lx::V1][i] = (f_dot * b3[i] + f * rwe3[i] - d[i] * v1_dot[i]) / params.m();
    }
    for i in 0..4 {
        out[lx::Q][i] = qdd1[i] + qdd2[i];
    }
    out
}

/// `H(qe, alpha_q)` of (33) as printed and with ERRATA 5b's middle term, for `qe = q - s alpha_q`
/// with `s = sign(alpha_q^T q)` (the branch of (31) with `qe` small near convergence; the
/// printed `+-` is then `s`), both as 9 entries row-major.
fn h_of_33(q: &[f64; 4], aq: &[f64; 4]) -> ([f64; 9], [f64; 9]) {
    let z0: f64 = (0..4).map(|i| q[i] * aq[i]).sum();
    let s = if z0 >= 0.0 { 1.0 } else { -1.0 };
    let qe: [f64; 4] = core::array::from_fn(|i| q[i] - s * aq[i]);
    let (e0, eb) = (qe[0], [qe[1], qe[2], qe[3]]);
    let (a0, ab) = (aq[0], [aq[1], aq[2], aq[3]]);
    let scal = e0 * (e0 + 2.0 * s * a0) - dot(&eb, &eb) - 2.0 * s * dot(&eb, &ab);
    let se = crate::math::skew(&eb);
    let sa = crate::math::skew(&ab);
    let mut hp = [0.0; 9];
    let mut hc = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            let d = if i == j { scal } else { 0.0 };
            let last = 2.0 * (e0 * se[i][j] + s * e0 * sa[i][j] + s * a0 * se[i][j]);
            let printed = 2.0 * eb[i] * (eb[j] + 2.0 * s * ab[j]);
            let corrected = 2.0 * (eb[i] * eb[j] + s * eb[i] * ab[j] + s * ab[i] * eb[j]);
            hp[3 * i + j] = d + printed + last;
            hc[3 * i + j] = d + corrected + last;
        }
    }
    (hp, hc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn richardson_differences_are_exact_for_quartics() {
        // D(h) has error h^2/6 g''' + h^4/120 g^(5): Richardson removes the first, quartics have no
        // fifth derivative, so only rounding remains.
        // g depends on the first position entry and the first reference entry only.
        let (xi, ri) = (lx::ETA1.start, lr::ETA1D.start);
        let g = |x: &X<f64>, r: &R<f64>| {
            let s = x[xi] + 2.0 * r[ri];
            [s.powi(4) - 3.0 * s.powi(3) + s]
        };
        let (mut x, mut r) = ([0.0; lx::SIZE], [0.0; lr::SIZE]);
        x[xi] = 0.3;
        r[ri] = -0.1;
        let (mut xd, mut rd) = ([0.0; lx::SIZE], [0.0; lr::SIZE]);
        xd[xi] = 4.0;
        rd[ri] = -0.5;
        let d = fd_rate(g, &x, &r, &xd, &rd);
        let s: f64 = 0.1;
        let exact = (4.0 * s.powi(3) - 9.0 * s * s + 1.0) * 3.0;
        assert!((d[0] - exact).abs() < 1e-11, "{} vs {exact}", d[0]);
    }

    #[test]
    fn sigma_integral_and_derivative_are_consistent() {
        for sigma in [crate::Sigma::Tanh, crate::Sigma::Algebraic] {
            for x in [-30.0, -2.0, -0.1, 0.0, 0.5, 3.0, 40.0] {
                let v = sigma.integral(Dual64::new(x, 1.0));
                assert!((v.eps - sigma.eval(x)).abs() < 1e-15, "{sigma:?} at {x}");
                let d = sigma.eval(Dual64::new(x, 1.0)).eps;
                assert!((d - sigma.deriv(x)).abs() < 1e-15, "{sigma:?}' at {x}");
                assert!(v.re >= 0.0);
            }
        }
    }

    #[test]
    fn euler_matrix_maps_euler_rates_to_body_rates() {
        // (4) ZYX: q(eta2) = qz(psi) qy(theta) qx(phi); its body rate for eta2' is W eta2'.
        let q = |e: [Dual64; 3]| {
            let h = Dual64::from(0.5);
            let (c1, s1) = ((e[0] * h).cos(), (e[0] * h).sin());
            let (c2, s2) = ((e[1] * h).cos(), (e[1] * h).sin());
            let (c3, s3) = ((e[2] * h).cos(), (e[2] * h).sin());
            [
                c1 * c2 * c3 + s1 * s2 * s3,
                s1 * c2 * c3 - c1 * s2 * s3,
                c1 * s2 * c3 + s1 * c2 * s3,
                c1 * c2 * s3 - s1 * s2 * c3,
            ]
        };
        let (e, ed) = ([0.3, -0.7, 1.9], [0.2, 0.5, -0.4]);
        let qq = q(dual(&e, &ed));
        let (q0, qd) = (qq.map(|d| d.re), eps(&qq));
        let w = crate::math::mat_vec(&euler_w(e[0], e[1]), &ed);
        let k = quat_rate(&q0, &w);
        assert!(rel_err(&k, &qd) < 1e-15, "{k:?} vs {qd:?}");
    }
}
