"""The paper's controllers and desired motion, from Python.

``ResolvedAcceleration(arm, law="coupled", kp=190, kv=6)`` is udq's resolved-acceleration
controller (the coupled UDQ law, eq 35 with the two-equilibria sign fix, or the decoupled
law, eq 39; torque law eq 2) on its own copy of ``arm``; ``tick(q, qd, desired)`` returns
the joint torques, clipped to the URDF's effort limits. ``ScrewTrajectory`` is the
paper's motion: a turn about a fixed line by a rest-to-rest cubic. Both pickle by their
settings."""

from __future__ import annotations

import json
from collections import namedtuple

import numpy as np

from . import _udq

#: A desired motion at one instant: ``pose`` (8, unit dual quaternion), ``twist`` and
#: ``accel`` (6 each, spatial: angular first, then the velocity of the body point at the
#: base origin).
Desired = namedtuple("Desired", "pose twist accel")


def at_rest(pose) -> Desired:
    """A pose held still."""
    return Desired(np.asarray(pose, dtype=float), np.zeros(6), np.zeros(6))


class ScrewTrajectory:
    """A turn by ``angle`` (rad) about the line through ``point`` along ``direction``,
    starting at the pose ``start`` (8), by the cubic ``angle (3 s^2 - 2 s^3)``, ``s = t /
    duration``, then held (or, with ``back_and_forth``, turned back and forth for ever)."""

    __slots__ = ("_traj", "_args")

    def __init__(self, point, direction, start, angle, duration, back_and_forth=False):
        args = (
            [float(x) for x in point],
            [float(x) for x in direction],
            [float(x) for x in start],
            float(angle),
            float(duration),
            bool(back_and_forth),
        )
        self._traj = _udq.Trajectory(*args)
        self._args = args

    def sample(self, t: float) -> Desired:
        """The desired pose, twist and acceleration at time ``t`` (s)."""
        return Desired(*self._traj.sample(float(t)))

    def __reduce__(self):
        return (ScrewTrajectory, self._args)


class ResolvedAcceleration:
    """udq's resolved-acceleration controller on ``arm`` (a ``udq.Robot`` or ``udq.Chain``).

    Parameters
    ----------
    arm : udq.Robot or udq.Chain
        The controller keeps its own copy (same path: generated or generic).
    law : "coupled" or "decoupled"
        Eq 35 (translation and orientation errors as one screw) or eq 39.
    kp, kv : float
        The gains, scalar times identity as in the paper (default: the paper's 190, 6).
    kp_orient, kv_orient : float, optional
        For ``law="decoupled"``: separate orientation gains (``kp_orient = 2 kp`` matches
        the coupled law's small-error stiffness).
    redundancy : dict, optional
        Null-space settings for arms with more than 6 joints: ``rest`` (posture; default the
        middle of each joint's range), ``null_kp``, ``null_kd``, ``epsilon``, ``lambda_max``
        (damped least squares), ``limit_kp``, ``limit_margin`` (joint-limit avoidance).
    gravity_compensated : bool
        The plant compensates gravity itself (as Baxter's firmware does): command
        ``RNEA - g``.
    lookahead : float
        Sample-and-hold compensation (s): the torque, held until the next tick, is
        evaluated at the state predicted this far ahead (``udq track`` uses half the
        control period); 0 evaluates it at the measured state.
    torque_bound : "clip" or "bounded"
        How the torques stay within the effort limits: the unbounded command clipped per
        joint (the paper's way), or the torque-bounded law (docs/controllers.md), whose
        torques are within the limits by construction and whose task acceleration keeps
        the commanded direction.
    keep : "nearest", "direction" or "feedforward"
        The bounded law's rule when the command is infeasible (default ``"nearest"``).
    effort_scale : float
        The URDF effort limits scaled by this (default 1).
    limit_bounds : (period, max_deceleration), optional
        Joint position and velocity limits as acceleration bounds of the bounded law
        for the next control period (s), counting on this deceleration (rad/s^2).
    """

    __slots__ = ("_arm", "_args", "_ctl")

    def __init__(
        self,
        arm,
        law="coupled",
        kp=190.0,
        kv=6.0,
        kp_orient=None,
        kv_orient=None,
        redundancy=None,
        gravity_compensated=False,
        lookahead=0.0,
        torque_bound="clip",
        keep="nearest",
        effort_scale=1.0,
        limit_bounds=None,
    ):
        if redundancy is not None:
            redundancy = dict(redundancy)
            if "rest" in redundancy:
                redundancy["rest"] = [float(x) for x in redundancy["rest"]]
        self._args = (
            law,
            float(kp),
            float(kv),
            None if kp_orient is None else float(kp_orient),
            None if kv_orient is None else float(kv_orient),
            redundancy,
            bool(gravity_compensated),
            float(lookahead),
            str(torque_bound),
            str(keep),
            float(effort_scale),
            None if limit_bounds is None else tuple(float(x) for x in limit_bounds),
        )
        self._arm = arm
        # the extension's controller takes the settings in this order
        self._ctl = arm._arm.controller(*self._args)

    @property
    def settings(self) -> dict:
        """What the controller was made with."""
        return dict(zip(_SETTINGS, (self._arm, *self._args)))

    def tick(self, q, qd, desired, full=False):
        """One control tick at the measured ``q``, ``qd`` (n each) towards ``desired`` (a
        ``Desired``, or any ``(pose, twist, accel)``).

        Returns the joint torques (n,), within the effort limits; with ``full=True`` a
        dict: ``tau``, ``tau_unclipped``, ``clipped`` (joints clipped), ``qdd`` (commanded
        joint accelerations), ``accel`` (commanded task acceleration), ``pose`` and
        ``twist`` (the measured task state), ``position_error`` (m) and
        ``orientation_error`` (rad, Table 1's quantities), ``sigma_min``, ``damping`` and
        ``bound`` (``scale``: the share of the command realised, ``active`` bounds,
        ``iterations``, ``keep``, ``infeasible``, ``fallback``, ``at_bound``).
        """
        pose, twist, accel = desired
        return self._ctl.tick(
            _vector(q), _vector(qd), _vector(pose), _vector(twist), _vector(accel), full
        )

    def __reduce__(self):
        return (ResolvedAcceleration, (self._arm, *self._args))


#: ResolvedAcceleration's settings, in the order of its parameters
_SETTINGS = ("arm", "law", "kp", "kv", "kp_orient", "kv_orient", "redundancy",
             "gravity_compensated", "lookahead", "torque_bound", "keep", "effort_scale",
             "limit_bounds")


def _vector(x):
    # one list of floats for the extension (numpy arrays, lists, tuples alike)
    return np.asarray(x, dtype=np.float64).ravel().tolist()


def track(config=None, robot=None, ideal=False, dynamics="generated") -> dict:
    """Runs an experiment file as ``udq track`` does and returns its table.

    ``config`` is a TOML experiment file (``experiments/baxter_paper.toml`` is the paper's;
    ``None``: the bundled experiment of ``robot``, default ``"baxter_right"``); ``ideal``
    replaces its plant by the ideal one; ``dynamics`` is ``"generated"`` or ``"generic"``.
    Returns a dict: ``robot``, ``dynamics``, ``ideal_plant``, ``control_rate``,
    ``transient`` and ``columns``, a list (in the table's order) of dicts with ``key``
    (``coupled``, ``decoupled_same``, ...), ``title``, ``law``, the gains and ``summary``:
    ``rmse_orient_rad``, ``std_orient_rad``, ``rmse_pos_m``, ``std_pos_m``, the maxima,
    ``rms_torque_nm``, ``clipped_fraction`` (share of ticks with a clipped joint), tick
    times and limit violations, over ``t >= transient``."""
    return json.loads(
        _udq.track_json(None if config is None else str(config), robot, bool(ideal), dynamics)
    )
