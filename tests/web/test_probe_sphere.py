"""The workbench probe page's reference-sphere option and robust losses (issue 14 through
``/api/probe/qualify``): the same workflow as ``honed probe calibrate`` on the example's sphere
files, whose two gross errors (20-40 µm, 9-18 σ of PLT_B noise) are named by data row."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

#: The calibrations warn about the planted outliers by design (checked in the text).
pytestmark = pytest.mark.filterwarnings("ignore::honed.errors.HonedWarning")
QIF_XSD = Path(__file__).parents[1] / "data" / "qif3"


@pytest.fixture(scope="module")
def sphere_ws(client: Any) -> str:
    return str(
        client.post("/api/workspaces", json={"example": "probe-simulated"}).json()["workspace"]
    )


def test_example_holds_the_sphere_files(client: Any, sphere_ws: str) -> None:
    space = client.app.state.workspaces.get(sphere_ws)
    names = {p.name for p in space.inputs.iterdir()}
    assert {"sphere.csv", "sphere_readings.csv", "measurements.csv", "artifact.csv"} <= names


@pytest.mark.slow
def test_sphere_qualify_matches_the_calibration_workflow(client: Any, sphere_ws: str) -> None:
    from honed.io.qif import read_qif, validate_qif
    from honed.workflows import probe

    body = {"workspace": sphere_ws, "measurements": "sphere_readings.csv",
            "artifact": "sphere.csv", "artifact_type": "sphere", "loss": "tukey",
            "limits": "LIMITS.toml", "meta": {"probe": "PLT-WEB-S"}, "record": True}  # fmt: skip
    got = client.post("/api/probe/qualify", json=body)
    assert got.status_code == 200, got.text
    doc = got.json()
    space = client.app.state.workspaces.get(sphere_ws)
    want = probe.calibrate(
        space.inputs / "sphere_readings.csv", artifact=space.inputs / "sphere.csv", loss="tukey"
    )
    assert doc["calibration"] == json.loads(json.dumps(want.to_dict()))
    assert doc["calibration"]["artifact"] == "sphere"
    assert doc["budget"] is None  # no GUM budget for a sphere: U = 2 u, the record says so
    assert "sphere calibration" in doc["qualification"]["uncertainty_basis"]
    flagged = [
        i for g in doc["residuals"] for i, f in zip(g["index"], g["flagged"], strict=True) if f
    ]
    assert flagged == [o["index"] for o in doc["calibration"]["outliers"]]
    assert len(flagged) == 2 and doc["outlier_limit"] > 3
    assert doc["stored"]["inserted"] == 1
    assert validate_qif(read_qif(space.results / doc["files"]["qif"]), schema_dir=QIF_XSD) == []
    t, u = np.array(doc["calibration"]["t"]), np.array(doc["calibration"]["t_stderr"])
    cal = probe.calibrate(space.inputs / "measurements.csv", artifact=space.inputs / "artifact.csv")
    assert np.all(np.abs(t - cal.calibration.t) <= 5 * np.hypot(u, cal.calibration.t_stderr))


def test_the_artifact_type_must_match_the_file(client: Any, sphere_ws: str) -> None:
    body = {"workspace": sphere_ws, "measurements": "measurements.csv",
            "artifact": "artifact.csv", "artifact_type": "sphere"}  # fmt: skip
    got = client.post("/api/probe/qualify", json=body)
    assert got.status_code == 422
    assert got.json()["detail"] == (
        "artifact file artifact.csv is a polyhedron (header facet,nx,ny,nz,d), but the "
        "artifact type is 'sphere'; choose 'polyhedron' or another file"
    )


@pytest.mark.browser
@pytest.mark.slow
@pytest.mark.xdist_group("browser")
def test_probe_page_calibrates_on_the_reference_sphere(page: Any, live: str) -> None:
    pg = page.page
    pg.goto(f"{live}/probe")
    pg.click("#load-example")
    pg.wait_for_function("() => document.getElementById('measurements').options.length > 0")
    pg.select_option("#artifact-type", "sphere")
    assert pg.input_value("#artifact") == "sphere.csv"
    assert pg.input_value("#measurements") == "sphere_readings.csv"
    pg.select_option("#loss", "tukey")
    pg.click("#calibrate")
    pg.wait_for_selector("[data-verdict]")
    assert pg.inner_text("#artifact-title") == "Reference sphere"
    pg.wait_for_selector("#outlier-plot .main-svg")
    assert pg.locator("#outliers tbody tr").count() == 2  # the example's two gross errors
    rows = pg.evaluate("() => window.honedProbe.result.calibration.outliers.map((o) => o.index)")
    shown = [int(t) for t in pg.locator("#outliers tbody tr td:first-child").all_inner_texts()]
    assert shown == rows
    pg.wait_for_timeout(300)
    page.shot("probe-sphere")
    assert page.errors == []
