"""A short MAGAC run on cover-3 must beat a random policy by a margin a broken update cannot reach."""

from __future__ import annotations

import numpy as np
import torch as th

from sb3_magac import MAGAC
from sb3_magac.experiment import RandomAgent, score
from sb3_magac.wrappers import make_vec_env

# the zoo's fast cover-3 setting (see zoo/magac.yml and docs/results.md for how it was chosen)
FAST = {"gamma": 0.95, "global_reward": "reward", "policy_kwargs": {"hidden_dim": 64, "net_arch": [64, 64],
                                                                    "n_graph_layers": 0}}
ENV_STEPS = 12_000


def test_magac_learns_cover3() -> None:
    th.set_num_threads(1)
    env = make_vec_env("cover-3", n_envs=1, seed=0)
    model = MAGAC("GraphPolicy", env, seed=0, **FAST)
    model.learn(ENV_STEPS * env.num_agents)
    learned = score(model, "cover-3", 200)
    random = score(RandomAgent(env.action_space, seed=0), "cover-3", 200, deterministic=False)
    print(f"cover-3 after {ENV_STEPS} env steps: {learned.mean():.1f} (random {random.mean():.1f})")
    assert np.mean(learned) >= np.mean(random) + 40, (learned.mean(), random.mean())
