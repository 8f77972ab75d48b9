"""The feet's markers: ArUco markers (4 x 4 bits, dictionary ``DICT_4X4_50``), id 0 on the rear foot's side and
id 1 on the front foot's, found in a frame to sub-pixel accuracy (:func:`find`) and drawn on the rendered robot
(:func:`draw`).

A marker is 6 x 6 cells: a one-cell black border around its 4 x 4 bits, ``side`` wide from black edge to
black edge, on a white ground. Its corners are taken where the black square's four sides meet: each side is
fitted as a straight line through edge points found to a fraction of a pixel on intensity profiles across it
(:func:`refine`), so a marker whose side is not one clean edge (partly hidden, say) is not taken.
Positions in a frame are OpenCV's: pixel centres at whole numbers, x to the right, y down. OpenCV is imported on
first use (the command line imports this module for its defaults).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

DICTIONARY = "DICT_4X4_50"  # OpenCV's name of the ArUco dictionary
IDS = {"rear": 0, "front": 1}  # marker id on each foot
FEET = tuple(IDS)
CELLS = 6  # cells across a marker: 4 bits and a one-cell black border each side
SIDE_M = 0.008  # default marker side (black edge to black edge): a 1 mm white margin on a 10 mm foot
HEIGHT_M = 0.005  # default height of the marker's centre above the sole: the middle of a 10 mm foot's side

EDGE_SPAN = (0.15, 0.85)  # the part of each side fitted, clear of the blur at its corners
PROFILE_CELLS = 0.4  # half-length of a profile across a side, in cells: within the border and the white margin
PROFILE_STEP_PX = 0.25  # sample spacing along a profile (bilinear)
MIN_STEP = 10.0  # grey levels (of 255) from black to white below which a profile shows no edge
MIN_EDGE_POINTS = 0.8  # share of a side's profiles that must show one clean black-to-white step
MAX_EDGE_RMS_PX = 0.3  # a side whose edge points scatter more about their line is not one straight edge

SHEET_M = 2e-5  # thickness of the drawn white sheet over the foot's side (m)
INK_M = 2e-6  # thickness of the drawn black cells (m): their edges, seen at an angle, widen them by ~0.01 px
INK_GAP_M = 1e-5  # between the sheet and the cells: ~20 steps of a 24-bit depth buffer at the side camera's range
INK_OVERLAP = 0.02  # drawn black cells reach this share of a cell into black neighbours: no seam between them


def corners_m(side_m: float) -> np.ndarray:
    """A marker's corners (m, (4, 2)) in its own frame (x along its top edge, y up, origin at its centre), in
    ArUco's order: top-left, top-right, bottom-right, bottom-left."""
    h = side_m / 2
    return np.array([[-h, h], [h, h], [h, -h], [-h, -h]])


@lru_cache(maxsize=None)
def bits(marker_id: int) -> np.ndarray:
    """The marker's cells, (6, 6) bool, True where black; row 0 at its top."""
    import cv2

    image = cv2.aruco.generateImageMarker(_dictionary(), marker_id, CELLS, borderBits=1)
    return image < 128


def ink_boxes(cells: np.ndarray, side_m: float) -> list[tuple[float, float, float, float]]:
    """Rectangles (x0, x1, y0, y1; m, marker frame) covering the black cells: two per cell, one reaching
    :data:`INK_OVERLAP` of a cell into its black neighbours left and right, one into those above and below, so
    that no seam shows between black cells and nothing reaches into a white one."""
    n = cells.shape[0]
    c, d = side_m / n, INK_OVERLAP * side_m / n
    boxes = []
    for i, j in zip(*np.nonzero(cells)):
        x0, x1, y1 = -side_m / 2 + j * c, -side_m / 2 + (j + 1) * c, side_m / 2 - i * c
        y0 = y1 - c
        left, right = d * (j > 0 and cells[i, j - 1]), d * (j < n - 1 and cells[i, j + 1])
        up, down = d * (i > 0 and cells[i - 1, j]), d * (i < n - 1 and cells[i + 1, j])
        boxes += [(x0 - left, x1 + right, y0, y1), (x0, x1, y0 - down, y1 + up)]
    return boxes


@lru_cache(maxsize=None)
def marker_boxes(marker_id: int, side_m: float) -> tuple[tuple[float, float, float, float], ...]:
    """:func:`ink_boxes` of marker ``marker_id`` at ``side_m`` (worked out once, drawn on every frame)."""
    return tuple(ink_boxes(bits(marker_id), side_m))


# -- finding markers ----------------------------------------------------------------------
def _dictionary():
    import cv2

    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, DICTIONARY))


@lru_cache(maxsize=1)
def _detector():
    import cv2

    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_NONE  # refine() fits the sides instead
    return cv2.aruco.ArucoDetector(_dictionary(), params)


@dataclass(frozen=True)
class Found:
    """The markers of one frame: corners (px, (4, 2), ArUco's order) by foot, and the feet whose marker was seen
    but not taken (a side that is not one clean edge)."""

    corners: dict[str, np.ndarray]
    rejected: tuple[str, ...] = ()


def find(gray: np.ndarray) -> Found:
    """The feet's markers in a grey (uint8) frame, corners refined by :func:`refine`."""
    quads, ids, _ = _detector().detectMarkers(gray)
    seen = {} if ids is None else {int(i): q.reshape(4, 2).astype(float) for i, q in zip(ids.ravel(), quads)}
    corners, rejected = {}, []
    for foot, marker_id in IDS.items():
        if marker_id in seen:
            refined = refine(gray, seen[marker_id])
            if refined is None:
                rejected.append(foot)
            else:
                corners[foot] = refined
    return Found(corners, tuple(rejected))


def _steps(profiles: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Where each profile (rows, dark inside to light outside) crosses halfway between its ends' levels (px along
    ``r``); NaN where it does not go from dark to light in one clean step."""
    lo, hi = profiles[:, :2].mean(axis=1), profiles[:, -2:].mean(axis=1)
    level = (lo + hi) / 2
    above = profiles >= level[:, None]
    clean = (hi - lo >= MIN_STEP) & ~above[:, 0] & above[:, -1] & (np.count_nonzero(np.diff(above, axis=1), axis=1) == 1)
    j = np.argmax(above, axis=1) - 1  # the last sample below the level
    rows = np.arange(len(profiles))
    j = np.clip(j, 0, len(r) - 2)
    a, b = profiles[rows, j], profiles[rows, j + 1]
    frac = np.divide(level - a, b - a, out=np.zeros_like(a), where=b > a)
    return np.where(clean, r[j] + frac * (r[1] - r[0]), np.nan)


def refine(gray: np.ndarray, quad: np.ndarray) -> np.ndarray | None:
    """Corners (px, (4, 2)) where the marker's four sides meet, each side a line fitted (total least squares) to
    edge points on profiles across it near ``quad``'s; None if a side is not one clean straight edge."""
    import cv2

    side_px = float(np.mean(np.linalg.norm(quad - np.roll(quad, -1, axis=0), axis=1)))
    half = PROFILE_CELLS * side_px / CELLS
    r = np.arange(-half, half + 1e-9, PROFILE_STEP_PX)
    x0, y0 = np.maximum(np.floor(quad.min(axis=0) - half - 2), 0).astype(int)
    x1, y1 = np.ceil(quad.max(axis=0) + half + 3).astype(int)
    patch = gray[y0:y1, x0:x1].astype(np.float32)  # float: bilinear samples keep their fractions
    centre = quad.mean(axis=0)
    lines = []
    for a, b in zip(quad, np.roll(quad, -1, axis=0)):
        length = float(np.linalg.norm(b - a))
        t = (b - a) / length
        n = np.array([t[1], -t[0]])
        n = n if n @ (a - centre) > 0 else -n  # outward: from the black border into the white margin
        base = a + np.linspace(*EDGE_SPAN, max(8, int(length * (EDGE_SPAN[1] - EDGE_SPAN[0]))))[:, None] * (b - a)
        pts = base[:, None, :] + r[None, :, None] * n - (x0, y0)
        profiles = cv2.remap(patch, pts[..., 0].astype(np.float32), pts[..., 1].astype(np.float32),
                             cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        offset = _steps(profiles.astype(float), r)
        ok = np.isfinite(offset)
        if ok.mean() < MIN_EDGE_POINTS:
            return None
        edge = base[ok] + offset[ok, None] * n
        mid = edge.mean(axis=0)
        _, _, vt = np.linalg.svd(edge - mid, full_matrices=False)
        if np.sqrt(np.mean(((edge - mid) @ vt[1]) ** 2)) > MAX_EDGE_RMS_PX:
            return None
        lines.append((mid, vt[0]))
    corners = []
    for k in range(4):  # corner k is where side k - 1 (into it) meets side k (out of it)
        (p, u), (q, v) = lines[k - 1], lines[k]
        s = np.linalg.solve(np.column_stack([u, -v]), q - p)
        corners.append(p + s[0] * u)
    return np.array(corners)


# -- drawing markers on the rendered robot ------------------------------------------------
def draw(scene, model, data, side_m: float = SIDE_M) -> None:
    """Add each foot's marker to a ``mujoco.MjvScene`` filled by ``update_scene``: a white sheet over the foot's
    -y side (the one the side camera sees) with the marker's black cells on it, centred, as scene-only boxes (the
    physics does not see them)."""
    import mujoco

    for foot, marker_id in IDS.items():
        g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{foot}_foot")
        half, rot, pos = model.geom_size[g], data.geom_xmat[g].reshape(3, 3), data.geom_xpos[g]
        face = -half[1]
        _scene_box(scene, pos + rot @ (0.0, face - SHEET_M / 2, 0.0), rot, (half[0], SHEET_M / 2, half[2]), 1.0)
        for x0, x1, z0, z1 in marker_boxes(marker_id, side_m):
            centre = ((x0 + x1) / 2, face - SHEET_M - INK_GAP_M - INK_M / 2, (z0 + z1) / 2)
            _scene_box(scene, pos + rot @ centre, rot, ((x1 - x0) / 2, INK_M / 2, (z1 - z0) / 2), 0.0)


def _scene_box(scene, pos: np.ndarray, rot: np.ndarray, half: tuple[float, float, float], grey: float) -> None:
    """One matte box (half sizes, m) of grey level ``grey`` (0 black, 1 white) appended to the scene."""
    import mujoco

    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_BOX, np.asarray(half, float), np.asarray(pos, float),
                        rot.ravel(), np.array([grey, grey, grey, 1.0], np.float32))
    geom.specular = 0.0
    scene.ngeom += 1
