"""The controllers from Python: the same torques as udq's Rust controller on the same
states (python/tests/data/controller_ticks.json, which tests/python_ticks.rs recomputes
with the Rust controller), 1e-12 relative to each vector's size; the desired motion from ScrewTrajectory; the tick's
report; errors; pickling by settings."""

import json
import pickle
from pathlib import Path

import numpy as np
import pytest

import udq

TICKS = json.loads((Path(__file__).parent / "data" / "controller_ticks.json").read_text())


def trajectory():
    t = TICKS["trajectory"]
    return udq.ScrewTrajectory(t["point"], t["direction"], t["start"], t["angle"], t["duration"])


def test_ticks_equal_the_rust_controller():
    traj = trajectory()
    controllers = {}
    for k, case in enumerate(TICKS["cases"]):
        key = (case["path"], case["name"], case["gravity_compensated"])
        if key not in controllers:
            arm = udq.Robot("baxter_right", path=case["path"])
            controllers[key] = udq.ResolvedAcceleration(
                arm, gravity_compensated=case["gravity_compensated"], **case["settings"]
            )
        out = controllers[key].tick(case["q"], case["qd"], traj.sample(case["t"]), full=True)
        for name in ("tau", "tau_unclipped", "qdd"):
            want = np.array(case[name])
            err = np.abs(out[name] - want).max()
            assert err <= 1e-12 * max(1.0, np.abs(want).max()), (k, name, err)
        assert out["bound"]["at_bound"] == case["at_bound"], k
    assert len(controllers) == 16
    # the bounded cases do act: their torques differ from the clipped ones
    bounded = [c for c in TICKS["cases"] if c["settings"].get("torque_bound") == "bounded"]
    assert sum(c["at_bound"] for c in bounded) >= len(bounded) // 2


def test_bounded_law_from_python():
    arm = udq.Robot("baxter_right")
    case = TICKS["cases"][0]
    des = trajectory().sample(case["t"])
    # the plant compensates gravity: 0.1 x the limits can hold the arm, not follow the command
    clip = udq.ResolvedAcceleration(arm, effort_scale=0.1, gravity_compensated=True)
    bounded = udq.ResolvedAcceleration(
        arm, torque_bound="bounded", effort_scale=0.1, gravity_compensated=True
    )
    a = clip.tick(case["q"], case["qd"], des, full=True)
    b = bounded.tick(case["q"], case["qd"], des, full=True)
    effort = 0.1 * arm.limits["effort"]
    assert np.all(np.abs(b["tau"]) <= effort)
    assert a["clipped"] > 0 and b["clipped"] == 0
    assert 0.0 <= b["bound"]["scale"] < 1.0 and b["bound"]["keep"] == "nearest"
    # tau = M qdd + h: RNEA at the bounded law's joint accelerations
    g = arm.gravity(case["q"])
    np.testing.assert_allclose(b["tau"], arm.rnea(case["q"], case["qd"], b["qdd"]) - g, atol=1e-9)
    # the realised task acceleration J qdd + J_dot qd is the command scaled: the direction kept
    realised = arm.jacobian(case["q"]) @ b["qdd"] + arm.jdot_qd(case["q"], case["qd"])
    np.testing.assert_allclose(realised, b["bound"]["scale"] * b["accel"], atol=1e-9 * np.abs(b["accel"]).max())
    # settings round-trip and errors
    assert bounded.settings["torque_bound"] == "bounded"
    again = pickle.loads(pickle.dumps(bounded))
    assert {k: v for k, v in again.settings.items() if k != "arm"} == {
        k: v for k, v in bounded.settings.items() if k != "arm"
    }
    np.testing.assert_array_equal(again.tick(case["q"], case["qd"], des), b["tau"])
    with pytest.raises(ValueError, match="torque_bound must be"):
        udq.ResolvedAcceleration(arm, torque_bound="soft")
    with pytest.raises(ValueError, match="keep must be"):
        udq.ResolvedAcceleration(arm, torque_bound="bounded", keep="most")
    with pytest.raises(ValueError, match="effort_scale = 0 must be positive"):
        udq.ResolvedAcceleration(arm, effort_scale=0)
    with pytest.raises(ValueError, match="limit_bounds act in the bounded law"):
        udq.ResolvedAcceleration(arm, limit_bounds=(0.005, 20.0))


def test_tick_report_is_consistent():
    arm = udq.Robot("baxter_right")
    ctl = udq.ResolvedAcceleration(arm, law="coupled", kp=190, kv=6)
    case = TICKS["cases"][0]
    des = trajectory().sample(case["t"])
    out = ctl.tick(case["q"], case["qd"], des, full=True)
    np.testing.assert_array_equal(out["tau"], ctl.tick(case["q"], case["qd"], des))
    # the measured task state is the arm's own kinematics
    np.testing.assert_allclose(out["pose"], arm.fk(case["q"]), atol=1e-15)
    np.testing.assert_allclose(out["twist"], arm.jacobian(case["q"]) @ case["qd"], atol=1e-12)
    # tau is RNEA at the commanded accelerations, clipped to the effort limits
    np.testing.assert_allclose(out["tau_unclipped"], arm.rnea(case["q"], case["qd"], out["qdd"]), atol=1e-9)
    effort = arm.limits["effort"]
    np.testing.assert_array_equal(out["tau"], np.clip(out["tau_unclipped"], -effort, effort))
    assert out["clipped"] == int((np.abs(out["tau_unclipped"]) > effort).sum())
    assert out["position_error"] >= 0 and out["orientation_error"] >= 0


def test_the_default_rest_posture_is_the_middle_of_the_ranges():
    arm = udq.Robot("baxter_right")
    lim = arm.limits
    case = TICKS["cases"][0]
    des = trajectory().sample(case["t"])
    default = udq.ResolvedAcceleration(arm).tick(case["q"], case["qd"], des)
    explicit = udq.ResolvedAcceleration(
        arm, redundancy={"rest": 0.5 * (lim["lower"] + lim["upper"])}
    ).tick(case["q"], case["qd"], des)
    np.testing.assert_array_equal(default, explicit)


def test_trajectory_is_the_cubic_turn():
    traj = trajectory()
    t = TICKS["trajectory"]
    start = traj.sample(0.0)
    np.testing.assert_allclose(start.pose, t["start"], atol=1e-15)
    np.testing.assert_array_equal(start.twist, np.zeros(6))
    mid = traj.sample(t["duration"] / 2)
    # at s = 1/2 the rate is the cubic's peak, 1.5 angle / T, about the line (0, 0, 1)
    np.testing.assert_allclose(mid.twist[:3], [0, 0, 1.5 * t["angle"] / t["duration"]], atol=1e-15)
    end = traj.sample(t["duration"] + 5)
    np.testing.assert_allclose(end.twist, np.zeros(6), atol=1e-15)


def test_errors():
    arm = udq.Robot("baxter_right")
    with pytest.raises(ValueError, match='law must be "coupled" or "decoupled"'):
        udq.ResolvedAcceleration(arm, law="pid")
    with pytest.raises(ValueError, match="kp_orient and kv_orient are for"):
        udq.ResolvedAcceleration(arm, law="coupled", kp_orient=3)
    with pytest.raises(ValueError, match=r'unknown redundancy setting "nul_kp" \(known: rest,'):
        udq.ResolvedAcceleration(arm, redundancy={"nul_kp": 1})
    with pytest.raises(ValueError, match="rest posture has 3 entries for 7 joints"):
        udq.ResolvedAcceleration(arm, redundancy={"rest": [0, 0, 0]})
    ctl = udq.ResolvedAcceleration(arm)
    des = trajectory().sample(1.0)
    with pytest.raises(ValueError, match="6 positions and 7 velocities"):
        ctl.tick(np.zeros(6), np.zeros(7), des)
    q = np.zeros(7)
    q[2] = np.nan
    with pytest.raises(udq.NonFiniteError):
        ctl.tick(q, np.zeros(7), des)
    with pytest.raises(ValueError, match="not a unit dual quaternion"):
        ctl.tick(np.zeros(7), np.zeros(7), udq.at_rest(np.arange(8.0)))
    with pytest.raises(ValueError, match="zero direction"):
        udq.ScrewTrajectory([0, 0, 0], [0, 0, 0], des.pose, 1.0, 1.0)
    with pytest.raises(udq.NonFiniteError):
        trajectory().sample(float("nan"))


def test_controller_and_trajectory_pickle():
    arm = udq.Chain.from_urdf(Path(__file__).resolve().parents[2] / "robots" / "baxter.urdf", "base", "right_hand_link")
    ctl = udq.ResolvedAcceleration(arm, law="decoupled", kp=270, kv=7.5, kp_orient=540)
    traj = trajectory()
    ctl2, traj2 = pickle.loads(pickle.dumps((ctl, traj)))
    assert ctl2.settings["kp_orient"] == 540.0
    case = TICKS["cases"][1]
    a = ctl.tick(case["q"], case["qd"], traj.sample(case["t"]))
    b = ctl2.tick(case["q"], case["qd"], traj2.sample(case["t"]))
    assert a.tobytes() == b.tobytes()


def test_lookahead_evaluates_the_torque_at_the_predicted_state():
    arm = udq.Robot("baxter_right")
    h = 0.0025
    ctl = udq.ResolvedAcceleration(arm, lookahead=h)
    case = TICKS["cases"][0]
    q, qd = np.array(case["q"]), np.array(case["qd"])
    out = ctl.tick(q, qd, trajectory().sample(case["t"]), full=True)
    qdd = out["qdd"]
    want = arm.rnea(q + qd * h + 0.5 * qdd * h * h, qd + qdd * h, qdd)
    np.testing.assert_allclose(out["tau_unclipped"], want, atol=1e-9)
    with pytest.raises(ValueError, match="lookahead = -1 must be non-negative"):
        udq.ResolvedAcceleration(arm, lookahead=-1)
