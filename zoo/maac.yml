# MAAC (Iqbal & Sha 2019: SAC with the attention critic) hyperparameters, keyed by env id
# (sb3-magac train --algo maac --env <id>).
#
# n_timesteps counts SB3 timesteps = agent-steps: env steps x learning agents. The paper's budget,
# 5000 episodes of 25 steps, is 125k env steps: 375k agent-steps on cover-3, 1.25M on cover-10.
# Keys are MAAC's constructor arguments plus n_timesteps, n_envs, policy, env_kwargs; policy_kwargs
# are MAACPolicy's. Read with yaml.safe_load; an unknown key is an error. Each entry says how it was obtained.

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
  policy_kwargs: {hidden_dim: 128, n_heads: 4, net_arch: [128]}

# the paper's Table 1 at the paper's budget (not tuned here)
cover-3:
  <<: *table1

# the paper's Table 1 at the paper's budget (not tuned here), with fixed-size observations (2 nearest
#   agents, 3 nearest landmarks) since session 19, as MAGAC's and SAC's cover-10 entries: 1000 episodes
#   (sb3-magac train --algo maac --env cover-10 -n 250000 --env-kwargs num_agent_neighbors:2
#   num_landmark_neighbors:3 --final-episodes 1000) -700.38 (seed 0) against -909.72 with the full
#   observations (docs/results.md); seeds 1, 2 (session 27) -668.10, -706.57: -691.68 +- 51.31.
# Since session 37 MAGAC's and SAC's difference reward (zoo/magac.yml; env_kwargs reward score+individual,
#   difference_reward 3): 1000 episodes (the command above + -params "env_kwargs:{reward: score+individual,
#   difference_reward: 3, num_agent_neighbors: 2, num_landmark_neighbors: 3}") -592.34, -606.67, -624.70 =
#   -607.90 +- 40.28 (seeds 0-2, 1499-1644 s a run), +83.8 on the entry before (p = 0.006). MAGAC
#   -506.48 +- 10.89, SAC -523.73 +- 17.38 (5 seeds each). docs/results.md, session 37.
cover-10:
  <<: *table1
  n_timesteps: 1250000
  env_kwargs: {reward: score+individual, difference_reward: 3, num_agent_neighbors: 2, num_landmark_neighbors: 3}

# the paper's Table 1 at the paper's budget (not tuned here)
formation-3:
  <<: *table1

# the paper's Table 1 at the paper's budget (not tuned here)
formation-10:
  <<: *table1
  n_timesteps: 1250000

# Learns each predator's own reward (`reward: individual`, as MAAC's own paper has each agent learn its
#   own) with MAGAC-DD's tag settings (gamma 0.95, lr 6.1e-4, tau 0.02), session 17. At a fifth of the
#   paper's budget (sb3-magac train --algo maac --env tag-3v1 -n 75000 --seed s --final-episodes 1000,
#   seeds 0-2; docs/results.md): 162.81 +- 74.20 (144.60, 146.55, 197.28); the paper's Table 1 on the team
#   score (the entry before) 33.70 +- 14.19 (sb3-magac benchmark --budget 1000, 3 seeds).
tag-3v1: &tag3v1
  <<: *table1
  learning_rate: 0.00061
  gamma: 0.95
  tau: 0.02
  env_kwargs: {reward: individual}

# tag-3v1's entry at 6 learning predators (session 17). At 3000 episodes (sb3-magac train --algo maac
#   --env tag-6v2 -n 450000 --seed s --final-episodes 1000 with tag-3v1's settings, seeds 0, 1;
#   docs/results.md): 837.54, 861.66 (849.60 +- 153.24); the paper's Table 1 (the entry before) 236.12 +-
#   21.63 (3 seeds, session 12).
# At the paper's budget (sb3-magac benchmark --algos maac --envs tag-6v2 --seeds 0 1 --budget paper, session 49;
#   seeds 1-2 in session 50, the same command with --seeds 0 1 2): 884.46, 1037.04, 931.62 = 951.04 +- 194.08,
#   below every seed of MAGAC-DD's and SAC's 5 (docs/results.md).
tag-6v2:
  <<: *tag3v1
  n_timesteps: 750000
