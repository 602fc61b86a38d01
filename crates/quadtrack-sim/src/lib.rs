//! Simulation of the quadrotor tracking law of K. D. Do (plant, integrators, references,
//! observers, scenario files, driver, outputs, plots).
//!
//! The control law is not in this crate: it is plugged in through [`ControlLaw`] and a
//! [`LawFactory`]. Stand-in laws for tests live in [`law`] ([`law::ConstantLaw`],
//! [`law::PdLaw`]).
//!
//! One vocabulary with the runtime: the law's parameters are [`quadtrack::Params`] (a second
//! `Params` for the plant under model mismatch), the state [`quadtrack::State`], the reference
//! sample [`quadtrack::Reference`], their raw vectors laid out by [`quadtrack::layout`]; the plant
//! (1)/(71) is [`quadtrack::plant::rhs`]. Conventions (fixed for the workspace): `q = [q0, q1, q2,
//! q3]` scalar first, `R1(q)` of (2) body to earth, `q' = K(q) omega` with `omega` in the body
//! frame, Euler angles ZYX as in (4).
//!
//! ```no_run
//! use quadtrack_sim::{law, output, plot, sim, Scenario};
//! let scenario = Scenario::load("scenarios/hover.toml")?;
//! let result = sim::run(&scenario, &law::pd_factory, None)?;
//! output::write_outputs("results/hover".as_ref(), &result)?;
//! plot::write_figures("results/hover".as_ref(), &result)?;
//! # Ok::<(), quadtrack_sim::SimError>(())
//! ```
//!
//! What the driver does exactly (augmented state, control modes, how observers and realism
//! options enter) is documented in [`sim`]; the scenario schema in [`scenario`] and
//! `docs/SCENARIOS.md`; the output columns in `docs/OUTPUT.md`.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod deployed;
pub mod error;
pub mod generated;
pub mod integrate;
pub mod law;
pub mod math;
pub mod observer;
pub mod output;
pub mod plant;
pub mod plot;
pub mod reference;
pub mod rejoin;
pub mod rng;
pub mod scenario;
pub mod sim;

pub use error::{ScenarioError, SimError};
pub use law::{ControlLaw, LawFactory, LawOutput};
pub use reference::{ReferenceTrajectory, Trajectory};
pub use scenario::Scenario;
pub use sim::{run, run_partial, run_until, run_with_reference, Progress, Row, SimResult, Summary};
