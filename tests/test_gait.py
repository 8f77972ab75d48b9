"""What the model must reproduce: the paper's crawl on sandpaper and the ordering of surfaces.

The sandpaper number is a regression pin, not a check: spring.installed_length_m was fitted to
it. The ordering follows from the backward friction of each surface against the load the
holding foot must bear (docs/calibration.md says how far that is a prediction). Three cycles
each, as in the default run.
"""

from __future__ import annotations

import pytest

from inchworm_mj.experiments.surfaces import compare
from inchworm_mj.params import load_params

PAPER_MM_PER_CYCLE = 8.1  # paper, section 4: 4 A, duty 0.25, 240 s, sandpaper


@pytest.fixture(scope="module")
def results():
    base = load_params()
    return {r.params.surface.name: r.summary()
            for r in compare([base.replace_run(surface=s) for s in ("wood", "paper", "sandpaper")])}


def test_sandpaper_crawl_matches_the_paper(results) -> None:
    s = results["sandpaper"]
    assert s["displacement_mm_per_cycle"] == pytest.approx(PAPER_MM_PER_CYCLE, rel=0.10)
    assert 0.034 * 0.9 <= s["speed_mm_s"] <= 0.041 * 1.1


def test_surfaces_order_sandpaper_paper_wood(results) -> None:
    speeds = [results[n]["speed_mm_s"] for n in ("sandpaper", "paper", "wood")]
    assert speeds[0] > speeds[1] > speeds[2] > 0


def test_peak_temperature_is_plausible(results) -> None:
    for s in results.values():
        # above A_f (it transforms), below the ~200 C where NiTi properties drift
        assert 80.0 < s["max_sma_temp_c"] < 200.0
