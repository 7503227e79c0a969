"""Simulated rotary tilt table (Société Genevoise PI-2, thesis III.A) and its installation.

Geometry (frames of :mod:`app.sim.geometry`)
--------------------------------------------
The leveling plate stands on three leveling screws; its tilt is world-fixed (the barrel
turns on it). The barrel carries the whole table: its heading ``m`` is the azimuth of the
table's 0° line east of true north (the hidden *azimuth misalignment* while the rotation scale
reads 0°). On the barrel the cradle tilts the platen by ``T`` about the base's 90°–270° line
(0°…90°, one direction), and the platen turns by ``A`` on the cradle. The platform case sits on
the adapter plate with a small mounting rotation. The case → world rotation is::

    C_case = R_level · R_z(m) · R_y(−T) · R_z(A) · R_mount

with R_level the small rotation (τ_N about north, τ_E about east) of the leveling plate.

Senses (the one place they are defined; :func:`case_dcm`). Rotations are right-handed in the
NED frame of :mod:`app.sim.geometry`: ``m`` and ``A`` turn clockwise seen from above (the
platen scale reads clockwise), and the tilt **lowers the base's 0° side**: R_y(−T) about the
base's 90° line, applied before the platen rotation, so at A = 0° a platform whose north
axis lies on the platen's 0° line is pitched nose down by T (thesis VII.A.2: "tilted to
30° 00′ which puts the north accelerometer in a 30° pitch down position"). The
accelerometers sense specific force along their input axes (a level platform's vertical
accelerometer reads +1 g, :func:`app.sim.bench.instruments.specific_force`), so caged to the
case at platen rotation A and tilt T a level, aligned table gives::

    north = −g sin T cos A,   east = +g sin T sin A,   vertical = +g cos T

— at A = 0° the north accelerometer reads −g sin 30° = −0.5 g and the vertical +g cos 30° =
+0.866 g; at 90° the east one is pitched *up* (+g sin T), at 180° the north one is, and at
270° the east one is pitched down (−g sin T). The gimbal pickoffs then read the case against
the stable element (:meth:`app.sim.bench.rig.Rig.gimbal_angles`): azimuth +A (case clockwise
of the stable element), and for the tilt a rotation −T about the tilt axis, i.e. level E/W
−T at A = 0° (the case's north side down), level N/S −T at A = 90° (the case's east side,
over the base's 180° side, up), and +T at 180° and 270° respectively.

Spec values (thesis III.A, VI.B, VI.E)
--------------------------------------
* platen rotation read with the second vernier to 5″ (setting error uniform ±2.5″), tilt
  0–90° read to 15″ by interpolation (setting error uniform ±7.5″);
* installation: azimuth of the 0° line from rough placement σ 2° ("a few degrees", a
  magnetic compass corrected for variation, thesis IV), leveling-plate tilts σ 1′ per axis
  (roughly leveled with a machinist's level);
* envelope 17 in wide × 12⅝ in deep × 7 in high when level, 7⅞ in platen (III.A); the
  base's 0° line runs along its depth, the tilt axis along its width (:data:`PI2_GEOMETRY`);
* three leveling screws at 0°, 120°, 240° (world; the leveling plate is installed with screw 1
  toward north, under the base's 0° line), on a 5.5 in radius, inside the 12⅝ in depth with
  0.8 in to spare; 0.5 mm per turn (one turn of screw 1 ≈ 8.2′ of tilt), ±10 turns;
  backlash 0.02 turn (the play between the screw and its nut: after a reversal the first
  0.02 turn does nothing, ≈ 10″ of tilt for screw 1, two vial divisions) and a resolution of
  0.005 turn (the smallest turn a hand gives a knurled screw; a turn by less does nothing,
  ≈ 2.5″ for screw 1, half a vial division). The plate is installed with every screw last
  turned up (raised to take the plate's weight), so a first raise moves at once and a first
  lowering first takes up the play (:func:`screw_rise_turns`);
* barrel turned by hand: error σ = 1 % of the turn + 3′; a lead-hammer tap moves it by a
  random 0.3′–1.5′ in the tapped direction;
* mounting repeatability ≤ 20″ (VI.E): uniform ±20″ about each axis, drawn at each mount.

Examples
--------
>>> tilt = screw_tilt_rad((1.0, 0.0, 0.0))
>>> round(tilt[1] / 2.9088820866572158e-04, 2)  # one turn of screw 1 (north): θ_E in arcmin
8.2
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from app.physics.readout import MOUNTING_REPEATABILITY_ARCSEC
from app.physics.units import ARCMIN_RAD, ARCSEC_RAD, DEG_RAD
from app.sim.geometry import rot_x, rot_y, rot_z
from app.sim.instruments import COMPASS, READOUT_DEVICES, SPIRIT_LEVEL

__all__ = [
    "INCH_M",
    "PI2_GEOMETRY",
    "TABLE_MODELS",
    "SiteTruth",
    "TableGeometry",
    "TableSpec",
    "case_dcm",
    "draw_site",
    "level_dcm",
    "screw_rise_turns",
    "screw_tilt_rad",
]

FloatArray = npt.NDArray[np.float64]

INCH_M: float = 0.0254
"""One inch, m (the PI-2 is specified in inches, thesis III.A)."""


@dataclass(frozen=True)
class TableGeometry:
    """Dimensions of a rotary tilt table and its leveling plate (the one geometry source).

    Parameters
    ----------
    width_m : float
        Envelope width, along the tilt axis (the base's 90°–270° line), m.
    depth_m : float
        Envelope depth, along the base's 0° line, m.
    height_m : float
        Envelope height when level, m.
    platen_diameter_m : float
        Platen diameter, m.
    screw_radius_m : float
        Radius of the leveling-screw circle, m; every screw lies inside the base.
    screw_azimuths_rad : tuple of float
        Azimuths of screws 1, 2, 3 (world; screw 1 toward north, under the base's 0° line), rad.
    screw_pitch_m_per_turn : float
        Leveling-screw lead, m per turn.
    mount_hole_spacing_m : float
        Spacing of the platform's three mounting holes on the adapter plate, m (VI.E).

    Raises
    ------
    ValueError
        When a leveling screw would stand outside the base.

    Examples
    --------
    >>> [round(x / INCH_M, 3) for x in PI2_GEOMETRY.screw_positions_m()[0]]
    [5.5, 0.0]
    """

    width_m: float
    depth_m: float
    height_m: float
    platen_diameter_m: float
    screw_radius_m: float
    screw_azimuths_rad: tuple[float, float, float]
    screw_pitch_m_per_turn: float
    mount_hole_spacing_m: float

    def __post_init__(self) -> None:
        for i, (north, east) in enumerate(self.screw_positions_m()):
            if abs(north) > self.depth_m / 2 or abs(east) > self.width_m / 2:
                raise ValueError(
                    f"leveling screw {i + 1} at ({north:.3f}, {east:.3f}) m stands outside the "
                    f"{self.width_m:.3f} m × {self.depth_m:.3f} m base"
                )

    def screw_positions_m(self) -> tuple[tuple[float, float], ...]:
        """(north, east) of screws 1, 2, 3 from the base's centre, m."""
        r = self.screw_radius_m
        return tuple((r * math.cos(a), r * math.sin(a)) for a in self.screw_azimuths_rad)


PI2_GEOMETRY = TableGeometry(
    width_m=17.0 * INCH_M,
    depth_m=12.625 * INCH_M,
    height_m=7.0 * INCH_M,
    platen_diameter_m=7.875 * INCH_M,
    screw_radius_m=5.5 * INCH_M,
    screw_azimuths_rad=(0.0, 120.0 * DEG_RAD, 240.0 * DEG_RAD),
    screw_pitch_m_per_turn=0.5e-3,
    mount_hole_spacing_m=10.0 * INCH_M,
)
"""Société Genevoise PI-2 (thesis III.A: 17 in × 12⅝ in × 7 in, 7⅞ in platen; VI.E: 10 in
mounting-hole spacing). The leveling plate's screw circle (5.5 in) is this simulation's
choice: the thesis gives no dimension, only that the screws sit on the leveling plate."""


@dataclass(frozen=True)
class TableSpec:
    """Statistics and mechanics of a rotary tilt table model (see the module docstring).

    Parameters
    ----------
    model : str
        Model name.
    azimuth_setting_error_rad : float
        Half-width of the uniform platen rotation setting error, rad.
    tilt_setting_error_rad : float
        Half-width of the uniform platen tilt setting error, rad.
    max_tilt_rad : float
        Largest platen tilt, rad.
    installation_azimuth_sigma_rad : float
        1σ heading of the 0° line after rough placement, rad.
    installation_tilt_sigma_rad : float
        1σ leveling-plate tilt per axis after installation, rad.
    geometry : TableGeometry
        Dimensions and the leveling screws' positions and lead.
    screw_range_turns : float
        Each screw moves ± this many turns.
    screw_backlash_turns : float
        Play between each leveling screw and its nut, turns: after a reversal of the direction
        of turning, this much turn of the knob moves nothing (:func:`screw_rise_turns`).
    screw_resolution_turns : float
        Smallest turn a leveling screw can be given, turns: a turn by less does nothing.
    barrel_error_fraction : float
        1σ hand-rotation error as a fraction of the rotation.
    barrel_error_floor_rad : float
        1σ hand-rotation error floor, rad.
    tap_min_rad : float
        Smallest lead-hammer tap increment, rad.
    tap_max_rad : float
        Largest lead-hammer tap increment, rad.
    barrel_scale_resolution_deg : float
        Resolution of the barrel's rotation ring, degrees.
    mounting_repeatability_rad : float
        Half-width of the uniform mounting error about each axis, rad.
    """

    model: str
    azimuth_setting_error_rad: float = 2.5 * ARCSEC_RAD
    tilt_setting_error_rad: float = 7.5 * ARCSEC_RAD
    max_tilt_rad: float = 90.0 * DEG_RAD
    installation_azimuth_sigma_rad: float = 2.0 * DEG_RAD
    installation_tilt_sigma_rad: float = 1.0 * ARCMIN_RAD
    geometry: TableGeometry = PI2_GEOMETRY
    screw_range_turns: float = 10.0
    screw_backlash_turns: float = 0.02
    screw_resolution_turns: float = 0.005
    barrel_error_fraction: float = 0.01
    barrel_error_floor_rad: float = 3.0 * ARCMIN_RAD
    tap_min_rad: float = 0.3 * ARCMIN_RAD
    tap_max_rad: float = 1.5 * ARCMIN_RAD
    barrel_scale_resolution_deg: float = 0.1
    mounting_repeatability_rad: float = MOUNTING_REPEATABILITY_ARCSEC * ARCSEC_RAD


TABLE_MODELS: dict[str, TableSpec] = {"PI-2": TableSpec(model="PI-2")}
"""Table models (Société Genevoise PI-2, thesis Fig 4)."""


@dataclass(frozen=True)
class SiteTruth:
    """Hidden truth of one site (bench), drawn once from the bench seed.

    Parameters
    ----------
    table_heading_rad : float
        Heading of the table's 0° line east of true north at installation, rad.
    base_tilt_north_south_rad : float
        Leveling-plate tilt about north (screws centred), rad.
    base_tilt_east_west_rad : float
        Leveling-plate tilt about east (screws centred), rad.
    latitude_error_rad : float
        Set (entered) latitude minus true latitude δφ, rad (site known to about 1′).
    vial_zero_div : float
        Spirit-level vial zero, divisions.
    compass_error_rad : float
        Compass error at the site, rad.
    readout_coefficients_rad : dict
        Error curves ``(c0, s1, c1, s2, c2)`` per readout device name, rad.
    """

    table_heading_rad: float
    base_tilt_north_south_rad: float
    base_tilt_east_west_rad: float
    latitude_error_rad: float
    vial_zero_div: float
    compass_error_rad: float
    readout_coefficients_rad: dict[str, tuple[float, ...]]


def draw_site(rng: np.random.Generator, table: TableSpec) -> SiteTruth:
    """Draw a site's hidden truth.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source (see :func:`app.sim.rng.site_rng`).
    table : TableSpec
        The table model (installation statistics).

    Returns
    -------
    SiteTruth
        The site's truth. Latitude error σ 1′ ("known within one mile", thesis V.D).
    """
    n = rng.standard_normal
    heading = float(n()) * table.installation_azimuth_sigma_rad
    tn, te = (float(x) for x in n(2) * table.installation_tilt_sigma_rad)
    lat_err = float(n()) * ARCMIN_RAD
    vial = float(n()) * SPIRIT_LEVEL.vial_zero_sigma_div
    compass = float(n()) * COMPASS.site_error_sigma_rad
    coeffs = {name: spec.draw_coefficients(rng) for name, spec in READOUT_DEVICES.items()}
    return SiteTruth(heading, tn, te, lat_err, vial, compass, coeffs)


def _screw_matrix(table: TableSpec) -> FloatArray:
    rows = [[1.0, north, east] for north, east in table.geometry.screw_positions_m()]
    return np.asarray(np.linalg.inv(np.array(rows)), dtype=np.float64)


_SCREW_INV = _screw_matrix(TABLE_MODELS["PI-2"])


def screw_tilt_rad(
    turns: tuple[float, float, float] | list[float], table: TableSpec = TABLE_MODELS["PI-2"]
) -> tuple[float, float]:
    """Tilt (θ_N, θ_E) of the leveling plate produced by the screws.

    Raising screw i by h_i (turns × pitch) tilts the plane z_up = c + g_x x + g_y y through the
    three screw tops (x north, y east); a rise toward north g_x is a rotation θ_E = g_x about
    east, a rise toward east g_y a rotation θ_N = −g_y about north.

    Parameters
    ----------
    turns : sequence of 3 float
        Turns of screws 1, 2, 3 from their starting position (positive raises the screw).
    table : TableSpec, optional
        The table model.

    Returns
    -------
    tuple of float
        (θ_N, θ_E), rad.
    """
    inv = _SCREW_INV if table is TABLE_MODELS["PI-2"] else _screw_matrix(table)
    h = np.asarray(turns, dtype=np.float64) * table.geometry.screw_pitch_m_per_turn
    _, gx, gy = inv @ h
    return float(-gy), float(gx)


def screw_rise_turns(rise_turns: float, knob_turns: float, backlash_turns: float) -> float:
    """Rise of a leveling screw after its knob moved to ``knob_turns`` (a play operator).

    The screw's rise (turns of lead from installation, what tilts the plate) follows the knob
    count within the play ``b``: rise ∈ [knob, knob + b] (installed last turned up: rise =
    knob = 0, the thread bearing on the raising flank). Turning up past the bearing flank
    raises the screw with the knob; reversing first crosses the play, then lowers it.

    Parameters
    ----------
    rise_turns : float
        Rise before the move, turns.
    knob_turns : float
        Knob count after the move, turns.
    backlash_turns : float
        Play, turns.

    Returns
    -------
    float
        Rise after the move, turns.

    Examples
    --------
    >>> screw_rise_turns(0.0, 1.0, 0.02)  # raised: moves with the knob
    1.0
    >>> screw_rise_turns(1.0, 0.99, 0.02)  # reversed by less than the play: no move
    1.0
    >>> round(screw_rise_turns(1.0, 0.5, 0.02), 6)  # reversed by 0.5: 0.02 lost to the play
    0.52
    """
    if rise_turns < knob_turns:
        return float(knob_turns)
    if rise_turns > knob_turns + backlash_turns:
        return float(knob_turns + backlash_turns)
    return float(rise_turns)


def level_dcm(tilt_north_south_rad: float, tilt_east_west_rad: float) -> FloatArray:
    """Rotation of the leveling plate for tilts about north and east."""
    return rot_x(tilt_north_south_rad) @ rot_y(tilt_east_west_rad)


def case_dcm(
    level: FloatArray,
    heading_rad: float,
    tilt_rad: float,
    platen_rad: float,
    mount: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> FloatArray:
    """Case → world rotation C_case = R_level R_z(m) R_y(−T) R_z(A) R_mount.

    The tilt lowers the base's 0° side (module docstring, thesis VII.A.2).

    Parameters
    ----------
    level : numpy.ndarray
        Leveling-plate rotation (:func:`level_dcm`).
    heading_rad : float
        Barrel heading m of the table's 0° line, rad.
    tilt_rad : float
        Platen tilt T, rad (positive lowers the base's 0° side).
    platen_rad : float
        Platen rotation A, rad.
    mount : tuple of float, optional
        Mounting rotation (about case down, case east, case north), rad.

    Returns
    -------
    numpy.ndarray
        The 3×3 rotation.
    """
    m_az, m_pitch, m_roll = mount
    return (
        level
        @ rot_z(heading_rad)
        @ rot_y(-tilt_rad)
        @ rot_z(platen_rad)
        @ rot_z(m_az)
        @ rot_y(m_pitch)
        @ rot_x(m_roll)
    )
