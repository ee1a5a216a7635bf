"""honed.workloads: the edge-profile file reader of the batch (fast path and fallback)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from honed.errors import InputError
from honed.io import Column, read_table
from honed.workloads import _plain_numeric_xz, _read_profile


def test_fast_reader_gives_read_table_numbers(tmp_path: Path) -> None:
    path = tmp_path / "p.csv"
    rng = np.random.default_rng(0)
    z = rng.normal(size=20)
    x = np.arange(20) * 0.5
    rows = "\n".join(f"{float(b)!r}, 7,{float(a)!r}" for a, b in zip(x, z, strict=True))
    path.write_text(f"z, id,x\n{rows}\n")
    fast = _plain_numeric_xz(path)
    assert fast is not None
    frame = read_table(path, [Column("x"), Column("z", "float_or_empty")])
    np.testing.assert_array_equal(fast[0], frame["x"].to_numpy())
    np.testing.assert_array_equal(fast[1], frame["z"].to_numpy())
    profile = _read_profile(path, units="mm")
    np.testing.assert_allclose(profile.x, x * 1000.0, rtol=1e-15)


@pytest.mark.parametrize(
    "text",
    [
        "x,z\n0,1\n1,\n2,3\n",  # a dropout: read_table makes it NaN
        "x,z\n0,1\n1,nan\n2,3\n",
        "x,z\n0,1\n1,a\n2,3\n",
        "x,z,z\n0,1,1\n1,2,2\n2,3,3\n",
        '"x","z"\n0,1\n1,2\n2,3\n',
        "x,z\n0,1\n1,2\n",
        "x,y\n0,1\n1,2\n2,3\n",
        "",
    ],
)
def test_fast_reader_leaves_everything_else_to_read_table(tmp_path: Path, text: str) -> None:
    path = tmp_path / "p.csv"
    path.write_text(text)
    assert _plain_numeric_xz(path) is None


def test_dropouts_and_bad_cells_go_through_read_table(tmp_path: Path) -> None:
    path = tmp_path / "p.csv"
    path.write_text("x,z\n0,1\n1,\n2,3\n3,4\n")
    profile = _read_profile(path, units="um")
    assert np.isnan(profile.z[1]) and profile.n_points == 4
    path.write_text("x,z\n0,1\n1,a\n2,3\n")
    with pytest.raises(InputError, match=r"p.csv, row 3: column 'z' has 'a', not a number"):
        _read_profile(path, units="um")


def test_design_grid_matches_the_one_parameter_sweeps() -> None:
    from honed.probe.design import sweep_design
    from honed.workloads import sweep_design_grid

    grid = sweep_design_grid(
        alpha_deg=[30.0, 60.0], gamma_offset=[0.0, 5.0], gamma_range=[2.0, 4.0],
        points_per_facet=[4, 16],
    )  # fmt: skip
    assert grid.point_uncertainty.shape == (2, 2, 2, 2)
    assert grid.working_range == 4.0
    for i, alpha in enumerate([30.0, 60.0]):
        sweep = sweep_design(
            "points_per_facet", [4, 16], alpha_deg=alpha, gamma_offset=5.0, gamma_range=2.0,
            working_range=4.0,
        )  # fmt: skip
        np.testing.assert_array_equal(grid.point_uncertainty[i, 1, 0], sweep.point_uncertainty)
        np.testing.assert_array_equal(grid.condition_number[i, 1, 0], sweep.condition_number)
    best = np.unravel_index(np.argmin(grid.point_uncertainty), grid.point_uncertainty.shape)
    assert grid.best["point_uncertainty"] == grid.point_uncertainty[best]
    assert grid.best["points_per_facet"] == 16.0  # more readings always help
    assert grid.to_dict()["units"]["point_uncertainty"] == "mm"


def test_design_grid_errors() -> None:
    from honed.workloads import sweep_design_grid

    with pytest.raises(InputError, match=r"alpha_deg must be a non-empty list of values; got \[\]"):
        sweep_design_grid(alpha_deg=[])
    with pytest.raises(InputError, match="gamma_range"):
        sweep_design_grid(alpha_deg=[60.0], gamma_range=[-1.0], working_range=4.0)
