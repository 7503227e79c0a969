"""The thesis's printed numbers (VI.C–D, VII.B, VIII) beside the values this library computes.

Bott (1971) worked with a 4-digit normal-distribution table, rounded intermediate values and
evaluated the joint probability P(A, G) by the midpoint sum of eq 7.12. :func:`chapter_vii_values`
lists every number printed in eq 6.4–6.6, the statements about Figures 19–20, eq 7.13–7.28,
Tables III–V and the conclusions, each beside the exact value computed by :mod:`app.stats`,
with the reason for the difference. "printed" is transcribed from the thesis text;
"computed" always comes from the library at call time; reasons that quote arithmetic compute
it from the printed inputs.
"""

from __future__ import annotations

import math
from typing import Any

from scipy import special

from app.physics.defaults import LEVEL_SIGMA_ARCMIN, PLATFORM_SIGMA_ARCMIN
from app.stats.acceptance import (
    AcceptanceResult,
    acceptance_probabilities,
    p_accept_and_good_midpoint,
    table_sigma_from_platforms,
)
from app.stats.averaging import (
    confidence_half_interval,
    platforms_required,
)
from app.stats.platform_tests import expected_specific_force_g, gyro_drift_test

__all__ = [
    "LEVEL_SIGMA_ARCMIN",
    "PLATFORM_COUNTS",
    "PLATFORM_SIGMA_ARCMIN",
    "chapter_vii_a_values",
    "chapter_vii_values",
]

# σx used throughout chapter VII (eq 6.4) and the level σ of Figure 20 (eq 6.3): the thesis
# defaults of app.physics.defaults, re-exported here under their chapter VII names.

PLATFORM_COUNTS = (1, 4, 16, 64)

_SIGMA_Z_PRINTED = {1: 12.1, 4: 9.49, 16: 8.77, 64: 8.56}
_TABLE_III = {  # n: (P2(G), P2(A), P2(A,G))
    1: (0.9544, 0.8414, 0.8272),
    4: (0.9544, 0.9266, 0.9134),
    16: (0.9544, 0.9476, 0.9390),
    64: (0.9544, 0.9534, 0.9492),
}
_TABLE_IV = {  # n: (P1(G), P1(A), P1(A,G))
    1: (0.6826, 0.5222, 0.4292),
    4: (0.6826, 0.6266, 0.5600),
    16: (0.6826, 0.6680, 0.6290),
    64: (0.6826, 0.6778, 0.6996),
}
_TABLE_V = {  # n: (P2(A|G), P2(A|Ḡ), P1(A|G), P1(A|Ḡ))
    1: (0.8667, 0.3114, 0.6280, 0.2932),
    4: (0.9570, 0.2894, 0.8203, 0.2100),
    16: (0.9838, 0.1885, 0.9214, 0.1220),
    64: (0.9945, 0.0921, 0.9963, 0.0564),
}


def _row(
    equation: str, quantity: str, printed: float, computed: float, unit: str, reason: str
) -> dict[str, Any]:
    return {
        "equation": equation,
        "quantity": quantity,
        "printed": printed,
        "computed": float(computed),
        "unit": unit,
        "reason": reason,
    }


def _table_lookup(argument: float) -> float:
    """What a 4-digit normal table gives for N(x) at x rounded to two decimals."""
    return round(float(special.ndtr(round(argument, 2))), 4)


def _lookup_reason(arguments: dict[str, float], printed: float) -> str:
    """Explain a printed 2[N(x) − 0.5] by a 4-digit table look-up at x rounded to 0.01."""
    tried = []
    for label, argument in arguments.items():
        x = round(argument, 2)
        table = 2.0 * (_table_lookup(argument) - 0.5)
        if abs(table - printed) < 5e-5:
            return (
                f"normal-table look-up: the argument {argument:.4f} ({label}) rounded to "
                f"{x:.2f}, 2[N({x:.2f}) − 0.5] = 2({_table_lookup(argument):.4f} − 0.5) = "
                f"{table:.4f}"
            )
        tried.append(f"{x:.2f} ({label}) gives {table:.4f}")
    return "arithmetic slip: a table look-up at " + " or ".join(tried)


def _results(limit_arcmin: float) -> dict[int, AcceptanceResult]:
    sx = PLATFORM_SIGMA_ARCMIN
    return {
        n: acceptance_probabilities(sx, limit_arcmin, table_sigma_from_platforms(sx, n))
        for n in PLATFORM_COUNTS
    }


def _section_vi() -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    rows.append(
        _row(
            "6.4",
            "azimuth σ of one platform alignment, √(6² + 6²)",
            8.5,
            math.hypot(6.0, 6.0),
            "arcmin",
            "rounding: √72 = 8.485; the thesis (and this table) then uses 8.5 exactly",
        )
    )
    req = platforms_required(PLATFORM_SIGMA_ARCMIN, PLATFORM_SIGMA_ARCMIN, 0.95)
    rows.append(_row("6.6", "c for 95 % confidence", 1.96, req.c, "", "rounding of Φ⁻¹(0.975)"))
    rows.append(
        _row(
            "6.6",
            "n = (cσ/k)², σ = k = 8.5′, 95 %",
            3.84,
            req.platforms_exact,
            "platforms",
            "rounding (c = 1.96 gives 3.8416)",
        )
    )
    rows.append(_row("6.6", "platforms, rounded up", 4, req.platforms, "platforms", "agrees"))
    figures = [
        ("Fig. 19", "azimuth", PLATFORM_SIGMA_ARCMIN, 0.90, 15.0, 1),
        ("Fig. 19", "azimuth", PLATFORM_SIGMA_ARCMIN, 0.999, 1.0, 780),
        ("Fig. 20", "level", LEVEL_SIGMA_ARCMIN, 0.90, 10.0, 1),
        ("Fig. 20", "level", LEVEL_SIGMA_ARCMIN, 0.999, 1.0, 375),
    ]
    for figure, axis, sigma, gamma, k, printed in figures:
        req = platforms_required(sigma, k, gamma)
        quantity = (
            f"{axis} platforms for {100 * gamma:g} % confidence within ±{k:g}′ (σ = {sigma:g}′)"
        )
        if printed == req.platforms:
            one = confidence_half_interval(sigma, 1, gamma)
            reason = f"agrees: one platform gives ±{one:.2f}′ at {100 * gamma:g} %"
        else:
            c_needed = math.sqrt(printed) * k / sigma
            gamma_needed = 2.0 * float(special.ndtr(c_needed)) - 1.0
            reason = (
                f"read off the log-scale figure: (cσ/k)² = {req.platforms_exact:.1f} with "
                f"c = {req.c:.4f}; {printed} platforms would correspond to c = {c_needed:.3f} "
                f"({100 * gamma_needed:.2f} %)"
            )
        rows.append(_row(figure, quantity, printed, req.platforms, "platforms", reason))
    return rows


def _section_vii_sigmas() -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    sx = PLATFORM_SIGMA_ARCMIN
    for eq, n, printed in (("7.13", 1, 8.5), ("7.14", 4, 4.25), ("7.15", 16, 2.125)):
        rows.append(
            _row(
                eq,
                f"σy, {n} platform(s)",
                printed,
                table_sigma_from_platforms(sx, n),
                "arcmin",
                "agrees",
            )
        )
    rows.append(
        _row(
            "7.16",
            "σy, 64 platforms",
            1.0625,
            table_sigma_from_platforms(sx, 64),
            "arcmin",
            "agrees",
        )
    )
    reasons = {
        1: "√144.5 = 12.021; printed 12.1 is a rounding slip",
        4: "σy² = 18.0625 was rounded to 18, and √90.25 = 9.500: printed 9.49 is a slip too",
        16: "σy² = 4.515625 was rounded to 4.5; √76.75 = 8.761, so printed 8.77 is a slip",
        64: "√(72.25 + 1.13) = 8.566, truncated to 8.56 (the printed '+' is a typo for '=')",
    }
    for eq, n in (("7.17", 1), ("7.18", 4), ("7.19", 16), ("7.20", 64)):
        sy = table_sigma_from_platforms(sx, n)
        rows.append(
            _row(
                eq,
                f"σz, {n} platform(s)",
                _SIGMA_Z_PRINTED[n],
                math.hypot(sx, sy),
                "arcmin",
                reasons[n],
            )
        )
    return rows


def _joint_reason(limit: float, n: int, printed: float, p_accept_printed: float) -> str:
    sx = PLATFORM_SIGMA_ARCMIN
    if printed > p_accept_printed:
        return (
            f"arithmetic or transcription slip: exceeds P(A) = {p_accept_printed:.4f} printed "
            "in the same row, which is impossible since A,G ⊂ A"
        )
    sy = table_sigma_from_platforms(sx, n)
    coarse = p_accept_and_good_midpoint(sx, limit, sy, limit / 5.0)
    fine = p_accept_and_good_midpoint(sx, limit, sy, limit / 20.0)
    return (
        "midpoint sum (eq 7.12) with an unreported Δx and 4-digit table values, not exact; "
        f"the sum depends on Δx: Δx = a/5 gives {coarse:.4f}, Δx = a/20 gives {fine:.4f}"
    )


def _section_vii_tables() -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    for limit, label, table, sigma_word, eq_g, eq_a1 in (
        (17.0, "2", _TABLE_III, "2σ", "7.21", "7.22"),
        (8.5, "1", _TABLE_IV, "1σ", "7.23", "7.24"),
    ):
        results = _results(limit)
        name = "Table III" if label == "2" else "Table IV"
        p_good_printed = table[1][0]
        rows.append(
            _row(
                eq_g,
                f"P{label}(G), ±{limit:g}′ ({sigma_word})",
                p_good_printed,
                results[1].p_good,
                "",
                _lookup_reason({"a/σx": limit / PLATFORM_SIGMA_ARCMIN}, p_good_printed),
            )
        )
        for n in PLATFORM_COUNTS:
            r = results[n]
            _, p_accept_printed, joint_printed = table[n]
            eq = eq_a1 if n == 1 else name
            rows.append(
                _row(
                    eq,
                    f"P{label}(A), {n} platform(s)",
                    p_accept_printed,
                    r.p_accept,
                    "",
                    _lookup_reason(
                        {
                            "a/σz with the exact σz": limit / r.total_sigma_arcmin,
                            f"a/σz with the printed σz = {_SIGMA_Z_PRINTED[n]:g}": limit
                            / _SIGMA_Z_PRINTED[n],
                        },
                        p_accept_printed,
                    ),
                )
            )
            rows.append(
                _row(
                    name,
                    f"P{label}(A,G), {n} platform(s)",
                    joint_printed,
                    r.p_accept_and_good,
                    "",
                    _joint_reason(limit, n, joint_printed, p_accept_printed),
                )
            )
    return rows


def _ratio_reason(printed: float, from_inputs: float, inputs: str, bad: bool) -> str:
    if not 0.0 <= from_inputs <= 1.0:
        return (
            f"inconsistent: the printed inputs give {inputs} = {from_inputs:.4f}, outside "
            "[0, 1]; this row of Tables IV–V contains a slip"
        )
    if abs(from_inputs - printed) <= 1.5e-4:
        reason = (
            f"consistent with the printed inputs ({inputs} = {from_inputs:.4f}); the difference "
            "from the exact value is inherited from them (table look-ups, midpoint sum)"
        )
        if bad:
            reason += ", amplified by the division by 1 − P(G)"
        return reason
    size = "small arithmetic slip" if abs(from_inputs - printed) < 1e-3 else "arithmetic slip"
    return f"{size}: the printed inputs give {inputs} = {from_inputs:.4f}"


def _section_vii_table_v() -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    r2 = _results(17.0)
    r1 = _results(8.5)
    for n in PLATFORM_COUNTS:
        v = _TABLE_V[n]
        for label, res, table, idx_good, idx_bad in (
            ("2", r2[n], _TABLE_III[n], 0, 1),
            ("1", r1[n], _TABLE_IV[n], 2, 3),
        ):
            pg, pa, pag = table
            given_good = pag / pg
            given_bad = (pa - pag) / (1.0 - pg)
            rows.append(
                _row(
                    "Table V",
                    f"P{label}(A|G), {n} platform(s)",
                    v[idx_good],
                    res.p_accept_given_good,
                    "",
                    _ratio_reason(v[idx_good], given_good, f"{pag:.4f}/{pg:.4f}", False),
                )
            )
            rows.append(
                _row(
                    "Table V",
                    f"P{label}(A|Ḡ), {n} platform(s)",
                    v[idx_bad],
                    res.p_accept_given_bad,
                    "",
                    _ratio_reason(
                        v[idx_bad], given_bad, f"({pa:.4f} − {pag:.4f})/(1 − {pg:.4f})", True
                    ),
                )
            )
    # Worked examples 7.25–7.28 (one platform).
    pg2, pa2, pag2 = _TABLE_III[1]
    pg1, pa1, pag1 = _TABLE_IV[1]
    rows.append(
        _row(
            "7.25",
            "P2(A1|G)",
            0.8667,
            r2[1].p_accept_given_good,
            "",
            _ratio_reason(0.8667, pag2 / pg2, f"{pag2:.4f}/{pg2:.4f}", False),
        )
    )
    rows.append(
        _row(
            "7.26",
            "P2(A1|Ḡ)",
            0.3114,
            r2[1].p_accept_given_bad,
            "",
            _ratio_reason(
                0.3114,
                (pa2 - pag2) / (1 - pg2),
                f"({pa2:.4f} − {pag2:.4f})/(1 − {pg2:.4f})",
                True,
            ),
        )
    )
    rows.append(
        _row(
            "7.27",
            "P1(A1|G)",
            0.6280,
            r1[1].p_accept_given_good,
            "",
            f"arithmetic slip: the printed numerator 0.4246 differs from Table IV's {pag1:.4f}; "
            f"0.4246/{pg1:.4f} = {0.4246 / pg1:.4f} and {pag1:.4f}/{pg1:.4f} = "
            f"{pag1 / pg1:.4f}, neither is 0.6280",
        )
    )
    rows.append(
        _row(
            "7.28",
            "P1(A1|Ḡ)",
            0.2932,
            r1[1].p_accept_given_bad,
            "",
            _ratio_reason(
                0.2932,
                (pa1 - pag1) / (1 - pg1),
                f"({pa1:.4f} − {pag1:.4f})/(1 − {pg1:.4f})",
                True,
            ),
        )
    )
    rows.append(
        _row(
            "VII.B",
            "share of platforms moved from good to bad by the 1σ limit, P2(G) − P1(G)",
            27.0,
            100.0 * (r2[1].p_good - r1[1].p_good),
            "%",
            "agrees (rounded to whole percent)",
        )
    )
    return rows


def _section_viii() -> list[dict[str, Any]]:
    r2 = _results(17.0)[4]
    r1 = _results(8.5)[4]
    amplified = (
        "Table V value rounded; the exact value differs because Table V's P(A,G) came from the "
        "midpoint sum, and its error is amplified by dividing by 1 − P(G)"
    )
    return [
        _row(
            "VIII",
            "4 platforms, 2σ: P(A|G)",
            96.0,
            100 * r2.p_accept_given_good,
            "%",
            "agrees: Table V 0.9570 rounded",
        ),
        _row(
            "VIII",
            "4 platforms, 2σ: P(A|Ḡ)",
            29.0,
            100 * r2.p_accept_given_bad,
            "%",
            f"{amplified} = {1 - r2.p_good:.4f}: exact {100 * r2.p_accept_given_bad:.1f} %",
        ),
        _row(
            "VIII",
            "4 platforms, 1σ: P(A|G)",
            82.0,
            100 * r1.p_accept_given_good,
            "%",
            "agrees: Table V 0.8203 rounded",
        ),
        _row(
            "VIII",
            "4 platforms, 1σ: P(A|Ḡ)",
            21.0,
            100 * r1.p_accept_given_bad,
            "%",
            f"{amplified} = {1 - r1.p_good:.4f}: exact {100 * r1.p_accept_given_bad:.1f} %",
        ),
    ]


def chapter_vii_values() -> list[dict[str, Any]]:
    """Every number printed in VI.C–D, VII.B and VIII beside the value this library computes.

    Returns
    -------
    list of dict
        One dict per number, with keys ``equation`` (equation, table or figure), ``quantity``,
        ``printed`` (as transcribed), ``computed`` (exact, from :mod:`app.stats`), ``unit``
        (``"arcmin"``, ``"platforms"``, ``"%"`` or ``""`` for a probability) and ``reason``
        (why they differ).

    Examples
    --------
    >>> rows = chapter_vii_values()
    >>> row = next(r for r in rows if r["equation"] == "6.6" and r["unit"] == "platforms")
    >>> row["printed"], round(row["computed"], 4)
    (3.84, 3.8415)
    """
    return [
        *_section_vi(),
        *_section_vii_sigmas(),
        *_section_vii_tables(),
        *_section_vii_table_v(),
        *_section_viii(),
    ]


def chapter_vii_a_values() -> list[dict[str, Any]]:
    """Every number printed in VII.A (the acceptance tests) beside the value computed.

    The scale factor test's expected readings come from
    :func:`app.stats.platform_tests.expected_specific_force_g` (the bench's convention: the
    tilt lowers the table's 0° side), the drift test's Earth-rate parts from
    :func:`app.stats.platform_tests.gyro_drift_test` with the ``bott1971`` Ω = 15.04 °/h at
    φ = 40° and the heading known to σx = 8.5′ (VII.A.3).

    Returns
    -------
    list of dict
        Rows as :func:`chapter_vii_values`; ``printed`` is NaN where the thesis states a
        conclusion without a number.

    Examples
    --------
    >>> rows = chapter_vii_a_values()
    >>> row = next(r for r in rows if r["quantity"].startswith("vertical accelerometer at 30"))
    >>> row["printed"], round(row["computed"], 4)
    (-0.866, 0.866)
    """
    sf_variation = 3e-4  # Table I: scale factor variation 0.03 % per year, of 1 g
    zero_stability = 1e-5  # Table I: zero stability, g
    level_theta = math.acos(1.0 - zero_stability) * 180.0 / math.pi * 60.0
    north30, _, vert30 = expected_specific_force_g(30.0, 0.0)
    step30 = (math.degrees(math.asin(0.5 + sf_variation)) - 30.0) * 60.0
    sin60 = math.sin(math.radians(60.0))
    step60 = (math.degrees(math.asin(sin60 + sf_variation)) - 60.0) * 60.0
    step60_printed = (math.degrees(math.asin(0.866 + sf_variation)) - 60.0) * 60.0
    six = math.cos(math.radians(30.0)) * math.radians(6.0 / 60.0)
    omega = 15.04 * math.pi / 180.0 / 3600.0
    level = {"wander_std_error_deg_per_h": 0.0, "table_tilt_deg": 0.0}
    unslewed = gyro_drift_test(
        "east", 0.0, 0.0, 0.0, 0.0, 0.0, None, 40.0, 0.02, 8.5, omega, **level
    )
    slewed = gyro_drift_test(
        "east", 0.0, 0.0, 90.0, 0.0, -5400.0, None, 40.0, 0.02, 8.5, omega, **level
    )
    nan = float("nan")
    return [
        _row(
            "VII.A.2",
            "level: θ keeping the vertical within 1 ± 0.00001 g",
            11.0,
            level_theta,
            "arcmin",
            f"cos θ ≥ 1 − 1e-5 gives θ ≤ √(2e-5) rad = {level_theta:.1f}′; the printed 11′ is "
            f"√(1e-5) rad = {math.degrees(math.sqrt(zero_stability)) * 60:.1f}′: the ½ of "
            "cos θ ≈ 1 − θ²/2 dropped",
        ),
        _row(
            "VII.A.2",
            "north accelerometer at 30° tilt, 0° rotation (−g sin 30°)",
            -0.5,
            north30,
            "g",
            "agrees: the table's tilt lowers its 0° side, pitching the north accelerometer down "
            "(app/sim/table.py; the bench read +0.5001 g before simulation version 2)",
        ),
        _row(
            "VII.A.2",
            "vertical accelerometer at 30° tilt (printed −g sin 60°)",
            -0.866,
            vert30,
            "g",
            "sign slip: the vertical accelerometer reads +1 g level (the thesis's own "
            "1.0 ± 0.00001 g, and +g cos β in VI.A.1), so +g cos 30° = +g sin 60° tilted; the "
            "acceptance range 0.866 ± 0.0003 g is printed unsigned",
        ),
        _row(
            "VII.A.2",
            "level step: arcsin(0.500 + 0.0003) − 30°",
            1.2,
            step30,
            "arcmin",
            "agrees",
        ),
        _row(
            "VII.A.2",
            "level step: arcsin(0.866 + 0.0003) − 60°",
            2.0,
            step60,
            "arcmin",
            f"the exact step from sin 60° = 0.8660254 is {step60:.2f}′ (0.0003/cos 60° rad); "
            f"from the printed 0.866 it is {step60_printed:.2f}′; 2′ rounds either",
        ),
        _row(
            "VII.A.2",
            "reading error of a 6′ level error at 30° (printed: above the 0.0003 g margin)",
            nan,
            six,
            "g",
            f"agrees: cos 30° × 6′ = {six:.5f} g, {six / sf_variation:.1f} × the margin",
        ),
        _row(
            "VII.A.2",
            "tolerance of the level vertical reading (printed: the zero stability)",
            zero_stability,
            sf_variation,
            "g",
            "the 1e-5 g zero stability bounds a bias (a zero input); at 1 g the 0.03 %/year "
            "scale factor variation alone moves the reading 3e-4 g, so app.stats.platform_tests "
            "judges every reading, the level one too, against ±0.0003 g",
        ),
        _row(
            "VII.A.6",
            "level requirement of the scale factor test",
            1.2,
            step30,
            "arcmin",
            "agrees (the 30° level step)",
        ),
        _row(
            "VII.A.3",
            "Earth rate let into an east gyro tested at north, heading σ 8.5′ (1σ)",
            nan,
            unslewed.earth_rate_uncertainty_deg_per_h,
            "deg/h",
            "the thesis calls the gyrocompass test's accuracy sufficient for the drift test: "
            "not for an east gyro tested at north, where ψ Ω cos φ with ψ known to 8.5′ exceeds "
            "the 0.02 °/h spec; it is sufficient with the 90° slew of VI.A.2.b (next row)",
        ),
        _row(
            "VII.A.3",
            "Earth rate let into the east gyro slewed 90°, heading σ 8.5′ (1σ)",
            nan,
            slewed.earth_rate_uncertainty_deg_per_h,
            "deg/h",
            "agrees: (ψ²/2) Ω cos φ is negligible (the north gyro's is the same)",
        ),
    ]
