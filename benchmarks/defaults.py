"""How often a scenario of ten lines succeeds: random simple worlds flown on Shoal's defaults alone.

    python benchmarks/defaults.py                     # 200 worlds, 2-D and 3-D, 3 to 50 AUVs
    python benchmarks/defaults.py --worlds 50 --sizes 10 --json out.jsonl
    python benchmarks/defaults.py --filter           # the same worlds with one more line: [safety.filter]

Each world is what a user writes in a short file: a target (150 to 450 m away, in any direction), a block
of N AUVs at rest (``[agents.grid] origin, count``) and 0 to 6 obstacles (discs or boxes by centre and
size, 4 to 20 m across; spheres or boxes in 3-D) scattered near the straight way, none within 15 m of a
start or of another obstacle (convex obstacles apart: no cul-de-sac), none over the target's safe area.
Everything else is the default: the paper's law (parameter set R1), its vehicle, the derived duration and
safe area (shoal.spec.defaults). A run succeeds when every AUV arrived and nothing collided (metrics.json's
``success``). Prints each failure and, per swarm size and number of obstacles, the success rate; for the
failures, whether AUVs did not arrive (stalled or too slow) or something collided.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections import defaultdict

import numpy as np

import shoal
from shoal.running.driver import checked_metrics
from shoal.spec.defaults import safe_radius

SIZES = (3, 10, 20, 50)
#: Closest an obstacle's surface may be to a start position or another obstacle (m).
GAP = 15.0


def world(seed: int, n: int, dim: int) -> dict:
    """The data of one random world (see the module's text): what a ten-line file holds."""
    rng = np.random.default_rng(seed)
    distance = rng.uniform(150.0, 450.0)
    direction = rng.normal(size=dim)
    if dim == 3:
        direction[2] *= 0.1  # the target near the swarm's depth: AUVs mostly travel horizontally
    direction /= np.linalg.norm(direction)
    origin = np.zeros(dim) if dim == 2 else np.array([0.0, 0.0, -30.0])
    target = origin + distance * direction
    columns = math.isqrt(n - 1) + 1
    starts = origin + 7.0 * np.array([[i % columns, i // columns] + [0] * (dim - 2) for i in range(n)], dtype=float)
    safe = safe_radius(n, 7.0)
    obstacles: list[dict] = []
    placed: list[tuple[np.ndarray, float]] = []
    count = int(rng.integers(0, 7))
    for _ in range(200):
        if len(obstacles) >= count:
            break
        along = rng.uniform(0.2, 0.8)
        centre = origin + along * (target - origin) + rng.normal(scale=25.0, size=dim) * np.r_[1.0, 1.0, 0.3][:dim]
        box = bool(rng.integers(0, 2))
        size = rng.uniform(4.0, 20.0, size=dim)
        reach = 0.5 * (float(np.linalg.norm(size)) if box else float(size[0]))
        clear_start = np.min(np.linalg.norm(starts - centre, axis=1)) - reach > GAP
        clear_target = np.linalg.norm(target - centre) - reach > safe + GAP
        clear_others = all(np.linalg.norm(centre - c) - reach - r > GAP for c, r in placed)
        if not (clear_start and clear_target and clear_others):
            continue
        placed.append((centre, reach))
        rounded = [round(float(x), 1) for x in centre]
        obstacles.append({"type": "box", "centre": rounded, "size": [round(float(s), 1) for s in size]} if box
                         else {"centre": rounded, "radius": round(float(size[0]) / 2, 1)})
    return {"name": f"world-{dim}d-{n}-{seed}", "target": {"position": [round(float(x), 1) for x in target]},
            "agents": {"grid": {"origin": origin.tolist(), "count": n}}, "obstacles": obstacles}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--worlds", type=int, default=200, help="worlds in all, spread over sizes and dimensions")
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    parser.add_argument("--dims", type=int, nargs="+", default=[2, 3])
    parser.add_argument("--json", help="write one JSON line per world here, as each is flown")
    parser.add_argument("--filter", action="store_true", help="add [safety.filter] to every world")
    args = parser.parse_args()
    rows = []
    started = time.perf_counter()
    kinds = [(n, d) for n in args.sizes for d in args.dims]
    out = open(args.json, "w", encoding="utf-8") if args.json else None  # a line per world as it is flown
    for k in range(args.worlds):
        n, dim = kinds[k % len(kinds)]
        data = world(k, n, dim)
        if args.filter:
            data["safety"] = {"filter": {}}
        scenario = shoal.Scenario.from_dict(data, source=data["name"])
        m = checked_metrics(scenario, threads=1)
        row = {"world": data["name"], "n": n, "dim": dim, "obstacles": len(data["obstacles"]),
               "success": m["success"], "arrived": m["arrived"], "collisions": m["collisions"],
               "min_clearance_m": m["min_clearance_m"], "min_separation_m": m["min_separation_m"],
               "last_arrival_s": m["last_arrival_s"], "duration_s": scenario.integrator.duration,
               "distance_m": float(np.linalg.norm(np.subtract(data["target"]["position"], data["agents"]["grid"]["origin"])))}
        rows.append(row)
        if out:
            out.write(json.dumps(row) + "\n")
            out.flush()
        if not row["success"]:
            why = (f"{n - m['arrived']} of {n} not arrived" if m["arrived"] < n else "") + \
                  (f"{', ' if m['arrived'] < n else ''}{m['collisions']} collisions" if m["collisions"] else "")
            print(f"failed {data['name']}: {why}; clearance {m['min_clearance_m']}, separation "
                  f"{m['min_separation_m']}; {json.dumps(data['obstacles'])}", flush=True)
    print(f"\n{len(rows)} worlds in {time.perf_counter() - started:.0f} s")
    groups: dict[tuple, list] = defaultdict(list)
    for r in rows:
        groups[(r["dim"], r["n"])].append(r)
        groups[("all", "all")].append(r)
    print(f"{'dim':>4} {'N':>5} {'worlds':>7} {'success':>8} {'not arrived':>12} {'collided':>9} "
          f"{'last arrival / duration':>24} {'min separation (m)':>19} {'min clearance (m)':>18}")
    for (dim, n), rs in sorted(groups.items(), key=lambda kv: str(kv[0])):
        ok = sum(r["success"] for r in rs)
        late = sum(r["arrived"] < r["n"] for r in rs)
        hit = sum(r["collisions"] > 0 for r in rs)
        ratio = max((r["last_arrival_s"] or math.inf) / r["duration_s"] for r in rs)
        sep = min((r["min_separation_m"] for r in rs if r["min_separation_m"] is not None), default=math.nan)
        clear = min((r["min_clearance_m"] for r in rs if r["min_clearance_m"] is not None), default=math.nan)
        print(f"{dim:>4} {n:>5} {len(rs):>7} {100 * ok / len(rs):>7.0f}% {late:>12} {hit:>9} {ratio:>24.2f} "
              f"{sep:>19.2f} {clear:>18.2f}")
    if out:
        out.close()


if __name__ == "__main__":
    main()
