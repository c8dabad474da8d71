"""bendprop.control.track / deliver / mpc: the results equal the files of `bendprop control
track`, `control deliver` and `control mpc` for the same request, `out=` writes the CLI's folder, bad input raises
InputError naming the field, Ctrl-C raises KeyboardInterrupt.

The cases are the small ones of tests/cli_control.rs (bend-propagation cut to 0.1 s, the
constant family): a few ROM optimisation iterations and one 0.1 s full-rod run per call."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import bendprop
from bendprop import InputError, Scenario
from bendprop.control import CONTROLS_COLUMNS, HISTORY_COLUMNS, MPC_COLUMNS
from conftest import assert_close, read_csv

T_END = 0.1


@pytest.fixture(scope="module")
def short():
    """bend-propagation cut to 0.1 s (snapshots 0, 0.05, 0.1 s, as tests/cli_control.rs)."""
    return Scenario.builtin("bend-propagation").replace(t_end=T_END, snapshot_times=[0.0, 0.05, 0.1])


@pytest.fixture(scope="module")
def files(short, tmp_path_factory):
    """The scenario as TOML and a target CSV: mu, eps of the ROM with alpha = 0.035 + 0.2 t,
    beta = 0.6 every 5 ms."""
    d = tmp_path_factory.mktemp("control-inputs")
    cfg = d / "short.toml"
    cfg.write_text(short.to_toml())
    hidden = short.replace(
        activation={
            "alpha": {"kind": "affine", "intercept": 0.035, "slope": 0.2},
            "beta": {"kind": "constant", "value": 0.6},
        }
    )
    st = bendprop.simulate(hidden, "rom").states
    k = np.arange(5, len(st["t"]), 5)  # output interval 1 ms
    target = {"t": st["t"][k], "mu": st["mu"][k], "eps": st["eps"][k]}
    assert len(target["t"]) == 20
    csv = d / "target.csv"
    csv.write_text(
        "t,mu,eps\n" + "".join(f"{t!r},{m!r},{e!r}\n" for t, m, e in zip(*(map(float, target[c]) for c in ("t", "mu", "eps"))))
    )
    return cfg, csv, target


def _summary_equal(got, want, what):
    """Equal JSON objects, numbers to 1e-12 relative, wall times (keys with `seconds` in them:
    wall_seconds, reopt_seconds_mean, ...) skipped."""
    if isinstance(want, dict):
        assert isinstance(got, dict) and set(got) == set(want), f"{what}: keys {sorted(got)} vs {sorted(want)}"
        for k in want:
            if "seconds" not in k:
                _summary_equal(got[k], want[k], f"{what}.{k}")
    elif isinstance(want, (int, float)) and not isinstance(want, bool):
        assert got == pytest.approx(want, rel=1e-12, abs=0.0), f"{what}: {got} vs {want}"
    else:
        assert got == want, f"{what}: {got!r} vs {want!r}"


def _same_as_cli(r, cli_dir, py_dir):
    """r's arrays equal the CLI folder's files; the Python folder has the CLI's files and bytes
    (summary.json files: equal but for the wall times; mpc.csv: equal but for its two timing
    columns)."""
    ctl = read_csv(cli_dir / "controls.csv")
    assert list(ctl) == list(CONTROLS_COLUMNS) == list(r.controls)
    for c in CONTROLS_COLUMNS:
        assert_close(r.controls[c], ctl[c], 1e-12, f"controls.{c}")
    it = read_csv(cli_dir / "iterations.csv")
    assert list(it) == list(HISTORY_COLUMNS) == list(r.history)
    for c in HISTORY_COLUMNS:
        assert_close(r.history[c], it[c], 1e-12, f"iterations.{c}")
    summary = json.loads((cli_dir / "summary.json").read_text())
    _summary_equal(r.summary, summary, "summary")
    assert r.converged == summary["converged"] and r.reason == summary["reason"]
    assert r.iterations == summary["iterations"] and r.objective == pytest.approx(summary["objective"], rel=1e-12)
    assert r.parameters == pytest.approx(summary["parameters"], rel=1e-12)
    for run, sub in ((r.rom, "rom"), (r.full, "full")):
        states = read_csv(cli_dir / sub / "states.csv")
        for c in bendprop.STATES_COLUMNS:
            assert_close(run.states[c], states[c], 1e-12, f"{sub}.{c}")
    assert r.scenario == Scenario.from_toml(cli_dir / "scenario.toml")
    # out=: the same files; every byte of the deterministic ones.
    files = sorted(p.relative_to(cli_dir) for p in cli_dir.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(py_dir) for p in py_dir.rglob("*") if p.is_file())
    assert any(f.suffix == ".svg" for f in files)
    for f in files:
        a, b = (py_dir / f).read_bytes(), (cli_dir / f).read_bytes()
        if f.name == "summary.json":
            _summary_equal(json.loads(a), json.loads(b), str(f))
        elif f.name == "mpc.csv":
            x, y = read_csv(py_dir / f), read_csv(cli_dir / f)
            assert list(x) == list(y) == list(MPC_COLUMNS)
            for c in MPC_COLUMNS:
                if not c.endswith("seconds"):
                    assert (x[c] == y[c]).all(), f"mpc.csv {c} differs"
        else:
            assert a == b, f"{f} differs"
    _summary_equal(json.loads((py_dir / "summary.json").read_text()), r.summary, "written summary")


def test_track_equals_the_cli(cli, files, short, tmp_path):
    cfg, csv, target = files
    cli("control", "track", "--target", csv, "--config", cfg, "--family", "constant", "--out", tmp_path / "cli")
    t0 = time.time()
    r = bendprop.control.track(short, csv, family="constant", out=tmp_path / "py", figures=True)
    print(f"track: {time.time() - t0:.2f} s, {r.iterations} iterations")
    assert isinstance(r, bendprop.control.TrackResult) and r.problem == "track"
    assert r.converged, r.reason
    _same_as_cli(r, tmp_path / "cli", tmp_path / "py")
    # The ROM with the fitted controls reproduces its own target.
    assert r.summary["rom_outcome"]["tracking_rms_mu"] < 1e-6
    assert r.parameters["beta0"] == pytest.approx(0.6, rel=1e-4)


def test_track_with_target_columns_equals_the_cli_not_converged(cli, files, short, tmp_path):
    """The target as arrays (a dict) and a budget of one iteration: `--max-iter 1` exits 1,
    Python returns the same best iterate with converged False."""
    cfg, csv, target = files
    o = cli(
        "control", "track", "--target", csv, "--config", cfg, "--family", "constant", "--max-iter", 1,
        "--out", tmp_path / "cli", check=False,
    )
    assert o.returncode == 1, o.stderr
    r = bendprop.control.track(short, target, family="constant", max_iter=1, out=tmp_path / "py", figures=True)
    assert not r.converged and r.reason == "max iterations"
    _same_as_cli(r, tmp_path / "cli", tmp_path / "py")


def test_deliver_equals_the_cli(cli, files, short, tmp_path):
    cfg, _, _ = files
    args = ("--s-target", 0.045, "--t-final", 0.08, "--eps-min", 57, "--family", "constant")
    cli("control", "deliver", "--config", cfg, *args, "--out", tmp_path / "cli")
    t0 = time.time()
    r = bendprop.control.deliver(short, 0.045, 0.08, 57.0, family="constant", out=tmp_path / "py", figures=True)
    print(f"deliver: {time.time() - t0:.2f} s, {r.iterations} iterations")
    assert isinstance(r, bendprop.control.DeliverResult) and r.problem == "deliver"
    assert r.converged, r.reason
    _same_as_cli(r, tmp_path / "cli", tmp_path / "py")
    assert r.effort == r.objective == pytest.approx(r.summary["objective"], rel=1e-12)
    assert r.delivery == {"s_target": 0.045, "t_final": 0.08, "eps_min": 57.0}
    # The delivery met by the ROM to the optimiser's tolerance (1e-4 of L0 and of eps_min).
    assert r.mu_final >= 0.045 - 1e-4 * 0.2 and r.eps_min >= 57.0 * (1 - 1e-4)
    assert r.rom.t_end == pytest.approx(0.08) and r.scenario.t_end == pytest.approx(0.08)
    assert r.summary["method"] == "sqp"
    # The augmented Lagrangian: the CLI's `--method al`, the same optimum to the KKT test.
    cli("control", "deliver", "--config", cfg, *args, "--method", "al", "--out", tmp_path / "cli-al")
    a = bendprop.control.deliver(short, 0.045, 0.08, 57.0, family="constant", method="al", out=tmp_path / "py-al", figures=True)
    assert a.converged and a.summary["method"] == "al"
    _same_as_cli(a, tmp_path / "cli-al", tmp_path / "py-al")
    print(f"deliver: sqp effort {r.effort:.9e}, al {a.effort:.9e} m s")
    # Measured 2.0e-3 relative: the KKT test bounds f = E / E(start), and E(start) is about
    # 230 times the optimum here (crates/control/tests/deliver.rs checks the scaled difference).
    assert a.effort == pytest.approx(r.effort, rel=5e-3)


def test_mpc_equals_the_cli(cli, files, short, tmp_path):
    """A short closed loop (0.1 s, DT 0.025 s, H 0.05 s, 3 knots per window, 4 intervals) on the
    ROM-generated target: the result equals `bendprop control mpc`'s folder."""
    cfg, csv, target = files
    args = ("--interval", 0.025, "--horizon", 0.05, "--knots", 3)
    cli("control", "mpc", "--target", csv, "--config", cfg, *args, "--out", tmp_path / "cli")
    t0 = time.time()
    r = bendprop.control.mpc(short, csv, interval=0.025, horizon=0.05, knots=3, out=tmp_path / "py", figures=True)
    print(f"mpc: {time.time() - t0:.2f} s, {r.iterations} intervals")
    assert isinstance(r, bendprop.control.MpcResult) and r.problem == "mpc"
    assert r.converged and r.reason == "completed" and r.iterations == 4
    _same_as_cli(r, tmp_path / "cli", tmp_path / "py")
    m = read_csv(tmp_path / "cli" / "mpc.csv")
    assert tuple(r.steps) == MPC_COLUMNS == tuple(m)
    for c in MPC_COLUMNS:
        if not c.endswith("seconds"):
            assert_close(r.steps[c], m[c], 0.0, f"steps.{c}")
    assert (r.steps["reopt_seconds"] >= 0).all() and r.steps["reopt_seconds"].shape == (4,)
    # The intervals tile the horizon; the estimate at t = 0 is the rest state of the scenario.
    assert_close(r.steps["t"], [0.0, 0.025, 0.05, 0.075], 1e-12, "t")
    assert_close(r.steps["t_next"], [0.025, 0.05, 0.075, 0.1], 1e-12, "t_next")
    assert r.steps["mu_rate"][0] == 0.0 and r.steps["eps_rate"][0] == 0.0
    # full is the closed loop: its projected mu, eps at the interval ends are mu_full, eps_full.
    k = [int(round(t / short.output_interval)) for t in r.steps["t_next"]]
    assert_close(r.full.states["mu"][k], r.steps["mu_full"], 1e-12, "mu_full")
    assert_close(r.full.states["eps"][k], r.steps["eps_full"], 1e-12, "eps_full")


MPC_BAD = [
    ("interval", dict(interval=0.0), "> 0"),
    ("interval", dict(interval=0.06, horizon=0.05), "horizon"),
    ("horizon", dict(horizon=0.5), "t_end"),
    ("knots", dict(knots=1), "knots"),
    ("iterations", dict(iterations=0), "iterations"),
    ("rtol", dict(rtol=0.0), "1e-14"),
]


@pytest.mark.parametrize("field, kw, needle", MPC_BAD, ids=[f"{c[0]}-{i}" for i, c in enumerate(MPC_BAD)])
def test_bad_mpc_settings_name_the_field(files, short, tmp_path, field, kw, needle):
    _, csv, _ = files
    with pytest.raises(InputError) as e:
        bendprop.control.mpc(short, csv, out=tmp_path / "o", **{"interval": 0.025, "horizon": 0.05, **kw})
    assert e.value.field == field and needle in str(e.value), str(e.value)
    assert not (tmp_path / "o").exists()


TRACK_BAD = [
    ("knots", dict(knots=1)),
    ("knots", dict(knots=41)),
    ("knots", dict(knots=-2)),
    ("rtol", dict(rtol=0.0)),
    ("rtol", dict(rtol=0.1)),
    ("smoothness", dict(smoothness=-1.0)),
    ("smoothness", dict(smoothness=float("nan"))),
    ("family", dict(family="spline")),
    ("max_iter", dict(max_iter=2.5)),
]


@pytest.mark.parametrize("field, kw", TRACK_BAD, ids=[f"{f}={list(k.values())[0]}" for f, k in TRACK_BAD])
def test_bad_track_settings_name_the_field(files, short, tmp_path, field, kw):
    _, csv, _ = files
    with pytest.raises(InputError) as e:
        bendprop.control.track(short, csv, out=tmp_path / "o", **kw)
    assert e.value.field == field and f"`{field}`" in str(e.value), str(e.value)
    assert not (tmp_path / "o").exists()


def test_bad_targets_name_the_field(files, short, tmp_path):
    _, _, target = files
    cases = [
        ("t", {**target, "t": target["t"] + 0.5}, "horizon"),
        ("t", {**target, "t": target["t"][::-1].copy()}, "increase strictly"),
        ("eps", {"t": target["t"], "mu": target["mu"]}, "no column `eps`"),
        ("eps", {**target, "eps": -target["eps"]}, "> 0"),
        ("target", {**target, "w_mu": np.ones(20)}, "both weight columns"),
        ("target", {**target, "mu": target["mu"][:5]}, "unequal length"),
        ("w_eps", {**target, "w_mu": np.ones(20), "w_eps": -np.ones(20)}, ">= 0"),
        ("mu", {**target, "mu": np.ones((20, 2))}, "one-dimensional"),
        ("target", 3.0, "target CSV path"),
    ]
    for field, tg, needle in cases:
        with pytest.raises(InputError) as e:
            bendprop.control.track(short, tg, out=tmp_path / "o")
        assert e.value.field == field and needle in str(e.value), (field, str(e.value))
    # A target file: the file, line and column, as the CLI's messages.
    bad = tmp_path / "past.csv"
    bad.write_text("t,mu,eps\n0.05,0.05,20\n0.5,0.05,20\n")
    with pytest.raises(InputError) as e:
        bendprop.control.track(short, bad)
    assert e.value.field == "t" and e.value.line == 3 and e.value.file == str(bad) and "horizon" in str(e.value)
    missing = tmp_path / "missing.csv"
    missing.write_text("t,mu\n0.02,0.05\n")
    with pytest.raises(InputError) as e:
        bendprop.control.track(short, missing)
    assert e.value.field == "eps" and "missing column" in str(e.value)
    assert not (tmp_path / "o").exists()


DELIVER_BAD = [
    ("knots", (0.045, 0.08, 57.0), dict(knots=1), "2 to 40"),
    ("rtol", (0.045, 0.08, 57.0), dict(rtol=0.0), "1e-14"),
    ("t_final", (0.045, -1.0, 57.0), {}, "> 0"),
    ("t_final", (0.045, 1e9, 57.0), {}, "horizon limits"),
    ("s_target", (0.3, 0.08, 57.0), {}, "L0"),
    ("s_target", (0.0, 0.08, 57.0), {}, "L0"),
    ("eps_min", (0.045, 0.08, 150.0), {}, "initial sharpness"),
    ("eps_min", (0.045, 0.08, -1.0), {}, ">= 0"),
    ("family", (0.045, 0.08, 57.0), dict(family="spline"), "unknown family"),
    ("max_iter", (0.045, 0.08, 57.0), dict(max_iter=-1), ">= 0"),
    ("method", (0.045, 0.08, 57.0), dict(method="newton"), "unknown method"),
]


@pytest.mark.parametrize("field, args, kw, needle", DELIVER_BAD, ids=[f"{c[0]}-{i}" for i, c in enumerate(DELIVER_BAD)])
def test_bad_deliveries_name_the_field(short, tmp_path, field, args, kw, needle):
    with pytest.raises(InputError) as e:
        bendprop.control.deliver(short, *args, out=tmp_path / "o", **kw)
    assert e.value.field == field and needle in str(e.value), str(e.value)
    assert not (tmp_path / "o").exists()


# As in test_interrupt.py: the child restores Python's own SIGINT handler first (a process
# started from a background job inherits SIGINT as ignored, and Python then installs none).
CHILD = r"""
import signal
signal.signal(signal.SIGINT, signal.default_int_handler)
import sys, time, bendprop
out = sys.argv[1]
sc = bendprop.Scenario.builtin("bend-propagation")
target = {"t": [0.25, 0.5, 0.75, 1.0], "mu": [0.05, 0.08, 0.11, 0.14], "eps": [90.0, 80.0, 70.0, 60.0]}
print("ready", flush=True)
t0 = time.time()
try:
    bendprop.control.track(sc, target, knots=40, rtol=1e-10, max_iter=1000, out=out)
except KeyboardInterrupt:
    print(f"KeyboardInterrupt after {time.time() - t0:.3f} s", flush=True)
    sys.exit(3)
print("finished", flush=True)
"""


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_sigint_during_track_raises_keyboard_interrupt_and_writes_nothing(tmp_path):
    out = tmp_path / "out"
    p = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert p.stdout.readline().strip() == "ready"
    time.sleep(1.0)  # inside the optimisation (40 knots at rtol 1e-10 over 1.25 s: minutes)
    sent = time.time()
    p.send_signal(signal.SIGINT)
    try:
        stdout, stderr = p.communicate(timeout=60)  # a hang guard, not a speed assertion
    except subprocess.TimeoutExpired:
        p.kill()
        raise AssertionError("the optimisation did not stop within 60 s of SIGINT")
    print(f"track: stopped {time.time() - sent:.3f} s after SIGINT")
    assert p.returncode == 3, (stdout, stderr)
    assert "KeyboardInterrupt after" in stdout and "finished" not in stdout
    assert not out.exists() and not list(tmp_path.glob(".*"))
