"""Users' worlds at the defaults: the `world` family (python/shoal/spec/worlds.py: straits, channels,
cul-de-sacs, mixed fields, 3-D columns, crossings with per-AUV goals, impossible worlds), each flown with the
paper's law, ``[safety.filter]`` and ``[guidance]`` as documented, nothing tuned to the world.

    python benchmarks/worlds.py [--worlds 70] [--first 0] [--smallest 10] [--largest 500] [--n N] [--jobs 2]

A world is drawn from each seed ``first … first + worlds - 1``. Prints, per kind and in all, how many
worlds were refused before flying (exit 2 from ``shoal run``), succeeded (every AUV in, no collision),
stalled (reported as such, with its cause), had a collision, or ended unfinished, how many worlds flown
had every AUV in its safe area at the end and how many had AUVs that arrived and were pushed out again (a
run succeeds only with every AUV in at the end), and every world that did not succeed with what it takes to rerun it (``world_scenario(seed, kind, n)``). ``--kind K`` draws every world of kind K; ``--check`` flies none: each world is only read and planned
(refused, or taken), to count the refusals over many seeds quickly. The number of AUVs is drawn
log-uniformly from ``--smallest`` to ``--largest`` (a band of sizes; a smaller cap keeps a run short); ``--n`` gives every world that many instead.
"""

from __future__ import annotations

import argparse
import collections
import concurrent.futures
import time

OUTCOMES = ("refused", "success", "stalled", "collision", "unfinished", "diverged", "taken")


def fly(seed: int, largest: int, size: int | None = None, smallest: int | None = None,
        check: bool = False, only: str | None = None) -> tuple[int, str, int, str, str, tuple[int, int, int] | None]:
    """(seed, kind, AUVs, outcome, what happened, (AUVs in at the end, AUVs, AUVs that arrived and are out at
    the end); None if not flown) of the world drawn from ``seed``; with ``check``, only whether it is refused (read and
    planned, one step flown: outcome ``taken`` if it is not)."""
    import math

    import numpy as np

    import shoal
    from shoal.spec import worlds

    clock = time.perf_counter()
    rng = np.random.default_rng(seed)
    kind = worlds.KINDS[int(rng.integers(len(worlds.KINDS)))]
    kind = kind if only is None else only
    n = int(round(math.exp(rng.uniform(math.log(smallest or worlds.SMALLEST), math.log(largest)))))
    n = n if size is None else size
    try:
        scenario = worlds.world_scenario(seed, kind, n)
        if check:
            shoal.simulate(scenario.with_changes(**{"integrator.duration": scenario.integrator.dt}), threads=1)
            return seed, kind, n, "taken", "not refused", None
        m = shoal.simulate(scenario, threads=1).metrics
    except shoal.ScenarioError as e:
        return seed, kind, n, "refused", f"{e.key}: {e.reason}", None
    except shoal.RunDiverged as e:
        return seed, kind, n, "diverged", str(e), None
    note = (f"{m['arrived']}/{m['n_agents']} arrived, {m['in_at_end']} in at the end, {m['collisions']} collisions, "
            f"{time.perf_counter() - clock:.0f} s")
    for e in m["stall_events"]:
        if e["ended_s"] is None:
            note += f"; {len(e['auvs'])} stalled since {e['since_s']:.0f} s {e['cause']}"
    return seed, kind, n, m["outcome"], note, (m["in_at_end"], m["n_agents"], len(m["pushed_out"]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=70)
    parser.add_argument("--first", type=int, default=0)
    parser.add_argument("--smallest", type=int, default=10)
    parser.add_argument("--largest", type=int, default=500)
    parser.add_argument("--n", type=int, default=None, help="AUVs in every world (default: drawn)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--kind", default=None, help="only worlds of this kind (default: drawn)")
    parser.add_argument("--check", action="store_true", help="only read and plan each world: refused or taken")
    args = parser.parse_args()
    clock = time.perf_counter()
    seeds = range(args.first, args.first + args.worlds)
    results = []
    with concurrent.futures.ProcessPoolExecutor(args.jobs) as pool:
        for done in concurrent.futures.as_completed([pool.submit(fly, seed, args.largest, args.n, args.smallest, args.check, args.kind) for seed in seeds]):
            results.append(done.result())
            seed, kind, n, outcome, note, _ = results[-1]
            print(f"  seed {seed}: {kind}, {n} AUVs: {outcome}: {note}", flush=True)
    results.sort()
    counts: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    for _, kind, _, outcome, _, _ in results:
        counts[kind][outcome] += 1
        counts["all"][outcome] += 1
    sizes = f"{args.n}" if args.n is not None else f"{args.smallest}–{args.largest}"
    print(f"{len(results)} worlds (seeds {args.first}–{args.first + args.worlds - 1}, {sizes} AUVs), "
          f"{time.perf_counter() - clock:.0f} s")
    print(f"{'kind':<12}" + "".join(f"{o:>11}" for o in OUTCOMES))
    for kind in sorted(counts, key=lambda k: (k == "all", k)):
        print(f"{kind:<12}" + "".join(f"{counts[kind][o]:>11}" for o in OUTCOMES))
    flown = sum(counts["all"][o] for o in OUTCOMES if o not in ("refused", "taken"))
    if flown:
        print(f"success among the worlds flown: {counts['all']['success']}/{flown}")
        ends = [r[5] for r in results if r[5] is not None]
        print(f"every AUV in at the end: {sum(e[0] == e[1] for e in ends)}/{len(ends)} worlds flown "
              f"({sum(e[0] for e in ends)}/{sum(e[1] for e in ends)} AUVs); with AUVs that arrived and were out "
              f"at the end: {sum(e[2] > 0 for e in ends)} ({sum(e[2] for e in ends)} AUVs)")
    for seed, kind, n, outcome, note, _ in results:
        if outcome not in ("success", "taken") or (outcome == "taken" and kind == "impossible"):
            print(f"world_scenario({seed}, {kind!r}, {n}): {outcome}: {note}")


if __name__ == "__main__":
    main()
