"""DOE files: run tables (CSV or spreadsheet), optimization specs (TOML), the paper's data.

The spec format -- every key, its type, default and meaning, with examples -- is documented in
``docs/doe.md`` (the short form is in DESIGN.md, "Optimization spec").  Every mistake in a spec
becomes one :class:`~honed.errors.InputError` naming the file, the table (``[responses.T]``)
and the fix.  :func:`load_optimization_spec` only reads and checks: it returns a plain
:class:`OptimizationSpec` (names, numbers, units, equation text, data paths); fitting the
``data = "runs.csv"`` responses and building the objective is the workflow's job
(:func:`honed.workflows.doe.build_problem`).

A spec is a set of top-level tables (:data:`SPEC_SECTIONS`), each read by its own function
(``_factors``, ``_response``, ``_options``) into a field of :class:`OptimizationSpec`; a new
table (``[region]``, say) is one more name there, one more reader and one more field.

Run tables are read by name through :mod:`honed.io.tables` (any column order, extra columns
ignored, ``name [unit]`` headers, ``;``/tab separators, decimal commas, ``.xlsx``/``.ods``);
:func:`infer_factors` finds the factors of a table when none are named, and says how.
"""

from __future__ import annotations

import difflib
import io
import keyword
import math
import os
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from honed.errors import InputError
from honed.io._guard import regular_file, shown

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from honed.doe.desirability import DesirabilityGoal
    from honed.doe.optimize import Region
    from honed.io.tables import TableData

__all__ = [
    "BOOKKEEPING_COLUMNS",
    "FACTOR_KEYS",
    "OPTION_KEYS",
    "PAPER_GROUPS",
    "REGION_KEYS",
    "RESPONSE_KEYS",
    "SPEC_GOALS",
    "SPEC_OBJECTIVES",
    "SPEC_SECTIONS",
    "FactorInference",
    "OptimizationSpec",
    "ResponseSpec",
    "infer_factors",
    "load_optimization_spec",
    "paper_spec_path",
    "read_doe_data",
    "spec_keys",
    "read_paper_table3",
]

#: Tolerance groups of Subhas et al. (2000) with a shipped spec (Table 6).
PAPER_GROUPS = ("II", "III", "IV")
_GROUP_FILES = {
    "II": "subhas2000_group2.toml",
    "III": "subhas2000_group3.toml",
    "IV": "subhas2000_group4.toml",
}
#: Top-level tables of a spec, in the order they are read.
SPEC_SECTIONS = ("factors", "responses", "region", "options")
#: Keys of a ``[factors.NAME]`` table: a numeric factor (low, high, step, unit) or a text
#: factor (levels, with an optional categorical goal and its values).
FACTOR_KEYS = ("low", "high", "step", "unit", "levels", "goal", "values")
#: Keys of a ``[responses.NAME]`` table.
RESPONSE_KEYS = (
    "unit",
    "equation",
    "data",
    "model",
    "reduce",
    "goal",
    "low",
    "high",
    "target",
    "shape",
    "shape_high",
    "weight",
    "points",
)
#: Keys of the ``[region]`` table (DESIGN.md "Contract additions").
REGION_KEYS = ("sphere", "constraints", "box")
#: Keys of the ``[options]`` table.
OPTION_KEYS = (
    "seed",
    "n_alternatives",
    "n_screen",
    "n_starts",
    "n_candidates",
    "objective",
    "level",
    "strict",
)
_WHOLE_OPTIONS = ("seed", "n_alternatives", "n_screen", "n_starts", "n_candidates")
#: Goals of a spec response (``none``: reported, not optimized).
SPEC_GOALS = ("maximize", "minimize", "target", "box", "piecewise", "none")
#: ``[options] objective``: D of the predicted means, or of the unfavourable prediction bounds
#: (the names of :data:`honed.doe.optimize.OBJECTIVES`).
SPEC_OBJECTIVES = ("mean", "pessimistic")
_SPEC_KEYS = {
    "factors": FACTOR_KEYS,
    "responses": RESPONSE_KEYS,
    "region": REGION_KEYS,
    "options": OPTION_KEYS,
}


def spec_keys(table: str) -> tuple[str, ...]:
    """The keys a spec table accepts: ``spec_keys("factors")`` includes ``"unit"``.

    Parameters
    ----------
    table : {"factors", "responses", "region", "options"}

    Examples
    --------
    >>> "sphere" in spec_keys("region")
    True
    """
    if table not in _SPEC_KEYS:
        raise InputError(
            f"spec table {table!r} does not exist; the tables are {', '.join(SPEC_SECTIONS)}"
        )
    return _SPEC_KEYS[table]


def _data_dir() -> Any:
    return resources.files("honed") / "data" / "doe"


def read_paper_table3() -> pd.DataFrame:
    """Table 3 of Subhas et al. (2000), embedded in the package (20 runs, 11 columns)."""
    import pandas as pd

    text = (_data_dir() / "subhas2000_table3.csv").read_text(encoding="utf-8")
    return pd.read_csv(io.StringIO(text), comment="#")


def paper_spec_path(group: str) -> Any:
    """The shipped optimization spec of tolerance group ``II``, ``III`` or ``IV`` (Table 6)."""
    if group not in _GROUP_FILES:
        raise InputError(f"tolerance group {group!r} has no spec; choose one of II, III, IV")
    return _data_dir() / _GROUP_FILES[group]


def read_doe_data(
    path: str | os.PathLike[str],
    factors: Sequence[str] | None,
    responses: Sequence[str],
    *,
    categorical: Sequence[str] = (),
    block: str | None = None,
    auto: Sequence[str] = (),
    infer: bool = False,
    sep: str | None = None,
    decimal: str | None = None,
    sheet: str | int | None = None,
) -> TableData:
    """Read a DOE run table by column name: the factors (natural units) and the responses.

    Parameters
    ----------
    path : path-like
        CSV (``,``, ``;`` or tab separated, decimal points or commas) or spreadsheet
        (``.xlsx``, ``.xls``, ``.ods``); ``name [unit]`` headers give units.
    factors : sequence of str or None
        Numeric factor columns (None: none).
    responses : sequence of str
        Response columns (numbers).
    categorical : sequence of str
        Text factor columns.
    block : str, optional
        Block column (text or numbers).
    auto : sequence of str
        Factor columns read as numbers when every cell is one, else as text (a factor whose
        range or levels come from the data).
    infer : bool
        Read every other column too, as numbers where all its cells are numbers, else as text
        (for :func:`infer_factors`).
    sep, decimal, sheet
        As :func:`honed.io.tables.read_columns` (detected when not given).

    Returns
    -------
    TableData
        A mapping of column name to array (the core's fit functions take it as a DataFrame),
        with the header's units and how the file was read.
    """
    from honed.io.tables import Column, read_columns

    columns = [Column(n) for n in factors or ()]
    columns += [Column(n, "text") for n in categorical]
    columns += [Column(n) for n in responses]
    columns += [Column(n, "auto") for n in auto]
    if block is not None:
        columns.append(Column(block, "auto"))
    return read_columns(
        path,
        columns,
        what="doe data",
        min_rows=2,
        sep=sep,
        decimal=decimal,
        sheet=sheet,
        others="auto" if infer else "raw",
    )


#: Columns that hold bookkeeping, not factors (never inferred as factors; case-insensitive).
BOOKKEEPING_COLUMNS = (
    "run",
    "runs",
    "trial",
    "std",
    "std_order",
    "standard_order",
    "order",
    "run_order",
    "point_type",
    "treatment",
    "id",
)


@dataclass(frozen=True, slots=True, kw_only=True)
class FactorInference:
    """Factors found in a run table: ``factors`` as the fit takes them, ``notes`` saying how.

    ``factors`` maps a numeric factor to its ``(min, max)`` over the runs (coded -1..+1) and
    a text factor to its levels (first = reference); ``notes`` has one sentence per decision
    (the ranges taken from the data, each column left out and why).
    """

    factors: dict[str, tuple[float, float] | tuple[str, ...]]
    notes: tuple[str, ...]


def _distinct(values: Any) -> list[Any]:
    seen: dict[Any, None] = {}
    for v in values:
        seen.setdefault(v.item() if hasattr(v, "item") else v, None)
    return list(seen)


def _level_sort(levels: Sequence[str]) -> tuple[str, ...]:
    try:
        return tuple(sorted(levels, key=float))
    except ValueError:
        return tuple(sorted(levels))


def infer_factors(
    table: Mapping[str, Any] | Any,
    responses: Sequence[str],
    *,
    block: str | None = None,
    given: Sequence[str] = (),
    ignore: Sequence[str] = (),
) -> FactorInference:
    """The factors of a run table when none are named: the columns set at a few levels.

    A column is a factor when it is not a response, the block, one of ``given`` or ``ignore``
    or a bookkeeping column (:data:`BOOKKEEPING_COLUMNS`: ``run``, ``point_type``, ...), and
    it takes at most ``max(3, n/2)`` distinct values in the ``n`` runs (a designed factor is
    set at a few levels; a response, an id or a measured covariate varies from run to run).
    A numeric factor's coding range is its minimum and maximum over the runs (for a central
    composite design that is the axial distance, not the cube: name the factor with its
    levels to code the cube as -1..+1); a text column is a categorical factor.

    Parameters
    ----------
    table : mapping or DataFrame
        Columns by name (numbers or text).
    responses : sequence of str
        The response columns (never factors).
    block : str, optional
        The block column (never a factor).
    given : sequence of str
        Factors already named (not inferred again).
    ignore : sequence of str
        Columns to leave out.

    Returns
    -------
    FactorInference

    Raises
    ------
    InputError
        No column qualifies as a factor.

    Examples
    --------
    >>> table = {"run": [1, 2, 3, 4, 5], "v": [10.0, 38, 10, 38, 24], "tool": ["A", "A", "B", "B", "A"],
    ...          "T": [6.0, 5.0, 12.0, 7.5, 7.0]}
    >>> found = infer_factors(table, ["T"])
    >>> found.factors
    {'v': (10.0, 38.0), 'tool': ('A', 'B')}
    """
    cols = getattr(table, "columns", None)
    names = [str(c) for c in (cols if cols is not None else table.keys())]
    skip = {*responses, *given, *ignore, *([block] if block else [])}
    factors: dict[str, tuple[float, float] | tuple[str, ...]] = {}
    ranged: list[str] = []
    notes: list[str] = []
    left_out: list[str] = []
    for name in names:
        if name in skip:
            continue
        if name.lower() in BOOKKEEPING_COLUMNS:
            left_out.append(f"{name} (bookkeeping)")
            continue
        raw = table[name]
        values = np.asarray(raw.to_numpy() if hasattr(raw, "to_numpy") else raw)
        n = int(values.size)
        numeric = values.dtype.kind in "fiu"
        if not numeric:
            try:
                values = values.astype(float)
                numeric = True
            except (TypeError, ValueError):
                values = np.array([str(v).strip() for v in values.ravel()], dtype=str)
        if numeric and not np.all(np.isfinite(values)):
            left_out.append(f"{name} (empty or non-finite cells)")
            continue
        if not numeric and np.any(values == ""):
            left_out.append(f"{name} (empty cells)")
            continue
        distinct = _distinct(values.ravel())
        if len(distinct) < 2:
            left_out.append(f"{name} (constant)")
            continue
        if len(distinct) > max(3, n / 2):
            left_out.append(f"{name} ({len(distinct)} different values in {n} runs, as a response)")
            continue
        if numeric:
            factors[name] = (float(np.min(values)), float(np.max(values)))
            ranged.append(name)
        else:
            factors[name] = _level_sort([str(v) for v in distinct])
    if not factors:
        raise InputError(
            "found no factor column in the data (columns: "
            + ", ".join(names)
            + "); name the factors with --factor NAME=LOW:HIGH (or NAME alone to take its range "
            "from the data)"
        )
    described = [
        f"{n} {v[0]:g}..{v[1]:g}" if n in ranged else f"{n} ({', '.join(map(str, v))})"
        for n, v in factors.items()
    ]
    notes.append(
        "factors inferred from the data (the columns other than the response"
        + (", the block" if block else "")
        + " and bookkeeping): "
        + "; ".join(described)
        + (" (numeric ranges are the data's minimum and maximum, coded -1..+1)" if ranged else "")
    )
    if left_out:
        notes.append("not taken as factors: " + ", ".join(left_out))
    return FactorInference(factors=factors, notes=tuple(notes))


@dataclass(frozen=True, slots=True, kw_only=True)
class ResponseSpec:
    """One ``[responses.NAME]`` table of a spec, checked but not evaluated.

    Exactly one of ``equation`` (the text, already checked against the factor names) and
    ``data`` (the run table, resolved against the spec's folder) is set.  ``goal`` is the
    desirability wanted (``"none"``: reported only, then ``goal_spec`` is None).
    """

    name: str
    where: str
    equation: str | None = None
    data: Path | None = None
    model: str | list[str] = "quadratic"
    reduce: float | None = None
    goal: str = "none"
    goal_spec: DesirabilityGoal | None = None
    unit: str = ""


@dataclass(frozen=True, slots=True, kw_only=True)
class OptimizationSpec:
    """A checked optimization spec: plain names and numbers (nothing fitted or compiled).

    Attributes
    ----------
    path : str
        The spec file as given (messages name it).
    factors : dict
        ``name -> (low, high)`` of the numeric factors, in natural units.
    steps : dict
        ``name -> step`` of a discrete search, or None (continuous).
    responses : dict
        ``name -> ResponseSpec``, in spec order.
    options : dict
        The ``[options]`` table: whole numbers (``seed``, ``n_alternatives``, ``n_screen``,
        ``n_starts``, ``n_candidates``), ``objective`` (text), ``level`` (0 to 1) and
        ``strict`` (true/false); only the keys the spec gives.
    units : dict
        ``name -> unit`` of the factors and responses that give ``unit = "..."``.
    levels : dict
        ``name -> levels`` of the text factors (``levels = ["A", "B"]``), searched over.
    categorical : dict
        ``name -> DesirabilityGoal`` (``goal = "categorical"``) of the text factors that
        have one.
    region : Region or None
        The ``[region]`` table (sphere radius in coded units, linear constraints in natural
        units, whether the box applies); None: the factor box only.
    """

    path: str
    factors: dict[str, tuple[float, float]]
    steps: dict[str, float | None]
    responses: dict[str, ResponseSpec]
    options: dict[str, Any] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    levels: dict[str, tuple[str, ...]] = field(default_factory=dict)
    categorical: dict[str, DesirabilityGoal] = field(default_factory=dict)
    region: Region | None = None

    @property
    def goals(self) -> dict[str, DesirabilityGoal]:
        """The desirability goals of the responses that have one, in spec order."""
        return {name: r.goal_spec for name, r in self.responses.items() if r.goal_spec is not None}


def _unknown(keys: Any, allowed: Sequence[str], where: str) -> None:
    for key in keys:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1, cutoff=0.6)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise InputError(
                f"{where} has the unknown key {shown(key)}{hint}; allowed keys are {', '.join(allowed)}"
            )


def _number(
    table: Mapping[str, Any], key: str, where: str, *, required: bool = True
) -> float | None:
    if key not in table:
        if required:
            raise InputError(f"{where} needs {key} = <number>")
        return None
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(f"{where}: {key} must be a finite number; got {shown(value)}")
    return float(value)


def _read_toml(path: str | os.PathLike[str] | Any) -> tuple[dict[str, Any], Path]:
    """The parsed TOML of a spec file (or resource) and the folder its data paths are in."""
    label = str(path)
    try:
        if hasattr(path, "read_bytes") and not isinstance(path, str | os.PathLike):
            raw, base = path.read_bytes(), Path(".")
        else:
            file = regular_file(path, what="spec", kind="TOML")  # a FIFO would hang
            raw, base = file.read_bytes(), file.parent
        return tomllib.loads(raw.decode("utf-8")), base
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"spec file {label} is not valid TOML ({exc})") from None
    except UnicodeDecodeError:
        raise InputError(f"spec file {label} is not UTF-8 text") from None


def _unit(table: Mapping[str, Any], where: str) -> str:
    """The ``unit = "m/min"`` of a factor or response table ("" when not given)."""
    unit = table.get("unit", "")
    if not isinstance(unit, str) or any(ch in unit for ch in "[]\n\r\t") or len(unit) > 40:
        raise InputError(
            f'{where}: unit must be a short text such as "m/min" or "µm" (no brackets); got '
            f"{shown(unit)}"
        )
    return unit.strip()


def _factors(
    table: Any, where_file: str
) -> tuple[
    dict[str, tuple[float, float]],
    dict[str, Any],
    dict[str, str],
    dict[str, tuple[str, ...]],
    dict[str, DesirabilityGoal],
]:
    from honed.doe.expressions import FUNCTIONS

    if not isinstance(table, dict) or not table:
        raise InputError(f"{where_file} has no [factors.NAME] tables; add one per factor")
    factors: dict[str, tuple[float, float]] = {}
    steps: dict[str, float | None] = {}
    units: dict[str, str] = {}
    levels: dict[str, tuple[str, ...]] = {}
    categorical: dict[str, DesirabilityGoal] = {}
    for name, entry in table.items():
        where = f"{where_file}, [factors.{name}]"
        if not name.isidentifier() or keyword.iskeyword(name) or name in FUNCTIONS:
            raise InputError(
                f"{where}: {name!r} cannot be a factor name; use letters, digits and _ "
                "(not a function name)"
            )
        if not isinstance(entry, dict):
            raise InputError(f"{where} must be a table with low and high")
        _unknown(entry, FACTOR_KEYS, where)
        if unit := _unit(entry, where):
            units[name] = unit
        if "levels" in entry:
            levels[name], goal = _text_factor(entry, where)
            if goal is not None:
                categorical[name] = goal
            continue
        for key in ("goal", "values"):
            if key in entry:
                raise InputError(
                    f'{where}: {key} belongs to a text factor; give it levels = ["A", "B"] '
                    "or move the goal to a [responses.NAME] table"
                )
        low = _number(entry, "low", where)
        high = _number(entry, "high", where)
        assert low is not None and high is not None
        if not low < high:
            raise InputError(f"{where}: low must be < high; got low={low:g}, high={high:g}")
        factors[name] = (low, high)
        step = _number(entry, "step", where, required=False)
        if step is not None:
            count = (high - low) / step if step > 0 else -1.0
            if step <= 0 or abs(count - round(count)) > 1e-6 * max(1.0, count):
                raise InputError(
                    f"{where}: step {step:g} must be > 0 and divide high - low = {high - low:g}"
                )
        steps[name] = step
    if not factors:
        raise InputError(
            f"{where_file} has only text factors; add a numeric [factors.NAME] with low and high"
        )
    return factors, steps, units, levels, categorical


def _text_factor(
    entry: Mapping[str, Any], where: str
) -> tuple[tuple[str, ...], DesirabilityGoal | None]:
    """The levels of a text factor and its categorical goal (None without one)."""
    from honed.doe.desirability import DesirabilityGoal

    for key in ("low", "high", "step"):
        if key in entry:
            raise InputError(
                f"{where}: a text factor has levels, not {key}; remove {key} (or levels, for a "
                "numeric factor)"
            )
    raw = entry["levels"]
    if (
        not isinstance(raw, list)
        or not raw
        or not all(isinstance(v, str | int | float) and not isinstance(v, bool) for v in raw)
    ):
        raise InputError(f'{where}: levels must be a list of level names, e.g. ["A", "B"]')
    names = tuple(str(v).strip() for v in raw)
    if len(set(names)) != len(names) or "" in names:
        raise InputError(f"{where}: levels must be distinct, non-empty names; got {list(names)}")
    goal = entry.get("goal")
    if goal is None:
        if "values" in entry:
            raise InputError(f'{where}: values needs goal = "categorical"')
        return names, None
    if goal != "categorical":
        raise InputError(
            f'{where}: a text factor\'s goal must be "categorical" (d of each level in values); '
            f"got {shown(goal)}"
        )
    values = entry.get("values")
    if not isinstance(values, dict):
        raise InputError(
            f'{where}: goal = "categorical" needs values = {{{names[0]} = 1.0, ...}}, the d of '
            "each level"
        )
    given = {str(k) for k in values}
    if given != set(names):
        missing = [n for n in names if n not in given]
        extra = sorted(given - set(names))
        what = "; ".join(
            part
            for part in (
                f"missing {', '.join(missing)}" if missing else "",
                f"not a level: {', '.join(extra)}" if extra else "",
            )
            if part
        )
        raise InputError(f"{where}: values must give d for every level and only those ({what})")
    for level, value in values.items():
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(
                f"{where}: values.{level} must be a number in [0, 1]; got {shown(value)}"
            )
    try:
        spec = DesirabilityGoal(
            goal="categorical", values={str(k): float(v) for k, v in values.items()}
        )
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    return names, spec


def _goal(table: Mapping[str, Any], where: str) -> tuple[str, DesirabilityGoal | None]:
    from honed.doe.desirability import DesirabilityGoal

    goal = table.get("goal", "none")
    if goal not in SPEC_GOALS:
        hint = (
            " (categorical goals belong to text factors: [factors.NAME] with levels)"
            if goal == "categorical"
            else ""
        )
        raise InputError(
            f"{where}: goal {shown(goal)} is not supported{hint}; choose "
            + ", ".join(SPEC_GOALS[:-1])
            + " or none"
        )
    if goal == "none":
        for key in ("low", "high", "target", "points"):
            if key in table:
                raise InputError(
                    f"{where}: {key} needs a goal (maximize, minimize, target, box, piecewise)"
                )
        return goal, None
    if goal != "target" and "target" in table:
        raise InputError(f'{where}: target needs goal = "target"; remove it or change the goal')
    if goal == "piecewise":
        return goal, _piecewise(table, where)
    if "points" in table:
        raise InputError(f'{where}: points needs goal = "piecewise"; remove it or change the goal')
    if goal == "box":
        for key in ("shape", "shape_high"):
            if key in table:
                raise InputError(
                    f"{where}: a box goal has no {key} (d is 1 inside low..high, 0 outside); "
                    f"remove {key}"
                )
    low = _number(table, "low", where)
    high = _number(table, "high", where)
    target = _number(table, "target", where, required=goal == "target")
    extras = {
        key: value
        for key in ("shape", "shape_high", "weight")
        if (value := _number(table, key, where, required=False)) is not None
    }
    try:
        spec = DesirabilityGoal(
            goal=goal, low=float(low or 0.0), high=float(high or 0.0), target=target, **extras
        )
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    return goal, spec


def _piecewise(table: Mapping[str, Any], where: str) -> DesirabilityGoal:
    """A ``goal = "piecewise"`` response: ``points = [[y, d], ...]`` (R's ``dArb``)."""
    from honed.doe.desirability import DesirabilityGoal

    for key in ("low", "high", "shape", "shape_high"):
        if key in table:
            raise InputError(
                f"{where}: a piecewise goal takes its range from points, not {key}; remove {key}"
            )
    points = table.get("points")
    example = "points = [[0.2, 1.0], [0.5, 0.6], [0.8, 0.0]]"
    if not isinstance(points, list) or not all(
        isinstance(p, list)
        and len(p) == 2
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in p)
        for p in points
    ):
        raise InputError(
            f'{where}: goal = "piecewise" needs points as [y, d] pairs of numbers, e.g. {example}'
        )
    weight = _number(table, "weight", where, required=False)
    try:
        return DesirabilityGoal(
            goal="piecewise",
            points=[(float(y), float(d)) for y, d in points],
            **({"weight": weight} if weight is not None else {}),
        )
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def _response(
    name: str,
    table: Any,
    *,
    where: str,
    factors: Sequence[str],
    numeric: Sequence[str],
    base: Path,
) -> ResponseSpec:
    from honed.doe.expressions import parse_expression

    if not isinstance(table, dict):
        raise InputError(f"{where} must be a table with an equation or data")
    _unknown(table, RESPONSE_KEYS, where)
    if name in factors:
        raise InputError(f"{where}: {name!r} is already a factor; name the response differently")
    has_eq, has_data = "equation" in table, "data" in table
    if has_eq == has_data:
        raise InputError(f'{where} needs exactly one of equation = "..." or data = "runs.csv"')
    goal, goal_spec = _goal(table, where)
    if has_eq:
        text = table["equation"]
        if not isinstance(text, str):
            raise InputError(f"{where}: equation must be a string")
        text_names = [n for n in factors if n not in numeric]
        used = [n for n in text_names if re.search(rf"\b{re.escape(n)}\b", text)]
        if used:
            raise InputError(
                f"{where}: the equation uses the text factor {used[0]!r}; an equation takes "
                'numeric factors only (fit the response with data = "runs.csv" instead)'
            )
        parse_expression(text, list(numeric), what=f"{where}: equation")  # names and syntax
        return ResponseSpec(
            name=name,
            where=where,
            equation=text.strip(),
            goal=goal,
            goal_spec=goal_spec,
            unit=_unit(table, where),
        )
    from honed.doe.rsm import MODELS

    model = table.get("model", "quadratic")
    if isinstance(model, list):
        if not model or not all(isinstance(t, str) for t in model):
            raise InputError(f"{where}: a model term list must hold term names such as 'v:f'")
    elif not isinstance(model, str):
        raise InputError(f"{where}: model must be one of {', '.join(MODELS)} or a term list")
    elif model not in MODELS:
        raise InputError(
            f"{where}: model {model!r} is not supported; choose one of {', '.join(MODELS)}"
        )
    data = Path(str(table["data"]))
    data = data if data.is_absolute() else base / data
    try:
        data = regular_file(data, what="doe data", kind="CSV or spreadsheet")
    except InputError as exc:
        raise InputError(f"{where}: {exc} (relative paths start at the spec's folder)") from None
    return ResponseSpec(
        name=name,
        where=where,
        data=data,
        model=list(model) if isinstance(model, list) else model,
        reduce=_number(table, "reduce", where, required=False),
        goal=goal,
        goal_spec=goal_spec,
        unit=_unit(table, where),
    )


def load_optimization_spec(path: str | os.PathLike[str] | Any) -> OptimizationSpec:
    """Read and check an optimization spec (TOML); nothing is fitted or evaluated.

    Parameters
    ----------
    path : path-like or importlib Traversable
        The spec file; relative ``data`` paths are taken from its folder.

    Returns
    -------
    OptimizationSpec

    Raises
    ------
    InputError
        Unreadable TOML, unknown keys or names, bad equations, impossible goals, a region
        constraint that is not linear or names an unknown factor, a bad option value.
    """
    label = str(path)
    spec, base = _read_toml(path)
    where_file = f"spec file {label}"
    _unknown(spec, SPEC_SECTIONS, where_file)
    factors, steps, units, levels, categorical = _factors(spec.get("factors"), where_file)
    responses = _responses(
        spec.get("responses"),
        where_file,
        factors=[*factors, *levels],
        numeric=list(factors),
        base=base,
    )
    units.update({name: r.unit for name, r in responses.items() if r.unit})
    region = (
        _region(spec["region"], where_file, list(factors), list(responses))
        if "region" in spec
        else None
    )
    options = _options(spec.get("options", {}), where_file)
    return OptimizationSpec(
        path=label,
        factors=factors,
        steps=steps,
        responses=responses,
        options=options,
        units=units,
        levels=levels,
        categorical=categorical,
        region=region,
    )


def _responses(
    table: Any, where_file: str, *, factors: Sequence[str], numeric: Sequence[str], base: Path
) -> dict[str, ResponseSpec]:
    if not isinstance(table, dict) or not table:
        raise InputError(f"{where_file} has no [responses.NAME] tables; add one per response")
    responses = {
        name: _response(
            name,
            entry,
            where=f"{where_file}, [responses.{name}]",
            factors=factors,
            numeric=numeric,
            base=base,
        )
        for name, entry in table.items()
    }
    if not any(r.goal_spec is not None for r in responses.values()):
        raise InputError(f'{where_file} gives no response a goal; set goal = "maximize" on one')
    return responses


def _region(
    table: Any, where_file: str, factors: Sequence[str], responses: Sequence[str]
) -> Region:
    """The ``[region]`` table: ``sphere = RHO`` (coded units), ``constraints = [...]``
    (natural units, read by the whitelist parser), ``box = true|false``."""
    from honed.doe.optimize import Region, parse_constraint

    where = f"{where_file}, [region]"
    if not isinstance(table, dict):
        raise InputError(f"{where_file}: [region] must be a table with sphere and/or constraints")
    _unknown(table, REGION_KEYS, where)
    sphere = _number(table, "sphere", where, required=False)
    if sphere is not None and not sphere > 0:
        raise InputError(
            f"{where}: sphere must be a radius > 0 in coded units (low..high -> -1..+1); "
            f"got {sphere:g}"
        )
    raw = table.get("constraints", [])
    if isinstance(raw, str):
        raw = [raw]
    if not isinstance(raw, list) or not all(isinstance(c, str) for c in raw):
        raise InputError(
            f'{where}: constraints must be a list of text, e.g. constraints = ["v + 100*f <= 40"]'
        )
    for text in raw:
        try:
            parse_constraint(text, factors, responses)
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None
    box = table.get("box", True)
    if not isinstance(box, bool):
        raise InputError(f"{where}: box must be true or false; got {shown(box)}")
    try:
        return Region(sphere=sphere, constraints=tuple(raw), box=box)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def _options(options: Any, where_file: str) -> dict[str, Any]:
    from honed.doe import optimize as core

    where = f"{where_file}, [options]"
    if not isinstance(options, dict):
        raise InputError(f"{where_file}: [options] must be a table")
    _unknown(options, OPTION_KEYS, where)
    bounds = {
        "seed": (0, None),
        "n_alternatives": (0, core.MAX_ALTERNATIVES),
        "n_screen": (16, core.MAX_SCREEN),
        "n_starts": (1, core.MAX_STARTS),
        "n_candidates": (1, core.MAX_CANDIDATES),
    }
    for key, value in options.items():
        if key in _WHOLE_OPTIONS:
            low, high = bounds[key]
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise InputError(
                    f"{where}: {key} must be a whole number >= {low}; got {shown(value)}"
                )
            if high is not None and value > high:
                raise InputError(
                    f"{where}: {key} must be at most {high:,} (each one costs search time and "
                    f"memory); got {value:,}"
                )
        elif key == "objective" and value not in SPEC_OBJECTIVES:
            raise InputError(
                f"{where}: objective {shown(value)} is not supported; choose "
                + " or ".join(f'"{o}"' for o in SPEC_OBJECTIVES)
                + " (D of the predicted means, or of the unfavourable prediction bounds)"
            )
        elif key == "level" and (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not 0.0 < float(value) < 1.0
        ):
            raise InputError(
                f"{where}: level must be a confidence level between 0 and 1, e.g. 0.95; got "
                f"{shown(value)}"
            )
        elif key == "strict" and not isinstance(value, bool):
            raise InputError(f"{where}: strict must be true or false; got {shown(value)}")
    out = dict(options)
    if "level" in out:
        out["level"] = float(out["level"])
    return out
