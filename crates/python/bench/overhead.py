"""Per-IMU-sample cost of a no-op estimator, in-process (Python) and through
the process protocol; `run` from Python against the CLI binary; a sweep of
built-in estimators from Python against `vdbench sweep`, both on 2 jobs.

    python crates/python/bench/overhead.py [VDBENCH_BIN]

Prints the fastest of 15 repetitions (3 for the sweeps); run from the repository root with the
package installed. The numbers depend on the wheel's profile (a release
`pip install ./crates/python` for published numbers) and on the machine's
load."""
import os
import subprocess
import sys
import tempfile
import time

import vdbench

SCENARIO = "scenarios/straight.toml"
SET = {"sim.duration_s": 600.0}  # 12,000 IMU samples
SWEEP = "scenarios/sweeps/gnss_rate.toml"
SWEEP_RUNS = 20


class NoOp(vdbench.Estimator):
    name = "noop"

    def on_imu(self, t_s, psi_rad, r_radps, ax_mps2, ay_mps2):
        return None


NOOP_PROCESS = '''
import sys
for line in sys.stdin:
    if line.startswith("end_header"):
        break
sys.stdout.write("t_s,x_m,y_m\\n")
for line in sys.stdin:
    if line[0] == "i":
        sys.stdout.write(line.split(",", 2)[1] + "\\n")
'''


def median_s(f, n=15):
    """The fastest of `n` repetitions: a run's own cost, without the
    preemption a shared 2-core machine adds to some of them (a no-op
    estimator's few milliseconds per run drown in the medians' noise)."""
    times = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def main():
    sc = vdbench.Scenario.load(SCENARIO, set=SET)
    n_imu = int(sc.duration_s * 20) + 1
    base = median_s(lambda: vdbench.run(sc, estimators=["ins-ekf"]))
    inproc = median_s(lambda: vdbench.run(sc, estimators=["ins-ekf", NoOp]))
    with tempfile.TemporaryDirectory() as d:
        script = os.path.join(d, "noop.py")
        with open(script, "w") as f:
            f.write(NOOP_PROCESS)
        text = open(SCENARIO).read() + (
            f'\n[estimators.external.noop-proc]\ncommand = ["{sys.executable}", "{script}"]\n')
        sc_p = vdbench.Scenario.from_toml(text, set=SET, file_name="bench.toml")
        proc = median_s(lambda: vdbench.run(sc_p, estimators=["ins-ekf", "noop-proc"]))
    print(f"IMU samples per run: {n_imu}")
    print(f"run, ins-ekf only: {base * 1e3:.1f} ms")
    print(f"no-op in-process Python estimator: {(inproc - base) / n_imu * 1e6:.2f} us per IMU sample")
    print(f"no-op process-protocol estimator:  {(proc - base) / n_imu * 1e6:.2f} us per IMU sample")
    if len(sys.argv) > 1:
        def cli():
            with tempfile.TemporaryDirectory() as out:
                subprocess.run([sys.argv[1], "run", SCENARIO, "--estimators", "ins-ekf",
                                "--set", "sim.duration_s=600", "--out", out],
                               check=True, capture_output=True)
        py_files = median_s(lambda: vdbench.run(sc, estimators=["ins-ekf"]).to_files(
            tempfile.mkdtemp()))
        print(f"run + files from Python: {py_files * 1e3:.1f} ms; "
              f"the CLI binary: {median_s(cli) * 1e3:.1f} ms")

        def cli_sweep():
            with tempfile.TemporaryDirectory() as out:
                subprocess.run([sys.argv[1], "sweep", SWEEP, "--runs", str(SWEEP_RUNS),
                                "--jobs", "2", "--out", out],
                               check=True, capture_output=True)
        py_sweep = median_s(lambda: vdbench.sweep(SWEEP, runs=SWEEP_RUNS, jobs=2,
                                                  progress=False), n=3)
        print(f"sweep {SWEEP} --runs {SWEEP_RUNS} --jobs 2: from Python {py_sweep:.3f} s; "
              f"the CLI binary {median_s(cli_sweep, n=3):.3f} s")


if __name__ == "__main__":
    main()
