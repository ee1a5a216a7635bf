"""Type B inputs of a PLT calibration: CMM length error, temperature, artifact certificate.

Each class states one systematic effect that repeated readings cannot reveal (GUM 4.3), how
large it may be, and how it changes the geometry the calibration sees.  honed propagates them
to the calibration h = [a; t] (and to points measured with the probe) by the law of propagation
(:func:`honed.probe.uncertainty.budget_calibration`) and draws them in the Monte Carlo
(:func:`honed.probe.uncertainty.plan_monte_carlo`).

The models (also in docs/metrology.md):

- :class:`CmmLengthError` -- the CMM's maximum permissible error of length measurement in the
  ISO 10360-2 form MPE_E = A + L/K [µm, L in mm].  The length-proportional part is modelled as
  an unknown scale error e_c of each CMM axis, |e_c| ≤ 10⁻³/K, acting on the quill positions
  and (when the artifact was localized on the same CMM, the default) on the localized planes.
  The constant part is an error of each quill coordinate, independent reading to reading,
  |e| ≤ A/2 (two points then differ by at most A).  The bound is a half-width with a
  rectangular distribution by default, or an expanded uncertainty with a stated k.
- :class:`TemperatureDrift` -- the artifact's thermal expansion between its localization and the
  PLT readings: a temperature change ΔT (expectation 0, uncertainty given) scales the artifact
  about a reference point c₀ by α ΔT, so plane j moves by α ΔT L_j along its normal, L_j the
  signed distance of the plane from c₀ (CTE × ΔT × L).
- :class:`ArtifactCertificate` -- the calibration certificate's uncertainty of the facet planes
  (offset at the facet centre and normal direction), for planes taken from a certificate rather
  than from touch probing.

References
----------
JCGM 100:2008 (GUM) 4.3.  ISO 10360-2:2009, *Acceptance and reverification tests for
coordinate measuring machines -- Part 2: CMMs used for measuring linear dimensions*.
ISO 14253-2:2011 (PUMA) and ISO 15530-3 for the treatment of MPE and temperature as Type B
inputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from honed._results import Result
from honed._validation import as_rng, check_choice
from honed.errors import InputError
from honed.probe.budget import DISTRIBUTIONS, standard_uncertainty_from_bound

__all__ = [
    "ArtifactCertificate",
    "CmmLengthError",
    "TemperatureDrift",
    "draw_bounded",
]


def _nonneg(value: object, *, name: str, unit: str, positive: bool = False) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number [{unit}]; got {value!r}") from None
    if math.isnan(number) or number < 0 or (positive and number == 0):
        bound = "> 0" if positive else "≥ 0"
        raise InputError(f"{name} must be {bound} [{unit}]; got {value!r}")
    return number


@dataclass(frozen=True, slots=True, kw_only=True)
class CmmLengthError(Result):
    """CMM maximum permissible error of length measurement, MPE_E = A + L/K (ISO 10360-2).

    Parameters
    ----------
    a_um : float
        A, the constant term [µm].
    k : float
        K, so that L/K is in µm for L in mm (e.g. 333 for "1.5 + L/333 µm"); ``inf`` for no
        length-dependent term [mm/µm].
    distribution : {"rectangular", "triangular", "u-shaped", "normal"}
        How the bound is read: a half-width (rectangular by default, GUM 4.3.7) or, with
        ``"normal"``, an expanded uncertainty with ``coverage_factor``.
    coverage_factor : float
        k of an MPE stated as an expanded uncertainty.
    artifact_on_cmm : bool
        The artifact planes were localized on the same CMM (Sec. 9, step 3), so its scale error
        acts on them too.
    name : str
        Identifier of the CMM (for reports).

    Examples
    --------
    >>> cmm = CmmLengthError(a_um=1.5, k=333.0)
    >>> round(cmm.mpe_mm(300.0) * 1e3, 3)  # µm at L = 300 mm
    2.401
    """

    a_um: float
    k: float = math.inf
    distribution: str = "rectangular"
    coverage_factor: float = 2.0
    artifact_on_cmm: bool = True
    name: str = ""

    _units = {"a_um": "µm", "k": "mm/µm"}

    def __post_init__(self) -> None:
        _nonneg(self.a_um, name="CMM MPE constant A (a_um)", unit="µm")
        _nonneg(self.k, name="CMM MPE length factor K (k)", unit="mm/µm", positive=True)
        check_choice(self.distribution, tuple(DISTRIBUTIONS), name="CMM MPE distribution")
        _nonneg(self.coverage_factor, name="coverage_factor", unit="1", positive=True)

    def mpe_mm(self, length: float) -> float:
        """MPE_E(L) = (A + L/K) µm, returned in mm, for a length L [mm]."""
        return (self.a_um + float(length) / self.k) * 1e-3

    def _u(self, bound: float) -> float:
        return standard_uncertainty_from_bound(
            bound, distribution=self.distribution, coverage_factor=self.coverage_factor
        )

    @property
    def scale_half_width(self) -> float:
        """Bound of each axis' relative scale error, 10⁻³/K [1]."""
        return 1e-3 / self.k

    @property
    def u_scale(self) -> float:
        """Standard uncertainty of each axis' scale error [1]."""
        return self._u(self.scale_half_width)

    @property
    def point_half_width_mm(self) -> float:
        """Bound of the constant error of one quill coordinate, A/2 [mm]."""
        return 0.5 * self.a_um * 1e-3

    @property
    def u_point_mm(self) -> float:
        """Standard uncertainty of one quill coordinate from the constant term [mm]."""
        return self._u(self.point_half_width_mm)

    def u_length_mm(self, length: float) -> float:
        """Standard uncertainty of a length L measured by the CMM, from MPE_E(L) [mm]."""
        return self._u(self.mpe_mm(length))


@dataclass(frozen=True, slots=True, kw_only=True)
class TemperatureDrift(Result):
    """Thermal expansion of the artifact between localization and PLT readings (α ΔT L).

    Give the temperature change either as a standard uncertainty ``u_delta_t_k`` (normal) or as
    a bound ``half_width_k`` with a ``distribution``; its expectation is 0 (apply a known
    correction to the data first).

    Parameters
    ----------
    cte_per_k : float
        Coefficient of thermal expansion of the artifact, α [1/K] (aluminium ≈ 23·10⁻⁶).
    u_delta_t_k : float, optional
        Standard uncertainty of ΔT [K].
    half_width_k : float, optional
        Bound ±a of ΔT [K].
    distribution : str
        Distribution of a bounded ΔT (default rectangular).
    reference_point : array_like, shape (3,), optional
        c₀, the point about which the artifact expands (its fixture) [mm]; default the centroid
        of the facet centres.
    temperature_c : float, optional
        Recorded temperature (for the calibration record) [°C].

    Examples
    --------
    >>> dt = TemperatureDrift(cte_per_k=23e-6, half_width_k=0.5)
    >>> round(dt.u_relative * 1e6, 3)  # α u(ΔT) in 10⁻⁶
    6.64
    """

    cte_per_k: float
    u_delta_t_k: float | None = None
    half_width_k: float | None = None
    distribution: str = "rectangular"
    reference_point: tuple[float, float, float] | None = None
    temperature_c: float | None = None

    _units = {
        "cte_per_k": "1/K",
        "u_delta_t_k": "K",
        "half_width_k": "K",
        "reference_point": "mm",
        "temperature_c": "°C",
    }

    def __post_init__(self) -> None:
        _nonneg(self.cte_per_k, name="cte_per_k", unit="1/K")
        if (self.u_delta_t_k is None) == (self.half_width_k is None):
            raise InputError(
                "TemperatureDrift: give exactly one of u_delta_t_k (a standard uncertainty) "
                "and half_width_k (a bound) [K]"
            )
        if self.u_delta_t_k is not None:
            _nonneg(self.u_delta_t_k, name="u_delta_t_k", unit="K")
        else:
            _nonneg(self.half_width_k, name="half_width_k", unit="K")
            check_choice(self.distribution, tuple(DISTRIBUTIONS), name="temperature distribution")
        if self.reference_point is not None and np.shape(self.reference_point) != (3,):
            raise InputError(
                f"reference_point must be a 3-vector [mm]; got shape {np.shape(self.reference_point)}"
            )

    @property
    def draw_distribution(self) -> str:
        """Distribution of ΔT."""
        return "normal" if self.u_delta_t_k is not None else self.distribution

    @property
    def u_delta_t(self) -> float:
        """u(ΔT) [K]."""
        if self.u_delta_t_k is not None:
            return float(self.u_delta_t_k)
        return standard_uncertainty_from_bound(
            float(self.half_width_k),  # type: ignore[arg-type]
            distribution=self.distribution,
            coverage_factor=1.0,
        )

    @property
    def u_relative(self) -> float:
        """Standard uncertainty of the relative expansion α ΔT [1]."""
        return float(self.cte_per_k) * self.u_delta_t

    @property
    def relative_half_width(self) -> float:
        """Bound (or, for a normal ΔT, the standard uncertainty) of α ΔT [1]."""
        width = self.u_delta_t_k if self.u_delta_t_k is not None else self.half_width_k
        return float(self.cte_per_k) * float(width)  # type: ignore[arg-type]


@dataclass(frozen=True, slots=True, kw_only=True)
class ArtifactCertificate(Result):
    """Certified uncertainty of the artifact's facet planes (Type B, from a certificate).

    Parameters
    ----------
    u_offset_mm : float
        Uncertainty of each facet plane's position at its centre, along its normal [mm]; a stated
        expanded uncertainty with ``coverage_factor`` > 1 is divided by it.
    u_normal_rad : float
        Uncertainty of each tangential component of a facet normal [rad].
    coverage_factor : float
        k of the certificate's stated (expanded) values; 1 when standard uncertainties are given.
    dof : float, optional
        Degrees of freedom the certificate states (default infinite).
    serial : str
        Serial number of the calibration master.
    certificate : str
        Certificate identifier.
    date : str
        Calibration date of the master (ISO 8601).

    Examples
    --------
    >>> cert = ArtifactCertificate(u_offset_mm=0.002, u_normal_rad=2e-5, coverage_factor=2.0)
    >>> cert.standard_offset_mm
    0.001
    """

    u_offset_mm: float
    u_normal_rad: float = 0.0
    coverage_factor: float = 1.0
    dof: float | None = None
    serial: str = ""
    certificate: str = ""
    date: str = ""

    _units = {"u_offset_mm": "mm", "u_normal_rad": "rad"}

    def __post_init__(self) -> None:
        _nonneg(self.u_offset_mm, name="u_offset_mm", unit="mm")
        _nonneg(self.u_normal_rad, name="u_normal_rad", unit="rad")
        _nonneg(self.coverage_factor, name="coverage_factor", unit="1", positive=True)
        if self.dof is not None:
            _nonneg(self.dof, name="certificate dof", unit="1", positive=True)

    @property
    def standard_offset_mm(self) -> float:
        """Standard uncertainty of a plane position [mm]."""
        return float(self.u_offset_mm) / float(self.coverage_factor)

    @property
    def standard_normal_rad(self) -> float:
        """Standard uncertainty of a normal component [rad]."""
        return float(self.u_normal_rad) / float(self.coverage_factor)


def draw_bounded(
    rng: np.random.Generator | int | None,
    size: tuple[int, ...],
    *,
    half_width: float,
    distribution: str,
    coverage_factor: float = 2.0,
) -> NDArray[np.float64]:
    """Draw zero-mean deviates of a bounded input (GUM S1, Sec. 6.4: rectangular, triangular, arcsine).

    For ``"normal"``, ``half_width`` is an expanded uncertainty with ``coverage_factor``;
    ``rng`` is a Generator (the Monte Carlo passes its chunk's), an integer seed or None.

    Examples
    --------
    >>> x = draw_bounded(np.random.default_rng(0), (100_000,), half_width=1.0, distribution="rectangular")
    >>> bool(abs(x.std() - 1 / np.sqrt(3)) < 0.005), bool(np.abs(x).max() <= 1.0)
    (True, True)
    """
    a = float(half_width)
    rng = as_rng(rng)
    if distribution == "rectangular":
        return a * (2.0 * rng.random(size) - 1.0)
    if distribution == "triangular":
        return a * (rng.random(size) - rng.random(size))
    if distribution == "u-shaped":
        return a * np.sin(2.0 * np.pi * rng.random(size))  # arcsine (GUM S1, 6.4.6)
    return (a / float(coverage_factor)) * rng.standard_normal(size)
