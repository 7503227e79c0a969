"""Typed bench action bodies, generated from the action specs (API.md, "Benches").

One pydantic model per :class:`app.sim.ActionSpec` (:data:`ACTION_MODELS`), built by
:func:`pydantic.create_model` from its :class:`app.sim.ParamSpec` s: a number becomes a finite
``float`` with the spec's range (``ge``/``le``), a choice a ``Literal`` of its choices and
accepted spellings, a string a ``str`` of at most ``max_length`` characters with a non-blank
character; optional parameters take ``None`` (or their default) when omitted; every model has
``action: Literal[NAME]`` and an optional ``expected_sequence`` (an integer ≥ 0), and forbids
unknown fields. :data:`BenchActionRequest` is their union, discriminated on ``action``, so
``/openapi.json`` documents every action's parameters.

The JSON accepted is the API's: ``{"action": NAME, ...params, "expected_sequence"?}`` with the
parameters at the top level, ``{"action": "navigate"}`` for an action without parameters.
:func:`to_call` turns a validated body into the arguments of :func:`app.sim.validate_params`
and the service (which still validate: the simulation's own check stays the authority).

Examples
--------
>>> body = BENCH_ACTION_ADAPTER.validate_python({"action": "align", "duration_s": 3600})
>>> type(body).__name__, to_call(body)
('AlignAction', ('align', {'duration_s': 3600.0}, None))
>>> to_call(BENCH_ACTION_ADAPTER.validate_python({"action": "navigate", "expected_sequence": 7}))
('navigate', {}, 7)
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import TYPE_CHECKING, Annotated, Any, ClassVar, Literal, Union

from pydantic import BeforeValidator, Field, StrictInt, TypeAdapter, create_model
from pydantic.fields import FieldInfo

from app.schemas.base import RequestModel, no_bool
from app.sim import ACTIONS, ActionSpec, ParamSpec

__all__ = [
    "ACTION_MODELS",
    "BENCH_ACTION_ADAPTER",
    "BenchActionBody",
    "BenchActionRequest",
    "action_model",
    "to_call",
]


class BenchActionBody(RequestModel):
    """Common base of every generated action body (the fields every action has)."""

    RULES: ClassVar[dict[str, str]] = {
        "serial": "must name a unit on this bench's shelf (GET /api/v1/benches/{bench_id}/shelf)"
    }

    action: str = Field(description="The action's name")
    expected_sequence: StrictInt | None = Field(
        default=None,
        ge=0,
        description=(
            "The bench's sequence you last saw: 409 instead of acting on a bench that changed "
            "meanwhile"
        ),
    )


def _describe(p: ParamSpec) -> str:
    text = p.description
    if p.unit:
        text += f" [{p.unit}]"
    if p.aliases:
        spellings = ", ".join(repr(a) for a in p.aliases)
        text += f"; also written {spellings}"
    return text


def _field(p: ParamSpec) -> tuple[Any, FieldInfo]:
    """The (type, FieldInfo) of one parameter."""
    kind: Any
    if p.kind == "number":
        if p.minimum is None or p.maximum is None:
            raise ValueError(f"number parameter {p.name} needs a minimum and a maximum")
        kind = Annotated[float, Field(ge=p.minimum, le=p.maximum, allow_inf_nan=False)]
    elif p.kind == "choice":
        values = (*p.choices, *(a for a in p.aliases if a not in p.choices))
        kind = Annotated[Literal[values], BeforeValidator(no_bool)]
    elif p.kind == "string":
        kind = Annotated[str, Field(min_length=1, max_length=p.max_length, pattern=r"\S")]
    else:
        raise ValueError(f"parameter {p.name}: unknown kind {p.kind!r}")
    description = _describe(p)
    if p.required:
        return kind, Field(description=description)
    return kind | None, Field(default=p.default, description=description)


def _model_name(action: str) -> str:
    return "".join(part.capitalize() for part in action.split("_")) + "Action"


def action_model(spec: ActionSpec) -> type[BenchActionBody]:
    """The pydantic model of one action's body, generated from its spec.

    Parameters
    ----------
    spec : ActionSpec
        The action.

    Returns
    -------
    type
        A :class:`BenchActionBody` subclass named after the action (``AlignAction``).
    """
    takes = f" Takes {spec.time_s:g} s of bench time." if spec.time_s is not None else ""
    fields: dict[str, Any] = {
        "action": (Literal[spec.name], Field(description="The action's name")),
        **{p.name: _field(p) for p in spec.params},
    }
    model = create_model(
        _model_name(spec.name),
        __base__=BenchActionBody,
        __doc__=f"{spec.description.rstrip('.')} (thesis {spec.thesis}).{takes}",
        __module__=__name__,
        **fields,
    )
    # The bench's state decides much (what is mounted, where the table stands), and some
    # actions tie their parameters together: the message starts with the action's name.
    model.RULES = {
        spec.name: "the bench's current state and the rules between this action's parameters "
        "(the message says which)"
    }
    return model


ACTION_MODELS: Mapping[str, type[BenchActionBody]] = MappingProxyType(
    {name: action_model(spec) for name, spec in ACTIONS.items()}
)
"""The body model of every action, by name."""

if TYPE_CHECKING:
    BenchActionRequest = BenchActionBody
else:
    BenchActionRequest = Annotated[
        Union[tuple(ACTION_MODELS.values())],  # noqa: UP007 (a union built at run time)
        Field(discriminator="action"),
    ]
"""Body of ``POST /api/v1/benches/{id}/actions``: the action models, discriminated on
``action`` (for type checkers, their common base :class:`BenchActionBody`)."""

BENCH_ACTION_ADAPTER: TypeAdapter[BenchActionBody] = TypeAdapter(BenchActionRequest)
"""Validates a body (``validate_python`` / ``validate_json``) and gives its JSON schema."""


def to_call(body: BenchActionBody) -> tuple[str, dict[str, Any], int | None]:
    """The action, its parameters and ``expected_sequence`` of a validated body.

    Parameters
    ----------
    body : BenchActionBody
        A validated body (one of :data:`ACTION_MODELS`).

    Returns
    -------
    tuple
        ``(action, params, expected_sequence)``: ``params`` holds the parameters the client
        sent (numbers as float, omitted ones left out), ready for
        :func:`app.sim.validate_params` and the service.
    """
    params = body.model_dump(exclude_unset=True, exclude={"action", "expected_sequence"})
    return body.action, params, body.expected_sequence
