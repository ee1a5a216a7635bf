"""Shared command-line mechanism: options, emitting a workflow result, progress, error text.

Light to import (``honed --help`` loads it): typer and the standard library only; numpy, the
report stack and rich are imported when a command emits, writes a report or draws a bar.
"""

from __future__ import annotations

import contextlib
import errno
import os
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from typer._click.exceptions import ClickException

from honed.errors import HonedError, HonedWarning, InputError

if TYPE_CHECKING:  # pragma: no cover
    from honed.workflows._base import Outcome, Progress

__all__ = [
    "INPUT_OPTIONS",
    "STATE",
    "JsonOption",
    "MetaOption",
    "QuietOption",
    "ReportOption",
    "SchedulerOption",
    "running",
    "emit",
    "fail_message",
    "line_progress",
    "parse_meta",
    "parse_vector",
    "prepare_commands",
    "terminal_progress",
]

#: Options that name input files (besides a verb's positional arguments, which always do): the
#: report's header lists them with their SHA-256.
INPUT_OPTIONS = ("artifact", "calibration", "reference", "limits", "spec", "data")


@dataclass
class _State:
    debug: bool = False
    #: ``--meta`` entries of the running verb (the report header's user metadata).
    meta: dict[str, str] | None = None
    #: Input files of the running verb (positional arguments and :data:`INPUT_OPTIONS`).
    inputs: list[str] | None = None
    #: The command as typed (``honed probe calibrate ...``), for the report header.
    command: str = ""


STATE = _State()


class _DeferredCoercion:
    """Typer's coercion of one parameter, built only for a value that needs it.

    Typer (0.2x) coerces every parameter's value -- the defaults too -- through a pydantic
    ``TypeAdapter`` it builds on first use, so any command imports pydantic (about 0.1 s of
    start-up) even when every value is a string or absent.  This stands in for typer's runtime
    parameter: a missing value gives what typer's gives (``None``, or ``()`` for a repeated
    option), a string for a plain ``str`` (or ``str | None``) parameter without a parser passes
    through as typer's adapter would return it, and anything else is handed to the parameter
    typer builds (same values, same messages).
    """

    def __init__(self, descriptor: Any, build: Callable[[Any], Any]) -> None:
        self._descriptor = descriptor
        self._build = build
        self._real: Any = None
        info = descriptor.parameter_info
        annotation = descriptor.annotation
        self._plain_str = (
            (annotation is str or annotation == (str | None))
            and descriptor.file_annotation is None
            and getattr(info, "parser", None) is None
            and getattr(info, "click_type", None) is None
        )

    def coerce(self, value: Any, param: Any, ctx: Any) -> Any:
        repeated = bool(param.multiple or param.nargs == -1)
        if value is None:
            return () if repeated else None
        if self._plain_str and not repeated and type(value) is str:
            return value
        if self._real is None:
            self._real = self._build(self._descriptor)
        return self._real.coerce(value, param=param, ctx=ctx)

    def __getattr__(self, name: str) -> Any:  # anything else typer may ask of it
        if self._real is None:
            self._real = self._build(self._descriptor)
        return getattr(self._real, name)


def _defer_typer_coercion() -> None:
    """Install :class:`_DeferredCoercion` where typer builds its runtime parameters (a typer
    without that layer is left alone)."""
    try:
        from typer import core as typer_core
    except ImportError:  # pragma: no cover - typer always has typer.core
        return
    import typer as _typer

    if not str(getattr(_typer, "__version__", "")).startswith("0.2"):  # typer 0.2x's internals
        return  # pragma: no cover
    build = getattr(typer_core, "build_runtime_param", None)
    if build is None or getattr(build, "_honed_deferred", False):
        return

    def deferred(descriptor: Any) -> Any:
        return _DeferredCoercion(descriptor, build)

    deferred._honed_deferred = True  # type: ignore[attr-defined]
    typer_core.build_runtime_param = deferred


_defer_typer_coercion()

JsonOption = Annotated[
    bool, typer.Option("--json", help="Print the machine-readable result (JSON) on stdout.")
]
ReportOption = Annotated[
    Path | None,
    typer.Option("--report", metavar="FILE.html", help="Write a self-contained HTML report."),
]
MetaOption = Annotated[
    list[str] | None,
    typer.Option(
        "--meta",
        metavar="KEY=VALUE",
        help="Record KEY=VALUE (probe=PLT-B, operator=AS, insert=...) in the report's header "
        "and, with --store, in the stored record (probe, cmm, artifact, operator, verdict, lot, "
        "insert, edge, site, scan, name also fill its column; measured_at=ISO-8601 is when "
        "it was measured); repeat it for more entries.",
    ),
]
QuietOption = Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")]
SchedulerOption = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        metavar="ADDR",
        help="Run on Dask (needs the 'scale' extra): local, local:N (N worker processes) or "
        "tcp://HOST:PORT (an existing cluster). Default: in process. Results are identical.",
    ),
]


#: The longest ``error:`` line [characters]: a backstop (messages quote at most ~80 characters
#: of what a file holds), so that no message floods a terminal or a log.
MAX_MESSAGE = 600


def _permission_text(exc: PermissionError) -> str:
    """Say whether a path could not be read, written, reached or created (``exc`` has no mode)."""
    if exc.filename is None:
        return (
            "permission denied; check the permissions of the files and folders named on the "
            "command line"
        )
    path = Path(os.fsdecode(exc.filename))
    parent = path.parent
    if not os.path.lexists(path):
        if os.path.isdir(parent) and not os.access(parent, os.X_OK):
            return (
                f"cannot reach {path}: permission denied on its folder {parent}; check the "
                "folder's permissions"
            )
        return (
            f"cannot create {path}: permission denied in its folder; choose a location you "
            "can write to"
        )
    if not os.access(path, os.R_OK):
        return (
            f"cannot read {path}: permission denied; check the file's permissions or copy it "
            "somewhere you can read it"
        )
    if not os.access(path, os.W_OK):
        return f"cannot write {path}: permission denied; choose a location you can write to"
    return f"permission denied on {path}; check its permissions and those of its folders"


def fail_message(exc: BaseException) -> str:
    """One line for stderr: ``error: <message>`` (whitespace flattened, at most MAX_MESSAGE)."""
    filename = getattr(exc, "filename", None)
    if isinstance(exc, HonedError):
        text = str(exc)
    elif isinstance(exc, FileNotFoundError):
        text = f"file not found: {filename}; check the path"
    elif isinstance(exc, PermissionError):
        text = _permission_text(exc)
    elif isinstance(exc, IsADirectoryError):
        text = f"{filename} is a directory; give a file"
    elif isinstance(exc, NotADirectoryError):
        text = f"{filename}: a folder in this path is a file; check the path"
    elif isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
        text = f"no space left writing {filename}; free some space or choose another location"
    elif isinstance(exc, OSError) and exc.errno == errno.EROFS:
        text = f"{filename} is on a read-only file system; choose a location you can write to"
    else:
        text = f"{exc.__class__.__name__}: {exc}"
    flat = " ".join(text.split())
    if len(flat) > MAX_MESSAGE:
        flat = flat[: MAX_MESSAGE - 1] + "…"
    return "error: " + flat


class Stopped(ClickException):
    """Ctrl-C during a workflow: its message says what was kept; exit code 130."""

    exit_code = 130

    def show(self, file: Any = None) -> None:
        typer.echo(self.message, err=True)


@contextlib.contextmanager
def running() -> Iterator[list[str]]:
    """Around a workflow call: collect its HonedWarnings (``emit`` prints them on stderr).

    Other warnings pass through unchanged.  Ctrl-C inside the workflow ends the command with
    exit code 130 and the workflow's word on what it kept (``interrupted: results so far are
    in ...``).
    """
    from honed.workflows._base import Interrupted

    messages: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", HonedWarning)
        try:
            yield messages
        except Interrupted as exc:
            raise Stopped(str(exc)) from None
    for w in caught:
        if issubclass(w.category, HonedWarning):
            if str(w.message) not in messages:
                messages.append(str(w.message))
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def emit(
    result: Outcome,
    *,
    json_output: bool,
    report: Path | None = None,
    warnings: Sequence[str] = (),
    progress: Progress | None = None,
) -> None:
    """Show a workflow result: warnings on stderr, the text (or ``--json``) on stdout.

    Writes the HTML report first when ``report`` is given.  A result whose text lists its own
    warnings (``text_lists_warnings``) has those left off stderr in text mode.  When part of
    the work failed (``result.failure``) that is raised after the results are shown, so the
    command exits 1 with one ``error:`` line.
    """
    if report is not None:
        from honed.workflows._base import write_report

        write_report(
            result,
            report,
            progress=progress,
            inputs=STATE.inputs or [],
            meta=STATE.meta or {},
            command=STATE.command,
        )
    text = result.summary()
    for message in warnings:
        if json_output or not (result.text_lists_warnings and message in text):
            typer.echo(f"warning: {message}", err=True)
    if json_output:
        import json

        from honed._results import to_jsonable

        document = to_jsonable(result.payload())
        sys.stdout.write(json.dumps(document, indent=2, allow_nan=False) + "\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")
        if report is not None:
            sys.stdout.write(f"report written to {report}\n")
    if result.failure is not None:
        raise InputError(result.failure)


def parse_meta(values: Sequence[str]) -> dict[str, str]:
    """``--meta`` values -> ``{key: value}``.

    Each value is ``KEY=VALUE``; one value may hold several separated by spaces
    (``--meta "probe=PLT-B operator=A. Smith"``): a word without ``=`` belongs to the value
    before it.  Keys are letters, digits, ``_``, ``-`` and ``.``.

    Examples
    --------
    >>> parse_meta(["probe=PLT-B operator=A. Smith", "insert=TPG432-07"])
    {'probe': 'PLT-B', 'operator': 'A. Smith', 'insert': 'TPG432-07'}
    """
    out: dict[str, str] = {}
    key: str | None = None
    for value in values:
        for word in value.split():
            name, sep, rest = word.partition("=")
            if sep and name and all(c.isalnum() or c in "_-." for c in name):
                key = name
                out[key] = rest
            elif key is not None:
                out[key] = f"{out[key]} {word}".strip()
            else:
                raise InputError(
                    f"--meta {value!r} is not KEY=VALUE; write it as, for example, "
                    "--meta probe=PLT-B --meta operator=AS"
                )
    return out


def _first_sentence(text: str) -> str:
    """The first paragraph of a docstring on one line (a verb's line in its area's list)."""
    paragraph = text.strip().split("\n\n", 1)[0]
    return " ".join(paragraph.split())


def _input_values(command: Any, params: dict[str, Any]) -> list[str]:
    """The input files among a verb's parameters: positional arguments, :data:`INPUT_OPTIONS`."""
    found: list[str] = []
    for param in command.params:
        flags = {opt.lstrip("-") for opt in getattr(param, "opts", ())}
        if param.param_type_name != "argument" and not flags & set(INPUT_OPTIONS):
            continue
        value = params.get(param.name)
        for item in value if isinstance(value, list | tuple) else [value]:
            if isinstance(item, str | Path) and Path(item).exists():
                found.append(str(item))
    return found


def _meta_option() -> Any:
    """A fresh ``--meta`` option object, made by typer from a signature (its supported way)."""
    helper = typer.Typer(add_completion=False)

    @helper.command()
    def _holder(meta: MetaOption = None) -> None:  # pragma: no cover - never called
        """Only its signature is used."""

    return next(p for p in typer.main.get_command(helper).params if p.name == "meta")


def prepare_commands(command: Any, path: tuple[str, ...] = ()) -> None:
    """Make an area's commands file-ready: whole-sentence help, ``--meta`` and report headers.

    Every verb's line in its area's list is the first paragraph of its docstring, whole (not
    cut at ``"Eqs."``); every verb with ``--report`` gets ``--meta KEY=VALUE`` (repeatable);
    its report's header lists the input files (positional arguments and
    :data:`INPUT_OPTIONS`) with their SHA-256, the metadata and the command as typed.
    """
    subcommands = getattr(command, "commands", None)
    if subcommands is not None:
        for name, sub in subcommands.items():
            if sub.short_help is None and sub.help:
                sub.short_help = _first_sentence(sub.help)
            prepare_commands(sub, (*path, name))
        return
    names = [p.name for p in command.params]
    if "report" not in names or "meta" in names:
        return
    command.params.insert(names.index("report") + 1, _meta_option())
    original = command.callback

    def callback(*args: Any, meta: Sequence[str] | None = None, **kwargs: Any) -> Any:
        STATE.meta = parse_meta(meta or ())
        STATE.inputs = _input_values(command, kwargs)
        return original(*args, **kwargs)

    command.callback = callback


def parse_vector(text: str, *, name: str, size: int = 3) -> tuple[float, ...]:
    """Parse ``"x,y,z"`` into floats, with a clear message on mistakes."""
    parts = [p.strip() for p in text.split(",")]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != size:
        raise HonedError(
            f"{name} must be {size} comma-separated numbers such as "
            f"{','.join(['0'] * size)}; got {text!r}"
        )
    return values


def line_progress(prefix: str, *, quiet: bool = False) -> Progress:
    """A :class:`~honed.workflows._base.Progress` that prints one line per task on stderr.

    ``prefix: description ...`` when a task starts and ``... done in 2.1 s`` when it ends, on a
    terminal or not (``make demo`` shows each part of the demo as it goes).
    """
    import time

    from honed.workflows._base import SILENT, Progress

    if quiet:
        return SILENT

    class _Lines(Progress):
        @contextlib.contextmanager
        def task(self, description: str, total: int | None) -> Iterator[Callable[[int], None]]:
            start = time.perf_counter()
            sys.stderr.write(f"{prefix}: {description} ...\n")
            sys.stderr.flush()
            yield lambda n: None
            sys.stderr.write(
                f"{prefix}: {description} done in {time.perf_counter() - start:.1f} s\n"
            )
            sys.stderr.flush()

    return _Lines()


def terminal_progress(*, quiet: bool = False) -> Progress:
    """A :class:`~honed.workflows._base.Progress` that draws rich bars on stderr (a terminal).

    Silent when ``quiet`` or when stderr is not a terminal.
    """
    from honed.workflows._base import SILENT, Progress

    if quiet or not sys.stderr.isatty():
        return SILENT

    class _Bars(Progress):
        @contextlib.contextmanager
        def task(self, description: str, total: int | None) -> Iterator[Callable[[int], None]]:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                TextColumn,
                TimeRemainingColumn,
            )
            from rich.progress import Progress as Bar

            columns = (
                TextColumn("{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TimeRemainingColumn(),
            )
            with Bar(*columns, console=Console(stderr=True), transient=True) as bar:
                job = bar.add_task(description, total=total)
                yield lambda n: bar.advance(job, n)

    return _Bars()
