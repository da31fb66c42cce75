"""Formations over random areas: coverage, slot error and collisions of line-abreast surveys.

    python benchmarks/formations.py [--worlds 40] [--seed 0] [--vehicle double_integrator|remus100]

Each world draws a survey area (a polygon of 4 to 7 vertices, one in each sector round a centre, 30 to
70 m from it), a swarm of 3 to 8 double integrators (2.5 m/s top speed) in a grid 100 m or more off the
area, a spacing of 8 to 14 m and a swath of 1 to 1.4 spacings, and 0 to 3 discs (radius 3 to 6 m) in and
round the area; the swarm flies there line abreast, then the lawnmower, at the documented defaults (the
paper's obstacle terms, the gains of docs/formations.md), with and without the safety filter. It prints
one row per setting: the worlds, the share without collision, the coverage (mean, worst), the gaps, the
RMS and largest slot errors, the time in formation and the share that finished the pattern.

With `--vehicle remus100` the swarm is REMUS 100 AUVs (docs/vehicles.md) at the formation's default
speed for them (docs/formations.md, "REMUS 100 vehicles"), 6000 s; a world succeeds when no AUV
collides, the pattern is finished and at least 95 % of the area is covered.

With `--defaults` each world leaves out what a new scenario file may leave out: the duration and the
time step (derived / 0.02 s), the formation's speed and the target's safe radius, and a world succeeds
when the run says it did (metrics.json's `success`).
"""

from __future__ import annotations

import argparse

import numpy as np

import shoal


def random_area(rng: np.random.Generator, centre: np.ndarray) -> list[list[float]]:
    k = int(rng.integers(4, 8))
    angles = 2 * np.pi * (np.arange(k) + rng.uniform(0.0, 1.0, k)) / k  # one in each sector: star-shaped
    radii = rng.uniform(30.0, 70.0, k)
    return [[float(centre[0] + r * np.cos(a)), float(centre[1] + r * np.sin(a))] for a, r in zip(angles, radii)]


def world(rng: np.random.Generator, safety: bool, vehicle: str = "double_integrator",
          defaults: bool = False) -> shoal.Scenario:
    n = int(rng.integers(3, 9))
    spacing = float(rng.uniform(8.0, 14.0))
    swath = spacing * float(rng.uniform(1.0, 1.4))
    centre = np.array([250.0, 250.0]) + rng.uniform(-40.0, 40.0, 2)
    area = random_area(rng, centre)
    discs = []
    for _ in range(int(rng.integers(0, 4))):
        c = centre + rng.uniform(-90.0, 90.0, 2)
        discs.append({"type": "disc", "centre": [float(c[0]), float(c[1])], "radius": float(rng.uniform(3.0, 6.0))})
    data = shoal.Scenario.load("paper").to_dict()
    data.pop("provenance")
    data |= {
        "name": "formation-benchmark",
        "integrator": {"dt": 0.05, "duration": 2000.0, "record_every": 50},
        "obstacles": discs,
        "target": {"position": [20.0, 20.0], "safe_radius": 20.0},  # unused: the formation flies its waypoints
        "agents": {"grid": {"origin": [40.0, 40.0], "spacing": 8.0, "columns": 4, "count": n}},
        "vehicle": {"type": "double_integrator", "v_max": 2.5, "hull_radius": 0.8},
        "formation": {"shape": "line_abreast", "spacing": spacing, "speed": 1.5,
                      "survey": {"area": area, "swath": swath}},
    }
    if vehicle == "remus100":
        data["vehicle"] = {"type": "remus100", "hull_radius": 0.8}
        data["formation"].pop("speed")
        data["integrator"]["duration"] = 6000.0
    if safety:
        data["safety"] = {"filter": {}}
    if defaults:
        data["integrator"] = {"record_every": 100}
        data["target"].pop("safe_radius")
        data["formation"].pop("speed", None)
    return shoal.Scenario.from_dict(data)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--vehicle", choices=("double_integrator", "remus100"), default="double_integrator")
    parser.add_argument("--defaults", action="store_true", help="the duration, time step and speed left out; "
                        "judged by the run's own success")
    args = parser.parse_args()
    succeeded = (lambda m: m["success"]) if args.defaults else judged
    print("| setting | worlds | no collision | coverage mean | coverage worst | gaps (mean) | slot error RMS (m, mean) "
          "| slot error max (m, worst) | slot error max (m, median) | time in formation | finished | success |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for safety in (False, True):
        rng = np.random.default_rng(args.seed)
        rows = []
        for _ in range(args.worlds):
            try:
                scenario = world(rng, safety, args.vehicle, args.defaults)
            except shoal.ScenarioError as e:  # a start inside a disc
                print(f"skipped: {e}")
                continue
            m = shoal.simulate(scenario).metrics
            if not succeeded(m):
                print(f"world {len(rows)}: {m['collisions']} collisions, coverage {m['coverage_fraction']:.1%}, "
                      f"finished {m['formation_finished']}, outcome {m['outcome']}, stalls {m['stall_events'][:2]}")
            rows.append(m)
        cov = np.array([m["coverage_fraction"] for m in rows])
        print(f"| {'safety filter' if safety else 'no filter'} | {len(rows)} "
              f"| {np.mean([m['collisions'] == 0 for m in rows]):.0%} | {cov.mean():.1%} | {cov.min():.1%} "
              f"| {np.mean([m['gaps'] for m in rows]):.1f} | {np.mean([m['slot_error_rms_m'] for m in rows]):.2f} "
              f"| {np.max([m['slot_error_max_m'] for m in rows]):.1f} "
              f"| {np.median([m['slot_error_max_m'] for m in rows]):.1f} "
              f"| {np.mean([m['time_in_formation_fraction'] for m in rows]):.0%} "
              f"| {np.mean([m['formation_finished'] for m in rows]):.0%} "
              f"| {np.mean([succeeded(m) for m in rows]):.0%} |")


def judged(m: dict) -> bool:
    return m["collisions"] == 0 and m["formation_finished"] and m["coverage_fraction"] >= 0.95


if __name__ == "__main__":
    main()
