"""The maintenance logbook's use cases (thesis VIII; DESIGN.md §4, §5, §9): record gyrocompass
results, correct and exclude them, record realignments, and the running average with its
realignment recommendation, floor, shift detector and acceptance statistics.

Who may do what (the API and the pages both go through here):

- record a result: any signed-in user (technician and up);
- correct a result: the user who recorded it, or a supervisor or admin;
- exclude a result from the running average, record a realignment: supervisor or admin.

The running average is aggregated in SQL (``app/db/logbook.py``). The shift detector needs
the epoch's series in order, but only through a state of a few numbers
(:class:`~app.stats.control.ShiftDetectorState`): the state is kept per process, keyed by the
epoch and the detector's parameters, and checked against the epoch's stamp (its last result and
what has left the average) on every request; new results are fed to it, anything else rebuilds
it from the stored series.

The rooms: ``records`` (the writes and a record's history), ``listings`` (pages and exports),
``running`` (the running average, the detector cache, the charts) and ``_common``. Every use
case is importable from here (``from app.services import logbook as svc``).
"""

from app.services.logbook._common import public_result
from app.services.logbook.listings import (
    EXPORT_CHUNK,
    ResultQuery,
    check_listing,
    export_results,
    list_adjustments,
    list_exclusions,
    list_realignments,
    list_results,
)
from app.services.logbook.records import (
    correct_result,
    exclude_result,
    get_result,
    record_adjustment,
    record_realignment,
    record_result,
    result_history,
)
from app.services.logbook.running import (
    cached_running_average_json,
    charts,
    clear_caches,
    running_average,
    running_average_json,
)

__all__ = [
    "EXPORT_CHUNK",
    "ResultQuery",
    "cached_running_average_json",
    "charts",
    "check_listing",
    "clear_caches",
    "correct_result",
    "exclude_result",
    "export_results",
    "get_result",
    "list_adjustments",
    "list_exclusions",
    "list_realignments",
    "list_results",
    "public_result",
    "record_adjustment",
    "record_realignment",
    "record_result",
    "result_history",
    "running_average",
    "running_average_json",
]
