"""Every function of the table, on both paths, against the reference values of
tests/data (Pinocchio 4.1): 1e-9 absolute, as the Rust tests (tests/reference.rs)."""

import numpy as np
import pytest

import udq
from conftest import REFERENCE_FILES, arms_for, reference

TOL = 1e-9


def close_pose(got, want):
    # a unit dual quaternion and its negative are the same pose
    return min(np.abs(got - want).max(), np.abs(got + want).max()) <= TOL


@pytest.mark.parametrize("path", REFERENCE_FILES, ids=lambda p: p.stem)
def test_every_function_matches_the_reference(path):
    ref = reference(path)
    checked = set()
    for label, arm in arms_for(ref):
        assert arm.dof == len(ref["joints"])
        assert arm.joint_names == ref["joints"]
        for spec in udq.FUNCTIONS:
            method = getattr(arm, spec["name"])
            for k, case in enumerate(ref["cases"]):
                args = [np.array(case[key]) for key in spec["input_keys"]]
                out = method(*args)
                outs = out if isinstance(out, tuple) else (out,)
                assert len(outs) == len(spec["outputs"])
                for o, got in zip(spec["outputs"], outs):
                    key = o["case_key"]
                    if key is None:
                        continue
                    want = np.array(ref["cases"][k][key])
                    assert got.shape == want.shape, (spec["name"], o["name"])
                    if o["shape"] == "pose":
                        assert close_pose(got, want), (label, spec["name"], k)
                    else:
                        err = np.abs(got - want).max()
                        assert err <= TOL, (label, spec["name"], o["name"], k, err)
                    checked.add((label, spec["name"], o["name"]))
    # every output with a reference key was compared, on every path
    keyed = {(s["name"], o["name"]) for s in udq.FUNCTIONS for o in s["outputs"] if o["case_key"]}
    for label, _ in arms_for(ref):
        assert {(f, o) for (lab, f, o) in checked if lab == label} == keyed


def test_outputs_without_a_reference_key_agree_with_those_with_one(baxter):
    # kinematics = (fk, jacobian, jdot_qd); aba_derivatives' third output = M^-1
    ref = reference(REFERENCE_FILES[0])
    for case in ref["cases"][:5]:
        q, qd, tau = (np.array(case[k]) for k in ("q", "qd", "tau_in"))
        pose, jac, a = baxter.kinematics(q, qd)
        np.testing.assert_allclose(pose, baxter.fk(q), atol=1e-15)
        np.testing.assert_allclose(jac, baxter.jacobian(q), atol=1e-14)
        np.testing.assert_allclose(a, baxter.jdot_qd(q, qd), atol=1e-12)
        minv = baxter.aba_derivatives(q, qd, tau)[2]
        np.testing.assert_allclose(minv, np.array(case["mass_matrix_inverse"]), atol=TOL)
