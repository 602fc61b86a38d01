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

pub mod f32math;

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
    /// Sine and cosine of the same argument, `(self.sin(), self.cos())`.
    ///
    /// The emitter's `sin-cos` pass writes one call where the law needs both. The default is the
    /// two calls; an implementation overrides it where one evaluation gives both (SIMD lanes,
    /// dual numbers, `f64` with std, whose `sin_cos` lowers to one `sincos` call).
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        (self.sin(), self.cos())
    }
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
    /// `self * b + c`, written by the emitter's `fuse-mul-add` pass.
    ///
    /// The default is the multiplication and the addition, two roundings. `f64` and `f32` with
    /// std and the `wide` lanes override it with one fused multiply-add (one rounding) where
    /// the target has the `fma` feature (e.g. `-C target-cpu=native` on a CPU with FMA), and
    /// keep the default elsewhere: without the instruction, `f64::mul_add` is a libm call,
    /// slower than the two operations.
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        self * b + c
    }
    /// `1 / self`.
    #[inline(always)]
    fn recip(self) -> Self {
        Self::cst(1.0) / self
    }
    /// `tanh` of four independent arguments at once.
    ///
    /// The emitter's `group-calls` pass writes one call for up to four `tanh` of the law that do
    /// not depend on each other (unused lanes repeat an argument). The default is four calls;
    /// `f64` overrides it with one vector evaluation (within 3 ulp of std's, see the tests),
    /// which costs about as much as one scalar call.
    #[inline(always)]
    fn tanh_x4(x: [Self; 4]) -> [Self; 4] {
        x.map(Self::tanh)
    }
    /// `(sin, cos)` of four independent arguments at once, as `tanh_x4`.
    #[inline(always)]
    fn sin_cos_x4(x: [Self; 4]) -> ([Self; 4], [Self; 4]) {
        let sc = x.map(Self::sin_cos);
        (sc.map(|p| p.0), sc.map(|p| p.1))
    }
}

/// `1.5 * 2^52`: `x + ROUND - ROUND` is `x` rounded to an integer (for `|x| < 2^51`), and the
/// low bits of `x + ROUND` hold that integer in two's complement.
const ROUND: f64 = 6_755_399_441_055_744.0;

/// `1/n!` for n = 0..=13, the Taylor coefficients of `expm1`, computed at compile time.
const INV_FACTORIAL: [f64; 14] = {
    let (mut c, mut fact, mut n) = ([1.0; 14], 1.0, 1);
    while n < 14 {
        fact *= n as f64; // exact: 13! < 2^53
        c[n] = 1.0 / fact;
        n += 1;
    }
    c
};

/// The minimax polynomials of sin and cos on |r| <= pi/4 in `r^2` (degree 5; those of `wide` and
/// Agner Fog's vector class library): `sin r = r + r^3 (S0 + S1 r^2 + ...)`, `cos r = 1 - r^2/2 +
/// r^4 (C0 + C1 r^2 + ...)`.
const SIN_POLY: [f64; 6] = [
    -0.166_666_666_666_666_3,
    0.008_333_333_333_322_118,
    -0.000_198_412_698_295_895_4,
    2.755_731_362_138_572_2e-6,
    -2.505_074_776_285_780_7e-8,
    1.589_623_015_765_465_6e-10,
];
const COS_POLY: [f64; 6] = [
    0.041_666_666_666_666_595,
    -0.001_388_888_888_887_305_6,
    2.480_158_728_885_170_4e-5,
    -2.755_731_417_929_674e-7,
    2.087_570_084_197_473e-9,
    -1.135_853_652_138_768_2e-11,
];

/// `tanh` lane by lane on a `wide` vector type, written for latency (see [`lanes_f64`]).
macro_rules! fast_tanh {
    ($name:ident, $t:ident, $i:ident) => {
        #[inline(always)]
        pub fn $name(v: wide::$t) -> wide::$t {
            use wide::$t;
            // fdlibm's split of ln 2: LN2_HI has 32 trailing zero bits, so k * LN2_HI is exact.
            const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
            const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
            let c = $t::splat;
            let a = v.abs().fast_min(c(20.0));
            let y = a * c(-2.0);
            let t = a.mul_add(c(-2.0 * core::f64::consts::LOG2_E), c(crate::ROUND));
            let k = t - c(crate::ROUND);
            let r = k.mul_neg_add(c(LN2_HI), y);
            let r = k.mul_neg_add(c(LN2_LO), r);
            // expm1(r) = r + r^2 (1/2! + r/3! + ... + r^11/13!), Estrin.
            let r2 = r * r;
            let r4 = r2 * r2;
            let r8 = r4 * r4;
            let f = |n: usize| c(crate::INV_FACTORIAL[n]);
            let a0 = r.mul_add(f(3), f(2));
            let a1 = r.mul_add(f(5), f(4));
            let a2 = r.mul_add(f(7), f(6));
            let a3 = r.mul_add(f(9), f(8));
            let a4 = r.mul_add(f(11), f(10));
            let a5 = r.mul_add(f(13), f(12));
            let b0 = r2.mul_add(a1, a0);
            let b1 = r2.mul_add(a3, a2);
            let b2 = r2.mul_add(a5, a4);
            let q = r8.mul_add(b2, r4.mul_add(b1, b0));
            let p = r2.mul_add(q, r);
            // 2^k from the low bits of t (two's complement k, |k| <= 58).
            let bits: wide::$i = wide::bytemuck::cast(t);
            let biased = bits - wide::$i::splat(crate::ROUND.to_bits() as i64 - 1023);
            let two_k: $t = wide::bytemuck::cast(biased << 52u32);
            let e = two_k.mul_add(p, two_k - c(1.0));
            let th = (e / (e + c(2.0))).abs(); // |.|, not a negation: tanh(+0) is +0
            let signed = th | (v & c(-0.0));
            v.is_nan().bitselect(v, signed)
        }
    };
}

/// `(sin, cos)` lane by lane on a `wide` vector type, written for latency like the `tanh`
/// (see [`lanes_f64`]). `|x| = k pi/2 + r` with `k` rounded by the `1.5 * 2^52` trick (which
/// leaves `k` in the low bits for the quadrant) and `r` by the three-part Cody-Waite split of
/// pi/2 that `wide` and Agner Fog's vector class library use, `|r| <= pi/4`; sine and cosine of
/// `r` by the same minimax polynomials as theirs (in `r^2`, degree 5), evaluated in Estrin's form
/// rather than Horner's; then the quadrant's swap and signs by bit operations. Up to
/// `|x| = 1e5` the error is at most 2.2e-16 absolute below 1 in size (2 ulp away from the zeros
/// of sin and cos; next to them, the 1e-31 absolute limit of a three-part split). A vector with a
/// lane beyond 1e5 (or infinite) takes `wide`'s own `sin_cos` for all its lanes: the same for the
/// small ones, and for the large one a three-part reduction that loses accuracy as `|x|` grows
/// (about 1e-6 absolute at 1e10), like any such split. The law's angles are below pi, and a
/// reference yaw beyond 1e5 rad (a yaw rate of 1 rad/s for 28 hours) is outside its use.
macro_rules! fast_sin_cos {
    ($name:ident, $t:ident, $i:ident) => {
        #[inline(always)]
        pub fn $name(v: wide::$t) -> (wide::$t, wide::$t) {
            use wide::$t;
            // pi/2 = DP1 + DP2 + DP3; DP1 and DP2 have trailing zeros, so k * DP1, k * DP2 are exact.
            const DP1: f64 = f64::from_bits(0x3ff9_21fb_5000_0000);
            const DP2: f64 = f64::from_bits(0x3e51_10b4_6000_0000);
            const DP3: f64 = f64::from_bits(0x3c91_a626_3314_5c07);
            const S: [f64; 6] = crate::SIN_POLY;
            const C: [f64; 6] = crate::COS_POLY;
            let c = $t::splat;
            let xa = v.abs();
            if xa.simd_gt(c(1e5)).any() {
                return v.sin_cos();
            }
            let t = xa.mul_add(c(core::f64::consts::FRAC_2_PI), c(crate::ROUND));
            let k = t - c(crate::ROUND);
            let r = k.mul_neg_add(c(DP1), xa);
            let r = k.mul_neg_add(c(DP2), r);
            let r = k.mul_neg_add(c(DP3), r);
            let r2 = r * r;
            let r4 = r2 * r2;
            let r8 = r4 * r4;
            // sin r = r + r^3 (S0 + S1 r^2 + ... + S5 r^10), cos r = 1 - r^2/2 + r^4 (C0 + ...).
            let ps = r8.mul_add(
                r2.mul_add(c(S[5]), c(S[4])),
                r4.mul_add(r2.mul_add(c(S[3]), c(S[2])), r2.mul_add(c(S[1]), c(S[0]))),
            );
            let pc = r8.mul_add(
                r2.mul_add(c(C[5]), c(C[4])),
                r4.mul_add(r2.mul_add(c(C[3]), c(C[2])), r2.mul_add(c(C[1]), c(C[0]))),
            );
            let sr = (r * r2).mul_add(ps, r);
            let cr = r4.mul_add(pc, r2.mul_neg_add(c(0.5), c(1.0)));
            // Quadrant k mod 4: sin = [s, c, -s, -c], cos = [c, -s, -c, s].
            use wide::$i;
            let q: $i = wide::bytemuck::cast(t);
            let q = q - $i::splat(crate::ROUND.to_bits() as i64);
            let one = $i::splat(1);
            let two = $i::splat(2);
            let swap: $t = wide::bytemuck::cast($i::ZERO - (q & one));
            let sin_sign: $t = wide::bytemuck::cast((q & two) << 62u32);
            let cos_sign: $t = wide::bytemuck::cast(((q + one) & two) << 62u32);
            let s = swap.bitselect(cr, sr) ^ sin_sign ^ (v & c(-0.0));
            let co = swap.bitselect(sr, cr) ^ cos_sign;
            (s, co)
        }
    };
}

/// `f64`'s lane-wise functions: one `wide::f64x4` evaluation (AVX where the target has it, two
/// SSE2 halves on baseline x86-64, plain arrays elsewhere; no_std).
///
/// `tanh_x4` is written for latency: it sits twice on the law's critical path
/// (tanh of the position error, then of the velocity error, which depends on it), and
/// `wide`'s `f64x4::tanh` (about 90 cycles from argument to result here) spends much of
/// that on range checks and selects that tanh does not need.
///
/// `tanh|x| = -e / (e + 2)` with `e = expm1(-2|x|)` in (-1, 0], as fdlibm and `wide` do (no
/// cancellation anywhere), with `|x|` clamped to 20 first (`tanh 20 = 1 - 8.5e-18` rounds
/// to 1), so that `expm1` needs no special case: `-2|x| = k ln 2 + r` with `k` in
/// [-58, 0] (rounded by the `1.5 * 2^52` trick, which also leaves `k` in the low bits for
/// `2^k`) and `|r| <= ln 2 / 2`; `expm1 r` by its Taylor series to `r^13` (truncation
/// below 1.2e-17 relative), Estrin's scheme; `e = 2^k expm1(r) + (2^k - 1)` in one
/// `mul_add`. The sign is copied from `x`; a NaN lane returns the NaN. Accuracy against std
/// is tested below (`f64_lanes_match_std`, `fast_tanh_edges`). The `Scalar` impls of
/// `wide::f64x4` and `f64x8` (feature `wide`) use the same function for their `tanh`.
#[cfg_attr(not(any(f64_simd, feature = "wide")), allow(dead_code))] // tested on every host
mod lanes_f64 {
    use wide::f64x4;

    fast_tanh!(tanh_f64x4, f64x4, i64x4);
    #[cfg(feature = "wide")]
    fast_tanh!(tanh_f64x8, f64x8, i64x8);
    fast_sin_cos!(sin_cos_f64x4, f64x4, i64x4);
    #[cfg(feature = "wide")]
    fast_sin_cos!(sin_cos_f64x8, f64x8, i64x8);

    /// `tanh` of four lanes (see the module docs).
    #[inline(always)]
    pub fn tanh_x4(x: [f64; 4]) -> [f64; 4] {
        tanh_f64x4(f64x4::from(x)).to_array()
    }

    #[inline(always)]
    pub fn sin_cos_x4(x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
        let (s, c) = sin_cos_f64x4(f64x4::from(x));
        (s.to_array(), c.to_array())
    }
}

/// `f64`'s lane-wise functions one lane at a time, for targets where `wide`'s `f64x4` has no
/// SIMD behind it (plain arrays: 32-bit ARM such as the Cortex-M7, RISC-V, ...). The algorithm,
/// constants and operation order of [`lanes_f64`] exactly (with the same `mul_add`, so the bits
/// agree wherever the fusion does; tested), written for a scalar core: the 64-bit integer work
/// of the lanes (2^k and the quadrant from the bits of `t`) on the low 32-bit word, where `k`
/// lives, and selects instead of bit masks. Inlined, the lanes a call leaves unused are dead code.
/// Beyond `|x| = 1e5` (and for infinities) `sin_cos` takes std's or `libm`'s `sin_cos` (a full
/// reduction) for that lane.
#[cfg_attr(f64_simd, allow(dead_code))] // tested on every host
mod lanes_scalar {
    use crate::Scalar;

    /// `a * b + c`, fused exactly where `f64`'s `Scalar::mul_add` (and `wide`'s) fuses.
    #[inline(always)]
    fn ma(a: f64, b: f64, c: f64) -> f64 {
        <f64 as Scalar>::mul_add(a, b, c)
    }

    /// `k` from `t = |x| c + ROUND` (`crate::ROUND`): the low word of `t`'s bits, in two's
    /// complement (ROUND's low word is 0, and `|k| < 2^31`).
    #[inline(always)]
    fn low_int(t: f64) -> i32 {
        t.to_bits() as u32 as i32
    }

    /// `tanh` of one lane (see [`lanes_f64`]).
    #[inline(always)]
    pub fn tanh(v: f64) -> f64 {
        const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
        const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
        let a = v.abs();
        // `fast_min` of the lanes; a NaN lane becomes 20 here and is restored at the end.
        let a = if a < 20.0 { a } else { 20.0 };
        let y = a * -2.0;
        let t = ma(a, -2.0 * core::f64::consts::LOG2_E, crate::ROUND);
        let k = t - crate::ROUND;
        let r = ma(-k, LN2_HI, y);
        let r = ma(-k, LN2_LO, r);
        let r2 = r * r;
        let r4 = r2 * r2;
        let r8 = r4 * r4;
        let f = |n: usize| crate::INV_FACTORIAL[n];
        let a0 = ma(r, f(3), f(2));
        let a1 = ma(r, f(5), f(4));
        let a2 = ma(r, f(7), f(6));
        let a3 = ma(r, f(9), f(8));
        let a4 = ma(r, f(11), f(10));
        let a5 = ma(r, f(13), f(12));
        let b0 = ma(r2, a1, a0);
        let b1 = ma(r2, a3, a2);
        let b2 = ma(r2, a5, a4);
        let q = ma(r8, b2, ma(r4, b1, b0));
        let p = ma(r2, q, r);
        // k in [-58, 0]: the biased exponent 1023 + k is in [965, 1023].
        let two_k = f64::from_bits(((low_int(t) + 1023) as u32 as u64) << 52);
        let e = ma(two_k, p, two_k - 1.0);
        let th = (e / (e + 2.0)).abs();
        if v.is_nan() {
            v
        } else {
            th.copysign(v)
        }
    }

    /// `(sin, cos)` of one lane (see `fast_sin_cos!`).
    #[inline(always)]
    pub fn sin_cos(v: f64) -> (f64, f64) {
        const DP1: f64 = f64::from_bits(0x3ff9_21fb_5000_0000);
        const DP2: f64 = f64::from_bits(0x3e51_10b4_6000_0000);
        const DP3: f64 = f64::from_bits(0x3c91_a626_3314_5c07);
        let xa = v.abs();
        if xa > 1e5 {
            return full_sin_cos(v);
        }
        let t = ma(xa, core::f64::consts::FRAC_2_PI, crate::ROUND);
        let k = t - crate::ROUND;
        let r = ma(-k, DP1, xa);
        let r = ma(-k, DP2, r);
        let r = ma(-k, DP3, r);
        let r2 = r * r;
        let r4 = r2 * r2;
        let r8 = r4 * r4;
        let (s, c) = (crate::SIN_POLY, crate::COS_POLY);
        let ps = ma(
            r8,
            ma(r2, s[5], s[4]),
            ma(r4, ma(r2, s[3], s[2]), ma(r2, s[1], s[0])),
        );
        let pc = ma(
            r8,
            ma(r2, c[5], c[4]),
            ma(r4, ma(r2, c[3], c[2]), ma(r2, c[1], c[0])),
        );
        let sr = ma(r * r2, ps, r);
        let cr = ma(r4, pc, ma(r2, -0.5, 1.0));
        // Quadrant k mod 4: sin = [s, c, -s, -c], cos = [c, -s, -c, s].
        let q = low_int(t);
        let (s, c) = if q & 1 == 0 { (sr, cr) } else { (cr, sr) };
        let s = if (q & 2 != 0) != v.is_sign_negative() {
            -s
        } else {
            s
        };
        let c = if (q + 1) & 2 != 0 { -c } else { c };
        (s, c)
    }

    /// sin and cos with a full argument reduction (|x| > 1e5, infinities).
    #[inline(never)]
    #[cold]
    fn full_sin_cos(v: f64) -> (f64, f64) {
        #[cfg(feature = "std")]
        {
            v.sin_cos()
        }
        #[cfg(not(feature = "std"))]
        {
            libm::sincos(v)
        }
    }

    #[inline(always)]
    pub fn tanh_x4(x: [f64; 4]) -> [f64; 4] {
        [tanh(x[0]), tanh(x[1]), tanh(x[2]), tanh(x[3])]
    }

    #[inline(always)]
    pub fn sin_cos_x4(x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
        let ((s0, c0), (s1, c1), (s2, c2), (s3, c3)) =
            (sin_cos(x[0]), sin_cos(x[1]), sin_cos(x[2]), sin_cos(x[3]));
        ([s0, s1, s2, s3], [c0, c1, c2, c3])
    }
}

macro_rules! float_impl {
    ($t:ty, $libm:ident, [$($lanes:tt)*], $($fn:ident => $lf:ident),*) => {
        impl Scalar for $t {
            #[inline(always)]
            fn cst(v: f64) -> Self {
                v as $t
            }
            $($lanes)*
            #[inline(always)]
            fn mul_add(self, b: Self, c: Self) -> Self {
                #[cfg(all(feature = "std", target_feature = "fma"))]
                {
                    <$t>::mul_add(self, b, c)
                }
                #[cfg(not(all(feature = "std", target_feature = "fma")))]
                {
                    self * b + c
                }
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
        acos, asin, atan, atan2, cos, exp, fabs as abs, log as ln, pow, sin, sincos as sin_cos,
        tan, tanh,
    };
}
#[cfg(not(feature = "std"))]
mod libm32 {
    pub use libm::{
        acosf as acos, atan2f as atan2, expf as exp, fabsf as abs, logf as ln, powf as pow,
        tanf as tan,
    };
}

// Whether `wide`'s `f64x4` is SIMD on this target (cfg `f64_simd`, set by build.rs): then f64's
// `tanh_x4`/`sin_cos_x4` are one vector evaluation, elsewhere the same function lane by lane.
#[cfg(f64_simd)]
use lanes_f64 as lanes;
#[cfg(not(f64_simd))]
use lanes_scalar as lanes;
float_impl!(f64, libm64, [
    #[inline(always)]
    fn tanh_x4(x: [f64; 4]) -> [f64; 4] {
        lanes::tanh_x4(x)
    }
    #[inline(always)]
    fn sin_cos_x4(x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
        lanes::sin_cos_x4(x)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        // std's `sin_cos` is the two intrinsics, which LLVM fuses into one `sincos`
        // libcall on targets that have it; libm has the fused routine itself.
        #[cfg(feature = "std")]
        {
            f64::sin_cos(self)
        }
        #[cfg(not(feature = "std"))]
        {
            libm64::sin_cos(self)
        }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        sqrt_f64(self)
    }
], sin => sin, cos => cos, tan => tan, tanh => tanh, asin => asin,
    acos => acos, atan => atan, exp => exp, ln => ln, abs => abs);
// f32: the law's functions (tanh, sin and cos, asin, atan) in f32 arithmetic (`f32math`), with
// or without std, so an f32 controller on the host computes what the flight computer does; the
// lanes are the scalar function per lane, and the inlined lanes a call leaves unused are removed
// by the compiler (pure arithmetic). The functions the law does not call come from std or libm.
float_impl!(f32, libm32, [
    #[inline(always)]
    fn tanh_x4(x: [f32; 4]) -> [f32; 4] {
        // Written out rather than `x.map(..)`, which the compiler may leave as a call that
        // evaluates every lane.
        let t = f32math::tanh;
        [t(x[0]), t(x[1]), t(x[2]), t(x[3])]
    }
    #[inline(always)]
    fn sin_cos_x4(x: [f32; 4]) -> ([f32; 4], [f32; 4]) {
        let sc = f32math::sin_cos;
        let ([s0, c0], [s1, c1], [s2, c2], [s3, c3]) = (sc(x[0]).into(), sc(x[1]).into(), sc(x[2]).into(), sc(x[3]).into());
        ([s0, s1, s2, s3], [c0, c1, c2, c3])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        sqrt_f32(self)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        f32math::sin_cos(self).0
    }
    #[inline(always)]
    fn cos(self) -> Self {
        f32math::sin_cos(self).1
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f32math::sin_cos(self)
    }
    #[inline(always)]
    fn tanh(self) -> Self {
        f32math::tanh(self)
    }
    #[inline(always)]
    fn asin(self) -> Self {
        f32math::asin(self, sqrt_f32)
    }
    #[inline(always)]
    fn atan(self) -> Self {
        f32math::atan(self)
    }
], tan => tan, acos => acos, exp => exp, ln => ln, abs => abs);

/// The correctly rounded f32 square root: the FPU's `VSQRT.F32` on ARM with feature `hw-sqrt`
/// (crate `quadtrack-fpu`), else std's, else `libm`'s (bit by bit in integer arithmetic). All
/// three give the same bits (IEEE 754 requires it; checked on the target by the harness).
#[inline(always)]
fn sqrt_f32(x: f32) -> f32 {
    #[cfg(all(feature = "hw-sqrt", target_arch = "arm", target_abi = "eabihf"))]
    {
        quadtrack_fpu::sqrt_f32(x)
    }
    #[cfg(all(
        not(all(feature = "hw-sqrt", target_arch = "arm", target_abi = "eabihf")),
        feature = "std"
    ))]
    {
        x.sqrt()
    }
    #[cfg(all(
        not(all(feature = "hw-sqrt", target_arch = "arm", target_abi = "eabihf")),
        not(feature = "std")
    ))]
    {
        libm::sqrtf(x)
    }
}

/// The correctly rounded f64 square root: `VSQRT.F64` on ARM with feature `hw-sqrt-f64` (an
/// FPU with double precision), else std's, else `libm`'s.
#[inline(always)]
fn sqrt_f64(x: f64) -> f64 {
    #[cfg(all(feature = "hw-sqrt-f64", target_arch = "arm", target_abi = "eabihf"))]
    {
        quadtrack_fpu::sqrt_f64(x)
    }
    #[cfg(all(
        not(all(feature = "hw-sqrt-f64", target_arch = "arm", target_abi = "eabihf")),
        feature = "std"
    ))]
    {
        x.sqrt()
    }
    #[cfg(all(
        not(all(feature = "hw-sqrt-f64", target_arch = "arm", target_abi = "eabihf")),
        not(feature = "std")
    ))]
    {
        libm::sqrt(x)
    }
}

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
                fn sin_cos(self) -> (Self, Self) {
                    DualNum::sin_cos(&self)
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
    use wide::{f64x4, f64x8};

    macro_rules! wide_impl {
        ($t:ident, $n:literal, $tanh:path, $sin_cos:path) => {
            /// Lane-wise evaluation: `wide` vectorises the arithmetic and every function but
            /// `powf` (sqrt, sin, cos, sin_cos, tan, tanh, asin, acos, atan, atan2, exp, ln, abs;
            /// its `sin` and `cos` are each one `sin_cos`, so the fused call halves that work),
            /// `tanh` and `sin_cos` are this crate's latency-oriented versions (as
            /// `f64::tanh_x4` and `f64::sin_cos_x4`), and
            /// `powf` goes lane by lane through std. The vectorised functions are polynomial
            /// approximations, accurate to a few ulp rather than std's last bit (the tests below
            /// bound them against std).
            impl Scalar for $t {
                #[inline(always)]
                fn cst(v: f64) -> Self {
                    $t::splat(v)
                }
                #[inline(always)]
                fn mul_add(self, b: Self, c: Self) -> Self {
                    // Fused where the target has FMA, else the two operations (wide decides).
                    $t::mul_add(self, b, c)
                }
                #[inline(always)]
                fn sqrt(self) -> Self {
                    $t::sqrt(self)
                }
                #[inline(always)]
                fn sin(self) -> Self {
                    $sin_cos(self).0
                }
                #[inline(always)]
                fn cos(self) -> Self {
                    $sin_cos(self).1
                }
                #[inline(always)]
                fn sin_cos(self) -> (Self, Self) {
                    $sin_cos(self)
                }
                #[inline(always)]
                fn tan(self) -> Self {
                    $t::tan(self)
                }
                #[inline(always)]
                fn tanh(self) -> Self {
                    $tanh(self)
                }
                #[inline(always)]
                fn asin(self) -> Self {
                    $t::asin(self)
                }
                #[inline(always)]
                fn acos(self) -> Self {
                    $t::acos(self)
                }
                #[inline(always)]
                fn atan(self) -> Self {
                    $t::atan(self)
                }
                #[inline(always)]
                fn atan2(self, x: Self) -> Self {
                    $t::atan2(self, x)
                }
                #[inline(always)]
                fn exp(self) -> Self {
                    $t::exp(self)
                }
                #[inline(always)]
                fn ln(self) -> Self {
                    $t::ln(self)
                }
                #[inline(always)]
                fn powf(self, e: f64) -> Self {
                    let a: [f64; $n] = self.to_array();
                    $t::from(a.map(|v| v.powf(e)))
                }
                #[inline(always)]
                fn abs(self) -> Self {
                    $t::abs(self)
                }
            }
        };
    }
    wide_impl!(
        f64x4,
        4,
        super::lanes_f64::tanh_f64x4,
        super::lanes_f64::sin_cos_f64x4
    );
    wide_impl!(
        f64x8,
        8,
        super::lanes_f64::tanh_f64x8,
        super::lanes_f64::sin_cos_f64x8
    );
}

#[cfg(test)]
mod tests {
    use super::Scalar;

    /// The f64 lanes, both implementations: `wide`'s vectors (`lanes_f64`, used where they are
    /// SIMD) and lane by lane (`lanes_scalar`, used elsewhere, e.g. on the Cortex-M7).
    const TANH_X4: [fn([f64; 4]) -> [f64; 4]; 2] =
        [crate::lanes_f64::tanh_x4, crate::lanes_scalar::tanh_x4];
    type SinCos4 = fn([f64; 4]) -> ([f64; 4], [f64; 4]);
    const SIN_COS_X4: [SinCos4; 2] = [
        crate::lanes_f64::sin_cos_x4,
        crate::lanes_scalar::sin_cos_x4,
    ];

    #[test]
    fn f64_lanes_match_std() {
        for (t, sc) in TANH_X4.into_iter().zip(SIN_COS_X4) {
            lanes_match_std(t, sc);
        }
    }

    #[test]
    fn fast_tanh_edges() {
        TANH_X4.into_iter().for_each(tanh_edges);
    }

    #[test]
    fn fast_sin_cos_edges() {
        SIN_COS_X4.into_iter().for_each(sin_cos_edges);
    }

    /// The lane-by-lane port is the vector function: the same bits at every argument of the
    /// edge tests' ranges (both use f64's `mul_add`, fused or not alike), below the 1e5 switch
    /// (beyond it each takes its own full reduction).
    #[test]
    fn scalar_lanes_are_the_vector_lanes() {
        for k in 0..200_000 {
            let x = (k as f64 - 100_000.0) * 3.7e-4 + 1.1e-9;
            let y = 10f64.powf(-300.0 + k as f64 * (305.0 / 200_000.0));
            let v = [x, -y, y * 0.61, x * 7.3];
            let bits = |a: [f64; 4]| a.map(f64::to_bits);
            assert_eq!(
                bits(crate::lanes_f64::tanh_x4(v)),
                bits(crate::lanes_scalar::tanh_x4(v)),
                "{v:?}"
            );
            let (s1, c1) = crate::lanes_f64::sin_cos_x4(v);
            let (s2, c2) = crate::lanes_scalar::sin_cos_x4(v);
            assert_eq!((bits(s1), bits(c1)), (bits(s2), bits(c2)), "{v:?}");
        }
        let edges = [
            0.0,
            -0.0,
            1e-310,
            -20.0,
            25.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for w in edges.chunks(4) {
            let v = [w[0], w[1], w[2], w[3]];
            let (a, b) = (
                crate::lanes_f64::tanh_x4(v),
                crate::lanes_scalar::tanh_x4(v),
            );
            for i in 0..4 {
                assert!(
                    a[i].to_bits() == b[i].to_bits() || (a[i].is_nan() && b[i].is_nan()),
                    "{v:?}"
                );
            }
        }
    }

    fn poly<S: Scalar>(x: S) -> S {
        S::cst(2.0) * x.sq() - x.tanh() / x.sqrt()
    }

    /// f64 is std's; f32 is `f32math`'s tanh (2 eps from the f64 value, its test) and the
    /// correctly rounded square root.
    #[test]
    fn f64_and_f32_agree_with_std() {
        let x = 0.7_f64;
        assert_eq!(poly(x), 2.0 * x * x - x.tanh() / x.sqrt());
        let y = 0.7_f32;
        assert_eq!(poly(y), 2.0 * y * y - crate::f32math::tanh(y) / y.sqrt());
        let e = (poly(y) as f64 - poly(0.7_f32 as f64)).abs();
        assert!(e <= 4.0 * f32::EPSILON as f64, "{e:e}");
    }

    /// `sin_cos` is `(sin, cos)`, bit for bit, for f64 (std) and f32 (`f32math`).
    #[test]
    fn sin_cos_is_sin_and_cos() {
        for x in [-7.0_f64, -1.0, -0.3, 0.0, 0.5, 2.0, 40.0] {
            assert_eq!(Scalar::sin_cos(x), (x.sin(), x.cos()));
            let y = x as f32;
            assert_eq!(Scalar::sin_cos(y), (Scalar::sin(y), Scalar::cos(y)));
            assert_eq!(Scalar::sin_cos(y), crate::f32math::sin_cos(y));
        }
    }

    fn lanes_match_std(tanh_x4: fn([f64; 4]) -> [f64; 4], sin_cos_x4: SinCos4) {
        let mut worst: f64 = 0.0;
        for k in 0..5000 {
            let x: [f64; 4] =
                core::array::from_fn(|i| (k as f64 - 2500.0) * 0.0071 + i as f64 * 0.3);
            let t = tanh_x4(x);
            let (s, c) = sin_cos_x4(x);
            for i in 0..4 {
                for (a, b) in [(t[i], x[i].tanh()), (s[i], x[i].sin()), (c[i], x[i].cos())] {
                    worst = worst.max((a - b).abs() / b.abs().max(1.0));
                }
            }
        }
        assert!(worst <= 4e-16, "{worst:e}");
        // f32's lanes are its scalar functions, lane by lane.
        let y = [0.1_f32, -2.0, 0.0, 7.0];
        assert_eq!(f32::tanh_x4(y), y.map(Scalar::tanh));
        assert_eq!(f32::sin_cos_x4(y), (y.map(Scalar::sin), y.map(Scalar::cos)));
    }

    /// `f64::tanh_x4` relative to std's tanh over 1e-300..40 (log-spaced, both signs) and at
    /// the edges: relative error at most 3 `f64::EPSILON` (reached: 1.96, i.e. up to about 3 ulp
    /// of a result in [0.5, 1); std is glibc's, ours rounds in the `expm1` series, `e + 2` and the
    /// division), odd
    /// (`-0.0` stays `-0.0`), exactly +-1 from 20 on and for infinities, NaN for NaN.
    fn tanh_edges(tanh_x4: fn([f64; 4]) -> [f64; 4]) {
        // Relative error in units of f64::EPSILON.
        let ulps = |a: f64, b: f64| (a - b).abs() / (b.abs() * f64::EPSILON);
        let mut worst: f64 = 0.0;
        for k in 0..60_000 {
            let x = 10f64.powf(-300.0 + k as f64 * (301.6 / 60_000.0));
            let t = tanh_x4([x, -x, x * 1.000_001, -x * 0.999_9]);
            let want = [x, -x, x * 1.000_001, -x * 0.999_9].map(f64::tanh);
            for i in 0..4 {
                worst = worst.max(ulps(t[i], want[i]));
            }
        }
        assert!(worst <= 3.0, "{worst} eps");
        eprintln!("fast tanh: worst relative error {worst:.2} eps from std");
        #[cfg(feature = "wide")]
        {
            // The f64x8 instance of the same function, lane for lane.
            let x: [f64; 8] = core::array::from_fn(|i| (i as f64 - 3.5) * 0.61);
            let t = Scalar::tanh(wide::f64x8::from(x)).to_array();
            let want: [f64; 8] = core::array::from_fn(|i| f64::tanh_x4([x[i]; 4])[0]);
            assert_eq!(t, want);
        }
        let t = tanh_x4([0.0, -0.0, 20.0, -25.0]);
        assert_eq!(
            t.map(f64::to_bits),
            [0.0, -0.0, 1.0, -1.0].map(f64::to_bits)
        );
        let t = tanh_x4([f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 0.17]);
        assert_eq!(&t[..2], &[1.0, -1.0]);
        assert!(t[2].is_nan());
        assert!(ulps(t[3], 0.17f64.tanh()) <= 3.0);
    }

    /// `f64::sin_cos_x4` against std's sin and cos: dense over [-40, 40], log-spaced from 1e-300
    /// to 1e5 (both signs), and across the 1e5 switch to `wide`'s reduction: error at most
    /// 2.5e-16 absolute where the value is below 1 in size (near the zeros of sin and cos the
    /// relative error is that of the reduction, as for any pi/2 split), `sin(+-0) = +-0`,
    /// `cos 0 = 1` exactly, NaN for NaN and infinities.
    fn sin_cos_edges(sin_cos_x4: SinCos4) {
        let mut worst: f64 = 0.0;
        let mut check = |x: [f64; 4]| {
            let (s, c) = sin_cos_x4(x);
            for i in 0..4 {
                for (a, b) in [(s[i], x[i].sin()), (c[i], x[i].cos())] {
                    worst = worst.max((a - b).abs() / b.abs().max(1.0));
                }
            }
        };
        for k in 0..80_000 {
            let x = (k as f64 - 40_000.0) * 1e-3 + 1.3e-7;
            check([x, -x * 0.999_97, x * 1.5, x + 0.25]);
        }
        for k in 0..60_000 {
            let x = 10f64.powf(-300.0 + k as f64 * (305.0 / 60_000.0));
            check([x, -x, x * 1.000_001, -x * 0.999_9]);
        }
        check([99_999.9, 100_000.1, -99_999.9, 3.0]); // one lane over the switch
        assert!(worst <= 2.5e-16, "{worst:e}");
        eprintln!("fast sin_cos: worst error {worst:.2e}");
        let (s, c) = sin_cos_x4([0.0, -0.0, 1e-310, f64::NAN]);
        assert_eq!(
            s[..3].iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            [0.0, -0.0, 1e-310].map(f64::to_bits)
        );
        assert_eq!(&c[..3], &[1.0, 1.0, 1.0]);
        assert!(s[3].is_nan() && c[3].is_nan());
        let (s, c) = sin_cos_x4([f64::INFINITY, 1.0, 2.0, 3.0]);
        assert!(s[0].is_nan() && c[0].is_nan());
        #[cfg(feature = "wide")]
        {
            // The f64x8 instance of the same function, lane for lane.
            let x: [f64; 8] = core::array::from_fn(|i| (i as f64 - 3.5) * 1.37);
            let (s8, c8) = Scalar::sin_cos(wide::f64x8::from(x));
            let want: [(f64, f64); 8] = core::array::from_fn(|i| {
                let (s, c) = sin_cos_x4([x[i]; 4]);
                (s[0], c[0])
            });
            assert_eq!(s8.to_array(), want.map(|p| p.0));
            assert_eq!(c8.to_array(), want.map(|p| p.1));
        }
    }

    /// The vectorised functions of `wide` against std, lane by lane, on the ranges the law uses
    /// them on: relative error (absolute below 1) at most 4e-16 (2 ulp); 2.2e-16 is reached.
    #[cfg(feature = "wide")]
    #[test]
    fn wide_lanes_match_std() {
        use wide::{f64x4, f64x8};
        fn check<S: Scalar, const N: usize>(
            to: impl Fn(S) -> [f64; N],
            from: impl Fn([f64; N]) -> S,
        ) {
            let names = [
                "tanh",
                "sin",
                "cos",
                "sin_cos.0",
                "sin_cos.1",
                "asin",
                "atan",
            ];
            let want: [fn(f64) -> f64; 7] = [
                f64::tanh,
                f64::sin,
                f64::cos,
                f64::sin,
                f64::cos,
                f64::asin,
                f64::atan,
            ];
            let mut worst = [0.0_f64; 7];
            for k in 0..4000 {
                let base = (k as f64 - 2000.0) * 0.0123;
                let xs: [f64; N] = core::array::from_fn(|i| base + i as f64 * 1.7e-3);
                let us: [f64; N] = xs.map(|v| (v * 0.37).sin()); // in [-1, 1] for asin
                let (x, u) = (from(xs), from(us));
                let (s, c) = x.sin_cos();
                let got = [x.tanh(), x.sin(), x.cos(), s, c, u.asin(), x.atan()];
                for (j, g) in got.into_iter().enumerate() {
                    let arg = if j == 5 { us } else { xs };
                    for (a, b) in to(g).into_iter().zip(arg.map(want[j])) {
                        worst[j] = worst[j].max((a - b).abs() / b.abs().max(1.0));
                    }
                }
            }
            for (w, n) in worst.iter().zip(names) {
                assert!(*w <= 4e-16, "{n} ({N} lanes): relative error {w:e}");
            }
        }
        check::<f64x4, 4>(|v| v.to_array(), f64x4::from);
        check::<f64x8, 8>(|v| v.to_array(), f64x8::from);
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
