n_timesteps: 75000
n_envs: 2
learning_rate: 0.001
buffer_size: 75000
batch_size: 128
gamma: 0.95
tau: 0.01
action_noise_std: 0.1
learning_starts: 1000
policy_kwargs:
  net_arch: [128, 128]
