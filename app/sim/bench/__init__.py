"""The simulated bench: a platform on a rotary tilt table with its instruments, event-sourced.

A :class:`Bench` is a pure function of its :class:`BenchConfig` and the ordered actions
applied to it (DESIGN.md §2). It holds no random generator between actions: every draw comes
from :mod:`app.sim.rng` streams keyed by the bench seed and the unit serial, the run number
or the event sequence. Its mutable state is a small JSON-serialisable record
(:meth:`Bench.to_snapshot`); a unit's true errors and the site's truth are redrawn from the
seed when a bench is restored (:meth:`Bench.from_snapshot`).

Simulated time advances only with actions: ``align``, ``drift_run`` and ``wait`` by their
duration, every other action by the fixed time in :data:`app.sim.actions.ACTIONS`. While the loops run
(align, navigate) the platform's errors evolve through every action
(:mod:`app.sim.dynamics`, exact solutions of the physics loop models).

Where things are
----------------
* :mod:`~app.sim.bench.state` — :class:`BenchConfig`, the state record, snapshots;
* :mod:`~app.sim.bench.rig` — the hardware, hidden truth and clock the handlers act on;
* :mod:`~app.sim.bench.platform`, :mod:`~app.sim.bench.table`,
  :mod:`~app.sim.bench.instruments` — the action handlers per subsystem;
* :mod:`~app.sim.bench.handlers` — each :class:`~app.sim.actions.ActionSpec` bound to its
  handler (the spec's ``subsystem`` names the module);
* :mod:`~app.sim.bench.views` — the technician's view, the shelf and the supervisor's truth;
* :mod:`~app.sim.bench.core` — :class:`Bench` itself (validate, apply, roll back).

Examples
--------
>>> b = Bench.new(BenchConfig(latitude_deg=40.0, seed=1))
>>> serial = b.shelf()[0]["serial"]  # a unit on the bench's shelf
>>> r = b.apply("mount_platform", {"model": "LN-12", "serial": serial}, 1)
>>> b.public_state()["mode"]
'caged'
>>> r = b.apply("align", {"duration_s": 3600}, 2)
>>> sorted(b.apply("read_synchros", {}, 3).readings)[1:3]
['azimuth_arcmin', 'level_east_west_arcmin']
"""

from app.sim.bench.core import Bench
from app.sim.bench.platform import MAX_ROUGH_TILT_DEG
from app.sim.bench.rig import SEGMENT_S
from app.sim.bench.state import SNAPSHOT_VERSION, ActionResult, BenchConfig

__all__ = [
    "MAX_ROUGH_TILT_DEG",
    "SEGMENT_S",
    "SNAPSHOT_VERSION",
    "ActionResult",
    "Bench",
    "BenchConfig",
]
