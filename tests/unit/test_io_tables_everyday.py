"""io.tables on ordinary files (issue 11 item 3): European CSV, tabs, BOM, CRLF, spreadsheets,
``name [unit]`` headers, and messages that name the real cause.

The truth of every "same values" test is the plain comma-separated file of the same numbers:
the readers must hand the fit exactly the same float64 values (compared with ``==``, not a
tolerance, since the same decimal text parses to the same double).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from honed import InputError
from honed.io.tables import Column, read_columns, read_table, split_unit, write_table
from tests.unit.spreadsheets import write_ods, write_xlsx

SCHEMA = [Column("v"), Column("f"), Column("T")]
ROWS = [(10.0, 0.04, 6.5), (38.0, 0.22, 7.25), (24.0, 0.13, 8.125)]


def _plain(tmp_path: Path) -> Path:
    path = tmp_path / "plain.csv"
    path.write_text("v,f,T\n" + "".join(f"{v!r},{f!r},{t!r}\n" for v, f, t in ROWS))
    return path


def _same(a: object, b: object) -> None:
    for name in ("v", "f", "T"):
        assert np.array_equal(a[name], b[name]), name  # type: ignore[index]


def test_european_csv_with_bom_crlf_and_units_reads_the_same_numbers(tmp_path: Path) -> None:
    path = tmp_path / "eu.csv"
    lines = ["v [m/min];f [mm/rev];T [min]"] + [
        ";".join(repr(x).replace(".", ",") for x in row) for row in ROWS
    ]
    path.write_bytes(b"\xef\xbb\xbf" + ("\r\n".join(lines) + "\r\n").encode())
    table = read_columns(path, SCHEMA)
    _same(table, read_columns(_plain(tmp_path), SCHEMA))
    assert (table.sep, table.decimal) == (";", ",")
    assert table.units == {"v": "m/min", "f": "mm/rev", "T": "min"}
    assert table.describe() == "semicolon-separated CSV with decimal commas"
    frame = read_table(path, SCHEMA)  # the pandas face: same numbers, units in attrs
    assert frame["f"].tolist() == [0.04, 0.22, 0.13] and frame.attrs["units"]["v"] == "m/min"


def test_tab_separated_and_blank_lines(tmp_path: Path) -> None:
    path = tmp_path / "tab.txt"
    path.write_text("v\tf\tT\n\n" + "".join(f"{v}\t{f}\t{t}\n\n" for v, f, t in ROWS))
    table = read_columns(path, SCHEMA)
    _same(table, read_columns(_plain(tmp_path), SCHEMA))
    assert table.sep == "\t" and table.rows.tolist() == [3, 5, 7]  # file lines, blanks counted


def test_xlsx_and_ods_read_the_same_numbers(tmp_path: Path) -> None:
    plain = read_columns(_plain(tmp_path), SCHEMA)
    header = ["T [min]", "note", "f", "v [m/min]"]  # any column order, an extra column
    rows = [[t, "x", f, v] for v, f, t in ROWS]
    book = write_xlsx(tmp_path / "runs.xlsx", {"Runs": [header, *rows], "Other": [["a"], [1]]})
    table = read_columns(book, SCHEMA)
    _same(table, plain)
    assert table.units == {"T": "min", "v": "m/min"} and table.sheet == "Runs"
    assert (
        table.describe() == "sheet 'Runs' of a .xlsx workbook (the first of 2 sheets: Runs, Other)"
    )
    assert table.rows.tolist() == [2, 3, 4]  # spreadsheet row numbers
    ods = read_columns(write_ods(tmp_path / "runs.ods", [header, *rows]), SCHEMA)
    _same(ods, plain)
    assert read_columns(book, [Column("a")], sheet="Other")["a"].tolist() == [1.0]
    assert read_columns(book, [Column("a")], sheet=1)["a"].tolist() == [1.0]


def test_spreadsheet_messages(tmp_path: Path) -> None:
    book = write_xlsx(tmp_path / "runs.xlsx", {"Runs": [["v", "f", "T"], [1, "0,5", 2]]})
    with pytest.raises(InputError, match=r"no sheet 'Run' \(did you mean 'Runs'\?\); its sheets"):
        read_columns(book, SCHEMA, sheet="Run")
    with pytest.raises(InputError, match=r"sheet index 3 is out of range \(0..0: Runs\)"):
        read_columns(book, SCHEMA, sheet=3)
    with pytest.raises(
        InputError, match=r"row 2: column 'f' has '0,5', not a number \(text with a decimal comma"
    ):
        read_columns(book, SCHEMA)
    with pytest.raises(InputError, match="a separator or decimal mark applies to CSV files only"):
        read_columns(book, SCHEMA, sep=";")
    with pytest.raises(InputError, match="is a CSV file, which has no sheets"):
        read_columns(_plain(tmp_path), SCHEMA, sheet="Runs")
    fake = tmp_path / "fake.xlsx"
    fake.write_text("v,f,T\n1,2,3\n")
    with pytest.raises(InputError, match=r"fake.xlsx is not a valid .xlsx workbook \(not a zip"):
        read_columns(fake, SCHEMA)


def test_unit_headers(tmp_path: Path) -> None:
    assert split_unit(" Ra [ µm ] ") == ("Ra", "µm")
    path = tmp_path / "u.csv"
    path.write_text("v [m/min],v,T\n1,2,3\n")
    with pytest.raises(InputError, match="has the column 'v' more than once"):
        read_columns(path, SCHEMA[:1])
    # A schema that knows its unit refuses a header in another unit (no silent mm/µm mix-up)
    path.write_text("qx [um],gamma [µm]\n1,2\n")
    schema = [Column("qx", unit="mm"), Column("gamma", unit="um")]
    with pytest.raises(
        InputError, match=r"column 'qx' is in um \(its header says so\) but must be in mm"
    ):
        read_columns(path, schema)
    path.write_text("qx [mm],gamma [µm]\n1,2\n")  # µm and um are the same unit
    assert read_columns(path, schema).units == {"qx": "mm", "gamma": "µm"}


def test_write_table_headers_round_trip_units(tmp_path: Path) -> None:
    path = write_table(
        tmp_path / "o.csv",
        {"run": [1, 2], "v": [10.0, float("nan")], "t": ["a", "b"]},
        units={"v": "m/min"},
    )
    assert path.read_text() == "run,v [m/min],t\n1,10,a\n2,,b\n"
    table = read_columns(path, [Column("v", "float_or_empty")])
    assert table.units == {"v": "m/min"} and np.isnan(table["v"][1])


@pytest.mark.parametrize(
    ("text", "kwargs", "message"),
    [
        # a decimal comma in a comma-separated file: the cell had to be quoted
        (
            'v,f,T\n10,"0,04",6\n',
            {},
            r"has '0,04', not a number \(a decimal comma in a comma-separated",
        ),
        # unquoted: the row has a cell too many, and the message says why
        (
            "v,f,T\n10,0,04,6\n",
            {},
            r"row 2 has 4 cells but the header has 3 columns; if its numbers use decimal commas",
        ),
        # mixed marks in a semicolon file
        (
            "v;f;T\n10;0,04;6.5\n",
            {},
            r"'0,04', not a number \(a decimal comma, but the file's other numbers use decimal points",
        ),
        # decimal commas forced, a decimal point in a cell (1.234 could be a thousands mark)
        (
            "v;f;T\n10;0,04;6.5\n",
            {"decimal": ","},
            r"'6.5', not a number \(a decimal point, but the decimal mark was set to ','",
        ),
        # the wrong separator forced: the header plainly holds the column
        (
            "v;f;T\n10;0,04;6\n",
            {"sep": ","},
            r"has no column 'v'; the header looks ';'-separated but the file was read with ','",
        ),
        ("v,f,T\n1_000,1,2\n", {}, r"column 'v' has '1_000', not a number"),
        (
            'v,f,T\n1,2,3\n"open,1,2\n',
            {},
            r"not a readable CSV file \(.*a quoted cell is never closed, near line",
        ),
    ],
)
def test_messages_name_the_real_cause(
    tmp_path: Path, text: str, kwargs: dict, message: str
) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(InputError, match=message):
        read_columns(path, SCHEMA, **kwargs)


def test_bad_separator_and_decimal_options(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="separator '|' is not supported"):
        read_columns(_plain(tmp_path), SCHEMA, sep="|")
    with pytest.raises(InputError, match="decimal mark ';' is not supported; give '.' or ','"):
        read_columns(_plain(tmp_path), SCHEMA, decimal=";")


def test_auto_columns_and_others(tmp_path: Path) -> None:
    path = tmp_path / "a.csv"
    path.write_text("tool,v,note,T\nA,1,,2\nB,2,x,3\n")
    table = read_columns(path, [Column("tool", "auto"), Column("T")], others="auto")
    assert table["tool"].tolist() == ["A", "B"] and table["v"].dtype == float
    assert table["note"].tolist() == ["", "x"]  # an extra column with an empty cell stays text


@pytest.mark.slow
def test_read_columns_does_not_import_pandas(tmp_path: Path) -> None:
    path = _plain(tmp_path)
    code = (
        "import sys; from honed.io.tables import read_columns, Column; "
        f"t = read_columns({str(path)!r}, [Column('v')]); "
        "assert 'pandas' not in sys.modules, 'pandas imported'; print(t['v'].sum())"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "72.0"
