"""Objects pickle (a Chain by its URDF text and ends, a Robot by name), so a
multiprocessing pool (or Dask, Ray) can ship them to workers."""

import multiprocessing as mp
import pickle

import numpy as np

import udq
from conftest import ROBOTS, random_states


def rnea_on(arm, q):
    return arm.rnea(q, np.zeros_like(q), np.zeros_like(q))


def test_round_trip():
    for arm in (
        udq.Robot("baxter_right"),
        udq.Robot("panda", path="generic"),
        udq.Chain.from_urdf(ROBOTS / "ur5.urdf", "base_link", "tool0"),
    ):
        back = pickle.loads(pickle.dumps(arm))
        assert type(back) is type(arm)
        assert (back.dof, back.path, back.joint_names) == (arm.dof, arm.path, arm.joint_names)
        q = random_states(arm, 4)["q"]
        assert rnea_on(back, q).tobytes() == rnea_on(arm, q).tobytes()


def test_a_spawned_process_pool_gets_the_same_bytes():
    arms = [udq.Robot("baxter_right"), udq.Chain.from_urdf(ROBOTS / "ur5.urdf", "base_link", "tool0")]
    ctx = mp.get_context("spawn")  # a fresh interpreter: the arm really crosses by pickle
    with ctx.Pool(2) as pool:
        for arm in arms:
            q = random_states(arm, 64)["q"]
            parts = pool.starmap(rnea_on, [(arm, q[:32]), (arm, q[32:])])
            assert np.concatenate(parts).tobytes() == rnea_on(arm, q).tobytes()
