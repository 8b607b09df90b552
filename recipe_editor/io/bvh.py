"""BVH motion capture (``.bvh``): one clip, named after the file.

The ``HIERARCHY`` gives the joints (``ROOT`` / ``JOINT``, each with its ``OFFSET``
and ``CHANNELS`` in the order written); an ``End Site`` becomes a joint without
channels, ``<parent>_End``, so the last bone has a length to draw.  ``MOTION``
gives ``Frames:``, ``Frame Time:`` (seconds) and one line of numbers per frame.

A joint's rotation channels compose in the order written, the first outermost:
``Zrotation Xrotation Yrotation`` is ``R = Rz @ Rx @ Ry`` applied to column
vectors.  Position channels give the joint's translation in its parent's frame;
it replaces the ``OFFSET`` (as Blender's importer reads them), so the ``tx ty tz``
avars are the positions minus the offset.  The rest rotation is the identity.

Refused, each as one problem naming the file and the line: a channel other than
``X/Y/Z`` ``position`` / ``rotation``, a motion line with another number of values
than the hierarchy has channels (or a value that is not a finite number), a frame
count other than ``Frames:``, and a frame time that is not a number > 0.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from recipe_editor.core.limits import MAX_BVH_BYTES, MAX_JOINTS, MAX_MAGNITUDE
from recipe_editor.core.rig import ROTATION_CHANNELS, TRANSLATION_CHANNELS, Joint, Rig
from recipe_editor.io.character import (
    Character,
    Clip,
    Track,
    clean_joint_name,
    sized_joints,
    unique_names,
)
from recipe_editor.io.errors import LoadError, Problem

_CHANNEL = re.compile(r"([XYZ])(position|rotation)", re.IGNORECASE)


class _Bad(Exception):
    def __init__(self, line: int, message: str) -> None:
        super().__init__(message)
        self.line = line
        self.message = message


class _Joint:
    def __init__(self, name: str, parent: int, line: int) -> None:
        self.name = name
        self.parent = parent
        self.line = line
        self.offset = np.zeros(3)
        self.channels: list[tuple[str, str]] = []  # (axis, "position"|"rotation")
        self.end_site = False


def read_bvh(path: str | os.PathLike[str]) -> Character:
    """The character and its one clip in a BVH file; :class:`LoadError` for bad input."""
    p = Path(path)
    file = str(p)
    text = _read_text(p, file)
    lines = text.splitlines()
    try:
        joints, motion_at = _hierarchy(lines)
        frame_time, frames = _motion(lines, motion_at, sum(len(j.channels) for j in joints))
    except _Bad as bad:
        where = f"line {bad.line}" if bad.line else ""
        raise LoadError(Problem(file, where, bad.message)) from None
    return _character(file, p, joints, frame_time, frames)


def _read_text(p: Path, file: str) -> str:
    try:
        size = p.stat().st_size
        if not p.is_file():
            raise LoadError(Problem(file, "", "is not a file"))
        if size > MAX_BVH_BYTES:
            raise LoadError(Problem(file, "", f"the file is {size / 2**20:.0f} MB; the limit is "
                                    f"{MAX_BVH_BYTES // 2**20} MB"))
        with p.open("rb") as fh:
            data = fh.read(MAX_BVH_BYTES + 1)
    except OSError as exc:
        raise LoadError(Problem(file, "", f"cannot read the file: {exc.strerror or exc}")) \
            from None
    if len(data) > MAX_BVH_BYTES:
        raise LoadError(Problem(file, "", f"the file grew past the {MAX_BVH_BYTES // 2**20} "
                                "MB limit"))
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise LoadError(Problem(file, "", f"not UTF-8 text (byte {exc.start}): not a BVH "
                                "file")) from None


def _number(token: str, line: int, what: str) -> float:
    try:
        v = float(token)
    except ValueError:
        raise _Bad(line, f"{what}: {token[:40]!r} is not a number") from None
    if not np.isfinite(v):
        raise _Bad(line, f"{what}: {token!r} is not a finite number")
    if abs(v) > MAX_MAGNITUDE:
        raise _Bad(line, f"{what}: {token} is out of range: must be in [-1e+12, 1e+12]")
    return v


def _hierarchy(lines: list[str]) -> tuple[list[_Joint], int]:
    """The joints (parents first) and the index of the ``MOTION`` line."""
    joints: list[_Joint] = []
    stack: list[int] = []
    pending: _Joint | None = None
    started = False
    for i, raw in enumerate(lines):
        n = i + 1
        tokens = raw.split()
        if not tokens:
            continue
        head = tokens[0].upper()
        if not started:
            if head != "HIERARCHY":
                raise _Bad(n, "a BVH file starts with HIERARCHY")
            started = True
            continue
        if head == "MOTION":
            if stack or pending is not None:
                raise _Bad(n, "MOTION before every joint's '}'")
            if not joints:
                raise _Bad(n, "the hierarchy has no joint")
            return joints, i
        if head in ("ROOT", "JOINT"):
            if head == "ROOT" and stack:
                raise _Bad(n, "ROOT inside another joint")
            if head == "JOINT" and not stack:
                raise _Bad(n, "JOINT outside a ROOT")
            if len(tokens) < 2:
                raise _Bad(n, f"{tokens[0]} without a name")
            if len(joints) >= MAX_JOINTS:
                raise _Bad(n, f"more than {MAX_JOINTS} joints")
            pending = _Joint(" ".join(tokens[1:]), stack[-1] if stack else -1, n)
        elif head == "END":
            if not stack:
                raise _Bad(n, "End Site outside a joint")
            pending = _Joint(f"{joints[stack[-1]].name}_End", stack[-1], n)
            pending.end_site = True
        elif head == "{":
            if pending is None:
                raise _Bad(n, "'{' without a ROOT, JOINT or End Site before it")
            joints.append(pending)
            stack.append(len(joints) - 1)
            pending = None
        elif head == "}":
            if not stack:
                raise _Bad(n, "'}' without its '{'")
            stack.pop()
        elif head == "OFFSET":
            if not stack:
                raise _Bad(n, "OFFSET outside a joint")
            if len(tokens) != 4:
                raise _Bad(n, "OFFSET needs 3 numbers")
            joints[stack[-1]].offset = np.array([_number(t, n, "OFFSET") for t in tokens[1:]])
        elif head == "CHANNELS":
            if not stack or joints[stack[-1]].end_site:
                raise _Bad(n, "CHANNELS outside a joint")
            j = joints[stack[-1]]
            if len(tokens) < 2 or not tokens[1].isdigit() or int(tokens[1]) != len(tokens) - 2:
                raise _Bad(n, "CHANNELS needs its count and then that many channel names")
            for t in tokens[2:]:
                m = _CHANNEL.fullmatch(t)
                if m is None:
                    raise _Bad(n, f"unknown channel {t[:40]!r} (channels are X/Y/Z position "
                               "and rotation)")
                ch = (m.group(1).upper(), m.group(2).lower())
                if ch in j.channels:
                    raise _Bad(n, f"channel {t} is listed twice")
                j.channels.append(ch)
        else:
            raise _Bad(n, f"unexpected {tokens[0][:40]!r} in the hierarchy")
    raise _Bad(0, "no MOTION section" if started else "not a BVH file (no HIERARCHY)")


def _motion(lines: list[str], at: int, n_channels: int) -> tuple[float, np.ndarray]:
    """Frame time and the (frames, channels) values after the ``MOTION`` line."""
    header: dict[str, tuple[int, str]] = {}
    i = at + 1
    while i < len(lines) and len(header) < 2:
        raw = lines[i].strip()
        i += 1
        if not raw:
            continue
        key, sep, value = raw.partition(":")
        key = " ".join(key.split()).lower()
        if not sep or key not in ("frames", "frame time"):
            raise _Bad(i, "MOTION needs 'Frames:' and 'Frame Time:' lines")
        header[key] = (i, value.strip())
    if len(header) < 2:
        raise _Bad(i, "MOTION needs 'Frames:' and 'Frame Time:' lines")
    line, text = header["frames"]
    if not text.isdigit():
        raise _Bad(line, f"Frames: {text[:40]!r} is not a whole number")
    count = int(text)
    line, text = header["frame time"]
    frame_time = _number(text, line, "Frame Time")
    if frame_time <= 0:
        raise _Bad(line, f"Frame Time: {text} must be > 0")
    rows: list[np.ndarray] = []
    for k in range(i, len(lines)):
        tokens = lines[k].split()
        if not tokens:
            continue
        if len(tokens) != n_channels:
            raise _Bad(k + 1, f"{len(tokens)} values; the hierarchy has {n_channels} channels")
        try:
            row = np.array(tokens, dtype=float)
        except ValueError:
            bad = next(t for t in tokens if not _is_float(t))
            raise _Bad(k + 1, f"{bad[:40]!r} is not a number") from None
        if not np.all(np.isfinite(row)):
            raise _Bad(k + 1, "holds a value that is not a finite number")
        if np.any(np.abs(row) > MAX_MAGNITUDE):
            raise _Bad(k + 1, "holds a value out of range: must be in [-1e+12, 1e+12]")
        rows.append(row)
    if len(rows) != count:
        raise _Bad(header["frames"][0], f"Frames: says {count}; the file has {len(rows)} "
                   "motion lines")
    if count == 0:
        raise _Bad(header["frames"][0], "Frames: 0; a clip needs at least one frame")
    return frame_time, np.array(rows).reshape(count, n_channels)


def _is_float(t: str) -> bool:
    try:
        float(t)
    except ValueError:
        return False
    return True


def _character(file: str, p: Path, joints: list[_Joint], frame_time: float,
               frames: np.ndarray) -> Character:
    names = unique_names([j.name for j in joints], "joint")
    times = np.arange(frames.shape[0]) * frame_time
    rotations: dict[int, Track] = {}
    translations: dict[int, Track] = {}
    column = 0
    rig_joints = []
    for i, j in enumerate(joints):
        cols = {ch: column + k for k, ch in enumerate(j.channels)}
        column += len(j.channels)
        rot = [(axis, cols[(axis, kind)]) for axis, kind in j.channels if kind == "rotation"]
        pos = {axis: cols[(axis, kind)] for axis, kind in j.channels if kind == "position"}
        channels: tuple[str, ...] = ()
        if rot:
            seq = "".join(axis for axis, _ in rot)
            q = Rotation.from_euler(seq, frames[:, [c for _, c in rot]], degrees=True).as_quat()
            rotations[i] = Track(times, q)
            channels += ROTATION_CHANNELS
        if pos:
            t = np.tile(j.offset, (frames.shape[0], 1))
            for k, axis in enumerate("XYZ"):
                if axis in pos:
                    t[:, k] = frames[:, pos[axis]]
            translations[i] = Track(times, t)
            channels += TRANSLATION_CHANNELS
        rig_joints.append(Joint(names[i], None if j.parent < 0 else names[j.parent], j.offset,
                                channels=channels))
    stem = clean_joint_name(p.stem) or "character"
    rig = Rig(name=stem, joints=tuple(rig_joints), character=stem,
              description=f"read from {p.name}",
              metadata={"source": p.name, "up_axis": "Y", "forward": "z"})
    rig = sized_joints(rig)
    rest = np.tile([0.0, 0.0, 0.0, 1.0], (len(joints), 1))
    clip = Clip(stem, rotations, translations)
    return Character(path=file, format="bvh", rig=rig, rest_quaternions=rest, clips=(clip,))
