"""What the model must reproduce of the paper's crawl, and what the soles predict of the surfaces.

The sandpaper number is a regression pin, not a check: spring.installed_length_m was fitted to
it. Everything else is a prediction of the sourced soles (docs/friction.md, docs/calibration.md).
A foot that slides does so on renewed, near-kinetic contacts while the holding foot's are aged to
static, so even the 1 % anisotropy of wood and paper lets the holding foot hold; it gives only its
bristles' elastic deflection, which grows with the friction level mu N / k. The paper's ordering,
sandpaper > paper > wood, is therefore not reproduced (a strict xfail): sandpaper, with the highest
friction, deflects most and crawls least.
"""

from __future__ import annotations

import pytest

from inchworm_mj.experiments.models import mirrored_friction
from inchworm_mj.experiments.surfaces import compare
from inchworm_mj.params import load_params

PAPER_MM_PER_CYCLE = 8.1  # paper, section 4: 4 A, duty 0.25, 240 s, sandpaper
pytestmark = pytest.mark.xdist_group("gait")  # one test process runs this module: its surfaces run once


@pytest.fixture(scope="module")
def results():
    base = load_params()
    return {r.params.surface.name: r.summary()
            for r in compare([base.replace_run(surface=s) for s in ("wood", "paper", "sandpaper")])}


def test_sandpaper_crawl_matches_the_paper_calibrated(results) -> None:
    """Regression pin of the calibrated span (fitted to this number)."""
    assert results["sandpaper"]["displacement_mm_per_cycle"] == pytest.approx(PAPER_MM_PER_CYCLE, rel=0.05)


def test_holding_foot_gives_its_bristles_deflection(results) -> None:
    """Prediction: the holding foot's back-slip is the elastic deflection of its sole under the sliding
    foot's force, so it scales with the friction level: sandpaper against wood as their tips'
    forward coefficients, 0.625 against 0.425 (half of flat silicone's 1.25 and 0.85), within 10 %; and
    it stays a fraction of a stroke (the sole's pre-sliding, ~0.5 mm, not millimetres of slip)."""
    slip = {n: s["holding_backslip_mm_per_stroke"] for n, s in results.items()}
    assert slip["sandpaper"] / slip["wood"] == pytest.approx(0.625 / 0.425, rel=0.1)
    assert all(0.1 < v < 0.125 * PAPER_MM_PER_CYCLE for v in slip.values())


@pytest.mark.xfail(strict=True, reason="not reproduced: the holding foot holds on all three (aged against renewed "
                   "contacts), and sandpaper's higher friction deflects its bristles most, so it crawls least "
                   "(docs/calibration.md, 'Surfaces', says what would have to be true)")
def test_surfaces_order_sandpaper_paper_wood(results) -> None:
    """The paper's order (Figure 20): sandpaper fastest, then A4 paper, then the wooden board."""
    speeds = [results[n]["speed_mm_s"] for n in ("sandpaper", "paper", "wood")]
    assert speeds[0] > speeds[1] > speeds[2] > 0


def test_peak_temperature_is_plausible(results) -> None:
    for s in results.values():
        # above A_f (it transforms), below the ~200 C where NiTi properties drift
        assert 80.0 < s["max_sma_temp_c"] < 200.0


def test_reversed_bristles_crawl_backwards(results) -> None:
    """Mirror symmetry: swapping the forward and backward coefficients mirrors the gait."""
    forward = results["sandpaper"]["displacement_mm_per_cycle"]
    (mirrored,) = (r.summary()["displacement_mm_per_cycle"] for r in compare([mirrored_friction(load_params())]))
    assert mirrored == pytest.approx(-forward, rel=0.1)
