"""Global guidance (docs/planning.md): on cul-de-sacs, walls and mazes that are not built-ins every AUV
arrives without touching an obstacle or another AUV; a target with no way is reported before the run;
the planned way keeps the clearance; planning off changes nothing (tests/test_bits.py holds the bits)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shoal
from shoal.cli.main import main
from shoal.running.driver import check_reachable
from shoal.spec.maze import maze_scenario
from shoal.spec.navigation import apply_navigation_data
from shoal.studies.sweep import sweep



def scenario(obstacles, positions, target, *, duration=300.0, dim=2, name="trap", **guidance):
    paper = shoal.Scenario.load("paper" if dim == 2 else "paper-3d")
    return shoal.Scenario.from_dict({
        "name": name, "dim": dim, "integrator": {"dt": 0.02, "duration": duration, "record_every": 25},
        "target": {"position": target, "safe_radius": 20.0}, "obstacles": obstacles,
        "agents": {"positions": positions}, "controller": paper.controller.model_dump(by_alias=True),
        "guidance": {"clearance": 3.0, **guidance},
    })


def navigating(s: shoal.Scenario, how: str) -> shoal.Scenario:
    return shoal.Scenario.from_dict(apply_navigation_data(s.model_dump(by_alias=True), how))


def rotate(points, angle, centre):
    c, s = math.cos(angle), math.sin(angle)
    return [[centre[0] + c * (x - centre[0]) - s * (y - centre[1]), centre[1] + s * (x - centre[0]) + c * (y - centre[1])]
            for x, y in points]


def random_trap(seed: int) -> shoal.Scenario:
    """A cul-de-sac of discs, a U polygon or a long wall, at a random size, angle and place, across the way
    of a few AUVs to a target far behind it."""
    rng = np.random.default_rng(seed)
    kind = ["discs", "polygon", "wall"][seed % 3]
    width, depth = rng.uniform(50, 110), rng.uniform(30, 70)
    angle = rng.uniform(-0.6, 0.6)
    cx, cy = rng.uniform(-50, 50), 120.0
    if kind == "discs":  # gaps narrower than twice the clearance: closed to the planner
        radius = rng.uniform(3, 6)
        step = 2 * radius + rng.uniform(1.0, 4.0)
        xs = np.arange(-width / 2, width / 2 + 1e-9, step)
        pts = [[cx + x, cy] for x in xs] + [[cx + s * xs[-1], cy - y] for y in np.arange(step, depth, step) for s in (-1, 1)]
        obstacles = [{"type": "disc", "centre": p, "radius": radius} for p in rotate(pts, angle, (cx, cy))]
    elif kind == "polygon":
        w, d, t = width / 2, depth, rng.uniform(6, 14)
        u = [[-w, -d], [-w + t, -d], [-w + t, -t], [w - t, -t], [w - t, -d], [w, -d], [w, 0], [-w, 0]]
        obstacles = [{"type": "polygon", "vertices": rotate([[cx + x, cy + y] for x, y in u], angle, (cx, cy))}]
    else:
        ends = rotate([[cx - 1.5 * width, cy], [cx + 1.5 * width, cy]], angle, (cx, cy))
        obstacles = [{"type": "wall", "points": ends, "thickness": rng.uniform(1, 4)}]
    n = int(rng.integers(2, 7))
    starts = [[cx + 7.0 * (k % 3 - 1), cy - depth - 25.0 - 7.0 * (k // 3)] for k in range(n)]
    target = [cx + rng.uniform(-40, 40), cy + rng.uniform(150, 220)]
    return scenario(obstacles, starts, target, duration=400.0, name=f"{kind}-{seed}")


def safe(metrics) -> bool:
    """No collision against the required separation and clearance (from the hull radius, docs/safety.md)."""
    return metrics["collisions"] == 0 and metrics["min_clearance_m"] > 0.0


@pytest.mark.parametrize("seed", range(9))
def test_guidance_brings_every_auv_past_traps_that_hold_plain_apf(seed):
    trap = random_trap(seed)
    guided = shoal.simulate(trap, threads=1).metrics
    assert guided["all_arrived"] and safe(guided), (trap.name, guided["arrived"], guided["min_clearance_m"])
    assert guided["reachable"] is True


def test_plain_apf_and_the_escape_stay_in_the_traps():
    """The traps are real: on most of them the paper's law alone, and the escape as wall-trap has it,
    leave some AUV short of the target."""
    held = 0
    for seed in range(6):
        trap = random_trap(seed)
        held += all(not shoal.simulate(navigating(trap, how), threads=1).metrics["all_arrived"] for how in ("apf", "escape"))
    assert held >= 4


@pytest.mark.parametrize("seed,size,n", [(1000, 280.0, 3), (1001, 360.0, 6), (1002, 200.0, 9), (1003, 320.0, 1)])
def test_every_auv_arrives_through_random_mazes(seed, size, n):
    run = shoal.simulate(maze_scenario(seed, size, n=n, record_every=50), threads=1)
    m = run.metrics
    assert m["all_arrived"] and safe(m), (m["arrived"], m["min_clearance_m"], m["min_separation_m"])


def test_a_maze_has_a_way_for_every_seed_and_its_seed_makes_it():
    for seed in range(20):
        s = maze_scenario(seed, 320.0)
        assert s.compiled.plan(s.initial_state()[0])["reachable"].all()
    assert maze_scenario(4).obstacles == maze_scenario(4).obstacles
    assert maze_scenario(4).obstacles != maze_scenario(5).obstacles


def enclosed(dim: int = 2) -> shoal.Scenario:
    if dim == 2:
        ring = [[150.0, 250.0], [250.0, 250.0], [250.0, 350.0], [150.0, 350.0], [150.0, 250.0]]
        return scenario([{"type": "wall", "points": ring, "thickness": 2.0}], [[100.0, 0.0], [107.0, 0.0]], [200.0, 300.0])
    walls = [{"type": "box", "min": lo, "max": hi} for lo, hi in [
        ([150, 250, -80], [250, 350, -78]), ([150, 250, -22], [250, 350, -20]), ([150, 250, -80], [152, 350, -20]),
        ([248, 250, -80], [250, 350, -20]), ([150, 250, -80], [250, 252, -20]), ([150, 348, -80], [250, 350, -20])]]
    return scenario(walls, [[100.0, 0.0, -50.0]], [200.0, 300.0, -50.0], dim=3, resolution=2.0)


@pytest.mark.parametrize("dim", [2, 3])
def test_an_enclosed_target_is_reported_unreachable_before_the_run(dim):
    s = enclosed(dim)
    with pytest.raises(shoal.Unreachable) as e:
        shoal.simulate(s)
    assert not e.value.plan["reachable"].any()
    assert e.value.key == "guidance" and "no way" in str(e.value)


def test_shoal_run_exits_2_on_an_unreachable_target_and_writes_nothing(tmp_path, capsys):
    path = tmp_path / "enclosed.toml"
    path.write_text(enclosed().to_toml(), encoding="utf-8")
    assert main(["run", str(path), "--out", str(tmp_path / "runs"), "--no-figures"]) == 2
    assert "unreachable" in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()


def test_shoal_run_plans_once_with_guidance(tmp_path):
    """`shoal run` checks every start for a way before anything is written; the simulation it flies is the
    one made for that check, so its plans are made once (they were made twice: for the check and again
    for the run). Counted through the engine's count of plans, for a shared target and for goals of
    their own."""
    from shoal._core import Simulation, plans_made

    shared = shoal.Scenario.load("cul-de-sac-discs").with_changes(**{"integrator.duration": 2.0})
    own = shared.with_changes(name="own-goals", **{"agents.goals": [[x + 5.0, y + 150.0] for x, y in shared.initial_state()[0]]})
    for scenario in (shared, own):
        before = plans_made()
        Simulation(scenario.compiled, *scenario.initial_state())
        plans = plans_made() - before
        assert plans >= 1
        path = tmp_path / f"{scenario.name}.toml"
        path.write_text(scenario.to_toml(), encoding="utf-8")
        before = plans_made()
        assert main(["run", str(path), "--out", str(tmp_path / "runs"), "--no-figures"]) == 0
        assert plans_made() - before == plans, scenario.name


def test_a_gap_narrower_than_the_clearance_is_no_way():
    """Two walls leave a 5 m gap: closed to a 3 m clearance, open to a 1 m one as geometry; and closed
    to the law, whose repulsion of two flat faces 2.5 m away outweighs the target's pull there, so the
    guidance at its defaults does not plan through it."""
    walls = [{"type": "wall", "points": [[-300.0, 100.0], [-2.5, 100.0]], "thickness": 1.0},
             {"type": "wall", "points": [[2.5, 100.0], [300.0, 100.0]], "thickness": 1.0},
             {"type": "wall", "points": [[-300.0, 100.0], [-300.0, -50.0], [300.0, -50.0], [300.0, 100.0]], "thickness": 1.0}]
    narrow = scenario(walls, [[0.0, 50.0]], [0.0, 200.0])
    assert not narrow.compiled.plan(narrow.initial_state()[0])["reachable"].any()
    wide = narrow.with_changes(**{"guidance.clearance": 1.0, "guidance.flyable": False})
    assert wide.compiled.plan(wide.initial_state()[0])["reachable"].all()
    flown = narrow.with_changes(**{"guidance.clearance": 1.0})
    assert not flown.compiled.plan(flown.initial_state()[0])["reachable"].any()


def test_the_planned_way_keeps_the_clearance_and_is_near_the_shortest():
    s = shoal.Scenario.load("harbour")
    plan = s.compiled.plan(s.initial_state()[0])
    path = plan["path"]
    assert len(path) > 2 and np.linalg.norm(path[-1] - s.target.position) < 1e-9
    samples = np.concatenate([a + np.linspace(0, 1, 200)[:, None] * (b - a) for a, b in zip(path[:-1], path[1:])])
    delta, _ = s.compiled.nearest_obstacle(np.ascontiguousarray(samples))
    assert delta[5:].min() >= 3.0  # the start's own cell aside, every point keeps the clearance
    # No obstacle between: the way is the straight line, to a fraction of a cell.
    open_water = scenario([], [[0.0, 0.0]], [300.0, 400.0])
    straight = open_water.compiled.plan(open_water.initial_state()[0])
    assert straight["path_length_m"] == pytest.approx(500.0, abs=1.0)


def test_the_run_draws_the_way_the_engine_planned():
    s = shoal.Scenario.load("long-wall")
    run = shoal.simulate(s)
    want = s.compiled.plan(s.initial_state()[0])["path"]
    np.testing.assert_array_equal(np.asarray(run.metrics["guidance"]["path_m"]), want)
    figure = shoal.tracks_figure(run)
    assert any(p.get_gid() == "planned-path" for p in figure.axes[0].patches)
    assert '"planned_path":[[' in shoal.Replay(run).html.replace(" ", "")


def test_moving_obstacles_are_planned_around_again_at_the_set_rate():
    wall = {"type": "wall", "points": [[-100.0, 120.0], [100.0, 120.0]], "thickness": 2.0}
    ship = {"type": "disc", "centre": [-150.0, 200.0], "radius": 8.0, "velocity": [3.0, 0.0]}
    s = scenario([wall, ship], [[0.0, 50.0], [7.0, 50.0]], [0.0, 300.0], duration=200.0, replan_every=5.0)
    m = shoal.simulate(s).metrics
    assert m["guidance"]["replans"] == 40  # at 5, 10, ..., 200 s
    assert m["all_arrived"] and safe(m)


def test_same_bits_for_any_thread_count():
    s = maze_scenario(7, 280.0, n=6)
    one, two = shoal.simulate(s, threads=1), shoal.simulate(s, threads=2)
    assert one.positions.tobytes() == two.positions.tobytes()


@pytest.mark.parametrize("change,key", [
    ({"guidance.clearance": -1.0}, "guidance.clearance"),
    ({"guidance.clearance": 0.5}, "guidance.clearance"),  # less than the required 0.8 m (the hull radius)
    ({"guidance.resolution": 0.0}, "guidance.resolution"),
    ({"guidance.resolution": 0.01}, "guidance.resolution"),  # far too many cells: refused, not allocated
    ({"guidance": {"clearance": 3.0, "bounds": [[0.0, 0.0], [-1.0, 5.0]]}}, "guidance.bounds"),
])
def test_bad_guidance_is_refused_naming_its_key(change, key):
    with pytest.raises(shoal.ScenarioError) as e:
        shoal.simulate(shoal.Scenario.load("long-wall").with_changes(**change))
    assert e.value.key == key


def test_guidance_and_the_escape_do_not_go_together():
    data = shoal.Scenario.load("wall-trap").model_dump(by_alias=True)
    with pytest.raises(shoal.ScenarioError) as e:
        shoal.Scenario.from_dict({**data, "guidance": {"clearance": 3.0}})
    # the escape the file gives is blamed, with what to do, not the whole resolved guidance table
    assert e.value.key == "controller.escape" and e.value.value == data["controller"]["escape"]
    assert "[guidance]" in e.value.reason and "give one of them" in e.value.reason


def test_guidance_leads_auvs_to_goals_of_their_own_and_assigns_them():
    """`circle`'s AUVs cross to the far side of a ring past a disc in its middle: with guidance each
    has a way to its own goal, and with the goals assigned (CAPT's criterion) every one arrives with no
    collision."""
    data = shoal.Scenario.load("circle").model_dump(by_alias=True)
    data["agents"]["ring"] = {"centre": [0.0, 0.0], "radius": 60.0, "count": 12}
    data["integrator"]["duration"] = 300.0
    data["obstacles"] = [{"centre": [0.0, 0.0], "radius": 8.0}]
    data["guidance"] = {}
    data["agents"]["assign_goals"] = True
    s = shoal.Scenario.from_dict(data)
    m = shoal.simulate(s, record_every=500).metrics
    assert m["outcome"] == "success" and m["collisions"] == 0, m["stall_events"]


def test_the_maze_sweep_compares_the_ways_of_navigating(tmp_path):
    spec = {"name": "mini-maze", "base": "maze", "repetitions": 2,
            "family": {"name": "maze", "size": 200.0, "n": 3},
            "set": {"safety": {"filter": {"braking": 2.0}}},
            "parameters": [{"key": "navigation", "values": ["apf", "guidance"]}]}
    table = sweep(spec, tmp_path / "out", workers=1)
    assert len(table) == 4 and set(table["run_seed"]) == {0, 1}
    guided = table[table["navigation"] == "guidance"]
    assert guided["success"].all() and guided["reachable"].all() and (guided["planned_path_length_m"] > 0).all()
    assert (guided["collisions"] == 0).all()
    assert not table[table["navigation"] == "apf"]["success"].any()
    assert table[table["navigation"] == "apf"]["reachable"].isna().all()


def test_an_unreachable_run_of_a_sweep_is_a_result(tmp_path):
    spec = {"name": "enclosed", "base": str(tmp_path / "enclosed.toml"), "repetitions": 1}
    (tmp_path / "enclosed.toml").write_text(enclosed().to_toml(), encoding="utf-8")
    table = sweep(spec, tmp_path / "out", workers=1)
    row = table.iloc[0]
    assert row["status"] == "ok" and row["reachable"] == False and not row["success"]  # noqa: E712
    assert "unreachable" in row["error"]


def test_a_wall_through_the_safe_area_is_gone_round_not_pressed_against():
    """The safe area reaches under a wall: its free cells beyond the wall are no sources of the field, so
    the way leads round the wall's end into the part of the area that sees the target."""
    wall = {"type": "wall", "points": [[-80.0, 100.0], [80.0, 100.0]], "thickness": 2.0}
    s = scenario([wall], [[-3.5, 20.0], [3.5, 20.0]], [0.0, 112.0], duration=300.0)
    s = s.with_changes(**{"target.safe_radius": 20.0})
    plan = s.compiled.plan(s.initial_state()[0])
    assert plan["path_length_m"] > 2 * 80.0  # round an end, not up to the wall
    m = shoal.simulate(s).metrics
    assert m["all_arrived"] and safe(m)


@pytest.mark.parametrize("maze", [False, True])
def test_a_swarm_on_the_crest_between_two_ways_takes_one(maze):
    """The target lies behind the corner of an L of walls, on its diagonal, and the swarm starts on the
    diagonal too: two ways of one length meet along it. AUVs on that crest must not follow the mean of
    the two ways, into the corner."""
    if maze:  # a 3 × 3 maze of this shape, drawn by the family
        s = maze_scenario(424106, 90.0, cell=30.0, n=4, loops=0.294)
    else:
        corner = [{"type": "wall", "points": [[30.0, 60.0], [30.0, 30.0], [60.0, 30.0]], "thickness": 2.0}]
        s = scenario(corner, [[11.5, 11.5], [18.5, 11.5], [11.5, 18.5], [18.5, 18.5]], [60.0, 60.0], duration=200.0)
    m = shoal.simulate(s).metrics
    assert m["all_arrived"] and safe(m)


@pytest.mark.parametrize("guided", [False, True])
def test_the_assignment_of_goals_is_the_least_sum_of_squared_lengths(guided):
    """CAPT's criterion against an independent oracle: on random open-water instances (7 AUVs, goals
    scattered 30–70 m away, 25 m apart or more) the goals the engine assigns, read from where each AUV
    ends, make Σ‖q_i − g_σ(i)‖² as small as scipy's linear_sum_assignment makes it, and smaller than the
    order the goals were given in."""
    from scipy.optimize import linear_sum_assignment

    paper = shoal.Scenario.load("paper")
    for seed in range(3):
        rng = np.random.default_rng(100 + seed)
        starts = np.array([[12.0 * (k % 4), 12.0 * (k // 4)] for k in range(7)]) + rng.uniform(-2, 2, (7, 2))
        goals: list[np.ndarray] = []
        while len(goals) < 7:
            g = np.array([18.0, 6.0]) + rng.uniform(30.0, 70.0) * np.array([math.cos(a := rng.uniform(0, 2 * math.pi)), math.sin(a)])
            if all(np.linalg.norm(g - h) >= 25.0 for h in goals) and np.min(np.linalg.norm(starts - g, axis=1)) > 20.0:
                goals.append(g)
        goals = np.array(goals)
        data = {"name": "capt", "dim": 2, "integrator": {"dt": 0.02, "duration": 200.0, "record_every": 500},
                "target": {"position": [18.0, 6.0], "safe_radius": 3.0}, "obstacles": [],
                "agents": {"positions": starts.tolist(), "goals": goals.tolist(), "assign_goals": True},
                "controller": paper.controller.model_dump(by_alias=True)}
        if guided:
            data["guidance"] = {}
        run = shoal.simulate(shoal.Scenario.from_dict(data))
        assert run.metrics["outcome"] == "success", run.metrics["stall_events"]
        ends = run.positions[-1]
        sigma = np.argmin(np.linalg.norm(ends[:, None, :] - goals[None, :, :], axis=-1), axis=1)
        assert sorted(sigma) == list(range(7))  # each at a goal of its own
        cost = ((starts[:, None, :] - goals[None, :, :]) ** 2).sum(axis=-1)
        rows, cols = linear_sum_assignment(cost)
        best = float(cost[rows, cols].sum())
        assert float(cost[np.arange(7), sigma].sum()) == pytest.approx(best, abs=7e-4)  # costs in units of 1e-4 m²
        assert best < float(np.trace(cost))  # the order given was not already the best


@pytest.mark.parametrize("resolution", [1.0, 3.0, 8.0])
def test_plan_cells_is_the_plans_grid_without_planning(resolution):
    """The cell count the check for a way sizes its region by, over random traps, 2-D and 3-D."""
    for s in [random_trap(seed) for seed in range(6)] + ([enclosed(3)] if resolution > 1.0 else []):
        s = s.with_changes(**{"guidance.resolution": resolution})
        q = s.initial_state()[0]
        assert s.compiled.plan_cells(q) == s.compiled.plan(q)["cells"]


def ringed_target(gap: float, flyable: bool) -> shoal.Scenario:
    """The target inside a ring of overlapping 5 m discs (radius 40 m) with one gap of about ``gap`` m."""
    obstacles, half, step = [], (gap + 10.0) / 80.0, 9.0 / 40.0
    a = math.pi + half
    while a < 3.0 * math.pi - half:
        obstacles.append({"centre": [200.0 + 40.0 * math.cos(a), 40.0 * math.sin(a)], "radius": 5.0})
        a += step
    return shoal.Scenario.from_dict({"name": "ringed", "target": {"position": [200.0, 0.0]},
                                     "agents": {"grid": {"origin": [0.0, 0.0], "count": 9}}, "obstacles": obstacles,
                                     "guidance": {"flyable": flyable}}, source="ringed.toml")


def test_a_refusal_says_when_the_ways_that_keep_the_clearance_are_ones_the_law_cannot_fly():
    """A 12 m gap keeps the guidance's 2.8 m clearance but not the law's push: refused as a way the law
    cannot fly (flown once flyable is off, as the message says); a 5 m gap keeps no clearance at all."""
    with pytest.raises(shoal.ScenarioError) as e:
        check_reachable(ringed_target(12.0, flyable=True))
    assert "no way the law can fly" in e.value.reason and "guidance.flyable = false" in e.value.reason
    check_reachable(ringed_target(12.0, flyable=False))
    with pytest.raises(shoal.ScenarioError) as e:
        check_reachable(ringed_target(5.0, flyable=True))
    assert "no way keeping 2.8 m from every obstacle" in e.value.reason and "law can fly" not in e.value.reason
