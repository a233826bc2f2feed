"""replay(): `vdbench replay` of the real drive (../shared/data), from Python."""
import json

import pytest

import vdbench
from conftest import REPO, close

DRIVE = REPO.parent / "shared" / "data" / "rtklibexplorer_drive_0708"


@pytest.mark.skipif(not DRIVE.is_dir(), reason=f"{DRIVE} not present (the shared data)")
def test_replay_metrics_equal_the_clis(cli, tmp_path):
    cli("replay", DRIVE, "--estimators", "ins-ekf,cascade", "--max-duration", 120,
        "--gnss-sigma", 1.5, "--out", tmp_path)
    want = json.loads((tmp_path / "metrics.json").read_text())
    r = vdbench.replay(DRIVE, estimators=["ins-ekf", "cascade"], max_duration=120, gnss_sigma=1.5)
    close(r.metrics, want, 1e-12)
    assert len(r.truth) == len(r.imu) > 1000


@pytest.mark.skipif(not DRIVE.is_dir(), reason=f"{DRIVE} not present (the shared data)")
def test_replay_refuses_unknown_options():
    with pytest.raises(TypeError, match='unknown option "max_duraton"'):
        vdbench.replay(DRIVE, max_duraton=10)
