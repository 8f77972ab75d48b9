"""Speed of the simulator on the paper's gait (4 A, duty 0.25, 240 s, sandpaper), side by side.

Prints, in one run:
- the real-time factor of a full simulated cycle (sim s per wall s, recording at 10 Hz), best of
  ``--cycles`` runs, and the share of it spent at rest (drive intervals without physics steps);
- the same cycle in plain MuJoCo: ``mj_step`` on the model alone, the plugins running the paper's drive themselves
  (no rest-skipping, no Python between steps);
- the per-step cost of the robot through ``Simulation.step`` (the plugins every step, the drive and the rest check
  every ``contact.sma_step_s``; resting off, so every step is taken) against plain ``mj_step`` of the same model,
  measured alternately from the same mid-gait states, best of ``--repeats``;
- the same figures for a bare MuJoCo chain of the same size (8 bodies, a free joint and 4 hinges,
  two box feet on a plane with normal-only contacts, one tendon actuator; no plugin), resting: what the plugins
  cost is the robot's step against it;
- as a quoted reference, PyElastica 1.0 on the same work (measured on this machine by an earlier
  session, not re-run here): 105.8 s per 240 s cycle at dt 6e-5 (its own stability rule), 26.5 us per step.

Best-of-N timings, so that other load on the machine disturbs them least; the load average is
printed with them. Usage: python benchmarks/bench_sim.py [--cycles 3] [--repeats 7]
"""

from __future__ import annotations

import argparse
import os
import time

import mujoco

from inchworm_mj.core.config import load_params
from inchworm_mj.core.sim import Simulation, simulate
from inchworm_mj.export import scene_xml

PYELASTICA_CYCLE_S = 105.8  # [measured] PyElastica 1.0, one 240 s cycle on this machine (issue 13)
PYELASTICA_STEP_US = 26.5  # [measured] its cost per step at dt 6e-5 (issue 13)
CYCLE_S = 240.0

CHAIN_XML = """
<mujoco>
  <option timestep="0.002" integrator="implicitfast" solver="Newton" cone="elliptic"/>
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
    <body pos="0 0 0.0051">
      <freejoint/>
      <geom type="box" size="0.005 0.005 0.005" mass="0.0011" condim="1"/>
      <site name="a" pos="0.005 0 0.004"/>
      <body pos="0.005 0 0.005">
        <joint type="hinge" axis="0 1 0" stiffness="0.01" damping="1e-4"/>
        <geom type="capsule" fromto="0 0 0 0.01 0 0" size="0.0025" mass="0.0005" contype="0" conaffinity="0"/>
        <body pos="0.01 0 0"><geom type="box" size="0.0015 0.005 0.003" pos="0 0 0.004" mass="0.0002"
                                     contype="0" conaffinity="0"/></body>
        <body pos="0.01 0 0">
          <joint type="hinge" axis="0 1 0" stiffness="0.01" damping="1e-4"/>
          <geom type="capsule" fromto="0 0 0 0.01 0 0" size="0.0025" mass="0.0005" contype="0" conaffinity="0"/>
          <body pos="0.01 0 0">
            <joint type="hinge" axis="0 1 0" stiffness="0.01" damping="1e-4"/>
            <geom type="capsule" fromto="0 0 0 0.01 0 0" size="0.0025" mass="0.0005" contype="0" conaffinity="0"/>
            <body pos="0.01 0 0"><geom type="box" size="0.0015 0.005 0.003" pos="0 0 0.004" mass="0.0002"
                                         contype="0" conaffinity="0"/></body>
            <body pos="0.01 0 0">
              <joint type="hinge" axis="0 1 0" stiffness="0.01" damping="1e-4"/>
              <geom type="capsule" fromto="0 0 0 0.01 0 0" size="0.0025" mass="0.0005" contype="0"
                    conaffinity="0"/>
              <geom type="box" size="0.005 0.005 0.005" pos="0.015 0 -0.005" mass="0.0011" condim="1"/>
              <site name="b" pos="0.01 0 -0.001"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon><spatial name="t"><site site="a"/><site site="b"/></spatial></tendon>
  <actuator><general tendon="t" gainprm="0" biastype="affine" biasprm="0.5 -20 -0.01" forcerange="-1 0"
                     forcelimited="true"/></actuator>
</mujoco>
"""


def step_us(m: mujoco.MjModel, d: mujoco.MjData, steps: int) -> float:
    """Wall time per step (us) of ``steps`` steps from the current state."""
    start = time.perf_counter()
    mujoco.mj_step(m, d, steps)
    return (time.perf_counter() - start) / steps * 1e6


def robot_step_costs(params, t_s: float, steps: int, repeats: int) -> tuple[float, float]:
    """(through Simulation, plain mj_step) us per step of the robot from drive time ``t_s``, best of ``repeats``,
    alternating from the same state. ``Simulation.step``: the plugins every step, the drive and the rest check in
    Python every ``contact.sma_step_s``; plain: ``mj_step`` alone (the plugins, the heater current held)."""
    with Simulation(params) as sim:
        sim.advance_to(t_s)
        m, d = sim.model, sim.data
        state = mujoco.MjData(m)
        mujoco.mj_copyData(state, m, d)
        saved_steps = sim._steps
        full = bare = float("inf")
        for _ in range(repeats):
            start = time.perf_counter()
            sim.step(steps)
            full = min(full, (time.perf_counter() - start) / steps * 1e6)
            mujoco.mj_copyData(d, m, state)
            sim._steps = saved_steps
            bare = min(bare, step_us(m, d, steps))
            mujoco.mj_copyData(d, m, state)
    return full, bare


def chain_step_cost(steps: int, repeats: int) -> tuple[float, int, int]:
    """(us per step, nbody, nv) of the bare chain, resting on the plane, best of ``repeats``."""
    m = mujoco.MjModel.from_xml_string(CHAIN_XML)
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, 1000)  # settle onto the floor
    return min(step_us(m, d, steps) for _ in range(repeats)), m.nbody, m.nv


def plain_cycle_s(params, sleep_tolerance: float | None = None) -> tuple[float, float]:
    """(wall s, crawl mm) of settling and one cycle of the exported scene in plain MuJoCo: ``mj_step`` alone; with
    ``sleep_tolerance`` (m/s), MuJoCo's island sleeping on, the robot allowed to sleep (an actuated tree is not by
    default)."""
    spec = mujoco.MjSpec.from_string(scene_xml(params))
    if sleep_tolerance is not None:
        spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        spec.option.sleep_tolerance = sleep_tolerance
        spec.body("rear_foot").sleep = mujoco.mjtSleepPolicy.mjSLEEP_ALLOWED
    m = spec.compile()
    d = mujoco.MjData(m)
    root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "rear_foot")
    start = time.perf_counter()
    mujoco.mj_step(m, d, int(round(params.run.settle_s / m.opt.timestep)))
    mujoco.mj_forward(m, d)
    x0 = float(d.subtree_com[root, 0])
    mujoco.mj_step(m, d, int(round(CYCLE_S / m.opt.timestep)))
    mujoco.mj_forward(m, d)
    return time.perf_counter() - start, (float(d.subtree_com[root, 0]) - x0) * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=3, help="full cycles timed (best of)")
    parser.add_argument("--steps", type=int, default=2000, help="steps per step-cost repeat")
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    params = load_params(overrides={"run": {"cycles": 1}})
    stepping = load_params(overrides={"run": {"cycles": 1}, "contact": {"rest_speed_m_s": 0.0}})
    print(f"load average at start: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")

    walls = []
    for _ in range(args.cycles):
        result = simulate(params)
        walls.append(result.wall_s)
    best = min(walls)
    summary = result.summary()
    steps_per_cycle = CYCLE_S / result.params.contact.timestep_s
    step_ms = result.params.contact.timestep_s * 1e3
    print(f"full 240 s cycle: {best:.2f} s wall (best of {len(walls)}: "
          f"{', '.join(f'{w:.2f}' for w in walls)}) -> real-time factor {CYCLE_S / best:.0f} (target >= 120), "
          f"{best / steps_per_cycle * 1e6:.1f} us per {step_ms:g} ms of simulated time overall "
          f"({summary['displacement_mm_per_cycle']:.2f} mm/cycle); at rest (no physics steps) "
          f"{summary['rested_frac'] * 100:.0f} % of the cycle")

    plain, crawl = min(plain_cycle_s(params) for _ in range(args.cycles))
    print(f"the same cycle in plain MuJoCo (mj_step alone, the plugins driving): {plain:.2f} s wall -> real-time "
          f"factor {CYCLE_S / plain:.0f} ({crawl:.2f} mm/cycle); rest-skipping saves {1 - best / plain:.0%}")
    for tolerance in (1e-3, 1e-5):
        slept, slept_crawl = plain_cycle_s(params, tolerance)
        print(f"the same with MuJoCo's island sleeping (sleep_tolerance {tolerance:g}): {slept:.2f} s wall, "
              f"{slept_crawl:.2f} mm/cycle (a sleeping robot is not woken by its spring's rising force)")
    with Simulation(params) as sim:
        nbody, nv = sim.model.nbody, sim.model.nv
    for label, t in (("heating, transforming", 18.0), ("hot hold", 40.0), ("cooling", 150.0)):
        through, bare = robot_step_costs(stepping, t, args.steps, args.repeats)
        print(f"robot ({nbody} bodies, nv {nv}), {label} (t = {t:.0f} s): {through:.1f} us/step through Simulation, "
              f"{bare:.1f} us/step plain mj_step -> x{through / bare:.2f}")
    chain, cb, cv = chain_step_cost(args.steps, args.repeats)
    print(f"bare MuJoCo chain of the same size ({cb} bodies, nv {cv}, no plugin): {chain:.1f} us/step -> "
          f"a 240 s cycle at the robot's {step_ms:g} ms step in {chain * 1e-6 * steps_per_cycle:.2f} s (real-time factor "
          f"{CYCLE_S / (chain * 1e-6 * steps_per_cycle):.0f})")
    print(f"reference, quoted (not re-run): PyElastica 1.0, {PYELASTICA_CYCLE_S:.1f} s per 240 s cycle "
          f"(real-time factor {CYCLE_S / PYELASTICA_CYCLE_S:.1f}), {PYELASTICA_STEP_US:.1f} us/step at dt 6e-5; "
          f"this run is {PYELASTICA_CYCLE_S / best:.0f}x faster per cycle")
    print(f"load average at end: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
