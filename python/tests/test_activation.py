"""A Python activation u(s, t) in both models."""

import numpy as np
import pytest

import bendprop
from bendprop import InputError, Scenario

A, BETA, V, LEAD0 = 200.0, 0.5, 0.16, 0.04  # the bend-propagation wave (scenario TOML)


def wave(s, t):
    """The scenario's stiffening wave u = beta / (1 + exp(a (s - alpha(t)))), with du/dt."""
    e = np.exp(A * (s - (LEAD0 + V * t)))
    return BETA / (1 + e), BETA * A * V * e / (1 + e) ** 2


def wave_u(s, t):
    return wave(s, t)[0]


def rel(a, b):
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


@pytest.fixture(scope="module")
def sc():
    return Scenario.builtin("bend-propagation")


def test_rom_with_the_wave_written_in_python_reproduces_the_builtin(sc):
    ref = bendprop.simulate(sc, "rom", t_end=0.5)
    r = bendprop.simulate(sc, "rom", t_end=0.5, activation=wave)
    # Measured 6.6e-16 (mu), 1.5e-15 (eps), 8.1e-15 (kinetic): numpy's exp against the
    # wave's cached exponentials.
    for c in ("mu", "eps", "muscle_work", "elastic"):
        assert rel(r.states[c], ref.states[c]) < 1e-12, c
    assert r.activation_calls > 0
    # At most one call per right-hand side and per output sample (measured 1,809 calls for
    # 1,568 right-hand sides and 501 samples), each with every quadrature node.
    assert r.activation_calls <= r.summary["rhs_evals"] + len(r.states["t"])


def test_rom_du_dt_by_central_differences(sc):
    ref = bendprop.simulate(sc, "rom", t_end=0.5)
    exact = bendprop.simulate(sc, "rom", t_end=0.5, activation=wave)
    fd = bendprop.simulate(sc, "rom", t_end=0.5, activation=wave_u)
    # Three calls per evaluation without du_dt (u(t), u(t + h), u(t - h)); the step sequence
    # may differ by a step or two from the exact-rate run.
    assert fd.activation_calls % 3 == 0
    assert abs(fd.activation_calls / 3 - exact.activation_calls) <= 0.05 * exact.activation_calls
    # Measured 1.1e-10 (mu), 5.0e-10 (eps), 1.4e-10 (muscle_work) at h = 1e-6 s.
    for c in ("mu", "eps", "muscle_work"):
        assert rel(fd.states[c], ref.states[c]) < 1e-8, c


def test_full_rod_with_the_wave_in_python(sc):
    ref = bendprop.simulate(sc, "full", t_end=0.01)
    r = bendprop.simulate(sc, "full", t_end=0.01, activation=wave)
    # The rod's state agrees to round-off (measured 4e-15 in kinetic energy); mu and eps are
    # the projection's iterative solution, which moves within its own tolerance (measured
    # 9e-10, 2.5e-9).
    for c in ("kinetic", "elastic", "muscle", "muscle_work", "tip_x", "tip_y"):
        assert rel(r.states[c], ref.states[c]) < 1e-12, c
    for c in ("mu", "eps"):
        assert rel(r.states[c], ref.states[c]) < 1e-7, c
    # One call per kick and per output sample (measured 1,011 for 1,000 steps, 11 samples).
    assert r.activation_calls <= r.summary["kicks"] + len(r.states["t"])


def test_compare_with_a_python_activation(sc):
    c = bendprop.compare(sc, t_end=0.01, activation=wave)
    ref = bendprop.compare(sc, t_end=0.01)
    assert c.diff["mu_rms"] == pytest.approx(ref.diff["mu_rms"], rel=1e-6)


def test_a_scalar_activation_is_uniform(sc):
    r = bendprop.simulate(sc, "rom", t_end=0.05, activation=lambda s, t: 0.0)
    passive = bendprop.simulate(sc.replace(activation=None), "rom", t_end=0.05)
    assert rel(r.states["eps"], passive.states["eps"]) < 1e-14


def test_an_exception_in_the_activation_propagates(sc):
    def bad(s, t):
        if t > 0.01:
            raise ZeroDivisionError("user bug")
        return 0.0

    with pytest.raises(ZeroDivisionError, match="user bug"):
        bendprop.simulate(sc, "rom", t_end=0.1, activation=bad)


@pytest.mark.parametrize(
    "f, what",
    [
        (lambda s, t: 1.5, "outside [0, 1]"),
        (lambda s, t: np.full(s.shape, np.nan), "must be finite"),
        (lambda s, t: np.zeros(3), "nodes"),
        (lambda s, t: (0.0, 0.0, 0.0), "tuple of 3"),
    ],
)
def test_bad_activation_values_raise_naming_the_activation(sc, f, what):
    with pytest.raises(InputError) as e:
        bendprop.simulate(sc, "rom", t_end=0.05, activation=f)
    assert e.value.field == "activation" and what in str(e.value), str(e.value)


def test_a_run_with_a_python_activation_cannot_be_written(sc, tmp_path):
    r = bendprop.simulate(sc, "rom", t_end=0.01, activation=wave)
    with pytest.raises(InputError) as e:
        r.write(tmp_path / "x")
    assert e.value.field == "out" and not (tmp_path / "x").exists()
