# MASAC (MAGAC's update, no graph: MLPs on concatenated observations and actions) hyperparameters,
# keyed by env id (sb3-magac train --algo masac --env <id>).
#
# n_timesteps counts SB3 timesteps = agent-steps: env steps x learning agents. The paper's budget,
# 5000 episodes of 25 steps, is 125k env steps: 375k agent-steps on cover-3, 1.25M on cover-10.
# Keys are MASAC's (= MAGAC's) constructor arguments plus n_timesteps, n_envs, policy, env_kwargs.
# Read with yaml.safe_load; an unknown key is an error. Each entry says how it was obtained.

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
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128]}

# the paper's Table 1 at the paper's budget (not tuned here)
cover-3:
  <<: *table1

# the paper's Table 1 at the paper's budget (not tuned here), with fixed-size observations (2 nearest
#   agents, 3 nearest landmarks) since session 20, as every other algorithm's cover-10 entry: 1000
#   episodes (sb3-magac train --algo masac --env cover-10 -n 250000 --env-kwargs num_agent_neighbors:2
#   num_landmark_neighbors:3 --final-episodes 1000) -933.00 (seed 0) against -959.59 with the full
#   observations (docs/results.md).
cover-10:
  <<: *table1
  n_timesteps: 1250000
  env_kwargs: {num_agent_neighbors: 2, num_landmark_neighbors: 3}

# the paper's Table 1 with gamma 0.95, MAGAC's formation-3 change, so that the Table-2 comparison is not
#   one tuned entry against an untuned one: at 25k env steps, seed 0, 1000 evaluation episodes (session 8,
#   sb3-magac train --algo masac --env formation-3 -n 75000 --eval-freq 0 --final-episodes 1000
#   -params gamma:0.95) Table 1 -14.15, gamma 0.95 -12.66 (MAGAC: -12.77 -> -11.73). 5 seeds at that budget:
#   -12.30 +- 0.81 (MAGAC -12.38 +- 0.72; docs/results.md). Since session 21 MAGAC's change there too,
#   critics that read every agent's raw observation and action (critic_encoder false, the concatenation
#   encoder the actor's: encoder_mode separate): 5 seeds (sb3-magac train --algo masac --env formation-3
#   -n 75000 --final-episodes 1000 --seed 0..4) -11.09 +- 0.44 (+1.21 on the entry before, p = 0.010;
#   MAGAC with it -11.03 +- 0.43).
# At the paper's budget (sb3-magac benchmark --algos magac masac --envs formation-3 --seeds 0 1 2 3 4
#   --budget paper, session 29): -9.85 +- 0.41; MAGAC -9.59 +- 0.15 (p = 0.15). Seeds 5-7 (session 41,
#   -f docs/benchmark/f3-paper): -10.12, -10.09, -9.92, so -9.92 +- 0.23 over 8; MAGAC -9.57 +- 0.09 (p = 0.007).
# Session 58, at 1000 episodes (seeds 5-11, fixed in advance beside MAGAC at the same width; docs/results.md):
#   width 256 (policy_kwargs hidden_dim 256, net_arch [256, 256]) -10.95 +- 0.09 against this entry's -11.13 +-
#   0.18 on the same seeds (+0.18, p = 0.050), so runs of at most 75000 agent-steps take it (budgets below).
formation-3:
  <<: *table1
  gamma: 0.95
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128], encoder_mode: separate, critic_encoder: false}
  budgets:
    75000: {policy_kwargs: {hidden_dim: 256, net_arch: [256, 256]}}

# the paper's Table 1 at the paper's budget (not tuned here)
formation-10:
  <<: *table1
  n_timesteps: 1250000

# the paper's Table 1 at the paper's budget (not tuned here). Given the individual reward and MAGAC-DD's
#   tag settings, as SAC's / MAAC's / MADDPG's tag entries (-params global_reward:reward gamma:0.95
#   learning_rate:0.00061 tau:0.02 --env-kwargs reward:individual, seed 0, 1000 episodes, session 18):
#   19.83, against this entry's 17.66 +- 8.68 (3 seeds): not adopted.
tag-3v1:
  <<: *table1

# the paper's Table 1 at the paper's budget (not tuned here); 6 learning predators
tag-6v2:
  <<: *table1
  n_timesteps: 750000
