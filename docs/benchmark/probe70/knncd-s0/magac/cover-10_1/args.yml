command: train
algo: magac
env: cover-10
log_folder: docs/benchmark/probe70/knncd-s0
seed: 0
env_kwargs: null
device: auto
threads: 1
n_timesteps: 250000
n_envs: null
eval_freq: 25000
eval_episodes: 20
final_episodes: 1000
save_freq: -1
save_replay_buffer: false
hyperparams: ['detach_others:true', "policy_kwargs:{hidden_dim: 128, net_arch: [128,\
    \ 128], n_graph_layers: 0, encoder_mode: separate,\n             critic_graph_layers:\
    \ 1, critic_aggregation: edge, critic_graph_neighbors: 2, encoder_init: default,\n\
    \             critic_encoder: false}"]
tensorboard_log: null
no_tensorboard: false
progress: false
trained_agent: null
verbose: 1
argv: null
