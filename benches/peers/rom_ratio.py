#!/usr/bin/env python3
"""The ROM's bend-propagation run at rtol 1e-9: bendprop against the numpy/scipy peer, interleaved.

bendprop: `bendprop simulate --model rom --config bp-rtol.toml`, the built-in `bend-propagation`
scenario with `rtol` and `atol` set to RTOL (atol as a fraction of each component's size, like
the peer's) and `rom_integrator` METHOD, timed by its summary.json `wall_seconds`: the
integration with the 1251 output samples built in memory (files are not counted).

Peer: `rom_numpy.py` (solve_ivp DOP853, 64 x 10 Gauss rule, the same tolerances), its own wall
time of the solve_ivp call, run in a fresh process each round.

Usage (not run by CI):
  /tmp/bendprop-pyelastica-venv/bin/python benches/peers/rom_ratio.py [--rounds 3]
      [--rtol 1e-9] [--method dopri5|dop853] [--bendprop PATH]
PATH defaults to $CARGO_TARGET_DIR/release/bendprop, else target/release/bendprop.
Prints each round (ours, peer, ratio) and the median of the ratios.
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def bendprop_path(arg):
    if arg:
        return arg
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    return os.path.join(target, "release", "bendprop")


def scenario_file(exe, tmp, rtol, method):
    text = subprocess.check_output([exe, "scenario", "show", "bend-propagation"], text=True)
    for key, value in [("rtol", repr(rtol)), ("atol", repr(rtol)),
                       ("rom_integrator", f'"{method}"')]:
        text, n = re.subn(rf"(?m)^{key} = [^ #\n]+", f"{key} = {value}", text)
        if n != 1:
            sys.exit(f"could not find {key} in the printed scenario")
    path = os.path.join(tmp, "bp-rtol.toml")
    with open(path, "w") as f:
        f.write(text)
    return path


def ours(exe, toml, tmp):
    out = os.path.join(tmp, "run")
    subprocess.check_call([exe, "simulate", "--model", "rom", "--config", toml, "--out", out],
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    return s["wall_seconds"], s["rhs_evals"], s["integrator"]


def peer(rtol):
    out = subprocess.check_output([sys.executable, os.path.join(HERE, "rom_numpy.py"),
                                   "--rtol", repr(rtol)], text=True)
    m = re.search(r": ([0-9.]+) s, ([0-9]+) rhs", out)
    return float(m.group(1)), int(m.group(2))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--rtol", type=float, default=1e-9)
    ap.add_argument("--method", default="dopri5")
    ap.add_argument("--bendprop")
    a = ap.parse_args()
    exe = bendprop_path(a.bendprop)
    ratios = []
    with tempfile.TemporaryDirectory() as tmp:
        toml = scenario_file(exe, tmp, a.rtol, a.method)
        for r in range(a.rounds):
            w, n, integ = ours(exe, toml, tmp)
            p, pn = peer(a.rtol)
            ratios.append(p / w)
            print(f"round {r + 1}: bendprop {integ} {w * 1e3:.2f} ms ({n} rhs), "
                  f"numpy/scipy {p:.3f} s ({pn} rhs): {p / w:.0f}x", flush=True)
    print(f"median of {a.rounds}: {statistics.median(ratios):.0f}x")


if __name__ == "__main__":
    main()
