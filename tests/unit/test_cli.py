"""Command-line contract: version, help, exit codes, one-line errors, demo report."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import pytest

import honed
from honed.cli import main
from honed.cli._common import MAX_MESSAGE, emit, fail_message, parse_vector
from honed.errors import HonedError, InputError
from honed.workflows import Outcome


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"honed {honed.__version__}"


def test_help_lists_demo(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    assert "demo" in capsys.readouterr().out


def test_unknown_command_is_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["no-such-verb"]) == 2
    assert "No such command" in capsys.readouterr().err


@pytest.mark.slow
def test_demo_writes_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out)]) == 0
    html = (out / "index.html").read_text(encoding="utf-8")
    assert "<h2>Overview</h2>" in html
    assert "demo report written to" in capsys.readouterr().out


def test_data_error_is_one_line_exit_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["demo", "--out", str(blocker)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: ")
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_debug_shows_traceback(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(InputError, match="is a file; give a folder for the demo report"):
        main(["--debug", "demo", "--out", str(blocker)])


@pytest.mark.slow
def test_console_script_runs_as_module() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "honed", "--version"], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0
    assert done.stdout.strip() == f"honed {honed.__version__}"


def test_fail_message_variants() -> None:
    assert fail_message(InputError("bad column")) == "error: bad column"
    assert (
        fail_message(FileNotFoundError(2, "x", "a.csv"))
        == "error: file not found: a.csv; check the path"
    )
    assert fail_message(RuntimeError("odd")) == "error: RuntimeError: odd"


def test_fail_message_is_one_capped_line() -> None:
    # issue 10 item 1: a backstop for any message (a newline in it, a huge cell quoted)
    line = fail_message(InputError("first line\nsecond\r\nthird\t" + "x" * 5000))
    assert "\n" not in line and "\r" not in line and line.startswith("error: first line second")
    assert len(line) == len("error: ") + MAX_MESSAGE and line.endswith("…")


def test_permission_errors_say_read_write_reach_or_create(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # issue 10 item 1: an unreadable input is not told to "choose a location you can write to".
    # The error carries no mode, so the message asks the file system what is wrong with the
    # path; os.access is replaced because this suite may run as root (who may read anything).
    import errno
    import os

    denied: dict[str, int] = {}
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, m: not (denied.get(str(p), 0) & m) and real(p, m))
    data = tmp_path / "in.csv"
    data.write_text("x\n")

    def message(path: Path) -> str:
        return fail_message(PermissionError(errno.EACCES, "Permission denied", str(path)))

    denied[str(data)] = os.R_OK
    text = message(data)
    assert text == (
        f"error: cannot read {data}: permission denied; check the file's permissions or copy "
        "it somewhere you can read it"
    )
    assert "write" not in text
    denied[str(data)] = os.W_OK
    assert message(data) == (
        f"error: cannot write {data}: permission denied; choose a location you can write to"
    )
    assert message(tmp_path / "new.html") == (
        f"error: cannot create {tmp_path / 'new.html'}: permission denied in its folder; "
        "choose a location you can write to"
    )
    denied[str(tmp_path)] = os.X_OK
    assert message(tmp_path / "hidden.csv") == (
        f"error: cannot reach {tmp_path / 'hidden.csv'}: permission denied on its folder "
        f"{tmp_path}; check the folder's permissions"
    )
    assert "check the permissions" in fail_message(PermissionError(errno.EACCES, "denied"))
    full = OSError(errno.ENOSPC, "No space left on device", "out.jsonl")
    assert fail_message(full) == (
        "error: no space left writing out.jsonl; free some space or choose another location"
    )


@pytest.mark.parametrize(
    ("args", "purpose"),
    [
        (["demo", "--out"], "the demo report and its data"),
        (["probe", "simulate", "--out"], "the simulated experiment's files"),
        (["examples"], "the example files"),
    ],
)
def test_out_folder_under_a_file_is_one_error_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], purpose: str
) -> None:
    # issue 10 item 1: a parent that is a file was a raw FileExistsError / NotADirectoryError
    blocker = tmp_path / "report.txt"
    blocker.write_text("a file")
    assert main([*args, str(blocker / "sub")]) == 1
    err = capsys.readouterr().err
    assert err == (
        f"error: cannot create the folder {blocker / 'sub'} for {purpose}: {blocker} is a "
        "file, not a folder; give a path whose parents are folders\n"
    )
    assert main([*args, str(blocker)]) == 1
    assert capsys.readouterr().err == f"error: {blocker} is a file; give a folder for {purpose}\n"
    assert blocker.read_text() == "a file"


def test_parse_vector() -> None:
    assert parse_vector("1, 2,3.5", name="--tip-offset") == (1.0, 2.0, 3.5)
    with pytest.raises(
        HonedError, match="--tip-offset must be 3 comma-separated numbers such as 0,0,0; got '1,2'"
    ):
        parse_vector("1,2", name="--tip-offset")


@dataclass(frozen=True, slots=True, kw_only=True)
class _Value(Outcome):
    """A one-number workflow result for the emit tests."""

    value: float
    text: str
    with_report: bool = False
    _units: ClassVar[dict[str, str]] = {"value": "mm"}

    def summary(self) -> str:
        return self.text

    def report_sections(self, *, progress: object = None) -> list:
        from honed.report import Section, Text

        if not self.with_report:
            return Outcome.report_sections(self)
        return [Section("S", [Text("t")])]


def test_emit_json_and_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    report = tmp_path / "r.html"
    emit(
        _Value(value=float("nan"), text="value = nan", with_report=True),
        json_output=True,
        report=report,
    )
    out = capsys.readouterr().out.strip().replace(" ", "").replace("\n", "")
    assert out.replace(',"text":"value=nan","with_report":true', "") == (
        '{"value":null,"units":{"value":"mm"}}'
    )
    assert report.exists()
    emit(_Value(value=1.0, text="plain"), json_output=False)
    assert capsys.readouterr().out == "plain\n"
    with pytest.raises(HonedError, match="this command has no report"):
        emit(_Value(value=1.0, text="x"), json_output=False, report=report)
