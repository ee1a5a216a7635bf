"""honed.io.atomic: outputs write through links, never replace a device, refuse what is no file.

Issue 10 item 3: ``--report`` or ``-o`` onto a symlink replaced the link with a regular file; as
root, ``--report /dev/full`` replaced the device node with an HTML file; a parent that is a file
gave a raw FileExistsError.
"""

from __future__ import annotations

import os
import socket
import stat
import threading
from pathlib import Path

import pytest

from honed.cli import main
from honed.errors import InputError
from honed.io.atomic import atomic_path, open_atomic, resolve_output


def _write(path: Path | str, text: str = "new") -> None:
    with open_atomic(path) as handle:
        handle.write(text)


def test_new_and_replaced_files(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "deeper" / "out.txt"
    _write(target)  # missing folders are created
    assert target.read_text() == "new"
    os.chmod(target, 0o640)
    _write(target, "again")
    assert target.read_text() == "again"
    assert stat.S_IMODE(target.stat().st_mode) == 0o640  # a replaced file keeps its mode
    assert sorted(p.name for p in target.parent.iterdir()) == ["out.txt"]  # no temporaries


def test_failed_write_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError), open_atomic(target) as handle:
        handle.write("partial")
        raise RuntimeError("interrupted")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_symlink_is_written_through(tmp_path: Path) -> None:
    real = tmp_path / "data" / "report.html"
    real.parent.mkdir()
    real.write_text("old")
    link = tmp_path / "latest.html"
    link.symlink_to(real)
    _write(link)
    assert link.is_symlink() and os.readlink(link) == str(real)  # the link stays a link
    assert real.read_text() == "new"
    chain = tmp_path / "chain.html"
    chain.symlink_to(link)  # a link to a link
    _write(chain, "third")
    assert chain.is_symlink() and link.is_symlink() and real.read_text() == "third"
    dangling = tmp_path / "dangling.html"
    dangling.symlink_to(tmp_path / "made" / "later.html")
    _write(dangling, "created")
    assert dangling.is_symlink() and (tmp_path / "made" / "later.html").read_text() == "created"


def test_link_loop_is_an_error(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    a.symlink_to(b)
    b.symlink_to(a)
    with pytest.raises(InputError, match="cannot write output .*a: .*; choose another path"):
        _write(a)


def test_character_devices_are_written_in_place_never_replaced() -> None:
    before = os.stat("/dev/null")
    _write("/dev/null", "discarded")
    after = os.stat("/dev/null")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev
    assert resolve_output("/dev/null") == (Path("/dev/null"), True)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs Linux /dev/full")
def test_dev_full_fails_cleanly_and_stays_a_device() -> None:
    with pytest.raises(
        InputError,
        match=r"could not write output /dev/full \(no space left on device\); free some space",
    ):
        _write("/dev/full", "x" * 100_000)
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


@pytest.mark.skipif(os.geteuid() != 0, reason="creating a device node needs root")
def test_device_node_made_here_is_not_replaced(tmp_path: Path) -> None:
    node = tmp_path / "null"
    os.mknod(node, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # the /dev/null device
    _write(node, "<html>")
    assert stat.S_ISCHR(node.stat().st_mode)  # as root it used to become an HTML file


def test_named_pipes(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(
        InputError, match="is a named pipe that nothing reads; start the reader first"
    ):
        _write(fifo)
    received: list[bytes] = []

    def reader() -> None:
        with open(fifo, "rb") as handle:
            received.append(handle.read())

    thread = threading.Thread(target=reader, daemon=True)
    thread.start()
    while not received and thread.is_alive():
        try:
            _write(fifo, "through the pipe")
            break
        except InputError:  # the reader has not opened its end yet
            continue
    thread.join(timeout=5)
    assert received == [b"through the pipe"]


def test_what_is_no_file_is_refused(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="output path .* is a folder; give a file name"):
        _write(tmp_path)
    parent = tmp_path / "notes.txt"
    parent.write_text("a file")
    with pytest.raises(
        InputError,
        match="cannot write output .*notes.txt/report.html: .*notes.txt is a file, not a folder",
    ):
        _write(parent / "report.html")
    with pytest.raises(InputError, match="notes.txt is a file, not a folder"):
        _write(parent / "deeper" / "report.html")
    sock_path = tmp_path / "s.sock"
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        server.bind(str(sock_path))
        with pytest.raises(InputError, match="is a socket, not a regular file; give a file path"):
            _write(sock_path)
    finally:
        server.close()


def test_atomic_path_yields_a_temporary_in_the_target_folder(tmp_path: Path) -> None:
    with atomic_path(tmp_path / "a.csv") as tmp:
        assert tmp.parent == tmp_path and tmp.name.startswith(".a.csv.")
        tmp.write_text("x")
    assert (tmp_path / "a.csv").read_text() == "x"


def test_cli_output_through_a_symlink_and_onto_dev_full(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    real = tmp_path / "design.csv"
    real.write_text("old")
    link = tmp_path / "current.csv"
    link.symlink_to(real)
    args = ["doe", "design", "--factor", "v=10:38", "--factor", "f=0.1:0.3", "-o"]
    assert main([*args, str(link)]) == 0
    assert link.is_symlink() and real.read_text().startswith("run,")
    capsys.readouterr()
    if os.path.exists("/dev/full"):
        assert main([*args, "/dev/full"]) == 1
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("error: could not write output /dev/full")
        assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
    parent = tmp_path / "file.txt"
    parent.write_text("x")
    assert main([*args, str(parent / "d.csv")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "file.txt is a file, not a folder" in err


def test_an_input_error_inside_the_block_is_not_called_a_write_error(tmp_path: Path) -> None:
    # issue 10 item 1: reading an unreadable input while an output is open said "could not
    # write output ...; choose a location you can write to"; only the output's errors are
    import errno

    target = tmp_path / "report.html"
    source = tmp_path / "measurements.csv"
    with pytest.raises(PermissionError) as caught:
        with open_atomic(target) as handle:
            handle.write("half")
            raise PermissionError(errno.EACCES, "Permission denied", str(source))
    assert caught.value.filename == str(source)
    assert not target.exists() and list(tmp_path.iterdir()) == []
    with pytest.raises(InputError, match=r"could not write output .*report.html \(permission"):
        with atomic_path(target) as tmp:
            raise PermissionError(errno.EACCES, "Permission denied", str(tmp))
    with pytest.raises(InputError, match=r"could not write output .*report.html \(no space"):
        with open_atomic(target):
            raise OSError(errno.ENOSPC, "No space left on device")  # a write names no file
