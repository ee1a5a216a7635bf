"""Batch workloads of the science modules, run on :mod:`honed.parallel`.

Each function here wraps one module's unit of work (a pure function of its inputs, a size and a
:class:`numpy.random.SeedSequence`) so that it runs in process or on a Dask cluster with the
same result:

- :func:`run_probe_monte_carlo` -- the Monte Carlo of a PLT probe calibration
  (:func:`honed.probe.uncertainty.simulate_trials` over the block grid of
  :func:`honed.probe.uncertainty.plan_chunks`), bit-for-bit equal to
  :func:`honed.probe.uncertainty.run_monte_carlo` for the same seed and chunk size.

- :func:`edge_radius_records` -- read and measure a batch of edge-profile files, one record or
  exception per file (the batched unit of ``honed edge radius`` over folders; streaming,
  resume and the file lists are in :mod:`honed.cli._batch`).

Desirability robustness takes ``scheduler=`` directly
(:func:`honed.doe.robustness.evaluate_robustness`).  This module is light to import (the
workers of a Dask cluster import it), so it loads the science and file modules lazily.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path
from typing import Any

from honed.errors import HonedError, HonedWarning, InputError
from honed.parallel import map_chunks, stack_chunks

__all__ = ["EDGE_RADIUS_FIELDS", "edge_radius_records", "run_probe_monte_carlo"]

#: Per-file fields of ``honed edge radius`` (DESIGN.md "JSON keys"), in CSV column order.
EDGE_RADIUS_FIELDS = (
    "radius_um",
    "radius_stderr_um",
    "wedge_angle_deg",
    "delta_r_um",
    "s_gamma_um",
    "s_alpha_um",
    "k_factor",
    "fit_rms_um",
    "n_points",
    "converged",
    "warnings",
)


def run_probe_monte_carlo(
    plan: Any,
    *,
    trials: int = 100_000,
    seed: int | None = None,
    chunk_size: int = 50_000,
    coverage: float = 0.95,
    scheduler: Any = None,
    progress: Callable[[int], None] | None = None,
) -> Any:
    """Run the probe-calibration Monte Carlo of ``plan`` on :mod:`honed.parallel`.

    Parameters
    ----------
    plan : honed.probe.uncertainty.MonteCarloPlan
        From :func:`honed.probe.uncertainty.plan_monte_carlo`.
    trials : int
        Number of trials M (≥ 2).
    seed : int, optional
        Root seed; with ``chunk_size`` it fixes the result on any scheduler.
    chunk_size : int
        Trials per seeded block (the logical grid; about 1 kB of memory per trial).
    coverage : float
        Coverage probability of the reported interval.
    scheduler : str, Executor or None
        ``None`` in process; ``"local:N"`` or ``"tcp://HOST:PORT"`` on Dask.
    progress : callable, optional
        Called with the number of trials finished per task.

    Returns
    -------
    honed.probe.uncertainty.MonteCarloResult

    Raises
    ------
    InputError
        Fewer than 2 trials, a coverage outside (0, 1), or a scheduler problem.
    """
    from honed.probe.uncertainty import simulate_trials, summarize_trials

    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 2:
        raise InputError(f"trials must be at least 2; got {trials!r}")
    if not 0.0 < coverage < 1.0:
        raise InputError(f"coverage must be between 0 and 1; got {coverage!r}")
    samples = stack_chunks(
        map_chunks(
            partial(simulate_trials, plan),
            trials,
            block_size=chunk_size,
            seed=seed,
            scheduler=scheduler,
            progress=progress,
        )
    )
    return summarize_trials(
        samples,
        method=plan.method,
        coverage=coverage,
        deviates_per_trial=plan.deviates_per_trial,
        seed=seed,
    )


def _plain_numeric_xz(path: Path) -> tuple[Any, Any] | None:
    """x, z of a plain numeric CSV (header, then numbers only), or None to use read_table.

    The fast path of a batch: ``numpy.loadtxt`` takes a strict subset of what
    :func:`honed.io.read_table` accepts (each of x and z named once in the header, every cell a
    finite number, at least 3 rows).  Anything else -- dropouts, text, NaN, repeated columns --
    returns None and goes through ``read_table``, which gives the one checked reading and its
    messages.  For valid files both give the same numbers.
    """
    import numpy as np

    try:
        with path.open(encoding="utf-8", newline="") as handle:
            header = [name.strip() for name in handle.readline().split(",")]
            if header.count("x") != 1 or header.count("z") != 1 or '"' in "".join(header):
                return None
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # "input contained no data"
                data = np.loadtxt(
                    handle,
                    delimiter=",",
                    usecols=(header.index("x"), header.index("z")),
                    comments=None,
                    ndmin=2,
                )
    except (OSError, ValueError, UnicodeDecodeError, IndexError):
        return None
    if data.shape[0] < 3 or not np.all(np.isfinite(data)):
        return None
    return data[:, 0].copy(), data[:, 1].copy()


def _read_profile(path: Path, *, units: str) -> Any:
    from honed.edge.profile import make_profile

    fast = _plain_numeric_xz(path)
    if fast is not None:
        return make_profile(fast[0], fast[1], units=units, source=path.name)
    from honed.io import Column, read_table

    frame = read_table(
        path,
        [Column("x", unit=units), Column("z", "float_or_empty", unit=units)],
        what="edge profile",
        min_rows=3,
    )
    return make_profile(frame["x"].to_numpy(), frame["z"].to_numpy(), units=units, source=path.name)


def _read_profile_any(path: Path, *, units: str) -> Any:
    """An edge profile from CSV (x,z) or X3P (when :mod:`honed.io.x3p` is available)."""
    if path.suffix.lower() == ".x3p":
        try:
            x3p = importlib.import_module("honed.io.x3p")
        except ImportError:
            raise InputError(
                f"{path}: reading X3P files needs honed.io.x3p, which this installation lacks; "
                f"export the profile as CSV (x,z)"
            ) from None
        reader = getattr(x3p, "read_profile", None) or getattr(x3p, "read_x3p_profile", None)
        if reader is None:
            raise InputError(f"{path}: honed.io.x3p has no profile reader; export it as CSV")
        return reader(path)
    return _read_profile(path, units=units)


def _radius_record(path: Path, result: Any) -> dict[str, Any]:
    values = result.to_dict()
    record: dict[str, Any] = {"file": str(path)}
    record.update({name: values.get(name) for name in EDGE_RADIUS_FIELDS})
    record["units"] = values.get(
        "units",
        {"radius_um": "um", "wedge_angle_deg": "deg", "fit_rms_um": "um", "k_factor": "1"},
    )
    return record


def edge_radius_records(
    paths: Sequence[Path],
    *,
    units: str = "um",
    method: str = "global",
    residual: str = "vertical",
    rake_side: str = "left",
) -> list[dict[str, Any] | BaseException]:
    """Read and measure a batch of profile files; one record (or exception) per file.

    The readable profiles are fitted together (:func:`honed.edge.radius.measure_edge_radii`,
    vectorized); when that fails because one profile has no edge, the batch is refitted file
    by file so only the bad file fails.  Warnings go into each record's ``warnings``.
    """
    from honed.edge.radius import measure_edge_radii, measure_edge_radius

    out: list[dict[str, Any] | BaseException | None] = [None] * len(paths)
    profiles: list[tuple[int, Any]] = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)
        for i, path in enumerate(paths):
            try:
                profiles.append((i, _read_profile_any(Path(path), units=units)))
            except Exception as exc:
                out[i] = exc
        options: dict[str, Any] = {"method": method, "residual": residual, "rake_side": rake_side}
        try:
            fitted = measure_edge_radii([p for _, p in profiles], **options)
            for (i, _), result in zip(profiles, fitted, strict=True):
                out[i] = _radius_record(Path(paths[i]), result)
        except Exception:  # one profile spoilt the vectorized fit: refit one by one
            for i, profile in profiles:
                try:
                    out[i] = _radius_record(Path(paths[i]), measure_edge_radius(profile, **options))
                except Exception as exc:
                    out[i] = exc
    return [r if r is not None else HonedError("not measured") for r in out]
