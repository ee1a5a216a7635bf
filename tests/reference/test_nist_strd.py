"""NIST StRD linear regression: honed's fits against certified values and numpy.linalg.lstsq.

Truth: the certified coefficients and standard deviations printed in NIST's files (checked here
against an exact rational least-squares solution of the printed data), or, where NIST's files
are not beside the repository, the exact solution itself (``tests/reference/nist_strd.py``
explains which sets run where; ``docs/doe-numerics.md`` has the table).
"""

from __future__ import annotations

from decimal import Decimal

import pytest

from tests import tolerances as tol
from tests.reference import nist_strd as strd

SETS = strd.available_sets()
IDS = [s.name for s in SETS]


@pytest.mark.parametrize(
    "s", [s for s in SETS if s.source.startswith("NIST")], ids=lambda s: s.name
)
def test_certified_values_are_the_exact_least_squares_solution(s) -> None:
    # NIST's certified values (15 digits) against least squares in exact rational arithmetic.
    beta, sd = strd.exact_solution(s)
    for b, c in zip(beta, s.coef, strict=True):
        exact = Decimal(b.numerator) / Decimal(b.denominator)
        assert (
            abs(exact - Decimal(c))
            <= Decimal(tol.STRD_CERTIFIED_RTOL) * abs(exact) + Decimal("1e-300")
            or c == 0
            and exact == 0
        )
    for v, c in zip(sd, s.sd, strict=True):
        assert abs(v - Decimal(c)) <= Decimal(tol.STRD_CERTIFIED_RTOL) * abs(v)


@pytest.fixture(scope="module")
def table():
    return strd.lre_table(SETS)


def test_every_set_is_available_as_known_truth() -> None:
    # At least the sets the test environment ships (Norris, Longley, Wampler1-2, FilipLike) or
    # NIST's nine files run in CI.
    assert {"Norris", "Longley", "Wampler1", "Wampler2"} <= set(IDS)
    assert {"Filip", "FilipLike"} & set(IDS)


@pytest.mark.parametrize("coding", ["raw", "coded"])
def test_honed_keeps_at_least_the_digits_of_numpy_lstsq(table, coding) -> None:
    for row in table:
        for what in ("coef", "SE"):
            ours = row[f"honed {coding} {what}"]
            theirs = row[f"numpy {coding} {what}"]
            assert ours >= min(theirs, tol.STRD_LRE_FLOOR), (row["set"], row["term"], what)


def test_honed_precision_does_not_depend_on_the_coding(table) -> None:
    # Issue 12: with inv(X'X), Longley kept 10.9 digits coded but 6.8 raw.
    for row in table:
        for who in ("raw", "coded"):
            for what in ("coef", "SE"):
                assert row[f"honed {who} {what}"] >= tol.STRD_HONED_MIN_LRE, (
                    row["set"],
                    row["term"],
                )


def test_filip_tenth_degree_polynomial(table) -> None:
    # NIST's Filip.dat where it is beside the repository, else the Filip-conditioned generated
    # set (same size, x range, polynomial and raw condition number ~1e15; exact truth), on
    # which numpy.linalg.lstsq on the raw matrix keeps 0 digits, as on Filip itself.
    rows = [r for r in table if r["set"] in ("Filip", "FilipLike")]
    assert len(rows) == 11
    for r in rows:
        for key in ("honed raw coef", "honed coded coef", "honed raw SE", "honed coded SE"):
            assert r[key] >= tol.STRD_FILIP_MIN_LRE, (r["term"], key)
