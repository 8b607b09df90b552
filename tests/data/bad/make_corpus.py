"""Write the corpus of broken files and ``expected.json`` (what each must be refused with).

Run ``python tests/data/bad/make_corpus.py`` after changing a case; the files are
committed, and ``tests/io/test_bad_corpus.py`` checks they match this script.
Each case is a small variation of a valid file, written by hand here, with the
substring its first matching problem must contain and the JSON path (``""``
when the problem has none). ``docs/robustness.md`` describes the corpus.
"""

from __future__ import annotations

import copy
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent

RECIPE: dict[str, Any] = {
    "format": "animation-recipe",
    "version": 1,
    "name": "fish_swim",
    "character": "fish",
    "description": "Tail follows the root.",
    "ingredients": [
        {
            "name": "tail",
            "source": "root.rz",
            "filter": {"type": "highpass", "cutoff_period": 48.0},
            "targets": [
                {"avar": "spine1.rz", "scale": 1.1, "offset": 0.0, "shift": 2.0},
                {"avar": "tail.rz", "scale": 1.6, "offset": 0.0, "shift": 6.5,
                 "fit": {"r2": 0.98, "rms": 0.4}},
            ],
        },
        {
            "name": "left_fin",
            "source": "root.rz",
            "targets": [{"avar": "fin_l.ry", "scale": -0.5, "offset": 10.0, "shift": 1.0}],
        },
    ],
    "metadata": {"note": "corpus base"},
}

SHOT: dict[str, Any] = {
    "format": "animation-shot",
    "version": 1,
    "name": "corpus",
    "character": "fish",
    "fps": 24.0,
    "frame_range": [1.0, 48.0],
    "loop": False,
    "avars": [
        {
            "name": "root.rz",
            "spline": {
                "pre_extrapolation": {"mode": "held"},
                "post_extrapolation": {"mode": "sloped", "slope": 0.5},
                "knots": [
                    {"time": 1.0, "value": 0.0, "interp": "curve",
                     "pre_tangent": {"width": 2.0, "slope": 0.0},
                     "post_tangent": {"width": 2.0, "slope": 1.5}},
                    {"time": 13.0, "value": 12.0, "pre_value": 10.0, "interp": "linear"},
                    {"time": 25.0, "value": -3.0},
                ],
            },
        },
        {"name": "mocap/spine.rx", "baked": {"times": [1.0, 2.0, 3.0], "values": [0.1, 0.4, 0.2]}},
    ],
    "metadata": {"note": "corpus base"},
}

RIG: dict[str, Any] = {
    "format": "animation-rig",
    "version": 1,
    "name": "eel",
    "character": "eel",
    "description": "Two-joint chain.",
    "joints": [
        {"name": "root", "parent": None, "offset": [0.0, 0.0, 0.0],
         "rest_rotation": [0.0, 0.0, 0.0], "radius": 0.05, "channels": ["rx", "ry", "rz"]},
        {"name": "spine1", "parent": "root", "offset": [-0.1, 0.0, 0.0], "radius": 0.04},
    ],
    "fins": [],
    "metadata": {},
}

USDA_HEAD = """#usda 1.0
(
    defaultPrim = "fish"
    endTimeCode = 48
    startTimeCode = 1
    timeCodesPerSecond = 24
)
"""

USDA_BODY = """
def "fish"
{
    def "root"
    {
        custom double rz
        double rz.spline = {
            bezier,
            1: 0; pre (2, 0); post curve (2, 1.5),
            13: 12; post linear,
            25: -3; post held,
        }
    }
}
"""

USDA = USDA_HEAD + USDA_BODY


def _edit(base: dict[str, Any], fn: Callable[[dict[str, Any]], Any]) -> dict[str, Any]:
    doc = copy.deepcopy(base)
    fn(doc)
    return doc


def _text(doc: Any) -> str:
    return json.dumps(doc, indent=2, ensure_ascii=False) + "\n"


def _raw(doc: dict[str, Any], placeholder: str, token: str) -> str:
    """``doc``'s text with the string ``placeholder`` replaced by the bare ``token``."""
    return _text(doc).replace(json.dumps(placeholder), token)


def _tgt(doc: dict[str, Any]) -> dict[str, Any]:
    return doc["ingredients"][0]["targets"][0]


def _knot(doc: dict[str, Any], k: int = 1) -> dict[str, Any]:
    return doc["avars"][0]["spline"]["knots"][k]


T0 = "$.ingredients[0].targets[0]"
K1 = "$.avars[0].spline.knots[1]"


def cases() -> dict[str, tuple[str | bytes, str | list[str], str]]:
    """File name -> (content, message substring(s) a problem must contain, its JSON path)."""
    r, s, g = RECIPE, SHOT, RIG
    good_recipe, good_shot = _text(r), _text(s)
    out: dict[str, tuple[str | bytes, str | list[str], str]] = {
        # ---- recipes: bytes and syntax
        "recipe_not_json.json": ("fish_swim: root.rz -> tail.rz\n", "not valid JSON", ""),
        "recipe_truncated.json": (good_recipe[: len(good_recipe) // 2], "truncated", ""),
        "recipe_empty.json": ("", "file is empty", ""),
        "recipe_whitespace_only.json": ("  \n\t\n", "file is empty", ""),
        "recipe_not_utf8.json": (good_recipe.encode().replace(b"Tail", b"T\xe9il"),
                                 "not UTF-8", ""),
        "recipe_too_deep.json": (_raw(_edit(r, lambda d: d["metadata"].update(x="@DEEP")),
                                      "@DEEP", "[" * 150 + "1" + "]" * 150),
                                 "the limit is 100", ""),
        "recipe_top_level_array.json": ("[1, 2, 3]\n", "expected a JSON object", "$"),
        "recipe_duplicate_key.json": (good_recipe.replace('"name": "fish_swim",',
                                                          '"name": "a", "name": "b",'),
                                      "duplicate key 'name'", "$.name"),
        # ---- recipes: format and version
        "recipe_wrong_format.json": (_text(_edit(r, lambda d: d.update(format="animation-shot"))),
                                     'expected "animation-recipe"', "$.format"),
        "recipe_missing_format.json": (_text(_edit(r, lambda d: d.pop("format"))),
                                       'missing; expected "animation-recipe"', "$.format"),
        "recipe_version_99.json": (_text(_edit(r, lambda d: d.update(version=99))),
                                   ["version 99 is newer", "reads version 1"], "$.version"),
        "recipe_version_string.json": (_text(_edit(r, lambda d: d.update(version="1"))),
                                       "must be an integer", "$.version"),
        # ---- recipes: numbers
        "recipe_nan_scale.json": (_raw(_edit(r, lambda d: _tgt(d).update(scale="@N")), "@N",
                                       "NaN"), "NaN is not allowed", f"{T0}.scale"),
        "recipe_infinity_shift.json": (_raw(_edit(r, lambda d: _tgt(d).update(shift="@N")), "@N",
                                            "-Infinity"), "-Infinity is not allowed",
                                       f"{T0}.shift"),
        "recipe_overflow_offset.json": (_raw(_edit(r, lambda d: _tgt(d).update(offset="@N")),
                                             "@N", "1e999"), "too large for a double",
                                        f"{T0}.offset"),
        "recipe_bigint_offset.json": (_raw(_edit(r, lambda d: _tgt(d).update(offset="@N")),
                                           "@N", str(10**400)), "too large for a double",
                                      f"{T0}.offset"),
        "recipe_scale_as_string.json": (_text(_edit(r, lambda d: _tgt(d).update(scale="1.5"))),
                                        'must be a number, got "1.5"', f"{T0}.scale"),
        "recipe_scale_is_null.json": (_text(_edit(r, lambda d: _tgt(d).update(scale=None))),
                                      "must be a number, got null", f"{T0}.scale"),
        "recipe_scale_out_of_range.json": (_text(_edit(r, lambda d: _tgt(d).update(scale=1e7))),
                                           "must be in [-1000000, 1000000]", f"{T0}.scale"),
        "recipe_shift_out_of_range.json": (_text(_edit(r, lambda d: _tgt(d).update(shift=-1e308))),
                                           "must be in [-1000000, 1000000]", f"{T0}.shift"),
        "recipe_negative_cutoff.json": (
            _text(_edit(r, lambda d: d["ingredients"][0]["filter"].update(cutoff_period=-48.0))),
            "must be in (0, 1000000]", "$.ingredients[0].filter.cutoff_period"),
        "recipe_zero_cutoff.json": (
            _text(_edit(r, lambda d: d["ingredients"][0]["filter"].update(cutoff_period=0))),
            "must be in (0, 1000000]", "$.ingredients[0].filter.cutoff_period"),
        "recipe_zero_order.json": (
            _text(_edit(r, lambda d: d["ingredients"][0]["filter"].update(order=0))),
            "(0, 100]", "$.ingredients[0].filter.order"),
        "recipe_fit_r2_above_one.json": (
            _text(_edit(r, lambda d: d["ingredients"][0]["targets"][1]["fit"].update(r2=1.5))),
            "must be in [-1000000000000, 1]", "$.ingredients[0].targets[1].fit.r2"),
        # ---- recipes: structure
        "recipe_unknown_top_key.json": (_text(_edit(r, lambda d: d.update(colour="red"))),
                                        "unknown key 'colour'", "$.colour"),
        "recipe_unknown_target_key.json": (_text(_edit(r, lambda d: _tgt(d).update(sclae=1.0))),
                                           "unknown key 'sclae'", f"{T0}.sclae"),
        "recipe_unknown_filter_key.json": (
            _text(_edit(r, lambda d: d["ingredients"][0]["filter"].update(kind="fft"))),
            "unknown key 'kind'", "$.ingredients[0].filter.kind"),
        "recipe_missing_ingredients.json": (_text(_edit(r, lambda d: d.pop("ingredients"))),
                                            "missing (required)", "$.ingredients"),
        "recipe_missing_source.json": (_text(_edit(r, lambda d: d["ingredients"][1].pop("source"))),
                                       "missing (required)", "$.ingredients[1].source"),
        "recipe_ingredients_not_list.json": (_text(_edit(r, lambda d: d.update(ingredients={}))),
                                             "must be an array", "$.ingredients"),
        "recipe_metadata_not_object.json": (_text(_edit(r, lambda d: d.update(metadata="x"))),
                                            "must be an object", "$.metadata"),
        "recipe_empty_name.json": (_text(_edit(r, lambda d: d.update(name=""))),
                                   "must not be empty", "$.name"),
        "recipe_bad_filter_type.json": (
            _text(_edit(r, lambda d: d["ingredients"][0]["filter"].update(type="bandpass"))),
            '"bandpass" is not one of "highpass", "lowpass"', "$.ingredients[0].filter.type"),
        "recipe_bad_avar_name.json": (_text(_edit(r, lambda d: _tgt(d).update(avar="spine1"))),
                                      "joint.attr", f"{T0}.avar"),
        "recipe_avar_name_with_space.json": (
            _text(_edit(r, lambda d: d["ingredients"][0].update(source="root joint.rz"))),
            "joint.attr", "$.ingredients[0].source"),
        "recipe_lone_surrogate_avar.json": (
            _raw(_edit(r, lambda d: _tgt(d).update(avar="@S")), "@S", '"spine1\\udc80.rz"'),
            "lone surrogate \\udc80", f"{T0}.avar"),
        # ---- recipes: rules between ingredients
        "recipe_target_is_own_source.json": (
            _text(_edit(r, lambda d: _tgt(d).update(avar="root.rz"))),
            "'root.rz' is its own ingredient's source", f"{T0}.avar"),
        "recipe_target_of_two_ingredients.json": (
            _text(_edit(r, lambda d: d["ingredients"][1]["targets"][0].update(avar="tail.rz"))),
            "'tail.rz' is already a target of ingredient 'tail'",
            "$.ingredients[1].targets[0].avar"),
        "recipe_target_twice_in_ingredient.json": (
            _text(_edit(r, lambda d: d["ingredients"][0]["targets"][1].update(avar="spine1.rz"))),
            "already a target earlier in ingredient 'tail'", "$.ingredients[0].targets[1].avar"),
        "recipe_cycle.json": (_text(_edit(r, lambda d: d.update(ingredients=[
            {"name": "a", "source": "spine1.rz", "targets": [{"avar": "spine2.rz"}]},
            {"name": "b", "source": "spine2.rz", "targets": [{"avar": "spine1.rz"}]},
        ]))), ["cycle", "spine1.rz -> spine2.rz -> spine1.rz"], "$.ingredients[0].source"),
        "recipe_cycle_of_three.json": (_text(_edit(r, lambda d: d.update(ingredients=[
            {"name": "a", "source": "j1.rz", "targets": [{"avar": "j2.rz"}]},
            {"name": "b", "source": "j2.rz", "targets": [{"avar": "j3.rz"}]},
            {"name": "c", "source": "j3.rz", "targets": [{"avar": "j1.rz"}]},
        ]))), ["cycle", "j1.rz -> j2.rz -> j3.rz -> j1.rz"], "$.ingredients[0].source"),
        # ---- shots
        "shot_not_json.json": ("<shot fps=24/>\n", "not valid JSON", ""),
        "shot_truncated.json": (good_shot[: len(good_shot) - 40], "truncated", ""),
        "shot_empty.json": ("", "file is empty", ""),
        "shot_version_99.json": (_text(_edit(s, lambda d: d.update(version=99))),
                                 ["version 99 is newer", "reads version 1"], "$.version"),
        "shot_wrong_format.json": (_text(_edit(s, lambda d: d.update(format="animation-recipe"))),
                                   'expected "animation-shot"', "$.format"),
        "shot_nan_value.json": (_raw(_edit(s, lambda d: _knot(d).update(value="@N")), "@N", "NaN"),
                                "NaN is not allowed", f"{K1}.value"),
        "shot_infinity_slope.json": (
            _raw(_edit(s, lambda d: _knot(d, 0)["post_tangent"].update(slope="@N")), "@N",
                 "Infinity"), "Infinity is not allowed",
            "$.avars[0].spline.knots[0].post_tangent.slope"),
        "shot_overflow_baked_value.json": (
            _raw(_edit(s, lambda d: d["avars"][1]["baked"]["values"].__setitem__(1, "@N")),
                 "@N", "-1e999"), "too large for a double", "$.avars[1].baked.values[1]"),
        "shot_value_as_string.json": (_text(_edit(s, lambda d: _knot(d).update(value="12.0"))),
                                      'must be a number, got "12.0"', f"{K1}.value"),
        "shot_time_as_bool.json": (_text(_edit(s, lambda d: _knot(d).update(time=True))),
                                   "must be a number, got true", f"{K1}.time"),
        "shot_knot_times_decrease.json": (_text(_edit(s, lambda d: _knot(d).update(time=30.0))),
                                          "knot times must increase strictly",
                                          "$.avars[0].spline.knots[2].time"),
        "shot_knot_times_equal.json": (_text(_edit(s, lambda d: _knot(d).update(time=1.0))),
                                       "knot times must increase strictly (1.0 after 1.0)",
                                       f"{K1}.time"),
        "shot_baked_times_not_increasing.json": (
            _text(_edit(s, lambda d: d["avars"][1]["baked"].update(times=[1.0, 3.0, 2.0]))),
            "sample times must increase strictly", "$.avars[1].baked.times[2]"),
        "shot_baked_length_mismatch.json": (
            _text(_edit(s, lambda d: d["avars"][1]["baked"].update(values=[0.1, 0.4]))),
            "2 values for 3 times", "$.avars[1].baked.values"),
        "shot_duplicate_avar.json": (
            _text(_edit(s, lambda d: d["avars"][1].update(name="root.rz"))),
            "duplicate avar name 'root.rz'", "$.avars[1].name"),
        "shot_duplicate_key.json": (good_shot.replace('"time": 13.0,',
                                                      '"time": 13.0, "time": 14.0,'),
                                    "duplicate key 'time'", f"{K1}.time"),
        "shot_unknown_top_key.json": (_text(_edit(s, lambda d: d.update(frame_rate=24))),
                                      "unknown key 'frame_rate'", "$.frame_rate"),
        "shot_unknown_knot_key.json": (_text(_edit(s, lambda d: _knot(d).update(tangent=1.0))),
                                       "unknown key 'tangent'", f"{K1}.tangent"),
        "shot_bad_interp.json": (_text(_edit(s, lambda d: _knot(d).update(interp="bezier"))),
                                 '"bezier" is not one of "held", "linear", "curve"',
                                 f"{K1}.interp"),
        "shot_bad_extrapolation.json": (
            _text(_edit(s, lambda d: d["avars"][0]["spline"]["pre_extrapolation"].update(
                mode="cycle"))),
            '"cycle" is not one of "held", "linear", "sloped"',
            "$.avars[0].spline.pre_extrapolation.mode"),
        "shot_slope_without_sloped.json": (
            _text(_edit(s, lambda d: d["avars"][0]["spline"]["pre_extrapolation"].update(
                slope=1.0))),
            '"slope" is only allowed with mode "sloped"', "$.avars[0].spline.pre_extrapolation"),
        "shot_frame_range_reversed.json": (
            _text(_edit(s, lambda d: d.update(frame_range=[48.0, 1.0]))),
            "start 48.0 is after end 1.0", "$.frame_range"),
        "shot_frame_range_three_numbers.json": (
            _text(_edit(s, lambda d: d.update(frame_range=[1.0, 24.0, 48.0]))),
            "[start, end]: two frame numbers", "$.frame_range"),
        "shot_fps_zero.json": (_text(_edit(s, lambda d: d.update(fps=0))),
                               "must be in (0, 1000]", "$.fps"),
        "shot_fps_huge.json": (_text(_edit(s, lambda d: d.update(fps=1e308))),
                               "must be in (0, 1000]", "$.fps"),
        "shot_time_out_of_range.json": (_text(_edit(s, lambda d: _knot(d, 2).update(time=1e8))),
                                        "must be in [-10000000, 10000000]",
                                        "$.avars[0].spline.knots[2].time"),
        "shot_value_out_of_range.json": (_text(_edit(s, lambda d: _knot(d).update(value=-1e13))),
                                         "must be in [-1000000000000, 1000000000000]",
                                         f"{K1}.value"),
        "shot_negative_tangent_width.json": (
            _text(_edit(s, lambda d: _knot(d, 0)["pre_tangent"].update(width=-1.0))),
            "must be in [0, 10000000]", "$.avars[0].spline.knots[0].pre_tangent.width"),
        "shot_spline_and_baked.json": (
            _text(_edit(s, lambda d: d["avars"][1].update(spline={"knots": []}))),
            'exactly one of "spline" or "baked"', "$.avars[1]"),
        "shot_bad_avar_name.json": (_text(_edit(s, lambda d: d["avars"][0].update(name="root"))),
                                    "joint.attr", "$.avars[0].name"),
        "shot_loop_not_bool.json": (_text(_edit(s, lambda d: d.update(loop="yes"))),
                                    "must be a boolean", "$.loop"),
        "shot_avars_missing.json": (_text(_edit(s, lambda d: d.pop("avars"))),
                                    "missing (required)", "$.avars"),
        "shot_lone_surrogate_name.json": (
            _raw(_edit(s, lambda d: d.update(name="@S")), "@S", '"fish\\ud800"'),
            "lone surrogate \\ud800", "$.name"),
        # ---- rigs
        "rig_not_json.json": ("joints: root, spine1\n", "not valid JSON", ""),
        "rig_version_99.json": (_text(_edit(g, lambda d: d.update(version=99))),
                                "version 99 is newer", "$.version"),
        "rig_unknown_key.json": (_text(_edit(g, lambda d: d.update(bones=[]))),
                                 "unknown key 'bones'", "$.bones"),
        "rig_duplicate_joint.json": (_text(_edit(g, lambda d: d["joints"][1].update(name="root"))),
                                     "joint 'root' is listed twice", "$.joints[1].name"),
        "rig_bad_parent.json": (_text(_edit(g, lambda d: d["joints"][1].update(parent="hip"))),
                                "must name an earlier joint", "$.joints[1].parent"),
        "rig_negative_radius.json": (_text(_edit(g, lambda d: d["joints"][1].update(radius=-1))),
                                     "must be > 0", "$.joints[1].radius"),
        "rig_offset_two_numbers.json": (
            _text(_edit(g, lambda d: d["joints"][1].update(offset=[0.1, 0.0]))),
            "list of 3 finite numbers", "$.joints[1].offset"),
        "rig_nan_offset.json": (_raw(_edit(g, lambda d: d["joints"][1]["offset"].__setitem__(
            0, "@N")), "@N", "NaN"), "NaN is not allowed", "$.joints[1].offset[0]"),
        "rig_bad_channel.json": (_text(_edit(g, lambda d: d["joints"][0].update(
            channels=["rx", "rotateZ"]))), '"rotateZ" is not one of', "$.joints[0].channels[1]"),
        "rig_bad_joint_name.json": (_text(_edit(g, lambda d: d["joints"][1].update(
            name="spine 1"))), "without spaces", "$.joints[1].name"),
        "rig_no_joints.json": (_text(_edit(g, lambda d: d.update(joints=[]))),
                               "must be a non-empty list", "$.joints"),
        # ---- OpenUSD
        "usd_not_usd.usda": ("hello, I am not a stage\n", "not a readable OpenUSD file", ""),
        "usd_truncated.usda": (USDA[: len(USDA) - 60], "not a readable OpenUSD file", ""),
        "usd_empty.usda": ("", "not a readable OpenUSD file", ""),
        "usd_garbage.usdc": (bytes(range(256)) * 4, "not a readable OpenUSD file", ""),
        "usd_not_utf8.usda": (USDA.encode().replace(b'"root"', b'"r\xffot"'),
                              "not a readable OpenUSD file", ""),
        "usd_no_default_prim.usda": (USDA.replace('    defaultPrim = "fish"\n', ""),
                                     "no default prim", ""),
        "usd_float_attribute.usda": (USDA.replace("custom double rz\n        double rz.spline",
                                                  "custom float rz\n        float rz.spline"),
                                     "attribute is float; an avar must be a double",
                                     "/fish/root.rz"),
        "usd_string_samples.usda": (USDA_HEAD + """
def "fish"
{
    def "root"
    {
        custom string rz.timeSamples = {
            1: "up",
            2: "down",
        }
    }
}
""", "attribute is string; an avar must be a double", "/fish/root.rz"),
        "usd_start_after_end.usda": (USDA.replace("startTimeCode = 1", "startTimeCode = 100"),
                                     "startTimeCode 100.0 is after endTimeCode 48.0", ""),
        "usd_fps_zero.usda": (USDA.replace("timeCodesPerSecond = 24", "timeCodesPerSecond = 0"),
                              "timeCodesPerSecond 0.0 is out of range: must be in (0, 1000]", ""),
        "usd_nan_end.usda": (USDA.replace("endTimeCode = 48", "endTimeCode = nan"),
                             "endTimeCode nan is out of range: must be in [-10000000, 10000000]",
                             ""),
        "usd_nan_sample.usda": (USDA_HEAD + """
def "fish"
{
    def "root"
    {
        custom double rz.timeSamples = {
            1: 0.5,
            2: nan,
        }
    }
}
""", "a time sample is not a finite number", "/fish/root.rz"),
        "usd_huge_knot_value.usda": (USDA.replace("13: 12;", "13: 1e20;"),
                                     "knot value 1e+20 is out of range: must be in "
                                     "[-1000000000000, 1000000000000]", "/fish/root.rz"),
        "usd_hermite_spline.usda": (USDA.replace("bezier,", "hermite,"),
                                    "only Bezier splines convert", "/fish/root.rz"),
        # OpenUSD extrapolates from the authored knot at the looped interval's end, which the
        # loops hide inside it: no knots give that curve (docs/splines.md).
        "usd_inner_loops_unlike_their_bake.usda": (USDA.replace("""            bezier,
            1: 0; pre (2, 0); post curve (2, 1.5),
            13: 12; post linear,
            25: -3; post held,""", """            bezier,
            post: sloped(0.5),
            loop: (5, 13, 1, 0, 1.5),
            1: 0; post linear,
            5: 5; post linear,
            9: -3; post linear,
            13: 2; post linear,"""), "inner loops evaluate in OpenUSD unlike the knots OpenUSD "
                                     "bakes from them", "/fish/root.rz"),
        "usd_bad_metadata_json.usda": (USDA.replace('    defaultPrim = "fish"', """    \
customLayerData = {
        dictionary recipe_editor = {
            string metadata_json = '{"note": '
        }
    }
    defaultPrim = "fish\""""), "metadata_json is not JSON", ""),
        "usd_listed_avar_missing.usda": (USDA.replace('    defaultPrim = "fish"', """    \
customLayerData = {
        dictionary recipe_editor = {
            string[] avars = ["root.rz", "tail.rz"]
        }
    }
    defaultPrim = "fish\""""), "avar 'tail.rz' is listed in customLayerData but its attribute "
                                "is missing", ""),
        # ---- OpenUSD layer stacks: every layer a stage would read is checked first
        "usd_sublayer_missing.usda": (_sublayered("./no_such_layer.usda"),
                                      ["subLayer @./no_such_layer.usda@", "no such file"], ""),
        "usd_sublayer_url.usda": (_sublayered("http://example.com/fish.usda"),
                                  ["subLayer @http://example.com/fish.usda@",
                                   "not a local file"], ""),
        "usd_sublayer_etc_passwd.usda": (_sublayered("/etc/passwd"),
                                         ["subLayer @/etc/passwd@",
                                          "not a readable OpenUSD layer"], ""),
        "usd_sublayer_not_usd.usda": (_sublayered("./recipe_not_json.json"),
                                      ["subLayer @./recipe_not_json.json@",
                                       "not a readable OpenUSD layer"], ""),
        "usd_sublayer_directory.usda": (_sublayered("./crashers"),
                                        ["subLayer @./crashers@", "is a directory"], ""),
        "usd_sublayer_cycle.usda": (_sublayered("./usd_sublayer_cycle.usda"),
                                    ["subLayer @./usd_sublayer_cycle.usda@",
                                     "makes a cycle of layers"], ""),
        "usd_sublayer_damaged_text.usda": (_sublayered("./usd_truncated.usda"),
                                           ["subLayer @./usd_truncated.usda@",
                                            "not a readable OpenUSD layer"], ""),
        "usd_sublayer_crasher.usda": (_sublayered("./crashers/usdc_one_byte_changed.usdc"),
                                      ["subLayer @./crashers/usdc_one_byte_changed.usdc@",
                                       "OpenUSD crashed reading this layer"], ""),
        "usd_sublayer_with_bad_knot.usda": (_sublayered("./usd_huge_knot_value.usda",
                                                        body=False),
                                            "knot value 1e+20 is out of range", "/fish/root.rz"),
        "usd_reference_missing.usda": (_arc("references", "./no_such_rig.usda", "</fish>"),
                                       ["reference @./no_such_rig.usda@", "no such file"], ""),
        "usd_reference_crasher.usda": (_arc("references", "./crashers/usdc_one_byte_changed.usdc",
                                            ""),
                                       ["reference @./crashers/usdc_one_byte_changed.usdc@",
                                        "OpenUSD crashed reading this layer"], ""),
        "usd_reference_cycle.usda": (_arc("references", "./usd_reference_cycle.usda", "</fish>"),
                                     ["reference @./usd_reference_cycle.usda@",
                                      "makes a cycle of layers"], ""),
        "usd_reference_unresolved_prim.usda": (
            USDA.replace('def "fish"\n', 'def "fish" (references = </no_such_prim>)\n'),
            ["cannot compose the OpenUSD stage", "Unresolved reference prim path"], ""),
        "usd_payload_missing.usda": (_arc("payload", "./no_such_payload.usdc", ""),
                                     ["payload @./no_such_payload.usdc@", "no such file"], ""),
        "usd_payload_url.usda": (_arc("payload", "https://example.com/anim.usdc", ""),
                                 ["payload @https://example.com/anim.usdc@", "not a local file"],
                                 ""),
        "usd_clip_missing.usda": (USDA.replace('    def "root"\n', """    def "root" (
        clips = {
            dictionary default = {
                asset[] assetPaths = [@./no_such_clip.usda@]
                string primPath = "/fish/root"
                double2[] active = [(1, 0)]
            }
        }
    )
"""), ["clip @./no_such_clip.usda@", "no such file"], ""),
    }
    out.update(character_cases())
    return out


def _f32(values: list[float]) -> str:
    """A data: URI holding ``values`` as little-endian float32."""
    import base64
    import struct

    data = struct.pack(f"<{len(values)}f", *values)
    return "data:application/octet-stream;base64," + base64.b64encode(data).decode()


# Two joints, root -> tip, a skin over both and one rotation clip; the buffer is a data: URI
# of 14 float32: two key times (0, 1) and two quaternions, then four of padding.
_TIMES_AND_QUATS = [0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.7071068, 0.7071068] + [0.0] * 4
GLTF: dict[str, Any] = {
    "asset": {"version": "2.0"},
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [{"name": "root", "children": [1]},
              {"name": "tip", "translation": [0.0, 1.0, 0.0]},
              {"name": "elsewhere"}],
    "skins": [{"joints": [0, 1]}],
    "buffers": [{"byteLength": 56, "uri": _f32(_TIMES_AND_QUATS)}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 8},
                    {"buffer": 0, "byteOffset": 8, "byteLength": 32}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR"},
                  {"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC4"}],
    "animations": [{"name": "turn", "samplers": [{"input": 0, "output": 1}],
                    "channels": [{"sampler": 0, "target": {"node": 1, "path": "rotation"}}]}],
}

BVH = """HIERARCHY
ROOT hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT spine
  {
    OFFSET 0 1 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 1 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 0 0 0 0 0 10 0 0
0 0 0 0 0 0 20 0 0
"""


def character_cases() -> dict[str, tuple[str | bytes, str | list[str], str]]:
    """Broken glTF and BVH files, and a USD stage that holds no character."""

    def gltf(fn: Callable[[dict[str, Any]], Any]) -> str:
        return _text(_edit(GLTF, fn))

    def buffer_uri(uri: str) -> Callable[[dict[str, Any]], Any]:
        return lambda d: d["buffers"][0].update(uri=uri)

    def set_(path: list[Any], value: Any) -> Callable[[dict[str, Any]], Any]:
        def fn(d: dict[str, Any]) -> None:
            for key in path[:-1]:
                d = d[key]
            d[path[-1]] = value
        return fn

    return {
        "gltf_buffer_uri_url.gltf": (gltf(buffer_uri("https://example.com/fox.bin")),
                                     ["is a URL", "not opened"], "$.buffers[0].uri"),
        "gltf_buffer_uri_parent.gltf": (gltf(buffer_uri("../fox.bin")),
                                        "leaves the file's folder", "$.buffers[0].uri"),
        "gltf_buffer_uri_absolute.gltf": (gltf(buffer_uri("/etc/hostname")),
                                          "leaves the file's folder", "$.buffers[0].uri"),
        "gltf_buffer_uri_escaped_parent.gltf": (gltf(buffer_uri("sub/%2e%2e/%2e%2e/fox.bin")),
                                                "leaves the file's folder", "$.buffers[0].uri"),
        "gltf_buffer_uri_file_scheme.gltf": (gltf(buffer_uri("file:///etc/hostname")),
                                             "is a URL", "$.buffers[0].uri"),
        "gltf_buffer_too_short.gltf": (gltf(set_(["buffers", 0, "byteLength"], 400)),
                                       "holds 56 bytes; its byteLength says 400", "$.buffers[0]"),
        "gltf_view_past_buffer.gltf": (gltf(set_(["bufferViews", 1, "byteOffset"], 40)),
                                       "run past the end of buffer 0", "$.bufferViews[1]"),
        "gltf_accessor_past_view.gltf": (gltf(set_(["accessors", 1, "count"], 3)),
                                         "bufferView 1 has 32", "$.accessors[1]"),
        "gltf_sparse_index_past_count.gltf": (gltf(set_(["accessors", 0, "sparse"], {
            # The key times 0.0, 1.0 read as uint32 indices: 0 and 1065353216.
            "count": 2, "indices": {"bufferView": 0, "componentType": 5125},
            "values": {"bufferView": 0}})), "out of range: the accessor has 2 elements",
            "$.accessors[0].sparse.indices"),
        "gltf_skin_joint_outside_scene.gltf": (gltf(set_(["skins", 0, "joints"], [0, 1, 2])),
                                               "node 2 is not in the scene",
                                               "$.skins[0].joints[2]"),
        "gltf_non_unit_quaternion.gltf": (gltf(set_(["nodes", 1, "rotation"], [0, 0, 0, 2])),
                                          "is not a unit quaternion (length 2",
                                          "$.nodes[1].rotation"),
        "gltf_nan_quaternion_key.gltf": (gltf(buffer_uri(_f32(
            [0.0, 1.0, 0.0, 0.0, 0.0, 1.0, float("nan"), 0.0, 0.0, 1.0] + [0.0] * 4))),
            "holds NaN", "$.accessors[1]"),
        "gltf_nan_rotation.gltf": (_raw(_edit(GLTF, set_(["nodes", 1, "rotation"],
                                                          [0, 0, 0, "@nan@"])), "@nan@", "NaN"),
                                   "holds NaN", "$.nodes[1].rotation"),
        "gltf_channel_node_missing.gltf": (gltf(set_(["animations", 0, "channels", 0, "target",
                                                      "node"], 9)),
                                           "9 is not a node index (the file has 3)",
                                           "$.animations[0].channels[0].target.node"),
        "gltf_version_1.gltf": (gltf(set_(["asset", "version"], "1.0")),
                                "glTF version '1.0'; this reads glTF 2.0", "$.asset.version"),
        "gltf_not_json.gltf": ("{ this is not json\n", "not valid JSON", ""),
        "gltf_truncated.glb": (b"glTF" + (2).to_bytes(4, "little") + (400).to_bytes(4, "little")
                               + b"\0" * 20, "the header says 400 bytes, the file has 32", ""),
        "gltf_primitives_not_a_list.gltf": (
            gltf(lambda d: (d.update(meshes=[{"primitives": {"attributes": {}}}]),
                            d["nodes"][1].update(mesh=0, skin=0))),
            "must be a list", "$.meshes[0].primitives"),
        "gltf_cycle.gltf": (gltf(set_(["nodes", 1, "children"], [0])),
                            "has a cycle",
                            "$.nodes[0]"),
        "bvh_wrong_value_count.bvh": (BVH.replace("0 0 0 0 0 0 20 0 0", "0 0 0 0 0 0 20 0"),
                                      "8 values; the hierarchy has 9 channels", "line 20"),
        "bvh_unknown_channel.bvh": (BVH.replace("3 Zrotation Xrotation Yrotation",
                                                "3 Zrotation Xrotation Wrotation"),
                                    "unknown channel 'Wrotation'", "line 9"),
        "bvh_frames_mismatch.bvh": (BVH.replace("Frames: 2", "Frames: 3"),
                                    "Frames: says 3; the file has 2 motion lines", "line 17"),
        "bvh_zero_frame_time.bvh": (BVH.replace("0.0333333", "0"), "Frame Time: 0 must be > 0",
                                    "line 18"),
        "bvh_not_a_number.bvh": (BVH.replace("0 0 0 0 0 0 20", "0 0 0 0 0 0 twenty"),
                                 "'twenty' is not a number", "line 20"),
        "bvh_nan_value.bvh": (BVH.replace("0 0 0 0 0 0 20", "0 0 0 0 0 0 nan"),
                              "not a finite number", "line 20"),
        "bvh_no_hierarchy.bvh": (BVH.replace("HIERARCHY\n", ""), "starts with HIERARCHY",
                                 "line 1"),
        "bvh_no_motion.bvh": (BVH.split("MOTION")[0], "no MOTION section", ""),
        "bvh_unbalanced_braces.bvh": (BVH.replace("    }\n  }\n}", "    }\n  }"),
                                      "MOTION before every joint's '}'", "line 15"),
        "bvh_offset_two_numbers.bvh": (BVH.replace("OFFSET 0 1 0\n    CHANNELS",
                                                   "OFFSET 0 1\n    CHANNELS"),
                                       "OFFSET needs 3 numbers", "line 8"),
        "bvh_duplicate_channel.bvh": (BVH.replace("3 Zrotation Xrotation Yrotation",
                                                  "3 Zrotation Xrotation Zrotation"),
                                      "channel Zrotation is listed twice", "line 9"),
        "bvh_not_utf8.bvh": (BVH.encode().replace(b"spine", b"sp\xffine"), "not UTF-8", ""),
        "character_usd_no_skeleton.usda": (USDA, "no UsdSkel Skeleton and no joint layout", ""),
    }


def _sublayered(asset: str, *, body: bool = True) -> str:
    """A valid shot that also sublayers ``asset`` (with ``body=False``, only its metadata:
    the avars all come from ``asset``)."""
    return (USDA if body else USDA_HEAD).replace(
        "    timeCodesPerSecond = 24\n",
        f"    timeCodesPerSecond = 24\n    subLayers = [@{asset}@]\n")


def _arc(kind: str, asset: str, prim: str) -> str:
    """A valid shot whose default prim also has a ``kind`` arc (references, payload) to
    ``asset`` (at prim path ``prim``, or its default prim)."""
    return USDA.replace('def "fish"\n', f'def "fish" ({kind} = @{asset}@{prim})\n')


def kind_of(name: str) -> str:
    """``recipe``, ``shot``, ``rig``, ``usd``, ``gltf``, ``bvh`` or ``character``: which loader
    a corpus file is for."""
    return name.split("_", 1)[0]


def build(folder: Path) -> dict[str, dict[str, Any]]:
    """Write every case and ``expected.json`` into ``folder``; returns the expectations."""
    folder.mkdir(parents=True, exist_ok=True)
    expected: dict[str, dict[str, Any]] = {}
    for name, (content, message, path) in cases().items():
        data = content if isinstance(content, bytes) else content.encode("utf-8")
        (folder / name).write_bytes(data)
        messages = [message] if isinstance(message, str) else message
        expected[name] = {"kind": kind_of(name), "message": messages, "path": path}
    (folder / "expected.json").write_text(json.dumps(expected, indent=2) + "\n", encoding="utf-8")
    return expected


if __name__ == "__main__":
    build(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
