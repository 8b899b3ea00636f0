"""A batch that outgrows one process, spread by Dask: 100,000 Baxter states split over a
``dask.distributed`` LocalCluster of 2 worker processes (a real scheduler and workers on
loopback). The arm travels to the workers by pickle (by its name; a Chain by its URDF
text); each worker runs udq's batch path on its share. The result is the same bytes as
one local batch call.

    python python/examples/dask_batch.py [N]
"""

from __future__ import annotations

import sys
import time

import numpy as np

import udq


def rnea_share(arm, q, qd, qdd):
    """One task: the batch path on a share of the states, and which worker ran it."""
    from dask.distributed import get_worker

    return arm.rnea(q, qd, qdd), get_worker().address


def run(states: int = 100_000, workers: int = 2, shares: int = 8, seed: int = 0) -> dict:
    from dask.distributed import Client, LocalCluster

    arm = udq.Robot("baxter_right")
    rng = np.random.default_rng(seed)
    q, qd, qdd = (rng.uniform(-1, 1, (states, arm.dof)) for _ in range(3))
    t0 = time.perf_counter()
    local = arm.rnea(q, qd, qdd)
    t_local = time.perf_counter() - t0
    with LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster, Client(cluster) as client:
        parts = np.array_split(np.arange(states), shares)
        t0 = time.perf_counter()
        futures = [client.submit(rnea_share, arm, q[p], qd[p], qdd[p], pure=False) for p in parts]
        results = client.gather(futures)
        t_dask = time.perf_counter() - t0
    spread = np.concatenate([r for r, _ in results])
    return {
        "states": states,
        "same_bytes": spread.tobytes() == local.tobytes(),
        "workers_used": sorted({w for _, w in results}),
        "local_s": t_local,
        "dask_s": t_dask,
    }


if __name__ == "__main__":
    out = run(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
    print(
        f"{out['states']} states: same bytes as the local batch: {out['same_bytes']}; "
        f"workers used: {len(out['workers_used'])}; local {out['local_s'] * 1e3:.1f} ms, "
        f"dask {out['dask_s'] * 1e3:.1f} ms (scheduling and transfer dominate at this size)"
    )
    sys.exit(0 if out["same_bytes"] else 1)
