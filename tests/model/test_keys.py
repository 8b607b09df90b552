"""Many-knot edits: moving, scaling about a pivot, snapping and pasting keep the order and
at least a frame between keys; set_knots is one undo step."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from recipe_editor.core.ts import Knot, Spline, evaluate
from recipe_editor.model.keys import move_keys, paste_keys, scale_keys, snap_keys


def _knots(times, values=None):
    values = values if values is not None else [float(i) for i in range(len(times))]
    return tuple(Knot(float(t), float(v), pre_tan_width=1.0, post_tan_width=1.0,
                      pre_tan_slope=0.5, post_tan_slope=0.5)
                 for t, v in zip(times, values, strict=True))


def test_moving_a_run_stops_a_frame_before_the_next_key():
    knots = _knots([0, 10, 12, 20])
    out = move_keys(knots, [1, 2], 30.0, 1.0)
    assert [k.time for k in out] == pytest.approx([0, 17, 19, 20])
    assert [k.value for k in out] == [0, 2, 3, 3]
    out = move_keys(knots, [1, 2], -30.0, 0.0, snap=True)
    assert [k.time for k in out] == [0, 1, 3, 20]


def test_snapped_moves_land_on_whole_frames():
    knots = _knots([0, 10.4, 20])
    out = move_keys(knots, [1], 2.3, 0.0, snap=True)
    assert out[1].time == 12.0
    assert [k.time for k in snap_keys(_knots([0, 3.4, 3.9, 9.6]), [1, 2, 3])] == \
        [0, 3.0, 4.0, 10.0]
    # 3.6 would land 0.1 from 3.9: it stays
    assert [k.time for k in snap_keys(_knots([0, 3.6, 3.9]), [1])] == [0, 3.6, 3.9]


def test_scaling_time_retimes_the_shape_and_never_crosses():
    knots = _knots([10, 20, 30, 40], [0, 5, -5, 0])
    spline = Spline(knots)
    faster = scale_keys(knots, range(4), 10.0, 0.0, 0.75)
    assert [k.time for k in faster] == pytest.approx([10, 17.5, 25, 32.5])
    # The retimed curve is the old one played 4/3 as fast.
    t = np.linspace(10, 32.5, 50)
    np.testing.assert_allclose(evaluate(Spline(faster), t),
                               evaluate(spline, 10 + (t - 10) / 0.75), atol=1e-9)
    crushed = scale_keys(knots, range(4), 10.0, 0.0, 0.001)
    times = [k.time for k in crushed]
    assert all(b - a >= 1.0 - 1e-9 for a, b in itertools.pairwise(times))
    with pytest.raises(ValueError):
        scale_keys(knots, range(4), 10.0, 0.0, -1.0)


def test_scaling_part_of_a_curve_stops_at_its_unselected_neighbour():
    knots = _knots([0, 10, 20, 30])
    out = scale_keys(knots, [1, 2], 10.0, 0.0, 5.0, snap=True)
    assert [k.time for k in out] == [0, 10, 29, 30]
    out = scale_keys(knots, [1, 2], 10.0, 0.0, 1.5, 3.0)
    assert [k.time for k in out] == [0, 10, 25, 30]
    assert [k.value for k in out] == [0, 3, 6, 3]
    assert out[1].post_tan_slope == pytest.approx(0.5 * 3 / 1.5)
    assert out[1].post_tan_width == pytest.approx(1.5)


def test_paste_replaces_the_keys_under_the_pasted_span():
    knots = _knots([0, 10, 20, 30])
    clip = _knots([5, 8], [7, 9])
    out, pasted = paste_keys(knots, clip, 19.0)
    assert [k.time for k in out] == [0, 10, 19, 22, 30]
    assert pasted == [2, 3] and [out[i].value for i in pasted] == [7, 9]


def test_set_knots_is_one_step_and_refuses_disorder():
    from recipe_editor.model.files import load_document

    doc = load_document(None)
    knots = doc.curve("root.rz").knots
    moved = move_keys(knots, range(3, 13), 2.0, 4.0, snap=True)
    doc.set_knots("root.rz", moved, "Move 10 keys")
    assert doc.undo_text == "Move 10 keys" and doc.curve("root.rz").knots == moved
    doc.undo()
    assert doc.curve("root.rz").knots == knots
    with pytest.raises(ValueError, match="must increase"):
        doc.set_knots("root.rz", knots[::-1])
    assert not doc.can_undo


def test_inserting_a_key_keeps_the_curve():
    from recipe_editor.core.ts import Interp
    from recipe_editor.io.shots import load_shot
    from recipe_editor.model.keys import insert_key
    from recipe_editor.resources import DEFAULT_SHOT

    spline = load_shot(DEFAULT_SHOT).avars["root.rz"]
    t = np.linspace(spline.knots[0].time, spline.knots[-1].time, 2000)
    before = evaluate(spline, t)
    for at in (37.3, 100.0, 150.5):
        knots, i = insert_key(spline.knots, at)
        assert knots[i].time == pytest.approx(at) and len(knots) == spline.knot_count + 1
        np.testing.assert_allclose(evaluate(Spline(knots), t), before, atol=1e-9)
    linear = _knots([0, 10])
    linear = (linear[0].with_(next_interp=Interp.LINEAR), linear[1])
    knots, i = insert_key(linear, 2.5)
    assert knots[i].value == pytest.approx(0.25)
    assert insert_key(linear, 10.0) is None and insert_key(linear, 11.0) is None
