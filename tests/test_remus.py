"""The REMUS 100 (docs/vehicles.md): the engine against the NumPy transcription on random worlds, the same
bits for any thread count, the steady turn against Prestero's equations solved by a root finder, the
scenario table's defaults and errors, and the built-in scenarios."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import random_terms, random_world
from scipy.optimize import fsolve

import shoal
from shoal import _core, reference
from shoal.errors import ScenarioError
from shoal.spec.defaults import safe_radius
from shoal.spec.methods import apply_method
from shoal.spec.vehicles import Remus100, remus100_parameters

PARAMETERS = Remus100().model_dump(exclude={"type", "hull_radius"})  # the engine's parameters


def remus_world(seed: int, n: int, dim: int):
    """A random world with every smooth term and REMUS vehicles starting at up to 1.4 m/s."""
    rng = np.random.default_rng(seed)
    terms = [t for t in random_terms(rng) if t["type"] not in ("khatib_repulsion", "paper_literal_repulsion")]
    world, q, p = random_world(seed, n, dim, terms=terms)
    world["dt"] = 0.02
    world["vehicle"] = {"type": "remus100", **PARAMETERS}
    p *= np.minimum(1.0, 1.4 / np.maximum(np.linalg.norm(p, axis=1, keepdims=True), 1e-300))
    return world, q, p


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_engine_equals_the_numpy_transcription(seed, dim):
    """150 steps (3 s) of 12 REMUS vehicles on a random world: q, p and u within 1e-9 (relative to each
    array's largest value), from rounding alone (the engine inverts M once, NumPy solves each time)."""
    world, q, p = remus_world(seed, 12, dim)
    frames = _core.Simulation(_core.World(json.dumps(world)), q, p).advance(150, 10)
    oracle = reference.simulate(q, p, world, 150, record_every=10)
    for key in ("q", "p", "u"):
        error = np.max(np.abs(frames[key] - oracle[key]))
        assert error <= 1e-9 * np.max(np.abs(oracle[key])), (key, error)


def test_thread_count_changes_no_bit():
    world, q, p = remus_world(7, 600, 3)
    one = _core.Simulation(_core.World(json.dumps(world)), q, p).advance(40, 10, 1)
    four = _core.Simulation(_core.World(json.dumps(world)), q, p).advance(40, 10, 4)
    for key in ("q", "p", "u"):
        assert one[key].tobytes() == four[key].tobytes()


def test_the_steady_rudder_turn_is_the_root_of_prestero_s_equations():
    """The Rust test `a_rudder_step_turns_it_on_the_steady_circle_of_prestero_s_equations` holds the engine
    to u = 1.10208 m/s and r = -0.201784 rad/s at 5 deg of rudder and 1500 rpm (neutral buoyancy, depth
    held): here those numbers are solved independently, as the level steady turn of the equations of
    motion (every force zero, the attitude and turn rate constant, no climb)."""
    v = dict(PARAMETERS, B=PARAMETERS["W"])
    rudder = math.radians(5.0)

    def residual(x):
        u, vv, w, omega, phi, theta, stern = x
        # a steady turn at rate omega about the vertical: body rates from the Euler-angle kinematics
        nu = np.array([u, vv, w, -omega * math.sin(theta), omega * math.cos(theta) * math.sin(phi),
                       omega * math.cos(theta) * math.cos(phi)])
        eta = np.array([0.0, 0.0, 0.0, phi, theta, 0.0])
        forces = reference.remus_forces(v, eta, nu, np.array([1500.0, rudder, stern]))
        climb = (reference.remus_rotation(phi, theta, 0.0) @ nu[:3])[2]
        return [*forces, climb]

    u, vv, w, omega, phi, theta, stern = fsolve(residual, [1.1, 0.13, 0.01, -0.2, -0.1, 0.0, 0.02], xtol=1e-13)
    assert np.max(np.abs(residual([u, vv, w, omega, phi, theta, stern]))) < 1e-9
    r = omega * math.cos(theta) * math.cos(phi)
    assert u == pytest.approx(1.10208, abs=2e-5)
    assert r == pytest.approx(-0.201784, abs=2e-6)
    assert 2 * math.hypot(u, vv) / abs(r) == pytest.approx(11.00, abs=0.01)


def test_trim_speed_and_roll_from_the_published_coefficients():
    v = PARAMETERS
    assert reference.remus_trim_speed(v, 1500.0) == pytest.approx(math.sqrt(3.86 / 1.62), rel=1e-12)
    assert math.degrees(math.asin(v["K_prop"] / (v["z_g"] * v["W"]))) == pytest.approx(-5.316, abs=1e-3)


def test_the_energy_of_the_rigid_body_and_added_mass_is_conserved():
    """nu^T C(nu) nu = 0 for both Coriolis matrices at random nu: they do no work."""
    mrb, ma = reference.remus_mass(PARAMETERS)
    rng = np.random.default_rng(3)
    for _ in range(20):
        nu = rng.normal(size=6)
        for m in (mrb, ma):
            assert abs(nu @ reference.remus_coriolis(m, nu) @ nu) < 1e-12 * (1 + nu @ m @ nu)


def test_every_parameter_has_its_unit_range_and_source():
    for name, e in remus100_parameters().items():
        assert e["unit"] and e["source"] and e["meaning"], name
        assert e["range"] in ("any", "> 0", ">= 0", "< 0", "<= 0"), name
        field = Remus100.model_fields[name]
        assert e["unit"] in field.description and e["source"] in field.description


@pytest.mark.parametrize(("key", "value", "words"), [
    ("X_uu", 1.62, "less than 0"),
    ("delta_max", -0.1, "greater than 0"),
    ("N_vdot", 0.0, "must equal Y_rdot"),
    ("u_fin", 5.0, "top speed"),
])
def test_bad_values_are_refused_naming_the_key(key, value, words):
    data = shoal.Scenario.load("paper-remus").to_dict()
    data["vehicle"][key] = value
    with pytest.raises(ScenarioError) as error:
        shoal.Scenario.from_dict(data)
    assert f"vehicle.{key}" in str(error.value) and words in str(error.value)


def test_a_start_faster_than_its_top_speed_is_refused():
    data = shoal.Scenario.load("paper-remus").to_dict()
    data["agents"]["speed_scale"] = 0.2
    with pytest.raises(ScenarioError, match=r"agents\.velocities\[0\].*top speed"):
        shoal.Scenario.from_dict(data)


def test_a_scenario_sets_a_parameter_by_name_and_keeps_the_others():
    data = shoal.Scenario.load("paper-remus").to_dict()
    data["vehicle"] = {"type": "remus100", "n_max": 1500.0}
    scenario = shoal.Scenario.from_dict(data)
    assert scenario.vehicle.n_max == 1500.0 and scenario.vehicle.X_uu == -1.62


def test_the_safety_filter_and_orca_count_on_the_guidance_limits():
    """The filter brakes at the guidance's a_ref (the default braking 2 m/s² is more than a REMUS has) and
    ORCA's top speed is the steady speed at n_max, as Prestero's surge equation gives it."""
    paper = shoal.Scenario.load("paper-remus")
    filtered = apply_method(paper, "exponential-filtered").world()
    assert filtered["safety"]["filter"]["braking"] == PARAMETERS["a_ref"]
    orca = next(t for t in apply_method(paper, "orca").world()["terms"] if t["type"] == "orca")
    top = reference.remus_trim_speed(PARAMETERS, PARAMETERS["n_max"])
    assert orca["max_speed"] == pytest.approx(top, rel=1e-12) and 1.5 < top < 1.6


@pytest.fixture(scope="module")
def runs() -> dict[str, shoal.Run]:
    return {name: shoal.simulate(name) for name in ("paper-remus", "paper-3d-remus")}


@pytest.mark.parametrize("name", ["paper-remus", "paper-3d-remus"])
def test_every_remus_arrives_without_a_collision(runs, name):
    """What the built-ins achieve (docs/vehicles.md has the measures over several starts): every AUV in,
    none in an obstacle, no pair within the separation (in 3-D since the reference dives no faster than
    the vehicle can, w_dive). A REMUS cannot rest; arrived, it loiters on its slot of a ring about the
    target (docs/safety.md)."""
    m = runs[name].metrics
    assert m["all_arrived"], m["arrival_time_s"]
    assert m["min_clearance_m"] > 0.0 and m["collisions_with_obstacles"] == 0
    assert m["success"] and m["collisions"] == 0, m["collision_events"][:3]
    speed = np.linalg.norm(runs[name].velocities, axis=-1)
    assert speed.max() < 1.9  # a REMUS 100 at 1525 rpm: 1.57 m/s straight and level; its 7 N of buoyancy add in a climb


def test_arrived_remus_vehicles_loiter_on_their_slots_of_one_ring_and_never_collide(runs):
    """paper-remus succeeds: every AUV in, no pair closer than the separation. Arrived, each REMUS flies
    its slot of one ring about the target (twice its tightest turn, 2 x 5.23 m), all counter-clockwise at
    its steerage way (0.5 m/s), evenly spaced: the ring keeps the spacing, not a rest they cannot hold. One
    whose slot is not yet abreast of it waits outside the ring, circling with the others, rather than cut
    across the ring to its slot."""
    run = runs["paper-remus"]
    m = run.metrics
    assert m["success"] and m["collisions"] == 0, m["collision_events"][:3]
    assert m["min_separation_m"] > m["required_separation_m"]
    last = run.positions[-1] - np.asarray(run.scenario.target.position)
    radius = np.linalg.norm(last, axis=1)
    ring = 2 * 1.569 / 0.3
    on = np.abs(radius - ring) < 1.5
    waiting = (radius > ring + m["required_separation_m"]) & (radius < run.scenario.target.safe_radius)
    assert on.sum() >= len(radius) - 2 and np.all(on | waiting), radius
    angles = np.arctan2(last[on, 1], last[on, 0])
    phase = np.angle(np.exp(1j * (angles - angles[0]) * len(radius))) / len(radius)
    # Each near its slot: joined along the flow from outside, up to a quarter of a slot's spacing off
    # it (0.19 rad of 0.79 at 1800 s; 0.15 when joiners cut straight across the ring).
    assert np.all(np.abs(phase) < 0.25), phase
    v = run.velocities[-1]
    assert np.all(last[:, 0] * v[:, 1] - last[:, 1] * v[:, 0] > 0)  # all counter-clockwise
    assert np.all(np.abs(np.linalg.norm(v, axis=1) - 0.5) < 0.1)  # at steerage way


def test_the_remus_follows_the_command_shaped_for_it_and_lags_the_law_alone():
    """The filter shapes the law's command for a vehicle that cannot stop or slide (docs/safety.md): the
    REMUS then carries out what it is commanded; the paper's law alone asks for more than it can do."""
    lags = {}
    for shaped in (True, False):
        data = shoal.Scenario.load("paper-remus").to_dict()
        data["integrator"] |= {"duration": 150.0, "record_every": 1}
        if not shaped:
            data.pop("safety", None)
        run = shoal.simulate(shoal.Scenario.from_dict(data))
        achieved = np.diff(run.velocities, axis=0) / run.scenario.integrator.dt
        lags[shaped] = np.sqrt(np.mean(np.linalg.norm(run.controls[:-1] - achieved, axis=-1) ** 2))
    assert lags[True] < 0.2 < 0.5 < lags[False], lags  # m/s²


def test_a_large_remus_fleet_loiters_on_a_ring_wide_enough_that_its_barriers_stay_idle():
    """Twenty REMUSes arrived in a safe area of 33.7 m (real_water.py's fleets of 20) loiter on a ring
    with as much room per vehicle as keeps neighbouring slot-holders' pair barriers idle (separation
    1.8 m kept, activation 3 m, stopping from 0.5 m/s with 1 s of lag at 0.1 m/s²: 6.55 m of ring each,
    radius 20.85 m), not on the 11.46 m ring of 2·D_s each, where they fly 3.6 m apart with the filter
    acting on every step and pairs collide (111 collisions in real_water.py's field N=20 seed 0)."""
    n = 20
    data = shoal.Scenario.load("paper-remus").to_dict()
    angle = 2 * np.pi * np.arange(n) / n
    data.update(name="ring-of-20", obstacles=[], provenance={})
    data["target"] = {"position": [0.0, 0.0], "safe_radius": safe_radius(n, 7.0)}
    data["agents"] = {"positions": (24.0 * np.c_[np.cos(angle), np.sin(angle)]).tolist(),
                      "velocities": (0.5 * np.c_[-np.sin(angle), np.cos(angle)]).tolist()}
    data["integrator"] |= {"duration": 300.0, "record_every": 100}
    run = shoal.simulate(shoal.Scenario.from_dict(data))
    m = run.metrics
    assert m["success"] and m["collisions"] == 0, m["collision_events"][:3]
    ring = n * (1.8 + 3.0 + 0.5 * 1.0 + 0.5**2 / (2 * 0.1)) / (2 * np.pi)
    radius = np.linalg.norm(run.positions[-1], axis=1)
    assert np.all(np.abs(radius - ring) < 1.5), radius
    assert m["filter"]["adjusted_steps"] < 0.01 * n * 300.0 / 0.02  # the barriers stay idle


def test_remus_vehicles_joining_the_ring_wait_for_their_slots_instead_of_cutting_across_it():
    """Ten REMUSes from rest on a 7 m grid to a target 60 m ahead: those whose slot on the loiter ring
    is not abreast of them as they arrive circle outside the ring with it until it is. Cutting across
    the ring to their slots (as before), one met an AUV on the ring nose to nose and the pair collided."""
    n = 10
    data = shoal.Scenario.load("paper-remus").to_dict()
    starts = 7.0 * np.array([[i % 4, i // 4] for i in range(n)], dtype=float)
    data.update(name="join-the-ring", obstacles=[], provenance={})
    target = starts.mean(axis=0) + [60.0, 0.0]
    data["target"] = {"position": target.tolist(), "safe_radius": safe_radius(n, 7.0)}
    data["agents"] = {"positions": starts.tolist()}
    data["integrator"] |= {"duration": 600.0, "record_every": 500}
    m = shoal.simulate(shoal.Scenario.from_dict(data)).metrics
    assert m["success"] and m["collisions"] == 0, m["collision_events"][:3]
    assert m["min_separation_m"] > m["required_separation_m"]


def test_a_remus_joining_the_ring_from_far_outside_merges_along_the_flow():
    """Nine REMUSes fly their slots of the loiter ring (10.46 m) and the tenth, 19 m outside it and abreast
    of its slot, joins it: it spirals in along the ring's flow (26.6° off it, inward half its speed along
    the ring), timed to meet its slot at the ring, never turning more than 35° off the flow. Closing on
    its slot straight from there (as before), it turned 63° inward across the ring's flow (and in
    real_water.py's field N = 10 seed 301 150° off it, into a collision at the ring)."""
    n, ring = 10, 2 * 1.569 / 0.3
    data = shoal.Scenario.load("paper-remus").to_dict()
    angle = 2 * np.pi * np.arange(n) / n
    radius = np.full(n, ring)
    radius[0] = ring + 19.0
    data.update(name="merge-onto-the-ring", obstacles=[], provenance={})
    data["target"] = {"position": [0.0, 0.0], "safe_radius": 40.0}
    data["agents"] = {"positions": (radius[:, None] * np.c_[np.cos(angle), np.sin(angle)]).tolist(),
                      "velocities": (0.5 * np.c_[-np.sin(angle), np.cos(angle)]).tolist()}
    data["integrator"] |= {"duration": 200.0, "record_every": 25}
    run = shoal.simulate(shoal.Scenario.from_dict(data))
    m = run.metrics
    assert m["success"] and m["collisions"] == 0, m["collision_events"][:3]
    q, v = run.positions[:, 0], run.velocities[:, 0]
    r = np.linalg.norm(q, axis=1)
    outside = r > ring + m["required_separation_m"] + 0.5
    flow = np.c_[-q[:, 1], q[:, 0]] / r[:, None]
    off = np.degrees(np.arccos(np.clip(np.sum(flow * v, axis=1) / np.linalg.norm(v, axis=1), -1, 1)))
    assert outside[:20].all()
    assert off[outside].max() < 35.0, off[outside].max()
    assert abs(r[-1] - ring) < 1.5, r  # on the ring


def test_a_remus_at_rest_with_its_way_behind_it_goes_ahead_to_steerage_way_and_turns():
    """A REMUS at rest (drifting at 1 cm/s) pointed away from its target 60 m behind it: a torpedo at rest
    cannot turn, and the law asks for no speed ahead, so the filter's box leaves it at rest for ever. On
    its way below steerage way with nothing ahead for it to run into, it is sent ahead to its steerage
    way, turning as the law asks, and arrives."""
    data = shoal.Scenario.load("paper-remus").to_dict()
    data.update(name="way-behind", obstacles=[], provenance={})
    data["target"] = {"position": [-60.0, 0.0], "safe_radius": 10.0}
    data["agents"] = {"positions": [[0.0, 0.0]], "velocities": [[0.01, 0.0]]}
    data["integrator"] |= {"duration": 400.0, "record_every": 500}
    m = shoal.simulate(shoal.Scenario.from_dict(data)).metrics
    assert m["all_arrived"] and m["collisions"] == 0, m["arrival_time_s"]


def backing_world(name: str, obstacles: list, target: list, positions: list, velocities: list) -> dict:
    data = shoal.Scenario.load("paper-remus").to_dict()
    data.update(name=name, obstacles=obstacles, provenance={})
    data["target"] = {"position": target, "safe_radius": 10.0}
    data["agents"] = {"positions": positions, "velocities": velocities}
    data["integrator"] |= {"duration": 300.0, "record_every": 500}
    return data


def test_a_remus_at_rest_drifting_onto_a_disc_ahead_backs_off_and_arrives():
    """A REMUS at rest drifting at 1 cm/s toward a disc whose surface is 1.05 m ahead of its centre (the
    clearance kept is 1.0 m), its target beyond the disc: at rest its box holds only "ahead", into the
    disc, so the obstacle barrier gave way and it drifted in (52 s, 0.25 m inside the clearance). Where
    going ahead cannot keep its barriers it backs (its propeller reversed, up to u_astern), keeps its
    clearance, and then finds its way round the disc."""
    data = backing_world("at-rest-facing-a-disc", [{"type": "disc", "centre": [4.05, 0.0], "radius": 3.0}],
                         [60.0, 0.0], [[0.0, 0.0]], [[0.01, 0.0]])
    m = shoal.simulate(shoal.Scenario.from_dict(data)).metrics
    assert m["collisions"] == 0, m["collision_events"][:2]
    assert m["min_clearance_m"] >= m["required_clearance_m"]
    assert m["all_arrived"], m["arrival_time_s"]


def test_two_remus_at_rest_nose_to_nose_back_apart_instead_of_drifting_together():
    """Two REMUSes at rest nose to nose, 1.9 m apart and drifting together at 1 cm/s each, their target
    abeam: the lattice's repulsion asks them apart, which at rest a torpedo can do only astern, so the
    pair barrier gave way and they drifted into contact (14 s, closest centres 1.34 m against 1.6 m).
    They back apart until going ahead keeps the barrier, and both arrive."""
    data = backing_world("nose-to-nose", [], [0.0, 60.0], [[0.0, 0.0], [1.9, 0.0]], [[0.01, 0.0], [-0.01, 0.0]])
    m = shoal.simulate(shoal.Scenario.from_dict(data)).metrics
    assert m["collisions"] == 0, m["collision_events"][:2]
    assert m["min_separation_m"] >= m["required_separation_m"]
    assert m["all_arrived"], m["arrival_time_s"]


def test_remus_fleet_from_rest_through_a_strait_gets_going_and_arrives():
    """Five REMUSes from a 7 m grid at rest, their way through a 25 m strait between two boxes 130 m ahead,
    guidance and filter at their defaults (a newcomer's world). Before a REMUS below steerage way could
    back where going ahead cannot keep its barriers, AUV 0 never left its start: it circled at 0.385 m/s,
    below the 0.5 m/s steerage way, within 20 m of it for all 1150 s while the other four arrived. Now
    AUVs 0 and 1, braked side by side 1.8 m apart, hold each other for about a minute and then get going:
    every stall ends and all five arrive, keeping their clearance, without a collision."""
    data = {"name": "remus-strait-n5", "target": {"position": [7.0, 300.0]},
            "agents": {"grid": {"origin": [0.0, 0.0], "count": 5}}, "vehicle": {"type": "remus100"},
            "obstacles": [{"type": "box", "min": [-125.5, 130.0], "max": [-5.5, 180.0]},
                          {"type": "box", "min": [19.5, 130.0], "max": [139.5, 180.0]}],
            "guidance": {}, "safety": {"filter": {}}, "integrator": {"record_every": 500}}
    m = shoal.simulate(shoal.Scenario.from_dict(data)).metrics
    assert m["all_arrived"], m["arrival_time_s"]
    assert m["collisions"] == 0, m["collision_events"][:2]
    assert m["min_clearance_m"] >= m["required_clearance_m"]
    assert all(e["ended_s"] is not None for e in m["stall_events"]), m["stall_events"]


# Three REMUSes at 0.6-1.2 m/s, headed anywhere, each sent through the others' starts (two of the 117
# random worlds of this kind in which a pair met under way, the law turning them toward each other).
MEETINGS = {
    "three-meet-a": {"positions": [[-1.83, -12.08], [-13.07, -10.35], [9.22, -8.92]],
                     "velocities": [[1.03, -0.12], [-0.64, -0.4], [0.7, -0.96]],
                     "goals": [[4.78, 26.77], [23.63, 13.19], [-26.75, 6.49]]},
    "three-meet-b": {"positions": [[-22.08, -6.23], [10.77, 15.11], [-7.42, -12.68]],
                     "velocities": [[0.0, -0.8], [-1.16, -0.32], [0.07, -1.08]],
                     "goals": [[39.08, 11.91], [-26.09, -22.65], [5.68, 19.9]]},
}


@pytest.mark.parametrize("name", sorted(MEETINGS))
def test_remus_vehicles_meeting_under_way_keep_their_separation(name):
    """A REMUS answers its command a lag after it (the propeller's T_n = 1 s), so its barrier h follows
    ḣ = −γh(t − T), which crosses h = 0 for γT > 1/e: with the barrier gain of 1/s these pairs, braking
    only once h was nearly used up, came within 1.39 m and 1.40 m (against 1.6 m) as they met. With the
    pair and obstacle barriers' gain held to 1/(e·T) every pair keeps its separation and all arrive."""
    agents = MEETINGS[name]
    data = {"name": name, "dim": 2, "obstacles": [],
            "integrator": {"dt": 0.02, "duration": 150.0, "record_every": 500},
            "target": {"position": agents["goals"][0], "safe_radius": 3.0},
            "agents": agents, "vehicle": {"type": "remus100", "hull_radius": 0.8},
            "controller": {"terms": [{"type": "gamma_agent", "c1_gamma": 0.2, "c2_gamma": 0.15}]},
            "safety": {"filter": {}}}
    m = shoal.simulate(shoal.Scenario.from_dict(data)).metrics
    assert m["collisions"] == 0, m["collision_events"][:2]
    assert m["min_separation_m"] >= m["required_separation_m"]
    assert m["all_arrived"], m["arrival_time_s"]
