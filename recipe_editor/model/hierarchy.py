"""Avars by joint, in the rig's hierarchy (no Qt).

The curve list groups a shot's avars under their joints, depth first down the rig;
extraction passes its targets down the chain from the source's joint; both read the
order from here.  An avar names its joint before its last dot (``Ear2.L.rz`` is joint
``Ear2.L``), as ``core.rig`` says.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from recipe_editor.core.rig import Rig

#: How a joint's channels are listed: translations, then rotations (Maya's order).
CHANNEL_ORDER = ("tx", "ty", "tz", "rx", "ry", "rz")
#: A rotation avar moving less than this over the shot (degrees) counts as static.
STATIC_ROTATION = 1e-3
#: A translation avar moving less than this fraction of the rig's size counts as static.
STATIC_TRANSLATION = 1e-6


def joint_of(avar: str) -> str:
    """The joint an avar belongs to: its name before the last dot (the avar itself when it
    has no dot)."""
    return avar.rsplit(".", 1)[0] if "." in avar else avar


def channel_of(avar: str) -> str:
    """The channel of an avar: its name after the last dot (``""`` without one)."""
    return avar.rsplit(".", 1)[1] if "." in avar else ""


@dataclass(frozen=True)
class JointGroup:
    """One joint's avars: ``depth`` below its rig root (0 for a joint the rig lacks), the
    avars in channel order, and whether the rig has the joint."""

    joint: str
    depth: int
    avars: tuple[str, ...]
    in_rig: bool


def depth_first(rig: Rig) -> list[tuple[int, int]]:
    """``(joint index, depth)`` of every joint, depth first, children in the rig's order."""
    children: dict[int, list[int]] = {}
    roots = []
    for j, p in enumerate(rig.parents.tolist()):
        if p < 0:
            roots.append(j)
        else:
            children.setdefault(p, []).append(j)
    out: list[tuple[int, int]] = []
    stack = [(j, 0) for j in reversed(roots)]
    while stack:
        j, depth = stack.pop()
        out.append((j, depth))
        stack.extend((c, depth + 1) for c in reversed(children.get(j, [])))
    return out


def _channel_key(avar: str) -> int:
    ch = channel_of(avar)
    # Other channels share the last key: a stable sort keeps them in the order given.
    return CHANNEL_ORDER.index(ch) if ch in CHANNEL_ORDER else len(CHANNEL_ORDER)


def avar_groups(names: Iterable[str], rig: Rig | None) -> list[JointGroup]:
    """``names`` grouped by joint: the rig's joints depth first, then joints the rig lacks
    in the order their first avar comes; within a joint, ``tx ty tz rx ry rz`` and then
    any other channel in the order given."""
    by_joint: dict[str, list[str]] = {}
    for name in names:
        by_joint.setdefault(joint_of(name), []).append(name)
    groups: list[JointGroup] = []
    if rig is not None:
        for j, depth in depth_first(rig):
            joint = rig.joints[j].name
            avars = by_joint.pop(joint, None)
            if avars:
                groups.append(JointGroup(joint, depth, tuple(sorted(avars, key=_channel_key)),
                                         True))
    for joint, avars in by_joint.items():
        groups.append(JointGroup(joint, 0, tuple(sorted(avars, key=_channel_key)), False))
    return groups


def hierarchy_order(names: Iterable[str], rig: Rig | None) -> list[str]:
    """``names`` in the order :func:`avar_groups` lists them."""
    return [a for g in avar_groups(names, rig) for a in g.avars]


def _distances(rig: Rig, start: int) -> dict[int, int]:
    """Joints reachable from ``start`` through the hierarchy, with the number of bones
    between them (down to descendants, up to ancestors and across to their branches)."""
    neighbours: dict[int, list[int]] = {}
    for j, p in enumerate(rig.parents.tolist()):
        if p >= 0:
            neighbours.setdefault(j, []).append(p)
            neighbours.setdefault(p, []).append(j)
    dist = {start: 0}
    frontier = [start]
    while frontier:
        nxt = []
        for j in frontier:
            for k in neighbours.get(j, []):
                if k not in dist:
                    dist[k] = dist[j] + 1
                    nxt.append(k)
        frontier = nxt
    return dist


def _is_below(parents: list[int], j: int, start: int) -> bool:
    while j >= 0:
        if j == start:
            return True
        j = parents[j]
    return False


def chain_order(rig: Rig | None, source: str, targets: Sequence[str]) -> list[str]:
    """``targets`` in chain order from ``source``: the joints below the source's joint by
    their depth under it (a tail's segments in order down it), then any other joint by the
    number of bones between it and the source's; ties in the rig's depth-first order, then
    in the order given; targets whose joint the rig lacks come last, in the order given.
    Without a rig, or when the rig lacks the source's joint, the order given."""
    if rig is None:
        return list(targets)
    index = {j.name: i for i, j in enumerate(rig.joints)}
    start = index.get(joint_of(source))
    if start is None:
        return list(targets)
    parents = rig.parents.tolist()
    dist = _distances(rig, start)
    rank = {j: r for r, (j, _) in enumerate(depth_first(rig))}
    known, unknown = [], []
    for n, avar in enumerate(targets):
        j = index.get(joint_of(avar))
        if j is None or j not in dist:
            unknown.append(avar)
        else:
            below = _is_below(parents, j, start)
            known.append(((not below, dist[j], rank[j], n), avar))
    return [a for _, a in sorted(known)] + unknown


def rig_size(rig: Rig | None) -> float:
    """A length the size of the character: its longest joint offset (1 without a rig)."""
    if rig is None or not rig.joints:
        return 1.0
    size = max(float(np.linalg.norm(j.offset)) for j in rig.joints)
    return size if size > 0 else 1.0


def static_avars(names: Sequence[str], values: np.ndarray, rig: Rig | None) -> set[str]:
    """The avars among ``names`` whose sampled ``values`` (one row per avar) stay within
    :data:`STATIC_ROTATION` degrees, or for a translation :data:`STATIC_TRANSLATION` of
    the rig's size: the channels a file keys without moving them."""
    if not len(names):
        return set()
    v = np.asarray(values, dtype=float).reshape(len(names), -1)
    if v.shape[1] == 0:
        return set(names)
    finite = np.isfinite(v)
    span = np.where(finite, v, -np.inf).max(axis=1) - np.where(finite, v, np.inf).min(axis=1)
    size = rig_size(rig)
    out = set()
    for name, s in zip(names, span.tolist(), strict=True):
        tol = STATIC_TRANSLATION * size if channel_of(name) in ("tx", "ty", "tz") \
            else STATIC_ROTATION
        if not s > tol:  # a row with nothing finite counts as static too
            out.add(name)
    return out
