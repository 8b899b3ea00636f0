"""udq's exceptions. Every one is a ``udq.Error``; each is also the builtin a Python user
would catch for it (``ValueError`` for bad input, ``LookupError`` for a missing name,
``ArithmeticError`` for a singular arm)."""


class Error(Exception):
    """Base class of every exception udq raises."""


class ModelError(Error, ValueError):
    """A robot description that cannot be turned into a chain (a malformed URDF, a link
    that is not in it, a tip not below the base, ...). ``kind`` is the reader's error
    variant (``"UnknownLink"``, ``"Parse"``, ...); the message names the file, link or
    joint at fault."""

    kind: str = ""


class UnknownRobotError(Error, LookupError):
    """A robot name that is not generated into this build; ``known`` lists those that are."""

    known: list = []


class NonFiniteError(Error, ValueError):
    """An input with a NaN or infinite entry; the message names the input and the entry
    (and the state, in a batch)."""


class SingularError(Error, ArithmeticError):
    """A function that divides by the mass matrix met a singular one (a body without
    inertia about its joint axis, or a kinematics-only URDF)."""


class BatchError(Error):
    """Some states of a batch failed. ``failed`` lists ``(state, exception)`` in state
    order (each exception a ``NonFiniteError`` or ``SingularError``), ``states`` is the
    batch size and ``result`` the outputs as the call would have returned them: every
    other state computed, the failed states' rows NaN."""

    failed: list = []
    states: int = 0
    result: object = None
