//! The analysis behind `quadtrack tune` (docs/TUNING.md derives each formula): the local
//! closed-loop time constants of the law at the origin of (65), and its structural caps as
//! functions of the gains (the closing speed of a far position error, the flip near inversion).

use serde::Serialize;

/// One axis's position loop linearised at the origin of (65) (docs/TUNING.md, "Local time
/// constants"): eta' = -a eta + w (24), w' = -k2 w - gamma eta (47), a = k1 / Delta(eta1d') (22).
/// Characteristic polynomial lambda^2 + (a + k2) lambda + (a k2 + gamma).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AxisModes {
    /// Real parts of the two eigenvalues (1/s), both < 0.
    pub real: [f64; 2],
    /// |imaginary part| (rad/s), 0 for real eigenvalues.
    pub imag: f64,
    /// The slower mode's time constant 1 / min |Re lambda| (s).
    pub time_constant: f64,
}

/// The position modes of one axis, gains k1, k2, gamma, reference speed |eta1d'| (m/s).
pub fn axis_modes(k1: f64, k2: f64, gamma: f64, ref_speed: f64) -> AxisModes {
    let a = k1 / (1.0 + 0.5 * ref_speed * ref_speed);
    let tr = a + k2;
    // lambda = (-tr +- sqrt(tr^2 - 4 (a k2 + gamma))) / 2, tr^2 - 4 (a k2 + gamma) = (a - k2)^2 - 4 gamma.
    let disc = (a - k2) * (a - k2) - 4.0 * gamma;
    let (real, imag) = if disc >= 0.0 {
        let r = disc.sqrt();
        ([(-tr + r) / 2.0, (-tr - r) / 2.0], 0.0)
    } else {
        ([-tr / 2.0, -tr / 2.0], (-disc).sqrt() / 2.0)
    };
    AxisModes {
        real,
        imag,
        time_constant: 1.0 / real[0].abs().min(real[1].abs()),
    }
}

/// The law's local time constants (docs/TUNING.md): per position axis, the attitude loop
/// 2 / k3 (zbar' = -(k3/2) G2^T zbar, (65), with G2 = I at z0 = 1 (56)) and the rate loop
/// 1 / k4i (omega_e' = -K4 omega_e, (64)).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimeConstants {
    /// The reference speed the position modes are taken at (m/s): sup |eta1d'|.
    pub reference_speed: f64,
    /// x, y, z position modes.
    pub position: [AxisModes; 3],
    /// Attitude: 2 / k3 (s).
    pub attitude: f64,
    /// Body rate error: 1 / k4i (s).
    pub rate: [f64; 3],
    /// The slowest of them (s).
    pub slowest: f64,
}

/// The time constants for gains K1, K2 (diagonals), k3, K4 (diagonal), gamma at reference speed
/// `ref_speed`.
pub fn time_constants(
    k1: [f64; 3],
    k2: [f64; 3],
    k3: f64,
    k4: [f64; 3],
    gamma: f64,
    ref_speed: f64,
) -> TimeConstants {
    let position = core::array::from_fn(|i| axis_modes(k1[i], k2[i], gamma, ref_speed));
    let rate = k4.map(|k| 1.0 / k);
    let attitude = 2.0 / k3;
    let slowest = position
        .iter()
        .map(|m: &AxisModes| m.time_constant)
        .chain(rate)
        .fold(attitude, f64::max);
    TimeConstants {
        reference_speed: ref_speed,
        position,
        attitude,
        rate,
        slowest,
    }
}

/// The speed at which a far position error closes along each of `n` axes at once (docs/TUNING.md,
/// "Closing speed"), isotropic gains, hover reference: far away sigma(eta1e) = -+1, so (47) drives
/// v1e to its equilibrium sigma(v1e) = -+gamma / k2, |v1e| = atanh(gamma / k2) (gamma < k2), and (24)
/// gives |eta1e'| = k1 / Delta(v1) + atanh(gamma / k2) with |v1|^2 = n s^2 (22): the root s of
/// s = k1 / (1 + n s^2 / 2) + atanh(gamma / k2). `INFINITY` when gamma >= k2: v1e has no far
/// equilibrium and grows until the error closes (at gamma = k2 only like ln t), so there is no
/// constant far-field speed.
pub fn closing_speed(k1: f64, k2: f64, gamma: f64, n: usize) -> f64 {
    if gamma >= k2 {
        return f64::INFINITY;
    }
    let w = (gamma / k2).atanh();
    // f(s) = s - k1 / (1 + n s^2 / 2) - w is increasing in s >= 0, f(w) < 0 <= f(k1 + w).
    let f = |s: f64| s - k1 / (1.0 + 0.5 * n as f64 * s * s) - w;
    let (mut lo, mut hi) = (w, k1 + w);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Time for z0 to rise from `z0_start` to 1/sqrt 2 with omega_e = 0 (docs/TUNING.md, "The flip"):
/// y = z0^2 obeys y' = k3 y (1 - y) by (65), so t = ln((1 - y0) / y0) / k3.
pub fn flip_time(k3: f64, z0_start: f64) -> f64 {
    let y0 = z0_start * z0_start;
    ((1.0 - y0) / y0).ln() / k3
}

/// z0 at the start of a 175 degree roll at hover: cos(87.5 degrees) (q = (cos 87.5°, sin 87.5°,
/// 0, 0) against alpha_q = (1, 0, 0, 0), z0 = alpha_q^T q (52)).
pub fn z0_of_roll(roll_deg: f64) -> f64 {
    (0.5 * roll_deg).to_radians().cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_gains_have_the_modes_of_their_characteristic_polynomial() {
        // k1 = k2 = gamma = 0.5 at rest: lambda^2 + lambda + 0.75 = 0, lambda = -1/2 +- i sqrt(2)/2.
        let m = axis_modes(0.5, 0.5, 0.5, 0.0);
        assert_eq!(m.real, [-0.5, -0.5]);
        assert!((m.imag - 2f64.sqrt() / 2.0).abs() < 1e-15);
        assert_eq!(m.time_constant, 2.0);
        // Real roots: k1 = 1, k2 = 3, gamma = 0.5: lambda^2 + 4 lambda + 3.5, roots -2 +- sqrt(0.5).
        let m = axis_modes(1.0, 3.0, 0.5, 0.0);
        assert!((m.real[0] - (-2.0 + 0.5f64.sqrt())).abs() < 1e-15);
        assert!((m.time_constant - 1.0 / (2.0 - 0.5f64.sqrt())).abs() < 1e-14);
    }

    #[test]
    fn the_closing_speed_solves_its_equation() {
        for (k1, k2, gamma, n) in [(0.5, 0.5, 0.25, 1), (1.0, 2.0, 1.0, 1), (1.15, 3.0, 0.5, 3)] {
            let s = closing_speed(k1, k2, gamma, n);
            let w = (gamma / k2).atanh();
            let residual = s - k1 / (1.0 + 0.5 * n as f64 * s * s) - w;
            assert!(residual.abs() < 1e-14, "{k1} {k2} {gamma} {n}: {residual}");
            assert!(s > w && s < k1 + w);
        }
        // gamma -> 0: v1 held at alpha_v1, s + s^3/2 = k1; K1 = 1: s = 0.7709 (about 1 m/s).
        let s = closing_speed(1.0, 1.0, 0.0, 1);
        assert!((s + 0.5 * s.powi(3) - 1.0).abs() < 1e-14);
        assert!((s - 0.770_916_997_059_248).abs() < 1e-12);
        assert_eq!(closing_speed(1.0, 0.5, 0.5, 1), f64::INFINITY);
    }

    #[test]
    fn the_flip_time_is_the_logistic_solution() {
        // y' = k3 y (1 - y) integrated by RK4 (step 1e-3 s, error O(h^4) per unit time) from y0
        // until it passes 1/2, the crossing interpolated linearly within the last step (error
        // O(h^2 |y''|), about 1e-11 s here): flip_time to 1e-9 s.
        let (k3, z0) = (5.0, z0_of_roll(175.0));
        let t = flip_time(k3, z0);
        let (mut y, h) = (z0 * z0, 1e-3);
        let (mut s, mut y_prev) = (0.0, y);
        let f = |y: f64| k3 * y * (1.0 - y);
        while y < 0.5 {
            y_prev = y;
            let (a, b) = (f(y), f(y + 0.5 * h * f(y)));
            let c = f(y + 0.5 * h * b);
            let d = f(y + h * c);
            y += h / 6.0 * (a + 2.0 * b + 2.0 * c + d);
            s += h;
        }
        s -= h * (y - 0.5) / (y - y_prev);
        assert!((s - t).abs() < 1e-9, "{s} vs {t}");
        assert!((z0 - 0.043_619_387_365_336).abs() < 1e-12);
    }
}
