"""What the model must reproduce of the paper's crawl, and what friction can and cannot do to it.

The sandpaper number is a regression pin, not a check: spring.installed_length_m was fitted to
it. The paper's ordering sandpaper > paper > wood is not reproduced (a strict xfail): with
Coulomb feet the holding foot holds whenever its backward limit exceeds the sliding foot's
forward one by more than a few per cent, every built-in surface has 1.5-2.5 times that, so each
crawls one whole stroke (docs/calibration.md, "Surfaces"). The symmetry checks hold whatever
the coefficients: no crawl without direction-dependent friction, and reversed bristles crawl
backwards.
"""

from __future__ import annotations

import pytest

from inchworm_mj.experiments.models import mirrored_friction, symmetric_friction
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


@pytest.mark.xfail(strict=True, reason="not reproduced: every built-in surface's backward/forward ratio (1.5-2.5) "
                   "keeps the holding foot stuck, so all three crawl one stroke (docs/calibration.md, 'Surfaces')")
def test_surfaces_order_sandpaper_paper_wood(results) -> None:
    speeds = [results[n]["speed_mm_s"] for n in ("sandpaper", "paper", "wood")]
    assert speeds[0] > speeds[1] > speeds[2] > 0


def test_peak_temperature_is_plausible(results) -> None:
    for s in results.values():
        # above A_f (it transforms), below the ~200 C where NiTi properties drift
        assert 80.0 < s["max_sma_temp_c"] < 200.0


def test_friction_symmetry_sets_the_direction_of_crawl(results) -> None:
    """Same coefficients both ways: the feet rock but go nowhere; bristles reversed: the crawl reverses."""
    base = load_params(overrides={"run": {"cycles": 1}})
    forward = results["sandpaper"]["displacement_mm_per_cycle"]
    symmetric, mirrored = (r.summary()["displacement_mm_per_cycle"]
                           for r in compare([symmetric_friction(base), mirrored_friction(base)]))
    assert abs(symmetric) < 0.1 * forward
    assert mirrored == pytest.approx(-forward, rel=0.1)
