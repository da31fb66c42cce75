"""Engine speed from 10 to 10^6 agents, side by side with two NumPy baselines (``shoal bench``).

For each N it runs the `swarm` family (the paper's full control law, ~8 neighbours per agent, 200
obstacles by default) in a child process, so that each N's peak memory is its own, and prints
agent-steps per second, time per step, the cost of the same steps with the safety filter on (a ratio
timed side by side), neighbours per agent, peak RSS and (in `--json`) how many
steps searched the neighbour candidates anew (`neighbour_rebuilds`). Each timed run starts from
the initial state and lasts 100 steps, 2 s of simulated time (10 steps at 10^6 agents; the best of
several runs is kept), so the engine and
the baselines are timed on the same swarm; the engine's time includes its per-step metrics. In the same run it times
two NumPy implementations of the same law as a researcher would write them
(:mod:`shoal.studies.baselines`): dense O(N²) pairs up to N = 10^4, and SciPy cKDTree pairs; and the
latency of
:class:`shoal.Controller` for 10 AUVs called from Python. It saves a log-log plot of the cost per
agent-step against N.

With ``c_reference`` (``shoal bench --c-reference PATH``), a hand-written C implementation of the hot loop
where one is installed, run as ``PATH bench N SECONDS REPS`` on as many OpenMP threads as the engine has
and printing a JSON line with ``median_agent_steps_per_s``, is timed right after the engine at each N, and
each row gets its figure and the engine's ratio to it (``ratio_vs_c_reference``).
"""

from __future__ import annotations

import json
import math
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from shoal._core import Simulation
from shoal.progress import task
from shoal.running.controller import Controller
from shoal.seeing.figures import save_figure
from shoal.spec.scenario import Scenario
from shoal.spec.swarm import swarm_scenario
from shoal.studies import baselines

SIZES = [10, 100, 1_000, 10_000, 100_000, 1_000_000]
DENSE_MAX = 10_000
#: Interaction range (m) of the benchmark's formation term: 1.8·d, for ~8 neighbours per agent (the
#: paper's r = 1.2·d leaves at most 6 in a relaxed lattice).
BENCH_RANGE = 12.6


def engine_steps(n: int) -> int:
    """Steps of one timed run from the initial state: 100 (2 s of simulated time), 10 from 10^6 agents;
    short enough that the swarm is still the one the baselines are timed on."""
    return 100 if n < 1_000_000 else 10


def engine_repeats(n: int) -> int:
    """Timed runs per N (the best is kept, as for the baselines' steps): about 4·10^6 agent-steps in
    all, 3 to 20 runs."""
    return int(max(3, min(20, 4_000_000 // (n * engine_steps(n)))))


def bench_scenario(n: int, obstacles: int, seed: int = 0, filtered: bool = False):
    """The `swarm` family with the benchmark's interaction range, without guidance; with the safety
    filter if ``filtered``."""
    scenario = swarm_scenario(n, obstacles, seed=seed, filtered=filtered, guided=False)
    return scenario.with_changes(**{"controller.terms[0].r": BENCH_RANGE})


def _world(n: int, obstacles: int):
    scenario = bench_scenario(n, obstacles)
    q, p = scenario.initial_state()
    return scenario, q, p


def measure_engine(n: int, obstacles: int, threads: int | None, with_filter: bool = True) -> dict[str, Any]:
    """Times the engine on this process (call it in a fresh process for a clean peak RSS); with
    ``with_filter``, also the same swarm with the safety filter, each repeat timing one run of each in
    turn, so the filter's cost is a ratio measured side by side."""
    scenario, q, p = _world(n, obstacles)
    steps, world = engine_steps(n), scenario.compiled
    filtered = bench_scenario(n, obstacles, filtered=True).compiled if with_filter else None
    for w in filter(None, (world, filtered)):
        Simulation(w, q, p).advance(1, 1, threads)  # warm-up: the thread pool, the allocator
    seconds = filtered_seconds = math.inf
    ratios = []
    for _ in range(engine_repeats(n)):
        sim = Simulation(world, q, p)
        neighbours_start = sim.neighbour_pairs / n
        start = time.perf_counter()
        sim.advance(steps, steps, threads)
        elapsed = time.perf_counter() - start
        seconds = min(seconds, elapsed)
        neighbours_end = sim.neighbour_pairs / n
        rebuilds = sim.neighbour_rebuilds
        if filtered is not None:
            start = time.perf_counter()
            Simulation(filtered, q, p).advance(steps, steps, threads)
            filtered_elapsed = time.perf_counter() - start
            filtered_seconds = min(filtered_seconds, filtered_elapsed)
            ratios.append(filtered_elapsed / elapsed)
    # The filter's cost: the median of each repeat's ratio, its two runs side by side under one load.
    with_filter_row = {"filter_step_ms": 1e3 * filtered_seconds / steps,
                       "filter_cost": statistics.median(ratios)} if filtered is not None else {}
    return with_filter_row | {
        "n": n,
        "steps": steps,
        "obstacles": obstacles,
        "seconds": seconds,
        "step_ms": 1e3 * seconds / steps,
        "agent_steps_per_s": n * steps / seconds,
        "ns_per_agent_step": 1e9 * seconds / (n * steps),
        "neighbours_per_agent": (neighbours_start + neighbours_end) / 2,
        "neighbours_per_agent_start_end": [neighbours_start, neighbours_end],
        "neighbour_rebuilds": rebuilds,
        "peak_rss_mb": peak_rss_mb(),
    }


def peak_rss_mb() -> float:
    """This process's peak resident memory (MB). VmHWM belongs to the process's own address space;
    ru_maxrss would also count what the parent held when it forked this process."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def measure_engine_in_child(n: int, obstacles: int, threads: int | None, with_filter: bool = True) -> dict[str, Any]:
    code = ("import json, sys; from shoal.studies.bench import measure_engine; "
            "print(json.dumps(measure_engine(*json.loads(sys.argv[1]))))")
    out = subprocess.run(
        [sys.executable, "-c", code, json.dumps([n, obstacles, threads, with_filter])], check=True,
        capture_output=True, text=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


# ---- the NumPy baselines ------------------------------------------------------------------------------


def time_baseline(control, n: int, obstacles: int) -> float:
    """Seconds per step of a NumPy baseline ``control`` (see :mod:`shoal.studies.baselines`): the best of
    up to 10 steps from the same initial state as the engine's runs."""
    scenario, q, p = _world(n, obstacles)
    world = scenario.world()
    steps = max(1, min(10, 100_000 // n))
    best = math.inf
    for _ in range(steps):
        start = time.perf_counter()
        q, p = baselines.step(control, q, p, world)
        best = min(best, time.perf_counter() - start)
    return best


def controller_latency_us(calls: int = 5000) -> float:
    """Median latency (µs) of one `Controller.control` call for the paper's 10 AUVs, from Python."""
    scenario = Scenario.load("paper")
    controller = Controller(scenario)
    q, p = scenario.initial_state()
    samples = []
    for _ in range(calls):
        start = time.perf_counter_ns()
        controller.control(q, p)
        samples.append(time.perf_counter_ns() - start)
    return float(np.median(samples)) / 1e3


def plot(rows: list[dict[str, Any]], path: Path) -> list[Path]:
    fig = Figure(figsize=(6.4, 4.4), layout="constrained")
    ax = fig.add_subplot()
    n = [r["n"] for r in rows]
    ax.loglog(n, [r["ns_per_agent_step"] for r in rows], "o-", label="Shoal engine")
    for key, label in (("dense_ns_per_agent_step", "NumPy dense pairs"), ("kdtree_ns_per_agent_step", "NumPy + cKDTree")):
        points = [(r["n"], r[key]) for r in rows if r.get(key)]
        if points:
            ax.loglog(*zip(*points), "s--", label=label)
    ax.set_xlabel("agents N")
    ax.set_ylabel("cost per agent-step (ns)")
    ax.set_title("Paper's control law, ~8 neighbours per agent")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return save_figure(fig, path)


def c_reference_rate(path: str, n: int, threads: int | None) -> float:
    """Median agent-steps/s of the C reference at ``path`` for N = ``n`` (at least 1 s per measurement,
    best of 3 repetitions, as many threads as the engine's)."""
    env = {**os.environ, "OMP_NUM_THREADS": str(threads or os.cpu_count() or 1)}
    out = subprocess.run([path, "bench", str(n), "1", "3"], capture_output=True, text=True, env=env, check=True)
    return float(json.loads(out.stdout.strip().splitlines()[-1])["median_agent_steps_per_s"])


def measure(sizes: list[int], obstacles: int, threads: int | None, with_baselines: bool = True,
            with_filter: bool = True, c_reference: str | None = None):
    """One row per N (see :func:`measure_engine`), with the baselines' cost per agent-step and the
    engine's speed-up over each, and, with ``c_reference``, the C reference's speed and the engine's
    ratio to it, measured side by side; yields each row when it is measured."""
    # The bar counts the engine's timed agent-steps, which grow with N as the whole measure's time does.
    work = {n: n * engine_steps(n) * engine_repeats(n) for n in sizes}
    with task("bench", sum(work.values()), "agent-steps") as bar:
        for n in sizes:
            bar.describe(f"bench N = {n:,}")
            row = measure_engine_in_child(n, obstacles, threads, with_filter)
            if c_reference is not None:
                row["c_reference_agent_steps_per_s"] = c_reference_rate(c_reference, n, threads)
                row["ratio_vs_c_reference"] = row["agent_steps_per_s"] / row["c_reference_agent_steps_per_s"]
            if with_baselines:
                if n <= DENSE_MAX:
                    row["dense_ns_per_agent_step"] = 1e9 * time_baseline(baselines.dense_control, n, obstacles) / n
                    row["speedup_vs_dense"] = row["dense_ns_per_agent_step"] / row["ns_per_agent_step"]
                row["kdtree_ns_per_agent_step"] = 1e9 * time_baseline(baselines.kdtree_control, n, obstacles) / n
                row["speedup_vs_kdtree"] = row["kdtree_ns_per_agent_step"] / row["ns_per_agent_step"]
            bar.advance(work[n])
            yield row
