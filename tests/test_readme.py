"""The README's Python example runs as written (it documents team_control's API)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_runs_and_gives_the_documented_shapes() -> None:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert blocks, "README has no python example"
    namespace: dict = {}
    exec(compile(blocks[0], str(README), "exec"), namespace)
    out, n = namespace["out"], namespace["n"]
    assert out.tau.shape == (n, 2) and np.all(np.isfinite(out.tau))
    assert out.theta_hat_dot.shape == (n, 8) and out.Omega.shape == (n, 2)
    for name in ("alpha_phi", "alpha_v", "alpha_w", "alpha_v_dot", "alpha_w_dot", "phi_ie"):
        assert getattr(out, name).shape == (n,)


def test_readme_commands_match_ci() -> None:
    """.ci/run runs exactly the README's test command."""
    text = README.read_text(encoding="utf-8")
    ci = (README.parent / ".ci" / "run").read_text(encoding="utf-8")
    lines = text.splitlines()
    test_cmd = next(line for line in lines if "pytest" in line and "pip install" in line)
    assert test_cmd.strip() in ci
