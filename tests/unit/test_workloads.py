"""honed.workloads: probe Monte Carlo on the parallel layer and the edge-profile file reader."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from honed.errors import InputError
from honed.io import Column, read_table
from honed.probe.simulate import simulate_experiment
from honed.probe.uncertainty import plan_monte_carlo, run_monte_carlo
from honed.workloads import _plain_numeric_xz, _read_profile, run_probe_monte_carlo


@pytest.fixture(scope="module")
def plan() -> object:
    experiment = simulate_experiment(seed=1)
    return plan_monte_carlo(
        experiment.measurements_calibration,
        experiment.localization_calibration.artifact,
        sigma_gamma=2e-3,
        sigma_quill=5e-4,
    )


def test_probe_monte_carlo_equals_run_monte_carlo(plan: object) -> None:
    reference = run_monte_carlo(plan, trials=12_345, seed=9, chunk_size=1000)  # type: ignore[arg-type]
    done: list[int] = []
    ours = run_probe_monte_carlo(plan, trials=12_345, seed=9, chunk_size=1000, progress=done.append)
    assert ours.samples.tobytes() == reference.samples.tobytes()
    assert ours.to_dict() == reference.to_dict()
    assert sum(done) == 12_345


def test_probe_monte_carlo_errors(plan: object) -> None:
    with pytest.raises(InputError, match="trials must be at least 2; got 1"):
        run_probe_monte_carlo(plan, trials=1)
    with pytest.raises(InputError, match="coverage must be between 0 and 1; got 1.5"):
        run_probe_monte_carlo(plan, trials=10, coverage=1.5)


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
