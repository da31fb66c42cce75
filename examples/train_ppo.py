"""Train the swarm with PPO from Stable-Baselines3, centralised or with one policy shared by every AUV
through SuperSuit, and plot the learning curve. Needs the extra `train` (pip install "shoal[train]").

    python examples/train_ppo.py [--timesteps 400000] [--worlds 16] [--out runs/examples]
    python examples/train_ppo.py --shared [--timesteps 2000000] [--worlds 4]

The task is the random-search example's (examples/train_random_search.py): `paper` with its AUVs from
rest, each 1 m from its printed place at random, an action every 0.5 s, 120 s episodes.

- Centralised (default): one agent commands every AUV (observation N·O, action N·D, normalised to
  [−1, 1]), on Shoal's SB3 vector environment (`ShoalSB3VecEnv`: `--worlds` worlds stepped in one
  engine call), the reward the sum over the AUVs.
- `--shared`: the multi-agent recipe of PettingZoo and SuperSuit (parameter-shared PPO): the PettingZoo
  environment (`ShoalParallelEnv`) made a vector of its agents by `pettingzoo_env_to_vec_env_v1`,
  `--worlds` copies of it joined by `concat_vec_envs_v1` (which copies the environment by pickling it),
  so that one policy acts for every AUV on its own observation (O) and is trained on every AUV's reward.

Observations and rewards are normalised by SB3's VecNormalize. Prints how the trained policy does on new
starts (AUVs arrived, episodes that ended in a collision) beside the untrained one, writes
OUT/ppo[-shared]-learning-curve.png (the mean return of the episodes finished in each rollout, per AUV)
and OUT/ppo[-shared].zip (the policy), and says so. The tests run it on a tiny budget.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

sys.path.insert(0, str(Path(__file__).resolve().parent))
from train_random_search import scenario  # noqa: E402 - the same task

from shoal.files import atomic_path  # noqa: E402
from shoal.interfaces.pettingzoo_env import ShoalParallelEnv  # noqa: E402
from shoal.interfaces.sb3 import ShoalSB3VecEnv  # noqa: E402
from shoal.interfaces.worlds import Worlds  # noqa: E402
from shoal.seeing.style import PALETTE  # noqa: E402


def environment(shared: bool, worlds: int):
    """The SB3 vector environment to train on, and the AUVs each of its sub-environments stands for."""
    from stable_baselines3.common.vec_env import VecMonitor

    task = scenario()
    if shared:
        import supersuit as ss

        agents = ss.pettingzoo_env_to_vec_env_v1(ShoalParallelEnv(task, dtype="float32", normalised_actions=True))
        vec = ss.concat_vec_envs_v1(agents, worlds, num_cpus=0, base_class="stable_baselines3")
        return VecMonitor(vec), 1
    return VecMonitor(ShoalSB3VecEnv(task, worlds)), task.n_agents


class Curve:
    """An SB3 callback: the mean return of the episodes finished in each rollout, per AUV."""

    def __init__(self, per: int):
        from stable_baselines3.common.callbacks import BaseCallback

        curve = self

        class Callback(BaseCallback):
            def _on_step(self) -> bool:
                for info in self.locals["infos"]:
                    if "episode" in info:
                        curve.pending.append(info["episode"]["r"] / per)
                return True

            def _on_rollout_end(self) -> None:
                if curve.pending:
                    curve.points.append((self.num_timesteps, float(np.mean(curve.pending))))
                    curve.pending.clear()

        self.callback = Callback()
        self.pending: list[float] = []
        self.points: list[tuple[int, float]] = []


def evaluate(model, shared: bool, starts: int, seed: int) -> tuple[float, float]:
    """``starts`` episodes of the policy (deterministic) from new starts: the fraction of AUVs that arrived
    and of episodes that ended in a collision. Observations are normalised as in training."""
    worlds = Worlds(scenario(), starts)
    obs = worlds.reset(np.arange(seed, seed + starts))
    normalise = model.get_env().normalize_obs
    running = np.ones(starts, dtype=bool)
    arrived = np.zeros((starts, worlds.n_agents), dtype=bool)
    collided = np.zeros(starts, dtype=bool)
    while running.any():
        if shared:
            actions, _ = model.predict(normalise(obs.reshape(-1, obs.shape[-1]).astype(np.float32)), deterministic=True)
        else:
            actions, _ = model.predict(normalise(obs.reshape(starts, -1).astype(np.float32)), deterministic=True)
        step = worlds.step(np.clip(actions, -1, 1).reshape(starts, worlds.n_agents, -1) * worlds.max_acceleration)
        arrived[running] = step.arrivals[running]
        collided |= running & step.collisions.any(axis=1)
        running &= ~step.done
        obs = step.observations
    return float(arrived.mean()), float(collided.mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=None,
                        help="environment steps, SB3's count (of every AUV with --shared); default 400,000 or 2,000,000")
    parser.add_argument("--worlds", type=int, default=None, help="worlds stepped together (default 16; 4 with --shared)")
    parser.add_argument("--shared", action="store_true", help="one policy shared by every AUV, through SuperSuit")
    parser.add_argument("--starts", type=int, default=32, help="new starts the trained policy is evaluated on")
    parser.add_argument("--out", default=str(Path("runs") / "examples"))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)
    worlds = args.worlds or (4 if args.shared else 16)
    vec, per = environment(args.shared, worlds)
    env = VecNormalize(vec, norm_obs=True, norm_reward=True, gamma=0.99)
    # SuperSuit's vectors take no seed from SB3 (their ConcatVecEnv has no seed()): seed the learner alone.
    set_random_seed(args.seed)
    model = PPO("MlpPolicy", env, n_steps=240, batch_size=240 * env.num_envs // 4, n_epochs=10,
                learning_rate=3e-4, gamma=0.99, gae_lambda=0.95, seed=None if args.shared else args.seed, verbose=0)
    model.set_logger(Logger(folder=None, output_formats=[]))  # SB3's default logger leaves a folder in the temp dir
    curve = Curve(per)
    began = time.perf_counter()
    model.learn(total_timesteps=args.timesteps or (2_000_000 if args.shared else 400_000), callback=curve.callback)
    seconds = time.perf_counter() - began
    env.training = False
    before = evaluate(PPO("MlpPolicy", env), args.shared, args.starts, 10**6)
    after = evaluate(model, args.shared, args.starts, 10**6)
    name = "ppo-shared" if args.shared else "ppo"
    print(f"{name}: {model.num_timesteps:,} steps in {seconds:.0f} s; on {args.starts} new starts, untrained: "
          f"{before[0]:.0%} of the AUVs arrived, {before[1]:.0%} of the episodes collided; trained: "
          f"{after[0]:.0%} arrived, {after[1]:.0%} collided")

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(out / f"{name}.zip") as tmp, open(tmp, "wb") as f:
        model.save(f)
    figure = Figure(figsize=(6.4, 3.6), dpi=150)
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    if curve.points:
        steps, values = zip(*curve.points)
        ax.plot(steps, values, color=PALETTE[0], marker="o", markersize=2)
    what = "one policy for every AUV" if args.shared else "centralised"
    ax.set(xlabel="environment steps" + (" (of all AUVs)" if args.shared else ""), ylabel="episode return per AUV",
           title=f"PPO (SB3) on paper from rest, {what}")
    ax.grid(alpha=0.3)
    figure.tight_layout()
    path = out / f"{name}-learning-curve.png"
    with atomic_path(path) as tmp:
        figure.savefig(tmp, format="png")
    print(f"wrote {out / f'{name}.zip'}")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
