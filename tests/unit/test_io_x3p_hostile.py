"""Hostile X3P files: each is one InputError naming the file and the cause, on one line, fast.

Issue 10 item 1 and issue 17 item 5: zip bombs (a 1 MB file declaring 1 GiB, refused without
inflating or allocating), encrypted members, corrupt deflate, unsupported compression, inf/nan
sizes, XML external entities and entity expansion, not-a-file inputs (a named pipe must not
hang, /dev/null), unreadable files.
"""

from __future__ import annotations

import os
import re
import threading
import time
import tracemalloc
from pathlib import Path

import pytest
import x3pio

from honed.errors import InputError
from honed.io import _guard
from honed.io._guard import InputLimits
from honed.io.x3p import read_x3p
from tests.unit.x3p_files import (
    GIB,
    corrupt_deflate,
    encrypted,
    members,
    with_main,
    with_method,
    write,
    x3pio_profile,
    zip_bomb,
)


def _refused(path: Path, match: str, **kwargs: object) -> str:
    with pytest.raises(InputError, match=match) as info:
        read_x3p(path, **kwargs)  # type: ignore[arg-type]
    message = str(info.value)
    assert str(path) in message, message  # names the file
    assert "\n" not in message and len(message) < 400, message  # one line
    return message


@pytest.fixture(scope="module")
def bomb(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write(tmp_path_factory.mktemp("bomb") / "bomb.x3p", zip_bomb(GIB))


@pytest.mark.slow  # building the 1 GiB bomb (CRC of 1 GiB) takes ~0.4 s
def test_zip_bomb_is_refused_without_inflating(bomb: Path) -> None:
    assert bomb.stat().st_size < 1.1e6  # about 1 MB on disk ...
    assert x3pio.info(bomb).shape == (GIB // 8,)  # ... describing 1 GiB of float64 heights
    tracemalloc.start()
    start = time.perf_counter()
    try:
        _refused(
            bomb,
            r"\(1020 KiB\) declares 1.0 GiB of data in 'bindata/data.bin', more than the limit "
            r"of 512 MiB; the file is damaged or a zip bomb, or a very large scan \(then raise "
            r"the limit with HONED_MAX_INPUT_MB\)",
        )
        elapsed = time.perf_counter() - start
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert elapsed < 0.5
    assert peak < 16 * 2**20  # nothing near the declared 1 GiB was allocated


def test_limit_is_configurable(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = write(tmp_path / "p.x3p", x3pio_profile(1001))  # 8008 bytes of point data
    _refused(
        path,
        "declares 7.8 KiB of data .* more than the limit of 4.0 KiB",
        limits=InputLimits(max_input_bytes=4096),
    )
    monkeypatch.setenv("HONED_MAX_INPUT_MB", "0.001")
    _refused(path, "more than the limit of 1.0 KiB")
    monkeypatch.setenv("HONED_MAX_INPUT_MB", "lots")
    with pytest.raises(InputError, match="HONED_MAX_INPUT_MB='lots' is not a size in MiB"):
        read_x3p(path)
    monkeypatch.delenv("HONED_MAX_INPUT_MB")
    assert read_x3p(path).n_points == 1001  # type: ignore[union-attr]


def test_main_xml_bomb(tmp_path: Path) -> None:
    blob = x3pio_profile(3)
    padded = members(blob)["main.xml"].replace(b"</Record4>", b"</Record4>" + b" " * 2**21)
    path = write(tmp_path / "fat.x3p", with_main(blob, padded))
    _refused(
        path,
        "main.xml declares 2.0 MiB uncompressed, more than the 1.0 MiB a description may have",
        limits=InputLimits(max_xml_bytes=2**20),
    )


def test_vendor_members_over_the_limit_are_not_refused(tmp_path: Path) -> None:
    # Only what is inflated counts: a large vendor file that x3pio keeps packed is fine.
    content = members(x3pio_profile(11))
    content["vendor/extra.bin"] = bytes(8192)
    from tests.unit.x3p_files import build

    path = write(tmp_path / "v.x3p", build(content))
    assert read_x3p(path, limits=InputLimits(max_input_bytes=4096)).n_points == 11  # type: ignore[union-attr]


@pytest.mark.parametrize(
    ("name", "make", "match"),
    [
        ("encrypted", encrypted, "has an encrypted member 'main.xml'; X3P files are not encrypted"),
        (
            "aes",
            lambda b: with_method(b, 99),
            "member 'main.xml' is compressed with AES, which cannot be read",
        ),
        (
            "deflate64",
            lambda b: with_method(b, 9),
            "is compressed with deflate64, which cannot be read",
        ),
        (
            "corrupt",
            corrupt_deflate,
            "is damaged: Cannot read 'bindata/data.bin' from the container: Error -3 while decompressing",
        ),
        # x3pio lets bz2's OSError through (reported upstream); honed still says what is wrong.
        (
            "bzip2",
            lambda b: with_method(b, 12),
            r"cannot be read \(OSError: Invalid data stream\); it is damaged",
        ),
        (
            "lzma",
            lambda b: with_method(b, 14),
            "is damaged: Cannot read 'main.xml' from the container",
        ),
        ("notzip", lambda b: b"PK\x03\x04 not really", "is not a zip archive"),
        ("empty", lambda b: b"", "is not a zip archive"),
        ("truncated", lambda b: b[: len(b) // 2], "is not a zip archive"),
        ("binary", lambda b: bytes(range(256)) * 40, "is not a zip archive"),
    ],
)
def test_archive_damage(tmp_path: Path, name: str, make: object, match: str) -> None:
    path = write(tmp_path / f"{name}.x3p", make(x3pio_profile()))  # type: ignore[operator]
    _refused(path, match)


SIZES = [
    ("inf", "SizeX is not a whole number: 'inf'"),
    ("nan", "SizeX is not a whole number: 'nan'"),
    ("-1", "SizeX must not be negative: '-1'"),
    ("1e300", "SizeX is not a whole number: '1e300'"),
    ("99999999999999999999999", "holds 8008 bytes, but the dimensions and axes need 799999"),
    ("0", "holds 8008 bytes, but the dimensions and axes need 0"),
]


@pytest.mark.parametrize(("size", "match"), SIZES)
def test_declared_sizes(tmp_path: Path, size: str, match: str) -> None:
    blob = x3pio_profile()
    main = re.sub(
        rb"<SizeX>\d+</SizeX>", f"<SizeX>{size}</SizeX>".encode(), members(blob)["main.xml"]
    )
    _refused(write(tmp_path / "s.x3p", with_main(blob, main)), match)


@pytest.mark.parametrize(
    "doctype",
    [
        b'<!DOCTYPE r [<!ENTITY e SYSTEM "file:///etc/passwd">]>',  # external entity (XXE)
        b'<!DOCTYPE r [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;">]>',
    ],
)
def test_xml_entities_are_refused(tmp_path: Path, doctype: bytes) -> None:
    blob = x3pio_profile()
    main = members(blob)["main.xml"]
    head, body = main.split(b"?>", 1)
    entity = b"&e;" if b"SYSTEM" in doctype else b"&b;"
    main = head + b"?>" + doctype + body.replace(b"<Version>", b"<Version>" + entity)
    message = _refused(
        write(tmp_path / "xxe.x3p", with_main(blob, main)),
        "main.xml declares a DTD or XML entities, which X3P files never use and honed does not "
        "expand",
    )
    assert "root:" not in message  # /etc/passwd was not read into anything


def test_named_pipe_is_refused_without_hanging(tmp_path: Path) -> None:
    fifo = tmp_path / "scan.x3p"
    os.mkfifo(fifo)
    outcome: list[BaseException | None] = []

    def attempt() -> None:
        try:
            read_x3p(fifo)
            outcome.append(None)
        except BaseException as exc:  # noqa: BLE001 - handed to the test thread
            outcome.append(exc)

    worker = threading.Thread(target=attempt, daemon=True)
    worker.start()
    worker.join(timeout=5)
    if worker.is_alive():  # unblock the reader so the test process can end
        with open(fifo, "wb"):
            pass
        pytest.fail("reading a named pipe hangs")
    assert isinstance(outcome[0], InputError)
    assert re.search(
        r"X3P path .*scan.x3p is a named pipe \(FIFO\), not a regular file", str(outcome[0])
    )


def test_devices_and_folders(tmp_path: Path) -> None:
    with pytest.raises(
        InputError, match="X3P path /dev/null is a character device, not a regular file"
    ):
        read_x3p("/dev/null")
    with pytest.raises(InputError, match="is a folder; give a .x3p file"):
        read_x3p(tmp_path)
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match=r"does not exist \(a folder in the path is a file\)"):
        read_x3p(tmp_path / "file" / "scan.x3p")


def test_unreadable_file_says_so(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = write(tmp_path / "locked.x3p", x3pio_profile())

    def denied(*args: object, **kwargs: object) -> None:
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(_guard, "open", denied, raising=False)
    message = _refused(path, "cannot be read: permission denied; check the file's permissions")
    assert "write to" not in message  # not the output-side advice


def test_x3pio_lets_some_archive_errors_through(tmp_path: Path) -> None:
    # The case behind honed's catch-all around x3pio (reported upstream): a member marked as
    # bzip2 that holds deflate data makes x3pio raise bz2's bare OSError, not X3pFormatError.
    path = write(tmp_path / "bz.x3p", with_method(x3pio_profile(), 12))
    try:
        x3pio.read(path)
    except x3pio.X3pError:
        # x3pio now wraps the error itself: honed still refuses the file in one line.
        _refused(path, r"cannot be read")
        return
    except OSError as exc:
        assert "Invalid data stream" in str(exc)
    else:
        pytest.fail("x3pio read a damaged archive")
    _refused(path, r"cannot be read \(OSError: Invalid data stream\)")
