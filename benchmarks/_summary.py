"""The issue-18 targets of one ``make bench`` run, collected from the modules as they run.

Each benchmark calls :func:`record` for a target it measures (the absolute figure, the ratio
against the naive baseline and against the best peer of the same run, met or not, and the load
average at that moment); ``python -m benchmarks`` prints them as one table at the end.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

__all__ = ["Target", "load_average", "record", "recorded", "table"]


@dataclass(frozen=True, slots=True)
class Target:
    """One measured target of a run."""

    name: str
    figure: str
    vs_naive: str
    vs_peer: str
    target: str
    met: bool | None
    load: str


_RECORDED: list[Target] = []


def load_average() -> str:
    """The 1, 5 and 15 minute load averages, as text."""
    try:
        return "/".join(f"{v:.1f}" for v in os.getloadavg())
    except OSError:  # pragma: no cover - not on every platform
        return "n/a"


def record(
    name: str,
    figure: str,
    *,
    vs_naive: str = "—",
    vs_peer: str = "—",
    target: str = "",
    met: bool | None = None,
) -> None:
    """Note one target's result (printed in the summary of ``python -m benchmarks``)."""
    _RECORDED.append(Target(name, figure, vs_naive, vs_peer, target, met, load_average()))


def recorded() -> list[Target]:
    """The targets recorded so far in this process."""
    return list(_RECORDED)


def table(rows: list[Target]) -> str:
    """The targets as a Markdown table."""
    lines = [
        "| target | honed | vs naive baseline | vs best peer | target | met | load 1/5/15 |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        met = "—" if r.met is None else ("yes" if r.met else "NO")
        lines.append(
            f"| {r.name} | {r.figure} | {r.vs_naive} | {r.vs_peer} | {r.target} | {met} | "
            f"{r.load} |"
        )
    return "\n".join(lines)
