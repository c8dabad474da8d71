"""Scenario: built-ins, TOML round trip against the CLI, edits, bad input naming the field."""

import pickle

import pytest

import bendprop
from bendprop import InputError, Scenario


def test_builtin_names_and_lookup():
    assert Scenario.builtin_names() == list(bendprop.BUILTIN_SCENARIOS)
    assert set(Scenario.builtin_names()) == {
        "unfolding",
        "bend-propagation",
        "experiment-case-1",
        "experiment-case-2",
    }
    sc = Scenario.builtin("bend-propagation")
    assert sc.name == "bend-propagation"
    assert sc.t_end == 1.25
    assert sc.output_interval == 1e-3
    assert sc.length == 0.2
    assert sc.snapshot_times[0] == 0.0 and sc.snapshot_times[-1] == 1.25


@pytest.mark.parametrize("name", ["unfolding", "bend-propagation", "experiment-case-1", "experiment-case-2"])
def test_to_toml_is_what_the_cli_prints_and_parses_back(cli, name):
    sc = Scenario.builtin(name)
    text = sc.to_toml()
    assert text == cli("scenario", "show", name).stdout
    back = Scenario.from_toml(text)
    assert back == sc
    assert back.to_toml() == text


def test_from_toml_reads_a_path(tmp_path):
    sc = Scenario.builtin("unfolding")
    p = tmp_path / "u.toml"
    p.write_text(sc.to_toml())
    assert Scenario.from_toml(p) == sc
    assert Scenario.from_toml(str(p)) == sc


def test_from_toml_errors_name_line_field_and_file(tmp_path):
    text = Scenario.builtin("unfolding").to_toml()
    bad = text.replace("rtol = 1e-8", "rtol = -1.0")
    with pytest.raises(InputError) as e:
        Scenario.from_toml(bad)
    assert e.value.field == "numerics.rtol"
    assert e.value.line == [i + 1 for i, l in enumerate(bad.splitlines()) if l.startswith("rtol")][0]
    p = tmp_path / "bad.toml"
    p.write_text(bad)
    with pytest.raises(ValueError) as e:
        Scenario.from_toml(p)
    assert e.value.file == str(p) and "numerics.rtol" in str(e.value) and str(p) in str(e.value)
    with pytest.raises(InputError) as e:
        Scenario.from_toml(tmp_path / "missing.toml")
    assert "cannot read scenario file" in str(e.value)


def test_replace_updates_tables_keys_and_removes():
    sc = Scenario.builtin("bend-propagation")
    e = sc.replace(damping={"preset": "elastica-octopus"})
    assert e.to_dict()["damping"] == {"preset": "elastica-octopus"}
    assert e != sc and sc.to_dict()["damping"] == {"preset": "table-i-literal"}
    d = sc.replace(**{"numerics.rtol": 1e-7, "initial.mu0": 0.05}, name="x").to_dict()
    assert d["numerics"]["rtol"] == 1e-7 and d["initial"]["mu0"] == 0.05 and d["name"] == "x"
    # Other keys of an updated table stay.
    assert d["numerics"]["n_elements"] == 100
    passive = sc.replace(activation=None)
    assert "activation" not in passive.to_dict()
    assert "No [activation] table" in passive.to_toml()
    mp = sc.replace(damping={"preset": "mass-proportional", "nu": 2.0})
    assert mp.to_dict()["damping"]["nu"] == 2.0
    back = mp.replace(damping={"preset": "table-i-literal", "nu": None})
    assert back == sc
    wave = sc.replace(activation={"beta": {"kind": "constant", "value": 0.3}})
    assert wave.to_dict()["activation"]["beta"] == {"kind": "constant", "value": 0.3}
    assert wave.to_dict()["activation"]["alpha"] == sc.to_dict()["activation"]["alpha"]
    # The edited TOML runs in the CLI and parses back exactly.
    assert Scenario.from_toml(wave.to_toml()) == wave


def test_with_t_end_trims_snapshots():
    sc = Scenario.builtin("bend-propagation").with_t_end(0.12)
    assert sc.t_end == 0.12
    assert sc.snapshot_times[-1] == 0.12 and all(t <= 0.12 for t in sc.snapshot_times)
    with pytest.raises(InputError) as e:
        Scenario.builtin("unfolding").with_t_end(-1.0)
    assert e.value.field == "t_end"


def test_pickle_round_trip():
    sc = Scenario.builtin("experiment-case-2").replace(numerics={"rtol": 1e-9})
    assert pickle.loads(pickle.dumps(sc)) == sc


@pytest.mark.parametrize(
    "edit, field",
    [
        (dict(muscle={"zeta3": 1.0}), "muscle.zeta3"),  # unknown TOML key
        (dict(dampin={"preset": "custom"}), "dampin"),  # unknown table
        (dict(numerics={"rtol": "abc"}), "numerics.rtol"),  # non-numeric
        (dict(numerics={"rtol": float("nan")}), "numerics.rtol"),  # NaN
        (dict(initial={"eps0": 0.0}), "initial.eps0"),  # eps <= 0
        (dict(initial={"eps0": -3.0}), "initial.eps0"),
        (dict(rod={"length": -0.2}), "rod.length"),  # negative length
        (dict(numerics={"n_elements": 1}), "numerics.n_elements"),
        (dict(damping={"preset": "fast"}), "damping.preset"),
        (dict(damping={"preset": "mass-proportional"}), "damping.nu"),
        (dict(t_end=0.5), "snapshot_times"),  # snapshots beyond t_end
        ({"numerics.dt_full": "fast"}, "numerics.dt_full"),
        ({"activation.steepness": -1.0}, "activation.steepness"),
        ({"nosuch.key": 1.0}, "nosuch.key"),
    ],
)
def test_bad_edits_raise_input_error_naming_the_field(edit, field):
    sc = Scenario.builtin("bend-propagation")
    with pytest.raises(InputError) as e:
        sc.replace(**edit)
    assert e.value.field == field, str(e.value)
    assert f"`{field}`" in str(e.value)
    assert isinstance(e.value, ValueError)


def test_unknown_builtin_names_the_field():
    with pytest.raises(ValueError) as e:
        Scenario.builtin("nope")
    assert e.value.field == "scenario" and "bend-propagation" in str(e.value)


def test_missing_key_is_refused():
    text = Scenario.builtin("unfolding").to_toml()
    lines = [l for l in text.splitlines() if not l.startswith("rtol")]
    with pytest.raises(InputError) as e:
        Scenario.from_toml("\n".join(lines) + "\n")
    assert "rtol" in str(e.value)
