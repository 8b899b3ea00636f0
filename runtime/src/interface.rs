//! [`Kinodynamics`]: the one interface through which controllers, the simulator, the
//! command line and the benchmarks call a chain's kinematics and dynamics, whether they
//! come from the generic (URDF read at run time) path or from generated code.

use crate::algebra::{DualQuat, UnitDualQuat};
use crate::functions::FunctionId;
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
    /// Forward dynamics of a chain whose bodies from joint `first_joint` outward have no
    /// mass or inertia (a kinematics-only description): the mass matrix is singular.
    Massless {
        function: &'static str,
        first_joint: usize,
        dof: usize,
    },
    /// A batch array (row-major, one state per row) that is not a whole number of rows
    /// of length `row` (`states: None`), or not `states` of them, the count the first
    /// array gave.
    Rows {
        arg: &'static str,
        row: usize,
        got: usize,
        states: Option<usize>,
    },
    /// A call through [`Kinodynamics::eval`] with the wrong number of input or output
    /// arrays: `(expected, got)` of each.
    Arity {
        function: &'static str,
        inputs: (usize, usize),
        outputs: (usize, usize),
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
            EvalError::Massless {
                function,
                first_joint,
                dof,
            } => write!(
                f,
                "{function}: the bodies of joints {first_joint} to {} (of {dof}) have no mass or inertia, so the mass matrix is singular (a kinematics-only URDF?)",
                dof.saturating_sub(1)
            ),
            EvalError::Rows {
                arg,
                row,
                got,
                states: None,
            } => write!(
                f,
                "{arg} has length {got}, which is not a whole number of rows of {row} (one state per row)"
            ),
            EvalError::Rows {
                arg,
                row,
                got,
                states: Some(states),
            } => write!(
                f,
                "{arg} has length {got}, expected {states} rows of {row} ({}), one per state",
                states * row
            ),
            EvalError::Arity {
                function,
                inputs,
                outputs,
            } => write!(
                f,
                "{function} takes {} inputs and {} outputs, got {} and {}",
                inputs.0, outputs.0, inputs.1, outputs.1
            ),
        }
    }
}

impl core::error::Error for EvalError {}

/// Whether every entry is finite, in one pass without an early exit (vectorised:
/// [`all_abs_below`](crate::scalar::all_abs_below)), which is what a call checks of its
/// inputs and, where the function can be singular, of its outputs. (The `all` of
/// `is_finite` branched once per entry: 108 entries of the UR5's `aba_derivatives`.)
#[inline]
pub fn all_finite(x: &[f64]) -> bool {
    crate::scalar::all_abs_below(x, f64::INFINITY)
}

/// `x` as the initialised array it has become: what generated code does with the
/// derivatives' `terms` once their traced part has written every entry (left
/// uninitialised before, where zeroing it was a `memset` of 50 n scalars per call).
///
/// # Safety
/// Every entry of `x` must have been written.
#[doc(hidden)]
#[inline(always)]
pub unsafe fn assume_written<S, const N: usize>(
    x: &mut [core::mem::MaybeUninit<S>; N],
) -> &mut [S; N] {
    // SAFETY: `MaybeUninit<S>` has the layout of `S`, and the caller guarantees that
    // every entry is initialised
    unsafe { &mut *(x as *mut [core::mem::MaybeUninit<S>; N]).cast::<[S; N]>() }
}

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
    if all_finite(v) {
        return Ok(());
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

/// Which implementation evaluates a chain: the one type for "generic or generated"
/// (the trait's [`Kinodynamics::backend`], the command line's `--dynamics`, the
/// experiment runner's choice). By [`Backend::name`] in files, on the command line and in
/// Python (`"generic"`, `"generated"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Backend {
    /// The runtime's algorithms on a chain model read at run time (`GenericChain`).
    Generic,
    /// Code generated at build time for one robot.
    Generated,
}

impl Backend {
    /// Both, generic first.
    pub const ALL: [Backend; 2] = [Backend::Generic, Backend::Generated];
    /// `"generic"` or `"generated"`.
    pub const fn name(self) -> &'static str {
        match self {
            Backend::Generic => "generic",
            Backend::Generated => "generated",
        }
    }
    /// The backend named `name`.
    pub fn from_name(name: &str) -> Option<Backend> {
        Self::ALL.into_iter().find(|b| b.name() == name)
    }
}

impl core::fmt::Display for Backend {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

impl core::str::FromStr for Backend {
    type Err = UnknownBackend;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s).ok_or(UnknownBackend)
    }
}

/// A name that is not a [`Backend`]'s.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownBackend;

impl core::fmt::Display for UnknownBackend {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("expected \"generic\" or \"generated\"")
    }
}

#[cfg(feature = "std")]
impl std::error::Error for UnknownBackend {}

/// Kinematics and dynamics of a serial chain with `n` movable joints, in `f64`.
///
/// Conventions (those of `tests/data/README.md`): poses are unit dual quaternions in the
/// base frame; twists are `(w; v0)`, `v0` the velocity of the body point at the base
/// origin; a 6 x n Jacobian is a column-major slice of `6 n` numbers, `jac[6 i + k]` row k
/// of column i (rows `wx wy wz v0x v0y v0z`), the layout of `nalgebra::DMatrix`; an n x n
/// matrix is `m[i n + j]`; gravity is the model's, by default `(0, 0, -9.81)` in the base
/// frame (a generated robot's is a constant of its code: the builder's `.gravity(..)`).
///
/// Every method checks the number and lengths of its arguments and that inputs are
/// finite, and returns an [`EvalError`] instead of a wrong number. Methods take
/// `&mut self` so that an implementation may keep a workspace.
///
/// An implementation provides [`eval`](Self::eval), which computes any function of the
/// table [`FUNCTIONS`](crate::functions::FUNCTIONS); the typed methods (`fk`, `rnea`,
/// ...) call it. An implementation may override a typed method (a test double does), and
/// should then keep it equal to `eval`.
pub trait Kinodynamics {
    /// The number of movable joints `n`.
    fn dof(&self) -> usize;
    /// Joint `i`'s URDF name, base to tip; `""` for `i >= dof()` (both paths).
    fn joint_name(&self, i: usize) -> &str;
    /// Joint `i`'s kind; `Revolute` for `i >= dof()` (both paths).
    fn joint_kind(&self, i: usize) -> JointKind;
    /// Joint `i`'s URDF limits; [`JointLimits::NONE`] (all infinite) for `i >= dof()`
    /// (both paths).
    fn joint_limits(&self, i: usize) -> JointLimits;
    /// Which implementation this is.
    fn backend(&self) -> Backend;

    /// Evaluates function `f`: `inputs` in the order of its table entry's inputs (each
    /// of length n), `outputs` in the order of its outputs (lengths from their
    /// [`Shape`](crate::functions::Shape)s).
    fn eval(
        &mut self,
        f: FunctionId,
        inputs: &[&[f64]],
        outputs: &mut [&mut [f64]],
    ) -> Result<(), EvalError>;

    /// The first joint from which every body outward has no mass or inertia (`None`:
    /// the mass matrix is regular); the functions that divide by it then fail with
    /// [`EvalError::Massless`].
    fn massless_from(&self) -> Option<usize> {
        None
    }

    /// Evaluates `f` on a block of states: each input a row-major `(count, n)` array,
    /// each output `(count, len)` (module [`batch`](crate::batch)). A state that a single
    /// [`eval`](Self::eval) would refuse is passed to `failed` with its row and the
    /// error, and its outputs are NaN; an `Err` refuses the whole block (array lengths,
    /// arity, a massless chain) before anything is written. The default evaluates the
    /// states one by one through `eval`; generated code runs them on SIMD lanes.
    /// [`batch::eval_batch`](crate::batch) adds threads and collects the failures.
    fn eval_rows(
        &mut self,
        f: FunctionId,
        inputs: &[&[f64]],
        outputs: &mut [&mut [f64]],
        failed: &mut dyn FnMut(usize, EvalError),
    ) -> Result<(), EvalError> {
        crate::batch::scalar_rows(self, f, inputs, outputs, failed)
    }

    /// Forward kinematics, the tip pose `x_c(q)` (eq 18).
    #[inline]
    fn fk(&mut self, q: &[f64]) -> Result<UnitDualQuat<f64>, EvalError> {
        let mut x = [0.0; 8];
        self.eval(FunctionId::Fk, &[q], &mut [&mut x[..]])?;
        Ok(UnitDualQuat::new_unchecked(DualQuat::from_array(x)))
    }
    /// The screw Jacobian (eq 19-21) into `jac` (6 n).
    #[inline]
    fn jacobian(&mut self, q: &[f64], jac: &mut [f64]) -> Result<(), EvalError> {
        self.eval(FunctionId::Jacobian, &[q], &mut [jac])
    }
    /// Its time derivative along `qd` (eq 38) into `jdot` (6 n).
    #[inline]
    fn jacobian_dot(&mut self, q: &[f64], qd: &[f64], jdot: &mut [f64]) -> Result<(), EvalError> {
        self.eval(FunctionId::JacobianDot, &[q, qd], &mut [jdot])
    }
    /// The tip Jacobian, world-aligned at the tip (Pinocchio's `LOCAL_WORLD_ALIGNED`)
    /// into `jac` (6 n, the layout of [`Self::jacobian`]): linear rows the velocity of
    /// the tip origin rather than of the body point at the base origin.
    #[inline]
    fn jacobian_tip(&mut self, q: &[f64], jac: &mut [f64]) -> Result<(), EvalError> {
        self.eval(FunctionId::JacobianTip, &[q], &mut [jac])
    }
    /// Its time derivative along `qd` into `jdot` (6 n).
    #[inline]
    fn jacobian_tip_dot(
        &mut self,
        q: &[f64],
        qd: &[f64],
        jdot: &mut [f64],
    ) -> Result<(), EvalError> {
        self.eval(FunctionId::JacobianTipDot, &[q, qd], &mut [jdot])
    }
    /// `J_dot(q, qd) qd`.
    #[inline]
    fn jdot_qd(&mut self, q: &[f64], qd: &[f64]) -> Result<[f64; 6], EvalError> {
        let mut a = [0.0; 6];
        self.eval(FunctionId::JdotQd, &[q, qd], &mut [&mut a[..]])?;
        Ok(a)
    }
    /// Pose, Jacobian (into `jac`) and `J_dot qd` in one call.
    #[inline]
    fn kinematics(
        &mut self,
        q: &[f64],
        qd: &[f64],
        jac: &mut [f64],
    ) -> Result<(UnitDualQuat<f64>, [f64; 6]), EvalError> {
        let (mut x, mut a) = ([0.0; 8], [0.0; 6]);
        self.eval(
            FunctionId::Kinematics,
            &[q, qd],
            &mut [&mut x[..], jac, &mut a[..]],
        )?;
        Ok((UnitDualQuat::new_unchecked(DualQuat::from_array(x)), a))
    }
    /// Inverse dynamics `tau = M qdd + C qd + g` (RNEA).
    #[inline]
    fn rnea(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), EvalError> {
        self.eval(FunctionId::Rnea, &[q, qd, qdd], &mut [tau])
    }
    /// The joint-space inertia matrix `M(q)` (CRBA) into `m` (n n).
    #[inline]
    fn mass_matrix(&mut self, q: &[f64], m: &mut [f64]) -> Result<(), EvalError> {
        self.eval(FunctionId::MassMatrix, &[q], &mut [m])
    }
    /// `h = C(q, qd) qd + g(q)`.
    #[inline]
    fn nonlinear(&mut self, q: &[f64], qd: &[f64], h: &mut [f64]) -> Result<(), EvalError> {
        self.eval(FunctionId::Nonlinear, &[q, qd], &mut [h])
    }
    /// The gravity torque `g(q)`.
    #[inline]
    fn gravity(&mut self, q: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.eval(FunctionId::Gravity, &[q], &mut [g])
    }
    /// Forward dynamics `qdd = M^-1 (tau - h)` (ABA).
    #[inline]
    fn aba(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), EvalError> {
        self.eval(FunctionId::Aba, &[q, qd, tau], &mut [qdd])
    }
    /// `d tau / d q` and `d tau / d qd` of RNEA at `(q, qd, qdd)`, each row-major n x n
    /// (`dtau_dq[i n + j] = d tau_i / d q_j`); `d tau / d qdd` is [`mass_matrix`](Self::mass_matrix).
    #[inline]
    fn rnea_derivatives(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        dtau_dq: &mut [f64],
        dtau_dqd: &mut [f64],
    ) -> Result<(), EvalError> {
        self.eval(
            FunctionId::RneaDerivatives,
            &[q, qd, qdd],
            &mut [dtau_dq, dtau_dqd],
        )
    }
    /// `d qdd / d q`, `d qdd / d qd` of ABA at `(q, qd, tau)` and `M(q)^-1`
    /// (`= d qdd / d tau`), each row-major n x n.
    #[inline]
    fn aba_derivatives(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        dqdd_dq: &mut [f64],
        dqdd_dqd: &mut [f64],
        minv: &mut [f64],
    ) -> Result<(), EvalError> {
        self.eval(
            FunctionId::AbaDerivatives,
            &[q, qd, tau],
            &mut [dqdd_dq, dqdd_dqd, minv],
        )
    }
    /// The inverse mass matrix `M(q)^-1`, row-major n x n, computed directly (one
    /// articulated-body pass), not by inverting `M`.
    #[inline]
    fn mass_matrix_inverse(&mut self, q: &[f64], minv: &mut [f64]) -> Result<(), EvalError> {
        self.eval(FunctionId::MassMatrixInverse, &[q], &mut [minv])
    }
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
    fn backend(&self) -> Backend {
        (**self).backend()
    }
    fn massless_from(&self) -> Option<usize> {
        (**self).massless_from()
    }
    fn eval_rows(
        &mut self,
        f: FunctionId,
        inputs: &[&[f64]],
        outputs: &mut [&mut [f64]],
        failed: &mut dyn FnMut(usize, EvalError),
    ) -> Result<(), EvalError> {
        (**self).eval_rows(f, inputs, outputs, failed)
    }
    fn eval(
        &mut self,
        f: FunctionId,
        inputs: &[&[f64]],
        outputs: &mut [&mut [f64]],
    ) -> Result<(), EvalError> {
        (**self).eval(f, inputs, outputs)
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
    fn jacobian_tip(&mut self, q: &[f64], jac: &mut [f64]) -> Result<(), EvalError> {
        (**self).jacobian_tip(q, jac)
    }
    fn jacobian_tip_dot(
        &mut self,
        q: &[f64],
        qd: &[f64],
        jdot: &mut [f64],
    ) -> Result<(), EvalError> {
        (**self).jacobian_tip_dot(q, qd, jdot)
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
    fn rnea_derivatives(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        dtau_dq: &mut [f64],
        dtau_dqd: &mut [f64],
    ) -> Result<(), EvalError> {
        (**self).rnea_derivatives(q, qd, qdd, dtau_dq, dtau_dqd)
    }
    fn aba_derivatives(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        dqdd_dq: &mut [f64],
        dqdd_dqd: &mut [f64],
        minv: &mut [f64],
    ) -> Result<(), EvalError> {
        (**self).aba_derivatives(q, qd, tau, dqdd_dq, dqdd_dqd, minv)
    }
    fn mass_matrix_inverse(&mut self, q: &[f64], minv: &mut [f64]) -> Result<(), EvalError> {
        (**self).mass_matrix_inverse(q, minv)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn all_finite_is_is_finite_of_every_entry() {
        let finite = [
            0.0,
            -0.0,
            5e-324,
            -5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            1.0,
        ];
        let bad = [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, -f64::NAN];
        assert!(super::all_finite(&finite));
        assert!(super::all_finite(&[]));
        for b in bad {
            for at in 0..=finite.len() {
                let mut x = finite.to_vec();
                x.insert(at, b);
                assert!(!super::all_finite(&x), "{b} at {at}");
            }
        }
    }

    #[test]
    fn check_input_names_the_first_non_finite_entry() {
        use super::{check_input, EvalError};
        assert_eq!(check_input("q", &[0.0, 1.0, -2.0], 3), Ok(()));
        let e = check_input("qd", &[0.0, f64::INFINITY, f64::NAN], 3);
        assert!(
            matches!(e, Err(EvalError::NonFinite { arg: "qd", index: 1, value }) if value == f64::INFINITY),
            "{e:?}"
        );
        let e = check_input("q", &[0.0; 2], 3);
        assert!(
            matches!(
                e,
                Err(EvalError::Dimension {
                    arg: "q",
                    expected: 3,
                    got: 2
                })
            ),
            "{e:?}"
        );
    }
}
