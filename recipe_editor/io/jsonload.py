"""Strict JSON in and canonical JSON out, shared by the recipe and shot formats.

Reading (:func:`read_json`) refuses, each with one clear :class:`Problem`:
a missing file, a directory, a file over ``max_bytes`` (checked before a byte
is parsed), an empty file, bytes that are not UTF-8, nesting deeper than
:data:`MAX_DEPTH` (checked before parsing, so never a ``RecursionError``),
invalid or truncated JSON, ``NaN`` / ``Infinity`` / numbers too large for a
double, and duplicate keys; the last two are collected for the whole file,
each with its JSON path.

Writing (:func:`format_json`) gives the one canonical text for a value:
two-space indentation, keys in the order given, small objects (whose values
are scalars or objects of scalars) and lists of scalars on one line, floats as
``repr`` (a negative zero as ``0.0``: no value of the formats means anything
else by it), and a trailing newline. Loading and re-formatting such a text
reproduces it byte for byte.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
from collections.abc import Callable, Iterator
from functools import cache
from typing import Any

import numpy as np

from recipe_editor.core.limits import MAX_DEPTH as MAX_DEPTH
from recipe_editor.core.limits import MAX_RECIPE_BYTES as MAX_RECIPE_BYTES
from recipe_editor.core.limits import MAX_SHOT_BYTES as MAX_SHOT_BYTES
from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.io.files import read_regular, stat_regular

_STRING = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)


class _NonFinite:
    """Stands in for a ``NaN`` / ``Infinity`` literal until its path is reported."""

    __slots__ = ("token",)

    def __init__(self, token: str) -> None:
        self.token = token


class _TooLarge:
    """Stands in for an integer literal no double can hold until its path is reported."""

    __slots__ = ()


_MAX_DOUBLE_INT = int(sys.float_info.max)


def _parse_int(text: str) -> int | _TooLarge:
    # Python refuses integers of over 4300 digits with a ValueError, and one of over 309 digits
    # is never a double: both are reported like an overflowing float, with their JSON path.
    if len(text) > 311:
        return _TooLarge()
    value = int(text)
    return value if abs(value) <= _MAX_DOUBLE_INT else _TooLarge()


class _DuplicateKeys(dict):
    """An object that repeated some keys; ``duplicates`` names them."""

    duplicates: list[str]


def _object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    d = dict(pairs)
    if len(d) == len(pairs):
        return d
    seen: set[str] = set()
    dups: list[str] = []
    for k, _ in pairs:
        if k in seen and k not in dups:
            dups.append(k)
        seen.add(k)
    out = _DuplicateKeys(d)
    out.duplicates = dups
    return out


def json_path(parts: Iterator[str | int] | list[str | int] | tuple[str | int, ...]) -> str:
    """``["ingredients", 1, "targets"]`` -> ``$.ingredients[1].targets``."""
    out = "$"
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        elif re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", p):
            out += f".{p}"
        else:
            out += f"[{json.dumps(p, ensure_ascii=False)}]"
    return out


def _max_depth(data: bytes, stripped: bytes | None = None) -> int:
    """Deepest nesting of ``[``/``{`` outside strings, without recursion (``stripped``: the
    data with every string emptied, when the caller has it)."""
    if stripped is None:
        stripped = _STRING.sub(b'""', data)
    arr = np.frombuffer(stripped, dtype=np.uint8)
    step = ((arr == ord("[")) | (arr == ord("{"))).astype(np.int8) - (
        (arr == ord("]")) | (arr == ord("}"))).astype(np.int8)
    if step.size == 0:
        return 0
    return int(np.cumsum(step, dtype=np.int32).max())


def _megabytes(n: int) -> str:
    return f"{n / (1024 * 1024):.3g} MB"


def read_json(path: str | os.PathLike[str], *, max_bytes: int) -> Any:
    """Parse ``path`` strictly, or raise :class:`LoadError` listing every problem found."""
    file = str(path)
    st = stat_regular(path, file)
    if st.st_size > max_bytes:
        raise LoadError(Problem(
            file, "", f"file is {_megabytes(st.st_size)}, over the {_megabytes(max_bytes)} limit "
            "for this kind of file"))
    # Read at most one byte past the limit: the file may have grown since stat().
    data = read_regular(path, max_bytes + 1, file)
    if len(data) > max_bytes:
        raise LoadError(Problem(file, "", f"file is over the {_megabytes(max_bytes)} limit"))
    if not data.strip():
        raise LoadError(Problem(file, "", "file is empty (expected a JSON object)"))
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise LoadError(Problem(
            file, "", f"not UTF-8 text (invalid byte 0x{data[exc.start]:02x} at offset {exc.start})"
        )) from None
    text = text.removeprefix("\ufeff")
    stripped = _STRING.sub(b'""', data)
    depth = _max_depth(data, stripped)
    if depth > MAX_DEPTH:
        raise LoadError(Problem(
            file, "", f"nested {depth} levels deep; the limit is {MAX_DEPTH}"))
    flagged: list[object] = []

    def constant(token: str) -> _NonFinite:
        flagged.append(token)
        return _NonFinite(token)

    def pairs(items: list[tuple[str, Any]]) -> dict[str, Any]:
        d = _object(items)
        if type(d) is _DuplicateKeys:
            flagged.append(d)
        return d

    def integer(digits: str) -> int | _TooLarge:
        v = _parse_int(digits)
        if type(v) is _TooLarge:
            flagged.append(v)
        return v

    # A Python hook on every integer costs seconds on a big shot: it is needed only where a
    # literal could overflow a double.
    huge = _could_overflow(data)
    try:
        obj = json.loads(text, object_pairs_hook=pairs, parse_constant=constant,
                         parse_int=integer if huge else None)
    except json.JSONDecodeError as exc:
        if exc.pos >= len(text.rstrip()) or exc.msg.startswith("Unterminated string"):
            msg = f"truncated: the JSON ends before it is complete (line {exc.lineno})"
        else:
            msg = f"not valid JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})"
        raise LoadError(Problem(file, "", msg)) from None
    except RecursionError:  # pragma: no cover - the depth scan above rules this out
        raise LoadError(Problem(file, "", "nested too deeply")) from None
    # The walk that finds each bad number and duplicate key with its path costs seconds on a
    # big shot: it runs only when the parser met one, or a number literal that could
    # overflow a double (one with 100 digits, or a 3-digit exponent).
    problems = list(_strictness_problems(obj, file)) if flagged or huge else []
    if _SURROGATE_ESCAPE.search(text):
        problems.extend(surrogate_problems(obj, file))
    if problems:
        raise LoadError(problems)
    return obj


#: A ``\\uD800``-``\\uDFFF`` escape: the only way JSON text can hold a lone surrogate (a
#: pair of them is one character and fine); only a file that has one is walked for them.
_SURROGATE_ESCAPE = re.compile(r"\\u[dD][89a-fA-F]")
_LONE_SURROGATE = re.compile("[\ud800-\udfff]")


def surrogate_problems(obj: Any, file: str, prefix: tuple[str | int, ...] = ()
                       ) -> list[Problem]:
    """A problem for every string (key or value) in ``obj`` holding a lone surrogate, a
    code point no UTF-8 file can hold: the value could never be saved again."""
    problems: list[Problem] = []
    stack: list[tuple[Any, tuple[str | int, ...]]] = [(obj, prefix)]
    while stack:
        value, where = stack.pop()
        if isinstance(value, dict):
            for k, v in value.items():
                if isinstance(k, str) and _LONE_SURROGATE.search(k):
                    problems.append(Problem(file, json_path(where), _surrogate_message(k)))
                stack.append((v, (*where, k)))
        elif isinstance(value, list):
            stack.extend((v, (*where, i)) for i, v in enumerate(value))
        elif isinstance(value, str) and _LONE_SURROGATE.search(value):
            problems.append(Problem(file, json_path(where), _surrogate_message(value)))
    return sorted(problems, key=lambda p: document_order(obj, json_path(
        parse_json_path(p.path)[len(prefix):])))


def _surrogate_message(text: str) -> str:
    m = _LONE_SURROGATE.search(text)
    assert m is not None
    return (f"holds a lone surrogate \\u{ord(m.group()):04x} (half of a UTF-16 pair): not "
            "a character, so the text could never be written as UTF-8")


def _could_overflow(data: bytes) -> bool:
    """True when ``data`` holds a run of 100 digits or an exponent of 3 digits: the only ways
    to write a number too large for a double (a 99-digit mantissa times 10**99 is not)."""
    shape = data.translate(_SHAPES)
    return b"0" * 100 in shape or b"e000" in shape or b"e+000" in shape


#: Every byte as its kind, for ``_could_overflow``: digits 0, exponent marks e, signs +.
_SHAPES = bytes(ord("0") if chr(c).isdigit() and c < 128 else ord("e") if c in b"eE"
                else ord("+") if c in b"+-" else ord(" ") for c in range(256))


def _strictness_problems(obj: Any, file: str) -> Iterator[Problem]:
    """Non-finite numbers and duplicate keys anywhere in ``obj``, in document order."""
    # An explicit stack (children pushed in reverse) walks in document order without
    # recursion; the depth is bounded anyway, but this also keeps the walk fast.
    stack: list[tuple[Any, tuple[str | int, ...]]] = [(obj, ())]
    while stack:
        value, where = stack.pop()
        if isinstance(value, dict):
            if isinstance(value, _DuplicateKeys):
                for k in value.duplicates:
                    yield Problem(file, json_path((*where, k)),
                                  f"duplicate key {k!r} (a key may appear once)")
            stack.extend(reversed([(v, (*where, k)) for k, v in value.items()]))
        elif isinstance(value, list):
            if value and all(type(v) is float for v in value):
                bad = np.flatnonzero(~np.isfinite(np.asarray(value, dtype=float)))
                for i in bad.tolist():
                    yield Problem(file, json_path((*where, i)),
                                  "number too large for a double (every number must be finite)")
                continue
            stack.extend(reversed([(v, (*where, i)) for i, v in enumerate(value)]))
        elif isinstance(value, _NonFinite):
            yield Problem(file, json_path(where),
                          f"{value.token} is not allowed (every number must be finite)")
        elif isinstance(value, _TooLarge) or (isinstance(value, float)
                                               and not math.isfinite(value)):
            yield Problem(file, json_path(where),
                          "number too large for a double (every number must be finite)")


_PATH_PART = re.compile(r'\.([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]|\[("(?:[^"\\]|\\.)*")\]')


def parse_json_path(path: str) -> list[str | int]:
    """The parts of a path made by :func:`json_path` (``""`` and ``"$"`` give ``[]``)."""
    parts: list[str | int] = []
    for m in _PATH_PART.finditer(path.removeprefix("$")):
        name, index, quoted = m.groups()
        parts.append(name if name is not None else int(index) if index is not None
                     else json.loads(quoted))
    return parts


def document_order(doc: Any, path: str) -> list[int]:
    """A sort key putting JSON paths into ``doc`` in the order they appear in the file.

    A key an object does not have (a missing required key) sorts after its siblings.
    """
    key: list[int] = []
    node = doc
    for part in parse_json_path(path):
        if isinstance(node, dict) and isinstance(part, str):
            keys = list(node)
            key.append(keys.index(part) if part in node else len(keys))
            node = node.get(part)
        elif isinstance(node, list) and isinstance(part, int):
            key.append(part)
            node = node[part] if part < len(node) else None
        else:
            key.append(0)
            node = None
    return key


def sort_problems(problems: list[Problem], doc: Any) -> list[Problem]:
    """``problems`` without repeats, in document order (file-level ones first)."""
    unique = list(dict.fromkeys(problems))
    return sorted(unique, key=lambda p: document_order(doc, p.path) if p.path else [-1])


# ---------------------------------------------------------------- versions


def check_format_version(obj: Any, file: str, *, fmt: str, current: int,
                         upgrades: dict[int, Callable[[dict[str, Any]], dict[str, Any]]]
                         ) -> dict[str, Any]:
    """Check ``format`` and ``version``; run ``upgrades`` in order up to ``current``.

    ``upgrades[v]`` turns a version-``v`` document into version ``v + 1``. A
    version this build cannot read is refused whole, naming the versions it reads.
    """
    if not isinstance(obj, dict):
        raise LoadError(Problem(file, "$", f"expected a JSON object with \"format\": \"{fmt}\", "
                                f"got {_kind(obj)}"))
    got = obj.get("format")
    if got != fmt:
        what = "missing" if "format" not in obj else f"is {json.dumps(got, ensure_ascii=False)}"
        raise LoadError(Problem(file, "$.format", f"{what}; expected \"{fmt}\""))
    readable = sorted({current, *(v for v in upgrades if v < current)})
    reads = ", ".join(str(v) for v in readable)
    version = obj.get("version")
    if "version" not in obj:
        raise LoadError(Problem(file, "$.version", f"missing; this build reads version {reads}"))
    if type(version) is not int:
        raise LoadError(Problem(file, "$.version",
                                f"must be an integer, got {json.dumps(version)}; "
                                f"this build reads version {reads}"))
    if version > current:
        raise LoadError(Problem(file, "$.version",
                                f"version {version} is newer than this build reads "
                                f"(it reads version {reads}); update recipe-editor"))
    if version not in readable:
        raise LoadError(Problem(file, "$.version",
                                f"version {version} is unknown; this build reads version {reads}"))
    while version < current:
        obj = upgrades[version](obj)
        version += 1
        obj["version"] = version
    return obj


def _kind(value: Any) -> str:
    return {dict: "an object", list: "an array", str: "a string", bool: "a boolean",
            int: "a number", float: "a number", type(None): "null"}.get(type(value), "a value")


# ---------------------------------------------------------------- schemas


@cache
def _validator(schema_name: str, definition: str | None = None) -> Any:
    from jsonschema import Draft202012Validator

    from recipe_editor.resources import resource_path

    schema = json.loads(resource_path("schemas", schema_name).read_text(encoding="utf-8"))
    if definition is not None:
        schema = {"$ref": f"#/$defs/{definition}", "$defs": schema["$defs"]}
    return Draft202012Validator(schema)


def load_schema(schema_name: str) -> dict[str, Any]:
    """The parsed JSON Schema ``resources/schemas/<schema_name>``."""
    return _validator(schema_name).schema


def schema_problems(obj: Any, schema_name: str, file: str, *, definition: str | None = None,
                    prefix: tuple[str | int, ...] = ()) -> list[Problem]:
    """Every way ``obj`` breaks the schema (or its ``$defs/<definition>``), as Problems.

    Paths are prefixed with ``prefix`` (where ``obj`` sits in its document); the
    problems come without repeats, in document order within ``obj``.
    """
    problems: list[Problem] = []
    for err in _validator(schema_name, definition).iter_errors(obj):
        problems.extend(_translate(err, file, prefix))
    n = len(prefix)
    return sorted(dict.fromkeys(problems),
                  key=lambda p: document_order(obj, json_path(parse_json_path(p.path)[n:])))


def _translate(err: Any, file: str, prefix: tuple[str | int, ...] = ()) -> list[Problem]:
    where = [*prefix, *err.absolute_path]
    path = json_path(where)
    v = err.validator
    inst = err.instance
    if v in ("oneOf", "anyOf"):
        branch = _matching_branch(err)
        if branch is not None:
            return [pr for sub in branch for pr in _translate(sub, file, prefix)]
        return [Problem(file, path, err.schema.get("description") or "not a valid value here")]
    if v == "additionalProperties" or v == "unevaluatedProperties":
        allowed = sorted(err.schema.get("properties", {}))
        extra = [k for k in inst if k not in err.schema.get("properties", {})]
        hint = f" (allowed: {', '.join(allowed)})" if allowed else ""
        return [Problem(file, json_path([*where, k]), f"unknown key {k!r}{hint}") for k in extra]
    if v == "required":
        missing = err.message.split("'")[1] if "'" in err.message else err.message
        return [Problem(file, json_path([*where, missing]), "missing (required)")]
    if v == "type":
        want = err.validator_value
        want = " or ".join(want) if isinstance(want, list) else want
        return [Problem(file, path, f"must be {_article(want)}, got {shown_value(inst)}")]
    if v in ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum"):
        return [Problem(file, path, f"{shown_value(inst)} is out of range: must be "
                        f"{range_text(err.schema)}")]
    if v == "const":
        want = json.dumps(err.validator_value)
        return [Problem(file, path, f"must be {want}, got {shown_value(inst)}")]
    if v == "enum":
        opts = ", ".join(json.dumps(o) for o in err.validator_value)
        return [Problem(file, path, f"{shown_value(inst)} is not one of {opts}")]
    if v == "minLength":
        return [Problem(file, path, "must not be empty")]
    if v == "pattern":
        desc = err.schema.get("description", f"must match {err.validator_value}")
        return [Problem(file, path, f"{shown_value(inst)}: {desc}")]
    if v in ("minItems", "maxItems"):
        return [Problem(file, path, err.schema.get("description") or err.message)]
    if v == "not":
        return [Problem(file, path, err.schema.get("description") or "not allowed here")]
    return [Problem(file, path, err.message)]


def _matching_branch(err: Any) -> list[Any] | None:
    """The errors of the one ``oneOf`` branch whose type fits the value, if exactly one does."""
    branches: dict[Any, list[Any]] = {}
    for sub in err.context or ():
        branches.setdefault(sub.relative_schema_path[0], []).append(sub)
    fitting = [errs for errs in branches.values()
               if not any(e.validator in ("type", "const") and not e.relative_path for e in errs)]
    return fitting[0] if len(fitting) == 1 else None


def _article(word: str) -> str:
    return f"an {word}" if word[:1] in "aeiou" else f"a {word}"


def shown_value(value: Any) -> str:
    """A short JSON rendering of ``value`` for a message."""
    if isinstance(value, str):
        text = json.dumps(value, ensure_ascii=False)
        return text if len(text) <= 40 else text[:37] + '..."'
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list):
        return "an array"
    return json.dumps(value)


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(x)


def range_text(schema: dict[str, Any]) -> str:
    """``in (0, 1000]``, ``>= 0``...: the range a schema node allows, for a message."""
    lo = schema.get("exclusiveMinimum", schema.get("minimum"))
    hi = schema.get("exclusiveMaximum", schema.get("maximum"))
    left = "(" if "exclusiveMinimum" in schema else "["
    right = ")" if "exclusiveMaximum" in schema else "]"
    if lo is not None and hi is not None:
        return f"in {left}{_num(lo)}, {_num(hi)}{right}"
    if lo is not None:
        return f"{'>' if left == '(' else '>='} {_num(lo)}"
    if hi is None:
        return "any number"
    return f"{'<' if right == ')' else '<='} {_num(hi)}"


# ---------------------------------------------------------------- writing


def format_json(obj: Any) -> str:
    """The canonical text of ``obj`` (see the module docstring), ending in a newline."""
    out: list[str] = []
    _emit(obj, 0, out)
    out.append("\n")
    return "".join(out)


_encode_string = json.encoder.encode_basestring  # the C version, without \u escapes


def _scalar(value: Any) -> str:
    # Exact type checks first: this runs for every number of a 50 MB shot.
    t = type(value)
    if t is float:
        if not math.isfinite(value):
            raise ValueError(f"cannot write a non-finite number ({value!r}) to JSON")
        return float.__repr__(value + 0.0)
    if t is str:
        return _encode_string(value)
    if t is int:
        return int.__repr__(value)
    if isinstance(value, np.generic):
        return _scalar(value.item())
    return json.dumps(value, ensure_ascii=False, allow_nan=False)


def _is_scalar(value: Any) -> bool:
    return not isinstance(value, dict | list | tuple)


_CONTAINERS = (dict, list, tuple)


def _is_flat(value: Any) -> bool:
    """One-line values: scalars, lists of scalars, objects of scalars or objects of scalars."""
    if not isinstance(value, _CONTAINERS):
        return True
    if isinstance(value, list | tuple):
        return all(type(v) is float for v in value) or not any(
            isinstance(v, _CONTAINERS) for v in value)
    for v in value.values():
        if isinstance(v, dict):
            for w in v.values():
                if isinstance(w, _CONTAINERS):
                    return False
        elif isinstance(v, list | tuple):
            return False
    return True


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON")


#: ``_inline`` of plain values in one call of the C encoder: the same text (floats as repr,
#: strings as ``_encode_string``, ``", "`` and ``": "`` between items), for the millions of
#: knots of a big shot.
_encode_inline = json.JSONEncoder(ensure_ascii=False, allow_nan=False, separators=(", ", ": "),
                                  default=_plain).encode


#: ``-0.0`` not followed by a digit: a negative zero as the C encoder writes it (or text
#: in a string that looks like one, which the slow path then writes).
_NEGATIVE_ZERO = re.compile(r"-0\.0(?![0-9])")


def _str_keys(value: Any) -> bool:
    """True when every object in ``value`` (a flat value) has only string keys."""
    if type(value) is not dict:
        return True
    for k, v in value.items():
        if type(k) is not str:
            return False
        if type(v) is dict:
            for k2 in v:
                if type(k2) is not str:
                    return False
    return True


def _inline(value: Any) -> str:
    if _is_scalar(value):
        return _scalar(value)
    if _str_keys(value):
        try:
            text = _encode_inline(value)
        except (TypeError, ValueError):
            text = None  # the slow path below says what could not be written
        # The C encoder writes a negative zero as -0.0; the slow path writes 0.0.
        if text is not None and ("-0.0" not in text or not _NEGATIVE_ZERO.search(text)):
            return text
    if isinstance(value, list | tuple):
        if value and all(type(v) is float for v in value):
            if not all(math.isfinite(v) for v in value):
                raise ValueError("cannot write a non-finite number to JSON")
            if 0.0 in value:  # adding 0.0 turns -0.0 into 0.0 and leaves every other float
                value = [v + 0.0 for v in value]
            return "[" + ", ".join(map(float.__repr__, value)) + "]"
        return "[" + ", ".join(_inline(v) for v in value) + "]"
    return "{" + ", ".join(f"{_scalar(str(k))}: {_inline(v)}" for k, v in value.items()) + "}"


def _emit(value: Any, level: int, out: list[str]) -> None:
    if _is_flat(value):
        out.append(_inline(value))
        return
    pad = "  " * (level + 1)
    if isinstance(value, dict):
        out.append("{\n")
        for i, (k, v) in enumerate(value.items()):
            out.append(f"{pad}{_scalar(str(k))}: ")
            _emit(v, level + 1, out)
            out.append(",\n" if i < len(value) - 1 else "\n")
        out.append("  " * level + "}")
    else:
        out.append("[\n")
        for i, v in enumerate(value):
            out.append(pad)
            _emit(v, level + 1, out)
            out.append(",\n" if i < len(value) - 1 else "\n")
        out.append("  " * level + "]")
