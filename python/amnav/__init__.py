"""amnav: thousands of simulated mobile robots learning to navigate with an associative
memory, on the CPU and on any GPU, bit for bit alike.

>>> import amnav
>>> run = amnav.run(amnav.World.shipped("sparse6"), seeds=100, trials=3)
>>> run.summary["trials"][2]["reached"]  # doctest: +SKIP
>>> df = run.to_pandas()                 # one row per instance and trial, as trials.csv

Every function validates its arguments as the ``amnav`` command line does: a bad parameter
key or value, or a bad world file, raises ``ValueError`` with the command line's message
(naming the file and line). Long calls release the GIL, report progress (a tqdm bar when
tqdm is installed, or a callback) and stop within their current part on Ctrl-C, raising
``KeyboardInterrupt``.
"""

from __future__ import annotations

import inspect
import json
import os
import shutil
import time
from typing import Any, Callable, Dict, Iterable, List, Mapping, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

from . import _amnav
from ._amnav import Family, FolderError, World

__all__ = [
    "World",
    "Family",
    "FolderError",
    "Run",
    "Curriculum",
    "Sweep",
    "SweepPartError",
    "Rendered",
    "run",
    "curriculum",
    "sweep",
    "check",
    "adapters",
    "render",
    "parameters",
    "__version__",
]

__version__: str = _amnav.__version__

PathLike = Union[str, "os.PathLike[str]"]
#: ``progress=``: True for a tqdm bar when tqdm is installed, False for none, or a callable
#: ``callback(done, total)`` called as instances finish.
Progress = Union[bool, Callable[[int, int], Any]]

#: The picture size ``amnav run --render`` uses (the command line's own constant).
DEFAULT_IMAGE_SIZE: int = _amnav.DEFAULT_IMAGE_SIZE


def _text(value: object) -> str:
    """A value as ``--set`` takes it: booleans as true/false, floats exactly."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def _fspath(key: str, value: object) -> str:
    """``os.fspath`` of the option ``key``'s value, a str or an ``os.PathLike``; a TypeError
    that names the keyword for anything else."""
    if isinstance(value, (str, os.PathLike)):
        path = os.fspath(value)
        if isinstance(path, str):
            return path
    raise TypeError(f"{key}=: {value!r} is not a path (a str or an os.PathLike of one)")


def _setting(key: str, value: object) -> str:
    return f"{key}={_text(value)}"


def _settings(params: Mapping[str, object], sets: Optional[Sequence[str]] = None) -> List[str]:
    """``--set`` flags: the ``set=`` list's ``"KEY=VALUE"`` first (one string is one setting),
    then each keyword's."""
    if isinstance(sets, str):
        sets = [sets]
    elif sets is not None and not isinstance(sets, Iterable):
        raise ValueError(f"set=: {sets!r} is neither a \"KEY=VALUE\" setting nor a list of them")
    return [str(v) for v in (sets or [])] + [_setting(k, v) for k, v in params.items()]


def _flag(name: str, value: object) -> bool:
    """A keyword that is on or off (``render``, ``force``, ``frozen``), as a flag of the command
    line: True or False, nothing else."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name}=: {value!r} is neither True nor False")
    return bool(value)


def _seeds(seeds: Union[int, Iterable[int]]) -> Union[int, List[int]]:
    """A count (seeds 0..N-1, passed on as the count, so that the native side checks its
    memory before listing them) or the seeds themselves, each a 32-bit unsigned integer."""
    if isinstance(seeds, (bool, np.bool_)):
        raise ValueError("seeds=: a count or a sequence of seeds, not a boolean")
    if isinstance(seeds, (int, np.integer)):
        if seeds < 0:
            raise ValueError(f"seeds=: {seeds} is negative")
        if seeds > 1 << 32:
            raise ValueError(f"seeds=: {seeds} is more than the 4294967296 seeds there are")
        return int(seeds)
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, Iterable):
        raise ValueError(f"seeds=: {seeds!r} is neither a count (an integer) nor a sequence of seeds")
    out = []
    for s in seeds:
        if isinstance(s, (bool, np.bool_)) or not isinstance(s, (int, np.integer)):
            raise ValueError(f"seed=: {s!r} is not an integer")
        if not 0 <= s <= 0xFFFF_FFFF:
            raise ValueError(f"seed=: {s} is outside 0 to 4294967295")
        out.append(int(s))
    return out


#: The largest count any option takes (the engine counts seeds and trials in 32 bits).
_MAX_COUNT = 0xFFFF_FFFF


def _count(name: str, value: Optional[int], most: Optional[int] = _MAX_COUNT) -> Optional[int]:
    """An optional non-negative integer argument, refused in the command line's words; one
    over ``most`` is refused too (None: the library says how large it may be)."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name}=: {value!r} is not an integer")
    if value < 0:
        raise ValueError(f"{name}=: {value} is negative")
    if most is not None and value > most:
        raise ValueError(f"{name}=: {value} is more than {_MAX_COUNT}")
    return int(value)


class _Bar:
    """A tqdm bar as a progress callback."""

    def __init__(self, label: str) -> None:
        from tqdm.auto import tqdm

        self._bar = tqdm(desc=label, unit="instances")

    def __call__(self, done: int, total: int) -> None:
        if self._bar.total != total:
            self._bar.reset(total=total)
        self._bar.update(done - self._bar.n)

    def close(self) -> None:
        self._bar.refresh()
        self._bar.close()


def _callback(progress: Progress, label: str) -> Tuple[Optional[Callable[[int, int], Any]], Optional[_Bar]]:
    if callable(progress):
        return progress, None
    if progress:
        try:
            bar = _Bar(label)
        except ImportError:
            return None, None
        return bar, bar
    return None, None


def _worlds(world: Union[World, Sequence[World], PathLike]) -> List[World]:
    if isinstance(world, World):
        return [world]
    if isinstance(world, (str, os.PathLike)):
        # A file wins over a shipped name, as on the command line (the native resolver's).
        return [World.load(world)]
    what = "world=: a World, a sequence of Worlds from one family, a world file or a shipped name"
    if not isinstance(world, Iterable):
        raise ValueError(f"{what} was expected, not {world!r}")
    worlds = list(world)
    if not worlds or not all(isinstance(w, World) for w in worlds):
        raise ValueError(f"{what} was expected, not {world!r}")
    return worlds


def _each(worlds: Union[World, PathLike, Sequence[Union[World, PathLike]]]) -> List[Union[World, PathLike]]:
    """``check``'s worlds: one world (a World, a file, a shipped name) or a sequence of them."""
    if isinstance(worlds, (World, str, os.PathLike)):
        return [worlds]
    return list(worlds)


class Rendered(NamedTuple):
    """What ``render`` drew: the pictures written, and those not drawn with why."""

    written: List[str]
    not_drawn: Dict[str, str]


#: ``animate=``: ``(frame_size, fps, swarm)`` as ``--frame-size``, ``--fps`` and ``--swarm``.
DEFAULT_ANIMATION = (400, 20, 1000)


def _animation(animate: Union[bool, Tuple[int, int, int]]) -> Optional[Tuple[int, int, int]]:
    if animate is True or isinstance(animate, np.bool_) and animate:
        return DEFAULT_ANIMATION
    if animate is False or animate is None or isinstance(animate, np.bool_):
        return None
    if (
        not isinstance(animate, (tuple, list))
        or len(animate) != 3
        or not all(isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_)) for v in animate)
    ):
        raise ValueError(f"animate=: {animate!r} is neither True, False nor (frame_size, fps, swarm), three integers")
    return tuple(int(v) for v in animate)  # type: ignore[return-value]


def render(
    dir: PathLike,
    *,
    image_size: int = DEFAULT_IMAGE_SIZE,
    animate: Union[bool, Tuple[int, int, int]] = False,
) -> Rendered:
    """Redraws every picture a run or sweep folder's data allows, as ``amnav render DIR``;
    with ``animate`` also trajectory.png and swarm.png, as ``--animate``."""
    options: Dict[str, object] = {"dir": os.fspath(dir), "image_size": image_size}
    animation = _animation(animate)
    if animation is not None:
        # The frames' size and rate; the swarm is the one the run sampled.
        options.update(animate=True, frame_size=animation[0], fps=animation[1])
    written, not_drawn = _amnav.render(_native_options(_amnav.RENDER_FIELDS, options))
    return Rendered(written, dict(not_drawn))


def _frame(columns: Mapping[str, np.ndarray]):
    try:
        import pandas as pd
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("to_pandas() needs pandas: pip install pandas") from e
    return pd.DataFrame(dict(columns), copy=False)


class Run:
    """A finished batch: its records, summary and traces, and the folder ``amnav run`` writes.

    ``records`` are the columns of trials.csv as NumPy arrays that own the engine's buffers (no
    copy): ``world``, ``instance``, ``seed``, ``trial`` (from 1), ``decisions`` and the counts as
    int64; ``outcome`` as text (``reached`` or ``timeout``); the lengths in metres as float64;
    ``first_punishment_decision`` as float64, NaN where a trial had none (as ``pandas.read_csv``
    reads the file); ``memory_code`` as uint32.
    """

    def __init__(self, native: "_amnav.NativeRun") -> None:
        self._native = native
        self._records: Optional[Dict[str, np.ndarray]] = None
        self._summary: Optional[Dict[str, Any]] = None
        self._traces: Optional[Dict[int, Dict[str, np.ndarray]]] = None

    @property
    def records(self) -> Dict[str, np.ndarray]:
        """trials.csv as a dict of NumPy arrays, one row per instance and trial."""
        if self._records is None:
            self._records = self._native.records()
        return self._records

    @property
    def summary(self) -> Dict[str, Any]:
        """summary.json, as a dict."""
        if self._summary is None:
            self._summary = json.loads(self._native.summary_json())
        return self._summary

    @property
    def traces(self) -> Dict[int, Dict[str, np.ndarray]]:
        """The traced instances' trajectories, ``{instance: columns}``, as traces/*.csv."""
        if self._traces is None:
            self._traces = self._native.traces()
        return self._traces

    @property
    def decisions(self) -> int:
        """Decisions made over every instance and trial."""
        return self._native.decisions

    @property
    def seconds(self) -> float:
        """Seconds the engine ran."""
        return self._native.seconds

    @property
    def backend(self) -> Dict[str, Any]:
        """The engine that ran it: ``{"name": "cpu", "threads": N}`` or the GPU adapter."""
        return json.loads(self._native.backend)

    def to_pandas(self):
        """The records as a pandas DataFrame (equal to ``pandas.read_csv("trials.csv")``)."""
        return _frame(self.records)

    def save(self, dir: PathLike, *, force: bool = False) -> str:
        """Writes the folder ``amnav run --out DIR`` writes. A folder holding something else is
        refused with ``FolderError`` unless ``force`` (and amnav made it)."""
        self._native.save(os.fspath(dir), force)
        return os.fspath(dir)

    def render(
        self,
        dir: PathLike,
        *,
        image_size: int = DEFAULT_IMAGE_SIZE,
        animate: Union[bool, Tuple[int, int, int]] = False,
        force: bool = False,
    ) -> Rendered:
        """Saves the run into ``dir`` and draws every picture its data allows. The heat map and
        contact sheet need ``amnav.run(..., render=True)``, the swarm ``animate=True``;
        ``not_drawn`` names what was not drawn."""
        self.save(dir, force=force)
        return render(dir, image_size=image_size, animate=animate)

    def __repr__(self) -> str:
        n = len(self.records["instance"])
        return f"<amnav.Run {n} records, {self.decisions} decisions>"


def _field_default(kind: str, text: Optional[str]) -> object:
    """An option's default in Python: a flag is False; a number's text an int; else as shown."""
    if kind == "flag":
        return False
    if text is None:
        return None
    try:
        return int(text)
    except ValueError:
        return text


#: ``run``'s and ``sweep``'s options, as the command line's (amnav's ``options.rs``): name to
#: default.
_RUN_OPTIONS: Dict[str, object] = {n: _field_default(k, d) for n, k, d, *_ in _amnav.RUN_FIELDS}
_SWEEP_OPTIONS: Dict[str, object] = {n: _field_default(k, d) for n, k, d, *_ in _amnav.SWEEP_FIELDS}


def _native_options(
    fields: Sequence[Tuple[str, str, Optional[str], str, str, Optional[str]]],
    o: Mapping[str, object],
    skip: Sequence[str] = (),
) -> Dict[str, object]:
    """The options ``o`` holds, as the native side takes them to read into the command's
    request (the library's one reading of them, as of the command line's flags): each checked
    for its Python type in Python's words (a flag True or False, a count an integer that is not
    negative, seeds a count or the seeds), those that are None left out."""
    out: Dict[str, object] = {}
    for name, kind, _, _, takes, _ in fields:
        value = o.get(name)
        if value is None or name in skip:
            continue
        if kind == "flag":
            value = _flag(name, value)
        elif takes == "count":
            value = _count(name, value, most=None)  # type: ignore[arg-type]
        elif takes == "seeds":
            value = _seeds(value)  # type: ignore[arg-type]
        out[name] = value
    return out


def _options(
    declared: Mapping[str, object], given: Dict[str, object], own: Mapping[str, object]
) -> Tuple[Dict[str, object], Dict[str, object]]:
    """Splits a call's keywords into its options (every declared one, with its default when not
    given, and the Python package's ``own``) and the parameters (every other keyword)."""
    options = {**declared, **own}
    params = {}
    for key, value in given.items():
        if key in options:
            options[key] = value
        else:
            params[key] = value
    return options, params


def _signature(
    declared: Mapping[str, object], first: str, own: Mapping[str, object], required: bool
) -> "inspect.Signature":
    """A signature from the declared options: ``first`` positional (with no default when it is
    ``required``, as ``--world`` is), every other option a keyword with its default, then the
    package's ``own`` keywords and ``**params``."""
    P = inspect.Parameter
    default = P.empty if required else declared[first]
    parameters = [P(first, P.POSITIONAL_OR_KEYWORD, default=default)]
    parameters += [P(n, P.KEYWORD_ONLY, default=d) for n, d in declared.items() if n != first]
    parameters += [P(n, P.KEYWORD_ONLY, default=d) for n, d in own.items()]
    parameters.append(P("params", P.VAR_KEYWORD))
    return inspect.Signature(parameters)


def _run_worlds(
    world: Union[World, Sequence[World], PathLike, Family], worlds: object, robots: Optional[int] = None
) -> List[World]:
    """``world=`` with ``worlds=``: the worlds A..B of a family (a Family or a family file),
    drawn with ``robots`` robots each when given."""
    if worlds is None:
        if isinstance(world, Family):
            raise ValueError(f"worlds=: {world.name} is a family: say which of its worlds, as worlds=\"A..B\"")
        try:
            return _worlds(world)
        except ValueError as not_a_world:
            # A family file: say so, as the command line does, rather than why it is no world.
            try:
                path = _fspath("world", world)
                Family.load(path)
            except (ValueError, OSError, TypeError):
                raise not_a_world from None
            raise ValueError(f"worlds=: {path} is a family: say which of its worlds, as worlds=\"A..B\"") from None
    family = world if isinstance(world, Family) else Family.load(_fspath("world", world))
    if robots is not None:
        family = family.with_robots(robots)
    text = _range(worlds)  # type: ignore[arg-type]
    start, _, stop = (text or "").partition("..")
    if not (start.isdigit() and stop.isdigit()):
        raise ValueError(f"worlds=: `{text}` is not A..B, two whole numbers")
    return family.worlds(int(start), int(stop))


def run(world: Union[World, Sequence[World], PathLike], **options: object) -> Union[Run, "Curriculum"]:
    """Runs one batch, as ``amnav run``, with the same options under the same names and
    defaults (``seeds`` for ``--seeds``, ``gpu_api`` for ``--gpu-api``): every seed in
    ``world`` (a World, the worlds of one family from ``Family.worlds``, a world file or a
    shipped name; with ``worlds="A..B"``, a family or family file).

    ``seeds`` is a count (seeds 0..N-1, default 1000) or a sequence of seeds, ``seed`` one
    seed; ``trials`` is ``--trials`` (None: the preset's); ``set`` is a list of
    ``"KEY=VALUE"`` settings; ``trace`` traces the first K instances; ``threads`` sizes the
    CPU path's pool for this call; ``render`` keeps what the pictures need (as ``--render``),
    ``animate`` samples the swarm for the animations (``True`` with ``frame_size``, ``fps`` and
    ``swarm``, or a tuple ``(frame_size, fps, swarm)``); with ``train_worlds`` it runs a
    curriculum (see :func:`curriculum`) and returns a :class:`Curriculum`. Every other keyword
    is a parameter, as ``--set KEY=VALUE``. The folder is written by ``Run.save(out,
    force=)``, the command line's ``--out`` and ``--force``."""
    o, params = _options(_RUN_OPTIONS, options, {"progress": True})
    o["set"] = _settings(params, o["set"])  # type: ignore[arg-type]
    if o["seed"] is not None and o["seeds"] is not None:
        # Before the world is looked at, as the command line's parser refuses the two.
        raise ValueError("seed=: not with seeds= (seed= runs one seed, seeds= many)")
    if o["train_worlds"] is not None:
        o["train_worlds"], o["worlds"] = _range(o["train_worlds"]), _range(o["worlds"])  # type: ignore[arg-type]
        return _curriculum(world, o)  # type: ignore[arg-type]
    if _flag("frozen", o["frozen"]):
        raise ValueError("frozen=: only with train_worlds=")
    animation = _animation(o["animate"])  # type: ignore[arg-type]
    if animation is None:
        # As the command line's --frame-size, --fps and --swarm, which need --animate.
        idle = [k for k in ("frame_size", "fps", "swarm") if k in options]
        if idle:
            raise ValueError(f"{idle[0]}=: only with animate=True (it sizes the animations)")
        if "image_size" in options and not _flag("render", o["render"]):
            raise ValueError("image_size=: only with render=True or animate= (it sizes the pictures)")
    elif isinstance(o["animate"], (tuple, list)):
        o["frame_size"], o["fps"], o["swarm"] = animation
    o["animate"] = animation is not None
    robots = _count("robots", o["robots"])  # type: ignore[arg-type]
    worlds = _run_worlds(world, o["worlds"], robots)
    callback, bar = _callback(o["progress"], "amnav run")  # type: ignore[arg-type]
    try:
        native = _amnav.run_batch(worlds, _native_options(_amnav.RUN_FIELDS, o, skip=("world", "worlds")), callback)
    finally:
        if bar is not None:
            bar.close()
    return Run(native)


run.__signature__ = _signature(_RUN_OPTIONS, "world", {"progress": True}, required=True)  # type: ignore[attr-defined]


class Sweep:
    """A sweep's folder: its cells table (cells.csv) once every cell is done."""

    def __init__(self, report: Mapping[str, Any]) -> None:
        self.columns: Optional[Dict[str, np.ndarray]] = report["columns"]
        #: The summary table ``amnav sweep`` prints.
        self.table: str = report["table"]
        #: Where it wrote.
        self.dir: str = os.fspath(report["dir"])
        #: Whether every cell (of this shard) is done.
        self.finished: bool = report["finished"]
        #: Cells of this run, and those done before it.
        self.cells: int = report["cells"]
        self.skipped: int = report["skipped"]
        self.decisions: int = report["decisions"]
        self.seconds: float = report["seconds"]

    def to_pandas(self):
        """cells.csv as a pandas DataFrame."""
        if self.columns is None:
            raise ValueError(f"{self.dir}: the sweep is not finished; call amnav.sweep again to resume it")
        return _frame(self.columns)

    def __repr__(self) -> str:
        return f"<amnav.Sweep {self.cells} cells in {self.dir}, {'finished' if self.finished else 'unfinished'}>"


class Curriculum:
    """A curriculum that has run: its evaluation's table, and the folder it writes."""

    def __init__(self, native: Any) -> None:
        self._native = native
        #: The evaluation's table, as ``amnav run --train-worlds`` prints it.
        self.table: str = native.table
        self.decisions: int = native.decisions
        self.seconds: float = native.seconds

    def save(self, dir: PathLike, *, force: bool = False) -> str:
        """Writes the folder ``amnav run --train-worlds A..B --worlds C..D --out DIR`` writes
        (``trials.csv``, ``family.toml``); ``force`` as for ``Run.save``."""
        self._native.save(os.fspath(dir), force)
        return os.fspath(dir)

    def __repr__(self) -> str:
        return f"<amnav.Curriculum, {self.decisions} decisions>"


def curriculum(
    family: Union[Family, PathLike],
    *,
    train_worlds: Union[str, range, Tuple[int, int]],
    worlds: Union[str, range, Tuple[int, int]],
    preset: str = "default",
    seeds: Union[int, Iterable[int]] = 100,
    trials: Optional[int] = None,
    frozen: bool = False,
    backend: str = "auto",
    gpu_api: str = "auto",
    threads: Optional[int] = None,
    set: Optional[Sequence[str]] = None,
    progress: Progress = True,
    **params: object,
) -> Curriculum:
    """Trains each seed one trial in each of the family's worlds ``train_worlds``, its memory
    going on from one to the next, then runs ``trials`` (default 1) in each held-out world of
    ``worlds``, frozen or still learning: ``amnav run --world FAMILY --train-worlds A..B
    --worlds C..D``, with the same bytes. Every other keyword is a parameter."""
    o = dict(
        train_worlds=_range(train_worlds),
        worlds=_range(worlds),
        preset=preset,
        seeds=seeds,
        trials=trials,
        set=_settings(params, set),
        frozen=frozen,
        backend=backend,
        gpu_api=gpu_api,
        threads=threads,
        progress=progress,
    )
    return _curriculum(family, o)


def _curriculum(family: Union[Family, PathLike], o: Mapping[str, object]) -> Curriculum:
    """Runs the curriculum the options ``o`` ask for in ``family`` (a Family, a family file or a
    shipped family's name, found only once the options are checked, as the command line does)."""
    if not isinstance(family, Family):
        family = os.fspath(family)
    callback, bar = _callback(o["progress"], "amnav curriculum")  # type: ignore[arg-type]
    try:
        native = _amnav.run_curriculum(family, _native_options(_amnav.RUN_FIELDS, o, skip=("world",)), callback)
    finally:
        if bar is not None:
            bar.close()
    return Curriculum(native)


def _grid(grid: Union[None, Mapping[str, Union[str, Iterable[object]]], Sequence[str]]) -> List[str]:
    """``{key: [a, b, c]}``, ``{key: "LO:HI:STEP"}`` or ``["KEY=SPEC"]`` as ``--grid`` flags."""
    if grid is None:
        return []
    if isinstance(grid, Mapping):
        out = []
        for key, spec in grid.items():
            if isinstance(spec, str):
                out.append(f"{key}={spec}")
            else:
                out.append(f"{key}={','.join(_text(v) for v in spec)}")
        return out
    return list(grid)


def _range(worlds: Union[None, str, range, Tuple[int, int]]) -> Optional[str]:
    if worlds is None or isinstance(worlds, str):
        return worlds
    if isinstance(worlds, range):
        if worlds.step != 1:
            raise ValueError("worlds=: a range of step 1")
        return f"{worlds.start}..{worlds.stop}"
    start, stop = worlds
    return f"{start}..{stop}"


def _timeout(timeout: object) -> Optional[float]:
    """``timeout=``: seconds to wait for every part of an executor's sweep, or None."""
    if timeout is None:
        return None
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not timeout > 0 or timeout == float("inf"):
        raise ValueError(f"timeout=: {timeout!r} is not a number of seconds above 0")
    return float(timeout)


def _sweep(o: Dict[str, object]) -> Sweep:
    """:func:`sweep` with its options ``o`` resolved: every keyword as ``amnav sweep`` takes it,
    and the package's own (``progress``, ``executor``, ``parts``, ``timeout``)."""
    world = o["world"]
    if world is not None:
        o["world"] = [_fspath("world", world)] if isinstance(world, (str, os.PathLike)) else [_fspath("world", w) for w in world]  # type: ignore[attr-defined]
    o["file"] = None if o["file"] is None else _fspath("file", o["file"])
    o["out"], o["worlds"], o["grid"] = _fspath("out", o["out"]), _range(o["worlds"]), _grid(o["grid"])  # type: ignore[arg-type]
    options = _native_options(_amnav.SWEEP_FIELDS, o)
    executor, parts, timeout = o["executor"], o["parts"], o["timeout"]
    if executor is None and parts is not None:
        raise ValueError("parts=: only with executor=, whose tasks it counts")
    if executor is None and timeout is not None:
        raise ValueError("timeout=: only with executor=, whose parts it waits for")
    if executor is not None:
        if o["shard"] is not None:
            raise ValueError("shard=: not with executor=, whose parts are the shards (parts= sets how many)")
        if parts is not None and (isinstance(parts, bool) or not isinstance(parts, (int, np.integer)) or parts < 1):
            raise ValueError(f"parts=: {parts!r} is not a whole number of at least 1")
        # Each part is this sweep's keywords, its paths as a worker elsewhere finds them; the
        # pictures are drawn once the parts are merged.
        task = {k: v for k, v in options.items() if k not in ("render", "image_size")}
        task["out"] = os.path.abspath(_fspath("out", task["out"]))
        task.setdefault("force", False)
        if "file" in task:
            task["file"] = os.path.abspath(_fspath("file", task["file"]))
        if "world" in task:
            task["world"] = [_shared_path(w) for w in task["world"]]  # type: ignore[attr-defined]
        cells = _amnav.sweep_cells(options)
        done = _sweep_on(executor, parts, cells, task, _timeout(timeout))  # type: ignore[arg-type]
        if options.get("render"):
            render(task["out"], image_size=o["image_size"])  # type: ignore[arg-type]
        return done
    callback, bar = _callback(o["progress"], "amnav sweep")  # type: ignore[arg-type]
    try:
        report = _amnav.sweep(options, callback)
    finally:
        if bar is not None:
            bar.close()
    return Sweep(report)


def sweep(file: Optional[PathLike] = None, **options: object) -> Sweep:
    """Runs a sweep into ``out``, as ``amnav sweep``, with the same options under the same
    names and defaults: a rerun into the same folder resumes it, skipping the finished cells.
    ``file`` is a sweep file; the keywords override it: ``world`` (a file or shipped name, or
    several for a world axis), ``worlds`` (A..B of a family), ``grid``
    (``{"punish_sensitivity": [0.5, 1, 2]}`` or ``{"key": "LO:HI:STEP"}``), ``set`` (a list of
    ``"KEY=VALUE"``), ``shard`` ("I/N"), ``render`` (the cells' pictures, at ``image_size``),
    and every other keyword a parameter of every cell.

    ``executor`` (anything with ``submit(fn, *args)`` returning a future: a
    ``concurrent.futures`` executor, a ``dask.distributed`` client's ``get_executor()``, a
    ``submitit`` executor) runs the sweep as ``parts`` shards (one per cell by default, at most
    256), each a picklable task that writes its shard folder under ``out``, which every worker
    must see (a shared filesystem); then they are merged into ``out`` as ``amnav merge`` does,
    into the bytes one machine writes. A part that fails raises :class:`SweepPartError` naming
    it, once every part has ended; the finished parts are kept, and a rerun finishes the
    sweep. ``timeout`` (seconds) bounds the wait for all the parts: a part not done by then
    counts as failed. A rerun takes the same ``parts``: a folder that holds the shards of
    another count is refused, unless ``force``."""
    o, params = _options(_SWEEP_OPTIONS, dict(options, file=file), _SWEEP_OWN)
    o["set"] = _settings(params, o["set"])  # type: ignore[arg-type]
    return _sweep(o)


#: ``sweep``'s keywords of the Python package's own: progress, and the executor's.
_SWEEP_OWN: Dict[str, object] = {"progress": True, "executor": None, "parts": None, "timeout": None}
sweep.__signature__ = _signature(_SWEEP_OPTIONS, "file", _SWEEP_OWN, required=False)  # type: ignore[attr-defined]


#: The most parts ``sweep(executor=)`` makes by default.
MAX_DEFAULT_PARTS = 256


class SweepPartError(RuntimeError):
    """A part of a sweep run by an executor failed (raised, or its worker died). ``part`` is
    the first failed part (from 0) and ``failed`` all of them, of ``parts``; the cause is the
    worker's exception. The parts that finished are kept: the same call again finishes the
    sweep."""

    def __init__(self, message: str, part: int, failed: List[int], parts: int) -> None:
        super().__init__(message)
        self.part = part
        self.failed = failed
        self.parts = parts


def _shared_path(world: str) -> str:
    """A world as a worker elsewhere finds it: a path made absolute, a shipped name as it is."""
    return os.path.abspath(world) if os.path.exists(world) else world


def _sweep_part(task: Dict[str, Any], part: int, parts: int) -> Dict[str, Any]:
    """Part ``part`` of ``parts`` of the sweep ``task`` (``sweep``'s keywords): its shard,
    into the shared folder. What an executor runs; a module-level function of plain data, so
    that it pickles."""
    result = sweep(**task, shard=f"{part}/{parts}", progress=False)
    if not result.finished:
        raise RuntimeError(f"{result.dir}: stopped before its cells were done")
    return {"skipped": result.skipped, "decisions": result.decisions, "seconds": result.seconds}


#: What a part's report holds (``_sweep_part``'s return value).
_PART_REPORT = ("skipped", "decisions", "seconds")


def _other_splits(out: str, count: int) -> Dict[int, List[str]]:
    """The shard folders in ``out`` of a split into another count than ``count``, by count:
    those whose manifest says amnav's sweep wrote them as such a shard."""
    found: Dict[int, List[str]] = {}
    for name in sorted(os.listdir(out)) if os.path.isdir(out) else []:
        head, _, of = name.partition("-of-")
        if not (head.startswith("shard-") and of.isdigit() and int(of) != count):
            continue
        folder = os.path.join(out, name)
        try:
            with open(os.path.join(folder, "manifest.json")) as f:
                manifest = json.load(f)
        except (OSError, ValueError):
            continue
        shard = manifest.get("shard") if isinstance(manifest, dict) else None
        if manifest.get("kind") == "sweep" and isinstance(shard, dict) and shard.get("count") == int(of):
            found.setdefault(int(of), []).append(folder)
    return found


def _result(future: Any, timeout: Optional[float]) -> Any:
    """A future's result, waiting at most `timeout` seconds (None: for as long as it takes).
    A future whose ``result`` takes no timeout (submitit's Job) is polled through ``done()``."""
    if timeout is None:
        return future.result()
    if "timeout" in inspect.signature(future.result).parameters:
        return future.result(timeout=timeout)
    deadline = time.monotonic() + timeout
    while not future.done():
        if time.monotonic() >= deadline:
            raise TimeoutError(f"not finished within {timeout} s")
        time.sleep(0.05)
    return future.result()


def _sweep_on(
    executor: Any, parts: Optional[int], cells: int, task: Dict[str, Any], timeout: Optional[float] = None
) -> Sweep:
    count = min(int(parts or MAX_DEFAULT_PARTS), cells)
    out = task["out"]
    other = _other_splits(out, count)
    if other and not task["force"]:
        split = min(other)
        raise ValueError(
            f"parts=: {out} holds the shards of this sweep split into {split} parts; give parts={split} to "
            f"finish those, or force=True to start again in {count} parts"
        )
    # force=True: the other split's shard folders go, each one amnav's sweep wrote as such.
    for folders in other.values():
        for folder in folders:
            shutil.rmtree(folder)
    futures = []
    for i in range(count):
        try:
            futures.append(executor.submit(_sweep_part, task, i, count))
        except Exception as error:  # noqa: BLE001 - said with the part it was for
            for f in futures:
                getattr(f, "cancel", lambda: None)()
            raise RuntimeError(
                f"executor=: submitting part {i} of {count} failed: {type(error).__name__}: {error}"
            ) from error
    results: List[Dict[str, Any]] = []
    failures: List[Tuple[int, BaseException]] = []
    deadline = None if timeout is None else time.monotonic() + timeout
    for i, future in enumerate(futures):
        try:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            result = _result(future, left)
        except Exception as error:  # noqa: BLE001 - every part is waited for, then reported
            # The wait ran out (the part's own TimeoutError, if it raised one, is its own).
            if isinstance(error, TimeoutError) and timeout is not None and not future.done():
                getattr(future, "cancel", lambda: None)()
                error = TimeoutError(f"not finished within timeout={timeout} s")
            failures.append((i, error))
            continue
        if not isinstance(result, dict) or any(k not in result for k in _PART_REPORT):
            failures.append((i, TypeError(f"the executor's future returned {result!r}, not the part's report")))
            continue
        results.append(result)
    if failures:
        first, failure = failures[0]
        failed = [i for i, _ in failures]
        others = "" if len(failed) == 1 else f" (and {len(failed) - 1} more: parts {', '.join(map(str, failed[1:]))})"
        raise SweepPartError(
            f"sweep into {out}: part {first} of {count} (shard {first}/{count}) failed{others}: "
            f"{type(failure).__name__}: {failure}; the finished parts are kept, and the same call finishes the sweep",
            first,
            failed,
            count,
        ) from failure
    report = dict(_amnav.merge_shards(out, count, task["force"]))
    report.update(
        finished=True,
        cells=cells,
        skipped=sum(r["skipped"] for r in results),
        decisions=sum(r["decisions"] for r in results),
        seconds=sum(r["seconds"] for r in results),
    )
    return Sweep(report)


def check(
    worlds: Union[None, World, PathLike, Sequence[Union[World, PathLike]]] = None,
    *,
    seeds: int = 100,
    presets: Optional[Sequence[str]] = None,
    trials: Optional[int] = None,
    gpu_api: str = "auto",
    robots: Optional[int] = None,
    arrived: str = "stay",
    shared_memory: bool = False,
    set: Optional[Sequence[str]] = None,
    **params: object,
) -> Dict[str, Any]:
    """Runs the same batch on the CPU path and the GPU and compares every record and final
    state, as ``amnav check``: ``{"identical": bool, "instances", "trials", "adapter",
    "difference"}``. ``worlds`` (Worlds, world files or shipped names) defaults to every
    shipped world, ``presets`` to all three; ``robots``, ``arrived`` and ``shared_memory`` are
    ``amnav.run``'s (``--robots``, ``--arrived``, ``--shared-memory``), and so is ``set`` (a list
    of ``"KEY=VALUE"``, as ``--set``); every other keyword is a parameter."""
    count = _count("seeds", seeds)
    if worlds is not None:
        worlds = [w for each in _each(worlds) for w in _worlds(each)]
        if not worlds:
            raise ValueError("worlds=: no world to check (leave it out to check every shipped world)")
    if isinstance(presets, str):
        presets = [presets]
    options = dict(
        seeds=count,
        preset=list(presets or []),
        trials=_count("trials", trials),
        set=_settings(params, set),
        gpu_api=gpu_api,
        robots=_count("robots", robots),
        arrived=arrived,
        shared_memory=shared_memory,
    )
    return _amnav.check(worlds, _native_options(_amnav.CHECK_FIELDS, options))


def adapters() -> List[Dict[str, str]]:
    """The GPU adapters this process sees, best first: ``adapter``, ``api``, ``device_type``,
    ``driver``, ``driver_info``."""
    return [json.loads(a) for a in _amnav.adapters()]


def parameters() -> List[Dict[str, str]]:
    """Every parameter: ``key``, ``default``, ``allowed``, ``meaning``, as the parameter reference (docs/parameters.md)."""
    return [
        {"key": k, "default": d, "allowed": a, "meaning": m} for k, d, a, m in _amnav.parameters()
    ]
