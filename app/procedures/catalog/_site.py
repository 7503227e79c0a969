"""Site set-up (DESIGN §1.1, thesis V.D, VI.C, VI.E, IV): the site's record confirmed as
measurements, what it means for the error budget, and the table placed roughly on north by
magnetic compass."""

from __future__ import annotations

from app.procedures.spec import BenchReading, Limits, Measurement, Procedure, Step

__all__ = ["ROUGH_PLACEMENT_DEG", "SITE_SETUP"]

ROUGH_PLACEMENT_DEG: float = 1.0
"""How close to north the compass must put the table's 0° line: V.D's "roughly aligned to
within one degree", the ψ₀ the error budget assumes (the gyrocompass takes out the rest)."""

SITE_SETUP = Procedure(
    name="site_setup",
    title="Site set-up",
    summary=(
        "Confirm the site's latitude and its uncertainty, the readout device and the table and "
        "platform models, see the fixed floor they put under the table's alignment, and place "
        f"the table's 0° line within {ROUGH_PLACEMENT_DEG:g}° of north by magnetic compass."
    ),
    thesis="V.D, VI.C, VI.E, IV",
    steps=(
        Step(
            key="site",
            title="Latitude, readout device, models",
            what=(
                "Type the site's latitude (north positive) and how well it is known, as the "
                "site's survey or map gives them. The app checks them against the site record "
                "and shows the error budget they set: the readout device and the table and "
                "platform models are the site record's."
            ),
            why=(
                "The latitude sets the Earth rate the platforms gyrocompass on; its error (about "
                "1′ for a site known to a mile, V.D) and the readout device (6′ angle indicator "
                "or 10″ synchro bridge, VI.C) are 'fixed errors for a particular test site and "
                "test equipment' (VI.E): averaging platforms cannot take them out."
            ),
            thesis="V.D, VI.C, VI.E, 5.60–5.64, 6.3–6.4",
            measurements=(
                Measurement(
                    "latitude_deg",
                    "Site latitude (north positive)",
                    "°",
                    -90.0,
                    90.0,
                    limits=Limits(
                        low=-85.0,
                        high=85.0,
                        source="beyond ±85° a platform cannot gyrocompass (sec φ diverges)",
                    ),
                    help="From the site survey or a map, decimal degrees, south negative.",
                ),
                Measurement(
                    "latitude_uncertainty_arcmin",
                    "Uncertainty of the latitude (1σ)",
                    "′",
                    0.0,
                    600.0,
                    help="1′ is a site known to about a mile (V.D).",
                ),
            ),
            analysis="site_budget",
            repeat_until_pass=True,
            max_attempts=5,
        ),
        Step(
            key="rough_placement",
            title="Place the table on north by compass",
            what=(
                "Set the platen to 0° rotation and 0° tilt, read the magnetic compass along the "
                "platen's 0° line and type the local magnetic declination (east positive). The "
                "app gives the true heading of the 0° line and the barrel turn that brings it "
                f"onto north; turn the barrel and read again until within ±{ROUGH_PLACEMENT_DEG:g}°."
            ),
            why=(
                "The self-alignment analysis assumes the platform starts 'roughly aligned to "
                "some external heading reference such as a magnetic compass corrected for local "
                "variation' (IV), within a degree (V.D); the gyrocompass loop takes out the rest "
                "and the platform then aligns the table to seconds of arc (VI.B)."
            ),
            thesis="IV, V.D, VI.B",
            actions=("set_table", "read_compass", "rotate_barrel"),
            measurements=(
                Measurement(
                    "compass_heading_deg",
                    "Compass heading of the platen's 0° line",
                    "°",
                    0.0,
                    360.0,
                    reading=BenchReading("read_compass", "heading_deg"),
                    help="Read the card along the 0° line, degrees clockwise from magnetic north.",
                ),
                Measurement(
                    "magnetic_declination_deg",
                    "Magnetic declination (east positive)",
                    "°",
                    -60.0,
                    60.0,
                    help=(
                        "From the chart or the geomagnetic model for the site, east positive. "
                        "The simulated bench's compass is already corrected for the local "
                        "variation: type 0 there."
                    ),
                ),
            ),
            analysis="rough_placement",
            repeat_until_pass=True,
            max_attempts=6,
        ),
    ),
)
