"""Is a new observation consistent with the ones before it? Prediction intervals per quantity.

A control chart's limits from a handful of baseline values are themselves uncertain: with
limits from 2 earlier values, an individuals chart with the Western Electric rules flags a new
value of the same normal process about one time in five (simulated: 22 %; 8 % with 5 earlier
values, 3.3 % with 20), and a probe calibration is judged on eight quantities at once.  To judge one new observation against its history when it is
recorded, the right test is the prediction interval of one new value from a normal sample of
n earlier values (Hahn & Meeker 1991, Sec. 4.6),

    x̄ ± t_{1−α/(2m)}(n − 1) · s · √(1 + 1/n),

with Bonferroni's correction over the m quantities judged together: the probability that a
new observation from the same process falls outside any of the intervals is at most α, for
any n ≥ 2.  Few baseline values give wide intervals (with 3 earlier values and m = 8 the half
width is 32.6 s), so only a real shift is flagged until the history grows.

References
----------
Hahn, G. J., Meeker, W. Q. (1991). Statistical Intervals: A Guide for Practitioners. Wiley.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from honed._results import Result
from honed.errors import InputError

__all__ = ["NewValue", "NewValueCheck", "check_new_values"]


@dataclass(frozen=True, slots=True, kw_only=True)
class NewValue(Result):
    """One quantity: the new value against the prediction interval of its baseline.

    Attributes
    ----------
    quantity : str
    value : float
        The new observation.
    mean, sd : float
        Mean and standard deviation (n − 1) of the baseline values.
    n_baseline : int
    half_width : float
        t_{1−α/(2m)}(n − 1) · s · √(1 + 1/n); NaN when the quantity was not judged.
    outside : bool
        ``|value − mean| > half_width``.
    note : str
        Why a quantity was not judged (fewer than 2 baseline values, no spread).
    """

    quantity: str
    value: float
    mean: float
    sd: float
    n_baseline: int
    half_width: float
    outside: bool
    note: str = ""


@dataclass(frozen=True, slots=True, kw_only=True)
class NewValueCheck(Result):
    """The quantities of one new observation against their baselines (Bonferroni over them).

    Attributes
    ----------
    values : tuple of NewValue
    alpha : float
        Family-wise false-alarm rate.
    comparisons : int
        m, the quantities judged (the Bonferroni divisor).
    """

    values: tuple[NewValue, ...]
    alpha: float
    comparisons: int

    _units: ClassVar[dict[str, str]] = {"alpha": "1"}

    @property
    def outside(self) -> tuple[NewValue, ...]:
        """The quantities whose new value lies outside its prediction interval."""
        return tuple(v for v in self.values if v.outside)


def check_new_values(
    baseline: Mapping[str, ArrayLike],
    new: Mapping[str, float],
    *,
    alpha: float = 0.01,
) -> NewValueCheck:
    """Judge a new observation of several quantities against the observations before it.

    Parameters
    ----------
    baseline : mapping of str to array-like
        Per quantity, the earlier values (non-finite values are left out).
    new : mapping of str to float
        Per quantity, the new value; quantities missing here or not finite are not judged.
    alpha : float
        Family-wise false-alarm rate over the quantities judged (0 < alpha < 1).

    Returns
    -------
    NewValueCheck

    Examples
    --------
    >>> check = check_new_values({"t_x": [1.0, 2.0, 3.0]}, {"t_x": 14.0})
    >>> v = check.values[0]
    >>> round(v.half_width, 3), v.outside  # t_0.995(2) = 9.925, times 1 * sqrt(4/3)
    (11.46, True)
    """
    from scipy.special import stdtrit

    if not 0.0 < float(alpha) < 1.0:
        raise InputError(f"alpha must be between 0 and 1; got {alpha!r}")
    prepared = []
    for name, values in baseline.items():
        base = np.asarray(values, dtype=float).ravel()
        base = base[np.isfinite(base)]
        value = float(new.get(name, math.nan))
        note = ""
        if not math.isfinite(value):
            note = "no new value"
        elif base.size < 2:
            note = "fewer than 2 baseline values"
        elif float(np.ptp(base)) == 0.0:
            note = "all baseline values equal"
        prepared.append((str(name), base, value, note))
    m = sum(1 for *_, note in prepared if not note)
    out = []
    for name, base, value, note in prepared:
        n = int(base.size)
        mean = float(base.mean()) if n else math.nan
        sd = float(base.std(ddof=1)) if n >= 2 else math.nan
        if note:
            half = math.nan
        else:
            t = float(stdtrit(n - 1, 1.0 - float(alpha) / (2 * m)))
            half = t * sd * math.sqrt(1.0 + 1.0 / n)
        out.append(
            NewValue(
                quantity=name,
                value=value,
                mean=mean,
                sd=sd,
                n_baseline=n,
                half_width=half,
                outside=bool(not note and abs(value - mean) > half),
                note=note,
            )
        )
    return NewValueCheck(values=tuple(out), alpha=float(alpha), comparisons=m)
