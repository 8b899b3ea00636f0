//! Spatial (6-D) algebra for the rigid-body dynamics: rigid transforms between link
//! frames, wrenches, rigid-body and articulated-body inertias (Featherstone,
//! "Rigid Body Dynamics Algorithms", 2008, chapter 2). Motion vectors are
//! [`PureDualQuat`]s `(w, v)`, angular part first, `v` the velocity of the body point at
//! the frame origin; force vectors are [`Wrench`]es `(n, f)`, moment about the origin first.

use super::dual_quat::PureDualQuat;
use super::vec3::{Mat3, Sym3, Vec3};
use crate::scalar::Scalar;
use core::ops::{Add, AddAssign, Sub};

/// A motion vector (twist, spatial velocity or acceleration).
pub type Motion<S> = PureDualQuat<S>;

/// A force vector: moment `n` about the frame origin and force `f`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wrench<S> {
    pub n: Vec3<S>,
    pub f: Vec3<S>,
}

impl<S: Scalar> Wrench<S> {
    #[inline(always)]
    pub fn zero() -> Self {
        Self {
            n: Vec3::zeros(),
            f: Vec3::zeros(),
        }
    }
    /// `S^T f`: the power of this wrench on the unit motion `s` (a generalised force).
    #[inline(always)]
    pub fn dot_motion(&self, s: &Motion<S>) -> S {
        self.n.dot(s.re) + self.f.dot(s.du)
    }
    #[inline(always)]
    pub fn scale(&self, k: S) -> Self {
        Self {
            n: self.n.scale(k),
            f: self.f.scale(k),
        }
    }
}
impl<S: Scalar> Add for Wrench<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self {
            n: self.n + o.n,
            f: self.f + o.f,
        }
    }
}
impl<S: Scalar> Sub for Wrench<S> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self {
            n: self.n - o.n,
            f: self.f - o.f,
        }
    }
}
impl<S: Scalar> AddAssign for Wrench<S> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

/// The motion cross product acting on a force, `v x* f`
/// (`(w x n + v x f, w x f)` for `v = (w, v)`).
#[inline(always)]
pub fn cross_force<S: Scalar>(v: &Motion<S>, f: &Wrench<S>) -> Wrench<S> {
    Wrench {
        n: v.re.cross(f.n) + v.du.cross(f.f),
        f: v.re.cross(f.f),
    }
}

/// A rigid transform between frames: the pose `(E, r)` of a child frame in its parent,
/// `x_parent = E x_child + r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform<S> {
    pub rot: Mat3<S>,
    pub trans: Vec3<S>,
}

impl<S: Scalar> Transform<S> {
    #[inline(always)]
    pub fn identity() -> Self {
        Self {
            rot: Mat3::identity(),
            trans: Vec3::zeros(),
        }
    }
    /// `self * o`: the pose of `o`'s child in `self`'s parent.
    #[inline(always)]
    pub fn compose(&self, o: &Self) -> Self {
        Self {
            rot: self.rot.mul_mat(&o.rot),
            trans: self.rot.mul_vec(o.trans) + self.trans,
        }
    }
    #[inline(always)]
    pub fn transform_point(&self, p: Vec3<S>) -> Vec3<S> {
        self.rot.mul_vec(p) + self.trans
    }
    /// A motion vector from parent to child coordinates: `(E^T w, E^T (v - r x w))`.
    #[inline(always)]
    pub fn motion_to_child(&self, m: &Motion<S>) -> Motion<S> {
        Motion::new(
            self.rot.tr_mul_vec(m.re),
            self.rot.tr_mul_vec(m.du - self.trans.cross(m.re)),
        )
    }
    /// A motion vector from child to parent coordinates: `(E w, E v + r x E w)`.
    #[inline(always)]
    pub fn motion_to_parent(&self, m: &Motion<S>) -> Motion<S> {
        let w = self.rot.mul_vec(m.re);
        Motion::new(w, self.rot.mul_vec(m.du) + self.trans.cross(w))
    }
    /// A force vector from child to parent coordinates (`X^T f`): `(E n + r x E f, E f)`.
    #[inline(always)]
    pub fn force_to_parent(&self, f: &Wrench<S>) -> Wrench<S> {
        let ff = self.rot.mul_vec(f.f);
        Wrench {
            n: self.rot.mul_vec(f.n) + self.trans.cross(ff),
            f: ff,
        }
    }
    #[inline(always)]
    pub fn map<T: Scalar>(&self, mut f: impl FnMut(S) -> T) -> Transform<T> {
        Transform {
            rot: self.rot.map(&mut f),
            trans: self.trans.map(f),
        }
    }
}

/// The spatial inertia of a rigid body in the linear form `(m, h = m c, I_o)`: mass, first
/// moment and rotational inertia about the frame origin. Sums of bodies are sums of the
/// three parts, and a massless body is all zeros.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidInertia<S> {
    pub mass: S,
    pub h: Vec3<S>,
    pub i_o: Sym3<S>,
}

impl<S: Scalar> RigidInertia<S> {
    #[inline(always)]
    pub fn zero() -> Self {
        Self {
            mass: S::zero(),
            h: Vec3::zeros(),
            i_o: Sym3::zeros(),
        }
    }
    /// From mass, centre of mass `c` and inertia `i_c` about the centre of mass:
    /// `I_o = I_c - m [c]x^2`.
    pub fn from_com(mass: S, c: Vec3<S>, i_c: Sym3<S>) -> Self {
        let h = c.scale(mass);
        Self {
            mass,
            h,
            i_o: i_c.add(&Sym3::neg_skew_sym_product(c, h).scale_half()),
        }
    }
    /// `I v`: the momentum `(I_o w + h x v, m v - h x w)` of the motion `v = (w, v)`.
    #[inline(always)]
    pub fn mul_motion(&self, v: &Motion<S>) -> Wrench<S> {
        Wrench {
            n: self.i_o.mul_vec(v.re) + self.h.cross(v.du),
            f: v.du.scale(self.mass) - self.h.cross(v.re),
        }
    }
    /// This inertia, given in child coordinates, expressed in the parent frame of `x`:
    /// `h_p = E h + m r`, `I_p = E I_o E^T - [r]x[E h]x - [E h]x[r]x - m [r]x^2`.
    #[inline(always)]
    pub fn to_parent(&self, x: &Transform<S>) -> Self {
        let eh = x.rot.mul_vec(self.h);
        let r = x.trans;
        let mr = r.scale(self.mass);
        let i = self
            .i_o
            .congruence(&x.rot)
            .add(&Sym3::neg_skew_sym_product(r, eh))
            .add(&Sym3::neg_skew_sym_product(r, mr).scale_half());
        Self {
            mass: self.mass,
            h: eh + mr,
            i_o: i,
        }
    }
    /// The rate of change `d I / dt = v x* I - I v x` of this inertia (base coordinates)
    /// carried by a body moving at `v = (w, u)`: again of the rigid-body form, with mass 0,
    /// `h' = m u + w x h` and `I_o' = [w]x I_o - I_o [w]x - [u]x [h]x - [h]x [u]x`.
    #[inline(always)]
    pub fn rate(&self, v: &Motion<S>) -> Self {
        Self {
            mass: S::zero(),
            h: v.du.scale(self.mass) + v.re.cross(self.h),
            i_o: self
                .i_o
                .skew_commutator(v.re)
                .add(&Sym3::neg_skew_sym_product(v.du, self.h)),
        }
    }
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        Self {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            i_o: self.i_o.add(&o.i_o),
        }
    }
    #[inline(always)]
    pub fn map<T: Scalar>(&self, mut f: impl FnMut(S) -> T) -> RigidInertia<T> {
        RigidInertia {
            mass: f(self.mass),
            h: self.h.map(&mut f),
            i_o: self.i_o.map(f),
        }
    }
}

impl<S: Scalar> Sym3<S> {
    /// Half of the matrix (exact in binary floating point).
    #[inline(always)]
    pub fn scale_half(&self) -> Self {
        let h = S::from_f64(0.5);
        self.map(|e| e * h)
    }
}

/// A general articulated-body inertia `[[A, B], [B^T, C]]` (A, C symmetric), acting on a
/// motion `(w, v)` as `(A w + B v, B^T w + C v)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArticulatedInertia<S> {
    pub a: Sym3<S>,
    pub b: Mat3<S>,
    pub c: Sym3<S>,
}

impl<S: Scalar> ArticulatedInertia<S> {
    /// The 6x6 form of a rigid-body inertia: `A = I_o`, `B = [h]x`, `C = m 1`.
    #[inline(always)]
    pub fn from_rigid(i: &RigidInertia<S>) -> Self {
        let z = S::zero();
        Self {
            a: i.i_o,
            b: Mat3::skew(i.h),
            c: Sym3 {
                xx: i.mass,
                yy: i.mass,
                zz: i.mass,
                xy: z,
                xz: z,
                yz: z,
            },
        }
    }
    #[inline(always)]
    pub fn mul_motion(&self, v: &Motion<S>) -> Wrench<S> {
        Wrench {
            n: self.a.mul_vec(v.re) + self.b.mul_vec(v.du),
            f: self.b.tr_mul_vec(v.re) + self.c.mul_vec(v.du),
        }
    }
    /// `I - U U^T / d` for the force vector `U` (the articulated-inertia update of ABA).
    #[inline(always)]
    pub fn sub_outer(&self, u: &Wrench<S>, inv_d: S) -> Self {
        let un = u.n.scale(inv_d);
        let uf = u.f.scale(inv_d);
        let sym = |p: Vec3<S>, q: Vec3<S>| Sym3 {
            xx: p.x * q.x,
            yy: p.y * q.y,
            zz: p.z * q.z,
            xy: p.x * q.y,
            xz: p.x * q.z,
            yz: p.y * q.z,
        };
        Self {
            a: self.a.sub(&sym(un, u.n)),
            b: self.b - Mat3::outer(un, u.f),
            c: self.c.sub(&sym(uf, u.f)),
        }
    }
    /// Row and column `k` of the 6 x 6 matrix (`k < 3`: the angular `w_k`, else the
    /// linear `v_(k-3)`) set to exact zeros: what `I^a S = 0` says of `I^a = I^A -
    /// U U^T / D` when the subspace `S` is `+-e_k`, so that the zeros fold in the
    /// generated code instead of being rounding residues.
    #[inline(always)]
    pub fn zero_row_column(&mut self, k: usize) {
        let z = S::zero();
        match k {
            0 => (self.a.xx, self.a.xy, self.a.xz, self.b.m[0]) = (z, z, z, [z; 3]),
            1 => (self.a.xy, self.a.yy, self.a.yz, self.b.m[1]) = (z, z, z, [z; 3]),
            2 => (self.a.xz, self.a.yz, self.a.zz, self.b.m[2]) = (z, z, z, [z; 3]),
            3 => {
                (self.c.xx, self.c.xy, self.c.xz) = (z, z, z);
                (self.b.m[0][0], self.b.m[1][0], self.b.m[2][0]) = (z, z, z);
            }
            4 => {
                (self.c.xy, self.c.yy, self.c.yz) = (z, z, z);
                (self.b.m[0][1], self.b.m[1][1], self.b.m[2][1]) = (z, z, z);
            }
            _ => {
                (self.c.xz, self.c.yz, self.c.zz) = (z, z, z);
                (self.b.m[0][2], self.b.m[1][2], self.b.m[2][2]) = (z, z, z);
            }
        }
    }
    /// This inertia, given in child coordinates, expressed in the parent frame of `x`
    /// (`X^* I X`): with `A', B', C'` rotated by `E`, `A_p = A' - B'[r]x + [r]x B'^T -
    /// [r]x C' [r]x`, `B_p = B' + [r]x C'`, `C_p = C'`.
    #[inline(always)]
    pub fn to_parent(&self, x: &Transform<S>) -> Self {
        let e = &x.rot;
        let a1 = self.a.congruence(e);
        let b1 = e.mul_mat(&self.b).mul_mat(&e.transpose());
        let c1 = self.c.congruence(e);
        let rx = Mat3::skew(x.trans);
        let c1m = c1.to_mat3();
        let rx_c1 = rx.mul_mat(&c1m);
        let b1_rx = b1.mul_mat(&rx);
        // -[r]x C' [r]x = (C'[r]x)^T [r]x ... computed as -(rx * c1) * rx.
        let rcr = rx_c1.mul_mat(&rx);
        let am = a1.to_mat3() - b1_rx - b1_rx.transpose() - rcr;
        Self {
            a: Sym3::from_mat3_upper(&am),
            b: b1 + rx_c1,
            c: c1,
        }
    }
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        Self {
            a: self.a.add(&o.a),
            b: self.b + o.b,
            c: self.c.add(&o.c),
        }
    }
}
