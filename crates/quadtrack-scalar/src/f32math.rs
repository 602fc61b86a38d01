//! The elementary functions of the law in single precision, computed in f32 arithmetic only.
//!
//! On a Cortex-M4F (FPv4-SP: single precision only) every f64 operation is a software routine of
//! tens of instructions. The `libm` crate's `sincosf` reduces and evaluates in f64, its `asinf`
//! takes an f64 path for |x| >= 0.5, and its `tanhf` goes through `expm1f`; these are instead
//! f32 throughout (plus integer operations on the bits), so an f32 step links no soft-float double
//! routine (checked by `benches/cortex-m/run`). They are pure Rust, so they give the same bits
//! on every IEEE 754 target (Rust does not contract `a * b + c` into a fused multiply-add), and
//! the host tests below stand for the flight computer.
//!
//! Errors against the f64 functions of std, tested below (relative error in units of
//! `f32::EPSILON` = 2^-23; "absolute" near the zeros of sin and cos, where the relative error of
//! any fixed-precision reduction grows):
//!
//! | function | domain tested | bound (reached) |
//! |---|---|---|
//! | `tanh` | 1e-38 .. 20 log-spaced and [-10, 10] dense, both signs; 0, +-inf, NaN | 2 eps (1.33) |
//! | `sin_cos` | \|x\| <= 6434 (`4096 pi/2`), log-spaced and dense | 1 eps absolute below 1 (0.74) |
//! | `asin` | [-1, 1] | 2.5 eps (2.18: just above 1/2, the rounding of `pi/2 - 2t`) |
//! | `atan` | 1e-38 .. 1e38 log-spaced and [-20, 20] dense, both signs; +-inf, NaN | 2 eps (1.15) |
//!
//! The polynomial coefficients of `sin_cos`, `asin` and `atan` are Moshier's (the Cephes
//! library's single-precision `sinf`, `cosf`, `asinf`, `atanf`), with the reduction steps written
//! here; `tanh` uses the Taylor series of `expm1`.
//!
//! Reduction of sin and cos: `|x| = k pi/2 + r`, `|r| <= pi/4`, with `pi/2` split in three parts
//! (12, 12 and 24 significant bits), so `k` times the first two is exact for `k < 4096`. Beyond
//! `|x| = 6434` the error grows with `k` (tested: below 1.5e-6 absolute up to |x| = 1e5). The law's
//! arguments are bounded angles (alpha_phi, alpha_theta, and their halves) and the reference yaw
//! psid and psid/2: the runtime wraps psid into [-2 pi, 2 pi) before an f32 evaluation
//! (`quadtrack`'s `Precision::F32`), which changes no output (the law depends on psid through
//! sin and cos of psid and psid/2, periodic in 4 pi).

/// `1.5 * 2^23`: for `|y| < 2^22`, `y + ROUND32` is an integer (f32's ulp is 1 there), so
/// `y + ROUND32 - ROUND32` is `y` rounded to the nearest integer, and the low bits of
/// `(y + ROUND32).to_bits()` hold that integer.
const ROUND32: f32 = 12_582_912.0;

/// `round(y)` as f32 and as an integer, by [`ROUND32`]; `|y| < 2^22`.
#[inline(always)]
fn round_int(y: f32) -> (f32, i32) {
    let t = y + ROUND32;
    (t - ROUND32, t.to_bits() as i32 - ROUND32.to_bits() as i32)
}

/// `x` with its last `bits` of f32 significand cleared, at compile time.
const fn truncate(x: f64, bits: u32) -> f32 {
    let f = x as f32;
    f32::from_bits(f.to_bits() & !((1u32 << bits) - 1))
}

/// `tanh(x)` in f32: `tanh|x| = -e / (e + 2)` with `e = expm1(-2|x|)` in (-1, 0] (no
/// cancellation), `|x|` clamped to 9 first (`tanh 9 = 1 - 3e-8` rounds to 1). `expm1`:
/// `-2|x| = k ln 2 + r` (`k` in [-26, 0], `ln 2` in two parts, `k * LN2_HI` exact), `|r| <=
/// ln 2 / 2`, the Taylor series of `expm1 r` to `r^7` (truncation below 2e-8 relative), then
/// `e = 2^k expm1(r) + (2^k - 1)`. The sign is copied from `x` (tanh(-0) = -0); NaN stays NaN.
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    const LN2_HI: f32 = truncate(core::f64::consts::LN_2, 11);
    const LN2_LO: f32 = (core::f64::consts::LN_2 - LN2_HI as f64) as f32;
    const C: [f32; 6] = [
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
    ];
    // No test for NaN (a branch in the middle of the law's straight-line code): a NaN `x` stays
    // NaN through `a`, `y`, `r` and `e` (the comparison below is false for it), so the result is
    // NaN; `ki` is then garbage but bounded (|ki| < 2^31 - 127, no overflow).
    // A comparison, not `f32::min`: without a VMINNM (ARMv8) that is a libcall to `fminf`.
    let a = x.abs();
    let y = -2.0 * if a > 9.0 { 9.0 } else { a };
    let (k, ki) = round_int(y * core::f32::consts::LOG2_E);
    let r = y - k * LN2_HI - k * LN2_LO;
    let q = C[0] + r * (C[1] + r * (C[2] + r * (C[3] + r * (C[4] + r * C[5]))));
    let p = r + r * r * q;
    let two_k = f32::from_bits(((ki + 127) as u32) << 23);
    let e = two_k * p + (two_k - 1.0);
    (-e / (e + 2.0)).copysign(x)
}

/// `(sin x, cos x)` in f32: the reduction of the module docs, then Moshier's polynomials on
/// `|r| <= pi/4` (sin: degree 7 odd, cos: degree 8 even) and the quadrant's swap and signs.
#[inline(always)]
pub fn sin_cos(x: f32) -> (f32, f32) {
    const PIO2: f64 = core::f64::consts::FRAC_PI_2;
    const DP1: f32 = truncate(PIO2, 12);
    const DP2: f32 = truncate(PIO2 - DP1 as f64, 12);
    const DP3: f32 = (PIO2 - DP1 as f64 - DP2 as f64) as f32;
    // Moshier's published digits, rounded to f32 here.
    #[allow(clippy::excessive_precision)]
    const S: [f32; 3] = [-1.666_665_461_1e-1, 8.332_160_873_6e-3, -1.951_529_589_1e-4];
    #[allow(clippy::excessive_precision)]
    const C: [f32; 3] = [
        4.166_664_568_298_827e-2,
        -1.388_731_625_493_765e-3,
        2.443_315_711_809_948e-5,
    ];
    let a = x.abs();
    // a * 2/pi is clamped below 2^22, where ROUND32 is exact (and NaN becomes the clamp).
    let y = a * core::f32::consts::FRAC_2_PI;
    let (k, ki) = round_int(if y < 4_194_303.0 { y } else { 4_194_303.0 });
    let r = ((a - k * DP1) - k * DP2) - k * DP3;
    // |x| beyond 2^22 pi/2: r is meaningless; a finite argument that large is out of the
    // domain (see the module docs), inf and NaN give NaN.
    let r = if a.is_finite() { r } else { f32::NAN };
    let z = r * r;
    let s = r + r * z * (S[0] + z * (S[1] + z * S[2]));
    let c = 1.0 - 0.5 * z + z * z * (C[0] + z * (C[1] + z * C[2]));
    let (s, c) = if ki & 1 == 0 { (s, c) } else { (c, s) };
    let sin_neg = (ki & 2 != 0) != x.is_sign_negative();
    let cos_neg = (ki + 1) & 2 != 0;
    (if sin_neg { -s } else { s }, if cos_neg { -c } else { c })
}

/// `asin(x)` in f32: for `|x| <= 1/2`, `x + x z P(z)` with `z = x^2`; above,
/// `pi/2 - 2 asin(sqrt((1 - |x|)/2))` with the same polynomial (pi/2 in two parts). `sqrt` is
/// the caller's (the FPU's where it has one). |x| > 1 and NaN give NaN.
#[inline(always)]
pub fn asin(x: f32, sqrt: impl Fn(f32) -> f32) -> f32 {
    #[allow(clippy::excessive_precision)]
    const P: [f32; 5] = [
        1.666_675_242_2e-1,
        7.495_300_268_6e-2,
        4.547_002_599_8e-2,
        2.418_131_104_9e-2,
        4.216_319_904_8e-2,
    ];
    const PIO2_HI: f32 = core::f32::consts::FRAC_PI_2;
    const PIO2_LO: f32 = (core::f64::consts::FRAC_PI_2 - PIO2_HI as f64) as f32;
    let a = x.abs();
    let big = a > 0.5;
    let z = if big { 0.5 * (1.0 - a) } else { a * a };
    let s = if big { sqrt(z) } else { a };
    let p = z * (P[0] + z * (P[1] + z * (P[2] + z * (P[3] + z * P[4]))));
    let t = s + s * p;
    let r = if big {
        PIO2_HI - (2.0 * t - PIO2_LO)
    } else {
        t
    };
    r.copysign(x)
}

/// `atan(x)` in f32: `|x|` above `tan(3 pi/8)` maps to `pi/2 + atan(-1/|x|)`, above `tan(pi/8)`
/// to `pi/4 + atan((|x| - 1)/(|x| + 1))`; then Moshier's odd polynomial of degree 9 on
/// `|t| <= tan(pi/8)`. atan(+-inf) = +-pi/2, NaN stays NaN.
#[inline(always)]
pub fn atan(x: f32) -> f32 {
    #[allow(clippy::excessive_precision)]
    const P: [f32; 4] = [
        -3.333_294_915_39e-1,
        1.997_771_064_78e-1,
        -1.387_768_560_32e-1,
        8.053_744_495_38e-2,
    ];
    const PIO2_LO: f32 =
        (core::f64::consts::FRAC_PI_2 - core::f32::consts::FRAC_PI_2 as f64) as f32;
    const PIO4_LO: f32 =
        (core::f64::consts::FRAC_PI_4 - core::f32::consts::FRAC_PI_4 as f64) as f32;
    let a = x.abs();
    let (base, lo, t) = if a > 2.414_213_6 {
        (core::f32::consts::FRAC_PI_2, PIO2_LO, -1.0 / a)
    } else if a > 0.414_213_57 {
        (core::f32::consts::FRAC_PI_4, PIO4_LO, (a - 1.0) / (a + 1.0))
    } else {
        (0.0, 0.0, a)
    };
    let z = t * t;
    let p = z * (P[0] + z * (P[1] + z * (P[2] + z * P[3])));
    let r = base + (t + (t * p + lo));
    if x.is_nan() {
        x
    } else {
        r.copysign(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Error of `got` against the f64 value `want`, in units of f32::EPSILON relative to
    /// `max(|want|, floor)` (`floor` 1 gives absolute error below 1 in size, 0 relative error).
    fn eps(got: f32, want: f64, floor: f64) -> f64 {
        (got as f64 - want).abs() / (want.abs().max(floor) * f32::EPSILON as f64)
    }

    /// Log-spaced magnitudes from 1e-38 to `hi`, both signs.
    fn log_sweep(hi: f32, n: usize) -> impl Iterator<Item = f32> {
        let (l0, l1) = (1e-38_f64.ln(), (hi as f64).ln());
        (0..n).flat_map(move |i| {
            let v = (l0 + (l1 - l0) * i as f64 / (n - 1) as f64).exp() as f32;
            [v, -v]
        })
    }

    /// tanh: 2 eps relative (reached 1.33: about three roundings in `-e / (e + 2)` and the
    /// series); exact 0 and -0, +-1 from 9 on and at infinity, NaN for NaN.
    #[test]
    fn tanh_error() {
        let mut worst: f64 = 0.0;
        let dense = (0..200_000).map(|i| (i as f32 - 100_000.0) * 1e-4);
        for x in log_sweep(20.0, 100_000).chain(dense) {
            worst = worst.max(eps(tanh(x), (x as f64).tanh(), 0.0));
        }
        eprintln!("f32 tanh: worst {worst:.2} eps");
        assert!(worst <= 2.0, "{worst}");
        assert_eq!(tanh(0.0).to_bits(), 0.0_f32.to_bits());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0_f32).to_bits());
        assert_eq!(
            [tanh(9.0), tanh(-30.0), tanh(f32::INFINITY)],
            [1.0, -1.0, 1.0]
        );
        assert_eq!(tanh(f32::NEG_INFINITY), -1.0);
        assert!(tanh(f32::NAN).is_nan());
        assert_eq!(tanh(1e-40), 1e-40); // subnormal: tanh x = x
    }

    /// sin and cos: 1 eps absolute where the value is below 1 in size (reached 0.74) for
    /// |x| <= 6434, dense; 1.5e-6 absolute up to 1e5 (outside the stated domain: reached 9.6e-7,
    /// the first two parts of pi/2 times k are no longer exact); sin(+-0) = +-0,
    /// cos 0 = 1; NaN for inf and NaN.
    #[test]
    fn sin_cos_error() {
        let mut worst: f64 = 0.0;
        let dense = (0..400_000).map(|i| (i as f32 - 200_000.0) * 0.0321);
        for x in log_sweep(6434.0, 50_000).chain(dense) {
            let (s, c) = sin_cos(x);
            let (ws, wc) = (x as f64).sin_cos();
            worst = worst.max(eps(s, ws, 1.0)).max(eps(c, wc, 1.0));
        }
        eprintln!("f32 sin_cos: worst {worst:.2} eps absolute");
        assert!(worst <= 1.0, "{worst}");
        let mut far: f64 = 0.0;
        for i in 0..100_000 {
            let x = 6434.0 + i as f32 * 0.9357;
            let (s, c) = sin_cos(x);
            let (ws, wc) = (x as f64).sin_cos();
            far = far.max((s as f64 - ws).abs()).max((c as f64 - wc).abs());
        }
        eprintln!("f32 sin_cos beyond 6434 up to 1e5: worst {far:.2e} absolute");
        assert!(far <= 1.5e-6, "{far:e}");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0_f32).to_bits());
        for x in [f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan(), "{x}");
        }
    }

    /// asin: 2.5 eps relative on [-1, 1] (reached 2.18 just above 1/2, where `pi/2 - 2t`
    /// rounds a result near 0.52 at the ulp of 1.05), with the correctly rounded square root;
    /// asin(+-1) = +-pi/2 rounded, asin(-0) = -0, NaN beyond 1 in size and for NaN.
    #[test]
    fn asin_error() {
        let mut worst: f64 = 0.0;
        let dense = (0..=400_000).map(|i| (i as f32 - 200_000.0) / 200_000.0);
        for x in log_sweep(1.0, 50_000).chain(dense) {
            worst = worst.max(eps(asin(x, f32::sqrt), (x as f64).asin(), 0.0));
        }
        eprintln!("f32 asin: worst {worst:.2} eps");
        assert!(worst <= 2.5, "{worst}");
        assert_eq!(asin(1.0, f32::sqrt), core::f32::consts::FRAC_PI_2);
        assert_eq!(asin(-1.0, f32::sqrt), -core::f32::consts::FRAC_PI_2);
        assert_eq!(asin(-0.0, f32::sqrt).to_bits(), (-0.0_f32).to_bits());
        for x in [1.000_001, -2.0, f32::INFINITY, f32::NAN] {
            assert!(asin(x, f32::sqrt).is_nan(), "{x}");
        }
    }

    /// atan: 2 eps relative (reached 1.15) from 1e-38 to 1e38; +-pi/2 at infinity, -0 stays
    /// -0, NaN for NaN.
    #[test]
    fn atan_error() {
        let mut worst: f64 = 0.0;
        let dense = (0..400_000).map(|i| (i as f32 - 200_000.0) * 1e-4);
        for x in log_sweep(1e38, 100_000).chain(dense) {
            worst = worst.max(eps(atan(x), (x as f64).atan(), 0.0));
        }
        eprintln!("f32 atan: worst {worst:.2} eps");
        assert!(worst <= 2.0, "{worst}");
        assert_eq!(atan(f32::INFINITY), core::f32::consts::FRAC_PI_2);
        assert_eq!(atan(f32::NEG_INFINITY), -core::f32::consts::FRAC_PI_2);
        assert_eq!(atan(-0.0).to_bits(), (-0.0_f32).to_bits());
        assert!(atan(f32::NAN).is_nan());
    }
}
