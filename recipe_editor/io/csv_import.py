"""Import per-frame joint curves from CSV as a shot of baked avars.

The format is the one of the real-animation data set (``tests/data/real-chains``):
a header ``frame,<avar>,<avar>,...`` and one row of numbers per frame, with
strictly increasing frames.  Each column becomes a baked avar named by its
header, e.g. ``Tail3.rz`` or ``Ear2.L.rx``.  A joint name may hold a dot
(``Ear2.L``): the avar name splits at its *last* dot into joint and attribute,
and only when the shot is written to OpenUSD is the joint escaped into a valid
prim name (``Ear2_x002E_L``, see ``recipe_editor.io.usd.joint_to_prim_name``).

Frame rate, loop flag and character come from the arguments, else from a
``manifest.json`` beside the file (its ``files`` entry for this file: ``fps``,
``loop``, ``asset``), else 24 fps, not looping, no character.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from recipe_editor.core.shot import Avar, BakedAvar, Shot
from recipe_editor.io.errors import LoadError, Problem

#: A CSV larger than this is refused before it is parsed.
MAX_CSV_BYTES = 64 * 1024 * 1024
#: Frame rate when neither the caller nor a manifest gives one.
DEFAULT_FPS = 24.0
#: At most this many problems are reported for one file.
MAX_PROBLEMS = 20

_AVAR = re.compile(r"[^.\s][^\s]*\.[A-Za-z_][A-Za-z0-9_]*")


def manifest_entry(path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The ``manifest.json`` entry describing ``path`` (same folder), or ``None``."""
    p = Path(path)
    manifest = p.parent / "manifest.json"
    if not manifest.is_file():
        return None
    try:
        obj = json.loads(manifest.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise LoadError(Problem(str(manifest), "", f"cannot read the manifest: {exc}")) from None
    files = obj.get("files") if isinstance(obj, dict) else None
    if not isinstance(files, list):
        return None
    for i, entry in enumerate(files):
        if isinstance(entry, dict) and entry.get("file") == p.name:
            return _checked_entry(entry, str(manifest), i)
    return None


def _checked_entry(entry: dict[str, Any], file: str, i: int) -> dict[str, Any]:
    where = f"$.files[{i}]"
    fps = entry.get("fps")
    if fps is not None and not (isinstance(fps, int | float) and not isinstance(fps, bool)
                                and math.isfinite(fps) and fps > 0):
        raise LoadError(Problem(file, f"{where}.fps", f"fps must be a number > 0 (got {fps!r})"))
    loop = entry.get("loop")
    if loop is not None and not isinstance(loop, bool):
        raise LoadError(Problem(file, f"{where}.loop",
                                f"loop must be true or false (got {loop!r})"))
    asset = entry.get("asset")
    if asset is not None and not isinstance(asset, str):
        raise LoadError(Problem(file, f"{where}.asset", "asset must be a string"))
    return entry


def load_csv_shot(
    path: str | os.PathLike[str],
    *,
    fps: float | None = None,
    loop: bool | None = None,
    character: str | None = None,
) -> Shot:
    """Read a per-frame CSV as a :class:`Shot` of baked avars, or raise :class:`LoadError`.

    The shot spans the first to the last frame; ``fps``, ``loop`` and
    ``character`` default to the manifest's values (see the module docstring).
    A looping clip holds one cycle without repeating its first frame.
    """
    file = str(path)
    text = _read_text(file)
    entry = manifest_entry(path)
    if fps is None:
        fps = float(entry["fps"]) if entry and entry.get("fps") is not None else DEFAULT_FPS
    if not (math.isfinite(fps) and fps > 0):
        raise LoadError(Problem(file, "", f"fps must be > 0 (got {fps!r})"))
    if loop is None:
        loop = bool(entry.get("loop", False)) if entry else False
    if character is None:
        character = str(entry.get("asset", "")) if entry else ""

    names, frames, columns = _parse(text, file)
    avars: dict[str, Avar] = {name: BakedAvar(frames, col)
                              for name, col in zip(names, columns, strict=True)}
    metadata: dict[str, Any] = {"imported_from": Path(file).name}
    if entry:
        metadata["manifest"] = {k: entry[k] for k in ("asset", "clip", "axis", "joints")
                                if k in entry}
    return Shot(
        fps=float(fps),
        start=float(frames[0]),
        end=float(frames[-1]),
        character=character,
        avars=avars,
        loop=loop,
        metadata=metadata,
        name=Path(file).stem,
    )


def _read_text(file: str) -> str:
    from recipe_editor.io.files import read_regular, stat_regular

    size = stat_regular(file).st_size  # a FIFO would block the read forever
    if size > MAX_CSV_BYTES:
        raise LoadError(Problem(file, "", f"the file is {size} bytes; the limit is "
                                f"{MAX_CSV_BYTES}"))
    data = read_regular(file, MAX_CSV_BYTES + 1)
    if len(data) > MAX_CSV_BYTES:
        raise LoadError(Problem(file, "", f"the file is over the limit of {MAX_CSV_BYTES} bytes"))
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise LoadError(Problem(file, "", f"not UTF-8 text ({exc.reason})")) from None
    return text


def _parse(text: str, file: str) -> tuple[list[str], np.ndarray, list[np.ndarray]]:
    """Header names (without ``frame``), the frames and one value column per name."""
    problems: list[Problem] = []

    def problem(line: int, message: str) -> None:
        if len(problems) < MAX_PROBLEMS:
            problems.append(Problem(file, "", f"line {line}: {message}"))

    rows = [(i + 1, r) for i, r in enumerate(csv.reader(io.StringIO(text)))
            if r and any(c.strip() for c in r)]
    if not rows:
        raise LoadError(Problem(file, "",
                                "the file is empty; expected a header 'frame,<avar>,...'"))
    header_line, header = rows[0]
    header = [h.strip() for h in header]
    if header[0].lower() != "frame":
        problem(header_line, f"the first column must be 'frame' (got {header[0]!r})")
    names = header[1:]
    if not names:
        problem(header_line, "no avar columns after 'frame'")
    seen: set[str] = set()
    for name in names:
        if not _AVAR.fullmatch(name):
            problem(header_line, f"column {name!r} is not an avar name like 'joint.attr'")
        elif name in seen:
            problem(header_line, f"column {name!r} appears twice")
        seen.add(name)
    if len(rows) < 2:
        problem(header_line, "no frames after the header")
    if problems:
        raise LoadError(problems)

    width = len(header)
    data = np.empty((len(rows) - 1, width))
    for r, (line, cells) in enumerate(rows[1:]):
        if len(cells) != width:
            problem(line, f"expected {width} values, found {len(cells)}")
            continue
        for c, cell in enumerate(cells):
            try:
                value = float(cell)
            except ValueError:
                problem(line, f"{header[c]!r} is not a number: {cell.strip()!r}")
                continue
            if not math.isfinite(value):
                problem(line, f"{header[c]!r} is not finite: {cell.strip()!r}")
            data[r, c] = value
    if not problems:
        frames = data[:, 0]
        bad = np.flatnonzero(np.diff(frames) <= 0)
        for b in bad[:MAX_PROBLEMS]:
            problem(rows[b + 2][0], f"frame {frames[b + 1]:g} does not follow frame "
                    f"{frames[b]:g}: frames must increase")
    if problems:
        raise LoadError(problems)
    return names, data[:, 0].copy(), [data[:, c].copy() for c in range(1, width)]
