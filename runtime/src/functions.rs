//! The table of the functions udq computes for a chain: each listed once, with its name,
//! documentation, inputs and outputs, and bound once to the algorithms that compute it
//! ([`evaluate`], generic over [`Scalar`](crate::Scalar)).
//!
//! Everything else is driven from this table: `udq-codegen` traces [`evaluate_traced`]
//! ([`evaluate`] up to an entry's [`Epilogue`], if it has one) on its symbolic scalar for
//! every entry and emits one function per entry and the
//! [`Kinodynamics::eval`](crate::Kinodynamics::eval) dispatch of generated modules; the
//! generic path ([`GenericChain`](crate::GenericChain)) checks arguments from it; the
//! command line's cross-check, the reference-case format (`udq eval`) and the benchmarks
//! iterate over it. Adding a function is one entry in [`FUNCTIONS`] and one arm in
//! [`evaluate`] (and, if callers want one, a typed method on `Kinodynamics`).

/// An input of a function: a joint-space vector of `n` entries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Input {
    /// Joint positions.
    Q,
    /// Joint velocities.
    Qd,
    /// Joint accelerations.
    Qdd,
    /// Joint torques (forces for prismatic joints).
    Tau,
}

impl Input {
    /// The argument's name in signatures and errors.
    pub const fn name(self) -> &'static str {
        match self {
            Input::Q => "q",
            Input::Qd => "qd",
            Input::Qdd => "qdd",
            Input::Tau => "tau",
        }
    }
    /// Its key in the reference-case format (`tests/data/README.md`).
    pub const fn case_key(self) -> &'static str {
        match self {
            Input::Q => "q",
            Input::Qd => "qd",
            Input::Qdd => "qdd",
            Input::Tau => "tau_in",
        }
    }
}

/// What an output holds, and so its length for an `n`-joint chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// A unit dual quaternion `[rw, rx, ry, rz, dw, dx, dy, dz]` (8).
    Pose,
    /// A twist or spatial acceleration `(w; v0)` (6).
    Twist,
    /// A joint-space vector (n).
    Joints,
    /// A 6 x n matrix, column-major: entry `[6 i + k]` is row k of column i (6 n).
    Jacobian,
    /// An n x n matrix, row-major: entry `[i n + j]` is row i, column j (n n).
    JointMatrix,
}

impl Shape {
    /// The number of entries for an `n`-joint chain.
    pub const fn len(self, n: usize) -> usize {
        match self {
            Shape::Pose => 8,
            Shape::Twist => 6,
            Shape::Joints => n,
            Shape::Jacobian => 6 * n,
            Shape::JointMatrix => n * n,
        }
    }
}

/// One output array of a function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Output {
    /// The argument's name in generated signatures and errors.
    pub name: &'static str,
    pub shape: Shape,
    /// Its key in the reference-case format, if it has one there.
    pub case_key: Option<&'static str>,
}

/// Which function; `FUNCTIONS[id as usize].id == id`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FunctionId {
    Fk,
    Jacobian,
    JacobianDot,
    JacobianTip,
    JacobianTipDot,
    JdotQd,
    Kinematics,
    Rnea,
    MassMatrix,
    Nonlinear,
    Gravity,
    Aba,
    RneaDerivatives,
    AbaDerivatives,
    MassMatrixInverse,
}

impl FunctionId {
    /// This function's entry in [`FUNCTIONS`].
    pub const fn spec(self) -> &'static Function {
        &FUNCTIONS[self as usize]
    }
}

/// One function udq computes for a chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Function {
    pub id: FunctionId,
    /// Its name: the generated function's, the benchmark's (`NAME/ROBOT/PATH`), the
    /// cross-check's.
    pub name: &'static str,
    /// What it computes (the generated function's doc comment).
    pub doc: &'static str,
    pub inputs: &'static [Input],
    pub outputs: &'static [Output],
    /// For functions that divide by the mass matrix: what to call it when an output is
    /// not finite ([`EvalError::Singular`](crate::EvalError::Singular)).
    pub singular: Option<&'static str>,
    /// A robot-independent dense step that ends the function, if it has one: generated
    /// code calls it after its traced straight-line part instead of unrolling it.
    pub epilogue: Option<Epilogue>,
}

/// The last step of a function when it is dense linear algebra that does not depend on
/// the robot: [`evaluate_traced`] computes everything before it (what `udq-codegen`
/// traces into straight-line code), and the generated function then calls the runtime
/// for it, as [`evaluate`] does.
///
/// Unrolled, such a step has no structure for the generator to exploit and only adds
/// code: on Baxter the two products of [`Epilogue::SweepThenNegMinvProducts`] were 1354
/// of `aba_derivatives`' 8878 operations, about 11 KB of machine code, which took the
/// function past the 64 KB instruction cache and made it slower than the traced part
/// followed by the call; the derivatives' passes tip to base (composite sums of dense
/// inertias) halved `rnea_derivatives`' machine code when they left it, and took
/// `aba_derivatives`' from 70 to 46 KB (all measured in docs/generator.md, "Derivatives
/// of the dynamics").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Epilogue {
    /// The traced part leaves, in place of outputs 0 and 1, one array `terms`: the
    /// per-joint results of the passes base to tip
    /// ([`rnea_derivative_terms`](crate::dynamics::derivatives::rnea_derivative_terms));
    /// the passes tip to base then write outputs 0 and 1
    /// ([`derivative_sweep`](crate::dynamics::sweep::derivative_sweep)).
    DerivativeSweep,
    /// [`Self::DerivativeSweep`] followed by two products: the traced part leaves `terms`
    /// in place of outputs 0 and 1 and `M^-1` in output 2
    /// ([`aba_derivative_sweep_terms`](crate::dynamics::derivatives::aba_derivative_sweep_terms)),
    /// the sweep writes `d tau / d q` and `d tau / d qd` (at the function's `qdd`) into
    /// outputs 0 and 1, and these become `-M^-1 d tau / d q` and `-M^-1 d tau / d qd`
    /// ([`neg_product`](crate::algebra::dense::neg_product)).
    SweepThenNegMinvProducts,
}

impl Epilogue {
    /// The length of the `terms` array the traced part writes in place of outputs 0 and
    /// 1 for an `n`-joint chain, if it writes one (both epilogues do; without one the
    /// traced part would write every output). Every place that runs or emits an
    /// epilogue (the generic path's [`evaluate`], the tracer, the generator's call, the
    /// operation counts) reads this and [`Self::products`].
    pub const fn terms(self, n: usize) -> Option<usize> {
        match self {
            Epilogue::DerivativeSweep | Epilogue::SweepThenNegMinvProducts => {
                Some(crate::dynamics::sweep::TERMS_PER_JOINT * n)
            }
        }
    }

    /// The epilogue's products, as data: `(products, by)`, output `k` of `products`
    /// becomes `-o[by] o[k]` ([`neg_product`](crate::algebra::dense::neg_product), `n`
    /// x `n`), `o[by]` unchanged; none for [`Epilogue::DerivativeSweep`].
    pub const fn products(self) -> (&'static [usize], usize) {
        match self {
            Epilogue::DerivativeSweep => (&[], 0),
            Epilogue::SweepThenNegMinvProducts => (&[0, 1], 2),
        }
    }

    /// The operations of the products for an `n`-joint chain: `(adds, muls, negs)`, per
    /// product `n^3` multiply-adds and `n^2` negations (of `o[by]`'s entries). (The
    /// generator counts the sweep's by tracing it.)
    pub const fn product_op_count(self, n: usize) -> (usize, usize, usize) {
        let k = self.products().0.len();
        (k * n * n * n, k * n * n * n, k * n * n)
    }

    /// Runs the products on the outputs `o` (as [`Self::products`] says), with `scratch`
    /// (`n n` entries) for each operand in turn.
    #[cfg(feature = "std")]
    fn apply_products<S: crate::scalar::Scalar>(
        self,
        n: usize,
        o: &mut [&mut [S]],
        scratch: &mut [S],
    ) {
        let (products, by) = self.products();
        for &k in products {
            scratch[..n * n].copy_from_slice(&o[k][..n * n]);
            let (a, out) = if k < by {
                let (lo, hi) = o.split_at_mut(by);
                (&*hi[0], &mut *lo[k])
            } else {
                let (lo, hi) = o.split_at_mut(k);
                (&*lo[by], &mut *hi[0])
            };
            crate::algebra::dense::neg_product(n, a, &scratch[..n * n], out);
        }
    }
}

const fn out(name: &'static str, shape: Shape, case_key: Option<&'static str>) -> Output {
    Output {
        name,
        shape,
        case_key,
    }
}

use Input::{Qd, Qdd, Tau, Q};

/// Every function, in [`FunctionId`] order.
pub const FUNCTIONS: [Function; 15] = [
    Function {
        id: FunctionId::Fk,
        name: "fk",
        doc: "Forward kinematics: the tip pose `x_c(q)` as a unit dual quaternion `[rw, rx, ry, rz, dw, dx, dy, dz]` (eq 18).",
        inputs: &[Q],
        outputs: &[out("pose", Shape::Pose, Some("pose_udq"))],
        singular: None,
        epilogue: None,
    },
    Function {
        id: FunctionId::Jacobian,
        name: "jacobian",
        doc: "The screw Jacobian (eq 19-21), 6 x n column-major: `jacobian[6 i + k]` is row k (`wx wy wz v0x v0y v0z`) of column i.",
        inputs: &[Q],
        outputs: &[out("jacobian", Shape::Jacobian, Some("jacobian"))],
        singular: None,
        epilogue: None,
    },
    Function {
        id: FunctionId::JacobianDot,
        name: "jacobian_dot",
        doc: "The time derivative of the screw Jacobian along `qd` (eq 38), layout of `jacobian`.",
        inputs: &[Q, Qd],
        outputs: &[out("jacobian_dot", Shape::Jacobian, Some("jacobian_dot"))],
        singular: None,
        epilogue: None,
    },
    Function {
        id: FunctionId::JacobianTip,
        name: "jacobian_tip",
        doc: "The tip Jacobian, world-aligned at the tip (Pinocchio's `LOCAL_WORLD_ALIGNED`), layout of `jacobian`: rows `wx wy wz vx vy vz`, `v` the velocity of the tip origin (`v = v0 + w x p`, `p` the tip position; eq 23).",
        inputs: &[Q],
        outputs: &[out("jacobian_tip", Shape::Jacobian, Some("jacobian_tip"))],
        singular: None,
        epilogue: None,
    },
    Function {
        id: FunctionId::JacobianTipDot,
        name: "jacobian_tip_dot",
        doc: "The time derivative of `jacobian_tip` along `qd`, layout of `jacobian`; `jacobian_tip qdd + jacobian_tip_dot qd` is the tip origin's conventional acceleration (eq 24) under the angular one.",
        inputs: &[Q, Qd],
        outputs: &[out("jacobian_tip_dot", Shape::Jacobian, Some("jacobian_tip_dot"))],
        singular: None,
        epilogue: None,
    },
    Function {
        id: FunctionId::JdotQd,
        name: "jdot_qd",
        doc: "`J_dot(q, qd) qd`, the velocity-product term of the tip's spatial acceleration.",
        inputs: &[Q, Qd],
        outputs: &[out("jdot_qd", Shape::Twist, Some("jdot_qd"))],
        singular: None,
        epilogue: None,
    },
    Function {
        id: FunctionId::Kinematics,
        name: "kinematics",
        doc: "Pose, screw Jacobian and `J_dot qd` in one pass, sharing all common work.",
        inputs: &[Q, Qd],
        outputs: &[
            out("pose", Shape::Pose, None),
            out("jacobian", Shape::Jacobian, None),
            out("jdot_qd", Shape::Twist, None),
        ],
        singular: None,
        epilogue: None,
    },
    Function {
        id: FunctionId::Rnea,
        name: "rnea",
        doc: "Inverse dynamics `tau = M(q) qdd + C(q, qd) qd + g(q)` (RNEA), under the model's gravity (default (0, 0, -9.81) in the base frame).",
        inputs: &[Q, Qd, Qdd],
        outputs: &[out("tau", Shape::Joints, Some("tau"))],
        singular: None,
        epilogue: None,
    },
    Function {
        id: FunctionId::MassMatrix,
        name: "mass_matrix",
        doc: "The joint-space inertia matrix `M(q)` (CRBA), row-major n x n.",
        inputs: &[Q],
        outputs: &[out("mass_matrix", Shape::JointMatrix, Some("mass_matrix"))],
        singular: None,
        epilogue: None,
    },
    Function {
        id: FunctionId::Nonlinear,
        name: "nonlinear",
        doc: "`h = C(q, qd) qd + g(q)`.",
        inputs: &[Q, Qd],
        outputs: &[out("h", Shape::Joints, Some("nonlinear"))],
        singular: None,
        epilogue: None,
    },
    Function {
        id: FunctionId::Gravity,
        name: "gravity",
        doc: "The gravity torque `g(q)`.",
        inputs: &[Q],
        outputs: &[out("g", Shape::Joints, Some("gravity_torque"))],
        singular: None,
        epilogue: None,
    },
    Function {
        id: FunctionId::Aba,
        name: "aba",
        doc: "Forward dynamics `qdd = M(q)^-1 (tau - h(q, qd))`: up to 16 joints CRBA's `M`, RNEA's `h` and an `L D L^T` solve, above that ABA.",
        inputs: &[Q, Qd, Tau],
        outputs: &[out("qdd", Shape::Joints, Some("qdd_aba"))],
        singular: Some("forward dynamics"),
        epilogue: None,
    },
    Function {
        id: FunctionId::RneaDerivatives,
        name: "rnea_derivatives",
        doc: "`d tau / d q` and `d tau / d qd` of `tau = RNEA(q, qd, qdd)`, row-major n x n (`dtau_dq[i n + j] = d tau_i / d q_j`); `d tau / d qdd` is `mass_matrix`.",
        inputs: &[Q, Qd, Qdd],
        outputs: &[
            out("dtau_dq", Shape::JointMatrix, Some("rnea_dq")),
            out("dtau_dqd", Shape::JointMatrix, Some("rnea_dqd")),
        ],
        singular: None,
        epilogue: Some(Epilogue::DerivativeSweep),
    },
    Function {
        id: FunctionId::AbaDerivatives,
        name: "aba_derivatives",
        doc: "`d qdd / d q`, `d qdd / d qd` of `qdd = ABA(q, qd, tau)` and `M(q)^-1` (`= d qdd / d tau`), row-major n x n.",
        inputs: &[Q, Qd, Tau],
        outputs: &[
            out("dqdd_dq", Shape::JointMatrix, Some("aba_dq")),
            out("dqdd_dqd", Shape::JointMatrix, Some("aba_dqd")),
            out("minv", Shape::JointMatrix, None),
        ],
        singular: Some("the forward-dynamics derivatives"),
        epilogue: Some(Epilogue::SweepThenNegMinvProducts),
    },
    Function {
        id: FunctionId::MassMatrixInverse,
        name: "mass_matrix_inverse",
        doc: "The inverse joint-space inertia matrix `M(q)^-1`, row-major n x n: the `L D L^T` inverse of CRBA's `M` up to 16 joints, the articulated-body sweeps above.",
        inputs: &[Q],
        outputs: &[out("minv", Shape::JointMatrix, Some("mass_matrix_inverse"))],
        singular: Some("the inverse mass matrix"),
        epilogue: None,
    },
];

/// The function named `name`.
pub fn find(name: &str) -> Option<&'static Function> {
    FUNCTIONS.iter().find(|f| f.name == name)
}

impl Function {
    /// Zeroed output arrays of the right lengths for an `n`-joint chain.
    #[cfg(feature = "std")]
    pub fn output_buffers(&self, n: usize) -> std::vec::Vec<std::vec::Vec<f64>> {
        self.outputs
            .iter()
            .map(|o| std::vec![0.0; o.shape.len(n)])
            .collect()
    }

    /// Checks the number, lengths and finiteness of the arguments of a call on an
    /// `n`-joint chain.
    pub fn check_arguments(
        &self,
        n: usize,
        inputs: &[&[f64]],
        outputs: &[&mut [f64]],
    ) -> Result<(), crate::EvalError> {
        self.check_arity(inputs.len(), outputs.len())?;
        for (k, x) in self.inputs.iter().zip(inputs) {
            crate::check_input(k.name(), x, n)?;
        }
        for (o, y) in self.outputs.iter().zip(outputs) {
            crate::check_output(o.name, y, o.shape.len(n))?;
        }
        Ok(())
    }

    /// Checks the number of input and output arrays of a call.
    #[inline]
    pub fn check_arity(&self, inputs: usize, outputs: usize) -> Result<(), crate::EvalError> {
        if inputs != self.inputs.len() || outputs != self.outputs.len() {
            return Err(self.arity_error(inputs, outputs));
        }
        Ok(())
    }

    /// The error of a call with `inputs` input and `outputs` output arrays.
    pub const fn arity_error(&self, inputs: usize, outputs: usize) -> crate::EvalError {
        crate::EvalError::Arity {
            function: self.name,
            inputs: (self.inputs.len(), inputs),
            outputs: (self.outputs.len(), outputs),
        }
    }

    /// For a function with a [`singular`](Self::singular) name: an error unless every
    /// output is finite.
    #[inline]
    pub fn check_outputs(&self, outputs: &[&mut [f64]]) -> Result<(), crate::EvalError> {
        match self.singular {
            Some(what) if !outputs.iter().all(|o| crate::all_finite(o)) => {
                Err(crate::EvalError::Singular { what })
            }
            _ => Ok(()),
        }
    }
}

#[cfg(feature = "std")]
mod evaluate {
    use super::FunctionId;
    use crate::algebra::Twist;
    use crate::model::ChainParams;
    use crate::scalar::Scalar;
    use crate::workspace::Workspace;
    use crate::{dynamics, kinematics};

    fn write_twists<S: Scalar>(cols: &[Twist<S>], out: &mut [S]) {
        for (c, o) in cols.iter().zip(out.chunks_exact_mut(6)) {
            o.copy_from_slice(&c.to_array());
        }
    }

    /// Evaluates function `f` of the chain `p` with the runtime's generic algorithms: the
    /// one binding of each table entry to the algorithms that compute it. `f64` runs it
    /// on the generic path; `udq-codegen` runs it on its symbolic scalar to trace the
    /// generated code.
    ///
    /// The arguments must have the numbers and lengths of `f`'s entry in
    /// [`FUNCTIONS`](super::FUNCTIONS) (checked by
    /// [`Function::check_arguments`](super::Function::check_arguments)); every output
    /// entry is written.
    pub fn evaluate<S: Scalar>(
        f: FunctionId,
        p: &ChainParams<S>,
        ws: &mut Workspace<S>,
        i: &[&[S]],
        o: &mut [&mut [S]],
    ) {
        let Some(e) = f.spec().epilogue else {
            return evaluate_traced(f, p, ws, i, o);
        };
        let n = p.dof();
        match (e.terms(n), &mut *o) {
            (Some(_), [dq, dqd, rest @ ..]) => {
                // the traced part writes `terms` in place of outputs 0 and 1, which the
                // sweep then writes
                let mut terms = core::mem::take(&mut ws.terms);
                match rest {
                    [] => evaluate_traced(f, p, ws, i, &mut [&mut terms[..]]),
                    [c] => evaluate_traced(f, p, ws, i, &mut [&mut terms[..], &mut **c]),
                    _ => unreachable!("no epilogue with terms has more than 3 outputs"),
                }
                dynamics::sweep::derivative_sweep(n, &mut terms, dq, dqd);
                ws.terms = terms;
            }
            (Some(_), _) => unreachable!("an epilogue with terms has outputs 0 and 1"),
            (None, o) => evaluate_traced(f, p, ws, i, o),
        }
        let mut scratch = core::mem::take(&mut ws.mat_a);
        e.apply_products(n, o, &mut scratch);
        ws.mat_a = scratch;
    }

    /// The part of function `f` that `udq-codegen` traces: all of it for a function
    /// without an [`Epilogue`](super::Epilogue); for one with, everything before the
    /// epilogue, which leaves its operands in `o`: the array `terms` in place of outputs 0
    /// and 1 where the epilogue has them ([`Epilogue::terms`](super::Epilogue::terms)),
    /// else the outputs ([`Epilogue::products`](super::Epilogue::products)). [`evaluate`]
    /// is this followed by the entry's epilogue, so that the two cannot drift apart.
    pub fn evaluate_traced<S: Scalar>(
        f: FunctionId,
        p: &ChainParams<S>,
        ws: &mut Workspace<S>,
        i: &[&[S]],
        o: &mut [&mut [S]],
    ) {
        match f {
            FunctionId::Fk => {
                o[0].copy_from_slice(&kinematics::forward_kinematics(p, i[0]).to_array());
            }
            FunctionId::Jacobian => {
                kinematics::screw_jacobian(p, i[0], &mut ws.jac);
                write_twists(&ws.jac, o[0]);
            }
            FunctionId::JacobianDot => {
                kinematics::screw_jacobian(p, i[0], &mut ws.jac);
                kinematics::jacobian_derivative(&ws.jac, i[1], &mut ws.jdot);
                write_twists(&ws.jdot, o[0]);
            }
            FunctionId::JacobianTip => {
                let x = kinematics::screw_jacobian(p, i[0], &mut ws.jac);
                kinematics::tip_jacobian(&mut ws.jac, x.translation());
                write_twists(&ws.jac, o[0]);
            }
            FunctionId::JacobianTipDot => {
                let x = kinematics::screw_jacobian(p, i[0], &mut ws.jac);
                kinematics::jacobian_derivative(&ws.jac, i[1], &mut ws.jdot);
                kinematics::tip_jacobian_derivative(&ws.jac, &mut ws.jdot, i[1], x.translation());
                write_twists(&ws.jdot, o[0]);
            }
            FunctionId::JdotQd => {
                let (_, a) = kinematics::kinematics(p, i[0], i[1], &mut ws.jac);
                o[0].copy_from_slice(&a.to_array());
            }
            FunctionId::Kinematics => {
                let (x, a) = kinematics::kinematics(p, i[0], i[1], &mut ws.jac);
                o[0].copy_from_slice(&x.to_array());
                write_twists(&ws.jac, o[1]);
                o[2].copy_from_slice(&a.to_array());
            }
            FunctionId::Rnea => dynamics::rnea(p, ws, i[0], i[1], i[2], o[0]),
            FunctionId::MassMatrix => dynamics::mass_matrix(p, ws, i[0], o[0]),
            FunctionId::Nonlinear => dynamics::nonlinear_effects(p, ws, i[0], i[1], o[0]),
            FunctionId::Gravity => dynamics::gravity_torque(p, ws, i[0], o[0]),
            FunctionId::Aba => dynamics::forward_dynamics(p, ws, i[0], i[1], i[2], o[0]),
            // the traced part: what Epilogue::DerivativeSweep takes
            FunctionId::RneaDerivatives => {
                dynamics::derivatives::rnea_derivative_terms(p, ws, i[0], i[1], i[2], o[0])
            }
            // the traced part: what Epilogue::SweepThenNegMinvProducts takes
            FunctionId::AbaDerivatives => {
                let [terms, minv] = o else { unreachable!() };
                dynamics::derivatives::aba_derivative_sweep_terms(
                    p, ws, i[0], i[1], i[2], terms, minv,
                )
            }
            FunctionId::MassMatrixInverse => dynamics::mass_matrix_inverse(p, ws, i[0], o[0]),
        }
    }
}

#[cfg(feature = "std")]
pub use evaluate::{evaluate, evaluate_traced};

// The table is in `FunctionId` order (what `FunctionId::spec` relies on).
const _: () = {
    let mut k = 0;
    while k < FUNCTIONS.len() {
        assert!(FUNCTIONS[k].id as usize == k);
        k += 1;
    }
};
