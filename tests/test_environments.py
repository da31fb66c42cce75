"""The reinforcement-learning environments: Gymnasium's and PettingZoo's API checks, the scripted baseline
(the paper's law as the policy) moving the swarm as `shoal run` does, observations and rewards checked
against NumPy from the true state, episodes, seeding, the same bits for any thread count and batch, bad
input, rendering, and the training example on a tiny budget."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test

import shoal
from shoal import ScenarioError
from shoal.interfaces.baseline import LawPolicy
from shoal.interfaces.gymnasium_env import ENV_ID, ShoalEnv
from shoal.interfaces.pettingzoo_env import ShoalParallelEnv
from shoal.interfaces.vector_env import ShoalVectorEnv
from shoal.interfaces.worlds import Worlds

ROOT = Path(__file__).resolve().parents[1]


def with_environment(name: str, **table) -> shoal.Scenario:
    base = shoal.Scenario.load(name)
    return shoal.Scenario.from_dict({**base.to_dict(), "environment": table}, source=f"{name} + [environment]")


@pytest.mark.parametrize("name", ["paper", "paper-3d", "ship-crossing", "paper-surge-yaw"])
def test_gymnasium_check_env_passes(name):
    env = gym.make(ENV_ID, scenario=name, render_mode="rgb_array")
    check_env(env.unwrapped)
    n, d = shoal.Scenario.load(name).n_agents, shoal.Scenario.load(name).dim
    assert env.action_space.shape == (n, d)
    assert env.observation_space.shape == (n, env.unwrapped.worlds.observation_size)


@pytest.mark.parametrize("name", ["paper", "paper-3d", "harbour-walls"])
def test_pettingzoo_parallel_api_and_seed_tests_pass(name):
    parallel_api_test(ShoalParallelEnv(name), num_cycles=100)
    parallel_seed_test(lambda: ShoalParallelEnv(with_environment(name, position_jitter=0.5)), num_cycles=20)


def filtered_paper() -> shoal.Scenario:
    """paper through the safety filter, with a separation that makes it intervene."""
    base = shoal.Scenario.load("paper").to_dict()
    return shoal.Scenario.from_dict({**base, "safety": {"separation": 6.0, "filter": {}}}, source="paper + filter")


@pytest.mark.parametrize("name", ["paper", "paper-3d", "ship-crossing", "paper-limited", "paper-surge-yaw",
                                  "cul-de-sac-discs", "wall-trap", "paper-acoustic", "filtered"])
def test_the_law_as_the_policy_moves_the_swarm_as_shoal_run(name):
    """The scripted baseline: the scenario's law, decided in each world as the run decides it (the
    guidance's way in cul-de-sac-discs, the escape's memory in wall-trap, what the links carried in
    paper-acoustic, the safety filter), reproduces the run bit for bit, so it arrives as `shoal run` does
    and keeps the same clearance."""
    base = filtered_paper() if name == "filtered" else shoal.Scenario.load(name)
    scenario = shoal.Scenario.from_dict({**base.to_dict(), "environment": {"end_on_arrival": False, "end_on_collision": False}},
                                      source=name)
    run = shoal.simulate(base, threads=1)
    if name == "filtered":
        assert run.metrics["filter"]["adjusted_steps"] > 0  # the filter changes commands
    worlds = Worlds(scenario, 1, threads=1)
    policy = LawPolicy(worlds)
    target, r = np.asarray(scenario.target.position), scenario.target.safe_radius
    arrived_at = np.full(worlds.n_agents, np.nan)
    clearance = np.inf
    for k in range(scenario.integrator.steps):
        step = worlds.step(policy(worlds))
        positions = target - step.final_observations[0, :, : worlds.dim]
        newly = np.isnan(arrived_at) & (np.linalg.norm(positions - target, axis=1) <= r)
        arrived_at[newly] = (k + 1) * scenario.integrator.dt
        clearance = min(clearance, step.clearances[0].min())
    assert step.truncated[0] and not step.terminated[0]
    assert np.array_equal(positions, run.positions[-1])
    expected = np.array([np.nan if a is None else a for a in run.metrics["arrival_time_s"]])
    np.testing.assert_allclose(arrived_at, expected, rtol=0, atol=1e-9, equal_nan=True)
    assert step.arrivals[0].all() == run.metrics["all_arrived"]
    if run.metrics["min_clearance_m"] is not None:
        assert clearance == run.metrics["min_clearance_m"]


def brute_force_observation(worlds: Worlds, q: np.ndarray, p: np.ndarray, t: float) -> np.ndarray:
    """Every AUV's observation (N, O) from the true state (N, D), in NumPy: neighbours by brute force
    within the proximity range, obstacle surfaces from the engine's signed distances at time t."""
    spec, d = worlds.spec, worlds.dim
    compiled = worlds.scenario.compiled
    target = np.asarray(worlds.scenario.target.position, dtype=float)
    delta, normal = compiled.closest(q, t)
    rows = []
    for i in range(len(q)):
        row = [target - q[i], p[i]]
        dist = np.linalg.norm(q - q[i], axis=1)
        near = [j for j in np.lexsort((np.arange(len(q)), dist)) if j != i and dist[j] < compiled.interaction_range]
        for k in range(spec["neighbours"]):
            row += [q[near[k]] - q[i], p[near[k]] - p[i], [1.0]] if k < len(near) else [np.zeros(2 * d + 1)]
        seen = [m for m in np.lexsort((np.arange(delta.shape[1]), delta[i])) if delta[i, m] <= spec["obstacle_range"]]
        for k in range(spec["obstacles"]):
            if k < len(seen):
                row += [[delta[i, seen[k]]], normal[i, seen[k]], [1.0]]
            else:
                row += [[spec["obstacle_range"]], np.zeros(d + 1)]
        rows.append(np.concatenate([np.ravel(x) for x in row]))
    return np.stack(rows)


@pytest.mark.parametrize("name", ["long-wall", "cul-de-sac-discs", "wreck-3d"])
def test_a_guided_world_observes_its_way(name):
    """With guidance each AUV observes the planned way: its direction (a unit vector, leading into open
    water) and its length to the safe area, at least the straight distance (and
    longer where a wall is in the way), shorter for each AUV once the law has flown it a while."""
    worlds = Worlds(shoal.Scenario.load(name), 1, threads=1)
    layout, scenario = worlds.observation_layout(), worlds.scenario
    d, k, m = worlds.dim, worlds.spec["neighbours"], worlds.spec["obstacles"]
    assert worlds.observation_size == 2 * d + (d + 1) + k * (2 * d + 1) + m * (d + 2)
    assert max(s.stop for s in layout.values()) == worlds.observation_size
    target, r = np.asarray(scenario.target.position), scenario.target.safe_radius
    first = None
    for _ in range(50):
        obs, q = worlds.observations()[0], worlds.positions()[0]
        direction, length = obs[:, layout["way_direction"]], obs[:, layout["way_length"]][:, 0]
        np.testing.assert_allclose(np.linalg.norm(direction, axis=1), 1.0, atol=1e-6)
        slack = scenario.guidance.resolution * np.sqrt(worlds.dim)  # the length is its cell's
        assert np.all(length >= np.linalg.norm(target - q, axis=1) - r - slack)
        ahead = q + scenario.guidance.resolution * direction  # a cell along the way is water
        assert scenario.compiled.nearest_obstacle(ahead, float(worlds.times()[0]))[0].min() > 0.0
        first = length if first is None else first
        for _ in range(20):
            worlds.step(worlds.law_actions())
    assert np.all(length < first)  # every AUV is nearer home along its way
    if name == "long-wall":  # the wall stands between the starts and the target
        start = Worlds(scenario, 1).observations()[0]
        assert np.all(start[:, layout["way_length"]][:, 0] > np.linalg.norm(start[:, layout["target_offset"]], axis=1) + 20.0)


def test_asking_the_law_changes_no_world():
    """law_actions is a question: worlds stepped with other actions after it move as if it had not been
    asked, and the law's memory (wall-trap's escape) is as if it had not been asked."""
    scenario = with_environment("wall-trap", end_on_collision=False)
    asked, not_asked = Worlds(scenario, 2, threads=1), Worlds(scenario, 2, threads=1)
    rng = np.random.default_rng(4)
    for _ in range(300):
        law = asked.law_actions()
        actions = law + rng.uniform(-0.5, 0.5, law.shape)
        a, b = asked.step(actions), not_asked.step(actions)
        assert np.array_equal(a.observations, b.observations) and np.array_equal(a.rewards, b.rewards)
    assert np.array_equal(asked.law_actions(), not_asked.law_actions())  # the escape's memory too


@pytest.mark.parametrize("name", ["paper", "paper-3d", "ship-crossing"])
def test_observations_are_the_relative_state_in_si_units(name):
    scenario = with_environment(name, neighbours=3, obstacles=2, obstacle_range=40.0, position_jitter=1.0)
    worlds = Worlds(scenario, 3, threads=1)
    rng = np.random.default_rng(0)
    worlds.reset([11, 12, 13])
    for _ in range(40):
        obs = worlds.observations()
        q, p, t = worlds.positions(), worlds.velocities(), worlds.times()
        for b in range(worlds.batch):
            np.testing.assert_allclose(obs[b], brute_force_observation(worlds, q[b], p[b], float(t[b])), atol=1e-9)
        worlds.step(rng.uniform(-2, 2, (3, worlds.n_agents, worlds.dim)))
    layout = worlds.observation_layout()
    assert layout["target_offset"] == slice(0, worlds.dim)
    assert max(s.stop for s in layout.values()) == worlds.observation_size


def test_the_reward_is_its_documented_parts():
    weights = {"progress": 1.5, "arrival": 7.0, "collision": 50.0, "clearance": 3.0, "effort": 0.01}
    scenario = with_environment("paper", reward=weights, clearance_margin=100.0, max_acceleration=4.0)
    worlds = Worlds(scenario, 2, threads=1)
    target = np.asarray(scenario.target.position)
    dt = scenario.integrator.dt
    rng = np.random.default_rng(1)
    for _ in range(30):
        q0 = worlds.positions()
        u = rng.uniform(-8, 8, (2, worlds.n_agents, 2))
        step = worlds.step(u)
        q1 = worlds.positions()
        norm = np.linalg.norm(u, axis=2, keepdims=True)
        applied = np.where(norm > 4.0, u * (4.0 / norm), u)
        clearance = np.stack([scenario.compiled.nearest_obstacle(q1[b], float(worlds.times()[b]))[0] for b in range(2)])
        np.testing.assert_array_equal(step.clearances, clearance)
        progress = np.linalg.norm(q0 - target, axis=2) - np.linalg.norm(q1 - target, axis=2)
        expected = (weights["progress"] * progress - weights["effort"] * (applied**2).sum(axis=2) * dt
                    - weights["clearance"] * np.maximum(0.0, 1.0 - clearance / 100.0))
        assert not step.collisions.any() and not step.done.any()
        np.testing.assert_allclose(step.rewards, expected, rtol=1e-12, atol=1e-12)


def test_a_collision_ends_the_episode_and_the_next_one_starts():
    scenario = with_environment("paper", max_steps=5000)
    worlds = Worlds(scenario, 1, threads=1)
    start = worlds.observations()
    toward = scenario.obstacles[0].centre - worlds.positions()[0]  # every AUV straight at obstacle 0
    u = 3.0 * toward / np.linalg.norm(toward, axis=1, keepdims=True)
    for k in range(5000):
        step = worlds.step(u[None])
        if step.done[0]:
            break
    assert step.terminated[0] and not step.truncated[0] and step.collisions[0].any()
    hit = step.collisions[0]
    required = scenario.world()["safety"]
    q = np.asarray(scenario.target.position) - step.final_observations[0, :, :2]
    gaps = np.linalg.norm(q[:, None] - q[None], axis=2) + np.diag(np.full(len(q), np.inf))
    too_close = (step.clearances[0] < required["clearance"]) | (gaps.min(axis=1) < required["separation"])
    np.testing.assert_array_equal(hit, too_close)  # exactly the AUVs closer than the scenario requires
    assert (step.rewards[0][hit] < -100.0 + 1.0).all()  # the collision's 100, less at most a metre of progress
    np.testing.assert_array_equal(step.observations, start)  # auto-reset: episode 1 of seed 0, no jitter
    assert not np.array_equal(step.final_observations, start)
    assert worlds.core.episodes() == [(0, 1)] and worlds.core.episode_steps()[0] == 0


def test_episodes_are_truncated_after_max_steps():
    env = ShoalEnv(with_environment("paper", max_steps=7, action_repeat=3))
    env.reset(seed=0)
    for k in range(7):
        _, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
        assert truncated == (k == 6) and not terminated
    assert info["time"] == pytest.approx(7 * 3 * 0.02)


def test_same_bits_for_any_thread_count_and_any_batch():
    scenario = with_environment("paper", position_jitter=1.0, velocity_jitter=0.5, max_steps=40, action_repeat=5)
    one, two = Worlds(scenario, 6, threads=1), Worlds(scenario, 6, threads=2)
    seeds = [5, 9, 5, 2, 7, 3]
    alone = Worlds(scenario, 1, threads=1)
    first = one.reset(seeds)
    assert np.array_equal(first, two.reset(seeds))
    assert np.array_equal(first[0], first[2]) and not np.array_equal(first[0], first[1])
    np.testing.assert_array_equal(alone.reset([9])[0], first[1])
    rng = np.random.default_rng(2)
    for _ in range(100):  # past the end of the first episodes: auto-reset on both
        u = rng.uniform(-6, 6, (6, 10, 2))
        a, b, c = one.step(u), two.step(u), alone.step(u[1:2])
        for field in ("observations", "final_observations", "rewards", "terminated", "truncated", "clearances"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
            np.testing.assert_array_equal(getattr(a, field)[1:2], getattr(c, field))
    assert one.core.episodes() == two.core.episodes() and one.core.episodes()[0][1] >= 2


def test_the_vector_env_steps_arrays_and_resets_in_the_same_step():
    env = ShoalVectorEnv(with_environment("paper", max_steps=3), 4, threads=2)
    obs, _ = env.reset(seed=10)
    assert obs.shape == (4, 10, env.worlds.observation_size) and env.action_space.shape == (4, 10, 2)
    for k in range(3):
        obs, rewards, terminated, truncated, infos = env.step(np.zeros((4, 10, 2)))
        assert rewards.shape == (4,) and infos["agent_rewards"].shape == (4, 10)
        np.testing.assert_allclose(rewards, infos["agent_rewards"].sum(axis=1))
    assert truncated.all() and infos["_final_obs"].all()
    assert not np.array_equal(infos["final_obs"], obs)
    again, _ = env.reset(seed=10)
    np.testing.assert_array_equal(again, obs)  # the same starts: seed 10 + b, no jitter in paper


@pytest.mark.parametrize(("table", "key"), [
    ({"obstacle_range": -1.0}, "environment.obstacle_range"),
    ({"max_acceleration": 0.0}, "environment.max_acceleration"),
    ({"reward": {"effort": -1.0}}, "environment.reward.effort"),
    ({"clearance_margin": 0.0}, "environment.clearance_margin"),
    ({"neighbours": -1}, "environment.neighbours"),
    ({"speed": 1.0}, "environment.speed"),
])
def test_bad_environment_tables_are_refused_naming_the_key(table, key):
    with pytest.raises(ScenarioError) as e:
        with_environment("paper", **table)
    assert e.value.key == key


def test_bad_actions_are_refused():
    worlds = Worlds("paper", 2, threads=1)
    with pytest.raises(ValueError, match="actions"):
        worlds.core.step(np.zeros((2, 10, 3)))
    u = np.zeros((2, 10, 2))
    u[1, 3, 0] = np.nan
    with pytest.raises(ValueError, match=r"actions\[1\]"):
        worlds.step(u)


def test_render_draws_the_episode_with_the_existing_figures():
    env = ShoalParallelEnv("paper", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(20):
        env.step({a: np.array([1.0, 1.0]) for a in env.agents})
    image = env.render()
    assert image.ndim == 3 and image.shape[2] == 3 and image.dtype == np.uint8
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 10  # tracks, obstacles, axes: not a blank canvas
    plain = ShoalParallelEnv("paper")
    plain.reset(seed=0)
    assert plain.render() is None


def test_the_training_example_learns_on_a_tiny_budget(tmp_path):
    done = subprocess.run([sys.executable, str(ROOT / "examples" / "train_random_search.py"), "--iterations", "2",
                           "--directions", "2", "--episodes", "1", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"wrote {tmp_path / 'learning-curve.png'}" in done.stdout
    assert (tmp_path / "learning-curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    policy = np.load(tmp_path / "policy.npz")
    assert policy["weights"].shape == (2, Worlds("paper").observation_size)
    assert np.isfinite(policy["curve"]).all() and len(policy["curve"]) == 2
    assert np.abs(policy["weights"]).sum() > 0  # it moved


@pytest.mark.parametrize("shared", [False, True])
def test_the_ppo_examples_train_on_a_tiny_budget(tmp_path, shared):
    """PPO from Stable-Baselines3, centralised on the SB3 vector environment, and parameter-shared through
    SuperSuit's vector recipe (which copies the PettingZoo environment by pickling it)."""
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("supersuit")
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    done = subprocess.run([sys.executable, str(ROOT / "examples" / "train_ppo.py"), "--timesteps", "1000", "--worlds", "1",
                           "--starts", "2", "--out", str(tmp_path), *(["--shared"] if shared else [])],
                          capture_output=True, text=True, timeout=600, env={**os.environ, "TMPDIR": str(scratch)})
    assert done.returncode == 0, done.stderr
    # Torch makes its compile cache's folder on import; nothing else may be left behind.
    left = [entry.name for entry in scratch.iterdir() if not entry.name.startswith("torchinductor_")]
    assert not left, f"training left {left} in the temporary directory"
    name = "ppo-shared" if shared else "ppo"
    assert f"wrote {tmp_path / f'{name}-learning-curve.png'}" in done.stdout and "trained:" in done.stdout
    assert (tmp_path / f"{name}-learning-curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from stable_baselines3 import PPO

    model = PPO.load(tmp_path / f"{name}.zip")
    n, o = 10, Worlds("paper").observation_size
    assert model.observation_space.shape == ((o,) if shared else (n * o,))
    assert model.action_space.shape == ((2,) if shared else (n * 2,))


def test_with_a_safety_filter_the_policy_is_shielded():
    """A policy that drives two AUVs (5 m/s, 4 m/s² vehicles) straight at an obstacle collides; with
    [safety.filter] in the scenario the same actions go through the filter, and neither comes closer than
    the scenario requires in 60 s of pushing."""
    outcomes = {}
    for shielded in (False, True):
        data = shoal.Scenario.load("paper").to_dict()
        data["agents"] = {"positions": [[10.0, 10.0], [10.0, 30.0]]}
        for key in ("agents.grid", "agents.velocities"):  # a provenance names a key the scenario has
            data["provenance"].pop(key)
        data["vehicle"] = {"type": "double_integrator", "v_max": 5.0, "a_max": 4.0}
        if shielded:
            data["safety"] = {"filter": {}}
        data["environment"] = {"max_steps": 3000}
        scenario = shoal.Scenario.from_dict(data)
        worlds = Worlds(scenario, 1, threads=1)
        closest = np.inf
        for _ in range(3000):
            toward = np.asarray(scenario.obstacles[0].centre) - worlds.positions()[0]
            step = worlds.step((4.0 * toward / np.linalg.norm(toward, axis=1, keepdims=True))[None])
            closest = min(closest, step.clearances.min())
            if step.done[0]:
                break
        outcomes[shielded] = (step, closest, scenario.world()["safety"]["clearance"])
    step, closest, required = outcomes[False]
    assert step.terminated[0] and step.collisions[0].any() and closest < required
    step, closest, required = outcomes[True]
    assert step.truncated[0] and not step.terminated[0] and not step.collisions.any()
    assert closest >= required
