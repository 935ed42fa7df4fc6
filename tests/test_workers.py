"""Worker pools: results of every item whatever order they finish in, and
a run that kills its process becomes that item's crash result only; workers
die with their parent, however it dies."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from seacd_drake.studies.workers import resilient_map

#: builtin eval pickles by name, so this works with fork and spawn alike
KILL = "__import__('os')._exit(3)"


def test_a_crashing_item_is_reported_and_the_others_still_run():
    items = ["1 + 1", KILL, "2 * 3", "sum(range(5))", KILL, "7"]
    results = dict(
        resilient_map(eval, items, 2, on_crash=lambda item: "crashed", order=[5, 4, 3, 2, 1, 0])
    )
    assert results == {0: 2, 1: "crashed", 2: 6, 3: 10, 4: "crashed", 5: 7}


def test_without_crashes_every_item_once():
    items = [f"{i} * {i}" for i in range(7)]
    pairs = list(resilient_map(eval, items, 2, on_crash=lambda item: None))
    assert sorted(pairs) == [(i, i * i) for i in range(7)]


def test_a_pool_is_replaced_after_its_share_of_runs():
    items = ["__import__('os').getpid()"] * 9
    pids = dict(resilient_map(eval, items, 2, on_crash=lambda item: None, tasks_per_worker=2))
    assert sorted(pids) == list(range(9))
    runs = Counter(pids.values())
    # 9 runs in pools of 2 processes taking 4 runs each: 3 pools, and no
    # process runs more than its pool's 4; the parent runs none
    assert max(runs.values()) <= 4 and len(runs) >= 3 and os.getpid() not in runs


def test_tasks_per_worker_below_one_is_refused():
    with pytest.raises(ValueError, match="tasks_per_worker = 0 is out of range: accepted >= 1"):
        list(resilient_map(eval, ["1"], 1, on_crash=lambda item: None, tasks_per_worker=0))


def _children(pid: int) -> set[int]:
    """Pids whose parent is ``pid`` (from /proc)."""
    found = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.add(int(entry))
    return found


def _alive(pid: int) -> bool:
    """Running (a zombie waiting for its reaper counts as gone)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _gone_within(pids: set[int], seconds: float) -> set[int]:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and any(_alive(p) for p in pids):
        time.sleep(0.05)
    return {p for p in pids if _alive(p)}


linux_only = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")


@linux_only
def test_pool_workers_die_within_seconds_when_the_sweep_is_sigkilled(tmp_path):
    spec = tmp_path / "spec.yaml"  # runs of several seconds: killed mid-run
    # 200,000 steps a run (max_step 0.2 ms): seconds even on an idle machine
    spec.write_text(
        "scenario: ideal\nstrategies: [passive]\n"
        "set: {duration: 40.0, max_step: 0.0002}\n"
        "grid: {b_high: [10, 20, 30, 40]}\n"
    )
    seacd = os.path.join(os.path.dirname(sys.executable), "seacd")
    proc = subprocess.Popen(
        [seacd, "sweep", str(spec), "--out", str(tmp_path / "rows.csv"), "--workers", "2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 60
        workers: set[int] = set()
        while len(workers) < 2:
            assert time.monotonic() < deadline and proc.poll() is None
            time.sleep(0.1)
            workers = {p for p in _children(proc.pid) if _alive(p)}
        time.sleep(1.0)  # the workers are in their runs now
        assert all(_alive(p) for p in workers)
        proc.kill()
        proc.wait()
        assert _gone_within(workers, 5.0) == set()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for pid in _children(proc.pid) | workers:
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)


@linux_only
def test_the_watchdog_alone_ends_a_process_whose_parent_died():
    """The portable fallback, without the kernel's parent-death signal: a
    grandchild watching its parent outlives it by at most a few periods."""
    grandchild = (
        "import os, time; from seacd_drake.studies.workers import watch_parent; "
        "watch_parent(os.getppid(), 0.1); print(os.getpid(), flush=True); "
        "time.sleep(60)"
    )
    middle = (
        "import subprocess, sys, time; subprocess.Popen([sys.executable, '-c', "
        f"{grandchild!r}]); time.sleep(60)"
    )
    proc = subprocess.Popen([sys.executable, "-c", middle], stdout=subprocess.PIPE, text=True)
    pid = int(proc.stdout.readline())
    try:
        time.sleep(0.5)
        assert _alive(pid)  # the watchdog leaves a process with a live parent alone
        proc.kill()
        proc.wait()
        assert _gone_within({pid}, 3.0) == set()
    finally:
        if _alive(pid):
            os.kill(pid, signal.SIGKILL)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl is Linux's")
def test_on_linux_the_kernel_is_asked_to_signal_a_worker_when_its_parent_dies():
    code = (
        "import ctypes, os; from seacd_drake.studies.workers import die_with_parent; "
        "print(die_with_parent(os.getppid())); sig = ctypes.c_int(); "
        "ctypes.CDLL(None).prctl(2, ctypes.byref(sig), 0, 0, 0); print(sig.value)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60
    ).stdout.split()
    assert out == ["True", str(int(signal.SIGKILL))]  # PR_GET_PDEATHSIG reads it back
