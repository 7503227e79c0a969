"""The bench pages: the list of benches with a create form, and one page per bench.

A bench page shows the tilt table drawn to scale (from above and from the side), the mounted
platform, the instruments' last readings, the newest events of the log, a strip chart of a
drift run played back in simulated time, and controls for every action of
:data:`app.sim.ACTIONS`, generated from its parameter specs. Supervisors also see the hidden
truth and its grade (:mod:`app.services.grading`).

Modules: :mod:`~app.web.benches.routes` (the router), :mod:`~app.web.benches.controls` (the
action forms), :mod:`~app.web.benches.drawing` (the SVG views' numbers),
:mod:`~app.web.benches.formatting` (the Jinja filters), :mod:`~app.web.benches.panels` (the
read-outs built from bounded queries).
"""

from app.web.benches.controls import ACTION_GROUPS, action_groups, parse_action_form
from app.web.benches.drawing import table_drawing
from app.web.benches.formatting import format_hms, format_value, key_readings
from app.web.benches.routes import router

__all__ = [
    "ACTION_GROUPS",
    "action_groups",
    "format_hms",
    "format_value",
    "key_readings",
    "parse_action_form",
    "router",
    "table_drawing",
]
