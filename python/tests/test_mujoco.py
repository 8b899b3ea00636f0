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

import mujoco_baxter  # noqa: E402,F401  (examples/mujoco_baxter.py, imported here so a broken example fails collection)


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


def test_closed_loop_on_mujoco_tracks_as_on_udqs_ideal_plant():
    # examples/mujoco_baxter.py for 5 s: the paper's controllers at 200 Hz on MuJoCo's
    # RK4 at 1 kHz and on udq's own ideal plant (RK4 over aba), same start 0.05 rad off
    # the path posture. The issue asks for 20 %; the two simulators agree far closer
    # (5 significant digits on the 20 s run), so 1 % is asserted.
    import mujoco_baxter as ex

    arm = udq.Robot("baxter_right")
    for law in ex.LAWS:
        on_mujoco = ex.run(ex.MujocoPlant(arm), arm, law, run_time=5.0)
        on_udq = ex.run(ex.UdqIdealPlant(arm), arm, law, run_time=5.0)
        for stat in ("rmse_orient_rad", "rmse_pos_m", "rms_torque_nm"):
            assert on_udq[stat] > 0
            rel = abs(on_mujoco[stat] - on_udq[stat]) / on_udq[stat]
            assert rel <= 0.01, (law, stat, on_mujoco[stat], on_udq[stat])
