//! The joint-space inertia matrix by the composite-rigid-body algorithm
//! (Featherstone 2008, table 6.2).

use crate::kinematics::joint_transform;
use crate::model::ChainParams;
use crate::scalar::Scalar;
use crate::workspace::Workspace;

/// `M(q)`, written row-major into `m` (`m[i * n + j]`), both triangles.
///
/// `I^c_i = I_i + X_{i+1}^* I^c_{i+1} X_{i+1}`; `F = I^c_i S_i`, `M_ii = S_i^T F`, then
/// `F = X_j^T F` down the chain and `M_ij = M_ji = S_j^T F`.
#[inline]
pub fn mass_matrix<S: Scalar>(p: &ChainParams<S>, ws: &mut Workspace<S>, q: &[S], m: &mut [S]) {
    for i in 0..p.dof() {
        ws.x[i] = joint_transform(&p.joints[i], q[i]);
    }
    mass_matrix_of_transforms(p, ws, m);
}

/// [`mass_matrix`] from the joint transforms already in `ws.x` (as [`mass_matrix`]'s
/// first loop or [`rnea`](super::rnea::rnea) leaves them, at the same `q`): forward
/// dynamics runs RNEA first and so computes each transform once on the generic path.
#[inline]
pub(crate) fn mass_matrix_of_transforms<S: Scalar>(
    p: &ChainParams<S>,
    ws: &mut Workspace<S>,
    m: &mut [S],
) {
    let n = p.dof();
    for i in 0..n {
        ws.ic[i] = p.joints[i].inertia;
    }
    for i in (1..n).rev() {
        let up = ws.ic[i].to_parent(&ws.x[i]);
        ws.ic[i - 1] = ws.ic[i - 1].add(&up);
    }
    for i in 0..n {
        let mut f = ws.ic[i].mul_motion(&p.joints[i].subspace);
        m[i * n + i] = f.dot_motion(&p.joints[i].subspace);
        let mut j = i;
        while j > 0 {
            f = ws.x[j].force_to_parent(&f);
            j -= 1;
            let mij = f.dot_motion(&p.joints[j].subspace);
            m[i * n + j] = mij;
            m[j * n + i] = mij;
        }
    }
}
