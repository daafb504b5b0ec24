"""Ctrl-C: a long `fahv.simulate` or `fahv._core.simulate_many` in a child process ends with
KeyboardInterrupt within a few seconds of SIGINT (the core polls for the signal), and so do a
run with a compiled C controller (GIL released) where a C compiler is available and a
Monte-Carlo campaign on two threads (whose native calls cannot see the signal: they are
cancelled)."""

from __future__ import annotations

import os
import shutil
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
    # Two chunks of four runs, one on each of the campaign's threads.
    "monte_carlo": PRELUDE + """
print("ready", flush=True)
try:
    fahv.monte_carlo(sc, runs=8, workers=2, progress=False)
except fahv.CampaignInterrupted as e:
    print("runs kept:", len(e.campaign.summary), flush=True)
    raise KeyboardInterrupt from None
print("finished", flush=True)
""",
    # A C law that holds the trim inputs and spends ~0.1 ms per call: 100000 steps at dt = 10 us
    # take seconds (the vehicle leaves the envelope after about 0.85 s of simulated time).
    "simulate_native": """
import ctypes, pathlib, subprocess, tempfile, fahv
from fahv.controllers import CFunction
d = pathlib.Path(tempfile.mkdtemp())
(d / "law.c").write_text('''
#include <stdint.h>
int32_t law(double t, const double *x, const double *ref, double *u, void *user_data) {
    const double *k = (const double *)user_data;
    for (volatile int i = 0; i < 100000; i++) {
    }
    u[0] = k[0];
    u[1] = k[1];
    return 0;
}
''')
subprocess.run(["cc", "-O2", "-shared", "-fPIC", "-o", str(d / "law.so"), str(d / "law.c")], check=True)
sc = fahv.scenarios.case1().copy(duration=1.0, dt=1e-5, record_every=1000)
u0 = (ctypes.c_double * 2)(*fahv._core.resolve_scenario(*sc.native_args())[1])
law = CFunction(ctypes.CDLL(str(d / "law.so")).law, user_data=u0)
print("ready", flush=True)
fahv.simulate(sc, controller=law)
print("finished", flush=True)
""",
}


def _default_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("which", sorted(PROGRAMS))
def test_sigint_raises_keyboard_interrupt_promptly(which):
    if which == "simulate_native" and shutil.which("cc") is None:
        pytest.skip("no C compiler")
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    # A shell without job control starts background jobs with SIGINT ignored, and Python then
    # keeps it ignored; the child gets the default disposition a terminal gives it.
    p = subprocess.Popen([sys.executable, "-c", PROGRAMS[which]], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=env, preexec_fn=_default_sigint)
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
