//! Verification of quadtrack's control law, on the law as currently generated.
//!
//! The checks hold for any law of the paper's form, so they also hold (or fail, and say where) for a
//! law that a user changed and regenerated. They see the law only through the [`Law`] trait:
//!
//! 1. **finite differences**: `chi` (49), `alpha_omega'` and `tau` (64) against Richardson-extrapolated
//!    central differences of the law's lower-order functions along the flow of the plant (1);
//! 2. **autodiff**: the same identities, plus (50) and a second-order one, by forward-mode dual
//!    numbers (`num-dual`) pushed through the law's own primal functions;
//! 3. **closed loop**: (64) solved, `omega_e(t) = expm(-K4 t) omega_e(0)`, and the residuals of
//!    (24), (47), (61) (as corrected by ERRATA 7) and (46) along the paper's scenario integrated by
//!    Dormand-Prince 5(4) at `rtol = 1e-10` with the law evaluated continuously, at most
//!    [`Config::max_steps`] steps per run (a run that needs more fails every closed-loop row);
//! 4. **properties and errata**: (47) and (61) at every point, `f R1(alpha_q) e3 = Omega`,
//!    dependencies (ERRATA 8), `q -> -q` (11), (66) inverts (3) (10), the
//!    infimum of det G1 (9), (33) (5b), the converged state, `tau_paper - tau_exact` (6).
//!
//! The points are at least 1000 seeded points of the valid domain (the golden domain of the build
//! step) plus points along the simulated closed-loop trajectory. Tolerances follow from each
//! method's error model: [`TOLERANCES`].
//!
//! ```no_run
//! let report = quadtrack_verify::run(&quadtrack_verify::Config::default());
//! print!("{report}");
//! std::process::exit(if report.ok() { 0 } else { 1 });
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod closed_loop;
pub mod domain;
pub mod independent;
pub mod law;
mod math;
mod pointwise;
mod report;
mod step;

pub use law::{Fault, GeneratedLaw, Law, Planted, Sigma, Variant};
pub use pointwise::FD_H;
pub use report::{Expect, Report, Row, Section};

use quadtrack_generated::{exact, paper};
use std::time::Instant;

/// The tolerances of the checks; the reasoning is in [`TOLERANCES`].
pub mod tol {
    /// Finite differences (Richardson, `h = 1e-3`), relative to `max(|reference|_inf, 1)`.
    pub const FD: f64 = 1e-8;
    /// Autodiff against the law's derivatives, relative to `max(|reference|_inf, 1)`.
    pub const AD: f64 = 1e-12;
    /// Exact identities (no derivative taken), relative to `max(|reference|_inf, 1)`.
    pub const EXACT: f64 = 1e-12;
    /// Closed-loop residuals (derivatives along the closed-loop vector field by Dual64), relative
    /// to `max(|left side|_inf, 1)`.
    pub const RESIDUAL: f64 = 1e-12;
    /// `omega_e(t)` against `expm(-K4 t) omega_e(0)`, relative to `|omega_e(0)|_inf`, for an
    /// integration at relative tolerance `rtol`: `max(10 rtol, 1e-12)`.
    pub fn expm(rtol: f64) -> f64 {
        (10.0 * rtol).max(1e-12)
    }
}

/// Why each tolerance is what it is (printed by `quadtrack verify --explain`, and in
/// docs/VERIFICATION.md).
pub const TOLERANCES: &str = include_str!("tolerances.txt");

/// [`TOLERANCES`].
pub fn tolerance_reasoning() -> &'static str {
    TOLERANCES
}

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Which generated variant [`run`] checks.
    pub variant: Variant,
    /// Domain points (at least 1000 for the issue's checks; fewer for quick runs).
    pub points: usize,
    /// Seed of the domain sample.
    pub seed: u64,
    /// Horizon of the closed-loop run [s].
    pub t_end: f64,
    /// Relative tolerance of the Dormand-Prince integration.
    pub rtol: f64,
    /// Points along the closed-loop trajectory added to the pointwise checks.
    pub trajectory_points: usize,
    /// The most Dormand-Prince steps (accepted and rejected) one closed-loop run may take; a run
    /// that needs more fails every closed-loop row with "integration did not finish". The
    /// default, 50,000, is about 21 times what the generated law needs at the default horizon and
    /// tolerance (docs/VERIFICATION.md, "Mutation campaign").
    pub max_steps: usize,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            variant: Variant::Exact,
            points: 1000,
            seed: 20261213,
            t_end: 20.0,
            rtol: 1e-10,
            trajectory_points: 64,
            max_steps: 50_000,
        }
    }
}

/// Verifies the generated law of `config.variant`: [`run_with`] on [`GeneratedLaw`], plus the
/// identity between the two generated variants, `tau_paper = tau_exact + k3 z0 J S(zbar) chi`
/// (ERRATA 6).
pub fn run(config: &Config) -> Report {
    let start = Instant::now();
    let law = GeneratedLaw::new(config.variant);
    let mut report = run_with(&law, config);
    let pts = domain::sample(&law, config.points, config.seed);
    let (mut worst, mut at, mut term) = (0.0_f64, String::new(), 0.0_f64);
    for pt in &pts {
        let r = pt.r();
        let se = exact::step(&pt.x, &r, pt.p(), &pt.fd);
        let tp = paper::tau(&pt.x, &r, pt.p(), &pt.fd).tau;
        let sc = math::cross(&se.zbar, &se.chi);
        let (k3, j) = (pt.params.k3(), pt.params.j());
        let extra: [f64; 3] = core::array::from_fn(|i| k3 * se.z0 * j[i] * sc[i]);
        let pred: [f64; 3] = core::array::from_fn(|i| se.tau[i] + extra[i]);
        let e = math::rel_err(&tp, &pred);
        if e > worst || e.is_nan() {
            worst = e;
            at = pt.label.clone();
        }
        term = term.max(math::inf_norm(&extra) / math::inf_norm(&se.tau).max(1e-300));
    }
    report.rows.push(
        Row::new(
            Section::Properties,
            "ERRATA 6: tau_paper = tau_exact + k3 z0 J S(zbar) chi",
            worst,
            tol::EXACT,
            Expect::Pass,
            format!(
                "the term reaches {:.1} % of |tau|_inf; worst at {at}",
                100.0 * term
            ),
        )
        .points(pts.len(), config.points),
    );
    for variant in [Variant::Exact, Variant::Paper] {
        report.rows.push(step::check(variant, &pts, config.points));
    }
    report.elapsed = start.elapsed();
    report
}

/// Verifies any [`Law`]: the closed-loop run, then every pointwise check at `config.points`
/// domain points and `config.trajectory_points` points of the trajectory.
pub fn run_with<L: Law>(law: &L, config: &Config) -> Report {
    let start = Instant::now();
    let (cl_rows, traj) = closed_loop::check(law, config);
    let pts = domain::sample(law, config.points, config.seed);
    let mut acc = pointwise::Pointwise::default();
    for pt in &pts {
        let a = pointwise::At::new(law, pt);
        acc.derivatives(law, &a);
        acc.properties(law, &a);
    }
    for pt in &traj {
        let a = pointwise::At::new(law, pt);
        acc.derivatives(law, &a);
    }
    // As many points as asked for: fewer (a law undefined almost everywhere, a failed
    // integration) fail the rows that miss them.
    let (fd, ad, props) = acc.rows(
        law.variant(),
        config.points + config.trajectory_points,
        config.points,
    );
    let mut rows = fd;
    rows.extend(ad);
    rows.extend(cl_rows);
    rows.extend(props);
    Report {
        law: law.name(),
        variant: law.variant(),
        domain_points: pts.len(),
        trajectory_points: traj.len(),
        seed: config.seed,
        elapsed: start.elapsed(),
        rows,
    }
}
