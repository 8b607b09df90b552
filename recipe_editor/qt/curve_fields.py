"""The selected knot's time and value as numbers above the plot (Maya's stats fields).

Typed, spun or wheeled: each run of changes is one undo step (a document spin
session, ended by Return or by leaving the field).  The fields follow the selection
in the next event-loop turn, so a drag moving the knot on every event costs them
one update per turn, not one per event.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtGui import QPalette
from PySide6.QtWidgets import QHBoxLayout, QLabel, QWidget

from recipe_editor.core import limits
from recipe_editor.core.shot import BakedAvar
from recipe_editor.core.ts import Knot, Spline
from recipe_editor.model.document import Document, Spin
from recipe_editor.qt import theme
from recipe_editor.qt.spinner import Spinner

Selection = Callable[[], "tuple[str, int] | None"]


def _key_spin(parent: QWidget, name: str, what: str, rng: limits.Range, decimals: int,
              suffix: str, step: float) -> Spinner:
    box = Spinner(parent)
    box.setObjectName(name)
    # One step below the format's range is the "no knot selected" dash.
    box.setRange(rng.low - step, rng.high)
    box.setDecimals(decimals)
    box.setSuffix(suffix)
    box.setSingleStep(step)
    box.setAccelerated(True)
    box.setKeyboardTracking(False)
    box.setFocusPolicy(Qt.FocusPolicy.WheelFocus)
    box.setMinimumWidth(96)
    box.setAlignment(Qt.AlignmentFlag.AlignRight)
    box.setSpecialValueText("—")
    box.setValue(box.minimum())
    box.setEnabled(False)
    box.setToolTip(f"The selected knot's {what}: type, spin or wheel (one undo step)")
    return box


def source_knots(document: Document, avar: str) -> tuple[Knot, ...]:
    """The knots of ``avar``'s spline (``ValueError`` for a baked avar: it has none)."""
    curve = document.curve(avar)
    if not isinstance(curve, Spline):
        raise ValueError(f"{avar} is baked (time samples), it has no knots")
    return curve.knots


def no_keys_reason(document: Document, avar: str) -> str:
    """Why ``avar`` (no target) has no keys to edit, in one line."""
    curve = document.shot.avars.get(avar)
    if isinstance(curve, BakedAvar):
        return (f"{avar} holds the file's {curve.times.size} samples, no keys to edit "
                "(recipe-editor import FILE --keys reduce makes a shot of keys)")
    return f"{avar} has no keys to edit"


def end_open_session(document: Document) -> None:
    """A spinner session left open elsewhere (a spin box still focused) ends here."""
    session = document.session
    if session is not None:
        session.finish()


class KeyFields(QWidget):
    """Time and value fields for the knot ``selection()`` returns; edits go to ``document``.

    ``busy()`` true (a mouse drag in progress) makes the fields ignore their own changes.
    """

    #: A message for the status bar (an edit the document refused).
    message = Signal(str)

    def __init__(self, document: Document, selection: Selection, busy: Callable[[], bool],
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.document = document
        self._selection = selection
        self._busy = busy
        self.key_time = _key_spin(self, "keyTime", "time (frames)", limits.TIME, 2, " f", 1.0)
        self.key_value = _key_spin(self, "keyValue", "value", limits.VALUE, 3, "", 0.1)
        self.key_name = QLabel("no knot selected", self)
        self.key_name.setObjectName("keyName")
        self.key_name.setToolTip("The selected knot: its avar and index")
        row = QHBoxLayout(self)
        row.setContentsMargins(4, 1, 4, 1)
        row.setSpacing(6)
        row.addWidget(self.key_name)
        row.addStretch(1)
        for text, box in (("time", self.key_time), ("value", self.key_value)):
            label = QLabel(text, self)
            label.setBuddy(box)
            row.addWidget(label)
            row.addWidget(box)
        for w in self.findChildren(QLabel):
            pal = w.palette()
            pal.setColor(QPalette.ColorRole.WindowText, theme.DIM_TEXT)
            w.setPalette(pal)
        self._session: Spin | None = None
        self._echoing = 0
        for box in (self.key_time, self.key_value):
            box.valueChanged.connect(lambda _=0.0: self._edit())
            box.editingFinished.connect(self._end_edit)
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(0)
        self._timer.timeout.connect(self.refresh)

    def refresh_soon(self) -> None:
        """Follow the selection in the next event-loop turn."""
        if not self._timer.isActive():
            self._timer.start()

    def refresh(self) -> None:
        """Show the selected knot's time and value (never echoed back as an edit)."""
        sel = self._selection()
        editable = sel is not None and self.document.is_editable(sel[0])
        self._echoing += 1
        try:
            for box in (self.key_time, self.key_value):
                box.setEnabled(editable)
            if sel is None:
                self.key_name.setText("no knot selected")
                for box in (self.key_time, self.key_value):
                    box.setValue(box.minimum())  # shows the special value: blank
                return
            avar, i = sel
            k = source_knots(self.document, avar)[i]
            self.key_name.setText(f"{avar}  knot {i}")
            # A box being typed into keeps what is typed.
            if not (self.key_time.hasFocus() and self._session is not None):
                self.key_time.setValue(k.time)
            if not (self.key_value.hasFocus() and self._session is not None):
                self.key_value.setValue(k.value)
        finally:
            self._echoing -= 1

    def _edit(self) -> None:
        sel = self._selection()
        if self._echoing or sel is None or self._busy():
            return
        avar, i = sel
        doc = self.document
        if self._session is None or not self._session.active:
            end_open_session(doc)
            self._session = doc.begin_spin(f"Move {avar} knot")
        try:
            doc.move_knot(avar, i, self.key_time.value(), self.key_value.value())
        except ValueError as exc:
            self.message.emit(str(exc))

    def _end_edit(self) -> None:
        session, self._session = self._session, None
        if session is not None and session.active:
            session.finish()
        self.refresh()
