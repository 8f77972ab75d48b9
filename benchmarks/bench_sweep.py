"""Speed of the parallel sweep against separate runs, through the command line as a user runs them.

Prints the wall time of nine separate ``inchworm-mj simulate --cycles 1`` runs one after another (one
core), of a 3 x 3 ``sweep-friction --cycles 1`` on 2 and on 1 local workers (cluster start-up, imports
and the plugin library's loading included), the speed-up, and evaluations/s on 1 and 2 workers. ``--big`` also
times the 9 x 9 sweep of 2 cycles. Usage: python benchmarks/bench_sweep.py [--big]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CLI = [sys.executable, "-m", "inchworm_mj.cli"]


def timed(args: list[str]) -> float:
    """Wall time (s) of one CLI command (it must succeed)."""
    start = time.perf_counter()
    subprocess.run(CLI + args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def sweep(out: Path, size: int, cycles: int, workers: int) -> float:
    return timed(["sweep-friction", "--forward", f"0.4:0.8:{size}", "--backward", f"0.8:1.6:{size}",
                  "--cycles", str(cycles), "--workers", str(workers), "--quiet", "--out", str(out)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--big", action="store_true", help="also the 9 x 9 sweep of 2 cycles")
    args = parser.parse_args()
    print(f"load average at start: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        separate = sum(timed(["simulate", "--cycles", "1", "--quiet", "--out", str(out / f"run{i}")])
                       for i in range(9))
        print(f"nine separate simulate runs of one cycle: {separate:.1f} s", flush=True)
        two = sweep(out / "s2", 3, 1, 2)
        print(f"3 x 3 sweep of one cycle, 2 workers: {two:.1f} s -> {separate / two:.2f}x faster than nine runs "
              f"(target >= 1.7x); {9 / two:.3f} evaluations/s", flush=True)
        one = sweep(out / "s1", 3, 1, 1)
        print(f"3 x 3 sweep of one cycle, 1 worker: {one:.1f} s; {9 / one:.3f} evaluations/s "
              f"(2 workers: x{one / two:.2f})", flush=True)
        if args.big:
            big = sweep(out / "big", 9, 2, 2)
            print(f"9 x 9 sweep of 2 cycles, 2 workers: {big:.1f} s (target < 120 s); {81 / big:.3f} evaluations/s")
    print(f"load average at end: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
