"""A short MAGAC run on cover-3 must beat a random policy by a margin a broken update cannot reach."""

from __future__ import annotations

from helpers import assert_learns

from sb3_magac import MAGAC
from sb3_magac.wrappers import make_vec_env

# The fastest-learning setting measured on cover-3 (docs/results.md, "short budget"): no graph layers in
# the state encoder (the global critic still sees the other agents' actions through its graph), the VecEnv
# reward for the global critic, gamma 0.95. Measured on the same 200 evaluation episodes after 7.5k env
# steps (session 35, with tests/helpers.py's score): seeds 0 / 1 / 2 score -117.7 / -126.4 / -124.5
# against random -150.2 (margins 32.5 / 23.7 / 25.7); the untrained model (what lr 0 leaves) scores
# -149.3 / -148.2 / -150.0, a margin of about 1. The margin asked is 20. About 3.3 minutes on this 2-core
# machine with a second process beside it (15k env steps took twice that).
FAST = {"gamma": 0.95, "global_reward": "reward", "policy_kwargs": {"hidden_dim": 64, "net_arch": [64, 64],
                                                                    "n_graph_layers": 0}}
ENV_STEPS = 7_500


def test_magac_learns_cover3() -> None:
    model = MAGAC("GraphPolicy", make_vec_env("cover-3", n_envs=1, seed=0), seed=0, **FAST)
    assert_learns(model, ENV_STEPS, margin=20, episodes=200)
