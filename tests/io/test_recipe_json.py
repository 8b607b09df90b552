"""Recipe JSON v1: the spec example, canonical byte-stable saves, and every rule's Problem."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st
from jsonschema import Draft202012Validator

from recipe_editor.core.recipe_types import Filter, Fit, Ingredient, Recipe, Target
from recipe_editor.io import recipe_json
from recipe_editor.io.errors import LoadError
from recipe_editor.io.jsonload import load_schema
from recipe_editor.io.recipe_json import (
    dump_recipe,
    load_recipe,
    recipe_from_json,
    recipe_to_json,
    save_recipe,
)
from recipe_editor.resources import RESOURCES

#: The example of the shared spec ``recipe-format.md``, verbatim (hand formatting and all).
SPEC_EXAMPLE = """\
{
  "format": "animation-recipe",
  "version": 1,
  "name": "fish_swim",
  "character": "fish",
  "description": "Tail follows the root's swing with growing lag; fins flap with it.",
  "ingredients": [
    {
      "name": "tail",
      "source": "root.rz",
      "filter": {"type": "highpass", "cutoff_period": 48.0},
      "targets": [
        {"avar": "spine1.rz", "scale": 1.10, "offset": 0.0, "shift": 2.0},
        {"avar": "spine2.rz", "scale": 1.25, "offset": 0.0, "shift": 4.0},
        {"avar": "tail.rz",   "scale": 1.60, "offset": 0.0, "shift": 6.5}
      ]
    },
    {
      "name": "left_fin",
      "source": "root.rz",
      "targets": [{"avar": "fin_l.ry", "scale": -0.5, "offset": 10.0, "shift": 1.0}]
    }
  ],
  "metadata": {"author_note": "free-form, preserved on save"}
}
"""

BUNDLED = sorted((RESOURCES / "recipes").glob("*.json"))


def spec_doc() -> dict[str, Any]:
    return json.loads(SPEC_EXAMPLE)


def _write(tmp_path: Path, doc: Any, name: str = "r.json") -> Path:
    p = tmp_path / name
    p.write_text(doc if isinstance(doc, str) else json.dumps(doc), encoding="utf-8")
    return p


def _problems(doc: Any, file: str = "r.json") -> list[tuple[str, str]]:
    with pytest.raises(LoadError) as info:
        recipe_from_json(doc, file)
    assert all(p.file == file for p in info.value.problems)
    return [(p.path, p.message) for p in info.value.problems]


def test_spec_example_loads_to_the_recipe_it_describes(tmp_path: Path) -> None:
    r = load_recipe(_write(tmp_path, SPEC_EXAMPLE))
    assert r == Recipe(
        name="fish_swim",
        character="fish",
        description="Tail follows the root's swing with growing lag; fins flap with it.",
        ingredients=(
            Ingredient("tail", "root.rz", (
                Target("spine1.rz", 1.10, 0.0, 2.0),
                Target("spine2.rz", 1.25, 0.0, 4.0),
                Target("tail.rz", 1.60, 0.0, 6.5),
            ), Filter("highpass", 48.0)),
            Ingredient("left_fin", "root.rz", (Target("fin_l.ry", -0.5, 10.0, 1.0),)),
        ),
        metadata={"author_note": "free-form, preserved on save"},
    )


def test_spec_example_validates_against_the_schema() -> None:
    schema = load_schema("recipe-v1.schema.json")
    Draft202012Validator.check_schema(schema)
    assert list(Draft202012Validator(schema).iter_errors(spec_doc())) == []


def _keys_in_order(value: Any) -> Any:
    if isinstance(value, dict):
        return [(k, _keys_in_order(v)) for k, v in value.items()]
    if isinstance(value, list):
        return [_keys_in_order(v) for v in value]
    return None


def test_saving_writes_the_spec_key_order_indentation_and_newline(tmp_path: Path) -> None:
    out = tmp_path / "saved.json"
    save_recipe(load_recipe(_write(tmp_path, SPEC_EXAMPLE)), out)
    text = out.read_text(encoding="utf-8")
    assert _keys_in_order(json.loads(text)) == _keys_in_order(spec_doc())
    assert text.endswith("}\n")
    lines = text.splitlines()
    assert lines[1] == '  "format": "animation-recipe",'
    assert '      "filter": {"type": "highpass", "cutoff_period": 48.0},' in lines
    assert '        {"avar": "tail.rz", "scale": 1.6, "offset": 0.0, "shift": 6.5}' in lines
    assert all((len(ln) - len(ln.lstrip(" "))) % 2 == 0 for ln in lines)


def test_saved_spec_example_is_reproduced_byte_for_byte(tmp_path: Path) -> None:
    first = tmp_path / "first.json"
    save_recipe(load_recipe(_write(tmp_path, SPEC_EXAMPLE)), first)
    second = tmp_path / "second.json"
    save_recipe(load_recipe(first), second)
    assert second.read_bytes() == first.read_bytes()
    assert dump_recipe(load_recipe(first)).encode() == first.read_bytes()


@pytest.mark.parametrize("path", BUNDLED, ids=[p.name for p in BUNDLED])
def test_bundled_recipes_load_and_save_byte_for_byte(path: Path, tmp_path: Path) -> None:
    out = tmp_path / path.name
    save_recipe(load_recipe(path), out)
    assert out.read_bytes() == path.read_bytes()


def test_optional_parts_are_written_only_when_present() -> None:
    r = Recipe("r", (
        Ingredient("a", "root.rz", (Target("s1.rz", 2.0, 0.5, 1.0, fit=Fit(0.98, 0.4)),),
                   Filter("lowpass", 12.0, order=4.0)),
        Ingredient("b", "root.rx", (Target("s1.rx"),), Filter("highpass", 30.0)),
        Ingredient("c", "root.ry", (Target("s1.ry"),)),
    ))
    doc = recipe_to_json(r)
    a, b, c = doc["ingredients"]
    assert a["filter"] == {"type": "lowpass", "cutoff_period": 12.0, "order": 4.0}
    assert a["targets"][0] == {"avar": "s1.rz", "scale": 2.0, "offset": 0.5, "shift": 1.0,
                               "fit": {"r2": 0.98, "rms": 0.4}}
    assert b["filter"] == {"type": "highpass", "cutoff_period": 30.0}
    assert "filter" not in c and "fit" not in c["targets"][0]
    assert recipe_from_json(json.loads(dump_recipe(r)), "x") == r


def test_null_filter_and_defaults_load(tmp_path: Path) -> None:
    doc = spec_doc()
    doc["ingredients"][1]["filter"] = None
    doc["ingredients"][1]["targets"] = [{"avar": "fin_l.ry"}]
    del doc["character"], doc["description"], doc["metadata"]
    r = recipe_from_json(doc, "x")
    assert r.ingredients[1].filter is None
    assert r.ingredients[1].targets[0] == Target("fin_l.ry", 1.0, 0.0, 0.0)
    assert (r.character, r.description, r.metadata) == ("", "", {})


def test_metadata_is_preserved_unchanged(tmp_path: Path) -> None:
    doc = spec_doc()
    doc["metadata"] = {"z_first": 1, "a": [1, 2.5, None, True, {"nested": ["x", {}]}],
                       "unicode": "Ear2.L \u2014 caf\u00e9", "int": 3, "float": 3.0}
    p = _write(tmp_path, doc)
    out = tmp_path / "out.json"
    save_recipe(load_recipe(p), out)
    back = json.loads(out.read_text(encoding="utf-8"))["metadata"]
    assert back == doc["metadata"]
    assert list(back) == list(doc["metadata"])
    assert type(back["int"]) is int and type(back["float"]) is float
    assert out.read_bytes() == dump_recipe(load_recipe(out)).encode()


def test_every_problem_of_a_file_is_collected() -> None:
    doc = spec_doc()
    doc["ingredients"][0]["targets"][0]["scale"] = "1.1"
    doc["ingredients"][0]["targets"][2]["shift"] = 5e6
    doc["ingredients"][0]["colour"] = "red"
    del doc["ingredients"][1]["source"]
    doc["ingredients"][1]["targets"][0]["avar"] = ""
    doc["extra"] = 1
    paths = [w for w, _ in _problems(doc)]
    assert paths == [
        "$.ingredients[0].targets[0].scale",
        "$.ingredients[0].targets[2].shift",
        "$.ingredients[0].colour",
        "$.ingredients[1].targets[0].avar",
        "$.ingredients[1].source",  # a missing key sorts after its object's present keys
        "$.extra",
    ]


@pytest.mark.parametrize("edit,path,words", [
    (lambda d: d["ingredients"][1]["targets"][0].update(scale="-0.5"),
     "$.ingredients[1].targets[0].scale", 'must be a number, got "-0.5"'),
    (lambda d: d["ingredients"][0].update(filter={"type": "bandpass", "cutoff_period": 4.0}),
     "$.ingredients[0].filter.type", '"bandpass" is not one of "highpass", "lowpass"'),
    (lambda d: d["ingredients"][0].update(filter="highpass"),
     "$.ingredients[0].filter", "null or a filter object"),
    (lambda d: d["ingredients"][0]["filter"].update(q=2),
     "$.ingredients[0].filter.q", "unknown key 'q'"),
    (lambda d: d["ingredients"][0]["targets"][1].update(weight=1),
     "$.ingredients[0].targets[1].weight", "unknown key 'weight'"),
    (lambda d: d["ingredients"][0]["targets"][1].update(fit={"r2": 0.9}),
     "$.ingredients[0].targets[1].fit.rms", "missing (required)"),
    (lambda d: d.update(name=""), "$.name", "must not be empty"),
    (lambda d: d["ingredients"][0].update(name=""), "$.ingredients[0].name", "must not be empty"),
    (lambda d: d["ingredients"][0].update(source="root"), "$.ingredients[0].source",
     "joint.attr or group/joint.attr"),
    (lambda d: d["ingredients"][0]["targets"][0].update(avar="spine 1.rz"),
     "$.ingredients[0].targets[0].avar", "joint.attr"),
    (lambda d: d["ingredients"][0]["targets"][0].update(avar=7),
     "$.ingredients[0].targets[0].avar", "must be a string, got 7"),
    (lambda d: d.update(ingredients={}), "$.ingredients", "must be an array"),
    (lambda d: d.update(metadata=[]), "$.metadata", "must be an object"),
])
def test_structural_problems_name_the_path(edit: Any, path: str, words: str) -> None:
    doc = spec_doc()
    edit(doc)
    [(where, msg)] = _problems(doc)
    assert where == path
    assert words in msg


@pytest.mark.parametrize("field,bad,good,range_text", [
    ("scale", 1.5e6, -1e6, "in [-1000000, 1000000]"),
    ("shift", -2e6, 1e6, "in [-1000000, 1000000]"),
    ("offset", 2e9, -1e9, "in [-1000000000, 1000000000]"),
])
def test_target_numbers_outside_sensible_ranges(field: str, bad: float, good: float,
                                                range_text: str) -> None:
    doc = spec_doc()
    doc["ingredients"][0]["targets"][0][field] = bad
    [(where, msg)] = _problems(doc)
    assert where == f"$.ingredients[0].targets[0].{field}"
    assert msg.endswith(f"is out of range: must be {range_text}")
    doc["ingredients"][0]["targets"][0][field] = good
    recipe_from_json(doc, "x")


@pytest.mark.parametrize("cutoff,order,where,range_text", [
    (0.0, None, "cutoff_period", "in (0, 1000000]"),
    (-5.0, None, "cutoff_period", "in (0, 1000000]"),
    (2e6, None, "cutoff_period", "in (0, 1000000]"),
    (48.0, 0.0, "order", "in (0, 100]"),
    (48.0, 101.0, "order", "in (0, 100]"),
])
def test_filter_numbers_outside_sensible_ranges(cutoff: float, order: float | None, where: str,
                                                range_text: str) -> None:
    doc = spec_doc()
    doc["ingredients"][0]["filter"] = {"type": "highpass", "cutoff_period": cutoff}
    if order is not None:
        doc["ingredients"][0]["filter"]["order"] = order
    [(path, msg)] = _problems(doc)
    assert path == f"$.ingredients[0].filter.{where}"
    assert range_text in msg


def test_fit_ranges() -> None:
    doc = spec_doc()
    doc["ingredients"][0]["targets"][0]["fit"] = {"r2": 1.5, "rms": -0.1}
    assert [w for w, _ in _problems(doc)] == ["$.ingredients[0].targets[0].fit.r2",
                                              "$.ingredients[0].targets[0].fit.rms"]
    doc["ingredients"][0]["targets"][0]["fit"] = {"r2": -3.0, "rms": 0.0}
    assert recipe_from_json(doc, "x").ingredients[0].targets[0].fit == Fit(-3.0, 0.0)


def test_avar_names_with_groups_and_dotted_joints_are_accepted() -> None:
    doc = spec_doc()
    doc["ingredients"][0]["source"] = "fins/left.ry"
    doc["ingredients"][0]["targets"][0]["avar"] = "Ear2.L.rx"
    doc["ingredients"][0]["targets"][1]["avar"] = "rig/Ear3.L.rx"
    r = recipe_from_json(doc, "x")
    assert r.ingredients[0].targets[0].avar == "Ear2.L.rx"


@pytest.mark.parametrize("version,words", [
    (99, "version 99 is newer than this build reads (it reads version 1)"),
    (2, "version 2 is newer than this build reads"),
    (0, "version 0 is unknown; this build reads version 1"),
    ("1", "must be an integer"),
])
def test_unknown_versions_are_refused_whole(version: object, words: str) -> None:
    doc = spec_doc()
    doc["version"] = version
    doc["ingredients"] = "even this broken part is not looked at"
    [(where, msg)] = _problems(doc)
    assert where == "$.version" and words in msg


@pytest.mark.parametrize("doc,where", [
    ({"format": "animation-shot", "version": 1}, "$.format"),
    ({"version": 1, "name": "x", "ingredients": []}, "$.format"),
    ([], "$"),
])
def test_wrong_format(doc: Any, where: str) -> None:
    [(path, msg)] = _problems(doc)
    assert path == where and "animation-recipe" in msg


def test_an_old_version_is_upgraded_through_the_registry(monkeypatch: pytest.MonkeyPatch) -> None:
    def v0_to_v1(d: dict[str, Any]) -> dict[str, Any]:
        d = dict(d)
        d["name"] = d.pop("title")
        return d

    monkeypatch.setattr(recipe_json, "UPGRADES", {0: v0_to_v1})
    doc = spec_doc()
    doc["version"] = 0
    doc["title"] = doc.pop("name")
    assert recipe_from_json(doc, "old.json").name == "fish_swim"


def test_an_avar_is_a_target_of_at_most_one_ingredient() -> None:
    doc = spec_doc()
    doc["ingredients"][1]["targets"][0]["avar"] = "spine2.rz"
    [(where, msg)] = _problems(doc)
    assert where == "$.ingredients[1].targets[0].avar"
    assert "spine2.rz" in msg and "tail" in msg


def test_a_target_is_never_its_own_source() -> None:
    doc = spec_doc()
    doc["ingredients"][0]["targets"][1]["avar"] = "root.rz"
    [(where, msg)] = _problems(doc)
    assert where == "$.ingredients[0].targets[1].avar" and "root.rz" in msg


def test_a_chain_loads_and_a_cycle_is_refused_naming_its_avars() -> None:
    chain = spec_doc()
    chain["ingredients"][1]["source"] = "tail.rz"
    recipe_from_json(chain, "x")
    cycle = copy.deepcopy(chain)
    cycle["ingredients"][0]["source"] = "fin_l.ry"
    problems = _problems(cycle)
    assert problems, "a cycle must be refused"
    assert all(w.startswith("$.ingredients[") for w, _ in problems)
    text = " ".join(m for _, m in problems)
    assert "cycle" in text and "fin_l.ry" in text and "tail.rz" in text


def test_load_recipe_reports_file_problems(tmp_path: Path) -> None:
    with pytest.raises(LoadError) as info:
        load_recipe(tmp_path / "missing.json")
    assert str(info.value) == f"{tmp_path / 'missing.json'}: no such file"
    big = tmp_path / "big.json"
    with big.open("wb") as fh:
        fh.truncate(6 * 1024 * 1024)
    with pytest.raises(LoadError, match="over the 5 MB limit"):
        load_recipe(big)


# ---------------------------------------------------------------- schema agrees with loader

_STRUCTURAL_BAD: dict[str, Any] = {
    "wrong_format": lambda d: d.update(format="animation-shot"),
    "version_99": lambda d: d.update(version=99),
    "string_number": lambda d: d["ingredients"][0]["targets"][0].update(scale="1.1"),
    "unknown_top_key": lambda d: d.update(colour="red"),
    "unknown_target_key": lambda d: d["ingredients"][0]["targets"][0].update(weight=2),
    "missing_name": lambda d: d.pop("name"),
    "missing_targets": lambda d: d["ingredients"][0].pop("targets"),
    "empty_source": lambda d: d["ingredients"][0].update(source=""),
    "bad_avar": lambda d: d["ingredients"][0]["targets"][0].update(avar="no_attr"),
    "bad_filter_type": lambda d: d["ingredients"][0]["filter"].update(type="notch"),
    "zero_cutoff": lambda d: d["ingredients"][0]["filter"].update(cutoff_period=0),
    "huge_scale": lambda d: d["ingredients"][0]["targets"][0].update(scale=1e7),
    "huge_shift": lambda d: d["ingredients"][0]["targets"][0].update(shift=-1e7),
    "bool_scale": lambda d: d["ingredients"][0]["targets"][0].update(scale=True),
    "fit_without_rms": lambda d: d["ingredients"][0]["targets"][0].update(fit={"r2": 1}),
    "metadata_list": lambda d: d.update(metadata=[1]),
}
_SEMANTIC_BAD: dict[str, Any] = {
    "target_twice": lambda d: d["ingredients"][1]["targets"][0].update(avar="tail.rz"),
    "own_source": lambda d: d["ingredients"][1]["targets"][0].update(avar="root.rz"),
}
_GOOD: dict[str, Any] = {
    "spec": lambda d: None,
    "null_filter": lambda d: d["ingredients"][0].update(filter=None),
    "with_fit_and_order": lambda d: (
        d["ingredients"][0]["targets"][0].update(fit={"r2": 0.5, "rms": 0.1}),
        d["ingredients"][0]["filter"].update(order=8)),
    "no_ingredients": lambda d: d.update(ingredients=[]),
    "ints_for_floats": lambda d: d["ingredients"][0]["targets"][0].update(scale=2, shift=-3),
}


def _schema_ok(doc: Any) -> bool:
    return not list(Draft202012Validator(load_schema("recipe-v1.schema.json")).iter_errors(doc))


def _loader_ok(doc: Any) -> bool:
    try:
        recipe_from_json(doc, "x")
    except LoadError:
        return False
    return True


@pytest.mark.parametrize("name", sorted(_STRUCTURAL_BAD))
def test_schema_and_loader_both_refuse_structural_problems(name: str) -> None:
    doc = spec_doc()
    _STRUCTURAL_BAD[name](doc)
    assert not _schema_ok(doc)
    assert not _loader_ok(doc)


@pytest.mark.parametrize("name", sorted(_GOOD))
def test_schema_and_loader_both_accept_good_files(name: str) -> None:
    doc = spec_doc()
    _GOOD[name](doc)
    assert _schema_ok(doc)
    assert _loader_ok(doc)


@pytest.mark.parametrize("name", sorted(_SEMANTIC_BAD))
def test_semantic_rules_are_the_loaders_alone(name: str) -> None:
    doc = spec_doc()
    _SEMANTIC_BAD[name](doc)
    assert _schema_ok(doc)
    assert not _loader_ok(doc)


def test_the_spec_copy_holds_the_example_and_its_saved_form() -> None:
    import re

    spec_path = Path(__file__).resolve().parents[2] / "docs" / "spec" / "recipe-format.md"
    spec = spec_path.read_text(encoding="utf-8")
    blocks = re.findall(r"```json\n(.*?)```", spec, re.DOTALL)
    # The contract's own example first, then the notes' "as saved" form of it.
    assert len(blocks) == 2
    assert blocks[0] == SPEC_EXAMPLE
    assert dump_recipe(recipe_from_json(spec_doc(), "x")) == blocks[1]


_NUMBERS = (st.floats(allow_nan=False) | st.integers(-10**13, 10**13) | st.booleans()
            | st.none() | st.text(max_size=3))


@given(st.dictionaries(st.sampled_from(["avar", "scale", "offset", "shift", "fit", "colour"]),
                       _NUMBERS | st.sampled_from(["root.rz", "a b.rz", "tail", "x.y.rz"])
                       | st.fixed_dictionaries({"r2": _NUMBERS, "rms": _NUMBERS}),
                       max_size=6),
       st.dictionaries(st.sampled_from(["name", "source", "filter", "targets", "x"]),
                       st.sampled_from(["", "tail", "root.rz", None, []])
                       | st.fixed_dictionaries({"type": st.sampled_from(["highpass", "band"]),
                                                "cutoff_period": _NUMBERS,
                                                "order": _NUMBERS}),
                       max_size=5))
def test_the_quick_checks_accept_nothing_the_schema_refuses(target: dict, ingredient: dict) -> None:
    """Targets and ingredients the quick checks pass skip the schema: it must agree."""
    schema = load_schema(recipe_json.SCHEMA)
    if recipe_json._target_ok(target):
        check = Draft202012Validator({"$ref": "#/$defs/target", "$defs": schema["$defs"]})
        assert not list(check.iter_errors(target))
    if recipe_json._ingredient_ok(ingredient):
        check = Draft202012Validator({"$ref": "#/$defs/ingredient", "$defs": schema["$defs"]})
        assert not list(check.iter_errors(ingredient))


def test_a_recipe_of_85000_targets_loads(tmp_path: Path) -> None:
    """Near the 5 MB limit: the schema runs on the skeleton, the quick check on each target."""
    targets = [{"avar": f"j{i:05d}.rz", "scale": 1.0, "offset": 0.0, "shift": 0.5}
               for i in range(85_000)]
    doc = {"format": "animation-recipe", "version": 1, "name": "big",
           "ingredients": [{"name": "body", "source": "root.rz", "targets": targets}]}
    path = tmp_path / "big.json"
    path.write_text(json.dumps(doc, separators=(",", ":")), encoding="utf-8")
    assert path.stat().st_size < recipe_json.MAX_RECIPE_BYTES
    recipe = load_recipe(path)
    assert len(recipe.ingredients[0].targets) == 85_000
    targets[40_000]["scale"] = 2e6
    path.write_text(json.dumps(doc, separators=(",", ":")), encoding="utf-8")
    with pytest.raises(LoadError) as info:
        load_recipe(path)
    assert [p.path for p in info.value.problems] == ["$.ingredients[0].targets[40000].scale"]
