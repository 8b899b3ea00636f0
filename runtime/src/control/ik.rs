//! Inverse kinematics by damped least squares on the UDQ error, used to start the
//! experiment exactly on the trajectory.

use super::laws::pose_error;
use super::ControlError;
use crate::algebra::UnitDualQuat;
use crate::interface::Kinodynamics;
use nalgebra::{DMatrix, DVector};

/// Solves `fk(q) = target` from `seed`: each step moves along the spatial twist
/// `2 ln(x_d x_c*)` with `dq = J^T (J J^T + lambda^2)^-1 xi`, plus a pull towards the seed
/// in the Jacobian's null space while the error is above 1e-4; joints are kept within
/// their limits. Converges when the
/// screw error is below `tol` (rad / m); otherwise an error names the residual.
pub fn solve_ik(
    kd: &mut dyn Kinodynamics,
    target: &UnitDualQuat<f64>,
    seed: &[f64],
    tol: f64,
) -> Result<Vec<f64>, ControlError> {
    let n = kd.dof();
    if seed.len() != n {
        return Err(ControlError::Length {
            what: "IK seed",
            len: seed.len(),
            dof: n,
        });
    }
    ControlError::check_finite("IK seed", seed)?;
    ControlError::check_finite("IK target", &target.to_array())?;
    let mut q = seed.to_vec();
    let mut jac = vec![0.0; 6 * n];
    let mut err = f64::INFINITY;
    let mut steps = 0;
    for _ in 0..500 {
        steps += 1;
        let x = kd.fk(&q)?;
        let xi = pose_error(target, &x).ln().scale(2.0).to_array();
        err = xi.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if err < tol {
            return Ok(q);
        }
        kd.jacobian(&q, &mut jac)?;
        let j = DMatrix::from_column_slice(6, n, &jac);
        let jjt = &j * j.transpose() + DMatrix::identity(6, 6) * 1e-10;
        let Some(chol) = jjt.cholesky() else { break };
        let b = DVector::from_row_slice(&xi);
        let mut dq = j.transpose() * chol.solve(&b);
        // null-space pull towards the seed while far away (it leaks through the
        // regulariser, so it stops before the final Newton steps)
        if err > 1e-4 {
            let pull = DVector::from_fn(n, |i, _| 0.1 * (seed[i] - q[i]));
            let jp = j.transpose() * chol.solve(&(&j * &pull));
            dq += pull - jp;
        }
        let step = dq.amax();
        let scale = if step > 0.5 { 0.5 / step } else { 1.0 };
        for i in 0..n {
            let l = kd.joint_limits(i);
            q[i] = (q[i] + scale * dq[i]).clamp(l.lower, l.upper);
        }
    }
    Err(ControlError::IkDidNotConverge { error: err, steps })
}
