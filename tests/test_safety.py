"""Safety: collisions measured against the required separation and clearance, the safety filter that
keeps them, its program held to a general conic solver, and its guarantee over random swarms and maps."""

from __future__ import annotations

import math

import clarabel
import numpy as np
import pytest
import scipy.sparse as sparse
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

from shoal import Scenario, ScenarioError, simulate
from shoal.errors import Unreachable
from shoal._core import solve_program
from shoal.spec.swarm import swarm_scenario


def filtered(scenario: Scenario, **values) -> Scenario:
    """``scenario`` with the safety filter on (``values`` over the defaults)."""
    data = scenario.to_dict()
    data["safety"] = {**(data.get("safety") or {}), "filter": values}
    return Scenario.from_dict(data, source=f"{scenario.name} (filtered)")


# ---- the program --------------------------------------------------------------------------------------
def conic(normals: np.ndarray, offsets: np.ndarray, target: np.ndarray, radius: float, slack_from: int | None = None):
    """Clarabel's answer to min ‖u − target‖² s.t. normals·u ≤ offsets (+ t from row `slack_from` on, with
    t ≥ 0 minimised first when given), ‖u‖ ≤ radius: (status, u, t)."""
    k, d = normals.shape
    settings_ = clarabel.DefaultSettings()
    settings_.verbose = False
    settings_.tol_gap_abs = settings_.tol_gap_rel = settings_.tol_feas = 1e-10
    relaxed = slack_from is not None
    n = d + relaxed
    rows = [np.hstack([normals, -(np.arange(k) >= slack_from).astype(float)[:, None]]) if relaxed else normals]
    b = [offsets]
    cones = [clarabel.NonnegativeConeT(k)]
    if relaxed:
        rows.append(np.hstack([np.zeros((1, d)), [[-1.0]]]))  # t ≥ 0
        b.append([0.0])
        cones.append(clarabel.NonnegativeConeT(1))
    if math.isfinite(radius):
        rows.append(np.vstack([np.zeros((1, n)), np.hstack([-np.eye(d), np.zeros((d, n - d))])]))
        b.append(np.r_[radius, np.zeros(d)])
        cones.append(clarabel.SecondOrderConeT(d + 1))
    A, b = sparse.csc_matrix(np.vstack(rows)), np.concatenate(b)
    if relaxed:  # the smallest slack first: an LP in (u, t)
        P, q = sparse.csc_matrix((n, n)), np.r_[np.zeros(d), 1.0]
    else:
        P, q = sparse.csc_matrix(2.0 * np.eye(d)), -2.0 * target
    solution = clarabel.DefaultSolver(P, q, A, b, cones, settings_).solve()
    x = np.array(solution.x)
    return str(solution.status), x[:d], (x[d] if relaxed else 0.0)


def random_program(rng: np.random.Generator, d: int):
    k = int(rng.integers(1, 13))
    normals = rng.normal(size=(k, d))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    offsets = rng.normal(0.0, 1.0, size=k)
    target = rng.normal(0.0, 3.0, size=d)
    radius = float(rng.uniform(0.5, 4.0)) if rng.random() < 0.7 else math.inf
    return normals, offsets, target, radius


@pytest.mark.parametrize("d", [2, 3])
def test_the_filter_s_program_equals_a_conic_solver_on_thousands_of_random_sets(d):
    rng = np.random.default_rng(d)
    feasible = relaxed = 0
    for _ in range(2000):
        normals, offsets, target, radius = random_program(rng, d)
        u, outcome = solve_program(normals, offsets.tolist(), target.tolist(), radius)
        u = np.array(u)
        if outcome == "feasible":
            # Exactly feasible, no worse than the solver (to its tolerance), and the same point.
            feasible += 1
            assert np.all(normals @ u <= offsets + 1e-9) and np.linalg.norm(u) <= radius * (1 + 1e-12)
            status, exact, _ = conic(normals, offsets, target, radius)
            assert status in ("Solved", "AlmostSolved")
            assert np.sum((u - target) ** 2) <= np.sum((exact - target) ** 2) + 1e-7
            np.testing.assert_allclose(u, exact, atol=1e-4)
        else:
            # Infeasible (the least common slack is > 0): every constraint, all soft here, gives way by
            # that slack; then the closest point.
            relaxed += 1
            assert outcome == "soft_relaxed"
            _, _, slack = conic(normals, offsets, target, radius, slack_from=0)
            assert slack > 1e-9
            assert np.all(normals @ u <= offsets + slack + 1e-6 * (1 + slack))
            assert np.linalg.norm(u) <= radius * (1 + 1e-9)
            # The least slack leaves a point or a sliver: the solver's closest point at it, to its tolerance.
            _, closest, _ = conic(normals, offsets + slack + 1e-9, target, radius)
            np.testing.assert_allclose(u, closest, atol=2e-3)
    assert feasible > 500 and relaxed > 100  # both branches tried


def test_the_soft_constraints_give_way_before_the_hard_ones():
    # u_x ≤ −1 (hard) with u_x ≥ 1 (soft): the soft one gives way, the hard one holds.
    normals = np.array([[1.0, 0.0], [-1.0, 0.0]])
    u, outcome = solve_program(normals, [-1.0, -1.0], [0.0, 0.0], hard=1)
    assert outcome == "soft_relaxed" and u[0] == pytest.approx(-1.0, abs=1e-9)
    # Hard ones that cannot hold together give way too, by the least common slack: u_x = 0.
    u, outcome = solve_program(normals, [-1.0, -1.0], [0.0, 3.0], hard=2)
    assert outcome == "hard_relaxed" and u == pytest.approx([0.0, 3.0], abs=1e-9)


# ---- collisions measured --------------------------------------------------------------------------
def head_on(filter_: dict | None, **vehicle) -> Scenario:
    """Two AUVs 40 m apart running at each other at 2 m/s along y = 0, each pulled to the other's start."""
    data = {
        "name": "head-on", "dim": 2, "obstacles": [],
        "integrator": {"dt": 0.05, "duration": 40.0, "record_every": 1},
        "target": {"position": [0.0, 0.0], "safe_radius": 1.0},
        "agents": {"positions": [[-20.0, 0.0], [20.0, 0.0]], "velocities": [[2.0, 0.0], [-2.0, 0.0]],
                   "goals": "opposite"},
        "vehicle": {"type": "double_integrator", "hull_radius": 1.0, **vehicle},
        "controller": {"terms": [{"type": "gamma_agent", "c1_gamma": 1.0, "c2_gamma": 0.5}]},
    }
    if filter_ is not None:
        data["safety"] = {"filter": filter_}
    return Scenario.from_dict(data)


def test_a_collision_is_counted_with_who_where_and_when_and_is_not_a_success():
    run = simulate(head_on(None))
    m = run.metrics
    assert m["collisions_between_auvs"] >= 1 and m["collisions_with_obstacles"] == 0
    assert m["min_separation_m"] < 2.0 and m["required_separation_m"] == 2.0  # twice the hull radius
    first = m["collision_events"][0]
    d = np.linalg.norm(run.positions[:, 0] - run.positions[:, 1], axis=1)
    onset = int(np.argmax(d < 2.0))  # the first recorded step closer than the required separation
    assert first["kind"] == "auvs" and first["auvs"] == [0, 1]
    assert first["t_s"] == pytest.approx(run.t[onset]) and first["distance_m"] == pytest.approx(d[onset])
    np.testing.assert_allclose(first["position_m"], run.positions[onset, 0])  # the first AUV's
    assert m["all_arrived"] and not m["safe"] and not m["success"]


def test_the_filter_keeps_the_head_on_pair_apart_and_lets_it_pass():
    m = simulate(head_on({"braking": 1.0}, a_max=2.0)).metrics
    assert m["collisions"] == 0 and m["min_separation_m"] >= 2.0
    assert m["all_arrived"] and m["success"]  # the right-hand rule takes them past each other
    assert m["filter"]["adjusted_steps"] > 0 and m["filter"]["neighbours_relaxed_steps"] == 0


def test_the_paper_without_safety_keeps_its_bits_and_with_the_filter_stays_clear():
    paper = Scenario.load("paper")
    assert paper.safety is None and "filter" not in paper.world()["safety"]
    m = simulate(filtered(paper)).metrics
    assert m["success"] and m["collisions"] == 0
    assert m["min_separation_m"] >= m["required_separation_m"]


def test_bad_filter_values_are_refused_with_their_key():
    with pytest.raises(ScenarioError) as e:
        head_on({"braking": 3.0}, a_max=2.0)
    assert e.value.key == "safety.filter.braking" and "a_max" in e.value.reason
    with pytest.raises(ScenarioError) as e:
        head_on({"turn": 2.0})
    assert e.value.key == "safety.filter.turn"
    with pytest.raises(ScenarioError) as e:
        head_on({"margin": -1.0})
    assert e.value.key == "safety.filter.margin"
    with pytest.raises(ScenarioError) as e:
        head_on({"brakeing": 1.0})
    assert "braking" in str(e.value)  # the close name


# ---- the guarantee --------------------------------------------------------------------------------
@st.composite
def safe_worlds(draw):
    """A random 2-D or 3-D world: N AUVs at rest, pairwise clear of the required separation (plus the
    filter's margin) and of every obstacle, a target, and discs, boxes and convex polygons between."""
    dim = draw(st.sampled_from([2, 3]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    n = draw(st.integers(2, 24))
    hull = float(rng.uniform(0.3, 1.5))
    separation, margin = 2.0 * hull, 0.2
    obstacles = []
    for _ in range(int(rng.integers(0, 6))):
        centre = rng.uniform(-30.0, 30.0, size=dim)
        kind = rng.choice(["disc", "box", "polygon"] if dim == 2 else ["disc", "box"])
        if kind == "disc":
            obstacles.append({"type": "disc", "centre": centre.tolist(), "radius": float(rng.uniform(1, 6))})
        elif kind == "box":
            half = rng.uniform(1.0, 5.0, size=dim)
            obstacles.append({"type": "box", "min": (centre - half).tolist(), "max": (centre + half).tolist()})
        else:
            angles = np.sort(rng.uniform(0, 2 * np.pi, size=int(rng.integers(3, 7))))
            r = rng.uniform(2.0, 6.0)
            vertices = centre + r * np.c_[np.cos(angles), np.sin(angles)]
            obstacles.append({"type": "polygon", "vertices": vertices.tolist()})
    probe = {"name": "probe", "dim": dim, "obstacles": obstacles,
             "integrator": {"dt": 0.05, "duration": 1.0}, "target": {"position": [1000.0] * dim, "safe_radius": 5.0},
             "agents": {"positions": [[1010.0] * dim]}, "vehicle": {"type": "double_integrator"},
             "controller": {"terms": [{"type": "damping", "c2_gamma": 1.0}]}}
    world = Scenario.from_dict(probe).compiled
    starts: list[np.ndarray] = []
    for _ in range(4000):
        if len(starts) == n:
            break
        x = rng.uniform(-40.0, 40.0, size=dim)
        clearance = world.nearest_obstacle(x[None, :])[0][0]
        if clearance > hull + margin + 0.5 and all(np.linalg.norm(x - y) > separation + margin + 0.5 for y in starts):
            starts.append(x)
    target = rng.uniform(-40.0, 40.0, size=dim)
    for _ in range(4000):  # in open water: a target within the clearance of an obstacle is refused
        if world.nearest_obstacle(target[None, :])[0][0] > hull + margin + 0.5:
            break
        target = rng.uniform(-40.0, 40.0, size=dim)
    return {"dim": dim, "obstacles": obstacles, "starts": np.array(starts), "target": target, "hull": hull,
            "a_max": float(rng.uniform(0.5, 3.0)), "v_max": float(rng.uniform(1.0, 4.0)), "seed": seed}


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(safe_worlds())
def test_from_a_safe_start_the_filter_never_lets_a_collision_happen(world):
    scenario = Scenario.from_dict({
        "name": "random", "dim": world["dim"], "obstacles": world["obstacles"],
        "integrator": {"dt": 0.05, "duration": 60.0, "record_every": 20},
        "target": {"position": world["target"].tolist(), "safe_radius": 5.0},
        "agents": {"positions": world["starts"].tolist()},
        "vehicle": {"type": "double_integrator", "a_max": world["a_max"], "v_max": world["v_max"],
                    "hull_radius": world["hull"]},
        # A law that pushes straight at the target through everything: only the filter keeps them apart.
        "controller": {"terms": [{"type": "gamma_agent", "c1_gamma": 3.0, "c2_gamma": 0.5}]},
        "safety": {"filter": {}},
    })
    try:
        m = simulate(scenario, threads=1).metrics
    except Unreachable:  # obstacles that close every way to the target: refused before flying
        reject()
    assert m["collisions"] == 0, m["collision_events"][:3]
    # None: no two AUVs ever came within the neighbour range; no obstacle: no clearance to keep
    assert (m["min_separation_m"] or math.inf) >= m["required_separation_m"]
    assert (m["min_clearance_m"] or math.inf) >= m["required_clearance_m"]


def test_the_filtered_swarm_has_the_same_bits_on_any_thread_count():
    scenario = filtered(swarm_scenario(300, 12, seed=3).with_changes(**{"integrator.duration": 40.0}))
    one, two = simulate(scenario, threads=1), simulate(scenario, threads=2)
    np.testing.assert_array_equal(one.positions, two.positions)
    assert one.metrics == two.metrics and one.metrics["filter"]["adjusted_steps"] > 0


def test_acoustic_links_with_the_filter_keep_the_paper_clear():
    m = simulate(filtered(Scenario.load("paper-acoustic"))).metrics
    assert m["collisions"] == 0 and m["min_separation_m"] >= m["required_separation_m"]


@pytest.mark.parametrize("seed", [2, 19])
def test_the_paper_s_fast_starts_jittered_stay_clear_under_the_default_braking(seed):
    # Starts at up to 19 m/s a few metres apart: braking at 2 m/s², these two collided within 0.7 s
    scenario = filtered(Scenario.load("paper")).with_changes(**{"agents.position_jitter": 1.0, "seed": seed})
    q, p = scenario.initial_state()
    fastest = np.linalg.norm(p, axis=1).max()
    resolved = scenario.world()["safety"]["filter"]
    assert resolved["braking"] == pytest.approx(fastest**2 / 20.0) and resolved["lookahead"] == pytest.approx(20.0)
    m = simulate(scenario).metrics
    assert m["collisions"] == 0 and m["all_arrived"]


# ---- the swarm family at scale ------------------------------------------------------------------------
@pytest.mark.parametrize("n, obstacles, seed", [(100, 20, 0), (150, 25, 13)])
def test_the_swarm_family_arrives_in_full_without_a_collision(n, obstacles, seed):
    m = simulate(swarm_scenario(n, obstacles, seed)).metrics
    assert m["collisions"] == 0 and m["min_separation_m"] >= m["required_separation_m"]
    assert m["min_clearance_m"] >= m["required_clearance_m"]
    assert m["arrived"] == n and m["success"]


def test_the_swarm_family_without_filter_and_guidance_is_the_paper_s_law_alone():
    plain = swarm_scenario(100, 20, 0, filtered=False, guided=False)
    assert plain.safety is None or plain.safety.filter is None
    assert plain.guidance is None
    m = simulate(plain).metrics
    # the paper's law alone leaves AUVs behind the obstacles, and comes within 0.8 m of a surface
    assert m["arrived"] < 100 and not m["success"]


def test_the_settling_region_stops_the_pull_inside_it_as_the_reference_does():
    from shoal import reference
    from shoal._core import Controller, World

    scenario = swarm_scenario(30, 0, 0, filtered=False, guided=False)
    g, radius = np.array(scenario.target.position), scenario.target.settle_radius
    rng = np.random.default_rng(2)
    q = g + rng.uniform(-2 * radius, 2 * radius, size=(30, 2))
    p = rng.normal(0.0, 1.0, size=(30, 2))
    inside = np.linalg.norm(q - g, axis=1) <= radius
    assert 0 < inside.sum() < 30
    u = Controller(World(scenario.world_json())).control(q, p)
    oracle = reference.control(q, p, scenario.world())
    np.testing.assert_allclose(u, oracle, rtol=1e-12, atol=1e-12)
    # inside the region only the formation and the damping act: no pull toward the target
    without_target = reference.control(q, p, {**scenario.world(), "terms": [
        t for t in scenario.world()["terms"] if t["type"] != "exponential_attraction"]})
    np.testing.assert_allclose(oracle[inside], without_target[inside], atol=1e-12)


def test_the_cli_turns_the_swarm_s_filter_and_guidance_off_and_refuses_them_elsewhere(tmp_path):
    from shoal.cli import main

    out = tmp_path / "runs"
    assert main(["run", "swarm", "--n", "20", "--no-filter", "--no-guidance", "--no-figures", "--out", str(out),
                 "--set", "integrator.duration=1.0"]) == 0
    written = Scenario.load(out / "swarm" / "scenario.toml")
    assert written.guidance is None and (written.safety is None or written.safety.filter is None)
    assert main(["run", "paper", "--no-filter", "--out", str(out)]) == 2


# ---- ORCA and the Circle ----------------------------------------------------------------------------
def test_orca_gives_rvo2_s_velocities():
    pyrvo = pytest.importorskip("pyrvo")
    import json

    from shoal._core import Controller, World

    rng = np.random.default_rng(1)
    for _ in range(20):
        n = int(rng.integers(2, 12))
        q = rng.uniform(0, 12, size=(n, 2))
        p = rng.normal(0, 1, size=(n, 2))
        goal = rng.uniform(-20, 30, size=(n, 2))
        dt, r, vmax = 0.25, 0.5, 2.0
        sim = pyrvo.RVOSimulator(dt, 15.0, 10, 10.0, 10.0, r, vmax)
        for i in range(n):
            sim.add_agent(tuple(q[i]))
            sim.set_agent_velocity(i, tuple(p[i]))
            g = goal[i] - q[i]
            sim.set_agent_pref_velocity(i, tuple(g / np.linalg.norm(g) if g @ g > 1 else g))
        sim.do_step()
        rvo = np.array([[sim.get_agent_velocity(i).x, sim.get_agent_velocity(i).y] for i in range(n)])
        world = {"dim": 2, "dt": dt, "target": {"position": [0, 0], "safe_radius": 1}, "obstacles": [],
                 "terms": [{"type": "orca", "radius": r, "max_speed": vmax, "preferred_speed": 1.0,
                            "neighbour_distance": 15.0, "max_neighbours": 10, "time_horizon": 10.0,
                            "time_horizon_obstacles": 10.0, "time_step": dt}],
                 "goals": goal.tolist()}
        u = Controller(World(json.dumps(world))).control(np.ascontiguousarray(q), np.ascontiguousarray(p))
        np.testing.assert_allclose(p + u * dt, rvo, atol=1e-4)  # RVO2 computes in single precision


@pytest.mark.slow
def test_the_circle_passes_with_the_filter():
    circle = Scenario.load("circle")
    run = simulate(circle)
    m = run.metrics
    within = np.linalg.norm(run.positions[-1] - circle.goals(), axis=1)
    assert (within <= 1.5).all() and m["min_separation_m"] >= 3.0 and m["collisions"] == 0


# ---- collisions between steps ------------------------------------------------------------------------
def coasting(positions: list, velocities: list, dt: float, obstacles: list, duration: float = 6.0) -> Scenario:
    """AUVs coasting at their start velocities (a damping of zero is the whole law), hull radius 0.8 m."""
    return Scenario.from_dict({
        "name": "coasting", "dim": 2, "obstacles": obstacles,
        "integrator": {"dt": dt, "duration": duration, "record_every": 1},
        "target": {"position": [100.0, 0.0], "safe_radius": 1.0},
        "agents": {"positions": positions, "velocities": velocities},
        "vehicle": {"type": "double_integrator", "hull_radius": 0.8},
        "controller": {"terms": [{"type": "damping", "c2_gamma": 0.0}]},
    })


@pytest.mark.parametrize("wall", [{"type": "box", "min": [10.0, -20.0], "max": [12.0, 20.0]},
                                  {"type": "wall", "points": [[11.0, -20.0], [11.0, 20.0]], "thickness": 2.0}],
                         ids=["box", "wall"])
def test_an_auv_stepping_through_a_thin_wall_between_steps_collides(wall):
    """9 m/s with dt = 0.5 s: 4.5 m a step, through a 2 m wall without a step inside it."""
    run = simulate(coasting([[0.0, 0.0]], [[9.0, 0.0]], 0.5, [wall]))
    x = run.positions[:, 0, 0]
    assert not np.any((x > 10.0 - 0.8) & (x < 12.0 + 0.8))  # no instant within the clearance of it
    m = run.metrics
    assert m["collisions_with_obstacles"] == 1 and not m["success"]
    event = m["collision_events"][0]
    assert event["kind"] == "obstacle" and event["clearance_m"] < 0.0  # it passed through the wall


def test_two_auvs_passing_through_each_other_between_steps_collide():
    """Head-on at 10 m/s each, 0.3 m apart sideways, dt = 0.5 s: they swap sides between two steps."""
    run = simulate(coasting([[0.0, 0.0], [45.0, 0.3]], [[10.0, 0.0], [-10.0, 0.0]], 0.5, []))
    gap = np.linalg.norm(run.positions[:, 0] - run.positions[:, 1], axis=1)
    assert gap.min() > 5.0  # never close at an instant
    m = run.metrics
    assert m["collisions_between_auvs"] == 1 and m["collision_events"][0]["distance_m"] == pytest.approx(0.3)


def test_a_step_that_keeps_clear_counts_nothing():
    run = simulate(coasting([[0.0, 3.0]], [[9.0, 0.0]], 0.5, [{"type": "box", "min": [10.0, -20.0], "max": [12.0, 1.0]}]))
    assert run.metrics["collisions"] == 0


# ---- vehicles that swim along their heading -----------------------------------------------------------
@pytest.mark.parametrize("angle", [180.0, 135.0, 90.0])
@pytest.mark.parametrize("offset", [0.0, 1.0, 3.0])
def test_the_filter_keeps_crossing_torpedoes_apart_with_what_they_can_do(angle, offset):
    """Two surge-yaw AUVs (top speed 1.5 m/s, 0.1 m/s² of surge, 0.3 rad/s of turn: a REMUS 100's guidance
    limits) crossing at `angle`, each pulled through the other's start: the filter brakes and turns each
    within its box (never backwards, never sliding) and they never come within the separation."""
    a = math.radians(angle)
    way = np.array([math.cos(a), math.sin(a)])  # the second AUV's, through (0, offset)
    starts = [[-30.0, 0.0], (np.array([0.0, offset]) - 30.0 * way).tolist()]
    velocities = [[1.4, 0.0], (1.4 * way).tolist()]
    goals = [[30.0, 0.0], (np.array([0.0, offset]) + 30.0 * way).tolist()]
    run = simulate(Scenario.from_dict({
        "name": "crossing", "dim": 2, "obstacles": [],
        "integrator": {"dt": 0.05, "duration": 120.0, "record_every": 1},
        "target": {"position": [30.0, 0.0], "safe_radius": 1.0},
        "agents": {"positions": starts, "velocities": velocities, "goals": goals},
        "vehicle": {"type": "surge_yaw", "v_max": 1.5, "a_max": 0.1, "turn_rate_max": 0.3, "hull_radius": 0.8},
        "controller": {"terms": [{"type": "gamma_agent", "c1_gamma": 0.2, "c2_gamma": 0.15}]},  # 1.33 m/s cruise
        "safety": {"filter": {}},
    }))
    gap = np.linalg.norm(run.positions[:, 0] - run.positions[:, 1], axis=-1)
    assert run.metrics["collisions"] == 0 and gap.min() >= 1.6
    assert gap.min() < 3.5  # they did meet: the filter had work to do
    arrived = np.linalg.norm(run.positions[-1] - goals, axis=-1) < 1.0
    # Exactly head-on and mirror-symmetric, the two stop nose to nose (docs/safety.md, failure modes); any
    # asymmetry lets them pass.
    assert arrived.all() or (angle, offset) == (180.0, 0.0)
    speed = np.linalg.norm(run.velocities, axis=-1)
    assert speed.max() <= 1.5 + 1e-12  # within its top speed, and (its model) never backwards
    heading = np.arctan2(run.velocities[..., 1], run.velocities[..., 0])
    turn = np.abs(np.angle(np.exp(1j * np.diff(heading, axis=0))))[speed[1:] > 0.05]
    assert turn.max() <= 0.3 * 0.05 + 1e-9  # it turned no faster than it can


def test_a_torpedo_s_box_is_its_surge_and_turn_limits():
    """What the filter may ask of a surge-yaw vehicle: the box of its surge limit along its course and its
    turn limit across it (s·ψ̇_max), none backwards; a point mass keeps its ball (shoal._core's capability)."""
    from shoal._core import vehicle_capability

    torpedo = vehicle_capability('{"type": "surge_yaw", "v_max": 2.0, "a_max": 0.5, "turn_rate_max": 0.4}', 2)
    assert torpedo["braking"] == 0.5 and torpedo["heading"]["turn_rate"] == 0.4 and torpedo["heading"]["radius"] == 0.0
    point = vehicle_capability('{"type": "double_integrator", "a_max": 1.5}', 2)
    assert point["heading"] is None and point["braking"] == 1.5 and point["lag"] == 0.0
    # A REMUS 100 brakes and turns as its guidance's reference does, after its propeller's lag, and turns
    # only as it moves: on a radius of its top speed over its reference's turn rate.
    remus = Scenario.load("paper-remus").vehicle_capability
    assert remus["braking"] == 0.1 and remus["lag"] == 1.0
    assert remus["heading"]["radius"] == pytest.approx(remus["v_max"] / 0.3) and 1.5 < remus["v_max"] < 1.6
    # Below its steerage way it may back, at up to its reference's speed astern; a surge-yaw vehicle never.
    assert remus["heading"]["astern"] == 0.3 and remus["heading"]["loiter"] == 0.5
    assert torpedo["heading"]["astern"] == 0.0 and torpedo["heading"]["steerage"] == 0.0


def test_a_dense_fast_swarm_s_crossings_between_steps_are_all_counted():
    """600 AUVs 2 m apart at 60 m/s with dt = 1 s: the step's reach holds more AUVs than a cell of the
    neighbour search may (all 600 end the step within one), so the pairs are searched one by one, while a
    file of 25 flies back through the block. Every pair that closes below the separation over the step is
    counted, held to a direct computation over every pair's relative motion."""
    block = [[2.0 * (k % 25), 2.0 * (k // 25)] for k in range(600)]
    file = [[150.0 + 2.0 * k, 11.0] for k in range(25)]  # 1 m off two of the block's rows
    velocities = [[60.0, 0.0]] * 600 + [[-60.0, 0.0]] * 25
    run = simulate(coasting(block + file, velocities, 1.0, [], duration=1.0))
    q = run.positions
    start = q[0][:, None] - q[0][None]
    motion = (q[1][:, None] - q[1][None]) - start
    along = -np.einsum("ijk,ijk->ij", start, motion) / np.maximum(np.einsum("ijk,ijk->ij", motion, motion), 1e-300)
    gap = np.linalg.norm(start + np.clip(along, 0.0, 1.0)[..., None] * motion, axis=-1)
    expected = int(np.triu(gap < 1.6 - 1e-3, 1).sum())  # one step from a safe start: each is an onset
    assert expected >= 25
    assert run.metrics["collisions_between_auvs"] == expected
