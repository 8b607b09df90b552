"""The curve editor's Curves list: every avar of the shot under its joint, the rig's
hierarchy top to bottom.

One row per joint that has avars (depth first down the rig, indented by its depth),
its avars below it by channel (``tx ty tz rx ry rz``).  Channels that do not move in the shot are
left out unless "Static" is ticked; the filter box keeps the rows whose names hold
every word typed.  Selecting rows (Shift and Ctrl for several, or picking joints in the
3D view) is what the curve editor shows next to the recipe's curves; a row's tick says
its curve is drawn, and unticking hides it.  The list only presents: the curve editor
decides what is drawn and tells it (:meth:`CurveList.show_rows`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from PySide6.QtCore import (
    QItemSelectionModel,
    QModelIndex,
    QPersistentModelIndex,
    QPoint,
    QRect,
    Qt,
    Signal,
)
from PySide6.QtGui import QColor, QIcon, QPixmap
from PySide6.QtWidgets import (
    QAbstractItemView,
    QCheckBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QStyledItemDelegate,
    QStyleOptionViewItem,
    QTreeWidget,
    QTreeWidgetItem,
    QVBoxLayout,
    QWidget,
)

from recipe_editor.model.hierarchy import JointGroup, channel_of, joint_of
from recipe_editor.qt import theme

#: Item data: the avar of an avar row, the joint of a joint row, the depth to indent by.
ROLE_AVAR = Qt.ItemDataRole.UserRole
ROLE_JOINT = Qt.ItemDataRole.UserRole + 1
ROLE_DEPTH = Qt.ItemDataRole.UserRole + 2
#: Item data: the colour an avar row's swatch shows (None: not drawn).
ROLE_SWATCH = Qt.ItemDataRole.UserRole + 3
#: Pixels a joint row is indented per level below the shallowest joint (at most MAX_INDENT).
INDENT = 7
MAX_INDENT = 10

Index = QModelIndex | QPersistentModelIndex


def swatch(color: QColor | None) -> QIcon:
    """A 12 px square of ``color`` (the curve's pen); transparent for a curve not drawn."""
    pm = QPixmap(12, 12)
    pm.fill(color if color is not None else QColor(0, 0, 0, 0))
    return QIcon(pm)


class _DepthDelegate(QStyledItemDelegate):
    """Indents each row by its joint's depth: the list is flat, the hierarchy shows in the
    indentation (the check box, drawn and clicked in the same moved rectangle, with it)."""

    def initStyleOption(self, option: QStyleOptionViewItem, index: Index) -> None:
        super().initStyleOption(option, index)
        depth = index.data(ROLE_DEPTH)
        if isinstance(depth, int) and depth:
            option.rect.adjust(min(depth, MAX_INDENT) * INDENT, 0, 0, 0)  # type: ignore[attr-defined]


class CurveList(QWidget):
    """The Curves list (see the module docstring)."""

    #: The animator changed which rows are selected.
    selectionChanged = Signal()
    #: The animator ticked (True) or unticked (False) an avar's row.
    checkChanged = Signal(str, bool)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.title = QLabel("Curves", self)
        self.title.setObjectName("curveListTitle")
        self.title.setWordWrap(True)
        self.title.setStyleSheet("color: #9a9a9a; padding: 2px 4px;")
        self.filter_edit = QLineEdit(self)
        self.filter_edit.setObjectName("curveFilter")
        self.filter_edit.setPlaceholderText("Filter: Tail .rz")
        self.filter_edit.setClearButtonEnabled(True)
        self.filter_edit.setToolTip("Keep the joints and avars whose names hold every word "
                                    "typed (Tail .rz: the tail's Z rotations; a joint's "
                                    "name keeps all its avars)")
        self.filter_edit.textChanged.connect(lambda _: self._apply_filter())
        self.static_box = QCheckBox("Static", self)
        self.static_box.setObjectName("showStatic")
        self.static_box.setToolTip("Also list the channels that do not move in this shot")
        self.static_box.toggled.connect(self._on_static_toggled)
        self.tree = QTreeWidget(self)
        self.tree.setObjectName("curveList")
        self.tree.setHeaderHidden(True)
        self.tree.setColumnCount(1)
        self.tree.setUniformRowHeights(True)
        self.tree.setIndentation(12)
        self.tree.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.tree.setContextMenuPolicy(Qt.ContextMenuPolicy.CustomContextMenu)
        self.tree.setItemDelegate(_DepthDelegate(self.tree))
        self.tree.setToolTip("Select joints or avars to show their curves (Shift, Ctrl: "
                             "several; or click a joint in the 3D view); untick a curve to "
                             "hide it; right-click to isolate or extract a recipe")
        theme.show_check_boxes(self.tree)
        self.tree.itemSelectionChanged.connect(self._on_selection)
        self.tree.itemChanged.connect(self._on_item_changed)

        row = QHBoxLayout()
        row.setContentsMargins(0, 0, 0, 0)
        row.setSpacing(4)
        row.addWidget(self.filter_edit, 1)
        row.addWidget(self.static_box)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(2)
        lay.addWidget(self.title)
        lay.addLayout(row)
        lay.addWidget(self.tree)

        self._groups: list[JointGroup] = []
        self._static: set[str] = set()
        self._drawn: set[str] = set()
        self._joint_items: dict[str, QTreeWidgetItem] = {}
        self._avar_items: dict[str, QTreeWidgetItem] = {}
        self._quiet = False
        self._last_joints: set[str] = set()

    # ---------------------------------------------------------------- rows
    def set_avars(self, groups: list[JointGroup], static: Iterable[str]) -> None:
        """List ``groups`` (joints in hierarchy order, each with its avars); ``static`` are
        the avars that do not move.  The selection is kept where its rows still are."""
        names = [(g.joint, g.avars) for g in groups]
        if names == [(g.joint, g.avars) for g in self._groups]:
            self.set_static(static)
            return
        chosen_avars, chosen_joints = set(self.selected_avar_rows()), set(self.selected_joints())
        self._quiet = True
        self.tree.blockSignals(True)
        self.tree.clear()
        self._joint_items.clear()
        self._avar_items.clear()
        self._groups = list(groups)
        self._static = set(static)
        base = min((g.depth for g in groups if g.in_rig), default=0)
        items = []
        for g in groups:
            depth = max(g.depth - base, 0) if g.in_rig else 0
            joint = QTreeWidgetItem([g.joint])
            joint.setData(0, ROLE_JOINT, g.joint)
            joint.setData(0, ROLE_DEPTH, depth)
            joint.setFlags(Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable)
            joint.setForeground(0, theme.DIM_TEXT.lighter(125))
            joint.setToolTip(0, f"joint {g.joint}: select it to show its curves"
                             if g.in_rig else f"{g.joint} (no joint of the rig)")
            for avar in g.avars:
                # Under its joint an avar is named by its channel (the row above says whose).
                short = channel_of(avar) if joint_of(avar) == g.joint and "." in avar else avar
                child = QTreeWidgetItem([short])
                child.setToolTip(0, avar)
                child.setData(0, ROLE_AVAR, avar)
                child.setData(0, ROLE_DEPTH, depth)
                child.setFlags(Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable
                               | Qt.ItemFlag.ItemIsUserCheckable)
                child.setCheckState(0, Qt.CheckState.Unchecked)
                child.setIcon(0, swatch(None))
                joint.addChild(child)
                self._avar_items[avar] = child
            self._joint_items[g.joint] = joint
            items.append(joint)
        self.tree.addTopLevelItems(items)
        for name, item in self._joint_items.items():
            item.setSelected(name in chosen_joints)
        for name, item in self._avar_items.items():
            item.setSelected(name in chosen_avars)
        self.tree.blockSignals(False)
        self._quiet = False
        self._drawn = set()
        self._apply_filter()

    def set_static(self, static: Iterable[str]) -> None:
        """The avars that do not move (left out unless "Static" is ticked or drawn)."""
        static = set(static)
        if static != self._static:
            self._static = static
            self._apply_filter()

    @property
    def static(self) -> set[str]:
        """The avars listed as static."""
        return set(self._static)

    def avars(self) -> list[str]:
        """Every avar of the list, in its order (shown or not)."""
        return [a for g in self._groups for a in g.avars]

    def joints(self) -> list[str]:
        """Every joint of the list, in hierarchy order."""
        return [g.joint for g in self._groups]

    def listed(self, joint: str) -> list[str]:
        """The avars of ``joint`` the list shows now (the static ones only with "Static"
        ticked, or when drawn)."""
        group = next((g for g in self._groups if g.joint == joint), None)
        if group is None:
            return []
        return [a for a in group.avars if self._is_listed(a)]

    def _is_listed(self, avar: str) -> bool:
        return self.static_box.isChecked() or avar not in self._static or avar in self._drawn

    def show_rows(self, drawn: Mapping[str, QColor], *, bold: str | None = None,
                  tips: Mapping[str, str] | None = None) -> None:
        """Tick the rows of the curves ``drawn`` (avar -> pen colour, swatched), untick the
        rest; ``bold`` is the active source; ``tips`` are rows' tool tips."""
        self._quiet = True
        self.tree.blockSignals(True)
        for avar, item in self._avar_items.items():
            color = drawn.get(avar)
            state = Qt.CheckState.Checked if color is not None else Qt.CheckState.Unchecked
            if item.checkState(0) != state:
                item.setCheckState(0, state)
            key = None if color is None else color.rgba()
            if item.data(0, ROLE_SWATCH) != key:
                item.setData(0, ROLE_SWATCH, key)
                item.setIcon(0, swatch(color))
            f = item.font(0)
            if f.bold() != (avar == bold):
                f.setBold(avar == bold)
                item.setFont(0, f)
            if tips is not None and avar in tips:
                item.setToolTip(0, tips[avar])
        self.tree.blockSignals(False)
        self._quiet = False
        was = self._drawn
        self._drawn = set(drawn)
        if any(a in self._static for a in was ^ self._drawn):
            self._apply_filter()
        for avar in drawn:
            joint = self._avar_items.get(avar)
            if joint is not None and joint.parent() is not None:
                joint.parent().setExpanded(True)

    def _apply_filter(self) -> None:
        words = [w.lower() for w in self.filter_edit.text().split()]
        shown_avars = 0
        for g in self._groups:
            joint_item = self._joint_items[g.joint]
            joint_match = all(w in g.joint.lower() for w in words)
            any_shown = False
            for avar in g.avars:
                item = self._avar_items[avar]
                visible = self._is_listed(avar) and (
                    joint_match or all(w in avar.lower() for w in words))
                item.setHidden(not visible)
                any_shown |= visible
                shown_avars += visible
            joint_item.setHidden(not any_shown)
            if words and any_shown:
                joint_item.setExpanded(True)
        total = len(self._avar_items)
        moving = sum(1 for a in self._avar_items if a not in self._static)
        parts = [f"{moving} of {total} avars move" if self._static else f"{total} avars"]
        if words:
            parts.append(f"{shown_avars} match")
        elif self._static and not self.static_box.isChecked():
            parts.append(f"{total - moving} static hidden")
        self.title.setText("Curves · " + " · ".join(parts) if total else "Curves")

    # ------------------------------------------------------------ selection
    def selected_joints(self) -> list[str]:
        """The selected joint rows, in hierarchy order."""
        return [j for j, item in self._joint_items.items() if item.isSelected()]

    def selected_avar_rows(self) -> list[str]:
        """The selected avar rows, in the list's order."""
        return [a for a, item in self._avar_items.items() if item.isSelected()]

    def selected_avars(self) -> list[str]:
        """What the selection shows: the selected avars, and every listed avar of the
        selected joints, in the list's order."""
        joints = set(self.selected_joints())
        rows = set(self.selected_avar_rows())
        every = self.static_box.isChecked()
        out = []
        for g in self._groups:
            whole = g.joint in joints
            for a in g.avars:
                # A joint's static channels only with "Static" ticked (whether drawn or not).
                if a in rows or (whole and (every or a not in self._static)):
                    out.append(a)
        return out

    def selected_rows(self) -> list[tuple[str, str]]:
        """Every selected row in the list's order: ``("joint", name)`` or ``("avar", name)``."""
        out: list[tuple[str, str]] = []
        for g in self._groups:
            if self._joint_items[g.joint].isSelected():
                out.append(("joint", g.joint))
            out += [("avar", a) for a in g.avars if self._avar_items[a].isSelected()]
        return out

    def select(self, *, joints: Iterable[str] = (), avars: Iterable[str] = (),
               mode: str = "replace") -> None:
        """Select joint and avar rows: ``mode`` ``"replace"`` the selection, ``"add"`` to
        it, or ``"toggle"`` them; the first is scrolled to (a filter hiding it is
        cleared).  Emits ``selectionChanged`` once."""
        items = [self._joint_items[j] for j in joints if j in self._joint_items]
        items += [self._avar_items[a] for a in avars if a in self._avar_items]
        if items and items[0].isHidden() and self.filter_edit.text():
            self.filter_edit.clear()
        self.tree.blockSignals(True)
        if mode == "replace":
            self.tree.clearSelection()
        for item in items:
            item.setSelected(not item.isSelected() if mode == "toggle" else True)
        self.tree.blockSignals(False)
        if items:
            self.tree.setCurrentItem(items[0], 0, QItemSelectionModel.SelectionFlag.NoUpdate)
            self.tree.scrollToItem(items[0])
        self._on_selection()

    def clear_selection(self) -> None:
        """Select no row (emits ``selectionChanged`` when something was selected)."""
        if self.tree.selectedItems():
            self.tree.clearSelection()

    def set_current(self, avar: str | None) -> None:
        """Put the focus on ``avar``'s row (the curve clicked in the plot) without changing
        the selection."""
        item = self._avar_items.get(avar) if avar is not None else None
        if item is None:
            return
        if item.parent() is not None:
            item.parent().setExpanded(True)
        self.tree.setCurrentItem(item, 0, QItemSelectionModel.SelectionFlag.NoUpdate)
        self.tree.scrollToItem(item)

    def row_rect(self, name: str) -> QRect:
        """The viewport rectangle of avar (or joint) ``name``'s row (its parent expanded)."""
        item = self.item(name)
        if item is None:
            return QRect()
        if item.parent() is not None:
            item.parent().setExpanded(True)
        self.tree.scrollToItem(item)
        return self.tree.visualItemRect(item)

    def check_box_pos(self, avar: str) -> QPoint:
        """The viewport pixel at the centre of ``avar``'s tick box (where a click toggles)."""
        item = self._avar_items[avar]
        rect = self.row_rect(avar)
        option = QStyleOptionViewItem()
        option.initFrom(self.tree.viewport())
        option.rect = rect  # type: ignore[attr-defined]
        option.widget = self.tree  # type: ignore[attr-defined]
        index = self.tree.indexFromItem(item)
        self.tree.itemDelegate().initStyleOption(option, index)  # type: ignore[attr-defined]
        box = self.tree.style().subElementRect(
            self.tree.style().SubElement.SE_ItemViewItemCheckIndicator, option, self.tree)
        return box.center()

    def item(self, name: str) -> QTreeWidgetItem | None:
        """The row of avar (or, failing that, joint) ``name``."""
        return self._avar_items.get(name) or self._joint_items.get(name)

    def _on_static_toggled(self) -> None:
        self._apply_filter()
        if self.selected_joints():
            # A selected joint shows its listed avars: the static ones come and go with it.
            self.selectionChanged.emit()

    def _on_selection(self) -> None:
        now = set(self.selected_joints())
        gone = self._last_joints - now
        self._last_joints = now
        if gone:
            # Deselecting a joint deselects its channels too (a range may have taken them).
            self.tree.blockSignals(True)
            for joint in gone:
                item = self._joint_items[joint]
                for i in range(item.childCount()):
                    item.child(i).setSelected(False)
            self.tree.blockSignals(False)
        if not self._quiet:
            self.selectionChanged.emit()

    def _on_item_changed(self, item: QTreeWidgetItem, column: int) -> None:
        avar = item.data(0, ROLE_AVAR)
        if self._quiet or not isinstance(avar, str):
            return
        self.checkChanged.emit(avar, item.checkState(0) == Qt.CheckState.Checked)
