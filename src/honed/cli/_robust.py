"""``honed doe optimize SPEC.toml --robustness N``: the optimum under setting noise and model error.

Glue between a loaded optimization spec (:class:`honed.io.doe.OptimizationSpec`), the optimizer's
result (:class:`honed.doe.optimize.DesirabilityOptimum`) and
:func:`honed.doe.robustness.evaluate_robustness`: the optimum and its alternatives are each
re-evaluated with the same random numbers (a fair comparison) and ranked by their mean
composite desirability.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from honed.errors import InputError
from honed.parallel import open_scheduler

__all__ = ["RobustnessReport", "parse_setting_sd", "robustness_for_spec"]

#: Points re-evaluated at most: the optimum and this many alternatives minus one.
MAX_POINTS = 6


def parse_setting_sd(specs: Sequence[str], factors: Sequence[str]) -> dict[str, float]:
    """``["v=0.5", "f=0.005,r=0.02"]`` -> ``{"v": 0.5, "f": 0.005, "r": 0.02}``.

    Raises
    ------
    InputError
        A part without ``=``, an unknown factor, a value that is not a number >= 0.
    """
    out: dict[str, float] = {}
    for spec in specs:
        for part in (p.strip() for p in spec.split(",")):
            if not part:
                continue
            name, sep, value = part.partition("=")
            name = name.strip()
            if not sep:
                raise InputError(
                    f"--setting-sd {part!r} must be NAME=SD such as v=0.5 (the standard "
                    f"deviation of the factor setting, in its natural units)"
                )
            if name not in factors:
                raise InputError(
                    f"--setting-sd names unknown factor {name!r}; the factors are "
                    f"{', '.join(factors)}"
                )
            try:
                number = float(value)
            except ValueError:
                number = -1.0
            if not number >= 0.0 or number == float("inf"):
                raise InputError(
                    f"--setting-sd {name}={value.strip()!r}: the standard deviation must be a "
                    f"finite number >= 0"
                )
            out[name] = number
    return out


@dataclass
class RobustnessReport:
    """JSON object and text of a robustness evaluation of an optimum and its alternatives."""

    json: dict[str, Any]
    text: str


def robustness_for_spec(
    spec: Any,
    optimum: Any,
    *,
    trials: int,
    setting_sd: dict[str, float],
    coefficient_uncertainty: bool = True,
    seed: int = 0,
    scheduler: str | None = None,
    progress: Callable[[int], None] | None = None,
) -> RobustnessReport:
    """Evaluate the optimum and its alternatives under setting noise and coefficient error.

    Fitted responses (``spec.fits``) draw their coded coefficients from the fit's covariance;
    equation responses keep theirs.  Only responses with a goal enter D.
    """
    from honed.doe.robustness import evaluate_robustness, response_from_equation, response_from_fit

    names = list(spec.factors)
    responses = []
    for name, goal in spec.goals.items():
        if name in spec.fits:
            responses.append(response_from_fit(spec.fits[name], goal, name=name))
        else:
            function = spec.responses[name]
            responses.append(
                response_from_equation(
                    getattr(function, "__self__", function), goal, name=name, factor_names=names
                )
            )
    if not responses:
        raise InputError("the spec has no response with a goal; robustness needs at least one")
    points = [optimum.factors] + [a.factors for a in optimum.alternatives][: MAX_POINTS - 1]
    with open_scheduler(scheduler) as executor:  # one cluster for every point
        results = [
            evaluate_robustness(
                responses,
                point,
                setting_sd=setting_sd,
                coefficient_uncertainty=coefficient_uncertainty,
                trials=trials,
                seed=seed,
                scheduler=executor,
                progress=progress,
            )
            for point in points
        ]
    best = max(range(len(results)), key=lambda i: results[i].mean_overall)
    rows = []
    lines = [
        f"robustness: {trials} trials (seed {seed}), setting sd "
        + (", ".join(f"{k} = {v:g}" for k, v in setting_sd.items()) or "none")
        + f", coefficient uncertainty {'on' if results[0].coefficient_uncertainty else 'off'}",
        f"{'point':>6} {'D nominal':>10} {'D mean':>8} {'D sd':>7} {'D 5%':>7} {'P(D>0)':>7}"
        f" {'P(held)':>8}  factors",
    ]
    for i, (point, res) in enumerate(zip(points, results, strict=True)):
        label = "opt" if i == 0 else f"alt {i}"
        mark = " *" if i == best else ""
        lines.append(
            f"{label:>6} {res.nominal_overall:>10.4f} {res.mean_overall:>8.4f} "
            f"{res.sd_overall:>7.4f} {res.quantiles_overall['0.05']:>7.4f} "
            f"{res.probability_feasible:>7.3f} {res.probability_held:>8.3f}  "
            + ", ".join(f"{k}={v:.5g}" for k, v in point.items())
            + mark
        )
        row = res.to_dict()
        row.pop("units", None)
        rows.append(row)
    lines.append("* most robust: highest mean D under the noise")
    return RobustnessReport(
        json={
            "trials": trials,
            "seed": seed,
            "setting_sd": setting_sd,
            "points": rows,
            "most_robust": best,
            "units": {
                "factors": "natural units of the spec",
                "setting_sd": "natural units of the spec",
                "desirability": "1",
                "probability": "1",
            },
        },
        text="\n".join(lines),
    )
