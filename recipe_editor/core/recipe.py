"""Applying a recipe: every target becomes a regular keyframe spline.

For every target of an ingredient (``docs/spec/recipe-format.md``)::

    target(t) = scale * F(source)(t - shift) + offset

With no filter the target is the source spline transformed knot for knot
(:func:`transform_spline`), exact everywhere, extrapolation included.  With a
filter the source is sampled, filtered once per ingredient
(:mod:`recipe_editor.core.filtering`), fitted back to a sparse spline once
(:mod:`recipe_editor.core.fitting`), and that spline is transformed per
target.  See ``docs/engine.md``.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Mapping
from dataclasses import replace

import numpy as np

from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe
from recipe_editor.core.sampling import COLUMN_NAMES, SampleCache
from recipe_editor.core.shot import Avar, BakedAvar, Shot
from recipe_editor.core.ts import (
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


def _baked_spline(baked: BakedAvar, shot: Shot | None = None) -> Spline:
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
    cached = _BAKED_CACHE.get(key)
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
    if len(_BAKED_CACHE) >= 64:
        _BAKED_CACHE.clear()
    _BAKED_CACHE[key] = (baked, fitted)
    return fitted


_BAKED_CACHE: dict[tuple[int, tuple[float, float] | None], tuple[BakedAvar, Spline]] = {}


def filtered_source(ingredient: Ingredient, source_curve: Avar, shot: Shot) -> Spline:
    """``F(source)`` as a sparse spline valid wherever any target of ``ingredient`` reads it.

    With no filter it is the source itself (a baked source fitted to a spline).
    """
    spline = (_baked_spline(source_curve, shot) if isinstance(source_curve, BakedAvar)
              else source_curve)
    flt = ingredient.filter
    if flt is None or not spline.knot_count:
        return spline
    shifts = [tgt.shift for tgt in ingredient.targets] or [0.0]
    window = (min(shifts), max(shifts), shot.start, shot.end, shot.loop)
    # Splines are immutable, so the same object filtered the same way gives the same curve:
    # an edit of a target's scale or offset, or a second ingredient on the same source,
    # reuses it.
    key = (id(spline), flt, window)
    cached = _FILTER_CACHE.get(key)
    if cached is not None and cached[0] is spline:
        return cached[1]
    result = _filter_and_fit(spline, flt, shifts, shot)
    if len(_FILTER_CACHE) >= 256:
        _FILTER_CACHE.clear()
    _FILTER_CACHE[key] = (spline, result)
    return result


_FILTER_CACHE: dict[tuple[object, ...], tuple[Spline, Spline]] = {}


def _filter_and_fit(spline: Spline, flt: Filter, shifts: list[float], shot: Shot) -> Spline:
    from recipe_editor.core.filtering import fft_filter
    from recipe_editor.core.fitting import fit_spline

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
        t = a + period * np.arange(n) / n
        values = _sample(spline, t)
        # A repeating loop climbs by ``drift`` each cycle: filter the periodic part, and keep
        # the climb only in a low-pass (it is the slowest motion there is).
        ramp = drift * (t - a) / period
        filtered = fft_filter(values - ramp, flt.type, flt.cutoff_period, order=flt.order,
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
    windows = _read_windows(shifts, float(shot.start), float(shot.end), 4 * flt.cutoff_period)
    pieces = []
    for lo, hi in windows:
        n = max(int(np.ceil((hi - lo) / step)), 1)
        t = np.linspace(lo, hi, n + 1)
        values = _sample(spline, t)
        filtered = fft_filter(values, flt.type, flt.cutoff_period, order=flt.order,
                              periodic=False, dt=(hi - lo) / n)
        inside = src_times[(src_times > lo) & (src_times < hi)]
        knot_times = np.concatenate([[lo], inside, [hi]])
        share = max(budget // len(windows), 2)
        pieces.append(fit_spline(t, filtered, knot_times,
                                 max_knots=max(share, len(knot_times))))
    if len(pieces) == 1:
        return pieces[0]
    # Each piece holds between its own first and last knot; between pieces (read by no
    # target) the joining segments are whatever the end knots make them.
    first, last = pieces[0], pieces[-1]
    columns = [np.concatenate([getattr(p.columns, name) for p in pieces])
               for name in COLUMN_NAMES]
    return Spline.from_columns(KnotColumns.adopt(*columns), first.pre_extrap, last.post_extrap)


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


def _sample(spline: Spline, t: np.ndarray) -> np.ndarray:
    """``spline.eval(t)`` (a fresh array), re-evaluating only where ``spline`` differs from
    the spline last sampled on the same grid (``core.sampling``)."""
    return _SAMPLE_CACHE.sample((t.size, float(t[0]), float(t[-1])), spline, t).copy()


_SAMPLE_CACHE = SampleCache()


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


def apply_ingredient(ingredient: Ingredient, source_curve: Avar, shot: Shot) -> dict[str, Spline]:
    """Each target avar of ``ingredient`` -> its authored spline, given the source's curve.

    The source is filtered and fitted once; every target is then an exact transform of that.
    """
    base = filtered_source(ingredient, source_curve, shot)
    if not base.knot_count:
        # An empty source reads as 0 everywhere, so each target is its offset.
        return {tgt.avar: constant_spline(tgt.offset, shot.start) for tgt in ingredient.targets}
    changed: dict[int, list[int] | None] = {}
    out: dict[str, Spline] = {}
    for tgt in ingredient.targets:
        key = (tgt.avar, float(tgt.scale), float(tgt.offset), float(tgt.shift))
        prev = _TRANSFORM_CACHE.get(key)
        spline = None
        if prev is not None and prev[0] is base:
            spline = prev[1]
        elif prev is not None:
            # A source made of Knot objects (an animator's curve, not a filtered one) that
            # shares most of them with the earlier one: only the knots that moved are redone.
            where = changed.get(id(prev[0]), ...)
            if where is ...:
                where = _changed_knots(prev[0], base)
                changed[id(prev[0])] = where
            if where is not None:
                spline = _patched(prev[1], base, where, *key[1:])
        if spline is None:
            spline = transform_spline(base, tgt.scale, tgt.offset, tgt.shift)
        if len(_TRANSFORM_CACHE) >= 1024:
            _TRANSFORM_CACHE.clear()
        _TRANSFORM_CACHE[key] = (base, spline)
        out[tgt.avar] = spline
    return out


# (target avar, scale, offset, shift) -> (the curve it was transformed from, the result).
_TRANSFORM_CACHE: dict[tuple[str, float, float, float], tuple[Spline, Spline]] = {}


def _changed_knots(old: Spline, new: Spline) -> list[int] | None:
    """Indices of the knots of ``new`` that are not the very same objects as in ``old``, or
    ``None`` when patching would not pay (knots not made yet, a different knot count or most
    knots changed)."""
    a, b = old._knots, new._knots
    if a is None or b is None or len(a) != len(b):
        return None
    where = [i for i, (x, y) in enumerate(zip(a, b, strict=True)) if x is not y]
    return where if len(where) * 4 <= len(b) else None


def _patched(target: Spline, base: Spline, where: list[int], scale: float, offset: float,
             shift: float) -> Spline:
    """``target`` (a transform of an earlier ``base``) with the knots at ``where`` redone."""
    knots = list(target.knots)
    for i in where:
        k = base.knots[i]
        knots[i] = Knot(
            k.time + shift, k.value * scale + offset,
            None if k.pre_value is None else k.pre_value * scale + offset, k.next_interp,
            k.pre_tan_width, k.pre_tan_slope * scale, k.post_tan_width, k.post_tan_slope * scale,
        )
    pre = _transform_extrap(base.pre_extrap, scale)
    post = _transform_extrap(base.post_extrap, scale)
    return Spline(tuple(knots), pre, post)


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


def group_ingredient(recipe: Recipe, index: int) -> Ingredient:
    """Ingredient ``index`` carrying the targets of its whole :func:`filter_group`.

    Applying it gives every target of the group from one shared filtered source; for an
    unfiltered ingredient or a group of one it is the ingredient itself.
    """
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
    recipe: Recipe, shot: Shot, only_ingredients: Iterable[int] | None = None
) -> dict[str, Spline]:
    """Every target avar -> its authored spline, ingredients evaluated in dependency order.

    A chained ingredient reads the *applied* spline of the target it uses as its source.
    ``only_ingredients`` (indices) limits the result to those ingredients' targets; their
    upstream ingredients are evaluated as needed but not returned.  Raises :class:`RecipeError`
    for a cycle, a doubly-targeted avar or a source missing from the shot.
    """
    problems = check_recipe(recipe)
    if problems:
        raise RecipeError("; ".join(f"{p}: {m}" for p, m in problems))
    order = dependency_order(recipe)
    wanted = set(range(len(recipe.ingredients))) if only_ingredients is None \
        else set(only_ingredients)
    need = _needed(recipe, wanted)
    applied: dict[str, Spline] = {}
    per_ingredient: dict[int, dict[str, Spline]] = {}
    for i in order:
        if i not in need or i in per_ingredient:
            continue
        # A filter group is applied at its first member's turn: every member reads the same
        # source, which is ready by then.
        ing = recipe.ingredients[i]
        source = _source_curve(ing, applied, shot.avars)
        out = apply_ingredient(group_ingredient(recipe, i), source, shot)
        for j in filter_group(recipe, i):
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


def applied_shot(recipe: Recipe, shot: Shot) -> Shot:
    """``shot`` with every target avar authored (targets missing from the shot are added)."""
    avars = dict(shot.avars)
    avars.update(apply_recipe(recipe, shot))
    return replace(shot, avars=avars)
