"""File input/output: CSV tables, X3P and optional instrument formats (no numerics here).

The CSV names below are imported on first use, so that ``honed.io.atomic`` (used by every
writer, the report included) does not load pandas.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__all__ = ["Column", "read_table", "write_table"]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs
    from honed.io.tables import Column, read_table, write_table


def __getattr__(name: str) -> Any:
    if name not in __all__:
        raise AttributeError(f"module 'honed.io' has no attribute {name!r}")
    return getattr(importlib.import_module("honed.io.tables"), name)
