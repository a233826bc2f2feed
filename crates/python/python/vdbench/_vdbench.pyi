"""Type stubs of the extension module (the Rust side; `vdbench` wraps it)."""
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

class VdbenchError(Exception): ...

class ConfigError(VdbenchError):
    file: Optional[str]
    line: Optional[int]
    column: Optional[int]
    key: Optional[str]

class EstimatorError(VdbenchError):
    estimator: str
    seed: Optional[int]

class RunError(VdbenchError): ...
class InputError(VdbenchError): ...

class SweepInterrupted(KeyboardInterrupt):
    partial: Any

class Scenario:
    @staticmethod
    def load(path: str, set: list[str] = ...) -> Scenario: ...
    @staticmethod
    def from_toml(text: str, set: list[str] = ..., file_name: str = ...) -> Scenario: ...
    def with_set(self, set: list[str]) -> Scenario: ...
    name: str
    description: str
    file: str
    set: list[str]
    duration_s: float
    estimators: list[str]
    text: str

Columns = dict[str, npt.NDArray[np.float64]]
EstimatorItem = Union[str, tuple[str, Callable[[dict[str, Any]], Any], Optional[str]]]

class RunData:
    scenario: str
    seed: int
    estimator_names: list[str]
    metrics_json: str
    failures: list[tuple[str, str]]
    diverged: list[str]
    counts: tuple[int, int, int]
    def stream(self, which: str) -> Columns: ...
    def estimates(self, name: str) -> Columns: ...
    def to_files(self, dir: str) -> list[str]: ...

class SweepData:
    name: str
    param_names: list[str]
    cells_done: int
    cells_total: int
    cells_loaded: int
    runs_per_cell: int
    wall_s: float
    table_csv: str
    paired_csv: Optional[str]
    markdown: str
    def to_files(self, dir: str) -> list[str]: ...
    def runs_long(self) -> dict[str, Any]: ...

def run(scenario: Scenario, seed: int = 1, estimators: Optional[Sequence[EstimatorItem]] = None,
        keep_going: bool = False) -> RunData: ...
def sweep(path: str, runs: Optional[int] = None, jobs: Optional[int] = None,
          store: Optional[str] = None, resume: bool = False, keep_going: bool = False,
          estimators: Sequence[EstimatorItem] = ...,
          progress: Optional[Callable[[dict[str, Any]], None]] = None,
          stop_after_cells: Optional[int] = None) -> SweepData: ...
def score(trajectory: Union[str, Columns], truth: Union[str, RunData], gnss: Optional[str] = None,
          associate: str = "nearest", t_max_diff: float = 0.01, align: bool = False,
          scenario: Optional[Scenario] = None, warmup_s: Optional[float] = None,
          steady_state_window: Optional[tuple[float, float]] = None,
          name: Optional[str] = None) -> str: ...
def replay(log: str, seed: int = 1, seeds: Optional[int] = None,
           estimators: Optional[Sequence[EstimatorItem]] = None, config: Optional[str] = None,
           **options: Any) -> RunData: ...
