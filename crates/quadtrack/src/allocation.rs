//! Rotor allocation (3) and its inverse (66), and the vehicle's own rotor geometry
//! ([`RotorGeometry`]) that generalises them.
//!
//! Convention (ERRATA 10): rotor 1 at +x, 2 at -y, 3 at -x, 4 at +y (body z up); rotors 1 and 3 give
//! -Ca f_i of yaw moment, rotors 2 and 4 give +Ca f_i.

use nalgebra::{Vector3, Vector4};

pub use crate::error::GeometryProblem;
use crate::Error;

/// Total thrust and moment of the rotor forces, eq. (3):
/// f = sum f_i, tau = [(f4 - f2) L, (f3 - f1) L, (f2 - f1 + f4 - f3) Ca].
pub fn forces_to_wrench(rotors: &Vector4<f64>, l: f64, ca: f64) -> (f64, Vector3<f64>) {
    let [f1, f2, f3, f4] = [rotors[0], rotors[1], rotors[2], rotors[3]];
    (
        f1 + f2 + f3 + f4,
        Vector3::new((f4 - f2) * l, (f3 - f1) * l, (f2 - f1 + f4 - f3) * ca),
    )
}

/// Rotor forces of a thrust and moment, eq. (66): the inverse of (3), through the generated
/// `common::rotors`.
pub fn wrench_to_forces(f: f64, tau: &Vector3<f64>, params: &crate::Params) -> Vector4<f64> {
    let out = quadtrack_generated::common::rotors(f, &[tau[0], tau[1], tau[2]], params.as_array());
    Vector4::from(out.rotors)
}

/// Largest accepted condition number of a [`RotorGeometry`]'s allocation matrix (after scaling
/// each row to a largest entry of 1, so that the bound does not depend on the units; 1-norm).
/// Above it, the inverse would lose more than about 6 of the 16 digits of f64.
pub const MAX_CONDITION: f64 = 1e6;

/// Where a rotor of an X-configured vehicle sits (body x forward, y left, z up).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Corner {
    /// (+a, +a): front left.
    FrontLeft,
    /// (+a, -a): front right.
    FrontRight,
    /// (-a, -a): rear right.
    RearRight,
    /// (-a, +a): rear left.
    RearLeft,
}

/// The rotor geometry of a four-rotor vehicle: the map from the rotor forces to the total thrust
/// and body moment, generalising (3), and its inverse, generalising (66).
///
/// Rotor `i` at `(x_i, y_i)` in the body frame (m, z up, rotors in the plane of the centre of
/// mass) with spin `s_i` (+1 or -1: the sign of the yaw moment its thrust gives) and the
/// torque/thrust coefficient ratio `c` (N m per N) gives the thrust `f_i e3` and the moment
/// `r_i x (0, 0, f_i) + s_i c f_i e3`, so
///
/// ```text
/// f = sum f_i,  tau = sum (y_i f_i, -x_i f_i, s_i c f_i)
/// ```
///
/// The paper's '+' layout of (3) ([`RotorGeometry::plus`]) is rotor 1 at (L, 0), 2 at (0, -L),
/// 3 at (-L, 0), 4 at (0, L), spins (-1, +1, -1, +1), c = Ca (ERRATA 10).
///
/// RotorPy: the rotors in the order of its `rotor_pos` keys `'r1'..'r4'`, `(x_i, y_i)` the first
/// two entries of `rotor_pos['ri']` (its body frame is x forward, y left, z up, as here),
/// `s_i = rotor_directions[i]` and `c = k_m / k_eta` (its yaw moment per rotor is
/// `rotor_directions[i] k_m omega_i^2 = rotor_directions[i] (k_m / k_eta) f_i`).
///
/// The inverse is computed once, at construction, and the geometry is refused
/// ([`Error::InvalidGeometry`]) when it is not finite, a spin is not +-1, the ratio is not > 0,
/// the rotors lie on one line, or the matrix's condition number exceeds [`MAX_CONDITION`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorGeometry {
    positions: [[f64; 2]; 4],
    spins: [f64; 4],
    ratio: f64,
    /// Rows f, tau1, tau2, tau3; columns rotors 1..4.
    forward: [[f64; 4]; 4],
    /// Rows rotors 1..4; columns f, tau1, tau2, tau3.
    inverse: [[f64; 4]; 4],
    /// `Some((L, Ca))`: the paper's '+' of [`RotorGeometry::plus`], mapped by (3) and (66)
    /// themselves.
    plus: Option<(f64, f64)>,
}

fn geometry_error(problem: GeometryProblem) -> Error {
    Error::InvalidGeometry { problem }
}

impl RotorGeometry {
    /// The geometry of rotors at `positions` (`[x, y]`, m, body frame) with `spins` (+-1) and
    /// the torque/thrust ratio `ratio` (N m per N, > 0): the matrix of the forward map (3)
    /// generalised and its inverse (66) generalised.
    ///
    /// # Errors
    /// [`Error::InvalidGeometry`] naming the problem ([`GeometryProblem`]).
    pub fn new(positions: [[f64; 2]; 4], spins: [f64; 4], ratio: f64) -> Result<Self, Error> {
        for (rotor, p) in positions.iter().enumerate() {
            for (axis, &value) in p.iter().enumerate() {
                if !value.is_finite() {
                    return Err(geometry_error(GeometryProblem::NonFinitePosition {
                        rotor,
                        axis,
                        value,
                    }));
                }
            }
        }
        if let Some(rotor) = spins.iter().position(|&s| s != 1.0 && s != -1.0) {
            return Err(geometry_error(GeometryProblem::BadSpin {
                rotor,
                value: spins[rotor],
            }));
        }
        if !(ratio.is_finite() && ratio > 0.0) {
            return Err(geometry_error(GeometryProblem::BadRatio { value: ratio }));
        }
        if collinear(&positions) {
            return Err(geometry_error(GeometryProblem::Collinear));
        }
        let forward = [
            [1.0; 4],
            positions.map(|p| p[1]),
            positions.map(|p| -p[0]),
            spins.map(|s| s * ratio),
        ];
        let a = nalgebra::Matrix4::from_fn(|i, j| forward[i][j]);
        // Rows scaled to a largest |entry| of 1 (every row has a non-zero entry: the rotors are
        // not all at one point, the ratio is > 0).
        let scale = Vector4::from_fn(|i, _| a.row(i).amax());
        let scaled = nalgebra::Matrix4::from_fn(|i, j| a[(i, j)] / scale[i]);
        let condition = match scaled.try_inverse() {
            Some(inv) if inv.iter().all(|v| v.is_finite()) => norm1(&scaled) * norm1(&inv),
            _ => f64::INFINITY,
        };
        if condition.is_nan() || condition > MAX_CONDITION {
            return Err(geometry_error(GeometryProblem::IllConditioned {
                condition,
            }));
        }
        let Some(inv) = a.try_inverse() else {
            return Err(geometry_error(GeometryProblem::IllConditioned {
                condition: f64::INFINITY,
            }));
        };
        Ok(RotorGeometry {
            positions,
            spins,
            ratio,
            forward,
            inverse: core::array::from_fn(|i| core::array::from_fn(|j| inv[(i, j)])),
            plus: None,
        })
    }

    /// The paper's '+' layout of (3) with arm length `l` and yaw coefficient `ca` (both > 0):
    /// [`RotorGeometry::forward`] is (3) and [`RotorGeometry::inverse`] the generated (66)
    /// themselves, bit for bit.
    ///
    /// # Errors
    /// [`Error::InvalidGeometry`]: `l` or `ca` not finite and > 0.
    pub fn plus(l: f64, ca: f64) -> Result<Self, Error> {
        if !(l.is_finite() && l > 0.0) {
            return Err(geometry_error(GeometryProblem::BadArm { value: l }));
        }
        let mut g = Self::new(
            [[l, 0.0], [0.0, -l], [-l, 0.0], [0.0, l]],
            [-1.0, 1.0, -1.0, 1.0],
            ca,
        )?;
        g.plus = Some((l, ca));
        Ok(g)
    }

    /// An X layout: rotor `i` at `corners[i]`, `arm` (m, > 0) from the centre of mass (at
    /// `(+-arm/sqrt 2, +-arm/sqrt 2)`), with `spins` and `ratio` as in [`RotorGeometry::new`].
    /// RotorPy's `hummingbird_params` and `crazyflie_params` are
    /// `[FrontLeft, FrontRight, RearRight, RearLeft]` with spins `[1, -1, 1, -1]`.
    ///
    /// # Errors
    /// [`Error::InvalidGeometry`]: `arm` not finite and > 0, or as [`RotorGeometry::new`] (a
    /// corner named twice makes the matrix singular).
    pub fn x(arm: f64, corners: [Corner; 4], spins: [f64; 4], ratio: f64) -> Result<Self, Error> {
        if !(arm.is_finite() && arm > 0.0) {
            return Err(geometry_error(GeometryProblem::BadArm { value: arm }));
        }
        let a = arm * core::f64::consts::FRAC_1_SQRT_2;
        let positions = corners.map(|c| match c {
            Corner::FrontLeft => [a, a],
            Corner::FrontRight => [a, -a],
            Corner::RearRight => [-a, -a],
            Corner::RearLeft => [-a, a],
        });
        Self::new(positions, spins, ratio)
    }

    /// Rotor positions `[x, y]` (m, body frame).
    pub fn positions(&self) -> [[f64; 2]; 4] {
        self.positions
    }

    /// Spins (+-1): the sign of each rotor's yaw moment.
    pub fn spins(&self) -> [f64; 4] {
        self.spins
    }

    /// Torque/thrust coefficient ratio (N m per N).
    pub fn ratio(&self) -> f64 {
        self.ratio
    }

    /// `Some((L, Ca))` for the paper's '+' of [`RotorGeometry::plus`].
    pub fn plus_layout(&self) -> Option<(f64, f64)> {
        self.plus
    }

    /// The matrix of the forward map: rows f, tau1, tau2, tau3; columns rotors 1..4.
    pub fn forward_matrix(&self) -> [[f64; 4]; 4] {
        self.forward
    }

    /// The inverse, computed once: rows rotors 1..4; columns f, tau1, tau2, tau3.
    pub fn inverse_matrix(&self) -> [[f64; 4]; 4] {
        self.inverse
    }

    /// Thrust and moment of the rotor forces `rotors`: (3) generalised (for the '+' layout, (3)
    /// itself).
    pub fn forward(&self, rotors: &[f64; 4]) -> (f64, [f64; 3]) {
        match self.plus {
            Some((l, ca)) => {
                let (f, tau) = forces_to_wrench(&Vector4::from(*rotors), l, ca);
                (f, [tau[0], tau[1], tau[2]])
            }
            None => {
                let w = mat_vec(&self.forward, rotors);
                (w[0], [w[1], w[2], w[3]])
            }
        }
    }

    /// Rotor forces of the thrust `f` and moment `tau`: (66) generalised (for the '+' layout,
    /// the generated (66) itself).
    pub fn inverse(&self, f: f64, tau: &[f64; 3]) -> [f64; 4] {
        match self.plus {
            Some((l, ca)) => {
                let mut p = [0.0; quadtrack_generated::layout::p::SIZE];
                p[quadtrack_generated::layout::p::L] = l;
                p[quadtrack_generated::layout::p::CA] = ca;
                quadtrack_generated::common::rotors(f, tau, &p).rotors
            }
            None => mat_vec(&self.inverse, &[f, tau[0], tau[1], tau[2]]),
        }
    }
}

/// `m v` in the precision of `v`.
pub(crate) fn mat_vec<S: crate::flight::Real>(m: &[[S; 4]; 4], v: &[S; 4]) -> [S; 4] {
    m.map(|row| row[0] * v[0] + row[1] * v[1] + row[2] * v[2] + row[3] * v[3])
}

/// Largest column sum of |entries|.
fn norm1(m: &nalgebra::Matrix4<f64>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Every rotor on one line (or at one point): every triangle of three rotors has an area of at
/// most 1e-12 of the square of the largest distance between two rotors.
fn collinear(p: &[[f64; 2]; 4]) -> bool {
    let d = |a: [f64; 2], b: [f64; 2]| [b[0] - a[0], b[1] - a[1]];
    let mut span2: f64 = 0.0;
    for i in 0..4 {
        for j in i + 1..4 {
            let v = d(p[i], p[j]);
            span2 = span2.max(v[0] * v[0] + v[1] * v[1]);
        }
    }
    let mut area: f64 = 0.0;
    for i in 0..4 {
        for j in i + 1..4 {
            for k in j + 1..4 {
                let (u, v) = (d(p[i], p[j]), d(p[i], p[k]));
                area = area.max((u[0] * v[1] - u[1] * v[0]).abs());
            }
        }
    }
    area <= 1e-12 * span2
}
