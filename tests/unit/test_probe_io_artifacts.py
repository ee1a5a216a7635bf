"""Readers for the sphere artifact, sphere readings, gauge blocks and plane references."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from honed.errors import InputError
from honed.io.probe import (
    read_gauge_blocks,
    read_plane_reference,
    read_probe_artifact,
    read_sphere_artifact,
    read_sphere_measurements,
    write_artifact,
    write_sphere_artifact,
)
from honed.probe.model import Artifact
from honed.probe.planes import GaugeBlock
from honed.probe.simulate import make_polyhedron
from honed.probe.sphere import SphereArtifact, make_sphere_artifact


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_sphere_artifact_round_trip_and_defaults(tmp_path):
    s = make_sphere_artifact(
        [250.0, 180.0, -320.0], 12.4998, center_stderr=4e-4, radius_stderr=1e-4
    )
    back = read_sphere_artifact(write_sphere_artifact(tmp_path / "s.csv", s))
    np.testing.assert_allclose(back.center, s.center, rtol=1e-15)
    assert back.radius == s.radius and back.radius_stderr == 1e-4
    np.testing.assert_allclose(back.center_stderr, 4e-4, rtol=1e-15)
    bare = read_sphere_artifact(_write(tmp_path / "b.csv", "cx,cy,cz,radius\n1,2,3,12.5\n"))
    assert bare.radius_stderr == 0.0 and np.all(bare.center_covariance == 0.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("cx,cy,cz\n1,2,3\n", r"sphere artifact file .* has no column 'radius'"),
        ("cx,cy,cz,radius\n1,2,3,12.5\n4,5,6,12.5\n", r"has 2 data rows; give one row cx,cy,cz"),
        ("cx,cy,cz,radius\n", r"has 0 data row"),
        ("cx,cy,cz,radius\n1,2,x,12.5\n", r"row 2: column 'cz' has 'x', not a number"),
        ("cx,cy,cz,radius\n1,2,3,-12.5\n", r"row 2: sphere radius must be a positive"),
        ("cx,cy,cz,radius,u_center\n1,2,3,12.5,-1\n", r"row 2: the centre uncertainty u_center"),
        ("cx,cy,cz,radius,u_radius\n1,2,3,12.5,inf\n", r"row 2: column 'u_radius' is infinite"),
    ],
)
def test_sphere_artifact_errors(tmp_path, text, message):
    with pytest.raises(InputError, match=message):
        read_sphere_artifact(_write(tmp_path / "s.csv", text))


def test_sphere_readings_ignore_the_facet_column(tmp_path):
    path = _write(tmp_path / "r.csv", "facet,qx,qy,qz,gamma\n7,1,2,3,0.5\n9,1,2,4,-0.5\n")
    m = read_sphere_measurements(path)
    np.testing.assert_array_equal(m.facet, [0, 0])
    np.testing.assert_allclose(m.gamma, [0.5, -0.5])
    plain = read_sphere_measurements(_write(tmp_path / "p.csv", "qx,qy,qz,gamma\n1,2,3,0.5\n"))
    assert plain.n_points == 1
    with pytest.raises(InputError, match=r"sphere readings file .* has no column 'gamma'"):
        read_sphere_measurements(_write(tmp_path / "x.csv", "qx,qy,qz\n1,2,3\n"))


def test_artifact_kind_from_the_header(tmp_path):
    sphere = _write(tmp_path / "s.csv", "\ufeffcx,cy,cz,radius\n1,2,3,12.5\n")
    assert isinstance(read_probe_artifact(sphere), SphereArtifact)
    poly = write_artifact(tmp_path / "p.csv", make_polyhedron().artifact)
    assert isinstance(read_probe_artifact(poly), Artifact)
    with pytest.raises(InputError, match=r"is neither a polyhedron .* nor a sphere"):
        read_probe_artifact(_write(tmp_path / "x.csv", "a,b\n1,2\n"))
    with pytest.raises(InputError, match=r"artifact file .* does not exist"):
        read_probe_artifact(tmp_path / "missing.csv")
    with pytest.raises(InputError, match=r"artifact path .* is a folder"):
        read_probe_artifact(tmp_path)


def test_gauge_blocks_and_plane_references(tmp_path):
    blocks = read_gauge_blocks(_write(tmp_path / "g.csv", "top,base,length\n5,1,10\n6,2,25.5\n"))
    assert blocks == [
        GaugeBlock(top=5, base=1, length=10.0),
        GaugeBlock(top=6, base=2, length=25.5),
    ]
    ref = read_plane_reference(tmp_path / "g.csv")
    assert isinstance(ref, list) and ref[1].length == 25.5
    known = read_plane_reference(write_artifact(tmp_path / "k.csv", make_polyhedron().artifact))
    assert isinstance(known, Artifact)
    with pytest.raises(InputError, match=r"gauge blocks file .*, row 3: a gauge block needs two"):
        read_gauge_blocks(_write(tmp_path / "b.csv", "top,base,length\n5,1,10\n2,2,1\n"))
    with pytest.raises(InputError, match=r"row 2: gauge block length must be a positive"):
        read_gauge_blocks(_write(tmp_path / "c.csv", "top,base,length\n5,1,0\n"))
    with pytest.raises(InputError, match=r"must be known facets .* or gauge blocks"):
        read_plane_reference(_write(tmp_path / "d.csv", "x,y\n1,2\n"))
