"""Adds Pinocchio's tip-frame Jacobians to the reference files and writes the
changed-gravity references (tests/data/README.md, "Tip Jacobian" and "Gravity").

    python -m venv venv && venv/bin/pip install pin==4.1.0 numpy
    venv/bin/python tests/data/scripts/tip_and_gravity.py

For every case of tests/data/<robot>.json (its q, qd, qdd, tau_in as stored) it writes
`jacobian_tip` and `jacobian_tip_dot` (Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian of
the tip and its time variation, angular rows first, base coordinates) into the case, and
tests/data/gravity/<robot>.json: the same inputs with gravity GRAVITY and the dynamics
keys recomputed. Running it again reproduces both byte for byte.
"""
import json
import pathlib
import sys

import numpy as np
import pinocchio as pin

DATA = pathlib.Path(__file__).resolve().parent.parent
ROBOTS = DATA.parent.parent / "robots"
# a gravity with every component nonzero (an arm on a tilted mount), so that a swapped or
# dropped component shows
GRAVITY = [2.5, -4.0, -8.5]


def model_of(doc):
    full = pin.buildModelFromUrdf(str(ROBOTS / doc["urdf"]))
    locked = doc["generator"].get("locked_joints_at_zero", [])
    ids = [full.getJointId(j) for j in locked]
    model = pin.buildReducedModel(full, ids, pin.neutral(full)) if ids else full
    names = [model.names[i] for i in range(1, model.njoints)]
    assert names == doc["joints"], (names, doc["joints"])
    return model


def swap(j):
    """Pinocchio's (v; w) rows to the files' (w; v)."""
    return np.vstack([j[3:], j[:3]])


def rows(a):
    return [[float(x) for x in r] for r in a]


def vec(a):
    return [float(x) for x in a]


def compact(v):
    return json.dumps(v, separators=(", ", ": "))


def dump(doc):
    """The files' layout: a top-level key per line, `bodies` a line per body, `cases` a
    line per key of each case (what the generator that wrote them printed)."""
    out = []
    for k, v in doc.items():
        if k == "cases":
            items = [
                "    {\n" + ",\n".join(f"      {compact(a)}: {compact(b)}" for a, b in c.items()) + "\n    }"
                for c in v
            ]
        elif k == "bodies":
            items = ["    " + compact(b) for b in v]
        else:
            out.append(f"  {compact(k)}: {compact(v)}")
            continue
        out.append(f"  {compact(k)}: [\n" + ",\n".join(items) + "\n  ]")
    return "{\n" + ",\n".join(out) + "\n}\n"


def main():
    for robot in ["baxter_right", "panda", "ur5"]:
        path = DATA / f"{robot}.json"
        doc = json.loads(path.read_text())
        model = model_of(doc)
        data = model.createData()
        tip = model.getFrameId(doc["tip"])
        base = model.getFrameId(doc["base"])
        pin.framesForwardKinematics(model, data, pin.neutral(model))
        # the base is fixed: its rotation in the world takes world vectors to base ones
        rb = data.oMf[base].rotation.T
        blk = np.kron(np.eye(2), rb)
        for case in doc["cases"]:
            q, qd = np.array(case["q"]), np.array(case["qd"])
            pin.computeJointJacobiansTimeVariation(model, data, q, qd)
            pin.updateFramePlacements(model, data)
            j = pin.getFrameJacobian(model, data, tip, pin.LOCAL_WORLD_ALIGNED)
            jd = pin.getFrameJacobianTimeVariation(model, data, tip, pin.LOCAL_WORLD_ALIGNED)
            case["jacobian_tip"] = rows(swap(blk @ j))
            case["jacobian_tip_dot"] = rows(swap(blk @ jd))
        path.write_text(dump(doc))

        g = dict(doc)
        g["gravity"] = GRAVITY
        g["generator"] = dict(doc["generator"], script="scripts/tip_and_gravity.py")
        model.gravity.linear = data.oMf[base].rotation @ np.array(GRAVITY)
        data = model.createData()
        cases = []
        for case in doc["cases"]:
            q, qd, qdd, tau_in = (np.array(case[k]) for k in ["q", "qd", "qdd", "tau_in"])
            zero = np.zeros(model.nv)
            # copies: Pinocchio returns views of `data`, which the next call overwrites
            dq = np.array(pin.computeRNEADerivatives(model, data, q, qd, qdd)[0])
            adq = np.array(pin.computeABADerivatives(model, data, q, qd, tau_in)[0])
            cases.append(
                {
                    "q": case["q"],
                    "qd": case["qd"],
                    "qdd": case["qdd"],
                    "tau_in": case["tau_in"],
                    "tau": vec(pin.rnea(model, data, q, qd, qdd)),
                    "nonlinear": vec(pin.rnea(model, data, q, qd, zero)),
                    "gravity_torque": vec(pin.computeGeneralizedGravity(model, data, q)),
                    "qdd_aba": vec(pin.aba(model, data, q, qd, tau_in)),
                    "rnea_dq": rows(dq),
                    "aba_dq": rows(adq),
                }
            )
        g["cases"] = cases
        for k in ["bodies", "links_fixed_to_base", "urdf_path"]:
            g.pop(k, None)
        out = DATA / "gravity" / f"{robot}.json"
        out.parent.mkdir(exist_ok=True)
        out.write_text(dump(g))
        print(f"{robot}: {len(doc['cases'])} cases", file=sys.stderr)


if __name__ == "__main__":
    main()
