"""io.tables: every bad-input path names the file, the row or column, and the fix."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from honed import InputError
from honed.io import Column, read_table, write_table

SCHEMA = [
    Column("facet", "int"),
    Column("qx"),
    Column("gamma"),
    Column("note", "text", required=False),
]


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "meas.csv"
    path.write_text(text, encoding="utf-8")
    return path


def test_reads_and_converts(tmp_path: Path) -> None:
    path = _write(tmp_path, "facet, qx ,gamma,extra\n1,0.5,2,x\n2,1e-3,3,y\n")
    frame = read_table(path, SCHEMA, what="probe measurements")
    assert frame["facet"].dtype == np.int64
    assert frame["qx"].tolist() == [0.5, 0.001]
    assert "extra" in frame.columns


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"probe measurements file .*nope.csv does not exist"):
        read_table(tmp_path / "nope.csv", SCHEMA, what="probe measurements")


def test_folder(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="is a folder; give a CSV file"):
        read_table(tmp_path, SCHEMA)


def test_empty_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="is empty; it needs a header row"):
        read_table(_write(tmp_path, ""), SCHEMA)


def test_header_only(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"has 0 data row\(s\); need at least 1"):
        read_table(_write(tmp_path, "facet,qx,gamma\n"), SCHEMA)


def test_misspelled_column_suggests(tmp_path: Path) -> None:
    path = _write(tmp_path, "facet,qx,gama\n1,2,3\n")
    with pytest.raises(
        InputError,
        match=r"no column 'gamma' \(did you mean 'gama'\?\); the header must contain facet,qx,gamma",
    ):
        read_table(path, SCHEMA)


@pytest.mark.parametrize("header", ["facet,qx,qx,gamma", "facet,qx, qx,gamma"])
def test_duplicated_column(tmp_path: Path, header: str) -> None:
    path = _write(tmp_path, f"{header}\n1,2,3,4\n")
    with pytest.raises(InputError, match="has the column 'qx' more than once"):
        read_table(path, SCHEMA)


def test_non_numeric_cell_row_number(tmp_path: Path) -> None:
    path = _write(tmp_path, "facet,qx,gamma\n1,2,3\n2,abc,4\n")
    with pytest.raises(InputError, match=r"row 3: column 'qx' has 'abc', not a number"):
        read_table(path, SCHEMA)


def test_empty_cell(tmp_path: Path) -> None:
    path = _write(tmp_path, "facet,qx,gamma\n1,,3\n")
    with pytest.raises(InputError, match=r"row 2: column 'qx' has an empty cell"):
        read_table(path, SCHEMA)


@pytest.mark.parametrize("cell", ["nan", "NaN"])
def test_nan_cell(tmp_path: Path, cell: str) -> None:
    path = _write(tmp_path, f"facet,qx,gamma\n1,{cell},3\n")
    with pytest.raises(InputError, match="row 2: column 'qx' has"):
        read_table(path, SCHEMA)


def test_infinite_cell(tmp_path: Path) -> None:
    path = _write(tmp_path, "facet,qx,gamma\n1,inf,3\n")
    with pytest.raises(InputError, match=r"row 2: column 'qx' is infinite"):
        read_table(path, SCHEMA)


def test_non_integer_id(tmp_path: Path) -> None:
    path = _write(tmp_path, "facet,qx,gamma\n1.5,1,3\n")
    with pytest.raises(
        InputError, match=r"row 2: column 'facet' must be a whole number; got '1.5'"
    ):
        read_table(path, SCHEMA)


def test_empty_text_cell(tmp_path: Path) -> None:
    path = _write(tmp_path, "facet,qx,gamma,note\n1,1,3,\n")
    with pytest.raises(InputError, match=r"row 2: column 'note' is empty"):
        read_table(path, SCHEMA)


def test_dropouts_allowed_where_declared(tmp_path: Path) -> None:
    path = _write(tmp_path, "x,z\n0,1\n1,\n2,3\n")
    frame = read_table(path, [Column("x"), Column("z", "float_or_empty")])
    assert np.isnan(frame["z"].iloc[1])


def test_write_table_roundtrip_and_atomic(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "out.csv"
    write_table(target, {"facet": [1, 2], "gamma": [0.1, 1 / 3]})
    frame = pd.read_csv(target)
    assert frame["gamma"].iloc[1] == pytest.approx(1 / 3, rel=1e-9)
    assert [p.name for p in target.parent.iterdir()] == ["out.csv"]
