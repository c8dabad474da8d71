"""sweep: the control map equals the CLI's phase.csv."""

import numpy as np
import pytest

import bendprop
from bendprop import InputError
from conftest import assert_close, read_csv


def test_sweep_equals_the_cli(cli, tmp_path):
    cli("sweep", "--v0", "0.5:2.0:3", "--beta0", "0.2:1:3", "--jobs", 2, "--out", tmp_path / "s")
    m = bendprop.sweep(v0=(0.5, 2.0, 3), beta0="0.2:1:3", jobs=2)
    want = read_csv(tmp_path / "s" / "phase.csv")
    got = m.columns()
    assert m.min_eps.shape == (3, 3)
    for c in ("v0_over_L0", "beta0", "min_eps", "t_reached"):
        assert_close(got[c], want[c], 1e-12, c)
    assert list(got["stop_reason"]) == want["stop_reason"]
    assert m.stop_reason.shape == (3, 3)


def test_cells_do_not_depend_on_jobs_and_out_is_the_cli_folder(tmp_path):
    a = bendprop.sweep(v0=(1.0, 2.0, 2), beta0=(0.5, 1.0, 2), jobs=1, out=tmp_path / "a")
    b = bendprop.sweep(v0=(1.0, 2.0, 2), beta0=(0.5, 1.0, 2), jobs=2)
    assert np.array_equal(a.min_eps, b.min_eps)
    phase = read_csv(tmp_path / "a" / "phase.csv")
    assert_close(phase["min_eps"], a.min_eps.ravel(), 0.0, "phase.csv")
    assert (tmp_path / "a" / "summary.json").is_file()
    # v0-major: row i is v0[i].
    one = bendprop.sweep(v0=2.0, beta0=(0.5, 1.0, 2))
    assert np.array_equal(one.min_eps[0], a.min_eps[1])


def test_to_pandas_is_phase_csv():
    pytest.importorskip("pandas")
    df = bendprop.sweep(v0=(1.0, 2.0, 2), beta0=(0.5, 1.0, 2)).to_pandas()
    assert list(df.columns) == ["v0_over_L0", "beta0", "min_eps", "t_reached", "stop_reason"]
    assert len(df) == 4


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(v0=(2.0, 1.0, 3)), "v0"),
        (dict(v0="1:2"), "v0"),
        (dict(beta0=(0.0, 1.0, 0)), "beta0"),
        (dict(v0=(0.0, 1.0, 2)), "v0"),
        (dict(t_end=-1.0), "t_end"),
        (dict(jobs=0), "jobs"),
        (dict(eps_bend=0.0), "eps_bend"),
    ],
)
def test_bad_grids_name_the_field(kwargs, field):
    with pytest.raises(InputError) as e:
        bendprop.sweep(**{"v0": (1.0, 2.0, 2), "beta0": (0.5, 1.0, 2), **kwargs})
    assert e.value.field == field, str(e.value)
