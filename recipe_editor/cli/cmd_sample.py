"""``recipe-editor sample SHOT --avars A,B --frames START:END[:STEP] [--format csv|json]``.

Evaluates avars at frames START, START+STEP, ... up to END inclusive (STEP defaults
to 1; all three may be fractional or negative except STEP > 0). Values are printed
with ``repr`` so a caller can compare to 1e-12.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from recipe_editor.cli._common import fail_with_problems, split_names, usage_error
from recipe_editor.core.limits import MAX_SAMPLE_VALUES
from recipe_editor.core.ts import Spline
from recipe_editor.io.errors import Problem
from recipe_editor.io.shots import load_shot


class FramesError(ValueError):
    """A ``--frames`` value that does not parse or describes no frames."""


def parse_frames(text: str) -> np.ndarray:
    """``"START:END[:STEP]"`` -> the frame times, END inclusive; :class:`FramesError` if bad."""
    parts = text.split(":")
    if len(parts) not in (2, 3):
        raise FramesError(f"--frames {text!r}: expected START:END or START:END:STEP")
    try:
        nums = [float(p) for p in parts]
    except ValueError:
        raise FramesError(f"--frames {text!r}: START, END and STEP must be numbers") from None
    if not all(math.isfinite(x) for x in nums):
        raise FramesError(f"--frames {text!r}: START, END and STEP must be finite")
    start, end = nums[0], nums[1]
    step = nums[2] if len(nums) == 3 else 1.0
    if step <= 0:
        raise FramesError(f"--frames {text!r}: STEP must be > 0")
    if end < start:
        raise FramesError(f"--frames {text!r}: END must not be before START")
    # END - START overflows to infinity for -1e308:1e308: then it is simply too many frames.
    span = (end - start) / step
    if not math.isfinite(span):
        span = end / step - start / step
    if not math.isfinite(span) or span >= MAX_SAMPLE_VALUES:
        shown = f"{span + 1:.3g}" if math.isfinite(span) else "more than 1e308"
        raise FramesError(f"--frames {text!r}: {shown} frames is over the limit of "
                          f"{MAX_SAMPLE_VALUES:,} values")
    # The small slack keeps END itself when (END-START)/STEP lands a hair under an integer.
    count = math.floor(span + 1e-9) + 1
    if count > MAX_SAMPLE_VALUES:
        raise FramesError(f"--frames {text!r}: {count:,} frames is over the limit of "
                          f"{MAX_SAMPLE_VALUES:,} values")
    times = start + step * np.arange(count, dtype=float)
    if abs(times[-1] - end) <= 1e-9 * max(1.0, abs(end)):
        times[-1] = end
    return times


def run(args: argparse.Namespace) -> int:
    """Print the samples; 2 for bad ``--frames``/``--avars``, 1 for a bad shot or unknown avar."""
    try:
        times = parse_frames(args.frames)
    except FramesError as exc:
        return usage_error("sample", str(exc))
    names = split_names(args.avars)
    if not names:
        return usage_error("sample", "--avars names no avar")
    # What costs memory is every value printed: frames times avars.
    if times.size * len(names) > MAX_SAMPLE_VALUES:
        return usage_error("sample", f"--frames {args.frames!r} with {len(names)} avars is "
                           f"{times.size * len(names):,} values, over the limit of "
                           f"{MAX_SAMPLE_VALUES:,}")
    shot = load_shot(args.shot, clip=args.clip)
    missing = [n for n in names if n not in shot.avars]
    if missing:
        known = ", ".join(list(shot.avars)[:12]) + (", ..." if len(shot.avars) > 12 else "")
        return fail_with_problems([Problem(args.shot, "", f"no avar {n!r} in this shot "
                                           f"(it has: {known or 'none'})") for n in missing])
    # An empty spline has no value (it evaluates to NaN): say so rather than print "nan".
    empty = [n for n in names if isinstance(shot.avars[n], Spline) and not shot.avars[n].knots]
    if empty:
        return fail_with_problems([Problem(args.shot, "", f"avar {n!r} has no knots, so it has "
                                           "no value to sample") for n in empty])
    values = shot.sample(names, times)
    if args.format == "json":
        doc = {"frames": times.tolist(),
               "avars": {n: values[i].tolist() for i, n in enumerate(names)}}
        sys.stdout.write(json.dumps(doc) + "\n")
        return 0
    out = [",".join(["frame", *names])]
    rows = np.column_stack([times, values.T]).tolist()
    out.extend(",".join(map(repr, row)) for row in rows)
    sys.stdout.write("\n".join(out) + "\n")
    return 0
