"""CSV tables with a header row, checked against a schema.

One mechanism for every CSV the command line reads (probe measurements, artifacts, DOE data,
edge radii, forces): required and optional columns, numeric or text, finite values, extra
columns ignored.  Every problem becomes an :class:`~honed.errors.InputError` that names the
file, the row (1-based, counting the header as row 1) or column, and the fix.
"""

from __future__ import annotations

import csv
import difflib
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from honed.errors import InputError
from honed.io.atomic import atomic_path

__all__ = ["Column", "read_table", "write_table"]


@dataclass(frozen=True)
class Column:
    """A column of a table schema.

    ``kind`` is ``"float"`` (finite numbers), ``"float_or_empty"`` (numbers, empty cells become
    NaN: dropouts), ``"int"`` or ``"text"``.
    """

    name: str
    kind: str = "float"
    required: bool = True
    unit: str = ""


def _suggest(name: str, available: Sequence[str]) -> str:
    close = difflib.get_close_matches(name, available, n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def read_table(
    path: str | os.PathLike[str],
    columns: Sequence[Column],
    *,
    what: str = "table",
    min_rows: int = 1,
) -> pd.DataFrame:
    """Read a CSV file and check it against ``columns``.

    Parameters
    ----------
    path : path-like
        CSV file with a header row.
    columns : sequence of Column
        The schema; columns not listed are kept but not checked.
    what : str
        What the file holds, for messages ("probe measurements").
    min_rows : int
        Fewest data rows accepted.

    Returns
    -------
    pandas.DataFrame
        Numeric columns as float64 (``int`` columns as int64), text columns as str.

    Raises
    ------
    InputError
        Missing file, empty file, missing column, non-numeric or non-finite cell, too few rows.
    """
    file = Path(path)
    if not file.exists():
        raise InputError(f"{what} file {file} does not exist; check the path")
    if file.is_dir():
        raise InputError(f"{what} path {file} is a folder; give a CSV file")
    try:
        frame = pd.read_csv(file, dtype=str, keep_default_na=False, skipinitialspace=True)
    except pd.errors.EmptyDataError:
        raise InputError(
            f"{what} file {file} is empty; it needs a header row and at least {min_rows} data row(s)"
        ) from None
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise InputError(f"{what} file {file} is not a readable CSV file ({exc})") from None
    # pandas renames a repeated header to "name.1"; read the header ourselves to catch it.
    with file.open(newline="", encoding="utf-8", errors="replace") as handle:
        header = [name.strip() for name in next(csv.reader(handle), [])]
    repeated = sorted({name for name in header if header.count(name) > 1})
    if repeated:
        raise InputError(
            f"{what} file {file} has the column {repeated[0]!r} more than once; "
            "keep one column of each name"
        )
    frame.columns = [str(c).strip() for c in frame.columns]
    available = list(frame.columns)
    for column in columns:
        if column.required and column.name not in frame.columns:
            expected = ",".join(c.name for c in columns if c.required)
            raise InputError(
                f"{what} file {file} has no column {column.name!r}{_suggest(column.name, available)}; "
                f"the header must contain {expected}"
            )
    if len(frame) < min_rows:
        raise InputError(
            f"{what} file {file} has {len(frame)} data row(s); need at least {min_rows}"
        )
    out = frame.copy()
    for column in columns:
        if column.name not in frame.columns:
            continue
        raw = frame[column.name].astype(str).str.strip()
        if column.kind == "text":
            empty = raw == ""
            if empty.any():
                row = int(np.flatnonzero(empty.to_numpy())[0]) + 2
                raise InputError(f"{what} file {file}, row {row}: column {column.name!r} is empty")
            out[column.name] = raw
            continue
        allow_empty = column.kind == "float_or_empty"
        values = pd.to_numeric(
            raw.where(raw != "", "nan" if allow_empty else "<empty>"), errors="coerce"
        )
        numbers = values.to_numpy(dtype=float)
        bad = np.isnan(numbers) & ~(allow_empty & (raw == "").to_numpy())
        if bad.any():
            index = int(np.flatnonzero(bad)[0])
            cell = raw.iloc[index]
            shown = "an empty cell" if cell == "" else f"{cell!r}"
            raise InputError(
                f"{what} file {file}, row {index + 2}: column {column.name!r} has {shown}, "
                "not a number; fix or remove that row"
            )
        infinite = np.isinf(numbers)
        if infinite.any():
            index = int(np.flatnonzero(infinite)[0])
            raise InputError(
                f"{what} file {file}, row {index + 2}: column {column.name!r} is infinite; "
                "fix or remove that row"
            )
        if column.kind == "int":
            if not np.all(numbers == np.round(numbers)):
                index = int(np.flatnonzero(numbers != np.round(numbers))[0])
                raise InputError(
                    f"{what} file {file}, row {index + 2}: column {column.name!r} must be a "
                    f"whole number; got {raw.iloc[index]!r}"
                )
            out[column.name] = numbers.astype(np.int64)
        else:
            out[column.name] = numbers
    return out


def write_table(
    path: str | os.PathLike[str],
    data: pd.DataFrame | Mapping[str, Any],
    *,
    float_format: str = "%.10g",
) -> Path:
    """Write a CSV file atomically (temporary name, then rename)."""
    frame = data if isinstance(data, pd.DataFrame) else pd.DataFrame(dict(data))
    target = Path(path)
    with atomic_path(target) as tmp:
        frame.to_csv(tmp, index=False, float_format=float_format)
    return target
