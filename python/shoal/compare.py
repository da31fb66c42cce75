"""``shoal compare``: the same scenarios under several obstacle-avoidance methods, side by side.

Each scenario is run once per method (see :mod:`shoal.methods`: the paper's exponential APF with and
without velocity repulsion, Khatib's APF, Ge–Cui and Olfati-Saber's β-agents; the alternatives'
parameters are Shoal's choices, in ``methods.toml``). The command writes ``<out>/methods-<scenarios>/``,
atomically: ``table.csv`` (one row per scenario and method; distances in m, times in s) and, per
scenario, ``<scenario>.png`` and ``.svg`` with one tracks panel per method; with ``--save-runs`` also a
run folder per scenario and method (``<scenario>/<method>/``, see :mod:`shoal.io`; without figures).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from shoal.errors import ScenarioError

if TYPE_CHECKING:
    import argparse

    import pandas as pd
    from rich.console import Console

    from shoal.run import Run
    from shoal.scenario import Scenario

HELP = "run scenarios under several obstacle-avoidance methods and compare them side by side"

#: Columns of ``table.csv`` taken from the run's metrics (see shoal.sweep.METRIC_COLUMNS for units).
TABLE_METRICS = [
    "n_agents", "arrived", "all_arrived", "last_arrival_s", "mean_arrival_s", "min_clearance_m", "min_separation_m",
    "max_components", "mean_path_length_m", "total_control_effort_m2_s3",
]


def _methods(names: list[str] | None) -> list[str]:
    from shoal.methods import check_method, method_names

    names = list(names) if names else method_names()
    for name in names:
        check_method(name, "command line", "--methods")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ScenarioError("command line", "--methods", repeated, "named twice")
    return names


def prepare(scenarios: list[str | Scenario], methods: list[str] | None = None) -> tuple[list[Scenario], list[str], list[list[Scenario]]]:
    """Loads and checks everything before anything runs: the scenarios, the methods, and each scenario
    under each method. Returns (scenarios, methods, variants[scenario][method])."""
    from shoal.methods import apply_method
    from shoal.scenario import Scenario

    loaded = [s if isinstance(s, Scenario) else Scenario.load(s) for s in scenarios]
    names = [s.name for s in loaded]
    if len(set(names)) != len(names):
        raise ScenarioError(" ".join(map(str, scenarios)), "name", names, "two scenarios share a name; their figures would clash")
    methods = _methods(methods)
    return loaded, methods, [[apply_method(s, m) for m in methods] for s in loaded]


def compare(
    scenarios: list[str | Scenario], methods: list[str] | None = None, threads: int | None = None
) -> tuple[pd.DataFrame, dict[tuple[str, str], Run]]:
    """Runs every scenario under every method. Returns the table (one row per scenario and method, in
    that order) and the runs that completed, by (scenario name, method)."""
    import pandas as pd

    from shoal.sweep import checked_simulate, metric_cells

    loaded, methods, variants = prepare(scenarios, methods)
    rows, runs = [], {}
    for scenario, row_variants in zip(loaded, variants):
        for method, variant in zip(methods, row_variants):
            row: dict[str, Any] = {"scenario": scenario.name, "method": method}
            try:
                run = checked_simulate(variant, threads=threads)
            except Exception as e:  # noqa: BLE001 - a run that fails is a row of the comparison
                row |= {"status": "failed", "error": f"{type(e).__name__}: {e}"} | {k: None for k in TABLE_METRICS}
            else:
                cells = metric_cells(run.metrics)
                row |= {"status": "ok", "error": None} | {k: cells[k] for k in TABLE_METRICS}
                runs[(scenario.name, method)] = run
            rows.append(row)
    return pd.DataFrame(rows, columns=["scenario", "method", "status", "error", *TABLE_METRICS]), runs


def _fmt(x: Any, digits: int = 2) -> str:
    import math

    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return f"{x:.{digits}f}"


def table(frame: pd.DataFrame):
    from rich import box
    from rich.table import Table

    out = Table(
        title="Shoal: obstacle-avoidance methods compared",
        caption="arrived: AUVs in the safe area; last: arrival of the last AUV (s); clr: closest approach "
        "to an obstacle surface (m); sep: of two AUVs (m); path: mean path length (m); "
        "effort: Σ‖u‖²dt over the AUVs (m²/s³)",
        box=box.SIMPLE_HEAD,
        padding=(0, 1),
        pad_edge=False,
    )
    for column in ("scenario", "method", "arrived", "last", "clr", "sep", "path", "effort"):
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
            out.add_row(name, row.method, "[red]failed[/red]", *[""] * 5)
        else:
            out.add_row(
                name,
                row.method,
                f"{int(row.arrived)}/{int(row.n_agents)}",
                _fmt(row.last_arrival_s, 1),
                _fmt(row.min_clearance_m),
                _fmt(row.min_separation_m),
                _fmt(row.mean_path_length_m, 1),
                _fmt(row.total_control_effort_m2_s3, 0),
            )
        previous = row.scenario
    return out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from shoal.methods import method_names

    parser.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="built-in name or TOML file")
    parser.add_argument("--methods", nargs="+", metavar="METHOD",
                        help=f"methods to compare (default: all): {', '.join(method_names())}")
    parser.add_argument("--out", default="runs", metavar="DIR",
                        help="output folder (default: runs); writes DIR/methods-<scenarios>/")
    parser.add_argument("--threads", type=int, default=None, help="engine threads (default: all cores)")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG/SVG figures")
    parser.add_argument("--save-runs", action="store_true", help="also write a run folder (without figures) per scenario and method")


def run(args: argparse.Namespace, console: Console) -> int:
    from shoal.atomic import atomic_directory, write_text
    from shoal.io import save_run
    from shoal.plot import save_figure, side_by_side_figure

    if args.threads is not None and args.threads < 1:
        raise ScenarioError("command line", "--threads", args.threads, "must be ≥ 1")
    loaded, methods, _ = prepare(args.scenarios, args.methods)  # every input checked before anything runs
    with console.status(f"running {len(loaded)} scenarios × {len(methods)} methods"):
        frame, runs = compare(loaded, methods, threads=args.threads)
    destination = Path(args.out) / ("methods-" + "-".join(s.name for s in loaded))
    with atomic_directory(destination) as folder:
        write_text(folder / "table.csv", frame.to_csv(index=False))
        for scenario in loaded:
            done = [(m, runs[(scenario.name, m)]) for m in methods if (scenario.name, m) in runs]
            if not args.no_figures and done:
                figure = side_by_side_figure([r for _, r in done], titles=[f"{scenario.name}: {m}" for m, _ in done])
                save_figure(figure, folder / scenario.name)
            if args.save_runs:
                for method, r in done:
                    save_run(r, folder / scenario.name / method, figures=False)  # the figure is the side-by-side one
    console.print(table(frame))
    console.print(f"[green]wrote[/green] {destination}")
    failed = frame[frame["status"] != "ok"]
    for row in failed.itertuples(index=False):
        console.print(f"[red]failed[/red] {row.scenario} under {row.method}: {row.error}", soft_wrap=True, highlight=False)
    return 1 if len(failed) else 0
