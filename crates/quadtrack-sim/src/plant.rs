//! The vehicle model: eq. (1), and eq. (71) with disturbances.
//!
//! State `x = [eta1 (3), v1 (3), q (4), omega (3)]`: position and velocity in the earth frame,
//! the unit quaternion (scalar first) and the body rates. See [`crate::math`] for the
//! conventions of `R1(q)` and `K(q)`.

use crate::math::{cross, hadamard, quat_rate, r1_e3, Vec3};
use serde::{Deserialize, Serialize};

/// Length of the plant state.
pub const NX: usize = 13;
/// Length of a reference sample `[eta1d, eta1d', eta1d'', eta1d''', eta1d'''', psid, psid', psid'']`.
pub const NR: usize = 18;

/// The plant state `[eta1, v1, q, omega]`.
pub type State = [f64; NX];
/// A reference sample, see [`NR`].
pub type RefSample = [f64; NR];

/// Index of `eta1` in [`State`].
pub const I_ETA1: usize = 0;
/// Index of `v1` in [`State`].
pub const I_V1: usize = 3;
/// Index of `q` in [`State`].
pub const I_Q: usize = 6;
/// Index of `omega` in [`State`].
pub const I_OMEGA: usize = 10;

/// Physical parameters entering (1): mass, gravity and the diagonal of `J`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlantParams {
    /// Mass `m` (kg).
    pub m: f64,
    /// Gravity acceleration `g` (m/s^2).
    pub g: f64,
    /// Diagonal of the inertia matrix `J` (kg m^2).
    pub j: Vec3,
}

/// Right-hand side of (71) (and of (1) when `f_d = tau_d = 0`):
///
/// ```text
/// eta1' = v1
/// v1'   = -g e3 + f R1(q) e3 / m + F_d / m          (F_d in the earth frame)
/// q'    = K(q) omega
/// omega' = J^-1 ( -S(omega) J omega + tau + tau_d )  (tau, tau_d in the body frame)
/// ```
///
/// `q` is used as stored (the driver renormalises it after each accepted step).
pub fn rhs(x: &State, f: f64, tau: &Vec3, p: &PlantParams, f_d: &Vec3, tau_d: &Vec3) -> State {
    let q = [x[6], x[7], x[8], x[9]];
    let w = [x[10], x[11], x[12]];
    let b3 = r1_e3(&q);
    let jw = hadamard(&p.j, &w);
    let gyro = cross(&w, &jw);
    let qd = quat_rate(&q, &w);
    let mut dx = [0.0; NX];
    dx[0] = x[3];
    dx[1] = x[4];
    dx[2] = x[5];
    dx[3] = (f * b3[0] + f_d[0]) / p.m;
    dx[4] = (f * b3[1] + f_d[1]) / p.m;
    dx[5] = (f * b3[2] + f_d[2]) / p.m - p.g;
    dx[6..10].copy_from_slice(&qd);
    for i in 0..3 {
        dx[10 + i] = (-gyro[i] + tau[i] + tau_d[i]) / p.j[i];
    }
    dx
}

/// A vector signal `c + a .* sin(w .* t + phi)`, per axis: constant plus one sinusoid.
/// Frequencies `w` are in rad/s, phases in rad.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Sinusoid3 {
    /// Constant part `c`.
    pub constant: Vec3,
    /// Amplitudes `a`.
    pub amplitude: Vec3,
    /// Angular frequencies `w` (rad/s).
    pub frequency: Vec3,
    /// Phases `phi` (rad).
    pub phase: Vec3,
}

impl Sinusoid3 {
    /// A constant signal.
    pub fn constant(c: Vec3) -> Self {
        Self {
            constant: c,
            ..Self::default()
        }
    }

    /// Value at `t`.
    pub fn value(&self, t: f64) -> Vec3 {
        let mut v = self.constant;
        for (i, vi) in v.iter_mut().enumerate() {
            if self.amplitude[i] != 0.0 {
                *vi += self.amplitude[i] * (self.frequency[i] * t + self.phase[i]).sin();
            }
        }
        v
    }

    /// Time derivative at `t`.
    pub fn derivative(&self, t: f64) -> Vec3 {
        let mut v = [0.0; 3];
        for (i, vi) in v.iter_mut().enumerate() {
            *vi = self.amplitude[i]
                * self.frequency[i]
                * (self.frequency[i] * t + self.phase[i]).cos();
        }
        v
    }

    /// Per-axis bound `|c_i| + |a_i|` of `|d_i(t)|`.
    pub fn axis_bound(&self) -> Vec3 {
        [0, 1, 2].map(|i| self.constant[i].abs() + self.amplitude[i].abs())
    }

    /// `d_M`: a bound of `|d(t)|_2` (the norm of the per-axis bounds).
    pub fn norm_bound(&self) -> f64 {
        crate::math::norm(&self.axis_bound())
    }

    /// `d_1M`: a bound of `|d'(t)|_2`, the norm of `|a_i w_i|`.
    pub fn rate_bound(&self) -> f64 {
        crate::math::norm(&[0, 1, 2].map(|i| (self.amplitude[i] * self.frequency[i]).abs()))
    }

    /// Whether the signal is identically zero.
    pub fn is_zero(&self) -> bool {
        self.constant == [0.0; 3] && self.amplitude == [0.0; 3]
    }
}

/// Disturbances of (71): force `F_d` in the earth frame, moment `tau_d` in the body frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Disturbance {
    /// `F_d(t)` (N), earth frame.
    pub force: Sinusoid3,
    /// `tau_d(t)` (N m), body frame.
    pub moment: Sinusoid3,
}

impl Disturbance {
    /// Whether both disturbances are identically zero.
    pub fn is_zero(&self) -> bool {
        self.force.is_zero() && self.moment.is_zero()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_is_an_equilibrium() {
        let p = PlantParams {
            m: 0.5,
            g: 9.81,
            j: [5e-3, 5e-3, 9e-3],
        };
        let mut x = [0.0; NX];
        x[6] = 1.0;
        x[0] = 3.0;
        let dx = rhs(&x, p.m * p.g, &[0.0; 3], &p, &[0.0; 3], &[0.0; 3]);
        assert!(dx.iter().all(|v| v.abs() < 1e-15), "{dx:?}");
    }

    #[test]
    fn sinusoid_derivative() {
        let s = Sinusoid3 {
            constant: [1.0, 0.0, -2.0],
            amplitude: [0.5, 0.2, 0.1],
            frequency: [2.0, 0.3, 5.0],
            phase: [0.1, 0.0, 1.0],
        };
        let (t, h) = (0.7, 1e-6);
        let d = s.derivative(t);
        let (a, b) = (s.value(t + h), s.value(t - h));
        for i in 0..3 {
            assert!(((a[i] - b[i]) / (2.0 * h) - d[i]).abs() < 1e-8);
        }
    }
}
