"""Package conventions: docstrings, __all__, layering, doctests."""

from __future__ import annotations

import ast
import doctest
import importlib
import inspect
import pathlib
import re
from typing import Any

import pytest

import app.physics

MODULES = [
    "units",
    "earth",
    "defaults",
    "loops",
    "loops.gains",
    "loops.sources",
    "loops.models",
    "budget",
    "response",
    "readout",
    "thesis",
]
PHYSICS_DIR = pathlib.Path(app.physics.__file__).parent


@pytest.mark.parametrize("name", MODULES)
def test_module_has_docstring_and_all(name: str) -> None:
    mod = importlib.import_module(f"app.physics.{name}")
    assert mod.__doc__ and len(mod.__doc__) > 50
    assert hasattr(mod, "__all__")
    for public in mod.__all__:
        assert hasattr(mod, public), public


def _public_callables():
    for name in MODULES:
        mod = importlib.import_module(f"app.physics.{name}")
        for public in mod.__all__:
            obj = getattr(mod, public)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                yield f"{name}.{public}", obj


@pytest.mark.parametrize(("qualname", "obj"), list(_public_callables()))
def test_numpydoc_documents_every_parameter(qualname: str, obj: Any) -> None:
    doc = inspect.getdoc(obj) or ""
    assert doc, f"{qualname} has no docstring"
    if inspect.isclass(obj) and not hasattr(obj, "__dataclass_fields__"):
        return  # TypedDict and the like
    assert "Examples\n--------" in doc, f"{qualname}: no Examples section"
    if inspect.isfunction(obj):
        assert "Returns\n-------" in doc, f"{qualname}: no Returns section"
    sig = inspect.signature(obj)
    params = [p for p in sig.parameters if p not in ("self", "cls")]
    if params:
        assert "Parameters\n----------" in doc, f"{qualname}: no Parameters section"
    section = doc.split("Parameters\n----------", 1)[-1]
    for p in params:
        name = p.lstrip("*")
        assert re.search(rf"^\*{{0,2}}{name} :", section, re.M), f"{qualname}: {p} undocumented"


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name: str) -> None:
    mod = importlib.import_module(f"app.physics.{name}")
    result = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0


FORBIDDEN = ("app.web", "app.db", "app.sim", "app.api", "app.procedures", "control", "fastapi")


@pytest.mark.parametrize(
    "path", sorted(PHYSICS_DIR.rglob("*.py")), ids=lambda p: str(p.relative_to(PHYSICS_DIR))
)
def test_layering(path: pathlib.Path) -> None:
    """physics imports only the standard library, numpy, scipy and itself."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module]
        for n in names:
            assert not n.startswith(FORBIDDEN), f"{path.name} imports {n}"
            assert "random" not in n or n == "numpy.random", f"{path.name} imports {n}"


def test_no_global_rng() -> None:
    for path in PHYSICS_DIR.rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        assert "np.random.seed" not in text and "np.random.rand" not in text, path.name
