"""Fast mode's damped relaxation of separated fragments (``fast_relax_rate``, README
"Collision modes"; beyond the paper, an acceleration of the relaxation that the end rule of
physics.md section 7 waits for)."""

from __future__ import annotations

import numpy as np
import pytest

import pyhybrid as ph
from pyhybrid.aggregation import ballistic_agglomerate
from pyhybrid.core import ffi, lib, params_struct


def pair(seed: int) -> tuple[ph.Agglomerate, ph.Agglomerate]:
    rng = np.random.default_rng(seed)
    return ballistic_agglomerate(12, 1.0, rng), ballistic_agglomerate(12, 1.0, rng)


def run(seed: int, mode: str = "fast", **params: float | bool) -> ph.CollisionResult:
    """Two 12-particle ballistic agglomerates at v = 2 d/tau, traced every step.  Seed 2
    bounces into 11 + 13 particles (9856 resolved steps with the contact laws alone,
    fast_relax_rate 0, the default; 5648 with rate 1); seed 3 merges."""
    a, b = pair(seed)
    return ph.collide(a, b, 2.0, rng=np.random.default_rng(seed), mode=mode,
                      params=ph.ContactParams(**params), trace_every=1)  # type: ignore[arg-type]


def decay_rate(res: ph.CollisionResult) -> float:
    """Decay rate [1/tau] of the envelope of T_max (the largest particle kinetic energy in a
    fragment's co-moving, co-rotating frame, section 6) while the fragments are apart beyond
    the switch gap after the impact: a fit of log max(T_max) in windows of 0.25 tau."""
    tr = res.trace
    apart = tr[(tr.n_fragments >= 2) & (tr.min_gap > 2.0)
               & (tr.t > res.stats["first_contact_time"])]  # fmt: skip
    t, T = apart.t.to_numpy(), apart.T_max.to_numpy()
    window = ((t - t[0]) / 0.25).astype(int)
    keys = np.unique(window)
    assert len(keys) >= 6, "too short a relaxation to fit"
    tm = np.array([t[window == k].mean() for k in keys])
    Tm = np.array([T[window == k].max() for k in keys])
    sel = slice(1, min(len(keys) - 1, 16))
    return float(-np.polyfit(tm[sel], np.log(Tm[sel]), 1)[0])


def test_damping_adds_its_rate_to_the_decay_of_the_internal_motion() -> None:
    """Internal velocities damped at rate r make the kinetic energy in the fragments' frames
    decay faster by between r (oscillations much faster than r, whose energy is half
    potential) and 2 r (motion without a restoring force, whose kinetic energy falls as
    exp(-2 r t)).  Seen: 0.44 / tau with the contact laws alone, 2.66 and 4.85 with r = 1
    and 2: the slow swinging of loosely bound particles, close to 2 r."""
    natural = decay_rate(run(2, fast_relax_rate=0.0))
    assert 0.0 < natural < 1.0
    for r in (1.0, 2.0):
        res = run(2, fast_relax_rate=r)
        assert sorted(f.size for f in res.fragments) == [11, 13]
        # on until the fragments are quiescent: 2.0 tau at r = 1, 1.2 tau at r = 2
        assert 0.5 < r * res.stats["relax_time"] < 4.0
        extra = decay_rate(res) - natural
        assert r <= extra <= 2.3 * r, (r, extra)


def test_damping_keeps_momentum_and_angular_momentum_exactly() -> None:
    """Each fragment's internal motion carries no momentum and, with Omega = I^-1 L about its
    centre of mass (spins included), no angular momentum, so the damping keeps both to
    round-off.  Velocity Verlet conserves the angular momentum to round-off itself, so any
    error seen here would be the damping's."""
    base = run(2, fast_verlet=True, fast_relax_rate=0.0)
    res = run(2, fast_verlet=True, fast_relax_rate=2.0)
    assert res.stats["resolved_steps"] < base.stats["resolved_steps"]  # it acted
    s = res.stats
    assert np.abs(s["momentum_final"] - s["momentum_initial"]).max() < 1e-12
    L0, L1 = s["angular_momentum_initial"], s["angular_momentum_final"]
    assert np.linalg.norm(L1 - L0) <= 1e-12 * np.linalg.norm(L0)


def test_a_single_fragment_is_never_damped() -> None:
    """A merger relaxes by the contact laws alone: damping a single fragment would also
    damp a slow bounce in progress (on 40 replayed collisions of 100-270 particles it turned
    three outcomes into mergers)."""
    base, res = run(3, fast_relax_rate=0.0), run(3, fast_relax_rate=2.0)
    assert [f.size for f in base.fragments] == [24]
    assert res.stats["resolved_steps"] == base.stats["resolved_steps"]
    assert res.stats["relax_time"] == base.stats["relax_time"] == 0.0
    np.testing.assert_array_equal(res.fragments[0].velocities, base.fragments[0].velocities)


def test_paper_mode_ignores_the_damping() -> None:
    assert params_struct(ph.ContactParams(fast_relax_rate=2.0), "paper").fast_relax_rate == 0.0
    a, b = ph.dimer(1.0), ph.dimer(1.0)
    out = [ph.collide(a, b, 1.111, rng=np.random.default_rng(5), mode="paper",
                      params=ph.ContactParams(fast_relax_rate=r)) for r in (0.0, 2.0)]  # fmt: skip
    assert out[0].stats["resolved_steps"] == out[1].stats["resolved_steps"]
    for f, g in zip(out[0].fragments, out[1].fragments, strict=True):
        np.testing.assert_array_equal(f.positions, g.positions)


@pytest.mark.parametrize("bad", (-1.0, float("nan"), float("inf"), True))
def test_bad_rate_is_rejected(bad: float) -> None:
    with pytest.raises(ValueError, match="fast_relax_rate"):
        ph.ContactParams(fast_relax_rate=bad)


def test_core_rejects_a_bad_rate() -> None:
    msg = ffi.new("char[]", 256)
    for bad in (-1.0, float("nan"), float("inf")):
        p = params_struct(ph.ContactParams(), "fast")
        p.fast_relax_rate = bad
        assert lib.hyb_params_check(p, msg) == lib.HYB_ERR_INPUT
        assert "fast_relax_rate" in ffi.string(msg).decode()


def pass_by(passby: bool, **params: float | bool) -> ph.CollisionResult:
    """Seed 5's pair at v = 1 d/tau with impact parameter 6 d: a pass-by (the bodies never
    touch) whose tidal field heats both agglomerates far above the freezing temperature
    (T_max ~ 0.1 near the closest approach); 9232 resolved steps with the contact laws
    alone, 4076 with the damping (fast_relax_rate 1 unless given)."""
    params = {"fast_relax_rate": 1.0, **params}
    a, b = pair(5)
    return ph.collide(a, b, 1.0, rng=np.random.default_rng(5), impact_parameter=6.0,
                      mode="fast", params=ph.ContactParams(fast_relax_passby=passby, **params),
                      trace_every=50)  # type: ignore[arg-type]


def test_a_pass_by_is_damped_only_with_fast_relax_passby() -> None:
    """Without the flag (the default) a pass-by relaxes by the contact laws alone; with it
    the same rule as after a contact damps the heated bodies once they recede unbound beyond
    the switch gap: the same two agglomerates come out, in fewer resolved steps."""
    base, res = pass_by(False), pass_by(True)
    for r in (base, res):
        assert np.isnan(r.stats["first_contact_time"])  # never touched
        assert sorted(f.size for f in r.fragments) == [12, 12]
        assert r.trace.T_max.max() > 10 * ph.ContactParams().temperature  # tidally heated
    assert base.stats["relax_time"] == 0.0 < res.stats["relax_time"]
    assert res.stats["resolved_steps"] < 0.6 * base.stats["resolved_steps"]
    assert res.stats["recede_time"] < base.stats["recede_time"]  # quiescent sooner


def test_pass_by_damping_keeps_momentum_and_angular_momentum_exactly() -> None:
    res = pass_by(True, fast_verlet=True)
    assert res.stats["relax_time"] > 0.0
    s = res.stats
    assert np.abs(s["momentum_final"] - s["momentum_initial"]).max() < 1e-12
    L0, L1 = s["angular_momentum_initial"], s["angular_momentum_final"]
    assert np.linalg.norm(L1 - L0) <= 1e-12 * np.linalg.norm(L0)


def test_fast_relax_passby_leaves_collisions_that_touch_alone() -> None:
    """After a contact the damping acts with or without the flag: bitwise the same."""
    base = run(2, fast_relax_rate=1.0, fast_relax_passby=False)
    res = run(2, fast_relax_rate=1.0, fast_relax_passby=True)
    assert base.stats["relax_time"] > 0.0  # the damping acted
    assert res.stats["resolved_steps"] == base.stats["resolved_steps"]
    for f, g in zip(base.fragments, res.fragments, strict=True):
        np.testing.assert_array_equal(f.velocities, g.velocities)


def test_bad_passby_flag_is_rejected() -> None:
    with pytest.raises(ValueError, match="fast_relax_passby"):
        ph.ContactParams(fast_relax_passby=1)  # type: ignore[arg-type]
    msg = ffi.new("char[]", 256)
    p = params_struct(ph.ContactParams(), "fast")
    p.fast_relax_passby = 2
    assert lib.hyb_params_check(p, msg) == lib.HYB_ERR_INPUT
    assert "fast_relax_passby" in ffi.string(msg).decode()
