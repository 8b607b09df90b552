"""Fuzzing every loader with structural and byte-level mutations of real files.

The one promise checked: whatever bytes a file holds, a loader either returns its
value or raises :class:`LoadError` (every problem naming the file); no other
exception ever escapes. A value that does load must hold only finite numbers and
save again (``docs/robustness.md``).
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from recipe_editor.cli.cmd_validate import validate_file
from recipe_editor.core.rig import Rig
from recipe_editor.core.shot import BakedAvar, Shot
from recipe_editor.io.character import Character, clip_shot, read_character
from recipe_editor.io.errors import LoadError
from recipe_editor.io.recipe_json import dump_recipe, load_recipe
from recipe_editor.io.rig_json import dump_rig, load_rig
from recipe_editor.io.shot_json import dump_shot, load_shot_json
from recipe_editor.io.usd import read_usd, write_usd

GOOD = Path(__file__).resolve().parents[1] / "data" / "good"

Loader = Callable[[Path], Any]
LOADERS: dict[str, Loader] = {"recipe": load_recipe, "shot": load_shot_json, "rig": load_rig}

# Hypothesis re-runs each test body many times with one shared folder, so the fixture
# that provides it must outlive a single example.
FUZZ_SETTINGS = {"deadline": None, "suppress_health_check": [HealthCheck.function_scoped_fixture,
                                                             HealthCheck.too_slow]}


def _good(kind: str) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(GOOD.glob(f"{kind}_*.json"))}


GOOD_BYTES = {kind: _good(kind) for kind in LOADERS}
GOOD_DOCS = {kind: {n: json.loads(b) for n, b in files.items()}
             for kind, files in GOOD_BYTES.items()}


def test_good_files_load() -> None:
    """The seeds of every mutation are themselves valid (or the fuzzing proves little)."""
    for kind, files in GOOD_BYTES.items():
        assert len(files) >= 2, kind
        for name in files:
            LOADERS[kind](GOOD / name)


# ---------------------------------------------------------------- mutations

_RAW = "@@raw:{}@@"
# Tokens written verbatim into the JSON text: the non-finite literals Python's json reads,
# overflowing and huge numbers, and a big integer no double holds.
RAW_TOKENS = ("NaN", "Infinity", "-Infinity", "1e999", "-1e999", "1e308", "-1.7976931348623157e308",
              str(10**400), str(-(10**400)), "4.9e-324", "-0", "1e-400", "1" + "0" * 5000)
WRONG_VALUES: tuple[Any, ...] = ("", "x", "1.5", "NaN", "root.rz", [], [1.0, 2.0], {}, {"a": 1},
                                 None, True, False, 0, -1, 1.5, -1e12, 2**63, 10**30)


def _raw(token: str) -> str:
    return _RAW.format(token)


def to_text(doc: Any) -> str:
    """``doc`` as JSON, with raw-token placeholders written as the bare tokens."""
    text = json.dumps(doc, ensure_ascii=False, indent=1)
    text = re.sub(r'"@@deep:(\d+)@@"', lambda m: _nested_text(int(m.group(1))), text)
    return re.sub(r'"@@raw:([^@"]+)@@"', r"\1", text)


def _locations(doc: Any) -> list[tuple[Any, Any]]:
    """``(None, None)`` then every (container, key-or-index) in ``doc``."""
    out: list[tuple[Any, Any]] = [(None, None)]
    stack = [doc]
    while stack:
        node = stack.pop()
        items = node.items() if isinstance(node, dict) else enumerate(node) \
            if isinstance(node, list) else ()
        for k, v in items:
            out.append((node, k))
            if isinstance(v, dict | list):
                stack.append(v)
    return out


def _nested_text(depth: int) -> str:
    """``depth`` levels of alternating objects and arrays around a number, as text (the
    json module's encoder recurses, so it cannot write what the loaders must refuse)."""
    opens = "".join("[" if i % 2 else '{"k": ' for i in range(depth))
    closes = "".join("]" if i % 2 else "}" for i in reversed(range(depth)))
    return f"{opens}1.0{closes}"


MUTATIONS = ("delete", "wrong_type", "raw_number", "reverse", "duplicate_item", "deep",
             "unknown_key", "swap_type_of_number", "empty_container")


@st.composite
def structural_mutation(draw: st.DrawFn, kind: str) -> tuple[str, str, list[str]]:
    """A good file of ``kind`` with 1-3 structural mutations: (seed name, text, what was done)."""
    name = draw(st.sampled_from(sorted(GOOD_DOCS[kind])))
    # The document sits in a one-item box so the root is mutated like any other value.
    box = [copy.deepcopy(GOOD_DOCS[kind][name])]
    done: list[str] = []
    for _ in range(draw(st.integers(1, 3))):
        locs = _locations(box)
        parent, key = locs[draw(st.integers(1, len(locs) - 1))]
        value = parent[key]
        what = draw(st.sampled_from(MUTATIONS))
        done.append(f"{what} at {key!r}")
        if what == "delete":
            del parent[key]
            if not box:
                box.append(None)
        elif what == "wrong_type":
            parent[key] = copy.deepcopy(draw(st.sampled_from(WRONG_VALUES)))  # lists are shared
        elif what == "raw_number":
            parent[key] = _raw(draw(st.sampled_from(RAW_TOKENS)))
        elif what == "swap_type_of_number":
            # A number written as a string, a string as a number: the commonest hand-edit slip.
            parent[key] = str(value) if isinstance(value, int | float) else 1.0
        elif what == "reverse" and isinstance(value, list):
            value.reverse()
        elif what == "duplicate_item" and isinstance(value, list) and value:
            i = draw(st.integers(0, len(value) - 1))
            value.insert(i, copy.deepcopy(value[i]))
        elif what == "deep":
            depth = draw(st.sampled_from((20, 60, 98, 99, 100, 101, 150, 3000)))
            parent[key] = f"@@deep:{depth}@@"
        elif what == "unknown_key" and isinstance(value, dict):
            value[draw(st.sampled_from(("extra", "Time", "format", "", "é")))] = 1.0
        elif what == "empty_container":
            parent[key] = {} if isinstance(value, dict) else []
    doc = box[0]
    text = to_text(doc)
    if draw(st.booleans()) and draw(st.integers(0, 4)) == 0:
        # Duplicate keys cannot live in a dict: add one to the text of the first object.
        text = re.sub(r'\{\s*("[^"]*")\s*:', lambda m: f"{{{m.group(1)}: 0, {m.group(1)}:",
                      text, count=1)
        done.append("duplicate key")
    return name, text, done


@st.composite
def byte_mutation(draw: st.DrawFn, files: dict[str, bytes]) -> tuple[str, bytes, str]:
    """A good file truncated, with bytes flipped, inserted or deleted, or lines shuffled."""
    name = draw(st.sampled_from(sorted(files)))
    data = bytearray(files[name])
    what = draw(st.sampled_from(("truncate", "flip", "insert", "delete", "drop_line",
                                 "repeat_line", "nul")))
    n = len(data)
    if what == "truncate":
        data = data[:draw(st.integers(0, n - 1))]
    elif what == "flip":
        for _ in range(draw(st.integers(1, 8))):
            i = draw(st.integers(0, n - 1))
            data[i] = draw(st.integers(0, 255))
    elif what == "insert":
        i = draw(st.integers(0, n))
        data[i:i] = draw(st.binary(min_size=1, max_size=16))
    elif what == "delete":
        i = draw(st.integers(0, n - 1))
        del data[i:i + draw(st.integers(1, 64))]
    elif what in ("drop_line", "repeat_line"):
        lines = bytes(data).splitlines(keepends=True)
        i = draw(st.integers(0, len(lines) - 1))
        if what == "drop_line":
            del lines[i]
        else:
            lines.insert(i, lines[i])
        data = bytearray(b"".join(lines))
    else:
        data[draw(st.integers(0, n - 1))] = 0
    return name, bytes(data), what


# ---------------------------------------------------------------- the promise


def _finite_numbers(value: Any) -> bool:
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, float) and not math.isfinite(v):
            return False
        if isinstance(v, dict):
            stack.extend(v.values())
        elif isinstance(v, list | tuple):
            stack.extend(v)
    return True


def _check_loaded(value: Any) -> None:
    """A loaded value is usable: finite everywhere and savable again."""
    if isinstance(value, Shot):
        assert math.isfinite(value.fps) and value.fps > 0
        assert math.isfinite(value.start) and math.isfinite(value.end)
        assert value.start <= value.end
        for avar in value.avars.values():
            if isinstance(avar, BakedAvar):
                assert all(map(math.isfinite, avar.times.tolist() + avar.values.tolist()))
            else:
                for k in avar.knots:
                    nums = [k.time, k.value, k.pre_tan_width, k.pre_tan_slope, k.post_tan_width,
                            k.post_tan_slope, 0.0 if k.pre_value is None else k.pre_value]
                    assert all(map(math.isfinite, nums)), k
        assert _finite_numbers(value.metadata)
        dump_shot(value)
    elif isinstance(value, Rig):
        dump_rig(value)
    elif isinstance(value, Character):
        dump_rig(value.rig)
        skin = value.rig.skin
        if skin is not None:
            assert np.all(np.isfinite(skin.points)) and np.all(np.isfinite(skin.inverse_bind))
    else:
        for ing in value.ingredients:
            for t in ing.targets:
                assert all(map(math.isfinite, (t.scale, t.offset, t.shift))), t
            if ing.filter is not None:
                assert math.isfinite(ing.filter.cutoff_period) and ing.filter.cutoff_period > 0
        dump_recipe(value)


def load_or_refuse(loader: Loader, path: Path) -> Any:
    """Load ``path``: the value, or ``None`` after checking the LoadError is well formed.

    Any other exception propagates and fails the test, with Hypothesis's minimal example.
    """
    try:
        value = loader(path)
    except LoadError as exc:
        event("refused")
        assert exc.problems, "a LoadError must carry at least one problem"
        for p in exc.problems:
            assert p.file == str(path), p
            assert isinstance(p.message, str) and p.message.strip(), p
        return None
    event("loaded")
    _check_loaded(value)
    return value


@pytest.fixture(scope="module")
def fuzz_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


# Example counts: 1750 in all, about 10 s alone on a loaded 2-core machine.
@pytest.mark.parametrize("kind", sorted(LOADERS))
@settings(max_examples=300, **FUZZ_SETTINGS)
@given(data=st.data())
def test_structural_mutations_only_raise_load_error(kind: str, data: st.DataObject,
                                                    fuzz_dir: Path) -> None:
    _, text, _ = data.draw(structural_mutation(kind))
    path = fuzz_dir / f"{kind}.json"
    path.write_text(text, encoding="utf-8")
    value = load_or_refuse(LOADERS[kind], path)
    # `recipe-editor validate` reaches the same loaders through its own dispatch.
    problems = validate_file(str(path))
    assert all(p.file == str(path) for p in problems)
    if kind != "rig":
        assert (problems == []) == (value is not None)


@pytest.mark.parametrize("kind", sorted(LOADERS))
@settings(max_examples=150, **FUZZ_SETTINGS)
@given(data=st.data())
def test_byte_mutations_only_raise_load_error(kind: str, data: st.DataObject,
                                              fuzz_dir: Path) -> None:
    _, blob, _ = data.draw(byte_mutation(GOOD_BYTES[kind]))
    path = fuzz_dir / f"{kind}_bytes.json"
    path.write_bytes(blob)
    load_or_refuse(LOADERS[kind], path)


# ---------------------------------------------------------------- USD


class Seeds(dict):
    """File name -> bytes, shown by name only (Hypothesis prints a failing test's arguments)."""

    def __repr__(self) -> str:
        return f"Seeds({sorted(self)})"


def _usda_seeds(folder: Path) -> Seeds:
    seeds = Seeds()
    for name in sorted(GOOD_BYTES["shot"]):
        out = folder / (Path(name).stem + ".usda")
        write_usd(load_shot_json(GOOD / name), out)
        seeds[out.name] = out.read_bytes()
    return seeds


@pytest.fixture(scope="module")
def usda_seeds(fuzz_dir: Path) -> Seeds:
    return _usda_seeds(fuzz_dir)


def test_usda_seeds_load(usda_seeds: dict[str, bytes], fuzz_dir: Path) -> None:
    for name in usda_seeds:
        assert isinstance(read_usd(fuzz_dir / name), Shot)


_USD_NUMBER = re.compile(rb"(?<![\w.])-?\d+(?:\.\d+)?(?:e-?\d+)?(?![\w.])")
USD_REPLACEMENTS = (b"nan", b"inf", b"-inf", b"1e999", b"1e308", str(10**400).encode(), b"\"x\"",
                    b"[]", b"None", b"", b"-0", b"1e-400")
USD_TOKEN_SWAPS = ((b"double", b"float"), (b"double", b"string"), (b"double", b"token"),
                   (b"double", b"double[]"), (b"custom ", b""), (b"bezier", b"hermite"),
                   (b"curve", b"held"), (b"curve", b"bogus"), (b"defaultPrim", b"notDefaultPrim"),
                   (b"def ", b"over "), (b"def ", b"class "), (b"post ", b"pre "),
                   (b"pre (", b"pre ("), (b"{", b"{{"), (b"}", b""), (b"string[]", b"int[]"),
                   (b"dictionary", b"string"),
                   (b"timeCodesPerSecond = ", b"timeCodesPerSecond = -"),
                   (b"metadata_json = '{", b"metadata_json = '["),
                   (b"int version", b"string version"))


@st.composite
def usda_mutation(draw: st.DrawFn, seeds: dict[str, bytes]) -> tuple[str, bytes, str]:
    """A written ``.usda`` with numbers or type names replaced, or bytes mutated."""
    what = draw(st.sampled_from(("number", "token", "bytes", "bytes", "number", "token")))
    name = draw(st.sampled_from(sorted(seeds)))
    data = seeds[name]
    if what == "bytes":
        return draw(byte_mutation(seeds))
    if what == "number":
        spans = [m.span() for m in _USD_NUMBER.finditer(data)]
        for _ in range(draw(st.integers(1, 3))):
            a, b = spans[draw(st.integers(0, len(spans) - 1))]
            data = data[:a] + draw(st.sampled_from(USD_REPLACEMENTS)) + data[b:]
            spans = [m.span() for m in _USD_NUMBER.finditer(data)]
        return name, data, "number"
    old, new = draw(st.sampled_from(USD_TOKEN_SWAPS))
    count = data.count(old)
    if count:
        nth = draw(st.integers(0, count - 1))
        at = -1
        for _ in range(nth + 1):
            at = data.index(old, at + 1)
        data = data[:at] + new + data[at + len(old):]
    return name, data, f"token {old!r} -> {new!r}"


@settings(max_examples=400, **FUZZ_SETTINGS)
@given(data=st.data())
def test_usda_mutations_only_raise_load_error(data: st.DataObject, usda_seeds: dict[str, bytes],
                                              fuzz_dir: Path) -> None:
    _, blob, _ = data.draw(usda_mutation(usda_seeds))
    path = fuzz_dir / "mutated.usda"
    path.write_bytes(blob)
    load_or_refuse(read_usd, path)


# ---------------------------------------------------------------- characters: glTF and BVH


def _gltf_seed() -> tuple[dict[str, Any], bytes]:
    """A skinned two-bone character with a rotation and a translation clip, a triangle and a
    material: the JSON (buffer as a data: URI) and the same file as ``.glb`` bytes."""
    import base64
    import tempfile

    from scipy.spatial.transform import Rotation

    from tests.io.gltf_builder import two_bone

    b = two_bone()
    times = b.accessor([0.0, 0.5, 1.0])
    turn = b.accessor(Rotation.from_euler("z", [[0.0], [45.0], [90.0]], degrees=True).as_quat(),
                      5126, "VEC4")
    slide = b.accessor([[0, 1, 0], [0.5, 1, 0], [0, 1, 0]], 5126, "VEC3")
    b.animation("swing", [(1, "rotation", times, turn, "LINEAR"),
                          (1, "translation", times, slide, "STEP")])
    points = b.accessor([[0, 0, 0], [1, 1, 0], [0, 2, 0]], 5126, "VEC3")
    joints = b.accessor([[0, 0, 0, 0], [0, 1, 0, 0], [1, 0, 0, 0]], 5121, "VEC4")
    weights = b.accessor([[1, 0, 0, 0], [0.5, 0.5, 0, 0], [1, 0, 0, 0]], 5126, "VEC4")
    indices = b.accessor([0, 1, 2], 5123, "SCALAR")
    b.doc["meshes"] = [{"primitives": [{"attributes": {"POSITION": points, "JOINTS_0": joints,
                                                       "WEIGHTS_0": weights},
                                        "indices": indices, "material": 0}]}]
    b.doc["materials"] = [{"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.2, 0.1, 1]}}]
    b.node("body", parent=None)
    b.doc["nodes"][-1].update(mesh=0, skin=0)
    with tempfile.TemporaryDirectory() as tmp:
        glb = b.glb(Path(tmp) / "seed.glb").read_bytes()
    doc = b._finished()
    doc["buffers"][0]["uri"] = ("data:application/octet-stream;base64,"
                                + base64.b64encode(bytes(b.bin)).decode())
    return doc, glb


BVH_SEED = b"""HIERARCHY
ROOT hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT spine
  {
    OFFSET 0 1 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    End Site
    {
      OFFSET 0 1 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.0333333
0 0 0 0 0 0 10 0 0
0.5 0 0 5 0 0 20 -3 1
1 0 0 10 0 0 30 -6 2
"""

GLTF_DOC, GLB_BYTES = _gltf_seed()
GOOD_DOCS["gltf"] = {"seed.gltf": GLTF_DOC}
CHARACTER_BYTES = {"seed.glb": GLB_BYTES, "seed.gltf": json.dumps(GLTF_DOC).encode(),
                   "seed.bvh": BVH_SEED}


def load_character_or_refuse(path: Path) -> Any:
    """The character in ``path`` (each clip made a shot, checked like any), or None when
    refused."""
    character = load_or_refuse(read_character, path)
    if character is not None:
        for clip in character.clips:
            load_or_refuse(lambda _p, c=clip.name: clip_shot(character, c), path)
    return character


def test_character_seeds_load(fuzz_dir: Path) -> None:
    for name, data in CHARACTER_BYTES.items():
        path = fuzz_dir / name
        path.write_bytes(data)
        character = read_character(path)
        assert character.clips, name
        for clip in character.clips:
            _check_loaded(clip_shot(character, clip.name))
        _check_loaded(character)


@settings(max_examples=300, **FUZZ_SETTINGS)
@given(data=st.data())
def test_gltf_structural_mutations_only_raise_load_error(data: st.DataObject,
                                                         fuzz_dir: Path) -> None:
    _, text, _ = data.draw(structural_mutation("gltf"))
    path = fuzz_dir / "mutant.gltf"
    path.write_text(text, encoding="utf-8")
    load_character_or_refuse(path)


@settings(max_examples=300, **FUZZ_SETTINGS)
@given(data=st.data())
def test_character_byte_mutations_only_raise_load_error(data: st.DataObject,
                                                        fuzz_dir: Path) -> None:
    name, blob, _ = data.draw(byte_mutation(CHARACTER_BYTES))
    path = fuzz_dir / f"mutant_bytes{Path(name).suffix}"
    path.write_bytes(blob)
    load_character_or_refuse(path)


# ---------------------------------------------------------------- USD layer stacks

#: Layer files a fuzzed stack may point an arc at, by what they are. Good ones compose;
#: every other kind must make the whole shot a LoadError (never a hang, a crash, or a shot
#: silently missing the layer's avars).
GOOD_LAYERS = ("anim.usda", "over.usda", "anim.usdc")
BAD_LAYERS = ("truncated.usda", "garbage.usdc", "crasher.usdc", "missing.usda", "pipe.usda",
              "folder.usda", "notes.txt", "/dev/null", "/etc/passwd",
              "http://example.com/anim.usda", "../outside/missing.usda")
CRATES = ("anim.usdc", "crasher.usdc")
SEED_SHOT = load_shot_json(GOOD / "shot_format_example.json")
STACK_HEAD = """#usda 1.0
(
    defaultPrim = "fish"
    endTimeCode = 48
    startTimeCode = 1
    timeCodesPerSecond = 24
{sublayers})
"""


@pytest.fixture(scope="module")
def stack_dir(fuzz_dir: Path) -> Path:
    import shutil

    folder = fuzz_dir / "stack"
    folder.mkdir()
    write_usd(load_shot_json(GOOD / "shot_format_example.json"), folder / "seed.usda")
    seed = (folder / "seed.usda").read_text("utf-8")
    (folder / "anim.usda").write_text(seed, encoding="utf-8")
    write_usd(load_shot_json(GOOD / "shot_format_example.json"), folder / "anim.usdc")
    prim = re.search(r'defaultPrim = "([^"]+)"', seed)
    assert prim is not None
    (folder / "over.usda").write_text(f'#usda 1.0\n(\n    defaultPrim = "{prim.group(1)}"\n)\n'
                                      f'over "{prim.group(1)}"\n{{\n}}\n', "utf-8")
    (folder / "truncated.usda").write_text(seed[: len(seed) // 2], encoding="utf-8")
    (folder / "garbage.usdc").write_bytes(bytes(range(256)) * 4)
    shutil.copyfile(GOOD.parent / "bad" / "crashers" / "usdc_one_byte_changed.usdc",
                    folder / "crasher.usdc")
    os.mkfifo(folder / "pipe.usda")
    (folder / "folder.usda").mkdir()
    (folder / "notes.txt").write_text("not a layer\n", encoding="utf-8")
    return folder


@st.composite
def layer_stack(draw: st.DrawFn) -> tuple[list[tuple[str, str]], dict[str, list[tuple[str, str]]]]:
    """Arcs of a root layer and of 0-2 middle layers: ``(kind, target)`` pairs, where a
    target is a pool file, ``mid0.usda``/``mid1.usda`` or ``root.usda`` itself."""
    pool = st.sampled_from(GOOD_LAYERS * 3 + BAD_LAYERS)
    kinds = st.sampled_from(("subLayers", "subLayers", "references", "payload"))
    n_mid = draw(st.integers(0, 2))
    mids = [f"mid{i}.usda" for i in range(n_mid)]
    target = pool | st.sampled_from(mids) if mids else pool
    middle = {m: draw(st.lists(st.tuples(kinds, pool | st.just("root.usda")), max_size=2))
              for m in mids}
    root = draw(st.lists(st.tuples(kinds, target), max_size=3))
    return root, middle


def _stack_text(arcs: list[tuple[str, str]], *, head: bool) -> str:
    def asset(name: str) -> str:
        return name if "/" in name or ":" in name else f"./{name}"

    # An asset listed twice in one arc list is a syntax error in OpenUSD's own parser.
    subs, refs, pays = (list(dict.fromkeys(asset(t) for k, t in arcs if k == kind))
                        for kind in ("subLayers", "references", "payload"))
    listed = ", ".join(f"@{s}@" for s in subs)
    sublayers = f"    subLayers = [{listed}]\n" if subs else ""
    # A middle layer has a default prim too, so that it can be referenced.
    text = STACK_HEAD.format(sublayers=sublayers) if head else (
        f'#usda 1.0\n(\n    defaultPrim = "fish"\n{sublayers})\n')
    meta = []
    if refs:
        meta.append("references = [" + ", ".join(f"@{r}@" for r in refs) + "]")
    if pays:
        meta.append("payload = [" + ", ".join(f"@{p}@" for p in pays) + "]")
    prim = "def" if head else "over"
    if not meta:
        return text + f'{prim} "fish"\n{{\n}}\n'
    return text + f'{prim} "fish" ({"; ".join(meta)})\n{{\n}}\n'


def _stack_is_good(arcs: list[tuple[str, str]], middle: dict[str, list[tuple[str, str]]],
                   seen: tuple[str, ...] = ("root.usda",)) -> bool:
    for _, target in arcs:
        if target in middle:
            if target in seen or not _stack_is_good(middle[target], middle, (*seen, target)):
                return False
        elif target not in GOOD_LAYERS:
            return False
    return True


def _targets(arcs: list[tuple[str, str]], middle: dict[str, list[tuple[str, str]]]) -> set[str]:
    out = {t for _, t in arcs}
    for m in list(out & set(middle)):
        out |= {t for _, t in middle[m]}
    return out


@settings(max_examples=60, **FUZZ_SETTINGS)
@given(stack=layer_stack())
def test_usd_layer_stacks_load_only_when_every_layer_is_good(
        stack: tuple[list[tuple[str, str]], dict[str, list[tuple[str, str]]]],
        stack_dir: Path) -> None:
    import faulthandler

    root_arcs, middle = stack
    for name, arcs in middle.items():
        (stack_dir / name).write_text(_stack_text(arcs, head=False), encoding="utf-8")
    for stale in ({"mid0.usda", "mid1.usda"} - set(middle)):
        (stack_dir / stale).unlink(missing_ok=True)
    root = stack_dir / "root.usda"
    root.write_text(_stack_text(root_arcs, head=True), encoding="utf-8")
    # A FIFO opened by mistake would block forever: fail loudly instead of hanging the suite.
    faulthandler.dump_traceback_later(240, exit=True)
    try:
        value = load_or_refuse(read_usd, root)
        if not _targets(root_arcs, middle) & set(CRATES):
            # validate agrees (skipped with crates: each costs a guard process).
            assert (validate_file(str(root)) == []) == (value is not None)
    finally:
        faulthandler.cancel_dump_traceback_later()
    good = _stack_is_good(root_arcs, middle)
    assert (value is not None) == good, (root_arcs, middle)
    if value is not None and _targets(root_arcs, middle) & {"anim.usda", "anim.usdc"}:
        # The avars of every layer reached are there: nothing is silently left out.
        assert value.avars == SEED_SHOT.avars
