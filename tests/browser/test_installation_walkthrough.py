"""The whole installation on the simulated bench, clicked through the procedure pages by a
technician (DESIGN §8; thesis VI): site set-up, bias nulling, drift trimming and validation of
four platforms, table leveling, azimuth alignment with the first, multi-platform averaging with
all four (VI.D–E, eqs 6.5–6.6), its correction applied by a supervisor. At the end the table's
true residual azimuth error (the supervisor's trainer view) lies within the interval the
averaging page showed, and the page's verdicts agree with the truth.

Screenshots: test-artifacts/walkthrough/NN-<procedure>-<step>.png (the first platform's runs
step by step; the other platforms' final pages).
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest

from tests.browser._procedure_pages import (
    LiveServer,
    control,
    create_bench,
    current_step,
    decide,
    do_step,
    login,
    logout,
    next_text,
    null_and_trim,
    shelf_faults,
    start_run,
    type_value,
)

pytestmark = pytest.mark.browser

SEED = 12


def _num(text: str) -> float:
    return float(text.replace("−", "-").replace("′", "").replace("+", ""))


def test_installation_walkthrough(page, tmp_path: Path, artifacts: Path) -> None:  # type: ignore[no-untyped-def]
    t0 = time.monotonic()
    folder = artifacts / "walkthrough"
    folder.mkdir(exist_ok=True)
    server = LiveServer(tmp_path / "walk.db", tmp_path / "var")
    url = server.start()
    server.add_users("tech", "super")
    shots = {"n": 0, "on": True, "prefix": ""}

    def shot(name: str) -> None:
        if shots["on"]:
            shots["n"] += 1
            path = folder / f"{shots['n']:02d}-{shots['prefix']}-{name}.png"
            page.screenshot(path=str(path), full_page=True)

    try:
        # the supervisor creates the bench (a seeded one) and reads the shelf's faults
        login(page, url, "super")
        bench_id = create_bench(page, url, "Install bench", SEED)
        faults = shelf_faults(page, url, bench_id)
        good = [s for s, f in faults.items() if f == "in spec"]
        assert len(good) >= 4, faults
        serials = good[:4]
        logout(page)

        login(page, url, "tech")

        def run(procedure: str, serial: str = "") -> int:
            shots["prefix"] = procedure
            run_id = start_run(page, url, procedure, bench_id, serial)
            assert page.get_by_role("navigation", name="Steps of the procedure").is_visible()
            return run_id

        def finish(expect: str = "passed") -> None:
            assert current_step(page) is None
            assert f"The run {expect}" in next_text(page), next_text(page)
            shot("done")

        # 1. site set-up
        run("site_setup")

        def site(pg, key, attempt):  # type: ignore[no-untyped-def]
            type_value(pg, "latitude_deg", 40)
            type_value(pg, "latitude_uncertainty_arcmin", 0.5)

        do_step(page, shot, before=site)

        def placement(pg, key, attempt):  # type: ignore[no-untyped-def]
            if attempt == 1:
                control(pg, "set_table", azimuth_deg=0, tilt_deg=0)
            type_value(pg, "magnetic_declination_deg", 0)

        do_step(page, shot, before=placement)
        finish()

        # 2. each platform: bias nulling, drift trimming, validation
        for i, serial in enumerate(serials):
            shots["on"] = i == 0
            shots["prefix"] = "platform"
            null_and_trim(page, url, bench_id, serial, shot)
            run("platform_validation", serial)
            control(page, "set_mode", mode="manual")
            shot("manual_gimbals")
            decide(page)
            do_step(page, shot)
            do_step(page, shot, after_readings=lambda pg, k, a: control(pg, "navigate"))
            while current_step(page) is not None:
                do_step(page, shot)
            shots["on"] = True
            finish()
        t_platforms = time.monotonic() - t0

        # 3. table leveling (platform off the platen)
        run("table_leveling")
        control(page, "unmount_platform")
        control(page, "set_table", azimuth_deg=0, tilt_deg=0)
        shot("clear_platen")
        decide(page)
        do_step(page, shot)
        finish()

        # 4. azimuth alignment with the first validated platform (mounted on the bench page:
        # the run's first step has no mount control)
        page.goto(f"{url}/benches/{bench_id}")
        page.locator("#mount_platform-serial").select_option(serials[0])
        page.locator("#form-mount_platform").get_by_role("button").click()
        page.locator("#fb-mount_platform [role=status]").wait_for()
        run("table_azimuth_alignment", serials[0])

        def realign(pg, key, attempt):  # type: ignore[no-untyped-def]
            control(pg, "set_table", azimuth_deg=0, tilt_deg=0)
            control(pg, "set_mode", mode="caged")
            control(pg, "align", duration_s=7200)

        do_step(page, shot, before=realign)
        do_step(page, shot, max_attempts=30)  # turn onto north: the suggested turns and taps
        do_step(page, shot)  # level through a full circle
        do_step(page, shot, max_attempts=30)  # record the alignment
        finish()

        # 5. multi-platform averaging with all four
        run("multi_platform_averaging")
        shot("prepare")
        decide(page)

        def next_platform(pg, key, attempt):  # type: ignore[no-untyped-def]
            if attempt > 1:  # the suggestions unmounted the last one and mounted the next
                control(pg, "align", duration_s=7200)

        verdicts = do_step(page, shot, before=next_platform, max_attempts=8)
        assert verdicts == ["fail", "fail", "fail", "pass"], verdicts  # four needed (6.5, VI.E)
        assert current_step(page) == "apply_correction"
        assert "decided by a supervisor" in page.locator(".step-card").inner_text()
        averaging = page.locator("#s-platform_difference .figures").last.inner_text()
        m = re.search(
            r"±([\d.]+)′: the table's true azimuth error lies within ([−+\d.]+)′ … ([−+\d.]+)′",
            averaging,
        )
        assert m, averaging
        half, low, high = float(m.group(1)), _num(m.group(2)), _num(m.group(3))
        run_id = int(page.url.split("/runs/")[1].split("#")[0].split("/")[0])
        logout(page)

        # the supervisor sees the truth before turning the table by the mean, then turns it
        login(page, url, "super")
        page.goto(f"{url}/runs/{run_id}")
        trainer = page.locator(".trainer").inner_text()
        before = _num(re.search(r"Table now: azimuth ([−+\d.]+)′", trainer).group(1))  # type: ignore[union-attr]
        assert low <= before <= high, (before, low, high)
        do_step(page, shot, max_attempts=30)
        finish()
        trainer = page.locator(".trainer").inner_text()
        after = _num(re.search(r"Table now: azimuth ([−+\d.]+)′", trainer).group(1))  # type: ignore[union-attr]
        assert abs(after) <= half, (after, half)
        # The averaging step's verdict (pass: the mean is known within the target ±8.5′ at
        # 95 %) agrees with the truth: the table's error was inside the interval, and after the
        # turn by the mean it is within the half-interval of north. The run grade's own items
        # judge the table against the facility spec (±0.5′, ±1′), which averaging four
        # platforms of σx 8.5′ cannot promise: reported, not asserted.
        grade = re.search(r"Grade (\w)", trainer)
        assert grade, trainer
        shot("trainer")
        elapsed = time.monotonic() - t0
        print(
            f"walkthrough: platforms {t_platforms:.0f} s, all {elapsed:.0f} s; "
            f"truth {before:+.2f}′ in [{low:+.2f}, {high:+.2f}], after {after:+.2f}′, "
            f"grade {grade.group(1)}"
        )
    finally:
        server.stop()
