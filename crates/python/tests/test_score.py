"""score(): `vdbench score` from Python."""
import json

import vdbench
from conftest import close


def test_scoring_a_runs_estimates_gives_its_metrics():
    sc = vdbench.Scenario.load("scenarios/straight.toml")
    r = vdbench.run(sc, seed=2)
    for name in ["ins-ekf", "cascade"]:
        s = vdbench.score(r.estimates[name], truth=r, scenario=sc, associate="interpolate",
                          name=name)
        want = dict(r.metrics["estimators"][name])
        got = s["estimators"][name]
        close({k: got[k] for k in want}, want, 1e-12)


def test_score_of_files_equals_the_clis_json(cli, tmp_path):
    cli("run", "scenarios/straight.toml", "--seed", 4, "--out", tmp_path)
    traj = tmp_path / "estimates" / "ins-ekf.csv"
    cli("score", traj, "--truth", tmp_path, "--scenario", "scenarios/straight.toml",
        "--json", tmp_path / "s.json")
    want = json.loads((tmp_path / "s.json").read_text())
    got = vdbench.score(traj, tmp_path, scenario="scenarios/straight.toml")
    close(got, want, 0.0)


def test_unreadable_trajectory_is_an_input_error(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t_s,x_m,y_m\n0,1,2\n0.05,x,3\n")
    vdbench.run("scenarios/straight.toml", estimators=["ins-ekf"]).to_files(tmp_path / "run")
    try:
        vdbench.score(bad, tmp_path / "run")
    except vdbench.InputError as e:
        assert "bad.csv:3: column 2 `x_m`" in str(e), str(e)
    else:
        raise AssertionError("no InputError")
