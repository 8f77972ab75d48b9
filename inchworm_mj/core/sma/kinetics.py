"""Phase kinetics in incremental form: Tanaka (exponential, paper eqs. 8-15) or Liang-Rogers (cosine).

The step of the kinetics is the C law's (``sma_transform`` in ``inchworm_mj/plugin/src/sma_law.c``, called as
:meth:`inchworm_mj.core.sma.model.SmaModel.transform`); this module keeps the closed forms that analysis code
reads (the branch shape, the bands' progress at a state) and the initial fraction.

Both laws are one branch shape h(u): the share of the parent phase left after a part u in [0, 1]
of the stress-shifted transformation band has been crossed, h(0) = 1. Heating through
[A_s, A_f] (u = (T_eff - A_s) / (A_f - A_s)) from the branch's front u_f to u multiplies xi by
h(u) / h(u_f); cooling through [M_f, M_s] (u = (M_s - T_eff) / (M_s - M_f)) multiplies 1 - xi by
the same ratio. T_eff = T - sigma/C is the stress-shifted temperature (eq. 11), so b = a / C of
eqs. 12-13 is built in.

The state carries each branch's front (the furthest progress reached, :meth:`SmaModel.transform`), so
the kinetics restart from whatever fraction was reached when the temperature reverses, the same
as storing the fraction at each reversal (xi = xi_rev h(u) / h(u_rev)), and re-crossing a part
of a band already crossed transforms nothing: xi never jumps, stays in [0, 1], does not change
outside the bands, is monotone on a monotone temperature path, and does not ratchet under a
wandering temperature (re-applying the branch law from the current fraction at every step would).

- Tanaka: h(u) = 0.01^u, i.e. xi = exp[a_A (A_s - T) + b_A sigma] with a_A = ln(0.01) / (A_s - A_f);
  a full heating pass takes xi from 1 to 0.01, a full cooling pass 1 - xi from 1 to 0.01 (eq. 15).
- Liang-Rogers (1990): h(u) = (1 + cos(pi u)) / 2, i.e. xi = xi_0 / 2 [cos(a_A (T - A_s) - b_A sigma) + 1]
  with a_A = pi / (A_f - A_s); a full pass reaches 0 or 1 exactly.
"""

from __future__ import annotations

import math
from inchworm_mj.core.params import SpringParams

LN_001 = math.log(0.01)
INITIAL_MARTENSITE = 0.99  # eq. 15: a full cooling pass leaves 1 - xi = 0.01, so a cold spring starts at 0.99


def branch_shape(law: str, u: float) -> float:
    """h(u): share of the parent phase left after a part u in [0, 1] of the band."""
    if law == "tanaka":
        return math.exp(LN_001 * u)
    return 0.5 * (1.0 + math.cos(math.pi * u))


def heating_progress(spring: SpringParams, temp_k: float, stress_pa: float) -> float:
    """u of the spring's heating band (its stress-free A_s, A_f and C_A) at this state, clipped to [0, 1]."""
    t_eff = temp_k - stress_pa / spring.stress_coeff_austenite_pa_k
    u = (t_eff - spring.austenite_start_k) / (spring.austenite_finish_k - spring.austenite_start_k)
    return min(1.0, max(0.0, u))


def cooling_progress(spring: SpringParams, temp_k: float, stress_pa: float) -> float:
    """u of the spring's cooling band (its stress-free M_s, M_f and C_M) at this state, clipped to [0, 1]."""
    t_eff = temp_k - stress_pa / spring.stress_coeff_martensite_pa_k
    u = (spring.martensite_start_k - t_eff) / (spring.martensite_start_k - spring.martensite_finish_k)
    return min(1.0, max(0.0, u))
