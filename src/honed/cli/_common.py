"""Shared command-line mechanism: --json / --report output, progress, error text."""

from __future__ import annotations

import contextlib
import json
import os
import sys
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

from honed._results import to_jsonable
from honed.errors import HonedError, HonedWarning
from honed.io.atomic import open_atomic
from honed.report import Section, write_report

__all__ = [
    "STATE",
    "JsonOption",
    "QuietOption",
    "ReportOption",
    "SchedulerOption",
    "emit",
    "fail_message",
    "parse_vector",
    "progress",
    "relay_warnings",
    "progress_callback",
    "write_text_atomic",
]

T = TypeVar("T")


@dataclass
class _State:
    debug: bool = False


STATE = _State()

JsonOption = Annotated[
    bool, typer.Option("--json", help="Print the machine-readable result (JSON) on stdout.")
]
ReportOption = Annotated[
    Path | None,
    typer.Option("--report", metavar="FILE.html", help="Write a self-contained HTML report."),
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


def fail_message(exc: BaseException) -> str:
    """One line for stderr: ``error: <message>``."""
    if isinstance(exc, HonedError):
        text = str(exc)
    elif isinstance(exc, FileNotFoundError):
        text = f"file not found: {exc.filename}; check the path"
    elif isinstance(exc, PermissionError):
        text = f"permission denied: {exc.filename}; choose a location you can write to"
    elif isinstance(exc, IsADirectoryError):
        text = f"{exc.filename} is a directory; give a file"
    else:
        text = f"{exc.__class__.__name__}: {exc}"
    return f"error: {text}"


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file and a rename."""
    target = Path(path)
    with open_atomic(target) as handle:
        handle.write(text)
    return target


def emit(
    result: Mapping[str, Any] | Sequence[Any],
    *,
    text: str,
    json_output: bool,
    report: Path | None = None,
    report_title: str = "honed report",
    sections: Callable[[], Sequence[Section]] | None = None,
) -> None:
    """Print ``text`` (or the JSON ``result``) and write the HTML report when asked.

    Every JSON object result must carry a ``"units"`` object (DESIGN.md); arrays carry it in
    each element.
    """
    if report is not None:
        if sections is None:
            raise HonedError("this command has no report; drop --report")
        write_report(report, report_title, sections())
    if json_output:
        sys.stdout.write(json.dumps(to_jsonable(result), indent=2, allow_nan=False) + "\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")
        if report is not None:
            sys.stdout.write(f"report written to {report}\n")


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


@contextlib.contextmanager
def relay_warnings(*, echo: bool = True) -> Iterator[list[str]]:
    """Collect the core's HonedWarnings; print each as ``warning: ...`` on stderr when ``echo``.

    Yields the list the messages are collected in (for JSON results and text summaries, which
    may list them already and pass ``echo=False``).  Other warnings pass through unchanged.
    """
    messages: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", HonedWarning)
        yield messages
    for w in caught:
        if issubclass(w.category, HonedWarning):
            messages.append(str(w.message))
            if echo:
                typer.echo(f"warning: {w.message}", err=True)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


@contextlib.contextmanager
def _progress_bar(total: int | None, description: str) -> Iterator[Callable[[int], None]]:
    """A transient rich progress bar on stderr; yields ``advance(n)``."""
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(description, total=total)
        yield lambda n: bar.advance(task, n)


def progress(
    items: Iterable[T], *, total: int | None = None, description: str = "", quiet: bool = False
) -> Iterator[T]:
    """Yield ``items``, showing a rich progress bar on stderr when it is a terminal."""
    if quiet or not sys.stderr.isatty():
        yield from items
        return
    with _progress_bar(total, description) as advance:
        for item in items:
            yield item
            advance(1)


@contextlib.contextmanager
def progress_callback(
    *, total: int, description: str = "", quiet: bool = False
) -> Iterator[Callable[[int], None]]:
    """Yield an ``advance(n)`` callable driving a rich progress bar on stderr.

    The bar is shown only when stderr is a terminal and ``quiet`` is false; otherwise the
    callable does nothing.  Pass it as ``progress=`` to :mod:`honed.parallel` functions.
    """
    if quiet or not sys.stderr.isatty():
        yield lambda n: None
        return
    with _progress_bar(total, description) as advance:
        yield advance
