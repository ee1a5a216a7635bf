"""``honed probe design-grid``: the artifact and measurement-plan design over a full grid.

Registered in :mod:`honed.cli.probe` by ``app.command("design-grid")(probe_grid.design_grid)``.
Runs :func:`honed.workloads.sweep_design_grid` (one design per item on :mod:`honed.parallel`,
in process or on Dask with ``--scheduler``), prints the best designs and writes the whole grid
as CSV with ``--out``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from honed.cli._common import JsonOption, QuietOption, SchedulerOption, emit, progress_callback
from honed.errors import InputError

__all__ = ["design_grid", "parse_values"]

#: Designs shown in the text output.
TOP = 10


def parse_values(text: str, *, name: str, integer: bool = False) -> list[float]:
    """``"20:80:10"`` (start:stop:step, stop included) or ``"4,8,16"`` -> list of numbers."""
    parts = [p.strip() for p in text.split(",") if p.strip()]
    values: list[float] = []
    try:
        for part in parts:
            if ":" in part:
                pieces = [float(p) for p in part.split(":")]
                if len(pieces) != 3 or pieces[2] <= 0 or pieces[1] < pieces[0]:
                    raise ValueError
                start, stop, step = pieces
                count = int(np.floor((stop - start) / step + 1e-9)) + 1
                values.extend(start + step * i for i in range(count))
            else:
                values.append(float(part))
    except ValueError:
        values = []
    if not values or (integer and any(v != int(v) or v < 1 for v in values)):
        kind = "positive whole numbers" if integer else "numbers"
        raise InputError(
            f"{name} must be comma-separated {kind} or START:STOP:STEP such as "
            f"{'4,8,16' if integer else '20:80:10'}; got {text!r}"
        )
    return values


def design_grid(
    alpha: Annotated[
        str,
        typer.Option(
            "--alpha", metavar="DEG,...|A:B:STEP", help="Facet angles α [deg] (e.g. 20:80:5)."
        ),
    ] = "20:80:10",
    gamma_offset: Annotated[
        str,
        typer.Option("--gamma-offset", metavar="MM,...", help="First reading (threshold) [mm]."),
    ] = "0",
    gamma_range: Annotated[
        str,
        typer.Option("--gamma-range", metavar="MM,...", help="Reading range on each facet [mm]."),
    ] = "1,2,4",
    points_per_facet: Annotated[
        str,
        typer.Option("--points-per-facet", metavar="K,...", help="Readings per facet."),
    ] = "4,8,16",
    geometry: Annotated[str, typer.Option("--geometry", help="corner or pyramid.")] = "corner",
    working_range: Annotated[
        float | None,
        typer.Option(
            "--working-range",
            metavar="MM",
            help="Range over which a point's uncertainty is judged (default: largest range).",
        ),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", metavar="FILE.csv", help="Write every design as CSV."),
    ] = None,
    scheduler: SchedulerOption = None,
    json_output: JsonOption = False,
    quiet: QuietOption = False,
) -> None:
    """Predicted calibration quality of every facet angle × γ layout × readings combination."""
    from honed.io.tables import write_table
    from honed.workloads import sweep_design_grid

    axes: dict[str, Any] = {
        "alpha_deg": parse_values(alpha, name="--alpha"),
        "gamma_offset": parse_values(gamma_offset, name="--gamma-offset"),
        "gamma_range": parse_values(gamma_range, name="--gamma-range"),
        "points_per_facet": [
            int(v) for v in parse_values(points_per_facet, name="--points-per-facet", integer=True)
        ],
    }
    total = int(np.prod([len(v) for v in axes.values()]))
    with progress_callback(total=total, description="designs", quiet=quiet) as advance:
        grid = sweep_design_grid(
            **axes,
            geometry=geometry,
            working_range=working_range,
            scheduler=scheduler,
            progress=advance,
        )
    mesh = np.meshgrid(
        grid.alpha_deg,
        grid.gamma_offset,
        grid.gamma_range,
        grid.points_per_facet,
        indexing="ij",
    )
    table: dict[str, Any] = {
        "alpha_deg": mesh[0].ravel(),
        "gamma_offset": mesh[1].ravel(),
        "gamma_range": mesh[2].ravel(),
        "points_per_facet": mesh[3].ravel().astype(int),
        "condition_number": grid.condition_number.ravel(),
        "condition_number_mid": grid.condition_number_mid.ravel(),
        "point_uncertainty": grid.point_uncertainty.ravel(),
        "t_mid_uncertainty": grid.t_mid_uncertainty.ravel(),
        "max_approach_deg": grid.max_approach_deg.ravel(),
    }
    if out is not None:
        import pandas as pd

        write_table(out, pd.DataFrame(table))
    order = np.argsort(table["point_uncertainty"], kind="stable")[:TOP]
    lines = [
        f"{total} designs ({grid.geometry}); point uncertainty judged over "
        f"{grid.working_range:g} mm; best {len(order)}:",
        f"{'α [°]':>7} {'γ0 [mm]':>8} {'range':>6} {'k':>4} {'κ':>10} {'κ mid':>8} "
        f"{'u point [µm]':>13} {'u t_mid [µm]':>13} {'θmax [°]':>9}",
    ]
    for i in order:
        lines.append(
            f"{table['alpha_deg'][i]:>7.4g} {table['gamma_offset'][i]:>8.4g} "
            f"{table['gamma_range'][i]:>6.4g} {table['points_per_facet'][i]:>4d} "
            f"{table['condition_number'][i]:>10.4g} {table['condition_number_mid'][i]:>8.4g} "
            f"{table['point_uncertainty'][i] * 1e3:>13.4f} "
            f"{table['t_mid_uncertainty'][i] * 1e3:>13.4f} {table['max_approach_deg'][i]:>9.2f}"
        )
    if out is not None:
        lines.append(f"all designs written to {out}")
    emit(grid.to_dict(), text="\n".join(lines), json_output=json_output)
