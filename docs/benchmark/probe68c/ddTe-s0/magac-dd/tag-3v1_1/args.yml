command: train
algo: magac-dd
env: tag-3v1
log_folder: docs/benchmark/probe68c/ddTe-s0
seed: 0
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
hyperparams: ['decay:0.9995', 'decay_start:6000', 'global_reward:team', 'detach_others:true',
  'policy_kwargs:{critic_encoder: false}', 'env_kwargs:{reward: individual, planar_actions:
    true}']
tensorboard_log: null
no_tensorboard: false
progress: false
trained_agent: null
verbose: 1
argv: null
