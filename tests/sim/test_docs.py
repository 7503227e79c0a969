"""Every app.sim module is documented and its docstring examples run."""

from __future__ import annotations

import doctest
import importlib
import pkgutil
from pathlib import Path

import pytest

import app.sim

MODULES = ["app.sim"] + [m.name for m in pkgutil.walk_packages(app.sim.__path__, "app.sim.")]


@pytest.mark.parametrize("name", MODULES)
def test_module_docstring_all_and_doctests(name: str) -> None:
    module = importlib.import_module(name)
    assert module.__doc__ and len(module.__doc__) > 40, name
    for public in getattr(module, "__all__", []):
        assert hasattr(module, public), f"{name}.{public}"
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{name}: {result.failed} doctest(s) failed"


def test_sim_imports_no_web_or_db() -> None:
    """DESIGN.md §2: the simulation never imports the web or storage layers."""
    import sys

    for name in MODULES:
        importlib.import_module(name)
    for name, module in list(sys.modules.items()):
        if name.startswith("app.sim") and module is not None:
            source = getattr(module, "__file__", "") or ""
            text = Path(source).read_text(encoding="utf-8") if source.endswith(".py") else ""
            for banned in ("app.web", "app.db", "app.api", "fastapi", "sqlalchemy"):
                assert f"import {banned}" not in text and f"from {banned}" not in text, (
                    name,
                    banned,
                )
