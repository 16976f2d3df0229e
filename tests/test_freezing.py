"""The paper's freezing approximation in paper mode (physics.md section 6)."""

from __future__ import annotations

import numpy as np
import pytest

import pyhybrid as ph

NO_FREEZING = ph.ContactParams(freezing=False)


@pytest.fixture(scope="module")
def tetramer() -> ph.Agglomerate:
    """A quiescent four-particle agglomerate out of a dimer-dimer merger."""
    res = ph.collide(
        ph.dimer(1.0), ph.dimer(1.0), 1.111, rng=np.random.default_rng(1), params=NO_FREEZING
    )
    (agg,) = res.fragments
    return agg


def test_dimers_are_too_small_to_freeze() -> None:
    res = ph.collide(ph.dimer(1.0), ph.dimer(1.0), 1.111, impact_parameter=5.0)  # a miss
    assert np.isnan(res.stats["first_contact_time"])
    assert res.stats["n_freeze"] == 0


def test_a_quiescent_distant_agglomerate_freezes_and_keeps_its_springs(tetramer) -> None:
    """Frozen, its contacts neither release nor lose spring energy (section 6): the spring
    energy is constant while it is rigid and comes back with the agglomerate."""
    res = ph.collide(
        tetramer,
        ph.monomer(1.0),
        0.3,
        impact_parameter=20.0,
        trace_every=1,
        params=ph.ContactParams(d_init_factor=40.0),
    )
    s = res.stats
    assert s["n_freeze"] >= 1
    tr = res.trace
    frozen = tr[tr.n_touching == 0]  # the tetramer's contacts are set aside while frozen
    assert len(frozen) > 100
    assert np.ptp(frozen.E_spring.to_numpy()) == 0.0
    assert s["energies_final"]["spring"] == pytest.approx(frozen.E_spring.iloc[-1], rel=1e-12)
    (agg,) = [f for f in res.fragments if f.size == 4]
    assert agg.contacts.shape[0] == tetramer.contacts.shape[0]


def test_freezing_conserves_momentum_and_angular_momentum(tetramer) -> None:
    rng = np.random.default_rng(3)
    for _ in range(3):
        res = ph.collide(tetramer, tetramer, 1.0, rng=rng)
        s = res.stats
        assert s["n_freeze"] >= 2 and s["n_unfreeze"] >= 2  # both freeze far, thaw close
        assert np.abs(s["momentum_final"] - s["momentum_initial"]).max() < 1e-12
        L0, L1 = s["angular_momentum_initial"], s["angular_momentum_final"]
        assert np.linalg.norm(L1 - L0) <= 1e-6 * max(np.linalg.norm(L0), 1.0)


def test_frozen_agglomerates_thaw_and_collide_head_on(tetramer) -> None:
    res = ph.collide(tetramer, tetramer.rotated(np.diag([1.0, -1.0, -1.0])), 1.0)
    s = res.stats
    assert s["n_unfreeze"] >= 2 and np.isfinite(s["first_contact_time"])
    ref = ph.collide(
        tetramer, tetramer.rotated(np.diag([1.0, -1.0, -1.0])), 1.0, params=NO_FREEZING
    ).stats
    # frozen during the approach, the first touch comes when it comes without freezing
    assert s["first_contact_time"] == pytest.approx(ref["first_contact_time"], abs=0.05)


def test_freezing_switch_and_size_threshold(tetramer) -> None:
    off = ph.collide(tetramer, tetramer, 1.0, rng=np.random.default_rng(4), params=NO_FREEZING)
    assert off.stats["n_freeze"] == 0
    big = ph.ContactParams(min_freeze_size=5)
    res = ph.collide(tetramer, tetramer, 1.0, rng=np.random.default_rng(4), params=big)
    assert res.stats["n_freeze"] == 0 or min(f.size for f in res.fragments) >= 5
    with pytest.raises(ValueError, match="min_freeze_size"):
        ph.ContactParams(min_freeze_size=2.5)  # type: ignore[arg-type]
