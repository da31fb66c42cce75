"""Real vehicles in real water: how often fleets succeed with the safety filter, with ORCA and with the
control law alone, on the same random worlds; and what the filter costs a REMUS fleet of 10^3.

    python benchmarks/real_water.py                   # 3 seeds of each REMUS world, 10 of each current world
    python benchmarks/real_water.py --seeds 10 --current-seeds 30 --sizes 5 10 20 50
    python benchmarks/real_water.py --cost-only
    python benchmarks/real_water.py --seeds 3 --first-seed 3 --sizes 5 10 --methods filter --current-seeds 0 --no-cost
    python benchmarks/real_water.py --seeds 0 --current-seeds 30 --first-current-seed 1000 --no-cost

**REMUS 100 fleets** (``paper-remus``'s vehicle, law and [guidance]; N AUVs at rest on a 7 m grid, a target
250 m away in a random direction, its safe area derived from N, 2000 s):
- *field*: 4 to 8 discs (3 to 8 m in radius) scattered along the way, none within 15 m of a start, of the
  target's safe area or of another disc: a way always exists;
- *strait*: a wall 8 m thick and 400 m long across the way half-way, with one gap of 25 to 50 m placed at
  random within 60 m of the straight line;
- *current*: the field in a uniform current of 0.1 to 0.5 of the REMUS's top speed (1.569 m/s), across the
  way, with it or against it (the seed mod 3), so that every AUV must also hold at its goal against it.

**Currents** (``tests/test_water.py``'s worlds: 6 AUVs from rest across a row of 8 discs to a target
120 m away, the paper's law, 600 s: long enough to make good 0.4 m/s against the current): double integrators (2 m/s, 1 m/s²) and surge-yaw vehicles (2 m/s,
0.5 m/s², 0.5 rad/s) in a uniform current of 0.8 of their top speed in a random direction.

Each world is flown three ways: ``filter`` (the scenario's [safety.filter], its defaults), ``orca``
(``shoal compare``'s method) and ``law`` (no filter). A run succeeds when every AUV arrived and nothing
collided (metrics.json's ``success``); a collision is any pair or obstacle contact over a step's motion.
Prints a Markdown table per group: worlds, success, runs with a collision, AUVs in, and for the filter how
often it acts, in % of the AUV-steps flown: it changed the law's command, and it relaxed its neighbour (or
all) constraints. ``--first-seed`` (``--first-current-seed``), ``--kinds`` and ``--no-cost`` fly other REMUS
(current) seeds, one kind of world, and skip the cost.

**Cost**: a REMUS fleet of 10^3 on a 7 m grid, the paper's law, flown for a few steps with and without the
filter, one run of each in turn in the same process, five times: the median of the five ratios of the wall
times (the filter's share of the step), and the load it was measured at.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
import warnings
from collections import defaultdict

import numpy as np

import shoal
from shoal.spec.defaults import safe_radius
from shoal.spec.methods import apply_method

METHODS = ("filter", "orca", "law")
DISTANCE = 250.0  # m, start to target
SPACING = 7.0  # m, the fleet's grid


def grid(n: int) -> np.ndarray:
    columns = math.isqrt(n - 1) + 1
    return SPACING * np.array([[i % columns, i // columns] for i in range(n)], dtype=float)


def remus_world(kind: str, n: int, seed: int) -> dict:
    """A REMUS fleet's world as scenario data (see the module's text)."""
    rng = np.random.default_rng([seed, n, kind == "strait"])
    data = shoal.Scenario.load("paper-remus").to_dict()
    starts = grid(n)
    centre = starts.mean(axis=0)
    angle = rng.uniform(0.0, 2.0 * math.pi)
    way = np.array([math.cos(angle), math.sin(angle)])
    across = np.array([-way[1], way[0]])
    target = centre + DISTANCE * way
    safe = safe_radius(n, SPACING)
    reach = float(np.max(np.linalg.norm(starts - centre, axis=1)))
    obstacles: list[dict] = []
    if kind == "field":
        placed: list[tuple[np.ndarray, float]] = []
        count = int(rng.integers(4, 9))
        for _ in range(500):
            if len(placed) >= count:
                break
            c = centre + rng.uniform(0.15, 0.8) * DISTANCE * way + rng.normal(scale=25.0) * across
            r = float(rng.uniform(3.0, 8.0))
            if (np.min(np.linalg.norm(starts - c, axis=1)) - r > 15.0
                    and np.linalg.norm(c - target) - r > safe + 15.0
                    and all(np.linalg.norm(c - o) - r - ro > 15.0 for o, ro in placed)):
                placed.append((c, r))
        obstacles = [{"type": "disc", "centre": c.tolist(), "radius": r} for c, r in placed]
    else:
        gap = float(rng.uniform(25.0, 50.0))
        offset = float(rng.uniform(-60.0, 60.0))
        mid = centre + (reach + 0.5 * (DISTANCE - reach - safe)) * way
        for side in (-1.0, 1.0):
            inner = offset + side * 0.5 * gap
            outer = offset + side * 200.0
            a, b = mid + inner * across, mid + outer * across
            obstacles.append({"type": "wall", "points": [a.tolist(), b.tolist()], "thickness": 8.0})
    data.update(name=f"remus-{kind}-{n}-{seed}", seed=seed, obstacles=obstacles)
    data["target"] = {"position": target.tolist(), "safe_radius": safe}
    data["agents"] = {"positions": starts.tolist()}
    data["integrator"] |= {"duration": 2000.0, "record_every": 1000}
    data["provenance"] = {}
    return data


#: The REMUS current worlds' directions, relative to the way (rad), one per seed in turn.
REMUS_CURRENTS = {"across": 0.5 * math.pi, "with": 0.0, "against": math.pi}
REMUS_TOP = 1.569  # m/s, the REMUS 100's steady speed at full revolutions (docs/vehicles.md)


def remus_current_world(n: int, seed: int) -> tuple[str, dict]:
    """A REMUS fleet's *field* world in a uniform current: across, with or against the way (seed mod 3;
    across alternates its side), of 0.1 to 0.5 of the top speed (at random); its direction's name and
    the scenario data."""
    data = remus_world("field", n, seed)
    rng = np.random.default_rng([seed, n, 2])
    direction = list(REMUS_CURRENTS)[seed % 3]
    way = np.subtract(data["target"]["position"], grid(n).mean(axis=0))
    angle = math.atan2(way[1], way[0]) + REMUS_CURRENTS[direction] * (-1.0 if seed % 6 == 3 else 1.0)
    speed = float(rng.uniform(0.1, 0.5)) * REMUS_TOP
    data["current"] = {"type": "uniform", "velocity": [speed * math.cos(angle), speed * math.sin(angle)]}
    data["name"] = f"remus-current-{direction}-{n}-{seed}"
    return direction, data


VEHICLES = {
    "double integrator": {"type": "double_integrator", "v_max": 2.0, "a_max": 1.0, "hull_radius": 0.8},
    "surge-yaw": {"type": "surge_yaw", "v_max": 2.0, "a_max": 0.5, "turn_rate_max": 0.5, "hull_radius": 0.8},
}


def current_world(vehicle: str, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    discs = [{"type": "disc", "centre": [float(x), float(y)], "radius": float(r)}
             for x, y, r in zip(rng.uniform(30, 90, 8), rng.uniform(-30, 30, 8), rng.uniform(2, 6, 8))]
    angle = rng.uniform(0.0, 2.0 * math.pi)
    top = VEHICLES[vehicle]["v_max"]
    return {
        "name": "water", "dim": 2, "seed": seed, "obstacles": discs,
        "integrator": {"dt": 0.05, "duration": 600.0, "record_every": 200},
        "target": {"position": [120.0, 0.0], "safe_radius": 12.0, "settle_radius": 6.0},
        "agents": {"positions": [[-3.0 * (k % 3), 7.0 * (k // 3) - 3.5] for k in range(6)]},
        "vehicle": VEHICLES[vehicle],
        "current": {"type": "uniform", "velocity": [0.8 * top * math.cos(angle), 0.8 * top * math.sin(angle)]},
        "controller": shoal.Scenario.load("paper").to_dict()["controller"],
        "safety": {"filter": {}},
    }


def flown(data: dict, method: str) -> dict:
    data = dict(data)
    if method != "filter":
        data.pop("safety", None)
    scenario = shoal.Scenario.from_dict(data)
    if method == "orca":
        scenario = apply_method(scenario, "orca")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", shoal.CurrentWarning)  # a goal upstream: slower, and said so
        metrics = shoal.simulate(scenario).metrics
    return metrics | {"steps": round(scenario.integrator.duration / scenario.integrator.dt)}


def table(title: str, rows: dict) -> None:
    print(f"\n{title}\n")
    print("| world | method | worlds | success | with a collision | AUVs in | filter changes | relaxed |")
    print("|---|---|---|---|---|---|---|---|")
    for (world, method), runs in rows.items():
        ok = sum(m["success"] for m in runs)
        hit = sum(m["collisions"] > 0 for m in runs)
        arrived = sum(m["arrived"] for m in runs)
        total = sum(m["n_agents"] for m in runs)
        # How often the filter changed the command, and gave way (neighbour constraints relaxed), in % of
        # the AUV-steps flown.
        steps = sum(m["n_agents"] * m["steps"] for m in runs)
        changed = sum(m["filter"]["adjusted_steps"] for m in runs if "filter" in m)
        relaxed = sum(m["filter"]["neighbours_relaxed_steps"] + m["filter"]["all_relaxed_steps"] for m in runs if "filter" in m)
        rates = (f"{100 * changed / steps:.1f} % | {100 * relaxed / steps:.2f} %" if method == "filter" else "— | —")
        print(f"| {world} | {method} | {len(runs)} | {ok}/{len(runs)} ({100 * ok / len(runs):.0f} %) | "
              f"{hit} | {arrived}/{total} | {rates} |", flush=True)


def report_failures(label: str, m: dict) -> None:
    if not m["success"]:
        first = m["collision_events"][:1]
        print(f"  {label}: {m['arrived']}/{m['n_agents']} in, {m['collisions']} collisions {first}", flush=True)


def cost(n: int = 1000, steps: int = 100, repeats: int = 5) -> None:
    data = shoal.Scenario.load("paper-remus").to_dict()
    starts = grid(n)
    data["agents"] = {"positions": starts.tolist()}
    data["obstacles"] = []
    data["target"] = {"position": (starts.mean(axis=0) + [400.0, 0.0]).tolist(), "safe_radius": safe_radius(n, SPACING)}
    data["integrator"] |= {"duration": steps * data["integrator"]["dt"], "record_every": steps}
    data.pop("guidance", None)
    data["provenance"] = {}
    times = defaultdict(list)
    for _ in range(repeats):  # interleaved, so that the machine's load falls on both alike
        for method in ("filter", "law"):
            start = time.perf_counter()
            flown(data, method)
            times[method].append(time.perf_counter() - start)
    ratios = [f / law for f, law in zip(times["filter"], times["law"])]
    median = {k: statistics.median(v) for k, v in times.items()}
    print(f"\nREMUS fleet of {n}, {steps} steps: with the filter {median['filter']:.2f} s, without {median['law']:.2f} s "
          f"(medians of {repeats}); ratio {statistics.median(ratios):.2f}x (median of the {repeats} side-by-side pairs, "
          f"{min(ratios):.2f}-{max(ratios):.2f}), load {os.getloadavg()[0]:.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=3, help="REMUS worlds per kind and size")
    parser.add_argument("--current-seeds", type=int, default=10, help="current worlds per vehicle")
    parser.add_argument("--first-current-seed", type=int, default=0, help="the current worlds' first seed")
    parser.add_argument("--sizes", type=int, nargs="+", default=[5, 10, 20, 50])
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    parser.add_argument("--first-seed", type=int, default=0, help="the REMUS worlds' first seed")
    parser.add_argument("--kinds", nargs="+", default=["field", "strait", "current"],
                        choices=["field", "strait", "current"], help="current: the field in a current")
    parser.add_argument("--cost-only", action="store_true")
    parser.add_argument("--no-cost", action="store_true", help="skip the cost at 10^3")
    args = parser.parse_args()
    if not args.cost_only:
        rows: dict = defaultdict(list)
        for vehicle in VEHICLES:
            for seed in range(args.first_current_seed, args.first_current_seed + args.current_seeds):
                for method in args.methods:
                    m = flown(current_world(vehicle, seed), method)
                    report_failures(f"{vehicle} in a current, seed {seed}, {method}", m)
                    rows[(f"{vehicle}, current 0.8 top speed", method)].append(m)
        if rows:
            table("Currents of 0.8 of the top speed (6 AUVs, 8 discs)", rows)
        rows = defaultdict(list)
        for kind in args.kinds:
            for n in args.sizes:
                for seed in range(args.first_seed, args.first_seed + args.seeds):
                    if kind == "current":
                        direction, data = remus_current_world(n, seed)
                        label = f"REMUS field, current {direction}, N = {n}"
                    else:
                        data, label = remus_world(kind, n, seed), f"REMUS {kind}, N = {n}"
                    for method in args.methods:
                        m = flown(data, method)
                        report_failures(f"{data['name']}, {method}", m)
                        rows[(label, method)].append(m)
        table("REMUS 100 fleets", rows)
    if not args.no_cost:
        cost()


if __name__ == "__main__":
    main()
