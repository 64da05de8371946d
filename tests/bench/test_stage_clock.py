"""bench/variant_runs.py's StageClock: a stage's CPU time summed over its attempts, a kill included."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "bench"
sys.path.insert(0, str(BENCH))

from variant_runs import StageClock  # noqa: E402


def _cpu_s(pid: int) -> float:
    """CPU seconds (user + system) the process ``pid`` has spent, from /proc."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _burn(seconds: float) -> None:
    """Spend about ``seconds`` of CPU time."""
    t0 = time.process_time()
    while time.process_time() - t0 < seconds:
        sum(i * i for i in range(1000))


def test_a_killed_attempt_leaves_its_time_and_the_resumption_adds_to_it(tmp_path, monkeypatch):
    partial = tmp_path / "shear.core_s.partial"
    script = (f"import sys, time; sys.path.insert(0, {str(BENCH)!r})\n"
              "from variant_runs import StageClock\n"
              "StageClock.every_s = 0.05\n"
              f"with StageClock(__import__('pathlib').Path({str(partial)!r})):\n"
              "    print('running', flush=True)\n"
              "    while True: sum(i * i for i in range(1000))\n")
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "running"
    t0, start = time.process_time(), _cpu_s(proc.pid)  # the child's imports are not the stage's
    deadline = time.monotonic() + 60.0
    while _cpu_s(proc.pid) - start < 0.6 and time.monotonic() < deadline:  # however busy the machine is
        time.sleep(0.02)
    spent = _cpu_s(proc.pid) - start
    proc.send_signal(signal.SIGKILL)  # no handler, no finally: only the clock's thread has written
    proc.wait(timeout=10)
    proc.stdout.close()
    killed = json.loads(partial.read_text())
    # the stage's CPU time at the kill, less at most one tick (0.05 s of wall time), plus what the child
    # spent between entering the stage and this process reading its first line
    assert spent - 0.2 <= killed <= spent + 0.1, (killed, spent)
    assert time.process_time() - t0 < 0.5  # (the time was the child's, not this process's)

    monkeypatch.setattr(StageClock, "every_s", 0.05)
    with StageClock(partial) as clock:
        _burn(0.3)
    total = clock.stop()
    assert killed + 0.3 <= total < killed + 1.0
    assert not partial.exists()


def test_a_failed_attempt_keeps_its_time_for_the_next(tmp_path):
    partial = tmp_path / "pack.core_s.partial"
    try:
        with StageClock(partial):
            _burn(0.2)
            raise RuntimeError("unstable")
    except RuntimeError:
        pass
    first = json.loads(partial.read_text())
    assert first >= 0.2
    with StageClock(partial) as clock:
        _burn(0.1)
    assert clock.stop() >= first + 0.1
