"""Shared helpers: the CLI binary built from the workspace, CSV readers."""

import csv
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]


def _find_cli():
    env = os.environ.get("BENDPROP_BIN")
    if env:
        return Path(env)
    dirs = [REPO / "target"]
    if os.environ.get("CARGO_TARGET_DIR"):
        dirs.insert(0, Path(os.environ["CARGO_TARGET_DIR"]))
    for d in dirs:
        p = d / "release" / "bendprop"
        if p.is_file():
            return p
    return None


@pytest.fixture(scope="session")
def cli():
    """A function running the `bendprop` binary (BENDPROP_BIN, or target/release/bendprop of
    the workspace: build it with `cargo build --release`). CI sets BENDPROP_BIN, so these
    tests cannot be skipped there."""
    exe = _find_cli()
    if exe is None or not exe.is_file():
        pytest.skip("no bendprop binary: run `cargo build --release` or set BENDPROP_BIN")

    def run(*args, check=True):
        r = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
        if check and r.returncode != 0:
            raise AssertionError(f"bendprop {' '.join(map(str, args))} exited {r.returncode}:\n{r.stderr}")
        return r

    return run


def read_csv(path):
    """A CSV file as a dict of columns: float64 arrays (exact: the files hold shortest
    round-trip floats), or lists of str for text columns; empty fields are NaN."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    out = {}
    for j, name in enumerate(header):
        col = [r[j] for r in body]
        try:
            out[name] = np.array([float(v) if v != "" else np.nan for v in col])
        except ValueError:
            out[name] = col
    return out


def assert_close(a, b, rel=1e-12, what=""):
    """Equal arrays to `rel` relative (NaN where both are NaN); reports the worst entry."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    assert a.shape == b.shape, f"{what}: shapes {a.shape} vs {b.shape}"
    both_nan = np.isnan(a) & np.isnan(b)
    scale = np.maximum(np.abs(a), np.abs(b))
    err = np.where(both_nan, 0.0, np.abs(a - b) / np.where(scale > 0, scale, 1.0))
    assert not np.isnan(err).any(), f"{what}: NaN in one array only"
    worst = float(err.max()) if err.size else 0.0
    assert worst <= rel, f"{what}: relative difference {worst:.3e} > {rel:g} at {int(err.argmax())}"
    return worst
