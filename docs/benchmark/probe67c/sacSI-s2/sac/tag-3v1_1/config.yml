n_timesteps: 75000
n_envs: 2
learning_rate: 0.00061
buffer_size: 1000000
batch_size: 384
gamma: 0.95
tau: 0.02
ent_coef: 0.02
learning_starts: 1000
policy_kwargs:
  net_arch: [128, 128]
env_kwargs: {reward: score+individual, planar_actions: true}
