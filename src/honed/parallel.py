"""One execution layer for batch and Monte Carlo work: in process by default, Dask on request.

Every batch workload of honed (probe Monte Carlo, design sweeps, edge-radius file batches,
desirability robustness) goes through two functions:

- :func:`map_chunks` -- random work split over a **fixed logical block grid**: block ``i`` of
  ``block_size`` items is computed by ``func(n_i, seeds[i])`` with
  ``seeds = numpy.random.SeedSequence(seed).spawn(n_blocks)``.  The result depends only on
  ``seed``, ``n_items`` and ``block_size``, never on the scheduler, the number of workers or
  how blocks are grouped into tasks, so a run on a cluster is bit-for-bit the in-process run.
- :func:`map_items` / :func:`iter_items` -- one call per item (a file, a design point), grouped
  into tasks; with ``on_error="record"`` a failing item becomes an :class:`ItemFailure` naming
  the item while the rest of the batch completes.

The scheduler is ``None`` (in process: chunked and vectorized, Dask is never imported),
``"local"`` / ``"local:N"`` (a :class:`dask.distributed.LocalCluster` with ``N`` worker
processes on 127.0.0.1, started and stopped around the work), ``"tcp://HOST:PORT"`` (an existing
Dask scheduler), or an open :class:`Executor` from :func:`open_scheduler` (to reuse one cluster
for many calls).  The Dask modes need the optional ``scale`` extra
(``pip install 'honed[scale]'``).  Dask reschedules the tasks of a worker that dies, so a
killed worker costs time, not results.

Examples
--------
>>> import numpy as np
>>> from honed.parallel import map_chunks, stack_chunks
>>> def draw(n, seed):
...     return np.random.default_rng(seed).normal(size=n)
>>> blocks = map_chunks(draw, 10, block_size=4, seed=1)
>>> [len(b) for b in blocks]
[4, 4, 2]
>>> x = stack_chunks(blocks)
>>> bool(np.array_equal(x, stack_chunks(map_chunks(draw, 10, block_size=4, seed=1))))
True
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Literal, TypeVar

import numpy as np

from honed._validation import check_choice
from honed.errors import HonedError, InputError

__all__ = [
    "Executor",
    "ItemFailure",
    "SchedulerSpec",
    "iter_chunks",
    "iter_items",
    "map_chunks",
    "map_items",
    "open_scheduler",
    "parse_scheduler",
    "stack_chunks",
]

T = TypeVar("T")
R = TypeVar("R")

#: Seconds to wait for an existing Dask scheduler before giving up (``HONED_DASK_TIMEOUT``).
CONNECT_TIMEOUT_S = 10.0
#: Local worker processes at most, per CPU core: each is a Python process with numpy and scipy
#: loaded (about 150 MB), and more processes than cores only share them.
MAX_WORKERS_PER_CORE = 4

_INSTALL_HINT = "install the optional 'scale' extra: pip install 'honed[scale]'"
_SCHEDULER_FORMS = "use 'local', 'local:N' (N worker processes) or 'tcp://HOST:PORT'"
_TCP = re.compile(r"^tcp://(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9.\-]*[A-Za-z0-9])?)"
                  r":(?P<port>[0-9]{1,5})$")  # fmt: skip


# --------------------------------------------------------------------------------- schedulers


@dataclass(frozen=True, slots=True)
class SchedulerSpec:
    """A parsed scheduler address.

    ``kind`` is ``"inprocess"``, ``"local"`` (``n_workers`` worker processes started here) or
    ``"address"`` (connect to ``address``).
    """

    kind: Literal["inprocess", "local", "address"]
    n_workers: int | None = None
    address: str | None = None

    def __str__(self) -> str:
        if self.kind == "local":
            return f"local:{self.n_workers}"
        if self.kind == "address":
            return str(self.address)
        return "in-process"


def parse_scheduler(text: str | None) -> SchedulerSpec:
    """Parse a ``--scheduler`` value.

    Parameters
    ----------
    text : str or None
        ``None``, ``""``, ``"none"`` or ``"inprocess"`` (in process); ``"local"`` (one worker
        process per CPU core) or ``"local:N"``; ``"tcp://HOST:PORT"``.

    Returns
    -------
    SchedulerSpec

    Raises
    ------
    InputError
        The text is none of these forms, ``N`` is not a positive integer or the port is out of
        range.

    Examples
    --------
    >>> parse_scheduler("local:2")
    SchedulerSpec(kind='local', n_workers=2, address=None)
    >>> str(parse_scheduler("tcp://127.0.0.1:8786"))
    'tcp://127.0.0.1:8786'
    >>> parse_scheduler(None).kind
    'inprocess'
    """
    if text is None:
        return SchedulerSpec("inprocess")
    if not isinstance(text, str):
        raise InputError(
            f"scheduler must be a string; got {type(text).__name__}; {_SCHEDULER_FORMS}"
        )
    value = text.strip()
    if value.lower() in {"", "none", "inprocess", "in-process"}:
        return SchedulerSpec("inprocess")
    if value == "local" or value.startswith("local:"):
        if value == "local":
            return SchedulerSpec("local", n_workers=max(1, os.cpu_count() or 1))
        count = value[len("local:") :]
        if not count.isdigit() or int(count) < 1:
            raise InputError(
                f"scheduler {text!r}: the worker count after 'local:' must be a positive "
                f"integer such as local:2"
            )
        cores = max(1, os.cpu_count() or 1)
        limit = MAX_WORKERS_PER_CORE * cores
        if len(count) > 6 or int(count) > limit:
            raise InputError(
                f"scheduler {text!r}: at most {limit} local workers on this machine "
                f"({MAX_WORKERS_PER_CORE} per CPU core; each worker process takes about 150 MB "
                f"and more than the cores only share them); use local:{cores}"
            )
        return SchedulerSpec("local", n_workers=int(count))
    match = _TCP.match(value)
    if match is None:
        raise InputError(f"scheduler {text!r} is not a scheduler address; {_SCHEDULER_FORMS}")
    port = int(match["port"])
    if not 1 <= port <= 65535:
        raise InputError(f"scheduler {text!r}: port {port} is out of range; use 1 to 65535")
    return SchedulerSpec("address", address=value)


def _import_distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise InputError(
            f"running on a Dask scheduler needs Dask distributed; {_INSTALL_HINT}"
        ) from None
    return distributed


class Executor:
    """Runs tasks in process or on a Dask cluster; get one from :func:`open_scheduler`.

    ``slots`` is the number of tasks that can run at once (1 in process, the total worker
    threads on a cluster); ``description`` says where the work runs.
    """

    def __init__(self, client: Any = None, *, description: str = "in-process") -> None:
        self._client = client
        self.description = description

    @property
    def is_dask(self) -> bool:
        """Whether tasks run on a Dask cluster."""
        return self._client is not None

    @property
    def slots(self) -> int:
        """How many tasks run at once."""
        if self._client is None:
            return 1
        return max(1, sum(self._client.nthreads().values()))

    def imap_unordered(self, func: Callable[[T], R], tasks: Sequence[T]) -> Iterator[tuple[int, R]]:
        """Yield ``(index, func(task))`` as tasks finish (in order when in process)."""
        if self._client is None:
            for index, task in enumerate(tasks):
                yield index, func(task)
            return
        distributed = _import_distributed()
        futures = self._client.map(func, list(tasks), pure=False)
        where = {future.key: i for i, future in enumerate(futures)}
        try:
            for future in distributed.as_completed(futures, loop=self._client.loop):
                try:
                    value = future.result()
                except distributed.KilledWorker as exc:
                    raise HonedError(
                        f"Dask workers died {exc.allowed_failures + 1} times running one task; "
                        f"check the workers' memory limit and logs, or run with fewer items "
                        f"per task"
                    ) from None
                yield where[future.key], value
        finally:
            self._client.cancel(futures)


@contextlib.contextmanager
def _worker_environment() -> Iterator[None]:
    """Spawn local workers without Dask's ``MALLOC_TRIM_THRESHOLD_=65536`` and profiler.

    Dask sets it so that workers give memory back to the system; it also switches off glibc's
    adaptive mmap threshold, so every numpy temporary above 128 kB is mmap'd and unmapped
    again: the vectorized edge-radius fit ran at half speed on a worker (683 vs 1216 profiles/s
    measured in one process with and without it).  One thread per worker (OMP, MKL, OpenBLAS)
    is kept.
    """
    import dask

    key = "distributed.nanny.pre-spawn-environ"
    environ = dict(dask.config.get(key, default={}) or {})
    environ.pop("MALLOC_TRIM_THRESHOLD_", None)
    # the statistical profiler (for the dashboard, which is off) wakes every 10 ms and takes
    # the GIL from the task: 924 vs 1164 files/s of the edge batch on one worker, best of two
    settings = {key: environ, "distributed.worker.profile.enabled": False}
    with dask.config.set(settings):
        yield


@contextlib.contextmanager
def _main_script_hidden() -> Iterator[None]:
    """Start worker processes without re-running the main script in each of them.

    Worker processes are spawned; multiprocessing makes each one import the parent's main
    script first (``__mp_main__``).  For the ``honed`` command that is the whole command line
    (typer, rich, the report stack: seconds per worker), and the workers need none of it: tasks
    are honed functions, and functions defined in a main script travel by value (cloudpickle).
    So the script's path is hidden while the cluster starts.  Modules run with ``-m`` are left
    alone.
    """
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if main is None or path is None or getattr(main, "__spec__", None) is not None:
        yield
        return
    del main.__file__
    try:
        yield
    finally:
        main.__file__ = path


def _client_executor(client: Any) -> Executor:
    return Executor(client, description=f"dask {client.scheduler.address}")


@contextlib.contextmanager
def open_scheduler(scheduler: str | Executor | Any | None = None) -> Iterator[Executor]:
    """Open the execution context for ``scheduler`` and close what it started.

    Parameters
    ----------
    scheduler : str, Executor, dask.distributed.Client or None
        See :func:`parse_scheduler`.  An :class:`Executor` or a ``Client`` is used as it is
        and left open.

    Yields
    ------
    Executor

    Raises
    ------
    InputError
        Malformed address, Dask not installed, or the scheduler cannot be reached.

    Examples
    --------
    >>> with open_scheduler(None) as executor:
    ...     executor.slots, executor.is_dask
    (1, False)
    """
    if isinstance(scheduler, Executor):
        yield scheduler
        return
    if scheduler is not None and not isinstance(scheduler, str):
        if hasattr(scheduler, "submit") and hasattr(scheduler, "nthreads"):
            yield _client_executor(scheduler)
            return
        raise InputError(
            f"scheduler must be a string, an Executor or a dask Client; got "
            f"{type(scheduler).__name__}; {_SCHEDULER_FORMS}"
        )
    spec = parse_scheduler(scheduler)
    if spec.kind == "inprocess":
        yield Executor()
        return
    distributed = _import_distributed()
    import logging

    if spec.kind == "local":
        try:
            with _worker_environment(), _main_script_hidden():
                cluster = distributed.LocalCluster(
                    n_workers=spec.n_workers,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                    scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},  # no fixed port 8787
                    silence_logs=logging.ERROR,
                )
        except (RuntimeError, OSError) as exc:
            raise HonedError(
                f"could not start a local Dask cluster with {spec.n_workers} worker(s) ({exc}); "
                f"a script that does so must guard its entry point with "
                f"`if __name__ == '__main__':`, or run in process without a scheduler"
            ) from None
        try:
            client = distributed.Client(cluster, set_as_default=False)
            try:
                yield Executor(client, description=f"dask local:{spec.n_workers}")
            finally:
                client.close()
        finally:
            cluster.close()
        return
    timeout = float(os.environ.get("HONED_DASK_TIMEOUT", CONNECT_TIMEOUT_S))
    try:
        client = distributed.Client(spec.address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise InputError(
            f"cannot reach the Dask scheduler at {spec.address} within {timeout:g} s ({exc}); "
            f"start one with 'dask scheduler' or check the host and port"
        ) from None
    try:
        yield _client_executor(client)
    finally:
        client.close()


# ----------------------------------------------------------------------------- random blocks


def _run_blocks(
    job: tuple[Callable[[int, np.random.SeedSequence], Any], list[tuple[int, int, Any]]],
) -> list[tuple[int, Any]]:
    func, blocks = job
    return [(index, func(n, seed)) for index, n, seed in blocks]


def _as_seed_sequence(seed: int | np.random.SeedSequence | None) -> np.random.SeedSequence:
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if seed is None:
        return np.random.SeedSequence()
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError(f"seed must be a non-negative integer or None; got {seed!r}")
    return np.random.SeedSequence(int(seed))


def _check_count(value: int, *, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}; got {value!r}")
    return int(value)


def map_chunks(
    func: Callable[[int, np.random.SeedSequence], R],
    n_items: int,
    *,
    block_size: int,
    seed: int | np.random.SeedSequence | None,
    scheduler: str | Executor | Any | None = None,
    blocks_per_task: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[R]:
    """Run ``func`` over a fixed grid of seeded blocks; return the block results in order.

    Parameters
    ----------
    func : callable ``(n, seed_sequence) -> result``
        Computes ``n`` items (trials) from ``numpy.random.default_rng(seed_sequence)``; it must
        be picklable (a module-level function or a :func:`functools.partial` of one) to run on
        Dask.
    n_items : int
        Total number of items [-], ``>= 1``.
    block_size : int
        Items per logical block [-].  Together with ``seed`` it defines the random streams:
        block ``i`` gets ``SeedSequence(seed).spawn(n_blocks)[i]``, so the result is the same
        for any scheduler, number of workers or ``blocks_per_task``.
    seed : int, numpy.random.SeedSequence or None
        Root seed; ``None`` draws fresh entropy (not reproducible).
    scheduler : str, Executor, dask Client or None
        Where to run (see :func:`open_scheduler`); ``None`` runs in process.
    blocks_per_task : int, optional
        Blocks per scheduled task; by default about four tasks per worker thread on Dask (so the
        scheduling cost of a few ms per task is small) and one block per task in process.
    progress : callable ``(n_done) -> None``, optional
        Called with the number of items finished each time a task completes.

    Returns
    -------
    list
        ``func``'s results, one per block, in block order; :func:`stack_chunks` concatenates
        arrays.

    Raises
    ------
    InputError
        Bad counts or seed, or a scheduler problem (see :func:`open_scheduler`).

    Examples
    --------
    >>> import numpy as np
    >>> def mean_of(n, seed):
    ...     return np.random.default_rng(seed).random(n).mean()
    >>> len(map_chunks(mean_of, 1000, block_size=300, seed=7))
    4
    """
    results: list[Any] = [None] * math.ceil(
        _check_count(n_items, name="n_items", minimum=1)
        / _check_count(block_size, name="block_size", minimum=1)
    )
    for index, value in iter_chunks(
        func,
        n_items,
        block_size=block_size,
        seed=seed,
        scheduler=scheduler,
        blocks_per_task=blocks_per_task,
        progress=progress,
    ):
        results[index] = value
    return results


def iter_chunks(
    func: Callable[[int, np.random.SeedSequence], R],
    n_items: int,
    *,
    block_size: int,
    seed: int | np.random.SeedSequence | None,
    scheduler: str | Executor | Any | None = None,
    blocks_per_task: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> Iterator[tuple[int, R]]:
    """:func:`map_chunks` as a stream: yield ``(block index, result)`` as tasks finish.

    The same blocks, seeds and results as :func:`map_chunks` (block ``i`` covers items
    ``i * block_size`` onwards); in block order in process, in completion order on Dask.  A
    caller that places each block where it belongs as it arrives (a preallocated array) does
    that work while the workers are still computing, and never holds the blocks and their
    concatenation at once.

    Examples
    --------
    >>> import numpy as np
    >>> def draw(n, seed):
    ...     return np.random.default_rng(seed).normal(size=n)
    >>> out = np.empty(10)
    >>> for i, block in iter_chunks(draw, 10, block_size=4, seed=1):
    ...     out[4 * i : 4 * i + block.size] = block
    >>> bool(np.array_equal(out, stack_chunks(map_chunks(draw, 10, block_size=4, seed=1))))
    True
    """
    n_items = _check_count(n_items, name="n_items", minimum=1)
    block_size = _check_count(block_size, name="block_size", minimum=1)
    root = _as_seed_sequence(seed)
    n_blocks = math.ceil(n_items / block_size)
    seeds = root.spawn(n_blocks)
    sizes = [min(block_size, n_items - i * block_size) for i in range(n_blocks)]
    blocks = [(i, sizes[i], seeds[i]) for i in range(n_blocks)]
    with open_scheduler(scheduler) as executor:
        if blocks_per_task is None:
            per_task = 1 if not executor.is_dask else math.ceil(n_blocks / (4 * executor.slots))
        else:
            per_task = _check_count(blocks_per_task, name="blocks_per_task", minimum=1)
        jobs = [(func, blocks[i : i + per_task]) for i in range(0, n_blocks, per_task)]
        for _, done in executor.imap_unordered(_run_blocks, jobs):
            yield from done
            if progress is not None:
                progress(sum(sizes[index] for index, _ in done))


def stack_chunks(results: Sequence[Any]) -> Any:
    """Concatenate block results along axis 0.

    Arrays are concatenated; tuples and dicts of arrays are concatenated entry by entry;
    scalars become a 1-D array.

    Examples
    --------
    >>> import numpy as np
    >>> stack_chunks([(np.zeros(2), np.ones((2, 3))), (np.zeros(1), np.ones((1, 3)))])[1].shape
    (3, 3)
    """
    if not results:
        raise InputError("no block results to stack; give at least one block")
    first = results[0]
    if isinstance(first, dict):
        return {key: stack_chunks([r[key] for r in results]) for key in first}
    if isinstance(first, tuple):
        return tuple(stack_chunks([r[k] for r in results]) for k in range(len(first)))
    arrays = [np.atleast_1d(np.asarray(r)) for r in results]
    return np.concatenate(arrays, axis=0)


# ---------------------------------------------------------------------------------- item maps


@dataclass(frozen=True, slots=True)
class ItemFailure:
    """An item whose computation raised: ``error`` is one line naming what went wrong."""

    item: Any
    error: str
    kind: str

    def __str__(self) -> str:
        return f"{self.item}: {self.error}"


def _describe(exc: BaseException) -> str:
    if isinstance(exc, HonedError):
        return str(exc)
    if isinstance(exc, FileNotFoundError):
        return f"file not found: {exc.filename}; check the path"
    if isinstance(exc, IsADirectoryError):
        return f"{exc.filename} is a directory; give a file"
    if isinstance(exc, PermissionError):
        return f"permission denied: {exc.filename}; check the file's permissions"
    return f"{type(exc).__name__}: {exc}"


def _run_items(
    job: tuple[Callable[[Any], Any], list[tuple[int, Any]]],
) -> list[tuple[int, bool, Any]]:
    func, batch = job
    out: list[tuple[int, bool, Any]] = []
    for index, item in batch:
        try:
            out.append((index, True, func(item)))
        except Exception as exc:  # one bad item must not stop the batch
            out.append((index, False, (exc, _describe(exc), type(exc).__name__)))
    return out


def _run_batched(
    job: tuple[Callable[[list[Any]], Sequence[Any]], list[tuple[int, Any]]],
) -> list[tuple[int, bool, Any]]:
    func, batch = job
    try:
        values = list(func([item for _, item in batch]))
        if len(values) != len(batch):
            raise HonedError(
                f"a batched function returned {len(values)} results for {len(batch)} items; "
                f"it must return one result (or exception) per item"
            )
    except Exception as exc:  # the whole batch failed: every item carries the error
        values = [exc] * len(batch)
    out: list[tuple[int, bool, Any]] = []
    for (index, _), value in zip(batch, values, strict=True):
        if isinstance(value, BaseException):
            out.append((index, False, (value, _describe(value), type(value).__name__)))
        else:
            out.append((index, True, value))
    return out


def iter_items(
    func: Callable[[Any], Any],
    items: Iterable[T],
    *,
    scheduler: str | Executor | Any | None = None,
    on_error: str = "raise",
    batch_size: int | None = None,
    batched: bool = False,
    progress: Callable[[int], None] | None = None,
) -> Iterator[tuple[int, Any]]:
    """Yield ``(index, func(item))`` as items finish, so callers can stream results.

    Parameters
    ----------
    func : callable ``(item) -> result``
        Picklable to run on Dask.
    items : iterable
        The inputs (file paths, design points).
    scheduler : str, Executor, dask Client or None
        Where to run (see :func:`open_scheduler`).
    on_error : {"raise", "record"}
        ``"raise"``: the first failing item's exception is raised (finished results already
        yielded stay yielded); ``"record"``: a failing item yields an :class:`ItemFailure`
        and the batch goes on.
    batch_size : int, optional
        Items per task; by default about eight tasks per worker thread on Dask (at most 1000
        items each) and 1 in process (64 with ``batched``).
    batched : bool
        ``func`` takes a list of items and returns a list of the same length whose entries are
        results or exception instances (a vectorized fit of many profiles, say); an entry that
        is an exception is that item's failure.  The result type does not change.
    progress : callable ``(n_done) -> None``, optional
        Called with the number of items finished each time a task completes.

    Yields
    ------
    tuple of (int, result or ItemFailure)
        In item order in process, in completion order on Dask.

    Raises
    ------
    InputError
        Bad ``on_error`` or ``batch_size``, or a scheduler problem.
    """
    check_choice(on_error, ("raise", "record"), name="on_error")
    listed = list(enumerate(items))
    if not listed:
        return
    with open_scheduler(scheduler) as executor:
        if batch_size is None:
            size = 64 if batched else 1
            if executor.is_dask:
                size = min(1000, math.ceil(len(listed) / (8 * executor.slots)))
        else:
            size = _check_count(batch_size, name="batch_size", minimum=1)
        jobs = [(func, listed[i : i + size]) for i in range(0, len(listed), size)]
        runner = _run_batched if batched else _run_items
        for _, done in executor.imap_unordered(runner, jobs):
            if progress is not None:
                progress(len(done))
            for index, ok, value in done:
                if ok:
                    yield index, value
                    continue
                exc, message, kind = value
                if on_error == "raise":
                    raise exc
                yield index, ItemFailure(item=listed[index][1], error=message, kind=kind)


def map_items(
    func: Callable[[Any], Any],
    items: Iterable[T],
    *,
    scheduler: str | Executor | Any | None = None,
    on_error: str = "raise",
    batch_size: int | None = None,
    batched: bool = False,
    progress: Callable[[int], None] | None = None,
) -> list[Any]:
    """Apply ``func`` to every item; results in item order (see :func:`iter_items`).

    Examples
    --------
    >>> map_items(abs, [-1, 2, -3])
    [1, 2, 3]
    >>> [str(r) for r in map_items(int, ["1", "x"], on_error="record")]
    ['1', "x: ValueError: invalid literal for int() with base 10: 'x'"]
    """
    listed = list(items)
    out: list[Any] = [None] * len(listed)
    for index, value in iter_items(
        func,
        listed,
        scheduler=scheduler,
        on_error=on_error,
        batch_size=batch_size,
        batched=batched,
        progress=progress,
    ):
        out[index] = value
    return out
