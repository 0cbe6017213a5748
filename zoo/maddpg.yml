# MADDPG (Lowe et al. 2017: deterministic actors, one centralized critic per agent on all observations
# and actions) hyperparameters, keyed by env id (sb3-magac train --algo maddpg --env <id>).
#
# n_timesteps counts SB3 timesteps = agent-steps: env steps x learning agents. The paper's budget,
# 5000 episodes of 25 steps, is 125k env steps: 375k agent-steps on cover-3, 1.25M on cover-10.
# Keys are MADDPG's constructor arguments plus n_timesteps, n_envs, policy, env_kwargs. Read with
# yaml.safe_load; an unknown key is an error. Each entry says how it was obtained.

# the paper's Table 1 for MADDPG (lr 1e-3, batch 128, buffer 1e6, gamma 0.99, no entropy term, 128 units);
# tau 0.01 and exploration noise 0.1 as in the MADDPG paper; separate networks per agent
default: &table1
  n_timesteps: 375000
  n_envs: 2
  learning_rate: 0.001
  buffer_size: 1000000
  batch_size: 128
  gamma: 0.99
  tau: 0.01
  action_noise_std: 0.1
  learning_starts: 1000
  policy_kwargs: {net_arch: [128, 128]}

# the paper's Table 1 at the paper's budget (not tuned here)
cover-3:
  <<: *table1

# the paper's Table 1 at the paper's budget (not tuned here), with fixed-size observations (2 nearest
#   agents, 3 nearest landmarks) since session 20, as every other algorithm's cover-10 entry: 1000
#   episodes (sb3-magac train --algo maddpg --env cover-10 -n 250000 --env-kwargs num_agent_neighbors:2
#   num_landmark_neighbors:3 --final-episodes 1000) -964.03 (seed 0) against -1038.47 with the full
#   observations (docs/results.md).
cover-10:
  <<: *table1
  n_timesteps: 1250000
  env_kwargs: {num_agent_neighbors: 2, num_landmark_neighbors: 3}

# the paper's Table 1 at the paper's budget (not tuned here)
formation-3:
  <<: *table1

# the paper's Table 1 at the paper's budget (not tuned here)
formation-10:
  <<: *table1
  n_timesteps: 1250000

# Each predator's critic learns its own reward (`reward: individual`: +10 per contact it makes, not the
#   team's sum) with MAGAC-DD's tag settings (gamma 0.95, lr 6.1e-4, tau 0.02), as SAC's and MAAC's tag
#   entries since session 17. At a fifth of the paper's budget (sb3-magac train --algo maddpg --env
#   tag-3v1 -n 75000 --seed s --final-episodes 1000, seeds 0-2, session 18; docs/results.md): 35.52,
#   36.18, 29.04 = 33.58 +- 9.80; the paper's Table 1 on the team score (the entry before) 10.78 +- 3.50.
tag-3v1:
  <<: *table1
  learning_rate: 0.00061
  gamma: 0.95
  tau: 0.02
  env_kwargs: {reward: individual}

# the paper's Table 1 at the paper's budget (not tuned here, and tag-3v1's session-18 entry not run at
#   N=6); 6 learning predators
tag-6v2:
  <<: *table1
  n_timesteps: 750000
