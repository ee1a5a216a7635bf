"""Unit tests for honed.io.x3p: round trips for every data type and each malformed-file error."""

from __future__ import annotations

import hashlib
import zipfile
from pathlib import Path

import numpy as np
import pytest

from honed.edge.profile import Profile, Surface, make_profile, make_surface
from honed.errors import InputError
from honed.io.x3p import read_profile, read_x3p, write_x3p


def _profile() -> Profile:
    x = np.arange(200) * 0.25 - 25.0
    z = -np.abs(x) + 0.01 * np.sin(x)
    z[[10, 50]] = np.nan
    return make_profile(x, z, source="p")


@pytest.mark.parametrize(("dtype", "atol"), [("D", 1e-12), ("F", 1e-5), ("L", 1e-6), ("I", 1e-3)])
def test_profile_round_trip(tmp_path: Path, dtype: str, atol: float) -> None:
    prof = _profile()
    path = write_x3p(tmp_path / "p.x3p", prof, data_type=dtype)
    back = read_x3p(path)
    assert isinstance(back, Profile)
    np.testing.assert_allclose(back.x, prof.x, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(np.isnan(back.z), np.isnan(prof.z))
    # Integer types quantize the height range (25 µm) to 2^16 or 2^32 steps.
    np.testing.assert_allclose(back.z, prof.z, rtol=0, atol=atol)
    with zipfile.ZipFile(path) as archive:
        names = set(archive.namelist())
    assert {"main.xml", "md5checksum.hex", "bindata/data.bin"} <= names
    assert ("bindata/valid.bin" in names) == (dtype in "IL")


def test_nonuniform_profile_uses_an_absolute_x_axis(tmp_path: Path) -> None:
    x = np.cumsum(np.linspace(0.1, 0.3, 50))
    prof = make_profile(x, np.sin(x))
    path = write_x3p(tmp_path / "n.x3p", prof)
    with zipfile.ZipFile(path) as archive:
        assert b"<CX><AxisType>A</AxisType>" in archive.read("main.xml")
    back = read_profile(path)
    np.testing.assert_allclose(back.x, x, rtol=1e-12)
    np.testing.assert_allclose(back.z, np.sin(x), rtol=1e-12)


def test_surface_round_trip(tmp_path: Path) -> None:
    h = np.arange(12.0).reshape(3, 4)
    h[1, 2] = np.nan
    surf = make_surface(h, dx=0.5, dy=0.25, x0=1.0, y0=-2.0)
    back = read_x3p(write_x3p(tmp_path / "s.x3p", surf, data_type="F"))
    assert isinstance(back, Surface)
    assert back.shape == (3, 4)
    np.testing.assert_allclose(back.heights, h, rtol=1e-6)
    np.testing.assert_allclose(
        [back.dx_um, back.dy_um, back.x0_um, back.y0_um], [0.5, 0.25, 1.0, -2.0], rtol=1e-12
    )


def _rewrite(path: Path, out: Path, **changes: bytes | None) -> Path:
    """Copy an X3P archive replacing (bytes) or dropping (None) members."""
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(out, "w") as dst:
        for name in src.namelist():
            if name in changes:
                data = changes[name]
                if data is not None:
                    dst.writestr(name, data)
            else:
                dst.writestr(name, src.read(name))
    return out


def _main(path: Path) -> bytes:
    with zipfile.ZipFile(path) as archive:
        return archive.read("main.xml")


def _with_main(tmp_path: Path, main: bytes) -> Path:
    good = write_x3p(tmp_path / "good.x3p", _profile())
    md5 = hashlib.md5(main, usedforsecurity=False).hexdigest()
    return _rewrite(
        good,
        tmp_path / "bad.x3p",
        **{"main.xml": main, "md5checksum.hex": f"{md5} *main.xml".encode()},
    )


def test_not_a_zip(tmp_path: Path) -> None:
    path = tmp_path / "x.x3p"
    path.write_text("x,z\n1,2\n")
    with pytest.raises(InputError, match="is not a zip archive"):
        read_x3p(path)


def test_missing_file_and_folder(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        read_x3p(tmp_path / "none.x3p")
    with pytest.raises(InputError, match="is a folder"):
        read_x3p(tmp_path)


def test_no_main_xml(tmp_path: Path) -> None:
    good = write_x3p(tmp_path / "good.x3p", _profile())
    bad = _rewrite(good, tmp_path / "bad.x3p", **{"main.xml": None})
    with pytest.raises(InputError, match="has no main.xml"):
        read_x3p(bad)


def test_main_xml_checksum_mismatch(tmp_path: Path) -> None:
    good = write_x3p(tmp_path / "good.x3p", _profile())
    main = _main(good).replace(b"honed", b"other")
    bad = _rewrite(good, tmp_path / "bad.x3p", **{"main.xml": main})
    with pytest.raises(InputError, match="MD5 checksum of main.xml does not match"):
        read_x3p(bad)


def test_point_data_checksum_mismatch(tmp_path: Path) -> None:
    good = write_x3p(tmp_path / "good.x3p", _profile())
    with zipfile.ZipFile(good) as archive:
        raw = bytearray(archive.read("bindata/data.bin"))
    raw[0] ^= 0xFF
    bad = _rewrite(good, tmp_path / "bad.x3p", **{"bindata/data.bin": bytes(raw)})
    with pytest.raises(InputError, match="MD5 checksum of bindata/data.bin does not match"):
        read_x3p(bad)


def test_truncated_point_data(tmp_path: Path) -> None:
    good = write_x3p(tmp_path / "good.x3p", _profile())
    with zipfile.ZipFile(good) as archive:
        raw = archive.read("bindata/data.bin")[:-8]
    main = _main(good)
    start = main.index(b"<MD5ChecksumPointData>")
    end = main.index(b"</MD5ChecksumPointData>") + len(b"</MD5ChecksumPointData>")
    bad = _with_main(tmp_path, main[:start] + main[end:])
    bad = _rewrite(bad, tmp_path / "bad2.x3p", **{"bindata/data.bin": raw})
    with pytest.raises(InputError, match="has 1592 bytes but main.xml describes 200 points"):
        read_x3p(bad)


def test_missing_data_member(tmp_path: Path) -> None:
    good = write_x3p(tmp_path / "good.x3p", _profile())
    bad = _rewrite(good, tmp_path / "bad.x3p", **{"bindata/data.bin": None})
    with pytest.raises(InputError, match="'bindata/data.bin' named in main.xml is not in"):
        read_x3p(bad)


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        (b"<FeatureType>PRF</FeatureType>", b"<FeatureType>PCL</FeatureType>", "point clouds"),
        (b"<DataType>D</DataType>", b"<DataType>Q</DataType>", "DataType is 'Q'"),
        (b"<SizeX>200</SizeX>", b"<SizeX>abc</SizeX>", "SizeX is 'abc', not a number"),
        (b"<SizeZ>1</SizeZ>", b"<SizeZ>2</SizeZ>", "2 layers"),
        (b"<SizeY>1</SizeY>", b"<SizeY>2</SizeY>", "profile \\(PRF\\) with SizeY = 2"),
        (b"<CX><AxisType>I", b"<CX><AxisType>X", "AxisType is 'X'"),
        (b"<Record3>", b"<RecordX>", "no Record3 element"),
    ],
)
def test_malformed_main_xml(tmp_path: Path, old: bytes, new: bytes, match: str) -> None:
    main = _main(write_x3p(tmp_path / "g.x3p", _profile()))
    assert old in main
    text = main.replace(old, new)
    if old == b"<Record3>":
        text = text.replace(b"</Record3>", b"</RecordX>")
    with pytest.raises(InputError, match=match):
        read_x3p(_with_main(tmp_path, text))


def test_invalid_xml(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="main.xml is not valid XML"):
        read_x3p(_with_main(tmp_path, b"<p:ISO5436_2><Record1>"))


def test_data_list_is_read(tmp_path: Path) -> None:
    main = (
        b'<p:ISO5436_2 xmlns:p="http://www.opengps.eu/2008/ISO5436_2"><Record1>'
        b"<FeatureType>PRF</FeatureType><Axes>"
        b"<CX><AxisType>I</AxisType><Increment>1e-6</Increment><Offset>0</Offset></CX>"
        b"<CY><AxisType>I</AxisType><Increment>1e-6</Increment><Offset>0</Offset></CY>"
        b"<CZ><AxisType>A</AxisType><DataType>D</DataType></CZ></Axes></Record1>"
        b"<Record3><MatrixDimension><SizeX>3</SizeX><SizeY>1</SizeY><SizeZ>1</SizeZ>"
        b"</MatrixDimension><DataList><Datum>1e-6</Datum><Datum></Datum><Datum>3e-6</Datum>"
        b"</DataList></Record3></p:ISO5436_2>"
    )
    path = tmp_path / "list.x3p"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("main.xml", main)
    prof = read_profile(path)
    np.testing.assert_allclose(prof.x, [0.0, 1.0, 2.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(prof.z, [1.0, np.nan, 3.0], rtol=1e-12)
    bad = tmp_path / "list_bad.x3p"
    with zipfile.ZipFile(bad, "w") as archive:
        archive.writestr("main.xml", main.replace(b"<Datum></Datum>", b"<Datum>a</Datum>"))
    with pytest.raises(InputError, match="Datum 2 \\('a'\\) is not numeric"):
        read_x3p(bad)


def test_read_profile_rejects_areal(tmp_path: Path) -> None:
    path = write_x3p(tmp_path / "s.x3p", make_surface(np.ones((3, 3)), dx=1.0, dy=1.0))
    with pytest.raises(InputError, match="holds an areal surface, not a profile"):
        read_profile(path)


def test_writer_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="data_type='Q' is not an X3P data type"):
        write_x3p(tmp_path / "q.x3p", _profile(), data_type="Q")
    with pytest.raises(InputError, match="needs a Profile or a Surface"):
        write_x3p(tmp_path / "q.x3p", np.zeros(3))  # type: ignore[arg-type]
