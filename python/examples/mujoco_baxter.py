"""The paper's experiment with MuJoCo as the plant: udq's coupled (eq 35) and decoupled
(eq 39) controllers at 200 Hz drive MuJoCo's model of Baxter's right arm (built by
MuJoCo's own URDF importer from robots/baxter.urdf, see mujoco_model.py), integrated by
MuJoCo's RK4 at 1 kHz. Beside each run, the same controller on udq's own ideal plant (RK4
at 1 kHz over udq's forward dynamics, ``aba``) from the same start: two independent
simulators of the same rigid bodies.

The motion is the paper's: a quarter turn about the vertical line through (0.15, -0.50)
by a rest-to-rest cubic over 20 s (experiments/baxter_paper.toml), from the pose the arm
has at the IK seed of that file; the arm starts 0.05 rad off that posture in every
joint, so that there is a transient to track out. Statistics are Table 1's, over
t >= 2 s.

    python python/examples/mujoco_baxter.py [DURATION]
"""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
import numpy as np

import udq

sys.path.insert(0, str(Path(__file__).resolve().parent))
from mujoco_model import chain_model, joint_order  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
CONTROL_HZ, SIM_HZ = 200, 1000
SEED = np.array([-0.3321, -0.7317, -0.5357, 1.1298, 0.2911, 1.0684, -1.6456])
START_OFFSET = 0.05
LAWS = {
    "coupled": dict(law="coupled", kp=190.0, kv=6.0),
    "decoupled": dict(law="decoupled", kp=190.0, kv=6.0),
}


def paper_trajectory(arm, duration=20.0):
    return udq.ScrewTrajectory(
        [0.15, -0.50, 0.0], [0.0, 0.0, 1.0], arm.fk(SEED), np.pi / 2, duration
    )


class MujocoPlant:
    """MuJoCo's model, RK4 at SIM_HZ, torques applied as generalized forces."""

    name = "MuJoCo"

    def __init__(self, arm):
        self.model = chain_model((ROOT / "robots" / "baxter.urdf").read_text(), arm.joint_names,
                                 timestep=1.0 / SIM_HZ)
        self.model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
        self.data = mujoco.MjData(self.model)
        self.idx = joint_order(self.model, arm.joint_names)

    def reset(self, q, qd):
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self.idx], self.data.qvel[self.idx] = q, qd
        mujoco.mj_forward(self.model, self.data)

    def state(self):
        return self.data.qpos[self.idx].copy(), self.data.qvel[self.idx].copy()

    def step(self, tau):
        self.data.qfrc_applied[self.idx] = tau
        mujoco.mj_step(self.model, self.data)


class UdqIdealPlant:
    """udq's forward dynamics (``aba``) integrated by RK4 at SIM_HZ."""

    name = "udq ideal"

    def __init__(self, arm):
        self.arm, self.h = arm, 1.0 / SIM_HZ

    def reset(self, q, qd):
        self.q, self.qd = np.array(q, dtype=float), np.array(qd, dtype=float)

    def state(self):
        return self.q.copy(), self.qd.copy()

    def step(self, tau):
        f = lambda q, qd: (qd, self.arm.aba(q, qd, tau))  # noqa: E731
        h, q, qd = self.h, self.q, self.qd
        k1 = f(q, qd)
        k2 = f(q + 0.5 * h * k1[0], qd + 0.5 * h * k1[1])
        k3 = f(q + 0.5 * h * k2[0], qd + 0.5 * h * k2[1])
        k4 = f(q + h * k3[0], qd + h * k3[1])
        self.q = q + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        self.qd = qd + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])


def run(plant, arm, law, run_time=20.0, transient=2.0):
    """One closed-loop run; Table 1's statistics over t >= transient."""
    traj = paper_trajectory(arm)
    ctl = udq.ResolvedAcceleration(arm, lookahead=0.5 / CONTROL_HZ, **LAWS[law])
    plant.reset(SEED + START_OFFSET, np.zeros(arm.dof))
    per_tick = SIM_HZ // CONTROL_HZ
    eo, ep, taus, clipped = [], [], [], 0
    for k in range(int(round(run_time * CONTROL_HZ))):
        t = k / CONTROL_HZ
        q, qd = plant.state()
        out = ctl.tick(q, qd, traj.sample(t), full=True)
        if t >= transient:
            eo.append(out["orientation_error"])
            ep.append(out["position_error"])
            taus.append(out["tau"])
            clipped += out["clipped"] > 0
        for _ in range(per_tick):
            plant.step(out["tau"])
    eo, ep = np.array(eo), np.array(ep)
    return {
        "rmse_orient_rad": float(np.sqrt(np.mean(eo**2))),
        "std_orient_rad": float(eo.std()),
        "rmse_pos_m": float(np.sqrt(np.mean(ep**2))),
        "std_pos_m": float(ep.std()),
        "rms_torque_nm": float(np.sqrt(np.mean(np.square(taus)))),
        "clipped_fraction": clipped / len(eo),
    }


def main(run_time=20.0):
    arm = udq.Robot("baxter_right")
    rows = {}
    for law in LAWS:
        for plant in (MujocoPlant(arm), UdqIdealPlant(arm)):
            rows[(law, plant.name)] = run(plant, arm, law, run_time)
    cols = list(rows)
    print(f"Table 1 rows, t >= 2 s of {run_time:g} s, 200 Hz control, 1 kHz RK4 plants")
    print(f"{'':22}" + "".join(f"{law + ' / ' + p:>24}" for law, p in cols))
    for stat, unit, scale in (
        ("rmse_orient_rad", "RMSE orient (deg)", 180 / np.pi),
        ("std_orient_rad", "StD orient (deg)", 180 / np.pi),
        ("rmse_pos_m", "RMSE pos (mm)", 1e3),
        ("std_pos_m", "StD pos (mm)", 1e3),
        ("rms_torque_nm", "RMS torque (N m)", 1.0),
        ("clipped_fraction", "ticks clipped (%)", 100.0),
    ):
        print(f"{unit:22}" + "".join(f"{rows[c][stat] * scale:>24.5g}" for c in cols))
    return rows


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 20.0)
