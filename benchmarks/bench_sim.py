"""Speed of the simulator on the paper's gait (4 A, duty 0.25, 240 s, sandpaper).

Prints: the real-time factor of a full simulated cycle (sim s per wall s, recording at 10 Hz);
the step rate of the same model with the Python per-step hook removed (the bare MuJoCo
ceiling: SMA state, spring law and feet frozen); the step rate with the callbacks; and their ratio. The two step
rates are measured alternately from the same mid-gait state, best of several repeats, so that
other load on the machine disturbs them least. Usage: python benchmarks/bench_sim.py
"""

from __future__ import annotations

import argparse
import time

import mujoco

from inchworm_mj import hooks
from inchworm_mj.params import load_params
from inchworm_mj.sim import Simulation, simulate


def timed_steps(m: mujoco.MjModel, d: mujoco.MjData, steps: int) -> float:
    start = time.perf_counter()
    mujoco.mj_step(m, d, steps)
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="steps per step-rate repeat")
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    params = load_params(overrides={"run": {"cycles": 1}})

    result = simulate(params)
    s = result.summary()
    print(f"full cycle: {s['wall_s']:.2f} s wall for {params.run.period_s:.0f} s simulated "
          f"-> real-time factor {s['realtime_factor']:.0f} (target >= 120)")

    for label, t in (("heating", 20.0), ("cooling", 150.0)):
        with Simulation(params) as sim:
            sim.advance_to(t)
            m, d = sim.model, sim.data
            bare = with_cb = 0.0
            for _ in range(args.repeats):
                mujoco.set_mjcb_control(hooks._control)
                with_cb = max(with_cb, timed_steps(m, d, args.steps))
                mujoco.set_mjcb_control(None)
                bare = max(bare, timed_steps(m, d, args.steps))
        print(f"{label} (t = {t:.0f} s): bare MuJoCo {bare:,.0f} steps/s ({1e6 / bare:.1f} us/step), "
              f"with callbacks {with_cb:,.0f} steps/s ({1e6 / with_cb:.1f} us/step), "
              f"cost ratio {bare / with_cb:.2f} (target <= 1.5)")


if __name__ == "__main__":
    main()
