"""ISO 5436-2 X3P files: reader and writer for profiles (PRF) and areal surfaces (SUR).

An X3P file is a zip archive holding ``main.xml`` (the description: feature type, axes, data
types, matrix size, links) and the point data, normally a little-endian binary file
``bindata/data.bin``; ``md5checksum.hex`` holds the MD5 of ``main.xml`` and
``MD5ChecksumPointData`` in ``main.xml`` the MD5 of the binary data.  Coordinates are in
metres.  Axes are incremental (``I``: value = offset + index × increment, not stored) or
absolute (``A``: stored per point); stored values have a data type ``D`` (float64), ``F``
(float32), ``I`` (int16) or ``L`` (int32), integers scaled by the axis increment and
offset.  Missing points are NaN for float data and flagged by the optional valid-points bit
array (``ValidPointsLink``) for integer data.

The common Python readers handle areal files only; this one reads and writes profiles too.
Every malformed file raises :class:`~honed.errors.InputError` naming the file and the
problem.

References
----------
ISO 5436-2:2012, Geometrical product specifications (GPS) -- Surface texture: Profile method;
Measurement standards -- Part 2: Software measurement standards (file format X3P).
OpenGPS consortium, ISO5436_2_XML.xsd schema, http://www.opengps.eu/2008/ISO5436_2
"""

from __future__ import annotations

import hashlib
import io
import os
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np
from numpy.typing import NDArray

from honed.edge.profile import Profile, Surface
from honed.errors import InputError
from honed.io.atomic import open_atomic

__all__ = ["X3P_DATA_TYPES", "read_profile", "read_x3p", "write_x3p"]

NAMESPACE = "http://www.opengps.eu/2008/ISO5436_2"
X3P_DATA_TYPES = {"D": "<f8", "F": "<f4", "I": "<i2", "L": "<i4"}
_METRE_TO_UM = 1e6


@dataclass(frozen=True)
class _Axis:
    name: str
    axis_type: str
    data_type: str | None
    increment: float
    offset: float


def _strip(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _child(parent: ET.Element, name: str) -> ET.Element | None:
    for element in parent:
        if _strip(element.tag) == name:
            return element
    return None


def _need(parent: ET.Element, path: str, file: Path) -> ET.Element:
    node = parent
    for name in path.split("/"):
        found = _child(node, name)
        if found is None:
            raise InputError(
                f"X3P file {file} is malformed: main.xml has no {path} element; "
                "re-export the file from the instrument software"
            )
        node = found
    return node


def _text(parent: ET.Element, path: str, file: Path) -> str:
    return (_need(parent, path, file).text or "").strip()


def _number(parent: ET.Element, path: str, file: Path, default: float | None = None) -> float:
    node = parent
    for name in path.split("/"):
        found = _child(node, name)
        if found is None:
            if default is not None:
                return default
            _need(parent, path, file)
        assert found is not None
        node = found
    try:
        return float((node.text or "").strip())
    except ValueError:
        raise InputError(
            f"X3P file {file} is malformed: {path} is {node.text!r}, not a number"
        ) from None


def _axis(record1: ET.Element, name: str, file: Path) -> _Axis:
    node = _need(record1, f"Axes/{name}", file)
    axis_type = _text(node, "AxisType", file)
    if axis_type not in ("I", "A"):
        raise InputError(
            f"X3P file {file} is malformed: {name} AxisType is {axis_type!r}; expected I "
            "(incremental) or A (absolute)"
        )
    dt_node = _child(node, "DataType")
    data_type = (dt_node.text or "").strip() if dt_node is not None else None
    if axis_type == "A" and data_type not in X3P_DATA_TYPES:
        raise InputError(
            f"X3P file {file}: {name} DataType is {data_type!r}; supported are D, F, I and L"
        )
    increment = _number(node, "Increment", file, default=1.0)
    offset = _number(node, "Offset", file, default=0.0)
    if axis_type == "I" and not increment > 0:
        raise InputError(
            f"X3P file {file} is malformed: {name} Increment is {increment!r}; an incremental "
            "axis needs a positive spacing"
        )
    return _Axis(name, axis_type, data_type, increment, offset)


def _md5(data: bytes) -> str:
    return hashlib.md5(data, usedforsecurity=False).hexdigest()


def _read_member(archive: zipfile.ZipFile, name: str, file: Path, what: str) -> bytes:
    name = name.lstrip("/").replace("\\", "/")
    try:
        return archive.read(name)
    except KeyError:
        raise InputError(
            f"X3P file {file} is malformed: the {what} {name!r} named in main.xml is not in "
            "the archive"
        ) from None


def read_x3p(path: str | os.PathLike[str]) -> Profile | Surface:
    """Read an ISO 5436-2 X3P file.

    Parameters
    ----------
    path : path-like
        The ``.x3p`` file.

    Returns
    -------
    Profile or Surface
        A :class:`~honed.edge.profile.Profile` for feature type PRF (x, z in µm), a
        :class:`~honed.edge.profile.Surface` for SUR (heights in µm on the x-y grid).

    Raises
    ------
    InputError
        Not a zip archive, no or unparsable ``main.xml``, missing elements, unsupported
        feature or data type, missing or truncated data, checksum mismatch.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np
    >>> from honed.edge.profile import make_profile
    >>> tmp = pathlib.Path(tempfile.mkdtemp()) / "p.x3p"
    >>> _ = write_x3p(tmp, make_profile([0.0, 0.5, 1.0], [1.0, float("nan"), 2.0]))
    >>> p = read_x3p(tmp)
    >>> p.x, p.z
    (array([0. , 0.5, 1. ]), array([ 1., nan,  2.]))
    """
    file = Path(path)
    if not file.exists():
        raise InputError(f"X3P file {file} does not exist; check the path")
    if file.is_dir():
        raise InputError(f"X3P path {file} is a folder; give an .x3p file")
    if not zipfile.is_zipfile(file):
        raise InputError(
            f"X3P file {file} is not a zip archive, so not an ISO 5436-2 X3P file; check the "
            "file or export it again"
        )
    try:
        with zipfile.ZipFile(file) as archive:
            return _read_archive(archive, file)
    except zipfile.BadZipFile as exc:
        raise InputError(f"X3P file {file} is a damaged zip archive ({exc})") from None


def read_profile(path: str | os.PathLike[str]) -> Profile:
    """Read an X3P profile (PRF); an areal (SUR) file is an :class:`InputError`.

    Raises
    ------
    InputError
        As :func:`read_x3p`, or the file holds an areal surface.
    """
    data = read_x3p(path)
    if not isinstance(data, Profile):
        raise InputError(
            f"X3P file {path} holds an areal surface, not a profile; extract cross-sections "
            "with honed.edge.extract_edge_profiles (honed edge radius does this itself)"
        )
    return data


def _read_archive(archive: zipfile.ZipFile, file: Path) -> Profile | Surface:
    names = set(archive.namelist())
    if "main.xml" not in names:
        raise InputError(
            f"X3P file {file} is malformed: the archive has no main.xml; it is not an X3P file"
        )
    main_bytes = archive.read("main.xml")
    if "md5checksum.hex" in names:
        expected = archive.read("md5checksum.hex").decode("ascii", "replace").split()
        if expected and expected[0].lower() != _md5(main_bytes):
            raise InputError(
                f"X3P file {file} is corrupt: the MD5 checksum of main.xml does not match "
                "md5checksum.hex; the file was changed or damaged"
            )
    try:
        root = ET.fromstring(main_bytes)
    except ET.ParseError as exc:
        raise InputError(f"X3P file {file}: main.xml is not valid XML ({exc})") from None
    if _strip(root.tag) != "ISO5436_2":
        raise InputError(
            f"X3P file {file}: main.xml's root element is {_strip(root.tag)!r}, not ISO5436_2"
        )
    record1 = _need(root, "Record1", file)
    feature = _text(record1, "FeatureType", file)
    if feature not in ("PRF", "SUR"):
        raise InputError(
            f"X3P file {file} has feature type {feature!r}; honed reads profiles (PRF) and "
            "areal surfaces (SUR), not point clouds (PCL)"
        )
    axes = [_axis(record1, name, file) for name in ("CX", "CY", "CZ")]
    cx, cy, cz = axes
    if cz.axis_type != "A":
        raise InputError(f"X3P file {file} is malformed: the CZ axis must be absolute (A)")
    record3 = _need(root, "Record3", file)
    size = [int(_number(record3, f"MatrixDimension/Size{a}", file)) for a in "XYZ"]
    nx, ny, nz = size
    if min(size) < 1:
        raise InputError(f"X3P file {file} has an empty matrix ({nx} x {ny} x {nz} points)")
    if nz != 1:
        raise InputError(
            f"X3P file {file} has {nz} layers (SizeZ); honed reads single-layer data only"
        )
    if feature == "PRF" and ny != 1:
        raise InputError(
            f"X3P file {file} is a profile (PRF) with SizeY = {ny}; a profile has SizeY = 1"
        )
    n = nx * ny
    absolute = [a for a in axes if a.axis_type == "A"]
    columns = _read_points(record3, archive, file, absolute, n)
    coords: dict[str, NDArray[np.float64]] = {}
    for axis, values in zip(absolute, columns, strict=True):
        if axis.data_type in ("I", "L"):
            values = axis.offset + axis.increment * values
        else:
            values = axis.offset + values
        coords[axis.name] = values
    z = coords["CZ"] * _METRE_TO_UM
    source = file.name
    if feature == "PRF":
        if cx.axis_type == "I":
            x = (cx.offset + cx.increment * np.arange(nx)) * _METRE_TO_UM
        else:
            x = coords["CX"] * _METRE_TO_UM
        from honed.edge.profile import make_profile

        try:
            return make_profile(x, z, source=source)
        except InputError as exc:
            raise InputError(f"X3P file {file}: {exc}") from None
    if cx.axis_type != "I" or cy.axis_type != "I":
        raise InputError(
            f"X3P file {file} is an areal surface with absolute x or y coordinates; honed "
            "reads gridded surfaces (incremental CX and CY) only"
        )
    heights = z.reshape(ny, nx)
    if not np.any(np.isfinite(heights)):
        raise InputError(f"X3P file {file} has no valid heights; every point is missing")
    return Surface(
        heights=heights,
        dx_um=cx.increment * _METRE_TO_UM,
        dy_um=cy.increment * _METRE_TO_UM,
        x0_um=cx.offset * _METRE_TO_UM,
        y0_um=cy.offset * _METRE_TO_UM,
        source=source,
    )


def _read_points(
    record3: ET.Element,
    archive: zipfile.ZipFile,
    file: Path,
    absolute: list[_Axis],
    n: int,
) -> list[NDArray[np.float64]]:
    link = _child(record3, "DataLink")
    if link is None:
        data_list = _child(record3, "DataList")
        if data_list is None:
            raise InputError(
                f"X3P file {file} is malformed: Record3 has neither DataLink nor DataList"
            )
        return _read_data_list(data_list, file, absolute, n)
    member = _text(link, "PointDataLink", file)
    raw = _read_member(archive, member, file, "point data file")
    checksum = _child(link, "MD5ChecksumPointData")
    if checksum is not None and (checksum.text or "").strip():
        if (checksum.text or "").strip().lower() != _md5(raw):
            raise InputError(
                f"X3P file {file} is corrupt: the MD5 checksum of {member} does not match "
                "MD5ChecksumPointData in main.xml; the data were changed or damaged"
            )
    dtype = np.dtype([(a.name, X3P_DATA_TYPES[a.data_type or "D"]) for a in absolute])
    if len(raw) != n * dtype.itemsize:
        raise InputError(
            f"X3P file {file} is malformed: {member} has {len(raw)} bytes but main.xml "
            f"describes {n} points of {dtype.itemsize} bytes ({n * dtype.itemsize} bytes)"
        )
    records = np.frombuffer(raw, dtype=dtype, count=n)
    columns = [records[a.name].astype(np.float64) for a in absolute]
    valid_link = _child(link, "ValidPointsLink")
    if valid_link is not None and (valid_link.text or "").strip():
        bits_raw = _read_member(archive, (valid_link.text or "").strip(), file, "valid-points file")
        bits = np.unpackbits(np.frombuffer(bits_raw, dtype=np.uint8), bitorder="little")
        if bits.size < n:
            raise InputError(
                f"X3P file {file} is malformed: the valid-points file flags {bits.size} points, "
                f"fewer than the {n} described"
            )
        invalid = bits[:n] == 0
        columns[-1] = np.where(invalid, np.nan, columns[-1])
    return columns


def _read_data_list(
    data_list: ET.Element, file: Path, absolute: list[_Axis], n: int
) -> list[NDArray[np.float64]]:
    rows = [(d.text or "").strip() for d in data_list if _strip(d.tag) == "Datum"]
    if len(rows) != n:
        raise InputError(
            f"X3P file {file} is malformed: DataList has {len(rows)} Datum entries, main.xml "
            f"describes {n} points"
        )
    out = np.full((n, len(absolute)), np.nan)
    for i, row in enumerate(rows):
        if not row:
            continue  # an empty Datum is a missing point
        parts = row.split(";")
        if len(parts) != len(absolute):
            raise InputError(
                f"X3P file {file} is malformed: Datum {i + 1} has {len(parts)} value(s), "
                f"expected {len(absolute)}"
            )
        try:
            out[i] = [float(v) for v in parts]
        except ValueError:
            raise InputError(
                f"X3P file {file} is malformed: Datum {i + 1} ({row!r}) is not numeric"
            ) from None
    return [out[:, k] for k in range(len(absolute))]


def _axis_xml(name: str, axis_type: str, data_type: str | None, inc: float, off: float) -> str:
    dt = f"<DataType>{data_type}</DataType>" if data_type else ""
    return (
        f"<{name}><AxisType>{axis_type}</AxisType>{dt}"
        f"<Increment>{inc:.17g}</Increment><Offset>{off:.17g}</Offset></{name}>"
    )


def write_x3p(
    path: str | os.PathLike[str],
    data: Profile | Surface,
    *,
    data_type: str = "D",
    creator: str = "honed",
    comment: str = "",
) -> Path:
    """Write a profile or a surface as an ISO 5436-2 X3P file (atomically).

    Parameters
    ----------
    path : path-like
        Output ``.x3p`` file.
    data : Profile or Surface
        Lengths in µm (written in metres).  A profile with uniform x spacing gets an
        incremental CX axis; otherwise x is stored per point.
    data_type : {"D", "F", "I", "L"}
        Storage type of the heights: float64, float32, int16, int32 (integers are scaled to
        the height range; missing points go to a valid-points bit array).
    creator, comment : str
        Record2 entries.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    InputError
        Unknown data type or data without any valid height.
    """
    if data_type not in X3P_DATA_TYPES:
        raise InputError(
            f"data_type={data_type!r} is not an X3P data type; choose one of D, F, I, L"
        )
    if isinstance(data, Profile):
        feature = "PRF"
        z_m = np.asarray(data.z, dtype=float) / _METRE_TO_UM
        x_m = np.asarray(data.x, dtype=float) / _METRE_TO_UM
        nx, ny = z_m.size, 1
        steps = np.diff(x_m)
        uniform = steps.size == 0 or np.allclose(steps, steps.mean(), rtol=1e-9, atol=0.0)
        inc_x = float(steps.mean()) if steps.size else 1e-6
        x_axis = (
            _axis_xml("CX", "I", None, inc_x, float(x_m[0]))
            if uniform
            else _axis_xml("CX", "A", "D", 1.0, 0.0)
        )
        y_axis = _axis_xml("CY", "I", None, 1e-6, 0.0)
        absolute_x = None if uniform else x_m
    elif isinstance(data, Surface):
        feature = "SUR"
        z_m = np.asarray(data.heights, dtype=float).ravel() / _METRE_TO_UM
        ny, nx = data.heights.shape
        x_axis = _axis_xml("CX", "I", None, data.dx_um / _METRE_TO_UM, data.x0_um / _METRE_TO_UM)
        y_axis = _axis_xml("CY", "I", None, data.dy_um / _METRE_TO_UM, data.y0_um / _METRE_TO_UM)
        absolute_x = None
    else:
        raise InputError(f"write_x3p needs a Profile or a Surface; got {type(data).__name__}")
    finite = np.isfinite(z_m)
    if not finite.any():
        raise InputError("the data have no valid heights; nothing to write")
    valid_bits: bytes | None = None
    if data_type in ("I", "L"):
        info = np.iinfo(np.int16 if data_type == "I" else np.int32)
        lo, hi = float(z_m[finite].min()), float(z_m[finite].max())
        offset = 0.5 * (lo + hi)
        increment = max((hi - lo) / (info.max - info.min - 2), 1e-15)
        stored = np.where(finite, np.round((z_m - offset) / increment), 0)
        z_store: NDArray[np.generic] = stored.astype(X3P_DATA_TYPES[data_type])
        if not finite.all():
            valid_bits = np.packbits(finite.astype(np.uint8), bitorder="little").tobytes()
        z_axis = _axis_xml("CZ", "A", data_type, increment, offset)
    else:
        z_store = z_m.astype(X3P_DATA_TYPES[data_type])
        z_axis = _axis_xml("CZ", "A", data_type, 1.0, 0.0)
    if absolute_x is not None:
        dtype = np.dtype([("CX", "<f8"), ("CZ", X3P_DATA_TYPES[data_type])])
        records = np.empty(nx, dtype=dtype)
        records["CX"] = absolute_x
        records["CZ"] = z_store
        raw = records.tobytes()
    else:
        raw = np.ascontiguousarray(z_store).tobytes()
    valid_xml = (
        "<ValidPointsLink>bindata/valid.bin</ValidPointsLink>" if valid_bits is not None else ""
    )
    now = datetime.now(UTC).replace(microsecond=0).isoformat()
    main = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<p:ISO5436_2 xmlns:p="{NAMESPACE}">'
        f"<Record1><Revision>ISO5436 - 2000</Revision><FeatureType>{feature}</FeatureType>"
        f"<Axes>{x_axis}{y_axis}{z_axis}</Axes></Record1>"
        f"<Record2><Date>{now}</Date><Creator>{escape(creator)}</Creator>"
        "<Instrument><Manufacturer>unknown</Manufacturer><Model>unknown</Model>"
        "<Serial>unknown</Serial><Version>unknown</Version></Instrument>"
        f"<CalibrationDate>{now}</CalibrationDate>"
        "<ProbingSystem><Type>NonContacting</Type><Identification>unknown</Identification>"
        f"</ProbingSystem><Comment>{escape(comment)}</Comment></Record2>"
        f"<Record3><MatrixDimension><SizeX>{nx}</SizeX><SizeY>{ny}</SizeY><SizeZ>1</SizeZ>"
        "</MatrixDimension><DataLink><PointDataLink>bindata/data.bin</PointDataLink>"
        f"<MD5ChecksumPointData>{_md5(raw)}</MD5ChecksumPointData>{valid_xml}</DataLink>"
        "</Record3><Record4><ChecksumFile>md5checksum.hex</ChecksumFile></Record4>"
        "</p:ISO5436_2>\n"
    ).encode()
    target = Path(path)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("main.xml", main)
        archive.writestr("md5checksum.hex", f"{_md5(main)} *main.xml\n")
        archive.writestr("bindata/data.bin", raw)
        if valid_bits is not None:
            archive.writestr("bindata/valid.bin", valid_bits)
    with open_atomic(target, "wb") as handle:
        handle.write(buffer.getvalue())
    return target
