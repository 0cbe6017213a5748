n_timesteps: 75000
n_envs: 2
learning_rate: 0.00061
buffer_size: 1000000
batch_size: 128
gamma: 0.95
tau: 0.02
ent_coef: 0.02
dual_critic: true
decay: 0.9995
learning_starts: 1000
policy_kwargs:
  hidden_dim: 128
  net_arch: [128]
  n_graph_layers: 0
  encoder_mode: separate
  critic_encoder: false
global_reward: team
env_kwargs: {reward: individual, planar_actions: true}
decay_start: 6000
detach_others: true
