"""Reading scenario YAML into plain data, with every failure as a one-line ScenarioError."""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from formation_ctrl.scenario.errors import ScenarioError

MAX_FILE_BYTES = 10_000_000
"""A scenario is a config, not a data set; larger files are refused."""

# The implicit types of YAML 1.2's core schema (yaml.org/spec/1.2.2, 10.3.2), nothing else:
# ``010`` is ten (not octal eight), ``0o17`` octal, ``0x1F`` hexadecimal; ``0b11``,
# ``1_000``, ``1:30``, ``off``/``yes``, dates are strings (the schema then refuses them
# where it wants a number or a boolean); no ``<<`` merge key.
_IMPLICIT = (
    ("tag:yaml.org,2002:bool", r"^(?:true|True|TRUE|false|False|FALSE)$", "tTfF"),
    ("tag:yaml.org,2002:int", r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$", "-+0123456789"),
    (
        "tag:yaml.org,2002:float",
        r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
        r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$",
        "-+0123456789.",
    ),
    ("tag:yaml.org,2002:null", r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""]),
)


class _Loader(yaml.SafeLoader):
    """SafeLoader reading YAML 1.2 core-schema scalars, refusing duplicate keys and every
    explicit tag (``!!float``, ``!!python/...``, ``!local``)."""

    def compose_node(self, parent: yaml.Node | None, index: object) -> yaml.Node | None:
        event = self.peek_event()
        tag = getattr(event, "tag", None)
        if tag is not None:
            raise _TagError(tag, event.start_mark.line + 1)
        return super().compose_node(parent, index)


_Loader.yaml_implicit_resolvers = {}
for _tag, _pattern, _first in _IMPLICIT:
    _Loader.add_implicit_resolver(_tag, re.compile(_pattern), list(_first))


def _construct_int(loader: _Loader, node: yaml.ScalarNode) -> int:
    """A YAML 1.2 integer: decimal (leading zeros allowed), ``0o`` octal, ``0x`` hex."""
    text = loader.construct_scalar(node)
    if text.startswith("0o"):
        return int(text[2:], 8)
    if text.startswith("0x"):
        return int(text[2:], 16)
    return int(text, 10)


_Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)


class _TagError(yaml.YAMLError):
    def __init__(self, tag: str, line: int) -> None:
        super().__init__(f"a tag {tag!r} on line {line}")
        self.tag, self.line = tag, line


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
    except _TagError as err:
        raise ScenarioError(
            source, (), f"a YAML tag {err.tag!r} on line {err.line}", "plain YAML values, no tags"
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
                source,
                loc,
                "a recursive alias (a value that contains itself)",
                "plain values, or aliases of values that do not contain themselves",
            )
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


def parse_value(text: str, source: str) -> Any:
    """One YAML value (a ``--set`` value) read as scenario files are; ScenarioError if not."""
    try:
        return yaml.load(text, Loader=_Loader)
    except (yaml.YAMLError, RecursionError, ValueError, TypeError) as err:
        problem = getattr(err, "problem", None) or str(err) or type(err).__name__
        raise ScenarioError(
            source,
            (),
            f"{text!r} is not a YAML value ({problem})",
            "a plain YAML value (number, string, list, mapping)",
        ) from None


def read_text(path: Path) -> str:
    """The text of a scenario file; missing, not a regular file (a FIFO, a device, a
    directory), over :data:`MAX_FILE_BYTES`, unreadable or not UTF-8 -> ScenarioError.
    Opened without blocking and read to at most ``MAX_FILE_BYTES + 1`` bytes whatever the
    file claims its size is."""
    source = os.fsdecode(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY)
    except FileNotFoundError:
        raise ScenarioError(source, (), "no such file", "a path to a scenario YAML") from None
    except IsADirectoryError:
        raise ScenarioError(source, (), "a directory", "a path to a scenario YAML") from None
    except OSError as err:
        raise ScenarioError(source, (), f"unreadable ({err.strerror})", "a readable file") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        if stat.S_ISDIR(mode):
            raise ScenarioError(source, (), "a directory", "a path to a scenario YAML")
        raise ScenarioError(
            source, (), "a pipe, socket or device, not a regular file", "a scenario YAML file"
        )
    with os.fdopen(fd, "rb") as handle:
        try:
            data = handle.read(MAX_FILE_BYTES + 1)
        except OSError as err:
            raise ScenarioError(
                source, (), f"unreadable ({err.strerror})", "a readable file"
            ) from None
    if len(data) > MAX_FILE_BYTES:
        raise ScenarioError(source, (), "a file over 10 MB", "a scenario file under 10 MB")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise ScenarioError(source, (), "not UTF-8 text", "a UTF-8 YAML file") from None
