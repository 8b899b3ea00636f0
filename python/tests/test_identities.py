"""Identities the functions must satisfy whatever the reference: M qdd + h = RNEA,
ABA inverts RNEA, M^-1 M = I, the Jacobian maps qd to the tip twist (finite differences
of fk), and the derivatives are those of rnea / aba (central differences)."""

import numpy as np
import pytest

import udq
from conftest import random_states


def qmul(p, q):
    """Quaternion product, [w, x, y, z]."""
    w1, v1, w2, v2 = p[0], p[1:], q[0], q[1:]
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


CONJ = np.array([1.0, -1, -1, -1])


def angular_velocity(r0, r1, dt):
    """w from two rotation quaternions dt apart: the vector part of 2 (dr/dt) r*."""
    return 2 * qmul((r1 - r0) / dt, r0 * CONJ)[1:]


def position(x):
    """The translation of a unit dual quaternion [r, d]: the vector part of 2 d r*."""
    return 2 * qmul(x[4:], x[:4] * CONJ)[1:]


@pytest.mark.parametrize("path", ["generated", "generic"])
def test_dynamics_identities(path):
    arm = udq.Robot("baxter_right", path=path)
    s = random_states(arm, 16, seed=3)
    for q, qd, qdd, tau in zip(s["q"], s["qd"], s["qdd"], s["tau"]):
        m = arm.mass_matrix(q)
        h = arm.nonlinear(q, qd)
        np.testing.assert_allclose(m @ qdd + h, arm.rnea(q, qd, qdd), atol=1e-10)
        np.testing.assert_allclose(arm.gravity(q), arm.nonlinear(q, np.zeros_like(q)), atol=1e-12)
        qdd_f = arm.aba(q, qd, tau)
        np.testing.assert_allclose(arm.rnea(q, qd, qdd_f), tau, atol=1e-9)
        np.testing.assert_allclose(arm.mass_matrix_inverse(q) @ m, np.eye(arm.dof), atol=1e-9)
        np.testing.assert_allclose(m, m.T, atol=1e-12)


@pytest.mark.parametrize("path", ["generated", "generic"])
def test_derivatives_against_central_differences(path):
    arm = udq.Robot("baxter_right", path=path)
    s = random_states(arm, 3, seed=4)
    h = 1e-6
    for q, qd, qdd, tau in zip(s["q"], s["qd"], s["qdd"], s["tau"]):
        dq, dqd = arm.rnea_derivatives(q, qd, qdd)
        aq, aqd, minv = arm.aba_derivatives(q, qd, tau)
        for j in range(arm.dof):
            e = np.zeros(arm.dof)
            e[j] = h
            fd = (arm.rnea(q + e, qd, qdd) - arm.rnea(q - e, qd, qdd)) / (2 * h)
            np.testing.assert_allclose(dq[:, j], fd, atol=1e-6)
            fd = (arm.rnea(q, qd + e, qdd) - arm.rnea(q, qd - e, qdd)) / (2 * h)
            np.testing.assert_allclose(dqd[:, j], fd, atol=1e-6)
            fd = (arm.aba(q + e, qd, tau) - arm.aba(q - e, qd, tau)) / (2 * h)
            np.testing.assert_allclose(aq[:, j], fd, atol=1e-5)
            fd = (arm.aba(q, qd + e, tau) - arm.aba(q, qd - e, tau)) / (2 * h)
            np.testing.assert_allclose(aqd[:, j], fd, atol=1e-5)
        np.testing.assert_allclose(minv, arm.mass_matrix_inverse(q), atol=1e-10)


def test_jacobian_columns_are_the_tip_twists_of_each_joint(baxter):
    # finite differences of fk along joint j give the j-th column's angular rows, and the
    # linear rows v0 = p_dot - w x p (velocity of the body point at the base origin)
    s = random_states(baxter, 3, seed=5)
    h = 1e-6
    for q in s["q"]:
        jac = baxter.jacobian(q)
        assert jac.shape == (6, baxter.dof)
        for j in range(baxter.dof):
            e = np.zeros(baxter.dof)
            e[j] = h
            x0, x1 = baxter.fk(q - e), baxter.fk(q + e)
            if x0 @ x1 < 0:
                x1 = -x1
            xm = baxter.fk(q)
            if xm @ x1 < 0:
                xm = -xm
            w = angular_velocity(x0[:4], x1[:4], 2 * h)
            np.testing.assert_allclose(jac[:3, j], w, atol=1e-6)
            pdot = (position(x1) - position(x0)) / (2 * h)
            v0 = pdot - np.cross(jac[:3, j], position(xm))
            np.testing.assert_allclose(jac[3:, j], v0, atol=1e-6)
