"""honed.io.doe: optimization specs (TOML), run tables, embedded paper data and specs."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from honed.doe import paper
from honed.errors import InputError
from honed.io.doe import (
    PAPER_GROUPS,
    infer_factors,
    load_optimization_spec,
    paper_spec_path,
    read_doe_data,
    read_paper_table3,
)
from honed.workflows.doe import build_problem

BASE = """
[factors.v]
low = 10.0
high = 38.0
[factors.f]
low = 0.04
high = 0.22
"""
GOOD = (
    BASE
    + """
[responses.T]
equation = "14.3911 - 0.2039*v - 30.9241*f + 0.5473*v*f"
goal = "maximize"
low = 5.0
high = 20.0
"""
)


def _spec(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return path


def test_embedded_table3_and_specs() -> None:
    t3 = read_paper_table3()
    assert t3.shape == (20, 11) and t3["DIMI"].sum() == pytest.approx(1792.0)
    for group in PAPER_GROUPS:
        spec = load_optimization_spec(paper_spec_path(group))
        assert list(spec.factors) == list(paper.FACTORS)
        assert spec.steps == paper.PAPER_STEPS
        assert set(spec.goals) == {"T", "MRR", "DIMI", "Ra"}
        low, high = paper.TABLE6_BANDS[group]
        assert (spec.goals["DIMI"].low, spec.goals["DIMI"].high) == (low, high)
        problem = build_problem(spec)
        x = np.array([[20.0, 0.1, 0.5, 0.0, 0.8]])
        for name, fn in paper.paper_responses().items():
            assert problem.responses[name](x) == pytest.approx(fn(x))


def test_data_response_is_fitted(tmp_path: Path) -> None:
    read_paper_table3().to_csv(tmp_path / "runs.csv", index=False)
    text = BASE.replace(
        "[factors.f]",
        "[factors.d]\nlow = 0.25\nhigh = 1.0\n[factors.alpha]\nlow = -6.0\nhigh = 6.0\n[factors.r]\nlow = 0.4\nhigh = 1.2\n[factors.f]",
    )
    text += '\n[responses.T]\ndata = "runs.csv"\nmodel = "2fi"\nreduce = 0.05\ngoal = "maximize"\nlow = 5.0\nhigh = 20.0\nweight = 2.0\n'
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        spec = load_optimization_spec(_spec(tmp_path, text))
        # the reader only reads: the data response is a path and a model name until the
        # workflow fits it
        assert spec.responses["T"].data == tmp_path / "runs.csv"
        assert spec.responses["T"].model == "2fi" and spec.responses["T"].reduce == 0.05
        problem = build_problem(spec)
    fit = problem.fits["T"]
    assert set(fit.terms[1:]) == {"v", "f", "alpha", "r", "v:f"}
    assert spec.goals["T"].weight == 2.0
    assert "fitted (2fi)" in problem.sources["T"]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("x = 1\n" + GOOD, "unknown key 'x'"),
        (
            "[responses.T]\nequation = '1'\ngoal='maximize'\nlow=0\nhigh=1\n",
            "no \\[factors.NAME\\] tables",
        ),
        (BASE, "no \\[responses.NAME\\] tables"),
        (BASE.replace("low = 10.0", "lo = 10.0"), "unknown key 'lo' \\(did you mean 'low'\\?\\)"),
        (BASE.replace("high = 38.0", "high = 5.0"), "low must be < high"),
        (BASE.replace("high = 38.0", "high = '38'"), "high must be a finite number"),
        (BASE.replace("high = 38.0", "high = 38.0\nstep = 5.0"), "step 5 must be > 0 and divide"),
        (BASE.replace("[factors.f]", "[factors.exp]"), "cannot be a factor name"),
        (GOOD.replace("v*f", "v*ff"), "unknown name 'ff' \\(did you mean 'f'\\?\\)"),
        (GOOD.replace('v*f"', 'v*f +"'), "not a valid expression"),
        (GOOD.replace("equation = ", "data = 'x.csv'\nequation = "), "exactly one of equation"),
        (
            GOOD.replace('goal = "maximize"', 'goal = "maximise"'),
            "goal 'maximise' is not supported",
        ),
        (GOOD.replace("high = 20.0", "high = 2.0"), "low < high"),
        (GOOD.replace('goal = "maximize"', 'goal = "target"'), "needs target"),
        (GOOD.replace('goal = "maximize"', 'goal = "none"'), "low needs a goal"),
        (
            GOOD.replace("low = 5.0\nhigh = 20.0", "low = 5.0\nhigh = 20.0\nshape = 0"),
            "must be > 0",
        ),
        (GOOD.replace("[responses.T]", "[responses.v]"), "already a factor"),
        (GOOD + "[options]\nseed = -1\n", "seed must be a whole number"),
        (GOOD + "[options]\nsed = 1\n", "unknown key 'sed'"),
        (BASE + "[responses.T]\nequation = '1 + v'\n", "gives no response a goal"),
        ("[factors\n", "not valid TOML"),
        (GOOD.replace("equation = ", "data = 'nope.csv'\n#"), "does not exist"),
        (BASE.replace("low = 10.0", "low = 10.0\nunit = 3"), "unit must be a short text"),
        (BASE.replace("low = 10.0", "low = 10.0\nunit = '[m]'"), "no brackets"),
        (GOOD.replace("low = 5.0", "unit = 'min'\nlow = 5.0\nunits = 1"), "unknown key 'units'"),
    ],
)
def test_spec_errors(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(InputError, match=message):
        load_optimization_spec(_spec(tmp_path, text))


def test_spec_path_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        load_optimization_spec(tmp_path / "none.toml")
    with pytest.raises(InputError, match="is a folder"):
        load_optimization_spec(tmp_path)
    with pytest.raises(InputError, match="no spec; choose one of II, III, IV"):
        paper_spec_path("I")
    (tmp_path / "bad.csv").write_text("v,f\n1,2\n3,x\n")
    with pytest.raises(InputError, match="row 3: column 'f' has 'x'"):
        read_doe_data(tmp_path / "bad.csv", ["v"], ["f"])


def test_units_are_spec_keys_and_the_shipped_specs_carry_them(tmp_path: Path) -> None:
    text = BASE.replace("low = 10.0", 'low = 10.0\nunit = "m/min"') + GOOD[len(BASE) :].replace(
        "low = 5.0", 'unit = "min"\nlow = 5.0'
    )
    spec = load_optimization_spec(_spec(tmp_path, text))
    assert spec.units == {"v": "m/min", "T": "min"} and spec.responses["T"].unit == "min"
    shipped = load_optimization_spec(paper_spec_path("IV"))  # Table 1's units, Sec. 2
    assert shipped.units == {
        "v": "m/min",
        "f": "mm/rev",
        "d": "mm",
        "alpha": "deg",
        "r": "mm",
        "T": "min",
        "MRR": "mm^3/min",
        "DIMI": "µm",
        "Ra": "µm",
        "sigma_c": "MPa",
        "sigma_l": "MPa",
    }


def test_infer_factors_takes_the_columns_set_at_few_levels() -> None:
    # Table 3 holds five factors (2 levels + centre) and five responses; only T is named, and
    # the other responses vary from run to run (13-20 distinct values in 20 runs).
    found = infer_factors(read_paper_table3(), ["T"])
    assert found.factors == dict(paper.FACTORS)  # min and max are Table 1's levels
    assert "trial (bookkeeping)" in found.notes[1]
    assert "Ra (13 different values in 20 runs, as a response)" in found.notes[1]
    table = {"run": [1, 2, 3, 4], "c": [1.0] * 4, "tool": ["A", "B", "B", "A"], "y": [1, 2, 3, 5]}
    found = infer_factors(table, ["y"], block=None)
    assert found.factors == {"tool": ("A", "B")}
    assert "c (constant)" in found.notes[1]
    with pytest.raises(InputError, match="found no factor column in the data"):
        infer_factors({"x": [1.0, 2.0, 3.0, 4.0], "y": [1, 2, 3, 4]}, ["y"])


def test_data_response_from_a_spreadsheet_with_unit_headers(tmp_path: Path) -> None:
    from tests.unit.spreadsheets import write_xlsx

    t3 = read_paper_table3()
    units = {"v": "m/min", "f": "mm/rev", "d": "mm", "alpha": "deg", "r": "mm", "T": "min"}
    header = [f"{c} [{units[c]}]" if c in units else c for c in t3.columns]
    write_xlsx(tmp_path / "runs.xlsx", {"Runs": [header, *t3.itertuples(index=False)]})
    text = "".join(
        f"[factors.{n}]\nlow = {lo}\nhigh = {hi}\n" for n, (lo, hi) in paper.FACTORS.items()
    )
    text += '[responses.T]\ndata = "runs.xlsx"\nmodel = "2fi"\ngoal = "maximize"\nlow = 5.0\nhigh = 20.0\n'
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        problem = build_problem(load_optimization_spec(_spec(tmp_path, text)))
    assert problem.units["v"] == "m/min" and problem.units["T"] == "min"
    assert problem.fits["T"].units["response"] == "min"
    conflict = text.replace("[responses.T]\n", '[responses.T]\nunit = "s"\n')
    with pytest.raises(
        InputError, match="T is in min according to the data's header but s is given"
    ):
        build_problem(load_optimization_spec(_spec(tmp_path, conflict)))
