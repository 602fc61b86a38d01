//! The scalar trait that quadtrack's generated control law is generic over.
//!
//! The emitter writes every generated function as `fn name<S: Scalar>(...)`, using only the
//! arithmetic operators and the few functions below. One emission then serves:
//!
//! * `f64` (the reference instantiation; monomorphised it is plain straight-line f64 code),
//! * `f32` (flight computers without a double-precision FPU),
//! * dual numbers from `num-dual` (feature `num-dual`), for forward-mode autodiff checks of the
//!   generated derivatives (nested duals give second derivatives),
//! * SIMD lanes from `wide` (feature `wide`), to evaluate a batch of states at once.
//!
//! Without the `std` feature the float functions come from `libm`, so the trait and the generated
//! code build for bare-metal targets such as `thumbv7em-none-eabihf`.
//!
//! Every method is total: it never panics. Outside a function's domain it returns what IEEE 754
//! returns (NaN), and the typed runtime API above the generated code turns that into an error.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

use core::ops::{Add, Div, Mul, Neg, Sub};

/// Arithmetic plus the elementary functions the generated law may call.
///
/// Names follow Rust's `f64` methods. `cst` lifts a constant of the expression graph.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A constant of the expression graph.
    fn cst(v: f64) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Tangent.
    fn tan(self) -> Self;
    /// Hyperbolic tangent (the default saturation function of Definition 3.1).
    fn tanh(self) -> Self;
    /// Arcsine (eq. (44)).
    fn asin(self) -> Self;
    /// Arccosine.
    fn acos(self) -> Self;
    /// Arctangent (eq. (45)).
    fn atan(self) -> Self;
    /// Four-quadrant arctangent of `self / x`.
    fn atan2(self, x: Self) -> Self;
    /// Exponential.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Power with a constant exponent.
    fn powf(self, e: f64) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `self * self`.
    #[inline(always)]
    fn sq(self) -> Self {
        self * self
    }
    /// `1 / self`.
    #[inline(always)]
    fn recip(self) -> Self {
        Self::cst(1.0) / self
    }
}

macro_rules! float_impl {
    ($t:ty, $libm:ident, $($fn:ident => $lf:ident),*) => {
        impl Scalar for $t {
            #[inline(always)]
            fn cst(v: f64) -> Self {
                v as $t
            }
            $(
                #[inline(always)]
                fn $fn(self) -> Self {
                    #[cfg(feature = "std")]
                    {
                        <$t>::$fn(self)
                    }
                    #[cfg(not(feature = "std"))]
                    {
                        $libm::$lf(self)
                    }
                }
            )*
            #[inline(always)]
            fn atan2(self, x: Self) -> Self {
                #[cfg(feature = "std")]
                {
                    <$t>::atan2(self, x)
                }
                #[cfg(not(feature = "std"))]
                {
                    $libm::atan2(self, x)
                }
            }
            #[inline(always)]
            fn powf(self, e: f64) -> Self {
                #[cfg(feature = "std")]
                {
                    <$t>::powf(self, e as $t)
                }
                #[cfg(not(feature = "std"))]
                {
                    $libm::pow(self, e as $t)
                }
            }
        }
    };
}

#[cfg(not(feature = "std"))]
mod libm64 {
    pub use libm::{
        acos, asin, atan, atan2, cos, exp, fabs as abs, log as ln, pow, sin, sqrt, tan, tanh,
    };
}
#[cfg(not(feature = "std"))]
mod libm32 {
    pub use libm::{
        acosf as acos, asinf as asin, atan2f as atan2, atanf as atan, cosf as cos, expf as exp,
        fabsf as abs, logf as ln, powf as pow, sinf as sin, sqrtf as sqrt, tanf as tan,
        tanhf as tanh,
    };
}

float_impl!(f64, libm64, sqrt => sqrt, sin => sin, cos => cos, tan => tan, tanh => tanh, asin => asin,
    acos => acos, atan => atan, exp => exp, ln => ln, abs => abs);
float_impl!(f32, libm32, sqrt => sqrt, sin => sin, cos => cos, tan => tan, tanh => tanh, asin => asin,
    acos => acos, atan => atan, exp => exp, ln => ln, abs => abs);

#[cfg(feature = "num-dual")]
mod dual_impls {
    use super::Scalar;
    use num_dual::{Dual, Dual2, DualNum, HyperDual};

    macro_rules! dual_impl {
        ($ty:ident) => {
            impl<T: DualNum<Primitive = f64> + Copy> Scalar for $ty<T> {
                #[inline]
                fn cst(v: f64) -> Self {
                    Self::from(v)
                }
                #[inline]
                fn sqrt(self) -> Self {
                    DualNum::sqrt(&self)
                }
                #[inline]
                fn sin(self) -> Self {
                    DualNum::sin(&self)
                }
                #[inline]
                fn cos(self) -> Self {
                    DualNum::cos(&self)
                }
                #[inline]
                fn tan(self) -> Self {
                    DualNum::tan(&self)
                }
                #[inline]
                fn tanh(self) -> Self {
                    DualNum::tanh(&self)
                }
                #[inline]
                fn asin(self) -> Self {
                    DualNum::asin(&self)
                }
                #[inline]
                fn acos(self) -> Self {
                    DualNum::acos(&self)
                }
                #[inline]
                fn atan(self) -> Self {
                    DualNum::atan(&self)
                }
                #[inline]
                fn atan2(self, x: Self) -> Self {
                    DualNum::atan2(&self, x)
                }
                #[inline]
                fn exp(self) -> Self {
                    DualNum::exp(&self)
                }
                #[inline]
                fn ln(self) -> Self {
                    DualNum::ln(&self)
                }
                #[inline]
                fn powf(self, e: f64) -> Self {
                    DualNum::powf(&self, e)
                }
                #[inline]
                fn abs(self) -> Self {
                    if num_dual::DualStruct::re(&self) < 0.0 {
                        -self
                    } else {
                        self
                    }
                }
            }
        };
    }
    dual_impl!(Dual);
    dual_impl!(Dual2);
    dual_impl!(HyperDual);
}

#[cfg(feature = "wide")]
mod wide_impls {
    use super::Scalar;
    use wide::f64x4;

    /// Lane-wise evaluation; `wide` vectorises the arithmetic and the functions it provides
    /// (sqrt, sin, cos, tan, asin, acos, atan, atan2, exp, ln, abs); `tanh` and `powf`
    /// go lane by lane through std.
    impl Scalar for f64x4 {
        #[inline(always)]
        fn cst(v: f64) -> Self {
            f64x4::splat(v)
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            f64x4::sqrt(self)
        }
        #[inline(always)]
        fn sin(self) -> Self {
            f64x4::sin(self)
        }
        #[inline(always)]
        fn cos(self) -> Self {
            f64x4::cos(self)
        }
        #[inline(always)]
        fn tan(self) -> Self {
            f64x4::tan(self)
        }
        #[inline(always)]
        fn tanh(self) -> Self {
            let a = self.to_array();
            f64x4::from([a[0].tanh(), a[1].tanh(), a[2].tanh(), a[3].tanh()])
        }
        #[inline(always)]
        fn asin(self) -> Self {
            f64x4::asin(self)
        }
        #[inline(always)]
        fn acos(self) -> Self {
            f64x4::acos(self)
        }
        #[inline(always)]
        fn atan(self) -> Self {
            f64x4::atan(self)
        }
        #[inline(always)]
        fn atan2(self, x: Self) -> Self {
            f64x4::atan2(self, x)
        }
        #[inline(always)]
        fn exp(self) -> Self {
            f64x4::exp(self)
        }
        #[inline(always)]
        fn ln(self) -> Self {
            f64x4::ln(self)
        }
        #[inline(always)]
        fn powf(self, e: f64) -> Self {
            let a = self.to_array();
            f64x4::from([a[0].powf(e), a[1].powf(e), a[2].powf(e), a[3].powf(e)])
        }
        #[inline(always)]
        fn abs(self) -> Self {
            f64x4::abs(self)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Scalar;

    fn poly<S: Scalar>(x: S) -> S {
        S::cst(2.0) * x.sq() - x.tanh() / x.sqrt()
    }

    #[test]
    fn f64_and_f32_agree_with_std() {
        let x = 0.7_f64;
        assert_eq!(poly(x), 2.0 * x * x - x.tanh() / x.sqrt());
        let y = 0.7_f32;
        assert_eq!(poly(y), 2.0 * y * y - y.tanh() / y.sqrt());
    }

    #[cfg(feature = "num-dual")]
    #[test]
    fn dual_derivative_of_poly() {
        use num_dual::Dual64;
        let x = 0.7_f64;
        let d = poly(Dual64::new(x, 1.0));
        // d/dx [2x^2 - tanh(x) x^(-1/2)] = 4x - (1 - tanh^2 x) x^(-1/2) + tanh(x) x^(-3/2) / 2
        let t = x.tanh();
        let exact = 4.0 * x - (1.0 - t * t) / x.sqrt() + 0.5 * t / (x * x.sqrt());
        assert!(
            (d.eps - exact).abs() <= 1e-15 * exact.abs().max(1.0),
            "{} vs {}",
            d.eps,
            exact
        );
    }
}
