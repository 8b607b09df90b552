"""Shot files: JSON version 1 (``docs/shot-format.md``).

Loading checks size and strict JSON, ``format`` and ``version`` (through
:data:`UPGRADES`), the JSON Schema ``resources/schemas/shot-v1.schema.json``, and
what a schema cannot say (start <= end, strictly increasing knot and sample
times, as many baked values as times, unique avar names); every problem found is
raised together as one :class:`LoadError`. Saving is canonical and atomic, so an
unchanged loaded file is reproduced byte for byte.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, TypeGuard

import numpy as np

from recipe_editor.core.limits import TANGENT_WIDTH, TIME, VALUE, valid_avar_name
from recipe_editor.core.shot import BakedAvar, Shot
from recipe_editor.core.ts import (
    INTERP_CODES,
    ExtrapMode,
    Extrapolation,
    Interp,
    KnotColumns,
    Spline,
)
from recipe_editor.io.atomic import atomic_write_bytes
from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.io.jsonload import (
    MAX_SHOT_BYTES,
    check_format_version,
    format_json,
    json_path,
    load_schema,
    range_text,
    read_json,
    schema_problems,
    shown_value,
    sort_problems,
)

FORMAT = "animation-shot"
VERSION = 1
SCHEMA = "shot-v1.schema.json"

#: ``UPGRADES[v]`` turns a version-``v`` shot document into version ``v + 1`` (none yet).
UPGRADES: dict[int, Callable[[dict[str, Any]], dict[str, Any]]] = {}


def load_shot_json(path: str | os.PathLike[str]) -> Shot:
    """Read a shot JSON file, or raise :class:`LoadError` with every problem in it."""
    obj = read_json(path, max_bytes=MAX_SHOT_BYTES)
    return shot_from_json(obj, str(path))


def shot_from_json(obj: Any, file: str) -> Shot:
    """Build a :class:`Shot` from parsed JSON, or raise :class:`LoadError` naming ``file``."""
    obj = _checked(obj, file)
    start, end = obj["frame_range"]
    avars: dict[str, Spline | BakedAvar] = {}
    for a in obj["avars"]:
        avars[a["name"]] = _spline(a["spline"]) if "spline" in a else _baked(a["baked"])
    return Shot(
        fps=float(obj["fps"]),
        start=float(start),
        end=float(end),
        character=obj.get("character", ""),
        avars=avars,
        loop=obj.get("loop", False),
        metadata=obj.get("metadata", {}),
        name=obj.get("name", ""),
    )


def _checked(obj: Any, file: str) -> dict[str, Any]:
    """``obj`` (upgraded to the current version) if it is a valid shot document, else
    :class:`LoadError` with every problem in it."""
    obj = check_format_version(obj, file, fmt=FORMAT, current=VERSION, upgrades=UPGRADES)
    view, problems = _schema_view(obj, file)
    problems += schema_problems(view, SCHEMA, file)
    problems += _rule_problems(obj, file)
    if problems:
        raise LoadError(sort_problems(problems, obj))
    return obj


def _number_list_problems(values: list[Any], defname: str, where: list[str | int],
                          file: str) -> list[Problem]:
    """The schema's verdict on each item of a baked list, computed in bulk.

    Same messages as the schema gives, but numpy does the range check: jsonschema
    takes minutes over the millions of samples a baked avar can hold.
    """
    node = load_schema(SCHEMA)["$defs"][defname]
    out: list[Problem] = []
    numeric = np.fromiter((type(v) is float or type(v) is int for v in values), dtype=bool,
                          count=len(values))
    for i in np.flatnonzero(~numeric).tolist():
        out.append(Problem(file, json_path([*where, i]),
                           f"must be a number, got {shown_value(values[i])}"))
    arr = np.array([v if ok else 0.0 for v, ok in zip(values, numeric.tolist(), strict=True)],
                   dtype=float)
    outside = numeric & ~((arr >= node["minimum"]) & (arr <= node["maximum"]))
    for i in np.flatnonzero(outside).tolist():
        out.append(Problem(file, json_path([*where, i]),
                           f"{shown_value(values[i])} is out of range: must be {range_text(node)}"))
    if len(out) > 20:
        out = [*out[:20], Problem(file, json_path(where), f"... and {len(out) - 20} more bad "
                                  "numbers in this list")]
    return out


_KNOT_KEYS = frozenset(("time", "value", "pre_value", "interp", "pre_tangent", "post_tangent"))
_TANGENT_KEYS = frozenset(("width", "slope"))
_INTERPS = ("held", "linear", "curve")


def _in(v: Any, lo: float, hi: float) -> bool:
    return (type(v) is float or type(v) is int) and lo <= v <= hi


def _knot_checker() -> Any:
    """A predicate true only for knots the schema accepts (it may say no to some it accepts)."""
    t_lo, t_hi = TIME.low, TIME.high
    v_lo, v_hi = VALUE.low, VALUE.high
    w_lo, w_hi = TANGENT_WIDTH.low, TANGENT_WIDTH.high

    def tangent_ok(tan: Any) -> bool:
        return (type(tan) is dict and tan.keys() <= _TANGENT_KEYS
                and ("width" not in tan or _in(tan["width"], w_lo, w_hi))
                and ("slope" not in tan or _in(tan["slope"], v_lo, v_hi)))

    def knot_ok(k: Any) -> bool:
        return (type(k) is dict and k.keys() <= _KNOT_KEYS
                and _in(k.get("time"), t_lo, t_hi) and _in(k.get("value"), v_lo, v_hi)
                and ("pre_value" not in k or _in(k["pre_value"], v_lo, v_hi))
                and ("interp" not in k or (type(k["interp"]) is str and k["interp"] in _INTERPS))
                and ("pre_tangent" not in k or tangent_ok(k["pre_tangent"]))
                and ("post_tangent" not in k or tangent_ok(k["post_tangent"])))

    return knot_ok


def _knot_problems(knots: list[Any], where: tuple[str | int, ...], file: str) -> list[Problem]:
    """The schema's problems with each knot, validating only those a quick check doubts.

    A shot can hold hundreds of thousands of knots; jsonschema needs ~50 us for each.
    """
    knot_ok = _knot_checker()
    out: list[Problem] = []
    for k, knot in enumerate(knots):
        if not knot_ok(knot):
            out += schema_problems(knot, SCHEMA, file, definition="knot", prefix=(*where, k))
    return out


_EXTRAP_KEYS = frozenset(("mode", "slope"))
_EXTRAP_MODES = frozenset(m.value for m in ExtrapMode)
_SPLINE_KEYS = frozenset(("pre_extrapolation", "post_extrapolation", "knots"))


def _extrap_ok(e: Any) -> bool:
    return (type(e) is dict and e.keys() <= _EXTRAP_KEYS and type(e.get("mode")) is str
            and e["mode"] in _EXTRAP_MODES
            and ("slope" not in e or (e["mode"] == "sloped"
                                      and _in(e["slope"], VALUE.low, VALUE.high))))


def _avar_ok(a: dict[str, Any]) -> bool:
    """True only for avar entries (knot and sample lists emptied) the schema accepts."""
    if not valid_avar_name(a.get("name")):
        return False
    if a.keys() == {"name", "spline"}:
        sp = a["spline"]
        return (type(sp) is dict and sp.keys() <= _SPLINE_KEYS and sp.get("knots") == []
                and ("pre_extrapolation" not in sp or _extrap_ok(sp["pre_extrapolation"]))
                and ("post_extrapolation" not in sp or _extrap_ok(sp["post_extrapolation"])))
    return (a.keys() == {"name", "baked"} and type(a["baked"]) is dict
            and a["baked"] == {"times": [], "values": []})


def _schema_view(obj: dict[str, Any], file: str) -> tuple[dict[str, Any], list[Problem]]:
    """``obj`` for the schema, and the problems of what it leaves out: knot and sample lists
    are checked in bulk, and each avar entry (its lists emptied) by the schema only when a
    quick check doubts it (a shot may hold tens of thousands of avars, jsonschema needs
    milliseconds for each)."""
    avars = obj.get("avars")
    if not isinstance(avars, list):
        return obj, []
    problems: list[Problem] = []
    view: list[Any] = []
    for i, a in enumerate(avars):
        s = a.get("spline") if isinstance(a, dict) else None
        if isinstance(s, dict) and isinstance(s.get("knots"), list):
            problems += _knot_problems(s["knots"], ("avars", i, "spline", "knots"), file)
            a = {**a, "spline": {**s, "knots": []}}
        b = a.get("baked") if isinstance(a, dict) else None
        if isinstance(b, dict):
            b = dict(b)
            for key, defname in (("times", "time"), ("values", "value")):
                if isinstance(b.get(key), list):
                    problems += _number_list_problems(b[key], defname,
                                                      ["avars", i, "baked", key], file)
                    b[key] = []
            a = {**a, "baked": b}
        if isinstance(a, dict) and _avar_ok(a):
            continue
        problems += schema_problems(a, SCHEMA, file, definition="avar", prefix=("avars", i))
    return {**obj, "avars": view}, problems


def _is_num(v: Any) -> TypeGuard[float]:
    return type(v) is float or type(v) is int


def _rule_problems(obj: dict[str, Any], file: str) -> list[Problem]:
    """The rules the schema cannot express, checked wherever the structure allows."""
    out: list[Problem] = []
    fr = obj.get("frame_range")
    if isinstance(fr, list) and len(fr) == 2 and all(_is_num(v) for v in fr) and fr[0] > fr[1]:
        out.append(Problem(file, "$.frame_range",
                           f"start {fr[0]!r} is after end {fr[1]!r} (start <= end)"))
    avars = obj.get("avars")
    if not isinstance(avars, list):
        return out
    first: dict[str, int] = {}
    for i, a in enumerate(avars):
        if not isinstance(a, dict):
            continue
        name = a.get("name")
        if isinstance(name, str):
            if name in first:
                out.append(Problem(file, f"$.avars[{i}].name",
                                   f"duplicate avar name {name!r} "
                                   f"(first at $.avars[{first[name]}])"))
            else:
                first[name] = i
        spline = a.get("spline")
        if isinstance(spline, dict) and isinstance(spline.get("knots"), list):
            times: list[tuple[int, float]] = [
                (k, kn["time"]) for k, kn in enumerate(spline["knots"])
                if isinstance(kn, dict) and _is_num(kn.get("time"))]
            # Compared in bulk (a spline may hold millions of knots), reported one by one.
            knot_t = np.array([x for _, x in times], dtype=float)
            for j in np.flatnonzero(~(knot_t[1:] > knot_t[:-1])).tolist():
                (_, t0), (k, t1) = times[j], times[j + 1]
                out.append(Problem(file, f"$.avars[{i}].spline.knots[{k}].time",
                                   f"knot times must increase strictly ({t1!r} after {t0!r})"))
        baked = a.get("baked")
        if isinstance(baked, dict):
            t, v = baked.get("times"), baked.get("values")
            if isinstance(t, list) and isinstance(v, list) and len(t) != len(v):
                out.append(Problem(file, f"$.avars[{i}].baked.values",
                                   f"{len(v)} values for {len(t)} times (need one value per time)"))
            if isinstance(t, list) and all(_is_num(x) for x in t) and len(t) > 1:
                bad = np.flatnonzero(np.diff(np.asarray(t, dtype=float)) <= 0)
                out.extend(Problem(file, json_path(["avars", i, "baked", "times", int(j) + 1]),
                                   f"sample times must increase strictly "
                                   f"({t[j + 1]!r} after {t[j]!r})") for j in bad[:20])
                if bad.size > 20:
                    out.append(Problem(file, f"$.avars[{i}].baked.times",
                                       f"... and {bad.size - 20} more times out of order"))
    return out


def _extrap(obj: dict[str, Any] | None) -> Extrapolation:
    if obj is None:
        return Extrapolation()
    return Extrapolation(ExtrapMode(obj["mode"]), float(obj.get("slope", 0.0)))


def _spline(obj: dict[str, Any]) -> Spline:
    # Columns, not Knot objects: a shot may hold millions of knots, and the engine works on
    # the columns anyway.  One pass over the knots; NaN (never in a file) marks no pre-value.
    knots = obj["knots"]
    codes = {i.value: float(INTERP_CODES.index(i)) for i in Interp}
    none: dict[str, float] = {}
    nan = float("nan")
    rows = np.array(
        [(k["time"], k["value"], k.get("pre_value", nan), codes[k.get("interp", "curve")],
          (pre := k.get("pre_tangent", none)).get("width", 0.0), pre.get("slope", 0.0),
          (post := k.get("post_tangent", none)).get("width", 0.0), post.get("slope", 0.0))
         for k in knots], dtype=float).reshape(len(knots), 8)
    time, value, pre_value, interp, pw, ps, qw, qs = (np.ascontiguousarray(c) for c in rows.T)
    dual = ~np.isnan(pre_value)
    pre_value = np.where(dual, pre_value, value)
    return Spline.from_columns(
        KnotColumns.adopt(time, value, pre_value, dual, interp.astype(np.int8), pw, ps, qw, qs),
        _extrap(obj.get("pre_extrapolation")), _extrap(obj.get("post_extrapolation")))


def _baked(obj: dict[str, Any]) -> BakedAvar:
    return BakedAvar(np.asarray(obj["times"], dtype=float), np.asarray(obj["values"], dtype=float))


# ---------------------------------------------------------------- writing


def _extrap_json(e: Extrapolation) -> dict[str, Any]:
    mode = ExtrapMode(e.mode)
    out: dict[str, Any] = {"mode": mode.value}
    if mode is ExtrapMode.SLOPED:
        out["slope"] = float(e.slope)
    return out


def spline_to_json(spline: Spline) -> dict[str, Any]:
    """The ``spline`` object of an avar entry."""
    c = spline.columns
    names = [INTERP_CODES[i].value for i in range(len(INTERP_CODES))]
    knots = []
    for t, v, pv, dual, code, pw, ps, qw, qs in zip(
            c.time.tolist(), c.value.tolist(), c.pre_value.tolist(), c.dual.tolist(),
            c.interp.tolist(), c.pre_tan_width.tolist(), c.pre_tan_slope.tolist(),
            c.post_tan_width.tolist(), c.post_tan_slope.tolist(), strict=True):
        knot: dict[str, Any] = {"time": t, "value": v}
        if dual:
            knot["pre_value"] = pv
        knot["interp"] = names[code]
        knot["pre_tangent"] = {"width": pw, "slope": ps}
        knot["post_tangent"] = {"width": qw, "slope": qs}
        knots.append(knot)
    return {
        "pre_extrapolation": _extrap_json(spline.pre_extrap),
        "post_extrapolation": _extrap_json(spline.post_extrap),
        "knots": knots,
    }


def shot_to_json(shot: Shot, *, lists: bool = True) -> dict[str, Any]:
    """The JSON document of ``shot``, keys in the documented order (without ``lists``, every
    knot and sample list is left empty)."""
    avars = []
    for name, avar in shot.avars.items():
        if isinstance(avar, BakedAvar):
            avars.append({"name": name, "baked": {
                "times": avar.times.tolist() if lists else [],
                "values": avar.values.tolist() if lists else []}})
        elif lists:
            avars.append({"name": name, "spline": spline_to_json(avar)})
        else:
            avars.append({"name": name, "spline": {
                "pre_extrapolation": _extrap_json(avar.pre_extrap),
                "post_extrapolation": _extrap_json(avar.post_extrap), "knots": []}})
    return {
        "format": FORMAT,
        "version": VERSION,
        "name": shot.name,
        "character": shot.character,
        "fps": float(shot.fps),
        "frame_range": [float(shot.start), float(shot.end)],
        "loop": bool(shot.loop),
        "avars": avars,
        "metadata": shot.metadata,
    }


def dump_shot(shot: Shot) -> str:
    """The canonical file text of ``shot`` (what :func:`save_shot_json` writes)."""
    return format_json(shot_to_json(shot))


def check_loadable_shot(document: dict[str, Any], path: str | os.PathLike[str]) -> None:
    """Raise ``ValueError`` (naming the range or rule) unless the loader would accept
    ``document``: a save never writes a file the editor cannot open again."""
    try:
        _checked(document, str(path))
    except LoadError as exc:
        raise ValueError(f"{path}: not saved, the shot could not be opened again: "
                         f"{exc.summary()}") from None


def check_shot(shot: Shot, path: str | os.PathLike[str]) -> None:
    """Raise ``ValueError`` (naming the range or rule) unless the loader would accept ``shot``
    saved as JSON: the document without its knot and sample lists is checked as the loader
    checks it, and the lists, whose rules are ranges and increasing times (which splines
    and baked avars keep), in bulk on their columns."""
    check_loadable_shot(shot_to_json(shot, lists=False), path)
    avars = list(shot.avars.values())
    splines = [(i, a.columns) for i, a in enumerate(avars) if isinstance(a, Spline)]
    baked = [(i, a) for i, a in enumerate(avars) if isinstance(a, BakedAvar)]
    fields: list[tuple[list[str | int], list[np.ndarray], Any, list[int]]] = [
        (["spline", "knots", *key.split(".")], [get(c) for _, c in splines], allowed,
         [i for i, _ in splines])
        for key, get, allowed in (
            ("time", lambda c: c.time, TIME), ("value", lambda c: c.value, VALUE),
            ("pre_value", lambda c: np.where(c.dual, c.pre_value, 0.0), VALUE),
            ("pre_tangent.width", lambda c: c.pre_tan_width, TANGENT_WIDTH),
            ("pre_tangent.slope", lambda c: c.pre_tan_slope, VALUE),
            ("post_tangent.width", lambda c: c.post_tan_width, TANGENT_WIDTH),
            ("post_tangent.slope", lambda c: c.post_tan_slope, VALUE))]
    fields += [(["baked", key], [getattr(a, key) for _, a in baked], allowed,
                [i for i, _ in baked])
               for key, allowed in (("times", TIME), ("values", VALUE))]
    problems: list[Problem] = []
    # Every avar's column of a field in one array: a shot may hold 85,000 avars.
    for where, columns, allowed, owners in fields:
        if not columns:
            continue
        every = np.concatenate(columns)
        bad = np.flatnonzero(~((every >= allowed.low) & (every <= allowed.high)))
        if not bad.size:
            continue
        starts = np.cumsum([0] + [c.size for c in columns])
        for j in np.unique(np.searchsorted(starts, bad, side="right") - 1)[:20].tolist():
            k = int(bad[np.searchsorted(bad, starts[j])] - starts[j])
            value = float(columns[j][k])
            at = json_path(["avars", owners[j], *where[:2], k, *where[2:]])
            problems.append(Problem(str(path), at, "every number must be finite"
                                    if not np.isfinite(value) else
                                    f"{shown_value(value)} is out of range: must be "
                                    f"{allowed.text()}"))
    if problems:
        raise ValueError(f"{path}: not saved, the shot could not be opened again: "
                         f"{LoadError(sort_problems(problems, {})).summary()}")


#: The shortest line a knot can take in a shot file (its indentation and comma included).
_LEAST_KNOT_BYTES = len('          {"time": 0.0, "value": 0.0, "interp": "held", "pre_tangent": '
                        '{"width": 0.0, "slope": 0.0}, "post_tangent": {"width": 0.0, '
                        '"slope": 0.0}},\n')


def save_shot_json(shot: Shot, path: str | os.PathLike[str]) -> None:
    """Write ``shot`` as JSON to ``path`` atomically.

    Raises ``ValueError`` (writing nothing) when the file could not be opened again: a
    value outside the format's ranges, or over the 50 MB a shot JSON may have (``.usdc``
    has no such limit).
    """
    splines = [a for a in shot.avars.values() if isinstance(a, Spline)]
    samples = sum(a.times.size for a in shot.avars.values() if isinstance(a, BakedAvar))
    # Every knot takes at least a line of JSON, every sample two numbers: a shot that cannot
    # fit is refused before it is written out in memory (a recipe of 85,000 targets makes
    # hundreds of megabytes).
    least = sum(a.knot_count for a in splines) * _LEAST_KNOT_BYTES + samples * 10
    if least > MAX_SHOT_BYTES:
        raise ValueError(f"{path}: this shot is over {least / 2**20:.0f} MB as JSON, over the "
                         f"{MAX_SHOT_BYTES // 2**20} MB a shot file may have; save it as .usdc")
    check_shot(shot, path)
    data = format_json(shot_to_json(shot)).encode("utf-8")
    if len(data) > MAX_SHOT_BYTES:
        raise ValueError(f"{path}: this shot is {len(data) / 2**20:.1f} MB as JSON, over the "
                         f"{MAX_SHOT_BYTES // 2**20} MB a shot file may have; save it as .usdc")
    atomic_write_bytes(path, data)
