//! The derivatives' passes tip to base ([`derivative_sweep`]): robot-independent dense
//! algebra on the per-joint results of the passes base to tip, which generated code
//! calls instead of unrolling it (`functions::Epilogue`). Without `std` too, like the
//! rest of what generated modules call.

use crate::algebra::{cross_force, Motion, RigidInertia, Sym3, Vec3, Wrench};
use crate::scalar::Scalar;

/// Entries per joint of the array that
/// [`rnea_derivative_terms`](super::derivatives::rnea_derivative_terms) leaves for
/// [`derivative_sweep`]: `S_i`, `S'_i`, `psi_i`, `f_i` (6 each), `I_i` and `I'_i` (10
/// each: mass, `h`, `I_o` as `xx yy zz xy xz yz`), `h_i` (6).
pub const TERMS_PER_JOINT: usize = 50;

/// Passes 3 and 4 (tip to base), from the `terms` of
/// [`rnea_derivative_terms`](super::derivatives::rnea_derivative_terms): the
/// composite inertias `I^c_i`, their rates, momenta `h^c_i` and forces `F_i` as running
/// sums, and row i of both derivatives (the table in
/// [`derivatives`](super::derivatives)): for `k <= i` `d tau_i / d q_k = (I^c_i S_i) . psi_k + ((B^c_i)^T S_i) . S'_k` and
/// `d tau_i / d qd_k = 2 (I^c_i S_i) . S'_k + ((B^c_i)^T S_i) . S_k`; for `k > i`
/// `dh_k . S_i` and `dk_k . S_i` with `dh_k = S_k x* F_k + I^c_k psi_k + B^c_k S'_k`
/// and `dk_k = 2 I^c_k S'_k + B^c_k S_k`, which it keeps in joint k's `terms` in place
/// of `I_k` and `I'_k` (read by then).
///
/// Nothing here depends on the robot: the composites are dense sums. Generated code calls
/// [`derivative_sweep_n`] for it (`Epilogue::DerivativeSweep`) instead of unrolling it.
///
/// Always inlined, so that each caller's copy is compiled for the caller's target
/// features: the lane kernels' out-of-line wrappers have them, a separate instance of
/// this function would not (a default build then ran the batched sweep at 8.5 us per
/// state instead of 0.4).
#[inline(always)]
pub fn derivative_sweep<S: Scalar>(
    n: usize,
    terms: &mut [S],
    dtau_dq: &mut [S],
    dtau_dqd: &mut [S],
) {
    const T: usize = TERMS_PER_JOINT;
    let (mut icc, mut icdotc, mut hcc, mut fc) = (
        RigidInertia::zero(),
        RigidInertia::zero(),
        Wrench::zero(),
        Wrench::zero(),
    );
    for i in (0..n).rev() {
        let t = &terms[T * i..T * (i + 1)];
        let (s, sdot, psi) = (
            motion_from(&t[0..6]),
            motion_from(&t[6..12]),
            motion_from(&t[12..18]),
        );
        let (f, ic, icdot, hc) = (
            wrench_from(&t[18..24]),
            inertia_from(&t[24..34]),
            inertia_from(&t[34..44]),
            wrench_from(&t[44..50]),
        );
        if i + 1 < n {
            icc = ic.add(&icc);
            icdotc = icdot.add(&icdotc);
            hcc = hc + hcc;
            fc = f + fc;
        } else {
            (icc, icdotc, hcc, fc) = (ic, icdot, hc, f);
        }
        // I^c S, and B^c S = I'^c S + S x* h^c, (B^c)^T S = I'^c S - S x* h^c
        let icdot_s = icdotc.mul_motion(&s);
        let s_h = cross_force(&s, &hcc);
        let ic_s = icc.mul_motion(&s);
        let bt_s = icdot_s - s_h;
        let b_s = icdot_s + s_h;
        let b_sdot = icdotc.mul_motion(&sdot) + cross_force(&sdot, &hcc);
        let dh = cross_force(&s, &fc) + icc.mul_motion(&psi) + b_sdot;
        let ic_sdot = icc.mul_motion(&sdot);
        let dk = ic_sdot + ic_sdot + b_s;
        let t = &mut terms[T * i..T * (i + 1)];
        t[24..30].copy_from_slice(&wrench_to_array(&dh));
        t[30..36].copy_from_slice(&wrench_to_array(&dk));
        let row = i * n;
        for k in 0..=i {
            let tk = &terms[T * k..T * (k + 1)];
            let (s_k, sdot_k, psi_k) = (
                motion_from(&tk[0..6]),
                motion_from(&tk[6..12]),
                motion_from(&tk[12..18]),
            );
            dtau_dq[row + k] = ic_s.dot_motion(&psi_k) + bt_s.dot_motion(&sdot_k);
            dtau_dqd[row + k] = ic_s.dot_motion(&sdot_k).twice() + bt_s.dot_motion(&s_k);
        }
        for k in i + 1..n {
            let tk = &terms[T * k..T * (k + 1)];
            dtau_dq[row + k] = wrench_from(&tk[24..30]).dot_motion(&s);
            dtau_dqd[row + k] = wrench_from(&tk[30..36]).dot_motion(&s);
        }
    }
}

/// [`derivative_sweep`] for `N` joints, not inlined: the call generated code makes (with
/// `N` known the loops unroll).
#[inline(never)]
pub fn derivative_sweep_n<S: Scalar, const N: usize>(
    terms: &mut [S],
    dtau_dq: &mut [S],
    dtau_dqd: &mut [S],
) {
    derivative_sweep(N, terms, dtau_dq, dtau_dqd)
}

#[inline(always)]
pub(crate) fn wrench_to_array<S: Scalar>(w: &Wrench<S>) -> [S; 6] {
    [w.n.x, w.n.y, w.n.z, w.f.x, w.f.y, w.f.z]
}

#[inline(always)]
pub(crate) fn wrench_from<S: Scalar>(a: &[S]) -> Wrench<S> {
    Wrench {
        n: Vec3::new(a[0], a[1], a[2]),
        f: Vec3::new(a[3], a[4], a[5]),
    }
}

#[inline(always)]
pub(crate) fn motion_from<S: Scalar>(a: &[S]) -> Motion<S> {
    Motion::new(Vec3::new(a[0], a[1], a[2]), Vec3::new(a[3], a[4], a[5]))
}

#[inline(always)]
pub(crate) fn inertia_from<S: Scalar>(a: &[S]) -> RigidInertia<S> {
    RigidInertia {
        mass: a[0],
        h: Vec3::new(a[1], a[2], a[3]),
        i_o: Sym3 {
            xx: a[4],
            yy: a[5],
            zz: a[6],
            xy: a[7],
            xz: a[8],
            yz: a[9],
        },
    }
}
