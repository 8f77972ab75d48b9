"""Wall time of ``inchworm-mj uncertainty`` on its defaults (2 local workers), through the command line as a user
runs it, against the target of 10 minutes on this 2-core machine; and how many samples fit in that time.

The machine is shared, so the wall time alone says little: the script also sums the processor time of the
samples' simulations (samples.csv's ``cpu_s``; contention raises it too, less than the wall time: two cores shared
with another run do less per second), and gives from it the wall time on two cores and the samples that fit in 10
minutes, with the run's fixed cost: the same command again on the
finished run (imports, reading the log, the analysis and the figures; nothing left to simulate) and a local Dask
cluster's start and stop. ``--samples N`` times a shorter run (its per-sample cost sizes the default just as well).
Usage: python benchmarks/bench_uncertainty.py [--samples N]
"""

from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CLI = [sys.executable, "-m", "inchworm_mj.cli"]
TARGET_S = 600.0
WORKERS = 2


def timed(argv: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(CLI + argv, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def cluster_s() -> float:
    """Start and stop of the local Dask cluster of the run's workers (s)."""
    from inchworm_mj.parallel import dask_client

    start = time.perf_counter()
    with dask_client(workers=WORKERS):
        pass
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, help="samples to run (default: the command's default)")
    args = parser.parse_args()
    print(f"load average at start: {' '.join(f'{v:.1f}' for v in os.getloadavg())} on {os.cpu_count()} cores",
          flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        argv = ["uncertainty", "--workers", str(WORKERS), "--quiet", "--out", tmp]
        argv += ["--samples", str(args.samples)] if args.samples else []
        wall = timed(argv)
        rows = list(csv.DictReader(open(Path(tmp) / "samples.csv")))
        fixed = timed(argv) + cluster_s()
    cpu = [float(r["cpu_s"]) for r in rows]
    per_sample = sum(cpu) / len(cpu)
    ideal = sum(cpu) / WORKERS + fixed
    fit = int((TARGET_S - fixed) * WORKERS / per_sample)
    print(f"uncertainty, {len(rows)} samples x 3 surfaces on {WORKERS} workers: {wall:.1f} s wall "
          f"(target < {TARGET_S:.0f} s{' for the default' if not args.samples else ''})")
    print(f"processor time of the simulations: {sum(cpu):.0f} s, {per_sample:.2f} s a sample (max {max(cpu):.2f} s), "
          f"{per_sample / 3:.2f} s a simulation")
    print(f"fixed cost {fixed:.1f} s; on {WORKERS} cores at this load: ~{ideal:.0f} s; samples that fit in "
          f"{TARGET_S / 60:.0f} minutes: ~{fit}")
    print(f"load average at end: {' '.join(f'{v:.1f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
