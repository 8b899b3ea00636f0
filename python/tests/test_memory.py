"""Repeated calls keep memory flat: 1e5 single calls and 1e3 batch calls (and failing
ones) after a warm-up grow the resident set by less than 2 MB."""

import os

import numpy as np
import pytest

import udq


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="needs Linux /proc")
def test_repeated_calls_do_not_grow_memory(baxter):
    q = np.full(7, 0.1)
    qb = np.full((256, 7), 0.1)
    bad = qb.copy()
    bad[3, 1] = np.nan

    def work(count):
        for _ in range(count):
            baxter.rnea(q, q, q)
        for _ in range(count // 100):
            baxter.aba_derivatives(qb, qb, qb, threads=2)
            try:
                baxter.aba(bad, qb, qb)
            except udq.BatchError:
                pass
            try:
                baxter.fk(np.full(7, np.nan))
            except udq.NonFiniteError:
                pass

    work(20_000)
    before = rss_bytes()
    work(100_000)
    grown = rss_bytes() - before
    assert grown < 2 * 1024 * 1024, f"RSS grew by {grown} bytes"
