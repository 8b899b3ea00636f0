"""The function table as Python sees it: shapes, docstrings and the source of one method
per function, all made from ``udq._udq.functions()`` (the runtime's ``FUNCTIONS``). The
methods of ``udq.Robot`` / ``udq.Chain`` and the type stubs (``_stubs.py``) both come
from here, so a function added to the table appears in Python with nothing else to edit."""

from __future__ import annotations

from . import _udq

#: every function of the table, in table order (its index is its id)
FUNCTIONS = tuple(_udq.functions())

#: an output shape's name in the table -> the shape of one state's array
SHAPES = {
    "pose": "(8,)",
    "twist": "(6,)",
    "joints": "(n,)",
    "jacobian": "(6, n)",
    "joint_matrix": "(n, n)",
}

#: what each output shape holds
SHAPE_NOTES = {
    "pose": "a unit dual quaternion [rw, rx, ry, rz, dw, dx, dy, dz]",
    "twist": "a twist or spatial acceleration (wx, wy, wz, v0x, v0y, v0z), v0 the velocity of the body point at the base origin",
    "joints": "a joint-space vector",
    "jacobian": "rows wx wy wz v0x v0y v0z, one column per joint (a Fortran-ordered view, as Pinocchio's)",
    "joint_matrix": "row i, column j at [i, j]",
}


def batch_shape(shape: str) -> str:
    """The shape of an output for a batch of N states: ``(N, ...)``."""
    inner = SHAPES[shape][1:-1].rstrip(",")
    return f"(N, {inner})"


def docstring(spec: dict) -> str:
    """The method's docstring, from its table entry."""
    lines = [spec["doc"], "", "Parameters", "----------"]
    for name in spec["inputs"]:
        lines.append(f"{name} : array_like, shape (n,) or (N, n)")
        lines.append("    One state, or a batch of N states (row k is state k).")
    lines.append("threads : int, keyword-only, default 1")
    lines.append("    Threads a batch is split over (0: every core); the result is the same for any.")
    lines += ["", "Returns", "-------"]
    outs = spec["outputs"]
    for o in outs:
        lines.append(f"{o['name']} : numpy.ndarray, shape {SHAPES[o['shape']]} or {batch_shape(o['shape'])}")
        lines.append(f"    {SHAPE_NOTES[o['shape']]}.")
    if len(outs) > 1:
        lines.append("    (a tuple, in this order)")
    lines += ["", "Raises", "------"]
    lines.append("ValueError")
    lines.append("    An input of the wrong shape (the message names it and the shape expected).")
    lines.append("udq.NonFiniteError")
    lines.append("    A NaN or infinite input (named, with its entry).")
    if spec["singular"]:
        lines.append("udq.SingularError")
        lines.append("    The mass matrix is singular (a body without inertia about its axis).")
    lines.append("udq.BatchError")
    lines.append("    In a batch, some states failed: ``failed`` lists them, ``result`` has the rest.")
    return "\n".join(lines)


def method_source(spec: dict) -> str:
    """The source of the method: its real signature, one call into the extension."""
    args = ", ".join(spec["inputs"])
    return (
        f"def {spec['name']}(self, {args}, *, threads=1):\n"
        f"    return self._arm.eval({spec['id']}, ({args},), threads)\n"
    )


def make_method(spec: dict):
    """The method for one table entry."""
    namespace: dict = {}
    exec(method_source(spec), namespace)  # noqa: S102 - source made from the table above
    fn = namespace[spec["name"]]
    fn.__doc__ = docstring(spec)
    fn.__qualname__ = f"Arm.{spec['name']}"
    fn.__module__ = "udq"
    return fn
