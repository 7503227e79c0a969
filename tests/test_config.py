"""Secret key handling."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.config import Settings, resolve_secret_key


def test_generated_key_is_kept(tmp_path: Path) -> None:
    settings = Settings(var_dir=tmp_path / "var", secret_key=None)
    first = resolve_secret_key(settings)
    assert len(first) >= 32
    assert resolve_secret_key(settings) == first
    assert (tmp_path / "var" / "secret_key").stat().st_mode & 0o077 == 0


@pytest.mark.parametrize("key", [None, "changeme", "secret", "short-but-random"])
def test_production_refuses_weak_keys(tmp_path: Path, key: str | None) -> None:
    settings = Settings(var_dir=tmp_path, secret_key=key, environment="production")
    with pytest.raises(RuntimeError, match="SURVEYLESS_SECRET_KEY"):
        resolve_secret_key(settings)


def test_production_accepts_strong_key(tmp_path: Path) -> None:
    key = "k" * 20 + "9f8e7d6c5b4a3210"
    settings = Settings(var_dir=tmp_path, secret_key=key, environment="production")
    assert resolve_secret_key(settings) == key
