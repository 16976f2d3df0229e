"""Reduced equivalence study of the collision modes (the full one is bench/equivalence.py):
on collisions drawn like a growing population draws them, paper mode with and without
freezing and fast mode give outcome distributions that two-sample tests do not tell apart."""

from __future__ import annotations

import numpy as np
import pytest

import pyhybrid as ph
from pyhybrid.validation import compare, grow_library


@pytest.fixture(scope="module")
def comparison():
    rng = np.random.default_rng(7)
    library = grow_library(rng, max_size=10, n_seed=20)
    modes = {
        "paper": ("paper", ph.ContactParams()),
        "no_freezing": ("paper", ph.ContactParams(freezing=False)),
        # fast mode soft within the paper's freezing window, with the paper's step rule
        "fast": ("fast", ph.ContactParams(fast_paper_thaw=True, dt_normal_speed=False)),
        "fast_normal_dt": ("fast", ph.ContactParams(fast_paper_thaw=True, dt_normal_speed=True)),
    }
    return compare(library, 24, rng, modes)


@pytest.mark.parametrize("other", ["no_freezing", "fast", "fast_normal_dt"])
@pytest.mark.parametrize("which", ["all", "contact"])
def test_outcome_distributions_are_indistinguishable(comparison, other: str, which: str) -> None:
    t = comparison.tests("paper", other, which)
    assert t["agreement"] >= 0.75  # identical fragment sizes, collision by collision
    for key in ("n_fragments_ks_p", "largest_ks_p", "energy_dissipated_ks_p"):
        assert t[key] > 0.05, key


def test_pass_bys_are_the_same_draws_in_every_mode(comparison) -> None:
    # whether the bodies touch at all is decided by the orbit, which all modes share
    for other in ("no_freezing", "fast", "fast_normal_dt"):
        assert comparison.contact_agreement("paper", other) >= 0.9
    n = len(comparison.sizes)
    hits = comparison.subset("paper", "fast", "contact").sum()
    misses = comparison.subset("paper", "fast", "no_contact").sum()
    assert 0 < hits < n and 0 < misses < n and hits + misses <= n
    # a pass-by leaves the two bodies as they were
    for k in np.flatnonzero(comparison.subset("paper", "fast", "no_contact")):
        assert sorted(comparison.sizes[k], reverse=True) == comparison.outcomes["paper"][k]


def test_subsets_and_small_samples() -> None:
    from pyhybrid.validation import Comparison

    c = Comparison(("a", "b"))
    c.add("a", [3], 1.0, 0.1, 10, touched=True)
    c.add("b", [3], 1.1, 0.1, 10, touched=True)
    c.add("a", [2, 1], 0.0, 0.1, 10, touched=False)
    c.add("b", [2, 1], 0.0, 0.1, 10, touched=True)
    assert c.subset("a", "b", "contact").tolist() == [True, False]
    assert c.subset("a", "b", "no_contact").tolist() == [False, False]
    assert c.contact_agreement("a", "b") == 0.5
    t = c.tests("a", "b", "contact")
    assert t["collisions"] == 1 and np.isnan(t["energy_dissipated_ks_p"])
    c.add("a", [3], 0.5, 0.1, 10, touched=True)
    c.add("b", [3], 0.7, 0.1, 10, touched=True)
    assert set(c.tests("a", "b", "contact")) == set(t)  # same keys, NaN or not
    with pytest.raises(ValueError, match="which"):
        c.subset("a", "b", "hits")


def test_the_sample_spans_sizes_and_outcomes(comparison) -> None:
    sizes = np.array(comparison.sizes)
    assert sizes.max() >= 6 and sizes.min() == 2
    n_frag = comparison.n_fragments("paper")
    assert (n_frag == 1).any() and (n_frag > 1).any()  # mergers and bounces or misses


def test_compare_pairs_runs_the_given_pairs_with_their_own_seeds() -> None:
    """compare_pairs (bench/equivalence.py --population): the given pairs in every mode,
    collision c seeded (seed, c) in every mode, so a mode listed twice agrees exactly and a
    pair that cannot collide (a like-charged monomer pair far below its barrier) is left out."""
    from pyhybrid.validation import compare_pairs

    aggs = [ph.dimer(1.0), ph.dimer(1.0), ph.monomer(1.0), ph.monomer(1.0)]
    pairs = [(0, 1, 1.111), (2, 3, 1e-3), (0, 2, 1.2)]
    modes = {"paper": ("paper", ph.ContactParams()), "again": ("paper", ph.ContactParams()),
             "fast": ("fast", ph.ContactParams())}  # fmt: skip
    seen: list[int] = []
    cmp = compare_pairs(aggs, pairs, modes, seed=3, progress=seen.append)
    assert seen == [1, 2, 3]
    assert cmp.sizes == [(2, 2), (2, 1)]
    assert cmp.outcomes["paper"] == cmp.outcomes["again"]
    assert cmp.dissipated["paper"] == cmp.dissipated["again"]
    # the seed of collision c is (seed, c): the same as a lone run of that pair
    lone = ph.collide(aggs[0], aggs[2], 1.2, rng=np.random.default_rng([3, 2]), mode="fast")
    assert cmp.outcomes["fast"][1] == sorted((f.size for f in lone.fragments), reverse=True)
