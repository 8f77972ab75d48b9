"""Remake the tables the README and docs quote, from the installed package, and print them as Markdown.

Each table in the docs names the section of this script that remakes it:

    python docs/scripts/remake.py surfaces      # README, docs/calibration.md: compare-surfaces, 3 cycles
    python docs/scripts/remake.py convergence   # docs/architecture.md: time step, drive interval, rest on/off
    python docs/scripts/remake.py sensitivity   # docs/calibration.md: each sourced band's ends, one at a time
    python docs/scripts/remake.py tribometer    # docs/friction.md: the drag test of the rear foot on sandpaper
    python docs/scripts/remake.py trace         # docs/friction.md: the example trace's fit and what it carries
    python docs/scripts/remake.py control       # docs/control.md: tune-pid and the responses
    python docs/scripts/remake.py gait          # docs/control.md: optimize-gait and the thermostat at 4 A
    python docs/scripts/remake.py models        # docs/validation.md: the two-point model against MuJoCo
    python docs/scripts/remake.py uncertainty   # docs/uncertainty.md: the default run, and surfaces held (~12 min)
    python docs/scripts/remake.py rows          # docs/friction.md: the soles' rows touching, flat and tipped
    python docs/scripts/remake.py bristle       # docs/bristle.md: one bristle as a mechanism under the foot's load

``all`` runs them in turn (about 15 minutes on 2 cores, and 12 more for uncertainty). Results are deterministic; wall
times are not.
"""

from __future__ import annotations

import argparse
import dataclasses
import csv
import json
import math
import os
import sys
import tempfile
import time
from importlib import resources
from pathlib import Path
from typing import Callable

import numpy as np

from inchworm_mj.cli import main as cli
from inchworm_mj.core.config import load_params, load_surface
from inchworm_mj.fit import friction
from inchworm_mj.core.params import load_bands
from inchworm_mj.core.sim import simulate
from inchworm_mj.uncertainty.inputs import make_input
from inchworm_mj.uncertainty.study import timestep_for

DATA = Path(str(resources.files("inchworm_mj.data")))
SURFACES = ("wood", "paper", "sandpaper")


def run(*argv: str) -> None:
    """One ``inchworm-mj`` command, quiet; stop on failure."""
    status = cli([*argv, "--quiet"])
    if status != 0:
        sys.exit(f"inchworm-mj {' '.join(argv)}: exit {status}")


def rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def table(header: list[str], body: list[list[object]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in body]
    return "\n".join(lines)


def ratio(surface: str) -> float:
    k = load_params(overrides={"run": {"surface": surface}}).surface.rear.kinetic
    return k[1] / k[0]


# -- sections ------------------------------------------------------------------------------
def surfaces(tmp: Path) -> None:
    run("compare-surfaces", "--out", str(tmp / "s"))
    phases = ("rear_heat_mm", "front_heat_mm", "rear_cool_mm", "front_cool_mm")
    body = [[r["surface"], f"{float(r['displacement_mm_per_cycle']):.2f}", f"{float(r['speed_mm_s']):.4f}",
             f"{float(r['holding_backslip_mm_per_stroke']):.2f}", *(f"{float(r[k]):+.2f}" for k in phases),
             f"{float(r['max_bend_frac']):.2f}", f"{float(r['max_sma_temp_c']):.0f} C"]
            for r in rows(tmp / "s" / "surfaces.csv")]
    print(table(["surface", "mm/cycle", "mm/s", "holding foot slips back, mm per stroke", "rear heated, mm",
                 "front heated, mm", "rear cooling, mm", "front cooling, mm", "largest bend / length", "peak SMA"],
                body))
    print("tips' backward / forward:", ", ".join(f"{s} {ratio(s):.4f}" for s in SURFACES))


def _summary(overrides: dict) -> dict:
    return simulate(load_params(overrides=overrides)).summary()


def convergence(tmp: Path) -> None:
    steps = [("2 ms (default)", {}), ("2 ms, every step taken (`rest_speed_m_s = 0`)", {"rest_speed_m_s": 0.0}),
             ("1 ms", {"timestep_s": 0.001}), ("0.5 ms (the reference)", {"timestep_s": 0.0005})]
    out = {s: [_summary({"run": {"surface": s}, "contact": c}) for _, c in steps] for s in SURFACES}
    body = [[label, *(f"{out[s][i]['displacement_mm_per_cycle']:.4f} ({out[s][i]['holding_backslip_mm_per_stroke']:.4f})"
                      for s in SURFACES)] for i, (label, _) in enumerate(steps)]
    body.append(["2 ms against 0.5 ms", *(f"{abs(out[s][0]['displacement_mm_per_cycle'] / out[s][3]['displacement_mm_per_cycle'] - 1):.3%}"
                                           for s in SURFACES)])
    print("3 cycles of the paper's drive, mm per cycle (holding-foot back-slip, mm per stroke):\n")
    print(table(["step", *SURFACES], body))
    intervals = [("every 2 ms step", 0.002), ("20 ms", 0.02), ("50 ms (default)", 0.05)]
    one = {s: [_summary({"run": {"surface": s, "cycles": 1}, "contact": {"sma_step_s": dt}}) for _, dt in intervals]
           for s in SURFACES}
    body = [[label, *(f"{one[s][i]['displacement_mm_per_cycle']:.4f} ({one[s][i]['max_sma_temp_c']:.2f} C)"
                      for s in SURFACES)] for i, (label, _) in enumerate(intervals)]
    print("\nOne cycle at 2 ms steps, the drive read and the rest checked every ..., mm (peak temperature):\n")
    print(table(["drive interval", *SURFACES], body))


def sensitivity(tmp: Path) -> None:
    bands, base = load_bands(), load_params()
    sole_keys = [k for k in bands if k.startswith("sole.")]
    cases: list[tuple[str, dict, dict[str, str]]] = [("none (the band middles)", {}, {})]
    for key in sole_keys:
        section, name = key.split(".")
        sampled = make_input(key, bands[key], base)  # a whole number's end: its nearest allowed value (a row multiple)
        for end in ("low", "high"):
            value = sampled.value(getattr(bands[key], end))
            cases.append((f"`{name}` {value:g} ({end})", {section: {name: value}}, {}))
    for surface in SURFACES:
        key = f"surfaces.{surface}.roughness_m"
        for end in ("low", "high"):
            rz = getattr(bands[key], end)
            path = tmp / f"{surface}_{end}.toml"
            base = (resources.files("inchworm_mj.models") / "surfaces.toml").read_text()
            path.write_text(_with_roughness(base, surface, rz))
            cases.append((f"{surface} Rz {rz * 1e6:g} um ({end})", {}, {"surface_file": str(path)}))
    body = []
    for label, overrides, extra in cases:
        crawl = []
        for s in SURFACES:
            p = load_params(overrides={**overrides, "run": {"surface": s, "cycles": 1}},
                            surface_file=extra.get("surface_file"))
            p = dataclasses.replace(p, contact=dataclasses.replace(p.contact, timestep_s=timestep_for(p)))  # as uncertainty
            crawl.append(simulate(p).summary()["displacement_mm_per_cycle"])
        order = " > ".join(s for _, s in sorted(zip(crawl, SURFACES), reverse=True))
        body.append([label, *(f"{c:.2f}" for c in crawl), order])
        print(f"  {label}: done", file=sys.stderr, flush=True)
    print("First cycle of the paper's drive from a straight body, mm, one band end at a time (soles too stiff for the 2 ms "
          "step run at a halved one, as uncertainty's samples do):\n")
    print(table(["change", *SURFACES, "order"], body))


def _with_roughness(text: str, surface: str, rz: float) -> str:
    """surfaces.toml with ``surface``'s roughness_m replaced."""
    out, current = [], None
    for line in text.splitlines():
        if line.startswith("["):
            current = line.strip("[]")
        if current == surface and line.startswith("roughness_m"):
            line = f"roughness_m = {rz!r}"
        out.append(line)
    return "\n".join(out) + "\n"


def tribometer(tmp: Path) -> None:
    run("tribometer", "--out", str(tmp / "t"))
    print("Drags (rear foot, sandpaper):\n")
    print(table(["direction", "speed (mm/s)", "mu (dragged)", "mu (law)"],
                [[r["direction"], r["speed_mm_s"], f"{float(r['mu_sliding']):.4f}", f"{float(r['mu_law']):.4f}"]
                 for r in rows(tmp / "t" / "tribometer_rate.csv")]))
    print("\nRamps:\n")
    print(table(["direction", "breakaway (mN)", "mu (law at 1 um/s)", "pre-sliding mm (law)", "creep at 50 % (nm/s)"],
                [[r["direction"], f"{float(r['breakaway_force_n']) * 1e3:.3f}",
                  f"{float(r['breakaway_mu']):.3f} ({float(r['breakaway_mu_law']):.3f})",
                  f"{float(r['presliding_mm']):.3f} ({float(r['presliding_law_mm']):.3f})",
                  f"{float(r['creep_speed_nm_s']):.3g}"] for r in rows(tmp / "t" / "tribometer.csv")]))
    loop = rows(tmp / "t" / "tribometer_loop.csv")
    f = np.array([float(r["force_n"]) for r in loop])
    g = np.array([float(r["law_force_n"]) for r in loop])
    print(f"\nload reversal: within {np.max(np.abs(f - g)) / np.max(np.abs(f)):.1%} of the closed form")


def trace(tmp: Path) -> None:
    truth = friction.coefficients(load_surface("board_example", DATA / "example_surface.toml"))
    params = load_params(DATA / "example_trace.toml", surface_file=DATA / "example_surface.toml")
    changes = [("forward x 1.05", (truth[0] * 1.05, truth[1])), ("backward x 1.05", (truth[0], truth[1] * 1.05)),
               ("backward x 0.95", (truth[0], truth[1] * 0.95)), ("both x 1.05 (the same ratio)",
                                                                  (truth[0] * 1.05, truth[1] * 1.05)),
               ("backward 0.9 x forward (ratchet reversed)", (truth[0], truth[0] * 0.9))]
    outs = friction.run_serial([params.replace_run(surface=friction.with_coefficients(params.surface, *c))
                                for c in [truth, *(c for _, c in changes)]], True)
    t = np.arange(0.0, outs[0]["t_s"][-1], 1.0)
    feet = [np.r_[tr.rear_x_m - tr.rear_x_m[0], tr.front_x_m - tr.front_x_m[0]] * 1e3
            for tr in (friction.trace_of(o, t) for o in outs)]
    print(table(["change", "RMS change of the trace"],
                [[label, f"{math.sqrt(np.mean((f - feet[0]) ** 2)):.3f} mm"] for (label, _), f in zip(changes, feet[1:])]))
    fb = f"{truth[0] * 0.975:g}:{truth[0] * 1.025:g}"
    run("tune-friction", "--trajectory", str(DATA / "example_trace.csv"), "--config", str(DATA / "example_trace.toml"),
        "--surface-file", str(DATA / "example_surface.toml"), "--forward-bounds", fb, "--backward-bounds", "0.28:0.508",
        "--grid", "3", "--workers", "2", "--out", str(tmp / "fit"))
    fit = json.loads((tmp / "fit" / "fit.json").read_text())
    print(f"\nexample fit (truth {truth[0]}, {truth[1]}): forward {fit['forward']:.4f} ({fit['forward'] / truth[0] - 1:+.1%}), "
          f"backward {fit['backward']:.4f} ({fit['backward'] / truth[1] - 1:+.1%}), RMS {fit['residual']:.4f} mm, "
          f"{fit['evaluations']} simulations; 95 %: forward {fit['forward_ci95']}, backward {fit['backward_ci95']}, "
          f"ranges {fit['forward_range']} / {fit['backward_range']}, correlation {fit['correlation']}, "
          f"backward with forward known {fit['backward_ci95_given_forward']}")


def control(tmp: Path) -> None:
    run("tune-pid", "--out", str(tmp / "pid"))
    pid = json.loads((tmp / "pid" / "pid.json").read_text())
    print(json.dumps(pid, indent=1))
    gains = str(tmp / "pid" / "pid.json")
    cases = [("step 5 mm", "continuous", ["--step", "5"]), ("step 5 mm", "on-off", ["--step", "5", "--mode", "on-off"]),
             ("step 5 mm", "temperature", ["--step", "5", "--mode", "temperature"]),
             ("sine 5 mm, 240 s", "continuous", ["--sine", "5", "--period", "240"]),
             ("sine 5 mm, 240 s", "temperature", ["--sine", "5", "--period", "240", "--mode", "temperature"]),
             ("step 2 mm", "continuous", ["--step", "2"]), ("step 2 mm", "temperature", ["--step", "2", "--mode", "temperature"]),
             ("open loop, 4 A step", "-", ["--open-loop", "--step", "5"])]
    body = []
    for i, (what, mode, argv) in enumerate(cases):
        out = tmp / f"r{i}"
        run("response", *argv, *([] if mode in ("temperature", "-") else ["--gains", gains]), "--out", str(out))
        s = json.loads((out / "summary.json").read_text())

        def fmt(key: str, spec: str) -> str:
            v = s.get(key)
            return "none" if v is None else format(v, spec)

        body.append([what, mode, fmt("rise_time_s", ".1f"), fmt("overshoot_pct", ".1f"), fmt("settling_time_s", ".1f"),
                     fmt("rms_error_mm", ".2f"), fmt("final_displacement_mm", ".2f"), fmt("max_sma_temp_c", ".1f"),
                     fmt("energy_j", ".0f")])
    print(table(["response", "mode", "rise (s)", "overshoot (%)", "settling (s)", "RMS error (mm)", "final (mm)",
                 "peak SMA (C)", "energy (J)"], body))


def gait(tmp: Path) -> None:
    run("simulate", "--drive", "thermostat", "--out", str(tmp / "thermo"))
    run("simulate", "--out", str(tmp / "square"))
    th, sq = (json.loads((tmp / d / "summary.json").read_text()) for d in ("thermo", "square"))
    print(f"thermostat at 4 A, 3 x 240 s: {th['speed_mm_s']:.4f} mm/s against {sq['speed_mm_s']:.4f} for the square wave "
          f"({th['speed_mm_s'] / sq['speed_mm_s']:.2f} x), peak {th['max_sma_temp_c']:.1f} C against "
          f"{sq['max_sma_temp_c']:.1f} C, settled cycle {th['drive_cycle_s']} s")
    run("optimize-gait", "--workers", "2", "--out", str(tmp / "gait"))
    g = json.loads((tmp / "gait" / "gait.json").read_text())
    print(json.dumps({k: g[k] for k in ("baseline", "best", "thermostat") if k in g}, indent=1))
    print(table(list(rows(tmp / "gait" / "variants.csv")[0]), [list(r.values()) for r in rows(tmp / "gait" / "variants.csv")]))


def models(tmp: Path) -> None:
    run("compare-models", "--out", str(tmp / "m"))
    print(json.dumps(json.loads((tmp / "m" / "summary.json").read_text()), indent=1))


def _uncertainty_run(out: Path, *argv: str) -> None:
    load = os.getloadavg()
    start = time.perf_counter()
    run("uncertainty", "--workers", "2", *argv, "--out", str(out))
    wall = time.perf_counter() - start
    design = json.loads((out / "design.json").read_text())
    steps = [float(r[f"{s}_timestep_s"]) for r in rows(out / "samples.csv") for s in SURFACES]
    print(f"{design['rows']} samples ({design['method']}, {len(design['inputs'])} inputs) x 3 surfaces in "
          f"{wall:.0f} s on 2 workers (load average {load[0]:.1f} at the start, {os.getloadavg()[0]:.1f} at the end); "
          f"steps: " + ", ".join(f"{dt * 1e3:g} ms {steps.count(dt) / len(steps):.0%}" for dt in sorted(set(steps),
                                                                                                   reverse=True)))
    print()
    orders = rows(out / "ordering.csv")
    order_rows = json.loads((out / "order" / "design.json").read_text())["rows"]
    print(f"the order over {order_rows} space-filling samples (a scrambled Sobol' sequence over the same bands):\n")
    print(table(["order", "probability", "95 % interval", "samples"],
                [[r["order"], f"{float(r['probability']):.0%}",
                  f"{float(r['probability_low']):.0%}-{float(r['probability_high']):.0%}", r["samples"]]
                 for r in orders]))
    print()


def _stiff_soles() -> None:
    """The step a sample of stiff soles runs at (study.timestep_for), the robot's stability bound, and the sandpaper
    crawl at 1 and 0.5 ms (2 ms is refused)."""
    from inchworm_mj.uncertainty import study

    stiff = {"run": {"surface": "sandpaper", "cycles": 1}, "sole": {"bristles": 100, "rows": 10}}
    crawls = [simulate(load_params(overrides=stiff | {"contact": {"timestep_s": dt}})).summary()
              ["displacement_mm_per_cycle"] for dt in (0.001, 0.0005)]
    print(f"soles of 100 bristles in 10 rows (2.8 times as stiff), sandpaper, one cycle: the run's step "
          f"{study.timestep_for(load_params(overrides=stiff)) * 1e3:g} ms; mm/cycle at 1, 0.5 ms: "
          + ", ".join(f"{c:.2f}" for c in crawls) + "\n")


def uncertainty(tmp: Path) -> None:
    _stiff_soles()
    _uncertainty_run(tmp / "u")

    def cell(r: dict, output: str) -> str:
        return " ".join(f"{float(r[f'{output}_{q}']):.2f}" for q in ("q05", "q50", "q95")) + \
            f" (mean {float(r[f'{output}_mean']):.2f})"

    print(table(["surface", "mm/cycle: 5 %, 50 %, 95 %", "back-slip mm/stroke: 5 %, 50 %, 95 %"],
                [[r["surface"], cell(r, "mm_per_cycle"), cell(r, "backslip_mm_per_stroke")]
                 for r in rows(tmp / "u" / "crawl_intervals.csv")]))
    sens = [r for r in rows(tmp / "u" / "sensitivity.csv") if r["output"] == "mm_per_cycle"]
    panels = list(dict.fromkeys(r["surface"] for r in sens))
    top = {p: sorted((r for r in sens if r["surface"] == p), key=lambda r: int(r["rank"]))[:6] for p in panels}
    print("\nMorris mu* (mm/cycle across the band; sigma) of the crawl and of the differences that decide the order:\n")
    print(table(["rank", *panels], [[i + 1, *(f"`{top[p][i]['input']}` {float(top[p][i]['mu_star']):.2f} "
                                              f"({float(top[p][i]['sigma']):.2f})" for p in panels)]
                                    for i in range(6)]))
    print("\nThe surfaces' roughness and flat-silicone friction held (as if measured, at the band middles):\n")
    held = tmp / "surfaces.toml"
    held.write_text((resources.files("inchworm_mj.models") / "surfaces.toml").read_text())
    _uncertainty_run(tmp / "held", "--surface-file", str(held))


def bristle(tmp: Path) -> None:
    from inchworm_mj.core.bristle import Bristle, buckling_load_n, presliding_m, shape
    from inchworm_mj.core.sim import Simulation

    p = load_params()
    sole, young = p.sole, p.body.young_pa
    with Simulation(p) as sim:  # settled, heater off: each foot's normal load
        loads = {foot: f.load_n for foot, f in zip(("rear", "front"), sim.feet)}
    flat = {foot: n / sole.bristles for foot, n in loads.items()}
    two_rows = {foot: n / (2 * sole.bristles // sole.rows) for foot, n in loads.items()}
    upright = Bristle(sole.bristle_length_m, sole.bristle_base_radius_m, sole.bristle_tip_radius_m, young, 0.0)
    print(f"buckling load of the upright bristle: {buckling_load_n(upright) * 1e3:.3f} mN; small-deflection tip "
          f"stiffness {upright.tip_stiffness_n_m:.3f} N/m")
    print("settled normal load: " + ", ".join(f"{f} {n * 1e3:.2f} mN ({flat[f] * 1e3:.3f} mN a bristle flat, "
                                              f"{two_rows[f] * 1e3:.3f} mN on 2 rows)" for f, n in loads.items()))

    body = []
    for lean in (0.0, 10.0, 20.0, 30.0, 45.0):
        b = dataclasses.replace(upright, lean_rad=math.radians(lean))
        for label, load in (("flat", flat["front"]), ("2 rows", two_rows["front"])):
            tip = shape(b, (0.0, load))
            back, fwd = presliding_m(b, load, 0.5)
            body.append([f"{lean:g}", label, f"{load * 1e3:.3f}", f"{tip.tip[0] * 1e3:+.3f}",
                         f"{(sole.bristle_length_m + tip.tip[1]) * 1e3:.3f}", "side" if tip.side_contact else "tip",
                         f"{back * 1e3:.3f}", f"{fwd * 1e3:.3f}"])
    print(table(["lean, deg", "front foot", "load a bristle, mN", "tip moved along x, mm", "tip rose by, mm",
                 "touches by", "pre-slide backward, mm (mu 0.5)", "pre-slide forward, mm (mu 0.5)"], body))


def bristle_rows(tmp: Path) -> None:
    body = []
    for s in SURFACES:
        r = simulate(load_params(overrides={"run": {"surface": s, "cycles": 1}}))
        traj, run_ = r.trajectory, r.params.run
        t = traj.array("t_s")
        hot = int(np.searchsorted(t, 0.9 * run_.duty * run_.period_s))
        cells = []
        for foot in ("rear", "front"):
            touching = traj.array(f"{foot}_bristles_touching")
            tipped = t[touching < touching[0]]
            pitch = math.degrees(math.asin(2 * traj.array(f"{foot}_z_m")[hot] / r.params.feet.size_m))
            cells.append(f"{touching[0]:.0f} / {touching[hot]:.0f} ({pitch:.1f} deg) / {touching[-1]:.0f}, "
                         f"{tipped[0]:.1f}-{tipped[-1]:.1f} s")
        body.append([s, *cells])
    print("One cycle of the paper's drive: bristles touching at t = 0 / hot (t = 54 s; the foot's pitch from its sole "
          "centre's rise) / at the cycle's end, and the span of time fewer touch:\n")
    print(table(["surface", "rear foot", "front foot"], body))


SECTIONS: dict[str, Callable[[Path], None]] = {
    "surfaces": surfaces, "convergence": convergence, "sensitivity": sensitivity, "tribometer": tribometer,
    "trace": trace, "control": control, "gait": gait, "models": models, "uncertainty": uncertainty,
    "rows": bristle_rows, "bristle": bristle,
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("section", choices=[*SECTIONS, "all"])
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for name in SECTIONS if args.section == "all" else [args.section]:
            print(f"\n## {name}\n", flush=True)
            (Path(tmp) / name).mkdir()
            SECTIONS[name](Path(tmp) / name)
            sys.stdout.flush()


if __name__ == "__main__":
    main()
