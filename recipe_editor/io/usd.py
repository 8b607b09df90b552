"""Shots as OpenUSD stages (``.usda``, ``.usdc``, ``.usd``).

Avar ``spine3.rz`` is the double attribute ``rz`` on prim ``<default prim>/spine3``;
``fins/left.ry`` is ``ry`` on ``<default prim>/fins/left``. A keyframed avar is an
attribute spline (``Ts``, knot for knot), a baked one time samples. The stage's
``timeCodesPerSecond`` is the frame rate and its start/end time codes the frame
range. Everything else a shot holds (name, character, loop, avar order, metadata)
goes in the layer's ``customLayerData["recipe_editor"]`` so JSON -> USD -> JSON
is lossless; a stage written by another tool reads without it.

Joint names USD prim names cannot hold (``Ear2.L``) are escaped reversibly by
:func:`joint_to_prim_name` (see ``docs/shot-format.md``).
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from recipe_editor.core.rig import Rig
from recipe_editor.core.shot import BakedAvar, Shot
from recipe_editor.core.ts import INTERP_CODES, Interp, Spline
from recipe_editor.io.atomic import atomic_write_via
from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.io.usd_stack import LayerStack, LayerUse, first_line, tf_error_messages

#: Key of our dictionary in the layer's customLayerData.
CUSTOM_KEY = "recipe_editor"
#: customData of an attribute holding a spline without knots (its JSON, as in a shot file).
EMPTY_SPLINE_KEY = f"{CUSTOM_KEY}:empty_spline"
#: Default prim name when the shot has no (nameable) character.
FALLBACK_ROOT = "character"

_ESCAPE = re.compile(r"_x([0-9A-F]{4}|[0-9A-F]{6})_")
_PLAIN = re.compile(r"[A-Za-z0-9_]")
#: A name no character of which is escaped (unless it holds ``_x``, which may start an escape).
_PLAIN_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def joint_to_prim_name(joint: str) -> str:
    """A valid USD prim name for one joint-path segment; :func:`prim_name_to_joint` undoes it.

    Letters, digits and ``_`` stay as they are; any other character (and a leading
    digit) becomes ``_xHHHH_`` (its code point in 4 or 6 upper-case hex digits), so
    ``Ear2.L`` -> ``Ear2_x002E_L``. An ``_`` that already starts such a sequence is
    itself escaped (``_x005F_``) so the mapping is one-to-one.
    """
    if not joint:
        raise ValueError("an empty joint name has no USD prim name")
    if _PLAIN_NAME.fullmatch(joint) and "_x" not in joint:
        return joint
    out = []
    for i, ch in enumerate(joint):
        if (ch == "_" and _ESCAPE.match(joint, i)) or not _PLAIN.fullmatch(ch) or (
                i == 0 and ch.isdigit()):
            cp = ord(ch)
            out.append(f"_x{cp:04X}_" if cp <= 0xFFFF else f"_x{cp:06X}_")
        else:
            out.append(ch)
    return "".join(out)


def prim_name_to_joint(prim_name: str) -> str:
    """The joint name :func:`joint_to_prim_name` made ``prim_name`` from."""
    return _ESCAPE.sub(lambda m: chr(int(m.group(1), 16)), prim_name)


def _split_avar(name: str) -> tuple[list[str], str]:
    joint, dot, attr = name.rpartition(".")
    if not dot or not joint or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", attr):
        raise ValueError(f"avar {name!r} is not of the form joint.attr or group/joint.attr")
    segments = joint.split("/")
    if any(not s for s in segments):
        raise ValueError(f"avar {name!r} has an empty joint path segment")
    return segments, attr


# ---------------------------------------------------------------- writing


#: The layouts :func:`write_usd` writes (``docs/spec/interchange.md`` §2, §3).
LAYOUTS = ("joints", "skel", "avars")


def write_usd(shot: Shot, path: str | os.PathLike[str], *, layout: str | None = None,
              rig: Rig | None = None) -> None:
    """Write ``shot`` as an OpenUSD stage, format by extension, atomically.

    ``layout`` is ``"joints"`` (the joint layout: nested ``Xform`` joints whose xform ops
    carry the avars), ``"skel"`` (UsdSkel sampled per frame, the rig's skin bound, the
    avars kept beside it) or ``"avars"`` (one attribute per avar); ``None`` picks ``"joints"``
    when the shot has a rig (``rig``, else the bundled rig its ``character`` names) and
    ``"avars"`` otherwise. Raises
    ``ValueError`` for an avar name that is not ``joint.attr``, a layout that needs a rig
    without one, or a shot the readers would refuse (a value outside the format's ranges),
    writing nothing.
    """
    from recipe_editor.io.shot_json import check_shot

    if layout is not None and layout not in LAYOUTS:
        raise ValueError(f"unknown USD layout {layout!r}; expected one of {', '.join(LAYOUTS)}")
    check_shot(shot, path)
    if layout != "avars" and rig is None:
        from recipe_editor.io.rig_json import find_rig

        rig = find_rig(shot.character)
    if layout is None:
        layout = "avars" if rig is None else "joints"
    if rig is None and layout != "avars":
        raise ValueError(f"the {layout!r} USD layout needs the shot's rig, and shot character "
                         f"{shot.character!r} names none")
    suffix = Path(path).suffix.lower()
    layer, root = new_shot_layer(shot, suffix)
    if rig is not None and layout == "joints":
        from recipe_editor.io.usd_layout import write_joint_layout

        write_joint_layout(layer, root, shot, rig)
    elif rig is not None and layout == "skel":
        from recipe_editor.io.usd_skel_layout import write_skel_layout

        write_skel_layout(layer, root, shot, rig)
    else:
        author_avars(layer, root.path, shot.avars.items())
    set_layer_data(layer, shot, layout)
    atomic_write_via(path, lambda tmp: _export(layer, tmp), suffix=suffix)


def new_shot_layer(shot: Shot, suffix: str) -> tuple[Any, Any]:
    """An anonymous layer timed as ``shot`` and the spec of its default prim (the character).

    Shots are authored on the layer (``Sdf``) rather than through a stage: a stage recomposes
    on every edit, which made writing tens of thousands of avars take minutes.
    """
    from pxr import Sdf

    layer = Sdf.Layer.CreateAnonymous(f"shot{suffix}")
    root_name = joint_to_prim_name(shot.character) if shot.character else FALLBACK_ROOT
    root = Sdf.PrimSpec(layer, root_name, Sdf.SpecifierDef)
    layer.defaultPrim = root_name
    layer.timeCodesPerSecond = float(shot.fps)
    layer.framesPerSecond = float(shot.fps)
    layer.startTimeCode = float(shot.start)
    layer.endTimeCode = float(shot.end)
    return layer, root


def avar_prim_path(root_path: Any, name: str) -> tuple[Any, str]:
    """Where the version-1 layout keeps avar ``name``: its prim path and attribute name."""
    segments, attr_name = _split_avar(name)
    prim_path = root_path
    for seg in segments:
        prim_path = prim_path.AppendChild(joint_to_prim_name(seg))
    return prim_path, attr_name


def define_prim_spec(layer: Any, path: Any, known: dict[Any, Any] | None = None) -> Any:
    """The prim spec at ``path`` in ``layer``, defined (``def``, typeless) with every missing
    ancestor, as ``Usd.Stage.DefinePrim`` would; ``known`` remembers the specs found or made
    (it saves a layer look-up for each avar of the same joint)."""
    from pxr import Sdf

    known = {} if known is None else known
    spec = known.get(path) or layer.GetPrimAtPath(path)
    if not spec:
        parent = define_prim_spec(layer, path.GetParentPath(), known)
        spec = Sdf.PrimSpec(parent, path.name, Sdf.SpecifierDef)
    known[path] = spec
    return spec


def author_avars(layer: Any, root_path: Any, avars: Iterable[tuple[str, Spline | BakedAvar]]
                 ) -> None:
    """Each avar as a custom ``double`` attribute under ``root_path`` (version-1 layout),
    in one change block: the cost grows linearly with avars and knots."""
    from pxr import Sdf

    double, varying = Sdf.ValueTypeNames.Double, Sdf.VariabilityVarying
    known: dict[Any, Any] = {}
    with Sdf.ChangeBlock():
        for name, avar in avars:
            prim_path, attr_name = avar_prim_path(root_path, name)
            prim = define_prim_spec(layer, prim_path, known)
            author_avar(Sdf.AttributeSpec(prim, attr_name, double, varying, True), avar)


def author_avar(attr: Any, avar: Spline | BakedAvar) -> None:
    """``avar`` on attribute spec ``attr`` (a ``double``): a spline knot for knot, or time
    samples."""
    from recipe_editor.io.ts_convert import to_ts

    if isinstance(avar, BakedAvar):
        layer, attr_path = attr.layer, attr.path
        values = (avar.values + 0.0).tolist()  # a negative zero is written as 0
        for t, v in zip((avar.times + 0.0).tolist(), values, strict=True):
            layer.SetTimeSample(attr_path, t, v)
    elif not avar.knot_count:
        # OpenUSD before 26 cannot parse the text of a spline without knots (Blender 5.0
        # ships 25.08): keep what the spline holds, its extrapolation, in customData.
        from recipe_editor.io.shot_json import spline_to_json

        attr.customData = _custom_data(EMPTY_SPLINE_KEY, json.dumps(spline_to_json(avar)))
    else:
        attr.SetSpline(to_ts(avar))
        hidden = _hidden_tangents(avar)
        if hidden:
            attr.customData = _custom_data(f"{CUSTOM_KEY}:tangents", json.dumps(hidden))


def _custom_data(key: str, value: str) -> dict[str, Any]:
    """``customData`` holding only ``value`` at ``key``, its ``:`` nesting dictionaries as in
    ``Usd.Object.SetCustomDataByKey`` (and ``GetCustomDataByKey``, which reads it)."""
    *outer, last = key.split(":")
    data: dict[str, Any] = {last: value}
    for name in reversed(outer):
        data = {name: data}
    return data


def set_layer_data(layer: Any, shot: Shot, layout: str) -> None:
    """What a shot holds beyond its avars, in ``customLayerData`` (name, loop, order, ...)."""
    from pxr import Vt

    layer.customLayerData = {CUSTOM_KEY: {
        "format": "animation-shot",
        "version": 1,
        "layout": layout,
        "name": shot.name,
        "character": shot.character,
        "loop": bool(shot.loop),
        "avars": Vt.StringArray(list(shot.avars)),
        "metadata_json": json.dumps(shot.metadata, ensure_ascii=False, allow_nan=False),
    }}


def _export(layer: Any, tmp: str) -> None:
    """``layer.Export(tmp)``; a failure is one ``OSError`` summarising OpenUSD's diagnostics.

    A full disk makes OpenUSD post an error per buffer it could not flush (thousands for a
    big shot), all in one exception: they are counted and the first is quoted, never dumped.
    """
    from pxr import Tf

    # Exporting splines warns about deprecated inner loops (which we never author) and
    # about the crate version splines need; neither is the user's concern.
    errors: list[str] = []
    with Tf.DiagnosticTrap() as trap:
        try:
            ok = layer.Export(tmp)
        except Tf.ErrorException as exc:
            ok, errors = False, tf_error_messages(exc)
        finally:
            trap.Clear()
    if ok:
        return
    if not errors:
        raise OSError(errno.EIO, "OpenUSD could not write the file")
    # The cause (ENOSPC, EACCES...) is in the first error; the rest are its consequences.
    first = errors[0].removeprefix("Error occurred writing file: ")
    code = next((c for c, text in ((errno.ENOSPC, "No space left"), (errno.EFBIG, "too large"),
                                   (errno.EDQUOT, "quota"), (errno.EACCES, "ermission denied"))
                 if text in first), errno.EIO)
    more = f" (OpenUSD reported {len(errors)} errors)" if len(errors) > 1 else ""
    raise OSError(code, f"{first}{more}")


_CURVE_CODE = INTERP_CODES.index(Interp.CURVE)


def _hidden_tangents(spline: Spline) -> list[list[Any]]:
    """Tangents ``.usda`` text drops (those of non-curve segments), to keep them anyway.

    Ts does not evaluate them, but an animator who flips a segment back to curve
    expects the old tangent back; each entry is ``[time, "pre"|"post", width, slope]``.
    """
    c = spline.columns
    curve = c.interp == _CURVE_CODE
    if curve.all():  # the common case, and one test for it: every segment is a curve
        return []
    after_curve = np.concatenate([[True], curve[:-1]])
    pre = ~after_curve & ((c.pre_tan_width != 0) | (c.pre_tan_slope != 0))
    post = ~curve & ((c.post_tan_width != 0) | (c.post_tan_slope != 0))
    out: list[list[Any]] = []
    for i in np.flatnonzero(pre | post).tolist():
        if pre[i]:
            out.append([float(c.time[i]), "pre", float(c.pre_tan_width[i]),
                        float(c.pre_tan_slope[i])])
        if post[i]:
            out.append([float(c.time[i]), "post", float(c.post_tan_width[i]),
                        float(c.post_tan_slope[i])])
    return out


def _restore_tangents(spline: Spline, hidden: Any) -> Spline:
    """``spline`` with the tangents :func:`_hidden_tangents` saved put back where Ts lost them."""
    if not isinstance(hidden, list):
        raise ValueError("saved tangents are not a list")
    knots = list(spline.knots)
    index = {k.time: i for i, k in enumerate(knots)}
    for entry in hidden:
        t, side, width, slope = entry
        i = index.get(float(t))
        if i is None or side not in ("pre", "post"):
            raise ValueError(f"saved tangent {entry!r} matches no knot")
        k = knots[i]
        if side == "pre" and not (k.pre_tan_width or k.pre_tan_slope):
            knots[i] = k.with_(pre_tan_width=float(width), pre_tan_slope=float(slope))
        elif side == "post" and not (k.post_tan_width or k.post_tan_slope):
            knots[i] = k.with_(post_tan_width=float(width), post_tan_slope=float(slope))
    return spline.with_knots(knots)


# ---------------------------------------------------------------- reading


def read_usd(path: str | os.PathLike[str]) -> Shot:
    """Read a shot from an OpenUSD file, or raise :class:`LoadError` with every problem."""
    return read_usd_layers(path)[0]


def read_usd_layers(path: str | os.PathLike[str]) -> tuple[Shot, list[LayerUse]]:
    """The shot in an OpenUSD file and every layer its stage read (the file itself first).

    Every layer is checked before OpenUSD reads it (:mod:`recipe_editor.io.usd_stack`);
    raises :class:`LoadError` with every problem.
    """
    from pxr import Tf, Ts

    # Ts warns on reading splines about deprecated features (inner loops); errors
    # still raise and become Problems. The crate reader re-authors knots under the
    # current anti-regression mode, which would shorten wide tangents: read them as stored.
    # A damaged .usdc opens, then fails when a value is unpacked: Tf posts an error (which the
    # trap raises on exit) or hands Python a string that is not UTF-8.
    try:
        with Tf.DiagnosticTrap() as trap, \
                Ts.AntiRegressionAuthoringSelector(Ts.AntiRegressionNone):
            try:
                return _read_usd(path)
            finally:
                trap.ClearWarnings()
                trap.ClearStatuses()
    except Tf.ErrorException as exc:
        raise LoadError(Problem(str(path), "", f"damaged OpenUSD data: {first_line(exc)}")
                        ) from None
    except UnicodeDecodeError:
        raise LoadError(Problem(str(path), "", "damaged OpenUSD data: a name or string in it "
                                "is not UTF-8 text")) from None


def _read_usd(path: str | os.PathLike[str]) -> tuple[Shot, list[LayerUse]]:
    file = str(path)
    p = Path(path)
    stage, uses = open_checked_stage_layers(path)
    root = stage.GetDefaultPrim()
    if not root or not root.IsValid():
        raise LoadError(Problem(file, "", "the stage has no default prim (the shot's avars "
                                "live under it; set defaultPrim in the layer metadata)"))
    problems: list[Problem] = []
    info = _custom_info(stage, file, problems)
    from recipe_editor.io.usd_layout import collect_layout_avars

    found = collect_layout_avars(root, file, problems)
    order = info.get("avars")
    avars: dict[str, Spline | BakedAvar] = {}
    if order is not None:
        for name in order:
            if name in found:
                avars[name] = found.pop(name)
            else:
                problems.append(Problem(file, "", f"avar {name!r} is listed in customLayerData "
                                        "but its attribute is missing"))
    avars.update(found)
    if problems:
        raise LoadError(problems)
    fps = float(stage.GetTimeCodesPerSecond())
    if not 0 < fps <= 1000:
        problems.append(Problem(file, "", f"timeCodesPerSecond {fps!r} is out of range: "
                                "must be in (0, 1000]"))
    start, end = float(stage.GetStartTimeCode()), float(stage.GetEndTimeCode())
    if not stage.HasAuthoredTimeCodeRange():
        start, end = _range_of(avars)
    for label, t in (("startTimeCode", start), ("endTimeCode", end)):
        bad = _out_of_range(label, [t], "time")
        if bad:
            problems.append(Problem(file, "", bad))
    if start > end:
        problems.append(Problem(file, "", f"startTimeCode {start!r} is after "
                                f"endTimeCode {end!r}"))
    if problems:
        raise LoadError(problems)
    shot = Shot(fps=fps, start=start, end=end,
                character=info.get("character", prim_name_to_joint(root.GetName())),
                avars=avars, loop=bool(info.get("loop", False)),
                metadata=info.get("metadata", {}), name=info.get("name", p.stem))
    return shot, uses


def open_checked_stage(path: str | os.PathLike[str]) -> Any:
    """The stage in ``path``, composed only from layers each checked first (missing, not a
    regular file, over the shot size limit counting every layer, an arc that does not
    resolve, a crate that crashes OpenUSD: :mod:`recipe_editor.io.usd_stack`), or
    :class:`LoadError` with every problem."""
    return open_checked_stage_layers(path)[0]


def open_checked_stage_layers(path: str | os.PathLike[str]) -> tuple[Any, list[LayerUse]]:
    """:func:`open_checked_stage` and every layer the stage read (``path`` itself first);
    inside :func:`sharing_checked_stages`, the stage an earlier call composed."""
    shared: dict[str, tuple[Any, list[LayerUse]]] | None = getattr(_SHARING, "stages", None)
    key = os.path.realpath(path)
    if shared is not None and key in shared:
        # Sharing keeps knots as stored: a crate's are unpacked (and de-regressed under the
        # authoring mode in force) when read, which read_usd does under its own mode.
        return shared[key]
    layers = LayerStack(str(path))
    uses = layers.check()
    result = layers.compose(), uses
    if shared is not None:
        shared[key] = result
    return result


#: The stages of the :func:`sharing_checked_stages` block the thread is in, by real path.
_SHARING = threading.local()


@contextlib.contextmanager
def sharing_checked_stages() -> Iterator[None]:
    """Within the block every OpenUSD file is checked and composed once: asking whether it
    is a UsdSkel character, reading its shot and its rig share one stage instead of each
    reading the file again. Blocks nest (the outermost one holds the stages)."""
    if getattr(_SHARING, "stages", None) is not None:
        yield
        return
    _SHARING.stages = {}
    try:
        yield
    finally:
        _SHARING.stages = None


def _custom_info(stage: Any, file: str, problems: list[Problem]) -> dict[str, Any]:
    data = stage.GetRootLayer().customLayerData.get(CUSTOM_KEY)
    if data is None:
        return {}
    if not isinstance(data, dict):
        problems.append(Problem(file, "", f"customLayerData[{CUSTOM_KEY!r}] is not a dictionary"))
        return {}
    info: dict[str, Any] = {}
    for key in ("name", "character"):
        if key in data:
            if isinstance(data[key], str):
                info[key] = data[key]
            else:
                problems.append(Problem(file, "", f"customLayerData {key!r} is not a string"))
    if "loop" in data:
        info["loop"] = bool(data["loop"])
    if "avars" in data:
        info["avars"] = [str(n) for n in data["avars"]]
    if "metadata_json" in data:
        try:
            meta = json.loads(str(data["metadata_json"]), parse_constant=_refuse_constant)
        except (json.JSONDecodeError, ValueError) as exc:
            problems.append(Problem(file, "", f"customLayerData metadata_json is not JSON: {exc}"))
        else:
            from recipe_editor.io.jsonload import surrogate_problems

            bad = surrogate_problems(meta, file)
            if bad:
                problems.extend(Problem(file, "", f"customLayerData metadata_json "
                                        f"{p.path}: {p.message}") for p in bad)
            elif isinstance(meta, dict):
                info["metadata"] = meta
            else:
                problems.append(Problem(file, "", "customLayerData metadata_json is not an object"))
    return info


def _refuse_constant(token: str) -> Any:
    raise ValueError(f"{token} is not allowed (every number must be finite)")


def collect_avars_under(root: Any, file: str, problems: list[Problem]
                        ) -> dict[str, Spline | BakedAvar]:
    """Every avar under ``root`` (version-1 layout): attributes holding a spline, time
    samples, or declared double, named by their prim's path below ``root``."""
    from pxr import Usd

    found: dict[str, Spline | BakedAvar] = {}
    root_path = root.GetPath()
    for prim in Usd.PrimRange(root):
        if prim == root:
            continue
        rel = prim.GetPath().MakeRelativePath(root_path).pathString.split("/")
        joint = "/".join(prim_name_to_joint(s) for s in rel)
        collect_attributes(prim, joint, file, problems, found)
    return found


def collect_attributes(prim: Any, joint: str, file: str, problems: list[Problem],
                       found: dict[str, Spline | BakedAvar], *, custom_only: bool = False) -> None:
    """The avars ``prim``'s own attributes hold (version-1 rules) into ``found`` as ``joint.attr``;
    ``custom_only`` leaves out schema attributes (a joint's xform ops)."""
    for attr in prim.GetAuthoredAttributes():
        if custom_only and not attr.IsCustom():
            continue
        if not attr.HasSpline() and attr.GetNumTimeSamples() == 0 and not (
                attr.IsCustom() and str(attr.GetTypeName()) == "double"):
            continue
        avar = read_avar(attr, file, problems)
        if avar is not None:
            found[f"{joint}.{attr.GetName()}"] = avar


def read_avar(attr: Any, file: str, problems: list[Problem]) -> Spline | BakedAvar | None:
    """The avar ``attr`` holds (its spline, else its time samples), or ``None`` with a problem."""
    from recipe_editor.io.ts_convert import from_ts

    where = str(attr.GetPath())
    type_name = str(attr.GetTypeName())
    if type_name != "double":
        problems.append(Problem(file, where, f"attribute is {type_name}; an avar must be "
                                "a double"))
        return None
    empty = attr.GetCustomDataByKey(EMPTY_SPLINE_KEY)
    if empty is not None and not attr.HasSpline():
        from recipe_editor.io.shot_json import _spline as spline_from_json

        try:
            obj = json.loads(str(empty))
            return spline_from_json({**obj, "knots": []})
        except (ValueError, TypeError, KeyError, AttributeError) as exc:
            problems.append(Problem(file, where, f"{EMPTY_SPLINE_KEY} cannot be read: {exc}"))
            return None
    if attr.HasSpline():
        try:
            spline = from_ts(attr.GetSpline())
            hidden = attr.GetCustomDataByKey(f"{CUSTOM_KEY}:tangents")
            if hidden is not None:
                spline = _restore_tangents(spline, json.loads(str(hidden)))
        except (ValueError, TypeError, OverflowError) as exc:
            problems.append(Problem(file, where, f"spline cannot be read: {exc}"))
            return None
        bad = _spline_out_of_range(spline)
        if bad:
            problems.append(Problem(file, where, bad))
            return None
        return spline
    times = np.asarray(attr.GetTimeSamples(), dtype=float)
    values = np.asarray([attr.Get(t) for t in times.tolist()], dtype=float)
    if not np.all(np.isfinite(values)):
        problems.append(Problem(file, where, "a time sample is not a finite number"))
        return None
    bad = (_out_of_range("sample time", times, "time")
           or _out_of_range("sample value", values, "value"))
    if bad:
        problems.append(Problem(file, where, bad))
        return None
    return BakedAvar(times, values)


def _out_of_range(label: str, values: Any, defname: str) -> str | None:
    """A message for the first of ``values`` outside the shot schema's ``$defs/<defname>``
    range (NaN and infinities included), or ``None``: USD holds what JSON would refuse."""
    from recipe_editor.io.jsonload import load_schema, range_text

    node = load_schema("shot-v1.schema.json")["$defs"][defname]
    arr = np.asarray(values, dtype=float).reshape(-1)
    bad = np.flatnonzero(~((arr >= node["minimum"]) & (arr <= node["maximum"])))
    if bad.size == 0:
        return None
    return f"{label} {float(arr[bad[0]])!r} is out of range: must be {range_text(node)}"


def _spline_out_of_range(spline: Spline) -> str | None:
    """The first knot or extrapolation number of ``spline`` a shot JSON file could not hold."""
    from recipe_editor.core.ts import ExtrapMode

    ks = spline.knots
    slopes = [e.slope for e in (spline.pre_extrap, spline.post_extrap)
              if e.mode is ExtrapMode.SLOPED]
    return (_out_of_range("knot time", [k.time for k in ks], "time")
            or _out_of_range("knot value", [k.value for k in ks]
                             + [k.pre_value for k in ks if k.pre_value is not None], "value")
            or _out_of_range("tangent slope", [s for k in ks for s in (k.pre_tan_slope,
                                                                       k.post_tan_slope)], "value")
            or _out_of_range("tangent width", [w for k in ks for w in (k.pre_tan_width,
                                                                       k.post_tan_width)], "width")
            or _out_of_range("extrapolation slope", slopes, "value"))


def _range_of(avars: dict[str, Spline | BakedAvar]) -> tuple[float, float]:
    times = [t for a in avars.values()
             for t in (a.times.tolist() if isinstance(a, BakedAvar) else [k.time for k in a.knots])]
    return (min(times), max(times)) if times else (0.0, 0.0)
