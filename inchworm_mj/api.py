"""The Python API: the computations the command line runs, as functions that take keyword arguments and return
results (numpy arrays, dicts, dataclasses), for scripts and notebooks.

Every function and result type is at the package's top level (``inchworm_mj.simulate``, ...; the names are
``inchworm_mj.__all__``). The commands of ``inchworm-mj`` of the same names parse their options into these
arguments, call the function here (``render``: the function it wraps, :func:`inchworm_mj.video.render_video`)
and add only their files and printout; so a result here is the command's result, bit for bit.

Units are SI inside and in the names: ``current_a`` (A), ``period_s`` (s), ``..._mm`` (mm), ``..._c`` (degrees C).
Parameters come from ``models/params.toml``; any of them is overridden by its dotted name,
``simulate(**{"run.settle_s": 2.0})``, through the same types and bounds as a ``--config`` file. Bad input raises
:class:`ConfigError` with one line naming the argument and what is allowed; a simulation that becomes
non-physical raises :class:`SimulationError`. Progress is shown through ``tqdm.auto`` (a widget in Jupyter);
``progress=False`` turns it off.

Importing ``inchworm_mj`` stays light: this module imports MuJoCo, matplotlib and Dask only when a function runs.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
import tempfile
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from inchworm_mj.core.errors import ConfigError, OverTemperatureWarning, SimulationError
from inchworm_mj.core.params import SECTIONS, Band, Params, Surface
from inchworm_mj.progress import Progress, notebook_bar
from inchworm_mj.core.recording import Result

if TYPE_CHECKING:
    import pandas
    from matplotlib.figure import Figure

    from inchworm_mj.fit.friction import FitResult, Trace
    from inchworm_mj.tribometer import TribometerResult
    from inchworm_mj.uncertainty.study import Findings, Plan

__all__ = ["simulate", "compare_surfaces", "tribometer", "tune_friction", "uncertainty", "render", "track",
           "load_params", "surfaces", "Run", "SurfaceComparison", "Uncertainty", "Tracked", "Params", "Surface",
           "ConfigError", "SimulationError", "OverTemperatureWarning",
           "load_plugins", "plugin_path"]  # inchworm_mj.__all__ too (it loads this on use)

_DEFAULT_SURFACES = ("wood", "paper", "sandpaper")
_FILES = {"--config": "config", "--surface-file": "surface_file"}  # the command line's file options: their argument


# -- errors and progress -------------------------------------------------------------------------------------------
_COMMAND_LINE = contextvars.ContextVar("command_line", default=False)


@contextlib.contextmanager
def command_line() -> Iterator[None]:
    """While the command line runs a command: errors keep naming its options (``--current``, ``--out``, ...) and
    the functions do not warn (the commands print their own warning lines)."""
    token = _COMMAND_LINE.set(True)
    try:
        yield
    finally:
        _COMMAND_LINE.reset(token)


@contextlib.contextmanager
def _naming(names: Mapping[str, str]) -> Iterator[None]:
    """Re-raise a :class:`ConfigError` whose message starts with a key of ``names`` (a field or an option) with
    that key replaced by its value (the argument that gave it); not while the command line runs."""
    try:
        yield
    except ConfigError as exc:
        if _COMMAND_LINE.get():
            raise
        message = str(exc)
        for old, new in names.items():
            if message.startswith(f"{old}:"):
                raise ConfigError(new + message[len(old):]) from None
        raise


def _progress(progress: bool | Progress, label: str) -> Progress | None:
    """``progress`` as a ``(done, total)`` callback: a ``tqdm.auto`` bar for True, none for False, else itself."""
    if callable(progress):
        return progress
    return notebook_bar(label) if progress else None


def _check_workers(workers: int | None) -> None:
    """ConfigError naming ``workers`` unless it is None (all cores) or a count of processes."""
    from inchworm_mj.core import bounds

    if workers is not None:
        bounds.check(workers, "workers", bounds.OPTIONS["--workers"])


def _warn_over_temp(summary: Mapping[str, Any], params: Params) -> None:
    """An :class:`OverTemperatureWarning` if the run's spring passed ``spring.max_temp_c``."""
    from inchworm_mj.core.sma.limits import over_temp_warning

    message = over_temp_warning(summary["max_sma_temp_c"], params, summary["surface"])
    if message is not None and not _COMMAND_LINE.get():
        warnings.warn(message, OverTemperatureWarning, stacklevel=3)


# -- parameters ----------------------------------------------------------------------------------------------------
def _tables(overrides: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Dotted overrides (``{"section.key": value}``) as TOML-like tables; ConfigError naming a name that is not
    ``SECTION.KEY`` of a known section."""
    tables: dict[str, dict[str, Any]] = {}
    for name, value in overrides.items():
        section, dot, key = name.partition(".")
        if not dot or not key or section not in SECTIONS:
            raise ConfigError(f"{name}: unknown parameter; allowed: SECTION.KEY with SECTION one of "
                              f"{', '.join(SECTIONS)} (the tables of models/params.toml)")
        tables.setdefault(section, {})[key] = value
    return tables


def load_params(config: str | Path | None = None, surface_file: str | Path | None = None,
                **overrides: Any) -> Params:
    """The parameters of a run (SI units inside; TOML keys ending in ``_c`` are degrees C): the defaults of
    ``models/params.toml``, then ``config`` (a TOML file of any of its tables), then ``overrides`` by dotted name
    (``load_params(**{"run.current_a": 3.0})``), each checked against its type and bounds as in a config file.
    The run's surface (``run.surface``) is read from ``surface_file`` (a TOML file of surfaces; default: the
    built-in ``models/surfaces.toml``). Raises :class:`ConfigError` naming the field, or ``config``/``surface_file``
    for a file that cannot be read."""
    return _load(config, surface_file, overrides, {})


def _load(config: str | Path | None, surface_file: str | Path | None, overrides: Mapping[str, Any],
          names: Mapping[str, str]) -> Params:
    from inchworm_mj.core import config as configs
    from inchworm_mj.core.sma.limits import check_current

    tables = _tables(overrides)
    with _naming({**_FILES, **names}):
        params = configs.load_params(config, tables, surface_file)
        check_current(params, "run.current_a")
    return params


def _params(params: Params | None, surface_file: str | Path | None, run: Mapping[str, Any],
            overrides: Mapping[str, Any]) -> Params:
    """A function's parameters: ``params`` (or :func:`load_params` of ``overrides``) with the run arguments that
    are not None (``surface``, ``current_a``, ...) set; an error in one of those names the argument."""
    given = {k: v for k, v in run.items() if v is not None}
    names = {f"run.{k}": k for k in given}
    if params is None:
        return _load(None, surface_file, {**overrides, **{f"run.{k}": v for k, v in given.items()}}, names)
    if overrides:
        first = next(iter(overrides))
        raise ConfigError(f"{first}: not read with params; allowed: give it to load_params and pass its result as "
                          f"params, or leave params out")
    if not isinstance(params, Params):
        raise ConfigError(f"params: got {type(params).__name__}; allowed: a Params (from load_params)")
    if not given:
        return params
    from inchworm_mj.core.config import load_surface
    from inchworm_mj.core.sma.limits import check_current

    with _naming({**_FILES, **names}):
        if "surface" in given:
            given["surface"] = load_surface(given["surface"], surface_file, params.sole)
        params = params.replace_run(**given)
        if "current_a" in given:
            check_current(params, "run.current_a")
    return params


def surfaces(surface_file: str | Path | None = None) -> dict[str, Surface]:
    """The surfaces of ``surface_file`` (a TOML file of ``[NAME]`` tables; default: the built-in
    ``models/surfaces.toml``: wood, paper, sandpaper) by name, each with its feet's friction coefficients
    (dimensionless) for the built-in sole and its roughness (m) where given."""
    from inchworm_mj.core.config import surface_from_table, surface_tables

    with _naming(_FILES):
        return {name: surface_from_table(name, table) for name, table in surface_tables(surface_file).items()}


# -- the engine plugins --------------------------------------------------------------------------------------------
def plugin_path() -> Path:
    """The installed library of the project's MuJoCo engine plugins (``inchworm_mj/plugin/libinchworm_plugins.so``,
    compiled from ``inchworm_mj/plugin/src/*.c`` by ``pip install``); an installation error when it was not built."""
    from inchworm_mj.core.plugin import library_path

    return library_path()


def load_plugins() -> Path:
    """Register the project's plugins with MuJoCo (``mujoco.mj_loadPluginLibrary``; once per process, however often
    it is called), so that a model naming them loads; returns :func:`plugin_path`."""
    from inchworm_mj.core.plugin import load_plugins as load

    return load()


# -- one run -------------------------------------------------------------------------------------------------------
class Run:
    """One simulated run. ``trajectory``: the samples as named numpy arrays, the columns of ``trajectory.csv``
    (``t_s`` in s from the drive's start, ``sma_temp_c`` in C, positions ``..._mm`` in mm, forces ``..._n`` in N,
    ``current_a`` in A); ``summary``: the contents of ``summary.json`` (displacement in mm and mm/cycle, speed in
    mm/s, peak SMA temperature in C, ...); ``params``: its :class:`Params`; ``result``: the raw record (SI)."""

    def __init__(self, result: Result) -> None:
        from inchworm_mj.outputs import TRAJECTORY_COLUMNS, trajectory_rows
        from inchworm_mj.core.sma.limits import over_temp_warning

        self.result = result
        self.params: Params = result.params
        columns = np.array(trajectory_rows(result), dtype=float).reshape(-1, len(TRAJECTORY_COLUMNS)).T
        self.trajectory: dict[str, np.ndarray] = {c[0]: v for c, v in zip(TRAJECTORY_COLUMNS, columns)}
        summary = result.summary()
        summary["over_temp_limit"] = over_temp_warning(summary["max_sma_temp_c"], self.params,
                                                       summary["surface"]) is not None
        self.summary: dict[str, Any] = summary

    def __repr__(self) -> str:
        s = self.summary
        return (f"<Run {s['surface']}: {s['current_a']:g} A, duty {s['duty']:g}, {s['cycles']} x {s['period_s']:g} s; "
                f"{s['displacement_mm_per_cycle']:.2f} mm/cycle, peak SMA {s['max_sma_temp_c']:.1f} C>")

    def to_pandas(self) -> pandas.DataFrame:
        """The trajectory as a pandas DataFrame (columns as in ``trajectory.csv``, units in their names); needs
        pandas, which the package does not install."""
        try:
            import pandas
        except ImportError:
            raise ImportError("to_pandas: needs pandas (pip install pandas)") from None
        return pandas.DataFrame(self.trajectory)

    def plot(self) -> Figure:
        """The figure ``simulate`` writes as ``trajectory.png``: the feet and the centre of mass (mm) against time
        (s), with the SMA's temperature (C), martensite fraction, force (N) and the soles' bristles touching."""
        from inchworm_mj.runs import trajectory_figure

        return trajectory_figure(self.result)

    def save(self, folder: str | Path) -> list[Path]:
        """Write the files of ``simulate`` into ``folder`` (made if missing), each atomically:
        ``trajectory.csv`` (mm, C, N, s), ``summary.json`` and ``trajectory.png``; returns their paths."""
        from inchworm_mj.runs import SIMULATE_FILES, plot_trajectory, write_run

        folder = Path(folder)
        write_run(folder, self)
        plot_trajectory(self.result, folder / SIMULATE_FILES[2])
        return [folder / f for f in SIMULATE_FILES]


def simulate(surface: str | None = None, current_a: float | None = None, duty: float | None = None,
             period_s: float | None = None, cycles: int | None = None, params: Params | None = None,
             surface_file: str | Path | None = None, progress: bool | Progress = True, **overrides: Any) -> Run:
    """Crawl on one surface: ``cycles`` periods of the drive from a settled rest (the paper's experiment, section
    4); what ``inchworm-mj simulate`` runs.

    The drive: a square wave of ``current_a`` (A) for ``duty`` (0 to 1) of each ``period_s`` (s). Arguments left
    None take their value from ``params`` (default: :func:`load_params` of ``overrides``, whose defaults are
    sandpaper, 4 A, duty 0.25, 240 s, 3 cycles). ``surface`` names a built-in surface or one in
    ``surface_file``. ``overrides``: parameters by dotted name (``**{"run.settle_s": 2.0}``), without ``params``.
    A run whose spring passes ``spring.max_temp_c`` warns (:class:`OverTemperatureWarning`)."""
    p = _params(params, surface_file, {"surface": surface, "current_a": current_a, "duty": duty,
                                       "period_s": period_s, "cycles": cycles}, overrides)
    from inchworm_mj.core.sim import simulate as run_simulation

    run = Run(run_simulation(p, progress=_progress(progress, f"simulate {p.surface.name}")))
    _warn_over_temp(run.summary, p)
    return run


# -- several surfaces ----------------------------------------------------------------------------------------------
class SurfaceComparison:
    """The same drive on several surfaces: ``runs`` (a :class:`Run` each, in order) and ``table``, the columns of
    ``surfaces.csv`` as arrays (``surface``; ``displacement_mm_per_cycle`` in mm; ``speed_mm_s`` in mm/s;
    ``holding_backslip_mm_per_stroke`` in mm; ``max_sma_temp_c`` in C)."""

    def __init__(self, runs: Sequence[Run]) -> None:
        from inchworm_mj.runs import SURFACE_COLUMNS

        self.runs: list[Run] = list(runs)
        self.columns: tuple[str, ...] = SURFACE_COLUMNS
        self.table: dict[str, np.ndarray] = {c: np.array([r.summary[c] for r in self.runs]) for c in SURFACE_COLUMNS}

    def __getitem__(self, surface: str) -> Run:
        """The run on ``surface`` (its first, if it was listed twice)."""
        for r in self.runs:
            if r.params.surface.name == surface:
                return r
        raise KeyError(surface)

    def __repr__(self) -> str:
        crawl = ", ".join(f"{r.params.surface.name} {r.summary['displacement_mm_per_cycle']:.2f}" for r in self.runs)
        return f"<SurfaceComparison mm/cycle: {crawl}>"

    def rows(self) -> list[list[Any]]:
        """The rows of ``surfaces.csv`` (one per run, :attr:`columns`' order)."""
        return [[r.summary[c] for c in self.columns] for r in self.runs]

    def to_pandas(self) -> pandas.DataFrame:
        """:attr:`table` as a pandas DataFrame (needs pandas, which the package does not install)."""
        try:
            import pandas
        except ImportError:
            raise ImportError("to_pandas: needs pandas (pip install pandas)") from None
        return pandas.DataFrame(self.table)

    def plot(self) -> Figure:
        """The figure ``compare-surfaces`` writes as ``displacement.png``: each surface's centre-of-mass
        displacement (mm) against time (s)."""
        from inchworm_mj.runs import displacement_figure

        return displacement_figure([r.result for r in self.runs])

    def save(self, folder: str | Path) -> list[Path]:
        """Write the files of ``compare-surfaces`` into ``folder`` (made if missing), each atomically:
        ``surfaces.csv`` (mm, mm/s, C) and ``displacement.png``; returns their paths."""
        from inchworm_mj import outputs
        from inchworm_mj.runs import COMPARE_FILES, plot_displacement

        folder = Path(folder)
        table, figure = COMPARE_FILES
        outputs.write_csv(folder / table, self.columns, self.rows())
        plot_displacement([r.result for r in self.runs], folder / figure)
        return [folder / f for f in COMPARE_FILES]


def compare_surfaces(surfaces: Sequence[str] = _DEFAULT_SURFACES, current_a: float | None = None,
                     duty: float | None = None, period_s: float | None = None, cycles: int | None = None,
                     params: Params | None = None, surface_file: str | Path | None = None,
                     workers: int | None = None, progress: bool | Progress = True,
                     **overrides: Any) -> SurfaceComparison:
    """The same drive (``current_a`` in A, ``duty``, ``period_s`` in s, ``cycles``) on each of ``surfaces``, in
    parallel processes (``workers``, default: one per surface up to the cores); what ``inchworm-mj
    compare-surfaces`` runs. Other arguments as :func:`simulate`'s."""
    if isinstance(surfaces, str) or not surfaces:
        raise ConfigError(f"surfaces: got {surfaces!r}; allowed: a list of one surface name or more")
    _check_workers(workers)
    base = _params(params, surface_file, {"surface": surfaces[0], "current_a": current_a, "duty": duty,
                                          "period_s": period_s, "cycles": cycles}, overrides)
    each = [base] + [_params(base, surface_file, {"surface": name}, {}) for name in surfaces[1:]]
    from inchworm_mj.runs import compare

    results = compare(each, workers, _progress(progress, f"compare-surfaces ({len(each)} runs)"))
    comparison = SurfaceComparison([Run(r) for r in results])
    for r in comparison.runs:
        _warn_over_temp(r.summary, r.params)
    return comparison


# -- the feet's friction -------------------------------------------------------------------------------------------
def tribometer(surface: str | None = None, foot: str = "rear", params: Params | None = None,
               surface_file: str | Path | None = None, progress: bool | Progress = True,
               **overrides: Any) -> TribometerResult:
    """The virtual tribometer (``inchworm-mj tribometer``): one foot (``"rear"`` or ``"front"``) dragged forward
    and backward at 0.01, 0.1 and 1 mm/s, pulled by a slow ramp forward, backward and sideways (breakaway force in
    N, pre-sliding travel in m), its creep under half that load (m/s) and a load reversal. Returns the
    :class:`~inchworm_mj.tribometer.TribometerResult` (arrays in SI units). Other arguments as :func:`simulate`'s."""
    if foot not in ("rear", "front"):
        raise ConfigError(f"foot: got {foot!r}; allowed: rear, front")
    p = _params(params, surface_file, {"surface": surface}, overrides)
    from inchworm_mj.tribometer import measure

    return measure(p, foot, _progress(progress, f"tribometer {p.surface.name} ({foot} foot)"))


def _check_bounds(value: Any, name: str) -> tuple[float, float]:
    from inchworm_mj.core import bounds

    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        lo = hi = math.nan
    if not (bounds.FRICTION.holds(lo) and bounds.FRICTION.holds(hi) and lo < hi):
        raise ConfigError(f"{name}: got {value!r}; allowed: (low, high) with 0 < low < high <= "
                          f"{bounds.FRICTION.high:g}")
    return lo, hi


def _fit_log(progress: bool | Callable[[str], None]) -> Callable[[str], None]:
    """A fit's per-evaluation log: ``progress`` itself if callable, else a ``tqdm.auto`` counter of simulations
    showing the last line (True) or nothing (False)."""
    if callable(progress):
        return progress
    if not progress:
        return lambda line: None
    from tqdm.auto import tqdm

    bar = tqdm(desc="tune-friction", unit=" simulations")

    def log(line: str) -> None:
        bar.update(1)
        bar.set_postfix_str(line.split(": ", 1)[-1], refresh=True)
    return log


def tune_friction(trace: Trace | str | Path | None = None, target_mm_per_cycle: float | None = None,
                  surface: str | None = None, current_a: float | None = None, duty: float | None = None,
                  period_s: float | None = None, cycles: int | None = None, params: Params | None = None,
                  surface_file: str | Path | None = None, forward_bounds: tuple[float, float] | None = None,
                  backward_bounds: tuple[float, float] | None = None, grid: int = 3, workers: int | None = None,
                  scheduler: str | None = None, progress: bool | Callable[[str], None] = True,
                  **overrides: Any) -> FitResult:
    """Fit the feet's forward and backward friction coefficients (at the reference speed) so that the crawl
    matches a measurement (``inchworm-mj tune-friction``): a foot ``trace`` (a
    :class:`~inchworm_mj.fit.friction.Trace` in s and m, e.g. :attr:`Tracked.trace`, or a CSV of ``t_s,
    rear_x_mm, front_x_mm``; ``cycles`` defaults to the periods it covers) or a displacement per cycle,
    ``target_mm_per_cycle`` (mm). ``forward_bounds``/``backward_bounds``: (low, high) of each coefficient (default:
    from the bands of models/bands.toml); ``grid``: points per coefficient of the starting grid. Simulations run
    on ``workers`` local Dask processes (default: all cores) or the Dask ``scheduler`` at that address. Returns the
    :class:`~inchworm_mj.fit.friction.FitResult` (coefficients, residual in mm, 95 % intervals, the fitted
    :class:`Surface`). Other arguments as :func:`simulate`'s."""
    from inchworm_mj import parallel
    from inchworm_mj.core import bounds
    from inchworm_mj.fit import friction, sweep

    if (trace is None) == (target_mm_per_cycle is None):
        raise ConfigError("trace: give one of trace and target_mm_per_cycle; allowed: a foot trace or a "
                          "displacement per cycle")
    if isinstance(trace, (str, Path)):
        trace = friction.read_trace(trace, "trace")
    if target_mm_per_cycle is not None:
        bounds.check(target_mm_per_cycle, "target_mm_per_cycle", bounds.OPTIONS["--target-displacement"])
    bounds.check(grid, "grid", bounds.OPTIONS["--grid"])
    _check_workers(workers)
    p = _params(params, surface_file, {"surface": surface, "current_a": current_a, "duty": duty,
                                       "period_s": period_s, "cycles": cycles}, overrides)
    if trace is not None and cycles is None:
        p = p.replace_run(cycles=friction.cycles_for(trace, p.run.period_s))
    defaults = (None, None) if forward_bounds and backward_bounds else friction.default_bounds(p)
    search = (_check_bounds(forward_bounds or defaults[0], "forward_bounds"),
              _check_bounds(backward_bounds or defaults[1], "backward_bounds"))
    log = _fit_log(progress)
    with _naming({"--cycles": "cycles"}), parallel.task_runner(scheduler, workers) as run:
        run_many = sweep.crawl_many(run)
        if trace is None:
            return friction.fit_displacement(p, target_mm_per_cycle, search, run_many, grid, log)
        return friction.fit_trace(p, trace, search, run_many, grid, log)


# -- uncertainty ---------------------------------------------------------------------------------------------------
class Uncertainty:
    """An uncertainty run: ``plan`` (the base parameters, the sampled inputs with their bands, the sensitivity
    design) and its ``findings`` (each surface's crawl per sample in mm/cycle and back-slip in mm/stroke, their
    intervals, the sensitivity indices); ``order_plan`` and ``order_findings``, the space-filling sample of the
    surfaces' order (its ``orders``: each order's count of samples); ``simulated`` (samples simulated now, the
    rest came from the logs) and ``folder`` (where their ``samples.csv`` and ``design.json`` are)."""

    def __init__(self, plan: Plan, findings: Findings, order_plan: Plan, order_findings: Findings, simulated: int,
                 folder: Path) -> None:
        self.plan, self.findings, self.simulated, self.folder = plan, findings, simulated, folder
        self.order_plan, self.order_findings = order_plan, order_findings

    def __repr__(self) -> str:
        return (f"<Uncertainty {self.plan.design.method}: {len(self.plan.design.x)} samples over "
                f"{len(self.plan.inputs)} inputs and {len(self.order_plan.design.x)} order samples on "
                f"{', '.join(self.plan.surfaces)}>")


def uncertainty(surfaces: Sequence[str] = _DEFAULT_SURFACES, method: str = "morris", samples: int = 120,
                order_samples: int = 256, seed: int = 0, inputs: str | Sequence[str] | None = None,
                bands: str | Path | Mapping[str, Band] | None = None, cycles: int | None = None,
                current_a: float | None = None, duty: float | None = None, period_s: float | None = None,
                params: Params | None = None, surface_file: str | Path | None = None, held: Sequence[str] = (),
                plan: Plan | None = None, order_plan: Plan | None = None, folder: str | Path | None = None,
                workers: int | None = None, scheduler: str | None = None, progress: bool | Progress = True,
                **overrides: Any) -> Uncertainty:
    """How sure the surface comparison is (``inchworm-mj uncertainty``, docs/uncertainty.md): each of ``samples``
    parameter sets of a ``method`` design (``"morris"`` or ``"sobol"``, seeded by ``seed``) over the inputs'
    sourced bands (models/bands.toml, with ``bands``' over them: a TOML file of the same layout, or
    :class:`~inchworm_mj.core.params.Band` objects by key), and each of ``order_samples`` points of a space-filling
    sample over the same bands (the surfaces' order), crawls ``cycles`` periods of the drive (A, s; default 1
    period, the first from a straight body, or ``params``' cycles) on each of ``surfaces``. ``inputs``: sample only
    the bands whose keys start with this prefix or one of these; ``held``, and the keys of ``overrides``, are held
    at their value. Samples are logged to ``folder``/samples.csv and ``folder``/order/samples.csv as they finish (a
    rerun resumes from them; default: a temporary folder) and run on ``workers`` local Dask processes or the Dask
    ``scheduler``. ``plan``, ``order_plan``: :class:`~inchworm_mj.uncertainty.study.Plan` objects made before (then
    the arguments that make them are not read). Other arguments as :func:`simulate`'s."""
    from inchworm_mj import parallel
    from inchworm_mj.uncertainty import study

    _check_workers(workers)
    if plan is None or order_plan is None:
        plan, order_plan = _plans(surfaces, method, samples, order_samples, seed, inputs, bands, cycles, current_a,
                                  duty, period_s, params, surface_file, held, overrides)
    sizes = [len(p.design.x) * len(p.surfaces) for p in (plan, order_plan)]
    report = _progress(progress, f"uncertainty ({len(plan.design.x)} samples + {len(order_plan.design.x)} order "
                                 f"samples x {len(plan.surfaces)} surfaces)")
    with contextlib.ExitStack() as stack:
        out = Path(folder) if folder is not None else Path(stack.enter_context(tempfile.TemporaryDirectory()))
        found, simulated = [], 0
        for p, where, before in ((plan, out, 0), (order_plan, out / study.ORDER, sizes[0])):
            bar = None if report is None else (lambda done, total, before=before: report(before + done, sum(sizes)))
            logged, done = study.run(p, where, lambda finished: parallel.task_runner(scheduler, workers, finished), bar)
            found.append(study.findings(p, logged))
            simulated += done
        return Uncertainty(plan, found[0], order_plan, found[1], simulated, out)


def _plans(surfaces: Sequence[str], method: str, samples: int, order_samples: int, seed: int,
           inputs: str | Sequence[str] | None, bands: str | Path | Mapping[str, Band] | None, cycles: int | None,
           current_a: float | None, duty: float | None, period_s: float | None, params: Params | None,
           surface_file: str | Path | None, held: Sequence[str], overrides: Mapping[str, Any]) -> tuple[Plan, Plan]:
    """:func:`uncertainty`'s plans (the sensitivity design's, the order's) from its arguments."""
    from inchworm_mj.core import bounds as limits
    from inchworm_mj.core.config import surface_tables
    from inchworm_mj.core.params import load_bands
    from inchworm_mj.uncertainty import analysis, study

    if isinstance(surfaces, str) or not surfaces:
        raise ConfigError(f"surfaces: got {surfaces!r}; allowed: a list of one surface name or more")
    if method not in analysis.METHODS:
        raise ConfigError(f"method: got {method!r}; allowed: {', '.join(analysis.METHODS)}")
    limits.check(samples, "samples", limits.OPTIONS["--samples"])
    limits.check(order_samples, "order_samples", limits.OPTIONS["--order-samples"])
    limits.check(seed, "seed", limits.OPTIONS["--seed"])
    with _naming(_FILES):
        known = surface_tables(surface_file)
    for name in surfaces:
        if name not in known:
            raise ConfigError(f"surfaces: unknown surface {name!r}; allowed: {', '.join(known)}")
    if params is None and cycles is None:
        cycles = 1
    base = _params(params, surface_file, {"surface": surfaces[0], "cycles": cycles, "current_a": current_a,
                                          "duty": duty, "period_s": period_s}, overrides)
    every = {k: b for k, b in load_bands().items() if not (surface_file and k.startswith("surfaces."))}
    if bands is not None:
        every |= load_bands(bands, "bands") if isinstance(bands, (str, Path)) else dict(bands)
    chosen = None if inputs is None else [inputs] if isinstance(inputs, str) else list(inputs)
    return tuple(study.plan(base, known, list(surfaces), every, how, count, seed, [*held, *overrides], chosen)
                 for how, count in ((method, samples), ("qmc", order_samples)))


# -- video ---------------------------------------------------------------------------------------------------------
_VIDEO_ARGUMENTS = {"--out": "path", "--fps": "fps", "--speedup": "speedup", "--width": "width",
                    "--height": "height"}


def render(path: str | Path, surface: str | Sequence[str] | None = None, current_a: float | None = None,
           duty: float | None = None, period_s: float | None = None, cycles: int | None = None, camera: str = "side",
           width: int = 960, height: int = 540, fps: float = 30.0, speedup: float = 60.0, markers: bool = False,
           params: Params | None = None, surface_file: str | Path | None = None, progress: bool | Progress = True,
           **overrides: Any) -> dict[str, Any]:
    """Simulate ``cycles`` drive periods (default 1, or ``params``' cycles) and write a gait video to ``path``
    (``.mp4`` or ``.gif``; ``inchworm-mj render``): ``width`` x ``height`` pixels, ``fps`` frames per second,
    ``speedup`` simulated seconds per second of video, from the ``camera`` ``"side"``, ``"top"`` or ``"track"``;
    several ``surface`` names give one labelled lane each; ``markers`` draws the tracker's ArUco markers on the
    feet (a video for :func:`track`). Returns the summary: frames, ``video_s`` (s), ``bytes``, each lane's
    ``displacement_mm`` and ``max_sma_temp_c``, timings (s). Other arguments as :func:`simulate`'s."""
    from inchworm_mj.video import CAMERAS, render_video

    names = [surface] if surface is None or isinstance(surface, str) else list(surface)
    if params is None and cycles is None:
        cycles = 1
    drive = {"current_a": current_a, "duty": duty, "period_s": period_s, "cycles": cycles}
    if not names:
        raise ConfigError("surface: got []; allowed: a surface name, or a list of one or more")
    base = _params(params, surface_file, {"surface": names[0], **drive}, overrides)
    lanes = [base] + [_params(base, surface_file, {"surface": n}, {}) for n in names[1:]]
    if camera not in CAMERAS:
        raise ConfigError(f"camera: got {camera!r}; allowed: {', '.join(CAMERAS)}")
    with _naming(_VIDEO_ARGUMENTS):
        return render_video(lanes, Path(path), camera, width, height, fps, speedup,
                            _progress(progress, f"render {Path(path).name}"), markers)


class Tracked:
    """The feet's trace found in a video (:func:`track`): ``trace`` (a :class:`~inchworm_mj.fit.friction.Trace`:
    ``t_s`` in s from the heater's switch-on, ``rear_x_m``/``front_x_m`` in m, what :func:`tune_friction` fits),
    ``summary`` (the contents of ``track.json``: scale in px/mm, frames tracked and lost, position noise in mm) and
    the raw ``track``."""

    def __init__(self, track: Any, trace: Trace, summary: dict[str, Any], picture: tuple[Any, Any, int],
                 fps: float, switch_on_s: float, speedup: float) -> None:
        self.track, self.trace, self.summary = track, trace, summary
        self._picture, self._timing = picture, (fps, switch_on_s, speedup)

    def __repr__(self) -> str:
        s = self.summary
        return (f"<Tracked {s['frames_tracked']} of {s['frames_read']} frames, scale {s['scale_px_per_mm']:.3f} "
                f"px/mm ({s['scale_source']})>")

    def plot(self) -> Figure:
        """The figure ``track`` writes as ``track.png``: a frame with the detections, and each foot's displacement
        (mm) against time (s)."""
        from inchworm_mj.tracking.tracked import track_figure

        return track_figure(self.track, *self._picture, *self._timing)

    def save(self, folder: str | Path) -> list[Path]:
        """Write the files of ``track`` into ``folder`` (made if missing), each atomically: ``trace.csv`` (s, mm),
        ``track.json`` and ``track.png``; returns their paths."""
        from inchworm_mj import outputs
        from inchworm_mj.fit.friction import write_trace
        from inchworm_mj.tracking.tracked import FILES

        folder = Path(folder)
        trace_csv, track_json, track_png = FILES
        write_trace(folder / trace_csv, self.trace)
        outputs.write_json(folder / track_json, self.summary)
        outputs.save_figure(self.plot(), folder / track_png)
        return [folder / f for f in FILES]


_TRACK_ARGUMENTS = {"--switch-on": "switch_on_s", "--ruler": "ruler", "--scale-px-per-mm": "scale_px_per_mm",
                   "VIDEO": "video", "--fps": "fps"}


def track(video: str | Path, speedup: float = 1.0, fps: float | None = None, switch_on_s: float = 0.0,
          marker_mm: float | None = None, marker_height_mm: float | None = None,
          scale_px_per_mm: float | None = None, ruler: str | tuple[float, float, float] | None = None,
          progress: bool | Progress = True) -> Tracked:
    """Find the feet's ArUco markers in every frame of ``video`` (a side view; ``inchworm-mj track``,
    docs/tracking.md) and estimate the feet's trace. ``speedup``: seconds of the experiment per second of video;
    ``fps``: the video's frames per second (default: the file's); ``switch_on_s``: the video time (s) at which the
    heater switches on (t_s = 0 there); ``marker_mm``: the markers' side (mm, default 8); ``marker_height_mm``: their
    centres' height above the soles (mm, default 5). The scale (px per mm in the markers' plane) is
    ``scale_px_per_mm``, or from a ``ruler`` (two marks' x in px and their distance in mm: ``(x1, x2, mm)`` or the
    text ``"x1,x2,mm"``), or from the markers' size."""
    from inchworm_mj.core import bounds
    from inchworm_mj.fit.friction import Trace
    from inchworm_mj.tracking import markers, trace, tracked
    from inchworm_mj.tracking.video import Video

    marker_mm = markers.SIDE_M * 1e3 if marker_mm is None else marker_mm
    marker_height_mm = markers.HEIGHT_M * 1e3 if marker_height_mm is None else marker_height_mm

    for value, name, option in ((speedup, "speedup", "--speedup"), (switch_on_s, "switch_on_s", "--switch-on"),
                                (marker_mm, "marker_mm", "--marker-mm"),
                                (marker_height_mm, "marker_height_mm", "--marker-height-mm"),
                                (fps, "fps", "--fps"), (scale_px_per_mm, "scale_px_per_mm", "--scale-px-per-mm")):
        if value is not None:
            bounds.check(value, name, bounds.OPTIONS[option])
    if scale_px_per_mm is not None and ruler is not None:
        raise ConfigError("ruler: cannot be combined with scale_px_per_mm; allowed: one of them")
    side_m, height_m = marker_mm * 1e-3, marker_height_mm * 1e-3
    with _naming(_TRACK_ARGUMENTS):
        scale = (trace.given_scale(scale_px_per_mm) if scale_px_per_mm is not None
                 else trace.parse_ruler(ruler if isinstance(ruler, str) else ",".join(map(repr, ruler)))
                 if ruler is not None else None)
        with Video(Path(video), fps) as v:
            found, frame, seen, index = tracked.track_video(v, side_m, height_m, speedup, switch_on_s, scale,
                                                             _progress(progress, f"track {v.path.name}"))
    summary = tracked.summary(found, v, speedup, switch_on_s, side_m, height_m)
    return Tracked(found, Trace(found.t_s, found.x_m["rear"], found.x_m["front"]), summary, (frame, seen, index),
                   v.fps, switch_on_s, speedup)
