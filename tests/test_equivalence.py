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
        "fast": ("fast", ph.ContactParams()),
    }
    return compare(library, 24, rng, modes)


@pytest.mark.parametrize("other", ["no_freezing", "fast"])
def test_outcome_distributions_are_indistinguishable(comparison, other: str) -> None:
    t = comparison.tests("paper", other)
    assert t["agreement"] >= 0.75  # identical fragment sizes, collision by collision
    for key in ("n_fragments_ks_p", "largest_ks_p", "energy_dissipated_ks_p"):
        assert t[key] > 0.05, key


def test_the_sample_spans_sizes_and_outcomes(comparison) -> None:
    sizes = np.array(comparison.sizes)
    assert sizes.max() >= 6 and sizes.min() == 2
    n_frag = comparison.n_fragments("paper")
    assert (n_frag == 1).any() and (n_frag > 1).any()  # mergers and bounces or misses
