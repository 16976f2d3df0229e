"""The trace's fragment columns (csrc/hyb.h): ``n_fragments``, ``T_max``, ``min_gap`` and
``n_hot``,
against numpy computations of their definitions (physics.md sections 6 and 7) from the
inputs and from the recorded positions."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial.distance import pdist, squareform

import pyhybrid as ph
from pyhybrid.aggregation import ballistic_agglomerate

I_P = 0.1  # moment of inertia of a particle (mass 1, diameter 1)


def temperature(a: ph.Agglomerate) -> float:
    """Largest particle kinetic energy (translational + rotational) in the agglomerate's
    co-moving, co-rotating frame (section 6): Omega = I^-1 L about the CoM."""
    s = a.positions  # stored relative to the CoM
    v = a.velocities - a.velocities.mean(axis=0)
    w = a.angular_velocities
    L = np.cross(s, v).sum(axis=0) + I_P * w.sum(axis=0)
    omega = np.linalg.solve(a.inertia, L)  # about the CoM, with the spheres' own inertia
    dv = v - np.cross(omega, s)
    dw = w - omega
    return float((0.5 * (dv * dv).sum(axis=1) + 0.5 * I_P * (dw * dw).sum(axis=1)).max())


def fragments(x: np.ndarray) -> tuple[int, float]:
    """Connected components of the contact graph (centre distance < d) and the smallest
    surface gap between particles of different components (NaN for one)."""
    d = squareform(pdist(x))
    i, j = np.nonzero(np.triu(d < 1.0, 1))
    graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(len(x), len(x)))
    nf, label = connected_components(graph, directed=False)
    if nf < 2:
        return nf, float("nan")
    other = label[:, None] != label[None, :]
    return nf, float(d[other].min() - 1.0)


def _hot(n: int, q: float, seed: int) -> ph.Agglomerate:
    """A ballistic agglomerate spinning rigidly, with random internal velocities on top."""
    rng = np.random.default_rng(seed)
    a = ballistic_agglomerate(n, q, rng)
    spin = rng.normal(0.0, 0.05, 3)
    vel = np.cross(spin, a.positions) + rng.normal(0.0, 0.02, (n, 3))
    ang = spin + rng.normal(0.0, 0.05, (n, 3))
    return ph.Agglomerate(a.positions, a.signs, q, velocities=vel, angular_velocities=ang)


def test_rigid_rotation_has_zero_temperature() -> None:
    rng = np.random.default_rng(1)
    a = ballistic_agglomerate(8, 1.0, rng)
    spin = np.array([0.3, -0.2, 0.5])
    spinning = ph.Agglomerate(a.positions, a.signs, 1.0,
                              velocities=np.cross(spin, a.positions),
                              angular_velocities=np.tile(spin, (8, 1)))  # fmt: skip
    res = ph.collide(spinning, ph.monomer(1.0), 1.0, rng=np.random.default_rng(2),
                     trace_every=1, max_steps=1)  # fmt: skip
    row = res.trace.iloc[0]
    assert row.E_rot > 1e-3  # it spins ...
    assert row.T_max == pytest.approx(0.0, abs=1e-15)  # ... but is not warm


@pytest.mark.parametrize("mode", ["paper", "fast"])
def test_fragment_columns_follow_their_definitions(mode: str) -> None:
    a, b = _hot(9, 1.0, 3), _hot(6, 1.0, 4)
    res = ph.collide(a, b, 1.2, rng=np.random.default_rng(5), impact_parameter=0.0, mode=mode,
                     trace_every=25, trace_positions=True,
                     params=ph.ContactParams(freezing=False))  # fmt: skip
    tr, pos = res.trace, res.trace_positions
    assert tr is not None and pos is not None
    # the setup rotates and boosts each body, which leaves its temperature unchanged
    first = tr.iloc[0]
    assert first.n_fragments == 2
    assert first.T_max == pytest.approx(max(temperature(a), temperature(b)), rel=1e-12)
    for k in range(len(tr)):
        nf, gap = fragments(pos[k])
        assert tr.n_fragments.iloc[k] == nf
        if nf < 2:
            assert np.isnan(tr.min_gap.iloc[k])
        else:
            assert tr.min_gap.iloc[k] == pytest.approx(gap, rel=1e-12, abs=1e-12)
    assert (tr.T_max >= 0.0).all()
    touched = tr.n_fragments.to_numpy() < 2
    assert touched.any(), "the bodies should touch in this draw"


@pytest.mark.parametrize("mode", ["paper", "fast"])
def test_n_hot_counts_the_particles_of_the_fragments_that_are_not_quiet(mode: str) -> None:
    """A hot body meets one spinning rigidly (temperature 0): at the set-up only the hot
    one's particles count; at every row n_hot is 0 exactly when T_max is below the freezing
    temperature, and all particles while they form one hot fragment."""
    params = ph.ContactParams(freezing=False)
    hot = _hot(9, 1.0, 3)
    rng = np.random.default_rng(1)
    c = ballistic_agglomerate(7, 1.0, rng)
    spin = np.array([0.1, -0.2, 0.05])
    cold = ph.Agglomerate(c.positions, c.signs, 1.0, velocities=np.cross(spin, c.positions),
                          angular_velocities=np.tile(spin, (7, 1)))  # fmt: skip
    assert temperature(hot) >= params.temperature > temperature(cold)
    res = ph.collide(hot, cold, 1.2, rng=np.random.default_rng(5), impact_parameter=0.0,
                     mode=mode, trace_every=25, params=params)  # fmt: skip
    tr = res.trace
    assert tr is not None
    assert tr.n_hot.iloc[0] == 9
    quiet = tr.T_max.to_numpy() < params.temperature
    np.testing.assert_array_equal(tr.n_hot.to_numpy() == 0, quiet)
    one = tr.n_fragments.to_numpy() == 1
    assert one.any() and (~quiet & one).any(), "the merged body should be hot for a while"
    np.testing.assert_array_equal(tr.n_hot.to_numpy()[one & ~quiet], 16)
    assert ((tr.n_hot >= 0) & (tr.n_hot <= 16)).all()
