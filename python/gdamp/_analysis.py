"""``gdamp.analyze``: the report of ``gdamp analyze --json``, from the same library call
(``gdamp_analyze::analyse_log``), as a typed object with its per-period table as a frame."""

import dataclasses
import json
import os
from typing import Any, Optional

import polars as pl

from . import _gdamp


@dataclasses.dataclass(frozen=True)
class Analysis:
    """The analysis of one log. Field names and values are those of ``gdamp analyze --json``
    (the README lists them); nested reports stay dicts, ``periods`` is a polars frame (one row
    per drive period) and :meth:`to_dict` gives the JSON document itself."""

    log: str
    complete: bool
    warnings: list
    run: dict
    periods: pl.DataFrame
    steady: Optional[dict]
    steady_from: Optional[int]
    eta_mean: Optional[float]
    eta_std: Optional[float]
    eta_stderr: Optional[float]
    eta_sampled_mean: Optional[float]
    com_fit: Optional[dict]
    regime: str
    regime_confidence: float
    regime_features: dict
    classification: dict
    quasi_particle: dict
    #: the effective-gap model beside the simulated eta (docs/model.md)
    effective_gap: dict
    engine_check: dict
    cavities: pl.DataFrame
    decay: Optional[dict] = None
    #: a forced or base-excited spring or structure: its steady response per mode
    response: Optional[dict] = None
    cost: Optional[dict] = None
    #: grains that differ: each species, and the dissipation by contact type
    species: Optional[dict] = None
    #: keys of the JSON report this version of the package has no field for (none, normally)
    other: dict = dataclasses.field(default_factory=dict)
    _json: dict = dataclasses.field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def from_json(cls, doc):
        names = {f.name for f in dataclasses.fields(cls)} - {"other", "_json"}
        known = {k: v for k, v in doc.items() if k in names}
        known["periods"] = _rows(doc.get("periods", []))
        known["cavities"] = _rows(doc.get("cavities", []))
        other = {k: v for k, v in doc.items() if k not in names}
        return cls(**known, other=other, _json=doc)

    def to_dict(self) -> dict[str, Any]:
        """The report exactly as ``gdamp analyze --json`` prints it (parsed)."""
        return self._json

    @property
    def eta(self) -> pl.Series:
        """eta of every period (the exact wall work over E_max)."""
        return self.periods["eta"]


def _rows(rows):
    # every column from the rows' own keys, in their order; JSON nulls stay nulls
    return pl.DataFrame(rows, infer_schema_length=None) if rows else pl.DataFrame()


def analyze(log):
    """Analyses a log (a path or a :class:`gdamp.Log`) as ``gdamp analyze`` does. A log that
    cannot be analysed raises :class:`gdamp.LogError` with the same message."""
    path = log.path if hasattr(log, "path") and hasattr(log, "wall") else os.fspath(log)
    return Analysis.from_json(json.loads(_gdamp.analyze_json(path)))
