"""The JSON Schemas say the same limits as ``core.limits``, and every numeric bound in them
is one of those limits."""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from typing import Any

import pytest

from recipe_editor.core import limits
from recipe_editor.core.limits import Range
from recipe_editor.resources import resource_path

#: (schema file, "/"-joined path inside it) -> the limit that node must state.
RANGES: dict[tuple[str, str], Range] = {
    ("recipe-v1.schema.json", "$defs/filter/properties/cutoff_period"): limits.CUTOFF_PERIOD,
    ("recipe-v1.schema.json", "$defs/filter/properties/order/oneOf/1"): limits.FILTER_ORDER,
    ("recipe-v1.schema.json", "$defs/target/properties/scale"): limits.SCALE,
    ("recipe-v1.schema.json", "$defs/target/properties/offset"): limits.OFFSET,
    ("recipe-v1.schema.json", "$defs/target/properties/shift"): limits.SHIFT,
    ("recipe-v1.schema.json", "$defs/fit/properties/r2"): limits.FIT_R2,
    ("recipe-v1.schema.json", "$defs/fit/properties/rms"): limits.FIT_RMS,
    ("shot-v1.schema.json", "properties/fps"): limits.FPS,
    ("shot-v1.schema.json", "$defs/time"): limits.TIME,
    ("shot-v1.schema.json", "$defs/value"): limits.VALUE,
    ("shot-v1.schema.json", "$defs/width"): limits.TANGENT_WIDTH,
}
SCHEMAS = ("recipe-v1.schema.json", "shot-v1.schema.json", "rig-v1.schema.json")
BOUNDS = ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum")


def schema(name: str) -> dict[str, Any]:
    return json.loads(resource_path("schemas", name).read_text(encoding="utf-8"))


def nodes(node: Any, path: str = "") -> Iterator[tuple[str, dict[str, Any]]]:
    if isinstance(node, dict):
        yield path, node
        for k, v in node.items():
            yield from nodes(v, f"{path}/{k}" if path else k)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from nodes(v, f"{path}/{i}")


def range_of(node: dict[str, Any]) -> Range:
    assert "exclusiveMaximum" not in node, "the limits have no open upper ends"
    open_low = "exclusiveMinimum" in node
    low = node["exclusiveMinimum"] if open_low else node.get("minimum", -math.inf)
    return Range(float(low), float(node.get("maximum", math.inf)), open_low)


@pytest.mark.parametrize(("name", "path"), sorted(RANGES))
def test_each_schema_range_is_the_limit(name: str, path: str) -> None:
    node = dict(nodes(schema(name)))[path]
    assert range_of(node) == RANGES[(name, path)]


@pytest.mark.parametrize("name", SCHEMAS)
def test_every_bound_in_a_schema_is_a_limit(name: str) -> None:
    for path, node in nodes(schema(name)):
        if not any(b in node for b in BOUNDS):
            continue
        if (name, path) in RANGES:
            continue
        # Otherwise only a sign: sizes and radii are positive, nothing more.
        assert "maximum" not in node, (name, path)
        assert range_of(node) in (Range(0.0, math.inf), Range(0.0, math.inf, True)), (name, path)


@pytest.mark.parametrize(("name", "path"), [("recipe-v1.schema.json", "$defs/avar"),
                                            ("shot-v1.schema.json", "$defs/avar_name")])
def test_the_avar_name_rule_is_the_schemas(name: str, path: str) -> None:
    node = dict(nodes(schema(name)))[path]
    assert node["pattern"] == limits.AVAR_NAME_PATTERN
    assert node["description"] == limits.AVAR_NAME_RULE


@pytest.mark.parametrize(("name", "ok"), [
    ("root.rz", True), ("Ear2.L.rx", True), ("mocap/fin.rx", True), ("tail", False),
    ("tail.", False), ("a b.rz", False), (".rz", False), ("root.rz\n", False), ("", False),
    (3, False),
])
def test_valid_avar_name(name: object, ok: bool) -> None:
    assert limits.valid_avar_name(name) is ok


def test_range_check_names_the_field_and_the_range() -> None:
    assert limits.SCALE.check("target scale", 150) == 150.0
    with pytest.raises(ValueError, match=r"target scale 2000000 is out of range: must be in "
                                         r"\[-1000000, 1000000\]"):
        limits.SCALE.check("target scale", 2e6)
    with pytest.raises(ValueError, match=r"must be in \(0, 1000000\]"):
        limits.CUTOFF_PERIOD.check("filter cutoff_period", 0.0)
    with pytest.raises(ValueError, match="finite"):
        limits.SHIFT.check("target shift", math.nan)
    with pytest.raises(ValueError, match="a number"):
        limits.SHIFT.check("target shift", "x")
    assert True not in limits.SCALE
    assert limits.TIME.clamp(3e7) == 1e7 and limits.TIME.clamp(-3e7) == -1e7
