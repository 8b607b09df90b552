"""Tangents Ts's auto-ease gives a knot added to a spline."""

from __future__ import annotations

from collections.abc import Sequence

from recipe_editor.core.ts.knots import Knot

__all__ = ["auto_tangents"]


def auto_tangents(knots: Sequence[Knot], index: int) -> Knot:
    """``knots[index]`` with the tangents Ts's auto-ease gives it.

    Follows ``Ts_TypedKnotData::_UpdateTangentAutoEase`` (Maya's "auto ease"):
    each tangent is a third of the neighbouring interval wide; the slope is 0
    at the first or last knot, at a dual-valued knot and at a local extremum,
    otherwise an ease-weighted blend of the slopes to both neighbours, clamped
    to three times either.  A side with no neighbour keeps its tangent, as in Ts.
    """
    knot = knots[index]
    prev = knots[index - 1] if index > 0 else None
    nxt = knots[index + 1] if index + 1 < len(knots) else None
    changes: dict[str, float] = {}
    if prev is None or nxt is None or knot.is_dual_valued:
        if prev is not None:
            changes.update(pre_tan_slope=0.0, pre_tan_width=(knot.time - prev.time) / 3)
        if nxt is not None:
            changes.update(post_tan_slope=0.0, post_tan_width=(nxt.time - knot.time) / 3)
        return knot.with_(**changes)
    prev_slope = (knot.value - prev.value) / (knot.time - prev.time)
    next_slope = (nxt.left_value - knot.value) / (nxt.time - knot.time)
    slope = 0.0
    if prev_slope * next_slope > 0:
        f = (knot.time - prev.time) / (nxt.time - prev.time)
        u = f - 0.5
        g = 0.5 + u * (0.5 + 2 * u * u)
        slope = (1 - g) * prev_slope + g * next_slope
        if next_slope > 0:
            slope = min(slope, 3 * next_slope, 3 * prev_slope)
        else:
            slope = max(slope, 3 * next_slope, 3 * prev_slope)
    return knot.with_(
        pre_tan_slope=slope,
        pre_tan_width=(knot.time - prev.time) / 3.0,
        post_tan_slope=slope,
        post_tan_width=(nxt.time - knot.time) / 3.0,
    )
