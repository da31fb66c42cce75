"""Engine time of the `paper` scenario (12,500 steps, 10 AUVs) against shoal.reference, side by side.

    python benchmarks/paper.py [--repeat 5]

Prints the best of `--repeat` runs, wall time and process CPU time (which other load on the machine changes
less), for the engine recording every step (as `shoal run` does), the engine recording only the first and
last frames, `shoal.simulate("paper")` end to end (loading the scenario, every step recorded, every
measure, the run's metrics; the built-in loaded before, as in a sweep or a notebook, and loaded anew, as
in a process's first run), and the NumPy reference in the same process; then the ratios. Targets: the
whole paper run in under 20 ms, and end to end at most 1.3x the engine recording nothing.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import shoal
from shoal import reference
from shoal.spec import scenario as builtins
from shoal._core import Simulation


def best_of(repeat: int, fn) -> tuple[float, float]:
    """The smallest wall time and the smallest process CPU time (s) of ``repeat`` calls of ``fn``."""
    wall, cpu = [], []
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return min(wall), min(cpu)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()

    scenario = shoal.Scenario.load("paper")
    q, p = scenario.initial_state()
    world, compiled = scenario.world(), scenario.compiled
    steps, n = scenario.integrator.steps, len(q)

    def engine(record_every: int):
        return lambda: Simulation(compiled, q, p).advance(steps, record_every, 1)

    def end_to_end():
        return shoal.simulate("paper", threads=1)

    def first_load():  # as the first run of a process: the built-in read, checked and compiled anew
        builtins._BUILTINS.clear()
        return shoal.simulate("paper", threads=1)

    # Alternating, so that a change of load falls on all four alike.
    rounds = [(best_of(args.repeat, engine(1)), best_of(args.repeat, engine(steps)), best_of(args.repeat, end_to_end),
               best_of(args.repeat, first_load)) for _ in range(3)]
    recorded, bare, whole, first = ((min(r[k][0] for r in rounds), min(r[k][1] for r in rounds)) for k in range(4))
    oracle = best_of(1, lambda: reference.simulate(q, p, world, steps, record_every=steps))

    agent_steps = steps * n
    print(f"machine: {platform.machine()}, {platform.processor() or 'cpu'}, Python {platform.python_version()}, "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"paper scenario: {n} AUVs, {steps} steps, {len(scenario.obstacles)} obstacles, one thread")
    rows = [
        ("engine, every step recorded", recorded),
        ("engine, first and last frames", bare),
        ('shoal.simulate("paper")', whole),
        ('  the same, first load', first),
        ("shoal.reference (NumPy)", oracle),
    ]
    print(f"  {'':<32} {'wall':>9s}     {'CPU':>9s}")
    for label, (seconds, cpu) in rows:
        print(f"  {label:<32} {seconds * 1e3:9.2f} ms  {cpu * 1e3:9.2f} ms  {agent_steps / seconds:14,.0f} agent-steps/s")
    for label, (seconds, cpu) in rows[:1] + rows[2:4]:
        print(f"  {label} / engine recording nothing: {seconds / bare[0]:.2f}x wall, {cpu / bare[1]:.2f}x CPU")
    print(f"  speed-up over the reference: {oracle[0] / bare[0]:,.0f}x (recording every step: {oracle[0] / recorded[0]:,.0f}x)")
    verdict = "meets" if whole[0] < 0.020 else "misses"
    print(f"  target < 20 ms end to end: {verdict} ({whole[0] * 1e3:.2f} ms wall)")
    verdict = "meets" if whole[1] <= 1.3 * bare[1] else "misses"
    print(f"  target end to end <= 1.3x the engine recording nothing: {verdict} ({whole[1] / bare[1]:.2f}x CPU)")

if __name__ == "__main__":
    main()
