"""The corpus of broken files: each is refused with the message (and JSON path) it must give.

Also the limits of ``docs/robustness.md``: sizes checked before a byte is parsed, the
nesting limit, number ranges named in messages, and no code execution on load.
"""

from __future__ import annotations

import ast
import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

import recipe_editor
from recipe_editor.io import jsonload
from recipe_editor.io.bvh import read_bvh
from recipe_editor.io.character import read_character
from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.io.gltf import read_gltf
from recipe_editor.io.recipe_json import load_recipe
from recipe_editor.io.rig_json import load_rig
from recipe_editor.io.shot_json import load_shot_json
from recipe_editor.io.shots import load_shot
from recipe_editor.io.usd import read_usd

BAD = Path(__file__).resolve().parents[1] / "data" / "bad"
EXPECTED: dict[str, dict[str, Any]] = json.loads((BAD / "expected.json").read_text("utf-8"))
LOADERS = {"recipe": load_recipe, "shot": load_shot_json, "rig": load_rig, "usd": read_usd,
           "gltf": read_gltf, "bvh": read_bvh, "character": read_character}
NOT_CASES = {"expected.json", "make_corpus.py"}


def problems_of(name: str) -> list[Problem]:
    """The problems the right loader raises for corpus file ``name`` (fails if it loads)."""
    path = BAD / name
    with pytest.raises(LoadError) as info:
        LOADERS[EXPECTED[name]["kind"]](path)
    return info.value.problems


def matches(problem: Problem, expected: dict[str, Any]) -> bool:
    return problem.path == expected["path"] and all(m in problem.message
                                                    for m in expected["message"])


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_each_bad_file_is_refused_with_its_message(name: str) -> None:
    problems = problems_of(name)
    assert all(p.file == str(BAD / name) for p in problems), problems
    assert all(p.message and "\n" not in p.message for p in problems), problems
    assert any(matches(p, EXPECTED[name]) for p in problems), (
        f"{name}: wanted {EXPECTED[name]}, got {[(p.path, p.message) for p in problems]}")


def test_corpus_is_complete_and_covers_every_loader() -> None:
    on_disk = {p.name for p in BAD.iterdir() if p.is_file()} - NOT_CASES
    assert on_disk == set(EXPECTED)
    assert len(EXPECTED) >= 40
    kinds = [e["kind"] for e in EXPECTED.values()]
    for kind in LOADERS:
        assert kinds.count(kind) >= (1 if kind == "character" else 10), kind
    assert all(p.stat().st_size < 1024 * 1024 for p in BAD.iterdir())


def test_committed_corpus_is_what_make_corpus_writes(tmp_path: Path) -> None:
    spec = importlib.util.spec_from_file_location("make_corpus", BAD / "make_corpus.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.build(tmp_path)
    for made in tmp_path.iterdir():
        assert made.read_bytes() == (BAD / made.name).read_bytes(), made.name


def test_usd_corpus_files_are_refused_through_load_shot() -> None:
    for name, e in EXPECTED.items():
        if e["kind"] == "usd":
            with pytest.raises(LoadError) as info:
                load_shot(BAD / name)
            assert any(matches(p, e) for p in info.value.problems), name


_RANGE = re.compile(r"must be (in [\[(]-?[\d.e+]+, -?[\d.e+]+[\])]|[<>]=? -?\d)")
_RANGE_CASES = re.compile(r"out_of_range|cutoff|fps|huge|above_one|zero_order|negative|nan_end")


@pytest.mark.parametrize("name", sorted(n for n in EXPECTED if _RANGE_CASES.search(n)))
def test_numbers_out_of_range_name_the_range(name: str) -> None:
    assert any(_RANGE.search(p.message) for p in problems_of(name)), problems_of(name)


# ---------------------------------------------------------------- size and depth limits


def _sparse(path: Path, size: int) -> Path:
    """A file of ``size`` bytes that costs no disk (sparse), starting like JSON."""
    with path.open("wb") as fh:
        fh.write(b'{"format": "animation-shot", "avars": [')
        fh.truncate(size)
    return path


@pytest.fixture
def no_parsing(monkeypatch: pytest.MonkeyPatch) -> None:
    """Any attempt to read or parse a file's content fails the test."""
    def refuse(*_: object, **__: object) -> None:
        raise AssertionError("the file was read or parsed before its size was checked")

    monkeypatch.setattr(jsonload.json, "loads", refuse)
    monkeypatch.setattr(jsonload, "_max_depth", refuse)
    monkeypatch.setattr(Path, "open", refuse)
    monkeypatch.setattr(Path, "read_bytes", refuse)
    import pxr.Sdf
    monkeypatch.setattr(pxr.Sdf.Layer, "OpenAsAnonymous", refuse)
    monkeypatch.setattr(pxr.Sdf.Layer, "FindOrOpen", refuse)
    monkeypatch.setattr(os, "open", refuse)


@pytest.mark.parametrize(("kind", "suffix"), [("recipe", ".json"), ("shot", ".json"),
                                              ("rig", ".json"), ("usd", ".usda"),
                                              ("usd", ".usdc")])
def test_a_60_mb_file_is_refused_before_it_is_read(tmp_path: Path, kind: str, suffix: str,
                                                   request: pytest.FixtureRequest) -> None:
    path = _sparse(tmp_path / f"huge{suffix}", 60 * 1024 * 1024)
    request.getfixturevalue("no_parsing")
    with pytest.raises(LoadError) as info:
        LOADERS[kind](path)
    (problem,) = info.value.problems
    assert problem.file == str(path)
    assert "60 MB" in problem.message and "limit" in problem.message, problem


def test_size_limits_are_those_documented() -> None:
    doc = (Path(recipe_editor.__file__).parents[1] / "docs" / "robustness.md").read_text("utf-8")
    from recipe_editor.io import rig_json

    mb = 1024 * 1024
    assert f"{jsonload.MAX_RECIPE_BYTES // mb} MB" in doc
    assert f"{jsonload.MAX_SHOT_BYTES // mb} MB" in doc
    assert f"{rig_json.MAX_BYTES // mb} MB" in doc
    assert f"{jsonload.MAX_DEPTH} levels" in doc


def test_nesting_limit_is_exact(tmp_path: Path) -> None:
    limit = jsonload.MAX_DEPTH
    ok = tmp_path / "ok.json"
    ok.write_text("[" * limit + "]" * limit)
    assert jsonload.read_json(ok, max_bytes=10_000) == _nest(limit)
    deep = tmp_path / "deep.json"
    deep.write_text("[" * (limit + 1) + "]" * (limit + 1))
    with pytest.raises(LoadError, match=f"nested {limit + 1} levels deep; the limit is {limit}"):
        jsonload.read_json(deep, max_bytes=10_000)


def _nest(depth: int) -> Any:
    value: Any = []
    for _ in range(depth - 1):
        value = [value]
    return value


def test_a_million_levels_of_nesting_is_refused_without_recursion(tmp_path: Path) -> None:
    path = tmp_path / "recipe.json"
    path.write_text("[" * 1_000_000 + "]" * 1_000_000)
    with pytest.raises(LoadError, match="the limit is"):
        load_recipe(path)


def test_huge_integers_are_refused_with_their_path(tmp_path: Path) -> None:
    # Python itself refuses to parse integers over 4300 digits (with a ValueError).
    path = tmp_path / "recipe.json"
    path.write_text('{"format": "animation-recipe", "version": 1, "name": "n", "ingredients": [],'
                    f' "metadata": {{"a": {"9" * 5000}, "b": {10**400}, "c": {10**300}}}}}')
    with pytest.raises(LoadError) as info:
        load_recipe(path)
    assert [p.path for p in info.value.problems] == ["$.metadata.a", "$.metadata.b"]
    assert all("too large for a double" in p.message for p in info.value.problems)


# ---------------------------------------------------------------- no code runs on load

_FORBIDDEN_CALLS = {"eval", "exec", "compile", "__import__", "execfile"}
_FORBIDDEN_MODULES = {"pickle", "cPickle", "dill", "cloudpickle", "marshal", "shelve", "yaml",
                      "joblib"}


def _package_sources() -> list[Path]:
    return sorted(Path(recipe_editor.__file__).parent.rglob("*.py"))


def forbidden(text: str, where: str) -> list[str]:
    """Every eval/exec/compile call, pickle mention and unsafe-loader import in ``text``."""
    found: list[str] = []
    if re.search(r"\bpickle\b|allow_pickle\s*=\s*True", text):
        found.append(f"{where}: mentions pickle")
    for node in ast.walk(ast.parse(text, filename=where)):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                and node.func.id in _FORBIDDEN_CALLS:
            found.append(f"{where}:{node.lineno}: calls {node.func.id}()")
        elif isinstance(node, ast.Import):
            found += [f"{where}:{node.lineno}: imports {a.name}" for a in node.names
                      if a.name.split(".")[0] in _FORBIDDEN_MODULES]
        elif isinstance(node, ast.ImportFrom) and node.module \
                and node.module.split(".")[0] in _FORBIDDEN_MODULES:
            found.append(f"{where}:{node.lineno}: imports from {node.module}")
    return found


def test_package_never_evaluates_or_unpickles() -> None:
    sources = _package_sources()
    assert len(sources) > 20
    found = [f for path in sources for f in forbidden(path.read_text("utf-8"), str(path))]
    assert found == []


def test_the_scan_sees_what_it_looks_for() -> None:
    text = ("import pickle\nfrom marshal import loads\nx = eval('1')\nexec('y = 2')\n"
            "spline.eval(t)\napp.exec()\n")
    found = forbidden(text, "m.py")
    assert len(found) == 5, found  # the two method calls are not eval/exec builtins


# ---------------------------------------------------------------- crashes below Python

CRASHERS = BAD / "crashers"
_READ_IN_CHILD = """
import sys
from recipe_editor.io.errors import LoadError
from recipe_editor.io.usd import read_usd
try:
    read_usd(sys.argv[1])
except LoadError as exc:
    print("refused:", exc)
else:
    print("loaded")
"""


def test_a_damaged_usdc_that_crashes_openusd_is_refused() -> None:
    # OpenUSD 26.11 segfaults in Usd.Stage.Open on this .usdc (the shot-format example written
    # by write_usd, one byte changed at offset 89, found by fuzzing): read_usd opens crate
    # files in a child process first, so the reader refuses it instead of dying.
    path = CRASHERS / "usdc_one_byte_changed.usdc"
    proc = subprocess.run([sys.executable, "-c", _READ_IN_CHILD, str(path)], capture_output=True,
                          text=True, timeout=120, check=False)
    assert proc.returncode == 0, f"the reader died with status {proc.returncode}"
    assert proc.stdout.startswith("refused:")


# ---------------------------------------------------------------- special files and layer stacks
# Made at test time: git holds no FIFOs, and the big layers are sparse files.

SHOT_USDA = (BAD.parent / "bad" / "usd_sublayer_missing.usda").read_text("utf-8").replace(
    "    subLayers = [@./no_such_layer.usda@]\n", "")


def _layered(folder: Path, name: str, arcs: dict[str, list[str]]) -> Path:
    """A shot ``name`` whose root layer has ``arcs`` (``subLayers``/``references``/
    ``payload`` -> asset paths), written in ``folder``."""
    text = SHOT_USDA
    if arcs.get("subLayers"):
        listed = ", ".join(f"@{a}@" for a in arcs["subLayers"])
        text = text.replace("    timeCodesPerSecond = 24\n",
                            f"    timeCodesPerSecond = 24\n    subLayers = [{listed}]\n")
    for kind in ("references", "payload"):
        if arcs.get(kind):
            listed = ", ".join(f"@{a}@" for a in arcs[kind])
            text = text.replace('def "fish"\n', f'def "fish" ({kind} = [{listed}])\n')
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("kind", ["recipe", "shot", "rig", "usd"])
def test_a_fifo_is_refused_before_a_byte_is_read(tmp_path: Path, kind: str) -> None:
    fifo = tmp_path / ("fifo.usda" if kind == "usd" else "fifo.json")
    os.mkfifo(fifo)
    with pytest.raises(LoadError) as info:
        LOADERS[kind](fifo)  # would block forever in open() if it were opened for reading
    (problem,) = info.value.problems
    assert problem.file == str(fifo)
    assert "is a FIFO (named pipe), not a regular file" in problem.message


@pytest.mark.parametrize("kind", ["recipe", "shot", "usd"])
def test_a_device_is_refused(tmp_path: Path, kind: str) -> None:
    link = tmp_path / ("zero.usdc" if kind == "usd" else "zero.json")
    link.symlink_to("/dev/zero")
    with pytest.raises(LoadError) as info:
        LOADERS[kind](link)
    (problem,) = info.value.problems
    assert "is a character device, not a regular file" in problem.message


@pytest.mark.parametrize("arc", ["subLayers", "references", "payload"])
def test_a_fifo_in_any_arc_is_refused_naming_the_arc(tmp_path: Path, arc: str) -> None:
    os.mkfifo(tmp_path / "anim.usda")
    shot = _layered(tmp_path, "shot.usda", {arc: ["./anim.usda"]})
    with pytest.raises(LoadError) as info:
        read_usd(shot)
    (problem,) = info.value.problems
    named = {"subLayers": "subLayer", "references": "reference", "payload": "payload"}[arc]
    assert problem.file == str(shot)
    assert problem.message.startswith(f"{named} @./anim.usda@: is a FIFO"), problem


def test_a_fifo_deep_in_the_stack_is_refused_naming_the_layer_that_holds_it(
        tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "pipe.usda")
    middle = tmp_path / "middle.usda"
    middle.write_text("#usda 1.0\n(\n    subLayers = [@./pipe.usda@]\n)\n", encoding="utf-8")
    shot = _layered(tmp_path, "shot.usda", {"subLayers": ["./middle.usda"]})
    with pytest.raises(LoadError) as info:
        read_usd(shot)
    (problem,) = info.value.problems
    assert problem.message.startswith(f"subLayer @./pipe.usda@ in {middle}: is a FIFO"), problem


def test_the_size_limit_counts_every_layer_and_nothing_big_is_parsed(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import pxr.Sdf

    opened: list[str] = []
    real_open = pxr.Sdf.Layer.FindOrOpen

    def recording_open(path: str, *args: object) -> object:
        opened.append(str(path))
        return real_open(path, *args)

    monkeypatch.setattr(pxr.Sdf.Layer, "FindOrOpen", recording_open)
    names = [f"big{i}.usda" for i in range(6)]
    for name in names:
        with (tmp_path / name).open("wb") as fh:
            fh.truncate(60 * 1024 * 1024)
    shot = _layered(tmp_path, "shot.usda", {"subLayers": [f"./{n}" for n in names]})
    assert shot.stat().st_size < 3000
    with pytest.raises(LoadError) as info:
        read_usd(shot)
    assert len(info.value.problems) == 6
    for name, problem in zip(names, info.value.problems, strict=True):
        assert problem.message.startswith(f"subLayer @./{name}@: is 60 MB"), problem
        assert "over the 50 MB limit for a shot (which counts every layer)" in problem.message
    assert opened == [str(shot)]


def test_layers_each_under_the_limit_are_refused_together(tmp_path: Path) -> None:
    for i in range(3):
        with (tmp_path / f"part{i}.usda").open("wb") as fh:
            fh.write(b"#usda 1.0\n")
            fh.truncate(20 * 1024 * 1024)
    shot = _layered(tmp_path, "shot.usda", {"subLayers": [f"./part{i}.usda" for i in range(3)]})
    with pytest.raises(LoadError) as info:
        read_usd(shot)
    assert any(p.message.startswith("subLayer @./part2.usda@: is 20 MB: the shot and its layers "
                                    "would come to 60") for p in info.value.problems)


def test_a_stack_of_more_layers_than_the_limit_is_refused(tmp_path: Path) -> None:
    from recipe_editor.io.usd_stack import MAX_LAYERS

    for i in range(MAX_LAYERS + 1):
        (tmp_path / f"l{i}.usda").write_text(
            f"#usda 1.0\n(\n    subLayers = [@./l{i + 1}.usda@]\n)\n" if i < MAX_LAYERS
            else "#usda 1.0\n", encoding="utf-8")
    shot = _layered(tmp_path, "shot.usda", {"subLayers": ["./l0.usda"]})
    with pytest.raises(LoadError, match=f"at most {MAX_LAYERS} layers"):
        read_usd(shot)


def test_a_good_layer_stack_loads_and_lists_its_layers(tmp_path: Path) -> None:
    from recipe_editor.io.usd import read_usd_layers

    anim = tmp_path / "anim"
    anim.mkdir()
    (anim / "root.usda").write_text(SHOT_USDA, encoding="utf-8")
    link = tmp_path / "alias.usda"
    link.symlink_to(anim / "root.usda")
    head = SHOT_USDA.split('def "fish"')[0]
    shot = tmp_path / "shot.usda"
    # The same file twice (once through a symlink) and once more as a reference: one layer.
    shot.write_text(head.replace("    timeCodesPerSecond = 24\n", "    timeCodesPerSecond = 24\n"
                                 "    subLayers = [@./anim/root.usda@, @./alias.usda@]\n")
                    + 'over "fish" (references = @./anim/root.usda@</fish>)\n{\n}\n',
                    encoding="utf-8")
    loaded, layers = read_usd_layers(shot)
    assert list(loaded.avars) == ["root.rz"]
    assert [(u.arc, u.asset) for u in layers] == [("root", ""), ("subLayer", "./anim/root.usda")]
    assert layers[1].path == str(anim / "root.usda")


def test_a_rewritten_sublayer_is_read_again(tmp_path: Path) -> None:
    (tmp_path / "anim.usda").write_text(SHOT_USDA, encoding="utf-8")
    shot = _layered(tmp_path, "shot.usda", {"subLayers": ["./anim.usda"]})
    shot.write_text(shot.read_text("utf-8").split('def "fish"')[0], encoding="utf-8")
    first = read_usd(shot)
    (tmp_path / "anim.usda").write_text(SHOT_USDA.replace("13: 12;", "13: 40;"), "utf-8")
    second = read_usd(shot)
    assert first.avars["root.rz"].knots[1].value == 12.0  # type: ignore[union-attr]
    assert second.avars["root.rz"].knots[1].value == 40.0  # type: ignore[union-attr]


def test_a_fifo_as_a_gltf_buffer_is_refused(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "buffer.bin")
    gltf = tmp_path / "fifo_buffer.gltf"
    gltf.write_text(json.dumps({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "a"}], "buffers": [{"byteLength": 16, "uri": "buffer.bin"}],
        "bufferViews": [{"buffer": 0, "byteLength": 16}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "type": "SCALAR", "count": 4}],
        "animations": [{"name": "c", "samplers": [{"input": 0, "output": 0}],
                        "channels": [{"sampler": 0, "target": {"node": 0, "path": "rotation"}}]}],
    }), encoding="utf-8")
    with pytest.raises(LoadError) as info:
        load_shot(gltf)
    assert any("buffer.bin is a FIFO (named pipe), not a regular file" in p.message
               for p in info.value.problems), info.value.problems
