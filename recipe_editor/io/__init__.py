"""Files: recipe and shot JSON (versioned, schema-validated, atomic save), CSV, OpenUSD."""

from recipe_editor.io.errors import LoadError, Problem

__all__ = ["LoadError", "Problem"]
