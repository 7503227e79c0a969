"""Analyses of the installation's bench-level steps: bias reversal (VI.A.1), spirit-level
leveling (II, VIII).

Each turns an attempt's readings into the request of the matching ``/analysis/…`` service
(:mod:`app.services.installation`), so the step page and the API compute alike.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from app.schemas.installation import BiasReversalIn, TableLevelingIn, TurnSign
from app.services.installation import compute_bias_reversal, compute_table_leveling
from app.services.run_analyses import Context, Figure, StepAnalysis, Suggestion, register
from app.services.run_analyses._text import signed, turns_text

__all__ = ["bias_reversal", "table_leveling"]

_UG = 1e6


def _last_sign(turns: float | None) -> TurnSign:
    if turns is None or turns == 0:
        return 0
    return 1 if turns > 0 else -1


@register("bias_reversal")
def bias_reversal(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """A_B = (up + down)/2 of one accelerometer, its verdict and the pot turn (VI.A.1).

    The step's key is ``null_<axis>``; the measurements ``<axis>_up_g`` and ``<axis>_down_g``.
    The last turn's sign (for the pot's backlash) is the previous attempt's suggestion.
    """
    axis = ctx.step.removeprefix("null_")
    last: TurnSign = 0
    if ctx.previous:
        pot = ctx.previous[-1].get("pot") or {}
        last = _last_sign(pot.get("turns"))
    out = compute_bias_reversal(
        BiasReversalIn(
            up_g=values[f"{axis}_up_g"],
            down_g=values[f"{axis}_down_g"],
            platform_model=ctx.platform_model,
            axis=axis if ctx.platform_model else None,
            last_turn_sign=last,
        )
    )
    limit_ug = out.limit_g * _UG
    figures = [
        Figure(
            "Bias A_B = (up + down)/2",
            out.bias_g * _UG,
            "µg",
            signed(out.bias_g * _UG, " µg", 1),
            -limit_ug,
            limit_ug,
            out.verdict,
            f"limit ±{limit_ug:g} µg (Table I)",
        ),
        Figure(
            "Gravity on the axis (up − down)/2",
            out.gravity_component_g,
            "g",
            f"{out.gravity_component_g:.6f} g",
            note=f"the axis {out.misalignment_arcmin:.2f}′ off the vertical (cos β)",
        ),
    ]
    if out.resolution_g is not None:
        figures.append(
            Figure(
                "Resolution of the estimate",
                out.resolution_g * _UG,
                "µg",
                f"{out.resolution_g * _UG:.1f} µg",
            )
        )
    suggestions: tuple[Suggestion, ...] = ()
    if out.verdict == "pass":
        advice = f"Within ±{limit_ug:g} µg: go on to the next axis."
    elif out.pot is None:
        advice = "Outside the limit: turn the bias pot to null the bias and read the pair again."
    else:
        label = f"Turn the {axis} bias pot " + turns_text(
            out.pot.turns, "raises the reading", "lowers the reading"
        )
        suggestions = (
            Suggestion(
                "adjust_bias_pot",
                MappingProxyType({"axis": axis, "turns": round(out.pot.turns, 3)}),
                label,
            ),
        )
        advice = (
            f"Outside the limit: {label[0].lower()}{label[1:]} "
            f"({out.pot.per_turn * _UG:g} µg a turn, backlash {out.pot.backlash_turns:.2f} turns "
            "included), then read the pair again."
        )
    return StepAnalysis(
        verdict=out.verdict,
        figures=tuple(figures),
        advice=advice,
        suggestions=suggestions,
        results=out.model_dump(),
    )


@register("table_leveling")
def table_leveling(values: Mapping[str, float], ctx: Context) -> StepAnalysis:
    """The platen's tilt by reversal and the three screws' turns (II, VIII)."""
    last: list[TurnSign] = [1, 1, 1]
    if ctx.previous:
        for screw in ctx.previous[-1].get("screws", []):
            if not screw.get("below_resolution") and screw.get("turns"):
                last[int(screw["screw"]) - 1] = _last_sign(float(screw["turns"]))
    out = compute_table_leveling(
        TableLevelingIn(
            r0_div=values["level_0_div"],
            r90_div=values["level_90_div"],
            r180_div=values["level_180_div"],
            r270_div=values["level_270_div"],
            table_model=ctx.table_model,
            last_turn_signs=last,
        )
    )
    figures = (
        Figure(
            "Tilt of the platen",
            out.tilt_arcsec,
            "″",
            f"{out.tilt_arcsec:.1f}″, high side toward platen azimuth {out.high_azimuth_deg:.0f}°",
            None,
            out.limit_arcsec,
            out.verdict,
            f"limit {out.limit_arcsec:.2f}″ (a tenth of the 1.19′ of VII.A.2)",
        ),
        Figure(
            "Rise along the 0° line",
            out.rise_0_arcsec,
            "″",
            signed(out.rise_0_arcsec, "″", 1) + " (positive: the far end high)",
        ),
        Figure(
            "Rise along the 90° line",
            out.rise_90_arcsec,
            "″",
            signed(out.rise_90_arcsec, "″", 1) + " (positive: the far end high)",
        ),
        Figure(
            "Vial zero (cancels by reversal)",
            out.vial_zero_div,
            "div",
            signed(out.vial_zero_div, " div", 2),
            note=f"the two pairs disagree on it by {abs(out.zero_disagreement_div):.2f} div",
        ),
    )
    turns = [s for s in out.screws if not s.below_resolution]
    suggestions = tuple(
        Suggestion(
            "turn_leveling_screw",
            MappingProxyType({"screw": s.screw, "turns": round(s.turns, 3)}),
            f"Turn leveling screw {s.screw} "
            + turns_text(s.turns, "raises its corner", "lowers its corner"),
        )
        for s in turns
    )
    if out.verdict == "pass":
        suggestions = ()  # level within the limit: nothing to turn
        advice = f"Level to {out.tilt_arcsec:.1f}″, within {out.limit_arcsec:.2f}″: go on."
    elif suggestions:
        advice = (
            "Outside the limit: "
            + "; ".join(s.label[0].lower() + s.label[1:] for s in suggestions)
            + " (backlash included); then read the level at the four azimuths again."
        )
    else:
        advice = (
            "Outside the limit, yet every screw turn is below the screws' resolution: read the "
            "four azimuths again (the vial's scatter)."
        )
    return StepAnalysis(
        verdict=out.verdict,
        figures=figures,
        advice=advice,
        suggestions=suggestions,
        results=out.model_dump(),
    )
