"""run(): the metrics, files and DataFrames of `vdbench run`."""
import json

import numpy as np
import pandas as pd
import pytest

import vdbench
from conftest import close


@pytest.mark.parametrize("scenario,seed", [("scenarios/straight.toml", 3),
                                           ("scenarios/circle.toml", 1)])
def test_metrics_equal_the_clis_metrics_json(cli, tmp_path, scenario, seed):
    cli("run", scenario, "--seed", seed, "--out", tmp_path / "cli")
    want = json.loads((tmp_path / "cli" / "metrics.json").read_text())
    r = vdbench.run(scenario, seed=seed)
    close(r.metrics, want, 1e-12)
    assert r.floor == want["crb"]
    assert set(r.metrics_table.index) == set(want["estimators"])


def test_files_are_the_clis_byte_for_byte(cli, tmp_path):
    cli("run", "scenarios/straight.toml", "--seed", 2, "--out", tmp_path / "cli")
    r = vdbench.run(vdbench.Scenario.load("scenarios/straight.toml"), seed=2)
    written = r.to_files(tmp_path / "py")
    assert len(written) == 4 + 2 * len(r.estimates) + 1
    for p in written:
        rel = pathlib_rel(p, tmp_path / "py")
        assert (tmp_path / "py" / rel).read_bytes() == (tmp_path / "cli" / rel).read_bytes(), rel


def pathlib_rel(p, base):
    import pathlib
    return pathlib.Path(p).relative_to(base)


def test_frames_have_the_csv_columns_and_values(cli, tmp_path):
    cli("run", "scenarios/straight.toml", "--seed", 5, "--out", tmp_path)
    r = vdbench.run("scenarios/straight.toml", seed=5)
    frames = {"truth.csv": r.truth, "gnss.csv": r.gnss, "imu.csv": r.imu}
    frames.update({f"estimates/{n}.csv": r.estimates[n] for n in r.estimates})
    assert "estimates/cascade.csv" in frames
    for rel, df in frames.items():
        want = pd.read_csv(tmp_path / rel)
        assert list(df.columns) == list(want.columns), rel
        assert df.dtypes.unique().tolist() == [np.float64], rel
        # Shortest round-trip text: parsing the CSV gives the very bits.
        np.testing.assert_array_equal(df.to_numpy(), want.to_numpy(dtype=np.float64), rel)


def test_estimators_replace_the_files_list_in_order():
    r = vdbench.run("scenarios/straight.toml", estimators=["ins-ekf", "naive-ca"])
    assert list(r.estimates) == ["ins-ekf", "naive-ca"]
    assert list(r.metrics["estimators"]) == ["ins-ekf", "naive-ca"]
    full = vdbench.run("scenarios/straight.toml")
    close(r.metrics["estimators"]["ins-ekf"], full.metrics["estimators"]["ins-ekf"], 0.0)


def test_set_overrides_as_the_cli_does(cli, tmp_path):
    cli("run", "scenarios/straight.toml", "--set", "gnss.rate_hz=4",
        "--set", "metrics.steady_state_window_s=[10,50]", "--out", tmp_path)
    want = json.loads((tmp_path / "metrics.json").read_text())
    sc = vdbench.Scenario.load("scenarios/straight.toml",
                               set={"gnss.rate_hz": 4, "metrics.steady_state_window_s": [10, 50]})
    close(vdbench.run(sc).metrics, want, 1e-12)


def test_bad_values_raise_config_error_with_the_clis_message(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    text = open("scenarios/straight.toml").read().replace("mass_kg = 20.0", "mass_kg = -3.0")
    bad.write_text(text)
    p = cli("run", bad, "--out", tmp_path / "o", check=False)
    assert p.returncode == 2
    with pytest.raises(vdbench.ConfigError) as e:
        vdbench.Scenario.load(bad)
    assert p.stderr.strip() == f"error: {e.value}"
    assert (e.value.file, e.value.key) == (str(bad), "vehicle.mass_kg")
    line = next(i for i, ln in enumerate(text.splitlines(), 1) if "mass_kg = -3.0" in ln)
    assert e.value.line == line and e.value.column > 1
    assert isinstance(e.value, vdbench.VdbenchError)


def test_bad_set_and_unknown_estimator_are_config_errors():
    with pytest.raises(vdbench.ConfigError, match=r"gnss\.rate_hz = -1"):
        vdbench.Scenario.load("scenarios/straight.toml", set={"gnss.rate_hz": -1})
    with pytest.raises(vdbench.ConfigError, match="unknown config path `gnss.rate`"):
        vdbench.Scenario.load("scenarios/straight.toml", set=["gnss.rate=2"])
    with pytest.raises(vdbench.ConfigError, match="no-such-filter"):
        vdbench.run("scenarios/straight.toml", estimators=["no-such-filter"])


def test_from_toml_positions_syntax_errors():
    with pytest.raises(vdbench.ConfigError) as e:
        vdbench.Scenario.from_toml("name = \"x\"\n[vehicle\n", file_name="inline.toml")
    assert (e.value.file, e.value.line) == ("inline.toml", 2)
    assert str(e.value).startswith("inline.toml:2:")


def test_same_seed_same_bits():
    a = vdbench.run("scenarios/circle.toml", seed=9, estimators=["cascade"])
    b = vdbench.run("scenarios/circle.toml", seed=9, estimators=["cascade"])
    assert a._data.metrics_json == b._data.metrics_json
    np.testing.assert_array_equal(a.estimates["cascade"].to_numpy(),
                                  b.estimates["cascade"].to_numpy())
