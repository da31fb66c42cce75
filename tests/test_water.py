"""Safety and headway in moving water: the filter reckons over the ground, ORCA too, and a current the
vehicle cannot make good is said before the run (docs/safety.md, docs/currents.md)."""

from __future__ import annotations

import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import shoal
from shoal import AgainstTheCurrent, CurrentWarning, Scenario, simulate

sys.path.insert(0, str(Path(__file__).parent))

VEHICLES = {
    "double_integrator": {"type": "double_integrator", "v_max": 2.0, "a_max": 1.0, "hull_radius": 0.8},
    "surge_yaw": {"type": "surge_yaw", "v_max": 2.0, "a_max": 0.5, "turn_rate_max": 0.5, "hull_radius": 0.8},
}


def field(vehicle: str, current: list[float], seed: int, filtered: bool = True, n: int = 6) -> Scenario:
    """`n` AUVs from rest, pulled across a row of discs to a target 120 m away, in a uniform current."""
    rng = np.random.default_rng(seed)
    discs = [{"type": "disc", "centre": [float(x), float(y)], "radius": float(r)}
             for x, y, r in zip(rng.uniform(30, 90, 8), rng.uniform(-30, 30, 8), rng.uniform(2, 6, 8))]
    starts = [[float(-3.0 * (k % 3)), float(7.0 * (k // 3) - 3.5)] for k in range(n)]
    data = {
        "name": "water", "dim": 2, "seed": seed, "obstacles": discs,
        "integrator": {"dt": 0.05, "duration": 160.0, "record_every": 10},
        "target": {"position": [120.0, 0.0], "safe_radius": 12.0, "settle_radius": 6.0},
        "agents": {"positions": starts},
        "vehicle": VEHICLES[vehicle],
        "current": {"type": "uniform", "velocity": current},
        "controller": shoal.Scenario.load("paper").to_dict()["controller"],
    }
    scenario = Scenario.from_dict(data)
    return scenario.with_changes(**{"safety.filter": {}}) if filtered else scenario


@pytest.mark.parametrize("vehicle", list(VEHICLES))
@pytest.mark.parametrize("seed", range(3))
def test_the_filter_keeps_clear_over_the_ground_in_a_current_of_0_8_top_speed(vehicle, seed):
    angle = 2 * math.pi * (seed + 0.5) / 3
    current = [1.6 * math.cos(angle), 1.6 * math.sin(angle)]  # 0.8 of the top speed
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CurrentWarning)  # some goals lie upstream: slow, and said so
        m = simulate(field(vehicle, current, seed)).metrics
    assert m["collisions"] == 0, m["collision_events"][:3]


def test_without_the_filter_the_current_sets_auvs_onto_the_discs():
    """The case the filter is for: a current behind them, the law alone, and they hit the discs."""
    hits = sum(simulate(field(vehicle, [1.6, 0.0], seed, filtered=False)).metrics["collisions"]
               for vehicle in VEHICLES for seed in range(3))
    assert hits > 0


def test_a_goal_upstream_of_a_current_stronger_than_the_vehicle_is_refused():
    scenario = field("surge_yaw", [-2.5, 0.0], 0)
    with pytest.raises(AgainstTheCurrent) as e:
        simulate(scenario)
    assert e.value.key == "current" and "6 of 6" in e.value.reason
    headway = scenario.compiled.headway(scenario.initial_state()[0])
    assert np.all(headway["no_way"])
    np.testing.assert_allclose(headway["made_good_m_s"], -0.5, rtol=1e-3)  # 2 m/s against 2.5 m/s


def test_a_way_through_a_current_it_cannot_make_good_is_warned_of():
    """A shear across the way: 3 m/s against the vehicles 40 m on, nothing at the start. The run flies (the
    current is not uniform: another way might exist), but says so first."""
    data = field("double_integrator", [0.0, 0.0], 0).to_dict()
    data["current"] = {"type": "shear", "velocity": [0.0, 0.0], "gradient": [-0.075, 0.0], "axis": 0, "origin": 0.0}
    data["integrator"]["duration"] = 5.0
    with pytest.warns(CurrentWarning, match="cannot make good"):
        simulate(Scenario.from_dict(data))


def test_a_current_the_way_can_make_good_in_the_run_s_time_says_nothing():
    with warnings.catch_warnings():
        warnings.simplefilter("error", CurrentWarning)
        simulate(field("double_integrator", [-0.4, 0.0], 0))
    with pytest.warns(CurrentWarning, match="longer than the run"):
        simulate(field("double_integrator", [-0.4, 0.0], 0).with_changes(**{"integrator.duration": 5.0}))


def test_orca_reckons_over_the_ground():
    """In a uniform current ORCA's AUVs still cross to their goals without a collision, swimming (through
    the water) no faster than their top speed: the current is in every velocity it reckons with."""
    from test_orca import crossing

    for current in ([0.5, 0.2], [-0.6, 0.3]):
        data = crossing(4, 3.5, 120.0).to_dict()
        data["current"] = {"type": "uniform", "velocity": current}
        run = simulate(Scenario.from_dict(data))
        assert np.linalg.norm(run.velocities, axis=-1).max() <= 2.0 + 1e-5
        assert run.metrics["arrived"] == 8 and run.metrics["collisions"] == 0


def test_the_damping_reckons_over_the_ground():
    """In a current the damping acts on the velocity over the ground, p + c: an AUV at rest over the
    ground (swimming into the current at −c), alone and far from the obstacles, is commanded only the
    attraction, whatever the water does (damping p, it was pushed downstream by c2γ·c)."""
    scenario = Scenario.load("paper-current")
    terms = [t["type"] for t in scenario.to_dict()["controller"]["terms"]]
    c = np.asarray(scenario.to_dict()["current"]["velocity"], dtype=float)
    q, p = np.array([[250.0, 260.0]]), -c[None, :]
    controller = shoal.Controller(scenario)
    attraction = controller.control_by_term(q, p)[terms.index("exponential_attraction")]
    assert np.linalg.norm(attraction) > 0.1
    np.testing.assert_allclose(controller.control(q, p), attraction, rtol=1e-12, atol=1e-15)


def test_in_a_cross_current_of_0_8_top_speed_the_filtered_fleet_arrives_and_holds_station():
    """A current across the way at 0.8 of the top speed: reckoning over the ground, every double
    integrator makes its way to the target and stays in its safe area, without a collision."""
    scenario = field("double_integrator", [0.0, -1.6], 1).with_changes(**{"integrator.duration": 400.0})
    run = simulate(scenario)
    m = run.metrics
    assert m["collisions"] == 0, m["collision_events"][:3]
    assert m["arrived"] == m["n_agents"]
    final = np.asarray(run.positions)[-1]
    assert np.all(np.linalg.norm(final - [120.0, 0.0], axis=1) <= 12.0)


def remus_fleet(current: list[float], n: int = 4, duration: float = 900.0) -> Scenario:
    """`n` REMUS 100s from rest on a 7 m grid, through the filter along a planned way to a target 200 m off,
    in a uniform current (the defaults otherwise)."""
    return Scenario.from_dict({
        "name": "remus-water", "target": {"position": [200.0, 0.0]},
        "agents": {"grid": {"origin": [0.0, 0.0], "count": n}},
        "vehicle": {"type": "remus100"}, "current": {"type": "uniform", "velocity": current},
        "safety": {"filter": {}}, "guidance": {}, "integrator": {"duration": duration, "record_every": 50},
    })


def test_a_remus_at_rest_in_a_head_current_it_can_beat_makes_way_against_it():
    """A REMUS starts at rest in the water, so the current carries it backwards over the ground. Its
    steerage way is through the water: reckoned over the ground (0.47 m/s astern, below the 0.5 m/s), it
    was sent "ahead" along its drift, which its box (ahead along its heading only) cut to nothing, and
    every AUV drifted off at zero command (0 of 8 in, stalled since t = 0)."""
    run = simulate(remus_fleet([-0.47, 0.0]))  # 0.3 of its 1.569 m/s top speed
    m = run.metrics
    assert m["arrived"] == m["n_agents"] and m["collisions"] == 0, (m["arrived"], m["collision_events"][:2])
    assert np.min(np.asarray(run.positions)[:, :, 0]) > -30.0  # it never drifted far back


def test_a_remus_fleet_holds_at_its_goal_against_a_cross_current():
    """Loitering on its ring at 0.5 m/s over the ground, a REMUS swept along with a 0.47 m/s current swam
    at 0.03 m/s through the water, lost its steerage way and was carried off (0 of 8 in at the end).
    The ring now runs fast enough in a current that the water never leaves it below steerage way."""
    run = simulate(remus_fleet([0.0, 0.47], n=6, duration=1200.0))
    m = run.metrics
    final = np.asarray(run.positions)[-1]
    assert m["arrived"] == m["n_agents"]
    assert np.all(np.linalg.norm(final - [200.0, 0.0], axis=1) <= run.scenario.target.safe_radius)


def test_a_remus_s_time_against_a_current_is_reckoned_at_the_cruise_speed_it_flies():
    """Through the filter a REMUS makes good at most its cruise speed over the ground (0.925 m/s on a 7 m
    grid), not the 1.1 m/s its top speed would make good against 0.47 m/s: 200 m take 216 s, not 182 s,
    so a run of 200 s is said to be too short before it flies (it was not)."""
    scenario = remus_fleet([-0.47, 0.0], n=2, duration=200.0)
    headway = scenario.compiled.headway(scenario.initial_state()[0])
    assert headway["cruise_m_s"] == pytest.approx(0.925, abs=0.001)
    assert np.all(np.asarray(headway["time_s"]) > 200.0)
    with pytest.raises(CurrentWarning, match="cruise speed of 0.925 m/s"):
        from shoal.running.driver import check_current
        with warnings.catch_warnings():
            warnings.simplefilter("error", CurrentWarning)
            check_current(scenario)


def test_a_surge_yaw_fleet_held_at_its_goal_comes_in_whole():
    """Held at its goal (the default), a surge-yaw fleet in still water is slowed only to what stops it at
    the goal, and the law places it there: every AUV in. (Braked to rest wherever each first came within
    the resting region, 6 m, the first two stayed at its edge and the lattice held the rest outside the
    12 m safe area: 4 of 6 in.)"""
    scenario = field("surge_yaw", [0.0, 0.0], 0).with_changes(obstacles=[], **{"integrator.duration": 200.0})
    run = simulate(scenario)
    m = run.metrics
    assert m["collisions"] == 0 and m["in_at_end"] == 6, m["in_at_end"]
    speed = np.linalg.norm(np.asarray(run.velocities)[-1], axis=1)
    assert speed.max() < 0.05  # come to rest


def test_a_surge_yaw_vehicle_facing_the_current_is_not_held_off_the_discs_downstream():
    """A current across the way at 0.8 of the top speed: a surge-yaw AUV holding station faces it, and
    would stop over the ground without turning, so the water carries its stopping path on only for the
    turn it lacks to face the current. (Carried on for half a turn whatever its heading, 10 m, the fleet
    was held 4–12 m up-current of the discs it had to pass: 0 of 6 in.)"""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CurrentWarning)
        m = simulate(field("surge_yaw", [0.0, -1.6], 29).with_changes(**{"integrator.duration": 300.0})).metrics
    assert m["collisions"] == 0, m["collision_events"][:3]
    assert m["in_at_end"] == 6, m["in_at_end"]
