"""Subhas et al. (2000), J. Manuf. Sci. Eng. 122: Tables 2, 4, 5, 6, Eqs. (4)-(8), Sec. 2.6.

Each test states the printed value, where it is printed and why the tolerance is what it is;
errata are explained in docs/reproduction.md (section 2).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from honed.doe import paper
from honed.doe.designs import code_factors, design_fractional_factorial
from honed.doe.desirability import DesirabilityGoal
from honed.doe.expressions import parse_expression
from honed.doe.optimize import evaluate_desirability, optimize_desirability
from honed.doe.rsm import correlate_responses, fit_response_surface, reduce_response_surface
from honed.io.doe import read_paper_table3
from tests import tolerances as tol

NAMES = paper.NAMES


@pytest.fixture(scope="module")
def table3():
    return read_paper_table3()


@pytest.fixture(scope="module")
def reduced(table3):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return {
            r: fit_response_surface(table3, paper.FACTORS, r, model=list(t))
            for r, t in paper.PAPER_TERMS.items()
        }


def _printed(response: str) -> dict[str, float]:
    poly = parse_expression(paper.PAPER_EQUATIONS[response], NAMES).polynomial
    assert poly is not None
    return poly.coefficients_by_name()


# --- Table 2 and Table 4 ---------------------------------------------------------------------


def test_table2_is_the_half_fraction_with_generator_e_abcd(table3) -> None:
    # Table 2: 16 treatment combinations, I = +ABCDE; Table 3 lists them with 4 centre points.
    design = design_fractional_factorial(paper.FACTORS, generators=["E=ABCD"], center=4)
    ours = {tuple(int(v) for v in row) for row in design.coded[design.n_runs - 20 : 16]}
    printed = {signs for signs, _ in paper.PAPER_TABLE2}
    assert ours == printed and len(ours) == 16
    assert design.defining_relation == ("+ABCDE",)
    assert design.resolution == 5
    # Every main effect and 2FI is aliased only with 3- and 4-factor interactions (Res V).
    assert all(len(a.lstrip("-")) >= 3 for alias in design.aliases.values() for a in alias)
    # Table 4 coding of Table 3's natural levels gives exactly these signs and the centre 0.
    coded = code_factors(table3[list(NAMES)].to_numpy(), *zip(*paper.FACTORS.values(), strict=True))
    assert {tuple(int(v) for v in row) for row in np.round(coded[:16])} == printed
    np.testing.assert_allclose(coded[:16], np.round(coded[:16]), atol=1e-12)
    np.testing.assert_allclose(coded[16:], 0.0, atol=1e-12)


def test_table2_in_the_papers_order() -> None:
    # Table 2 row by row: order="treatment" (number of high factors, then colexicographic).
    design = design_fractional_factorial(paper.FACTORS, generators=["E=ABCD"], order="treatment")
    rows = [tuple(int(v) for v in row) for row in design.coded]
    assert rows == [signs for signs, _ in paper.PAPER_TABLE2]


def test_table2_treatment_labels_except_the_misprinted_last_row() -> None:
    # Table 2's last column names the factors at their high level; trial 16 (all +) is printed
    # "vfar" although d is also high (erratum: it must be vfdar, the only all-high run).
    letters = {"v": "v", "f": "f", "d": "d", "alpha": "a", "r": "r"}
    design = design_fractional_factorial(paper.FACTORS, generators=["E=ABCD"])
    ours = {}
    for row, label in zip(design.coded, design.treatment, strict=True):
        highs = "".join(sorted(letters[n] for n in label.split("·")))
        ours[tuple(int(v) for v in row)] = highs
    for signs, printed in paper.PAPER_TABLE2:
        expected = "".join(sorted(printed.replace("α", "a")))
        if printed == "vfar":
            assert ours[signs] == "".join(sorted("vfdar"))
            continue
        assert ours[signs] == expected


# --- Eqs. (4)-(8) ----------------------------------------------------------------------------


def test_term_selection_matches_the_paper_for_sigma_and_tool_life(table3) -> None:
    # Sec. 2.4: terms kept when F (mean square / pure-error variance) exceeds F(1,3) at 95 %.
    # For sigma_c, sigma_l and T this gives exactly the coded terms of Eqs. (4)-(6).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for response in ("sigma_c", "sigma_l", "T"):
            full = fit_response_surface(table3, paper.FACTORS, response, model="2fi")
            kept = reduce_response_surface(full, alpha=0.05, method="one-step")
            assert kept.terms[1:] == paper.PAPER_TERMS[response]


@pytest.mark.parametrize("response", ["sigma_l", "T", "DIMI", "Ra"])
def test_equations_5_to_8_natural_coefficients(reduced, response) -> None:
    # Eqs. (5)-(8) as printed vs the least-squares refit of Table 3 with the same terms.
    errata = {("DIMI", "v"), ("DIMI", "Intercept"), ("Ra", "alpha")}
    fit = reduced[response]
    for term, value in _printed(response).items():
        if (response, term) in errata:
            continue
        assert fit.natural[term] == pytest.approx(
            value, rel=tol.DOE_EQ_COEF_RTOL, abs=tol.DOE_EQ_COEF_ATOL
        ), term
    assert set(fit.natural) == set(_printed(response))


def test_eq7_dimi_coefficient_of_v_is_misprinted(reduced) -> None:
    # Eq. (7) prints 0.216 v; the refit gives 0.0228 (stderr 0.32), ten times smaller, and
    # Table 6's DIMI column needs ~0.0216 (see test_table6_responses).  Intercept: 8.9766
    # printed vs 9.177 refit (2.2 %, 0.02 standard errors).
    fit = reduced["DIMI"]
    assert fit.natural["v"] == pytest.approx(0.0216, rel=0.06)
    assert abs(fit.natural["v"] - 0.216) > 0.19
    assert fit.natural["Intercept"] == pytest.approx(8.9766, rel=tol.DOE_DIMI_INTERCEPT_RTOL)


def test_eq8_ra_coefficient_of_alpha_is_not_reproducible(reduced) -> None:
    # Eq. (8) prints -0.0031 alpha; the refit gives +0.0308 (the coded alpha effect is
    # +0.039 and f·alpha's expansion adds +0.146/6).  Every other coefficient agrees.
    fit = reduced["Ra"]
    assert fit.natural["alpha"] == pytest.approx(0.0308333, rel=1e-4)
    assert fit.natural["alpha"] * -0.0031 < 0


def test_eq4_sigma_c_differs_within_its_standard_errors(reduced, table3) -> None:
    # Eq. (4): the printed coefficients are 0.07-0.35 standard errors from the refit, and the
    # printed equation's residual SS exceeds the least-squares minimum by 1377 MPa² - so Eq.
    # (4) is not the least-squares fit of Table 3 (erratum).  Table 5 was computed from it.
    fit = reduced["sigma_c"]
    for term, value in _printed("sigma_c").items():
        diff = abs(fit.natural[term] - value)
        assert diff < tol.DOE_SIGMA_C_STDERR_TOL * fit.natural_stderr[term], term
    x = table3[list(NAMES)].to_numpy()
    sse_printed = np.sum(
        (table3["sigma_c"] - parse_expression(paper.PAPER_EQUATIONS["sigma_c"], NAMES)(x)) ** 2
    )
    assert sse_printed - fit.anova["residual"]["ss"] > 1000.0


def test_sigma_equations_have_no_coded_r_term(reduced) -> None:
    # Eqs. (4)-(5) print an r coefficient, but in coded units it comes only from d·r's
    # expansion: the refit without a coded r term reproduces Eq. (5)'s r = 5.8073 to 1e-5.
    assert "r" not in reduced["sigma_l"].terms
    assert reduced["sigma_l"].natural["r"] == pytest.approx(5.8073, abs=5e-5)


# --- Table 5 ---------------------------------------------------------------------------------


@pytest.mark.parametrize("response", list(paper.PAPER_TABLE5))
def test_table5_pure_error(reduced, response) -> None:
    # Table 5 (b): pure-error SS, df, MS from the four centre runs; printed precision.
    ss, df, ms = paper.PAPER_TABLE5[response]["pure_error"]
    pe = reduced[response].anova["pure_error"]
    digits = {"sigma_c": 0.05, "sigma_l": 5e-4, "T": 5e-3, "DIMI": 0.5, "Ra": 5e-5}[response]
    assert pe["ss"] == pytest.approx(ss, abs=digits + 1e-12)
    assert pe["df"] == df
    ms_digits = {"sigma_c": 5e-3, "sigma_l": 5e-3, "T": 5e-4, "DIMI": 5e-3, "Ra": 5e-5}[response]
    assert pe["ms"] == pytest.approx(ms, abs=ms_digits + 1e-12)


@pytest.mark.parametrize("response", ["sigma_c", "sigma_l", "T", "DIMI"])
def test_table5_lack_of_fit_from_the_printed_equations(table3, reduced, response) -> None:
    # Table 5 (a): lack-of-fit SS = residual SS of the printed equation (Eq. 7 with 0.0216 v)
    # minus pure error, on 20 - (printed coefficients) - 3 df, F = MS_LOF / MS_PE.
    ss, df, ms, F, crit = paper.PAPER_TABLE5[response]["lack_of_fit"]
    x = table3[list(NAMES)].to_numpy()
    expr = parse_expression(paper.CORRECTED_EQUATIONS[response], NAMES)
    sse = float(np.sum((table3[response].to_numpy() - expr(x)) ** 2))
    pe = reduced[response].anova["pure_error"]
    lof = sse - pe["ss"]
    df_lof = 20 - paper.PAPER_N_COEFFICIENTS[response] - 3
    assert df_lof == df
    assert lof == pytest.approx(ss, rel=tol.DOE_LOF_PRINTED_RTOL)
    assert lof / df_lof == pytest.approx(ms, rel=tol.DOE_LOF_PRINTED_RTOL)
    assert lof / df_lof / pe["ms"] == pytest.approx(F, abs=tol.DOE_LOF_F_ATOL)
    from scipy import stats

    assert stats.f.ppf(0.95, df_lof, 3) == pytest.approx(crit, abs=tol.DOE_FCRIT_ATOL)


def test_table5_refit_lack_of_fit_is_not_significant(reduced) -> None:
    # Sec. 2.5: "lack of fit is not significant at 95 percent" - true of our refits too.
    for fit in reduced.values():
        lof = fit.anova["lack_of_fit"]
        assert lof["F"] < lof["F_crit"]
        assert fit.df_pure_error == 3


def test_table5_ra_lack_of_fit_is_below_the_least_squares_minimum(reduced) -> None:
    # Table 5 prints SS_LOF = 1.3325 for Ra, but no equation with Eq. (8)'s terms can do
    # better than least squares, whose SS_LOF is 1.48758 (erratum; the printed Eq. 8 gives 2.15).
    assert reduced["Ra"].anova["lack_of_fit"]["ss"] == pytest.approx(1.48758, rel=1e-5)
    assert reduced["Ra"].anova["lack_of_fit"]["ss"] > 1.3325


def test_dimi_with_printed_0216_v_breaks_table5(table3) -> None:
    # With 0.216 v as printed, SS_LOF would be 910, about twice Table 5's 474.75, while 0.0216 v
    # gives 475.4: the misprint is in Eq. (7), not in Table 5.
    x = table3[list(NAMES)].to_numpy()
    expr = parse_expression(paper.PAPER_EQUATIONS["DIMI"], NAMES)
    sse = float(np.sum((table3["DIMI"].to_numpy() - expr(x)) ** 2))
    assert sse - 35.0 > 1.9 * 474.75


# --- Sec. 2.6 --------------------------------------------------------------------------------


def test_correlations_sec_2_6(table3) -> None:
    # Sec. 2.6: r(sigma_c, DIMI) = 0.9602, r(sigma_l, DIMI) = 0.9658 (4 decimals).
    corr = correlate_responses(table3, ["sigma_c", "sigma_l", "DIMI"])
    assert corr.r("sigma_c", "DIMI") == pytest.approx(0.9602, abs=tol.DOE_CORR_ATOL)
    assert corr.r("sigma_l", "DIMI") == pytest.approx(0.9658, abs=tol.DOE_CORR_ATOL)


# --- Table 6 ---------------------------------------------------------------------------------


@pytest.mark.parametrize("group", list(paper.PAPER_TABLE6))
def test_table6_responses(group) -> None:
    # Table 6 at the paper's optimal points, from Eqs. (1), (4)-(8) with 0.0216 v.
    row = paper.PAPER_TABLE6[group]
    point = {n: float(row[n]) for n in NAMES}
    at = evaluate_desirability(point, paper.paper_responses(), paper.paper_goals(group), NAMES)
    assert at.responses["T"] == pytest.approx(row["T"], abs=tol.DOE_T6_T_ATOL)
    assert at.responses["MRR"] == pytest.approx(row["MRR"], rel=1e-12)
    assert at.desirability["T"] == pytest.approx(row["d1"], abs=tol.DOE_T6_D_ATOL)
    assert at.desirability["MRR"] == pytest.approx(row["d2"], abs=tol.DOE_T6_D_ATOL)
    assert at.responses["DIMI"] == pytest.approx(row["DIMI"], abs=tol.DOE_T6_DIMI_ATOL)
    assert at.responses["sigma_c"] == pytest.approx(row["sigma_c"], abs=tol.DOE_T6_SIGMA_C_ATOL)
    assert at.responses["sigma_l"] == pytest.approx(row["sigma_l"], abs=tol.DOE_T6_SIGMA_L_ATOL)
    # Ra (and d4) do not follow from Eq. (8): Eq. (8) gives 0.08-0.11 µm less (erratum).
    assert 0.07 < row["Ra"] - at.responses["Ra"] < 0.12
    if group == "IV":
        assert at.responses["DIMI"] == pytest.approx(row["DIMI"], abs=0.01)


@pytest.mark.parametrize("group", list(paper.PAPER_TABLE6))
def test_table6_d3_implies_bands_10_20_30_50(group) -> None:
    # d3 of Table 6 from the printed DIMI values: consistent with the bands 10-20, 20-30,
    # 30-50 µm (DIMI_c at the middle), not with Sec. 2.8's 11-20, 21-30, 31-50 µm.
    row = paper.PAPER_TABLE6[group]
    for bands, consistent in (("table6", True), ("printed", False)):
        goal = paper.paper_goals(group, bands=bands)["DIMI"]
        d3 = float(goal.evaluate([row["DIMI"]])[0])
        assert (abs(d3 - row["d3"]) < 3e-3) is consistent


@pytest.mark.parametrize("group", list(paper.PAPER_TABLE6))
def test_table6_composite_is_the_geometric_mean_of_the_printed_ds(group) -> None:
    # Eq. (13) applied to Table 6's own d1..d4 gives its D (3 decimals).
    row = paper.PAPER_TABLE6[group]
    D = (row["d1"] * row["d2"] * row["d3"] * row["d4"]) ** 0.25
    assert D == pytest.approx(row["D"], abs=1e-3)


@pytest.mark.parametrize("group", list(paper.PAPER_TABLE6))
def test_continuous_optimum_beats_the_papers_point(group) -> None:
    # Under the same equations, the continuous optimum's D exceeds the D at the paper's Table 6
    # point and at our discrete lattice optimum (steps assumed: paper.PAPER_STEPS).
    responses = paper.paper_responses()
    goals = paper.paper_goals(group)
    row = paper.PAPER_TABLE6[group]
    at = evaluate_desirability({n: float(row[n]) for n in NAMES}, responses, goals, NAMES)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lattice = optimize_desirability(paper.FACTORS, responses, goals, steps=paper.PAPER_STEPS)
        continuous = optimize_desirability(paper.FACTORS, responses, goals)
    assert lattice.method == "enumeration"
    assert continuous.overall >= lattice.overall - 1e-9
    assert lattice.overall >= at.overall - 1e-12
    assert continuous.overall > at.overall + 2e-3
    # The optimum keeps the largest rake angle and nose radius, as in Table 6.
    assert continuous.factors["alpha"] == pytest.approx(6.0)
    assert continuous.factors["r"] == pytest.approx(1.2)


def test_mrr_limits_eqs_14_15() -> None:
    # Eqs. (14)-(15): MRR_min = 100 mm³/min; MRR_max = 7500·0.7/(1.25·1.03·1.2·1.2) = 2831.7;
    # Table 6's d2 = 0.037 at MRR = 200 follows from these limits.
    goal: DesirabilityGoal = paper.paper_goals("II")["MRR"]
    assert goal.low == pytest.approx(100.0)
    assert goal.high == pytest.approx(2831.7, abs=0.05)
    assert float(goal.evaluate([200.0])[0]) == pytest.approx(0.037, abs=5e-4)
