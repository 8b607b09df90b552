"""The live document: a shot, a recipe and a rig, every target kept evaluated.

The shot and the recipe are immutable values, so the document's state is just
the pair ``(shot, recipe)``.  Every edit builds a new pair, re-applies only the
ingredients that read a changed avar (directly or down a chain), and pushes
``(label, before, after)`` on the undo stack: undo and redo reinstall a pair,
exact by construction.  Each edit emits one typed event (``model/events.py``).

Drags (:class:`KnotDrag`) and spinner spins (:class:`Spin`) are sessions: inside
one, edits emit ``phase="changing"`` events and push nothing; ``finish()`` pushes
one undo step, ``cancel()`` reinstalls the snapshot taken at the start.

See ``docs/model.md``.
"""

from __future__ import annotations

import itertools
import math
import time as _time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from recipe_editor.core import limits
from recipe_editor.core import recipe as _engine
from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe, Target
from recipe_editor.core.sampling import SampleCache
from recipe_editor.core.shot import Avar, BakedAvar, Shot
from recipe_editor.core.ts import Interp, Knot, Spline, evaluate_many
from recipe_editor.model.events import (
    CurvesChanged,
    DirtyChanged,
    DocumentEvents,
    DocumentReplaced,
    FrameChanged,
    Phase,
    StructureChanged,
)

if TYPE_CHECKING:
    from recipe_editor.core.rig import Rig

#: Knots never come closer than this (frames): a drag or move is clamped to it.
MIN_KNOT_GAP = 1e-3

_TARGET_FIELDS = frozenset({"avar", "scale", "offset", "shift", "fit"})
_INGREDIENT_FIELDS = frozenset({"name", "source", "targets", "filter"})
_KEEP: Any = object()


@dataclass(frozen=True, slots=True)
class _State:
    shot: Shot
    recipe: Recipe
    #: ``(avar, knot index)`` of the knots whose tangents are broken on purpose: the
    #: editor's state, undoable with the rest, never saved (see ``docs/editor.md``).
    broken: frozenset[tuple[str, int]] = frozenset()

    def same(self, other: _State) -> bool:
        """The same shot, recipe and broken tangents."""
        return (self.broken == other.broken and self.shot == other.shot
                and self.recipe == other.recipe)


@dataclass(frozen=True, slots=True)
class _Step:
    label: str
    before: _State
    after: _State
    structural: bool


@dataclass(frozen=True, slots=True)
class _Entry:
    """Applied splines per target, all computed from ``source_curve``.

    Keyed in the cache by ``(source,)`` for unfiltered ingredients and by
    ``(source, filter, targets)`` for filtered ones.
    """

    source_curve: Avar
    results: Mapping[Target, Spline]
    #: The curve every result is an exact transform of (``scale * base(t - shift) + offset``):
    #: the source or its filtered refit; None when the results are not such transforms.
    base: Spline | None = None


@dataclass(slots=True)
class _Evaluation:
    """Everything derived from one state; replaced as a whole, never mutated once installed."""

    state: _State
    cache: dict[tuple, _Entry]
    applied: dict[str, Spline]
    timing: tuple[float, float, float, bool]
    recomputed: tuple[str, ...] = ()
    applied_shot: Shot | None = None
    names: tuple[str, ...] = field(default=())
    #: Target avar -> ``(base, scale, offset, shift)``: its applied spline is
    #: ``scale * base(t - shift) + offset`` exactly (see ``Document.sample``).
    bases: dict[str, tuple[Spline, float, float, float]] = field(default_factory=dict)


def _timing(shot: Shot) -> tuple[float, float, float, bool]:
    # Applying an ingredient reads the shot only for its frame range, rate and looping.
    return (shot.fps, shot.start, shot.end, shot.loop)


def _same_curve(a: Avar | None, b: Avar | None) -> bool:
    return a is b or (a is not None and b is not None and type(a) is type(b) and a == b)


#: The format's range of each number a knot holds (``core.limits``).
_KNOT_RANGES = (("time", limits.TIME), ("value", limits.VALUE),
                ("pre_tan_width", limits.TANGENT_WIDTH), ("pre_tan_slope", limits.VALUE),
                ("post_tan_width", limits.TANGENT_WIDTH), ("post_tan_slope", limits.VALUE))


def _check_knot(knot: Knot) -> None:
    if not isinstance(knot, Knot):
        raise ValueError(f"expected a Knot, got {type(knot).__name__}")
    for name, allowed in _KNOT_RANGES:
        allowed.check(f"knot {name}", getattr(knot, name))
    if knot.pre_value is not None:
        limits.VALUE.check("knot pre_value", knot.pre_value)
    if not isinstance(knot.next_interp, Interp):
        raise ValueError(f"knot interpolation must be an Interp (got {knot.next_interp!r})")


def _check_filter(flt: Filter | None) -> None:
    if flt is None:
        return
    if not isinstance(flt, Filter):
        raise ValueError(f"expected a Filter or None, got {type(flt).__name__}")
    if flt.type not in ("highpass", "lowpass"):
        raise ValueError(f"filter type must be 'highpass' or 'lowpass' (got {flt.type!r})")
    limits.CUTOFF_PERIOD.check("filter cutoff_period", flt.cutoff_period)
    if flt.order is not None:
        limits.FILTER_ORDER.check("filter order", flt.order)


def _check_target(tgt: Target) -> None:
    if not isinstance(tgt, Target):
        raise ValueError(f"expected a Target, got {type(tgt).__name__}")
    if not limits.valid_avar_name(tgt.avar):
        raise ValueError(f"target avar {tgt.avar!r}: {limits.AVAR_NAME_RULE}")
    for name, allowed in (("scale", limits.SCALE), ("offset", limits.OFFSET),
                          ("shift", limits.SHIFT)):
        allowed.check(f"target {name}", getattr(tgt, name))
    if tgt.fit is not None:
        limits.FIT_R2.check("target fit r2", tgt.fit.r2)
        limits.FIT_RMS.check("target fit rms", tgt.fit.rms)


def _record_base(bases: dict[str, tuple[Spline, float, float, float]], t: Target,
                 base: Spline, upstream: tuple[Spline, float, float, float] | None) -> None:
    """Note that target ``t`` is ``scale * base(time - shift) + offset``; an unfiltered
    target of a target composes the two transforms onto the upstream base."""
    s, o, d = float(t.scale), float(t.offset), float(t.shift)
    if upstream is not None:
        b, s2, o2, d2 = upstream
        bases[t.avar] = (b, s * s2, s * o2 + o, d + d2)
    else:
        bases[t.avar] = (base, s, o, d)


def _clamp_time(knots: Sequence[Knot], i: int, t: float) -> float:
    lo = knots[i - 1].time + MIN_KNOT_GAP if i > 0 else -math.inf
    hi = knots[i + 1].time - MIN_KNOT_GAP if i + 1 < len(knots) else math.inf
    if lo > hi:
        # Neighbours already closer than the gap (loaded data): the knot keeps its time.
        return knots[i].time
    return min(max(t, lo), hi)


def _flat_knot(knots: Sequence[Knot], i: int) -> Knot:
    """Knot ``i`` with flat tangents, widths a third of the neighbouring segments."""
    k = knots[i]
    prev_seg = k.time - knots[i - 1].time if i > 0 else None
    next_seg = knots[i + 1].time - k.time if i + 1 < len(knots) else None
    pre = prev_seg if prev_seg is not None else next_seg
    post = next_seg if next_seg is not None else prev_seg
    pre_w = pre / 3.0 if pre is not None else 1.0
    post_w = post / 3.0 if post is not None else 1.0
    return k.with_(pre_tan_width=pre_w, pre_tan_slope=0.0, post_tan_width=post_w,
                   post_tan_slope=0.0)


class _Session:
    """Shared machinery of drags and spins: a snapshot and an open/closed flag."""

    def __init__(self, doc: Document, label: str) -> None:
        self._doc = doc
        self.label = label
        self._snapshot = doc._eval
        self._recomputed: list[str] = []
        self._structural = False
        self._active = True

    @property
    def active(self) -> bool:
        """True until ``finish()`` or ``cancel()``."""
        return self._active

    def _require_active(self) -> None:
        if not self._active:
            raise RuntimeError(f"the {self.label!r} session has already ended")

    def finish(self) -> None:
        """End the session, pushing one undo step if anything changed."""
        self._require_active()
        self._active = False
        self._doc._end_session(self, commit=True)

    def cancel(self) -> None:
        """End the session, restoring the document exactly as it was at the start."""
        self._require_active()
        self._active = False
        self._doc._end_session(self, commit=False)


class KnotDrag(_Session):
    """Dragging one source knot: ``propose`` many times, then ``finish`` or ``cancel``."""

    def __init__(self, doc: Document, avar: str, index: int) -> None:
        spline = doc._editable_spline(avar)
        doc._check_index(spline, avar, index)
        super().__init__(doc, f"Move {avar} knot")
        self.avar = avar
        self.index = index
        self._spline = spline

    @property
    def start_knot(self) -> Knot:
        """The knot as it was when the drag began."""
        return self._spline.knots[self.index]

    def propose(self, time: float, value: float) -> Knot:
        """Move the knot to ``(time, value)`` from the snapshot (clamped between its
        neighbours); re-evaluates and emits one ``"changing"`` event; returns the knot placed."""
        self._require_active()
        t0 = _time.perf_counter()
        knots = self._spline.knots
        knot = _moved_knot(knots, self.index, time, value)
        new_knots = (*knots[:self.index], knot, *knots[self.index + 1:])
        shot = self._snapshot.state.shot.with_avar(self.avar, self._spline.with_knots(new_knots))
        snap = self._snapshot.state
        self._doc._session_apply(self, _State(shot, snap.recipe, snap.broken), False, t0)
        return knot


class Spin(_Session):
    """A run of edits (a spinner held down, a slider dragged) merged into one undo step."""


def _moved_knot(knots: Sequence[Knot], i: int, time: float, value: float) -> Knot:
    # A drag past what a shot file holds stops at the format's limit, like at a neighbour.
    t = _clamp_time(knots, i, limits.TIME.clamp(limits.finite("knot time", time)))
    v = limits.VALUE.clamp(limits.finite("knot value", value))
    k = knots[i]
    # A dual-valued knot moves as a whole: its jump is kept.
    pre = None if k.pre_value is None else k.pre_value + (v - k.value)
    return k.with_(time=t, value=v, pre_value=pre)


def _carried_marks(state: _State, shot: Shot) -> frozenset[tuple[str, int]]:
    """``state``'s broken-tangent marks on the knots of ``shot``: a curve with as many knots
    as before keeps them by index (moves, scales and tangent edits keep the knots' order);
    one that gained or lost knots keeps them on the knots still at the same times; a curve
    that is gone, or no longer a spline, loses them."""
    if not state.broken or shot is state.shot:
        return state.broken
    by_avar: dict[str, list[int]] = {}
    for avar, i in state.broken:
        by_avar.setdefault(avar, []).append(i)
    out: set[tuple[str, int]] = set()
    for avar, indices in by_avar.items():
        old, new = state.shot.avars.get(avar), shot.avars.get(avar)
        if new is old:
            out.update((avar, i) for i in indices)
        elif not (isinstance(old, Spline) and isinstance(new, Spline)):
            continue
        elif new.knot_count == old.knot_count:
            out.update((avar, i) for i in indices)
        else:
            times = np.asarray(new.times)
            for i in indices:
                t = float(old.times[i])
                j = int(np.searchsorted(times, t))
                if j < times.size and times[j] == t:
                    out.add((avar, j))
    return frozenset(out)


#: Display grids of at least this many samples are patched after a knot edit (below it a
#: full evaluation costs no more than the patch).
DISPLAY_PATCH_MIN = 64


class Document:
    """A shot, a recipe and a rig, with every recipe target kept applied.

    Read it through properties and ``curve``/``curves``/``sample``; change it only
    through the edit methods, each one undoable and announcing itself on ``events``.
    """

    def __init__(
        self,
        shot: Shot,
        recipe: Recipe | None,
        rig: Rig | None = None,
        *,
        shot_path: str | None = None,
        recipe_path: str | None = None,
    ) -> None:
        self.events = DocumentEvents()
        # The engine's reusable work (filtered sources, baked fits, source samples): the
        # document is its one owner, next to its own cache of applied targets (``_Evaluation``).
        self._engine_cache = _engine.ApplyCache()
        # Display samples of the shot's own curves, patched beside a dragged knot.
        self._display_samples = SampleCache(
            size=32, full=lambda spline, t: evaluate_many([spline], t)[0])
        self.rig = rig
        self.shot_path = shot_path
        self.recipe_path = recipe_path
        if recipe is None:
            recipe = Recipe(name="untitled", character=shot.character)
        t0 = _time.perf_counter()
        state = _State(shot, recipe)
        self._validate(state)
        self._eval = self._evaluate(state, None)
        self._frame = float(shot.start)
        self._undo: list[_Step] = []
        self._pos = 0
        self._saved_pos: int | None = 0
        self._session: KnotDrag | Spin | None = None
        self.last_eval_ms = (_time.perf_counter() - t0) * 1e3

    # ------------------------------------------------------------------ reading

    @property
    def shot(self) -> Shot:
        """The shot as edited (targets hold whatever the file had; see ``applied_shot``)."""
        return self._eval.state.shot

    @property
    def recipe(self) -> Recipe:
        return self._eval.state.recipe

    @property
    def frame(self) -> float:
        return self._frame

    @property
    def dirty(self) -> bool:
        """True when the document differs from what was last saved or opened."""
        return self._pos != self._saved_pos

    @property
    def can_undo(self) -> bool:
        return self._pos > 0 and self._session is None

    @property
    def can_redo(self) -> bool:
        return self._pos < len(self._undo) and self._session is None

    @property
    def undo_text(self) -> str:
        """Label of the step ``undo()`` would revert ("" if none)."""
        return self._undo[self._pos - 1].label if self._pos > 0 else ""

    @property
    def redo_text(self) -> str:
        """Label of the step ``redo()`` would reapply ("" if none)."""
        return self._undo[self._pos].label if self._pos < len(self._undo) else ""

    @property
    def session(self) -> KnotDrag | Spin | None:
        """The drag or spin in progress, if any."""
        return self._session

    def curve(self, avar: str) -> Avar:
        """The avar's current curve: a target's applied spline, else the shot's avar."""
        applied = self._eval.applied.get(avar)
        if applied is not None:
            return applied
        try:
            return self._eval.state.shot.avars[avar]
        except KeyError:
            raise KeyError(f"no avar {avar!r} in the shot or the recipe") from None

    def curves(self) -> dict[str, Avar]:
        """Every avar's current curve: the shot's order, then targets new to the shot."""
        return dict(self.applied_shot().avars)

    def avar_names(self) -> tuple[str, ...]:
        """Every avar name, in the order of ``curves()``."""
        return self._eval.names

    def source_avars(self) -> list[str]:
        """The distinct ingredient sources, in ingredient order."""
        return list(dict.fromkeys(ing.source for ing in self.recipe.ingredients))

    def target_avars(self) -> list[str]:
        """Every target avar, in ingredient then target order."""
        return self.recipe.target_avars

    def is_editable(self, avar: str) -> bool:
        """True for a keyframed shot avar that no ingredient drives (its knots can be edited)."""
        return (isinstance(self.shot.avars.get(avar), Spline)
                and avar not in self._eval.applied)

    def tangents_broken(self, avar: str, i: int) -> bool:
        """True when knot ``i`` of ``avar`` has its tangents broken on purpose (each side
        then moves alone, even while the two slopes are equal)."""
        return (avar, i) in self._eval.state.broken

    def broken_tangents(self) -> frozenset[tuple[str, int]]:
        """Every ``(avar, knot index)`` whose tangents are broken on purpose."""
        return self._eval.state.broken

    def sample(self, avars: Sequence[str], times: np.ndarray | Sequence[float]) -> np.ndarray:
        """Current values of ``avars`` at ``times``: shape ``(len(avars), len(times))``."""
        t = np.asarray(times, dtype=float).reshape(-1)
        return self._sample_curves(avars, [self.curve(a) for a in avars], t)

    def display_sample(self, avars: Sequence[str],
                       times: np.ndarray | Sequence[float]) -> np.ndarray:
        """``sample(avars, times)`` for drawing: equal within ~1e-12 relative, much cheaper
        right after an edit.

        A target is read as ``scale * base(t - shift) + offset`` of the one curve its
        ingredient transforms (the source or its filtered refit): an edit makes a new spline
        for every target, but only the base's evaluation tables get built, once.  Any other
        curve sampled on the same grid (at least ``DISPLAY_PATCH_MIN`` times) as last time is
        evaluated again only beside the knots that changed (``core.sampling``).
        """
        t = np.asarray(times, dtype=float).reshape(-1)
        bases = self._eval.bases
        by_base: dict[int, list[int]] = {}
        for i, a in enumerate(avars):
            mapping = bases.get(a)
            if mapping is not None:
                by_base.setdefault(id(mapping[0]), []).append(i)
        out = np.empty((len(avars), t.size))
        for group in by_base.values():
            maps = [bases[avars[i]] for i in group]
            # Targets with the same shift (mirrored fins) read the same base samples.
            shifts, where = np.unique(np.array([m[3] for m in maps]), return_inverse=True)
            grid = (t[None, :] - shifts[:, None]).reshape(-1)
            values = evaluate_many([maps[0][0]], grid).reshape(shifts.size, t.size)
            scale = np.array([m[1] for m in maps])[:, None]
            offset = np.array([m[2] for m in maps])[:, None]
            out[group] = values[where.reshape(-1)] * scale + offset
        rest = [i for i, a in enumerate(avars) if a not in bases]
        if t.size < DISPLAY_PATCH_MIN:
            if rest:
                out[rest] = self._sample_curves([avars[i] for i in rest],
                                                [self.curve(avars[i]) for i in rest], t)
            return out
        # A curve being dragged is a new spline per mouse move, one knot apart from the
        # last: only the samples beside that knot are evaluated again.
        grid = (t.size, float(t[0]), float(t[-1]))
        others = []
        for i in rest:
            curve = self.curve(avars[i])
            if isinstance(curve, Spline) and curve.knot_count:
                out[i] = self._display_samples.sample((avars[i], *grid), curve, t)
            else:
                others.append(i)
        if others:
            out[others] = self._sample_curves([avars[i] for i in others],
                                              [self.curve(avars[i]) for i in others], t)
        return out

    @staticmethod
    def _sample_curves(avars: Sequence[str], curves: Sequence[Avar], t: np.ndarray) -> np.ndarray:
        out = np.empty((len(avars), t.size))
        splines = {i: c for i, c in enumerate(curves) if isinstance(c, Spline)}
        if splines:
            out[list(splines)] = evaluate_many(list(splines.values()), t)
        for i, c in enumerate(curves):
            if not isinstance(c, Spline):
                out[i] = c.eval(t)
        return out

    def applied_shot(self) -> Shot:
        """The shot with every target avar authored as its applied spline (for export)."""
        ev = self._eval
        if ev.applied_shot is None:
            shot = ev.state.shot
            avars = {name: ev.applied.get(name, avar) for name, avar in shot.avars.items()}
            for name, spline in ev.applied.items():
                avars.setdefault(name, spline)
            ev.applied_shot = replace(shot, avars=avars)
        return ev.applied_shot

    # ------------------------------------------------------------- knot edits

    def move_knot(self, avar: str, i: int, time: float, value: float) -> Knot:
        """Move source knot ``i`` (time clamped between its neighbours); returns the knot placed."""
        spline = self._editable_spline(avar)
        self._check_index(spline, avar, i)
        knot = _moved_knot(spline.knots, i, time, value)
        self._set_spline(f"Move {avar} knot", avar, spline, i, knot)
        return knot

    def set_knot(self, avar: str, i: int, knot: Knot) -> Knot:
        """Replace source knot ``i`` (tangents, interpolation, values; time clamped)."""
        spline = self._editable_spline(avar)
        self._check_index(spline, avar, i)
        _check_knot(knot)
        knot = knot.with_(time=_clamp_time(spline.knots, i, knot.time))
        self._set_spline(f"Edit {avar} knot", avar, spline, i, knot)
        return knot

    def add_knot(self, avar: str, time: float, value: float | None = None) -> int:
        """Insert a knot at ``time`` (on the curve when ``value`` is None); returns its index."""
        spline = self._editable_spline(avar)
        t = limits.TIME.check("knot time", time)
        times = [k.time for k in spline.knots]
        i = int(np.searchsorted(times, t))
        near = [j for j in (i - 1, i) if 0 <= j < len(times) and abs(times[j] - t) < MIN_KNOT_GAP]
        if near:
            raise ValueError(f"{avar} already has a knot at frame {times[near[0]]:g}")
        v = float(spline.eval(t)) if value is None else limits.VALUE.check("knot value", value)
        interp = spline.knots[i - 1].next_interp if i > 0 else (
            spline.knots[0].next_interp if spline.knots else Interp.CURVE)
        knots = [*spline.knots[:i], Knot(time=t, value=v, next_interp=interp), *spline.knots[i:]]
        knots[i] = self._new_knot_tangents(knots, i)
        self._commit(f"Add {avar} knot", self.shot.with_avar(avar, spline.with_knots(knots)),
                     self.recipe, structural=False)
        return i

    def set_knots(self, avar: str, knots: Sequence[Knot], label: str | None = None) -> None:
        """Replace every knot of source ``avar`` (many keys moved, scaled, pasted or
        deleted at once): one undo step named ``label``.  Times must increase."""
        spline = self._editable_spline(avar)
        knots = tuple(knots)
        for k in knots:
            _check_knot(k)
        for a, b in itertools.pairwise(knots):
            if not b.time > a.time:
                raise ValueError(f"{avar}: knot times must increase ({a.time:g} then {b.time:g})")
        self._commit(label or f"Edit {avar} knots", self.shot.with_avar(
            avar, spline.with_knots(knots)), self.recipe, structural=False)

    def set_tangents_broken(self, keys: Iterable[tuple[str, int]], broken: bool,
                            label: str | None = None) -> None:
        """Break (``broken``) or unify the tangents of source knots ``keys``, one undo step
        (or part of the open spin).  Only the mark changes: the slopes stay as they are
        (unifying them is a knot edit).  The mark is the editor's: it is not saved."""
        keys = [(str(a), i) for a, i in keys]
        for avar, i in keys:
            self._check_index(self._editable_spline(avar), avar, i)
        marks = self._eval.state.broken
        new = marks | frozenset(keys) if broken else marks - frozenset(keys)
        n = len(keys)
        what = f"{n} key{'' if n == 1 else 's'}"
        self._commit(label or f"{'Break' if broken else 'Unify'} tangents of {what}",
                     self.shot, self.recipe, structural=False, broken=new)

    def delete_knot(self, avar: str, i: int) -> None:
        """Remove source knot ``i``."""
        spline = self._editable_spline(avar)
        self._check_index(spline, avar, i)
        knots = spline.knots[:i] + spline.knots[i + 1 :]
        self._commit(f"Delete {avar} knot", self.shot.with_avar(avar, spline.with_knots(knots)),
                     self.recipe, structural=False)

    # ----------------------------------------------------------- recipe edits

    def set_target(self, ing: int | str, tgt: int | str, **fields: Any) -> None:
        """Change a target's ``scale``, ``offset``, ``shift``, ``avar`` or ``fit``."""
        i = self._ing_index(ing)
        ingredient = self.recipe.ingredients[i]
        j = self._tgt_index(ingredient, tgt)
        unknown = set(fields) - _TARGET_FIELDS
        if unknown:
            raise ValueError(f"a target has no field(s) {sorted(unknown)}; "
                             f"expected some of {sorted(_TARGET_FIELDS)}")
        old = ingredient.targets[j]
        new = old.with_(**fields)
        _check_target(new)
        targets = (*ingredient.targets[:j], new, *ingredient.targets[j + 1:])
        what = ", ".join(sorted(fields)) or "target"
        self._commit(f"Set {old.avar} {what}", self.shot,
                     self._with_ingredient(i, ingredient.with_(targets=targets)),
                     structural=new.avar != old.avar)

    def add_target(self, ing: int | str, target: Target) -> None:
        """Append ``target`` to an ingredient."""
        i = self._ing_index(ing)
        _check_target(target)
        ingredient = self.recipe.ingredients[i]
        self._commit(f"Add target {target.avar}", self.shot,
                     self._with_ingredient(i, ingredient.with_(
                         targets=(*ingredient.targets, target))), structural=True)

    def remove_target(self, ing: int | str, tgt: int | str) -> None:
        """Remove a target; its avar reverts to the shot's own curve (if it has one)."""
        i = self._ing_index(ing)
        ingredient = self.recipe.ingredients[i]
        j = self._tgt_index(ingredient, tgt)
        avar = ingredient.targets[j].avar
        targets = ingredient.targets[:j] + ingredient.targets[j + 1 :]
        self._commit(f"Remove target {avar}", self.shot,
                     self._with_ingredient(i, ingredient.with_(targets=targets)),
                     structural=True)

    def add_ingredient(self, ingredient: Ingredient) -> int:
        """Append ``ingredient``; returns its index."""
        self._check_ingredient(ingredient)
        if any(x.name == ingredient.name for x in self.recipe.ingredients):
            raise ValueError(f"the recipe already has an ingredient named {ingredient.name!r}")
        recipe = self.recipe.with_(ingredients=(*self.recipe.ingredients, ingredient))
        self._commit(f"Add ingredient {ingredient.name}", self.shot, recipe, structural=True)
        return len(recipe.ingredients) - 1

    def remove_ingredient(self, ing: int | str) -> None:
        """Remove an ingredient; its targets revert to the shot's own curves."""
        i = self._ing_index(ing)
        ings = self.recipe.ingredients
        self._commit(f"Remove ingredient {ings[i].name}", self.shot,
                     self.recipe.with_(ingredients=ings[:i] + ings[i + 1 :]), structural=True)

    def set_ingredient(self, ing: int | str, **fields: Any) -> None:
        """Change an ingredient's ``name``, ``source``, ``filter`` or ``targets``."""
        i = self._ing_index(ing)
        unknown = set(fields) - _INGREDIENT_FIELDS
        if unknown:
            raise ValueError(f"an ingredient has no field(s) {sorted(unknown)}; "
                             f"expected some of {sorted(_INGREDIENT_FIELDS)}")
        old = self.recipe.ingredients[i]
        new = old.with_(**fields)
        self._check_ingredient(new)
        if new.name != old.name and any(
                x.name == new.name for k, x in enumerate(self.recipe.ingredients) if k != i):
            raise ValueError(f"the recipe already has an ingredient named {new.name!r}")
        structural = new.name != old.name or new.source != old.source or (
            [t.avar for t in new.targets] != [t.avar for t in old.targets])
        what = ", ".join(sorted(fields)) or "ingredient"
        self._commit(f"Set {old.name} {what}", self.shot, self._with_ingredient(i, new),
                     structural=structural)

    def set_filter(self, ing: int | str, filter_or_none: Filter | None) -> None:
        """Set (or with ``None`` remove) an ingredient's filter."""
        i = self._ing_index(ing)
        _check_filter(filter_or_none)
        old = self.recipe.ingredients[i]
        self._commit(f"Set {old.name} filter", self.shot,
                     self._with_ingredient(i, old.with_(filter=filter_or_none)),
                     structural=False)

    def set_recipe(self, recipe: Recipe, label: str) -> None:
        """Replace the whole recipe as one undo step (e.g. an extracted one)."""
        if not isinstance(recipe, Recipe):
            raise ValueError(f"expected a Recipe, got {type(recipe).__name__}")
        for ingredient in recipe.ingredients:
            self._check_ingredient(ingredient)
        self._commit(label, self.shot, recipe, structural=True)

    # --------------------------------------------------------- undo and redo

    def undo(self) -> None:
        """Revert the last step (nothing to undo: no effect)."""
        self._require_no_session("undo")
        if self._pos == 0:
            return
        t0 = _time.perf_counter()
        step = self._undo[self._pos - 1]
        self._install(step.before, t0, step.structural, move_to=self._pos - 1)

    def redo(self) -> None:
        """Reapply the last undone step (nothing to redo: no effect)."""
        self._require_no_session("redo")
        if self._pos >= len(self._undo):
            return
        t0 = _time.perf_counter()
        step = self._undo[self._pos]
        self._install(step.after, t0, step.structural, move_to=self._pos + 1)

    # -------------------------------------------------------- not undoable

    def set_frame(self, frame: float) -> None:
        """Move the current frame; emits :class:`FrameChanged` if it changed."""
        f = limits.finite("frame", frame)
        if f != self._frame:
            self._frame = f
            self.events.emit(FrameChanged(f))

    def mark_saved(self, *, shot_path: str | None = None, recipe_path: str | None = None) -> None:
        """Record that the current state is saved (optionally under new paths)."""
        self._require_no_session("save")
        if shot_path is not None:
            self.shot_path = shot_path
        if recipe_path is not None:
            self.recipe_path = recipe_path
        was = self.dirty
        self._saved_pos = self._pos
        if was:
            self.events.emit(DirtyChanged(False))

    def replace(
        self,
        *,
        shot: Shot | None = None,
        recipe: Recipe | None = None,
        rig: Rig | None = _KEEP,
        shot_path: str | None = _KEEP,
        recipe_path: str | None = _KEEP,
    ) -> None:
        """A file was opened: new shot and/or recipe; clears undo, clean; emits
        :class:`DocumentReplaced`."""
        t0 = _time.perf_counter()
        state = _State(shot if shot is not None else self.shot,
                       recipe if recipe is not None else self.recipe)
        self._validate(state)
        # Nothing of the old file's evaluation is worth keeping.
        self._engine_cache.clear()
        ev = self._evaluate(state, None)
        if self._session is not None:
            self._session._active = False
            self._session = None
        was = self.dirty
        self._eval = ev
        if rig is not _KEEP:
            self.rig = rig
        if shot_path is not _KEEP:
            self.shot_path = shot_path
        if recipe_path is not _KEEP:
            self.recipe_path = recipe_path
        if not state.shot.start <= self._frame <= state.shot.end:
            self._frame = float(state.shot.start)
        self._undo.clear()
        self._pos = 0
        self._saved_pos = 0
        self.last_eval_ms = (_time.perf_counter() - t0) * 1e3
        self.events.emit(DocumentReplaced(ev.names, ev.recomputed, self.last_eval_ms))
        if was:
            self.events.emit(DirtyChanged(False))

    # ------------------------------------------------------------- sessions

    def begin_knot_drag(self, avar: str, i: int) -> KnotDrag:
        """Start dragging source knot ``i`` of ``avar``; snapshots the document."""
        self._require_no_session("start a knot drag")
        drag = KnotDrag(self, avar, i)
        self._session = drag
        return drag

    def begin_spin(self, label: str) -> Spin:
        """Start merging edits into one undo step named ``label``."""
        self._require_no_session("start a spin")
        spin = Spin(self, label)
        self._session = spin
        return spin

    def _session_apply(self, session: _Session, state: _State, structural: bool,
                       t0: float) -> None:
        self._validate(state)
        ev = self._evaluate(state, self._eval)
        session._recomputed.extend(ev.recomputed)
        session._structural = session._structural or structural
        self._emit_change(ev, t0, structural, "changing")

    def _end_session(self, session: _Session, *, commit: bool) -> None:
        t0 = _time.perf_counter()
        self._session = None
        snap = session._snapshot
        structural = session._structural
        ingredients = tuple(dict.fromkeys(session._recomputed))
        if not commit:
            changed = self._changed_avars(self._eval, snap)
            self._eval = snap
            self._finish_event(structural, changed, ingredients, t0)
            return
        now = self._eval.state
        was = self.dirty
        if not now.same(snap.state):
            self._push(_Step(session.label, snap.state, now, session._structural))
        self._finish_event(structural, self._changed_avars(snap, self._eval), ingredients, t0)
        self._emit_dirty_if_flipped(was)

    def _finish_event(self, structural: bool, avars: tuple[str, ...],
                      ingredients: tuple[str, ...], t0: float) -> None:
        self.last_eval_ms = (_time.perf_counter() - t0) * 1e3
        self._emit_curve_event(structural, avars, ingredients, "changed")

    # ------------------------------------------------------------- internals

    def _require_no_session(self, what: str) -> None:
        if self._session is not None:
            raise RuntimeError(f"cannot {what} while {self._session.label!r} is in progress: "
                               "finish or cancel it first")

    def _editable_spline(self, avar: str) -> Spline:
        if avar in self._eval.applied:
            ing = next(x.name for x in self.recipe.ingredients
                       if any(t.avar == avar for t in x.targets))
            raise ValueError(f"{avar} is a target of ingredient {ing!r}: edit its source or "
                             "the recipe instead")
        curve = self.shot.avars.get(avar)
        if curve is None:
            raise ValueError(f"no avar {avar!r} in the shot")
        if isinstance(curve, BakedAvar):
            raise ValueError(f"{avar} is baked (time samples), it has no knots to edit")
        return curve

    @staticmethod
    def _check_index(spline: Spline, avar: str, i: int) -> None:
        if not isinstance(i, int | np.integer) or not 0 <= i < len(spline.knots):
            raise ValueError(f"{avar} has no knot {i!r} (it has {len(spline.knots)})")

    def _new_knot_tangents(self, knots: list[Knot], i: int) -> Knot:
        try:
            from recipe_editor.core.ts import auto_tangents
        except ImportError:
            return _flat_knot(knots, i)
        return auto_tangents(knots, i)

    def _set_spline(self, label: str, avar: str, spline: Spline, i: int, knot: Knot) -> None:
        knots = (*spline.knots[:i], knot, *spline.knots[i + 1:])
        self._commit(label, self.shot.with_avar(avar, spline.with_knots(knots)), self.recipe,
                     structural=False)

    def _ing_index(self, ing: int | str) -> int:
        ings = self.recipe.ingredients
        if isinstance(ing, str):
            for k, x in enumerate(ings):
                if x.name == ing:
                    return k
            raise ValueError(f"no ingredient named {ing!r}")
        if isinstance(ing, int | np.integer) and 0 <= ing < len(ings):
            return int(ing)
        raise ValueError(f"no ingredient {ing!r} (the recipe has {len(ings)})")

    @staticmethod
    def _tgt_index(ingredient: Ingredient, tgt: int | str) -> int:
        targets = ingredient.targets
        if isinstance(tgt, str):
            for k, t in enumerate(targets):
                if t.avar == tgt:
                    return k
            raise ValueError(f"ingredient {ingredient.name!r} has no target {tgt!r}")
        if isinstance(tgt, int | np.integer) and 0 <= tgt < len(targets):
            return int(tgt)
        raise ValueError(f"ingredient {ingredient.name!r} has no target {tgt!r} "
                         f"(it has {len(targets)})")

    @staticmethod
    def _check_ingredient(ingredient: Ingredient) -> None:
        if not isinstance(ingredient, Ingredient):
            raise ValueError(f"expected an Ingredient, got {type(ingredient).__name__}")
        if not isinstance(ingredient.name, str) or not ingredient.name:
            raise ValueError("an ingredient's name must be a non-empty string")
        if not limits.valid_avar_name(ingredient.source):
            raise ValueError(f"ingredient source {ingredient.source!r}: {limits.AVAR_NAME_RULE}")
        _check_filter(ingredient.filter)
        for t in ingredient.targets:
            _check_target(t)

    def _with_ingredient(self, i: int, ingredient: Ingredient) -> Recipe:
        ings = self.recipe.ingredients
        return self.recipe.with_(ingredients=(*ings[:i], ingredient, *ings[i + 1 :]))

    def _validate(self, state: _State) -> None:
        """Raise ``RecipeError`` unless the recipe can be applied to the shot."""
        problems = _engine.check_recipe(state.recipe)
        if problems:
            raise _engine.RecipeError("; ".join(f"{path}: {msg}" for path, msg in problems))
        targets = set(state.recipe.target_avars)
        for k, ing in enumerate(state.recipe.ingredients):
            if ing.source not in state.shot.avars and ing.source not in targets:
                raise _engine.RecipeError(
                    f"ingredients[{k}].source: ingredient {ing.name!r} reads {ing.source!r}, "
                    "which is neither in the shot nor a target of another ingredient")

    def _evaluate(self, state: _State, previous: _Evaluation | None) -> _Evaluation:
        """Apply the recipe, reusing every target result whose inputs did not change.

        Unfiltered targets are cached one by one (each is an exact knot-for-knot transform
        of the source, independent of the others).  A filtered ingredient is cached as a
        whole, together with its filter group (``engine.filter_group``): their shared filtered
        source depends on every one of their targets' shifts.  What the engine can reuse below
        that (a filtered source, the samples beside a dragged knot) is in ``_engine_cache``.
        """
        shot, recipe = state.shot, state.recipe
        timing = _timing(shot)
        old_cache = previous.cache if previous is not None and previous.timing == timing else {}
        cache: dict[tuple, _Entry] = {}
        applied: dict[str, Spline] = {}
        bases: dict[str, tuple[Spline, float, float, float]] = {}
        recomputed: list[str] = []
        fresh_keys: set[tuple] = set()
        ingredients = recipe.ingredients
        groups = _engine.filter_groups(recipe)
        engine_cache = self._engine_cache
        for idx in _engine.dependency_order(recipe):
            ing = ingredients[idx]
            source: Avar | None = applied.get(ing.source)
            if source is None:
                source = shot.avars[ing.source]
            # Filtered ingredients on one source with one filter share a filtered source (the
            # engine's filter group): they are cached, and applied, as one.
            group = ing if ing.filter is None else _engine.group_ingredient(recipe, idx,
                                                                           groups[idx])
            key: tuple = (ing.source,) if ing.filter is None else (
                ing.source, ing.filter, group.targets)
            entry = cache.get(key) or old_cache.get(key)
            base: Spline | None = None
            results: dict[Target, Spline] = {}
            if entry is not None and _same_curve(entry.source_curve, source):
                known = entry.results
                results = {t: known[t] for t in group.targets if t in known}
                base = entry.base
            missing = tuple(t for t in group.targets if t not in results)
            if missing or key in fresh_keys:
                recomputed.append(ing.name)
            if missing:
                sub = group if ing.filter is not None else ing.with_(targets=missing)
                fresh = _engine.apply_ingredient(sub, source, shot, engine_cache)
                for t in sub.targets:
                    results[t] = fresh[t.avar]
                fresh_keys.add(key)
                # apply_ingredient just filtered (or fitted) this very source: a cache hit.
                base = _engine.filtered_source(sub, source, shot, engine_cache)
            if base is not None and not base.knot_count:
                base = None  # an empty source: every target is a constant, not a transform
            for t in ing.targets:
                applied[t.avar] = results[t]
                if base is not None:
                    _record_base(bases, t, base, bases.get(ing.source) if
                                 ing.filter is None else None)
                else:
                    bases.pop(t.avar, None)
            if ing.filter is None and key in cache:
                results = {**cache[key].results, **results}
            cache[key] = _Entry(source, results, base)
        names = tuple(shot.avars) + tuple(a for a in applied if a not in shot.avars)
        return _Evaluation(state, cache, applied, timing, tuple(recomputed), None, names, bases)

    @staticmethod
    def _changed_avars(a: _Evaluation, b: _Evaluation) -> tuple[str, ...]:
        """Names (in ``b``'s order, then ``a``'s extra ones) whose curve differs."""
        sa, sb = a.state.shot.avars, b.state.shot.avars
        aa, ab = a.applied, b.applied
        out = []
        for name in dict.fromkeys(b.names + a.names):
            ca: Avar | None = aa.get(name)
            if ca is None:
                ca = sa.get(name)
            cb: Avar | None = ab.get(name)
            if cb is None:
                cb = sb.get(name)
            if ca is not cb:
                out.append(name)
        return tuple(out)

    def _commit(self, label: str, shot: Shot, recipe: Recipe, *, structural: bool,
                broken: frozenset[tuple[str, int]] | None = None) -> None:
        """Install ``(shot, recipe)`` as one undo step (or as part of the open spin); the
        broken-tangent marks follow their knots (:func:`_carried_marks`) unless given."""
        t0 = _time.perf_counter()
        if isinstance(self._session, KnotDrag):
            self._require_no_session("edit")
        current = self._eval.state
        state = _State(shot, recipe, _carried_marks(current, shot) if broken is None
                       else broken)
        if state.same(current):
            return
        if self._session is not None:
            self._session_apply(self._session, state, structural, t0)
            return
        self._validate(state)
        ev = self._evaluate(state, self._eval)
        was = self.dirty
        self._push(_Step(label, current, state, structural))
        self._emit_change(ev, t0, structural, None)
        self._emit_dirty_if_flipped(was)

    def _push(self, step: _Step) -> None:
        del self._undo[self._pos :]
        if self._saved_pos is not None and self._saved_pos > self._pos:
            # The saved state was on the redo branch just discarded: it is unreachable now.
            self._saved_pos = None
        self._undo.append(step)
        self._pos += 1

    def _install(self, state: _State, t0: float, structural: bool, *, move_to: int) -> None:
        ev = self._evaluate(state, self._eval)
        was = self.dirty
        self._pos = move_to
        self._emit_change(ev, t0, structural, None)
        self._emit_dirty_if_flipped(was)

    def _emit_change(self, ev: _Evaluation, t0: float, structural: bool,
                     phase: Phase | None) -> None:
        old = self._eval
        self._eval = ev
        changed = self._changed_avars(old, ev)
        self.last_eval_ms = (_time.perf_counter() - t0) * 1e3
        self._emit_curve_event(structural, changed, ev.recomputed, phase)

    def _emit_curve_event(self, structural: bool, avars: tuple[str, ...],
                          ingredients: tuple[str, ...], phase: Phase | None) -> None:
        kind = StructureChanged if structural else CurvesChanged
        self.events.emit(kind(avars, ingredients, phase, self.last_eval_ms))

    def _emit_dirty_if_flipped(self, was: bool) -> None:
        if was != self.dirty:
            self.events.emit(DirtyChanged(self.dirty))
