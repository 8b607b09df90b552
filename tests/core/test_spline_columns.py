"""Splines held as numpy knot columns behave exactly like splines of Knot objects."""

from __future__ import annotations

import math
from dataclasses import FrozenInstanceError

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from recipe_editor.core.recipe import transform_spline
from recipe_editor.core.ts import (
    INTERP_CODES,
    ExtrapMode,
    Extrapolation,
    Interp,
    Knot,
    KnotColumns,
    Spline,
    evaluate,
    evaluate_derivative,
)
from tests.museum import MUSEUM


def columns_twin(spline: Spline) -> Spline:
    """The same spline, rebuilt from its columns alone (no Knot objects)."""
    c = spline.columns
    fresh = KnotColumns(c.time.copy(), c.value.copy(), c.pre_value.copy(), c.dual.copy(),
                        c.interp.copy(), c.pre_tan_width.copy(), c.pre_tan_slope.copy(),
                        c.post_tan_width.copy(), c.post_tan_slope.copy())
    return Spline.from_columns(fresh, spline.pre_extrap, spline.post_extrap)


def old_transform(spline: Spline, scale: float, offset: float, shift: float) -> Spline:
    """The transform knot by knot, as the engine first did it."""
    def ext(e: Extrapolation) -> Extrapolation:
        return Extrapolation(e.mode, e.slope * scale) if e.mode is ExtrapMode.SLOPED else e

    return Spline(tuple(
        Knot(k.time + shift, k.value * scale + offset,
             None if k.pre_value is None else k.pre_value * scale + offset, k.next_interp,
             k.pre_tan_width, k.pre_tan_slope * scale, k.post_tan_width, k.post_tan_slope * scale)
        for k in spline.knots), ext(spline.pre_extrap), ext(spline.post_extrap))


@pytest.mark.parametrize("name", sorted(MUSEUM))
def test_a_columns_spline_equals_its_knots_spline(name: str) -> None:
    spline = MUSEUM[name]
    twin = columns_twin(spline)
    assert twin._knots is None
    assert twin == spline and spline == twin
    assert hash(twin) == hash(spline)
    assert twin.knots == spline.knots
    assert all(type(getattr(k, f)) is float for k in twin.knots
               for f in ("time", "value", "pre_tan_width", "post_tan_slope"))
    assert [k.pre_value is None for k in twin.knots] == [k.pre_value is None
                                                          for k in spline.knots]
    assert [k.next_interp for k in twin.knots] == [Interp(k.next_interp) for k in spline.knots]
    np.testing.assert_array_equal(twin.times, spline.times)
    np.testing.assert_array_equal(twin.values, spline.values)
    assert twin.knot_count == spline.knot_count == len(spline.knots)
    assert Spline.from_columns(KnotColumns.from_knots(())) and Spline()
    assert repr(twin) == repr(spline)
    t = np.linspace(-70.0, 90.0, 801)
    np.testing.assert_array_equal(evaluate(columns_twin(spline), t), evaluate(spline, t))
    np.testing.assert_array_equal(evaluate_derivative(columns_twin(spline), t),
                                  evaluate_derivative(spline, t))


def test_columns_compare_field_by_field() -> None:
    base = MUSEUM["mixed_interps"]
    twin = columns_twin(base)
    for i, field in [(0, "value"), (1, "pre_tan_slope"), (2, "post_tan_width")]:
        knots = list(base.knots)
        knots[i] = knots[i].with_(**{field: getattr(knots[i], field) + 0.5})
        assert columns_twin(base.with_knots(knots)) != twin
        assert base.with_knots(knots) != twin
    dual = list(base.knots)
    dual[1] = dual[1].with_(pre_value=dual[1].value)  # dual-valued with no jump is still dual
    assert columns_twin(base.with_knots(dual)) != twin
    assert twin.with_(post_extrap=Extrapolation(ExtrapMode.SLOPED, 0.5)) != twin


def test_columns_splines_are_immutable_and_checked() -> None:
    twin = columns_twin(MUSEUM["s_curve"])
    with pytest.raises(FrozenInstanceError):
        twin.pre_extrap = Extrapolation()  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        twin.columns.value[0] = 1.0
    c = twin.columns
    with pytest.raises(ValueError, match="increase strictly"):
        Spline.from_columns(KnotColumns(c.time[::-1].copy(), c.value, c.pre_value, c.dual,
                                        c.interp, c.pre_tan_width, c.pre_tan_slope,
                                        c.post_tan_width, c.post_tan_slope))
    with pytest.raises(ValueError, match="entries"):
        KnotColumns(c.time[:-1].copy(), c.value, c.pre_value, c.dual, c.interp,
                    c.pre_tan_width, c.pre_tan_slope, c.post_tan_width, c.post_tan_slope)
    with pytest.raises(ValueError, match="INTERP_CODES"):
        KnotColumns(c.time, c.value, c.pre_value, c.dual, np.full(len(c), len(INTERP_CODES)),
                    c.pre_tan_width, c.pre_tan_slope, c.post_tan_width, c.post_tan_slope)
    # A caller's writable arrays are copied, never frozen under their feet.
    mine = np.arange(len(c), dtype=float)
    KnotColumns(mine, c.value, c.pre_value, c.dual, c.interp, c.pre_tan_width,
                c.pre_tan_slope, c.post_tan_width, c.post_tan_slope)
    mine[0] = -1.0


def test_with_keeps_columns_and_drops_the_cache() -> None:
    twin = columns_twin(MUSEUM["s_curve"])
    copy = twin.with_(pre_extrap=Extrapolation(ExtrapMode.LINEAR))
    assert copy._knots is None
    assert copy.columns is twin.columns
    tables = copy.tables
    evaluate(copy, 1.0)
    assert copy.tables is tables and copy.with_().tables is not tables
    assert copy.pre_extrap.mode is ExtrapMode.LINEAR
    with pytest.raises(TypeError, match="no field"):
        twin.with_(nope=1)
    assert twin.with_(knots=twin.knots[:2]).knots == twin.knots[:2]


finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(sorted(MUSEUM)), scale=finite, offset=finite, shift=finite)
def test_the_columns_transform_is_the_knot_by_knot_transform(name: str, scale: float,
                                                              offset: float, shift: float) -> None:
    spline = MUSEUM[name]
    try:
        expected = old_transform(spline, scale, offset, shift)
    except ValueError:
        with pytest.raises(ValueError):
            transform_spline(spline, scale, offset, shift)
        return
    got = transform_spline(spline, scale, offset, shift)
    assert got == expected
    # Bit for bit, knot by knot (== would let -0.0 stand for 0.0).
    for a, b in zip(got.knots, expected.knots, strict=True):
        for f in ("time", "value", "pre_tan_slope", "post_tan_slope"):
            assert math.copysign(1.0, getattr(a, f)) == math.copysign(1.0, getattr(b, f))
    assert transform_spline(columns_twin(spline), scale, offset, shift) == expected
