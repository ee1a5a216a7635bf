"""honed.workflows.doe: fit, analyze, predict and optimize by name, with units, from any file.

Independent truths: statsmodels' OLS prediction intervals (another least-squares code) for
``predict``; a noise-free quadratic with a known stationary point for ``analyze``; Table 3 of
Subhas et al. (2000) and its plain CSV for the readers (the same numbers must give the same fit,
bit for bit); Lenth's (1989) margins from ``honed.doe.rsm.lenth_pse`` for the ME/SME choice.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from honed.doe.paper import FACTORS
from honed.errors import DegenerateError, InputError
from honed.io.doe import paper_spec_path, read_paper_table3
from honed.workflows import doe
from tests.tolerances import DOE_PREDICT_RTOL, DOE_STATIONARY_EXACT
from tests.unit.spreadsheets import write_xlsx

T_MODEL = "v,f,alpha,r,v:f"  # Eq. (6) of Subhas et al.
UNITS = {"v": "m/min", "f": "mm/rev", "d": "mm", "alpha": "deg", "r": "mm", "T": "min"}


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Table 3 has 3 pure-error df: an expected HonedWarning
        yield


@pytest.fixture(scope="module")
def table3():
    return read_paper_table3()


def _numbers(result: doe.DoeFit | doe.DoeAnalysis | doe.DoePrediction) -> dict:
    document = result.to_dict()
    document.pop("data", None)  # where the runs came from differs by design
    return document


# --- by name, never by position (issue 11 item 1) ----------------------------------------------


def test_reordered_columns_give_identical_results(table3, tmp_path: Path) -> None:
    reordered = table3[list(table3.columns)[::-1]]
    at = {
        "v": [20.0, 30.0],
        "f": [0.1, 0.05],
        "d": [0.5, 0.5],
        "alpha": [0.0, 3.0],
        "r": [0.8, 1.0],
    }
    at_reordered = {k: at[k] for k in ["r", "alpha", "d", "f", "v"]}
    factors_reordered = {k: FACTORS[k] for k in ["r", "d", "alpha", "v", "f"]}
    for run in (
        lambda data, F, pts: doe.fit(data, F, "T", model=T_MODEL, reduce=0.05),
        lambda data, F, pts: doe.analyze(data, F, "T", model="2fi"),
        lambda data, F, pts: doe.predict(data, F, "T", at=pts, model=T_MODEL),
    ):
        base = _numbers(run(table3, FACTORS, at))
        assert _numbers(run(reordered, FACTORS, at_reordered)) == base
        # the factors' own order decides the term order; the numbers stay the same
        other = run(reordered, factors_reordered, at_reordered)
        assert other.fit.evaluate(at_reordered) == pytest.approx(
            run(table3, FACTORS, at).fit.evaluate(at), rel=1e-12
        )
    path = tmp_path / "reordered.csv"
    reordered.to_csv(path, index=False)
    assert _numbers(doe.fit(path, FACTORS, "T", model=T_MODEL)) == _numbers(
        doe.fit(table3, FACTORS, "T", model=T_MODEL)
    )


def test_points_by_name_missing_or_extra_is_an_error(table3) -> None:
    point = {"v": 20, "f": 0.1, "d": 0.5, "alpha": 0, "r": 0.8}
    with pytest.raises(InputError, match=r"the points lack 'r'; give every factor by name"):
        doe.predict(table3, FACTORS, "T", at={k: v for k, v in point.items() if k != "r"})
    with pytest.raises(InputError, match=r"name 'x', which the model does not have"):
        doe.predict(table3, FACTORS, "T", at={**point, "x": 1})
    with pytest.raises(InputError, match="give 1 to 100000 points"):
        doe.predict(table3, FACTORS, "T", at={k: [] for k in point})


# --- ordinary files (issue 11 item 3) -----------------------------------------------------------


def test_xlsx_and_european_csv_give_the_same_fit_as_the_plain_csv(table3, tmp_path: Path) -> None:
    plain = tmp_path / "t3.csv"
    table3.to_csv(plain, index=False)
    head = [f"{c} [{UNITS[c]}]" if c in UNITS else c for c in table3.columns]
    eu = tmp_path / "t3_eu.csv"
    body = [
        ";".join(str(v).replace(".", ",") for v in row) for row in table3.itertuples(index=False)
    ]
    eu.write_bytes(("\ufeff" + "\r\n".join([";".join(head), *body]) + "\r\n").encode("utf-8"))
    book = write_xlsx(tmp_path / "t3.xlsx", {"Runs": [head, *table3.itertuples(index=False)]})
    fits = [doe.fit(p, FACTORS, "T", model="2fi") for p in (plain, eu, book)]
    for other in fits[1:]:
        assert np.array_equal(other.fit.coef_coded, fits[0].fit.coef_coded)
        assert np.array_equal(other.fit.residuals, fits[0].fit.residuals)
        assert other.to_dict()["anova"] == fits[0].to_dict()["anova"]
    assert fits[1].source.read_as == "semicolon-separated CSV with decimal commas"
    assert fits[2].to_dict()["units"]["coef_natural"]["v:f"] == "min/((m/min)·(mm/rev))"
    assert fits[0].to_dict()["units"]["factors"]["v"] == ""  # the plain file has no units


def test_factors_inferred_from_the_data_and_stated(table3) -> None:
    inferred = doe.fit(table3, None, "T", model=T_MODEL)
    given = doe.fit(table3, FACTORS, "T", model=T_MODEL)
    assert inferred.fit.coded == given.fit.coded  # Table 3's min/max are Table 1's levels
    assert set(inferred.source.inferred) == set(FACTORS)
    text = inferred.summary()
    assert "factors inferred from the data" in text and "sigma_c (20 different values" in text
    # one factor's range from the data, the others given
    mixed = doe.fit(table3, {**FACTORS, "v": None}, "T", model=T_MODEL)
    assert mixed.fit.coded == given.fit.coded
    assert "taken from the data: v 10..38 (its minimum and maximum)" in mixed.summary()
    with pytest.raises(InputError, match=r"factor 'v' has the same value \(10\) in every run"):
        doe.fit(table3[table3["v"] == 10], {"v": None, "f": FACTORS["f"]}, "T", model="linear")


# --- fit options (issue 12 items 2 and 6) ------------------------------------------------------


def test_reduce_error_term_and_method_are_selectable(table3) -> None:
    auto = doe.fit(table3, FACTORS, "T", model="2fi", reduce=0.05)
    assert auto.reduction["error"] == "pure_error"  # Table 3 has 4 centre runs
    res = doe.fit(table3, FACTORS, "T", model="2fi", reduce=0.05, reduce_error="residual")
    one = doe.fit(table3, FACTORS, "T", model="2fi", reduce=0.05, reduce_method="one-step")
    assert res.reduction["error"] == "residual" and one.reduction["method"] == "one-step"
    # Eq. (6): the paper's one-step reduction against pure error keeps v, f, alpha, r, v:f
    assert one.fit.terms == ("Intercept", "v", "f", "alpha", "r", "v:f")
    assert (
        "reduced at alpha = 0.05 (one-step, each term's p against the pure error)" in one.summary()
    )
    unreplicated = table3.iloc[:16]
    with pytest.raises(InputError, match="--reduce-error pure_error needs replicated runs"):
        doe.fit(unreplicated, FACTORS, "T", model="linear", reduce=0.05, reduce_error="pure_error")
    with pytest.raises(InputError, match="--reduce-method 'forward' is not supported"):
        doe.fit(table3, FACTORS, "T", reduce=0.05, reduce_method="forward")


def test_lenth_active_flag_follows_the_chosen_margin(table3) -> None:
    # The 16 unreplicated runs of Table 3 with the saturated 2fi model: 15 effects, d = 5 df.
    unreplicated = table3.iloc[:16]
    me = doe.fit(unreplicated, FACTORS, "DIMI", model="2fi", lenth="me").to_dict()["lenth"]
    sme = doe.fit(unreplicated, FACTORS, "DIMI", model="2fi", lenth="sme").to_dict()["lenth"]
    assert me["simultaneous_margin"] > me["margin_of_error"] > 0
    for doc in (me, sme):
        margin = doc["margin_of_error"] if doc["criterion"] == "me" else doc["simultaneous_margin"]
        assert [e["active"] for e in doc["effects"]] == [
            abs(e["effect"]) > margin for e in doc["effects"]
        ]
    between = [
        e["term"]
        for e in me["effects"]
        if me["margin_of_error"] < abs(e["effect"]) <= me["simultaneous_margin"]
    ]
    assert between, "the test needs an effect between ME and SME"
    flags = {e["term"]: e["active"] for e in sme["effects"]}
    assert not any(flags[t] for t in between)
    with pytest.raises(InputError, match="--lenth 'smee' is not supported; choose me or sme"):
        doe.fit(table3, FACTORS, "T", lenth="smee")


def test_fit_json_has_both_p_columns_natural_se_t_curvature_and_diagnostics(table3) -> None:
    result = doe.fit(table3, FACTORS, "T", model=T_MODEL, units=UNITS)
    data = result.to_dict()
    term = {t["term"]: t for t in data["terms"]}["v:f"]
    assert {"t", "p_t", "p_pure_error", "p_residual", "natural_stderr", "unit_natural"} <= set(term)
    assert term["t"] ** 2 == pytest.approx(term["F_residual"], rel=1e-12)  # t² = F (1 df)
    assert term["unit_natural"] == "min/((m/min)·(mm/rev))"
    assert data["curvature"]["df"] == 1 and 0 < data["curvature"]["p"] < 1
    assert [r["source"] for r in data["anova_sequential"]] == ["FO(v, f, alpha, r)", "TWI(v, f)"]
    runs = data["diagnostics"]["runs"]
    assert len(runs) == 20
    # the hat matrix's trace is the number of coefficients (Montgomery 2017, Sec. 10.7)
    assert sum(r["leverage"] for r in runs) == pytest.approx(6.0, rel=1e-12)
    text = result.summary()
    for heading in ("p (vs residual)", "p (vs pure error)", "SE (natural)", "curvature"):
        assert heading in text
    assert "1.925e+27" not in text and "**" not in text.split("T = ")[-1]
    json.dumps(data, allow_nan=False)


def test_block_and_text_factor(tmp_path: Path) -> None:
    rng = np.random.default_rng(4)
    runs = []
    for block in ("day1", "day2"):
        for tool in ("A", "B"):
            for a in (-1.0, 0.0, 1.0):
                y = 10 + 2 * a + (1.5 if tool == "B" else 0) + (0.7 if block == "day2" else 0)
                runs.append((block, tool, 20 + 10 * a, y + rng.normal(0, 0.01)))
    path = tmp_path / "blocked.csv"
    path.write_text(
        "day,tool,a [m/min],y [µm]\n" + "".join(f"{b},{t},{a},{y}\n" for b, t, a, y in runs)
    )
    result = doe.fit(path, {"a": (10, 30), "tool": None}, "y", model="linear", block="day")
    coded = result.fit.coded
    assert coded["a"] == pytest.approx(2.0, abs=0.02) and coded["tool[B]"] == pytest.approx(
        1.5, abs=0.02
    )
    assert coded["day[day2]"] == pytest.approx(0.7, abs=0.02)
    summed = doe.fit(
        path, {"a": (10, 30), "tool": None}, "y", model="linear", block="day", coding="sum"
    )
    assert summed.fit.coding == "sum"
    assert summed.fit.evaluate({"a": [25.0], "tool": ["B"]}) == pytest.approx(
        result.fit.evaluate({"a": [25.0], "tool": ["B"]}), rel=1e-12
    )
    text = result.summary()
    assert "block 'day': additive (2 levels, treatment coding)" in text and "a 10..30 m/min" in text


# --- predict: CI and PI against statsmodels ------------------------------------------------------


@pytest.mark.slow  # importing statsmodels takes most of a second
def test_prediction_intervals_match_statsmodels_ols(table3) -> None:
    import statsmodels.api as sm

    result = doe.predict(
        table3,
        FACTORS,
        "T",
        model=T_MODEL,
        at=[
            {"v": 20, "f": 0.1, "d": 0.5, "alpha": 0, "r": 0.8},
            {"v": 36, "f": 0.05, "d": 0.3, "alpha": -5, "r": 1.1},
        ],
        level=0.9,
    )
    X = np.column_stack(
        [
            np.ones(20),
            table3["v"],
            table3["f"],
            table3["alpha"],
            table3["r"],
            table3["v"] * table3["f"],
        ]
    )
    ols = sm.OLS(table3["T"].to_numpy(), X).fit()
    x0 = np.array([[1, 20, 0.1, 0, 0.8, 2.0], [1, 36, 0.05, -5, 1.1, 1.8]])
    frame = ols.get_prediction(x0).summary_frame(alpha=0.1)
    rows = result.rows()
    for i, row in enumerate(rows):
        assert row["mean"] == pytest.approx(frame["mean"][i], rel=DOE_PREDICT_RTOL)
        assert row["confidence_interval"] == pytest.approx(
            [frame["mean_ci_lower"][i], frame["mean_ci_upper"][i]], rel=DOE_PREDICT_RTOL
        )
        assert row["prediction_interval"] == pytest.approx(
            [frame["obs_ci_lower"][i], frame["obs_ci_upper"][i]], rel=DOE_PREDICT_RTOL
        )
    assert "90% CI low" in result.summary()


def test_prediction_of_a_saturated_model_says_why_not(table3) -> None:
    with pytest.raises(DegenerateError, match="saturated"):
        doe.predict(
            table3.iloc[:16],
            FACTORS,
            "DIMI",
            model="2fi",
            at={k: [0.5 * sum(v)] for k, v in FACTORS.items()},
        )


# --- analyze: a known stationary point ----------------------------------------------------------


def test_analyze_recovers_a_known_maximum_with_the_contract_keys(tmp_path: Path) -> None:
    from honed.doe.designs import design_central_composite

    d = design_central_composite({"v": (10, 30), "f": (0.1, 0.3)}, center=3)
    x = d.coded
    # ŷ = 50 - 3 (x1 - 0.4)² - 2 (x2 + 0.2)² (coded): stationary point (0.4, -0.2), a maximum
    y = 50 - 3 * (x[:, 0] - 0.4) ** 2 - 2 * (x[:, 1] + 0.2) ** 2
    data = {"v": d.natural[:, 0], "f": d.natural[:, 1], "T": y + 1e-3 * np.sin(np.arange(y.size))}
    result = doe.analyze(data, {"v": (10, 30), "f": (0.1, 0.3)}, "T", units={"v": "m/min"})
    out = result.to_dict()
    assert {"stationary_point", "eigenvalues", "eigenvectors", "nature", "steepest_ascent"} <= set(
        out
    )
    assert out["nature"] == "maximum"
    sp = out["stationary_point"]
    assert sp["coded"]["v"] == pytest.approx(0.4, abs=1e-3) and sp["coded"]["f"] == pytest.approx(
        -0.2, abs=1e-3
    )
    assert sp["natural"]["v"] == pytest.approx(24.0, abs=1e-2)  # 20 + 0.4·10
    exact = doe.analyze({**data, "T": y}, {"v": (10, 30), "f": (0.1, 0.3)}, "T")
    assert exact.analysis.stationary_point["natural"]["f"] == pytest.approx(
        0.18, abs=DOE_STATIONARY_EXACT
    )
    assert sorted(exact.analysis.eigenvalues) == pytest.approx(
        [-3.0, -2.0], abs=DOE_STATIONARY_EXACT
    )
    assert out["units"]["stationary_point"]["natural"]["v"] == "m/min"
    assert out["steepest_ascent"][0]["distance"] == 0.0
    text = result.summary()
    assert "Canonical analysis of T: maximum" in text and "path of steepest ascent" in text


@pytest.mark.slow
def test_analysis_report_draws_the_surface_with_units() -> None:
    from honed.doe.designs import design_central_composite

    d = design_central_composite({"v": (10, 30), "f": (0.1, 0.3)}, center=3)
    y = 50 - 3 * (d.coded[:, 0] - 0.4) ** 2 - 2 * (d.coded[:, 1] + 0.2) ** 2
    data = {"v": d.natural[:, 0], "f": d.natural[:, 1], "T": y + 1e-3 * np.sin(np.arange(y.size))}
    result = doe.analyze(data, {"v": (10, 30), "f": (0.1, 0.3)}, "T", units={"v": "m/min"})
    html = result.report_sections()
    assert "v [m/min]" in "".join(getattr(b, "svg", "") for b in html[0].blocks)


# --- optimize: units and intervals in shop terms --------------------------------------------------


@pytest.mark.slow  # the paper's discrete search enumerates 2.6 million settings
def test_optimum_in_shop_terms_on_the_paper_spec() -> None:
    result = doe.optimize(paper_spec_path("IV"))
    data = result.to_dict()
    assert data["units"]["factors"] == {
        "v": "m/min",
        "f": "mm/rev",
        "d": "mm",
        "alpha": "deg",
        "r": "mm",
    }
    assert data["units"]["responses"]["DIMI"] == "µm"
    text = result.summary()
    assert "v            26   m/min" in text
    assert "no interval for T, MRR, DIMI, Ra, sigma_c, sigma_l: given as equations" in text


@pytest.mark.slow
def test_optimum_report_axes_carry_units() -> None:
    section = doe.optimize(paper_spec_path("IV")).report_sections()[0]
    svg = "".join(getattr(b, "svg", "") for b in section.blocks)
    assert "v [m/min]" in svg and "alpha [deg]" in svg  # figure axes carry the units


def test_optimum_of_fitted_responses_has_ci_and_pi(table3, tmp_path: Path) -> None:
    head = [f"{c} [{UNITS[c]}]" if c in UNITS else c for c in table3.columns]
    path = tmp_path / "runs.csv"
    table3.set_axis(head, axis=1)[head[::-1]].to_csv(path, index=False)  # reordered columns too
    spec = tmp_path / "spec.toml"
    spec.write_text(
        "".join(f"[factors.{n}]\nlow = {lo}\nhigh = {hi}\n" for n, (lo, hi) in FACTORS.items())
        + '[responses.T]\ndata = "runs.csv"\nmodel = ["v", "f", "alpha", "r", "v:f"]\n'
        'goal = "maximize"\nlow = 5.0\nhigh = 20.0\n'
    )
    result = doe.optimize(spec)
    iv = result.intervals["T"]
    assert iv["pi"][0] < iv["ci"][0] < iv["mean"] < iv["ci"][1] < iv["pi"][1]
    same = doe.predict(
        table3, FACTORS, "T", model=T_MODEL, at={k: [v] for k, v in result.optimum.factors.items()}
    )
    assert same.rows()[0]["prediction_interval"] == pytest.approx(iv["pi"], rel=1e-12)
    assert result.to_dict()["units"]["intervals"] == {"T": "min"}
    assert "95% PI" in result.summary() and "min" in result.summary()


# --- reports ------------------------------------------------------------------------------------


@pytest.mark.slow
def test_fit_report_has_diagnostics_and_box_cox(table3) -> None:
    result = doe.fit(table3, FACTORS, "T", model=T_MODEL, units=UNITS)
    blocks = result.report_sections()[0].blocks
    figures = [b for b in blocks if getattr(b, "kind", "") == "figure"]
    captions = " ".join(f.caption for f in figures)
    assert "Residual diagnostics" in captions and "Box-Cox profile" in captions
    text = " ".join(getattr(b, "text", "") for b in blocks)
    assert "Box-Cox for T: λ = " in text
    assert "fitted T [min]" in "".join(f.svg for f in figures)
    predicted = doe.predict(
        table3, FACTORS, "T", model=T_MODEL, at={k: [sum(v) / 2] for k, v in FACTORS.items()}
    )
    assert any(getattr(b, "kind", "") == "figure" for b in predicted.report_sections()[0].blocks)


def test_numeric_block_levels_in_points_and_settings() -> None:
    data = {
        "a": [-1.0, 1.0, -1.0, 1.0, 0.0, 0.0, -1.0, 1.0, -1.0, 1.0, 0.0, 0.0],
        "b": [-1.0, -1.0, 1.0, 1.0, 0.0, 0.0, -1.0, -1.0, 1.0, 1.0, 0.0, 0.0],
        "day": [1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2],
    }
    data["y"] = [
        3 + a - 2 * b + (0.5 if d == 2 else 0) + 0.01 * i
        for i, (a, b, d) in enumerate(zip(data["a"], data["b"], data["day"], strict=True))
    ]
    bounds = {"a": (-1, 1), "b": (-1, 1)}
    # the CLI parses --at day=2 as the number 2.0; the block's level is "2"
    second = doe.predict(
        data, bounds, "y", model="linear", block="day", at={"a": [0.0], "b": [0.0], "day": [2.0]}
    )
    first = doe.predict(
        data, bounds, "y", model="linear", block="day", at={"a": [0.0], "b": [0.0], "day": ["1"]}
    )
    assert second.rows()[0]["mean"] - first.rows()[0]["mean"] == pytest.approx(0.5 + 0.06, abs=0.01)
    analysis = doe.analyze(data, bounds, "y", model="linear", block="day", at={"day": 2.0})
    assert analysis.analysis.at == {"day": "2"}
