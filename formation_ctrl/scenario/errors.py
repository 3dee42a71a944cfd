"""One-line scenario errors: ``<file>: <yaml.path[2].key>: <found>; <allowed>``.

Every problem with a scenario file — not YAML, a wrong key, a wrong value, a violated
condition of [Do2008] — becomes a :class:`ScenarioError` whose ``str`` is exactly one line
naming the file, the YAML path of the offending value, what was found there and what is
allowed. :func:`from_validation_error` turns a pydantic ``ValidationError`` into one.
"""

from __future__ import annotations

import difflib
import json
import re
from collections.abc import Iterable, Sequence
from typing import Any

from pydantic import BaseModel, ValidationError

from formation_ctrl.errors import ConfigError

Loc = Sequence[str | int]
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def format_path(loc: Loc) -> str:
    """``("team", "R_lo", 2)`` -> ``team.R_lo[2]``; the empty path is ``<top>``. A key that
    is not a plain name is quoted: ``team["a b"]``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif not _NAME.match(str(part)):
            out += f"[{json.dumps(str(part))}]"
        else:
            out += f".{part}" if out else str(part)
    return out or "<top>"


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def show(value: Any, limit: int = 60) -> str:
    """A short, single-line rendering of a found value."""
    if isinstance(value, str):
        text = repr(value)
    elif isinstance(value, dict):
        text = "a mapping" if value else "an empty mapping"
    elif isinstance(value, list):
        text = f"a list of {len(value)} item" + ("" if len(value) == 1 else "s")
    elif value is None:
        text = "null"
    else:
        text = repr(value)
    text = _one_line(text)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class ScenarioError(ConfigError):
    """A scenario that cannot be used; ``str`` is one line: file: path: found; allowed."""

    def __init__(self, source: str, loc: Loc, found: str, allowed: str) -> None:
        self.source = _one_line(source)
        self.loc = tuple(loc)
        self.found = _one_line(found)
        self.allowed = _one_line(allowed)
        super().__init__(f"{self.source}: {format_path(self.loc)}: {self.found}; {self.allowed}")

    def __reduce__(self) -> tuple[type[ScenarioError], tuple[str, Loc, str, str]]:
        """Rebuilt from its four parts: it crosses to and from sweep workers (pickle)."""
        return (type(self), (self.source, self.loc, self.found, self.allowed))


def closest_key(key: str, allowed: Iterable[str]) -> str | None:
    """The allowed key a misspelt ``key`` most likely meant (difflib), or None."""
    lowered = {name.lower(): name for name in allowed}
    match = difflib.get_close_matches(key.lower(), list(lowered), n=1, cutoff=0.5)
    return lowered[match[0]] if match else None


def _walk(data: Any, loc: Loc) -> tuple[list[str | int], Any, bool]:
    """Follow ``loc`` into the raw YAML data, dropping pydantic's union-member labels.

    Returns the cleaned path, the value found there and whether the path exists in the
    data. Labels pydantic inserts for union members and discriminator tags are not keys of
    the data, so they are skipped; the last element of a missing-field path is kept.
    """
    clean: list[str | int] = []
    node = data
    exists = True
    for i, part in enumerate(loc):
        if isinstance(part, int) and isinstance(node, list) and 0 <= part < len(node):
            clean.append(part)
            node = node[part]
        elif isinstance(part, str) and isinstance(node, dict) and part in node:
            clean.append(part)
            node = node[part]
        elif i == len(loc) - 1 and isinstance(node, dict) and isinstance(part, str):
            if not part.startswith(("function-", "tagged-union", "list[", "dict[", "literal[")):
                clean.append(part)
                exists = False
    return clean, node, exists


def _allowed_keys(model: type[BaseModel] | None, data: Any, loc: Loc) -> list[str]:
    """The field names of the model that sits at ``loc`` (for did-you-mean). Where a union
    of models sits there, the one whose ``kind``/``generator`` tag the data names."""
    if model is None:
        return []
    models: list[type[BaseModel]] = [model]
    node = data
    for part in loc:
        node = node[part] if _has(node, part) else None
        if isinstance(part, int):
            continue
        nxt = [
            sub
            for m in models
            if part in m.model_fields
            for sub in _models_in(m.model_fields[part].annotation)
        ]
        models = nxt or models
    if isinstance(node, dict):
        tagged = [m for m in models if _tag_matches(m, node)]
        models = tagged or models
    return sorted({name for m in models for name in m.model_fields})


def _has(node: Any, part: str | int) -> bool:
    if isinstance(part, int):
        return isinstance(node, list) and 0 <= part < len(node)
    return isinstance(node, dict) and part in node


def _tag_matches(model: type[BaseModel], node: dict) -> bool:
    """True if ``model`` has a Literal ``kind``/``generator`` field equal to the node's."""
    for tag in ("kind", "generator"):
        field = model.model_fields.get(tag)
        if field is not None and tag in node:
            return node[tag] in getattr(field.annotation, "__args__", ())
    return False


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """Every pydantic model class named inside a (possibly nested) type annotation."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    out: list[type[BaseModel]] = []
    for arg in getattr(annotation, "__args__", ()) or ():
        out.extend(_models_in(arg))
    meta = getattr(annotation, "__metadata__", None)
    if meta is not None:
        out.extend(_models_in(getattr(annotation, "__origin__", None)))
    return out


def _allowed_text(err: dict[str, Any]) -> str:
    """What a pydantic error type says is allowed, in a few words."""
    kind, ctx = err["type"], err.get("ctx") or {}
    simple = {
        "float_type": "must be a number",
        "float_parsing": "must be a number",
        "int_type": "must be an integer",
        "int_parsing": "must be an integer",
        "int_from_float": "must be an integer",
        "bool_type": "must be true or false",
        "string_type": "must be a string",
        "list_type": "must be a list",
        "tuple_type": "must be a list",
        "dict_type": "must be a mapping",
        "model_type": "must be a mapping",
        "model_attributes_type": "must be a mapping",
        "finite_number": "must be a finite number",
        "missing": "required",
        "none_required": "must be null",
    }
    if kind in simple:
        return simple[kind]
    bounds = {
        "greater_than": ("> ", "gt"),
        "greater_than_equal": (">= ", "ge"),
        "less_than": ("< ", "lt"),
        "less_than_equal": ("<= ", "le"),
    }
    if kind in bounds:
        op, key = bounds[kind]
        return f"must be {op}{ctx.get(key)}"
    if kind in ("too_short", "too_long"):
        lo, hi = ctx.get("min_length"), ctx.get("max_length")
        if kind == "too_short":
            return f"must have at least {_items(lo)}" if lo is not None else _one_line(err["msg"])
        return f"must have at most {_items(hi)}" if hi is not None else _one_line(err["msg"])
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected')}"
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        return f"'{ctx.get('discriminator', 'kind').strip(chr(39))}' must be one of " + str(
            ctx.get("expected_tags", "")
        )
    if kind == "value_error":
        return _one_line(str(ctx.get("error", err["msg"])))
    msg = _one_line(err["msg"])
    return msg[:1].lower() + msg[1:]


def _items(count: int) -> str:
    return f"{count} item" + ("" if count == 1 else "s")


def _found_text(err: dict[str, Any], value: Any, exists: bool) -> str:
    if err["type"] == "missing" or not exists:
        return "missing"
    if err["type"] in ("too_short", "too_long") and isinstance(value, list):
        return _items(len(value))
    return f"found {show(value)}"


_MISMATCH = {
    "model_type",
    "model_attributes_type",
    "dict_type",
    "list_type",
    "tuple_type",
    "float_type",
    "int_type",
    "string_type",
    "bool_type",
    "none_required",
}
"""Error types that say a value is of another type altogether: a union member not meant."""


def _mismatch(err: dict[str, Any]) -> bool:
    """A type mismatch: one of ``_MISMATCH``, or a string literal (``omega0: virtual``)
    offered a value that is not a string at all."""
    if err["type"] == "literal_error":
        return not isinstance(err.get("input"), str)
    return err["type"] in _MISMATCH


def _is_prefix(a: tuple, b: tuple) -> bool:
    return len(a) <= len(b) and b[: len(a)] == a


def _pick(grouped: dict[tuple[str | int, ...], list[dict[str, Any]]]) -> tuple[str | int, ...]:
    """The path to report. pydantic reports every member of a union; the member meant is
    the one that did not fail on the type of the whole value. An unknown key comes first
    (a misspelt key is then reported as itself, with the closest valid key); otherwise,
    among the paths under the
    first error's top-level key, the shallowest with an error other than a type mismatch,
    else the deepest (the member that got furthest)."""
    extra = [k for k, errs in grouped.items() if any(e["type"] == "extra_forbidden" for e in errs)]
    if extra:  # an unknown key first: a misspelt required key is also reported as missing
        return extra[0]
    first = next(iter(grouped))
    related = [k for k in grouped if k[:1] == first[:1]]
    meant = [k for k in related if any(not _mismatch(e) for e in grouped[k])]
    if meant:
        return min(meant, key=len)
    return max(related, key=len)


def from_validation_error(
    error: ValidationError, data: Any, source: str, model: type[BaseModel] | None = None
) -> ScenarioError:
    """Turn pydantic's errors into one ScenarioError (the first location, compactly joined).

    Errors that pydantic reports for the several members of a union at the same YAML path
    are joined with ``or``; errors at other paths are counted, not listed.
    """
    errors = error.errors(include_url=False)
    grouped: dict[tuple[str | int, ...], list[dict[str, Any]]] = {}
    found_at: dict[tuple[str | int, ...], tuple[Any, bool]] = {}
    for err in errors:
        clean, value, exists = _walk(data, err["loc"])
        key = tuple(clean)
        grouped.setdefault(key, []).append(err)
        found_at.setdefault(key, (value, exists))
    # Among the paths under the first error's top-level key, the deepest is the most
    # specific (the union member that got furthest).
    loc = _pick(grouped)
    errs = grouped[loc]
    if any(not _mismatch(e) for e in errs):
        errs = [e for e in errs if not _mismatch(e)]
    value, exists = found_at[loc]
    extra = [e for e in errs if e["type"] == "extra_forbidden"]
    if extra:
        key = loc[-1] if loc else "?"
        suggestion = closest_key(str(key), _allowed_keys(model, data, loc[:-1]))
        allowed = f"did you mean '{suggestion}'?" if suggestion else "not a key here"
        allowed_list = _allowed_keys(model, data, loc[:-1])
        if not suggestion and allowed_list:
            allowed = "allowed keys: " + ", ".join(allowed_list)
        shown = f"'{key}'" if _NAME.match(str(key)) else json.dumps(str(key))
        return ScenarioError(source, loc, f"unknown key {shown}", allowed)
    tag = [e for e in errs if e["type"] in ("union_tag_invalid", "union_tag_not_found")]
    if tag:
        ctx = tag[0].get("ctx") or {}
        key = str(ctx.get("discriminator", "kind")).strip("'")
        if tag[0]["type"] == "union_tag_not_found":
            return ScenarioError(source, (*loc, key), "missing", "required")
        return ScenarioError(
            source,
            (*loc, key),
            f"found {show(ctx.get('tag'))}",
            f"must be one of {ctx.get('expected_tags')}",
        )
    allowed_parts: list[str] = []
    for e in errs:
        text = _allowed_text(e)
        if text not in allowed_parts:
            allowed_parts.append(text)
    others = sum(1 for k in grouped if not (_is_prefix(k, loc) or _is_prefix(loc, k)))
    allowed = " or ".join(allowed_parts)
    if others:
        allowed += f" (and {others} more problem{'s' if others > 1 else ''})"
    return ScenarioError(source, loc, _found_text(errs[0], value, exists), allowed)
