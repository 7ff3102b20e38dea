"""Airfoil polar of the blade-element kernel (numba): NACA 0012 class, any angle of attack."""
from __future__ import annotations

import math

from numba import njit

__all__ = ["airfoil"]


@njit(cache=True, error_model="numpy")
def airfoil(alpha, a, a_st, blend, cd0, cd1, cd2):
    """NACA 0012-class polar: (c_l, c_d) at angle of attack alpha [rad] (any value).

    Linear lift to the stall angle, then a linear blend over ``blend`` to the flat plate
    ``c_l = 2 sin a cos a``, ``c_d = 2 sin^2 a``; attached drag ``cd0 + cd1 |a| + cd2 a^2``."""
    al = alpha
    if al > math.pi or al < -math.pi:        # wrap to [-pi, pi]
        al = math.atan2(math.sin(alpha), math.cos(alpha))
    x = abs(al)
    sg = 1.0 if al >= 0.0 else -1.0
    if x > 0.5 * math.pi:                  # reversed flow: symmetric airfoil seen backwards
        x = math.pi - x
        sg = -sg
    cd_att = cd0 + cd1 * x + cd2 * x * x
    if x <= a_st:
        return sg * a * x, cd_att
    cl_fp = 2.0 * math.sin(x) * math.cos(x)
    cd_fp = 2.0 * math.sin(x) ** 2
    t = min(1.0, (x - a_st) / blend)
    cl = (1.0 - t) * a * a_st + t * cl_fp
    cd_st = cd0 + cd1 * a_st + cd2 * a_st * a_st
    cd = (1.0 - t) * cd_st + t * max(cd_fp, cd_st)
    return sg * cl, cd
