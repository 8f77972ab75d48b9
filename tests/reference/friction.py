"""Reference of the bristled sole's per-step law (``inchworm_mj/plugin/src/sole_law.c``): the Python it was ported
from. Test-only: the package calls the C.

The ``rule`` is the C's (:meth:`inchworm_mj.core.friction.SoleLaw.rule`): (rate per e-fold, reference speed (m/s),
dwell peak, healing time (s), memory length (m), held slip speed (m/s), retardation time (s)).
"""

from __future__ import annotations

import math

import numpy as np

FORWARD, BACKWARD, SIDEWAYS = 0, 1, 2


def directional_coefficient(coeffs: tuple[float, float, float], ux: float, uy: float) -> float:
    """Friction coefficient for sliding along (ux, uy) (any length; zero gives the forward value)."""
    along = coeffs[FORWARD] if ux >= 0.0 else coeffs[BACKWARD]
    if uy == 0.0:
        return along
    side = coeffs[SIDEWAYS]
    # 1 / mu^2 = cos^2 / mu_along^2 + sin^2 / mu_side^2
    return math.hypot(ux, uy) / math.hypot(ux / along, uy / side)


def reference_coefficient(static: tuple[float, float, float], mu_k: float, ux: float, uy: float, age_s: float,
                          dwell: float, heal_s: float) -> float:
    """The tips' coefficient at the reference speed for sliding along (ux, uy), of contacts ``age_s`` old (s).

    mu_ref = mu_k + dwell (mu_s - mu_k) theta / (theta + t_h): the kinetic coefficient ``mu_k`` along (ux, uy)
    (:func:`directional_coefficient` of the surface's ``kinetic`` triple: steady sliding at the reference speed),
    plus the share ``dwell`` (0 to 1) of the breakaway excess of the ``static`` triple that contacts regain at rest
    over the healing time t_h (``heal_s``). ``dwell`` = 0 (the default, no source for Shore-10A tips) leaves mu_k
    alone.
    """
    if dwell == 0.0:
        return mu_k
    return mu_k + dwell * (directional_coefficient(static, ux, uy) - mu_k) * age_s / (age_s + heal_s)


def slip_speed(deflection_m: float, stiffness_n_m: float, scale_n: float, ratio: float, dt: float,
               ref_speed_m_s: float) -> float:
    """Slip speed s (m/s, >= 0) of an element dragged to ``deflection_m`` this step (backward Euler).

    The element's spring (``stiffness_n_m``) in series with its tips' rate law: after the step its force
    k (x - s dt) equals the tips' sliding force F_a asinh(s / (2 v_ref) e^c) (:func:`rate_coefficient` times
    the element's load: F_a = ``scale_n``, the force per e-fold of speed; c = ``ratio`` = mu_ref / A). In
    y = asinh(...) that is g(y) = F_a y + k dt v_ref (e^(y - c) - e^(-y - c)) - k x = 0, increasing and convex:
    Newton from an upper bound converges from above. A tip without load (F_a = 0) slides the whole deflection.
    """
    if deflection_m <= 0.0:
        return 0.0
    if scale_n <= 0.0:
        return deflection_m / dt
    kx = stiffness_n_m * deflection_m
    # upper bounds of the root: the spring alone at its force (s = 0), and the whole deflection slid (s = x / dt)
    y = kx / scale_n
    log_arg = math.log(0.5 * deflection_m / (ref_speed_m_s * dt)) + ratio
    y = min(y, log_arg + math.log(2.0) if log_arg > 20.0 else math.asinh(math.exp(log_arg)))
    kdv = stiffness_n_m * dt * ref_speed_m_s
    for _ in range(100):
        up, down = math.exp(y - ratio), math.exp(-y - ratio)
        step = (scale_n * y + kdv * (up - down) - kx) / (scale_n + kdv * (up + down))
        y -= step
        if abs(step) <= 1e-12 * (1.0 + y):  # converged: e^(+-(y - step)) to first order in the last step
            return ref_speed_m_s * (up * (1.0 - step) - down * (1.0 + step)) if y > 0.0 else 0.0
    y = max(y, 0.0)
    return ref_speed_m_s * (math.exp(y - ratio) - math.exp(-y - ratio))


def contact_age(age_s: float, slip_m: float, dt: float, memory_m: float) -> float:
    """Age (s) of a tip's contacts after a step ``dt`` (s) in which it slid ``slip_m`` (m).

    The aging law d theta / dt = 1 - v theta / D_c (Ruina 1983), integrated exactly at the step's
    constant slip speed v = slip / dt: theta relaxes towards D_c / v over a slip of D_c; at rest it grows by dt.
    Only the optional dwell peak (:func:`reference_coefficient`) reads it.
    """
    decay = slip_m / memory_m
    if decay < 1e-12:
        return age_s + dt
    fade = math.exp(-decay)
    return age_s * fade + dt * (1.0 - fade) / decay


def sole_step(z: np.ndarray, age: np.ndarray, k: np.ndarray, w: np.ndarray, static: tuple[float, float, float],
              kinetic: tuple[float, float, float], dx: float, dy: float, normal_n: float, dt: float,
              rule: tuple[float, float, float, float, float, float, float]) -> tuple[float, float, int]:
    """Move the contact point by (dx, dy) (m) over ``dt`` (s): update the element deflections ``z``
    (n x 2, m) and their tips' contact ages ``age`` (n, s) in place.

    Each element: elastic predictor z + d, then its tips slip back along it at the speed their rate law
    gives the element's force (:func:`slip_speed`, backward Euler; the coefficient of the drag direction u
    at the reference speed, :func:`reference_coefficient`, at the age the step starts with); the distance
    they slide ages them (:func:`contact_age`). ``rule`` = (rate per e-fold, reference speed (m/s), dwell
    peak, healing time (s), memory length (m), held slip speed (m/s), retardation time (s)).
    Returns the force on the foot (N), ``-sum k_i (z_i + tau / dt dz_i)`` (springs and their Kelvin-Voigt
    damping), and how many elements' tips slip faster than the held slip speed.
    """
    rate, ref_speed, dwell, heal_s, memory_m, held_slip, damping_time_s = rule
    damping_rate = damping_time_s / dt
    fx = fy = 0.0
    sliding = 0
    load = max(normal_n, 0.0)
    for i in range(len(k)):
        zx, zy = z[i, 0] + dx, z[i, 1] + dy
        size = math.hypot(zx, zy)
        mu_k = directional_coefficient(kinetic, zx, zy)
        mu_ref = reference_coefficient(static, mu_k, zx, zy, age[i], dwell, heal_s)
        scale_n = w[i] * load * rate * mu_k
        speed = slip_speed(size, k[i], scale_n, mu_ref / (rate * mu_k), dt, ref_speed)
        slid = speed * dt
        if slid > 0.0:
            keep = (size - slid) / size
            zx, zy = zx * keep, zy * keep
        age[i] = contact_age(age[i], slid, dt, memory_m)
        if speed > held_slip:
            sliding += 1
        fx -= k[i] * (zx + damping_rate * (zx - z[i, 0]))
        fy -= k[i] * (zy + damping_rate * (zy - z[i, 1]))
        z[i, 0], z[i, 1] = zx, zy
    return fx, fy, sliding


def row_shares(heights_m: np.ndarray, length_m: float, shares: np.ndarray) -> int:
    """The rows' shares of the sole's normal load into ``shares`` from their bases' heights over the surface
    (``heights_m``, m; negative where the sole presses into it); returns how many rows touch.

    A row touches while its base stands less than a bristle length (``length_m``) over the surface. Its bristles
    then press on the surface by their compression L - h, each like the others (a Winkler bed of equal springs), so
    the touching rows share the load as (L - h_r) / sum (L - h): alike on a flat sole, more on the row nearest a
    tipped foot's edge, and nothing on a row as it lifts off (its share falls to 0 continuously)."""
    total = 0.0
    touching = 0
    for r in range(len(heights_m)):
        pressed = length_m - heights_m[r]
        if pressed > 0.0:
            shares[r] = pressed
            total += pressed
            touching += 1
        else:
            shares[r] = 0.0
    if touching:
        for r in range(len(heights_m)):
            shares[r] /= total
    return touching


def rows_step(z: np.ndarray, age: np.ndarray, k: np.ndarray, w: np.ndarray, static: tuple[float, float, float],
              kinetic: tuple[float, float, float], moves: np.ndarray, shares: np.ndarray, normal_n: float, dt: float,
              rule: tuple[float, float, float, float, float, float, float], forces: np.ndarray) -> int:
    """One step ``dt`` (s) of a sole resolved in rows: ``z`` (rows x n x 2, m) and ``age`` (rows x n, s) in place.

    ``k``, ``w``: one row's elements (N/m, share of the row's load); ``moves`` (rows x 2, m): how far each row's base
    moved; ``shares``: each row's share of the normal load ``normal_n`` (N), :func:`row_shares`. A touching row
    steps its elements under its load (:func:`sole_step`). A lifted row (share 0) carries nothing: its bristles,
    free, spring back straight and their tips' contacts are broken, so it keeps no deflection and no contact age
    (z = 0, age = 0) and comes down on fresh contacts. Writes each row's force on the foot (N, x and y) to
    ``forces`` (rows x 2); returns how many elements' tips slip faster than the held slip speed.
    """
    sliding = 0
    for r in range(len(shares)):
        if shares[r] > 0.0:
            fx, fy, slipping = sole_step(z[r], age[r], k, w, static, kinetic, moves[r, 0], moves[r, 1],
                                         shares[r] * normal_n, dt, rule)
            sliding += slipping
        else:
            z[r] = 0.0
            age[r] = 0.0
            fx = fy = 0.0
        forces[r, 0], forces[r, 1] = fx, fy
    return sliding

