"""The barrel's correction and the one-click suggestion that makes it (VI.B), shared by the
alignment, the averaging and the realignment analyses.

Sign convention: the difference angle δ (synchro − platen) is the table's 0° line east of north
(positive east); the barrel turns by −δ, a hand turn when far off and taps when near
(:func:`app.services.installation.compute_barrel_correction`, :mod:`app.stats.barrel`).
"""

from __future__ import annotations

from types import MappingProxyType

from app.schemas.installation import BarrelCorrectionIn, BarrelCorrectionOut
from app.services.installation import compute_barrel_correction
from app.services.run_analyses import Context, Figure, Suggestion
from app.services.run_analyses._text import degrees_minutes, east_of_north, signed

__all__ = ["barrel_correction", "barrel_suggestions", "delta_figure"]


def barrel_correction(
    azimuth_arcmin: float, ctx: Context, platen_azimuth_deg: float = 0.0
) -> BarrelCorrectionOut:
    """The barrel's turn for a synchro reading ``azimuth_arcmin`` at the platen's rotation, on
    the site's table (the ``/analysis/barrel-correction`` service's answer)."""
    return compute_barrel_correction(
        BarrelCorrectionIn(
            azimuth_arcmin=azimuth_arcmin,
            platen_azimuth_deg=platen_azimuth_deg,
            table_model=ctx.table_model,
        )
    )


def barrel_suggestions(c: BarrelCorrectionOut) -> tuple[Suggestion, ...]:
    """The barrel's hand turn or the next tap (VI.B); none when on north.

    Examples
    --------
    >>> c = BarrelCorrectionOut.model_construct(method="rotate", rotate_deg=-1.25)
    >>> barrel_suggestions(c)[0].label
    'Rotate the barrel −75.00′ (counter-clockwise seen from above, −1° 15.00′)'
    >>> c = BarrelCorrectionOut.model_construct(method="tap", tap_direction="cw", taps=1)
    >>> barrel_suggestions(c)[0].label
    'Tap the barrel clockwise (about 1 tap of 0.3′–1.5′ to go, reading between taps)'
    """
    if c.method == "rotate":
        sense = "clockwise" if c.rotate_deg > 0 else "counter-clockwise"
        whole = f", {degrees_minutes(c.rotate_deg)}" if abs(c.rotate_deg) >= 1.0 else ""
        return (
            Suggestion(
                "rotate_barrel",
                MappingProxyType({"degrees": round(c.rotate_deg, 4)}),
                f"Rotate the barrel {signed(c.rotate_deg * 60.0, '′')} "
                f"({sense} seen from above{whole})",
            ),
        )
    if c.method == "tap" and c.tap_direction is not None:
        sense = "clockwise" if c.tap_direction == "cw" else "counter-clockwise"
        return (
            Suggestion(
                "tap_barrel",
                MappingProxyType({"direction": c.tap_direction}),
                f"Tap the barrel {sense} (about {c.taps} tap{'s' if c.taps != 1 else ''} of "
                "0.3′–1.5′ to go, reading between taps)",
            ),
        )
    return ()


def delta_figure(c: BarrelCorrectionOut, label: str = "Difference angle δ") -> Figure:
    """δ against the facility's tolerance, with its sign and sense."""
    return Figure(
        label,
        c.difference_arcmin,
        "′",
        east_of_north(c.difference_arcmin, what="north (the table's 0° line)"),
        -c.tolerance_arcmin,
        c.tolerance_arcmin,
        c.verdict,
        f"tolerance ±{c.tolerance_arcmin * 60:.0f}″ (facility spec, II); δ = synchro − platen",
    )
