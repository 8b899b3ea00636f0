"""udq: kinematics, dynamics and task-space control of serial arms with unit dual
quaternions, from the paper "Resolved-Acceleration Control of Serial Robotic Manipulators
Using Unit Dual Quaternions" (IFAC 2020).

Two kinds of arm, with the same methods:

- ``udq.Robot("baxter_right")``: code generated for the robot at build time (``udq.robots()``
  lists those in this build);
- ``udq.Chain.from_urdf(path, base, tip)``: any serial chain of a URDF, read at run time
  (the generic path).

Each function of udq's table is a method (``arm.fk(q)``, ``arm.jacobian(q)``,
``arm.rnea(q, qd, qdd)``, ``arm.aba(q, qd, tau)``, ...) taking numpy float64 arrays. Give
``q`` of shape ``(N, n)`` to evaluate N states in one call: they run on SIMD lanes
(``udq.batch_lanes()``) and, with ``threads=``, on several cores, without the GIL.

>>> import numpy as np, udq
>>> arm = udq.Robot("baxter_right")
>>> tau = arm.rnea(np.zeros(arm.dof), np.zeros(arm.dof), np.zeros(arm.dof))
>>> tau.shape
(7,)
"""

from __future__ import annotations

from pathlib import Path as _Path

import numpy as _np

from . import _udq
from ._errors import (
    BatchError,
    Error,
    ModelError,
    NonFiniteError,
    SingularError,
    UnknownRobotError,
)
from ._control import Desired, ResolvedAcceleration, ScrewTrajectory, at_rest, track
from ._table import FUNCTIONS, make_method

__all__ = [
    "Arm",
    "Robot",
    "Chain",
    "robots",
    "batch_lanes",
    "FUNCTIONS",
    "ResolvedAcceleration",
    "ScrewTrajectory",
    "Desired",
    "at_rest",
    "track",
    "Error",
    "ModelError",
    "UnknownRobotError",
    "NonFiniteError",
    "SingularError",
    "BatchError",
]


def robots() -> list:
    """The names of the robots generated into this build (``udq.Robot(name)``)."""
    return _udq.robots()


def batch_lanes() -> str:
    """The SIMD lanes batch calls run on with this CPU, e.g. ``"avx2+fma (4 x f64)"``."""
    return _udq.batch_lanes()


class Arm:
    """What ``Robot`` and ``Chain`` share: the joints, their limits, and one method per
    function of udq's table (``FUNCTIONS``)."""

    __slots__ = ("_arm",)

    @property
    def dof(self) -> int:
        """The number of movable joints n."""
        return self._arm.dof

    @property
    def path(self) -> str:
        """``"generated"`` (code made for this robot at build time) or ``"generic"``."""
        return self._arm.path

    @property
    def gravity_vector(self) -> tuple:
        """Gravity in the base frame, m/s^2, ``(gx, gy, gz)``: what ``rnea``, ``gravity``,
        ``aba`` and the rest of the dynamics use (``gravity(q)`` is the gravity torque)."""
        return self._arm.gravity_vector

    @property
    def joint_names(self) -> list:
        """The movable joints' URDF names, base to tip."""
        return self._arm.joint_names

    @property
    def joint_kinds(self) -> list:
        """``"revolute"``, ``"continuous"`` or ``"prismatic"`` per joint."""
        return self._arm.joint_kinds

    @property
    def limits(self) -> dict:
        """The URDF's limits: ``lower``, ``upper``, ``velocity``, ``effort``, each an (n,) array."""
        return {k: _np.array(v) for k, v in self._arm.limits().items()}

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self._describe()}: {self.dof} joints, {self.path}>"


for _spec in FUNCTIONS:
    setattr(Arm, _spec["name"], make_method(_spec))
del _spec


class Robot(Arm):
    """A robot generated into this build, by name (``udq.robots()``). ``path="generic"``
    gives the generic path on the same chain, e.g. to compare the two."""

    __slots__ = ("name",)

    def __init__(self, name: str, path: str = "generated"):
        if path == "generated":
            self._arm = _udq.generated_robot(name)
        elif path == "generic":
            self._arm = _udq.registry_chain(name)
        else:
            raise ValueError(f"path must be 'generated' or 'generic', got {path!r}")
        self.name = name

    def _describe(self) -> str:
        return repr(self.name)

    def __reduce__(self):
        return (Robot, (self.name, self.path))


class Chain(Arm):
    """The serial chain from link ``base`` to link ``tip`` of a URDF, on the generic path."""

    __slots__ = ("_urdf", "base", "tip", "_gravity")

    def __init__(self, *args, **kwargs):
        raise TypeError(
            "make a Chain with Chain.from_urdf(path, base, tip) or Chain.from_urdf_string(text, base, tip)"
        )

    @classmethod
    def from_urdf_string(cls, text: str, base: str, tip: str, gravity=None) -> "Chain":
        """The chain from ``base`` to ``tip`` of the URDF document ``text``, under
        ``gravity`` (three numbers, m/s^2 in the base frame; default ``(0, 0, -9.81)``, a
        wall- or ceiling-mounted arm sets its own).

        Raises ``udq.ModelError`` (with ``kind``, the reader's error) for a malformed URDF,
        a link that is not in it, a tip not below the base, a non-finite gravity, ..."""
        if gravity is not None:
            gravity = [float(g) for g in gravity]
            if len(gravity) != 3:
                raise ValueError(f"gravity takes three numbers (gx, gy, gz), got {len(gravity)}")
        arm = _udq.chain_from_urdf_string(text, base, tip, gravity)
        chain = object.__new__(cls)
        chain._arm, chain._urdf, chain.base, chain.tip = arm, text, base, tip
        chain._gravity = gravity
        return chain

    @classmethod
    def from_urdf(cls, path, base: str, tip: str, gravity=None) -> "Chain":
        """The chain from ``base`` to ``tip`` of the URDF file ``path`` (``gravity`` as in
        ``from_urdf_string``)."""
        try:
            text = _Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            err = ModelError(f"cannot read URDF file {path}: {e}")
            err.kind = "Io"
            raise err from e
        try:
            return cls.from_urdf_string(text, base, tip, gravity)
        except ModelError as e:
            err = ModelError(f"{path}: {e}")
            err.kind = e.kind
            raise err from None

    @property
    def urdf(self) -> str:
        """The URDF text the chain was read from."""
        return self._urdf

    def _describe(self) -> str:
        return f"{self.base!r} -> {self.tip!r}"

    def __reduce__(self):
        return (Chain.from_urdf_string, (self._urdf, self.base, self.tip, self._gravity))
