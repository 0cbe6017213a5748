"""Milliseconds per gradient update: MAGAC configurations against SB3's SAC, in the same process.

    python benchmarks/update_speed.py [--updates 200] [--threads 1] [--env cover-3] [--only "zoo tag"]

SB3 SAC (parameters shared across the agents, batch 128 agent-transitions, [128, 128]) is the baseline;
each MAGAC row gives its ms/update and the ratio to SAC measured in this run. MAGAC's batch is 128 joint
samples, i.e. 128 * N agent-transitions.
"""

from __future__ import annotations

import argparse

import torch as th
from stable_baselines3 import SAC
from timing import best_ms

from sb3_magac import MAAC, MAGAC
from sb3_magac.wrappers import make_vec_env

# zoo/magac-dd.yml's tag-6v2 entry: the actor follows the local critic alone (decay 1), no critic encoder
TAG_DD = {"dual_critic": True, "decay": 1.0, "policy_kwargs": {"hidden_dim": 128, "net_arch": [128, 128],
                                                               "n_graph_layers": 0, "encoder_mode": "separate",
                                                               "critic_encoder": False}}


def ms_per_update(model, updates: int) -> float:
    model.learn(2000)  # fill the buffer, build the logger
    model.train(gradient_steps=20, batch_size=model.batch_size)  # warm-up
    return best_ms(lambda: model.train(gradient_steps=updates, batch_size=model.batch_size), 1) / updates


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--updates", type=int, default=200)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--env", default="cover-3")
    ap.add_argument("--only", default="", help="run only the rows (after SAC) whose name contains this text")
    args = ap.parse_args()
    th.set_num_threads(args.threads)
    env = make_vec_env(args.env, n_envs=1, seed=0)
    sac = SAC("MlpPolicy", env, batch_size=128, learning_starts=500, policy_kwargs={"net_arch": [128, 128]}, seed=0)
    base = ms_per_update(sac, args.updates)
    print(f"{args.env}, {args.threads} thread(s), best of 3 x {args.updates} updates")
    print("| configuration | ms/update | x SAC |\n|---|---|---|")
    print(f"| SB3 SAC, batch 128, [128, 128] | {base:.2f} | 1.00 |")
    rows = {
        "MAGAC, paper sizes (H=128, K=3), batch 128 joint": {},
        "MAGAC-DD, paper sizes": {"dual_critic": True},
        "MAGAC-DD, H=64 (the measured runs)": {"dual_critic": True,
                                               "policy_kwargs": {"hidden_dim": 64, "net_arch": [64, 64]}},
        "MAGAC-DD, H=32": {"dual_critic": True, "policy_kwargs": {"hidden_dim": 32, "net_arch": [32, 32]}},
        "MAGAC, H=64, K=0 (the fast setting)": {"policy_kwargs": {"hidden_dim": 64, "net_arch": [64, 64],
                                                                  "n_graph_layers": 0}},
        "MAGAC, zoo cover-3 entry (H=128, attention critic x2, separate actor encoder), batch 256": {
            "batch_size": 256, "policy_kwargs": {"hidden_dim": 128, "net_arch": [128, 128], "n_graph_layers": 0,
                                                 "encoder_mode": "separate", "critic_aggregation": "attention",
                                                 "critic_graph_layers": 2}},
        "MAGAC-DD, zoo tag entry (critics on the raw observations, decay 1), batch 128": TAG_DD,
        "MAGAC-DD, zoo tag entry, train_global_critic=False (the unread global critic skipped)": {
            **TAG_DD, "train_global_critic": False},
    }
    models = {name: (MAGAC, "GraphPolicy", kwargs) for name, kwargs in rows.items()}
    # zoo/maac.yml's tag entries: the attention critic (4 heads, H=128), a [128] actor, batch 128 joint
    models["MAAC, zoo tag entry (attention critic, H=128, 4 heads), batch 128"] = (MAAC, "MAACPolicy", {})
    for name, (algo, policy, kwargs) in models.items():
        if args.only not in name:
            continue
        model = algo(policy, env, learning_starts=500, seed=0, **kwargs)
        ms = ms_per_update(model, args.updates)
        print(f"| {name} | {ms:.2f} | {ms / base:.2f} |", flush=True)


if __name__ == "__main__":
    main()
