"""Helpers and fixtures shared by the tests.

The test tree mirrors the package (tests/control/ for formation_ctrl/control/, ...). Shared
here: the repository's paths, :func:`fd5` (the one finite-difference check of the
analytic derivatives), :func:`run_text` (a scenario text run to a recording and read
back), :func:`locality_scenario`, :func:`fig4_ideal_variant` and :func:`gentle_fig4_ideal`
(Section V on the ideal plant, changed), the command-line helpers and the tmpfs fixture. Shared
data live beside this file: ``control_snapshots.py`` (random states of the law),
``control_reference_impl.py`` (the independent plain-loop law), ``synthetic_run.py`` (a
recording whose numbers are known in closed form), ``bad_scenarios.py`` and
``plugin_scenarios.py``.

Marker ``slow``: the long closed-loop runs (minutes on two cores). The README's test
command runs them; ``pytest -m "not slow"`` is the quick loop while editing.

Hypothesis runs without its per-example deadline: a deadline is a wall-clock assertion,
which fails on a shared machine and on an example that first compiles a numba function.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import textwrap
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from hypothesis import settings

settings.register_profile("formation_ctrl", deadline=None)
settings.load_profile("formation_ctrl")

SMOKE = Path(__file__).resolve().parents[1] / "scenarios" / "smoke.yaml"


@pytest.fixture(scope="session", autouse=True)
def compiled_cache(tmp_path_factory) -> None:
    """numba's on-disk cache holds the law and the compiled tick before any test runs (a
    short smoke run compiles them on a fresh clone, as a user's first run does), so that no
    test's output depends on whether an earlier test happened to compile them (the first
    run prints "compiling the control law ..." on stderr)."""
    from formation_ctrl.cli import main

    out = tmp_path_factory.mktemp("compiled_cache") / "warm.rrd"
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        assert main(["run", str(SMOKE), "-o", str(out), "--horizon", "0.1"]) == 0


@pytest.fixture(scope="session")
def smoke_recordings(tmp_path_factory) -> tuple[Path, Path]:
    """Two short recordings of scenarios/smoke.yaml written by ``formation-ctrl run``:
    0.3 s and 0.6 s of simulated time (so their metrics differ)."""
    from formation_ctrl.cli import main

    folder = tmp_path_factory.mktemp("smoke_recordings")
    paths = (folder / "short.rrd", folder / "long.rrd")
    for path, horizon in zip(paths, ("0.3", "0.6"), strict=True):
        with contextlib.redirect_stdout(io.StringIO()):  # not into a test's capsys
            assert main(["run", str(SMOKE), "-o", str(path), "--horizon", horizon]) == 0
    return paths


ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
EXE = [sys.executable, "-m", "formation_ctrl.cli"]


@contextlib.contextmanager
def _mounted(tmp_path: Path, options: str) -> Iterator[Path]:
    """A fresh tmpfs at a folder of ``tmp_path`` mounted with ``options``; the test is
    skipped where mounting is not allowed (not root, no tmpfs, a container without
    CAP_SYS_ADMIN)."""
    where = tmp_path / f"mnt_{uuid.uuid4().hex[:8]}"
    where.mkdir()
    mount = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)], capture_output=True, text=True
    )
    if mount.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({mount.stderr.strip() or 'mount failed'})")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], capture_output=True)


@pytest.fixture
def small_tmpfs(tmp_path: Path) -> Iterator[Callable[[str], contextlib.AbstractContextManager]]:
    """``small_tmpfs("size=64k")`` / ``small_tmpfs("ro,size=64k")``: a context manager
    giving a mounted tmpfs (a full disk, a read-only folder), or skipping the test."""
    yield lambda options: _mounted(tmp_path, options)


PROGRESS = (
    "formation-ctrl: simulated ",
    "formation-ctrl: compiling the control law",
    "formation-ctrl: compiled: ",
)
"""How the lines of a run's progress report on stderr begin (formation_ctrl.progress)."""


def one_line_error(code: int, err: str, expected_code: int = 2) -> str:
    """The single stderr line of a refused command, or of a run that went wrong after its
    progress report (asserted: exit code, one line besides the progress lines, no
    traceback)."""
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith(PROGRESS)]
    assert code == expected_code, err
    assert "Traceback" not in err and len(lines) == 1, err
    assert lines[0].startswith("formation-ctrl: "), lines[0]
    return lines[0]


def run_cli(argv: list[str], capsys: pytest.CaptureFixture) -> tuple[int, str, str]:
    """``formation-ctrl ARGV`` in this process: (exit code, stdout, stderr)."""
    from formation_ctrl.cli import main

    code = main([os.fspath(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def short_scenario(folder: Path, horizon: float = 0.2, **replace: str) -> Path:
    """scenarios/smoke.yaml with ``horizon`` and the model by absolute path, written to
    ``folder``; ``replace`` maps text to put in place of other text."""
    text = (SCENARIOS / "smoke.yaml").read_text()
    text = text.replace("horizon: 3.0 ", f"horizon: {horizon} ")
    text = text.replace(
        "model: diffdrive/diffdrive.xml",
        f"model: {ROOT / 'models' / 'diffdrive' / 'diffdrive.xml'}",
    )
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    path = folder / "short.yaml"
    path.write_text(text)
    return path


FIG4_IDEAL = SCENARIOS / "paper_fig4_ideal.yaml"


def fig4_ideal_variant(horizon: float, **changes):
    """scenarios/paper_fig4_ideal.yaml with top-level ``changes`` (``team`` merged key by
    key) and ``horizon`` [s], resolved."""
    import yaml

    from formation_ctrl.scenario import load_scenario_text

    spec = yaml.safe_load(FIG4_IDEAL.read_text())
    spec["team"].update(changes.pop("team", {}))
    spec.update(changes, horizon=horizon)
    return load_scenario_text(yaml.safe_dump(spec), str(FIG4_IDEAL), FIG4_IDEAL.parent).resolve()


def gentle_fig4_ideal(adapt: bool):
    """Section V's team started 0.3 m off its formation slots, heading phi_od + 0.2, at the
    reference's speed u_od on both wheels, theta_hat = Theta; 2 s, recorded at 200 Hz."""
    from formation_ctrl.scenario import load_scenario

    sc = load_scenario(FIG4_IDEAL).resolve()
    ref = sc.reference.sample(0.0)
    q0 = ref.q_od + sc.offsets + 0.3
    wheel = float(ref.u_od / sc.params[0].r)  # v = u_od, w = 0 (eq. 4)
    team = {
        "positions": q0.tolist(),
        "headings": {"mode": "explicit", "values": [float(ref.phi_od + 0.2)] * sc.n},
        "omega0": [wheel, wheel],
        "theta_hat0": {"fraction": 1.0},
    }
    return fig4_ideal_variant(
        2.0, team=team, adaptation={"enabled": adapt}, record={"rate": 200.0, "trail_length": 20.0}
    )


def fd5(f: Callable, x, e: float):
    """Five-point central difference of ``f`` at ``x`` with step ``e`` (error O(e^4)):
    the numerical derivative every analytic rate of the law is checked against."""
    return (f(x - 2 * e) - 8 * f(x - e) + 8 * f(x + e) - f(x + 2 * e)) / (12 * e)


def run_text(
    text: str,
    tmp_path: Path,
    name: str = "run",
    *,
    base: Path = SCENARIOS,
    seed: int | None = None,
    horizon: float | None = None,
    completed: bool = False,
    **kwargs,
):
    """Run scenario ``text`` (its relative paths taken from ``base``) to
    ``tmp_path/NAME.rrd``, with ``tmp_path`` as the working folder (MuJoCo writes
    MUJOCO_LOG.TXT there on a warning); ``kwargs`` go to ``run_scenario``. Returns
    (outcome, recording). Asserted: no temporary recording is left behind, and with
    ``completed`` that the run completed."""
    from formation_ctrl.recording.reader import read_recording
    from formation_ctrl.runner import run_scenario
    from formation_ctrl.scenario import load_scenario_text

    sc = load_scenario_text(text, f"{name}.yaml", base).resolve(seed=seed, horizon=horizon)
    out = tmp_path / f"{name}.rrd"
    with contextlib.chdir(tmp_path):
        outcome = run_scenario(sc, out, **kwargs)
    assert not list(tmp_path.glob(".*.partial")), "the temporary recording was left behind"
    if completed:
        assert outcome.status == "completed", outcome.reason
    return outcome, read_recording(out)


def locality_scenario(
    positions: list[list[float]], *, plant: str = "ideal", horizon: float = 0.4, extra: str = ""
) -> str:
    """Robots 0 and 1 hear each other; the others are far from everybody. Each robot's
    desired place at t0 is near its start: the law's Omega-weighted heading term grows with
    the position error (eq. 38), and tens of metres of error ask for spins no sampled
    controller follows."""
    n = len(positions)
    offsets = [[0.0, 0.0], [0.0, 6.0], *positions[2:]][:n]
    return (
        textwrap.dedent(f"""\
        name: locality
        horizon: {horizon}
        team:
          count: {n}
          model: diffdrive/diffdrive.xml
          R_lo: 1.8
          R_hi: 5.0
          positions: {positions}
          headings: {{mode: explicit, values: {[0.05 * i for i in range(n)]}}}
          omega0: [6.6, 6.7]
          theta_hat0: {{fraction: 0.5}}
        formation:
          offsets: {offsets}
        reference: {{kind: line, start: [0.0, 0.0], heading: 0.0, speed: 1.0}}
        gains: {{k0: 0.1, k: 2.0, L: 4.0, Gamma: 0.2}}
        plant:
          kind: {plant}
          ideal: {{mode: sampled, substep: 0.001}}
        control_dt: 0.002
        torque_limit: null
        record: {{rate: 500.0}}
        """)
        + extra
    )


def load_robot_model(path: str | Path, **import_options):
    """The robot's MjSpec (``models.loader.read_robot_spec``) and the parameters of
    [Do2008] read back from the compiled spec by ``models.mjcf_xml.params_from_model``
    (for a URDF they equal the importer's derivation, which the built MJCF encodes)."""
    from formation_ctrl.models.loader import compile_robot, read_robot_spec
    from formation_ctrl.models.mjcf_xml import params_from_model

    spec = read_robot_spec(path, **import_options)
    name = f"'{Path(path).name}'"
    return spec, params_from_model(compile_robot(spec, name), source=name)
