"""``fit-sma``: least-squares fit of the SMA force law to bench data (``t_s, temp_c, strain_pct, load_n``).

Bench data are runs of a spring hung with a weight and heated (``bench-test`` writes them):
``strain_pct`` is the contraction from the cold loaded length, 100 (L_ref - L) / L_ref, and a
new run starts where ``t_s`` goes back or the load changes.

- ``--model paper``: the six coefficients of eq. 7, sigma = P(strain %, T in C), with sigma the
  tension over the wire cross-section in Pa (the project's reading of Table 2). The residual is
  P(strain, T) - load / A_wire; the model is linear in the coefficients.
- ``--model spring``: the one-way spring law with the configured kinetics, fitted through the
  strain it predicts: G_M, G_A (the phases' rates k = G d^4 / 8 D^3 n), the martensitic set
  delta_L, and A_s, A_f, M_s, M_f; xi follows the kinetics (with return-point memory, so
  thermocouple noise does not ratchet it) along the measured temperature of each run from full
  martensite. The residual is predicted minus measured strain (percent).

Confidence intervals are 95 % from the Jacobian at the optimum, cov = s^2 (J^T J)^-1 with
s^2 = RSS / (n - p) and Student's t quantile.
"""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from inchworm_mj import outputs

from inchworm_mj.core import bounds
from inchworm_mj.core.errors import ConfigError
from inchworm_mj.core.inputs import read_columns
from inchworm_mj.options import (add_command, output_options, params_from_args, print_written, progress_bar, refuse,
                                 sma_options)
from inchworm_mj.core.params import PAPER_PRESETS, ZERO_C_IN_K, Params, SpringParams
from inchworm_mj.core.sma import force as force_law
from inchworm_mj.core.sma import kinetics
from inchworm_mj.core.sma.bench import BENCH_COLUMNS, STANDARD_GRAVITY_M_S2
from inchworm_mj.core.sma.model import SmaModel

MODELS = ("paper", "spring")
BRANCHES = ("all", "heating", "cooling")
FIT_SMA_FILES = ("fit.json", "fit.png")
MAX_EVALUATIONS = 400  # residual evaluations of the spring fit (progress bar total)
MIN_BAND_K = 0.5  # a transformation band is at least this wide


@dataclass(frozen=True)
class BenchData:
    """Bench samples in SI (K, N) and percent strain, with the run each belongs to."""

    t_s: np.ndarray
    temp_k: np.ndarray
    strain_pct: np.ndarray
    load_n: np.ndarray
    run: np.ndarray  # run index per sample

    def runs(self) -> list[np.ndarray]:
        """Sample indices of each run, in time order."""
        return [np.flatnonzero(self.run == k) for k in range(int(self.run.max()) + 1)]

    def branch_mask(self, branch: str) -> np.ndarray:
        """Samples of a branch: heating = up to each run's peak temperature, cooling = from it."""
        mask = np.ones(self.t_s.size, dtype=bool)
        if branch == "all":
            return mask
        for idx in self.runs():
            peak = idx[int(np.argmax(self.temp_k[idx]))]
            mask[idx] = idx <= peak if branch == "heating" else idx >= peak
        return mask


def read_bench_csv(path: Path) -> BenchData:
    """Read bench data; ConfigError (one line) if the file or a column is missing or not numeric."""
    columns = read_columns(path, "DATA", BENCH_COLUMNS, min_rows=10)
    t, temp_c, strain, load = (columns[c] for c in BENCH_COLUMNS)
    if np.any(load <= 0):
        raise ConfigError(f"DATA: {path} column load_n has values <= 0; allowed: a hanging load > 0 N")
    new_run = np.concatenate([[False], (np.diff(t) <= 0) | (np.diff(load) != 0)])
    return BenchData(t, temp_c + ZERO_C_IN_K, strain, load, np.cumsum(new_run))


@dataclass(frozen=True)
class FitResult:
    """Fitted parameters (in the units of ``units``), 95 % half-widths, and the residual."""

    model: str
    names: tuple[str, ...]
    units: tuple[str, ...]
    values: np.ndarray
    ci95: np.ndarray
    rms_residual: float
    residual_unit: str
    samples: int

    def as_dict(self) -> dict:
        return {"model": self.model, "samples": self.samples, "rms_residual": self.rms_residual,
                "residual_unit": self.residual_unit,
                "parameters": {n: {"value": float(v), "ci95": float(c), "unit": u}
                               for n, u, v, c in zip(self.names, self.units, self.values, self.ci95)}}


def _confidence(jac: np.ndarray, residual: np.ndarray, transform: np.ndarray) -> np.ndarray:
    """95 % half-widths of ``transform @ params`` from the Jacobian of the residual in ``params``."""
    n, p = jac.shape
    dof = max(1, n - p)
    s2 = float(residual @ residual) / dof
    cov = transform @ np.linalg.pinv(jac.T @ jac) @ transform.T * s2
    from scipy import stats  # on use: seconds to import, and every command imports this module

    return stats.t.ppf(0.975, dof) * np.sqrt(np.maximum(np.diag(cov), 0.0))


# -- eq. 7 -----------------------------------------------------------------------------------------
def fit_paper(data: BenchData, model: SmaModel, mask: np.ndarray) -> FitResult:
    """Eq. 7 coefficients (strain %, T in C, sigma in Pa) by linear least squares."""
    e, tc = data.strain_pct[mask], data.temp_k[mask] - ZERO_C_IN_K
    sigma = data.load_n[mask] / model.geom.wire_area_m2
    scale = np.array([1e3, 1e2, 1.0, 1e4, 1e2, 1.0])  # rough magnitudes, for the conditioning only

    def residual(x: np.ndarray) -> np.ndarray:
        return force_law.paper_stress(e, tc, x * scale) - sigma

    from scipy import optimize  # on use: ~1 s to import

    sol = optimize.least_squares(residual, np.array(PAPER_PRESETS["6mm_contraction"]) / scale,
                                 method="lm", x_scale="jac")
    values = sol.x * scale
    ci = _confidence(sol.jac, sol.fun, np.diag(scale))
    return FitResult("paper", force_law.PAPER_TERMS, ("Pa/%", "Pa/%^2", "Pa/%^3", "Pa/C", "Pa/(C %)", "Pa/(C %^2)"),
                     values, ci, float(np.sqrt(np.mean(sol.fun**2))), "Pa", int(mask.sum()))


def paper_prediction(data: BenchData, model: SmaModel, coeffs) -> np.ndarray:
    """Strain (%) on eq. 7 carrying each sample's load, the root nearest the measured strain."""
    return np.array([force_law.paper_strain(w / model.geom.wire_area_m2, t - ZERO_C_IN_K, coeffs, e)
                     for w, t, e in zip(data.load_n, data.temp_k, data.strain_pct)])


# -- spring law ------------------------------------------------------------------------------------
SPRING_NAMES = ("shear_modulus_martensite", "shear_modulus_austenite", "martensite_set", "austenite_start",
                "austenite_finish", "martensite_start", "martensite_finish")
SPRING_UNITS = ("GPa", "GPa", "mm", "C", "C", "C", "C")
# fit variables: G_M, G_A (GPa), delta_L (mm), A_s (C), A_f - A_s (K), M_f (C), M_s - M_f (K)
_TO_NATURAL = np.array([[1, 0, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0, 0], [0, 0, 0, 1, 0, 0, 0],
                        [0, 0, 0, 1, 1, 0, 0], [0, 0, 0, 0, 0, 1, 1], [0, 0, 0, 0, 0, 1, 0]], dtype=float)


def spring_params_from(x: np.ndarray, base: SpringParams) -> SpringParams:
    """SpringParams with the fit variables ``x`` put in."""
    g_m, g_a, set_mm, a_s, width_a, m_f, width_m = x
    return dataclasses.replace(
        base, force_law="spring", shear_modulus_martensite_pa=g_m * 1e9, shear_modulus_austenite_pa=g_a * 1e9,
        martensite_set_m=set_mm * 1e-3, austenite_start_k=a_s + ZERO_C_IN_K,
        austenite_finish_k=a_s + width_a + ZERO_C_IN_K, martensite_finish_k=m_f + ZERO_C_IN_K,
        martensite_start_k=m_f + width_m + ZERO_C_IN_K)


def spring_prediction(data: BenchData, model: SmaModel) -> np.ndarray:
    """Strain (%) the spring law predicts: xi along each run's measured temperature, length at its load."""
    out = np.empty(data.t_s.size)
    for idx in data.runs():
        _, xi, heat_front, cool_front = model.initial_state(kinetics.INITIAL_MARTENSITE)[:4]
        for i in idx:
            load = data.load_n[i]
            xi, heat_front, cool_front = model.transform(xi, heat_front, cool_front, data.temp_k[i],
                                                         model.stress(load))
            rate, free = model.spring_law.line(xi)
            out[i] = model.strain_pct(free + load / rate)
    return out


def _search_box() -> tuple[list[float], list[float]]:
    """Bounds of the fit variables: the moduli and the transformation band inside what the parameters accept
    (:data:`inchworm_mj.core.bounds.PARAMS`), each band at most 100 K wide, so that its far end stays inside too."""
    g, t = bounds.PARAMS["spring.shear_modulus_austenite_pa"], bounds.PARAMS["spring.austenite_start_c"]
    widest = 100.0
    t_low, t_high = t.low, t.high - widest
    return ([g.low * 1e-9, g.low * 1e-9, 0.1, t_low, MIN_BAND_K, t_low, MIN_BAND_K],
            [g.high * 1e-9, g.high * 1e-9, 100.0, t_high, widest, t_high, widest])


def fit_spring(data: BenchData, params: Params, mask: np.ndarray,
               progress: Callable[[float, float], None] | None = None) -> FitResult:
    """Spring-law parameters from the strain they predict, starting from the configured values."""
    s = params.spring
    x0 = np.array([s.shear_modulus_martensite_pa * 1e-9, s.shear_modulus_austenite_pa * 1e-9,
                   s.martensite_set_m * 1e3, s.austenite_start_k - ZERO_C_IN_K,
                   s.austenite_finish_k - s.austenite_start_k, s.martensite_finish_k - ZERO_C_IN_K,
                   s.martensite_start_k - s.martensite_finish_k])
    lower, upper = _search_box()
    calls = [0]

    def residual(x: np.ndarray) -> np.ndarray:
        calls[0] += 1
        if progress:
            progress(min(calls[0], MAX_EVALUATIONS - 1), MAX_EVALUATIONS)
        model = SmaModel.from_params(spring_params_from(x, s), params.thermal)
        return (spring_prediction(data, model) - data.strain_pct)[mask]

    from scipy import optimize  # on use: ~1 s to import

    sol = optimize.least_squares(residual, x0, bounds=(lower, upper), x_scale="jac", diff_step=1e-4,
                                 max_nfev=MAX_EVALUATIONS)
    if progress:
        progress(MAX_EVALUATIONS, MAX_EVALUATIONS)
    ci = _confidence(sol.jac, sol.fun, _TO_NATURAL)
    return FitResult("spring", SPRING_NAMES, SPRING_UNITS, _TO_NATURAL @ sol.x, ci,
                     float(np.sqrt(np.mean(sol.fun**2))), "%", int(mask.sum()))


def natural_to_spring(values: np.ndarray, base: SpringParams) -> SpringParams:
    """SpringParams from fitted values in natural units (G in GPa, delta_L in mm, temperatures in C)."""
    g_m, g_a, set_mm, a_s, a_f, m_s, m_f = values
    return spring_params_from(np.array([g_m, g_a, set_mm, a_s, a_f - a_s, m_f, m_s - m_f]), base)


def fitted_prediction(result: FitResult, data: BenchData, params: Params) -> np.ndarray:
    """Strain (%) predicted at every sample by the fitted model."""
    if result.model == "paper":
        return paper_prediction(data, SmaModel.from_params(params.spring, params.thermal), result.values)
    return spring_prediction(data, SmaModel.from_params(natural_to_spring(result.values, params.spring),
                                                        params.thermal))


def toml_snippet(result: FitResult) -> str:
    """The fitted values as a --config file section."""
    if result.model == "paper":
        return ('[spring]\nforce_law = "paper"\npaper_coefficients = ['
                + ", ".join(f"{v:.6g}" for v in result.values) + "]  # fit-sma\n")
    g_m, g_a, set_mm, a_s, a_f, m_s, m_f = result.values
    return ("[spring]  # fit-sma\n"
            f"shear_modulus_martensite_pa = {g_m * 1e9:.6g}\nshear_modulus_austenite_pa = {g_a * 1e9:.6g}\n"
            f"martensite_set_m = {set_mm * 1e-3:.6g}\naustenite_start_c = {a_s:.4g}\naustenite_finish_c = {a_f:.4g}\n"
            f"martensite_start_c = {m_s:.4g}\nmartensite_finish_c = {m_f:.4g}\n")


def plot_fit(data: BenchData, predicted: np.ndarray, mask: np.ndarray, result: FitResult, path: Path) -> None:
    """Measured (dots) and fitted (lines) strain against temperature and against time."""
    fig, (ax1, ax2) = outputs.subplots(1, 2, figsize=(11, 4.2))
    for k, idx in enumerate(data.runs()):
        color = f"C{k % 10}"
        label = f"run {k + 1}: {data.load_n[idx[0]] / STANDARD_GRAVITY_M_S2 * 1e3:.0f} g"
        used = idx[mask[idx]]
        ax1.plot(data.temp_k[used] - ZERO_C_IN_K, data.strain_pct[used], ".", ms=2, color=color, label=label)
        ax1.plot(data.temp_k[used] - ZERO_C_IN_K, predicted[used], "-", lw=0.8, color=color)
        ax2.plot(data.t_s[idx], data.strain_pct[idx], ".", ms=2, color=color)
        ax2.plot(data.t_s[idx], predicted[idx], "-", lw=0.8, color=color)
    ax1.set_xlabel("temperature (C)")
    ax1.set_ylabel("contraction strain (%)")
    ax1.set_title(f"fit-sma --model {result.model}: dots measured, lines fitted")
    ax1.legend(fontsize=7, markerscale=4)
    ax2.set_xlabel("time in run (s)")
    ax2.set_ylabel("contraction strain (%)")
    ax2.set_title(f"RMS residual {result.rms_residual:.3g} {result.residual_unit}")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    outputs.save_figure(fig, path)


def run_fit(args: argparse.Namespace) -> int:
    if args.model == "paper":
        refuse(args, ("--kinetics",), "with --model paper (eq. 7 has no phase kinetics)")
    data = read_bench_csv(args.data)
    params = params_from_args(args)
    mask = data.branch_mask(args.branch)
    progress = progress_bar(f"fit-sma --model {args.model}", args.quiet)
    if args.model == "paper":
        result = fit_paper(data, SmaModel.from_params(params.spring, params.thermal), mask)
        progress(1, 1)
    else:
        result = fit_spring(data, params, mask, progress)
    predicted = fitted_prediction(result, data, params)
    out = args.out
    record, figure = FIT_SMA_FILES
    outputs.write_json(out / record, {**result.as_dict(), "data": str(args.data), "branch": args.branch,
                                          "config_toml": toml_snippet(result)})
    plot_fit(data, predicted, mask, result, out / figure)
    print(f"fit-sma --model {result.model} ({args.branch}, {result.samples} samples, {int(data.run.max()) + 1} runs)")
    for n, u, v, c in zip(result.names, result.units, result.values, result.ci95):
        print(f"  {n:<26} {v:12.5g} +- {c:<10.3g} {u}")
    print(f"  RMS residual {result.rms_residual:.4g} {result.residual_unit}")
    print_written(out, FIT_SMA_FILES)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "fit-sma", "fit eq. 7 or the spring law to bench data (t_s, temp_c, strain_pct, load_n)",
                    [sma_options(omit=("--force-law", "--assembly")), output_options("out/fit")], FIT_SMA_FILES)
    p.add_argument("data", type=Path, metavar="DATA.csv",
                   help="bench data, e.g. inchworm_mj/data/bench_synthetic_spring.csv (synthetic)")
    p.add_argument("--model", choices=MODELS, default="paper", help="paper: eq. 7 coefficients; spring: spring law")
    p.add_argument("--branch", choices=BRANCHES, default="all", help="fit heating or cooling samples only")
    p.add_argument("--config", type=Path, help="TOML file overriding any parameter (wire size, kinetics, ...)")
    p.set_defaults(func=run_fit)
