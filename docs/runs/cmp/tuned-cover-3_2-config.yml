n_timesteps: 45000
n_envs: 2
learning_rate: 0.00097
buffer_size: 1000000
batch_size: 256
gamma: 0.9
tau: 0.01
ent_coef: 0.01
learning_starts: 1000
policy_kwargs:
  hidden_dim: 64
  net_arch: [64, 64]
  n_graph_layers: 0
global_reward: team
