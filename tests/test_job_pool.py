"""The studies' process pool (bench/job_pool.py): results in order, failures reported, and a
signal to the parent stops the running jobs the way a signal stops ``evolve`` (they get it,
finish and return) while no queued job starts; a killed parent's workers stop by themselves."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "bench"
sys.path.insert(0, str(BENCH))
from job_pool import JobFailed, map_jobs  # noqa: E402

#: a study whose jobs, like evolve, turn SIGTERM into "finish and stop"
STUDY = """
import os, signal, sys, time
sys.path.insert(0, {bench!r})
from job_pool import map_jobs

def job(i):
    stop = []
    signal.signal(signal.SIGTERM, lambda s, f: stop.append(s))
    with open(os.path.join({dir!r}, f"start{{i}}"), "w") as f:
        f.write(str(os.getpid()))
    t0 = time.monotonic()
    while not stop and time.monotonic() - t0 < 60:
        time.sleep(0.02)
    with open(os.path.join({dir!r}, f"end{{i}}"), "w") as f:
        f.write("stopped" if stop else "ran out")
    return i

map_jobs(job, list(range(5)), 2)
"""


def _wait_for(paths: list[Path], timeout_s: float = 30.0) -> None:
    t0 = time.monotonic()
    while not all(p.exists() for p in paths):
        if time.monotonic() - t0 > timeout_s:
            pytest.fail(f"timed out waiting for {[str(p) for p in paths if not p.exists()]}")
        time.sleep(0.02)


def _start_study(tmp_path: Path) -> subprocess.Popen[bytes]:
    script = tmp_path / "study.py"
    script.write_text(textwrap.dedent(STUDY.format(bench=str(BENCH), dir=str(tmp_path))))
    proc = subprocess.Popen([sys.executable, str(script)], stderr=subprocess.PIPE)
    _wait_for([tmp_path / "start0", tmp_path / "start1"])
    return proc


def test_results_come_in_order_with_a_line_per_finished_job() -> None:
    seen: list[tuple[int, int]] = []
    out = map_jobs(lambda x: x * x, list(range(7)), 3, lambda i, r: seen.append((i, r)))
    assert out == [x * x for x in range(7)]
    assert sorted(seen) == [(i, i * i) for i in range(7)]


def test_a_failing_job_is_reported_and_nothing_new_starts(tmp_path: Path) -> None:
    def job(i: int) -> int:
        (tmp_path / f"start{i}").touch()
        if i == 0:
            raise ValueError("bad item zero")
        time.sleep(0.3)
        return i

    with pytest.raises(JobFailed, match="bad item zero"):
        map_jobs(job, list(range(6)), 2)
    started = sorted(p.name for p in tmp_path.glob("start*"))
    assert started[:2] == ["start0", "start1"] and len(started) <= 3  # 0 failed at once


def test_a_dead_worker_is_a_failure() -> None:
    with pytest.raises(JobFailed, match="exit code 3"):
        map_jobs(lambda i: os._exit(3), [0], 1)


@pytest.mark.parametrize("n_jobs", [0, -1, 1.5, True])
def test_the_number_of_jobs_is_checked(n_jobs: object) -> None:
    with pytest.raises(ValueError, match="n_jobs"):
        map_jobs(abs, [1], n_jobs)  # type: ignore[arg-type]


def test_sigterm_stops_the_running_jobs_and_starts_no_queued_one(tmp_path: Path) -> None:
    proc = _start_study(tmp_path)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + signal.SIGTERM, err.decode()
    assert b"2 running job(s) asked to stop, 3 not started" in err
    for i in (0, 1):
        assert (tmp_path / f"end{i}").read_text() == "stopped"  # they got the signal
        with pytest.raises(ProcessLookupError):
            os.kill(int((tmp_path / f"start{i}").read_text()), 0)  # and are gone
    assert not list(tmp_path.glob("start[2-4]"))


def test_the_workers_of_a_killed_parent_stop(tmp_path: Path) -> None:
    proc = _start_study(tmp_path)
    proc.kill()
    proc.wait(timeout=10)
    _wait_for([tmp_path / "end0", tmp_path / "end1"])
    assert (tmp_path / "end0").read_text() == "stopped"
    assert (tmp_path / "end1").read_text() == "stopped"
    time.sleep(0.5)
    assert not list(tmp_path.glob("start[2-4]"))
