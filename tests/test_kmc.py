"""Tests of the KMC population stepper (physics.md sections 8 and 10).

References are independent of the implementation: the exact results of the constant-kernel
coalescence process (physics.md section 10) and the Smoluchowski constant-kernel solution,
brute-force recomputation of all rates, exact invariants of topping up, and the rate figure
quoted in physics.md section 8.
"""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest

import pyhybrid as ph
from pyhybrid.kinetics import GasParams, representative_volume
from pyhybrid.kmc import (
    YEAR_TAU,
    ConstantKernel,
    MergeBackend,
    Outcome,
    PhysicalKernel,
    Population,
    Props,
    merge_agglomerates,
    population_rng,
)

# --------------------------------------------------------------------------------------------
# (a) constant kernel + perfect merging against the analytic solution (physics.md section 10)
# --------------------------------------------------------------------------------------------

N0 = 200  # initial dimers
SEEDS = 40
VOLUME = representative_volume(2 * N0)
#: K chosen so that tau_S = K n0 t / (2 V) equals t in years
K = 2.0 * VOLUME / (N0 * YEAR_TAU)
N_MIN = 40
HIT = (150, 100, 60, N_MIN)  # agglomerate numbers whose hitting times are tested
TIMES_YR = (0.5, 1.5, 3.0)  # fixed times for the mean size and the size distribution
Z_MAX = 4.0  # |z| bound: a 4-sigma deviation has probability 6e-5 per comparison


def _coalescence_runs() -> list[Population]:
    runs = []
    for seed in range(SEEDS):
        pop = Population.initial(N0, 1.0, rng=population_rng(seed, 1.0, 0),
                                 kernel=ConstantKernel(K), backend=MergeBackend(),
                                 top_up=False,
                                 output_times_tau=[t * YEAR_TAU for t in TIMES_YR])  # fmt: skip
        while pop.n_agglomerates > N_MIN:
            assert pop.step(math.inf)
        pop.run(TIMES_YR[-1] * YEAR_TAU)  # until the last snapshot, if not reached yet
        runs.append(pop)
    return runs


@pytest.fixture(scope="module")
def coalescence() -> list[Population]:
    runs = _coalescence_runs()
    assert all(len(p.snapshots) == len(TIMES_YR) for p in runs), "runs too short"
    return runs


def test_constant_kernel_hitting_times(coalescence):
    """Time from n0 to n agglomerates: a sum of independent exponential waiting times with
    rates K m (m - 1) / (2 V); mean (2V/K)(1/n - 1/n0) exactly (physics.md section 10)."""
    for n in HIT:
        t = np.array([p.events.columns["time_tau"][N0 - n - 1] for p in coalescence])
        assert all(p.events.columns["n_agglomerates"][N0 - n - 1] == n for p in coalescence)
        m = np.arange(n + 1, N0 + 1)
        lam = K * m * (m - 1) / (2 * VOLUME)
        mean, var = (2 * VOLUME / K) * (1 / n - 1 / N0), np.sum(1 / lam**2)
        assert mean == pytest.approx(np.sum(1 / lam), rel=1e-12)
        z = (t.mean() - mean) / math.sqrt(var / SEEDS)
        assert abs(z) < Z_MAX, f"n = {n}: mean hitting time off by {z:.2f} sigma"


def test_constant_kernel_mean_size(coalescence):
    """Smoluchowski: <M>(t) = M_0 (1 + tau_S), tau_S = K n0 t / (2V).  For the stochastic
    process this holds exactly in expectation: d E[1/N_A]/dt = K/(2V), since each pair
    merges at rate K/V and changes 1/N_A by 1/(N_A (N_A - 1))."""
    for k, t_yr in enumerate(TIMES_YR):
        m = np.array([2.0 * N0 / p.snapshots[k][1].size for p in coalescence])
        expected = 2.0 * (1.0 + K * N0 * t_yr * YEAR_TAU / (2 * VOLUME))
        z = (m.mean() - expected) / (m.std(ddof=1) / math.sqrt(SEEDS))
        assert abs(z) < Z_MAX, f"t = {t_yr} yr: <M> = {m.mean():.3f}, {z:.2f} sigma off"


def test_constant_kernel_size_distribution(coalescence):
    """Number of agglomerates of k dimers: n_k(t) = n0 (1 + tau_S)^-2 (tau_S/(1 + tau_S))^(k-1)
    (Smoluchowski, constant kernel, monodisperse start), compared bin by bin, with the
    standard error from the spread over the populations."""
    for k_t, t_yr in enumerate(TIMES_YR):
        tau = K * N0 * t_yr * YEAR_TAU / (2 * VOLUME)
        k = np.arange(1, N0 + 1)
        expected = N0 * (1 + tau) ** -2 * (tau / (1 + tau)) ** (k - 1)
        use = expected >= 3.0  # bins with enough counts; the rest is one tail bin
        kmax = int(k[use][-1])
        counts = np.array([np.bincount(p.snapshots[k_t][1] // 2, minlength=N0 + 1)[1:]
                           for p in coalescence])  # fmt: skip
        assert np.all(counts.sum(axis=1) == [p.snapshots[k_t][1].size for p in coalescence])
        obs = np.column_stack([counts[:, :kmax], counts[:, kmax:].sum(axis=1)])
        exp = np.append(expected[:kmax], expected[kmax:].sum())
        se = obs.std(axis=0, ddof=1) / math.sqrt(SEEDS)
        z = (obs.mean(axis=0) - exp) / se
        assert np.all(np.abs(z) < Z_MAX), f"t = {t_yr} yr: z = {np.round(z, 2)}"


def test_constant_kernel_snapshot_matches_event_replay(coalescence, tmp_path):
    """The size lists at the output times equal the event-table replay of the file."""
    cfg = ph.KMCConfig(backend="merge", kernel="constant", constant_kernel=K, n_dimers=N0,
                       t_end_yr=TIMES_YR[-1], output_times_yr=list(TIMES_YR), top_up=False,
                       charges=[1.0], populations=1, seed=0,
                       checkpoint_every_collisions=0)  # fmt: skip
    pop = ph.evolve(cfg, 1.0, 0, tmp_path / "p.h5")
    rec = ph.read_population(tmp_path / "p.h5")
    for (t, sizes), t_yr in zip(pop.snapshots, rec.snapshot_times_yr, strict=True):
        assert t / YEAR_TAU == t_yr
        assert np.array_equal(np.sort(sizes), rec.sizes_at(t_yr))
    ref = coalescence[0]  # same seed through the Population API directly
    assert np.array_equal(ref.snapshots[-1][1], pop.snapshots[-1][1])


# --------------------------------------------------------------------------------------------
# (b) incremental rates equal a brute-force recomputation after every event
# --------------------------------------------------------------------------------------------


class ShatterBackend:
    """Test backend: merges, bounces, pulverises into monomers (unless ``pulverise`` is
    False), or refuses (NoCollision), at random, so that every way of replacing the parents
    is exercised."""

    name = "shatter"

    def __init__(self, pulverise: bool = True) -> None:
        self.pulverise = pulverise

    def __call__(self, a, b, v, rng):
        u = rng.random()
        if u < 0.4:
            return Outcome([merge_agglomerates(a, b, rng)], {})
        if u < 0.6:
            return Outcome([a.rotated(ph.random_rotation(rng)), b], {})
        if u < 0.9 and self.pulverise:
            monomers = [ph.Agglomerate(x.positions[k:k + 1], x.signs[k:k + 1], x.q)
                        for x in (a, b) for k in range(x.size)]  # fmt: skip
            return Outcome(monomers, {})
        raise ph.NoCollision("refused by the test backend")


def _check_rates(pop: Population) -> None:
    r = pop.rates
    assert np.array_equal(r, r.T) and np.all(np.diag(r) == 0)
    np.testing.assert_allclose(r, pop.brute_force_rates(), rtol=1e-12, atol=0)
    fresh = Props.of(pop.agglomerates, pop.gas)
    for name in Props.NAMES:
        np.testing.assert_allclose(getattr(pop._props, name), getattr(fresh, name), rtol=1e-13)
    assert pop.volume == representative_volume(pop.n_particles, pop.gas)
    assert sum(a.size for a in pop.agglomerates) == pop.n_particles


@pytest.mark.parametrize("model", ["oc07_intermediate", "oc07_full"])
def test_incremental_rates_equal_brute_force(model):
    full = model == "oc07_full"
    # oc07_full: monomers of opposite sign have v_ij = 0 and an infinite rate (next test)
    pop = Population.initial(30, 1.0, rng=population_rng(3, 1.0, 0),
                             kernel=PhysicalKernel(GasParams(), model),
                             backend=ShatterBackend(pulverise=not full))  # fmt: skip
    if full:  # identical dimers do not move relative to each other: start polydisperse
        aggs = pop.agglomerates
        pop = Population(aggs[:10] + [merge_agglomerates(aggs[10], aggs[11], pop.rng)],
                         rng=pop.rng, kernel=pop.kernel, backend=pop.backend)  # fmt: skip
    _check_rates(pop)
    kinds = set()
    # merging only, topping up doubles N every few events: keep that run short
    for _ in range(40 if full else 150):
        if not pop.step(math.inf):
            break
        _check_rates(pop)
        kinds.add((pop.events.columns["status"][-1], min(pop.events.columns["n_outcome"][-1], 3)))
    paths = {(0, 1), (0, 2), (1, 2)} | (set() if full else {(0, 3)})
    assert paths <= kinds, kinds  # every way of replacing the parents was taken
    if full:
        assert pop.n_top_ups >= 1


def test_infinite_rate_is_an_error():
    plus, minus = ph.monomer(1.0, +1), ph.monomer(1.0, -1)
    with pytest.raises(ph.KMCError, match="infinite"):
        Population(
            [plus, minus, ph.dimer(1.0)],
            rng=population_rng(1, 1.0, 0),
            kernel=PhysicalKernel(model="oc07_full"),
            backend=MergeBackend(),
        )


def test_incremental_rates_dem_backend():
    cfg = ph.KMCConfig(n_dimers=8, t_end_yr=3.0, charges=[1.0], populations=1)
    pop = Population.initial(8, 1.0, rng=population_rng(5, 1.0, 0), kernel=PhysicalKernel(),
                             backend=ph.kmc.make_backend(cfg))  # fmt: skip
    for _ in range(6):
        assert pop.step(math.inf)
        _check_rates(pop)


# --------------------------------------------------------------------------------------------
# (c) topping up
# --------------------------------------------------------------------------------------------


def _normalised_histogram(sizes: np.ndarray) -> np.ndarray:
    return np.bincount(sizes) / sizes.size


def test_topping_up_keeps_shape_and_mass():
    pop = Population.initial(40, 1.0, rng=population_rng(7, 1.0, 0), kernel=PhysicalKernel(),
                             backend=ShatterBackend(), top_up=False)  # fmt: skip
    for _ in range(25):
        pop.step(math.inf)
    sizes, n, v, gamma = pop.sizes, pop.n_particles, pop.volume, pop.total_rate()
    assert len(set(sizes.tolist())) > 2, "want a polydisperse population"
    pop.duplicate()
    assert np.array_equal(_normalised_histogram(pop.sizes), _normalised_histogram(sizes))
    assert pop.n_particles == 2 * n == int(pop.sizes.sum())
    assert pop.volume == 2 * v and pop.n_agglomerates == 2 * sizes.size
    _check_rates(pop)
    # each copy pair is a valid pair; identical copies have the same rates to everyone else
    r, m = pop.rates, sizes.size
    np.testing.assert_allclose(r[:m, :m], r[m:, m:], rtol=1e-13)
    neutral = np.array([a.charge == 0 for a in pop.agglomerates[:m]])
    assert neutral.any() and np.all(r[np.arange(m), np.arange(m) + m][neutral] > 0)
    # V doubles, so every old pair rate halves; there are four copies of each old pair plus
    # the m agglomerate-copy pairs: Gamma' = 2 Gamma + sum of the copy-pair rates
    copies = r[np.arange(m), np.arange(m) + m].sum()
    assert pop.total_rate() == pytest.approx(2 * gamma + copies, rel=1e-12)


def test_topping_up_in_a_run():
    pop = Population.initial(20, 1.0, rng=population_rng(8, 1.0, 0), kernel=PhysicalKernel(),
                             backend=MergeBackend())  # fmt: skip
    before = pop.sizes
    for _ in range(40):
        prev_sizes, prev_n = pop.sizes, pop.n_particles
        pop.step(math.inf)
        assert pop.n_agglomerates > pop.n_init // 2
        topped = pop.events.columns["topped_up"][-1]
        if topped:
            i, j = pop.events.columns["i"][-1], pop.events.columns["j"][-1]
            after_merge = np.append(np.delete(prev_sizes, [i, j]), prev_sizes[i] + prev_sizes[j])
            assert np.array_equal(np.sort(pop.sizes),
                                  np.sort(np.tile(after_merge, 2**topped)))  # fmt: skip
            assert pop.n_particles == prev_n * 2**topped
    assert pop.n_top_ups >= 2
    assert pop.n_particles == before.sum() * 2**pop.n_top_ups


# --------------------------------------------------------------------------------------------
# (g) kinetics sanity (physics.md section 8)
# --------------------------------------------------------------------------------------------


def test_initial_rate_is_178_per_year():
    pop = Population.initial(500, 1.0, rng=population_rng(1, 1.0, 0), kernel=PhysicalKernel(),
                             backend=MergeBackend())  # fmt: skip
    per_year = pop.total_rate() * YEAR_TAU
    assert per_year == pytest.approx(178, abs=1.0)
    # by hand: two dimers, v = 1.111 d/tau, sigma = pi (2 rho)^2, V = beta N / rho_g
    d = ph.dimer(1.0)
    hand = 500 * 499 / 2 * 1.1111 * math.pi * (2 * d.extent) ** 2 / (100 * 1000 / 7.69e-10)
    assert per_year == pytest.approx(hand * YEAR_TAU, rel=1e-3)


def test_zero_rate_population_stays(caplog):
    pop = Population.initial(20, 1.0, rng=population_rng(1, 1.0, 0),
                             kernel=PhysicalKernel(model="oc07_full"), backend=MergeBackend(),
                             output_times_tau=[0.0, YEAR_TAU])  # fmt: skip
    assert pop.total_rate() == 0.0  # identical dimers: v_ij = 0 in the tightly coupled regime
    with caplog.at_level(logging.WARNING, logger="pyhybrid.kmc"):
        pop.run(2 * YEAR_TAU)
    assert "rate is zero" in caplog.text
    assert pop.time == 2 * YEAR_TAU and len(pop.events) == 0 and pop.gamma_zero_time == 0.0
    assert [s.tolist() for _, s in pop.snapshots] == [[2] * 20, [2] * 20]


# --------------------------------------------------------------------------------------------
# backends, determinism and the result file
# --------------------------------------------------------------------------------------------


def test_merge_agglomerates_touch_without_overlap():
    rng = np.random.default_rng(4)
    a = ph.dimer(1.0)
    for _ in range(20):
        a = merge_agglomerates(a, ph.dimer(1.0).rotated(ph.random_rotation(rng)), rng)
    pos = a.positions
    d = np.linalg.norm(pos[:, None] - pos[None, :], axis=-1)[np.triu_indices(a.size, 1)]
    assert a.size == 42 and d.min() > 1 - 1e-3
    assert a.contacts.shape[0] == 21 + 20  # 21 dimer bonds + one new contact per merger
    # the contact graph is connected
    seen, todo = {0}, [0]
    while todo:
        k = todo.pop()
        for x, y in a.contacts:
            for p, r in ((x, y), (y, x)):
                if p == k and r not in seen:
                    seen.add(r)
                    todo.append(r)
    assert len(seen) == a.size


def test_no_collision_is_a_non_event(caplog):
    class Refuse:
        name = "refuse"

        def __call__(self, a, b, v, rng):
            raise ph.NoCollision("Coulomb barrier")

    pop = Population.initial(10, 1.0, rng=population_rng(1, 1.0, 0), kernel=PhysicalKernel(),
                             backend=Refuse())  # fmt: skip
    sizes, rates = pop.sizes, pop.rates
    with caplog.at_level(logging.INFO, logger="pyhybrid.kmc"):
        for _ in range(5):
            assert pop.step(math.inf)
    assert "no collision" in caplog.text
    assert set(pop.events.columns["status"]) == {1}
    assert np.array_equal(pop.sizes, sizes) and np.array_equal(pop.rates, rates)


def test_same_seed_same_result_other_index_differs():
    cfg = ph.KMCConfig(backend="merge", n_dimers=30, t_end_yr=5.0, charges=[1.0], populations=2)
    a, b, c = (ph.evolve(cfg, 1.0, i) for i in (0, 0, 1))
    for name in ("time_tau", "i", "j", "size_i", "size_j", "rate_total"):
        assert a.events.columns[name] == b.events.columns[name]
    assert a.events.columns["time_tau"] != c.events.columns["time_tau"]


def test_result_file_round_trip(tmp_path):
    cfg = ph.KMCConfig(backend="merge", n_dimers=24, t_end_yr=6.0, charges=[0.9, 1.1],
                       populations=1, output_times_yr=3, seed=11)  # fmt: skip
    pop = ph.evolve(cfg, 1.1, 0, tmp_path / "q~1.1" / "pop~0.h5")
    rec = ph.read_population(tmp_path / "q~1.1" / "pop~0.h5")
    assert not list((tmp_path / "q~1.1").glob("*.tmp")) and not list(
        (tmp_path / "q~1.1").glob("*.ckpt")
    )
    a = rec.attrs
    assert (a["seed"], a["charge"], a["population"]) == (11, 1.1, 0)
    assert a["seed_entropy"] == [11, 1100, 0]
    assert a["package_version"] == ph.__version__ and a["core_build_hash"] == ph.core_build_hash()
    assert ph.config.parse_config(rec.config) == cfg
    assert a["n_events"] == len(rec.events) == len(pop.events) and a["time_yr"] == 6.0
    ev = rec.events
    assert np.all(np.diff(ev.time_tau) > 0) and np.allclose(ev.time_yr * YEAR_TAU, ev.time_tau)
    for o, si, sj in zip(ev.outcome_sizes, ev.size_i, ev.size_j, strict=True):
        assert int(o.sum()) == si + sj
    assert rec.sizes_at(0.0).tolist() == [2] * 24
    final = rec.final_state()
    assert np.array_equal(np.sort([f.size for f in final]), rec.sizes_at(6.0))
    for x, y in zip(final, pop.agglomerates, strict=True):
        for name in ("positions", "velocities", "angular_velocities", "signs", "contacts",
                     "springs"):  # fmt: skip
            assert np.array_equal(getattr(x, name), getattr(y, name))
        assert x.q == y.q == 1.1
    with pytest.raises(ValueError, match="t_yr must be in"):
        rec.sizes_at(7.0)
