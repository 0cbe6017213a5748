# MAGAC-DD (MAGAC with the dual critic, eqs. 12-14) hyperparameters, keyed by env id
# (sb3-magac train --algo magac-dd --env <id>); loads as MAGAC.
#
# n_timesteps counts SB3 timesteps = agent-steps: env steps x learning agents. The paper's budget,
# 5000 episodes of 25 steps, is 125k env steps: 375k agent-steps on cover-3, 1.25M on cover-10.
# Keys are MAGAC's constructor arguments plus n_timesteps, n_envs, policy, env_kwargs. Read with
# yaml.safe_load; an unknown key is an error. Each entry says how it was obtained.

# the paper's Table 1 (lr 1e-3, batch 128, buffer 1e6, gamma 0.99, alpha 0.02, 128 units, decay 0.999)
default: &table1
  n_timesteps: 375000
  n_envs: 2
  learning_rate: 0.001
  buffer_size: 1000000
  batch_size: 128
  gamma: 0.99
  tau: 0.005
  ent_coef: 0.02
  dual_critic: true
  decay: 0.999
  learning_starts: 1000
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128], n_graph_layers: 3}

# MAGAC's tuned cover-3 entry (zoo/magac.yml, the attention critic) with the dual critic: the ablation
# is then the dual critic alone. The paper's Table 1 here (K=3, gamma 0.99; the previous entry) does not
# learn on this machine: fifth budget -110.59 (seed 0, docs/benchmark/magac-dd-cover-3_1.json), full
# budget stopped at 25k env steps at -116.8 (docs/results.md, session 5).
cover-3: &cover3
  <<: *table1
  learning_rate: 0.00097
  batch_size: 256
  gamma: 0.9
  tau: 0.01
  ent_coef: 0.01
  global_reward: reward
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128], n_graph_layers: 0, encoder_mode: separate,
                  critic_aggregation: attention, critic_graph_layers: 2}

# MAGAC's cover-10 entry (zoo/magac.yml: SAC's settings and critic, no graph, the fixed-size
#   observations; since session 21 critics on the raw observations) with the dual critic (session 11;
#   before: the paper's Table 1); batch 256 joint samples as MAGAC's since session 24, and MAGAC's
#   difference reward since session 36 (the global critic learns the score plus 3 times the agent's
#   difference reward, the local critic collisions + 3 times it). Not run on cover-10.
cover-10:
  <<: *table1
  n_timesteps: 1250000
  batch_size: 256
  global_reward: reward
  env_kwargs: {reward: score+individual, difference_reward: 3, num_agent_neighbors: 2, num_landmark_neighbors: 3}
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128], n_graph_layers: 0, encoder_mode: separate,
                  critic_graph_layers: 0, encoder_init: default, critic_encoder: false}

# MAGAC's formation-3 entry (zoo/magac.yml: Table 1 with gamma 0.95; since session 21 critics on the raw
#   observations; since session 58 width 256 for runs of up to 1000 episodes) with the dual critic (not run
#   here: the paper has no MAGAC-DD formation row)
formation-3:
  <<: *table1
  gamma: 0.95
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128], n_graph_layers: 3, encoder_mode: separate,
                  critic_encoder: false}
  budgets:
    75000: {policy_kwargs: {hidden_dim: 256, net_arch: [256, 256]}}

# the paper's Table 1 at the paper's budget (not tuned here)
formation-10:
  <<: *table1
  n_timesteps: 1250000

# MAGAC-DD on tag-3v1 since session 18: w2 held at 1 (decay 1.0, session 16), so the actor follows the
# local critic on each predator's own contacts (+10 each); the env reward is that individual reward
# (env_kwargs {reward: individual}, as SAC's and MAAC's entries since session 17) and the global critic
# learns it too (global_reward: reward), training the critics' shared encoder beside the twin local
# critics; the actor owns an encoder (encoder_mode: separate) and one hidden layer (net_arch [128]), so
# the actor and the local critic are SAC's size (two hidden layers of 128). gamma / lr / tau / alpha / batch:
# MAGAC's tuned tag-3v1 entry (zoo/magac.yml).
# At a fifth of the budget (sb3-magac train --algo magac-dd --env tag-3v1 -n 75000 --seed s
# --final-episodes 1000, seeds 0-2; docs/results.md, session 18): 241.35, 237.81, 244.29 = 241.15 +- 8.06;
# SAC's entry 219.56 +- 4.14, the entry before (session 16: net_arch [128, 128], the actor on the critics'
# encoder, global critic on the team reward) 171.71 +- 26.71. The same with critic_graph_layers 0 (the
# global critic blind to the other agents): 242.34 (seed 0): the lead over SAC is not the graph's.
# Session 17's probes from the entry before: docs/results.md. The paper's Table 1 here (the entry before
# session 5) did not learn: fifth budget 9.87 (seed 0), full budget 16.5 at 87.5k env steps (random 13.5).
# At the paper's budget (sb3-magac benchmark --algos magac-dd sac --envs tag-3v1 --seeds 0 1 2 --budget
#   paper, session 28): 259.74, 261.93, 252.09 = 257.92 +- 12.83; SAC 252.50 +- 6.23 (p = 0.20: a tie, so the
#   lead of the fifth budget is not kept; both level off from about 1500 episodes). Seeds 3-4 (session 30):
#   261.60, 253.02; 5 seeds 257.68 +- 5.91 vs SAC 257.04 +- 9.03 (+0.64, p = 0.88: a tie).
# Session 34: env_kwargs {reward: individual, overlap_penalty: 2} at 2000 episodes (seeds 0-2): 245.28,
#   252.00, 246.09 = 247.79 +- 9.11 vs this entry 238.11, 238.08, 254.28 = 243.49 +- 23.21 (p = 0.52); overlap
#   down from 3.54 to 2.95 steps, contacts unchanged: not adopted (docs/results.md, session 34).
# Session 35: env_kwargs {reward: individual, pincer_bonus: 5} at 2000 episodes (seeds 0-2): 256.11, 251.10,
#   251.04 = 252.75 +- 7.23 vs this entry's 243.49 +- 23.21 (p = 0.22); pincer_bonus 20: 254.97, 249.42 (seeds
#   0-1); pincer steps 0.37 either way (the entry 0.33, surround 1.03): not adopted (docs/results.md, session 35).
# Session 53: env_kwargs {reward: individual, agent_id: true} (each predator's one-hot index) at the paper's
#   budget: 249.21, 249.66 (seeds 0-1; the entry's seeds 5-9 on the same box 254.19 +- 6.60), pincer steps
#   0.37, 0.34: not adopted. The entry's seeds 5-9 at the paper's budget: 256.83, 254.76, 252.60, 260.52,
#   246.24; 10 seeds 255.93 +- 3.65 vs SAC 257.77 +- 5.02 (-1.83, p = 0.51: a tie; docs/results.md).
# Sessions 63-64, at a fifth of the budget (seeds 0-2; this entry on today's code 244.59 +- 13.54, SAC's
#   209.70 +- 27.66): env_kwargs + spread_shaping 20 / 50: 236.27 +- 15.20 / 214.38 +- 34.99, no more pincers;
#   + planar_actions true (the 2-D force as the action): 256.63 +- 4.97 (+12.04, inside this entry's CI), SAC
#   with it 244.08 +- 9.60 (+34.38): it lifts SAC more, so neither is adopted (docs/results.md, session 63).
# Sessions 65-66, at the paper's budget with planar_actions (seeds 0-7): 272.01 +- 6.86, +16.08 on this
#   entry's 10 seeds (larger than both CIs); SAC given it 267.88 +- 7.18 (+10.12 on its own entry): a tie
#   (+4.13, p = 0.34, final); not adopted before MAAC, MASAC and MADDPG are run with it (docs/results.md).
tag-3v1: &tag3v1
  <<: *table1
  learning_rate: 0.00061
  batch_size: 128
  gamma: 0.95
  tau: 0.02
  ent_coef: 0.02
  global_reward: reward
  decay: 1.0
  env_kwargs: {reward: individual}
  policy_kwargs: {hidden_dim: 128, net_arch: [128], n_graph_layers: 0, encoder_mode: separate}

# The tag-3v1 entry above at 6 learning predators (since session 18; before: MAGAC's tag-6v2 entry with
#   the dual critic, decay 1.0 since session 16, 0.999 before; Table 1 until session 10).
# At 3000 episodes (sb3-magac train --algo magac-dd --env tag-6v2 -n 450000 --final-episodes 1000,
#   seeds 0-2, session 18; docs/results.md): 911.88, 977.10, 833.34 = 907.44 +- 178.82; the entry before
#   768.58 +- 58.21 (3 seeds, session 16); SAC's entry 1157.76 +- 84.62 (2 seeds; p = 0.024), MAAC's
#   849.60 +- 153.24 (2 seeds): second, behind SAC.
# Before session 18, at 3000 episodes (sb3-magac benchmark --budget 3000, session 16): the entry of then
#   768.58 +- 58.21 (3 seeds); with decay 0.999 186.36 +- 9.85 (3 seeds, session 12), and no change of any
#   other setting in sessions 13-15 (fifteen entries) beat that by more than noise; MAAC 236.12 +- 21.63.
#   On session 15's entry M (+ detach_others, encoder_mode separate, net_arch [128]): decay 1.0 836.88,
#   decay 0.9999 (w2 about 0.02 at the end) 216.06, decay 0.999 212.64 (seed 0): following the global
#   critic (the team reward) is what held the predators back here.
# Since session 22 the critics read the raw observations (critic_encoder: false, net_arch [128, 128]: the
#   action enters each critic's first layer, SAC's critic; the actor keeps its encoder + one layer), which
#   on tag-3v1 costs the lead (session 21's T: 218.67, 212.76 on seeds 0-1) but at 6 predators lifts the
#   entry to SAC's level: at 3000 episodes (the command above + -params 'policy_kwargs:{net_arch: [128, 128],
#   critic_encoder: false}') 1115.88, 1160.88, 1153.68 (seeds 0-2: 1143.48 +- 60.05; seed 2 in session 23) against P2's (the entry
#   before) 911.88, 977.10 on seeds 0, 1; SAC 1164.42, 1151.10, 1178.04 (1164.52 +- 33.46, p = 0.28: a tie). Session 23: the
#   global and local critics sharing their first layer (policy_kwargs share_critic_layer: true) score the same, 1132.66 +- 89.26. Per-agent local batches (local_batch: per_agent) add nothing here (1117.32 on seed
#   0 with these critics; 828.12, 828.42 with the entry before's): docs/results.md, session 22.
# Session 24: the actor moving over to the global critic (decay 0.9999, detach_others true; the global
#   critic learns the individual reward, global_reward reward) 1189.44, 1178.04, 981.66 = 1116.38 +- 290.17
#   (seeds 0-2), no better; without detach_others it collapses (tag-3v1 decay 0.9997, seeds 0-2: 60.94 +- 53.96
#   against 208.03 +- 11.55 with it, session 25). Session 25: a slower schedule (decay 0.99995, w2 about 0.15
#   at the end, detach_others) 1179.96, 1039.02, 1120.08 = 1113.02 +- 175.71 (seeds 0-2), no better either.
# At the paper's budget (sb3-magac benchmark --algos magac-dd sac --envs tag-6v2 --seeds 0 1 2 --budget
#   paper, session 28): 1184.16, 1176.24, 1173.66 = 1178.02 +- 13.59; SAC 1169.84 +- 3.98 (p = 0.11: MAGAC-DD
#   first in the mean, inside its own CI, a tie by the benchmark's rule); both level off from 2500 episodes.
#   Seeds 3-4 (session 30): 1213.98, 1173.60; 5 seeds 1184.33 +- 21.26 vs SAC 1177.01 +- 16.52 (+7.32,
#   p = 0.47: a tie, inside both CIs).
# Session 32: one graph layer in the actor (n_graph_layers 1, aggregation mean or attention; the critics
#   as here) at 3000 episodes: mean 1142.82 (seed 0), attention 1171.32 (seed 0; seed 1 stopped at 360k), the entry
#   1115.88, 1160.88, 1153.68; their predators play as this entry's do (the contact statistics of predators that
#   each chase alone, benchmarks/tag_contacts.py): not adopted (docs/results.md, session 32).
# Session 34: env_kwargs {reward: individual, overlap_penalty: 2} at 2000 episodes, seed 0: 264.36 vs this
#   entry's 811.56 at the same budget (73% of the predators never touch the prey): not adopted.
# Session 49, at 1000 episodes (the benchmark's settings, -n 150000 -params buffer_size:150000 ..., seeds 0, 1;
#   this entry 271.08, 375.54, MAAC 357.54, 341.28): decay 0.9997 + detach_others 322.62, 336.36 (seeds 2-4: 262.38, 283.56,
#   331.20; 307.22 +- 40.39 over 5, this entry 296.93 +- 64.87); the same with
#   critic_aggregation attention 288.30; decay 0.999 + detach_others 241.74; learning_rate 0.001 308.04 (seed 0
#   each); net_arch [128] (MAAC's actor depth) 322.01 +- 66.97 (5 seeds): none closes MAAC's lead at that budget (docs/results.md); not adopted.
#   Session 50: MAAC's leaky ReLU + PyTorch's default init (activation_fn leaky_relu, encoder_init default)
#   302.34 +- 56.23 (5 seeds); gradient_steps 2 306.42, 265.50 (seeds 0, 1): not adopted either.
# Since session 50 the global critic is not trained (train_global_critic: false): with decay 1.0 (w1 = 0)
#   and critic_encoder false nothing reads it, and the actor and local critic train bit for bit as before
#   (every figure above stands): a 12000-step run (sb3-magac train --algo magac-dd --env tag-6v2 -n 12000
#   --seed 3 --final-episodes 20 --eval-freq 6000 --eval-episodes 5) gives the same evaluations and 162.00 +-
#   74.27 either way, training 47 s -> 28 s; an update 41.95 -> 19.75 ms (benchmarks/update_speed.py --env
#   tag-6v2 --only "zoo tag", beside two runs; SAC's 9.23 in the same run; idle: 28.47 -> 13.78 ms). Session
#   48's seed 3 at 1000 episodes reruns bit for bit (277.14) in 262 s. The zip's global critic stays at its init.
# Session 51, for short budgets: -params n_steps:3 'policy_kwargs:{hidden_dim: 128, net_arch: [128],
#   n_graph_layers: 0, encoder_mode: separate, critic_encoder: false}' (n-step returns + one-layer heads) at
#   1000 episodes scores 397.81 +- 59.39 over 10 seeds (seeds 0-4 397.70, fresh seeds 5-9 397.92), ahead of
#   MAAC's entry over its 10 seeds (docs/results.md, session 51; n_steps 3 lowers MAAC, 280.44 over 3 seeds,
#   and SAC). Not the entry: at the paper's budget it ends lower (939.48 on seed 0 against this entry's
#   1184.33 +- 21.26; its curve falls behind from about 2500 episodes on).
# Session 52, seed 0 at the paper's budget: the one-layer heads alone 851.10, n_steps 3 alone 1154.58 (19 below
#   this entry's lowest seed: not above it): the heads cost the late score, and a wider one-layer setting
#   (n_steps 3, hidden_dim 256, net_arch [256]) fell behind too (900 at 87.5k env steps, this entry 1215). At
#   1000 episodes that wider setting scored 381.46 +- 70.18 over 10 seeds (fresh seeds 5-9: 325.80), not above
#   the setting above; the entry's depth made wide (net_arch [256, 256]) learns as slowly as this entry
#   (270.18, 371.10 on seeds 0-1). The setting above stays the short-budget one (docs/results.md, session 52).
# Since session 54 the zoo takes settings per budget (budgets: runs of at most 150000 agent-steps = 1000
#   episodes take session 51's ND, n_steps 3 + one-layer heads, for which the comment above gives the
#   figures); longer runs, the paper's budget included, take the entry as before. Through the benchmark
#   (sb3-magac benchmark --algos magac-dd maac --envs tag-6v2 --seeds 0..9 --budget 1000, session 54,
#   docs/benchmark/six1000-s54): 397.81 +- 59.38 vs MAAC 315.42 +- 56.44 (10 seeds each, p = 0.035); but SAC
#   given the same settings (zoo/sac.yml's budgets since session 54) scores 352.43 +- 55.87 (10 seeds): +45.38,
#   p = 0.22, a tie. Seeds 10-19 of both (session 55, fixed in advance; docs/benchmark/six1000-s55): 390.97 +-
#   61.53 vs SAC 361.15 +- 60.61; over 20 seeds 394.39 +- 39.24 vs 356.79 +- 37.85, +37.60, p = 0.15: still a tie.
#   Seeds 20-39 of both (session 56, fixed in advance; docs/benchmark/six1000-s56): 352.25 +- 20.72 vs SAC
#   389.48 +- 64.18; over 40 seeds 373.32 +- 22.09 vs 373.14 +- 35.64, +0.18, p = 0.99: a tie, level in the mean.
# Session 57, at 1000 episodes: the tag-3v1 entry's critics (one shared encoder, the global critic trained) with
#   per-agent local batches (-params train_global_critic:true local_batch:per_agent n_steps:1 'policy_kwargs:{...,
#   net_arch: [128], critic_encoder: true}') 392.85 +- 70.66 over seeds 0-9 against these settings' 397.81 +- 59.38
#   on the same seeds (p = 0.91); with n_steps 3 362.58, 483.66 (seeds 0-1): not adopted (docs/results.md).
tag-6v2:
  <<: *tag3v1
  n_timesteps: 750000
  train_global_critic: false
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128], n_graph_layers: 0, encoder_mode: separate,
                  critic_encoder: false}
  budgets:
    150000: {n_steps: 3, policy_kwargs: {net_arch: [128]}}
