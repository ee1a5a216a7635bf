"""Statistical process control: Shewhart charts, run rules and capability (numpy/scipy only).

- :func:`compute_chart_constants`, :func:`d2`, :func:`d3`, :func:`c4` -- the factors of
  Montgomery's Appendix VI, computed (d2 and d3 by numerical integration).
- :func:`chart_xbar_r`, :func:`chart_xbar_s`, :func:`chart_individuals` -- control limits
  from the data or from a standard, with Western Electric / Nelson rule violations.
- :func:`estimate_capability` -- Cp, Cpk, Pp, Ppk with confidence intervals.
- :func:`analyze_spc` -- chart + rules + capability + histogram in one result whose
  ``to_dict()`` is the ``spc`` JSON of DESIGN.md.
- :func:`check_new_values` -- one new observation of several quantities against the prediction
  intervals of the observations before it (Student t, Bonferroni).

See docs/spc.md for the formulas and their sources.
"""

from __future__ import annotations

from honed.spc.analysis import CHARTS, SPCAnalysis, analyze_spc
from honed.spc.capability import (
    Capability,
    confidence_interval_cp,
    confidence_interval_cpk,
    estimate_capability,
    parse_tolerance,
)
from honed.spc.charts import (
    ChartLimits,
    ControlChart,
    chart_individuals,
    chart_xbar_r,
    chart_xbar_s,
    group_subgroups,
    subgroup_sizes,
)
from honed.spc.constants import ChartConstants, c4, compute_chart_constants, d2, d3
from honed.spc.prediction import NewValue, NewValueCheck, check_new_values
from honed.spc.rules import RULE_SETS, Violation, detect_rule_violations, flag_beyond_limits

__all__ = [
    "CHARTS",
    "NewValue",
    "NewValueCheck",
    "RULE_SETS",
    "Capability",
    "ChartConstants",
    "ChartLimits",
    "ControlChart",
    "SPCAnalysis",
    "Violation",
    "analyze_spc",
    "c4",
    "chart_individuals",
    "chart_xbar_r",
    "chart_xbar_s",
    "check_new_values",
    "compute_chart_constants",
    "confidence_interval_cp",
    "confidence_interval_cpk",
    "d2",
    "d3",
    "detect_rule_violations",
    "estimate_capability",
    "flag_beyond_limits",
    "group_subgroups",
    "parse_tolerance",
    "subgroup_sizes",
]
