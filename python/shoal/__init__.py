"""Shoal: plan and simulate swarms of autonomous underwater vehicles.

The swarm keeps an Olfati-Saber lattice over its changing proximity network, is drawn to a target and
pushed off obstacles by exponential artificial potential fields, online at every control step.
Units are SI throughout; arrays of agents' states have shape (N, D), recorded runs (F, N, D).

The package is layered, each layer using only those below it: :mod:`shoal.spec` (scenarios as data),
:mod:`shoal.running` (the driver, runs, run folders, the controller), :mod:`shoal.seeing` (figures,
replay, animation), :mod:`shoal.studies` (sweeps, comparisons, benchmarks) and :mod:`shoal.cli`; the
engine is ``shoal._core`` (docs/architecture.md). This module gathers what most users need; the parts
that draw or run many runs are imported when first used, so ``import shoal`` stays quick.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shoal.errors import AgainstTheCurrent, CurrentWarning, DockedWarning, RunDiverged, ScenarioError, StepWarning, Unreachable

if TYPE_CHECKING:
    from shoal.running.controller import Controller
    from shoal.running.driver import drive, simulate
    from shoal.running.run import Run
    from shoal.spec.scenario import Scenario, builtin_names

#: Names this module gives, imported on first use (so that ``import shoal``, and the command line's
#: start, take no time in which a Ctrl-C would interrupt an import): name -> module.
_LATER = {
    "Controller": "shoal.running.controller",
    "drive": "shoal.running.driver",
    "simulate": "shoal.running.driver",
    "Run": "shoal.running.run",
    "Scenario": "shoal.spec.scenario",
    "builtin_names": "shoal.spec.scenario",
    "tracks_figure": "shoal.seeing.figures",
    "xy_figure": "shoal.seeing.figures",
    "side_by_side_figure": "shoal.seeing.figures",
    "save_figure": "shoal.seeing.figures",
    "Replay": "shoal.seeing.replay",
    "animate": "shoal.seeing.animation",
    "load_run": "shoal.running.folder",
    "write_run": "shoal.running.folder",
}


def __getattr__(name: str) -> Any:
    if name == "sweep":  # a callable package: shoal.sweep(...) runs a sweep and returns its results
        return importlib.import_module("shoal.studies.sweep")
    if name in _LATER:
        return getattr(importlib.import_module(_LATER[name]), name)
    raise AttributeError(f"module 'shoal' has no attribute {name!r}")


def save_run(run: "Run", directory: str | Path, figures: bool = True) -> Path:
    """Writes ``run``'s run folder at ``directory`` (see :mod:`shoal.running.folder`), with the paper's
    Figs. 3 and 4 as PNG and SVG unless ``figures`` is false, and returns its path. As ``shoal run``,
    it writes only into a folder that is absent, empty or a run folder, and keeps every file the run
    there did not write; it raises FileExistsError, writing nothing, for anything else."""
    from shoal.running.folder import RUN_OUTPUTS, write_run
    from shoal.seeing.figures import RUN_FIGURES, save_run_figures

    return write_run(run, directory, extras=save_run_figures if figures else None,
                     writes=RUN_OUTPUTS + (RUN_FIGURES if figures else ()))


__all__ = ["AgainstTheCurrent", "Controller", "CurrentWarning", "DockedWarning", "Replay", "Run", "RunDiverged", "Scenario", "ScenarioError", "StepWarning", "Unreachable", "animate", "builtin_names", "drive",
           "load_run", "save_figure", "save_run", "side_by_side_figure", "simulate", "sweep", "tracks_figure",
           "write_run", "xy_figure"]
