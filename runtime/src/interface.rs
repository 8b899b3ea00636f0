//! [`Kinodynamics`]: the one interface through which controllers, the simulator, the
//! command line and the benchmarks call a chain's kinematics and dynamics, whether they
//! come from the generic (URDF read at run time) path or from generated code.

use crate::algebra::UnitDualQuat;
use crate::model::{JointKind, JointLimits};

/// Why an evaluation was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum EvalError {
    Dimension {
        arg: &'static str,
        expected: usize,
        got: usize,
    },
    NonFinite {
        arg: &'static str,
        index: usize,
        value: f64,
    },
    Singular {
        what: &'static str,
    },
}

// Written out (not derived with thiserror) so that generated modules, which return
// EvalError, build without std.
impl core::fmt::Display for EvalError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EvalError::Dimension { arg, expected, got } => {
                write!(f, "{arg} has length {got}, expected {expected}")
            }
            EvalError::NonFinite { arg, index, value } => {
                write!(f, "{arg}[{index}] is not finite ({value})")
            }
            EvalError::Singular { what } => write!(
                f,
                "{what}: the result is not finite (a body with no inertia about its joint axis makes the mass matrix singular)"
            ),
        }
    }
}

impl core::error::Error for EvalError {}

/// Checks that an input vector has length `n` and finite entries.
#[inline]
pub fn check_input(arg: &'static str, v: &[f64], n: usize) -> Result<(), EvalError> {
    if v.len() != n {
        return Err(EvalError::Dimension {
            arg,
            expected: n,
            got: v.len(),
        });
    }
    if let Some(index) = v.iter().position(|x| !x.is_finite()) {
        return Err(EvalError::NonFinite {
            arg,
            index,
            value: v[index],
        });
    }
    Ok(())
}

/// Checks that an output buffer has length `len`.
#[inline]
pub fn check_output(arg: &'static str, v: &[f64], len: usize) -> Result<(), EvalError> {
    if v.len() != len {
        return Err(EvalError::Dimension {
            arg,
            expected: len,
            got: v.len(),
        });
    }
    Ok(())
}

/// A fixed-size view of an input vector, checked for length and finite entries.
#[inline]
pub fn input_array<'a, const N: usize>(
    arg: &'static str,
    v: &'a [f64],
) -> Result<&'a [f64; N], EvalError> {
    check_input(arg, v, N)?;
    v.try_into().map_err(|_| EvalError::Dimension {
        arg,
        expected: N,
        got: v.len(),
    })
}

/// A fixed-size view of an output buffer, checked for length.
#[inline]
pub fn output_array<'a, const N: usize>(
    arg: &'static str,
    v: &'a mut [f64],
) -> Result<&'a mut [f64; N], EvalError> {
    let got = v.len();
    v.try_into().map_err(|_| EvalError::Dimension {
        arg,
        expected: N,
        got,
    })
}

/// Operation counts of a generated function (what it executes per call).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions and subtractions.
    pub adds: usize,
    pub muls: usize,
    pub divs: usize,
    /// Negations (sign flips; usually folded into neighbouring operations when compiled).
    pub negs: usize,
    /// `sin_cos` calls (a sine and a cosine of the same argument count once).
    pub sincos: usize,
    pub sqrts: usize,
}

impl OpCount {
    /// All arithmetic operations (each `sin_cos` and `sqrt` counted as one).
    pub const fn total(&self) -> usize {
        self.adds + self.muls + self.divs + self.negs + self.sincos + self.sqrts
    }
}

/// Kinematics and dynamics of a serial chain with `n` movable joints, in `f64`.
///
/// Conventions (those of `tests/data/README.md`): poses are unit dual quaternions in the
/// base frame; twists are `(w; v0)`, `v0` the velocity of the body point at the base
/// origin; a 6 x n Jacobian is a column-major slice of `6 n` numbers, `jac[6 i + k]` row k
/// of column i (rows `wx wy wz v0x v0y v0z`), the layout of `nalgebra::DMatrix`; an n x n
/// matrix is `m[i n + j]`; gravity is `(0, 0, -9.81)` in the base frame.
///
/// Every method checks the lengths of its arguments and that inputs are finite, and
/// returns an [`EvalError`] instead of a wrong number. Methods take `&mut self` so that an
/// implementation may keep a workspace.
pub trait Kinodynamics {
    /// The number of movable joints `n`.
    fn dof(&self) -> usize;
    fn joint_name(&self, i: usize) -> &str;
    fn joint_kind(&self, i: usize) -> JointKind;
    fn joint_limits(&self, i: usize) -> JointLimits;
    /// Which implementation this is (`"generic"` or `"generated"`).
    fn path(&self) -> &'static str;

    /// Forward kinematics, the tip pose `x_c(q)` (eq 18).
    fn fk(&mut self, q: &[f64]) -> Result<UnitDualQuat<f64>, EvalError>;
    /// The screw Jacobian (eq 19-21) into `jac` (6 n).
    fn jacobian(&mut self, q: &[f64], jac: &mut [f64]) -> Result<(), EvalError>;
    /// Its time derivative along `qd` (eq 38) into `jdot` (6 n).
    fn jacobian_dot(&mut self, q: &[f64], qd: &[f64], jdot: &mut [f64]) -> Result<(), EvalError>;
    /// `J_dot(q, qd) qd`.
    fn jdot_qd(&mut self, q: &[f64], qd: &[f64]) -> Result<[f64; 6], EvalError>;
    /// Pose, Jacobian (into `jac`) and `J_dot qd` in one call.
    fn kinematics(
        &mut self,
        q: &[f64],
        qd: &[f64],
        jac: &mut [f64],
    ) -> Result<(UnitDualQuat<f64>, [f64; 6]), EvalError>;
    /// Inverse dynamics `tau = M qdd + C qd + g` (RNEA).
    fn rnea(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), EvalError>;
    /// The joint-space inertia matrix `M(q)` (CRBA) into `m` (n n).
    fn mass_matrix(&mut self, q: &[f64], m: &mut [f64]) -> Result<(), EvalError>;
    /// `h = C(q, qd) qd + g(q)`.
    fn nonlinear(&mut self, q: &[f64], qd: &[f64], h: &mut [f64]) -> Result<(), EvalError>;
    /// The gravity torque `g(q)`.
    fn gravity(&mut self, q: &[f64], g: &mut [f64]) -> Result<(), EvalError>;
    /// Forward dynamics `qdd = M^-1 (tau - h)` (ABA).
    fn aba(&mut self, q: &[f64], qd: &[f64], tau: &[f64], qdd: &mut [f64])
        -> Result<(), EvalError>;
}

/// A boxed implementation (`Box<dyn Kinodynamics + Send>`, for callers that choose one at
/// run time) is an implementation too.
#[cfg(feature = "std")]
impl<K: Kinodynamics + ?Sized> Kinodynamics for Box<K> {
    fn dof(&self) -> usize {
        (**self).dof()
    }
    fn joint_name(&self, i: usize) -> &str {
        (**self).joint_name(i)
    }
    fn joint_kind(&self, i: usize) -> JointKind {
        (**self).joint_kind(i)
    }
    fn joint_limits(&self, i: usize) -> JointLimits {
        (**self).joint_limits(i)
    }
    fn path(&self) -> &'static str {
        (**self).path()
    }
    fn fk(&mut self, q: &[f64]) -> Result<UnitDualQuat<f64>, EvalError> {
        (**self).fk(q)
    }
    fn jacobian(&mut self, q: &[f64], jac: &mut [f64]) -> Result<(), EvalError> {
        (**self).jacobian(q, jac)
    }
    fn jacobian_dot(&mut self, q: &[f64], qd: &[f64], jdot: &mut [f64]) -> Result<(), EvalError> {
        (**self).jacobian_dot(q, qd, jdot)
    }
    fn jdot_qd(&mut self, q: &[f64], qd: &[f64]) -> Result<[f64; 6], EvalError> {
        (**self).jdot_qd(q, qd)
    }
    fn kinematics(
        &mut self,
        q: &[f64],
        qd: &[f64],
        jac: &mut [f64],
    ) -> Result<(UnitDualQuat<f64>, [f64; 6]), EvalError> {
        (**self).kinematics(q, qd, jac)
    }
    fn rnea(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), EvalError> {
        (**self).rnea(q, qd, qdd, tau)
    }
    fn mass_matrix(&mut self, q: &[f64], m: &mut [f64]) -> Result<(), EvalError> {
        (**self).mass_matrix(q, m)
    }
    fn nonlinear(&mut self, q: &[f64], qd: &[f64], h: &mut [f64]) -> Result<(), EvalError> {
        (**self).nonlinear(q, qd, h)
    }
    fn gravity(&mut self, q: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        (**self).gravity(q, g)
    }
    fn aba(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), EvalError> {
        (**self).aba(q, qd, tau, qdd)
    }
}
