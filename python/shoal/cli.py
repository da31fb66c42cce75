"""The ``shoal`` command line.

Exit codes: 0 success, 1 a run failed, 2 bad input (nothing is written).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import tomllib
from pathlib import Path

from rich.console import Console
from rich.table import Table
from rich.text import Text

from shoal.errors import ScenarioError
from shoal.scenario import Scenario, builtin_names

RUN_FAILED = 1
BAD_INPUT = 2


def _fmt(x: float | None, digits: int = 2) -> str:
    return "—" if x is None else f"{x:.{digits}f}"


def summary_table(runs) -> Table:
    table = Table(title="Shoal runs")
    table.add_column("scenario", no_wrap=True)
    for column in ("AUVs", "arrived", "last in (s)", "clearance (m)", "separation (m)", "groups"):
        table.add_column(column, justify="right", max_width=11)
    table.caption = "clearance, separation: minima over the run; groups: most proximity-graph components at once"
    for run in runs:
        m = run.metrics
        table.add_row(
            run.name,
            str(m["n_agents"]),
            f"{m['arrived']}/{m['n_agents']}",
            _fmt(m["last_arrival_s"]),
            _fmt(m["min_clearance_m"]),
            _fmt(m["min_separation_m"]),
            str(m["max_components"]),
        )
    return table


def _load_for_run(source: str, args: argparse.Namespace) -> Scenario:
    """A scenario to run; for the `swarm` family, built from --n, --obstacles and --seed; then --set."""
    family = (args.n, args.obstacles, args.seed)
    if source == "swarm":
        from shoal.swarm import DEFAULT_AGENTS, DEFAULT_OBSTACLES, swarm_scenario

        n, obstacles, seed = args.n or DEFAULT_AGENTS, args.obstacles, args.seed or 0
        scenario = swarm_scenario(n, DEFAULT_OBSTACLES if obstacles is None else obstacles, seed)
    elif any(v is not None for v in family):
        raise ScenarioError(source, None, None, "--n, --obstacles and --seed apply to the swarm family only")
    else:
        scenario = Scenario.load(source)
    if not args.set:
        return scenario
    changes = {}
    for item in args.set:
        key, _, text = item.partition("=")
        try:
            changes[key] = tomllib.loads(f"value = {text}")["value"]
        except tomllib.TOMLDecodeError:
            raise ScenarioError(source, key, text, "--set takes KEY=VALUE with a TOML value, e.g. integrator.dt=0.01")
    try:
        return scenario.with_changes(**changes)
    except KeyError as e:
        raise ScenarioError(source, e.args[0], changes[e.args[0]], "no such key in the scenario") from None


def cmd_run(args: argparse.Namespace, console: Console) -> int:
    from shoal.io import stream_run
    from shoal.plot import save_figure, side_by_side_figure

    scenarios = [_load_for_run(s, args) for s in args.scenarios]  # every input checked before anything runs
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise ScenarioError(" ".join(args.scenarios), "name", names, "two scenarios share a name; run folders would clash")
    out = Path(args.out)
    runs = []
    for scenario in scenarios:
        with console.status(f"running {scenario.name} ({scenario.n_agents} AUVs, {scenario.integrator.steps} steps)"):
            folder = out / scenario.name
            run = stream_run(scenario, folder, threads=args.threads, fields=tuple(args.fields), figures=not args.no_figures)
        console.print(f"[green]wrote[/green] {folder}")
        runs.append(run)
    if len(runs) > 1 and not args.no_figures:
        figure = side_by_side_figure(runs, titles=names)
        for path in save_figure(figure, out / ("compare-" + "-vs-".join(names))):
            console.print(f"[green]wrote[/green] {path}")
    console.print(summary_table(runs))
    return 0


def cmd_scenarios(args: argparse.Namespace, console: Console) -> int:
    table = Table(title="Built-in scenarios")
    table.add_column("name")
    table.add_column("AUVs", justify="right")
    table.add_column("description")
    for name in builtin_names():
        scenario = Scenario.load(name)
        table.add_row(name, str(scenario.n_agents), scenario.description)
    console.print(table)
    return 0


def cmd_validate(args: argparse.Namespace, console: Console) -> int:
    for source in args.files:
        scenario = Scenario.load(source)
        console.print(f"[green]ok[/green] {source}: '{scenario.name}', {scenario.n_agents} AUVs, "
                      f"{len(scenario.obstacles)} obstacles, {scenario.integrator.steps} steps")
    return 0


def cmd_show(args: argparse.Namespace, console: Console) -> int:
    sys.stdout.write(Scenario.load(args.scenario).to_toml())
    return 0


# Commands that live in their own modules: each module has HELP, add_arguments(parser) and
# run(args, console) -> exit code.
COMMAND_MODULES: dict[str, str] = {
    "animate": "shoal.animate",
    "view": "shoal.view",
    "bench": "shoal.bench",
    "sweep": "shoal.sweep",
    "compare": "shoal.compare",
}


def _module_command(module_name: str):
    def run(args: argparse.Namespace, console: Console) -> int:
        return importlib.import_module(module_name).run(args, console)

    return run


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="shoal", description="Plan and simulate swarms of AUVs.")
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run scenarios and write a run folder for each")
    run.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="built-in name or TOML file")
    run.add_argument("--out", default="runs", help="output folder (default: runs)")
    run.add_argument("--threads", type=int, default=None, help="engine threads (default: all cores)")
    run.add_argument("--no-figures", action="store_true", help="skip the PNG/SVG figures")
    run.add_argument("--n", type=int, default=None, help="swarm family: number of AUVs (default 100)")
    run.add_argument("--obstacles", type=int, default=None, help="swarm family: number of obstacles (default 20)")
    run.add_argument("--seed", type=int, default=None, help="swarm family: seed of the random layout (default 0)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="change a scenario value, e.g. --set integrator.duration=60 --set 'obstacles[0].radius=8'")
    run.add_argument(
        "--fields", nargs="+", choices=["positions", "velocities", "controls"],
        default=["positions", "velocities", "controls"], help="what the trajectory records (default: all)",
    )
    run.set_defaults(func=cmd_run)
    sc = sub.add_parser("scenarios", help="list the built-in scenarios")
    sc.set_defaults(func=cmd_scenarios)
    va = sub.add_parser("validate", help="check scenario files without running them")
    va.add_argument("files", nargs="+", metavar="FILE")
    va.set_defaults(func=cmd_validate)
    sh = sub.add_parser("show", help="print a scenario, fully resolved, as TOML")
    sh.add_argument("scenario", metavar="SCENARIO")
    sh.set_defaults(func=cmd_show)
    for name, module_name in COMMAND_MODULES.items():
        module = importlib.import_module(module_name)
        command = sub.add_parser(name, help=module.HELP)
        module.add_arguments(command)
        command.set_defaults(func=_module_command(module_name))
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    # Lines are never wrapped at the console's width, so paths, files and keys stay whole in logs.
    console = Console(soft_wrap=True)
    err = Console(stderr=True, soft_wrap=True)
    try:
        return args.func(args, console)
    except ScenarioError as e:
        err.print(Text("error: ", style="bold red") + Text(str(e)), highlight=False)
        return BAD_INPUT
    except OSError as e:
        err.print(Text("error: ", style="bold red") + Text(f"could not write the output: {e}"))
        return RUN_FAILED
    except KeyboardInterrupt:
        err.print("interrupted")
        return 130


if __name__ == "__main__":
    sys.exit(main())
