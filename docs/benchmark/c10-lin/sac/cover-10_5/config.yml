n_timesteps: 1250000
n_envs: 2
learning_rate: lin_0.001
buffer_size: 1000000
batch_size: 1280
gamma: 0.99
tau: 0.005
ent_coef: 0.02
learning_starts: 1000
policy_kwargs:
  net_arch: [128, 128]
env_kwargs: {reward: score+individual, difference_reward: 3, num_agent_neighbors: 2,
  num_landmark_neighbors: 3}
