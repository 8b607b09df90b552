"""A character read from a file: its rig, its skin and its animation clips, as shots.

The readers (``io/gltf.py``, ``io/bvh.py``, ``io/usdskel.py``) each give a
:class:`Character`; :func:`clip_shot` turns one of its clips into a
:class:`~recipe_editor.core.shot.Shot` by the conventions of
``docs/spec/interchange.md``:

- a rotation avar is the joint's local rotation relative to its rest rotation,
  ``R_rel = R_rest^-1 * R_anim``, as XYZ Euler degrees (``R = Rz * Ry * Rx``,
  scipy's ``as_euler("xyz")``), unwrapped in time;
- a translation avar is the joint's local translation minus its rest offset;
- frame 0 is the clip's first key; the frame rate is the clip's key rate when its
  keys are evenly spaced, else 24, unless the caller asks for another (the clip
  is then resampled);
- ``keys="all"`` makes every sample a baked key; ``keys="reduce"`` fits each avar
  with a regular spline of few knots within a tolerance of every sample.

:func:`looping_shot` makes such a shot one cycle of a loop.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from scipy.spatial.transform import Rotation

from recipe_editor.core.fitting import fit_spline
from recipe_editor.core.limits import MAX_CLIP_FRAMES
from recipe_editor.core.rig import ROTATION_CHANNELS, TRANSLATION_CHANNELS, Rig
from recipe_editor.core.shot import Avar, BakedAvar, Shot
from recipe_editor.core.ts import Spline
from recipe_editor.io.errors import LoadError, Problem

Interpolation = Literal["LINEAR", "STEP", "CUBICSPLINE"]
KeysMode = Literal["all", "reduce"]

#: Frame rate of a clip whose keys are not evenly spaced (and of a one-key clip).
DEFAULT_FPS = 24.0
#: ``--keys reduce`` fits rotations within this many degrees of every key unless told.
DEFAULT_TOLERANCE_DEG = 0.05
#: ... and translations within this fraction of the character's size.
TRANSLATION_TOLERANCE = 1e-4
#: A looping clip's last frame repeats its first pose when every avar's two values differ by
#: at most this fraction of max(1, its range) (keys are float32: a step is far more).
LOOP_CLOSE_TOLERANCE = 1e-4
#: Suffixes of the character files the readers take.
GLTF_SUFFIXES = (".glb", ".gltf")
BVH_SUFFIXES = (".bvh",)
CHARACTER_SUFFIXES = GLTF_SUFFIXES + BVH_SUFFIXES
#: OpenUSD files: a character when they hold a UsdSkel Skeleton.
USD_SUFFIXES = (".usda", ".usdc", ".usd")


@dataclass(frozen=True, eq=False)
class Track:
    """One animated property of one joint: key ``times`` (seconds, increasing) and
    ``values`` (keys, 3) for translations and scales or (keys, 4) ``xyzw`` unit
    quaternions for rotations; with ``CUBICSPLINE``, ``values`` is (keys, 3, width):
    in-tangent, value, out-tangent of each key."""

    times: np.ndarray
    values: np.ndarray
    interpolation: Interpolation = "LINEAR"

    def sample(self, t: np.ndarray, *, rotation: bool) -> np.ndarray:
        """Values at times ``t`` (held before the first key and after the last)."""
        return sample_track(self, t, rotation=rotation)


@dataclass(frozen=True, eq=False)
class Clip:
    """One animation of a character: per-joint tracks (keyed by rig joint index)."""

    name: str
    rotations: Mapping[int, Track]
    translations: Mapping[int, Track]
    scales: Mapping[int, Track] = field(default_factory=dict)

    def key_times(self) -> np.ndarray:
        """Every key time of every track, sorted and unique (seconds)."""
        tracks = [*self.rotations.values(), *self.translations.values(), *self.scales.values()]
        if not tracks:
            return np.zeros(1)
        return np.unique(np.concatenate([t.times for t in tracks]))

    @property
    def start(self) -> float:
        return float(self.key_times()[0])

    @property
    def duration(self) -> float:
        t = self.key_times()
        return float(t[-1] - t[0])


@dataclass(frozen=True, eq=False)
class Character:
    """What a character file holds: ``rig`` (with its skin, when the file has one), the
    exact rest rotations as ``xyzw`` quaternions ``(joints, 4)``, the ``clips`` in file
    order, and ``warnings`` about what was read but not imported."""

    path: str
    format: str
    rig: Rig
    rest_quaternions: np.ndarray
    clips: tuple[Clip, ...]
    warnings: tuple[str, ...] = ()
    #: The file's own index of each rig joint (the glTF node), where there is one.
    joint_nodes: Mapping[str, int] = field(default_factory=dict)

    @property
    def clip_names(self) -> list[str]:
        return [c.name for c in self.clips]

    def clip(self, name: str | None = None) -> Clip:
        """The clip called ``name`` (default: the first); LoadError naming the choices."""
        if not self.clips:
            raise LoadError(Problem(self.path, "", "the file has no animation clip"))
        if name is None:
            return self.clips[0]
        for c in self.clips:
            if c.name == name:
                return c
        raise LoadError(Problem(self.path, "", f"no clip named {name!r}; the clips are "
                                f"{', '.join(self.clip_names)}"))


_WHITESPACE = re.compile(r"\s")


def clean_joint_name(raw: str) -> str:
    """A rig joint name for a name in a file: whitespace, and a dot at either end or doubled,
    become ``_xHHHH_`` escapes (the USD prim-name escaping); ``""`` stays ``""``."""
    if not raw:
        return ""

    def esc(ch: str) -> str:
        return f"_x{ord(ch):04X}_"

    out = _WHITESPACE.sub(lambda m: esc(m.group(0)), raw)
    out = out.replace("..", "." + esc("."))
    if out.startswith("."):
        out = esc(".") + out[1:]
    if out.endswith("."):
        out = out[:-1] + esc(".")
    return out


def unique_names(raw: list[str], fallback: str) -> list[str]:
    """``clean_joint_name`` of each; empty ones become ``<fallback><i>`` and repeats get
    ``_<i>`` after them (``i`` the position in ``raw``)."""
    used: set[str] = set()
    out = []
    for i, r in enumerate(raw):
        name = clean_joint_name(r) or f"{fallback}{i}"
        if name in used:
            name = f"{name}_{i}"
        used.add(name)
        out.append(name)
    return out


# ---------------------------------------------------------------- quaternions and tracks


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of ``xyzw`` quaternions, broadcast over leading axes."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ], axis=-1)


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    return q * np.array([-1.0, -1.0, -1.0, 1.0])


def slerp(q0: np.ndarray, q1: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Spherical interpolation of unit ``xyzw`` quaternions (n, 4) at fractions ``u`` (n,),
    along the shorter arc."""
    dot = np.sum(q0 * q1, axis=-1)
    q1 = np.where((dot < 0)[:, None], -q1, q1)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin = np.sin(theta)
    near = sin < 1e-9
    safe = np.where(near, 1.0, sin)
    w0 = np.where(near, 1.0 - u, np.sin((1.0 - u) * theta) / safe)
    w1 = np.where(near, u, np.sin(u * theta) / safe)
    out = w0[:, None] * q0 + w1[:, None] * q1
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def sample_track(track: Track, t: np.ndarray, *, rotation: bool) -> np.ndarray:
    """``track`` at times ``t`` (n,): LINEAR lerps (slerps rotations), STEP holds,
    CUBICSPLINE is glTF's Hermite spline (rotations normalised after)."""
    times = track.times
    t = np.asarray(t, dtype=float)
    cubic = track.interpolation == "CUBICSPLINE"
    keys = track.values[:, 1] if cubic else track.values
    if times.size == 1:
        return np.broadcast_to(keys[0], (t.size, keys.shape[1])).copy()
    i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, times.size - 2)
    span = times[i + 1] - times[i]
    u = np.clip((t - times[i]) / np.where(span > 0, span, 1.0), 0.0, 1.0)
    u = np.where(span > 0, u, 1.0)
    before, after = t <= times[0], t >= times[-1]
    if track.interpolation == "STEP":
        out = keys[np.where(u >= 1.0, i + 1, i)].copy()
    elif cubic:
        u2, u3 = u * u, u * u * u
        v = track.values
        out = ((2 * u3 - 3 * u2 + 1)[:, None] * v[i, 1]
               + ((u3 - 2 * u2 + u) * span)[:, None] * v[i, 2]
               + (-2 * u3 + 3 * u2)[:, None] * v[i + 1, 1]
               + ((u3 - u2) * span)[:, None] * v[i + 1, 0])
        if rotation:
            out /= np.maximum(np.linalg.norm(out, axis=-1, keepdims=True), 1e-300)
    elif rotation:
        out = slerp(keys[i], keys[i + 1], u)
    else:
        out = keys[i] + u[:, None] * (keys[i + 1] - keys[i])
    out[before] = keys[0]
    out[after] = keys[-1]
    return out


def quaternions_to_euler(q: np.ndarray) -> np.ndarray:
    """XYZ Euler degrees ``(..., 3)`` (``R = Rz * Ry * Rx``) of ``xyzw`` quaternions."""
    shape = q.shape[:-1]
    with warnings.catch_warnings():
        # At gimbal lock scipy picks one of the equivalent angle sets and says so; the
        # rotation it gives back is still exact.
        warnings.simplefilter("ignore", UserWarning)
        e = Rotation.from_quat(q.reshape(-1, 4)).as_euler("xyz", degrees=True)
    return e.reshape(*shape, 3)


def euler_to_quaternions(e: np.ndarray) -> np.ndarray:
    """``xyzw`` quaternions of XYZ Euler degrees ``(..., 3)``."""
    shape = e.shape[:-1]
    return Rotation.from_euler("xyz", np.asarray(e, float).reshape(-1, 3),
                               degrees=True).as_quat().reshape(*shape, 4)


# ---------------------------------------------------------------- clip -> shot


def _snap_rate(fps: float) -> float:
    # Key times are float32 seconds (glTF) or rounded frame times (BVH's ".0083333"):
    # a rate within 0.1% of a whole number is that number.
    r = round(fps)
    return float(r) if r > 0 and abs(fps - r) <= 1e-3 * fps else fps


def clip_rate(clip: Clip) -> tuple[float, np.ndarray | None]:
    """The clip's frame rate and, when its keys are evenly spaced, the key times themselves
    (one per frame); else (24, None)."""
    t = clip.key_times()
    if t.size < 2:
        return DEFAULT_FPS, None
    d = np.diff(t)
    step = float(np.median(d))
    if step > 0 and np.all(np.abs(d - step) <= 1e-3 * step + 1e-7):
        return _snap_rate(1.0 / step), t
    return DEFAULT_FPS, None


def sample_times(clip: Clip, fps: float | None = None) -> tuple[float, np.ndarray]:
    """Frame rate and sample times (seconds) of ``clip``: its own keys, or ``fps`` frames
    from its first key to its last."""
    native, keys = clip_rate(clip)
    if fps is None and keys is not None:
        return native, keys
    rate = native if fps is None else float(fps)
    t0, length = clip.start, clip.duration
    n = math.floor(length * rate + 1e-6) + 1
    if n > MAX_CLIP_FRAMES:
        raise ValueError(f"{n} frames at {rate:g} fps: the limit is {MAX_CLIP_FRAMES}")
    return rate, t0 + np.arange(n) / rate


def local_rotations(character: Character, clip: Clip, t: np.ndarray) -> dict[int, np.ndarray]:
    """Each rotated joint's rotation relative to rest, ``R_rest^-1 * R_anim``, as ``xyzw``
    quaternions (frames, 4), at times ``t``."""
    out = {}
    for j, track in clip.rotations.items():
        q = track.sample(t, rotation=True)
        out[j] = quat_multiply(quat_conjugate(character.rest_quaternions[j]), q)
    return out


def clip_avars(character: Character, clip: Clip, t: np.ndarray) -> dict[str, np.ndarray]:
    """Every avar the clip animates, sampled at times ``t`` (seconds), in rig joint order:
    ``joint.rx/ry/rz`` (unwrapped degrees) and ``joint.tx/ty/tz`` (minus the rest offset)."""
    rig = character.rig
    rel = local_rotations(character, clip, t)
    out: dict[str, np.ndarray] = {}
    for j, joint in enumerate(rig.joints):
        if j in rel and "rx" in joint.channels:
            deg = np.unwrap(quaternions_to_euler(rel[j]), period=360.0, axis=0)
            for k, c in enumerate(ROTATION_CHANNELS):
                out[f"{joint.name}.{c}"] = deg[:, k]
        track = clip.translations.get(j)
        if track is not None and "tx" in joint.channels:
            moved = track.sample(t, rotation=False) - joint.offset
            for k, c in enumerate(TRANSLATION_CHANNELS):
                out[f"{joint.name}.{c}"] = moved[:, k]
    return out


def character_size(rig: Rig) -> float:
    """The diagonal of the box around the rest joints (and the skin's points), at least 1e-9."""
    from recipe_editor.core.rig import forward_kinematics

    pts = forward_kinematics(rig, {})[0, :, :3, 3]
    if rig.skin is not None and rig.skin.vertex_count:
        pts = np.concatenate([pts, rig.skin.points])
    return max(float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))), 1e-9)


#: Joints of a character read from a file are drawn this fraction of its size across.
JOINT_RADIUS_FRACTION = 0.015


def sized_joints(rig: Rig) -> Rig:
    """``rig`` with every joint's display radius a fixed fraction of the character's size."""
    from dataclasses import replace

    radius = JOINT_RADIUS_FRACTION * character_size(rig)
    return replace(rig, joints=tuple(replace(j, radius=radius) for j in rig.joints))


@dataclass(frozen=True)
class Reduction:
    """What ``keys="reduce"`` did to one avar: ``keys`` samples became ``knots`` knots,
    the worst sample ``max_error`` away."""

    avar: str
    keys: int
    knots: int
    max_error: float


def reduce_keys(times: np.ndarray, values: np.ndarray, tolerance: float) -> Spline:
    """A regular Ts spline (curve knots, held extrapolation) within ``tolerance`` of every
    sample, with few knots."""
    return fit_spline(times, values, [], tolerance=tolerance)


def clip_shot(character: Character, clip_name: str | None = None, *,
              fps: float | None = None, keys: KeysMode = "all",
              tolerance: float = DEFAULT_TOLERANCE_DEG,
              reductions: list[Reduction] | None = None) -> Shot:
    """The shot of one clip (default the first): see the module docstring.

    ``reductions``, when given a list, receives one :class:`Reduction` per avar with
    ``keys="reduce"``.
    """
    if fps is not None and not (math.isfinite(fps) and 0 < fps <= 1000):
        raise LoadError(Problem(character.path, "", f"--fps {fps!r} must be in (0, 1000]"))
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise LoadError(Problem(character.path, "",
                                f"--tolerance {tolerance!r} must be a number > 0"))
    clip = character.clip(clip_name)
    try:
        rate, t = sample_times(clip, fps)
    except ValueError as exc:
        raise LoadError(Problem(character.path, "", f"clip {clip.name!r}: {exc}")) from None
    values = clip_avars(character, clip, t)
    frames = np.arange(t.size, dtype=float)
    size = character_size(character.rig)
    avars: dict[str, Avar] = {}
    for name, v in values.items():
        if keys == "reduce":
            tol = tolerance if name.rsplit(".", 1)[1].startswith("r") \
                else TRANSLATION_TOLERANCE * size
            spline = reduce_keys(frames, v, tol)
            avars[name] = spline
            if reductions is not None:
                err = float(np.max(np.abs(spline.eval(frames) - v)))
                reductions.append(Reduction(name, int(frames.size), spline.knot_count, err))
        else:
            avars[name] = BakedAvar(frames, v)
    metadata: dict[str, Any] = {
        "source": {"file": Path(character.path).name, "format": character.format,
                   "clip": clip.name},
    }
    return Shot(fps=rate, start=0.0, end=float(max(t.size - 1, 0)),
                character=character.rig.character, avars=avars, loop=False,
                metadata=metadata, name=clip.name)


def looping_shot(shot: Shot) -> Shot:
    """``shot`` (every avar baked on its frames) as one cycle of a loop, ``loop`` set.

    A looping shot's frame ``end + 1`` is its frame ``start`` again
    (``docs/shot-format.md``).  A clip that closes its loop with a last key repeating
    the first pose (how glTF and BVH clips usually loop) holds that pose twice: the
    last frame is dropped, else the cycle would be a frame long and hold the pose for a
    frame at every seam.  A clip that does not close keeps every frame.
    """
    from dataclasses import replace

    baked = [a for a in shot.avars.values() if isinstance(a, BakedAvar) and a.times.size]
    frames = shot.frames()
    closes = frames.size >= 2 and len(baked) == len(shot.avars) and all(
        a.times.size == frames.size and np.array_equal(a.times, frames)
        and abs(float(a.values[-1] - a.values[0]))
        <= LOOP_CLOSE_TOLERANCE * max(1.0, float(np.ptp(a.values)))
        for a in baked)
    if not closes:
        return replace(shot, loop=True)
    avars: dict[str, Avar] = {name: BakedAvar(a.times[:-1], a.values[:-1])
                              for name, a in shot.avars.items() if isinstance(a, BakedAvar)}
    return replace(shot, end=float(frames[-2]), avars=avars, loop=True)


# ---------------------------------------------------------------- reading by suffix


def is_character_path(path: str | os.PathLike[str]) -> bool:
    """True when ``path`` has the suffix of a character file (glTF or BVH)."""
    return Path(path).suffix.lower() in CHARACTER_SUFFIXES


def read_character(path: str | os.PathLike[str]) -> Character:
    """The character in a glTF, BVH or UsdSkel (OpenUSD) file, by suffix; LoadError
    otherwise."""
    suffix = Path(path).suffix.lower()
    if suffix in GLTF_SUFFIXES:
        from recipe_editor.io.gltf import read_gltf

        return read_gltf(path)
    if suffix in BVH_SUFFIXES:
        from recipe_editor.io.bvh import read_bvh

        return read_bvh(path)
    if suffix in USD_SUFFIXES:
        from recipe_editor.io.usdskel import read_usdskel

        return read_usdskel(path)
    raise LoadError(Problem(str(path), "", f"not a character file ({suffix or 'no suffix'}); "
                            f"expected one of {', '.join(CHARACTER_SUFFIXES + USD_SUFFIXES)}"))
