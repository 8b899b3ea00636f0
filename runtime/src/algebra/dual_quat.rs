//! Dual numbers, dual quaternions, unit dual quaternions (poses) and pure dual
//! quaternions (twists, screws, spatial accelerations): the algebra of section 2.2 of
//! Chandra, Corrales-Ramon and Mezouar, "Resolved-Acceleration Control of Serial Robotic
//! Manipulators Using Unit Dual Quaternions", IFAC World Congress 2020 ("the paper").
//!
//! Conventions (those of `tests/data/README.md`): Hamilton quaternions, scalar first; a
//! pose with rotation `r` and translation `t` (base coordinates) is `x = r + eps (1/2) t r`;
//! a twist is the pure dual quaternion `w + eps v0` with `w` the angular velocity and `v0`
//! the velocity of the body point at the base origin, so that `x_dot = (1/2) xi x`.

use super::quat::Quat;
use super::vec3::{Mat3, Vec3};
use crate::scalar::{Real, Scalar};
use core::ops::{Add, Mul, Neg, Sub};

/// A dual number `re + eps du` with `eps^2 = 0`; the norm of a dual quaternion is one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualNumber<S> {
    pub re: S,
    pub du: S,
}

/// A dual quaternion `r + eps d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualQuat<S> {
    pub r: Quat<S>,
    pub d: Quat<S>,
}

/// A pure dual quaternion `a + eps b` (both parts pure quaternions, stored as 3-vectors).
///
/// It is the Plücker form of a twist `w + eps v0`, a joint screw `s`, a spatial
/// acceleration, or a line `l + eps m`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PureDualQuat<S> {
    /// The primary (angular) part.
    pub re: Vec3<S>,
    /// The dual (linear, moment) part.
    pub du: Vec3<S>,
}

/// A twist of a rigid body: angular velocity and the velocity of the body point at the
/// base origin, as a pure dual quaternion.
pub type Twist<S> = PureDualQuat<S>;

/// A unit dual quaternion: a rigid displacement (pose).
///
/// The type keeps `|r| = 1` and `r . d = 0` (up to rounding): it can only be built from a
/// rotation and a translation, by normalising a dual quaternion, by `exp` of a pure dual
/// quaternion, or by products and conjugates of unit dual quaternions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitDualQuat<S>(DualQuat<S>);

/// Why a dual quaternion could not be normalised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NormalizeError {
    Degenerate,
}

impl core::fmt::Display for NormalizeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(
            "the primary part of the dual quaternion is zero (or not finite): no rotation to normalise",
        )
    }
}

impl core::error::Error for NormalizeError {}

impl<S: Scalar> DualNumber<S> {
    #[inline(always)]
    pub fn new(re: S, du: S) -> Self {
        Self { re, du }
    }
}

impl<S: Scalar> DualQuat<S> {
    #[inline(always)]
    pub fn new(r: Quat<S>, d: Quat<S>) -> Self {
        Self { r, d }
    }
    #[inline(always)]
    pub fn from_array(a: [S; 8]) -> Self {
        Self {
            r: Quat::new(a[0], a[1], a[2], a[3]),
            d: Quat::new(a[4], a[5], a[6], a[7]),
        }
    }
    #[inline(always)]
    pub fn to_array(self) -> [S; 8] {
        let (r, d) = (self.r.to_array(), self.d.to_array());
        [r[0], r[1], r[2], r[3], d[0], d[1], d[2], d[3]]
    }
    /// The classical conjugate `x* = r* + eps d*` (the one of eq 11 and 25).
    #[inline(always)]
    pub fn conj(self) -> Self {
        Self {
            r: self.r.conj(),
            d: self.d.conj(),
        }
    }
    /// The squared norm `x x* = |r|^2 + eps 2 r.d`, a dual number.
    #[inline(always)]
    pub fn norm_squared(self) -> DualNumber<S> {
        DualNumber::new(self.r.norm_squared(), self.r.dot(self.d).twice())
    }
    /// The dual-number norm `|x| = sqrt(x x*) = |r| + eps (r.d) / |r|`.
    #[inline(always)]
    pub fn norm(self) -> DualNumber<S> {
        let n = self.r.norm_squared().sqrt();
        DualNumber::new(n, self.r.dot(self.d) / n)
    }
    #[inline(always)]
    pub fn scale(self, s: S) -> Self {
        Self {
            r: self.r.scale(s),
            d: self.d.scale(s),
        }
    }
}

impl<S: Real> DualQuat<S> {
    /// The unit dual quaternion `x / |x|` (dual-number division), which also removes the
    /// part of `d` along `r`: the result satisfies `r.d = 0` exactly up to rounding.
    pub fn normalize(self) -> Result<UnitDualQuat<S>, NormalizeError> {
        let n2 = self.r.norm_squared();
        if n2.partial_cmp(&S::zero()) != Some(core::cmp::Ordering::Greater)
            || !n2.is_finite()
            || self.d.to_array().iter().any(|e| !e.is_finite())
        {
            return Err(NormalizeError::Degenerate);
        }
        let n = n2.sqrt();
        let inv = S::one() / n;
        let r = self.r.scale(inv);
        let d = self.d.scale(inv);
        // x/|x| = (r + eps d)(1 - eps (r.d)) for |r| = 1: d' = d - (r.d) r.
        let rd = r.dot(d);
        Ok(UnitDualQuat(DualQuat::new(r, d - r.scale(rd))))
    }
}

impl<S: Scalar> Mul for DualQuat<S> {
    type Output = Self;
    /// `(r1 + eps d1)(r2 + eps d2) = r1 r2 + eps (r1 d2 + d1 r2)`.
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Self {
            r: self.r * o.r,
            d: self.r * o.d + self.d * o.r,
        }
    }
}
impl<S: Scalar> Add for DualQuat<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.r + o.r, self.d + o.d)
    }
}
impl<S: Scalar> Sub for DualQuat<S> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.r - o.r, self.d - o.d)
    }
}

impl<S: Scalar> PureDualQuat<S> {
    #[inline(always)]
    pub fn new(re: Vec3<S>, du: Vec3<S>) -> Self {
        Self { re, du }
    }
    #[inline(always)]
    pub fn zero() -> Self {
        Self::new(Vec3::zeros(), Vec3::zeros())
    }
    /// `[re_x, re_y, re_z, du_x, du_y, du_z]`: the 6-vector layout of the Jacobian rows.
    #[inline(always)]
    pub fn to_array(self) -> [S; 6] {
        [
            self.re.x, self.re.y, self.re.z, self.du.x, self.du.y, self.du.z,
        ]
    }
    #[inline(always)]
    pub fn from_array(a: [S; 6]) -> Self {
        Self::new(Vec3::new(a[0], a[1], a[2]), Vec3::new(a[3], a[4], a[5]))
    }
    #[inline(always)]
    pub fn from_f64(a: [f64; 6]) -> Self {
        Self::from_array(a.map(S::from_f64))
    }
    /// As a general dual quaternion (zero scalar parts).
    #[inline(always)]
    pub fn to_dual_quat(self) -> DualQuat<S> {
        DualQuat::new(Quat::pure(self.re), Quat::pure(self.du))
    }
    #[inline(always)]
    pub fn scale(self, s: S) -> Self {
        Self::new(self.re.scale(s), self.du.scale(s))
    }
    /// The `vec` cross operation of eq 12, `(a b - b a) / 2` for pure dual quaternions:
    /// `(a_r x b_r) + eps (a_r x b_d + a_d x b_r)`. It is the spatial (motion) cross
    /// product of two twists.
    #[inline(always)]
    pub fn cross(self, b: Self) -> Self {
        Self::new(
            self.re.cross(b.re),
            self.re.cross(b.du) + self.du.cross(b.re),
        )
    }
    /// The reciprocal product `a.b_d + a_d.b` (power of a wrench on a twist, or the
    /// condition for two lines to meet).
    #[inline(always)]
    pub fn reciprocal(self, b: Self) -> S {
        self.re.dot(b.du) + self.du.dot(b.re)
    }
    #[inline(always)]
    pub fn map<T>(self, mut f: impl FnMut(S) -> T) -> PureDualQuat<T> {
        PureDualQuat {
            re: self.re.map(&mut f),
            du: self.du.map(&mut f),
        }
    }
}

impl<S: Scalar> Add for PureDualQuat<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.du + o.du)
    }
}
impl<S: Scalar> Sub for PureDualQuat<S> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.du - o.du)
    }
}
impl<S: Scalar> Neg for PureDualQuat<S> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.re, -self.du)
    }
}

impl<S: Scalar> UnitDualQuat<S> {
    #[inline(always)]
    pub fn identity() -> Self {
        Self(DualQuat::new(Quat::identity(), Quat::zero()))
    }
    /// `x = r + eps (1/2) t r` for a unit quaternion `r` and a translation `t`.
    ///
    /// `r` must be a unit quaternion; nothing checks it here, because the function is also
    /// traced symbolically. Use [`UnitDualQuat::from_rotation_translation_checked`] for
    /// values that come from outside.
    #[inline(always)]
    pub fn from_rotation_translation(r: Quat<S>, t: Vec3<S>) -> Self {
        let half = S::from_f64(0.5);
        Self(DualQuat::new(r, Quat::pure(t.scale(half)) * r))
    }
    /// The pure rotation `x = r`.
    #[inline(always)]
    pub fn from_rotation(r: Quat<S>) -> Self {
        Self(DualQuat::new(r, Quat::zero()))
    }
    /// Wraps a dual quaternion that is unit by construction, unchecked (used for closed
    /// forms such as the exponential of a joint screw, and by generated code).
    #[inline(always)]
    pub fn new_unchecked(x: DualQuat<S>) -> Self {
        Self(x)
    }
    #[inline(always)]
    pub fn as_dual_quat(&self) -> &DualQuat<S> {
        &self.0
    }
    #[inline(always)]
    pub fn into_inner(self) -> DualQuat<S> {
        self.0
    }
    #[inline(always)]
    pub fn rotation(&self) -> Quat<S> {
        self.0.r
    }
    /// The translation `t = 2 d r*` (vector part).
    #[inline(always)]
    pub fn translation(&self) -> Vec3<S> {
        let t = self.0.d * self.0.r.conj();
        t.v.twice()
    }
    /// The classical conjugate, which for a unit dual quaternion is the inverse.
    #[inline(always)]
    pub fn conj(self) -> Self {
        Self(self.0.conj())
    }
    /// The adjoint `Ad(x) xi = x xi x*` of eq 11, evaluated in closed form as
    /// `R a + eps (R b + t x R a)` (two rotations and a cross product instead of two dual
    /// quaternion products). It maps a twist, screw or line from the frame `x` describes
    /// into the reference frame.
    #[inline(always)]
    pub fn ad(&self, xi: PureDualQuat<S>) -> PureDualQuat<S> {
        let r = self.0.r;
        let ra = r.rotate(xi.re);
        PureDualQuat::new(ra, r.rotate(xi.du) + self.translation().cross(ra))
    }
    /// `Ad(x) xi` as the literal product `x xi x*` (eq 11); [`Self::ad`] is the fast form.
    #[inline(always)]
    pub fn ad_product(&self, xi: PureDualQuat<S>) -> DualQuat<S> {
        self.0 * xi.to_dual_quat() * self.0.conj()
    }
    /// The point `p` moved by this displacement, `R p + t` (equivalently
    /// `x (1 + eps p) x^` with the dual conjugate).
    #[inline(always)]
    pub fn transform_point(&self, p: Vec3<S>) -> Vec3<S> {
        self.0.r.rotate(p) + self.translation()
    }
    /// The line with Plücker coordinates `l + eps m` moved by this displacement
    /// (`Ad(x)` on the line).
    #[inline(always)]
    pub fn transform_line(&self, line: PureDualQuat<S>) -> PureDualQuat<S> {
        self.ad(line)
    }
    /// The rotation matrix of the primary part.
    #[inline(always)]
    pub fn rotation_matrix(&self) -> Mat3<S> {
        self.0.r.to_rotation_matrix()
    }
    /// `-x`: the same pose (the two equilibria of the unit dual quaternion group).
    #[inline(always)]
    pub fn negated(self) -> Self {
        Self(self.0.scale(-S::one()))
    }
    #[inline(always)]
    pub fn to_array(self) -> [S; 8] {
        self.0.to_array()
    }
    #[inline(always)]
    pub fn map<T: Scalar>(self, mut f: impl FnMut(S) -> T) -> UnitDualQuat<T> {
        UnitDualQuat(DualQuat::new(self.0.r.map(&mut f), self.0.d.map(f)))
    }
}

impl<S: Scalar> Mul for UnitDualQuat<S> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Self(self.0 * o.0)
    }
}

/// The screw parameters of a rigid displacement (Chasles): a rotation by `theta` about the
/// line `l + eps m` combined with a translation `d` along it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScrewParameters<S> {
    pub theta: S,
    pub d: S,
    pub l: Vec3<S>,
    pub m: Vec3<S>,
}

/// `sin(x) / x`, and `(cos x - sin(x)/x) / x^2`, and `(cos x - x / sin x) / x^2`, with
/// Taylor series near zero.
#[inline]
fn sinc_terms<S: Real>(phi: S) -> (S, S) {
    let p2 = phi * phi;
    if p2 < S::from_f64(1e-6) {
        // sinc = 1 - p2/6 + p2^2/120; (cos - sinc)/p2 = -1/3 + p2/30
        let sinc = S::one() - p2 / S::from_f64(6.0) + p2 * p2 / S::from_f64(120.0);
        let c2 =
            -S::one() / S::from_f64(3.0) + p2 / S::from_f64(30.0) - p2 * p2 / S::from_f64(840.0);
        (sinc, c2)
    } else {
        let sinc = phi.sin() / phi;
        (sinc, (phi.cos() - sinc) / p2)
    }
}

impl<S: Real> UnitDualQuat<S> {
    /// Builds a pose from a unit quaternion and a translation, checking that the
    /// quaternion is finite and (to 1e-6) unit; it is then normalised exactly.
    pub fn from_rotation_translation_checked(
        r: Quat<S>,
        t: Vec3<S>,
    ) -> Result<Self, NormalizeError> {
        let n2 = r.norm_squared();
        if !n2.is_finite()
            || (n2 - S::one()).abs() > S::from_f64(1e-6)
            || !(t.x.is_finite() && t.y.is_finite() && t.z.is_finite())
        {
            return Err(NormalizeError::Degenerate);
        }
        Ok(Self::from_rotation_translation(
            r.scale(S::one() / n2.sqrt()),
            t,
        ))
    }

    /// The exponential of a pure dual quaternion `xi = a + eps b` (eq 13-15):
    /// `exp(xi) = cos|a| + sinc|a| a + eps (-sinc|a| (a.b) + sinc|a| b +
    /// (cos|a| - sinc|a|)/|a|^2 (a.b) a)`. For the screw `xi = (theta/2)(l + eps m) +
    /// eps (d/2) l` this is the displacement by `theta` about and `d` along the line.
    /// Exact at `a = 0` (a pure translation `1 + eps b`).
    pub fn exp(xi: PureDualQuat<S>) -> Self {
        let (a, b) = (xi.re, xi.du);
        let phi = a.norm();
        let (sinc, c2) = sinc_terms(phi);
        let ab = a.dot(b);
        let r = Quat::from_parts(phi.cos(), a.scale(sinc));
        let d = Quat::from_parts(-sinc * ab, b.scale(sinc) + a.scale(c2 * ab));
        Self(DualQuat::new(r, d))
    }

    /// The logarithm, inverse of [`Self::exp`] (eq 16, 37): the pure dual quaternion
    /// `ln x = (theta/2) l + eps (d l + theta m)/2`, so that `2 ln x` is the screw twist
    /// that moves the identity to `x` in unit time.
    ///
    /// Returns the logarithm on the branch `theta` in `[0, 2 pi)` of the quaternion as
    /// given; for the short way round, call it on [`Self::shortest`] (`r_w >= 0`).
    /// Robust at zero rotation (pure translation: `ln x = eps t/2`), and at and near a half
    /// turn; only `x = -1 + eps d` (a full turn) has no logarithm, and gets the limit
    /// along the rotation axis of zero.
    pub fn ln(&self) -> PureDualQuat<S> {
        let (r, d) = (self.0.r, self.0.d);
        let s = r.v.norm();
        // phi = atan2(s, r_w) in [0, pi], by the half-angle form: for a unit quaternion
        // tan(phi / 2) = s / (1 + r_w) = (1 - r_w) / s, so one `atan` of an argument in
        // [0, 1] (no cancellation in either denominator) does it, cheaper than `atan2`.
        let phi = if r.w >= S::zero() {
            (s / (S::one() + r.w)).atan().twice()
        } else {
            S::from_f64(core::f64::consts::PI) - (s / (S::one() - r.w)).atan().twice()
        };
        // For a unit quaternion sin(phi) = |r_v| = s and cos(phi) = r_w: only the atan is
        // transcendental. sinc = sin(phi)/phi, and
        // k = (cos phi - phi/sin phi)/phi^2 for b = d_v / sinc + k (a.d_v) a - d_w sinc a.
        let p2 = phi * phi;
        // (sinc, 1 / sinc = phi / s, k)
        let (sinc, inv_sinc, k) = if p2 < S::from_f64(1e-6) {
            let (sinc, _) = sinc_terms(phi);
            let k = -S::from_f64(2.0 / 3.0) + p2 / S::from_f64(45.0)
                - S::from_f64(13.0 / 3780.0) * p2 * p2;
            (sinc, S::one() / sinc, k)
        } else if s > S::epsilon() {
            // two independent divisions instead of four dependent ones
            let (inv_phi, inv_s) = (S::one() / phi, S::one() / s);
            let scale = phi * inv_s;
            (s * inv_phi, scale, (r.w - scale) * inv_phi * inv_phi)
        } else {
            // at a full turn |r_v| vanishes: the limit along the axis of zero
            let sn = phi.sin();
            let sinc = sn / phi;
            (sinc, S::one() / sinc, (phi.cos() - phi / sn) / p2)
        };
        // a = phi * n with n = r.v / s; phi / s -> 1 at s = 0.
        let scale = inv_sinc;
        let a = r.v.scale(scale);
        let ad = a.dot(d.v);
        let b = d.v.scale(inv_sinc) + a.scale(k * ad - d.w * sinc);
        PureDualQuat::new(a, b)
    }

    /// The representative of the pose with a non-negative real scalar part (`x` or `-x`):
    /// the sign fix for the two equilibria (section 3 of the paper).
    pub fn shortest(self) -> Self {
        if self.0.r.w < S::zero() {
            self.negated()
        } else {
            self
        }
    }

    /// The screw parameters `(theta, d, l, m)` (on the branch `theta` in `[0, 2 pi)` of the
    /// quaternion as given). For a pure translation the line is the translation direction
    /// through the origin; for the identity it is the x axis.
    pub fn screw_parameters(&self) -> ScrewParameters<S> {
        let lnx = self.ln();
        let half_theta = lnx.re.norm();
        let theta = half_theta.twice();
        if half_theta > S::from_f64(1e-12) {
            let l = lnx.re.scale(S::one() / half_theta);
            let two_b = lnx.du.twice();
            let d = two_b.dot(l);
            let m = (two_b - l.scale(d)).scale(S::one() / theta);
            ScrewParameters { theta, d, l, m }
        } else {
            let t = self.translation();
            let d = t.norm();
            let l = if d > S::zero() {
                t.scale(S::one() / d)
            } else {
                Vec3::new(S::one(), S::zero(), S::zero())
            };
            ScrewParameters {
                theta,
                d,
                l,
                m: Vec3::zeros(),
            }
        }
    }

    /// The sign convention of the reference data: `r_w >= 0`, and if `r_w == 0` exactly,
    /// the first nonzero of `r_x, r_y, r_z` positive.
    pub fn canonical(self) -> Self {
        let r = self.0.r;
        let first = [r.v.x, r.v.y, r.v.z]
            .into_iter()
            .find(|c| *c != S::zero())
            .unwrap_or(S::zero());
        if r.w < S::zero() || (r.w == S::zero() && first < S::zero()) {
            self.negated()
        } else {
            self
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.0.to_array().iter().all(|e| e.is_finite())
    }
}

#[cfg(feature = "std")]
mod nalgebra_conv {
    use super::*;
    use nalgebra as na;

    impl UnitDualQuat<f64> {
        pub fn to_isometry(&self) -> na::Isometry3<f64> {
            let r = self.rotation();
            let t = self.translation();
            na::Isometry3::from_parts(
                na::Translation3::new(t.x, t.y, t.z),
                na::UnitQuaternion::new_unchecked(na::Quaternion::new(r.w, r.v.x, r.v.y, r.v.z)),
            )
        }
        pub fn from_isometry(iso: &na::Isometry3<f64>) -> Self {
            let q = iso.rotation.quaternion();
            let t = iso.translation.vector;
            Self::from_rotation_translation(Quat::new(q.w, q.i, q.j, q.k), Vec3::new(t.x, t.y, t.z))
        }
        /// The homogeneous matrix `[[R, t], [0, 0, 0, 1]]`.
        pub fn to_matrix4(&self) -> na::Matrix4<f64> {
            let r = self.rotation_matrix();
            let t = self.translation();
            na::Matrix4::new(
                r.m[0][0], r.m[0][1], r.m[0][2], t.x, r.m[1][0], r.m[1][1], r.m[1][2], t.y,
                r.m[2][0], r.m[2][1], r.m[2][2], t.z, 0.0, 0.0, 0.0, 1.0,
            )
        }
        /// From a homogeneous matrix whose upper-left block is a rotation.
        pub fn from_matrix4(m: &na::Matrix4<f64>) -> Self {
            let r = Mat3 {
                m: [
                    [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
                    [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
                    [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
                ],
            };
            Self::from_rotation_translation(
                Quat::from_rotation_matrix(&r),
                Vec3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
            )
        }
        pub fn to_nalgebra(&self) -> na::UnitDualQuaternion<f64> {
            let x = self.as_dual_quat();
            na::UnitDualQuaternion::new_unchecked(na::DualQuaternion::from_real_and_dual(
                na::Quaternion::new(x.r.w, x.r.v.x, x.r.v.y, x.r.v.z),
                na::Quaternion::new(x.d.w, x.d.v.x, x.d.v.y, x.d.v.z),
            ))
        }
        pub fn from_nalgebra(x: &na::UnitDualQuaternion<f64>) -> Self {
            let (r, d) = (x.real, x.dual);
            Self(DualQuat::new(
                Quat::new(r.w, r.i, r.j, r.k),
                Quat::new(d.w, d.i, d.j, d.k),
            ))
        }
    }
}
