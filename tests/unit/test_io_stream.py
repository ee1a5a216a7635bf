"""honed.io.stream: append-only JSONL/CSV result files that survive a crash and resume."""

from __future__ import annotations

import json
import os
import stat
import threading
from collections.abc import Callable
from pathlib import Path

import pytest

from honed.errors import InputError
from honed.io.stream import open_result_stream, read_result_stream


def test_jsonl_records_are_on_disk_before_close(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    stream = open_result_stream(out)
    stream.write({"file": "a.csv", "radius_um": 10.0, "warnings": []})
    # nothing buffered: a crash now would keep this record
    assert json.loads(out.read_text()) == {"file": "a.csv", "radius_um": 10.0, "warnings": []}
    stream.close()
    stream.close()  # closing twice is harmless


def test_resume_knows_done_and_failed_keys_and_appends(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    with open_result_stream(out) as stream:
        stream.write({"file": "a", "radius_um": 1.0})
        stream.write({"file": "b", "error": "row 3 is not numeric"})
    with open_result_stream(out) as stream:
        assert stream.done == {"a"} and stream.failed == {"b"}
        stream.write({"file": "b", "radius_um": 2.0})
        assert stream.done == {"a", "b"} and not stream.failed
    assert [r["file"] for r in read_result_stream(out)] == ["a", "b", "b"]


def test_a_partly_written_last_line_is_cut_on_resume(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    out.write_text('{"file":"a","radius_um":1.0}\n{"file":"b","rad')
    assert [r["file"] for r in read_result_stream(out)] == ["a"]
    with open_result_stream(out) as stream:
        assert stream.done == {"a"}
        stream.write({"file": "b", "radius_um": 3.0})
    assert out.read_text() == '{"file":"a","radius_um":1.0}\n{"file":"b","radius_um":3.0}\n'


def test_no_resume_starts_afresh(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    out.write_text('{"file":"old"}\n')
    with open_result_stream(out, resume=False) as stream:
        assert not stream.done
        stream.write({"file": "new"})
    assert read_result_stream(out) == [{"file": "new"}]


def test_non_finite_values_become_null(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    with open_result_stream(out) as stream:
        stream.write({"file": "a", "radius_stderr_um": float("nan")})
    assert read_result_stream(out) == [{"file": "a", "radius_stderr_um": None}]


def test_csv_stream_writes_header_once_and_resumes(tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    columns = ["radius_um", "warnings", "extra"]
    with open_result_stream(out, columns=columns) as stream:
        assert stream.columns == ["file", "radius_um", "warnings", "extra", "error"]
        stream.write({"file": "a", "radius_um": 0.1, "warnings": ["w1", "w2"], "extra": {"k": 1}})
        stream.write({"file": "b", "error": "empty file"})
    with open_result_stream(out, columns=columns) as stream:
        assert stream.done == {"a"} and stream.failed == {"b"}
        stream.write({"file": "c", "radius_um": float("inf")})
    lines = out.read_text().splitlines()
    assert lines[0] == "file,radius_um,warnings,extra,error"
    assert lines[1] == 'a,0.1,w1; w2,"{""k"": 1}",'
    assert lines[2] == "b,,,,empty file"
    assert lines[3] == "c,,,,"
    records = read_result_stream(out)
    assert records[0]["radius_um"] == "0.1" and records[1]["radius_um"] is None


def test_csv_with_other_columns_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    out.write_text("file,other,error\na,1,\n")
    with pytest.raises(InputError, match=r"has columns file, other, error but this run writes"):
        open_result_stream(out, columns=["radius_um"])


def test_csv_without_key_column_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    out.write_text("name,radius_um\na,1\n")
    with pytest.raises(InputError, match=r"has no 'file' column \(header: name, radius_um\)"):
        open_result_stream(out, columns=["radius_um"])


def test_csv_needs_columns(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"a CSV result file needs its column names"):
        open_result_stream(tmp_path / "r.csv")


def test_unknown_suffix_is_refused(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"must end in .jsonl, .ndjson or .csv; got .txt"):
        open_result_stream(tmp_path / "r.txt")
    with pytest.raises(InputError, match=r"got none"):
        open_result_stream(tmp_path / "results")


def test_corrupt_jsonl_lines_are_refused(tmp_path: Path) -> None:
    out = tmp_path / "r.jsonl"
    out.write_text('{"file":"a"}\nnot json\n')
    with pytest.raises(InputError, match=r"line 2 is not valid JSON"):
        open_result_stream(out)
    out.write_text('{"file":"a"}\n[1, 2]\n')
    with pytest.raises(InputError, match=r"line 2 is not a record with a 'file' field"):
        open_result_stream(out)


def test_record_without_key_is_refused(tmp_path: Path) -> None:
    with open_result_stream(tmp_path / "r.jsonl") as stream:
        with pytest.raises(InputError, match=r"a result record needs a 'file' field"):
            stream.write({"radius_um": 1.0})


def test_empty_csv_file_reads_as_no_records(tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    out.write_text("")
    assert read_result_stream(out) == []
    with open_result_stream(out, columns=["radius_um"]) as stream:
        stream.write({"file": "a", "radius_um": 1.0})
    assert out.read_text().splitlines()[0] == "file,radius_um,error"


# ------------------------------------------------------------ hostile outputs (issue 10 item 1)


def _within(seconds: float, func: Callable[[], object]) -> object:
    """``func()`` in a thread; fail (instead of hanging the suite) if it takes longer."""
    box: dict[str, object] = {}

    def target() -> None:
        try:
            box["value"] = func()
        except BaseException as exc:  # handed back to the test
            box["error"] = exc

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(seconds)
    if thread.is_alive():
        pytest.fail(f"still running after {seconds} s: a named pipe was opened and waited on")
    if "error" in box:
        raise box["error"]  # type: ignore[misc]
    return box.get("value")


def test_a_named_pipe_as_out_is_refused_at_once(tmp_path: Path) -> None:
    fifo = tmp_path / "radii.jsonl"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match=r"is a named pipe \(FIFO\), not a regular file"):
        _within(10, lambda: open_result_stream(fifo))
    with pytest.raises(InputError, match=r"result path .* is a named pipe \(FIFO\)"):
        _within(10, lambda: read_result_stream(fifo))
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)  # left as it was


def test_a_named_pipe_as_edge_radius_out_ends_with_one_error_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from honed.cli import main
    from tests.conftest import write_edge_profiles

    (profile,) = write_edge_profiles(tmp_path / "scans", [25.0])
    fifo = tmp_path / "radii.jsonl"
    os.mkfifo(fifo)
    code = _within(60, lambda: main(["edge", "radius", str(profile), "--out", str(fifo)]))
    err = capsys.readouterr().err
    assert code == 1 and err.count("\n") == 1
    assert f"error: result file {fifo} is a named pipe (FIFO), not a regular file" in err


def test_out_paths_that_cannot_be_result_files(tmp_path: Path) -> None:
    blocker = tmp_path / "notes.txt"
    blocker.write_text("a file, not a folder")
    with pytest.raises(InputError, match=r"a file is in the way of .*notes.txt; give an --out"):
        open_result_stream(blocker / "radii.jsonl")
    (tmp_path / "folder.jsonl").mkdir()
    with pytest.raises(InputError, match=r"folder.jsonl is a folder; give a .jsonl or .csv file"):
        open_result_stream(tmp_path / "folder.jsonl")
    with pytest.raises(InputError, match=r"result path .*folder.jsonl is a folder"):
        read_result_stream(tmp_path / "folder.jsonl")
    with pytest.raises(InputError, match=r"result file .*missing.jsonl does not exist"):
        read_result_stream(tmp_path / "missing.jsonl")
    binary = tmp_path / "binary.jsonl"
    binary.write_bytes(b'{"file":"a"}\n\xff\xfe\n')
    with pytest.raises(InputError, match=r"binary.jsonl line 2 is not UTF-8 text"):
        read_result_stream(binary)
