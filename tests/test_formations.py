"""Formations (docs/formations.md): shapes kept round a reference point on waypoints among the paper's
obstacles, a leader, slots filled again when an AUV is lost, changes of shape, a lawnmower survey and its
coverage, and the checks of ``[formation]``."""

from __future__ import annotations

import numpy as np
import pytest

import shoal
from shoal.errors import ScenarioError

ROUTE = [[150.0, 50.0], [150.0, 250.0], [300.0, 300.0]]


def scenario(formation: dict, n: int = 6, duration: float = 400.0, **tables) -> shoal.Scenario:
    """The paper's world (its six discs, its law's obstacle terms) with `n` double integrators in a grid
    at (10, 10) m and `formation`."""
    data = shoal.Scenario.load("paper").to_dict()
    data.pop("provenance")
    data |= {
        "name": "formation-test",
        "agents": {"grid": {"origin": [10.0, 10.0], "spacing": 7.0, "columns": 3, "count": n}},
        "integrator": {"dt": 0.05, "duration": duration, "record_every": 10},
        "formation": formation,
        **tables,
    }
    return shoal.Scenario.from_dict(data)


def lateral_spread(run: shoal.Run, frame: int, heading: np.ndarray) -> float:
    """How wide (m) the AUVs are across `heading` at `frame`."""
    across = np.array([-heading[1], heading[0]])
    x = run.positions[frame] @ across
    return float(x.max() - x.min())


@pytest.mark.parametrize("shape", ["line_abreast", "column", "wedge", "circle", "grid"])
def test_every_shape_flies_the_route_in_formation_without_collision(shape):
    run = shoal.simulate(scenario({"shape": shape, "spacing": 10.0, "waypoints": ROUTE, "speed": 2.0}))
    m = run.metrics
    assert m["collisions"] == 0 and m["min_clearance_m"] > 0
    assert m["formation_finished"] and m["all_arrived"]
    assert m["formed_time_s"] is not None and m["formed_time_s"] < 30.0
    # Held within the tolerance (a quarter of the spacing) most of the way, the RMS well within it.
    assert m["time_in_formation_fraction"] > 0.8
    assert m["slot_error_rms_m"] < m["formation_tolerance_m"]
    assert sorted(m["slot_of"]) == list(range(6))
    assert set(run.series) >= {"slot_error_rms_m", "slot_error_max_m"}
    # The reference point flew the route: centroid start to the last waypoint.
    assert m["reference_path_length_m"] > 450.0


def test_the_frame_turns_with_the_direction_of_travel():
    """A line abreast heading north on the route's second leg is wide across x; heading east, across y."""
    run = shoal.simulate(scenario({"shape": "line_abreast", "spacing": 10.0,
                                   "waypoints": [[20.0, 150.0], [200.0, 150.0]], "speed": 2.0}, duration=200.0))
    assert run.metrics["collisions"] == 0
    north = np.searchsorted(run.t, 50.0)
    east = np.searchsorted(run.t, 150.0)
    assert lateral_spread(run, north, np.array([0.0, 1.0])) == pytest.approx(50.0, abs=2.5)
    assert lateral_spread(run, east, np.array([1.0, 0.0])) == pytest.approx(50.0, abs=2.5)
    assert np.ptp(run.positions[east, :, 0]) < 5.0  # abreast: side by side, not strung out along x


def test_a_lost_auv_holds_and_the_others_fill_the_slots_again():
    f = {"shape": "line_abreast", "spacing": 10.0, "waypoints": ROUTE, "speed": 2.0,
         "losses": [{"auv": 2, "time": 60.0}]}
    run = shoal.simulate(scenario(f))
    m = run.metrics
    assert m["collisions"] == 0
    assert m["slot_of"][2] is None and sorted(k for k in m["slot_of"] if k is not None) == list(range(5))
    assert m["slot_assignments_s"] == [0.0, 60.0]
    # The lost AUV stays about where it was lost; the five others finish in a line of five, 40 m wide.
    lost = np.searchsorted(run.t, 60.0)
    assert np.linalg.norm(run.positions[-1, 2] - run.positions[lost, 2]) < 10.0
    others = np.delete(run.positions[-1], 2, axis=0)
    heading = np.array([150.0, 50.0]) / np.hypot(150.0, 50.0)
    across = np.array([-heading[1], heading[0]]) @ others.T
    assert np.ptp(across) == pytest.approx(40.0, abs=2.5)
    assert m["formation_finished"] and m["slot_error_rms_m"] < m["formation_tolerance_m"]


def test_a_schedule_changes_the_shape_without_collision():
    f = {"shape": "line_abreast", "spacing": 10.0, "waypoints": [[20.0, 350.0]], "speed": 2.0,
         "schedule": [{"time": 60.0, "shape": "column"}, {"time": 120.0, "shape": "line_abreast", "spacing": 8.0}]}
    run = shoal.simulate(scenario(f, duration=180.0))
    m = run.metrics
    assert m["collisions"] == 0
    assert [s for _, s in m["reshapes"]] == ["column", "line_abreast"]
    north = np.array([0.0, 1.0])
    assert lateral_spread(run, np.searchsorted(run.t, 55.0), north) == pytest.approx(50.0, abs=2.5)
    assert lateral_spread(run, np.searchsorted(run.t, 115.0), north) < 3.0
    assert lateral_spread(run, len(run.t) - 1, north) == pytest.approx(40.0, abs=2.5)


def test_a_leader_flies_the_waypoints_and_its_speed_waits_for_the_followers():
    f = {"shape": "wedge", "spacing": 10.0, "waypoints": ROUTE, "speed": 2.0, "leader": 0}
    run = shoal.simulate(scenario(f))
    m = run.metrics
    assert m["collisions"] == 0 and m["formation_finished"]
    assert m["slot_of"][0] == 0  # the wedge's apex
    # The wedge's apex leads: AUV 0 is ahead of every other along the second leg (heading north).
    k = np.searchsorted(run.t, 150.0)
    assert run.positions[k, 0, 1] > run.positions[k, 1:, 1].max() + 5.0
    # While the followers are still far from their slots, the virtual leader moves slower than its 2 m/s.
    slow = scenario({**f, "speed": 2.0}, n=6)
    far = slow.with_changes(**{"agents.grid.spacing": 25.0})
    start = shoal.simulate(far.with_changes(**{"integrator.duration": 10.0})).metrics
    assert start["reference_path_length_m"] < 0.75 * 2.0 * 10.0


def test_the_safety_filter_keeps_its_guarantees_in_formation():
    f = {"shape": "grid", "spacing": 6.0, "waypoints": ROUTE, "speed": 2.0, "losses": [{"auv": 4, "time": 80.0}]}
    run = shoal.simulate(scenario(f, n=9, safety={"filter": {}}))
    m = run.metrics
    assert m["collisions"] == 0
    assert m["min_separation_m"] >= m["required_separation_m"] - 1e-3
    assert m["min_clearance_m"] >= m["required_clearance_m"] - 1e-3
    assert m["formation_finished"]


def test_a_survey_covers_its_area_line_abreast():
    area = [[120.0, 230.0], [300.0, 230.0], [330.0, 330.0], [140.0, 350.0]]  # beyond the paper's discs
    f = {"shape": "line_abreast", "spacing": 10.0, "speed": 2.0, "survey": {"area": area, "swath": 12.0}}
    run = shoal.simulate(scenario(f, n=4, duration=900.0))
    m = run.metrics
    assert m["collisions"] == 0 and m["formation_finished"]
    assert m["coverage_fraction"] > 0.97
    assert m["covered_m2"] + m["gap_m2"] == pytest.approx(m["coverage_area_m2"])
    # The polygon's area (shoelace) as the cells count it.
    x, y = np.array(area).T
    assert m["coverage_area_m2"] == pytest.approx(0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1))), rel=0.02)
    # Neighbours' swaths overlap by 2 m of 12: about a sixth of the area.
    assert 0.05 < m["overlap_fraction"] < 0.4


def test_a_narrower_swath_than_the_spacing_leaves_gaps():
    area = [[120.0, 230.0], [300.0, 230.0], [300.0, 330.0], [120.0, 330.0]]
    f = {"shape": "line_abreast", "spacing": 10.0, "speed": 2.0, "survey": {"area": area, "swath": 12.0}}
    wide = scenario(f, n=4, duration=900.0)
    with pytest.raises(ScenarioError, match=r"formation\.spacing.*swath"):
        shoal.simulate(wide.with_changes(**{"formation.survey.swath": 8.0}))


@pytest.mark.parametrize("name, key, value, words", [
    ("survey-3d", "layers", 99, r"formation\.layers = 99: must not exceed the AUVs of the swarm \(8\)"),
    ("survey-strait", "speed", 30.0, r"formation\.speed = 30\.0: must not exceed the vehicle's top speed, 2\.5 m/s"),
])
def test_what_the_swarm_or_its_vehicle_cannot_fly_is_refused(name, key, value, words):
    """More layers than AUVs (each a layer of one, not the shape asked for), a reference point faster than
    the vehicle (its slots run away from it)."""
    data = shoal.Scenario.load(name).to_dict()
    data.pop("provenance")
    data["formation"][key] = value
    with pytest.raises(ScenarioError, match=words):
        shoal.Scenario.from_dict(data)


def test_stacked_layers_in_three_dimensions():
    data = shoal.Scenario.load("paper-3d").to_dict()
    data.pop("provenance")
    data |= {"name": "layers", "integrator": {"dt": 0.05, "duration": 200.0, "record_every": 10},
             "formation": {"shape": "line_abreast", "spacing": 10.0, "layers": 2, "layer_spacing": 8.0, "speed": 2.0}}
    run = shoal.simulate(shoal.Scenario.from_dict(data))
    m = run.metrics
    assert m["collisions"] == 0 and m["formed_time_s"] is not None
    z = run.positions[-1, :, 2]
    assert np.ptp(z) == pytest.approx(8.0, abs=1.0)  # two layers 8 m apart


@pytest.mark.parametrize("change, key, words", [
    ({"spasing": 10.0}, "formation.spasing", "spacing"),
    ({"shape": "wedg"}, "formation.shape", "wedge"),
    ({"shape": "slots"}, "formation.shape", "slots"),
    ({"leader": 9}, "formation.leader", "0 to 5"),
    ({"losses": [{"auv": 0, "time": 5.0}], "leader": 0}, "formation.losses[0].auv", "leader"),
    ({"spacing": -1.0}, "formation.spacing", "greater than 0"),
    ({"schedule": [{"time": 5.0, "shape": "column"}, {"time": 2.0, "shape": "wedge"}]}, "formation.schedule[1].time", "≥ 5"),
    ({"survey": {"area": [[0, 0], [10, 10], [10, 0], [0, 10]], "swath": 12.0}}, "formation.survey.area", "crosses itself"),
    ({"slots": [[0.0, 0.0]], "shape": "slots"}, "formation.slots", "one slot per AUV"),
    # Two triangles touching at a vertex: not a simple polygon either.
    ({"survey": {"area": [[0, 0], [100, 0], [50, 50], [100, 100], [0, 100], [50, 50]], "swath": 12.0}},
     "formation.survey.area", "crosses itself (edges 1 and 4 meet)"),
    ({"survey": {"area": [[0, 0], [0, 0], [100, 0], [100, 100]], "swath": 12.0}}, "formation.survey.area[1]", "repeats"),
    # Two AUVs cannot keep one slot; more slots than the assignment takes are refused, not an internal error.
    ({"shape": "slots", "slots": [[0.0, 10.0 * k] for k in (0, 1, 2, 1, 3, 4)]}, "formation.slots[3]", "0 m from slots[1]"),
    # Slots closer than the AUVs may come (twice the hull radius): never held without collision.
    ({"spacing": 1e-300}, "formation.spacing", "required separation"),
    ({"shape": "slots", "slots": [[0.0, 0.5 * k] for k in range(6)]}, "formation.slots[1]", "required separation"),
    ({"schedule": [{"time": 5.0, "shape": "column", "spacing": 0.1}]}, "formation.schedule[0].spacing", "required separation"),
    ({"shape": "slots", "slots": [[0.0, 10.0 * k] for k in range(2001)]}, "formation.slots", "at most 2000"),
    # Keys of 3-D only, which would change a 2-D run's separation or mean nothing there.
    ({"layer_spacing": 3.0}, "formation.layer_spacing", "3-D only"),
    ({"survey": {"area": [[0, 0], [60, 0], [60, 60]], "swath": 12.0, "depth": -5.0}}, "formation.survey.depth", "3-D only"),
    ({"losses": [{"auv": i, "time": 5.0} for i in range(6)]}, "formation.losses", "every AUV"),
    # A survey that would be a lawnmower of ~12,000 lines (a smaller spacing ran out of memory).
    ({"spacing": 2.0, "survey": {"area": [[0, 0], [2e5, 0], [2e5, 2e5]], "swath": 12.0, "resolution": 100.0}},
     "formation.spacing", "lines"),
    # An area too small for one coverage cell: refused, not a survey that measures nothing.
    ({"survey": {"area": [[100, 200], [100.1, 200], [100.1, 200.1]], "swath": 12.0}},
     "formation.survey.resolution", "no coverage cell"),
    ({"survey": {"area": [[300.0 + 50 * np.cos(a), 300.0 + 50 * np.sin(a)] for a in np.linspace(0, 6.28, 10_001)],
                 "swath": 12.0}}, "formation.survey.area", "at most 10000"),
])
def test_bad_formation_keys_are_named(change, key, words):
    f = {"shape": "line_abreast", "spacing": 10.0, "waypoints": ROUTE} | change
    if "spasing" in change:
        f.pop("spacing")
    with pytest.raises(ScenarioError) as e:
        s = scenario(f)
        s.compiled
        shoal.simulate(s.with_changes(**{"integrator.duration": 0.1}))
    text = str(e.value)
    assert key in text and words in text, text


@pytest.mark.parametrize("gap, n", [(20.0, 5), (26.0, 4)])
def test_the_line_goes_through_a_strait_in_column_and_spreads_out_after(gap, n):
    """A strait narrower than the line: it becomes a column before it and a line again after, without
    collision; straits and swarms other than the built-in's."""
    x0 = 150.0 - gap / 2
    obstacles = [{"type": "box", "min": [-60.0, 100.0], "max": [x0, 125.0]},
                 {"type": "box", "min": [x0 + gap, 100.0], "max": [360.0, 125.0]}]
    f = {"shape": "line_abreast", "spacing": 10.0, "speed": 2.0, "narrow": "column",
         "waypoints": [[150.0, 50.0], [150.0, 220.0]]}
    run = shoal.simulate(scenario(f, n=n, duration=250.0, obstacles=obstacles, safety={"filter": {}}))
    m = run.metrics
    assert m["collisions"] == 0 and m["formation_finished"]
    assert [s for _, s in m["reshapes"]] == ["column", "line_abreast"]
    (into, _), (out, _) = m["reshapes"]
    k = np.searchsorted(run.t, into + 5.0)
    assert run.positions[k, :, 1].max() < 100.0  # narrowed before the strait
    inside = (run.positions[:, :, 1] > 100.0) & (run.positions[:, :, 1] < 125.0)
    assert inside.any()
    assert np.all(np.abs(run.positions[:, :, 0][inside] - 150.0) < gap / 2)  # in the strait only in column
    assert lateral_spread(run, len(run.t) - 1, np.array([0.0, 1.0])) == pytest.approx(10.0 * (n - 1), abs=2.5)


def open_water(formation: dict, n: int, obstacles: list, duration: float, **tables) -> shoal.Scenario:
    """`n` double integrators in a grid at (10, 10) m flying `formation` among `obstacles` (no paper discs)."""
    return scenario(formation, n=n, duration=duration, obstacles=obstacles, **tables)


@pytest.mark.parametrize("safety", [{}, {"filter": {}}])
def test_with_guidance_the_formation_goes_round_what_its_leg_crosses(safety):
    """A wedge's leg runs straight through a row of five discs (6 m, 9 m gaps): without guidance the row
    holds it (a stall, never finished); with `[guidance]` its reference point flies the planned way round
    the row, wide enough for the wedge, and every AUV finishes in its slot with no collision, with the
    filter and without."""
    f = {"shape": "wedge", "spacing": 10.0, "speed": 2.0, "waypoints": [[40.0, 300.0]]}
    centres = np.array([[35.0 + dx, 150.0] for dx in (-30.0, -15.0, 0.0, 15.0, 30.0)])
    row = [{"type": "disc", "centre": c.tolist(), "radius": 6.0} for c in centres]
    tables = {"safety": safety} if safety else {}
    held = shoal.simulate(open_water(f, 5, row, 300.0, **tables)).metrics
    assert not held["formation_finished"] and held["outcome"] == "stalled"
    run = shoal.simulate(open_water(f, 5, row, 300.0, guidance={}, **tables))
    m = run.metrics
    assert m["collisions"] == 0 and m["formation_finished"] and m["outcome"] == "success", m["stall_events"]
    assert m["time_in_formation_fraction"] > 0.9 and m["reshapes"] == []
    # Round the row, every AUV kept well off it: its slot s/2 and the guidance's clearance away.
    gaps = np.linalg.norm(run.positions[:, :, None] - centres, axis=-1) - 6.0
    assert gaps.min() > 6.0
    assert m["reference_path_length_m"] > np.hypot(40.0 - 17.0, 300.0 - 17.0) + 10.0


def strait(gap: float) -> list:
    """A breakwater 25 m thick across y = 100–125 m, 500 m each side of a `gap` m strait at x = 150 m: going
    round it is far longer than passing it."""
    x0 = 150.0 - gap / 2
    return [{"type": "box", "min": [x0 - 500.0, 100.0], "max": [x0, 125.0]},
            {"type": "box", "min": [x0 + gap, 100.0], "max": [x0 + gap + 500.0, 125.0]}]


def test_with_guidance_a_line_takes_a_strait_in_column_on_its_planned_way():
    """The leg to a waypoint beside the strait, not in line with it: the planned way bends through the
    strait, the line takes it in column (the narrow rule) and spreads out after, with no collision."""
    f = {"shape": "line_abreast", "spacing": 10.0, "speed": 2.0, "narrow": "column",
         "waypoints": [[60.0, 60.0], [250.0, 230.0]]}
    run = shoal.simulate(open_water(f, 5, strait(22.0), 350.0, guidance={}, safety={"filter": {}}))
    m = run.metrics
    assert m["collisions"] == 0 and m["formation_finished"] and m["outcome"] == "success", m["stall_events"]
    assert [s for _, s in m["reshapes"]] == ["column", "line_abreast"]
    inside = (run.positions[:, :, 1] > 100.0) & (run.positions[:, :, 1] < 125.0)
    assert inside.any() and np.all(np.abs(run.positions[:, :, 0][inside] - 150.0) < 11.0)


def test_with_guidance_what_the_formation_cannot_fly_is_refused_naming_the_leg():
    """A strait the line cannot pass, with no narrow shape and no way round in reach: refused at the leg,
    naming `narrow`; with a column allowed, flown; one too narrow for the column (12 m), or for the
    reference point itself (6 m), refused. A waypoint inside an obstacle: refused at it."""
    f = {"shape": "line_abreast", "spacing": 10.0, "waypoints": [[150.0, 60.0], [150.0, 200.0]]}
    bounded = {"bounds": [[-100.0, -20.0], [400.0, 300.0]]}
    with pytest.raises(ScenarioError) as e:
        open_water(f, 5, strait(22.0), 300.0, guidance=bounded)
    assert e.value.key == "formation.waypoints[1]" and "narrow" in e.value.reason, str(e.value)
    open_water(f | {"narrow": "column"}, 5, strait(22.0), 300.0, guidance=bounded)
    for gap, words in ((12.0, "no way the formation can fly"), (6.0, "reference point alone")):
        with pytest.raises(ScenarioError) as e:
            open_water(f | {"narrow": "column"}, 5, strait(gap), 300.0, guidance=bounded)
        assert e.value.key == "formation.waypoints[1]" and words in e.value.reason, str(e.value)
    with pytest.raises(ScenarioError) as e:
        open_water(f | {"waypoints": [[150.0, 60.0], [100.0, 112.0]]}, 5, strait(22.0), 300.0, guidance={})
    assert e.value.key == "formation.waypoints[1]" and "within" in e.value.reason, str(e.value)


def test_the_built_ins_fly_in_formation_safely():
    for name in ("survey-strait", "escort-wedge", "survey-3d"):
        m = shoal.simulate(shoal.Scenario.load(name)).metrics
        assert m["collisions"] == 0 and m["formation_finished"] and m["outcome"] == "success", name
        assert m["time_in_formation_fraction"] > 0.75, name
        if "survey" in name:
            assert m["coverage_fraction"] > 0.99, name


@pytest.mark.parametrize("tables, key", [
    ({"controller": {"escape": {}}}, "controller.escape"),
    ({"controller": {"terms": [{"type": "orca"}]}}, "controller.terms[0].type"),
])
def test_what_a_formation_does_not_take_is_named_by_its_own_key(tables, key):
    """A formation beside escape or ORCA is refused at the key that asks for them (not at
    `formation`, with the whole table as its value)."""
    data = shoal.Scenario.load("paper").to_dict()
    data.pop("provenance")
    if "controller" in tables:
        tables = {"controller": data["controller"] | tables["controller"]}
    with pytest.raises(ScenarioError) as e:
        scenario({"shape": "wedge", "spacing": 10.0, "waypoints": ROUTE}, **tables).compiled
    assert e.value.key == key and "[formation]" in e.value.reason, str(e.value)


def remus_survey(n: int, area: list, duration: float) -> shoal.Scenario:
    """A line-abreast survey by `n` REMUS 100 AUVs at the formation's defaults for them, beyond the paper's
    discs, without the safety filter."""
    f = {"shape": "line_abreast", "spacing": 10.0, "survey": {"area": area, "swath": 12.0}}
    return scenario(f, n=n, duration=duration, vehicle={"type": "remus100", "hull_radius": 0.8})


def test_remus_vehicles_survey_line_abreast_and_keep_their_slots():
    """A REMUS cannot stop, slide or turn on the spot: its slots ask speeds within its range, its lines are
    joined by bulb turns it can make (the reference's turns wider than half a pass), and it keeps its slot
    by line-of-sight guidance. The area is covered, no AUV collides and the slots are held to a few
    metres."""
    area = [[120.0, 230.0], [240.0, 230.0], [250.0, 320.0], [130.0, 330.0]]
    run = shoal.simulate(remus_survey(3, area, 2500.0))
    m = run.metrics
    assert m["collisions"] == 0 and m["formation_finished"]
    assert m["coverage_fraction"] > 0.95
    assert m["slot_error_rms_m"] < 5.0 and m["time_in_formation_fraction"] > 0.5


@pytest.mark.parametrize("safety", [False, True])
def test_a_remus_line_abreast_forms_and_rounds_a_waypoint_turn_in_its_slots(safety):
    """Five REMUS 100s line abreast from a grid, round the route's 72° turn among the paper's discs, with
    and without the safety filter: they form by moving their slots out of the grid together (not by
    each turning for a slot laid out elsewhere), the frame turns no faster than the outer and inner
    slots' speeds and turns allow, and past the last waypoint they fly on in their slots (none is
    taken onto the filter's arrival ring). No collision, and the slots held to within 3 m in RMS (the
    tolerance is 2.5 m; with the filter the paper's discs' pushes on the straight leg take the RMS to
    2.7 m) and 20 m at worst once formed."""
    tables = {"vehicle": {"type": "remus100", "hull_radius": 0.8}}
    if safety:
        tables["safety"] = {"filter": {}}
    run = shoal.simulate(scenario({"shape": "line_abreast", "spacing": 10.0, "waypoints": ROUTE}, n=5,
                                  duration=900.0, **tables))
    m = run.metrics
    assert m["collisions"] == 0 and m["formation_finished"]
    assert m["formed_time_s"] is not None and m["formed_time_s"] < 150.0
    assert m["slot_error_rms_m"] < 3.0 and m["slot_error_max_m"] < 20.0
    # Flown on past the last waypoint with the slots (at 900 s the reference is well past it).
    assert run.series["slot_error_rms_m"][-1] < m["formation_tolerance_m"]


@pytest.mark.parametrize("safety", [False, True])
def test_a_remus_formation_past_its_last_waypoint_circles_clear_of_what_lies_ahead(safety):
    """A REMUS cannot stop: past its last waypoint its formation flies on at the cruising speed, round a
    holding circle its slots can follow at no more than that speed (R = 68 m for five 10 m apart), on the
    side clearer of obstacles. Flown straight on, these five would run into the wall 110 m beyond their
    last waypoint; the circle to
    their left would cross the disc. No collision, the slots held round the circle, and the circle flown
    to the right of the last leg, short of the wall."""
    obstacles = [{"type": "polygon", "vertices": [[0.0, 360.0], [400.0, 360.0], [400.0, 390.0], [0.0, 390.0]]},
                 {"type": "disc", "centre": [60.0, 300.0], "radius": 10.0}]
    run = shoal.simulate(scenario({"shape": "line_abreast", "spacing": 10.0, "waypoints": [[150.0, 50.0],
                                                                                          [150.0, 250.0]]},
                                  n=5, duration=800.0, obstacles=obstacles,
                                  vehicle={"type": "remus100", "hull_radius": 0.8},
                                  **({"safety": {"filter": {}}} if safety else {})))
    m = run.metrics
    assert m["collisions"] == 0 and m["formation_finished"]
    q, t = np.asarray(run.positions), np.asarray(run.t)
    past = q[t > 550.0]  # well past the last waypoint, on the circle
    assert past[..., 1].max() < 350.0 and past[..., 0].min() > 150.0 - 30.0
    assert np.ptp(past[..., 0].mean(axis=1)) > 40.0  # round a circle, not straight on
    assert run.series["slot_error_rms_m"][-1] < m["formation_tolerance_m"]


@pytest.mark.parametrize("speed, words", [(0.2, r"must be above 0\.392"), (1.5, r"at most 1\.412")])
def test_a_remus_formation_speed_outside_its_range_is_refused(speed, words):
    data = remus_survey(3, [[120.0, 230.0], [240.0, 230.0], [240.0, 320.0]], 10.0).to_dict()
    data.pop("provenance", None)
    data["formation"]["speed"] = speed
    with pytest.raises(ScenarioError, match=r"formation\.speed.*" + words):
        shoal.simulate(shoal.Scenario.from_dict(data))
