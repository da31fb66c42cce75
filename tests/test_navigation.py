"""Navigation that drifts (docs/navigation.md): the estimate's error grows as dead reckoning predicts (a
heading bias β turns the displacement, so after travelling L straight the error is the chord 2·L·sin(β/2);
white velocity noise σ makes a random walk of variance σ²·dt²·k per coordinate after k steps), fixes bound
it, lost fixes never arrive, the AUVs act on the estimates while arrival and safety are measured on the
truth (an AUV with a bias settles where it believes the goal is, the chord away from it), the safety filter
keeps the true clearance only with room for the estimate's error bound, the draws are the same for any
thread count, and bad values are refused by key."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shoal
from shoal import Scenario, ScenarioError

ATTRACTION = {"type": "exponential_attraction", "lambda": 50.0, "alpha_g": 5.0, "beta": 0.5, "m": 2.0,
              "l_g": 150.0, "conic": True}
DAMPING = {"type": "damping", "c2_gamma": 0.6}
SURGE_YAW = {"type": "surge_yaw", "v_max": 3.0, "a_max": 1.0, "turn_rate_max": 0.5}


def in_dim(vehicle: dict | None, dim: int) -> dict | None:
    """`vehicle` as a `dim`-D scenario takes it: a surge–yaw model in 3-D also has a depth rate limit."""
    if vehicle is not None and vehicle["type"] == "surge_yaw" and dim == 3:
        return {**vehicle, "depth_rate_max": 0.5}
    return vehicle


def coasting(n: int, dim: int, navigation: dict, *, speed: float = 2.0, duration: float = 100.0, dt: float = 0.05,
             vehicle: dict | None = None) -> Scenario:
    """n AUVs 20 m apart coasting along x at `speed` (m/s) under no control law (u = 0), with `navigation`."""
    positions = [[0.0, 20.0 * i] + [-10.0] * (dim - 2) for i in range(n)]
    data = {"name": "coasting", "dim": dim, "seed": 5, "integrator": {"dt": dt, "duration": duration},
            "target": {"position": [1e5] + [0.0] * (dim - 1), "safe_radius": 1.0},
            "agents": {"positions": positions, "velocities": [[speed] + [0.0] * (dim - 1)] * n},
            "controller": {"terms": []}, "navigation": navigation}
    if vehicle is not None:
        data["vehicle"] = vehicle
    return Scenario.from_dict(data)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("vehicle", [None, SURGE_YAW], ids=["double-integrator", "surge-yaw"])
def test_a_heading_bias_alone_grows_the_error_as_the_chord_of_the_distance(dim, vehicle):
    beta, speed = 0.08, 2.0
    run = shoal.simulate(coasting(3, dim, {"heading_bias": beta}, speed=speed, vehicle=in_dim(vehicle, dim)))
    chord = 2.0 * speed * run.t * math.sin(beta / 2.0)
    np.testing.assert_allclose(run.series["navigation_error_m"], chord, rtol=1e-9, atol=1e-9)
    assert run.metrics["fixes_received_total"] == 0 and run.metrics["heading_bias_rad"] == [beta] * 3


def test_velocity_noise_alone_is_a_random_walk():
    sigma, dt, duration = 0.1, 0.05, 20.0
    run = shoal.simulate(coasting(400, 2, {"velocity_noise": sigma}, dt=dt, duration=duration))
    steps = round(duration / dt)
    final = np.asarray(run.metrics["navigation_error_per_auv_m"]["final"])
    # Σ of `steps` independent N(0, (σ·dt)²) per coordinate, two coordinates: E[e²] = 2·steps·(σ·dt)².
    expected = 2.0 * steps * (sigma * dt) ** 2
    assert np.mean(final**2) == pytest.approx(expected, rel=0.15)  # 800 degrees of freedom: 5 % std


def test_fixes_bound_the_error_and_lost_fixes_never_arrive():
    beta, speed, interval, noise = 0.05, 2.0, 5.0, 0.3
    drift = {"heading_bias": beta, "fix_interval": interval, "fix_noise": noise}
    fixed = shoal.simulate(coasting(5, 2, drift)).metrics
    unfixed = shoal.simulate(coasting(5, 2, {**drift, "fix_loss": 1.0})).metrics
    # Between fixes the error grows by at most the chord of one interval's travel, from a fix's noise
    # (below 5σ per AUV and fix with a probability of 1 − 4·10⁻⁶).
    bound = 2.0 * speed * interval * math.sin(beta / 2.0) + 5.0 * noise
    assert fixed["navigation_error_max_m"] < bound
    assert fixed["fixes_received"] == [20] * 5 and fixed["fixes_lost_total"] == 0
    # All lost: the dead reckoning of the whole run, its chord after 200 m.
    assert unfixed["fixes_received_total"] == 0 and unfixed["fixes_lost"] == [20] * 5
    assert unfixed["navigation_error_final_m"] == pytest.approx(2.0 * 200.0 * math.sin(beta / 2.0), rel=1e-9)
    assert unfixed["navigation_error_final_m"] > 2.0 * bound


def test_fix_losses_follow_their_probability():
    m = shoal.simulate(coasting(200, 2, {"fix_interval": 1.0, "fix_loss": 0.3}, duration=20.0)).metrics
    total = m["fixes_received_total"] + m["fixes_lost_total"]
    assert total == 200 * 20
    assert m["fixes_lost_total"] / total == pytest.approx(0.3, abs=0.03)  # binomial std 0.007


def settled(vehicle: dict | None, dim: int, beta: float) -> tuple[shoal.Run, float]:
    """One AUV at rest sent 200 m to its target with heading bias `beta` and nothing else: (the run, 200 m)."""
    start = np.array([0.0, 0.0] + [-10.0] * (dim - 2))
    target = start + np.array([160.0, 120.0] + [0.0] * (dim - 2))
    data = {"name": "settled", "dim": dim, "integrator": {"dt": 0.02, "duration": 400.0, "record_every": 100},
            "target": {"position": target.tolist(), "safe_radius": 5.0},
            "agents": {"positions": [start.tolist()]}, "controller": {"terms": [ATTRACTION, DAMPING]},
            "navigation": {"heading_bias": beta}}
    if vehicle is not None:
        data["vehicle"] = vehicle
    return shoal.simulate(Scenario.from_dict(data)), float(np.linalg.norm(target - start))


def turned_about(points: np.ndarray, centre: np.ndarray, angle: float) -> np.ndarray:
    """(F, D) `points` turned by `angle` (rad) about the vertical through `centre`."""
    c, s = math.cos(angle), math.sin(angle)
    out = points - centre
    out[:, :2] = out[:, :2] @ np.array([[c, s], [-s, c]])
    return out + centre


@pytest.mark.parametrize("vehicle", [None, SURGE_YAW, {"type": "remus100"}],
                         ids=["double-integrator", "surge-yaw", "remus100"])
@pytest.mark.parametrize("dim", [2, 3])
def test_an_auv_with_a_bias_flies_its_course_in_a_turned_frame(vehicle, dim):
    """A heading bias turns everything the AUV senses and does by β, so it flies the course it would fly
    without one, as it believes: truly, that course turned by −β about its start. It settles where it
    believes the goal is, the chord 2·L·sin(β/2) from it: the control acts on the estimate, arrival is
    measured on the truth."""
    vehicle = in_dim(vehicle, dim)
    beta = 0.1
    nominal, distance = settled(vehicle, dim, 0.0)
    biased, _ = settled(vehicle, dim, beta)
    start = nominal.positions[0, 0]
    chord = 2.0 * distance * math.sin(beta / 2.0)  # 19.98 m
    course = turned_about(nominal.positions[:, 0], start, -beta)
    # Exact for a point model started at rest; a REMUS 100 starts along its true heading, β off its course.
    tolerance = 1e-6 if vehicle is None else 0.02 * chord
    assert np.max(np.linalg.norm(biased.positions[:, 0] - course, axis=1)) < tolerance
    target = np.asarray(nominal.scenario.target.position)
    if np.linalg.norm(nominal.positions[-1, 0] - target) < 1.0:  # the point models settle on the goal
        assert np.linalg.norm(biased.positions[-1, 0] - target) == pytest.approx(chord, rel=0.05)
        assert nominal.metrics["all_arrived"] and not biased.metrics["all_arrived"]
    # The estimate is the truth turned by β about the start: they end the chord at the AUV's final distance
    # from the start apart (the goal's distance for one that settles there; a REMUS cannot rest, and ends
    # wherever its drift near the goal has taken it).
    reach = np.linalg.norm((biased.positions[-1, 0] - start)[:2])
    assert biased.metrics["navigation_error_final_m"] == pytest.approx(2.0 * reach * math.sin(beta / 2.0), rel=0.05)
    assert reach == pytest.approx(distance, rel=0.1)  # near its goal


def passing_a_rock(navigation: dict | None) -> dict:
    """One AUV flying 200 m east past a rock 4 m south of its way (2 m of water between its way and the
    rock), with the safety filter as its only protection, and `navigation`: the metrics."""
    data = {"name": "rock", "dim": 2, "integrator": {"dt": 0.02, "duration": 300.0, "record_every": 50},
            "target": {"position": [200.0, 0.0], "safe_radius": 15.0},
            "obstacles": [{"type": "disc", "centre": [100.0, -4.0], "radius": 2.0}],
            "agents": {"positions": [[0.0, 0.0]]}, "controller": {"terms": [ATTRACTION, DAMPING]},
            "safety": {"filter": {"lookahead": 20.0}}}
    if navigation is not None:
        data["navigation"] = navigation
    return shoal.simulate(Scenario.from_dict(data)).metrics


def test_the_filter_keeps_the_true_clearance_only_with_room_for_the_error_bound():
    # A bias of +0.05 rad carries the AUV 5 m south of where it believes it is by the rock: into it.
    drift = {"heading_bias": 0.05}
    assert passing_a_rock(None)["collisions"] == 0
    trusting = passing_a_rock({**drift, "filter_uncertainty": False})
    careful = passing_a_rock({**drift, "filter_uncertainty": True})
    assert trusting["collisions_with_obstacles"] == 1 and trusting["min_clearance_m"] < 0.0
    assert careful["collisions"] == 0 and careful["min_clearance_m"] >= careful["required_clearance_m"]
    assert careful["navigation_bound_exceeded"] == 0.0 and careful["all_arrived"]


@pytest.mark.parametrize("links", [False, True], ids=["estimates-known", "acoustic-links"])
def test_the_thread_count_changes_no_bit(links):
    data = shoal.Scenario.load("paper").to_dict()
    data["integrator"]["duration"] = 2.0
    data["target"]["safe_radius"] = 100.0  # room for 600 AUVs at the spacing
    data["agents"] = {"grid": {"origin": [-300.0, -300.0], "spacing": 7.0, "columns": 30, "count": 600},
                      "velocity_jitter": 1.0}
    data["provenance"] = {k: v for k, v in data["provenance"].items() if not k.startswith("agents.")}
    data["navigation"] = {"velocity_noise": 0.05, "heading_bias": 0.01, "heading_bias_std": 0.02,
                          "fix_interval": 0.3, "fix_noise": 0.5, "fix_loss": 0.3}
    data["safety"] = {"filter": {}}
    if links:  # the broadcasts carry the estimates and their bounds
        data["acoustic"] = {"range": 12.0, "latency": 0.1, "loss": 0.2, "position_noise": 0.1}
    scenario = Scenario.from_dict(data)
    assert scenario.n_agents >= 512  # the engine splits the swarm across threads
    one, two = shoal.simulate(scenario, threads=1), shoal.simulate(scenario, threads=2)
    for key in ("positions", "velocities", "controls"):
        assert getattr(one, key).tobytes() == getattr(two, key).tobytes()
    assert one.series["navigation_error_m"].tobytes() == two.series["navigation_error_m"].tobytes()
    assert one.metrics == two.metrics and one.metrics["fixes_lost_total"] > 0


def test_exact_sensors_keep_the_estimate_on_the_truth():
    paper = Scenario.load("paper")
    exact = Scenario.from_dict({**paper.to_dict(), "navigation": {"fix_interval": 10.0}})
    truth, estimated = shoal.simulate(paper), shoal.simulate(exact)
    assert estimated.metrics["navigation_error_max_m"] < 1e-9  # only the rounding of the sums
    np.testing.assert_allclose(estimated.positions, truth.positions, rtol=0, atol=1e-6)
    assert estimated.metrics["fixes_received_total"] == 10 * 25


def test_the_builtin_arrives_safely_and_reports_its_error():
    m = shoal.simulate("paper-navigation").metrics
    assert m["success"]
    assert 0.3 < m["navigation_error_mean_m"] < 3.0 and m["navigation_error_max_m"] < 10.0
    assert m["navigation_bound_exceeded"] < 0.01
    received, lost = m["fixes_received_total"], m["fixes_lost_total"]
    assert received + lost == 10 * 50 and lost / (received + lost) == pytest.approx(0.1, abs=0.05)


def test_a_run_folder_holds_the_error_series(tmp_path):
    import pyarrow.parquet as pq

    from shoal.running.folder import write_run

    folder = write_run(shoal.simulate(coasting(2, 2, {"heading_bias": 0.1}, duration=5.0)), tmp_path / "run")
    table = pq.read_table(folder / "series.parquet")
    assert "navigation_error_m" in table.column_names
    assert np.all(np.isfinite(table.column("navigation_error_m").to_numpy()))


@pytest.mark.parametrize(("key", "value", "reason"), [
    ("fix_loss", 1.5, "less than or equal to 1"),
    ("fix_interval", 0.0, "greater than 0"),
    ("velocity_noise", -0.1, "greater than or equal to 0"),
    ("heading_bias", 2.0, "less than or equal to 1.57"),
    ("heading_bias_std", float("nan"), "finite"),
])
def test_invalid_values_are_refused_by_key(key, value, reason):
    data = Scenario.load("paper-navigation").to_dict()
    data["navigation"][key] = value
    with pytest.raises(ScenarioError) as error:
        Scenario.from_dict(data)
    assert error.value.key == f"navigation.{key}" and reason in str(error.value)


def test_a_misspelt_key_suggests_the_right_one():
    data = Scenario.load("paper-navigation").to_dict()
    data["navigation"]["fix_intervall"] = 5.0
    with pytest.raises(ScenarioError, match="did you mean 'fix_interval'"):
        Scenario.from_dict(data)


def test_environments_refuse_drifting_navigation():
    from shoal.interfaces.worlds import Worlds

    with pytest.raises(Exception, match="navigation"):
        Worlds(Scenario.load("paper-navigation"), batch=1)


def test_the_replay_plots_the_error_with_its_peaks():
    from shoal.seeing.replay import MAX_SERIES_POINTS, replay_data

    run = shoal.simulate("paper-navigation")
    data = replay_data(run)
    plotted = data["series"]["navigation_error_m"]
    assert len(run.t) > len(plotted) == MAX_SERIES_POINTS  # decimated: each point the largest of its frames
    assert max(plotted) == pytest.approx(run.series["navigation_error_m"].max(), abs=1e-4)
    assert data["metrics"]["navigation_error_mean_m"] == run.metrics["navigation_error_mean_m"]
