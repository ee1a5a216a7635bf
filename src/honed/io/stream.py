"""Append-only result files for long batches: JSON Lines or CSV, one record per line.

A batch (hundreds of profile files, a design sweep) writes each record as soon as it is
computed and flushes it, so a crash or Ctrl-C loses nothing already finished; reopening the
same file resumes: the keys already written successfully are in :attr:`ResultStream.done` and
a partly written last line (the process died while writing it) is cut off.  Records of failed
items carry an ``error`` field; they are retried on resume and the newest record of a key is
the one that counts.

This is the one exception to "write to a temporary name and rename": a stream is appended
line by line on purpose, and every complete line is a valid record.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, TextIO

from honed._results import to_jsonable
from honed.errors import InputError

__all__ = ["ResultStream", "open_result_stream", "read_result_stream"]

_FORMATS = {".jsonl": "jsonl", ".ndjson": "jsonl", ".csv": "csv"}


def _format_of(path: Path) -> str:
    kind = _FORMATS.get(path.suffix.lower())
    if kind is None:
        raise InputError(
            f"result file {path} must end in .jsonl, .ndjson or .csv; got {path.suffix or 'none'}"
        )
    return kind


def _cut_partial_line(path: Path) -> None:
    """Drop a last line without its newline: a record the writer did not finish."""
    with path.open("rb+") as handle:
        handle.seek(0, os.SEEK_END)
        size = handle.tell()
        if size == 0:
            return
        handle.seek(size - 1)
        if handle.read(1) == b"\n":
            return
        handle.seek(0)
        data = handle.read()
        handle.truncate(data.rfind(b"\n") + 1)


def _cell(value: Any) -> str:
    value = to_jsonable(value)
    if value is None:
        return ""
    if isinstance(value, list):
        return "; ".join(str(to_jsonable(v)) for v in value)
    if isinstance(value, dict):
        return json.dumps(value, allow_nan=False)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return str(value)


def read_result_stream(path: str | os.PathLike[str], *, key: str = "file") -> list[dict[str, Any]]:
    """Read the complete records of a result file (JSON Lines or CSV).

    Parameters
    ----------
    path : path-like
        ``.jsonl`` / ``.ndjson`` or ``.csv`` file written by :class:`ResultStream`.
    key : str
        The field that names each record; every record must have it.

    Returns
    -------
    list of dict
        In file order (CSV cells are strings; empty cells are ``None``).

    Raises
    ------
    InputError
        Unknown suffix, a line that is not a JSON object, or a record without ``key``.
    """
    file = Path(path)
    kind = _format_of(file)
    text = file.read_text(encoding="utf-8")
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    records: list[dict[str, Any]] = []
    if kind == "jsonl":
        for number, line in enumerate(text.splitlines(), start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError as exc:
                raise InputError(
                    f"result file {file} line {number} is not valid JSON ({exc.msg}); "
                    f"give a new --out file or delete this one"
                ) from None
            if not isinstance(record, dict) or key not in record:
                raise InputError(
                    f"result file {file} line {number} is not a record with a {key!r} field; "
                    f"give a new --out file or delete this one"
                )
            records.append(record)
        return records
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return records
    header = rows[0]
    if key not in header:
        raise InputError(
            f"result file {file} has no {key!r} column (header: {', '.join(header)}); "
            f"give a new --out file or delete this one"
        )
    for row in rows[1:]:
        if row:
            records.append(
                {
                    name: (cell if cell != "" else None)
                    for name, cell in zip(header, row, strict=False)
                }
            )
    return records


class ResultStream:
    """An open, append-only result file; use :func:`open_result_stream`.

    Attributes
    ----------
    path : Path
        The file.
    done : set of str
        Keys with a successful record (no ``error``), including those written before a resume.
    failed : set of str
        Keys whose newest record is an error.
    """

    def __init__(
        self,
        path: Path,
        *,
        key: str,
        columns: Sequence[str] | None,
        resume: bool,
    ) -> None:
        self.path = path
        self.key = key
        self.kind = _format_of(path)
        self.done: set[str] = set()
        self.failed: set[str] = set()
        self.columns: list[str] | None = list(columns) if columns is not None else None
        if self.kind == "csv" and self.columns is None:
            raise InputError(f"a CSV result file needs its column names ({path}); give columns")
        if self.columns is not None and key not in self.columns:
            self.columns.insert(0, key)
        if self.kind == "csv" and self.columns is not None and "error" not in self.columns:
            self.columns.append("error")
        path.parent.mkdir(parents=True, exist_ok=True)
        existing = resume and path.exists() and path.stat().st_size > 0
        if existing:
            _cut_partial_line(path)
            records = read_result_stream(path, key=key)
            if self.kind == "csv":
                self._check_header(path)
            for record in records:
                name = str(record[key])
                if record.get("error"):
                    self.done.discard(name)
                    self.failed.add(name)
                else:
                    self.failed.discard(name)
                    self.done.add(name)
        self._handle: TextIO = path.open("a" if existing else "w", encoding="utf-8", newline="")
        if self.kind == "csv" and (not existing or path.stat().st_size == 0):
            self._write_line(self._csv_line(self.columns or []))

    def _check_header(self, path: Path) -> None:
        with path.open(encoding="utf-8", newline="") as handle:
            header = next(csv.reader(handle), [])
        if header and header != self.columns:
            raise InputError(
                f"result file {path} has columns {', '.join(header)} but this run writes "
                f"{', '.join(self.columns or [])}; give a new --out file or delete this one"
            )

    @staticmethod
    def _csv_line(cells: Sequence[str]) -> str:
        buffer = io.StringIO()
        csv.writer(buffer, lineterminator="\n").writerow(cells)
        return buffer.getvalue()

    def _write_line(self, line: str) -> None:
        self._handle.write(line)
        self._handle.flush()

    def write(self, record: Mapping[str, Any]) -> None:
        """Append one record (must contain the key field) and flush it to the file."""
        if self.key not in record:
            raise InputError(f"a result record needs a {self.key!r} field; got {sorted(record)}")
        name = str(record[self.key])
        if self.kind == "jsonl":
            line = json.dumps(to_jsonable(dict(record)), allow_nan=False, separators=(",", ":"))
            self._write_line(line + "\n")
        else:
            cells = [_cell(record.get(column)) for column in self.columns or []]
            self._write_line(self._csv_line(cells))
        if record.get("error"):
            self.failed.add(name)
            self.done.discard(name)
        else:
            self.done.add(name)
            self.failed.discard(name)

    def close(self) -> None:
        """Flush to disk and close the file."""
        if not self._handle.closed:
            self._handle.flush()
            os.fsync(self._handle.fileno())
            self._handle.close()

    def __enter__(self) -> ResultStream:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def open_result_stream(
    path: str | os.PathLike[str],
    *,
    key: str = "file",
    columns: Sequence[str] | None = None,
    resume: bool = True,
) -> ResultStream:
    """Open a JSON Lines (``.jsonl``) or CSV (``.csv``) result file for appending.

    Parameters
    ----------
    path : path-like
        Output file; its suffix selects the format.
    key : str
        The field naming each record (``"file"`` for file batches).
    columns : sequence of str, optional
        CSV columns in order (required for CSV; ``key`` and ``error`` are added if missing).
    resume : bool
        Keep an existing file and append (its finished keys are in ``done``); ``False``
        starts it afresh.

    Returns
    -------
    ResultStream

    Raises
    ------
    InputError
        Unknown suffix, an existing file that is not a result file of this shape.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "radii.jsonl"
    >>> with open_result_stream(out) as stream:
    ...     stream.write({"file": "a.csv", "radius_um": 12.5})
    ...     stream.write({"file": "b.csv", "error": "no edge found"})
    >>> sorted(open_result_stream(out).done)
    ['a.csv']
    """
    return ResultStream(Path(path), key=key, columns=columns, resume=resume)
