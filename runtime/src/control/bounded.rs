//! Torque-bounded resolved acceleration: the problem the paper leaves open (section 5),
//! solved inside the tick.
//!
//! The unbounded law commands `qdd*(a) = J# (a - J_dot qd) + N qdd_0` and the torque
//! `tau = M qdd + h` (`h` the rest of RNEA at the same state, minus gravity when the plant
//! compensates it). With the command split as `a = a_keep + a_scaled` (see [`Keep`]) and
//! a basis `Z` (orthonormal, n x m, `m = n - 6`) of the Jacobian's null space, every joint
//! acceleration that realises the *scaled* command `a_keep + s a_scaled` exactly as the
//! unbounded law would is
//!
//! ```text
//! qdd(s, y) = qdd*(a_keep) + s J# a_scaled + Z y,      J qdd(s, y) = J qdd*(a_keep + s a_scaled)
//! ```
//!
//! and the law picks one of them by its [`Keep`] rule:
//!
//! - [`Keep::Nearest`] (the default): the point of that set within the bounds nearest
//!   the unbounded law's joint accelerations, `min |qdd(s, y) - qdd*(a)|^2 =
//!   |J# a_scaled|^2 (1 - s)^2 + |y|^2` (the two parts are orthogonal: `J# a_scaled` lies
//!   in the row space of `J`, `Z y` in its null space), subject to
//!   `tau_min <= M qdd(s, y) + h <= tau_max`, `0 <= s <= 1` (and the joint-limit
//!   acceleration bounds, [`LimitBounds`], when set): one strictly convex problem, whose
//!   solution moves continuously with the state;
//! - [`Keep::Direction`] and [`Keep::Feedforward`], in priority order:
//!   1. `s* = max s` subject to the same bounds: the largest share of the command the
//!      torques can realise;
//!   2. `y* = argmin |y|^2 = |qdd - qdd*(a_keep + s* a_scaled)|^2` at `s = s*`: of
//!      those, the joint accelerations nearest the unbounded law's.
//!
//! In every rule the realised task acceleration is `a_keep + s a_scaled` (to the
//! damping of `J#`): its direction is kept.
//!
//! When the unbounded torques are within the bounds, `s* = 1`, `y* = 0`: the law *is* the
//! unbounded law (its torques are returned unchanged, not recomputed). Otherwise each
//! problem is small and dense, in `(s, y)`: 1 + m <= 7 unknowns and at most `4 n + 2`
//! inequalities, solved by a primal active-set method (a least-distance problem for
//! [`Keep::Nearest`] and level 2, a linear programme for level 1) warm-started from the
//! previous tick's active set.
//!
//! **Infeasible.** When not even `s = 0` (the kept part alone) can be realised within the
//! bounds (a phase-1 linear programme, the smallest largest violation, finds none; with
//! [`Keep::Feedforward`] the law then retries with [`Keep::Nearest`], with which this
//! happens only when the torques cannot even hold the arm's current motion, e.g. limits
//! below the gravity torque), the tick falls back to the unbounded command clipped, as
//! [`TorqueBound::Clip`] would; [`BoundState::infeasible`] says so. The same fallback
//! covers a solver failure (an iteration limit or a degenerate working set,
//! [`BoundState::fallback`]); neither panics or returns NaN.

use super::dls::GramFactor;
use super::ControlError;

/// The largest arm the bounded law takes (its buffers are fixed arrays).
pub const MAX_BOUNDED_JOINTS: usize = 12;

/// Unknowns: `s`, up to 6 null-space coordinates `y`, and the phase-1 slack `t`.
const NV: usize = 8;
/// Rows: two-sided torque and acceleration bounds of 12 joints and `0 <= s <= 1`; phase 1
/// splits each bound row into its two sides.
const NR: usize = 4 * MAX_BOUNDED_JOINTS + 2;
/// Active-set iterations before the tick falls back to clipping.
pub const MAX_ACTIVE_SET_ITERATIONS: u32 = 64;
/// The largest bound violation (after the rows are scaled to unit norm) that still counts
/// as feasible.
pub const FEASIBILITY_TOL: f64 = 1e-9;

/// What a bounded tick keeps when the whole command cannot be realised. In experiment
/// files and on the command line by [`Keep::name`] (`"nearest"`, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "std",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum Keep {
    /// The direction of the task acceleration `a`: the tick realises `s a` with the
    /// largest feasible `s` (saturation in the null space's choice), then the null-space
    /// motion nearest the unbounded law's. On the paper's turn short of torque this
    /// largest `s` is bought with violent null-space motion (the optimum is a vertex
    /// that jumps between ticks) and the runs go unstable (`udq bound-sweep`,
    /// docs/controllers.md): kept for comparison, not the default.
    Direction,
    /// The direction of `a`, scaled, and the null-space motion, chosen together: of the
    /// joint accelerations `qdd(s, y)` within the bounds, the nearest to the unbounded
    /// law's, `min |qdd - qdd*(a)|^2 = wgt^2 (1 - s)^2 + |y|^2` (`wgt = |J# a|`; the two
    /// parts are orthogonal), one strictly convex problem: the solution moves
    /// continuously with the state, where the largest `s` of [`Keep::Direction`] is a
    /// vertex that can jump from tick to tick. The default: measured the best of the
    /// three on the paper's turn short of torque.
    #[default]
    Nearest,
    /// The feed-forward part (`a` at zero gains: the desired motion's acceleration and
    /// the velocity product terms) in full, the feedback part scaled. When the
    /// feed-forward part alone is infeasible, as [`Keep::Nearest`].
    Feedforward,
}

impl Keep {
    pub const ALL: [Keep; 3] = [Keep::Nearest, Keep::Direction, Keep::Feedforward];
    pub fn name(self) -> &'static str {
        match self {
            Keep::Direction => "direction",
            Keep::Nearest => "nearest",
            Keep::Feedforward => "feedforward",
        }
    }
    /// The rule named `name` (one of [`Keep::name`]'s).
    pub fn from_name(name: &str) -> Option<Keep> {
        Keep::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// Joint position and velocity limits as acceleration bounds for the next control
/// period (Del Prete 2018, "Joint position and velocity bounds in discrete-time
/// acceleration/torque control of robot manipulators"). With `dt` the period and `D`
/// the largest deceleration a joint is counted on for, joint `i` at `(q, qd)` gets
/// `qdd <= min((v_max - qd) / dt, 2 (q_max - q - qd dt) / dt^2,
/// (-(2 qd + D dt) + sqrt(D (D dt^2 - 4 qd dt + 8 (q_max - q)))) / (2 dt))` and the
/// mirror image below: the last (viability) term keeps the state one from which the
/// joint can still stop before its limit at deceleration `D`, so that a limit is never
/// crossed at the commanded deceleration. Continuous joints have no position term; a
/// joint without a velocity limit (0 in the URDF) no velocity term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitBounds {
    /// The control period `dt` (s).
    pub period: f64,
    /// `D` (rad/s^2, or m/s^2 for prismatic joints).
    pub max_deceleration: f64,
}

impl LimitBounds {
    pub fn check(&self) -> Result<(), ControlError> {
        ControlError::check_sign("limit bounds period", self.period, true)?;
        ControlError::check_sign("limit bounds max_deceleration", self.max_deceleration, true)
    }

    /// The acceleration interval of one joint (see the type's docs).
    pub fn interval(&self, q: f64, qd: f64, (lo, hi): (f64, f64), vmax: f64) -> (f64, f64) {
        let (dt, d) = (self.period, self.max_deceleration);
        let upper = |x: f64, v: f64| -> f64 {
            // x: distance to the limit ahead, v: velocity towards it
            let mut a = f64::INFINITY;
            if vmax > 0.0 && vmax.is_finite() {
                a = a.min((vmax - v) / dt);
            }
            if x.is_finite() {
                a = a.min(2.0 * (x - v * dt) / (dt * dt));
                let disc = d * (d * dt * dt - 4.0 * v * dt + 8.0 * x);
                let viable = if disc >= 0.0 {
                    (-(2.0 * v + d * dt) + disc.sqrt()) / (2.0 * dt)
                } else {
                    -d
                };
                a = a.min(viable);
            }
            a
        };
        let up = upper(hi - q, qd);
        let down = -upper(q - lo, -qd);
        if down <= up {
            (down, up)
        } else {
            // no acceleration keeps both (the state is already past what D can stop):
            // the one nearest both, their midpoint
            let m = 0.5 * (down + up);
            (m, m)
        }
    }
}

/// How torques are kept within the effort limits.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum TorqueBound {
    /// The unbounded command, each joint clipped to its limit (the authors' way; it
    /// changes the direction of the task acceleration).
    #[default]
    Clip,
    /// The torque-bounded law of this module.
    Bounded {
        keep: Keep,
        /// Joint position / velocity limits as acceleration bounds in the same problem.
        limits: Option<LimitBounds>,
    },
}

impl TorqueBound {
    /// The bounded law ([`Keep::Nearest`]), without joint-limit bounds.
    pub const BOUNDED: TorqueBound = TorqueBound::Bounded {
        keep: Keep::Nearest,
        limits: None,
    };
    pub fn name(&self) -> &'static str {
        match self {
            TorqueBound::Clip => "clip",
            TorqueBound::Bounded { .. } => "bounded",
        }
    }
    pub fn check(&self, n: usize) -> Result<(), ControlError> {
        if let TorqueBound::Bounded { limits, .. } = self {
            if n > MAX_BOUNDED_JOINTS {
                return Err(ControlError::TooManyJoints {
                    dof: n,
                    max: MAX_BOUNDED_JOINTS,
                });
            }
            if let Some(l) = limits {
                l.check()?;
            }
        }
        Ok(())
    }
}

/// What the bound did in one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundState {
    /// `s*`: the share of the scaled part of the command that was realised (1: all of
    /// it; also 1 under [`TorqueBound::Clip`]).
    pub scale: f64,
    /// Bounds active at the solution (torque and acceleration rows; joints clipped under
    /// [`TorqueBound::Clip`] or in a fallback).
    pub active: u32,
    /// Active-set iterations (0 when the unbounded command was within the bounds).
    pub iterations: u32,
    /// What was kept ([`Keep::Nearest`] also when [`Keep::Feedforward`] was asked for
    /// and its feed-forward part alone was infeasible).
    pub keep: Keep,
    /// No joint accelerations satisfy the bounds: the unbounded command, clipped.
    pub infeasible: bool,
    /// The solver gave up (iteration limit, degenerate working set): clipped.
    pub fallback: bool,
}

impl Default for BoundState {
    fn default() -> Self {
        Self {
            scale: 1.0,
            active: 0,
            iterations: 0,
            keep: Keep::Nearest,
            infeasible: false,
            fallback: false,
        }
    }
}

impl BoundState {
    /// A bound shaped this tick's torques (active, clipped or a fallback).
    pub fn at_bound(&self) -> bool {
        self.active > 0 || self.scale < 1.0 || self.infeasible || self.fallback
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fail {
    IterationLimit,
    Degenerate,
    Unbounded,
}

/// A working set: the constraints held active, in the order they were added. A
/// constraint is a side of a two-sided row: `c = 2 r` is `a_r . x <= hi_r`, `c = 2 r + 1`
/// is `-a_r . x <= -lo_r`.
#[derive(Clone, Copy, Debug)]
struct Work {
    idx: [usize; NV],
    k: usize,
}

impl Work {
    const EMPTY: Work = Work { idx: [0; NV], k: 0 };
    fn has(&self, c: usize) -> bool {
        self.idx[..self.k].contains(&c)
    }
    fn push(&mut self, c: usize) -> Result<(), Fail> {
        if self.k == NV {
            return Err(Fail::Degenerate);
        }
        self.idx[self.k] = c;
        self.k += 1;
        Ok(())
    }
    fn remove(&mut self, j: usize) {
        for i in j..self.k - 1 {
            self.idx[i] = self.idx[i + 1];
        }
        self.k -= 1;
    }
}

/// The sign of constraint `c`'s normal (`+a_r` or `-a_r`).
#[inline(always)]
fn side(c: usize) -> f64 {
    if c & 1 == 0 {
        1.0
    } else {
        -1.0
    }
}

/// `lo_r <= a_r . x <= hi_r`, `r < rows`, in `d` unknowns; an infinite bound never
/// binds. Two-sided rows: a torque bound's two sides share one normal, so each row
/// costs one dot product in every test, not two.
#[derive(Clone, Debug)]
struct Polytope {
    a: [[f64; NV]; NR],
    lo: [f64; NR],
    hi: [f64; NR],
    rows: usize,
    d: usize,
}

/// `a . b` over the first `d` entries. Every row and vector is zero beyond its
/// polytope's unknowns, so the sum runs over all `NV` entries: one fixed-length,
/// vectorised loop.
#[inline(always)]
fn dot(a: &[f64; NV], b: &[f64; NV], d: usize) -> f64 {
    debug_assert!(
        a[d.min(NV)..].iter().all(|v| *v == 0.0) || b[d.min(NV)..].iter().all(|v| *v == 0.0)
    );
    let mut s = [0.0; NV];
    for k in 0..NV {
        s[k] = a[k] * b[k];
    }
    (s[0] + s[4]) + (s[1] + s[5]) + ((s[2] + s[6]) + (s[3] + s[7]))
}

impl Polytope {
    const EMPTY: Polytope = Polytope {
        a: [[0.0; NV]; NR],
        lo: [0.0; NR],
        hi: [0.0; NR],
        rows: 0,
        d: 0,
    };

    /// Appends the row `lo <= a . x <= hi` (`a` zero beyond the polytope's unknowns).
    #[inline(always)]
    fn push(&mut self, a: [f64; NV], lo: f64, hi: f64) {
        let r = self.rows;
        self.a[r] = a;
        self.lo[r] = lo;
        self.hi[r] = hi;
        self.rows += 1;
    }

    /// The bound of constraint `c` (its side's `hi`, or `-lo`).
    #[inline(always)]
    fn bound(&self, c: usize) -> f64 {
        if c & 1 == 0 {
            self.hi[c >> 1]
        } else {
            -self.lo[c >> 1]
        }
    }

    /// `n_c . v` for constraint `c`'s normal `n_c`.
    #[inline(always)]
    fn along(&self, c: usize, v: &[f64; NV]) -> f64 {
        side(c) * dot(&self.a[c >> 1], v, self.d)
    }

    /// Rows scaled to unit norm (a row of no norm is a constant: it stays, with its
    /// bounds, and can never be made active). The norms first, then their square roots
    /// and reciprocals as one independent batch, then the scaling: no chain of a square
    /// root and a division per row.
    #[inline(always)]
    fn normalise(&mut self) {
        // padded to whole groups of 8 lanes, so that the roots and reciprocals are
        // fixed-length vector operations
        let mut inv = [0.0; NR.next_multiple_of(8)];
        for r in 0..self.rows {
            inv[r] = dot(&self.a[r], &self.a[r], self.d);
        }
        for group in inv.chunks_exact_mut(8).take(self.rows.div_ceil(8)) {
            for v in group {
                let n = v.sqrt();
                *v = if n > 1e-300 { 1.0 / n } else { 1.0 };
            }
        }
        for r in 0..self.rows {
            let s = inv[r];
            // zeros beyond `d` stay zero: one fixed-length loop
            for v in &mut self.a[r] {
                *v *= s;
            }
            self.lo[r] *= s;
            self.hi[r] *= s;
        }
    }

    /// The largest violation `max_r max(a_r . x - hi_r, lo_r - a_r . x)` (0 when feasible).
    #[inline]
    fn violation(&self, x: &[f64; NV]) -> f64 {
        let mut v: f64 = 0.0;
        for r in 0..self.rows {
            let ax = dot(&self.a[r], x, self.d);
            v = v.max(ax - self.hi[r]).max(self.lo[r] - ax);
        }
        v
    }

    /// The Cholesky factor of the working constraints' Gram matrix `A_W A_W^T`, into the
    /// first `w.k` rows of `l` (written in place: a returned 8 x 8 array is copied, not
    /// built where it is used), with the *reciprocal* of each pivot on the diagonal: the
    /// solves multiply where they would divide (no chain of divisions).
    #[inline(always)]
    fn gram_factor(&self, w: &Work, l: &mut [[f64; NV]; NV]) -> Result<(), Fail> {
        for i in 0..w.k {
            let (ci, ri) = (w.idx[i], w.idx[i] >> 1);
            for j in 0..=i {
                let (cj, rj) = (w.idx[j], w.idx[j] >> 1);
                let mut s = side(ci) * side(cj) * dot(&self.a[ri], &self.a[rj], self.d);
                for m in 0..j {
                    s -= l[i][m] * l[j][m];
                }
                if i == j {
                    if s <= 1e-20 {
                        return Err(Fail::Degenerate);
                    }
                    l[i][i] = 1.0 / s.sqrt();
                } else {
                    l[i][j] = s * l[j][j];
                }
            }
        }
        Ok(())
    }

    /// `(A_W A_W^T)^-1 r` from the factor (reciprocal pivots on its diagonal).
    #[inline(always)]
    fn gram_solve(l: &[[f64; NV]; NV], k: usize, mut r: [f64; NV]) -> [f64; NV] {
        if k == 1 {
            // one constraint (the common case): r / |a|^2
            r[0] *= l[0][0] * l[0][0];
            return r;
        }
        for i in 0..k {
            let mut s = r[i];
            for m in 0..i {
                s -= l[i][m] * r[m];
            }
            r[i] = s * l[i][i];
        }
        for i in (0..k).rev() {
            let mut s = r[i];
            for m in i + 1..k {
                s -= l[m][i] * r[m];
            }
            r[i] = s * l[i][i];
        }
        r
    }

    /// `A_W^T mu`.
    #[inline]
    fn rows_times(&self, w: &Work, mu: &[f64; NV]) -> [f64; NV] {
        let mut x = [0.0; NV];
        for i in 0..w.k {
            let c = w.idx[i];
            let m = side(c) * mu[i];
            for (xv, av) in x.iter_mut().zip(&self.a[c >> 1]) {
                *xv += m * av;
            }
        }
        x
    }

    /// `g` projected on the null space of the working constraints, and the multipliers
    /// `lambda = (A_W A_W^T)^-1 A_W g`, so that `p = g - A_W^T lambda`.
    #[inline]
    fn project(&self, w: &Work, g: &[f64; NV]) -> Result<([f64; NV], [f64; NV]), Fail> {
        let mut l = [[0.0; NV]; NV];
        self.gram_factor(w, &mut l)?;
        let mut r = [0.0; NV];
        for i in 0..w.k {
            r[i] = self.along(w.idx[i], g);
        }
        let lam = Self::gram_solve(&l, w.k, r);
        let back = self.rows_times(w, &lam);
        let mut p = *g;
        for k in 0..NV {
            p[k] -= back[k];
        }
        Ok((p, lam))
    }

    /// The point of the working constraints' face nearest the origin,
    /// `A_W^T (A_W A_W^T)^-1 b_W` (the vertex when they are `d`): where a warm start
    /// begins.
    #[inline]
    fn face_point(&self, w: &Work) -> Result<[f64; NV], Fail> {
        self.face_point_mu(w).map(|(x, _)| x)
    }

    /// [`Polytope::face_point`] `x = A_W^T mu` and its `mu`: for the least-distance
    /// problem, `x` is optimal exactly when `mu <= 0` (the multipliers of `min |x|^2 / 2`
    /// are `-mu`), which a warm start checks without a projection.
    #[inline]
    fn face_point_mu(&self, w: &Work) -> Result<([f64; NV], [f64; NV]), Fail> {
        let mut l = [[0.0; NV]; NV];
        self.gram_factor(w, &mut l)?;
        let mut r = [0.0; NV];
        for i in 0..w.k {
            r[i] = self.bound(w.idx[i]);
            if !r[i].is_finite() {
                return Err(Fail::Degenerate);
            }
        }
        let mut mu = Self::gram_solve(&l, w.k, r);
        let mut x = self.rows_times(w, &mu);
        // one step of iterative refinement: the Gram matrix squares the rows' condition
        let mut res = [0.0; NV];
        for i in 0..w.k {
            res[i] = self.bound(w.idx[i]) - self.along(w.idx[i], &x);
        }
        let dmu = Self::gram_solve(&l, w.k, res);
        let dx = self.rows_times(w, &dmu);
        for k in 0..NV {
            x[k] += dx[k];
            mu[k] += dmu[k];
        }
        Ok((x, mu))
    }

    /// The solution on its final working set, recomputed in one piece (what the steps
    /// left of rounding is removed) where that stays feasible: the vertex for a linear
    /// programme, the face's nearest point for the least-distance problem.
    fn polish(&self, x: &mut [f64; NV], w: &Work, least_distance: bool) {
        if w.k == 0 || (!least_distance && w.k < self.d) {
            return;
        }
        if let Ok(xp) = self.face_point(w) {
            if self.violation(&xp) <= self.violation(x).max(1e-13) {
                *x = xp;
            }
        }
    }

    /// The primal active-set method from a feasible `x` with working set `w` (constraints
    /// active at `x`): `objective = Some(c)` maximises `c . x`; `None` minimises
    /// `|x|^2 / 2`. Returns whether `x` or the working set changed.
    /// Bland's rule on both sides (the lowest index enters and leaves among ties).
    fn active_set(
        &self,
        objective: Option<&[f64; NV]>,
        x: &mut [f64; NV],
        w: &mut Work,
        iterations: &mut u32,
    ) -> Result<bool, Fail> {
        let d = self.d;
        let mut moved = false;
        loop {
            if *iterations >= MAX_ACTIVE_SET_ITERATIONS {
                return Err(Fail::IterationLimit);
            }
            *iterations += 1;
            let g = match objective {
                Some(c) => *c,
                None => {
                    let mut g = [0.0; NV];
                    for k in 0..NV {
                        g[k] = -x[k];
                    }
                    g
                }
            };
            let (p, lam) = self.project(w, &g)?;
            let pn = dot(&p, &p, d).sqrt();
            let gn = dot(&g, &g, d).sqrt();
            if pn > 1e-12 * gn.max(1.0) && w.k < d {
                let mut alpha = if objective.is_none() {
                    1.0
                } else {
                    f64::INFINITY
                };
                let mut block = None;
                let tol = 1e-10 * pn;
                for r in 0..self.rows {
                    let ap = dot(&self.a[r], &p, d);
                    // the side the step moves towards
                    let (c, rate, slack) = if ap > tol {
                        (2 * r, ap, self.hi[r] - dot(&self.a[r], x, d))
                    } else if ap < -tol {
                        (2 * r + 1, -ap, dot(&self.a[r], x, d) - self.lo[r])
                    } else {
                        continue;
                    };
                    if !slack.is_finite() || w.has(c) {
                        continue;
                    }
                    let step = slack.max(0.0) / rate;
                    if step < alpha {
                        alpha = step;
                        block = Some(c);
                    }
                }
                if !alpha.is_finite() {
                    return Err(Fail::Unbounded);
                }
                for k in 0..NV {
                    x[k] += alpha * p[k];
                }
                moved |= alpha > 0.0;
                if let Some(c) = block {
                    w.push(c)?;
                    moved = true;
                }
                continue;
            }
            // stationary on the working set: optimal unless a multiplier is negative
            let tol = 1e-12 * gn.max(1.0);
            let mut leave = None;
            for j in 0..w.k {
                if lam[j] < -tol && leave.is_none_or(|l: usize| w.idx[j] < w.idx[l]) {
                    leave = Some(j);
                }
            }
            match leave {
                None => return Ok(moved),
                Some(j) => {
                    w.remove(j);
                    moved = true;
                }
            }
        }
    }
}

/// The bounded law's solver and its buffers (one per controller): nothing allocates.
#[derive(Clone, Debug)]
pub struct BoundedSolver {
    n: usize,
    /// `M` at the dynamics state, row-major.
    pub(crate) m: [f64; MAX_BOUNDED_JOINTS * MAX_BOUNDED_JOINTS],
    /// `qdd*(a_keep)` and `J# a_scaled`.
    pub(crate) u0: [f64; MAX_BOUNDED_JOINTS],
    pub(crate) u1: [f64; MAX_BOUNDED_JOINTS],
    /// The null-space basis (n x m, column `j` at `z[j]`).
    z: [[f64; MAX_BOUNDED_JOINTS]; 6],
    /// Acceleration bounds of the joint-limit rows, when set.
    pub(crate) acc: [(f64, f64); MAX_BOUNDED_JOINTS],
    level1: Polytope,
    level2: Polytope,
    phase1: Polytope,
    nearest: Polytope,
    /// The previous tick's level-1 working set (warm start), when it had one.
    warm: Option<Work>,
    /// Turns the warm start off (the tests compare warm and cold solutions).
    pub warm_start: bool,
}

impl BoundedSolver {
    pub fn new(n: usize) -> Self {
        Self {
            n,
            m: [0.0; MAX_BOUNDED_JOINTS * MAX_BOUNDED_JOINTS],
            u0: [0.0; MAX_BOUNDED_JOINTS],
            u1: [0.0; MAX_BOUNDED_JOINTS],
            z: [[0.0; MAX_BOUNDED_JOINTS]; 6],
            acc: [(f64::NEG_INFINITY, f64::INFINITY); MAX_BOUNDED_JOINTS],
            level1: Polytope::EMPTY,
            level2: Polytope::EMPTY,
            phase1: Polytope::EMPTY,
            nearest: Polytope::EMPTY,
            warm: None,
            warm_start: true,
        }
    }

    /// Forgets the warm start (a new motion, or a test's cold solve).
    pub fn reset(&mut self) {
        self.warm = None;
    }

    /// An orthonormal basis `Z` of the null space of the 6 x n column-major Jacobian
    /// ([`null_basis`]; `factor`, when given, is the damped solve's factor of `J J^T`).
    pub(crate) fn null_space(&mut self, jac: &[f64], factor: Option<&GramFactor>) {
        let n = self.n;
        // a constant joint count lets every loop unroll
        match n {
            7 => null_basis::<7, 8>(jac, factor, &mut self.z),
            8 => null_basis::<8, 8>(jac, factor, &mut self.z),
            9 => null_basis::<9, 12>(jac, factor, &mut self.z),
            10 => null_basis::<10, 12>(jac, factor, &mut self.z),
            11 => null_basis::<11, 12>(jac, factor, &mut self.z),
            12 => null_basis::<12, 12>(jac, factor, &mut self.z),
            _ => {}
        }
    }

    /// Builds the problem of rule `keep` from `u0`, `u1`, `m`, `acc` (set by the caller),
    /// the unbounded torques `tau_star = M (u0 + u1) + h` and the effort limits, and
    /// solves it; writes `qdd` and `tau`. When the state says `infeasible` or `fallback`,
    /// `qdd` and `tau` are left as they were: what to command then is the caller's
    /// (the clipped unbounded command).
    pub(crate) fn solve(
        &mut self,
        tau_star: &[f64],
        effort: &[f64],
        with_acc: bool,
        keep: Keep,
        qdd: &mut [f64],
        tau: &mut [f64],
    ) -> BoundState {
        // a constant joint count lets every loop unroll (as in `null_space`)
        match self.n {
            7 => self.solve_n::<7>(tau_star, effort, with_acc, keep, qdd, tau),
            8 => self.solve_n::<8>(tau_star, effort, with_acc, keep, qdd, tau),
            9 => self.solve_n::<9>(tau_star, effort, with_acc, keep, qdd, tau),
            10 => self.solve_n::<10>(tau_star, effort, with_acc, keep, qdd, tau),
            11 => self.solve_n::<11>(tau_star, effort, with_acc, keep, qdd, tau),
            12 => self.solve_n::<12>(tau_star, effort, with_acc, keep, qdd, tau),
            1 => self.solve_n::<1>(tau_star, effort, with_acc, keep, qdd, tau),
            2 => self.solve_n::<2>(tau_star, effort, with_acc, keep, qdd, tau),
            3 => self.solve_n::<3>(tau_star, effort, with_acc, keep, qdd, tau),
            4 => self.solve_n::<4>(tau_star, effort, with_acc, keep, qdd, tau),
            5 => self.solve_n::<5>(tau_star, effort, with_acc, keep, qdd, tau),
            6 => self.solve_n::<6>(tau_star, effort, with_acc, keep, qdd, tau),
            // no such controller (`TorqueBound::check`): the clipped command
            _ => BoundState {
                keep,
                fallback: true,
                ..BoundState::default()
            },
        }
    }

    fn solve_n<const N: usize>(
        &mut self,
        tau_star: &[f64],
        effort: &[f64],
        with_acc: bool,
        keep: Keep,
        qdd: &mut [f64],
        tau: &mut [f64],
    ) -> BoundState {
        let nearest = keep == Keep::Nearest;
        let n = N;
        debug_assert_eq!(self.n, N);
        let md = N.saturating_sub(6);
        let d = 1 + md;
        // the torques of the scaled part and of the null space, M u1 and M Z, as sums of
        // M's columns (M is symmetric: column j = row j), so that each step is one
        // fixed-length loop over the joints
        let mut t1 = [0.0; N];
        let mut mz = [[0.0; N]; 6];
        for j in 0..n {
            let col: &[f64; N] = self.m[j * n..(j + 1) * n].try_into().unwrap();
            let u = self.u1[j];
            for i in 0..n {
                t1[i] += col[i] * u;
            }
            for k in 0..md {
                let zk = self.z[k][j];
                for i in 0..n {
                    mz[k][i] += col[i] * zk;
                }
            }
        }
        // M u0 + h = M (qdd* - u1) + (tau* - M qdd*) = tau* - M u1
        let t0: [f64; N] = core::array::from_fn(|i| tau_star[i] - t1[i]);
        // Keep::Nearest works in x' = (wgt (s - 1), y), wgt = |u1|: |x'|^2 = |qdd - qdd*|^2;
        // a row lo <= a0 s + a_y y <= hi is there lo - a0 <= (a0 / wgt) x'_0 + a_y y <= hi - a0
        let wgt = {
            let mut s2 = 0.0;
            for v in &self.u1[..n] {
                s2 += v * v;
            }
            s2.sqrt().max(1e-12)
        };
        let inv_wgt = 1.0 / wgt;
        let p = if nearest {
            &mut self.nearest
        } else {
            &mut self.level1
        };
        p.rows = 0;
        p.d = d;
        let mut push = |mut a: [f64; NV], lo: f64, hi: f64| {
            if nearest {
                let a0 = a[0];
                a[0] = a0 * inv_wgt;
                p.push(a, lo - a0, hi - a0);
            } else {
                p.push(a, lo, hi);
            }
        };
        let mut a = [0.0; NV];
        for i in 0..n {
            // -e <= t0 + t1 s + (M Z y) <= e
            a[0] = t1[i];
            for k in 0..md {
                a[1 + k] = mz[k][i];
            }
            let e = effort[i];
            push(a, -e - t0[i], e - t0[i]);
        }
        if with_acc {
            for i in 0..n {
                // lo <= u0 + u1 s + Z y <= hi
                a[0] = self.u1[i];
                for k in 0..md {
                    a[1 + k] = self.z[k][i];
                }
                let (lo, hi) = self.acc[i];
                push(a, lo - self.u0[i], hi - self.u0[i]);
            }
        }
        // 0 <= s <= 1, the last row
        let mut e0 = [0.0; NV];
        e0[0] = 1.0;
        push(e0, 0.0, 1.0);
        p.normalise();
        let rows = p.rows;

        let mut iterations = 0;
        let mut x = [0.0; NV];
        let mut w = Work::EMPTY;
        let mut infeasible = false;
        let mut result: Result<bool, Fail> = Ok(false);
        let work = if nearest { &self.nearest } else { &self.level1 };
        // where s = 0, y = 0 lies in the working coordinates
        let mut origin = [0.0; NV];
        if nearest {
            origin[0] = -wgt;
        }
        // a warm start: the previous tick's active constraints, where their face point
        // is feasible
        let mut warm_ok = false;
        // the warm start's face point is already the least-distance optimum
        let mut warm_optimal = false;
        if let (true, Some(prev)) = (self.warm_start, self.warm) {
            if prev.idx[..prev.k].iter().all(|&c| c >> 1 < rows) {
                if let Ok((xw, mu)) = work.face_point_mu(&prev) {
                    if work.violation(&xw) <= 1e-12 {
                        x = xw;
                        w = prev;
                        warm_ok = true;
                        // the active-set method's own stationarity test, without its
                        // projection (p = 0 on the face, its multipliers are -mu)
                        let tol = 1e-12 * dot(&xw, &xw, d).sqrt().max(1.0);
                        warm_optimal = nearest && mu[..prev.k].iter().all(|&m| -m >= -tol);
                    }
                }
            }
        }
        if !warm_ok {
            // a feasible start: s = 0, y = 0 when it is, else phase 1 (the least largest
            // violation, from there): each side of a bound row a one-sided row with the
            // slack t, `+-a . x - t <= +-bound`
            x = origin;
            let v0 = work.violation(&origin);
            if v0 > 0.0 {
                let ph = &mut self.phase1;
                ph.rows = 0;
                ph.d = d + 1;
                for r in 0..rows - 1 {
                    let mut row = work.a[r];
                    row[d] = -1.0;
                    ph.push(row, f64::NEG_INFINITY, work.hi[r]);
                    let mut neg: [f64; NV] = core::array::from_fn(|k| -work.a[r][k]);
                    neg[d] = -1.0;
                    ph.push(neg, f64::NEG_INFINITY, -work.lo[r]);
                }
                ph.push(work.a[rows - 1], work.lo[rows - 1], work.hi[rows - 1]);
                // t >= 0
                let mut tpos = [0.0; NV];
                tpos[d] = 1.0;
                ph.push(tpos, 0.0, f64::INFINITY);
                let mut xp = origin;
                xp[d] = v0;
                let mut wp = Work::EMPTY;
                let mut c = [0.0; NV];
                c[d] = -1.0;
                result = ph.active_set(Some(&c), &mut xp, &mut wp, &mut iterations);
                if result.is_ok() {
                    xp[d] = 0.0;
                    x = xp;
                    if work.violation(&x) > FEASIBILITY_TOL {
                        infeasible = true;
                    }
                }
            }
        }
        if nearest {
            if warm_optimal {
                // one active-set iteration's worth: the optimality test
                iterations = 1;
            } else if result.is_ok() && !infeasible {
                result = self
                    .nearest
                    .active_set(None, &mut x, &mut w, &mut iterations);
                // a warm start that was already optimal is exact as it stands
                if result == Ok(true) {
                    self.nearest.polish(&mut x, &w, true);
                }
            }
            x[0] = x[0] * inv_wgt + 1.0;
        } else {
            if result.is_ok() && !infeasible {
                let mut c = [0.0; NV];
                c[0] = 1.0;
                result = self
                    .level1
                    .active_set(Some(&c), &mut x, &mut w, &mut iterations);
                if result == Ok(true) {
                    self.level1.polish(&mut x, &w, false);
                }
            }
            if result.is_ok() && !infeasible && md > 0 {
                // level 2: s fixed at s*, the least |y| (rows without s, re-normalised)
                let s = x[0];
                let l1 = &self.level1;
                let p2 = &mut self.level2;
                p2.rows = 0;
                p2.d = md;
                for r in 0..rows - 1 {
                    let mut row = [0.0; NV];
                    row[..NV - 1].copy_from_slice(&l1.a[r][1..]);
                    let shift = l1.a[r][0] * s;
                    p2.push(row, l1.lo[r] - shift, l1.hi[r] - shift);
                }
                p2.normalise();
                let mut y = [0.0; NV];
                y[..md].copy_from_slice(&x[1..d]);
                let mut w2 = Work::EMPTY;
                result = p2.active_set(None, &mut y, &mut w2, &mut iterations);
                if result == Ok(true) {
                    p2.polish(&mut y, &w2, true);
                    x[1..d].copy_from_slice(&y[..md]);
                }
            }
        }
        let fallback = result.is_err();
        self.warm = if result.is_ok() && !infeasible {
            Some(w)
        } else {
            None
        };
        if fallback || infeasible {
            return BoundState {
                scale: 1.0,
                active: 0,
                iterations,
                keep,
                infeasible,
                fallback,
            };
        }
        let s = x[0];
        for i in 0..n {
            let mut v = self.u0[i] + s * self.u1[i];
            for k in 0..md {
                v += self.z[k][i] * x[1 + k];
            }
            qdd[i] = v;
        }
        let mut active = 0;
        for i in 0..n {
            let mut t = t0[i] + s * t1[i];
            for k in 0..md {
                t += mz[k][i] * x[1 + k];
            }
            // within the bounds by construction; the clamp removes rounding
            let e = effort[i];
            active += u32::from(e.is_finite() && e - t.abs() <= 1e-9 * e.max(1.0));
            tau[i] = t.clamp(-e, e);
        }
        if with_acc {
            for i in 0..n {
                let (lo, hi) = self.acc[i];
                let tol = 1e-9 * (lo.abs().max(hi.abs())).max(1.0);
                active += u32::from(qdd[i] >= hi - tol || qdd[i] <= lo + tol);
            }
        }
        BoundState {
            scale: s,
            active,
            iterations,
            keep,
            infeasible,
            fallback,
        }
    }
}

/// An orthonormal basis of the null space of the 6 x N Jacobian into `z[j][..N]`, from
/// the projector `P = 1 - J^T (J J^T)^-1 J = 1 - W^T W`, `W = L^-1 J`, `J J^T = L L^T`:
/// `P` is symmetric and idempotent of rank `N - 6`, so `z = P e_k / sqrt(P_kk)` is a unit
/// vector of its range, and `P - z z^T` again a projector, of rank one less (pivoted
/// Cholesky of `P`, the largest diagonal first; only `P`'s diagonal and the columns
/// taken are formed). Independent dot products only: the
/// processor overlaps them, where a Householder QR is one long chain. With `factor`, the
/// damped solve's own `L D L^T` factor of `J J^T`, `W = D^-1/2 L^-1 J` and no
/// factorisation here. Where `J J^T` is too ill-conditioned for that (a pivot below
/// `1e-6` of the pivots' or the diagonal's sum), the Householder QR of `J^T`
/// ([`householder_null`]).
#[inline(always)]
fn null_basis<const N: usize, const P: usize>(
    jac: &[f64],
    factor: Option<&GramFactor>,
    z: &mut [[f64; MAX_BOUNDED_JOINTS]; 6],
) {
    // every array below is a row over the N joints, padded with zeros to P lanes (a
    // multiple of 4), so that each step is one fixed-length loop that vectorises
    // without a remainder: J's rows, then W's. The padding lanes stay zero in J, W and
    // the columns, and are never chosen as pivots.
    debug_assert!(P >= N && P.is_multiple_of(4));
    let cols = &jac[..6 * N];
    let mut jr = [[0.0; P]; 6];
    for i in 0..N {
        for r in 0..6 {
            jr[r][i] = cols[6 * i + r];
        }
    }
    // W = D^-1/2 L^-1 J (the damped solve's L D L^T) or L^-1 J (a Cholesky L L^T here),
    // row by row: W_r = (J_r - sum_{k<r} L_rk W'_k) scaled
    let mut l = [[0.0; 6]; 6];
    let mut scale = [0.0; 6];
    let mut unit = false;
    match factor {
        Some(f) => {
            let sum_d: f64 = f.inv_d.iter().map(|v| 1.0 / v).sum();
            if f.inv_d
                .iter()
                .any(|v| !(v.is_finite() && 1.0 / v > 1e-6 * sum_d))
            {
                householder_null::<N>(jac, z);
                return;
            }
            l = f.l;
            unit = true;
            for r in 0..6 {
                scale[r] = f.inv_d[r].sqrt();
            }
        }
        None => {
            let mut g = [[0.0; 6]; 6];
            for r in 0..6 {
                for t in 0..=r {
                    let mut s = 0.0;
                    for i in 0..P {
                        s += jr[r][i] * jr[t][i];
                    }
                    g[r][t] = s;
                }
            }
            let trace: f64 = (0..6).map(|r| g[r][r]).sum();
            for i in 0..6 {
                for j in 0..=i {
                    let mut s = g[i][j];
                    for k in 0..j {
                        s -= l[i][k] * l[j][k];
                    }
                    if i == j {
                        if s.is_nan() || s <= 1e-6 * trace {
                            householder_null::<N>(jac, z);
                            return;
                        }
                        l[i][i] = s.sqrt();
                        scale[i] = 1.0 / l[i][i];
                    } else {
                        l[i][j] = s * scale[j];
                    }
                }
            }
        }
    }
    // unit: L is unit lower triangular and t = L^-1 J is scaled afterwards
    // (W = D^-1/2 t); otherwise each row is scaled as it is formed (W = L^-1 J)
    let mut w = [[0.0; P]; 6];
    let mut t = [[0.0; P]; 6];
    for r in 0..6 {
        let mut v = jr[r];
        for k in 0..r {
            let lk = l[r][k];
            let prev = if unit { &t[k] } else { &w[k] };
            for i in 0..P {
                v[i] -= lk * prev[i];
            }
        }
        t[r] = v;
        for i in 0..P {
            w[r][i] = v[i] * scale[r];
        }
    }
    // the diagonal of P = 1 - W^T W, and of P deflated by the columns taken so far
    let mut diag = [1.0; P];
    for wr in &w {
        for i in 0..P {
            diag[i] -= wr[i] * wr[i];
        }
    }
    let mut taken = [[0.0; P]; 6];
    for j in 0..N - 6 {
        let rank = (N - 6 - j) as f64;
        // the largest diagonal, its value carried in a register (not reloaded through
        // the index found so far) and selected without a branch
        let (mut k, mut d) = (0, diag[0]);
        for (i, &v) in diag.iter().enumerate().take(N).skip(1) {
            let better = v > d;
            k = if better { i } else { k };
            d = if better { v } else { d };
        }
        if d.is_nan() || d <= 0.5 * rank / N as f64 {
            // the diagonal of a rank-r projector sums to r: its largest is >= r / N
            householder_null::<N>(jac, z);
            return;
        }
        // column k of the deflated projector: e_k - W^T w_k - sum_i z_i z_i[k]
        let mut v = [0.0; P];
        v[k] = 1.0;
        for wr in &w {
            let wk = wr[k];
            for i in 0..P {
                v[i] -= wr[i] * wk;
            }
        }
        for t in taken.iter().take(j) {
            let tk = t[k];
            for i in 0..P {
                v[i] -= t[i] * tk;
            }
        }
        let sd = 1.0 / d.sqrt();
        for i in 0..P {
            v[i] *= sd;
            diag[i] -= v[i] * v[i];
        }
        taken[j] = v;
        z[j][..N].copy_from_slice(&v[..N]);
    }
}

/// The last `N - 6` columns of `Q` in `J^T = Q R` (Householder), into `z[j][..N]`. Every
/// loop runs over all `N` rows (the reflector `v_k` is zero above row `k`), so that each
/// is fixed-length and vectorises.
#[inline(always)]
fn householder_null<const N: usize>(jac: &[f64], z: &mut [[f64; MAX_BOUNDED_JOINTS]; 6]) {
    // J^T as columns of length N: c[k][i] = J[k][i]
    let mut c = [[0.0; N]; 6];
    for i in 0..N {
        for k in 0..6 {
            c[k][i] = jac[6 * i + k];
        }
    }
    let mut vs = [[0.0; N]; 6];
    let mut beta = [0.0; 6];
    for k in 0..6 {
        let mut v = [0.0; N];
        for i in 0..N {
            v[i] = if i >= k { c[k][i] } else { 0.0 };
        }
        let mut norm2 = 0.0;
        for x in &v {
            norm2 += x * x;
        }
        let norm = norm2.sqrt();
        let alpha = if c[k][k] >= 0.0 { -norm } else { norm };
        v[k] -= alpha;
        let mut vn2 = 0.0;
        for x in &v {
            vn2 += x * x;
        }
        if vn2 > 0.0 {
            beta[k] = 2.0 / vn2;
            for col in c.iter_mut().skip(k + 1) {
                let mut s = 0.0;
                for i in 0..N {
                    s += v[i] * col[i];
                }
                s *= beta[k];
                for i in 0..N {
                    col[i] -= s * v[i];
                }
            }
        }
        vs[k] = v;
    }
    for (j, zj) in z.iter_mut().enumerate().take(N - 6) {
        let mut e = [0.0; N];
        e[6 + j] = 1.0;
        for k in (0..6).rev() {
            let mut s = 0.0;
            for i in 0..N {
                s += vs[k][i] * e[i];
            }
            s *= beta[k];
            for i in 0..N {
                e[i] -= s * vs[k][i];
            }
        }
        zj[..N].copy_from_slice(&e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded 6 x n Jacobian with singular values spread down to `smallest`.
    fn jacobian(n: usize, seed: u64, smallest: f64) -> Vec<f64> {
        let mut x = seed;
        let mut r = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut j: Vec<f64> = (0..6 * n).map(|_| r()).collect();
        // shrink row 5 towards a combination of the others
        for i in 0..n {
            j[6 * i + 5] = smallest * j[6 * i + 5] + j[6 * i] + 0.5 * j[6 * i + 1];
        }
        j
    }

    fn check(z: &[[f64; MAX_BOUNDED_JOINTS]; 6], jac: &[f64], n: usize, tol: f64) {
        for a in 0..n - 6 {
            for b in 0..n - 6 {
                let d: f64 = (0..n).map(|i| z[a][i] * z[b][i]).sum();
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((d - want).abs() < tol, "n {n}: z{a}.z{b} = {d}");
            }
            for k in 0..6 {
                let v: f64 = (0..n).map(|i| jac[6 * i + k] * z[a][i]).sum();
                assert!(v.abs() < tol, "n {n}: (J z{a})[{k}] = {v}");
            }
        }
    }

    #[test]
    fn null_space_bases_are_orthonormal_and_in_the_null_space() {
        for n in 7..=12 {
            for (seed, smallest) in [(1, 1.0), (2, 1e-3), (3, 1e-7), (4, 0.0)] {
                let jac = jacobian(n, seed * 31 + n as u64, smallest);
                let mut s = BoundedSolver::new(n);
                s.null_space(&jac, None);
                check(&s.z, &jac, n, 1e-9);
                // from the damped solve's own factor
                let mut dls = super::super::dls::DampedLeastSquares::new(0.04, 0.04);
                dls.set_keep_factor(true);
                let mut out = vec![0.0; n];
                if dls.solve(&jac, &[1.0; 6], None, &mut out).is_ok() {
                    s.null_space(&jac, dls.gram_factor());
                    check(&s.z, &jac, n, 1e-9);
                }
                let mut z = [[0.0; MAX_BOUNDED_JOINTS]; 6];
                match n {
                    7 => householder_null::<7>(&jac, &mut z),
                    12 => householder_null::<12>(&jac, &mut z),
                    _ => continue,
                }
                check(&z, &jac, n, 1e-12);
            }
        }
    }
}
