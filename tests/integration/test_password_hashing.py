"""The suite hashes passwords cheaply (tests/conftest.py); a fresh process of the app does not.

The parameters are read from the hash itself (argon2 hashes carry them), made in a subprocess
that imports the app as a server would, without the test conftest.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from app.security import hash_password, password_needs_rehash, verify_password

ROOT = Path(__file__).resolve().parents[2]
#: RFC 9106's second recommended option (argon2-cffi's default): 64 MiB, 3 passes.
MIN_MEMORY_KIB = 65536
MIN_TIME_COST = 3


def _production_hash(password: str) -> str:
    result = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys; from app.security import hash_password; print(hash_password(sys.argv[1]))",
            password,
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    return result.stdout.strip()


def _params(password_hash: str) -> dict[str, int]:
    match = re.fullmatch(r"\$argon2id\$v=19\$m=(\d+),t=(\d+),p=(\d+)\$[^$]+\$[^$]+", password_hash)
    assert match, password_hash
    m, t, p = (int(x) for x in match.groups())
    return {"m": m, "t": t, "p": p}


def test_production_hashes_are_not_cheap() -> None:
    params = _params(_production_hash("install-day-1"))
    assert params["m"] >= MIN_MEMORY_KIB
    assert params["t"] >= MIN_TIME_COST


def test_suite_hashes_are_cheap_and_production_hashes_still_verify() -> None:
    assert _params(hash_password("x" * 12)) == {"m": 8, "t": 1, "p": 1}
    made_by_server = _production_hash("install-day-1")
    assert verify_password(made_by_server, "install-day-1")
    assert not verify_password(made_by_server, "install-day-2")
    assert password_needs_rehash(made_by_server)  # the other parameters are noticed
