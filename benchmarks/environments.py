"""The batched environment against Gymnasium's SyncVectorEnv, and the scripted baseline against `shoal run`.

    python benchmarks/environments.py [--batch 256] [--steps 50] [--starts 100]

1. Steps per second at B = `--batch` worlds of `paper`, side by side in one process with the same random
   actions: ShoalVectorEnv (B worlds in one engine call, all cores) and gymnasium.vector.SyncVectorEnv of
   B single ShoalEnv (a Python loop over the worlds), their ratio; whether the batched results are the same
   bits on one thread and on all cores; and how far the batched rate is from the target of 10^6
   world-steps/s.
2. The scripted baseline (the paper's law as the policy, `LawPolicy`) scoring as `shoal run`: on every
   built-in scenario an environment can hold (not `[navigation]`: environments act on the true state; a
   jittered start without its jitter, which an environment draws itself), its arrivals and closest approach against
   `shoal run`'s, each scenario left out named with the reason; then the rate of successful
   runs (every AUV arrived, no obstacle touched) over `--starts` Monte-Carlo starts of `paper` (1 m,
   0.5 m/s jitter), the baseline's (the engine's draws) beside `shoal run`'s (the scenario's draws).
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym
import numpy as np

import shoal
from shoal.interfaces.baseline import LawPolicy
from shoal.interfaces.gymnasium_env import ShoalEnv
from shoal.interfaces.vector_env import ShoalVectorEnv
from shoal.interfaces.worlds import Worlds, unsupported


#: World-steps per second the batched environment is to reach (256 worlds of 10 AUVs on 2 cores).
TARGET = 1e6


def with_environment(scenario: shoal.Scenario, **table) -> shoal.Scenario:
    return shoal.Scenario.from_dict({**scenario.to_dict(), "environment": table}, source=scenario.name)


def seconds_per_step(env: gym.vector.VectorEnv, actions: list[np.ndarray]) -> float:
    """Mean wall time of one step of ``env`` (s) over ``actions``, after a first step not timed."""
    env.reset(seed=0)
    env.step(actions[0])
    start = time.perf_counter()
    for a in actions:
        env.step(a)
    return (time.perf_counter() - start) / len(actions)


def steps_per_second(batch: int, steps: int) -> None:
    rng = np.random.default_rng(0)
    actions = [rng.uniform(-5, 5, (batch, 10, 2)) for _ in range(steps)]
    t_batched = seconds_per_step(ShoalVectorEnv("paper", batch), actions)
    t_sync = seconds_per_step(gym.vector.SyncVectorEnv([lambda: ShoalEnv("paper") for _ in range(batch)],
                                                       autoreset_mode=gym.vector.AutoresetMode.SAME_STEP), actions)
    one, many = ShoalVectorEnv("paper", batch, threads=1), ShoalVectorEnv("paper", batch)
    same = np.array_equal(one.reset(seed=3)[0], many.reset(seed=3)[0])
    for a in actions:
        same &= all(np.array_equal(x, y) for x, y in zip(one.step(a)[:4], many.step(a)[:4]))
    print(f"B = {batch} worlds of paper (10 AUVs), {steps} steps, {os.cpu_count()} cores:")
    print(f"  ShoalVectorEnv  {batch / t_batched:10,.0f} world-steps/s ({t_batched * 1e3:.2f} ms per batched step)")
    print(f"  SyncVectorEnv   {batch / t_sync:10,.0f} world-steps/s ({t_sync * 1e3:.2f} ms per step of the B worlds)")
    print(f"  speed-up {t_sync / t_batched:.1f}x; same bits on 1 thread and on all: {'yes' if same else 'NO'}")
    rate = batch / t_batched
    verdict = "met" if rate >= TARGET else f"not met: {TARGET / rate:.2f}x short"
    print(f"  target {TARGET:,.0f} world-steps/s (issue #26): {rate / TARGET:.2f} of it, {verdict}")


def play(worlds: Worlds) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One episode of every world under the law: (arrived (B, N), arrival times (B, N) s, min clearance (B,))."""
    policy = LawPolicy(worlds)
    b, n = worlds.batch, worlds.n_agents
    arrived_at = np.full((b, n), np.nan)
    clearance = np.full(b, np.inf)
    running = np.ones(b, dtype=bool)
    arrived = np.zeros((b, n), dtype=bool)
    k = 0
    while running.any():
        step = worlds.step(policy(worlds))
        k += 1
        newly = running[:, None] & step.arrivals & np.isnan(arrived_at)
        arrived_at[newly] = k * worlds.action_duration
        clearance = np.where(running, np.minimum(clearance, step.clearances.min(axis=1)), clearance)
        arrived = np.where(running[:, None], step.arrivals, arrived)
        running &= ~step.done
    return arrived, arrived_at, clearance


def baseline_scores(starts: int) -> None:
    print("scripted baseline (the law as the policy) against `shoal run`:")
    print(f"  {'scenario':20s} {'arrived':>9s} {'last arrival (s)':>18s} {'closest approach (m)':>22s}  identical")
    for name in shoal.builtin_names():
        scenario = shoal.Scenario.load(name)
        why = unsupported(scenario)
        if why is not None:
            print(f"  {name:20s} skipped: {why}")
            continue
        if scenario.agents.position_jitter > 0 or scenario.agents.velocity_jitter > 0:
            # An environment draws its own start noise: both sides run from the scenario's unjittered start.
            scenario = scenario.with_changes(**{"agents.position_jitter": 0.0, "agents.velocity_jitter": 0.0})
            name += " (no jitter)"
        run = shoal.simulate(scenario, threads=1)
        worlds = Worlds(with_environment(scenario, end_on_arrival=False, end_on_collision=False), 1, threads=1)
        start = worlds.positions()[0]
        arrived, times, clearance = play(worlds)
        clearance = np.minimum(clearance, scenario.compiled.nearest_obstacle(start, 0.0)[0].min())
        m = run.metrics
        last = np.nanmax(times[0]) if arrived[0].all() else float("nan")  # as metrics.json: all arrived
        ours = f"{int(arrived[0].sum())}/{scenario.n_agents}"
        theirs = f"{m['arrived']}/{m['n_agents']}"
        clear = float(clearance[0]) if np.isfinite(clearance[0]) else None
        same = ours == theirs and clear == m["min_clearance_m"] and (
            m["last_arrival_s"] is None or abs(last - m["last_arrival_s"]) < 1e-9)
        print(f"  {name:20s} {ours:>4s} {theirs:>4s} {last:8.2f} {m['last_arrival_s'] or float('nan'):8.2f} "
              f"{clear if clear is not None else float('nan'):10.3f} {m['min_clearance_m'] or float('nan'):10.3f}"
              f"  {'yes' if same else 'NO'}")
    paper = shoal.Scenario.load("paper")
    jittered = with_environment(paper, position_jitter=1.0, velocity_jitter=0.5)
    worlds = Worlds(jittered, starts)
    worlds.reset(np.arange(starts))
    arrived, _, clearance = play(worlds)
    ours = float((arrived.all(axis=1) & (clearance > 0)).mean())
    ok = 0
    for seed in range(starts):
        run = shoal.simulate(paper.with_changes(**{"agents.position_jitter": 1.0, "agents.velocity_jitter": 0.5,
                                                   "seed": seed}), threads=1)
        ok += bool(run.metrics["all_arrived"] and run.metrics["min_clearance_m"] > 0)
    print(f"  {starts} Monte-Carlo starts of paper (1 m, 0.5 m/s): baseline succeeds in {ours:.0%}, "
          f"`shoal run` in {ok / starts:.0%}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--steps", type=int, default=50)
    parser.add_argument("--starts", type=int, default=100)
    args = parser.parse_args()
    steps_per_second(args.batch, args.steps)
    baseline_scores(args.starts)


if __name__ == "__main__":
    main()
