"""Start-up cost of a command, against the time of importing what any such program needs.

Prints, best of ``--repeats`` fresh processes each: the wall time of ``python -c "import numpy, mujoco,
matplotlib"``; the start-up of ``inchworm-mj simulate --cycles 1 --period 20`` (the process's wall time minus the
run's own ``wall_s`` from its summary.json: imports, loading the plugin library, parsing, writing and plotting); their
ratio; and where the start-up goes, timed inside a fresh process phase by phase (the same work as the command,
in its order). Usage: python benchmarks/bench_startup.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SIMULATE = ["simulate", "--cycles", "1", "--period", "20", "--quiet"]


def wall(argv: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def phases(out: Path) -> dict[str, float]:
    """In this (fresh) process: the seconds of each part of ``simulate``'s start-up."""
    times, last = {}, time.perf_counter()

    def mark(name: str) -> None:
        nonlocal last
        now = time.perf_counter()
        times[name] = now - last
        last = now

    import matplotlib  # noqa: F401
    import mujoco  # noqa: F401
    import numpy  # noqa: F401
    mark("import numpy, mujoco, matplotlib")
    from inchworm_mj.core.plugin import load_plugins
    load_plugins()
    mark("the plugin library (mj_loadPluginLibrary)")
    from inchworm_mj import outputs
    from inchworm_mj.api import Run
    from inchworm_mj.cli import build_parser
    from inchworm_mj import runs
    from inchworm_mj.options import params_from_args
    from inchworm_mj.core.sim import simulate
    args = build_parser("simulate").parse_args([*SIMULATE, "--out", str(out)])
    params = params_from_args(args)
    mark("the package's other modules, parsing, parameters")
    result = simulate(params)
    mark("simulation (build, settle, run)")
    runs.write_run(out, Run(result))
    mark("trajectory.csv, summary.json")
    outputs.subplots()
    mark("import matplotlib's Figure")
    runs.plot_trajectory(result, out / "trajectory.png")
    mark("trajectory.png (draw, save)")
    times["of the simulation: the run's wall_s"] = result.summary()["wall_s"]
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--phases-into", type=Path, help=argparse.SUPPRESS)  # the child's mode
    args = parser.parse_args()
    if args.phases_into:
        print(json.dumps(phases(args.phases_into)))
        return
    print(f"load average at start: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores", flush=True)
    imports = min(wall([sys.executable, "-c", "import numpy, mujoco, matplotlib"]) for _ in range(args.repeats))
    startups, parts = [], []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        for _ in range(args.repeats + 1):  # the first also warms the file cache
            total = wall([sys.executable, "-m", "inchworm_mj.cli", *SIMULATE, "--out", str(out)])
            startups.append(total - json.loads((out / "summary.json").read_text())["wall_s"])
        for _ in range(args.repeats):
            child = subprocess.run([sys.executable, __file__, "--phases-into", str(out)], check=True,
                                   capture_output=True, text=True)
            parts.append(json.loads(child.stdout.splitlines()[-1]))
    startup = min(startups[1:])
    print(f"import numpy, mujoco, matplotlib: {imports:.2f} s")
    print(f"simulate --cycles 1 --period 20, start-up (process wall time minus the run's wall_s): {startup:.2f} s "
          f"= {startup / imports:.2f} x the imports (best of {args.repeats})")
    print(f"where it goes, in one process (best of {args.repeats} each; the interpreter's own start is not in it):")
    for name in parts[0]:
        print(f"  {min(p[name] for p in parts):6.2f} s  {name}")
    print(f"load average at end: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
