"""Every public name of app.stats is documented (numpydoc) and its examples run."""

from __future__ import annotations

import doctest
import importlib
import inspect
import re

import pytest

MODULES = [
    "app.stats.acceptance",
    "app.stats.averaging",
    "app.stats.barrel",
    "app.stats.bias_reversal",
    "app.stats.control",
    "app.stats.control.detectors",
    "app.stats.control.incremental",
    "app.stats.control.recommendation",
    "app.stats.drift",
    "app.stats.drift_trim",
    "app.stats.platform_tests",
    "app.stats.platform_tests.geometry",
    "app.stats.platform_tests.gyro_drift",
    "app.stats.platform_tests.scale_factor",
    "app.stats.platform_tests.short_term_drift",
    "app.stats.platform_tests.synchros",
    "app.stats.gauss_markov",
    "app.stats.leveling",
    "app.stats.potentiometer",
    "app.stats.thesis",
]


@pytest.mark.parametrize("name", [*MODULES, "app.stats"])
def test_module_has_docstring_and_all(name: str) -> None:
    module = importlib.import_module(name)
    assert module.__doc__ and len(module.__doc__) > 80
    assert hasattr(module, "__all__")
    for public in module.__all__:
        assert hasattr(module, public), public


def _public_functions() -> list[tuple[str, object]]:
    found: list[tuple[str, object]] = []
    for name in MODULES:
        module = importlib.import_module(name)
        for public in module.__all__:
            obj = getattr(module, public)
            if inspect.isfunction(obj):
                found.append((f"{name}.{public}", obj))
    return found


@pytest.mark.parametrize(("qualname", "func"), _public_functions())
def test_every_parameter_is_documented(qualname: str, func: object) -> None:
    doc = inspect.getdoc(func) or ""
    for section in ("Returns", "Examples"):
        assert re.search(rf"^{section}\n-+$", doc, re.M), f"{qualname}: no {section} section"
    parameters = inspect.signature(func).parameters  # type: ignore[arg-type]
    if parameters:
        assert re.search(r"^Parameters\n-+$", doc, re.M), f"{qualname}: no Parameters"
    for parameter in parameters:
        assert re.search(rf"^{parameter} :", doc, re.M), f"{qualname}: {parameter} undocumented"


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name: str) -> None:
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
    if name != "app.stats.thesis":
        assert result.attempted > 0


def test_stats_imports_no_sim_web_or_db() -> None:
    """DESIGN.md §2: stats stands above sim, storage and the interfaces (it imports physics)."""
    import ast
    from pathlib import Path

    import app.stats

    banned = ("app.sim", "app.web", "app.db", "app.api", "app.services", "fastapi", "sqlalchemy")
    for path in Path(app.stats.__file__).parent.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for name in names:
                assert not name.startswith(banned), f"{path.name} imports {name}"
