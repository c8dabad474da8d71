#!/usr/bin/env python3
"""The whole full-model bend-propagation run, bendprop against PyElastica, side by side.

bendprop: `bendprop simulate --model full --config bp-auto.toml`, the built-in
`bend-propagation` scenario with `dt_full = "auto"` (position Verlet on the 1 ms output grid),
timed by its own summary.json as `wall_seconds + projection_seconds`: the integration loop with
in-memory sampling (1251 samples) plus the (mu, eps) projection of every sample. Writing files
and figures (`output_seconds`) is not counted.

PyElastica: `pyelastica_full.py --steps 125000`, the same arm for the paper's 1.25 s at
dt = 1e-5 (its own loop time: no sampling, no projection, numba compilation excluded).

Runs alternate (ours, then the peer) so that both see the same machine state; the machine is
noisy and switches between two speed levels, so every pair is printed with its ratio, then the
median and the best against the best.

Usage (not run by CI): python3 benches/peers/full_run_ratio.py [--pairs 5] [--bendprop PATH]
PATH defaults to $CARGO_TARGET_DIR/release/bendprop, else target/release/bendprop (build it with
`cargo build --release`). `--ours-only N` times N runs of bendprop alone.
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


def scenario_file(exe, tmp):
    text = subprocess.check_output([exe, "scenario", "show", "bend-propagation"], text=True)
    text, n = re.subn(r"(?m)^dt_full = [^ #\n]+", 'dt_full = "auto"', text)
    if n != 1:
        sys.exit("could not find dt_full in the printed scenario")
    path = os.path.join(tmp, "bp-auto.toml")
    with open(path, "w") as f:
        f.write(text)
    return path


def ours(exe, toml, tmp):
    out = os.path.join(tmp, "run")
    subprocess.check_call([exe, "simulate", "--model", "full", "--config", toml, "--out", out],
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    return s["wall_seconds"], s["projection_seconds"], s["steps"], s.get("dt")


def peer():
    txt = subprocess.check_output(
        [sys.executable, os.path.join(HERE, "pyelastica_full.py"), "--steps", "125000"], text=True)
    m = re.search(r"([0-9.]+) us/step CPU, ([0-9.]+) us/step wall", txt)
    if not m:
        sys.exit("unexpected output of pyelastica_full.py: " + txt)
    return float(m.group(2)) * 125000 * 1e-6


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--bendprop", default=None)
    ap.add_argument("--ours-only", type=int, default=0)
    args = ap.parse_args()
    exe = bendprop_path(args.bendprop)
    with tempfile.TemporaryDirectory(prefix="bendprop-ratio-") as tmp:
        toml = scenario_file(exe, tmp)
        if args.ours_only:
            for _ in range(args.ours_only):
                w, p, steps, dt = ours(exe, toml, tmp)
                print(f"bendprop: {steps} steps (dt = {dt}), integration {w * 1e3:.2f} ms + "
                      f"projection {p * 1e3:.2f} ms = {(w + p) * 1e3:.2f} ms")
            return
        rows = []
        for k in range(args.pairs):
            w, p, steps, dt = ours(exe, toml, tmp)
            pe = peer()
            rows.append((w + p, pe))
            print(f"pair {k + 1}: bendprop {(w + p) * 1e3:.2f} ms (integration {w * 1e3:.2f} + "
                  f"projection {p * 1e3:.2f}; {steps} steps, dt = {dt}), PyElastica "
                  f"{pe:.2f} s: ratio {pe / (w + p):.0f}x", flush=True)
        ratios = [pe / o for o, pe in rows]
        best = min(pe for _, pe in rows) / min(o for o, _ in rows)
        print(f"median ratio {statistics.median(ratios):.0f}x, best against best {best:.0f}x")


if __name__ == "__main__":
    main()
