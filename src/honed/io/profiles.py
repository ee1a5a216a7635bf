"""Edge profiles from files: CSV (``x,z``), X3P and instrument formats; many files at once."""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from honed.edge.profile import Profile, Surface, extract_edge_profiles, make_profile
from honed.errors import InputError
from honed.io.tables import Column, read_table

__all__ = [
    "PROFILE_SUFFIXES",
    "read_profile_file",
    "read_profiles",
    "write_profile_csv",
]

PROFILE_SUFFIXES = (".csv", ".x3p")


def read_profile_file(path: str | os.PathLike[str], *, units: str = "um") -> Profile | Surface:
    """Read one file: CSV ``x,z`` (``units``; empty z = dropout), X3P, or an instrument format.

    Raises
    ------
    InputError
        Any problem with the file (see :func:`honed.io.tables.read_table`,
        :func:`honed.io.x3p.read_x3p`, :func:`honed.edge.profile.make_profile`).
    """
    file = Path(path)
    suffix = file.suffix.lower()
    if suffix == ".x3p":
        from honed.io.x3p import read_x3p

        return read_x3p(file)
    if suffix in (".csv", ".txt"):
        frame = read_table(
            file, [Column("x"), Column("z", "float_or_empty")], what="edge profile", min_rows=1
        )
        x = frame["x"].to_numpy(dtype=float)
        z = frame["z"].to_numpy(dtype=float)
        try:
            return make_profile(x, z, units=units, source=file.name)
        except InputError as exc:
            raise InputError(f"edge profile file {file}: {exc}") from None
    if not file.exists():
        raise InputError(f"profile file {file} does not exist; check the path")
    from honed.io.formats import read_with_backend

    return read_with_backend(file)


def read_profiles(
    paths: Iterable[str | os.PathLike[str]],
    *,
    units: str = "um",
    positions_um: Sequence[float] = (0.0,),
    half_length_um: float | None = None,
) -> list[Profile]:
    """Read profile files; areal scans give one cross-section per position along the edge."""
    out: list[Profile] = []
    for path in paths:
        data = read_profile_file(path, units=units)
        if isinstance(data, Surface):
            out.extend(
                extract_edge_profiles(
                    data, positions_um=np.asarray(positions_um), half_length_um=half_length_um
                )
            )
        else:
            out.append(data)
    return out


def write_profile_csv(path: str | os.PathLike[str], profile: Profile) -> Path:
    """Write a profile as CSV ``x,z`` in µm (dropouts as empty cells), atomically."""
    from honed.io.tables import write_table

    return write_table(path, {"x": profile.x, "z": profile.z})
