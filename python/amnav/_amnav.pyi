"""Type stubs of the native module amnav._amnav (built from python/src/ by maturin)."""

from typing import Any, Callable, Dict, List, Optional, Tuple, Union, final

import numpy as np

__all__ = [
    "__version__", "OBSERVATION_FIELDS", "SIGNALS", "MAX_ENVS", "DEFAULT_IMAGE_SIZE", "RUN_FIELDS",
    "SWEEP_FIELDS", "World", "Family", "NativeRun", "NativeCurriculum", "NativeSession", "run_batch",
    "run_curriculum", "sweep", "sweep_cells", "merge_shards", "check", "adapters", "render", "parameters",
    "FolderError",
]

__version__: str

class FolderError(Exception):
    """An output folder was refused: it holds something amnav did not make, or another run."""

@final
class World:
    @staticmethod
    def load(path: str | Any) -> World: ...
    @staticmethod
    def from_toml(text: str, name: str = "world") -> World: ...
    @staticmethod
    def shipped(name: str) -> World: ...
    @staticmethod
    def shipped_names() -> List[str]: ...
    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def index(self) -> int: ...
    @property
    def obstacles(self) -> int: ...
    @property
    def size(self) -> Tuple[float, float]: ...
    @property
    def start(self) -> Tuple[float, float, float]: ...
    @property
    def robots(self) -> int: ...
    @property
    def target(self) -> Tuple[float, float]: ...
    @property
    def text(self) -> str: ...
    def shortest_path(self, radius: float = 0.15) -> Optional[float]: ...
    def summary(self) -> str: ...
    @staticmethod
    def _restore(text: str, source: str, name: str, index: int, family: Optional[str]) -> World: ...
    def __reduce__(self) -> Tuple[Any, Tuple[str, str, str, int, Optional[str]]]: ...

@final
class Family:
    @staticmethod
    def load(path: str | Any) -> Family: ...
    @staticmethod
    def from_toml(text: str) -> Family: ...
    @property
    def name(self) -> str: ...
    def with_robots(self, robots: int) -> Family: ...
    @property
    def robots(self) -> int: ...
    def world(self, index: int) -> World: ...
    def worlds(self, start: int, stop: int) -> List[World]: ...

OBSERVATION_FIELDS: List[str]
SIGNALS: List[str]
MAX_ENVS: int
DEFAULT_IMAGE_SIZE: int
#: ``run``'s and ``sweep``'s options, as the command line declares them: (name, kind, default,
#: help), kind one of flag, value, many, positional.
RUN_FIELDS: List[Tuple[str, str, Optional[str], str]]
SWEEP_FIELDS: List[Tuple[str, str, Optional[str], str]]

@final
class NativeSession:
    """N environments stepped by an agent (``amnav.gym`` drives it)."""
    def __new__(
        cls,
        worlds: List[World],
        preset: str,
        sets: List[str],
        seeds: List[int],
        retreat: bool,
        backend: str,
        gpu_api: str,
        weights: Tuple[float, float, float, float, float],
        threads: Optional[int],
        robots: Tuple[Optional[int], str, bool] = ...,
    ) -> NativeSession: ...
    def bind(self, out: Dict[str, np.ndarray]) -> None: ...
    def reset(self, mask: Optional[np.ndarray], seeds: Optional[List[int]]) -> None: ...
    def step(self, actions: np.ndarray, reset: Optional[np.ndarray]) -> None: ...
    def step_wheels(self, grid: np.ndarray, denominator: int, reset: Optional[np.ndarray]) -> None: ...
    def close(self) -> None: ...
    def pose(self, env: int) -> Tuple[float, float, float]: ...
    def frame(self, env: int, readings: List[float], path: List[Tuple[float, float]], caption: str, size: int) -> np.ndarray: ...
    def episode_worlds(self, out: np.ndarray) -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def robots(self) -> int: ...
    @property
    def shortest_paths(self) -> List[float]: ...
    @property
    def backend(self) -> str: ...
    @property
    def decisions(self) -> int: ...
    @property
    def bounds(self) -> Tuple[float, float, float, float]: ...

@final
class NativeRun:
    def records(self) -> Dict[str, np.ndarray]: ...
    def traces(self) -> Dict[int, Dict[str, np.ndarray]]: ...
    def summary_json(self) -> str: ...
    def save(self, out: str, force: bool = False) -> int: ...
    @property
    def decisions(self) -> int: ...
    @property
    def seconds(self) -> float: ...
    @property
    def backend(self) -> str: ...

@final
class NativeCurriculum:
    def save(self, out: str, force: bool) -> None: ...
    @property
    def table(self) -> str: ...
    @property
    def decisions(self) -> int: ...
    @property
    def seconds(self) -> float: ...

def run_curriculum(
    family: Family,
    train: str,
    eval: str,
    preset: str,
    seeds: Union[int, List[int]],
    trials: Optional[int],
    sets: List[str],
    frozen: bool,
    backend: str,
    gpu_api: str,
    threads: Optional[int],
    progress: Optional[Callable[[int, int], Any]],
) -> NativeCurriculum: ...

def run_batch(
    worlds: List[World],
    preset: str,
    seeds: Union[int, List[int]],
    trials: Optional[int],
    sets: List[str],
    backend: str,
    gpu_api: str,
    trace: int,
    threads: Optional[int],
    image_size: Optional[int],
    animate: Optional[Tuple[int, int, int]],
    robots: Tuple[Optional[int], str, bool],
    progress: Optional[Callable[[int, int], Any]],
) -> NativeRun: ...
#: A sweep's definition: file, worlds, world range, preset, grid, sets, seeds, trials.
_SweepDefinition = Tuple[
    Optional[str], List[str], Optional[str], Optional[str], List[str], List[str], Optional[int], Optional[int]
]

def sweep(
    definition: _SweepDefinition,
    backend: str,
    gpu_api: str,
    out: str,
    shard: Optional[str],
    chunk: Optional[int],
    threads: Optional[int],
    force: bool,
    render: Optional[int],
    progress: Optional[Callable[[int, int], Any]],
) -> Dict[str, Any]: ...
def sweep_cells(definition: _SweepDefinition) -> int: ...
def merge_shards(out: str, count: int, force: bool) -> Dict[str, Any]: ...
def check(
    worlds: Optional[List[World]],
    presets: List[str],
    seeds: int,
    trials: Optional[int],
    sets: List[str],
    gpu_api: str,
    robots: Tuple[Optional[int], str, bool] = ...,
) -> Dict[str, Any]: ...
def adapters() -> List[str]: ...
def render(
    dir: str, image_size: int, animate: Optional[Tuple[int, int, int]]
) -> Tuple[List[str], List[Tuple[str, str]]]: ...
def parameters() -> List[Tuple[str, str, str, str]]: ...
