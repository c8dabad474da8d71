"""project and fit_points: vectorised equals per-profile, and both equal the CLI's fit."""

import numpy as np
import pytest

import bendprop
from bendprop import InputError
from conftest import assert_close, read_csv


@pytest.fixture(scope="module")
def history():
    """A full rod's curvature history: s [m] and kappa [1/m], frames x s (real profiles)."""
    run = bendprop.simulate("bend-propagation", "full", t_end=0.2)
    c = run.curvature
    times = np.unique(c["t"])
    s = c["s"][c["t"] == times[0]]
    kappa = np.stack([c["kappa"][c["t"] == t] for t in times])
    return times, s, kappa


def lorentz(s, mu, eps, k=1.2):
    return k * eps / (1 + (eps * (s - mu)) ** 2)


def test_recovers_known_parameters():
    s = np.linspace(0, 0.2, 101)
    kappa = np.stack([lorentz(s, mu, eps) for mu, eps in [(0.05, 60.0), (0.1, 90.0), (0.12, 40.0)]])
    f = bendprop.project(s, kappa)
    assert list(f)[:5] == list(bendprop.FIT_COLUMNS)
    assert np.allclose(f["mu"], [0.05, 0.1, 0.12], rtol=1e-9)
    assert np.allclose(f["eps"], [60.0, 90.0, 40.0], rtol=1e-9)
    assert np.all(f["k"] == 1.2) and np.all(f["residual_rms"] < 1e-8)
    g = bendprop.project(s, lorentz(s, 0.07, 70.0, k=1.65), fit_k=True)
    assert g["k"][0] == pytest.approx(1.65, rel=1e-9) and np.isnan(g["t"][0])


def test_vectorised_equals_per_profile(history):
    times, s, kappa = history
    for kw in (dict(k=1.2), dict(fit_k=True)):
        batch = bendprop.project(s, kappa, t=times, **kw)
        for i in range(0, len(times), 7):
            one = bendprop.project(s, kappa[i], **kw)
            for c in ("mu", "eps", "k", "residual_rms"):
                assert batch[c][i] == one[c][0] or (np.isnan(batch[c][i]) and np.isnan(one[c][0])), (kw, i, c)
        assert np.array_equal(batch["t"], times)


def write_profiles(path, times, s, kappa):
    with open(path, "w") as f:
        f.write("t,s,kappa\n")
        for t, row in zip(times, kappa):
            for si, ki in zip(s, row):
                f.write(f"{float(t)!r},{float(si)!r},{float(ki)!r}\n")


@pytest.mark.parametrize("fit_k", [False, True])
def test_warm_start_equals_the_cli_fit_curvature(cli, tmp_path, history, fit_k):
    times, s, kappa = history
    p = tmp_path / "k.csv"
    write_profiles(p, times, s, kappa)
    args = ["--fit-k"] if fit_k else ["--k", 1.2]
    cli("fit", "curvature", p, *args, "--out", tmp_path / "fit.csv")
    want = read_csv(tmp_path / "fit.csv")
    got = bendprop.project(s, kappa, t=times, fit_k=fit_k, warm_start=True)
    for c in bendprop.FIT_COLUMNS:
        assert_close(got[c], want[c], 1e-12, c)
    # The parallel cold starts land on the same minima within the solver's tolerance.
    cold = bendprop.project(s, kappa, t=times, fit_k=fit_k)
    assert_close(cold["mu"], want["mu"], 1e-6, "cold mu")


def test_single_profile_equals_the_cli(cli, tmp_path, history):
    _, s, kappa = history
    p = tmp_path / "one.csv"
    with open(p, "w") as f:
        f.write("s,kappa\n")
        for si, ki in zip(s, kappa[-1]):
            f.write(f"{float(si)!r},{float(ki)!r}\n")
    cli("fit", "curvature", p, "--out", tmp_path / "fit.csv")
    want = read_csv(tmp_path / "fit.csv")
    got = bendprop.project(s, kappa[-1])
    for c in bendprop.FIT_COLUMNS:
        assert_close(got[c], want[c], 1e-12, c)


def test_a_flat_profile_is_a_nan_row_with_its_reason():
    s = np.linspace(0, 0.2, 50)
    kappa = np.stack([lorentz(s, 0.1, 50.0), np.zeros_like(s), lorentz(s, 0.05, 50) + lorentz(s, 0.15, 50)])
    f = bendprop.project(s, kappa)
    assert np.isfinite(f["mu"][0]) and f["error"][0] == ""
    assert np.isnan(f["mu"][1]) and "flat" in f["error"][1]
    assert np.isnan(f["mu"][2]) and f["error"][2] != ""


@pytest.mark.parametrize(
    "s, kappa, kw, field",
    [
        (np.array([0.0, 0.1, 0.05, 0.2]), np.ones(4), {}, "s"),  # unsorted
        (np.array([0.0, 0.1, 0.2]), np.ones(3), {}, "s"),  # too few points
        (np.array([-0.1, 0.0, 0.1, 0.2]), np.ones(4), {}, "s"),  # negative arc length
        (np.linspace(0, 0.2, 5), np.array([1, 2, np.nan, 2, 1.0]), {}, "kappa"),  # NaN
        (np.linspace(0, 0.2, 5), np.ones((2, 4)), {}, "kappa"),  # shape
        (np.linspace(0, 0.2, 5), [["a"] * 5], {}, "kappa"),  # non-numeric
        (np.linspace(0, 0.2, 5), np.ones(5), {"k": 0.0}, "k"),
        (np.linspace(0, 0.2, 5), np.ones((2, 5)), {"t": [0.0]}, "t"),
        (np.linspace(0, 0.2, 5), np.ones((2, 5)), {"t": [1.0, 0.0], "warm_start": True}, "t"),
        (np.ones((2, 2)), np.ones(4), {}, "s"),
    ],
)
def test_bad_input_names_the_field(s, kappa, kw, field):
    with pytest.raises(InputError) as e:
        bendprop.project(s, kappa, **kw)
    assert e.value.field == field, str(e.value)


def arm_points(n_frames=5, n_points=12):
    """Labelled points along ROM shapes (base first), as a t,x,y table."""
    run = bendprop.simulate("bend-propagation", "rom", t_end=0.5)
    t, x, y = [], [], []
    for ti, xs, ys in run.snapshots()[1 : n_frames + 1]:
        idx = np.linspace(0, len(xs) - 1, n_points).round().astype(int)
        t += [ti] * n_points
        x += list(xs[idx])
        y += list(ys[idx])
    return np.array(t), np.array(x), np.array(y)


def test_fit_points_equals_the_cli(cli, tmp_path):
    t, x, y = arm_points()
    p = tmp_path / "pts.csv"
    with open(p, "w") as f:
        f.write("t,x,y\n")
        for row in zip(t, x, y):
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    cli("fit", "points", p, "--out", tmp_path / "o")
    got = bendprop.fit_points(t, x, y)
    for name, d in (("fit.csv", got["fit"]), ("curvature.csv", got["curvature"]), ("shape.csv", got["shape"])):
        want = read_csv(tmp_path / "o" / name)
        for c in want:
            assert_close(d[c], want[c], 1e-12, f"{name}:{c}")
    # Frames x points arrays give the same.
    n = 12
    two_d = bendprop.fit_points(t[::n], x.reshape(-1, n), y.reshape(-1, n))
    assert np.array_equal(two_d["fit"]["eps"], got["fit"]["eps"])
    spline = bendprop.fit_points(t, x, y, method="spline", fit_k=True)
    assert np.isfinite(spline["fit"]["eps"]).all()


@pytest.mark.parametrize(
    "edit, kw, field",
    [
        ("repeat", {}, "x"),
        ("decrease", {}, "t"),
        ("few", {}, "t"),
        ("nan", {}, "y"),
        (None, {"length": -0.2}, "length"),
        (None, {"method": "magic"}, "method"),
        (None, {"k": -1.0}, "k"),
    ],
)
def test_fit_points_bad_input_names_the_field(edit, kw, field):
    t, x, y = arm_points(2, 6)
    if edit == "repeat":
        x[3], y[3] = x[2], y[2]
    elif edit == "decrease":
        t[6:] = t[0] - 0.1
    elif edit == "few":
        t, x, y = t[:9], x[:9], y[:9]
    elif edit == "nan":
        y[4] = np.nan
    with pytest.raises(InputError) as e:
        bendprop.fit_points(t, x, y, **kw)
    assert e.value.field == field, str(e.value)
