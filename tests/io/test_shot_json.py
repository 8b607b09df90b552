"""Shot JSON v1 (docs/shot-format.md): the documented example, byte-stable saves, every rule."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from jsonschema import Draft202012Validator

from recipe_editor.core.shot import BakedAvar, Shot
from recipe_editor.core.ts import ExtrapMode, Extrapolation, Interp, Knot, KnotColumns, Spline
from recipe_editor.io.errors import LoadError
from recipe_editor.io.jsonload import load_schema
from recipe_editor.io.shot_json import (
    dump_shot,
    load_shot_json,
    save_shot_json,
    shot_from_json,
    shot_to_json,
)
from recipe_editor.io.shots import load_shot, save_shot
from recipe_editor.resources import EXAMPLE_SHOTS
from tests.museum import MUSEUM

#: The project's docs folder (in the checkout; the tests check the docs against the code).
DOCS = Path(__file__).resolve().parents[2] / "docs"

EXAMPLES = sorted(EXAMPLE_SHOTS.glob("*.json"))


def doc_example() -> dict[str, Any]:
    """The example in docs/shot-format.md, parsed from the document itself."""
    text = (DOCS / "shot-format.md").read_text(encoding="utf-8")
    block = re.search(r"```json\n(.*?)```", text, re.DOTALL)
    assert block, "docs/shot-format.md lost its example"
    return json.loads(block.group(1))


def museum_shot() -> Shot:
    """Every museum spline plus baked avars (one empty), grouped and dotted names, metadata."""
    avars: dict[str, Spline | BakedAvar] = {f"{name}.rz": s for name, s in MUSEUM.items()}
    avars["mocap/Ear2.L.rx"] = BakedAvar(np.array([-2.5, 0.0, 0.1, 7.25]),
                                         np.array([0.1 + 0.2, -1e-300, 3.0, 1e12]))
    avars["mocap/empty.ry"] = BakedAvar(np.array([]), np.array([]))
    avars["fins/left.ry"] = MUSEUM["dual_valued_jump"]
    return Shot(fps=29.97, start=-10.5, end=250.25, character="fish", avars=avars, loop=True,
                metadata={"source": "museum", "nested": {"list": [1, 2.5, None, "x"]},
                          "unicode": "caf\u00e9 \u2014 Ear2.L"},
                name="museum_shot")


def _write(tmp_path: Path, doc: Any, name: str = "s.json") -> Path:
    p = tmp_path / name
    p.write_text(doc if isinstance(doc, str) else json.dumps(doc), encoding="utf-8")
    return p


def _problems(doc: Any) -> list[tuple[str, str]]:
    with pytest.raises(LoadError) as info:
        shot_from_json(doc, "s.json")
    assert all(p.file == "s.json" for p in info.value.problems)
    return [(p.path, p.message) for p in info.value.problems]


def test_documented_example_loads_to_what_it_says(tmp_path: Path) -> None:
    shot = load_shot(_write(tmp_path, doc_example()))
    assert (shot.name, shot.character, shot.fps, shot.start, shot.end, shot.loop) == (
        "fish_swim_turns", "fish", 24.0, 1.0, 240.0, False)
    assert list(shot.avars) == ["root.rz", "mocap/spine.rx"]
    assert shot.avars["root.rz"] == Spline(
        (Knot(1.0, 0.0, None, Interp.CURVE, 2.0, 0.0, 2.0, 1.5),
         Knot(13.0, 12.0, 10.0, Interp.LINEAR, 4.0, 0.0, 4.0, 0.0)),
        Extrapolation(ExtrapMode.HELD), Extrapolation(ExtrapMode.SLOPED, 0.5))
    assert shot.avars["mocap/spine.rx"] == BakedAvar(np.array([1.0, 2.0, 3.0]),
                                                     np.array([0.1, 0.4, 0.2]))
    assert shot.metadata == {"source": "free-form, preserved on save"}


def test_documented_example_validates_against_the_schema() -> None:
    schema = load_schema("shot-v1.schema.json")
    Draft202012Validator.check_schema(schema)
    assert list(Draft202012Validator(schema).iter_errors(doc_example())) == []


def test_saves_are_canonical_and_byte_stable(tmp_path: Path) -> None:
    first = tmp_path / "first.json"
    save_shot(load_shot(_write(tmp_path, doc_example())), first)
    text = first.read_text(encoding="utf-8")
    assert list(json.loads(text)) == list(doc_example())
    assert text.endswith("}\n")
    second = tmp_path / "second.json"
    save_shot_json(load_shot_json(first), second)
    assert second.read_bytes() == first.read_bytes()


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_shots_load_and_save_byte_for_byte(path: Path, tmp_path: Path) -> None:
    out = tmp_path / path.name
    save_shot(load_shot(path), out)
    assert out.read_bytes() == path.read_bytes()


def test_every_museum_spline_and_baked_avar_round_trips_exactly(tmp_path: Path) -> None:
    shot = museum_shot()
    p = tmp_path / "museum.json"
    save_shot_json(shot, p)
    back = load_shot_json(p)
    assert back == shot
    assert list(back.avars) == list(shot.avars)
    assert p.read_text(encoding="utf-8") == dump_shot(back)


def test_knot_fields_are_written_as_documented() -> None:
    doc = shot_to_json(Shot(avars={"a.rz": Spline(
        (Knot(0.0, 1.0, None, Interp.HELD), Knot(2.0, 3.0, 2.5, Interp.CURVE, 1.0, 0.5, 1.5, -2.0)),
        Extrapolation(ExtrapMode.LOOP_REPEAT, 7.0), Extrapolation(ExtrapMode.SLOPED, -1.0))}))
    spline = doc["avars"][0]["spline"]
    # A slope is meaningful only for sloped extrapolation, so only that one is written.
    assert spline["pre_extrapolation"] == {"mode": "loop_repeat"}
    assert spline["post_extrapolation"] == {"mode": "sloped", "slope": -1.0}
    assert spline["knots"][0] == {"time": 0.0, "value": 1.0, "interp": "held",
                                  "pre_tangent": {"width": 0.0, "slope": 0.0},
                                  "post_tangent": {"width": 0.0, "slope": 0.0}}
    assert spline["knots"][1]["pre_value"] == 2.5
    assert list(spline["knots"][1]) == ["time", "value", "pre_value", "interp", "pre_tangent",
                                        "post_tangent"]


def test_defaults_for_optional_fields() -> None:
    shot = shot_from_json({"format": "animation-shot", "version": 1, "fps": 30,
                           "frame_range": [0, 10], "avars": [
                               {"name": "a.rz", "spline": {"knots": [{"time": 0, "value": 1}]}}]},
                          "x")
    assert (shot.name, shot.character, shot.loop, shot.metadata) == ("", "", False, {})
    assert shot.avars["a.rz"] == Spline((Knot(0.0, 1.0),))


@pytest.mark.parametrize("edit,path,words", [
    (lambda d: d["avars"][0]["spline"]["knots"][1].update(time=1.0),
     "$.avars[0].spline.knots[1].time", "knot times must increase strictly (1.0 after 1.0)"),
    (lambda d: d["avars"][1].update(name="root.rz"),
     "$.avars[1].name", "duplicate avar name 'root.rz' (first at $.avars[0])"),
    (lambda d: d["avars"][1]["baked"].update(values=[1.0, 2.0]),
     "$.avars[1].baked.values", "2 values for 3 times"),
    (lambda d: d["avars"][1]["baked"].update(times=[1.0, 3.0, 2.0]),
     "$.avars[1].baked.times[2]", "sample times must increase strictly (2.0 after 3.0)"),
    (lambda d: d.update(frame_range=[10.0, 5.0]),
     "$.frame_range", "start 10.0 is after end 5.0"),
    (lambda d: d.update(frame_range=[1.0]), "$.frame_range", "[start, end]"),
    (lambda d: d.update(fps=0), "$.fps", "out of range: must be in (0, 1000]"),
    (lambda d: d.update(fps=1001), "$.fps", "out of range: must be in (0, 1000]"),
    (lambda d: d.update(fps="24"), "$.fps", 'must be a number, got "24"'),
    (lambda d: d["avars"][0]["spline"]["knots"][0].update(time="1.0"),
     "$.avars[0].spline.knots[0].time", "must be a number"),
    (lambda d: d["avars"][0]["spline"]["knots"][0]["pre_tangent"].update(width=-1.0),
     "$.avars[0].spline.knots[0].pre_tangent.width", "in [0, 10000000]"),
    (lambda d: d["avars"][0]["spline"]["knots"][0].update(interp="bezier"),
     "$.avars[0].spline.knots[0].interp", '"bezier" is not one of "held", "linear", "curve"'),
    (lambda d: d["avars"][0]["spline"]["pre_extrapolation"].update(slope=1.0),
     "$.avars[0].spline.pre_extrapolation", '"slope" is only allowed with mode "sloped"'),
    (lambda d: d["avars"][0]["spline"]["post_extrapolation"].update(mode="cycle"),
     "$.avars[0].spline.post_extrapolation.mode", "is not one of"),
    (lambda d: d["avars"][1].update(spline={"knots": []}),
     "$.avars[1]", 'exactly one of "spline" or "baked"'),
    (lambda d: d["avars"][1].pop("baked"), "$.avars[1]", 'exactly one of "spline" or "baked"'),
    (lambda d: d["avars"][1].update(name="spine"), "$.avars[1].name", "joint.attr"),
    (lambda d: d["avars"][0]["spline"]["knots"][0].update(tension=1),
     "$.avars[0].spline.knots[0].tension", "unknown key 'tension'"),
    (lambda d: d.update(loop="no"), "$.loop", "must be a boolean"),
    (lambda d: d["avars"][1]["baked"]["values"].__setitem__(1, 1e13),
     "$.avars[1].baked.values[1]", "out of range"),
    (lambda d: d["avars"][1]["baked"]["times"].__setitem__(0, "1"),
     "$.avars[1].baked.times[0]", "must be a number"),
])
def test_bad_shots_name_the_path(edit: Any, path: str, words: str) -> None:
    doc = doc_example()
    edit(doc)
    [(where, msg)] = _problems(doc)
    assert where == path
    assert words in msg


def test_every_problem_is_collected_in_document_order() -> None:
    doc = doc_example()
    doc["fps"] = -1
    doc["avars"][0]["spline"]["knots"][1]["time"] = 0.5
    doc["avars"][1]["name"] = "root.rz"
    doc["avars"][1]["baked"]["values"] = [1.0]
    assert [w for w, _ in _problems(doc)] == [
        "$.fps", "$.avars[0].spline.knots[1].time", "$.avars[1].name", "$.avars[1].baked.values"]


def test_a_big_baked_avar_is_checked_exactly_and_quickly() -> None:
    doc = doc_example()
    n = 200_000
    doc["avars"][1]["baked"] = {"times": [float(i) for i in range(n)],
                                "values": [float(i % 7) for i in range(n)]}
    shot = shot_from_json(doc, "x")
    assert shot.avars["mocap/spine.rx"].times.size == n
    doc["avars"][1]["baked"]["values"][123_456] = "3.0"
    doc["avars"][1]["baked"]["times"][150_000] = 5.0
    assert [w for w, _ in _problems(doc)] == ["$.avars[1].baked.times[150000]",
                                              "$.avars[1].baked.values[123456]"]


@pytest.mark.parametrize("version,words", [(99, "newer than this build reads"),
                                           (0, "unknown")])
def test_unknown_versions(version: int, words: str) -> None:
    doc = doc_example()
    doc["version"] = version
    [(where, msg)] = _problems(doc)
    assert where == "$.version" and words in msg and "reads version 1" in msg


def test_a_recipe_is_not_a_shot() -> None:
    [(where, msg)] = _problems({"format": "animation-recipe", "version": 1})
    assert where == "$.format" and '"animation-shot"' in msg


# ---------------------------------------------------------------- schema agrees with loader

_STRUCTURAL_BAD: dict[str, Any] = {
    "fps_string": lambda d: d.update(fps="24"),
    "fps_zero": lambda d: d.update(fps=0),
    "range_len": lambda d: d.update(frame_range=[1, 2, 3]),
    "unknown_key": lambda d: d.update(frames=3),
    "no_avars": lambda d: d.pop("avars"),
    "both_kinds": lambda d: d["avars"][0].update(baked={"times": [], "values": []}),
    "bad_interp": lambda d: d["avars"][0]["spline"]["knots"][0].update(interp="cubic"),
    "neg_width": lambda d: d["avars"][0]["spline"]["knots"][0]["post_tangent"].update(width=-2),
    "slope_on_held": lambda d: d["avars"][0]["spline"]["pre_extrapolation"].update(slope=0.0),
    "bad_name": lambda d: d["avars"][0].update(name="root"),
    "baked_string": lambda d: d["avars"][1]["baked"]["values"].__setitem__(0, "0.1"),
    "missing_value": lambda d: d["avars"][0]["spline"]["knots"][0].pop("value"),
}
_LOADER_ONLY_BAD: dict[str, Any] = {
    "range_backwards": lambda d: d.update(frame_range=[5, 1]),
    "knots_unordered": lambda d: d["avars"][0]["spline"]["knots"][1].update(time=0.0),
    "baked_lengths": lambda d: d["avars"][1]["baked"].update(values=[1.0]),
    "duplicate_names": lambda d: d["avars"][1].update(name="root.rz"),
}


def _schema_ok(doc: Any) -> bool:
    return not list(Draft202012Validator(load_schema("shot-v1.schema.json")).iter_errors(doc))


def _loader_ok(doc: Any) -> bool:
    try:
        shot_from_json(doc, "x")
    except LoadError:
        return False
    return True


@pytest.mark.parametrize("name", sorted(_STRUCTURAL_BAD))
def test_schema_and_loader_both_refuse(name: str) -> None:
    doc = doc_example()
    _STRUCTURAL_BAD[name](doc)
    assert not _schema_ok(doc)
    assert not _loader_ok(doc)


@pytest.mark.parametrize("name", sorted(_LOADER_ONLY_BAD))
def test_rules_beyond_the_schema_are_the_loaders(name: str) -> None:
    doc = doc_example()
    _LOADER_ONLY_BAD[name](doc)
    assert _schema_ok(doc)
    assert not _loader_ok(doc)


def test_museum_shot_document_is_schema_valid() -> None:
    assert _schema_ok(json.loads(dump_shot(museum_shot())))


_knot_values = st.one_of(st.floats(allow_nan=False, allow_infinity=False, width=64),
                         st.integers(-10**13, 10**13), st.booleans(), st.none(),
                         st.sampled_from(["1.0", "curve", "held", ""]))
_tangents = st.one_of(_knot_values, st.dictionaries(
    st.sampled_from(["width", "slope", "other"]), _knot_values, max_size=3))
_knots = st.one_of(_knot_values, st.dictionaries(
    st.sampled_from(["time", "value", "pre_value", "interp", "pre_tangent", "post_tangent",
                     "extra"]),
    st.one_of(_knot_values, _tangents), max_size=7))


@given(_knots)
@settings(max_examples=300)
def test_quick_knot_check_never_accepts_what_the_schema_refuses(knot: Any) -> None:
    from recipe_editor.io.shot_json import _knot_checker

    schema = load_schema("shot-v1.schema.json")
    validator = Draft202012Validator({"$ref": "#/$defs/knot", "$defs": schema["$defs"]})
    if _knot_checker()(knot):
        assert validator.is_valid(knot)


def test_a_save_that_could_not_be_loaded_again_is_refused(tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    from recipe_editor.io import shot_json

    p = tmp_path / "s.json"
    save_shot_json(museum_shot(), p)
    before = p.read_bytes()
    monkeypatch.setattr(shot_json, "MAX_SHOT_BYTES", len(before) - 1)
    with pytest.raises(ValueError, match=r"save it as \.usdc"):
        save_shot_json(museum_shot().with_avar("extra.rz", MUSEUM["flat"]), p)
    assert p.read_bytes() == before


def test_the_documented_example_is_exactly_what_the_editor_saves() -> None:
    text = (DOCS / "shot-format.md").read_text(encoding="utf-8")
    block = re.search(r"```json\n(.*?)```", text, re.DOTALL)
    assert block
    assert dump_shot(shot_from_json(doc_example(), "x")) == block.group(1)


_EXTRAP = st.fixed_dictionaries(
    {"mode": st.sampled_from(["held", "sloped", "linear", "loop_repeat", "spin", 3])},
    optional={"slope": st.floats(allow_nan=False) | st.booleans() | st.text(max_size=2),
              "x": st.none()})


@given(st.dictionaries(
    st.sampled_from(["name", "spline", "baked", "colour"]),
    st.sampled_from(["root.rz", "root", "a b.rz", "g/j.rz", ""]) | st.none()
    | st.dictionaries(st.sampled_from(["pre_extrapolation", "post_extrapolation", "knots",
                                       "times", "values", "x"]),
                      _EXTRAP | st.just([]) | st.just([1.0]) | st.none(), max_size=4),
    max_size=4))
def test_the_quick_avar_check_accepts_nothing_the_schema_refuses(avar: dict) -> None:
    """Avar entries (lists emptied) the quick check passes skip the schema: it must agree."""
    from recipe_editor.io import shot_json

    if shot_json._avar_ok(avar):
        schema = load_schema(shot_json.SCHEMA)
        check = Draft202012Validator({"$ref": "#/$defs/avar", "$defs": schema["$defs"]})
        assert not list(check.iter_errors(avar))


def test_a_shot_too_big_for_json_is_refused_before_it_is_written_out(tmp_path: Path) -> None:
    """400,000 knots cannot fit in 50 MB: refused at once, with one line, nothing written."""
    n = 400_000
    t = np.arange(n, dtype=float)
    shot = Shot(start=0.0, end=float(n), avars={"a.rz": Spline.from_columns(
        KnotColumns.adopt(t, np.zeros(n), np.zeros(n), np.zeros(n, dtype=bool),
                          np.full(n, 2, dtype=np.int8), np.zeros(n), np.zeros(n),
                          np.zeros(n), np.zeros(n)))})
    with pytest.raises(ValueError, match=r"over \d+ MB as JSON, over the 50 MB .* \.usdc"):
        save_shot(shot, tmp_path / "big.json")
    assert not (tmp_path / "big.json").exists()


_BIG = st.sampled_from([0.0, 1.5, -3.0, 9.9e6, 1.1e7, -1.1e7, 2e12, -5e11, 1e13])


@settings(max_examples=60)
@given(st.lists(st.tuples(_BIG, _BIG, _BIG, st.booleans()), min_size=1, max_size=4),
       st.lists(st.tuples(_BIG, _BIG), max_size=3), _BIG,
       st.sampled_from(["root.rz", "root", "g/j.rz"]))
def test_checking_a_shot_in_bulk_says_what_reloading_its_document_says(
        knots: list, samples: list, slope: float, name: str) -> None:
    """``check_shot`` (columns checked in bulk) refuses exactly the shots whose JSON document
    the loader refuses."""
    from recipe_editor.io.shot_json import check_loadable_shot, check_shot, shot_to_json

    times = sorted({k[0] for k in knots})
    spline = Spline(tuple(Knot(t, v, pre_value=v if dual else None, pre_tan_width=abs(w),
                               post_tan_slope=w)
                          for t, (_, v, w, dual) in zip(times, knots, strict=False)),
                    Extrapolation(ExtrapMode.SLOPED, slope))
    st_times = sorted({s[0] for s in samples})
    baked = BakedAvar(np.array(st_times), np.array([s[1] for s in samples][:len(st_times)]))
    shot = Shot(start=0.0, end=10.0, avars={name: spline, "b.rz": baked})
    verdicts = []
    for check in (lambda: check_shot(shot, "s.json"),
                  lambda: check_loadable_shot(shot_to_json(shot), "s.json")):
        try:
            check()
            verdicts.append(True)
        except ValueError:
            verdicts.append(False)
    assert verdicts[0] == verdicts[1]
