"""Pure numpy/scipy algorithms: splines, recipes, filtering, fitting, extraction, rigs.

Nothing here imports Qt or reads files; pipeline scripts can use it headless.
"""
