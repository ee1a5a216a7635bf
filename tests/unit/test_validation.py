"""Shared boundary checks: each message says what was expected, what arrived, and the fix."""

from __future__ import annotations

import numpy as np
import pytest

from honed import DegenerateError, HonedWarning, InputError
from honed._validation import (
    as_array,
    as_points,
    as_rng,
    check_choice,
    check_finite,
    check_positive,
    require_count,
    warn,
)


def test_as_points_accepts_lists_and_returns_float() -> None:
    points = as_points([[0, 0], [1, 2]], dim=2, min_count=2)
    assert points.dtype == np.float64
    assert points.shape == (2, 2)


def test_as_points_rejects_wrong_rank() -> None:
    with pytest.raises(InputError, match=r"points must be an \(n, d\) array .* got shape \(3,\)"):
        as_points([1.0, 2.0, 3.0])


def test_as_points_rejects_wrong_dimension() -> None:
    with pytest.raises(InputError, match="must have 2 or 3 columns .* got 4"):
        as_points(np.zeros((5, 4)), dim=(2, 3))


def test_as_points_names_first_non_finite_entry() -> None:
    data = np.zeros((4, 3))
    data[2, 1] = np.nan
    data[3, 0] = np.inf
    with pytest.raises(
        InputError, match=r"2 non-finite value\(s\), the first \(NaN\) at index \(2, 1\)"
    ):
        as_points(data, dim=3)


def test_as_points_too_few_is_degenerate() -> None:
    with pytest.raises(DegenerateError, match="need at least 3 points for a circle fit; got 2"):
        as_points(np.zeros((2, 2)), dim=2, min_count=3, feature="circle fit")


def test_as_array_non_numeric() -> None:
    with pytest.raises(InputError, match="gamma must be numeric"):
        as_array(["a", "b"], name="gamma")


def test_as_array_ndim() -> None:
    with pytest.raises(InputError, match=r"gamma must be a 1-D array; got 2-D with shape \(2, 1\)"):
        as_array([[1.0], [2.0]], name="gamma", ndim=1)


def test_as_array_allows_non_finite_when_asked() -> None:
    values = as_array([1.0, np.nan], name="z", finite=False)
    assert np.isnan(values[1])


def test_check_finite_infinite_kind() -> None:
    with pytest.raises(InputError, match=r"the first \(infinite\) at index 1"):
        check_finite(np.array([0.0, np.inf]), name="z")


def test_require_count() -> None:
    require_count(3, 3, what="facets")
    with pytest.raises(DegenerateError, match="need at least 3 facets; got 2"):
        require_count(2, 3, what="facets")


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_check_positive_rejects(bad: float) -> None:
    with pytest.raises(InputError, match="tip radius must be a positive finite number mm"):
        check_positive(bad, name="tip radius", unit="mm")


def test_check_positive_non_number() -> None:
    with pytest.raises(InputError, match="must be a number; got 'x'"):
        check_positive("x", name="tip radius")  # type: ignore[arg-type]
    assert check_positive(2, name="r") == 2.0


def test_check_choice_lists_valid_options() -> None:
    assert check_choice("kasa", ("kasa", "taubin"), name="method") == "kasa"
    with pytest.raises(
        InputError, match="method='ksa' is not supported; choose one of 'kasa', 'taubin'"
    ):
        check_choice("ksa", ("kasa", "taubin"), name="method")


def test_as_rng_variants() -> None:
    gen = np.random.default_rng(1)
    assert as_rng(gen) is gen
    assert as_rng(5).integers(1000) == np.random.default_rng(5).integers(1000)
    assert isinstance(as_rng(None), np.random.Generator)
    with pytest.raises(
        InputError, match="rng must be a numpy Generator, an integer seed or None; got str"
    ):
        as_rng("seed")  # type: ignore[arg-type]


def test_warn_returns_message() -> None:
    with pytest.warns(HonedWarning, match="short arc"):
        assert warn("short arc") == "short arc"
