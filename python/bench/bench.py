"""Speed from Python, one sitting: udq's single calls (argument conversion included)
against ``pin.rnea`` / ``pin.aba``, and udq's batch path against Pinocchio's
``rneaInParallel`` / ``abaInParallel`` at the same thread count, on baxter_right.

    python python/bench/bench.py [--out FILE.json] [--states 1024] [--reps 9]

Each figure is the median over ``reps`` repetitions of a loop that runs for at least
``--min-seconds``; batch figures are ns per state. JSON on stdout (or ``--out``), a
table on stderr. Pinocchio is optional (``pip install pin``); without it only udq runs.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import udq

ROOT = Path(__file__).resolve().parents[2]


def per_call_ns(fn, reps, min_seconds):
    """Median ns per call of ``fn`` over ``reps`` timed loops of >= min_seconds each."""
    calls = 1
    while True:  # calibrate the loop length
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        dt = time.perf_counter() - t0
        if dt >= min_seconds / 4:
            break
        calls *= 2
    calls = max(1, int(calls * min_seconds / max(dt, 1e-9)))
    samples = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        samples.append((time.perf_counter() - t0) / calls * 1e9)
    return statistics.median(samples), samples


def cpu_name():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def pinocchio_model():
    try:
        import pinocchio as pin
    except ImportError:
        return None, None
    ref = json.loads((ROOT / "tests" / "data" / "baxter_right.json").read_text())
    model = pin.buildModelFromUrdf(str(ROOT / "robots" / "baxter.urdf"))
    locked = [model.getJointId(n) for n in ref["generator"]["locked_joints_at_zero"]]
    model = pin.buildReducedModel(model, locked, pin.neutral(model))
    assert list(model.names)[1:] == ref["joints"]
    return pin, model


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out")
    ap.add_argument("--states", type=int, default=1024)
    ap.add_argument("--reps", type=int, default=9)
    ap.add_argument("--min-seconds", type=float, default=0.2)
    ap.add_argument("--threads", default="1,2")
    a = ap.parse_args(argv)
    threads = [int(t) for t in a.threads.split(",")]

    rng = np.random.default_rng(0)
    arms = {"generated": udq.Robot("baxter_right"), "generic": udq.Robot("baxter_right", path="generic")}
    arm = arms["generated"]
    lim = arm.limits
    n, N = arm.dof, a.states
    Q = rng.uniform(lim["lower"], lim["upper"], (N, n))
    QD, QDD, TAU = (rng.uniform(-1, 1, (N, n)) for _ in range(3))
    q, qd, qdd, tau = Q[0], QD[0], QDD[0], TAU[0]
    res = {}

    def record(key, fn, per=1):
        med, samples = per_call_ns(fn, a.reps, a.min_seconds)
        res[key] = {"median_ns": med / per, "samples_ns": [s / per for s in samples]}
        print(f"  {key:42} {med / per:10.1f} ns", file=sys.stderr)

    print(f"udq {udq.batch_lanes()} on {cpu_name()}", file=sys.stderr)
    for path, x in arms.items():
        record(f"udq/{path}/rnea/single", lambda x=x: x.rnea(q, qd, qdd))
        record(f"udq/{path}/aba/single", lambda x=x: x.aba(q, qd, tau))
        for t in threads:
            record(f"udq/{path}/rnea/batch/t{t}", lambda x=x, t=t: x.rnea(Q, QD, QDD, threads=t), N)
            record(f"udq/{path}/aba/batch/t{t}", lambda x=x, t=t: x.aba(Q, QD, TAU, threads=t), N)
    pin, model = pinocchio_model()
    if pin is not None:
        data = model.createData()
        np.testing.assert_allclose(pin.rnea(model, data, q, qd, qdd), arm.rnea(q, qd, qdd), atol=1e-9)
        record("pinocchio/rnea/single", lambda: pin.rnea(model, data, q, qd, qdd))
        record("pinocchio/aba/single", lambda: pin.aba(model, data, q, qd, tau))
        pool = pin.ModelPool(model, max(threads))
        Qf, QDf, QDDf, TAUf = (np.asfortranarray(m.T) for m in (Q, QD, QDD, TAU))
        out = np.zeros((n, N), order="F")
        for t in threads:
            record(f"pinocchio/rnea/batch/t{t}", lambda t=t: pin.rneaInParallel(t, pool, Qf, QDf, QDDf, out), N)
            record(f"pinocchio/aba/batch/t{t}", lambda t=t: pin.abaInParallel(t, pool, Qf, QDf, TAUf, out), N)
        np.testing.assert_allclose(out.T, arm.aba(Q, QD, TAU), atol=1e-8)
    ratios = {}
    if pin is not None:
        for f in ("rnea", "aba"):
            ratios[f"{f}/single: pinocchio / udq generated"] = (
                res[f"pinocchio/{f}/single"]["median_ns"] / res[f"udq/generated/{f}/single"]["median_ns"])
            for t in threads:
                ratios[f"{f}/batch/t{t}: pinocchio / udq generated"] = (
                    res[f"pinocchio/{f}/batch/t{t}"]["median_ns"] / res[f"udq/generated/{f}/batch/t{t}"]["median_ns"])
    for k, v in ratios.items():
        print(f"  {k:42} {v:10.2f} x", file=sys.stderr)
    report = {
        "meta": {
            "cpu": cpu_name(),
            "batch_lanes": udq.batch_lanes(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "pinocchio": None if pin is None else pin.__version__,
            "states": N,
            "reps": a.reps,
            "min_seconds": a.min_seconds,
            "time_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        },
        "results": res,
        "ratios": ratios,
    }
    text = json.dumps(report, indent=1)
    if a.out:
        Path(a.out).write_text(text + "\n")
    else:
        print(text)


if __name__ == "__main__":
    main()
