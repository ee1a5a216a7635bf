"""Probe files: measurements, touch points, artifacts (CSV) and calibrations (JSON).

Formats (DESIGN.md; CSV with a header row, extra columns ignored, lengths in mm):

- measurements: ``facet,qx,qy,qz,gamma`` -- CMM quill position and PLT reading;
- touch points: ``facet,qx,qy,qz`` -- quill positions where the touch probe triggered;
- artifact: ``facet,nx,ny,nz,d`` -- plane n·x = d, n a unit outward normal; optionally the ten
  ``cov_*`` columns of the 4×4 covariance of [nx, ny, nz, d] written by ``honed probe localize``;
- calibration: the JSON written by ``honed probe calibrate`` (keys ``t``, ``a`` and, when t is
  referenced at the mid stand-off, ``gamma_reference``);
- sphere artifact: one row ``cx,cy,cz,radius[,u_center,u_radius]`` -- the reference sphere's
  centre (from touch probing) and certified radius, with the standard uncertainty of each
  centre coordinate and of the radius (mm; DESIGN.md "Contract additions"); optionally the nine
  ``cov_*`` columns of :data:`SPHERE_COVARIANCE_COLUMNS` [mm²] (the centre's covariance and
  its covariance with the radius, from ``honed probe localize --sphere-radius``);
- sphere readings: ``qx,qy,qz,gamma`` (a ``facet`` column is ignored);
- gauge blocks: ``top,base,length`` -- facet ``top`` is a gauge block of ``length`` mm wrung
  to facet ``base`` (a reference for the unknown-plane calibration).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from honed.errors import InputError
from honed.io.tables import Column, read_table, write_table
from honed.probe.localize import TouchPoints, make_touch_points
from honed.probe.model import Artifact, Measurements, make_artifact, make_measurements
from honed.probe.planes import GaugeBlock, make_gauge_block
from honed.probe.sphere import SphereArtifact, make_sphere_artifact

__all__ = [
    "ARTIFACT_COLUMNS",
    "COVARIANCE_COLUMNS",
    "GAUGE_BLOCK_COLUMNS",
    "MEASUREMENT_COLUMNS",
    "SPHERE_COLUMNS",
    "SPHERE_COVARIANCE_COLUMNS",
    "SPHERE_READING_COLUMNS",
    "TOUCH_COLUMNS",
    "CalibrationFile",
    "check_same_facets",
    "read_artifact",
    "read_calibration",
    "read_gauge_blocks",
    "read_measurements",
    "read_plane_reference",
    "read_probe_artifact",
    "read_sphere_artifact",
    "read_sphere_measurements",
    "read_touch_points",
    "write_artifact",
    "write_measurements",
    "write_sphere_artifact",
    "write_touch_points",
]

MEASUREMENT_COLUMNS = (
    Column("facet", "int"),
    Column("qx", unit="mm"),
    Column("qy", unit="mm"),
    Column("qz", unit="mm"),
    Column("gamma", unit="mm"),
)
TOUCH_COLUMNS = (
    Column("facet", "int"),
    Column("qx", unit="mm"),
    Column("qy", unit="mm"),
    Column("qz", unit="mm"),
)
_COMPONENTS = ("nx", "ny", "nz", "d")
_PAIRS = [(i, j) for i in range(4) for j in range(i, 4)]
COVARIANCE_COLUMNS = tuple(f"cov_{_COMPONENTS[i]}_{_COMPONENTS[j]}" for i, j in _PAIRS)
ARTIFACT_COLUMNS = (
    Column("facet", "int"),
    Column("nx"),
    Column("ny"),
    Column("nz"),
    Column("d", unit="mm"),
    *(Column(name, required=False) for name in COVARIANCE_COLUMNS),
)


#: Optional covariance columns of a sphere file [mm²]: the centre's 3×3 covariance (upper
#: triangle) and the centre's covariance with the radius (written by ``honed probe localize
#: --sphere-radius``: a centre touch-probed with the certified radius is correlated with it).
SPHERE_COVARIANCE_COLUMNS = (
    "cov_cx_cx", "cov_cx_cy", "cov_cx_cz", "cov_cy_cy", "cov_cy_cz", "cov_cz_cz",
    "cov_cx_r", "cov_cy_r", "cov_cz_r",
)  # fmt: skip
SPHERE_COLUMNS = (
    Column("cx", unit="mm"),
    Column("cy", unit="mm"),
    Column("cz", unit="mm"),
    Column("radius", unit="mm"),
    Column("u_center", required=False, unit="mm"),
    Column("u_radius", required=False, unit="mm"),
    *(Column(name, required=False, unit="mm^2") for name in SPHERE_COVARIANCE_COLUMNS),
)
SPHERE_READING_COLUMNS = (
    Column("qx", unit="mm"),
    Column("qy", unit="mm"),
    Column("qz", unit="mm"),
    Column("gamma", unit="mm"),
)
GAUGE_BLOCK_COLUMNS = (Column("top", "int"), Column("base", "int"), Column("length", unit="mm"))


def _prefixed(path: str | os.PathLike[str], what: str, exc: InputError) -> InputError:
    return InputError(f"{what} file {Path(path)}: {exc}")


def read_measurements(path: str | os.PathLike[str]) -> Measurements:
    """Read a ``facet,qx,qy,qz,gamma`` file into :class:`~honed.probe.Measurements`."""
    what = "probe measurements"
    frame = read_table(path, MEASUREMENT_COLUMNS, what=what)
    try:
        return make_measurements(
            frame["facet"].to_numpy(),
            frame[["qx", "qy", "qz"]].to_numpy(dtype=float),
            frame["gamma"].to_numpy(dtype=float),
        )
    except InputError as exc:
        raise _prefixed(path, what, exc) from None


def read_touch_points(path: str | os.PathLike[str]) -> TouchPoints:
    """Read a ``facet,qx,qy,qz`` file into :class:`~honed.probe.TouchPoints`."""
    what = "touch points"
    frame = read_table(path, TOUCH_COLUMNS, what=what)
    try:
        return make_touch_points(
            frame["facet"].to_numpy(), frame[["qx", "qy", "qz"]].to_numpy(dtype=float)
        )
    except InputError as exc:
        raise _prefixed(path, what, exc) from None


def read_artifact(path: str | os.PathLike[str]) -> Artifact:
    """Read a ``facet,nx,ny,nz,d`` file (plus optional covariance columns) into an Artifact.

    Normals within 1e-3 of unit length are re-normalized with a warning; others, duplicate
    facet ids and a partial set of covariance columns are errors naming the file.
    """
    what = "artifact"
    frame = read_table(path, ARTIFACT_COLUMNS, what=what)
    present = [c for c in COVARIANCE_COLUMNS if c in frame.columns]
    covariance: NDArray[np.float64] | None = None
    if present and len(present) != len(COVARIANCE_COLUMNS):
        missing = [c for c in COVARIANCE_COLUMNS if c not in frame.columns]
        raise InputError(
            f"{what} file {Path(path)} has some covariance columns but not {missing[0]!r}; give "
            "all ten cov_* columns or none"
        )
    if present:
        m = len(frame)
        covariance = np.empty((m, 4, 4))
        for (i, j), name in zip(_PAIRS, COVARIANCE_COLUMNS, strict=True):
            covariance[:, i, j] = covariance[:, j, i] = frame[name].to_numpy(dtype=float)
    ids = frame["facet"].to_numpy()
    unique, counts = np.unique(ids, return_counts=True)
    if np.any(counts > 1):
        dup = int(unique[counts > 1][0])
        rows = [int(r) + 2 for r in np.flatnonzero(ids == dup)]
        raise InputError(
            f"{what} file {Path(path)}: facet {dup} is defined more than once (rows "
            f"{', '.join(map(str, rows))}); keep one plane per facet id"
        )
    try:
        return make_artifact(
            ids,
            frame[["nx", "ny", "nz"]].to_numpy(dtype=float),
            frame["d"].to_numpy(dtype=float),
            covariance=covariance,
        )
    except InputError as exc:
        raise _prefixed(path, what, exc) from None


def check_same_facets(
    measurements: Measurements,
    artifact: Artifact,
    *,
    measurements_file: str | os.PathLike[str],
    artifact_file: str | os.PathLike[str],
) -> None:
    """Raise :class:`InputError` unless both files cover exactly the same facet ids."""
    measured = set(int(f) for f in np.unique(measurements.facet))
    defined = set(int(f) for f in artifact.facet)
    if measured - defined:
        listed = ", ".join(map(str, sorted(measured - defined)))
        raise InputError(
            f"{Path(measurements_file)} has readings on facet(s) {listed} that {Path(artifact_file)} "
            "does not define; add those planes to the artifact file or drop those rows"
        )
    if defined - measured:
        listed = ", ".join(map(str, sorted(defined - measured)))
        raise InputError(
            f"{Path(artifact_file)} defines facet(s) {listed} with no readings in "
            f"{Path(measurements_file)}; measure them or remove them from the artifact file"
        )


def write_measurements(path: str | os.PathLike[str], measurements: Measurements) -> Path:
    """Write measurements as ``facet,qx,qy,qz,gamma`` (atomic)."""
    q = measurements.quill
    frame = pd.DataFrame(
        {
            "facet": measurements.facet,
            "qx": q[:, 0],
            "qy": q[:, 1],
            "qz": q[:, 2],
            "gamma": measurements.gamma,
        }
    )
    return write_table(path, frame, float_format="%.12g")


def write_touch_points(path: str | os.PathLike[str], touch: TouchPoints) -> Path:
    """Write touch points as ``facet,qx,qy,qz`` (atomic)."""
    q = touch.quill
    frame = pd.DataFrame({"facet": touch.facet, "qx": q[:, 0], "qy": q[:, 1], "qz": q[:, 2]})
    return write_table(path, frame, float_format="%.12g")


def write_artifact(path: str | os.PathLike[str], artifact: Artifact) -> Path:
    """Write an artifact as ``facet,nx,ny,nz,d`` (+ ``cov_*`` columns when known; atomic)."""
    data: dict[str, Any] = {
        "facet": artifact.facet,
        "nx": artifact.normal[:, 0],
        "ny": artifact.normal[:, 1],
        "nz": artifact.normal[:, 2],
        "d": artifact.offset,
    }
    if artifact.covariance is not None:
        for (i, j), name in zip(_PAIRS, COVARIANCE_COLUMNS, strict=True):
            data[name] = artifact.covariance[:, i, j]
    return write_table(path, pd.DataFrame(data), float_format="%.15g")


@dataclass(frozen=True)
class CalibrationFile:
    """t, a and the reading at which t is referenced, as read from a calibration JSON."""

    t: NDArray[np.float64]
    a: NDArray[np.float64]
    gamma_reference: float


def read_calibration(path: str | os.PathLike[str]) -> CalibrationFile:
    """Read the JSON written by ``honed probe calibrate -o CAL.json`` (or ``--json``)."""
    file = Path(path)
    what = "calibration"
    if not file.exists():
        raise InputError(f"{what} file {file} does not exist; check the path")
    if file.is_dir():
        raise InputError(f"{what} path {file} is a folder; give the JSON file")
    text = file.read_text(encoding="utf-8")
    if not text.strip():
        raise InputError(
            f"{what} file {file} is empty; write it with honed probe calibrate ... -o CAL.json"
        )
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{what} file {file} is not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise InputError(f"{what} file {file} must hold a JSON object with keys t and a")
    values: dict[str, NDArray[np.float64]] = {}
    for key in ("t", "a"):
        if key not in data:
            raise InputError(
                f"{what} file {file} has no key {key!r}; write it with honed probe calibrate"
            )
        try:
            vec = np.asarray(data[key], dtype=float)
        except (TypeError, ValueError):
            vec = np.array([])
        if vec.shape != (3,) or not np.all(np.isfinite(vec)):
            raise InputError(
                f"{what} file {file}: {key!r} must be a list of 3 finite numbers; got {data[key]!r}"
            )
        values[key] = vec
    g_ref = data.get("gamma_reference", 0.0)
    if not isinstance(g_ref, int | float) or not np.isfinite(g_ref):
        raise InputError(f"{what} file {file}: 'gamma_reference' must be a finite number")
    if np.linalg.norm(values["a"]) == 0:
        raise InputError(f"{what} file {file}: 'a' is the zero vector; recalibrate")
    return CalibrationFile(t=values["t"], a=values["a"], gamma_reference=float(g_ref))


def read_sphere_artifact(path: str | os.PathLike[str]) -> SphereArtifact:
    """Read a one-row ``cx,cy,cz,radius[,u_center,u_radius]`` file into a SphereArtifact.

    ``u_center`` is the standard uncertainty of each centre coordinate and ``u_radius`` that
    of the certified radius [mm]; missing columns mean 0 (taken as exact).
    """
    what = "sphere artifact"
    frame = read_table(path, SPHERE_COLUMNS, what=what)
    if len(frame) != 1:
        raise InputError(
            f"{what} file {Path(path)} has {len(frame)} data rows; give one row "
            "cx,cy,cz,radius[,u_center,u_radius] for the sphere"
        )
    row = frame.iloc[0]
    present = [c for c in SPHERE_COVARIANCE_COLUMNS if c in frame.columns]
    if present and len(present) != len(SPHERE_COVARIANCE_COLUMNS):
        missing = next(c for c in SPHERE_COVARIANCE_COLUMNS if c not in frame.columns)
        raise InputError(
            f"{what} file {Path(path)} has some covariance columns but not {missing!r}; give "
            "all nine cov_* columns (as honed probe localize --sphere-radius writes them) or none"
        )
    covariance = cross = None
    if present:
        v = [float(row[c]) for c in SPHERE_COVARIANCE_COLUMNS]
        covariance = np.array([[v[0], v[1], v[2]], [v[1], v[3], v[4]], [v[2], v[4], v[5]]])
        cross = np.array(v[6:9])
    try:
        return make_sphere_artifact(
            [float(row["cx"]), float(row["cy"]), float(row["cz"])],
            float(row["radius"]),
            center_stderr=float(row["u_center"]) if "u_center" in frame.columns else 0.0,
            center_covariance=covariance,
            radius_stderr=float(row["u_radius"]) if "u_radius" in frame.columns else 0.0,
            center_radius_covariance=cross,
        )
    except InputError as exc:
        raise InputError(f"{what} file {Path(path)}, row 2: {exc}") from None


def write_sphere_artifact(
    path: str | os.PathLike[str], sphere: SphereArtifact, *, covariance: bool | None = None
) -> Path:
    """Write ``cx,cy,cz,radius,u_center,u_radius`` (atomic; u_center is the largest of the
    three coordinate uncertainties, so a reader of these columns alone never understates it).

    With ``covariance`` (default: when the centre's covariance is not ``u²·I`` or it is
    correlated with the radius) the nine :data:`SPHERE_COVARIANCE_COLUMNS` follow, and
    :func:`read_sphere_artifact` restores the covariances exactly from them.
    """
    c = sphere.center
    data: dict[str, list[float]] = {
        "cx": [c[0]],
        "cy": [c[1]],
        "cz": [c[2]],
        "radius": [sphere.radius],
        "u_center": [float(np.max(sphere.center_stderr))],
        "u_radius": [sphere.radius_stderr],
    }
    C = np.asarray(sphere.center_covariance, dtype=float)
    x = np.asarray(sphere.center_radius_covariance, dtype=float)
    if covariance is None:
        covariance = bool(
            np.any(x != 0) or np.any(C != np.diag(np.full(3, float(np.max(np.diag(C))))))
        )
    if covariance:
        values = [C[0, 0], C[0, 1], C[0, 2], C[1, 1], C[1, 2], C[2, 2], x[0], x[1], x[2]]
        data.update({k: [float(v)] for k, v in zip(SPHERE_COVARIANCE_COLUMNS, values, strict=True)})
    return write_table(path, pd.DataFrame(data), float_format="%.17g")


def read_sphere_measurements(path: str | os.PathLike[str]) -> Measurements:
    """Read ``qx,qy,qz,gamma`` readings taken on a sphere (a ``facet`` column is ignored).

    The readings keep the file's order, so a reading's 1-based position is its data row
    (the ``index`` of a calibration's ``outliers``).
    """
    what = "sphere readings"
    frame = read_table(path, SPHERE_READING_COLUMNS, what=what)
    try:
        return make_measurements(
            np.zeros(len(frame), dtype=np.int64),
            frame[["qx", "qy", "qz"]].to_numpy(dtype=float),
            frame["gamma"].to_numpy(dtype=float),
        )
    except InputError as exc:
        raise _prefixed(path, what, exc) from None


def _header(path: str | os.PathLike[str], what: str) -> list[str]:
    file = Path(path)
    if not file.exists():
        raise InputError(f"{what} file {file} does not exist; check the path")
    if file.is_dir():
        raise InputError(f"{what} path {file} is a folder; give a CSV file")
    with file.open(encoding="utf-8", errors="replace") as handle:
        first = handle.readline()
    return [name.strip().lstrip("\ufeff") for name in first.split(",")]


def read_probe_artifact(path: str | os.PathLike[str]) -> Artifact | SphereArtifact:
    """Read an artifact file of either kind, told apart by its header.

    ``cx,cy,cz,radius,...`` is a reference sphere (:func:`read_sphere_artifact`);
    ``facet,nx,ny,nz,d,...`` a polyhedron (:func:`read_artifact`).  This is what
    ``honed probe calibrate --artifact FILE`` calls before choosing the calibration.
    """
    header = _header(path, "artifact")
    if {"cx", "cy", "cz", "radius"} <= set(header):
        return read_sphere_artifact(path)
    if "facet" in header or not header or header == [""]:
        return read_artifact(path)
    raise InputError(
        f"artifact file {Path(path)} is neither a polyhedron (header facet,nx,ny,nz,d) nor a "
        f"sphere (header cx,cy,cz,radius); its header is {','.join(header)[:80]!r}"
    )


def read_gauge_blocks(path: str | os.PathLike[str]) -> list[GaugeBlock]:
    """Read ``top,base,length`` rows: gauge block facets for the unknown-plane calibration."""
    what = "gauge blocks"
    frame = read_table(path, GAUGE_BLOCK_COLUMNS, what=what)
    blocks = []
    for k in range(len(frame)):
        try:
            blocks.append(
                make_gauge_block(
                    int(frame["top"].iloc[k]),
                    int(frame["base"].iloc[k]),
                    float(frame["length"].iloc[k]),
                )
            )
        except InputError as exc:
            raise InputError(f"{what} file {Path(path)}, row {k + 2}: {exc}") from None
    return blocks


def read_plane_reference(path: str | os.PathLike[str]) -> Artifact | list[GaugeBlock]:
    """The ``--reference`` of an unknown-plane calibration: known facets or gauge blocks.

    A ``facet,nx,ny,nz,d`` file lists facets whose planes are known (a touch-probed flat,
    say); a ``top,base,length`` file lists gauge blocks.
    """
    header = _header(path, "plane reference")
    if {"top", "base", "length"} <= set(header):
        return read_gauge_blocks(path)
    if "facet" in header:
        return read_artifact(path)
    raise InputError(
        f"plane reference file {Path(path)} must be known facets (header facet,nx,ny,nz,d) or "
        f"gauge blocks (header top,base,length); its header is {','.join(header)[:80]!r}"
    )
