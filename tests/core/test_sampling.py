"""``core.sampling.SampleCache``: patched samples are the samples a full evaluation gives."""

from __future__ import annotations

import numpy as np
import pytest

from recipe_editor.core.sampling import SampleCache, changed_span
from recipe_editor.core.ts import ExtrapMode, Extrapolation, Knot, Spline


def _spline(n: int = 12, **extrap: Extrapolation) -> Spline:
    rng = np.random.default_rng(3)
    return Spline(tuple(Knot(4.0 * i, float(rng.normal()), pre_tan_width=1.0, post_tan_width=1.0,
                             pre_tan_slope=float(rng.normal()), post_tan_slope=float(rng.normal()))
                        for i in range(n)), **extrap)


def _moved(spline: Spline, i: int, dv: float) -> Spline:
    knots = list(spline.knots)
    knots[i] = knots[i].with_(value=knots[i].value + dv)
    return spline.with_knots(knots)


def test_patched_samples_equal_a_full_evaluation_and_are_read_only() -> None:
    cache = SampleCache()
    t = np.linspace(-10.0, 60.0, 1401)
    s = _spline()
    first = cache.sample("k", s, t)
    np.testing.assert_array_equal(first, s.eval(t))
    assert cache.sample("k", s, t) is first
    with pytest.raises(ValueError):
        first[0] = 1.0
    for i in (3, 6, 7):
        s = _moved(s, i, 0.5)
        np.testing.assert_array_equal(cache.sample("k", s, t), s.eval(t))


def test_end_knots_and_loops_change_everything() -> None:
    s = _spline()
    assert changed_span(s, _moved(s, 5, 1.0)) == (4, 6)
    assert changed_span(s, _moved(s, 0, 1.0)) is None
    assert changed_span(s, _moved(s, 11, 1.0)) is None
    loop = _spline(post_extrap=Extrapolation(ExtrapMode.LOOP_REPEAT))
    assert changed_span(loop, _moved(loop, 5, 1.0)) is None
    cache = SampleCache()
    t = np.linspace(-10.0, 120.0, 801)
    cache.sample("k", loop, t)
    moved = _moved(loop, 5, 1.0)
    np.testing.assert_array_equal(cache.sample("k", moved, t), moved.eval(t))


def test_a_full_cache_starts_over() -> None:
    cache = SampleCache(size=2)
    t = np.linspace(0.0, 40.0, 81)
    s = _spline()
    for key in ("a", "b", "c"):
        cache.sample(key, s, t)
    assert len(cache) == 1
