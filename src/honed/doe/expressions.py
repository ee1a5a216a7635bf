"""Response equations: exact polynomials and a whitelist expression parser (never ``eval``).

Response equations such as Eq. (6) of Subhas et al. (2000),
``T = 14.3911 - 0.2039 v - 30.9241 f + 0.1052 alpha + 1.1720 r + 0.5473 v f``, arrive as text
in optimization specs.  :func:`parse_expression` reads them with :mod:`ast` and accepts only
numbers, the given variable names, ``+ - * / **`` (``^`` is read as ``**``), unary minus,
parentheses and the functions in :data:`FUNCTIONS`.  Polynomial expressions are expanded
exactly into a :class:`Polynomial` (fast vectorized evaluation: the optimizer evaluates
thousands of points per call); anything else becomes a vectorized expression tree.
"""

from __future__ import annotations

import ast
import difflib
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from honed.errors import InputError

__all__ = [
    "FUNCTIONS",
    "Expression",
    "Polynomial",
    "format_monomial",
    "parse_expression",
]

FloatArray = NDArray[np.float64]

#: Functions an equation may call (all element-wise on numpy arrays).
FUNCTIONS: dict[str, Callable[[FloatArray], FloatArray]] = {
    "exp": np.exp,
    "log": np.log,
    "log10": np.log10,
    "sqrt": np.sqrt,
    "abs": np.abs,
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
}
#: Named constants an equation may use.
CONSTANTS: dict[str, float] = {"pi": math.pi, "e": math.e}

Monomial = tuple[int, ...]


def format_monomial(exponents: Sequence[int], names: Sequence[str]) -> str:
    """Name a monomial the way fit results do: ``Intercept``, ``v``, ``v:f``, ``v^2``.

    Examples
    --------
    >>> format_monomial((1, 0, 2), ("v", "f", "d"))
    'v:d^2'
    >>> format_monomial((0, 0, 0), ("v", "f", "d"))
    'Intercept'
    """
    parts = [
        name if power == 1 else f"{name}^{power}"
        for name, power in zip(names, exponents, strict=True)
        if power
    ]
    return ":".join(parts) if parts else "Intercept"


class Polynomial:
    """A polynomial in named variables, stored as exponent rows and coefficients.

    Parameters
    ----------
    names : sequence of str
        Variable names (the order of the columns of the points passed to :meth:`evaluate`).
    terms : mapping of exponent tuple to float
        Coefficient of each monomial; zero coefficients are dropped.

    Examples
    --------
    >>> x = Polynomial.variable("x", ("x", "y"))
    >>> y = Polynomial.variable("y", ("x", "y"))
    >>> p = (2 * x + 1) * (y - 3)
    >>> p.evaluate([[1.0, 4.0]])
    array([3.])
    >>> p.coefficients_by_name()
    {'Intercept': -3.0, 'x': -6.0, 'y': 1.0, 'x:y': 2.0}
    """

    __slots__ = ("_coefs", "_exps", "names", "terms")

    def __init__(self, names: Sequence[str], terms: Mapping[Monomial, float]) -> None:
        self.names = tuple(names)
        kept = {tuple(int(e) for e in k): float(c) for k, c in terms.items() if c != 0.0}
        self.terms: dict[Monomial, float] = dict(
            sorted(kept.items(), key=lambda kv: (sum(kv[0]), [-e for e in kv[0]]))
        )
        self._exps = np.array(list(self.terms) or [(0,) * len(self.names)], dtype=np.int64)
        self._coefs = np.array(list(self.terms.values()) or [0.0], dtype=float)

    @classmethod
    def constant(cls, value: float, names: Sequence[str]) -> Polynomial:
        return cls(names, {(0,) * len(names): float(value)})

    @classmethod
    def variable(cls, name: str, names: Sequence[str]) -> Polynomial:
        exps = [0] * len(names)
        exps[list(names).index(name)] = 1
        return cls(names, {tuple(exps): 1.0})

    @property
    def degree(self) -> int:
        return max((sum(k) for k in self.terms), default=0)

    def coefficients_by_name(self) -> dict[str, float]:
        """Coefficients keyed by monomial name (``Intercept``, ``v``, ``v:f``, ``v^2``)."""
        return {format_monomial(k, self.names): c for k, c in self.terms.items()}

    def evaluate(self, points: ArrayLike) -> FloatArray:
        """Evaluate at ``points`` of shape ``(n, k)`` (columns in the order of ``names``)."""
        x = np.atleast_2d(np.asarray(points, dtype=float))
        out = np.zeros(x.shape[0])
        for exps, coef in zip(self._exps, self._coefs, strict=True):
            term = np.full(x.shape[0], coef)
            for j, power in enumerate(exps):
                if power == 1:
                    term = term * x[:, j]
                elif power > 1:
                    term = term * x[:, j] ** power
            out += term
        return out

    __call__ = evaluate

    def _coerce(self, other: Polynomial | float) -> Polynomial:
        if isinstance(other, Polynomial):
            return other
        return Polynomial.constant(float(other), self.names)

    def __add__(self, other: Polynomial | float) -> Polynomial:
        other = self._coerce(other)
        terms = dict(self.terms)
        for k, c in other.terms.items():
            terms[k] = terms.get(k, 0.0) + c
        return Polynomial(self.names, terms)

    __radd__ = __add__

    def __neg__(self) -> Polynomial:
        return Polynomial(self.names, {k: -c for k, c in self.terms.items()})

    def __sub__(self, other: Polynomial | float) -> Polynomial:
        return self + (-self._coerce(other))

    def __rsub__(self, other: Polynomial | float) -> Polynomial:
        return self._coerce(other) - self

    def __mul__(self, other: Polynomial | float) -> Polynomial:
        other = self._coerce(other)
        terms: dict[Monomial, float] = {}
        for k1, c1 in self.terms.items():
            for k2, c2 in other.terms.items():
                key = tuple(a + b for a, b in zip(k1, k2, strict=True))
                terms[key] = terms.get(key, 0.0) + c1 * c2
        return Polynomial(self.names, terms)

    __rmul__ = __mul__

    def __pow__(self, power: int) -> Polynomial:
        result = Polynomial.constant(1.0, self.names)
        for _ in range(int(power)):
            result = result * self
        return result

    def to_string(self, *, digits: int = 4) -> str:
        """The polynomial as an equation string, e.g. ``'1.5 + 2*v - 0.5*v*f'``."""
        pieces: list[str] = []
        for k, c in self.terms.items():
            mono = "*".join(
                n if p == 1 else f"{n}**{p}" for n, p in zip(self.names, k, strict=True) if p
            )
            mag = f"{abs(c):.{digits}g}" if abs(c) < 10 ** (-digits) else f"{abs(c):.{digits}f}"
            body = f"{mag}*{mono}" if mono else mag
            sign = "-" if c < 0 else "+"
            pieces.append(f"{'-' if c < 0 else ''}{body}" if not pieces else f" {sign} {body}")
        return "".join(pieces) or "0"

    def __repr__(self) -> str:
        return f"Polynomial({self.to_string(digits=6)!r}, names={self.names!r})"


@dataclass(frozen=True)
class Expression:
    """A parsed equation: ``evaluate(points)`` with columns in the order of ``names``.

    ``polynomial`` is the exact expansion when the equation is a polynomial, else ``None``.
    """

    text: str
    names: tuple[str, ...]
    polynomial: Polynomial | None
    _tree: ast.Expression

    def evaluate(self, points: ArrayLike) -> FloatArray:
        """Evaluate at ``points`` of shape ``(n, k)``."""
        x = np.atleast_2d(np.asarray(points, dtype=float))
        if self.polynomial is not None:
            return self.polynomial.evaluate(x)
        columns = {name: x[:, j] for j, name in enumerate(self.names)}
        with np.errstate(all="ignore"):
            value = _evaluate_node(self._tree.body, columns)
        return np.broadcast_to(np.asarray(value, dtype=float), (x.shape[0],)).copy()

    __call__ = evaluate


def _where(text: str, node: ast.AST, what: str) -> str:
    col = getattr(node, "col_offset", None)
    at = f" at column {col + 1}" if col is not None else ""
    return f"{what} {text!r}{at}"


def _check(node: ast.AST, text: str, names: Sequence[str], what: str) -> None:
    """Walk the tree and reject everything outside the whitelist."""
    allowed_ops = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)
    if isinstance(node, ast.Expression):
        _check(node.body, text, names, what)
    elif isinstance(node, ast.BinOp):
        if not isinstance(node.op, allowed_ops):
            raise InputError(
                f"{_where(text, node, what)} uses the operator {type(node.op).__name__}; "
                "only + - * / ** and parentheses are allowed"
            )
        _check(node.left, text, names, what)
        _check(node.right, text, names, what)
    elif isinstance(node, ast.UnaryOp):
        if not isinstance(node.op, ast.USub | ast.UAdd):
            raise InputError(
                f"{_where(text, node, what)} uses the operator {type(node.op).__name__}; "
                "only unary minus and plus are allowed"
            )
        _check(node.operand, text, names, what)
    elif isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, int | float):
            raise InputError(
                f"{_where(text, node, what)} contains {node.value!r}; only numbers are allowed"
            )
    elif isinstance(node, ast.Name):
        if node.id not in names and node.id not in CONSTANTS:
            known = list(names) + list(CONSTANTS)
            close = difflib.get_close_matches(node.id, known, n=1, cutoff=0.5)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise InputError(
                f"{_where(text, node, what)} uses the unknown name {node.id!r}{hint}; "
                f"the names allowed are the factors {', '.join(names)}"
                + (" and the constants pi, e" if CONSTANTS else "")
            )
    elif isinstance(node, ast.Call):
        func = node.func
        if not isinstance(func, ast.Name) or func.id not in FUNCTIONS:
            shown = func.id if isinstance(func, ast.Name) else ast.unparse(func)
            raise InputError(
                f"{_where(text, node, what)} calls {shown!r}, which is not allowed; "
                f"use one of the functions {', '.join(FUNCTIONS)}"
            )
        if node.keywords or len(node.args) != 1:
            raise InputError(
                f"{_where(text, node, what)} calls {func.id} with {len(node.args)} "
                "argument(s); the functions take exactly one"
            )
        _check(node.args[0], text, names, what)
    else:
        raise InputError(
            f"{_where(text, node, what)} contains {type(node).__name__}, which is not allowed; "
            "use numbers, factor names, + - * / **, parentheses and "
            f"{', '.join(FUNCTIONS)}"
        )


def _evaluate_node(node: ast.AST, columns: Mapping[str, FloatArray]) -> FloatArray | float:
    if isinstance(node, ast.Constant):
        return float(node.value)  # type: ignore[arg-type]
    if isinstance(node, ast.Name):
        return columns[node.id] if node.id in columns else CONSTANTS[node.id]
    if isinstance(node, ast.UnaryOp):
        operand = _evaluate_node(node.operand, columns)
        return -operand if isinstance(node.op, ast.USub) else operand
    if isinstance(node, ast.Call):
        assert isinstance(node.func, ast.Name)
        return FUNCTIONS[node.func.id](np.asarray(_evaluate_node(node.args[0], columns)))
    assert isinstance(node, ast.BinOp)
    left = _evaluate_node(node.left, columns)
    right = _evaluate_node(node.right, columns)
    op = node.op
    if isinstance(op, ast.Add):
        return left + right
    if isinstance(op, ast.Sub):
        return left - right
    if isinstance(op, ast.Mult):
        return left * right
    if isinstance(op, ast.Div):
        return left / right
    return np.power(left, right)


def _to_polynomial(node: ast.AST, names: Sequence[str]) -> Polynomial | None:
    """Exact expansion, or ``None`` when the expression is not a polynomial."""
    if isinstance(node, ast.Constant):
        return Polynomial.constant(float(node.value), names)  # type: ignore[arg-type]
    if isinstance(node, ast.Name):
        if node.id in CONSTANTS:
            return Polynomial.constant(CONSTANTS[node.id], names)
        return Polynomial.variable(node.id, names)
    if isinstance(node, ast.UnaryOp):
        inner = _to_polynomial(node.operand, names)
        if inner is None:
            return None
        return -inner if isinstance(node.op, ast.USub) else inner
    if isinstance(node, ast.BinOp):
        left = _to_polynomial(node.left, names)
        right = _to_polynomial(node.right, names)
        if left is None or right is None:
            return None
        op = node.op
        if isinstance(op, ast.Add):
            return left + right
        if isinstance(op, ast.Sub):
            return left - right
        if isinstance(op, ast.Mult):
            return left * right
        if isinstance(op, ast.Div):
            if right.degree == 0 and right.terms:
                return left * (1.0 / next(iter(right.terms.values())))
            return None
        # Pow: a non-negative small integer power of a polynomial.
        if right.degree == 0:
            power = next(iter(right.terms.values()), 0.0)
            if float(power).is_integer() and 0 <= power <= 8:
                return left ** int(power)
        return None
    return None


def parse_expression(text: str, names: Iterable[str], *, what: str = "equation") -> Expression:
    """Parse an equation in the variables ``names`` through a whitelist (never ``eval``).

    Parameters
    ----------
    text : str
        The equation's right-hand side, e.g. ``"14.3911 - 0.2039*v + 0.5473*v*f"``.  ``^``
        is read as ``**``.
    names : iterable of str
        The variables it may use (the factors), in the order of the columns it is evaluated on.
    what : str
        What the equation is, for messages (``"equation of response 'T'"``).

    Returns
    -------
    Expression
        With ``evaluate(points)``; ``polynomial`` holds the exact expansion when there is one.

    Raises
    ------
    InputError
        Empty text, bad syntax, unknown names, disallowed operators, calls or attributes.

    Examples
    --------
    >>> e = parse_expression("1 + 2*v - v*f^2", ["v", "f"])
    >>> e.evaluate([[2.0, 3.0]])
    array([-13.])
    >>> e.polynomial.coefficients_by_name()
    {'Intercept': 1.0, 'v': 2.0, 'v:f^2': -1.0}
    """
    variables = tuple(names)
    if not isinstance(text, str) or not text.strip():
        raise InputError(f"{what} is empty; give an expression such as '1.5 + 2*v'")
    source = text.strip()
    try:
        # ``^`` is a power here (as in term names v^2); rewrite it before parsing so that it
        # gets the precedence of ``**`` rather than Python's bitwise xor.
        tree = ast.parse(source.replace("^", "**"), mode="eval")
    except SyntaxError as exc:
        col = f" at column {exc.offset}" if exc.offset else ""
        raise InputError(
            f"{what} {source!r} is not a valid expression ({exc.msg}{col}); write it like "
            "'1.5 + 2*v - 0.3*v*f' with * for products"
        ) from None
    _check(tree, source, variables, what)
    polynomial = _to_polynomial(tree.body, variables)
    return Expression(text=source, names=variables, polynomial=polynomial, _tree=tree)
