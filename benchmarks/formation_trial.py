"""Off-design trials of formations: other shapes, swarm sizes, waypoints and worlds, with and without the
safety filter.

    python benchmarks/formation_trial.py [--seed 27] [--duration 1500] [--guidance]
    python benchmarks/formation_trial.py --worlds 40 [--seed 0] [--vehicle remus100] [--kind strait] [--jobs 2]
        [--only 3 7]

Without ``--worlds``: `escort-wedge`'s world (the paper's six discs) with five shapes (line abreast, column,
wedge, circle, grid) × 5 and 12 double integrators × the safety filter on and off, each with three
waypoints drawn uniformly in [40, 330]² m, spacing 10 m, 1.5 m/s, at the defaults (``--guidance``: with
``[guidance]`` at its defaults, so the legs are planned round the discs).

With ``--worlds N``: N random worlds whose waypoint legs cross obstacles, each flown with ``[guidance]`` at
its defaults (``--without-guidance``: without it, to compare), with and without the filter. A world is one of four
kinds, drawn in turn:

- ``discs``: 4 to 10 discs (radius 3 to 15 m) on and beside the legs between 2 or 3 waypoints;
- ``polygons``: 3 to 6 convex polygons (4 to 6 vertices, 8 to 30 m across) on the legs;
- ``strait``: a wall (20 to 40 m thick, at any angle) across the first leg with a gap of 16 to 60 m in it, up to
  60 m to either side of the leg, the wall 150 to 500 m long on each side, so that going round is often longer
  than passing in column;
- ``survey``: a strait as above, then a survey (a star-shaped polygon of 4 to 7 vertices, 40 to 80 m from
  its centre) behind it, flown line abreast.

Each draws its shape (line abreast, column, wedge, circle, grid, or 3 to 12 random slots in a 40 m
square at least the spacing apart; a survey: line abreast), 3 to 12 double integrators (2.5 m/s top
speed; with ``--vehicle remus100``, REMUS 100s at their defaults), a spacing of 6 to 14 m and, half the
time (always in straits and surveys), ``narrow = "column"``. A world succeeds when no AUV collides, the
reference finishes its waypoints (and, in a survey, at least 95 % of the area is covered) and nothing
stalls; a world refused when read (exit 2: no way the formation can fly) is counted apart with its
reason. It prints one line per world that did not succeed, with the stalls' causes, then per kind and
setting the counts. ``--shape`` flies every world but a survey in one shape.

With ``--defaults`` each world leaves out what a new scenario file may leave out: the duration and the time
step (derived / 0.02 s) and the target's safe radius, a column is given no ``narrow`` (it is its own narrow
shape), and a world succeeds when the run says it did (metrics.json's ``success``).
"""

from __future__ import annotations

import argparse
import collections
import itertools
import multiprocessing

import numpy as np

import shoal

KINDS = ("discs", "polygons", "strait", "survey")


def escort_trial(args: argparse.Namespace) -> None:
    rng = np.random.default_rng(args.seed)
    outcomes = []
    for shape, n, safety in itertools.product(["line_abreast", "column", "wedge", "circle", "grid"], [5, 12],
                                              [True, False]):
        data = shoal.Scenario.load("escort-wedge").to_dict()
        data.pop("provenance", None)
        waypoints = [[float(x), float(y)] for x, y in rng.uniform(40.0, 330.0, (3, 2))]
        data["formation"] = {"shape": shape, "spacing": 10.0, "speed": 1.5, "waypoints": waypoints}
        data["agents"] = {"grid": {"origin": [10.0, 10.0], "spacing": 7.0, "columns": 4, "count": n}}
        data["integrator"]["duration"] = args.duration
        if args.guidance:
            data["guidance"] = {}
        if not safety:
            data.pop("safety", None)
        try:
            m = shoal.simulate(shoal.Scenario.from_dict(data)).metrics
        except shoal.ScenarioError as e:
            outcomes.append((safety, "refused"))
            print(f"{shape:12} {n:2} {'filter' if safety else 'no filter':9} refused: {e}")
            continue
        outcomes.append((safety, m["outcome"]))
        print(f"{shape:12} {n:2} {'filter' if safety else 'no filter':9} {m['outcome']:9} collisions {m['collisions']} "
              f"finished {m['formation_finished']} slot error RMS {m['slot_error_rms_m']:.2f} m "
              f"stalls {[s['cause'] for s in m['stall_events']][:2]}")
    for safety in (True, False):
        counted = collections.Counter(o for s, o in outcomes if s == safety)
        print(f"{'safety filter' if safety else 'no filter'}: {dict(counted)}")


def star(rng: np.random.Generator, centre: np.ndarray, lo: float, hi: float, k: int) -> list[list[float]]:
    angles = 2 * np.pi * (np.arange(k) + rng.uniform(0.0, 1.0, k)) / k  # one in each sector: star-shaped
    radii = rng.uniform(lo, hi, k)
    return [[float(centre[0] + r * np.cos(a)), float(centre[1] + r * np.sin(a))] for a, r in zip(angles, radii)]


def convex(rng: np.random.Generator, centre: np.ndarray, radius: float) -> list[list[float]]:
    k = int(rng.integers(4, 7))
    angles = np.sort(rng.uniform(0.0, 2 * np.pi, k))
    return [[float(centre[0] + radius * np.cos(a)), float(centre[1] + radius * np.sin(a))] for a in angles]


def slots(rng: np.random.Generator, n: int, spacing: float) -> list[list[float]] | None:
    out: list[np.ndarray] = []
    for _ in range(2000):
        c = rng.uniform(-20.0, 20.0, 2) * max(1.0, spacing / 8.0)
        if all(np.linalg.norm(c - o) >= spacing for o in out):
            out.append(c)
        if len(out) == n:
            return [[float(x), float(y)] for x, y in out]
    return None


def wall(a: np.ndarray, b: np.ndarray, rng: np.random.Generator, gap: float) -> list[dict]:
    """Two polygons across the segment a→b at its middle, `gap` m apart along the wall."""
    along = (b - a) / np.linalg.norm(b - a)
    across = np.array([-along[1], along[0]])
    mid = a + (b - a) * rng.uniform(0.4, 0.6) + across * rng.uniform(-60.0, 60.0)  # not always on the leg
    thick = float(rng.uniform(20.0, 40.0))
    out = []
    for side in (-1.0, 1.0):
        length = float(rng.uniform(150.0, 500.0))
        near, far = mid + across * side * gap / 2, mid + across * side * (gap / 2 + length)
        corners = [near - along * thick / 2, far - along * thick / 2, far + along * thick / 2, near + along * thick / 2]
        out.append({"type": "polygon", "vertices": [[float(x), float(y)] for x, y in corners]})
    return out


def random_world(rng: np.random.Generator, kind: str, vehicle: str) -> tuple[dict, dict]:
    """A world's scenario data (without the filter) and what was drawn."""
    n = int(rng.integers(3, 13))
    spacing = float(rng.uniform(6.0, 14.0))
    start = np.array([40.0, 40.0])
    heading = rng.uniform(0.0, 0.5 * np.pi)
    forward = np.array([np.cos(heading), np.sin(heading)])
    legs = 1 if kind == "survey" else int(rng.integers(2, 4))
    points = [start + forward * 40.0]
    waypoints = []
    for k in range(legs):
        turn = rng.uniform(-0.6, 0.6) if k else 0.0
        d = np.array([np.cos(heading + turn), np.sin(heading + turn)])
        waypoints.append(points[-1] + d * rng.uniform(200.0, 320.0))
        points.append(waypoints[-1])
    obstacles: list[dict] = []
    drawn = {"kind": kind, "n": n, "spacing": round(spacing, 1)}
    if kind == "discs":
        for _ in range(int(rng.integers(4, 11))):
            k = int(rng.integers(0, legs))
            a, b = points[k], points[k + 1]
            c = a + (b - a) * rng.uniform(0.25, 0.8) + rng.normal(0.0, 15.0, 2)
            obstacles.append({"type": "disc", "centre": [float(c[0]), float(c[1])], "radius": float(rng.uniform(3.0, 15.0))})
    elif kind == "polygons":
        for _ in range(int(rng.integers(3, 7))):
            k = int(rng.integers(0, legs))
            a, b = points[k], points[k + 1]
            c = a + (b - a) * rng.uniform(0.25, 0.8) + rng.normal(0.0, 10.0, 2)
            obstacles.append({"type": "polygon", "vertices": convex(rng, c, float(rng.uniform(4.0, 15.0)))})
    else:
        gap = float(rng.uniform(16.0, 60.0))
        drawn["gap"] = round(gap, 1)
        obstacles += wall(points[0], points[1], rng, gap)
    if kind == "survey":
        shape, narrow = "line_abreast", "column"
    else:
        shape = ["line_abreast", "column", "wedge", "circle", "grid", "slots"][int(rng.integers(0, 6))]
        narrow = "column" if kind == "strait" or rng.uniform() < 0.5 else None
    formation: dict = {"shape": shape, "spacing": spacing}
    if shape == "slots":
        listed = slots(rng, n, spacing)
        if listed is None:
            formation["shape"] = shape = "grid"
        else:
            formation["slots"] = listed
    if narrow is not None:
        formation["narrow"] = narrow
    drawn |= {"shape": shape, "narrow": narrow}
    if kind == "survey":
        centre = waypoints[-1] + forward * 120.0
        area = star(rng, centre, 40.0, 80.0, int(rng.integers(4, 8)))
        formation["waypoints"] = [[float(x), float(y)] for x, y in waypoints]
        formation["survey"] = {"area": area, "swath": spacing * float(rng.uniform(1.0, 1.4))}
    else:
        formation["waypoints"] = [[float(x), float(y)] for x, y in waypoints]
    data = shoal.Scenario.load("paper").to_dict()
    data.pop("provenance")
    data |= {
        "name": f"formation-trial-{kind}",
        "integrator": {"dt": 0.05, "duration": 3000.0 if kind == "survey" else 2000.0, "record_every": 100},
        "obstacles": obstacles,
        "target": {"position": [float(points[-1][0]), float(points[-1][1])], "safe_radius": 20.0},
        "agents": {"grid": {"origin": [float(start[0] - 12), float(start[1] - 12)], "spacing": 8.0, "columns": 4,
                            "count": n}},
        "vehicle": {"type": "double_integrator", "v_max": 2.5, "hull_radius": 0.8},
        "formation": formation,
        "guidance": {},
    }
    if vehicle == "remus100":
        data["vehicle"] = {"type": "remus100", "hull_radius": 0.8}
        data["integrator"]["duration"] *= 3
    return data, drawn


def succeeded(m: dict) -> bool:
    covered = m.get("coverage_fraction")
    return (m["collisions"] == 0 and m["formation_finished"] and m["outcome"] not in ("stalled", "diverged")
            and (covered is None or covered >= 0.95))


def at_defaults(data: dict) -> dict:
    """A world's data with what a new scenario file may leave out left out (see the module's text)."""
    d = dict(data, integrator={"record_every": data["integrator"]["record_every"]},
             target={"position": data["target"]["position"]})
    if d["formation"]["shape"] == "column":
        d["formation"] = {k: v for k, v in d["formation"].items() if k != "narrow"}
    return d


def fly(job: tuple[int, str, dict, dict, bool, bool, bool]) -> tuple[int, str, bool, str, dict | None, str]:
    """One world with or without the filter: (world, kind, safety, status, metrics, line to print)."""
    w, kind, data, drawn, safety, without_guidance, defaults = job
    d = at_defaults(data) if defaults else dict(data)
    if without_guidance:
        d.pop("guidance")
    if safety:
        d["safety"] = {"filter": {}}
    label = f"world {w} {drawn} {'filter' if safety else 'no filter'}"
    try:
        scenario = shoal.Scenario.from_dict(d)
    except shoal.ScenarioError as e:
        if "starts" in str(e) or "start" in e.key:  # a start drawn inside an obstacle: not a trial
            return w, kind, safety, "skipped", None, ""
        return w, kind, safety, "refused", None, f"{label}: refused: {e}"
    m = shoal.simulate(scenario).metrics
    if (m["success"] if defaults else succeeded(m)):
        return w, kind, safety, "success", m, ""
    cov = m.get("coverage_fraction")
    events = []
    for e in m["collision_events"][:3]:
        who = f"AUVs {e['auvs']}" if e["kind"] == "auvs" else f"AUV {e['auv']} obstacle {e['obstacle']}"
        events.append(f"{who} at {e['t_s']:.0f} s ({e['position_m'][0]:.0f}, {e['position_m'][1]:.0f})")
    line = (f"{label}: {m['outcome']}, {m['collisions']} collisions {events}, finished {m['formation_finished']} in {m['duration_s']:.0f} s"
            f"{'' if cov is None else f', coverage {cov:.1%}'}, slot error RMS {m['slot_error_rms_m']:.1f} m, "
            f"reshapes {[(round(t), s) for t, s in m['reshapes']][:4]}, "
            f"stalls {[s['cause'] for s in m['stall_events']][:2]}")
    return w, kind, safety, "failed", m, line


def world_trial(args: argparse.Namespace) -> None:
    rng = np.random.default_rng(args.seed)
    kinds = [args.kind] if args.kind else list(KINDS)
    jobs = []
    for w in range(args.worlds):
        kind = kinds[w % len(kinds)]
        data, drawn = random_world(rng, kind, args.vehicle)  # drawn in turn, so a world is the same alone
        if args.shape and kind != "survey":  # every world's own draws kept, then its shape replaced
            data["formation"] = {k: v for k, v in data["formation"].items() if k != "slots"} | {"shape": args.shape}
            drawn["shape"] = args.shape
        if args.only is None or w in args.only:
            jobs += [(w, kind, data, drawn, safety, args.without_guidance, args.defaults) for safety in (False, True)]
    counts: dict[tuple[str, bool], collections.Counter] = collections.defaultdict(collections.Counter)
    with multiprocessing.Pool(args.jobs) as pool:
        for w, kind, safety, status, m, line in pool.imap_unordered(fly, jobs):
            if line:
                print(line, flush=True)
            counts[(kind, safety)][status] += 1
            if m is None:
                continue
            narrow = next(j[3]["narrow"] for j in jobs if j[0] == w)
            counts[(kind, safety)]["collided"] += m["collisions"] > 0
            counts[(kind, safety)]["stalled"] += m["outcome"] == "stalled"
            counts[(kind, safety)]["unfinished"] += not m["formation_finished"]
            counts[(kind, safety)]["narrowed"] += any(s == narrow for _, s in m["reshapes"])
    print("| kind | setting | worlds flown | success | collided | stalled | unfinished | took the narrow shape | refused "
          "| skipped |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for kind in kinds + ["all"]:
        for safety in (False, True):
            c = sum((counts[(k, safety)] for k in kinds if kind in (k, "all")), collections.Counter())
            flown = c["success"] + c["failed"]
            print(f"| {kind} | {'filter' if safety else 'no filter'} | {flown} | {c['success']} | {c['collided']} "
                  f"| {c['stalled']} | {c['unfinished']} | {c['narrowed']} | {c['refused']} | {c['skipped']} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--duration", type=float, default=1500.0)
    parser.add_argument("--guidance", action="store_true", help="the escort trial with [guidance]")
    parser.add_argument("--worlds", type=int, default=0, help="random worlds whose legs cross obstacles")
    parser.add_argument("--kind", choices=KINDS, default=None)
    parser.add_argument("--without-guidance", action="store_true", help="the random worlds flown without [guidance]")
    parser.add_argument("--vehicle", choices=("double_integrator", "remus100"), default="double_integrator")
    parser.add_argument("--jobs", type=int, default=1, help="runs flown at once")
    parser.add_argument("--defaults", action="store_true", help="the random worlds with the duration, time step "
                        "and safe radius left out, judged by the run's own success")
    parser.add_argument("--shape", choices=("line_abreast", "column", "wedge", "circle", "grid"), default=None,
                        help="every world but a survey flown in this shape")
    parser.add_argument("--only", type=int, nargs="+", default=None, help="fly only these worlds (of --worlds)")
    args = parser.parse_args()
    if args.worlds:
        args.seed = 0 if args.seed is None else args.seed
        world_trial(args)
    else:
        args.seed = 27 if args.seed is None else args.seed
        escort_trial(args)


if __name__ == "__main__":
    main()
