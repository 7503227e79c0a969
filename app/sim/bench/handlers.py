"""Each action spec bound to its handler, once, at import.

Every :class:`~app.sim.actions.ActionSpec` names its ``subsystem``: the handler module
(:mod:`app.sim.bench.platform`, :mod:`app.sim.bench.table` or
:mod:`app.sim.bench.instruments`) whose ``HANDLERS`` holds the function for that action.
:func:`bind_handlers` checks that every spec has exactly one handler there and no handler is
left without a spec, so a new action cannot be half added.

Examples
--------
>>> BOUND["tap_barrel"].handler.__module__
'app.sim.bench.table'
>>> BOUND["drift_run"].spec.subsystem
'platform'
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from app.sim.actions import ACTIONS, ActionSpec
from app.sim.bench import instruments, platform, table
from app.sim.bench.rig import Rig

__all__ = ["BOUND", "SUBSYSTEMS", "BoundAction", "Handler", "bind_handlers"]

Handler = Callable[[Rig, ActionSpec, dict[str, Any], np.random.Generator], dict[str, Any]]
"""An action handler: (rig, spec, validated params, the action's generator) → readings."""

SUBSYSTEMS: Mapping[str, Mapping[str, Handler]] = MappingProxyType(
    {
        "platform": platform.HANDLERS,
        "table": table.HANDLERS,
        "instruments": instruments.HANDLERS,
    }
)
"""Handler modules' ``HANDLERS`` by the subsystem name an :class:`ActionSpec` gives."""


@dataclass(frozen=True)
class BoundAction:
    """An action spec and the function that carries it out.

    Parameters
    ----------
    spec : ActionSpec
        The action.
    handler : Handler
        Its handler.
    """

    spec: ActionSpec
    handler: Handler


def bind_handlers(
    actions: Mapping[str, ActionSpec],
    subsystems: Mapping[str, Mapping[str, Handler]],
) -> Mapping[str, BoundAction]:
    """Bind every action spec to its subsystem's handler.

    Parameters
    ----------
    actions : mapping
        Action specs by name (:data:`app.sim.actions.ACTIONS`).
    subsystems : mapping
        Handlers by action name, per subsystem (:data:`SUBSYSTEMS`).

    Returns
    -------
    mapping
        :class:`BoundAction` by action name (read-only).

    Raises
    ------
    RuntimeError
        A spec names an unknown subsystem or has no handler there, or a handler has no spec.
    """
    bound: dict[str, BoundAction] = {}
    for name, spec in actions.items():
        handlers = subsystems.get(spec.subsystem)
        if handlers is None or name not in handlers:
            raise RuntimeError(
                f"action {name!r} names subsystem {spec.subsystem!r}, which has no handler for it"
            )
        bound[name] = BoundAction(spec, handlers[name])
    for sub, handlers in subsystems.items():
        for name in handlers:
            if name not in bound or bound[name].spec.subsystem != sub:
                raise RuntimeError(f"handler {sub}.{name} has no action spec naming it")
    return MappingProxyType(bound)


BOUND: Mapping[str, BoundAction] = bind_handlers(ACTIONS, SUBSYSTEMS)
"""Every action with its handler, by name."""
