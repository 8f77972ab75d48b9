"""The engine plugins ("inchworm.sole", "inchworm.sma") as plain MuJoCo sees them: their state is the data's
(``mjData.plugin_state``, saved and restored with ``mj_getState``/``mj_setState``), each ``MjData`` has its own
instances (threads), ``mj_forward`` only reads the state (compute writes scratch, ``advance`` at the end of
``mj_step`` commits it), the exported scene crawls in a host that has only mujoco and numpy, a bad config attribute
is MuJoCo's model error naming it, and the package's rest-skipping on top of the plugin state stays exact."""

from __future__ import annotations

import dataclasses
import json
import math
import re
import subprocess
import sys
import textwrap
import threading

import mujoco
import numpy as np
import pytest

from inchworm_mj.core.build import build_spec
from inchworm_mj.core.config import load_params
from inchworm_mj.core.plugin import load_plugins
from inchworm_mj.core.sim import simulate
from inchworm_mj.export import scene_xml

load_plugins()

SHORT = {"run": {"period_s": 20.0, "cycles": 1}}  # a 20 s square wave: heater on 1-6 s, so 20 s covers a stroke
INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION


@pytest.fixture(scope="module")
def short_params():
    return load_params(overrides=SHORT)


@pytest.fixture(scope="module")
def scene(short_params) -> mujoco.MjModel:
    """The exported scene (heater on the plugin's own square wave), read back from its XML as any host reads it."""
    return mujoco.MjModel.from_xml_string(scene_xml(short_params))


def steps(m: mujoco.MjModel, t_s: float) -> int:
    return int(round(t_s / m.opt.timestep))


def assert_same(a: mujoco.MjData, b: mujoco.MjData) -> None:
    """qpos, qvel and the plugins' state equal bit for bit."""
    assert a.time == b.time
    assert np.array_equal(a.qpos, b.qpos), f"qpos differs by {np.abs(a.qpos - b.qpos).max():.3g}"
    assert np.array_equal(a.qvel, b.qvel), f"qvel differs by {np.abs(a.qvel - b.qvel).max():.3g}"
    assert np.array_equal(a.plugin_state, b.plugin_state), \
        f"plugin_state differs by {np.nanmax(np.abs(a.plugin_state - b.plugin_state)):.3g}"


def square_wave(p, t_s: float) -> float:
    """The heater current (A) of the run's square wave at model time ``t_s``, as the SMA plugin computes it."""
    t = t_s - p.run.settle_s
    return p.run.current_a if t >= 0.0 and math.fmod(t, p.run.period_s) < p.run.duty * p.run.period_s else 0.0


# -- 1. state round trip ---------------------------------------------------------------------------------------------
def test_integration_state_holds_the_plugin_state(scene) -> None:
    """mjSTATE_INTEGRATION includes mjSTATE_PLUGIN, and that is the whole of mjData.plugin_state (both soles' elements
    and the spring's SMA state): nothing a step needs lives outside the saved state."""
    assert int(INTEGRATION) & int(mujoco.mjtState.mjSTATE_PLUGIN)
    assert scene.nplugin == 3 and scene.npluginstate > 0
    assert mujoco.mj_stateSize(scene, mujoco.mjtState.mjSTATE_PLUGIN) == scene.npluginstate


@pytest.mark.parametrize("cut_s", [3.0, 10.0])  # heater on (mid-stroke), heater off (cooling)
def test_state_round_trip_resumes_bit_for_bit(scene, cut_s) -> None:
    """A run saved at ``cut_s`` (mj_getState, mjSTATE_INTEGRATION), restored into a fresh MjData (mj_setState) and
    finished to 20 s equals both the saved run finished and an unbroken run, bit for bit: the restored plugins need
    no hidden state (their scratch is rebuilt by the next step's compute)."""
    m = scene
    unbroken = mujoco.MjData(m)
    mujoco.mj_step(m, unbroken, steps(m, 20.0))
    first = mujoco.MjData(m)
    mujoco.mj_step(m, first, steps(m, cut_s))
    state = np.empty(mujoco.mj_stateSize(m, INTEGRATION))
    mujoco.mj_getState(m, first, state, INTEGRATION)
    restored = mujoco.MjData(m)
    mujoco.mj_setState(m, restored, state, INTEGRATION)
    assert np.array_equal(restored.plugin_state, first.plugin_state)
    for d in (first, restored):
        mujoco.mj_step(m, d, steps(m, 20.0) - steps(m, cut_s))
    assert_same(restored, unbroken)
    assert_same(first, unbroken)
    assert unbroken.plugin_state[0] > 310.0  # the wire was heated: the run went through a stroke


# -- 2. threads ------------------------------------------------------------------------------------------------------
def run_threads(jobs) -> None:
    """Each ``(model, data, nstep)`` of ``jobs`` stepped at once, one thread each, started together."""
    barrier = threading.Barrier(len(jobs))

    def work(m, d, n):
        barrier.wait()
        mujoco.mj_step(m, d, n)

    threads = [threading.Thread(target=work, args=job) for job in jobs]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


def test_mj_step_releases_the_gil(scene) -> None:
    """While one thread is inside mj_step(m, d, n), this thread runs and sees the data's time strictly between the
    start and the end: the bindings release the GIL, so threads step robots in parallel."""
    m, d = scene, mujoco.MjData(scene)
    n = steps(m, 20.0)
    thread = threading.Thread(target=mujoco.mj_step, args=(m, d, n))
    seen = set()
    thread.start()
    while thread.is_alive():
        seen.add(d.time)
    thread.join()
    end = d.time
    assert len({t for t in seen if 0.0 < t < end}) > 10


def test_two_threads_on_one_model_equal_sequential_runs(scene) -> None:
    """Two MjData of one model stepped at once in two threads equal the same runs one after the other, bit for bit:
    each MjData has its own plugin instances (plugin_data) and state; the model is only read."""
    m, n = scene, steps(scene, 20.0)
    sequential = [mujoco.MjData(m) for _ in range(2)]
    for d in sequential:
        mujoco.mj_step(m, d, n)
    threaded = [mujoco.MjData(m) for _ in range(2)]
    run_threads([(m, d, n) for d in threaded])
    for a, b in zip(threaded, sequential):
        assert_same(a, b)


def test_threads_with_different_drives_do_not_share_state(scene, short_params) -> None:
    """Three robots at once in three threads: the exported scene on its square wave, and two MjData of the
    ctrl-driven model with different heater currents (4 A, 1.5 A). Each equals its own sequential run bit for bit,
    and the two ctrl robots differ: no instance reads another's current, scratch or state."""
    ctrl_model = build_spec(short_params).compile()
    heater = mujoco.mj_name2id(ctrl_model, mujoco.mjtObj.mjOBJ_ACTUATOR, "heater")
    n = steps(scene, 20.0)

    def robots():
        hot, warm = mujoco.MjData(ctrl_model), mujoco.MjData(ctrl_model)
        hot.ctrl[heater], warm.ctrl[heater] = 4.0, 1.5
        return [(scene, mujoco.MjData(scene), n), (ctrl_model, hot, n), (ctrl_model, warm, n)]

    sequential = robots()
    for m, d, k in sequential:
        mujoco.mj_step(m, d, k)
    threaded = robots()
    run_threads(threaded)
    for (_, a, _), (_, b, _) in zip(threaded, sequential):
        assert_same(a, b)
    hot, warm = threaded[1][1], threaded[2][1]
    assert hot.plugin_state[0] > warm.plugin_state[0] + 20.0  # wire temperature (K): the 4 A robot is hotter
    assert not np.array_equal(hot.qpos, warm.qpos)


def test_ctrl_square_wave_equals_the_drive_in_the_model(short_params) -> None:
    """The ctrl-driven model with the run's square wave set as ctrl before every step equals the model whose SMA
    plugin runs the square wave itself (drive_in_model), bit for bit: the same law behind two drives (what the
    batch benchmark's open-loop rollouts rely on)."""
    p = short_params
    driven, ctrl_model = build_spec(p, drive_in_model=True).compile(), build_spec(p).compile()
    heater = mujoco.mj_name2id(ctrl_model, mujoco.mjtObj.mjOBJ_ACTUATOR, "heater")
    n = steps(driven, 10.0)
    a, b = mujoco.MjData(driven), mujoco.MjData(ctrl_model)
    mujoco.mj_step(driven, a, n)
    for _ in range(n):
        b.ctrl[heater] = square_wave(p, b.time)
        mujoco.mj_step(ctrl_model, b)
    assert_same(a, b)


def test_mujoco_batch_runs_each_robot_on_its_own_model(short_params) -> None:
    """MuJoCo 4's ``mujoco.batch`` with a model per simulation (``set_models``: one layout, other parameters, here the
    heater's current in the plugin's config) on 2 threads, its data shared among the simulations a thread runs:
    each robot equals its own plain run bit for bit (the plugins read their config again when their data is stepped
    on another model than the one it was made for)."""
    from mujoco import batch

    currents = (4.0, 2.0, 3.0)
    models = [build_spec(dataclasses.replace(short_params, run=dataclasses.replace(short_params.run, current_a=c)),
                         drive_in_model=True).compile() for c in currents]
    n = steps(models[0], 10.0)
    sims = batch.Batch(models[0], nsim=len(models), nthread=2)
    sims.set_models(models)
    qpos, plugin_state = sims.bind("qpos"), sims.bind("plugin_state")
    sims.step(nstep=n)
    for i, m in enumerate(models):
        alone = mujoco.MjData(m)
        mujoco.mj_step(m, alone, n)
        assert np.array_equal(qpos[i], alone.qpos) and np.array_equal(plugin_state[i], alone.plugin_state)
    assert len({float(t) for t in plugin_state[:, 0]}) == len(currents)  # three wire temperatures


# -- 3. mj_forward ---------------------------------------------------------------------------------------------------
def test_mj_forward_does_not_advance_the_plugins(scene) -> None:
    """mj_forward runs the plugins' compute (forces from the state) but not their advance: any number of calls leave
    plugin_state unchanged, and a run with two mj_forward calls after every step equals one without, bit for bit."""
    m, n = scene, steps(scene, 10.0)
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, steps(m, 3.0))  # heater on, feet loaded and slipping
    before = d.plugin_state.copy()
    for _ in range(5):
        mujoco.mj_forward(m, d)
        assert np.array_equal(d.plugin_state, before, equal_nan=True)
    plain, probed = mujoco.MjData(m), mujoco.MjData(m)
    mujoco.mj_step(m, plain, n)
    for _ in range(n):
        mujoco.mj_step(m, probed)
        mujoco.mj_forward(m, probed)
        mujoco.mj_forward(m, probed)
    assert_same(probed, plain)


# -- 4. plain MuJoCo host --------------------------------------------------------------------------------------------
PLAIN_HOST = textwrap.dedent("""
    import sys
    import mujoco, numpy as np
    lib, xml, settle, duration = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
    mujoco.mj_loadPluginLibrary(lib)
    m = mujoco.MjModel.from_xml_path(xml)
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, int(round(settle / m.opt.timestep)))
    mujoco.mj_forward(m, d)
    root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "rear_foot")
    x0 = d.subtree_com[root, 0]
    mujoco.mj_step(m, d, int(round(duration / m.opt.timestep)))
    mujoco.mj_forward(m, d)
    assert "inchworm_mj" not in sys.modules, sorted(k for k in sys.modules if k.startswith("inchworm"))
    print((d.subtree_com[root, 0] - x0) * 1e3)
""")


@pytest.mark.xdist_group("paper_cycle")
def test_exported_scene_crawls_in_plain_mujoco_as_the_package_does(tmp_path, paper_cycle) -> None:
    """The exported scene stepped by a process that imports only mujoco and numpy (the plugin library loaded by
    path) crawls within 1 % of the package's simulate over the same cycle (settle, then 240 s): the model file and
    the library carry the whole robot and its drive. (The file's numbers are rounded by to_xml, and the package
    skips rest intervals, so the two are close, not equal.)"""
    p = load_params(overrides={"run": {"cycles": 1}})
    xml = tmp_path / "scene.xml"
    xml.write_text(scene_xml(p), encoding="utf-8")
    host = tmp_path / "host.py"
    host.write_text(PLAIN_HOST, encoding="utf-8")
    out = subprocess.run([sys.executable, "-I", str(host), str(load_plugins()), str(xml), str(p.run.settle_s),
                          str(p.run.cycles * p.run.period_s)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-3000:]
    plain_mm = float(out.stdout.split()[-1])
    package_mm = paper_cycle.summary()["displacement_mm"]
    assert package_mm > 5.0  # about 8.3 mm on the default sandpaper
    assert plain_mm == pytest.approx(package_mm, rel=0.01)


# -- 5. bad config attributes ----------------------------------------------------------------------------------------
BAD_CONFIG = [  # (attribute, value: None removes it), the first instance of the attribute (the sma, the rear sole)
    ("rows_x_m", None), ("rows_x_m", "abc"), ("rows_x_m", "2"), ("rows_x_m", ""),
    ("length_m", None), ("length_m", "abc"), ("length_m", "-0.001"), ("length_m", "0.001 0.002"),
    ("kinetic", None), ("kinetic", "abc"), ("kinetic", "0 0 0"), ("kinetic", "0.5 0.5"),
    ("k_n_m", "nan"), ("w", "0.1"), ("geom", "nowhere"), ("floor", "rear_foot"),
    ("heat_capacity_j_k", None), ("heat_capacity_j_k", "abc"), ("heat_capacity_j_k", "-1"),
    ("heat_capacity_j_k", "inf"), ("heat_capacity_j_k", "1e400"),
    ("kinetics", None), ("kinetics", "foo"), ("kinetics", "1"),
    ("damping_n_s_m", None), ("damping_n_s_m", "abc"), ("damping_n_s_m", "-0.5"),
    ("austenite_finish_k", "300"), ("drive_period_s", "0"), ("embedded", "inside"),
]

BAD_CONFIG_HOST = textwrap.dedent("""
    import json, sys
    import mujoco
    mujoco.mj_loadPluginLibrary(sys.argv[1])
    cases = json.load(open(sys.argv[2]))
    for xml in cases:
        print("START", flush=True)
        try:
            mujoco.MjModel.from_xml_string(xml)
            print(json.dumps({"error": None}), flush=True)
        except Exception as exc:
            print(json.dumps({"type": type(exc).__name__, "error": str(exc)}), flush=True)
    m = mujoco.MjModel.from_xml_string(open(sys.argv[3]).read())  # the good scene still loads and steps
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, 100)
    print("GOOD", d.time, flush=True)
""")


def with_config(xml: str, attribute: str, value: str | None) -> str:
    """``xml`` with the first ``<config key=attribute>`` set to ``value`` (None: removed)."""
    pattern = re.compile(r'\s*<config key="%s" value="[^"]*"/>' % re.escape(attribute))
    assert pattern.search(xml), attribute
    line = "" if value is None else f'\n<config key="{attribute}" value="{value}"/>'
    return pattern.sub(lambda _: line, xml, count=1)


@pytest.fixture(scope="module")
def bad_config_results(tmp_path_factory):
    """Each BAD_CONFIG case loaded by from_xml_string in one child process (a crash fails the tests, not pytest)."""
    folder = tmp_path_factory.mktemp("bad_config")
    xml = scene_xml(load_params())
    (folder / "good.xml").write_text(xml, encoding="utf-8")
    (folder / "cases.json").write_text(json.dumps([with_config(xml, a, v) for a, v in BAD_CONFIG]), encoding="utf-8")
    (folder / "host.py").write_text(BAD_CONFIG_HOST, encoding="utf-8")
    out = subprocess.run([sys.executable, "-I", str(folder / "host.py"), str(load_plugins()), str(folder / "cases.json"),
                          str(folder / "good.xml")], capture_output=True, text=True, timeout=120)
    lines = out.stdout.splitlines()
    results = [json.loads(line) for line in lines if line.startswith("{")]
    started = sum(line == "START" for line in lines)
    assert out.returncode == 0, (f"the loader died (status {out.returncode}) on case {started - 1}: "
                                 f"{BAD_CONFIG[started - 1] if started else None}; stderr: {out.stderr[-2000:]}")
    assert lines[-1].startswith("GOOD"), "the good scene no longer loads after the bad ones"
    return results


@pytest.mark.parametrize("case", range(len(BAD_CONFIG)),
                         ids=[f"{a}={'missing' if v is None else repr(v)}" for a, v in BAD_CONFIG])
def test_bad_config_attribute_is_a_model_error_naming_it(bad_config_results, case) -> None:
    """A missing, non-numeric or out-of-range config attribute of either plugin is MuJoCo's model error (ValueError
    from from_xml_string) whose message names the attribute, never a crash or a model that loads."""
    attribute, value = BAD_CONFIG[case]
    result = bad_config_results[case]
    assert result["error"] is not None, f"{attribute}={value!r} loaded"
    assert result["type"] == "ValueError"
    assert f"'{attribute}'" in result["error"], result["error"]
    assert "inchworm." in result["error"]  # and the plugin's name


# -- 6. rest-skipping ------------------------------------------------------------------------------------------------
@pytest.mark.xdist_group("paper_cycle")
def test_rest_skipping_stays_exact(paper_cycle) -> None:
    """The package skips physics steps while the robot is at rest (only the plugins' state advances); against a run
    that steps always (contact.rest_speed_m_s = 0) the crawl agrees within 0.5 % and the hottest wire within 0.1 K,
    while more than 30 % of the cycle was skipped (seen: 8.3214 vs 8.3215 mm, rested 42 %)."""
    always = simulate(load_params(overrides={"run": {"cycles": 1}, "contact": {"rest_speed_m_s": 0.0}}))
    skipping, stepped = paper_cycle.summary(), always.summary()
    assert stepped["rested_frac"] == 0.0
    assert skipping["rested_frac"] > 0.3
    assert skipping["displacement_mm"] == pytest.approx(stepped["displacement_mm"], rel=0.005)
    assert abs(skipping["max_sma_temp_c"] - stepped["max_sma_temp_c"]) < 0.1
