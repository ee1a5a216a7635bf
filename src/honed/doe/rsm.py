"""Response-surface models: least squares on coded factors with a correct ANOVA.

Subhas et al. (2000) postulate Eq. (2), ``y = b0 + sum b_i x_i + sum b_ij x_i x_j``, on coded
factors (Table 4), estimate it by least squares, Eq. (3) ``B = (X'X)^-1 X'Y``, keep the terms
whose mean square is significant against the pure-error variance at 95 %, and test the lack of
fit of the reduced model against pure error (Table 5).  :func:`fit_response_surface` does all of
this and more: each term's F against pure error *and* against the residual, R², adjusted and
predicted R² (PRESS), the curvature test, coefficients in natural units (interactions and
squares expanded exactly, as in Eqs. 4-8), and the degrees-of-freedom bookkeeping.

References
----------
Subhas, B. K. et al. (2000). J. Manuf. Sci. Eng. PII S1087-1357(00)01704-4.
Montgomery, D. C. (2017). Design and Analysis of Experiments, 9th ed., Wiley, Ch. 6 and 11.
Lenth, R. V. (1989). Quick and easy analysis of unreplicated factorials. Technometrics 31(4),
469-473. doi:10.1080/00401706.1989.10488595.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import stats

from honed._results import Result
from honed._validation import as_array, check_choice, require_count, warn
from honed.doe.designs import FactorBounds, _check_factors, code_factors
from honed.doe.expressions import Polynomial, format_monomial
from honed.errors import DegenerateError, InputError

__all__ = [
    "LenthResult",
    "ResponseCorrelation",
    "ResponsePrediction",
    "ResponseSurfaceFit",
    "correlate_responses",
    "fit_response_surface",
    "half_normal_scores",
    "lenth_pse",
    "model_terms",
    "parse_term",
    "predict_response",
    "reduce_response_surface",
]

FloatArray = NDArray[np.float64]
MODELS = ("linear", "2fi", "quadratic")
#: Fewest pure-error degrees of freedom before a warning: F(1, 3) at 95 % is 10.1.
MIN_PURE_ERROR_DF = 4


def parse_term(term: str, names: Sequence[str]) -> tuple[int, ...]:
    """Exponents of a term name: ``Intercept``, ``v``, ``v:f``, ``v^2`` (also ``v*f``).

    Examples
    --------
    >>> parse_term("v:f", ["v", "f", "d"]), parse_term("d^2", ["v", "f", "d"])
    ((1, 1, 0), (0, 0, 2))
    """
    exps = [0] * len(names)
    text = str(term).strip()
    if text in ("Intercept", "1"):
        return tuple(exps)
    for part in text.replace("*", ":").split(":"):
        part = part.strip()
        base, _, power = part.partition("^")
        base = base.strip()
        if base not in names:
            raise InputError(
                f"model term {term!r} uses {base!r}, which is not a factor; factors are "
                f"{', '.join(names)} (terms look like 'v', 'v:f', 'v^2')"
            )
        try:
            p = int(power) if power else 1
        except ValueError:
            raise InputError(f"model term {term!r} has a bad power {power!r}; use v^2") from None
        if p < 1:
            raise InputError(f"model term {term!r} needs a power >= 1")
        exps[list(names).index(base)] += p
    return tuple(exps)


def model_terms(model: str | Sequence[str], names: Sequence[str]) -> list[tuple[int, ...]]:
    """Exponent rows of a model: ``linear``, ``2fi`` (Eq. 2), ``quadratic`` or a term list.

    The intercept is always the first term.

    Examples
    --------
    >>> [format_monomial(t, "ab") for t in model_terms("quadratic", "ab")]
    ['Intercept', 'a', 'b', 'a:b', 'a^2', 'b^2']
    """
    k = len(names)
    unit = np.eye(k, dtype=int)
    terms: list[tuple[int, ...]] = [(0,) * k]
    if isinstance(model, str):
        check_choice(model, MODELS, name="model")
        terms += [tuple(int(v) for v in unit[i]) for i in range(k)]
        if model in ("2fi", "quadratic"):
            terms += [
                tuple(int(v) for v in unit[i] + unit[j])
                for i, j in itertools.combinations(range(k), 2)
            ]
        if model == "quadratic":
            terms += [tuple(int(v) for v in 2 * unit[i]) for i in range(k)]
        return terms
    for term in model:
        exps = parse_term(term, names)
        if exps in terms:
            if any(exps):
                raise InputError(f"model term {term!r} is listed twice; give each term once")
            continue
        terms.append(exps)
    if len(terms) == 1:
        raise InputError("the model has no terms besides the intercept; list at least one term")
    return terms


def _model_matrix(coded: FloatArray, terms: Sequence[tuple[int, ...]]) -> FloatArray:
    cols = [np.prod(coded ** np.asarray(t, dtype=float), axis=1) for t in terms]
    return np.column_stack(cols)


def _natural_transform(
    terms: Sequence[tuple[int, ...]], names: Sequence[str], low: FloatArray, high: FloatArray
) -> tuple[list[tuple[int, ...]], FloatArray]:
    """Matrix T with natural coefficients = T @ coded coefficients (Table 4 substituted)."""
    scale = 2.0 / (high - low)
    shift = -(high + low) / (high - low)
    coded_vars = [
        Polynomial.variable(n, names) * float(scale[j]) + float(shift[j])
        for j, n in enumerate(names)
    ]
    expansions = []
    for t in terms:
        poly = Polynomial.constant(1.0, names)
        for j, power in enumerate(t):
            if power:
                poly = poly * coded_vars[j] ** power
        expansions.append(poly.terms)
    monomials = sorted({m for e in expansions for m in e}, key=lambda m: (sum(m), [-e for e in m]))
    index = {m: i for i, m in enumerate(monomials)}
    matrix = np.zeros((len(monomials), len(terms)))
    for col, e in enumerate(expansions):
        for m, c in e.items():
            matrix[index[m], col] = c
    return monomials, matrix


@dataclass(frozen=True, slots=True, kw_only=True)
class LenthResult(Result):
    """Lenth's (1989) pseudo standard error of unreplicated-factorial effects.

    ``pse`` [response units]; ``margin_of_error`` (ME, individual 95 %) and
    ``simultaneous_margin`` (SME) are the t-based limits with d = m/3 df; ``active`` flags the
    effects whose magnitude exceeds ME.
    """

    names: tuple[str, ...]
    effects: FloatArray
    pse: float
    df: float
    margin_of_error: float
    simultaneous_margin: float
    active: tuple[bool, ...]
    half_normal_quantiles: FloatArray
    half_normal_order: tuple[str, ...]


def half_normal_scores(count: int) -> FloatArray:
    """Half-normal plotting positions ``Φ⁻¹(0.5 + 0.5 (i - 0.5)/m)``, i = 1..m.

    Examples
    --------
    >>> half_normal_scores(3).round(3)
    array([0.21 , 0.674, 1.383])
    """
    i = np.arange(1, count + 1)
    return np.asarray(stats.norm.ppf(0.5 + 0.5 * (i - 0.5) / count), dtype=float)


def lenth_pse(
    effects: ArrayLike, *, names: Sequence[str] | None = None, level: float = 0.95
) -> LenthResult:
    """Lenth's pseudo standard error, margins of error and half-normal plot data.

    Parameters
    ----------
    effects : array_like
        Effect estimates (for ±1 coding, twice the coded coefficients) [response units].
    names : sequence of str, optional
        Effect names (default ``e1, e2, ...``).
    level : float
        Confidence level of the margins [-].

    Returns
    -------
    LenthResult

    Examples
    --------
    >>> r = lenth_pse([10.0, -0.5, 0.3, 0.8, -0.2, 0.1, 0.4])
    >>> round(r.pse, 3), r.active
    (0.525, (True, False, False, False, False, False, False))
    """
    c = as_array(effects, name="effects", ndim=1)
    require_count(c.size, 3, what="effects for Lenth's method")
    labels = tuple(names) if names is not None else tuple(f"e{i + 1}" for i in range(c.size))
    s0 = 1.5 * float(np.median(np.abs(c)))
    small = np.abs(c)[np.abs(c) < 2.5 * s0]
    pse = 1.5 * float(np.median(small)) if small.size else s0
    d = c.size / 3.0
    me = float(stats.t.ppf(0.5 + level / 2.0, d)) * pse
    gamma = 0.5 * (1.0 + level ** (1.0 / c.size))
    sme = float(stats.t.ppf(gamma, d)) * pse
    order = np.argsort(np.abs(c))
    return LenthResult(
        names=labels,
        effects=c,
        pse=pse,
        df=d,
        margin_of_error=me,
        simultaneous_margin=sme,
        active=tuple(bool(abs(v) > me) for v in c),
        half_normal_quantiles=half_normal_scores(c.size),
        half_normal_order=tuple(labels[i] for i in order),
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class ResponseSurfaceFit(Result):
    """A least-squares response surface with its ANOVA (coded and natural units).

    Attributes
    ----------
    terms : tuple of str
        Term names in order (``Intercept``, ``v``, ``v:f``, ``v^2``).
    coef_coded, stderr, t_value, p_value : ndarray
        Coded coefficients (Eq. 3), their standard errors and t tests (residual error).
    ss_term : ndarray
        Partial (type III) sum of squares of each term, ``b_j² / (X'X)⁻¹_jj`` (NaN for the
        intercept); for an orthogonal two-level design it is the effect sum of squares.
    F_pure_error, p_pure_error, F_residual, p_residual : ndarray
        Each term's F (1 df) against the pure-error and the residual mean square.
    natural, natural_stderr : dict
        Coefficients of the equation in natural units (Table 4 substituted and expanded) and
        their standard errors.
    anova : dict
        ``model``, ``residual``, ``lack_of_fit``, ``pure_error``, ``total``: each with ``ss``,
        ``df``, ``ms``, ``F``, ``p``, ``F_crit`` (at ``level``).
    curvature : dict or None
        Single-df test of factorial mean vs centre mean (when both exist).
    """

    response: str
    factor_names: tuple[str, ...]
    low: FloatArray
    high: FloatArray
    terms: tuple[str, ...]
    exponents: NDArray[np.int64]
    coef_coded: FloatArray
    stderr: FloatArray
    t_value: FloatArray
    p_value: FloatArray
    ss_term: FloatArray
    F_pure_error: FloatArray
    p_pure_error: FloatArray
    F_residual: FloatArray
    p_residual: FloatArray
    natural: dict[str, float]
    natural_stderr: dict[str, float]
    covariance: FloatArray
    n_runs: int
    df_model: int
    df_residual: int
    df_pure_error: int
    df_lack_of_fit: int
    anova: dict[str, dict[str, float]]
    curvature: dict[str, float] | None
    r_squared: float
    adj_r_squared: float
    pred_r_squared: float
    press: float
    sigma: float
    fitted: FloatArray
    residuals: FloatArray
    leverage: FloatArray
    level: float = 0.95
    warnings: tuple[str, ...] = ()
    coded_points: FloatArray = field(repr=False)
    observed: FloatArray = field(repr=False)

    _exclude_from_dict: ClassVar[tuple[str, ...]] = ("coded_points", "observed", "exponents")

    @property
    def coded(self) -> dict[str, float]:
        """Coded coefficients keyed by term name."""
        return {t: float(c) for t, c in zip(self.terms, self.coef_coded, strict=True)}

    @property
    def effects(self) -> dict[str, float]:
        """Effects (twice the coded coefficients, ±1 coding) of every non-intercept term."""
        return {t: 2.0 * float(c) for t, c in zip(self.terms[1:], self.coef_coded[1:], strict=True)}

    @property
    def polynomial(self) -> Polynomial:
        """The fitted equation in natural units, as an exact :class:`Polynomial`."""
        mons = {parse_term(name, self.factor_names): value for name, value in self.natural.items()}
        return Polynomial(self.factor_names, mons)

    @property
    def error_term(self) -> str:
        """``pure_error`` when the design has replicates, else ``residual``."""
        return "pure_error" if self.df_pure_error > 0 else "residual"

    def term_F(self) -> tuple[FloatArray, FloatArray]:
        """Each term's (F, p) against the error term used for significance."""
        if self.error_term == "pure_error":
            return self.F_pure_error, self.p_pure_error
        return self.F_residual, self.p_residual

    def lenth(self, *, level: float = 0.95) -> LenthResult:
        """Lenth's PSE of the effects (for unreplicated, saturated designs)."""
        return lenth_pse(list(self.effects.values()), names=list(self.effects), level=level)

    def evaluate(self, points: ArrayLike) -> FloatArray:
        """Predicted response at ``points`` (n, k) in natural units."""
        x = np.atleast_2d(np.asarray(points, dtype=float))
        coded = code_factors(x, self.low, self.high)
        return _model_matrix(coded, [tuple(e) for e in self.exponents]) @ self.coef_coded

    __call__ = evaluate

    def equation(self, *, digits: int = 4) -> str:
        """The natural-unit equation, e.g. ``T = 14.3911 - 0.2039*v + ...``."""
        return f"{self.response} = {self.polynomial.to_string(digits=digits)}"

    def bookkeeping(self) -> str:
        """The degrees-of-freedom bookkeeping in words."""
        p = len(self.terms)
        text = (
            f"{self.n_runs} runs = {p} terms (incl. intercept) + {self.df_residual} residual df; "
            f"residual = {self.df_pure_error} pure-error df (replicated runs) + "
            f"{self.df_lack_of_fit} lack-of-fit df"
        )
        if self.df_lack_of_fit == 1 and self.curvature is not None:
            text += (
                " (the single lack-of-fit df is the curvature contrast, factorial mean vs "
                "centre mean: SS_LOF = SS_curvature)"
            )
        return text

    def summary(self) -> str:
        """ANOVA, coefficients and fit statistics as text."""
        F, p = self.term_F()
        lines = [f"Response surface for {self.response}: {self.bookkeeping()}", ""]
        lines.append(
            f"{'term':<14}{'coded':>12}{'stderr':>11}{'natural':>13}{'SS':>12}"
            f"{'F(pure)':>10}{'F(resid)':>10}{'p(pure)':>9}"
        )
        for j, term in enumerate(self.terms):
            nat = self.natural.get(term, 0.0)
            lines.append(
                f"{term:<14}{self.coef_coded[j]:>12.5g}{self.stderr[j]:>11.4g}{nat:>13.6g}"
                f"{_cell(self.ss_term[j], 12, '.5g')}{_cell(self.F_pure_error[j], 10, '.4g')}"
                f"{_cell(self.F_residual[j], 10, '.4g')}{_cell(p[j], 9, '.3g')}"
            )
        lines.append("")
        lines.append(f"{'source':<14}{'SS':>13}{'df':>5}{'MS':>13}{'F':>10}{'p':>9}{'F crit':>9}")
        for source in ("model", "residual", "lack_of_fit", "pure_error", "total"):
            row = self.anova[source]
            lines.append(
                f"{source:<14}{row['ss']:>13.6g}{row['df']:>5.0f}{_cell(row['ms'], 13, '.6g')}"
                f"{_cell(row['F'], 10, '.4g')}{_cell(row['p'], 9, '.3g')}"
                f"{_cell(row['F_crit'], 9, '.4g')}"
            )
        lines.append("")
        lines.append(
            f"R² = {self.r_squared:.4f}, adjusted R² = {self.adj_r_squared:.4f}, "
            f"predicted R² = {self.pred_r_squared:.4f} (PRESS = {self.press:.5g}), "
            f"s = {self.sigma:.5g}"
        )
        lines.append(self.equation())
        lines.extend(f"warning: {w}" for w in self.warnings)
        return "\n".join(lines)

    def _extra_dict(self) -> dict[str, Any]:
        return {"coded": self.coded, "equation": self.equation(), "bookkeeping": self.bookkeeping()}


def _cell(value: float, width: int, spec: str) -> str:
    """A right-aligned table cell; not-applicable (NaN) entries print as a dash."""
    text = "—" if not np.isfinite(value) else format(value, spec)
    return f"{text:>{width}}"


def _row(ss: float, df: int, error_ms: float, error_df: int, level: float) -> dict[str, float]:
    ms = ss / df if df > 0 else float("nan")
    if df > 0 and error_df > 0 and error_ms > 0:
        F = ms / error_ms
        p = float(stats.f.sf(F, df, error_df))
        crit = float(stats.f.ppf(level, df, error_df))
    else:
        F = p = crit = float("nan")
    return {
        "ss": float(ss),
        "df": float(df),
        "ms": float(ms),
        "F": float(F),
        "p": p,
        "F_crit": crit,
    }


def _collect_columns(
    data: Any, names: Sequence[str], response: str
) -> tuple[FloatArray, FloatArray]:
    try:
        available = list(data.keys())
    except AttributeError:
        raise InputError(
            "data must be a mapping of column name to values (a dict or a DataFrame)"
        ) from None
    columns = []
    for name in [*names, response]:
        if name not in available:
            raise InputError(
                f"data has no column {name!r}; columns are {', '.join(map(str, available))}"
            )
        columns.append(as_array(data[name], name=f"column {name!r}", ndim=1))
    lengths = {c.size for c in columns}
    if len(lengths) != 1:
        raise InputError("data columns have different lengths; give one value per run in each")
    return np.column_stack(columns[:-1]), columns[-1]


def fit_response_surface(
    data: Any,
    factors: FactorBounds,
    response: str,
    *,
    model: str | Sequence[str] = "2fi",
    level: float = 0.95,
) -> ResponseSurfaceFit:
    """Fit a response surface by least squares on coded factors, with a full ANOVA.

    Parameters
    ----------
    data : mapping of str to array_like
        Columns (a dict or a DataFrame): each factor in natural units and the response.
    factors : mapping of str to (float, float)
        Factor name -> (low, high), the natural values coded -1 and +1 (Table 4).
    response : str
        The response column.
    model : {"linear", "2fi", "quadratic"} or sequence of str
        ``2fi`` is Eq. (2); or explicit terms such as ``["v", "f", "v:f", "v^2"]``.
    level : float
        Confidence level of the critical F values [-].

    Returns
    -------
    ResponseSurfaceFit

    Raises
    ------
    InputError
        Missing columns, non-finite values, bad terms.
    DegenerateError
        Fewer runs than terms or aliased terms (rank-deficient model matrix).

    Notes
    -----
    Per-term F against pure error is the paper's significance test ("the ratio of mean square
    effect to error variance", Sec. 2.4); against the residual it is the usual regression test.
    Lack of fit (Table 5) is ``SS_res - SS_pe`` on ``df_res - df_pe``, tested against pure
    error.

    Examples
    --------
    >>> data = {"a": [-1, 1, -1, 1, 0, 0], "b": [-1, -1, 1, 1, 0, 0],
    ...         "y": [1.0, 3.0, 2.0, 6.0, 3.1, 2.9]}
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as caught:  # two centre runs: 1 pure-error df
    ...     warnings.simplefilter("always")
    ...     fit = fit_response_surface(data, {"a": (-1, 1), "b": (-1, 1)}, "y")
    >>> print(caught[0].message)
    y: only 1 pure-error degrees of freedom, so F tests against pure error have little power ...
    >>> fit.coded
    {'Intercept': 3.0, 'a': 1.5, 'b': 1.0, 'a:b': 0.5}
    >>> fit.df_pure_error, fit.df_lack_of_fit
    (1, 1)
    """
    names, low, high = _check_factors(factors)
    natural, y = _collect_columns(data, names, response)
    coded = code_factors(natural, low, high)
    terms = model_terms(model, names)
    return _fit_coded(coded, y, terms, names, low, high, str(response), level)


def _fit_coded(
    coded: FloatArray,
    y: FloatArray,
    terms: Sequence[tuple[int, ...]],
    names: tuple[str, ...],
    low: FloatArray,
    high: FloatArray,
    response: str,
    level: float,
) -> ResponseSurfaceFit:
    n = y.size
    p = len(terms)
    labels = tuple(format_monomial(t, names) for t in terms)
    if n < p:
        raise DegenerateError(
            f"{n} runs cannot determine {p} model terms for {response!r}; add runs or use a "
            "smaller model"
        )
    X = _model_matrix(coded, terms)
    rank = 0
    for j in range(p):
        r = int(np.linalg.matrix_rank(X[:, : j + 1]))
        if r == rank:
            raise DegenerateError(
                f"model term {labels[j]!r} is aliased with earlier terms in this design (its "
                "column is a combination of theirs); drop it, or add runs that separate it "
                "(e.g. axial points for squares)"
            )
        rank = r
    messages: list[str] = []
    XtX_inv = np.linalg.inv(X.T @ X)
    beta = XtX_inv @ X.T @ y  # Eq. (3)
    fitted = X @ beta
    resid = y - fitted
    sse = float(resid @ resid)
    sst = float(np.sum((y - y.mean()) ** 2))
    df_res = n - p
    # Pure error: runs at identical factor settings.
    keys = [tuple(np.round(row, 9)) for row in coded]
    groups: dict[tuple[float, ...], list[int]] = {}
    for i, key in enumerate(keys):
        groups.setdefault(key, []).append(i)
    ss_pe = float(sum(np.sum((y[g] - y[g].mean()) ** 2) for g in groups.values()))
    df_pe = sum(len(g) - 1 for g in groups.values())
    df_lof = df_res - df_pe
    ss_lof = max(sse - ss_pe, 0.0)
    ms_res = sse / df_res if df_res > 0 else float("nan")
    ms_pe = ss_pe / df_pe if df_pe > 0 else float("nan")
    if df_pe == 0:
        messages.append(
            f"{response}: no replicated runs, so there is no pure error and lack of fit cannot "
            "be tested; add centre-point replicates"
        )
    elif df_pe < MIN_PURE_ERROR_DF:
        crit = float(stats.f.ppf(level, 1, df_pe))
        messages.append(
            f"{response}: only {df_pe} pure-error degrees of freedom, so F tests against pure "
            f"error have little power (F(1, {df_pe}) at {level:.0%} is {crit:.3g}); add "
            "replicated runs"
        )
    if df_res == 0:
        messages.append(
            f"{response}: the model is saturated (no residual degrees of freedom); judge the "
            "effects with Lenth's pseudo standard error (fit.lenth())"
        )
    cdiag = np.diag(XtX_inv)
    ss_term = beta**2 / cdiag
    ss_term[0] = np.nan
    with np.errstate(divide="ignore", invalid="ignore"):
        stderr = np.sqrt(cdiag * ms_res)
        t_value = beta / stderr
        F_pe = ss_term / ms_pe if df_pe > 0 else np.full(p, np.nan)
        F_res = ss_term / ms_res if df_res > 0 else np.full(p, np.nan)
    p_value = 2.0 * stats.t.sf(np.abs(t_value), df_res) if df_res > 0 else np.full(p, np.nan)
    p_pe = stats.f.sf(F_pe, 1, df_pe) if df_pe > 0 else np.full(p, np.nan)
    p_res = stats.f.sf(F_res, 1, df_res) if df_res > 0 else np.full(p, np.nan)
    leverage = np.einsum("ij,jk,ik->i", X, XtX_inv, X)
    with np.errstate(divide="ignore", invalid="ignore"):
        if np.any(leverage > 1.0 - 1e-10):
            press = float("nan")
        else:
            press = float(np.sum((resid / (1.0 - leverage)) ** 2))
    r2 = 1.0 - sse / sst if sst > 0 else float("nan")
    adj = 1.0 - (sse / df_res) / (sst / (n - 1)) if df_res > 0 and sst > 0 else float("nan")
    pred = 1.0 - press / sst if sst > 0 else float("nan")
    ss_model = sst - sse
    anova = {
        "model": _row(ss_model, p - 1, ms_res, df_res, level),
        "residual": _row(sse, df_res, float("nan"), 0, level),
        "lack_of_fit": _row(ss_lof, df_lof, ms_pe, df_pe, level),
        "pure_error": _row(ss_pe, df_pe, float("nan"), 0, level),
        "total": _row(sst, n - 1, float("nan"), 0, level),
    }
    curvature = None
    is_center = np.all(np.abs(coded) < 1e-9, axis=1)
    is_cube = np.all(np.isclose(np.abs(coded), 1.0), axis=1)
    if is_center.any() and is_cube.any():
        nf, nc = int(is_cube.sum()), int(is_center.sum())
        diff = float(y[is_cube].mean() - y[is_center].mean())
        ss_curv = nf * nc * diff**2 / (nf + nc)
        curvature = _row(ss_curv, 1, ms_pe, df_pe, level)
        curvature["difference"] = diff
    monomials, T = _natural_transform(terms, names, low, high)
    nat = T @ beta
    cov = np.asarray(XtX_inv * ms_res, dtype=float)
    nat_se = np.sqrt(np.maximum(np.diag(T @ cov @ T.T), 0.0))
    for m in messages:
        warn(m, stacklevel=4)
    return ResponseSurfaceFit(
        response=response,
        factor_names=names,
        low=low,
        high=high,
        terms=labels,
        exponents=np.array(terms, dtype=np.int64),
        coef_coded=beta,
        stderr=stderr,
        t_value=t_value,
        p_value=p_value,
        ss_term=ss_term,
        F_pure_error=F_pe,
        p_pure_error=p_pe,
        F_residual=F_res,
        p_residual=p_res,
        natural={format_monomial(m, names): float(c) for m, c in zip(monomials, nat, strict=True)},
        natural_stderr={
            format_monomial(m, names): float(s) for m, s in zip(monomials, nat_se, strict=True)
        },
        covariance=cov,
        n_runs=n,
        df_model=p - 1,
        df_residual=df_res,
        df_pure_error=df_pe,
        df_lack_of_fit=df_lof,
        anova=anova,
        curvature=curvature,
        r_squared=r2,
        adj_r_squared=adj,
        pred_r_squared=pred,
        press=press,
        sigma=float(np.sqrt(ms_res)) if df_res > 0 else float("nan"),
        fitted=fitted,
        residuals=resid,
        leverage=leverage,
        level=level,
        warnings=tuple(messages),
        coded_points=coded,
        observed=y,
    )


def _contains(big: Sequence[int], small: Sequence[int]) -> bool:
    return all(b >= s for b, s in zip(big, small, strict=True)) and tuple(big) != tuple(small)


def reduce_response_surface(
    fit: ResponseSurfaceFit,
    *,
    alpha: float = 0.05,
    error: str = "pure_error",
    method: str = "backward",
    hierarchy: bool = False,
) -> ResponseSurfaceFit:
    """Drop terms that are not significant at ``alpha`` and refit.

    Parameters
    ----------
    fit : ResponseSurfaceFit
        The full model (e.g. Eq. 2).
    alpha : float
        Significance level [-] (the paper: 0.05).
    error : {"pure_error", "residual"}
        The mean square each term's F is compared with (the paper: pure error).
    method : {"backward", "one-step"}
        ``one-step`` keeps the terms significant in the full model at once (the paper's
        procedure; exact for an orthogonal design); ``backward`` removes the least significant
        term and refits until every remaining term is significant.
    hierarchy : bool
        Keep a term while a higher-order term containing it remains (``v`` stays with ``v:f``).

    Returns
    -------
    ResponseSurfaceFit
        The reduced model, refitted on the same data.

    Examples
    --------
    >>> data = {"a": [-1, 1, -1, 1, 0, 0, 0], "b": [-1, -1, 1, 1, 0, 0, 0],
    ...         "y": [1.0, 5.0, 1.2, 5.1, 3.0, 3.1, 2.9]}
    >>> import warnings
    >>> with warnings.catch_warnings():  # 2 pure-error df: the small-df warning is expected here
    ...     warnings.simplefilter("ignore")
    ...     full = fit_response_surface(data, {"a": (-1, 1), "b": (-1, 1)}, "y")
    ...     reduced = reduce_response_surface(full)
    >>> reduced.terms
    ('Intercept', 'a')
    """
    if not 0.0 < float(alpha) < 1.0:
        raise InputError(f"alpha must be between 0 and 1 (a significance level); got {alpha!r}")
    check_choice(error, ("pure_error", "residual"), name="error")
    check_choice(method, ("backward", "one-step"), name="method")
    if error == "pure_error" and fit.df_pure_error == 0:
        raise DegenerateError(
            "the design has no replicated runs, so terms cannot be tested against pure error; "
            "use error='residual' or Lenth's method"
        )
    terms = [tuple(int(v) for v in e) for e in fit.exponents]

    def pvalues(current: ResponseSurfaceFit) -> FloatArray:
        return current.p_pure_error if error == "pure_error" else current.p_residual

    def refit(ts: Sequence[tuple[int, ...]]) -> ResponseSurfaceFit:
        import warnings as _w

        with _w.catch_warnings():
            _w.simplefilter("ignore")
            return _fit_coded(
                fit.coded_points,
                fit.observed,
                ts,
                fit.factor_names,
                fit.low,
                fit.high,
                fit.response,
                fit.level,
            )

    def removable(ts: Sequence[tuple[int, ...]], j: int) -> bool:
        if j == 0:
            return False
        return not hierarchy or not any(_contains(t, ts[j]) for t in ts)

    current = fit
    if method == "one-step":
        pv = pvalues(fit)
        keep = [t for j, t in enumerate(terms) if j == 0 or pv[j] <= alpha]
        if hierarchy:
            changed = True
            while changed:
                changed = False
                for t in terms:
                    if t not in keep and any(_contains(k, t) for k in keep):
                        keep.append(t)
                        changed = True
            keep = [t for t in terms if t in keep]
        return refit(keep) if len(keep) != len(terms) else fit
    while len(terms) > 1:
        pv = pvalues(current)
        if error == "residual" and current.df_residual == 0:
            break
        candidates = [j for j in range(1, len(terms)) if removable(terms, j)]
        worst = max(candidates, key=lambda j: pv[j], default=None)
        if worst is None or not pv[worst] > alpha:
            break
        terms = [t for j, t in enumerate(terms) if j != worst]
        current = refit(terms)
    return current


@dataclass(frozen=True, slots=True, kw_only=True)
class ResponsePrediction(Result):
    """Predicted response with confidence or prediction limits [response units]."""

    mean: FloatArray
    stderr: FloatArray
    lower: FloatArray
    upper: FloatArray
    interval: str
    level: float


def predict_response(
    fit: ResponseSurfaceFit,
    points: ArrayLike | Mapping[str, ArrayLike],
    *,
    interval: str = "confidence",
    level: float = 0.95,
) -> ResponsePrediction:
    """Predict at natural-unit ``points`` with confidence or prediction intervals.

    Parameters
    ----------
    fit : ResponseSurfaceFit
    points : array_like (n, k) or mapping of factor name to values
        Natural units, columns in the order of ``fit.factor_names``.
    interval : {"confidence", "prediction"}
        Limits for the mean response or for a new single observation.
    level : float
        Confidence level [-].

    Examples
    --------
    >>> data = {"a": [-1, 1, -1, 1, 0, 0], "b": [-1, -1, 1, 1, 0, 0],
    ...         "y": [1.0, 3.0, 2.0, 6.0, 3.1, 2.9]}
    >>> import warnings
    >>> with warnings.catch_warnings():  # 1 pure-error df: the small-df warning is expected here
    ...     warnings.simplefilter("ignore")
    ...     fit = fit_response_surface(data, {"a": (-1, 1), "b": (-1, 1)}, "y", model="linear")
    >>> pred = predict_response(fit, [[0.0, 0.0]])
    >>> pred.mean
    array([3.])
    """
    check_choice(interval, ("confidence", "prediction"), name="interval")
    if isinstance(points, Mapping):
        missing = [n for n in fit.factor_names if n not in points]
        if missing:
            raise InputError(f"points lack the factor {missing[0]!r}; give every factor")
        x = np.column_stack(
            [as_array(points[n], name=f"points[{n!r}]").ravel() for n in fit.factor_names]
        )
    else:
        x = np.atleast_2d(as_array(points, name="points"))
    if x.ndim != 2 or x.shape[1] != len(fit.factor_names):
        raise InputError(
            f"points must have {len(fit.factor_names)} columns ({', '.join(fit.factor_names)}); "
            f"got shape {x.shape}"
        )
    if fit.df_residual <= 0:
        raise DegenerateError(
            "the model is saturated (no residual degrees of freedom), so intervals cannot be "
            "computed; fit a smaller model"
        )
    coded = code_factors(x, fit.low, fit.high)
    X = _model_matrix(coded, [tuple(e) for e in fit.exponents])
    mean = X @ fit.coef_coded
    var = np.einsum("ij,jk,ik->i", X, fit.covariance, X)
    if interval == "prediction":
        var = var + fit.sigma**2
    se = np.sqrt(var)
    q = float(stats.t.ppf(0.5 + level / 2.0, fit.df_residual))
    return ResponsePrediction(
        mean=mean,
        stderr=se,
        lower=mean - q * se,
        upper=mean + q * se,
        interval=interval,
        level=level,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class ResponseCorrelation(Result):
    """Pearson correlation matrix between responses (Sec. 2.6) with two-sided p-values."""

    names: tuple[str, ...]
    matrix: FloatArray
    p_values: FloatArray
    n_runs: int

    def r(self, first: str, second: str) -> float:
        """The correlation coefficient between two responses."""
        i, j = self.names.index(first), self.names.index(second)
        return float(self.matrix[i, j])


def correlate_responses(data: Any, names: Sequence[str]) -> ResponseCorrelation:
    """Pearson correlation between responses measured on the same runs (Sec. 2.6).

    Examples
    --------
    >>> c = correlate_responses({"a": [1, 2, 3, 4], "b": [2, 4, 6, 9]}, ["a", "b"])
    >>> round(c.r("a", "b"), 4)
    0.9944
    """
    if len(names) < 2:
        raise InputError("give at least two responses to correlate")
    values, last = _collect_columns(data, list(names[:-1]), names[-1])
    matrix_in = np.column_stack([values, last])
    require_count(matrix_in.shape[0], 3, what="runs to correlate responses")
    if np.any(np.std(matrix_in, axis=0) == 0):
        bad = names[int(np.flatnonzero(np.std(matrix_in, axis=0) == 0)[0])]
        raise DegenerateError(f"response {bad!r} is constant, so its correlation is undefined")
    r = np.asarray(np.corrcoef(matrix_in, rowvar=False), dtype=float)
    n = matrix_in.shape[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = r * np.sqrt((n - 2) / np.maximum(1.0 - r**2, 1e-300))
    pv = 2.0 * stats.t.sf(np.abs(t), n - 2)
    np.fill_diagonal(pv, 0.0)
    return ResponseCorrelation(names=tuple(names), matrix=r, p_values=pv, n_runs=n)
