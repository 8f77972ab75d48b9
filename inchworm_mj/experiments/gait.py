"""``optimize-gait``: the fastest square-wave gait whose peak SMA temperature stays under a
limit, against the paper's gait; and the paper's proposed improvements (section 5: heat sink,
lower-temperature SMA grade), each with its own best gait.

One evaluation is one :func:`~inchworm_mj.sim.simulate` of ``gait.cycles`` drive periods from
rest. Speed is the centre of mass's displacement over that time; energy is the integral of
I^2 R(xi) over the run. The search is scipy's bounded Nelder-Mead from the starting gait, in
coordinates scaled to the box of ``models/control.toml`` [gait]: derivative-free and
deterministic, it walks from a working gait along the edge where strokes stop completing
(docs/control.md compares it with DIRECT). Over-limit gaits score their excess temperature
(> 0), so any gait under the limit beats them; the answer is the fastest gait under the limit
among those simulated, the starting gait included.
"""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.optimize import minimize

from inchworm_mj import outputs
from inchworm_mj.control.metrics import joule_energy_j
from inchworm_mj.control.settings import GaitSettings, Variant, load_settings
from inchworm_mj.cli import set_option_help
from inchworm_mj.params import ZERO_C_IN_K, ConfigError, Params, SpringParams, _section_kwargs
from inchworm_mj.progress import Progress
from inchworm_mj.sim import simulate
from inchworm_mj.sma.model import SmaModel

MIN_PROGRESS_MM = 0.01  # below 0.2 % of a stroke a run has not crawled: no energy per mm
GAIT_KEYS = ("current_a", "duty", "period_s", "speed_mm_s", "max_sma_temp_c", "energy_j_per_mm")
VARIANT_COLUMNS = ("variant", "description", "paper_gait_speed_mm_s", "current_a", "duty", "period_s",
                   "speed_mm_s", "max_sma_temp_c", "energy_j_per_mm", "evaluations")


@dataclass(frozen=True)
class Gait:
    """A square-wave gait (A, -, s) and what it gives: speed (mm/s), peak SMA temperature (C),
    electrical energy per mm of crawl (J/mm; None without forward progress)."""

    current_a: float
    duty: float
    period_s: float
    speed_mm_s: float
    max_sma_temp_c: float
    energy_j_per_mm: float | None

    def record(self) -> dict:
        return {k: getattr(self, k) for k in GAIT_KEYS}


def evaluate(params: Params, current_a: float, duty: float, period_s: float) -> Gait:
    """Simulate one gait for ``params.run.cycles`` periods."""
    result = simulate(params.replace_run(current_a=float(current_a), duty=float(duty), period_s=float(period_s)))
    s, traj = result.summary(), result.trajectory
    sma = SmaModel.from_params(params.spring, params.thermal)
    energy = joule_energy_j(traj.array("t_s"), traj.array("current_a"), sma.resistance(traj.array("martensite_frac")))
    moved_mm = s["displacement_mm"]
    return Gait(float(current_a), float(duty), float(period_s), s["speed_mm_s"], s["max_sma_temp_c"],
                energy / moved_mm if moved_mm >= MIN_PROGRESS_MM else None)


def score(gait: Gait, max_temp_c: float) -> float:
    """What the search minimises: minus the speed (mm/s) under the limit, the excess (K) over it."""
    excess = gait.max_sma_temp_c - max_temp_c
    return excess if excess > 0 else -gait.speed_mm_s


@dataclass(frozen=True)
class Search:
    """Best gait under the limit (None if none was), the starting gait, every gait simulated."""

    best: Gait | None
    start: Gait
    history: tuple[Gait, ...]

    @property
    def evaluations(self) -> int:
        return len(self.history)


def optimize(params: Params, max_temp_c: float, settings: GaitSettings, start: tuple[float, float, float],
             max_evaluations: int, on_evaluation: Callable[[], None] | None = None) -> Search:
    """Nelder-Mead over (current, duty, period) from ``start`` (A, -, s), inside the ``settings``
    box, about ``max_evaluations`` simulations (the start is the first)."""
    lo, hi = np.array([settings.current_bounds_a, settings.duty_bounds, settings.period_bounds_s]).T
    x0 = np.asarray(start, float)
    for name, value, a, b in zip(("--current", "--duty", "--period"), x0, lo, hi):
        if not a <= value <= b:
            raise ConfigError(f"{name}: starting gait {value:g} is outside the search box; allowed: {a:g} to {b:g}")
    history: list[Gait] = []

    def objective(z: np.ndarray) -> float:
        gait = evaluate(params, *(lo + z * (hi - lo)))
        history.append(gait)
        if on_evaluation is not None:
            on_evaluation()
        return score(gait, max_temp_c)

    z0 = (x0 - lo) / (hi - lo)
    steps = np.where(z0 < 0.5, 1.0, -1.0) * settings.simplex_step  # each edge points into the box
    simplex = np.vstack([z0, z0 + np.diag(steps)])
    minimize(objective, z0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * 3,
             options={"maxfev": max_evaluations, "initial_simplex": simplex, "xatol": 1e-3, "fatol": 1e-6})
    feasible = [g for g in history if g.max_sma_temp_c <= max_temp_c]
    best = max(feasible, key=lambda g: g.speed_mm_s) if feasible else None
    return Search(best, history[0], tuple(history))


def variant_params(params: Params, variant: Variant) -> Params:
    """``params`` with the variant's heat-transfer scale and [spring] overrides."""
    spring = params.spring
    if variant.spring:
        spring = dataclasses.replace(spring, **_section_kwargs(SpringParams, "spring", variant.spring))
    thermal = dataclasses.replace(params.thermal,
                                  convection_w_m2k=params.thermal.convection_w_m2k * variant.convection_scale)
    return dataclasses.replace(params, spring=spring, thermal=thermal)


def _is_identity(variant: Variant) -> bool:
    return variant.convection_scale == 1.0 and not variant.spring


def _row(name: str, description: str, paper: Gait, search: Search) -> list:
    best = search.best.record() if search.best else {k: None for k in GAIT_KEYS}
    return [name, description, paper.speed_mm_s, *(best[k] for k in GAIT_KEYS), search.evaluations]


def run_optimize(args: argparse.Namespace) -> int:
    from inchworm_mj.cli import params_from_args

    settings = load_settings().gait
    params = params_from_args(args, cycles=args.cycles or settings.cycles)
    max_temp_c = args.max_temp if args.max_temp is not None else params.spring.max_temp_k - ZERO_C_IN_K
    evaluations = args.evaluations or settings.evaluations
    if evaluations < 1:
        raise ConfigError(f"--evaluations: got {evaluations}; allowed: a whole number >= 1")
    base = settings.baseline
    start = (args.current if args.current is not None else base[0], args.duty if args.duty is not None else base[1],
             args.period if args.period is not None else base[2])
    variants = () if args.no_variants else settings.variants
    searched = [v for v in variants if not _is_identity(v)]
    # budget: main search, the baseline if the start differs, per variant its paper gait + search
    total = evaluations + (start != base) + len(searched) * (settings.variant_evaluations + 1)
    bar = Progress("optimize-gait (simulations)", not args.quiet)
    done = 0

    def tick() -> None:
        nonlocal done
        done += 1
        bar(done, max(total, done))

    search = optimize(params, max_temp_c, settings, start, evaluations, tick)
    baseline = search.start if start == base else evaluate(params, *base)
    if start != base:
        tick()
    if search.best is None:
        raise ConfigError(f"--max-temp: no gait tried stays under {max_temp_c:g} C; allowed: a higher limit")
    record = {**search.best.record(), "surface": params.surface.name, "max_temp_c": max_temp_c,
              "cycles": params.run.cycles, "evaluations": search.evaluations,
              "baseline": baseline.record()}
    if start != base:
        record["start"] = search.start.record()
    best_start = (search.best.current_a, search.best.duty, search.best.period_s)
    rows = []
    for v in variants:
        if _is_identity(v):  # the main search already is this variant
            rows.append(_row(v.name, v.description, baseline, search))
            continue
        vp = variant_params(params, v)
        paper = evaluate(vp, *base)
        tick()
        rows.append(_row(v.name, v.description, paper,
                         optimize(vp, max_temp_c, settings, best_start, settings.variant_evaluations, tick)))
    bar(max(total, done), max(total, done))
    record["variants"] = [dict(zip(VARIANT_COLUMNS, r)) for r in rows]
    outputs.write_json(args.out / "gait.json", record)
    if rows:
        outputs.write_csv(args.out / "variants.csv", VARIANT_COLUMNS, rows)
    _print(record, rows, args)
    return 0


def _num(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def _print(record: dict, rows: list, args: argparse.Namespace) -> None:
    b = record["baseline"]
    print(f"best gait under {record['max_temp_c']:g} C ({record['evaluations']} simulations): "
          f"{record['current_a']:.2f} A, duty {record['duty']:.3f}, period {record['period_s']:.1f} s: "
          f"{record['speed_mm_s']:.4f} mm/s, peak {record['max_sma_temp_c']:.1f} C, "
          f"{_num(record['energy_j_per_mm'], '.1f')} J/mm")
    print(f"paper's gait: {b['current_a']:g} A, duty {b['duty']:g}, period {b['period_s']:g} s: "
          f"{b['speed_mm_s']:.4f} mm/s, peak {b['max_sma_temp_c']:.1f} C, {_num(b['energy_j_per_mm'], '.1f')} J/mm")
    if not rows:
        print(f"-> {args.out / 'gait.json'}")
        return
    print(f"{'variant':<30} {'paper gait mm/s':>15} {'best mm/s':>10} {'A':>5} {'duty':>6} {'period s':>9} "
          f"{'peak C':>7} {'J/mm':>7}")
    for r in rows:
        c = dict(zip(VARIANT_COLUMNS, r))
        print(f"{c['description']:<30} {c['paper_gait_speed_mm_s']:15.4f} {_num(c['speed_mm_s'], '10.4f')} "
              f"{_num(c['current_a'], '5.2f')} {_num(c['duty'], '6.3f')} {_num(c['period_s'], '9.1f')} "
              f"{_num(c['max_sma_temp_c'], '7.1f')} {_num(c['energy_j_per_mm'], '7.1f')}")
    print(f"-> {args.out / 'gait.json'}, {args.out / 'variants.csv'}")


def register(sub: argparse._SubParsersAction, parents: dict) -> None:
    p = sub.add_parser("optimize-gait", parents=[parents["run"](), parents["output"]("out/gait")],
                       help="fastest square-wave gait under a peak SMA temperature, and the paper's proposed "
                            "improvements; writes DIR/gait.json and DIR/variants.csv")
    p.add_argument("--max-temp", type=float, metavar="C",
                   help="limit on the peak SMA temperature, C (default: spring.max_temp_c, 150)")
    p.add_argument("--evaluations", type=int, metavar="N",
                   help="simulations of the main search (default: control.toml, 40)")
    p.add_argument("--no-variants", action="store_true", help="skip the design-variant table")
    for flag, text in (("--current", "starting current of the search, A (default: the paper's 4)"),
                       ("--duty", "starting duty of the search (default: the paper's 0.25)"),
                       ("--period", "starting drive period of the search, s (default: the paper's 240)"),
                       ("--cycles", "drive periods simulated per evaluation (default: control.toml, 2)")):
        set_option_help(p, flag, text)
    p.set_defaults(func=run_optimize)
