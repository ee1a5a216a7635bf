"""The workbench's REST API in process: every answer is checked against the workflow (or the
science) called directly on the same files -- the JSON the command line emits."""

from __future__ import annotations

import json
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.tolerances import WEB_MODEL_RTOL

PAPER_FACTORS = {
    "v": [10, 38],
    "f": [0.04, 0.22],
    "d": [0.25, 1.0],
    "alpha": [-6, 6],
    "r": [0.4, 1.2],
}
TABLE = "subhas2000_table3.csv"
SPEC = "subhas2000_group2.toml"
QIF_XSD = Path(__file__).parents[1] / "data" / "qif3"


def _inputs(client: Any, ws: dict[str, Any]) -> Path:
    return Path(client.app.state.workspaces.get(ws["workspace"]).inputs)


def _quiet() -> Any:
    ctx = warnings.catch_warnings()
    ctx.__enter__()
    warnings.simplefilter("ignore")
    return ctx


def model_predict(model: dict[str, Any], factors: list[dict[str, Any]], x: np.ndarray) -> tuple:
    """The profiler's arithmetic (profiler.js ``predict``) in numpy: mean and CI half-width."""
    x = np.atleast_2d(x)
    if model["coding"] == "coded":
        lo = np.array([f["low"] for f in factors])
        hi = np.array([f["high"] for f in factors])
        u = (2 * x - (hi + lo)) / (hi - lo)
    else:
        u = x
    mono = np.array(model["monomials"])
    G = np.prod(u[:, None, :] ** mono[None, :, :], axis=2)
    mean = G @ np.array(model["coef"])
    if model["covariance"] is None:
        return mean, None
    C = np.array(model["covariance"])
    half = model["t_quantile"] * np.sqrt(np.einsum("ij,jk,ik->i", G, C, G))
    return mean, half


def test_health_and_examples(client: Any) -> None:
    health = client.get("/api/health").json()
    assert health["status"] == "ok" and health["token_required"] is False
    assert set(client.get("/api/examples").json()) == {
        "doe-paper",
        "probe-simulated",
        "edge-synthetic",
    }


def test_workspace_lifecycle_and_upload(client: Any, tmp_path: Path) -> None:
    ws = client.post("/api/workspaces").json()
    assert ws["files"] == []
    body = b"v,T\n1,2\n3,4\n"
    up = client.put(f"/api/workspaces/{ws['workspace']}/files/runs%20(1).csv", content=body)
    assert up.status_code == 201
    assert up.json()["added"] == [{"name": "runs_1_.csv", "size": len(body)}]
    again = client.put(f"/api/workspaces/{ws['workspace']}/files/runs_1_.csv", content=body)
    assert again.status_code == 422
    assert "already has a file named" in again.json()["detail"]
    listed = client.get(f"/api/workspaces/{ws['workspace']}").json()
    assert [f["name"] for f in listed["files"]] == ["runs_1_.csv"]
    assert client.delete(f"/api/workspaces/{ws['workspace']}").json()["removed"] is True
    gone = client.get(f"/api/workspaces/{ws['workspace']}")
    assert gone.status_code == 404 and "does not exist" in gone.json()["detail"]


def test_fit_is_the_cli_json(client: Any, paper_workspace: dict[str, Any]) -> None:
    from honed.workflows import doe

    body = {"workspace": paper_workspace["workspace"], "file": TABLE, "factors": PAPER_FACTORS,
            "response": "T", "model": "2fi", "reduce": 0.1}  # fmt: skip
    got = client.post("/api/doe/fit", json=body)
    assert got.status_code == 200, got.text
    ctx = _quiet()
    try:
        want = doe.fit(_inputs(client, paper_workspace) / TABLE, PAPER_FACTORS, "T",
                       model="2fi", reduce=0.1).payload()  # fmt: skip
    finally:
        ctx.__exit__(None, None, None)
    assert got.json() == json.loads(json.dumps(want))
    assert json.loads(got.headers["honed-warnings"])  # 3 pure-error df: the fit warns


def test_preview_gives_ranges(client: Any, paper_workspace: dict[str, Any]) -> None:
    cols = client.post("/api/doe/preview", json={"workspace": paper_workspace["workspace"],
                                                 "file": TABLE}).json()["columns"]  # fmt: skip
    v = next(c for c in cols if c["name"] == "v")
    assert (v["min"], v["max"], v["numeric"]) == (10.0, 38.0, True)  # Table 1: v in 10..38 m/min


def test_study_model_reproduces_the_fit_and_its_interval(
    client: Any, paper_workspace: dict[str, Any]
) -> None:
    from honed.doe.rsm import predict_response
    from honed.workflows import doe

    body = {"workspace": paper_workspace["workspace"], "file": TABLE, "factors": PAPER_FACTORS,
            "responses": ["T", "Ra"], "model": "2fi", "reduce": 0.1}  # fmt: skip
    study = client.post("/api/doe/study", json=body)
    assert study.status_code == 200, study.text
    doc = study.json()
    rng = np.random.default_rng(1)
    lo = np.array([f["low"] for f in doc["factors"]])
    hi = np.array([f["high"] for f in doc["factors"]])
    x = lo + (hi - lo) * rng.random((7, 5))
    ctx = _quiet()
    try:
        for row in doc["responses"]:
            fit = doe.fit(_inputs(client, paper_workspace) / TABLE, PAPER_FACTORS, row["name"],
                          model="2fi", reduce=0.1, hierarchy=True).fit  # fmt: skip
            assert (
                row["fit"]["terms"]
                == json.loads(json.dumps(doe.DoeFit(fit=fit).to_dict()))["terms"]
            )
            mean, half = model_predict(row["model"], doc["factors"], x)
            want = predict_response(fit, x, interval="confidence", level=0.95)
            np.testing.assert_allclose(mean, want.mean, rtol=WEB_MODEL_RTOL)
            np.testing.assert_allclose(mean - half, want.lower, rtol=WEB_MODEL_RTOL)
            np.testing.assert_allclose(mean + half, want.upper, rtol=WEB_MODEL_RTOL)
            assert row["diagnostics"]["n_runs"] == 20
    finally:
        ctx.__exit__(None, None, None)


def test_spec_model_is_the_spec_equations(client: Any, paper_workspace: dict[str, Any]) -> None:
    from honed.io.doe import load_optimization_spec
    from honed.workflows.doe import build_problem

    doc = client.post("/api/doe/spec", json={"workspace": paper_workspace["workspace"],
                                             "file": SPEC}).json()  # fmt: skip
    problem = build_problem(load_optimization_spec(_inputs(client, paper_workspace) / SPEC))
    x = np.array([[24.0, 0.13, 0.6, 0.0, 0.8], [10.0, 0.04, 0.55, 6.0, 1.2]])
    for row in doc["responses"]:
        mean, half = model_predict(row["model"], doc["factors"], x)
        assert half is None  # an equation carries no interval
        np.testing.assert_allclose(mean, problem.responses[row["name"]](x), rtol=WEB_MODEL_RTOL)
    goals = {r["name"]: r["goal"] for r in doc["responses"]}
    assert goals["DIMI"] == {"goal": "target", "low": 10.0, "high": 20.0, "target": 15.0,
                             "shape": 1.0, "shape_high": 1.0, "weight": 1.0}  # fmt: skip
    assert goals["sigma_c"] is None


def _settings(study: dict[str, Any], workspace: str) -> dict[str, Any]:
    return {
        "workspace": workspace,
        "factors": [{k: f[k] for k in ("name", "low", "high", "step")} for f in study["factors"]],
        "responses": [
            {"name": r["name"], "source": r["source"],
             "equation": r["text"] if r["source"] == "equation" else None,
             "data": study.get("data") if r["source"] == "fit" else None,
             "terms": r.get("terms", []), "goal": r["goal"]}
            for r in study["responses"]
        ],
    }  # fmt: skip


def test_optimize_is_the_cli_optimum(client: Any, paper_workspace: dict[str, Any]) -> None:
    from honed.io.doe import paper_spec_path
    from honed.workflows import doe

    wid = paper_workspace["workspace"]
    study = client.post("/api/doe/spec", json={"workspace": wid, "file": SPEC}).json()
    got = client.post("/api/doe/optimize", json=_settings(study, wid))
    assert got.status_code == 200, got.text
    ctx = _quiet()
    try:
        want = doe.optimize(paper_spec_path("II")).payload()
    finally:
        ctx.__exit__(None, None, None)
    assert got.json()["factors"] == want["factors"]
    assert got.json()["overall"] == pytest.approx(want["overall"], rel=1e-12)
    assert len(got.json()["alternatives"]) == len(want["alternatives"])


def test_optimize_of_fitted_responses_and_edited_goals(
    client: Any, paper_workspace: dict[str, Any]
) -> None:
    """Goals edited on the page reach the optimizer: the optimum of a fitted T with the goal
    'maximize 5..20' equals honed doe optimize of the same spec text."""
    from honed.workflows import doe

    wid = paper_workspace["workspace"]
    body = {"workspace": wid, "file": TABLE, "factors": PAPER_FACTORS, "responses": ["T", "Ra"],
            "model": "2fi", "reduce": 0.1}  # fmt: skip
    study = client.post("/api/doe/study", json=body).json()
    settings = _settings(study, wid)
    settings["responses"][0]["goal"] = {"goal": "maximize", "low": 5.0, "high": 20.0}
    settings["responses"][1]["goal"] = {"goal": "minimize", "low": 0.2, "high": 0.8, "weight": 2.0}
    got = client.post("/api/doe/optimize", json=settings)
    assert got.status_code == 200, got.text
    text = client.post("/api/doe/spec.toml", json=settings)
    assert text.headers["content-type"].startswith("application/toml")
    spec = _inputs(client, paper_workspace) / "from-page.toml"
    spec.write_text(text.text, encoding="utf-8")
    try:
        ctx = _quiet()
        want = doe.optimize(spec).payload()
        ctx.__exit__(None, None, None)
    finally:
        spec.unlink()
    assert got.json()["overall"] == pytest.approx(want["overall"], rel=1e-12)
    assert "weight = 2.0" in text.text and 'model = ["' in text.text


def test_region_and_new_goals_reach_the_optimizer(
    client: Any, paper_workspace: dict[str, Any]
) -> None:
    """A sphere, a linear constraint, a box and a piecewise goal set on the page go through
    the spec text to the optimizer: the page's optimum is honed doe optimize of the spec it
    downloads, the sphere stays within its radius 2 and the constraint holds."""
    import math

    from honed.workflows import doe
    from tests.tolerances import DOE_SPEC_REGION_ATOL

    wid = paper_workspace["workspace"]
    study = client.post("/api/doe/spec", json={"workspace": wid, "file": SPEC}).json()
    settings = _settings(study, wid)
    for f in settings["factors"]:
        f["step"] = None  # the continuous optimum
    goals = {r["name"]: r for r in settings["responses"]}
    goals["T"]["goal"] = {"goal": "box", "low": 8.0, "high": 30.0}
    goals["Ra"]["goal"] = {"goal": "piecewise", "points": [[0.2, 1.0], [0.5, 0.6], [0.8, 0.0]]}
    settings["region"] = {"sphere": 2.0, "constraints": ["v + 100*f <= 40"], "box": True}
    got = client.post("/api/doe/optimize", json=settings)
    assert got.status_code == 200, got.text
    doc = got.json()
    assert doc["region"] == {"box": True, "sphere": 2.0, "constraints": ["v + 100*f <= 40"]}
    x = doc["factors"]
    coded = [
        (2 * x[f["name"]] - f["high"] - f["low"]) / (f["high"] - f["low"]) for f in study["factors"]
    ]
    assert math.sqrt(sum(c * c for c in coded)) <= 2.0 + DOE_SPEC_REGION_ATOL
    assert x["v"] + 100 * x["f"] <= 40 + DOE_SPEC_REGION_ATOL
    assert doc["desirability"]["T"] == 1.0  # inside the box
    text = client.post("/api/doe/spec.toml", json=settings).text
    assert '[region]\nsphere = 2.0\nconstraints = ["v + 100*f <= 40"]' in text
    assert "points = [[0.2, 1.0], [0.5, 0.6], [0.8, 0.0]]" in text
    assert "n_screen" not in text and "n_starts" not in text  # the optimizer's own defaults
    spec = _inputs(client, paper_workspace) / "region-page.toml"
    spec.write_text(text, encoding="utf-8")
    try:
        ctx = _quiet()
        want = doe.optimize(spec).payload()
        ctx.__exit__(None, None, None)
        back = client.post("/api/doe/spec", json={"workspace": wid, "file": spec.name}).json()
    finally:
        spec.unlink()
    assert doc["overall"] == pytest.approx(want["overall"], rel=1e-12)
    assert back["region"] == doc["region"]  # a spec's region shows on the page
    ra = next(r for r in back["responses"] if r["name"] == "Ra")
    assert ra["goal"]["points"] == [[0.2, 1.0], [0.5, 0.6], [0.8, 0.0]]


def test_bad_region_is_one_message(client: Any, paper_workspace: dict[str, Any]) -> None:
    wid = paper_workspace["workspace"]
    study = client.post("/api/doe/spec", json={"workspace": wid, "file": SPEC}).json()
    settings = _settings(study, wid)
    settings["region"] = {"constraints": ["v * f <= 4"]}
    got = client.post("/api/doe/optimize", json=settings)
    assert got.status_code == 422
    assert "[region]" in got.json()["detail"] and "is not linear" in got.json()["detail"]


def test_bad_goal_is_one_message(client: Any, paper_workspace: dict[str, Any]) -> None:
    wid = paper_workspace["workspace"]
    study = client.post("/api/doe/spec", json={"workspace": wid, "file": SPEC}).json()
    settings = _settings(study, wid)
    settings["responses"][0]["goal"] = {"goal": "maximize", "low": 20.0, "high": 5.0}
    got = client.post("/api/doe/optimize", json=settings)
    assert got.status_code == 422
    assert got.headers["content-type"] == "application/problem+json"
    assert "[responses.T]" in got.json()["detail"] and "low < high" in got.json()["detail"]


def test_report_is_self_contained_html(client: Any, paper_workspace: dict[str, Any]) -> None:
    wid = paper_workspace["workspace"]
    study = client.post("/api/doe/spec", json={"workspace": wid, "file": SPEC}).json()
    html = client.post("/api/doe/report", json=_settings(study, wid))
    assert html.status_code == 200
    assert "Desirability optimum" in html.text and "<script" not in html.text.lower()


def test_spec_data_must_be_a_workspace_file(client: Any, tmp_path: Path) -> None:
    ws = client.post("/api/workspaces").json()["workspace"]
    spec = b'[factors.v]\nlow = 1.0\nhigh = 2.0\n[responses.y]\ndata = "/etc/passwd"\ngoal = "maximize"\nlow = 0.0\nhigh = 1.0\n'
    client.put(f"/api/workspaces/{ws}/files/s.toml", content=spec)
    got = client.post("/api/doe/spec", json={"workspace": ws, "file": "s.toml"})
    assert got.status_code == 422
    assert "data must name a file uploaded to this workspace" in got.json()["detail"]


# ------------------------------------------------------------------------------------- probe


@pytest.fixture(scope="module")
def probe_ws(client: Any) -> str:
    return str(
        client.post("/api/workspaces", json={"example": "probe-simulated"}).json()["workspace"]
    )


def test_qualify_matches_the_calibration_workflow(
    client: Any, probe_ws: str, store_url: str
) -> None:
    from honed.io.qif import read_qif, validate_qif
    from honed.workflows import probe

    body = {"workspace": probe_ws, "measurements": "measurements.csv", "artifact": "artifact.csv",
            "limits": "LIMITS.toml", "meta": {"probe": "PLT-WEB-1"}, "record": True}  # fmt: skip
    got = client.post("/api/probe/qualify", json=body)
    assert got.status_code == 200, got.text
    doc = got.json()
    space = client.app.state.workspaces.get(probe_ws)
    want = probe.calibrate(
        space.inputs / "measurements.csv", artifact=space.inputs / "artifact.csv"
    )
    assert doc["calibration"] == json.loads(json.dumps(want.to_dict()))
    assert doc["qualification"]["verdict"] == "pass"  # PLT_B noise: rms ~1.8 um < 5 um limit
    assert doc["solvability"]["rank"] == 6
    assert doc["stored"]["inserted"] == 1
    assert sum(len(f["residual_um"]) for f in doc["residuals"]) == doc["calibration"]["n_points"]
    qif = client.get(f"/api/workspaces/{probe_ws}/results/{doc['files']['qif']}")
    assert qif.status_code == 200 and "attachment" in qif.headers["content-disposition"]
    path = space.results / doc["files"]["qif"]
    assert validate_qif(read_qif(path), schema_dir=QIF_XSD) == []  # QIF 3.0 schema (vendored)
    sheet = client.get(f"/api/workspaces/{probe_ws}/results/{doc['files']['sheet']}")
    assert "PLT-WEB-1" in sheet.text
    assert all("/" not in str(i.get("path", "")) for i in doc["qualification"]["inputs"])
    # the command line's record of the same calibration: stored already (one key), with the
    # page's verdict and expanded uncertainty in its columns
    from honed.store.queries import list_records, show_record
    from honed.workflows.store import record_outcome

    cli = probe.calibrate(
        space.inputs / "measurements.csv",
        artifact=space.inputs / "artifact.csv",
        limits=space.inputs / "LIMITS.toml",
    )
    inputs = [space.inputs / "measurements.csv", space.inputs / "artifact.csv"]
    again = record_outcome(cli, store=store_url, inputs=inputs, meta={"probe": "PLT-WEB-1"})
    assert again.inserted == 0
    (ref,) = [r["ref"] for r in list_records(store_url, kind="calibration", probe="PLT-WEB-1")]
    row = show_record(ref, store_url)
    assert row["verdict"] == "pass" and row["expanded_uncertainty"] > 0, row


def test_history_from_the_store(client: Any, store_url: str) -> None:
    from honed.store import history

    for seed in (11, 12, 13):
        ws = client.post("/api/workspaces").json()["workspace"]
        from honed.workflows.workbench import example_files

        example_files("probe-simulated", client.app.state.workspaces.get(ws).inputs, rng=seed)
        body = {"workspace": ws, "measurements": "measurements.csv", "artifact": "artifact.csv",
                "meta": {"probe": "PLT-WEB-H"}, "record": True}  # fmt: skip
        assert client.post("/api/probe/qualify", json=body).status_code == 200
    got = client.get("/api/probe/history", params={"probe": "PLT-WEB-H"})
    assert got.status_code == 200, got.text
    ctx = _quiet()
    try:
        want = history("PLT-WEB-H", store=store_url).to_dict()
    finally:
        ctx.__exit__(None, None, None)
    assert got.json() == json.loads(json.dumps(want))
    missing = client.get("/api/probe/history", params={"probe": "nope"})
    assert missing.status_code == 422 and "nope" in missing.json()["detail"]


def test_record_needs_a_probe_id(client: Any, probe_ws: str) -> None:
    body = {"workspace": probe_ws, "measurements": "measurements.csv", "artifact": "artifact.csv",
            "record": True}  # fmt: skip
    got = client.post("/api/probe/qualify", json=body)
    assert got.status_code == 422 and "probe ID" in got.json()["detail"]


# -------------------------------------------------------------------------------------- edge


def _wait(client: Any, job: str, timeout: float = 60.0) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    while True:
        state = client.get(f"/api/edge/jobs/{job}").json()
        if state["status"] not in ("queued", "running") or time.monotonic() > deadline:
            return dict(state)
        time.sleep(0.05)


def test_edge_job_records_are_the_cli_records(client: Any, store_url: str) -> None:
    from honed.store import edge_spc
    from honed.workflows import edge

    ws = client.post("/api/workspaces", json={"example": "edge-synthetic", "scans": 8}).json()
    start = client.post("/api/edge/jobs", json={"workspace": ws["workspace"], "record": True,
                                                "lot": "WEB-L1"})  # fmt: skip
    assert start.status_code == 202
    state = _wait(client, start.json()["job"])
    assert state["status"] == "finished" and state["measured"] == 8, state["message"]
    assert "/" not in state["message"]  # no server path
    space = client.app.state.workspaces.get(ws["workspace"])
    want = edge.radius(sorted(space.inputs.glob("*.csv"))).payload()
    got = sorted(state["records"], key=lambda r: r["file"])
    for mine, theirs in zip(got, want, strict=True):
        assert mine["file"] == Path(theirs["file"]).name and mine["path"] == mine["file"]
        assert mine["radius_um"] == theirs["radius_um"] and mine["sha256"] == theirs["sha256"]
    # a reload asks for the job again: the same records, from any offset
    again = client.get(f"/api/edge/jobs/{state['job']}", params={"offset": 5}).json()
    assert again["records"] == state["records"][5:]
    assert state["stored"]["inserted"] == 8
    overlay = client.get(f"/api/edge/jobs/{state['job']}/overlay", params={"file": got[0]["file"]})
    assert overlay.status_code == 200
    assert overlay.json()["record"]["radius_um"] == pytest.approx(got[0]["radius_um"], rel=1e-12)
    spc = client.get("/api/edge/spc", params={"tolerance": "25:35", "lot": "WEB-L1"})
    assert spc.status_code == 200, spc.text
    ctx = _quiet()
    try:
        direct = edge_spc(store_url, tolerance="25:35", lot="WEB-L1").to_dict()
    finally:
        ctx.__exit__(None, None, None)
    assert spc.json()["capability"]["cpk"] == pytest.approx(direct["capability"]["cpk"], rel=1e-12)
    # the same keys as `honed edge radius --store`: the command line finds every file stored
    again_cli = edge.radius(sorted(space.inputs.glob("*.csv")), store=store_url)
    assert again_cli.stored == 0


def test_cancelled_job_keeps_what_it_finished(client: Any) -> None:
    ws = client.post("/api/workspaces", json={"example": "edge-synthetic", "scans": 400}).json()
    job = client.post("/api/edge/jobs", json={"workspace": ws["workspace"]}).json()["job"]
    client.post(f"/api/edge/jobs/{job}/cancel")
    state = _wait(client, job)
    assert state["status"] in ("cancelled", "finished")
    if state["status"] == "cancelled":
        assert "kept" in state["message"] and state["measured"] < 400
    space = client.app.state.workspaces.get(ws["workspace"])
    stream = space.results / f"edge-job-{job}.jsonl"
    lines = [json.loads(x) for x in stream.read_text().splitlines() if x.strip()]
    assert len(lines) == state["measured"] + state["failed"]


def test_unknown_job_and_file(client: Any) -> None:
    got = client.get("/api/edge/jobs/0123456789abcdef")
    assert got.status_code == 404 and "does not exist" in got.json()["detail"]
    ws = client.post("/api/workspaces").json()["workspace"]
    got = client.post("/api/edge/jobs", json={"workspace": ws, "files": ["nothing.csv"]})
    assert got.status_code == 404 and "has no uploaded file" in got.json()["detail"]
    empty = client.post("/api/edge/jobs", json={"workspace": ws})
    assert empty.status_code == 422 and "upload profile scans first" in empty.json()["detail"]


@pytest.mark.slow
def test_edge_job_on_a_dask_cluster(store_url: str) -> None:
    """``honed serve --scheduler local:1``: the job runs on Dask and gives the in-process
    records (the edge pipeline's records are scheduler-independent)."""
    pytest.importorskip("distributed")
    from fastapi.testclient import TestClient

    from honed.web.app import create_app
    from honed.web.config import make_config
    from tests.web.conftest import BASE

    app = create_app(make_config(store=store_url, scheduler="local:1"))
    with TestClient(app, base_url=BASE) as c:
        ws = c.post("/api/workspaces", json={"example": "edge-synthetic", "scans": 6}).json()
        job = c.post("/api/edge/jobs", json={"workspace": ws["workspace"]}).json()["job"]
        state = _wait(c, job, timeout=120)
        assert state["status"] == "finished", state["message"]
        inputs = app.state.workspaces.get(ws["workspace"]).inputs
        from honed.workflows import edge

        want = {
            Path(r["file"]).name: r["radius_um"]
            for r in edge.radius(sorted(inputs.glob("*.csv"))).payload()
        }
        assert {r["file"]: r["radius_um"] for r in state["records"]} == want
