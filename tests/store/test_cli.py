"""End to end through ``honed.cli.main`` on both back ends: record, list, chart, export.

What a lab does with the store, command by command, on the embedded SQLite file and on a real
PostgreSQL server (``store_url``, tests/store/conftest.py): calibrate a probe four times (the
last with its readings offset by a known 0.05 mm, so that its t moves by 0.05 mm along a) and
see the drift flagged by ``probe history``; measure edge profiles of two lots and chart them
with ``edge spc``; list and export everything.  Then the faults of the store through the
command line: each is exit 1 with one ``error:`` line.
"""

from __future__ import annotations

import csv
import json
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import write_edge_profiles
from tests.store.conftest import free_port

#: The offset added to every reading of the last calibration [mm]: its t moves by -a·δ.
OFFSET_MM = 0.05


def _lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.strip()]


def _readings(sim: Path, folder: Path, count: int) -> list[Path]:
    """``count`` copies of the simulated readings: small independent noise on γ [mm] (2 µm),
    and the last copy offset by ``OFFSET_MM``."""
    header, *rows = (sim / "measurements.csv").read_text().splitlines()
    names = header.split(",")
    gamma = names.index("gamma")
    rng = np.random.default_rng(7)
    folder.mkdir()
    out = []
    for k in range(count):
        lines = [header]
        for row in rows:
            cells = row.split(",")
            value = float(cells[gamma]) + rng.normal(0.0, 0.002)
            cells[gamma] = repr(value + (OFFSET_MM if k == count - 1 else 0.0))
            lines.append(",".join(cells))
        path = folder / f"readings_{k}.csv"
        path.write_text("\n".join(lines) + "\n")
        out.append(path)
    return out


@pytest.mark.slow
def test_record_list_chart_and_export_through_the_cli(
    run, store_url: str, sim: Path, tmp_path: Path
) -> None:
    # --- four calibrations of probe PLT-9, on four days --------------------------------
    cals = []
    for k, readings in enumerate(_readings(sim, tmp_path / "readings", 4)):
        code, out, err = run(
            ["probe", "calibrate", str(readings), "--artifact", str(sim / "artifact.csv"),
             "--store", store_url, "--meta", "probe=PLT-9", "--meta", "cmm=CMM-A",
             "--meta", f"measured_at=2026-03-0{k + 1}T09:00:00Z", "--json"]
        )  # fmt: skip
        assert code == 0, err
        cals.append(json.loads(out))
    # the new calibration (t moved by 50 µm along a) lies outside the prediction interval of
    # the three before it (about ±33 s with 3 earlier values and 8 quantities): a warning at once
    assert (
        "warning: the new calibration calibration:4 of probe 'PLT-9' is outside the "
        "prediction interval of its 3 calibrations before on t_" in err
    )
    a = np.array(cals[-1]["a"])
    shift = np.array(cals[-1]["t"]) - np.mean([c["t"] for c in cals[:-1]], axis=0)
    assert shift == pytest.approx(-OFFSET_MM * a, abs=0.002)  # the known answer of the offset
    # the same readings again: already stored, nothing new
    code, _, err = run(
        ["probe", "calibrate", str(tmp_path / "readings" / "readings_0.csv"), "--artifact",
         str(sim / "artifact.csv"), "--store", store_url, "--meta", "probe=PLT-9"]
    )  # fmt: skip
    assert code == 0 and "already stored as calibration:1" in err

    # --- the probe's history ------------------------------------------------------------
    code, out, err = run(["probe", "history", "--probe", "PLT-9", "--store", store_url, "--json"])
    assert code == 0, err
    hist = json.loads(out)
    assert (hist["n_calibrations"], hist["n_baseline"]) == (4, 3)
    assert hist["latest"]["ref"] == "calibration:4"
    assert hist["latest"]["measured_at"] == "2026-03-04T09:00:00Z"
    axis = int(np.argmax(np.abs(a)))  # the t component the offset moves most
    broken = {b["quantity"] for b in hist["latest"]["broken"]}
    assert f"t_{'xyz'[axis]}" in broken
    assert "breaks western-electric-1 on t_" in err  # and a warning line for each
    report = tmp_path / "history.html"
    code, out, _ = run(["probe", "history", "--probe", "PLT-9", "--store", store_url,
                        "--report", str(report)])  # fmt: skip
    assert code == 0 and "latest calibration:4 breaks" in out
    assert "<svg" in report.read_text()

    # --- edge radii of two lots, and their SPC ------------------------------------------
    radii = [30.0 + 0.25 * i for i in range(12)]
    files = write_edge_profiles(tmp_path / "profiles", radii)
    measured = []
    for lot, group in (("L1", files[:6]), ("L2", files[6:])):
        code, out, err = run(["edge", "radius", *map(str, group), "--store", store_url,
                              "--meta", f"lot={lot}", "--json"])  # fmt: skip
        assert code == 0, err
        measured += [r["radius_um"] for r in json.loads(out)]
    code, out, _ = run(["edge", "radius", *map(str, files), "--store", store_url])
    assert "0 of 12 file(s) measured; 12 already in" in out  # a rerun fits nothing
    code, out, err = run(["edge", "spc", "--store", store_url, "--tolerance", "25:35",
                          "--by", "lot", "--json"])  # fmt: skip
    assert code == 0, err
    spc = json.loads(out)
    assert spc["chart"] == "xbar-r" and spc["labels"] == ["L1", "L2"]
    assert spc["charts"]["xbar"]["points"] == pytest.approx(
        [np.mean(measured[:6]), np.mean(measured[6:])], rel=1e-12
    )
    assert spc["capability"]["mean"] == pytest.approx(np.mean(measured), rel=1e-12)
    report = tmp_path / "spc.html"
    code, out, _ = run(["edge", "spc", "--store", store_url, "--tolerance", "25:35",
                        "--report", str(report)])  # fmt: skip
    assert code == 0 and "Individuals / moving range chart: 12 samples" in out
    assert report.read_text().count("<svg") >= 2

    # --- list and export ----------------------------------------------------------------
    code, out, _ = run(["store", "list", "--store", store_url, "--json"])
    rows = json.loads(out)
    assert sorted({r["kind"] for r in rows}) == ["calibration", "edge"]
    assert len(rows) == 16 and all(r["ref"].startswith(r["kind"] + ":") for r in rows)
    code, out, _ = run(["store", "show", "calibration:4", "--store", store_url, "--json"])
    assert json.loads(out)["result"]["t"] == cals[-1]["t"]
    code, out, _ = run(["store", "export", str(tmp_path / "cal.csv"), "--store", store_url,
                        "--kind", "calibration"])  # fmt: skip
    assert code == 0 and out.startswith("4 calibration record(s)")
    with open(tmp_path / "cal.csv", newline="", encoding="utf-8") as handle:
        exported = list(csv.DictReader(handle))
    assert [r["probe"] for r in exported] == ["PLT-9"] * 4
    assert [json.loads(r["result"])["t"] for r in exported] == [c["t"] for c in cals]
    pq = pytest.importorskip("pyarrow.parquet")
    code, _, _ = run(["store", "export", str(tmp_path / "l2.parquet"), "--store", store_url,
                      "--where", "lot=L2"])  # fmt: skip
    table = pq.read_table(tmp_path / "l2.parquet")
    assert sorted(table.column("radius_um").to_pylist()) == sorted(measured[6:])


def test_store_faults_through_the_cli(run, store_url: str, sim: Path) -> None:
    code, _, err = run(["probe", "calibrate", str(sim / "measurements.csv"), "--artifact",
                        str(sim / "artifact.csv"), "--store", store_url, "--meta", "probe=P1"])  # fmt: skip
    assert code == 0, err
    for args, match in [
        (["probe", "history", "--probe", "NOPE"],
         "no calibrations of probe 'NOPE' in the store .*; the stored probes are: P1"),
        (["probe", "history", "--probe", "P1"], "probe 'P1' has 1 calibration\\(s\\)"),
        (["store", "show", "doe:7"], "no record doe:7 in the store"),
    ]:  # fmt: skip
        code, _, err = run([*args, "--store", store_url])
        assert code == 1 and len(_lines(err)) == 1, err
        assert err.startswith("error: ")
        import re

        assert re.search(match, err), err


@pytest.mark.parametrize(
    ("url", "match"),
    [
        ("postgresql+psycopg://lab@db:notaport/honed", "is not a valid SQLAlchemy URL"),
        ("mysql://lab@db/honed", "uses the 'mysql' database, which the store does not support"),
        ("postgresql+psycopg://lab@127.0.0.1/", "names no database"),
        ("sqlite://", "names no SQLite file"),
    ],
)
def test_a_malformed_store_url_is_one_line(run, sim: Path, url: str, match: str) -> None:
    for args in (
        ["store", "list"],
        ["probe", "calibrate", str(sim / "measurements.csv"), "--artifact",
         str(sim / "artifact.csv"), "--meta", "probe=P1"],
    ):  # fmt: skip
        code, out, err = run([*args, "--store", url])
        assert code == 1 and out == ""  # refused before any work
        assert _lines(err) == [_lines(err)[0]] and err.startswith("error: ") and match in err


def test_an_unreachable_server_is_one_line(run) -> None:
    pytest.importorskip("psycopg")
    url = f"postgresql+psycopg://honed@127.0.0.1:{free_port()}/honed"
    for args in (["store", "list"], ["edge", "spc"], ["probe", "history", "--probe", "P1"]):
        code, _, err = run([*args, "--store", url])
        assert code == 1 and len(_lines(err)) == 1
        assert err.startswith(f"error: cannot connect to the store {url} (")
        assert "check the host, port and credentials" in err


def test_a_password_never_shows(run) -> None:
    pytest.importorskip("psycopg")
    url = f"postgresql+psycopg://honed:s3cret@127.0.0.1:{free_port()}/honed"
    code, _, err = run(["store", "list", "--store", url])
    assert code == 1 and "s3cret" not in err and "***" in err


def test_a_file_that_is_not_a_store(run, tmp_path: Path) -> None:
    path = tmp_path / "notes.db"
    path.write_bytes(b"these are not the records you are looking for" * 40)
    code, _, err = run(["store", "list", "--store", str(path)])
    assert code == 1 and len(_lines(err)) == 1
    assert f"{path} is not a honed store" in err


def test_a_locked_sqlite_store_while_recording_edges(run, tmp_path: Path, monkeypatch) -> None:
    db = tmp_path / "lab.sqlite3"
    files = write_edge_profiles(tmp_path / "p", [30.0, 31.0])
    assert run(["edge", "radius", str(files[0]), "--store", str(db)])[0] == 0
    monkeypatch.setenv("HONED_STORE_LOCK_TIMEOUT", "0.2")
    holder = sqlite3.connect(db)
    holder.execute("BEGIN EXCLUSIVE")
    try:
        code, _, err = run(["edge", "radius", *map(str, files), "--store", str(db)])
    finally:
        holder.rollback()
        holder.close()
    assert code == 1 and len(_lines(err)) == 1
    assert "is locked by another process (waited 0.2 s)" in err
    code, out, _ = run(["edge", "radius", *map(str, files), "--store", str(db)])
    assert code == 0 and "1 of 2 file(s) measured; 1 already in" in out  # nothing half-written
