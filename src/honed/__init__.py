"""honed: precision-manufacturing and metrology toolkit.

Implements, validates and extends the three methods of J. Manuf. Sci. Eng. 122 (2000):
laser-probe calibration on a CMM (Smith & Zheng), machining-parameter optimization
(Subhas et al.) and edge-radius variability (Schimmel et al.).
"""

from honed.errors import DegenerateError, HonedError, HonedWarning, InputError

__version__ = "0.1.0"

__all__ = [
    "DegenerateError",
    "HonedError",
    "HonedWarning",
    "InputError",
    "__version__",
]
