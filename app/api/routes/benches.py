"""Benches (simulated hardware). The listing exists now; the bench issue adds the rest."""

from __future__ import annotations

from fastapi import APIRouter

from app.api.schemas import ApiModel
from app.deps import ApiUser

router = APIRouter(tags=["benches"])


class BenchPublic(ApiModel):
    id: int
    name: str
    latitude_deg: float


class BenchesPublic(ApiModel):
    data: list[BenchPublic]
    count: int


@router.get("/benches", response_model=BenchesPublic, summary="All benches")
def list_benches(_user: ApiUser) -> BenchesPublic:
    return BenchesPublic(data=[], count=0)
