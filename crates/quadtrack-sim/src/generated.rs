//! The generated law (through the typed runtime crate `quadtrack`) behind the simulator's
//! [`ControlLaw`] seam: `quadtrack_sim::generated::factory` is what `quadtrack simulate` runs.

use crate::{ControlLaw, LawConfig, LawError, LawErrorKind, LawOutput, RefSample, State};
use quadtrack::{Controller, Error, Gains, Params, Precision, Variant, Vector3};

/// |q| tolerance at integrator stages: RK stages are not renormalised (see
/// [`Controller::with_quaternion_tolerance`]); 1e-3 is far above any stage drift of a converging
/// step and far below a state that is not an attitude.
const STAGE_Q_TOLERANCE: f64 = 1e-3;

/// The generated law (through the typed runtime) as a simulator control law.
pub struct GeneratedLaw {
    ctrl: Controller,
}

/// Builds a [`quadtrack::Controller`] from the simulator's law configuration.
///
/// # Errors
/// A [`LawError`] when a parameter or gain is invalid.
pub fn controller(cfg: &LawConfig) -> Result<Controller, LawError> {
    let v = &cfg.vehicle;
    let g = &cfg.gains;
    let params = Params {
        m: v.m,
        g: v.g,
        l: v.l,
        ca: v.ca,
        j: Vector3::from(v.j),
    };
    let gains = Gains {
        k1: Vector3::from(g.k1),
        k2: Vector3::from(g.k2),
        k3: g.k3,
        k4: Vector3::from(g.k4),
        gamma: g.gamma,
    };
    let variant: Variant = cfg.variant;
    let precision = if cfg.f32 {
        Precision::F32
    } else {
        Precision::F64
    };
    Controller::new(params, gains, variant)
        .map(|c| {
            c.with_precision(precision)
                .with_quaternion_tolerance(STAGE_Q_TOLERANCE)
        })
        .map_err(|e| LawError::new(e.to_string()))
}

/// The factory the simulator calls (twice per run).
///
/// # Errors
/// As [`controller`].
pub fn factory(cfg: &LawConfig) -> Result<Box<dyn ControlLaw>, LawError> {
    Ok(Box::new(GeneratedLaw {
        ctrl: controller(cfg)?,
    }))
}

impl ControlLaw for GeneratedLaw {
    fn eval(
        &mut self,
        x: &State,
        r: &RefSample,
        f_d_hat: &[f64; 3],
    ) -> Result<LawOutput, LawError> {
        let o = self.ctrl.step_array(x, r, f_d_hat).map_err(|e| {
            let kind = match e {
                Error::OmegaThreeNotPositive { .. } => LawErrorKind::Omega3NonPositive,
                Error::DetG1NotPositive { .. } => LawErrorKind::DetG1NonPositive,
                Error::NonFiniteInput { .. } | Error::NonUnitQuaternion { .. } => {
                    LawErrorKind::NonFiniteInput
                }
                Error::NonFiniteResult { .. } => LawErrorKind::NonFiniteOutput,
                Error::InvalidParameter { .. } => LawErrorKind::Other,
            };
            LawError::with_kind(kind, e.to_string())
        })?;
        let a3 = |v: &Vector3<f64>| [v[0], v[1], v[2]];
        Ok(LawOutput {
            f: o.f,
            tau: a3(&o.tau),
            rotors: [o.rotors[0], o.rotors[1], o.rotors[2], o.rotors[3]],
            omega_e: a3(&o.omega_e),
            omega_big: a3(&o.omega_big),
            det_g1: o.det_g1,
            z0: o.z0,
            zbar: a3(&o.zbar),
            eta1e: a3(&o.eta1e),
            v1e: a3(&o.v1e),
        })
    }
}
