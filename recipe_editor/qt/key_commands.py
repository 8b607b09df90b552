"""What the Key menu and the curve editor's keys do to the selected keys.

Each command is one undo step: the new knots come from ``model/keys.py`` and go to the
document with ``set_knots`` (inside one spin when several curves change).  A curve
editor's ``commands``; they read its selection.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

from recipe_editor.core.ts import Interp, Knot, Spline
from recipe_editor.model.keys import (
    insert_key,
    move_keys,
    paste_keys,
    scale_keys,
    snap_keys,
)
from recipe_editor.qt.curve_fields import end_open_session, no_keys_reason, source_knots

if TYPE_CHECKING:
    from recipe_editor.qt.curve_editor import CurveEditor

Key = tuple[str, int]


class KeyCommands:
    """Commands on ``editor``'s selected keys (see the module docstring)."""

    def __init__(self, editor: CurveEditor) -> None:
        self.editor = editor
        self.document = editor.document
        self._clipboard: list[tuple[str, tuple[Knot, ...]]] = []

    def _by_avar(self) -> dict[str, list[int]]:
        out: dict[str, list[int]] = {}
        for avar, i in self.editor.selected_keys():
            out.setdefault(avar, []).append(i)
        return out

    @contextmanager
    def _step(self, label: str) -> Iterator[None]:
        """One undo step for every ``set_knots`` inside; a refusal undoes them all."""
        end_open_session(self.document)
        spin = self.document.begin_spin(label)
        try:
            yield
        except ValueError as exc:
            spin.cancel()
            self.editor.message.emit(f"{label}: {exc}")
            return
        except BaseException:
            spin.cancel()
            raise
        spin.finish()

    def _need_keys(self) -> bool:
        if self.editor.dragging:
            return False
        if not self.editor.selected_keys():
            self.editor.message.emit("select keys first (click, Shift+click or drag a marquee)")
            return False
        return True

    def _edit_each(self, label: str,
                   change: Callable[[tuple[Knot, ...], list[int]], tuple[Knot, ...]],
                   after: Callable[[], object] | None = None) -> bool:
        """``change(knots, indices)`` on every curve with selected keys, then ``after()``, as
        one step; the same keys stay selected."""
        if not self._need_keys():
            return False
        groups = self._by_avar()
        primary = self.editor.selected_knot()
        with self._step(label):
            for avar, sel in groups.items():
                knots = source_knots(self.document, avar)
                new = change(knots, sel)
                if new != knots:
                    self.document.set_knots(avar, new, label)
            if after is not None:
                after()
        self.editor.set_key_selection([(a, i) for a, sel in groups.items() for i in sel], primary)
        return True

    # ------------------------------------------------------------ keys
    def add_key(self, avar: str, time: float, value: float | None) -> int | None:
        """Add a key to ``avar`` at ``time`` (a whole frame while snapping); on the curve
        without changing its shape when ``value`` is None; selects it."""
        t = float(round(time)) if self.editor.snap else float(time)
        end_open_session(self.document)
        try:
            curve = self.document.curve(avar)
            if value is None and isinstance(curve, Spline):
                found = insert_key(curve.knots, t)
                if found is not None:
                    knots, i = found
                    self.document.set_knots(avar, knots, f"Add {avar} knot")
                    self.editor.select_knot(avar, i)
                    return i
            i = self.document.add_knot(avar, t, value)
        except ValueError as exc:
            self.editor.message.emit(str(exc))
            return None
        self.editor.select_knot(avar, i)
        return i

    def insert_key_at_frame(self) -> int | None:
        """S: a key at the current frame on the selected source curve, shape unchanged."""
        avar = self.editor.selected_source()
        if avar is None:
            self.editor.message.emit("select a source curve (its keys are editable) first")
            return None
        if not self.document.is_editable(avar):
            self.editor.message.emit(no_keys_reason(self.document, avar))
            return None
        return self.add_key(avar, float(self.document.frame), None)

    def delete_selected_knot(self) -> bool:
        """Delete every selected key (one undo step); False when none is selected."""
        if self.editor.dragging or not self.editor.selected_keys():
            return False
        groups = self._by_avar()
        n = sum(len(v) for v in groups.values())
        label = (f"Delete {next(iter(groups))} knot" if n == 1 else f"Delete {n} keys")
        with self._step(label):
            for avar, sel in groups.items():
                knots = source_knots(self.document, avar)
                drop = set(sel)
                self.document.set_knots(avar, [k for j, k in enumerate(knots) if j not in drop],
                                        label)
        self.editor.set_key_selection(())
        return True

    def copy_keys(self) -> int:
        """Ctrl+C: remember the selected keys (per curve); returns how many."""
        if not self._need_keys():
            return 0
        self._clipboard = [(avar, tuple(source_knots(self.document, avar)[i] for i in sel))
                           for avar, sel in self._by_avar().items()]
        n = sum(len(k) for _, k in self._clipboard)
        self.editor.message.emit(f"copied {n} keys")
        return n

    def paste_keys(self) -> bool:
        """Ctrl+V: the copied keys at the current frame, on their own curves (or, from one
        curve, on the selected source); one undo step; the pasted keys selected."""
        if not self._clipboard or self.editor.dragging:
            self.editor.message.emit("nothing copied yet (Ctrl+C copies the selected keys)")
            return False
        at = float(round(self.document.frame)) if self.editor.snap else float(self.document.frame)
        start = min(knots[0].time for _, knots in self._clipboard)
        clip = list(self._clipboard)
        target = self.editor.selected_source()
        if len(clip) == 1 and target is not None and self.document.is_editable(target):
            clip = [(target, clip[0][1])]
        pasted: list[Key] = []
        with self._step(f"Paste {sum(len(k) for _, k in clip)} keys"):
            for avar, knots in clip:
                offset = knots[0].time - start
                new, ids = paste_keys(source_knots(self.document, avar), knots, at + offset)
                self.document.set_knots(avar, new)
                pasted += [(avar, i) for i in ids]
        self.editor.set_key_selection(pasted)
        return True

    def nudge(self, frames: float, steps: float) -> bool:
        """Arrow keys: move the selected keys ``frames`` in time and ``steps`` value steps
        (one step: the value axis' minor grid spacing)."""
        step = self.value_step()
        n = len(self.editor.selected_keys())
        return self._edit_each(f"Nudge {n} keys", lambda knots, sel: move_keys(
            knots, sel, frames, steps * step, snap=self.editor.snap))

    def value_step(self) -> float:
        """The value axis' minor tick spacing at the current zoom."""
        view = self.editor.view_box
        _, (y0, y1) = view.viewRange()
        levels = self.editor.plot_item.getAxis("left").tickSpacing(y0, y1,
                                                                    max(view.height(), 1.0))
        return float(levels[-1][0]) if levels else 1.0

    def snap_selection(self) -> bool:
        """Move the selected keys to their nearest whole frames (one undo step)."""
        return self._edit_each("Snap keys to frames", lambda knots, sel: snap_keys(knots, sel))

    def scale_selection(self, time_scale: float, value_scale: float = 1.0,
                        pivot: tuple[float, float] | None = None) -> bool:
        """Scale the selected keys about ``pivot`` (default :meth:`scale_pivot`): 0.8 in
        time plays them 25 % faster; keys never cross or collapse (one undo step)."""
        px, pv = pivot if pivot is not None else self.editor.scale_pivot()
        n = len(self.editor.selected_keys())
        return self._edit_each(f"Scale {n} keys", lambda knots, sel: scale_keys(
            knots, sel, px, pv, time_scale, value_scale, snap=self.editor.snap))

    # -------------------------------------------------------- tangents
    def set_selection_interp(self, interp: Interp) -> bool:
        """Interpolation of the segments after the selected keys (one undo step)."""
        return self._edit_each(f"Set {interp.value} interpolation", lambda knots, sel: tuple(
            k.with_(next_interp=interp) if j in sel else k for j, k in enumerate(knots)))

    def set_selection_tangents(self, kind: str) -> bool:
        """``"auto"`` (OpenUSD's auto-ease) or ``"flat"`` tangents on every selected key."""
        from recipe_editor.core.ts import auto_tangents

        def change(knots: tuple[Knot, ...], sel: list[int]) -> tuple[Knot, ...]:
            out = list(knots)
            for j in sel:
                out[j] = (auto_tangents(out, j) if kind == "auto" else
                          out[j].with_(pre_tan_slope=0.0, post_tan_slope=0.0))
            return tuple(out)

        return self._edit_each("Auto-ease tangents" if kind == "auto" else "Flat tangents",
                               change)

    def break_tangents(self) -> bool:
        """The selected keys' two tangent sides move apart from now on: one undo step, the
        slopes unchanged."""
        if not self._need_keys():
            return False
        keys = self.editor.selected_keys()
        with self._step(f"Break tangents of {len(keys)} key{'' if len(keys) == 1 else 's'}"):
            self.document.set_tangents_broken(keys, True)
        self.editor.message.emit("tangents broken: each side of the selected keys moves alone")
        return True

    def unify_tangents(self) -> bool:
        """Both sides of the selected keys take one slope, their mean, and move together from
        now on (one undo step)."""
        keys = self.editor.selected_keys()

        def change(knots: tuple[Knot, ...], sel: list[int]) -> tuple[Knot, ...]:
            out = list(knots)
            for j in sel:
                s = 0.5 * (out[j].pre_tan_slope + out[j].post_tan_slope)
                out[j] = out[j].with_(pre_tan_slope=s, post_tan_slope=s)
            return tuple(out)

        return self._edit_each(
            f"Unify tangents of {len(keys)} key{'' if len(keys) == 1 else 's'}", change,
            after=lambda: self.document.set_tangents_broken(keys, False))
