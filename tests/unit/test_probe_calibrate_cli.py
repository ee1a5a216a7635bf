"""``honed probe calibrate`` on a reference sphere, with unknown planes and robust losses, with
limits / QIF / qualification sheet (issues 13 and 14): files made by the simulator with planted
outliers, so the truth (t, a and the rows of the gross errors) is known.

Truths checked: the JSON ``outliers`` lists exactly the planted data rows (gross errors of
20-40 σ, which the robust test finds with certainty, docs/probe.md outlier table: detection
1.000 at 10-30 σ); t and a agree with the simulated truth within 5 standard uncertainties; the
same data given as pandas DataFrames give the same calibration as the files.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from honed.errors import InputError

#: The calibrations warn about the planted outliers by design (checked in the text).
pytestmark = pytest.mark.filterwarnings("ignore::honed.errors.HonedWarning")
Run = Callable[[Sequence[str]], tuple[int, str, str]]

T = np.array([30.0, -20.0, -95.0])
A = np.array([0.0, 0.0, -1.0])
NOISE = 0.00218  # PLT_B reading noise [mm] (Table 1 SDR)
GAUGE_MM = 10.0
#: Planted gross errors [mm]: 20-40 times the reading noise.
GROSS = (20 * NOISE, 40 * NOISE)


def _rows(where: np.ndarray) -> list[int]:
    return [int(i) + 1 for i in where]  # 0-based position -> 1-based data row


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    """Sphere and unknown-plane experiments with planted outliers, written as the CLI reads them."""
    from honed.io.probe import write_artifact, write_measurements, write_sphere_artifact
    from honed.probe.model import make_artifact, make_measurements
    from honed.probe.simulate import (
        _patch_points,
        make_polyhedron,
        plant_outliers,
        simulate_sphere_measurements,
    )
    from honed.probe.sphere import make_sphere_artifact, sphere_directions

    folder = tmp_path_factory.mktemp("calibrate")
    sphere = make_sphere_artifact(
        [200.0, 100.0, -300.0], 12.5, center_stderr=0.0005, radius_stderr=0.0002
    )
    clean = simulate_sphere_measurements(
        sphere, t=T, a=A, directions=sphere_directions(A, theta_max_deg=40.0),
        gamma=[-2.0, 0.0, 2.0], noise_gamma=NOISE, rng=1,
    )  # fmt: skip
    dirty, s_where = plant_outliers(clean, fraction=0.05, size=GROSS, rng=2)
    write_sphere_artifact(folder / "sphere.csv", sphere)
    q = dirty.quill
    sphere_frame = pd.DataFrame({"qx": q[:, 0], "qy": q[:, 1], "qz": q[:, 2], "gamma": dirty.gamma})
    sphere_frame.insert(0, "facet", 7)  # ignored for a sphere
    sphere_frame.to_csv(folder / "sphere_readings.csv", index=False, float_format="%.12g")

    # Four facets with unknown planes; facet 1 touch-probed (known); facet 5 the top of a
    # 10 mm gauge block wrung to facet 1.
    body = make_polyhedron(apex=(250.0, 180.0, -320.0), n_facets=4, facet_angle_deg=55.0)
    art = body.artifact
    rng = np.random.default_rng(0)
    X = _patch_points(body, 12, 6.0)
    top = X[0] + GAUGE_MM * art.normal[0] + 3.0 * body.along[0]
    targets = np.vstack([X.reshape(-1, 3), top])
    facet = np.concatenate([np.repeat(art.facet, 12), np.full(12, 5)])
    gamma = np.concatenate([rng.permutation(np.linspace(-2, 2, 12)) for _ in range(5)])
    exact = make_measurements(facet, targets - T - gamma[:, None] * A, gamma)
    noisy = make_measurements(facet, exact.quill, gamma + NOISE * rng.standard_normal(gamma.size))
    planes, p_where = plant_outliers(noisy, fraction=0.05, size=GROSS, rng=4)
    write_measurements(folder / "planes_readings.csv", planes)
    write_artifact(folder / "known.csv", make_artifact([1], art.normal[:1], art.offset[:1]))
    (folder / "gauge.csv").write_text(f"top,base,length\n5,1,{GAUGE_MM}\n", encoding="utf-8")
    four = planes.facet != 5
    poly = make_measurements(planes.facet[four], planes.quill[four], planes.gamma[four])
    write_measurements(folder / "poly_readings.csv", poly)
    write_artifact(folder / "poly.csv", art)
    (folder / "LIMITS.toml").write_text(
        "max_residual_rms_um = 50.0\nmax_approach_angle_deg = 40.0\n", encoding="utf-8"
    )
    (folder / "STRICT.toml").write_text("max_residual_rms_um = 0.001\n", encoding="utf-8")
    p_rows = _rows(p_where)
    return {
        "dir": folder,
        "sphere_rows": _rows(s_where),
        "planes_rows": p_rows,
        "poly_rows": [r for r in p_rows if r <= int(np.sum(four))],
        "sphere_frame": sphere_frame,
        "sphere": sphere,
    }


def _path(files: dict[str, object], name: str) -> str:
    return str(Path(str(files["dir"])) / name)


def _calibrate(run: Run, *args: str) -> tuple[dict, str]:  # type: ignore[type-arg]
    code, out, err = run(["probe", "calibrate", *args, "--json"])
    assert code == 0, err
    return json.loads(out), err


def _near_truth(data: dict) -> None:  # type: ignore[type-arg]
    for key, truth in (("t", T), ("a", A)):
        err = np.asarray(data[f"{key}_stderr"], dtype=float)
        ok = np.isfinite(err)
        dev = np.abs(np.asarray(data[key]) - truth)[ok]
        assert np.all(dev <= 5 * err[ok] + 1e-12), (key, dev, err)


@pytest.mark.slow
def test_sphere_tukey_names_exactly_the_planted_rows(run: Run, files) -> None:  # type: ignore[no-untyped-def]
    data, err = _calibrate(
        run, _path(files, "sphere_readings.csv"), "--artifact", _path(files, "sphere.csv"),
        "--loss", "tukey",
    )  # fmt: skip
    assert data["artifact"] == "sphere" and data["loss"] == "tukey"
    for key in "t a t_stderr a_stderr scale scale_stderr covariance rank n_points units".split():
        assert key in data
    assert [o["index"] for o in data["outliers"]] == files["sphere_rows"]
    assert {"index", "residual", "studentized", "leverage", "weight"} <= set(data["outliers"][0])
    _near_truth(data)
    rows = ", ".join(map(str, files["sphere_rows"]))
    assert f"data row(s) {rows}" in err


@pytest.mark.slow
def test_sphere_least_squares_by_default(run: Run, files) -> None:  # type: ignore[no-untyped-def]
    data, _ = _calibrate(
        run, _path(files, "sphere_readings.csv"), "--artifact", _path(files, "sphere.csv")
    )
    assert data["loss"] == "linear" and data["covariance_type"] == "least squares"
    assert data["n_points"] == len(files["sphere_frame"])  # type: ignore[arg-type]


def test_polyhedron_huber_names_the_planted_rows(run: Run, files) -> None:  # type: ignore[no-untyped-def]
    data, err = _calibrate(
        run, _path(files, "poly_readings.csv"), "--artifact", _path(files, "poly.csv"),
        "--loss", "huber",
    )  # fmt: skip
    assert data["artifact"] == "polyhedron" and data["covariance_type"] == "sandwich"
    assert [o["index"] for o in data["outliers"]] == files["poly_rows"]
    assert all(o["facet"] in (1, 2, 3, 4) for o in data["outliers"])
    _near_truth(data)
    assert "warning: loss='huber' down-weighted" in err


@pytest.mark.slow
@pytest.mark.parametrize(
    "references",
    [["known.csv"], ["known.csv", "gauge:5,1,10"], ["known.csv", "gauge.csv"]],
    ids=["known-facet", "known+inline-gauge", "known+gauge-file"],
)
def test_unknown_planes_with_references(run: Run, files, references, tmp_path) -> None:  # type: ignore[no-untyped-def]
    args = [_path(files, "planes_readings.csv"), "--planes", "unknown", "--loss", "tukey"]
    for ref in references:
        args += ["--reference", ref if ref.startswith("gauge:") else _path(files, ref)]
    report = tmp_path / "planes.html"
    data, err = _calibrate(run, *args, "--t-nominal", "30,-20,-95", "--report", str(report))
    assert data["artifact"] == "unknown-planes"
    assert [o["index"] for o in data["outliers"]] == files["planes_rows"]
    roles = {p["facet"]: p["role"] for p in data["planes"]}
    assert roles[1] == "known"
    if len(references) == 2:
        assert roles[5] == "tied to known facet 1"
        top = next(p for p in data["planes"] if p["facet"] == 5)
        base = next(p for p in data["planes"] if p["facet"] == 1)
        assert abs(top["offset"] - base["offset"] - GAUGE_MM) < 1e-9
    else:
        assert roles[5] == "unknown"
    assert data["gauge_freedoms"] and data["units"]["t"] == "mm"
    _near_truth(data)
    html = report.read_text(encoding="utf-8")
    for text in ("studentized residual [1]", "data row", "u(d) [µm]", "Gauge: ", "outlier limit"):
        assert text in html


@pytest.mark.slow
def test_report_of_a_sphere_calibration(run: Run, files, tmp_path) -> None:  # type: ignore[no-untyped-def]
    report = tmp_path / "sphere.html"
    code, out, err = run(
        ["probe", "calibrate", _path(files, "sphere_readings.csv"), "--artifact",
         _path(files, "sphere.csv"), "--loss", "huber", "--report", str(report)]
    )  # fmt: skip
    assert code == 0, err
    html = report.read_text(encoding="utf-8")
    for text in ("centre c [mm]", "u(R) [µm]", "radius R [mm] (certified)", "flagged outlier",
                 "Readings flagged by the outlier test", "robust scale σ̂ [µm]"):  # fmt: skip
        assert text in html, text
    assert html.count("<svg") >= 2
    assert "report written to" in out


@pytest.mark.slow
def test_limits_qif_and_sheet_on_a_polyhedron(run: Run, files, tmp_path) -> None:  # type: ignore[no-untyped-def]
    from honed.io.qif import read_qif

    qif, sheet, report = tmp_path / "cal.qif", tmp_path / "sheet.html", tmp_path / "r.html"
    code, out, err = run(
        ["probe", "calibrate", _path(files, "poly_readings.csv"), "--artifact",
         _path(files, "poly.csv"), "--limits", _path(files, "STRICT.toml"), "--qif", str(qif),
         "--sheet", str(sheet), "--meta", "probe=PLT-7", "--report", str(report), "--json"]
    )  # fmt: skip
    assert code == 0, err
    data = json.loads(out)
    record = data["qualification"]
    assert record["verdict"] == "fail"  # 0.001 µm residual rms cannot be met
    assert record["identifiers"]["probe"] == "PLT-7"
    assert record["uncertainty_basis"].startswith("GUM budget")
    assert {f["role"] for f in record["inputs"]} == {"measurements", "artifact"}
    assert data["files"] == {"qif": str(qif), "sheet": str(sheet)}
    assert read_qif(qif).getroot().tag.endswith("QIFDocument")
    assert "PLT probe qualification" in sheet.read_text(encoding="utf-8")
    html = report.read_text(encoding="utf-8")
    assert "fail: limits not met: residual rms" in html  # the verdict in the report header
    assert "Uncertainty budget (GUM)" in html


@pytest.mark.slow
def test_qif_of_a_sphere_validates(run: Run, files, tmp_path) -> None:  # type: ignore[no-untyped-def]
    from honed.io.qif import load_qif_schema, validate_qif

    qif = tmp_path / "sphere.qif"
    code, out, err = run(
        ["probe", "calibrate", _path(files, "sphere_readings.csv"), "--artifact",
         _path(files, "sphere.csv"), "--loss", "tukey", "--limits", _path(files, "LIMITS.toml"),
         "--qif", str(qif)]
    )  # fmt: skip
    assert code == 0, err
    assert "qualification (k = 2 × the standard uncertainties of the sphere" in out
    assert "largest approach angle: 23.19 <= 40 deg: pass" in out
    assert "verdict pass" in out
    schema = load_qif_schema(Path(__file__).resolve().parents[1] / "data" / "qif3")
    assert validate_qif(qif, schema=schema) == []
    assert "reference sphere, radius 12.5 mm" in qif.read_text(encoding="utf-8")


def test_the_verdict_flows_to_the_outcome(files) -> None:  # type: ignore[no-untyped-def]
    from honed.workflows.probe import calibrate

    run = calibrate(
        _path(files, "poly_readings.csv"), artifact=_path(files, "poly.csv"),
        limits=_path(files, "LIMITS.toml"), theta_max_deg=20.0,
    )  # fmt: skip
    assert run.qualification is not None and run.qualification.verdict == "pass"
    # limits met, but the approach angles (35 deg at a 55 deg facet angle) exceed 20 deg
    assert run.verdict is not None and run.verdict.startswith("fail: limits met (2); approach")
    assert (
        calibrate(_path(files, "poly_readings.csv"), artifact=_path(files, "poly.csv")).verdict
        is None
    )


def test_dataframes_by_column_name_give_the_file_result(files) -> None:  # type: ignore[no-untyped-def]
    from honed.workflows.probe import calibrate

    frame = files["sphere_frame"]
    shuffled = frame[["gamma", "qz", "facet", "qy", "qx"]]  # by name, never by position
    sphere = pd.DataFrame({"cz": [-300.0], "cx": [200.0], "cy": [100.0], "radius": [12.5],
                           "u_center": [0.0005], "u_radius": [0.0002]})  # fmt: skip
    from_frames = calibrate(shuffled, artifact=sphere).calibration
    from_files = calibrate(
        _path(files, "sphere_readings.csv"), artifact=_path(files, "sphere.csv")
    ).calibration
    np.testing.assert_allclose(from_frames.t, from_files.t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(from_frames.covariance, from_files.covariance, rtol=1e-6)
    planes = pd.read_csv(_path(files, "planes_readings.csv"))
    known = pd.read_csv(_path(files, "known.csv"))
    gauge = pd.DataFrame({"length": [GAUGE_MM], "base": [1], "top": [5]})
    a = calibrate(planes, planes="unknown", reference=[known, gauge]).calibration
    b = calibrate(
        _path(files, "planes_readings.csv"), planes="unknown",
        reference=[Path(_path(files, "known.csv")), "gauge:5,1,10"],
    ).calibration  # fmt: skip
    np.testing.assert_allclose(a.a, b.a, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"artifact": "poly.csv", "planes": "unknown"},
         r"--artifact and --planes unknown exclude each other: .* --reference FACETS.csv instead"),
        ({"reference": ["known.csv"]}, r"--reference is for --planes unknown \(known facets"),
        ({}, r"give the artifact with --artifact ART.csv \(a polyhedron .* --planes unknown"),
        ({"planes": "unknown", "reference": ["gauge:5,1"]},
         r"--reference 'gauge:5,1' is not gauge:TOP,BASE,LENGTH; .* e.g. gauge:4,1,10"),
        ({"planes": "unknown", "reference": ["gauge:5,1,ten"]},
         r"gauge block length 'ten' is not a number; give it in mm"),
        ({"planes": "unknown", "reference": ["gauge:5,5,10"]},
         r"--reference 'gauge:5,5,10': a gauge block needs two different facets"),
        ({"planes": "unknown", "t_reference": "mid"},
         r"--t-reference mid is not available with --planes unknown"),
        ({"artifact": "poly.csv", "t_nominal": (0.0, 0.0, 0.0)},
         r"--t-nominal is for --planes unknown"),
        ({"planes": "maybe"}, r"planes='maybe' is not supported; choose one of 'known', 'unknown'"),
        ({"artifact": "poly.csv", "loss": "cauchy"}, r"loss='cauchy' is not supported"),
        ({"planes": "unknown", "reference": ["known.csv", "known.csv"]},
         r"known facet 1 is given twice"),
    ],
)  # fmt: skip
def test_bad_option_combinations(files, kwargs, message) -> None:  # type: ignore[no-untyped-def]
    from honed.workflows.probe import calibrate

    for key in ("artifact",):
        if key in kwargs:
            kwargs = {**kwargs, key: _path(files, kwargs[key])}
    if "reference" in kwargs:
        kwargs["reference"] = [
            r if r.startswith("gauge:") else Path(_path(files, r)) for r in kwargs["reference"]
        ]
    with pytest.raises(InputError, match=message):
        calibrate(_path(files, "planes_readings.csv"), **kwargs)


def test_errors_on_the_command_line(run: Run, files) -> None:  # type: ignore[no-untyped-def]
    code, out, err = run(
        ["probe", "calibrate", _path(files, "planes_readings.csv"), "--planes", "unknown",
         "--reference", _path(files, "known.csv"), "--qif", "x.qif"]
    )  # fmt: skip
    assert code == 1 and out == ""
    assert err.startswith("error: --qif x.qif: t is not determined in every direction")
    code, _, err = run(
        ["probe", "calibrate", _path(files, "planes_readings.csv"), "--planes", "unknown",
         "--t-nominal", "1,2"]
    )  # fmt: skip
    assert code == 1 and "--t-nominal must be 3 comma-separated numbers" in err


def test_sphere_frame_with_two_rows_is_refused(files) -> None:  # type: ignore[no-untyped-def]
    from honed.workflows.probe import calibrate

    two = pd.DataFrame({"cx": [0.0, 1.0], "cy": [0.0, 0.0], "cz": [0.0, 0.0], "radius": [5.0, 5.0]})
    with pytest.raises(InputError, match=r"sphere artifact data have 2 rows; give one row"):
        calibrate(files["sphere_frame"], artifact=two)


@pytest.mark.slow
def test_store_keeps_the_loss_and_the_verdict(run: Run, files, tmp_path) -> None:  # type: ignore[no-untyped-def]
    db = str(tmp_path / "lab.sqlite3")
    base = ["probe", "calibrate", _path(files, "poly_readings.csv"), "--artifact",
            _path(files, "poly.csv"), "--store", db, "--meta", "probe=PLT-7"]  # fmt: skip
    assert run([*base, "--limits", _path(files, "STRICT.toml")])[0] == 0
    code, _, err = run([*base, "--loss", "tukey"])  # another estimate: another record
    assert code == 0 and "stored as calibration:2" in err
    code, listed, _ = run(["store", "list", "--store", db, "--json"])
    rows = {r["ref"]: r for r in json.loads(listed)}
    assert rows["calibration:1"]["verdict"] == "fail"  # from STRICT.toml, not from --meta
    code, shown, _ = run(["store", "show", "calibration:2", "--store", db, "--json"])
    assert json.loads(shown)["options"]["loss"] == "tukey"


@pytest.mark.parametrize(
    ("artifact", "calibrate_args"),
    [
        pytest.param("sphere", ["sphere_readings.csv", "--artifact", "sphere.csv"],
                     marks=pytest.mark.slow),
        ("unknown-planes", ["planes_readings.csv", "--planes", "unknown", "--reference",
                            "known.csv", "--reference", "gauge:5,1,10"]),
    ],
)  # fmt: skip
def test_simulate_then_calibrate_finds_the_planted_rows(
    run: Run, tmp_path: Path, artifact: str, calibrate_args: list[str]
) -> None:
    out = tmp_path / artifact
    code, text, err = run(
        ["probe", "simulate", "--artifact", artifact, "--outliers", "0.05", "--seed", "5",
         "--out", str(out)]
    )  # fmt: skip
    assert code == 0, err
    truth = json.loads((out / "truth.json").read_text(encoding="utf-8"))
    assert len(truth["outlier_rows"]) == 3  # 5 % of 51 / 60 readings
    assert (
        "gross errors planted in data row(s) " + ", ".join(map(str, truth["outlier_rows"])) in text
    )
    args = [str(out / a) if a.endswith(".csv") else a for a in calibrate_args]
    data, _ = _calibrate(run, *args, "--loss", "tukey")
    assert [o["index"] for o in data["outliers"]] == truth["outlier_rows"]
    for key, value in (("t", truth["t"]), ("a", truth["a"])):
        err_ = np.asarray(data[f"{key}_stderr"], dtype=float)
        ok = np.isfinite(err_)
        assert np.all(np.abs(np.asarray(data[key]) - value)[ok] <= 5 * err_[ok])


def test_simulate_option_errors(run: Run, tmp_path: Path) -> None:
    code, _, err = run(["probe", "simulate", "--outliers", "0.1", "--out", str(tmp_path / "a")])
    assert code == 1 and err.startswith("error: --outliers is for --artifact sphere or unknown")
    code, _, err = run(["probe", "simulate", "--artifact", "sphere", "--runs", "3", "--out",
                        str(tmp_path / "b")])  # fmt: skip
    assert code == 1 and "--runs is for the paper's validation" in err
    code, _, err = run(["probe", "simulate", "--artifact", "sphere", "--outliers", "0.4",
                        "--out", str(tmp_path / "c")])  # fmt: skip
    assert code == 1 and "--outliers must be a fraction of the readings in [0, 0.25]" in err
    code, _, err = run(["probe", "simulate", "--artifact", "cube", "--out", str(tmp_path / "d")])
    assert code == 1 and "choose one of 'polyhedron', 'sphere', 'unknown-planes'" in err


def test_localize_a_sphere_writes_the_file_calibrate_reads(run: Run, tmp_path: Path) -> None:
    """localize --sphere-radius reproduces the simulator's SPHERE.csv (made by the same
    localization of the same touch points) and keeps the centre-radius covariance exactly."""
    from honed.io.probe import read_sphere_artifact

    out = tmp_path / "s"
    assert run(["probe", "simulate", "--artifact", "sphere", "--out", str(out)])[0] == 0
    base = ["probe", "localize", str(out / "touch_sphere.csv"), "--tip-radius", "0.5",
            "--tip-offset", "0,0,-120", "--sphere-radius", "12.5", "--u-radius", "0.0002"]  # fmt: skip
    again, robust = tmp_path / "again.csv", tmp_path / "robust.csv"
    code, text, err = run([*base, "-o", str(again)])
    assert code == 0, err
    assert "reference sphere localized from 25 touch points (loss linear" in text
    a, b = read_sphere_artifact(out / "sphere.csv"), read_sphere_artifact(again)
    # the touch file holds 12 digits (1e-9 mm at 300 mm): the same fit to that resolution
    np.testing.assert_allclose(a.center, b.center, rtol=0, atol=1e-8)
    # (off-diagonal entries of 1e-18 mm² against 1e-8 on the diagonal are rounding)
    np.testing.assert_allclose(a.center_covariance, b.center_covariance, rtol=1e-5, atol=1e-15)
    np.testing.assert_allclose(
        a.center_radius_covariance, b.center_radius_covariance, rtol=1e-5, atol=1e-15
    )
    assert a.radius == b.radius == 12.5 and a.radius_stderr == 0.0002
    assert np.any(a.center_radius_covariance != 0)  # the file carries the correlation
    code, text, err = run([*base, "--loss", "huber", "-o", str(robust)])
    assert code == 0 and "(loss huber" in text
    h = read_sphere_artifact(robust)
    assert np.all(np.abs(h.center - a.center) <= a.center_stderr)  # within its uncertainty
    code, _, err = run(
        ["probe", "localize", str(out / "touch_sphere.csv"), "--tip-radius", "0.5",
         "--tip-offset", "0,0,-120", "--u-radius", "0.0002"]
    )  # fmt: skip
    assert code == 1 and "--u-radius is for --sphere-radius" in err
    code, _, err = run(
        ["probe", "localize", str(out / "touch_sphere.csv"), "--tip-radius", "0.5",
         "--tip-offset", "0,0,-120", "--sphere-radius", "-1"]
    )  # fmt: skip
    assert code == 1 and "--sphere-radius must be the sphere's certified radius" in err


def test_sphere_file_covariance_columns_round_trip(tmp_path: Path) -> None:
    from honed.io.probe import read_sphere_artifact, write_sphere_artifact
    from honed.probe.sphere import make_sphere_artifact

    cov = np.array([[4.0, 1.0, 0.5], [1.0, 9.0, 0.2], [0.5, 0.2, 16.0]]) * 1e-8
    s = make_sphere_artifact([1.0, 2.0, 3.0], 10.0, center_covariance=cov, radius_stderr=1e-4,
                             center_radius_covariance=[-1e-9, 0.0, 2e-9])  # fmt: skip
    back = read_sphere_artifact(write_sphere_artifact(tmp_path / "s.csv", s))
    np.testing.assert_array_equal(back.center_covariance, s.center_covariance)
    np.testing.assert_array_equal(back.center_radius_covariance, s.center_radius_covariance)
    plain = read_sphere_artifact(
        write_sphere_artifact(
            tmp_path / "p.csv", make_sphere_artifact([0, 0, 0], 5.0, center_stderr=1e-4)
        )
    )
    assert "cov_cx_cx" not in (tmp_path / "p.csv").read_text(encoding="utf-8")
    np.testing.assert_allclose(plain.center_stderr, 1e-4, rtol=1e-15)
    (tmp_path / "bad.csv").write_text("cx,cy,cz,radius,cov_cx_cx\n0,0,0,5,1e-8\n", encoding="utf-8")
    with pytest.raises(
        InputError, match=r"bad.csv has some covariance columns but not 'cov_cx_cy'"
    ):
        read_sphere_artifact(tmp_path / "bad.csv")


def test_outputs_and_limits_are_checked_before_any_work(files, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    from honed.workflows.probe import calibrate

    qif = tmp_path / "cal.qif"
    with pytest.raises(InputError, match=r"output path .* is a folder; give a file name"):
        calibrate(_path(files, "poly_readings.csv"), artifact=_path(files, "poly.csv"), qif=qif,
                  sheet=tmp_path, limits=_path(files, "LIMITS.toml"))  # fmt: skip
    assert not qif.exists()
    (tmp_path / "bad.toml").write_text("max_residual_rms = 5\n", encoding="utf-8")
    with pytest.raises(InputError, match=r"unknown limit 'max_residual_rms'; valid keys are"):
        calibrate(_path(files, "poly_readings.csv"), artifact=_path(files, "poly.csv"), qif=qif,
                  limits=tmp_path / "bad.toml")  # fmt: skip
    assert not qif.exists()
