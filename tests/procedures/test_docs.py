"""The procedure model's modules are documented and their examples run."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["app.procedures.spec", "app.procedures.run", "app.procedures.catalog"]


@pytest.mark.parametrize("name", MODULES)
def test_doctests_and_public_names(name: str) -> None:
    module = importlib.import_module(name)
    assert module.__doc__ and len(module.__doc__) > 200
    for public in module.__all__:
        assert hasattr(module, public), public
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted > 0
