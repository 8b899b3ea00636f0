//! The scalar abstraction that every kinematics and dynamics algorithm is written over.
//!
//! The algorithms of this crate are written once, generic over [`Scalar`], and run on
//! `f64` (the generic run-time path), on `f32`, and on the symbolic expression type of
//! `udq-codegen`, which traces them to emit straight-line robot-specific code. The trait
//! therefore only asks for operations that can be traced: field arithmetic, `sin`, `cos`
//! and `sqrt`. Nothing here may branch on a value.
//!
//! Operations that must look at values (comparisons, `atan2`, small-angle branches in the
//! dual quaternion logarithm) live in [`Real`], which only concrete floating-point types
//! implement.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A scalar the algorithms can be evaluated or traced with.
pub trait Scalar:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// The constant `c` (URDF parameters enter the algorithms through here).
    fn from_f64(c: f64) -> Self;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn sqrt(self) -> Self;

    /// `(sin x, cos x)`; a tracer may compute both from one call.
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        (self.sin(), self.cos())
    }
    /// `sin_cos` of every entry: generated code computes all its joint angles' sines and
    /// cosines in one call, which a concrete type may vectorise. The default maps
    /// [`Scalar::sin_cos`]; any override must give the same values.
    #[inline(always)]
    fn sin_cos_array<const N: usize>(x: [Self; N]) -> ([Self; N], [Self; N]) {
        let sc = x.map(Self::sin_cos);
        (sc.map(|p| p.0), sc.map(|p| p.1))
    }
    #[inline(always)]
    fn zero() -> Self {
        Self::from_f64(0.0)
    }
    #[inline(always)]
    fn one() -> Self {
        Self::from_f64(1.0)
    }
    /// `2 x`, written as an addition (exact, and one op when traced).
    #[inline(always)]
    fn twice(self) -> Self {
        self + self
    }
    /// `self b + c`. Generated code writes every product that feeds a sum this way:
    /// `f64` and `f32` make it one fused multiply-add where the target has the
    /// instruction (one rounding instead of two) and the plain expression where it has
    /// not; the default (and the tracer) is the plain expression. The traced algorithms
    /// do not call it; the dense kernels that generated code calls
    /// ([`algebra::dense`](crate::algebra::dense)) do.
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        self * b + c
    }
    /// The slice as `f64`, for a scalar that is one `f64` in memory whose arithmetic is
    /// `f64`'s (`f64`, and the FMA kernels' one-lane scalar, whose `mul_add` alone
    /// differs); `None` for every other (lanes, the tracer, `f32`). Lets a runtime kernel
    /// that does not call `mul_add` pack such values into vector lanes itself
    /// ([`derivative_sweep`](crate::dynamics::sweep::derivative_sweep) packs the joints of
    /// one state), with the same operations and so the same values.
    #[inline(always)]
    fn as_f64_mut(x: &mut [Self]) -> Option<&mut [f64]> {
        let _ = x;
        None
    }
}

/// A concrete floating-point scalar: adds what needs the value (comparisons, `atan2`).
pub trait Real: Scalar + PartialOrd {
    fn atan2(self, x: Self) -> Self;
    fn atan(self) -> Self;
    fn abs(self) -> Self;
    fn is_finite(self) -> bool;
    fn to_f64(self) -> f64;
    /// Machine epsilon of the type.
    fn epsilon() -> Self;
}

/// `a b + c`: one fused multiply-add where the target has the instruction (the compiler
/// may not fuse `a * b + c` by itself, since that changes the rounding), the plain
/// expression where it has not (there `mul_add` would be a slow library call). For the
/// controller's dense linear algebra, not for traced algorithms.
#[inline(always)]
pub fn fma(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(all(target_feature = "fma", feature = "std"))]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(all(target_feature = "fma", feature = "std")))]
    {
        a * b + c
    }
}

/// The elementary functions: std's where the crate has std, the `libm` crate's (pure
/// Rust, `no_std`) where it has not. Both are correctly rounded to within an ulp, not
/// necessarily bit-identical to each other.
mod math {
    #[cfg(feature = "std")]
    macro_rules! forward {
        ($($f:ident: $t:ty => $std:ident, $libm:ident;)*) => {
            $(#[inline(always)] pub fn $f(x: $t) -> $t { <$t>::$std(x) })*
        };
    }
    #[cfg(not(feature = "std"))]
    macro_rules! forward {
        ($($f:ident: $t:ty => $std:ident, $libm:ident;)*) => {
            $(#[inline(always)] pub fn $f(x: $t) -> $t { libm::$libm(x) })*
        };
    }
    forward! {
        sin64: f64 => sin, sin;
        cos64: f64 => cos, cos;
        sqrt64: f64 => sqrt, sqrt;
        atan64: f64 => atan, atan;
        sin32: f32 => sin, sinf;
        cos32: f32 => cos, cosf;
        sqrt32: f32 => sqrt, sqrtf;
        atan32: f32 => atan, atanf;
    }
    #[cfg(feature = "std")]
    #[inline(always)]
    pub fn atan2_64(y: f64, x: f64) -> f64 {
        y.atan2(x)
    }
    #[cfg(not(feature = "std"))]
    #[inline(always)]
    pub fn atan2_64(y: f64, x: f64) -> f64 {
        libm::atan2(y, x)
    }
    #[cfg(feature = "std")]
    #[inline(always)]
    pub fn atan2_32(y: f32, x: f32) -> f32 {
        y.atan2(x)
    }
    #[cfg(not(feature = "std"))]
    #[inline(always)]
    pub fn atan2_32(y: f32, x: f32) -> f32 {
        libm::atan2f(y, x)
    }
}

/// `|x|` by clearing the sign bit (core has no `f64::abs` on every toolchain udq supports).
#[inline(always)]
fn abs64(x: f64) -> f64 {
    f64::from_bits(x.to_bits() & !(1 << 63))
}

#[inline(always)]
fn abs32(x: f32) -> f32 {
    f32::from_bits(x.to_bits() & !(1 << 31))
}

/// `(sin x, cos x)` for `f64`: Cody-Waite reduction by pi/2 (three-part constant, exact
/// for |x| < 2^19 pi/2) and fdlibm's minimax kernels on |r| <= pi/4 (sine to r^13, cosine
/// to r^14: polynomial error below 2^-58 there), so the result is within 2 ulps of libm's
/// (`lanes::tests::lane_sin_cos_within_ulps_of_libm`). About twice as fast as libm's
/// separate `sin` and `cos`; used by every algorithm (generic and generated alike). Large
/// or non-finite arguments go to libm.
#[inline]
pub fn sin_cos_f64(x: f64) -> (f64, f64) {
    sin_cos_one_by(x, sin_cos_kernel)
}

/// `(sin x, cos x)` by `kernel` (the fast kernel on some scalar: [`sin_cos_f64`]'s, or
/// the fused one of the lane and FMA kernels) where |x| is below the kernel's range, by
/// libm elsewhere (large or not finite).
#[doc(hidden)]
#[inline(always)]
pub fn sin_cos_one_by(x: f64, kernel: impl Fn(f64) -> (f64, f64)) -> (f64, f64) {
    if abs64(x).partial_cmp(&SIN_COS_RANGE) != Some(core::cmp::Ordering::Less) {
        return (math::sin64(x), math::cos64(x));
    }
    kernel(x)
}

/// The entries of `x` outside the fast kernel's range (|x| >= 8e5, or not finite) get
/// libm's sine and cosine in `s` and `c`; the others are left as they are. What a lane
/// type's `sin_cos_array` calls after running its vector kernel on every lane, where some
/// lane is out of range: out of line and cold, so that the lane kernels carry one call
/// and not a second kernel for that case.
#[doc(hidden)]
#[cold]
#[inline(never)]
pub fn patch_out_of_range(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    for ((&x, s), c) in x.iter().zip(s).zip(c) {
        // [`sin_cos_one_by`]'s choice, with the kernel's value already at hand
        let kernel = (*s, *c);
        (*s, *c) = sin_cos_one_by(x, |_| kernel);
    }
}

/// Arguments below this magnitude take the fast kernel.
const SIN_COS_RANGE: f64 = 8.0e5;

/// [`sin_cos_f64`] of every entry, written branch-free so that the compiler vectorises it
/// (the quadrant is read from the bits of the rounded multiple of pi/2 and applied by sign
/// and swap masks); the same arithmetic per entry, so the same values. Inlined always,
/// so that a lane kernel compiles it with its own vector instructions.
#[inline(always)]
pub fn sin_cos_f64_array<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    sin_cos_array_by(x, sin_cos_kernel)
}

/// [`sin_cos_one_by`] of every entry, in blocks that the compiler vectorises when every
/// entry is in the kernel's range (`kernel` an `#[inline(always)]` function, so that it
/// is compiled with its caller's instructions).
#[doc(hidden)]
#[inline(always)]
pub fn sin_cos_array_by<const N: usize>(
    x: [f64; N],
    kernel: impl Fn(f64) -> (f64, f64) + Copy,
) -> ([f64; N], [f64; N]) {
    if !sin_cos_in_range(&x) {
        let mut s = [0.0; N];
        let mut c = [0.0; N];
        for i in 0..N {
            (s[i], c[i]) = sin_cos_one_by(x[i], kernel);
        }
        return (s, c);
    }
    let mut s = [0.0; N];
    let mut c = [0.0; N];
    let mut start = 0;
    while start < N {
        let len = (N - start).min(SIN_COS_BLOCK);
        // a whole block even for a short tail (padded with zeros, results dropped): LLVM
        // vectorises a loop of 8 whole, but a loop of 7 or 6 into a 4-wide part and a
        // scalar tail, three times slower on an AVX-512 machine (47 ns against 16 for
        // Baxter's seven angles)
        let mut block = [0.0; SIN_COS_BLOCK];
        block[..len].copy_from_slice(&x[start..start + len]);
        let (sb, cb) = sin_cos_block(block, kernel);
        s[start..start + len].copy_from_slice(&sb[..len]);
        c[start..start + len].copy_from_slice(&cb[..len]);
        start += len;
    }
    (s, c)
}

/// The block [`sin_cos_f64_array`] works in: 8 entries, one AVX-512 vector or two AVX2
/// ones.
const SIN_COS_BLOCK: usize = 8;

#[inline(always)]
fn sin_cos_block(
    x: [f64; SIN_COS_BLOCK],
    kernel: impl Fn(f64) -> (f64, f64),
) -> ([f64; SIN_COS_BLOCK], [f64; SIN_COS_BLOCK]) {
    let mut s = [0.0; SIN_COS_BLOCK];
    let mut c = [0.0; SIN_COS_BLOCK];
    for i in 0..SIN_COS_BLOCK {
        let (si, ci) = kernel(x[i]);
        s[i] = si;
        c[i] = ci;
    }
    (s, c)
}

/// The argument reduction and the two polynomials of the fast `sin_cos`, written once for
/// `f64` and for the lane types: returns `(shifted, s, c)`, where the low two
/// bits of `shifted` are the quadrant `n mod 4` and `(s, c)` are the sine and cosine of
/// the reduced argument `r = x - n pi/2`, |r| <= pi/4. Cody-Waite reduction by pi/2
/// (three-part constant, exact for |x| < 2^19 pi/2); the minimax kernels of fdlibm's
/// `__kernel_sin` and `__kernel_cos` (sine to r^13, cosine to r^14, polynomial error below
/// 2^-58 on |r| <= pi/4). The quadrant is applied by [`apply_quadrant`] (bits of `f64`)
/// or by the lane type (vector integer masks).
///
/// The polynomials are multiply-adds of `S` ([`Scalar::mul_add`]): fused for the lane
/// types and the FMA kernels' one-lane scalar (so that a batch and a single call give the
/// same bits), and for `f64` where the build has FMA; `a * b + c` for `f64` elsewhere. The
/// reduction is unfused everywhere.
#[doc(hidden)]
#[inline(always)]
#[allow(clippy::excessive_precision)]
pub fn sin_cos_reduced<S: Scalar>(x: S) -> (S, S, S) {
    let k = S::from_f64;
    // pi/2 = P1 + P2 + P3, P1 and P2 with 33 significant bits (n * P1, n * P2 exact).
    const P1: f64 = 1.570_796_326_734_125_614_17e0;
    const P2: f64 = 6.077_100_506_303_965_976_60e-11;
    const P3: f64 = 2.022_266_248_711_166_455_80e-21;
    // round to nearest by the 1.5 * 2^52 trick (f64::round is a libm call on baseline
    // x86-64); the low bits of the shifted value are n mod 4, also for negative n
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let shifted = x * k(core::f64::consts::FRAC_2_PI) + k(ROUND);
    let n = shifted - k(ROUND);
    let r = ((x - n * k(P1)) - n * k(P2)) - n * k(P3);
    let z = r * r;
    // sin r = r + r z P(z), cos r = 1 - z/2 + z^2 Q(z), P and Q of degree 5 in z,
    // evaluated by Estrin's scheme (pairs, then pairs with z^2, then z^4): three
    // dependent multiply-adds instead of Horner's five. The sine's and cosine's chains are
    // the first thing every generated function waits for. The coefficients are fdlibm's
    // (k_sin.c S1-S6, k_cos.c C1-C6), which carry this notice:
    //   Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
    //   Developed at SunPro, a Sun Microsystems, Inc. business.
    //   Permission to use, copy, modify, and distribute this software is freely granted,
    //   provided that this notice is preserved.
    // They replace Taylor polynomials of degree 7 in z (truncation error below 1e-19),
    // with the same accuracy against libm (within 2 ulps over +-3.2, +-20 and +-1000 rad,
    // 4 million points each) and four fewer multiply-adds per sine and cosine pair.
    let z2 = z * z;
    let z4 = z2 * z2;
    let p = estrin(
        z,
        z2,
        z4,
        [
            -1.666_666_666_666_663_2e-1,
            8.333_333_333_322_49e-3,
            -1.984_126_982_985_795e-4,
            2.755_731_370_707_006_8e-6,
            -2.505_076_025_340_686_3e-8,
            1.589_690_995_211_55e-10,
        ],
    );
    let q = estrin(
        z,
        z2,
        z4,
        [
            4.166_666_666_666_660_2e-2,
            -1.388_888_888_887_411e-3,
            2.480_158_728_947_673e-5,
            -2.755_731_435_139_066_3e-7,
            2.087_572_321_298_175e-9,
            -1.135_964_755_778_819_5e-11,
        ],
    );
    let s = (r * z).mul_add(p, r);
    let c = z2.mul_add(q, k(1.0) - k(0.5) * z);
    (shifted, s, c)
}

/// `a0 + a1 z + ... + a5 z^5` by Estrin's scheme, given `z^2` and `z^4`. A function
/// inlined always, not a closure: a default build's lane kernels are compiled with
/// target features that a closure would not have, and it would stay a call there.
#[inline(always)]
fn estrin<S: Scalar>(z: S, z2: S, z4: S, a: [f64; 6]) -> S {
    let k = S::from_f64;
    let b0 = z.mul_add(k(a[1]), k(a[0]));
    let b1 = z.mul_add(k(a[3]), k(a[2]));
    let b2 = z.mul_add(k(a[5]), k(a[4]));
    z4.mul_add(b2, z2.mul_add(b1, b0))
}

#[inline(always)]
fn sin_cos_kernel(x: f64) -> (f64, f64) {
    let (shifted, s, c) = sin_cos_reduced(x);
    apply_quadrant(shifted, s, c)
}

/// The sine and cosine of `x` from [`sin_cos_reduced`]'s `(shifted, s, c)`, by the
/// quadrant in the low bits of `shifted`, branch-free.
#[doc(hidden)]
#[inline(always)]
pub fn apply_quadrant(shifted: f64, s: f64, c: f64) -> (f64, f64) {
    let quadrant = shifted.to_bits() & 3;
    // quadrant 0: (s, c); 1: (c, -s); 2: (-s, -c); 3: (-c, s)
    let swap = 0u64.wrapping_sub(quadrant & 1); // all ones when odd
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let first = (sb & !swap) | (cb & swap);
    let second = (cb & !swap) | (sb & swap);
    let sin_sign = (quadrant & 2) << 62;
    let cos_sign = ((quadrant + 1) & 2) << 62;
    (
        f64::from_bits(first ^ sin_sign),
        f64::from_bits(second ^ cos_sign),
    )
}

/// Whether every entry is within the fast `sin_cos` kernel's range (and finite). Without
/// an early exit: the compares of all entries are one vector compare and no branch per
/// entry (the lane kernels check every lane of every joint angle).
#[doc(hidden)]
#[inline(always)]
pub fn sin_cos_in_range(x: &[f64]) -> bool {
    all_abs_below(x, SIN_COS_RANGE)
}

/// Whether `|v| < limit` for every entry (`limit` positive, or infinity: then it is
/// "every entry finite"), NaN failing. For non-negative doubles the order of the bit
/// patterns is the order of the values (NaN's above infinity's), so `limit_bits - 1 -
/// |v|_bits` has its sign bit set exactly when the entry fails; those are ORed, without
/// an early exit, so the loop vectorises with independent accumulators. (`fold(true,
/// |ok, v| ok & test(v))` compiled to one chain of masked compares, each waiting for the
/// last: 15 % of a batched `rnea` on AVX-512.)
#[doc(hidden)]
#[inline(always)]
pub fn all_abs_below(x: &[f64], limit: f64) -> bool {
    const ABS: u64 = !(1 << 63);
    let below = limit.to_bits() - 1;
    let failed = x
        .iter()
        .fold(0u64, |acc, v| acc | below.wrapping_sub(v.to_bits() & ABS));
    failed >> 63 == 0
}

macro_rules! impl_float {
    ($t:ty, $sin:path, $cos:path, $sqrt:path, $atan:path, $atan2:path, $abs:path, $sc:expr, $sca:expr $(, $as64:ident)?) => {
        impl Scalar for $t {
            $(
            #[inline(always)]
            fn $as64(x: &mut [Self]) -> Option<&mut [f64]> {
                Some(x)
            }
            )?
            #[inline(always)]
            fn from_f64(c: f64) -> Self {
                c as $t
            }
            #[inline(always)]
            fn sin(self) -> Self {
                $sin(self)
            }
            #[inline(always)]
            fn cos(self) -> Self {
                $cos(self)
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                $sqrt(self)
            }
            #[inline(always)]
            fn sin_cos(self) -> (Self, Self) {
                $sc(self)
            }
            #[inline(always)]
            fn sin_cos_array<const N: usize>(x: [Self; N]) -> ([Self; N], [Self; N]) {
                $sca(x)
            }
            #[inline(always)]
            fn mul_add(self, b: Self, c: Self) -> Self {
                #[cfg(all(target_feature = "fma", feature = "std"))]
                {
                    <$t>::mul_add(self, b, c)
                }
                #[cfg(not(all(target_feature = "fma", feature = "std")))]
                {
                    self * b + c
                }
            }
        }
        impl Real for $t {
            #[inline(always)]
            fn atan2(self, x: Self) -> Self {
                $atan2(self, x)
            }
            #[inline(always)]
            fn atan(self) -> Self {
                $atan(self)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                $abs(self)
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            #[inline(always)]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline(always)]
            fn epsilon() -> Self {
                <$t>::EPSILON
            }
        }
    };
}
impl_float!(
    f64,
    math::sin64,
    math::cos64,
    math::sqrt64,
    math::atan64,
    math::atan2_64,
    abs64,
    sin_cos_f64,
    sin_cos_f64_array,
    as_f64_mut
);
impl_float!(
    f32,
    math::sin32,
    math::cos32,
    math::sqrt32,
    math::atan32,
    math::atan2_32,
    abs32,
    |x: f32| (math::sin32(x), math::cos32(x)),
    |x: [f32; N]| {
        let sc = x.map(|v| (math::sin32(v), math::cos32(v)));
        (sc.map(|p| p.0), sc.map(|p| p.1))
    }
);

#[cfg(test)]
mod tests {
    use super::{all_abs_below, sin_cos_f64, SIN_COS_RANGE};

    #[test]
    fn all_abs_below_is_the_strict_bound_of_every_entry() {
        let lim = SIN_COS_RANGE;
        let below = f64::from_bits(lim.to_bits() - 1);
        for ok in [[0.0, -0.0, 5e-324, below], [-below, 1.0, -3.0, 7e5]] {
            assert!(all_abs_below(&ok, lim) && all_abs_below(&ok, f64::INFINITY));
        }
        for bad in [
            lim,
            -lim,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
        ] {
            for at in 0..4 {
                let mut x = [0.5, -below, 2.0, 0.0];
                x[at] = bad;
                assert!(!all_abs_below(&x, lim), "{bad} at {at}");
                assert_eq!(all_abs_below(&x, f64::INFINITY), bad.is_finite(), "{bad}");
            }
        }
        assert!(all_abs_below(&[], lim));
    }

    #[test]
    fn fast_sin_cos_matches_libm_to_rounding() {
        let mut worst: f64 = 0.0;
        let mut x = -40.0;
        while x < 40.0 {
            let (s, c) = sin_cos_f64(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            x += 0.000_731;
        }
        assert!(worst < 3e-16, "{worst:e}");
        // the array form gives the same bits, on both sides of the fast range
        let xs = [-7.1, -1.0, 0.0, 0.3, 2.2, 3.9, 5.5, 1e6];
        let (s, c) = super::sin_cos_f64_array(xs);
        let (s2, c2) = super::sin_cos_f64_array([-7.1, -1.0, 0.0, 0.3, 2.2, 3.9, 5.5]);
        for (i, &x) in xs.iter().enumerate() {
            assert_eq!((s[i], c[i]), sin_cos_f64(x));
            if i < 7 {
                assert_eq!((s2[i], c2[i]), sin_cos_f64(x));
            }
        }
        for x in [
            0.0,
            -0.0,
            1e-300,
            core::f64::consts::FRAC_PI_2,
            1e6,
            -3e7,
            f64::NAN,
            f64::INFINITY,
        ] {
            let (s, c) = sin_cos_f64(x);
            let (ls, lc) = (x.sin(), x.cos());
            assert!(
                (s - ls).abs() < 1e-15 || (s.is_nan() && ls.is_nan()),
                "{x}: {s} vs {ls}"
            );
            assert!((c - lc).abs() < 1e-15 || (c.is_nan() && lc.is_nan()), "{x}");
        }
    }
}
