//! The one error type of the runtime.

use core::fmt;

use quadtrack_generated::layout::Bound;

/// Everything that can go wrong when building or stepping a [`crate::Controller`].
///
/// Rule: constructors validate their arguments once and return `Err` for bad ones; `step` returns
/// `Err` for a bad state, a reference or point where the law is undefined, or a non-finite result.
/// Nothing here panics, and no `Ok` value holds a NaN or an infinity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Error {
    /// A parameter or gain is not finite or out of its slot's range (`layout::p`).
    InvalidParameter {
        /// The slot, e.g. `"m"` or `"K4"`.
        name: &'static str,
        /// The entry within a slot of several entries.
        index: Option<usize>,
        /// The value given (NaN: a slot without a default that was never given).
        value: f64,
        /// Lower end of the slot's range.
        min: Bound,
        /// Upper end of the slot's range.
        max: Bound,
    },
    /// An option of the flight controller is out of its range (e.g. a period or an observer gain
    /// not > 0).
    InvalidOption {
        /// The option, e.g. `"period"`, `"K01"`.
        name: &'static str,
        /// The entry of a diagonal gain.
        index: Option<usize>,
        /// The value given.
        value: f64,
    },
    /// A slot was given a number of values that is neither 1 (for every entry) nor its size.
    WrongSize {
        /// The slot.
        name: &'static str,
        /// Its number of entries.
        expected: usize,
        /// The number of values given.
        found: usize,
    },
    /// An input is NaN or infinite (for the flight controller with the velocity observer on,
    /// also its estimate `v1_hat`, which stands in for the measured v1).
    NonFiniteInput {
        /// Which input, e.g. `"q"`, `"eta1d''"`, `"F_d_hat"`.
        quantity: &'static str,
        /// Index of the offending component.
        index: usize,
    },
    /// The attitude quaternion's norm differs from 1 by more than [`crate::QUATERNION_NORM_TOLERANCE`].
    NonUnitQuaternion {
        /// |q|.
        norm: f64,
    },
    /// Omega_3 <= 0: (44)-(45) are undefined (the paper's condition (41) is meant to exclude this).
    OmegaThreeNotPositive {
        /// The value of Omega_3 (N).
        omega3: f64,
    },
    /// det G1 <= 0: G1 of (26) is not invertible, so (39) is undefined.
    DetG1NotPositive {
        /// det G1.
        det_g1: f64,
    },
    /// A result of the law is NaN or infinite.
    NonFiniteResult {
        /// Which output, e.g. `"tau"`.
        quantity: &'static str,
    },
    /// A rotor geometry ([`crate::allocation::RotorGeometry`]) with no usable inverse of its
    /// allocation (3)/(66).
    InvalidGeometry {
        /// What is wrong with it.
        problem: GeometryProblem,
    },
}

/// Why a [`crate::allocation::RotorGeometry`] is refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GeometryProblem {
    /// A rotor position is NaN or infinite.
    NonFinitePosition {
        /// The rotor (0-based).
        rotor: usize,
        /// 0: x, 1: y.
        axis: usize,
        /// The value given.
        value: f64,
    },
    /// A spin is neither +1 nor -1.
    BadSpin {
        /// The rotor (0-based).
        rotor: usize,
        /// The value given.
        value: f64,
    },
    /// The torque/thrust ratio is not finite and > 0.
    BadRatio {
        /// The value given.
        value: f64,
    },
    /// An arm length (of the '+' or X constructor) is not finite and > 0.
    BadArm {
        /// The value given.
        value: f64,
    },
    /// Every rotor lies on one line: no moment about that line.
    Collinear,
    /// The allocation matrix is singular or its condition number (rows scaled to a largest entry
    /// of 1, 1-norm) exceeds [`crate::allocation::MAX_CONDITION`].
    IllConditioned {
        /// The condition number (infinite: singular).
        condition: f64,
    },
}

impl fmt::Display for GeometryProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            GeometryProblem::NonFinitePosition { rotor, axis, value } => write!(
                f,
                "rotor {} position {} = {value} is not finite",
                rotor + 1,
                ["x", "y"][axis.min(1)]
            ),
            GeometryProblem::BadSpin { rotor, value } => {
                write!(f, "rotor {} spin = {value} is not +1 or -1", rotor + 1)
            }
            GeometryProblem::BadRatio { value } => write!(
                f,
                "torque/thrust ratio = {value} is invalid: must be finite and > 0"
            ),
            GeometryProblem::BadArm { value } => {
                write!(f, "arm length = {value} is invalid: must be finite and > 0")
            }
            GeometryProblem::Collinear => f.write_str("the four rotors lie on one line"),
            GeometryProblem::IllConditioned { condition } => write!(
                f,
                "the allocation matrix is singular or badly conditioned: condition number {condition} > {}",
                crate::allocation::MAX_CONDITION
            ),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::InvalidParameter {
                name,
                index,
                value,
                min,
                max,
            } => {
                f.write_str("parameter ")?;
                f.write_str(name)?;
                if let Some(i) = index {
                    write!(f, "[{i}]")?;
                }
                if value.is_nan() {
                    f.write_str(" is not given (it has no default)")?;
                } else {
                    write!(f, " = {value} is invalid")?;
                }
                f.write_str(": must be finite and in ")?;
                crate::params::write_range(f, min, max)
            }
            Error::InvalidOption { name, index, value } => {
                f.write_str("option ")?;
                f.write_str(name)?;
                if let Some(i) = index {
                    write!(f, "[{i}]")?;
                }
                write!(f, " = {value} is invalid (periods, observer gains and rejoin settings must be finite and > 0, rotor limits finite low <= high, rejoin.replan >= rejoin.engage)")
            }
            Error::WrongSize {
                name,
                expected,
                found,
            } => write!(
                f,
                "parameter {name} takes 1 value (for every entry) or {expected}, not {found}"
            ),
            Error::NonFiniteInput { quantity, index } => {
                write!(f, "input {quantity}[{index}] is not a finite number")
            }
            Error::NonUnitQuaternion { norm } => {
                write!(f, "quaternion q is not a unit quaternion: |q| = {norm}")
            }
            Error::OmegaThreeNotPositive { omega3 } => write!(
                f,
                "Omega_3 = {omega3} N <= 0: alpha_phi (44) and alpha_theta (45) are undefined here"
            ),
            Error::DetG1NotPositive { det_g1 } => {
                write!(
                    f,
                    "det G1 = {det_g1} <= 0: G1 of (26) is not invertible here"
                )
            }
            Error::NonFiniteResult { quantity } => {
                write!(f, "the law's result {quantity} is not finite")
            }
            Error::InvalidGeometry { problem } => write!(f, "invalid rotor geometry: {problem}"),
        }
    }
}

impl core::error::Error for Error {}
