"""`shoal bench`: engine speed from 10 to 10^6 agents, side by side with two NumPy baselines.

For each N it runs the `swarm` family (the paper's full control law, ~8 neighbours per agent, 200
obstacles by default) in a child process, so that each N's peak memory is its own, and prints
agent-steps per second, time per step, neighbours per agent, peak RSS and (in `--json`) how many
steps searched the neighbour candidates anew (`neighbour_rebuilds`). Each timed run starts from
the initial state and lasts 100 steps, 2 s of simulated time (10 steps at 10^6 agents; the best of
several runs is kept), so the engine and
the baselines are timed on the same swarm; the engine's time includes its per-step metrics. In the same run it times
two NumPy implementations of the same law as a researcher would write them: dense O(N²) pairs
(:func:`shoal.reference.control`) up to N = 10^4, and SciPy cKDTree pairs; and the latency of
:class:`shoal.Controller` for 10 AUVs called from Python. It saves a log-log plot of the cost per
agent-step against N.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from shoal import reference

HELP = "measure the engine from 10 to 10^6 agents against NumPy baselines"
SIZES = [10, 100, 1_000, 10_000, 100_000, 1_000_000]
DENSE_MAX = 10_000
#: Interaction range (m) of the benchmark's formation term: 1.8·d, for ~8 neighbours per agent (the
#: paper's r = 1.2·d leaves at most 6 in a relaxed lattice).
BENCH_RANGE = 12.6


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--n", type=int, nargs="+", default=SIZES, help="swarm sizes (default: 10 … 10^6)")
    p.add_argument("--obstacles", type=int, default=200, help="obstacles (default 200)")
    p.add_argument("--threads", type=int, default=None, help="engine threads (default: all cores)")
    p.add_argument("--json", action="store_true", help="print one JSON line per N instead of a table")
    p.add_argument("--no-baselines", action="store_true", help="time the engine only")
    p.add_argument("--plot", default="bench", help="plot path without suffix (default: bench)")


def engine_steps(n: int) -> int:
    """Steps of one timed run from the initial state: 100 (2 s of simulated time), 10 from 10^6 agents;
    short enough that the swarm is still the one the baselines are timed on."""
    return 100 if n < 1_000_000 else 10


def engine_repeats(n: int) -> int:
    """Timed runs per N (the best is kept, as for the baselines' steps): about 4·10^6 agent-steps in
    all, 3 to 20 runs."""
    return int(max(3, min(20, 4_000_000 // (n * engine_steps(n)))))


def bench_scenario(n: int, obstacles: int, seed: int = 0):
    """The `swarm` family with the benchmark's interaction range."""
    from shoal.swarm import swarm_scenario

    return swarm_scenario(n, obstacles, seed=seed).with_changes(**{"controller.terms[0].r": BENCH_RANGE})


def _world(n: int, obstacles: int):
    scenario = bench_scenario(n, obstacles)
    q, p = scenario.initial_state()
    return scenario, q, p


def measure_engine(n: int, obstacles: int, threads: int | None) -> dict[str, Any]:
    """Times the engine on this process (call it in a fresh process for a clean peak RSS)."""
    from shoal import _core

    scenario, q, p = _world(n, obstacles)
    steps, world_json = engine_steps(n), scenario.world_json()
    _core.Simulation(world_json, q, p).advance(1, 1, threads)  # warm-up: the thread pool, the allocator
    seconds = math.inf
    for _ in range(engine_repeats(n)):
        sim = _core.Simulation(world_json, q, p)
        neighbours_start = sim.neighbour_pairs / n
        start = time.perf_counter()
        sim.advance(steps, steps, threads)
        seconds = min(seconds, time.perf_counter() - start)
        neighbours_end = sim.neighbour_pairs / n
        rebuilds = sim.neighbour_rebuilds
    return {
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


def measure_engine_in_child(n: int, obstacles: int, threads: int | None) -> dict[str, Any]:
    code = "import json, sys; from shoal.bench import measure_engine; print(json.dumps(measure_engine(*json.loads(sys.argv[1]))))"
    out = subprocess.run(
        [sys.executable, "-c", code, json.dumps([n, obstacles, threads])], check=True, capture_output=True, text=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


# ---- the NumPy baselines --------------------------------------------------------------------------------


def dense_step(q: np.ndarray, p: np.ndarray, world: dict) -> tuple[np.ndarray, np.ndarray]:
    """One semi-implicit Euler step with every pair and every obstacle in dense arrays."""
    u = reference.control(q, p, world)
    p = p + world["dt"] * u
    return q + world["dt"] * p, p


def kdtree_control(q: np.ndarray, p: np.ndarray, world: dict) -> np.ndarray:
    """The paper's law with SciPy's cKDTree: pairs within r, obstacles within their reach. (N, D) m/s²."""
    from scipy.spatial import cKDTree

    terms = {t["type"]: t for t in world["terms"]}
    u = np.zeros_like(q)
    f = terms["formation"]
    tree = cKDTree(q)
    pairs = tree.query_pairs(f["r"], output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    z = q[j] - q[i]
    n2 = np.einsum("kd,kd->k", z, z)
    root = np.sqrt(1.0 + f["epsilon"] * n2)
    z_sigma = (root - 1.0) / f["epsilon"]
    r_alpha = reference.sigma_norm_scalar(f["r"], f["epsilon"])
    d_alpha = reference.sigma_norm_scalar(f["d"], f["epsilon"])
    a_ij = reference.bump(z_sigma / r_alpha, f["h"])
    grad = (a_ij * reference.phi(z_sigma - d_alpha, f["a"], f["b"]) / root)[:, None] * z
    cons = a_ij[:, None] * (p[j] - p[i])
    pair_u = f["c1_alpha"] * grad + f["c2_alpha"] * cons  # action on i; the reaction on j is its negative
    for k in range(q.shape[1]):
        u[:, k] += np.bincount(i, pair_u[:, k], minlength=len(q)) - np.bincount(j, pair_u[:, k], minlength=len(q))
    obstacles = world["obstacles"]
    if obstacles:
        centres = np.array([o["centre"] for o in obstacles])
        radii = np.array([o["radius"] for o in obstacles])
        rep, vel = terms["exponential_repulsion"], terms["velocity_repulsion"]
        reach = max(np.max(reference.exponential_reach(radii, rep)), np.max(reference.exponential_reach(radii, vel)))
        near = tree.sparse_distance_matrix(cKDTree(centres), reach, output_type="ndarray")
        a, k = near["i"], near["j"]
        rho = near["v"]
        away = (q[a] - centres[k]) / np.where(rho > 0, rho, 1.0)[:, None]
        mag = reference.repulsion_magnitude(rho, radii[k], rep) * _within(rho, radii[k], rep)
        length = reference.repulsion_length(radii[k], vel)
        w = np.minimum(1.0, np.exp(-vel["gamma"] * ((rho / length) ** vel["n"] - (radii[k] / length) ** vel["n"])))
        w = w * _within(rho, radii[k], vel)
        closing = np.maximum(0.0, -np.einsum("kd,kd->k", p[a], away))
        push = (mag + vel["k_v"] * w * closing)[:, None] * away
        for d in range(q.shape[1]):
            u[:, d] += np.bincount(a, push[:, d], minlength=len(q))
    goal = world["target"]["position"]
    u += reference.exponential_attraction(q, goal, terms["exponential_attraction"])
    u += reference.damping(p, terms["damping"])
    return u


def _within(rho: np.ndarray, radii: np.ndarray, term: dict) -> np.ndarray:
    """1 where an exponential obstacle term acts on an (agent, obstacle) pair, 0 beyond its cut-off."""
    return (rho <= reference.exponential_reach(radii, term)).astype(float)


def kdtree_step(q: np.ndarray, p: np.ndarray, world: dict) -> tuple[np.ndarray, np.ndarray]:
    u = kdtree_control(q, p, world)
    p = p + world["dt"] * u
    return q + world["dt"] * p, p


def time_baseline(step, n: int, obstacles: int) -> float:
    """Seconds per step of a NumPy baseline: the best of up to 10 steps from the same initial state as
    the engine's runs."""
    scenario, q, p = _world(n, obstacles)
    world = scenario.world()
    steps = max(1, min(10, 100_000 // n))
    best = math.inf
    for _ in range(steps):
        start = time.perf_counter()
        q, p = step(q, p, world)
        best = min(best, time.perf_counter() - start)
    return best


def controller_latency_us(calls: int = 5000) -> float:
    """Median latency (µs) of one `Controller.control` call for the paper's 10 AUVs, from Python."""
    import shoal

    scenario = shoal.Scenario.load("paper")
    controller = shoal.Controller(scenario)
    q, p = scenario.initial_state()
    samples = []
    for _ in range(calls):
        start = time.perf_counter_ns()
        controller.control(q, p)
        samples.append(time.perf_counter_ns() - start)
    return float(np.median(samples)) / 1e3


def plot(rows: list[dict[str, Any]], path: Path) -> list[Path]:
    from matplotlib.figure import Figure

    from shoal.plot import save_figure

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


def run(args: argparse.Namespace, console) -> int:
    from rich.table import Table

    rows = []
    for n in args.n:
        row = measure_engine_in_child(n, args.obstacles, args.threads)
        if not args.no_baselines:
            if n <= DENSE_MAX:
                row["dense_ns_per_agent_step"] = 1e9 * time_baseline(dense_step, n, args.obstacles) / n
                row["speedup_vs_dense"] = row["dense_ns_per_agent_step"] / row["ns_per_agent_step"]
            row["kdtree_ns_per_agent_step"] = 1e9 * time_baseline(kdtree_step, n, args.obstacles) / n
            row["speedup_vs_kdtree"] = row["kdtree_ns_per_agent_step"] / row["ns_per_agent_step"]
        rows.append(row)
        if args.json:
            print(json.dumps(row), flush=True)
    latency = controller_latency_us()
    if args.json:
        print(json.dumps({"controller_latency_us": latency, "n": 10}), flush=True)
    else:
        table = Table(title=f"shoal bench ({args.obstacles} obstacles, paper's law)")
        for column in ("N", "steps", "agent-steps/s", "ms/step", "neighbours", "peak MB", "× dense", "× cKDTree"):
            table.add_column(column, justify="right")
        for r in rows:
            table.add_row(
                f"{r['n']:,}", str(r["steps"]), f"{r['agent_steps_per_s']:.3g}", f"{r['step_ms']:.3g}",
                f"{r['neighbours_per_agent']:.1f}", f"{r['peak_rss_mb']:.0f}",
                f"{r['speedup_vs_dense']:.0f}" if "speedup_vs_dense" in r else "—",
                f"{r['speedup_vs_kdtree']:.1f}" if "speedup_vs_kdtree" in r else "—",
            )
        console.print(table)
        console.print(f"Controller latency, 10 AUVs, from Python: {latency:.1f} µs per call")
    for path in plot(rows, Path(args.plot)):
        (console.print if not args.json else lambda *_: None)(f"wrote {path}")
    return 0
