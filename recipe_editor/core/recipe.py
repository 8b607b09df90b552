"""Applying a recipe: every target becomes a regular keyframe spline.

For every target of an ingredient (``docs/spec/recipe-format.md``)::

    target(t) = scale * F(source)(t - shift) + offset

With no filter the target is the source spline transformed knot for knot
(:func:`transform_spline`), exact everywhere, extrapolation included.  With a
filter the source is sampled, filtered once per ingredient
(:mod:`recipe_editor.core.filtering`), fitted back to a sparse spline once
(:mod:`recipe_editor.core.fitting`), and that spline is transformed per
target.  See ``docs/engine.md``.

The module keeps no state: what one call may reuse from another (filtered sources, the
samples they came from, fitted baked sources) lives in an :class:`ApplyCache` its owner
passes in (the live document holds one).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable, Mapping
from dataclasses import replace

import numpy as np

from recipe_editor.core.limits import MAX_FILTER_SAMPLES
from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe
from recipe_editor.core.sampling import COLUMN_NAMES, SampleCache
from recipe_editor.core.shot import Avar, BakedAvar, Shot
from recipe_editor.core.ts import (
    INTERP_CODES,
    ExtrapMode,
    Extrapolation,
    Interp,
    Knot,
    KnotColumns,
    Spline,
)

#: Samples per frame used when a source is filtered.
SAMPLES_PER_FRAME = 4
#: A filtered target never has more than this many times its source's knots.
KNOT_BUDGET_FACTOR = 3


class RecipeError(ValueError):
    """A recipe cannot be applied (a cycle, a source missing from the shot, ...)."""


# --------------------------------------------------------------------------- checks


def _owners(recipe: Recipe) -> dict[str, int]:
    """Target avar -> index of the first ingredient that targets it."""
    owners: dict[str, int] = {}
    for i, ing in enumerate(recipe.ingredients):
        for tgt in ing.targets:
            owners.setdefault(tgt.avar, i)
    return owners


def _feeds(recipe: Recipe) -> list[list[int]]:
    """``feeds[i]``: the ingredients whose source is a target of ingredient ``i``."""
    owners = _owners(recipe)
    feeds: list[list[int]] = [[] for _ in recipe.ingredients]
    for j, ing in enumerate(recipe.ingredients):
        i = owners.get(ing.source)
        if i is not None and i != j:
            feeds[i].append(j)
    return feeds


def _cycles(recipe: Recipe) -> list[list[int]]:
    """Each cycle of chained ingredients once, as ingredient indices in chain order."""
    feeds = _feeds(recipe)
    state = [0] * len(feeds)  # 0 unseen, 1 on the current path, 2 done
    found: list[list[int]] = []
    seen: set[frozenset[int]] = set()
    # Depth-first with an explicit stack, so a long chain cannot exhaust Python's recursion.
    for root in range(len(feeds)):
        if state[root]:
            continue
        path: list[int] = [root]
        branches = [iter(feeds[root])]
        state[root] = 1
        while branches:
            j = next(branches[-1], None)
            if j is None:
                state[path.pop()] = 2
                branches.pop()
            elif state[j] == 1:
                cycle = path[path.index(j):]
                key = frozenset(cycle)
                if key not in seen:
                    seen.add(key)
                    found.append(cycle)
            elif state[j] == 0:
                state[j] = 1
                path.append(j)
                branches.append(iter(feeds[j]))
    return found


def _cycle_message(recipe: Recipe, cycle: list[int]) -> str:
    avars = [recipe.ingredients[i].source for i in cycle]
    avars.append(avars[0])
    names = ", ".join(repr(recipe.ingredients[i].name) for i in cycle)
    return f"ingredients {names} form a cycle through avars {' -> '.join(avars)}"


def check_recipe(recipe: Recipe) -> list[tuple[str, str]]:
    """Every semantic problem of ``recipe`` as (JSON path, message); empty when it is valid.

    Rules: an avar is a target of at most one ingredient (and at most once), a target is never
    its own ingredient's source, and chained ingredients never form a cycle (the message lists
    the avars on it).
    """
    problems: list[tuple[str, str]] = []
    first: dict[str, tuple[int, int]] = {}
    for i, ing in enumerate(recipe.ingredients):
        for k, tgt in enumerate(ing.targets):
            path = f"$.ingredients[{i}].targets[{k}].avar"
            if tgt.avar == ing.source:
                problems.append((path, f"target {tgt.avar!r} is its own ingredient's source"))
                continue
            if tgt.avar in first:
                fi, fk = first[tgt.avar]
                where = (f"earlier in ingredient {ing.name!r}" if fi == i
                         else f"of ingredient {recipe.ingredients[fi].name!r}")
                problems.append((path, f"avar {tgt.avar!r} is already a target {where} "
                                       f"($.ingredients[{fi}].targets[{fk}])"))
                continue
            first[tgt.avar] = (i, k)
    for cycle in _cycles(recipe):
        problems.append((f"$.ingredients[{cycle[0]}].source", _cycle_message(recipe, cycle)))
    return problems


def dependency_order(recipe: Recipe) -> list[int]:
    """Ingredient indices so that every ingredient comes after those whose targets it reads.

    Independent ingredients keep their file order.  Raises :class:`RecipeError` on a cycle.
    """
    feeds = _feeds(recipe)
    indegree = [0] * len(feeds)
    for js in feeds:
        for j in js:
            indegree[j] += 1
    ready = [i for i, d in enumerate(indegree) if d == 0]
    heapq.heapify(ready)
    order: list[int] = []
    while ready:
        i = heapq.heappop(ready)
        order.append(i)
        for j in feeds[i]:
            indegree[j] -= 1
            if indegree[j] == 0:
                heapq.heappush(ready, j)
    if len(order) != len(feeds):
        cycles = _cycles(recipe)
        raise RecipeError("; ".join(_cycle_message(recipe, c) for c in cycles))
    return order


def affected_ingredients(recipe: Recipe, avars: Iterable[str]) -> list[int]:
    """Ingredients whose targets change when ``avars`` change, transitively, in dependency order.

    An ingredient is affected when its source is one of ``avars`` or a target of an affected
    ingredient.
    """
    changed = set(avars)
    feeds = _feeds(recipe)
    hit = {i for i, ing in enumerate(recipe.ingredients) if ing.source in changed}
    todo = list(hit)
    while todo:
        for j in feeds[todo.pop()]:
            if j not in hit:
                hit.add(j)
                todo.append(j)
    return [i for i in dependency_order(recipe) if i in hit]


# --------------------------------------------------------------------------- transform


def _transform_extrap(extrap: Extrapolation, scale: float) -> Extrapolation:
    if extrap.mode is ExtrapMode.SLOPED:
        return Extrapolation(ExtrapMode.SLOPED, extrap.slope * scale)
    return extrap


def transform_spline(spline: Spline, scale: float, offset: float, shift: float) -> Spline:
    """``scale * spline(t - shift) + offset`` as a spline, exactly, knot for knot.

    Times move by ``shift``; values and pre-values become ``value * scale + offset``; tangent
    slopes are scaled, widths kept; interpolation, dual values and extrapolation are kept (a
    sloped extrapolation's slope is scaled; loops carry over).
    """
    if not spline.knot_count:
        return spline
    s, o, d = float(scale), float(offset), float(shift)
    # A handful of numpy operations on the knot columns: this runs for every target on every
    # edit, and no Knot object is made unless someone reads the result's knots.
    c = spline.columns
    columns = KnotColumns.adopt(
        c.time + d, c.value * s + o, c.pre_value * s + o, c.dual, c.interp,
        c.pre_tan_width, c.pre_tan_slope * s, c.post_tan_width, c.post_tan_slope * s,
    )
    pre, post = _transform_extrap(spline.pre_extrap, s), _transform_extrap(spline.post_extrap, s)
    return Spline.from_columns(columns, pre, post)


def constant_spline(value: float, time: float) -> Spline:
    """One held knot: ``value`` everywhere."""
    return Spline((Knot(float(time), float(value), next_interp=Interp.HELD),))


# --------------------------------------------------------------------------- apply


def _is_periodic_spline(spline: Spline) -> bool:
    return (spline.knot_count >= 2 and spline.pre_extrap.mode.is_loop
            and spline.post_extrap.mode.is_loop)


class ApplyCache:
    """What applying recipes may reuse from one call to the next: each baked source's fitted
    spline, each filtered source, and the source samples they were filtered from (patched
    beside a moved knot, ``core.sampling``).

    Its owner (the live document holds one) passes it to every call; a call without one
    computes everything and keeps nothing.  Entries are keyed by what they were computed from
    (immutable splines, filters, frame ranges), so a stale entry is never returned; each store
    is emptied when it fills.
    """

    def __init__(self, size: int = 256) -> None:
        self._size = size
        self._baked: dict[tuple[int, tuple[float, float] | None], tuple[BakedAvar, Spline]] = {}
        self._filtered: dict[tuple[object, ...], tuple[Spline, Spline]] = {}
        self.samples = SampleCache()

    def clear(self) -> None:
        """Forget everything."""
        self._baked.clear()
        self._filtered.clear()
        self.samples.clear()

    def _keep(self, store: dict, key: object, value: object) -> None:
        if key not in store and len(store) >= self._size:
            store.clear()
        store[key] = value


def _baked_spline(baked: BakedAvar, shot: Shot | None = None,
                  cache: ApplyCache | None = None) -> Spline:
    """A sparse curve spline fitted to a baked avar's samples.

    Held outside, like the samples, unless ``shot`` loops: then one cycle, the frame range
    ``[start, end + 1)`` with frame ``end + 1`` being frame ``start`` again, is fitted and
    loops (repeat, joined without a jump), so a shift reading across the seam reads the next
    cycle.
    """
    from recipe_editor.core.fitting import fit_spline

    if baked.times.size == 0:
        return Spline()
    if baked.times.size == 1:
        return constant_spline(float(baked.values[0]), float(baked.times[0]))
    cycle = (float(shot.start), float(shot.end - shot.start + 1.0)) \
        if shot is not None and shot.loop and shot.end >= shot.start else None
    key = (hash(baked), cycle)
    cached = cache._baked.get(key) if cache is not None else None
    if cached is not None and cached[0] == baked:
        return cached[1]
    fitted = None
    if cycle is not None:
        a, period = cycle
        t = baked.times[(baked.times > a) & (baked.times < a + period)]
        t = np.concatenate([[a], t, [a + period]])
        v = np.asarray(baked.eval(t), dtype=float)
        v[-1] = v[0]
        if t.size >= 3:
            loop_fit = fit_spline(t, v, [a, a + period], max_knots=int(t.size))
            fitted = _close_loop(loop_fit, 0.0)
    if fitted is None:
        fitted = fit_spline(baked.times, baked.values, [baked.times[0], baked.times[-1]],
                            max_knots=int(baked.times.size))
    if cache is not None:
        cache._keep(cache._baked, key, (baked, fitted))
    return fitted


def filtered_source(ingredient: Ingredient, source_curve: Avar, shot: Shot,
                    cache: ApplyCache | None = None) -> Spline:
    """``F(source)`` as a sparse spline valid wherever any target of ``ingredient`` reads it.

    With no filter it is the source itself (a baked source fitted to a spline).  Raises
    :class:`RecipeError` when filtering would need more than ``limits.MAX_FILTER_SAMPLES``
    samples.
    """
    spline = (_baked_spline(source_curve, shot, cache) if isinstance(source_curve, BakedAvar)
              else source_curve)
    flt = ingredient.filter
    if flt is None or not spline.knot_count:
        return spline
    shifts = [tgt.shift for tgt in ingredient.targets] or [0.0]
    # Splines are immutable, so the same object filtered the same way, for targets read at
    # the same shifts, gives the same curve: an edit of a target's scale or offset, or a
    # second ingredient on the same source, reuses it.
    key = (id(spline), flt, shot.start, shot.end, shot.loop, tuple(sorted(set(shifts))))
    cached = cache._filtered.get(key) if cache is not None else None
    if cached is not None and cached[0] is spline:
        return cached[1]
    result = _filter_and_fit(ingredient, spline, shifts, shot, cache)
    if cache is not None:
        cache._keep(cache._filtered, key, (spline, result))
    return result


def _check_budget(ingredient: Ingredient, samples: int, frames: float) -> None:
    if samples > MAX_FILTER_SAMPLES:
        raise RecipeError(
            f"ingredient {ingredient.name!r}: filtering {ingredient.source} over "
            f"{frames:,.0f} frames would take {samples:,} samples, over the limit of "
            f"{MAX_FILTER_SAMPLES:,} ({MAX_FILTER_SAMPLES // SAMPLES_PER_FRAME:,} frames)")


def _filter_and_fit(ingredient: Ingredient, spline: Spline, shifts: list[float], shot: Shot,
                    cache: ApplyCache | None) -> Spline:
    from recipe_editor.core.filtering import PREDICT_PERIODS, fft_filter
    from recipe_editor.core.fitting import fit_spline

    flt = ingredient.filter
    assert flt is not None
    n_knots = max(spline.knot_count, 1)
    budget = max(KNOT_BUDGET_FACTOR * n_knots, 2)
    step = 1.0 / SAMPLES_PER_FRAME
    src_times = spline.times
    src_values = spline.columns.value

    if _is_periodic_spline(spline) or shot.loop:
        if _is_periodic_spline(spline):
            a = float(src_times[0])
            b = float(src_times[-1])
            period = b - a
            if spline.post_extrap.mode is ExtrapMode.LOOP_OSCILLATE:
                period *= 2.0
            knot_times = spline.times
            if spline.post_extrap.mode is ExtrapMode.LOOP_OSCILLATE:
                knot_times = np.concatenate([knot_times, 2 * b - knot_times[-2::-1]])
            drift = (float(src_values[-1]) - float(src_values[0])
                     if spline.post_extrap.mode is ExtrapMode.LOOP_REPEAT else 0.0)
        else:
            a = float(shot.start)
            period = float(shot.end - shot.start + 1.0)
            inside = (src_times > a) & (src_times < a + period)
            knot_times = np.concatenate([[a], src_times[inside], [a + period]])
            drift = 0.0
        n = max(round(period / step), 4)
        _check_budget(ingredient, n, period)
        t = a + period * np.arange(n) / n
        samples = _sample(spline, t, cache)
        # A repeating loop climbs by ``drift`` each cycle: filter the periodic part, and keep
        # the climb only in a low-pass (it is the slowest motion there is).
        ramp = drift * (t - a) / period
        filtered = fft_filter(samples - ramp, flt.type, flt.cutoff_period, order=flt.order,
                              periodic=True, dt=period / n)
        keep_drift = drift if flt.type == "lowpass" else 0.0
        filtered = filtered + keep_drift * (t - a) / period
        # A reset loop may jump where it restarts: its end is the left limit there.  Every
        # other cycle joins up, so its end is the first sample again.
        jumps = _is_periodic_spline(spline) and spline.post_extrap.mode is ExtrapMode.LOOP_RESET
        end_value = 2 * filtered[-1] - filtered[-2] if jumps else filtered[0] + keep_drift
        t_fit = np.append(t, a + period)
        v_fit = np.append(filtered, end_value)
        fitted = fit_spline(t_fit, v_fit, knot_times, max_knots=max(budget, len(knot_times)))
        if jumps:
            reset = Extrapolation(ExtrapMode.LOOP_RESET)
            return Spline.from_columns(fitted.columns, reset, reset)
        return _close_loop(fitted, keep_drift)

    # The filtered source is read over [start - shift, end - shift] for every shift (and
    # over the shot itself).  Shifts far apart (a target delayed by thousands of frames)
    # would make one window of millions of samples: windows that do not come within a few
    # cutoff periods of each other are filtered apart and joined into one spline.
    reach = PREDICT_PERIODS * flt.cutoff_period
    windows = _read_windows(shifts, float(shot.start), float(shot.end), 2 * reach)
    # Where the source is held or a straight line (outside its knots, unless it loops there)
    # it is not sampled: the filter continues the motion the knots hold past them, for
    # ``reach``, and the filtered spline then eases over as long again to the filtered line
    # (0 in a high-pass, the line in a low-pass) and stays on it.  A window the knots do not
    # reach is that line alone.
    first = float(src_times[0]) if not spline.pre_extrap.mode.is_loop else -math.inf
    last = float(src_times[-1]) if not spline.post_extrap.mode.is_loop else math.inf
    # Each window, and the part of it the knots reach (None when they reach too little of it).
    spans: list[tuple[float, float, tuple[float, float] | None]] = [
        (lo, hi, (max(lo, first), min(hi, last)) if min(hi, last) - max(lo, first) >= 4 * step
         else None) for lo, hi in windows]
    needed = sum(int(np.ceil((min(hi, ab[1] + reach) - max(lo, ab[0] - reach)) / step)) + 1
                 for lo, hi, ab in spans if ab is not None)
    _check_budget(ingredient, needed, needed * step)
    share = max(budget // len(spans) - 2, 2)
    times: list[np.ndarray] = []
    values: list[np.ndarray] = []
    slopes: list[np.ndarray] = []
    for lo, hi, ab in spans:
        if ab is None:
            t, v, d = _line(spline, np.array([lo, hi]), flt.type)
        else:
            a, b = ab
            t, v, d = _filtered_piece(spline, flt, (max(lo, a - reach), a, b,
                                                    min(hi, b + reach)), share, cache)
            ends = [x for x in (max(lo, t[0] - reach), min(hi, t[-1] + reach))
                    if x < t[0] - step or x > t[-1] + step]
            if ends:
                tl, vl, dl = _line(spline, np.array(ends), flt.type)
                t, v, d = (np.concatenate([tl[tl < t[0]], t, tl[tl > t[-1]]]),
                           np.concatenate([vl[tl < t[0]], v, vl[tl > t[-1]]]),
                           np.concatenate([dl[tl < t[0]], d, dl[tl > t[-1]]]))
        times.append(t)
        values.append(v)
        slopes.append(d)
    pre = post = Extrapolation(ExtrapMode.HELD)
    lo, _, ab = spans[0]
    if flt.type == "lowpass" and (ab is None or ab[0] > lo):
        pre = _line_extrap(spline.pre_extrap)
    _, hi, ab = spans[-1]
    if flt.type == "lowpass" and (ab is None or ab[1] < hi):
        post = _line_extrap(spline.post_extrap)
    # One spline of every piece, each knot's tangents a third of its neighbouring segments
    # (the fit's own rule, so every piece is kept as fitted and the joins are smooth).
    return _curve(np.concatenate(times), np.concatenate(values), np.concatenate(slopes),
                  pre, post)


def _filtered_piece(spline: Spline, flt: Filter, span: tuple[float, float, float, float],
                    max_knots: int, cache: ApplyCache | None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Knot times, values and slopes of ``F(spline)`` fitted over ``[lo, hi]``, sampled over
    ``[a, b]`` (inside it) and continued by the filter to the rest."""
    from recipe_editor.core.filtering import fft_filter
    from recipe_editor.core.fitting import fit_spline

    lo, a, b, hi = span
    src_times = spline.times
    n = max(int(np.ceil((b - a) * SAMPLES_PER_FRAME)), 1)
    dt = (b - a) / n
    t: np.ndarray = np.linspace(a, b, n + 1)
    samples = _sample(spline, t, cache)
    before = int(np.ceil((a - lo) / dt - 1e-9))
    after = int(np.ceil((hi - b) / dt - 1e-9))
    # Past its first and last knot the source is held or a straight line: that is what the
    # filter continues it with, unless a stroke carries on there.
    ends = (_outside_slope(spline, a, -1.0), _outside_slope(spline, b, 1.0))
    filtered = fft_filter(samples, flt.type, flt.cutoff_period, order=flt.order, dt=dt,
                          reach=(before, after), slopes=ends)
    t = a + dt * np.arange(-before, n + 1 + after)
    inside = src_times[(src_times > t[0]) & (src_times < t[-1])]
    # The continuation past the knots moves as the motion it continues: knots as dense there
    # as the knots beside it (their times mirrored about the end), as the budget allows.
    room = max(max_knots - inside.size - 2, 0)
    ahead = src_times[(src_times > a) & (src_times < 2 * a - t[0])][:(room + 1) // 2]
    behind = src_times[(src_times < b) & (src_times > 2 * b - t[-1])][::-1][:room // 2]
    knot_times = np.concatenate([[t[0]], 2 * a - ahead, inside, 2 * b - behind, [t[-1]]])
    fitted = fit_spline(t, filtered, knot_times, max_knots=max(max_knots, len(knot_times)))
    c = fitted.columns
    return c.time, c.value, c.post_tan_slope


def _outside_slope(spline: Spline, end: float, side: float) -> float | None:
    """The source's slope just past ``end`` on ``side`` (-1 before, +1 after) when ``end`` is
    its first or last knot (it is held or a line there), else ``None``."""
    knot = float(spline.times[0] if side < 0 else spline.times[-1])
    if end != knot:
        return None
    extrap = spline.pre_extrap if side < 0 else spline.post_extrap
    if extrap.mode is ExtrapMode.HELD:
        return 0.0
    if extrap.mode is ExtrapMode.SLOPED:
        return float(extrap.slope)
    # A linear extrapolation takes its slope from the end segment: a spline of just that
    # segment gives it without building the evaluation tables of the whole curve (this runs
    # on every step of a drag).
    ends = slice(0, 2) if side < 0 else slice(-2, None)
    c = spline.columns
    piece = Spline.from_columns(KnotColumns.adopt(*(getattr(c, name)[ends]
                                                    for name in COLUMN_NAMES)),
                                spline.pre_extrap, spline.post_extrap)
    return float(piece.eval_derivative(np.array([knot + side]))[0])


def _line(spline: Spline, t: np.ndarray, kind: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times, values and slopes of the filtered source at ``t``, where the source is held or a
    straight line (its extrapolation): a high-pass gives 0, a low-pass the line itself."""
    if kind == "highpass":
        return t, np.zeros(t.size), np.zeros(t.size)
    return (t, np.asarray(spline.eval(t), dtype=float),
            np.asarray(spline.eval_derivative(t), dtype=float))


def _line_extrap(extrap: Extrapolation) -> Extrapolation:
    """A low-passed source's extrapolation where the source's is held or straight: the same
    line (its first or last knot carries the slope)."""
    if extrap.mode in (ExtrapMode.LINEAR, ExtrapMode.SLOPED):
        return Extrapolation(ExtrapMode.LINEAR)
    return Extrapolation(ExtrapMode.HELD)


def _curve(t: np.ndarray, v: np.ndarray, d: np.ndarray, pre: Extrapolation,
           post: Extrapolation) -> Spline:
    """A curve spline through values ``v`` with slopes ``d`` at times ``t``, each tangent a
    third of its neighbouring segment."""
    # Pieces may meet within rounding of each other; a shift added later must not make two
    # knots one.
    keep = np.concatenate([[True], np.diff(t) > 1e-9 * np.maximum(1.0, np.abs(t[1:]))])
    t, v, d = t[keep], v[keep], d[keep]
    gaps = np.diff(t) / 3.0 if t.size > 1 else np.ones(1) / 3.0
    before = np.concatenate([gaps[:1], gaps])
    after = np.concatenate([gaps, gaps[-1:]])
    n = t.size
    curve = np.full(n, INTERP_CODES.index(Interp.CURVE), dtype=np.int8)
    v = np.array(v, dtype=float)
    d = np.array(d, dtype=float)
    return Spline.from_columns(KnotColumns.adopt(
        np.array(t, dtype=float), v, v.copy(), np.zeros(n, dtype=bool), curve, before, d,
        after, d.copy()), pre, post)


def _read_windows(shifts: list[float], start: float, end: float,
                  margin: float) -> list[tuple[float, float]]:
    """The time spans a filtered source is read over, ``[start - shift, end - shift]`` for
    each shift and for 0 (at least a frame long), in time order, merged where they come
    within ``margin`` of each other."""
    spans = sorted((start - s, max(end - s, start - s + 1.0)) for s in set(shifts) | {0.0})
    merged = [spans[0]]
    for lo, hi in spans[1:]:
        if lo <= merged[-1][1] + margin:
            merged[-1] = (merged[-1][0], max(merged[-1][1], hi))
        else:
            merged.append((lo, hi))
    return merged


def _sample(spline: Spline, t: np.ndarray, cache: ApplyCache | None = None) -> np.ndarray:
    """``spline.eval(t)`` (a fresh array), re-evaluating only where ``spline`` differs from
    the spline last sampled on the same grid (``core.sampling``)."""
    if cache is None:
        return np.asarray(spline.eval(t), dtype=float)
    return cache.samples.sample((t.size, float(t[0]), float(t[-1])), spline, t).copy()


def _close_loop(fitted: Spline, drift: float) -> Spline:
    """Make the last knot's value repeat the first's (plus ``drift``) so a repeat loop joins
    without a jump; the two tangents stay as fitted, so a corner at the join is kept."""
    c = fitted.columns
    value = 0.5 * (float(c.value[0]) + float(c.value[-1]) - drift)
    values = c.value.copy()
    values[0] = value
    values[-1] = value + drift
    pre_values = np.where(c.dual, c.pre_value, values)
    loop = Extrapolation(ExtrapMode.LOOP_REPEAT)
    return Spline.from_columns(KnotColumns.adopt(
        c.time, values, pre_values, c.dual, c.interp,
        c.pre_tan_width, c.pre_tan_slope, c.post_tan_width, c.post_tan_slope), loop, loop)


def apply_ingredient(ingredient: Ingredient, source_curve: Avar, shot: Shot,
                     cache: ApplyCache | None = None) -> dict[str, Spline]:
    """Each target avar of ``ingredient`` -> its authored spline, given the source's curve.

    The source is filtered and fitted once; every target is then an exact transform of that.
    """
    base = filtered_source(ingredient, source_curve, shot, cache)
    if not base.knot_count:
        # An empty source reads as 0 everywhere, so each target is its offset.
        return {tgt.avar: constant_spline(tgt.offset, shot.start) for tgt in ingredient.targets}
    return {tgt.avar: transform_spline(base, tgt.scale, tgt.offset, tgt.shift)
            for tgt in ingredient.targets}


def filter_group(recipe: Recipe, index: int) -> tuple[int, ...]:
    """Every ingredient filtered together with ingredient ``index``, in file order.

    Ingredients that read the same source avar through the same filter share one filtered
    source, valid over the union of their targets' shifts (``docs/engine.md``); an unfiltered
    ingredient is a group of its own.
    """
    ing = recipe.ingredients[index]
    if ing.filter is None:
        return (index,)
    return tuple(j for j, other in enumerate(recipe.ingredients)
                 if other.source == ing.source and other.filter == ing.filter)


def filter_groups(recipe: Recipe) -> list[tuple[int, ...]]:
    """:func:`filter_group` of every ingredient, ``groups[i]`` for ingredient ``i``, found in
    one pass (a recipe may hold tens of thousands of ingredients)."""
    members: dict[tuple[str, Filter], list[int]] = {}
    for i, ing in enumerate(recipe.ingredients):
        if ing.filter is not None:
            members.setdefault((ing.source, ing.filter), []).append(i)
    shared = {key: tuple(v) for key, v in members.items()}
    return [(i,) if ing.filter is None else shared[(ing.source, ing.filter)]
            for i, ing in enumerate(recipe.ingredients)]


def group_ingredient(recipe: Recipe, index: int,
                     group: tuple[int, ...] | None = None) -> Ingredient:
    """Ingredient ``index`` carrying the targets of its whole :func:`filter_group` (``group``,
    when the caller has it already).

    Applying it gives every target of the group from one shared filtered source; for an
    unfiltered ingredient or a group of one it is the ingredient itself.
    """
    if group is None:
        group = filter_group(recipe, index)
    ing = recipe.ingredients[index]
    if len(group) == 1:
        return ing
    return ing.with_(targets=tuple(t for j in group for t in recipe.ingredients[j].targets))


def _needed(recipe: Recipe, only: Iterable[int]) -> set[int]:
    """``only`` plus every ingredient upstream of it (chained sources must be recomputed)."""
    owners = _owners(recipe)
    need: set[int] = set()
    todo = list(only)
    while todo:
        i = todo.pop()
        if i in need:
            continue
        if not 0 <= i < len(recipe.ingredients):
            count = len(recipe.ingredients)
            raise RecipeError(f"no ingredient number {i} (the recipe has {count})")
        need.add(i)
        up = owners.get(recipe.ingredients[i].source)
        if up is not None and up != i:
            todo.append(up)
    return need


def apply_recipe(
    recipe: Recipe, shot: Shot, only_ingredients: Iterable[int] | None = None, *,
    cache: ApplyCache | None = None,
) -> dict[str, Spline]:
    """Every target avar -> its authored spline, ingredients evaluated in dependency order.

    A chained ingredient reads the *applied* spline of the target it uses as its source.
    ``only_ingredients`` (indices) limits the result to those ingredients' targets; their
    upstream ingredients are evaluated as needed but not returned.  ``cache`` keeps filtered
    sources for the next call (:class:`ApplyCache`).  Raises :class:`RecipeError` for a cycle,
    a doubly-targeted avar or a source missing from the shot.
    """
    problems = check_recipe(recipe)
    if problems:
        raise RecipeError("; ".join(f"{p}: {m}" for p, m in problems))
    order = dependency_order(recipe)
    wanted = set(range(len(recipe.ingredients))) if only_ingredients is None \
        else set(only_ingredients)
    need = _needed(recipe, wanted)
    groups = filter_groups(recipe)
    applied: dict[str, Spline] = {}
    per_ingredient: dict[int, dict[str, Spline]] = {}
    for i in order:
        if i not in need or i in per_ingredient:
            continue
        # A filter group is applied at its first member's turn: every member reads the same
        # source, which is ready by then.
        ing = recipe.ingredients[i]
        source = _source_curve(ing, applied, shot.avars)
        out = apply_ingredient(group_ingredient(recipe, i, groups[i]), source, shot, cache)
        for j in groups[i]:
            mine = {t.avar: out[t.avar] for t in recipe.ingredients[j].targets}
            per_ingredient[j] = mine
            applied.update(mine)
    result: dict[str, Spline] = {}
    for i in order:
        if i in wanted:
            result.update(per_ingredient[i])
    return result


def _source_curve(
    ing: Ingredient, applied: Mapping[str, Spline], avars: Mapping[str, Avar]
) -> Avar:
    if ing.source in applied:
        return applied[ing.source]
    if ing.source in avars:
        return avars[ing.source]
    raise RecipeError(f"ingredient {ing.name!r}: source avar {ing.source!r} is not in the shot")


def applied_shot(recipe: Recipe, shot: Shot, *, cache: ApplyCache | None = None) -> Shot:
    """``shot`` with every target avar authored (targets missing from the shot are added)."""
    avars = dict(shot.avars)
    avars.update(apply_recipe(recipe, shot, cache=cache))
    return replace(shot, avars=avars)
