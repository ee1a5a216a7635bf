"""Tables with a header row (CSV or spreadsheet), checked against a schema.

One mechanism for every table the command line reads (probe measurements, artifacts, DOE data,
edge radii, forces): required and optional columns, numeric or text, finite values, extra
columns kept but not checked.  Every problem becomes an :class:`~honed.errors.InputError` that
names the file, the row (1-based, counting the header as row 1, as an editor or a spreadsheet
shows it) or column, and the fix.

What an ordinary file may look like (issue 11):

- CSV separated by ``,``, ``;`` or tabs, detected from the header row (``sep=`` overrides);
  decimal commas detected in a ``;``- or tab-separated file (``decimal=`` overrides), as
  Excel writes CSV in most of Europe; a UTF-8 byte-order mark and CRLF line ends are fine.
- Spreadsheets ``.xlsx``, ``.xlsm``, ``.xlsb``, ``.xls`` and ``.ods`` through python-calamine
  (MIT; one maintained reader, written in Rust, for all five formats, where openpyxl reads
  only ``.xlsx`` and took 1.0 s of CPU for a 20 000 x 10 sheet that python-calamine read in
  0.15 s): the first sheet unless ``sheet=`` names one, the first non-empty row as the header.
- A header cell ``v [m/min]`` is the column ``v`` with unit ``m/min`` (:attr:`TableData.units`);
  where a schema column declares its unit (``Column("qx", unit="mm")``), a header that says
  otherwise is refused rather than read in the wrong unit.

:func:`read_columns` parses with the standard library's ``csv`` module and numpy and returns a
:class:`TableData` (a mapping of column name to array that the core's functions take as they
take a DataFrame); :func:`read_table` returns the same as a pandas DataFrame (with the units in
``frame.attrs["units"]``).  pandas is imported only by :func:`read_table`, so that a command
that needs no DataFrame (``honed doe fit``) does not pay for it.
"""

from __future__ import annotations

import csv
import difflib
import io
import math
import os
import re
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from operator import itemgetter
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from honed.errors import InputError
from honed.io._guard import (
    LIMIT_ENV,
    InputLimits,
    describe_bytes,
    input_limits,
    one_line,
    quote,
    regular_file,
)

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

__all__ = [
    "SPREADSHEET_SUFFIXES",
    "Column",
    "TableData",
    "read_columns",
    "read_table",
    "split_unit",
    "write_table",
]

#: Whole numbers beyond 2^53 cannot be told apart as float64 (a facet id of 1e300 would
#: otherwise wrap to -9223372036854775808 in int64).
_MAX_EXACT_INT = 2**53
#: Longest header row accepted [characters].
_MAX_HEADER_CHARS = 1_000_000
#: File name endings read as spreadsheets (python-calamine); anything else is CSV text.
SPREADSHEET_SUFFIXES = (".xlsx", ".xlsm", ".xlsb", ".xls", ".ods")
#: Column separators a CSV file may use (detected from the header row).
SEPARATORS = (",", ";", "\t")
#: Decimal marks a CSV file may use.
DECIMALS = (".", ",")
#: Data rows scanned to detect a decimal comma.
_SNIFF_ROWS = 200
#: Column kinds of a schema.
KINDS = ("float", "float_or_empty", "int", "text", "auto")

_UNIT_HEADER = re.compile(r"^(?P<name>.*?\S)\s*\[\s*(?P<unit>[^\[\]]*?)\s*\]$")
_COMMA_NUMBER = re.compile(r"^[+-]?\d*,\d+(?:[eE][+-]?\d+)?$")
_DOT_NUMBER = re.compile(r"^[+-]?\d*\.\d+(?:[eE][+-]?\d+)?$")
_SEP_NAMES = {",": "','", ";": "';'", "\t": "tab"}


@dataclass(frozen=True)
class Column:
    """A column of a table schema.

    ``kind`` is ``"float"`` (finite numbers), ``"float_or_empty"`` (numbers, empty cells become
    NaN: dropouts), ``"int"``, ``"text"`` or ``"auto"`` (numbers when every cell is one, else
    text).  ``unit`` is the unit the reader expects; a header ``name [unit]`` that names a
    different one is refused.
    """

    name: str
    kind: str = "float"
    required: bool = True
    unit: str = ""


def split_unit(header: str) -> tuple[str, str]:
    """``"v [m/min]"`` -> ``("v", "m/min")``; a header without brackets has no unit.

    Examples
    --------
    >>> split_unit("v [m/min]"), split_unit("Ra[µm]"), split_unit("T"), split_unit("x []")
    (('v', 'm/min'), ('Ra', 'µm'), ('T', ''), ('x', ''))
    """
    text = header.strip()
    match = _UNIT_HEADER.match(text)
    if match is None:
        return text, ""
    return match["name"].strip(), match["unit"]


def _same_unit(a: str, b: str) -> bool:
    def norm(u: str) -> str:
        return "".join(u.split()).replace("µ", "u").replace("μ", "u")

    return norm(a) == norm(b)


@dataclass(frozen=True, eq=False)
class TableData:
    """A checked table: columns by name (numpy arrays) and what the file said about them.

    Looks like a DataFrame where the core and the workflows look (``.columns``,
    ``table[name]`` -> array of ``float64`` numbers, ``int64`` whole numbers or text,
    ``name in table``, ``len(table)`` = rows), so the core's functions take it as they take a
    DataFrame; :meth:`to_frame` gives one.

    Attributes
    ----------
    path : Path
        The file read.
    names : tuple of str
        Column names in file order (units taken off the header).
    data : dict
        Name -> array of the ``n_rows`` data rows.
    units : dict
        Name -> unit for every header cell ``name [unit]``.
    rows : ndarray of int
        The file row (spreadsheet row, or CSV line) of each data row, for messages.
    format : str
        ``"csv"`` or the spreadsheet format (``"xlsx"``, ``"ods"``, ...).
    sep, decimal : str or None
        The CSV separator and decimal mark used (None for a spreadsheet).
    sheet : str or None
        The sheet read (None for CSV); ``sheets`` the sheet names of the workbook.
    """

    path: Path
    names: tuple[str, ...]
    data: dict[str, NDArray[Any]]
    units: dict[str, str] = field(default_factory=dict)
    rows: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    format: str = "csv"
    sep: str | None = ","
    decimal: str | None = "."
    sheet: str | None = None
    sheets: tuple[str, ...] = ()

    def __getitem__(self, name: str) -> NDArray[Any]:
        try:
            return self.data[name]
        except KeyError:
            raise KeyError(f"no column {name!r}; the columns are {', '.join(self.names)}") from None

    def __contains__(self, name: object) -> bool:
        return name in self.data

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        """The number of data rows (as ``len(DataFrame)``)."""
        return int(self.rows.size)

    def keys(self) -> tuple[str, ...]:
        """Column names in file order."""
        return self.names

    @property
    def columns(self) -> tuple[str, ...]:
        """Column names in file order (as ``DataFrame.columns``)."""
        return self.names

    @property
    def n_rows(self) -> int:
        """Number of data rows."""
        return int(self.rows.size)

    def describe(self) -> str:
        """How the file was read, for people: ``"';'-separated CSV with decimal commas"``."""
        if self.format != "csv":
            text = f"sheet {self.sheet!r} of a .{self.format} workbook"
            if len(self.sheets) > 1:
                text += f" (the first of {len(self.sheets)} sheets: {', '.join(self.sheets)})"
            return text
        sep = {",": "comma", ";": "semicolon", "\t": "tab"}.get(self.sep or ",", repr(self.sep))
        mark = "decimal commas" if self.decimal == "," else "decimal points"
        return f"{sep}-separated CSV with {mark}"

    def to_frame(self) -> pd.DataFrame:
        """The table as a pandas DataFrame (units in ``attrs["units"]``)."""
        import pandas as pd

        frame = pd.DataFrame({n: self.data[n] for n in self.names}, columns=list(self.names))
        frame.attrs["units"] = dict(self.units)
        return frame


def _suggest(name: str, available: Sequence[str]) -> str:
    close = difflib.get_close_matches(
        name, [a for a in available if len(a) <= 200], n=1, cutoff=0.6
    )
    return f" (did you mean {quote(close[0])}?)" if close else ""


def read_table(
    path: str | os.PathLike[str],
    columns: Sequence[Column],
    *,
    what: str = "table",
    min_rows: int = 1,
    limits: InputLimits | None = None,
    sep: str | None = None,
    decimal: str | None = None,
    sheet: str | int | None = None,
) -> pd.DataFrame:
    """Read a CSV file or spreadsheet and check it against ``columns``.

    Parameters
    ----------
    path : path-like
        CSV file (``,``, ``;`` or tab separated) or spreadsheet (``.xlsx``, ``.xls``, ``.ods``,
        ...) with a header row.
    columns : sequence of Column
        The schema; columns not listed are kept (as text) but not checked.
    what : str
        What the file holds, for messages ("probe measurements").
    min_rows : int
        Fewest data rows accepted.
    limits : InputLimits, optional
        Largest file accepted (``max_input_bytes``); default 512 MiB or ``HONED_MAX_INPUT_MB``.
    sep, decimal : str, optional
        CSV separator (``","``, ``";"``, ``"\\t"``) and decimal mark (``"."``, ``","``);
        detected when not given.
    sheet : str or int, optional
        Sheet of a spreadsheet, by name or 0-based index (default the first).

    Returns
    -------
    pandas.DataFrame
        Numeric columns as float64 (``int`` columns as int64), text columns as str; units of
        ``name [unit]`` headers in ``frame.attrs["units"]`` (the column is called ``name``).

    Raises
    ------
    InputError
        Missing file, a folder, pipe or device instead of a file, a file over the size limit,
        not text, empty file, missing column, non-numeric or non-finite cell, whole number out
        of range, a unit other than the schema's, too few rows.  Cells are quoted to at most
        80 characters, on one line.
    """
    table = read_columns(
        path,
        columns,
        what=what,
        min_rows=min_rows,
        limits=limits,
        sep=sep,
        decimal=decimal,
        sheet=sheet,
    )
    return table.to_frame()


def read_columns(
    path: str | os.PathLike[str],
    columns: Sequence[Column],
    *,
    what: str = "table",
    min_rows: int = 1,
    limits: InputLimits | None = None,
    sep: str | None = None,
    decimal: str | None = None,
    sheet: str | int | None = None,
    others: str = "raw",
) -> TableData:
    """Read and check a table as :func:`read_table` does, without pandas.

    Parameters
    ----------
    others : {"raw", "auto"}
        Columns outside the schema: kept as text, unchecked (``raw``), or as numbers where
        every cell is a number and as unchecked text otherwise (``auto``).
    path, columns, what, min_rows, limits, sep, decimal, sheet
        As :func:`read_table`.

    Returns
    -------
    TableData
        Columns by name, the units of the header and how the file was read.

    Raises
    ------
    InputError
        As :func:`read_table`.
    """
    if others not in ("raw", "auto"):
        raise ValueError(f"others={others!r}; choose 'raw' or 'auto'")
    for column in columns:
        if column.kind not in KINDS:  # a programming error, said plainly
            raise ValueError(f"Column kind {column.kind!r}; choose one of {', '.join(KINDS)}")
    if sep is not None and sep not in SEPARATORS:
        raise InputError(
            f"separator {sep!r} is not supported; give one of ',', ';' or a tab ('\\t')"
        )
    if decimal is not None and decimal not in DECIMALS:
        raise InputError(f"decimal mark {decimal!r} is not supported; give '.' or ','")
    is_sheet = Path(path).suffix.lower() in SPREADSHEET_SUFFIXES
    file = regular_file(path, what=what, kind="spreadsheet" if is_sheet else "CSV")
    limit = input_limits(limits).max_input_bytes
    size = file.stat().st_size
    if size > limit:
        raise InputError(
            f"{what} file {file} is {describe_bytes(size)}, more than the {describe_bytes(limit)} "
            f"a table may have; split it, or raise the limit with {LIMIT_ENV}"
        )
    if is_sheet:
        if sep is not None or decimal is not None:
            raise InputError(
                f"{what} file {file} is a spreadsheet, whose cells carry their own numbers; "
                "a separator or decimal mark applies to CSV files only"
            )
        raw = _read_sheet(file, what, sheet, limit, min_rows)
    else:
        if sheet is not None:
            raise InputError(
                f"{what} file {file} is a CSV file, which has no sheets; give a sheet only "
                "with a spreadsheet (.xlsx, .xls, .ods)"
            )
        raw = _read_csv(file, what, sep, decimal, min_rows)
    return _check(raw, file, columns, what=what, min_rows=min_rows, others=others)


# --- raw reading ---------------------------------------------------------------------------


@dataclass
class _Raw:
    header: list[str]
    rows: list[list[str]]
    numbers: list[int]  # file row of each data row
    format: str
    sep: str | None = None
    decimal: str | None = None
    sheet: str | None = None
    sheets: tuple[str, ...] = ()
    sep_detected: bool = False
    decimal_given: bool = False


def _not_text(file: Path, what: str, exc: UnicodeDecodeError) -> str:
    byte = exc.object[exc.start : exc.start + 1].hex() if exc.object else ""
    at = f" (byte 0x{byte} at offset {exc.start} is not UTF-8)" if byte else ""
    return (
        f"{what} file {file} is not a text file{at}; save the table as CSV (UTF-8) and give "
        "that file"
    )


def _empty(file: Path, what: str, min_rows: int) -> InputError:
    return InputError(
        f"{what} file {file} is empty; it needs a header row and at least {min_rows} data row(s)"
    )


def _detect_sep(header_line: str) -> str:
    """The separator of the header row: the most frequent of ``,``, ``;`` and tab outside quotes."""
    counts = dict.fromkeys(SEPARATORS, 0)
    quoted = False
    for ch in header_line:
        if ch == '"':
            quoted = not quoted
        elif not quoted and ch in counts:
            counts[ch] += 1
    best = max(SEPARATORS, key=lambda s: (counts[s], s == ","))
    return best if counts[best] > 0 else ","


def _detect_decimal(rows: Sequence[Sequence[str]], sep: str) -> str:
    """``","`` when the cells use decimal commas and none a decimal point (never with ``,``)."""
    if sep == ",":
        return "."
    commas = dots = 0
    for row in rows[:_SNIFF_ROWS]:
        for cell in row:
            text = cell.strip()
            if _COMMA_NUMBER.match(text):
                commas += 1
            elif _DOT_NUMBER.match(text):
                dots += 1
    return "," if commas and not dots else "."


def _read_csv(file: Path, what: str, sep: str | None, decimal: str | None, min_rows: int) -> _Raw:
    try:
        with file.open("rb") as handle:
            data = handle.read()
    except PermissionError:
        raise InputError(
            f"{what} file {file} cannot be read: permission denied; check the file's "
            "permissions or copy it somewhere you can read it"
        ) from None
    end = data.find(b"\n", 0, 4 * _MAX_HEADER_CHARS + 8)
    first = data if end < 0 else data[:end]
    if b"\x00" in first:
        raise InputError(
            f"{what} file {file} is not a text file (it holds NUL bytes); save the table as "
            "CSV (UTF-8) and give that file"
        )
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(_not_text(file, what, exc)) from None
    del data
    line_end = text.find("\n")
    header_line = text if line_end < 0 else text[:line_end]
    if len(header_line.rstrip("\r")) > _MAX_HEADER_CHARS:
        raise InputError(
            f"{what} file {file} has a header row longer than {_MAX_HEADER_CHARS} characters; "
            "the first row must hold the column names"
        )
    if not text.strip():
        raise _empty(file, what, min_rows)
    detected = sep is None
    sep = _detect_sep(header_line) if sep is None else sep
    # A cell may be as long as the file (the size limit bounds it); csv's default is 128 KiB.
    csv.field_size_limit(max(csv.field_size_limit(), min(len(text) + 1, 2**31 - 1)))
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=sep, strict=True)
    header: list[str] | None = None
    rows: list[list[str]] = []
    numbers: list[int] = []
    try:
        for record in reader:
            if not (record and (record[0].strip() or "".join(record).strip())):
                continue  # blank lines are skipped, as spreadsheets and pandas do
            if header is None:
                header = [c.strip() for c in record]
                continue
            rows.append(record)
            numbers.append(reader.line_num)
    except csv.Error as exc:
        reason = one_line(exc)
        if "end of data" in reason or "EOF" in reason:
            reason += ": a quoted cell is never closed"
        raise InputError(
            f"{what} file {file} is not a readable CSV file ({reason}, near line "
            f"{reader.line_num}); save it as comma-separated text with one header row"
        ) from None
    if header is None:
        raise _empty(file, what, min_rows)
    mark = _detect_decimal(rows, sep) if decimal is None else decimal
    return _Raw(
        header=header,
        rows=rows,
        numbers=numbers,
        format="csv",
        sep=sep,
        decimal=mark,
        sep_detected=detected,
        decimal_given=decimal is not None,
    )


def _cell_text(value: Any) -> str:
    """A spreadsheet cell as text: numbers exactly (``repr``), whole numbers without ``.0``."""
    if isinstance(value, bool):
        return "TRUE" if value else "FALSE"
    if isinstance(value, float):
        if math.isfinite(value) and value.is_integer() and abs(value) < 1e15:
            return str(int(value))
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if hasattr(value, "isoformat"):
        return str(value.isoformat())
    return "" if value is None else str(value)


def _check_archive(file: Path, what: str, limit: int) -> None:
    """A zip-based workbook's declared uncompressed size within the limit, before inflating."""
    try:
        with zipfile.ZipFile(file) as archive:
            total = sum(info.file_size for info in archive.infolist())
    except (zipfile.BadZipFile, OSError, ValueError):
        raise InputError(
            f"{what} file {file} is not a valid {file.suffix} workbook (not a zip archive); "
            "open it in the spreadsheet program and save it again, or save the sheet as CSV"
        ) from None
    if total > limit:
        raise InputError(
            f"{what} file {file} unpacks to {describe_bytes(total)}, more than the "
            f"{describe_bytes(limit)} a table may have; split it, or raise the limit with "
            f"{LIMIT_ENV}"
        )


def _read_sheet(file: Path, what: str, sheet: str | int | None, limit: int, min_rows: int) -> _Raw:
    from python_calamine import CalamineWorkbook

    suffix = file.suffix.lower()
    if suffix != ".xls":  # .xls is an OLE file; the others are zip archives
        _check_archive(file, what, limit)
    try:
        with file.open("rb"):
            pass
    except PermissionError:
        raise InputError(
            f"{what} file {file} cannot be read: permission denied; check the file's "
            "permissions or copy it somewhere you can read it"
        ) from None
    try:
        book = CalamineWorkbook.from_path(str(file))
        names = tuple(book.sheet_names)
        if not names:
            raise _empty(file, what, min_rows)
        if sheet is None:
            chosen = names[0]
        elif isinstance(sheet, int) and not isinstance(sheet, bool):
            if not 0 <= sheet < len(names):
                raise InputError(
                    f"{what} file {file} has {len(names)} sheet(s); sheet index {sheet} is "
                    f"out of range (0..{len(names) - 1}: {', '.join(names)})"
                )
            chosen = names[sheet]
        else:
            if str(sheet) not in names:
                raise InputError(
                    f"{what} file {file} has no sheet {quote(sheet)}"
                    f"{_suggest(str(sheet), names)}; its sheets are {', '.join(names)}"
                )
            chosen = str(sheet)
        cells = book.get_sheet_by_name(chosen).to_python(skip_empty_area=False)
    except InputError:
        raise
    except Exception as exc:  # calamine's own errors: a damaged or password-protected file
        raise InputError(
            f"{what} file {file} cannot be read as a {suffix} workbook ({one_line(exc, 200)}); "
            "open it in the spreadsheet program and save it again, or save the sheet as CSV"
        ) from None
    header: list[str] | None = None
    rows: list[list[str]] = []
    numbers: list[int] = []
    for index, record in enumerate(cells, start=1):
        texts = [_cell_text(v) for v in record]
        if all(not t.strip() for t in texts):
            continue
        if header is None:
            header = [t.strip() for t in texts]
            continue
        rows.append(texts)
        numbers.append(index)
    if header is None:
        raise InputError(
            f"{what} file {file}: sheet {chosen!r} is empty; it needs a header row and at least "
            f"{min_rows} data row(s)"
        )
    # Columns left of or right of the table (no name, no values) are not columns.
    keep = [
        j for j, name in enumerate(header) if name or any(j < len(r) and r[j].strip() for r in rows)
    ]
    header = [header[j] for j in keep]
    rows = [[r[j] if j < len(r) else "" for j in keep] for r in rows]
    return _Raw(
        header=header,
        rows=rows,
        numbers=numbers,
        format=suffix.lstrip("."),
        sep=None,
        decimal=None,
        sheet=chosen,
        sheets=names,
    )


# --- checking ------------------------------------------------------------------------------


def _where(file: Path, raw: _Raw, index: int) -> str:
    return f"{file}, row {raw.numbers[index]}"


def _separator_hint(raw: _Raw, name: str) -> str:
    """Why a header lacks a column that it plainly holds: another separator, say so."""
    if raw.format != "csv":
        return ""
    for other in SEPARATORS:
        if other == raw.sep:
            continue
        for cell in raw.header:
            parts = [split_unit(p)[0] for p in cell.split(other)]
            if len(parts) > 1 and name in parts:
                return (
                    f"; the header looks {_SEP_NAMES[other]}-separated but the file was read "
                    f"with {_SEP_NAMES[raw.sep or ',']} between columns (give --sep "
                    f"{'tab' if other == chr(9) else other!r} where the command has it)"
                )
    return ""


def _width_message(file: Path, what: str, raw: _Raw, index: int, count: int) -> str:
    text = (
        f"{what} file {_where(file, raw, index)} has {count} cells but the header has "
        f"{len(raw.header)} columns"
    )
    if raw.sep == ",":
        return text + (
            "; if its numbers use decimal commas, save the file with ';' between columns "
            "(Excel's European CSV), else quote the cell that holds a comma"
        )
    return text + "; fix that row (a separator inside a cell needs quotes)"


def _number_problem(cell: str, raw: _Raw) -> str:
    """Why ``cell`` is not a number, when the cause is the decimal mark."""
    text = cell.strip()
    if raw.format != "csv":
        if _COMMA_NUMBER.match(text):
            return " (text with a decimal comma: format the cells as numbers)"
        return ""
    if raw.decimal == "." and _COMMA_NUMBER.match(text):
        if raw.sep == ",":
            return (
                " (a decimal comma in a comma-separated file: save it with ';' between columns "
                "or with decimal points)"
            )
        if raw.decimal_given:
            return (
                " (a decimal comma, but the decimal mark was set to '.': give --decimal ',' or "
                "leave it out to detect it)"
            )
        return (
            " (a decimal comma, but the file's other numbers use decimal points: use one "
            "decimal mark throughout, or give --decimal ',' where the command has it)"
        )
    if raw.decimal == "," and _DOT_NUMBER.match(text):
        if raw.decimal_given:
            return (
                " (a decimal point, but the decimal mark was set to ',': give --decimal '.' or "
                "leave it out to detect it)"
            )
        return (
            " (a decimal point, but the file's numbers use decimal commas: use one decimal "
            "mark throughout, or give --decimal '.' where the command has it)"
        )
    return ""


def _to_numbers(
    cells: list[str], raw: _Raw, *, allow_empty: bool
) -> tuple[NDArray[np.float64], int | None]:
    """Cells (as written) as float64 and the index of the first that is not a number.

    Empty cells are NaN when ``allow_empty`` and an error otherwise; a literal ``nan`` is
    always an error.  With decimal commas a cell holding ``.`` is an error (``1.234`` might be
    a thousands separator), and Python's ``1_000`` is never a number.
    """
    comma = raw.decimal == ","
    joined = "".join(cells)
    if "_" not in joined and not (comma and "." in joined):
        try:  # the common case: every cell a number (surrounding blanks are fine)
            fast = [c.replace(",", ".") for c in cells] if comma and "," in joined else cells
            values = np.array(fast, dtype=float) if fast else np.zeros(0)
        except ValueError:
            pass
        else:
            if not np.isnan(values).any():
                return values, None
    cells = list(map(str.strip, cells))
    values = np.empty(len(cells))
    for i, c in enumerate(cells):
        if c == "" and allow_empty:
            values[i] = np.nan
            continue
        try:
            if "_" in c or (comma and "." in c):
                raise ValueError
            values[i] = float(c.replace(",", ".") if comma else c)
        except ValueError:
            return values, i
        if values[i] != values[i]:  # a literal nan
            return values, i
    return values, None


def _check(
    raw: _Raw, file: Path, columns: Sequence[Column], *, what: str, min_rows: int, others: str
) -> TableData:
    names: list[str] = []
    units: dict[str, str] = {}
    for j, cell in enumerate(raw.header):
        name, unit = split_unit(cell)
        if not name:
            name = f"Unnamed: {j}"
        names.append(name)
        if unit:
            units[name] = unit
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise InputError(
            f"{what} file {file} has the column {quote(repeated[0])} more than once; "
            "keep one column of each name"
        )
    for column in columns:
        if column.required and column.name not in names:
            expected = ",".join(c.name for c in columns if c.required)
            raise InputError(
                f"{what} file {file} has no column {column.name!r}"
                f"{_suggest(column.name, names)}{_separator_hint(raw, column.name)}; "
                f"the header must contain {expected}"
            )
    for column in columns:
        unit = units.get(column.name, "")
        if column.unit and unit and not _same_unit(unit, column.unit):
            raise InputError(
                f"{what} file {file}: column {column.name!r} is in {unit} (its header says so) "
                f"but must be in {column.unit}; convert the values to {column.unit} and name "
                f"the column {column.name} [{column.unit}] or {column.name}"
            )
    width = len(names)
    if set(map(len, raw.rows)) - {width}:
        for i, row in enumerate(raw.rows):
            if len(row) > width:
                if any(c.strip() for c in row[width:]):
                    raise InputError(_width_message(file, what, raw, i, len(row)))
                del row[width:]
            elif len(row) < width:
                row.extend([""] * (width - len(row)))
    n = len(raw.rows)
    if n < min_rows:
        raise InputError(f"{what} file {file} has {n} data row(s); need at least {min_rows}")
    schema = {c.name: c for c in columns}
    data: dict[str, NDArray[Any]] = {}
    for j, name in enumerate(names):
        cells = list(map(itemgetter(j), raw.rows))  # as written; stripped where it matters
        wanted = schema.get(name)
        if wanted is None:
            numbers = None
            if others == "auto" and cells:
                values, bad = _to_numbers(cells, raw, allow_empty=False)
                numbers = values if bad is None and not np.isinf(values).any() else None
            data[name] = numbers if numbers is not None else _text_array(cells)
            continue
        data[name] = _convert(cells, wanted, raw, file, what)
    return TableData(
        path=file,
        names=tuple(names),
        data=data,
        units=units,
        rows=np.asarray(raw.numbers, dtype=np.int64),
        format=raw.format,
        sep=raw.sep,
        decimal=raw.decimal,
        sheet=raw.sheet,
        sheets=raw.sheets,
    )


def _text_array(cells: Sequence[str]) -> NDArray[Any]:
    """Stripped text cells as an object array (a fixed-width str array of one 50 MB cell would
    need 200 MB per row)."""
    out = np.empty(len(cells), dtype=object)
    out[:] = list(map(str.strip, cells))
    return out


def _convert(cells: list[str], column: Column, raw: _Raw, file: Path, what: str) -> NDArray[Any]:
    name = column.name
    if column.kind == "text":
        text = _text_array(cells)
        values = text.tolist()
        if "" in values:
            i = values.index("")
            raise InputError(f"{what} file {_where(file, raw, i)}: column {name!r} is empty")
        return text
    allow_empty = column.kind == "float_or_empty"
    if column.kind == "auto":  # numbers when every filled cell is one, else text
        _, bad = _to_numbers([c for c in cells if c.strip()], raw, allow_empty=False)
        if bad is not None:
            return _convert(cells, Column(name, "text"), raw, file, what)
    numbers, bad = _to_numbers(cells, raw, allow_empty=allow_empty)
    if bad is not None:
        cell = cells[bad].strip()
        shown = "an empty cell" if cell == "" else quote(cell)
        raise InputError(
            f"{what} file {_where(file, raw, bad)}: column {name!r} has {shown}, "
            f"not a number{_number_problem(cell, raw)}; fix or remove that row"
        )
    infinite = np.isinf(numbers)
    if infinite.any():
        index = int(np.flatnonzero(infinite)[0])
        raise InputError(
            f"{what} file {_where(file, raw, index)}: column {name!r} is infinite; "
            "fix or remove that row"
        )
    if column.kind == "int":
        whole = numbers == np.round(numbers)
        inside = np.abs(numbers) <= _MAX_EXACT_INT
        if not np.all(whole & inside):
            index = int(np.flatnonzero(~(whole & inside))[0])
            reason = (
                "must be a whole number"
                if not whole[index]
                else f"must be a whole number between -2^53 and 2^53 (±{_MAX_EXACT_INT})"
            )
            raise InputError(
                f"{what} file {_where(file, raw, index)}: column {name!r} {reason}; "
                f"got {quote(cells[index].strip())}"
            )
        return numbers.astype(np.int64)
    return numbers


# --- writing -------------------------------------------------------------------------------


def _format_cell(value: Any, float_format: str) -> str:
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return str(bool(value))
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        number = float(value)
        return "" if math.isnan(number) else float_format % number
    return str(value)


def write_table(
    path: str | os.PathLike[str],
    data: pd.DataFrame | Mapping[str, Any],
    *,
    float_format: str = "%.10g",
    units: Mapping[str, str] | None = None,
) -> Path:
    """Write a CSV file atomically (temporary name, then rename).

    Parameters
    ----------
    path : path-like
        The CSV file to write.
    data : DataFrame or mapping of column name to values
        Columns of equal length.
    float_format : str
        printf format of floating-point cells (NaN is written as an empty cell).
    units : mapping, optional
        Unit of a column: its header is written ``name [unit]``, which every reader of
        :mod:`honed.io.tables` takes back as the name and the unit.
    """
    from honed.io.atomic import atomic_path

    if hasattr(data, "to_dict") and hasattr(data, "columns"):
        columns = {str(c): list(data[c]) for c in data.columns}
    else:
        columns = {str(k): list(np.asarray(v, dtype=object).ravel()) for k, v in dict(data).items()}
    lengths = {len(v) for v in columns.values()}
    if len(lengths) > 1:
        raise InputError("columns to write have different lengths; give one value per row in each")
    unit_of = dict(units or {})
    header = [f"{n} [{unit_of[n]}]" if unit_of.get(n) else n for n in columns]
    count = lengths.pop() if lengths else 0
    target = Path(path)
    with atomic_path(target) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle, lineterminator="\n")
            writer.writerow(header)
            cols = list(columns.values())
            for i in range(count):
                writer.writerow([_format_cell(col[i], float_format) for col in cols])
    return target
