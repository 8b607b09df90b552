"""Strict JSON reading, canonical writing, versions and atomic saves (io/jsonload, io/atomic)."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from recipe_editor.io import atomic
from recipe_editor.io.atomic import atomic_write_bytes, atomic_write_text, atomic_write_via
from recipe_editor.io.errors import LoadError
from recipe_editor.io.jsonload import (
    MAX_DEPTH,
    MAX_RECIPE_BYTES,
    MAX_SHOT_BYTES,
    check_format_version,
    format_json,
    json_path,
    read_json,
)


def _problems(path: Path, max_bytes: int = MAX_RECIPE_BYTES) -> list[tuple[str, str]]:
    with pytest.raises(LoadError) as info:
        read_json(path, max_bytes=max_bytes)
    for p in info.value.problems:
        assert p.file == str(path)
        assert "\n" not in p.message
    return [(p.path, p.message) for p in info.value.problems]


def _write(tmp_path: Path, text: str | bytes, name: str = "f.json") -> Path:
    p = tmp_path / name
    if isinstance(text, str):
        p.write_text(text, encoding="utf-8")
    else:
        p.write_bytes(text)
    return p


def test_reads_a_valid_object(tmp_path: Path) -> None:
    p = _write(tmp_path, '{"a": [1, 2.5, "x", true, null], "b": {"c": -0.0}}')
    assert read_json(p, max_bytes=1000) == {"a": [1, 2.5, "x", True, None], "b": {"c": -0.0}}


def test_missing_file(tmp_path: Path) -> None:
    assert _problems(tmp_path / "nope.json") == [("", "no such file")]


def test_directory(tmp_path: Path) -> None:
    assert _problems(tmp_path) == [("", "is a directory, not a file")]


def test_size_limit_is_checked_before_parsing(tmp_path: Path) -> None:
    # A sparse 60 MB file of zero bytes: refusing it must not depend on reading it.
    p = tmp_path / "huge.json"
    with p.open("wb") as fh:
        fh.truncate(60 * 1024 * 1024)
    [(where, msg)] = _problems(p, MAX_SHOT_BYTES)
    assert where == ""
    assert "60 MB" in msg and "50 MB" in msg


def test_limits_are_the_documented_ones() -> None:
    assert MAX_SHOT_BYTES == 50 * 1024 * 1024
    assert MAX_RECIPE_BYTES == 5 * 1024 * 1024


def test_file_just_over_a_small_limit(tmp_path: Path) -> None:
    p = _write(tmp_path, '{"a": "' + "x" * 100 + '"}')
    [(_, msg)] = _problems(p, 50)
    assert "limit" in msg
    assert read_json(p, max_bytes=200) == {"a": "x" * 100}


@pytest.mark.parametrize("text", ["", "   \n\t  "])
def test_empty(tmp_path: Path, text: str) -> None:
    assert _problems(_write(tmp_path, text)) == [("", "file is empty (expected a JSON object)")]


def test_not_utf8(tmp_path: Path) -> None:
    [(where, msg)] = _problems(_write(tmp_path, b'{"name": "caf\xe9"}'))
    assert where == ""
    assert "not UTF-8" in msg and "offset 13" in msg


def test_utf8_bom_is_accepted(tmp_path: Path) -> None:
    assert read_json(_write(tmp_path, b'\xef\xbb\xbf{"a": 1}'), max_bytes=100) == {"a": 1}


@pytest.mark.parametrize("text", ['{"format": "animation-recipe", "version"', '{"a": [1, 2',
                                  '{"a": "abc'])
def test_truncated(tmp_path: Path, text: str) -> None:
    [(where, msg)] = _problems(_write(tmp_path, text))
    assert where == ""
    assert msg.startswith("truncated")


def test_not_json_names_line_and_column(tmp_path: Path) -> None:
    [(where, msg)] = _problems(_write(tmp_path, '{\n  "a": 1,\n  "b": nope\n}'))
    assert where == ""
    assert msg.startswith("not valid JSON") and "line 3, column 8" in msg


@pytest.mark.parametrize("opener,closer", [("[", "]"), ('{"a": ', "}")])
def test_nesting_200000_deep_is_a_clear_error(tmp_path: Path, opener: str, closer: str) -> None:
    p = _write(tmp_path, opener * 200_000 + "1" + closer * 200_000)
    [(where, msg)] = _problems(p)
    assert where == ""
    assert msg == f"nested 200000 levels deep; the limit is {MAX_DEPTH}"


def test_nesting_at_the_limit_is_fine_and_one_more_is_not(tmp_path: Path) -> None:
    ok = _write(tmp_path, "[" * MAX_DEPTH + "]" * MAX_DEPTH, "ok.json")
    assert read_json(ok, max_bytes=10_000) is not None
    bad = _write(tmp_path, "[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1), "bad.json")
    assert "limit" in _problems(bad)[0][1]


def test_brackets_inside_strings_do_not_count_as_nesting(tmp_path: Path) -> None:
    p = _write(tmp_path, json.dumps({"note": "[" * 500 + '\\"{' * 300}))
    assert read_json(p, max_bytes=10_000)["note"].startswith("[[[")


def test_every_non_finite_number_is_reported_with_its_path(tmp_path: Path) -> None:
    text = ('{"a": NaN, "b": [1.0, Infinity, 2.0], "c": {"d": -Infinity}, '
            '"e": [1e999, 2.0], "f": -1e400}')
    problems = _problems(_write(tmp_path, text))
    paths = [w for w, _ in problems]
    assert paths == ["$.a", "$.b[1]", "$.c.d", "$.e[0]", "$.f"]
    assert "NaN is not allowed" in problems[0][1]
    assert "-Infinity" in problems[2][1]
    assert all("finite" in m for _, m in problems)


def test_duplicate_keys_are_refused_with_their_path(tmp_path: Path) -> None:
    text = '{"a": 1, "b": {"x": 1, "x": 2, "y": 0, "y": 3}, "ingredients": [{"n": 1, "n": 1}]}'
    problems = _problems(_write(tmp_path, text))
    assert [w for w, _ in problems] == ["$.b.x", "$.b.y", "$.ingredients[0].n"]
    assert "duplicate key 'x'" in problems[0][1]


def test_strictness_problems_are_all_collected_in_document_order(tmp_path: Path) -> None:
    text = '{"z": NaN, "a": [{"k": 1, "k": 2}], "items": [' + ", ".join(["1.0"] * 11) + ", NaN]}"
    problems = _problems(_write(tmp_path, text))
    assert [w for w, _ in problems] == ["$.z", "$.a[0].k", "$.items[11]"]


def test_json_path() -> None:
    path = json_path(["ingredients", 1, "targets", 0, "scale"])
    assert path == "$.ingredients[1].targets[0].scale"
    assert json_path([]) == "$"
    assert json_path(["metadata", "odd key"]) == '$.metadata["odd key"]'


# ---------------------------------------------------------------- canonical writing

_scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10**12, 10**12),
    st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=8),
)
_json_values = st.recursive(
    _scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(st.text(max_size=5), inner, max_size=4)),
    max_leaves=20,
)


@given(_json_values)
def test_format_json_round_trips_and_is_a_fixed_point(value: object) -> None:
    text = format_json(value)
    assert text.endswith("\n") and not text.endswith("\n\n")
    assert json.loads(text) == value
    assert format_json(json.loads(text)) == text


def test_format_json_layout() -> None:
    value = {"a": 1.0, "leaf": {"x": 1, "y": "z"}, "nums": [1.5, 2.0],
             "rows": [{"k": 1, "fit": {"r2": 0.5}}],
             "deep": {"list": [1], "obj": {"o": {"p": {"q": 1}}}},
             "empty": {}, "none": []}
    assert format_json(value) == (
        "{\n"
        '  "a": 1.0,\n'
        '  "leaf": {"x": 1, "y": "z"},\n'
        '  "nums": [1.5, 2.0],\n'
        '  "rows": [\n'
        '    {"k": 1, "fit": {"r2": 0.5}}\n'
        "  ],\n"
        '  "deep": {\n'
        '    "list": [1],\n'
        '    "obj": {\n'
        '      "o": {"p": {"q": 1}}\n'
        "    }\n"
        "  },\n"
        '  "empty": {},\n'
        '  "none": []\n'
        "}\n"
    )


def test_format_json_keeps_unicode_readable_and_refuses_nan() -> None:
    assert format_json({"n": "Ear2.L \u00e9"}) == '{"n": "Ear2.L \u00e9"}\n'
    with pytest.raises(ValueError):
        format_json({"a": [1.0, float("nan")]})
    with pytest.raises(ValueError):
        format_json({"a": float("inf")})


# ---------------------------------------------------------------- versions


def _doc(version: object) -> dict[str, object]:
    return {"format": "thing", "version": version, "x": 1}


def test_current_version_passes_through() -> None:
    assert check_format_version(_doc(2), "f", fmt="thing", current=2, upgrades={}) == _doc(2)


def test_older_versions_run_their_upgrades_in_order() -> None:
    calls: list[int] = []

    def up0(d: dict[str, object]) -> dict[str, object]:
        calls.append(0)
        return {**d, "x": [d["x"]]}

    def up1(d: dict[str, object]) -> dict[str, object]:
        calls.append(1)
        return {**d, "x": {"was": d["x"]}}

    got = check_format_version(_doc(0), "f", fmt="thing", current=2, upgrades={0: up0, 1: up1})
    assert calls == [0, 1]
    assert got == {"format": "thing", "version": 2, "x": {"was": [1]}}


@pytest.mark.parametrize("version,expect", [
    (99, "version 99 is newer than this build reads (it reads version 1)"),
    (0, "version 0 is unknown; this build reads version 1"),
    ("1", 'must be an integer, got "1"'),
    (1.0, "must be an integer, got 1.0"),
    (True, "must be an integer, got true"),
])
def test_unreadable_versions_are_refused_whole(version: object, expect: str) -> None:
    with pytest.raises(LoadError) as info:
        check_format_version(_doc(version), "f.json", fmt="thing", current=1, upgrades={})
    [p] = info.value.problems
    assert (p.file, p.path) == ("f.json", "$.version")
    assert expect in p.message


@pytest.mark.parametrize("doc,where", [
    ([1, 2], "$"), ({"version": 1}, "$.format"), ({"format": "other", "version": 1}, "$.format"),
    ({"format": "thing"}, "$.version"),
])
def test_wrong_format_or_missing_version(doc: object, where: str) -> None:
    with pytest.raises(LoadError) as info:
        check_format_version(doc, "f", fmt="thing", current=1, upgrades={})
    assert [p.path for p in info.value.problems] == [where]


# ---------------------------------------------------------------- atomic writes


def test_atomic_write_replaces_and_leaves_no_temp_files(tmp_path: Path) -> None:
    p = tmp_path / "r.json"
    atomic_write_text(p, "one\n")
    atomic_write_text(p, "two\n")
    assert p.read_text() == "two\n"
    assert sorted(os.listdir(tmp_path)) == ["r.json"]


def test_atomic_write_keeps_an_existing_files_mode(tmp_path: Path) -> None:
    p = tmp_path / "r.json"
    p.write_text("old")
    p.chmod(0o640)
    atomic_write_bytes(p, b"new")
    assert stat.S_IMODE(p.stat().st_mode) == 0o640
    assert p.read_bytes() == b"new"


def test_a_failed_save_leaves_the_old_file_untouched(tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    p = tmp_path / "r.json"
    p.write_text("old contents")

    def broken_replace(src: str, dst: str) -> None:
        raise OSError("disk on fire")

    monkeypatch.setattr(atomic.os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk on fire"):
        atomic_write_text(p, "new contents")
    assert p.read_text() == "old contents"
    assert sorted(os.listdir(tmp_path)) == ["r.json"]


def test_atomic_write_via_a_named_file_writer(tmp_path: Path) -> None:
    p = tmp_path / "s.usda"
    seen: list[str] = []

    def writer(tmp: str) -> None:
        seen.append(tmp)
        Path(tmp).write_text("#usda 1.0\n")

    atomic_write_via(p, writer, suffix=".usda")
    assert p.read_text() == "#usda 1.0\n"
    assert seen[0].endswith(".usda") and Path(seen[0]).parent == tmp_path
    assert sorted(os.listdir(tmp_path)) == ["s.usda"]

    def failing(tmp: str) -> None:
        Path(tmp).write_text("half")
        raise RuntimeError("exporter died")

    with pytest.raises(RuntimeError):
        atomic_write_via(p, failing, suffix=".usda")
    assert p.read_text() == "#usda 1.0\n"
    assert sorted(os.listdir(tmp_path)) == ["s.usda"]


def test_format_json_writes_a_negative_zero_as_zero() -> None:
    text = format_json({"a": -0.0, "b": [1.5, -0.0, -0.05], "c": np.float64(-0.0),
                        "d": [{"e": -0.0}], "f": [-0.0, "x"]})
    back = json.loads(text)
    assert back == {"a": 0.0, "b": [1.5, 0.0, -0.05], "c": 0.0, "d": [{"e": 0.0}],
                    "f": [0.0, "x"]}
    zeros = [back["a"], back["b"][1], back["c"], back["d"][0]["e"], back["f"][0]]
    assert all(np.copysign(1.0, z) > 0 for z in zeros)
    assert "-0.05" in text and text.count("-0.0") == 1


def test_a_number_past_a_double_is_found_however_it_is_written(tmp_path: Path) -> None:
    """The path-by-path walk runs only when a literal could overflow; every way of writing
    one is still caught."""
    for text in ("9" * 300 + "e10", "1" + "0" * 320, "1e400", "-2.5E+999", "9" * 310 + ".5"):
        path = tmp_path / "big.json"
        path.write_text('{"a": [1.0, 2.0, {"b": ' + text + "}]}", encoding="utf-8")
        with pytest.raises(LoadError) as info:
            read_json(path, max_bytes=10_000)
        assert [p.path for p in info.value.problems] == ["$.a[2].b"], text


@given(st.recursive(
    st.none() | st.booleans() | st.integers(-10**20, 10**20)
    | st.floats(allow_nan=False, allow_infinity=False) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(
        st.text(max_size=4) | st.integers(-3, 3) | st.booleans(), inner, max_size=4),
    max_leaves=20))
def test_the_fast_writer_writes_what_the_plain_one_does(value: object) -> None:
    """One-line values go through the C encoder; the text is the same as the Python path."""
    from recipe_editor.io import jsonload

    fast = format_json({"v": value, "w": [value, {"x": value}]})
    real = jsonload._encode_inline

    def refuse(_: object) -> str:
        raise TypeError("the plain path")

    jsonload._encode_inline = refuse
    try:
        plain = format_json({"v": value, "w": [value, {"x": value}]})
    finally:
        jsonload._encode_inline = real
    assert fast == plain
