//! Planted errors (issue item 6): a derivative broken on purpose is caught by at least two of the
//! three independent families of checks, finite differences (FD), autodiff through the generated
//! primal functions (AD) and the closed-loop identities; and the unbroken law passes everything.

use quadtrack_scalar::Scalar;
use quadtrack_verify::law::{AlphaOmega, Errors, Fd, Thrust, P, R, X};
use quadtrack_verify::{
    run, run_with, Config, Fault, GeneratedLaw, Law, Planted, Report, Section, Variant,
};

fn quick() -> Config {
    Config {
        points: 300,
        trajectory_points: 16,
        t_end: 5.0,
        ..Config::default()
    }
}

/// The rows that did not do what they were expected to do, by section.
fn caught(report: &Report, section: Section) -> Vec<String> {
    report
        .unexpected()
        .filter(|r| r.section == section)
        .map(|r| format!("{} ({:.2e})", r.check, r.max_error))
        .collect()
}

fn row_ok(report: &Report, prefix: &str) -> bool {
    report
        .row(prefix)
        .unwrap_or_else(|| panic!("no row {prefix:?}"))
        .as_expected()
}

#[test]
fn generated_exact_law_passes_every_check() {
    let report = run(&Config::default());
    println!("{report}");
    assert!(report.ok(), "{report}");
    assert!(report.domain_points >= 1000);
    // Every row counted its points: a pointwise row all 1000 (+ 64 along the trajectory for the
    // derivative rows), and step was compared with the single-stage functions in both variants.
    for r in &report.rows {
        assert!(
            r.points >= r.points_required && r.points_required >= 1,
            "{r:?}"
        );
    }
    for v in ["exact::step", "paper::step"] {
        let r = report.row(v).unwrap_or_else(|| panic!("no {v} row"));
        assert!(r.pass && r.points == 1000, "{r:?}");
    }
}

#[test]
fn a_planted_fault_in_a_derivative_is_not_explained_by_errata_6() {
    // The exact variant has no predicted failure: whatever fails is listed as unexplained.
    let law = Planted::new(GeneratedLaw::new(Variant::Exact), Fault::SubtractZChi);
    let text = run_with(&law, &quick()).to_string();
    assert!(!text.contains("why:"), "{text}");
    assert!(text.contains("not explained by a known erratum"), "{text}");
}

#[test]
fn generated_paper_law_fails_64_by_the_amount_of_errata_6() {
    let report = run(&Config {
        variant: Variant::Paper,
        ..Config::default()
    });
    println!("{report}");
    // `quadtrack verify --variant paper` exits non-zero: exactly the alpha_omega' and (64) checks
    // fail, each measured on every point asked for, and each one that ERRATA 6 predicts.
    assert!(!report.ok(), "{report}");
    let failed: Vec<&str> = report.unexpected().map(|r| r.check.as_str()).collect();
    assert_eq!(failed.len(), 6, "{failed:#?}");
    for r in report.unexpected() {
        assert!(
            r.check.contains("(64)") || r.check.starts_with("alpha_omega'"),
            "{r:?}"
        );
        assert!(r.measured() && r.predicted_failure.is_some(), "{r:?}");
    }
    // The reason is derived from those rows, and its term is confirmed by the "ERRATA 6:" rows.
    let text = report.to_string();
    assert!(
        text.contains("why: the paper variant reads (62)-(63) literally"),
        "{text}"
    );
    assert!(
        text.contains("ERRATA 6 predicts 6 of these failures"),
        "{text}"
    );
    assert!(!text.contains("not explained"), "{text}");
    let r = report.row("(64) omega_e(t) = expm").unwrap();
    assert!(!r.pass, "{r:?}");
    // ERRATA 6: about 1.6 % of |omega_e(0)|.
    assert!(
        (0.01..0.025).contains(&r.max_error),
        "departure {:.3e}",
        r.max_error
    );
    assert!(r.note.contains("ERRATA 6"));
}

#[test]
fn negated_chi_component_is_caught_by_fd_ad_and_61_but_leaves_64_intact() {
    let law = Planted::new(GeneratedLaw::new(Variant::Exact), Fault::NegateChi(1));
    let report = run_with(&law, &quick());
    let (fd, ad, cl) = (
        caught(&report, Section::FiniteDifferences),
        caught(&report, Section::Autodiff),
        caught(&report, Section::ClosedLoop),
    );
    println!("{}\nFD: {fd:?}\nAD: {ad:?}\nclosed loop: {cl:?}", law.fault);
    assert!(!row_ok(&report, "(49) K(alpha_q) chi = d/dt alpha_q [FD"));
    assert!(!row_ok(
        &report,
        "(49) K(alpha_q) chi = d/dt alpha_q [Dual64"
    ));
    assert!(!row_ok(&report, "(50) chi = W"));
    assert!(!row_ok(&report, "(61) ERRATA 7"));
    // tau is untouched, so omega_e still decays as expm(-K4 t).
    assert!(row_ok(&report, "(64) omega_e(t) = expm"));
    assert!(row_ok(&report, "(64) omega_e' = -K4 omega_e with tau [FD"));
    assert!(!fd.is_empty() && !ad.is_empty() && !cl.is_empty());
}

#[test]
fn scaled_alpha_omega_dot_is_caught_by_fd_ad_and_64() {
    let law = Planted::new(
        GeneratedLaw::new(Variant::Exact),
        Fault::ScaleAlphaOmegaDot(0.9),
    );
    let report = run_with(&law, &quick());
    let (fd, ad, cl) = (
        caught(&report, Section::FiniteDifferences),
        caught(&report, Section::Autodiff),
        caught(&report, Section::ClosedLoop),
    );
    println!("{}\nFD: {fd:?}\nAD: {ad:?}\nclosed loop: {cl:?}", law.fault);
    assert!(!row_ok(&report, "alpha_omega' = d/dt alpha_omega [FD"));
    assert!(!row_ok(&report, "alpha_omega' = d/dt alpha_omega [Dual64"));
    assert!(!row_ok(&report, "(64) omega_e(t) = expm"));
    // chi and the kinematics (61) are untouched.
    assert!(row_ok(&report, "(49) K(alpha_q) chi = d/dt alpha_q [FD"));
    assert!(row_ok(&report, "(61) ERRATA 7"));
    assert!(!fd.is_empty() && !ad.is_empty() && !cl.is_empty());
}

#[test]
fn a_dropped_z_chi_term_is_caught_like_the_papers_own_error() {
    let law = Planted::new(GeneratedLaw::new(Variant::Exact), Fault::SubtractZChi);
    let report = run_with(&law, &quick());
    let departure = report.row("(64) omega_e(t) = expm").unwrap().max_error;
    println!("{}: (64) departure {departure:.3e}", law.fault);
    assert!(!row_ok(&report, "alpha_omega' = d/dt alpha_omega [FD"));
    assert!(!row_ok(&report, "alpha_omega' = d/dt alpha_omega [Dual64"));
    assert!(!row_ok(&report, "(64) omega_e(t) = expm"));
    // The same size as the paper's error, with the other sign.
    assert!((0.005..0.05).contains(&departure), "{departure:e}");
}

/// The law with its drag compensation dropped: it is evaluated with D = 0 whatever the point's
/// parameters say, while the plant (and the flow the checks differentiate along) keeps the
/// point's D. A model error, not a derivation error: the law is self-consistent for D = 0.
struct DragBlind(GeneratedLaw);

fn no_drag<S: quadtrack_scalar::Scalar>(p: &P<S>) -> P<S> {
    let mut q = *p;
    for v in &mut q[quadtrack::layout::p::D] {
        *v = S::cst(0.0);
    }
    q
}

impl Law for DragBlind {
    fn name(&self) -> String {
        format!("{} evaluated with D = 0", self.0.name())
    }
    fn variant(&self) -> Variant {
        self.0.variant()
    }
    fn sigma(&self) -> quadtrack_verify::Sigma {
        self.0.sigma()
    }
    fn errors<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> Errors<S> {
        self.0.errors(x, r, &no_drag(p), fd)
    }
    fn thrust<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> Thrust<S> {
        self.0.thrust(x, r, &no_drag(p), fd)
    }
    fn alpha_eta2<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 2] {
        self.0.alpha_eta2(x, r, &no_drag(p), fd)
    }
    fn alpha_q<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 4] {
        self.0.alpha_q(x, r, &no_drag(p), fd)
    }
    fn chi<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 3] {
        self.0.chi(x, r, &no_drag(p), fd)
    }
    fn alpha_omega<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> AlphaOmega<S> {
        self.0.alpha_omega(x, r, &no_drag(p), fd)
    }
    fn alpha_omega_dot<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 3] {
        self.0.alpha_omega_dot(x, r, &no_drag(p), fd)
    }
    fn tau<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 3] {
        self.0.tau(x, r, &no_drag(p), fd)
    }
    fn rotors<S: Scalar>(&self, f: S, tau: &[S; 3], p: &P<S>) -> [S; 4] {
        self.0.rotors(f, tau, &no_drag(p))
    }
}

#[test]
fn the_domain_and_the_closed_loop_have_drag_and_a_drag_blind_law_is_caught() {
    // A third of the domain points carry golden's drag D = diag(0.15, 0.2, 0.3).
    let cfg = quick();
    let pts = quadtrack_verify::domain::sample(&GeneratedLaw::default(), cfg.points, cfg.seed);
    let with_drag = pts
        .iter()
        .filter(|p| p.params.d() == quadtrack::Vector3::from(quadtrack_verify::domain::DRAG))
        .count();
    assert!(
        with_drag >= cfg.points / 3,
        "{with_drag} of {} points",
        pts.len()
    );
    let ok = run_with(&GeneratedLaw::default(), &cfg);
    assert!(ok.ok(), "{ok}");
    assert!(
        ok.row("(64) omega_e(t) = expm")
            .unwrap()
            .note
            .contains("paper + drag"),
        "{ok}"
    );
    // Without its + D v1 in (39) (and in chi, alpha_omega'), the law's derivatives are those of
    // the drag-free flow: every family sees it at the drag points and along the drag run (FD and
    // AD of (49) and alpha_omega' at 7e-3 and 0.1, (64) solved 3e-3, (47) 0.6); (24), which is
    // kinematic, does not.
    let blind = run_with(&DragBlind(GeneratedLaw::default()), &cfg);
    let (fd, ad, cl) = (
        caught(&blind, Section::FiniteDifferences),
        caught(&blind, Section::Autodiff),
        caught(&blind, Section::ClosedLoop),
    );
    println!("drag-blind law\nFD: {fd:?}\nAD: {ad:?}\nclosed loop: {cl:?}");
    assert!(!row_ok(&blind, "alpha_omega' = d/dt alpha_omega [FD"));
    assert!(!row_ok(&blind, "alpha_omega' = d/dt alpha_omega [Dual64"));
    assert!(!row_ok(&blind, "(64) omega_e(t) = expm"));
    assert!(row_ok(&blind, "(24) eta1e'"));
    assert!(!fd.is_empty() && !ad.is_empty() && !cl.is_empty());
}

#[test]
fn a_feedback_term_that_vanishes_where_f_d_hat_is_zero_is_caught_by_61_at_every_point() {
    // The shape of the campaign's mutant m0143: the law stays consistent with its own derivatives
    // and the closed-loop runs have F_d_hat = 0, so only (61) at domain points with F_d_hat != 0
    // sees that alpha_omega - chi is no longer -k3 G2^T zbar.
    let law = Planted::new(
        GeneratedLaw::new(Variant::Exact),
        Fault::FeedbackOffset(0.1),
    );
    let report = run_with(&law, &quick());
    let unexpected: Vec<&str> = report.unexpected().map(|r| r.check.as_str()).collect();
    assert_eq!(unexpected.len(), 1, "{report}");
    let r = report.row("(61) at every point").unwrap();
    println!("{}: {unexpected:?}, {:.2e}", law.fault, r.max_error);
    assert!(!r.pass, "{r:?}");
    // |F_d_hat_3| <= 0.5 N at the domain points: the offset is at most 0.05 rad/s, and the
    // residual is half of G2 times it, relative to max(|right side|, 1).
    assert!(r.max_error > 1e-3 && r.max_error < 0.05, "{r:?}");
    assert!(row_ok(&report, "(61) ERRATA 7"));
    assert!(row_ok(
        &report,
        "(64) omega_e' = -K4 omega_e with tau [Dual64"
    ));
}
