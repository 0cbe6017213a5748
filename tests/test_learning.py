"""A short MAGAC run on cover-3 must beat a random policy by a margin a broken update cannot reach."""

from __future__ import annotations

import numpy as np
import torch as th

from sb3_magac import MAGAC
from sb3_magac.experiment import RandomAgent, score
from sb3_magac.wrappers import make_vec_env

# The fastest-learning setting measured on cover-3 (docs/results.md, "short budget"): no graph layers in
# the state encoder (the global critic still sees the other agents' actions through its graph), the VecEnv
# reward for the global critic, gamma 0.95. Measured: -107.9 after 25k env steps vs random -150.2 on the
# same evaluation episodes (about 4 minutes on this 2-core machine).
FAST = {"gamma": 0.95, "global_reward": "reward", "policy_kwargs": {"hidden_dim": 64, "net_arch": [64, 64],
                                                                    "n_graph_layers": 0}}
ENV_STEPS = 25_000


def test_magac_learns_cover3() -> None:
    th.set_num_threads(1)
    env = make_vec_env("cover-3", n_envs=1, seed=0)
    model = MAGAC("GraphPolicy", env, seed=0, **FAST)
    model.learn(ENV_STEPS * env.num_agents)
    learned = score(model, "cover-3", 200)
    random = score(RandomAgent(env.action_space, seed=0), "cover-3", 200, deterministic=False)
    print(f"cover-3 after {ENV_STEPS} env steps: {learned.mean():.1f} (random {random.mean():.1f})")
    assert np.mean(learned) >= np.mean(random) + 40, (learned.mean(), random.mean())
