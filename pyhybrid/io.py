"""HDF5 files of one population: results and checkpoints (architecture.md, "Data").

One file per population (``results/q~{q}/pop~{i}.h5``), written to a temporary name and
renamed when complete.  Layout (natural units of physics.md section 0; every dataset states
its unit in the attribute ``units``, and times are given in tau and in years, 1 yr =
1.33e10 tau = t_L):

``/`` attributes
    ``format`` ("pyhybrid-population"), ``format_version``, ``kind`` ("population" or
    "checkpoint"), provenance (``seed`` (base seed), ``seed_entropy`` (the SeedSequence
    entropy [seed, round(1000 q), index]), ``charge``, ``population``, ``config`` (the
    validated ``kmc`` config section as YAML text), ``config_json``, ``package_version``,
    ``core_build_hash``, ``core_version``), ``year_tau``, ``units``, and run summary
    (``time_tau``, ``time_yr`` (end time), ``n_events``, ``n_collisions``, ``n_no_collision``,
    ``n_top_ups``, ``n_particles``, ``n_agglomerates``, ``volume`` (V [d^3]),
    ``gamma_zero_time_tau`` (NaN unless the total rate vanished), the number of events of
    every outcome class ``n_miss``, ``n_sticking``, ``n_bouncing``, ``n_mass_transfer``,
    ``n_erosion``, ``n_fragmentation``, ``n_unknown`` (:mod:`pyhybrid.outcomes`; format
    version 2); wall clock: ``wall_time_s`` [s], ``resumes``).
``/initial_sizes``
    Sizes of the initial agglomerates [particles].
``/events/<column>``
    The event table, one entry per KMC event (see :data:`EVENT_COLUMNS`), plus the
    variable-length outcome sizes as ``outcome_sizes`` (flat) and ``outcome_offsets``
    (event k produced ``outcome_sizes[offsets[k]:offsets[k+1]]``).  Since format version 2
    also ``touched`` and ``outcome_class`` (int8 codes, names in its attribute ``classes``,
    :mod:`pyhybrid.outcomes`); reading a version-1 file gives ``touched`` = -1 (unknown) and
    the class computed from the sizes (``unknown`` where it needs the flag).
``/snapshots``
    ``times_yr``, ``times_tau`` and the size lists at the configured output times, flattened
    as ``sizes`` + ``offsets`` (population order), ``n_particles`` at each time.  Since
    format version 3 also the structure of every agglomerate of every snapshot, aligned with
    ``sizes``: ``structure_gyration_radius`` [d], ``structure_filling_factor``,
    ``structure_coordination_number`` and ``structure_binding_energy`` [m d^2/tau^2]
    (:data:`pyhybrid.structure.SNAPSHOT_COLUMNS`).
``/final`` (results) or ``/state`` (checkpoints)
    The full state of every agglomerate: ``positions``, ``velocities``,
    ``angular_velocities`` (CoM frame of each agglomerate), ``signs``, flattened over
    agglomerates with ``particle_offsets``; internal ``contacts`` (local particle indices)
    and ``springs`` (xi_t, xi_r, xi_s; physics.md section 3) with ``contact_offsets``;
    attribute ``q``.
``/kmc`` (checkpoints only)
    The rate matrix and the per-agglomerate properties the rates were computed from, so that
    a resumed run is bitwise identical to an uninterrupted one.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pandas as pd
from numpy.typing import NDArray

from .agglomerate import SPRING_LEN, Agglomerate
from .outcomes import CLASSES, CODES, TOUCH_UNKNOWN, class_counts, classify_events
from .params import YEAR_TAU
from .structure import SNAPSHOT_COLUMNS

__all__ = [
    "EVENT_COLUMNS",
    "FORMAT",
    "FORMAT_VERSION",
    "WALL_CLOCK_ATTRS",
    "WALL_CLOCK_COLUMNS",
    "PopulationRecord",
    "atomic_h5",
    "read_population",
    "read_state",
    "write_state",
]

FORMAT = "pyhybrid-population"
#: 2: event columns ``touched`` and ``outcome_class``, outcome class counts at the root.
#: 3: the structure of every agglomerate at the output times (``/snapshots/structure_*``).
FORMAT_VERSION = 3
UNITS_NOTE = (
    "natural units: length d (particle diameter), mass m (particle mass), charge q_ref, "
    "time tau = sqrt(m d^3/q_ref^2) = 2.38e-3 s; velocity d/tau; energy m d^2/tau^2; "
    "1 yr = 1.33e10 tau"
)

#: Columns of the event table: name -> (numpy dtype, units, description).
EVENT_COLUMNS: dict[str, tuple[str, str, str]] = {
    "time_tau": ("f8", "tau", "time of the event (sum of the waiting times)"),
    "time_yr": ("f8", "yr", "time of the event"),
    "i": ("i8", "1", "population index of the first partner before the event (i < j)"),
    "j": ("i8", "1", "population index of the second partner before the event"),
    "size_i": ("i8", "particles", "size of partner i"),
    "size_j": ("i8", "particles", "size of partner j"),
    "n_outcome": ("i8", "1", "number of agglomerates after the collision"),
    "v": ("f8", "d/tau", "free relative speed v_ij (physics.md section 8; NaN: constant kernel)"),
    "impact_parameter": ("f8", "d", "asymptotic impact parameter (NaN: not drawn)"),
    "steps": ("i8", "1", "DEM steps of the collision"),
    "simulated_time": ("f8", "tau", "simulated duration of the collision"),
    "wall_time": ("f8", "s", "wall-clock time of the collision"),
    "capped": ("i8", "1", "collision ended by a cap (0: no, 1: t_cap, 2: max_steps)"),
    "energy_dissipated": ("f8", "m d^2/tau^2", "energy dissipated in the collision"),
    "status": ("i8", "1", "0: collision; 1: the backend raised NoCollision (no change)"),
    "rate_total": ("f8", "1/tau", "total rate Gamma before the event"),
    "n_agglomerates": ("i8", "1", "N_A after the event (after topping up)"),
    "n_particles": ("i8", "particles", "N after the event (after topping up)"),
    "topped_up": ("i8", "1", "number of population duplications right after the event"),
    "touched": ("i1", "1", "1: the bodies touched (finite first_contact_time), 0: never, "
                "-1: unknown (no contact information)"),
    "outcome_class": ("i1", "1", "outcome class code (pyhybrid.outcomes; names in the "
                      "attribute 'classes')"),
}
#: Event columns added in format version 2, filled in when a version-1 file is read.
EVENT_COLUMNS_V2: tuple[str, ...] = ("touched", "outcome_class")
#: Event columns and root attributes that depend on the wall clock (differ between runs).
WALL_CLOCK_COLUMNS: tuple[str, ...] = ("wall_time",)
WALL_CLOCK_ATTRS: tuple[str, ...] = ("wall_time_s", "resumes")

IntArray = NDArray[np.int64]


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------


@contextlib.contextmanager
def atomic_h5(path: str | Path) -> Iterator[h5py.File]:
    """Open ``path + '.tmp'`` for writing and rename it to ``path`` once it is complete and
    flushed to disk (``os.replace``: readers see the old or the new file, never a part)."""
    final = Path(path)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(final.name + ".tmp")
    try:
        with h5py.File(tmp, "w") as f:
            yield f
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, final)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def _dataset(group: h5py.Group, name: str, data: Any, units: str, description: str = "",
             dtype: str | None = None) -> None:  # fmt: skip
    ds = group.create_dataset(name, data=np.asarray(data, dtype=dtype))
    ds.attrs["units"] = units
    if description:
        ds.attrs["description"] = description


def _offsets(lengths: Sequence[int]) -> IntArray:
    out = np.zeros(len(lengths) + 1, np.int64)
    np.cumsum(np.asarray(lengths, np.int64), out=out[1:])
    return out


def write_attrs(f: h5py.File | h5py.Group, attrs: Mapping[str, Any]) -> None:
    """Store attributes (None becomes NaN; sequences become arrays)."""
    for k, v in attrs.items():
        f.attrs[k] = np.nan if v is None else v


def attr_value(v: Any) -> Any:
    """An HDF5 attribute value as plain Python (str, list, int, float)."""
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    return v


# --------------------------------------------------------------------------------------------
# agglomerate state (exact round trip)
# --------------------------------------------------------------------------------------------


def write_state(group: h5py.Group, agglomerates: Sequence[Agglomerate]) -> None:
    """Store the full state of ``agglomerates`` (flattened with offsets) in ``group``."""
    aggs = list(agglomerates)
    q = aggs[0].q if aggs else 0.0
    group.attrs["q"] = q
    group.attrs["n_agglomerates"] = len(aggs)

    def cat(name: str, shape: tuple[int, ...]) -> NDArray[Any]:
        parts = [getattr(a, name) for a in aggs]
        return np.concatenate(parts) if parts else np.zeros((0, *shape))

    _dataset(group, "particle_offsets", _offsets([a.size for a in aggs]), "1",
             "agglomerate k owns particles offsets[k]:offsets[k+1]")  # fmt: skip
    _dataset(group, "positions", cat("positions", (3,)), "d", "relative to the agglomerate CoM")
    _dataset(group, "velocities", cat("velocities", (3,)), "d/tau", "in the agglomerate CoM frame")
    _dataset(group, "angular_velocities", cat("angular_velocities", (3,)), "1/tau")
    _dataset(group, "signs", cat("signs", ()), "1", "charge sign s_k; charge s_k q q_ref")
    _dataset(group, "contact_offsets", _offsets([a.contacts.shape[0] for a in aggs]), "1",
             "agglomerate k owns contacts offsets[k]:offsets[k+1]")  # fmt: skip
    contacts = np.concatenate([a.contacts for a in aggs]) if aggs else np.zeros((0, 2))
    _dataset(group, "contacts", contacts.astype(np.int32).reshape(-1, 2), "1",
             "particle index pairs local to the agglomerate")  # fmt: skip
    springs = np.concatenate([a.springs for a in aggs]) if aggs else np.zeros((0, SPRING_LEN))
    _dataset(group, "springs", springs.reshape(-1, SPRING_LEN), "d, d, rad",
             "xi_t (3) [d], xi_r (3) [d], xi_s [rad] per contact "
             "(physics.md section 3)")  # fmt: skip


def read_state(group: h5py.Group) -> list[Agglomerate]:
    """The agglomerates stored by :func:`write_state`, bit for bit (positions and
    velocities are set after construction so that re-centring cannot change them)."""
    q = float(group.attrs["q"])
    po, co = group["particle_offsets"][()], group["contact_offsets"][()]
    pos, vel = group["positions"][()], group["velocities"][()]
    om, sg = group["angular_velocities"][()], group["signs"][()]
    con, spr = group["contacts"][()], group["springs"][()]
    out = []
    for k in range(po.shape[0] - 1):
        p, c = slice(po[k], po[k + 1]), slice(co[k], co[k + 1])
        a = Agglomerate(pos[p], sg[p], q, vel[p], om[p], con[c], spr[c])
        a.positions = pos[p].copy()
        a.velocities = vel[p].copy()
        out.append(a)
    return out


# --------------------------------------------------------------------------------------------
# event table and snapshots
# --------------------------------------------------------------------------------------------


def write_events(group: h5py.Group, columns: Mapping[str, NDArray[Any]],
                 outcome_sizes: Sequence[NDArray[np.int64]] | NDArray[np.int64],
                 outcome_offsets: IntArray | None = None) -> None:  # fmt: skip
    """Store the event table: one dataset per column of :data:`EVENT_COLUMNS` plus the
    flattened outcome sizes with offsets (given as a list of arrays, or flat + offsets)."""
    for name, (dtype, units, desc) in EVENT_COLUMNS.items():
        _dataset(group, name, columns[name], units, desc, dtype)
    group["outcome_class"].attrs["classes"] = json.dumps(CODES)
    if outcome_offsets is None:
        lists = list(outcome_sizes)
        outcome_offsets = _offsets([len(s) for s in lists])
        flat = np.concatenate(lists).astype(np.int64) if lists else np.zeros(0, np.int64)
    else:
        flat = np.asarray(outcome_sizes, np.int64)
    _dataset(group, "outcome_sizes", flat, "particles", "sizes of the agglomerates after event k: "
             "outcome_sizes[outcome_offsets[k]:outcome_offsets[k+1]]")  # fmt: skip
    _dataset(group, "outcome_offsets", outcome_offsets, "1")


def read_events(group: h5py.Group) -> tuple[dict[str, NDArray[Any]], IntArray, IntArray]:
    """Columns, flat outcome sizes and offsets as stored by :func:`write_events`.

    The columns of format version 2 missing from an older table are filled in: ``touched``
    with -1 (unknown) and ``outcome_class`` computed from the sizes and statuses
    (:func:`pyhybrid.outcomes.classify_events`).

    Raises
    ------
    KeyError
        If another column is missing (the message names it).
    """
    flat, off = group["outcome_sizes"][()], group["outcome_offsets"][()]
    cols = {name: group[name][()] for name in EVENT_COLUMNS if name in group}
    if "touched" not in cols:
        cols["touched"] = np.full(off.shape[0] - 1, TOUCH_UNKNOWN, np.int8)
    if "outcome_class" not in cols:
        cols["outcome_class"] = classify_events(cols["size_i"], cols["size_j"], flat, off,
                                                cols["touched"], cols["status"])  # fmt: skip
    missing = [name for name in EVENT_COLUMNS if name not in cols]
    if missing:
        raise KeyError(f"event table {group.name!r} lacks the columns {missing}")
    return {name: cols[name] for name in EVENT_COLUMNS}, flat, off


def write_snapshots(group: h5py.Group, times_tau: Sequence[float],
                    sizes: Sequence[NDArray[np.int64]],
                    structure: Sequence[Mapping[str, NDArray[np.float64]]] | None = None,
                    ) -> None:  # fmt: skip
    """Store the size lists at the output times (population order) and, if given, the
    structure of their agglomerates (one mapping of :data:`SNAPSHOT_COLUMNS` per time, each
    array as long as that time's size list)."""
    t = np.asarray(times_tau, np.float64)
    _dataset(group, "times_tau", t, "tau", "output time")
    _dataset(group, "times_yr", t / YEAR_TAU, "yr", "output time")
    _dataset(group, "offsets", _offsets([len(s) for s in sizes]), "1",
             "the size list at times[k] is sizes[offsets[k]:offsets[k+1]]")  # fmt: skip
    flat = np.concatenate(list(sizes)).astype(np.int64) if len(sizes) else np.zeros(0, np.int64)
    _dataset(group, "sizes", flat, "particles", "agglomerate sizes after the last event before "
             "the output time (state after it, including topping up)")  # fmt: skip
    _dataset(group, "n_particles", [int(np.sum(s)) for s in sizes], "particles", "N", "i8")
    if structure is None:
        return
    if len(structure) != len(sizes):
        raise ValueError(f"{len(sizes)} snapshots but {len(structure)} structure records")
    for name, (units, desc) in SNAPSHOT_COLUMNS.items():
        parts = [np.asarray(rec[name], np.float64) for rec in structure]
        if any(p.shape != (len(z),) for p, z in zip(parts, sizes, strict=True)):
            raise ValueError(f"structure column {name!r} does not match the size lists")
        _dataset(group, f"structure_{name}", np.concatenate(parts) if parts else np.zeros(0),
                 units, desc + " (aligned with sizes)")  # fmt: skip


def read_snapshots(group: h5py.Group) -> tuple[NDArray[np.float64], list[IntArray]]:
    """Output times [tau] and size lists stored by :func:`write_snapshots`."""
    t = group["times_tau"][()]
    off, flat = group["offsets"][()], group["sizes"][()]
    return t, [flat[off[k] : off[k + 1]].copy() for k in range(t.shape[0])]


def read_snapshot_structure(group: h5py.Group) -> list[dict[str, NDArray[np.float64]]] | None:
    """The structure records of :func:`write_snapshots` (one mapping per output time), or
    None if the group holds none (format version < 3)."""
    if not all(f"structure_{name}" in group for name in SNAPSHOT_COLUMNS):
        return None
    off = group["offsets"][()]
    cols = {name: group[f"structure_{name}"][()] for name in SNAPSHOT_COLUMNS}
    return [{name: c[off[k] : off[k + 1]].copy() for name, c in cols.items()}
            for k in range(off.shape[0] - 1)]  # fmt: skip


# --------------------------------------------------------------------------------------------
# reading a result
# --------------------------------------------------------------------------------------------


@dataclass
class PopulationRecord:
    """Contents of a population file (see the module docstring), read by
    :func:`read_population`.

    Attributes
    ----------
    path : Path
        The file.
    attrs : dict
        Root attributes (provenance, run summary).
    events : pandas.DataFrame
        The event table (columns of :data:`EVENT_COLUMNS`, plus ``outcome_sizes``: one
        integer array per event, and ``outcome``: the name of ``outcome_class``).
    initial_sizes : ndarray
        Sizes of the initial agglomerates.
    snapshot_times_yr : ndarray
        Output times [yr].
    snapshots : list of ndarray
        Size lists at the output times (population order).
    snapshot_structure : list of pandas.DataFrame or None
        At every output time one row per agglomerate (population order): ``size``
        [particles] and the :data:`~pyhybrid.structure.SNAPSHOT_COLUMNS`; None for files of
        format version < 3.
    is_checkpoint : bool
        The file is the checkpoint of a run that has not ended (``<out>.ckpt``, read with
        ``read_population(path, checkpoint=True)``): its end is the time of the checkpoint.
    """

    path: Path
    attrs: dict[str, Any]
    events: pd.DataFrame
    initial_sizes: IntArray
    snapshot_times_yr: NDArray[np.float64]
    snapshots: list[IntArray]
    _outcome_flat: IntArray = field(repr=False)
    _outcome_offsets: IntArray = field(repr=False)
    snapshot_structure: list[pd.DataFrame] | None = field(default=None, repr=False)
    is_checkpoint: bool = False

    @property
    def config(self) -> dict[str, Any]:
        """The validated ``kmc`` config section the population was run with."""
        return dict(json.loads(self.attrs["config_json"]))

    @property
    def end_time_yr(self) -> float:
        """Time the run ended [yr] (of a checkpoint: the time it was written)."""
        return float(self.attrs["time_yr"])

    def sizes_at(self, t_yr: float) -> IntArray:
        """Sorted sizes of the population after its last event at or before ``t_yr``
        (physics.md section 9), replayed from the initial sizes and the event table
        (parents out, outcome in; doubled at every topping up).

        Raises
        ------
        ValueError
            If ``t_yr`` is negative, not finite or after the end of the run.
        """
        t = float(t_yr)
        if not np.isfinite(t) or t < 0 or t > self.end_time_yr:
            raise ValueError(f"t_yr must be in [0, {self.end_time_yr:g}] (the run's end), "
                             f"got {t_yr!r}")  # fmt: skip
        ev = self.events
        n = int(np.searchsorted(ev["time_tau"].to_numpy(), t * YEAR_TAU, side="right"))
        top = ev["topped_up"].to_numpy()[:n]
        top_max = int(self._outcome_flat.max(initial=0))
        length = max(top_max, int(self.initial_sizes.max(initial=0))) + 1
        counts = np.bincount(self.initial_sizes, minlength=length).astype(np.int64)
        si, sj = ev["size_i"].to_numpy(), ev["size_j"].to_numpy()
        off = self._outcome_offsets
        start = 0
        for stop in [*(np.flatnonzero(top) + 1).tolist(), n]:
            if stop > start:
                np.subtract.at(counts, si[start:stop], 1)
                np.subtract.at(counts, sj[start:stop], 1)
                np.add.at(counts, self._outcome_flat[off[start] : off[stop]], 1)
                counts *= 2 ** int(top[stop - 1])
            start = stop
        if np.any(counts < 0):
            raise ValueError(f"{self.path}: inconsistent event table (negative count)")
        return np.repeat(np.arange(length, dtype=np.int64), counts)

    def outcome_counts(self) -> dict[str, int]:
        """Events of every outcome class by name (:mod:`pyhybrid.outcomes`), counted from
        the event table (so also for files of format version 1)."""
        return class_counts(self.events["outcome_class"].to_numpy())

    def mean_size_at(self, t_yr: float) -> float:
        """<M>(t) = N / N_A after the last event at or before ``t_yr`` [particles]."""
        s = self.sizes_at(t_yr)
        return float(s.sum() / s.size)

    def final_state(self) -> list[Agglomerate]:
        """The agglomerates at the end of the run (bit-exact; of a checkpoint: its state)."""
        with h5py.File(self.path, "r") as f:
            return read_state(f["state" if self.is_checkpoint else "final"])


def read_population(path: str | Path, *, checkpoint: bool = False) -> PopulationRecord:
    """Read a population file written by :func:`pyhybrid.evolve`.

    Files of format version 1 (before the outcome classes) are read with the columns of
    version 2 filled in (:func:`read_events`).  With ``checkpoint=True`` the checkpoint of
    a run that has not ended (``<out>.ckpt``) is read too, as the population up to the time
    it was written (a record with ``is_checkpoint`` True): to look at a long run while it
    runs or after it was stopped.

    Raises
    ------
    ValueError
        If the file is not a pyhybrid population file (nor, with ``checkpoint=True``, a
        checkpoint), or of a newer format version (the message names it).
    """
    p = Path(path)
    with h5py.File(p, "r") as f:
        kind = attr_value(f.attrs.get("kind"))
        kinds = ("population", "checkpoint") if checkpoint else ("population",)
        if attr_value(f.attrs.get("format")) != FORMAT or kind not in kinds:
            what = "population file or checkpoint" if checkpoint else "population file"
            raise ValueError(f"{str(p)!r} is not a pyhybrid {what} (format "
                             f"{attr_value(f.attrs.get('format'))!r}, kind {kind!r})")  # fmt: skip
        version = attr_value(f.attrs.get("format_version", 1))
        if not isinstance(version, int) or version > FORMAT_VERSION:
            raise ValueError(f"{str(p)!r} has format version {version!r}; this pyhybrid reads "
                             f"versions up to {FORMAT_VERSION}")  # fmt: skip
        attrs = {k: attr_value(v) for k, v in f.attrs.items()}
        cols, flat, off = read_events(f["events"])
        times, sizes = read_snapshots(f["snapshots"])
        structure = read_snapshot_structure(f["snapshots"])
        initial = f["initial_sizes"][()]
    df = pd.DataFrame(cols)
    df["outcome_sizes"] = [flat[off[k] : off[k + 1]] for k in range(df.shape[0])]
    codes = sorted(CLASSES)
    df["outcome"] = pd.Categorical.from_codes(
        np.searchsorted(codes, df["outcome_class"].to_numpy(np.int64)), [CLASSES[c] for c in codes])
    tables = None if structure is None else [
        pd.DataFrame({"size": z, **rec}) for z, rec in zip(sizes, structure, strict=True)]
    return PopulationRecord(p, attrs, df, initial, times / YEAR_TAU, sizes, flat, off, tables,
                            is_checkpoint=kind == "checkpoint")  # fmt: skip
