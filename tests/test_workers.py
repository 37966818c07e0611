"""Worker processes end with the process that started them (``spacerobot.workers``)."""

import os
import signal
import subprocess
import sys
import time

import pytest

#: A process that starts a pool of one worker, prints the worker's pid and waits.
SCRIPT = """
import os, sys, time
from spacerobot.workers import spawn_pool
if __name__ == "__main__":
    pool = spawn_pool(1)
    print(pool.submit(os.getpid).result(), flush=True)
    time.sleep(120)
"""


def _alive(pid):
    """Whether `pid` runs (an exited process its new parent has not reaped yet does not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:  # no /proc, or gone meanwhile
        return True


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_a_worker_exits_when_its_parent_is_killed(tmp_path, sig):
    script = tmp_path / "parent.py"
    script.write_text(SCRIPT)
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        worker = int(parent.stdout.readline())
        assert _alive(worker)
        parent.send_signal(sig)
        parent.wait(timeout=30)
        deadline = time.monotonic() + 10.0  # it looks every WATCH_PERIOD = 1 s
        while _alive(worker) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _alive(worker), f"worker {worker} outlived its parent by 10 s"
    finally:
        parent.kill()
        parent.wait()
