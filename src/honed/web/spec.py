"""The DOE page's settings written as an optimization spec (TOML, DESIGN.md format).

The browser edits factors, goals, limits, targets, shapes and weights in place; to optimize
or to download them, the server writes them as the spec file the command line reads
(``honed doe optimize SPEC.toml``) into the workspace and hands that file to
:func:`honed.workflows.doe.optimize`, so every check of a spec stays in one place
(:func:`honed.io.doe.load_optimization_spec`).  This module only serializes: numbers must be
finite, names and text are quoted as TOML strings, data files are names in the workspace.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

from honed.errors import InputError

__all__ = ["spec_toml"]

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")
_GOAL_KEYS = ("low", "high", "target", "shape", "shape_high", "weight")


def _string(text: str) -> str:
    # A JSON string with non-ASCII kept is a TOML basic string once DEL is escaped too.
    return json.dumps(str(text), ensure_ascii=False).replace("\x7f", "\\u007f")


def _key(name: str) -> str:
    return name if _BARE.match(name) else _string(name)


def _number(value: Any, where: str) -> str:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(f"{where} must be a finite number; got {value!r}")
    return repr(float(value))


#: The goal keys each goal writes (a box has no shape, a piecewise goal takes its range from
#: its points).
_KEYS_OF = {
    "target": _GOAL_KEYS,
    "box": ("low", "high", "weight"),
    "piecewise": ("weight",),
}


def _option(key: str, value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return _number(value, f"option {key}")
    if isinstance(value, str):
        return _string(value)
    raise InputError(f"option {key} must be a number, true/false or text; got {value!r}")


def _region_lines(region: Mapping[str, Any]) -> list[str]:
    lines = ["[region]"]
    if region.get("sphere") is not None:
        lines.append(f"sphere = {_number(region['sphere'], 'region sphere')}")
    constraints = [str(c).strip() for c in region.get("constraints") or () if str(c).strip()]
    if constraints:
        lines.append("constraints = [" + ", ".join(_string(c) for c in constraints) + "]")
    if region.get("box") is False:
        lines.append("box = false")
    return lines + [""] if len(lines) > 1 else []


def spec_toml(
    factors: Sequence[Mapping[str, Any]],
    responses: Sequence[Mapping[str, Any]],
    *,
    options: Mapping[str, Any] | None = None,
    region: Mapping[str, Any] | None = None,
    units_allowed: bool = False,
    title: str = "",
) -> str:
    """The spec text of the page's settings.

    Parameters
    ----------
    factors : sequence of mapping
        ``name``, ``low``, ``high`` [natural units], optional ``step`` and ``unit``.
    responses : sequence of mapping
        ``name``, ``source`` (``equation`` with ``equation``, or ``fit`` with ``data`` -- a
        file name in the workspace -- and ``terms``), ``goal`` (a mapping with ``goal``,
        ``low``, ``high``, ``target``, ``shape``, ``shape_high``, ``weight`` and, for
        ``piecewise``, ``points`` -- ``[y, d]`` pairs -- or None).
    options : mapping, optional
        ``[options]`` (seed, n_alternatives, n_screen, n_starts, n_candidates: whole numbers;
        objective: text; level: a number; strict: true/false); None values are left out, so
        the optimizer's own defaults apply.
    region : mapping, optional
        ``[region]``: ``sphere`` (radius in coded units, or None), ``constraints`` (text in
        natural units, e.g. ``"v + 100*f <= 40"``) and ``box`` (default true).
    units_allowed : bool
        Write ``unit = "..."`` keys (when the spec reader knows them).
    title : str
        A comment line at the top.

    Raises
    ------
    InputError
        A number that is not finite, a response without an equation or data.
    """
    lines = [f"# {' '.join(title.split())}" if title else "# honed workbench settings", ""]
    for f in factors:
        name = str(f["name"])
        where = f"factor {name!r}"
        lines.append(f"[factors.{_key(name)}]")
        lines.append(f"low = {_number(f['low'], where + ' low')}")
        lines.append(f"high = {_number(f['high'], where + ' high')}")
        if f.get("step") is not None:
            lines.append(f"step = {_number(f['step'], where + ' step')}")
        if units_allowed and f.get("unit"):
            lines.append(f"unit = {_string(f['unit'])}")
        lines.append("")
    for r in responses:
        name = str(r["name"])
        where = f"response {name!r}"
        lines.append(f"[responses.{_key(name)}]")
        if r.get("source") == "equation":
            if not r.get("equation"):
                raise InputError(f"{where} has no equation")
            lines.append(f"equation = {_string(r['equation'])}")
        else:
            if not r.get("data"):
                raise InputError(f"{where} has neither an equation nor a data file")
            lines.append(f"data = {_string(r['data'])}")
            terms = [str(t) for t in (r.get("terms") or [])]
            lines.append("model = [" + ", ".join(_string(t) for t in terms) + "]")
        goal = r.get("goal")
        if goal and goal.get("goal") not in (None, "none"):
            kind = str(goal["goal"])
            lines.append(f"goal = {_string(kind)}")
            for key in _KEYS_OF.get(kind, tuple(k for k in _GOAL_KEYS if k != "target")):
                value = goal.get(key)
                if value is None:
                    continue
                lines.append(f"{key} = {_number(value, f'{where} {key}')}")
            if kind == "piecewise":
                pairs = [
                    f"[{_number(y, f'{where} point')}, {_number(d, f'{where} point')}]"
                    for y, d in goal.get("points") or ()
                ]
                lines.append("points = [" + ", ".join(pairs) + "]")
        else:
            lines.append('goal = "none"')
        if units_allowed and r.get("unit"):
            lines.append(f"unit = {_string(r['unit'])}")
        lines.append("")
    if region:
        lines += _region_lines(region)
    chosen = {k: v for k, v in (options or {}).items() if v is not None}
    if chosen:
        lines.append("[options]")
        for key, value in chosen.items():
            lines.append(f"{_key(str(key))} = {_option(str(key), value)}")
        lines.append("")
    return "\n".join(lines)
