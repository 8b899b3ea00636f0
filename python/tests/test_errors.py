"""Every error path: wrong shapes, non-finite inputs (single and in a batch), singular
arms, bad URDFs, unknown names; each a Python exception with udq's message, never a
crash of the interpreter."""

import numpy as np
import pytest

import udq
from conftest import ROBOTS, ROOT

MASSLESS = ROOT / "codegen" / "tests" / "data" / "massless_arm.urdf"


def test_wrong_shape_names_the_argument_and_the_shape(baxter):
    n = baxter.dof
    with pytest.raises(ValueError, match=r"rnea: qd has shape \(3,\), expected \(7,\) for one state or \(N, 7\)"):
        baxter.rnea(np.zeros(n), np.zeros(3), np.zeros(n))
    with pytest.raises(ValueError, match=r"qdd has shape \(4, 7\), expected \(5, 7\) like q"):
        baxter.rnea(np.zeros((5, n)), np.zeros((5, n)), np.zeros((4, n)))
    with pytest.raises(ValueError, match=r"qd has shape \(7,\), expected \(5, 7\) like q"):
        baxter.rnea(np.zeros((5, n)), np.zeros(n), np.zeros((5, n)))
    with pytest.raises(ValueError, match=r"q has shape \(2, 3, 7\)"):
        baxter.fk(np.zeros((2, 3, n)))
    with pytest.raises(ValueError, match=r"q has shape \(\)"):
        baxter.fk(np.float64(1.0))


def test_wrong_number_of_arguments_is_a_type_error(baxter):
    with pytest.raises(TypeError):
        baxter.rnea(np.zeros(7), np.zeros(7))
    with pytest.raises(TypeError, match=r"takes 3 array\(s\) \(q, qd, qdd\), got 2"):
        rnea = [f["name"] for f in udq.FUNCTIONS].index("rnea")
        baxter._arm.eval(rnea, (np.zeros(7), np.zeros(7)))
    with pytest.raises(ValueError, match="no function 99"):
        baxter._arm.eval(99, ())


def test_bad_threads(baxter):
    with pytest.raises(ValueError, match="threads must be >= 0"):
        baxter.fk(np.zeros((2, 7)), threads=-1)


def test_unconvertible_input(baxter):
    with pytest.raises((ValueError, TypeError)):
        baxter.fk(["a"] * 7)


@pytest.mark.parametrize("path", ["generated", "generic"])
def test_non_finite_input_names_the_input(path):
    arm = udq.Robot("baxter_right", path=path)
    qd = np.zeros(7)
    qd[3] = np.nan
    with pytest.raises(udq.NonFiniteError, match=r"rnea: qd\[3\] is not finite \(NaN\)") as e:
        arm.rnea(np.zeros(7), qd, np.zeros(7))
    assert isinstance(e.value, ValueError) and isinstance(e.value, udq.Error)
    q = np.zeros(7)
    q[0] = np.inf
    with pytest.raises(udq.NonFiniteError, match=r"q\[0\] is not finite \(inf\)"):
        arm.fk(q)


@pytest.mark.parametrize("path", ["generated", "generic"])
def test_a_batch_reports_failed_states_and_fills_the_rest(path):
    arm = udq.Robot("baxter_right", path=path)
    rng = np.random.default_rng(0)
    q, qd, tau = (rng.uniform(-1, 1, (21, 7)) for _ in range(3))
    want = arm.aba(q, qd, tau)
    q[5, 2] = np.nan
    tau[17, 0] = -np.inf
    with pytest.raises(udq.BatchError) as e:
        arm.aba(q, qd, tau, threads=2)
    err = e.value
    assert err.states == 21
    assert [s for s, _ in err.failed] == [5, 17]
    assert all(isinstance(x, udq.NonFiniteError) for _, x in err.failed)
    assert "state 5" in str(err.failed[0][1]) and "q[2]" in str(err.failed[0][1])
    assert "tau[0]" in str(err.failed[1][1])
    assert "2 of 21 states failed" in str(err)
    ok = [k for k in range(21) if k not in (5, 17)]
    np.testing.assert_array_equal(err.result[ok], want[ok])
    assert np.isnan(err.result[[5, 17]]).all()


def test_massless_arm_is_singular():
    arm = udq.Chain.from_urdf(MASSLESS, *massless_ends())
    q = np.zeros(arm.dof)
    arm.fk(q)  # kinematics works
    with pytest.raises(udq.SingularError, match="no mass or inertia") as e:
        arm.aba(q, q, q)
    assert isinstance(e.value, ArithmeticError)
    with pytest.raises(udq.SingularError):
        arm.mass_matrix_inverse(np.zeros((4, arm.dof)))


def massless_ends():
    import xml.etree.ElementTree as ET

    root = ET.parse(MASSLESS).getroot()
    links = [l.get("name") for l in root.findall("link")]
    children = {j.find("child").get("link") for j in root.findall("joint")}
    parents = {j.find("parent").get("link") for j in root.findall("joint")}
    base = next(l for l in links if l not in children)
    tip = next(l for l in links if l not in parents)
    return base, tip


def test_bad_urdf_is_a_model_error_with_the_reader_error():
    with pytest.raises(udq.ModelError) as e:
        udq.Chain.from_urdf_string("<robot name='x'><link", "a", "b")
    assert e.value.kind == "Parse"
    text = (ROBOTS / "ur5.urdf").read_text()
    with pytest.raises(udq.ModelError, match="the tip link 'tool_0' is not defined in the URDF \\(did you mean 'tool0'\\? its") as e:
        udq.Chain.from_urdf_string(text, "base_link", "tool_0")
    assert e.value.kind == "UnknownLink"
    with pytest.raises(udq.ModelError, match=r"ur5\.urdf: .*'nowhere'") as e:
        udq.Chain.from_urdf(ROBOTS / "ur5.urdf", "nowhere", "tool0")
    with pytest.raises(udq.ModelError, match="cannot read URDF file") as e:
        udq.Chain.from_urdf(ROBOTS / "missing.urdf", "a", "b")
    assert e.value.kind == "Io"
    with pytest.raises(TypeError):
        udq.Chain()
    # a gravity that is not three finite numbers
    with pytest.raises(ValueError, match="three numbers"):
        udq.Chain.from_urdf_string(text, "base_link", "tool0", gravity=[0, 9.81])
    with pytest.raises(udq.ModelError, match="non-finite number in gravity") as e:
        udq.Chain.from_urdf_string(text, "base_link", "tool0", gravity=[0, float("nan"), -9.81])
    assert e.value.kind == "NonFinite"


def test_unknown_robot_lists_the_known_ones():
    with pytest.raises(udq.UnknownRobotError, match="no generated code for robot 'baxter'") as e:
        udq.Robot("baxter")
    assert "baxter_right" in e.value.known
    assert isinstance(e.value, LookupError)
    with pytest.raises(ValueError, match="path must be"):
        udq.Robot("baxter_right", path="fast")
