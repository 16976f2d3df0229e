"""Accuracy of fast mode's two integrators of the resolved DEM (a study, not a test).

The explicit midpoint method (physics.md section 5, the paper's; fast mode's default) and
velocity Verlet (``fast_verlet``: kick-drift-kick with one evaluation of the forces per
step, Heun's predictor for the dashpots, the trapezoidal rule for the springs; README
"Collision modes"), each at the step rule x 2 (fast mode's default) and x 3, compared in:

* the normal restitution of head-on impacts of two uncharged monomers, from the collision
  core itself, against its converged limit (800 steps per contact time, within 1e-3 of the
  Pade form of the HKK law, physics.md section 2), with and without the Coulomb splitting
  (which fixes the step for 4 steps);
* the decay rate of every linearised contact mode (``ContactParams.damping_ratios``:
  sliding, rolling, torsion, normal at the static overlap of q = 1) per step dt: the exact
  rate -Re(lambda) of each root, the midpoint method's (``ContactParams.
  midpoint_decay_errors``) and velocity Verlet's (``ContactParams.verlet_decay_errors``,
  from the eigenvalues of its linear step map).  Relative errors, negative where the step
  damps too little.

    python bench/integrator_accuracy.py --json integrator_accuracy.json
    python bench/integrator_accuracy.py --quick
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import pyhybrid as ph

sys.path.insert(0, str(Path(__file__).resolve().parent))
from collision_cost import machine_info  # noqa: E402

#: name -> (fast_verlet, fast_dt_factor)
INTEGRATORS = {"midpoint x2": (False, 2.0), "midpoint x3": (False, 3.0),
               "verlet x2": (True, 2.0), "verlet x3": (True, 3.0)}  # fmt: skip
NEAR = 2.05  # d_init / rho: uncharged monomers start just apart


def restitution(g: float, **params: float | bool) -> float:
    """Normal restitution of a head-on impact of two uncharged monomers at speed g in fast
    mode with ``params``."""
    p = ph.ContactParams(d_init_factor=NEAR, **params)  # type: ignore[arg-type]
    res = ph.collide(ph.monomer(0.0), ph.monomer(0.0), g, impact_parameter=0.0, params=p,
                     mode="fast")  # fmt: skip
    a, b = res.fragments
    return float((b.velocity - a.velocity)[0] / g)


def restitution_errors(speeds: list[float]) -> list[dict[str, float]]:
    """Per impact speed: each integrator's relative restitution error [%] against the
    converged limit (the midpoint method at 800 steps per contact time and dt <= 1e-4,
    within 1e-4 of the Pade form, tests/test_time_step.py), with the Coulomb splitting
    (fast mode's default, every 4 steps) and without it."""
    rows = []
    for g in speeds:
        ref = restitution(g, steps_per_contact=800.0, dt_max=1e-4, fast_dt_factor=1.0,
                          fast_coulomb_every=0)  # fmt: skip
        row = {"g": g, "limit": ref}
        for name, (verlet, factor) in INTEGRATORS.items():
            for every in (4, 0):
                e = restitution(g, fast_verlet=verlet, fast_dt_factor=factor,
                                fast_coulomb_every=every)  # fmt: skip
                row[f"{name}, every {every}"] = 100.0 * (e / ref - 1.0)
        rows.append(row)
    return rows


def decay_errors(dt: float, overlap: float) -> dict[str, dict[str, float]]:
    """Per linearised contact mode: the exact decay rates [1/tau] of its two roots and the
    relative errors of the midpoint method and of velocity Verlet at step ``dt``."""
    p = ph.ContactParams()
    mid, ver = p.midpoint_decay_errors(dt, overlap), p.verlet_decay_errors(dt, overlap)
    out = {}
    for mode, roots in p._mode_roots(overlap).items():
        exact = sorted(float(-lam.real) for lam in roots)
        out[mode] = {"exact": exact, "midpoint": mid[mode], "verlet": ver[mode]}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="two speeds, two steps")
    ap.add_argument("--json", type=Path, help="write the results here")
    args = ap.parse_args(argv)
    speeds = [0.3, 3.0] if args.quick else [0.1, 0.3, 1.0, 3.0, 10.0]
    steps = [1e-3, 2e-3] if args.quick else [1e-3, 2e-3, 3e-3]
    rows = restitution_errors(speeds)
    cols = [c for c in rows[0] if c not in ("g", "limit")]
    print("Head-on restitution of uncharged monomers, fast mode: relative error [%] against "
          "the converged limit")  # fmt: skip
    print("g [d/tau] | limit | " + " | ".join(cols))
    for r in rows:
        print(f"{r['g']:g} | {r['limit']:.5f} | " + " | ".join(f"{r[c]:+.2f}" for c in cols))
    overlap = ph.static_overlap(1.0)
    decay = {dt: decay_errors(dt, overlap) for dt in steps}
    print(f"\nDecay rates of the linearised contact modes (static overlap of q = 1, "
          f"{overlap:.3g} d): relative error [%], midpoint / Verlet")
    print("mode | exact roots [1/tau] | " + " | ".join(f"dt = {dt:g}" for dt in steps))
    for mode in decay[steps[0]]:
        exact = ", ".join(f"{r:.1f}" for r in decay[steps[0]][mode]["exact"])
        err = [(100 * decay[dt][mode]["midpoint"], 100 * decay[dt][mode]["verlet"])
               for dt in steps]  # fmt: skip
        cells = [f"{a:+.1f} / {b:+.1f}" for a, b in err]
        print(f"{mode} | {exact} | " + " | ".join(cells))
    if args.json:
        command = " ".join(["bench/integrator_accuracy.py", *(argv or sys.argv[1:])])
        rec = {**machine_info(), "command": command, "restitution_error_percent": rows,
               "decay_errors": {str(dt): d for dt, d in decay.items()}}  # fmt: skip
        args.json.write_text(json.dumps(rec, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
