"""File policy without a window: what of a document is saved, and where it went."""

from __future__ import annotations

import os

from recipe_editor.io.recipe_json import load_recipe
from recipe_editor.io.shots import load_shot
from recipe_editor.model.files import SavedFiles, load_document, recipe_for_shot
from recipe_editor.resources import DEFAULT_RECIPE, DEFAULT_SHOT


def test_the_document_is_saved_once_both_shot_and_recipe_are(tmp_path) -> None:
    doc = load_document(DEFAULT_SHOT)
    files = SavedFiles(doc)
    assert not files.modified
    knot = doc.curve("root.rz").knots[3]
    doc.move_knot("root.rz", 3, knot.time, knot.value + 5.0)
    doc.set_target(0, 0, scale=0.5)
    assert files.modified and files.unsaved_parts() == ["the recipe", "the shot's source curves"]
    files.save_recipe(tmp_path / "r.json")
    assert files.modified and doc.dirty and files.unsaved_parts() == ["the shot's source curves"]
    files.save_shot(tmp_path / "s.json")
    assert not files.modified and not doc.dirty
    assert doc.shot_path == str(tmp_path / "s.json")
    # The saved shot names its recipe, so it opens with it.
    assert recipe_for_shot(load_shot(tmp_path / "s.json"), tmp_path / "s.json") == \
        tmp_path / "r.json"
    assert load_recipe(tmp_path / "r.json") == doc.recipe


def test_opening_a_shot_brings_the_recipe_it_names_and_counts_as_saved(tmp_path) -> None:
    doc = load_document(DEFAULT_SHOT)
    files = SavedFiles(doc)
    doc.set_target(0, 0, scale=0.5)
    files.save_shot(tmp_path / "copy.json")
    assert files.recipe_modified
    assert files.open_shot(tmp_path / "copy.json") is None
    assert doc.recipe == load_recipe(DEFAULT_RECIPE) and not files.modified
    files.forget()
    assert files.modified


def test_a_character_file_opens_with_its_own_rig(tmp_path) -> None:
    bvh = tmp_path / "wave.bvh"
    bvh.write_text("HIERARCHY\nROOT hips\n{\n  OFFSET 0 0 0\n"
                   "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
                   "  JOINT arm\n  {\n    OFFSET 0 1 0\n"
                   "    CHANNELS 3 Zrotation Xrotation Yrotation\n"
                   "    End Site\n    {\n      OFFSET 0 1 0\n    }\n  }\n}\n"
                   "MOTION\nFrames: 3\nFrame Time: 0.04\n"
                   "0 0 0 0 0 0 0 0 0\n0 0 0 10 0 0 20 0 0\n0 0 0 0 0 0 0 0 0\n",
                   encoding="utf-8")
    doc = load_document(bvh)
    assert doc.rig is not None and [j.name for j in doc.rig.joints][:2] == ["hips", "arm"]
    files = SavedFiles(load_document(None))
    files.open_shot(bvh)
    # The clip is no file to save into: Save Shot asks where, never into the .bvh.
    assert files.document.rig is not None and files.document.shot_path is None
    assert not files.modified


def test_a_clip_saved_anywhere_opens_again_with_its_character(tmp_path) -> None:
    import json
    from pathlib import Path

    fox = Path(__file__).resolve().parents[1] / "data" / "characters" / "quaternius_fox.glb"
    doc = load_document(fox, clip="Walk")
    # A clip is no file of its own: Save Shot asks where (never into the .glb).
    assert doc.shot_path is None and doc.rig.skin is not None
    files = SavedFiles(doc)
    assert not files.modified
    first = tmp_path / "a" / "walk.json"
    first.parent.mkdir()
    files.save_shot(first)
    written = json.loads(first.read_text(encoding="utf-8"))["metadata"]
    # Beside the shot: the character's rig, as import writes it, both naming the .glb
    # relative to where they are (no absolute path in a file).
    assert written["rig"] == "quaternius_fox.rig.json"
    assert written["source"]["file"] == Path(os.path.relpath(fox, first.parent)).as_posix()
    rig_file = json.loads((first.parent / written["rig"]).read_text(encoding="utf-8"))
    assert rig_file["skin"]["source"] == written["source"]["file"]
    again = load_document(first)
    assert again.rig is not None and again.rig.skin is not None
    assert again.rig.skin.vertex_count == doc.rig.skin.vertex_count
    assert set(again.shot.avars) == set(doc.shot.avars)
    # Saved on from there into another folder (and as USD), it still finds its character.
    other = tmp_path / "b" / "deeper" / "walk.usda"
    other.parent.mkdir(parents=True)
    SavedFiles(again).save_shot(other)
    third = load_document(other)
    assert third.rig is not None and third.rig.skin is not None
    # The applied shot exported from it names the character the same way.
    SavedFiles(third).export_shot(tmp_path / "applied.json")
    assert load_document(tmp_path / "applied.json").rig.skin is not None


def test_a_bundled_rig_is_named_not_copied(tmp_path) -> None:
    files = SavedFiles(load_document(DEFAULT_SHOT))
    files.save_shot(tmp_path / "fish.json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fish.json"]
    assert load_document(tmp_path / "fish.json").rig is not None
