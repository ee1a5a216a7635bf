"""Reduced-size guards of the simulation studies recorded in docs/probe.md (issue 14).

The full studies (2000 and 1000 trials) are run by ``python -m honed.probe.studies``; these
seeded guards fail when a reported uncertainty stops covering the truth or the outlier test
stops finding planted outliers.
"""

from __future__ import annotations

import pytest

from honed.errors import InputError
from honed.probe.studies import (
    format_coverage_table,
    format_outlier_table,
    main,
    run_coverage_study,
    run_outlier_study,
)
from tests.tolerances import (
    PROBE_COVERAGE_GUARD_ATOL,
    PROBE_FALSE_ALARM_MAX,
    PROBE_OUTLIER_DETECTION_MIN,
    PROBE_OUTLIER_SHIFT_P95,
)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("mode", "loss", "trials"),
    [
        ("polyhedron", "linear", 300),
        ("polyhedron", "tukey", 200),
        ("sphere", "linear", 200),
        ("sphere", "huber", 100),
        ("unknown-planes", "linear", 200),
    ],
)
def test_coverage_guard(mode, loss, trials):
    study = run_coverage_study(mode, trials=trials, loss=loss, seed=1)
    assert abs(study.pooled - 0.95) <= PROBE_COVERAGE_GUARD_ATOL, format_coverage_table([study])


@pytest.mark.slow
@pytest.mark.parametrize(
    ("mode", "loss", "trials"),
    [("polyhedron", "tukey", 150), ("sphere", "huber", 80), ("unknown-planes", "tukey", 20)],
)
def test_outlier_guard(mode, loss, trials):
    s = run_outlier_study(mode, trials=trials, loss=loss, fraction=0.05, seed=1)
    table = format_outlier_table([s])
    assert s.detection_rate >= PROBE_OUTLIER_DETECTION_MIN, table
    assert s.false_alarm_rate <= PROBE_FALSE_ALARM_MAX + 1.0 / trials, table
    assert s.shift_p95 <= PROBE_OUTLIER_SHIFT_P95, table


def test_least_squares_is_moved_by_the_same_outliers():
    # The contrast that makes the robust guard meaningful: the same readings and outliers.
    ls = run_outlier_study("polyhedron", trials=30, loss="linear", fraction=0.05, seed=2)
    robust = run_outlier_study("polyhedron", trials=30, loss="tukey", fraction=0.05, seed=2)
    assert ls.shift_median > 3 * robust.shift_median


def test_study_errors(capsys):
    with pytest.raises(InputError, match=r"trials must be an integer in 1..100000"):
        run_coverage_study("sphere", trials=0)
    with pytest.raises(InputError, match=r"mode='cube' is not supported"):
        run_outlier_study("cube")
    with pytest.raises(InputError, match=r"size_sigma must be \(low, high\)"):
        run_outlier_study("sphere", size_sigma=(5.0, 1.0))
    with pytest.raises(InputError, match=r"level must be in \(0, 1\)"):
        run_coverage_study("sphere", trials=1, level=1.5)
    assert main(["coverage", "--trials", "0", "--mode", "sphere"]) == 1
    assert "trials must be an integer" in capsys.readouterr().err
    assert main(["coverage", "--trials", "3", "--mode", "polyhedron", "--loss", "linear"]) == 0
    assert "polyhedron" in capsys.readouterr().out
