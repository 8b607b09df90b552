"""The only package that imports PySide6 or pyqtgraph (the editor's windows and widgets)."""
