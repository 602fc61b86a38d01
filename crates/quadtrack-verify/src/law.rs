//! The law under test, as a trait: the checks of this crate see a law only through [`Law`], so they
//! hold for any law of the paper's form (the generated one, a regenerated one, or one with a fault
//! planted on purpose, [`Planted`]).

use core::fmt;
use quadtrack::layout::{self, p as lp};
use quadtrack_generated::{common, exact, paper};
use quadtrack_scalar::Scalar;

/// The state x of the law (slots of [`layout::x`]).
pub type X<S> = [S; layout::x::SIZE];
/// The reference sample r (slots of [`layout::r`]).
pub type R<S> = [S; layout::r::SIZE];
/// The parameters p (slots of [`layout::p`]).
pub type P<S> = [S; layout::p::SIZE];
/// The disturbance-force estimate F_d_hat (slots of [`layout::f_d_hat`]).
pub type Fd<S> = [S; layout::f_d_hat::SIZE];

/// Which reading of `alpha_omega'` (62)-(63) a law implements: the runtime's [`quadtrack::Variant`].
pub use quadtrack::Variant;

/// The smooth saturation sigma of Definition 3.1 that the law was generated with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Sigma {
    /// `sigma(x) = tanh(x)`, `V1 = sum log cosh(eta1e_i)` (19).
    #[default]
    Tanh,
    /// `sigma(x) = x / sqrt(1 + x^2)`, `V1 = sum (sqrt(1 + eta1e_i^2) - 1)` (19).
    Algebraic,
}

impl Sigma {
    /// The generator option of the crate `quadtrack-generated` was emitted with
    /// (`quadtrack_generated::SIGMA`), or `None` for an option this crate does not know.
    pub fn of_generated() -> Option<Sigma> {
        match quadtrack_generated::SIGMA {
            "tanh" => Some(Sigma::Tanh),
            "algebraic" => Some(Sigma::Algebraic),
            _ => None,
        }
    }

    /// `sigma(x)`.
    pub fn eval<S: Scalar>(self, x: S) -> S {
        match self {
            Sigma::Tanh => x.tanh(),
            Sigma::Algebraic => x / (S::cst(1.0) + x * x).sqrt(),
        }
    }

    /// `sigma'(x)` ((26)).
    pub fn deriv<S: Scalar>(self, x: S) -> S {
        match self {
            Sigma::Tanh => {
                let t = x.tanh();
                S::cst(1.0) - t * t
            }
            Sigma::Algebraic => {
                let s = S::cst(1.0) + x * x;
                S::cst(1.0) / (s * s * s).sqrt()
            }
        }
    }

    /// The integral `int_0^x sigma(s) ds` of (19), one component of `V1`.
    pub fn integral<S: Scalar>(self, x: S) -> S {
        match self {
            // log cosh x = |x| + log(1 + exp(-2|x|)) - log 2, without overflow.
            Sigma::Tanh => {
                let a = x.abs();
                a + (S::cst(1.0) + (S::cst(-2.0) * a).exp()).ln() - S::cst(core::f64::consts::LN_2)
            }
            Sigma::Algebraic => (S::cst(1.0) + x * x).sqrt() - S::cst(1.0),
        }
    }

    /// `"tanh"` or `"algebraic"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Sigma::Tanh => "tanh",
            Sigma::Algebraic => "algebraic",
        }
    }
}

/// Stage-1 errors (17), (21), (22), (27).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Errors<S> {
    /// `eta1e = eta1 - eta1d` (17).
    pub eta1e: [S; 3],
    /// `v1e = v1 - alpha_v1` (17).
    pub v1e: [S; 3],
    /// `alpha_v1` (21).
    pub alpha_v1: [S; 3],
    /// `Delta(v1)` (22).
    pub delta: S,
    /// `det G1` (27).
    pub det_g1: S,
}

/// `Omega` (39) and the thrust `f = |Omega|` (42).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thrust<S> {
    /// `Omega` (39), earth frame.
    pub omega_big: [S; 3],
    /// `f` (42).
    pub f: S,
}

/// `alpha_omega` (59) with `z0`, `zbar` (52) and `omega_e` (48).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AlphaOmega<S> {
    /// `alpha_omega` (59).
    pub alpha_omega: [S; 3],
    /// `z0` (52).
    pub z0: S,
    /// `zbar` (52).
    pub zbar: [S; 3],
    /// `omega_e = omega - alpha_omega` (48).
    pub omega_e: [S; 3],
}

/// A control law of the paper's form, as functions of the generated law's inputs x, r, p and
/// F_d_hat (sizes and slots of [`quadtrack::layout`]; codegen/README.md, "Inputs"), generic over the scalar so that
/// the checks can push dual numbers through the primal functions.
///
/// The checks assume only what the paper's construction makes true of any such law: the plant (1)
/// with `q' = K(q) omega`, `chi` the body rate of `alpha_q` (49), `alpha_omega'` its name, `tau` of
/// the form (63) (affine in `alpha_omega'` with coefficient `J`), and the rotor forces of (66).
pub trait Law {
    /// A name for the report.
    fn name(&self) -> String;
    /// Which reading of (62)-(63) the law claims to implement; decides which checks are expected
    /// to fail (ERRATA 6).
    fn variant(&self) -> Variant;
    /// The saturation function the law was built with (needed for (24), (47), (46)).
    fn sigma(&self) -> Sigma;
    /// (17), (21), (22), (27).
    fn errors<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> Errors<S>;
    /// (39), (42).
    fn thrust<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> Thrust<S>;
    /// `[alpha_phi, alpha_theta]` (44)-(45).
    fn alpha_eta2<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 2];
    /// `alpha_q` (36), (4).
    fn alpha_q<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 4];
    /// `chi` (50).
    fn chi<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 3];
    /// (59), (52), (48).
    fn alpha_omega<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> AlphaOmega<S>;
    /// `alpha_omega'` as the law computes it.
    fn alpha_omega_dot<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 3];
    /// The moment `tau` (63).
    fn tau<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 3];
    /// The rotor forces (66).
    fn rotors<S: Scalar>(&self, f: S, tau: &[S; 3], p: &P<S>) -> [S; 4];
}

/// The law in `quadtrack-generated`, as currently generated, in one of its two variants.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct GeneratedLaw {
    /// Which module's `alpha_omega_dot` and `tau`: `exact` or `paper`.
    pub variant: Variant,
}

impl GeneratedLaw {
    /// The generated law of the given variant.
    pub fn new(variant: Variant) -> Self {
        Self { variant }
    }
}

impl Law for GeneratedLaw {
    fn name(&self) -> String {
        format!(
            "quadtrack-generated {}::* (sigma = {}, {}, {})",
            self.variant,
            quadtrack_generated::SIGMA,
            quadtrack_generated::GENERATOR,
            quadtrack_generated::EMITTER
        )
    }
    fn variant(&self) -> Variant {
        self.variant
    }
    fn sigma(&self) -> Sigma {
        // An unknown option cannot be checked by (24), (47), (46); tanh is then a wrong guess that
        // the report makes visible (those rows fail), rather than a silent skip.
        Sigma::of_generated().unwrap_or(Sigma::Tanh)
    }
    fn errors<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> Errors<S> {
        let o = common::errors(x, r, p, fd);
        Errors {
            eta1e: o.eta1e,
            v1e: o.v1e,
            alpha_v1: o.alpha_v1,
            delta: o.delta,
            det_g1: o.det_g1,
        }
    }
    fn thrust<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> Thrust<S> {
        let o = common::f(x, r, p, fd);
        Thrust {
            omega_big: o.omega,
            f: o.f,
        }
    }
    fn alpha_eta2<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 2] {
        let o = common::alpha_eta2(x, r, p, fd);
        [o.alpha_phi, o.alpha_theta]
    }
    fn alpha_q<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 4] {
        common::alpha_q(x, r, p, fd).alpha_q
    }
    fn chi<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 3] {
        common::chi(x, r, p, fd).chi
    }
    fn alpha_omega<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> AlphaOmega<S> {
        let o = common::alpha_omega(x, r, p, fd);
        AlphaOmega {
            alpha_omega: o.alpha_omega,
            z0: o.z0,
            zbar: o.zbar,
            omega_e: o.omega_e,
        }
    }
    fn alpha_omega_dot<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 3] {
        match self.variant {
            Variant::Exact => exact::alpha_omega_dot(x, r, p, fd).alpha_omega_dot,
            Variant::Paper => paper::alpha_omega_dot(x, r, p, fd).alpha_omega_dot,
        }
    }
    fn tau<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 3] {
        match self.variant {
            Variant::Exact => exact::tau(x, r, p, fd).tau,
            Variant::Paper => paper::tau(x, r, p, fd).tau,
        }
    }
    fn rotors<S: Scalar>(&self, f: S, tau: &[S; 3], p: &P<S>) -> [S; 4] {
        common::rotors(f, tau, p).rotors
    }
}

/// An error planted on purpose in a law's derivative, to show that the checks catch it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// `chi[i]` negated in the law's `chi` output (a sign slip in (50)); `alpha_omega`,
    /// `alpha_omega'` and `tau` are left as they are, so (64) still holds and only the checks of
    /// `chi` itself, (49)/(50) and the `zbar` equation of (61), can see it.
    NegateChi(usize),
    /// `alpha_omega'` multiplied by a factor (a dropped or mis-scaled term), with `tau` made
    /// consistent with it through (63): `tau + J (alpha_omega'_faulty - alpha_omega')`.
    ScaleAlphaOmegaDot(f64),
    /// `alpha_omega'` minus `k3 z0 S(zbar) chi` (the paper's error of ERRATA 6 with the other
    /// sign), with `tau` made consistent as above.
    SubtractZChi,
    /// `alpha_omega` plus `[s F_d_hat_3, 0, 0]` (rad/s for `F_d_hat` in N): a term of the feedback
    /// of (59) that vanishes where `F_d_hat = 0`, as the term the campaign's mutant m0143 drops
    /// (docs/VERIFICATION.md, "Mutation campaign"). `F_d_hat` is constant along the flow, so
    /// `alpha_omega'` is unchanged and still exact, and `tau` follows from (63) with the changed
    /// `omega_e`: `tau + J K4 [s F_d_hat_3, 0, 0]`. (64) and every derivative check hold; the
    /// trajectory has `F_d_hat = 0`; only (61) at points with `F_d_hat_3 != 0` can see it.
    FeedbackOffset(f64),
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fault::NegateChi(i) => write!(f, "chi[{i}] negated"),
            Fault::ScaleAlphaOmegaDot(s) => {
                write!(f, "alpha_omega' scaled by {s} (tau consistent)")
            }
            Fault::SubtractZChi => write!(f, "alpha_omega' - k3 z0 S(zbar) chi (tau consistent)"),
            Fault::FeedbackOffset(s) => {
                write!(f, "alpha_omega + [{s} F_d_hat_3, 0, 0] (tau consistent)")
            }
        }
    }
}

/// A law with a [`Fault`] planted in it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Planted<L> {
    /// The law the fault is planted in.
    pub law: L,
    /// The fault.
    pub fault: Fault,
}

impl<L: Law> Planted<L> {
    /// `law` with `fault`.
    pub fn new(law: L, fault: Fault) -> Self {
        Self { law, fault }
    }

    /// `alpha_omega'` with the fault, and the change it makes.
    fn faulty_aw_dot<S: Scalar>(
        &self,
        x: &X<S>,
        r: &R<S>,
        p: &P<S>,
        fd: &Fd<S>,
    ) -> ([S; 3], [S; 3]) {
        let a = self.law.alpha_omega_dot(x, r, p, fd);
        let b = match self.fault {
            Fault::NegateChi(_) | Fault::FeedbackOffset(_) => a,
            Fault::ScaleAlphaOmegaDot(s) => a.map(|v| S::cst(s) * v),
            Fault::SubtractZChi => {
                let ao = self.law.alpha_omega(x, r, p, fd);
                let chi = self.law.chi(x, r, p, fd);
                let sc = crate::math::cross(&ao.zbar, &chi);
                core::array::from_fn(|i| a[i] - p[lp::K3] * ao.z0 * sc[i])
            }
        };
        (b, core::array::from_fn(|i| b[i] - a[i]))
    }

    /// What the fault adds to `alpha_omega` (zero but for [`Fault::FeedbackOffset`]).
    fn aw_offset<S: Scalar>(&self, fd: &Fd<S>) -> [S; 3] {
        let z = S::cst(0.0);
        match self.fault {
            Fault::FeedbackOffset(s) => [S::cst(s) * fd[2], z, z],
            _ => [z; 3],
        }
    }
}

impl<L: Law> Law for Planted<L> {
    fn name(&self) -> String {
        format!("{} with a planted fault: {}", self.law.name(), self.fault)
    }
    fn variant(&self) -> Variant {
        self.law.variant()
    }
    fn sigma(&self) -> Sigma {
        self.law.sigma()
    }
    fn errors<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> Errors<S> {
        self.law.errors(x, r, p, fd)
    }
    fn thrust<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> Thrust<S> {
        self.law.thrust(x, r, p, fd)
    }
    fn alpha_eta2<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 2] {
        self.law.alpha_eta2(x, r, p, fd)
    }
    fn alpha_q<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 4] {
        self.law.alpha_q(x, r, p, fd)
    }
    fn chi<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 3] {
        let mut c = self.law.chi(x, r, p, fd);
        if let Fault::NegateChi(i) = self.fault {
            c[i] = -c[i];
        }
        c
    }
    fn alpha_omega<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> AlphaOmega<S> {
        let mut ao = self.law.alpha_omega(x, r, p, fd);
        let off = self.aw_offset(fd);
        ao.alpha_omega = core::array::from_fn(|i| ao.alpha_omega[i] + off[i]);
        ao.omega_e = core::array::from_fn(|i| ao.omega_e[i] - off[i]);
        ao
    }
    fn alpha_omega_dot<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 3] {
        self.faulty_aw_dot(x, r, p, fd).0
    }
    fn tau<S: Scalar>(&self, x: &X<S>, r: &R<S>, p: &P<S>, fd: &Fd<S>) -> [S; 3] {
        let t = self.law.tau(x, r, p, fd);
        match self.fault {
            Fault::NegateChi(_) => t,
            Fault::FeedbackOffset(_) => {
                // (63): -J K4 omega_e with omega_e lowered by the offset.
                let off = self.aw_offset(fd);
                core::array::from_fn(|i| t[i] + p[lp::J][i] * p[lp::K4][i] * off[i])
            }
            _ => {
                let (_, d) = self.faulty_aw_dot(x, r, p, fd);
                core::array::from_fn(|i| t[i] + p[lp::J][i] * d[i])
            }
        }
    }
    fn rotors<S: Scalar>(&self, f: S, tau: &[S; 3], p: &P<S>) -> [S; 4] {
        self.law.rotors(f, tau, p)
    }
}
