"""Qualification record (honed.probe.qualify), LIMITS.toml (honed.io.limits), the A4 sheet."""

from __future__ import annotations

import datetime as dt
import hashlib
import os
import re
import shutil
import subprocess

import pytest

from honed.errors import InputError
from honed.io.limits import parse_limits, read_limits
from honed.probe.metrology import budget_calibration
from honed.probe.qualify import LIMIT_KEYS, Limits, file_digest, qualify_calibration
from honed.probe.simulate import simulate_experiment
from honed.report.probe import qualification_sheet, write_qualification_sheet

pytestmark = pytest.mark.slow  # one simulated experiment (≈ 1 s) for the module

META = {"probe": "PLT_B s/n 4711", "cmm": "Sheffield RS-30", "artifact": "AL-60 s/n 12", "operator": "K. Smith"}  # fmt: skip
WHEN = "2026-03-01T14:05:00+01:00"


@pytest.fixture(scope="module")
def exp():
    return simulate_experiment(probe="plt-b", seed=0)


@pytest.fixture(scope="module")
def budget(exp):
    return budget_calibration(exp.measurements_calibration, exp.localization_calibration.artifact)


def test_record_pass_fail_and_not_judged(exp, budget, tmp_path):
    f = tmp_path / "meas.csv"
    f.write_bytes(b"facet,qx,qy,qz,gamma\n")
    ok = qualify_calibration(exp.calibration, budget=budget, meta=META, created=WHEN,
                             limits=Limits(max_expanded_t_um=5.0, max_residual_rms_um=3.0),
                             inputs={"measurements": f})  # fmt: skip
    assert ok.verdict == "pass" and ok.passed and len(ok.checks) == 2
    assert ok.inputs[0].sha256 == hashlib.sha256(f.read_bytes()).hexdigest()
    assert ok.created == WHEN and ok.identifiers["operator"] == "K. Smith"
    # U(t) comes from the budget: the largest of the three expanded uncertainties
    check = {c.key: c for c in ok.checks}["max_expanded_t_um"]
    assert check.value == pytest.approx(max(budget.expanded_t) * 1e3)
    fail = qualify_calibration(exp.calibration, budget=budget, meta=META, created=WHEN,
                               limits=Limits(max_expanded_t_um=1.0, max_condition_number=2.0))  # fmt: skip
    assert fail.verdict == "fail" and [c.passed for c in fail.checks] == [False, False]
    none = qualify_calibration(exp.calibration, meta=META, created=WHEN)
    assert none.verdict == "not judged"
    assert any("no limits given" in w for w in none.warnings)
    assert any("standard errors only" in w for w in none.warnings)  # no budget: Type A only


def test_record_json_carries_the_sheet(exp, budget):
    rec = qualify_calibration(exp.calibration, budget=budget, meta=META, created=WHEN,
                              limits=Limits(max_residual_rms_um=3.0))  # fmt: skip
    d = rec.to_dict()
    assert d["verdict"] == "pass" and d["created"] == WHEN
    assert d["checks"][0]["key"] == "max_residual_rms_um" and d["checks"][0]["unit"] == "µm"
    assert d["results"]["units"]["expanded_t_um"] == "µm"
    flat = rec.flat()  # the figures a results store keeps per calibration
    assert flat["probe"] == META["probe"] and flat["verdict"] == "pass"
    assert flat["expanded_uncertainty"] == pytest.approx(max(budget.expanded_t))
    assert flat["residual_rms"] == pytest.approx(exp.calibration.residual_rms)
    html = qualification_sheet(rec)
    for text in (*META.values(), WHEN, "PASS", "residual rms", "@page", "size: A4"):
        assert text in html


def test_record_input_errors(exp, tmp_path):
    with pytest.raises(InputError, match="has no UTC offset"):
        qualify_calibration(exp.calibration, created="2026-03-01T14:05:00")
    with pytest.raises(InputError, match="is not an ISO 8601 date and time"):
        qualify_calibration(exp.calibration, created="yesterday")
    with pytest.raises(InputError, match="must carry a time zone"):
        qualify_calibration(exp.calibration, created=dt.datetime(2026, 3, 1))
    with pytest.raises(InputError, match="meta 'operator' is empty"):
        qualify_calibration(exp.calibration, meta={"operator": " "})
    with pytest.raises(InputError, match="cannot read input file .*missing.csv"):
        qualify_calibration(exp.calibration, inputs={"m": tmp_path / "missing.csv"})
    rec = qualify_calibration(exp.calibration, meta={"probe": "P"})
    assert any("no cmm, artifact, operator given" in w for w in rec.warnings)


def test_sha256_known_answer(tmp_path):
    p = tmp_path / "abc"
    p.write_bytes(b"abc")  # FIPS 180-2 Appendix B.1
    assert (
        file_digest(p).sha256 == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    )


# ------------------------------------------------------------------------- LIMITS.toml


def test_limits_file_round_trip(tmp_path):
    p = tmp_path / "LIMITS.toml"
    p.write_text(
        "[limits]\nmax_expanded_t_um = 5.0\nmax_condition_number = 500\n", encoding="utf-8"
    )
    lim = read_limits(p)
    assert lim.given() == {"max_expanded_t_um": 5.0, "max_condition_number": 500.0}
    assert parse_limits("max_scale_deviation = 1e-3").max_scale_deviation == 1e-3  # top level


def test_limits_errors_name_the_key():
    with pytest.raises(
        InputError, match=r"unknown limit 'max_u_t'; valid keys are max_expanded_t_um"
    ):
        parse_limits("[limits]\nmax_u_t = 5")
    with pytest.raises(InputError, match="limit max_residual_rms_um must be a number"):
        parse_limits('max_residual_rms_um = "3"')
    with pytest.raises(InputError, match="limit max_condition_number must be a positive finite"):
        parse_limits("max_condition_number = -1")
    with pytest.raises(InputError, match="not valid TOML"):
        parse_limits("max_condition_number = ")
    with pytest.raises(InputError, match="unknown key 'meta' beside \\[limits\\]"):
        parse_limits("[limits]\nmax_condition_number = 1\n[meta]\nx = 1")
    with pytest.raises(InputError, match="unknown table 'other'"):
        parse_limits("[other]\nx = 1")
    assert set(LIMIT_KEYS) == {f for f in Limits.__dataclass_fields__ if f.startswith("max_")}


def test_read_limits_file_errors(tmp_path):
    with pytest.raises(InputError, match=r"limits file .*nope.toml does not exist; check the path"):
        read_limits(tmp_path / "nope.toml")
    # issue 10 item 1: only regular files are read (a named pipe would block the read forever)
    fifo = tmp_path / "limits.toml"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match=r"limits path .* is a named pipe \(FIFO\)"):
        read_limits(fifo)
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * 70_000)
    with pytest.raises(InputError, match="too large for a limits file"):
        read_limits(big)
    bad = tmp_path / "latin1.toml"
    bad.write_bytes("# caf\xe9\n".encode("latin-1"))
    with pytest.raises(InputError, match="not UTF-8 text"):
        read_limits(bad)


# ------------------------------------------------------------------------- sheet in a browser

#: Debian's Chromium (make test installs it; these tests are marked ``browser``, which make
#: check leaves out).
CHROMIUM = (
    shutil.which("chromium")
    or shutil.which("chromium-browser")
    or "chromium (missing: run make chromium)"
)


@pytest.mark.browser
def test_sheet_prints_on_one_a4_page(exp, budget, tmp_path):
    rec = qualify_calibration(exp.calibration, budget=budget, meta=META, created=WHEN,
                              limits=Limits(**{k: 1e9 for k in LIMIT_KEYS}))  # fmt: skip
    html = write_qualification_sheet(rec, tmp_path / "sheet.html")
    pdf = tmp_path / "sheet.pdf"
    subprocess.run(
        [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={tmp_path / 'profile'}",
            "--no-pdf-header-footer",
            f"--print-to-pdf={pdf}",
            html.as_uri(),
        ],  # fmt: skip
        check=True,
        capture_output=True,
        timeout=120,
    )
    data = pdf.read_bytes()
    # one page, A4 (210 × 297 mm = 595.28 × 841.89 pt; Chromium rounds to whole device
    # pixels): every limit row and the verdict fit without loss
    assert len(re.findall(rb"/Type\s*/Page\b", data)) == 1
    boxes = re.findall(rb"/MediaBox\s*\[0 0 ([0-9.]+) ([0-9.]+)\]", data)
    assert boxes and all(
        abs(float(w) - 595.28) < 1 and abs(float(h) - 841.89) < 1 for w, h in boxes
    )
