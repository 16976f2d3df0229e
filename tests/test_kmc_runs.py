"""End-to-end population runs with the DEM backend: the paper's parameters through the whole
chain (KMC, collision core, HDF5 file), and kill/resume of the CLI (architecture.md,
Determinism: a resumed run is bitwise identical to an uninterrupted one, timings aside)."""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

import pyhybrid as ph
from pyhybrid.io import WALL_CLOCK_ATTRS, WALL_CLOCK_COLUMNS
from pyhybrid.kmc import YEAR_TAU, checkpoint_path

ROOT = Path(__file__).resolve().parent.parent


def _connected(a: ph.Agglomerate) -> bool:
    seen, todo = {0}, [0]
    nbrs: dict[int, list[int]] = {}
    for x, y in a.contacts.tolist():
        nbrs.setdefault(x, []).append(y)
        nbrs.setdefault(y, []).append(x)
    while todo:
        for r in nbrs.get(todo.pop(), []):
            if r not in seen:
                seen.add(r)
                todo.append(r)
    return len(seen) == a.size


def test_dem_population_end_to_end(tmp_path):
    """(f) A short population with the paper's parameters (Table 1) and the DEM core."""
    base = ph.load_config(ROOT / "config" / "test.yaml")
    cfg = dataclasses.replace(base, n_dimers=20, t_end_yr=1.5, output_times_yr=3)
    assert cfg.gas == ph.kinetics.GasParams() and cfg.contact == ph.ContactParams()
    assert cfg.collision_mode == "fast"
    out = tmp_path / "pop~0.h5"
    pop = ph.evolve(cfg, 1.0, 1, out)
    rec = ph.read_population(out)
    ev = rec.events
    assert len(ev) >= 5 and set(ev.status) == {0}, "expected a few real collisions"
    # fast mode: a pass-by that never comes within the switch gap is rigid throughout (no
    # resolved DEM step); every collision in which the bodies touch runs the DEM
    touched = ev.touched.astype(bool)
    assert np.all(ev.steps[touched] > 0) and touched.sum() >= 3
    assert np.all(ev.outcome[ev.steps == 0] == "miss")  # only pass-bys skip the DEM
    assert np.all(ev.simulated_time > 0) and np.all(ev.wall_time > 0)
    assert np.all(ev.impact_parameter >= 0) and np.all(np.isfinite(ev.energy_dissipated))
    dimers = (ev.size_i == 2) & (ev.size_j == 2)
    assert np.allclose(ev.v[dimers], 1.111, atol=1e-3)  # physics.md section 8
    for o, si, sj in zip(ev.outcome_sizes, ev.size_i, ev.size_j, strict=True):
        assert o.sum() == si + sj
    assert np.all(np.diff(ev.time_yr) > 0) and ev.time_yr.iloc[-1] <= 1.5
    for t, sizes in zip(rec.snapshot_times_yr, rec.snapshots, strict=True):
        assert np.array_equal(np.sort(sizes), rec.sizes_at(t))
    final = rec.final_state()
    assert sum(a.size for a in final) == rec.attrs["n_particles"] == pop.n_particles == 40
    assert sum(a.charge for a in final) == pytest.approx(0.0, abs=1e-12)
    assert all(_connected(a) for a in final)  # fragments are connected components
    assert rec.attrs["core_build_hash"] == ph.core_build_hash()
    assert rec.config["backend"] == "dem" and rec.attrs["time_tau"] == 1.5 * YEAR_TAU


def _start(cfg: Path, out: Path) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-m", "pyhybrid", "evolve", "--config", str(cfg),
                             "--charge", "1.0", "--population", "0", "--out", str(out),
                             "--no-progress", "--log-level", "WARNING"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip


def _checkpoint_events(ckpt: Path) -> int:
    try:
        with h5py.File(ckpt, "r") as f:
            return int(f.attrs["n_events"])
    except (OSError, KeyError):
        return -1


def _kill_after_checkpoint(cfg: Path, out: Path, rng: np.random.Generator,
                           sig: int = signal.SIGKILL) -> int:  # fmt: skip
    """Run the CLI, wait for a checkpoint newer than the current one, send ``sig`` at a
    random moment after that; return the event count of the checkpoint it left (SIGTERM:
    the CLI writes one more checkpoint and exits with 128 + 15)."""
    ckpt = checkpoint_path(out)
    before = _checkpoint_events(ckpt) if ckpt.exists() else -1
    proc = _start(cfg, out)
    deadline = time.monotonic() + 60
    while _checkpoint_events(ckpt) <= before:
        assert proc.poll() is None, f"run ended before a new checkpoint: {proc.stderr.read()}"
        assert time.monotonic() < deadline
        time.sleep(0.02)
    time.sleep(rng.uniform(0.0, 0.4))
    seen = _checkpoint_events(ckpt)
    os.kill(proc.pid, sig)
    _, err = proc.communicate(timeout=60)
    assert not out.exists(), "the run finished before it was killed"
    if sig == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
    else:
        assert proc.returncode == 128 + sig, err.decode()
        assert b"rerun to resume" in err and _checkpoint_events(ckpt) >= seen
    return _checkpoint_events(ckpt)


def _datasets(path: Path) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.__setitem__(name, obj[()])
                     if isinstance(obj, h5py.Dataset) else None)  # fmt: skip
        out["/attrs"] = {k: v for k, v in f.attrs.items() if k not in WALL_CLOCK_ATTRS}
    return out


def _same(x: object, y: object) -> bool:
    x, y = np.asarray(x), np.asarray(y)
    return np.array_equal(x, y, equal_nan=x.dtype.kind == "f" and y.dtype.kind == "f")


def test_killed_run_resumes_identically(tmp_path):
    """(d) SIGKILL the CLI at a random point, later SIGTERM it (graceful stop with a
    checkpoint), rerun the same command: the result equals an uninterrupted run in every
    dataset and attribute except wall-clock timings."""
    cfg = tmp_path / "run.yaml"
    cfg.write_text(
        "kmc:\n  seed: 3\n  charges: [1.0]\n  populations: 1\n  n_dimers: 16\n"
        "  t_end_yr: 4.0\n  output_times_yr: 4\n  backend: dem\n"
        "  checkpoint_every_collisions: 2\n  checkpoint_every_seconds: 0\n"
        "  collision_mode: paper\n"  # long enough a run to be killed twice
    )
    ref = tmp_path / "ref" / "pop~0.h5"
    ph.evolve(ph.load_config(cfg), 1.0, 0, ref)
    out = tmp_path / "run" / "pop~0.h5"
    rng = np.random.default_rng()
    first = _kill_after_checkpoint(cfg, out, rng)
    second = _kill_after_checkpoint(cfg, out, rng, signal.SIGTERM)
    assert 0 < first < second
    proc = _start(cfg, out)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err.decode()
    assert out.exists() and not checkpoint_path(out).exists()
    with h5py.File(out, "r") as f:
        assert int(f.attrs["resumes"]) == 2
    a, b = _datasets(ref), _datasets(out)
    assert a.keys() == b.keys()
    skip = {f"events/{c}" for c in WALL_CLOCK_COLUMNS}
    for name in a:
        if name == "/attrs":
            assert a[name].keys() == b[name].keys()
            for k in a[name]:
                assert _same(a[name][k], b[name][k]), f"attribute {k} differs"
        elif name not in skip:
            assert _same(a[name], b[name]), f"dataset {name} differs"
    assert len(a["events/time_tau"]) > second


def test_foreign_checkpoint_is_ignored(tmp_path, caplog):
    """A checkpoint of another configuration is not resumed (logged), the run starts over."""
    cfg = ph.KMCConfig(backend="merge", n_dimers=20, t_end_yr=4.0, charges=[1.0],
                       populations=1, checkpoint_every_collisions=3)  # fmt: skip
    out = tmp_path / "p.h5"
    ref = ph.evolve(cfg, 1.0, 0)
    other = dataclasses.replace(cfg, seed=99)
    pop = ph.Population.initial(20, 1.0, rng=ph.kmc.population_rng(99, 1.0, 0),
                                kernel=ph.kmc.make_kernel(other),
                                backend=ph.kmc.make_backend(other))  # fmt: skip
    for _ in range(3):
        pop.step(np.inf)
    ph.kmc._write_checkpoint(checkpoint_path(out), pop, ph.kmc.provenance(other, 1.0, 0), 0.0, 0)
    with caplog.at_level("WARNING", logger="pyhybrid.kmc"):
        res = ph.evolve(cfg, 1.0, 0, out)
    assert "ignoring checkpoint" in caplog.text and "config" in caplog.text
    assert res.events.columns["time_tau"] == ref.events.columns["time_tau"]
