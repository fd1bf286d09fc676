# results/maze40-all-noentropy: the shipped maze40 config (2026-12-25) with candidate_learning all (candidates' episodes train: the setting whose policy broke in 12 of 17 TRL runs by 3 M) and a3c.entropy_coef 0 (no entropy bonus; default 0.01, Mnih et al.'s): does the policy still go to the uniform one with nothing pulling it there but the advantages? 3 M env steps, the embedded engine.
trl_train:
  task: maze40
  workers: 2
  variant: trl
  keyframes: ''
  record_topics:
  - /trl/curriculum_node/phase_status
  - /trl/policy_node/stats
  max_minutes: 600.0
  eval_episodes: 50
  max_env_steps: 3000000
/**/sim_node:
  ros__parameters:
    task: maze40
    max_steps: 1600
/**/curriculum_node:
  ros__parameters:
    phase_size: 20
    max_walk_steps: 20
    success_rollouts: 10
    phase_episode_budget: 5000
    walk_rule: self_avoiding
    candidate_max_steps: 400
    eq4_scaling: relative
    candidate_batch: 8
    candidate_learning: all
/**/policy_node:
  ros__parameters:
    eval_every_steps: 100000
    eval_episodes: 10
    a3c:
      network: maze
      envs_per_worker: 8
      learning_rate: 0.0005
      entropy_coef: 0.0
