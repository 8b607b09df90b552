"""Edits of many knots of one spline at once: move, scale about a pivot, snap, nudge.

Pure functions from knots to knots (no document, no Qt): the editor computes the new
knots here and hands them to ``Document.set_knots``.  They promise the order of the
knots is kept and that no two come closer than ``gap`` frames, unless they already were
(loaded data): a move or scale that would break that stops at the last amount that does
not (the largest valid part of the requested change), and never collapses or crosses.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence

from recipe_editor.core.ts import Knot

#: Frames kept between neighbouring knots by the editor's edits.
KEY_GAP = 1.0


def _valid(times: Sequence[float], old: Sequence[float], gap: float) -> bool:
    """Increasing with at least ``gap`` between neighbours, or no closer than they were."""
    for k in range(1, len(times)):
        need = min(gap, old[k] - old[k - 1])
        if not times[k] - times[k - 1] >= need - 1e-9:
            return False
    return all(math.isfinite(t) for t in times)


def _largest(ok: Callable[[float], bool], start: float, wanted: float, steps: int = 40) -> float:
    """The amount between ``start`` (valid) and ``wanted`` nearest ``wanted`` that is valid."""
    if ok(wanted):
        return wanted
    lo, hi = start, wanted
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return lo


def _shift_knot(k: Knot, time: float, value: float) -> Knot:
    pre = None if k.pre_value is None else k.pre_value + (value - k.value)
    return k.with_(time=time, value=value, pre_value=pre)


def move_keys(knots: Sequence[Knot], selected: Iterable[int], dt: float, dv: float, *,
              snap: bool = False, gap: float = KEY_GAP) -> tuple[Knot, ...]:
    """Every selected knot moved by ``dt`` frames and ``dv`` in value (tangents ride along).
    With ``snap`` the moved times land on whole frames.  ``dt`` is cut back so the order and
    the gap hold."""
    sel = sorted(set(selected))
    old = [k.time for k in knots]

    def times_for(d: float) -> list[float]:
        t = list(old)
        for i in sel:
            t[i] = float(round(old[i] + d)) if snap else old[i] + d
        return t

    def ok(d: float) -> bool:
        return _valid(times_for(d), old, gap)

    d = _largest(ok, 0.0, float(dt))
    if snap and sel:
        # The cut-back amount, rounded toward no move, so every key stays on a whole frame.
        for cand in (round(d), math.trunc(d)):
            if ok(cand):
                d = float(cand)
                break
    t = times_for(d)
    out = list(knots)
    for i in sel:
        out[i] = _shift_knot(knots[i], t[i], knots[i].value + dv)
    return tuple(out)


def scale_keys(knots: Sequence[Knot], selected: Iterable[int], pivot_time: float,
               pivot_value: float, time_scale: float, value_scale: float = 1.0, *,
               snap: bool = False, gap: float = KEY_GAP) -> tuple[Knot, ...]:
    """Selected knots scaled about ``(pivot_time, pivot_value)``: times by ``time_scale``
    (> 0; tangent widths with them, so the shape retimes), values and slopes by
    ``value_scale``.  The time scale is cut back toward 1 so the order and the gap hold."""
    if not time_scale > 0 or not math.isfinite(time_scale):
        raise ValueError(f"time scale must be a positive number (got {time_scale!r})")
    sel = sorted(set(selected))
    old = [k.time for k in knots]

    def times_for(s: float) -> list[float]:
        t = list(old)
        for i in sel:
            x = pivot_time + (old[i] - pivot_time) * s
            t[i] = float(round(x)) if snap else x
        return t

    def ok(s: float) -> bool:
        return s > 0 and _valid(times_for(s), old, gap)

    s = _largest(ok, 1.0, float(time_scale))
    t = times_for(s)
    out = list(knots)
    slope = value_scale / s
    for i in sel:
        k = knots[i]
        v = pivot_value + (k.value - pivot_value) * value_scale
        pre = (None if k.pre_value is None
               else pivot_value + (k.pre_value - pivot_value) * value_scale)
        out[i] = k.with_(time=t[i], value=v, pre_value=pre,
                         pre_tan_width=k.pre_tan_width * s, post_tan_width=k.post_tan_width * s,
                         pre_tan_slope=k.pre_tan_slope * slope,
                         post_tan_slope=k.post_tan_slope * slope)
    return tuple(out)


def snap_keys(knots: Sequence[Knot], selected: Iterable[int], *,
              gap: float = KEY_GAP) -> tuple[Knot, ...]:
    """Selected knots moved to their nearest whole frames; one that would come closer than
    ``gap`` to a neighbour (or land on its frame) stays where it is."""
    old = [k.time for k in knots]
    t = list(old)
    sel = sorted(set(selected))
    for i in sel:
        t[i] = float(round(old[i]))
    for _ in range(len(sel) + 1):
        changed = False
        for i in sel:
            if t[i] == old[i]:
                continue
            left = i == 0 or t[i] - t[i - 1] >= min(gap, old[i] - old[i - 1]) - 1e-9
            right = i + 1 == len(t) or t[i + 1] - t[i] >= min(gap, old[i + 1] - old[i]) - 1e-9
            if not (left and right):
                t[i] = old[i]
                changed = True
        if not changed:
            break
    return tuple(k.with_(time=x) if x != k.time else k for k, x in zip(knots, t, strict=True))


def paste_keys(knots: Sequence[Knot], clip: Sequence[Knot], at: float, *,
               gap: float = KEY_GAP) -> tuple[tuple[Knot, ...], list[int]]:
    """``clip`` (knots copied, any times) pasted with its first knot at ``at``, replacing
    the knots within ``gap`` of the pasted span's ends or inside it; returns the knots and
    the pasted ones' indices."""
    if not clip:
        return tuple(knots), []
    t0 = clip[0].time
    pasted = [_shift_knot(k, k.time - t0 + at, k.value) for k in clip]
    lo, hi = pasted[0].time - gap, pasted[-1].time + gap
    kept = [k for k in knots if not lo < k.time < hi]
    merged = sorted([*kept, *pasted], key=lambda k: k.time)
    ids = {id(k) for k in pasted}
    return tuple(merged), [n for n, k in enumerate(merged) if id(k) in ids]


def insert_key(knots: Sequence[Knot], t: float) -> tuple[tuple[Knot, ...], int] | None:
    """A knot added at ``t`` inside the knots' span without changing the curve: a Bezier
    segment is split where it passes ``t`` (de Casteljau), its neighbours' handles
    shortened to match; a linear or held segment gets a knot on its line.  None outside
    the span or on an existing knot's time."""
    from recipe_editor.core.ts import Interp

    times = [k.time for k in knots]
    i = next((n for n in range(1, len(knots)) if times[n - 1] < t < times[n]), None)
    if i is None:
        return None
    a, b = knots[i - 1], knots[i]
    if a.next_interp == Interp.HELD:
        new = Knot(time=t, value=a.value, next_interp=Interp.HELD)
        return (*knots[:i], new, *knots[i:]), i
    if a.next_interp == Interp.LINEAR:
        u = (t - a.time) / (b.time - a.time)
        new = Knot(time=t, value=a.value + (b.left_value - a.value) * u,
                   next_interp=Interp.LINEAR)
        return (*knots[:i], new, *knots[i:]), i
    p0 = (a.time, a.value)
    p1 = (a.time + a.post_tan_width, a.value + a.post_tan_slope * a.post_tan_width)
    p2 = (b.time - b.pre_tan_width, b.left_value - b.pre_tan_slope * b.pre_tan_width)
    p3 = (b.time, b.left_value)

    def x_at(u: float) -> float:
        m = 1.0 - u
        return m**3 * p0[0] + 3 * m * m * u * p1[0] + 3 * m * u * u * p2[0] + u**3 * p3[0]

    lo, hi = 0.0, 1.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if x_at(mid) < t:
            lo = mid
        else:
            hi = mid
    u = 0.5 * (lo + hi)

    def lerp(p: tuple[float, float], q: tuple[float, float]) -> tuple[float, float]:
        return p[0] + (q[0] - p[0]) * u, p[1] + (q[1] - p[1]) * u

    q1, m12, r2 = lerp(p0, p1), lerp(p1, p2), lerp(p2, p3)
    q2, r1 = lerp(q1, m12), lerp(m12, r2)
    s = lerp(q2, r1)

    def slope(p: tuple[float, float], q: tuple[float, float], fallback: float) -> float:
        return (q[1] - p[1]) / (q[0] - p[0]) if q[0] - p[0] > 1e-12 else fallback

    new = Knot(time=s[0], value=s[1], next_interp=Interp.CURVE,
               pre_tan_width=s[0] - q2[0], pre_tan_slope=slope(q2, s, 0.0),
               post_tan_width=r1[0] - s[0], post_tan_slope=slope(s, r1, 0.0))
    a2 = a.with_(post_tan_width=q1[0] - p0[0])
    b2 = b.with_(pre_tan_width=p3[0] - r2[0])
    return (*knots[:i - 1], a2, new, b2, *knots[i + 1:]), i
