"""Double integrators through obstacle fields in strong currents, with the safety filter at its defaults.

    python benchmarks/currents_filter.py                  # 12 worlds, the filter only
    python benchmarks/currents_filter.py --worlds 30 --methods filter law

Each world (seed k): N = 6 to 12 AUVs (2 m/s, 1 m/s²) at rest on a 7 m grid, a target 300 m away in a
random direction, 3 to 6 discs (4 to 8 m in radius) scattered along the way (none within 15 m of a start,
of the target's safe area or of another disc), `[guidance]` at its defaults, and a uniform current of 0.5
to 0.8 of the top speed in a random direction (also against the way or with it). The duration is the
scenario's default (derived from the speed that can be made good along the way). Prints, per method,
the AUVs in, runs with a collision, AUVs stalled, and how often the filter changed the command.
"""

from __future__ import annotations

import argparse
import math
import warnings

import numpy as np

import shoal

SPACING = 7.0
DISTANCE = 300.0


def world(seed: int) -> dict:
    rng = np.random.default_rng([seed, 22])
    n = int(rng.integers(6, 13))
    columns = math.isqrt(n - 1) + 1
    starts = SPACING * np.array([[i % columns, i // columns] for i in range(n)], dtype=float)
    centre = starts.mean(axis=0)
    angle = rng.uniform(0.0, 2.0 * math.pi)
    way = np.array([math.cos(angle), math.sin(angle)])
    across = np.array([-way[1], way[0]])
    target = centre + DISTANCE * way
    discs: list[tuple[np.ndarray, float]] = []
    count = int(rng.integers(3, 7))
    for _ in range(500):
        if len(discs) >= count:
            break
        c = centre + rng.uniform(0.2, 0.8) * DISTANCE * way + rng.normal(scale=20.0) * across
        r = float(rng.uniform(4.0, 8.0))
        if (np.min(np.linalg.norm(starts - c, axis=1)) - r > 15.0
                and np.linalg.norm(target - c) - r > 40.0
                and all(np.linalg.norm(c - d) > r + s + 15.0 for d, s in discs)):
            discs.append((c, r))
    fraction = float(rng.uniform(0.5, 0.8))
    heading = rng.uniform(0.0, 2.0 * math.pi)
    current = [2.0 * fraction * math.cos(heading), 2.0 * fraction * math.sin(heading)]
    return {
        "name": f"current-field-{seed}", "dim": 2, "seed": seed,
        "target": {"position": target.tolist()},
        "agents": {"positions": starts.tolist()},
        "vehicle": {"type": "double_integrator", "v_max": 2.0, "a_max": 1.0},
        "current": {"type": "uniform", "velocity": current},
        "obstacles": [{"type": "disc", "centre": c.tolist(), "radius": r} for c, r in discs],
        "guidance": {},
        "safety": {"filter": {}},
        "integrator": {"record_every": 1000},
    }, fraction, math.degrees((heading - angle + math.pi) % (2 * math.pi) - math.pi)


def flown(data: dict, method: str) -> dict:
    data = dict(data)
    if method == "law":
        data.pop("safety")
    scenario = shoal.Scenario.from_dict(data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", shoal.CurrentWarning)
        metrics = shoal.simulate(scenario).metrics
    return metrics | {"steps": round(scenario.integrator.duration / scenario.integrator.dt)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--worlds", type=int, default=12)
    parser.add_argument("--first", type=int, default=0)
    parser.add_argument("--methods", nargs="+", default=["filter"], choices=["filter", "law"])
    args = parser.parse_args()
    totals = {m: [0, 0, 0, 0, 0, 0, 0] for m in args.methods}  # in, AUVs, collided runs, stalled, ok, changed, steps
    print("| seed | N | current (× top speed) | to the way (°) | method | in | collisions | stalled | filter changes |")
    print("|---|---|---|---|---|---|---|---|---|")
    for seed in range(args.first, args.first + args.worlds):
        data, fraction, angle = world(seed)
        for method in args.methods:
            m = flown(data, method)
            n = m["n_agents"]
            changed = m.get("filter", {}).get("adjusted_steps", 0)
            t = totals[method]
            t[0] += m["arrived"]
            t[1] += n
            t[2] += m["collisions"] > 0
            t[3] += len(m.get("stalled", []))
            t[4] += m["success"]
            t[5] += changed
            t[6] += n * m["steps"]
            rate = f"{100 * changed / (n * m['steps']):.0f} %" if method == "filter" else "—"
            print(f"| {seed} | {n} | {fraction:.2f} | {angle:+.0f} | {method} | {m['arrived']}/{n} | "
                  f"{m['collisions']} | {len(m.get('stalled', []))} | {rate} |", flush=True)
    for method, t in totals.items():
        print(f"\n{method}: {t[4]}/{args.worlds} worlds succeed, {t[0]}/{t[1]} AUVs in, {t[2]} runs with a collision, "
              f"{t[3]} AUVs stalled" + (f", filter changes {100 * t[5] / t[6]:.0f} % of AUV-steps" if method == "filter" else ""))


if __name__ == "__main__":
    main()
