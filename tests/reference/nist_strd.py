"""NIST StRD linear regression: reader, exact rational solution and log relative errors.

The NIST Statistical Reference Datasets (https://www.itl.nist.gov/div898/strd/, US public
domain) certify least-squares coefficients and their standard deviations to 15 significant
digits, computed in 500-digit arithmetic.  This module reads the ``.dat`` files, re-derives the
certified values independently with exact rational arithmetic (``fractions``) on the printed
data, and measures the log relative error (LRE, McCullough 1998) of ``fit_response_surface``
and of ``numpy.linalg.lstsq`` on the same model matrices, for raw factors (identity coding) and
for factors coded min..max -> -1..+1.

Where the files come from: the nine ``.dat`` files are NIST's originals, byte for byte (SHA-256
pinned in :data:`SHA256`; CRLF line ends as NIST serves them, the hash is of the text with
``\\n`` line ends).  They are looked up in ``$HONED_NIST_STRD_DIR``, then in
``shared/reference/nist-strd/`` beside the repository (the steering repository's data folder).
Without them, :func:`available_sets` falls back to what the test environment already ships:
Norris (a copy of NIST's file in SciPy's test data), Longley (the same 16 x 7 numbers in
statsmodels' datasets; truth from the exact rational solution) and Wampler 1-2 (generated
data: y = sum of b_k x^k exactly, b_k = 1 and 0.1^k).

``python -m tests.reference.nist_strd`` prints the LRE table of ``docs/doe-numerics.md``.

References
----------
McCullough, B. D. (1998). Assessing the reliability of statistical software: Part I. The
American Statistician 52(4), 358-366.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import warnings
from dataclasses import dataclass
from decimal import Decimal, getcontext, localcontext
from fractions import Fraction
from pathlib import Path

import numpy as np

from honed.doe.rsm import _natural_transform, fit_response_surface

ROOT = Path(__file__).resolve().parents[2]
NAMES = ("Norris", "Pontius", "Longley", "Wampler1", "Wampler2", "Wampler3", "Wampler4",
         "Wampler5", "Filip")  # fmt: skip
#: Polynomial degree of each set (None: Longley, six linear predictors).
DEGREE = {"Norris": 1, "Pontius": 2, "Longley": None, "Filip": 10, "FilipLike": 10} | {
    f"Wampler{i}": 5 for i in range(1, 6)
}
#: SHA-256 of NIST's files with "\n" line ends (as read in text mode; SciPy ships Norris so).
SHA256 = {
    "Norris": "cc3fd14d1c5fa891d5653000c9d7732c30db842cca49fc051abde1c19d67ab7d",
    "Pontius": "4a48abd813af0d8dc78f8a0762d353d34b73b2fffaa07e266b69fae7b2b0669d",
    "Longley": "c58ef65a2699826d55f134ddef27d09b9fb6ab4499fdd49a408b4cd5a63dc890",
    "Wampler1": "6e86af8620ba02368f0c61ee4065bf00e63e828a1b4914979747195c41e7a976",
    "Wampler2": "ac45014c4c0d3744d9b92fa918d8f09afade7c2793a89afd5ce796334d9e215b",
    "Wampler3": "f30660a33ca97f89f05aec66ad9d8a9b7b1b352d5c09e2dae7bd85515ed699cb",
    "Wampler4": "db0f095b52778a8252b4ad9dafca7a8cf737be2c3d8e913832e84370dfb9947c",
    "Wampler5": "dd00873dea76a3adb0f7e01be4a9d96f368983cb4be1a89517963a24d3d12afa",
    "Filip": "1e8cb9a4644b1c6a8b1038eb46c59543814fa2a8d1ca31cb833040a75bf6a151",
}
#: SHA-256 of the files as NIST serves them (CRLF): equal to the pins of an independent StRD
#: test suite, so these are NIST's bytes (see tests/reference/data/README.md).
SHA256_CRLF = {
    "Norris": "5ab6906c68a9c4b2eb1661c0cd7d2a09f5a469a6d4e05b6b691f190f5f7b944f",
    "Pontius": "de60baa5dc66fd804f9316f895bc5aa2b8f791c09d1ecc1ec39f8b199b8c15c7",
    "Longley": "fc4b0c824f8f0b834eb8e7d1c4c7e0b3cebdd7987bcb085e8f5e1007582480ea",
    "Wampler1": "8bcd6f00dbe8c307ebc5c971e12b950eb3cdb75afbc2b38573082b5fcb0d7fbc",
    "Wampler2": "01ba5f08b5b9f84431f3754216e006939a80264a1caa69fe08b3cbc543f9ee3e",
    "Wampler3": "c5b025f6ebf0365de92d80e478ad826b01a6dfdafb71964ea8bae7eec993ce53",
    "Wampler4": "dcff32075a52ecf31af70dad340776237544b1a29b5034a40f8b3e6b607cf9c1",
    "Wampler5": "c4e260a6638db61287bfea75a2dd3b324c86c5d40931ddc6d8fab0c0305ffa39",
    "Filip": "403b34689e401d915cb28bd69311d3ca5c3007d88d3b670b00e3203042315072",
}
LRE_CAP = 15.0


@dataclass(frozen=True)
class StrdSet:
    """One dataset: the data as printed (text, for exact arithmetic) and the certified values."""

    name: str
    source: str
    y_text: tuple[str, ...]
    x_text: tuple[tuple[str, ...], ...]  # rows of predictor values
    coef: tuple[float, ...]
    sd: tuple[float, ...]

    @property
    def y(self) -> np.ndarray:
        return np.array([float(v) for v in self.y_text])

    @property
    def x(self) -> np.ndarray:
        return np.array([[float(v) for v in row] for row in self.x_text])

    @property
    def factor_names(self) -> tuple[str, ...]:
        return (
            tuple(f"x{j + 1}" for j in range(len(self.x_text[0])))
            if DEGREE[self.name] is None
            else ("x",)
        )

    @property
    def terms(self) -> list[str]:
        deg = DEGREE[self.name]
        if deg is None:
            return list(self.factor_names)
        return ["x"] + [f"x^{k}" for k in range(2, deg + 1)]


def normalized_sha256(text: str) -> str:
    return hashlib.sha256(text.replace("\r\n", "\n").encode()).hexdigest()


def parse_dat(text: str, name: str, source: str) -> StrdSet:
    """Read a NIST StRD linear-regression ``.dat`` file (certified values and data)."""
    lines = text.replace("\r\n", "\n").split("\n")
    coef, sd = [], []
    start = None
    for i, line in enumerate(lines):
        m = re.match(r"\s*B(\d+)\s+(\S+)\s+(\S+)", line)
        if m and start is None:
            coef.append(float(m.group(2)))
            sd.append(float(m.group(3)))
        if line.startswith("Data:") and "Response" not in line:
            start = i + 1
    if start is None or not coef:
        raise ValueError(f"{name}: not a NIST StRD linear-regression file")
    rows = [ln.split() for ln in lines[start:] if ln.strip()]
    return StrdSet(
        name=name,
        source=source,
        y_text=tuple(r[0] for r in rows),
        x_text=tuple(tuple(r[1:]) for r in rows),
        coef=tuple(coef),
        sd=tuple(sd),
    )


def strd_dir() -> Path | None:
    """Where NIST's files are: ``$HONED_NIST_STRD_DIR`` or the steering repo's shared/."""
    candidates = []
    if os.environ.get("HONED_NIST_STRD_DIR"):
        candidates.append(Path(os.environ["HONED_NIST_STRD_DIR"]))
    candidates += [
        ROOT / "shared" / "reference" / "nist-strd",
        ROOT.parent / "shared" / "reference" / "nist-strd",
    ]
    for c in candidates:
        if (c / "Filip.dat").is_file():
            return c
    return None


def exact_solution(s: StrdSet) -> tuple[list[Fraction], list[Decimal]]:
    """Least squares in exact rational arithmetic on the printed data (normal equations are
    exact here), standard deviations to 40 digits: an independent derivation of the certified
    values."""
    getcontext().prec = 40
    deg = DEGREE[s.name]
    ys = [Fraction(v) for v in s.y_text]
    if deg is None:
        X = [[Fraction(1)] + [Fraction(v) for v in row] for row in s.x_text]
    else:
        X = [[Fraction(row[0]) ** k for k in range(deg + 1)] for row in s.x_text]
    n, p = len(X), len(X[0])
    A = [[sum(X[i][a] * X[i][b] for i in range(n)) for b in range(p)] for a in range(p)]
    rhs = [sum(X[i][a] * ys[i] for i in range(n)) for a in range(p)]
    inv = _exact_inverse(A)
    beta = [sum(inv[a][b] * rhs[b] for b in range(p)) for a in range(p)]
    sse = sum((ys[i] - sum(X[i][a] * beta[a] for a in range(p))) ** 2 for i in range(n))
    s2 = sse / (n - p)
    sd = [
        (Decimal(v.numerator) / Decimal(v.denominator)).sqrt()
        for v in (inv[a][a] * s2 for a in range(p))
    ]
    return beta, sd


def _exact_inverse(A: list[list[Fraction]]) -> list[list[Fraction]]:
    n = len(A)
    M = [row[:] + [Fraction(int(i == j)) for j in range(n)] for i, row in enumerate(A)]
    for c in range(n):
        piv = next(r for r in range(c, n) if M[r][c] != 0)
        M[c], M[piv] = M[piv], M[c]
        pc = M[c][c]
        M[c] = [v / pc for v in M[c]]
        for r in range(n):
            if r != c and M[r][c] != 0:
                f = M[r][c]
                M[r] = [a - f * b for a, b in zip(M[r], M[c], strict=True)]
    return [row[n:] for row in M]


def _generated(name: str) -> StrdSet:
    """Wampler1/2: y = sum_k b_k x^k, x = 0..20, exactly (Wampler 1970; NIST's generated data)."""
    b = [Fraction(1)] * 6 if name == "Wampler1" else [Fraction(1, 10**k) for k in range(6)]
    xs = range(21)
    ys = [sum(bk * x**k for k, bk in enumerate(b)) for x in xs]
    text = [str(Decimal(y.numerator) / Decimal(y.denominator)) for y in ys]
    return StrdSet(
        name=name,
        source="generated (Wampler 1970 construction)",
        y_text=tuple(text),
        x_text=tuple((str(x),) for x in xs),
        coef=tuple(float(v) for v in b),
        sd=(0.0,) * 6,
    )


#: Filip's certified coefficients B0..B10 as NIST prints them (Filip.dat): the polynomial of the
#: Filip-conditioned set below.
FILIP_B = ("-1467.48961422980", "-2772.17959193342", "-2316.37108160893", "-1127.97394098372",
           "-354.478233703349", "-75.1242017393757", "-10.8753180355343", "-1.06221498588947",
           "-0.670191154593408E-01", "-0.246781078275479E-02", "-0.402962525080404E-04")  # fmt: skip


def _filip_like() -> StrdSet:
    """A Filip-conditioned set with exact truth, for when NIST's Filip.dat is not beside us.

    82 points x_i = -8.781464495 + 5.6494620950 i / 81 printed to 10 decimals (Filip's x range
    and size), y = Filip's certified polynomial plus a deterministic residual of Filip's size
    (0.0033 * sin(7 i), printed to 10 decimals).  The model matrix of the 10th-degree
    polynomial is then as ill-conditioned as Filip's (condition number of the raw matrix
    ~1e15); the truth is the exact rational least-squares solution of the printed numbers.
    """
    b = [Decimal(v) for v in FILIP_B]
    xs, ys = [], []
    q = Decimal("1e-10")
    with localcontext() as ctx:  # the same digits whatever the caller's context
        ctx.prec = 50
        for i in range(82):
            x = (Decimal("-8.781464495") + Decimal("5.6494620950") * i / 81).quantize(q)
            y = sum(bk * x**k for k, bk in enumerate(b)) + Decimal(0.0033 * math.sin(7 * i))
            xs.append(str(x))
            ys.append(str(y.quantize(q)))
    s = StrdSet(
        name="FilipLike",
        source="generated (Filip-conditioned, exact truth)",
        y_text=tuple(ys),
        x_text=tuple((x,) for x in xs),
        coef=(),
        sd=(),
    )
    beta, sd = exact_solution(s)
    return StrdSet(
        name=s.name,
        source=s.source,
        y_text=s.y_text,
        x_text=s.x_text,
        coef=tuple(float(v) for v in beta),
        sd=tuple(float(v) for v in sd),
    )


def _longley_statsmodels() -> StrdSet | None:
    try:
        import statsmodels.datasets.longley as mod
    except ImportError:  # pragma: no cover
        return None
    path = Path(mod.__file__).with_name("longley.csv")
    rows = [ln.split(",") for ln in path.read_text().strip().splitlines()[1:]]
    ys = tuple(r[1] for r in rows)
    xs = tuple(tuple(r[2:]) for r in rows)
    s = StrdSet(
        name="Longley",
        source="statsmodels datasets (exact truth)",
        y_text=ys,
        x_text=xs,
        coef=(),
        sd=(),
    )
    beta, sd = exact_solution(s)
    return StrdSet(
        name="Longley",
        source=s.source,
        y_text=ys,
        x_text=xs,
        coef=tuple(float(b) for b in beta),
        sd=tuple(float(v) for v in sd),
    )


def available_sets() -> list[StrdSet]:
    """NIST's nine files when present, else the sets the test environment ships (see above)."""
    folder = strd_dir()
    out: list[StrdSet] = []
    if folder is not None:
        for name in NAMES:
            text = (folder / f"{name}.dat").read_text()
            if normalized_sha256(text) != SHA256[name]:
                raise ValueError(f"{folder / name}.dat is not NIST's file (SHA-256 differs)")
            out.append(parse_dat(text, name, f"NIST StRD {name}.dat"))
        return out
    import scipy

    norris = (
        Path(scipy.__file__).parent / "stats" / "tests" / "data" / "nist_linregress" / "Norris.dat"
    )
    if norris.is_file() and normalized_sha256(norris.read_text()) == SHA256["Norris"]:
        out.append(parse_dat(norris.read_text(), "Norris", "NIST StRD Norris.dat (SciPy's copy)"))
    longley = _longley_statsmodels()
    if longley is not None:
        out.append(longley)
    out += [_generated("Wampler1"), _generated("Wampler2"), _filip_like()]
    return out


def lre(estimate: float, certified: float) -> float:
    """Log relative error (absolute where the certified value is 0), capped at 15 digits."""
    err = abs(estimate - certified)
    if err == 0:
        return LRE_CAP
    value = -math.log10(err / abs(certified)) if certified != 0 else -math.log10(err)
    return min(max(value, 0.0), LRE_CAP)


@dataclass(frozen=True)
class Measured:
    coef: tuple[float, ...]
    sd: tuple[float, ...]


def _bounds(s: StrdSet, coded: bool) -> dict[str, tuple[float, float]]:
    x = s.x
    if not coded:
        return {n: (-1.0, 1.0) for n in s.factor_names}  # identity coding: the raw values
    return {n: (float(x[:, j].min()), float(x[:, j].max())) for j, n in enumerate(s.factor_names)}


def honed_estimates(s: StrdSet, *, coded: bool) -> Measured:
    """``fit_response_surface`` coefficients and standard errors in natural units."""
    data = {n: s.x[:, j] for j, n in enumerate(s.factor_names)} | {"y": s.y}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = fit_response_surface(data, _bounds(s, coded), "y", model=s.terms)
    order = ["Intercept", *(t.replace("^", "^") for t in s.terms)]
    return Measured(
        coef=tuple(fit.natural[t] for t in order), sd=tuple(fit.natural_stderr[t] for t in order)
    )


def numpy_estimates(s: StrdSet, *, coded: bool) -> Measured:
    """``numpy.linalg.lstsq`` on the same model matrix (SVD covariance), mapped to natural units
    with the same exact substitution as honed."""
    bounds = _bounds(s, coded)
    low = np.array([b[0] for b in bounds.values()])
    high = np.array([b[1] for b in bounds.values()])
    z = (2 * s.x - (high + low)) / (high - low)
    deg = DEGREE[s.name]
    if deg is None:
        exps = [tuple(int(i == j) for i in range(z.shape[1])) for j in range(-1, z.shape[1])]
    else:
        exps = [(k,) for k in range(deg + 1)]
    X = np.column_stack([np.prod(z ** np.array(e), axis=1) for e in exps])
    y = s.y
    beta = np.linalg.lstsq(X, y, rcond=None)[0]
    _, sv, vt = np.linalg.svd(X, full_matrices=False)
    resid = y - X @ beta
    s2 = float(resid @ resid) / (X.shape[0] - X.shape[1])
    keep = sv > sv[0] * max(X.shape) * np.finfo(float).eps
    V = vt[keep].T / sv[keep]
    cov = V @ V.T * s2
    monos, T = _natural_transform(exps, list(bounds), low, high)
    idx = [monos.index(e) for e in exps]
    nat = (T @ beta)[idx]
    nat_sd = np.sqrt(np.maximum(np.diag(T @ cov @ T.T), 0))[idx]
    return Measured(coef=tuple(nat.tolist()), sd=tuple(nat_sd.tolist()))


def lre_table(sets: list[StrdSet]) -> list[dict[str, object]]:
    """Per set and coefficient: LRE of coefficient and SE, honed and numpy, raw and coded."""
    rows = []
    for s in sets:
        est = {
            (who, coded): fn(s, coded=coded)
            for who, fn in (("honed", honed_estimates), ("numpy", numpy_estimates))
            for coded in (False, True)
        }
        for j in range(len(s.coef)):
            row: dict[str, object] = {"set": s.name, "term": f"B{j}"}
            for (who, coded), m in est.items():
                tag = f"{who} {'coded' if coded else 'raw'}"
                row[f"{tag} coef"] = lre(m.coef[j], s.coef[j])
                row[f"{tag} SE"] = lre(m.sd[j], s.sd[j])
            rows.append(row)
    return rows


def markdown(rows: list[dict[str, object]]) -> str:
    cols = list(rows[0])
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        out.append(
            "| "
            + " | ".join(f"{v:.1f}" if isinstance(v, float) else str(v) for v in r.values())
            + " |"
        )
    return "\n".join(out)


if __name__ == "__main__":  # pragma: no cover
    sets = available_sets()
    print(f"sets: {', '.join(f'{s.name} ({s.source})' for s in sets)}\n")
    print(markdown(lre_table(sets)))
