"""udq.track runs an experiment file as `udq track` does: the same columns and the same
Table-1 statistics as the command line's JSON on the paper's experiment (ideal plant, so
that the run is short and every number deterministic)."""

import json
import subprocess

import pytest

import udq
from conftest import ROOT

PAPER = ROOT / "experiments" / "baxter_paper.toml"
CLI = ROOT / "target" / "debug" / "udq"  # built by `cargo test --workspace` (./test.sh)
STATS = ("rmse_orient_rad", "std_orient_rad", "rmse_pos_m", "std_pos_m", "max_orient_rad",
         "max_pos_m", "rms_torque_nm", "clipped_fraction")


@pytest.fixture(scope="module")
def table():
    return udq.track(PAPER, ideal=True)


def test_track_returns_the_table(table):
    assert table["robot"] == "baxter_right" and table["ideal_plant"]
    keys = [c["key"] for c in table["columns"]]
    assert keys[:3] == ["coupled", "decoupled_same", "decoupled_opt"]
    coupled = table["columns"][0]
    assert (coupled["law"], coupled["kp"], coupled["kv"]) == ("coupled", 190.0, 6.0)
    # the ideal plant from the experiment's start (0.2 m off the path): tracked closely
    # after the transient, with errors that are not zero
    s = coupled["summary"]
    assert 0 < s["rmse_pos_m"] < 1e-3 and 0 < s["rmse_orient_rad"] < 1e-2


@pytest.mark.skipif(not CLI.exists(), reason="the udq binary is built by cargo test (./test.sh)")
def test_track_equals_the_command_line(table, tmp_path):
    out = tmp_path / "table.json"
    subprocess.run(
        [str(CLI), "track", "--config", str(PAPER), "--ideal", "--no-plots",
         "--out", str(tmp_path), "--json", str(out)],
        check=True, cwd=ROOT, capture_output=True,
    )
    cli = json.loads(out.read_text())
    assert sorted(cli) == sorted(c["key"] for c in table["columns"])
    for c in table["columns"]:
        for stat in STATS:
            assert c["summary"][stat] == pytest.approx(cli[c["key"]][stat], rel=1e-12, abs=1e-15), (c["key"], stat)


def test_track_errors(tmp_path):
    with pytest.raises(udq.Error, match="cannot read"):
        udq.track(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("control_rate = 'fast'\n")
    with pytest.raises(udq.Error, match="bad.toml"):
        udq.track(bad)
    with pytest.raises(udq.Error, match="written for robot 'baxter_right', not 'panda'"):
        udq.track(PAPER, robot="panda")
    with pytest.raises(ValueError, match="dynamics must be"):
        udq.track(PAPER, dynamics="fast")
