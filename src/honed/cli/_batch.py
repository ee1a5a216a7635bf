"""File batches for the command line: expand folders and globs, stream results, resume.

``honed edge radius`` over thousands of profiles is the main user: :func:`expand_inputs`
turns the arguments (files, folders, glob patterns) into a file list, :func:`run_file_batch`
runs a batched per-file function on :mod:`honed.parallel` (in process or on Dask) and writes
every record to a JSON Lines or CSV stream (:mod:`honed.io.stream`) as soon as it is computed,
so a crash or Ctrl-C keeps everything already finished and a rerun of the same command skips
the files that already have a result.  A file that fails (unreadable, corrupt, no edge) is
recorded with its name and message; the rest of the batch completes.
"""

from __future__ import annotations

import glob
import math
import os
import re
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

from honed.errors import InputError
from honed.parallel import ItemFailure, iter_items, open_scheduler
from honed.workloads import EDGE_RADIUS_FIELDS, FIT_GROUP, edge_radius_records

__all__ = [
    "EDGE_RADIUS_FIELDS",
    "BatchSummary",
    "edge_radius_batch",
    "edge_radius_records",
    "expand_inputs",
    "run_file_batch",
]

#: Profile file suffixes picked from a folder.
PROFILE_SUFFIXES = (".csv", ".x3p")
_GLOB_CHARS = set("*?[")
_AT_POSITION = re.compile(r"@[-+0-9.eE]+um$")


def expand_inputs(
    inputs: Iterable[str | os.PathLike[str]],
    *,
    suffixes: Sequence[str] = PROFILE_SUFFIXES,
    what: str = "profile",
) -> list[Path]:
    """Files named by ``inputs``: files as given, folders' files with ``suffixes``, globs.

    Parameters
    ----------
    inputs : iterable of path-like
        Files, folders (their files ending in ``suffixes``, sorted, not recursive) and glob
        patterns (``scans/**/*.csv``; quote them so the shell leaves them alone).
    suffixes : sequence of str
        Suffixes taken from a folder (lower case).
    what : str
        What the files hold, for messages.

    Returns
    -------
    list of Path
        In argument order, each file once.

    Raises
    ------
    InputError
        No inputs, a folder without such files, a pattern matching nothing.  A named file that
        does not exist is kept (its failure is recorded with its name in the batch).
    """
    out: list[Path] = []
    seen: set[str] = set()

    def add(path: Path) -> None:
        key = os.path.normpath(str(path))
        if key not in seen:
            seen.add(key)
            out.append(path)

    listed = [str(i) for i in inputs]
    if not listed:
        raise InputError(f"give at least one {what} file, folder or glob pattern")
    for text in listed:
        path = Path(text)
        if path.is_dir():
            files = sorted(
                p for p in path.iterdir() if p.is_file() and p.suffix.lower() in suffixes
            )
            if not files:
                raise InputError(
                    f"folder {path} has no {what} files ({', '.join(suffixes)}); check the "
                    f"folder or give the files"
                )
            for p in files:
                add(p)
        elif _GLOB_CHARS & set(text) and not path.exists():
            matches = sorted(glob.glob(text, recursive=True))
            files = [Path(m) for m in matches if Path(m).is_file()]
            if not files:
                raise InputError(f"pattern {text!r} matches no {what} file; check the pattern")
            for p in files:
                add(p)
        else:
            add(path)
    return out


@dataclass
class BatchSummary:
    """What a batch did: counts, the failures and the records computed in this run."""

    total: int
    skipped: int
    computed: int
    failures: list[ItemFailure] = field(default_factory=list)
    records: list[dict[str, Any]] = field(default_factory=list)
    out: Path | None = None

    def text(self) -> str:
        """One-paragraph summary for the terminal."""
        parts = [f"{self.computed} of {self.total} file(s) measured"]
        if self.skipped:
            parts.append(f"{self.skipped} already in {self.out} (skipped)")
        if self.failures:
            parts.append(f"{len(self.failures)} failed")
        lines = ["; ".join(parts)]
        lines.extend(f"failed: {f.item}: {f.error}" for f in self.failures)
        if self.out is not None:
            lines.append(f"results in {self.out}")
        return "\n".join(lines)


def run_file_batch(
    func: Callable[[list[Path]], list[Any]],
    files: Sequence[Path],
    *,
    out: Path | None = None,
    columns: Sequence[str] = EDGE_RADIUS_FIELDS,
    scheduler: Any = None,
    batch_size: int | None = None,
    progress: Callable[[int], None] | None = None,
    resume: bool = True,
) -> BatchSummary:
    """Run the batched per-file ``func`` over ``files``, streaming records to ``out``.

    Parameters
    ----------
    func : callable ``(list of Path) -> list of record or exception``
        Such as ``functools.partial(edge_radius_records, units="um")``; picklable for Dask.
    files : sequence of Path
    out : Path, optional
        ``.jsonl`` or ``.csv`` result stream; with ``resume`` the files already recorded
        there successfully are skipped.
    columns : sequence of str
        CSV columns after ``file`` (``error`` is added).
    scheduler : str or None
        ``None`` in process, ``local[:N]`` or ``tcp://HOST:PORT`` on Dask.
    batch_size : int, optional
        Files per task.  By default a multiple of :data:`honed.workloads.FIT_GROUP` (64, the
        files fitted together): one group per task in process (results stream group by
        group), up to 16 groups per task on Dask (about four tasks per worker, so the
        scheduling cost per task stays small).  Tasks start on the group grid, so the fitted
        groups -- and the results -- are the same whatever the scheduler.
    progress : callable, optional
        Advance callback (files finished).
    resume : bool
        Keep and extend an existing ``out``.

    Returns
    -------
    BatchSummary
        ``records`` in file order (only those computed in this run).
    """
    stream = None
    if out is not None:
        from honed.io.stream import open_result_stream

        stream = open_result_stream(out, key="file", columns=list(columns), resume=resume)
    try:
        # an areal scan's records are named PATH@POSum: the file is done when they are
        done = {_AT_POSITION.sub("", key) for key in stream.done} if stream is not None else set()
        todo = [f for f in files if str(f) not in done]
        summary = BatchSummary(
            total=len(files), skipped=len(files) - len(todo), computed=0, out=out
        )
        found: dict[int, Any] = {}
        if progress is not None and summary.skipped:
            progress(summary.skipped)
        with open_scheduler(scheduler) as executor:
            size = batch_size
            if size is None:
                groups = 1
                if executor.is_dask:
                    per_worker = math.ceil(len(todo) / (4 * executor.slots * FIT_GROUP))
                    groups = min(16, max(1, per_worker))
                size = groups * FIT_GROUP
            for index, value in iter_items(
                func,
                todo,
                scheduler=executor,
                on_error="record",
                batch_size=size,
                batched=True,
                progress=progress,
            ):
                if isinstance(value, ItemFailure):
                    record: dict[str, Any] = {"file": str(value.item), "error": value.error}
                    summary.failures.append(value)
                    if stream is not None:
                        stream.write(record)
                    continue
                summary.computed += 1
                found[index] = value
                for record in value if isinstance(value, list) else [value]:
                    if stream is not None:
                        stream.write(record)
        summary.records = [
            r
            for i in sorted(found)
            for r in (found[i] if isinstance(found[i], list) else [found[i]])
        ]
        position = {str(f): i for i, f in enumerate(todo)}
        summary.failures.sort(key=lambda f: position.get(str(f.item), 0))
    except KeyboardInterrupt:
        if stream is not None:
            stream.close()
            sys.stderr.write(f"interrupted: results so far are in {out}; rerun to resume\n")
        raise
    finally:
        if stream is not None:
            stream.close()
    return summary


def edge_radius_batch(
    inputs: Iterable[str | os.PathLike[str]],
    *,
    units: str = "um",
    method: str = "global",
    residual: str = "vertical",
    rake_side: str = "left",
    positions_um: Sequence[float] = (0.0,),
    out: Path | None = None,
    scheduler: Any = None,
    progress: Callable[[int], None] | None = None,
) -> BatchSummary:
    """``honed edge radius`` over files, folders and globs (see :func:`run_file_batch`)."""
    from honed._validation import check_choice

    check_choice(units, ("um", "mm"), name="units")
    files = expand_inputs(inputs)
    func = partial(
        edge_radius_records,
        units=units,
        method=method,
        residual=residual,
        rake_side=rake_side,
        positions_um=tuple(positions_um),
    )
    return run_file_batch(func, files, out=out, scheduler=scheduler, progress=progress)


def _fmt(value: float | None, spec: str) -> str:
    """A number for the text table; ``-`` where the JSON has null (NaN)."""
    width = "".join(c for c in spec.split(".")[0] if c.isdigit())
    return format("-", f">{width}") if value is None else format(value, spec)


def edge_radius_command(
    inputs: Sequence[str],
    *,
    units: str,
    method: str,
    residual: str,
    rake_side: str,
    positions_um: Sequence[float],
    out: Path | None,
    scheduler: str | None,
    json_output: bool,
    report: Path | None,
    quiet: bool,
) -> None:
    """``honed edge radius ... --out FILE | --scheduler ADDR``: the streamed batch.

    Prints the records (``--json``: the DESIGN.md array, failed files as
    ``{"file", "error"}`` objects) or a summary, and exits 1 when any file failed -- after
    every other file has been measured and written.
    """
    from honed.cli._common import emit, progress_callback

    if report is not None:
        raise InputError(
            "--report is not available with --out/--scheduler (a batch can hold thousands of "
            "files); run the report on a few files without --out/--scheduler"
        )
    files = expand_inputs(inputs)
    with progress_callback(total=len(files), description="edge radius", quiet=quiet) as advance:
        summary = edge_radius_batch(
            files,
            units=units,
            method=method,
            residual=residual,
            rake_side=rake_side,
            positions_um=positions_um,
            out=out,
            scheduler=scheduler,
            progress=advance,
        )
    records: list[dict[str, Any]] = list(summary.records)
    records += [{"file": str(f.item), "error": f.error} for f in summary.failures]
    lines = [f"{'file':<40} {'r [µm]':>10} {'± [µm]':>8} {'β [°]':>7} {'K':>6}  conv"]
    for r in summary.records:
        name = r["file"] if len(r["file"]) <= 40 else "…" + r["file"][-39:]
        lines.append(
            f"{name:<40} {_fmt(r['radius_um'], '>10.3f')} {_fmt(r['radius_stderr_um'], '>8.3f')} "
            f"{_fmt(r['wedge_angle_deg'], '>7.2f')} {_fmt(r['k_factor'], '>6.3f')}  "
            f"{'yes' if r['converged'] else 'NO'}"
        )
    lines.append(summary.text())
    emit(records, text="\n".join(lines), json_output=json_output)
    if summary.failures:
        first = summary.failures[0]
        where = f"; every result is in {out}" if out is not None else ""
        raise InputError(
            f"{len(summary.failures)} of {summary.total} file(s) failed, the first "
            f"{first.item}: {first.error}{where}"
        )
