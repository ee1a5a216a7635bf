"""Probe history and SPC on stored edge radii: a store query and a :mod:`honed.spc` call.

The store keeps the documented JSON; these functions read the numeric columns copied out of it
and hand them to the generic SPC code (numpy/scipy).  They never import the science modules.
"""

from __future__ import annotations

import datetime as dt
import itertools
import math
import os
import warnings
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import sqlalchemy as sa
from numpy.typing import NDArray

from honed._results import Result
from honed._validation import check_choice, warn
from honed.errors import DegenerateError, HonedWarning, InputError
from honed.spc import (
    CHARTS,
    ControlChart,
    SPCAnalysis,
    analyze_spc,
    chart_individuals,
    check_new_values,
    parse_tolerance,
)
from honed.store.core import _EDGE_NUMBERS, Store, _sqlite_time, open_store
from honed.store.queries import _filters, _iso
from honed.store.schema import CALIBRATIONS, EDGE_MEASUREMENTS

__all__ = [
    "EDGE_GROUPS",
    "HISTORY_QUANTITIES",
    "ProbeHistory",
    "QuantityHistory",
    "edge_spc",
    "probe_history",
]

#: Quantities charted by :func:`probe_history`, with their units.
HISTORY_QUANTITIES: dict[str, str] = {
    "t_x": "mm",
    "t_y": "mm",
    "t_z": "mm",
    "a_x": "1",
    "a_y": "1",
    "a_z": "1",
    "scale": "1",
    "residual_rms": "mm",
}
#: Family-wise false-alarm rate of the check of the latest calibration against the prediction
#: intervals of the ones before it (:func:`honed.spc.prediction.check_new_values`).
NEW_CALIBRATION_ALPHA = 0.01
#: Columns :func:`edge_spc` can form subgroups by.
EDGE_GROUPS = ("lot", "insert", "edge", "site", "scan")
_SECONDS_PER_DAY = 86_400.0


@dataclass(frozen=True, slots=True, kw_only=True)
class QuantityHistory(Result):
    """One calibrated quantity over time: its individuals chart and its linear drift.

    The chart's limits come from the baseline calibrations (all but the latest, by default)
    and are applied to every calibration (Phase II), so the latest one is judged against the
    history before it.
    """

    quantity: str
    unit: str
    refs: tuple[str, ...]
    values: NDArray[np.float64]
    chart: ControlChart | None
    drift_per_day: float | None
    drift_per_day_stderr: float | None
    latest_broken: tuple[str, ...]
    note: str = ""

    _exclude_from_dict: ClassVar[tuple[str, ...]] = ("chart",)

    def _extra_dict(self) -> dict[str, Any]:
        if self.chart is None:
            return {"center": None, "lcl": None, "ucl": None, "violations": []}
        loc = self.chart.location
        return {
            "center": loc.center,
            "lcl": loc.lcl,
            "ucl": loc.ucl,
            "sigma": self.chart.sigma_within,
            "mr_ucl": self.chart.dispersion.ucl,
            "violations": [v.to_dict() for v in self.chart.violations],
        }

    def _units_dict(self) -> dict[str, Any]:
        return {
            "values": self.unit,
            "center": self.unit,
            "lcl": self.unit,
            "ucl": self.unit,
            "drift_per_day": f"{self.unit}/day",
            "drift_per_day_stderr": f"{self.unit}/day",
        }


@dataclass(frozen=True, slots=True, kw_only=True)
class ProbeHistory(Result):
    """Drift of a probe's calibrations (t, a, |a|, residual rms) with control limits.

    ``latest`` judges the newest calibration against the ones before it: the rules it breaks on
    each quantity (its point completes a rule pattern; each broken rule is also a warning), and
    ``outside_prediction``, the quantities outside the prediction interval of the baseline
    (Student t, Bonferroni over the quantities, family-wise false-alarm rate
    ``prediction_alpha``): the test to act on while the limits rest on few calibrations.
    """

    probe: str
    n_calibrations: int
    n_baseline: int
    refs: tuple[str, ...]
    measured_at: tuple[str | None, ...]
    rules: str
    quantities: dict[str, QuantityHistory]
    latest: dict[str, Any]
    warnings: tuple[str, ...] = field(default_factory=tuple)

    _units: ClassVar[dict[str, str]] = {
        "t_x": "mm",
        "t_y": "mm",
        "t_z": "mm",
        "a_x": "1",
        "a_y": "1",
        "a_z": "1",
        "scale": "1",
        "residual_rms": "mm",
    }

    @property
    def in_control(self) -> bool:
        """True when the latest calibration breaks no rule."""
        return not self.latest["broken"]

    def summary(self) -> str:
        """A table of the quantities and the judgement of the latest calibration."""
        lines = [
            f"Probe {self.probe}: {self.n_calibrations} calibrations "
            f"({self.measured_at[0] or '?'} to {self.measured_at[-1] or '?'}), limits from the "
            f"first {self.n_baseline}, rules {self.rules}",
            f"  {'quantity':<13}{'latest':>14}{'center':>14}{'LCL':>14}{'UCL':>14}"
            f"{'drift/day':>14}",
        ]
        for name, q in self.quantities.items():
            if q.chart is None:
                lines.append(f"  {name:<13}{'-':>14}  {q.note}")
                continue
            loc = q.chart.location
            drift = "-" if q.drift_per_day is None else f"{q.drift_per_day:.3g}"
            lines.append(
                f"  {name:<13}{q.values[-1]:>14.6g}{loc.center:>14.6g}{float(loc.lcl):>14.6g}"
                f"{float(loc.ucl):>14.6g}{drift:>14}"
            )
        if self.latest["broken"]:
            for item in self.latest["broken"]:
                lines.append(
                    f"  latest {self.latest['ref']} breaks {item['rule']} on {item['quantity']}:"
                    f" {item['description']}"
                )
        else:
            lines.append(f"  latest {self.latest['ref']} is in control against the history")
        outside = self.latest.get("outside_prediction", [])
        alpha = self.latest.get("prediction_alpha", NEW_CALIBRATION_ALPHA)
        if outside:
            for item in outside:
                unit = self._units.get(item["quantity"], "")
                unit = "" if unit in ("", "1") else f" {unit}"
                lines.append(
                    f"  latest {self.latest['ref']} is outside the prediction interval of the "
                    f"{item['n_baseline']} before it on {item['quantity']}: {item['value']:.6g}"
                    f"{unit} against {item['mean']:.6g} ± {item['half_width']:.3g}{unit}"
                )
        else:
            lines.append(
                f"  latest {self.latest['ref']} is within the prediction intervals of the "
                f"calibrations before it (Student t, family-wise false-alarm rate {alpha:g})"
            )
        return "\n".join(lines)


def _drift(days: NDArray[np.float64], y: NDArray[np.float64]) -> tuple[float | None, float | None]:
    if y.size < 3 or np.ptp(days) == 0.0:
        return None, None
    x = days - days.mean()
    sxx = float((x * x).sum())
    slope = float((x * (y - y.mean())).sum() / sxx)
    resid = y - y.mean() - slope * x
    s2 = float((resid * resid).sum() / (y.size - 2))
    return slope, math.sqrt(s2 / sxx)


def _days(stamps: list[dt.datetime]) -> NDArray[np.float64]:
    """Days since the epoch of each time (naive times are UTC, as SQLite returns them).

    The same numbers as ``stamp.replace(tzinfo=UTC).timestamp() / 86400`` one by one (both
    divide the same whole microseconds by 10⁶), at array speed for 10⁴ naive times.
    """
    if all(s.tzinfo is None for s in stamps):
        micro = np.array(stamps, dtype="datetime64[us]").astype(np.int64)
        return np.asarray(micro / 1e6 / _SECONDS_PER_DAY, dtype=float)
    return np.array(
        [
            (s if s.tzinfo else s.replace(tzinfo=dt.UTC)).timestamp() / _SECONDS_PER_DAY
            for s in stamps
        ]
    )


def _iso_all(stamps: list[dt.datetime]) -> tuple[str | None, ...]:
    """``_iso`` of each time; a naive (UTC) datetime's is its isoformat with ``Z``."""
    return tuple(
        s.isoformat() + "Z" if type(s) is dt.datetime and s.tzinfo is None else _iso(s)
        for s in stamps
    )


def probe_history(
    probe: str,
    store: Store | str | os.PathLike[str] | None = None,
    *,
    rules: str = "western-electric",
    baseline: int | None = None,
    since: str | dt.datetime | None = None,
    until: str | dt.datetime | None = None,
) -> ProbeHistory:
    """Drift of a probe's calibrations over time, and the latest one judged against them.

    Parameters
    ----------
    probe : str
        Probe ID as recorded (``probe=`` of the calibration record).
    store : Store, URL, path or None
        The store.
    rules : {"western-electric", "nelson", "limits"}
        Run rules applied to each quantity's individuals chart.
    baseline : int, optional
        Number of earliest calibrations that set the control limits; default all but the
        latest.
    since, until : datetime or ISO 8601 text, optional
        Time window on the measurement time.

    Returns
    -------
    ProbeHistory
        Individuals charts of t_x, t_y, t_z [mm], a_x, a_y, a_z, |a| [1] and residual rms [mm]
        in time order, the linear drift of each [unit/day] and the rules the latest calibration
        breaks (a :class:`~honed.errors.HonedWarning` each).

    Raises
    ------
    InputError
        A probe with no calibrations in the store (the message lists the known probes).
    DegenerateError
        Fewer than 3 calibrations (limits need at least 2 before the latest).
    """
    from honed.spc.rules import RULE_SETS

    check_choice(rules, RULE_SETS, name="rules")
    db = open_store(store)
    table = CALIBRATIONS
    when = sa.func.coalesce(table.c.measured_at, table.c.recorded_at)
    cols = [table.c.id, table.c.measured_at, table.c.recorded_at] + [
        table.c[name] for name in HISTORY_QUANTITIES
    ]
    where = [table.c.probe == str(probe)]
    where += _filters(table, "calibration", {"since": since, "until": until})
    with db.connect() as conn:
        rows = conn.execute(sa.select(*cols).where(*where).order_by(when, table.c.id)).all()
        if not rows:
            known = conn.execute(
                sa.select(table.c.probe).distinct().order_by(table.c.probe).limit(20)
            ).scalars()
            names = ", ".join(known) or "none yet"
            raise InputError(
                f"no calibrations of probe {probe!r} in the store {db.display_url}; the stored "
                f"probes are: {names} (check the --probe ID)"
            )
    n = len(rows)
    if n < 3:
        raise DegenerateError(
            f"probe {probe!r} has {n} calibration(s); a history needs at least 3 (the limits "
            f"come from the calibrations before the latest one)"
        )
    if baseline is None:
        n_base = n - 1
    else:
        if isinstance(baseline, bool) or not isinstance(baseline, int) or not 2 <= baseline <= n:
            raise InputError(
                f"baseline must be an integer from 2 to {n} (the calibrations of {probe!r}); "
                f"got {baseline!r}"
            )
        n_base = baseline
    refs = tuple(f"calibration:{r.id}" for r in rows)
    stamps = [r.measured_at or r.recorded_at for r in rows]
    times = _days(stamps)
    latest_ref = refs[-1]
    quantities: dict[str, QuantityHistory] = {}
    broken: list[dict[str, Any]] = []
    predict_base: dict[str, NDArray[np.float64]] = {}
    predict_new: dict[str, float] = {}
    columns = list(zip(*rows, strict=True))  # one tuple per selected column
    first = 3  # id, measured_at, recorded_at come before the quantities
    for index, (name, unit) in enumerate(HISTORY_QUANTITIES.items()):
        raw = np.array(columns[first + index], dtype=float)  # None -> nan
        keep = np.isfinite(raw)
        values, days = raw[keep], times[keep]
        qrefs = tuple(ref for ref, k in zip(refs, keep, strict=True) if k)
        base = values[: int(keep[:n_base].sum())]
        if keep[-1] and n_base < n:  # the latest is judged, not part of its own baseline
            predict_base[name], predict_new[name] = base, float(values[-1])
        note, chart = "", None
        if base.size < 2:
            note = "fewer than 2 baseline values"
        elif np.ptp(base) == 0.0:
            note = "all baseline values equal; no limits"
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", HonedWarning)
                phase1 = chart_individuals(base, rules=rules, unit=unit)
                chart = chart_individuals(
                    values,
                    standard=(phase1.location.center, phase1.sigma_within),
                    rules=rules,
                    unit=unit,
                )
        latest_hits: list[str] = []
        if chart is not None and keep[-1]:
            last = values.size
            for v in chart.violations:
                if last in v.points:
                    latest_hits.append(v.rule)
                    broken.append(
                        {
                            "quantity": name,
                            "rule": v.rule,
                            "chart": v.chart,
                            "description": v.description,
                            "value": float(values[-1]),
                        }
                    )
        slope, slope_se = _drift(days, values)
        quantities[name] = QuantityHistory(
            quantity=name,
            unit=unit,
            refs=qrefs,
            values=values,
            chart=chart,
            drift_per_day=slope,
            drift_per_day_stderr=slope_se,
            latest_broken=tuple(latest_hits),
            note=note,
        )
    check = check_new_values(predict_base, predict_new, alpha=NEW_CALIBRATION_ALPHA)
    outside = [
        {
            "quantity": v.quantity,
            "value": v.value,
            "mean": v.mean,
            "half_width": v.half_width,
            "n_baseline": v.n_baseline,
        }
        for v in check.outside
    ]
    found: list[str] = []
    if n_base < 20:
        found.append(
            warn(
                f"the limits of probe {probe!r} come from only {n_base} calibrations; they "
                f"settle after 20 or more (Montgomery, Sec. 6.2.1)",
                stacklevel=2,
            )
        )
    for item in broken:
        found.append(
            warn(
                f"the latest calibration {latest_ref} of probe {probe!r} breaks "
                f"{item['rule']} on {item['quantity']} ({item['chart']} chart: "
                f"{item['description']}); check the probe and the artifact before using this "
                f"calibration",
                stacklevel=2,
            )
        )
    last = rows[-1]
    return ProbeHistory(
        probe=str(probe),
        n_calibrations=n,
        n_baseline=n_base,
        refs=refs,
        measured_at=_iso_all(stamps),
        rules=rules,
        quantities=quantities,
        latest={
            "ref": latest_ref,
            "measured_at": _iso(last.measured_at or last.recorded_at),
            "values": {name: last._mapping[name] for name in HISTORY_QUANTITIES},
            "broken": broken,
            "outside_prediction": outside,
            "prediction_alpha": check.alpha,
            "prediction_comparisons": check.comparisons,
        },
        warnings=tuple(found),
    )


def _column_values(
    db: Store, value: str, by: str | None, filters: dict[str, Any]
) -> tuple[NDArray[np.float64], list[Any] | None]:
    """One numeric column (and the subgroup column) in recorded order, through the driver.

    10⁶ rows through SQLAlchemy's result rows took 1.3-2.7 s; the DBAPI cursor's tuples and
    ``numpy.fromiter`` take a fraction of that.
    """
    table = EDGE_MEASUREMENTS
    where = [table.c[value].is_not(None)] + _filters(table, "edge", filters)
    cols = [table.c[value]] + ([table.c[by]] if by else [])
    stmt = sa.select(*cols).where(*where).order_by(table.c.id)
    with db.connect() as conn:
        compiled = stmt.compile(dialect=conn.dialect)
        params = {
            k: _sqlite_time(v) if db.backend == "sqlite" and isinstance(v, dt.datetime) else v
            for k, v in compiled.params.items()
        }
        args: Any = params
        if compiled.positiontup is not None:
            args = tuple(params[k] for k in compiled.positiontup)
        cursor = conn.connection.dbapi_connection.cursor()  # type: ignore[union-attr]
        try:
            cursor.execute(str(compiled), args)
            rows = cursor.fetchall()
        finally:
            cursor.close()
    if by is None:
        return np.fromiter(itertools.chain.from_iterable(rows), dtype=float, count=len(rows)), None
    values = np.fromiter((r[0] for r in rows), dtype=float, count=len(rows))
    return values, ["(none)" if r[1] is None else r[1] for r in rows]


def edge_spc(
    store: Store | str | os.PathLike[str] | None = None,
    *,
    tolerance: str | tuple[float | None, float | None] | None = None,
    by: str | None = None,
    chart: str = "auto",
    value: str = "radius_um",
    rules: str = "nelson",
    level: float = 0.95,
    **filters: Any,
) -> SPCAnalysis:
    """Control chart and capability of stored edge measurements (``honed edge spc``).

    Parameters
    ----------
    store : Store, URL, path or None
        The store.
    tolerance : "LSL:USL" or (lsl, usl), optional
        Tolerance on the value [µm for radii], such as ``"25:35"``; either side may be empty.
    by : {"lot", "insert", "edge", "site", "scan"}, optional
        Subgroups: the records of one lot (say) form a subgroup, charted X̄-S (or X̄-R for equal
        subgroups of at most 10); default: individuals and moving range in recorded order.
    chart : {"auto", "xbar-r", "xbar-s", "imr"}
        Chart type.
    value : str
        Column to chart: ``radius_um`` (default), ``radius_stderr_um``, ``wedge_angle_deg``,
        ``delta_r_um``, ``s_gamma_um``, ``s_alpha_um``, ``k_factor``, ``fit_rms_um``.
    rules : {"nelson", "western-electric", "limits"}
        Run rules on the location chart.
    level : float
        Confidence level of the capability intervals.
    **filters
        Record filters as in :func:`honed.store.list_records` (``lot="L3"``, ``since=...``).

    Returns
    -------
    SPCAnalysis
        The ``spc`` JSON of DESIGN.md.
    """
    check_choice(value, _EDGE_NUMBERS, name="value")
    check_choice(chart, CHARTS, name="chart")
    if by is not None:
        check_choice(by, EDGE_GROUPS, name="by")
    if tolerance is None:
        lsl = usl = None
    elif isinstance(tolerance, str):
        lsl, usl = parse_tolerance(tolerance)
    else:
        lsl, usl = tolerance
    db = open_store(store)
    values, labels = _column_values(db, value, by, filters)
    if values.size == 0:
        raise InputError(
            f"no edge measurements with a {value} in the store {db.display_url}"
            + (" match the filters" if any(v is not None for v in filters.values()) else "")
            + "; record some with --store or honed store import"
        )
    unit = "um" if value.endswith("_um") else ("deg" if value.endswith("_deg") else "1")
    return analyze_spc(
        values,
        subgroups=labels,
        chart=chart,
        lsl=lsl,
        usl=usl,
        rules=rules,
        level=level,
        value=value,
        unit=unit,
    )
