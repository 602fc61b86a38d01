//! Small fixed-size algebra, generic over [`Scalar`], and the kinematic conventions of the paper's
//! Section 2.1: `q = [q0, q1, q2, q3]` scalar first, Hamilton product, `R1(q)` of (2) maps body to
//! earth, `q' = K(q) omega` with `omega` in the body frame.

use quadtrack_scalar::Scalar;

pub(crate) type V3<S> = [S; 3];
pub(crate) type M3<S> = [[S; 3]; 3];

#[inline]
pub(crate) fn c<S: Scalar>(v: f64) -> S {
    S::cst(v)
}

#[inline]
pub(crate) fn dot<S: Scalar>(a: &V3<S>, b: &V3<S>) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
pub(crate) fn cross<S: Scalar>(a: &V3<S>, b: &V3<S>) -> V3<S> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline]
pub(crate) fn mat_vec<S: Scalar>(m: &M3<S>, v: &V3<S>) -> V3<S> {
    [dot(&m[0], v), dot(&m[1], v), dot(&m[2], v)]
}

/// `S(x)` of Section 2.1: `S(x) y = x cross y`.
pub(crate) fn skew<S: Scalar>(x: &V3<S>) -> M3<S> {
    let z = c::<S>(0.0);
    [[z, -x[2], x[1]], [x[2], z, -x[0]], [-x[1], x[0], z]]
}

/// `R1(q) = (q0^2 - |qbar|^2) I + 2 qbar qbar^T + 2 q0 S(qbar)` (2), body to earth.
pub(crate) fn r1<S: Scalar>(q: &[S; 4]) -> M3<S> {
    let qb = [q[1], q[2], q[3]];
    let d = q[0] * q[0] - dot(&qb, &qb);
    let s = skew(&qb);
    core::array::from_fn(|i| {
        core::array::from_fn(|j| {
            let diag = if i == j { d } else { c(0.0) };
            diag + c::<S>(2.0) * qb[i] * qb[j] + c::<S>(2.0) * q[0] * s[i][j]
        })
    })
}

/// `R1(q) e3`, the body z axis in the earth frame.
pub(crate) fn r1_e3<S: Scalar>(q: &[S; 4]) -> V3<S> {
    let two = c::<S>(2.0);
    [
        two * (q[1] * q[3] + q[0] * q[2]),
        two * (q[2] * q[3] - q[0] * q[1]),
        q[0] * q[0] - q[1] * q[1] - q[2] * q[2] + q[3] * q[3],
    ]
}

/// `K(q) omega = 1/2 [-qbar^T omega; q0 omega + S(qbar) omega]` (49), the quaternion rate.
pub(crate) fn quat_rate<S: Scalar>(q: &[S; 4], w: &V3<S>) -> [S; 4] {
    let qb = [q[1], q[2], q[3]];
    let h = c::<S>(0.5);
    let x = cross(&qb, w);
    [
        -(h * dot(&qb, w)),
        h * (q[0] * w[0] + x[0]),
        h * (q[0] * w[1] + x[1]),
        h * (q[0] * w[2] + x[2]),
    ]
}

/// `G2 = z0 I + S(zbar)` (56).
pub(crate) fn g2<S: Scalar>(z0: S, zbar: &V3<S>) -> M3<S> {
    let mut m = skew(zbar);
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = row[i] + z0;
    }
    m
}

/// `|a - b|_inf / max(|b|_inf, 1)`, the project's relative error.
pub(crate) fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    rel_err_scaled(a, b, 1.0)
}

/// `|a - b|_inf / max(|b|_inf, scale)`.
pub(crate) fn rel_err_scaled(a: &[f64], b: &[f64], scale: f64) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let d = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let n = b.iter().map(|y| y.abs()).fold(scale, f64::max);
    if d.is_nan() || n.is_nan() {
        f64::NAN
    } else {
        d / n
    }
}

pub(crate) fn inf_norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x.abs()).fold(0.0, f64::max)
}

/// The plant (1) with moment `tau` and thrust `f`, at the state `x = [eta1, v1, q, omega]`:
/// `eta1' = v1`, `v1' = -g e3 + F_d/m + f R1(q) e3 / m`, `q' = K(q) omega`,
/// `omega' = J^-1 (-S(omega) J omega + tau)` (J diagonal). `f_d` is the disturbance force that the
/// law's estimate `F_d_hat` stands for (certainty equivalence): zero in the closed-loop scenario.
pub(crate) fn plant(
    x: &[f64; 13],
    p: &[f64; 18],
    f_d: &[f64; 3],
    f: f64,
    tau: &V3<f64>,
) -> [f64; 13] {
    let (m, g) = (p[0], p[1]);
    let j = [p[4], p[5], p[6]];
    let q = [x[6], x[7], x[8], x[9]];
    let w = [x[10], x[11], x[12]];
    let b3 = r1_e3(&q);
    let qd = quat_rate(&q, &w);
    let jw = [j[0] * w[0], j[1] * w[1], j[2] * w[2]];
    let gyro = cross(&w, &jw);
    let mut out = [0.0; 13];
    out[..3].copy_from_slice(&x[3..6]);
    for i in 0..3 {
        let grav = if i == 2 { g } else { 0.0 };
        out[3 + i] = -grav + f_d[i] / m + f * b3[i] / m;
        out[10 + i] = (tau[i] - gyro[i]) / j[i];
    }
    out[6..10].copy_from_slice(&qd);
    out
}
