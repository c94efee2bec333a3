"""The package against the independent numpy/scipy model of
tests/python/reference_model.py (written from docs/model.md, sharing no
code): the same tolerance as the command's validation, 1e-6 relative to
the largest entry of each quantity."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import isolator
import reference_model as ref

TOL = 1e-6


def distance(g, w) -> float:
    g, w = np.asarray(g), np.asarray(w)
    scale = float(np.max(np.abs(w)))
    diff = float(np.max(np.abs(g - w)))
    if scale == 0.0:
        return 0.0 if diff == 0.0 else float("inf")
    return diff / scale


VARIANTS = [
    {},
    {"limbs.stiffness": [6e3, 3e3, 3e3, 2e3, 2e3, 2e3]},
    {"limbs.mass": [0.2, 0.1, 0.1, 0.3, 0.3, 0.3]},
    {"foundation": {"kind": "rigid", "joint_masses": "none"}},
    {"foundation.damping_model": "hysteretic", "foundation.joint_masses": "none"},
]


@pytest.mark.parametrize("changes", VARIANTS, ids=lambda c: ",".join(c) or "paper")
def test_sweep_agrees_with_the_independent_model(paper, changes):
    iso = paper.replace(changes)
    model = ref.Isolator(tomllib.loads(iso.to_toml()))
    freqs = np.array([1.5, 7.0, 33.0, 120.0, 187.0])
    force = np.array([1.0, 0.0, 1.0, 0.0, 1.0, 0.0])
    s = iso.sweep(freqs, force)
    for k, f in enumerate(freqs):
        want = model.solve(f, force)
        for name in ["axial_force", "source_velocity", "joint_velocity", "joint_force"]:
            assert distance(getattr(s, name)[k], want[name]) < TOL, (name, f)
        for name in ["power_in", "power_out", "power_dissipated", "transmissibility"]:
            assert distance(getattr(s, name)[k], want[name]) < TOL, (name, f)
    # the power balance of Eq. 38-39: what goes in is dissipated or transmitted
    assert np.all(np.abs(s.power_in - s.power_out - s.power_dissipated) <= 1e-9 * s.power_in)


def test_mobility_reproduces_the_case(paper):
    """[v_S; v_C] = Γ [F_S; F_C] with F_C = 0 (Eq. 37): Γ's first six
    columns times the wrench are the case's twist and joint velocities."""
    freqs = np.array([4.0, 50.0, 120.0])
    gamma = paper.mobility(freqs)
    assert gamma.shape == (3, 12, 12) and gamma.dtype == np.complex128
    force = np.array([1.0, 0.0, 1.0, 0.0, 1.0, 0.0], dtype=complex)
    for k, f in enumerate(freqs):
        c = paper.case(f, force)
        u = gamma[k, :, :6] @ force
        assert distance(u[:6], c.source_velocity) < 1e-9
        assert distance(u[6:], c.joint_velocity) < 1e-9
        # reciprocity: a passive linear structure's mobility is symmetric
        assert distance(gamma[k], gamma[k].T) < 1e-9
