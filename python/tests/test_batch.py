"""A leading batch dimension: (N, n) inputs give (N, ...) outputs through the batch path
(SIMD lanes on generated robots, threads), equal to single calls state by state, and the
same bytes whatever the thread count."""

import numpy as np
import pytest

import udq
from conftest import random_states

N = 37  # not a multiple of any lane count: the tail is exercised


@pytest.mark.parametrize("path", ["generated", "generic"])
def test_batch_equals_single_calls_for_every_function(path):
    arm = udq.Robot("baxter_right", path=path)
    s = random_states(arm, N, seed=1)
    for spec in udq.FUNCTIONS:
        method = getattr(arm, spec["name"])
        args = [s[k] for k in spec["inputs"]]
        batch = method(*args)
        batch = batch if isinstance(batch, tuple) else (batch,)
        for o, b in zip(spec["outputs"], batch):
            assert b.shape[0] == N
        for k in range(N):
            single = method(*[a[k] for a in args])
            single = single if isinstance(single, tuple) else (single,)
            for o, b, one in zip(spec["outputs"], batch, single):
                assert b[k].shape == one.shape
                # lanes use FMA where a default-flags single call does not: equal to
                # rounding, relative to the array's size (derivatives sum many terms)
                scale = max(1.0, np.abs(one).max())
                err = np.abs(b[k] - one).max()
                assert err <= 1e-11 * scale, (spec["name"], o["name"], k, err)


@pytest.mark.parametrize("path", ["generated", "generic"])
def test_threads_give_the_same_bytes(path):
    arm = udq.Robot("baxter_right", path=path)
    s = random_states(arm, 203, seed=2)
    for name in ("rnea", "aba", "kinematics", "aba_derivatives"):
        spec = next(f for f in udq.FUNCTIONS if f["name"] == name)
        args = [s[k] for k in spec["inputs"]]
        one = getattr(arm, name)(*args, threads=1)
        one = one if isinstance(one, tuple) else (one,)
        for threads in (2, 3, 0):
            other = getattr(arm, name)(*args, threads=threads)
            other = other if isinstance(other, tuple) else (other,)
            for a, b in zip(one, other):
                assert a.tobytes() == b.tobytes(), (name, threads)


def test_output_shapes(baxter):
    n = baxter.dof
    q = np.zeros((5, n))
    assert baxter.fk(q).shape == (5, 8)
    assert baxter.jacobian(q).shape == (5, 6, n)
    assert baxter.mass_matrix(q).shape == (5, n, n)
    assert baxter.jdot_qd(q, q).shape == (5, 6)
    assert [a.shape for a in baxter.rnea_derivatives(q, q, q)] == [(5, n, n)] * 2
    assert baxter.fk(q[0]).shape == (8,)
    assert baxter.jacobian(q[0]).shape == (6, n)
    # an empty batch is a batch
    assert baxter.rnea(np.zeros((0, n)), np.zeros((0, n)), np.zeros((0, n))).shape == (0, n)


def test_input_is_converted_not_rejected(baxter):
    n = baxter.dof
    s = random_states(baxter, 8, seed=7)
    want = baxter.rnea(s["q"], s["qd"], s["qdd"])
    # Fortran order, a strided view, float32, and lists: all converted
    fortran = np.asfortranarray(s["q"])
    wide = np.zeros((8, 2 * n))
    wide[:, ::2] = s["qd"]
    got = baxter.rnea(fortran, wide[:, ::2], s["qdd"].tolist())
    np.testing.assert_array_equal(got, want)
    q32 = s["q"][0].astype(np.float32)
    np.testing.assert_array_equal(
        baxter.rnea(q32, s["qd"][0], s["qdd"][0]),
        baxter.rnea(q32.astype(np.float64), s["qd"][0], s["qdd"][0]),
    )
    ints = np.zeros(n, dtype=np.int64)
    np.testing.assert_array_equal(baxter.gravity(ints), baxter.gravity(np.zeros(n)))


def test_inputs_are_not_modified(baxter):
    s = random_states(baxter, 9, seed=8)
    copies = {k: v.copy() for k, v in s.items()}
    baxter.aba_derivatives(s["q"], s["qd"], s["tau"], threads=2)
    for k in s:
        np.testing.assert_array_equal(s[k], copies[k])


def test_batch_lanes_is_reported():
    lanes = udq.batch_lanes()
    assert lanes.split()[0] in ("avx512f+fma", "avx2+fma", "scalar")


def test_misaligned_and_read_only_buffers_are_taken(baxter):
    # what unpickling from a byte stream can give (dask, multiprocessing): a float64
    # array at an odd address, and a read-only one
    s = random_states(baxter, 6, seed=9)
    want = baxter.rnea(s["q"], s["qd"], s["qdd"])
    raw = bytearray(s["q"].nbytes + 1)
    odd = np.frombuffer(raw, dtype=np.float64, offset=1, count=s["q"].size).reshape(s["q"].shape)
    odd[...] = s["q"]
    assert not odd.flags.aligned
    frozen = s["qd"].copy()
    frozen.flags.writeable = False
    np.testing.assert_array_equal(baxter.rnea(odd, frozen, s["qdd"]), want)


def test_a_batch_releases_the_gil(baxter):
    # another Python thread keeps running while a long batch is computed: the main
    # thread's loop iterations fill the middle half of the batch's span. (Were the GIL
    # held, the main thread could run only at the edges, within one switch interval,
    # 5 ms, of the call's start or end.)
    import sys
    import threading
    import time

    s = random_states(baxter, 400_000, seed=10)
    span = {}

    def work():
        span["start"] = time.perf_counter()
        baxter.aba(s["q"], s["qd"], s["tau"])
        span["end"] = time.perf_counter()

    t = threading.Thread(target=work)
    ticks = []
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
    t.join()
    a, b = span["start"], span["end"]
    assert b - a > 4 * sys.getswitchinterval(), b - a
    middle = [x for x in ticks if a + (b - a) / 4 < x < b - (b - a) / 4]
    assert len(middle) > 1000, (len(middle), b - a)
