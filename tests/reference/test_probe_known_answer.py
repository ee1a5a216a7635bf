"""Known answers for every calibration mode (issue 14): null-space sets and planted outliers.

Each set is built so that its least-squares calibration is the probe it was made with
(honed.probe.reference: residuals orthogonal to the Jacobian's columns, moved along the surface
normals).  Tolerances: tests/tolerances.py (PROBE_KNOWN_ANSWER: 1e-9 mm and 1e-9, issue 14).
"""

from __future__ import annotations

import numpy as np
import pytest

from honed.errors import HonedWarning, InputError
from honed.probe.calibrate import calibrate_probe
from honed.probe.planes import calibrate_probe_unknown_planes
from honed.probe.reference import (
    format_known_answer_table,
    make_known_answer_planes,
    make_known_answer_polyhedron,
    make_known_answer_sphere,
    run_known_answer_suite,
)
from honed.probe.sphere import calibrate_probe_sphere
from tests.tolerances import PROBE_KNOWN_ANSWER, PROBE_KNOWN_ANSWER_BOUNDED_INFLUENCE

SEEDS = range(5)
pytestmark = pytest.mark.filterwarnings("ignore::honed.errors.HonedWarning")


def _close(cal, ref, tol=PROBE_KNOWN_ANSWER):
    assert np.max(np.abs(cal.t - ref.t)) < tol
    assert np.max(np.abs(cal.a - ref.a)) < tol


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("method", ["linear", "unit"])
def test_polyhedron_null_space(seed, method):
    ref = make_known_answer_polyhedron(unit=method == "unit", rng=seed)
    assert np.max(np.abs(ref.residuals)) > 1e-3  # the residuals are there ...
    cal = calibrate_probe(ref.measurements, ref.artifact, method=method)
    _close(cal, ref)  # ... and the answer is the truth
    np.testing.assert_allclose(cal.residuals, ref.residuals, rtol=0, atol=1e-9)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("method", ["linear", "unit"])
@pytest.mark.parametrize("radius", ["certified", "fitted"])
def test_sphere_null_space(seed, method, radius):
    ref = make_known_answer_sphere(
        unit=method == "unit", fitted_radius=radius == "fitted", rng=seed
    )
    cal = calibrate_probe_sphere(ref.measurements, ref.artifact, method=method, radius=radius)
    _close(cal, ref)
    np.testing.assert_allclose(cal.residuals, ref.residuals, rtol=0, atol=1e-9)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("method", ["linear", "unit"])
@pytest.mark.parametrize("n_known", [1, 2])
def test_unknown_planes_null_space(seed, method, n_known):
    ref = make_known_answer_planes(unit=method == "unit", n_known=n_known, rng=seed)
    cal = calibrate_probe_unknown_planes(
        ref.measurements, known=ref.known, method=method, t_nominal=ref.t
    )
    _close(cal, ref)
    for p in cal.planes:
        j = int(np.flatnonzero(ref.artifact.facet == p.facet)[0])
        assert np.max(np.abs(p.normal - ref.artifact.normal[j])) < PROBE_KNOWN_ANSWER


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("kind", ["polyhedron", "sphere", "unknown-planes"])
def test_tukey_recovers_exact_data_with_gross_errors(seed, kind):
    maker = {
        "polyhedron": make_known_answer_polyhedron,
        "sphere": make_known_answer_sphere,
        "unknown-planes": make_known_answer_planes,
    }[kind]
    ref = maker(outlier_fraction=0.1, rng=seed)
    assert ref.outliers.size >= 3
    if kind == "polyhedron":
        cal = calibrate_probe(ref.measurements, ref.artifact, loss="tukey")
    elif kind == "sphere":
        cal = calibrate_probe_sphere(ref.measurements, ref.artifact, loss="tukey")
    else:
        cal = calibrate_probe_unknown_planes(
            ref.measurements, known=ref.known, loss="tukey", t_nominal=ref.t
        )
    _close(cal, ref)
    assert sorted(o.index - 1 for o in cal.outliers) == sorted(ref.outliers.tolist())
    assert np.all(cal.weights[ref.outliers] == 0.0)


@pytest.mark.parametrize("loss", ["huber", "soft_l1"])
@pytest.mark.parametrize("kind", ["polyhedron", "sphere"])
def test_bounded_influence_losses_on_exact_data_with_gross_errors(loss, kind):
    for seed in SEEDS:
        if kind == "polyhedron":
            ref = make_known_answer_polyhedron(outlier_fraction=0.1, rng=seed)
            cal = calibrate_probe(ref.measurements, ref.artifact, loss=loss)
        else:
            ref = make_known_answer_sphere(outlier_fraction=0.1, rng=seed)
            cal = calibrate_probe_sphere(ref.measurements, ref.artifact, loss=loss)
        _close(cal, ref, PROBE_KNOWN_ANSWER_BOUNDED_INFLUENCE)


def test_the_suite_command_runs_and_meets_the_bound(capsys):
    rows = run_known_answer_suite(sets=1, seed=3)
    assert len(rows) == 4 * 2 * 7
    for r in rows:
        assert r.t_mm < PROBE_KNOWN_ANSWER and r.a < PROBE_KNOWN_ANSWER, r
    table = format_known_answer_table(rows)
    assert "unknown-planes" in table and "exact + 10 % outliers" in table
    from honed.probe.reference import main

    assert main(["known-answer", "--sets", "0"]) == 1
    assert "sets must be an integer in 1..100000" in capsys.readouterr().err


def test_generator_errors():
    with pytest.raises(InputError, match="n_known must be an integer in 0..n_facets"):
        make_known_answer_planes(n_known=5)


def test_warnings_are_real_without_the_filter():
    ref = make_known_answer_polyhedron(outlier_fraction=0.1, rng=0)
    with pytest.warns(HonedWarning, match="rejected"):
        calibrate_probe(ref.measurements, ref.artifact, loss="tukey")
