"""Machining helpers of Subhas et al. (2000): metal removal rate and its limits.

References
----------
Subhas, B. K. et al. (2000). J. Manuf. Sci. Eng. PII S1087-1357(00)01704-4.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from honed._validation import as_array, check_positive
from honed.errors import InputError

__all__ = ["maximum_removal_rate", "metal_removal_rate", "minimum_removal_rate"]


def metal_removal_rate(speed: ArrayLike, feed: ArrayLike, depth: ArrayLike) -> NDArray[np.float64]:
    """Metal removal rate ``MRR = 1000 v f d``, Eq. (1).

    Parameters
    ----------
    speed : array_like
        Cutting speed v [m/min].
    feed : array_like
        Feed f [mm/rev].
    depth : array_like
        Depth of cut d [mm].

    Returns
    -------
    ndarray
        MRR [mm³/min].

    Examples
    --------
    >>> float(metal_removal_rate(10.0, 0.04, 0.5))
    200.0
    """
    v = as_array(speed, name="speed")
    f = as_array(feed, name="feed")
    d = as_array(depth, name="depth")
    if np.any(v < 0) or np.any(f < 0) or np.any(d < 0):
        raise InputError("speed, feed and depth of cut must be >= 0 for a removal rate")
    return 1000.0 * v * f * d  # Eq. (1)


def minimum_removal_rate(speed_min: float, feed_min: float, depth_min: float) -> float:
    """``MRR_min = 1000 v_min f_min d_min``, Eq. (14) [mm³/min].

    Examples
    --------
    >>> minimum_removal_rate(10, 0.04, 0.25)
    100.0
    """
    v = check_positive(speed_min, name="speed_min", unit="m/min")
    f = check_positive(feed_min, name="feed_min", unit="mm/rev")
    d = check_positive(depth_min, name="depth_min", unit="mm")
    return 1000.0 * v * f * d  # Eq. (14)


def maximum_removal_rate(
    power: float = 7500.0,
    *,
    specific_power: float = 1.03,
    efficiency: float = 0.7,
    chip_thickness_factor: float = 1.2,
    rake_factor: float = 1.2,
) -> float:
    """Largest removal rate the machine's power allows, Eq. (15).

    ``MRR_max = P_m E / (1.25 p C_t C_r)``; the defaults are the paper's HMT H-26 lathe values.

    Parameters
    ----------
    power : float
        Lathe motor power P_m [W].
    specific_power : float
        Power per unit removal rate p [W/(mm³/min)].
    efficiency : float
        Drive efficiency E [-], in (0, 1].
    chip_thickness_factor, rake_factor : float
        Correction factors C_t and C_r [-].

    Returns
    -------
    float
        MRR_max [mm³/min].

    Examples
    --------
    >>> round(maximum_removal_rate(), 1)
    2831.7
    """
    pm = check_positive(power, name="power", unit="W")
    p = check_positive(specific_power, name="specific_power", unit="W/(mm^3/min)")
    e = check_positive(efficiency, name="efficiency")
    if e > 1.0:
        raise InputError(f"efficiency must be in (0, 1]; got {efficiency!r}")
    ct = check_positive(chip_thickness_factor, name="chip_thickness_factor")
    cr = check_positive(rake_factor, name="rake_factor")
    return pm * e / (1.25 * p * ct * cr)  # Eq. (15)
