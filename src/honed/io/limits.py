"""LIMITS.toml: a lab's acceptance limits for a probe qualification (docs/metrology.md).

The file holds one table ``[limits]`` (or the same keys at the top level) of numbers; every key
is optional, an unknown key is an error that names it and lists the valid ones::

    # PLT_B on the RS-30, lab procedure QP-17 rev. 3
    [limits]
    max_expanded_t_um = 5.0          # largest U(t_x, t_y, t_z) [µm]
    max_expanded_scale = 2e-3        # U(|a|) [1]
    max_residual_rms_um = 4.0        # rms of the calibration residuals [µm]
    max_scale_deviation = 5e-3       # |1 − |a|| [1]
    max_condition_number = 500.0     # κ(G), t at the quill (Sec. 8)
    max_approach_angle_deg = 35.0    # largest approach angle [deg]

The keys and their units are :data:`honed.probe.qualify.LIMIT_KEYS`.
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Mapping
from typing import Any

from honed.errors import InputError
from honed.io._guard import regular_file
from honed.probe.qualify import LIMIT_KEYS, Limits

__all__ = ["MAX_LIMITS_BYTES", "parse_limits", "read_limits"]

#: Largest LIMITS.toml read (a limits file is a few hundred bytes; this refuses a wrong file).
MAX_LIMITS_BYTES = 65_536


def parse_limits(text: str, *, source: str = "LIMITS.toml") -> Limits:
    """Limits from the text of a LIMITS.toml.

    Raises
    ------
    InputError
        Not TOML, a key outside ``[limits]`` that is not a limit, an unknown limit, a value that
        is not a positive number.

    Examples
    --------
    >>> parse_limits("[limits]\\nmax_residual_rms_um = 4.0").max_residual_rms_um
    4.0
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{source}: not valid TOML ({exc}); see docs/metrology.md") from None
    table: Mapping[str, Any]
    if "limits" in data:
        other = sorted(set(data) - {"limits"})
        if other:
            raise InputError(
                f"{source}: unknown key {', '.join(repr(k) for k in other)} beside [limits]; "
                "put every limit inside the [limits] table"
            )
        if not isinstance(data["limits"], dict):
            raise InputError(f"{source}: 'limits' must be a table ([limits]); got a value")
        table = data["limits"]
    else:
        table = data
    nested = [k for k, v in table.items() if isinstance(v, dict)]
    if nested:
        raise InputError(
            f"{source}: unknown table {', '.join(repr(k) for k in nested)}; valid keys are "
            f"{', '.join(LIMIT_KEYS)}"
        )
    return Limits.from_mapping(table, source=source)


def read_limits(path: str | os.PathLike[str]) -> Limits:
    """Read a LIMITS.toml (UTF-8, at most :data:`MAX_LIMITS_BYTES`).

    Raises
    ------
    InputError
        The file cannot be read, is too large, or holds bad limits (see :func:`parse_limits`).
    """
    p = regular_file(path, what="limits", kind="LIMITS.toml")  # a FIFO would block the read
    try:
        size = p.stat().st_size
        if size > MAX_LIMITS_BYTES:
            raise InputError(
                f"{p}: {size} bytes is too large for a limits file (at most "
                f"{MAX_LIMITS_BYTES}); is this the right file?"
            )
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot read limits file {str(p)!r} ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise InputError(f"{p}: not UTF-8 text; save the limits file as UTF-8") from None
    return parse_limits(text, source=str(p))
