"""honed.doe.expressions: whitelist parser (never eval) and exact polynomials."""

from __future__ import annotations

import numpy as np
import pytest

from honed.doe.expressions import Polynomial, format_monomial, parse_expression
from honed.errors import InputError

NAMES = ["v", "f", "d"]


def test_polynomial_expansion_and_evaluation() -> None:
    e = parse_expression("(v + 2*f)^2 / 4 - 3*v*f*d + 7", NAMES)
    assert e.polynomial is not None
    assert e.polynomial.coefficients_by_name() == pytest.approx(
        {"Intercept": 7.0, "v^2": 0.25, "v:f": 1.0, "f^2": 1.0, "v:f:d": -3.0}
    )
    x = np.array([[1.0, 2.0, 3.0], [0.5, -1.0, 2.0]])
    expected = (x[:, 0] + 2 * x[:, 1]) ** 2 / 4 - 3 * x[:, 0] * x[:, 1] * x[:, 2] + 7
    np.testing.assert_allclose(e(x), expected)


def test_power_binds_tighter_than_products() -> None:
    # ^ is read as ** (not Python's xor, which binds looser than *).
    e = parse_expression("2*v^2", NAMES)
    assert e.polynomial.coefficients_by_name() == {"v^2": 2.0}


def test_functions_fall_back_to_an_expression_tree() -> None:
    e = parse_expression("exp(-v) + sqrt(f) * pi - abs(d) / v", NAMES)
    assert e.polynomial is None
    x = np.array([[1.0, 4.0, -2.0]])
    np.testing.assert_allclose(e(x), np.exp(-1) + 2 * np.pi - 2.0)
    assert parse_expression("v**0.5", NAMES).polynomial is None
    assert parse_expression("3", NAMES)(np.zeros((2, 3))).tolist() == [3.0, 3.0]


def test_polynomial_algebra() -> None:
    v = Polynomial.variable("v", NAMES)
    p = 3 - v * 2 + v**2
    assert p.degree == 2
    assert (p - p).terms == {}
    assert "v**2" in p.to_string()
    assert format_monomial((0, 2, 1), NAMES) == "f^2:d"
    assert repr(v).startswith("Polynomial(")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "is empty"),
        ("v +* f", "not a valid expression"),
        ("vv + f", "unknown name 'vv' \\(did you mean 'v'\\?\\)"),
        ("__import__('os')", "calls '__import__', which is not allowed"),
        ("v.real", "contains Attribute, which is not allowed"),
        ("f[0]", "contains Subscript"),
        ("v if f else d", "contains IfExp"),
        ("exp(v, f)", "with 2 argument\\(s\\)"),
        ("v % 2", "uses the operator Mod"),
        ("'a' + v", "only numbers are allowed"),
        ("True * v", "only numbers are allowed"),
        ("not v", "only unary minus and plus"),
        ("lambda: 1", "contains Lambda"),
        ("(lambda x: x)(v)", "which is not allowed"),
    ],
)
def test_whitelist_errors(text: str, message: str) -> None:
    with pytest.raises(InputError, match=message):
        parse_expression(text, NAMES, what="equation of T")
