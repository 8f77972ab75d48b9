"""Friction of a bristled foot (pure functions, no MuJoCo): limits by direction and the sole law.

Coefficients come as triples ordered [forward, backward, sideways]; forward is sliding in +x,
the crawl direction. For a sliding direction (ux, uy) the coefficient interpolates on an
ellipse between the along-track value (forward or backward by the sign of ux) and the
sideways value, so any direction gets a well-defined limit.

The sole is a generalised Maxwell-slip (Iwan) model (Al-Bender, Lampaert and Swevers 2004,
2005): ``n`` elastic elements in parallel, each a spring of stiffness ``k_i`` (a group of
bristles bending) whose tip slides once its force reaches its share ``w_i`` of the slip force,
``w_i mu(u, theta_i) N``, with ``u`` the direction the element is dragged in and ``mu`` set by the age
``theta_i`` of its tips' contacts (rate-and-state friction with the aging law, Dieterich 1979, Ruina
1983): a contact at rest ages and strengthens towards static; sliding renews it over the memory length
D_c, so in steady sliding at speed v it is D_c / v old and the coefficient follows a Stribeck
curve. The state is each element's deflection ``z_i`` (a 2-D vector, m) and its tips' age
``theta_i`` (s); the force on the foot is ``-sum k_i z_i``. Below breakaway the foot deflects
elastically (pre-sliding, no creep: a holding element's force is a function of the displacement,
not of velocity or time); in gross sliding every element sits at its limit and the force is
``mu(u, theta) N`` opposite the sliding direction. The update is exact for piecewise-linear elements
(elastic predictor, radial return onto the limit), so with the limits fixed (contacts kept static
or kinetic) the virgin curve, the Masing rule and closed hysteresis loops hold exactly.

The sole is resolved in rows of bristles across the crawl direction (:func:`row_shares`, :func:`rows_step`):
each row has the same elements, a row's share of the sole's stiffness; a row touches while its base stands
less than a bristle length over the surface, and the touching rows share the normal load by how far their
bristles are pressed. A flat sole, every row touching alike, is the untilted law above exactly.

The per-step law is C, the "inchworm.sole" plugin's (``inchworm_mj/plugin/src/sole_law.c``); :func:`rows_step`,
:func:`sole_step`, :func:`row_shares`, :func:`slip_speed`, :func:`contact_age` and :func:`directional_coefficient`
call it through ctypes (one implementation; the Python it was ported from is the test-only reference
``tests/reference/friction.py``). What stays Python here is the sole's make-up and the law's closed forms.
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass

import numpy as np

from inchworm_mj.core.params import Params

FORWARD, BACKWARD, SIDEWAYS = 0, 1, 2

_DOUBLES = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
_Triple = ctypes.c_double * 3
_Rule = ctypes.c_double * 7


class _Law:
    """The C law's functions (the plugin library's, argument types set once), bound on first use (:func:`_bind`)."""

    rows_step = row_shares = slip_speed = contact_age = directional_coefficient = None


def _bind() -> type[_Law]:
    if _Law.rows_step is None:
        from inchworm_mj.core.plugin import function

        d, i, dp = ctypes.c_double, ctypes.c_int, ctypes.POINTER(ctypes.c_double)
        _Law.row_shares = function("inchworm_sole_row_shares", [_DOUBLES, i, d, _DOUBLES], i)
        _Law.slip_speed = function("inchworm_sole_slip_speed", [d, d, d, d, d, d], d)
        _Law.contact_age = function("inchworm_sole_contact_age", [d, d, d, d], d)
        _Law.directional_coefficient = function("inchworm_sole_directional_coefficient", [dp, d, d], d)
        _Law.rows_step = function("inchworm_sole_rows_step", [_DOUBLES, _DOUBLES, _DOUBLES, _DOUBLES, i, i, dp, dp,
                                                              _DOUBLES, _DOUBLES, d, d, dp, _DOUBLES], i)
    return _Law


def _array(a: np.ndarray, shape: tuple[int, ...], name: str) -> np.ndarray:
    """``a`` as the C reads it (float64, C order, this shape): refused if it is not, since the C writes in place."""
    if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous and a.shape == shape):
        raise ValueError(f"{name}: a C-contiguous float64 array of shape {shape} is required")
    return a


def rate_coefficient(mu_ref: float, rate: float, speed_m_s: float, ref_speed_m_s: float) -> float:
    """Steady sliding coefficient at ``speed_m_s`` of tips whose coefficient at ``ref_speed_m_s`` is ``mu_ref``.

    mu = A asinh(v / (2 v_ref) exp(mu_ref / A)), A = ``rate`` mu_ref (``rate``: the relative rise per e-fold of
    speed). Above a vanishing creep speed (v_ref exp(-1 / rate)) this is mu_ref + A ln(v / v_ref), the
    logarithmic rise of thermally activated rubber friction (Schallamach 1963); below it the stress-biased
    activation runs both ways and mu falls linearly to 0 at rest: no static limit, only slow creep.
    """
    scale = rate * mu_ref
    return scale * math.asinh(0.5 * speed_m_s / ref_speed_m_s * math.exp(1.0 / rate))


# -- what the sole is made of -----------------------------------------------------------------
def bristle_stiffness(young_pa: float, length_m: float, base_radius_m: float, tip_radius_m: float) -> float:
    """Tip stiffness (N/m) of a conical (linearly tapered) cantilever: 3 pi E R^3 r / (4 L^3).

    Euler-Bernoulli: the tip deflection under F is integral F (L - x)^2 / (E I(x)) dx with
    I = pi r(x)^4 / 4 and r(x) linear from R (base) to r (tip); the integral is 4 F L^3 / (3 pi E R^3 r).
    """
    return 3.0 * math.pi * young_pa * base_radius_m**3 * tip_radius_m / (4.0 * length_m**3)


def engaged_coefficients(flat: float, roughness_m: float, tip_radius_m: float, max_anisotropy: float,
                         tip_fraction: float) -> tuple[float, float, float]:
    """[forward, backward, sideways] coefficients of a sole of leaning bristles on a surface of
    peak-to-valley roughness ``roughness_m``, where flat silicone has the coefficient ``flat``.

    The sole touches with its bristle tips: they slide at ``tip_fraction`` of flat silicone's
    coefficient (adhesion-dominated rubber friction follows the real contact area, which the tips
    cut); forward, with the lean, that is all. Backward they also catch on asperities comparable
    to their radius: the engaged share phi = rho^2 / (1 + rho^2) with rho = roughness / tip radius
    (none on a smooth surface, all tips on a very rough one), and a fully engaged sole resists
    ``1 + max_anisotropy`` times the forward force. Sideways the tips catch half as often (they
    neither lean into nor away from the asperities).
    """
    rho2 = (roughness_m / tip_radius_m) ** 2
    phi = rho2 / (1.0 + rho2)
    tips = tip_fraction * flat
    return (tips, tips * (1.0 + max_anisotropy * phi), tips * (1.0 + 0.5 * max_anisotropy * phi))


@dataclass(frozen=True)
class SoleLaw:
    """The Maxwell-slip elements of one sole: stiffness ``k`` (N/m) and load share ``w`` of each, and the
    rate law of their tips.

    ``k`` sums to the sole's tangential stiffness; ``w`` sums to 1: the flat sole, every row touching. The sole's
    rows of ``row_bristles`` bristles each stand at ``rows_x_m`` (m along the crawl direction from the sole's
    centre); each row has elements of stiffness ``k / rows`` and load shares ``w`` of the row's load, and touches
    while its base is less than ``bristle_length_m`` (m) over the surface. ``damping_time_s``: the elements'
    Kelvin-Voigt retardation time (their damping is ``k_i`` times it). The tips slide at
    :func:`rate_coefficient`: ``rate`` is the relative rise of their coefficient per e-fold of slip speed,
    ``ref_speed_m_s`` the speed at which it is the surface's kinetic coefficient. The optional dwell peak
    (mu_ref = mu_k + dwell (mu_s - mu_k) theta / (theta + t_h), :func:`sole_step`): ``dwell`` (0: off), regained
    over ``heal_s`` (s) at rest and renewed over a slip of ``memory_m`` (m). ``held_slip_m_s``: tips slipping
    slower than this count as held.
    """

    k: np.ndarray
    w: np.ndarray
    rows_x_m: np.ndarray
    row_bristles: int
    bristle_length_m: float
    damping_time_s: float
    rate: float
    ref_speed_m_s: float
    dwell: float
    heal_s: float
    memory_m: float
    held_slip_m_s: float

    @classmethod
    def from_params(cls, params: Params) -> "SoleLaw":
        """The sole of ``params``: bristles of the body's silicone (``body.young_pa``, damped with its
        ``body.viscous_time_s``) in equal groups (``sole.elements``) whose share of the load spreads
        linearly by ``+-sole.load_spread`` about the mean (bristle heights differ, so tips carry unequal loads),
        in ``sole.rows`` rows evenly spaced over the ``feet.size_m`` sole (at the middles of equal strips)."""
        sole, body = params.sole, params.body
        n, rows = sole.elements, sole.rows
        k_total = sole.bristles * bristle_stiffness(body.young_pa, sole.bristle_length_m, sole.bristle_base_radius_m,
                                                    sole.bristle_tip_radius_m)
        share = 1.0 + sole.load_spread * (2.0 * (np.arange(n) + 0.5) / n - 1.0)
        rows_x = params.feet.size_m * ((np.arange(rows) + 0.5) / rows - 0.5)
        return cls(np.full(n, k_total / n), share / share.sum(), rows_x, sole.bristles // rows, sole.bristle_length_m,
                   body.viscous_time_s, sole.rate_per_decade / math.log(10.0), sole.reference_speed_m_s,
                   sole.dwell_peak, sole.dwell_heal_s, sole.slip_memory_m, params.contact.held_slip_m_s)

    def sliding_coefficient(self, mu_ref: float, speed_m_s: float) -> float:
        """Steady sliding coefficient at ``speed_m_s`` of tips whose coefficient at the reference speed is
        ``mu_ref`` (:func:`rate_coefficient`)."""
        return rate_coefficient(mu_ref, self.rate, speed_m_s, self.ref_speed_m_s)

    def rule(self) -> tuple[float, float, float, float, float, float, float]:
        """The scalars the C law takes (``SoleRule`` in ``sole_law.h``; :func:`rows_step`, :func:`sole_step`): rate
        per e-fold, reference speed (m/s), dwell peak, healing time (s), memory length (m), held slip speed (m/s),
        retardation time (s)."""
        return (self.rate, self.ref_speed_m_s, self.dwell, self.heal_s, self.memory_m, self.held_slip_m_s,
                self.damping_time_s)

    @property
    def stiffness_n_m(self) -> float:
        """Initial tangential stiffness of the flat sole, every row touching and all elements elastic (N/m)."""
        return float(self.k.sum())

    @property
    def row_k(self) -> np.ndarray:
        """Stiffness of one row's elements (N/m): the row's share of :attr:`k`."""
        return self.k / len(self.rows_x_m)

    def presliding_m(self, slip_force_n: float) -> float:
        """Displacement from rest at which the virgin curve reaches gross sliding (m)."""
        return float(np.max(self.w / self.k)) * slip_force_n

    def virgin_force(self, x_m: float, slip_force_n: float) -> float:
        """Force (N) the sole resists with after a monotonic displacement ``x_m`` from rest (closed form)."""
        return float(np.sum(np.minimum(self.k * abs(x_m), self.w * slip_force_n))) * math.copysign(1.0, x_m)

    def path_forces(self, x_m: np.ndarray, forward_limit_n: float, backward_limit_n: float) -> np.ndarray:
        """Force (N, + resisting forward motion) along a 1-D displacement path ``x_m`` from rest, quasi-static.

        The closed form of the elements along one axis: each element's force moves with k_i dx and is
        clipped to [-w_i backward_limit, w_i forward_limit]; the sum is the sole's force (virgin curve,
        Masing branches and minor loops alike).
        """
        f = np.zeros_like(self.k)
        out = np.empty(len(x_m))
        last = 0.0
        for j, x in enumerate(x_m):
            f = np.clip(f + self.k * (x - last), -self.w * backward_limit_n, self.w * forward_limit_n)
            out[j], last = f.sum(), x
        return out


# -- the law (C: inchworm_mj/plugin/src/sole_law.c, the "inchworm.sole" plugin's), through ctypes ------------------
def directional_coefficient(coeffs: tuple[float, float, float], ux: float, uy: float) -> float:
    """Friction coefficient for sliding along (ux, uy) (any length; zero gives the forward value): on the ellipse
    1 / mu^2 = cos^2 / mu_along^2 + sin^2 / mu_side^2 (``sole_directional_coefficient``)."""
    return _bind().directional_coefficient(_Triple(*coeffs), ux, uy)


def slip_speed(deflection_m: float, stiffness_n_m: float, scale_n: float, ratio: float, dt: float,
               ref_speed_m_s: float) -> float:
    """Slip speed s (m/s, >= 0) of an element dragged to ``deflection_m`` this step (backward Euler,
    ``sole_slip_speed``).

    The element's spring (``stiffness_n_m``) in series with its tips' rate law: after the step its force
    k (x - s dt) equals the tips' sliding force F_a asinh(s / (2 v_ref) e^c) (:func:`rate_coefficient` times
    the element's load: F_a = ``scale_n``, the force per e-fold of speed; c = ``ratio`` = mu_ref / A). In
    y = asinh(...) that is g(y) = F_a y + k dt v_ref (e^(y - c) - e^(-y - c)) - k x = 0, increasing and convex:
    Newton from an upper bound converges from above. A tip without load (F_a = 0) slides the whole deflection.
    """
    return _bind().slip_speed(deflection_m, stiffness_n_m, scale_n, ratio, dt, ref_speed_m_s)


def contact_age(age_s: float, slip_m: float, dt: float, memory_m: float) -> float:
    """Age (s) of a tip's contacts after a step ``dt`` (s) in which it slid ``slip_m`` (m) (``sole_contact_age``).

    The aging law d theta / dt = 1 - v theta / D_c (Ruina 1983), integrated exactly at the step's
    constant slip speed v = slip / dt: theta relaxes towards D_c / v over a slip of D_c; at rest it grows by dt.
    Only the optional dwell peak reads it.
    """
    return _bind().contact_age(age_s, slip_m, dt, memory_m)


def row_shares(heights_m: np.ndarray, length_m: float, shares: np.ndarray) -> int:
    """The rows' shares of the sole's normal load into ``shares`` from their bases' heights over the surface
    (``heights_m``, m; negative where the sole presses into it); returns how many rows touch (``sole_row_shares``).

    A row touches while its base stands less than a bristle length (``length_m``) over the surface. Its bristles
    then press on the surface by their compression L - h, each like the others (a Winkler bed of equal springs), so
    the touching rows share the load as (L - h_r) / sum (L - h): alike on a flat sole, more on the row nearest a
    tipped foot's edge, and nothing on a row as it lifts off (its share falls to 0 continuously)."""
    heights = np.ascontiguousarray(heights_m, dtype=np.float64)
    rows = len(heights)
    return _bind().row_shares(heights, rows, length_m, _array(shares, (rows,), "shares"))


def rows_step(z: np.ndarray, age: np.ndarray, k: np.ndarray, w: np.ndarray, static: tuple[float, float, float],
              kinetic: tuple[float, float, float], moves: np.ndarray, shares: np.ndarray, normal_n: float, dt: float,
              rule: tuple[float, ...], forces: np.ndarray) -> int:
    """One step ``dt`` (s) of a sole resolved in rows: ``z`` (rows x n x 2, m) and ``age`` (rows x n, s) in place
    (``sole_rows_step``).

    ``k``, ``w``: one row's elements (N/m, share of the row's load); ``moves`` (rows x 2, m): how far each row's base
    moved; ``shares``: each row's share of the normal load ``normal_n`` (N), :func:`row_shares`; ``rule``:
    :meth:`SoleLaw.rule`. A touching row steps its elements under its load (:func:`sole_step`). A lifted row
    (share 0) carries nothing: its bristles, free, spring back straight and their tips' contacts are broken, so it
    keeps no deflection and no contact age (z = 0, age = 0) and comes down on fresh contacts. Writes each row's force
    on the foot (N, x and y) to ``forces`` (rows x 2); returns how many elements' tips slip faster than the held
    slip speed.
    """
    k = np.ascontiguousarray(k, dtype=np.float64)
    n = len(k)
    w = _array(np.ascontiguousarray(w, dtype=np.float64), (n,), "w")
    shares = np.ascontiguousarray(shares, dtype=np.float64)
    rows = len(shares)
    moves = _array(np.ascontiguousarray(moves, dtype=np.float64), (rows, 2), "moves")
    return _bind().rows_step(_array(z, (rows, n, 2), "z"), _array(age, (rows, n), "age"), k, w, rows, n,
                             _Triple(*static), _Triple(*kinetic), moves, shares, normal_n, dt, _Rule(*rule),
                             _array(forces, (rows, 2), "forces"))


def sole_step(z: np.ndarray, age: np.ndarray, k: np.ndarray, w: np.ndarray, static: tuple[float, float, float],
              kinetic: tuple[float, float, float], dx: float, dy: float, normal_n: float, dt: float,
              rule: tuple[float, ...]) -> tuple[float, float, int]:
    """Move the contact point of a one-row sole by (dx, dy) (m) over ``dt`` (s): update the element deflections
    ``z`` (n x 2, m) and their tips' contact ages ``age`` (n, s) in place (:func:`rows_step` of one row that carries
    all of ``normal_n``).

    Each element: elastic predictor z + d, then its tips slip back along it at the speed their rate law
    gives the element's force (:func:`slip_speed`, backward Euler; the coefficient of the drag direction u
    at the reference speed, at the age the step starts with: mu_k + dwell (mu_s - mu_k) theta / (theta + t_h));
    the distance they slide ages them (:func:`contact_age`). Returns the force on the foot (N),
    ``-sum k_i (z_i + tau / dt dz_i)`` (springs and their Kelvin-Voigt damping), and how many elements' tips slip
    faster than the held slip speed.
    """
    n = len(k)
    forces = np.empty((1, 2))
    sliding = rows_step(_array(z, (n, 2), "z").reshape(1, n, 2), _array(age, (n,), "age").reshape(1, n), k, w,
                        static, kinetic, np.array([[dx, dy]], dtype=np.float64), np.ones(1), normal_n, dt, rule,
                        forces)
    return float(forces[0, 0]), float(forces[0, 1]), sliding
