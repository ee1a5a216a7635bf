"""The README's command tour runs as written on ``honed examples`` output (issue 11 item 5)."""

from __future__ import annotations

import re
import shlex
from collections.abc import Callable, Sequence
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"


def tour_commands(text: str) -> list[list[str]]:
    """The commands of the README's tour: the code block under "## Command line"."""
    section = text.split("## Command line", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"^```[a-z]*\n(.*?)^```", section, flags=re.M | re.S)
    block = next(b for b in blocks if b.lstrip().startswith("honed examples"))
    joined = re.sub(r"\\\n\s*", " ", block)  # continuation lines
    return [shlex.split(line, comments=True) for line in joined.splitlines() if line.strip()]


def test_the_tour_is_found_and_starts_with_the_examples() -> None:
    commands = tour_commands(README.read_text(encoding="utf-8"))
    assert commands[0] == ["honed", "examples", "ex"]
    assert len(commands) >= 15 and all(c[0] == "honed" for c in commands)
    verbs = {tuple(c[1:3]) for c in commands}
    assert {("probe", "calibrate"), ("doe", "fit"), ("edge", "radius")} <= verbs


@pytest.mark.slow
def test_every_tour_command_runs_as_written(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    run: Callable[[Sequence[str]], tuple[int, str, str]],
) -> None:
    monkeypatch.chdir(tmp_path)
    for command in tour_commands(README.read_text(encoding="utf-8")):
        code, out, err = run(command[1:])
        assert code == 0, f"{shlex.join(command)} exited {code}: {err.strip()}"
        assert out.strip(), shlex.join(command)
    # what the tour says it makes: X3P profile and areal inputs, a filed calibration report
    assert (tmp_path / "ex" / "edge" / "profiles" / "areal_edge.x3p").is_file()
    report = (tmp_path / "cal.html").read_text(encoding="utf-8")
    assert "SHA-256" in report and "PLT-B" in report and "Verdict: pass" in report
    # the filed calibration: a QIF 3 document valid against the vendored schema, and the sheet
    from honed.io.qif import read_qif, validate_qif

    schema = Path(__file__).parents[1] / "data" / "qif3"
    assert validate_qif(read_qif(tmp_path / "cal.qif"), schema_dir=schema) == []
    sheet = (tmp_path / "qualification.html").read_text(encoding="utf-8")
    assert "PLT-B" in sheet and "pass" in sheet


def test_every_help_line_is_a_whole_sentence() -> None:
    import typer

    from honed.cli import AREAS, app

    root = typer.main.get_command(app)
    for area in AREAS:
        command = root.get_command(None, area)  # type: ignore[attr-defined]
        verbs = getattr(command, "commands", {area: command})
        for name, verb in verbs.items():
            line = verb.get_short_help_str(limit=80)  # what `honed AREA --help` lists
            assert line.endswith(".") and not line.endswith("..."), (area, name, line)
            for param in verb.params:
                if getattr(param, "hidden", False):  # removed or deprecated spellings
                    continue
                text = (getattr(param, "help", None) or "").strip()
                assert text[:1].isupper() and text.endswith((".", ")")), (area, name, text)


@pytest.mark.slow
def test_examples_are_the_same_bytes_every_run(examples_dir: Path, tmp_path: Path) -> None:
    import hashlib

    from honed.workflows.examples import EXAMPLES, examples

    again = examples(tmp_path / "again")

    def digests(root: Path) -> dict[str, str]:
        return {
            str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*"))
            if p.is_file()
        }

    assert digests(examples_dir) == digests(tmp_path / "again")
    assert "edge/profiles/areal_edge.x3p" in again.files and "probe/measurements.csv" in again.files
    # the areal scan reads back as a surface whose cut has the radius it was made with
    from honed.edge.radius import measure_edge_radius
    from honed.io.profiles import read_profile_cuts

    ((_, cut),) = read_profile_cuts(examples_dir / "edge" / "profiles" / "areal_edge.x3p")
    fitted = measure_edge_radius(cut)
    assert abs(fitted.radius_um - EXAMPLES["areal"]["radius_um"]) < 5 * fitted.radius_stderr_um


def test_examples_refuse_a_file_as_the_folder(
    tmp_path: Path, run: Callable[[Sequence[str]], tuple[int, str, str]]
) -> None:
    target = tmp_path / "taken"
    target.write_text("x")
    code, _out, err = run(["examples", str(target)])
    assert code == 1 and f"{target} is a file; give a folder for the example files" in err
