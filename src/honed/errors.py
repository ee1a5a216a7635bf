"""Exceptions and warnings raised by honed.

Every public entry point raises one of these for bad input, so callers (and the command line)
can tell a user's mistake from a bug:

- :class:`InputError` -- the input is malformed: wrong shape, non-finite values, unknown names,
  missing columns.  The message says what was expected, what arrived and how to fix it.
- :class:`DegenerateError` -- the input is well formed but the geometry or design cannot
  determine the answer (collinear points, a rank-deficient design, too few facets).
- :class:`HonedWarning` -- the input is valid but doubtful (short arc, small pure-error
  degrees of freedom, a normal that was re-normalized).
"""

from __future__ import annotations

__all__ = ["DegenerateError", "HonedError", "HonedWarning", "InputError"]


class HonedError(Exception):
    """Base class of every error honed raises on purpose."""


class InputError(HonedError, ValueError):
    """Malformed input: shape, type, finiteness, names, columns or files."""


class DegenerateError(HonedError, ValueError):
    """Well-formed input whose geometry or design cannot determine the result."""


class HonedWarning(UserWarning):
    """Valid but doubtful input or result; the computation went ahead."""
