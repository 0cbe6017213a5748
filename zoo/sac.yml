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

cover-10:
  <<: *table1
  n_timesteps: 1250000
  batch_size: 1280

formation-3:
  <<: *table1

formation-10:
  <<: *table1
  n_timesteps: 1250000
  batch_size: 1280

tag-3v1:
  <<: *table1

tag-6v2:
  <<: *table1
  n_timesteps: 750000
  batch_size: 768
