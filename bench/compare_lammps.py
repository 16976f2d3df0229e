"""Cost of a DEM step of the collision core against LAMMPS on the same particle system.

A benchmark, not a test (pytest never collects it).  The project's goal is a kernel at least
twice as fast as a general-purpose granular MD code on the same system, with the two force
evaluations of each explicit midpoint step (physics.md section 5) counted.  This script
measures that ratio in one run against LAMMPS from PyPI (the ``lammps`` wheel, used only here;
it is not a dependency of the project).

The system, for each total size N (default 200, 1000, 2000): two agglomerates of N/2 particles
from :func:`pyhybrid.aggregation.ballistic_agglomerate` (charges +-q, q = 1), placed as at the
start of a collision (physics.md section 7: CoM distance d_init = 10 x the larger extent, on
the Coulomb orbit of free speed v with an impact parameter and two orientations drawn from the
seeded generator).  The same positions, velocities, angular velocities and charges go to both
codes, and both integrate the same number of steps K from that state:

- ours: ``pyhybrid.collide(..., max_steps=K)``, i.e. the core's collision loop: direct Coulomb
  over all P = N (N - 1) / 2 pairs, Hertz + Kuwabara-Kono contacts with the sliding, rolling
  and torsion sliders (physics.md sections 2-4), candidate list, fragments, explicit midpoint
  integration with its adaptive step = two force evaluations per step.  Time = the core's own
  wall time of the loop (``stats["wall_time_resolved"]``, setup excluded).
- LAMMPS: ``units lj`` (there Coulomb's constant qqr2e = 1 and the dielectric is 1, so
  F = q_i q_j / r^2, the Gaussian units of physics.md section 0), ``atom_style hybrid sphere
  charge`` with diameter 1 and mass 1, ``pair_style hybrid/overlay granular coul/cut RC`` with
  RC larger than the system (every pair interacts), ``granular hertz k_n gamma_n damping
  viscoelastic limit_damping`` (identical to section 2, including the no-attraction clamp),
  ``tangential linear_history``, ``rolling sds``, ``twisting sds`` with Table 1's springs,
  dashpots and friction coefficients, ``fix nve/sphere`` (velocity Verlet = one force
  evaluation per step), a binned neighbour list with a skin, serial, ``newton on``, time step =
  our run's mean step.  Time = LAMMPS' "Loop time" of ``run K`` (setup excluded), with its
  Pair / Neigh / Modify / Other breakdown.

Both run on one core, never at the same time (OMP_NUM_THREADS=1; LAMMPS serial, in a child
process), alternating repeat by repeat so that both see the same conditions on the machine.
Each measurement is repeated from the same initial state (``--repeats``) and the fastest repeat
is kept.  Reported per N: time per step, time per force evaluation (step time / evaluations
per step: 2 for ours, 1 for LAMMPS), Coulomb pair evaluations per second (evaluations per step
x P / step time) and the ratios LAMMPS / ours per force evaluation and per step (a ratio > 1
means ours is faster).  The ratios come from wall times and, again, from process CPU times
(ours: a K-step less a 1-step collision call; LAMMPS: its loop time x its reported CPU use),
which stay meaningful when other work shares the machine; the CPU / wall share of each loop and
the load average are printed so that a disturbed run shows as such.

Also measured, to show where the time goes and what is comparable on its own:
- Coulomb alone: LAMMPS with ``pair_style coul/cut`` only, K force evaluations of the initial
  state held fixed (no time integration: without contacts the agglomerates would collapse),
  its Pair time per step, against our core's force routine on the same state without contacts
  (per call, less the wrapper's call overhead measured on two monomers);
- granular alone: LAMMPS with ``pair_style granular`` only, likewise on the fixed initial
  state (LAMMPS numbers only: our core has no contact-only mode; its contact work is small
  next to the O(N^2) Coulomb sum).
- checks that the two codes simulate the same system: the forces of the initial state
  (Coulomb + Hertz: all velocities inside each body are equal, so there is no damping or
  friction yet) agree to round-off, and kinetic and Coulomb energies after K steps are shown
  side by side.

Differences that remain (physics.md section 3 notes some): LAMMPS' tangential damping is
x_gamma_t times the normal damping coefficient (which grows with the contact radius), so
x_gamma_t is set to give Table 1's gamma_t at the static overlap of a bound +q/-q pair; LAMMPS
uses the classic history spring with a reset, not the continuous C-SDS, and R_i instead of
R - xi/2 as the lever in v_t.  These change trajectories slightly, not the cost per step.  If the
LAMMPS build lacks GRANULAR or coul/cut, the script says so and compares only what both have.
Mind what the ratio includes besides the algorithms: the PyPI wheel is compiled for a
baseline x86-64 instruction set (scalar SSE2 in its coul/cut loop), while our Coulomb loop
picks an AVX2 or AVX-512 clone at run time (csrc/coulomb.c); a LAMMPS built from source for
the machine could be faster.

Coulomb splitting (``--coulomb-every M``, M > 0; default 0 = everything above, unchanged):

- ours: fast mode (``mode="fast"``) with ``ContactParams(fast_coulomb_every=M,
  switch_gap=1e3)``: the Coulomb forces of the far pairs (all but the near pairs of the Verlet
  list, closer than 1.2 d at its last rebuild) are summed once every M midpoint steps and
  applied as impulses at the ends of those M steps (Strang splitting, impulse r-RESPA); the
  contact forces and the Coulomb forces of the near pairs are in every midpoint step.  The
  switch gap, far larger than the initial gap, keeps the whole run in the resolved DEM (no
  rigid-body phase); the run is checked to have had no rigid steps and exactly the requested
  number of resolved steps.  Fast mode also takes its own largest step (``fast_dt_factor``)
  and step rule; LAMMPS again gets our mean step.  The CPU time of our loop is that of the
  K-step call less a call of one Coulomb period (M steps).
- LAMMPS: the "full" run above (velocity Verlet, all forces every step) and "full_respa", the
  same input with ``run_style respa 2 M hybrid 1 2``: granular (sub-style 1) on the inner
  level, coul/cut (sub-style 2) on the outer level, M inner steps per outer step; the outer
  step is ``timestep``, so it is M x our mean step, and the run is K / M outer steps (the
  step count K is made a multiple of M).  The log is checked for "Respa levels", and every
  LAMMPS time is reported per inner step.
- fairness: LAMMPS' rRESPA is the same splitting as ours, half-kicks of the outer-level
  (Coulomb) forces at the ends of M inner velocity-Verlet steps of the inner-level (contact)
  forces, so both do one O(N^2) Coulomb sum per M steps.  What remains different: our inner
  step is the explicit midpoint step with two contact evaluations, LAMMPS' is velocity Verlet
  with one; the Coulomb forces of our near pairs (the Verlet list, a few per particle) are on
  the inner level, LAMMPS puts all Coulomb on the outer level.
- reported: per step only.  A "force evaluation" is no longer one thing (per step: ours 2
  contact evaluations + 1/M Coulomb sums; LAMMPS Verlet 1 + 1; LAMMPS rRESPA 1 + 1/M), so no
  per-evaluation ratio is formed: the ratios are LAMMPS' time per (inner) step / ours, against
  LAMMPS' Verlet and against its rRESPA, from wall and CPU times as above; pair/s = Coulomb
  sums per step x P / step time.  The measurements and checks listed under "Also measured"
  stay as without the splitting; the force check of the initial state is repeated for the
  rRESPA input.

LAMMPS comes from a separate environment or from the interpreter that runs this script::

    python -m venv LMPENV && LMPENV/bin/pip install 'lammps[mpi]'
    python bench/compare_lammps.py --lammps-python LMPENV/bin/python

or, with ``pip install 'lammps[mpi]'`` into this interpreter's environment (it adds only the
``lammps`` and ``mpich`` wheels), simply ``python bench/compare_lammps.py``.

Usage::

    python bench/compare_lammps.py [--json PATH] [--sizes 200,1000,2000] [--steps K]
                                   [--repeats R] [--seed S] [--q Q] [--v V]
                                   [--lammps-python PATH] [--lammps-skin SKIN]
                                   [--coulomb-every M]
"""

from __future__ import annotations

import os

# one core for both codes; set before numpy, the core or LAMMPS load an OpenMP runtime
os.environ["OMP_NUM_THREADS"] = "1"

import argparse  # noqa: E402
import datetime as _dt  # noqa: E402
import importlib.util  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import re  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from typing import Any  # noqa: E402

DEFAULT_SIZES = (200, 1000, 2000)
DEFAULT_PAIR_STEP_BUDGET = 4e8  #: steps * P per measurement for the automatic step count
DIMER_SPEED = 1.111  #: default free speed [d/tau] (two dimers, oc07_intermediate, section 8)
EVALS_PER_STEP = {"ours": 2, "lammps": 1}  #: explicit midpoint vs velocity Verlet
_EVAL_RATIO = EVALS_PER_STEP["ours"] / EVALS_PER_STEP["lammps"]
SPLIT_SWITCH_GAP = 1e3  #: [d] > any initial gap: fast mode stays in the resolved DEM
SPLIT_DEFINITIONS = {  #: the JSON record's definitions with --coulomb-every M > 0
    "coulomb_every": "M: ours fast mode with fast_coulomb_every = M, LAMMPS full_respa = "
    "run_style respa 2 M hybrid 1 2 (granular inner, coul/cut outer), timestep M x dt, "
    "steps / M outer steps",
    "step_time": "per (inner) step; no eval_time and no per-evaluation ratio",
    "contact_evals_per_step": "ours 2 (midpoint), LAMMPS 1",
    "coulomb_sums_per_step": "ours 1/M (far pairs; near pairs every step), LAMMPS Verlet 1, "
    "rRESPA 1/M",
    "pair_evals_per_second": "coulomb_sums_per_step * P / step time",
    "ratio_per_step": "LAMMPS Verlet step_time / our step_time",
    "respa_ratio_per_step": "LAMMPS rRESPA step_time per inner step / our step_time",
    "cpu_*": "the same from CPU times (our loop: CPU time of the K-step call less that of a "
    "call of one Coulomb period, M steps)",
}

INSTALL_HINT = """\
LAMMPS is not importable by {python}.
Install the PyPI wheel, either into this environment (adds only the lammps and mpich wheels):
    {python} -m pip install 'lammps[mpi]'
or into a separate virtual environment, and point this benchmark at its interpreter:
    python3 -m venv LMPENV
    LMPENV/bin/pip install 'lammps[mpi]'
    {script} --lammps-python LMPENV/bin/python"""


# ---------------------------------------------------------------------------------------------
# LAMMPS half: runs in a child process (this file with --lammps-worker), needs only the
# standard library and the lammps module, never pyhybrid or numpy.
# ---------------------------------------------------------------------------------------------


def _preload_mpich() -> bool:
    """The PyPI wheel links libmpi.so.12 but does not put the mpich wheel's copy on the
    loader path (its ``lmp`` launcher sets LD_LIBRARY_PATH instead): load it globally first."""
    import ctypes
    from importlib import metadata

    try:
        files = metadata.files("mpich") or []
    except metadata.PackageNotFoundError:
        return False
    for f in files:
        if re.search(r"libmpi\.so\.12$", str(f)):
            ctypes.CDLL(str(f.locate()), mode=ctypes.RTLD_GLOBAL)
            return True
    return False


def _lammps_instance(log: str) -> Any:
    from lammps import lammps

    args = ["-log", log, "-screen", "none", "-nocite"]
    try:
        return lammps(cmdargs=args)
    except OSError as exc:
        if "libmpi" not in str(exc) or not _preload_mpich():
            raise OSError(
                f"{exc}: the lammps wheel needs an MPI library; install it with "
                "pip install 'lammps[mpi]'"
            ) from exc
        return lammps(cmdargs=args)


def _lammps_info(tmp: str) -> dict[str, Any]:
    from importlib import metadata

    log = os.path.join(tmp, "probe.log")
    lmp = _lammps_instance(log)
    pair_styles = set(lmp.available_styles("pair"))
    fix_styles = set(lmp.available_styles("fix"))
    info = {
        "version": lmp.version(),
        "packages": list(lmp.installed_packages),
        "has_granular": lmp.has_package("GRANULAR") and "granular" in pair_styles,
        "has_coul_cut": "coul/cut" in pair_styles,
        "has_hybrid_overlay": "hybrid/overlay" in pair_styles,
        "has_nve_sphere": "nve/sphere" in fix_styles,
        "mpi_support": bool(lmp.has_mpi_support),
        "os_compiler": lmp.get_os_info(),
        "accelerators": lmp.accelerator_config,
    }
    lmp.close()
    with open(log) as fh:
        head = fh.readline().strip()
    info["version_string"] = head  # e.g. "LAMMPS (22 Jul 2025 - Update 4)"
    try:
        info["pip_version"] = metadata.version("lammps")
    except metadata.PackageNotFoundError:
        info["pip_version"] = None
    info["python"] = platform.python_version()
    return info


def _write_data(path: str, sysd: dict[str, Any], margin: float) -> float:
    """LAMMPS data file of the system (atom_style hybrid sphere charge); returns the Coulomb
    cutoff that covers every pair for the whole run."""
    pos, vel, omega, q = sysd["pos"], sysd["vel"], sysd["omega"], sysd["charge"]
    n = len(pos)
    lo = [min(p[a] for p in pos) - margin for a in range(3)]
    hi = [max(p[a] for p in pos) + margin for a in range(3)]
    diag = math.sqrt(sum((h - lw) ** 2 for h, lw in zip(hi, lo, strict=True)))
    density = 6.0 / math.pi  # mass 1 for diameter 1 (then set exactly with "set ... mass")
    with open(path, "w") as fh:
        fh.write("two agglomerates (natural units: d = 1, m = 1, q_ref = 1)\n\n")
        fh.write(f"{n} atoms\n1 atom types\n")
        for a, ax in enumerate("xyz"):
            fh.write(f"{lo[a]!r} {hi[a]!r} {ax}lo {ax}hi\n")
        fh.write("\nAtoms # hybrid sphere charge\n\n")
        for i in range(n):  # id type x y z diameter density q
            x = pos[i]
            fh.write(f"{i + 1} 1 {x[0]!r} {x[1]!r} {x[2]!r} 1.0 {density!r} {q[i]!r}\n")
        fh.write("\nVelocities\n\n")
        for i in range(n):  # id vx vy vz wx wy wz
            v, w = vel[i], omega[i]
            fh.write(f"{i + 1} {v[0]!r} {v[1]!r} {v[2]!r} {w[0]!r} {w[1]!r} {w[2]!r}\n")
    return 2.0 * diag  # > any pair distance while no particle leaves the margin


def lammps_input(variant: str, sysd: dict[str, Any], cfg: dict[str, Any], data: str,
                 rc: float) -> list[str]:  # fmt: skip
    """The LAMMPS commands of one measurement (variant: full, full_respa, coul or granular).
    full_respa: rRESPA with cfg["respa_inner_steps"] = M inner steps per outer step, the
    outer step (LAMMPS' timestep) M x sysd["dt"]; run it for sysd["steps"] / M steps."""
    n = len(sysd["pos"])
    inner = int(cfg.get("respa_inner_steps") or 0) if variant == "full_respa" else 1
    if inner < 1 or sysd["steps"] % inner:
        raise ValueError(f"{variant}: {sysd['steps']} steps are no multiple of {inner}")
    p = cfg["params"]
    one = n + 16  # neighbours of one atom: all others for the Coulomb list
    gran = (
        f"hertz {p['k_n']!r} {p['gamma_n']!r} damping viscoelastic "
        f"tangential linear_history {p['k_t']!r} {cfg['x_gamma_t']!r} {p['mu_t']!r} "
        f"rolling sds {p['k_r']!r} {p['gamma_r']!r} {p['mu_r']!r} "
        f"twisting sds {p['k_s']!r} {p['gamma_s']!r} {p['mu_s'] * p['torsion_length']!r} "
        "limit_damping"
    )
    cmds = [
        "units lj",  # qqr2e = 1, dielectric 1: F = q_i q_j / r^2 (Gaussian, section 0)
        "atom_style hybrid sphere charge",
        "atom_modify map array",
        "boundary s s s",
        "newton on",
        "comm_modify vel yes",
        f"read_data {data}",
        "set group all mass 1.0",
        f"neighbor {cfg['skin']!r} bin",
        f"neigh_modify delay 0 every 1 check yes one {one} page {max(100000, 10 * one)}",
        f"timestep {inner * sysd['dt']!r}",
    ]
    if variant in ("full", "full_respa"):
        cmds += [f"pair_style hybrid/overlay granular coul/cut {rc!r}",
                 f"pair_coeff * * granular {gran}", "pair_coeff * * coul/cut"]  # fmt: skip
    elif variant == "coul":
        cmds += [f"pair_style coul/cut {rc!r}", "pair_coeff * *"]
    elif variant == "granular":
        cmds += ["pair_style granular", f"pair_coeff * * {gran}"]
    else:
        raise ValueError(variant)
    if variant in ("full", "full_respa"):
        cmds.append("fix integrate all nve/sphere")
    if variant == "full_respa":  # granular (sub-style 1) inner, coul/cut (2) outer level
        cmds.append(f"run_style respa 2 {inner} hybrid 1 2")
    # else no time integration: the state stays the initial one and every step is one force
    # evaluation of that pair style alone (Coulomb without contacts would collapse the
    # agglomerates, contacts without Coulomb would spring them apart)
    cmds += [
        "compute erot all erotate/sphere",
        "thermo_style custom step ke c_erot pe",
        "thermo_modify norm no",
        f"thermo {sysd['steps'] // inner}",
    ]
    return cmds


_SECTIONS = ("Pair", "Bond", "Kspace", "Neigh", "Comm", "Output", "Modify", "Other")


def _parse_log(path: str) -> dict[str, Any]:
    """Loop time and timing breakdown of the last run in a LAMMPS log."""
    with open(path) as fh:
        text = fh.read()
    loops = list(re.finditer(r"Loop time of (\S+) on (\d+) procs for (\d+) steps", text))
    if not loops:
        raise RuntimeError(f"no 'Loop time' in the LAMMPS log:\n{text[-2000:]}")
    m = loops[-1]
    tail = text[m.start() :]
    respa = re.search(r"Respa levels:\n((?:[ \t]+\d+ = .*\n)+)", text)
    out: dict[str, Any] = {"loop_time": float(m.group(1)), "procs": int(m.group(2)),
                           "steps": int(m.group(3))}  # fmt: skip
    cpu = re.search(r"([\d.]+)% CPU use", tail)
    if cpu:  # share of the loop's wall time the process was on a CPU
        out["cpu_use"] = float(cpu.group(1)) / 100.0
        out["loop_cpu_time"] = out["loop_time"] * out["cpu_use"]
    for line in tail.splitlines():
        cols = [c.strip() for c in line.split("|")]
        if len(cols) >= 3 and cols[0] in _SECTIONS and cols[2]:
            out[cols[0].lower()] = float(cols[2])  # the "avg time" column (serial: all equal)
    for key, pat in (("neighbor_builds", r"Neighbor list builds = (\d+)"),
                     ("dangerous_builds", r"Dangerous builds = (\d+)"),
                     ("total_neighbors", r"Total # of neighbors = (\d+)")):  # fmt: skip
        s = re.search(pat, tail)
        if s:
            out[key] = int(s.group(1))
    if respa:  # e.g. {"1": "bond ... hybrid-1", "2": "hybrid-2 kspace"}
        out["respa_levels"] = dict(
            ln.strip().split(" = ", 1) for ln in respa.group(1).splitlines() if ln.strip()
        )
    return out


def _lammps_measure(variant: str, sysd: dict[str, Any], cfg: dict[str, Any], tmp: str,
                    want_forces: bool) -> dict[str, Any]:  # fmt: skip
    data = os.path.join(tmp, f"system{len(sysd['pos'])}.data")
    rc = _write_data(data, sysd, cfg["box_margin"])
    log = os.path.join(tmp, "run.log")
    lmp = _lammps_instance(log)
    cmds = lammps_input(variant, sysd, cfg, data, rc)
    out: dict[str, Any] = {"variant": variant, "coulomb_cutoff": rc}
    try:
        for c in cmds:
            lmp.command(c)
        n = lmp.get_natoms()
        if want_forces:
            lmp.command("run 0")
            f, t = lmp.gather_atoms("f", 1, 3), lmp.gather_atoms("torque", 1, 3)
            out["forces0"] = [list(f[3 * k : 3 * k + 3]) for k in range(n)]
            out["torques0"] = [list(t[3 * k : 3 * k + 3]) for k in range(n)]
        inner = int(cfg["respa_inner_steps"]) if variant == "full_respa" else 1
        t0 = time.perf_counter()
        lmp.command(f"run {sysd['steps'] // inner}")
        out["wall_run"] = time.perf_counter() - t0
        out["natoms_end"] = lmp.get_natoms()
        out["ke_end"] = lmp.get_thermo("ke")
        out["pe_end"] = lmp.get_thermo("pe")
        out["erot_end"] = lmp.extract_compute("erot", 0, 0)
    finally:
        lmp.close()
    out.update(_parse_log(log))
    if variant == "full_respa":  # LAMMPS counts outer steps: report per inner step
        levels = out.get("respa_levels", {})
        if "hybrid-1" not in levels.get("1", "") or "hybrid-2" not in levels.get("2", ""):
            raise RuntimeError(f"rRESPA was not active as asked (Respa levels {levels})")
        out["inner_steps_per_outer"] = inner
        out["outer_steps"] = out["steps"]
        out["steps"] = out["outer_steps"] * inner
    out["commands"] = [c.replace(data, "SYSTEM.data") for c in cmds]
    return out


def lammps_worker(in_path: str, out_path: str) -> int:
    with open(in_path) as fh:
        job = json.load(fh)
    cfg = job["config"]
    with tempfile.TemporaryDirectory(prefix="compare_lammps_") as tmp:
        try:
            info = _lammps_info(tmp)
        except (ImportError, OSError) as exc:
            print(f"cannot start LAMMPS: {exc}", file=sys.stderr)
            return 3
        result: dict[str, Any] = {"lammps": info, "sizes": []}
        if job.get("probe_only"):
            with open(out_path, "w") as fh:
                json.dump(result, fh)
            return 0
        variants = list(job["variants"])
        for sysd in job["systems"]:
            rec: dict[str, Any] = {"n_total": len(sysd["pos"]), "variants": {}}
            for var in variants:
                reps = []
                for r in range(cfg["repeats"]):
                    reps.append(_lammps_measure(var, sysd, cfg, tmp, want_forces=(r == 0)))
                    print(f"  LAMMPS N = {len(sysd['pos'])} {var}: "
                          f"{reps[-1]['loop_time']:.3f} s for {sysd['steps']} steps",
                          file=sys.stderr, flush=True)  # fmt: skip
                rec["variants"][var] = reps
            result["sizes"].append(rec)
    with open(out_path, "w") as fh:
        json.dump(result, fh)
    return 0


# ---------------------------------------------------------------------------------------------
# Driver and our half (pyhybrid, numpy).
# ---------------------------------------------------------------------------------------------


def _sizes(text: str) -> list[int]:
    try:
        sizes = [int(s) for s in text.split(",") if s.strip()]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--sizes must be integers, got {text!r}") from exc
    if not sizes or min(sizes) < 2 or any(s % 2 for s in sizes):
        raise argparse.ArgumentTypeError(f"--sizes must be even integers >= 2, got {text!r}")
    return sizes


def _nonneg_int(text: str) -> int:
    k = int(text)
    if k < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return k


def _pos_int(text: str) -> int:
    k = int(text)
    if k < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text!r}")
    return k


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("--json", metavar="PATH", help="write the full record to this JSON file")
    p.add_argument("--sizes", type=_sizes, default=list(DEFAULT_SIZES),
                   help="total particles N (two agglomerates of N/2), comma-separated "
                        "(default: " + ",".join(map(str, DEFAULT_SIZES)) + ")")  # fmt: skip
    p.add_argument("--steps", type=_pos_int, default=None, metavar="K",
                   help="steps per measurement (default: about --pair-step-budget / P, "
                        "between 100 and 10000)")  # fmt: skip
    p.add_argument("--pair-step-budget", type=float, default=DEFAULT_PAIR_STEP_BUDGET,
                   help="steps * pairs per measurement for the automatic step count "
                        "(default %(default)g)")  # fmt: skip
    p.add_argument(
        "--repeats",
        type=_pos_int,
        default=3,
        metavar="R",
        help="repeats of every measurement, the fastest is kept (default 3)",
    )
    p.add_argument("--seed", type=int, default=1, metavar="S", help="base seed (default 1)")
    p.add_argument("--q", type=float, default=1.0, help="charge factor (default 1.0)")
    p.add_argument(
        "--v",
        type=float,
        default=DIMER_SPEED,
        help="free relative speed [d/tau] (default %(default)s)",
    )
    p.add_argument(
        "--lammps-python",
        metavar="PATH",
        help="Python interpreter that can import lammps (default: this one)",
    )
    p.add_argument(
        "--lammps-skin",
        type=float,
        default=0.3,
        help="LAMMPS neighbour skin [d] (default %(default)s)",
    )
    p.add_argument("--coulomb-every", type=_nonneg_int, default=0, metavar="M",
                   help="Coulomb splitting: ours in fast mode with fast_coulomb_every=M, "
                        "LAMMPS with velocity Verlet and with rRESPA (M inner steps per "
                        "outer step); per-step ratios only (default 0: no splitting)")  # fmt: skip
    p.add_argument("--lammps-worker", nargs=2, metavar=("IN", "OUT"), help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.lammps_worker is None and not (args.v > 0 and math.isfinite(args.v)):
        p.error("--v must be positive")
    k = args.coulomb_every
    if k > 0 and args.steps is not None and args.steps % k:
        p.error(f"--steps must be a multiple of --coulomb-every {k}, got {args.steps}")
    return args


def step_count(n_total: int, args: argparse.Namespace) -> int:
    if args.steps is not None:
        return int(args.steps)
    pairs = n_total * (n_total - 1) // 2
    steps = int(min(10_000, max(100, round(args.pair_step_budget / pairs))))
    k = args.coulomb_every
    return max(k, k * round(steps / k)) if k > 0 else steps  # a multiple of M for rRESPA


def build_system(n_total: int, args: argparse.Namespace, params: Any) -> dict[str, Any]:
    """Two ballistic agglomerates of n_total/2 placed as at the start of a collision
    (physics.md section 7; the same arithmetic as the core's hyb_collide setup)."""
    import numpy as np

    import pyhybrid as ph
    from pyhybrid.aggregation import ballistic_agglomerate

    rng = np.random.default_rng(np.random.SeedSequence([args.seed, n_total]))
    n = n_total // 2
    a = ballistic_agglomerate(n, args.q, rng, params=params)
    b = ballistic_agglomerate(n, args.q, rng, params=params)
    v = float(args.v)
    b_imp = ph.max_impact_parameter(a, b, v) * math.sqrt(rng.random())
    rot_a, rot_b = ph.random_rotation(rng), ph.random_rotation(rng)
    ma, mb = float(a.size), float(b.size)
    mt = ma + mb
    m_red = ma * mb / mt
    d_init = params.d_init_factor * max(a.extent, b.extent)
    v_init = math.sqrt(v * v - 2.0 * a.charge * b.charge / (m_red * d_init))
    v_perp = b_imp * v / d_init
    v_rad = math.sqrt(v_init * v_init - v_perp * v_perp)
    r_rel, u_rel = np.array([d_init, 0.0, 0.0]), np.array([-v_rad, v_perp, 0.0])
    parts = []
    for body, rot, sgn, mo in ((a, rot_a, -1.0, mb), (b, rot_b, 1.0, ma)):
        X, V = sgn * mo / mt * r_rel, sgn * mo / mt * u_rel
        parts.append((body.positions @ rot.T + X, body.velocities @ rot.T + V,
                      body.angular_velocities @ rot.T))  # fmt: skip
    pos = np.concatenate([p[0] for p in parts])
    pairs = np.concatenate([a.contacts, b.contacts + a.size]).astype(np.int32)
    springs = []
    for body, rot in ((a, rot_a), (b, rot_b)):  # xi_t, xi_r rotate with their body
        sp = np.array(body.springs, dtype=float).reshape(-1, 7)
        springs.append(np.hstack([sp[:, 0:3] @ rot.T, sp[:, 3:6] @ rot.T, sp[:, 6:7]]))
    springs = np.concatenate(springs)
    swap = pairs[:, 0] > pairs[:, 1]  # the core stores (i < j); swapping negates xi_t
    pairs[swap] = pairs[swap][:, ::-1]
    springs[swap, 0:3] *= -1.0
    return {
        "a": a, "b": b, "v": v, "impact_parameter": b_imp, "rotations": (rot_a, rot_b),
        "pos": pos,
        "vel": np.concatenate([p[1] for p in parts]),
        "omega": np.concatenate([p[2] for p in parts]),
        "charge": np.concatenate([a.charges, b.charges]),
        "pairs": pairs, "springs": springs,
        "d_init": d_init, "v_init": v_init,
    }  # fmt: skip


def _state(sysd: dict[str, Any], contacts: bool = True) -> Any:
    from pyhybrid import core

    if contacts:
        return core.State.make(sysd["pos"], sysd["vel"], sysd["omega"], sysd["charge"],
                               sysd["pairs"], sysd["springs"])  # fmt: skip
    return core.State.make(sysd["pos"], sysd["vel"], sysd["omega"], sysd["charge"])


def _time_call(fn: Any, min_time: float = 0.1, repeats: int = 5) -> tuple[float, float]:
    """Wall and process CPU seconds per call of fn(): the fastest of `repeats` blocks of at
    least min_time each, for each clock."""
    fn()
    reps = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(reps):
            fn()
        if time.perf_counter() - t0 >= min_time:
            break
        reps *= 2
    wall = cpu = math.inf
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(reps):
            fn()
        wall = min(wall, (time.perf_counter() - t0) / reps)
        cpu = min(cpu, (time.process_time() - c0) / reps)
    return wall, cpu


def ours_once(sysd: dict[str, Any], steps: int, params: Any, mode: str = "paper",
              cpu_base_steps: int = 1) -> dict[str, Any]:  # fmt: skip
    """One measurement of our collision loop: K steps through pyhybrid.collide (wall time of
    the core's loop), and the process CPU time of the loop (the whole call less one of
    cpu_base_steps steps).  In fast mode the run must stay in the resolved DEM throughout."""
    import pyhybrid as ph
    from pyhybrid import core

    bodies = [core.State.make(x.positions, x.velocities, x.angular_velocities, x.charges,
                              x.contacts, x.springs) for x in (sysd["a"], sysd["b"])]  # fmt: skip

    def raw(k: int) -> tuple[float, float]:
        """Process CPU time of the core's collision call (without the Python-side fragment
        objects of pyhybrid.collide) and the core's wall time of its loop."""
        c0 = time.process_time()
        r = core.collide_raw(params, *bodies, sysd["v"], sysd["impact_parameter"],
                             *sysd["rotations"], mode=mode, max_steps=k)  # fmt: skip
        cpu = time.process_time() - c0
        _check_resolved(r.stats, k, mode)
        return cpu, r.stats["wall_time_resolved"]

    res = ph.collide(sysd["a"], sysd["b"], sysd["v"], impact_parameter=sysd["impact_parameter"],
                     rotations=sysd["rotations"], params=params, mode=mode,
                     max_steps=steps)  # fmt: skip
    _check_resolved(res.stats, steps, mode)
    # CPU time of the loop alone: a K-step call less a short call (same setup and output:
    # 1 step, or one Coulomb period with the splitting); the core reports only wall time
    (cpu_k, wall_k), (cpu_1, wall_1) = raw(steps), raw(cpu_base_steps)
    s = res.stats
    return {
        "steps": s["steps"],
        "capped": s["capped"],
        "loop_time": s["wall_time_resolved"],
        "call_wall_time": s["wall_time"],
        "cpu_time": cpu_k,
        "cpu_time_1_step": cpu_1,
        "cpu_base_steps": cpu_base_steps,
        "loop_cpu_time": cpu_k - cpu_1,
        "loop_cpu_use": (cpu_k - cpu_1) / (wall_k - wall_1),
        "simulated_time": s["simulated_time"],
        "dt_min": s["dt_min"],
        "energies_initial": s["energies_initial"],
        "energies_final": s["energies_final"],
        "n_fragments": s["n_fragments"],
        "resolved_steps": s["resolved_steps"],
        "rigid_steps": s["rigid_steps"],
    }


def _check_resolved(stats: dict[str, Any], steps: int, mode: str) -> None:
    """Fast mode: the whole run must be resolved DEM steps (no rigid-body phase), exactly the
    number asked for, or the step would not be the one LAMMPS integrates."""
    if mode == "paper":
        return
    if stats["rigid_steps"] != 0 or stats["resolved_steps"] != steps:
        raise RuntimeError(
            f"fast mode ran {stats['resolved_steps']} resolved and {stats['rigid_steps']} "
            f"rigid steps, not {steps} resolved ones (raise the switch gap)"
        )


def ours_summary(sysd: dict[str, Any], runs: list[dict[str, Any]], params: Any,
                 overhead: tuple[float, float]) -> dict[str, Any]:  # fmt: skip
    from pyhybrid import core

    best = min(runs, key=lambda r: r["loop_time"] / max(r["steps"], 1))
    cpu_best = min(runs, key=lambda r: r["loop_cpu_time"])
    full_state, coul_state = _state(sysd), _state(sysd, contacts=False)
    t_full = _time_call(lambda: core.forces(params, full_state))
    t_coul = _time_call(lambda: core.forces(params, coul_state))
    return {
        "runs": runs,
        "steps": best["steps"],
        "step_time": best["loop_time"] / best["steps"],
        "cpu_step_time": cpu_best["loop_cpu_time"]
        / max(cpu_best["steps"] - cpu_best["cpu_base_steps"], 1),
        "cpu_use": cpu_best["loop_cpu_use"],
        "mean_dt": runs[0]["simulated_time"] / runs[0]["steps"],
        "force_routine_time": t_full[0] - overhead[0],
        "coulomb_routine_time": t_coul[0] - overhead[0],
        "force_routine_cpu_time": t_full[1] - overhead[1],
        "coulomb_routine_cpu_time": t_coul[1] - overhead[1],
        "force_call_overhead": overhead[0],
    }


def _setup_check(sysd: dict[str, Any], ours: dict[str, Any], params: Any) -> float:
    """Largest relative difference between the energies of our reconstruction of the initial
    state and those the core reported for its own setup (should be round-off)."""
    from pyhybrid import core

    mine = core.energies(params, _state(sysd))
    theirs = ours["runs"][0]["energies_initial"]
    scale = max(abs(x) for x in theirs.values()) or 1.0
    return max(abs(mine[k] - theirs[k]) for k in theirs) / scale


def _force_check(sysd: dict[str, Any], lmp: dict[str, Any], params: Any,
                 contacts: bool) -> dict[str, float]:  # fmt: skip
    """Our forces and torques of the initial state against LAMMPS' step-0 forces."""
    import numpy as np

    from pyhybrid import core

    F, T, _ = core.forces(params, _state(sysd, contacts))
    Fl, Tl = np.asarray(lmp["forces0"]), np.asarray(lmp["torques0"])
    fscale = float(np.abs(F).max())
    return {
        "max_force": fscale,
        "max_abs_force_diff": float(np.abs(F - Fl).max()),
        "rel_force_diff": float(np.abs(F - Fl).max() / fscale),
        "max_abs_torque_ours": float(np.abs(T).max()),
        "max_abs_torque_lammps": float(np.abs(Tl).max()),
    }


def _best(reps: list[dict[str, Any]]) -> dict[str, Any]:
    return min(reps, key=lambda r: r["loop_time"] / r["steps"])


def _split_counts(name: str, coulomb_every: int) -> dict[str, Any]:
    """Evaluations per step with the Coulomb splitting (M > 0): contact evaluations and
    O(N^2) Coulomb sums; a single count per step does not exist, hence no eval_time."""
    k = coulomb_every
    contact, coul = {"ours": (2, 1 / k), "full": (1, 1), "full_respa": (1, 1 / k)}[name]
    return {"evals_per_step": None, "contact_evals_per_step": contact,
            "coulomb_sums_per_step": coul}  # fmt: skip


def summarise(n_total: int, sysd: dict[str, Any], ours: dict[str, Any],
              lmp: dict[str, Any] | None, params: Any,
              coulomb_every: int = 0) -> dict[str, Any]:  # fmt: skip
    """One row of the tables.  coulomb_every = M > 0: our run used the Coulomb splitting,
    LAMMPS ran full (Verlet) and full_respa; only per-step ratios are formed."""
    pairs = n_total * (n_total - 1) // 2
    split = coulomb_every > 0
    row: dict[str, Any] = {
        "n_total": n_total,
        "n_per_agglomerate": n_total // 2,
        "pairs": pairs,
        "internal_contacts": int(len(sysd["pairs"])),
        "steps": ours["steps"],
        "dt": ours["mean_dt"],
        "d_init": sysd["d_init"],
        "impact_parameter": sysd["impact_parameter"],
        "setup_energy_rel_diff": _setup_check(sysd, ours, params),
        "ours": {
            "step_time": ours["step_time"],
            "evals_per_step": EVALS_PER_STEP["ours"],
            "eval_time": ours["step_time"] / EVALS_PER_STEP["ours"],
            "cpu_step_time": ours["cpu_step_time"],
            "cpu_use": ours["cpu_use"],
            "pair_evals_per_second": EVALS_PER_STEP["ours"] * pairs / ours["step_time"],
            "force_routine_time": ours["force_routine_time"],
            "coulomb_routine_time": ours["coulomb_routine_time"],
            "force_routine_cpu_time": ours["force_routine_cpu_time"],
            "coulomb_routine_cpu_time": ours["coulomb_routine_cpu_time"],
            "force_call_overhead": ours["force_call_overhead"],
            "runs": ours["runs"],
        },
    }
    if split:
        row["coulomb_every"] = coulomb_every
        o = row["ours"]
        o.update(_split_counts("ours", coulomb_every), eval_time=None)
        o["pair_evals_per_second"] = o["coulomb_sums_per_step"] * pairs / o["step_time"]
    if lmp is None:
        return row
    var = lmp["variants"]
    row["lammps"] = {}
    for name, reps in var.items():
        b = _best(reps)
        with_cpu = [r for r in reps if "loop_cpu_time" in r and "pair" in r]
        bc = min(with_cpu, key=lambda r: r["loop_cpu_time"] / r["steps"]) if with_cpu else None
        per = {k: b[k] / b["steps"] for k in ("loop_time", *[s.lower() for s in _SECTIONS])
               if k in b}  # fmt: skip
        row["lammps"][name] = {
            "step_time": per["loop_time"],
            "per_step": per,
            "evals_per_step": EVALS_PER_STEP["lammps"],
            "eval_time": per["loop_time"] / EVALS_PER_STEP["lammps"],
            "pair_evals_per_second": (
                EVALS_PER_STEP["lammps"] * pairs / per["loop_time"] if name != "granular" else None
            ),  # fmt: skip
            "cpu_step_time": bc["loop_cpu_time"] / bc["steps"] if bc else None,
            "cpu_use": bc.get("cpu_use") if bc else None,
            "pair_cpu_time": bc["pair"] * bc["cpu_use"] / bc["steps"] if bc else None,
            "neighbor_builds": b.get("neighbor_builds"),
            "dangerous_builds": b.get("dangerous_builds"),
            "total_neighbors": b.get("total_neighbors"),
            "natoms_end": b.get("natoms_end"),
            "energies_end": {
                "translational": b["ke_end"],
                "rotational": b["erot_end"],
                "pair": b["pe_end"],
            },  # fmt: skip
            "repeats": [
                {k: v for k, v in r.items() if k not in ("forces0", "torques0")} for r in reps
            ],  # fmt: skip
        }
        if split and name in ("full", "full_respa"):
            lr = row["lammps"][name]
            lr.update(_split_counts(name, coulomb_every), eval_time=None)
            lr["pair_evals_per_second"] = lr["coulomb_sums_per_step"] * pairs / lr["step_time"]
            if name == "full_respa":
                lr["respa_levels"] = b.get("respa_levels")
                lr["outer_steps"] = b.get("outer_steps")
    o = row["ours"]
    fin = ours["runs"][0]["energies_final"]
    row["ours"]["energies_end"] = {"translational": fin["translational"],
                                   "rotational": fin["rotational"],
                                   "coulomb": fin["coulomb"]}  # fmt: skip
    if "full" in var:
        f = row["lammps"]["full"]
        if not split:
            row["ratio_per_eval"] = f["eval_time"] / o["eval_time"]
        row["ratio_per_step"] = f["step_time"] / o["step_time"]
        if f["cpu_step_time"]:
            row["cpu_ratio_per_step"] = f["cpu_step_time"] / o["cpu_step_time"]
            if not split:
                row["cpu_ratio_per_eval"] = row["cpu_ratio_per_step"] * _EVAL_RATIO
        row["force_check"] = _force_check(sysd, var["full"][0], params, contacts=True)
    if "full_respa" in var:
        f = row["lammps"]["full_respa"]
        row["respa_ratio_per_step"] = f["step_time"] / o["step_time"]
        if f["cpu_step_time"]:
            row["respa_cpu_ratio_per_step"] = f["cpu_step_time"] / o["cpu_step_time"]
        row["respa_force_check"] = _force_check(sysd, var["full_respa"][0], params,
                                                contacts=True)  # fmt: skip
    if "coul" in var:
        c = row["lammps"]["coul"]
        row["coulomb_only_ratio"] = c["per_step"]["pair"] / o["coulomb_routine_time"]
        # the coul/cut neighbour list must hold every pair (cutoff larger than the system)
        row["lammps_coul_all_pairs"] = c["total_neighbors"] == pairs
        if not row["lammps_coul_all_pairs"]:
            print(f"warning: N = {n_total}: LAMMPS' coul/cut list has {c['total_neighbors']} "
                  f"of the {pairs} pairs", file=sys.stderr)  # fmt: skip
        if c["pair_cpu_time"]:
            row["coulomb_only_cpu_ratio"] = c["pair_cpu_time"] / o["coulomb_routine_cpu_time"]
        if "full" not in var:
            row["ratio_per_eval"] = c["eval_time"] / o["eval_time"]
            row["ratio_per_step"] = c["step_time"] / o["step_time"]
            if c["cpu_step_time"]:
                row["cpu_ratio_per_step"] = c["cpu_step_time"] / o["cpu_step_time"]
                row["cpu_ratio_per_eval"] = row["cpu_ratio_per_step"] * _EVAL_RATIO
            row["force_check"] = _force_check(sysd, var["coul"][0], params, contacts=False)
    return row


def _run_worker(python: str, job: dict[str, Any]) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="compare_lammps_") as tmp:
        inp, out = os.path.join(tmp, "job.json"), os.path.join(tmp, "result.json")
        with open(inp, "w") as fh:
            json.dump(job, fh)
        env = dict(os.environ, OMP_NUM_THREADS="1")
        proc = subprocess.run([python, os.path.abspath(__file__), "--lammps-worker", inp, out],
                              env=env, stdin=subprocess.DEVNULL)  # fmt: skip
        if proc.returncode != 0 or not os.path.exists(out):
            raise RuntimeError(f"the LAMMPS worker failed (exit code {proc.returncode})")
        with open(out) as fh:
            return json.load(fh)


def _fmt(x: float | None, spec: str) -> str:
    if x is None or not math.isfinite(x):
        return format("-", ">" + spec.split(".")[0])
    return format(x, spec)


def print_tables(rows: list[dict[str, Any]], compared: str, coulomb_every: int = 0) -> None:
    print(f"\ncompared: {compared}")
    if coulomb_every > 0:
        _print_split_table(rows, coulomb_every)
    else:
        _print_step_table(rows)
    _print_breakdown(rows, coulomb_every)


def _print_step_table(rows: list[dict[str, Any]]) -> None:
    print(
        "time per force evaluation = time per step / evaluations per step "
        "(ours: explicit midpoint, 2; LAMMPS: velocity Verlet, 1)"
    )
    head = (f"{'N':>5} {'pairs':>8} {'steps':>6} {'dt':>8} | {'ours us/step':>12} "
            f"{'us/eval':>9} {'pair/s':>8} | {'LAMMPS us/step':>14} {'us/eval':>9} "
            f"{'pair/s':>8} | {'ratio/eval':>10} {'ratio/step':>10} | {'CPU r/eval':>10} "
            f"{'CPU r/step':>10}")  # fmt: skip
    print(head)
    print("-" * len(head))
    for r in rows:
        o = r["ours"]
        lm = r.get("lammps", {})
        lf = lm.get("full") or lm.get("coul")
        print(f"{r['n_total']:>5} {r['pairs']:>8} {r['steps']:>6} {r['dt']:>8.2e} | "
              f"{1e6 * o['step_time']:>12.1f} {1e6 * o['eval_time']:>9.1f} "
              f"{o['pair_evals_per_second']:>8.2e} | "
              f"{_fmt(lf and 1e6 * lf['step_time'], '14.1f')} "
              f"{_fmt(lf and 1e6 * lf['eval_time'], '9.1f')} "
              f"{_fmt(lf and lf['pair_evals_per_second'], '8.2e')} | "
              f"{_fmt(r.get('ratio_per_eval'), '10.2f')} "
              f"{_fmt(r.get('ratio_per_step'), '10.2f')} | "
              f"{_fmt(r.get('cpu_ratio_per_eval'), '10.2f')} "
              f"{_fmt(r.get('cpu_ratio_per_step'), '10.2f')}")  # fmt: skip
    print(
        "ratio = LAMMPS time / our time (> 1: ours is faster), from wall times (fastest "
        "repeat); CPU r = the same from process CPU times of the loops; pair/s = Coulomb "
        "pair evaluations per second (evaluations per step x P / step time)"
    )
    use = []
    for r in rows:
        lf = r.get("lammps", {}).get("full") or r.get("lammps", {}).get("coul")
        use.append(f"N={r['n_total']}: ours {100 * r['ours']['cpu_use']:.0f} %, LAMMPS "
                   f"{_fmt(lf and lf['cpu_use'] and 100 * lf['cpu_use'], '.0f')} %")  # fmt: skip
    print(
        "CPU time / wall time of the fastest loops (100 % = undisturbed; less: other work "
        "shared the CPU): " + "; ".join(use)
    )


def _print_split_table(rows: list[dict[str, Any]], k: int) -> None:
    """Per-step table of the Coulomb splitting: ours vs LAMMPS Verlet and rRESPA."""
    print(f"Coulomb splitting, M = {k}: per step only; evaluations per step: ours (fast mode, "
          f"midpoint) 2 contact + 1/{k} Coulomb sums, LAMMPS Verlet 1 + 1, LAMMPS rRESPA "
          f"1 + 1/{k} (LAMMPS times per inner step)")  # fmt: skip
    head = (f"{'N':>5} {'pairs':>8} {'steps':>6} {'dt':>8} | {'ours us/step':>12} "
            f"{'pair/s':>8} | {'Verlet us/step':>14} {'pair/s':>8} {'ratio':>6} "
            f"{'CPU r':>6} | {'rRESPA us/step':>14} {'pair/s':>8} {'ratio':>6} "
            f"{'CPU r':>6}")  # fmt: skip
    print(head)
    print("-" * len(head))
    for r in rows:
        o = r["ours"]
        lm = r.get("lammps", {})
        f, fr = lm.get("full"), lm.get("full_respa")
        print(f"{r['n_total']:>5} {r['pairs']:>8} {r['steps']:>6} {r['dt']:>8.2e} | "
              f"{1e6 * o['step_time']:>12.1f} {o['pair_evals_per_second']:>8.2e} | "
              f"{_fmt(f and 1e6 * f['step_time'], '14.1f')} "
              f"{_fmt(f and f['pair_evals_per_second'], '8.2e')} "
              f"{_fmt(r.get('ratio_per_step'), '6.2f')} "
              f"{_fmt(r.get('cpu_ratio_per_step'), '6.2f')} | "
              f"{_fmt(fr and 1e6 * fr['step_time'], '14.1f')} "
              f"{_fmt(fr and fr['pair_evals_per_second'], '8.2e')} "
              f"{_fmt(r.get('respa_ratio_per_step'), '6.2f')} "
              f"{_fmt(r.get('respa_cpu_ratio_per_step'), '6.2f')}")  # fmt: skip
    print(
        "ratio = LAMMPS time per step / our time per step (> 1: ours is faster), from wall "
        "times (fastest repeat); CPU r = the same from process CPU times of the loops; "
        "pair/s = Coulomb sums per step x P / step time"
    )
    use = []
    for r in rows:
        lm = r.get("lammps", {})
        parts = [f"ours {100 * r['ours']['cpu_use']:.0f} %"]
        for name, label in (("full", "Verlet"), ("full_respa", "rRESPA")):
            x = lm.get(name)
            parts.append(f"{label} {_fmt(x and x['cpu_use'] and 100 * x['cpu_use'], '.0f')} %")
        use.append(f"N={r['n_total']}: " + ", ".join(parts))
    print(
        "CPU time / wall time of the fastest loops (100 % = undisturbed; less: other work "
        "shared the CPU): " + "; ".join(use)
    )
    print(f"\nLAMMPS rRESPA ({k} inner steps per outer step), microseconds per inner step:")
    head = (f"{'N':>5} | {'Pair':>9} {'Neigh':>7} {'Modify':>7} {'Other':>7} {'builds':>6} "
            f"{'danger':>6} | {'dF/F t=0':>8} | levels")  # fmt: skip
    print(head)
    print("-" * len(head))
    for r in rows:
        fr = r.get("lammps", {}).get("full_respa")
        if not fr:
            continue
        ps = fr["per_step"]
        lv = "; ".join(f"{a} = {b}" for a, b in (fr.get("respa_levels") or {}).items())
        us = {key: 1e6 * ps[key] if key in ps else None for key in ("pair", "neigh", "modify",
                                                                     "other")}  # fmt: skip
        print(f"{r['n_total']:>5} | {_fmt(us['pair'], '9.1f')} {_fmt(us['neigh'], '7.1f')} "
              f"{_fmt(us['modify'], '7.1f')} {_fmt(us['other'], '7.1f')} "
              f"{_fmt(fr['neighbor_builds'], '6d')} {_fmt(fr['dangerous_builds'], '6d')} | "
              f"{_fmt(r.get('respa_force_check', {}).get('rel_force_diff'), '8.1e')} | "
              f"{lv}")  # fmt: skip


def _print_breakdown(rows: list[dict[str, Any]], coulomb_every: int) -> None:
    print("\nwhere the time goes (microseconds per step, or per call for our routines):")
    head = (f"{'N':>5} | {'ours 1 eval':>11} {'ours Coul':>9} | {'LAMMPS Pair':>11} "
            f"{'Neigh':>7} {'Modify':>7} {'Other':>7} {'builds':>6} | {'coul/cut':>9} "
            f"{'granular':>9} | {'Coul ratio':>10} {'CPU':>5} | {'dF/F t=0':>8} "
            f"{'setup':>8}")  # fmt: skip
    print(head)
    print("-" * len(head))
    for r in rows:
        o = r["ours"]
        lm = r.get("lammps", {})
        f, c, g = lm.get("full"), lm.get("coul"), lm.get("granular")

        def us(d: dict[str, Any] | None, key: str) -> float | None:
            return None if d is None or key not in d["per_step"] else 1e6 * d["per_step"][key]

        print(f"{r['n_total']:>5} | {1e6 * o['force_routine_time']:>11.1f} "
              f"{1e6 * o['coulomb_routine_time']:>9.1f} | {_fmt(us(f, 'pair'), '11.1f')} "
              f"{_fmt(us(f, 'neigh'), '7.1f')} {_fmt(us(f, 'modify'), '7.1f')} "
              f"{_fmt(us(f, 'other'), '7.1f')} "
              f"{_fmt(f and f['neighbor_builds'], '6d') if f else _fmt(None, '6')} | "
              f"{_fmt(us(c, 'pair'), '9.1f')} {_fmt(us(g, 'loop_time'), '9.1f')} | "
              f"{_fmt(r.get('coulomb_only_ratio'), '10.2f')} "
              f"{_fmt(r.get('coulomb_only_cpu_ratio'), '5.2f')} | "
              f"{_fmt(r.get('force_check', {}).get('rel_force_diff'), '8.1e')} "
              f"{r['setup_energy_rel_diff']:>8.1e}")  # fmt: skip
    print(
        "ours 1 eval / ours Coul: the core's force routine on the initial state with / "
        "without its contacts, less the call overhead; LAMMPS Pair..Other: timer sections "
        "of the full run per step, builds = neighbour list builds in the run; coul/cut = "
        "Pair time per step of coul/cut alone, granular = whole step of granular alone (both "
        "on the fixed initial state); "
        "Coul ratio = LAMMPS coul/cut Pair per step / our Coulomb routine per call (CPU: "
        "the same from CPU times); "
        "dF/F t=0 = max |F_ours - F_LAMMPS| / max |F| of the initial state; setup = "
        "energies of the reconstructed initial state vs the core's own setup (relative)"
    )
    print(
        "\nenergies after K steps (translational + rotational kinetic, Coulomb), "
        + ("ours vs LAMMPS full:" if coulomb_every <= 0 else "ours vs LAMMPS Verlet, rRESPA:")
    )
    for r in rows:
        f = r.get("lammps", {}).get("full") or r.get("lammps", {}).get("coul")
        if not f:
            continue
        eo = r["ours"]["energies_end"]
        others = [f] + ([r["lammps"]["full_respa"]] if "full_respa" in r["lammps"] else [])
        ends = [x["energies_end"] for x in others]
        kin = ", ".join(f"{e['translational'] + e['rotational']:.6g}" for e in ends)
        pot = ", ".join(f"{e['pair']:.8g}" for e in ends)
        print(f"  N = {r['n_total']}: kinetic {eo['translational'] + eo['rotational']:.6g} vs "
              f"{kin}, Coulomb {eo['coulomb']:.8g} vs {pot}")  # fmt: skip


def _load() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.lammps_worker:
        return lammps_worker(*args.lammps_worker)

    python = args.lammps_python or sys.executable
    if args.lammps_python is None and importlib.util.find_spec("lammps") is None:
        print(INSTALL_HINT.format(python=sys.executable, script="python " + sys.argv[0]),
              file=sys.stderr)  # fmt: skip
        return 2

    from dataclasses import replace

    import numpy as np

    import pyhybrid as ph
    from pyhybrid import core

    params = ph.ContactParams()
    split = args.coulomb_every
    # the parameters and mode of our collision loop; params stays the force routines' set
    if split > 0:
        run_params, run_mode = replace(params, switch_gap=SPLIT_SWITCH_GAP,
                                       fast_coulomb_every=split), "fast"  # fmt: skip
    else:
        run_params, run_mode = params, "paper"
    cfg = {
        "params": params.as_dict(),
        "repeats": args.repeats,
        "skin": args.lammps_skin,
        "box_margin": 20.0,
        # LAMMPS tangential damping = x_gamma_t * (normal damping coefficient
        # gamma_n m_eff a, a = sqrt(R_eff xi)): Table 1's gamma_t at the static overlap
        "x_gamma_t": params.gamma_t
        / (params.gamma_n * 0.5 * math.sqrt(0.25 * ph.static_overlap(args.q, params))),
    }
    if split > 0:
        cfg["respa_inner_steps"] = split
    try:
        probe = _run_worker(python, {"probe_only": True, "config": cfg})["lammps"]
    except (RuntimeError, OSError) as exc:
        print(f"{exc}\n" + INSTALL_HINT.format(python=python, script="python " + sys.argv[0]),
              file=sys.stderr)  # fmt: skip
        return 2
    variants = []
    if probe["has_granular"] and probe["has_coul_cut"] and probe["has_hybrid_overlay"]:
        variants = ["full", "coul", "granular"]
        compared = (
            "whole DEM steps on the same system: ours (direct Coulomb over all pairs "
            "+ HKK contacts with sliding/rolling/torsion sliders, explicit midpoint) "
            "vs LAMMPS (hybrid/overlay granular + coul/cut over all pairs, nve/sphere)"
        )
    elif probe["has_coul_cut"]:
        variants = ["coul"]
        compared = (
            "LAMMPS lacks pair_style granular (GRANULAR package): our whole step vs "
            "LAMMPS coul/cut over all pairs alone, force evaluations on the fixed initial "
            "state (no contact forces and no time integration in LAMMPS)"
        )
    elif probe["has_granular"]:
        variants = ["granular"]
        compared = (
            "LAMMPS lacks pair_style coul/cut: no comparable whole step; LAMMPS "
            "granular alone is reported, without a ratio"
        )
    else:
        print(
            "the LAMMPS build has neither GRANULAR nor coul/cut: nothing to compare",
            file=sys.stderr,
        )
        return 2
    if not probe["has_nve_sphere"]:
        print("the LAMMPS build lacks fix nve/sphere: nothing to compare", file=sys.stderr)
        return 2
    if split > 0:
        if "full" not in variants:
            print("--coulomb-every needs LAMMPS with GRANULAR and coul/cut", file=sys.stderr)
            return 2
        variants.insert(1, "full_respa")
        compared = (
            f"whole DEM steps with the Coulomb splitting, M = {split}: ours (fast mode, "
            f"fast_coulomb_every = {split}: far-pair Coulomb impulses every {split} explicit "
            "midpoint steps of the contacts + near-pair Coulomb) vs LAMMPS (hybrid/overlay "
            f"granular + coul/cut over all pairs, nve/sphere) with velocity Verlet and with "
            f"rRESPA (run_style respa 2 {split} hybrid 1 2: granular inner, coul/cut outer)"
        )

    info = {
        "platform": platform.platform(),
        "cpu": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pyhybrid": ph.__version__,
        "core_version": ph.core_version(),
        "core_build_hash": ph.core_build_hash(),
        "core_source_hash": (core._source_hash() if hasattr(core, "_source_hash") else None),
        "omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
        "lammps": probe,
    }
    print(f"pyhybrid {info['pyhybrid']} core {info['core_version']} build "
          f"{info['core_build_hash']}; python {info['python']}, numpy {info['numpy']}; "
          f"{info['cpu']}, {info['cpu_count']} cpus; OMP_NUM_THREADS=1")  # fmt: skip
    print(f"{probe['version_string']} (pip lammps {probe['pip_version']}, python "
          f"{probe['python']}); GRANULAR {'yes' if probe['has_granular'] else 'NO'}, coul/cut "
          f"{'yes' if probe['has_coul_cut'] else 'NO'}; "
          f"{probe['os_compiler'].splitlines()[-1]}")  # fmt: skip
    if info["core_source_hash"] not in (None, info["core_build_hash"]):
        print(f"note: the loaded core is older than the C sources ({info['core_source_hash']})")
    info["load_average_start"] = _load()
    print(f"load average at start {info['load_average_start']} on {os.cpu_count()} cpus")
    print(
        f"q = {args.q}, v = {args.v}, seed = {args.seed}, repeats = {args.repeats}, "
        f"LAMMPS skin = {args.lammps_skin}, x_gamma_t = {cfg['x_gamma_t']:.4g}"
    )
    if split > 0:
        print(f"Coulomb splitting: ours mode {run_mode}, fast_coulomb_every = {split}, "
              f"switch_gap = {run_params.switch_gap:g}; LAMMPS rRESPA {split} inner steps "
              "per outer step")  # fmt: skip

    t_start = time.perf_counter()
    # the call overhead: the same call on two monomers, the state built outside the timing
    # (as for the states it is subtracted from)
    two = core.State.make(np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]]), np.zeros((2, 3)),
                          np.zeros((2, 3)), np.array([1.0, -1.0]))  # fmt: skip
    overhead = _time_call(lambda: core.forces(params, two))
    rows = []
    for n_total in sorted(set(args.sizes)):
        sysd = build_system(n_total, args, params)
        k = step_count(n_total, args)
        runs: list[dict[str, Any]] = []
        lreps: dict[str, list[dict[str, Any]]] = {}
        # ours and LAMMPS alternate, one repeat each at a time, so that both see the same
        # conditions on the machine; LAMMPS runs our number of steps at our mean step
        for r in range(args.repeats):
            runs.append(ours_once(sysd, k, run_params, run_mode, cpu_base_steps=max(split, 1)))
            o = runs[-1]
            print(f"  ours   N = {n_total} repeat {r + 1}: {o['loop_time']:.3f} s for "
                  f"{o['steps']} steps", file=sys.stderr, flush=True)  # fmt: skip
            if r == 0 and o["steps"] != k:
                print(f"  note: N = {n_total}: the collision ended after {o['steps']} < {k} "
                      "steps", file=sys.stderr)  # fmt: skip
            job = {
                "config": dict(cfg, repeats=1),
                "variants": variants,
                "systems": [{"pos": sysd["pos"].tolist(), "vel": sysd["vel"].tolist(),
                             "omega": sysd["omega"].tolist(),
                             "charge": sysd["charge"].tolist(),
                             "dt": runs[0]["simulated_time"] / runs[0]["steps"],
                             "steps": runs[0]["steps"]}],
            }  # fmt: skip
            for var, reps in _run_worker(python, job)["sizes"][0]["variants"].items():
                lreps.setdefault(var, []).extend(reps)
        ours = ours_summary(sysd, runs, params, overhead)
        rows.append(summarise(n_total, sysd, ours, {"variants": lreps}, params, split))
    elapsed = time.perf_counter() - t_start
    info["load_average_end"] = _load()
    print_tables(rows, compared, split)
    print(f"\nload average at the end {info['load_average_end']} on {os.cpu_count()} cpus")
    goal = [r for r in rows if "ratio_per_eval" in r]
    if goal:
        print("\ngoal: ours at least 2x faster (ratio >= 2)")
        for key, what in (
            ("per_eval", "per force evaluation"),
            ("per_step", "per step (our two evaluations vs LAMMPS' one)"),
        ):
            parts = []
            for r in goal:
                w, c = r[f"ratio_{key}"], r.get(f"cpu_ratio_{key}")
                parts.append(
                    f"N={r['n_total']}: wall {w:.2f} {'met' if w >= 2 else 'NOT met'}"
                    + (f", CPU {c:.2f} {'met' if c >= 2 else 'NOT met'}" if c is not None else "")
                )
            print(f"  {what}: " + "; ".join(parts))  # fmt: skip
    split_rows = [r for r in rows if "respa_ratio_per_step" in r]
    if split_rows:
        print(f"\nper step with the Coulomb splitting (M = {split}), LAMMPS / ours "
              "(our 2 contact evaluations per step against LAMMPS' 1 included):")  # fmt: skip
        for key, what in (("", "vs LAMMPS velocity Verlet"), ("respa_", "vs LAMMPS rRESPA")):
            parts = []
            for r in split_rows:
                w, c = r.get(f"{key}ratio_per_step"), r.get(f"{key}cpu_ratio_per_step")
                parts.append(f"N={r['n_total']}: wall {_fmt(w, '.2f')}"
                             + (f", CPU {c:.2f}" if c is not None else ""))  # fmt: skip
            print(f"  {what}: " + "; ".join(parts))
    print(f"\ntotal wall time {elapsed:.1f} s")
    if args.json:
        record = {
            "benchmark": "compare_lammps",
            "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "machine": info,
            "compared": compared,
            "arguments": {
                k: v
                for k, v in vars(args).items()
                if k not in ("json", "lammps_worker", "lammps_python")
            },  # fmt: skip
            "params": params.as_dict(),
            "run_params": run_params.as_dict(),
            "run_mode": run_mode,
            "lammps_config": {k: v for k, v in cfg.items() if k != "params"},
            "definitions": {
                "pairs": "P = N (N - 1) / 2",
                "eval_time": "step time / evaluations per step (ours 2, LAMMPS 1)",
                "pair_evals_per_second": "evaluations per step * P / step time",
                "ratio_per_eval": "LAMMPS eval_time / our eval_time",
                "ratio_per_step": "LAMMPS step_time / our step_time",
                "coulomb_only_ratio": "LAMMPS coul/cut Pair time per step / our Coulomb "
                "force routine per call (less call overhead)",
                "cpu_*": "the same from process CPU times instead of wall times (our loop: "
                "CPU time of a K-step less a 1-step collision call; LAMMPS: loop time x its "
                "reported CPU use)",
            },  # fmt: skip
            "total_wall_time": elapsed,
            "sizes": rows,
        }
        if split > 0:
            record["definitions_coulomb_splitting"] = SPLIT_DEFINITIONS
        with open(args.json, "w") as fh:
            json.dump(record, fh, indent=2, default=float)
            fh.write("\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
