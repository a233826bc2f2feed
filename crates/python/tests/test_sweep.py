"""sweep(): the tables of `vdbench sweep`, resume, Ctrl-C."""
import _thread
import math

import pandas as pd
import pytest

import vdbench

SWEEP = "scenarios/sweeps/gnss_rate.toml"


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """gnss_rate with 3 runs per cell, from Python (2 jobs)."""
    return vdbench.sweep(SWEEP, runs=3, jobs=2, progress=False)


def test_tables_are_the_clis_byte_for_byte(cli, tmp_path, small):
    cli("sweep", SWEEP, "--runs", 3, "--jobs", 2, "--no-plots", "--out", tmp_path / "cli")
    files = small.to_files(tmp_path / "py")
    assert [f.rsplit("/", 1)[1] for f in files] == ["table.csv", "paired.csv"]
    for name in ["table.csv", "paired.csv"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()


def test_jobs_do_not_change_the_table(small):
    one = vdbench.sweep(SWEEP, runs=3, jobs=1, progress=False)
    assert one.table_csv == small.table_csv and one.paired_csv == small.paired_csv


def test_long_runs_and_summary_agree(small):
    runs, table = small.runs, small.table
    assert list(runs.columns) == ["cell", "gnss.rate_hz", "seed", "estimator", "metric",
                                  "value", "failed"]
    assert len(runs) == 4 * 3 * 4 * len(set(table["metric"]))
    assert sorted(runs["seed"].unique()) == [1, 2, 3]
    row = table[(table["gnss.rate_hz"] == "4") & (table["estimator"] == "ins-ekf")
                & (table["metric"] == "pos_rmse_m")].iloc[0]
    v = runs[(runs["gnss.rate_hz"] == "4") & (runs["estimator"] == "ins-ekf")
             & (runs["metric"] == "pos_rmse_m")]["value"]
    assert row["n"] == 3 and math.isclose(row["mean"], v.mean(), rel_tol=1e-12)
    paired = small.paired
    assert set(paired["reference"]) == {"ins-ekf", "naive-ca"}


def test_bad_sweep_file_is_a_config_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nbase = "nowhere.toml"\nestimators = ["cascade"]\nruns = 2\n'
                   '[[axis]]\npath = "gnss.rate_hz"\nvalues = [1]\n')
    with pytest.raises(vdbench.ConfigError) as e:
        vdbench.sweep(bad, progress=False)
    assert e.value.line == 2 and e.value.key == "base"


def test_ctrl_c_stops_cleanly_and_resume_finishes(tmp_path, small):
    store = tmp_path / "store"
    sent = []

    def progress(p):
        # Ctrl-C as a terminal sends it: a KeyboardInterrupt on the main
        # thread, once the first cell is complete.
        if p["cells_done"] >= 1 and not sent:
            sent.append(p)
            _thread.interrupt_main()

    with pytest.raises(KeyboardInterrupt) as e:
        vdbench.sweep(SWEEP, runs=3, jobs=1, store=store, progress=progress)
    assert isinstance(e.value, vdbench.SweepInterrupted)
    partial = e.value.partial
    assert 1 <= partial.cells_done < 4 and partial.cells_total == 4
    assert len(list((store / "cells").glob("*.json"))) == partial.cells_done
    # The finished cells' rows are the uninterrupted sweep's.
    full = small.table.set_index(["gnss.rate_hz", "estimator", "metric"])
    part = partial.table.set_index(["gnss.rate_hz", "estimator", "metric"])
    pd.testing.assert_frame_equal(part, full.loc[part.index])
    done = vdbench.sweep(SWEEP, runs=3, jobs=2, store=store, resume=True, progress=False)
    assert done.cells_loaded == partial.cells_done
    assert done.table_csv == small.table_csv


def test_stop_after_cells_keeps_the_store(tmp_path):
    with pytest.raises(vdbench.SweepInterrupted) as e:
        vdbench.sweep(SWEEP, runs=2, jobs=1, store=tmp_path, progress=False, stop_after_cells=2)
    assert "resume with resume=True" in str(e.value)
    assert e.value.partial.cells_done >= 2
