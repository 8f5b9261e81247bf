"""Type stubs of the native module amnav._amnav (built from python/src/ by maturin)."""

from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np

__version__: str

class FolderError(Exception):
    """An output folder was refused: it holds something amnav did not make, or another run."""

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
    def target(self) -> Tuple[float, float]: ...
    @property
    def text(self) -> str: ...
    def shortest_path(self, radius: float = 0.15) -> Optional[float]: ...
    def summary(self) -> str: ...

class Family:
    @staticmethod
    def load(path: str | Any) -> Family: ...
    @staticmethod
    def from_toml(text: str) -> Family: ...
    @property
    def name(self) -> str: ...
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

class NativeSession:
    """N environments stepped by an agent (``amnav.gym`` drives it)."""
    def __init__(
        self,
        worlds: List[World],
        preset: str,
        sets: List[str],
        seeds: List[int],
        retreat: bool,
        backend: str,
        gpu_api: str,
        weights: Tuple[float, float, float, float, float],
        threads: Optional[int],
    ) -> None: ...
    def reset(self, mask: Optional[np.ndarray], seeds: Optional[List[int]], out: Dict[str, np.ndarray]) -> None: ...
    def step(self, actions: np.ndarray, reset: Optional[np.ndarray], out: Dict[str, np.ndarray]) -> None: ...
    def close(self) -> None: ...
    def pose(self, env: int) -> Tuple[float, float, float]: ...
    def frame(self, env: int, readings: List[float], path: List[Tuple[float, float]], caption: str, size: int) -> np.ndarray: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def shortest_paths(self) -> List[float]: ...
    @property
    def backend(self) -> str: ...
    @property
    def decisions(self) -> int: ...
    @property
    def bounds(self) -> Tuple[float, float, float, float]: ...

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

class NativeCurriculum:
    def save(self, out: str, force: bool = False) -> None: ...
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
    progress: Optional[Callable[[int, int], Any]],
) -> NativeRun: ...
#: A sweep's definition: file, worlds, world range, preset, grid, sets, seeds, trials.
SweepDefinition = Tuple[
    Optional[str], List[str], Optional[str], Optional[str], List[str], List[str], Optional[int], Optional[int]
]

def sweep(
    definition: SweepDefinition,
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
def sweep_cells(definition: SweepDefinition) -> int: ...
def merge_shards(out: str, count: int, force: bool) -> Dict[str, Any]: ...
def check(
    worlds: Optional[List[World]],
    presets: List[str],
    seeds: int,
    trials: Optional[int],
    sets: List[str],
    gpu_api: str,
) -> Dict[str, Any]: ...
def adapters() -> List[str]: ...
def render(
    dir: str, image_size: int, animate: Optional[Tuple[int, int, int]]
) -> Tuple[List[str], List[Tuple[str, str]]]: ...
def parameters() -> List[Tuple[str, str, str, str]]: ...
