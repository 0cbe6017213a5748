"""A short MAGAC run on cover-3 must beat a random policy by a margin a broken update cannot reach."""

from __future__ import annotations

from helpers import assert_learns

from sb3_magac import MAGAC
from sb3_magac.wrappers import make_vec_env

# The fastest-learning setting measured on cover-3 (docs/results.md, "short budget"): no graph layers in
# the state encoder (the global critic still sees the other agents' actions through its graph), the VecEnv
# reward for the global critic, gamma 0.95. Measured on the same 200 evaluation episodes (docs/results.md):
# -111.4 after 15k env steps, -107.9 after 25k, vs random -150.2; the margin asked is 25 (an untrained
# deterministic policy scores about -290, a random one -150). About 2.5 minutes on this 2-core machine.
FAST = {"gamma": 0.95, "global_reward": "reward", "policy_kwargs": {"hidden_dim": 64, "net_arch": [64, 64],
                                                                    "n_graph_layers": 0}}
ENV_STEPS = 15_000


def test_magac_learns_cover3() -> None:
    model = MAGAC("GraphPolicy", make_vec_env("cover-3", n_envs=1, seed=0), seed=0, **FAST)
    assert_learns(model, ENV_STEPS, margin=25, episodes=200)
