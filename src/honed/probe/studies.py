"""Simulation studies of the probe calibrations: coverage of the stated uncertainties, outliers.

Every study simulates calibrations with known truth (:mod:`honed.probe.simulate`) and checks
what the calibrations report against it:

- :func:`run_coverage_study` -- the fraction of calibrations whose interval
  θ̂ ± t_{(1+level)/2}(ν) u(θ̂) contains the true θ, for each probe parameter;
- :func:`run_outlier_study` -- gross errors planted in a fraction of the readings: the
  detection rate of the outlier test, its false alarms, and how far the (robust) estimate
  moves from the least-squares estimate of the same readings without the gross errors, in
  units of its own standard uncertainty.

Scenarios (:data:`STUDY_MODES`):

- ``"polyhedron"``: Smith & Zheng's experiment, three facets at α = 60°, 16 readings per facet
  over γ = ±2 mm in random order, PLT-B noise (2.18 µm), the artifact exact (the calibration's
  covariance is the readings' part; the artifact's is :mod:`honed.probe.uncertainty`'s);
- ``"sphere"``: a 25 mm sphere (R certified with u_R = 0.5 µm; the true R differs from the
  certificate by a draw of that size) whose centre is localized from 25 touch points (0.53
  µm noise), 17 contact directions up to θ = 40° at γ = ±2 mm (34 readings), PLT-B noise;
  the reported covariance includes the centre's and the radius' parts;
- ``"unknown-planes"``: a four-facet pyramid (α = 55°) with one facet known, 16 readings per
  facet over ±2 mm, PLT-B noise; a and t along the known normal are checked (t across it is
  a gauge freedom).

Reproduce the tables of ``docs/probe.md`` with::

    python -m honed.probe.studies coverage --trials 2000 --seed 0 --mode polyhedron --mode sphere
    python -m honed.probe.studies coverage --trials 1000 --seed 0 --mode unknown-planes
    python -m honed.probe.studies outliers --trials 1000 --seed 0 --mode polyhedron --mode sphere
    python -m honed.probe.studies outliers --trials 200 --seed 0 --mode unknown-planes
"""

from __future__ import annotations

import argparse
import sys
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import stats

from honed._results import Result
from honed._validation import check_choice
from honed.errors import HonedWarning, InputError
from honed.probe.calibrate import ProbeCalibration, calibrate_probe
from honed.probe.localize import TouchPoints
from honed.probe.model import Measurements, make_artifact
from honed.probe.planes import PlanesCalibration, calibrate_probe_unknown_planes
from honed.probe.robust import LOSSES
from honed.probe.simulate import (
    PROBE_NOISE,
    make_polyhedron,
    plant_outliers,
    simulate_measurements,
    simulate_sphere_measurements,
    simulate_sphere_touch_points,
)
from honed.probe.sphere import (
    calibrate_probe_sphere,
    localize_sphere,
    make_sphere_artifact,
    sphere_directions,
)

__all__ = [
    "MAX_TRIALS",
    "STUDY_MODES",
    "CoverageStudy",
    "OutlierStudy",
    "format_coverage_table",
    "format_outlier_table",
    "run_coverage_study",
    "run_outlier_study",
]

FloatArray = NDArray[np.float64]

#: Scenarios of the studies.
STUDY_MODES = ("polyhedron", "sphere", "unknown-planes")

#: Largest number of simulated calibrations one study may run (each takes 2–200 ms).
MAX_TRIALS = 100_000

_T = np.array([32.0, -18.5, -95.0])
_A = np.array([0.015, -0.02, -1.0]) / np.linalg.norm([0.015, -0.02, -1.0])
_NOISE = PROBE_NOISE["plt-b"]
_TOUCH = PROBE_NOISE["touch"]
_U_RADIUS = 0.5e-3


def _check_trials(trials: int) -> int:
    if int(trials) != trials or not 1 <= trials <= MAX_TRIALS:
        raise InputError(
            f"trials must be an integer in 1..{MAX_TRIALS} (each simulated calibration takes up "
            f"to 0.2 s); got {trials!r}"
        )
    return int(trials)


@dataclass(frozen=True)
class _Trial:
    estimate: FloatArray  # the checked quantities
    stderr: FloatArray
    truth: FloatArray
    dof: int
    calibration: ProbeCalibration


class _Scenario:
    """One simulated calibration per call, with the checked quantities and their truth."""

    names: tuple[str, ...] = ("t_x", "t_y", "t_z", "a_x", "a_y", "a_z")

    def __init__(self, mode: str) -> None:
        self.mode = mode
        if mode == "polyhedron":
            self.body = make_polyhedron(facet_angle_deg=60.0, apex=(250.0, 180.0, -320.0))
        elif mode == "unknown-planes":
            self.body = make_polyhedron(
                facet_angle_deg=55.0, n_facets=4, apex=(250.0, 180.0, -320.0)
            )
            art = self.body.artifact
            self.known = make_artifact(art.facet[:1], art.normal[:1], art.offset[:1])
            self.n_known = art.normal[0]
            self.names = ("a_x", "a_y", "a_z", "t·n_known")
        else:
            self.sphere_true_center = np.array([250.0, 180.0, -320.0])
            self.directions = sphere_directions(_A, theta_max_deg=40.0)

    def readings(self, rng: np.random.Generator) -> tuple[Measurements, object]:
        """Readings and what the calibration needs besides them (artifact or sphere)."""
        if self.mode in ("polyhedron", "unknown-planes"):
            m = self.body.artifact.n_facets
            gamma = np.stack([rng.permutation(np.linspace(-2.0, 2.0, 16)) for _ in range(m)])
            meas = simulate_measurements(
                self.body, t=_T, a=_A, gamma=gamma, noise_gamma=_NOISE, rng=rng
            )
            return meas, None
        radius_true = 12.5 + _U_RADIUS * float(rng.standard_normal())
        true = make_sphere_artifact(self.sphere_true_center, radius_true)
        touch: TouchPoints = simulate_sphere_touch_points(
            true,
            tip_offset=(0.0, 0.0, -120.0),
            tip_radius=0.5,
            n_points=25,
            cap_deg=80.0,
            noise=_TOUCH,
            rng=rng,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", HonedWarning)
            loc = localize_sphere(
                touch,
                tip_radius=0.5,
                tip_offset=(0.0, 0.0, -120.0),
                radius=12.5,
                radius_stderr=_U_RADIUS,
            )
        meas = simulate_sphere_measurements(
            true,
            t=_T,
            a=_A,
            directions=self.directions,
            gamma=[-2.0, 2.0],
            noise_gamma=_NOISE,
            rng=rng,
        )
        return meas, loc.artifact

    def calibrate(self, meas: Measurements, extra: object, loss: str) -> _Trial:
        if self.mode == "polyhedron":
            cal = calibrate_probe(meas, self.body.artifact, loss=loss)
        elif self.mode == "sphere":
            cal = calibrate_probe_sphere(meas, extra, loss=loss)  # type: ignore[arg-type]
        else:
            pc: PlanesCalibration = calibrate_probe_unknown_planes(
                meas, known=self.known, loss=loss
            )
            n = self.n_known
            var = float(n @ pc.t_covariance_determined @ n)
            return _Trial(
                estimate=np.concatenate([pc.a, [float(n @ pc.t)]]),
                stderr=np.concatenate([pc.a_stderr, [np.sqrt(max(var, 0.0))]]),
                truth=np.concatenate([_A, [float(n @ _T)]]),
                dof=pc.dof,
                calibration=pc,
            )
        return _Trial(
            estimate=np.concatenate([cal.t, cal.a]),
            stderr=np.concatenate([cal.t_stderr, cal.a_stderr]),
            truth=np.concatenate([_T, _A]),
            dof=cal.dof,
            calibration=cal,
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class CoverageStudy(Result):
    """Result of :func:`run_coverage_study`.

    Attributes
    ----------
    mode, loss : str
        Scenario and loss.
    trials : int
        Simulated calibrations.
    level : float
        Nominal coverage of each interval.
    parameters : tuple of str
        The checked quantities.
    coverage : ndarray
        Fraction of trials whose interval contains the truth, per quantity.
    pooled : float
        The mean of ``coverage``.
    pooled_stderr : float
        sqrt(level (1 − level) / trials): the binomial standard error of one quantity's
        coverage (the pooled value, an average of correlated proportions, is at least as
        precise).
    z_std : ndarray
        Standard deviation of the standardized errors (θ̂ − θ)/u(θ̂), per quantity (1 if the
        uncertainties are right).
    seed : int
        Seed of the study.
    """

    mode: str
    loss: str
    trials: int
    level: float
    parameters: tuple[str, ...]
    coverage: FloatArray
    pooled: float
    pooled_stderr: float
    z_std: FloatArray
    seed: int


def run_coverage_study(
    mode: str,
    *,
    trials: int = 200,
    loss: str = "linear",
    level: float = 0.95,
    seed: int = 0,
) -> CoverageStudy:
    """Coverage of the reported standard uncertainties by simulation (see the module notes).

    Parameters
    ----------
    mode : {"polyhedron", "sphere", "unknown-planes"}
        Scenario.
    trials : int
        Simulated calibrations (≤ :data:`MAX_TRIALS`).
    loss : {"linear", "huber", "soft_l1", "tukey"}
        Loss of the calibrations.
    level : float
        Nominal coverage of each interval θ̂ ± t_{(1+level)/2}(ν) u(θ̂).
    seed : int
        Seed (the same seed gives the same study).

    Returns
    -------
    CoverageStudy

    Examples
    --------
    >>> study = run_coverage_study("polyhedron", trials=50)
    >>> bool(0.85 < study.pooled < 1.0)
    True
    """
    check_choice(mode, STUDY_MODES, name="mode")
    check_choice(loss, LOSSES, name="loss")
    n = _check_trials(trials)
    if not 0.0 < float(level) < 1.0:
        raise InputError(f"level must be in (0, 1), e.g. 0.95; got {level!r}")
    scenario = _Scenario(mode)
    rng = np.random.default_rng([int(seed), STUDY_MODES.index(mode), LOSSES.index(loss)])
    hits, zs = [], []
    for _ in range(n):
        meas, extra = scenario.readings(rng)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", HonedWarning)
            trial = scenario.calibrate(meas, extra, loss)
        z = (trial.estimate - trial.truth) / trial.stderr
        q = float(stats.t.ppf(0.5 + 0.5 * float(level), max(trial.dof, 1)))
        hits.append(np.abs(z) <= q)
        zs.append(z)
    coverage = np.mean(np.array(hits), axis=0)
    return CoverageStudy(
        mode=mode,
        loss=loss,
        trials=n,
        level=float(level),
        parameters=scenario.names,
        coverage=coverage,
        pooled=float(np.mean(coverage)),
        pooled_stderr=float(np.sqrt(level * (1 - level) / n)),
        z_std=np.std(np.array(zs), axis=0),
        seed=int(seed),
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class OutlierStudy(Result):
    """Result of :func:`run_outlier_study`.

    Attributes
    ----------
    mode, loss : str
        Scenario and loss.
    trials : int
        Simulated calibrations.
    fraction : float
        Fraction of readings given a gross error.
    size_sigma : (float, float)
        Range of the gross errors' magnitude in units of the reading noise σ_γ.
    detection_rate : float
        Planted outliers flagged / planted outliers.
    false_alarm_rate : float
        Fraction of calibrations flagging at least one reading that was not planted.
    false_alarm_per_reading : float
        Readings wrongly flagged / clean readings.
    clean_false_alarm_rate : float
        Fraction of calibrations of the same readings without gross errors that flag any
        reading (the test's family-wise false-alarm rate, nominally ≤ α).
    shift_median, shift_p95, shift_max : float
        |θ̂(with outliers) − θ̂_LS(without)| / u(θ̂): how far the gross errors (and the change of
        estimator) move each parameter, in its own standard uncertainties, over all parameters
        and trials.
    coverage : float
        Pooled coverage of the estimate's 95 % intervals with the outliers present.
    alpha : float
        The outlier test's family-wise false-alarm rate.
    seed : int
        Seed of the study.
    """

    mode: str
    loss: str
    trials: int
    fraction: float
    size_sigma: tuple[float, float]
    detection_rate: float
    false_alarm_rate: float
    false_alarm_per_reading: float
    clean_false_alarm_rate: float
    shift_median: float
    shift_p95: float
    shift_max: float
    coverage: float
    alpha: float
    seed: int


def run_outlier_study(
    mode: str,
    *,
    trials: int = 200,
    loss: str = "tukey",
    fraction: float = 0.05,
    size_sigma: tuple[float, float] = (10.0, 30.0),
    seed: int = 0,
) -> OutlierStudy:
    """Plant gross errors in ``fraction`` of the readings and see what the calibration does.

    Each trial simulates readings, calibrates them by least squares (the reference), adds
    gross errors of magnitude U(``size_sigma``) × σ_γ (random sign) to γ of ``fraction`` of the
    readings (:func:`~honed.probe.simulate.plant_outliers`), and calibrates again with
    ``loss``.

    Examples
    --------
    >>> s = run_outlier_study("polyhedron", trials=20)
    >>> s.detection_rate > 0.9
    True
    """
    check_choice(mode, STUDY_MODES, name="mode")
    check_choice(loss, LOSSES, name="loss")
    n = _check_trials(trials)
    lo, hi = (float(v) for v in size_sigma)
    if not 0 < lo <= hi:
        raise InputError(f"size_sigma must be (low, high) with 0 < low <= high; got {size_sigma!r}")
    scenario = _Scenario(mode)
    rng = np.random.default_rng([int(seed), STUDY_MODES.index(mode), LOSSES.index(loss), 7])
    planted_total = detected = wrong = clean_total = 0
    alarms = clean_alarms = 0
    shifts: list[float] = []
    hits: list[NDArray[np.bool_]] = []
    alpha = 0.0
    for _ in range(n):
        meas, extra = scenario.readings(rng)
        dirty, where = plant_outliers(
            meas, fraction=fraction, size=(lo * _NOISE, hi * _NOISE), rng=rng
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", HonedWarning)
            ref = scenario.calibrate(meas, extra, "linear")
            trial = scenario.calibrate(dirty, extra, loss)
        alpha = trial.calibration.outlier_alpha
        flagged = {o.index - 1 for o in trial.calibration.outliers}
        planted = set(int(i) for i in where)
        planted_total += len(planted)
        detected += len(flagged & planted)
        false = flagged - planted
        wrong += len(false)
        clean_total += meas.n_points - len(planted)
        alarms += bool(false)
        clean_alarms += bool(ref.calibration.outliers)
        shifts.extend(float(v) for v in np.abs(trial.estimate - ref.estimate) / trial.stderr)
        q = float(stats.t.ppf(0.975, max(trial.dof, 1)))
        hits.append(np.abs(trial.estimate - trial.truth) <= q * trial.stderr)
    s = np.array(shifts)
    return OutlierStudy(
        mode=mode,
        loss=loss,
        trials=n,
        fraction=float(fraction),
        size_sigma=(lo, hi),
        detection_rate=detected / max(planted_total, 1),
        false_alarm_rate=alarms / n,
        false_alarm_per_reading=wrong / max(clean_total, 1),
        clean_false_alarm_rate=clean_alarms / n,
        shift_median=float(np.median(s)),
        shift_p95=float(np.quantile(s, 0.95)),
        shift_max=float(np.max(s)),
        coverage=float(np.mean(np.array(hits))),
        alpha=alpha,
        seed=int(seed),
    )


def format_coverage_table(rows: list[CoverageStudy]) -> str:
    """Plain-text table of coverage studies."""
    lines = [
        f"{'mode':15s} {'loss':8s} {'trials':>6s} {'pooled':>7s}  per parameter (coverage / sd of z)"
    ]
    for r in rows:
        per = ", ".join(
            f"{name} {c:.3f}/{z:.2f}"
            for name, c, z in zip(r.parameters, r.coverage, r.z_std, strict=True)
        )
        lines.append(f"{r.mode:15s} {r.loss:8s} {r.trials:6d} {r.pooled:7.4f}  {per}")
    return "\n".join(lines)


def format_outlier_table(rows: list[OutlierStudy]) -> str:
    """Plain-text table of outlier studies."""
    lines = [
        f"{'mode':15s} {'loss':8s} {'trials':>6s} {'size/σ':>9s} {'detect':>7s} {'FA/cal':>7s} "
        f"{'FA/read':>8s} {'FA clean':>8s} {'shift med':>9s} {'p95':>6s} {'max':>6s} {'cover':>6s}"
    ]
    for r in rows:
        size = f"{r.size_sigma[0]:g}-{r.size_sigma[1]:g}"
        lines.append(
            f"{r.mode:15s} {r.loss:8s} {r.trials:6d} {size:>9s} {r.detection_rate:7.3f} "
            f"{r.false_alarm_rate:7.3f} {r.false_alarm_per_reading:8.4f} "
            f"{r.clean_false_alarm_rate:8.3f} {r.shift_median:9.2f} {r.shift_p95:6.2f} "
            f"{r.shift_max:6.2f} {r.coverage:6.3f}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """``python -m honed.probe.studies coverage|outliers [--trials N] [--seed S]``."""
    parser = argparse.ArgumentParser(prog="python -m honed.probe.studies")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in ("coverage", "outliers"):
        p = sub.add_parser(name)
        p.add_argument("--trials", type=int, default=500)
        p.add_argument("--seed", type=int, default=0)
        p.add_argument("--mode", choices=STUDY_MODES, action="append")
        p.add_argument("--loss", choices=LOSSES, action="append")
    args = parser.parse_args(argv)
    modes = args.mode or list(STUDY_MODES)
    try:
        if args.command == "coverage":
            losses = args.loss or list(LOSSES)
            rows = [
                run_coverage_study(m, trials=args.trials, loss=loss, seed=args.seed)
                for m in modes
                for loss in losses
            ]
            print(format_coverage_table(rows))
        else:
            losses = args.loss or list(LOSSES)
            out = [
                run_outlier_study(m, trials=args.trials, loss=loss, seed=args.seed, size_sigma=size)
                for m in modes
                for loss in losses
                for size in ((5.0, 10.0), (10.0, 30.0))
            ]
            print(format_outlier_table(out))
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
