"""The procedures, as data (``../shared/API.md``'s names; thesis chapters VI–VIII).

Each is a :class:`~app.procedures.spec.Procedure`: adding one is adding an entry to one of this
package's modules and to :data:`PROCEDURES`, no page code. A step's ``analysis`` names the
computation the run service makes from its measurements (``app.services.run_analyses``, over the
same functions the API's ``/analysis/…`` endpoints answer with); its measurements say where the
simulated bench gives each value and what range a technician may type from a real instrument.

Examples
--------
>>> [s.key for s in PROCEDURES["table_leveling"].steps]
['clear_platen', 'level']
>>> PROCEDURES["accelerometer_bias_nulling"].needs_platform
True
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from app.procedures.catalog._azimuth import MULTI_PLATFORM_AVERAGING, TABLE_AZIMUTH_ALIGNMENT
from app.procedures.catalog._installation import BIAS_NULLING, TABLE_LEVELING
from app.procedures.catalog._maintenance import ACCEPTANCE_TESTS, REALIGNMENT
from app.procedures.catalog._platform import GYRO_DRIFT_TRIMMING, PLATFORM_VALIDATION
from app.procedures.catalog._site import SITE_SETUP
from app.procedures.spec import Procedure

__all__ = ["PROCEDURES"]

PROCEDURES: Mapping[str, Procedure] = MappingProxyType(
    {
        p.name: p
        for p in (
            SITE_SETUP,
            BIAS_NULLING,
            GYRO_DRIFT_TRIMMING,
            PLATFORM_VALIDATION,
            TABLE_LEVELING,
            TABLE_AZIMUTH_ALIGNMENT,
            MULTI_PLATFORM_AVERAGING,
            ACCEPTANCE_TESTS,
            REALIGNMENT,
        )
    }
)
"""Every procedure by name, in the order a new site works through them."""
