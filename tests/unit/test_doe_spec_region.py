"""Spec keys of the optimizer's science: ``[region]``, box / piecewise / categorical goals,
``[options]`` objective, level, strict, n_candidates; through the workflow and the CLI.

Known answers: a linear response over a sphere peaks where its gradient meets the sphere, so
the optimum's coded radius equals the sphere's; a response rising in both factors against a
linear constraint peaks on the constraint; a box goal beside a falling ramp is met at the
box's lower edge; a piecewise goal peaks at its d = 1 vertex; a categorical goal picks the
level with the better combined D (computed by hand below).
"""

from __future__ import annotations

import json
import math
import re
import warnings
from pathlib import Path
from typing import Any

import pytest

from honed.errors import InputError
from honed.io.doe import FACTOR_KEYS, load_optimization_spec, spec_keys
from honed.workflows import doe
from tests.tolerances import DOE_SPEC_REGION_ATOL

TWO = """
[factors.x1]
low = -1.0
high = 1.0
[factors.x2]
low = 0.0
high = 10.0
unit = "mm"
"""
LINEAR = (
    TWO
    + """
[responses.y]
equation = "x1 + 0.2*x2"
unit = "N"
goal = "maximize"
low = -5.0
high = 5.0
"""
)


def _spec(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _coded_radius(factors: dict[str, Any]) -> float:
    c1 = factors["x1"]  # -1..1 is already coded
    c2 = (factors["x2"] - 5.0) / 5.0
    return math.hypot(c1, c2)


def test_sphere_optimum_lies_on_the_sphere(tmp_path: Path) -> None:
    # y = x1 + 0.2 x2 = c1 + c2 + 1 in coded units: the maximum over the ball of radius 0.8
    # is at c1 = c2 = 0.8/sqrt(2), on the sphere.
    spec = _spec(tmp_path, LINEAR + "[region]\nsphere = 0.8\n")
    result = doe.optimize(spec)
    assert _coded_radius(result.optimum.factors) == pytest.approx(0.8, abs=DOE_SPEC_REGION_ATOL)
    assert result.optimum.factors["x1"] == pytest.approx(
        0.8 / math.sqrt(2), abs=DOE_SPEC_REGION_ATOL
    )
    assert result.sphere_radius() == pytest.approx(0.8, abs=DOE_SPEC_REGION_ATOL)
    doc = result.to_dict()
    assert doc["region"] == {"box": True, "sphere": 0.8, "constraints": []}
    assert "sphere of radius 0.8 in coded units, the optimum at 0.8" in result.summary()


def test_a_binding_linear_constraint_holds_with_equality(tmp_path: Path) -> None:
    # y rises in x1 and x2; x1 + 0.1*x2 <= 0.5 (natural units) cuts the corner (1, 10), so
    # the optimum lies on the line.  Along it y = x1 + 0.2 (5 - 10 x1)... = 1 - x1: the best
    # point of the line inside the box is x1 = -0.5, x2 = 10.
    spec = _spec(tmp_path, LINEAR + '[region]\nconstraints = ["x1 + 0.1*x2 <= 0.5"]\n')
    best = doe.optimize(spec).optimum
    x1, x2 = best.factors["x1"], best.factors["x2"]
    assert x1 + 0.1 * x2 == pytest.approx(0.5, abs=DOE_SPEC_REGION_ATOL)
    assert (x1, x2) == (
        pytest.approx(-0.5, abs=DOE_SPEC_REGION_ATOL),
        pytest.approx(10.0, abs=DOE_SPEC_REGION_ATOL),
    )


def test_box_goal_is_met_at_its_edge_beside_a_falling_ramp(tmp_path: Path) -> None:
    # y = x1 must lie in the box 0.2..0.5 (d = 1 inside, 0 outside); z = -x1 is maximized,
    # so the optimum is the smallest x1 in the box: 0.2, with D = sqrt(1 * 0.8).
    text = (
        TWO
        + """
[responses.y]
equation = "x1"
goal = "box"
low = 0.2
high = 0.5
[responses.z]
equation = "-x1 + 0*x2"
goal = "maximize"
low = -1.0
high = 0.0
"""
    )
    best = doe.optimize(_spec(tmp_path, text)).optimum
    assert best.factors["x1"] == pytest.approx(0.2, abs=DOE_SPEC_REGION_ATOL)
    assert best.desirability["y"] == 1.0
    assert best.overall == pytest.approx(math.sqrt(0.8), abs=DOE_SPEC_REGION_ATOL)


def test_piecewise_goal_peaks_at_its_vertex(tmp_path: Path) -> None:
    text = TWO + (
        '[responses.y]\nequation = "x1 + 0*x2"\ngoal = "piecewise"\n'
        "points = [[-1.0, 0.0], [0.3, 1.0], [1.0, 0.2]]\n"
    )
    spec = load_optimization_spec(_spec(tmp_path, text))
    assert spec.goals["y"].points == ((-1.0, 0.0), (0.3, 1.0), (1.0, 0.2))
    best = doe.optimize(spec).optimum
    assert best.factors["x1"] == pytest.approx(0.3, abs=DOE_SPEC_REGION_ATOL)
    assert best.overall == pytest.approx(1.0, abs=DOE_SPEC_REGION_ATOL)


CATEGORICAL_RUNS = "x,tool,y\n" + "".join(
    f"{x},{tool},{2 + x + (1 if tool == 'B' else 0) + e}\n"
    for x, e in ((-1, 0.01), (0, -0.01), (1, 0.01), (-1, -0.01), (0, 0.01), (1, -0.01))
    for tool in ("A", "B")
)


@pytest.mark.parametrize(
    ("values", "level"),
    [("{A = 1.0, B = 0.2}", "A"), ("{A = 0.2, B = 1.0}", "B")],
)
def test_categorical_goal_of_a_text_factor(tmp_path: Path, values: str, level: str) -> None:
    # y = 2 + x + [tool = B]: maximize y (0..5) is best at x = 1 for either tool, d = 0.6 (A)
    # or 0.8 (B).  With d_tool(A) = 1, d_tool(B) = 0.2: D(A) = sqrt(0.6) = 0.775 beats
    # D(B) = sqrt(0.16) = 0.4; with the values swapped, D(B) = sqrt(0.8) beats sqrt(0.12).
    (tmp_path / "runs.csv").write_text(CATEGORICAL_RUNS)
    text = f"""
[factors.x]
low = -1.0
high = 1.0
[factors.tool]
levels = ["A", "B"]
goal = "categorical"
values = {values}
[responses.y]
data = "runs.csv"
model = "linear"
goal = "maximize"
low = 0.0
high = 5.0
"""
    spec = load_optimization_spec(_spec(tmp_path, text))
    assert spec.levels == {"tool": ("A", "B")} and list(spec.factors) == ["x"]
    result = doe.optimize(spec)
    best = result.optimum
    assert best.factors["tool"] == level
    assert best.factors["x"] == pytest.approx(1.0, abs=DOE_SPEC_REGION_ATOL)
    d_y = (3.0 + (1.0 if level == "B" else 0.0)) / 5.0
    assert best.overall == pytest.approx(math.sqrt(d_y), abs=1e-3)  # fitted y to ~0.01
    assert result.to_dict()["intervals"]["y"]["level"] == 0.95
    assert re.search(rf"^tool +{level} +A, B$", result.summary(), re.M)


LOF_RUNS = "x1,x2,y\n" + "".join(
    f"{x},{z},{x * x + e}\n" for x in (-1, 0, 1) for z in (0, 10) for e in (0.01, -0.01)
)
LOF_SPEC = """
[factors.x1]
low = -1.0
high = 1.0
[factors.x2]
low = 0.0
high = 10.0
[responses.y]
data = "runs.csv"
model = "linear"
goal = "maximize"
low = 0.0
high = 1.0
"""


def test_strict_refuses_a_model_with_lack_of_fit(tmp_path: Path) -> None:
    # a straight line through y = x1² (replicated, noise 0.01): lack of fit p ~ 1e-8
    (tmp_path / "runs.csv").write_text(LOF_RUNS)
    spec = _spec(tmp_path, LOF_SPEC)
    with pytest.warns(UserWarning, match="significant lack of fit"):
        result = doe.optimize(spec)
    assert result.to_dict()["adequacy"]["y"]["adequate"] is False
    assert "model of y: lack-of-fit p" in result.summary()
    with pytest.raises(InputError, match="spec.toml: .* leave out --strict"):
        doe.optimize(spec, strict=True)
    strict = _spec(tmp_path, LOF_SPEC + "[options]\nstrict = true\n", "strict.toml")
    with pytest.raises(InputError, match="significant lack of fit"):
        doe.optimize(strict)


def test_options_level_objective_and_sizes(tmp_path: Path, monkeypatch) -> None:
    import honed.doe.optimize as core

    seen: dict[str, Any] = {}
    real = core.optimize_desirability

    def spy(*args: Any, **kwargs: Any) -> Any:
        seen.clear()
        seen.update(kwargs)
        return real(*args, **kwargs)

    monkeypatch.setattr(core, "optimize_desirability", spy)
    doe.optimize(_spec(tmp_path, LINEAR))
    # the core's tuned defaults stand unless the spec sets a size
    assert not {"n_screen", "n_starts", "n_candidates", "n_alternatives"} & set(seen)
    assert seen["level"] == 0.95 and seen["objective"] == "mean" and seen["strict"] is False
    text = LINEAR + (
        "[options]\nn_screen = 512\nn_candidates = 16\nlevel = 0.9\nobjective = 'mean'\n"
    )
    result = doe.optimize(_spec(tmp_path, text, "sized.toml"))
    assert seen["n_screen"] == 512 and seen["n_candidates"] == 16 and "n_starts" not in seen
    assert seen["level"] == 0.9 and result.level == 0.9
    assert doe.optimize(_spec(tmp_path, text, "sized.toml"), level=0.8).level == 0.8


def test_pessimistic_objective_from_the_spec(tmp_path: Path) -> None:
    # D of the unfavourable prediction bound is below D of the mean at the same goals
    (tmp_path / "runs.csv").write_text(CATEGORICAL_RUNS)
    text = """
[factors.x]
low = -1.0
high = 1.0
[factors.tool]
levels = ["A", "B"]
[responses.y]
data = "runs.csv"
model = "linear"
goal = "maximize"
low = 0.0
high = 5.0
[options]
objective = "pessimistic"
"""
    result = doe.optimize(_spec(tmp_path, text))
    doc = result.to_dict()
    assert doc["objective"] == "pessimistic"
    pi_low = doc["intervals"]["y"]["pi"][0]
    assert doc["overall"] == pytest.approx(pi_low / 5.0, abs=1e-6)
    assert "pessimistic" in result.summary()


def test_public_key_lists() -> None:
    assert "unit" in FACTOR_KEYS and spec_keys("region") == ("sphere", "constraints", "box")
    assert "points" in spec_keys("responses") and "strict" in spec_keys("options")
    with pytest.raises(InputError, match="spec table 'regions' does not exist"):
        spec_keys("regions")


GOAL = '[responses.y]\nequation = "x1 + x2"\ngoal = "maximize"\nlow = 0.0\nhigh = 1.0\n'


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ("[region]\nspher = 1.0\n", r"\[region\] has the unknown key 'spher' \(did you mean"),
        ("[region]\nsphere = -1.0\n", r"\[region\]: sphere must be a radius > 0 in coded"),
        ("[region]\nsphere = 'big'\n", r"\[region\]: sphere must be a finite number"),
        ("[region]\nconstraints = [1]\n", r"constraints must be a list of text"),
        ("[region]\nconstraints = ['x1 + x3 <= 1']\n", r"\[region\]: .*unknown name 'x3'"),
        ("[region]\nconstraints = ['x1*x2 <= 1']\n", r"\[region\]: .*is not linear"),
        ("[region]\nconstraints = ['x1 = 1']\n", r"\[region\]: .*only <=, <, >= and >"),
        ("[region]\nbox = 'no'\n", r"\[region\]: box must be true or false"),
        ("[region]\nbox = false\n", r"\[region\]: region box = false needs a sphere"),
        ("region = 1\n", r"\[region\] must be a table"),
        ("[options]\nobjective = 'geometric'\n", r"objective 'geometric' is not supported"),
        ("[options]\nlevel = 95\n", r"\[options\]: level must be a confidence level"),
        ("[options]\nstrict = 1\n", r"\[options\]: strict must be true or false"),
        ("[options]\nn_screen = 4\n", r"n_screen must be a whole number >= 16"),
        ("[options]\nn_starts = 100000\n", r"n_starts must be at most 256"),
        ("[options]\nn_candidate = 4\n", r"unknown key 'n_candidate' \(did you mean"),
    ],
)
def test_region_and_option_errors(tmp_path: Path, extra: str, message: str) -> None:
    text = TWO + GOAL
    if extra.startswith("region = "):
        text = extra + text
        extra = ""
    with pytest.raises(InputError, match=r"spec file .*spec\.toml.*" + message):
        load_optimization_spec(_spec(tmp_path, text + extra))


@pytest.mark.parametrize(
    ("goal", "message"),
    [
        (
            'goal = "box"\nlow = 0.5\nhigh = 0.2\n',
            r"\[responses.y\]: desirability needs low < high",
        ),
        ('goal = "box"\nlow = 0.0\nhigh = 1.0\nshape = 2.0\n', r"a box goal has no shape"),
        (
            'goal = "maximize"\nlow = 0.0\nhigh = 1.0\ntarget = 0.5\n',
            r'target needs goal = "target"',
        ),
        ('goal = "piecewise"\n', r'goal = "piecewise" needs points as \[y, d\] pairs'),
        ('goal = "piecewise"\npoints = [[0, 0]]\n', r"at least two \(y, d\) points"),
        ('goal = "piecewise"\npoints = [[0, 0], [1, 2]]\n', r"values must lie in \[0, 1\]"),
        ('goal = "piecewise"\npoints = [[0, 0], [1, 1]]\nlow = 0.0\n', r"from points, not low"),
        ('goal = "maximize"\nlow = 0.0\nhigh = 1.0\npoints = [[0, 0], [1, 1]]\n', "points needs"),
        ('goal = "categorical"\n', r"categorical goals belong to text factors"),
    ],
)
def test_goal_errors(tmp_path: Path, goal: str, message: str) -> None:
    text = TWO + '[responses.y]\nequation = "x1 + x2"\n' + goal
    with pytest.raises(InputError, match=message):
        load_optimization_spec(_spec(tmp_path, text))


TEXT_FACTOR = '[factors.tool]\nlevels = ["A", "B"]\n'


@pytest.mark.parametrize(
    ("factor", "message"),
    [
        (
            'levels = ["A", "B"]\nlow = 0.0\n',
            r"\[factors.tool\]: a text factor has levels, not low",
        ),
        ("levels = []\n", r"levels must be a list of level names"),
        ('levels = ["A", "A"]\n', r"levels must be distinct"),
        ('levels = ["A", "B"]\ngoal = "maximize"\n', r"goal must be \"categorical\""),
        ('levels = ["A", "B"]\ngoal = "categorical"\n', r"needs values = \{A = 1.0"),
        ('levels = ["A", "B"]\ngoal = "categorical"\nvalues = {A = 1.0}\n', r"missing B"),
        (
            'levels = ["A", "B"]\ngoal = "categorical"\nvalues = {A = 1.0, B = 2.0}\n',
            r"values must lie in \[0, 1\]",
        ),
        (
            'levels = ["A", "B"]\nvalues = {A = 1.0, B = 0.5}\n',
            r'values needs goal = "categorical"',
        ),
        ('low = 0.0\nhigh = 1.0\ngoal = "categorical"\n', r"goal belongs to a text factor"),
    ],
)
def test_text_factor_errors(tmp_path: Path, factor: str, message: str) -> None:
    text = TWO + "[factors.tool]\n" + factor + GOAL
    with pytest.raises(InputError, match=message):
        load_optimization_spec(_spec(tmp_path, text))


def test_an_equation_cannot_use_a_text_factor(tmp_path: Path) -> None:
    text = TWO + TEXT_FACTOR + GOAL.replace("x1 + x2", "x1 + tool")
    with pytest.raises(InputError, match="uses the text factor 'tool'; an equation takes"):
        load_optimization_spec(_spec(tmp_path, text))


def test_cli_optimize_sphere_spec_json_and_text(run, tmp_path: Path) -> None:
    spec = _spec(tmp_path, LINEAR + '[region]\nsphere = 0.8\nconstraints = ["x2 <= 9"]\n')
    code, out, _ = run(["doe", "optimize", str(spec), "--json", "--level", "0.9"])
    assert code == 0
    doc = json.loads(out)
    for key in ("factors", "responses", "desirability", "overall", "alternatives", "units"):
        assert key in doc
    for key in ("intervals", "adequacy", "region", "objective", "level", "start", "basin"):
        assert key in doc
    assert doc["level"] == 0.9 and doc["region"]["constraints"] == ["x2 <= 9"]
    assert doc["units"]["factors"] == {"x1": "", "x2": "mm"}
    assert doc["units"]["responses"]["y"] == "N"
    assert _coded_radius(doc["factors"]) == pytest.approx(0.8, abs=DOE_SPEC_REGION_ATOL)
    code, out, _ = run(["doe", "optimize", str(spec)])
    assert code == 0
    assert "x2 <= 9 (natural units)" in out and "sphere of radius 0.8" in out
    assert " mm " in out and " N " in out


def test_cli_strict_and_spec_errors_are_one_line(run, tmp_path: Path) -> None:
    (tmp_path / "runs.csv").write_text(LOF_RUNS)
    spec = _spec(tmp_path, LOF_SPEC)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        code, _, err = run(["doe", "optimize", str(spec), "--strict"])
    assert code == 1 and err.startswith("error: ") and err.count("\n") == 1
    assert "significant lack of fit" in err and "Traceback" not in err
    bad = _spec(tmp_path, LINEAR + "[region]\nsphere = 0\n", "bad.toml")
    code, _, err = run(["doe", "optimize", str(bad)])
    assert code == 1 and "bad.toml, [region]: sphere must be a radius > 0" in err


@pytest.mark.slow  # matplotlib renders two figures (~1 s)
def test_report_draws_the_region_with_units_and_readable_labels(tmp_path: Path) -> None:
    from honed.report.doe import contour_label
    from honed.report.html import Figure

    # 2831.7 at 3 significant digits was "MRR=2.83e+03": every integer digit is kept
    assert contour_label("MRR", 2831.7, "mm^3/min") == "MRR = 2832 mm^3/min"
    assert contour_label("Ra", 0.4, "µm") == "Ra = 0.4 µm"
    assert contour_label("y", 3.5e20) == "y = 3.5e+20"
    spec = _spec(
        tmp_path, LINEAR + '[region]\nsphere = 0.8\nconstraints = ["x1 + 0.1*x2 <= 1.5"]\n'
    )
    section = doe.optimize(spec).optimum_section()
    figures = [b for b in section.blocks if isinstance(b, Figure)]
    overlay = figures[0]
    assert "dashed: the search region" in overlay.caption
    assert "x2 [mm]" in overlay.svg and "x1" in overlay.svg


def test_the_docs_sphere_example_runs_as_printed(tmp_path: Path) -> None:
    # docs/doe.md, "Worked example": the spec on the page, the D and setting it prints
    page = (Path(__file__).parents[2] / "docs" / "doe.md").read_text(encoding="utf-8")
    block = page.split("<!-- sphere-example -->", 1)[1].split("```toml\n", 1)[1].split("```")[0]
    best = doe.optimize(_spec(tmp_path, block, "sphere.toml"))
    x = best.optimum.factors
    assert f"composite desirability D = {best.optimum.overall:.4g} (continuous)" in page
    assert f"v         {x['v']:.6g}   m/min" in page
    assert best.sphere_radius() == pytest.approx(1.5, abs=DOE_SPEC_REGION_ATOL)
    assert x["v"] + 100 * x["f"] == pytest.approx(28.0, abs=DOE_SPEC_REGION_ATOL)


def test_text_factors_are_refused_where_numeric_ones_are_needed(tmp_path: Path) -> None:
    from honed.workflows.workbench import doe_spec_study

    (tmp_path / "runs.csv").write_text(CATEGORICAL_RUNS)
    text = (
        '[factors.x]\nlow = -1.0\nhigh = 1.0\n[factors.tool]\nlevels = ["A", "B"]\n'
        '[responses.y]\ndata = "runs.csv"\nmodel = "linear"\ngoal = "maximize"\n'
        "low = 0.0\nhigh = 5.0\n"
    )
    spec = _spec(tmp_path, text)
    with pytest.raises(InputError, match="--robustness works on numeric factors only"):
        doe.optimize(spec, robustness=10)
    with pytest.raises(InputError, match="spec.toml has the text factor 'tool'; the profiler"):
        doe_spec_study(spec)


@pytest.mark.slow  # the store (SQLAlchemy) and three optimizations: ~3 s
def test_store_records_the_region_and_a_new_level(run, tmp_path: Path) -> None:
    db = f"sqlite:///{tmp_path / 'store.sqlite3'}"
    spec = _spec(tmp_path, LINEAR + "[region]\nsphere = 0.8\n")
    for extra in ([], [], ["--level", "0.9"]):  # the same run twice is one record
        code, _, err = run(["doe", "optimize", str(spec), "--store", db, *extra])
        assert code == 0, err
    _, listed, _ = run(["store", "list", "--store", db, "--kind", "doe", "--json"])
    assert len(json.loads(listed)) == 2
    _, shown, _ = run(["store", "show", "doe:1", "--store", db, "--json"])
    assert json.loads(shown)["spec"]["region"] == {"box": True, "sphere": 0.8, "constraints": []}
