"""Shared fixtures: the repository's robots and reference values (tests/data, computed
with Pinocchio 4.1; the same files the Rust tests read)."""

import json
from pathlib import Path

import numpy as np
import pytest

import udq

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "robots"
DATA = ROOT / "tests" / "data"
REFERENCE_FILES = sorted(DATA.glob("*.json"))


def reference(path):
    return json.loads(path.read_text())


def arms_for(ref):
    """The chain of a reference file on both paths: generated (if it is in this build) and
    read from the URDF at run time."""
    arms = [("generic", udq.Chain.from_urdf(ROBOTS / ref["urdf"], ref["base"], ref["tip"]))]
    if ref["robot"] in udq.robots():
        arms.append(("generated", udq.Robot(ref["robot"])))
    return arms


def random_states(arm, count, seed=0):
    """`count` states within the joint limits (continuous joints in [-pi, pi])."""
    rng = np.random.default_rng(seed)
    lim = arm.limits
    lo = np.where(np.isfinite(lim["lower"]), lim["lower"], -np.pi)
    hi = np.where(np.isfinite(lim["upper"]), lim["upper"], np.pi)
    n = arm.dof
    q = rng.uniform(lo, hi, size=(count, n))
    qd = rng.uniform(-1, 1, size=(count, n))
    qdd = rng.uniform(-1, 1, size=(count, n))
    tau = rng.uniform(-5, 5, size=(count, n))
    return {"q": q, "qd": qd, "qdd": qdd, "tau": tau}


@pytest.fixture(scope="session")
def baxter():
    return udq.Robot("baxter_right")


@pytest.fixture(scope="session")
def baxter_generic():
    return udq.Chain.from_urdf(ROBOTS / "baxter.urdf", "base", "right_hand_link")
