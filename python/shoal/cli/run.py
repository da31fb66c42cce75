"""``shoal run``: scenarios run, a run folder written for each."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from shoal.cli.arguments import check_output_folder, count, number
from shoal.cli.output import note_shadowed
from shoal.errors import ScenarioError

if TYPE_CHECKING:
    from rich.console import Console
    from rich.table import Table

    from shoal.running.run import Run
    from shoal.spec.scenario import Scenario


def summary_table(runs: list[Run]) -> Table:
    from rich.table import Table
    from rich.text import Text

    from shoal.seeing.style import fmt

    table = Table(title="Shoal runs")
    table.add_column("scenario", no_wrap=True)
    for column in ("outcome", "AUVs", "arrived", "collisions", "last in (s)", "clearance (m)", "separation (m)"):
        table.add_column(column, justify="right", max_width=None if column == "arrived" else 11)
    table.caption = ("arrived: AUVs that came into their safe area, and how many are in it at the end where fewer "
                     "are (a run succeeds only with every AUV in then); collisions: AUVs closer than the required "
                     "separation, or to an obstacle than the required clearance; clearance, separation: minima "
                     "over the run")
    drifting = any("navigation_error_mean_m" in run.metrics for run in runs)
    if drifting:
        table.add_column("nav. error (m)", justify="right", max_width=11)
        table.caption += "; nav. error: the mean error of the AUVs' position estimates"
    for run in runs:
        m = run.metrics
        if "diverged" in m:  # no measure of a diverged run is shown as if it meant something
            d = m["diverged"]
            table.add_row(Text(run.name), Text("diverged", style="bold red"), str(m["n_agents"]),
                          Text(f"at step {d['step']} (AUV {d['auv']})", style="bold red"), "—", "—", "—", "—")
            continue
        outcome = m.get("outcome", "")
        table.add_row(
            Text(run.name),
            Text(outcome, style="green" if outcome == "success" else "bold red"),
            str(m["n_agents"]),
            f"{m['arrived']}/{m['n_agents']}" + ("" if m.get("in_at_end", m["arrived"]) == m["arrived"]
                                                  else f", [red]{m['in_at_end']} in at end[/red]"),
            f"[red]{m['collisions']}[/red]" if m["collisions"] else "0",
            fmt(m["last_arrival_s"]),
            fmt(m["min_clearance_m"]),
            fmt(m["min_separation_m"]),
            *([fmt(m.get("navigation_error_mean_m"))] if drifting else []),
        )
    return table


def stall_lines(runs: list[Run]) -> list[str]:
    """One line per stall that lasted to the end of a run (which AUVs, where, since when, why), and one per
    AUV out of its safe area at the end whose stalls had ended (how long it was held in all, and by what)."""
    lines = []
    for run in runs:
        events = run.metrics.get("stall_events", [])
        held_at_end = set()
        for e in events:
            if e["ended_s"] is not None:
                continue
            auvs = e["auvs"]
            held_at_end.update(auvs)
            listed = ", ".join(map(str, auvs[:8])) + (", …" if len(auvs) > 8 else "")
            who = f"AUV {auvs[0]}" if len(auvs) == 1 else f"{len(auvs)} AUVs ({listed})"
            lines.append(f"{run.name}: {who} stalled since t = {e['since_s']:.0f} s at ({_at(e)}) m, {e['cause']}; "
                         f"recovery: {e['recovery']}")
        for i in sorted(_out_at_end(run.metrics) - held_at_end):
            spells = [e for e in events if i in e["auvs"]]
            if not spells:
                continue
            longest = max(spells, key=lambda e: e["ended_s"] - e["since_s"])
            held = sum(e["ended_s"] - e["since_s"] for e in spells)
            lines.append(f"{run.name}: AUV {i}, not in at the end, was stalled {held:.0f} s in all "
                         f"({len(spells)} time{'s' if len(spells) > 1 else ''}), longest from t = {longest['since_s']:.0f} "
                         f"to {longest['ended_s']:.0f} s at ({_at(longest)}) m, {longest['cause']}; recovery: "
                         f"{longest['recovery']}")
    return lines


def _at(event: dict) -> str:
    return ", ".join(f"{x:.1f}" for x in event["position_m"])


def _out_at_end(metrics: dict) -> set[int]:
    """The AUVs not in their safe areas as the run ended: those that never arrived and those pushed out."""
    never = {i for i, t in enumerate(metrics.get("arrival_time_s", [])) if t is None}
    return never | set(metrics.get("pushed_out", []))


def formation_lines(runs: list[Run]) -> list[str]:
    """Why a formation's run did not succeed where it did not collide: its route unfinished when the run
    ended (with the time the route takes), or its survey short of the coverage a success asks."""
    from shoal.running.metrics import COVERAGE_REQUIRED

    lines = []
    for run in runs:
        m = run.metrics
        if "formation_finished" not in m or m["outcome"] in ("success", "collision") or "diverged" in m:
            continue
        if not m["formation_finished"]:
            length, speed = run.scenario.formation_route()
            lines.append(f"{run.name}: the formation's route was not finished when the run ended at "
                         f"{m['duration_s']:.0f} s (integrator.duration); the route is about {length:.0f} m, "
                         f"{length / speed:.0f} s at its {speed:.2f} m/s, and Shoal derives "
                         f"{run.scenario.formation_time():.0f} s for it when integrator.duration is left out")
        elif (covered := m.get("coverage_fraction")) is not None and covered < COVERAGE_REQUIRED:
            lines.append(f"{run.name}: the survey saw {covered:.1%} of its area, short of the "
                         f"{COVERAGE_REQUIRED:.0%} a success asks ({m['gaps']} gaps, the largest "
                         f"{m['largest_gap_m2']:.0f} m²)")
    return lines


def _or(value, default):
    return default if value is None else value


def load_for_run(source: str, args: argparse.Namespace) -> Scenario:
    """A scenario to run; for the `swarm` family, built from --n, --obstacles and --seed; for the `maze`
    family, from --seed, --size and --n; then --set."""
    import tomllib

    from shoal.spec.limits import MAX_INTEGER
    from shoal.spec.maze import DEFAULT_AGENTS as MAZE_AGENTS
    from shoal.spec.maze import DEFAULT_SIZE, maze_scenario
    from shoal.spec.scenario import Scenario
    from shoal.spec.swarm import DEFAULT_AGENTS, DEFAULT_OBSTACLES, swarm_scenario

    if source == "swarm" and args.size is None:
        try:
            scenario = swarm_scenario(_or(args.n, DEFAULT_AGENTS), _or(args.obstacles, DEFAULT_OBSTACLES), _or(args.seed, 0),
                                      filtered=not args.no_filter, guided=not args.no_guidance)
        except ValueError as e:
            raise ScenarioError(source, "--n", args.n, str(e)) from None
    elif source == "maze" and args.obstacles is None:
        try:
            scenario = maze_scenario(_or(args.seed, 0), _or(args.size, DEFAULT_SIZE), n=_or(args.n, MAZE_AGENTS))
        except ValueError as e:
            raise ScenarioError(source, "--size" if args.size is not None else "--n", _or(args.size, args.n), str(e)) from None
    elif any(v is not None for v in (args.n, args.obstacles, args.seed, args.size)) or args.no_filter or args.no_guidance:
        raise ScenarioError(source, None, None, "--n and --seed apply to the swarm and maze families only, --obstacles, "
                            "--no-filter and --no-guidance to swarm, --size to maze")
    else:
        scenario = Scenario.load(source)
    if not args.set:
        return scenario
    changes = {}
    for item in args.set:
        key, equals, text = item.partition("=")
        key = key.strip()
        if not equals or not key:
            raise ScenarioError("command line", "--set", item, "takes KEY=VALUE, e.g. --set integrator.dt=0.01")
        try:
            changes[key] = tomllib.loads(f"value = {text}")["value"]
        except (tomllib.TOMLDecodeError, RecursionError):
            raise ScenarioError("command line", f"--set {key}", text,
                                "takes KEY=VALUE with one TOML value, e.g. integrator.dt=0.01 or 'target.position=[1.0, 2.0]'") from None
        except ValueError:  # an integer literal longer than Python converts
            raise ScenarioError("command line", f"--set {key}", f"an integer of {sum(c.isdigit() for c in text):,} digits",
                                f"is beyond the largest whole number Shoal takes (±{MAX_INTEGER})") from None
    return scenario.with_changes(**changes)


def run_source(source: str, args: argparse.Namespace) -> str:
    """What a run is run from, as its run folder records it (:func:`shoal.running.folder.run_folder`):
    the built-in or the file (its absolute path), the family's options and every --set."""
    from shoal.spec.scenario import BUILTIN_DIR
    from shoal.spec.source import builtin_path

    what = f"built-in {source}" if builtin_path(source, BUILTIN_DIR) is not None else f"file {Path(source).resolve()}"
    options = [f"--{name} {getattr(args, name)}" for name in ("n", "obstacles", "seed", "size") if getattr(args, name) is not None]
    return " ".join([what, *options, *(f"--set {item}" for item in args.set)])


def run(args: argparse.Namespace, console: Console) -> int:
    from rich.markup import escape

    from shoal.cli.durations import scaled
    from shoal.errors import RunDiverged
    from shoal.running.driver import check_reachable
    from shoal.running.folder import ANOTHER_RUN, RUN_OUTPUTS, foreign_files, run_folder, stream_run
    from shoal.seeing.figures import RUN_FIGURES, save_figure, save_run_figures, side_by_side_figure

    check_output_folder(args.out, "--out")
    note_shadowed(args.scenarios)
    scenarios = [scaled(load_for_run(s, args)) for s in args.scenarios]  # every input checked before anything runs
    for scenario, given in zip(scenarios, args.scenarios):
        try:
            check_reachable(scenario)  # a start with no way is bad input too: nothing flies, nothing is written
        except ScenarioError as e:  # said of the scenario's name: the file the user gave is named instead
            raise ScenarioError(given, e.key, e.value, e.reason, e.suggestion) from None
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise ScenarioError(" ".join(args.scenarios), "name", names, "two scenarios share a name; run folders would clash")
    out = Path(args.out)
    sources = [run_source(s, args) for s in args.scenarios]
    writes = RUN_OUTPUTS + (() if args.no_figures else RUN_FIGURES)
    places = [run_folder(out, scenario.name, source, args.overwrite, writes) for scenario, source in zip(scenarios, sources)]
    runs, diverged = [], []
    for scenario, source, (folder, why) in zip(scenarios, sources, places):
        if why is not None:
            console.print(f"{escape(str(out / scenario.name))} {escape(why)}: kept; this run goes to {escape(str(folder))}"
                          + (" (--overwrite replaces it)" if why == ANOTHER_RUN else ""), highlight=False)
        kept = foreign_files(folder)
        try:  # the driver shows the run's progress
            run = stream_run(scenario, folder, threads=args.threads, fields=tuple(args.fields),
                             extras=None if args.no_figures else save_run_figures, source=source, writes=writes)
            note = ""
        except RunDiverged as e:  # written, with what was recorded until the engine stopped it
            if e.run is None:
                raise
            diverged.append(e)
            run, note = e.run, " [red](diverged)[/red]"
        console.print(f"[green]wrote[/green] {escape(str(folder))}{note}", highlight=False)
        if kept:
            console.print(f"  kept {len(kept)} file(s) the previous run did not write: "
                          f"{escape(', '.join(kept[:5]))}{', …' if len(kept) > 5 else ''}", highlight=False)
        runs.append(run)
    if len(runs) > 1 and not args.no_figures:
        figure = side_by_side_figure(runs, titles=names)
        for path in save_figure(figure, out / ("compare-" + "-vs-".join(names))):
            console.print(f"[green]wrote[/green] {path}")
    console.print(summary_table(runs))
    for line in stall_lines(runs):
        console.print(f"[red]stalled[/red] {escape(line)}", highlight=False)
    for line in formation_lines(runs):
        console.print(f"[red]unfinished[/red] {escape(line)}", highlight=False)
    if diverged:
        raise diverged[0]
    return 0


def add_run_arguments(run: argparse.ArgumentParser) -> None:
    from shoal.running.folder import FIELDS
    from shoal.spec.limits import MAX_AGENTS, MAX_INTEGER, MAX_MAGNITUDE, MAX_OBSTACLES, MAX_THREADS

    run.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="built-in name or TOML file")
    run.add_argument("--out", default="runs", help="output folder (default: runs)")
    run.add_argument("--threads", type=count(1, MAX_THREADS), default=None,
                     help=f"engine threads, 1 to {MAX_THREADS} (default: all cores; the result is the same for any)")
    run.add_argument("--overwrite", action="store_true",
                     help="replace <out>/<name> even if it holds a run of another scenario or source")
    run.add_argument("--no-figures", action="store_true", help="skip the PNG/SVG figures")
    run.add_argument("--n", type=count(1, MAX_AGENTS), default=None, help="swarm and maze families: number of AUVs (default 100, 4)")
    run.add_argument("--obstacles", type=count(0, MAX_OBSTACLES), default=None, help="swarm family: number of obstacles (default 20)")
    run.add_argument("--seed", type=count(0, MAX_INTEGER), default=None,
                     help="swarm and maze families: seed of the random layout, ≥ 0 (default 0)")
    run.add_argument("--no-filter", action="store_true", help="swarm family: without the safety filter")
    run.add_argument("--no-guidance", action="store_true", help="swarm family: without global guidance")
    run.add_argument("--size", type=number(float, 1e-3, MAX_MAGNITUDE), default=None, help="maze family: side of the maze in m (default 240)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="change a scenario value, e.g. --set integrator.duration=60 --set 'obstacles[0].radius=8'")
    run.add_argument("--fields", nargs="+", choices=list(FIELDS), default=list(FIELDS),
                     help="what the trajectory records (default: all)")


COMMANDS = {"run": ("run scenarios and write a run folder for each", add_run_arguments, run)}
