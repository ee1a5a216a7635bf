"""honed.parallel on a real Dask cluster: worker processes on loopback, started by the test.

One ``LocalCluster`` (2 worker processes, 1 thread each, 127.0.0.1, no dashboard) serves the
module; the tests reach it through its ``tcp://`` address, as a user would reach an existing
cluster.  Checks: results bit-for-bit equal to the in-process run whatever the grouping of
blocks into tasks, a killed worker is survived (Dask reschedules its task), and a corrupt file
in a batch is reported by name while the rest completes.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from functools import partial
from pathlib import Path

import numpy as np
import pytest

from honed.errors import InputError
from honed.io import Column, read_table
from honed.parallel import ItemFailure, iter_items, map_chunks, map_items, stack_chunks

# every test here runs on a real local Dask cluster (seconds to start): make test, not make check
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def address() -> Iterator[str]:
    import distributed

    cluster = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},  # no fixed port 8787
        silence_logs=logging.ERROR,
    )
    try:
        yield cluster.scheduler_address
    finally:
        cluster.close()


def _draw(n: int, seed: np.random.SeedSequence) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 3))
    # a little linear algebra, as the Monte Carlo workloads do
    g = np.einsum("ni,nj->nij", x, x) + np.eye(3)
    return x, np.linalg.solve(g, x[..., None])[..., 0]


def _die_once(marker: str, n: int, seed: np.random.SeedSequence) -> tuple[np.ndarray, np.ndarray]:
    if seed.spawn_key[-1] == 2 and not os.path.exists(marker):
        Path(marker).touch()
        os._exit(1)  # the worker process dies in the middle of the batch
    return _draw(n, seed)


def _mean_height(path: Path) -> float:
    frame = read_table(path, [Column("x"), Column("z")], what="edge profile")
    return float(frame["z"].mean())


@pytest.mark.parametrize("blocks_per_task", [None, 1, 7])
def test_cluster_results_equal_in_process_bit_for_bit(
    address: str, blocks_per_task: int | None
) -> None:
    local = stack_chunks(map_chunks(_draw, 20_001, block_size=1000, seed=42))
    remote = stack_chunks(
        map_chunks(
            _draw,
            20_001,
            block_size=1000,
            seed=42,
            scheduler=address,
            blocks_per_task=blocks_per_task,
        )
    )
    for a, b in zip(local, remote, strict=True):
        assert a.tobytes() == b.tobytes()


def test_cluster_progress_counts_every_item(address: str) -> None:
    done: list[int] = []
    map_chunks(_draw, 5000, block_size=512, seed=1, scheduler=address, progress=done.append)
    assert sum(done) == 5000


def _environment(name: str) -> str | None:
    if name == "profiler":
        import dask

        return str(dask.config.get("distributed.worker.profile.enabled"))
    return os.environ.get(name)


def test_local_scheduler_starts_and_stops_its_own_cluster() -> None:
    from honed.parallel import open_scheduler

    local = stack_chunks(map_chunks(_draw, 3000, block_size=700, seed=9))
    with open_scheduler("local:1") as executor:
        assert executor.is_dask and executor.slots == 1
        remote = stack_chunks(map_chunks(_draw, 3000, block_size=700, seed=9, scheduler=executor))
        # Dask's MALLOC_TRIM_THRESHOLD_ halves numpy-heavy work; one BLAS thread per worker
        # and the statistical profiler (it takes the GIL every 10 ms) is off
        env = map_items(_environment, ["MALLOC_TRIM_THRESHOLD_", "OPENBLAS_NUM_THREADS", "profiler"],
                        scheduler=executor)  # fmt: skip
        assert env == [os.environ.get("MALLOC_TRIM_THRESHOLD_"), "1", "False"]
        client = executor._client
    assert client.status == "closed"
    for a, b in zip(local, remote, strict=True):
        assert a.tobytes() == b.tobytes()


def test_killed_worker_is_survived(address: str, tmp_path: Path) -> None:
    marker = tmp_path / "killed"
    expected = stack_chunks(map_chunks(_draw, 6000, block_size=1000, seed=3))
    got = stack_chunks(
        map_chunks(
            partial(_die_once, str(marker)),
            6000,
            block_size=1000,
            seed=3,
            scheduler=address,
            blocks_per_task=1,
        )
    )
    assert marker.exists()  # a worker really died
    for a, b in zip(expected, got, strict=True):
        assert a.tobytes() == b.tobytes()


def _write_profiles(folder: Path, count: int) -> list[Path]:
    paths = []
    for i in range(count):
        path = folder / f"edge_{i:02d}.csv"
        z = np.linspace(0.0, 1.0, 5) + i
        rows = "\n".join(f"{x:.1f},{v:.3f}" for x, v in zip(range(5), z, strict=True))
        path.write_text(f"x,z\n{rows}\n")
        paths.append(path)
    return paths


def test_corrupt_file_is_reported_by_name_and_the_rest_completes(
    address: str, tmp_path: Path
) -> None:
    paths = _write_profiles(tmp_path, 12)
    corrupt = paths[5]
    corrupt.write_text("x,z\n0,1.0\n1,oops\n")
    out = map_items(_mean_height, paths, scheduler=address, on_error="record", batch_size=3)
    failures = [r for r in out if isinstance(r, ItemFailure)]
    assert len(failures) == 1
    assert failures[0].item == corrupt
    assert "edge_05.csv" in failures[0].error and "row 3" in failures[0].error
    for i, value in enumerate(out):
        if i != 5:
            assert value == pytest.approx(i + 0.5, abs=1e-12)


def test_corrupt_file_raises_with_its_name_by_default(address: str, tmp_path: Path) -> None:
    paths = _write_profiles(tmp_path, 4)
    paths[2].write_text("x,z\n")
    with pytest.raises(InputError, match="edge_02.csv"):
        map_items(_mean_height, paths, scheduler=address)


def test_streamed_items_arrive_once_each(address: str, tmp_path: Path) -> None:
    paths = _write_profiles(tmp_path, 9)
    seen = sorted(index for index, _ in iter_items(_mean_height, paths, scheduler=address))
    assert seen == list(range(9))


# ------------------------------------------------------------------ workloads on the cluster


def test_edge_radius_file_batch_on_the_cluster_equals_in_process(
    address: str, tmp_path: Path
) -> None:
    from honed.workflows.edge import radius
    from tests.conftest import write_edge_profiles

    paths = write_edge_profiles(tmp_path / "scans", [12.0, 24.0, 36.0, 48.0, 60.0])
    paths[3].write_text("x,z\n0,1\n1,2\n2,broken\n")
    here = radius([tmp_path / "scans"], out=tmp_path / "here.jsonl")
    there = radius([tmp_path / "scans"], out=tmp_path / "there.jsonl", scheduler=address)
    assert there.records == here.records  # every float equal
    assert [f for f, _ in there.failures] == [str(paths[3])]
    assert "edge_03.csv" in there.failures[0][1]


def test_probe_monte_carlo_on_the_cluster_equals_in_process(address: str) -> None:
    from honed.probe.simulate import simulate_experiment
    from honed.probe.uncertainty import plan_monte_carlo, run_monte_carlo

    experiment = simulate_experiment(seed=0)
    plan = plan_monte_carlo(
        experiment.measurements_calibration,
        experiment.localization_calibration.artifact,
        sigma_gamma=2e-3,
        sigma_quill=1e-3,
    )
    here = run_monte_carlo(plan, trials=30_000, seed=5, chunk_size=4000)
    there = run_monte_carlo(plan, trials=30_000, seed=5, chunk_size=4000, scheduler=address)
    assert there.samples.tobytes() == here.samples.tobytes()
    assert there.to_dict() == here.to_dict()


def test_desirability_robustness_on_the_cluster_equals_in_process(address: str) -> None:
    from honed.doe.desirability import DesirabilityGoal
    from honed.doe.robustness import evaluate_robustness, response_from_equation

    goal = DesirabilityGoal(goal="maximize", low=5.0, high=20.0)
    response = response_from_equation(
        {(0, 0): 14.39, (1, 0): -0.2039, (0, 1): -30.92, (1, 1): 0.5473},
        goal,
        name="T",
        factor_names=["v", "f"],
    )
    kwargs = {"setting_sd": {"v": 0.5, "f": 0.005}, "trials": 50_000, "rng": 8}
    here = evaluate_robustness([response], {"v": 10.0, "f": 0.04}, **kwargs)
    there = evaluate_robustness([response], {"v": 10.0, "f": 0.04}, scheduler=address, **kwargs)
    assert here.overall_samples.tobytes() == there.overall_samples.tobytes()
    assert here.to_dict() == there.to_dict()


def test_probe_design_grid_on_the_cluster_equals_in_process(address: str) -> None:
    from honed.workflows.probe import design_grid as sweep_design_grid

    axes = {
        "alpha_deg": [20.0, 45.0, 70.0],
        "gamma_offset": [0.0, 2.0],
        "points_per_facet": [6, 12],
    }
    here = sweep_design_grid(**axes)
    there = sweep_design_grid(**axes, scheduler=address)
    assert here.to_dict() == there.to_dict()
    assert here.point_uncertainty.tobytes() == there.point_uncertainty.tobytes()


def test_a_script_without_main_guard_can_start_a_local_cluster(tmp_path: Path) -> None:
    # workers do not re-run the script (it would start clusters recursively)
    script = tmp_path / "batch.py"
    script.write_text(
        "import numpy as np\n"
        "from honed.parallel import map_chunks, stack_chunks\n"
        "def draw(n, s):\n"
        "    return np.random.default_rng(s).normal(size=n)\n"
        "print('script body', __name__)\n"
        "x = stack_chunks(map_chunks(draw, 500, block_size=100, seed=1, scheduler='local:1'))\n"
        "y = stack_chunks(map_chunks(draw, 500, block_size=100, seed=1))\n"
        "print('equal', bool((x == y).all()))\n"
    )
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == ["script body __main__", "equal True"]


def test_tasks_of_several_fit_groups_give_the_in_process_results(
    address: str, tmp_path: Path
) -> None:
    from honed.workflows.edge import FIT_GROUP, measure_files, radius
    from tests.conftest import write_edge_profiles

    paths = write_edge_profiles(tmp_path, [15.0 + (i % 40) for i in range(2 * FIT_GROUP + 3)])
    here = radius(paths)  # one fit group per task
    tasks = iter_items(
        partial(measure_files), paths, scheduler=address, batch_size=2 * FIT_GROUP, batched=True
    )
    there = {index: value for index, value in tasks}
    assert len(here.records) == len(paths)
    assert [there[i][0].record for i in range(len(paths))] == here.records
