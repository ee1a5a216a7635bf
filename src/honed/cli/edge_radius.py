"""``honed edge radius PROFILE...``: hone radius of cutting edges from profile files.

Registered in :mod:`honed.cli.edge` by ``app.command("radius")(edge_radius.radius)``.
"""

from __future__ import annotations

import warnings
from enum import StrEnum
from pathlib import Path
from typing import Annotated, Any

import typer

from honed.cli._common import (
    JsonOption,
    QuietOption,
    ReportOption,
    SchedulerOption,
    emit,
    progress,
    relay_warnings,
)
from honed.edge.profile import Profile
from honed.errors import HonedWarning, InputError
from honed.workloads import EDGE_RADIUS_FIELDS

__all__ = ["demo_sections", "radius", "radius_records"]

CHUNK = 64
"""Profiles fitted together per progress step."""


class Units(StrEnum):
    um = "um"
    mm = "mm"


class Residual(StrEnum):
    vertical = "vertical"
    orthogonal = "orthogonal"


class Method(StrEnum):
    global_ = "global"
    segmented = "segmented"


class RakeSide(StrEnum):
    left = "left"
    right = "right"


def _parse_positions(text: str) -> list[float]:
    try:
        values = [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        values = []
    if not values:
        raise InputError(
            f"--positions must be comma-separated positions along the edge in µm such as "
            f"-1000,0,1000; got {text!r}"
        )
    return values


def radius_records(files: list[str], results: list[Any]) -> list[dict[str, Any]]:
    """The DESIGN.md ``edge radius`` JSON objects, one per profile."""
    keys = EDGE_RADIUS_FIELDS
    out = []
    for name, res in zip(files, results, strict=True):
        data = res.to_dict()
        record: dict[str, Any] = {"file": name}
        record.update({k: data[k] for k in keys})
        for extra in (
            "s_bar_um",
            "k_factor_stderr",
            "arc_span_deg",
            "center_um",
            "apex_um",
            "tangent_points_um",
            "bisector_deg",
            "wedge_angle_stderr_deg",
            "noise_um",
            "n_used",
            "n_outliers",
            "n_dropouts",
            "method",
            "residual",
            "radius_definition",
            "form_factor_method",
            "rake_side",
        ):
            record[extra] = data[extra]
        record["units"] = data["units"]
        out.append(record)
    return out


def radius(
    profiles: Annotated[
        list[str],
        typer.Argument(
            metavar="PROFILE...",
            help="Profile files (CSV x,z; X3P profile or areal; instrument formats with "
            "honed[formats]), folders or quoted glob patterns.",
        ),
    ],
    units: Annotated[
        Units, typer.Option("--units", help="Length unit of CSV files (X3P carries its own).")
    ] = Units.um,
    residual: Annotated[
        Residual,
        typer.Option(
            "--residual",
            help="vertical: height maps (noise in z only); orthogonal: contours.",
        ),
    ] = Residual.vertical,
    method: Annotated[
        Method,
        typer.Option(
            "--method",
            help="global: robust line-arc-line fit to all points; segmented: classic "
            "threshold + circle.",
        ),
    ] = Method.global_,
    rake_side: Annotated[
        RakeSide,
        typer.Option("--rake-side", help="Side of the rake face (Sγ) when the edge points up."),
    ] = RakeSide.left,
    positions: Annotated[
        str,
        typer.Option(
            "--positions",
            metavar="UM,UM,...",
            help="Areal scans: positions along the edge line [µm, from the scan centre] "
            "where cross-sections are cut.",
        ),
    ] = "0",
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            metavar="FILE.jsonl|FILE.csv",
            help="Write each file's result to this JSON Lines or CSV file as soon as it is "
            "measured; a crash or Ctrl-C keeps what is done and a rerun skips those files.",
        ),
    ] = None,
    scheduler: SchedulerOption = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
    quiet: QuietOption = False,
) -> None:
    """Hone radius, wedge angle and form factors (Sγ, Sα, K, Δr) of each profile."""
    if out is not None or scheduler is not None:  # streamed batch on honed.parallel
        from honed.cli._batch import edge_radius_command

        edge_radius_command(
            profiles,
            units=units.value,
            method=method.value,
            residual=residual.value,
            rake_side=rake_side.value,
            positions_um=_parse_positions(positions),
            out=out,
            scheduler=scheduler,
            json_output=json_output,
            report=report,
            quiet=quiet,
        )
        return
    from honed.cli._batch import expand_inputs
    from honed.edge.profile import Surface, extract_edge_profiles
    from honed.edge.radius import measure_edge_radii
    from honed.io.profiles import read_profile_file

    where = _parse_positions(positions)
    files = expand_inputs(profiles)
    names: list[str] = []
    items: list[Profile] = []
    for path in progress(files, total=len(files), description="reading", quiet=quiet):
        data = read_profile_file(path, units=units.value)
        if isinstance(data, Surface):
            cuts = extract_edge_profiles(data, positions_um=where)
            for pos, cut in zip(where, cuts, strict=True):
                names.append(f"{path}@{pos:g}um")
                items.append(Profile(x=cut.x, z=cut.z, source=f"{Path(path).name} at {pos:g} µm"))
        else:
            names.append(str(path))
            items.append(data)
    results: list[Any] = []
    chunks = [items[i : i + CHUNK] for i in range(0, len(items), CHUNK)]
    with relay_warnings():
        for chunk in progress(chunks, total=len(chunks), description="fitting", quiet=quiet):
            results.extend(
                measure_edge_radii(
                    chunk,
                    method=method.value,
                    residual=residual.value,
                    rake_side=rake_side.value,
                )
            )
    records = radius_records(names, results)
    lines = [
        f"{'file':<40} {'r [µm]':>10} {'± [µm]':>8} {'β [°]':>7} {'K':>6} {'rms [µm]':>9}  conv",
    ]
    for name, res in zip(names, results, strict=True):
        short = name if len(name) <= 40 else "…" + name[-39:]
        lines.append(
            f"{short:<40} {res.radius_um:>10.3f} {res.radius_stderr_um:>8.3f} "
            f"{res.wedge_angle_deg:>7.2f} {res.k_factor:>6.3f} {res.fit_rms_um:>9.4f}  "
            f"{'yes' if res.converged else 'NO'}"
        )

    def sections() -> list[Any]:
        from honed.report.edge_radius import edge_radius_sections

        return edge_radius_sections(names, items, results)

    emit(
        records,
        text="\n".join(lines),
        json_output=json_output,
        report=report,
        report_title="honed edge radius",
        sections=sections,
    )


def demo_sections(out_dir: Path) -> list[Any]:
    """Demo: three synthetic profiles (circular, asymmetric, noisy with spikes and dropouts).

    Writes them under ``out_dir/edge/profiles`` (CSV and X3P) and returns the report section
    of ``honed edge radius`` on them (for :func:`honed.cli.edge.demo_sections`).
    """
    from honed.edge.radius import measure_edge_radii
    from honed.edge.synthetic import synthesize_edge_profile
    from honed.io.profiles import write_profile_csv
    from honed.io.x3p import write_x3p
    from honed.report import Text
    from honed.report.edge_radius import edge_radius_sections

    folder = out_dir / "edge" / "profiles"
    cases = [
        ("circular.x3p", {"radius_um": 50.8, "wedge_angle_deg": 79.0, "noise_um": 0.05}),
        (
            "asymmetric.csv",
            {"radius_um": 40.0, "wedge_angle_deg": 79.0, "k_factor": 1.6, "noise_um": 0.05},
        ),
        (
            "noisy.csv",
            {
                "radius_um": 25.0,
                "wedge_angle_deg": 70.0,
                "noise_um": 0.25,
                "spike_fraction": 0.02,
                "tilt_deg": 8.0,
                "dropout_slope_deg": 52.0,
                "dropout_probability": 0.5,
            },
        ),
    ]
    names, profiles = [], []
    for i, (name, kwargs) in enumerate(cases):
        prof, _ = synthesize_edge_profile(rng=20 + i, **kwargs)  # type: ignore[arg-type]
        prof = Profile(x=prof.x, z=prof.z, source=name)
        if name.endswith(".x3p"):
            write_x3p(folder / name, prof)
        else:
            write_profile_csv(folder / name, prof)
        names.append(f"edge/profiles/{name}")
        profiles.append(prof)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)
        results = measure_edge_radii(profiles)
    sections = edge_radius_sections(names, profiles, results)
    intro = Text(
        "Synthetic profiles with known truth: a circular hone r = 50.8 µm (X3P), an asymmetric "
        "conic hone K = 1.6 (S̄ of a 40 µm circle), and a 25 µm hone with σz = 0.25 µm, 2 % "
        "spikes, 8° tilt and dropouts on slopes over 52°. Regenerate: honed edge radius "
        "edge/profiles --report radius.html"
    )
    sections[0] = type(sections[0])(
        "Hone radius from profiles", [intro, *sections[0].blocks], level=3
    )
    return sections
