"""honed.report.doe: sections render the fit, the optimum and the reproduction."""

from __future__ import annotations

import warnings

from honed.doe import paper
from honed.doe.designs import design_fractional_factorial
from honed.doe.optimize import optimize_desirability, profile_desirability, slice_desirability
from honed.doe.rsm import fit_response_surface
from honed.io.doe import read_paper_table3
from honed.report import Figure, Table, render_report
from honed.report.doe import design_section, fit_section, optimum_section


def test_sections_render() -> None:
    t3 = read_paper_table3()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        full = fit_response_surface(t3, paper.FACTORS, "DIMI", model="2fi")
    with_effects = fit_section(full, lenth=full.lenth())
    without = fit_section(full, effects=False)
    assert sum(isinstance(b, Figure) for b in with_effects.blocks) == 1
    assert not any(isinstance(b, Figure) for b in without.blocks)
    tables = [b for b in with_effects.blocks if isinstance(b, Table)]
    assert any("curvature (1 df)" in row[0] for t in tables for row in t.rows)
    responses = paper.paper_responses()
    goals = paper.paper_goals("IV")
    opt = optimize_desirability(paper.FACTORS, responses, goals)
    prof = profile_desirability(opt.factors, paper.FACTORS, responses, goals, count=21)
    sl = slice_desirability(opt.factors, paper.FACTORS, responses, goals, ("v", "f"), count=15)
    section = optimum_section(opt, profile=prof, slices=[sl], sources={"T": "Eq. (6)"})
    assert sum(isinstance(b, Figure) for b in section.blocks) == 2
    design = design_fractional_factorial(paper.FACTORS, generators=["E=ABCD"], center=4)
    html = render_report("doe", [design_section(design), with_effects, section])
    assert html.count("<svg") == 3 and "I = +ABCDE" in html
