//! Dense joint-space linear algebra that does not depend on the robot, kept as compact
//! loops: generated code calls these instead of unrolling them (see
//! [`Epilogue`](crate::functions::Epilogue)).

use crate::scalar::Scalar;

/// `out = -(a b)` for row-major n x n matrices (`out_ij = -sum_k a_ik b_kj`), with one
/// multiply-add per term (`(-a_ik) b_kj + acc`, which rounds as `-(a_ik b_kj + acc')`
/// does, negation being exact). Forward dynamics derivatives are `-M^-1 d tau/d(q, qd)`
/// ([`aba_derivatives`](crate::dynamics::aba_derivatives)). `a`, `b` and `out` must hold at
/// least `n n` entries (a shorter one panics; the table's argument checks come first).
#[inline(always)]
pub fn neg_product<S: Scalar>(n: usize, a: &[S], b: &[S], out: &mut [S]) {
    if n == 0 {
        return; // (`chunks_exact(0)` would panic; there is nothing to write)
    }
    for (out_row, a_row) in out[..n * n]
        .chunks_exact_mut(n)
        .zip(a[..n * n].chunks_exact(n))
    {
        out_row.fill(S::zero());
        for (&a_ik, b_row) in a_row.iter().zip(b[..n * n].chunks_exact(n)) {
            let minus_a_ik = -a_ik;
            for (o, &b_kj) in out_row.iter_mut().zip(b_row) {
                *o = minus_a_ik.mul_add(b_kj, *o);
            }
        }
    }
}

/// [`neg_product`] for `N` x `N` matrices, not inlined: the one call generated code makes
/// for the product. With `N` known the inner loops unroll and vectorise, where the same
/// product as straight-line code added 11 KB to the caller and made it overflow the
/// instruction cache (the measurements are in docs/generator.md, not here, so that they
/// do not drift in the code).
#[inline(never)]
pub fn neg_product_n<S: Scalar, const N: usize>(a: &[S], b: &[S], out: &mut [S]) {
    neg_product(N, a, b, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neg_product_is_minus_the_matrix_product() {
        let n = 5;
        let a: [f64; 25] = core::array::from_fn(|k| (k as f64 * 0.7).sin());
        let b: [f64; 25] = core::array::from_fn(|k| (k as f64 * 1.3).cos() - 0.2);
        let mut out = [f64::NAN; 25];
        neg_product(n, &a, &b, &mut out);
        for i in 0..n {
            for j in 0..n {
                let mut s = 0.0;
                for k in 0..n {
                    s += a[i * n + k] * b[k * n + j];
                }
                assert!((out[i * n + j] + s).abs() <= 1e-15, "{i} {j}");
            }
        }
        // the identity gives -b exactly; the fixed-size entry point gives the same bits
        let id: [f64; 25] = core::array::from_fn(|k| if k % 6 == 0 { 1.0 } else { 0.0 });
        let mut minus_b = [0.0; 25];
        neg_product(n, &id, &b, &mut minus_b);
        assert!(minus_b.iter().zip(&b).all(|(x, y)| *x == -*y));
        let mut fixed = [0.0; 25];
        neg_product_n::<f64, 5>(&a, &b, &mut fixed);
        assert_eq!(fixed, out);
        // no joints: nothing to write, and no panic
        let mut none: [f64; 0] = [];
        neg_product(0, &[], &[], &mut none);
        neg_product_n::<f64, 0>(&[], &[], &mut none);
    }
}
