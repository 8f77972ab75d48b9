"""Robots per second for a batch of independent runs: MuJoCo's thread pools against threads and processes.

The batch is a 3 x 3 sweep (heater currents x duties) on the default surface, each robot one 240 s drive period
after the 1 s settle. Two ways on this machine's cores:

(a) ``mujoco.rollout`` (the C++ thread pool, ``--nthread`` threads) on the ctrl-driven model
    (``build_spec(params).compile()``): each robot's open-loop control is its square wave, one value per physics
    step; the plugins' state is the data's, so every step of every robot is plain MuJoCo. The run is rolled out in
    chunks of ``--chunk`` steps (the full state history of nine robots would be ~2 GB); each chunk starts from the
    last one's final state (mjSTATE_FULLPHYSICS, plugin state included; the constraint solver's warm start is not
    carried over). Rollout takes every physics step: no rest-skipping.
(b) ``mujoco.batch.Batch`` (MuJoCo 4's many simulations of one model on a thread pool, ``--nthread`` threads,
    persistent): each robot its own compiled model with the heater on its square wave in the plugin
    (``build_spec(params, drive_in_model=True)``, ``set_models``), stepped ``--chunk`` steps a call; every step, no
    rest-skipping.
(c) separate processes, each running the package's ``simulate`` (rest-skipping on): the project's Dask machinery
    (``inchworm_mj.parallel.task_runner``, as ``sweep-friction`` uses it; cluster start-up included) and a plain
    ``concurrent.futures.ProcessPoolExecutor`` (process start and imports included);
(d) threads of this process, each running ``simulate`` (rest-skipping on; MuJoCo and the rest's C release the GIL).

The crawls must agree within 1 %. Prints one line per robot (``--quiet``: only the summary), the wall time and
robots/s of each way, and which is faster.
Usage: python benchmarks/bench_batch.py [--nthread 2] [--workers 2] [--chunk 5000] [--quiet]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import mujoco
import numpy as np

CURRENTS_A = (3.5, 4.0, 4.5)
DUTIES = (0.2, 0.25, 0.3)
TOLERANCE = 0.01


def params_for(current_a: float, duty: float):
    from inchworm_mj.core.config import load_params

    return load_params(overrides={"run": {"current_a": current_a, "duty": duty, "cycles": 1}})


def simulate_one(current_a: float, duty: float) -> float:
    """The package's crawl (mm) of one cycle at this current and duty (a process's task)."""
    from inchworm_mj.core.sim import simulate

    return float(simulate(params_for(current_a, duty)).summary()["displacement_mm"])


def square_wave(times: np.ndarray, p) -> np.ndarray:
    """The heater current (A) at model times ``times``, as the SMA plugin's own square wave computes it."""
    t = times - p.run.settle_s
    on = (t >= 0.0) & (np.fmod(np.maximum(t, 0.0), p.run.period_s) < p.run.duty * p.run.period_s)
    return np.where(on, p.run.current_a, 0.0)


def rollout_batch(grid: list[tuple[float, float]], nthread: int, chunk: int) -> tuple[list[float], float]:
    """Crawls (mm) of the grid's robots by chunked ``mujoco.rollout`` on ``nthread`` threads, and the wall time (s)
    (model compilation included)."""
    from mujoco import rollout

    from inchworm_mj.core.build import build_spec
    from inchworm_mj.core.plugin import load_plugins

    load_plugins()
    start = time.perf_counter()
    params = [params_for(c, d) for c, d in grid]
    m = build_spec(params[0]).compile()  # the ctrl-driven model does not depend on the drive
    dt = m.opt.timestep
    settle = int(round(params[0].run.settle_s / dt))
    total = settle + int(round(params[0].run.cycles * params[0].run.period_s / dt))
    # the model time before each step, summed as MuJoCo sums it (time += timestep)
    times = np.concatenate([[0.0], np.cumsum(np.full(total - 1, dt))])
    controls = np.stack([square_wave(times, p) for p in params])[:, :, None]  # nbatch x nstep x nu

    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    data = [mujoco.MjData(m) for _ in range(max(1, nthread))]
    state = np.empty((len(grid), mujoco.mj_stateSize(m, spec)))
    mujoco.mj_getState(m, mujoco.MjData(m), state[0], spec)
    state[:] = state[0]
    probe = mujoco.MjData(m)
    root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "rear_foot")

    def com_x(row: np.ndarray) -> float:
        mujoco.mj_setState(m, probe, row, spec)
        mujoco.mj_forward(m, probe)
        return float(probe.subtree_com[root, 0])

    bounds = [0, settle] + list(range(settle + chunk, total, chunk)) + [total]
    buffers: dict[int, np.ndarray] = {}
    x0 = None
    with rollout.Rollout(nthread=nthread) as pool:
        for a, b in zip(bounds[:-1], bounds[1:]):
            out = buffers.setdefault(b - a, np.empty((len(grid), b - a, state.shape[1])))
            pool.rollout(m, data, state, controls[:, a:b], state=out)
            state = out[:, -1].copy()
            if b == settle:
                x0 = [com_x(row) for row in state]
    crawls = [(com_x(row) - x) * 1e3 for row, x in zip(state, x0)]
    return crawls, time.perf_counter() - start


def mujoco_batch(grid: list[tuple[float, float]], nthread: int, chunk: int) -> tuple[list[float], float]:
    """Crawls (mm) of the grid's robots through ``mujoco.batch.Batch`` on ``nthread`` threads, each robot its own
    model with its drive in the plugin, and the wall time (s) (model compilation included)."""
    from mujoco import batch

    from inchworm_mj.core.build import build_spec

    start = time.perf_counter()
    params = [params_for(c, d) for c, d in grid]
    models = [build_spec(p, drive_in_model=True).compile() for p in params]
    dt = models[0].opt.timestep
    settle = int(round(params[0].run.settle_s / dt))
    total = settle + int(round(params[0].run.cycles * params[0].run.period_s / dt))
    sims = batch.Batch(models[0], nsim=len(grid), nthread=nthread, persistent=True)
    sims.set_models(models)
    root = mujoco.mj_name2id(models[0], mujoco.mjtObj.mjOBJ_BODY, "rear_foot")
    com = sims.bind("subtree_com")
    sims.step(nstep=settle, stage=mujoco.mjtStage.mjSTAGE_POS)
    x0 = com[:, root, 0].copy()
    done = settle
    while done < total:
        n = min(chunk, total - done)
        sims.step(nstep=n, stage=mujoco.mjtStage.mjSTAGE_POS)
        done += n
    return [float(x) for x in (com[:, root, 0] - x0) * 1e3], time.perf_counter() - start


def thread_batch(grid: list[tuple[float, float]], workers: int) -> tuple[list[float], float]:
    """Crawls (mm) by ``simulate`` in a ThreadPoolExecutor of ``workers`` threads, and the wall time (s)."""
    start = time.perf_counter()
    with ThreadPoolExecutor(workers) as pool:
        crawls = list(pool.map(simulate_one, *zip(*grid)))
    return crawls, time.perf_counter() - start


def dask_batch(grid: list[tuple[float, float]], workers: int) -> tuple[list[float], float]:
    """Crawls (mm) by ``simulate`` on the project's Dask runner of ``workers`` processes, and the wall time (s)."""
    from inchworm_mj.parallel import task_runner

    start = time.perf_counter()
    with task_runner(workers=workers) as run:
        crawls = run([(simulate_one, (c, d)) for c, d in grid])
    return crawls, time.perf_counter() - start


def pool_batch(grid: list[tuple[float, float]], workers: int) -> tuple[list[float], float]:
    """Crawls (mm) by ``simulate`` in a ProcessPoolExecutor of ``workers`` processes, and the wall time (s)."""
    start = time.perf_counter()
    with ProcessPoolExecutor(workers) as pool:
        crawls = list(pool.map(simulate_one, *zip(*grid)))
    return crawls, time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nthread", type=int, default=os.cpu_count() or 1, help="rollout threads (default: cores)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes (default: cores)")
    parser.add_argument("--chunk", type=int, default=5000, help="physics steps per rollout call (default 5000)")
    parser.add_argument("--quiet", action="store_true", help="only the summary")
    args = parser.parse_args()
    grid = [(c, d) for c in CURRENTS_A for d in DUTIES]
    print(f"{len(grid)} robots, one 240 s cycle each; load average at start: {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores; mujoco {mujoco.__version__}", flush=True)
    ways = {f"rollout, {args.nthread} threads": rollout_batch(grid, args.nthread, args.chunk),
            f"mujoco.batch, {args.nthread} threads": mujoco_batch(grid, args.nthread, args.chunk),
            f"dask, {args.workers} processes": dask_batch(grid, args.workers),
            f"process pool, {args.workers} processes": pool_batch(grid, args.workers),
            f"simulate in {args.workers} threads": thread_batch(grid, args.workers)}
    names = list(ways)
    reference = ways[names[0]][0]
    worst = 0.0
    if not args.quiet:
        print(f"{'current A':>9} {'duty':>5} " + " ".join(f"{n.split(',')[0] + ' mm':>16}" for n in names))
    for i, (c, d) in enumerate(grid):
        row = [ways[n][0][i] for n in names]
        worst = max(worst, *(abs(x - reference[i]) / max(abs(reference[i]), 1e-9) for x in row))
        if not args.quiet:
            print(f"{c:>9.2f} {d:>5.2f} " + " ".join(f"{x:>16.4f}" for x in row))
    print(f"{'way':<28} {'wall s':>7} {'robots/s':>9}")
    for n in names:
        print(f"{n:<28} {ways[n][1]:>7.2f} {len(grid) / ways[n][1]:>9.3f}")
    fastest = min(names, key=lambda n: ways[n][1])
    print(f"fastest: {fastest}; crawls agree within {worst * 100:.3f} % (tolerance {TOLERANCE * 100:g} %)")
    print(f"load average at end: {os.getloadavg()[0]:.1f}")
    return 0 if worst <= TOLERANCE else 1


if __name__ == "__main__":
    sys.exit(main())
