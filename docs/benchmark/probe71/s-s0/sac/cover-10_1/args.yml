{command: train, algo: sac, env: cover-10, log_folder: docs/benchmark/probe71/s-s0,
  seed: 0, env_kwargs: null, device: auto, threads: 1, n_timesteps: 250000, n_envs: null,
  eval_freq: 25000, eval_episodes: 20, final_episodes: 1000, save_freq: -1, save_replay_buffer: false,
  hyperparams: null, tensorboard_log: null, no_tensorboard: false, progress: false,
  trained_agent: null, verbose: 1, argv: null}
