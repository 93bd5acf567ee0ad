"""Reading a gdamp log: the scene and run metadata, and every channel as a polars frame."""

import json
import os
import warnings as _warnings

from . import _gdamp
from ._frames import frame as _to_frame, tomllib


class LogWarning(UserWarning):
    """Damage that did not stop the reading (a log cut short, a skipped chunk); the text is the
    warning ``gdamp analyze`` gives for it."""


def _warn(messages):
    for m in messages:
        _warnings.warn(m, LogWarning, stacklevel=3)


class Log:
    """An open gdamp log. Channels are read when asked for, each as a polars DataFrame whose
    column names carry their units (``time_s``, ``force_x_N``, ``work_J``, ...).

    A log that cannot be read raises :class:`gdamp.LogError` with the message of ``gdamp
    analyze``; a log cut short opens with a :class:`gdamp.LogWarning` and gives what it holds.
    """

    def __init__(self, path):
        self._log = _gdamp.Log(os.fspath(path))
        self.warnings = list(self._log.warnings)
        _warn(self.warnings)

    @property
    def path(self):
        return self._log.path

    @property
    def complete(self):
        """Whether the writer finished the log (it has its summary)."""
        return self._log.complete

    @property
    def run(self):
        """What was run, as ``gdamp analyze`` reads it from the metadata: a dict."""
        return json.loads(self._log.run_json())

    @property
    def scene_toml(self):
        """The scene as the run resolved it, as TOML text (``gdamp.Scene(log.scene_toml)``)."""
        return self._log.scene_toml

    @property
    def scene(self):
        """The scene as the run resolved it: a dict of its TOML tables."""
        return tomllib.loads(self._log.scene_toml)

    @property
    def metadata(self):
        """Every metadata record as stored: {record name: {key: text}}."""
        return dict(self._log.metadata_records())

    def count(self, topic):
        """Messages on ``topic`` (``"/wall"``, ``"/particles"``, ...), as ``gdamp info`` counts."""
        return self._log.message_count(topic)

    @property
    def frame_count(self):
        """How many /particles frames the log holds."""
        return self.count("/particles")

    def _channel(self, columns_and_warnings):
        columns, warnings = columns_and_warnings
        self.warnings.extend(warnings)
        _warn(warnings)
        return _to_frame(columns)

    def wall(self):
        """/wall: the box's position and velocity along the drive axis, the walls' force,
        cumulative work and impulse, contacts; per-wall values as array columns by wall id."""
        return self._channel(self._log.wall())

    def energy(self):
        """/energy: every term of the energy balance, J."""
        return self._channel(self._log.energy())

    def periods(self):
        """/period: the engine's own summary of every drive period (work, E_max, eta)."""
        return self._channel(self._log.periods())

    def particles(self, frame=0):
        """Frame ``frame`` of /particles (negative counts from the end): a row per grain, its
        position, velocity and angular velocity (float32, as logged) and radius."""
        columns, _ = self._log.particles(frame)
        return _to_frame(columns)

    def particles_info(self, frame=0):
        """Time (s), step and box centre (m) of frame ``frame`` of /particles."""
        return self._log.particles(frame)[1]

    def __repr__(self):
        return f"gdamp.Log({self.path!r}, complete={self.complete})"


def open(path):
    """Opens the gdamp log at ``path`` (see :class:`Log`)."""
    return Log(path)

