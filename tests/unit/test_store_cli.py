"""``--store`` / ``--meta`` on the verbs and ``honed store list|show|export|import`` (SQLite).

The same commands on PostgreSQL, end to end, are in tests/store/test_cli.py.  Truths checked: a
stored record is the command's own ``--json`` (the store keeps the documented JSON unchanged),
its key is the SHA-256 of the input file(s) and the options (recomputed here from the file
bytes), recording the same work twice is one record, and a rerun of a batch measures only the
files that are not stored yet.
"""

from __future__ import annotations

import csv
import hashlib
import json
import sqlite3
from pathlib import Path

import pytest

from tests.conftest import write_edge_profiles


def _lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.strip()]


@pytest.fixture
def db(tmp_path: Path) -> str:
    return str(tmp_path / "lab.sqlite3")


def _calibrate(run, sim: Path, db: str, *extra: str) -> tuple[int, str, str]:
    return run(
        [
            "probe",
            "calibrate",
            str(sim / "measurements.csv"),
            "--artifact",
            str(sim / "artifact.csv"),
            "--store",
            db,
            *extra,
        ]
    )


def test_calibrate_records_its_json_keyed_on_the_inputs(run, sim: Path, db: str) -> None:
    code, out, err = _calibrate(run, sim, db, "--meta", "probe=PLT-7", "--meta", "CMM=A", "--json")
    assert code == 0, err
    assert _lines(err) == [f"stored as calibration:1 in sqlite:///{db}"]
    code, listed, _ = run(["store", "list", "--store", db, "--json"])
    assert code == 0
    rows = json.loads(listed)
    assert isinstance(rows, list) and len(rows) == 1
    assert (rows[0]["kind"], rows[0]["ref"], rows[0]["probe"]) == (
        "calibration",
        "calibration:1",
        "PLT-7",
    )
    code, shown, _ = run(["store", "show", "calibration:1", "--store", db, "--json"])
    record = json.loads(shown)
    assert record["result"] == json.loads(out)  # the documented JSON, unchanged
    assert record["cmm"] == "A"  # a --meta key that names a column fills it (any case)
    assert record["meta"] == {"probe": "PLT-7", "CMM": "A"}
    # the key: SHA-256 of (kind, input hash, canonical options); the input hash of two files is
    # the SHA-256 of their hashes in order
    digests = [
        hashlib.sha256((sim / name).read_bytes()).hexdigest()
        for name in ("measurements.csv", "artifact.csv")
    ]
    inputs = hashlib.sha256("\n".join(digests).encode()).hexdigest()
    options = json.dumps({"method": "linear", "t_reference": "quill"}, sort_keys=True,
                         separators=(",", ":"))  # fmt: skip
    key = hashlib.sha256(f"calibration\n{inputs}\n{options}".encode()).hexdigest()
    assert (record["input_sha256"], record["key"]) == (inputs, key)


def test_recording_the_same_calibration_twice_is_one_record(run, sim: Path, db: str) -> None:
    assert _calibrate(run, sim, db, "--meta", "probe=PLT-7")[0] == 0
    code, _, err = _calibrate(run, sim, db, "--meta", "probe=PLT-7", "--meta", "operator=jd")
    assert code == 0
    assert _lines(err) == [f"already stored as calibration:1 in sqlite:///{db}"]
    code, _, err = _calibrate(run, sim, db, "--meta", "probe=PLT-7", "--method", "unit")
    assert _lines(err) == [f"stored as calibration:2 in sqlite:///{db}"]  # other options


def test_meta_words_and_repeated_keys(run, sim: Path, db: str) -> None:
    code, _, err = _calibrate(
        run, sim, db, "--meta", "probe=PLT-7 operator=A. Smith", "--meta", "probe=PLT-8"
    )
    assert code == 0, err
    _, shown, _ = run(["store", "show", "calibration:1", "--store", db, "--json"])
    record = json.loads(shown)
    assert record["meta"] == {"probe": "PLT-8", "operator": "A. Smith"}  # the last probe=
    assert (record["probe"], record["operator"]) == ("PLT-8", "A. Smith")


def test_store_default_and_honed_store(run, sim: Path, db: str, monkeypatch) -> None:
    monkeypatch.setenv("HONED_STORE", db)
    code, _, err = _calibrate(run, sim, "default", "--meta", "probe=P1")
    assert code == 0, err
    code, out, _ = run(["store", "list", "--json"])  # no --store: HONED_STORE
    assert [r["probe"] for r in json.loads(out)] == ["P1"]


def test_validate_records_a_validation(run, sim: Path, db: str, tmp_path: Path) -> None:
    cal = tmp_path / "cal.json"
    assert _calibrate(run, sim, db, "--meta", "probe=PLT-7", "-o", str(cal))[0] == 0
    code, out, err = run(
        [
            "probe", "validate", str(sim / "measurements_moved.csv"), "--calibration", str(cal),
            "--reference", str(sim / "reference_moved.csv"), "--store", db, "--meta",
            "probe=PLT-7", "--json",
        ]
    )  # fmt: skip
    assert code == 0, err
    assert _lines(err) == [f"stored as validation:1 in sqlite:///{db}"]
    result = json.loads(out)
    _, shown, _ = run(["store", "show", "validation:1", "--store", db, "--json"])
    record = json.loads(shown)
    assert record["result"] == result
    eps_d = result["orthogonal"]["eps_d"]
    assert record["max_abs_eps_d"] == pytest.approx(max(abs(v) for v in eps_d), rel=1e-15)
    assert record["n_facets"] == len(result["facet"])
    assert record["calibration_sha256"] == hashlib.sha256(cal.read_bytes()).hexdigest()
    # history charts calibrations only: the validation is not one of them
    _, listed, _ = run(["store", "list", "--store", db, "--kind", "calibration", "--json"])
    assert len(json.loads(listed)) == 1


@pytest.mark.slow
def test_doe_fit_and_optimize_record_studies(run, db: str, tmp_path: Path) -> None:
    from honed.io.doe import paper_spec_path, read_paper_table3

    table = tmp_path / "t3.csv"
    read_paper_table3().to_csv(table, index=False)
    spec = tmp_path / "g4.toml"
    spec.write_text(paper_spec_path("IV").read_text())
    factors = ["--factor", "v=10:38", "--factor", "f=0.04:0.22", "--factor", "d=0.25:1",
               "--factor", "alpha=-6:6", "--factor", "r=0.4:1.2"]  # fmt: skip
    code, out, err = run(
        ["doe", "fit", str(table), *factors, "--response", "DIMI", "--model", "v,f,v:f",
         "--store", db, "--meta", "name=inconel", "--json"]
    )  # fmt: skip
    assert code == 0, err
    code, _, err = run(["doe", "optimize", str(spec), "--store", db])
    assert code == 0, err
    _, listed, _ = run(["store", "list", "--store", db, "--kind", "doe", "--json"])
    rows = {r["ref"]: r for r in json.loads(listed)}
    assert (rows["doe:1"]["name"], rows["doe:1"]["response"]) == ("inconel", "DIMI")
    assert rows["doe:2"]["name"] == "g4"
    _, shown, _ = run(["store", "show", "doe:1", "--store", db, "--json"])
    study = json.loads(shown)
    assert study["fits"]["DIMI"] == json.loads(out) == study["result"]
    assert study["options"]["terms"] == ["Intercept", "v", "f", "v:f"]
    assert len(study["data"]["observed"]["DIMI"]) == json.loads(out)["n_runs"]
    _, shown, _ = run(["store", "show", "doe:2", "--store", db, "--json"])
    assert json.loads(shown)["optimum"]["factors"] == {
        "v": 26.0, "f": 0.06, "d": 0.65, "alpha": 6.0, "r": 1.2,
    }  # fmt: skip


def test_edge_radius_records_in_batches_and_a_rerun_fills_in(run, db: str, tmp_path: Path) -> None:
    files = write_edge_profiles(tmp_path / "p", [30.0, 31.0, 32.0, 33.0])
    code, first, err = run(["edge", "radius", *map(str, files[:2]), "--store", db, "--meta",
                            "lot=L1", "--json"])  # fmt: skip
    assert code == 0, err
    code, out, _ = run(["edge", "radius", *map(str, files), "--store", db, "--meta", "lot=L2"])
    assert code == 0
    assert "2 of 4 file(s) measured; 2 already in" in out  # only the missing two are fitted
    assert f"2 new record(s) stored in sqlite:///{db}" in out
    _, listed, _ = run(["store", "list", "--store", db, "--kind", "edge", "--json"])
    rows = {Path(r["file"]).name: r for r in json.loads(listed)}
    assert {n: r["lot"] for n, r in rows.items()} == {
        "edge_00.csv": "L1", "edge_01.csv": "L1", "edge_02.csv": "L2", "edge_03.csv": "L2",
    }  # fmt: skip
    measured = {Path(r["file"]).name: r for r in json.loads(first)}
    ref = rows["edge_00.csv"]["ref"]
    _, shown, _ = run(["store", "show", ref, "--store", db, "--json"])
    record = json.loads(shown)
    assert record["result"] == measured["edge_00.csv"]  # the honed edge radius record
    assert record["input_sha256"] == hashlib.sha256(files[0].read_bytes()).hexdigest()
    assert record["radius_um"] == measured["edge_00.csv"]["radius_um"]
    # the same files again: nothing to fit, nothing new
    code, out, _ = run(["edge", "radius", *map(str, files), "--store", db])
    assert "0 of 4 file(s) measured; 4 already in" in out


def test_out_and_store_together_skip_only_what_both_hold(run, db: str, tmp_path: Path) -> None:
    files = write_edge_profiles(tmp_path / "p", [30.0, 31.0])
    out = str(tmp_path / "r.jsonl")
    assert run(["edge", "radius", str(files[0]), "--out", out])[0] == 0
    code, text, _ = run(["edge", "radius", *map(str, files), "--out", out, "--store", db])
    assert code == 0 and "2 of 2 file(s) measured" in text  # the store held neither
    code, text, _ = run(["edge", "radius", *map(str, files), "--out", out, "--store", db])
    assert "0 of 2 file(s) measured; 2 already in" in text


def test_edge_radius_batches_commit_as_results_arrive(
    run, db: str, tmp_path: Path, monkeypatch
) -> None:
    import honed.workflows.store as workflow

    monkeypatch.setattr(workflow, "BATCH_SIZE", 2)  # 5 files: transactions of 2, 2 and 1
    commits: list[int] = []
    real = workflow.EdgeRecorder.flush

    def flush(self) -> None:
        commits.append(len(self._batch))
        real(self)

    monkeypatch.setattr(workflow.EdgeRecorder, "flush", flush)
    files = write_edge_profiles(tmp_path / "p", [30.0, 30.5, 31.0, 31.5, 32.0])
    code, _, err = run(["edge", "radius", *map(str, files), "--store", db])
    assert code == 0, err
    assert [n for n in commits if n] == [2, 2, 1]


def test_import_of_an_out_file_adds_nothing_to_the_same_stored_run(
    run, db: str, tmp_path: Path
) -> None:
    files = write_edge_profiles(tmp_path / "p", [30.0, 31.0])
    out = tmp_path / "radii.jsonl"
    code, _, err = run(["edge", "radius", *map(str, files), "--out", str(out), "--store", db])
    assert code == 0, err
    code, _, err = run(["store", "import", str(out), "--store", db])
    assert code == 0
    assert _lines(err) == []
    # the import keys each record on its profile's SHA-256 and options, as --store did
    _, text, _ = run(["store", "import", str(out), "--store", db, "--json"])
    assert (json.loads(text)["inserted"], json.loads(text)["skipped"]) == (0, 2)
    other = str(tmp_path / "other.sqlite3")
    code, text, _ = run(["store", "import", str(out), "--store", other, "--meta", "lot=L7",
                         "--meta", "shift=night", "--json"])  # fmt: skip
    assert (code, json.loads(text)["inserted"]) == (0, 2)
    _, listed, _ = run(["store", "list", "--store", other, "--where", "lot=L7", "--json"])
    rows = json.loads(listed)
    assert len(rows) == 2
    _, shown, _ = run(["store", "show", rows[0]["ref"], "--store", other, "--json"])
    assert json.loads(shown)["meta"] == {
        "lot": "L7", "shift": "night", "imported": True, "input_hash_of": "profile file",
    }  # fmt: skip


def test_export_csv_and_parquet(run, db: str, tmp_path: Path) -> None:
    files = write_edge_profiles(tmp_path / "p", [30.0, 31.0, 32.0])
    _, out, _ = run(["edge", "radius", *map(str, files), "--store", db, "--json"])
    radii = sorted(r["radius_um"] for r in json.loads(out))
    code, text, err = run(["store", "export", str(tmp_path / "r.csv"), "--store", db])
    assert code == 0, err
    assert text.startswith("3 edge record(s) of sqlite:///")
    with open(tmp_path / "r.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert sorted(float(r["radius_um"]) for r in rows) == radii
    pq = pytest.importorskip("pyarrow.parquet")
    code, _, _ = run(["store", "export", str(tmp_path / "r.parquet"), "--store", db,
                      "--where", "radius_um=" + repr(radii[0])])  # fmt: skip
    assert code == 0
    assert pq.read_table(tmp_path / "r.parquet").column("radius_um").to_pylist() == radii[:1]


def test_list_text_and_filters(run, sim: Path, db: str) -> None:
    assert _calibrate(run, sim, db, "--meta", "probe=PLT-7", "--meta",
                      "measured_at=2026-01-05T08:00:00Z")[0] == 0  # fmt: skip
    code, out, _ = run(["store", "list", "--store", db])
    assert code == 0
    assert out.splitlines()[0].split()[:4] == ["ref", "recorded", "measured", "probe"]
    assert "calibration:1" in out and "2026-01-05 08:00:00" in out
    _, out, _ = run(["store", "list", "--store", db, "--since", "2026-02-01", "--json"])
    assert json.loads(out) == []
    _, out, _ = run(["store", "list", "--store", db, "--where", "probe=PLT-7", "--json"])
    assert [r["ref"] for r in json.loads(out)] == ["calibration:1"]
    _, out, _ = run(["store", "list", "--store", db, "--kind", "edge"])
    assert out.strip() == f"no edge records in sqlite:///{db}"


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--meta", "probe"], "--meta 'probe' is not KEY=VALUE"),
        ([], "a calibration record needs the probe ID; add --meta probe=ID"),
        (["--meta", "probe=A", "--meta", "measured_at=soon"], "is not an ISO 8601 time"),
    ],
)
def test_recording_mistakes_are_one_line(run, sim: Path, db: str, args, match: str) -> None:
    code, out, err = _calibrate(run, sim, db, *args)
    assert code == 1
    assert _lines(err) == [_lines(err)[0]] and err.startswith("error: ")
    assert match in err


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["store", "show", "edge42"], "record reference 'edge42' must be KIND:ID"),
        (["store", "show", "edge:42"], "no record edge:42 in the store"),
        (["store", "list", "--where", "lot"], "--where 'lot' must be KEY=VALUE"),
        (["store", "list", "--kind", "edge", "--where", "n_points=many"],
         "--where n_points='many': the column n_points holds a number"),
        (["store", "list", "--where", "color=red"], "no kind of record can be filtered by color"),
        (["store", "list", "--since", "yesterday"], "since must be an ISO 8601 time"),
        (["store", "export", "out.txt"], "cannot tell the export format of out.txt"),
        (["store", "import", "missing.jsonl"], "does not exist"),
        (["probe", "history", "--probe", "P9"], "no calibrations of probe 'P9' in the store"),
    ],
)  # fmt: skip
def test_store_command_mistakes_are_one_line(run, db: str, args, match: str) -> None:
    code, _, err = run([*args, "--store", db])
    assert code == 1
    assert len(_lines(err)) == 1 and err.startswith("error: ")
    assert match in err


def test_a_locked_store_file_is_one_line(run, sim: Path, db: str, monkeypatch) -> None:
    assert _calibrate(run, sim, db, "--meta", "probe=P1")[0] == 0
    monkeypatch.setenv("HONED_STORE_LOCK_TIMEOUT", "0.2")
    holder = sqlite3.connect(db)
    holder.execute("BEGIN EXCLUSIVE")
    try:
        code, _, err = _calibrate(run, sim, db, "--meta", "probe=P1", "--method", "unit")
    finally:
        holder.rollback()
        holder.close()
    assert code == 1
    assert len(_lines(err)) == 1
    assert "is locked by another process (waited 0.2 s)" in err
    assert "HONED_STORE_LOCK_TIMEOUT=SECONDS" in err
    monkeypatch.setenv("HONED_STORE_LOCK_TIMEOUT", "never")
    code, _, err = run(["store", "list", "--store", db])
    assert code == 1 and "HONED_STORE_LOCK_TIMEOUT='never' must be a positive number" in err


@pytest.mark.slow
def test_areal_cuts_are_separate_records_and_a_bad_file_is_retried(run, db: str, tmp_path: Path):
    from tests.unit.test_cli_edge_pipeline import _inputs

    files = [str(p) for p in _inputs(tmp_path / "scans")]  # 3 profiles, a scan, a bad file
    args = ["edge", "radius", *files, "--positions", "-20,20", "--store", db]
    code, out, err = run([*args, "--json"])
    assert code == 1 and "1 of 5 file(s) failed" in err  # the bad file
    measured = {r["file"]: r for r in json.loads(out) if "error" not in r}
    _, listed, _ = run(["store", "list", "--store", db, "--kind", "edge", "--json"])
    rows = {r["file"]: r for r in json.loads(listed)}
    assert set(rows) == set(measured)  # 3 profiles + 2 cuts of the scan
    assert {n for n in rows if "@" in n} == {f"{files[3]}@-20um", f"{files[3]}@20um"}
    for name, row in rows.items():
        assert row["radius_um"] == measured[name]["radius_um"]
    _, shown, _ = run(["store", "show", rows[f"{files[3]}@20um"]["ref"], "--store", db, "--json"])
    assert json.loads(shown)["options"]["position_um"] == "20"
    code, out, _ = run(args)  # the rerun measures only the bad file again
    assert code == 1 and "0 of 5 file(s) measured; 4 already in" in out


@pytest.mark.slow
def test_on_a_local_cluster_the_client_records_the_same(run, db: str, tmp_path: Path) -> None:
    from tests.unit.test_cli_edge_pipeline import _inputs

    files = [str(p) for p in _inputs(tmp_path / "scans")]
    args = ["edge", "radius", *files, "--positions", "-20,20"]
    there = str(tmp_path / "cluster.sqlite3")
    assert run([*args, "--store", db])[0] == 1
    assert run([*args, "--store", there, "--scheduler", "local:2"])[0] == 1
    listed = [
        {r["file"]: (r["key"], r["radius_um"]) for r in json.loads(
            run(["store", "list", "--store", url, "--kind", "edge", "--json"])[1])}
        for url in (db, there)
    ]  # fmt: skip
    assert listed[0] == listed[1] and len(listed[0]) == 5  # same keys, same radii


def test_probe_history_text_json_and_report(run, db: str, tmp_path: Path) -> None:
    import datetime as dt

    from honed.store import Entry, open_store

    # 12 calibrations of |a| = 1 ± 1e-4 (alternating), then one with |a| 50 sigma off
    scales = [1.0 + 1e-4 * (-1) ** i for i in range(12)] + [1.005]
    start = dt.datetime(2026, 1, 1, tzinfo=dt.UTC)
    entries = [
        Entry(
            result={"t": [1.0, 2.0, 3.0 + 1e-4 * (i % 3)], "a": [0.0, 0.0, s],
                    "residual_rms": 0.002},
            input_sha256=f"{i:064x}",
            fields={"probe": "PLT-7"},
            measured_at=start + dt.timedelta(days=i),
        )
        for i, s in enumerate(scales)
    ]  # fmt: skip
    open_store(db).record_many("calibration", entries)
    code, out, err = run(["probe", "history", "--probe", "PLT-7", "--store", db])
    assert code == 0
    assert out.startswith("Probe PLT-7: 13 calibrations (2026-01-01T00:00:00Z to 2026-01-13")
    assert "latest calibration:13 breaks western-electric-1 on scale" in out
    # and by the prediction interval of the 12 before it: 1.005 against 1 ± t(11) s sqrt(13/12)
    assert (
        "latest calibration:13 is outside the prediction interval of the 12 before it on scale"
        in out
    )
    warned = [line for line in _lines(err) if "breaks" in line]
    assert any(line.startswith("warning: the latest calibration calibration:13 of probe "
                               "'PLT-7' breaks western-electric-1 on scale") for line in warned)  # fmt: skip
    _, out, _ = run(["probe", "history", "--probe", "PLT-7", "--store", db, "--json"])
    data = json.loads(out)
    assert data["quantities"]["scale"]["center"] == pytest.approx(1.0, abs=1e-12)
    assert data["latest"]["values"]["scale"] == 1.005
    assert data["units"]["t_x"] == "mm" and data["store"] == f"sqlite:///{db}"
    # without the outlier in the window the latest is in control
    _, out, _ = run(["probe", "history", "--probe", "PLT-7", "--store", db, "--until",
                     "2026-01-12T12:00:00Z"])  # fmt: skip
    assert "latest calibration:12 is in control against the history" in out
