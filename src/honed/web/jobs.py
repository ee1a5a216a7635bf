"""Edge-radius batch jobs: run in a thread, report progress, cancel, keep what finished.

A job runs :func:`honed.workflows.edge.radius` on a workspace's profile files with ``out=`` a
JSON Lines file in the workspace's ``results/`` folder, so every measured file is on disk as
soon as it is done: a page reload asks for the job again by id, and a cancelled job keeps its
finished records (the stream is what the command line's ``--out`` writes, and resumes).
With ``honed serve --scheduler ADDR`` the batch runs on that Dask cluster, as the command
line's does.
"""

from __future__ import annotations

import contextlib
import inspect
import json
import secrets
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from honed.errors import HonedError, InputError
from honed.web.workspaces import NotFound, Workspace
from honed.workflows import Progress

__all__ = ["Cancelled", "EdgeJob", "Jobs", "MAX_RUNNING"]

#: Jobs running at once; another start is refused until one ends (each holds a core).
MAX_RUNNING = 2
#: Jobs remembered (finished ones beyond this are forgotten, oldest first).
MAX_JOBS = 200


class Cancelled(KeyboardInterrupt):
    """Raised inside the workflow's progress callback when the user cancels."""


class _JobProgress(Progress):
    def __init__(self, job: EdgeJob) -> None:
        self.job = job

    @contextlib.contextmanager
    def task(self, description: str, total: int | None) -> Iterator[Callable[[int], None]]:
        job = self.job
        job.total = total if total is not None else job.total

        def advance(n: int) -> None:
            job.done += int(n)
            if job.cancel_requested.is_set():
                raise Cancelled

        yield advance


@dataclass
class EdgeJob:
    """One batch of edge-radius measurements and its state."""

    id: str
    workspace: Workspace
    files: list[str]
    options: dict[str, Any]
    record: bool = False
    fields: dict[str, str] = field(default_factory=dict)
    status: str = "queued"  # queued | running | finished | cancelled | failed
    done: int = 0
    total: int = 0
    message: str = ""
    stored: dict[str, Any] | None = None
    started: float = field(default_factory=time.time)
    finished: float | None = None
    cancel_requested: threading.Event = field(default_factory=threading.Event)
    _records: list[dict[str, Any]] = field(default_factory=list)
    _failures: list[dict[str, Any]] = field(default_factory=list)
    _offset: int = 0
    _read_lock: threading.Lock = field(default_factory=threading.Lock)

    @property
    def stream(self) -> Path:
        return self.workspace.results / f"edge-job-{self.id}.jsonl"

    def _relative(self, value: Any) -> Any:
        prefix = str(self.workspace.inputs) + "/"
        if isinstance(value, str) and value.startswith(prefix):
            return value[len(prefix) :]
        return value

    def _read(self) -> None:
        """Parse the complete lines the stream has gained since the last call."""
        with self._read_lock:
            try:
                with open(self.stream, "rb") as handle:
                    handle.seek(self._offset)
                    data = handle.read()
            except FileNotFoundError:
                return
            end = data.rfind(b"\n") + 1
            self._offset += end
            for line in data[:end].splitlines():
                if not line.strip():
                    continue
                try:
                    entry = json.loads(line)
                except ValueError:
                    continue
                if not isinstance(entry, dict):
                    continue
                entry["file"] = self._relative(entry.get("file"))
                entry["path"] = self._relative(entry.get("path"))
                if "error" in entry:
                    entry["error"] = str(entry["error"]).replace(
                        str(self.workspace.inputs) + "/", ""
                    )
                    self._failures.append(entry)
                else:
                    self._records.append(entry)

    def records(self) -> list[dict[str, Any]]:
        self._read()
        return list(self._records)

    def to_dict(self, *, offset: int = 0) -> dict[str, Any]:
        """The job's state: status, counts, the records from ``offset`` on, failures."""
        self._read()
        return {
            "job": self.id,
            "workspace": self.workspace.id,
            "status": self.status,
            "done": self.done,
            "total": self.total,
            "measured": len(self._records),
            "failed": len(self._failures),
            "message": self.message,
            "offset": offset,
            "records": self._records[offset:],
            "failures": list(self._failures),
            "stored": self.stored,
            "elapsed_s": (self.finished or time.time()) - self.started,
            "options": self.options,
            "units": {"radius_um": "um", "elapsed_s": "s"},
        }


class Jobs:
    """The edge jobs of one server."""

    def __init__(self, *, scheduler: str | None = None, store: str | None = None) -> None:
        self.scheduler = scheduler
        self.store = store
        self._jobs: dict[str, EdgeJob] = {}
        self._lock = threading.Lock()
        self._threads: list[threading.Thread] = []

    def get(self, jid: str) -> EdgeJob:
        with self._lock:
            job = self._jobs.get(str(jid))
        if job is None:
            raise NotFound(
                f"job {str(jid)[:40]!r} does not exist (the server was restarted?); start it again"
            )
        return job

    def running(self) -> int:
        with self._lock:
            return sum(j.status in ("queued", "running") for j in self._jobs.values())

    def start(
        self,
        workspace: Workspace,
        files: list[str],
        *,
        options: dict[str, Any],
        record: bool,
        fields: dict[str, str],
    ) -> EdgeJob:
        if self.running() >= MAX_RUNNING:
            raise Busy(
                f"{MAX_RUNNING} edge jobs are running already; wait for one to finish or cancel one"
            )
        paths = [workspace.input(name) for name in files]
        job = EdgeJob(
            id=secrets.token_hex(8),
            workspace=workspace,
            files=files,
            options=options,
            record=record,
            fields=fields,
            total=len(paths),
        )
        with self._lock:
            finished = [j for j in self._jobs.values() if j.finished is not None]
            for old in sorted(finished, key=lambda j: j.started)[
                : max(0, len(self._jobs) - MAX_JOBS)
            ]:
                self._jobs.pop(old.id, None)
            self._jobs[job.id] = job
        thread = threading.Thread(
            target=self._run, args=(job, paths), name=f"honed-edge-{job.id}", daemon=True
        )
        self._threads.append(thread)
        thread.start()
        return job

    def _run(self, job: EdgeJob, paths: list[Path]) -> None:
        from honed.workflows.edge import radius

        job.status = "running"
        inputs, results = str(job.workspace.inputs) + "/", str(job.workspace.results) + "/"
        status, message = "failed", ""
        try:
            result = radius(
                paths,
                out=job.stream,
                scheduler=self.scheduler,
                progress=_JobProgress(job),
                **job.options,
            )
            status = "finished"
            message = result.summary().splitlines()[-1]
        except KeyboardInterrupt:  # Cancelled, or Interrupted from the workflow
            status = "cancelled"
            message = f"cancelled after {len(job.records())} measured file(s); they are kept"
        except HonedError as exc:
            message = str(exc)
        except Exception as exc:  # noqa: BLE001 - the job reports it, the server goes on
            message = f"the job failed unexpectedly: {type(exc).__name__}: {exc}"
        if job.record and status in ("finished", "cancelled"):
            try:
                job.stored = self._record(job)
            except HonedError as exc:
                message += f"; not stored: {exc}"
        # status last: a client that sees "finished" also sees what was stored
        job.message = message.replace(inputs, "").replace(results, "")
        job.finished = time.time()
        job.status = status

    def _record(self, job: EdgeJob) -> dict[str, Any]:
        """Store the job's records as ``honed edge radius --store`` does (same keys, options
        and columns: a rerun from the command line adds nothing)."""
        from honed.workflows.edge import radius
        from honed.workflows.store import EdgeRecorder

        records = [rec for rec in job.records() if rec.get("sha256")]
        if not records:
            raise InputError("no measured file to store")
        defaults = {
            name: param.default
            for name, param in inspect.signature(radius).parameters.items()
            if name in ("units", "method", "residual", "rake_side", "positions_um")
        }
        options = {**defaults, **{k: v for k, v in job.options.items() if k in defaults}}
        recorder = EdgeRecorder.open(
            self.store,
            meta={k: v for k, v in job.fields.items() if v},
            method=options["method"],
            residual=options["residual"],
            rake_side=options["rake_side"],
            units=options["units"],
            positions_um=options["positions_um"],
        )
        try:
            for rec in records:
                recorder.add(rec)
            recorder.flush()
        finally:
            recorder.target.store.close()
        return {
            "store": recorder.url,
            "inserted": recorder.inserted,
            "skipped": recorder.skipped,
        }

    def close(self, timeout: float = 10.0) -> None:
        """Cancel every running job and wait for them (keeps what they finished)."""
        with self._lock:
            jobs = list(self._jobs.values())
        for job in jobs:
            job.cancel_requested.set()
        for thread in self._threads:
            thread.join(timeout)


class Busy(InputError):
    """Too many jobs at once (HTTP 429)."""
