"""MuJoCo glue for one bristled foot: its stick constraint, contact friction and sensors.

The decision is :func:`inchworm_mj.friction.next_state` (pure). This class reads what it needs
from the last constraint solve and applies the decision to the model before the next step:
a stuck foot gets its stick constraint (a soft ``connect`` to the stick point, re-anchored in
z every step so that it holds x and y only) and a frictionless contact; a sliding foot loses
the constraint and its contact gets the kinetic coefficient of its sliding direction (written
to the foot geom, which has contact priority, so collision detection copies it into each of
the foot's contacts before the constraint solve).
"""

from __future__ import annotations

import mujoco

from inchworm_mj.friction import next_state
from inchworm_mj.params import FootFriction

MIN_FRICTION = 1e-5  # MuJoCo's smallest contact friction (mjMINMU)


class StickSlipFoot:
    """One foot named ``name`` (geom ``{name}_foot``, site ``{name}_sole``, equality ``{name}_stick``)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, name: str, friction: FootFriction,
                 stick_speed_m_s: float) -> None:
        def idx(obj: mujoco.mjtObj, suffix: str) -> int:
            i = mujoco.mj_name2id(model, obj, f"{name}_{suffix}")
            if i < 0:
                raise KeyError(f"model has no {obj.name} named {name}_{suffix}")
            return i

        self.friction = friction
        self.stick_speed = stick_speed_m_s
        self.stuck = False
        self.hold_force = (0.0, 0.0)
        self.geom = idx(mujoco.mjtObj.mjOBJ_GEOM, "foot")
        self.site = idx(mujoco.mjtObj.mjOBJ_SITE, "sole")
        self.eq = idx(mujoco.mjtObj.mjOBJ_EQUALITY, "stick")
        self.normal_adr = int(model.sensor_adr[idx(mujoco.mjtObj.mjOBJ_SENSOR, "normal")])
        self.vel_adr = int(model.sensor_adr[idx(mujoco.mjtObj.mjOBJ_SENSOR, "vel")])
        # views into fixed mjModel/mjData buffers, made once (each attribute access builds a new view)
        self._sensors = data.sensordata
        self._sole = data.site_xpos[self.site]
        self._anchor = model.eq_data[self.eq]
        self._active = data.eq_active
        self._friction = model.geom_friction[self.geom]

    def normal_force(self, d: mujoco.MjData) -> float:
        """Normal load on the sole (N), from the touch sensor."""
        return float(d.sensordata[self.normal_adr])

    def update(self, d: mujoco.MjData, row: int) -> int:
        """Decide stick/slip from the last solve; ``row`` is this foot's first efc row if stuck.

        Returns the efc row after this foot's rows (stick rows come first, in equality order).
        """
        if self.stuck:
            efc = d.efc_force
            fx, fy = float(efc[row]), float(efc[row + 1])
            row += 3
        else:
            fx = fy = 0.0
        self.hold_force = (fx, fy)
        s, v = self._sensors, self.vel_adr
        state = next_state(self.friction, self.stuck, fx, fy, float(s[self.normal_adr]), float(s[v]),
                           float(s[v + 1]), self.stick_speed)
        sole = self._sole
        if state.stuck:
            if not self.stuck:
                self._anchor[3] = sole[0]
                self._anchor[4] = sole[1]
                self._active[self.eq] = 1
            self._anchor[5] = sole[2]
            self._friction[0] = MIN_FRICTION
        else:
            if self.stuck:
                self._active[self.eq] = 0
            self._friction[0] = state.kinetic_mu
        self.stuck = state.stuck
        return row
