"""The README's Python example runs as written (and says what it claims)."""

import re

import numpy as np

from conftest import ROOT


def test_readme_python_example_runs():
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "the README has a Python example"
    scope = {}
    exec(compile(blocks[0], "README.md", "exec"), scope)  # noqa: S102 - the README's own code
    assert scope["tau"].shape == (7,) and scope["J"].shape == (6, 7) and scope["M"].shape == (7, 7)
    assert scope["taus"].shape == (10_000, 7)
    np.testing.assert_allclose(scope["taus"][0], scope["arm"].gravity(scope["Q"][0]), atol=1e-10)
    assert scope["torques"].shape == (7,) and np.isfinite(scope["torques"]).all()
