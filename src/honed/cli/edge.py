"""``honed edge``: hone radius from profiles, its variability and its effect on forces."""

from __future__ import annotations

import typer

__all__ = ["app"]

app = typer.Typer(
    name="edge",
    help="Cutting-edge hone radius and its variability (Schimmel et al.).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)
