"""simulate / compare: the numbers equal the CLI's files for the same scenario."""

import json

import numpy as np
import pytest

import bendprop
from bendprop import InputError, Scenario, SimulationError
from conftest import assert_close, read_csv

# Short horizons keep the suite fast; the comparison is exact whatever the horizon.
CASES = [("rom", "bend-propagation", 0.3), ("full", "bend-propagation", 0.03), ("rom", "experiment-case-1", 0.2)]


@pytest.mark.parametrize("model, name, t_end", CASES)
def test_simulate_equals_the_cli_files(cli, tmp_path, model, name, t_end):
    out = tmp_path / "cli"
    cli("simulate", "--model", model, "--scenario", name, "--t-end", t_end, "--out", out)
    run = bendprop.simulate(name, model, t_end=t_end)
    states = read_csv(out / "states.csv")
    assert list(states) == list(bendprop.STATES_COLUMNS) == list(run.states)
    for c in bendprop.STATES_COLUMNS:
        assert_close(run.states[c], states[c], 1e-12, f"states.{c}")
    for fname, got in (("curvature.csv", run.curvature), ("shape.csv", run.shape)):
        want = read_csv(out / fname)
        assert list(want) == list(got)
        for c in want:
            assert_close(got[c], want[c], 1e-12, f"{fname}:{c}")
    summary = json.loads((out / "summary.json").read_text())
    for key in ("model", "scenario", "t_end", "t_reached", "stop_reason", "stop_detail", "steps", "max_peak_kappa"):
        assert run.summary[key] == summary[key], key
    assert run.stop_reason == summary["stop_reason"] == "completed"
    assert run.t_reached == pytest.approx(t_end, rel=1e-12)
    assert run.scenario == Scenario.builtin(name).with_t_end(t_end)


def test_a_toml_scenario_equals_the_cli_config_run(cli, tmp_path):
    sc = Scenario.builtin("bend-propagation").replace(
        damping={"preset": "elastica-octopus"}, numerics={"rtol": 1e-9}
    ).with_t_end(0.25)
    p = tmp_path / "s.toml"
    p.write_text(sc.to_toml())
    cli("simulate", "--model", "rom", "--config", p, "--out", tmp_path / "o")
    run = bendprop.simulate(sc, "rom")
    states = read_csv(tmp_path / "o" / "states.csv")
    for c in bendprop.STATES_COLUMNS:
        assert_close(run.states[c], states[c], 1e-12, c)


def test_write_gives_the_cli_folder(cli, tmp_path):
    cli("simulate", "--model", "rom", "--scenario", "unfolding", "--t-end", 0.1, "--out", tmp_path / "cli")
    run = bendprop.simulate("unfolding", "rom", t_end=0.1, out=tmp_path / "py")
    for f in ("states.csv", "curvature.csv", "shape.csv", "scenario.toml"):
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    run.write(tmp_path / "py2", figures=True)
    assert (tmp_path / "py2" / "states.svg").is_file()
    assert json.loads((tmp_path / "py2" / "summary.json").read_text())["steps"] == run.summary["steps"]


def test_compare_equals_the_cli(cli, tmp_path):
    cli("compare", "--scenario", "bend-propagation", "--t-end", 0.03, "--out", tmp_path / "c")
    c = bendprop.compare("bend-propagation", t_end=0.03)
    want = json.loads((tmp_path / "c" / "comparison.json").read_text())
    for key in ("mu_rms", "mu_max_abs", "eps_rms", "eps_max_abs", "samples_compared"):
        assert c.diff[key] == pytest.approx(want[key], rel=1e-12), key
    assert c.diff["t_common"] == pytest.approx(want["t_common_end"], rel=1e-12)
    for run, sub in ((c.rom, "rom"), (c.full, "full")):
        states = read_csv(tmp_path / "c" / sub / "states.csv")
        for col in ("mu", "eps", "kinetic", "dissipated"):
            assert_close(run.states[col], states[col], 1e-12, f"{sub}.{col}")


def test_to_pandas_has_the_csv_columns():
    pd = pytest.importorskip("pandas")
    run = bendprop.simulate("unfolding", "rom", t_end=0.05)
    df = run.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == list(bendprop.STATES_COLUMNS) and len(df) == 51
    assert list(run.to_pandas("shape").columns) == ["t", "s", "x", "y"]
    assert list(bendprop.to_pandas(run.curvature).columns) == ["t", "s", "kappa"]


def test_energy_balance_from_python():
    # kinetic + elastic + muscle + dissipated - muscle_work is conserved (interface.md).
    st = bendprop.simulate("bend-propagation", "rom", t_end=0.5).states
    e = st["kinetic"] + st["elastic"] + st["muscle"] + st["dissipated"] - st["muscle_work"]
    assert np.abs(e - e[0]).max() < 1e-6 * (st["elastic"][0] + st["muscle"].max())


def test_mass_matrix_singular_is_a_normal_end():
    run = bendprop.simulate("bend-propagation", "rom")
    assert run.stop_reason in ("completed", "mass_matrix_singular")
    assert len(run.snapshots()) == len(np.unique(run.shape["t"]))


def test_divergence_raises_simulation_error_with_the_run():
    sc = Scenario.builtin("bend-propagation").replace(numerics={"dt_full": 5e-4})
    with pytest.raises(SimulationError) as e:
        bendprop.simulate(sc, "full", t_end=0.2)
    run = e.value.run
    assert run.stop_reason == "diverged" and "diverged" in str(e.value)
    assert run.t_reached < 0.2 and np.isfinite(run.states["kinetic"]).all()
    assert isinstance(e.value, RuntimeError)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(model="fem"), "model"),
        (dict(t_end=-1.0), "t_end"),
        (dict(t_end=float("nan")), "t_end"),
        (dict(activation=3.0), "activation"),
        (dict(activation=lambda s, t: 0.0, fd_step=0.0), "fd_step"),
        (dict(activation=lambda s, t: 0.0, breakpoints=[0.2, 0.1]), "breakpoints"),
        (dict(activation=lambda s, t: 0.0, out="x"), "out"),
    ],
)
def test_bad_arguments_name_the_field(kwargs, field):
    with pytest.raises(InputError) as e:
        bendprop.simulate("unfolding", **{"t_end": 0.01, **kwargs})
    assert e.value.field == field, str(e.value)


def test_a_scenario_argument_must_be_a_scenario_or_a_name():
    with pytest.raises(InputError) as e:
        bendprop.simulate(42, "rom")
    assert e.value.field == "scenario"
