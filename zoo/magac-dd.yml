# MAGAC-DD (MAGAC with the dual critic, eqs. 12-14) hyperparameters, keyed by env id
# (sb3-magac train --algo magac-dd --env <id>); loads as MAGAC.
#
# n_timesteps counts SB3 timesteps = agent-steps: env steps x learning agents. The paper's budget,
# 5000 episodes of 25 steps, is 125k env steps: 375k agent-steps on cover-3, 1.25M on cover-10.
# Keys are MAGAC's constructor arguments plus n_timesteps, n_envs, policy, env_kwargs. Read with
# yaml.safe_load; an unknown key is an error. Each entry says how it was obtained.

# the paper's Table 1 (lr 1e-3, batch 128, buffer 1e6, gamma 0.99, alpha 0.02, 128 units, decay 0.999)
default: &table1
  n_timesteps: 375000
  n_envs: 2
  learning_rate: 0.001
  buffer_size: 1000000
  batch_size: 128
  gamma: 0.99
  tau: 0.005
  ent_coef: 0.02
  dual_critic: true
  decay: 0.999
  learning_starts: 1000
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128], n_graph_layers: 3}

# MAGAC's tuned cover-3 entry (zoo/magac.yml, the attention critic) with the dual critic: the ablation
# is then the dual critic alone. The paper's Table 1 here (K=3, gamma 0.99; the previous entry) does not
# learn on this machine: fifth budget -110.59 (seed 0, docs/benchmark/magac-dd-cover-3_1.json), full
# budget stopped at 25k env steps at -116.8 (docs/results.md, session 5).
cover-3: &cover3
  <<: *table1
  learning_rate: 0.00097
  batch_size: 256
  gamma: 0.9
  tau: 0.01
  ent_coef: 0.01
  global_reward: reward
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128], n_graph_layers: 0, encoder_mode: separate,
                  critic_aggregation: attention, critic_graph_layers: 2}

# MAGAC's cover-10 entry (zoo/magac.yml: cover-3's tuned entry with the mean global critic) with the dual
#   critic (session 11; before: the paper's Table 1)
cover-10:
  <<: *cover3
  n_timesteps: 1250000
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128], n_graph_layers: 0, encoder_mode: separate}

# MAGAC's formation-3 entry (zoo/magac.yml: Table 1 with gamma 0.95) with the dual critic (not run here:
#   the paper has no MAGAC-DD formation row)
formation-3:
  <<: *table1
  gamma: 0.95

# the paper's Table 1 at the paper's budget (not tuned here)
formation-10:
  <<: *table1
  n_timesteps: 1250000

# MAGAC's tuned tag-3v1 entry (zoo/magac.yml) with the dual critic, and w2 never decays (decay 1.0,
# session 16): the actor follows the local critic, which learns each predator's own contacts (+10
# each), while the global critic still learns the team reward and trains the critics' shared encoder.
# At a fifth of the budget (sb3-magac benchmark --budget 1000, 3 seeds, docs/results.md): this entry
# 171.71 +- 26.71, with decay 0.999 (the entry of sessions 5-15) 35.58 +- 2.95, MAAC 33.70 +- 14.19. At the
# paper's budget only decay 0.999 has run (219.07 +- 14.01 over 5 seeds, MAAC 178.96 +- 38.44). SB3's SAC
# with the same individual reward and this entry's gamma / lr / tau scores 219.56 +- 4.14 at 1000 episodes
# (SAC's zoo entry since session 17). Session 17 (seed 0 unless said): the global critic on the
# individual reward too (global_reward: reward, env_kwargs {reward: individual}) 190.97 +- 19.69 over
# 3 seeds (p = 0.07 against this entry; not adopted); the actor with its own encoder 106.65; following
# the graph critic on the individual reward (decay 0.999) 56.25.
# The paper's Table 1 here (the entry before session 5) did not learn: fifth budget 9.87 (seed 0),
# full budget 16.5 on 20 episodes at 87.5k env steps when it was stopped (random 13.5).
tag-3v1: &tag3v1
  <<: *table1
  learning_rate: 0.00061
  batch_size: 128
  gamma: 0.95
  tau: 0.02
  ent_coef: 0.02
  global_reward: team
  decay: 1.0
  policy_kwargs: {hidden_dim: 128, net_arch: [128, 128], n_graph_layers: 0}

# MAGAC's tag-6v2 entry (zoo/magac.yml: its tuned tag-3v1 entry at 6 learning predators) with the dual
#   critic, i.e. the tag-3v1 entry above (decay 1.0 since session 16, 0.999 before). Table 1 was this
#   id's entry until session 10.
# At 3000 episodes (sb3-magac benchmark --budget 3000, docs/results.md, session 16): this entry 768.58 +-
#   58.21 (3 seeds); with decay 0.999 186.36 +- 9.85 (3 seeds, session 12), and no change of any
#   other setting in sessions 13-15 (fifteen entries) beat that by more than noise; MAAC 236.12 +- 21.63.
#   On session 15's entry M (+ detach_others, encoder_mode separate, net_arch [128]): decay 1.0 836.88,
#   decay 0.9999 (w2 about 0.02 at the end) 216.06, decay 0.999 212.64 (seed 0): following the global
#   critic (the team reward) is what held the predators back here.
tag-6v2:
  <<: *tag3v1
  n_timesteps: 750000
