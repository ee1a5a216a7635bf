"""QIF 3.0 export (honed.io.qif), validated against the official QIF 3.0 XSD set vendored in
tests/data/qif3 (provenance and licences in its README)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from honed.errors import InputError
from honed.io.qif import (
    QIF_NAMESPACE,
    build_qif,
    load_qif_schema,
    read_qif,
    validate_qif,
    write_qif,
)

SCHEMA_DIR = Path(__file__).resolve().parents[1] / "data" / "qif3"
NS = {"q": QIF_NAMESPACE}
EDGES = [
    {"file": "insert1_edge1.csv", "radius_um": 31.2, "radius_stderr_um": 0.41, "wedge_angle_deg": 90.1,
     "delta_r_um": 1.2, "s_gamma_um": 30.0, "s_alpha_um": 28.0, "k_factor": 1.07, "fit_rms_um": 0.2,
     "n_points": 1001, "converged": True},
    {"file": "insert1_edge2.csv", "radius_um": 36.4, "radius_stderr_um": 0.5, "converged": True},
    {"file": "bad.csv", "radius_um": None, "converged": False},
]  # fmt: skip


@pytest.fixture(scope="module")
def schema():
    return load_qif_schema(SCHEMA_DIR)


@pytest.fixture(scope="module")
def probe():
    from honed.probe.metrology import budget_calibration
    from honed.probe.qualify import Limits, qualify_calibration
    from honed.probe.simulate import simulate_experiment

    exp = simulate_experiment(probe="plt-b", seed=0)
    b = budget_calibration(exp.measurements_calibration, exp.localization_calibration.artifact)
    rec = qualify_calibration(exp.calibration, budget=b, limits=Limits(max_residual_rms_um=3.0),
                              meta={"probe": "PLT_B", "cmm": "RS-30", "artifact": "AL-60 s/n 12",
                                    "operator": "K. Smith"}, created="2026-03-01T14:05:00+01:00")  # fmt: skip
    return exp, b, rec


def test_official_sample_validates(schema):
    # an official QIF 3.0 sample from DMSC: proves the vendored set is complete and compiled
    assert (
        validate_qif(SCHEMA_DIR / "samples" / "MeasurementResourcesBrep.qif", schema=schema) == []
    )


@pytest.mark.slow
def test_probe_and_edges_document_validates(schema, probe, tmp_path):
    exp, b, rec = probe
    tree = build_qif(calibration=exp.calibration, budget=b, record=rec, edge_records=EDGES,
                     temperatures_c=[20.1, 20.4], tolerance_um=(25.0, 35.0), nominal_um=30.0)  # fmt: skip
    path = write_qif(tmp_path / "cal.qif", tree)
    assert validate_qif(path, schema=schema) == []
    doc = read_qif(path).getroot()
    sensor = doc.find(".//q:ToolWithLaserTriangulationSensor/q:LaserTriangulationSensor", NS)
    assert sensor is not None and sensor.find("q:Name", NS).text == "PLT_B"
    calib = doc.find(".//q:CartesianCMM/q:Calibrations/q:Calibration", NS)
    assert calib.find("q:CalibrationMaster/q:SerialNumber", NS).text == "AL-60 s/n 12"
    assert calib.find("q:CalibrationDate", NS).text == "2026-03-01T14:05:00+01:00"
    assert calib.find("q:ExpirationDate", NS).text == "2027-03-01T14:05:00+01:00"
    assert len(calib.findall("q:Temperatures/q:Temperature", NS)) == 2
    tr = doc.find("q:Transforms/q:Transform", NS)
    origin = [float(v) for v in tr.find("q:Origin", NS).text.split()]
    assert origin == pytest.approx(list(exp.calibration.t), abs=1e-12)
    attrs = {a.get("name"): a.get("value") for a in tr.find("q:Attributes", NS)}
    u_t = [float(v) for v in attrs["U_t_mm"].split()]
    assert u_t == pytest.approx(list(b.expanded_t), rel=1e-12)
    status = [m.find("q:Status/q:CharacteristicStatusEnum", NS).text
              for m in doc.iterfind(".//q:RadiusCharacteristicMeasurement", NS)]  # fmt: skip
    assert status == ["PASS", "FAIL", "INDETERMINATE"]
    value = doc.find(".//q:RadiusCharacteristicMeasurement/q:Value", NS)
    assert (
        float(value.text) == pytest.approx(0.0312) and value.get("combinedUncertainty") == "0.00041"
    )
    assert doc.find(".//q:InspectionStatus/q:InspectionStatusEnum", NS).text == "FAIL"
    assert int(doc.get("idMax")) == max(int(e.get("id")) for e in doc.iter() if e.get("id"))


def test_published_schema_defect_is_the_only_difference(probe):
    # QIF 3.0 as published: SensorIdKey selects every child of a tool, so a tool's required
    # Name violates it; that must be the only error of our document (docs/metrology.md).
    exp, b, rec = probe
    published = load_qif_schema(SCHEMA_DIR, correct_sensor_key=False)
    errors = validate_qif(
        build_qif(calibration=exp.calibration, budget=b, record=rec), schema=published
    )
    assert errors and all("SensorIdKey" in e for e in errors)


def test_edges_only_and_no_tolerance(schema):
    tree = build_qif(edge_records=EDGES[:2], created="2026-03-01T12:00:00+00:00")
    assert validate_qif(tree, schema=schema) == []
    statuses = {e.text for e in tree.getroot().iter(f"{{{QIF_NAMESPACE}}}CharacteristicStatusEnum")}
    assert statuses == {"NOT_ANALYZED"}


def test_an_invalid_document_is_reported(schema):
    tree = build_qif(edge_records=EDGES[:1])
    qpid = tree.getroot().find("q:QPId", NS)
    qpid.text = "not-a-uuid"
    errors = validate_qif(tree, schema=schema)
    assert errors and "QPId" in errors[0]


def test_build_errors():
    with pytest.raises(InputError, match="nothing to write to QIF"):
        build_qif()
    with pytest.raises(InputError, match="edge record 1 has no 'radius_um'"):
        build_qif(edge_records=[{"file": "x"}])
    with pytest.raises(InputError, match="tolerance_um must have lower < upper"):
        build_qif(edge_records=EDGES[:1], tolerance_um=(35.0, 25.0))
    with pytest.raises(InputError, match="is not an ISO 8601 date and time"):
        build_qif(edge_records=EDGES[:1], created="noon")


def test_reading_never_expands_entities(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOP SECRET", encoding="utf-8")
    xxe = tmp_path / "xxe.qif"
    xxe.write_text(
        f'<?xml version="1.0"?><!DOCTYPE q [<!ENTITY s SYSTEM "{secret.as_uri()}">'
        '<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">]>'
        f'<QIFDocument xmlns="{QIF_NAMESPACE}">&s;&b;</QIFDocument>',
        encoding="utf-8",
    )
    root = read_qif(xxe).getroot()
    text = "".join(root.itertext())
    assert "TOP SECRET" not in text and "aaaa" not in text
    bad = tmp_path / "bad.qif"
    bad.write_text("<QIFDocument>", encoding="utf-8")
    with pytest.raises(InputError, match="not well-formed XML"):
        read_qif(bad)
    # issue 10 item 1: only regular files are read (a named pipe would block the read forever)
    fifo = tmp_path / "pipe.qif"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match=r"QIF path .* is a named pipe \(FIFO\), not a regular"):
        read_qif(fifo)


def test_schema_location_errors(tmp_path, monkeypatch):
    monkeypatch.delenv("HONED_QIF_XSD", raising=False)
    with pytest.raises(InputError, match="no QIF schema: give schema_dir or set HONED_QIF_XSD"):
        load_qif_schema()
    with pytest.raises(InputError, match="holds no QIFApplications/QIFDocument.xsd"):
        load_qif_schema(tmp_path)
