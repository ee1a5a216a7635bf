"""A new observation against the prediction interval of the ones before it (honed.spc.prediction).

Truths: the interval by hand from Student's t (Hahn & Meeker 1991, Sec. 4.6), and the
family-wise false-alarm rate by simulation of an in-control process, which the control chart's
run rules with a short baseline miss by an order of magnitude.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy import stats

from honed.errors import InputError
from honed.spc.prediction import check_new_values


def test_the_interval_by_hand() -> None:
    # baseline 1, 2, 3: mean 2, s 1, n 3; m = 2 quantities judged (the third has no spread)
    check = check_new_values(
        {"a": [1.0, 2.0, 3.0], "b": [5.0, 5.0, 5.0], "c": [0.0, 1.0, 2.0]},
        {"a": 14.0, "b": 9.0, "c": 1.0},
        alpha=0.05,
    )
    t = stats.t.ppf(1 - 0.05 / 4, 2)
    a, b, c = check.values
    assert check.comparisons == 2
    assert a.half_width == pytest.approx(t * 1.0 * math.sqrt(4 / 3), rel=1e-12)
    assert a.outside == (12.0 > a.half_width) and a.outside  # 14 - 2 = 12 > 9.44
    assert not b.outside and b.note == "all baseline values equal" and math.isnan(b.half_width)
    assert not c.outside
    assert [v.quantity for v in check.outside] == ["a"]


def test_missing_and_short_baselines_are_not_judged() -> None:
    check = check_new_values({"a": [1.0], "b": [1.0, np.nan, 2.0], "c": [1.0, 2.0]}, {"b": 1.5})
    notes = {v.quantity: v.note for v in check.values}
    assert notes == {"a": "no new value", "b": "", "c": "no new value"}
    assert check.comparisons == 1 and check.values[1].n_baseline == 2
    with pytest.raises(InputError, match="alpha must be between 0 and 1; got 1.5"):
        check_new_values({"a": [1.0, 2.0]}, {"a": 1.0}, alpha=1.5)


@pytest.mark.parametrize("n", [2, 3, 20])
def test_family_wise_false_alarm_rate_is_at_most_alpha(n: int) -> None:
    # 8 independent in-control quantities, alpha = 0.01: the Bonferroni bound holds for any
    # baseline size (expected rate 1 - (1 - 0.01/8)^8 = 0.00997).  3000 simulated records give
    # a binomial standard error of 0.0018; the limit 0.017 is four of those above 0.01.
    rng = np.random.default_rng(n)
    names = [f"q{k}" for k in range(8)]
    alarms = 0
    for _ in range(3000):
        data = rng.standard_normal((8, n + 1))
        check = check_new_values(
            dict(zip(names, data[:, :n], strict=True)),
            dict(zip(names, data[:, n], strict=True)),
            alpha=0.01,
        )
        alarms += bool(check.outside)
    assert alarms / 3000 < 0.017


def test_the_run_rules_of_a_short_baseline_alarm_far_more_often() -> None:
    # Why the store does not warn by the chart's rules when a calibration is recorded: with
    # limits from 2 earlier values, Western Electric flags a new in-control value about one
    # time in five per quantity (22 % measured over 600; here > 10 % over 400, far from 1 %).
    from honed.spc.charts import chart_individuals

    rng = np.random.default_rng(5)
    hits = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(400):
            v = rng.standard_normal(3)
            phase1 = chart_individuals(v[:2], rules="western-electric")
            chart = chart_individuals(
                v, standard=(phase1.location.center, phase1.sigma_within), rules="western-electric"
            )
            hits += any(3 in x.points for x in chart.violations)
    assert hits / 400 > 0.10
