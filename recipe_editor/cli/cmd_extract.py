"""``recipe-editor extract SHOT... --source AVAR --targets A,B,... [-o RECIPE]``.

Extracts a one-ingredient recipe from each example shot (shot JSON, OpenUSD, or a
per-frame CSV through :mod:`recipe_editor.io.csv_import`) and writes it as recipe
JSON, to ``-o`` or stdout, each target carrying its ``fit``.  A table of shift,
scale, offset and r2 per target (with another shift that fits nearly as well, where
there is one), and every warning, goes to stderr.  With several
shots ``-o`` is a folder that receives ``<shot file stem>.json`` for each.
"""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path
from typing import Any, TextIO

from recipe_editor.cli._common import Progress, fail_with_problems, split_names, usage_error
from recipe_editor.cli._outputs import OutputError, make_folder, plan, refuse_inputs
from recipe_editor.core.extraction import (
    Extraction,
    ExtractionError,
    ExtractionRow,
    extract_ingredient,
)
from recipe_editor.core.recipe_types import Fit, Ingredient, Recipe, Target
from recipe_editor.core.shot import Shot
from recipe_editor.io.errors import LoadError, Problem

#: Shot metadata keys copied into the extracted recipe's metadata (credit travels along).
CARRIED_METADATA = ("attribution", "licence", "license", "source")


def load_example_shot(path: str, clip: str | None = None) -> Shot:
    """A shot from JSON, OpenUSD, a character file's ``clip`` or (by its ``.csv``
    extension) a per-frame CSV."""
    if Path(path).suffix.lower() == ".csv":
        from recipe_editor.io.csv_import import load_csv_shot

        return load_csv_shot(path)
    from recipe_editor.io.shots import load_shot

    return load_shot(path, clip=clip)


def _round(value: float) -> float:
    # round(-4e-6, 4) is -0.0; adding 0.0 makes it 0.0 and changes no other number.
    return round(value, 4) + 0.0


def rounded(ingredient: Ingredient) -> Ingredient:
    """The ingredient with numbers rounded for a readable file: shifts, offsets and fits to
    1e-4, scales to 6 significant digits (far below what extraction can resolve); a tiny
    negative number rounds to 0, never to -0."""
    targets = []
    for t in ingredient.targets:
        fit = None if t.fit is None else Fit(_round(t.fit.r2), _round(t.fit.rms))
        targets.append(Target(t.avar, float(f"{t.scale:.6g}") + 0.0, _round(t.offset),
                              _round(t.shift), fit))
    return ingredient.with_(targets=tuple(targets))


def extraction_recipe(extraction: Extraction, shot: Shot, shot_path: str,
                      settings: dict[str, Any]) -> Recipe:
    """The one-ingredient recipe an extraction makes (rounded), saying where it came from."""
    ing = rounded(extraction.ingredient)
    name = shot.name or Path(shot_path).stem
    metadata: dict[str, Any] = {
        "extracted_from": Path(shot_path).name,
        "extraction": {"source": ing.source, **settings},
    }
    if extraction.warnings:
        metadata["extraction"]["warnings"] = list(extraction.warnings)
    for key in CARRIED_METADATA:
        if key in shot.metadata:
            metadata[key] = shot.metadata[key]
    return Recipe(
        name=name,
        ingredients=(ing,),
        character=shot.character,
        description=f"Extracted from {Path(shot_path).name}: {ing.source} copied onto "
        f"{len(ing.targets)} target(s).",
        metadata=metadata,
    )


def also_fits(row: ExtractionRow) -> str:
    """The other shift that fits nearly as well (the nearest), and how many more, or ""."""
    if not row.alternatives:
        return ""
    a = row.alternatives[0]
    more = f" (+{len(row.alternatives) - 1} more)" if len(row.alternatives) > 1 else ""
    return f"{a.shift:+z.2f} x{a.scale:z.4f} r2 {a.r2:z.3f}{more}"


def print_table(extraction: Extraction, shot_path: str, out: TextIO) -> None:
    """The per-target table (shift, scale, offset, r2, and another shift that fits nearly
    as well) and the warnings, for a person."""
    rows = extraction.rows
    width = max([len("target"), *(len(r.avar) for r in rows)])
    also = any(r.alternatives for r in rows)
    print(f"{shot_path}: {extraction.ingredient.source} -> {len(rows)} target(s)", file=out)
    print(f"  {'target':<{width}}  {'shift':>8}  {'scale':>8}  {'offset':>9}  {'r2':>6}"
          + ("  also fits (shift, scale, r2)" if also else ""), file=out)
    for r in rows:
        # "z": a value that rounds to zero prints as 0, not -0.
        line = (f"  {r.avar:<{width}}  {r.shift:z8.3f}  {r.scale:z8.4f}  {r.offset:z9.4f}  "
                f"{r.r2:z6.3f}")
        print(f"{line}  {also_fits(r)}".rstrip() if also else line, file=out)
    for w in extraction.warnings:
        print(f"  warning: {w}", file=out)


def _check_recipe(recipe: Recipe, where: str) -> str:
    """The recipe's file text, or ValueError when the loader would refuse it (a cutoff past
    the format's range): nothing that would not load is printed or written."""
    from recipe_editor.io.recipe_json import dump_recipe, recipe_from_json, recipe_to_json

    try:
        recipe_from_json(recipe_to_json(recipe), where)
    except LoadError as exc:
        raise ValueError(f"not written, the recipe could not be opened again: "
                         f"{exc.summary()}") from None
    return dump_recipe(recipe)


def run(args: argparse.Namespace) -> int:
    """Extract from every shot; 2 for usage errors, 1 if any shot could not be extracted."""
    from recipe_editor.io.atomic import atomic_write_text

    targets = split_names(args.targets)
    if not targets:
        return usage_error("extract", "--targets names no avar")
    if args.min_shift is not None and args.max_shift is not None \
            and args.min_shift > args.max_shift:
        return usage_error("extract", f"--min-shift {args.min_shift:g} is above --max-shift "
                           f"{args.max_shift:g}")
    shots: list[str] = list(args.shots)
    outputs: list[Path] | None = None
    if len(shots) > 1 and not args.output:
        return usage_error("extract", "with several shots, -o must name a folder")
    if args.output:
        try:
            outputs, folder = plan(shots, args.output, lambda s: f"{Path(s).stem}.json",
                                   file_suffixes=(".json",))
            refuse_inputs(outputs, [(s, "an input shot") for s in shots])
        except OutputError as exc:
            return usage_error("extract", str(exc))
        unmade = make_folder(args.output) if folder else []
        if unmade:
            return fail_with_problems(unmade)

    settings = {"min_shift": args.min_shift, "max_shift": args.max_shift,
                "highpass": args.highpass}
    problems: list[Problem] = []
    bar = Progress(shots, "extract")
    for i, path in enumerate(bar):
        try:
            shot = load_example_shot(path, getattr(args, "clip", None))
            extraction = extract_ingredient(
                shot, args.source, targets, min_shift=args.min_shift, max_shift=args.max_shift,
                highpass=args.highpass, name=args.source.rpartition(".")[0] or args.source,
            )
        except LoadError as exc:
            problems.extend(exc.problems)
            continue
        except ExtractionError as exc:
            problems.append(Problem(path, "", str(exc)))
            continue
        table = io.StringIO()
        print_table(extraction, path, table)
        bar.write(table.getvalue())
        recipe = extraction_recipe(extraction, shot, path, settings)
        target = str(outputs[i]) if outputs is not None else "stdout"
        try:
            text = _check_recipe(recipe, target)
            if outputs is not None:
                atomic_write_text(outputs[i], text)
            else:
                sys.stdout.write(text)
        except OSError as exc:
            problems.append(Problem(target, "", f"cannot write: {exc.strerror or exc}"))
        except ValueError as exc:
            problems.append(Problem(path, "", str(exc)))
    if problems:
        return fail_with_problems(problems)
    return 0
