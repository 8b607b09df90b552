"""Remake the README's gallery: one editor screenshot per bundled example.

Each picture is ``recipe-editor gui SHOT --frame F --screenshot PNG`` in a 1600x900
window (the fish without its filter uses a copy of the swim recipe with the filters
removed). Needs a display: run it under ``xvfb-run -a -s "-screen 0 1600x900x24"``.
``fox_gallop_blender.png`` is rendered by Blender instead (see the README).

    xvfb-run -a -s "-screen 0 1600x900x24" .venv/bin/python docs/images/make_gallery.py
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
IMAGES = ROOT / "docs" / "images"
SHOTS = ROOT / "example_shots"
RECIPES = ROOT / "resources" / "recipes"

CLI = "import sys; from recipe_editor.cli import main; sys.exit(main(sys.argv[1:]))"
#: picture -> (shot, recipe or None for the one the shot names, frame, extra gui arguments)
GALLERY: dict[str, tuple[Path, Path | None, int, list[str]]] = {
    "fish_swim_turns": (SHOTS / "fish_swim_turns.json", None, 40, []),
    "fish_without_filter": (SHOTS / "fish_swim_turns.json", None, 150, []),
    "tentacle_wave": (SHOTS / "tentacle_wave.json", None, 60, []),
    "dino_tail_walk": (SHOTS / "dino_tail_walk.json", None, 50, []),
    "spine_breathing": (SHOTS / "spine_breathing.json", None, 40, []),
    "fox_tail_eating": (SHOTS / "fox_tail_eating.json", None, 40, []),
    "fox_gallop": (SHOTS / "fox" / "quaternius_fox.glb", RECIPES / "fox_gallop_tail.json", 6,
                   ["--clip", "Gallop"]),
}


def _unfiltered_fish(folder: Path) -> Path:
    """The swim recipe with every ingredient's filter removed, written in ``folder``."""
    recipe = json.loads((RECIPES / "fish_swim.json").read_text(encoding="utf-8"))
    recipe["name"] = "fish_swim_unfiltered"
    for ingredient in recipe["ingredients"]:
        ingredient.pop("filter", None)
    path = folder / "fish_swim_unfiltered.json"
    path.write_text(json.dumps(recipe, indent=2), encoding="utf-8")
    return path


def main() -> int:
    """Write every gallery picture; 1 when one of them could not be made."""
    with tempfile.TemporaryDirectory() as tmp:
        failed = 0
        for name, (shot, recipe, frame, extra) in GALLERY.items():
            if name == "fish_without_filter":
                recipe = _unfiltered_fish(Path(tmp))
            cmd = [sys.executable, "-c", CLI, "gui", str(shot), "--frame", str(frame),
                   "--screenshot", str(IMAGES / f"{name}.png"), *extra]
            if recipe is not None:
                cmd += ["--recipe", str(recipe)]
            done = subprocess.run(cmd, check=False)
            print(f"{name}.png: {'written' if done.returncode == 0 else 'FAILED'}")
            failed |= done.returncode != 0
    return int(failed)


if __name__ == "__main__":
    sys.exit(main())
