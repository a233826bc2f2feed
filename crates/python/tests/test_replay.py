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


BAGS = REPO / "tests/fixtures/rosbag"


def test_replay_of_a_bag_with_its_topics_equals_the_clis(cli, tmp_path):
    """A ROS 1 bag, its topics named as the CLI's flags name them."""
    bag = BAGS / "drive_0708_slice.bag"
    cli("replay", bag, "--gnss-topic", "/gnss/fix", "--reference-topic", "/rtk/fix",
        "--estimators", "ins-ekf,cascade", "--out", tmp_path)
    want = json.loads((tmp_path / "metrics.json").read_text())
    r = vdbench.replay(bag, estimators=["ins-ekf", "cascade"], gnss_topic="/gnss/fix",
                       reference_topic="/rtk/fix")
    close(r.metrics, want, 1e-12)


def test_replay_of_an_odometry_bag_with_its_origin_equals_the_clis(cli, tmp_path):
    bag = BAGS / "drive_0708_slice_odom.bag"
    cli("replay", bag, "--reference-topic", "/odom", "--reference-origin",
        "40.0966,-105.1474,1600", "--estimators", "ins-ekf", "--out", tmp_path)
    want = json.loads((tmp_path / "metrics.json").read_text())
    r = vdbench.replay(bag, estimators=["ins-ekf"], reference_topic="/odom",
                       reference_origin=(40.0966, -105.1474, 1600.0))
    close(r.metrics, want, 1e-12)


def test_topics_on_a_directory_log_are_refused():
    with pytest.raises(vdbench.InputError, match="applies to a bag"):
        vdbench.replay(BAGS / "drive_0708_slice_csv", gnss_topic="/gnss/fix")
