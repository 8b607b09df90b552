"""The bundled example shots (data: one JSON file each).

Installed as ``recipe_editor.example_shots``; ``recipe_editor.resources.EXAMPLE_SHOTS`` is
their folder.  ``make_examples.py`` beside them regenerates the files from code.
"""
