# MAGAC hyperparameters, keyed by env id (sb3-magac train --algo magac --env <id>).
#
# n_timesteps counts SB3 timesteps = agent-steps: env steps x learning agents. The paper's budget,
# 5000 episodes of 25 steps, is 125k env steps: 375k agent-steps on cover-3, 1.25M on cover-10.
# Keys are MAGAC's constructor arguments plus n_timesteps, n_envs, policy, env_kwargs; policy_kwargs
# are GraphPolicy's. Read with yaml.safe_load; an unknown key is an error.
# Each entry says how it was obtained.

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
  learning_starts: 1000
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128], n_graph_layers: 3}

# tuned: sb3-magac tune --algo magac --env cover-3 --n-trials 12 -n 45000 --n-evaluations 4
#   --eval-episodes 50 --sampler tpe --pruner median --seed 0 (12 trials: 5 complete, 7 pruned; best
#   trial 3: -109.83 on its last 50-episode evaluation), i.e. tuned at 15k env steps (600 episodes).
# Checked at that budget (sb3-magac train -n 45000, seeds 0 and 1, 200 evaluation episodes each;
#   docs/results.md): this entry -119.94 / -113.64 (mean -116.79), the paper's Table 1 settings
#   (the default entry) -123.55 / -143.79 (mean -133.67). n_timesteps stays the paper's budget.
# Then global_reward changed from the tuning's "team" to "reward" (team + the agent's collisions, which
#   the score counts): at 25k env steps, seed 0, 1000 evaluation episodes (sb3-magac train --algo magac
#   --env cover-3 -n 75000 --final-episodes 1000 -params global_reward:...): "team" -116.48, "reward"
#   -107.69; with "reward": gamma 0.95 -108.56, gamma 0.99 -118.15, n_envs 1 -108.89, hidden 128 -106.28
#   (twice the time). docs/results.md, issue 5.
# Then the networks (session 4, same budget and protocol, seed 0; MAAC's seed 0 there: -96.36): the actor
#   on its own encoder (encoder_mode separate) -105.95, the actor loss training the encoder -109.59; the
#   global critic attending over the others' [s_j, a_j] (critic_aggregation attention) -106.08, with a
#   separate actor encoder -100.25 (detach_others: true -100.69), + hidden 128 -97.45, + 2 critic graph
#   layers -94.85 (this entry; 2-3x the update time of the mean critic), gamma 0.95 instead -101.64,
#   the paper's Table 1 rates and batch instead -101.99. The paper's mean aggregation is the default
#   entry's and the other env ids'.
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

# SAC's settings and critic, and no graph: the paper's Table 1 rates (lr 1e-3, batch 128, gamma 0.99,
#   tau 0.005, alpha 0.02), global_reward reward, K=0 with the actor on its own encoder, critics that read
#   the raw observations (critic_encoder false, since session 21: each critic's first layer sees [o_i,
#   a_i], as SAC's does) and no graph (critic_graph_layers 0), two hidden layers, PyTorch's default init;
#   with fixed-size observations (each agent sees its 2 nearest agents and 3 nearest landmarks: 18
#   numbers instead of 60) since session 19. 1000 episodes (sb3-magac train --algo magac --env cover-10
#   -n 250000 --final-episodes 1000; docs/results.md, sessions 19-21): this entry -691.08 +- 68.34
#   (seeds 0-2, 600-770 s a run); session 20's (the critics on an observation encoder that the action
#   does not enter, one hidden layer after it) -740.15 +- 36.16, paired +18.6 to +96.9 per seed;
#   session 19's (cover-3's tuned settings with the mean global critic) -765.69 +- 62.14 (about 2200 s);
#   with the full observations -941.42 +- 24.51. Neither the global critic's graph nor the actor's helped
#   here (probes G0, S2, K1; with this entry's critics, the graph over [o_j, a_j]: -769.56, seed 0). SAC
#   is ahead in the mean (zoo/sac.yml: -661.70 +- 34.31; 29.4 ahead, p = 0.20).
# Since session 24 batch 256 joint samples (2560 agent rows; 128 before): -666.90, -684.84, -661.48 =
#   -671.07 +- 30.37 (seeds 0-2, the command above + -params batch_size:256, 745-878 s a run), +20.0 on the
#   entry before (p = 0.34; +34, +28, -1.5 per seed), 9.4 behind SAC (p = 0.43). A joint sample holds all
#   10 agents of one time step, so 128 of them are 128 time steps where SAC's 1280 rows are 1280; SAC does
#   not gain from a larger batch (2560 rows: -661.45, seed 0). batch 512: -647.54, -684.72, -670.96 =
#   -667.74 +- 46.70 (seeds 0-2, sessions 24-25, 1068-1352 s a run): the same as 256 (p = 0.81), slower;
#   gradient_steps 2 -663.72 (seed 0, 1138 s);
#   gamma 0.9 alone -771.96, cover-3's settings with this critic -685.31 (seed 0 each).
# At the paper's budget (sb3-magac benchmark --algos magac sac --envs cover-10 --seeds 0 1 2 --budget paper,
#   session 26): -547.73, -539.09, -513.95 = -533.59 +- 43.59 (2933-3246 s a run); SAC -594.75 +- 142.06
#   (-550.53, -574.40, -659.32): 61.2 ahead in the mean (p = 0.20), inside SAC's CI. With seeds 3 and 4
#   (--seeds 0 1 2 3 4, session 27: -629.69, -519.36): -549.96 +- 57.94 vs SAC -580.65 +- 58.19, 30.7 ahead
#   (p = 0.33), a tie.
# Since session 36 each agent also learns 3 times its difference reward (D_i = the team reward less the
#   team reward recomputed without it: its own share of the coverage): env_kwargs reward score+individual,
#   difference_reward 3. 1000 episodes (the command above + -params "env_kwargs:{reward: score+individual,
#   difference_reward: 3, num_agent_neighbors: 2, num_landmark_neighbors: 3}"): -501.56, -513.65, -506.76 =
#   -507.32 +- 15.07 (seeds 0-2, 1219-1274 s a run), +163.8 on the entry before (p < 0.001; every seed
#   +155 or more), past its 5000-episode score; SAC given the same (zoo/sac.yml) -525.80 +- 37.56, 18.5
#   behind (p = 0.16). The difference reward alone (reward individual, difference_reward 10) diverges:
#   -1910.54 (seed 0). docs/results.md, session 36. Seeds 3 and 4 (session 37, this entry as it stands):
#   -494.53, -515.92, so -506.48 +- 10.89 over seeds 0-4 (1118-1274 s a run); SAC -523.73 +- 17.38 (5 seeds),
#   17.25 behind (p = 0.054): larger than MAGAC's CI, 0.13 short of SAC's. Seeds 5 and 6 (session 38):
#   -500.29, -492.73, so -503.63 +- 8.26 over seeds 0-6; SAC -520.67 +- 12.61 (7 seeds), 17.04 behind
#   (p = 0.019): larger than both CIs.
#   At the paper's budget (benchmark --algos magac sac --envs cover-10 --seeds 0 1 2 --budget paper -f
#   docs/benchmark/c10-paper-dr, session 40): -505.66, -503.70 = -504.68 +- 12.44 (seeds 0, 1; 3102-3241 s a
#   run), no better than at 1000 episodes; SAC -505.78 +- 11.90 (3 seeds), +1.10 (p = 0.74): a tie. Seed 2
#   (session 41): -494.53, so -501.30 +- 14.76 (3 seeds); SAC -507.78 +- 8.89 (4), +6.48 (p = 0.21): a tie.
#   Seeds 3 and 4 (session 42): -503.58, -504.11, so -502.32 +- 5.50 (5 seeds); SAC -506.68 +- 6.75 (5),
#   +4.36 (p = 0.20): a tie over 5 seeds each. With -params learning_rate:lin_0.001 for both (session 43,
#   docs/benchmark/c10-lin): -494.74 +- 19.06 vs SAC -502.27 +- 7.52 (4 seeds each), +7.53 (p = 0.31): a tie;
#   the schedule lifts both alike, so the entry keeps its constant rate. With seed 4 of both (session 71):
#   -494.84 +- 12.88 vs SAC -498.43 +- 11.81 (5 seeds each), +3.59 (p = 0.59). Seed 5 (session 47): -493.83, so
#   -500.90 +- 5.53 over 6 seeds; SAC -503.85 +- 8.87 (6), a tie.
# One per-pair graph layer in the actor (session 48, -params 'policy_kwargs:{..., n_graph_layers: 1,
#   aggregation: edge | attention}', 1000 episodes): edge -488.34 / -529.52 (seeds 0, 1; this entry -501.56 /
#   -513.65), attention -520.45 (seed 0): no gain, at 1.3-1.8x the time; the entry keeps no graph here.
# The collisions counted once in the learned reward, as the score counts them (session 71, -params
#   'env_kwargs:{..., collision_weight: 0}', 1000 episodes): -490.09 / -521.38 (seeds 0, 1; this entry -501.56 /
#   -513.65), SAC with it -551.52 / -521.42 (its entry -542.89 / -514.18): not adopted (docs/results.md).
cover-10:
  <<: *table1
  n_timesteps: 1250000
  batch_size: 256
  global_reward: reward
  env_kwargs: {reward: score+individual, difference_reward: 3, num_agent_neighbors: 2, num_landmark_neighbors: 3}
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128], n_graph_layers: 0, encoder_mode: separate,
                  critic_graph_layers: 0, encoder_init: default, critic_encoder: false}

# the paper's Table 1 (K=3: formation's observations do not show the other agents, so the actor needs
#   the graph) with gamma 0.95. Probes at 25k env steps, seed 0, 1000 evaluation episodes (session 8,
#   sb3-magac train --algo magac --env formation-3 -n 75000 --eval-freq 0 --final-episodes 1000
#   -params ...; docs/results.md): Table 1 -12.77, gamma 0.95 -11.73 (this entry), gamma 0.9 -11.71,
#   gamma 0.95 + attention aggregation -12.17 (twice the time), gamma 0.95 + ent_coef 0.01 -13.16,
#   tag-3v1's entry (K=0) -31.24, cover-3's entry (K=0, attention critic) -29.56. Then 5 seeds, MASAC also
#   at gamma 0.95 (sb3-magac benchmark --budget 1000): MAGAC -12.38 +- 0.72, MASAC -12.30 +- 0.81, a tie.
# Since session 21 the critics read the raw observations (critic_encoder false; the actor keeps the K=3
#   encoder, encoder_mode separate): 5 seeds at that budget (sb3-magac train --algo magac --env
#   formation-3 -n 75000 --final-episodes 1000 --seed 0..4; docs/results.md) -11.03 +- 0.43 (+1.35 on the
#   entry before, p = 0.004); MASAC given the same change -11.09 +- 0.44 (zoo/masac.yml): still a tie.
# At the paper's budget (sb3-magac benchmark --algos magac masac --envs formation-3 --seeds 0 1 2 3 4
#   --budget paper, session 29): -9.59 +- 0.15; MASAC -9.85 +- 0.41 (+0.26, p = 0.15: a tie by the CI rule).
#   Seeds 5-7 (session 41, benchmark ... --seeds 0 1 2 3 4 5 6 7 --budget paper --checkpoints 10 -f
#   docs/benchmark/f3-paper): -9.57, -9.44, -9.55, so -9.57 +- 0.09 over 8 seeds; MASAC -9.92 +- 0.23
#   (+0.36, p = 0.007): first by more than both CIs.
# Session 49: the three actor graph layers with per-pair messages (policy_kwargs aggregation: edge) at 1000
#   episodes (the command above, seeds 0, 1): -11.08, -11.18 against this entry's -10.95, -11.52: ahead early,
#   level at the end (docs/results.md); not adopted.
# Session 57, at 1000 episodes: twice the width (policy_kwargs hidden_dim 256, net_arch [256, 256]) -10.74, -10.77
#   (seeds 0-1, fixed in advance; 0.02 short of the rule's -10.74 mean), seed 2 -10.88 after it (MASAC at that width
#   -11.25, -11.29): a lead to test on fresh seeds, at 2.4x the time; not adopted (docs/results.md).
# Session 58, the test fixed in advance (seeds 5-11, the command above with -params 'policy_kwargs:{hidden_dim:
#   256, net_arch: [256, 256], ...}'): -10.81 +- 0.23 (7 seeds), above MASAC at width 256 (-10.95 +- 0.09) and at
#   128 (-11.13 +- 0.18) on the same seeds, so by its rule runs of at most 75000 agent-steps (1000 episodes) take
#   width 256 (budgets below; MASAC too, its best width). +0.14 on MASAC at 256 (p = 0.19): still a tie.
# Session 59, seeds 12-16 added as one last look fixed in advance: -10.67 +- 0.21 against MASAC at 256 -10.98 +-
#   0.10 over seeds 5-16 (12 each), +0.31, p = 0.009: MAGAC first at 1000 episodes (docs/results.md).
# Issue 3 (H=64, gamma 0.95, K=3): -9.59 +- 4.33 after 125k env steps, seed 0 (the paper's MAGAC: -18.18).
formation-3:
  <<: *table1
  gamma: 0.95
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128], n_graph_layers: 3, encoder_mode: separate,
                  critic_encoder: false}
  budgets:
    75000: {policy_kwargs: {hidden_dim: 256, net_arch: [256, 256]}}

# the paper's Table 1 at the paper's budget (not tuned here). At that budget (sb3-magac benchmark --algos magac
#   masac --envs formation-10 --budget paper --checkpoints 25; docs/results.md, sessions 9-11 and 60-62):
#   seeds 0-5 -36.18, -36.61, -51.98, -35.43, -40.18, -35.47 = -39.31 +- 6.77; MASAC's entry -56.60 +- 5.88
#   (5 seeds): +17.29, p = 0.001.
formation-10:
  <<: *table1
  n_timesteps: 1250000

# tuned: sb3-magac tune --algo magac --env tag-3v1 --n-trials 12 -n 45000 --n-evaluations 4
#   --eval-episodes 50 --sampler tpe --pruner median --seed 0 (12 trials: 9 complete, 3 pruned; best
#   trial 8: 34.80 on its last 50-episode evaluation), i.e. tuned at 15k env steps (600 episodes).
# Checked at that budget (sb3-magac train -n 45000, seeds 0 and 1, 200 evaluation episodes each;
#   docs/results.md): this entry 31.35 / 27.15 (mean 29.25), the paper's Table 1 settings (the
#   default entry) 8.40 / 5.85 (mean 7.12). n_timesteps stays the paper's budget.
tag-3v1: &tag3v1
  <<: *table1
  learning_rate: 0.00061
  batch_size: 128
  gamma: 0.95
  tau: 0.02
  ent_coef: 0.02
  global_reward: team
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128], n_graph_layers: 0}

# the tag-3v1 entry above (tuned at N=3) at 6 learning predators, chosen before any run at N=6 with it
#   beyond 200 episodes: at N=3 the paper's Table 1 (K=3) did not learn tag at either budget, the tuned
#   entry did; at 200 episodes on tag-6v2 (seed 0, docs/results.md, session 5) Table 1 107.52, this
#   entry 111.36 (random 80.4). Table 1 was this id's entry until session 10.
# At 1000 episodes, 3 seeds (sb3-magac benchmark --budget 1000, session 10; docs/results.md): MAGAC 163.76 +- 46.34,
#   MAAC 183.12 +- 71.65 (first), SAC 154.76.
tag-6v2:
  <<: *tag3v1
  n_timesteps: 750000
