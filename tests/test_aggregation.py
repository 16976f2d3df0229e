"""Tests of the ballistic agglomerates (pyhybrid.aggregation).

The geometry is checked from the particle positions directly (centre distances, contact
iff centre distance < d, physics.md section 0), not from the agglomerate's own contact list,
and against the static overlap xi_eq of physics.md section 2.
"""

from __future__ import annotations

import numpy as np
import pytest

import pyhybrid as ph
from pyhybrid.aggregation import MAX_PLACEMENT_OVERLAP, ballistic_agglomerate

SIZES = (1, 2, 3, 7, 10, 31, 64)
CHARGES = (0.9, 1.0, 1.1)


def _distances(a: ph.Agglomerate) -> np.ndarray:
    d = np.linalg.norm(a.positions[:, None, :] - a.positions[None, :, :], axis=-1)
    np.fill_diagonal(d, np.inf)
    return d


def _connected(adjacency: np.ndarray) -> bool:
    """Breadth-first search over a boolean adjacency matrix."""
    n = adjacency.shape[0]
    seen = np.zeros(n, dtype=bool)
    seen[0] = True
    frontier = [0]
    while frontier:
        nxt = np.flatnonzero(adjacency[frontier].any(axis=0) & ~seen)
        seen[nxt] = True
        frontier = list(nxt)
    return bool(seen.all())


@pytest.fixture(params=[(n, q, seed) for n in SIZES for q in CHARGES for seed in (0, 1)],
                ids=lambda p: f"n{p[0]}-q{p[1]}-s{p[2]}")  # fmt: skip
def agg(request: pytest.FixtureRequest) -> tuple[ph.Agglomerate, int, float]:
    n, q, seed = request.param
    return ballistic_agglomerate(n, q, np.random.default_rng(seed)), n, q


def test_size_charge_and_rest(agg):
    a, n, q = agg
    assert a.size == n
    assert a.q == q
    assert set(np.unique(a.signs)) <= {-1.0, 1.0}
    # |Q| <= q; even sizes are neutral, odd ones carry exactly one charge q
    assert abs(a.charge) <= q * (1 + 1e-12)
    assert abs(a.signs.sum()) == n % 2
    assert np.all(a.velocities == 0) and np.all(a.angular_velocities == 0)
    assert np.allclose(a.positions.mean(axis=0), 0.0, atol=1e-12)  # CoM frame (section 1)
    assert np.all(a.springs == 0)


def test_every_particle_touches_an_opposite_sign_particle(agg):
    a, n, q = agg
    if n == 1:
        return
    d = _distances(a)
    opposite = a.signs[:, None] != a.signs[None, :]
    nearest_opposite = np.where(opposite, d, np.inf).min(axis=1)
    assert np.all(nearest_opposite < 1.0)
    # each particle's partner sits at the static overlap of a +q/-q pair (section 2)
    xi_eq = ph.static_overlap(q)
    assert np.allclose(nearest_opposite, 1.0 - xi_eq, rtol=0, atol=1e-12)


def test_no_gross_overlaps(agg):
    a, _, q = agg
    d = _distances(a)
    assert d.min() >= 1.0 - MAX_PLACEMENT_OVERLAP
    # by construction no pair is closer than the static overlap distance
    assert d.min() >= 1.0 - ph.static_overlap(q) - 1e-12


def test_contact_graph_connected(agg):
    a, n, _ = agg
    if n == 1:
        assert a.contacts.shape == (0, 2)
        return
    touching = _distances(a) < 1.0
    assert _connected(touching)
    # the agglomerate's own contact list (detected from overlaps) is the same graph
    listed = np.zeros_like(touching)
    listed[a.contacts[:, 0], a.contacts[:, 1]] = True
    assert np.array_equal(listed | listed.T, touching)


def test_deterministic_for_the_same_seed():
    a = ballistic_agglomerate(40, 1.0, np.random.default_rng(123))
    b = ballistic_agglomerate(40, 1.0, np.random.default_rng(123))
    c = ballistic_agglomerate(40, 1.0, np.random.default_rng(124))
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.signs, b.signs)
    assert np.array_equal(a.contacts, b.contacts)
    assert not np.array_equal(a.positions, c.positions)


def test_consumes_the_generator_deterministically():
    rng1, rng2 = np.random.default_rng(5), np.random.default_rng(5)
    first = [ballistic_agglomerate(12, 1.0, rng1) for _ in range(3)]
    second = [ballistic_agglomerate(12, 1.0, rng2) for _ in range(3)]
    for x, y in zip(first, second, strict=True):
        assert np.array_equal(x.positions, y.positions)
    assert not np.array_equal(first[0].positions, first[1].positions)


def test_zero_charge_gives_tangent_spheres():
    a = ballistic_agglomerate(20, 0.0, np.random.default_rng(3))
    d = _distances(a)
    assert np.allclose(np.where(a.signs[:, None] != a.signs, d, np.inf).min(axis=1), 1.0,
                       atol=1e-12)  # fmt: skip
    assert d.min() >= 1.0 - 1e-12


def test_accepted_by_the_collision_core():
    rng = np.random.default_rng(9)
    a, b = ballistic_agglomerate(8, 1.0, rng), ballistic_agglomerate(8, 1.0, rng)
    res = ph.collide(a, b, 1.111, rng=rng, max_steps=20)
    assert res.stats["steps"] == 20
    assert sum(f.size for f in res.fragments) == 16


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"n": 0}, "n"),
        ({"n": -3}, "n"),
        ({"n": 2.5}, "n"),
        ({"n": True}, "n"),
        ({"n": "4"}, "n"),
        ({"q": -0.1}, "q"),
        ({"q": float("nan")}, "q"),
        ({"q": float("inf")}, "q"),
        ({"q": "1"}, "q"),
        ({"q": None}, "q"),
        ({"rng": 42}, "rng"),
        ({"rng": np.random.RandomState(0)}, "rng"),
    ],
)
def test_bad_input_raises(kwargs, name):
    args = {"n": 4, "q": 1.0, "rng": np.random.default_rng(0), **kwargs}
    with pytest.raises(ValueError, match=rf"^{name} must"):
        ballistic_agglomerate(**args)


def test_numpy_integer_size_accepted():
    a = ballistic_agglomerate(np.int64(5), np.float64(1.0), np.random.default_rng(0))
    assert a.size == 5
