"""formation_ctrl.progress: off a terminal one line per 10 % of the horizon, the last at the
horizon; the time left from the rate after the first simulated second (none before);
on a terminal the bar ends at the horizon; the first compilation is announced and timed."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from formation_ctrl.cli import main
from formation_ctrl.progress import RunProgress, eta_s

SMOKE = str(Path(__file__).resolve().parents[1] / "scenarios" / "smoke.yaml")


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def _run(
    progress: RunProgress,
    clock: Clock,
    horizon: float,
    dt: float,
    wall_per_s: float,
    start_s: float = 0.0,
) -> None:
    """Ticks of ``dt`` up to ``horizon``; ``start_s`` of wall time in the first tick."""
    clock.now += start_s
    for k in range(1, round(horizon / dt) + 1):
        clock.now += wall_per_s * dt
        progress.update(k * dt)


def test_a_line_every_tenth_and_the_time_left_after_the_first_second() -> None:
    out, clock = io.StringIO(), Clock()
    progress = RunProgress(60.0, stream=out, tty=False, clock=clock)
    _run(progress, clock, 60.0, 0.002, wall_per_s=2.0, start_s=30.0)  # compiling: 30 s
    progress.finish(60.0)
    lines = out.getvalue().splitlines()
    assert [line.split(" (")[0] for line in lines] == [
        f"formation-ctrl: simulated {6.0 * k:.1f}/60.0 s" for k in range(1, 11)
    ]
    # 2 s of wall time per simulated second, whatever the first second cost: at 6 s, 108 s
    assert lines[0].endswith("( 10 %), elapsed 0:42, left 1:48")
    assert lines[-1].endswith("(100 %), elapsed 2:30, left 0:00")


def test_no_estimate_before_the_first_second_and_nothing_more_for_an_early_end() -> None:
    out, clock = io.StringIO(), Clock()
    progress = RunProgress(3.0, stream=out, tty=False, clock=clock)
    _run(progress, clock, 0.35, 0.01, wall_per_s=1.0)
    progress.finish(0.35)  # stopped: the command's "run stopped: …" line says where
    lines = out.getvalue().splitlines()
    assert lines == ["formation-ctrl: simulated 0.3/3.0 s ( 10 %), elapsed 0:00, left ?"]


def test_the_bar_ends_at_the_horizon() -> None:
    out, clock = io.StringIO(), Clock()
    progress = RunProgress(60.0, stream=out, tty=True, clock=clock)
    _run(progress, clock, 59.5, 0.5, wall_per_s=0.1)
    progress.finish(60.0)
    last = out.getvalue().rstrip("\n").split("\r")[-1]
    assert last.startswith("[" + "#" * 24 + "] simulated 60.0/60.0 s (100 %)")


def test_compilation_is_announced_and_timed() -> None:
    out, clock = io.StringIO(), Clock()
    progress = RunProgress(1.0, stream=out, tty=False, clock=clock, compiling=True)
    assert "compiling the control law with numba" in out.getvalue()
    clock.now += 27.25
    progress.update(0.01)
    assert "compiled: the first control tick came after 27.2 s" in out.getvalue()


def test_eta() -> None:
    assert eta_s(2.0, 10.0, 50.0, None, None) is None
    assert eta_s(3.0, 10.0, 50.0, 1.0, 40.0) == pytest.approx(35.0)


def test_run_off_a_terminal_prints_ten_lines_to_stderr(tmp_path: Path, capsys) -> None:
    assert main(["run", SMOKE, "-o", str(tmp_path / "r.rrd"), "--horizon", "0.5"]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if "simulated" in line]
    assert len(err) == 10 and err[-1].startswith("formation-ctrl: simulated 0.5/0.5 s (100 %)")
