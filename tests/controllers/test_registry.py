"""The controller registry: built-ins, entry points, ``kind: python`` from a file or a
module; every bad entry is one line naming the scenario file and ``controller.entry``,
exit 2, nothing written; ``formation-ctrl controllers`` lists every kind."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from plugin_scenarios import CONTROLLER, scenario, write

from formation_ctrl.cli import main
from formation_ctrl.controllers.do2008 import Do2008
from formation_ctrl.controllers.registry import BUILTINS, ControllerRef, kinds, load_class
from formation_ctrl.errors import ConfigError
from formation_ctrl.scenario import load_scenario


def test_builtins_and_python_are_listed_one_line_each(capsys):
    assert main(["controllers"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert {line.split()[0] for line in lines} >= {"do2008", "consensus", "python"}
    assert len(lines) == len(kinds())
    assert next(line for line in lines if line.startswith("do2008")).count("Do2008") >= 1


def test_builtins_resolve_lazily():
    assert ControllerRef("do2008").load() is Do2008
    assert set(BUILTINS) == {"do2008", "consensus"}
    with pytest.raises(ConfigError, match=r"unknown controller kind 'nope'; valid kinds: .*do2008"):
        ControllerRef("nope").load()


def _flow(kind: str = "python", entry: str | None = None, params: str = "{}") -> str:
    return (
        f"{{kind: {kind}, entry: '{entry}', params: {params}}}"
        if entry
        else f"{{kind: {kind}, params: {params}}}"
    )


BAD = {
    "no such file": (_flow(entry="ctl/missing.py:Follow"), "no such file"),
    "no class": (_flow(entry="ctl/follow.py:Nope"), "has no Nope"),
    "not a controller": (_flow(entry="ctl/follow.py:NotAController"), "not a subclass"),
    "import error inside": (_flow(entry="ctl/broken.py:Follow"), "raised ZeroDivisionError"),
    "no such module": (_flow(entry="no_such_module_x:Follow"), "cannot import"),
    "no colon": (_flow(entry="ctl/follow.py"), "expected 'path/to/file.py:Class'"),
    "params refused": (
        _flow(entry="ctl/follow.py:Follow", params="{gian: 1}"),
        r"controller\.params: Follow refused them: unknown params \['gian'\]",
    ),
    "unknown kind": (_flow(kind="nope"), r"controller\.kind: unknown controller kind 'nope'"),
    "python without entry": (_flow(), r"controller\.entry: kind python needs an entry"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_entry_is_one_line_exit_2_and_writes_nothing(case, tmp_path, capsys):
    controller, match = BAD[case]
    path = write(tmp_path, scenario(controller=controller))
    (tmp_path / "ctl" / "broken.py").write_text("x = 1 / 0\n")
    out = tmp_path / "out.rrd"
    assert main(["run", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith(f"formation-ctrl: {path}: controller.")
    if case not in ("params refused", "unknown kind"):
        assert f"{path}: controller.entry:" in err
    assert re.search(match, err), err
    assert not out.exists()
    assert list(tmp_path.glob("*.rrd*")) == []


def test_gains_are_required_for_do2008_only(tmp_path, capsys):
    path = write(tmp_path, scenario(controller="{kind: do2008}"))
    assert main(["run", str(path), "--check"]) == 2
    err = capsys.readouterr().err
    assert "plugin.yaml: gains: missing; required for controller.kind do2008" in err
    assert load_scenario(write(tmp_path, scenario(), "ok.yaml")).resolve().gains is None


def test_module_entry_and_entry_point(tmp_path, monkeypatch):
    """``package.module:Class``, and a kind an installed distribution registers in the
    entry-point group ``formation_ctrl.controllers``."""
    (tmp_path / "plugmod_x.py").write_text(CONTROLLER)
    dist = tmp_path / "plugdist_x-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: plugdist_x\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(
        "[formation_ctrl.controllers]\nfollow_x = plugmod_x:Follow\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    cls = load_class("plugmod_x:Follow")
    assert cls.__name__ == "Follow"
    assert kinds()["follow_x"] == "plugmod_x:Follow"
    assert ControllerRef("follow_x").load() is cls
    sc = load_scenario(write(tmp_path, scenario(controller="{kind: follow_x}"))).resolve()
    assert sc.controller.ref.kind == "follow_x" and not sc.paper_law


def test_file_entry_is_relative_to_the_scenario(tmp_path, monkeypatch):
    path = write(tmp_path, scenario())
    monkeypatch.chdir(Path("/"))
    sc = load_scenario(path).resolve()
    assert sc.controller.ref.load().__name__ == "Follow"
    assert sc.controller.ref.base_dir == tmp_path
