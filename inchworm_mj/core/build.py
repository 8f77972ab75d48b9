"""Parameters -> MuJoCo model: loads the MJCF template in ``models/`` and fills it in with MjSpec.

The silicone body is a Hencky bar-chain: ``body.hinges`` elastic hinges at the midpoints of
equal cells of the free span between the feet, each with the stiffness of its cell
(1/k = integral of dx / EI over the cell, so the stiffness-reducing blocks enter through EI)
and Kelvin-Voigt damping. A chain of n hinges reproduces the cantilever tip compliance
L^3 / 3EI to a factor 1 - 1/(4 n^2). See docs/body_model.md for why not the flexcomp rod.

What the body carries stands where its geometry puts it, whatever the cells: the feet at its ends, the
spring's connectors on the feet (rigid), each block cut at the cells' edges into parts that bend with the cell
under them. So any number of hinges builds, and the chain can be refined without moving anything.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from inchworm_mj.core.actuator import sma_config
from inchworm_mj.core.assets import model_file
from inchworm_mj.core.contact import sole_config
from inchworm_mj.core.errors import ConfigError
from inchworm_mj.core.friction import SoleLaw
from inchworm_mj.core.plugin import load_plugins
from inchworm_mj.core.params import Params
from inchworm_mj.core.sma.model import SmaModel
from inchworm_mj.core.sma.spring import geometry

SLIVER_M = 1e-9  # a block's part over a piece shorter than this (a block edge on a cell edge) is left out


@dataclass(frozen=True)
class BodyLayout:
    """Where the chain's pieces sit along the robot (m, from the rear end of the body)."""

    hinge_x: tuple[float, ...]
    hinge_stiffness_nm_rad: tuple[float, ...]
    span_m: float
    neutral_z_m: float


def strip_rigidity(p: Params) -> float:
    """E I of the plain strip (N m^2)."""
    b = p.body
    return b.young_pa * b.width_m * b.thickness_m**3 / 12.0


def block_rigidity(p: Params) -> float:
    """E I of the strip with a block standing on it (composite rectangle section, N m^2)."""
    b = p.body
    a1, z1 = b.width_m * b.thickness_m, b.thickness_m / 2
    a2, z2 = b.block_width_m * b.block_height_m, b.thickness_m + b.block_height_m / 2
    zc = (a1 * z1 + a2 * z2) / (a1 + a2)
    i = (b.width_m * b.thickness_m**3 / 12 + a1 * (z1 - zc) ** 2
         + b.block_width_m * b.block_height_m**3 / 12 + a2 * (z2 - zc) ** 2)
    return b.young_pa * i


def block_centres(p: Params) -> list[float]:
    """x of each block centre (m): evenly spaced in the free span."""
    a, span = p.feet.size_m, p.body.length_m - 2 * p.feet.size_m
    n = p.body.block_count
    return [a + span * (i + 1) / (n + 1) for i in range(n)]


def layout(p: Params) -> BodyLayout:
    """Hinge positions and stiffnesses of the bar-chain."""
    a = p.feet.size_m
    span = p.body.length_m - 2 * a
    if span <= 0:
        raise ConfigError("body.length_m: must exceed twice feet.size_m")
    n = p.body.hinges
    cell = span / n
    pitch = span / (p.body.block_count + 1)
    if p.body.block_count and p.body.block_length_m > pitch:
        most = int(span / p.body.block_length_m) - 1
        raise ConfigError(f"body.block_count: got {p.body.block_count}; allowed: 0 to {most} "
                          f"(more {p.body.block_length_m * 1e3:g} mm blocks would overlap in the span)")
    ei, ei_block = strip_rigidity(p), block_rigidity(p)
    blocks = [(c - p.body.block_length_m / 2, c + p.body.block_length_m / 2) for c in block_centres(p)]
    xs, ks = [], []
    for j in range(n):
        lo, hi = a + j * cell, a + (j + 1) * cell
        covered = sum(max(0.0, min(hi, b1) - max(lo, b0)) for b0, b1 in blocks)
        compliance = (cell - covered) / ei + covered / ei_block
        xs.append(a + (j + 0.5) * cell)
        ks.append(1.0 / compliance)
    return BodyLayout(tuple(xs), tuple(ks), span, a + p.body.thickness_m / 2)


def _template() -> mujoco.MjSpec:
    """The MJCF template (``models/template/``: scene.xml including inchworm.xml), read as package data (it names the
    project's plugins, so their library is loaded first)."""
    load_plugins()
    return mujoco.MjSpec.from_string(model_file("template/scene.xml").read_text(encoding="utf-8"),
                                     include={"inchworm.xml": model_file("template/inchworm.xml").read_bytes()})


def _box(body: mujoco.MjsBody, x0: float, x1: float, z0: float, z1: float, width: float, origin: np.ndarray,
         density: float, name: str, cls: mujoco.MjsDefault) -> None:
    body.add_geom(
        name=name, type=mujoco.mjtGeom.mjGEOM_BOX, default=cls,
        pos=[(x0 + x1) / 2 - origin[0], 0.0, (z0 + z1) / 2 - origin[2]],
        size=[(x1 - x0) / 2, width / 2, (z1 - z0) / 2], density=density,
    )


def _setup_rear_foot(spec: mujoco.MjSpec, p: Params) -> tuple[mujoco.MjsBody, np.ndarray]:
    """Size the template's root foot and its sole site; returns the body and its origin (m)."""
    a, c = p.feet.size_m, p.contact
    spec.option.timestep = c.timestep_s
    spec.geom("floor").solref = [c.contact_timeconst_s, 1.0]
    spec.material("surface").rgba = [*p.surface.rgb, 1.0]
    spec.texture("surface").rgb1 = list(p.surface.rgb)
    spec.texture("surface").rgb2 = [0.92 * v for v in p.surface.rgb]
    rear = spec.body("rear_foot")
    rear_origin = np.array([a / 2, 0.0, a / 2])
    rear.pos = rear_origin.tolist()
    rg = spec.geom("rear_foot")
    rg.size = [a / 2, a / 2, a / 2]
    rg.density = p.feet.density_kg_m3
    rg.solref = [c.contact_timeconst_s, 1.0]
    spec.site("rear_sole").pos = [0, 0, -a / 2]
    spec.site("rear_sole").size = [0.55 * a, 0.55 * a, 0.1 * a]
    return rear, rear_origin


def build_block_spec(p: Params, foot: str = "rear") -> mujoco.MjSpec:
    """A lone foot block on the surface (the virtual tribometer): the robot's rear foot alone, with the sole and the
    surface's coefficients of the robot's foot ``foot``.

    It keeps the foot's geometry, contact and sole; the spring, body and front foot are removed.
    """
    spec = _template()
    _setup_rear_foot(spec, p)
    spec.delete(spec.actuator("heater"))
    spec.delete(spec.tendon("sma_spring"))
    spec.delete(spec.site("rear_anchor"))
    _add_sole(spec, p, "rear", foot)
    return spec


def _add_sole(spec: mujoco.MjSpec, p: Params, name: str, coefficients_of: str) -> None:
    """The foot ``name``'s bristled sole, with the surface's coefficients of the foot ``coefficients_of``: an
    "inchworm.sole" plugin instance (``{name}_bristles``) on its body."""
    spec.activate_plugin("inchworm.sole")
    plugin = spec.add_plugin(name=f"{name}_bristles", plugin_name="inchworm.sole", active=True)
    plugin.config = sole_config(SoleLaw.from_params(p), p.surface.foot(coefficients_of), name)
    spec.body(f"{name}_foot").plugin = plugin


def build_spec(p: Params, drive_in_model: bool = False, plugins: bool = True) -> mujoco.MjSpec:
    """The parameterised MjSpec of scene + robot (not yet compiled). The heater's current is its ``ctrl``; with
    ``drive_in_model`` the SMA plugin switches it itself, the drive's square wave from ``run.settle_s`` on (a
    model that crawls in any MuJoCo host: ``export-model``). Without ``plugins`` the robot has no engine plugins:
    the heater is a plain actuator without force (:func:`build_display_model`)."""
    spec = _template()
    lay = layout(p)
    a, t, L, w = p.feet.size_m, p.body.thickness_m, p.body.length_m, p.body.width_m
    z_bot, z_top = a, a + t
    c = p.contact

    silicone = spec.find_default("silicone")
    block_cls = spec.find_default("block")
    foot_cls = spec.find_default("foot")
    hinge_cls = spec.find_default("flex_hinge")

    rear, rear_origin = _setup_rear_foot(spec, p)

    # strip pieces: rigid over the rear foot up to hinge 1, then one cell per hinge
    edges = [0.0, *lay.hinge_x, L]
    _box(rear, edges[0], edges[1], z_bot, z_top, w, rear_origin, p.body.density_kg_m3, "strip_0", silicone)
    parent, origin = rear, rear_origin
    for j, (x, k) in enumerate(zip(lay.hinge_x, lay.hinge_stiffness_nm_rad), start=1):
        seg_origin = np.array([x, 0.0, lay.neutral_z_m])
        seg = parent.add_body(name=f"segment_{j}", pos=(seg_origin - origin).tolist())
        seg.add_joint(name=f"hinge_{j}", default=hinge_cls, stiffness=[k, 0, 0],
                      damping=k * p.body.viscous_time_s)
        _box(seg, edges[j], edges[j + 1], z_bot, z_top, w, seg_origin, p.body.density_kg_m3, f"strip_{j}", silicone)
        parent, origin = seg, seg_origin

    # front foot: welded to the last cell (no joint)
    front_origin = np.array([L - a / 2, 0.0, a / 2])
    front = parent.add_body(name="front_foot", pos=(front_origin - origin).tolist())
    front.add_geom(name="front_foot", type=mujoco.mjtGeom.mjGEOM_BOX, default=foot_cls, size=[a / 2] * 3,
                   density=p.feet.density_kg_m3, solref=[c.contact_timeconst_s, 1.0])
    front.add_site(name="front_sole", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[0, 0, -a / 2],
                   size=[0.55 * a, 0.55 * a, 0.1 * a], rgba=[0, 0, 0, 0])

    # stiffness-reducing blocks on the top face: each piece of the chain carries the part of a block over it, so
    # the blocks' mass sits where they stand whatever the chain's cells
    pieces = [(rear, rear_origin)] + [(spec.body(f"segment_{j}"), np.array([x, 0, lay.neutral_z_m]))
                                      for j, x in enumerate(lay.hinge_x, start=1)]
    for i, xc in enumerate(block_centres(p)):
        b0, b1 = xc - p.body.block_length_m / 2, xc + p.body.block_length_m / 2
        for j, (body, org) in enumerate(pieces):
            lo, hi = max(b0, edges[j]), min(b1, edges[j + 1])
            if hi - lo > SLIVER_M:
                _box(body, lo, hi, z_top, z_top + p.body.block_height_m, p.body.block_width_m, org,
                     p.body.density_kg_m3, f"block_{i}_{j}", block_cls)

    # spring connectors: symmetric about the middle, installed_length apart, part of the feet (rigid), so they
    # stand where the paper puts them whatever the chain's cells
    s = p.spring
    if not s.austenite_length_m < s.installed_length_m <= L:
        raise ConfigError(
            f"spring.installed_length_m: got {s.installed_length_m!r}; allowed: above spring.austenite_length_m "
            f"({s.austenite_length_m:g}) up to body.length_m ({L:g}) m (connectors on the feet; a close-wound "
            f"spring cannot be installed shorter than its solid length)")
    half = s.installed_length_m / 2
    x_rear, x_front = L / 2 - half, L / 2 + half
    spring_mass = geometry(s).mass_kg
    for body, org, x, name in ((rear, rear_origin, x_rear, "rear_anchor"), (front, front_origin, x_front, None)):
        pos = [x - org[0], 0.0, s.attach_height_m - org[2]]
        site = spec.site("rear_anchor") if name else body.add_site(name="front_anchor", size=[0.0008])
        site.pos = pos
        # half the spring's weight hangs on each connector
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.0006], pos=pos, mass=spring_mass / 2,
                      contype=0, conaffinity=0, rgba=[0.75, 0.75, 0.78, 1])
    if plugins:
        for name in ("rear", "front"):
            _add_sole(spec, p, name, name)
        next(q for q in spec.plugins if q.name == "spring").config = sma_config(SmaModel.from_params(s, p.thermal),
                                                                               p, drive_in_model)
    else:
        spec.delete(spec.actuator("heater"))  # and its plugin instance with it
        heater = spec.add_actuator(name="heater", trntype=mujoco.mjtTrn.mjTRN_TENDON, target="sma_spring")
        heater.ctrllimited, heater.ctrlrange, heater.gainprm[0] = mujoco.mjtLimited.mjLIMITED_TRUE, [0.0, 10.0], 0.0
    tendon = spec.tendon("sma_spring")  # coil-bind: a close-wound spring cannot pull shorter than L_A
    tendon.limited, tendon.range = mujoco.mjtLimited.mjLIMITED_TRUE, [s.austenite_length_m, 1.0]
    tendon.solref_limit = [c.contact_timeconst_s, 1.0]
    return spec


def build_display_model(p: Params, model: mujoco.MjModel) -> mujoco.MjModel:
    """The robot of ``model`` (:func:`build_model` of ``p``) without its engine plugins, for a viewer that only draws
    it and cannot load them (MuJoCo Studio's web page, which runs MuJoCo in the browser): the same bodies, joints,
    geoms and tendon, the heater a plain actuator without force (its ``ctrl`` still the current), and ``nuserdata``
    room for ``model``'s plugin state (a frame's copy carries it there)."""
    spec = build_spec(p, plugins=False)
    spec.nuserdata = int(model.npluginstate)
    return spec.compile()


def build_model(p: Params) -> mujoco.MjModel:
    """Compile the model for these parameters."""
    return build_spec(p).compile()
