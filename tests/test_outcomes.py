"""Outcome classes of collision events (pyhybrid.outcomes, README "Outcome classes"): the
classifier on hand-made size lists and against an independent reference, a test backend that
produces every class through a population run, its file and a checkpoint resume, reading a
file of format version 1, and the touched flag of the collision core."""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pyhybrid as ph
from pyhybrid import outcomes as oc
from pyhybrid.io import FORMAT_VERSION, WALL_CLOCK_COLUMNS
from pyhybrid.kmc import (
    ConstantKernel,
    Outcome,
    Population,
    checkpoint_path,
    merge_agglomerates,
    population_rng,
)

S, B, T, E, F, X, U = (oc.STICKING, oc.BOUNCING, oc.MASS_TRANSFER, oc.EROSION,
                       oc.FRAGMENTATION, oc.MISS, oc.UNKNOWN)  # fmt: skip


# --------------------------------------------------------------------------------------------
# the classifier on hand-made size lists
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("si, sj, products, touched, status, want", [
    (2, 2, [4], 1, 0, S),
    (2, 2, [4], -1, 0, S),               # a merger needs a contact: no flag needed
    (5, 3, [3, 5], 1, 0, B),             # the same two sizes back, in any order
    (1, 1, [1, 1], 1, 0, B),
    (10, 10, [10, 10], 1, 0, B),
    (5, 3, [5, 3], 0, 0, X),             # never touched
    (5, 3, [5, 3], -1, 0, U),            # a miss or a bounce
    (5, 3, [5, 3], -1, 1, X),            # NoCollision
    (5, 3, [8], 0, 0, X),                # no contact is a miss whatever the sizes
    (10, 4, [12, 2], 1, 0, T),
    (4, 10, [12, 2], 1, 0, T),           # parents in any order
    (10, 4, [11, 1, 1, 1], 1, 0, T),
    (2, 2, [3, 1], 1, 0, T),
    (100, 50, [90, 60], 1, 0, E),        # exactly 10 % lost: still erosion
    (100, 50, [89, 61], 1, 0, F),        # 11 %
    (100, 50, [95, 55], 1, 0, E),
    (100, 50, [100, 49, 1], 1, 0, E),    # chipped, the larger intact
    (100, 50, [99, 50, 1], -1, 0, E),
    (10, 3, [9, 4], 1, 0, E),            # one of ten
    (9, 3, [8, 4], 1, 0, F),             # one of nine is more than 10 %
    (2, 2, [2, 1, 1], 1, 0, E),
    (2, 2, [1, 1, 1, 1], 1, 0, F),
    (50, 50, [25, 25, 25, 25], 1, 0, F),
    (3, 1, [2, 1, 1], 1, 0, F),          # 2 < 0.9 * 3
])  # fmt: skip
def test_classify_hand_made(si, sj, products, touched, status, want):
    assert oc.classify(si, sj, products, touched, status) == want
    got = oc.classify_events([si], [sj], products, [0, len(products)], [touched], [status])
    assert got.dtype == np.int8 and got.tolist() == [want]


@pytest.mark.parametrize("si, sj, products", [
    (2, 2, [3]),          # mass not conserved
    (2, 2, []),           # no product
    (0, 2, [2]),          # empty parent
    (2, 2, [4, 0]),       # empty product
])  # fmt: skip
def test_classify_rejects_bad_sizes(si, sj, products):
    with pytest.raises(ValueError):
        oc.classify(si, sj, products, 1)


def test_classify_events_checks_shapes():
    with pytest.raises(ValueError, match="offsets"):
        oc.classify_events([2, 2], [2, 2], [4, 4], [0, 1])
    with pytest.raises(ValueError, match="offsets"):
        oc.classify_events([2], [2], [4, 1], [0, 1])
    assert oc.classify_events([], [], [], [0]).shape == (0,)


def _reference(si: int, sj: int, products: list[int], touched: int, status: int) -> str:
    """The README's definitions, written out independently (names, exact fractions)."""
    m1, m2 = max(si, sj), min(si, sj)
    p = sorted(products, reverse=True)
    if status == 1 or touched == 0:
        return "miss"
    if len(p) == 1:
        return "sticking"
    if p == [m1, m2]:
        return "unknown" if touched == -1 else "bouncing"
    if p[0] > m1:
        return "mass_transfer"
    if Fraction(m1 - p[0], m1) <= Fraction(1, 10):
        return "erosion"
    return "fragmentation"


@st.composite
def _events(draw: st.DrawFn) -> list[tuple[int, int, list[int], int, int]]:
    out = []
    for _ in range(draw(st.integers(1, 12))):
        si, sj = draw(st.integers(1, 40)), draw(st.integers(1, 40))
        cuts = sorted(draw(st.sets(st.integers(1, si + sj - 1), max_size=5)))
        parts = np.diff([0, *cuts, si + sj]).tolist()
        if draw(st.booleans()):  # often exactly the parents back
            parts = [sj, si]
        out.append((si, sj, parts, draw(st.sampled_from([1, 0, -1])),
                    draw(st.sampled_from([0, 0, 0, 1]))))  # fmt: skip
    return out


@settings(max_examples=200, deadline=None)
@given(_events())
def test_classes_follow_the_definitions(events):
    """Vectorised, scalar and reference classification agree, and every event has exactly
    one class of :data:`CLASSES`."""
    flat = [s for e in events for s in e[2]]
    off = np.cumsum([0, *(len(e[2]) for e in events)])
    codes = oc.classify_events([e[0] for e in events], [e[1] for e in events], flat, off,
                               [e[3] for e in events], [e[4] for e in events])  # fmt: skip
    for e, c in zip(events, codes.tolist(), strict=True):
        assert oc.CLASSES[c] == _reference(*e)
        assert oc.classify(*e) == c
    counts = oc.class_counts(codes)
    assert list(counts) == list(oc.CLASSES.values()) and sum(counts.values()) == len(events)


def test_counts_and_text():
    counts = oc.class_counts([S, S, F, X, B, T, E, E])
    assert counts == {"unknown": 0, "miss": 1, "sticking": 2, "bouncing": 1,
                      "mass_transfer": 1, "erosion": 2, "fragmentation": 1}  # fmt: skip
    assert oc.format_counts(counts, short=True) == "S/B/T/E/F/miss 2/1/1/2/1/1"
    assert oc.format_counts({**counts, "unknown": 3}).endswith("miss 1, unknown 3")
    with pytest.raises(ValueError, match="codes"):
        oc.class_counts([7])


def test_touched_flag_of_the_core():
    """The DEM core's first contact time gives the flag: a head-on merger touched, a wide
    pass never did (physics.md section 7)."""
    assert oc.touched_flag({}) == oc.TOUCH_UNKNOWN
    hit = ph.collide(ph.dimer(1.0), ph.dimer(1.0), 1.111, impact_parameter=0.0)
    wide = ph.collide(ph.dimer(1.0), ph.dimer(1.0), 1.111, impact_parameter=5.0)
    assert oc.touched_flag(hit.stats) == 1 and oc.touched_flag(wide.stats) == 0
    assert oc.classify(2, 2, [f.size for f in wide.fragments], 0) == X
    assert oc.classify(2, 2, [f.size for f in hit.fragments], 1) in (S, B, T, E, F)


# --------------------------------------------------------------------------------------------
# a test backend that produces every class
# --------------------------------------------------------------------------------------------


class ClassBackend:
    """Test backend: for every collision draws (from the population's generator, so that a
    resumed run repeats it) the class to produce and returns fragments of matching sizes cut
    from the merged parents, or the parents themselves; falls back to sticking where the sizes
    do not allow the class (mass transfer and erosion need a smaller parent of >= 2
    particles, fragmentation a larger one of >= 2).  ``expected`` records the class code of
    every call; ``fail_at`` raises RuntimeError at that call (a crash)."""

    name = "classes"
    PLAN = ("sticking", "bouncing", "mass_transfer", "erosion", "fragmentation", "miss",
            "no_collision", "no_contact_info")  # fmt: skip

    def __init__(self, fail_at: int = -1) -> None:
        self.expected: list[int] = []
        self.calls = 0
        self.fail_at = fail_at

    def __call__(self, a, b, v, rng):
        if self.calls == self.fail_at:
            raise RuntimeError("crash of the test backend")
        self.calls += 1
        want = self.PLAN[int(rng.integers(len(self.PLAN)))]
        touch = {"first_contact_time": 0.25}
        if want == "no_collision":
            self.expected.append(X)
            raise ph.NoCollision("refused by the test backend")
        if want in ("bouncing", "miss", "no_contact_info"):
            stats = {"bouncing": touch, "miss": {"first_contact_time": math.nan},
                     "no_contact_info": {}}[want]  # fmt: skip
            self.expected.append({"bouncing": B, "miss": X, "no_contact_info": U}[want])
            return Outcome([a, b], stats)
        big, small = (a, b) if a.size >= b.size else (b, a)
        m1, m2 = big.size, small.size
        sizes, code = {
            "mass_transfer": ([m1 + 1, m2 - 1], T) if m2 >= 2 else ([m1 + m2], S),
            "erosion": ([m1, 1, m2 - 1], E) if m2 >= 2 else ([m1 + m2], S),
            "fragmentation": ([1] * (m1 + m2), F) if m1 >= 2 else ([m1 + m2], S),
            "sticking": ([m1 + m2], S),
        }[want]
        union = merge_agglomerates(big, small, rng)
        cut = np.cumsum([0, *sizes])
        frags = [ph.Agglomerate(union.positions[lo:hi], union.signs[lo:hi], union.q)
                 for lo, hi in zip(cut[:-1], cut[1:], strict=True)]  # fmt: skip
        self.expected.append(code)
        return Outcome(frags, touch)


def _config(**kw) -> ph.KMCConfig:
    base = dict(backend="merge", kernel="constant", constant_kernel=2000.0, n_dimers=12,
                t_end_yr=0.1, charges=[1.0],
                populations=1, output_times_yr=2, seed=7, checkpoint_every_collisions=0,
                checkpoint_every_seconds=0)  # fmt: skip
    return ph.KMCConfig(**{**base, **kw})


def _kernel(cfg: ph.KMCConfig) -> ConstantKernel:
    return ConstantKernel(cfg.constant_kernel)


def test_every_class_through_a_population():
    backend = ClassBackend()
    pop = Population.initial(12, 1.0, rng=population_rng(7, 1.0, 0), kernel=ConstantKernel(),
                             backend=backend)  # fmt: skip
    for _ in range(80):
        assert pop.step(math.inf)
    codes = pop.events.columns["outcome_class"]
    assert codes == backend.expected
    assert set(codes) == set(oc.CLASSES), "the backend should have produced every class"
    assert pop.events.class_counts == oc.class_counts(codes)
    touched = np.array(pop.events.columns["touched"])
    status = np.array(pop.events.columns["status"])
    c = np.array(codes)
    assert set(touched[c == U]) == {-1} and set(touched[(c != U) & (c != X)]) == {1}
    assert set(touched[c == X]) == {0} and set(c[status == 1]) == {X}


def test_classes_in_the_population_file(tmp_path):
    cfg = _config()
    backend = ClassBackend()
    out = tmp_path / "pop~0.h5"
    ph.evolve(cfg, 1.0, 0, out, backend=backend, kernel=_kernel(cfg))
    rec = ph.read_population(out)
    ev = rec.events
    assert ev["outcome_class"].tolist() == backend.expected and len(ev) > 40
    assert ev["outcome"].tolist() == [oc.CLASSES[c] for c in backend.expected]
    counts = oc.class_counts(backend.expected)
    assert rec.outcome_counts() == counts
    assert {k: rec.attrs[f"n_{k}"] for k in counts} == counts
    assert rec.attrs["format_version"] == FORMAT_VERSION == 3
    with h5py.File(out, "r") as f:
        assert f["events/outcome_class"].dtype == np.int8
        names = f["events/outcome_class"].attrs["classes"]
    assert json.loads(names) == oc.CODES


def _crashed_run(tmp_path: Path) -> tuple[ph.KMCConfig, Path, Path]:
    """The config, an uninterrupted run's file and the output path of the same run crashed
    at its 23rd collision (a checkpoint every 4 left beside it)."""
    cfg = _config(checkpoint_every_collisions=4)
    ref = tmp_path / "ref.h5"
    ph.evolve(cfg, 1.0, 0, ref, backend=ClassBackend(), kernel=_kernel(cfg))
    out = tmp_path / "run.h5"
    with pytest.raises(RuntimeError, match="crash"):
        ph.evolve(cfg, 1.0, 0, out, backend=ClassBackend(fail_at=23), kernel=_kernel(cfg))
    assert checkpoint_path(out).exists() and not out.exists()
    return cfg, ref, out


def test_resume_after_a_crash_is_bitwise(tmp_path):
    """A run that crashes between checkpoints and is rerun gives the same file (new columns
    and class counts included) as an uninterrupted one, timings aside."""
    cfg, ref, out = _crashed_run(tmp_path)
    ph.evolve(cfg, 1.0, 0, out, backend=ClassBackend(), kernel=_kernel(cfg))
    with h5py.File(ref, "r") as a, h5py.File(out, "r") as b:
        assert int(b.attrs["resumes"]) == 1
        names: list[str] = []
        a.visititems(lambda n, obj: names.append(n) if isinstance(obj, h5py.Dataset) else None)
        assert {"events/touched", "events/outcome_class", "final/positions"} <= set(names)
        for name in names:
            if name.removeprefix("events/") not in WALL_CLOCK_COLUMNS:
                x, y = a[name][()], b[name][()]
                assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name
        for k in oc.CLASSES.values():
            assert a.attrs[f"n_{k}"] == b.attrs[f"n_{k}"]
        assert sum(int(a.attrs[f"n_{k}"]) for k in oc.CLASSES.values()) == a.attrs["n_events"]


def test_reading_the_checkpoint_of_a_run_that_has_not_ended(tmp_path):
    """The checkpoint a crashed run leaves is read, when asked for, as the population up to
    then: its events are the first ones of the uninterrupted run, its sizes at its end are
    those of its stored state, and a plain read refuses it by name."""
    _, ref, out = _crashed_run(tmp_path)
    ckpt = checkpoint_path(out)
    with pytest.raises(ValueError, match="kind 'checkpoint'"):
        ph.read_population(ckpt)
    rec, full = ph.read_population(ckpt, checkpoint=True), ph.read_population(ref)
    assert rec.is_checkpoint and not full.is_checkpoint
    n = len(rec.events)
    assert 0 < n < len(full.events)
    assert rec.end_time_yr == pytest.approx(rec.events["time_yr"].iloc[-1])
    for col in ("time_tau", "size_i", "size_j", "outcome_class"):
        np.testing.assert_array_equal(rec.events[col], full.events[col].iloc[:n])
    sizes = np.sort([len(a.positions) for a in rec.final_state()])
    np.testing.assert_array_equal(rec.sizes_at(rec.end_time_yr), sizes)
    np.testing.assert_array_equal(rec.sizes_at(rec.end_time_yr), full.sizes_at(rec.end_time_yr))


def _make_version_1(path: Path) -> None:
    """Turn a population file into the layout of format version 1 (no class columns or
    counts)."""
    with h5py.File(path, "r+") as f:
        del f["events/touched"], f["events/outcome_class"]
        for k in oc.CLASSES.values():
            del f.attrs[f"n_{k}"]
        f.attrs["format_version"] = 1


def test_reading_a_version_1_file(tmp_path):
    cfg = _config()
    backend = ClassBackend()
    out = tmp_path / "pop~0.h5"
    ph.evolve(cfg, 1.0, 0, out, backend=backend, kernel=_kernel(cfg))
    before = ph.read_population(out)
    new = before.events
    _make_version_1(out)
    rec = ph.read_population(out)
    ev = rec.events
    assert set(ev["touched"]) == {oc.TOUCH_UNKNOWN}
    # without the flag a miss (sizes unchanged) or a bounce is unknown; a NoCollision is
    # still a miss, and everything else follows from the sizes
    want = np.where(np.isin(new["outcome_class"], [B, X, U]) & (new["status"] == 0), U,
                    new["outcome_class"])  # fmt: skip
    assert ev["outcome_class"].tolist() == want.tolist()
    assert set(want) >= {S, T, E, F, X, U}
    assert rec.outcome_counts() == oc.class_counts(want)
    assert "n_sticking" not in rec.attrs
    for t in (0.5 * cfg.t_end_yr, cfg.t_end_yr):
        assert np.array_equal(rec.sizes_at(t), before.sizes_at(t))


def test_a_newer_format_is_refused(tmp_path):
    cfg = _config(t_end_yr=0.01)
    out = tmp_path / "pop~0.h5"
    ph.evolve(cfg, 1.0, 0, out, backend=ClassBackend(), kernel=_kernel(cfg))
    with h5py.File(out, "r+") as f:
        f.attrs["format_version"] = 99
    with pytest.raises(ValueError, match="format version 99"):
        ph.read_population(out)
