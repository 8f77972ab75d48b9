"""``tribometer``, ``tune-friction`` and ``sweep-friction``: checking and tuning the feet's friction."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from inchworm_mj import outputs
from inchworm_mj.cli import positive_int
from inchworm_mj.fit import friction, sweep
from inchworm_mj.params import ConfigError, Params
from inchworm_mj.progress import Progress
from inchworm_mj.friction import SoleLaw
from inchworm_mj.tribometer import DIRECTIONS, LoopResult, RampResult, creep_speed, loop, ramp

CREEP_LOAD_FRACTION = 0.5  # of the measured breakaway force
CREEP_DURATION_S = 60.0
TRIBOMETER_COLUMNS = ("direction", "normal_n", "breakaway_force_n", "static_mu", "static_mu_configured",
                      "kinetic_mu", "kinetic_mu_configured", "presliding_mm", "presliding_law_mm", "creep_speed_nm_s")


# -- tribometer --------------------------------------------------------------------------
def run_tribometer(args: argparse.Namespace) -> int:
    from inchworm_mj.cli import params_from_args

    params = params_from_args(args)
    coeffs = params.surface.foot(args.foot)
    law = SoleLaw.from_params(params)
    progress = Progress(f"tribometer {params.surface.name} ({args.foot} foot)", not args.quiet)
    rows, ramps = [], []
    steps = len(DIRECTIONS) + 1
    for i, direction in enumerate(DIRECTIONS):
        r = ramp(params, direction, args.foot)
        # creep_speed loads a fraction of the configured limit: scale it to 50 % of the measured breakaway
        fraction = CREEP_LOAD_FRACTION * r.static_mu / coeffs.static[i]
        creep = creep_speed(params, direction, fraction, CREEP_DURATION_S, args.foot)
        ramps.append(r)
        rows.append([direction, r.normal_n, r.breakaway_force_n, r.static_mu, coeffs.static[i], r.kinetic_mu,
                     coeffs.kinetic[i], r.presliding_m * 1e3, law.presliding_m(coeffs.static[i] * r.normal_n) * 1e3,
                     creep * 1e9])
        progress(i + 1, steps)
    reversal = loop(params, "forward", args.foot)
    progress(steps, steps)
    outputs.write_csv(args.out / "tribometer.csv", TRIBOMETER_COLUMNS, rows)
    outputs.write_csv(args.out / "tribometer_ramps.csv", ("direction", "t_s", "force_n", "displacement_mm"),
                      ([r.direction, t, f, x * 1e3] for r in ramps
                       for t, f, x in zip(r.t_s.tolist(), r.force_n.tolist(), r.displacement_m.tolist())))
    outputs.write_csv(args.out / "tribometer_loop.csv", ("displacement_mm", "force_n", "law_force_n"),
                      ([x * 1e3, f, g] for x, f, g in zip(reversal.displacement_m.tolist(), reversal.force_n.tolist(),
                                                          reversal.law_force_n.tolist())))
    plot_ramps(args.out / "tribometer.png", ramps, reversal, params, args.foot)
    print(f"{params.surface.name}, {args.foot} foot, normal load {rows[0][1] * 1e3:.2f} mN, "
          f"sole stiffness {law.stiffness_n_m:.1f} N/m")
    print(f"{'direction':<10} {'breakaway mN':>12} {'mu_s':>6} {'(file)':>6} {'mu_k':>6} {'(file)':>6} "
          f"{'pre-slide mm':>12} {'(law)':>6} {'creep nm/s':>11}")
    for d, _, f, ms, ms0, mk, mk0, x, x0, c in rows:
        print(f"{d:<10} {f * 1e3:12.3f} {ms:6.3f} {ms0:6.3f} {mk:6.3f} {mk0:6.3f} {x:12.3f} {x0:6.3f} {c:11.3f}")
    worst = float(abs(reversal.force_n - reversal.law_force_n).max() / abs(reversal.force_n).max())
    print(f"creep under {CREEP_LOAD_FRACTION:.0%} of breakaway, over {CREEP_DURATION_S:g} s; forward load reversal "
          f"within {worst:.1%} of the law  -> {args.out / 'tribometer.csv'}, {args.out / 'tribometer_loop.csv'}, "
          f"{args.out / 'tribometer.png'}")
    return 0


def plot_ramps(path: Path, ramps: list[RampResult], reversal: LoopResult, params: Params, foot: str) -> None:
    """Pulling force against displacement for each direction, and the forward load reversal with the law."""
    plt = outputs.pyplot()

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4))
    for r, color in zip(ramps, ("tab:blue", "tab:red", "tab:green")):
        ax.plot(r.displacement_m * 1e3, r.force_n * 1e3, color=color,
                label=f"{r.direction}: breakaway {r.breakaway_force_n * 1e3:.2f} mN after "
                      f"{r.presliding_m * 1e3:.2f} mm (mu_s {r.static_mu:.3f}, mu_k {r.kinetic_mu:.3f})")
        ax.axhline(r.breakaway_force_n * 1e3, color=color, ls=":", lw=0.8)
    ax.set_xlabel("displacement along the pull (mm)")
    ax.set_ylabel("pulling force (mN)")
    ax.set_title(f"virtual tribometer: {foot} foot on {params.surface.name}, normal load {ramps[0].normal_n * 1e3:.2f} mN",
                 fontsize=9)
    ax.set_ylim(0.0, 1.35 * max(float(r.force_n.max()) for r in ramps) * 1e3)
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)
    bx.plot(reversal.displacement_m * 1e3, reversal.force_n * 1e3, color="tab:blue", label="simulated foot block")
    bx.plot(reversal.displacement_m * 1e3, reversal.law_force_n * 1e3, "k--", lw=1, label="sole law (closed form)")
    bx.set_xlabel("displacement, forward + (mm)")
    bx.set_ylabel("pull, forward + (mN)")
    bx.set_title("pre-sliding: a load reversal at 90 % of the smaller static limit", fontsize=9)
    bx.legend(fontsize=8)
    bx.grid(alpha=0.3)
    outputs.save_figure(fig, path)


# -- tune-friction -----------------------------------------------------------------------
def _logger(quiet: bool):
    def log(line: str) -> None:
        if not quiet:
            print(line, file=sys.stderr, flush=True)
    return log


def run_tune(args: argparse.Namespace) -> int:
    from inchworm_mj.cli import params_from_args

    if args.target_displacement is not None and not args.target_displacement > 0:
        raise ConfigError(f"--target-displacement: got {args.target_displacement:g}; allowed: mm per cycle > 0")
    measured = friction.read_trace(args.trajectory) if args.trajectory else None
    params = params_from_args(args)
    if measured is not None and args.cycles is None:
        params = params.replace_run(cycles=friction.cycles_for(measured, params.run.period_s))
    name = params.surface.name
    defaults = (None, None) if args.forward_bounds and args.backward_bounds else friction.default_bounds(params)
    bounds = (friction.parse_bounds(args.forward_bounds, "--forward-bounds", defaults[0]),
              friction.parse_bounds(args.backward_bounds, "--backward-bounds", defaults[1]))
    log = _logger(args.quiet)
    with sweep.dask_client(args.scheduler, args.workers) as client:
        run_many = sweep.run_on(client)
        if measured is None:
            result = friction.fit_displacement(params, args.target_displacement, bounds, run_many, args.grid, log)
            what = f"{args.target_displacement:g} mm/cycle"
            extra = {"target_displacement_mm_per_cycle": args.target_displacement,
                     "displacement_mm_per_cycle": result.output.get("displacement_mm_per_cycle")}
        else:
            result = friction.fit_trace(params, measured, bounds, run_many, args.grid, log)
            what = f"the trace {args.trajectory}"
            extra = {"trajectory": str(args.trajectory), "residual_kind": "RMS of both feet's displacement"}
    run = params.run
    source = (f"forward/backward fitted by tune-friction to {what} ({run.current_a:g} A, duty {run.duty:g}, "
              f"period {run.period_s:g} s, {run.cycles} cycle(s)); residual {result.residual_mm:.4g} mm; "
              f"sideways and kinetic/static ratios from the base surface ({params.surface.source})")
    friction.write_fit(args.out, result, source, surface=name, cycles=run.cycles, period_s=run.period_s, **extra)
    files = [args.out / "surface.toml", args.out / "fit.json"]
    if measured is not None and "error" not in result.output:
        fitted = friction.trace_of(result.output, measured.t_s)
        friction.plot_trace_fit(args.out / "fit.png", measured, fitted, result)
        outputs.write_csv(args.out / "trace_fit.csv",
                          ("t_s", "measured_rear_x_mm", "measured_front_x_mm", "fitted_rear_x_mm", "fitted_front_x_mm"),
                          zip(measured.t_s.tolist(), *((v * 1e3).tolist() for v in (
                              measured.rear_x_m, measured.front_x_m, fitted.rear_x_m, fitted.front_x_m))))
        files += [args.out / "fit.png", args.out / "trace_fit.csv"]
    lo, hi = zip(*bounds)
    at_bound = [n for n, v, l, h in zip(("forward", "backward"), (result.forward, result.backward), lo, hi)
                if min(v - l, h - v) < 1e-6 * (h - l)]
    print(f"{name}: forward {result.forward:.4f}, backward {result.backward:.4f} (static; kinetic scaled alike), "
          f"residual {result.residual_mm:.4f} mm, {result.evaluations} simulations")
    if result.ci95 is not None:
        print(f"95 % intervals: forward +-{result.ci95[0]:.4f}, backward +-{result.ci95[1]:.4f} "
              f"(correlation {result.correlation:+.4f}; residual scale at least {friction.TRACE_NOISE_MM} mm); "
              f"backward with forward known: +-{result.backward_ci95_given_forward:.4f}")
    if at_bound:
        print(f"note: {', '.join(at_bound)} ended on its bound; widen --forward-bounds/--backward-bounds to look further")
    print(f"-> {', '.join(str(f) for f in files)}  (use: --surface-file {files[0]} --surface {name})")
    return 0


# -- sweep-friction ----------------------------------------------------------------------
def run_sweep(args: argparse.Namespace) -> int:
    from inchworm_mj.cli import params_from_args

    forward = sweep.parse_range(args.forward, "--forward")
    backward = sweep.parse_range(args.backward, "--backward")
    params = params_from_args(args)
    n = len(forward) * len(backward)
    with sweep.dask_client(args.scheduler, args.workers) as client:
        workers = len(client.scheduler_info()["workers"])
        progress = Progress(f"sweep-friction ({n} simulations on {workers} workers)", not args.quiet)
        result = sweep.sweep(params, forward, backward, sweep.run_on(client, progress))
    sweep.write_sweep_csv(args.out / "sweep.csv", result)
    sweep.plot_heatmap(args.out / "heatmap.png", result, params)
    failed = sum(1 for r in result.rows if r["error"])
    print(f"{n} simulations in {result.wall_s:.1f} s on {workers} workers: {result.evaluations_per_s:.3f} evaluations/s"
          + (f"; {failed} failed (see the error column)" if failed else ""))
    print(f"-> {args.out / 'sweep.csv'}, {args.out / 'heatmap.png'}")
    return 0


def register(sub: argparse._SubParsersAction, parents: dict) -> None:
    p = sub.add_parser("tribometer", parents=[parents["model"](), parents["output"]("out/tribometer")],
                       help="drag a lone foot forward, backward, sideways; writes DIR/tribometer.csv, "
                            "DIR/tribometer_ramps.csv, DIR/tribometer.png")
    p.add_argument("--foot", choices=("rear", "front"), default="rear", help="whose coefficients (default: rear)")
    p.set_defaults(func=run_tribometer)

    p = sub.add_parser("tune-friction", parents=[parents["run"](), parents["output"]("out/tune-friction"),
                                                 parents["parallel"]()],
                       help="fit forward/backward friction to a displacement or a foot trace; "
                            "writes DIR/surface.toml, DIR/fit.json")
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--target-displacement", type=float, metavar="MM", help="measured displacement per cycle, mm")
    what.add_argument("--trajectory", type=Path, metavar="CSV",
                      help="measured trace, columns t_s, rear_x_mm, front_x_mm (t = 0 at heater switch-on); "
                           "--cycles defaults to the periods it covers")
    p.add_argument("--forward-bounds", metavar="LO:HI", help="bounds of the forward static coefficient "
                                                             "(default: literature band of the surface, widened to take in its value)")
    p.add_argument("--backward-bounds", metavar="LO:HI", help="bounds of the backward static coefficient (default: as forward)")
    p.add_argument("--grid", type=positive_int, default=friction.GRID,
                   help=f"points per coefficient of the starting grid (default: {friction.GRID})")
    p.set_defaults(func=run_tune)

    p = sub.add_parser("sweep-friction", parents=[parents["run"](), parents["output"]("out/sweep-friction"),
                                                  parents["parallel"]()],
                       help="crawl on a forward x backward grid in parallel; writes DIR/sweep.csv, DIR/heatmap.png")
    p.add_argument("--forward", required=True, metavar="START:STOP:COUNT", help="forward static coefficients")
    p.add_argument("--backward", required=True, metavar="START:STOP:COUNT", help="backward static coefficients")
    p.set_defaults(func=run_sweep)
