"""The same scenarios under several obstacle-avoidance methods, side by side (``shoal compare``).

Each scenario is run once per method (see :mod:`shoal.spec.methods`: the paper's exponential APF with and
without velocity repulsion, Khatib's APF, Ge–Cui and Olfati-Saber's β-agents; the alternatives'
parameters are Shoal's choices, in ``methods.toml``). The command writes ``<out>/methods-<scenarios>/``,
atomically: ``table.csv`` (one row per scenario and method; distances in m, times in s) and, per
scenario, ``<scenario>.png`` and ``.svg`` with one tracks panel per method; with ``--save-runs`` also a
run folder per scenario and method (``<scenario>/<method>/``, see :mod:`shoal.running.folder`; without
figures); and ``comparison.json``, the files it wrote, so that a re-run keeps every other file there.
"""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich import box
from rich.table import Table

from shoal.errors import ScenarioError
from shoal.files import atomic_directory, foreign_entries, manifest_of, write_text
from shoal.progress import task
from shoal.running.driver import simulate
from shoal.running.folder import write_run
from shoal.running.run import Run
from shoal.seeing.figures import save_figure, side_by_side_figure
from shoal.seeing.style import fmt
from shoal.spec.methods import apply_method, check_method, method_names
from shoal.spec.scenario import Scenario
from shoal.studies.table import metric_cells

if TYPE_CHECKING:
    import pandas as pd

#: Columns of ``table.csv`` taken from the run's metrics (see shoal.studies.table.METRIC_COLUMNS for units).
TABLE_METRICS = [
    "n_agents", "arrived", "all_arrived", "in_at_end", "all_in_at_end", "collisions", "last_arrival_s", "mean_arrival_s", "min_clearance_m",
    "min_separation_m", "max_components", "mean_path_length_m", "total_control_effort_m2_s3",
]


def _methods(names: list[str] | None) -> list[str]:
    names = list(names) if names else method_names()
    for name in names:
        check_method(name, "command line", "--methods")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ScenarioError("command line", "--methods", repeated, "named twice")
    return names


def _variant(scenario: Scenario, method: str) -> Scenario | ScenarioError:
    """``scenario`` under ``method``, or why the method cannot fly it (e.g. ORCA without a top speed)."""
    try:
        return apply_method(scenario, method)
    except ScenarioError as e:
        return e


def prepare(scenarios: list[str | Scenario], methods: list[str] | None = None) -> tuple[list[Scenario], list[str], list[list[Scenario | ScenarioError]]]:
    """Loads and checks everything before anything runs: the scenarios, the methods, and each scenario
    under each method. Returns (scenarios, methods, variants[scenario][method]); a variant a method cannot
    make is the ScenarioError that says why."""
    loaded = [s if isinstance(s, Scenario) else Scenario.load(s) for s in scenarios]
    names = [s.name for s in loaded]
    if len(set(names)) != len(names):
        raise ScenarioError(" ".join(map(str, scenarios)), "name", names, "two scenarios share a name; their figures would clash")
    methods = _methods(methods)
    return loaded, methods, [[_variant(s, m) for m in methods] for s in loaded]


def compare(
    scenarios: list[str | Scenario], methods: list[str] | None = None, threads: int | None = None
) -> tuple[pd.DataFrame, dict[tuple[str, str], Run]]:
    """Runs every scenario under every method. Returns the table (one row per scenario and method, in
    that order) and the runs that completed, by (scenario name, method)."""
    import pandas as pd  # imported where used: importing it takes most of a second

    loaded, methods, variants = prepare(scenarios, methods)
    rows, runs = [], {}
    with task("comparing methods", len(loaded) * len(methods), "runs") as bar:
        for scenario, row_variants in zip(loaded, variants):
            for method, variant in zip(methods, row_variants):
                rows.append(_compared(scenario, method, variant, threads, runs))
                bar.advance(1)
    return pd.DataFrame(rows, columns=["scenario", "method", "status", "error", *TABLE_METRICS]), runs


def _compared(scenario: Scenario, method: str, variant: Scenario | ScenarioError, threads: int | None,
              runs: dict[tuple[str, str], Run]) -> dict[str, Any]:
    """The table's row of ``scenario`` under ``method``; a run that completes is added to ``runs``."""
    row: dict[str, Any] = {"scenario": scenario.name, "method": method}
    if isinstance(variant, ScenarioError):
        return row | {"status": "invalid", "error": str(variant)} | {k: None for k in TABLE_METRICS}
    try:
        run = simulate(variant, threads=threads)
    except Exception as e:  # noqa: BLE001 - a run that fails is a row of the comparison
        return row | {"status": "failed", "error": f"{type(e).__name__}: {e}"} | {k: None for k in TABLE_METRICS}
    cells = metric_cells(run.metrics)
    runs[(scenario.name, method)] = run
    return row | {"status": "ok", "error": None} | {k: cells[k] for k in TABLE_METRICS}


def table(frame: pd.DataFrame) -> Table:
    """The comparison for the console."""
    out = Table(
        title="Shoal: obstacle-avoidance methods compared",
        caption="arrived: AUVs in the safe area; coll: collisions (closer than the required separation or "
        "clearance); last: arrival of the last AUV (s); clr: closest approach to an obstacle surface (m); sep: of "
        "two AUVs (m); path: mean path length (m); effort: Σ‖u‖²dt over the AUVs (m²/s³)",
        box=box.SIMPLE_HEAD,
        padding=(0, 1),
        pad_edge=False,
    )
    for column in ("scenario", "method", "arrived", "coll", "last", "clr", "sep", "path", "effort"):
        if column in ("scenario", "method"):
            out.add_column(column, overflow="fold", min_width=11 if column == "scenario" else 15)
        else:
            out.add_column(column, justify="right", no_wrap=True)
    previous = None
    for row in frame.itertuples(index=False):
        if previous is not None and row.scenario != previous:
            out.add_section()
        name = row.scenario if row.scenario != previous else ""
        if row.status != "ok":
            out.add_row(name, row.method, "[red]failed[/red]" if row.status == "failed" else "n/a", *[""] * 6)
        else:
            out.add_row(
                name,
                row.method,
                f"{int(row.arrived)}/{int(row.n_agents)}",
                f"[red]{int(row.collisions)}[/red]" if row.collisions else "0",
                fmt(row.last_arrival_s, 1),
                fmt(row.min_clearance_m),
                fmt(row.min_separation_m),
                fmt(row.mean_path_length_m, 1),
                fmt(row.total_control_effort_m2_s3, 0),
            )
        previous = row.scenario
    return out


#: What made a comparison folder: {"schema": "shoal.comparison", "version", "files": every file written
#: (a :data:`shoal.files.Manifest`)}; a folder is replaced only if it holds such a record, and what it
#: lists not (the user's own files) is kept.
COMPARISON_RECORD = "comparison.json"
COMPARISON_SCHEMA = "shoal.comparison"


def _written(folder: Path) -> dict[str, Any] | None:
    """The files a comparison wrote into ``folder``, from its record; None if it has no record of one."""
    try:
        record = json.loads((Path(folder) / COMPARISON_RECORD).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    ok = isinstance(record, dict) and record.get("schema") == COMPARISON_SCHEMA and isinstance(record.get("files"), dict)
    return record["files"] if ok else None


def in_the_way(destination: Path) -> str | None:
    """Why a comparison may not be written at ``destination`` (None if it may: absent, empty, or a
    comparison's folder)."""
    destination = Path(destination)
    if os.path.lexists(destination) and (destination.is_symlink() or not destination.is_dir()):
        return "is not a folder"
    if destination.is_dir() and any(destination.iterdir()) and _written(destination) is None:
        return f"holds files and is not a comparison written by Shoal (no {COMPARISON_RECORD} of one)"
    return None


def _foreign(folder: Path) -> list[str]:
    return foreign_entries(folder, _written(folder) or {}, COMPARISON_RECORD)


def write_comparison(destination: Path, frame: pd.DataFrame, loaded: list[Scenario], methods: list[str],
                     runs: dict[tuple[str, str], Run], figures: bool = True, save_runs: bool = False) -> Path:
    """Writes ``table.csv``, one side-by-side figure per scenario and (with ``save_runs``) a run folder per
    scenario and method into ``destination``, atomically, with its record (:data:`COMPARISON_RECORD`).
    A previous comparison there is replaced, keeping every file it did not write; a folder of other
    files is never replaced (FileExistsError)."""
    destination = Path(destination)
    why = in_the_way(destination)
    if why is not None:
        raise FileExistsError(errno.EEXIST, f"{why}: it is never replaced", str(destination))
    with atomic_directory(destination, keep=_foreign) as folder:
        write_text(folder / "table.csv", frame.to_csv(index=False))
        for scenario in loaded:
            done = [(m, runs[(scenario.name, m)]) for m in methods if (scenario.name, m) in runs]
            if figures and done:
                figure = side_by_side_figure([r for _, r in done], titles=[f"{scenario.name}: {m}" for m, _ in done])
                save_figure(figure, folder / scenario.name)
            if save_runs:
                for method, r in done:
                    write_run(r, folder / scenario.name / method)  # the figure is the side-by-side one
        record = {"schema": COMPARISON_SCHEMA, "version": 1, "files": manifest_of(folder, exclude=(COMPARISON_RECORD,))}
        write_text(folder / COMPARISON_RECORD, json.dumps(record, indent=2) + "\n")
    return destination
