"""The benchmark's baseline: a bare FastAPI app, ``uvicorn benchmarks.echo_app:app``.

``GET /echo`` answers a constant JSON object; ``POST /echo`` answers the JSON body it was sent.
Both are plain ``def`` endpoints, as the app's are, so they run on the same thread pool.
"""

from __future__ import annotations

from typing import Any

from fastapi import Body, FastAPI

__all__ = ["app"]

app = FastAPI(openapi_url=None, docs_url=None, redoc_url=None)


@app.get("/echo")
def echo_get() -> dict[str, str]:
    return {"status": "ok"}


@app.post("/echo")
def echo_post(body: dict[str, Any] = Body(...)) -> dict[str, Any]:
    return body
