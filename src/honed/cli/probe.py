"""``honed probe``: localize an artifact, calibrate a PLT probe, validate, simulate (Smith & Zheng)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import numpy as np
import typer

from honed._results import to_jsonable
from honed.cli import probe_design, probe_grid
from honed.cli._common import (
    JsonOption,
    ReportOption,
    emit,
    parse_vector,
    relay_warnings,
    write_text_atomic,
)
from honed.errors import InputError
from honed.io.probe import (
    check_same_facets,
    read_artifact,
    read_calibration,
    read_measurements,
    read_touch_points,
    write_artifact,
    write_measurements,
    write_touch_points,
)
from honed.probe.calibrate import calibrate_probe
from honed.probe.localize import localize_artifact
from honed.probe.performance import evaluate_angle_block, simulate_angle_block
from honed.probe.simulate import PROBE_NOISE, Experiment, simulate_experiment, simulate_tables
from honed.probe.validate import validate_calibration
from honed.report import Section, Text

__all__ = ["app", "demo_sections"]

T = TypeVar("T")

app = typer.Typer(
    name="probe",
    help="Laser-probe calibration on a CMM (Smith & Zheng).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


def _quiet(fn: Callable[[], T]) -> T:
    with relay_warnings():
        return fn()


def _report_probe() -> Any:
    from honed.report import probe as report_probe

    return report_probe


@app.command("localize")
def localize(
    touch_file: Annotated[Path, typer.Argument(metavar="TOUCH.csv", help="facet,qx,qy,qz")],
    tip_radius: Annotated[float, typer.Option("--tip-radius", help="Tip radius r_T [mm].")],
    tip_offset: Annotated[
        str, typer.Option("--tip-offset", metavar="X,Y,Z", help="Touch probe offset t_T [mm].")
    ],
    output: Annotated[
        Path | None,
        typer.Option("-o", "--output", metavar="ART.csv", help="Write the artifact file."),
    ] = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Fit the facet planes of an artifact from touch-probe points (Eq. 1)."""
    offset = parse_vector(tip_offset, name="--tip-offset")
    if not np.isfinite(tip_radius) or tip_radius < 0:
        raise InputError(f"--tip-radius must be a finite number >= 0 [mm]; got {tip_radius!r}")
    with relay_warnings():
        touch = read_touch_points(touch_file)
        loc = localize_artifact(touch, tip_radius=tip_radius, tip_offset=offset)
    if output is not None:
        write_artifact(output, loc.artifact)
    text = loc.summary() + (f"\nartifact written to {output}" if output else "")
    emit(
        loc.to_dict(),
        text=text,
        json_output=json_output,
        report=report,
        report_title="honed probe localize",
        sections=lambda: [_report_probe().localization_section(loc)],
    )


@app.command("calibrate")
def calibrate(
    measurements_file: Annotated[
        Path, typer.Argument(metavar="MEAS.csv", help="facet,qx,qy,qz,gamma")
    ],
    artifact_file: Annotated[
        Path, typer.Option("--artifact", metavar="ART.csv", help="facet,nx,ny,nz,d")
    ],
    method: Annotated[
        str, typer.Option("--method", help="linear (Eqs. 4-9) or unit (|a| = 1).")
    ] = "linear",
    theta_max: Annotated[
        float | None,
        typer.Option("--theta-max", metavar="DEG", help="Warn above this approach angle."),
    ] = None,
    t_reference: Annotated[
        str, typer.Option("--t-reference", help="quill (Eq. 2) or mid (t at the mean reading).")
    ] = "quill",
    output: Annotated[
        Path | None,
        typer.Option("-o", "--output", metavar="CAL.json", help="Write the calibration JSON."),
    ] = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Calibrate a PLT probe (t, a) from readings on a localized polyhedron."""
    with relay_warnings():
        measurements = read_measurements(measurements_file)
        artifact = read_artifact(artifact_file)
        check_same_facets(
            measurements, artifact, measurements_file=measurements_file, artifact_file=artifact_file
        )
        cal = calibrate_probe(
            measurements,
            artifact,
            method=method,
            theta_max_deg=theta_max,
            t_reference=t_reference,
        )
    result = cal.to_dict()
    if output is not None:
        write_text_atomic(output, json.dumps(to_jsonable(result), indent=2, allow_nan=False) + "\n")
    text = cal.summary() + (f"\ncalibration written to {output}" if output else "")
    emit(
        result,
        text=text,
        json_output=json_output,
        report=report,
        report_title="honed probe calibrate",
        sections=lambda: [_report_probe().calibration_section(cal, measurements)],
    )


@app.command("validate")
def validate(
    measurements_file: Annotated[
        Path, typer.Argument(metavar="MEAS.csv", help="PLT readings at the new position.")
    ],
    calibration_file: Annotated[
        Path, typer.Option("--calibration", metavar="CAL.json", help="From probe calibrate -o.")
    ],
    reference_file: Annotated[
        Path,
        typer.Option("--reference", metavar="ART.csv", help="Touch-probe planes (probe localize)."),
    ],
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Compare PLT facet planes with touch-probe reference planes (Tables 2-4, Eqs. 20-28)."""
    with relay_warnings():
        cal = read_calibration(calibration_file)
        measurements = read_measurements(measurements_file)
        reference = read_artifact(reference_file)
        check_same_facets(
            measurements,
            reference,
            measurements_file=measurements_file,
            artifact_file=reference_file,
        )
        val = validate_calibration(
            measurements, reference, t=cal.t, a=cal.a, gamma_reference=cal.gamma_reference
        )
    emit(
        val.to_dict(),
        text=val.summary(),
        json_output=json_output,
        report=report,
        report_title="honed probe validate",
        sections=lambda: [_report_probe().validation_section(val)],
    )


def _write_experiment(out: Path, exp: Experiment) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    files = [
        write_touch_points(out / "touch_calibration.csv", exp.touch_calibration),
        write_artifact(out / "artifact.csv", exp.localization_calibration.artifact),
        write_measurements(out / "measurements.csv", exp.measurements_calibration),
        write_measurements(out / "measurements_moved.csv", exp.measurements_validation),
        write_touch_points(out / "touch_moved.csv", exp.touch_validation),
        write_artifact(out / "reference_moved.csv", exp.localization_validation.artifact),
    ]
    cal = json.dumps(to_jsonable(exp.calibration.to_dict()), indent=2, allow_nan=False)
    files.append(write_text_atomic(out / "calibration.json", cal + "\n"))
    truth = {
        "probe": exp.probe,
        "seed": exp.seed,
        "t": exp.t_true,
        "a": exp.a_true,
        "noise_gamma": exp.noise_gamma,
        "noise_touch": exp.noise_touch,
        "tip_radius": exp.tip_radius,
        "tip_offset": exp.tip_offset,
        "artifact_calibration": exp.body_calibration.artifact.to_dict(),
        "artifact_moved": exp.body_validation.artifact.to_dict(),
        "units": {"t": "mm", "noise_gamma": "mm", "noise_touch": "mm", "tip_radius": "mm"},
    }
    truth_text = json.dumps(to_jsonable(truth), indent=2, allow_nan=False)
    files.append(write_text_atomic(out / "truth.json", truth_text + "\n"))
    return files


def _experiment_text(exp: Experiment, files: list[Path]) -> str:
    lines = [
        f"simulated Smith & Zheng validation, probe {exp.probe} (reading noise "
        f"{exp.noise_gamma * 1e3:g} µm), seed {exp.seed}",
        exp.calibration.summary(),
        f"  true t = {np.round(exp.t_true, 6).tolist()} mm, a = {np.round(exp.a_true, 8).tolist()}",
        exp.validation.summary(),
        "  touch probe ε_r [mm]: "
        + ", ".join(f"{f.residual_range:.4f}" for f in exp.localization_validation.facets),
        "files:",
        *(f"  {p}" for p in files),
        f"try: honed probe calibrate {files[2]} --artifact {files[1]}",
    ]
    return "\n".join(lines)


@app.command("simulate")
def simulate(
    out: Annotated[Path, typer.Option("--out", help="Folder for the CSV and JSON files.")],
    probe: Annotated[
        str, typer.Option("--probe", help="plt-a, plt-b or touch (noise of Table 1).")
    ] = "plt-b",
    seed: Annotated[int, typer.Option("--seed", help="Random seed.")] = 0,
    method: Annotated[str, typer.Option("--method", help="linear or unit.")] = "linear",
    runs: Annotated[
        int,
        typer.Option("--runs", help="Also summarize Tables 2-4 over this many seeds (medians)."),
    ] = 1,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Simulate the paper's nine-step validation and write its data files."""
    if runs < 1:
        raise InputError(f"--runs must be a positive integer; got {runs}")
    exp = _quiet(lambda: simulate_experiment(probe=probe, seed=seed, method=method))
    files = _write_experiment(out, exp)
    result = exp.to_dict()
    result["files"] = [str(p) for p in files]
    text = _experiment_text(exp, files)
    if runs > 1:
        tables = _quiet(lambda: simulate_tables(probe=probe, runs=runs, seed=seed, method=method))
        result["tables"] = tables.to_dict()
        text += "\n" + tables.summary()
    emit(
        result,
        text=text,
        json_output=json_output,
        report=report,
        report_title="honed probe simulate",
        sections=lambda: _report_probe().experiment_sections(exp, level=2),
    )


def demo_sections(out_dir: Path) -> list[Section]:
    """The paper's experiment (Sec. 9, Tables 1–4) simulated for PLT_A and PLT_B."""
    report_probe = _report_probe()
    folder = out_dir / "probe"
    sections: list[Section] = [
        Section(
            "Laser-probe calibration (Smith & Zheng)",
            [
                Text(
                    "A virtual CMM with a point laser triangulation probe and a touch probe runs "
                    "the paper's nine-step validation (Sec. 9): localize a three-facet "
                    "polyhedron (α = 60°) with the touch probe, calibrate the PLT probe on it "
                    "(Eqs. 4–9), move and rotate the artifact, measure it with both probes and "
                    "compare the facet planes (Eqs. 20–28). Reading noise is the SDR of Table 1. "
                    f"Data files are in {folder}; try "
                    f"`honed probe calibrate {folder / 'plt-b' / 'measurements.csv'} --artifact "
                    f"{folder / 'plt-b' / 'artifact.csv'}`."
                )
            ],
        )
    ]
    perf = {}
    for name in ("touch", "plt-a", "plt-b"):
        x, z = simulate_angle_block(noise=PROBE_NOISE[name], rng=7)
        perf[name] = evaluate_angle_block(x, z)
    sections.append(report_probe.performance_section(perf))
    for name in ("plt-a", "plt-b"):
        with relay_warnings():
            exp = simulate_experiment(probe=name, seed=0)
        _write_experiment(folder / name, exp)
        sections.extend(report_probe.experiment_sections(exp, level=3))
    sections.extend(probe_design.demo_sections(folder))
    return sections


app.command("design")(probe_design.design)
app.command("uncertainty")(probe_design.uncertainty)
app.command("design-grid")(probe_grid.design_grid)
