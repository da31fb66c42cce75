"""No silent stall (docs/planning.md, "Stalls"): AUVs that stop short of their goal are found, and the
run says which, where, since when and why, in metrics.json and in `shoal run`'s summary."""

from __future__ import annotations

import json
import math
import re
from types import SimpleNamespace

import pytest

import shoal
from shoal.cli.main import main
from shoal.cli.run import stall_lines
from shoal.running.driver import unguided_plan


def trapped() -> shoal.Scenario:
    """`wall-trap` without its escape: the paper's law holds the three AUVs in front of the discs."""
    data = shoal.Scenario.load("wall-trap").model_dump(by_alias=True)
    data["controller"].pop("escape", None)
    data.get("provenance", {}).pop("controller.escape", None)
    data["integrator"] |= {"duration": 120.0, "record_every": 100}
    return shoal.Scenario.from_dict(data)


def test_auvs_held_in_a_local_minimum_are_reported_stalled_with_where_and_why():
    m = shoal.simulate(trapped()).metrics
    assert m["outcome"] == "stalled" and not m["success"]
    assert m["stalled"] == [0, 1, 2]
    lasting = [e for e in m["stall_events"] if e["ended_s"] is None]
    assert sorted(a for e in lasting for a in e["auvs"]) == [0, 1, 2]
    for e in lasting:
        assert 30.0 <= e["since_s"] < 120.0 - 30.0  # a window of no progress, within the run
        assert 80.0 < e["position_m"][1] < 100.0  # below the discs' row at y = 100 m
        assert "obstacle" in e["cause"] and e["recovery"].startswith("none")


def test_a_stall_the_escape_ends_is_recorded_and_ended():
    """With its escape, `wall-trap`'s AUVs are held, then led round: each stall ends, the run succeeds."""
    m = shoal.simulate("wall-trap", record_every=500).metrics
    assert m["outcome"] == "success" and m["stalled"] == []
    assert m["stall_events"] and all(e["since_s"] < e["ended_s"] for e in m["stall_events"])


def test_the_run_summary_names_the_stall(tmp_path, capsys):
    path = tmp_path / "trapped.toml"
    path.write_text(trapped().to_toml(), encoding="utf-8")
    assert main(["run", str(path), "--out", str(tmp_path / "runs"), "--no-figures"]) == 0
    out = capsys.readouterr().out
    assert "stalled" in out and "obstacle" in out
    metrics = json.loads((tmp_path / "runs" / "wall-trap" / "metrics.json").read_text(encoding="utf-8"))
    assert metrics["outcome"] == "stalled" and metrics["stalled"] == [0, 1, 2]
    assert metrics["in_at_end"] == 0 and not metrics["all_in_at_end"]


def test_the_summary_names_an_auv_out_at_the_end_whose_stalls_had_ended():
    """A user's AUV was held 670 s against an obstacle, moved on and was still out when the run ended: the
    summary said nothing, since only stalls lasting to the end were printed."""
    metrics = {"arrival_time_s": [10.0, None, 12.0], "pushed_out": [2], "stall_events": [
        {"auvs": [1], "position_m": [1.0, 2.0], "since_s": 100.0, "ended_s": 400.0, "cause": "against obstacle 0",
         "recovery": "none"},
        {"auvs": [1], "position_m": [5.0, 2.0], "since_s": 500.0, "ended_s": 550.0, "cause": "in front of obstacle 2",
         "recovery": "none"},
        {"auvs": [0], "position_m": [0.0, 0.0], "since_s": 1.0, "ended_s": 5.0, "cause": "held", "recovery": "none"}]}
    assert stall_lines([SimpleNamespace(name="w", metrics=metrics)]) == [
        "w: AUV 1, not in at the end, was stalled 350 s in all (2 times), longest from t = 100 to 400 s at "
        "(1.0, 2.0) m, against obstacle 0; recovery: none"]


def _base(**changes) -> dict:
    return {"name": "x", "target": {"position": [100.0, 0.0]}, "agents": {"positions": [[0.0, 0.0], [0.0, 10.0]]},
            **changes}


def test_a_target_or_goal_inside_an_obstacle_is_refused_naming_it():
    with pytest.raises(shoal.ScenarioError) as e:
        shoal.Scenario.from_dict(_base(obstacles=[{"type": "box", "centre": [100.0, 0.0], "size": [20.0, 20.0]}]))
    assert e.value.key == "target.position" and "inside obstacle 0 (box)" in e.value.reason
    goals = {"positions": [[0.0, 0.0], [0.0, 10.0]], "goals": [[50.0, 0.0], [80.0, 0.0]]}
    with pytest.raises(shoal.ScenarioError) as e:
        shoal.Scenario.from_dict(_base(agents=goals, obstacles=[{"centre": [80.0, 0.0], "radius": 5.0}]))
    assert e.value.key == "agents.goals[1]"
    # A moving obstacle passes: a target it covers at t = 0 is not refused.
    shoal.Scenario.from_dict(_base(obstacles=[{"centre": [100.0, 5.0], "radius": 10.0, "velocity": [0.0, 1.0]}]))


def test_a_start_within_the_required_clearance_is_refused_unless_the_clearance_allows_it():
    near = _base(obstacles=[{"centre": [0.0, -5.5], "radius": 5.0}])
    with pytest.raises(shoal.ScenarioError) as e:
        shoal.Scenario.from_dict(near)
    assert e.value.key == "agents.positions[0]" and "within the required clearance" in e.value.reason
    shoal.Scenario.from_dict(near | {"safety": {"clearance": 0.3}})  # docked, as the user says


def test_a_start_walled_in_is_refused_before_flying_without_guidance(tmp_path):
    box = [[-10.0, -10.0], [10.0, -10.0], [10.0, 20.0], [-10.0, 20.0], [-10.0, -10.0]]
    walled = shoal.Scenario.from_dict(_base(obstacles=[{"type": "wall", "points": box, "thickness": 1.0}]))
    with pytest.raises(shoal.Unreachable) as e:
        shoal.simulate(walled)
    assert "2 of 2 AUVs have no way" in str(e.value)
    path = tmp_path / "walled.toml"
    path.write_text(walled.to_toml(), encoding="utf-8")
    assert main(["run", str(path), "--out", str(tmp_path / "runs"), "--no-figures"]) == 2
    assert not (tmp_path / "runs" / "x").exists()


def test_a_safe_area_too_small_for_the_swarm_or_one_goal_is_refused_naming_it():
    grid = {"grid": {"origin": [-20.0, 0.0], "count": 30}}
    with pytest.raises(shoal.ScenarioError) as e:
        shoal.Scenario.from_dict(_base(agents=grid, target={"position": [0.0, 200.0], "safe_radius": 5.0}))
    assert e.value.key == "target.safe_radius" and e.value.value == 5.0
    assert "30 AUVs" in e.value.reason and "formation's spacing d = 7 m" in e.value.reason
    # Room for the lattice by area (N·(d/2)² ≤ (R + d/2)²): 30 AUVs need 15.7 m.
    shoal.Scenario.from_dict(_base(agents=grid, target={"position": [0.0, 200.0], "safe_radius": 16.0}))
    # Goals of their own: counted per goal point, at the required separation (2 × 0.8 m).
    starts = [[float(x), 0.0] for x in range(0, 80, 8)]
    crowded = {"positions": starts, "goals": [[0.0, 100.0]] * 10}
    with pytest.raises(shoal.ScenarioError) as e:
        shoal.Scenario.from_dict(_base(agents=crowded, target={"position": [0.0, 50.0], "safe_radius": 1.0}))
    assert e.value.key == "target.safe_radius" and "the 10 AUVs that share one goal" in e.value.reason
    shoal.Scenario.from_dict(_base(agents=crowded, target={"position": [0.0, 50.0], "safe_radius": 2.0}))


def test_a_start_docked_against_a_quay_flies_with_the_key_and_a_warning():
    quay = _base(obstacles=[{"type": "box", "min": [-40.0, -10.0], "max": [40.0, -0.5]}],
                 target={"position": [0.0, 60.0], "safe_radius": 15.0}, guidance={}, safety={"filter": {}},
                 integrator={"duration": 150.0, "record_every": 100})
    with pytest.raises(shoal.ScenarioError) as e:
        shoal.Scenario.from_dict(quay)
    assert e.value.key == "agents.positions[0]" and "agents.docked = true" in e.value.reason
    quay["agents"] = {"positions": [[-3.5, 0.0], [3.5, 0.0]], "docked": True}
    with pytest.warns(shoal.DockedWarning, match="2 AUVs start docked"):
        docked = shoal.Scenario.from_dict(quay)
    m = shoal.simulate(docked).metrics
    assert m["outcome"] == "success" and m["collisions"] == 0
    # Inside an obstacle is no dock.
    quay["agents"]["positions"][0] = [-3.5, -1.0]
    with pytest.raises(shoal.ScenarioError, match="inside obstacle 0"):
        shoal.Scenario.from_dict(quay)


def test_a_start_walled_in_is_refused_in_3d_without_guidance():
    walls = [{"type": "box", "min": lo, "max": hi} for lo, hi in (
        ([-12.0, -12.0, -32.0], [12.0, -10.0, -8.0]), ([-12.0, 10.0, -32.0], [12.0, 12.0, -8.0]),
        ([-12.0, -12.0, -32.0], [-10.0, 12.0, -8.0]), ([10.0, -12.0, -32.0], [12.0, 12.0, -8.0]),
        ([-12.0, -12.0, -10.0], [12.0, 12.0, -8.0]), ([-12.0, -12.0, -32.0], [12.0, 12.0, -30.0]))]
    cave = {"name": "cave", "dim": 3, "target": {"position": [0.0, 100.0, -20.0], "safe_radius": 10.0},
            "obstacles": walls, "agents": {"positions": [[0.0, 0.0, -20.0], [0.0, 50.0, -20.0]]}}
    with pytest.raises(shoal.Unreachable) as e:
        shoal.simulate(shoal.Scenario.from_dict(cave))
    assert "1 of 2 AUVs have no way" in str(e.value)
    cave["obstacles"] = walls[:-1]  # the cave's floor removed: a way out beneath
    plan = unguided_plan(shoal.Scenario.from_dict(cave))
    assert plan is not None and plan["reachable"].all()
    shoal.simulate(shoal.Scenario.from_dict(cave | {"integrator": {"duration": 1.0}}))  # flies: not refused


def _gaps(recover: bool) -> shoal.Scenario:
    """A row of discs with 8 m gaps across the way, planned through as if the law could fly them
    (`guidance.flyable = false`): the paper's repulsion holds the AUVs in front of the gaps."""
    return shoal.Scenario.from_dict({
        "name": "gaps", "target": {"position": [0.0, 130.0], "safe_radius": 15.0},
        "obstacles": [{"centre": [float(x), 60.0], "radius": 5.0} for x in range(-54, 55, 18)],
        "agents": {"positions": [[-3.5, 0.0], [3.5, 0.0], [0.0, 6.0]]},
        "guidance": {"flyable": False}, "stall": {"recover": recover},
        "integrator": {"duration": 400.0, "record_every": 200}})


def test_a_stall_in_front_of_a_gap_is_recovered_from_by_planning_again_with_it_closed():
    m = shoal.simulate(_gaps(recover=True)).metrics
    assert m["outcome"] == "success" and m["collisions"] == 0
    recovered = [e for e in m["stall_events"] if e["recovery"].startswith("planned again")]
    assert recovered and all("gap between obstacles" in e["cause"] and e["ended_s"] is not None for e in recovered)
    held = shoal.simulate(_gaps(recover=False)).metrics
    assert held["outcome"] == "stalled" and held["arrived"] == 0


def test_auvs_that_come_in_out_of_order_take_their_own_goals_through_the_others():
    """Seven AUVs on a hexagonal lattice of the formation's spacing, each at a neighbour's goal: the
    formation holds a lattice in whatever order it came, so it gives way to goals of their own."""
    ring = [[7.0 * math.cos(k * math.pi / 3), 7.0 * math.sin(k * math.pi / 3)] for k in range(6)]
    goals = [[0.0, 0.0]] + ring
    starts = [goals[1], goals[0]] + goals[2:4] + [goals[5], goals[4]] + goals[6:]
    data = {"name": "order", "target": {"position": [0.0, 40.0], "safe_radius": 2.0},
            "agents": {"positions": starts, "goals": goals}, "safety": {"filter": {}}, "guidance": {},
            "integrator": {"duration": 200.0, "record_every": 200}}
    m = shoal.simulate(shoal.Scenario.from_dict(data)).metrics
    assert m["outcome"] == "success" and m["collisions"] == 0


def _full(recover: bool) -> shoal.Scenario:
    """19 AUVs on the formation's hexagonal lattice fill a safe area of 15 m round the target; a 20th
    comes from 24 m: the lattice's repulsion (3–5 m/s² within the spacing) holds it out against the
    attraction, though the area holds 27 AUVs by area."""
    ring = [[r * math.cos(k * math.pi / 3 + a), r * math.sin(k * math.pi / 3 + a)]
            for r, a in ((7.0, 0.0), (14.0, 0.0), (12.12, math.pi / 6)) for k in range(6)]
    data = {"name": "full", "target": {"position": [0.0, 0.0], "safe_radius": 15.0},
            "agents": {"positions": [[0.0, 0.0]] + ring + [[0.0, -24.0]]}, "safety": {"filter": {}},
            "guidance": {}, "stall": {"recover": recover}, "integrator": {"duration": 150.0, "record_every": 500}}
    return shoal.Scenario.from_dict(data)


def test_an_auv_held_outside_a_full_safe_area_is_let_in_by_those_that_have_arrived():
    held = shoal.simulate(_full(recover=False)).metrics
    assert held["outcome"] == "stalled" and held["stalled"] == [19]
    assert "no room left" in held["stall_events"][0]["cause"]
    m = shoal.simulate(_full(recover=True)).metrics
    assert m["outcome"] == "success" and m["collisions"] == 0 and m["arrived"] == 20
    let_in = [e for e in m["stall_events"] if e["recovery"].startswith("let in")]
    assert [e["auvs"] for e in let_in] == [[19]] and let_in[0]["ended_s"] is not None


def test_a_lasting_stall_is_one_event_though_its_description_changes():
    """Held outside the full safe area without recovery, the 20th AUV is one stall to the end, examined
    again every window: its distance from the goal, in the cause, changes by a few centimetres (18.1 m,
    then 18.0 m), which once made a new event at each change."""
    held = shoal.simulate(_full(recover=False)).metrics
    events = [e for e in held["stall_events"] if 19 in e["auvs"]]
    assert len(events) == 1, events
    assert events[0]["ended_s"] is None and "no room left" in events[0]["cause"]


def test_an_auv_pushed_out_of_its_safe_area_at_the_end_is_no_success():
    """An AUV arrives at 46 s; a disc then comes to rest on the target and pushes it out, 13 m off, to the
    end of the run. It arrived once, but is not in at the end: the run is no success, its outcome says it
    stalled, `pushed_out` names it, and the summary says both figures."""
    from rich.console import Console

    from shoal.cli.run import summary_table

    data = {"name": "pushed", "target": {"position": [60.0, 0.0], "safe_radius": 3.0},
            "agents": {"positions": [[0.0, 0.0]]},
            "obstacles": [{"centre": [60.0, 40.0], "radius": 4.0, "waypoints": [[60.0, 60.0, 40.0], [80.0, 60.0, 0.0]]}],
            "integrator": {"duration": 150.0, "record_every": 100}}
    run = shoal.simulate(shoal.Scenario.from_dict(data))
    console = Console(width=200, record=True)
    console.print(summary_table([run]))
    assert "1/1, 0 in at end" in console.export_text()  # the summary says both
    m = run.metrics
    assert m["all_arrived"] and m["arrived"] == 1 and m["arrival_time_s"][0] < 60.0
    assert not m["all_in_at_end"] and m["in_at_end"] == 0 and m["pushed_out"] == [0]
    assert m["collisions"] == 0 and not m["success"]
    assert m["outcome"] == "stalled" and m["stalled"] == [0]
    # Without the disc it stays in: a success, every AUV in at the end.
    data["obstacles"] = []
    m = shoal.simulate(shoal.Scenario.from_dict(data)).metrics
    assert m["success"] and m["outcome"] == "success" and m["in_at_end"] == 1 and m["pushed_out"] == []


def _hole(recover: bool) -> shoal.Scenario:
    """Six AUVs settled at goals of their own on a hexagon of the formation's spacing round a hole, where a
    seventh starts with its goal 100 m beyond: its formation term binds it to them, and they, settled
    without it, hold still. A disc 90 m off to the side bounds their goal region short of the seventh's
    goal, so that goal makes a region of its own (without the disc the seven goals are one region, and the
    seventh, within it, is steered without the formation term from the start); its way keeps 85 m from
    the disc. The two of the six ahead of it step aside to make room and hold off its line; its formation
    term still binds it among the six."""
    ring = [[7.0 * math.cos(k * math.pi / 3), 7.0 * math.sin(k * math.pi / 3)] for k in range(6)]
    data = {"name": "hole", "target": {"position": [0.0, 100.0], "safe_radius": 2.0},
            "obstacles": [{"centre": [-90.0, 0.0], "radius": 5.0}],
            "agents": {"positions": ring + [[0.0, 0.0]], "goals": ring + [[0.0, 100.0]]},
            "safety": {"filter": {}}, "guidance": {}, "stall": {"recover": recover},
            "integrator": {"duration": 150.0, "record_every": 500}}
    return shoal.Scenario.from_dict(data)


def test_an_auv_held_among_auvs_settled_at_their_own_goals_is_let_through():
    held = shoal.simulate(_hole(recover=False)).metrics
    assert held["outcome"] == "stalled" and held["stalled"] == [6] and held["arrived"] == 6
    # Six, or five: one of the two making room, swinging about its goal, may be counted out that instant.
    cause = held["stall_events"][0]["cause"]
    assert re.match(r"held among [56] AUVs that have arrived at their own goals", cause), cause
    m = shoal.simulate(_hole(recover=True)).metrics
    assert m["outcome"] == "success" and m["collisions"] == 0 and m["arrived"] == 7
    let_through = [e for e in m["stall_events"] if e["recovery"].startswith("let through")]
    assert [e["auvs"] for e in let_through] == [[6]] and let_through[0]["ended_s"] is not None


def test_an_auv_stalled_alone_in_open_water_is_not_said_to_be_held_by_others():
    """One AUV under a law without attraction, nothing near: it stalls where it starts, and the cause
    says it is alone in open water (it said "held by the other AUVs")."""
    data = shoal.Scenario.load("paper").model_dump(by_alias=True)
    data["controller"]["terms"] = [t for t in data["controller"]["terms"] if "attraction" not in t["type"]]
    data.pop("provenance", None)
    data |= {"agents": {"positions": [[0.0, 0.0]]}, "obstacles": []}
    data["integrator"]["duration"] = 100.0
    events = shoal.simulate(shoal.Scenario.from_dict(data, source="alone.toml")).metrics["stall_events"]
    assert [e["auvs"] for e in events] == [[0]]
    assert events[0]["cause"].startswith("in open water: no other AUV within"), events[0]


def test_an_auv_carried_out_of_the_planned_region_is_said_to_be_there():
    """Double integrators (top speed 2 m/s) with the filter in a current of 0.8 of it, across their way:
    some are carried out of the planned region and stall there, 60 m or more from any obstacle. The
    cause says so, not that they are nearer to an obstacle than the planning clearance."""
    data = {
        "name": "carried",
        "target": {"position": [10.5, 300.0]},
        "agents": {"grid": {"origin": [0.0, 0.0], "count": 10}},
        "vehicle": {"type": "double_integrator", "v_max": 2.0, "a_max": 1.0},
        "current": {"type": "uniform", "velocity": [1.131, -1.131]},
        "obstacles": [{"centre": [-9.5, 100.0], "radius": 6.0}, {"centre": [35.5, 150.0], "radius": 6.0},
                      {"type": "box", "centre": [10.5, 210.0], "size": [24.0, 10.0]},
                      {"centre": [-19.5, 240.0], "radius": 5.0}],
        "guidance": {}, "safety": {"filter": {}},
    }
    scenario = shoal.Scenario.from_dict(data, source="carried.toml")
    events = shoal.simulate(scenario).metrics["stall_events"]
    assert events, "nobody stalled: the case this test is about did not happen"
    obstacles = data["obstacles"]
    for e in events:
        assert e["cause"].startswith("outside the planned region"), e
        x, y = e["position_m"]
        assert all(math.dist((x, y), o["centre"]) > 40.0 for o in obstacles), e
