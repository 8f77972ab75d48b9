"""MuJoCo glue for the bristled feet: the sole plugin's config from the law, a foot's view of its state, and the
time step the soles' explicit force allows.

The law is :mod:`inchworm_mj.core.friction`'s (Maxwell-slip elements in rows of bristles); MuJoCo runs it every step
as the engine plugin "inchworm.sole" on each foot body (``inchworm_mj/plugin/src/sole_plugin.c``). MuJoCo carries
only the foot's normal contact (the foot geom has ``condim`` 1 and contact priority, so its contacts have no friction
rows and need no noslip pass); the sole's tangential force is the plugin's passive force on the foot.

The sole (the foot box's bottom face) carries rows of bristles across the crawl direction, each at a fixed point of
the foot (its middle, on the face). Per step, in MuJoCo's passive forces: each row's point is placed by the foot's
pose; its height over the surface against the bristle length decides whether it touches and how much of the normal
load it takes; it moves with the foot's material point there, v + w x r, over one step; the law updates each
touching row's elements with that displacement and its share of the tips' normal load (the foot's contact normal
force, lagged through the bristles' retardation time), and each row's force acts at its point. The state (the
elements' deflections and contact ages, the rows' shares, the tips' load, and the last step's counts and force) is
the plugin's, in the MjData's ``plugin_state``: :class:`BristledFoot` reads it.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from inchworm_mj.core.errors import ConfigError
from inchworm_mj.core.friction import SoleLaw
from inchworm_mj.core.params import FootFriction
from inchworm_mj.core.plugin import config_value

SETTLED_AGE_S = 3600.0  # the tips' contacts when a run starts: set down an hour ago (a dwell peak, if on, fully regained)
# the sole plugin's state after the rows' elements and shares (plugins.h: SOLE_LOAD ...)
LOAD, SLIDING, TOUCHING, FORCE_X, FORCE_Y, TAIL = range(6)


def sole_config(law: SoleLaw, friction: FootFriction, name: str) -> dict[str, str]:
    """The "inchworm.sole" plugin's config attributes for the foot ``name`` (geom ``{name}_foot``, site
    ``{name}_sole``, on the plane ``floor``): the law's rows and elements (each row's share of the stiffness), the
    surface's coefficients for this foot and the tips' rate law."""
    return {
        "geom": f"{name}_foot", "site": f"{name}_sole", "floor": "floor",
        "rows_x_m": config_value(law.rows_x_m), "k_n_m": config_value(law.row_k), "w": config_value(law.w),
        "static": config_value(friction.static), "kinetic": config_value(friction.kinetic),
        "length_m": config_value(law.bristle_length_m), "damping_time_s": config_value(law.damping_time_s),
        "rate": config_value(law.rate), "ref_speed_m_s": config_value(law.ref_speed_m_s), "dwell": config_value(law.dwell),
        "heal_s": config_value(law.heal_s), "memory_m": config_value(law.memory_m), "held_slip_m_s": config_value(law.held_slip_m_s),
        "settled_age_s": config_value(SETTLED_AGE_S),
    }


def whole_steps(duration_s: float, timestep_s: float) -> int:
    """``duration_s`` in whole time steps (at least one)."""
    return max(1, int(round(duration_s / timestep_s)))


def stable_step_s(model: mujoco.MjModel, data: mujoco.MjData, law: SoleLaw, feet: tuple[str, ...]) -> float:
    """The longest step (s) at which the soles' explicit force is stable on the whole model at ``data``'s pose.

    Every row of the named ``feet``, touching, is a spring k_r (a row's elements) with damper c_r = k_r tau at its
    point on the sole, acting along the surface (x and y) on the generalised coordinates through the point's Jacobian
    J_r: the stiffness K = sum k_r J_r^T J_r on MuJoCo's mass matrix M. Each mode of K v = lambda M v, stepped
    explicitly inside MuJoCo's semi-implicit Euler step, is stable while lambda (h^2 + 2 tau h) < 4, so the bound is
    h = -tau + sqrt(tau^2 + 4 / lambda_max). The feet's rotations count with their translations: a sole's rows stand
    below its centre of mass and apart along it, so they also turn the foot (roll, pitch, yaw), the robot's stiffest
    mode at the default soles. The feet's contacts are left out (they hold a flat foot's roll and pitch in part), so
    the bound errs on the safe side: at 2 ms the unpowered robot first drifts on 1.05 mm bristles, where the bound is
    1.4 ms, and the bound refuses 2 ms from about 1.15 mm down (docs/bristle.md).
    """
    stiffness = np.zeros((model.nv, model.nv))
    jac = np.zeros((3, model.nv))
    k_row = float(law.row_k.sum())
    for name in feet:
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{name}_foot")
        sole = model.site_pos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{name}_sole")]
        frame = data.xmat[body].reshape(3, 3)
        for x in law.rows_x_m:
            mujoco.mj_jac(model, data, jac, None, data.xpos[body] + frame @ (sole + (x, 0.0, 0.0)), body)
            stiffness += k_row * jac[:2].T @ jac[:2]
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    chol = np.linalg.cholesky(mass)  # K v = lambda M v as the symmetric C^-1 K C^-T, M = C C^T
    scaled = np.linalg.solve(chol, np.linalg.solve(chol, stiffness).T)
    most = float(np.linalg.eigvalsh(0.5 * (scaled + scaled.T))[-1])
    tau = law.damping_time_s
    return -tau + math.sqrt(tau * tau + 4.0 / most) if most > 0.0 else math.inf


def check_step(model: mujoco.MjModel, data: mujoco.MjData, law: SoleLaw, feet: tuple[str, ...]) -> None:
    """Refuse ``model``'s time step where the soles' explicit force would be unstable on the robot
    (:func:`stable_step_s`)."""
    _refuse(float(model.opt.timestep), stable_step_s(model, data, law, feet), law)


def check_block_step(law: SoleLaw, mass_kg: float, timestep_s: float) -> None:
    """Refuse a time step at which the sole's explicit force would be unstable on a lone foot block of ``mass_kg``
    sliding on its flat contact (the tribometer's): k h^2 + 2 c h < 4 m, k the sole's stiffness and c = k tau. The
    block's flat contact holds its roll and pitch (it stands still at 2 ms on 1 mm bristles, where the rows would turn
    a foot free to roll 4.5 x faster than the step allows), so its sliding sets the bound."""
    k = law.stiffness_n_m
    tau = law.damping_time_s
    _refuse(timestep_s, -tau + math.sqrt(tau * tau + 4.0 * mass_kg / k), law)


def _refuse(timestep_s: float, most: float, law: SoleLaw) -> None:
    if timestep_s >= most:
        shown = next((t for t in (f"{most:.4g}", f"{most:.6g}") if float(t) < timestep_s), repr(most))
        raise ConfigError(f"contact.timestep_s: got {timestep_s!r}; allowed: below {shown} s for these soles "
                          f"({law.stiffness_n_m:.1f} N/m a sole, set by the [sole] bristles' count, length and radii "
                          f"and body.young_pa; the default 0.002 is converged for the default soles)")


class BristledFoot:
    """One foot named ``name`` (body and geom ``{name}_foot``, site ``{name}_sole``): a view of its sole plugin's
    state in ``data`` (no copy: it follows every step)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, name: str, law: SoleLaw) -> None:
        def idx(obj: mujoco.mjtObj, full_name: str) -> int:
            i = mujoco.mj_name2id(model, obj, full_name)
            if i < 0:
                raise KeyError(f"model has no {obj.name} named {full_name}")
            return i

        self.law = law
        self.geom = idx(mujoco.mjtObj.mjOBJ_GEOM, f"{name}_foot")
        self.site = idx(mujoco.mjtObj.mjOBJ_SITE, f"{name}_sole")
        instance = int(model.body_plugin[idx(mujoco.mjtObj.mjOBJ_BODY, f"{name}_foot")])
        if instance < 0:
            raise KeyError(f"body {name}_foot has no sole plugin")
        rows, n = len(law.rows_x_m), len(law.k)
        elements = rows * n
        adr, size = int(model.plugin_stateadr[instance]), int(model.plugin_statenum[instance])
        if size != 3 * elements + rows + TAIL:
            raise RuntimeError(f"the sole plugin of {name}_foot holds {size} numbers; this package reads "
                               f"{3 * elements + rows + TAIL} (a plugin library of another version)")
        state = data.plugin_state[adr:adr + size]
        self.z = state[:2 * elements].reshape(rows, n, 2)  # element deflections of each row (m)
        self.age = state[2 * elements:3 * elements].reshape(rows, n)  # age of each element's tip contacts (s)
        self.shares = state[3 * elements:3 * elements + rows]  # each row's share of the normal load at the last step
        self._tail = state[3 * elements + rows:]

    @property
    def load_n(self) -> float:
        """The tips' normal load (N) the next step takes (NaN before the first step)."""
        return float(self._tail[LOAD])

    @property
    def rows_touching(self) -> int:
        """Rows of bristles that touched the surface at the last step."""
        return int(self._tail[TOUCHING])

    @property
    def bristles_touching(self) -> int:
        """Bristles that touched the surface at the last step (whole rows)."""
        return self.rows_touching * self.law.row_bristles

    @property
    def bend_frac(self) -> float:
        """The largest deflection of any of the sole's bristle groups, as a fraction of the bristle length (beyond 1
        the linear groups of this law bend further than a bristle reaches)."""
        return float(np.sqrt(np.max(np.sum(self.z * self.z, axis=-1)))) / self.law.bristle_length_m

    @property
    def stiffness_n_m(self) -> float:
        """The sole's tangential stiffness at the last step, all elements elastic: its touching rows' (N/m)."""
        return self.rows_touching * float(self.law.row_k.sum())

    @property
    def sliding(self) -> bool:
        """Gross sliding at the last step: every touching element's tips slip faster than the held slip speed
        (a foot with no row touching holds nothing)."""
        return int(self._tail[SLIDING]) == self.rows_touching * len(self.law.k)

    @property
    def slipping(self) -> bool:
        """Some element's tips slipped faster than the held slip speed at the last step (or rest interval)."""
        return int(self._tail[SLIDING]) > 0

    @property
    def force_n(self) -> np.ndarray:
        """The sole's tangential force on the foot (N, world x and y) at the last step (or rest interval)."""
        return self._tail[FORCE_X:FORCE_Y + 1].copy()
