//! The paper's experiment trajectory (section 4): the end effector turns about a fixed line
//! of the base frame, its pose `x_d(t) = exp(theta(t)/2 s_line) x_d(0)`, with `theta` a
//! rest-to-rest cubic.

use super::ControlError;
use crate::algebra::{PureDualQuat, Twist, UnitDualQuat, Vec3};

/// The desired motion at one instant, in the base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Desired {
    /// `x_d`.
    pub pose: UnitDualQuat<f64>,
    /// The spatial twist `omega_d` (`x_d_dot = 1/2 omega_d x_d`).
    pub twist: Twist<f64>,
    /// Its time derivative, the spatial acceleration `omega_d_dot`.
    pub accel: Twist<f64>,
}

impl Desired {
    /// A pose held still.
    pub fn at_rest(pose: UnitDualQuat<f64>) -> Self {
        Self {
            pose,
            twist: Twist::zero(),
            accel: Twist::zero(),
        }
    }
    pub fn is_finite(&self) -> bool {
        self.check().is_ok()
    }

    /// Every entry finite, or the first that is not, named (`desired pose[i]`, `desired
    /// twist[i]`, `desired acceleration[i]`).
    pub fn check(&self) -> Result<(), ControlError> {
        ControlError::check_finite("desired pose", &self.pose.to_array())?;
        ControlError::check_finite("desired twist", &self.twist.to_array())?;
        ControlError::check_finite("desired acceleration", &self.accel.to_array())
    }
}

/// A screw motion about a fixed line: rotation by `theta(t)` about the line `l + eps m`
/// (pitch zero), `theta` the cubic `theta_f (3 s^2 - 2 s^3)`, `s = t / T`, held at
/// `theta_f` after `T`. Twist `theta_dot s_line`, acceleration `theta_ddot s_line`.
///
/// With [`back_and_forth`](Self::back_and_forth) the turn does not stop at `T`: it goes
/// back to 0 over the next `T` by the same cubic, forth again, and so on (period `2 T`,
/// at rest at every turning point), for runs of any length that keep moving.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScrewTrajectory {
    /// The unit line (screw axis) `l + eps (p x l)`.
    pub line: PureDualQuat<f64>,
    pub start: UnitDualQuat<f64>,
    /// Total angle `theta_f` (rad).
    pub angle: f64,
    /// Motion time `T` (s).
    pub duration: f64,
    /// Repeat the turn back and forth instead of holding at `theta_f` after `T`.
    pub back_and_forth: bool,
}

impl ScrewTrajectory {
    /// The line through `point` along `direction` (normalised).
    pub fn new(
        point: Vec3<f64>,
        direction: Vec3<f64>,
        start: UnitDualQuat<f64>,
        angle: f64,
        duration: f64,
    ) -> Result<Self, ControlError> {
        ControlError::check_finite("trajectory line point", &[point.x, point.y, point.z])?;
        ControlError::check_finite(
            "trajectory line direction",
            &[direction.x, direction.y, direction.z],
        )?;
        ControlError::check_finite("trajectory start pose", &start.to_array())?;
        ControlError::check_finite("trajectory angle", &[angle])?;
        ControlError::check_sign("motion time (s)", duration, true)?;
        let n = direction.norm();
        if n < 1e-12 {
            return Err(ControlError::ZeroDirection);
        }
        let l = direction.scale(1.0 / n);
        Ok(Self {
            line: PureDualQuat::new(l, point.cross(l)),
            start,
            angle,
            duration,
            back_and_forth: false,
        })
    }

    /// The same turn, repeated back and forth for ever.
    pub fn repeated(self) -> Self {
        Self {
            back_and_forth: true,
            ..self
        }
    }

    /// `(theta, theta_dot, theta_ddot)` at time `t` (zero before 0, held after `T`).
    pub fn angle_at(&self, t: f64) -> (f64, f64, f64) {
        let big_t = self.duration;
        if t <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let (leg, t) = if t < big_t {
            (0.0, t)
        } else if !self.back_and_forth {
            return (self.angle, 0.0, 0.0);
        } else {
            let leg = (t / big_t).floor();
            (leg, t - leg * big_t)
        };
        let s = t / big_t;
        let th = self.angle * (3.0 * s * s - 2.0 * s * s * s);
        let thd = self.angle * (6.0 * s - 6.0 * s * s) / big_t;
        let thdd = self.angle * (6.0 - 12.0 * s) / (big_t * big_t);
        if leg % 2.0 == 0.0 {
            (th, thd, thdd)
        } else {
            // the way back: theta_f - the cubic
            (self.angle - th, -thd, -thdd)
        }
    }

    /// The desired pose, twist and acceleration at `t`.
    pub fn sample(&self, t: f64) -> Desired {
        let (th, thd, thdd) = self.angle_at(t);
        Desired {
            pose: UnitDualQuat::exp(self.line.scale(0.5 * th)) * self.start,
            twist: self.line.scale(thd),
            accel: self.line.scale(thdd),
        }
    }
}
