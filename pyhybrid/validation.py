"""Statistical comparison of collision modes on collisions drawn like a growing population
draws them (architecture.md "Collision phases": the fast mode's equivalence with the paper
mode is shown statistically; physics.md sections 6-8).

Used by ``bench/equivalence.py`` (the full study) and by the test suite (a reduced one).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import stats

from .agglomerate import Agglomerate, dimer
from .collision import collide
from .errors import NoCollision
from .kinetics import GasParams, relative_velocity
from .kmc import Props
from .params import ContactParams


def pair_speed(
    a: Agglomerate, b: Agglomerate, gas: GasParams | None = None, model: str = "oc07_intermediate"
) -> float:
    """Free relative speed of a pair as the KMC draws it (physics.md section 8) [d/tau]."""
    st = Props.of([a, b], gas or GasParams()).st
    return float(relative_velocity(st[0], st[1], gas, model))


def grow_library(
    rng: np.random.Generator,
    max_size: int,
    q: float = 1.0,
    params: ContactParams | None = None,
    n_seed: int = 40,
    max_collisions: int = 2000,
) -> list[Agglomerate]:
    """Quiescent agglomerates from dimers up to ``max_size`` particles, grown by DEM
    collisions (fast mode) of random library members; every fragment joins the library."""
    library = [dimer(q) for _ in range(n_seed)]
    for _ in range(max_collisions):
        if max(x.size for x in library) >= max_size:
            break
        # prefer larger members so that growth reaches max_size in a few hundred collisions
        w = np.array([x.size for x in library], float) ** 1.5
        i, j = rng.choice(len(library), size=2, replace=False, p=w / w.sum())
        a, b = library[i], library[j]
        if a.size + b.size > 2 * max_size:
            continue
        try:
            res = collide(a, b, pair_speed(a, b), rng=rng, params=params, mode="fast")
        except NoCollision:
            continue
        library.extend(f for f in res.fragments if f.size <= max_size)
    return library


_TEST_KEYS = (
    "n_fragments_ks_p",
    "n_fragments_mw_p",
    "largest_ks_p",
    "largest_mw_p",
    "energy_dissipated_ks_p",
    "energy_dissipated_mean_a",
    "energy_dissipated_mean_diff",
    "energy_dissipated_rel_diff",
    "energy_dissipated_wilcoxon_p",
    "agreement",
)


@dataclass
class Comparison:
    """Outcomes of the same collisions (same b, orientations) in several modes."""

    modes: tuple[str, ...]
    sizes: list[tuple[int, int]] = field(default_factory=list)
    outcomes: dict[str, list[list[int]]] = field(default_factory=dict)
    dissipated: dict[str, list[float]] = field(default_factory=dict)
    wall: dict[str, list[float]] = field(default_factory=dict)
    steps: dict[str, list[int]] = field(default_factory=dict)
    touched: dict[str, list[bool]] = field(default_factory=dict)

    def add(
        self,
        mode: str,
        sizes: list[int],
        dissipated: float,
        wall: float,
        steps: int,
        touched: bool = True,
    ) -> None:
        """Record one collision of ``mode``; ``touched``: the two bodies came into contact."""
        self.outcomes.setdefault(mode, []).append(sorted(sizes, reverse=True))
        self.dissipated.setdefault(mode, []).append(dissipated)
        self.wall.setdefault(mode, []).append(wall)
        self.steps.setdefault(mode, []).append(steps)
        self.touched.setdefault(mode, []).append(touched)

    def subset(self, a: str, b: str, which: str) -> np.ndarray:
        """Mask of the collisions in ``which``: "all", "contact" (the bodies touched in both
        modes) or "no_contact" (they touched in neither: the draws that pass by)."""
        ta, tb = np.array(self.touched[a], bool), np.array(self.touched[b], bool)
        masks = {"all": np.ones(ta.size, bool), "contact": ta & tb, "no_contact": ~ta & ~tb}
        if which not in masks:
            raise ValueError(f"which must be one of {tuple(masks)}, got {which!r}")
        return masks[which]

    def n_fragments(self, mode: str) -> np.ndarray:
        return np.array([len(o) for o in self.outcomes[mode]])

    def largest(self, mode: str) -> np.ndarray:
        return np.array([o[0] for o in self.outcomes[mode]])

    def agreement(self, a: str, b: str, which: str = "all") -> float:
        """Fraction of the collisions of ``which`` (see ``subset``) with identical fragment
        sizes in modes a and b."""
        same = [x == y for x, y in zip(self.outcomes[a], self.outcomes[b], strict=True)]
        return float(np.mean(np.array(same)[self.subset(a, b, which)]))

    def tests(self, a: str, b: str, which: str = "all") -> dict[str, float]:
        """Two-sample p-values (Kolmogorov-Smirnov; Mann-Whitney for the discrete counts)
        of the fragment number, the largest fragment mass and the energy dissipated, the
        paired Wilcoxon p-value of the energy dissipated and the agreement rate, on the
        collisions of ``which`` (see ``subset``); NaN where fewer than 2 collisions."""
        sel = self.subset(a, b, which)
        out: dict[str, float] = {"collisions": float(sel.sum())}
        if sel.sum() < 2:
            return out | dict.fromkeys(_TEST_KEYS, math.nan)
        for name, get in (("n_fragments", self.n_fragments), ("largest", self.largest)):
            x, y = get(a)[sel], get(b)[sel]
            out[f"{name}_ks_p"] = float(stats.ks_2samp(x, y).pvalue)
            out[f"{name}_mw_p"] = (
                1.0
                if np.array_equal(np.sort(x), np.sort(y))
                else float(stats.mannwhitneyu(x, y).pvalue)
            )
        da, db = np.array(self.dissipated[a])[sel], np.array(self.dissipated[b])[sel]
        out["energy_dissipated_ks_p"] = float(stats.ks_2samp(da, db).pvalue)
        out["energy_dissipated_mean_a"] = float(np.mean(da))
        out["energy_dissipated_mean_diff"] = float(np.mean(db - da))
        out["energy_dissipated_rel_diff"] = float(np.mean(db - da) / np.mean(np.abs(da)))
        out["energy_dissipated_wilcoxon_p"] = (
            1.0 if np.array_equal(da, db) else float(stats.wilcoxon(da, db).pvalue)
        )
        out["agreement"] = self.agreement(a, b, which)
        return out

    def contact_agreement(self, a: str, b: str) -> float:
        """Fraction of collisions in which the bodies touched in both modes or in neither."""
        return float(np.mean(np.equal(self.touched[a], self.touched[b])))

    def wall_ratios(
        self, a: str, b: str, edges: Sequence[int], which: str = "all"
    ) -> list[dict[str, Any]]:
        """Wall-time ratio a/b per class of total particle number (lower edges), on the
        collisions of ``which`` (see ``subset``)."""
        n = np.array([x + y for x, y in self.sizes])
        wa, wb = np.array(self.wall[a]), np.array(self.wall[b])
        mask = self.subset(a, b, which)
        rows = []
        for lo, hi in zip(edges, list(edges[1:]) + [np.inf], strict=True):
            sel = (n >= lo) & (n < hi) & mask
            if sel.any():
                rows.append(
                    {
                        "N_from": int(lo),
                        "N_to": float(hi),
                        "collisions": int(sel.sum()),
                        "wall_a_s": float(wa[sel].sum()),
                        "wall_b_s": float(wb[sel].sum()),
                        "ratio": float(wa[sel].sum() / wb[sel].sum()),
                    }
                )
        return rows


ModeSpec = dict[str, tuple[str, ContactParams]]


def _collide_in_every_mode(cmp: Comparison, a: Agglomerate, b: Agglomerate, v: float,
                           seed: int | Sequence[int], modes: ModeSpec) -> bool:  # fmt: skip
    """One collision in every mode of ``modes``, each with a generator seeded ``seed`` (the
    same impact parameter and orientations); False if the pair cannot collide."""
    results = {}
    try:
        for name, (mode, params) in modes.items():
            t0 = time.perf_counter()
            r = collide(a, b, v, rng=np.random.default_rng(seed), mode=mode, params=params)
            results[name] = (r, time.perf_counter() - t0)
    except NoCollision:
        return False
    cmp.sizes.append((a.size, b.size))
    for name, (r, wall) in results.items():
        cmp.add(
            name,
            [f.size for f in r.fragments],
            r.stats["energy_dissipated"],
            wall,
            r.stats["steps"] + r.stats["rigid_steps"],
            not math.isnan(r.stats["first_contact_time"]),
        )
    return True


def compare(
    library: Sequence[Agglomerate],
    n: int,
    rng: np.random.Generator,
    modes: ModeSpec,
    progress: Callable[[int], None] | None = None,
) -> Comparison:
    """Run ``n`` collisions of random library pairs in every mode of ``modes``
    (name -> (collide mode, params)); each collision uses the same seed in every mode, so
    the same impact parameter and orientations."""
    cmp = Comparison(tuple(modes))
    done = 0
    while done < n:
        i, j = rng.choice(len(library), size=2, replace=False)
        a, b = library[i], library[j]
        seed = int(rng.integers(2**63))
        if not _collide_in_every_mode(cmp, a, b, pair_speed(a, b), seed, modes):
            continue
        done += 1
        if progress:
            progress(done)
    return cmp


def compare_pairs(
    aggs: Sequence[Agglomerate],
    pairs: Sequence[tuple[int, int, float]],
    modes: ModeSpec,
    seed: int,
    progress: Callable[[int], None] | None = None,
) -> Comparison:
    """Run the given collisions (i, j, v [d/tau]) between ``aggs`` in every mode of
    ``modes``, for instance pairs drawn by KMC rate from a grown population; collision c
    uses the generator seeded (seed, c) in every mode.  Pairs that cannot collide are
    left out."""
    cmp = Comparison(tuple(modes))
    for c, (i, j, v) in enumerate(pairs):
        _collide_in_every_mode(cmp, aggs[i], aggs[j], v, [seed, c], modes)
        if progress:
            progress(c + 1)
    return cmp
