"""Shared test settings. Tests never assert on wall-clock time, so Hypothesis has no deadline."""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "default", deadline=None, suppress_health_check=[HealthCheck.too_slow], print_blob=True
)
settings.register_profile(
    "ci", deadline=None, suppress_health_check=[HealthCheck.too_slow], print_blob=True,
    derandomize=True,
)
settings.load_profile("ci" if os.environ.get("CI") else "default")


def pytest_configure(config: object) -> None:
    """Stop at once, saying how to mend it, when the installed package is stale.

    The bundled data is the package ``recipe_editor.resources`` mapped from the top-level
    ``resources/`` folder by ``pyproject.toml``; an editable install made before that mapping
    cannot import it, and every test would fail with the same ImportError.
    """
    import importlib.util

    import pytest

    if importlib.util.find_spec("recipe_editor.resources") is None:
        pytest.exit("the installed recipe-editor is older than pyproject.toml: reinstall it "
                    "with `.venv/bin/python -m pip install -e '.[test]'` (or `make venv`)",
                    returncode=4)
