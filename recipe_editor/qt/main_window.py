"""The editor's main window: curve editor in the middle, ingredients, 3D view and timeline docked.

One document, many views: the window owns the :class:`~recipe_editor.model.document.Document`
for its whole life (opening a file calls ``document.replace``), every pane listens to
the document's events, and every menu command is a document method.  The window
adds files (open, save, export, the unsaved-changes prompt), undo/redo with the
step named in the Edit menu, the status bar and the remembered dock layout.
"""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from PySide6.QtCore import QByteArray, QSettings, Qt, QTimer
from PySide6.QtGui import QAction, QActionGroup, QCloseEvent, QKeySequence
from PySide6.QtWidgets import (
    QApplication,
    QDialog,
    QDialogButtonBox,
    QDockWidget,
    QFileDialog,
    QLabel,
    QMainWindow,
    QMenu,
    QMessageBox,
    QTextBrowser,
    QToolBar,
    QVBoxLayout,
    QWidget,
)

from recipe_editor.core.ts import Interp
from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.model.document import Document
from recipe_editor.model.events import CurvesChanged, DocumentReplaced, StructureChanged
from recipe_editor.model.files import SavedFiles, is_bundled, load_document
from recipe_editor.model.recovery import RecoveryStore
from recipe_editor.qt.actions import Command, build_menus, shortcut_html, shortcut_rows
from recipe_editor.qt.chain_view import VIEW_PRESETS, ChainView
from recipe_editor.qt.curve_editor import CurveEditor
from recipe_editor.qt.curve_interaction import MOUSE_BINDINGS
from recipe_editor.qt.ingredient_table import IngredientTable
from recipe_editor.qt.timeline import Timeline

SHOT_FILTER = ("Shots and characters (*.json *.usda *.usdc *.usd *.glb *.gltf *.bvh);;"
               "Shot JSON (*.json);;OpenUSD (*.usda *.usdc *.usd);;"
               "Characters: glTF, BVH (*.glb *.gltf *.bvh)")
RECIPE_FILTER = "Recipes (*.json)"
EXPORT_FILTER = "Shot JSON (*.json);;OpenUSD text (*.usda);;OpenUSD binary (*.usdc *.usd)"
#: Bumped when the dock layout changes shape, so an old saved layout is not restored onto it.
LAYOUT_VERSION = 2
DEFAULT_SIZE = (1600, 900)
#: Seconds after the last edit before the crash-recovery copy is written.
RECOVERY_DELAY_MS = 3000
#: During a drag or spin the status bar labels update at most this often (ms).
STATUS_INTERVAL_MS = 150


def _with_shot_suffix(path: str, chosen_filter: str) -> str:
    """``path`` with the extension of the chosen file type when it has none we write."""
    if Path(path).suffix.lower() in (".json", ".usda", ".usdc", ".usd"):
        return path
    kind = ".usda" if "usda" in chosen_filter else ".usdc" if "usdc" in chosen_filter else ".json"
    return path + kind


def _problems_text(problems: list[Problem]) -> str:
    return "\n".join(f"• {p}" for p in problems)


class MainWindow(QMainWindow):
    """The Recipe Editor window on ``document``.

    ``settings`` stores geometry and dock layout (default: the editor's own settings);
    ``restore_layout=False`` starts from the default layout and never saves it
    (screenshots).  ``recovery`` is a
    :class:`~recipe_editor.model.recovery.RecoveryStore` for crash copies, or None.
    """

    def __init__(self, document: Document, *, settings: QSettings | None = None,
                 restore_layout: bool = True, recovery: RecoveryStore | None = None,
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        from recipe_editor.qt.app import make_settings

        self.document = document
        self.settings = settings if settings is not None else make_settings()
        self._persist_layout = restore_layout
        self._recovery = recovery
        self._discard_on_close = False
        self.files = SavedFiles(document)
        self.setObjectName("recipeEditorMainWindow")
        self.setDockOptions(QMainWindow.DockOption.AnimatedDocks
                            | QMainWindow.DockOption.AllowNestedDocks)

        self.curve_editor = CurveEditor(document, self)
        self.setCentralWidget(self.curve_editor)
        self.ingredient_table = IngredientTable(document, self)
        self.chain_view = ChainView(document, self)
        self.timeline = Timeline(document, self)
        self.ingredient_dock = self._dock("Ingredients", "ingredientDock", self.ingredient_table,
                                          Qt.DockWidgetArea.LeftDockWidgetArea)
        self.chain_dock = self._dock("3D View", "chainDock", self.chain_view,
                                     Qt.DockWidgetArea.LeftDockWidgetArea)
        # The 3D view above the table on the left: the curve editor keeps the full height.
        self.splitDockWidget(self.chain_dock, self.ingredient_dock, Qt.Orientation.Vertical)
        self.timeline_dock = self._dock("Timeline", "timelineDock", self.timeline,
                                        Qt.DockWidgetArea.BottomDockWidgetArea)
        self.timeline_dock.setFeatures(QDockWidget.DockWidgetFeature.NoDockWidgetFeatures)
        # A transport bar needs no title: the row of buttons says what it is.
        self.timeline_dock.setTitleBarWidget(QWidget(self.timeline_dock))
        self.setCorner(Qt.Corner.BottomLeftCorner, Qt.DockWidgetArea.LeftDockWidgetArea)

        self._build_status_bar()
        self._build_menus()

        self.ingredient_table.ingredientSelected.connect(self._on_ingredient_selected)
        self.ingredient_table.message.connect(self.show_message)
        self.curve_editor.ingredientRequested.connect(lambda i: self.ingredient_table.select(i))
        self.curve_editor.knotSelectionChanged.connect(self._on_knot_selection)
        self.curve_editor.message.connect(self.show_message)
        self.curve_editor.hovered.connect(self._on_hover)
        self.curve_editor.curveSelected.connect(self._on_curve_selected)
        self.ingredient_table.targetsSelected.connect(self.curve_editor.highlight_curves)
        self.chain_view.message.connect(self.show_message)
        self.chain_view.jointPicked.connect(self.curve_editor.pick_joint)
        self.curve_editor.jointsSelected.connect(self.chain_view.set_picked)
        self.curve_editor.extractRequested.connect(self.open_extraction_dialog)
        subscription = document.events.subscribe(
            curves=self._on_curves, structure=self._on_curves,
            frame=lambda _: self._update_frame_label(),
            dirty=lambda _: self._on_dirty(), document=self._on_document)
        self.destroyed.connect(subscription.disconnect)

        # Mid-drag the status bar follows at a few updates a second, painted at once, off the
        # curve editor's repaint: every label change would repaint the whole bar.
        self._status_pending: dict[str, str] = {}
        self._status_timer = QTimer(self)
        self._status_timer.setSingleShot(True)
        self._status_timer.setInterval(STATUS_INTERVAL_MS)
        self._status_timer.timeout.connect(self._flush_status)

        self._recovery_timer = QTimer(self)
        self._recovery_timer.setSingleShot(True)
        self._recovery_timer.setInterval(RECOVERY_DELAY_MS)
        self._recovery_timer.timeout.connect(self._write_recovery)

        self._on_ingredient_selected(self.ingredient_table.selected()[0])
        self.resize(*DEFAULT_SIZE)
        self._default_sizes()
        self._default_state = self.saveState(LAYOUT_VERSION)
        if restore_layout:
            self._restore_layout()
        self._update_title()
        self._update_undo_actions()
        self._update_frame_label()
        self._update_knot_label()
        self.eval_label.setText("eval —")

    @classmethod
    def open_files(cls, shot_path: str | os.PathLike[str],
                   recipe_path: str | os.PathLike[str] | None = None, *,
                   clip: str | None = None, **kwargs: Any) -> MainWindow:
        """A window on a document read from files (``clip`` of a character file;
        ``LoadError`` / ``ValueError`` escape)."""
        document = load_document(shot_path, recipe_path, clip=clip)
        return cls(document, **kwargs)

    # --------------------------------------------------------------- building
    def _dock(self, title: str, name: str, widget: QWidget, area: Qt.DockWidgetArea) -> QDockWidget:
        dock = QDockWidget(title, self)
        dock.setObjectName(name)
        dock.setWidget(widget)
        dock.setFeatures(QDockWidget.DockWidgetFeature.DockWidgetMovable
                         | QDockWidget.DockWidgetFeature.DockWidgetFloatable
                         | QDockWidget.DockWidgetFeature.DockWidgetClosable)
        self.addDockWidget(area, dock)
        return dock

    def _build_status_bar(self) -> None:
        bar = self.statusBar()
        self.eval_label = QLabel(self)
        self.eval_label.setObjectName("evalLabel")
        self.eval_label.setToolTip("How long the document took to re-evaluate the last edit")
        self.frame_label = QLabel(self)
        self.frame_label.setObjectName("frameLabel")
        self.knot_label = QLabel(self)
        self.knot_label.setObjectName("knotLabel")
        for w, stretch in ((self.knot_label, 0), (self.frame_label, 0), (self.eval_label, 0)):
            w.setMinimumWidth(120)
            bar.addPermanentWidget(w, stretch)

    def commands(self) -> list[Command]:
        """Every menu command, in menu order (menus, shortcuts and Help come from it)."""
        std = QKeySequence.StandardKey
        c = Command
        interp = (("curve", "&Curve Interpolation", Interp.CURVE, "Alt+1"),
                  ("linear", "&Linear Interpolation", Interp.LINEAR, "Alt+2"),
                  ("held", "&Stepped (Held) Interpolation", Interp.HELD, "Alt+3"))
        return [
            c("&File", "open_shot", "Open &Shot…", self.open_shot_dialog, (std.Open,),
              "Open a shot (JSON or OpenUSD)"),
            c("&File", "open_recipe", "Open &Recipe…", self.open_recipe_dialog,
              ("Ctrl+Shift+O",), "Open a recipe (JSON)"),
            c("&File", "save", "&Save Recipe", self.save_recipe, (std.Save,),
              "Save the recipe (a bundled recipe is saved as a copy)", separator_before=True),
            c("&File", "save_as", "Save Recipe &As…", self.save_recipe_as, ("Ctrl+Shift+S",),
              "Save the recipe to a new file"),
            c("&File", "save_shot", "Save S&hot", self.save_shot, ("Ctrl+Alt+S",),
              "Save the shot with its source curves as edited (the recipe re-applies on open)"),
            c("&File", "save_shot_as", "Save Shot As…", self.save_shot_as, (),
              "Save the shot to a new file"),
            c("&File", "export", "&Export Applied Shot…", self.export_shot_dialog, ("Ctrl+E",),
              "Write the shot with every target authored as a spline"),
            c("&File", "extract", "E&xtract Recipe…", self.open_extraction_dialog,
              ("Ctrl+Shift+E",), "Extract scale, offset and shift from example animation",
              separator_before=True),
            c("&File", "quit", "&Quit", self.close, (std.Quit,), "Close the editor",
              separator_before=True),
            c("&Edit", "undo", "&Undo", self.undo, (std.Undo,), "Undo the last step"),
            c("&Edit", "redo", "&Redo", self.redo, ("Ctrl+Shift+Z", "Ctrl+Y"),
              "Redo the last undone step"),
            c("&Edit", "delete", "&Delete Keys", self.delete_selected, ("Del",),
              "Delete the selected keys (in the table: the selected row)", window_only=True,
              separator_before=True),
            c("&Edit", "copy", "&Copy Keys", self.curve_editor.commands.copy_keys, (std.Copy,),
              "Copy the selected keys", window_only=True),
            c("&Edit", "paste", "&Paste Keys", self.paste_keys, (std.Paste,),
              "Paste the copied keys at the current frame (one undo step)", window_only=True),
            c("&Edit", "add_ingredient", "Add &Ingredient", self.ingredient_table.add_ingredient,
              (), "Add an ingredient driven by the first source avar", separator_before=True),
            c("&Key", "insert_key", "&Insert Key", self.insert_key, ("S",),
              "A key at the current frame on the selected source curve; the shape stays",
              window_only=True),
            c("&Key", "snap", "S&nap to Frames", self.toggle_snap, (),
              "Dragging, adding and scaling keys land on whole frames", checkable=True,
              checked=True, separator_before=True),
            c("&Key", "snap_selection", "Snap Selection to Frames",
              lambda: self._key_command(self.curve_editor.commands.snap_selection), (),
              "Move the selected keys to their nearest whole frames"),
            c("&Key", "move_tool", "&Move Keys Tool", lambda: self.set_key_tool("move"), ("W",),
              "Dragging selected keys moves them", window_only=True, checkable=True,
              checked=True, separator_before=True),
            c("&Key", "scale_tool", "Scale Keys &Tool", lambda: self.set_key_tool("scale"),
              ("R",), "Dragging a selected key scales the selection about the pivot",
              window_only=True, checkable=True),
            c("&Key", "scale_keys", "Scale Keys…", self.scale_keys_dialog, ("Ctrl+Alt+R",),
              "Scale the selected keys in time and value by numbers (retime a motion)"),
            c("&Key", "pivot_first", "Pivot on First Selected Key", self.toggle_pivot, (),
              "Scale about the selection's first key instead of the current frame",
              checkable=True),
            # Like the Graph Editor's tangent buttons: on every selected key, one undo step
            # each. The keys follow Maya's: the interpolation of the segment after the key.
            *(c("&Key", f"interp_{name}", text, functools.partial(self.set_selected_interp, mode),
                (keys,), "Interpolation of the segments after the selected keys",
                separator_before=name == "curve")
              for name, text, mode, keys in interp),
            c("&Key", "auto_tangents", "&Auto-Ease Tangents", self.auto_ease_selected,
              ("Alt+4",), "Tangents as OpenUSD's auto-ease gives them (Maya's auto ease)",
              separator_before=True),
            c("&Key", "flat_tangents", "&Flat Tangents", self.flatten_selected, ("Alt+5",),
              "Zero slope on both sides of the selected keys"),
            c("&Key", "break_tangents", "&Break Tangents",
              lambda: self._key_command(self.curve_editor.commands.break_tangents), ("Alt+6",),
              "Each side of the selected keys' tangents moves alone"),
            c("&Key", "unify_tangents", "&Unify Tangents",
              lambda: self._key_command(self.curve_editor.commands.unify_tangents), ("Alt+7",),
              "Both sides of the selected keys take one slope and move together"),
            c("&View", "frame_selection", "&Frame Selection", self.curve_editor.frame_selection,
              ("F",), "Fit the curve editor to the selected keys or curve (else everything)",
              window_only=True),
            c("&View", "frame_all", "Frame &All", self.curve_editor.frame_all, ("A",),
              "Fit the curve editor to every visible curve", window_only=True),
            c("&View", "isolate", "&Isolate Selected Curves", self.curve_editor.isolate_selected,
              ("Ctrl+I",), "Show only the selected curves"),
            c("&View", "show_all", "Show All &Curves", self.curve_editor.show_all_curves,
              ("Ctrl+Shift+I",), "End an isolate"),
            *(c("&View", f"view_{name}", f"3D View: {name.title()}",
                functools.partial(self.chain_view.set_view, name), (f"Ctrl+{n}",),
                f"Put the 3D camera at the {name} view", separator_before=n == 1)
              for n, name in enumerate(VIEW_PRESETS, start=1)),
            c("&View", "play", "&Play / Pause", self.timeline.toggle_play, ("Space",),
              "Play or pause the shot", window_only=True, separator_before=True),
            c("&Help", "getting_started", "&Getting Started", self.show_getting_started, (),
              "The editor in five minutes"),
            c("&Help", "shortcuts", "&Keyboard Shortcuts", self.show_shortcuts, ("F1",),
              "Every command and its keys"),
        ]

    def _build_menus(self) -> None:
        self.menus: dict[str, QMenu] = {}
        self.action_map = build_menus(self, [c for c in self.commands() if c.menu != "&Help"],
                                   self.menus)
        view_menu = self.menus["&View"]
        view_menu.addSeparator()
        for dock in (self.ingredient_dock, self.chain_dock, self.timeline_dock):
            view_menu.addAction(dock.toggleViewAction())
        view_menu.addSeparator()
        self.action_map.update(build_menus(self, [
            Command("&View", "reset_layout", "&Reset Layout", self.reset_layout,
                    tip="Put every pane back where it starts")], self.menus))
        self.action_map.update(build_menus(
            self, [c for c in self.commands() if c.menu == "&Help"], self.menus))
        a = self.action_map
        self.undo_action, self.redo_action = a["undo"], a["redo"]
        self.auto_tangents_action = a["auto_tangents"]
        self.flat_tangents_action = a["flat_tangents"]
        self.interp_actions: dict[Interp, QAction] = {
            Interp.CURVE: a["interp_curve"], Interp.LINEAR: a["interp_linear"],
            Interp.HELD: a["interp_held"]}
        tools = QActionGroup(self)
        for name in ("move_tool", "scale_tool"):
            tools.addAction(a[name])
        bar = QToolBar("Keys", self)
        bar.setObjectName("keysToolBar")
        bar.setMovable(False)
        for name, short in (("snap", "Snap"), ("move_tool", "Move (W)"),
                            ("scale_tool", "Scale (R)"), ("frame_selection", "Frame (F)"),
                            ("insert_key", "Key (S)")):
            a[name].setIconText(short)
            bar.addAction(a[name])
        self.addToolBar(bar)
        self.key_toolbar = bar

    def shortcut_rows(self) -> list[tuple[str, str, str, str]]:
        """``(menu, command, keys, tip)`` of every menu command with keys, from the actions."""
        return shortcut_rows(self.menus)

    def _text_dialog(self, name: str, title: str, html: str) -> QDialog:
        dialog = QDialog(self)
        dialog.setObjectName(name)
        dialog.setWindowTitle(title)
        text = QTextBrowser(dialog)
        text.setObjectName(f"{name}Text")
        text.setHtml(html)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close, dialog)
        buttons.rejected.connect(dialog.reject)
        lay = QVBoxLayout(dialog)
        lay.addWidget(text)
        lay.addWidget(buttons)
        dialog.resize(720, 620)
        dialog.show()
        return dialog

    def show_getting_started(self) -> QDialog:
        """Help > Getting Started."""
        from recipe_editor.qt.help import GETTING_STARTED

        return self._text_dialog("gettingStartedDialog", "Getting started", GETTING_STARTED)

    def show_shortcuts(self) -> QDialog:
        """Help > Keyboard Shortcuts: every command with keys, read from the actions."""
        dialog = self._text_dialog("shortcutsDialog", "Keyboard shortcuts",
                                   shortcut_html(self.shortcut_rows(), MOUSE_BINDINGS))
        text = dialog.findChild(QTextBrowser)
        if text is not None:
            text.setObjectName("shortcutsText")
        return dialog

    # ------------------------------------------------------------------ layout
    def _restore_layout(self) -> None:
        geometry = self.settings.value("window/geometry")
        state = self.settings.value("window/state")
        if isinstance(geometry, QByteArray | bytes):
            self.restoreGeometry(QByteArray(geometry))
        if isinstance(state, QByteArray | bytes):
            self.restoreState(QByteArray(state), LAYOUT_VERSION)
        splitter = self.settings.value("window/curve_splitter")
        if isinstance(splitter, QByteArray | bytes):
            self.curve_editor.splitter.restoreState(QByteArray(splitter))

    def save_layout(self) -> None:
        """Remember geometry and dock layout in the settings."""
        if not self._persist_layout:
            return
        self.settings.setValue("window/geometry", self.saveGeometry())
        self.settings.setValue("window/state", self.saveState(LAYOUT_VERSION))
        self.settings.setValue("window/curve_splitter", self.curve_editor.splitter.saveState())
        self.settings.sync()

    def reset_layout(self) -> None:
        """Put every dock back where it starts."""
        self.restoreState(self._default_state, LAYOUT_VERSION)
        for dock in (self.ingredient_dock, self.chain_dock, self.timeline_dock):
            dock.show()
        self._default_sizes()

    def _default_sizes(self) -> None:
        self.resizeDocks([self.chain_dock], [540], Qt.Orientation.Horizontal)
        self.resizeDocks([self.chain_dock, self.ingredient_dock], [380, 420],
                         Qt.Orientation.Vertical)
        self.resizeDocks([self.timeline_dock], [40], Qt.Orientation.Vertical)

    # ------------------------------------------------------------------ events
    def _on_curves(self, event: CurvesChanged | StructureChanged) -> None:
        text = f"eval {event.elapsed_ms:.1f} ms"
        if event.phase == "changing":
            self._defer_status("eval", text)
            return
        self._set_status("eval", text)
        self._update_undo_actions()
        self._schedule_recovery()

    def _on_dirty(self) -> None:
        self._update_title()
        self._update_undo_actions()
        self._schedule_recovery()

    def _on_document(self, event: DocumentReplaced) -> None:
        self._set_status("eval", f"eval {event.elapsed_ms:.1f} ms")
        self._update_title()
        self._update_undo_actions()
        self._update_frame_label()
        self._on_ingredient_selected(self.ingredient_table.selected()[0])

    def _on_hover(self, text: str) -> None:
        if text:
            self.statusBar().showMessage(text, 3000)
        else:
            self.statusBar().clearMessage()

    def _on_curve_selected(self, avar: str) -> None:
        """A curve clicked: its target row (or its ingredient, for a source) is selected."""
        for i, ing in enumerate(self.document.recipe.ingredients):
            for j, t in enumerate(ing.targets):
                if t.avar == avar:
                    self.ingredient_table.select(i, j)
                    return

    def _on_ingredient_selected(self, index: int) -> None:
        self.curve_editor.set_ingredient(index if index >= 0 else None)
        self.chain_view.set_ingredient(index if index >= 0 else None)

    def _update_title(self) -> None:
        doc = self.document
        source = doc.shot.metadata.get("source") if isinstance(doc.shot.metadata, dict) else None
        if doc.shot_path:
            shot = Path(doc.shot_path).name
        elif isinstance(source, dict) and isinstance(source.get("file"), str):
            # A clip of a character file: the file and the clip (Save Shot asks where).
            clip = source.get("clip")
            shot = Path(source["file"]).name + (f" ({clip})" if isinstance(clip, str) else "")
        else:
            shot = "untitled shot"
        recipe = Path(doc.recipe_path).name if doc.recipe_path else f"{doc.recipe.name} (unsaved)"
        self.setWindowTitle(f"{shot} · {recipe}[*]")
        self.setWindowModified(self.is_modified())

    def _update_undo_actions(self) -> None:
        doc = self.document
        self.undo_action.setEnabled(doc.can_undo or doc.session is not None)
        self.redo_action.setEnabled(doc.can_redo)
        self.undo_action.setText(f"&Undo {doc.undo_text}" if doc.undo_text else "&Undo")
        self.redo_action.setText(f"&Redo {doc.redo_text}" if doc.redo_text else "&Redo")
        self.setWindowModified(self.is_modified())

    def _update_frame_label(self) -> None:
        self.frame_label.setText(f"frame {self.document.frame:g}")

    def _knot_text(self) -> str:
        info = self.curve_editor.selected_knot_info()
        if info is None:
            return "no knot selected"
        avar, i, t, v = info
        return f"{avar} knot {i}: t {t:.2f}  v {v:.3f}"

    def _update_knot_label(self) -> None:
        self._set_status("knot", self._knot_text())

    def _on_knot_selection(self) -> None:
        if self.curve_editor.dragging:
            self._defer_status("knot", self._knot_text())
        else:
            self._update_knot_label()

    def _status_label(self, key: str) -> QLabel:
        return {"eval": self.eval_label, "knot": self.knot_label}[key]

    def _set_status(self, key: str, text: str) -> None:
        """Show ``text`` now (a deferred older text for the same label is dropped)."""
        self._status_pending.pop(key, None)
        if not self._status_pending:
            self._status_timer.stop()
        self._status_label(key).setText(text)

    def _defer_status(self, key: str, text: str) -> None:
        self._status_pending[key] = text
        if not self._status_timer.isActive():
            self._status_timer.start()

    def _flush_status(self) -> None:
        pending, self._status_pending = self._status_pending, {}
        for key, text in pending.items():
            self._status_label(key).setText(text)
        if pending:
            self.statusBar().repaint()

    def show_message(self, text: str) -> None:
        """A transient status-bar message."""
        self.statusBar().showMessage(text, 6000)

    # ------------------------------------------------------------------- edits
    def commit_pending(self) -> None:
        """End any spinner or drag session so a command sees a settled document."""
        self.curve_editor.cancel_drag()
        self.ingredient_table.commit_pending()
        session = self.document.session
        if session is not None:
            session.finish()

    def undo(self) -> None:
        """Undo the last step (an open spin session is committed first, then undone);
        during a knot drag it only cancels the drag."""
        if self.curve_editor.cancel_drag():
            return
        self.commit_pending()
        self.document.undo()
        self._update_undo_actions()

    def redo(self) -> None:
        """Redo the last undone step."""
        self.commit_pending()
        self.document.redo()
        self._update_undo_actions()

    def delete_selected(self) -> None:
        """Delete: the selected keys in the curve editor, or the table's selected row
        when the table has focus."""
        focus = QApplication.focusWidget()
        if focus is not None and self.ingredient_table.isAncestorOf(focus):
            self.ingredient_table.remove_action.trigger()
            return
        self.commit_pending()
        self.curve_editor.commands.delete_selected_knot()

    def _key_command(self, command: Callable[[], object]) -> None:
        self.commit_pending()
        command()

    def set_selected_interp(self, interp: Interp) -> None:
        """Interpolation of the segments after the selected keys (one undo step)."""
        self._key_command(lambda: self.curve_editor.commands.set_selection_interp(interp))

    def auto_ease_selected(self) -> None:
        """Ts's auto-ease tangents on the selected keys (one undo step)."""
        self._key_command(lambda: self.curve_editor.commands.set_selection_tangents("auto"))

    def flatten_selected(self) -> None:
        """Zero both tangent slopes of the selected keys (one undo step)."""
        self._key_command(lambda: self.curve_editor.commands.set_selection_tangents("flat"))

    def insert_key(self) -> None:
        """S: a key at the current frame on the selected source curve."""
        self._key_command(self.curve_editor.commands.insert_key_at_frame)

    def paste_keys(self) -> None:
        """Ctrl+V: the copied keys at the current frame."""
        self._key_command(self.curve_editor.commands.paste_keys)

    def toggle_snap(self) -> None:
        """Key > Snap to Frames follows its check mark."""
        self.curve_editor.snap = self.action_map["snap"].isChecked()

    def toggle_pivot(self) -> None:
        """Key > Pivot on First Selected Key follows its check mark."""
        self.curve_editor.pivot = "first" if self.action_map["pivot_first"].isChecked() \
            else "frame"

    def set_key_tool(self, tool: str) -> None:
        """``"move"`` (W) or ``"scale"`` (R): what dragging selected keys does."""
        self.curve_editor.interaction.scale_tool = tool == "scale"
        self.action_map["scale_tool" if tool == "scale" else "move_tool"].setChecked(True)

    def scale_keys_dialog(self) -> QDialog | None:
        """Key > Scale Keys…: time and value scale of the selected keys by numbers."""
        from recipe_editor.qt.scale_dialog import ScaleKeysDialog

        if not self.curve_editor.selected_keys():
            self.show_message("select keys first (click, Shift+click or drag a marquee)")
            return None
        self.commit_pending()
        dialog = ScaleKeysDialog(self.curve_editor, self)
        dialog.open()
        return dialog

    def open_extraction_dialog(self) -> Any:
        """Show the extraction dialog (modal), its source and targets those the Curves
        list's selection gives (:meth:`CurveEditor.extraction_selection`), else the first
        ingredient's; returns it after it closes."""
        from recipe_editor.qt.extraction_dialog import ExtractionDialog

        self.commit_pending()
        dialog = ExtractionDialog(self.document, self,
                                  selection=self.curve_editor.extraction_selection())
        self._show_modal(dialog)
        return dialog

    # ------------------------------------------------------------------- files
    def is_modified(self) -> bool:
        """Unsaved changes (see :class:`~recipe_editor.model.files.SavedFiles`)."""
        return self.files.modified

    def _after_save(self) -> None:
        if not self.files.modified and self._recovery is not None:
            self._recovery.clear()
        self._update_title()

    def _show_load_error(self, what: str, path: str, problems: list[Problem]) -> None:
        box = QMessageBox(QMessageBox.Icon.Critical, f"Could not open {what}",
                          f"{Path(path).name} could not be opened; the current document is "
                          "unchanged.", QMessageBox.StandardButton.Ok, self)
        box.setObjectName("loadErrorBox")
        box.setInformativeText(_problems_text(problems))
        box.setDetailedText("\n".join(str(p) for p in problems))
        self._show_modal(box)

    def _show_modal(self, box: QDialog) -> int:
        return box.exec()

    def open_shot(self, path: str | os.PathLike[str], clip: str | None = None) -> bool:
        """Open a shot, or a clip of a character file (``clip``, else the one the animator
        picks when the file has several), keeping the recipe when it fits, else the one the
        shot asks for; on failure shows the problems and leaves the document untouched."""
        from recipe_editor.model.files import OpenCancelled

        path = str(path)
        self.commit_pending()
        try:
            note = self.files.open_shot(path, clip=clip, choose=self._choose_clip)
        except OpenCancelled:
            return False
        except LoadError as exc:
            self._show_load_error("the shot", path, exc.problems)
            return False
        self._update_title()
        self.show_message(note or f"opened {Path(path).name}")
        return True

    def _choose_clip(self, file_name: str, clips: list[str]) -> str | None:
        """Ask which clip of a character file to open; None when the animator cancels."""
        from PySide6.QtWidgets import QInputDialog

        dialog = QInputDialog(self)
        dialog.setObjectName("clipChooser")
        dialog.setWindowTitle("Open clip")
        dialog.setLabelText(f"{file_name} has {len(clips)} clips. Open which one?")
        dialog.setComboBoxItems(clips)
        dialog.setComboBoxEditable(False)
        if not self._show_modal(dialog):  # 0: rejected
            return None
        return dialog.textValue()

    def open_recipe(self, path: str | os.PathLike[str]) -> bool:
        """Open a recipe onto the current shot; failure shows the problems, changes nothing."""
        path = str(path)
        self.commit_pending()
        try:
            self.files.open_recipe(path)
        except LoadError as exc:
            self._show_load_error("the recipe", path, exc.problems)
            return False
        self._update_title()
        self.show_message(f"opened {Path(path).name}")
        return True

    def save_recipe(self) -> bool:
        """Save the recipe to its file (asks for one when it has none)."""
        path = self.document.recipe_path
        if not path or is_bundled(path):
            # The bundled examples stay pristine: saving them asks where to put a copy.
            return self.save_recipe_as()
        return self.save_recipe_to(path)

    def save_recipe_as(self) -> bool:
        """Ask for a file and save the recipe there."""
        start = self.document.recipe_path or f"{self.document.recipe.name}.json"
        path, _ = QFileDialog.getSaveFileName(self, "Save recipe as", start, RECIPE_FILTER)
        if not path:
            return False
        if not path.lower().endswith(".json"):
            path += ".json"
        return self.save_recipe_to(path)

    def save_recipe_to(self, path: str | os.PathLike[str]) -> bool:
        """Write the recipe JSON to ``path`` (atomically); True on success."""
        path = str(path)
        if not self._write("Could not save the recipe", path,
                           lambda: self.files.save_recipe(path)):
            return False
        self._after_save()
        self.show_message(f"saved {Path(path).name}")
        return True

    def _write(self, title: str, path: str, write: Any) -> bool:
        """Settle the document, then ``write()``; a failure is shown under ``title`` (every
        problem a loader-style refusal names, else the error) and gives False."""
        self.commit_pending()
        try:
            write()
        except LoadError as exc:
            QMessageBox.critical(self, title, _problems_text(exc.problems))
            return False
        except Exception as exc:  # a failed save must never take the editor down
            QMessageBox.critical(self, title, f"{path}: {exc}")
            return False
        return True

    def save_shot(self) -> bool:
        """Save the shot, source curves as edited, to its file (asks for one when it has
        none or is a bundled example)."""
        path = self.document.shot_path
        if not path or is_bundled(path):
            return self.save_shot_as()
        return self.save_shot_to(path)

    def save_shot_as(self) -> bool:
        """Ask for a file and save the shot there (JSON or USD by extension)."""
        doc = self.document
        start = Path(doc.shot_path).name if doc.shot_path and is_bundled(doc.shot_path) \
            else doc.shot_path or "shot.json"
        path, chosen = QFileDialog.getSaveFileName(self, "Save shot as", start, EXPORT_FILTER)
        if not path:
            return False
        return self.save_shot_to(_with_shot_suffix(path, chosen))

    def save_shot_to(self, path: str | os.PathLike[str]) -> bool:
        """Write the shot to ``path`` (atomically), naming the recipe it goes with, so that
        opening it again brings the same recipe; True on success."""
        path = str(path)
        if not self._write("Could not save the shot", path, lambda: self.files.save_shot(path)):
            return False
        self._after_save()
        self.show_message(f"saved {Path(path).name}")
        return True

    def export_shot_dialog(self) -> bool:
        """Ask for a file and export the applied shot there (JSON or USD by extension)."""
        doc = self.document
        start = doc.shot_path or "shot.json"
        stem = Path(start).with_suffix("")
        path, chosen = QFileDialog.getSaveFileName(self, "Export applied shot",
                                                   f"{stem}_applied.json", EXPORT_FILTER)
        if not path:
            return False
        return self.export_shot_to(_with_shot_suffix(path, chosen))

    def export_shot_to(self, path: str | os.PathLike[str]) -> bool:
        """Write ``document.applied_shot()`` to ``path``; the shot's edits count as saved."""
        path = str(path)
        if not self._write("Could not export the shot", path,
                           lambda: self.files.export_shot(path)):
            return False
        self._after_save()
        self.show_message(f"exported {Path(path).name}")
        return True

    def open_shot_dialog(self) -> bool:
        """Ask for a shot file and open it (after offering to save unsaved changes)."""
        if not self.maybe_save():
            return False
        start = str(Path(self.document.shot_path).parent) if self.document.shot_path else ""
        path, _ = QFileDialog.getOpenFileName(self, "Open shot", start, SHOT_FILTER)
        return bool(path) and self.open_shot(path)

    def open_recipe_dialog(self) -> bool:
        """Ask for a recipe file and open it (after offering to save unsaved changes)."""
        if not self.maybe_save():
            return False
        start = str(Path(self.document.recipe_path).parent) if self.document.recipe_path else ""
        path, _ = QFileDialog.getOpenFileName(self, "Open recipe", start, RECIPE_FILTER)
        return bool(path) and self.open_recipe(path)

    def maybe_save(self) -> bool:
        """With unsaved changes, ask Save / Discard / Cancel; True when it is fine to go on."""
        self.commit_pending()
        if not self.is_modified():
            return True
        what = self.files.unsaved_parts()
        box = QMessageBox(QMessageBox.Icon.Warning, "Unsaved changes",
                          f"Save the changes to {' and '.join(what) or 'the document'}?",
                          QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Discard
                          | QMessageBox.StandardButton.Cancel, self)
        box.setObjectName("unsavedChangesBox")
        box.setInformativeText("The shot is saved with its source curves as edited; "
                               "File > Export Applied Shot also writes every target.")
        box.setDefaultButton(QMessageBox.StandardButton.Save)
        answer = self._show_modal(box)
        if answer == QMessageBox.StandardButton.Cancel:
            return False
        if answer == QMessageBox.StandardButton.Discard:
            return True
        if ("the recipe" in what) and not self.save_recipe():
            return False
        return not self.files.shot_modified or self.save_shot()

    # ------------------------------------------------------------- recovery
    def _schedule_recovery(self) -> None:
        if self._recovery is not None and self.is_modified():
            self._recovery_timer.start()

    def _write_recovery(self) -> None:
        doc = self.document
        if self._recovery is None or doc.session is not None or not self.is_modified():
            return
        try:
            self._recovery.write(doc.shot, doc.recipe, doc.shot_path, doc.recipe_path)
        except OSError as exc:
            self.show_message(f"could not write the recovery copy: {exc}")

    def offer_recovery(self) -> bool:
        """If an editor died with unsaved work, offer to restore it; True when restored."""
        from recipe_editor.model.recovery import load_recovery

        if self._recovery is None:
            return False
        for path in self._recovery.orphans():
            try:
                found = load_recovery(path)
            except LoadError:
                path.unlink(missing_ok=True)
                continue
            when = time.strftime("%Y-%m-%d %H:%M", time.localtime(found.saved_at))
            names = " · ".join(Path(p).name for p in (found.shot_path, found.recipe_path) if p)
            box = QMessageBox(QMessageBox.Icon.Question, "Restore unsaved work?",
                              f"An editor closed unexpectedly at {when} with unsaved changes"
                              f"{' to ' + names if names else ''}. Restore them?",
                              QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.Discard,
                              self)
            box.setObjectName("recoveryBox")
            answer = self._show_modal(box)
            if answer == QMessageBox.StandardButton.Yes:
                try:
                    self.document.replace(shot=found.shot, recipe=found.recipe,
                                          shot_path=found.shot_path,
                                          recipe_path=found.recipe_path)
                except ValueError as exc:
                    self.show_message(f"could not restore: {exc}")
                    return False
                path.unlink(missing_ok=True)
                # The restored work is unsaved: keep the window marked modified.
                self.files.forget()
                self._update_title()
                self._schedule_recovery()
                return True
            path.unlink(missing_ok=True)
        return False

    def grab_window(self) -> Any:
        """The whole window as a QPixmap (the 3D view included)."""
        return self.grab()

    # ----------------------------------------------------------------- closing
    def close_without_saving(self) -> None:
        """Close and drop unsaved changes, without asking."""
        self._discard_on_close = True
        self.close()

    def closeEvent(self, event: QCloseEvent) -> None:
        if not self._discard_on_close and not self.maybe_save():
            event.ignore()
            return
        self.save_layout()
        self._recovery_timer.stop()
        if self._recovery is not None:
            self._recovery.clear()
        self.chain_view.shutdown()
        event.accept()

