//! What a movable joint is, apart from any model: its kind and limits (no allocation,
//! usable from `no_std` code).

/// The kind of a movable joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// Rotation by `q` about the axis, within position limits.
    Revolute,
    /// Rotation by `q` about the axis, no position limits (`q` is the angle in rad).
    Continuous,
    /// Translation by `q` along the axis.
    Prismatic,
}

impl JointKind {
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
        }
    }
    #[inline(always)]
    pub fn is_prismatic(self) -> bool {
        matches!(self, JointKind::Prismatic)
    }
}

/// Position, velocity and effort limits of a joint (infinite where the URDF gives none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
    pub effort: f64,
}

impl JointLimits {
    /// No limits: every bound infinite.
    pub const NONE: JointLimits = JointLimits {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        velocity: f64::INFINITY,
        effort: f64::INFINITY,
    };

    /// The positions a joint of `kind` must stay within, `(lower, upper)`: none for a
    /// continuous joint, whatever limits its URDF writes.
    pub fn position_bounds(&self, kind: JointKind) -> (f64, f64) {
        match kind {
            JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
            _ => (self.lower, self.upper),
        }
    }
}
