"""The editor's dark theme: Fusion style, a charcoal palette and one accent colour.

Animators work for hours in dim rooms next to Maya or Presto; the palette keeps
mid-grey panels, near-black plot backgrounds, light-grey text and a single
warm accent for whatever is selected, so the eye goes to the edit.
"""

from __future__ import annotations

from PySide6.QtGui import QColor, QFont, QPalette
from PySide6.QtWidgets import QAbstractItemView, QApplication

#: Panel, base and text greys (RGB).
WINDOW = QColor(58, 58, 58)
BASE = QColor(43, 43, 43)
ALTERNATE = QColor(50, 50, 50)
BUTTON = QColor(68, 68, 68)
TEXT = QColor(214, 214, 214)
DIM_TEXT = QColor(140, 140, 140)
#: The fill of a check box drawn on a table row (darker than either row colour).
CHECK_BOX = QColor(26, 26, 26)
#: The selection accent (a Maya-like warm orange-yellow) and a cooler highlight for focus.
ACCENT = QColor(255, 176, 40)
HIGHLIGHT = QColor(82, 133, 166)

#: Curve-editor colours.
PLOT_BACKGROUND = QColor(38, 38, 38)
GRID = QColor(62, 62, 62)
GRID_MINOR = QColor(47, 47, 47)
FRAME_CURSOR = QColor(214, 64, 64)
SOURCE_CURVE = QColor(235, 235, 235)
OTHER_SOURCE_CURVE = QColor(130, 130, 130)
KNOT = QColor(20, 20, 20)
KNOT_OUTLINE = QColor(235, 235, 235)
TANGENT = QColor(170, 120, 255)



def dark_palette() -> QPalette:
    """The dark palette; disabled widgets get dimmed text, selection gets the accent."""
    p = QPalette()
    p.setColor(QPalette.ColorRole.Window, WINDOW)
    p.setColor(QPalette.ColorRole.WindowText, TEXT)
    p.setColor(QPalette.ColorRole.Base, BASE)
    p.setColor(QPalette.ColorRole.AlternateBase, ALTERNATE)
    p.setColor(QPalette.ColorRole.ToolTipBase, BASE)
    p.setColor(QPalette.ColorRole.ToolTipText, TEXT)
    p.setColor(QPalette.ColorRole.PlaceholderText, DIM_TEXT)
    p.setColor(QPalette.ColorRole.Text, TEXT)
    p.setColor(QPalette.ColorRole.Button, BUTTON)
    p.setColor(QPalette.ColorRole.ButtonText, TEXT)
    p.setColor(QPalette.ColorRole.BrightText, QColor(255, 90, 90))
    p.setColor(QPalette.ColorRole.Link, HIGHLIGHT.lighter(130))
    p.setColor(QPalette.ColorRole.Highlight, HIGHLIGHT)
    p.setColor(QPalette.ColorRole.HighlightedText, QColor(255, 255, 255))
    p.setColor(QPalette.ColorRole.Light, QColor(90, 90, 90))
    p.setColor(QPalette.ColorRole.Midlight, QColor(75, 75, 75))
    p.setColor(QPalette.ColorRole.Mid, QColor(50, 50, 50))
    p.setColor(QPalette.ColorRole.Dark, QColor(35, 35, 35))
    p.setColor(QPalette.ColorRole.Shadow, QColor(20, 20, 20))
    disabled = QPalette.ColorGroup.Disabled
    for role in (QPalette.ColorRole.WindowText, QPalette.ColorRole.Text,
                 QPalette.ColorRole.ButtonText):
        p.setColor(disabled, role, QColor(110, 110, 110))
    p.setColor(disabled, QPalette.ColorRole.Highlight, QColor(80, 80, 80))
    return p


def apply_theme(app: QApplication) -> None:
    """Fusion style, the dark palette and a readable UI font.

    No application style sheet: it would route every widget's painting through Qt's
    slower style-sheet style, and the table repaints on every drag event.
    """
    app.setStyle("Fusion")
    app.setPalette(dark_palette())
    font = QFont(app.font())
    if font.pointSizeF() < 9.5:
        font.setPointSizeF(9.5)
    app.setFont(font)


def show_check_boxes(view: QAbstractItemView) -> None:
    """Make the check boxes of ``view``'s items visible when unticked.

    Fusion fills a check box with the Base colour, which is also an item view's background:
    unticked, the box vanished.  The view keeps its background (now drawn with the
    alternate role) and its boxes get the darker :data:`CHECK_BOX` fill.
    """
    pal = view.palette()
    pal.setColor(QPalette.ColorRole.AlternateBase, pal.color(QPalette.ColorRole.Base))
    pal.setColor(QPalette.ColorRole.Base, CHECK_BOX)
    view.setPalette(pal)
    view.viewport().setBackgroundRole(QPalette.ColorRole.AlternateBase)


def ramp_color(i: int, n: int) -> QColor:
    """The colour of target ``i`` of ``n`` down a chain: cyan at the root to magenta at the tip."""
    f = 0.0 if n <= 1 else i / (n - 1)
    # Hue sweep 190° -> 320° keeps every target distinct from the white source and orange accent.
    hue = (190 + 130 * f) / 360.0
    return QColor.fromHsvF(hue, 0.65, 0.98)
