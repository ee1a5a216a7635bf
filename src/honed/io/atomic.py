"""Atomic output files: write to a temporary name in the same folder, then rename.

The one mechanism behind every file honed writes (CSV, JSON, HTML, X3P), so that an
interrupted command never leaves a partly written output.  A new file gets the permissions a
plain ``open()`` would give (``0o666`` less the umask), not ``mkstemp``'s ``0o600``; a file
that is replaced keeps its permissions.

What the output path names decides what happens, as with a shell's ``>``:

- a regular file, or nothing yet: written to a temporary file beside it and renamed over it;
- a symbolic link: followed, and its *target* is replaced (the link stays a link);
- a character device or a named pipe with a reader (``/dev/stdout``, ``/dev/null``, a pipe):
  written in place, since there is nothing to rename over (``/dev/full`` then fails with "no
  space left on device", and a device node is never replaced by a regular file);
- a folder, a block device, a socket, a pipe without a reader, or a path whose folder is a
  file: refused with an :class:`~honed.errors.InputError` before anything is written.
"""

from __future__ import annotations

import errno
import os
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from honed.errors import InputError

__all__ = ["atomic_path", "open_atomic", "resolve_output"]

#: Write errors reported as "could not write FILE (reason)" rather than as a bare OSError.
_WRITE_ERRNOS = frozenset(
    {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS, errno.EACCES, errno.EPERM}
)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _first_existing(folder: Path) -> Path:
    for candidate in (folder, *folder.parents):
        if os.path.lexists(candidate):
            return candidate
    return Path(folder.anchor or ".")


def resolve_output(path: str | os.PathLike[str]) -> tuple[Path, bool]:
    """Where an output to ``path`` goes: ``(file, in_place)``.

    ``file`` is ``path`` with symbolic links followed; ``in_place`` is true for a character
    device or a named pipe, which are written directly instead of being replaced (whether a
    pipe has a reader is checked by :func:`atomic_path`, which holds it open while writing).

    Raises
    ------
    InputError
        ``path`` is a folder, a block device, a socket, a loop of links, or lies under a file.
    """
    given = Path(path)
    target = Path(os.path.realpath(given))
    try:
        mode: int | None = os.stat(target).st_mode
    except FileNotFoundError:
        mode = None
    except NotADirectoryError:
        mode = None  # a parent is a file; reported below
    except OSError as exc:
        raise InputError(
            f"cannot write output {given}: {exc.strerror or exc}; choose another path"
        ) from None
    shown = given if target == given.absolute() else f"{given} (-> {target})"
    if mode is None:
        existing = _first_existing(target.parent)
        if not os.path.isdir(existing):
            raise InputError(
                f"cannot write output {shown}: {existing} is a file, not a folder; choose "
                "another output path"
            )
        return target, False
    if stat.S_ISREG(mode):
        return target, False
    if stat.S_ISDIR(mode):
        raise InputError(f"output path {shown} is a folder; give a file name")
    if stat.S_ISCHR(mode):
        return target, True
    if stat.S_ISFIFO(mode):
        return target, True  # atomic_path checks for a reader
    kind = "block device" if stat.S_ISBLK(mode) else "socket" if stat.S_ISSOCK(mode) else None
    raise InputError(
        f"output {shown} is a {kind or 'special file'}, not a regular file; give a file path"
    )


def _open_pipe(target: Path, shown: object) -> int:
    """A write end of the named pipe ``target``, without blocking when nothing reads it."""
    try:
        return os.open(target, os.O_WRONLY | os.O_NONBLOCK)
    except OSError as exc:
        if exc.errno == errno.ENXIO:
            raise InputError(
                f"output {shown} is a named pipe that nothing reads; start the reader first or "
                "give a regular file"
            ) from None
        raise InputError(f"cannot write output {shown}: {exc.strerror or exc}") from None


def _about(exc: OSError, *paths: Path) -> bool:
    """Whether ``exc`` concerns the output (no file named, or one of ``paths``), not an input.

    The block inside :func:`atomic_path` may read other files; their errors (an unreadable
    input) pass through unchanged instead of being reported as a failure to write the output.
    """
    names = [n for n in (exc.filename, getattr(exc, "filename2", None)) if n is not None]
    if not names:
        return True
    ours = {os.path.abspath(p) for p in paths}
    return any(os.path.abspath(os.fsdecode(n)) in ours for n in names)


def _write_error(target: Path, exc: OSError) -> InputError:
    reason = exc.strerror or str(exc)
    hint = (
        "free some space or choose another location"
        if exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)
        else "choose a location you can write to"
    )
    return InputError(f"could not write output {target} ({reason.lower()}); {hint}")


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success it is renamed to ``path``.

    A symbolic link is followed (its target is replaced); a character device or a named pipe
    is yielded itself and written in place.

    Raises
    ------
    InputError
        See :func:`resolve_output`; also a named pipe that nothing reads, a folder that cannot
        be created or written to, and a full disk while writing.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_path(folder / "a.txt") as tmp:
    ...     _ = tmp.write_text("done")
    >>> sorted(p.name for p in folder.iterdir())
    ['a.txt']
    """
    target, in_place = resolve_output(path)
    if in_place:
        # Hold a write end of a pipe open meanwhile: the reader then sees one stream, not an
        # end of file between this check and the writer's own open (which would then block).
        held = _open_pipe(target, target) if stat.S_ISFIFO(os.stat(target).st_mode) else None
        try:
            yield target
        except OSError as exc:
            if exc.errno in _WRITE_ERRNOS and _about(exc, target):
                raise _write_error(target, exc) from None
            raise
        finally:
            if held is not None:
                os.close(held)
        return
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as exc:
        if exc.errno in _WRITE_ERRNOS:
            raise _write_error(target, exc) from None
        raise
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        try:
            mode = stat.S_IMODE(os.stat(target).st_mode)
        except OSError:
            mode = 0o666 & ~_umask()
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError) and exc.errno in _WRITE_ERRNOS and _about(exc, target, tmp):
            raise _write_error(target, exc) from None
        raise


@contextmanager
def open_atomic(
    path: str | os.PathLike[str], mode: str = "w", *, encoding: str | None = "utf-8"
) -> Iterator[IO[Any]]:
    """Open a temporary file for writing that replaces ``path`` when the block succeeds."""
    if "b" in mode:
        encoding = None
    with atomic_path(path) as tmp, open(tmp, mode, encoding=encoding) as handle:
        yield handle
