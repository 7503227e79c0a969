"""No body a client can send to the bench actions or the sites endpoint gives a 500.

Random JSON objects built from the real field names (and some junk), with NaN and Infinity
literals, wrong types and out-of-range numbers: each answer is a clear 2xx, 403, 409 or 422.
"""

from __future__ import annotations

import json

import pytest
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sqlalchemy.orm import Session

from app.db.models import User
from app.schemas.benches import BenchCreate
from app.services import benches as bench_service
from app.sim import ACTIONS
from tests.conftest import bearer

_PARAMS = sorted({p.name for spec in ACTIONS.values() for p in spec.params})
_json_values = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**63), max_value=2**63),
    st.floats(allow_nan=True, allow_infinity=True),
    # Control characters (NUL is a 500 on PostgreSQL) are issue 11's: refused there for every
    # text field at once.
    st.text(st.characters(codec="utf-8", exclude_categories=("Cc", "Cs")), max_size=20),
    st.lists(st.integers(), max_size=3),
    st.sampled_from(["north", "east", "cw", "up", "LN-12", "SN-1", "align", "manual"]),
)
_actions = st.one_of(st.sampled_from(sorted(ACTIONS)), _json_values)


@pytest.fixture
def auth(db: Session, supervisor: User) -> dict[str, str]:
    return bearer(db, supervisor)


@pytest.fixture
def bench_id(db: Session) -> int:
    body = BenchCreate(name="fuzz", latitude_deg=40.0, seed=3)
    return bench_service.create_bench(db, body, actor="test").id


_FUZZ = settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


@_FUZZ
@given(
    action=_actions,
    params=st.dictionaries(
        st.sampled_from([*_PARAMS, "expected_sequence", "junk"]), _json_values, max_size=4
    ),
)
def test_no_action_body_gives_500(
    client: TestClient, auth: dict[str, str], bench_id: int, action: object, params: dict
) -> None:
    body = {"action": action, **params}
    r = client.post(
        f"/api/v1/benches/{bench_id}/actions",
        content=json.dumps(body),
        headers={**auth, "content-type": "application/json"},
    )
    assert r.status_code in (200, 409, 422), (body, r.status_code, r.text[:300])
    if r.status_code == 422:
        assert r.json()["message"], body


@_FUZZ
@given(
    payload=st.dictionaries(
        st.sampled_from(
            [
                "name",
                "latitude_deg",
                "latitude_uncertainty_arcmin",
                "readout_device",
                "table_model",
                "platform_model",
                "junk",
            ]
        ),
        _json_values,
        max_size=6,
    )
)
def test_no_site_body_gives_500(client: TestClient, auth: dict[str, str], payload: dict) -> None:
    r = client.post(
        "/api/v1/sites",
        content=json.dumps(payload),
        headers={**auth, "content-type": "application/json"},
    )
    assert r.status_code in (201, 409, 422), (payload, r.status_code, r.text[:300])
