"""The store's API on both back ends (SQLite file, throwaway PostgreSQL server)."""

from __future__ import annotations

import csv
import datetime as dt
import json
import re
from pathlib import Path

import numpy as np
import pytest

from honed.errors import DegenerateError, HonedWarning, InputError
from honed.io.stream import open_result_stream
from honed.store import (
    HEAD_REVISION,
    Entry,
    edge_spc,
    export,
    hash_file,
    history,
    import_results,
    list_records,
    open_store,
    record,
    record_key,
    show,
)

SHA = "ab" * 32


def edge(i: int, radius: float = 30.0) -> Entry:
    return Entry(
        result={"file": f"e{i}.csv", "radius_um": radius, "radius_stderr_um": 0.3, "n_points": 90},
        input_sha256=f"{i:064x}",
        options={"residual": "vertical"},
        fields={"lot": f"L{i % 3}", "insert": f"I{i % 5}"},
        measured_at=dt.datetime(2026, 1, 1, tzinfo=dt.UTC) + dt.timedelta(minutes=i),
    )


def test_open_creates_the_schema_at_head(store_url: str) -> None:
    store = open_store(store_url)
    assert store.revision() == HEAD_REVISION
    assert {store.count(k) for k in ("calibration", "edge", "doe")} == {0}
    assert open_store(store).revision() == HEAD_REVISION  # an open Store passes through


def test_same_input_and_options_is_one_record(store_url: str) -> None:
    result = {"file": "a.csv", "radius_um": 31.5, "converged": True}
    first = record("edge", result, store=store_url, input_sha256=SHA, options={"r": "v"})
    again = record("edge", result, store=store_url, input_sha256=SHA, options={"r": "v"})
    other = record("edge", result, store=store_url, input_sha256=SHA, options={"r": "o"})
    assert (first.inserted, again.inserted, again.skipped, other.inserted) == (1, 0, 1, 1)
    assert first.keys[0] == record_key("edge", SHA, {"r": "v"})
    assert open_store(store_url).count("edge") == 2


def test_batches_and_a_rerun_that_fills_only_the_missing(store_url: str) -> None:
    store = open_store(store_url)
    part = store.record_many("edge", [edge(i) for i in range(0, 60, 2)], batch_size=7)
    assert (part.inserted, part.skipped) == (30, 0)
    full = store.record_many("edge", [edge(i) for i in range(60)], batch_size=7)
    assert (full.inserted, full.skipped) == (30, 30)
    assert store.count("edge") == 60
    keys = {record_key("edge", f"{i:064x}", {"residual": "vertical"}) for i in range(70)}
    assert len(store.existing_keys("edge", keys)) == 60
    # duplicates inside one batch are one record too
    dup = store.record_many("edge", [edge(100), edge(100)])
    assert (dup.inserted, dup.skipped) == (1, 1)


def test_list_show_and_filters(store_url: str) -> None:
    store = open_store(store_url)
    store.record_many("edge", [edge(i) for i in range(9)])
    store.record(
        "calibration",
        {"t": [1.0, 2.0, 3.0], "a": [0.0, 0.0, 1.0], "residual_rms": 0.002, "method": "linear"},
        input_sha256=SHA,
        probe="PLT-1",
        cmm="CMM-A",
        operator="ab",
        expanded_uncertainty=0.004,
        verdict="pass",
        meta={"room": "3"},
    )
    everything = list_records(store, limit=100)
    assert {r["kind"] for r in everything} == {"edge", "calibration"}
    assert len(everything) == 10
    lot = list_records(store, kind="edge", lot="L1")
    assert [r["lot"] for r in lot] == ["L1"] * 3
    only_cal = list_records(store, probe="PLT-1")
    assert [r["ref"] for r in only_cal] == ["calibration:1"]
    assert only_cal[0]["scale"] == pytest.approx(1.0)
    full = show("calibration:1", store=store)
    assert full["result"]["t"] == [1.0, 2.0, 3.0]
    assert full["meta"] == {"room": "3"}
    assert (full["t_z"], full["expanded_uncertainty"], full["verdict"]) == (3.0, 0.004, "pass")
    assert json.dumps(everything)  # JSON-safe
    since = list_records(store, kind="edge", since="2026-01-01T00:05:00Z")
    assert len(since) == 4


def test_doe_study_record(store_url: str) -> None:
    out = record(
        "doe",
        {"response": "T", "overall": 0.93, "units": {"overall": "1"}},
        store=store_url,
        input_sha256=SHA,
        name="group 2",
        response="T",
        spec={"factors": {"v": {"low": 10, "high": 38}}},
        optimum={"v": 20.0},
    )
    assert out.inserted == 1
    shown = show("doe:1", store=store_url)
    assert shown["spec"]["factors"]["v"]["high"] == 38 and shown["optimum"] == {"v": 20.0}


def test_results_with_numpy_and_nan_are_stored_as_json(store_url: str) -> None:
    result = {"radius_um": np.float64(30.5), "center_um": np.array([1.0, np.nan]), "n": np.int64(3)}
    record("edge", result, store=store_url, input_sha256=SHA)
    shown = show("edge:1", store=store_url)
    assert shown["result"] == {"radius_um": 30.5, "center_um": [1.0, None], "n": 3}
    assert shown["radius_um"] == 30.5


def test_inputs_are_hashed(store_url: str, tmp_path: Path) -> None:
    profile = tmp_path / "p.csv"
    profile.write_text("x,z\n0,0\n")
    out = record("edge", {"radius_um": 1.0}, store=store_url, inputs=[profile])
    assert show("edge:1", store=store_url)["input_sha256"] == hash_file(profile)
    assert out.inserted == 1


def test_export_csv_and_parquet(store_url: str, tmp_path: Path) -> None:
    store = open_store(store_url)
    store.record_many("edge", [edge(i, 30.0 + i) for i in range(5)])
    report = export(tmp_path / "radii.csv", store, kind="edge")
    assert report.n_records == 5 and report.format == "csv"
    with open(tmp_path / "radii.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert [float(r["radius_um"]) for r in rows] == [30.0, 31.0, 32.0, 33.0, 34.0]
    assert json.loads(rows[0]["result"])["file"] == "e0.csv"
    pq = pytest.importorskip("pyarrow.parquet")
    export(tmp_path / "radii.parquet", store, kind="edge", lot="L0")
    table = pq.read_table(tmp_path / "radii.parquet")
    assert table.column("radius_um").to_pylist() == [30.0, 33.0]


def test_import_jsonl_and_csv_results(store_url: str, tmp_path: Path) -> None:
    (tmp_path / "a.csv").write_text("x,z\n1,2\n")  # a profile file that still exists
    jsonl = tmp_path / "radii.jsonl"
    with open_result_stream(jsonl) as out:
        out.write({"file": "a.csv", "radius_um": 30.1, "residual": "vertical", "converged": True})
        out.write({"file": "b.csv", "radius_um": 29.7, "residual": "vertical"})
        out.write({"file": "c.csv", "error": "no arc found"})
        out.write({"file": "b.csv", "radius_um": 29.8, "residual": "vertical"})  # newest counts
    first = import_results(jsonl, store_url, lot="L9")
    assert (first.inserted, first.skipped) == (2, 0)
    again = import_results(jsonl, store_url, lot="L9")
    assert (again.inserted, again.skipped) == (0, 2)
    rows = {r["file"]: r for r in list_records(store_url, kind="edge")}
    assert rows["b.csv"]["radius_um"] == 29.8 and rows["a.csv"]["lot"] == "L9"
    a = show(rows["a.csv"]["ref"], store=store_url)
    assert a["input_sha256"] == hash_file(tmp_path / "a.csv")
    assert a["meta"]["input_hash_of"] == "profile file"
    assert show(rows["b.csv"]["ref"], store=store_url)["meta"]["input_hash_of"] == "record"
    table = tmp_path / "radii.csv"
    with open_result_stream(table, columns=["radius_um", "n_points"]) as out:
        out.write({"file": "d.csv", "radius_um": 28.0, "n_points": 120})
    assert import_results(table, store_url).inserted == 1
    d = show(list_records(store_url, kind="edge", file="d.csv")[0]["ref"], store=store_url)
    assert (d["radius_um"], d["n_points"]) == (28.0, 120)


def _calibrations(store_url: str, scales: list[float], probe: str = "PLT-7") -> None:
    store = open_store(store_url)
    start = dt.datetime(2026, 1, 1, tzinfo=dt.UTC)
    entries = [
        Entry(
            result={
                "t": [10.0 + 0.001 * (i % 3), -5.0, 120.0],
                "a": [0.0, 0.0, s],
                "scale": s,
                "residual_rms": 0.002 + 0.0001 * (i % 4),
            },
            input_sha256=f"{i + 1000:064x}",
            fields={"probe": probe, "cmm": "CMM-A"},
            measured_at=start + dt.timedelta(days=i),
        )
        for i, s in enumerate(scales)
    ]
    store.record_many("calibration", entries)


def test_probe_history_judges_the_latest_calibration(store_url: str) -> None:
    rng = np.random.default_rng(3)
    scales = list(1.0 + 0.0002 * rng.standard_normal(30))
    _calibrations(store_url, [*scales, 1.0030])  # the latest jumps by 15 sigma
    with pytest.warns(HonedWarning) as caught:
        res = history("PLT-7", store=store_url)
    # the history's own warnings (a garbage-collected connection of another test may add a
    # ResourceWarning to what pytest.warns records)
    messages = [str(w.message) for w in caught if issubclass(w.category, HonedWarning)]
    assert any(re.search(r"breaks western-electric-1 on scale \(individuals", m) for m in messages)
    assert len(messages) == len(res.warnings)
    assert res.n_calibrations == 31 and res.n_baseline == 30
    assert not res.in_control
    broken = {(b["quantity"], b["rule"]) for b in res.latest["broken"]}
    assert ("scale", "western-electric-1") in broken and ("a_z", "western-electric-1") in broken
    scale = res.quantities["scale"]
    assert scale.chart is not None
    assert scale.chart.location.center == pytest.approx(np.mean(scales))
    out = res.to_dict()
    assert out["quantities"]["scale"]["ucl"] > out["quantities"]["scale"]["center"]
    assert out["quantities"]["t_x"]["units"]["values"] == "mm"
    assert "PLT-7" in res.summary()
    from honed.report.html import render_report
    from honed.report.spc import probe_history_section

    assert "calibration history" in render_report("history", [probe_history_section(res)])


def test_probe_history_in_control_and_drift(store_url: str) -> None:
    # a steady drift of 1e-5 per day in |a|: the slope is recovered, and after 24 days the
    # latest calibration is beyond the limits that the earlier ones set
    scales = [1.0 + 1e-5 * i + 1e-6 * ((-1) ** i) for i in range(25)]
    _calibrations(store_url, scales)
    with pytest.warns(HonedWarning) as caught:
        res = history("PLT-7", store=store_url, rules="limits")
    assert any(
        re.search(r"calibration:25 .* breaks limits-1 on scale", str(w.message)) for w in caught
    )
    assert res.quantities["scale"].drift_per_day == pytest.approx(1e-5, rel=0.05)
    assert res.quantities["t_y"].chart is None  # t_y never changed: no limits, no false alarm
    assert res.quantities["t_y"].note == "all baseline values equal; no limits"


def test_probe_history_errors(store_url: str) -> None:
    _calibrations(store_url, [1.0, 1.0001], probe="PLT-1")
    with pytest.raises(
        InputError, match=r"no calibrations of probe 'PLT-9' .* stored probes are: PLT-1"
    ):
        history("PLT-9", store=store_url)
    with pytest.raises(DegenerateError, match="probe 'PLT-1' has 2 calibration"):
        history("PLT-1", store=store_url)


def test_edge_spc_by_lot_and_individuals(store_url: str) -> None:
    rng = np.random.default_rng(4)
    store = open_store(store_url)
    entries = [edge(i, float(30.0 + rng.normal(0, 0.8))) for i in range(150)]
    store.record_many("edge", entries)
    with pytest.warns(HonedWarning, match="trial control limits from only 3 samples"):
        res = edge_spc(store, tolerance="25:35", by="lot")
    out = res.to_dict()
    assert out["chart"] == "xbar-s" and out["n_samples"] == 3 and out["n_values"] == 150
    assert {"cp", "cpk", "pp", "ppk"} <= set(out["capability"])
    assert out["capability"]["units"]["cp"] == "1" and out["units"]["charts"] == "um"
    imr = edge_spc(store, tolerance=(25.0, None))
    assert imr.chart.chart == "imr" and imr.capability is not None and imr.capability.cp is None
    lot = edge_spc(store, lot="L1")
    assert lot.chart.subgroup_sizes.sum() == 50


def test_edge_spc_errors(store_url: str) -> None:
    with pytest.raises(InputError, match="no edge measurements with a radius_um in the store"):
        edge_spc(store_url)
    with pytest.raises(InputError, match="by='batch' is not supported; choose one of 'lot'"):
        edge_spc(store_url, by="batch")


# --- bad input -----------------------------------------------------------------------------


def test_record_errors(store_url: str) -> None:
    with pytest.raises(InputError, match="input_sha256 must be 64 hex digits"):
        record("edge", {}, store=store_url, input_sha256="xyz")
    with pytest.raises(InputError, match="a record needs its input"):
        record("edge", {}, store=store_url)
    with pytest.raises(InputError, match="unknown field\\(s\\) colour for a edge record"):
        record("edge", {}, store=store_url, input_sha256=SHA, colour="red")
    with pytest.raises(InputError, match="a calibration record needs the probe ID"):
        record("calibration", {"t": [0, 0, 0]}, store=store_url, input_sha256=SHA)
    with pytest.raises(InputError, match="kind='edges' is not supported"):
        record("edges", {}, store=store_url, input_sha256=SHA)
    with pytest.raises(InputError, match="a stored result must be a mapping or have to_dict"):
        record("edge", [1, 2], store=store_url, input_sha256=SHA)
    with pytest.raises(InputError, match="measured_at must be an ISO 8601 time"):
        record("edge", {}, store=store_url, input_sha256=SHA, measured_at="yesterday")
    with pytest.raises(InputError, match="batch_size = 200000 is above 100000"):
        open_store(store_url).record_many("edge", [], batch_size=200_000)
    with pytest.raises(InputError, match="record_many takes honed.store.Entry objects"):
        open_store(store_url).record_many("edge", [{"radius_um": 1.0}])  # type: ignore[list-item]


def test_query_errors(store_url: str, tmp_path: Path) -> None:
    with pytest.raises(InputError, match="record reference 'edge-3' must be KIND:ID"):
        show("edge-3", store=store_url)
    with pytest.raises(InputError, match="no record edge:3 in the store"):
        show("edge:3", store=store_url)
    with pytest.raises(InputError, match="cannot filter edge records by 'colour'"):
        list_records(store_url, kind="edge", colour="red")
    with pytest.raises(InputError, match="no kind of record can be filtered by colour"):
        list_records(store_url, colour="red")
    with pytest.raises(InputError, match="cannot tell the export format of radii.txt"):
        export(tmp_path / "radii.txt", store_url)
    with pytest.raises(InputError, match="limit must be an integer from 1 to 100000"):
        list_records(store_url, limit=0)
    with pytest.raises(InputError, match="result file .* does not exist"):
        import_results(tmp_path / "missing.jsonl", store_url)


def test_options_that_compare_equal_but_serialize_differently_are_distinct(
    store_url: str,
) -> None:
    store = open_store(store_url)
    keys = [
        store.record("edge", {"radius_um": 1.0}, input_sha256=SHA, options={"x": v}).keys[0]
        for v in (1, 1.0, True)
    ]
    assert len(set(keys)) == 3 and store.count("edge") == 3
