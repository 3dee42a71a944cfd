"""Reading scenario YAML into plain data, with every failure as a one-line ScenarioError."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from formation_ctrl.scenario.errors import ScenarioError

MAX_FILE_BYTES = 10_000_000
"""A scenario is a config, not a data set; larger files are refused."""

_FLOAT_1_2 = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)?
    |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


class _Loader(yaml.SafeLoader):
    """SafeLoader that reads ``1e-8`` as a float (YAML 1.2) and refuses duplicate keys."""


_Loader.yaml_implicit_resolvers = {
    key: [(tag, rx) for tag, rx in resolvers if tag != "tag:yaml.org,2002:float"]
    for key, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_1_2, list("-+0123456789."))


class _DuplicateKeyError(yaml.YAMLError):
    def __init__(self, key: Any, line: int) -> None:
        super().__init__(f"duplicate key {key!r} on line {line}")
        self.key, self.line = key, line


def _construct_mapping(loader: _Loader, node: yaml.MappingNode, deep: bool = False) -> dict:
    loader.flatten_mapping(node)
    out: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in out:
            raise _DuplicateKeyError(key, key_node.start_mark.line + 1)
        out[key] = loader.construct_object(value_node, deep=deep)
    return out


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def parse_yaml(text: str, source: str) -> dict[str, Any]:
    """Parse scenario text into a mapping; not YAML, empty or not a mapping -> ScenarioError."""
    if len(text) > MAX_FILE_BYTES:
        raise ScenarioError(
            source, (), f"a file of {len(text)} characters", f"at most {MAX_FILE_BYTES}"
        )
    try:
        data = yaml.load(text, Loader=_Loader)
    except _DuplicateKeyError as err:
        raise ScenarioError(
            source, (), f"duplicate key {err.key!r} on line {err.line}", "each key once"
        ) from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or type(err).__name__
        raise ScenarioError(
            source, (), f"not valid YAML ({problem}{where})", "a YAML mapping of scenario keys"
        ) from None
    except (RecursionError, ValueError, TypeError) as err:
        raise ScenarioError(
            source, (), f"unreadable YAML ({type(err).__name__})", "a YAML mapping"
        ) from None
    if data is None:
        raise ScenarioError(source, (), "an empty file", "a YAML mapping of scenario keys")
    if not isinstance(data, dict):
        raise ScenarioError(
            source, (), f"a YAML {type(data).__name__}", "a YAML mapping of scenario keys"
        )
    _check_keys(data, (), source)
    return data


def _check_keys(node: Any, loc: tuple[str | int, ...], source: str) -> None:
    """Every mapping key is a string (YAML would also allow numbers, booleans, null), and no
    mapping or list contains itself (a recursive alias such as ``a: &x [*x]``, which
    nothing could validate or walk to its end). Shared aliases are fine: a value is
    walked once however often it is referenced."""
    on_path: set[int] = set()  # ids of the containers enclosing the one being walked
    done: set[int] = set()
    stack: list[tuple[Any, tuple[str | int, ...], bool]] = [(node, loc, False)]
    while stack:
        node, loc, leaving = stack.pop()
        if leaving:
            on_path.discard(id(node))
            done.add(id(node))
            continue
        if not isinstance(node, dict | list) or id(node) in done:
            continue
        if id(node) in on_path:
            raise ScenarioError(
                source, loc, "a recursive alias (a value that contains itself)",
                "plain values, or aliases of values that do not contain themselves",
            )  # fmt: skip
        on_path.add(id(node))
        stack.append((node, loc, True))
        if isinstance(node, dict):
            for key, value in node.items():
                if not isinstance(key, str):
                    raise ScenarioError(
                        source, loc, f"a key {key!r} that is not a string", "names as keys"
                    )
                stack.append((value, (*loc, key), False))
        else:
            stack.extend((value, (*loc, i), False) for i, value in enumerate(node))


def read_text(path: Path) -> str:
    """The text of a scenario file; missing, unreadable or not UTF-8 -> ScenarioError."""
    source = str(path)
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            raise ScenarioError(source, (), "a file over 10 MB", "a scenario file under 10 MB")
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(source, (), "no such file", "a path to a scenario YAML") from None
    except IsADirectoryError:
        raise ScenarioError(source, (), "a directory", "a path to a scenario YAML") from None
    except UnicodeDecodeError:
        raise ScenarioError(source, (), "not UTF-8 text", "a UTF-8 YAML file") from None
    except OSError as err:
        raise ScenarioError(source, (), f"unreadable ({err.strerror})", "a readable file") from None
