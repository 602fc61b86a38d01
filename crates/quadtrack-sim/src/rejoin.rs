//! The rejoin reference in the simulator (`[rejoin]`): the user's reference wrapped with the
//! runtime's planner ([`quadtrack::rejoin`]), which the driver updates at every output row (the
//! decision instants) from the true state; the law tracks the reference in force.

use crate::math::{yaw_of, Vec3};
use crate::reference::ReferenceTrajectory;
use quadtrack::layout::r;
use quadtrack::rejoin::{Decision, Rejoin, RejoinConfig};
use quadtrack::State;
use std::cell::RefCell;

/// The user's reference with the rejoin planner on top.
pub struct RejoinReference<'a> {
    user: &'a dyn ReferenceTrajectory,
    name: String,
    planner: RefCell<Rejoin>,
}

impl<'a> RejoinReference<'a> {
    /// Wraps `user` with a planner of `config` (already checked by the scenario loader).
    ///
    /// # Errors
    /// [`quadtrack::Error::InvalidOption`] naming a setting out of range.
    pub fn new(
        user: &'a dyn ReferenceTrajectory,
        config: RejoinConfig,
    ) -> Result<Self, quadtrack::Error> {
        Ok(RejoinReference {
            user,
            name: format!("{} with rejoin", user.name()),
            planner: RefCell::new(Rejoin::new(config)?),
        })
    }

    /// The switching rule at `t` with the vehicle's true state ([`Rejoin::update`]).
    pub fn update(&self, t: f64, x: &State) -> Decision {
        let user = self.user.sample(t).to_array();
        let q = [x.q[0], x.q[1], x.q[2], x.q[3]];
        self.planner
            .borrow_mut()
            .update(t, &x.eta1.into(), &x.v1.into(), yaw_of(&q), &user)
    }

    /// Plans made so far (replans included).
    pub fn plans(&self) -> u32 {
        self.planner.borrow().plans()
    }

    fn in_force(&self, t: f64) -> [f64; r::SIZE] {
        let user = self.user.sample(t).to_array();
        self.planner.borrow().reference(t, &user)
    }
}

impl ReferenceTrajectory for RejoinReference<'_> {
    fn name(&self) -> &str {
        &self.name
    }

    /// One evaluation of the reference in force (the trait's default would evaluate it twice,
    /// for the position and for the yaw).
    fn sample(&self, t: f64) -> quadtrack::Reference {
        quadtrack::Reference::from_array(&self.in_force(t))
    }

    fn position(&self, t: f64) -> [Vec3; 5] {
        self.sample(t).eta1d.map(|v| [v[0], v[1], v[2]])
    }

    fn yaw(&self, t: f64) -> [f64; 3] {
        self.sample(t).psid
    }

    /// The user's bound plus the plan's offset acceleration bound `accel` (|e''| <= accel along
    /// every plan, [`quadtrack::rejoin`], "Feasibility").
    fn sup_abs_zdd(&self) -> f64 {
        self.user.sup_abs_zdd() + self.planner.borrow().config().accel
    }

    fn sup_abs_zdd_method(&self) -> &str {
        "the user's reference's bound plus the plans' offset acceleration bound"
    }
}
