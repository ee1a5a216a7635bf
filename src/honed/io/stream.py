"""Append-only result files for long batches: JSON Lines or CSV, one record per line.

A batch (hundreds of profile files, a design sweep) writes each record as soon as it is
computed, so a crash or Ctrl-C loses nothing already finished; reopening the same file
resumes: the keys already written successfully are in :attr:`ResultStream.done` and a partly
written last line (the process died while writing it) is cut off.  Records of failed items
carry an ``error`` field; they are retried on resume and the newest record of a key is the one
that counts.

One writer per file: :func:`open_result_stream` takes an exclusive lock on the file (released
when the stream is closed or the process ends, however it ends), so a second run with the same
``--out`` -- by the same path, another relative or absolute spelling of it, or a symlink --
refuses with a message naming the process that holds it, instead of interleaving records.
Each record is written with one ``write`` of the whole line to a file opened for appending.
:func:`read_result_stream` refuses a torn line or row (not valid JSON, the wrong number of CSV
cells) with its line number.

This is the one exception to "write to a temporary name and rename": a stream is appended
line by line on purpose, and every complete line is a valid record.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import stat
from collections.abc import Callable, Hashable, Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO

from honed._results import to_jsonable
from honed.errors import InputError
from honed.io._guard import one_line, open_binary, regular_file

__all__ = ["ResultStream", "lock_holder", "open_result_stream", "read_result_stream"]

_FORMATS = {".jsonl": "jsonl", ".ndjson": "jsonl", ".csv": "csv"}
_FIX = "give a new --out file or delete this one"


def _format_of(path: Path) -> str:
    kind = _FORMATS.get(path.suffix.lower())
    if kind is None:
        raise InputError(
            f"result file {path} must end in .jsonl, .ndjson or .csv; got {path.suffix or 'none'}"
        )
    return kind


def _cut_partial_line(handle: BinaryIO) -> None:
    """Drop a last line without its newline: a record the writer did not finish."""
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


def _complete_text(file: Path, data: bytes | None = None) -> str:
    """The file's text up to its last newline (a last line being written is left out)."""
    if data is None:
        with open_binary(
            regular_file(file, what="result", kind=".jsonl or .csv"), what="result"
        ) as f:
            data = f.read()
    raw = data[: data.rfind(b"\n") + 1]
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise InputError(
            f"result file {file} line {line} is not UTF-8 text: not a result file; {_FIX}"
        ) from None


def _open_output(path: Path) -> BinaryIO:
    """Open ``path`` for appending (created if missing), refusing anything but a regular file.

    The file is opened without blocking and checked on the open descriptor, so a named pipe or
    a device given as ``--out`` is refused at once instead of waiting forever for a writer.
    """
    parent = path.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise InputError(
            f"cannot create the folder of result file {path}: a file is in the way of "
            f"{parent}; give an --out path whose folders are folders"
        ) from None
    except PermissionError:
        raise InputError(
            f"cannot create the folder {parent} for result file {path}: permission denied; "
            "choose a location you can write to"
        ) from None
    flags = os.O_RDWR | os.O_APPEND | os.O_CREAT | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(path, flags | getattr(os, "O_CLOEXEC", 0), 0o666)
    except IsADirectoryError:
        raise InputError(
            f"result file {path} is a folder; give a .jsonl or .csv file path"
        ) from None
    except PermissionError:
        raise InputError(
            f"cannot write result file {path}: permission denied; choose a location you can "
            "write to"
        ) from None
    except OSError as exc:
        raise InputError(
            f"cannot open result file {path} ({one_line(exc.strerror or exc)}); choose another "
            "--out file"
        ) from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        kind = "named pipe (FIFO)" if stat.S_ISFIFO(mode) else "device or socket"
        raise InputError(
            f"result file {path} is a {kind}, not a regular file: a result stream is appended "
            "and read back; give a .jsonl or .csv file path"
        )
    if flags & getattr(os, "O_NONBLOCK", 0):
        os.set_blocking(fd, True)
    return os.fdopen(fd, "a+b", buffering=0)


def _parse(file: Path, text: str, kind: str, key: str) -> list[dict[str, Any]]:
    records: list[dict[str, Any]] = []
    if kind == "jsonl":
        for number, line in enumerate(text.splitlines(), start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError as exc:
                raise InputError(
                    f"result file {file} line {number} is not valid JSON ({exc.msg}): a torn or "
                    f"foreign line; {_FIX}"
                ) from None
            if not isinstance(record, dict) or key not in record:
                raise InputError(
                    f"result file {file} line {number} is not a record with a {key!r} field; {_FIX}"
                )
            records.append(record)
        return records
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None:
        return records
    if key not in header:
        raise InputError(
            f"result file {file} has no {key!r} column (header: {', '.join(header)}); {_FIX}"
        )
    for row in reader:
        if not row:
            continue
        if len(row) != len(header):
            raise InputError(
                f"result file {file} line {reader.line_num} has {len(row)} cells where the "
                f"header has {len(header)}: a torn row; {_FIX}"
            )
        cells = zip(header, row, strict=True)
        records.append({name: (cell if cell != "" else None) for name, cell in cells})
    return records


def read_result_stream(path: str | os.PathLike[str], *, key: str = "file") -> list[dict[str, Any]]:
    """Read the complete records of a result file (JSON Lines or CSV).

    A last line without its newline (being written, or cut short by a crash) is left out;
    every other line must be a whole record.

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
        Unknown suffix, a line that is not a JSON object or a CSV row with the wrong number of
        cells (a torn record: the message gives its line number), a record without ``key``.
    """
    file = Path(path)
    kind = _format_of(file)
    return _parse(file, _complete_text(file), kind, key)


def lock_holder(path: str | os.PathLike[str]) -> int | None:
    """The process id holding the lock on ``path`` (Linux ``/proc/locks``), or None."""
    try:
        st = os.stat(path)
        with open("/proc/locks", encoding="ascii") as handle:
            lines = handle.read().splitlines()
    except OSError:
        return None
    device = f"{os.major(st.st_dev):02x}:{os.minor(st.st_dev):02x}:{st.st_ino}"
    for line in lines:
        fields = line.split()
        if "->" in fields or len(fields) < 6:  # a waiter, not the holder
            continue
        if fields[5] == device and fields[4].isdigit():
            return int(fields[4])
    return None


def _lock(handle: BinaryIO, path: Path) -> None:
    """Take the exclusive lock on the open file, or refuse naming the process holding it."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock (documented in docs/scale.md)
        return
    try:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = lock_holder(path)
        who = f"PID {holder}" if holder else "another process"
        handle.close()
        raise InputError(
            f"result file {path} is being written by another run ({who}); wait for it to "
            "finish or give another --out file"
        ) from None


class ResultStream:
    """An open, locked, append-only result file; use :func:`open_result_stream`.

    Attributes
    ----------
    path : Path
        The file.
    done : set
        Keys with a successful record (no ``error``), including those written before a resume.
        A key is ``index(record)`` (by default the ``key`` field).
    failed : set
        Keys whose newest record is an error.
    """

    def __init__(
        self,
        path: Path,
        *,
        key: str,
        columns: Sequence[str] | None,
        resume: bool,
        index: Callable[[Mapping[str, Any]], Hashable] | None = None,
    ) -> None:
        self.path = path
        self.key = key
        self.kind = _format_of(path)
        self._index = index or (lambda record: str(record[key]))
        self.done: set[Any] = set()
        self.failed: set[Any] = set()
        self.columns: list[str] | None = list(columns) if columns is not None else None
        if self.kind == "csv" and self.columns is None:
            raise InputError(f"a CSV result file needs its column names ({path}); give columns")
        if self.columns is not None and key not in self.columns:
            self.columns.insert(0, key)
        if self.kind == "csv" and self.columns is not None and "error" not in self.columns:
            self.columns.append("error")
        # "a+": create it if needed, never truncate before the lock is ours
        self._handle: BinaryIO = _open_output(path)
        try:
            _lock(self._handle, path)
            if not resume:
                self._handle.truncate(0)
            _cut_partial_line(self._handle)
            self._handle.seek(0)
            data = self._handle.read()
            if data:
                records = _parse(path, _complete_text(path, data), self.kind, key)
                if self.kind == "csv":
                    self._check_header(data)
                for record in records:
                    self._mark(record)
            elif self.kind == "csv":
                self._write_line(self._csv_line(self.columns or []))
        except BaseException:
            self._handle.close()
            raise

    def _check_header(self, data: bytes) -> None:
        header = next(csv.reader(io.StringIO(data.decode("utf-8"))), [])
        if header and header != self.columns:
            raise InputError(
                f"result file {self.path} has columns {', '.join(header)} but this run writes "
                f"{', '.join(self.columns or [])}; {_FIX}"
            )

    def _mark(self, record: Mapping[str, Any]) -> None:
        name = self._index(record)
        if record.get("error"):
            self.done.discard(name)
            self.failed.add(name)
        else:
            self.failed.discard(name)
            self.done.add(name)

    @staticmethod
    def _csv_line(cells: Sequence[str]) -> str:
        buffer = io.StringIO()
        csv.writer(buffer, lineterminator="\n").writerow(cells)
        return buffer.getvalue()

    def _write_line(self, line: str) -> None:
        """Append one whole line: a single write of all its bytes (repeated only if partial)."""
        data = memoryview(line.encode("utf-8"))
        while data:
            written = self._handle.write(data)
            data = data[written or 0 :]

    def write(self, record: Mapping[str, Any]) -> None:
        """Append one record (must contain the key field); it is on disk when this returns."""
        if self.key not in record:
            raise InputError(f"a result record needs a {self.key!r} field; got {sorted(record)}")
        if self.kind == "jsonl":
            line = json.dumps(to_jsonable(dict(record)), allow_nan=False, separators=(",", ":"))
            self._write_line(line + "\n")
        else:
            cells = [_cell(record.get(column)) for column in self.columns or []]
            self._write_line(self._csv_line(cells))
        self._mark(record)

    def close(self) -> None:
        """Flush to disk, release the lock and close the file."""
        if not self._handle.closed:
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
    index: Callable[[Mapping[str, Any]], Hashable] | None = None,
) -> ResultStream:
    """Open a JSON Lines (``.jsonl``) or CSV (``.csv``) result file for appending, locked.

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
    index : callable, optional
        The resume key of a record (default its ``key`` field); a file batch keys on the
        resolved path and content hash, so that any spelling of a path is the same file.

    Returns
    -------
    ResultStream

    Raises
    ------
    InputError
        Unknown suffix, an existing file that is not a result file of this shape, or a file
        another process is writing (the message names its PID).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "radii.jsonl"
    >>> with open_result_stream(out) as stream:
    ...     stream.write({"file": "a.csv", "radius_um": 12.5})
    ...     stream.write({"file": "b.csv", "error": "no edge found"})
    >>> with open_result_stream(out) as stream:
    ...     sorted(stream.done)
    ['a.csv']
    """
    return ResultStream(Path(path), key=key, columns=columns, resume=resume, index=index)
