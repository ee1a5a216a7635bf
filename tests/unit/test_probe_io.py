"""Unit tests of honed.io.probe: formats, round trips, and every bad-input message."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from honed.errors import HonedWarning, InputError
from honed.io.probe import (
    check_same_facets,
    read_artifact,
    read_calibration,
    read_measurements,
    read_touch_points,
    write_artifact,
    write_measurements,
    write_touch_points,
)
from honed.probe.localize import localize_artifact
from honed.probe.simulate import make_polyhedron, simulate_measurements, simulate_touch_points


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_round_trips(tmp_path):
    body = make_polyhedron(apex=(10.0, 20.0, -30.0))
    m = simulate_measurements(body, t=[0, 0, -50.0], a=[0, 0, -1.0], gamma=[0.1, 0.2, 0.3])
    back = read_measurements(write_measurements(tmp_path / "m.csv", m))
    np.testing.assert_allclose(back.quill, m.quill, rtol=1e-11)
    np.testing.assert_array_equal(back.facet, m.facet)
    touch = simulate_touch_points(
        body, tip_offset=[0, 0, -100.0], tip_radius=0.5, noise=1e-3, rng=1
    )
    t_back = read_touch_points(write_touch_points(tmp_path / "t.csv", touch))
    np.testing.assert_allclose(t_back.quill, touch.quill, rtol=1e-11)
    loc = localize_artifact(touch, tip_radius=0.5, tip_offset=[0, 0, -100.0])
    art = read_artifact(write_artifact(tmp_path / "a.csv", loc.artifact))
    np.testing.assert_allclose(art.normal, loc.artifact.normal, atol=1e-14)
    np.testing.assert_allclose(art.covariance, loc.artifact.covariance, rtol=1e-13, atol=1e-24)
    plain = read_artifact(write_artifact(tmp_path / "b.csv", body.artifact))
    assert plain.covariance is None


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("facet,qx,qy,qz\n1,0,0,0\n", r"has no column 'gamma'"),
        ("facet,qx,qy,qz,gama\n1,0,0,0,1\n", r"did you mean 'gama'\?|has no column 'gamma'"),
        ("facet,qx,qy,qz,gamma\n1,0,0,abc,1\n", r"row 2: column 'qz' has 'abc', not a number"),
        ("facet,qx,qy,qz,gamma\n1,0,0,0,nan\n", r"row 2: column 'gamma' has 'nan', not a number"),
        ("facet,qx,qy,qz,gamma\n1,0,0,inf,1\n", r"row 2: column 'qz' is infinite"),
        ("", r"probe measurements file .* is empty"),
        ("facet,qx,qy,qz,gamma\n", r"has 0 data row"),
        ("facet,qx,qy,qz,gamma\n1.5,0,0,0,1\n", r"column 'facet' must be a whole number"),
    ],
)
def test_measurement_file_errors(tmp_path, text, message):
    path = _write(tmp_path / "m.csv", text)
    with pytest.raises(InputError, match=message):
        read_measurements(path)


def test_artifact_duplicate_ids(tmp_path):
    path = _write(tmp_path / "a.csv", "facet,nx,ny,nz,d\n1,1,0,0,0\n2,0,1,0,0\n1,0,0,1,0\n")
    with pytest.raises(InputError, match=r"facet 1 is defined more than once \(rows 2, 4\)"):
        read_artifact(path)


def test_artifact_non_unit_normals(tmp_path):
    path = _write(tmp_path / "a.csv", "facet,nx,ny,nz,d\n1,1.0004,0,0,5\n2,0,1,0,0\n3,0,0,1,0\n")
    with pytest.warns(HonedWarning, match="re-normalized artifact normals"):
        art = read_artifact(path)
    assert art.offset[0] == pytest.approx(5 / 1.0004)
    bad = _write(tmp_path / "b.csv", "facet,nx,ny,nz,d\n1,0.5,0,0,5\n2,0,1,0,0\n3,0,0,1,0\n")
    with pytest.raises(
        InputError, match=r"artifact file .*b.csv: the normal of facet 1 has length 0.5"
    ):
        read_artifact(bad)


def test_artifact_partial_covariance(tmp_path):
    path = _write(tmp_path / "a.csv", "facet,nx,ny,nz,d,cov_nx_nx\n1,1,0,0,0,1e-9\n")
    with pytest.raises(InputError, match="has some covariance columns but not 'cov_nx_ny'"):
        read_artifact(path)


def test_touch_file_missing_column(tmp_path):
    path = _write(tmp_path / "t.csv", "facet,qx,qy\n1,0,0\n")
    with pytest.raises(InputError, match="touch points file .* has no column 'qz'"):
        read_touch_points(path)


def test_check_same_facets(tmp_path):
    body = make_polyhedron()
    m = simulate_measurements(body, t=[0, 0, -50.0], a=[0, 0, -1.0], gamma=[0.1, 0.2])
    sub = m.subset(m.facet != 3)
    with pytest.raises(InputError, match=r"a.csv defines facet\(s\) 3 with no readings in m.csv"):
        check_same_facets(sub, body.artifact, measurements_file="m.csv", artifact_file="a.csv")
    from honed.probe.model import make_measurements

    extra = make_measurements(np.where(m.facet == 3, 8, m.facet), m.quill, m.gamma)
    with pytest.raises(InputError, match=r"m.csv has readings on facet\(s\) 8 that a.csv does not"):
        check_same_facets(extra, body.artifact, measurements_file="m.csv", artifact_file="a.csv")


def test_read_calibration(tmp_path):
    good = _write(tmp_path / "c.json", json.dumps({"t": [1, 2, 3], "a": [0, 0, -1]}))
    cal = read_calibration(good)
    assert cal.gamma_reference == 0.0
    np.testing.assert_array_equal(cal.t, [1, 2, 3])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "is empty"),
        ("{", "is not valid JSON"),
        ("[1, 2]", "must hold a JSON object"),
        ('{"t": [1, 2, 3]}', "has no key 'a'"),
        ('{"t": [1, 2], "a": [0, 0, 1]}', "'t' must be a list of 3 finite numbers"),
        ('{"t": [1, 2, 3], "a": [0, 0, 0]}', "'a' is the zero vector"),
        ('{"t": [1, 2, 3], "a": [0, 0, 1], "gamma_reference": "x"}', "must be a finite number"),
    ],
)
def test_read_calibration_errors(tmp_path, text, message):
    path = _write(tmp_path / "c.json", text)
    with pytest.raises(InputError, match=message):
        read_calibration(path)


def test_read_calibration_missing_file(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        read_calibration(tmp_path / "none.json")
