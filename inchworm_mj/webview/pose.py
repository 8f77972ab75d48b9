"""The robot's pose from one trajectory row, for the replay (a trajectory holds no joint angles).

A row gives the sole centres (x, z) of both feet and the spring's span (anchor to anchor). The
pose is a symmetric arch that has them: the rear foot's pitch and two hinge angles (of 4 hinges, the
outer pair and the inner pair; of any other chain, the angles along it on the straight line through
those two points of the span: the robot is symmetric and so is its arch), solved by least squares
from the last frame's pose. Several arches fit; a weak term on the difference of the two
angles picks the one nearest uniform bending, which is how the simulated body bends. The sole
centres and the span come out as recorded to about a micrometre, the body between them within a
fraction of a millimetre of the simulated one (tests/test_webview.py holds both over a cycle).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from scipy.optimize import least_squares

BEND_WEIGHT_M_RAD = 1e-4  # residual (m) per rad between the outer and inner hinge angles: picks the uniform arch


class ArchFit:
    """Poses of ``model`` (the robot's) for sole centres and spring spans (m)."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model, self.data = model, mujoco.MjData(model)

        def idx(kind: mujoco.mjtObj, name: str) -> int:
            return mujoco.mj_name2id(model, kind, name)

        self._rear, self._front = idx(mujoco.mjtObj.mjOBJ_SITE, "rear_sole"), idx(mujoco.mjtObj.mjOBJ_SITE, "front_sole")
        self._anchors = [idx(mujoco.mjtObj.mjOBJ_SITE, f"{f}_anchor") for f in ("rear", "front")]
        hinges = [idx(mujoco.mjtObj.mjOBJ_JOINT, f"hinge_{j}") for j in range(1, model.njnt)]
        self._hinges = [int(model.jnt_qposadr[h]) for h in hinges if h >= 0]
        # each hinge's weight on the inner angle, by its cell's distance from the middle of the span: 1 an eighth
        # of the span from the middle (4 hinges: the inner pair), 0 three eighths from it (the outer pair)
        n = len(self._hinges)
        self._inner = 1.5 - 4.0 * np.abs((np.arange(n) + 0.5) / n - 0.5)
        self._y = float(model.qpos0[1])
        self._guess = np.zeros(3)  # rear pitch (rad, about +y), outer and inner hinge angles (rad)

    def _place(self, p: np.ndarray) -> None:
        """Kinematics with the rear foot's frame at the origin, pitched by p[0], the hinges on the arch of outer
        angle p[1] and inner angle p[2] (4 hinges: (p[1], p[2], p[2], p[1]))."""
        q = self.data.qpos
        q[:] = self.model.qpos0
        q[0:3] = 0.0
        q[3:7] = (math.cos(p[0] / 2), 0.0, math.sin(p[0] / 2), 0.0)
        q[self._hinges] = p[1] + (p[2] - p[1]) * self._inner
        mujoco.mj_kinematics(self.model, self.data)

    def _residual(self, p: np.ndarray, dx: float, dz: float, span: float) -> np.ndarray:
        self._place(p)
        x = self.data.site_xpos
        d = x[self._front] - x[self._rear]
        span_now = np.linalg.norm(x[self._anchors[1]] - x[self._anchors[0]])
        return np.array([d[0] - dx, d[2] - dz, span_now - span, BEND_WEIGHT_M_RAD * (p[1] - p[2])])

    def qpos(self, rear_x_m: float, rear_z_m: float, front_x_m: float, front_z_m: float, span_m: float) -> np.ndarray:
        """The pose (qpos) whose sole centres and spring span are these (m)."""
        fit = least_squares(self._residual, self._guess, args=(front_x_m - rear_x_m, front_z_m - rear_z_m, span_m),
                            method="lm", xtol=1e-12, ftol=1e-12)
        self._guess = fit.x
        self._place(fit.x)
        q = self.data.qpos.copy()
        q[0:3] = np.array([rear_x_m, self._y, rear_z_m]) - self.data.site_xpos[self._rear] * (1.0, 0.0, 1.0)
        return q
