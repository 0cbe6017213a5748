# magac on cover-3: best of 5 complete trials (12 in all) of optuna study 'magac-cover-3': trial 3, last-evaluation score -109.83
# obtained by: sb3-magac tune --algo magac --env cover-3 -f /work/runs/tune/logs --n-trials 12 -n 45000 --n-evaluations 4 --eval-episodes 50 --sampler tpe --pruner median --seed 0
cover-3:
  n_timesteps: 45000
  n_envs: 2
  learning_rate: 0.0009650459762957871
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
