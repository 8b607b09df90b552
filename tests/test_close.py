"""The cross-machine comparison of tests/close.py is neither too strict nor too loose."""

from __future__ import annotations

import pytest

from tests.close import assert_json_close, json_differences


def test_last_bit_differences_pass() -> None:
    assert_json_close({"s": [-0.013726119413485048, 0.0]}, {"s": [-0.01372611941348493, 1e-17]})


@pytest.mark.parametrize(("a", "b"), [
    (1.0, 1.0 + 1e-9), ({"a": 1}, {"b": 1}), ([1.0], [1.0, 2.0]), ("x", "y"), (True, 1),
    (None, 0.0), ({"a": 1, "b": 2}, {"b": 2, "a": 1}),
])
def test_real_differences_are_named(a: object, b: object) -> None:
    assert json_differences(a, b)
    with pytest.raises(AssertionError):
        assert_json_close(a, b)
