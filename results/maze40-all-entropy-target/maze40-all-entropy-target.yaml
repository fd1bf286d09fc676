# results/maze40-all-entropy-target: the shipped maze40 config (2026-12-25) with candidate_learning all (candidates' episodes train) and a3c.entropy_target 1.0 (the entropy bonus's coefficient adapted so that the policy's entropy stays near 1.0 nat; starts at entropy_coef 0.01, entropy_adapt_rate 0.05); 5 M env steps, the embedded engine.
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
  max_env_steps: 5000000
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
      entropy_target: 1.0
