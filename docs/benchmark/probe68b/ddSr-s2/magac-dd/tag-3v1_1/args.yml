command: train
algo: magac-dd
env: tag-3v1
log_folder: docs/benchmark/probe68b/ddSr-s2
seed: 2
env_kwargs: null
device: auto
threads: 1
n_timesteps: 75000
n_envs: null
eval_freq: 7500
eval_episodes: 20
final_episodes: 1000
save_freq: -1
save_replay_buffer: false
hyperparams: ['noise_state:relative', 'env_kwargs:{reward: individual, planar_actions:
    true}']
tensorboard_log: null
no_tensorboard: false
progress: false
trained_agent: null
verbose: 1
argv: null
