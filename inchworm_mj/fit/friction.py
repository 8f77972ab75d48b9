"""Tuning the feet's forward/backward friction so the simulated crawl matches a measurement.

What is fitted: two numbers, ``forward`` and ``backward``, the *static* forward and backward
coefficients of the rear foot. Each foot's forward column (static and kinetic together) is
scaled by ``forward / rear static forward of the base surface``, the backward column likewise;
so the base surface's kinetic/static ratios and its front/rear ratios are kept, and the
sideways coefficients are not touched. For a surface whose feet are alike (all built-in ones),
``forward`` and ``backward`` are simply the static coefficients of both feet.

Two kinds of measurement:

* a per-cycle displacement (mm): one number for two unknowns, so the residual adds a weak pull
  (:data:`PRIOR_WEIGHT`) towards the base surface's values, which picks the solution closest to
  them on the curve of coefficient pairs that crawl the target distance;
* a foot trace (``t_s, rear_x_mm, front_x_mm``; t = 0 at heater switch-on): least squares over
  the whole trace of both feet's displacement from their first sample.

The search: a grid over the bounds (the coarse, global stage: a crawl is not smooth in the
coefficients, because stick/slip events come and go), then ``scipy.optimize.least_squares``
(trust-region reflective, bounded) from the best grid point, with a forward-difference Jacobian
whose steps run in parallel. Every evaluation is one full simulation, run through ``run_many``
(a Dask client map from :mod:`inchworm_mj.fit.sweep`, or a plain loop); each point is run once,
and the fit returns the best point it simulated.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from inchworm_mj import outputs
from inchworm_mj.friction import BACKWARD, FORWARD
from inchworm_mj.params import ConfigError, FootFriction, Params, Surface
from inchworm_mj.sim import SimulationError, simulate

# Static-coefficient bands of flat silicone on the built-in surfaces ([lit est], docs/sources.md):
# the default bounds of the fitted coefficients follow from them through the sole
# (:func:`default_bounds`).
LITERATURE_STATIC_BANDS = {"wood": (0.7, 1.0), "paper": (0.7, 1.0), "sandpaper": (1.0, 1.5)}
TRACE_NOISE_MM = 0.05  # [est] a camera-and-ruler trace: half a 0.1 mm reading; the floor of the residual scale
PRIOR_WEIGHT = 0.05  # per unit of log(coefficient / base value), against a 1 mm displacement error
FD_STEP = 0.005  # relative step of the finite-difference Jacobian: the crawl is smooth at this scale (the soles'
# contacts have a memory, so no stick-slip wrinkles), and a trace's valley is narrow (correlation 0.99+): 3 % steps
# straddled it and stalled the fit 5 % short of the truth along it
# least_squares' (xtol, ftol): a trace fit walks its valley in small steps, so it stops only at MAX_ITERATIONS; a
# displacement fit (one residual and a weak prior) is done when its steps are below 1 % of the coefficients: the
# crawl then moves by ~0.03 mm/cycle (0.4 %), below a ruler's 0.1 mm, and the prior only slides the point along
# the curve of pairs that crawl the target
TRACE_TOLERANCES = (1e-8, 1e-10)
DISPLACEMENT_TOLERANCES = (1e-2, 1e-4)
GRID = 3  # default points per coefficient of the starting grid: 9 simulations, 4 of them in the crawling basin
# (backward above forward) on the built-in surfaces' bounds
MAX_ITERATIONS = 12  # least-squares residual evaluations (each adds up to 2 Jacobian simulations)
FAILED_RESIDUAL_MM = 1e3  # residual of a simulation that blew up
DIGITS = 5  # coefficients are simulated (and written) rounded to 5 decimals
TRACE_COLUMNS = ("t_s", "rear_x_mm", "front_x_mm")

RunMany = Callable[[Sequence[Params], bool], list[dict]]
Log = Callable[[str], None]


# -- the two fitted coefficients ---------------------------------------------------------
def coefficients(surface: Surface) -> tuple[float, float]:
    """(forward, backward): the rear foot's static forward and backward coefficients."""
    return surface.rear.static[FORWARD], surface.rear.static[BACKWARD]


def with_coefficients(surface: Surface, forward: float, backward: float) -> Surface:
    """``surface`` with its forward and backward columns scaled so that :func:`coefficients` gives these."""
    f0, b0 = coefficients(surface)
    scale = {FORWARD: forward / f0, BACKWARD: backward / b0}
    return surface.map_columns(lambda t: tuple(v * scale.get(i, 1.0) for i, v in enumerate(t)))


def default_bounds(params: Params) -> tuple[tuple[float, float], tuple[float, float]]:
    """Bounds of (forward, backward) for ``params``' surface: its flat-silicone band times the sole's
    ``tip_fraction`` for forward, up to ``1 + max_anisotropy`` times that for backward; widened to
    take in the surface's own values."""
    name = params.surface.name
    if name not in LITERATURE_STATIC_BANDS:
        raise ConfigError(f"--forward-bounds: no literature band for surface {name!r} (known: "
                          f"{', '.join(LITERATURE_STATIC_BANDS)}); allowed: give --forward-bounds and "
                          f"--backward-bounds LO:HI")
    lo, hi = (params.sole.tip_fraction * v for v in LITERATURE_STATIC_BANDS[name])
    f0, b0 = coefficients(params.surface)
    return (min(lo, f0), max(hi, f0)), (min(lo, b0), max(hi * (1.0 + params.sole.max_anisotropy), b0))


def parse_bounds(text: str | None, flag: str, default: tuple[float, float] | None) -> tuple[float, float]:
    """``LO:HI`` from the user, else ``default``."""
    allowed = "LO:HI with 0 < LO < HI, e.g. 1.0:1.5"
    if text is None:
        if default is None:
            raise ConfigError(f"{flag}: no default; allowed: {allowed}")
        return default
    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        raise ConfigError(f"{flag}: got {text!r}; allowed: {allowed}") from None
    if not (0 < lo < hi and math.isfinite(hi)):
        raise ConfigError(f"{flag}: got {text!r}; allowed: {allowed}")
    return lo, hi


# -- one evaluation ----------------------------------------------------------------------
def crawl(params: Params, with_trace: bool = False) -> dict:
    """Simulate; the summary (plus ``t_s, rear_x_m, front_x_m`` arrays if ``with_trace``), or ``{"error": ...}``."""
    try:
        result = simulate(params)
    except SimulationError as exc:
        return {"error": str(exc)}
    out = result.summary()
    if with_trace:
        for name in ("t_s", "rear_x_m", "front_x_m"):
            out[name] = result.trajectory.array(name)
    return out


def run_serial(params_list: Sequence[Params], with_trace: bool = False) -> list[dict]:
    """:func:`crawl` each parameter set in this process."""
    return [crawl(p, with_trace) for p in params_list]


# -- the search --------------------------------------------------------------------------
@dataclass(frozen=True)
class FitResult:
    """The best point simulated: coefficients, residual (mm), its surface and simulation output."""

    forward: float
    backward: float
    residual_mm: float
    evaluations: int
    surface: Surface
    output: dict
    bounds: tuple[tuple[float, float], tuple[float, float]]
    ci95: tuple[float, float] | None = None  # half-widths of the 95 % intervals of (forward, backward)
    correlation: float | None = None  # of the two estimates

    @property
    def backward_ci95_given_forward(self) -> float | None:
        """Half-width of backward's 95 % interval with forward known (e.g. from a drag test): ci_b sqrt(1 - rho^2)."""
        if self.ci95 is None or self.correlation is None:
            return None
        return self.ci95[1] * math.sqrt(max(0.0, 1.0 - self.correlation**2))

    def json(self, **extra: object) -> dict:
        out = {"forward": self.forward, "backward": self.backward, "residual": self.residual_mm,
               "residual_unit": "mm", "evaluations": self.evaluations,
               "forward_bounds": list(self.bounds[0]), "backward_bounds": list(self.bounds[1])}
        if self.ci95 is not None:
            out |= {"forward_ci95": self.ci95[0], "backward_ci95": self.ci95[1], "correlation": self.correlation,
                    "backward_ci95_given_forward": self.backward_ci95_given_forward,
                    "ci_noise_floor_mm": TRACE_NOISE_MM}
        return out | extra


def confidence(jac: np.ndarray, residual: np.ndarray) -> tuple[tuple[float, float], float]:
    """95 % half-widths and correlation of two least-squares estimates from the Jacobian (mm per unit)
    and the residuals (mm) at the optimum: covariance s^2 (J^T J)^-1, s the residual scale (at least
    :data:`TRACE_NOISE_MM`, the reading of a camera-and-ruler trace)."""
    dof = max(1, len(residual) - 2)
    s2 = max(float(residual @ residual) / dof, TRACE_NOISE_MM**2)
    cov = s2 * np.linalg.pinv(jac.T @ jac)
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    return (1.96 * float(sd[0]), 1.96 * float(sd[1])), float(cov[0, 1] / (sd[0] * sd[1])) if sd.all() else 0.0


def _search(params: Params, residuals: Callable[[dict, np.ndarray], np.ndarray], report: Callable[[np.ndarray], float],
            bounds: tuple[tuple[float, float], tuple[float, float]], run_many: RunMany, grid: int,
            with_trace: bool, log: Log, tolerances: tuple[float, float], intervals: bool = False) -> FitResult:
    """Grid over ``bounds``, then bounded least squares from its best point; the best point simulated."""
    lo, hi = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
    seen: dict[tuple[float, float], tuple[dict, np.ndarray]] = {}

    def evaluate(points: list[np.ndarray]) -> list[np.ndarray]:
        keys = [(round(float(p[0]), DIGITS), round(float(p[1]), DIGITS)) for p in points]
        new = list(dict.fromkeys(k for k in keys if k not in seen))
        if new:
            outs = run_many([params.replace_run(surface=with_coefficients(params.surface, *k)) for k in new],
                            with_trace)
            for k, out in zip(new, outs):
                r = residuals(out, np.array(k))
                seen[k] = (out, r)
                tail = out.get("error") or f"{out['displacement_mm_per_cycle']:.3f} mm/cycle"
                log(f"evaluation {len(seen)}: forward {k[0]:.4f}, backward {k[1]:.4f} -> "
                    f"residual {report(r):.4f} mm ({tail})")
        return [seen[k][1] for k in keys]

    axes = [np.linspace(lo[i], hi[i], grid) if grid > 1 else np.array([(lo[i] + hi[i]) / 2]) for i in range(2)]
    start = [np.array([f, b]) for f in axes[0] for b in axes[1]]
    costs = [float(r @ r) for r in evaluate(start)]
    x0 = start[int(np.argmin(costs))]

    def jac(x: np.ndarray) -> np.ndarray:
        h = FD_STEP * x
        h = np.where(x + h > hi, -h, h)  # step inwards at the upper bound
        r0, *rs = evaluate([x, *(x + h[i] * np.eye(2)[i] for i in range(2))])
        return np.column_stack([(r - r0) / h[i] for i, r in enumerate(rs)])

    if not np.all((x0 > lo) & (x0 < hi)):
        x0 = np.clip(x0, lo + 1e-3 * (hi - lo), hi - 1e-3 * (hi - lo))  # least_squares wants it strictly inside
    from scipy.optimize import least_squares  # on use: ~1 s to import

    least_squares(lambda x: evaluate([x])[0], x0, jac=jac, bounds=(lo, hi), x_scale=hi - lo,
                  max_nfev=MAX_ITERATIONS, xtol=tolerances[0], ftol=tolerances[1], method="trf")
    best = min(seen, key=lambda k: float(seen[k][1] @ seen[k][1]))
    out, r = seen[best]
    ci = corr = None
    if intervals:
        ci, corr = confidence(jac(np.array(best)), r)
    return FitResult(best[0], best[1], report(r), len(seen), with_coefficients(params.surface, *best), out, bounds,
                     ci, corr)


def fit_displacement(params: Params, target_mm_per_cycle: float,
                     bounds: tuple[tuple[float, float], tuple[float, float]], run_many: RunMany = run_serial,
                     grid: int = GRID, log: Log = lambda s: None) -> FitResult:
    """Coefficients whose crawl covers ``target_mm_per_cycle`` (mean over ``params.run.cycles``)."""
    prior = np.log(np.clip(coefficients(params.surface), [b[0] for b in bounds], [b[1] for b in bounds]))

    def residuals(out: dict, x: np.ndarray) -> np.ndarray:
        if "error" in out:
            return np.array([FAILED_RESIDUAL_MM, 0.0, 0.0])
        return np.array([out["displacement_mm_per_cycle"] - target_mm_per_cycle, *(PRIOR_WEIGHT * (np.log(x) - prior))])

    return _search(params, residuals, lambda r: abs(float(r[0])), bounds, run_many, grid, False, log,
                   DISPLACEMENT_TOLERANCES)


@dataclass(frozen=True)
class Trace:
    """A foot trace (s, m): positions of the rear and front sole centres over time."""

    t_s: np.ndarray
    rear_x_m: np.ndarray
    front_x_m: np.ndarray


def read_trace(path: Path | str, flag: str = "--trajectory") -> Trace:
    """Read ``t_s, rear_x_mm, front_x_mm`` (more columns are ignored)."""
    try:
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except FileNotFoundError:
        raise ConfigError(f"{flag}: file {str(path)!r} not found") from None
    missing = [c for c in TRACE_COLUMNS if not rows or c not in rows[0]]
    if missing:
        raise ConfigError(f"{flag}: {path} lacks column(s) {', '.join(missing)}; allowed: a CSV with columns "
                          f"{', '.join(TRACE_COLUMNS)} and at least 2 rows")
    try:
        t, rear, front = (np.array([float(r[c]) for r in rows]) for c in TRACE_COLUMNS)
    except ValueError as exc:
        raise ConfigError(f"{flag}: {path} has a value that is not a number ({exc})") from None
    if len(t) < 2 or not np.all(np.diff(t) > 0) or t[0] < 0 or not np.all(np.isfinite(np.r_[rear, front])):
        raise ConfigError(f"{flag}: {path}: allowed: at least 2 rows, t_s >= 0 and increasing, finite positions")
    return Trace(t, rear * 1e-3, front * 1e-3)


def write_trace(path: Path | str, trace: Trace) -> None:
    outputs.write_csv(path, TRACE_COLUMNS, zip(trace.t_s.tolist(), (trace.rear_x_m * 1e3).tolist(),
                                                (trace.front_x_m * 1e3).tolist()))


def simulated_trace(params: Params, sample_s: float) -> Trace:
    """The feet of one simulation, sampled every ``sample_s`` from t = 0 (a 'measured' trace with known friction)."""
    out = crawl(params, with_trace=True)
    if "error" in out:
        raise SimulationError(out["error"])
    return trace_of(out, np.arange(0.0, out["t_s"][-1] + 1e-9, sample_s))


def trace_of(out: dict, at_s: np.ndarray) -> Trace:
    """The simulated feet of :func:`crawl` output, interpolated at times ``at_s``."""
    return Trace(at_s, *(np.interp(at_s, out["t_s"], out[n]) for n in ("rear_x_m", "front_x_m")))


def cycles_for(trace: Trace, period_s: float) -> int:
    """Drive periods needed to cover the trace."""
    return max(1, math.ceil(trace.t_s[-1] / period_s - 1e-6))


def fit_trace(params: Params, measured: Trace, bounds: tuple[tuple[float, float], tuple[float, float]],
              run_many: RunMany = run_serial, grid: int = GRID, log: Log = lambda s: None) -> FitResult:
    """Coefficients whose simulated feet follow ``measured`` (each foot's displacement from its first sample)."""
    needed = cycles_for(measured, params.run.period_s)
    if params.run.cycles < needed:
        raise ConfigError(f"--cycles: {params.run.cycles} cycle(s) of {params.run.period_s:g} s end before the "
                          f"trace ({measured.t_s[-1]:g} s); allowed: >= {needed}")
    meas = np.r_[measured.rear_x_m - measured.rear_x_m[0], measured.front_x_m - measured.front_x_m[0]] * 1e3

    def residuals(out: dict, x: np.ndarray) -> np.ndarray:
        if "error" in out:
            return np.full(meas.shape, FAILED_RESIDUAL_MM)
        sim = trace_of(out, measured.t_s)
        return np.r_[sim.rear_x_m - sim.rear_x_m[0], sim.front_x_m - sim.front_x_m[0]] * 1e3 - meas

    def rms(r: np.ndarray) -> float:
        return float(np.sqrt(np.mean(r**2)))

    return _search(params, residuals, rms, bounds, run_many, grid, True, log, TRACE_TOLERANCES, intervals=True)


# -- outputs -----------------------------------------------------------------------------
def surface_toml(surface: Surface, note: str) -> str:
    """A surface file (the format of ``models/surfaces.toml``) holding ``surface``."""
    def arr(t: Sequence[float]) -> str:
        return "[" + ", ".join(repr(float(v)) for v in t) + "]"

    key = surface.name if re.fullmatch(r"[A-Za-z0-9_-]+", surface.name) else json.dumps(surface.name)
    lines = [f"# {note}", f"[{key}]", f"description = {json.dumps(surface.description)}",
             f"rgb = {arr(surface.rgb)}", f"source = {json.dumps(surface.source)}"]
    for which in ("rear", "front"):
        ff: FootFriction = getattr(surface, which)
        lines += ["", f"[{key}.{which}]", f"static = {arr(ff.static)}", f"kinetic = {arr(ff.kinetic)}"]
    return "\n".join(lines) + "\n"


def write_fit(out_dir: Path, result: FitResult, source: str, **extra: object) -> None:
    """``DIR/surface.toml`` (the fitted surface, ``source`` saying how) and ``DIR/fit.json``."""
    surface = dataclasses.replace(result.surface, source=source)
    note = ("Fitted by inchworm-mj tune-friction: static and kinetic forward/backward columns scaled together; "
            "use with --surface-file")
    outputs.atomic_write_bytes(out_dir / "surface.toml", surface_toml(surface, note).encode())
    outputs.write_json(out_dir / "fit.json", result.json(**extra))


def plot_trace_fit(path: Path, measured: Trace, fitted: Trace, result: FitResult) -> None:
    """Measured and fitted displacement of both feet against time."""
    plt = outputs.pyplot()

    fig, ax = plt.subplots(figsize=(7, 4))
    for name, color in (("rear", "tab:blue"), ("front", "tab:orange")):
        m, f = getattr(measured, f"{name}_x_m"), getattr(fitted, f"{name}_x_m")
        ax.plot(measured.t_s, (m - m[0]) * 1e3, "o", ms=3, color=color, alpha=0.5, label=f"{name} foot, measured")
        ax.plot(fitted.t_s, (f - f[0]) * 1e3, "-", color=color, label=f"{name} foot, fitted")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("foot displacement (mm)")
    ax.set_title(f"forward {result.forward:.3f}, backward {result.backward:.3f}: "
                 f"RMS residual {result.residual_mm:.3f} mm, {result.evaluations} simulations")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    outputs.save_figure(fig, path)
