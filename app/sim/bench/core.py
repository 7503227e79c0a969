"""The :class:`Bench`: validate an action, run its handler, roll back on error, record it.

Examples
--------
>>> b = Bench.new(BenchConfig(latitude_deg=40.0, seed=7))
>>> b.apply("tap_barrel", {"direction": "cw"}, 1).readings
{'direction': 'cw', 'action_time_s': 5.0}
"""

from __future__ import annotations

from typing import Any

from app.sim.actions import InvalidAction, validate_params
from app.sim.bench import views
from app.sim.bench.handlers import BOUND
from app.sim.bench.rig import Rig
from app.sim.bench.state import (
    ActionResult,
    BenchConfig,
    BenchState,
    copy_json,
    copy_state,
    state_from_snapshot,
    state_to_snapshot,
)
from app.sim.rng import event_rng

__all__ = ["Bench"]


class Bench:
    """A simulated bench (see :mod:`app.sim.bench`). Build with :meth:`new`.

    Parameters
    ----------
    config : BenchConfig
        The configuration.
    state : BenchState, optional
        Internal: a restored state.
    """

    def __init__(self, config: BenchConfig, state: BenchState | None = None) -> None:
        self.config = config
        self._rig = Rig(config, state)

    @classmethod
    def new(cls, config: BenchConfig) -> Bench:
        """A fresh bench: table installed, nothing mounted, clock at 0.

        Parameters
        ----------
        config : BenchConfig
            The configuration.

        Returns
        -------
        Bench
            The bench.
        """
        return cls(config)

    def to_snapshot(self) -> dict[str, Any]:
        """The mutable state as a JSON-serialisable dict (truth is redrawn from the seed)."""
        return state_to_snapshot(self._rig.state)

    @classmethod
    def from_snapshot(cls, config: BenchConfig, snapshot: dict[str, Any]) -> Bench:
        """Restore a bench from :meth:`to_snapshot` output (also after a JSON round trip).

        Parameters
        ----------
        config : BenchConfig
            The bench's configuration (the snapshot does not repeat it).
        snapshot : dict
            A snapshot.

        Returns
        -------
        Bench
            A bench whose future equals the snapshotted bench's.

        Raises
        ------
        ValueError
            For a snapshot of another version or shape.
        """
        return cls(config, state_from_snapshot(snapshot))

    def apply(self, action: str, params: dict[str, Any] | None, sequence: int) -> ActionResult:
        """Apply one technician action.

        Parameters
        ----------
        action : str
            Action name (:data:`app.sim.actions.ACTIONS`).
        params : dict
            Its parameters.
        sequence : int
            The event's sequence number: seeds the action's randomness.

        Returns
        -------
        ActionResult
            Clock after the action and the readings.

        Raises
        ------
        InvalidAction
            Unknown action or bad parameter (nothing changes).
        ActionNotAllowed
            The bench is not in the state the action needs (nothing changes).
        """
        p = validate_params(action, params)
        if isinstance(sequence, bool) or not isinstance(sequence, int):
            raise InvalidAction(f"sequence must be an integer, got {sequence!r}")
        rig = self._rig
        saved = copy_state(rig.state)
        try:
            bound = BOUND[action]
            readings = bound.handler(rig, bound.spec, p, event_rng(self.config.seed, sequence))
            if bound.spec.time_s is not None:
                readings.setdefault("action_time_s", bound.spec.time_s)
        except Exception:
            rig.state = saved
            raise
        s = rig.state
        s.last_action = action
        s.last_sequence = sequence
        s.last_readings = readings
        return ActionResult(sim_time_s=float(s.sim_time_s), readings=copy_json(readings))

    def public_state(self) -> dict[str, Any]:
        """What a technician may see (settings, modes, clock, last readings; never truth).

        Returns
        -------
        dict
            JSON-serialisable view (:func:`app.sim.bench.views.public_state`).
        """
        return views.public_state(self._rig)

    def shelf(self) -> list[dict[str, Any]]:
        """The units on the bench's shelf, as a technician sees them (never their faults).

        Returns
        -------
        list of dict
            See :func:`app.sim.bench.views.shelf`.
        """
        return views.shelf(self._rig)

    def truth(self) -> dict[str, Any]:
        """The hidden true values now in effect (supervisor/trainer view, API.md).

        Returns
        -------
        dict
            See :func:`app.sim.bench.views.truth`.
        """
        return views.truth(self._rig)
