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
const T: usize = TERMS_PER_JOINT;
/// Where [`joint_row`] leaves `dh_i`, `dk_i`, `I^c_i S_i` and `(B^c_i)^T S_i` (6 each), in
/// place of the composites it has read.
const DH: usize = 24;
const DK: usize = 30;
const IC_S: usize = 36;
const BT_S: usize = 42;

/// Passes 3 and 4 (tip to base), from the `terms` of
/// [`rnea_derivative_terms`](super::derivatives::rnea_derivative_terms): the
/// composite inertias `I^c_i`, their rates, momenta `h^c_i` and forces `F_i` as running
/// sums, and row i of both derivatives (the table in
/// [`derivatives`](super::derivatives)): for `k <= i` `d tau_i / d q_k = (I^c_i S_i) . psi_k + ((B^c_i)^T S_i) . S'_k` and
/// `d tau_i / d qd_k = 2 (I^c_i S_i) . S'_k + ((B^c_i)^T S_i) . S_k`; for `k > i`
/// `dh_k . S_i` and `dk_k . S_i` with `dh_k = S_k x* F_k + I^c_k psi_k + B^c_k S'_k`
/// and `dk_k = 2 I^c_k S'_k + B^c_k S_k`.
///
/// Three steps, all in `terms`: the running sums in place of the bodies' own inertias,
/// momenta and forces; then [`joint_row`], joint by joint, which depends on nothing but
/// its joint's row, then the `2 n^2` dot products. For `f64` and chains of up to 8 joints
/// the last two run with the joints packed into vector lanes, 8 or 4 at a time, where the
/// CPU has AVX-512 or AVX2: the same operations in each lane, so the same values.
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
    let terms = &mut terms[..T * n];
    composite_sums(terms);
    if let (Some(t), Some(dq), Some(dqd)) = (
        S::as_f64_mut(terms),
        S::as_f64_mut(dtau_dq),
        S::as_f64_mut(dtau_dqd),
    ) {
        if packed::rows_and_products(t, dq, dqd) {
            return;
        }
    }
    rows_and_products(terms, dtau_dq, dtau_dqd);
}

/// [`joint_row`] for every joint, then the `2 n^2` entries: what the packed kernels do,
/// joint by joint.
#[inline(always)]
fn rows_and_products<S: Scalar>(terms: &mut [S], dtau_dq: &mut [S], dtau_dqd: &mut [S]) {
    let n = terms.len() / T;
    for t in terms.as_chunks_mut::<T>().0 {
        joint_row(t);
    }
    for i in 0..n {
        let ti = &terms[T * i..T * (i + 1)];
        let (s, ic_s, bt_s) = (
            motion_from(&ti[0..6]),
            wrench_from(&ti[IC_S..IC_S + 6]),
            wrench_from(&ti[BT_S..BT_S + 6]),
        );
        for k in 0..n {
            let tk = &terms[T * k..T * (k + 1)];
            (dtau_dq[i * n + k], dtau_dqd[i * n + k]) = if k <= i {
                lower_entries(
                    &ic_s,
                    &bt_s,
                    &motion_from(&tk[0..6]),
                    &motion_from(&tk[6..12]),
                    &motion_from(&tk[12..18]),
                )
            } else {
                upper_entries(
                    &wrench_from(&tk[DH..DH + 6]),
                    &wrench_from(&tk[DK..DK + 6]),
                    &s,
                )
            };
        }
    }
}

/// `(d tau_i / d q_k, d tau_i / d qd_k)` for `k <= i`, from row i's `I^c_i S_i`,
/// `(B^c_i)^T S_i` and joint k's `S_k`, `S'_k`, `psi_k`.
#[inline(always)]
fn lower_entries<S: Scalar>(
    ic_s: &Wrench<S>,
    bt_s: &Wrench<S>,
    s_k: &Motion<S>,
    sdot_k: &Motion<S>,
    psi_k: &Motion<S>,
) -> (S, S) {
    (
        ic_s.dot_motion(psi_k) + bt_s.dot_motion(sdot_k),
        ic_s.dot_motion(sdot_k).twice() + bt_s.dot_motion(s_k),
    )
}

/// The same for `k > i`, from joint k's `dh_k`, `dk_k` and joint i's `S_i`.
#[inline(always)]
fn upper_entries<S: Scalar>(dh_k: &Wrench<S>, dk_k: &Wrench<S>, s_i: &Motion<S>) -> (S, S) {
    (dh_k.dot_motion(s_i), dk_k.dot_motion(s_i))
}

/// Each joint's `f_i`, `I_i`, `I'_i` and `h_i` (entries 18 to 50 of its row) replaced by
/// their sums over the joint and every joint outboard of it, `F_i`, `I^c_i`, `I'^c_i`
/// and `h^c_i`, tip to base.
#[inline(always)]
fn composite_sums<S: Scalar>(terms: &mut [S]) {
    let n = terms.len() / T;
    for i in (0..n.saturating_sub(1)).rev() {
        let (inner, outer) = terms.split_at_mut(T * (i + 1));
        for (x, &o) in inner[T * i + 18..].iter_mut().zip(&outer[18..T]) {
            *x += o;
        }
    }
}

/// One joint's part of pass 4, in its row of `terms` after [`composite_sums`]:
/// `dh_i`, `dk_i`, `I^c_i S_i` and `(B^c_i)^T S_i` in place of the composites
/// (`B^c S = I'^c S + S x* h^c`, `(B^c)^T S = I'^c S - S x* h^c`). Generic, so that the
/// joints of one `f64` state can run it on vector lanes.
#[inline(always)]
pub fn joint_row<S: Scalar>(t: &mut [S; T]) {
    let (s, sdot, psi) = (
        motion_from(&t[0..6]),
        motion_from(&t[6..12]),
        motion_from(&t[12..18]),
    );
    let (fc, icc, icdotc, hcc) = (
        wrench_from(&t[18..24]),
        inertia_from(&t[24..34]),
        inertia_from(&t[34..44]),
        wrench_from(&t[44..50]),
    );
    let icdot_s = icdotc.mul_motion(&s);
    let s_h = cross_force(&s, &hcc);
    let ic_s = icc.mul_motion(&s);
    let bt_s = icdot_s - s_h;
    let b_s = icdot_s + s_h;
    let b_sdot = icdotc.mul_motion(&sdot) + cross_force(&sdot, &hcc);
    let dh = cross_force(&s, &fc) + icc.mul_motion(&psi) + b_sdot;
    let ic_sdot = icc.mul_motion(&sdot);
    let dk = ic_sdot + ic_sdot + b_s;
    for (at, w) in [(DH, dh), (DK, dk), (IC_S, ic_s), (BT_S, bt_s)] {
        t[at..at + 6].copy_from_slice(&wrench_to_array(&w));
    }
}

/// Pass 4 with the joints of one `f64` state packed into vector lanes.
mod packed {
    /// [`joint_row`](super::joint_row) for every joint and the `2 n^2` entries, on the
    /// widest lanes [`Isa::current`](crate::lanes::Isa::current) allows, for up to
    /// [`MAX_JOINTS`] joints; false, with nothing written, otherwise.
    #[inline(always)]
    pub(super) fn rows_and_products(terms: &mut [f64], dq: &mut [f64], dqd: &mut [f64]) -> bool {
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        {
            use crate::lanes::Isa;
            let n = terms.len() / super::T;
            if n > MAX_JOINTS || dq.len() < n * n || dqd.len() < n * n {
                return false;
            }
            match Isa::current() {
                // SAFETY: the CPU has the kernel's features (`Isa::available`)
                Isa::Avx512 => unsafe { avx512::rows_and_products(terms, dq, dqd) },
                Isa::Avx2 => unsafe { avx2::rows_and_products(terms, dq, dqd) },
                Isa::Scalar => return false,
            }
            true
        }
        #[cfg(not(all(feature = "std", target_arch = "x86_64")))]
        {
            let _ = (terms, dq, dqd);
            false
        }
    }

    /// The longest chain packed (one block of AVX-512 lanes, two of AVX2); longer ones
    /// take the scalar loop.
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    pub(super) const MAX_JOINTS: usize = 8;

    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    macro_rules! kernel {
        ($module:ident, $isa:ident, $lanes:literal, $features:literal, $tile:ident, $reg:ident) => {
            #[allow(dead_code)] // the lane type's gather and scatter
            pub(super) mod $module {
                use super::super::{
                    joint_row, lower_entries, motion_from, upper_entries, wrench_from, BT_S, DH,
                    DK, IC_S, T,
                };
                use super::MAX_JOINTS;
                use crate::Scalar;
                crate::__lane_type!($isa);
                const L: usize = $lanes;

                /// # Safety
                /// The CPU must have these features; `terms` holds at most
                /// `MAX_JOINTS` joints and `dq`, `dqd` their `n^2` entries.
                #[target_feature(enable = $features)]
                pub(in super::super) unsafe fn rows_and_products(
                    terms: &[f64],
                    dq: &mut [f64],
                    dqd: &mut [f64],
                ) {
                    let n = terms.len() / T;
                    let nb = n.div_ceil(L);
                    // `L` joints per block, lane l from joint l (zeros after the last), and
                    // each block's `S`, `I^c S`, `(B^c)^T S` as numbers to broadcast
                    let mut b = core::mem::MaybeUninit::<[[V; T]; MAX_JOINTS / L]>::uninit();
                    let mut rows_of = [[[0.0; L]; 18]; MAX_JOINTS / L];
                    for kb in 0..nb {
                        // SAFETY: `V` is `repr(transparent)` over the register, and
                        // `gather_into` writes all T entries of block kb
                        let regs = unsafe {
                            &mut *(b
                                .as_mut_ptr()
                                .cast::<[crate::lanes::arch::$reg; T]>()
                                .add(kb))
                        };
                        let rows = &terms[T * L * kb..T * n.min(L * (kb + 1))];
                        crate::lanes::$tile::gather_into::<T>(rows, regs);
                        // SAFETY: as above
                        let blk = unsafe { &mut *(b.as_mut_ptr().cast::<[V; T]>().add(kb)) };
                        joint_row(blk);
                        for j in 0..6 {
                            rows_of[kb][j] = blk[j].to_array();
                            rows_of[kb][6 + j] = blk[IC_S + j].to_array();
                            rows_of[kb][12 + j] = blk[BT_S + j].to_array();
                        }
                    }
                    // SAFETY: blocks 0..nb are written above
                    let blocks =
                        unsafe { core::slice::from_raw_parts(b.as_ptr().cast::<[V; T]>(), nb) };
                    for i in 0..n {
                        // row i's vectors in every lane
                        let r = &rows_of[i / L];
                        let mut x = [V::from_f64(0.0); 18];
                        for j in 0..18 {
                            x[j] = V::from_f64(r[j][i % L]);
                        }
                        let (s, ic_s, bt_s) = (
                            motion_from(&x[0..6]),
                            wrench_from(&x[6..12]),
                            wrench_from(&x[12..18]),
                        );
                        for (kb, v) in blocks.iter().enumerate() {
                            let (lq, lqd) = lower_entries(
                                &ic_s,
                                &bt_s,
                                &motion_from(&v[0..6]),
                                &motion_from(&v[6..12]),
                                &motion_from(&v[12..18]),
                            );
                            let (uq, uqd) = upper_entries(
                                &wrench_from(&v[DH..DH + 6]),
                                &wrench_from(&v[DK..DK + 6]),
                                &s,
                            );
                            let (lq, lqd, uq, uqd) =
                                (lq.to_array(), lqd.to_array(), uq.to_array(), uqd.to_array());
                            for l in 0..L.min(n - kb * L) {
                                let k = kb * L + l;
                                (dq[i * n + k], dqd[i * n + k]) = if k <= i {
                                    (lq[l], lqd[l])
                                } else {
                                    (uq[l], uqd[l])
                                };
                            }
                        }
                    }
                }
            }
        };
    }
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    kernel!(avx512, avx512, 8, "avx512f,fma", tile8, __m512d);
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    kernel!(avx2, avx2, 4, "avx2,fma", tile4, __m256d);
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

#[cfg(all(test, feature = "std", target_arch = "x86_64"))]
mod tests {
    use super::{composite_sums, packed, rows_and_products, T};
    use crate::lanes::Isa;

    /// Random terms (composites summed), as `derivative_sweep` hands them to pass 4.
    fn terms(n: usize, seed: u64) -> Vec<f64> {
        let mut st = seed | 1;
        let mut t: Vec<f64> = (0..T * n)
            .map(|_| {
                st ^= st << 13;
                st ^= st >> 7;
                st ^= st << 17;
                (st >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
            .collect();
        composite_sums(&mut t);
        t
    }

    #[test]
    fn packed_joints_give_the_scalar_loops_values_bit_for_bit() {
        let mut tried = 0;
        for n in 1..=packed::MAX_JOINTS {
            let t = terms(n, 0x5EED + n as u64);
            let (mut q, mut qd) = (vec![f64::NAN; n * n], vec![f64::NAN; n * n]);
            rows_and_products(&mut t.clone(), &mut q, &mut qd);
            for isa in [Isa::Avx512, Isa::Avx2] {
                if !isa.available() {
                    continue;
                }
                let (mut pq, mut pqd) = (vec![f64::NAN; n * n], vec![f64::NAN; n * n]);
                // SAFETY: the CPU has the features (checked above)
                unsafe {
                    match isa {
                        Isa::Avx512 => packed::avx512::rows_and_products(&t, &mut pq, &mut pqd),
                        _ => packed::avx2::rows_and_products(&t, &mut pq, &mut pqd),
                    }
                }
                for (a, b) in q.iter().zip(&pq).chain(qd.iter().zip(&pqd)) {
                    assert_eq!(a.to_bits(), b.to_bits(), "{isa:?}, {n} joints");
                }
                tried += 1;
            }
        }
        // (a NaN left by a kernel would have failed above) at least one kernel ran
        // wherever the CPU has one
        assert!(tried > 0 || !Isa::Avx2.available());
    }

    #[test]
    fn chains_longer_than_a_block_take_the_scalar_loop() {
        let n = packed::MAX_JOINTS + 1;
        let mut t = terms(n, 7);
        let (mut q, mut qd) = (vec![0.0; n * n], vec![0.0; n * n]);
        assert!(!packed::rows_and_products(&mut t, &mut q, &mut qd));
        assert!(q.iter().chain(&qd).all(|&x| x == 0.0));
    }
}
