"""MuJoCo glue for one bristled foot: its stick constraint, contact friction and sensors.

The decision is :func:`inchworm_mj.friction.next_state` (pure). This class reads what it needs
from the last constraint solve and applies the decision to the model before the next step:
a stuck foot gets its stick constraint (a soft ``connect`` at the centroid of its contacts,
fixed in the foot, re-anchored in z every step so that it holds x and y only) and a
frictionless contact; a sliding foot loses the constraint and its contact gets the Stribeck
coefficient of its sliding direction at the speed of its contact point (written to the foot
geom, which has contact priority, so collision detection copies it into each of the foot's
contacts before the constraint solve).

A sliding foot needs hard contact friction: MuJoCo's is soft, and inside the friction cone it
acts as a damper (about 18 N s/m here), so a foot pushed by less than mu N would creep at
~1 mm/s instead of stopping, and never fall below the re-stick speed. The noslip pass
(``contact.noslip_iterations``) removes that creep, so a sliding foot obeys Coulomb's law and
sticks again when it stops.

The decision reads the last step's solution: the hook runs after collision detection and
before the solve, when ``efc_force`` still holds the last step's forces, in the last step's
layout. That layout is recorded each step; when its size changed (a foot switched), the
forces are not where they were and a stuck foot waits a step.
"""

from __future__ import annotations

import mujoco
import numpy as np

from inchworm_mj.friction import next_state
from inchworm_mj.params import FootFriction

MIN_FRICTION = 1e-5  # MuJoCo's smallest contact friction (mjMINMU)
ROLL_SHIFT_M = 1e-3  # a stuck foot's contact centroid moving this far across its sole means it tipped
ROLL_CHECK_STEPS = 10  # how often (steps) a stuck foot checks whether it tipped: tipping takes seconds


class StickSlipFoot:
    """One foot named ``name`` (geom ``{name}_foot``, site ``{name}_sole``, equality ``{name}_stick``)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, name: str, friction: FootFriction,
                 stick_speed_m_s: float, stribeck_speed_m_s: float) -> None:
        def idx(obj: mujoco.mjtObj, suffix: str) -> int:
            i = mujoco.mj_name2id(model, obj, f"{name}_{suffix}")
            if i < 0:
                raise KeyError(f"model has no {obj.name} named {name}_{suffix}")
            return i

        self.friction = friction
        self.stick_speed = stick_speed_m_s
        self.stribeck_speed = stribeck_speed_m_s
        self.stuck = False
        self._steps_stuck = 0
        self.geom = idx(mujoco.mjtObj.mjOBJ_GEOM, "foot")
        self.site = idx(mujoco.mjtObj.mjOBJ_SITE, "sole")
        self.eq = idx(mujoco.mjtObj.mjOBJ_EQUALITY, "stick")
        sensor = idx(mujoco.mjtObj.mjOBJ_SENSOR, "contact")
        adr, dim = int(model.sensor_adr[sensor]), int(model.sensor_dim[sensor])
        # views into fixed mjModel/mjData buffers, made once (each attribute access builds a new view)
        # the last step's contact forces, a row [normal, tangent 1, tangent 2] per contact
        self._contact_forces = data.sensordata[adr:adr + dim].reshape(-1, 3)
        self._sole = data.site_xpos[self.site]
        body = int(model.geom_bodyid[self.geom])
        self._model, self._body = model, body
        self._velocity = np.zeros(6)  # spatial velocity of the foot [angular, linear], world frame
        self._body_pos, self._body_mat = data.xpos[body], data.xmat[body]
        self._anchor = model.eq_data[self.eq]
        self._active = data.eq_active
        self._friction = model.geom_friction[self.geom]
        # this step's layout for the foot (its first stick row if stuck, else None; the number of
        # constraint rows), read at the next step, when efc_force holds this step's solution
        self._solve: tuple[int | None, int] | None = None

    def contact_point(self, d: mujoco.MjData) -> np.ndarray:
        """Centroid of the foot's contact points (the sole centre if it has none), world frame (m).

        A tilted foot touches with an edge: that edge, not the sole centre, is where it sticks or slips.
        """
        con = d.contact
        mine = np.flatnonzero(con.geom == self.geom) >> 1  # contact rows that involve this foot
        return con.pos[mine].sum(axis=0) / len(mine) if len(mine) else self._sole.copy()

    def normal_force(self) -> float:
        """The foot's normal load in the last step (N)."""
        return float(self._contact_forces[:, 0].sum())

    def slip_velocity(self, d: mujoco.MjData, point: np.ndarray) -> tuple[float, float]:
        """Horizontal velocity (m/s) of the foot's material point at ``point``: v + w x r."""
        mujoco.mj_objectVelocity(self._model, d, mujoco.mjtObj.mjOBJ_BODY, self._body, self._velocity, 0)
        w, v = self._velocity[:3], self._velocity[3:]
        r = point - self._body_pos
        return float(v[0] + w[1] * r[2] - w[2] * r[1]), float(v[1] + w[2] * r[0] - w[0] * r[2])

    def _follow_rolling(self, d: mujoco.MjData) -> None:
        """Move the stick point to where the foot now touches when it tips onto an edge or back.

        A stuck foot that tilts pivots about the edge it tilts onto: its contact centroid jumps
        across the sole while nothing slides. Holding the old material point would drag the foot;
        the stick point becomes the new contact centroid instead (re-anchored where it is now).
        """
        point = self.contact_point(d)
        rot = self._body_mat.reshape(3, 3)
        local = rot.T @ (point - self._body_pos)
        if (local[0] - self._anchor[0]) ** 2 + (local[1] - self._anchor[1]) ** 2 > ROLL_SHIFT_M**2:
            self._anchor_at_contact(point)

    def _anchor_at_contact(self, point: np.ndarray) -> None:
        """Stick point = ``point``, fixed in the foot (so a foot held at its edge can still roll about it)."""
        rot = self._body_mat.reshape(3, 3)
        self._anchor[0:3] = rot.T @ (point - self._body_pos)
        self._anchor[3:6] = point

    def update(self, d: mujoco.MjData, row: int) -> int:
        """Decide stick/slip from the last solve, for the next step.

        Runs after collision detection and before the solve, so ``efc_force`` still holds the last
        step's solution, laid out as recorded then. ``row``: this foot's first efc row in this
        step's layout if its stick constraint is in it (stick rows come first, in equality order).
        Returns the row after this foot's.
        """
        last, held = self._solve, self.stuck
        self._solve = (row if held else None, d.nefc)
        after = row + 3 if held else row
        if last is None or (last[0] is not None) != held or (held and last[1] != d.nefc):
            if held:  # nothing to read this step (just stuck, or the other foot switched): stay stuck
                self._follow_anchor_z()
            return after
        normal = self.normal_force()
        if held:
            efc = d.efc_force
            fx, fy = float(efc[last[0]]), float(efc[last[0] + 1])
            vx = vy = 0.0
            self._steps_stuck += 1
            if self._steps_stuck % ROLL_CHECK_STEPS == 0:
                self._follow_rolling(d)
        else:
            fx = fy = 0.0
            point = self.contact_point(d)
            vx, vy = self.slip_velocity(d, point)
        state = next_state(self.friction, held, fx, fy, normal, vx, vy, self.stick_speed, self.stribeck_speed)
        if state.stuck:
            if not held:
                self._anchor_at_contact(point)
                self._active[self.eq] = 1
                self._friction[0] = MIN_FRICTION
            self._follow_anchor_z()
        else:
            if held:
                self._active[self.eq] = 0
            self._friction[0] = state.kinetic_mu
        self.stuck = state.stuck
        return after

    def _follow_anchor_z(self) -> None:
        """Keep the world anchor at the stick point's height: the stick holds x and y only."""
        a, r = self._anchor, self._body_mat
        a[5] = self._body_pos[2] + r[6] * a[0] + r[7] * a[1] + r[8] * a[2]
