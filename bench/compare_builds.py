"""The same collisions with the core of another commit and with this tree's (a benchmark, not a
test; README "Cost of a whole population").

A change to the core that is meant to be bitwise neutral (the same arithmetic in a faster
order of work) is checked and timed in one run: this exports commit ``BASE`` with ``git
archive``, builds its core with its own ``pyhybrid/_build.py``, and runs
``bench/replay_collisions.py`` with the given arguments once with each build, alternating the
order over ``--repeats`` rounds (base, this tree; this tree, base; ...) so that a drift of the
machine's load falls on both.  It prints every run's wall time and digest, the ratio base /
this tree of each round measured in this run, and whether the digests agree: equal digests
mean the two builds computed bitwise the same collisions, so any statistics built from them
are the same too.

    python bench/compare_builds.py 576cc82 POP.h5 --collisions 40 --min-particles 300
    python bench/compare_builds.py HEAD --quick        # the tool itself (tests)

Needs git, a C compiler and GSL (as the core does); this tree's core must be built
(``make core``).  Nothing is asserted about timings.  The machine's load shows in every
number: run it alone.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def export(rev: str, dest: Path) -> None:
    """Check commit ``rev`` out into ``dest`` (no .git) and build its core there."""
    dest.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev],
                             check=True, capture_output=True).stdout  # fmt: skip
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    subprocess.run([sys.executable, "pyhybrid/_build.py"], cwd=dest, check=True,
                   capture_output=True)  # fmt: skip


def replay(root: Path, replay_args: list[str], out: Path) -> dict[str, Any]:
    """Run ``root``'s replay benchmark with ``root``'s package first on the path.  It runs in
    the caller's directory (a script's own directory, not the working one, leads the
    import path), so the population file is found as given."""
    env = dict(os.environ, PYTHONPATH=str(root))
    cmd = [sys.executable, str(root / "bench" / "replay_collisions.py"), *replay_args,
           "--json", str(out)]  # fmt: skip
    subprocess.run(cmd, env=env, check=True, capture_output=True, text=True)
    return json.loads(out.read_text())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("base", help="commit whose core is the baseline (e.g. HEAD~1, a hash)")
    ap.add_argument("--repeats", type=int, default=2, help="rounds of one run per build")
    args, replay_args = ap.parse_known_args(argv)
    if args.repeats < 1:
        ap.error(f"--repeats must be >= 1, got {args.repeats}")
    if "--json" in replay_args:
        ap.error("--json is set per run by this script")
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        try:
            export(args.base, tmp / "base")
        except subprocess.CalledProcessError as err:
            msg = (err.stderr or b"").decode(errors="replace").strip()
            print(f"cannot export and build {args.base!r}: {msg}", file=sys.stderr)
            return 2
        builds = {"base": tmp / "base", "this tree": ROOT}
        runs: list[tuple[int, str, dict]] = []
        for r in range(args.repeats):
            order = ["base", "this tree"] if r % 2 == 0 else ["this tree", "base"]
            for name in order:
                rec = replay(builds[name], replay_args, tmp / f"{r}-{len(runs)}.json")
                runs.append((r, name, rec["rows"][0]))
        print(f"base {args.base} against this tree ({ROOT.name}); replay arguments: "
              f"{' '.join(replay_args)}")  # fmt: skip
        print("round | build | resolved steps | wall [s] | us/step | digest")
        for r, name, row in runs:
            print(f"{r} | {name} | {row['resolved_steps']} | {row['wall_s']:.2f} | "
                  f"{row['us_per_step'] or 0:.1f} | {row['digest'][:16]}")  # fmt: skip
        ratios = []
        for r in range(args.repeats):
            wall = {name: row["wall_s"] for rr, name, row in runs if rr == r}
            ratios.append(wall["base"] / wall["this tree"])
        print("wall time base / this tree per round: "
              + ", ".join(f"{x:.3f}" for x in ratios)
              + f"; median {statistics.median(ratios):.3f}")  # fmt: skip
        digests = {row["digest"] for _, _, row in runs}
        print("digests: " + ("equal (bitwise the same collisions)" if len(digests) == 1
                             else f"differ ({len(digests)} distinct)"))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
