"""honed.io.edge: radii and forces CSV tables."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from honed.errors import InputError
from honed.io.edge import read_forces, read_radii, write_forces, write_radii


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


RADII = "insert,edge,position,radius_um\nA1,1,0.7,40.5\nA1,2,0.7,41.0\nA2,1,0.7,39.0\n"
FORCES = (
    "material,edge_radius_um,h_mm,fc_n_per_mm,ft_n_per_mm\n"
    "zinc,36,0.05,30,12\nzinc,36,0.1,52,19\nzinc,86,0.05,33,16\n"
)


def test_radii_round_trip(tmp_path: Path) -> None:
    table = read_radii(_write(tmp_path / "r.csv", RADII))
    assert table.insert.tolist() == ["A1", "A1", "A2"]
    assert table.edge.dtype.kind == "U" and table.corner is None and table.set is None
    np.testing.assert_allclose(table.radius_um, [40.5, 41.0, 39.0])
    out = write_radii(tmp_path / "o.csv", table)
    again = read_radii(out)
    np.testing.assert_array_equal(again.position, table.position)
    assert len(again) == 3
    sub = again.select(np.array([True, False, True]))
    assert sub.insert.tolist() == ["A1", "A2"]


def test_radii_optional_columns_and_extra_columns(tmp_path: Path) -> None:
    text = "set,insert,edge,position,radius_um,corner,note\n" + "\n".join(
        f"A,A1,1,{p},40,c{k},x" for k, p in enumerate((-60, 0, 60))
    )
    table = read_radii(_write(tmp_path / "r.csv", text))
    assert table.set is not None and table.corner is not None
    assert table.corner.tolist() == ["c0", "c1", "c2"]


def test_forces_round_trip(tmp_path: Path) -> None:
    table = read_forces(_write(tmp_path / "f.csv", FORCES))
    assert table.material.tolist() == ["zinc"] * 3
    data = {
        "material": table.material,
        "edge_radius_um": table.edge_radius_um,
        "h_mm": table.h_mm,
        "fc_n_per_mm": table.fc_n_per_mm,
        "ft_n_per_mm": table.ft_n_per_mm,
    }
    again = read_forces(write_forces(tmp_path / "o.csv", data))
    np.testing.assert_array_equal(again.ft_n_per_mm, table.ft_n_per_mm)


def test_radii_errors(tmp_path: Path) -> None:
    with pytest.raises(
        InputError, match="has no column 'radius_um' \\(did you mean 'radius'\\?\\)"
    ):
        read_radii(_write(tmp_path / "a.csv", RADII.replace("radius_um", "radius")))
    with pytest.raises(
        InputError, match="row 3: radius_um = 0.041 is outside 0.1-2000 µm; the values look like mm"
    ):
        read_radii(_write(tmp_path / "b.csv", RADII.replace("41.0", "0.041")))
    with pytest.raises(InputError, match="row 2: radius_um = 40500 is outside .* check the units"):
        read_radii(_write(tmp_path / "c.csv", RADII.replace("40.5", "40500")))
    with pytest.raises(InputError, match="row 2: column 'position' has 'centre', not a number"):
        read_radii(_write(tmp_path / "d.csv", RADII.replace("A1,1,0.7", "A1,1,centre", 1)))
    with pytest.raises(InputError, match="has 1 data row\\(s\\); need at least 3"):
        read_radii(_write(tmp_path / "e.csv", "insert,edge,position,radius_um\nA,1,0,40\n"))
    with pytest.raises(InputError, match="is empty"):
        read_radii(_write(tmp_path / "f.csv", ""))
    with pytest.raises(InputError, match="row 3: column 'edge' is empty"):
        read_radii(_write(tmp_path / "g.csv", RADII.replace("A1,2,", "A1,,")))


def test_forces_errors(tmp_path: Path) -> None:
    with pytest.raises(
        InputError, match="row 2: h_mm = 50 is not an uncut chip thickness .* look like µm"
    ):
        read_forces(_write(tmp_path / "a.csv", FORCES.replace("36,0.05", "36,50", 1)))
    with pytest.raises(
        InputError, match="row 2: h_mm = -0.05 is not an uncut chip thickness between 0 and 5 mm$"
    ):
        read_forces(_write(tmp_path / "b.csv", FORCES.replace("36,0.05", "36,-0.05", 1)))
    with pytest.raises(InputError, match="edge_radius_um = 0.036 is outside"):
        read_forces(_write(tmp_path / "c.csv", FORCES.replace("zinc,36,0.05", "zinc,0.036,0.05")))
    with pytest.raises(InputError, match="has no column 'ft_n_per_mm'"):
        read_forces(_write(tmp_path / "d.csv", FORCES.replace("ft_n_per_mm", "ft")))
    with pytest.raises(InputError, match="forces table lacks the column\\(s\\) h_mm"):
        write_forces(
            tmp_path / "e.csv",
            {"material": [], "edge_radius_um": [], "fc_n_per_mm": [], "ft_n_per_mm": []},
        )
