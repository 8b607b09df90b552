"""A character opened with no recipe: the Curves list shows its animation by joint, the 3D
view picks joints, and a chain of joints starts a recipe (real mouse and keyboard events)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.qt.conftest import NO_DISPLAY_REASON, have_display

if not have_display():
    pytest.skip(NO_DISPLAY_REASON, allow_module_level=True)

from PySide6.QtCore import QPoint, Qt, QTimer
from PySide6.QtGui import QContextMenuEvent
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QMenu

from recipe_editor.core.rig import Rig
from recipe_editor.model.hierarchy import STATIC_ROTATION, STATIC_TRANSLATION, joint_of
from tests.qt.mouse import CTRL, LEFT, NOMOD, RIGHT, SHIFT

pytestmark = pytest.mark.gui

FOX = Path(__file__).resolve().parents[1] / "data" / "characters" / "quaternius_fox.glb"
TAIL = [f"Tail{i}" for i in range(2, 9)]


def moving(doc, avars: list[str]) -> list[str]:
    """The avars among ``avars`` that move over the shot, measured here from the samples."""
    values = doc.sample(avars, doc.shot.frames())
    size = max(float(np.linalg.norm(j.offset)) for j in doc.rig.joints)
    out = []
    for avar, row in zip(avars, values, strict=True):
        tol = STATIC_TRANSLATION * size if avar.rsplit(".", 1)[1].startswith("t") \
            else STATIC_ROTATION
        if np.ptp(row) > tol:
            out.append(avar)
    return out


def depth_first_joints(rig: Rig) -> list[str]:
    """The rig's joint names depth first, children in the rig's order (written out here
    independently of the list's own ordering)."""
    names = [j.name for j in rig.joints]
    children = {n: [j.name for j in rig.joints if j.parent == n] for n in names}
    out: list[str] = []

    def visit(n: str) -> None:
        out.append(n)
        for c in children[n]:
            visit(c)

    for j in rig.joints:
        if j.parent is None:
            visit(j.name)
    return out


def row_pos(curves, name: str) -> QPoint:
    rect = curves.row_rect(name)
    return QPoint(rect.right() - 10, rect.center().y())


def click_row(curves, name: str, mod=NOMOD) -> None:
    QTest.mouseClick(curves.tree.viewport(), LEFT, mod, row_pos(curves, name))


@pytest.fixture
def fox(make_window):
    return make_window(FOX, clip="Walk")


def test_the_list_holds_every_avar_by_joint_moving_ones_shown_the_first_joint_drawn(fox, qtbot):
    doc, editor = fox.document, fox.curve_editor
    curves = editor.curve_list
    names = list(doc.avar_names())
    assert len(names) == 195 and not doc.recipe.ingredients
    assert sorted(curves.avars()) == sorted(names)
    # Joints in the rig's hierarchy, depth first: the tail's segments one after another.
    order = depth_first_joints(doc.rig)
    listed = curves.joints()
    assert listed == [j for j in order if j in set(listed)]
    assert listed.index("Tail8") - listed.index("Tail2") == 6
    # Only the channels that move are listed; "Static" lists the rest.
    move = set(moving(doc, names))
    shown = {a for a in names if not curves.item(a).isHidden()}
    assert shown == move and 0 < len(move) < len(names)
    assert f"{len(move)} of 195 avars move" in curves.title.text()
    box = curves.static_box
    QTest.mouseClick(box, LEFT, NOMOD, QPoint(8, box.height() // 2))
    assert box.isChecked()
    assert all(not curves.item(a).isHidden() for a in names)
    QTest.mouseClick(box, LEFT, NOMOD, QPoint(8, box.height() // 2))
    assert {a for a in names if not curves.item(a).isHidden()} == move
    # Nothing drives anything yet: the first joint that moves is selected and drawn.
    first = next(j for j in listed if any(a in move for a in names if joint_of(a) == j))
    assert curves.selected_joints() == [first]
    drawn = [a for a in editor.shown_avars() if editor.is_curve_visible(a)]
    assert drawn == [a for a in curves.avars() if joint_of(a) == first and a in move]
    for avar in drawn:
        assert curves.item(avar).checkState(0) == Qt.CheckState.Checked
        x, y = editor.curve_data(avar)
        np.testing.assert_allclose(y, doc.sample([avar], x)[0], rtol=1e-9, atol=1e-9)


def test_filter_click_shift_click_ctrl_click_and_ticks_choose_the_curves(fox, qtbot):
    doc, editor = fox.document, fox.curve_editor
    curves = editor.curve_list
    fox.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is fox, timeout=3000)
    QTest.mouseClick(curves.filter_edit, LEFT, NOMOD, QPoint(10, 8))
    QTest.keyClicks(curves.filter_edit, "tail")
    visible = [j for j in curves.joints() if not curves.item(j).isHidden()]
    assert visible and all(j.startswith("Tail") for j in visible)
    assert "match" in curves.title.text()

    click_row(curves, "Tail2")
    click_row(curves, "Tail8", SHIFT)
    assert curves.selected_joints() == TAIL
    move = moving(doc, [a for a in curves.avars() if joint_of(a) in TAIL])
    drawn = [a for a in editor.shown_avars() if editor.is_curve_visible(a)]
    assert drawn == [a for a in curves.avars() if a in move]
    # The value axis was fitted to the curves just chosen.
    _, (y0, y1) = editor.view_box.viewRange()
    lo = min(float(np.min(editor.curve_data(a)[1])) for a in drawn)
    hi = max(float(np.max(editor.curve_data(a)[1])) for a in drawn)
    assert y0 <= lo and hi <= y1 and (hi - lo) > 0.5 * (y1 - y0)

    click_row(curves, "Tail5", CTRL)
    assert "Tail5" not in curves.selected_joints()
    assert not any(joint_of(a) == "Tail5" for a in editor.shown_avars())

    # Unticking a drawn curve hides it; ticking an undrawn one draws it.
    hide = next(a for a in drawn if joint_of(a) == "Tail3")
    QTest.mouseClick(curves.tree.viewport(), LEFT, NOMOD, curves.check_box_pos(hide))
    assert not editor.is_curve_visible(hide)
    assert curves.item(hide).checkState(0) == Qt.CheckState.Unchecked
    QTest.mouseClick(curves.tree.viewport(), LEFT, NOMOD, curves.check_box_pos(hide))
    assert editor.is_curve_visible(hide)
    curves.filter_edit.clear()
    pinned = next(a for a in curves.avars() if joint_of(a) == "Head" and a in
                  moving(doc, [a]))
    QTest.mouseClick(curves.tree.viewport(), LEFT, NOMOD, curves.check_box_pos(pinned))
    assert editor.is_curve_visible(pinned)
    # A ticked curve stays drawn whatever is selected next.
    click_row(curves, "Tail2")
    assert editor.is_curve_visible(pinned)


def test_a_click_on_a_joint_in_the_3d_view_selects_it_in_the_list(fox, qtbot):
    editor, view = fox.curve_editor, fox.chain_view
    curves = editor.curve_list
    pos = view.joint_view_pos("Tail4")
    assert pos is not None and view.rect().contains(pos)
    assert view.joint_at(pos) == "Tail4"
    QTest.mouseClick(view, LEFT, NOMOD, pos)
    assert curves.selected_joints() == ["Tail4"]
    assert any(joint_of(a) == "Tail4" for a in editor.shown_avars())
    tail4 = view.rig.index("Tail4")
    assert view.joint_colors()[tail4] == "#ffb028"  # drawn in the selection accent
    # Shift+click adds a joint; a click on empty space clears the selection.
    # (a joint whose centre no nearer sphere covers: the Head's has the ears in front)
    other = next(j for j in ("Head", "Neck2", "Torso2", "FrontLowerLeg.L")
                 if view.joint_at(view.joint_view_pos(j)) == j)
    QTest.mouseClick(view, LEFT, SHIFT, view.joint_view_pos(other))
    assert set(curves.selected_joints()) == {"Tail4", other}
    QTest.mouseClick(view, LEFT, NOMOD, QPoint(3, 3))
    assert curves.selected_joints() == []
    assert view.joint_colors()[tail4] != "#ffb028"
    # A drag orbits, it picks nothing.
    QTest.mousePress(view, LEFT, NOMOD, pos)
    for dx in (10, 30, 60):
        QTest.mouseMove(view, pos + QPoint(dx, 0))
    QTest.mouseRelease(view, LEFT, NOMOD, pos + QPoint(60, 0))
    assert curves.selected_joints() == []


def choose_in_menu(text: str) -> None:
    """Once a context menu is open, click its entry ``text``."""
    def click() -> None:
        menu = QApplication.activePopupWidget()
        assert isinstance(menu, QMenu), menu
        action = next(a for a in menu.actions() if a.text() == text)
        assert action.isEnabled()
        QTest.mouseClick(menu, LEFT, NOMOD, menu.actionGeometry(action).center())

    QTimer.singleShot(200, click)


def test_a_chain_of_joints_opens_extraction_with_source_and_targets_in_chain_order(
        fox, qtbot, monkeypatch):
    doc, editor = fox.document, fox.curve_editor
    curves = editor.curve_list
    opened = []
    monkeypatch.setattr(fox, "_show_modal", lambda dialog: opened.append(dialog) or 0)
    # Shift+click from the end of the chain: the source is still the joint at its top.
    click_row(curves, "Tail8")
    click_row(curves, "Tail2", SHIFT)
    choose_in_menu("Extract Recipe from Selection…")
    # A right-click: the press (which keeps a selection it lands in), then the menu event.
    vp, pos = curves.tree.viewport(), row_pos(curves, "Tail4")
    QTest.mouseClick(vp, RIGHT, NOMOD, pos)
    assert curves.selected_joints() == TAIL
    QApplication.sendEvent(vp, QContextMenuEvent(QContextMenuEvent.Reason.Mouse, pos,
                                                 vp.mapToGlobal(pos)))
    qtbot.waitUntil(lambda: bool(opened), timeout=5000)
    dialog = opened[0]
    rotations = [a for a in moving(doc, [f"Tail2.{c}" for c in ("rx", "ry", "rz")])]
    spans = np.ptp(doc.sample(rotations, doc.shot.frames()), axis=1)
    source = rotations[int(np.argmax(spans))]
    channel = source.rsplit(".", 1)[1]
    assert dialog.chosen() == (source, [f"{j}.{channel}" for j in TAIL[1:]])
    assert dialog.order_label.text().startswith("Chain order (down the rig from Tail2)")

    qtbot.mouseClick(dialog.extract_button, LEFT)
    assert dialog.extraction is not None
    rows = [dialog.results.item(r, 0).text() for r in range(dialog.results.rowCount())]
    assert rows == [f"{j}.{channel}" for j in TAIL[1:]]
    qtbot.mouseClick(dialog.use_button, LEFT)
    (ing,) = doc.recipe.ingredients
    assert ing.source == source and [t.avar for t in ing.targets] == rows
    # The new targets are drawn in the ramp, and stay listed under their joints.
    assert editor.shown_avars()[:len(rows) + 1] == [source, *rows]
    doc.undo()
    assert not doc.recipe.ingredients


def test_avar_rows_picked_in_any_order_give_the_first_in_the_list_as_the_source(fox, qtbot):
    editor = fox.curve_editor
    curves = editor.curve_list
    curves.filter_edit.setText(".rz")
    for n, avar in enumerate(["Tail5.rz", "Tail3.rz", "Tail4.rz"]):
        click_row(curves, avar, CTRL if n else NOMOD)
    assert curves.selected_avar_rows() == ["Tail3.rz", "Tail4.rz", "Tail5.rz"]
    assert editor.extraction_selection() == ("Tail3.rz", ["Tail4.rz", "Tail5.rz"])
    drawn = [a for a in editor.shown_avars() if editor.is_curve_visible(a)]
    assert drawn == ["Tail3.rz", "Tail4.rz", "Tail5.rz"]
