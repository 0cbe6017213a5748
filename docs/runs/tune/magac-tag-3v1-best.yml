# magac on tag-3v1: best of 9 complete trials (12 in all) of optuna study 'magac-tag-3v1': trial 8, last-evaluation score 34.80
# obtained by: sb3-magac tune --algo magac --env tag-3v1 -f /work/runs/tune/logs --n-trials 12 -n 45000 --n-evaluations 4 --eval-episodes 50 --sampler tpe --pruner median --seed 0
tag-3v1:
  n_timesteps: 45000
  n_envs: 2
  learning_rate: 0.0006072793533233686
  buffer_size: 1000000
  batch_size: 128
  gamma: 0.95
  tau: 0.02
  ent_coef: 0.02
  learning_starts: 1000
  policy_kwargs:
    hidden_dim: 128
    net_arch: [128, 128]
    n_graph_layers: 0
  global_reward: team
