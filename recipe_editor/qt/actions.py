"""The window's commands as one list: menus, shortcuts and the Help listing come from it.

Each :class:`Command` names its menu, text, slot, keys and tip; :func:`build_menus`
makes one ``QAction`` per command and fills the menu bar in list order, and
:func:`shortcut_rows` reads the keys back from the actions themselves, so the Help
menu's listing cannot drift from what the keys do.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from html import escape

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMainWindow, QMenu

Keys = tuple[QKeySequence.StandardKey | str, ...]


@dataclass(frozen=True)
class Command:
    """One menu command: ``name`` is its key in the window's ``actions``."""

    menu: str
    name: str
    text: str
    slot: Callable[[], object]
    keys: Keys = ()
    tip: str = ""
    #: Single keys (F, S, Space, Delete, arrows) must not fire while a field is typed into.
    window_only: bool = False
    checkable: bool = False
    checked: bool = False
    separator_before: bool = False


def _sequence(key: QKeySequence.StandardKey | str) -> QKeySequence:
    return QKeySequence(key)


def build_menus(window: QMainWindow, commands: Sequence[Command],
                menus: dict[str, QMenu] | None = None) -> dict[str, QAction]:
    """One QAction per command, added to the window (so its keys work everywhere in it)
    and to its menu, created in first-use order; returns ``{name: action}``."""
    menus = {} if menus is None else menus
    actions: dict[str, QAction] = {}
    for c in commands:
        action = QAction(c.text, window)
        action.setObjectName(f"{c.name}Action")
        if c.keys:
            action.setShortcuts([_sequence(k) for k in c.keys])
        if c.tip:
            action.setStatusTip(c.tip)
            action.setToolTip(c.tip)
        if c.checkable:
            action.setCheckable(True)
            action.setChecked(c.checked)
        if c.window_only:
            action.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
        slot = c.slot
        action.triggered.connect(lambda *_, slot=slot: slot())
        window.addAction(action)
        menu = menus.get(c.menu)
        if menu is None:
            menu = window.menuBar().addMenu(c.menu)
            menus[c.menu] = menu
        if c.separator_before:
            menu.addSeparator()
        menu.addAction(action)
        actions[c.name] = action
    return actions


def shortcut_rows(menus: dict[str, QMenu]) -> list[tuple[str, str, str, str]]:
    """``(menu, command, keys, tip)`` for every action in ``menus`` that has keys, read
    from the actions (native text, e.g. ``Ctrl+Shift+Z, Ctrl+Y``)."""
    rows = []
    for title, menu in menus.items():
        for action in menu.actions():
            keys = action.shortcuts()
            if action.isSeparator() or not keys:
                continue
            text = action.text().replace("&", "").rstrip("…").strip()
            shown = ", ".join(k.toString(QKeySequence.SequenceFormat.NativeText) for k in keys)
            rows.append((title.replace("&", ""), text, shown, action.statusTip()))
    return rows


def shortcut_html(rows: Sequence[tuple[str, str, str, str]],
                  mouse: Sequence[tuple[str, str]] = ()) -> str:
    """The shortcut listing as an HTML table (keys, then mouse bindings)."""
    out = ["<table cellspacing='0' cellpadding='3'>"]
    menu = None
    for title, text, keys, tip in rows:
        if title != menu:
            menu = title
            out.append(f"<tr><td colspan='3'><b>{escape(title)}</b></td></tr>")
        out.append(f"<tr><td>{escape(keys)}</td><td>{escape(text)}</td>"
                   f"<td style='color:#9a9a9a'>{escape(tip)}</td></tr>")
    if mouse:
        out.append("<tr><td colspan='3'><b>Curve editor (mouse and keys)</b></td></tr>")
        for keys, what in mouse:
            out.append(f"<tr><td>{escape(keys)}</td><td colspan='2'>{escape(what)}</td></tr>")
    out.append("</table>")
    return "".join(out)
