"""Batch independence of the hone-radius fit (issue 9 item 2).

A profile's result -- every field, bit for bit -- must not depend on which profiles share its
batch, their order or the chunk size: :func:`measure_edge_radii` on any subset, in any order,
in any chunk size gives each profile exactly what :func:`measure_edge_radius` gives it alone.
The pool mixes lengths (several padded-length buckets), dropouts, spikes, asymmetric hones,
tilts, a noise-free profile and profiles that need more than one start, so that rows stop at
different iterations and stages within one block.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from functools import cache
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from honed.edge.profile import Profile, make_profile
from honed.edge.radius import EdgeRadius, iter_edge_radii, measure_edge_radii, measure_edge_radius
from honed.edge.synthetic import synthesize_edge_profile
from honed.errors import HonedWarning


def _pool() -> list[Profile]:
    gen = np.random.default_rng(2024)
    specs: list[dict[str, Any]] = [
        {"radius_um": 20.0, "noise_um": 0.05, "spike_fraction": 0.02},
        {"radius_um": 35.0, "noise_um": 0.1, "step_um": 0.21, "tilt_deg": 4.0},
        {"radius_um": 12.0, "noise_um": 0.25, "wedge_angle_deg": 60.0, "spike_fraction": 0.03},
        {"radius_um": 50.0, "noise_um": 0.05, "k_factor": 1.6, "wedge_angle_deg": 80.0},
        {"radius_um": 80.0, "noise_um": 0.5, "length_um": 700.0, "step_um": 0.55},
        {"radius_um": 25.0, "noise_um": 0.0},
        {"radius_um": 30.0, "noise_um": 0.05, "dropout_slope_deg": 40.0, "tilt_deg": -6.0},
        {"radius_um": 8.0, "noise_um": 0.02, "k_factor": 0.7, "step_um": 0.03},
        {"radius_um": 60.0, "noise_um": 1.0, "spike_fraction": 0.05, "wedge_angle_deg": 90.0},
        {"radius_um": 15.0, "noise_um": 0.1, "length_um": 200.0, "step_um": 0.7},
    ]
    profiles = []
    for i, spec in enumerate(specs):
        prof, _ = synthesize_edge_profile(rng=gen, **spec)
        profiles.append(make_profile(prof.x, prof.z, source=f"pool{i}"))
    # Spikes right at the apex: this profile needs the second start (collapsed radius).
    prof, _ = synthesize_edge_profile(radius_um=10.0, wedge_angle_deg=75.0, noise_um=0.25, rng=9)
    z = prof.z.copy()
    top = int(np.argmax(z))
    z[[top - 3, top, top + 3]] += 5.0
    profiles.append(make_profile(prof.x, z, source="apex-spikes"))
    return profiles


@cache
def _pool_and_alone(residual: str) -> tuple[list[Profile], list[EdgeRadius]]:
    pool = _pool()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)
        alone = [measure_edge_radius(p, residual=residual) for p in pool]
    return pool, alone


def _same(a: EdgeRadius, b: EdgeRadius) -> list[str]:
    """Names of the fields that differ in any bit (NaN equals NaN)."""
    differ = []
    for field in dataclasses.fields(a):
        va, vb = getattr(a, field.name), getattr(b, field.name)
        if isinstance(va, np.ndarray):
            same = va.dtype == vb.dtype and va.shape == vb.shape
            same = same and bool(np.all((va == vb) | (np.isnan(va) & np.isnan(vb))))
        elif isinstance(va, float):
            same = va == vb or (math.isnan(va) and math.isnan(vb))
        else:
            same = va == vb
        if not same:
            differ.append(field.name)
    return differ


@pytest.mark.slow
@pytest.mark.parametrize("residual", ["vertical", "orthogonal"])
@settings(max_examples=12, deadline=None)
@given(data=st.data())
def test_any_batch_gives_each_profile_its_own_result(residual: str, data: st.DataObject) -> None:
    pool, alone = _pool_and_alone(residual)
    idx = data.draw(
        st.lists(st.integers(0, len(pool) - 1), min_size=1, max_size=2 * len(pool)),
        label="profiles, in order, repeats allowed",
    )
    chunk = data.draw(st.integers(1, 9), label="chunk_size")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)
        batch = measure_edge_radii([pool[i] for i in idx], residual=residual, chunk_size=chunk)
    for i, res in zip(idx, batch, strict=True):
        assert _same(res, alone[i]) == [], (
            f"{pool[i].source} differs in a batch: {_same(res, alone[i])}"
        )


def test_stream_equals_list_bit_for_bit() -> None:
    pool, alone = _pool_and_alone("vertical")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)
        streamed = list(iter_edge_radii(iter(pool[::-1]), chunk_size=4, keep_residuals=True))
    for res, ref in zip(streamed, alone[::-1], strict=True):
        assert _same(res, ref) == []


def test_dropping_residuals_changes_nothing_else() -> None:
    pool, alone = _pool_and_alone("vertical")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HonedWarning)
        lean = measure_edge_radii(pool, keep_residuals=False)
    for res, ref in zip(lean, alone, strict=True):
        assert set(_same(res, ref)) == {"residuals", "weights"}
        assert res.residuals.size == 0 and res.weights.size == 0
