"""Parameter sweeps and Monte-Carlo studies: many runs of one base scenario, in parallel on Dask.

The parts: the sweep file and its checks (:mod:`~shoal.studies.sweep.spec`), one run on a worker
(:mod:`~shoal.studies.sweep.runs`), the results folder (:mod:`~shoal.studies.sweep.results`), running on
Dask (:mod:`~shoal.studies.sweep.cluster`) and the summary and figures (:mod:`~shoal.studies.sweep.report`).

A sweep file (TOML) names a base scenario, fixed changes to it, the parameters to vary and a number of
repetitions::

    name = "radius-speed"            # the sweep's name (default output folder: sweeps/<name>)
    base = "paper"                   # a built-in scenario, or a TOML file relative to this file
    seed = 0                         # seed of the random draws of parameter values, ≥ 0
    repetitions = 20                 # runs per combination; repetition r runs with scenario seed + r

    [set]                            # fixed changes to the base, any scenario key
    "integrator.duration" = 200.0
    "agents.position_jitter" = 1.0   # m: Monte-Carlo starts (std of each coordinate's noise)

    [[parameters]]
    key = "obstacles[*].radius"      # any scenario key; [*] is every element of a list
    values = [5.0, 7.5, 10.0]        # a grid of values

    [[parameters]]
    key = "agents.speed_scale"
    uniform = [0.25, 1.0]            # or log_uniform = [low, high]: values drawn once, with `seed`
    draws = 4

    [[parameters]]
    key = "method"                   # the control law: a method of shoal.methods (methods.toml)
    values = ["exponential", "khatib"]

    [success]                        # what a successful run is: every AUV in at the end and
    min_clearance_m = 0.0            # the closest approach to an obstacle surface > this (m)
    min_separation_m = 0.0           # the closest approach of two AUVs > this (m)

``linspace = [start, stop]`` with ``count = n`` gives an evenly spaced grid; a parameter's ``name`` sets
its column name (required when ``key`` is a list of keys that share one value). Every combination of the
parameters' values (in file order, the last varying fastest) is run ``repetitions`` times. Each run is:
base, then ``set``, then the method, then the parameters, then ``seed += repetition``.

Each run has a stable id, a hash of the base scenario (fully resolved, with ``set`` applied), the
method's terms, the parameter values and the repetition. Results go to ``<out>/results/<id>.parquet``,
one file per finished run, written atomically as the run finishes; re-running the same sweep into the
same folder runs only the ids that have no result yet. ``<out>`` also holds ``sweep.toml`` (a resolved
copy of the sweep: parameter values written out, ``base = "base.toml"``), ``base.toml``, ``summary.csv``
(per parameter value), ``combinations.csv`` (per combination) and the figures ``success`` and
``clearance`` (PNG and SVG). Units are SI: m, s, m/s.
"""

from __future__ import annotations

import importlib
import sys
import types
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

    from shoal.studies.sweep.cluster import Outcome, execute
    from shoal.studies.sweep.results import read_results, read_table
    from shoal.studies.sweep.spec import Axis, RunSpec, Sweep, builtin_sweeps

#: This package's names, imported from their modules on first use: a Dask worker imports only the
#: modules a run needs (``runs``, ``spec``), not the cluster's, the report's or their figures'.
_NAMES = {"Outcome": "cluster", "execute": "cluster", "read_results": "results", "read_table": "results",
          "Axis": "spec", "RunSpec": "spec", "Sweep": "spec", "builtin_sweeps": "spec"}


def __getattr__(name: str) -> Any:
    if name in _NAMES:
        return getattr(importlib.import_module(f"{__name__}.{_NAMES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["Axis", "Outcome", "RunSpec", "Sweep", "builtin_sweeps", "execute", "read_results", "read_table", "sweep"]


def sweep(
    spec: str | Path | Sweep | dict[str, Any],
    out: str | Path | None = None,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    retry_failed: bool = False,
    progress: bool = True,
    figures: bool = True,
) -> pd.DataFrame:
    """Runs a sweep (a file, a built-in name, a :class:`Sweep` or the file's content as a dict) and
    returns its results as a pandas DataFrame, one row per run in run order.

    ``out`` (default ``sweeps/<name>``, or the first ``sweeps/<name>-2``, … that is free or holds this
    sweep, when another sweep's results are there) holds the results; runs already there are not run
    again. An ``out`` that holds another sweep's results, or other files, is refused (ScenarioError).
    ``scheduler`` is the address of a Dask scheduler (default: a local cluster of ``workers`` processes,
    one per core). Runs that failed are rows with ``status = "failed"`` and their ``error``.
    """
    from rich.console import Console

    from shoal.studies.sweep.cluster import execute
    from shoal.studies.sweep.results import free_folder
    from shoal.studies.sweep.spec import Sweep

    if isinstance(spec, dict):
        spec = Sweep.from_dict(spec)
    elif not isinstance(spec, Sweep):
        spec = Sweep.load(spec)
    out = Path(out) if out is not None else free_folder(Path("sweeps"), spec)
    outcome = execute(spec, out, scheduler=scheduler, workers=workers, retry_failed=retry_failed,
                      console=Console(stderr=True), progress=progress, figures=figures)
    return outcome.table


class _SweepModule(types.ModuleType):
    """This package, callable: ``shoal.sweep(...)`` is :func:`sweep`, and ``shoal.sweep.Sweep`` and
    ``shoal.sweep.read_results`` still name the package's contents."""

    __call__ = staticmethod(sweep)

    def __getattr__(self, name: str) -> Any:
        return __getattr__(name)


sys.modules[__name__].__class__ = _SweepModule
