"""Ctrl-C: a long `fahv.simulate` or `fahv._core.simulate_many` in a child process ends with
KeyboardInterrupt within a few seconds of SIGINT (the core polls for the signal)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process is POSIX")

PRELUDE = """
import sys, fahv
sc = fahv.scenarios.case1().copy(duration=30000.0, record_every=1000)
"""

PROGRAMS = {
    "simulate": PRELUDE + """
print("ready", flush=True)
fahv.simulate(sc)
print("finished", flush=True)
""",
    "simulate_many": PRELUDE + """
native = sc.native_args()
print("ready", flush=True)
fahv._core.simulate_many([native, native, native], 2)
print("finished", flush=True)
""",
}


@pytest.mark.parametrize("which", sorted(PROGRAMS))
def test_sigint_raises_keyboard_interrupt_promptly(which):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.Popen([sys.executable, "-c", PROGRAMS[which]], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=env)
    try:
        assert p.stdout.readline().strip() == "ready"
        time.sleep(1.0)  # well inside the run: 30000 s of simulated time take ~30 s
        assert p.poll() is None, "the run ended before the signal"
        sent = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=10)  # generous guard: must not hang
        elapsed = time.monotonic() - sent
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert "finished" not in out
    assert "KeyboardInterrupt" in err, err
    assert p.returncode != 0
    assert elapsed < 5.0, f"took {elapsed:.1f} s to stop"
    print(f"{which}: stopped {elapsed:.2f} s after SIGINT")
