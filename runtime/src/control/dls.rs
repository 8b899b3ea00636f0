//! Damped least squares without a singular value decomposition.
//!
//! For a 6 x n screw Jacobian `J` (column-major, `jac[6 i + k]`), the damped inverse
//!
//! - `n >= 6`: `J# b = J^T (J J^T + lambda^2 I)^-1 b`, through a 6 x 6 Cholesky factor;
//! - `n < 6`: `J# b = (J^T J + lambda^2 I)^-1 J^T b`, through an n x n one.
//!
//! Both equal `sum_i sigma_i / (sigma_i^2 + lambda^2) v_i u_i^T b` (the SVD form) and, at
//! `lambda = 0` with `J` of full rank, the Moore-Penrose pseudo-inverse.
//!
//! **Damping** (variable damping, Nakamura and Hanafusa 1986, Maciejewski and Klein 1988):
//! `lambda^2 = (1 - (sigma_min / epsilon)^2) lambda_max^2` when `sigma_min < epsilon`,
//! else 0, with `sigma_min` the smallest singular value of `J` (of its 6 rows when
//! `n >= 6`, of its n columns when `n < 6`). `sigma_min^2` is the smallest eigenvalue of
//! the Gram matrix `A` (`J J^T` or `J^T J`), found from `A` alone:
//!
//! 1. **A certified skip.** With `A = L L^T` (computed as `L D L^T`, without square
//!    roots), `trace(A^-1) = ||L^-1||_F^2 >= 1 /
//!    lambda_min(A)`, so `1 / ||L^-1||_F^2` is a lower bound of `sigma_min^2` (within a
//!    factor 6 of it). When it is at least `epsilon^2` no damping can act and nothing more
//!    is computed; [`DlsInfo::sigma_min`] is then that bound and
//!    [`DlsInfo::sigma_min_exact`] is false.
//! 2. **Inverse iteration** on the same factor, warm-started from the previous call's
//!    vector. Its Rayleigh quotient `rho` is never below `lambda_min`; it is accepted once
//!    a Cholesky factorisation of `A - rho (1 - tol) I` succeeds, which proves
//!    `lambda_min > rho (1 - tol) - floor` (Sylvester's law of inertia). Hence the stated
//!    bound `0 <= sigma_est^2 - sigma_min^2 <= tol sigma_min^2 + floor` (to rounding), with
//!    `tol` = [`SIGMA_TOL`] and `floor = 64 eps_mach trace(A)` (the rounding level of the
//!    factorisation: an eigenvalue below it is zero to working precision). Clustered
//!    smallest eigenvalues, which inverse iteration cannot separate, fall back to
//!    bisection by the same certifications, to the same bound.
//!
//! **Null space** (n > 6): `qdd = J# b + N qdd_0` with `N qdd_0 = qdd_0 - J^+ (J qdd_0)`,
//! `J^+ = J^T (J J^T)^-1` the *undamped* pseudo-inverse, so that `J N qdd_0 = 0`: the
//! posture term cannot disturb the task, damped or not (as with the projector
//! `1 - V V^T` of an SVD). Without damping `J^+ = J#` and both terms share one solve,
//! `qdd = qdd_0 + J# (b - J qdd_0)`; with damping it costs a second 6 x 6 solve on the
//! factor of `J J^T` already made. Only where `J J^T` is numerically singular
//! (`sigma_min^2 < PROJECTION_FLOOR trace(J J^T)`, or no Cholesky factor) does the damped
//! inverse stand in, `N qdd_0 = qdd_0 - J# (J qdd_0)`, whose task leak
//! `J N qdd_0 = lambda^2 (J J^T + lambda^2 I)^-1 J qdd_0` is at most `|J qdd_0|` and lies
//! only along the directions whose singular values are below `epsilon`.
//!
//! Nothing here allocates: every matrix is a fixed 6 x 6 array.

/// Relative tolerance of the certified `sigma_min^2` estimate.
pub const SIGMA_TOL: f64 = 1e-8;

/// The null-space term is projected with the undamped pseudo-inverse while
/// `sigma_min^2 >= PROJECTION_FLOOR trace(J J^T)` (a condition number of `J J^T` below
/// 1e10), with the damped one below that.
pub const PROJECTION_FLOOR: f64 = 1e-10;

/// Most inverse-iteration steps per call. Reached only when the smallest singular values
/// are clustered (nearly equal, and not all below the rounding floor); then the bracket
/// that the certifications have left is bisected, by Cholesky certifications alone, down
/// to the same tolerance.
pub const MAX_ITERATIONS: u32 = 16;

use crate::scalar::fma;

type M6 = [[f64; 6]; 6];

/// An `L D L^T` factor (`L` unit lower triangular, `D` diagonal, no square roots) of a
/// symmetric positive definite `M x M` matrix, `M <= 6`, in the upper-left block of a
/// 6 x 6 array, with the reciprocals of `D`. `M` is a compile-time constant so that
/// every loop unrolls. (The Cholesky factor is `L D^(1/2)`; it exists exactly when every
/// pivot of `D` is positive.)
#[derive(Clone, Copy, Debug)]
pub(crate) struct Cholesky<const M: usize> {
    pub(crate) l: M6,
    pub(crate) inv_d: [f64; 6],
}

impl<const M: usize> Cholesky<M> {
    const EMPTY: Self = Self {
        l: [[0.0; 6]; 6],
        inv_d: [0.0; 6],
    };

    /// Factors `a + shift I` (`a` symmetric, both halves filled); `None` when a pivot is
    /// not positive (the matrix is not positive definite to rounding) or not finite.
    #[inline(always)]
    fn new(a: &M6, shift: f64) -> Option<Self> {
        let mut c = Self::EMPTY;
        c.factor(a, shift).then_some(c)
    }

    /// [`Self::new`] in place (no copy of the factor): false when `a + shift I` has no
    /// factor. Right-looking: each pivot's column updates the trailing block, row by row,
    /// so the inner loops are independent multiply-adds. Only the strict lower triangle
    /// of `l` is the factor (its unit diagonal is implied); the rest is scratch.
    #[inline(always)]
    fn factor(&mut self, a: &M6, shift: f64) -> bool {
        let (l, inv_d) = (&mut self.l, &mut self.inv_d);
        for i in 0..M {
            for k in 0..i {
                l[i][k] = a[i][k];
            }
            l[i][i] = a[i][i] + shift;
        }
        let mut ok = true;
        for j in 0..M {
            let d = l[j][j];
            // also false for NaN
            ok &= d > 0.0 && d < f64::INFINITY;
            let inv = 1.0 / d;
            inv_d[j] = inv;
            // column j of the trailing block before scaling
            let mut col = [0.0; 6];
            for k in j + 1..M {
                col[k] = l[k][j];
            }
            for i in j + 1..M {
                let lij = col[i] * inv;
                l[i][j] = lij;
                for k in j + 1..=i {
                    l[i][k] = fma(-lij, col[k], l[i][k]);
                }
            }
        }
        ok
    }

    /// Solves `L D L^T x = b` in place.
    #[inline(always)]
    fn solve(&self, b: &mut [f64; 6]) {
        let (l, d) = (&self.l, &self.inv_d);
        for i in 0..M {
            let mut s = b[i];
            for k in 0..i {
                s = fma(-l[i][k], b[k], s);
            }
            b[i] = s;
        }
        for i in 0..M {
            b[i] *= d[i];
        }
        for i in (0..M).rev() {
            let mut s = b[i];
            for k in i + 1..M {
                s = fma(-l[k][i], b[k], s);
            }
            b[i] = s;
        }
    }

    /// `trace((L D L^T)^-1) = sum_i d_i^-1 |row i of L^-1|^2`.
    #[inline(always)]
    fn trace_of_inverse(&self) -> f64 {
        let (l, d) = (&self.l, &self.inv_d);
        // x = -(L^-1 - I) below the diagonal, L^-1 unit lower triangular
        let mut x = [[0.0; 6]; 6];
        let mut tr = 0.0;
        for i in 0..M {
            let mut row = 1.0;
            for j in 0..i {
                let mut s = l[i][j];
                for k in j + 1..i {
                    s = fma(-l[i][k], x[k][j], s);
                }
                x[i][j] = s;
                row = fma(s, s, row);
            }
            tr = fma(d[i], row, tr);
        }
        tr
    }
}

/// What a damped solve used.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DlsInfo {
    /// The smallest singular value of `J` when [`Self::sigma_min_exact`] (to the bound of
    /// the module docs); otherwise a certified lower bound of it that is at least
    /// `epsilon` (so no damping acted).
    pub sigma_min: f64,
    pub sigma_min_exact: bool,
    /// The damping `lambda` applied.
    pub damping: f64,
    /// Inverse-iteration (and bisection) steps this call took (0 when the lower bound
    /// sufficed).
    pub iterations: u32,
}

/// Why a damped solve failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DlsError {
    #[error("the Jacobian has {jac} entries, not 6 x {n} for {n} joints")]
    Dimension { jac: usize, n: usize },
    #[error("the Jacobian has non-finite entries")]
    NonFinite,
    #[error("the Jacobian is singular and lambda_max = 0 leaves nothing to damp it with")]
    Singular,
}

/// The damped least-squares solver with its warm-start state (one per controller).
#[derive(Clone, Debug)]
pub struct DampedLeastSquares {
    epsilon: f64,
    lambda_max: f64,
    /// The previous call's approximate eigenvector of the smallest eigenvalue.
    warm: [f64; 6],
    /// Keep the last call's undamped factor of `J J^T` (n >= 6) for
    /// [`Self::gram_factor`].
    keep_factor: bool,
    /// Where a kept factor is made (in place: the solve factors into it, no copy), and
    /// whether it holds the last solve's.
    factor: GramFactor,
    factor_ok: bool,
}

/// The undamped `L D L^T` factor of `J J^T` (`L` unit lower triangular: its strict lower
/// triangle; the reciprocals of `D`), as the last solve made it.
pub(crate) type GramFactor = Cholesky<6>;

/// `A = J J^T` (`M = 6`, n >= 6) or `J^T J` (`M = n < 6`), both halves filled, and its
/// trace. `cols` are the Jacobian's columns.
#[inline(always)]
fn gram<const M: usize>(cols: &[[f64; 6]]) -> (M6, f64) {
    let mut a = [[0.0; 6]; 6];
    if M == 6 {
        for c in cols {
            for r in 0..6 {
                for s in 0..6 {
                    a[r][s] = fma(c[r], c[s], a[r][s]);
                }
            }
        }
    } else {
        for i in 0..M {
            for j in i..M {
                let mut s = 0.0;
                for k in 0..6 {
                    s = fma(cols[i][k], cols[j][k], s);
                }
                a[i][j] = s;
                a[j][i] = s;
            }
        }
    }
    let mut tr = 0.0;
    for (i, row) in a.iter().enumerate().take(M) {
        tr += row[i];
    }
    (a, tr)
}

#[inline(always)]
fn mat_vec<const M: usize>(a: &M6, v: &[f64; 6]) -> [f64; 6] {
    let mut out = [0.0; 6];
    for i in 0..M {
        let mut s = 0.0;
        for j in 0..M {
            s += a[i][j] * v[j];
        }
        out[i] = s;
    }
    out
}

#[inline(always)]
fn norm<const M: usize>(v: &[f64; 6]) -> f64 {
    let mut s = 0.0;
    for x in v.iter().take(M) {
        s += x * x;
    }
    s.sqrt()
}

impl DampedLeastSquares {
    /// `epsilon > 0` and `lambda_max >= 0`, both finite (checked by the caller's setter).
    pub fn new(epsilon: f64, lambda_max: f64) -> Self {
        let mut warm = [0.0; 6];
        warm[0] = 1.0;
        Self {
            epsilon,
            lambda_max,
            warm,
            keep_factor: false,
            factor: Cholesky::EMPTY,
            factor_ok: false,
        }
    }

    /// Whether each solve (of a Jacobian with at least 6 columns) keeps its undamped
    /// factor of `J J^T` for [`Self::gram_factor`] (off by default: a copy per solve).
    pub fn set_keep_factor(&mut self, on: bool) {
        self.keep_factor = on;
        if !on {
            self.factor_ok = false;
        }
    }

    /// The last solve's undamped factor of `J J^T`, when [`Self::set_keep_factor`] asked
    /// for it, `n >= 6`, and `J J^T` had one.
    pub(crate) fn gram_factor(&self) -> Option<&GramFactor> {
        self.factor_ok.then_some(&self.factor)
    }

    /// `out = J^+ b = J^T (J J^T)^-1 b`, the undamped pseudo-inverse, on the kept factor of
    /// the last solve (of this `jac`): false, and `out` untouched, when there is none.
    pub fn pseudo_inverse_on_factor(&self, jac: &[f64], b: &[f64; 6], out: &mut [f64]) -> bool {
        let Some(c) = self.gram_factor() else {
            return false;
        };
        apply(c, None, jac.as_chunks::<6>().0, b, None, out);
        true
    }

    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }
    pub fn lambda_max(&self) -> f64 {
        self.lambda_max
    }

    /// The smallest eigenvalue of the Gram matrix `a` (m x m), with `chol` its factor if
    /// it has one: `(estimate, exact, iterations)`, see the module docs.
    #[inline(always)]
    fn smallest_eigenvalue<const M: usize>(
        &mut self,
        a: &M6,
        trace: f64,
        chol: Option<&Cholesky<M>>,
    ) -> Result<(f64, bool, u32), DlsError> {
        let eps2 = self.epsilon * self.epsilon;
        let lower = match chol {
            Some(c) => {
                let lb = 1.0 / c.trace_of_inverse();
                if lb >= eps2 {
                    return Ok((lb, false, 0));
                }
                lb
            }
            None => 0.0,
        };
        let floor = 64.0 * f64::EPSILON * trace;
        // the factor to iterate with: A's own, or A shifted just enough to have one
        let shifted;
        let f = match chol {
            Some(c) => c,
            None => {
                shifted = Cholesky::<M>::new(a, floor.max(f64::MIN_POSITIVE))
                    .ok_or(DlsError::NonFinite)?;
                &shifted
            }
        };
        let mut v = self.warm;
        let nv = norm::<M>(&v);
        if !(nv > 0.0 && nv.is_finite()) {
            v = [0.0; 6];
            v[0] = 1.0;
        }
        let mut prev = f64::INFINITY;
        // the bracket lo < lambda_min <= hi, narrowed by every certification
        let (mut lo, mut hi) = (lower, f64::INFINITY);
        for it in 1..=MAX_ITERATIONS {
            f.solve(&mut v);
            let nv = norm::<M>(&v);
            if !(nv > 0.0 && nv.is_finite()) {
                return Err(DlsError::NonFinite);
            }
            for x in v.iter_mut().take(M) {
                *x /= nv;
            }
            let av = mat_vec::<M>(a, &v);
            let mut rho = 0.0;
            for i in 0..M {
                rho += v[i] * av[i];
            }
            let rho = f64::max(rho, 0.0);
            hi = hi.min(rho);
            // lambda_min <= rho always; it is accepted once lambda_min > s is proven
            let s = rho * (1.0 - SIGMA_TOL) - floor;
            if s <= lo {
                self.warm = v;
                return Ok((rho, true, it));
            }
            let settled = (prev - rho).abs() <= SIGMA_TOL * rho;
            if settled || it % 4 == 0 {
                if Cholesky::<M>::new(a, -s).is_some() {
                    self.warm = v;
                    return Ok((rho, true, it));
                }
                hi = hi.min(s);
            }
            prev = rho;
        }
        self.warm = v;
        // Clustered eigenvalues: the iteration cannot separate them. Bisect the bracket
        // with Cholesky certifications instead (each halves it; about 27 steps at most).
        let mut steps = MAX_ITERATIONS;
        while hi - lo > SIGMA_TOL * hi + floor {
            let mid = 0.5 * (lo + hi);
            if Cholesky::<M>::new(a, -mid).is_some() {
                lo = mid;
            } else {
                hi = mid;
            }
            steps += 1;
        }
        Ok((hi, true, steps))
    }

    /// `out = qdd_0 + J# (b - J qdd_0)` (`qdd_0 = 0` when `None`): the damped
    /// least-squares joint accelerations for the task acceleration `b`, plus the
    /// null-space projection of `qdd_0`. `jac` is 6 x n column-major; `out` has n entries
    /// and may hold anything on entry. Allocation-free.
    pub fn solve(
        &mut self,
        jac: &[f64],
        b: &[f64; 6],
        qdd_0: Option<&[f64]>,
        out: &mut [f64],
    ) -> Result<DlsInfo, DlsError> {
        self.solve_with(jac, || *b, qdd_0, out)
    }

    /// [`Self::solve`] with the right-hand side `b` computed by `rhs` once the Gram
    /// matrix is factored: what depends only on `J` comes first, so that the processor
    /// can overlap it with the computation of `b` (the control law).
    #[inline(always)]
    pub fn solve_with(
        &mut self,
        jac: &[f64],
        rhs: impl FnOnce() -> [f64; 6],
        qdd_0: Option<&[f64]>,
        out: &mut [f64],
    ) -> Result<DlsInfo, DlsError> {
        if jac.len() != 6 * out.len() {
            return Err(DlsError::Dimension {
                jac: jac.len(),
                n: out.len(),
            });
        }
        let (cols, _) = jac.as_chunks::<6>();
        // a constant column count for the common arms lets every loop unroll
        match out.len() {
            0 => Ok(DlsInfo::default()),
            1 => self.solve_m::<1>(cols, rhs, qdd_0, out),
            2 => self.solve_m::<2>(cols, rhs, qdd_0, out),
            3 => self.solve_m::<3>(cols, rhs, qdd_0, out),
            4 => self.solve_m::<4>(cols, rhs, qdd_0, out),
            5 => self.solve_m::<5>(cols, rhs, qdd_0, out),
            6 => self.solve_m::<6>(&cols[..6], rhs, qdd_0.map(|v| &v[..6]), &mut out[..6]),
            7 => self.solve_m::<6>(&cols[..7], rhs, qdd_0.map(|v| &v[..7]), &mut out[..7]),
            _ => self.solve_m::<6>(cols, rhs, qdd_0, out),
        }
    }

    /// [`Self::solve`] with the Gram matrix's dimension `M` (6, or n < 6) known. The
    /// common case (the certified bound proves that no damping acts) stays in line; the
    /// rest is [`Self::solve_near_singular`], out of line.
    #[inline(always)]
    fn solve_m<const M: usize>(
        &mut self,
        cols: &[[f64; 6]],
        rhs: impl FnOnce() -> [f64; 6],
        qdd_0: Option<&[f64]>,
        out: &mut [f64],
    ) -> Result<DlsInfo, DlsError> {
        self.factor_ok = false;
        let (a, trace) = gram::<M>(cols);
        if !trace.is_finite() {
            return Err(DlsError::NonFinite);
        }
        // A kept factor (M == 6, the only M whose type is the kept one's) is made where it
        // is kept, not copied there afterwards (a copy of 336 bytes per tick); otherwise
        // on the stack.
        let mut local = Cholesky::<M>::EMPTY;
        let kept = match self.keep_factor {
            true => (&mut self.factor as &mut dyn core::any::Any).downcast_mut::<Cholesky<M>>(),
            false => None,
        };
        let keeping = kept.is_some();
        let c: &mut Cholesky<M> = kept.unwrap_or(&mut local);
        let factored = c.factor(&a, 0.0);
        self.factor_ok = keeping && factored;
        let lb = if factored {
            1.0 / c.trace_of_inverse()
        } else {
            0.0
        };
        let b = &rhs();
        if factored && lb >= self.epsilon * self.epsilon {
            apply(c, None, cols, b, qdd_0, out);
            return Ok(DlsInfo {
                sigma_min: lb.sqrt(),
                sigma_min_exact: false,
                damping: 0.0,
                iterations: 0,
            });
        }
        // (near singular, rare: the factor is copied so that the solve can borrow self)
        let copy = factored.then_some(Cholesky::<M> {
            l: c.l,
            inv_d: c.inv_d,
        });
        self.solve_near_singular::<M>(&a, trace, copy.as_ref(), cols, b, qdd_0, out)
    }

    /// [`Self::solve_m`] once the bound has not excluded damping: the smallest singular
    /// value, the damping, the damped factor and the null-space projection.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn solve_near_singular<const M: usize>(
        &mut self,
        a: &M6,
        trace: f64,
        chol: Option<&Cholesky<M>>,
        cols: &[[f64; 6]],
        b: &[f64; 6],
        qdd_0: Option<&[f64]>,
        out: &mut [f64],
    ) -> Result<DlsInfo, DlsError> {
        let (s2, exact, iterations) = self.smallest_eigenvalue::<M>(a, trace, chol)?;
        let eps2 = self.epsilon * self.epsilon;
        let lambda2 = if s2 < eps2 {
            (1.0 - s2 / eps2) * self.lambda_max * self.lambda_max
        } else {
            0.0
        };
        if lambda2 == 0.0 && s2 < PROJECTION_FLOOR * trace {
            // only with lambda_max = 0: an undamped inverse of a singular matrix
            return Err(DlsError::Singular);
        }
        let damped;
        let f = match (chol, lambda2 > 0.0) {
            (Some(c), false) => c,
            _ => {
                damped = Cholesky::<M>::new(a, lambda2).ok_or(DlsError::Singular)?;
                &damped
            }
        };
        // the null-space part is projected out with the undamped pseudo-inverse while
        // J J^T is safely invertible, else with the damped one (module docs)
        let exact_projection = match chol {
            Some(c) if lambda2 > 0.0 && qdd_0.is_some() && s2 >= PROJECTION_FLOOR * trace => {
                Some(c)
            }
            _ => None,
        };
        apply(f, exact_projection, cols, b, qdd_0, out);
        Ok(DlsInfo {
            sigma_min: s2.sqrt(),
            sigma_min_exact: exact,
            damping: lambda2.sqrt(),
            iterations,
        })
    }
}

/// `out = qdd_0 + J# (b - J qdd_0)` with `J#` given by the factor `f` of the (damped) Gram
/// matrix; with `exact_projection` (the undamped factor of `J J^T`, M = 6), the
/// null-space term is instead `qdd_0 - J^+ (J qdd_0)`: `out = qdd_0 + J# b - J^+ J qdd_0`.
#[inline(always)]
fn apply<const M: usize>(
    f: &Cholesky<M>,
    exact_projection: Option<&Cholesky<M>>,
    cols: &[[f64; 6]],
    b: &[f64; 6],
    qdd_0: Option<&[f64]>,
    out: &mut [f64],
) {
    let mut jq0 = [0.0; 6];
    if let Some(q0) = qdd_0 {
        for (col, &v) in cols.iter().zip(q0) {
            for k in 0..6 {
                jq0[k] = fma(col[k], v, jq0[k]);
            }
        }
    }
    let mut r = *b;
    if exact_projection.is_none() {
        for k in 0..6 {
            r[k] -= jq0[k];
        }
    }
    if M == 6 {
        f.solve(&mut r);
        if let Some(c) = exact_projection {
            c.solve(&mut jq0);
            for k in 0..6 {
                r[k] -= jq0[k];
            }
        }
        for (o, col) in out.iter_mut().zip(cols) {
            let mut s = 0.0;
            for k in 0..6 {
                s = fma(col[k], r[k], s);
            }
            *o = s;
        }
    } else {
        let mut x = [0.0; 6];
        for (xi, col) in x.iter_mut().zip(cols) {
            let mut s = 0.0;
            for k in 0..6 {
                s = fma(col[k], r[k], s);
            }
            *xi = s;
        }
        f.solve(&mut x);
        let n = out.len();
        out.copy_from_slice(&x[..n]);
    }
    if let Some(q0) = qdd_0 {
        for (o, &v) in out.iter_mut().zip(q0) {
            *o += v;
        }
    }
}
