"""The layering rules of DESIGN.md §2, checked on every module's imports (parsed, not run).

Each layer imports only from the layers beneath it; nothing below the interfaces speaks HTTP;
the two interfaces (JSON API and pages) share what they both need from below, never from each
other.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

APP = Path(__file__).resolve().parents[1] / "app"

HTTP = ("fastapi", "starlette")

#: package → what its modules may never import (prefix match on the imported module name).
FORBIDDEN: dict[str, tuple[str, ...]] = {
    "app.physics": (
        "app.stats",
        "app.sim",
        "app.procedures",
        "app.db",
        "app.services",
        "app.api",
        "app.web",
        "app.schemas",
        "sqlalchemy",
        *HTTP,
    ),
    "app.stats": (
        "app.sim",
        "app.procedures",
        "app.db",
        "app.services",
        "app.api",
        "app.web",
        "app.schemas",
        "sqlalchemy",
        *HTTP,
    ),
    "app.sim": (
        "app.procedures",
        "app.db",
        "app.services",
        "app.api",
        "app.web",
        "app.schemas",
        "sqlalchemy",
        "pydantic",
        *HTTP,
    ),
    "app.procedures": ("app.db", "app.services", "app.api", "app.web", "sqlalchemy", *HTTP),
    "app.db": ("app.services", "app.api", "app.web", *HTTP),
    "app.schemas": ("app.services", "app.api", "app.web", *HTTP),
    "app.services": ("app.api", "app.web", "app.errors", "app.deps", *HTTP),
    "app.api": ("app.web",),
    "app.web": ("app.api",),
}


def _modules() -> list[tuple[str, Path]]:
    out = []
    for path in sorted(APP.rglob("*.py")):
        parts = list(path.relative_to(APP.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out.append((".".join(parts), path))
    return out


def _imports(module: str, path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: list[str] = []
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative import
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                names.append(".".join([*base, node.module] if node.module else base))
            elif node.module:
                names.append(node.module)
                # ``from app import web`` imports the module app.web
                names += [f"{node.module}.{alias.name}" for alias in node.names]
    return names


def _layer(module: str) -> str | None:
    for layer in sorted(FORBIDDEN, key=len, reverse=True):
        if module == layer or module.startswith(layer + "."):
            return layer
    return None


MODULES = _modules()


def test_every_layer_has_modules() -> None:
    found = {_layer(m) for m, _ in MODULES}
    missing = {layer for layer in FORBIDDEN if layer != "app.procedures"} - found
    assert not missing, missing


@pytest.mark.parametrize(("module", "path"), MODULES, ids=[m for m, _ in MODULES])
def test_module_respects_its_layer(module: str, path: Path) -> None:
    layer = _layer(module)
    if layer is None:
        return
    bad = [
        name
        for name in _imports(module, path)
        for banned in FORBIDDEN[layer]
        if name == banned or name.startswith(banned + ".")
    ]
    assert not bad, f"{module} ({layer}) imports {bad}: DESIGN.md §2 forbids it"


@pytest.mark.parametrize(
    "source",
    [
        "from fastapi import HTTPException\n",
        "from app.web import templating\n",
        "from app import web\n",
        "import starlette.responses\n",
        "from ..api import routes\n",
    ],
)
def test_rules_catch_a_violation(tmp_path: Path, source: str) -> None:
    """The checker itself: each of these in a services module is a violation."""
    fake = tmp_path / "x.py"
    fake.write_text(source)
    with pytest.raises(AssertionError, match=r"DESIGN\.md"):
        test_module_respects_its_layer("app.services.x", fake)
