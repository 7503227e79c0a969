"""The numbers of the bench page's SVG views of the tilt table (from above and from the side).

Drawn to scale in inches. The leveling plate's screw circle, pitch and screw azimuths are the
simulated table's (:data:`app.sim.TABLE_MODELS`); the PI-2 envelope is thesis III.A.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from app.sim import TABLE_MODELS
from app.sim.table import INCH_M

__all__ = [
    "MOUNT_HOLE_SPACING_IN",
    "PLATEN_DIAMETER_IN",
    "SCREW_EXAGGERATION",
    "SCREW_PITCH_IN_PER_TURN",
    "SCREW_RADIUS_IN",
    "TABLE_DEPTH_IN",
    "TABLE_HEIGHT_IN",
    "TABLE_WIDTH_IN",
    "plane_slopes",
    "table_drawing",
]

_PI2 = TABLE_MODELS["PI-2"].geometry

#: PI-2 envelope (thesis III.A: 17 in wide × 12 5/8 in deep × 7 in high when level), platen,
#: leveling-screw circle, lead and azimuths: all from the one geometry source in app.sim.
TABLE_WIDTH_IN = _PI2.width_m / INCH_M
TABLE_DEPTH_IN = _PI2.depth_m / INCH_M
TABLE_HEIGHT_IN = _PI2.height_m / INCH_M
PLATEN_DIAMETER_IN = _PI2.platen_diameter_m / INCH_M
SCREW_RADIUS_IN = _PI2.screw_radius_m / INCH_M
SCREW_PITCH_IN_PER_TURN = _PI2.screw_pitch_m_per_turn / INCH_M
SCREW_AZIMUTHS_DEG = tuple(math.degrees(a) for a in _PI2.screw_azimuths_rad)
#: Screw heights (and the tilt they give) are drawn this many times larger than they are.
SCREW_EXAGGERATION = 10.0
#: Platform outline: the thesis gives only the 10 in spacing of the three mounting holes (VI.E).
PLATFORM_OUTLINE_IN = 12.0
MOUNT_HOLE_SPACING_IN = _PI2.mount_hole_spacing_m / INCH_M
PLATE_THICKNESS_IN = 0.75


def plane_slopes(pts: Sequence[tuple[float, float]], z: Sequence[float]) -> tuple[float, float]:
    """Slopes (dz/dx, dz/dy) of the plane through three points ``(x, y, z)``."""
    (x1, y1), (x2, y2), (x3, y3) = pts
    z1, z2, z3 = z
    det = (x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1)
    gx = ((z2 - z1) * (y3 - y1) - (z3 - z1) * (y2 - y1)) / det
    gy = ((x2 - x1) * (z3 - z1) - (x3 - x1) * (z2 - z1)) / det
    return gx, gy


def table_drawing(table: Mapping[str, Any], mounted: bool) -> dict[str, Any]:
    """Numbers for the SVG views (inches; SVG x east, y south; angles clockwise from above).

    The base's 0° line is drawn along its 12 5/8 in depth, the tilt axis (its 90°–270° line,
    app.sim.table) along the 17 in width. North is drawn as the table was installed: its 0°
    line on north when the barrel scale reads 0 (the hidden installation error is what the
    alignment finds). The platen pivots about the tilt axis at its 0° edge; the 0° side goes
    down as it tilts (thesis VII.A.2: tilting pitches the north accelerometer down).
    """
    barrel = float(table.get("barrel_scale_deg") or 0.0)
    platen = float(table.get("azimuth_deg") or 0.0)
    tilt = float(table.get("tilt_deg") or 0.0)
    cos_t = math.cos(math.radians(tilt))
    r = PLATEN_DIAMETER_IN / 2
    turns_map = table.get("leveling_screw_turns") or {}
    turns = [float(turns_map.get(str(i + 1), 0.0)) for i in range(3)]
    heights = [t * SCREW_PITCH_IN_PER_TURN * SCREW_EXAGGERATION for t in turns]
    # Plane through the (exaggerated) screw tops: z = c + gx·north + gy·east.
    pts = [
        (
            SCREW_RADIUS_IN * math.cos(math.radians(a)),
            SCREW_RADIUS_IN * math.sin(math.radians(a)),
        )
        for a in SCREW_AZIMUTHS_DEG
    ]
    gx, gy = plane_slopes(pts, heights)
    b = math.radians(barrel)
    slope_along = gx * math.cos(b) + gy * math.sin(b)
    lift = sum(heights) / 3
    screws: list[dict[str, Any]] = []
    for i, (a, h) in enumerate(zip(SCREW_AZIMUTHS_DEG, heights, strict=True)):
        side_s = SCREW_RADIUS_IN * math.cos(math.radians(a - barrel))
        screws.append(
            {
                "n": i + 1,
                "x": SCREW_RADIUS_IN * math.sin(math.radians(a)),
                "y": -SCREW_RADIUS_IN * math.cos(math.radians(a)),
                "side_s": side_s,
                # SVG y of the plate's underside above this screw in the side view
                "side_top": PLATE_THICKNESS_IN - lift - side_s * slope_along,
                "height": h,
                "turns": turns[i],
            }
        )
    # screws seen one behind the other in the side view share one label ("2, 3")
    for sc in screws:
        same = [o["n"] for o in screws if abs(o["side_s"] - sc["side_s"]) < 0.8]
        sc["side_label"] = ", ".join(map(str, same)) if sc["n"] == same[0] else ""
    return {
        "plate_lift": lift,
        "barrel_deg": barrel,
        "platen_deg": platen,
        "tilt_deg": tilt,
        "cos_tilt": cos_t,
        "platen_r": r,
        "platen_shift": -r * (1 - cos_t),
        "width": TABLE_WIDTH_IN,
        "depth": TABLE_DEPTH_IN,
        "height": TABLE_HEIGHT_IN,
        "screw_r": SCREW_RADIUS_IN,
        "screws": screws,
        "screw_exaggeration": SCREW_EXAGGERATION,
        "plate_tilt_deg": math.degrees(math.atan(slope_along)),
        "mounted": mounted,
        "platform": PLATFORM_OUTLINE_IN,
        "holes": [
            (
                MOUNT_HOLE_SPACING_IN / math.sqrt(3) * math.sin(math.radians(a)),
                -MOUNT_HOLE_SPACING_IN / math.sqrt(3) * math.cos(math.radians(a)),
            )
            for a in (0.0, 120.0, 240.0)
        ],
    }
