"""python/examples/dask_batch.py: 100,000 states over a real dask.distributed
LocalCluster of 2 worker processes give the same bytes as the local batch call, and
both workers did part of it."""

import sys
from pathlib import Path

import pytest

pytest.importorskip("dask.distributed")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
import dask_batch  # noqa: E402


def test_dask_local_cluster_gives_the_same_bytes():
    out = dask_batch.run(states=100_000, workers=2)
    assert out["same_bytes"]
    assert len(out["workers_used"]) == 2, out["workers_used"]
