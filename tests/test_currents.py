"""Ocean currents: a passive vehicle drifts exactly as the field says, a NetCDF field is the field it was
written from, the engine equals the reference with a current on, and the paper still works under a cross
current."""

from __future__ import annotations

import json

import numpy as np
import pytest
import shoal
from conftest import random_world
from shoal import ScenarioError, _core, reference
from shoal.spec.currents import GriddedCurrent, write_netcdf

RTOL = 1e-12


def passive(current: dict, q: np.ndarray, dim: int = 2, dt: float = 0.02) -> dict:
    """A world without control terms (u = 0) in the given current."""
    return {"dim": dim, "dt": dt, "target": {"position": [1e4] * dim, "safe_radius": 1.0}, "obstacles": [],
            "terms": [], "current": current}


def drift(world: dict, q: np.ndarray, steps: int, every: int = 1) -> dict:
    return _core.Simulation(_core.World(json.dumps(world)), q, np.zeros_like(q)).advance(steps, every)


def test_a_passive_vehicle_drifts_with_a_uniform_current():
    q0 = np.array([[0.0, 0.0], [10.0, -5.0], [3.0, 7.0]])
    sim = _core.Simulation(_core.World(json.dumps(passive({"type": "uniform", "velocity": [0.3, -0.2]}, q0))), q0, np.zeros_like(q0))
    frames = sim.advance(500, 50)
    expected = q0 + frames["t"][:, None, None] * np.array([0.3, -0.2])
    np.testing.assert_allclose(frames["q"], expected, rtol=RTOL, atol=1e-12)
    assert np.all(frames["p"] == 0.0)  # p is the velocity through the water: the current does not change it
    # The path length is over ground: the drift counts, though the vehicle never moves through the water.
    np.testing.assert_allclose(sim.metrics()["agents"]["path_length"], 500 * 0.02 * np.hypot(0.3, -0.2), rtol=1e-12)


def test_a_passive_vehicle_drifts_with_a_shear_current():
    # c = (0.5 + 0.02 (y - 10), 0): each AUV keeps its y and moves along x at the speed of its layer.
    shear = {"type": "shear", "velocity": [0.5, 0.0], "gradient": [0.02, 0.0], "axis": 1, "origin": 10.0}
    q0 = np.array([[0.0, 0.0], [0.0, 10.0], [5.0, 40.0]])
    frames = drift(passive(shear, q0), q0, 1000, 100)
    speed = 0.5 + 0.02 * (q0[:, 1] - 10.0)
    expected = q0 + frames["t"][:, None, None] * np.stack([speed, 0 * speed], axis=1)
    np.testing.assert_allclose(frames["q"], expected, rtol=RTOL, atol=1e-12)
    # A 3-D shear in depth: the water at z = -20 m is still, faster toward the surface.
    depth = {"type": "shear", "velocity": [0.4, 0.0, 0.0], "gradient": [0.02, 0.0, 0.0], "axis": 2}
    q3 = np.array([[0.0, 0.0, -20.0], [0.0, 0.0, -5.0]])
    frames = drift(passive(depth, q3, dim=3), q3, 100)
    np.testing.assert_allclose(frames["q"][-1, :, 0], 2.0 * np.array([0.0, 0.3]), rtol=RTOL, atol=1e-12)


def test_shear_along_the_flow_converges_to_the_exponential_solution():
    # ẋ = a + b x: x(t) = (x0 + a/b) e^{bt} - a/b; the drift is explicit Euler, first order in dt.
    a, b, x0, t = 0.5, 0.01, 3.0, 20.0
    exact = (x0 + a / b) * np.exp(b * t) - a / b
    errors = []
    for dt in (0.04, 0.02):
        shear = {"type": "shear", "velocity": [a, 0.0], "gradient": [b, 0.0], "axis": 0}
        q = np.array([[x0, 0.0]])
        errors.append(abs(drift(passive(shear, q, dt=dt), q, round(t / dt), round(t / dt))["q"][-1, 0, 0] - exact))
    assert errors[1] < 2e-3 and errors[0] / errors[1] == pytest.approx(2.0, rel=0.01)


@pytest.mark.parametrize("profile", ["lamb_oseen", "rankine"])
def test_a_vortex_turns_a_passive_vehicle_as_the_reference_says(profile):
    vortex = {"type": "vortex", "centre": [5.0, 3.0], "circulation": 40.0, "core_radius": 6.0, "profile": profile}
    q0 = np.array([[10.0, 3.0], [0.0, 0.0], [5.0, 3.0], [25.0, 3.0], [5.0, 9.0]])
    world = passive(vortex, q0)
    # One step from rest measures the field itself: the analytic tangential speed.
    step = (drift(world, q0, 1)["q"][1] - q0) / world["dt"]
    r = np.linalg.norm(q0 - [5.0, 3.0], axis=1)
    if profile == "lamb_oseen":
        speed = np.divide(40.0 * (1 - np.exp(-r**2 / 36.0)), 2 * np.pi * r, out=np.zeros_like(r), where=r > 0)
    else:
        speed = np.where(r <= 6.0, 40.0 * r / (2 * np.pi * 36.0), 40.0 / (2 * np.pi * np.maximum(r, 1e-300)))
    np.testing.assert_allclose(np.linalg.norm(step, axis=1), speed, rtol=1e-12, atol=1e-15)
    assert np.all(np.einsum("nd,nd->n", step, q0 - [5.0, 3.0]) == pytest.approx(0.0, abs=1e-12))  # tangential
    assert step[0, 1] > 0  # counter-clockwise for a positive circulation
    frames = drift(world, q0, 2000, 100)
    oracle = reference.simulate(q0, np.zeros_like(q0), world, 2000, 100)
    np.testing.assert_allclose(frames["q"], oracle["q"], rtol=RTOL, atol=1e-10)
    np.testing.assert_array_equal(frames["q"][:, 2], np.tile(q0[2], (len(frames["t"]), 1)))  # still on the axis
    radius = np.linalg.norm(frames["q"][:, 0] - [5.0, 3.0], axis=1)
    assert radius.max() - radius.min() < 0.1  # explicit Euler spirals outward, slowly (r (1 + ω²dt²)^(k/2))


def analytic(x, y, t=0.0):
    """A smooth, non-bilinear field (m/s) for the NetCDF tests, scaled in time."""
    return np.stack([0.3 * np.sin(x / 40.0) + 0.01 * y, -0.2 * np.cos(y / 30.0) + 0.002 * x * np.cos(t / 50.0)], axis=-1)


def gridded(tmp_path, times=None):
    xs, ys = np.linspace(-50.0, 350.0, 41), np.linspace(-50.0, 350.0, 33)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    if times is None:
        values = analytic(X, Y)
    else:
        values = np.stack([analytic(X, Y, t) for t in times])
    return write_netcdf(tmp_path / "field.nc", [xs, ys], values, times), xs, ys


def test_a_netcdf_current_is_its_field_at_grid_points_and_interpolates_between(tmp_path):
    times = np.array([0.0, 50.0, 100.0])
    path, xs, ys = gridded(tmp_path, times)
    spec = GriddedCurrent(file=str(path)).grid(2)
    assert spec["axes"][0] == xs.tolist() and spec["times"] == times.tolist()
    X, Y = np.meshgrid(xs[::5], ys[::4], indexing="ij")
    nodes = np.stack([X.ravel(), Y.ravel()], axis=1)
    for t in times:
        np.testing.assert_allclose(reference.current_velocity(nodes, spec, t), analytic(nodes[:, 0], nodes[:, 1], t),
                                   rtol=0, atol=1e-15)
    # Between the nodes: bilinear in space (exact for a bilinear field), linear in time, close to the field.
    rng = np.random.default_rng(1)
    q = rng.uniform(0.0, 300.0, size=(200, 2))
    i = np.searchsorted(xs, q[:, 0]) - 1
    j = np.searchsorted(ys, q[:, 1]) - 1
    wx = (q[:, 0] - xs[i]) / (xs[i + 1] - xs[i])
    wy = (q[:, 1] - ys[j]) / (ys[j + 1] - ys[j])

    def bilinear(t):
        f = lambda a, b: analytic(a, b, t)
        return ((1 - wx) * (1 - wy))[:, None] * f(xs[i], ys[j]) + (wx * (1 - wy))[:, None] * f(xs[i + 1], ys[j]) \
            + ((1 - wx) * wy)[:, None] * f(xs[i], ys[j + 1]) + (wx * wy)[:, None] * f(xs[i + 1], ys[j + 1])

    got = reference.current_velocity(q, spec, 75.0)
    np.testing.assert_allclose(got, 0.5 * bilinear(50.0) + 0.5 * bilinear(100.0), rtol=0, atol=1e-14)
    # At a sample time only the spatial error is left: |f''| h²/8 per axis, under 1e-2 m/s for this grid.
    assert np.abs(reference.current_velocity(q, spec, 50.0) - analytic(q[:, 0], q[:, 1], 50.0)).max() < 1e-2
    # The engine measures the same field: one step from rest at t = 0.
    world = passive(spec, q)
    step = (drift(world, q, 1)["q"][1] - q) / world["dt"]
    np.testing.assert_allclose(step, bilinear(0.0), rtol=1e-10, atol=1e-12)


def test_engine_equals_reference_with_a_gridded_current(tmp_path):
    path, _, _ = gridded(tmp_path, np.array([0.0, 0.5, 1.0]))
    world, q, p = random_world(7, 25)
    world["current"] = GriddedCurrent(file=str(path)).grid(2)
    frames = _core.Simulation(_core.World(json.dumps(world)), q, p).advance(150, 1)
    oracle = reference.simulate(q, p, world, 150)
    for key in ("q", "p", "u"):
        assert np.max(np.abs(frames[key] - oracle[key])) <= RTOL * np.max(np.abs(oracle[key])) * 10, key


CURRENTS = {
    "uniform": {"type": "uniform", "velocity": [0.4, -0.3, 0.05]},
    "shear": {"type": "shear", "velocity": [0.2, 0.1, 0.0], "gradient": [0.01, -0.02, 0.001], "axis": 1, "origin": 5.0},
    "lamb-oseen": {"type": "vortex", "centre": [20.0, 20.0, 0.0], "circulation": 60.0, "core_radius": 8.0},
    "rankine": {"type": "vortex", "centre": [20.0, 20.0, 0.0], "circulation": -60.0, "core_radius": 8.0,
                "profile": "rankine"},
}


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("name", sorted(CURRENTS))
@pytest.mark.parametrize("vehicle", [None, {"type": "surge_yaw", "v_max": 30.0, "a_max": 5.0, "turn_rate_max": 2.0}])
def test_engine_equals_reference_with_a_current(dim, name, vehicle):
    world, q, p = random_world(3, 20, dim)
    current = dict(CURRENTS[name])
    for key in ("velocity", "gradient", "centre"):
        if key in current:
            current[key] = current[key][:dim]
    world["current"] = current
    if vehicle is not None:
        world["vehicle"] = {**vehicle, **({"depth_rate_max": 30.0} if dim == 3 else {})}
    frames = _core.Simulation(_core.World(json.dumps(world)), q, p).advance(200, 1)
    oracle = reference.simulate(q, p, world, 200)
    for key in ("q", "p", "u"):
        error = np.max(np.abs(frames[key] - oracle[key]))
        assert error <= RTOL * np.max(np.abs(oracle[key])) * 10, (key, error)


def test_same_bytes_for_any_thread_count_in_a_current():
    from test_engine import run_bytes

    world, q, p = random_world(5, 1500, obstacles=20)
    world["current"] = {"type": "vortex", "centre": [100.0, 100.0], "circulation": 500.0, "core_radius": 30.0}
    one = run_bytes(world, q, p, threads=1)
    assert run_bytes(world, q, p, threads=8) == one


def test_still_water_changes_nothing():
    paper = shoal.Scenario.load("paper")
    assert "current" not in paper.world()
    world, q, p = random_world(4, 20)
    plain = _core.Simulation(_core.World(json.dumps(world)), q, p).advance(50)
    world["current"] = {"type": "uniform", "velocity": [0.0, 0.0]}
    still = _core.Simulation(_core.World(json.dumps(world)), q, p).advance(50)
    for key in ("q", "p", "u"):
        assert plain[key].tobytes() == still[key].tobytes()


@pytest.mark.parametrize("current, key", [
    ({"type": "uniform", "velocity": [0.1, 0.2, 0.3]}, "current.velocity"),
    ({"type": "vortex", "centre": [0.0, 0.0], "circulation": 1.0, "core_radius": -2.0}, "current.core_radius"),
    ({"type": "shear", "velocity": [0.1, 0.0], "gradient": [0.0, 0.0], "axis": 2}, "current.axis"),
    ({"type": "gridded", "file": "no-such-file.nc"}, "current.file"),
    ({"type": "whirl"}, "current.type"),
    ({"type": "uniform", "velocity": [0.1, 0.2], "bogus": 1}, "current.bogus"),
])
def test_bad_currents_are_refused_naming_the_key(current, key):
    data = shoal.Scenario.load("paper").to_dict()
    data["current"] = current
    with pytest.raises(ScenarioError) as error:
        shoal.Scenario.from_dict(data)
    assert error.value.key == key
    if current.get("type") == "whirl":
        assert error.value.reason == "unknown current type; known: gridded, shear, uniform, vortex"


def test_a_scenario_reads_its_netcdf_file_relative_to_itself(tmp_path):
    path, _, _ = gridded(tmp_path)
    data = shoal.Scenario.load("paper-current").to_dict()
    (tmp_path / "s.toml").write_text(shoal.Scenario.from_dict({**data, "current": {"type": "gridded", "file": str(path)}})
                                     .to_toml().replace(str(path), path.name))
    loaded = shoal.Scenario.load(tmp_path / "s.toml")
    assert loaded.world()["current"]["type"] == "gridded"


def test_the_paper_under_a_cross_current_still_arrives_without_collision():
    run = shoal.simulate("paper-current")
    m = run.metrics
    assert m["all_arrived"] and m["min_clearance_m"] > 0.0
    assert m["min_separation_m"] > 0.5 * run.scenario.controller.terms[0].d
    # The current changed the tracks (the AUVs were drifted), and the same law still got them through.
    paper = shoal.simulate("paper", record_every=run.scenario.integrator.record_every)
    assert np.abs(run.positions[-1] - paper.positions[-1]).max() > 1.0
    ground = np.diff(run.positions, axis=0) / run.scenario.integrator.dt
    np.testing.assert_allclose(ground - run.velocities[1:], np.broadcast_to([0.25, -0.25], ground.shape), atol=1e-9)
    fig = shoal.tracks_figure(run)
    assert any(c.get_gid() == "current" for c in fig.axes[0].collections)
    assert not any(c.get_gid() == "current" for c in shoal.tracks_figure(paper).axes[0].collections)


def test_each_term_apart_reckons_the_damping_over_the_ground_as_the_step_does():
    """Controller.control_by_term in a current: the damping is −c2γ(p + c(q, t)), the velocity over the
    ground, as the engine's step and Controller.control have it; the terms add up to control."""
    world = passive({"type": "uniform", "velocity": [0.6, -0.3]}, np.zeros((3, 2)))
    world["terms"] = [{"type": "damping", "c2_gamma": 0.5},
                      {"type": "exponential_attraction", "lambda": 50.0, "alpha_g": 5.0, "beta": 0.5, "m": 2.0,
                       "l_g": 150.0, "conic": True, "printed_sign": False}]
    q = np.array([[0.0, 0.0], [10.0, 5.0], [-20.0, 3.0]])
    p = np.array([[1.0, 0.0], [0.0, 0.5], [-0.2, 0.1]])
    controller = _core.Controller(_core.World(json.dumps(world)))
    by_term = controller.control_by_term(q, p, 4.0)
    np.testing.assert_allclose(by_term[0], -0.5 * (p + [0.6, -0.3]), rtol=1e-12)
    np.testing.assert_allclose(by_term.sum(axis=0), controller.control(q, p, 4.0), rtol=1e-12, atol=1e-12)
