"""The ``honed`` command line: ``honed <area> <verb>``.

Thin layer: parse arguments, load files through :mod:`honed.io`, call the core, render the
result (text, ``--json``, ``--report FILE.html``).  Exit codes: 0 ok, 1 input or data error
(one message on stderr, no traceback; ``--debug`` shows it), 2 usage error.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

import typer

import honed
from honed.cli._common import STATE, fail_message
from honed.errors import HonedError

__all__ = ["app", "main"]

app = typer.Typer(
    name="honed",
    help="Precision-manufacturing and metrology toolkit (probe calibration, DOE, edge radius).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

# Areas register a Typer sub-app named ``app`` in honed.cli.<area>; missing ones are skipped so
# the CLI grows as areas land.
AREAS: tuple[tuple[str, str], ...] = (
    ("probe", "Laser-probe calibration on a CMM (Smith & Zheng)."),
    ("doe", "Designed experiments, response surfaces and desirability (Subhas et al.)."),
    ("edge", "Cutting-edge hone radius and its variability (Schimmel et al.)."),
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"honed {honed.__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Show the version and exit."
    ),
    debug: bool = typer.Option(False, "--debug", help="Show the full traceback on errors."),
) -> None:
    STATE.debug = debug


def _register_areas() -> None:
    from honed.cli import demo as _demo  # noqa: F401  (registers `honed demo`)

    for name, help_text in AREAS:
        try:
            module = importlib.import_module(f"honed.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"honed.cli.{name}":
                continue
            raise
        app.add_typer(module.app, name=name, help=help_text)


_register_areas()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (also used by ``python -m honed``)."""
    args = list(sys.argv[1:] if argv is None else argv)
    STATE.debug = "--debug" in args
    try:
        # Standalone mode lets Typer print usage errors (exit 2) and help; our own errors
        # (input, data, files) come through here as one line on stderr and exit 1.
        app(args=args, prog_name="honed")
    except SystemExit as exc:
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except (HonedError, OSError) as exc:
        if STATE.debug:
            raise
        typer.echo(fail_message(exc), err=True)
        return 1
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        return 130
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
