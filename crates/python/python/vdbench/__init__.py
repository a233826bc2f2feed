"""vdbench from Python: the vdbench engine (Rust) as objects and DataFrames.

    import vdbench
    r = vdbench.run("scenarios/straight.toml", seed=1)
    r.metrics["estimators"]["ins-ekf"]["pos_rmse_m"]
    r.truth, r.gnss, r.imu, r.estimates["cascade"]      # pandas DataFrames
    s = vdbench.sweep("scenarios/sweeps/gnss_rate.toml", runs=20)
    s.table                                            # table.csv as a DataFrame

Every job calls the same Rust libraries as the ``vdbench`` command line, so
numbers are the CLI's to the bit; the Rust work releases the GIL. Python
estimators run in-process with the semantics of docs/PROTOCOL.md: see
:class:`Estimator`.
"""
from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Callable, ClassVar, Iterator, Optional, Union

import pandas as pd

from . import _vdbench as _ext
from ._vdbench import (
    ConfigError,
    EstimatorError,
    InputError,
    RunError,
    SweepInterrupted,
    VdbenchError,
    __version__,
)

__all__ = [
    "Scenario",
    "Estimator",
    "RunResult",
    "run",
    "VdbenchError",
    "ConfigError",
    "EstimatorError",
    "RunError",
    "InputError",
    "SweepInterrupted",
    "ESTIMATE_COLUMNS",
    "__version__",
]

PathLike = Union[str, "os.PathLike[str]"]
SetArg = Union[Mapping[str, Any], Iterable[str], None]

#: The columns an in-process estimator reports by default (those of
#: examples/external/cv_kf.py): pose, body velocity, yaw rate, covariances.
ESTIMATE_COLUMNS: tuple[str, ...] = (
    "t_s", "x_m", "y_m", "psi_rad", "u_mps", "v_mps", "r_radps",
    "var_x_m2", "var_y_m2", "cov_xy_m2", "var_psi_rad2",
    "var_u_m2ps2", "var_v_m2ps2", "cov_uv_m2ps2", "var_r_rad2ps2",
)


def _toml_value(v: Any) -> str:
    """A Python value as the TOML text `--set KEY=VALUE` takes."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} ({type(v).__name__}) as a TOML value")


def _set_list(set: SetArg) -> list[str]:
    """`set` as `KEY=VALUE` strings: a dict of keys to Python values, or
    strings already in `--set` form."""
    if set is None:
        return []
    if isinstance(set, Mapping):
        return [f"{k}={_toml_value(v)}" for k, v in set.items()]
    if isinstance(set, str):
        return [set]
    return [str(s) for s in set]


class Scenario:
    """A checked scenario file (``vdbench check`` passes it).

    Bad input raises :class:`ConfigError`, whose message is the CLI's
    (``file:line:column: key = value: must be …``) and whose ``file``,
    ``line``, ``column`` and ``key`` attributes say where.
    """

    def __init__(self, inner: Any) -> None:
        self._inner = inner

    @classmethod
    def load(cls, path: PathLike, set: SetArg = None) -> "Scenario":
        """Reads `path`; `set` overrides keys as ``vdbench run --set`` does,
        e.g. ``{"gnss.rate_hz": 4}`` or ``["gnss.rate_hz=4"]``."""
        return cls(_ext.Scenario.load(os.fspath(path), _set_list(set)))

    @classmethod
    def from_toml(cls, text: str, set: SetArg = None, file_name: str = "<string>") -> "Scenario":
        """Validates scenario TOML text; `file_name` names it in errors."""
        return cls(_ext.Scenario.from_toml(text, _set_list(set), file_name))

    def with_set(self, set: SetArg) -> "Scenario":
        """This scenario with more overrides."""
        return Scenario(self._inner.with_set(_set_list(set)))

    @property
    def name(self) -> str:
        return self._inner.name

    @property
    def description(self) -> str:
        return self._inner.description

    @property
    def file(self) -> str:
        return self._inner.file

    @property
    def estimators(self) -> list[str]:
        """The estimators the file runs (``estimators.run``)."""
        return self._inner.estimators

    @property
    def duration_s(self) -> float:
        return self._inner.duration_s

    def __repr__(self) -> str:
        return repr(self._inner)


def _scenario(s: Union[Scenario, PathLike]) -> Any:
    return (s if isinstance(s, Scenario) else Scenario.load(s))._inner


class Estimator:
    """Base class of an in-process Python estimator (docs/PROTOCOL.md's
    semantics without the process).

    vdbench calls the class (or any callable) once per run with the
    protocol's header as a dict (``protocol``, ``scenario``, ``seed``,
    ``gnss_sigma_m``, ``gnss_rate_hz``, ``heading_sigma_rad``,
    ``gyro_sigma_radps``, ``accel_sigma_mps2``, ``imu_rate_hz``, …), then,
    in time order, ``on_gnss`` for every fix and ``on_imu`` for every IMU
    sample (every fix with t ≤ an IMU sample's time comes first). ``on_imu``
    returns the estimate row for that sample: numbers in ``columns`` order
    (any subset of the estimate CSV's columns with ``t_s`` first and
    ``x_m, y_m``), or ``None`` before initialisation. ``finish`` ends the run.

    An exception, a non-finite state value or a row of the wrong length
    fails the run with the estimator's name, the seed and the traceback
    (:class:`EstimatorError`; with ``keep_going=True`` the run goes on and
    the failure is recorded), as a failed process would.

    ``name`` names the output (default: the class name); ``key`` (optional)
    goes into a sweep's resume key with the class's qualified name: change
    it when you change the filter and resume a sweep.
    """

    name: ClassVar[Optional[str]] = None
    key: ClassVar[Optional[str]] = None
    columns: Sequence[str] = ESTIMATE_COLUMNS

    def __init__(self, header: dict[str, Any]) -> None:
        self.header = header

    def on_gnss(self, t_s: float, x_m: float, y_m: float) -> None:
        """A GNSS fix (map frame ENU, m)."""

    def on_imu(self, t_s: float, psi_rad: float, r_radps: float,
               ax_mps2: float, ay_mps2: float) -> Optional[Sequence[float]]:
        """An IMU sample; returns its estimate row or None."""
        return None

    def finish(self) -> None:
        """End of the streams."""


EstimatorArg = Union[str, type, Callable[[dict], Any], tuple]


def _estimator_items(estimators: Optional[Iterable[EstimatorArg]]) -> Optional[list]:
    """Names stay names; a class or factory becomes (name, factory, key)."""
    if estimators is None:
        return None
    if isinstance(estimators, str):
        estimators = [e.strip() for e in estimators.split(",")]
    items: list = []
    for e in estimators:
        if isinstance(e, str):
            items.append(e)
        elif isinstance(e, tuple):
            name, factory = e[0], e[1]
            items.append((str(name), factory, getattr(factory, "key", None)))
        elif callable(e):
            name = getattr(e, "name", None) or getattr(e, "__name__", None)
            if not name:
                raise TypeError(f"{e!r}: give the estimator a name (a `name` attribute, "
                                "or pass (name, factory))")
            items.append((str(name), e, getattr(e, "key", None)))
        else:
            raise TypeError(f"estimators: {e!r} is neither a name nor a class/callable")
    return items


def _frame(columns: Mapping[str, Any]) -> pd.DataFrame:
    return pd.DataFrame(dict(columns), copy=False)


class _Estimates(Mapping):
    """estimates[name] → DataFrame, built on first access."""

    def __init__(self, data: Any) -> None:
        self._data = data
        self._cache: dict[str, pd.DataFrame] = {}

    def __getitem__(self, name: str) -> pd.DataFrame:
        if name not in self._cache:
            self._cache[name] = _frame(self._data.estimates(name))
        return self._cache[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data.estimator_names)

    def __len__(self) -> int:
        return len(self._data.estimator_names)


class RunResult:
    """One run: its streams and estimates as DataFrames (the CSV files'
    columns), ``metrics`` (metrics.json as a dict, with the floor in
    ``metrics["crb"]``) and :meth:`to_files`."""

    def __init__(self, data: Any) -> None:
        self._data = data
        self.metrics: dict[str, Any] = json.loads(data.metrics_json)
        self.estimates: Mapping[str, pd.DataFrame] = _Estimates(data)
        self._streams: dict[str, pd.DataFrame] = {}

    def _stream(self, which: str) -> pd.DataFrame:
        if which not in self._streams:
            self._streams[which] = _frame(self._data.stream(which))
        return self._streams[which]

    @property
    def truth(self) -> pd.DataFrame:
        return self._stream("truth")

    @property
    def gnss(self) -> pd.DataFrame:
        return self._stream("gnss")

    @property
    def imu(self) -> pd.DataFrame:
        return self._stream("imu")

    @property
    def scenario(self) -> str:
        return self._data.scenario

    @property
    def seed(self) -> int:
        return self._data.seed

    @property
    def floor(self) -> dict[str, Any]:
        """The true floor (causal CRB) and every estimator's efficiency."""
        return self.metrics["crb"]

    @property
    def metrics_table(self) -> pd.DataFrame:
        """One row per estimator, one column per metric."""
        return pd.DataFrame(self.metrics["estimators"]).T

    @property
    def failures(self) -> list[tuple[str, str]]:
        """(estimator, message) of estimators that failed (keep_going=True)."""
        return self._data.failures

    @property
    def diverged(self) -> list[str]:
        return self._data.diverged

    def to_files(self, dir: PathLike) -> list[str]:
        """Writes what ``vdbench run --out DIR`` writes (but meta.json)."""
        return [os.fspath(p) for p in self._data.to_files(os.fspath(dir))]

    def __repr__(self) -> str:
        return (f"RunResult(scenario={self.scenario!r}, seed={self.seed}, "
                f"estimators={list(self.estimates)})")


def run(scenario: Union[Scenario, PathLike], seed: int = 1,
        estimators: Optional[Iterable[EstimatorArg]] = None,
        keep_going: bool = False) -> RunResult:
    """Simulates `scenario` with `seed` and runs the estimators on the same
    streams (``vdbench run``). `estimators` replaces the file's list: names
    (``"cascade"``, ``"ins-ekf"``, a name from ``[estimators.external]``)
    and Python estimator classes (:class:`Estimator`), in output order."""
    return RunResult(_ext.run(_scenario(scenario), seed, _estimator_items(estimators), keep_going))


def _progress_printer(name: str) -> Callable[[dict], None]:
    """A one-line progress display on stderr (a notebook shows it too)."""
    import sys

    def show(p: dict) -> None:
        end = "\n" if p["runs_done"] >= p["runs_total"] else ""
        sys.stderr.write(f"\rsweep {name}: {p['runs_done']}/{p['runs_total']} runs, "
                         f"{p['cells_done']}/{p['cells_total']} cells, "
                         f"{p['elapsed_s']:.1f} s{end}")
        sys.stderr.flush()

    return show


class SweepResult:
    """A sweep: ``runs`` (every run's metrics, long), ``table`` (table.csv:
    mean, std, median, 95 % CI, n, n_nan, n_failed per cell × estimator ×
    metric), ``paired`` (paired.csv: estimator − reference per seed) and
    :meth:`to_files`, which writes those two files byte for byte as
    ``vdbench sweep`` does."""

    def __init__(self, data: Any) -> None:
        self._data = data
        self._runs: Optional[pd.DataFrame] = None

    @property
    def name(self) -> str:
        return self._data.name

    @property
    def params(self) -> list[str]:
        """The axis paths (parameter columns)."""
        return self._data.param_names

    @property
    def runs(self) -> pd.DataFrame:
        """One row per cell × seed × estimator × metric, with ``value`` and
        ``failed`` (keep_going=True)."""
        if self._runs is None:
            self._runs = pd.DataFrame(self._data.runs_long())
        return self._runs

    @property
    def table_csv(self) -> str:
        return self._data.table_csv

    @property
    def paired_csv(self) -> Optional[str]:
        return self._data.paired_csv

    @property
    def table(self) -> pd.DataFrame:
        import io
        return pd.read_csv(io.StringIO(self.table_csv), keep_default_na=False,
                           na_values=["NaN"], dtype={p: str for p in self.params})

    @property
    def paired(self) -> Optional[pd.DataFrame]:
        import io
        text = self.paired_csv
        if text is None:
            return None
        return pd.read_csv(io.StringIO(text), keep_default_na=False, na_values=["NaN"],
                           dtype={p: str for p in self.params})

    @property
    def markdown(self) -> str:
        return self._data.markdown

    @property
    def cells_done(self) -> int:
        return self._data.cells_done

    @property
    def cells_total(self) -> int:
        return self._data.cells_total

    @property
    def cells_loaded(self) -> int:
        """Cells loaded from the store (resume=True)."""
        return self._data.cells_loaded

    @property
    def wall_s(self) -> float:
        return self._data.wall_s

    def to_files(self, dir: PathLike) -> list[str]:
        """Writes table.csv and paired.csv (as ``vdbench sweep`` writes them)."""
        return [os.fspath(p) for p in self._data.to_files(os.fspath(dir))]

    def __repr__(self) -> str:
        return (f"SweepResult({self.name!r}, cells {self.cells_done}/{self.cells_total}, "
                f"{self._data.runs_per_cell} runs per cell)")


def sweep(path: PathLike, runs: Optional[int] = None, jobs: Optional[int] = None,
          progress: Union[bool, Callable[[dict], None]] = True,
          store: Optional[PathLike] = None, resume: bool = False,
          keep_going: bool = False, estimators: Iterable[EstimatorArg] = (),
          stop_after_cells: Optional[int] = None) -> SweepResult:
    """Runs a sweep file (``vdbench sweep``): every cell × `runs` seeds on
    `jobs` threads (default: every CPU), the same tables for any `jobs`.

    `store` is the resume store (``--store``): finished cells are kept there
    and ``resume=True`` reuses them (without it the store's cells are cleared
    first). Ctrl-C (KeyboardInterrupt) stops new runs; runs in flight finish
    and :class:`SweepInterrupted` (a KeyboardInterrupt) is raised with the
    finished cells in its ``partial`` (a :class:`SweepResult`).
    `estimators` adds Python estimators to every cell (names come from the
    sweep file). `progress`: True prints a line to stderr, a callable gets a
    dict (cells_done, cells_total, runs_done, runs_total, elapsed_s), False
    is silent."""
    items = _estimator_items(list(estimators)) or []
    if any(isinstance(i, str) for i in items):
        raise TypeError("sweep(estimators=…) adds Python estimators; built-in and external "
                        "estimators are chosen by the sweep file's `estimators`")
    path = os.fspath(path)
    cb: Optional[Callable[[dict], None]]
    if progress is True:
        cb = _progress_printer(os.path.splitext(os.path.basename(path))[0])
    else:
        cb = progress or None
    try:
        data = _ext.sweep(path, runs, jobs, None if store is None else os.fspath(store),
                          resume, keep_going, items, cb, stop_after_cells)
    except SweepInterrupted as e:
        partial = getattr(e, "partial", None)
        if partial is not None and not isinstance(partial, SweepResult):
            e.partial = SweepResult(partial)
        raise
    return SweepResult(data)


__all__ += ["SweepResult", "sweep"]


def _columns_of(frame: Any) -> dict:
    """A DataFrame (or mapping of columns) as float64 arrays."""
    import numpy as np
    return {str(k): np.ascontiguousarray(np.asarray(frame[k], dtype=np.float64))
            for k in frame.keys()}


def score(trajectory: Union[PathLike, pd.DataFrame, Mapping[str, Any]],
          truth: Union[PathLike, RunResult], gnss: Optional[PathLike] = None,
          associate: str = "nearest", t_max_diff: float = 0.01, align: bool = False,
          scenario: Union[Scenario, PathLike, None] = None, warmup_s: Optional[float] = None,
          steady_state_window: Optional[tuple[float, float]] = None,
          name: Optional[str] = None) -> dict[str, Any]:
    """Scores a trajectory against a truth (``vdbench score``) and returns
    what ``vdbench score --json`` writes: metrics.json's shape for the one
    estimator (``["estimators"][name]``) plus the association, alignment
    and counts.

    `trajectory`: a TUM file, an estimate CSV, or a DataFrame with estimate
    columns (``t_s, x_m, y_m`` and any of the others). `truth`: a run or
    replay output directory, a truth file, or a :class:`RunResult`.
    `scenario` supplies the metrics' warm-up and steady-state window."""
    traj = (_columns_of(trajectory) if hasattr(trajectory, "keys")
            else os.fspath(trajectory))
    tru = truth._data if isinstance(truth, RunResult) else os.fspath(truth)
    if name is None:
        name = (os.path.splitext(os.path.basename(traj))[0] if isinstance(traj, str)
                else "trajectory")
    text = _ext.score(traj, tru, None if gnss is None else os.fspath(gnss), associate,
                      t_max_diff, align, None if scenario is None else _scenario(scenario),
                      warmup_s, steady_state_window, name)
    return json.loads(text)


__all__ += ["score"]


def replay(log: PathLike, seed: int = 1, seeds: Optional[int] = None,
           estimators: Optional[Iterable[EstimatorArg]] = None,
           config: Optional[PathLike] = None, **options: Any) -> RunResult:
    """Replays a recorded log against its reference (``vdbench replay``):
    the front end, the estimators (names, with parameters from the scenario
    file `config`, and Python estimator classes), scored like a run.
    Returns the first seed as a :class:`RunResult` (``truth`` is the
    reference at the IMU times; ``metrics`` is metrics.json, coverage and
    its gaps included, as the CLI writes it). `seeds=N` runs seeds 1…N (the
    GNSS degradation is seeded). `options` are the CLI's flags with ``_`` for ``-``:
    ``max_duration``, ``gnss_sigma``, ``gnss_rate``, ``heading_sigma_deg``,
    ``accel_sigma``, ``gyro_sigma_dps``, ``warmup``, ``jobs``, ``oracle``,
    ``outage=[(a, b)]``, ``gauss_markov=(sigma, tau)`` and the front end's
    ``static_max_speed``, ``static_window``, ``static_search``,
    ``static_max_accel_std``, ``static_max_gyro_std``, ``moving_init_window``;
    for a bag (ROS 2 .mcap, .db3 or bag directory; ROS 1 .bag)
    ``imu_topic``, ``gnss_topic``, ``reference_topic``, and
    ``reference_origin=(lat_deg, lon_deg, h_m[, yaw_deg])`` for a local-frame
    reference. The CLI's calibration.toml / imu.yaml beside the log and
    ``--gnss-file`` are not applied here."""
    data = _ext.replay(os.fspath(log), seed, seeds, _estimator_items(estimators),
                       None if config is None else os.fspath(config), **options)
    return RunResult(data)


__all__ += ["replay"]
