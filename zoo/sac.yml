# SB3 SAC on the multi-agent VecEnv: one MlpPolicy shared by all agents, independent learners
# (each agent's slot is an env of its own). Keyed by env id.
#
# n_timesteps counts SB3 timesteps = agent-steps: env steps x learning agents (paper budget: 125k
# env steps = 375k agent-steps on cover-3). Keys are SAC's constructor arguments plus n_timesteps,
# n_envs, policy, env_kwargs. Read with yaml.safe_load; an unknown key is an error.

# the paper's Table 1 settings applied to SAC (lr 1e-3, batch 128, gamma 0.99, alpha 0.02, 128 units);
# not tuned here. batch_size counts agent rows (SAC samples slots), so 384 = 128 joint samples x 3.
default: &table1
  n_timesteps: 375000
  n_envs: 2
  learning_rate: 0.001
  buffer_size: 1000000
  batch_size: 384
  gamma: 0.99
  tau: 0.005
  ent_coef: 0.02
  learning_starts: 1000
  policy_kwargs: {net_arch: [128, 128]}

cover-3:
  <<: *table1

# With fixed-size observations (2 nearest agents, 3 nearest landmarks) since session 19, as MAGAC's
#   cover-10 entry: 1000 episodes (sb3-magac train --algo sac --env cover-10 -n 250000 --env-kwargs
#   num_agent_neighbors:2 num_landmark_neighbors:3 --final-episodes 1000) -658.82 / -649.55 (seeds 0, 1) against
#   -1001.52 (seed 0) with the full observations (docs/results.md). At the paper's budget (sb3-magac benchmark
#   --algos magac sac --envs cover-10 --seeds 0 1 2 --budget paper, session 26): -550.53, -574.40, -659.32 =
#   -594.75 +- 142.06 (seed 2 stalled near -660 from 62.5k env steps on; 1758-2102 s a run). With seeds 3
#   and 4 (--seeds 0 1 2 3 4, session 27: -540.05, -578.93): -580.65 +- 58.19, MAGAC -549.96 +- 57.94.
# Since session 36 MAGAC's difference reward (zoo/magac.yml; env_kwargs reward score+individual,
#   difference_reward 3): 1000 episodes -542.89, -514.18, -520.32 = -525.80 +- 37.56 (seeds 0-2, 736-872 s
#   a run), +135.9 on the entry before (p < 0.001); difference_reward 10 -579.30, the difference reward
#   alone (reward individual, 10) -1035.24 (seed 0 each). MAGAC -507.32 +- 15.07. docs/results.md, session 36.
#   Seeds 3 and 4 (session 37): -508.49, -532.77, so -523.73 +- 17.38 over seeds 0-4; MAGAC -506.48 +- 10.89.
#   Seeds 5 and 6 (session 38): -522.18, -503.85, so -520.67 +- 12.61 over seeds 0-6; MAGAC -503.63 +- 8.26.
#   At the paper's budget (benchmark ... --seeds 0 1 2 --budget paper -f docs/benchmark/c10-paper-dr, session
#   40): -511.13, -501.89, -504.32 = -505.78 +- 11.90 (1925-2341 s a run); MAGAC -504.68 +- 12.44 (2 seeds).
#   Seed 3 (session 41): -513.77, so -507.78 +- 8.89 (4 seeds); MAGAC -501.30 +- 14.76 (3), p = 0.21.
#   Seed 4 (session 42): -502.26, so -506.68 +- 6.75 (5 seeds); MAGAC -502.32 +- 5.50 (5), p = 0.20.
#   With -params learning_rate:lin_0.001 (session 43): -502.27 +- 7.52 (4 seeds), MAGAC with it -494.74 +- 19.06;
#   with seed 4 (session 71): -498.43 +- 11.81 (5 seeds), MAGAC -494.84 +- 12.88 (p = 0.59): a tie.
# Session 71 at 1000 episodes (seeds 0, 1): this entry gives session 36's figures on today's code (-542.89,
#   -514.18); with env_kwargs collision_weight 0 (the collisions counted once) -551.52 / -521.42: not adopted.
cover-10:
  <<: *table1
  n_timesteps: 1250000
  batch_size: 1280
  env_kwargs: {reward: score+individual, difference_reward: 3, num_agent_neighbors: 2, num_landmark_neighbors: 3}

formation-3:
  <<: *table1

formation-10:
  <<: *table1
  n_timesteps: 1250000
  batch_size: 1280

# Learns each predator's own reward (`reward: individual`: +10 per contact it makes, not the team's sum)
#   with MAGAC-DD's tag settings (gamma 0.95, lr 6.1e-4, tau 0.02; session 16): the same signal and
#   settings MAGAC-DD's local critic, which its actor follows, has. The score is unchanged (the team's).
# At a fifth of the paper's budget (sb3-magac train --algo sac --env tag-3v1 -n 75000 --seed s
#   --final-episodes 1000, seeds 0-2; docs/results.md, "The check: SB3's SAC given the same individual
#   reward"): 219.56 +- 4.14; the paper's Table 1 on the team score (the entry before session 17) 27.24
#   +- 12.32 (3 seeds, sb3-magac benchmark --budget 1000).
# At the paper's budget (sb3-magac benchmark --algos magac-dd sac --envs tag-3v1 --seeds 0 1 2 --budget
#   paper, session 28): 251.94, 255.24, 250.32 = 252.50 +- 6.23; MAGAC-DD 257.92 +- 12.83 (p = 0.20).
#   Seeds 3-4 (session 30): 268.56, 259.14; 5 seeds 257.04 +- 9.03, MAGAC-DD 257.68 +- 5.91 (p = 0.88).
#   Seeds 5-9 (session 53): 268.80, 261.45, 249.45, 259.65, 253.11; 10 seeds 257.77 +- 5.02, MAGAC-DD 255.93 +- 3.65
#   (p = 0.51).
# Sessions 63-64, at a fifth of the budget (seeds 0-2): this entry on today's code 209.70 +- 27.66; with
#   env_kwargs + planar_actions true (the 2-D force as the action) 244.08 +- 9.60 (+34.38, larger than both
#   CIs), MAGAC-DD given it 256.63 +- 4.97; + spread_shaping 20: 219.42 +- 40.48. The zoo gives both the
#   same actions; neither term is adopted (docs/results.md, session 63).
# Sessions 65-66, at the paper's budget with planar_actions (seeds 0-7): 267.88 +- 7.18 (+10.12 on this
#   entry's 10 seeds, larger than both CIs); MAGAC-DD given it 272.01 +- 6.86 (+4.13, p = 0.34: a tie).
tag-3v1: &tag3v1
  <<: *table1
  learning_rate: 0.00061
  gamma: 0.95
  tau: 0.02
  env_kwargs: {reward: individual}

# tag-3v1's entry at 6 learning predators (batch 768 = 128 joint samples x 6). At 3000 episodes
#   (sb3-magac train --algo sac --env tag-6v2 -n 450000 --final-episodes 1000, seeds 0 and 1;
#   docs/results.md): 1164.42, 1151.10 (1157.76 +- 84.62), about the scripted bar (1148.4).
# At the paper's budget (sb3-magac benchmark --algos magac-dd sac --envs tag-6v2 --seeds 0 1 2 --budget
#   paper, session 28): 1168.74, 1169.10, 1171.68 = 1169.84 +- 3.98; MAGAC-DD 1178.02 +- 13.59 (p = 0.11).
#   Seeds 3-4 (session 30): 1175.16, 1200.36; 5 seeds 1177.01 +- 16.52, MAGAC-DD 1184.33 +- 21.26 (p = 0.47).
# Since session 54, runs of at most 1000 episodes (150000 agent-steps) take MAGAC-DD's short-budget
#   settings (n-step returns, one-layer heads; zoo/magac-dd.yml), which lift SAC as much as MAGAC-DD there:
#   sb3-magac train --algo sac --env tag-6v2 -n 150000 --seed s --final-episodes 1000 -params
#   buffer_size:150000 n_steps:3 'policy_kwargs:{net_arch: [128]}', seeds 0-9 (docs/results.md, session 54):
#   352.43 +- 55.87; seeds 10-19 through the benchmark (session 55) 361.15 +- 60.61, 356.79 +- 37.85 over 20.
#   Seeds 20-39 (session 56) 389.48 +- 64.18; over 40 seeds 373.14 +- 35.64 (MAGAC-DD 373.32 +- 22.09).
tag-6v2:
  <<: *tag3v1
  n_timesteps: 750000
  batch_size: 768
  budgets:
    150000: {n_steps: 3, policy_kwargs: {net_arch: [128]}}
