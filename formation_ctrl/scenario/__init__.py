"""Scenario files: schema, loading with one-line errors, the paper's conditions, resolution.

>>> sc = load_scenario("scenarios/paper_fig4.yaml")   # validated, conditions checked
>>> run = sc.resolve(plant="ideal")                    # numpy arrays + objects for a run
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from formation_ctrl.scenario.errors import ScenarioError

if TYPE_CHECKING:
    from formation_ctrl.scenario.resolve import ResolvedScenario, Scenario
    from formation_ctrl.scenario.schema import ScenarioSpec

__all__ = [
    "ResolvedScenario",
    "Scenario",
    "ScenarioError",
    "ScenarioSpec",
    "load_scenario",
    "load_scenario_text",
    "scenario_json_schema",
]


_LAZY = {"ResolvedScenario": "resolve", "Scenario": "resolve", "ScenarioSpec": "schema"}


def __getattr__(name: str) -> Any:
    """The schema and resolution (they import the control law, hence numba) on first use,
    so that the CLI's argument parsing stays light (PEP 562)."""
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)


def load_scenario_text(text: str, source_name: str, base_dir: Path | str | None = None) -> Scenario:
    """Parse, validate and check scenario ``text``; ``source_name`` names it in errors and
    ``base_dir`` (default: the current directory) anchors relative model paths."""
    from pydantic import ValidationError

    from formation_ctrl.scenario.errors import from_validation_error
    from formation_ctrl.scenario.resolve import Scenario
    from formation_ctrl.scenario.schema import ScenarioSpec
    from formation_ctrl.scenario.yaml_io import parse_yaml

    data = parse_yaml(text, source_name)
    try:
        spec = ScenarioSpec.model_validate(data)
    except ValidationError as err:
        raise from_validation_error(err, data, source_name, ScenarioSpec) from None
    except (RecursionError, OverflowError) as err:
        raise ScenarioError(
            source_name, (), f"unreadable structure ({type(err).__name__})", "a scenario mapping"
        ) from None
    scenario = Scenario(
        spec=spec, source=source_name, text=text, base_dir=Path(base_dir or Path.cwd()).resolve()
    )
    scenario.check()
    return scenario


def load_scenario(path: Path | str) -> Scenario:
    """Load the scenario file at ``path``: validated, every condition checked."""
    from formation_ctrl.scenario.yaml_io import read_text

    path = Path(path)
    return load_scenario_text(read_text(path), str(path), path.parent)


def scenario_json_schema() -> dict[str, Any]:
    """The JSON Schema of a scenario file (for editors: completion and checking)."""
    from formation_ctrl.scenario.schema import ScenarioSpec

    schema = ScenarioSpec.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "formation_ctrl scenario"
    return schema
