//! Fixed-step RK4 and adaptive Dormand-Prince 5(4), hand-written for fixed-size states.
//!
//! Why not an ODE crate: the driver needs, at once, (a) the control law evaluated inside the
//! right-hand side at every stage (continuous control) *or* held between samples (zero-order
//! hold) with the hold changing exactly at step boundaries, (b) steps clamped so that samples and
//! output times are hit exactly, (c) the quaternion renormalised after every accepted step (which
//! changes the state between steps, so an integrator's FSAL/dense-output caches would be stale),
//! and (d) a fallible right-hand side (the law returns typed errors that must stop the run with
//! the time). Crates such as `ode_solvers` integrate a `System` over a whole interval with a
//! callback only for dense output and an infallible right-hand side, so (c) and (d) would need
//! restarting the solver at every step. About 200 lines of well-known tableaux are simpler to
//! audit; the tests check RK4's order (error ratio near 16 when `h` halves) and that the adaptive
//! method meets its tolerance against a fine RK4 solution.

use crate::error::SimError;

/// A right-hand side `y' = F(t, y)` that may fail (the control law can).
pub trait System<const N: usize> {
    /// Evaluates `F(t, y)`.
    ///
    /// # Errors
    /// Whatever the model reports; the integrator passes it on unchanged.
    fn eval(&mut self, t: f64, y: &[f64; N]) -> Result<[f64; N], SimError>;
}

impl<const N: usize, F> System<N> for F
where
    F: FnMut(f64, &[f64; N]) -> Result<[f64; N], SimError>,
{
    fn eval(&mut self, t: f64, y: &[f64; N]) -> Result<[f64; N], SimError> {
        self(t, y)
    }
}

#[inline]
fn axpy<const N: usize>(y: &[f64; N], h: f64, terms: &[(f64, &[f64; N])]) -> [f64; N] {
    let mut out = *y;
    for (c, k) in terms {
        let hc = h * c;
        for i in 0..N {
            out[i] += hc * k[i];
        }
    }
    out
}

/// One classical Runge-Kutta 4 step from `(t, y)` with step `h`.
///
/// # Errors
/// Errors of the right-hand side.
pub fn rk4_step<const N: usize, S: System<N> + ?Sized>(
    sys: &mut S,
    t: f64,
    y: &[f64; N],
    h: f64,
) -> Result<[f64; N], SimError> {
    let k1 = sys.eval(t, y)?;
    let k2 = sys.eval(t + 0.5 * h, &axpy(y, h, &[(0.5, &k1)]))?;
    let k3 = sys.eval(t + 0.5 * h, &axpy(y, h, &[(0.5, &k2)]))?;
    let k4 = sys.eval(t + h, &axpy(y, h, &[(1.0, &k3)]))?;
    Ok(axpy(
        y,
        h,
        &[
            (1.0 / 6.0, &k1),
            (1.0 / 3.0, &k2),
            (1.0 / 3.0, &k3),
            (1.0 / 6.0, &k4),
        ],
    ))
}

// Dormand-Prince 5(4) tableau (Hairer, Norsett, Wanner, Solving ODE I, Table 5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// b - b_hat (5th minus embedded 4th order weights).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// One Dormand-Prince step: the 5th-order solution and the error estimate `y5 - y4`.
///
/// # Errors
/// Errors of the right-hand side.
pub fn dopri5_step<const N: usize, S: System<N> + ?Sized>(
    sys: &mut S,
    t: f64,
    y: &[f64; N],
    h: f64,
) -> Result<([f64; N], [f64; N]), SimError> {
    let k1 = sys.eval(t, y)?;
    let k2 = sys.eval(t + C2 * h, &axpy(y, h, &[(A21, &k1)]))?;
    let k3 = sys.eval(t + C3 * h, &axpy(y, h, &[(A31, &k1), (A32, &k2)]))?;
    let k4 = sys.eval(
        t + C4 * h,
        &axpy(y, h, &[(A41, &k1), (A42, &k2), (A43, &k3)]),
    )?;
    let k5 = sys.eval(
        t + C5 * h,
        &axpy(y, h, &[(A51, &k1), (A52, &k2), (A53, &k3), (A54, &k4)]),
    )?;
    let k6 = sys.eval(
        t + h,
        &axpy(
            y,
            h,
            &[(A61, &k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
        ),
    )?;
    let y5 = axpy(
        y,
        h,
        &[(B1, &k1), (B3, &k3), (B4, &k4), (B5, &k5), (B6, &k6)],
    );
    let k7 = sys.eval(t + h, &y5)?;
    let mut err = [0.0; N];
    for i in 0..N {
        err[i] = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
    }
    Ok((y5, err))
}

/// Which method, with its settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Classical RK4 with nominal step `dt` (clamped to hit sample and output times).
    Rk4 {
        /// Nominal step (s).
        dt: f64,
    },
    /// Dormand-Prince 5(4) with error control.
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
        /// First trial step (s).
        h0: f64,
        /// Largest step (s) (`f64::INFINITY` for none).
        h_max: f64,
    },
}

/// Counters of an integration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct Stats {
    /// Accepted steps.
    pub accepted_steps: u64,
    /// Rejected steps (adaptive only).
    pub rejected_steps: u64,
    /// Right-hand-side evaluations (stages).
    pub rhs_evaluations: u64,
}

/// An integrator: a [`Method`] plus the adaptive step-size memory and counters.
#[derive(Debug, Clone)]
pub struct Integrator {
    method: Method,
    h_next: f64,
    stats: Stats,
}

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 5.0;

impl Integrator {
    /// A new integrator.
    pub fn new(method: Method) -> Self {
        let h_next = match method {
            Method::Rk4 { dt } => dt,
            Method::Dopri5 { h0, h_max, .. } => h0.min(h_max),
        };
        Self {
            method,
            h_next,
            stats: Stats::default(),
        }
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Advances `(t, y)` to exactly `t_end`, calling `post_step` on the state after every accepted
    /// step (the driver renormalises the quaternion there). Steps are clamped so that the last one
    /// ends at `t_end`; a remainder below `1e-9` of the nominal step is absorbed into the previous
    /// step instead of being taken as a sliver.
    ///
    /// Adaptive error norm: `max_i |err_i| / (atol + rtol max(|y_i|, |y5_i|))` (max norm, so that
    /// unused components of an augmented state do not dilute it); step factor
    /// `0.9 err^(-1/5)` clamped to `[0.2, 5]` (no growth right after a rejection).
    ///
    /// # Errors
    /// Errors of the right-hand side; [`SimError::NonFinite`] when an RK4 step is not finite;
    /// [`SimError::StepSizeUnderflow`] when the adaptive step falls below `1e-12 max(1, |t|)`.
    pub fn advance<const N: usize, S: System<N> + ?Sized>(
        &mut self,
        sys: &mut S,
        t: &mut f64,
        y: &mut [f64; N],
        t_end: f64,
        post_step: &mut dyn FnMut(&mut [f64; N]),
    ) -> Result<(), SimError> {
        match self.method {
            Method::Rk4 { dt } => {
                while *t < t_end {
                    let remaining = t_end - *t;
                    let last = remaining <= dt * (1.0 + 1e-9);
                    let h = if last { remaining } else { dt };
                    let y_new = rk4_step(sys, *t, y, h)?;
                    self.stats.rhs_evaluations += 4;
                    if !y_new.iter().all(|v| v.is_finite()) {
                        return Err(SimError::NonFinite {
                            t: *t,
                            what: "the state after an RK4 step".into(),
                        });
                    }
                    *y = y_new;
                    *t = if last { t_end } else { *t + h };
                    post_step(y);
                    self.stats.accepted_steps += 1;
                }
                Ok(())
            }
            Method::Dopri5 {
                rtol, atol, h_max, ..
            } => {
                let mut after_reject = false;
                while *t < t_end {
                    let remaining = t_end - *t;
                    let h_nominal = self.h_next.min(h_max);
                    let last = remaining <= h_nominal * (1.0 + 1e-9);
                    let h = if last { remaining } else { h_nominal };
                    let h_min = 1e-12 * t.abs().max(1.0);
                    if h < h_min && !last {
                        return Err(SimError::StepSizeUnderflow { t: *t, h });
                    }
                    let (y5, err) = dopri5_step(sys, *t, y, h)?;
                    self.stats.rhs_evaluations += 7;
                    let mut en: f64 = 0.0;
                    for i in 0..N {
                        let sc = atol + rtol * y[i].abs().max(y5[i].abs());
                        en = en.max((err[i] / sc).abs());
                    }
                    if !en.is_finite() || !y5.iter().all(|v| v.is_finite()) {
                        en = f64::INFINITY;
                    }
                    if en <= 1.0 {
                        *y = y5;
                        *t = if last { t_end } else { *t + h };
                        post_step(y);
                        self.stats.accepted_steps += 1;
                        let mut fac = if en == 0.0 {
                            FAC_MAX
                        } else {
                            (SAFETY * en.powf(-0.2)).clamp(FAC_MIN, FAC_MAX)
                        };
                        if after_reject {
                            fac = fac.min(1.0);
                        }
                        let proposal = h * fac;
                        // A step shortened to hit t_end says nothing against the nominal size.
                        self.h_next = if last && h < h_nominal {
                            proposal.max(h_nominal)
                        } else {
                            proposal
                        };
                        after_reject = false;
                    } else {
                        self.stats.rejected_steps += 1;
                        let fac = if en.is_finite() {
                            (SAFETY * en.powf(-0.2)).clamp(FAC_MIN, 1.0)
                        } else {
                            FAC_MIN
                        };
                        self.h_next = h * fac;
                        after_reject = true;
                        if self.h_next < h_min {
                            return Err(SimError::StepSizeUnderflow {
                                t: *t,
                                h: self.h_next,
                            });
                        }
                    }
                }
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn osc(_t: f64, y: &[f64; 2]) -> Result<[f64; 2], SimError> {
        Ok([y[1], -y[0]])
    }

    #[test]
    fn rk4_order_on_oscillator() {
        let run = |h: f64| {
            let mut it = Integrator::new(Method::Rk4 { dt: h });
            let (mut t, mut y) = (0.0, [1.0, 0.0]);
            it.advance(&mut osc, &mut t, &mut y, 2.0, &mut |_| {})
                .unwrap();
            (y[0] - 2.0f64.cos()).abs()
        };
        let ratio = run(0.1) / run(0.05);
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }

    #[test]
    fn dopri_meets_tolerance_on_oscillator() {
        let mut it = Integrator::new(Method::Dopri5 {
            rtol: 1e-10,
            atol: 1e-12,
            h0: 1e-3,
            h_max: f64::INFINITY,
        });
        let (mut t, mut y) = (0.0, [1.0, 0.0]);
        it.advance(&mut osc, &mut t, &mut y, 10.0, &mut |_| {})
            .unwrap();
        assert_eq!(t, 10.0);
        assert!(
            (y[0] - 10f64.cos()).abs() < 1e-8,
            "{}",
            (y[0] - 10f64.cos()).abs()
        );
    }
}
