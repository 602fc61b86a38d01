//! The vehicle model (1), and (71) with disturbances: the one right-hand side the toolkit's
//! simulator, verification and benchmarks integrate.
//!
//! State x as the layout declares it (`layout::x`): position eta1 and velocity v1 in the earth
//! frame, the quaternion q (scalar first) and the body rate omega.

use quadtrack_generated::layout::x;

use crate::{slot, Params};

/// Number of entries of the state x.
pub const NX: usize = x::SIZE;

/// R1(q) e3 of (2): the body z axis in the earth frame.
pub fn r1_e3(q: &[f64; 4]) -> [f64; 3] {
    let [q0, q1, q2, q3] = *q;
    [
        2.0 * (q1 * q3 + q0 * q2),
        2.0 * (q2 * q3 - q0 * q1),
        q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3,
    ]
}

/// q' = K(q) omega of (2), K(q) = 1/2 [-qbar^T; q0 I + S(qbar)].
pub fn quat_rate(q: &[f64; 4], w: &[f64; 3]) -> [f64; 4] {
    let [q0, q1, q2, q3] = *q;
    let [w1, w2, w3] = *w;
    [
        0.5 * (-q1 * w1 - q2 * w2 - q3 * w3),
        0.5 * (q0 * w1 - q3 * w2 + q2 * w3),
        0.5 * (q3 * w1 + q0 * w2 - q1 * w3),
        0.5 * (-q2 * w1 + q1 * w2 + q0 * w3),
    ]
}

/// Right-hand side of (71) (and of (1) when `f_d = tau_d = 0` and D = 0), with the vehicle
/// parameters (m, g, J, linear drag D) of `params`:
///
/// ```text
/// eta1'  = v1
/// v1'    = -g e3 + (f R1(q) e3 + F_d - D v1) / m     (F_d and the drag in the earth frame)
/// q'     = K(q) omega
/// omega' = J^-1 ( -S(omega) J omega + tau + tau_d )  (tau, tau_d in the body frame)
/// ```
///
/// `q` is used as stored (not renormalised).
pub fn rhs(
    state: &[f64; NX],
    f: f64,
    tau: &[f64; 3],
    params: &Params,
    f_d: &[f64; 3],
    tau_d: &[f64; 3],
) -> [f64; NX] {
    let (m, g, j, d) = (params.m(), params.g(), params.j(), params.d());
    let q: [f64; 4] = slot(state, x::Q);
    let w: [f64; 3] = slot(state, x::OMEGA);
    let b3 = r1_e3(&q);
    let jw = [j[0] * w[0], j[1] * w[1], j[2] * w[2]];
    let gyro = [
        w[1] * jw[2] - w[2] * jw[1],
        w[2] * jw[0] - w[0] * jw[2],
        w[0] * jw[1] - w[1] * jw[0],
    ];
    let mut dx = [0.0; NX];
    dx[x::ETA1].copy_from_slice(&state[x::V1]);
    for i in 0..3 {
        dx[x::V1][i] = (f * b3[i] + f_d[i] - d[i] * state[x::V1][i]) / m;
        dx[x::OMEGA][i] = (-gyro[i] + tau[i] + tau_d[i]) / j[i];
    }
    dx[x::V1][2] -= g;
    dx[x::Q].copy_from_slice(&quat_rate(&q, &w));
    dx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_thrust_balances_gravity_and_rates_follow_k_of_q() {
        let p = Params::paper();
        let mut s = [0.0; NX];
        s[x::Q.start] = 1.0;
        s[x::OMEGA].copy_from_slice(&[0.1, -0.2, 0.3]);
        let dx = rhs(&s, p.m() * p.g(), &[0.0; 3], &p, &[0.0; 3], &[0.0; 3]);
        assert_eq!(&dx[x::V1], &[0.0, 0.0, 0.0]);
        // q = 1: q' = 1/2 [0, omega].
        assert_eq!(&dx[x::Q], &[0.0, 0.05, -0.1, 0.15]);
        // Euler's equations: J omega' = -omega x J omega; for J = diag(5, 5, 9) e-3:
        // omega' = [-(J3 - J2) w2 w3 / J1, -(J1 - J3) w3 w1 / J2, 0].
        let e = [
            -(9e-3 - 5e-3) * -0.2 * 0.3 / 5e-3,
            -(5e-3 - 9e-3) * 0.3 * 0.1 / 5e-3,
            0.0,
        ];
        for i in 0..3 {
            assert!((dx[x::OMEGA][i] - e[i]).abs() < 1e-15, "{i}");
        }
    }

    #[test]
    fn linear_drag_opposes_the_velocity() {
        let d = crate::params::slot("D").unwrap();
        let p = Params::paper().with(d, &[0.1, 0.2, 0.3]).unwrap();
        let mut s = [0.0; NX];
        s[x::Q.start] = 1.0;
        s[x::V1].copy_from_slice(&[1.0, -2.0, 0.5]);
        let dx = rhs(&s, p.m() * p.g(), &[0.0; 3], &p, &[0.0; 3], &[0.0; 3]);
        // v1' = -D v1 / m at hover thrust: [-0.2, 0.8, -0.3] m/s^2 for m = 0.5 kg.
        let want = [-0.1 / 0.5, 0.4 / 0.5, -0.15 / 0.5];
        for i in 0..3 {
            assert!(
                (dx[x::V1][i] - want[i]).abs() < 1e-15,
                "{i}: {:?}",
                &dx[x::V1]
            );
        }
    }
}
