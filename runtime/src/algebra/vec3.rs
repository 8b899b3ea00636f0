//! 3-vectors and 3x3 matrices over any [`Scalar`], the building blocks of the
//! quaternion and spatial algebra.

use crate::scalar::Scalar;
use core::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// A 3-vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vec3<S> {
    pub x: S,
    pub y: S,
    pub z: S,
}

impl<S: Scalar> Vec3<S> {
    #[inline(always)]
    pub const fn new(x: S, y: S, z: S) -> Self {
        Self { x, y, z }
    }
    #[inline(always)]
    pub fn zeros() -> Self {
        Self::new(S::zero(), S::zero(), S::zero())
    }
    #[inline(always)]
    pub fn from_f64(v: [f64; 3]) -> Self {
        Self::new(S::from_f64(v[0]), S::from_f64(v[1]), S::from_f64(v[2]))
    }
    #[inline(always)]
    pub fn from_array(v: [S; 3]) -> Self {
        Self::new(v[0], v[1], v[2])
    }
    #[inline(always)]
    pub fn to_array(self) -> [S; 3] {
        [self.x, self.y, self.z]
    }
    #[inline(always)]
    pub fn dot(self, o: Self) -> S {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// The cross product `self x o`.
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        Self::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }
    #[inline(always)]
    pub fn scale(self, s: S) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }
    /// `2 v`, as an addition.
    #[inline(always)]
    pub fn twice(self) -> Self {
        self + self
    }
    #[inline(always)]
    pub fn norm_squared(self) -> S {
        self.dot(self)
    }
    #[inline(always)]
    pub fn norm(self) -> S {
        self.norm_squared().sqrt()
    }
    /// Element-wise map into another scalar type.
    #[inline(always)]
    pub fn map<T>(self, mut f: impl FnMut(S) -> T) -> Vec3<T> {
        Vec3 {
            x: f(self.x),
            y: f(self.y),
            z: f(self.z),
        }
    }
}

impl<S: Scalar> Add for Vec3<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}
impl<S: Scalar> Sub for Vec3<S> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}
impl<S: Scalar> Neg for Vec3<S> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y, -self.z)
    }
}
impl<S: Scalar> AddAssign for Vec3<S> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl<S: Scalar> SubAssign for Vec3<S> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

/// A 3x3 matrix stored by rows: `m[i][j]` is row i, column j.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mat3<S> {
    pub m: [[S; 3]; 3],
}

impl<S: Scalar> Mat3<S> {
    #[inline(always)]
    pub fn identity() -> Self {
        let (o, z) = (S::one(), S::zero());
        Self {
            m: [[o, z, z], [z, o, z], [z, z, o]],
        }
    }
    #[inline(always)]
    pub fn zeros() -> Self {
        let z = S::zero();
        Self { m: [[z; 3]; 3] }
    }
    #[inline(always)]
    pub fn from_f64(m: [[f64; 3]; 3]) -> Self {
        Self {
            m: m.map(|r| r.map(S::from_f64)),
        }
    }
    #[inline(always)]
    pub fn from_rows(r0: Vec3<S>, r1: Vec3<S>, r2: Vec3<S>) -> Self {
        Self {
            m: [r0.to_array(), r1.to_array(), r2.to_array()],
        }
    }
    #[inline(always)]
    pub fn row(&self, i: usize) -> Vec3<S> {
        Vec3::from_array(self.m[i])
    }
    #[inline(always)]
    pub fn col(&self, j: usize) -> Vec3<S> {
        Vec3::new(self.m[0][j], self.m[1][j], self.m[2][j])
    }
    #[inline(always)]
    pub fn transpose(&self) -> Self {
        let m = &self.m;
        Self {
            m: [
                [m[0][0], m[1][0], m[2][0]],
                [m[0][1], m[1][1], m[2][1]],
                [m[0][2], m[1][2], m[2][2]],
            ],
        }
    }
    /// `M v`.
    #[inline(always)]
    pub fn mul_vec(&self, v: Vec3<S>) -> Vec3<S> {
        Vec3::new(self.row(0).dot(v), self.row(1).dot(v), self.row(2).dot(v))
    }
    /// `M^T v`.
    #[inline(always)]
    pub fn tr_mul_vec(&self, v: Vec3<S>) -> Vec3<S> {
        Vec3::new(self.col(0).dot(v), self.col(1).dot(v), self.col(2).dot(v))
    }
    /// `M N`.
    #[inline(always)]
    pub fn mul_mat(&self, n: &Self) -> Self {
        let mut out = Self::zeros();
        for i in 0..3 {
            for j in 0..3 {
                out.m[i][j] = self.row(i).dot(n.col(j));
            }
        }
        out
    }
    /// The skew matrix `[v]x` with `[v]x u = v x u`.
    #[inline(always)]
    pub fn skew(v: Vec3<S>) -> Self {
        let z = S::zero();
        Self {
            m: [[z, -v.z, v.y], [v.z, z, -v.x], [-v.y, v.x, z]],
        }
    }
    /// The outer product `a b^T`.
    #[inline(always)]
    pub fn outer(a: Vec3<S>, b: Vec3<S>) -> Self {
        Self::from_rows(b.scale(a.x), b.scale(a.y), b.scale(a.z))
    }
    #[inline(always)]
    pub fn scale(&self, s: S) -> Self {
        Self {
            m: self.m.map(|r| r.map(|e| e * s)),
        }
    }
    /// Element-wise map into another scalar type.
    #[inline(always)]
    pub fn map<T>(&self, mut f: impl FnMut(S) -> T) -> Mat3<T> {
        Mat3 {
            m: self.m.map(|r| r.map(&mut f)),
        }
    }
}

impl<S: Scalar> Add for Mat3<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        let mut out = self;
        for i in 0..3 {
            for j in 0..3 {
                out.m[i][j] += o.m[i][j];
            }
        }
        out
    }
}
impl<S: Scalar> Sub for Mat3<S> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let mut out = self;
        for i in 0..3 {
            for j in 0..3 {
                out.m[i][j] -= o.m[i][j];
            }
        }
        out
    }
}
impl<S: Scalar> Mul<Vec3<S>> for Mat3<S> {
    type Output = Vec3<S>;
    #[inline(always)]
    fn mul(self, v: Vec3<S>) -> Vec3<S> {
        self.mul_vec(v)
    }
}

/// A symmetric 3x3 matrix (six entries), used for rotational inertia.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sym3<S> {
    pub xx: S,
    pub yy: S,
    pub zz: S,
    pub xy: S,
    pub xz: S,
    pub yz: S,
}

impl<S: Scalar> Sym3<S> {
    #[inline(always)]
    pub fn zeros() -> Self {
        let z = S::zero();
        Self {
            xx: z,
            yy: z,
            zz: z,
            xy: z,
            xz: z,
            yz: z,
        }
    }
    #[inline(always)]
    pub fn mul_vec(&self, v: Vec3<S>) -> Vec3<S> {
        Vec3::new(
            self.xx * v.x + self.xy * v.y + self.xz * v.z,
            self.xy * v.x + self.yy * v.y + self.yz * v.z,
            self.xz * v.x + self.yz * v.y + self.zz * v.z,
        )
    }
    #[inline(always)]
    pub fn to_mat3(&self) -> Mat3<S> {
        Mat3 {
            m: [
                [self.xx, self.xy, self.xz],
                [self.xy, self.yy, self.yz],
                [self.xz, self.yz, self.zz],
            ],
        }
    }
    /// The symmetric part of a general matrix, `(M + M^T) / 2` read from its upper triangle
    /// (callers pass matrices that are symmetric by construction).
    #[inline(always)]
    pub fn from_mat3_upper(m: &Mat3<S>) -> Self {
        Self {
            xx: m.m[0][0],
            yy: m.m[1][1],
            zz: m.m[2][2],
            xy: m.m[0][1],
            xz: m.m[0][2],
            yz: m.m[1][2],
        }
    }
    /// `E S E^T` for a rotation (or any matrix) `E`.
    #[inline(always)]
    pub fn congruence(&self, e: &Mat3<S>) -> Self {
        let es = e.mul_mat(&self.to_mat3());
        let r = |i: usize, j: usize| es.row(i).dot(e.row(j));
        Self {
            xx: r(0, 0),
            yy: r(1, 1),
            zz: r(2, 2),
            xy: r(0, 1),
            xz: r(0, 2),
            yz: r(1, 2),
        }
    }
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        Self {
            xx: self.xx + o.xx,
            yy: self.yy + o.yy,
            zz: self.zz + o.zz,
            xy: self.xy + o.xy,
            xz: self.xz + o.xz,
            yz: self.yz + o.yz,
        }
    }
    #[inline(always)]
    pub fn sub(&self, o: &Self) -> Self {
        Self {
            xx: self.xx - o.xx,
            yy: self.yy - o.yy,
            zz: self.zz - o.zz,
            xy: self.xy - o.xy,
            xz: self.xz - o.xz,
            yz: self.yz - o.yz,
        }
    }
    /// The commutator `[w]x S - S [w]x` (symmetric for symmetric `S`): the rate of change of
    /// `S` in a frame turning at `w`, written as `A + A^T` with `A = [w]x S`.
    #[inline(always)]
    pub fn skew_commutator(&self, w: Vec3<S>) -> Self {
        let m = self.to_mat3();
        let a =
            Mat3::from_rows(w.cross(m.col(0)), w.cross(m.col(1)), w.cross(m.col(2))).transpose();
        Self {
            xx: a.m[0][0].twice(),
            yy: a.m[1][1].twice(),
            zz: a.m[2][2].twice(),
            xy: a.m[0][1] + a.m[1][0],
            xz: a.m[0][2] + a.m[2][0],
            yz: a.m[1][2] + a.m[2][1],
        }
    }
    /// `-[a]x [b]x - [b]x [a]x` as a symmetric matrix: `2 (a.b) 1 - a b^T - b a^T`.
    #[inline(always)]
    pub fn neg_skew_sym_product(a: Vec3<S>, b: Vec3<S>) -> Self {
        let d = a.dot(b);
        Self {
            xx: (d - a.x * b.x).twice(),
            yy: (d - a.y * b.y).twice(),
            zz: (d - a.z * b.z).twice(),
            xy: -(a.x * b.y + a.y * b.x),
            xz: -(a.x * b.z + a.z * b.x),
            yz: -(a.y * b.z + a.z * b.y),
        }
    }
    #[inline(always)]
    pub fn map<T>(&self, mut f: impl FnMut(S) -> T) -> Sym3<T> {
        Sym3 {
            xx: f(self.xx),
            yy: f(self.yy),
            zz: f(self.zz),
            xy: f(self.xy),
            xz: f(self.xz),
            yz: f(self.yz),
        }
    }
}
