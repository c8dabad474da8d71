"""Ctrl-C: SIGINT to a process running a long computation gives KeyboardInterrupt quickly,
and nothing is written."""

import os
import signal
import subprocess
import sys
import time

import pytest

# The child restores Python's own SIGINT handler first: a process started from a background
# job (nohup, `cmd &` in a script, some CI runners) inherits SIGINT as ignored, and Python then
# installs no KeyboardInterrupt handler at all, which is not the case this test is about.
CHILD = r"""
import signal
signal.signal(signal.SIGINT, signal.default_int_handler)
import sys, time, bendprop
what, out = sys.argv[1], sys.argv[2]
print("ready", flush=True)
t0 = time.time()
try:
    if what == "full":
        bendprop.simulate("bend-propagation", "full", t_end=500.0, out=out)
    elif what == "rom":
        sc = bendprop.Scenario.builtin("unfolding").replace(numerics={"rtol": 1e-13, "atol": 1e-13})
        for _ in range(100000):
            bendprop.simulate(sc, "rom", t_end=5.0)
    elif what == "sweep":
        bendprop.sweep(v0=(0.1, 2.0, 400), beta0=(0.0, 1.0, 400), jobs=1, out=out)
    elif what == "activation":
        import numpy as np
        bendprop.simulate("bend-propagation", "full", t_end=500.0, activation=lambda s, t: np.full(s.shape, 0.3))
except KeyboardInterrupt:
    print(f"KeyboardInterrupt after {time.time() - t0:.3f} s", flush=True)
    sys.exit(3)
print("finished", flush=True)
"""


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize("what", ["full", "rom", "sweep", "activation"])
def test_sigint_raises_keyboard_interrupt_and_writes_nothing(tmp_path, what):
    out = tmp_path / "out"
    p = subprocess.Popen(
        [sys.executable, "-c", CHILD, what, str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert p.stdout.readline().strip() == "ready"
    time.sleep(1.0)  # well inside the computation (each would take minutes)
    sent = time.time()
    p.send_signal(signal.SIGINT)
    try:
        stdout, stderr = p.communicate(timeout=60)  # a hang guard, not a speed assertion
    except subprocess.TimeoutExpired:
        p.kill()
        raise AssertionError("the computation did not stop within 60 s of SIGINT")
    latency = time.time() - sent
    print(f"{what}: stopped {latency:.3f} s after SIGINT")
    assert p.returncode == 3, (stdout, stderr)
    assert "KeyboardInterrupt after" in stdout and "finished" not in stdout
    assert not out.exists() and not list(tmp_path.glob(".*"))
