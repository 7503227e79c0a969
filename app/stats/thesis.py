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

__all__ = [
    "LEVEL_SIGMA_ARCMIN",
    "PLATFORM_COUNTS",
    "PLATFORM_SIGMA_ARCMIN",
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
