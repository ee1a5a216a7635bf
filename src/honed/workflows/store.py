"""Results-store use cases: record a workflow result, list, show, export, import, probe history.

Recording is one mechanism for every verb: :func:`open_target` opens the store named by
``--store`` (before any work, so that a malformed URL, an unreachable server or a locked file
fails at once) together with the ``--meta KEY=VALUE`` metadata, and :func:`record_outcome`
stores a workflow result there -- the documented JSON (``to_dict()``), keyed on the SHA-256 of
the input files and the options the result depends on, so recording the same work twice is one
record.  A batch of edge profiles records through an :class:`EdgeRecorder` inside the
``honed edge radius`` pipeline (:func:`honed.workflows.edge.radius`): it skips the profiles
already stored before fitting them, and commits the results as they arrive from the workers,
in batches, from this one process.

Metadata keys that name a column of the record's kind (``probe``, ``cmm``, ``artifact``,
``operator``, ``verdict`` of a calibration; ``insert``, ``edge``, ``site``, ``scan``, ``lot`` of
an edge measurement; ``name`` of a DOE study) fill that column, which the queries filter and
chart on; ``measured_at`` (ISO 8601) is the time of the measurement; every pair is also kept in
the record's ``meta``.

The store (SQLAlchemy) is imported when one of these functions runs, never at import time.
"""

from __future__ import annotations

import datetime as dt
import json
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from honed.errors import DegenerateError, HonedWarning, InputError
from honed.workflows._base import Outcome, Progress

if TYPE_CHECKING:  # pragma: no cover
    from honed.report.html import Section
    from honed.store import ProbeHistory, RecordReport, Store

__all__ = [
    "DEFAULT",
    "EdgeRecorder",
    "ProbeHistoryRun",
    "StoreExport",
    "StoreListing",
    "StoreTarget",
    "StoredRecord",
    "Stored",
    "export",
    "history",
    "import_results",
    "list_records",
    "meta_fields",
    "open_store",
    "open_target",
    "record_outcome",
    "show",
    "typed_filters",
]

PathLike = str | os.PathLike[str]
#: ``--store default``: the store of ``$HONED_STORE``, else the per-user SQLite file.
DEFAULT = "default"
#: Records one transaction of a recording batch holds.
BATCH_SIZE = 1000
#: Metadata keys that fill a column of the record, per kind (the rest stay in ``meta``).
META_COLUMNS: dict[str, tuple[str, ...]] = {
    "calibration": ("probe", "cmm", "artifact", "operator", "verdict"),
    "validation": ("probe", "cmm", "artifact", "operator", "verdict"),
    "edge": ("insert", "edge", "site", "scan", "lot"),
    "doe": ("name",),
}
#: Characters of a JSON column shown by ``honed store show`` (``--json`` shows all).
SHOW_CHARS = 240
#: The metadata key that sets when the measurement was made.
MEASURED_AT = "measured_at"


# ------------------------------------------------------------------------------ the target


def _store_arg(store: Any) -> Any:
    """``None`` or ``"default"`` -> None (``$HONED_STORE`` or the per-user file)."""
    if isinstance(store, str) and store.strip() == DEFAULT:
        return None
    return store


def _lock_timeout() -> float:
    """Seconds a SQLite writer waits for another's lock: ``$HONED_STORE_LOCK_TIMEOUT`` or 10."""
    import math

    from honed.store.core import DEFAULT_LOCK_TIMEOUT_S, LOCK_TIMEOUT_ENV

    text = os.environ.get(LOCK_TIMEOUT_ENV, "").strip()
    if not text:
        return DEFAULT_LOCK_TIMEOUT_S
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not (math.isfinite(value) and value > 0):
        raise InputError(
            f"{LOCK_TIMEOUT_ENV}={text!r} must be a positive number of seconds, such as 30"
        )
    return value


def open_store(store: Any) -> Store:
    """Open the store of ``--store`` (``"default"``/None: ``$HONED_STORE`` or the per-user file).

    A :class:`~honed.store.Store` or :class:`StoreTarget` passes through.
    """
    from honed.store import Store
    from honed.store import open_store as open_url

    if isinstance(store, StoreTarget):
        return store.store
    if isinstance(store, Store):
        return store
    return open_url(_store_arg(store), lock_timeout=_lock_timeout())


@dataclass(frozen=True, slots=True, kw_only=True)
class StoreTarget:
    """Where to record, with what metadata: an open store and the ``--meta`` pairs."""

    store: Store
    meta: dict[str, str] = field(default_factory=dict)

    @property
    def url(self) -> str:
        """The store's URL, password hidden."""
        return self.store.display_url


def open_target(
    store: StoreTarget | Store | PathLike | None, *, meta: Mapping[str, Any] | None = None
) -> StoreTarget:
    """Open (create, migrate) the store to record into, with the metadata of the records.

    Parameters
    ----------
    store : StoreTarget, Store, URL, path, "default" or None
        ``sqlite:///lab.db``, ``postgresql+psycopg://lab@host/honed``, a SQLite file path, or
        ``"default"`` / None for ``$HONED_STORE``, else the per-user SQLite file.
    meta : mapping, optional
        ``--meta KEY=VALUE`` pairs stored with every record (see the module docstring).

    Raises
    ------
    InputError
        A malformed URL, an unsupported database, an unreachable server, a locked file, or a
        ``measured_at`` that is not an ISO 8601 time.
    """
    if isinstance(store, StoreTarget):
        if meta is None:
            return store
        return StoreTarget(store=store.store, meta={**store.meta, **_meta(meta)})
    pairs = _meta(meta or {})
    if MEASURED_AT in pairs:
        _measured_at(pairs)  # a bad time fails before the work
    return StoreTarget(store=open_store(store), meta=pairs)


def _meta(meta: Mapping[str, Any]) -> dict[str, str]:
    out: dict[str, str] = {}
    for key, value in meta.items():
        name = str(key).strip()
        if not name:
            raise InputError(f"--meta needs KEY=VALUE with a key; got {key!r}={value!r}")
        out[name] = str(value)
    return out


def _measured_at(meta: Mapping[str, str]) -> dt.datetime | None:
    text = meta.get(MEASURED_AT)
    if text is None:
        return None
    try:
        value = dt.datetime.fromisoformat(text)
    except ValueError:
        raise InputError(
            f"--meta measured_at={text!r} is not an ISO 8601 time; write it as "
            "2026-03-01T14:30:00Z (or 2026-03-01)"
        ) from None
    return value if value.tzinfo else value.replace(tzinfo=dt.UTC)


def meta_fields(kind: str, meta: Mapping[str, str]) -> dict[str, str]:
    """The metadata pairs that fill a column of a ``kind`` record (keys matched lower-case).

    Examples
    --------
    >>> meta_fields("calibration", {"probe": "PLT-7", "CMM": "A", "room": "3"})
    {'probe': 'PLT-7', 'cmm': 'A'}
    """
    columns = META_COLUMNS[kind]
    return {k.lower(): v for k, v in meta.items() if k.lower() in columns}


# ------------------------------------------------------------------------------ recording


@dataclass(frozen=True, slots=True, kw_only=True)
class Stored(Outcome):
    """What a recording did: records stored anew, already there, and their references."""

    kind: str
    inserted: int
    skipped: int
    refs: tuple[str, ...] = ()
    url: str = ""
    warnings: tuple[str, ...] = ()

    _units: ClassVar[dict[str, str]] = {"inserted": "records", "skipped": "records"}

    def summary(self) -> str:
        refs = ""
        if self.refs:
            shown = ", ".join(self.refs[:3]) + (" ..." if len(self.refs) > 3 else "")
            refs = f" ({shown})"
        if self.inserted + self.skipped == 1:
            word = "stored as" if self.inserted else "already stored as"
            return f"{word} {self.refs[0] if self.refs else self.kind} in {self.url}"
        return (
            f"stored {self.inserted} new {self.kind} record(s), {self.skipped} already there"
            f"{refs if self.inserted + self.skipped <= 3 else ''} in {self.url}"
        )


def _refs(db: Store, kind: str, keys: Sequence[str]) -> tuple[str, ...]:
    """``KIND:ID`` of the records with these keys, in the order of ``keys``."""
    import sqlalchemy as sa

    from honed.store.schema import TABLES

    table = TABLES[kind]
    found: dict[str, int] = {}
    with db.connect() as conn:
        for start in range(0, len(keys), 900):
            chunk = list(keys[start : start + 900])
            stmt = sa.select(table.c.key, table.c.id).where(table.c.key.in_(chunk))
            found.update({k: int(i) for k, i in conn.execute(stmt).all()})
    return tuple(f"{kind}:{found[k]}" for k in keys if k in found)


def _stored(report: RecordReport, db: Store, *, found: Sequence[str] = ()) -> Stored:
    refs = _refs(db, report.kind, report.keys) if len(report.keys) <= 3 else ()
    return Stored(
        kind=report.kind,
        inserted=report.inserted,
        skipped=report.skipped,
        refs=refs,
        url=report.url,
        warnings=tuple(found),
    )


def _adapt(outcome: Any) -> tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]:
    """(kind, result JSON, options, columns) of a workflow result that can be recorded."""
    from honed.workflows.doe import DoeFit, DoeOptimum
    from honed.workflows.probe import ProbeCalibrationRun, ProbeValidation

    if isinstance(outcome, ProbeCalibrationRun):
        cal = outcome.calibration
        options: dict[str, Any] = {"method": cal.method, "t_reference": cal.t_reference}
        options.update(outcome.settings)  # loss, unknown planes: only when not the default
        record = outcome.qualification
        columns: dict[str, Any] = {}
        if record is not None:  # the qualification's key figures: U of t, and a judged verdict
            columns["expanded_uncertainty"] = record.flat()["expanded_uncertainty"]
            if record.checks:
                columns["verdict"] = record.verdict
        return "calibration", outcome.to_dict(), options, columns
    if isinstance(outcome, ProbeValidation):
        return "validation", outcome.to_dict(), {}, {}
    if isinstance(outcome, DoeFit):
        fit = outcome.fit
        document = outcome.to_dict()
        factors = {
            name: [float(lo), float(hi)]
            for name, lo, hi in zip(fit.factor_names, fit.low, fit.high, strict=True)
        }
        options = {"response": fit.response, "factors": factors, "terms": list(fit.terms)}
        columns = {
            "response": fit.response,
            "fits": {fit.response: document},
            "data": {  # the runs as fitted (coded -1..+1 factors; float64 of the long doubles)
                "factors": list(fit.factor_names),
                "coded": np.asarray(fit.coded_points, dtype=float),
                "observed": {fit.response: np.asarray(fit.observed, dtype=float)},
            },
        }
        return "doe", document, options, columns
    if isinstance(outcome, DoeOptimum):
        document = outcome.to_dict()
        spec = outcome.problem.spec
        columns = {
            "name": Path(spec.path).stem if spec.path else None,
            "spec": {
                "path": spec.path,
                "factors": {k: list(v) for k, v in spec.factors.items()},
                "steps": spec.steps,
                "responses": outcome.problem.sources,
                "options": spec.options,
                "levels": {k: list(v) for k, v in spec.levels.items()},
                "region": spec.region.describe() if spec.region is not None else None,
            },
            "fits": {name: fit.to_dict() for name, fit in outcome.problem.fits.items()},
            "optimum": document,
        }
        options = {}
        if outcome.level != 0.95:  # --level changes the intervals: another record
            options["level"] = outcome.level
        if outcome.robustness is not None:
            robust = outcome.robustness
            options |= {
                "robustness": robust.trials,
                "setting_sd": robust.setting_sd,
                "seed": robust.seed,
            }
        return "doe", document, options, columns
    from honed.workflows.edge import EdgeRadii

    if isinstance(outcome, EdgeRadii):
        raise InputError(
            "edge radius results are recorded while they are measured: give --store to honed "
            "edge radius (honed.workflows.edge.radius(..., store=URL))"
        )
    raise InputError(
        f"a {type(outcome).__name__} result is not recorded in the store; the store keeps "
        "probe calibrations and validations, edge radii and DOE fits and optima"
    )


def _spec_inputs(outcome: Any) -> list[Path]:
    """A spec's data files (their content changes the optimum)."""
    from honed.workflows.doe import DoeOptimum

    if not isinstance(outcome, DoeOptimum):
        return []
    return [r.data for r in outcome.problem.spec.responses.values() if r.data is not None]


def record_outcome(
    outcome: Outcome,
    *,
    store: StoreTarget | Store | PathLike | None,
    inputs: Sequence[PathLike | None] = (),
    meta: Mapping[str, Any] | None = None,
) -> Stored:
    """Store a workflow result (idempotent: the same inputs and options again is a no-op).

    Parameters
    ----------
    outcome : Outcome
        A result of ``probe.calibrate``, ``probe.validate``, ``doe.fit`` or ``doe.optimize``.
    store : StoreTarget, Store, URL, path, "default" or None
        Where (see :func:`open_target`); a :class:`StoreTarget` brings its metadata.
    inputs : sequence of path-like
        The input files the result was computed from (``MEAS.csv``, ``ART.csv``); the record
        is keyed on their SHA-256 (in order) and the options.  A DOE spec's data files are
        added to its inputs.
    meta : mapping, optional
        ``--meta`` pairs (added to the target's).

    Returns
    -------
    Stored
        Counts and the record's reference (``calibration:42``).  A calibration that breaks a
        run rule against its probe's history (:func:`history`) warns (``HonedWarning``).

    Raises
    ------
    InputError
        A result the store does not keep, no inputs, a calibration without ``--meta probe=``.
    """
    target = open_target(store, meta=meta)
    kind, document, options, columns = _adapt(outcome)
    files = [Path(p) for p in inputs if p is not None] + _spec_inputs(outcome)
    if not files:
        raise InputError(
            f"a {kind} record needs its input files (their SHA-256 is the record's key)"
        )
    fields = {**columns, **meta_fields(kind, target.meta)}
    if kind in ("calibration", "validation") and not fields.get("probe"):
        raise InputError(
            f"a {kind} record needs the probe ID; add --meta probe=ID (and cmm=, artifact=, "
            "operator= for the audit trail)"
        )
    if kind == "validation":
        from honed.store import hash_file

        calibration = next((p for p in files if p.suffix.lower() == ".json"), None)
        if calibration is not None:
            fields["calibration_sha256"] = hash_file(calibration)
    db = target.store
    report = db.record(
        kind,
        document,
        inputs=files,
        options=options,
        meta=target.meta or None,
        measured_at=_measured_at(target.meta),
        **fields,
    )
    found: list[str] = []
    if kind == "calibration" and report.inserted:
        found = _judge_latest(db, fields["probe"])
    return _stored(report, db, found=found)


def _judge_latest(db: Store, probe: str) -> list[str]:
    """Warn when the newest calibration of ``probe`` lies outside the prediction interval of
    the calibrations before it (``ProbeHistory.latest["outside_prediction"]``: Student t,
    Bonferroni over the quantities, family-wise false-alarm rate 0.01).

    Not the control chart's run rules: their limits from a few calibrations flag a good new
    calibration far too often (22 % per quantity with 2 before it); ``honed probe history``
    charts them for a person to read.
    """
    from honed.store import HISTORY_QUANTITIES, probe_history

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)  # the history's own notes
        try:
            found = probe_history(probe, db)
        except DegenerateError:  # fewer calibrations than a history needs: nothing to judge
            return []
    latest, alpha = found.latest["ref"], found.latest["prediction_alpha"]
    out = []
    for item in found.latest["outside_prediction"]:
        unit = HISTORY_QUANTITIES[item["quantity"]]
        unit = "" if unit == "1" else f" {unit}"
        message = (
            f"the new calibration {latest} of probe {probe!r} is outside the prediction interval "
            f"of its {item['n_baseline']} calibrations before on {item['quantity']} "
            f"({item['value']:.6g}{unit} against {item['mean']:.6g} ± "
            f"{item['half_width']:.3g}{unit}; Student t, family-wise false-alarm rate {alpha:g} "
            f"over {found.latest['prediction_comparisons']} quantities); check the probe and the artifact before using it "
            f"(honed probe history --probe {probe})"
        )
        warnings.warn(message, HonedWarning, stacklevel=3)
        out.append(message)
    return out


class EdgeRecorder:
    """Records ``honed edge radius`` results in batches as they arrive (one writer).

    Built by :meth:`open` before any profile is read; :meth:`done` says whether a file's
    records are all stored already (a rerun fits only the rest), :meth:`add` queues one
    record and commits every ``batch_size``, :meth:`close` commits the rest.
    """

    def __init__(
        self,
        target: StoreTarget,
        *,
        method: str,
        residual: str,
        rake_side: str,
        units: str,
        positions_um: Sequence[float],
        batch_size: int | None = None,
    ) -> None:
        from honed.store import Entry, record_key
        from honed.store.queries import edge_options

        self.target = target
        self._entry = Entry
        self._key = record_key
        self._edge_options = edge_options
        self._base = {"method": method, "residual": residual, "rake_side": rake_side}
        self._units = units
        self._positions = tuple(f"{p:g}" for p in positions_um)
        self._batch: list[Any] = []
        self._batch_size = BATCH_SIZE if batch_size is None else batch_size
        self._fields = meta_fields("edge", target.meta)
        self._meta = target.meta or None
        self._measured_at = _measured_at(target.meta)
        self._stored: set[str] = set()
        self.inserted = 0
        self.skipped = 0

    @classmethod
    def open(
        cls,
        store: StoreTarget | Store | PathLike | None,
        *,
        meta: Mapping[str, Any] | None = None,
        **options: Any,
    ) -> EdgeRecorder:
        """Open the store (before any work) and prepare the records' options."""
        return cls(open_target(store, meta=meta), **options)

    @property
    def url(self) -> str:
        """The store's URL, password hidden."""
        return self.target.url

    def _keys(self, sha: str) -> tuple[str, list[str]]:
        whole = self._key("edge", sha, self._options(""))
        cuts = [self._key("edge", sha, self._options(f"x@{p}um")) for p in self._positions]
        return whole, cuts

    def _options(self, name: str) -> dict[str, Any]:
        return self._edge_options({**self._base, "file": name}, units=self._units)

    def has_records(self) -> bool:
        """Whether the store holds any edge record (a first run need not hash its inputs)."""
        import sqlalchemy as sa

        from honed.store.schema import EDGE_MEASUREMENTS

        with self.target.store.connect() as conn:
            found = conn.execute(sa.select(EDGE_MEASUREMENTS.c.id).limit(1)).first()
        return found is not None

    def preload(self, identities: Sequence[tuple[str, str | None]]) -> None:
        """Look up, in one query per 900, which of these files' records are stored."""
        keys: list[str] = []
        for _, sha in identities:
            if sha is not None:
                whole, cuts = self._keys(sha)
                keys += [whole, *cuts]
        self._stored = self.target.store.existing_keys("edge", keys)

    def done(self, identity: tuple[str, str | None]) -> bool:
        """Whether the file (resolved path, SHA-256) is stored whole (or every cut of it)."""
        sha = identity[1]
        if sha is None:
            return False
        whole, cuts = self._keys(sha)
        return whole in self._stored or all(k in self._stored for k in cuts)

    def add(self, record: Mapping[str, Any]) -> None:
        """Queue one ``honed edge radius`` record; commit when a batch is full."""
        sha = record.get("sha256")
        if not sha:
            return  # unreadable files fail before they get here
        fields = {"file": record.get("file"), **self._fields}
        self._batch.append(
            self._entry(
                result=record,
                input_sha256=str(sha),
                options=self._edge_options(record, units=self._units),
                fields=fields,
                meta=self._meta,
                measured_at=self._measured_at,
            )
        )
        if len(self._batch) >= self._batch_size:
            self.flush()

    def flush(self) -> None:
        """Commit the queued records (one transaction)."""
        if not self._batch:
            return
        batch, self._batch = self._batch, []
        report = self.target.store.record_many("edge", batch, batch_size=len(batch))
        self.inserted += report.inserted
        self.skipped += report.skipped


# ------------------------------------------------------------------------------ reading


def typed_filters(kind: str | None, filters: Mapping[str, Any] | None) -> dict[str, Any]:
    """``--where`` values (text) converted to the type of their column (numbers, booleans).

    A column that none of the kinds has is left to the store's own message.
    """
    import sqlalchemy as sa

    from honed.store.schema import KINDS, TABLES

    out: dict[str, Any] = {}
    tables = [TABLES[k] for k in (KINDS if kind is None else (kind,)) if k in TABLES]
    for name, value in (filters or {}).items():
        column = next((t.c[name] for t in tables if name in t.c), None)
        if column is None or not isinstance(value, str) or name in ("since", "until"):
            out[name] = value
            continue
        kind_of = column.type
        try:
            if isinstance(kind_of, sa.Boolean):
                low = value.strip().lower()
                if low not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError
                out[name] = low in ("true", "1", "yes")
            elif isinstance(kind_of, sa.Integer):
                out[name] = int(value)
            elif isinstance(kind_of, sa.Float):
                out[name] = float(value)
            else:
                out[name] = value
        except ValueError:
            what = "true or false" if isinstance(kind_of, sa.Boolean) else "a number"
            raise InputError(
                f"--where {name}={value!r}: the column {name} holds {what}; give {what}"
            ) from None
    return out


def _when(value: Any) -> str:
    return "-" if not value else str(value)[:19].replace("T", " ")


def _cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


@dataclass(frozen=True, slots=True, kw_only=True)
class StoreListing(Outcome):
    """Stored records, newest first (``honed store list``); ``--json`` prints the array."""

    records: list[dict[str, Any]]
    url: str
    kind: str | None = None

    _units: ClassVar[dict[str, str]] = {
        "scale": "1",
        "residual_rms": "mm",
        "expanded_uncertainty": "mm",
        "radius_um": "um",
        "radius_stderr_um": "um",
        "max_eps_n_rad": "rad",
        "max_abs_eps_d": "mm",
        "max_eps_r": "mm",
        "recorded_at": "UTC",
        "measured_at": "UTC",
    }

    def payload(self) -> list[dict[str, Any]]:
        return self.records

    def _document(self) -> dict[str, Any]:
        return {"url": self.url, "kind": self.kind, "records": self.records}

    def summary(self) -> str:
        if not self.records:
            what = f"{self.kind} records" if self.kind else "records"
            return f"no {what} in {self.url}"
        from honed.store.core import SUMMARY

        lines = []
        for kind in dict.fromkeys(r["kind"] for r in self.records):
            rows = [r for r in self.records if r["kind"] == kind]
            cols = [c for c in SUMMARY[kind] if any(r.get(c) is not None for r in rows)]
            table = [["ref", "recorded", "measured", *cols]]
            table += [
                [r["ref"], _when(r["recorded_at"]), _when(r["measured_at"])]
                + [_cell(r.get(c)) for c in cols]
                for r in rows
            ]
            widths = [max(len(row[i]) for row in table) for i in range(len(table[0]))]
            lines += ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip()
                      for row in table]  # fmt: skip
            lines.append("")
        lines.append(f"{len(self.records)} record(s) in {self.url}")
        return "\n".join(lines)


def list_records(
    *,
    store: Store | PathLike | None = None,
    kind: str | None = None,
    limit: int = 100,
    offset: int = 0,
    filters: Mapping[str, Any] | None = None,
) -> StoreListing:
    """Summaries of stored records, newest first (``honed store list``).

    Parameters
    ----------
    store : Store, URL, path, "default" or None
        The store (default: ``$HONED_STORE`` or the per-user file).
    kind : {"calibration", "validation", "edge", "doe"}, optional
        Only this kind.
    limit, offset : int
        Page of the listing.
    filters : mapping, optional
        Column equalities (``{"probe": "PLT-7"}``) and ``since`` / ``until`` (ISO 8601).
    """
    from honed.store import list_records as query

    db = open_store(store)
    where = typed_filters(kind, filters)
    rows = query(db, kind=kind, limit=limit, offset=offset, **where)
    return StoreListing(records=rows, url=db.display_url, kind=kind)


@dataclass(frozen=True, slots=True, kw_only=True)
class StoredRecord(Outcome):
    """One record in full (``honed store show REF``): columns, options, meta, result JSON."""

    record: dict[str, Any]
    url: str

    _units: ClassVar[dict[str, str]] = {"result": "the result's own units"}

    def payload(self) -> dict[str, Any]:
        return self.record

    def _document(self) -> dict[str, Any]:
        return self.record

    def summary(self) -> str:
        lines = [f"{self.record['ref']} in {self.url}"]
        nested = ("options", "meta", "result", "spec", "data", "fits", "optimum")
        for name, value in self.record.items():
            if name in ("kind", "ref") or name in nested:
                continue
            lines.append(f"  {name}: {_cell(value)}")
        for name in nested:
            if self.record.get(name) is not None:
                text = json.dumps(self.record[name], sort_keys=True, separators=(", ", ": "))
                if len(text) > SHOW_CHARS:
                    text = text[: SHOW_CHARS - 1] + "…"
                lines.append(f"  {name}: {text}")
        lines.append("(--json shows the record in full)")
        return "\n".join(lines)


def show(ref: str, *, store: Store | PathLike | None = None) -> StoredRecord:
    """One stored record (``honed store show calibration:42``)."""
    from honed.store import show_record

    db = open_store(store)
    return StoredRecord(record=show_record(ref, db), url=db.display_url)


@dataclass(frozen=True, slots=True, kw_only=True)
class StoreExport(Outcome):
    """What ``honed store export`` wrote."""

    path: str
    format: str
    kind: str
    n_records: int
    url: str

    _units: ClassVar[dict[str, str]] = {"n_records": "records"}

    def summary(self) -> str:
        return (
            f"{self.n_records} {self.kind} record(s) of {self.url} written to {self.path} "
            f"({self.format})"
        )


def export(
    path: PathLike,
    *,
    store: Store | PathLike | None = None,
    kind: str = "edge",
    format: str | None = None,
    filters: Mapping[str, Any] | None = None,
) -> StoreExport:
    """Write the records of one kind to CSV or Parquet (``honed store export FILE``)."""
    from honed.store import export_records

    db = open_store(store)
    where = typed_filters(kind, filters)
    report = export_records(path, db, kind=kind, format=format, **where)
    return StoreExport(
        path=report.path,
        format=report.format,
        kind=report.kind,
        n_records=report.n_records,
        url=db.display_url,
    )


def import_results(
    path: PathLike,
    *,
    store: StoreTarget | Store | PathLike | None = None,
    meta: Mapping[str, Any] | None = None,
    batch_size: int = BATCH_SIZE,
) -> Stored:
    """Record an existing ``honed edge radius --out`` file, JSON Lines or CSV (``store import``).

    ``meta`` pairs that name an edge column (``lot``, ``insert``, ...) set it on every record;
    all are kept in each record's ``meta``.  Importing the same file twice stores nothing new.
    """
    from honed.store import import_results as run

    target = open_target(store, meta=meta)
    report = run(
        path,
        target.store,
        batch_size=batch_size,
        meta=target.meta or None,
        **meta_fields("edge", target.meta),
    )
    return _stored(report, target.store)


# ------------------------------------------------------------------------------ history


@dataclass(frozen=True, slots=True, kw_only=True)
class ProbeHistoryRun(Outcome):
    """A probe's calibrations over time with control limits (``honed probe history``)."""

    history: ProbeHistory
    url: str

    report_title: ClassVar[str] = "honed probe history"

    def _document(self) -> dict[str, Any]:
        return {"store": self.url, **self.history.to_dict()}

    def _units_dict(self) -> dict[str, Any]:
        return self.history._units_dict()

    def summary(self) -> str:
        return self.history.summary()

    def report_heading(self) -> str:
        return f"honed probe history: {self.history.probe}"

    def report_sections(self, *, progress: Progress | None = None) -> list[Section]:
        from honed.report.spc import probe_history_section

        return [probe_history_section(self.history)]


def history(
    probe: str,
    *,
    store: Store | PathLike | None = None,
    rules: str = "western-electric",
    baseline: int | None = None,
    since: str | None = None,
    until: str | None = None,
) -> ProbeHistoryRun:
    """Drift of a probe's stored calibrations, the latest judged against the ones before.

    Parameters
    ----------
    probe : str
        Probe ID as recorded (``--meta probe=ID`` of ``honed probe calibrate --store``).
    store : Store, URL, path, "default" or None
        The store.
    rules : {"western-electric", "nelson", "limits"}
        Run rules of the individuals charts.
    baseline : int, optional
        Earliest calibrations that set the limits (default: all but the latest).
    since, until : str, optional
        ISO 8601 window on the measurement time.

    Returns
    -------
    ProbeHistoryRun
        Individuals charts of t_x, t_y, t_z [mm], a_x, a_y, a_z, |a| and residual rms [mm]
        with their drift per day; each rule the latest calibration breaks is a HonedWarning.

    Raises
    ------
    InputError
        A probe the store has no calibration of (the message lists the stored probes).
    DegenerateError
        Fewer than 3 calibrations.
    """
    from honed.store import probe_history

    db = open_store(store)
    found = probe_history(probe, db, rules=rules, baseline=baseline, since=since, until=until)
    return ProbeHistoryRun(history=found, url=db.display_url)
