"""The committed thesis-vs-computed document is exactly what the code generates."""

from __future__ import annotations

from app.paths import PROJECT_ROOT
from app.thesis_report import render


def test_committed_document_is_current() -> None:
    committed = (PROJECT_ROOT / "docs" / "thesis-vs-computed.md").read_text(encoding="utf-8")
    assert committed == render(), "run `make docs` and commit docs/thesis-vs-computed.md"


def test_document_covers_every_section() -> None:
    text = render()
    for equation in ("5.66", "5.70", "5.91", "6.4", "6.6", "7.13", "7.28", "Table III", "Table V"):
        assert equation in text, equation
    assert "96" in text and "29" in text and "82" in text and "21" in text
