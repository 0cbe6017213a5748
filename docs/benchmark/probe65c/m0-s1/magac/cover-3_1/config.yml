n_timesteps: 75000
n_envs: 2
learning_rate: 0.00097
buffer_size: 1000000
batch_size: 256
gamma: 0.9
tau: 0.01
ent_coef: 0.01
learning_starts: 1000
policy_kwargs:
  hidden_dim: 128
  net_arch: [128, 128]
  n_graph_layers: 0
  encoder_mode: separate
  critic_aggregation: attention
  critic_graph_layers: 2
global_reward: reward
