"""Scenes, runs and sweeps: the engine's own scene parser, ``gdamp_run::record`` (what
``gdamp run`` calls) and ``gdamp_run::sweep::run`` (what ``gdamp sweep`` calls)."""

import dataclasses
import json
import math
import os
import sys
import time

import polars as pl

from . import _gdamp
from ._frames import frame, tomllib


def _toml_value(value):
    """A Python value as the TOML text of a ``--set KEY=VALUE``'s VALUE."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, (str, os.PathLike)):
        return json.dumps(os.fspath(value))  # a TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"a scene value is a number, bool, string or list, not {type(value).__name__}")


class Scene:
    """A scene, parsed and checked by the engine's own parser (``Scene::from_toml_with``).

    ``Scene()`` is the seed scene of the thesis; ``Scene(text)`` parses TOML text;
    :meth:`from_file` reads a scene file; :meth:`set` overrides one key as ``--set`` does.
    """

    def __init__(self, text=""):
        self._scene = _gdamp.Scene(text)

    @classmethod
    def from_file(cls, path):
        scene = cls.__new__(cls)
        scene._scene = _gdamp.Scene.from_file(os.fspath(path))
        return scene

    def set(self, key, value):
        """Sets the dotted ``key`` (``"drive.amplitude"``) to ``value`` as ``gdamp run --set
        KEY=VALUE`` would; a value the engine refuses raises :class:`gdamp.SceneError` and
        leaves the scene as it was. Returns the scene, so calls chain."""
        self._scene.set_override(f"{key}={_toml_value(value)}")
        return self

    def copy(self):
        """A scene of its own with the same text and overrides."""
        scene = Scene.__new__(Scene)
        scene._scene = self._scene.__copy__()
        return scene

    @property
    def name(self):
        return self._scene.name

    @property
    def overrides(self):
        """The ``KEY=VALUE`` overrides applied so far, in order."""
        return self._scene.overrides

    @property
    def periods(self):
        """The periods a run goes by default (``time.periods``)."""
        return self._scene.periods

    def to_toml(self):
        """The resolved scene, every default filled in (what ``gdamp scene`` prints)."""
        return self._scene.to_toml()

    def to_dict(self):
        return tomllib.loads(self.to_toml())

    def __repr__(self):
        return repr(self._scene)


class _Progress:
    """A progress bar: tqdm's when it is installed, else a line on stderr redrawn in place."""

    def __init__(self, description, unit):
        self.description, self.unit = description, unit
        self.bar = None
        try:
            from tqdm.auto import tqdm

            self.tqdm = tqdm
        except ImportError:
            self.tqdm = None
        self.started = time.monotonic()
        self.drawn = False

    def set(self, done, total):
        total = max(total, 1)
        if self.tqdm is not None:
            if self.bar is None:
                self.bar = self.tqdm(total=total, desc=self.description, unit=self.unit, unit_scale=True)
            self.bar.total = total
            self.bar.n = done
            self.bar.refresh()
        else:
            share = min(done / total, 1.0)
            bar = "#" * int(30 * share)
            sys.stderr.write(
                f"\r{self.description} [{bar:<30}] {done}/{total} {self.unit}s "
                f"{time.monotonic() - self.started:.1f} s"
            )
            sys.stderr.flush()
            self.drawn = True

    def close(self):
        if self.bar is not None:
            self.bar.close()
        elif self.drawn:
            sys.stderr.write("\n")
            sys.stderr.flush()


@dataclasses.dataclass(frozen=True)
class RunResult:
    """What a run did: its log, the engine's summary of every period it finished (a frame),
    the steps it took, the log's size and the wall time."""

    log: str
    periods: pl.DataFrame
    steps: int
    log_bytes: int
    wall_time_s: float

    @property
    def eta(self):
        """eta of every period, from the engine."""
        return self.periods["efficiency"]


def run(scene, periods=None, log=None, progress=True, max_time=86400.0, overwrite=False):
    """Runs ``scene`` for ``periods`` drive periods (default: its ``time.periods``) and records
    it to ``log`` (default: ``NAME.mcap``), through the same library call as ``gdamp run``,
    with the same checks before it starts (``max_time`` seconds at most by the estimate; None:
    no limit). The GIL is released while the engine runs.

    ``progress``: True for a bar (tqdm if installed), False for none, or a callable
    ``f(step, end)``. Ctrl-C (KeyboardInterrupt) stops the run at the next period's start; the
    log is then finished as for a failed run, readable by :func:`gdamp.analyze`, and the
    KeyboardInterrupt goes on up. A simulation that fails raises :class:`gdamp.RunError` with
    ``gdamp run``'s explanation; its log keeps what was recorded (``error.result``).
    """
    if not isinstance(scene, Scene):
        raise TypeError(f"run takes a gdamp.Scene, not {type(scene).__name__}")
    log = os.fspath(log) if log is not None else f"{scene.name}.mcap"
    if os.path.exists(log) and not overwrite:
        raise FileExistsError(f"{log} exists; choose another log or pass overwrite=True")
    bar, callback = _progress(progress, scene.name, "step")
    try:
        out = _gdamp.run(scene._scene, log, periods, callback, max_time)
    finally:
        if bar is not None:
            bar.close()
    result = RunResult(
        log=log,
        periods=frame(out["periods"]),
        steps=out["steps"],
        log_bytes=out["log_bytes"],
        wall_time_s=out["wall_time_s"],
    )
    if out["failure"] is not None:
        error = _gdamp.RunError(out["failure"])
        error.result = result
        raise error
    return result


def _progress(progress, name, unit):
    """The bar (or None) and the callback for a ``progress`` argument: True for a bar, a
    callable to be called as it is, anything else for none."""
    if progress is True:
        bar = _Progress(name, unit)
        return bar, bar.set
    if callable(progress):
        return None, progress
    return None, None


def _vary_spec(key, values):
    if isinstance(values, str):
        return f"{key}={values}"  # a range as --vary takes it: 0.004..0.05:15
    return f"{key}=" + ",".join(_toml_value(v) for v in values)


_DTYPES = {"f64": pl.Float64, "u64": pl.UInt64, "str": pl.String}


def sweep(scene, vary, out, periods=None, jobs=None, progress=True, max_time=86400.0):
    """Runs every combination of ``vary``'s values as its own recorded run in the directory
    ``out``, in parallel and resumable, through the same library call as ``gdamp sweep``, and
    returns the results table as a polars frame (the same table as ``out/results.csv``, which
    is written too, with the eta chart).

    ``progress``: True for a bar of the runs to do, False for none, or ``f(done, to_do)``.
    ``vary``: ``{"drive.amplitude": [0.01, 0.02]}`` (a range as text works too:
    ``{"drive.amplitude": "0.004..0.05:15"}``), or a list of ``--vary`` strings (keys that
    vary together joined by ``&``). ``jobs``: runs at once (default: the cores).

    Ctrl-C does not stop a sweep's runs (it is acted on when the sweep returns): a run cut
    short would be saved as finished and reused. Kill the process instead; called again, the
    sweep reruns only the runs without a result, as ``gdamp sweep`` does.
    """
    if not isinstance(scene, Scene):
        raise TypeError(f"sweep takes a gdamp.Scene, not {type(scene).__name__}")
    if isinstance(vary, dict):
        specs = [_vary_spec(k, v) for k, v in vary.items()]
    elif isinstance(vary, str):
        specs = [vary]
    else:
        specs = [str(v) for v in vary]
    bar, callback = _progress(progress, f"sweep {scene.name}", "run")
    try:
        table = _gdamp.sweep(scene._scene, specs, os.fspath(out), periods, jobs, callback, max_time)
    finally:
        if bar is not None:
            bar.close()
    return pl.DataFrame([pl.Series(name, values, dtype=_DTYPES[kind]) for name, kind, values in table])
