"""The only package that imports PySide6, pyqtgraph or pyvistaqt."""
