"""In-process Python estimators: the protocol's semantics and failures."""
import importlib.util
import math

import pytest

import vdbench
from conftest import REPO, close

_spec = importlib.util.spec_from_file_location("cv_kf", REPO / "examples/external/cv_kf.py")
cv_kf = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cv_kf)


class CvKfInProcess(vdbench.Estimator):
    """examples/external/cv_kf.py's filter, fed in-process."""
    name = "cv-kf-py"

    def __init__(self, header):
        self.kf = cv_kf.CvKf(cv_kf.Q_ACCEL, header["gnss_sigma_m"])
        self.hv = header["heading_sigma_rad"] ** 2
        self.gv = header["gyro_sigma_radps"] ** 2

    def on_gnss(self, t_s, x_m, y_m):
        self.kf.gnss(t_s, x_m, y_m)

    def on_imu(self, t_s, psi_rad, r_radps, ax_mps2, ay_mps2):
        if self.kf.s is None:
            return None
        # The process's row, as numbers (repr → float is exact).
        return [float(v) for v in self.kf.row(t_s, psi_rad, r_radps, self.hv, self.gv).split(",")]


def test_in_process_cv_kf_equals_the_process_protocol():
    for seed in (1, 4):
        r = vdbench.run("examples/external/cv_kf.toml", seed=seed,
                        estimators=["cv-kf", CvKfInProcess])
        m = r.metrics["estimators"]
        close(m["cv-kf-py"], m["cv-kf"], 1e-12)
        assert m["cv-kf"]["pos_rmse_m"] > 0.1
        # The estimate rows are the same too.
        a, b = r.estimates["cv-kf"], r.estimates["cv-kf-py"]
        assert (a.fillna(-1).to_numpy() == b.fillna(-1).to_numpy()).all()


def test_header_is_the_protocols():
    seen = {}

    class Spy(vdbench.Estimator):
        name = "spy"
        columns = "t_s,x_m,y_m"

        def __init__(self, header):
            seen.update(header)

    vdbench.run("scenarios/straight.toml", seed=7, estimators=[Spy])
    assert seen["protocol"] == 1 and seen["seed"] == 7 and seen["scenario"] == "straight"
    assert seen["gnss_sigma_m"] == 2.5 and seen["imu_rate_hz"] == 20.0
    assert seen["imu_columns"] == "t_s,psi_rad,r_radps,ax_mps2,ay_mps2"


def still(t_s):
    """A row of the default columns: at rest at the origin."""
    return (t_s, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 0.0, 1.0)


class Boom(vdbench.Estimator):
    name = "boom"

    def on_imu(self, t_s, psi_rad, r_radps, ax_mps2, ay_mps2):
        if t_s >= 1.0:
            raise ValueError("boom at one second")
        return still(t_s)


def test_an_exception_fails_the_run_with_name_seed_and_traceback():
    with pytest.raises(vdbench.EstimatorError) as e:
        vdbench.run("scenarios/straight.toml", seed=3, estimators=["ins-ekf", Boom])
    assert (e.value.estimator, e.value.seed) == ("boom", 3)
    msg = str(e.value)
    assert msg.startswith("estimator boom: seed 3: on_imu raised ValueError: boom at one second at IMU sample 20 (t = 1 s); traceback:")
    assert "Traceback" in msg and "in on_imu" in msg and "boom at one second" in msg.splitlines()[-1]


def test_keep_going_records_the_failure_and_scores_the_others():
    r = vdbench.run("scenarios/straight.toml", seed=3, estimators=["ins-ekf", Boom],
                    keep_going=True)
    assert [f[0] for f in r.failures] == ["boom"]
    assert r.metrics["estimators"]["boom"]["pos_rmse_m"] is None
    alone = vdbench.run("scenarios/straight.toml", seed=3, estimators=["ins-ekf"])
    close(r.metrics["estimators"]["ins-ekf"], alone.metrics["estimators"]["ins-ekf"], 0.0)


@pytest.mark.parametrize("row,words", [
    (lambda t: (t, math.nan) + still(t)[2:], "column 2 `x_m`: NaN is not finite"),
    (lambda t: (t, 0.0), "2 fields, expected 15"),
    (lambda t: (t + 0.5,) + still(t)[1:], "rows are at their IMU sample's time"),
    (lambda t: "no", "not None or a sequence of numbers"),
])
def test_bad_rows_fail_the_run(row, words):
    class Bad(vdbench.Estimator):
        name = "bad"

        def on_imu(self, t_s, *rest):
            return row(t_s)

    with pytest.raises(vdbench.EstimatorError, match="estimator bad: seed 1: ") as e:
        vdbench.run("scenarios/straight.toml", estimators=[Bad])
    assert words in str(e.value)


def test_bad_columns_fail_the_run():
    class Cols(vdbench.Estimator):
        name = "cols"
        columns = ("t_s", "x_m", "speed")

    with pytest.raises(vdbench.EstimatorError, match="unknown column `speed`"):
        vdbench.run("scenarios/straight.toml", estimators=[Cols])


def test_sweep_with_python_estimators_and_keep_going():
    s = vdbench.sweep("examples/external/cv_kf_sweep.toml", runs=2, jobs=2, progress=False,
                      estimators=[CvKfInProcess, Boom], keep_going=True)
    t = s.table.set_index(["gnss.rate_hz", "estimator", "metric"])
    for rate in ("1", "2"):
        close(t.loc[(rate, "cv-kf-py", "pos_rmse_m"), "mean"],
              t.loc[(rate, "cv-kf", "pos_rmse_m"), "mean"], 1e-12)
        assert t.loc[(rate, "boom", "pos_rmse_m"), "n_failed"] == 2
    with pytest.raises(vdbench.EstimatorError, match="sweep cv_kf_gnss_rate: cell 0, seed 1: "
                                                     "estimator boom"):
        vdbench.sweep("examples/external/cv_kf_sweep.toml", runs=2, jobs=1, progress=False,
                      estimators=[Boom])
