"""``honed probe``: localize, calibrate, validate, design, design-grid, uncertainty, simulate.

Parse the options, call :mod:`honed.workflows.probe`, emit the result (Smith & Zheng).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer

from honed.cli._common import (
    STATE,
    JsonOption,
    QuietOption,
    ReportOption,
    SchedulerOption,
    emit,
    parse_vector,
    running,
    terminal_progress,
)
from honed.cli.store import ReadStoreOption, StoreOption, open_recording, record, show_stored
from honed.errors import InputError

__all__ = ["MAX_AXIS_VALUES", "app", "parse_values"]

app = typer.Typer(
    name="probe",
    help="Laser-probe calibration on a CMM (Smith & Zheng).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

#: Values of one design-grid axis at most (a START:STOP:STEP is counted before it is expanded).
MAX_AXIS_VALUES = 10_000


def parse_values(text: str, *, name: str, integer: bool = False) -> list[float]:
    """``"20:80:10"`` (start:stop:step, stop included) or ``"4,8,16"`` -> list of numbers.

    A range is counted before it is expanded: more than :data:`MAX_AXIS_VALUES` values is an
    error naming the option (``20:80:1e-7`` would be 600 million designs).
    """
    parts = [p.strip() for p in text.split(",") if p.strip()]
    values: list[float] = []
    too_many = ""
    try:
        for part in parts:
            if ":" in part:
                pieces = [float(p) for p in part.split(":")]
                if len(pieces) != 3 or not all(map(math.isfinite, pieces)):
                    raise ValueError
                start, stop, step = pieces
                if step <= 0 or stop < start:
                    raise ValueError
                count = math.floor((stop - start) / step + 1e-9) + 1
                if count + len(values) > MAX_AXIS_VALUES:
                    too_many = f"{part} gives {count} values"
                    break
                values.extend(start + step * i for i in range(count))
            else:
                values.append(float(part))
    except ValueError:
        values = []
    if too_many or len(values) > MAX_AXIS_VALUES:
        raise InputError(
            f"{name} {too_many or f'gives {len(values)} values'}; at most {MAX_AXIS_VALUES} "
            "values per option (every combination is a design, a few ms each); use a coarser "
            "step"
        )
    if not values or (integer and any(v != int(v) or v < 1 for v in values)):
        kind = "positive whole numbers" if integer else "numbers"
        raise InputError(
            f"{name} must be comma-separated {kind} or START:STOP:STEP such as "
            f"{'4,8,16' if integer else '20:80:10'}; got {text!r}"
        )
    return values


@app.command("localize")
def localize(
    touch_file: Annotated[
        Path,
        typer.Argument(
            metavar="TOUCH.csv", help="Touch points: CSV with columns facet,qx,qy,qz [mm]."
        ),
    ],
    tip_radius: Annotated[float, typer.Option("--tip-radius", help="Tip radius r_T [mm].")],
    tip_offset: Annotated[
        str, typer.Option("--tip-offset", metavar="X,Y,Z", help="Touch probe offset t_T [mm].")
    ],
    output: Annotated[
        Path | None,
        typer.Option("-o", "--output", metavar="ART.csv", help="Write the artifact file."),
    ] = None,
    loss: Annotated[
        str,
        typer.Option(
            "--loss",
            help="Loss: linear (least squares), huber, soft_l1 or tukey (robust; flagged touch "
            "points are named by their data row).",
        ),
    ] = "linear",
    sphere_radius: Annotated[
        float | None,
        typer.Option(
            "--sphere-radius",
            metavar="MM",
            help="Localize a reference sphere of this certified radius [mm] instead of facet "
            "planes; -o then writes the SPHERE.csv that probe calibrate --artifact reads.",
        ),
    ] = None,
    u_radius: Annotated[
        float,
        typer.Option(
            "--u-radius",
            metavar="MM",
            help="Standard uncertainty of the certified radius [mm], with --sphere-radius.",
        ),
    ] = 0.0,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Fit the facet planes of an artifact (Eq. 1), or a reference sphere, from touch-probe points."""
    from honed.workflows import probe

    offset = parse_vector(tip_offset, name="--tip-offset")
    with running() as caught:
        result = probe.localize(
            touch_file,
            tip_radius=tip_radius,
            tip_offset=offset,
            output=output,
            loss=loss,
            sphere_radius=sphere_radius,
            radius_stderr=u_radius,
        )
    emit(result, json_output=json_output, report=report, warnings=caught)


@app.command("calibrate")
def calibrate(
    measurements_file: Annotated[
        Path,
        typer.Argument(
            metavar="MEAS.csv",
            help="PLT readings: CSV with columns facet,qx,qy,qz,gamma [mm] (on a sphere "
            "qx,qy,qz,gamma; a facet column is then ignored).",
        ),
    ],
    artifact_file: Annotated[
        Path | None,
        typer.Option(
            "--artifact",
            metavar="ART.csv",
            help="Artifact: a localized polyhedron (columns facet,nx,ny,nz,d [1, mm]) or a "
            "reference sphere (one row cx,cy,cz,radius[,u_center,u_radius] [mm]), told apart "
            "by the header.",
        ),
    ] = None,
    planes: Annotated[
        str,
        typer.Option(
            "--planes",
            help="Facet planes: known (from --artifact) or unknown (estimated with the probe "
            "from the readings, with --reference).",
        ),
    ] = "known",
    references: Annotated[
        list[str] | None,
        typer.Option(
            "--reference",
            metavar="FILE|gauge:TOP,BASE,LENGTH",
            help="With --planes unknown: known facets (a facet,nx,ny,nz,d file) or gauge "
            "blocks (a top,base,length file, or gauge:TOP,BASE,LENGTH for a LENGTH mm block "
            "wrung to facet BASE whose top face is facet TOP); repeat it for more.",
        ),
    ] = None,
    method: Annotated[
        str,
        typer.Option("--method", help="Solution: linear (Eqs. 4-9) or unit (|a| = 1)."),
    ] = "linear",
    loss: Annotated[
        str,
        typer.Option(
            "--loss",
            help="Loss: linear (least squares), huber, soft_l1 or tukey (robust; flagged "
            "readings are named by their data row).",
        ),
    ] = "linear",
    theta_max: Annotated[
        float | None,
        typer.Option("--theta-max", metavar="DEG", help="Warn above this approach angle [deg]."),
    ] = None,
    t_reference: Annotated[
        str,
        typer.Option(
            "--t-reference", help="Where t refers to: quill (Eq. 2) or mid (the mean reading)."
        ),
    ] = "quill",
    t_nominal: Annotated[
        str | None,
        typer.Option(
            "--t-nominal",
            metavar="X,Y,Z",
            help="With --planes unknown: the value of t along the directions the references "
            "leave undetermined [mm] (default 0,0,0).",
        ),
    ] = None,
    output: Annotated[
        Path | None,
        typer.Option("-o", "--output", metavar="CAL.json", help="Write the calibration JSON."),
    ] = None,
    limits: Annotated[
        Path | None,
        typer.Option(
            "--limits",
            metavar="LIMITS.toml",
            help="Judge the calibration against these acceptance limits; the verdict goes to "
            "the JSON (qualification), the report and the store.",
        ),
    ] = None,
    qif: Annotated[
        Path | None,
        typer.Option(
            "--qif",
            metavar="FILE.qif",
            help="Write a QIF 3 document of the calibration and its qualification record.",
        ),
    ] = None,
    sheet: Annotated[
        Path | None,
        typer.Option(
            "--sheet",
            metavar="FILE.html",
            help="Write the one-page qualification sheet (HTML, prints on one A4 page).",
        ),
    ] = None,
    store: StoreOption = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Calibrate a PLT probe (t, a) on a localized polyhedron, a reference sphere or unknown planes."""
    from honed.workflows import probe

    nominal = None if t_nominal is None else parse_vector(t_nominal, name="--t-nominal")
    refs = list(references or [])
    target = open_recording(store)
    with running() as caught:
        result = probe.calibrate(
            measurements_file,
            artifact=artifact_file,
            planes=planes,
            reference=[r if r.startswith(probe.GAUGE_PREFIX) else Path(r) for r in refs],
            method=method,
            loss=loss,
            theta_max_deg=theta_max,
            t_reference=t_reference,
            t_nominal=nominal,
            output=output,
            limits=limits,
            meta=STATE.meta,
            qif=qif,
            sheet=sheet,
        )
        files = [
            measurements_file,
            artifact_file,
            *(Path(r) for r in refs if not r.startswith(probe.GAUGE_PREFIX)),
        ]
        stored = record(result, target, inputs=files)
    emit(result, json_output=json_output, report=report, warnings=caught)
    show_stored(stored)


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
    store: StoreOption = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Compare PLT facet planes with touch-probe reference planes (Tables 2-4, Eqs. 20-28)."""
    from honed.workflows import probe

    target = open_recording(store)
    with running() as caught:
        result = probe.validate(
            measurements_file, calibration=calibration_file, reference=reference_file
        )
        stored = record(
            result, target, inputs=[measurements_file, calibration_file, reference_file]
        )
    emit(result, json_output=json_output, report=report, warnings=caught)
    show_stored(stored)


@app.command("history")
def history(
    probe_id: Annotated[
        str, typer.Option("--probe", metavar="ID", help="Probe ID as recorded (--meta probe=ID).")
    ],
    store: ReadStoreOption = None,
    rules: Annotated[
        str,
        typer.Option(
            "--rules", help="Run rules: western-electric (4 rules), nelson (8) or limits."
        ),
    ] = "western-electric",
    baseline: Annotated[
        int | None,
        typer.Option(
            "--baseline",
            metavar="N",
            help="The earliest N calibrations set the limits (default: all but the latest).",
        ),
    ] = None,
    since: Annotated[
        str | None, typer.Option("--since", metavar="TIME", help="From this ISO 8601 time.")
    ] = None,
    until: Annotated[
        str | None, typer.Option("--until", metavar="TIME", help="Before this ISO 8601 time.")
    ] = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Drift of a probe's stored calibrations (t, a, |a|, residual rms) with control limits.

    The latest calibration is judged against the ones before it; each run rule it breaks is a
    warning.
    """
    from honed.workflows import store as workflow

    with running() as caught:
        result = workflow.history(
            probe_id, store=store, rules=rules, baseline=baseline, since=since, until=until
        )
    emit(result, json_output=json_output, report=report, warnings=caught)


@app.command("simulate")
def simulate(
    out: Annotated[Path, typer.Option("--out", help="Folder for the CSV and JSON files.")],
    probe_name: Annotated[
        str,
        typer.Option(
            "--probe", help="Probe whose noise (Table 1) is simulated: plt-a, plt-b or touch."
        ),
    ] = "plt-b",
    seed: Annotated[int, typer.Option("--seed", help="Random seed.")] = 0,
    method: Annotated[
        str, typer.Option("--method", help="Calibration solution: linear or unit.")
    ] = "linear",
    runs: Annotated[
        int,
        typer.Option("--runs", help="Also summarize Tables 2-4 over this many seeds (medians)."),
    ] = 1,
    artifact: Annotated[
        str,
        typer.Option(
            "--artifact",
            help="What is simulated: polyhedron (the paper's nine-step validation), sphere "
            "(readings on a reference sphere) or unknown-planes (a pyramid with one known "
            "facet and a gauge block).",
        ),
    ] = "polyhedron",
    outliers: Annotated[
        float,
        typer.Option(
            "--outliers",
            metavar="FRACTION",
            help="With --artifact sphere or unknown-planes: give this fraction of the readings "
            "a gross error of 10-30 times the reading noise (their data rows go to truth.json).",
        ),
    ] = 0.0,
    json_output: JsonOption = False,
    report: ReportOption = None,
) -> None:
    """Simulate the paper's nine-step validation and write its data files."""
    from honed._validation import check_choice
    from honed.workflows import probe

    check_choice(artifact, ("polyhedron", *probe.SIMULATED_ARTIFACTS), name="--artifact")
    with running() as caught:
        if artifact == "polyhedron":
            if outliers:
                raise InputError(
                    "--outliers is for --artifact sphere or unknown-planes; add one of them or "
                    "drop --outliers"
                )
            result: Any = probe.simulate(
                out=out, probe=probe_name, rng=seed, method=method, runs=runs
            )
        else:
            if runs != 1:
                raise InputError(
                    f"--runs is for the paper's validation (--artifact polyhedron); drop it "
                    f"with --artifact {artifact}"
                )
            result = probe.simulate_artifact(
                out=out, artifact=artifact, probe=probe_name, rng=seed, outliers=outliers
            )
    emit(result, json_output=json_output, report=report, warnings=caught)


@app.command("design")
def design(
    theta_max: Annotated[
        float,
        typer.Option("--theta-max", metavar="DEG", help="Largest allowed approach angle [deg]."),
    ],
    alpha: Annotated[
        float | None,
        typer.Option(
            "--alpha", metavar="DEG", help="Facet angle [deg] (default: just above α_min)."
        ),
    ] = None,
    geometry: Annotated[
        str, typer.Option("--geometry", help="Artifact shape: corner (a block corner) or pyramid.")
    ] = "corner",
    artifact_file: Annotated[
        Path | None,
        typer.Option(
            "--artifact",
            metavar="ART.csv",
            help="Design for this artifact's facet normals instead of --geometry/--alpha.",
        ),
    ] = None,
    points_per_facet: Annotated[
        int, typer.Option("--points-per-facet", metavar="K", help="Readings per facet.")
    ] = 16,
    gamma_min: Annotated[
        float, typer.Option("--gamma-min", metavar="MM", help="Probe range start [mm].")
    ] = 0.0,
    gamma_max: Annotated[
        float, typer.Option("--gamma-max", metavar="MM", help="Probe range end [mm].")
    ] = 4.0,
    criterion: Annotated[
        str,
        typer.Option(
            "--criterion", help="Design criterion: point (default), t-mid or kappa (the paper's)."
        ),
    ] = "point",
    sigma_gamma: Annotated[
        float | None,
        typer.Option("--sigma-gamma", metavar="MM", help="Reading noise [mm]."),
    ] = None,
    sigma_quill: Annotated[
        float | None,
        typer.Option("--sigma-quill", metavar="MM", help="CMM noise per axis [mm]."),
    ] = None,
    sigma_normal: Annotated[
        float | None,
        typer.Option("--sigma-normal", metavar="RAD", help="Localized normal uncertainty [rad]."),
    ] = None,
    sigma_position: Annotated[
        float | None,
        typer.Option("--sigma-position", metavar="MM", help="Localized plane uncertainty [mm]."),
    ] = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
    quiet: QuietOption = False,
) -> None:
    """Design a calibration: α_min, artifact orientation and γ layout (Secs. 7-8)."""
    from honed.workflows import probe

    with running() as caught:
        result = probe.design(
            theta_max_deg=theta_max,
            alpha_deg=alpha,
            geometry=geometry,
            artifact=artifact_file,
            points_per_facet=points_per_facet,
            gamma_min=gamma_min,
            gamma_max=gamma_max,
            criterion=criterion,
            sigma_gamma=sigma_gamma,
            sigma_quill=sigma_quill,
            sigma_normal=sigma_normal,
            sigma_position=sigma_position,
        )
    bars = terminal_progress(quiet=quiet)
    emit(result, json_output=json_output, report=report, warnings=caught, progress=bars)


@app.command("design-grid")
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
    geometry: Annotated[
        str, typer.Option("--geometry", help="Artifact shape: corner or pyramid.")
    ] = "corner",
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
    from honed.workflows import probe

    counts = parse_values(points_per_facet, name="--points-per-facet", integer=True)
    with running() as caught:
        result = probe.design_grid(
            alpha_deg=parse_values(alpha, name="--alpha"),
            gamma_offset=parse_values(gamma_offset, name="--gamma-offset"),
            gamma_range=parse_values(gamma_range, name="--gamma-range"),
            points_per_facet=[int(v) for v in counts],
            geometry=geometry,
            working_range=working_range,
            output=out,
            scheduler=scheduler,
            progress=terminal_progress(quiet=quiet),
        )
    emit(result, json_output=json_output, warnings=caught)


@app.command("uncertainty")
def uncertainty(
    measurements_file: Annotated[
        Path,
        typer.Argument(
            metavar="MEAS.csv", help="PLT readings: CSV with columns facet,qx,qy,qz,gamma [mm]."
        ),
    ],
    artifact_file: Annotated[
        Path,
        typer.Option(
            "--artifact",
            metavar="ART.csv",
            help="Localized artifact: CSV with columns facet,nx,ny,nz,d [1, mm] (+ cov_* columns if known).",
        ),
    ],
    trials: Annotated[
        int, typer.Option("--trials", metavar="N", help="Monte Carlo trials (0: linear only).")
    ] = 200_000,
    seed: Annotated[int, typer.Option("--seed", metavar="N", help="Monte Carlo seed.")] = 0,
    sigma_gamma: Annotated[
        float | None,
        typer.Option(
            "--sigma-gamma", metavar="MM", help="Reading noise [mm] (default: from the residuals)."
        ),
    ] = None,
    sigma_quill: Annotated[
        float, typer.Option("--sigma-quill", metavar="MM", help="CMM noise per axis [mm].")
    ] = 0.0,
    sigma_normal: Annotated[
        float | None,
        typer.Option(
            "--sigma-normal",
            metavar="RAD",
            help="Normal uncertainty [rad] when the artifact file has no cov_* columns.",
        ),
    ] = None,
    sigma_position: Annotated[
        float | None,
        typer.Option(
            "--sigma-position",
            metavar="MM",
            help="Plane uncertainty at the facet centre [mm], with --sigma-normal.",
        ),
    ] = None,
    chunk_size: Annotated[
        int, typer.Option("--chunk-size", metavar="N", help="Monte Carlo trials per chunk.")
    ] = 16_384,
    scheduler: SchedulerOption = None,
    json_output: JsonOption = False,
    report: ReportOption = None,
    quiet: QuietOption = False,
) -> None:
    """Uncertainty of a calibration: linear propagation and Monte Carlo (GUM S1)."""
    from honed.workflows import probe

    with running() as caught:
        result = probe.uncertainty(
            measurements_file,
            artifact=artifact_file,
            trials=trials,
            rng=seed,
            sigma_gamma=sigma_gamma,
            sigma_quill=sigma_quill,
            sigma_normal=sigma_normal,
            sigma_position=sigma_position,
            chunk_size=chunk_size,
            scheduler=scheduler,
            progress=terminal_progress(quiet=quiet),
        )
    emit(result, json_output=json_output, report=report, warnings=caught)
