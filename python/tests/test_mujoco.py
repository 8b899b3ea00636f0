"""MuJoCo, an independent plant (``pip install mujoco``; CI installs it): its inverse
dynamics and mass matrix (``mj_inverse``, ``mj_fullM``) from its own URDF importer agree
with udq's ``rnea`` and ``mass_matrix`` on 100 random Baxter states to 1e-8 relative.
Like for like: meshes stripped, other joints fixed at zero, damping removed
(examples/mujoco_model.py says why); the states are inside the joint limits, so
MuJoCo's limit constraints are inactive."""

import sys
from pathlib import Path

import numpy as np
import pytest

import udq
from conftest import ROBOTS, random_states

mujoco = pytest.importorskip("mujoco")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from mujoco_model import chain_model, joint_order  # noqa: E402


@pytest.mark.parametrize("path", ["generated", "generic"])
def test_inverse_dynamics_and_mass_matrix_agree_with_mujoco(path):
    arm = udq.Robot("baxter_right", path=path)
    model = chain_model((ROBOTS / "baxter.urdf").read_text(), arm.joint_names)
    data = mujoco.MjData(model)
    idx = joint_order(model, arm.joint_names)
    s = random_states(arm, 100, seed=21)
    tau_batch = arm.rnea(s["q"], s["qd"], s["qdd"])
    m_batch = arm.mass_matrix(s["q"])
    full = np.zeros((model.nv, model.nv))
    worst = 0.0
    for k in range(100):
        data.qpos[idx], data.qvel[idx], data.qacc[idx] = s["q"][k], s["qd"][k], s["qdd"][k]
        mujoco.mj_inverse(model, data)
        tau = data.qfrc_inverse[idx]
        mujoco.mj_fullM(model, data, full)  # MuJoCo 4 signature (m, d, dst)
        m = full[np.ix_(idx, idx)]
        rel_tau = np.abs(tau_batch[k] - tau).max() / max(1.0, np.abs(tau).max())
        rel_m = np.abs(m_batch[k] - m).max() / np.abs(m).max()
        worst = max(worst, rel_tau, rel_m)
    assert worst <= 1e-8, worst
