//! The two task-space acceleration laws compared in the paper: the coupled unit dual
//! quaternion law (eq 25, 32, 35) and the decoupled position + quaternion law of
//! Caccavale et al. 1998 (eq 39). Both return a commanded spatial acceleration
//! `omega_c_dot` of the end effector in the base frame, the quantity `J qdd + J_dot qd`.

use super::trajectory::Desired;
use super::ControlError;
use crate::algebra::{Quat, Twist, UnitDualQuat, Vec3};
use crate::kinematics::{conventional_to_spatial, spatial_to_conventional};

/// The end effector's measured pose and spatial twist.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskState {
    /// `x_c`.
    pub pose: UnitDualQuat<f64>,
    /// `omega_c = J qd`.
    pub twist: Twist<f64>,
}

/// Which law, with its gains (scalar times identity, as in the paper).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TaskLaw {
    /// Coupled UDQ resolved acceleration (eq 35).
    Coupled { kp: f64, kv: f64 },
    /// Decoupled position + quaternion resolved acceleration (eq 39), the same gains for
    /// position and orientation, as in the paper.
    Decoupled { kp: f64, kv: f64 },
    /// Eq 39 with its own orientation gains. Its small-error rotational stiffness is
    /// `kp_orient / 2` (`vec(q_e) = sin(theta / 2) n ~ theta n / 2`), where the coupled
    /// law's `2 Kp ln x_e` gives `Kp`: `kp_orient = 2 kp` (and `kv_orient = kv`) matches
    /// the coupled law's linearised orientation dynamics.
    DecoupledSeparate {
        kp: f64,
        kv: f64,
        kp_orient: f64,
        kv_orient: f64,
    },
}

impl TaskLaw {
    /// The position gains (for the coupled law, the gains of both parts).
    pub fn gains(&self) -> (f64, f64) {
        match *self {
            TaskLaw::Coupled { kp, kv }
            | TaskLaw::Decoupled { kp, kv }
            | TaskLaw::DecoupledSeparate { kp, kv, .. } => (kp, kv),
        }
    }
    /// The orientation gains (equal to [`gains`](Self::gains) but for
    /// [`TaskLaw::DecoupledSeparate`]).
    pub fn orientation_gains(&self) -> (f64, f64) {
        match *self {
            TaskLaw::DecoupledSeparate {
                kp_orient,
                kv_orient,
                ..
            } => (kp_orient, kv_orient),
            _ => self.gains(),
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            TaskLaw::Coupled { .. } => "coupled",
            TaskLaw::Decoupled { .. } | TaskLaw::DecoupledSeparate { .. } => "decoupled",
        }
    }
    /// The feed-forward part of the command: the law at zero gains (the desired motion's
    /// acceleration and the velocity product terms), so that
    /// `acceleration = feedforward + feedback`.
    pub fn feedforward(&self, cur: &TaskState, des: &Desired) -> Twist<f64> {
        let zero = match *self {
            TaskLaw::Coupled { .. } => TaskLaw::Coupled { kp: 0.0, kv: 0.0 },
            TaskLaw::Decoupled { .. } | TaskLaw::DecoupledSeparate { .. } => {
                TaskLaw::Decoupled { kp: 0.0, kv: 0.0 }
            }
        };
        zero.acceleration(cur, des)
    }
    /// Gains must be finite and non-negative.
    pub fn check(&self) -> Result<(), ControlError> {
        let (kp, kv) = self.gains();
        let (kp_o, kv_o) = self.orientation_gains();
        ControlError::check_sign("gain Kp", kp, false)?;
        ControlError::check_sign("gain Kv", kv, false)?;
        ControlError::check_sign("orientation gain Kp", kp_o, false)?;
        ControlError::check_sign("orientation gain Kv", kv_o, false)
    }
    /// The commanded spatial acceleration of the end effector.
    pub fn acceleration(&self, cur: &TaskState, des: &Desired) -> Twist<f64> {
        match *self {
            TaskLaw::Coupled { kp, kv } => coupled(kp, kv, cur, des).accel,
            TaskLaw::Decoupled { kp, kv } => decoupled(kp, kv, cur, des),
            TaskLaw::DecoupledSeparate {
                kp,
                kv,
                kp_orient,
                kv_orient,
            } => decoupled_separate([kp, kv], [kp_orient, kv_orient], cur, des),
        }
    }
}

/// The pose error `x_e = x_d x_c*` (eq 25) with the sign fix for the two equilibria: of
/// `x_e` and `-x_e` (the same pose) the one with non-negative real scalar part, so that
/// the law turns the short way round.
pub fn pose_error(x_d: &UnitDualQuat<f64>, x_c: &UnitDualQuat<f64>) -> UnitDualQuat<f64> {
    (*x_d * x_c.conj()).shortest()
}

/// What the coupled law computes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoupledTerms {
    /// `x_e` (eq 25, sign fixed).
    pub x_e: UnitDualQuat<f64>,
    /// `ln x_e`.
    pub ln_x_e: Twist<f64>,
    /// `omega_e = Ad(x_e*) omega_d - omega_c` (eq 32).
    pub omega_e: Twist<f64>,
    /// The commanded spatial acceleration (eq 35).
    pub accel: Twist<f64>,
}

/// The coupled law (eq 35):
/// `a = 2 Kp ln x_e + Kv omega_e + vec(omega_c, Ad(x_e*) omega_d) + Ad(x_e*) omega_d_dot`.
/// With `x_e_dot = 1/2 x_e omega_e` it makes the error obey
/// `omega_e_dot + Kv omega_e + 2 Kp ln x_e = 0`, i.e. `ln x_e'' + Kv ln x_e' + Kp ln x_e = 0`
/// to first order (eq 36).
pub fn coupled(kp: f64, kv: f64, cur: &TaskState, des: &Desired) -> CoupledTerms {
    let x_e = pose_error(&des.pose, &cur.pose);
    let ln_x_e = x_e.ln();
    let x_e_conj = x_e.conj();
    let w = x_e_conj.ad(des.twist);
    let omega_e = w - cur.twist;
    let accel =
        ln_x_e.scale(2.0 * kp) + omega_e.scale(kv) + cur.twist.cross(w) + x_e_conj.ad(des.accel);
    CoupledTerms {
        x_e,
        ln_x_e,
        omega_e,
        accel,
    }
}

/// The orientation error of eq 39: the vector part of `q_d q_c*`, sign fixed so that its
/// scalar part is non-negative.
pub fn quaternion_error(q_d: Quat<f64>, q_c: Quat<f64>) -> Vec3<f64> {
    let e = q_d * q_c.conj();
    if e.w < 0.0 {
        -e.v
    } else {
        e.v
    }
}

/// The decoupled law (eq 39): for the end-effector point `p`,
/// `p_ddot* = p_ddot_d + Kv (p_dot_d - p_dot) + Kp (p_d - p)` and
/// `w_dot* = w_dot_d + Kv (w_d - w) + Kp vec(q_d q_c*)`, turned into the spatial
/// acceleration at the current state by eq 23-24.
pub fn decoupled(kp: f64, kv: f64, cur: &TaskState, des: &Desired) -> Twist<f64> {
    decoupled_separate([kp, kv], [kp, kv], cur, des)
}

/// Eq 39 with position gains `[kp, kv]` and orientation gains `[kp_o, kv_o]`.
pub fn decoupled_separate(
    [kp, kv]: [f64; 2],
    [kp_o, kv_o]: [f64; 2],
    cur: &TaskState,
    des: &Desired,
) -> Twist<f64> {
    let p_d = des.pose.translation();
    let p = cur.pose.translation();
    let (pd_d, pdd_d) = spatial_to_conventional(p_d, &des.twist, &des.accel);
    let (pd, _) = spatial_to_conventional(p, &cur.twist, &Twist::zero());
    let (w_d, wd_d, w) = (des.twist.re, des.accel.re, cur.twist.re);
    let e_o = quaternion_error(des.pose.rotation(), cur.pose.rotation());
    let pdd_cmd = pdd_d + (pd_d - pd).scale(kv) + (p_d - p).scale(kp);
    let wd_cmd = wd_d + (w_d - w).scale(kv_o) + e_o.scale(kp_o);
    let (_, accel) = conventional_to_spatial(p, w, pd, wd_cmd, pdd_cmd);
    accel
}

/// Position error `|p_d - p_c|` (m) and orientation error `2 acos |w|` of `q_d q_c*` (rad):
/// the two quantities of the paper's Table 1.
pub fn tracking_errors(x_d: &UnitDualQuat<f64>, x_c: &UnitDualQuat<f64>) -> (f64, f64) {
    let ep = (x_d.translation() - x_c.translation()).norm();
    let e = x_d.rotation() * x_c.rotation().conj();
    // 2 acos|w| computed as 2 atan2(|v|, |w|), accurate for small angles
    let eo = 2.0 * e.v.norm().atan2(e.w.abs());
    (ep, eo)
}
