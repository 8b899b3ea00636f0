"""An independent implementation in the same process: Pinocchio (``pip install
pin==4.1.0``; CI installs it) on 50 random states of every bundled chain, on both
paths. Skipped where Pinocchio is not installed.

Pinocchio reads the whole URDF; the side branches udq leaves out of a chain (Baxter's
other arm and head, the grippers' fingers) are locked at zero, as in tests/data. Its
motion vectors are (linear; angular); udq's are (angular; linear)."""

import numpy as np
import pytest

import udq
from conftest import REFERENCE_FILES, ROBOTS, arms_for, random_states, reference

pin = pytest.importorskip("pinocchio")

SWAP = [3, 4, 5, 0, 1, 2]  # Pinocchio's motion order -> udq's


def pinocchio_chain(ref):
    model = pin.buildModelFromUrdf(str(ROBOTS / ref["urdf"]))
    locked = [model.getJointId(name) for name in ref["generator"]["locked_joints_at_zero"]]
    if locked:
        model = pin.buildReducedModel(model, locked, pin.neutral(model))
    assert list(model.names)[1:] == ref["joints"]
    return model, model.getFrameId(ref["base"]), model.getFrameId(ref["tip"])


def udq_pose_matrix(x):
    r, d = x[:4], x[4:]
    w, v = r[0], r[1:]
    skew = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    rot = np.eye(3) + 2 * w * skew + 2 * skew @ skew

    def qmul(p, q):
        return np.concatenate([[p[0] * q[0] - p[1:] @ q[1:]], p[0] * q[1:] + q[0] * p[1:] + np.cross(p[1:], q[1:])])

    p = 2 * qmul(d, r * np.array([1, -1, -1, -1]))[1:]
    return rot, p


@pytest.mark.parametrize("path", REFERENCE_FILES, ids=lambda p: p.stem)
def test_against_pinocchio(path):
    ref = reference(path)
    model, base, tip = pinocchio_chain(ref)
    data = model.createData()
    for label, arm in arms_for(ref):
        s = random_states(arm, 50, seed=11)
        batch_tau = arm.rnea(s["q"], s["qd"], s["qdd"])
        for k in range(50):
            q, qd, qdd, tau = (s[key][k] for key in ("q", "qd", "qdd", "tau"))
            np.testing.assert_allclose(arm.rnea(q, qd, qdd), pin.rnea(model, data, q, qd, qdd), atol=1e-9)
            np.testing.assert_allclose(batch_tau[k], pin.rnea(model, data, q, qd, qdd), atol=1e-9)
            m = pin.crba(model, data, q)
            m = np.triu(m) + np.triu(m, 1).T
            np.testing.assert_allclose(arm.mass_matrix(q), m, atol=1e-9)
            np.testing.assert_allclose(arm.aba(q, qd, tau), pin.aba(model, data, q, qd, tau), atol=1e-8)
            dq, dqd, _ = pin.computeRNEADerivatives(model, data, q, qd, qdd)
            udq_dq, udq_dqd = arm.rnea_derivatives(q, qd, qdd)
            np.testing.assert_allclose(udq_dq, dq, atol=1e-8)
            np.testing.assert_allclose(udq_dqd, dqd, atol=1e-8)
            aq, aqd, minv = pin.computeABADerivatives(model, data, q, qd, tau)
            minv = np.triu(minv) + np.triu(minv, 1).T
            got = arm.aba_derivatives(q, qd, tau)
            for a, b in zip(got, (aq, aqd, minv)):
                np.testing.assert_allclose(a, b, atol=1e-7)
            # the tip pose and the screw Jacobian, in the base link's frame
            pin.framesForwardKinematics(model, data, q)
            obase = data.oMf[base]
            btip = obase.inverse() * data.oMf[tip]
            rot, p = udq_pose_matrix(arm.fk(q))
            np.testing.assert_allclose(rot, btip.rotation, atol=1e-10)
            np.testing.assert_allclose(p, btip.translation, atol=1e-10)
            pin.computeJointJacobians(model, data, q)
            jw = pin.getFrameJacobian(model, data, tip, pin.ReferenceFrame.WORLD)
            jb = obase.inverse().action @ jw
            np.testing.assert_allclose(arm.jacobian(q), jb[SWAP], atol=1e-10)
            # the tip Jacobian, world-aligned at the tip, and its time variation
            pin.computeJointJacobiansTimeVariation(model, data, q, qd)
            pin.updateFramePlacements(model, data)
            rb = np.kron(np.eye(2), obase.rotation.T)
            jl = rb @ pin.getFrameJacobian(model, data, tip, pin.LOCAL_WORLD_ALIGNED)
            jld = rb @ pin.getFrameJacobianTimeVariation(model, data, tip, pin.LOCAL_WORLD_ALIGNED)
            np.testing.assert_allclose(arm.jacobian_tip(q), jl[SWAP], atol=1e-10)
            np.testing.assert_allclose(arm.jacobian_tip_dot(q, qd), jld[SWAP], atol=1e-9)


@pytest.mark.parametrize("path", REFERENCE_FILES, ids=lambda p: p.stem)
def test_gravity_setting_against_pinocchio(path):
    # a wall-mounted arm: gravity along the base's +y, set on both sides
    ref = reference(path)
    model, base, _ = pinocchio_chain(ref)
    g = np.array([0.0, 9.81, 0.0])
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    model.gravity.linear = data.oMf[base].rotation @ g
    data = model.createData()
    arm = udq.Chain.from_urdf(ROBOTS / ref["urdf"], ref["base"], ref["tip"], gravity=g)
    assert arm.gravity_vector == (0.0, 9.81, 0.0)
    upright = udq.Chain.from_urdf(ROBOTS / ref["urdf"], ref["base"], ref["tip"])
    assert upright.gravity_vector == (0.0, 0.0, -9.81)
    s = random_states(arm, 20, seed=5)
    for k in range(20):
        q, qd, qdd, tau = (s[key][k] for key in ("q", "qd", "qdd", "tau"))
        np.testing.assert_allclose(arm.rnea(q, qd, qdd), pin.rnea(model, data, q, qd, qdd), atol=1e-9)
        np.testing.assert_allclose(arm.gravity(q), pin.computeGeneralizedGravity(model, data, q), atol=1e-9)
        np.testing.assert_allclose(arm.aba(q, qd, tau), pin.aba(model, data, q, qd, tau), atol=1e-8)
        assert np.abs(upright.gravity(q) - arm.gravity(q)).max() > 1e-2
    # the setting survives a pickle round trip
    import pickle

    again = pickle.loads(pickle.dumps(arm))
    assert again.gravity_vector == arm.gravity_vector
    q = s["q"][0]
    np.testing.assert_array_equal(again.gravity(q), arm.gravity(q))
